//! The longitudinal response of a car to a step in its acceleration command, in closed form
//! relative to its target.
//!
//! With the command stepped to `u` at `t = 0`, the actuator state (starting at `a₀`) follows
//! `u + (a₀ − u)·e^{−(t−d)⁺/τ}` (pure delay `d`, first-order lag `τ`), and the vehicle's
//! acceleration relative to its target is `Δa(t) = −c − A·(1 − e^{−x/τ})`, `x = (t − d)⁺`,
//! with `A = a₀ − u` and `c = R + a_T − a₀` (`R` the driving resistance, `a_T` the target's
//! acceleration). Integrated twice:
//!
//! - `Δv(t) = v₀ − c·t − A·(x − τ(1 − e^{−x/τ}))`
//! - `Δp(t) = p₀ + v₀·t − c·t²/2 − A·(x²/2 − τx + τ²(1 − e^{−x/τ}))`
//!
//! Used for the lead a start offset forces on any controller
//! ([`crate::merging::forced_lead_m`], `u` the braking limit) and for the band guard of the
//! longitudinal loop ([`crate::control::compensation::CompensationSettings::guard_accel_mps2`]).

/// How fast a vehicle can take out a lead over its target: the acceleration actuator's delay
/// and lag, how far its acceleration drops, and the relative deceleration before it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakingResponse {
    /// Pure delay of the acceleration actuator, s (`vehicle.accel_delay_s`, default 0.05 s).
    pub delay_s: f64,
    /// First-order lag of the acceleration actuator, s (`vehicle.accel_tau_s`, default 0.3 s;
    /// ≥ 1 ms).
    pub lag_s: f64,
    /// `A = a₀ − u`: how far the commanded acceleration `u` is below the actuator's present
    /// acceleration `a₀`, m/s² (6 for a car at zero acceleration braking at its default
    /// 6 m/s²; negative for a command above `a₀`, allowed while `A + c > 0`).
    pub braking_mps2: f64,
    /// `c = R + a_T,max − a₀`: the deceleration relative to the target available from the
    /// first instant, before the actuator moves, m/s² (the driving resistance the actuator
    /// does not yet counter, plus the target's largest acceleration over the braking, minus
    /// the actuator's acceleration at the start; negative when the car starts out
    /// accelerating harder than its target).
    pub head_start_mps2: f64,
}

impl BrakingResponse {
    /// Relative speed `Δv(t)`, m/s, from `v0` (m/s) at `t = 0`.
    pub fn speed_mps(&self, v0: f64, t: f64) -> f64 {
        let x = (t - self.delay_s).max(0.0);
        let tau = self.lag_s;
        v0 - self.head_start_mps2 * t - self.braking_mps2 * (x - tau * (1.0 - (-x / tau).exp()))
    }

    /// Relative position `Δp(t)`, m, from `p0` (m) and `v0` (m/s) at `t = 0`.
    pub fn lead_m(&self, p0: f64, v0: f64, t: f64) -> f64 {
        let x = (t - self.delay_s).max(0.0);
        let tau = self.lag_s;
        let g = 0.5 * x * x - tau * x + tau * tau * (1.0 - (-x / tau).exp());
        p0 + v0 * t - 0.5 * self.head_start_mps2 * t * t - self.braking_mps2 * g
    }

    /// When the relative speed is largest, s: `Δv' = −c − A(1 − e^{−x/τ})` is zero at
    /// `x = −τ ln(1 + c/A)` for `c < 0`, and `t = 0` otherwise.
    fn fastest_s(&self) -> f64 {
        let c = self.head_start_mps2;
        if c >= 0.0 {
            0.0
        } else {
            self.delay_s - self.lag_s * (1.0 + c / self.braking_mps2).ln()
        }
    }

    /// The peak relative position, m, from `p0` (m) and `v0` (m/s) at `t = 0`: `Δp` where
    /// `Δv` falls back to zero, or `p0` if it never rises above zero. Needs `A + c > 0` (the
    /// relative acceleration ends negative; otherwise `Δv` may never fall back and the result
    /// is `+∞`). The root of `Δv` after the fastest instant is found by Newton's method to
    /// 1e-13 s relative.
    ///
    /// ```
    /// use sttrack::vehicle::BrakingResponse;
    /// // ideal brakes (no delay, 1 ms lag) at 2 m/s²: p0 + v0²/(2·2) to within the lag
    /// let b = BrakingResponse { delay_s: 0.0, lag_s: 1e-3, braking_mps2: 2.0, head_start_mps2: 0.0 };
    /// assert!((b.peak_lead_m(0.1, 1.0) - 0.35).abs() < 2e-3);
    /// ```
    pub fn peak_lead_m(&self, p0: f64, v0: f64) -> f64 {
        if self.braking_mps2 + self.head_start_mps2 <= 0.0 {
            return f64::INFINITY;
        }
        let t0 = self.fastest_s();
        if self.speed_mps(v0, t0) <= 0.0 {
            return p0;
        }
        // Δv decreases after t0 and ends below zero (A + c > 0). Newton's method converges
        // to its root monotonically from the side where the tangent does not cross the
        // curve: from a point past the root when Δv is concave (A > 0, linear then concave),
        // from t0 when it is convex (A ≤ 0)
        let mut t = if self.braking_mps2 > 0.0 {
            let mut hi = t0 + self.delay_s + self.lag_s + 1.0;
            while self.speed_mps(v0, hi) > 0.0 {
                hi *= 2.0;
            }
            hi
        } else {
            t0
        };
        for _ in 0..100 {
            let slope = self.relative_accel_mps2(t);
            if slope >= 0.0 {
                break;
            }
            let step = self.speed_mps(v0, t) / slope;
            t -= step;
            if step.abs() <= 1e-13 * t.max(1.0) {
                break;
            }
        }
        self.lead_m(p0, v0, t)
    }

    /// Relative acceleration `Δa(t) = −c − A(1 − e^{−x/τ})`, m/s².
    fn relative_accel_mps2(&self, t: f64) -> f64 {
        let x = (t - self.delay_s).max(0.0);
        -self.head_start_mps2 - self.braking_mps2 * (1.0 - (-x / self.lag_s).exp())
    }
}
