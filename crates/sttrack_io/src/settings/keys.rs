//! The list of every settable key, read from the serde types' schemas (their doc comments),
//! with type, unit and default: what `sttrack settings` prints and `docs/src/settings.md` holds.

use super::{PROFILE_KEYS, setup_to_table};
use crate::scenario::Scenario;
use serde_json::Value as Json;
use sttrack::closed_loop::RunSetup;

/// One settable key.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct SettingInfo {
    /// The canonical dotted key.
    pub key: String,
    /// The value's type (`number`, `integer`, `boolean`, `string`, `array of 4 number`, or
    /// the accepted names `lqr | stanley | pure-pursuit`).
    #[serde(rename = "type")]
    pub kind: String,
    /// The SI unit (empty for dimensionless values).
    pub unit: String,
    /// The default (empty where the setting has none, e.g. a required field).
    pub default: String,
    /// The first line of the field's documentation.
    pub doc: String,
}

pub(crate) struct Walker<'a> {
    defs: &'a serde_json::Map<String, Json>,
    defaults: Option<toml::Table>,
}

/// The `$defs` of a schema (empty when it has none).
pub(crate) fn schema_defs(schema: &Json) -> &serde_json::Map<String, Json> {
    static EMPTY: std::sync::OnceLock<serde_json::Map<String, Json>> = std::sync::OnceLock::new();
    schema
        .get("$defs")
        .and_then(Json::as_object)
        .unwrap_or_else(|| EMPTY.get_or_init(serde_json::Map::new))
}

/// The dotted key of field `name` under `prefix` (`name` itself at the top level).
pub(crate) fn child_key(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_owned()
    } else {
        format!("{prefix}.{name}")
    }
}

pub(crate) fn first_line(s: &str) -> String {
    let para = s.split("\n\n").next().unwrap_or(s);
    para.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The unit of a field from its name's suffix (the project's naming rule), or from an
/// explicit `unit` in its schema (scenario quantities).
pub(crate) fn unit_of(key: &str, schema: &Json) -> String {
    if let Some(u) = schema.get("unit").and_then(Json::as_str) {
        return u.to_string();
    }
    let last = key.rsplit('.').next().unwrap_or(key);
    [
        ("_mps2", "m/s²"),
        ("_mps3", "m/s³"),
        ("_mps", "m/s"),
        ("_radps", "rad/s"),
        ("_rad", "rad"),
        ("_kgm2", "kg·m²"),
        ("_kg", "kg"),
        ("_n_per_rad", "N/rad"),
        ("_n_per_mps2", "N/(m/s)²"),
        ("_hz", "Hz"),
        ("_deg", "°"),
        ("_s", "s"),
        ("_m", "m"),
    ]
    .iter()
    .find(|(suffix, _)| last.ends_with(suffix))
    .map_or_else(String::new, |(_, u)| (*u).to_string())
}

impl<'a> Walker<'a> {
    /// A walker over a schema whose definitions are `defs`, without defaults.
    pub(crate) fn new(defs: &'a serde_json::Map<String, Json>) -> Self {
        Self {
            defs,
            defaults: None,
        }
    }

    /// `s` with its `$ref`s followed (the answer borrows the schema, not the walker).
    pub(crate) fn resolve<'b>(&self, s: &'b Json) -> &'b Json
    where
        'a: 'b,
    {
        let mut cur = s;
        for _ in 0..8 {
            let Some(r) = cur.get("$ref").and_then(Json::as_str) else {
                break;
            };
            match r
                .strip_prefix("#/$defs/")
                .and_then(|name| self.defs.get(name))
            {
                Some(d) => cur = d,
                None => break,
            }
        }
        cur
    }

    /// The non-null alternative of an `Option<T>` schema (`anyOf: [T, null]`).
    pub(crate) fn non_null<'b>(&self, s: &'b Json) -> &'b Json
    where
        'a: 'b,
    {
        let s = self.resolve(s);
        if let Some(alts) = s.get("anyOf").and_then(Json::as_array) {
            let real: Vec<&Json> = alts
                .iter()
                .filter(|a| a.get("type").and_then(Json::as_str) != Some("null"))
                .collect();
            if let [one] = real[..] {
                return self.resolve(one);
            }
        }
        s
    }

    pub(crate) fn kind(&self, s: &Json) -> String {
        let s = self.non_null(s);
        let consts: Vec<String> = s
            .get("oneOf")
            .or_else(|| s.get("anyOf"))
            .and_then(Json::as_array)
            .map(|alts| {
                alts.iter()
                    .filter_map(|a| {
                        let a = self.resolve(a);
                        a.get("const")
                            .and_then(Json::as_str)
                            .map(str::to_string)
                            .or_else(|| {
                                a.get("enum")
                                    .and_then(Json::as_array)
                                    .and_then(|e| e.first())
                                    .and_then(Json::as_str)
                                    .map(str::to_string)
                            })
                    })
                    .collect()
            })
            .unwrap_or_default();
        if !consts.is_empty() {
            return consts.join(" | ");
        }
        if let Some(e) = s.get("enum").and_then(Json::as_array) {
            let names: Vec<&str> = e.iter().filter_map(Json::as_str).collect();
            if !names.is_empty() {
                return names.join(" | ");
            }
        }
        match s.get("type") {
            Some(Json::String(t)) if t == "array" => {
                let item = s.get("items").map_or_else(String::new, |i| self.kind(i));
                match s.get("minItems").and_then(Json::as_u64) {
                    Some(n) if s.get("maxItems").and_then(Json::as_u64) == Some(n) => {
                        format!("array of {n} {item}")
                    }
                    _ => format!("array of {item}"),
                }
            }
            Some(Json::String(t)) => t.clone(),
            Some(Json::Array(ts)) => ts
                .iter()
                .filter_map(Json::as_str)
                .filter(|t| *t != "null")
                .collect::<Vec<_>>()
                .join(" or "),
            _ => "value".to_string(),
        }
    }

    fn default_of(&self, key: &str, s: &Json) -> String {
        if let Some(table) = &self.defaults {
            let mut cur: Option<&toml::Value> = None;
            for (i, seg) in key.split('.').enumerate() {
                cur = if i == 0 {
                    table.get(seg)
                } else {
                    cur.and_then(|c| c.get(seg))
                };
            }
            return cur.map_or_else(String::new, |v| match v {
                toml::Value::String(s) => s.clone(),
                other => other.to_string(),
            });
        }
        match s.get("default") {
            None | Some(Json::Null) => String::new(),
            Some(Json::String(x)) => x.clone(),
            Some(other) => other.to_string(),
        }
    }

    fn walk(&self, prefix: &str, schema: &Json, out: &mut Vec<SettingInfo>) {
        let s = self.non_null(schema);
        let Some(props) = s.get("properties").and_then(Json::as_object) else {
            return;
        };
        for (name, sub) in props {
            let key = child_key(prefix, name);
            let target = self.non_null(sub);
            if target.get("properties").is_some() {
                self.walk(&key, sub, out);
                continue;
            }
            let doc = sub
                .get("description")
                .or_else(|| target.get("description"))
                .and_then(Json::as_str)
                .map(first_line)
                .unwrap_or_default();
            let info = SettingInfo {
                kind: self.kind(sub),
                unit: unit_of(&key, sub),
                default: self.default_of(&key, sub),
                doc,
                key,
            };
            out.push(info);
        }
    }
}

fn walk_schema(schema: &schemars::Schema, defaults: Option<toml::Table>) -> Vec<SettingInfo> {
    let value = schema.as_value();
    let w = Walker {
        defs: schema_defs(value),
        defaults,
    };
    let mut out = Vec::new();
    w.walk("", value, &mut out);
    out
}

/// Every key of the closed-loop sections: the profile keys, then every field of
/// [`RunSetup`] with the default settings' values (built from the schema once per process).
pub fn closed_loop_settings() -> Vec<SettingInfo> {
    static KEYS: std::sync::OnceLock<Vec<SettingInfo>> = std::sync::OnceLock::new();
    KEYS.get_or_init(build_closed_loop_settings).clone()
}

fn build_closed_loop_settings() -> Vec<SettingInfo> {
    let mut out: Vec<SettingInfo> = PROFILE_KEYS
        .iter()
        .map(|p| SettingInfo {
            key: p.key.to_string(),
            kind: p.names.join(" | "),
            unit: String::new(),
            default: p.default.to_string(),
            doc: p.doc.to_string(),
        })
        .collect();
    let schema = schemars::schema_for!(RunSetup);
    out.extend(walk_schema(
        &schema,
        Some(setup_to_table(&RunSetup::default())),
    ));
    out
}

/// Every key of the scenario's own sections (`name`, `description`, `road.*`, `profile.*`,
/// `sampling.*`, `target.*`).
pub fn scenario_settings() -> Vec<SettingInfo> {
    static KEYS: std::sync::OnceLock<Vec<SettingInfo>> = std::sync::OnceLock::new();
    KEYS.get_or_init(|| walk_schema(&schemars::schema_for!(Scenario), None))
        .clone()
}

/// Every settable key: the scenario's sections, then the closed-loop sections.
///
/// ```
/// let keys = sttrack_io::settings::all_settings();
/// let latency = keys.iter().find(|k| k.key == "simulation.localisation.latency_s").unwrap();
/// assert_eq!((latency.unit.as_str(), latency.default.as_str()), ("s", "0.0"));
/// assert!(keys.iter().any(|k| k.key == "profile.desired_speed"));
/// ```
pub fn all_settings() -> Vec<SettingInfo> {
    let mut v = scenario_settings();
    v.extend(closed_loop_settings());
    v
}

/// The valid keys nearest to `key` (edit distance, then a shared last segment), best first,
/// at most three.
pub fn nearest_keys(key: &str) -> Vec<String> {
    let keys = all_settings();
    let last = key.rsplit('.').next().unwrap_or(key);
    let mut scored: Vec<(usize, String)> = keys
        .into_iter()
        .map(|k| {
            let mut d = strsim::levenshtein(key, &k.key);
            let klast = k.key.rsplit('.').next().unwrap_or(&k.key);
            if klast == last {
                d = d.min(3);
            }
            (d, k.key)
        })
        .filter(|(d, k)| *d <= 3.max(k.len() / 3))
        .collect();
    scored.sort();
    scored.into_iter().take(3).map(|(_, k)| k).collect()
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The settings as the Markdown page `docs/src/settings.md` (one table per section).
pub fn settings_markdown(keys: &[SettingInfo]) -> String {
    let mut out = String::from(
        "# Settings reference\n\n\
         Every settable key of a scenario file, `--set KEY=VALUE`, sweep grids and `run.json`, \
         generated by `sttrack settings --format markdown` (a test checks this page against it). \
         Numeric fields with a unit suffix also take a quantity with a unit \
         (`simulation.localisation.latency_s=50ms`); short forms such as `seed`, `dt`, \
         `comp.t_omega`, `lqr.r`, `localisation` are listed by `sttrack settings --aliases`.\n",
    );
    let mut section = "";
    for k in keys {
        let s = k.key.split('.').next().unwrap_or("");
        if s != section {
            section = s;
            out.push_str(&format!(
                "\n## `{s}`\n\n| key | type | unit | default | meaning |\n|---|---|---|---|---|\n"
            ));
        }
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            k.key,
            md_cell(&k.kind),
            k.unit,
            if k.default.is_empty() {
                String::new()
            } else {
                format!("`{}`", md_cell(&k.default))
            },
            md_cell(&k.doc)
        ));
    }
    out
}
