//! Controller settings: the named configurations, every law's settings section and their
//! checks.

use super::compensation::CompensationSettings;
use super::dare;
use super::lqr::LqrSettings;
use super::mpc::MpcSettings;
use super::pid::PidGains;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Names accepted by [`ControllerConfig::named`].
pub const CONTROLLER_NAMES: [&str; 7] = [
    "paper",
    "dual-pid",
    "speed-pid",
    "speed-pid+comp",
    "stanley",
    "pure-pursuit",
    "mpc",
];

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// Unknown configuration name.
    #[error(
        "unknown controller `{0}` (expected one of: paper, dual-pid, speed-pid, speed-pid+comp, stanley, pure-pursuit, mpc)"
    )]
    UnknownName(String),
    /// A setting outside its valid range.
    #[error("controller setting `{field}` = {value}: {expected}")]
    OutOfRange {
        /// Setting.
        field: &'static str,
        /// Value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The controller's vehicle model is invalid.
    #[error(transparent)]
    Model(#[from] crate::vehicle::ParamError),
    /// The LQR design failed.
    #[error("LQR design at {speed_mps} m/s: {source}")]
    Lqr {
        /// Speed of the failing design, m/s.
        speed_mps: f64,
        /// The Riccati failure.
        source: dare::DareError,
    },
}

/// Stanley settings (Hoffmann et al. 2007): `δ = −k_h e_ψ − atan(k e_f /(v + k_soft)) + δ_ss`
/// with the front-axle error `e_f ≈ e + l_f sin e_ψ`. Defaults (k = 0.5, k_h = 0.3) keep it
/// stable at 100 km/h on the default car's lagging actuator; with k_h = 1 it diverges there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct StanleySettings {
    /// Cross-track gain k, 1/s.
    pub k: f64,
    /// Softening speed, m/s.
    pub k_soft_mps: f64,
    /// Gain on the heading error (1 in the original law; below 1 damps the yaw loop when the
    /// steering actuator lags).
    pub k_heading: f64,
}

impl Default for StanleySettings {
    fn default() -> Self {
        Self {
            k: 0.5,
            k_soft_mps: 1.0,
            k_heading: 0.3,
        }
    }
}

/// Pure-pursuit settings (speed-adaptive look-ahead `L_d = clamp(t·v, min, max)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PurePursuitSettings {
    /// Look-ahead time, s.
    pub lookahead_time_s: f64,
    /// Minimum look-ahead distance, m.
    pub min_lookahead_m: f64,
    /// Maximum look-ahead distance, m.
    pub max_lookahead_m: f64,
}

impl Default for PurePursuitSettings {
    fn default() -> Self {
        Self {
            lookahead_time_s: 1.0,
            min_lookahead_m: 4.0,
            max_lookahead_m: 60.0,
        }
    }
}

/// Which lateral control law runs (`controller.lateral`). Each law keeps its own settings
/// section (`controller.lqr`, `controller.stanley`, `controller.pure_pursuit`), so every key is
/// valid whatever law is selected; only the selected law's section is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum LateralKind {
    /// LQR on the single-track error model (the paper's lateral controller).
    #[default]
    Lqr,
    /// Stanley, with the same curvature feedforward as the LQR.
    Stanley,
    /// Pure pursuit from the rear axle.
    PurePursuit,
}

impl LateralKind {
    /// The name used in settings (`lqr`, `stanley`, `pure-pursuit`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Lqr => "lqr",
            Self::Stanley => "stanley",
            Self::PurePursuit => "pure-pursuit",
        }
    }
}

/// Longitudinal settings: station PID (its output corrects the target speed) then speed PID,
/// plus the target acceleration as feedforward. With `station_loop` off it is the speed-only
/// PID.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct LongitudinalSettings {
    /// Use the station (position) loop.
    pub station_loop: bool,
    /// Station PID: error −Δp in m → speed correction in m/s.
    pub station: PidGains,
    /// Speed PID: error in m/s → acceleration in m/s².
    pub speed: PidGains,
    /// Gain on the target acceleration feedforward (1 = full).
    pub feedforward_gain: f64,
    /// Actuator-aware loop (default on): the target acceleration feedforward is taken
    /// `accel_delay_s + accel_tau_s` of the controller's model ahead (when the command acts),
    /// the station and speed errors are those predicted over that horizon from the
    /// estimated actuator acceleration, and the model's driving resistance is fed forward.
    /// Off: feedforward and errors at the present, no resistance feedforward (the behaviour
    /// before).
    pub actuator_aware: bool,
    /// With [`Self::actuator_aware`]: the command drives the model's acceleration lag this
    /// many times faster, `u = â + k(a_des − â)` with `â` the lag state estimated from the
    /// sent commands, so the loop sees a lag of `accel_tau_s / k` (1 = the plain lag). Higher
    /// is faster but amplifies command steps k-fold.
    pub lag_speedup: f64,
    /// With [`Self::actuator_aware`]: the pull of the road's grade, `g·sin θ` of the path's
    /// vertical profile where the car will be when the command acts (the model's acceleration
    /// delay and lag ahead of the matched point), is fed forward with the driving resistance
    /// (default on; a flat road feeds nothing). What a production controller takes from the
    /// map's slope or the pitch of its localisation; off leaves the grade to the speed PID's
    /// integral.
    pub grade_feedforward: bool,
}

impl Default for LongitudinalSettings {
    fn default() -> Self {
        Self {
            station_loop: true,
            station: PidGains {
                kp: 0.3,
                ki: 0.0,
                kd: 0.0,
                integral_limit: 1.0,
                output_limit: 3.0,
            },
            speed: PidGains {
                kp: 1.0,
                ki: 0.3,
                kd: 0.0,
                integral_limit: 1.5,
                output_limit: f64::INFINITY,
            },
            feedforward_gain: 1.0,
            actuator_aware: true,
            lag_speedup: 2.0,
            grade_feedforward: true,
        }
    }
}

/// A complete controller configuration: the `[controller]` section of a scenario (its keys
/// are `controller.<field>`, e.g. `controller.lqr.r`, `controller.compensation.t_omega_s`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Lateral control law: `lqr` (default), `stanley` or `pure-pursuit`.
    pub lateral: LateralKind,
    /// LQR settings (used when `lateral = "lqr"`).
    pub lqr: LqrSettings,
    /// Stanley settings (used when `lateral = "stanley"`).
    pub stanley: StanleySettings,
    /// Pure-pursuit settings (used when `lateral = "pure-pursuit"`).
    pub pure_pursuit: PurePursuitSettings,
    /// Longitudinal controller (station PID → speed PID + feedforward).
    pub longitudinal: LongitudinalSettings,
    /// Lead–lag acceleration compensation (paper eq. 7).
    pub compensation: CompensationSettings,
    /// Model-predictive control of steering and acceleration together (used when
    /// `mpc.enabled`; the sections above are then its fallback law).
    pub mpc: MpcSettings,
    /// Predict the measured state from its time stamp to the present with the controller's
    /// model and the commands already sent, and control on the prediction (Δp, Δn and eq. 7
    /// included). Off: the controller acts on the stale measurement as if it were current
    /// (the behaviour before latency compensation).
    pub latency_compensation: bool,
    /// Steering anti-windup (default on): the command is kept within `rate·τ` of the steering
    /// angle predicted for when it acts, the band in which the rate-limited actuator is the
    /// linear lag the design assumes. Off: only the angle and command-rate limits (before).
    pub steer_anti_windup: bool,
    /// The localisation latency the controller is told, s: the age it assumes for a
    /// measurement without a time stamp. Default (unset): the run's
    /// `simulation.localisation.latency_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_latency_s: Option<f64>,
    /// Time constant of the heading filter, s (`HeadingFilter`, used with
    /// `latency_compensation`): the measured heading is smoothed over it, carried between
    /// fixes by the measured yaw rate. 0 = off. Default (unset): 30 s when the run's
    /// localisation has heading noise, else 0. Longer smooths more (a heading error of
    /// correlation time T_c shrinks to about √(T_c/(T_c + T))) but trusts the gyro longer (a
    /// bias b gives a heading bias b·T: 1.5 mrad for 10 °/h at 30 s; shorten it for such a
    /// gyro).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_filter_s: Option<f64>,
    /// Time constant of the position filter, s (`HeadingFilter::with_position`, used with
    /// `latency_compensation`): the measured position is smoothed over it, carried between
    /// fixes by the measured velocity turned by the filtered heading. 0 = off. Default
    /// (unset): 1 s when the run's localisation has position noise, else 0. Longer averages
    /// the position noise more (σ to about √(T_c/(T_c + T))) but lets the residual heading
    /// error move the estimate across the lane for longer (`v·e_ψ·T`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_filter_s: Option<f64>,
}

/// Heading filter time constant used when the localisation has heading noise and
/// `heading_filter_s` is unset, s.
const DEFAULT_HEADING_FILTER_S: f64 = 30.0;

/// Position filter time constant used when the localisation has position noise and
/// `position_filter_s` is unset, s.
const DEFAULT_POSITION_FILTER_S: f64 = 1.0;

impl Default for ControllerConfig {
    /// The `paper` configuration.
    fn default() -> Self {
        Self {
            lateral: LateralKind::Lqr,
            lqr: LqrSettings::default(),
            stanley: StanleySettings::default(),
            pure_pursuit: PurePursuitSettings::default(),
            longitudinal: LongitudinalSettings::default(),
            compensation: CompensationSettings::default(),
            mpc: MpcSettings::default(),
            latency_compensation: true,
            steer_anti_windup: true,
            nominal_latency_s: None,
            heading_filter_s: None,
            position_filter_s: None,
        }
    }
}

impl ControllerConfig {
    /// This configuration with the settings its modes do not read put back to their defaults:
    /// `stanley` unless `lateral = "stanley"`, `pure_pursuit` unless `lateral =
    /// "pure-pursuit"`, `mpc` unless `mpc.enabled`. Two configurations with equal `in_use()`
    /// control alike (a sweep warns about an axis that changes only unread settings).
    ///
    /// ```
    /// use sttrack::control::ControllerConfig;
    /// let mut c = ControllerConfig::default(); // LQR, no MPC
    /// c.stanley.k = 9.0;
    /// c.mpc.horizon_s = 9.0;
    /// assert_eq!(c.in_use(), ControllerConfig::default());
    /// ```
    #[must_use]
    pub fn in_use(&self) -> Self {
        let mut c = *self;
        if c.lateral != LateralKind::Stanley {
            c.stanley = StanleySettings::default();
        }
        if c.lateral != LateralKind::PurePursuit {
            c.pure_pursuit = PurePursuitSettings::default();
        }
        if !c.mpc.enabled {
            c.mpc = MpcSettings::default();
        }
        c
    }

    /// This configuration with the settings that default from the run's localisation
    /// filled in: `nominal_latency_s` (its latency), `heading_filter_s` (30 s when it has
    /// heading noise, else 0) and `position_filter_s` (1 s when it has position noise, else
    /// 0). Set fields are kept.
    ///
    /// ```
    /// use sttrack::control::ControllerConfig;
    /// use sttrack::vehicle::LocalisationSettings;
    /// let c = ControllerConfig::default().resolved_for(&LocalisationSettings::real_vehicle());
    /// assert_eq!((c.nominal_latency_s, c.heading_filter_s), (Some(0.05), Some(30.0)));
    /// assert_eq!(c.position_filter_s, Some(1.0));
    /// let c = ControllerConfig::default().resolved_for(&LocalisationSettings::default());
    /// assert_eq!((c.nominal_latency_s, c.heading_filter_s), (Some(0.0), Some(0.0)));
    /// ```
    #[must_use]
    pub fn resolved_for(&self, loc: &crate::vehicle::LocalisationSettings) -> Self {
        let noisy = loc.heading_sigma_rad > 0.0;
        let noisy_position = loc.position_sigma_m > 0.0;
        Self {
            nominal_latency_s: Some(self.nominal_latency_s.unwrap_or(loc.latency_s)),
            heading_filter_s: Some(self.heading_filter_s.unwrap_or(if noisy {
                DEFAULT_HEADING_FILTER_S
            } else {
                0.0
            })),
            position_filter_s: Some(self.position_filter_s.unwrap_or(if noisy_position {
                DEFAULT_POSITION_FILTER_S
            } else {
                0.0
            })),
            ..*self
        }
    }

    /// A named configuration (see the module table).
    ///
    /// ```
    /// use sttrack::control::ControllerConfig;
    /// let c = ControllerConfig::named("speed-pid").unwrap();
    /// assert!(!c.longitudinal.station_loop && !c.compensation.enabled);
    /// assert!(ControllerConfig::named("mpc").unwrap().mpc.enabled);
    /// assert!(ControllerConfig::named("lqg").is_err());
    /// ```
    pub fn named(name: &str) -> Result<Self, ControlError> {
        let paper = Self::default();
        let off = CompensationSettings {
            enabled: false,
            ..CompensationSettings::default()
        };
        let speed_only = LongitudinalSettings {
            station_loop: false,
            ..LongitudinalSettings::default()
        };
        Ok(match name {
            "paper" => paper,
            "dual-pid" => Self {
                compensation: off,
                ..paper
            },
            "speed-pid" => Self {
                longitudinal: speed_only,
                compensation: off,
                ..paper
            },
            "speed-pid+comp" => Self {
                longitudinal: speed_only,
                ..paper
            },
            "stanley" => Self {
                lateral: LateralKind::Stanley,
                ..paper
            },
            "pure-pursuit" => Self {
                lateral: LateralKind::PurePursuit,
                ..paper
            },
            "mpc" => Self {
                mpc: MpcSettings {
                    enabled: true,
                    ..MpcSettings::default()
                },
                ..paper
            },
            other => return Err(ControlError::UnknownName(other.to_string())),
        })
    }

    /// Checks every setting; an error names the setting by its dotted key
    /// (`controller.lqr.r`).
    pub fn validate(&self) -> Result<(), ControlError> {
        self.mpc.validate()?;
        check_pid(&self.longitudinal.station, PID_KEYS_STATION)?;
        check_pid(&self.longitudinal.speed, PID_KEYS_SPEED)?;
        for q in self.lqr.q {
            check(
                "controller.lqr.q",
                q,
                q >= 0.0 && q.is_finite(),
                "must be finite and ≥ 0",
            )?;
        }
        for (key, v, ok, expected) in self
            .general_checks()
            .into_iter()
            .chain(self.lateral_checks())
        {
            check(key, v, ok, expected)?;
        }
        Ok(())
    }

    /// Range checks of the compensation, latency, filter and longitudinal settings.
    fn general_checks(&self) -> Vec<Check> {
        let (c, l) = (&self.compensation, &self.longitudinal);
        let latency = self.nominal_latency_s.unwrap_or(0.0);
        let filter = self.heading_filter_s.unwrap_or(0.0);
        vec![
            (
                "controller.compensation.t_omega_s",
                c.t_omega_s,
                c.t_omega_s > 0.0,
                "must be > 0",
            ),
            (
                "controller.compensation.guard_accel_mps2",
                c.guard_accel_mps2,
                c.guard_accel_mps2 >= 0.0 && c.guard_accel_mps2.is_finite(),
                "must be ≥ 0 and finite (0 = off)",
            ),
            (
                "controller.compensation.threshold_m",
                c.threshold_m,
                c.threshold_m >= 0.0,
                "must be ≥ 0",
            ),
            (
                "controller.nominal_latency_s",
                latency,
                (0.0..=10.0).contains(&latency),
                "must be in [0, 10] s",
            ),
            (
                "controller.heading_filter_s",
                filter,
                (0.0..=100.0).contains(&filter),
                "must be in [0, 100] s",
            ),
            (
                "controller.position_filter_s",
                self.position_filter_s.unwrap_or(0.0),
                (0.0..=100.0).contains(&self.position_filter_s.unwrap_or(0.0)),
                "must be in [0, 100] s",
            ),
            (
                "controller.longitudinal.lag_speedup",
                l.lag_speedup,
                (1.0..=10.0).contains(&l.lag_speedup),
                "must be in [1, 10]",
            ),
            (
                "controller.longitudinal.feedforward_gain",
                l.feedforward_gain,
                l.feedforward_gain.is_finite(),
                "must be finite",
            ),
        ]
    }

    /// Range checks of the lateral laws' settings (LQR, Stanley, pure pursuit).
    fn lateral_checks(&self) -> Vec<Check> {
        let (q, st, pp) = (&self.lqr, &self.stanley, &self.pure_pursuit);
        let finite_pos = |v: f64| v > 0.0 && v.is_finite();
        let finite_nonneg = |v: f64| v >= 0.0 && v.is_finite();
        vec![
            (
                "controller.lqr.q_steer",
                q.q_steer,
                finite_nonneg(q.q_steer),
                "must be finite and ≥ 0",
            ),
            (
                "controller.lqr.r",
                q.r,
                finite_pos(q.r),
                "must be finite and > 0",
            ),
            (
                "controller.lqr.lookahead_time_s",
                q.lookahead_time_s,
                (0.0..=10.0).contains(&q.lookahead_time_s),
                "must be in [0, 10] s",
            ),
            (
                "controller.lqr.lowpass_hz",
                q.lowpass_hz,
                finite_nonneg(q.lowpass_hz),
                "must be finite and ≥ 0",
            ),
            (
                "controller.stanley.k",
                st.k,
                finite_pos(st.k),
                "must be finite and > 0",
            ),
            (
                "controller.stanley.k_soft_mps",
                st.k_soft_mps,
                finite_pos(st.k_soft_mps),
                "must be finite and > 0",
            ),
            (
                "controller.stanley.k_heading",
                st.k_heading,
                st.k_heading.is_finite(),
                "must be finite",
            ),
            (
                "controller.pure_pursuit.lookahead_time_s",
                pp.lookahead_time_s,
                (0.0..=10.0).contains(&pp.lookahead_time_s),
                "must be in [0, 10] s",
            ),
            (
                "controller.pure_pursuit.min_lookahead_m",
                pp.min_lookahead_m,
                finite_pos(pp.min_lookahead_m),
                "must be finite and > 0",
            ),
            (
                "controller.pure_pursuit.max_lookahead_m",
                pp.max_lookahead_m,
                pp.max_lookahead_m >= pp.min_lookahead_m && pp.max_lookahead_m.is_finite(),
                "must be finite and ≥ min_lookahead_m",
            ),
        ]
    }
}

/// One range check: the dotted key, its value, whether it is valid, and what is expected.
type Check = (&'static str, f64, bool, &'static str);

/// Dotted keys of the PID fields in [`check_pid`]'s order.
type PidKeys = [&'static str; 5];
const PID_KEYS_STATION: PidKeys = [
    "controller.longitudinal.station.kp",
    "controller.longitudinal.station.ki",
    "controller.longitudinal.station.kd",
    "controller.longitudinal.station.integral_limit",
    "controller.longitudinal.station.output_limit",
];
const PID_KEYS_SPEED: PidKeys = [
    "controller.longitudinal.speed.kp",
    "controller.longitudinal.speed.ki",
    "controller.longitudinal.speed.kd",
    "controller.longitudinal.speed.integral_limit",
    "controller.longitudinal.speed.output_limit",
];

fn check_pid(g: &PidGains, keys: PidKeys) -> Result<(), ControlError> {
    let [kp, ki, kd, il, ol] = keys;
    check(
        kp,
        g.kp,
        g.kp >= 0.0 && g.kp.is_finite(),
        "must be finite and ≥ 0",
    )?;
    check(
        ki,
        g.ki,
        g.ki >= 0.0 && g.ki.is_finite(),
        "must be finite and ≥ 0",
    )?;
    check(
        kd,
        g.kd,
        g.kd >= 0.0 && g.kd.is_finite(),
        "must be finite and ≥ 0",
    )?;
    check(il, g.integral_limit, g.integral_limit >= 0.0, "must be ≥ 0")?;
    check(
        ol,
        g.output_limit,
        g.output_limit > 0.0,
        "must be > 0 (inf: no limit)",
    )
}

pub(super) fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ControlError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(ControlError::OutOfRange {
            field,
            value,
            expected,
        })
    }
}
