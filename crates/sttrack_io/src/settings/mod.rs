//! One settings vocabulary for scenario files, `--set`, sweep grids, `run.json` and
//! `sttrack settings`.
//!
//! The serde types are the schema: every setting has one dotted key, the path of its field in
//! [`Scenario`](crate::scenario::Scenario) (`profile.desired_speed`) or in
//! [`RunSetup`](sttrack::closed_loop::RunSetup) (`vehicle.mass_kg`, `controller.lqr.r`, `simulation.localisation.latency_s`).
//! Short forms (`seed`, `dt`, `comp.t_omega`, `lqr.r`, `localisation=real-vehicle`) are
//! defined once, in [`ALIASES`], and every key is turned into its canonical form by
//! [`canonical_key`] before it is used, so error messages and `run.json` name the canonical key.
//!
//! Four *profile keys* ([`PROFILE_KEYS`]) pick a named starting point: `vehicle.preset`,
//! `controller.name`, `controller.model.preset`, `simulation.localisation.profile`. They are
//! applied before every field key, so `vehicle=bmw320i` and `vehicle.mass_kg=1800` give a BMW
//! of 1800 kg in either order.
//!
//! `vehicle.*` is the plant; `controller.model.*` is the controller's model of it. Unless
//! `controller.model` names a preset, the model starts as a copy of the plant *after* every
//! `vehicle.*` field, then the `controller.model.*` fields apply: `--set vehicle.mass_kg=1800`
//! changes plant and model alike, `--set controller.model=default --set vehicle.mass_kg=1800`
//! only the plant.
//!
//! Numeric fields whose name ends in a unit suffix also take a quantity with a unit:
//! `simulation.localisation.latency_s=50ms`, `simulation.initial.speed_mps=-5km/h`.
//!
//! ```
//! use sttrack_io::settings::{canonical_key, resolve};
//! assert_eq!(canonical_key("comp.t_omega"), "controller.compensation.t_omega_s");
//! assert_eq!(canonical_key("localisation.latency_s"), "simulation.localisation.latency_s");
//! let sections: toml::Table = toml::from_str(r#"
//!     [simulation]
//!     localisation.latency_s = "100ms"
//!     localisation.profile = "real-vehicle"
//!     [vehicle]
//!     mass_kg = 1800
//!     preset = "bmw320i"
//! "#).unwrap();
//! let setup = resolve(&sections).unwrap();
//! assert_eq!(setup.sim.localisation.latency_s, 0.1);
//! assert_eq!(setup.sim.localisation.position_sigma_m, 0.02); // from the profile
//! assert_eq!((setup.vehicle.mass_kg, setup.vehicle.lf_m), (1800.0, 1.156));
//! let err = resolve(&toml::from_str("[vehicle]\nmas_kg = 1").unwrap()).unwrap_err();
//! assert!(err.to_string().contains("vehicle.mass_kg"), "{err}");
//! ```

mod keys;
mod merge;
mod table_schema;

pub use keys::{
    SettingInfo, all_settings, closed_loop_settings, nearest_keys, scenario_settings,
    settings_markdown,
};
pub use merge::{
    flatten, normalise_sections, resolve, resolve_overrides, setup_to_json, setup_to_table,
    typed_value,
};
pub use table_schema::{SchemaRow, check_table, schema_rows};

use thiserror::Error;

/// The closed-loop sections of a scenario (the prefixes of [`RunSetup`](sttrack::closed_loop::RunSetup)'s keys).
pub const CLOSED_LOOP_SECTIONS: [&str; 3] = ["vehicle", "controller", "simulation"];

/// Short forms of dotted keys: `(short, canonical)`. An entry whose short form ends in `.`
/// replaces that prefix (`lqr.r` → `controller.lqr.r`). Inside a section the section name may
/// be left out or kept (`[controller] comp.t_omega_s = 3` is
/// `controller.compensation.t_omega_s`).
pub const ALIASES: &[(&str, &str)] = &[
    ("vehicle", "vehicle.preset"),
    ("controller", "controller.name"),
    ("controller.model", "controller.model.preset"),
    ("localisation", "simulation.localisation.profile"),
    ("seed", "simulation.seed"),
    ("dt", "simulation.dt_s"),
    ("dt_s", "simulation.dt_s"),
    ("model", "simulation.model"),
    ("max_substep_s", "simulation.max_substep_s"),
    ("max_lateral_error_m", "simulation.max_lateral_error_m"),
    ("station_loop", "controller.longitudinal.station_loop"),
    (
        "feedforward_gain",
        "controller.longitudinal.feedforward_gain",
    ),
    ("lateral", "controller.lateral"),
    ("comp.threshold", "controller.compensation.threshold_m"),
    ("comp.t_omega", "controller.compensation.t_omega_s"),
    ("lqr.q0", "controller.lqr.q.0"),
    ("lqr.q1", "controller.lqr.q.1"),
    ("lqr.q2", "controller.lqr.q.2"),
    ("lqr.q3", "controller.lqr.q.3"),
    ("lqr.discretization", "controller.lqr.discretisation"),
    ("initial.speed", "simulation.initial.speed_mps"),
    ("initial.lateral", "simulation.initial.lateral_m"),
    ("initial.heading", "simulation.initial.heading_rad"),
    ("initial.station", "simulation.initial.station_m"),
    ("sim.", "simulation."),
    ("comp.", "controller.compensation."),
    ("lqr.", "controller.lqr."),
    ("stanley.", "controller.stanley."),
    ("pure_pursuit.", "controller.pure_pursuit."),
    ("station.", "controller.longitudinal.station."),
    ("speed.", "controller.longitudinal.speed."),
    ("initial.", "simulation.initial."),
    ("localisation.", "simulation.localisation."),
];

/// A key that selects a named profile; applied before every field key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProfileKey {
    /// The canonical key.
    pub key: &'static str,
    /// The accepted names.
    pub names: &'static [&'static str],
    /// The name used when the key is not given.
    pub default: &'static str,
    /// One line of documentation.
    pub doc: &'static str,
}

/// The profile keys.
pub const PROFILE_KEYS: [ProfileKey; 4] = [
    ProfileKey {
        key: "vehicle.preset",
        names: &sttrack::vehicle::PRESET_NAMES,
        default: "default",
        doc: "Vehicle parameter set every vehicle.* field starts from (sources in the book's vehicle chapter).",
    },
    ProfileKey {
        key: "controller.name",
        names: &sttrack::control::CONTROLLER_NAMES,
        default: "paper",
        doc: "Controller configuration every controller.* field starts from.",
    },
    ProfileKey {
        key: "controller.model.preset",
        names: &sttrack::closed_loop::MODEL_PRESETS,
        default: sttrack::closed_loop::MODEL_IS_PLANT,
        doc: "The controller's model of the vehicle: plant (a copy of the plant after its vehicle.* overrides) or a vehicle preset every controller.model.* field starts from.",
    },
    ProfileKey {
        key: "simulation.localisation.profile",
        names: &sttrack::closed_loop::LOCALISATION_PROFILES,
        default: "off",
        doc: "Localisation error profile: off (perfect, immediate) or real-vehicle (2 cm, 2 mrad, 0.05 m/s, 50 ms late).",
    },
];

/// A setting that could not be applied. Each message names the setting by its canonical key.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SettingsError {
    /// No setting has this key.
    #[error("unknown setting `{key}`{}", suggestion(.nearest))]
    UnknownKey {
        /// The canonical key.
        key: String,
        /// The nearest valid keys.
        nearest: Vec<String>,
    },
    /// The value does not fit the setting.
    #[error("setting `{key}` = {value}: expected {expected}")]
    BadValue {
        /// The canonical key.
        key: String,
        /// The value as given.
        value: String,
        /// What the setting takes.
        expected: String,
    },
    /// The settings are individually valid but the run cannot be set up with them.
    #[error("{0}")]
    Invalid(String),
}

fn suggestion(nearest: &[String]) -> String {
    if nearest.is_empty() {
        " (`sttrack settings` lists every key)".to_string()
    } else {
        format!(
            " (nearest: {}; `sttrack settings` lists every key)",
            nearest.join(", ")
        )
    }
}

fn lookup(key: &str) -> Option<String> {
    if let Some((_, to)) = ALIASES.iter().find(|(from, _)| *from == key) {
        return Some((*to).to_string());
    }
    ALIASES
        .iter()
        .filter(|(from, _)| from.ends_with('.'))
        .find_map(|(from, to)| key.strip_prefix(from).map(|rest| format!("{to}{rest}")))
}

/// The canonical form of a dotted key (the key itself when it is not a short form).
///
/// ```
/// use sttrack_io::settings::canonical_key;
/// assert_eq!(canonical_key("seed"), "simulation.seed");
/// assert_eq!(canonical_key("controller.comp.t_omega_s"), "controller.compensation.t_omega_s");
/// assert_eq!(canonical_key("simulation.localisation"), "simulation.localisation.profile");
/// assert_eq!(canonical_key("profile.desired_speed"), "profile.desired_speed");
/// ```
pub fn canonical_key(key: &str) -> String {
    let k = key.trim();
    if let Some(t) = lookup(k) {
        return t;
    }
    for section in CLOSED_LOOP_SECTIONS {
        if let Some(rest) = k
            .strip_prefix(section)
            .and_then(|r| r.strip_prefix('.'))
            .filter(|r| !r.is_empty())
            && let Some(t) = lookup(rest).filter(|t| t.starts_with(section))
        {
            return t;
        }
    }
    k.to_string()
}

/// Checks that a canonical closed-loop key names a setting: a profile key, a field, or an
/// element of an array field (`controller.lqr.q.0`).
pub fn check_closed_loop_key(key: &str) -> Result<(), SettingsError> {
    let known = closed_loop_settings();
    let hit = known.iter().any(|k| {
        key == k.key
            || key
                .strip_prefix(k.key.as_str())
                .and_then(|r| r.strip_prefix('.'))
                .is_some_and(|i| k.kind.starts_with("array") && i.parse::<usize>().is_ok())
    });
    if hit {
        Ok(())
    } else {
        Err(SettingsError::UnknownKey {
            key: key.to_string(),
            nearest: nearest_keys(key),
        })
    }
}

/// Whether a canonical key belongs to the closed-loop sections.
pub fn is_closed_loop(key: &str) -> bool {
    CLOSED_LOOP_SECTIONS
        .iter()
        .any(|s| key == *s || key.starts_with(&format!("{s}.")))
}
