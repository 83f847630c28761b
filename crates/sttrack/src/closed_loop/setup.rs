//! [`RunSetup`]: vehicle, controller and simulation settings of a run — the `[vehicle]`,
//! `[controller]` and `[simulation]` sections of a scenario.
//!
//! The serde types are the schema: every setting has one dotted key, the path of its field
//! (`vehicle.mass_kg`, `controller.lqr.r`, `controller.compensation.t_omega_s`,
//! `simulation.localisation.latency_s`). Three *profile* keys pick a named starting point that
//! the field keys then change, whatever their order: `vehicle.preset`, `controller.name` and
//! `simulation.localisation.profile` ([`Presets`]). Reading dotted keys from text (TOML, `--set`,
//! sweep grids) is `sttrack_io::settings`; this module holds the types, the presets and the
//! checks.
//!
//! ```
//! use sttrack::closed_loop::{Presets, RunSetup};
//! let p = Presets { vehicle: "bmw320i".into(), controller: "speed-pid".into(), localisation: "real-vehicle".into() };
//! let s = RunSetup::from_presets(&p).unwrap();
//! assert_eq!(s.vehicle.mass_kg, 1093.0);
//! assert!(!s.controller.longitudinal.station_loop);
//! assert_eq!(s.sim.localisation.latency_s, 0.05);
//! assert!(RunSetup::from_presets(&Presets { vehicle: "tank".into(), ..Presets::default() }).is_err());
//! ```

use super::SimSettings;
use crate::control::{ControlError, ControllerConfig};
use crate::vehicle::{LocalisationSettings, ParamError, VehicleParams};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Names accepted by `simulation.localisation.profile`.
pub const LOCALISATION_PROFILES: [&str; 2] = ["off", "real-vehicle"];

/// An unknown profile name.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PresetError {
    /// Unknown vehicle preset.
    #[error(transparent)]
    Vehicle(#[from] ParamError),
    /// Unknown controller name.
    #[error(transparent)]
    Controller(#[from] ControlError),
    /// Unknown localisation profile.
    #[error("unknown localisation profile `{0}` (expected one of: off, real-vehicle)")]
    Localisation(String),
}

/// The named starting points of a run's settings (the profile keys).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Presets {
    /// `vehicle.preset`: `default`, `bmw320i`, `lincoln-mkz` or `ideal`.
    pub vehicle: String,
    /// `controller.name`: `paper`, `dual-pid`, `speed-pid`, `speed-pid+comp`, `stanley`,
    /// `pure-pursuit`.
    pub controller: String,
    /// `simulation.localisation.profile`: `off` (perfect, immediate) or `real-vehicle`.
    pub localisation: String,
}

impl Default for Presets {
    fn default() -> Self {
        Self {
            vehicle: "default".into(),
            controller: "paper".into(),
            localisation: "off".into(),
        }
    }
}

/// Everything a closed-loop run needs besides the road and the target. Serialised, it is the
/// `vehicle`, `controller` and `simulation` sections with every field (the profile names are
/// in [`RunSetup::presets`], not serialised).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunSetup {
    /// The profile names the settings started from.
    #[serde(skip)]
    #[schemars(skip)]
    pub presets: Presets,
    /// The vehicle (the plant and the controller's nominal model).
    pub vehicle: VehicleParams,
    /// The controller configuration.
    pub controller: ControllerConfig,
    /// Simulation settings.
    #[serde(rename = "simulation")]
    pub sim: SimSettings,
}

impl Default for RunSetup {
    /// Default vehicle, `paper` controller, perfect localisation, 0.01 s.
    fn default() -> Self {
        Self {
            presets: Presets::default(),
            vehicle: VehicleParams::default(),
            controller: ControllerConfig::default(),
            sim: SimSettings::default(),
        }
    }
}

impl RunSetup {
    /// The settings of the named profiles, before any field override.
    pub fn from_presets(p: &Presets) -> Result<Self, PresetError> {
        let localisation = match p.localisation.as_str() {
            "off" | "none" | "perfect" => LocalisationSettings::default(),
            "real-vehicle" => LocalisationSettings::real_vehicle(),
            other => return Err(PresetError::Localisation(other.into())),
        };
        Ok(Self {
            presets: p.clone(),
            vehicle: VehicleParams::preset(&p.vehicle)?,
            controller: ControllerConfig::named(&p.controller)?,
            sim: SimSettings {
                localisation,
                ..SimSettings::default()
            },
        })
    }

    /// Validates vehicle, controller and simulation settings without running (the same
    /// checks [`super::run`] makes), so bad input fails before anything runs.
    pub fn validate(&self) -> Result<(), super::SetupError> {
        self.vehicle.validate()?;
        self.controller.validate()?;
        super::check_sim(&self.sim)?;
        crate::control::Controller::new(&self.controller, &self.vehicle, self.sim.dt_s)?;
        Ok(())
    }
}
