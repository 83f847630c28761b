//! The lead–lag acceleration compensation (paper §2.2, equation 7).

use serde::{Deserialize, Serialize};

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
}

impl Default for CompensationSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            threshold_m: 0.5,
            t_omega_s: 3.0,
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
