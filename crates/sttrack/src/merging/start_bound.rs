//! The lead a start offset forces on any controller: a vehicle that starts ahead of its target
//! and faster than it keeps gaining until its brakes have taken the speed excess out, and its
//! brakes answer through the acceleration actuator's delay and lag. The smallest peak lead any
//! longitudinal controller can achieve is the one of full braking from the first instant; a
//! measured envelope lead below it would be an error in the measurement.
//!
//! With the commanded acceleration at its minimum `u_min` from `t = 0`, the actuator state
//! (starting at `a₀`) follows `u_min + (a₀ − u_min)·e^{−(t−d)⁺/τ}` (pure delay `d`, first-order
//! lag `τ`), and the vehicle's acceleration relative to its target is at least
//! `Δa(t) = −c − A·(1 − e^{−x/τ})`, `x = (t − d)⁺`, with `A = a₀ − u_min` and
//! `c = R + a_T,max − a₀` (`R` the driving resistance, `a_T,max` the target's largest
//! acceleration over the braking). Integrated twice:
//!
//! - `Δv(t) = v₀ − c·t − A·(x − τ(1 − e^{−x/τ}))`
//! - `Δp(t) = p₀ + v₀·t − c·t²/2 − A·(x²/2 − τx + τ²(1 − e^{−x/τ}))`
//!
//! and the bound is `Δp` where `Δv` falls back to zero (or `p₀` if it never rises above zero).
//!
//! ```
//! use sttrack::merging::{BrakingResponse, forced_lead_m};
//! // 0.5 m and 0.5 m/s ahead, 0.05 s delay, 0.3 s lag, 6 m/s² of braking, no resistance
//! let b = BrakingResponse { delay_s: 0.05, lag_s: 0.3, braking_mps2: 6.0, head_start_mps2: 0.0 };
//! let lead = forced_lead_m(0.5, 0.5, &b).unwrap();
//! assert!((lead - 0.60723).abs() < 1e-5);
//! ```

use super::MergeError;
pub use crate::vehicle::BrakingResponse;

/// The smallest peak lead, m, any controller can hold a vehicle to that starts `lead0_m` (m)
/// ahead of its target and `speed_excess_mps` (m/s) faster, braking as `b` allows (see the
/// module documentation). At least `lead0_m`.
///
/// Errors ([`MergeError::InvalidSetting`]): a non-finite input, a lag under 1 ms, a delay
/// below 0, or braking that never overcomes the head start (`A + c ≤ 0`: the lead grows
/// without bound).
pub fn forced_lead_m(
    lead0_m: f64,
    speed_excess_mps: f64,
    b: &BrakingResponse,
) -> Result<f64, MergeError> {
    let checks: [(&'static str, f64, bool, &'static str); 6] = [
        ("lead0_m", lead0_m, lead0_m.is_finite(), "finite"),
        (
            "speed_excess_mps",
            speed_excess_mps,
            speed_excess_mps.is_finite(),
            "finite",
        ),
        (
            "delay_s",
            b.delay_s,
            b.delay_s >= 0.0 && b.delay_s.is_finite(),
            "finite, ≥ 0 s",
        ),
        (
            "lag_s",
            b.lag_s,
            b.lag_s >= 1e-3 && b.lag_s.is_finite(),
            "finite, ≥ 1 ms",
        ),
        (
            "head_start_mps2",
            b.head_start_mps2,
            b.head_start_mps2.is_finite(),
            "finite",
        ),
        (
            "braking_mps2",
            b.braking_mps2,
            b.braking_mps2.is_finite() && b.braking_mps2 + b.head_start_mps2.min(0.0) > 0.0,
            "finite and above a negative head start (else the lead grows without bound)",
        ),
    ];
    if let Some(&(field, value, _, expected)) = checks.iter().find(|c| !c.2) {
        return Err(MergeError::InvalidSetting {
            field,
            value,
            expected,
        });
    }
    Ok(b.peak_lead_m(lead0_m, speed_excess_mps).max(lead0_m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::{Commands, ModelKind, Vehicle, VehicleParams, VehicleState};

    const B: BrakingResponse = BrakingResponse {
        delay_s: 0.05,
        lag_s: 0.3,
        braking_mps2: 6.0,
        head_start_mps2: 0.0,
    };

    /// Hand-worked: 0.5 m and 0.5 m/s ahead, d = 0.05 s, τ = 0.3 s, A = 6 m/s², c = 0. The
    /// speed excess is gone at x = 0.25519 s after the delay (root of x − τ(1 − e^{−x/τ}) =
    /// 0.5/6, found with SciPy's brentq), where
    /// Δp = 0.5 + 0.5·0.05 + 0.5x − 6(x²/2 − τx + τ²(1 − e^{−x/τ})) = 0.607229 m. With A = 7
    /// (the same brentq) 0.600550 m; a start behind or slower is its own bound.
    #[test]
    fn hand_worked_bounds() {
        assert!((forced_lead_m(0.5, 0.5, &B).unwrap() - 0.607_229_1).abs() < 1e-6);
        let b7 = BrakingResponse {
            braking_mps2: 7.0,
            ..B
        };
        assert!((forced_lead_m(0.5, 0.5, &b7).unwrap() - 0.600_549_8).abs() < 1e-6);
        assert_eq!(forced_lead_m(0.5, -0.2, &B).unwrap(), 0.5);
        assert_eq!(forced_lead_m(-0.3, 0.0, &B).unwrap(), -0.3);
        let never = BrakingResponse {
            braking_mps2: 1.0,
            head_start_mps2: -1.5,
            ..B
        };
        assert!(forced_lead_m(0.5, 0.5, &never).is_err());
    }

    /// Against an independent integration: the plant (RK4, its own delay line and lag)
    /// braking at its limit from 0.5 m/s above a target cruising at 20 m/s, drag and rolling
    /// resistance on. The bound takes c = R(20.5 m/s), the largest resistance of the braking;
    /// the plant's peak lead (0.097290 m) is at most 0.1 mm above it (0.097256 m: the
    /// resistance falls as the car slows) and never below.
    #[test]
    fn the_plant_braking_at_its_limit_peaks_at_the_bound() {
        let p = VehicleParams::default();
        let (v_t, dv, dt) = (20.0, 0.5, 0.001);
        let mut car = Vehicle::new(
            p.clone(),
            ModelKind::Dynamic,
            VehicleState {
                vx: v_t + dv,
                ..Default::default()
            },
        );
        let brake = Commands {
            steer_rad: 0.0,
            accel_mps2: p.min_accel_mps2,
        };
        let (mut peak, mut x) = (0.0f64, 0.0f64);
        for k in 0..3000usize {
            let t = crate::time::step_time(k, dt);
            car.step(t, dt, brake);
            x = car.state().x - v_t * crate::time::step_time(k + 1, dt);
            peak = peak.max(x);
        }
        assert!(x < peak, "the lead peaked within 3 s");
        let b = BrakingResponse {
            delay_s: p.accel_delay_s,
            lag_s: p.accel_tau_s,
            braking_mps2: -p.min_accel_mps2,
            head_start_mps2: p.resistance_mps2(v_t + dv),
        };
        let bound = forced_lead_m(0.0, dv, &b).unwrap();
        assert!(
            peak >= bound - 1e-6 && peak <= bound + 1e-4,
            "{peak} vs {bound}"
        );
    }
}
