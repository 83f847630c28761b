//! [`RunSetup`]: vehicle, controller and simulation settings of a run — the `[vehicle]`,
//! `[controller]` and `[simulation]` sections of a scenario.
//!
//! The serde types are the schema: every setting has one dotted key, the path of its field
//! (`vehicle.mass_kg`, `controller.lqr.r`, `controller.compensation.t_omega_s`,
//! `simulation.localisation.latency_s`). Four *profile* keys pick a named starting point that
//! the field keys then change, whatever their order: `vehicle.preset`, `controller.name`,
//! `controller.model.preset` and `simulation.localisation.profile` ([`Presets`]). Reading
//! dotted keys from text (TOML, `--set`, sweep grids) is `sttrack_io::settings`; this module
//! holds the types, the presets and the checks.
//!
//! **Plant and model.** `vehicle` is the true plant the simulation integrates;
//! `controller.model` is what the controller believes about it (its LQR design, steady-turn
//! feedforward, actuator limits and delays). By default the model is a copy of the plant
//! ([`RunSetup::model`] is `None`); a model preset or model fields make it differ, and
//! [`RunSetup::controller_model`] gives the model in force either way.
//!
//! ```
//! use sttrack::closed_loop::{Presets, RunSetup};
//! let p = Presets { vehicle: "bmw320i".into(), controller: "speed-pid".into(), localisation: "real-vehicle".into(), ..Presets::default() };
//! let s = RunSetup::from_presets(&p).unwrap();
//! assert_eq!(s.vehicle.mass_kg, 1093.0);
//! assert_eq!(s.controller_model().mass_kg, 1093.0); // the model follows the plant
//! let q = Presets { model: "default".into(), ..p.clone() };
//! assert_eq!(RunSetup::from_presets(&q).unwrap().controller_model().mass_kg, 1500.0);
//! assert!(!s.controller.longitudinal.station_loop);
//! assert_eq!(s.sim.localisation.latency_s, 0.05);
//! assert!(RunSetup::from_presets(&Presets { vehicle: "tank".into(), ..Presets::default() }).is_err());
//! ```

use super::SimSettings;
use crate::control::{ControlError, ControllerConfig};
use crate::vehicle::{LocalisationSettings, PRESET_NAMES, ParamError, VehicleParams};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Names accepted by `simulation.localisation.profile`.
pub const LOCALISATION_PROFILES: [&str; 2] = ["off", "real-vehicle"];

/// The `controller.model.preset` name meaning "a copy of the plant after its overrides".
pub const MODEL_IS_PLANT: &str = "plant";

/// Names accepted by `controller.model.preset`: [`MODEL_IS_PLANT`] or a vehicle preset.
pub const MODEL_PRESETS: [&str; 5] = [
    MODEL_IS_PLANT,
    PRESET_NAMES[0],
    PRESET_NAMES[1],
    PRESET_NAMES[2],
    PRESET_NAMES[3],
];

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
    /// `pure-pursuit`, `mpc`.
    pub controller: String,
    /// `simulation.localisation.profile`: `off` (perfect, immediate) or `real-vehicle`.
    pub localisation: String,
    /// `controller.model.preset`: `plant` (the default: the controller's model is a copy of
    /// the plant after its `vehicle.*` overrides) or a vehicle preset name.
    pub model: String,
}

impl Default for Presets {
    fn default() -> Self {
        Self {
            vehicle: "default".into(),
            controller: "paper".into(),
            localisation: "off".into(),
            model: MODEL_IS_PLANT.into(),
        }
    }
}

/// Everything a closed-loop run needs besides the road and the target. Serialised, it is the
/// `vehicle`, `controller` and `simulation` sections with every field, the controller's model
/// as `controller.model` (always written out in full, also when it is the plant's copy); the
/// profile names are in [`RunSetup::presets`], not serialised. Read back, a model equal to the
/// plant is stored as `None` (it follows the plant).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RunSetupRepr", into = "RunSetupRepr")]
pub struct RunSetup {
    /// The profile names the settings started from.
    pub presets: Presets,
    /// The true plant the simulation integrates (`[vehicle]`).
    pub vehicle: VehicleParams,
    /// The controller configuration.
    pub controller: ControllerConfig,
    /// What the controller believes the vehicle is (`[controller.model]`); `None` = a copy of
    /// [`Self::vehicle`]. Read it through [`Self::controller_model`].
    pub model: Option<VehicleParams>,
    /// Simulation settings.
    pub sim: SimSettings,
}

/// The serialised form of [`RunSetup`] (its schema is the settings vocabulary).
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RunSetupRepr {
    /// The true plant: the vehicle the simulation integrates. `--set vehicle.<field>` changes
    /// only the plant.
    vehicle: VehicleParams,
    /// The controller configuration and its model of the vehicle.
    controller: ControllerSection,
    /// Simulation settings.
    simulation: SimSettings,
}

/// The `[controller]` section: the configuration's fields and `model`.
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
struct ControllerSection {
    #[serde(flatten)]
    config: ControllerConfig,
    /// The controller's model of the vehicle (default: a copy of the plant after its
    /// overrides; `controller.model.preset` picks a vehicle preset instead).
    model: VehicleParams,
}

impl From<RunSetupRepr> for RunSetup {
    fn from(r: RunSetupRepr) -> Self {
        let model = (r.controller.model != r.vehicle).then_some(r.controller.model);
        let mut controller = r.controller.config;
        // a setting equal to its default from the localisation follows the localisation
        let derived = ControllerConfig::default().resolved_for(&r.simulation.localisation);
        if controller.nominal_latency_s == derived.nominal_latency_s {
            controller.nominal_latency_s = None;
        }
        if controller.heading_filter_s == derived.heading_filter_s {
            controller.heading_filter_s = None;
        }
        if controller.position_filter_s == derived.position_filter_s {
            controller.position_filter_s = None;
        }
        Self {
            presets: Presets::default(),
            vehicle: r.vehicle,
            controller,
            model,
            sim: r.simulation,
        }
    }
}

impl From<RunSetup> for RunSetupRepr {
    fn from(s: RunSetup) -> Self {
        let model = s.model.unwrap_or_else(|| s.vehicle.clone());
        let config = s.controller.resolved_for(&s.sim.localisation);
        Self {
            vehicle: s.vehicle,
            controller: ControllerSection { config, model },
            simulation: s.sim,
        }
    }
}

impl schemars::JsonSchema for RunSetup {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "RunSetup".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        RunSetupRepr::json_schema(generator)
    }
}

impl Default for RunSetup {
    /// Default vehicle (plant and model), `paper` controller, perfect localisation, 0.01 s.
    fn default() -> Self {
        Self {
            presets: Presets::default(),
            vehicle: VehicleParams::default(),
            controller: ControllerConfig::default(),
            model: None,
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
        let model = match p.model.as_str() {
            MODEL_IS_PLANT | "" => None,
            name => Some(VehicleParams::preset(name)?),
        };
        Ok(Self {
            presets: p.clone(),
            vehicle: VehicleParams::preset(&p.vehicle)?,
            controller: ControllerConfig::named(&p.controller)?,
            model,
            sim: SimSettings {
                localisation,
                ..SimSettings::default()
            },
        })
    }

    /// The controller's model of the vehicle: [`Self::model`] when set, else the plant
    /// ([`Self::vehicle`]). The controller is built from this, the plant from `vehicle`.
    pub fn controller_model(&self) -> &VehicleParams {
        self.model.as_ref().unwrap_or(&self.vehicle)
    }

    /// Validates plant, model, controller and simulation settings without running (the same
    /// checks [`super::run_setup`] makes), so bad input fails before anything runs.
    pub fn validate(&self) -> Result<(), super::SetupError> {
        self.vehicle.validate()?;
        self.controller_model().validate()?;
        self.controller.validate()?;
        super::check_sim(&self.sim)?;
        crate::control::Controller::new(&self.controller, self.controller_model(), self.sim.dt_s)?;
        Ok(())
    }
}
