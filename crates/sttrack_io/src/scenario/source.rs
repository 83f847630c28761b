//! Where a scenario comes from (a file, a built-in, the command line) and the one override
//! function behind `--set key=value`, sweep grids and the Python API.

use super::{BUILTINS, Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// Where a scenario came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// A file on disk.
    File(PathBuf),
    /// A built-in scenario.
    Builtin(&'static str),
    /// Built from command-line options (relative file names are relative to the working
    /// directory).
    CommandLine,
}

/// A scenario's TOML table before parsing, with the overrides applied so far.
#[derive(Debug, Clone)]
pub struct ScenarioSource {
    /// Name: the file stem or built-in name.
    pub name: String,
    /// Where it came from.
    pub origin: Origin,
    /// The (overridden) table.
    pub table: toml::Table,
    /// The dotted keys set so far, in order.
    pub overridden: Vec<String>,
    /// The limit on the points planning may hold, handed to every [`Scenario`] parsed from
    /// this source ([`Scenario::max_samples`]; default 10⁷, the command line's
    /// `--max-samples`).
    pub max_samples: u64,
}

fn builtin_names() -> String {
    BUILTINS
        .iter()
        .map(|b| b.name)
        .collect::<Vec<_>>()
        .join(", ")
}

impl ScenarioSource {
    /// Opens a scenario file, or a built-in by name when no such file exists.
    pub fn open(arg: &str) -> Result<Self, ScenarioError> {
        let p = Path::new(arg);
        if p.is_file() {
            return Self::from_file(p);
        }
        if let Some(b) = BUILTINS.iter().find(|b| b.name == arg) {
            return Self::from_text(b.text, b.name, Origin::Builtin(b.name));
        }
        Err(ScenarioError::Unknown {
            name: arg.to_string(),
            known: builtin_names(),
        })
    }

    /// Reads a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: path.display().to_string(),
            source,
        })?;
        Self::from_text(
            &text,
            &path.display().to_string(),
            Origin::File(path.into()),
        )
    }

    /// Parses TOML text named `name` (for messages).
    pub fn from_text(text: &str, name: &str, origin: Origin) -> Result<Self, ScenarioError> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: name.to_string(),
            message: one_line(&e.to_string()),
        })?;
        crate::settings::normalise_sections(&mut table).map_err(|e| ScenarioError::Parse {
            file: name.to_string(),
            message: e.to_string(),
        })?;
        let name = match &origin {
            Origin::File(p) => p
                .file_stem()
                .map_or_else(|| name.to_string(), |s| s.to_string_lossy().into_owned()),
            Origin::Builtin(n) => (*n).to_string(),
            Origin::CommandLine => name.to_string(),
        };
        Ok(Self {
            name,
            origin,
            table,
            overridden: Vec::new(),
            max_samples: sttrack::planning::DEFAULT_MAX_SAMPLES,
        })
    }

    /// Directory that relative file names in the scenario are resolved against (`None` for a
    /// built-in).
    pub fn base_dir(&self) -> Option<&Path> {
        match &self.origin {
            Origin::File(p) => Some(p.parent().unwrap_or(Path::new("."))),
            Origin::Builtin(_) | Origin::CommandLine => None,
        }
    }

    /// How the scenario is named in messages (the file path or `built-in NAME`).
    pub fn label(&self) -> String {
        match &self.origin {
            Origin::File(p) => p.display().to_string(),
            Origin::Builtin(n) => format!("built-in scenario {n}"),
            Origin::CommandLine => "command line".to_string(),
        }
    }

    /// Applies one override `key = value` (the value read by [`parse_value`]); the key is
    /// made canonical first ([`crate::settings::canonical_key`]) and a closed-loop key that
    /// names no setting is an error listing the nearest valid keys.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ScenarioError> {
        self.set_typed(key, parse_value(value))
    }

    /// Applies one override with a typed value (see [`set_value`]).
    pub fn set_typed(&mut self, key: &str, value: toml::Value) -> Result<(), ScenarioError> {
        let key = crate::settings::canonical_key(key);
        let shown = match &value {
            toml::Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        let value = if crate::settings::is_closed_loop(&key) {
            crate::settings::check_closed_loop_key(&key).map_err(|e| ScenarioError::BadSet {
                arg: format!("{key}={shown}"),
                message: e.to_string(),
            })?;
            crate::settings::typed_value(&key, value)
        } else {
            value
        };
        set_value(&mut self.table, &key, value).map_err(|message| ScenarioError::BadSet {
            arg: format!("{key}={shown}"),
            message,
        })?;
        self.overridden.push(key);
        Ok(())
    }

    /// Applies `KEY=VALUE` overrides (command-line `--set` arguments).
    pub fn set_all<S: AsRef<str>>(&mut self, args: &[S]) -> Result<(), ScenarioError> {
        for a in args {
            let (k, v) = split_set(a.as_ref())?;
            self.set(k, v)?;
        }
        Ok(())
    }

    /// Parses the (overridden) table into a [`Scenario`]; its `name` defaults to the source's,
    /// and the settings that size an allocation are checked ([`Scenario::check_size_ranges`]).
    pub fn parse(&self) -> Result<Scenario, ScenarioError> {
        let mut s = self.parse_as::<Scenario>()?;
        if s.name.is_none() {
            s.name = Some(self.name.clone());
        }
        s.max_samples = self.max_samples;
        s.check_size_ranges()?;
        Ok(s)
    }

    /// Parses the (overridden) table into any schema `T` (for commands that extend
    /// [`Scenario`]); an unknown field that an override introduced is reported as
    /// [`ScenarioError::UnknownKey`] naming the override.
    pub fn parse_as<T: serde::de::DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        let label = self.label();
        toml::Value::Table(self.table.clone())
            .try_into::<T>()
            .map_err(|e| {
                let message = one_line(&e.to_string());
                for key in self.overridden.iter().rev() {
                    let last = key.rsplit('.').next().unwrap_or(key);
                    if message.contains("unknown field") && message.contains(&format!("`{last}`")) {
                        let nearest = crate::settings::nearest_keys(key);
                        let message = if nearest.is_empty() {
                            message.clone()
                        } else {
                            format!("{message}; nearest: {}", nearest.join(", "))
                        };
                        return ScenarioError::UnknownKey {
                            file: label.clone(),
                            key: key.clone(),
                            message,
                        };
                    }
                }
                ScenarioError::Parse {
                    file: label.clone(),
                    message,
                }
            })
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Splits a `KEY=VALUE` argument.
pub fn split_set(arg: &str) -> Result<(&str, &str), ScenarioError> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim(), v.trim())),
        _ => Err(ScenarioError::BadSet {
            arg: arg.to_string(),
            message: "expected KEY=VALUE with a dotted key such as profile.noise.seed=8".into(),
        }),
    }
}

/// Reads an override value: any TOML value (`8`, `0.02`, `true`, `"text"`, `[1, 2]`,
/// `{ a = 1 }`), or else the text as a string (`100km/h`, `auto`).
pub fn parse_value(text: &str) -> toml::Value {
    let doc = format!("v = {text}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.to_string())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Sets the dotted key path `key` of `table` to the value read from `value` by [`parse_value`],
/// creating missing tables on the way; a numeric segment indexes an array
/// (`road.elements.1.length`). Whether the key is part of the schema is checked when the
/// table is parsed ([`ScenarioSource::parse_as`]).
pub fn apply_set(table: &mut toml::Table, key: &str, value: &str) -> Result<(), ScenarioError> {
    set_value(table, key, parse_value(value)).map_err(|message| ScenarioError::BadSet {
        arg: format!("{key}={value}"),
        message,
    })
}

/// [`apply_set`] with an already-typed value; the error message says what blocked the path.
pub fn set_value(table: &mut toml::Table, key: &str, new: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err("empty segment in the dotted key".into());
    }
    let Some((last, path)) = parts.split_last() else {
        return Err("empty key".into());
    };
    let Some((first, rest)) = path.split_first() else {
        table.insert((*last).to_string(), new);
        return Ok(());
    };
    let mut cur = table
        .entry((*first).to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let mut walked = (*first).to_string();
    for seg in rest {
        cur = step(cur, seg, &walked)?;
        walked.push('.');
        walked.push_str(seg);
    }
    match cur {
        toml::Value::Table(t) => {
            t.insert((*last).to_string(), new);
            Ok(())
        }
        toml::Value::Array(a) => {
            let i: usize = last
                .parse()
                .map_err(|_| format!("`{walked}` is an array: `{last}` is not an index"))?;
            let n = a.len();
            let slot = a
                .get_mut(i)
                .ok_or_else(|| format!("`{walked}` has {n} entries, no index {i}"))?;
            *slot = new;
            Ok(())
        }
        _ => Err(format!("`{walked}` is a value, not a table")),
    }
}

/// Removes the dotted key `key` from `table` if present (for example `road.builtin` when a
/// command-line `--road` replaces it). Returns whether something was removed.
pub fn remove_key(table: &mut toml::Table, key: &str) -> bool {
    let parts: Vec<&str> = key.split('.').collect();
    let Some((last, path)) = parts.split_last() else {
        return false;
    };
    let mut cur = table;
    for seg in path {
        match cur.get_mut(*seg) {
            Some(toml::Value::Table(t)) => cur = t,
            _ => return false,
        }
    }
    cur.remove(*last).is_some()
}

fn step<'a>(
    cur: &'a mut toml::Value,
    seg: &str,
    walked: &str,
) -> Result<&'a mut toml::Value, String> {
    match cur {
        toml::Value::Table(t) => Ok(t
            .entry(seg.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))),
        toml::Value::Array(a) => {
            let n = a.len();
            let i: usize = seg
                .parse()
                .map_err(|_| format!("`{walked}` is an array: `{seg}` is not an index"))?;
            a.get_mut(i)
                .ok_or_else(|| format!("`{walked}` has {n} entries, no index {i}"))
        }
        _ => Err(format!("`{walked}` is a value, not a table")),
    }
}

/// One line per built-in scenario: `name  description`.
pub fn list_builtins() -> Vec<(String, String)> {
    BUILTINS
        .iter()
        .map(|b| {
            let description = toml::from_str::<toml::Table>(b.text)
                .ok()
                .and_then(|t| {
                    t.get("description")
                        .and_then(|d| d.as_str())
                        .map(str::to_string)
                })
                .unwrap_or_default();
            (b.name.to_string(), description)
        })
        .collect()
}
