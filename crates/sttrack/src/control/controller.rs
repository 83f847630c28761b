//! [`Controller`]: the lateral law and the dual-PID longitudinal loop with the lead–lag
//! compensation, stepped once per control period.

use super::compensation::{BandGuard, a_compensation};
use super::config::{
    ControlError, ControllerConfig, LateralKind, PurePursuitSettings, StanleySettings, check,
};
use super::lqr::{self, GainPoint, GainTable, LqrSettings, Scheduling};
use super::mpc::{Mpc, MpcInput};
use super::pid::{Pid, PidTerms};
use super::predictor::Predictor;
use crate::angle::wrap_pi;
use crate::judgement::lead_lag;
use crate::road::{Projection, ReferencePath};
use crate::trajectory::{State, Trajectory};
use crate::vehicle::{Commands, Measured, VehicleParams, grade_decel_mps2};
use serde::{Deserialize, Serialize};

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
    /// The whole target trajectory, for controllers that preview it (the MPC); `None`
    /// makes the MPC extrapolate the target at its current speed and acceleration.
    pub preview: Option<&'a Trajectory>,
    /// Target state [`Controller::preview_s`] after `t` (when the longitudinal command will
    /// act), if the caller has the target trajectory; `None`: the loop uses `target`.
    pub target_ahead: Option<State>,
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
    /// MPC solve status code (0 not run, 1 unconstrained optimum feasible, 2 solved by
    /// Clarabel, 3 almost solved, 4 infeasible, 5 iteration limit, 6 numerical error; 4–6
    /// mean the fallback law produced this step's commands).
    pub mpc_status: u8,
    /// MPC constraint rows active at the solution.
    pub mpc_active_constraints: u32,
}

/// Numeric failures the controller recovered from, counted over a run (`run.json`
/// `control_faults`). All zero in a healthy run; any non-zero count means the commands of
/// those steps were not the control law's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ControlFaults {
    /// Steps whose per-step LQR design failed (`lqr.scheduling = "per-step"`); that step
    /// steered by the curvature feedforward alone.
    pub lqr_design_failures: u64,
    /// Steps whose steering command was NaN or infinite; the previous command was held.
    pub non_finite_steer: u64,
    /// Steps whose acceleration command was NaN or infinite; 0 m/s² was commanded.
    pub non_finite_accel: u64,
    /// Steps whose MPC solve failed (infeasible, iteration limit, numerical error); the
    /// fallback law (LQR + PID) produced that step's commands.
    pub mpc_solve_failures: u64,
    /// MPC constraint rows active at the solution, summed over all steps (not a fault: how
    /// often the limits shaped the commands; not counted in [`Self::total`]).
    pub mpc_active_constraints: u64,
    /// MPC steps with at least one active constraint (not a fault; not in [`Self::total`]).
    pub mpc_constrained_steps: u64,
}

impl ControlFaults {
    /// Total number of faulty steps.
    pub fn total(&self) -> u64 {
        self.lqr_design_failures
            + self.non_finite_steer
            + self.non_finite_accel
            + self.mpc_solve_failures
    }
}

enum Lateral {
    Lqr {
        s: LqrSettings,
        table: Option<Box<GainTable>>,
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
    faults: ControlFaults,
    mpc: Option<Mpc>,
    predictor: Predictor,
    nominal_latency_s: f64,
    heading_filter: super::HeadingFilter,
    steer_when_acting: f64,
}

impl Controller {
    /// Builds a controller for the vehicle model `p` (nominal parameters the design uses) at
    /// control period `dt`. Validates the configuration and checks the LQR design at 20 m/s
    /// (the gain table's other speeds are designed when a run first reaches them; a failure
    /// there is counted in [`ControlFaults::lqr_design_failures`]).
    ///
    /// Errors: a setting out of range ([`ControllerConfig::validate`]), a model parameter out
    /// of range (the model's delays must be within [0, 2] s), a control period outside
    /// [0.001, 1] s, or a failed gain design at 20 m/s.
    pub fn new(cfg: &ControllerConfig, p: &VehicleParams, dt: f64) -> Result<Self, ControlError> {
        cfg.validate()?;
        p.validate()?;
        check(
            "simulation.dt_s",
            dt,
            (1e-3..=1.0).contains(&dt),
            "control period must be in [0.001, 1] s",
        )?;
        let lateral = match cfg.lateral {
            LateralKind::Lqr => {
                let s = cfg.lqr;
                let table = match s.scheduling {
                    Scheduling::Table => {
                        Some(Box::new(GainTable::lazy(p, dt, &s).map_err(|e| {
                            ControlError::Lqr {
                                speed_mps: 20.0,
                                source: e,
                            }
                        })?))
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
            LateralKind::Stanley => Lateral::Stanley(cfg.stanley),
            LateralKind::PurePursuit => Lateral::PurePursuit(cfg.pure_pursuit),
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
            faults: ControlFaults::default(),
            mpc: cfg.mpc.enabled.then(|| Mpc::new(&cfg.mpc, p, dt)),
            predictor: Predictor::new(p, dt),
            steer_when_acting: 0.0,
            nominal_latency_s: cfg.nominal_latency_s.unwrap_or(0.0),
            heading_filter: super::HeadingFilter::with_position(
                cfg.heading_filter_s.unwrap_or(0.0),
                cfg.position_filter_s.unwrap_or(0.0),
                dt,
            ),
        })
    }

    /// How far ahead of the control time the longitudinal loop wants the target
    /// ([`ControlInput::target_ahead`]), s: the model's acceleration delay plus lag when the
    /// loop is actuator-aware, else 0.
    pub fn preview_s(&self) -> f64 {
        let l = &self.cfg.longitudinal;
        if l.actuator_aware {
            self.p.accel_delay_s + self.p.accel_tau_s / l.lag_speedup
        } else {
            0.0
        }
    }

    /// Control period, s.
    pub fn period_s(&self) -> f64 {
        self.dt
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The numeric failures counted so far.
    pub fn faults(&self) -> ControlFaults {
        self.faults
    }

    /// One control step: commands and every internal term. With latency compensation the
    /// measurement's heading is first smoothed (when `heading_filter_s` > 0), predicted
    /// from its stamp to `inp.t` and projected on the path again (warm-started at the measured
    /// projection).
    pub fn step(&mut self, inp: &ControlInput<'_>) -> (Commands, ControlTerms) {
        let mut terms = ControlTerms {
            t: inp.t,
            ..ControlTerms::default()
        };
        let predicted = self.cfg.latency_compensation.then(|| {
            let filtered = self.heading_filter.filter(&inp.meas);
            if inp.path.has_grade() {
                self.predictor
                    .set_grade(inp.path.grade_at(inp.matched.pose.s));
            }
            let meas = self
                .predictor
                .predict(&filtered, inp.t, self.nominal_latency_s);
            // predicted to where it was measured (no latency): the runner's projection holds
            let moved = meas.x != inp.meas.x || meas.y != inp.meas.y;
            let matched = if moved {
                crate::closed_loop::project_extended(
                    inp.path,
                    meas.x,
                    meas.y,
                    Some(inp.matched.pose.s),
                    f64::INFINITY,
                )
                .unwrap_or(inp.matched)
            } else {
                inp.matched
            };
            ControlInput {
                meas,
                matched,
                ..*inp
            }
        });
        let inp = predicted.as_ref().unwrap_or(inp);
        let (err, s_dot) = error_state(inp);
        terms.lateral_error_m = err.e;
        terms.lateral_error_rate_mps = err.e_dot;
        terms.heading_error_rad = err.epsi;
        terms.heading_error_rate_radps = err.epsi_dot;
        let (steer, accel) = match self.mpc_step(inp, &err, s_dot, &mut terms) {
            Some(c) => c,
            None => {
                let steer = self.lateral_step(inp, &err, &mut terms);
                (steer, self.longitudinal_step(inp, &mut terms))
            }
        };
        self.record(steer, accel);
        let cmd = Commands {
            steer_rad: steer,
            accel_mps2: accel,
        };
        self.predictor.record(inp.t, cmd);
        (cmd, terms)
    }

    /// The MPC's commands, or `None` when no MPC is configured or its solve failed (the
    /// failure is counted and the fallback law runs).
    fn mpc_step(
        &mut self,
        inp: &ControlInput<'_>,
        err: &ErrorState,
        s_dot: f64,
        terms: &mut ControlTerms,
    ) -> Option<(f64, f64)> {
        let mpc = self.mpc.as_mut()?;
        let m = &inp.meas;
        let out = mpc.step(&MpcInput {
            t: inp.t,
            lateral: [err.e, err.e_dot, err.epsi, err.epsi_dot],
            steer_rad: m.steer,
            position: [m.x, m.y],
            // the predictor has already brought the measurement to the present (or, with
            // latency compensation off, the controller treats it as current)
            measurement_age_s: 0.0,
            station_rate_mps: s_dot,
            matched_s: inp.matched.pose.s,
            target: inp.target,
            preview: inp.preview,
            path: inp.path,
        });
        terms.mpc_status = out.status.code();
        terms.mpc_active_constraints = u32::try_from(out.active_constraints).unwrap_or(u32::MAX);
        if !out.status.is_ok() {
            self.faults.mpc_solve_failures += 1;
            return None;
        }
        self.faults.mpc_active_constraints += out.active_constraints as u64;
        self.faults.mpc_constrained_steps += u64::from(out.active_constraints > 0);
        terms.station_error_m = out.station_error_m;
        terms.speed_error_mps = inp.target.v - m.vx;
        terms.steer_feedforward_rad = out.steer_feedforward_rad;
        terms.steer_feedback_rad = out.steer_rad - out.steer_feedforward_rad;
        terms.steer_cmd_rad = out.steer_rad;
        terms.accel_feedforward_mps2 = out.accel_feedforward_mps2;
        terms.accel_cmd_mps2 = out.accel_mps2;
        // the fallback law continues from the MPC's commands without a jump
        self.last_steer = out.steer_rad;
        if self.filtered_steer.is_some() {
            self.filtered_steer = Some(out.steer_rad);
        }
        self.last_accel_sat = 0;
        Some((out.steer_rad, out.accel_mps2))
    }

    /// Records the commands sent (whichever law produced them) in the LQR's and the MPC's
    /// delay pipes.
    fn record(&mut self, steer: f64, accel: f64) {
        if let Lateral::Lqr {
            delay_steps,
            history,
            ..
        } = &mut self.lateral
            && *delay_steps > 0
        {
            history.push_back(steer);
            while history.len() > *delay_steps {
                history.pop_front();
            }
        }
        if let Some(mpc) = self.mpc.as_mut() {
            mpc.record(steer, accel);
        }
    }

    fn lateral_step(
        &mut self,
        inp: &ControlInput<'_>,
        err: &ErrorState,
        terms: &mut ControlTerms,
    ) -> f64 {
        // the steering angle when this command starts to act: the LQR's prediction over the
        // delay, else the measured angle
        self.steer_when_acting = inp.meas.steer;
        let (raw, ff, lowpass_hz) = match &self.lateral {
            Lateral::Lqr { .. } => self.lqr_steer(inp, err),
            Lateral::Stanley(s) => stanley_steer(s, &self.p, inp, err),
            Lateral::PurePursuit(s) => pure_pursuit_steer(s, &self.p, inp),
        };
        terms.steer_feedback_rad = raw - ff;
        let out = self.limit_steer(raw, lowpass_hz);
        terms.steer_feedforward_rad = ff;
        terms.steer_cmd_rad = out;
        out
    }

    /// The LQR law: `−K·ξ` on the error state relative to the steady turn, predicted over the
    /// steering delay with the commands already sent, plus `δ_ss`. Returns (raw command,
    /// feedforward, low-pass cut-off).
    fn lqr_steer(&mut self, inp: &ControlInput<'_>, err: &ErrorState) -> (f64, f64, f64) {
        let Lateral::Lqr {
            s, table, history, ..
        } = &mut self.lateral
        else {
            return (0.0, 0.0, 0.0);
        };
        let p = &self.p;
        let m = &inp.meas;
        let v = m.vx.max(0.0);
        let pose = inp.matched.pose;
        let design = match table {
            Some(t) => t.at(v),
            None => lqr::gain_point(p, v, self.dt, s),
        };
        let g = design.unwrap_or_else(|_| {
            // a failed design (per step, or of a table node when first reached) steers by
            // feedforward only for this step, and is counted
            self.faults.lqr_design_failures += 1;
            GainPoint {
                v,
                k: [0.0; 5],
                phi: [[0.0; 5]; 5],
                gamma: [0.0; 5],
            }
        });
        let (s, history) = (&*s, &*history);
        let ahead_s = s.lookahead_time_s
            + if s.feedforward_at_delay {
                p.steer_delay_s
            } else {
                0.0
            };
        let s_ff = pose.s + v * ahead_s;
        let kappa = if self.cfg.steer_anti_windup {
            // the curvature at s_ff and at the feasibility stations beyond it, in one walk
            let mut st = [s_ff; 1 + FEASIBLE_AHEAD_S.len()];
            for (x, t) in st.iter_mut().skip(1).zip(FEASIBLE_AHEAD_S) {
                *x = s_ff + v * t;
            }
            let mut k = [0.0; 1 + FEASIBLE_AHEAD_S.len()];
            inp.path.curvatures_at(&st, &mut k);
            let (k0, ahead) = k.split_at(1);
            let kappa = if ahead_s > 0.0 {
                k0.first().copied().unwrap_or(pose.curvature)
            } else {
                pose.curvature
            };
            rate_feasible_curvature(p, v, kappa, ahead)
        } else if ahead_s > 0.0 {
            inp.path.curvature_at(s_ff)
        } else {
            pose.curvature
        };
        // equilibrium of the error model in a steady turn of curvature κ
        let (delta_ss, epsi_ss) = steady_turn(p, kappa, v);
        let n = if s.actuator_state { 5 } else { 4 };
        let mut xi = [
            err.e,
            err.e_dot,
            err.epsi - epsi_ss,
            err.epsi_dot,
            if n == 5 { m.steer - delta_ss } else { 0.0 },
        ];
        // predict over the steering delay with the commands already in the pipe
        for &u in history {
            xi = predict(&g, &xi, u - delta_ss, n);
        }
        if n == 5 {
            self.steer_when_acting = xi[4] + delta_ss;
        }
        let fb: f64 = -(0..n).map(|i| g.k[i] * xi[i]).sum::<f64>();
        (fb + delta_ss, delta_ss, s.lowpass_hz)
    }

    /// Angle limit, optional low-pass, command rate limit and — with
    /// `controller.steer_anti_windup` — the actuator's linear band: the plant's steering
    /// follows `δ̇ = clamp((u − δ)/τ, ±rate)`, which is linear (what the LQR's actuator state
    /// and delay prediction assume) only while `|u − δ| ≤ rate·τ`; the command is kept inside
    /// that band around the angle predicted for when it acts, so the model never believes in
    /// steering the rate limit will not deliver.
    fn limit_steer(&mut self, raw: f64, lowpass_hz: f64) -> f64 {
        let p = &self.p;
        let mut u = raw;
        if self.cfg.steer_anti_windup {
            let band = p.max_steer_rate_radps * p.steer_tau_s;
            let d = self.steer_when_acting;
            u = u.clamp(d - band, d + band);
        }
        u = u.clamp(-p.max_steer_rad, p.max_steer_rad);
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
            self.faults.non_finite_steer += 1;
            u = self.last_steer;
        }
        self.last_steer = u;
        u
    }

    fn longitudinal_step(&mut self, inp: &ControlInput<'_>, terms: &mut ControlTerms) -> f64 {
        let m = &inp.meas;
        let l = self.cfg.longitudinal;
        let (dp, _) = lead_lag(&inp.target, m.x, m.y, 1e-3);
        terms.station_error_m = dp;
        let ahead = self.longitudinal_ahead(inp, dp);
        let st = if l.station_loop {
            self.station.step(-ahead.dp, self.dt, self.last_accel_sat)
        } else {
            PidTerms::default()
        };
        terms.station_p = st.p;
        terms.station_i = st.i;
        terms.station_d = st.d;
        terms.speed_correction_mps = st.out;
        let ev = ahead.v_target + st.out - ahead.v;
        terms.speed_error_mps = ev;
        let sp = self.speed.step(ev, self.dt, self.last_accel_sat);
        terms.speed_p = sp.p;
        terms.speed_i = sp.i;
        terms.speed_d = sp.d;
        let ff = l.feedforward_gain * ahead.a_target + ahead.resistance;
        terms.accel_feedforward_mps2 = ff;
        let c = &self.cfg.compensation;
        let comp = if c.enabled {
            a_compensation(dp, c.threshold_m, c.t_omega_s)
        } else {
            0.0
        };
        let desired = ff + sp.out + comp;
        terms.accel_compensation_mps2 = comp;
        let raw = if l.actuator_aware {
            // drive the modelled lag k times faster: u = â + k(a_des − â)
            let a_est = self.predictor.accel_estimate();
            a_est + l.lag_speedup * (desired - a_est)
        } else {
            desired
        };
        let raw = match self.band_guard(inp, dp) {
            // the guard's bound on the command, counted as compensation
            Some((bound, brake)) => {
                let guarded = if brake {
                    raw.min(bound)
                } else {
                    raw.max(bound)
                };
                terms.accel_compensation_mps2 += guarded - raw;
                guarded
            }
            None => raw,
        };
        let out = raw.clamp(self.p.min_accel_mps2, self.p.max_accel_mps2);
        self.last_accel_sat = if raw > out {
            1
        } else if raw < out {
            -1
        } else {
            0
        };
        let out = if out.is_finite() {
            out
        } else {
            self.faults.non_finite_accel += 1;
            0.0
        };
        terms.accel_cmd_mps2 = out;
        out
    }
}

/// The lateral error state at the matched point and the rate of the vehicle's station along
/// the path, m/s.
fn error_state(inp: &ControlInput<'_>) -> (ErrorState, f64) {
    let m = &inp.meas;
    let pose = inp.matched.pose;
    let e = inp.matched.offset;
    let epsi = wrap_pi(m.yaw - pose.heading);
    let (se, ce) = epsi.sin_cos();
    let e_dot = m.vy * ce + m.vx * se;
    let s_dot = (m.vx * ce - m.vy * se) / (1.0 - pose.curvature * e).max(0.1);
    let epsi_dot = m.yaw_rate - pose.curvature * s_dot;
    (
        ErrorState {
            e,
            e_dot,
            epsi,
            epsi_dot,
        },
        s_dot,
    )
}

/// The longitudinal quantities the loop acts on: at the present, or — actuator-aware — at
/// the time the command acts (`h` = model delay + lag later).
struct Ahead {
    /// Lead–lag Δp, m.
    dp: f64,
    /// Vehicle speed, m/s.
    v: f64,
    /// Target speed, m/s.
    v_target: f64,
    /// Target acceleration, m/s².
    a_target: f64,
    /// Driving resistance (and the pull of the grade) fed forward, m/s².
    resistance: f64,
}

impl Controller {
    /// The band guard's bound on the acceleration command, m/s² (`a_target + R ± b`), and
    /// whether it is an upper bound (braking), from the present Δp `dp`; `None` while it is idle (compensation off, guard 0, a drift
    /// the loop holds).
    fn band_guard(&self, inp: &ControlInput<'_>, dp: f64) -> Option<(f64, bool)> {
        let c = &self.cfg.compensation;
        if !c.enabled || c.guard_accel_mps2 <= 0.0 {
            return None;
        }
        let m = &inp.meas;
        let a_t = inp.target.accel.unwrap_or(0.0);
        let resistance = self.p.resistance_mps2(m.vx)
            + if inp.path.has_grade() {
                grade_decel_mps2(inp.path.grade_at(inp.matched.pose.s))
            } else {
                0.0
            };
        let guard = BandGuard {
            threshold_m: c.threshold_m,
            max_mps2: c.guard_accel_mps2,
            delay_s: self.p.accel_delay_s,
            lag_s: self.p.accel_tau_s,
        };
        let a_rel = self.predictor.accel_estimate() - resistance - a_t;
        guard
            .accel(dp, m.vx - inp.target.v, a_rel)
            .map(|b| (a_t + resistance + b, b < 0.0))
    }

    /// Δp and the speeds predicted over `h = preview_s()`: the vehicle from its speed and
    /// the estimated net acceleration (powertrain estimate minus the model's resistance),
    /// held over `h`; the target from its state at `t` and `t + h`
    /// (`Δp(t+h) = Δp + (v − v_t)h + ½(a − a_t)h²`).
    fn longitudinal_ahead(&self, inp: &ControlInput<'_>, dp: f64) -> Ahead {
        let m = &inp.meas;
        let tgt = &inp.target;
        let a_t = tgt.accel.unwrap_or(0.0);
        if !self.cfg.longitudinal.actuator_aware {
            return Ahead {
                dp,
                v: m.vx,
                v_target: tgt.v,
                a_target: a_t,
                resistance: 0.0,
            };
        }
        let h = self.preview_s();
        // the grade where the car is when the command acts (the accel delay and lag ahead)
        let grade = if self.cfg.longitudinal.grade_feedforward && inp.path.has_grade() {
            let ahead_m = m.vx.max(0.0) * h;
            grade_decel_mps2(inp.path.grade_at(inp.matched.pose.s + ahead_m))
        } else {
            0.0
        };
        let a = self.predictor.accel_estimate() - self.p.resistance_mps2(m.vx) - grade;
        let v = (m.vx + a * h).max(0.0);
        let later = inp.target_ahead.unwrap_or(*tgt);
        Ahead {
            dp: dp + (m.vx - tgt.v) * h + 0.5 * (a - a_t) * h * h,
            v,
            v_target: later.v,
            a_target: later.accel.unwrap_or(0.0),
            resistance: self.p.resistance_mps2(v) + grade,
        }
    }
}

/// The lateral error state at the matched point: offset e (left positive), its rate, the
/// heading error and its rate.
struct ErrorState {
    e: f64,
    e_dot: f64,
    epsi: f64,
    epsi_dot: f64,
}

/// Look-ahead times of the rate-feasible feedforward, s.
const FEASIBLE_AHEAD_S: [f64; 5] = [0.2, 0.4, 0.6, 0.8, 1.0];
/// Share of the steering rate limit the feedforward may use (the rest is the feedback's).
const FEASIBLE_RATE_SHARE: f64 = 0.5;

/// The curvature whose steady-turn angle the rate-limited steering can turn from and still
/// reach every steady-turn angle of the next second in time: with `δ(T)` the steady-turn
/// angle `v·T` further on and `ρ` half the rate limit, the feedforward is `δ(0)` clamped to
/// `[max_T δ(T) − ρT, min_T δ(T) + ρT]`, so a curvature step becomes a ramp the actuator
/// can follow that starts before it (and one that the actuator cannot is not demanded of it
/// by the feedforward). `ahead` holds the path's curvatures at the stations `v·T` beyond
/// the feedforward's for each `T` of [`FEASIBLE_AHEAD_S`]. Returned as the curvature with that
/// steady-turn angle (δ_ss is linear in κ).
fn rate_feasible_curvature(p: &VehicleParams, v: f64, kappa0: f64, ahead: &[f64]) -> f64 {
    let gain = p.wheelbase_m() + p.understeer_gradient() * v * v;
    if gain <= 0.0 || v <= 0.0 {
        return kappa0;
    }
    let rho = FEASIBLE_RATE_SHARE * p.max_steer_rate_radps;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (t, &k) in FEASIBLE_AHEAD_S.into_iter().zip(ahead) {
        let d = gain * k;
        lo = lo.max(d - rho * t);
        hi = hi.min(d + rho * t);
    }
    let d0 = gain * kappa0;
    let d = if lo <= hi {
        d0.clamp(lo, hi)
    } else {
        0.5 * (lo + hi)
    };
    d / gain
}

/// Stanley: `−k_h e_ψ − atan(k e_f/(v + k_soft))` plus the steady-turn feedforward.
fn stanley_steer(
    s: &StanleySettings,
    p: &VehicleParams,
    inp: &ControlInput<'_>,
    err: &ErrorState,
) -> (f64, f64, f64) {
    let v = inp.meas.vx.max(0.0);
    let kappa = inp.matched.pose.curvature;
    let ff = p.wheelbase_m() * kappa + p.understeer_gradient() * v * v * kappa;
    let e_front = err.e + p.lf_m * err.epsi.sin();
    let fb = -s.k_heading * err.epsi - (s.k * e_front).atan2(v + s.k_soft_mps);
    (fb + ff, ff, 0.0)
}

/// Pure pursuit from the rear axle to the path point one look-ahead ahead.
fn pure_pursuit_steer(
    s: &PurePursuitSettings,
    p: &VehicleParams,
    inp: &ControlInput<'_>,
) -> (f64, f64, f64) {
    let m = &inp.meas;
    let v = m.vx.max(0.0);
    let ld = (s.lookahead_time_s * v).clamp(s.min_lookahead_m, s.max_lookahead_m);
    let tp = inp.path.pose_at(inp.matched.pose.s + ld);
    let (sy, cy) = m.yaw.sin_cos();
    let (rx, ry) = (m.x - p.lr_m * cy, m.y - p.lr_m * sy);
    let (dx, dy) = (tp.x - rx, tp.y - ry);
    let lat = -dx * sy + dy * cy;
    let d2 = (dx * dx + dy * dy).max(1e-6);
    let delta = (2.0 * p.wheelbase_m() * lat / d2).atan();
    (delta, 0.0, 0.0)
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

/// One step of the discrete error model, `Φ x + Γ u`, on the first `n` (4 or 5) states.
fn predict(g: &GainPoint, x: &[f64; 5], u: f64, n: usize) -> [f64; 5] {
    if n == 5 {
        predict_n::<5>(g, x, u)
    } else {
        predict_n::<4>(g, x, u)
    }
}

/// [`predict`] with the state count known at compile time, so that the rows (independent
/// sums, each added in the same order) are computed side by side.
fn predict_n<const N: usize>(g: &GainPoint, x: &[f64; 5], u: f64) -> [f64; 5] {
    let mut o = [0.0; 5];
    for ((oi, row), gi) in o.iter_mut().zip(&g.phi).zip(&g.gamma).take(N) {
        let mut acc = gi * u;
        for (pij, xj) in row.iter().zip(x).take(N) {
            acc += pij * xj;
        }
        *oi = acc;
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{Alignment, ElementSpec};

    /// The rate-feasible feedforward on a hand-worked curvature step. Default car at
    /// v = 10 m/s: δ_ss = (L + K_V v²)κ with L + K_V v² = 2.7 + 2.4476e-3·100 = 2.94476 m;
    /// ρ = ½·0.6 = 0.3 rad/s. A straight line then κ₁ = 0.05 1/m from station 100 m
    /// (δ₁ = 0.147238 rad).
    /// - 0.1 s before the step (s₀ = 99 m) every look-ahead point (0.2…1 s) is in the curve:
    ///   the window is [δ₁ − 0.2ρ, δ₁ + 0.2ρ] = [0.087238, 0.207238], so the feedforward of the
    ///   straight (0) becomes 0.087238 rad, κ = 0.087238/2.94476 = 0.029625 1/m;
    /// - 0.5 s before (s₀ = 95 m) the window [max(−0.2ρ, −0.4ρ, δ₁ − 0.6ρ, …), 0.2ρ] =
    ///   [−0.032762, 0.06] holds 0: no change yet;
    /// - inside the curve far from its end nothing changes either (κ₁).
    #[test]
    fn rate_feasible_feedforward_on_a_curvature_step() {
        let p = VehicleParams::default();
        let road = Alignment::from_elements(
            0.0,
            0.0,
            0.0,
            0.0,
            &[
                ElementSpec::Line { length: 100.0 },
                ElementSpec::Arc {
                    length: 100.0,
                    curvature: 0.05,
                },
            ],
        )
        .unwrap();
        let feasible = |s0: f64, v: f64, k0: f64| {
            let ahead = FEASIBLE_AHEAD_S.map(|t| road.curvature_at(s0 + v * t));
            rate_feasible_curvature(&p, v, k0, &ahead)
        };
        let k = feasible(99.0, 10.0, 0.0);
        assert!((k - 0.087_238 / 2.944_76).abs() < 1e-6, "{k}");
        assert_eq!(feasible(95.0, 10.0, 0.0), 0.0);
        let k = feasible(150.0, 10.0, 0.05);
        assert!((k - 0.05).abs() < 1e-12, "{k}");
    }
}
