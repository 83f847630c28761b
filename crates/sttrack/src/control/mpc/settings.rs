//! `controller.mpc.*`: horizon, weights and constraint switches of the MPC.

use crate::control::ControlError;
use crate::control::config::check;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// MPC settings (`controller.mpc.*`). Off unless `enabled` (the `mpc` controller name turns it
/// on); the `lqr`, `longitudinal` and `compensation` sections are then the fallback law of a
/// step whose solve fails.
///
/// Weights are per prediction step; only their ratios matter. Units: weights on metres (m⁻²),
/// radians (rad⁻²), speeds ((m/s)⁻²), accelerations ((m/s²)⁻²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MpcSettings {
    /// Use the MPC for steering and acceleration (default false; `controller.name = "mpc"`
    /// sets it).
    pub enabled: bool,
    /// Prediction horizon, s (default 3; 2–4 s). Longer sees curves and speed changes earlier
    /// and costs time (the solve grows with the cube of the steps).
    pub horizon_s: f64,
    /// Prediction step, s (default 0.1; 0.05–0.1 s). A multiple of the control period is not
    /// required; shorter steps resolve the actuator lags better at more steps per horizon.
    pub step_s: f64,
    /// Weight on the lateral error e, 1/m² (default 10). Raise for tighter lateral tracking.
    pub q_lateral: f64,
    /// Weight on the lateral error rate, (s/m)² (default 0.1). Damps lateral oscillation.
    pub q_lateral_rate: f64,
    /// Weight on the heading error relative to the steady turn's, 1/rad² (default 10).
    pub q_heading: f64,
    /// Weight on the heading error rate, (s/rad)² (default 0.1).
    pub q_heading_rate: f64,
    /// Weight on the steering command's deviation from the steady-turn angle, 1/rad²
    /// (default 10). Larger = gentler steering, more lateral error in transients.
    pub r_steer: f64,
    /// Weight on the change of the steering command between steps, 1/rad² (default 100).
    /// Smooths steering; too large slows the response to curves.
    pub r_steer_change: f64,
    /// Weight on the station error Δs, 1/m² (default 100). Raise for tighter timing; lower
    /// when the position is noisy.
    pub q_station: f64,
    /// Weight on the speed error, (s/m)² (default 1).
    pub q_speed: f64,
    /// Weight on the acceleration command's deviation from the target's acceleration plus the
    /// modelled resistance, (s²/m)² (default 0.1).
    pub r_accel: f64,
    /// Weight on the change of the acceleration command between steps, (s²/m)² (default 0.1).
    pub r_accel_change: f64,
    /// Terminal weight factor: the last prediction step's state weights are this many times
    /// the stage weights (default 10). Stands in for the cost beyond the horizon.
    pub terminal_factor: f64,
    /// Constrain the steering command to the model's `max_steer_rad` (default true).
    pub steer_limit: bool,
    /// Constrain the modelled steering rate to the model's `max_steer_rate_radps`
    /// (default true).
    pub steer_rate_limit: bool,
    /// Constrain the acceleration command to the model's `[min_accel_mps2, max_accel_mps2]`
    /// (default true).
    pub accel_limit: bool,
    /// Constrain the modelled jerk to `max_jerk_mps3` (default true).
    pub jerk_limit: bool,
    /// Largest jerk of the modelled acceleration, m/s³ (default 10; the comfort limit of a
    /// passenger car is about 2–3 in normal driving, emergency manoeuvres need more).
    pub max_jerk_mps3: f64,
    /// Half-width of a lateral corridor `|e| ≤ corridor_m` the prediction must stay in, m
    /// (default 0 = off). A corridor that cannot be kept makes the step infeasible (fallback).
    pub corridor_m: f64,
    /// Interior-point iteration limit of one solve (default 50).
    pub max_iterations: u32,
    /// Try the unconstrained minimiser first and call Clarabel only when it violates a
    /// constraint (default true). The result is the same QP solution either way (the QP is
    /// convex); off, Clarabel solves every step (about 20× slower per step on a highway).
    pub screen_unconstrained: bool,
}

impl Default for MpcSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            horizon_s: 3.0,
            step_s: 0.1,
            q_lateral: 10.0,
            q_lateral_rate: 0.1,
            q_heading: 10.0,
            q_heading_rate: 0.1,
            r_steer: 10.0,
            r_steer_change: 100.0,
            q_station: 100.0,
            q_speed: 1.0,
            r_accel: 0.1,
            r_accel_change: 0.1,
            terminal_factor: 10.0,
            steer_limit: true,
            steer_rate_limit: true,
            accel_limit: true,
            jerk_limit: true,
            max_jerk_mps3: 10.0,
            corridor_m: 0.0,
            max_iterations: 50,
            screen_unconstrained: true,
        }
    }
}

impl MpcSettings {
    /// Number of prediction steps, `round(horizon_s / step_s)`.
    pub fn steps(&self) -> usize {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (self.horizon_s / self.step_s).round().max(1.0) as usize;
        n
    }

    /// Checks every setting; errors name the dotted key.
    pub fn validate(&self) -> Result<(), ControlError> {
        check(
            "controller.mpc.step_s",
            self.step_s,
            (0.005..=0.5).contains(&self.step_s),
            "must be in [0.005, 0.5] s",
        )?;
        check(
            "controller.mpc.horizon_s",
            self.horizon_s,
            self.horizon_s >= self.step_s && self.horizon_s / self.step_s <= 200.0,
            "must be ≥ step_s and at most 200 steps",
        )?;
        for (key, w) in [
            ("controller.mpc.q_lateral", self.q_lateral),
            ("controller.mpc.q_lateral_rate", self.q_lateral_rate),
            ("controller.mpc.q_heading", self.q_heading),
            ("controller.mpc.q_heading_rate", self.q_heading_rate),
            ("controller.mpc.r_steer_change", self.r_steer_change),
            ("controller.mpc.q_station", self.q_station),
            ("controller.mpc.q_speed", self.q_speed),
            ("controller.mpc.r_accel_change", self.r_accel_change),
            ("controller.mpc.corridor_m", self.corridor_m),
        ] {
            check(key, w, w >= 0.0 && w.is_finite(), "must be finite and ≥ 0")?;
        }
        for (key, w) in [
            ("controller.mpc.r_steer", self.r_steer),
            ("controller.mpc.r_accel", self.r_accel),
            ("controller.mpc.terminal_factor", self.terminal_factor),
            ("controller.mpc.max_jerk_mps3", self.max_jerk_mps3),
        ] {
            check(key, w, w > 0.0 && w.is_finite(), "must be finite and > 0")?;
        }
        check(
            "controller.mpc.max_iterations",
            f64::from(self.max_iterations),
            self.max_iterations >= 1,
            "must be ≥ 1",
        )
    }
}
