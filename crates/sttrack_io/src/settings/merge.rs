//! Turning dotted keys and text values into a checked [`RunSetup`]: profiles first, then
//! every field onto the profile's values, typed by the field it lands on.

use super::{PROFILE_KEYS, SettingsError, canonical_key, is_closed_loop, nearest_keys};
use crate::quantity::{
    ACCEL_UNITS, DURATION_UNITS, JERK_UNITS, LENGTH_UNITS, SPEED_UNITS, Units, parse_quantity,
};
use crate::scenario::set_value;
use sttrack::closed_loop::{Presets, RunSetup};
use sttrack::control::ControllerConfig;
use toml::Value;

/// Every leaf of `table` as `(dotted key, value)`, in the table's order; arrays are leaves.
pub fn flatten(table: &toml::Table) -> Vec<(String, Value)> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                Value::Table(inner) => walk(&key, inner, out),
                other => out.push((key, other.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out
}

/// Rewrites the `vehicle`, `controller` and `simulation` tables of a scenario table with
/// canonical keys (`[simulation] localisation = "real-vehicle"` becomes
/// `simulation.localisation.profile`), so that later overrides of profiles and fields never
/// collide. Other sections are left as they are.
pub fn normalise_sections(table: &mut toml::Table) -> Result<(), SettingsError> {
    let mut pairs = Vec::new();
    for section in super::CLOSED_LOOP_SECTIONS {
        match table.remove(section) {
            None => {}
            Some(Value::Table(t)) => {
                for (k, v) in flatten(&t) {
                    pairs.push((canonical_key(&format!("{section}.{k}")), v));
                }
            }
            Some(other) => pairs.push((canonical_key(section), other)),
        }
    }
    for (k, v) in pairs {
        set_value(table, &k, v).map_err(|message| SettingsError::BadValue {
            key: k.clone(),
            value: String::new(),
            expected: message,
        })?;
    }
    Ok(())
}

/// The settings as a TOML table with every field (`vehicle`, `controller`, `simulation`) and
/// the profile keys.
pub fn setup_to_table(setup: &RunSetup) -> toml::Table {
    let mut t = match Value::try_from(setup) {
        Ok(Value::Table(t)) => t,
        // the settings types serialise to tables of plain values; nothing else can come out
        _ => toml::Table::new(),
    };
    let p = &setup.presets;
    for (key, name) in [
        (PROFILE_KEYS[0].key, &p.vehicle),
        (PROFILE_KEYS[1].key, &p.controller),
        (PROFILE_KEYS[2].key, &p.model),
        (PROFILE_KEYS[3].key, &p.localisation),
    ] {
        // the sections exist (serialised above), so the path is always settable
        let _ = set_value(&mut t, key, Value::String(name.clone()));
    }
    t
}

/// Resolves the closed-loop sections of `sections` (a table with optional `vehicle`,
/// `controller` and `simulation` tables; other keys are ignored) into a checked
/// [`RunSetup`]: profile keys first, then every field onto the profile's value, each value
/// typed by the field it replaces (integers for floats, quantities with units by the key's
/// suffix, `"1,0,1,0"` for arrays), then [`RunSetup::validate`]. The controller's model
/// (`controller.model.*`) starts, unless `controller.model.preset` names a vehicle preset, as
/// a copy of the plant after every `vehicle.*` field; its own fields apply after that.
pub fn resolve(sections: &toml::Table) -> Result<RunSetup, SettingsError> {
    let mut pairs = Vec::new();
    for section in super::CLOSED_LOOP_SECTIONS {
        match sections.get(section) {
            None => {}
            Some(Value::Table(t)) => {
                for (k, v) in flatten(t) {
                    pairs.push((canonical_key(&format!("{section}.{k}")), v));
                }
            }
            Some(other) => pairs.push((canonical_key(section), other.clone())),
        }
    }
    let mut presets = Presets::default();
    let mut fields = Vec::new();
    for (k, v) in pairs {
        let slot = match k.as_str() {
            "vehicle.preset" => &mut presets.vehicle,
            "controller.name" => &mut presets.controller,
            "controller.model.preset" => &mut presets.model,
            "simulation.localisation.profile" => &mut presets.localisation,
            _ => {
                fields.push((k, v));
                continue;
            }
        };
        *slot = match v {
            Value::String(s) => s,
            other => {
                return Err(SettingsError::BadValue {
                    key: k.clone(),
                    value: other.to_string(),
                    expected: profile_names(&k),
                });
            }
        };
    }
    let base =
        RunSetup::from_presets(&presets).map_err(|e| SettingsError::Invalid(e.to_string()))?;
    let mut table = setup_to_table(&base);
    let (model_fields, fields): (Vec<_>, Vec<_>) = fields
        .into_iter()
        .partition(|(k, _)| k.starts_with(MODEL_PREFIX));
    for (k, v) in &fields {
        apply_field(&mut table, k, v)?;
    }
    if base.model.is_none() {
        copy_plant_to_model(&mut table);
    }
    if !fields.iter().any(|(k, _)| k == NOMINAL_LATENCY) {
        // the controller is told the localisation's latency after its overrides
        if let Some(l) = table
            .get("simulation")
            .and_then(|s| s.get("localisation"))
            .and_then(|l| l.get("latency_s"))
            .cloned()
        {
            apply_field(&mut table, NOMINAL_LATENCY, &l)?;
        }
    }
    for (k, v) in &model_fields {
        apply_field(&mut table, k, v)?;
    }
    for p in PROFILE_KEYS {
        remove_path(&mut table, p.key);
    }
    check_controller_section(&table)?;
    let de = Value::Table(table);
    let mut setup: RunSetup = serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        SettingsError::BadValue {
            key,
            value: String::new(),
            expected: one_line(&e.into_inner().to_string()),
        }
    })?;
    setup.presets = presets;
    setup
        .validate()
        .map_err(|e| SettingsError::Invalid(e.to_string()))?;
    Ok(setup)
}

/// Reads the `controller` table without its `model` as a [`ControllerConfig`], so that a bad
/// value names its key (the serialised form flattens the configuration beside the model, and
/// a flattened field's error carries only the section's name).
fn check_controller_section(table: &toml::Table) -> Result<(), SettingsError> {
    let Some(Value::Table(c)) = table.get("controller") else {
        return Ok(());
    };
    let mut c = c.clone();
    c.remove("model");
    serde_path_to_error::deserialize::<_, ControllerConfig>(Value::Table(c))
        .map(|_| ())
        .map_err(|e| SettingsError::BadValue {
            key: format!("controller.{}", e.path()),
            value: String::new(),
            expected: one_line(&e.into_inner().to_string()),
        })
}

/// The latency the controller is told (default: the localisation's).
const NOMINAL_LATENCY: &str = "controller.nominal_latency_s";

/// The prefix of the controller's model keys.
const MODEL_PREFIX: &str = "controller.model.";

/// Replaces the `controller.model` table by a copy of the `vehicle` table (the plant after its
/// overrides), keeping the model's profile key.
fn copy_plant_to_model(table: &mut toml::Table) {
    let Some(plant) = table.get("vehicle").cloned() else {
        return;
    };
    if let Some(Value::Table(c)) = table.get_mut("controller") {
        let preset = c.get("model").and_then(|m| m.get("preset")).cloned();
        let mut model = plant;
        if let (Value::Table(m), Some(p)) = (&mut model, preset) {
            // the vehicle table carries its own profile key `preset`: the model's replaces it
            m.insert("preset".into(), p);
        }
        c.insert("model".into(), model);
    }
}

fn profile_names(key: &str) -> String {
    PROFILE_KEYS.iter().find(|p| p.key == key).map_or_else(
        || "a name".to_string(),
        |p| format!("one of {}", p.names.join(", ")),
    )
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn remove_path(table: &mut toml::Table, key: &str) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let Some(last) = parts.pop() else { return };
    let mut cur = table;
    for seg in parts {
        match cur.get_mut(seg) {
            Some(Value::Table(t)) => cur = t,
            _ => return,
        }
    }
    cur.remove(last);
}

fn unknown(key: &str) -> SettingsError {
    SettingsError::UnknownKey {
        key: key.to_string(),
        nearest: nearest_keys(key),
    }
}

/// Sets the existing leaf at `key` of the fully populated settings table to `v`, typed like
/// the value it replaces; a key that names no field is [`SettingsError::UnknownKey`].
fn apply_field(table: &mut toml::Table, key: &str, v: &Value) -> Result<(), SettingsError> {
    if !is_closed_loop(key) {
        return Err(unknown(key));
    }
    let mut cur: &mut Value = {
        let first = key.split('.').next().unwrap_or(key);
        table.get_mut(first).ok_or_else(|| unknown(key))?
    };
    for seg in key.split('.').skip(1) {
        cur = match cur {
            Value::Table(t) => t.get_mut(seg).ok_or_else(|| unknown(key))?,
            Value::Array(a) => {
                let i: usize = seg.parse().map_err(|_| unknown(key))?;
                a.get_mut(i).ok_or_else(|| unknown(key))?
            }
            _ => return Err(unknown(key)),
        };
    }
    *cur = coerce(key, cur, v)?;
    Ok(())
}

/// The unit table of a numeric field, from its name's suffix.
fn units_of(key: &str) -> Option<(Units, &'static str)> {
    let last = key.rsplit('.').next().unwrap_or(key);
    [
        ("_mps2", ACCEL_UNITS, "acceleration"),
        ("_mps3", JERK_UNITS, "jerk"),
        ("_mps", SPEED_UNITS, "speed"),
        ("_s", DURATION_UNITS, "duration"),
        ("_m", LENGTH_UNITS, "length"),
    ]
    .into_iter()
    .find(|(suffix, _, _)| last.ends_with(suffix))
    .map(|(_, u, what)| (u, what))
}

fn bad(key: &str, v: &Value, expected: &str) -> SettingsError {
    let value = match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    SettingsError::BadValue {
        key: key.to_string(),
        value,
        expected: expected.to_string(),
    }
}

fn coerce(key: &str, old: &Value, v: &Value) -> Result<Value, SettingsError> {
    match (old, v) {
        (Value::Float(_), Value::Float(x)) => Ok(Value::Float(*x)),
        #[allow(clippy::cast_precision_loss)]
        (Value::Float(_), Value::Integer(i)) => Ok(Value::Float(*i as f64)),
        (Value::Float(_), Value::String(s)) => {
            let parsed = match units_of(key) {
                Some((units, what)) => parse_quantity(s, units, what).map_err(|_| {
                    let names: Vec<&str> = units
                        .iter()
                        .map(|(u, _)| *u)
                        .filter(|u| !u.is_empty())
                        .collect();
                    format!(
                        "a {what} (a number, with an optional unit: {})",
                        names.join(", ")
                    )
                }),
                None => s.trim().parse::<f64>().map_err(|_| "a number".to_string()),
            };
            parsed.map(Value::Float).map_err(|e| bad(key, v, &e))
        }
        (Value::Integer(_), Value::Integer(i)) if *i >= 0 => Ok(Value::Integer(*i)),
        (Value::Integer(_), _) => Err(bad(key, v, "a non-negative integer")),
        (Value::Boolean(_), Value::Boolean(b)) => Ok(Value::Boolean(*b)),
        (Value::Boolean(_), Value::String(s)) => match s.trim() {
            "true" | "on" | "yes" => Ok(Value::Boolean(true)),
            "false" | "off" | "no" => Ok(Value::Boolean(false)),
            _ => Err(bad(key, v, "true or false")),
        },
        (Value::String(_), Value::String(s)) => Ok(Value::String(s.clone())),
        (Value::Array(old), Value::Array(new)) if old.len() == new.len() => old
            .iter()
            .zip(new)
            .map(|(o, n)| coerce(key, o, n))
            .collect::<Result<Vec<_>, _>>()
            .map(Value::Array),
        (Value::Array(old), Value::String(s)) => {
            let parts: Vec<Value> = s
                .split(',')
                .map(|p| crate::scenario::parse_value(p.trim()))
                .collect();
            coerce(key, &Value::Array(old.clone()), &Value::Array(parts))
        }
        (Value::Array(old), _) => Err(bad(
            key,
            v,
            &format!("{} comma-separated numbers", old.len()),
        )),
        (Value::Float(_), _) => Err(bad(key, v, "a number")),
        (Value::Boolean(_), _) => Err(bad(key, v, "true or false")),
        (Value::String(_), _) => Err(bad(key, v, "a name")),
        _ => Err(bad(key, v, "a value of the field's type")),
    }
}

/// Resolves `key=value` overrides (text values, as on the command line; short forms allowed)
/// on top of the defaults, in order: the same rules as [`resolve`].
///
/// ```
/// let s = sttrack_io::settings::resolve_overrides([("lqr.r", "20"), ("vehicle", "bmw320i")]).unwrap();
/// assert_eq!((s.controller.lqr.r, s.vehicle.mass_kg), (20.0, 1093.0));
/// assert!(sttrack_io::settings::resolve_overrides([("lqr.rr", "1")]).is_err());
/// ```
pub fn resolve_overrides<'a>(
    pairs: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Result<RunSetup, SettingsError> {
    let mut table = toml::Table::new();
    for (k, v) in pairs {
        let key = canonical_key(k);
        if !is_closed_loop(&key) {
            return Err(unknown(&key));
        }
        set_value(
            &mut table,
            &key,
            typed_value(&key, crate::scenario::parse_value(v)),
        )
        .map_err(|message| SettingsError::BadValue {
            key: key.clone(),
            value: v.to_string(),
            expected: message,
        })?;
    }
    resolve(&table)
}

/// A value read from text, made an array when the key names an array field and the text is
/// a comma-separated list (`controller.lqr.q = "1,0,1,0"`), so that a later element override
/// (`controller.lqr.q.3`) indexes it.
pub fn typed_value(key: &str, v: Value) -> Value {
    match v {
        Value::String(s)
            if s.contains(',')
                && super::closed_loop_settings()
                    .iter()
                    .any(|k| k.key == key && k.kind.starts_with("array")) =>
        {
            Value::Array(
                s.split(',')
                    .map(|p| crate::scenario::parse_value(p.trim()))
                    .collect(),
            )
        }
        other => other,
    }
}

/// The settings as flat `(canonical key, JSON value)` pairs, profile keys included, for
/// `run.json` (infinite values as the strings `"inf"` / `"-inf"`).
pub fn setup_to_json(setup: &RunSetup) -> serde_json::Map<String, serde_json::Value> {
    use serde_json::Value as J;
    fn json(v: &Value) -> J {
        match v {
            Value::String(s) => J::String(s.clone()),
            Value::Integer(i) => J::from(*i),
            Value::Float(f) if f.is_finite() => J::from(*f),
            Value::Float(f) => J::String(if *f > 0.0 { "inf" } else { "-inf" }.into()),
            Value::Boolean(b) => J::Bool(*b),
            Value::Array(a) => J::Array(a.iter().map(json).collect()),
            other => J::String(other.to_string()),
        }
    }
    flatten(&setup_to_table(setup))
        .into_iter()
        .map(|(k, v)| (k, json(&v)))
        .collect()
}
