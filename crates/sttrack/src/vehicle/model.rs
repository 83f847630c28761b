//! The plant: single-track model, actuators, RK4 integration.

use super::params::VehicleParams;
use super::tyre::{TyreModel, axle_loads, fiala_force, lateral_mu};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Which single-track model the plant uses.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// Kinematic bicycle: no tyre slip, yaw rate `v·tan δ / L`.
    Kinematic,
    /// Dynamic bicycle with the tyres of [`VehicleParams::tyre_model`] (linear by default),
    /// blended linearly into the kinematic model between
    /// [`VehicleParams::blend_high_mps`] and [`VehicleParams::blend_low_mps`], so that standstill
    /// is well-posed (the slip angles divide by the forward speed).
    #[default]
    Dynamic,
}

/// Full plant state at the centre of gravity.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleState {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Yaw, rad, counter-clockwise from east (not wrapped, continuous).
    pub yaw: f64,
    /// Forward body speed, m/s (never negative: the model does not reverse).
    pub vx: f64,
    /// Lateral body speed (left positive), m/s.
    pub vy: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Actual road-wheel steering angle, rad.
    pub steer: f64,
    /// Actual powertrain/brake acceleration (before driving resistances), m/s².
    pub accel: f64,
}

impl VehicleState {
    /// Speed of the centre of gravity, m/s.
    pub fn speed(&self) -> f64 {
        self.vx.hypot(self.vy)
    }

    /// `true` when every component is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.x,
            self.y,
            self.yaw,
            self.vx,
            self.vy,
            self.yaw_rate,
            self.steer,
            self.accel,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// Actuator commands issued by a controller at one control step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Commands {
    /// Road-wheel steering angle command, rad (left positive).
    pub steer_rad: f64,
    /// Longitudinal acceleration command, m/s² (negative = braking).
    pub accel_mps2: f64,
}

/// The simulated vehicle: parameters, state and the actuator delay lines.
///
/// ```
/// use sttrack::vehicle::{Commands, ModelKind, Vehicle, VehicleParams, VehicleState};
/// let p = VehicleParams::default();
/// let mut v = Vehicle::new(p, ModelKind::Dynamic, VehicleState { vx: 20.0, ..Default::default() });
/// for k in 0..100 {
///     let t = sttrack::time::step_time(k, 0.01);
///     v.step(t, 0.01, Commands { steer_rad: 0.0, accel_mps2: 1.0 });
/// }
/// // after 1 s of +1 m/s² through 50 ms delay and a 0.3 s lag, minus resistances: ~+0.4 m/s
/// assert!(v.state().vx > 20.3 && v.state().vx < 20.6, "{}", v.state().vx);
/// assert!((v.state().x - 20.2).abs() < 0.2);
/// ```
#[derive(Debug, Clone)]
pub struct Vehicle {
    p: VehicleParams,
    kind: ModelKind,
    state: VehicleState,
    max_substep_s: f64,
    steer_queue: VecDeque<(f64, f64)>,
    accel_queue: VecDeque<(f64, f64)>,
    initial: (f64, f64),
    grade: f64,
    k: Constants,
}

/// Reciprocals and ratios of the parameters the derivative uses every stage (a product is
/// several times cheaper than a division).
#[derive(Debug, Clone, Copy)]
struct Constants {
    inv_mass: f64,
    inv_yaw_inertia: f64,
    inv_steer_tau: f64,
    inv_accel_tau: f64,
    inv_blend_span: f64,
    drag_per_mass: f64,
}

impl Constants {
    fn of(p: &VehicleParams) -> Self {
        Self {
            inv_mass: 1.0 / p.mass_kg,
            inv_yaw_inertia: 1.0 / p.yaw_inertia_kgm2,
            inv_steer_tau: 1.0 / p.steer_tau_s,
            inv_accel_tau: 1.0 / p.accel_tau_s,
            inv_blend_span: 1.0 / (p.blend_high_mps - p.blend_low_mps),
            drag_per_mass: p.drag_n_per_mps2 / p.mass_kg,
        }
    }
}

/// Derivative of the integrated state (x, y, yaw, vx, vy, r, steer, accel).
type Deriv = [f64; 8];

impl Vehicle {
    /// Default largest RK4 sub-step, s.
    pub const DEFAULT_MAX_SUBSTEP_S: f64 = 0.01;
    /// Time constant that pulls the body velocities onto the kinematic manifold at low
    /// speed, s.
    pub const KINEMATIC_RELAX_S: f64 = 0.05;
    /// Below this forward speed the kinematic part's forward rate is the tractive
    /// acceleration alone (the work of its constraints, divided by the speed, is not formed), m/s.
    pub const KINEMATIC_MIN_SPEED_MPS: f64 = 1e-3;

    /// A vehicle in `state` (its `steer` and `accel` are held until the first delayed command
    /// arrives). Parameters are assumed validated ([`VehicleParams::validate`]).
    pub fn new(params: VehicleParams, kind: ModelKind, state: VehicleState) -> Self {
        Self {
            initial: (state.steer, state.accel),
            k: Constants::of(&params),
            p: params,
            kind,
            state,
            max_substep_s: Self::DEFAULT_MAX_SUBSTEP_S,
            steer_queue: VecDeque::new(),
            accel_queue: VecDeque::new(),
            grade: 0.0,
        }
    }

    /// Sets the grade of the road under the car, dz/ds in the direction of travel (0.04 is a
    /// 4 % climb; default 0), held until set again: gravity then pulls the car back by
    /// `g·sin θ` with `tan θ` the grade. The closed loop sets it every control period from the
    /// road's vertical profile at the car's true position.
    pub fn set_grade(&mut self, grade: f64) {
        self.grade = if grade.is_finite() { grade } else { 0.0 };
    }

    /// The grade last set, dz/ds.
    pub fn grade(&self) -> f64 {
        self.grade
    }

    /// Sets the largest RK4 sub-step (clamped to ≥ 0.1 ms).
    pub fn with_max_substep(mut self, h: f64) -> Self {
        self.max_substep_s = h.max(1e-4);
        self
    }

    /// Restarts the vehicle in `state` with empty actuator delay lines (its `steer` and
    /// `accel` are held until the first delayed command arrives), keeping parameters, model
    /// kind and sub-step. Used by predictors that replay commands from a past state.
    pub fn restart(&mut self, state: VehicleState) {
        self.state = state;
        self.initial = (state.steer, state.accel);
        self.steer_queue.clear();
        self.accel_queue.clear();
    }

    /// Puts `cmd`, issued at time `t` (before the next [`Self::step`]'s time), in the delay
    /// lines without integrating: a command sent before a restart that is still in the pipe.
    pub fn preload(&mut self, t: f64, cmd: Commands) {
        self.steer_queue
            .push_back((t, self.p.executed_steer(cmd.steer_rad)));
        self.accel_queue
            .push_back((t, self.p.executed_accel(cmd.accel_mps2)));
    }

    /// Current state.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// Parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.p
    }

    /// Net longitudinal acceleration of the current state (powertrain, capped at μ·g with
    /// Fiala tyres, minus drag, rolling resistance and the pull of the grade), m/s².
    pub fn net_accel(&self) -> f64 {
        Tyres::new(&self.p, self.state.accel, self.resistance(self.state.vx)).a_long
    }

    /// Driving resistance and the pull of the grade, m/s².
    fn resistance(&self, vx: f64) -> f64 {
        // `VehicleParams::resistance_mps2` with the drag divided by the mass once
        let v = vx.max(0.0);
        let r = self.p.rolling_resistance * super::G * (v * 2.0).min(1.0)
            + self.k.drag_per_mass * v * v;
        if self.grade == 0.0 {
            r
        } else {
            r + grade_decel_mps2(self.grade)
        }
    }

    /// Issues `cmd` at time `t` and integrates to `t + dt` with RK4 sub-steps of at most the
    /// maximum sub-step. The delayed commands seen at each sub-step are those issued at or
    /// before `t_sub − delay` (zero-order hold).
    pub fn step(&mut self, t: f64, dt: f64, cmd: Commands) {
        // what the actuators execute: dead band and resolution act on the command as sent
        self.steer_queue
            .push_back((t, self.p.executed_steer(cmd.steer_rad)));
        self.accel_queue
            .push_back((t, self.p.executed_accel(cmd.accel_mps2)));
        let n = (dt / self.substep_s()).ceil().max(1.0);
        let h = dt / n;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = n as usize;
        for j in 0..n {
            #[allow(clippy::cast_precision_loss)]
            let ts = t + h * j as f64;
            let us = delayed(
                &mut self.steer_queue,
                ts - self.p.steer_delay_s,
                self.initial.0,
            );
            let ua = delayed(
                &mut self.accel_queue,
                ts - self.p.accel_delay_s,
                self.initial.1,
            );
            self.rk4(h, us, ua);
        }
    }

    /// The RK4 sub-step used: the configured largest one, but no longer than the shortest
    /// time constant of the model (the steering and acceleration lags, the kinematic
    /// relaxation). RK4 on a lag `τ` is unstable beyond `h = 2.79·τ`; at `h ≤ τ` it settles on
    /// the command and follows the exponential to better than 1 % of the step.
    pub fn substep_s(&self) -> f64 {
        self.max_substep_s
            .min(self.p.steer_tau_s)
            .min(self.p.accel_tau_s)
            .min(Self::KINEMATIC_RELAX_S)
    }

    fn rk4(&mut self, h: f64, us: f64, ua: f64) {
        let s0 = to_arr(&self.state);
        let k1 = self.deriv(&s0, us, ua);
        let k2 = self.deriv(&axpy(&s0, 0.5 * h, &k1), us, ua);
        let k3 = self.deriv(&axpy(&s0, 0.5 * h, &k2), us, ua);
        let k4 = self.deriv(&axpy(&s0, h, &k3), us, ua);
        let mut s = s0;
        for i in 0..8 {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let mut st = from_arr(&s);
        if st.vx < 0.0 {
            // no reversing: the brakes hold the car at standstill
            st.vx = 0.0;
            st.vy = 0.0;
            st.yaw_rate = 0.0;
        }
        self.state = st;
    }

    fn deriv(&self, s: &[f64; 8], us: f64, ua: f64) -> Deriv {
        let p = &self.p;
        let [_, _, yaw, vx, vy, r, delta, a] = *s;
        // actuators
        let uc = us.clamp(-p.max_steer_rad, p.max_steer_rad);
        let ddelta = ((uc - delta) * self.k.inv_steer_tau)
            .clamp(-p.max_steer_rate_radps, p.max_steer_rate_radps);
        let ac = ua.clamp(p.min_accel_mps2, p.max_accel_mps2);
        let da = (ac - a) * self.k.inv_accel_tau;
        let mut tyres = Tyres::new(p, a, self.resistance(vx));
        if vx <= 0.0 && tyres.a_long < 0.0 {
            // at standstill the brakes (and resistances) hold the car: no forward rate, and
            // none for the kinematic manifold to turn into yaw (a braked car with its wheels
            // turned would otherwise spin on the spot)
            tyres.a_long = 0.0;
        }
        let w = match self.kind {
            ModelKind::Kinematic => 0.0,
            ModelKind::Dynamic => ((vx - p.blend_low_mps) * self.k.inv_blend_span).clamp(0.0, 1.0),
        };
        // the kinematic part only where it has weight, the dynamic part likewise
        let (mut dvx, dvy, dr) = if w >= 1.0 {
            self.dynamic_rates(s, &tyres)
        } else {
            let k = self.kinematic_rates(s, ddelta, tyres.a_long);
            if w > 0.0 {
                let d = self.dynamic_rates(s, &tyres);
                (
                    w * d.0 + (1.0 - w) * k.0,
                    w * d.1 + (1.0 - w) * k.1,
                    w * d.2 + (1.0 - w) * k.2,
                )
            } else {
                k
            }
        };
        if vx <= 0.0 && dvx < 0.0 {
            dvx = 0.0;
        }
        let (sy, cy) = yaw.sin_cos();
        [
            vx * cy - vy * sy,
            vx * sy + vy * cy,
            r,
            dvx,
            dvy,
            dr,
            ddelta,
            da,
        ]
    }

    /// Forward, lateral and yaw rates of the kinematic bicycle pulled onto its manifold
    /// (`r = vx·tan δ/L`, `vy = l_r·r`), with the steering rate `ddelta` and the net
    /// longitudinal acceleration `a_long`.
    fn kinematic_rates(&self, s: &[f64; 8], ddelta: f64, a_long: f64) -> (f64, f64, f64) {
        let p = &self.p;
        let [_, _, _, vx, vy, r, delta, _] = *s;
        let l = p.lf_m + p.lr_m;
        let (tan_d, cos_d) = (delta.tan(), delta.cos());
        let dr_man = (a_long * tan_d + vx * ddelta / (cos_d * cos_d)) / l;
        let r_k = vx * tan_d / l;
        let dr_k = dr_man + (r_k - r) / Self::KINEMATIC_RELAX_S;
        let dvy_k = p.lr_m * dr_man + (p.lr_m * r_k - vy) / Self::KINEMATIC_RELAX_S;
        // the kinematic constraints do no work: the lateral and yaw motion they impose is paid
        // for by the forward speed, so that the kinetic energy ½m(vx² + vy²) + ½Iz·r² changes
        // only by the tractive power m·a·vx (a forward rate of plain `a` would make energy
        // whenever steering turns the car, and the dynamic part's `vy·r` would feed on it)
        let dvx_k = if vx > Self::KINEMATIC_MIN_SPEED_MPS {
            a_long - (vy * dvy_k + p.yaw_inertia_kgm2 / p.mass_kg * r * dr_k) / vx
        } else {
            a_long
        };
        (dvx_k, dvy_k, dr_k)
    }

    /// Forward, lateral and yaw rates of the dynamic bicycle with `tyres`.
    fn dynamic_rates(&self, s: &[f64; 8], tyres: &Tyres) -> (f64, f64, f64) {
        let p = &self.p;
        let [_, _, _, vx, vy, r, delta, _] = *s;
        let cos_d = delta.cos();
        let vxs = vx.max(p.blend_low_mps);
        let af = delta - (vy + p.lf_m * r).atan2(vxs);
        let ar = -(vy - p.lr_m * r).atan2(vxs);
        let (fyf, fyr) = tyres.lateral(af, ar);
        let dvy_d = (fyf * cos_d + fyr) * self.k.inv_mass - vx * r;
        let dr_d = (p.lf_m * fyf * cos_d - p.lr_m * fyr) * self.k.inv_yaw_inertia;
        let dvx_d = tyres.a_long + vy * r - fyf * delta.sin() * self.k.inv_mass;
        (dvx_d, dvy_d, dr_d)
    }
}

/// The deceleration gravity causes on a road of grade `grade` (dz/ds; tan of the slope
/// angle θ), m/s²: `g·sin θ = g·grade/√(1 + grade²)`, negative downhill.
///
/// ```
/// let a = sttrack::vehicle::grade_decel_mps2(0.05);
/// assert!((a - sttrack::vehicle::G * 0.05 / 1.0025_f64.sqrt()).abs() < 1e-12);
/// ```
pub fn grade_decel_mps2(grade: f64) -> f64 {
    super::G * grade / grade.mul_add(grade, 1.0).sqrt()
}

/// The axles at one instant: the longitudinal acceleration the tyres transmit, the loads it
/// leaves on each axle and the grip left for lateral force.
struct Tyres {
    /// Net longitudinal acceleration (transmitted tractive acceleration minus resistances), m/s².
    a_long: f64,
    /// Front and rear cornering stiffness at the current loads, N/rad.
    c: (f64, f64),
    /// Front and rear lateral friction limits, N (Fiala only).
    peak: (f64, f64),
    model: TyreModel,
}

impl Tyres {
    /// The axles of `p` when the actuators ask for the tractive acceleration `a` against the
    /// driving resistance `resistance` (both m/s²).
    fn new(p: &VehicleParams, a: f64, resistance: f64) -> Self {
        let mu_g = p.friction_mu * super::G;
        let a_t = match p.tyre_model {
            TyreModel::Linear => a,
            TyreModel::Fiala => a.clamp(-mu_g, mu_g),
        };
        let a_long = a_t - resistance;
        if p.cg_height_m == 0.0 && p.tyre_model == TyreModel::Linear {
            // linear tyres at static loads: nothing depends on the load
            return Self {
                a_long,
                c: (p.cf_n_per_rad, p.cr_n_per_rad),
                peak: (f64::INFINITY, f64::INFINITY),
                model: p.tyre_model,
            };
        }
        let (fzf, fzr) = axle_loads(p.mass_kg, p.lf_m, p.lr_m, p.cg_height_m, a_long);
        let c = if p.cg_height_m > 0.0 {
            // the stiffnesses are given at the static loads; they scale with the load
            let (sf, sr) = axle_loads(p.mass_kg, p.lf_m, p.lr_m, 0.0, 0.0);
            (p.cf_n_per_rad * fzf / sf, p.cr_n_per_rad * fzr / sr)
        } else {
            (p.cf_n_per_rad, p.cr_n_per_rad)
        };
        let mu_y = lateral_mu(p.friction_mu, a_t);
        Self {
            a_long,
            c,
            peak: (mu_y * fzf, mu_y * fzr),
            model: p.tyre_model,
        }
    }

    /// Front and rear lateral axle forces at the slip angles `af`, `ar` (rad), N.
    fn lateral(&self, af: f64, ar: f64) -> (f64, f64) {
        match self.model {
            TyreModel::Linear => (self.c.0 * af, self.c.1 * ar),
            TyreModel::Fiala => (
                fiala_force(self.c.0, self.peak.0, af),
                fiala_force(self.c.1, self.peak.1, ar),
            ),
        }
    }
}

/// The command in force at time `t_seen` (the last one issued at or before it), dropping
/// queue entries that can no longer be in force.
fn delayed(q: &mut VecDeque<(f64, f64)>, t_seen: f64, initial: f64) -> f64 {
    const EPS: f64 = 1e-9;
    while q.len() >= 2 && q.get(1).is_some_and(|&(t, _)| t <= t_seen + EPS) {
        q.pop_front();
    }
    match q.front() {
        Some(&(t, u)) if t <= t_seen + EPS => u,
        _ => initial,
    }
}

fn to_arr(s: &VehicleState) -> [f64; 8] {
    [s.x, s.y, s.yaw, s.vx, s.vy, s.yaw_rate, s.steer, s.accel]
}

fn from_arr(a: &[f64; 8]) -> VehicleState {
    let [x, y, yaw, vx, vy, yaw_rate, steer, accel] = *a;
    VehicleState {
        x,
        y,
        yaw,
        vx,
        vy,
        yaw_rate,
        steer,
        accel,
    }
}

fn axpy(s: &[f64; 8], h: f64, k: &Deriv) -> [f64; 8] {
    let mut o = *s;
    for i in 0..8 {
        o[i] += h * k[i];
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        p: VehicleParams,
        kind: ModelKind,
        v0: f64,
        cmd: Commands,
        secs: f64,
        dt: f64,
    ) -> Vehicle {
        let mut v = Vehicle::new(
            p,
            kind,
            VehicleState {
                vx: v0,
                ..Default::default()
            },
        );
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (secs / dt).round() as usize;
        for k in 0..n {
            v.step(crate::time::step_time(k, dt), dt, cmd);
        }
        v
    }

    #[test]
    fn steady_turn_matches_understeer_formula() {
        // steady state of the linear bicycle: r = v·δ / (L + K_V·v²)
        let p = VehicleParams::ideal();
        let (v0, d) = (20.0, 0.01);
        let veh = run(
            p.clone(),
            ModelKind::Dynamic,
            v0,
            Commands {
                steer_rad: d,
                accel_mps2: 0.0,
            },
            8.0,
            0.01,
        );
        let s = veh.state();
        let expected = s.vx * d / (p.wheelbase_m() + p.understeer_gradient() * s.vx * s.vx);
        assert!(
            (s.yaw_rate - expected).abs() < 2e-3 * expected,
            "{} vs {expected}",
            s.yaw_rate
        );
    }

    #[test]
    fn kinematic_circle_radius() {
        let p = VehicleParams::ideal();
        let d: f64 = 0.1;
        // fine sub-steps: the energy balance below holds for the model, not for its RK4
        // truncation at 10 ms (3·10⁻⁴ m/s off in the 10 ms steering-lag transient)
        let mut veh = Vehicle::new(
            p.clone(),
            ModelKind::Kinematic,
            VehicleState {
                vx: 3.0,
                ..Default::default()
            },
        )
        .with_max_substep(1e-4);
        let cmd = Commands {
            steer_rad: d,
            accel_mps2: 0.0,
        };
        for k in 0..500 {
            veh.step(crate::time::step_time(k, 0.01), 0.01, cmd);
        }
        let s = veh.state();
        let k = d.tan() / p.wheelbase_m();
        assert!((s.yaw_rate - s.vx * k).abs() < 1e-6);
        assert!((s.vy - p.lr_m * s.yaw_rate).abs() < 1e-6);
        // no work without traction: ½m·3² = ½m(vx² + vy²) + ½Iz·r² with vy = lr·r, r = vx·k
        let vx = 3.0 / (1.0 + k * k * (p.lr_m * p.lr_m + p.yaw_inertia_kgm2 / p.mass_kg)).sqrt();
        assert!((s.vx - vx).abs() < 1e-6, "{} vs {vx}", s.vx);
    }

    /// Kinetic energy, J.
    fn energy(p: &VehicleParams, s: &VehicleState) -> f64 {
        0.5 * p.mass_kg * (s.vx * s.vx + s.vy * s.vy)
            + 0.5 * p.yaw_inertia_kgm2 * s.yaw_rate.powi(2)
    }

    /// In the 2–5 m/s blend, with no traction and no driving resistance, a held 0.3 rad of
    /// steering may only take energy (the tyres slip); issue 12 measured the car speeding up
    /// from 3.0 to 3.21 m/s in 10 s and from 2.5 to 4.6 m/s in 120 s before the fix.
    #[test]
    fn the_blend_makes_no_energy() {
        let p = VehicleParams {
            drag_n_per_mps2: 0.0,
            rolling_resistance: 0.0,
            ..VehicleParams::default()
        };
        let cmd = Commands {
            steer_rad: 0.3,
            accel_mps2: 0.0,
        };
        for (v0, secs) in [(3.0, 10.0), (2.5, 120.0), (4.5, 30.0)] {
            let mut veh = Vehicle::new(
                p.clone(),
                ModelKind::Dynamic,
                VehicleState {
                    vx: v0,
                    ..Default::default()
                },
            );
            let mut e = energy(&p, veh.state());
            let e0 = e;
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            for k in 0..(secs / 0.01) as usize {
                veh.step(crate::time::step_time(k, 0.01), 0.01, cmd);
                let next = energy(&p, veh.state());
                assert!(
                    next <= e * (1.0 + 1e-9),
                    "{v0} m/s, step {k}: {e} → {next} J"
                );
                e = next;
            }
            let s = veh.state();
            assert!(s.vx.hypot(s.vy) <= v0, "{v0} m/s → {}", s.vx.hypot(s.vy));
            assert!(e < e0);
        }
    }

    /// A car at rest with its brakes on and its wheels turned stays where it is: the co-
    /// simulation's held ramp vehicles (brake −2 m/s², steering wound to full lock by a lateral
    /// error the car cannot correct at rest) turned 1.5 rad on the spot in about 135 s before the
    /// braking was kept out of the kinematic manifold's yaw term.
    #[test]
    fn a_braked_car_at_rest_does_not_move() {
        let p = VehicleParams::default();
        let cmd = Commands {
            steer_rad: -p.max_steer_rad,
            accel_mps2: -2.0,
        };
        for kind in [ModelKind::Kinematic, ModelKind::Dynamic] {
            let start = VehicleState {
                x: 10.0,
                y: -3.0,
                yaw: 0.3,
                ..Default::default()
            };
            let mut veh = Vehicle::new(p.clone(), kind, start);
            for k in 0..13_000 {
                veh.step(crate::time::step_time(k, 0.01), 0.01, cmd);
            }
            let s = veh.state();
            assert_eq!(
                (s.x, s.y, s.yaw, s.vx, s.vy, s.yaw_rate),
                (10.0, -3.0, 0.3, 0.0, 0.0, 0.0)
            );
            assert!((s.steer + p.max_steer_rad).abs() < 1e-9 && (s.accel + 2.0).abs() < 1e-9);
        }
    }

    /// Lags down to the 1 ms the validation accepts, with the default 10 ms step: the
    /// sub-step follows the shortest time constant. The acceleration follows
    /// `1 − exp(−t/τ)`; a 1.5 ms steering lag settles on the command (issue 12 measured it
    /// settling 3 % short, and acceleration lags of 1–3.5 ms going to NaN within 2 s, with the
    /// fixed 10 ms sub-step).
    #[test]
    fn short_lags_are_stable_and_settle() {
        for tau in [1e-3, 2e-3, 3.5e-3] {
            let p = VehicleParams {
                accel_tau_s: tau,
                steer_tau_s: 1.5e-3,
                accel_delay_s: 0.0,
                steer_delay_s: 0.0,
                ..VehicleParams::default()
            };
            let mut veh = Vehicle::new(
                p,
                ModelKind::Dynamic,
                VehicleState {
                    vx: 10.0,
                    ..Default::default()
                },
            );
            assert!(veh.substep_s() <= tau);
            let cmd = Commands {
                steer_rad: 0.02,
                accel_mps2: 1.0,
            };
            for k in 0..200 {
                veh.step(crate::time::step_time(k, 0.01), 0.01, cmd);
                let s = veh.state();
                assert!(s.is_finite(), "τ = {tau}: step {k}");
                #[allow(clippy::cast_precision_loss)]
                let t = 0.01 * (k + 1) as f64;
                let exact = 1.0 - (-t / tau).exp();
                assert!(
                    (s.accel - exact).abs() < 1e-3,
                    "τ = {tau}, t = {t}: {}",
                    s.accel
                );
            }
            assert!(
                (veh.state().steer - 0.02).abs() < 1e-12,
                "{}",
                veh.state().steer
            );
        }
    }

    #[test]
    fn standstill_is_well_posed_and_does_not_reverse() {
        let p = VehicleParams::default();
        let veh = run(
            p,
            ModelKind::Dynamic,
            1.0,
            Commands {
                steer_rad: 0.3,
                accel_mps2: -3.0,
            },
            3.0,
            0.01,
        );
        let s = veh.state();
        assert!(s.is_finite());
        assert_eq!(s.vx, 0.0);
        assert!(s.x > 0.0 && s.x < 1.0);
    }

    #[test]
    fn steering_delay_rate_and_limit() {
        let p = VehicleParams::default();
        // 0.1 s pure delay: nothing moves in the first 0.1 s
        let veh = run(
            p.clone(),
            ModelKind::Dynamic,
            10.0,
            Commands {
                steer_rad: 1.0,
                accel_mps2: 0.0,
            },
            0.1,
            0.01,
        );
        assert!(veh.state().steer.abs() < 1e-12);
        // then at most the rate limit
        let veh = run(
            p.clone(),
            ModelKind::Dynamic,
            10.0,
            Commands {
                steer_rad: 1.0,
                accel_mps2: 0.0,
            },
            0.3,
            0.01,
        );
        assert!((veh.state().steer - 0.2 * p.max_steer_rate_radps).abs() < 1e-9);
        // and never beyond the angle limit
        let veh = run(
            p.clone(),
            ModelKind::Dynamic,
            10.0,
            Commands {
                steer_rad: 1.0,
                accel_mps2: 0.0,
            },
            5.0,
            0.01,
        );
        assert!(veh.state().steer <= p.max_steer_rad + 1e-12);
        assert!(veh.state().steer > p.max_steer_rad - 1e-3);
    }

    #[test]
    fn dead_band_and_resolution_act_on_the_command() {
        let p = VehicleParams {
            steer_deadband_rad: 1e-3,
            steer_quantum_rad: 1e-3,
            accel_deadband_mps2: 0.05,
            accel_quantum_mps2: 0.1,
            ..VehicleParams::default()
        };
        let go = |p: &VehicleParams, steer_rad: f64, accel_mps2: f64| {
            run(
                p.clone(),
                ModelKind::Dynamic,
                10.0,
                Commands {
                    steer_rad,
                    accel_mps2,
                },
                3.0,
                0.01,
            )
        };
        // inside both dead bands the car behaves exactly as with no command at all
        let held = go(&p, 0.9e-3, 0.04);
        let none = go(&p, 0.0, 0.0);
        assert_eq!(held.state(), none.state());
        assert_eq!(held.state().steer, 0.0);
        assert_eq!(held.state().accel, 0.0);
        assert_eq!(held.state().yaw_rate, 0.0);
        // outside them, the nearest multiple of the resolution is what acts: 1.6 mrad → 2 mrad
        // (3 s ≫ delay + lag, so the wheel angle has settled on it), 0.26 → 0.3 m/s²
        let rounded = go(&p, 1.6e-3, 0.26);
        let exact = go(&VehicleParams::default(), 2e-3, 0.1 * 3.0);
        // first-order lag τ = 0.2 s after the 0.1 s delay: 2 mrad · exp(−2.9 / 0.2) = 1.0e-9 rad short
        let short = 2e-3 * (-2.9_f64 / 0.2).exp();
        assert!(
            (2e-3 - rounded.state().steer - short).abs() < 1e-11,
            "{:?}",
            rounded.state()
        );
        assert_eq!(rounded.state(), exact.state());
    }

    /// The ideal car (no resistances, 10 ms lags, no delays) on Fiala tyres with grip `mu`.
    fn on_fiala(mu: f64) -> VehicleParams {
        VehicleParams {
            tyre_model: TyreModel::Fiala,
            friction_mu: mu,
            ..VehicleParams::ideal()
        }
    }

    /// Largest acceleration of the centre of gravity in the world frame over `secs` of `cmd`
    /// from `v0`, m/s² (finite differences of the world velocity over 1 ms steps).
    fn peak_acceleration(p: VehicleParams, v0: f64, cmd: Commands, secs: f64) -> f64 {
        let dt = 1e-3;
        let mut veh = Vehicle::new(
            p,
            ModelKind::Dynamic,
            VehicleState {
                vx: v0,
                ..Default::default()
            },
        );
        let world = |s: &VehicleState| {
            let (sy, cy) = s.yaw.sin_cos();
            (s.vx * cy - s.vy * sy, s.vx * sy + s.vy * cy)
        };
        let mut peak: f64 = 0.0;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        for k in 0..(secs / dt).round() as usize {
            let before = world(veh.state());
            veh.step(crate::time::step_time(k, dt), dt, cmd);
            let after = world(veh.state());
            peak = peak.max((after.0 - before.0).hypot(after.1 - before.1) / dt);
        }
        peak
    }

    /// A 0.1 rad steering step at 25 m/s asks for 14.8 m/s² of the linear tyres (the steady
    /// turn v²·δ/(L + K_V·v²)); each Fiala axle gives at most μ times its load, so the two
    /// together accelerate the car by at most μ·g, and the step takes all of it.
    #[test]
    fn fiala_tyres_hold_the_friction_limit() {
        let cmd = Commands {
            steer_rad: 0.1,
            accel_mps2: 0.0,
        };
        let mu = 0.8;
        let limit = mu * crate::vehicle::G;
        let fiala = peak_acceleration(on_fiala(mu), 25.0, cmd, 3.0);
        assert!(fiala <= limit * (1.0 + 1e-4), "{fiala} > {limit}");
        assert!(fiala > 0.97 * limit, "{fiala}");
        let p = VehicleParams::ideal();
        let linear = peak_acceleration(p.clone(), 25.0, cmd, 3.0);
        let steady = 25.0 * 25.0 * 0.1 / (p.wheelbase_m() + p.understeer_gradient() * 625.0);
        assert!(
            (linear - steady).abs() < 0.02 * steady,
            "{linear} vs {steady}"
        );
    }

    /// Braking at −6 m/s² on μ = 0.5: the tyres transmit at most μ·g = 4.903 m/s². The
    /// actuator follows `−6·(1 − e^(−t/τ))` (τ = 10 ms) until it reaches that cap at
    /// `t₁ = −τ·ln(1 − μg/6)`, so after 2 s the speed has lost `μg·2 − ∫₀^t₁ (μg − |a|) dt`.
    #[test]
    fn fiala_caps_braking_at_the_friction_limit() {
        let (mu, tau, a) = (0.5, 0.01, -6.0);
        let brake = |p: VehicleParams| {
            let cmd = Commands {
                steer_rad: 0.0,
                accel_mps2: a,
            };
            run(p, ModelKind::Dynamic, 25.0, cmd, 2.0, 0.001).state().vx
        };
        let mg = mu * crate::vehicle::G;
        let t1 = -tau * (1.0 - mg / -a).ln();
        let missing = mg * t1 + a * (t1 - tau * (1.0 - (-t1 / tau).exp()));
        let expected = 25.0 - (mg * 2.0 - missing);
        let fiala = brake(on_fiala(mu));
        assert!((fiala - expected).abs() < 1e-4, "{fiala} vs {expected}");
        // linear tyres brake at the full 6 m/s²
        let full = 25.0 + a * (2.0 - tau * (1.0 - (-2.0_f64 / tau).exp()));
        let linear = brake(VehicleParams::ideal());
        assert!((linear - full).abs() < 1e-4, "{linear}");
    }

    /// Coasting up a 5 % grade (no resistances, no command): gravity alone decelerates the car
    /// by g·sin(atan 0.05) = 0.48973 m/s², so after 4 s it has lost 1.95892 m/s and covered
    /// 20·4 − ½·0.48973·16 m; down the grade it gains the same.
    #[test]
    fn a_grade_pulls_by_g_sin_theta() {
        for grade in [0.05, -0.05] {
            let mut veh = Vehicle::new(
                VehicleParams::ideal(),
                ModelKind::Dynamic,
                VehicleState {
                    vx: 20.0,
                    ..Default::default()
                },
            );
            veh.set_grade(grade);
            for k in 0..400 {
                veh.step(crate::time::step_time(k, 0.01), 0.01, Commands::default());
            }
            let a = 9.806_65 * grade / (1.0_f64 + grade * grade).sqrt();
            assert!((a.abs() - 0.489_73).abs() < 1e-5);
            let s = veh.state();
            assert!((s.vx - (20.0 - 4.0 * a)).abs() < 1e-9, "{}", s.vx);
            assert!((s.x - (80.0 - 8.0 * a)).abs() < 1e-9, "{}", s.x);
            assert!((veh.net_accel() + a).abs() < 1e-12);
        }
    }

    #[test]
    fn substeps_converge() {
        let p = VehicleParams::default();
        let c = Commands {
            steer_rad: 0.02,
            accel_mps2: 0.5,
        };
        let a = run(p.clone(), ModelKind::Dynamic, 25.0, c, 4.0, 0.1);
        let mut b = Vehicle::new(
            p,
            ModelKind::Dynamic,
            VehicleState {
                vx: 25.0,
                ..Default::default()
            },
        )
        .with_max_substep(0.0005);
        for k in 0..40 {
            b.step(crate::time::step_time(k, 0.1), 0.1, c);
        }
        assert!((a.state().x - b.state().x).abs() < 1e-4);
        assert!((a.state().y - b.state().y).abs() < 1e-4);
    }
}
