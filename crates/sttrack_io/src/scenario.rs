//! Scenario files (TOML): the road, the speed profile with its noise and seed, the sampling of
//! the target — and, added by the closed-loop commands, the `vehicle`, `controller` and
//! `simulation` sections (one field each on [`Scenario`]).
//!
//! Every section rejects unknown fields. Quantities accept a plain number in SI units or a
//! string with a unit suffix: speeds `"100km/h"`, `"27.8m/s"`, `"30mph"`; accelerations
//! `"1.5m/s2"`, `"0.2g"`; jerks `"1m/s3"`; lengths `"1.5km"`, `"0.5m"`; durations `"10ms"`, `"4s"`;
//! fractions `"2%"`. The full field reference is `docs/scenarios.md`.
//!
//! Scenarios are named by a file path or by the name of a built-in ([`BUILTINS`], the paper's
//! experiments, embedded in the binary so they work from any directory). Before parsing,
//! [`ScenarioSource::set`] applies `key=value` overrides with dotted key paths
//! (`profile.noise.seed=8`, `road.elements.1.length=50`) to the TOML table; the value is read as
//! a TOML value (`8`, `0.02`, `true`, `"x"`, `[1, 2]`) or, failing that, as a string
//! (`100km/h`), and a key the schema does not know is an error naming it.
//!
//! ```
//! use sttrack_io::scenario::ScenarioSource;
//! let mut src = ScenarioSource::open("straight_20").unwrap();
//! src.set("profile.desired_speed", "25km/h").unwrap();
//! let scenario = src.parse().unwrap();
//! assert!((scenario.profile.desired_speed - 25.0 / 3.6).abs() < 1e-12);
//! let (road, target) = scenario.plan_target(src.base_dir()).unwrap();
//! assert_eq!(target.samples().last().unwrap().s, Some(200.0));
//! # let _ = road;
//! assert!(src.set("profile.desired_sped", "1").is_ok()); // checked when parsing:
//! assert!(src.parse().unwrap_err().to_string().contains("profile.desired_sped"));
//! ```

use crate::road::{RoadError, RoadFormat, RoadOptions};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};
use sttrack::planning::{
    self, DecelStart, PlanError, PlanSettings, Sampling, SpeedNoise, SpeedZone,
};
use sttrack::road::{Alignment, AlignmentError, ElementSpec};
use sttrack::trajectory::Trajectory;
use thiserror::Error;

/// A built-in scenario: name, one-line description and the TOML text.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// Name, as given to `--scenario`.
    pub name: &'static str,
    /// The TOML text.
    pub text: &'static str,
}

macro_rules! builtin {
    ($name:literal) => {
        Builtin {
            name: $name,
            text: include_str!(concat!("../../../scenarios/paper/", $name, ".toml")),
        }
    };
}

/// The shipped scenarios (`scenarios/paper/*.toml`), embedded.
pub const BUILTINS: &[Builtin] = &[
    builtin!("straight_20"),
    builtin!("straight_25"),
    builtin!("straight_30"),
    builtin!("curve_10"),
    builtin!("curve_12"),
    builtin!("curve_15"),
    builtin!("mix2010"),
    builtin!("mix2512"),
    builtin!("mix3015"),
    builtin!("highway100"),
];

/// A built-in road: name, file name (for the format and error messages) and bytes.
#[derive(Debug, Clone, Copy)]
pub struct BuiltinRoad {
    /// Name, as given to `road.builtin`.
    pub name: &'static str,
    /// File name of the embedded data.
    pub file: &'static str,
    /// What it is.
    pub description: &'static str,
    /// The file's bytes.
    pub bytes: &'static [u8],
}

/// The embedded roads.
pub const BUILTIN_ROADS: &[BuiltinRoad] = &[BuiltinRoad {
    name: "m1k",
    file: "M1K-0312.JD",
    description: "M1K main line of a real expressway design (PI table, K0+000..K18+645; SmartRoadBridgePy, MIT)",
    bytes: include_bytes!("../tests/fixtures/cn_alignment_srbpy/M1K-0312.JD"),
}];

/// Why a scenario could not be read or planned. Each message names the scenario.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Neither a file nor a built-in.
    #[error("`{name}` is neither a scenario file nor a built-in scenario (built-ins: {known})")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The built-in names.
        known: String,
    },
    /// TOML syntax or schema error.
    #[error("{file}: {message}")]
    Parse {
        /// The scenario.
        file: String,
        /// What was wrong.
        message: String,
    },
    /// A malformed `key=value` override.
    #[error("--set `{arg}`: {message}")]
    BadSet {
        /// The override.
        arg: String,
        /// What was wrong.
        message: String,
    },
    /// An override names a key the schema does not know.
    #[error("{file}: --set `{key}`: unknown key ({message})")]
    UnknownKey {
        /// The scenario.
        file: String,
        /// The dotted key.
        key: String,
        /// The schema's complaint.
        message: String,
    },
    /// An inconsistent section.
    #[error("{file}: {message}")]
    Invalid {
        /// The scenario.
        file: String,
        /// What is inconsistent and what was expected.
        message: String,
    },
    /// The road could not be read.
    #[error("{file}: road: {source}")]
    Road {
        /// The scenario.
        file: String,
        /// The cause.
        #[source]
        source: RoadError,
    },
    /// The inline road or its station range is invalid.
    #[error("{file}: road: {source}")]
    Geometry {
        /// The scenario.
        file: String,
        /// The cause.
        #[source]
        source: AlignmentError,
    },
    /// The target could not be planned.
    #[error("{file}: profile: {source}")]
    Plan {
        /// The scenario.
        file: String,
        /// The cause.
        #[source]
        source: PlanError,
    },
}

// ---------------------------------------------------------------------------------------------
// quantities with units

/// The unit table of a quantity kind: accepted suffixes and their factors to SI.
type Units = &'static [(&'static str, f64)];

/// Speeds: m/s.
pub const SPEED_UNITS: Units = &[
    ("m/s", 1.0),
    ("km/h", 1.0 / 3.6),
    ("kph", 1.0 / 3.6),
    ("kmh", 1.0 / 3.6),
    ("mph", 0.44704),
];
/// Accelerations: m/s².
pub const ACCEL_UNITS: Units = &[
    ("m/s2", 1.0),
    ("m/s^2", 1.0),
    ("m/s²", 1.0),
    ("g", 9.806_65),
];
/// Jerks: m/s³.
pub const JERK_UNITS: Units = &[("m/s3", 1.0), ("m/s^3", 1.0), ("m/s³", 1.0)];
/// Lengths: m.
pub const LENGTH_UNITS: Units = &[("m", 1.0), ("km", 1000.0), ("cm", 0.01), ("mm", 0.001)];
/// Durations: s.
pub const DURATION_UNITS: Units = &[("s", 1.0), ("ms", 0.001), ("min", 60.0)];
/// Dimensionless fractions.
pub const FRACTION_UNITS: Units = &[("", 1.0), ("%", 0.01)];

/// Parses `"100km/h"`-style text with the unit table `units` (a bare number is SI).
pub fn parse_quantity(text: &str, units: Units, what: &str) -> Result<f64, String> {
    let s = text.trim();
    let split = s
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '-'
                || c == '+'
                || ((c == 'e' || c == 'E')
                    && i > 0
                    && s[i + 1..]
                        .starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+')))
        })
        .map_or(s.len(), |(i, _)| i);
    let (num, unit) = s.split_at(split);
    let names: Vec<&str> = units
        .iter()
        .map(|(u, _)| *u)
        .filter(|u| !u.is_empty())
        .collect();
    let value: f64 = num.parse().map_err(|_| {
        format!(
            "`{text}` is not a {what} (expected a number with an optional unit: {})",
            names.join(", ")
        )
    })?;
    if !value.is_finite() {
        return Err(format!("`{text}` is not a finite {what}"));
    }
    let unit = unit.trim();
    if unit.is_empty() {
        return Ok(value);
    }
    units
        .iter()
        .find(|(u, _)| u.eq_ignore_ascii_case(unit))
        .map(|(_, f)| value * f)
        .ok_or_else(|| {
            format!(
                "`{text}`: unknown {what} unit `{unit}` (expected one of {})",
                names.join(", ")
            )
        })
}

struct QuantityVisitor {
    units: Units,
    what: &'static str,
    allow_none: bool,
}

impl serde::de::Visitor<'_> for QuantityVisitor {
    type Value = Option<f64>;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "a {} (a number or a string such as \"1.5{}\"",
            self.what,
            { self.units.first().map_or("", |u| u.0) }
        )?;
        if self.allow_none {
            f.write_str(", or \"none\"")?;
        }
        f.write_str(")")
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(Some(v))
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
        #[allow(clippy::cast_precision_loss)]
        Ok(Some(v as f64))
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
        #[allow(clippy::cast_precision_loss)]
        Ok(Some(v as f64))
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
        if self.allow_none && v.trim().eq_ignore_ascii_case("none") {
            return Ok(None);
        }
        parse_quantity(v, self.units, self.what)
            .map(Some)
            .map_err(E::custom)
    }
}

fn quantity<'de, D: Deserializer<'de>>(
    d: D,
    units: Units,
    what: &'static str,
) -> Result<f64, D::Error> {
    d.deserialize_any(QuantityVisitor {
        units,
        what,
        allow_none: false,
    })?
    .ok_or_else(|| serde::de::Error::custom(format!("a {what} is required")))
}

fn opt_quantity<'de, D: Deserializer<'de>>(
    d: D,
    units: Units,
    what: &'static str,
) -> Result<Option<f64>, D::Error> {
    d.deserialize_any(QuantityVisitor {
        units,
        what,
        allow_none: true,
    })
}

macro_rules! quantity_fns {
    ($req:ident, $opt:ident, $units:expr, $what:literal) => {
        #[allow(dead_code)]
        fn $req<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
            quantity(d, $units, $what)
        }
        #[allow(dead_code)]
        fn $opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            opt_quantity(d, $units, $what)
        }
    };
}
quantity_fns!(de_speed, de_opt_speed, SPEED_UNITS, "speed");
quantity_fns!(de_accel, de_opt_accel, ACCEL_UNITS, "acceleration");
quantity_fns!(de_jerk, de_opt_jerk, JERK_UNITS, "jerk");
quantity_fns!(de_length, de_opt_length, LENGTH_UNITS, "length");
quantity_fns!(de_duration, de_opt_duration, DURATION_UNITS, "duration");
quantity_fns!(de_fraction, de_opt_fraction, FRACTION_UNITS, "fraction");

// ---------------------------------------------------------------------------------------------
// the schema

/// A scenario: road, speed profile and sampling (plus the closed-loop sections).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (default: the file stem or built-in name).
    #[serde(default)]
    pub name: Option<String>,
    /// One line describing the scenario (shown by `sttrack scenarios`).
    #[serde(default)]
    pub description: String,
    /// The road.
    pub road: RoadSection,
    /// The speed profile of the target.
    #[serde(default)]
    pub profile: ProfileSection,
    /// How the target is sampled.
    #[serde(default)]
    pub sampling: SamplingSection,
    /// `[vehicle]`: `preset` (`default`, `bmw320i`, `lincoln-mkz`, `ideal`) and any vehicle
    /// parameter by its field name (`mass_kg = 1600`, `steer_delay_s = 0.15`); see
    /// [`sttrack::closed_loop::RunSetup::set`] for every key.
    #[serde(default)]
    pub vehicle: Option<toml::Table>,
    /// `[controller]`: `name` (`paper`, `dual-pid`, `speed-pid`, `speed-pid+comp`, `stanley`,
    /// `pure-pursuit`) and settings as nested tables or dotted keys (`comp.t_omega_s = 3`,
    /// `lqr.r = 10`, `station.kp = 0.3`).
    #[serde(default)]
    pub controller: Option<toml::Table>,
    /// `[simulation]`: `dt`, `seed`, `model`, `localisation` (`off` / `real-vehicle`),
    /// `initial.speed_mps`, ... (plain SI numbers).
    #[serde(default)]
    pub simulation: Option<toml::Table>,
}

/// The `--set` short forms of the closed-loop sections: `controller=paper` is
/// `controller.name=paper`, `vehicle=bmw320i` is `vehicle.preset=bmw320i`, `seed=7` is
/// `simulation.seed=7`, `comp.t_omega=2.5` is `controller.comp.t_omega=2.5` (likewise `lqr.*`,
/// `stanley.*`, `pure_pursuit.*`, `station.*`, `speed.*`), `dt`, `model`, `localisation` and
/// `initial.*` go to `simulation`. Other keys are returned unchanged.
pub fn resolve_alias(key: &str) -> String {
    let k = key.trim();
    match k {
        "controller" => return "controller.name".into(),
        "vehicle" => return "vehicle.preset".into(),
        "seed" | "dt" | "model" | "localisation" | "max_lateral_error_m" | "max_substep_s" => {
            return format!("simulation.{k}");
        }
        _ => {}
    }
    let first = k.split('.').next().unwrap_or(k);
    match first {
        "comp" | "lqr" | "stanley" | "pure_pursuit" | "station" | "speed" | "station_loop"
        | "feedforward_gain" => format!("controller.{k}"),
        "initial" => format!("simulation.{k}"),
        _ => k.to_string(),
    }
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, String)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            toml::Value::String(s) => out.push((key, s.clone())),
            toml::Value::Array(a) => out.push((
                key,
                a.iter()
                    .map(|x| match x {
                        toml::Value::String(s) => s.clone(),
                        other => other.to_string(),
                    })
                    .collect::<Vec<_>>()
                    .join(","),
            )),
            other => out.push((key, other.to_string())),
        }
    }
}

impl Scenario {
    /// The closed-loop setup of the `vehicle`, `controller` and `simulation` sections on top of
    /// the defaults (default car, `paper`, 0.01 s). Names (`preset`, `name`, `localisation`)
    /// are applied before the fields, so their order in the file does not matter. Every value
    /// is checked, so a bad field fails here, before anything runs.
    pub fn run_setup(&self) -> Result<sttrack::closed_loop::RunSetup, ScenarioError> {
        let file = self.display_name("scenario").to_string();
        let mut pairs: Vec<(String, String)> = Vec::new();
        let mut names: Vec<(String, String)> = Vec::new();
        let sections = [
            ("vehicle", &self.vehicle),
            ("controller", &self.controller),
            ("simulation", &self.simulation),
        ];
        for (section, table) in sections {
            let Some(t) = table else { continue };
            let mut flat = Vec::new();
            flatten("", t, &mut flat);
            for (k, v) in flat {
                match (section, k.as_str()) {
                    ("vehicle", "preset") => names.push(("vehicle".into(), v)),
                    ("vehicle", _) => pairs.push((format!("vehicle.{k}"), v)),
                    ("controller", "name") => names.push(("controller".into(), v)),
                    ("simulation", "localisation") => names.push((k, v)),
                    _ => pairs.push((k, v)),
                }
            }
        }
        let mut setup = sttrack::closed_loop::RunSetup::default();
        for (k, v) in names.iter().chain(pairs.iter()) {
            setup.set(k, v).map_err(|e| ScenarioError::Invalid {
                file: file.clone(),
                message: e.to_string(),
            })?;
        }
        setup.validate().map_err(|e| ScenarioError::Invalid {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Ok(setup)
    }
}

/// `[road]`: exactly one of `builtin`, `file` or `elements`, optionally cut to a station range.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSection {
    /// Name of an embedded road ([`BUILTIN_ROADS`], e.g. `"m1k"`).
    #[serde(default)]
    pub builtin: Option<String>,
    /// A road file (.JD, .ICD, LandXML, OpenDRIVE, path CSV), relative to the scenario file.
    #[serde(default)]
    pub file: Option<String>,
    /// The file's format when the extension does not tell (`jd`, `icd`, `landxml`, `xodr`, `csv`).
    #[serde(default)]
    pub format: Option<RoadFormat>,
    /// OpenDRIVE road id or LandXML alignment name.
    #[serde(default)]
    pub road: Option<String>,
    /// OpenDRIVE lane id whose centre line to follow (positive left).
    #[serde(default)]
    pub lane: Option<i32>,
    /// OpenDRIVE route: road ids in travel order.
    #[serde(default)]
    pub route: Option<Vec<String>>,
    /// Inline elements chained from the start pose (`{ kind = "line", length = 200.0 }`,
    /// `{ kind = "arc", length, curvature }`, `{ kind = "clothoid", length, curvature_start,
    /// curvature_end }`; curvature 1/m, positive left).
    #[serde(default)]
    pub elements: Option<Vec<ElementSpec>>,
    /// Inline road: start east, m.
    #[serde(default)]
    pub start_x: f64,
    /// Inline road: start north, m.
    #[serde(default)]
    pub start_y: f64,
    /// Inline road: start heading, degrees counter-clockwise from east.
    #[serde(default)]
    pub start_heading_deg: f64,
    /// Inline road: station of the start, m.
    #[serde(default)]
    pub start_station: f64,
    /// Keep only the stretch from this absolute station, m.
    #[serde(default, deserialize_with = "de_opt_length")]
    pub from_station: Option<f64>,
    /// Keep only the stretch up to this absolute station, m.
    #[serde(default, deserialize_with = "de_opt_length")]
    pub to_station: Option<f64>,
}

/// `[profile]`: the speed profile ([`PlanSettings`] with unit-suffixed quantities).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProfileSection {
    /// Speed at the start, m/s (default 0).
    #[serde(deserialize_with = "de_speed")]
    pub initial_speed: f64,
    /// Desired cruising speed, m/s (default 100 km/h).
    #[serde(deserialize_with = "de_speed")]
    pub desired_speed: f64,
    /// Speed at the end, m/s (default 0).
    #[serde(deserialize_with = "de_speed")]
    pub final_speed: f64,
    /// Largest acceleration, m/s² (default 1).
    #[serde(deserialize_with = "de_accel")]
    pub max_accel: f64,
    /// Largest deceleration magnitude, m/s² (default 1).
    #[serde(deserialize_with = "de_accel")]
    pub max_decel: f64,
    /// Largest jerk, m/s³, or `"none"` (default 1).
    #[serde(deserialize_with = "de_opt_jerk")]
    pub max_jerk: Option<f64>,
    /// Largest lateral acceleration, m/s², or `"none"` (default 2).
    #[serde(deserialize_with = "de_opt_accel")]
    pub max_lateral_accel: Option<f64>,
    /// Smallest acceptable curve speed, m/s (default 0.5).
    #[serde(deserialize_with = "de_speed")]
    pub min_curve_speed: f64,
    /// `"auto"` or the absolute station where the final deceleration starts, m.
    pub decel_start: DecelStartField,
    /// Station grid spacing, m (default 0.5).
    #[serde(deserialize_with = "de_length")]
    pub grid_step: f64,
    /// Station ranges with lower speed limits.
    pub zones: Vec<ZoneSection>,
    /// The random speed error; absent = none.
    pub noise: Option<NoiseSection>,
}

impl Default for ProfileSection {
    fn default() -> Self {
        let p = PlanSettings::default();
        Self {
            initial_speed: p.initial_speed,
            desired_speed: p.desired_speed,
            final_speed: p.final_speed,
            max_accel: p.max_accel,
            max_decel: p.max_decel,
            max_jerk: p.max_jerk,
            max_lateral_accel: p.max_lateral_accel,
            min_curve_speed: p.min_curve_speed,
            decel_start: DecelStartField::Auto,
            grid_step: p.grid_step_m,
            zones: Vec::new(),
            noise: None,
        }
    }
}

/// `decel_start = "auto"` or a station.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DecelStartField {
    /// As late as possible.
    #[default]
    Auto,
    /// At this absolute station, m.
    Station(f64),
}

impl Serialize for DecelStartField {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            DecelStartField::Auto => s.serialize_str("auto"),
            DecelStartField::Station(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for DecelStartField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = DecelStartField;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"auto\" or a station in m")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(DecelStartField::Station(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                #[allow(clippy::cast_precision_loss)]
                Ok(DecelStartField::Station(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                #[allow(clippy::cast_precision_loss)]
                Ok(DecelStartField::Station(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                if v.trim().eq_ignore_ascii_case("auto") {
                    Ok(DecelStartField::Auto)
                } else {
                    parse_quantity(v, LENGTH_UNITS, "station")
                        .map(DecelStartField::Station)
                        .map_err(E::custom)
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[[profile.zones]]`: a station range with a lower speed limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneSection {
    /// First absolute station, m.
    #[serde(deserialize_with = "de_length")]
    pub from_station: f64,
    /// Last absolute station, m.
    #[serde(deserialize_with = "de_length")]
    pub to_station: f64,
    /// Speed limit inside, m/s.
    #[serde(deserialize_with = "de_speed")]
    pub max_speed: f64,
}

/// `[profile.noise]`: the seeded band-limited relative speed error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSection {
    /// Largest relative error (default 0.02 = `"2%"`).
    #[serde(deserialize_with = "de_fraction")]
    pub amplitude: f64,
    /// Correlation time, s (default 4).
    #[serde(deserialize_with = "de_duration")]
    pub correlation_time: f64,
    /// Seed (default 7).
    pub seed: u64,
}

impl Default for NoiseSection {
    fn default() -> Self {
        let n = SpeedNoise::default();
        Self {
            amplitude: n.amplitude,
            correlation_time: n.correlation_time_s,
            seed: n.seed,
        }
    }
}

/// `[sampling]`: `dt` (s, default 0.01) or `spacing` (m), not both.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSection {
    /// Time step, s.
    #[serde(default, deserialize_with = "de_opt_duration")]
    pub dt: Option<f64>,
    /// Spacing along the path, m.
    #[serde(default, deserialize_with = "de_opt_length")]
    pub spacing: Option<f64>,
}

impl ProfileSection {
    /// The planner settings.
    pub fn plan_settings(&self) -> PlanSettings {
        PlanSettings {
            initial_speed: self.initial_speed,
            desired_speed: self.desired_speed,
            final_speed: self.final_speed,
            max_accel: self.max_accel,
            max_decel: self.max_decel,
            max_jerk: self.max_jerk,
            max_lateral_accel: self.max_lateral_accel,
            min_curve_speed: self.min_curve_speed,
            decel_start: match self.decel_start {
                DecelStartField::Auto => DecelStart::Auto,
                DecelStartField::Station(s) => DecelStart::Station(s),
            },
            zones: self
                .zones
                .iter()
                .map(|z| SpeedZone {
                    from_station: z.from_station,
                    to_station: z.to_station,
                    max_speed: z.max_speed,
                })
                .collect(),
            noise: self.noise.map(|n| SpeedNoise {
                amplitude: n.amplitude,
                correlation_time_s: n.correlation_time,
                seed: n.seed,
            }),
            grid_step_m: self.grid_step,
        }
    }
}

impl SamplingSection {
    /// The sampling; an error message when both `dt` and `spacing` are given.
    pub fn sampling(&self) -> Result<Sampling, String> {
        match (self.dt, self.spacing) {
            (Some(_), Some(_)) => Err("[sampling]: give `dt` or `spacing`, not both".into()),
            (None, Some(spacing)) => Ok(Sampling::Distance { spacing }),
            (Some(dt), None) => Ok(Sampling::Time { dt }),
            (None, None) => Ok(Sampling::default()),
        }
    }
}

/// Loads the road of a `[road]` section; `base_dir` resolves relative file names; `scenario`
/// names the scenario in errors.
pub fn load_road_section(
    road: &RoadSection,
    base_dir: Option<&Path>,
    scenario: &str,
) -> Result<Alignment, ScenarioError> {
    let invalid = |message: String| ScenarioError::Invalid {
        file: scenario.to_string(),
        message,
    };
    let given = [
        road.builtin.is_some(),
        road.file.is_some(),
        road.elements.is_some(),
    ]
    .iter()
    .filter(|&&b| b)
    .count();
    if given != 1 {
        return Err(invalid(format!(
            "[road] needs exactly one of `builtin`, `file` or `elements` (got {given})"
        )));
    }
    let opts = RoadOptions {
        format: road.format,
        road: road.road.clone(),
        lane: road.lane,
        route: road.route.clone(),
        from_station: road.from_station,
        to_station: road.to_station,
    };
    let road_err = |source| ScenarioError::Road {
        file: scenario.to_string(),
        source,
    };
    if let Some(name) = &road.builtin {
        let b = BUILTIN_ROADS
            .iter()
            .find(|b| b.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                let known: Vec<&str> = BUILTIN_ROADS.iter().map(|b| b.name).collect();
                invalid(format!(
                    "[road] builtin `{name}` is unknown (known: {})",
                    known.join(", ")
                ))
            })?;
        return crate::road::parse_road(b.bytes, b.file, &opts).map_err(road_err);
    }
    if let Some(file) = &road.file {
        let p = Path::new(file);
        let path: PathBuf = match base_dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p.to_path_buf(),
        };
        return crate::road::load_road(&path, &opts).map_err(road_err);
    }
    let specs = road.elements.as_deref().unwrap_or_default();
    let geo = |source| ScenarioError::Geometry {
        file: scenario.to_string(),
        source,
    };
    let a = Alignment::from_elements(
        road.start_x,
        road.start_y,
        road.start_heading_deg.to_radians(),
        road.start_station,
        specs,
    )
    .map_err(geo)?;
    if road.from_station.is_some() || road.to_station.is_some() {
        use sttrack::road::ReferencePath;
        let from = road.from_station.unwrap_or(a.start_station());
        let to = road.to_station.unwrap_or(a.end_station());
        return a.sub(from, to).map_err(geo);
    }
    Ok(a)
}

impl Scenario {
    /// The name to show: `name` if given, else `fallback`.
    pub fn display_name<'a>(&'a self, fallback: &'a str) -> &'a str {
        self.name.as_deref().unwrap_or(fallback)
    }

    /// Loads the road (file names relative to `base_dir`).
    pub fn load_road(&self, base_dir: Option<&Path>) -> Result<Alignment, ScenarioError> {
        load_road_section(&self.road, base_dir, self.display_name("scenario"))
    }

    /// The sampling of the target.
    pub fn sampling(&self) -> Result<Sampling, ScenarioError> {
        self.sampling
            .sampling()
            .map_err(|message| ScenarioError::Invalid {
                file: self.display_name("scenario").to_string(),
                message,
            })
    }

    /// Loads the road and plans the target trajectory.
    pub fn plan_target(
        &self,
        base_dir: Option<&Path>,
    ) -> Result<(Alignment, Trajectory), ScenarioError> {
        let road = self.load_road(base_dir)?;
        let sampling = self.sampling()?;
        let target =
            planning::plan(&road, &self.profile.plan_settings(), sampling).map_err(|source| {
                ScenarioError::Plan {
                    file: self.display_name("scenario").to_string(),
                    source,
                }
            })?;
        Ok((road, target))
    }
}

// ---------------------------------------------------------------------------------------------
// sources and overrides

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
        let table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: name.to_string(),
            message: one_line(&e.to_string()),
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

    /// Applies one override `key = value` (see [`apply_set`]).
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ScenarioError> {
        let key = &resolve_alias(key);
        apply_set(&mut self.table, key, value)?;
        self.overridden.push(key.to_string());
        Ok(())
    }

    /// Applies one override with a typed value (see [`set_value`]); `arg` names it in errors.
    pub fn set_typed(&mut self, key: &str, value: toml::Value) -> Result<(), ScenarioError> {
        let key = &resolve_alias(key);
        let shown = value.to_string();
        set_value(&mut self.table, key, value).map_err(|message| ScenarioError::BadSet {
            arg: format!("{key}={shown}"),
            message,
        })?;
        self.overridden.push(key.to_string());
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

    /// Parses the (overridden) table into a [`Scenario`]; its `name` defaults to the source's.
    pub fn parse(&self) -> Result<Scenario, ScenarioError> {
        self.parse_as::<Scenario>().map(|mut s| {
            if s.name.is_none() {
                s.name = Some(self.name.clone());
            }
            s
        })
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
                        return ScenarioError::UnknownKey {
                            file: label.clone(),
                            key: key.clone(),
                            message: message.clone(),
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

#[cfg(test)]
mod tests;
