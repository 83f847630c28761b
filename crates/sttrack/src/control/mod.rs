//! Controllers: LQR lateral (+ Stanley and pure-pursuit baselines), dual-PID longitudinal and
//! the lead–lag acceleration compensation, combined behind one [`Controller::step`].
//!
//! Every named configuration ([`ControllerConfig::named`]) runs through the same code path;
//! they differ only in settings:
//!
//! | name | lateral | longitudinal | compensation |
//! |---|---|---|---|
//! | `paper` | LQR | station PID → speed PID + accel feedforward | eq. 7 |
//! | `dual-pid` | LQR | station PID → speed PID + feedforward | off |
//! | `speed-pid` | LQR | speed PID + feedforward (Autoware-style, no station loop) | off |
//! | `speed-pid+comp` | LQR | speed PID + feedforward | eq. 7 |
//! | `stanley` | Stanley | as `paper` | eq. 7 |
//! | `pure-pursuit` | pure pursuit | as `paper` | eq. 7 |

pub mod compensation;
pub mod dare;
pub mod lqr;
pub mod pid;

use crate::angle::wrap_pi;
use crate::judgement::lead_lag;
use crate::road::{Projection, ReferencePath};
use crate::trajectory::State;
use crate::vehicle::{Commands, Measured, VehicleParams};
use compensation::{CompensationSettings, a_compensation};
use lqr::{GainPoint, GainTable, LqrSettings, Scheduling};
use pid::{Pid, PidGains, PidTerms};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Names accepted by [`ControllerConfig::named`].
pub const CONTROLLER_NAMES: [&str; 6] = [
    "paper",
    "dual-pid",
    "speed-pid",
    "speed-pid+comp",
    "stanley",
    "pure-pursuit",
];

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// Unknown configuration name.
    #[error(
        "unknown controller `{0}` (expected one of: paper, dual-pid, speed-pid, speed-pid+comp, stanley, pure-pursuit)"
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// Lateral controller choice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum LateralSettings {
    /// LQR on the bicycle error model.
    Lqr(LqrSettings),
    /// Stanley, with the same curvature feedforward as the LQR.
    Stanley(StanleySettings),
    /// Pure pursuit from the rear axle.
    PurePursuit(PurePursuitSettings),
}

/// Longitudinal settings: station PID (its output corrects the target speed) then speed PID,
/// plus the target acceleration as feedforward. With `station_loop` off it is the speed-only
/// PID.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
        }
    }
}

/// A complete controller configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Lateral controller.
    pub lateral: LateralSettings,
    /// Longitudinal controller.
    pub longitudinal: LongitudinalSettings,
    /// Lead–lag acceleration compensation.
    pub compensation: CompensationSettings,
}

impl Default for ControllerConfig {
    /// The `paper` configuration.
    fn default() -> Self {
        Self {
            lateral: LateralSettings::Lqr(LqrSettings::default()),
            longitudinal: LongitudinalSettings::default(),
            compensation: CompensationSettings::default(),
        }
    }
}

impl ControllerConfig {
    /// A named configuration (see the module table).
    ///
    /// ```
    /// use sttrack::control::ControllerConfig;
    /// let c = ControllerConfig::named("speed-pid").unwrap();
    /// assert!(!c.longitudinal.station_loop && !c.compensation.enabled);
    /// assert!(ControllerConfig::named("mpc").is_err());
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
                lateral: LateralSettings::Stanley(StanleySettings::default()),
                ..paper
            },
            "pure-pursuit" => Self {
                lateral: LateralSettings::PurePursuit(PurePursuitSettings::default()),
                ..paper
            },
            other => return Err(ControlError::UnknownName(other.to_string())),
        })
    }

    /// Checks every setting.
    pub fn validate(&self) -> Result<(), ControlError> {
        let c = &self.compensation;
        check(
            "comp.t_omega_s",
            c.t_omega_s,
            c.t_omega_s > 0.0,
            "must be > 0",
        )?;
        check(
            "comp.threshold_m",
            c.threshold_m,
            c.threshold_m >= 0.0,
            "must be ≥ 0",
        )?;
        let l = &self.longitudinal;
        for (f, g) in [("station", &l.station), ("speed", &l.speed)] {
            let _ = f;
            check("pid.kp", g.kp, g.kp >= 0.0, "must be ≥ 0")?;
            check("pid.ki", g.ki, g.ki >= 0.0, "must be ≥ 0")?;
            check("pid.kd", g.kd, g.kd >= 0.0, "must be ≥ 0")?;
            check(
                "pid.integral_limit",
                g.integral_limit,
                g.integral_limit >= 0.0,
                "must be ≥ 0",
            )?;
            check(
                "pid.output_limit",
                g.output_limit,
                g.output_limit > 0.0,
                "must be > 0",
            )?;
        }
        check(
            "feedforward_gain",
            l.feedforward_gain,
            l.feedforward_gain.is_finite(),
            "must be finite",
        )?;
        match &self.lateral {
            LateralSettings::Lqr(s) => {
                for q in s.q {
                    check("lqr.q", q, q >= 0.0 && q.is_finite(), "must be ≥ 0")?;
                }
                check("lqr.q_steer", s.q_steer, s.q_steer >= 0.0, "must be ≥ 0")?;
                check("lqr.r", s.r, s.r > 0.0, "must be > 0")?;
                check(
                    "lqr.lookahead_time_s",
                    s.lookahead_time_s,
                    s.lookahead_time_s >= 0.0,
                    "must be ≥ 0",
                )?;
                check(
                    "lqr.lowpass_hz",
                    s.lowpass_hz,
                    s.lowpass_hz >= 0.0,
                    "must be ≥ 0",
                )?;
            }
            LateralSettings::Stanley(s) => {
                check("stanley.k", s.k, s.k > 0.0, "must be > 0")?;
                check(
                    "stanley.k_soft_mps",
                    s.k_soft_mps,
                    s.k_soft_mps > 0.0,
                    "must be > 0",
                )?;
            }
            LateralSettings::PurePursuit(s) => {
                check(
                    "pure_pursuit.lookahead_time_s",
                    s.lookahead_time_s,
                    s.lookahead_time_s >= 0.0,
                    "must be ≥ 0",
                )?;
                check(
                    "pure_pursuit.min_lookahead_m",
                    s.min_lookahead_m,
                    s.min_lookahead_m > 0.0,
                    "must be > 0",
                )?;
                check(
                    "pure_pursuit.max_lookahead_m",
                    s.max_lookahead_m,
                    s.max_lookahead_m >= s.min_lookahead_m,
                    "must be ≥ min_lookahead_m",
                )?;
            }
        }
        Ok(())
    }
}

fn check(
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

/// What the controller sees at one step.
#[derive(Clone, Copy)]
pub struct ControlInput<'a> {
    /// Time, s (target trajectory base).
    pub t: f64,
    /// Measured vehicle state.
    pub meas: Measured,
    /// Target trajectory state at `t`.
    pub target: State,
    /// Projection of the measured centre of gravity on the reference path.
    pub matched: Projection,
    /// The reference path (for look-ahead poses).
    pub path: &'a dyn ReferencePath,
}

/// Every internal term of one step (one row of `control.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlTerms {
    /// Time, s.
    pub t: f64,
    /// Lateral error e (left positive), m.
    pub lateral_error_m: f64,
    /// Its rate, m/s.
    pub lateral_error_rate_mps: f64,
    /// Heading error ψ − ψ_path, rad.
    pub heading_error_rad: f64,
    /// Its rate, rad/s.
    pub heading_error_rate_radps: f64,
    /// Steering feedback −K·x, rad.
    pub steer_feedback_rad: f64,
    /// Steering curvature feedforward, rad.
    pub steer_feedforward_rad: f64,
    /// Steering command after limits and filter, rad.
    pub steer_cmd_rad: f64,
    /// Lead–lag Δp (station error, lead positive), m.
    pub station_error_m: f64,
    /// Station PID proportional term, m/s.
    pub station_p: f64,
    /// Station PID integral term, m/s.
    pub station_i: f64,
    /// Station PID derivative term, m/s.
    pub station_d: f64,
    /// Speed correction from the station loop, m/s.
    pub speed_correction_mps: f64,
    /// Speed error (target + correction − measured), m/s.
    pub speed_error_mps: f64,
    /// Speed PID proportional term, m/s².
    pub speed_p: f64,
    /// Speed PID integral term, m/s².
    pub speed_i: f64,
    /// Speed PID derivative term, m/s².
    pub speed_d: f64,
    /// Target acceleration feedforward, m/s².
    pub accel_feedforward_mps2: f64,
    /// Lead–lag compensation a_comp, m/s².
    pub accel_compensation_mps2: f64,
    /// Acceleration command after limits, m/s².
    pub accel_cmd_mps2: f64,
}

enum Lateral {
    Lqr {
        s: LqrSettings,
        table: Option<GainTable>,
        delay_steps: usize,
        history: std::collections::VecDeque<f64>,
    },
    Stanley(StanleySettings),
    PurePursuit(PurePursuitSettings),
}

/// The combined lateral + longitudinal controller.
///
/// ```
/// use sttrack::control::{Controller, ControllerConfig};
/// let c = Controller::new(&ControllerConfig::named("paper").unwrap(), &Default::default(), 0.01).unwrap();
/// assert_eq!(c.period_s(), 0.01);
/// ```
pub struct Controller {
    cfg: ControllerConfig,
    p: VehicleParams,
    dt: f64,
    lateral: Lateral,
    station: Pid,
    speed: Pid,
    last_accel_sat: i8,
    last_steer: f64,
    filtered_steer: Option<f64>,
}

impl Controller {
    /// Builds a controller for the vehicle model `p` (nominal parameters the design uses) at
    /// control period `dt`. Validates the configuration and precomputes the gain table.
    pub fn new(cfg: &ControllerConfig, p: &VehicleParams, dt: f64) -> Result<Self, ControlError> {
        cfg.validate()?;
        check(
            "dt",
            dt,
            dt > 0.0 && dt <= 1.0,
            "control period must be in (0, 1] s",
        )?;
        let lateral = match cfg.lateral {
            LateralSettings::Lqr(s) => {
                let table = match s.scheduling {
                    Scheduling::Table => {
                        Some(GainTable::build(p, dt, &s).map_err(|e| ControlError::Lqr {
                            speed_mps: f64::NAN,
                            source: e,
                        })?)
                    }
                    Scheduling::PerStep => {
                        // validate the design once up front
                        lqr::gain_point(p, 20.0, dt, &s).map_err(|e| ControlError::Lqr {
                            speed_mps: 20.0,
                            source: e,
                        })?;
                        None
                    }
                };
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let delay_steps = if s.delay_compensation {
                    (p.steer_delay_s / dt).round() as usize
                } else {
                    0
                };
                Lateral::Lqr {
                    s,
                    table,
                    delay_steps,
                    history: std::collections::VecDeque::with_capacity(delay_steps + 1),
                }
            }
            LateralSettings::Stanley(s) => Lateral::Stanley(s),
            LateralSettings::PurePursuit(s) => Lateral::PurePursuit(s),
        };
        Ok(Self {
            cfg: *cfg,
            p: p.clone(),
            dt,
            lateral,
            station: Pid::new(cfg.longitudinal.station),
            speed: Pid::new(cfg.longitudinal.speed),
            last_accel_sat: 0,
            last_steer: 0.0,
            filtered_steer: None,
        })
    }

    /// Control period, s.
    pub fn period_s(&self) -> f64 {
        self.dt
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// One control step: commands and every internal term.
    pub fn step(&mut self, inp: &ControlInput<'_>) -> (Commands, ControlTerms) {
        let mut terms = ControlTerms {
            t: inp.t,
            ..ControlTerms::default()
        };
        let steer = self.lateral_step(inp, &mut terms);
        let accel = self.longitudinal_step(inp, &mut terms);
        (
            Commands {
                steer_rad: steer,
                accel_mps2: accel,
            },
            terms,
        )
    }

    fn lateral_step(&mut self, inp: &ControlInput<'_>, terms: &mut ControlTerms) -> f64 {
        let m = &inp.meas;
        let p = &self.p;
        let pose = inp.matched.pose;
        let e = inp.matched.offset;
        let epsi = wrap_pi(m.yaw - pose.heading);
        let (se, ce) = epsi.sin_cos();
        let e_dot = m.vy * ce + m.vx * se;
        let s_dot = (m.vx * ce - m.vy * se) / (1.0 - pose.curvature * e).max(0.1);
        let epsi_dot = m.yaw_rate - pose.curvature * s_dot;
        terms.lateral_error_m = e;
        terms.lateral_error_rate_mps = e_dot;
        terms.heading_error_rad = epsi;
        terms.heading_error_rate_radps = epsi_dot;
        let v = m.vx.max(0.0);
        let l = p.wheelbase_m();
        let (raw, ff, lowpass_hz) = match &mut self.lateral {
            Lateral::Lqr {
                s,
                table,
                delay_steps,
                history,
            } => {
                let g = match table {
                    Some(t) => t.at(v),
                    None => lqr::gain_point(p, v, self.dt, s).unwrap_or(lqr::GainPoint {
                        // a failed per-step design (not seen in practice: the design is checked
                        // at construction) steers by feedforward only for this step
                        v,
                        k: [0.0; 5],
                        phi: [[0.0; 5]; 5],
                        gamma: [0.0; 5],
                    }),
                };
                let kappa = if s.lookahead_time_s > 0.0 {
                    inp.path.pose_at(pose.s + v * s.lookahead_time_s).curvature
                } else {
                    pose.curvature
                };
                // equilibrium of the error model in a steady turn of curvature κ
                let (delta_ss, epsi_ss) = steady_turn(p, kappa, v);
                let n = if s.actuator_state { 5 } else { 4 };
                let mut xi = [
                    e,
                    e_dot,
                    epsi - epsi_ss,
                    epsi_dot,
                    if n == 5 { m.steer - delta_ss } else { 0.0 },
                ];
                // predict over the steering delay with the commands already in the pipe
                for &u in history.iter() {
                    xi = predict(&g, &xi, u - delta_ss, n);
                }
                let fb: f64 = -(0..n).map(|i| g.k[i] * xi[i]).sum::<f64>();
                let ff = delta_ss;
                let raw = fb + ff;
                terms.steer_feedback_rad = fb;
                let lp = s.lowpass_hz;
                let d = *delay_steps;
                let out = self.limit_steer(raw, lp);
                if let Lateral::Lqr { history, .. } = &mut self.lateral
                    && d > 0
                {
                    {
                        history.push_back(out);
                        while history.len() > d {
                            history.pop_front();
                        }
                    }
                }
                terms.steer_feedforward_rad = ff;
                terms.steer_cmd_rad = out;
                return out;
            }
            Lateral::Stanley(s) => {
                let kappa = pose.curvature;
                let ff = l * kappa + p.understeer_gradient() * v * v * kappa;
                let e_front = e + p.lf_m * se;
                let fb = -s.k_heading * epsi - (s.k * e_front).atan2(v + s.k_soft_mps);
                terms.steer_feedback_rad = fb;
                (fb + ff, ff, 0.0)
            }
            Lateral::PurePursuit(s) => {
                let ld = (s.lookahead_time_s * v).clamp(s.min_lookahead_m, s.max_lookahead_m);
                let tp = inp.path.pose_at(pose.s + ld);
                let (sy, cy) = m.yaw.sin_cos();
                let (rx, ry) = (m.x - p.lr_m * cy, m.y - p.lr_m * sy);
                let (dx, dy) = (tp.x - rx, tp.y - ry);
                let lat = -dx * sy + dy * cy;
                let d2 = (dx * dx + dy * dy).max(1e-6);
                let delta = (2.0 * l * lat / d2).atan();
                terms.steer_feedback_rad = delta;
                (delta, 0.0, 0.0)
            }
        };
        let out = self.limit_steer(raw, lowpass_hz);
        terms.steer_feedforward_rad = ff;
        terms.steer_cmd_rad = out;
        out
    }

    fn limit_steer(&mut self, raw: f64, lowpass_hz: f64) -> f64 {
        let p = &self.p;
        let mut u = raw.clamp(-p.max_steer_rad, p.max_steer_rad);
        if lowpass_hz > 0.0 {
            let tau = 1.0 / (2.0 * std::f64::consts::PI * lowpass_hz);
            let a = self.dt / (tau + self.dt);
            let y = self.filtered_steer.map_or(u, |y| y + a * (u - y));
            self.filtered_steer = Some(y);
            u = y;
        }
        let du = p.max_steer_rate_radps * self.dt;
        u = u.clamp(self.last_steer - du, self.last_steer + du);
        if !u.is_finite() {
            u = self.last_steer;
        }
        self.last_steer = u;
        u
    }

    fn longitudinal_step(&mut self, inp: &ControlInput<'_>, terms: &mut ControlTerms) -> f64 {
        let m = &inp.meas;
        let l = &self.cfg.longitudinal;
        let (dp, _) = lead_lag(&inp.target, m.x, m.y, 1e-3);
        terms.station_error_m = dp;
        let st = if l.station_loop {
            self.station.step(-dp, self.dt, self.last_accel_sat)
        } else {
            PidTerms::default()
        };
        terms.station_p = st.p;
        terms.station_i = st.i;
        terms.station_d = st.d;
        terms.speed_correction_mps = st.out;
        let ev = inp.target.v + st.out - m.vx;
        terms.speed_error_mps = ev;
        let sp = self.speed.step(ev, self.dt, self.last_accel_sat);
        terms.speed_p = sp.p;
        terms.speed_i = sp.i;
        terms.speed_d = sp.d;
        let ff = l.feedforward_gain * inp.target.accel.unwrap_or(0.0);
        terms.accel_feedforward_mps2 = ff;
        let c = &self.cfg.compensation;
        let comp = if c.enabled {
            a_compensation(dp, c.threshold_m, c.t_omega_s)
        } else {
            0.0
        };
        terms.accel_compensation_mps2 = comp;
        let raw = ff + sp.out + comp;
        let out = raw.clamp(self.p.min_accel_mps2, self.p.max_accel_mps2);
        self.last_accel_sat = if raw > out {
            1
        } else if raw < out {
            -1
        } else {
            0
        };
        let out = if out.is_finite() { out } else { 0.0 };
        terms.accel_cmd_mps2 = out;
        out
    }
}

/// Steady turn of curvature `κ` at speed `v`: road-wheel angle `δ_ss = L κ + K_V v² κ`
/// (geometric plus understeer term) and the heading error the error model settles at,
/// `e_ψ,ss = l_f m v² κ /(C_r L) − l_r κ` (Rajamani §3.2). The LQR regulates the deviation
/// from this equilibrium, which is equivalent to Rajamani's feedforward
/// `δ_ff = δ_ss + k₃ e_ψ,ss` (plus `k₅ δ_ss` with the actuator state).
pub fn steady_turn(p: &VehicleParams, kappa: f64, v: f64) -> (f64, f64) {
    let l = p.wheelbase_m();
    let delta_ss = l * kappa + p.understeer_gradient() * v * v * kappa;
    let epsi_ss = p.lf_m * p.mass_kg * v * v * kappa / (p.cr_n_per_rad * l) - p.lr_m * kappa;
    (delta_ss, epsi_ss)
}

fn predict(g: &GainPoint, x: &[f64; 5], u: f64, n: usize) -> [f64; 5] {
    let mut o = [0.0; 5];
    for (i, oi) in o.iter_mut().enumerate().take(n) {
        let mut acc = g.gamma[i] * u;
        for (j, xj) in x.iter().enumerate().take(n) {
            acc += g.phi[i][j] * xj;
        }
        *oi = acc;
    }
    o
}

#[cfg(test)]
mod tests {
    use super::compensation::a_compensation;
    use super::dare::{DareOptions, Discrete, design};
    use super::pid::{Pid, PidGains};
    use nalgebra::{Matrix2, Matrix2x1};
    use proptest::prelude::*;

    proptest! {
        /// Eq. 7's structure without restating its formula: zero inside the band, opposing the
        /// error outside it, proportional to the excess beyond the band (doubling the excess
        /// doubles it), inversely proportional to T_ω² (doubling T_ω quarters it), odd in Δp.
        /// Together with one hand-worked value (the doc test: 1 m beyond the band at T_ω = 2 s
        /// → −2·1/4 = −0.5 m/s²) these fix eq. 7 completely; the closed-loop effect is checked
        /// against a hand-derived closed form in tests/closed_loop.rs.
        #[test]
        fn compensation_opposes_the_error_and_scales_with_excess_and_t_omega(dp in -20.0..20.0_f64, th in 0.0..2.0_f64, tw in 0.5..10.0_f64) {
            let a = a_compensation(dp, th, tw);
            if dp.abs() <= th {
                prop_assert_eq!(a, 0.0);
            } else {
                prop_assert!(a * dp < 0.0);
                let excess = dp - th * dp.signum();
                let a2 = a_compensation(dp + excess, th, tw);
                prop_assert!((a2 - 2.0 * a).abs() <= 1e-12 * a.abs().max(1.0));
                let a4 = a_compensation(dp, th, 2.0 * tw);
                prop_assert!((4.0 * a4 - a).abs() <= 1e-12 * a.abs().max(1.0));
                prop_assert_eq!(a_compensation(-dp, th, tw), -a);
            }
        }

        #[test]
        fn dare_on_random_controllable_pairs(a11 in -1.5..1.5_f64, a12 in -1.0..1.0_f64, a21 in -1.0..1.0_f64,
                                             a22 in -1.5..1.5_f64, b2 in 0.1..2.0_f64, r in 0.01..100.0_f64) {
            let a = Matrix2::new(a11, a12, a21, a22);
            let b = Matrix2x1::new(0.0, b2);
            // controllable iff a12 ≠ 0 (B = [0, b2])
            prop_assume!(a12.abs() > 0.05);
            let d = design(Discrete { phi: a, gamma: b }, Matrix2::identity(), r, &DareOptions::default()).unwrap();
            prop_assert!(d.dare.residual < 1e-9);
            prop_assert!(d.closed_loop_radius < 1.0);
        }

        #[test]
        fn pid_respects_limits(errors in proptest::collection::vec(-100.0..100.0_f64, 1..50)) {
            let g = PidGains { kp: 3.0, ki: 2.0, kd: 0.1, integral_limit: 0.5, output_limit: 2.0 };
            let mut pid = Pid::new(g);
            for e in errors {
                let t = pid.step(e, 0.01, 0);
                prop_assert!(t.out.abs() <= 2.0 && t.i.abs() <= 0.5);
            }
        }
    }
}
