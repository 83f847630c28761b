//! The lead–lag acceleration compensation (paper §2.2, equation 7) and the band guard that
//! keeps a drifting lead–lag inside its band.

use serde::{Deserialize, Serialize};

use crate::vehicle::BrakingResponse;

/// Settings of the acceleration compensation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct CompensationSettings {
    /// Whether compensation is applied.
    pub enabled: bool,
    /// Dead band |Δp| ≤ threshold without compensation, m (paper: 0.5).
    pub threshold_m: f64,
    /// Correction time T_ω, s: the excess beyond the threshold would be removed in T_ω under
    /// the constant acceleration `2·excess/T_ω²` (s = ½aT²). Smaller = more aggressive. The
    /// paper gives no value; the default 3 s is the smallest of the README sweep (1–6 s) whose
    /// recovery from a 7 m/s deficit brakes no harder than 2 m/s² with command jerk ≤ 4 m/s³.
    pub t_omega_s: f64,
    /// Band guard, m/s² (0 = off; default 6): the largest relative acceleration the guard may
    /// command to keep the lead–lag inside the threshold band. Each step it takes the present
    /// Δp, the relative speed Δv = v − v_target and the relative acceleration of the
    /// actuator, and finds in closed form (`sttrack::vehicle::BrakingResponse`, through the
    /// model's acceleration delay and lag) the smallest constant relative deceleration `b`
    /// held from now whose peak Δp stays at the band's edge; when more than 0.5 m/s² is
    /// needed the command is at most `a_target + R − b` while the drift is a lead (at least
    /// `a_target + R + b` while it is a lag), `b` capped here and by the vehicle's limits.
    /// Equation 7 answers a lead once it is outside the band, at `2·excess/T_ω²`; the guard
    /// answers the drift that will take it there (a vehicle handed over 0.5 m and 0.5 m/s
    /// ahead brakes at once). Beyond the band it stops a drift within 2 cm and leaves the way
    /// back to the loop and eq. 7. Small errors never engage it. Higher holds the band closer
    /// at the cost of harder braking.
    pub guard_accel_mps2: f64,
}

impl Default for CompensationSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            threshold_m: 0.5,
            t_omega_s: 3.0,
            guard_accel_mps2: 6.0,
        }
    }
}

/// Equation 7: `−2(Δp − th)/T_ω²` when leading beyond the threshold, `−2(Δp + th)/T_ω²` when
/// lagging beyond it, 0 inside the band. `dp` is the lead–lag Δp in metres (lead positive).
///
/// ```
/// use sttrack::control::compensation::a_compensation;
/// assert_eq!(a_compensation(0.4, 0.5, 2.0), 0.0);
/// assert_eq!(a_compensation(1.5, 0.5, 2.0), -0.5);  // 1 m ahead of the band → brake
/// assert_eq!(a_compensation(-2.5, 0.5, 2.0), 1.0);  // 2 m behind → accelerate
/// ```
pub fn a_compensation(dp: f64, threshold_m: f64, t_omega_s: f64) -> f64 {
    let k = 2.0 / (t_omega_s * t_omega_s);
    if dp > threshold_m {
        -k * (dp - threshold_m)
    } else if dp < -threshold_m {
        -k * (dp + threshold_m)
    } else {
        0.0
    }
}

/// Relative deceleration the band guard leaves to the loop, m/s²: while holding this much
/// from now keeps the peak inside the band, the guard is idle.
const GUARD_ENGAGE_MPS2: f64 = 0.5;

/// Beyond the band, how much further the guard lets the lead–lag drift, m.
const GUARD_BEYOND_M: f64 = 0.02;
/// Beyond the band, the relative deceleration below which the guard stays idle, m/s².
const GUARD_BEYOND_ENGAGE_MPS2: f64 = 0.05;

/// The band guard of [`CompensationSettings::guard_accel_mps2`] for one vehicle: its
/// acceleration actuator (the controller's model) and the band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandGuard {
    /// Half-width of the band, m (the compensation's `threshold_m`).
    pub threshold_m: f64,
    /// Largest relative acceleration the guard commands, m/s² (> 0).
    pub max_mps2: f64,
    /// Pure delay of the acceleration actuator, s.
    pub delay_s: f64,
    /// First-order lag of the acceleration actuator, s (≥ 1 ms).
    pub lag_s: f64,
}

impl BandGuard {
    /// The relative acceleration (`u − a_target − R`, m/s²) to command from a lead–lag `dp`
    /// (m, lead positive) drifting at `dv` (m/s, `v − v_target`) with the actuator's present
    /// relative acceleration `a_rel` (m/s², `a − R − a_target`), or `None` while 0.5 m/s²
    /// would hold the band. Negative (brake) when the drift is forward, positive when it is
    /// backward; `−max_mps2` (or `+`) when even that cannot hold the band.
    ///
    /// ```
    /// use sttrack::control::compensation::BandGuard;
    /// let g = BandGuard { threshold_m: 0.5, max_mps2: 6.0, delay_s: 0.0, lag_s: 1e-3 };
    /// // 0.1 m ahead, 1.2 m/s faster, ideal actuator: b = v²/(2·0.4) = 1.8 m/s² to stop at 0.5 m
    /// let a = g.accel(0.1, 1.2, 0.0).unwrap();
    /// assert!((a + 1.8).abs() < 0.01, "{a}");
    /// // the same drift backwards from 0.1 m behind: accelerate
    /// assert!((g.accel(-0.1, -1.2, 0.0).unwrap() - 1.8).abs() < 0.01);
    /// // drifting back into the band, or slowly enough for 0.5 m/s²
    /// assert_eq!(g.accel(0.7, -0.5, 0.0), None);
    /// assert_eq!(g.accel(0.1, 0.3, 0.0), None);
    /// // already at the edge and drifting out: as hard as allowed
    /// assert_eq!(g.accel(0.5, 0.5, 0.0), Some(-6.0));
    /// ```
    pub fn accel(&self, dp: f64, dv: f64, a_rel: f64) -> Option<f64> {
        if self.max_mps2 <= GUARD_ENGAGE_MPS2 || dv == 0.0 || !dv.is_finite() {
            return None;
        }
        // mirror a backward drift onto a forward one
        let sign = dv.signum();
        let (p, v, a) = (sign * dp, sign * dv, sign * a_rel);
        // inside the band: hold its edge, leaving gentle braking to the loop; beyond it:
        // stop the drift within GUARD_BEYOND_M, with as little as it takes
        let (edge, gentlest) = if p < self.threshold_m {
            (self.threshold_m, GUARD_ENGAGE_MPS2)
        } else {
            (p + GUARD_BEYOND_M, GUARD_BEYOND_ENGAGE_MPS2)
        };
        if self.peak_bound(p, v, a, gentlest) <= edge {
            return None;
        }
        // f(b) = peak(b) − edge falls with b: idle while the gentlest braking holds the edge,
        // the limit when even that does not
        let f_gentlest = self.peak(p, v, a, gentlest) - edge;
        if f_gentlest <= 0.0 {
            return None;
        }
        let f_max = self.peak(p, v, a, self.max_mps2) - edge;
        if f_max >= 0.0 {
            return Some(-sign * self.max_mps2);
        }
        // regula falsi (Illinois) on f, kept bracketed
        let (mut lo, mut hi) = (gentlest, self.max_mps2);
        let (mut f_lo, mut f_hi) = (f_gentlest, f_max);
        let mut side = 0i8;
        for _ in 0..30 {
            let mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            let f = self.peak(p, v, a, mid) - edge;
            if f > 0.0 {
                (lo, f_lo) = (mid, f);
                if side == -1 {
                    f_hi *= 0.5;
                }
                side = -1;
            } else {
                (hi, f_hi) = (mid, f);
                if side == 1 {
                    f_lo *= 0.5;
                }
                side = 1;
            }
            if hi - lo <= 1e-6 || f.abs() <= 1e-6 {
                break;
            }
        }
        Some(-sign * hi)
    }

    /// Peak Δp, m, holding the relative deceleration `b` from now.
    fn peak(&self, p: f64, v: f64, a: f64, b: f64) -> f64 {
        BrakingResponse {
            delay_s: self.delay_s,
            lag_s: self.lag_s,
            braking_mps2: a + b,
            head_start_mps2: -a,
        }
        .peak_lead_m(p, v)
    }

    /// A cheap upper bound of [`Self::peak`]: the relative acceleration never exceeds
    /// `a⁺ = max(a, 0)`, and from `T* = d + τ·(2(a⁺ + b)/b − 1)` on (`ln y ≤ y − 1` applied to
    /// `d + τ·ln(2(a⁺ + b)/b)`) it is below `−b/2`, so the peak is at most
    /// `p + V·T* + V²/b` with `V = v + a⁺T*`.
    fn peak_bound(&self, p: f64, v: f64, a: f64, b: f64) -> f64 {
        let ap = a.max(0.0);
        let t = self.delay_s + self.lag_s * (2.0 * (ap + b) / b - 1.0);
        let vmax = v + ap * t;
        p + vmax * t + vmax * vmax / b
    }
}
