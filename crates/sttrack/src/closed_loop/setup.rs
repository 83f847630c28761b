//! [`RunSetup`]: vehicle, controller and simulation settings of a run, and the one override
//! function ([`RunSetup::set`]) behind scenario sections and `--set key=value`.
//!
//! Keys (values are plain numbers, `true`/`false`, or names):
//!
//! | key | meaning |
//! |---|---|
//! | `vehicle` | preset name: `default`, `bmw320i`, `lincoln-mkz`, `ideal` (resets every vehicle field) |
//! | `vehicle.<field>` | any [`VehicleParams`] field, e.g. `vehicle.mass_kg`, `vehicle.steer_delay_s` |
//! | `controller` | configuration name: `paper`, `dual-pid`, `speed-pid`, `speed-pid+comp`, `stanley`, `pure-pursuit` (resets every controller field) |
//! | `comp.enabled`, `comp.threshold` (`comp.threshold_m`), `comp.t_omega` (`comp.t_omega_s`) | eq. 7 compensation |
//! | `lqr.q` (4 comma-separated), `lqr.q0`…`lqr.q3`, `lqr.q_steer`, `lqr.r` | LQR weights |
//! | `lqr.actuator_state`, `lqr.delay_compensation`, `lqr.lookahead_time_s`, `lqr.lowpass_hz` | LQR options |
//! | `lqr.scheduling` (`table`/`per-step`), `lqr.discretisation` (`zoh`/`bilinear`) | LQR design |
//! | `stanley.k`, `stanley.k_soft_mps`, `stanley.k_heading` | Stanley |
//! | `pure_pursuit.lookahead_time_s`, `.min_lookahead_m`, `.max_lookahead_m` | pure pursuit |
//! | `station.kp`/`ki`/`kd`/`integral_limit`/`output_limit`, `speed.…` | the two PIDs |
//! | `station_loop`, `feedforward_gain` | longitudinal structure |
//! | `dt` (`sim.dt_s`), `seed`, `model` (`dynamic`/`kinematic`), `max_substep_s`, `max_lateral_error_m` | simulation |
//! | `initial.speed_mps`, `initial.lateral_m`, `initial.heading_rad`, `initial.station_m` | initial offsets |
//! | `localisation` (`off`/`real-vehicle`), `localisation.<field>` | localisation noise and latency |

use super::SimSettings;
use crate::control::lqr::{Discretisation, Scheduling};
use crate::control::{ControlError, ControllerConfig, LateralSettings};
use crate::vehicle::{LocalisationSettings, ModelKind, ParamError, VehicleParams};
use thiserror::Error;

/// A bad `key=value` override.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SetError {
    /// The key is not known.
    #[error("unknown setting `{0}`")]
    UnknownKey(String),
    /// The value does not parse for the key.
    #[error("setting `{key}`: expected {expected}, got `{value}`")]
    BadValue {
        /// Key.
        key: String,
        /// Value text.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// The key applies to another lateral controller than the configured one.
    #[error("setting `{key}` needs the {needs} lateral controller (configured: {configured})")]
    WrongController {
        /// Key.
        key: String,
        /// Lateral controller the key belongs to.
        needs: &'static str,
        /// Configured lateral controller.
        configured: &'static str,
    },
    /// Unknown vehicle preset.
    #[error(transparent)]
    Vehicle(#[from] ParamError),
    /// Unknown controller name.
    #[error(transparent)]
    Controller(#[from] ControlError),
}

/// Everything a closed-loop run needs besides the road and the target.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSetup {
    /// Name of the controller configuration the settings started from.
    pub controller_name: String,
    /// Vehicle parameters (the plant and the controller's nominal model).
    pub vehicle: VehicleParams,
    /// Controller configuration.
    pub controller: ControllerConfig,
    /// Simulation settings.
    pub sim: SimSettings,
}

impl Default for RunSetup {
    /// Default vehicle, `paper` controller, default simulation.
    fn default() -> Self {
        Self {
            controller_name: "paper".into(),
            vehicle: VehicleParams::default(),
            controller: ControllerConfig::default(),
            sim: SimSettings::default(),
        }
    }
}

fn num(key: &str, v: &str) -> Result<f64, SetError> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| SetError::BadValue {
            key: key.into(),
            value: v.into(),
            expected: "a finite number",
        })
}

fn boolean(key: &str, v: &str) -> Result<bool, SetError> {
    match v.trim() {
        "true" | "on" | "yes" | "1" => Ok(true),
        "false" | "off" | "no" | "0" => Ok(false),
        _ => Err(SetError::BadValue {
            key: key.into(),
            value: v.into(),
            expected: "true or false",
        }),
    }
}

fn lateral_name(l: &LateralSettings) -> &'static str {
    match l {
        LateralSettings::Lqr(_) => "lqr",
        LateralSettings::Stanley(_) => "stanley",
        LateralSettings::PurePursuit(_) => "pure-pursuit",
    }
}

impl RunSetup {
    /// Applies one override. Names (`vehicle`, `controller`) reset their whole group, so give
    /// them before the fields they should keep.
    ///
    /// ```
    /// let mut s = sttrack::closed_loop::RunSetup::default();
    /// s.set("controller", "speed-pid+comp").unwrap();
    /// s.set("comp.t_omega", "2.5").unwrap();
    /// s.set("vehicle.mass_kg", "1700").unwrap();
    /// s.set("seed", "7").unwrap();
    /// assert_eq!(s.controller.compensation.t_omega_s, 2.5);
    /// assert_eq!((s.vehicle.mass_kg, s.sim.seed), (1700.0, 7));
    /// assert!(s.set("comp.t_omega", "fast").is_err());
    /// assert!(s.set("warp.drive", "1").is_err());
    /// ```
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SetError> {
        let k = key.trim();
        let v = value.trim();
        let bad = |expected| SetError::BadValue {
            key: k.into(),
            value: v.into(),
            expected,
        };
        match k {
            "vehicle" | "vehicle.preset" => {
                self.vehicle = VehicleParams::preset(v)?;
                return Ok(());
            }
            "controller" | "controller.name" => {
                self.controller = ControllerConfig::named(v)?;
                self.controller_name = v.into();
                return Ok(());
            }
            "localisation" => {
                self.sim.localisation = match v {
                    "off" | "none" | "perfect" => LocalisationSettings::default(),
                    "real-vehicle" => LocalisationSettings::real_vehicle(),
                    _ => return Err(bad("off or real-vehicle")),
                };
                return Ok(());
            }
            "model" | "sim.model" => {
                self.sim.model = match v {
                    "dynamic" => ModelKind::Dynamic,
                    "kinematic" => ModelKind::Kinematic,
                    _ => return Err(bad("dynamic or kinematic")),
                };
                return Ok(());
            }
            "seed" | "sim.seed" => {
                self.sim.seed = v.parse().map_err(|_| bad("a non-negative integer"))?;
                return Ok(());
            }
            _ => {}
        }
        if let Some(f) = k.strip_prefix("vehicle.") {
            let x = num(k, v)?;
            let p = &mut self.vehicle;
            let slot = match f {
                "mass_kg" => &mut p.mass_kg,
                "yaw_inertia_kgm2" => &mut p.yaw_inertia_kgm2,
                "lf_m" => &mut p.lf_m,
                "lr_m" => &mut p.lr_m,
                "cf_n_per_rad" => &mut p.cf_n_per_rad,
                "cr_n_per_rad" => &mut p.cr_n_per_rad,
                "max_steer_rad" => &mut p.max_steer_rad,
                "max_steer_rate_radps" => &mut p.max_steer_rate_radps,
                "steer_tau_s" => &mut p.steer_tau_s,
                "steer_delay_s" => &mut p.steer_delay_s,
                "accel_tau_s" => &mut p.accel_tau_s,
                "accel_delay_s" => &mut p.accel_delay_s,
                "max_accel_mps2" => &mut p.max_accel_mps2,
                "min_accel_mps2" => &mut p.min_accel_mps2,
                "drag_n_per_mps2" => &mut p.drag_n_per_mps2,
                "rolling_resistance" => &mut p.rolling_resistance,
                "blend_low_mps" => &mut p.blend_low_mps,
                "blend_high_mps" => &mut p.blend_high_mps,
                _ => return Err(SetError::UnknownKey(k.into())),
            };
            *slot = x;
            return Ok(());
        }
        let c = &mut self.controller;
        match k {
            "comp.enabled" => c.compensation.enabled = boolean(k, v)?,
            "comp.threshold" | "comp.threshold_m" => c.compensation.threshold_m = num(k, v)?,
            "comp.t_omega" | "comp.t_omega_s" => c.compensation.t_omega_s = num(k, v)?,
            "station_loop" => c.longitudinal.station_loop = boolean(k, v)?,
            "feedforward_gain" => c.longitudinal.feedforward_gain = num(k, v)?,
            "dt" | "sim.dt" | "sim.dt_s" | "dt_s" => self.sim.dt_s = num(k, v)?,
            "max_substep_s" | "sim.max_substep_s" => self.sim.max_substep_s = num(k, v)?,
            "max_lateral_error_m" | "sim.max_lateral_error_m" => {
                self.sim.max_lateral_error_m = num(k, v)?;
            }
            "initial.speed_mps" | "initial.speed" => self.sim.initial.speed_mps = num(k, v)?,
            "initial.lateral_m" | "initial.lateral" => self.sim.initial.lateral_m = num(k, v)?,
            "initial.heading_rad" | "initial.heading" => self.sim.initial.heading_rad = num(k, v)?,
            "initial.station_m" | "initial.station" => self.sim.initial.station_m = num(k, v)?,
            "localisation.position_sigma_m" => {
                self.sim.localisation.position_sigma_m = num(k, v)?;
            }
            "localisation.heading_sigma_rad" => {
                self.sim.localisation.heading_sigma_rad = num(k, v)?;
            }
            "localisation.speed_sigma_mps" => self.sim.localisation.speed_sigma_mps = num(k, v)?,
            "localisation.correlation_time_s" => {
                self.sim.localisation.correlation_time_s = num(k, v)?;
            }
            "localisation.latency_s" => self.sim.localisation.latency_s = num(k, v)?,
            _ => return self.set_pid_or_lateral(k, v),
        }
        Ok(())
    }

    fn set_pid_or_lateral(&mut self, k: &str, v: &str) -> Result<(), SetError> {
        let c = &mut self.controller;
        for (prefix, g) in [
            ("station.", &mut c.longitudinal.station),
            ("speed.", &mut c.longitudinal.speed),
        ] {
            if let Some(f) = k.strip_prefix(prefix) {
                let x = num(k, v)?;
                match f {
                    "kp" => g.kp = x,
                    "ki" => g.ki = x,
                    "kd" => g.kd = x,
                    "integral_limit" => g.integral_limit = x,
                    "output_limit" => g.output_limit = x,
                    _ => return Err(SetError::UnknownKey(k.into())),
                }
                return Ok(());
            }
        }
        let configured = lateral_name(&c.lateral);
        let wrong = |needs| SetError::WrongController {
            key: k.into(),
            needs,
            configured,
        };
        if let Some(f) = k.strip_prefix("lqr.") {
            let LateralSettings::Lqr(s) = &mut c.lateral else {
                return Err(wrong("lqr"));
            };
            match f {
                "q" => {
                    let parts: Vec<f64> =
                        v.split(',').map(|p| num(k, p)).collect::<Result<_, _>>()?;
                    let [a, b, cc, d] = parts[..] else {
                        return Err(SetError::BadValue {
                            key: k.into(),
                            value: v.into(),
                            expected: "four comma-separated numbers",
                        });
                    };
                    s.q = [a, b, cc, d];
                }
                "q0" => s.q[0] = num(k, v)?,
                "q1" => s.q[1] = num(k, v)?,
                "q2" => s.q[2] = num(k, v)?,
                "q3" => s.q[3] = num(k, v)?,
                "q_steer" => s.q_steer = num(k, v)?,
                "r" => s.r = num(k, v)?,
                "actuator_state" => s.actuator_state = boolean(k, v)?,
                "delay_compensation" => s.delay_compensation = boolean(k, v)?,
                "lookahead_time_s" => s.lookahead_time_s = num(k, v)?,
                "lowpass_hz" => s.lowpass_hz = num(k, v)?,
                "scheduling" => {
                    s.scheduling = match v {
                        "table" => Scheduling::Table,
                        "per-step" => Scheduling::PerStep,
                        _ => {
                            return Err(SetError::BadValue {
                                key: k.into(),
                                value: v.into(),
                                expected: "table or per-step",
                            });
                        }
                    }
                }
                "discretisation" | "discretization" => {
                    s.discretisation = match v {
                        "zoh" => Discretisation::Zoh,
                        "bilinear" => Discretisation::Bilinear,
                        _ => {
                            return Err(SetError::BadValue {
                                key: k.into(),
                                value: v.into(),
                                expected: "zoh or bilinear",
                            });
                        }
                    }
                }
                _ => return Err(SetError::UnknownKey(k.into())),
            }
            return Ok(());
        }
        if let Some(f) = k.strip_prefix("stanley.") {
            let LateralSettings::Stanley(s) = &mut c.lateral else {
                return Err(wrong("stanley"));
            };
            let x = num(k, v)?;
            match f {
                "k" => s.k = x,
                "k_soft_mps" => s.k_soft_mps = x,
                "k_heading" => s.k_heading = x,
                _ => return Err(SetError::UnknownKey(k.into())),
            }
            return Ok(());
        }
        if let Some(f) = k.strip_prefix("pure_pursuit.") {
            let LateralSettings::PurePursuit(s) = &mut c.lateral else {
                return Err(wrong("pure-pursuit"));
            };
            let x = num(k, v)?;
            match f {
                "lookahead_time_s" => s.lookahead_time_s = x,
                "min_lookahead_m" => s.min_lookahead_m = x,
                "max_lookahead_m" => s.max_lookahead_m = x,
                _ => return Err(SetError::UnknownKey(k.into())),
            }
            return Ok(());
        }
        Err(SetError::UnknownKey(k.into()))
    }

    /// Applies `key=value` overrides in order (names first is the caller's job).
    pub fn set_all<'a>(
        &mut self,
        pairs: impl IntoIterator<Item = (&'a str, &'a str)>,
    ) -> Result<(), SetError> {
        for (k, v) in pairs {
            self.set(k, v)?;
        }
        Ok(())
    }

    /// Validates vehicle, controller and simulation settings without running (the same
    /// checks [`super::run`] makes), so bad input fails before anything runs.
    pub fn validate(&self) -> Result<(), super::SetupError> {
        self.vehicle.validate()?;
        self.controller.validate()?;
        crate::control::Controller::new(&self.controller, &self.vehicle, self.sim.dt_s)?;
        Ok(())
    }
}
