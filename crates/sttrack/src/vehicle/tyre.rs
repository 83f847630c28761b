//! Axle tyre forces: linear, or the Fiala brush model that saturates at the friction limit,
//! with the axle loads shifted by the longitudinal acceleration and the lateral grip left by the
//! longitudinal force (friction ellipse).

use serde::{Deserialize, Serialize};

/// How the plant's axles turn slip into lateral force.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum TyreModel {
    /// `F_y = C·α`: never saturates (the default; the controller's own assumption).
    #[default]
    Linear,
    /// Fiala's brush model with a parabolic contact pressure: `C·α` at small slip, bending over
    /// to the friction limit `μ·F_z`, which it holds beyond the sliding slip
    /// `atan(3·μ·F_z/C)`. The longitudinal force takes its share of the grip first (friction
    /// ellipse), and the car's acceleration and braking are capped at `μ·g`.
    Fiala,
}

/// Lateral force of one axle under Fiala's brush model, N.
///
/// `c_n_per_rad` is the axle's cornering stiffness, `peak_n` its friction limit `μ·F_z` (N, ≥ 0)
/// and `alpha_rad` the slip angle (positive slip, positive force). Below the sliding slip
/// `α_sl = atan(3·peak/C)` the force is `C·t − C²/(3·peak)·|t|·t + C³/(27·peak²)·t³` with
/// `t = tan α`; at and beyond it, `peak·sign(α)`. A zero peak (a lifted axle) gives no force.
///
/// ```
/// use sttrack::vehicle::fiala_force;
/// let (c, peak) = (100_000.0, 6_000.0);
/// // small slip: the linear tyre (to C·α/(3·peak) = 0.06 % at 0.1 mrad)
/// assert!((fiala_force(c, peak, 1e-4) / (c * 1e-4) - 1.0).abs() < 1e-3);
/// // beyond the sliding slip atan(3·6000/100000) = 0.178 rad: the friction limit
/// assert_eq!(fiala_force(c, peak, 0.3), peak);
/// assert_eq!(fiala_force(c, peak, -0.3), -peak);
/// ```
pub fn fiala_force(c_n_per_rad: f64, peak_n: f64, alpha_rad: f64) -> f64 {
    if peak_n <= 0.0 {
        return 0.0;
    }
    let t = alpha_rad.tan();
    let t_sl = 3.0 * peak_n / c_n_per_rad;
    if t.abs() >= t_sl || alpha_rad.abs() >= std::f64::consts::FRAC_PI_2 {
        return peak_n.copysign(alpha_rad);
    }
    let c = c_n_per_rad;
    c * t - c * c / (3.0 * peak_n) * t.abs() * t + c * c * c / (27.0 * peak_n * peak_n) * t * t * t
}

/// Normal loads of the front and rear axle, N, with the longitudinal load transfer of a body of
/// mass `m_kg` whose centre of gravity is `h_m` above the road, accelerating at `ax_mps2`:
/// `F_zf = m·(g·l_r − a_x·h)/L`, `F_zr = m·(g·l_f + a_x·h)/L`, neither below 0 (a wheel that
/// lifts carries nothing).
///
/// ```
/// use sttrack::vehicle::{axle_loads, G};
/// let (f, r) = axle_loads(1000.0, 1.0, 1.5, 0.5, 2.0);
/// assert!((f - 1000.0 * (G * 1.5 - 1.0) / 2.5).abs() < 1e-9);
/// assert!((f + r - 1000.0 * G).abs() < 1e-9);
/// ```
pub fn axle_loads(m_kg: f64, lf_m: f64, lr_m: f64, h_m: f64, ax_mps2: f64) -> (f64, f64) {
    let l = lf_m + lr_m;
    let g = super::G;
    (
        (m_kg * (g * lr_m - ax_mps2 * h_m) / l).max(0.0),
        (m_kg * (g * lf_m + ax_mps2 * h_m) / l).max(0.0),
    )
}

/// The friction coefficient left for lateral force when the tyres also carry the longitudinal
/// acceleration `ax_mps2` (shared in proportion to the axle loads, so each axle uses `a_x/g` of
/// its load): `√(μ² − (a_x/g)²)`, 0 when the longitudinal demand takes all the grip.
///
/// ```
/// use sttrack::vehicle::{lateral_mu, G};
/// assert!((lateral_mu(1.0, 0.6 * G) - 0.8).abs() < 1e-12);
/// assert_eq!(lateral_mu(0.5, G), 0.0);
/// ```
pub fn lateral_mu(mu: f64, ax_mps2: f64) -> f64 {
    let used = ax_mps2 / super::G;
    (mu * mu - used * used).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The brush model integrated numerically, independently of the closed form: bristles
    /// along a contact patch of half-length `a` with parabolic pressure
    /// `q(x) = 3·F_z/(4a)·(1 − (x/a)²)` deflect by `(a − x)·tan α` from the leading edge
    /// (`x = a`) with stiffness `k` per metre (so `C = 2·k·a²`), and each carries at most
    /// `μ·q(x)`.
    fn brush_integral(c: f64, peak: f64, alpha: f64) -> f64 {
        let a = 0.1;
        let k = c / (2.0 * a * a);
        let n = 200_000;
        let dx = 2.0 * a / f64::from(n);
        (0..n)
            .map(|i| {
                let x = a - (f64::from(i) + 0.5) * dx;
                let q = 3.0 * peak / (4.0 * a) * (1.0 - (x / a).powi(2));
                (k * (a - x) * alpha.tan()).abs().min(q) * dx
            })
            .sum::<f64>()
            .copysign(alpha)
    }

    #[test]
    fn fiala_is_the_integrated_brush_model() {
        let (c, peak): (f64, f64) = (120_000.0, 7_500.0);
        let alpha_sl = (3.0 * peak / c).atan();
        for frac in [0.01, 0.1, 0.3, 0.5, 0.8, 0.99, 1.0, 1.5] {
            for sign in [1.0, -1.0] {
                let alpha = sign * frac * alpha_sl;
                let closed = fiala_force(c, peak, alpha);
                let numeric = brush_integral(c, peak, alpha);
                assert!(
                    (closed - numeric).abs() < 1e-6 * peak,
                    "α = {alpha}: {closed} vs {numeric}"
                );
            }
        }
        assert_eq!(fiala_force(c, 0.0, 0.1), 0.0);
    }

    #[test]
    fn load_transfer_by_hand() {
        // 1500 kg, l_f 1.2, l_r 1.5, h 0.55, braking at 6 m/s²: front m(g·1.5 + 6·0.55)/2.7
        let (f, r) = axle_loads(1500.0, 1.2, 1.5, 0.55, -6.0);
        assert!((f - 1500.0 * (9.806_65 * 1.5 + 3.3) / 2.7).abs() < 1e-9);
        assert!((r - 1500.0 * (9.806_65 * 1.2 - 3.3) / 2.7).abs() < 1e-9);
        // a wheelie: the front carries nothing
        assert_eq!(axle_loads(1500.0, 1.2, 1.5, 0.55, 40.0).0, 0.0);
    }
}
