//! Latency compensation: the measured state, which describes the vehicle at its time stamp
//! (the localisation latency ago), predicted forward to the present with the controller's
//! model of the vehicle and the commands the controller has already sent.
//!
//! The prediction replays the controller's own commands through the same single-track model
//! and actuator chain (pure delay, first-order lag, steering rate and angle limits) the plant
//! uses, with the controller's model parameters: commands issued before the stamp that are
//! still in the delay lines are preloaded, the commands issued since are applied at their
//! issue times. The actuator state the localisation does not measure (the powertrain
//! acceleration) is estimated by the same delay and lag driven by the sent commands. The
//! replay has the model's tyres and driving resistances and the road's grade
//! ([`Predictor::set_grade`]).
//!
//! ```
//! use sttrack::control::predictor::Predictor;
//! use sttrack::vehicle::{Commands, Measured, VehicleParams};
//! let p = VehicleParams { steer_delay_s: 0.0, accel_delay_s: 0.0, accel_tau_s: 0.001,
//!     drag_n_per_mps2: 0.0, rolling_resistance: 0.0, ..VehicleParams::default() };
//! let mut pr = Predictor::new(&p, 0.01);
//! let m = Measured { stamp_s: 0.0, x: 0.0, y: 0.0, yaw: 0.0, vx: 20.0, vy: 0.0, yaw_rate: 0.0, steer: 0.0 };
//! for k in 0..10 {
//!     pr.record(sttrack::time::step_time(k, 0.01), Commands::default());
//! }
//! // straight at 20 m/s: 0.1 s later the car is 2 m further on
//! let now = pr.predict(&m, 0.1, 0.0);
//! assert!((now.x - 2.0).abs() < 1e-9 && now.stamp_s == 0.1);
//! ```

use crate::vehicle::{Commands, Measured, ModelKind, Vehicle, VehicleParams, VehicleState};
use std::collections::VecDeque;

/// One command the controller sent, with the actuator acceleration it estimates at that time.
#[derive(Debug, Clone, Copy)]
struct Sent {
    t: f64,
    cmd: Commands,
    /// Estimated powertrain acceleration at `t` (before `cmd` acts), m/s².
    accel_est: f64,
}

/// Predicts stamped measurements to the present (see the module documentation).
#[derive(Debug, Clone)]
pub struct Predictor {
    sim: Vehicle,
    sent: VecDeque<Sent>,
    accel_est: f64,
    dt: f64,
    /// `exp(−dt/τ_a)`: the share of the acceleration estimate's gap to the command left after
    /// one control period.
    accel_decay: f64,
    keep_s: f64,
}

/// Longest measurement age the predictor keeps commands for, s (the largest latency the
/// settings accept).
const MAX_AGE_S: f64 = 10.0;

impl Predictor {
    /// A predictor with the controller's vehicle `model` at control period `dt`.
    pub fn new(model: &VehicleParams, dt: f64) -> Self {
        // RK4 on a first-order lag is stable for h < 2.78 τ: the sub-step is kept ≤ τ
        let h = dt
            .min(Vehicle::DEFAULT_MAX_SUBSTEP_S)
            .min(model.steer_tau_s)
            .min(model.accel_tau_s);
        let sim = Vehicle::new(model.clone(), ModelKind::Dynamic, VehicleState::default())
            .with_max_substep(h);
        Self {
            keep_s: MAX_AGE_S + model.steer_delay_s.max(model.accel_delay_s) + 2.0 * dt,
            sim,
            sent: VecDeque::new(),
            accel_est: 0.0,
            dt,
            accel_decay: (-dt / model.accel_tau_s).exp(),
        }
    }

    /// Sets the grade of the road the predictions replay on, dz/ds in the direction of travel
    /// (default 0: flat). The controller sets it to the path's grade at the matched station
    /// before each prediction; over a latency of 0.1 s at 30 m/s the car moves 3 m, so one
    /// grade per prediction is the road's to within its change over those metres.
    pub fn set_grade(&mut self, grade: f64) {
        self.sim.set_grade(grade);
    }

    /// The estimated powertrain acceleration (actuator state) at the last recorded time, m/s².
    pub fn accel_estimate(&self) -> f64 {
        self.accel_est
    }

    /// The commands sent at or after `from` (s), oldest first, with their issue times.
    pub fn sent_since(&self, from: f64) -> impl Iterator<Item = (f64, Commands)> + '_ {
        self.sent
            .iter()
            .filter(move |s| s.t >= from - 1e-9)
            .map(|s| (s.t, s.cmd))
    }

    /// Records the command sent at control time `t` and advances the acceleration estimate to
    /// `t + dt` (the command in force after the model's delay, through its lag).
    pub fn record(&mut self, t: f64, cmd: Commands) {
        self.sent.push_back(Sent {
            t,
            cmd,
            accel_est: self.accel_est,
        });
        while self.sent.front().is_some_and(|s| s.t < t - self.keep_s) {
            self.sent.pop_front();
        }
        let p = self.sim.params();
        let seen = t - p.accel_delay_s;
        let u = self
            .sent
            .iter()
            .rev()
            .find(|s| s.t <= seen + 1e-9)
            .map_or(0.0, |s| s.cmd.accel_mps2)
            .clamp(p.min_accel_mps2, p.max_accel_mps2);
        self.accel_est = u + (self.accel_est - u) * self.accel_decay;
    }

    /// `meas` predicted from its stamp to time `now` (s). An unstamped measurement (`NaN`
    /// stamp) is taken to be `nominal_latency_s` old. A measurement no older than 1 ns is
    /// returned as it is.
    pub fn predict(&mut self, meas: &Measured, now: f64, nominal_latency_s: f64) -> Measured {
        let stamp = if meas.stamp_s.is_finite() {
            meas.stamp_s
        } else {
            now - nominal_latency_s
        };
        if now - stamp <= 1e-9 {
            return Measured {
                stamp_s: now,
                ..*meas
            };
        }
        let at_stamp = self.sent.partition_point(|s| s.t < stamp - 1e-9);
        let accel = self
            .sent
            .get(at_stamp)
            .map_or(self.accel_est, |s| s.accel_est);
        self.sim.restart(VehicleState {
            x: meas.x,
            y: meas.y,
            yaw: meas.yaw,
            vx: meas.vx,
            vy: meas.vy,
            yaw_rate: meas.yaw_rate,
            steer: meas.steer,
            accel,
        });
        let p = self.sim.params();
        let pipe = stamp - p.steer_delay_s.max(p.accel_delay_s) - self.dt;
        let mut t = stamp;
        let mut pending: Option<Sent> = None;
        let first = self.sent.partition_point(|s| s.t < pipe - 1e-9);
        for s in self.sent.range(first..) {
            if s.t >= now - 1e-9 {
                break;
            }
            if s.t < stamp - 1e-9 {
                self.sim.preload(s.t, s.cmd);
                continue;
            }
            if let Some(prev) = pending.take() {
                self.sim.step(prev.t, s.t - prev.t, prev.cmd);
                t = s.t;
            }
            pending = Some(*s);
        }
        match pending {
            Some(prev) if now > prev.t => self.sim.step(prev.t, now - prev.t, prev.cmd),
            // no command sent since the stamp: coast on what is in the pipe
            _ if now > t => {
                let held = self.sent.back().map_or(Commands::default(), |s| s.cmd);
                self.sim.step(t, now - t, held);
            }
            _ => {}
        }
        let st = self.sim.state();
        Measured::from_state(now, st)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant turn in closed form. With the kinematic single-track model (blend speeds
    /// raised above the test speed), no driving resistances and a held steering angle δ, the
    /// centre of gravity moves on a circle: yaw rate r = v_x tan δ / L, lateral speed
    /// v_y = l_r r, speed V = √(v_x² + v_y²), course ψ + β with β = atan(v_y/v_x), so after T
    /// x = x₀ + (V/r)(sin(ψ₀ + β + rT) − sin(ψ₀ + β)), y = y₀ − (V/r)(cos(ψ₀ + β + rT) −
    /// cos(ψ₀ + β)), ψ = ψ₀ + rT. The predictor, given the measurement 0.1 s old (stamp) and
    /// the commands sent since (all δ, through the 0.1 s steering delay), must land there.
    #[test]
    fn constant_turn_prediction_matches_the_circle() {
        let p = VehicleParams {
            blend_low_mps: 30.0,
            blend_high_mps: 31.0,
            drag_n_per_mps2: 0.0,
            rolling_resistance: 0.0,
            ..VehicleParams::default()
        };
        let (vx, delta, dt, latency) = (12.0_f64, 0.04_f64, 0.01, 0.1);
        let l = p.wheelbase_m();
        let r = vx * delta.tan() / l;
        let vy = p.lr_m * r;
        let m = Measured {
            stamp_s: 5.0,
            x: 3.0,
            y: -2.0,
            yaw: 0.7,
            vx,
            vy,
            yaw_rate: r,
            steer: delta,
        };
        let mut pr = Predictor::new(&p, dt);
        let cmd = Commands {
            steer_rad: delta,
            accel_mps2: 0.0,
        };
        // commands since well before the stamp (the steering delay's pipe) until now
        for k in 0..=40 {
            pr.record(4.7 + crate::time::step_time(k, dt), cmd);
        }
        let now = 5.0 + latency;
        let got = pr.predict(&m, now, 0.0);
        let v = vx.hypot(vy);
        let course = m.yaw + (vy / vx).atan();
        let x = m.x + v / r * ((course + r * latency).sin() - course.sin());
        let y = m.y - v / r * ((course + r * latency).cos() - course.cos());
        assert!((got.x - x).abs() < 1e-9, "x {} vs {x}", got.x);
        assert!((got.y - y).abs() < 1e-9, "y {} vs {y}", got.y);
        assert!((got.yaw - (m.yaw + r * latency)).abs() < 1e-12);
        assert_eq!(got.stamp_s, now);
        // unstamped: the nominal latency decides the horizon, with the same answer
        let got2 = pr.predict(
            &Measured {
                stamp_s: f64::NAN,
                ..m
            },
            now,
            latency,
        );
        assert!((got2.x - x).abs() < 1e-9 && (got2.y - y).abs() < 1e-9);
    }

    /// A measurement stamped at 0 s: at the origin heading east at 20 m/s, nothing turning.
    fn straight_at_20() -> Measured {
        Measured {
            stamp_s: 0.0,
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
            vx: 20.0,
            vy: 0.0,
            yaw_rate: 0.0,
            steer: 0.0,
        }
    }

    /// The commands sent during the latency act on the prediction after the model's delay:
    /// a straight run at 20 m/s with the acceleration actuator ideal (1 ms lag, no delay) and
    /// +2 m/s² sent for the 0.1 s since the stamp gives x = vT + ½aT² (lag error ≤ a·τ·T).
    #[test]
    fn commands_sent_since_the_stamp_are_replayed() {
        let p = VehicleParams {
            accel_delay_s: 0.0,
            accel_tau_s: 0.001,
            drag_n_per_mps2: 0.0,
            rolling_resistance: 0.0,
            ..VehicleParams::default()
        };
        let mut pr = Predictor::new(&p, 0.01);
        let m = straight_at_20();
        for k in 0..10 {
            pr.record(
                crate::time::step_time(k, 0.01),
                Commands {
                    steer_rad: 0.0,
                    accel_mps2: 2.0,
                },
            );
        }
        let got = pr.predict(&m, 0.1, 0.0);
        let want = 20.0 * 0.1 + 0.5 * 2.0 * 0.01;
        assert!(
            (got.x - want).abs() < 2.0 * 0.001 * 0.1,
            "{} vs {want}",
            got.x
        );
        assert!((got.vx - 20.2).abs() < 2.0 * 0.001 + 1e-9, "{}", got.vx);
        // and the actuator estimate has reached the command
        assert!((pr.accel_estimate() - 2.0).abs() < 1e-9);
    }

    /// Coasting up a 5 % grade without resistances: the replay slows the car by
    /// g·sin θ = 9.80665·0.05/√1.0025 = 0.48972 m/s² and over 0.1 s it covers
    /// 2 − ½·0.48972·0.01 = 1.997551 m from 20 m/s (the flat replay: 2 m).
    #[test]
    fn the_replay_climbs_the_grade() {
        let p = VehicleParams {
            steer_delay_s: 0.0,
            accel_delay_s: 0.0,
            accel_tau_s: 0.001,
            drag_n_per_mps2: 0.0,
            rolling_resistance: 0.0,
            ..VehicleParams::default()
        };
        let mut pr = Predictor::new(&p, 0.01);
        let m = straight_at_20();
        for k in 0..10 {
            pr.record(crate::time::step_time(k, 0.01), Commands::default());
        }
        pr.set_grade(0.05);
        let now = pr.predict(&m, 0.1, 0.0);
        let a = crate::vehicle::G * 0.05 / 1.0025f64.sqrt();
        assert!((a - 0.489_72).abs() < 1e-5);
        assert!((now.vx - (20.0 - a * 0.1)).abs() < 1e-9, "{}", now.vx);
        assert!((now.x - (2.0 - 0.5 * a * 0.01)).abs() < 1e-9, "{}", now.x);
        pr.set_grade(0.0);
        assert!((pr.predict(&m, 0.1, 0.0).x - 2.0).abs() < 1e-9);
    }
}
