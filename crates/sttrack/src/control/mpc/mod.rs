//! A linear time-varying model-predictive controller over the time-indexed target
//! (`controller.name = "mpc"`).
//!
//! Each control step it predicts the lateral error model of the LQR (with the steering lag,
//! [`model`]) and a longitudinal model of the station error against the target's station at
//! every future instant, the speed error and the acceleration lag, over a horizon of
//! [`MpcSettings::horizon_s`] in steps of [`MpcSettings::step_s`], linearised about the target
//! (its speed, acceleration and the path curvature at its station, previewed from the
//! target trajectory). The pure actuator delays are predicted over with the commands already
//! sent, so each block's horizon starts where the new command takes effect. The states are
//! condensed out ([`qp`]) and the QP in the steering and acceleration commands, with limits on
//! steering angle and rate, acceleration and jerk and an optional lateral corridor, is solved
//! by Clarabel ([`solver`]). The first move is applied; a failed solve is reported by a typed
//! [`MpcStatus`] and the caller falls back to the LQR + PID law.
//!
//! The model is the controller's model (the [`VehicleParams`] the controller is built with),
//! never the plant.

pub mod model;
pub mod qp;
mod settings;
pub mod solver;

pub use settings::MpcSettings;
pub use solver::MpcStatus;

use crate::control::steady_turn;
use crate::judgement::lead_lag;
use crate::road::ReferencePath;
use crate::trajectory::{OutOfSpan, State, Trajectory};
use crate::vehicle::VehicleParams;
use model::{AffineStep, LatTable, NX_LAT, NX_LON};
use qp::{Block, RateBound};
use solver::QpSolver;
use std::collections::VecDeque;

/// What the MPC sees at one step (the measured errors are the caller's, so every law works on
/// the same numbers).
#[derive(Clone, Copy)]
pub struct MpcInput<'a> {
    /// Time, s (target trajectory base).
    pub t: f64,
    /// Lateral error state `[e, ė, e_ψ, ė_ψ]` at the matched point.
    pub lateral: [f64; 4],
    /// Measured road-wheel angle, rad.
    pub steer_rad: f64,
    /// Measured position (east, north), m.
    pub position: [f64; 2],
    /// Age of the measurement, s (the nominal localisation latency; rounded to control
    /// periods). The measured state is predicted over it with the commands sent since.
    pub measurement_age_s: f64,
    /// Rate of the vehicle's station along the path, m/s.
    pub station_rate_mps: f64,
    /// Station of the matched point, m.
    pub matched_s: f64,
    /// The target state at `t`.
    pub target: State,
    /// The target trajectory for the preview (`None`: the target is extrapolated at its
    /// current speed and acceleration).
    pub preview: Option<&'a Trajectory>,
    /// The reference path (curvature along the preview).
    pub path: &'a dyn ReferencePath,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MpcOutput {
    /// Solve status.
    pub status: MpcStatus,
    /// Steering command (road wheel), rad (valid when the status is ok).
    pub steer_rad: f64,
    /// Acceleration command, m/s² (valid when the status is ok).
    pub accel_mps2: f64,
    /// The steady-turn steering angle of the first step (the feedforward part), rad.
    pub steer_feedforward_rad: f64,
    /// The modelled acceleration demand of the first step (target + resistance), m/s².
    pub accel_feedforward_mps2: f64,
    /// Station error Δs of the measurement against the target at the measurement's time
    /// (lead positive), m.
    pub station_error_m: f64,
    /// Constraint rows active at the solution.
    pub active_constraints: usize,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// The target previewed along the horizon: speed, acceleration and station advance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Preview {
    v: f64,
    accel: f64,
    ds: f64,
}

/// The MPC (one per vehicle; holds the command pipes and the reusable solver).
pub struct Mpc {
    s: MpcSettings,
    p: VehicleParams,
    dt: f64,
    n: usize,
    lat_h: LatTable,
    lat_dt: LatTable,
    lon_h: AffineStep<NX_LON>,
    lon_dt: AffineStep<NX_LON>,
    steer_pipe: VecDeque<f64>,
    accel_pipe: VecDeque<f64>,
    steer_delay_steps: usize,
    accel_delay_steps: usize,
    accel_est: VecDeque<f64>,
    last: (f64, f64),
    solver: QpSolver,
}

impl Mpc {
    /// Builds the MPC for the model `p` at control period `dt` s (settings already validated).
    pub fn new(s: &MpcSettings, p: &VehicleParams, dt: f64) -> Self {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let steps = |d: f64| (d / dt).round() as usize;
        Self {
            s: *s,
            p: p.clone(),
            dt,
            n: s.steps(),
            lat_h: LatTable::build(p, s.step_s),
            lat_dt: LatTable::build(p, dt),
            lon_h: model::longitudinal(p, s.step_s),
            lon_dt: model::longitudinal(p, dt),
            steer_pipe: VecDeque::new(),
            accel_pipe: VecDeque::new(),
            steer_delay_steps: steps(p.steer_delay_s),
            accel_delay_steps: steps(p.accel_delay_s),
            accel_est: VecDeque::new(),
            last: (0.0, 0.0),
            solver: QpSolver::new(s.max_iterations, s.screen_unconstrained),
        }
    }

    /// Number of prediction steps.
    pub fn horizon_steps(&self) -> usize {
        self.n
    }

    /// Computes the commands of one step (not yet recorded: call [`Mpc::record`] with the
    /// commands actually sent, whichever law produced them).
    pub fn step(&mut self, inp: &MpcInput<'_>) -> MpcOutput {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let age_steps =
            ((inp.measurement_age_s / self.dt).round().max(0.0) as usize).min(Self::MAX_AGE_STEPS);
        #[allow(clippy::cast_precision_loss)]
        let tm = inp.t - self.dt * age_steps as f64;
        let base = inp
            .preview
            .and_then(|tr| tr.state_at_with(tm, OutOfSpan::Clamp).ok())
            .unwrap_or(inp.target);
        let (dp, _) = lead_lag(&base, inp.position[0], inp.position[1], 1e-3);
        let ctx = Ctx {
            inp,
            base,
            tm,
            age_steps,
            dp,
        };
        let preview = |t: f64| target_at(&ctx, t);
        let lat = self.lateral_block(&ctx, &preview);
        let lon = self.longitudinal_block(&ctx, &preview);
        let steer_ff = lat.u_ref.first().copied().unwrap_or(0.0);
        let accel_ff = lon.u_ref.first().copied().unwrap_or(0.0);
        let (cl, cg) = (qp::condense(&lat), qp::condense(&lon));
        let sol = self.solver.solve(&[&cl, &cg]);
        let mut out = MpcOutput {
            status: sol.status,
            steer_feedforward_rad: steer_ff,
            accel_feedforward_mps2: accel_ff,
            active_constraints: sol.active,
            iterations: sol.iterations,
            station_error_m: dp,
            ..MpcOutput::default()
        };
        if let (Some(&us), Some(&ua)) = (sol.u.first(), sol.u.get(self.n)) {
            out.steer_rad = us.clamp(-self.p.max_steer_rad, self.p.max_steer_rad);
            out.accel_mps2 = ua.clamp(self.p.min_accel_mps2, self.p.max_accel_mps2);
        }
        out
    }

    /// Records the commands sent this step: they enter the delay pipes, and the modelled
    /// acceleration actuator advances by one control period.
    pub fn record(&mut self, steer_rad: f64, accel_mps2: f64) {
        self.steer_pipe.push_back(steer_rad);
        while self.steer_pipe.len() > self.steer_delay_steps + Self::MAX_AGE_STEPS {
            self.steer_pipe.pop_front();
        }
        // the command acting on the actuator over the next period was sent one delay ago
        let acting = if self.accel_delay_steps == 0 {
            accel_mps2
        } else {
            sent_ago(&self.accel_pipe, self.accel_delay_steps)
        };
        let k = 1.0 - (-self.dt / self.p.accel_tau_s).exp();
        let a = self.accel_est.back().copied().unwrap_or(0.0);
        self.accel_est.push_back(a + k * (acting - a));
        while self.accel_est.len() > Self::MAX_AGE_STEPS + 1 {
            self.accel_est.pop_front();
        }
        self.accel_pipe.push_back(accel_mps2);
        while self.accel_pipe.len() > self.accel_delay_steps + Self::MAX_AGE_STEPS {
            self.accel_pipe.pop_front();
        }
        self.last = (steer_rad, accel_mps2);
    }

    /// Longest measurement age predicted over, control periods (older is treated as this old).
    pub const MAX_AGE_STEPS: usize = 200;

    /// The lateral block: the measured error state predicted over the steering delay with
    /// the commands in the pipe, then the horizon from there.
    fn lateral_block(&self, ctx: &Ctx<'_, '_>, preview: &dyn Fn(f64) -> Preview) -> Block {
        let inp = ctx.inp;
        let [e, e_dot, epsi, epsi_dot] = inp.lateral;
        let mut x = [e, e_dot, epsi, epsi_dot, inp.steer_rad];
        let s0 = inp.matched_s - ctx.dp;
        let kappa_at = |pv: &Preview| inp.path.pose_at(s0 + pv.ds).curvature;
        // from the measurement's time over its age and the steering delay, with the commands
        // acting then (sent one delay earlier)
        let span = ctx.age_steps + self.steer_delay_steps;
        let mut t = ctx.tm;
        for i in 0..span {
            let u = sent_ago(&self.steer_pipe, span - i);
            let pv = preview(t + 0.5 * self.dt);
            x = self.lat_dt.at(pv.v).apply(&x, u, pv.v * kappa_at(&pv));
            t += self.dt;
        }
        let h = self.s.step_s;
        let n = self.n;
        let mut blk = Block {
            nx: NX_LAT,
            x0: x.to_vec(),
            phi: Vec::with_capacity(n * NX_LAT * NX_LAT),
            gamma: Vec::with_capacity(n * NX_LAT),
            c: Vec::with_capacity(n * NX_LAT),
            q: vec![
                self.s.q_lateral,
                self.s.q_lateral_rate,
                self.s.q_heading,
                self.s.q_heading_rate,
                0.0,
            ],
            q_terminal: Vec::new(),
            x_ref: Vec::with_capacity(n * NX_LAT),
            r: self.s.r_steer,
            u_ref: Vec::with_capacity(n),
            s: self.s.r_steer_change,
            u_prev: self.last.0,
            u_bounds: self
                .s
                .steer_limit
                .then_some((-self.p.max_steer_rad, self.p.max_steer_rad)),
            rate: self.s.steer_rate_limit.then_some(RateBound {
                state: 4,
                tau: self.p.steer_tau_s,
                max_rate: self.p.max_steer_rate_radps,
            }),
            state_bound: (self.s.corridor_m > 0.0).then_some((0, self.s.corridor_m)),
        };
        blk.q_terminal = blk.q.iter().map(|w| w * self.s.terminal_factor).collect();
        #[allow(clippy::cast_precision_loss)]
        for k in 0..n {
            let tk = t + h * k as f64;
            let mid = preview(tk + 0.5 * h);
            let kappa = kappa_at(&mid);
            let m = self.lat_h.at(mid.v);
            blk.phi.extend(m.phi.iter().flatten());
            blk.gamma.extend(m.gamma);
            let d = mid.v * kappa;
            blk.c.extend(m.gamma_d.iter().map(|g| g * d));
            blk.u_ref.push(steady_turn(&self.p, kappa, mid.v).0);
            let end = preview(tk + h);
            let (dss, ess) = steady_turn(&self.p, kappa_at(&end), end.v);
            blk.x_ref.extend([0.0, 0.0, ess, 0.0, dss]);
        }
        blk
    }

    /// The longitudinal block: `[Δs, Δv, a]` predicted over the acceleration delay, then the
    /// horizon.
    fn longitudinal_block(&self, ctx: &Ctx<'_, '_>, preview: &dyn Fn(f64) -> Preview) -> Block {
        let v_t = ctx.base.v;
        // the modelled actuator acceleration at the measurement's time
        let a_m = self
            .accel_est
            .len()
            .checked_sub(1 + ctx.age_steps)
            .and_then(|i| self.accel_est.get(i))
            .copied()
            .unwrap_or(0.0);
        let mut x = [ctx.dp, ctx.inp.station_rate_mps - v_t, a_m];
        let demand = |pv: &Preview| pv.accel + self.p.resistance_mps2(pv.v);
        let span = ctx.age_steps + self.accel_delay_steps;
        let mut t = ctx.tm;
        for i in 0..span {
            let u = sent_ago(&self.accel_pipe, span - i);
            x = self
                .lon_dt
                .apply(&x, u, demand(&preview(t + 0.5 * self.dt)));
            t += self.dt;
        }
        let h = self.s.step_s;
        let n = self.n;
        let q = vec![self.s.q_station, self.s.q_speed, 0.0];
        let m = &self.lon_h;
        let mut blk = Block {
            nx: NX_LON,
            x0: x.to_vec(),
            phi: Vec::with_capacity(n * NX_LON * NX_LON),
            gamma: Vec::with_capacity(n * NX_LON),
            c: Vec::with_capacity(n * NX_LON),
            q_terminal: q.iter().map(|w| w * self.s.terminal_factor).collect(),
            q,
            x_ref: vec![0.0; n * NX_LON],
            r: self.s.r_accel,
            u_ref: Vec::with_capacity(n),
            s: self.s.r_accel_change,
            u_prev: self.last.1,
            u_bounds: self
                .s
                .accel_limit
                .then_some((self.p.min_accel_mps2, self.p.max_accel_mps2)),
            rate: self.s.jerk_limit.then_some(RateBound {
                state: 2,
                tau: self.p.accel_tau_s,
                max_rate: self.s.max_jerk_mps3,
            }),
            state_bound: None,
        };
        #[allow(clippy::cast_precision_loss)]
        for k in 0..n {
            let w = demand(&preview(t + h * (k as f64 + 0.5)));
            blk.phi.extend(m.phi.iter().flatten());
            blk.gamma.extend(m.gamma);
            blk.c.extend(m.gamma_d.iter().map(|g| g * w));
            blk.u_ref.push(w);
        }
        blk
    }
}

/// One step's inputs with the target at the measurement's time.
struct Ctx<'a, 'b> {
    inp: &'a MpcInput<'b>,
    /// The target at the measurement's time `tm`.
    base: State,
    tm: f64,
    age_steps: usize,
    /// Station error of the measurement against `base`, m.
    dp: f64,
}

/// The command sent `ago` control periods before now (1 = the last one); 0 before the first.
fn sent_ago(pipe: &VecDeque<f64>, ago: usize) -> f64 {
    pipe.len()
        .checked_sub(ago)
        .and_then(|i| pipe.get(i))
        .copied()
        .unwrap_or(0.0)
}

/// The target at time `t ≥ ctx.tm`, with the station advance from `ctx.base`: from the
/// trajectory (clamped at its ends) or, without one, extrapolated at constant acceleration
/// (speed floored at 0).
fn target_at(ctx: &Ctx<'_, '_>, t: f64) -> Preview {
    let inp = ctx.inp;
    let now = &ctx.base;
    let dt = t - ctx.tm;
    let extrapolated = || {
        let a = now.accel.unwrap_or(0.0);
        let v = (now.v + a * dt).max(0.0);
        Preview {
            v,
            accel: if v > 0.0 { a } else { 0.0 },
            ds: 0.5 * (now.v + v) * dt,
        }
    };
    let Some(traj) = inp.preview else {
        return extrapolated();
    };
    match traj.state_at_with(t, OutOfSpan::Clamp) {
        Ok(st) => {
            let ds = match (st.s, now.s) {
                (Some(a), Some(b)) => a - b,
                _ => {
                    // the chord between the two positions along the target's heading
                    let (dx, dy) = (st.x - now.x, st.y - now.y);
                    (dx * dx + dy * dy).sqrt()
                }
            };
            Preview {
                v: st.v,
                accel: st.accel.unwrap_or(0.0),
                ds,
            }
        }
        Err(_) => extrapolated(),
    }
}

#[cfg(test)]
mod tests;
