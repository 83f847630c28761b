//! The MPC's prediction model: the LQR's dynamic single-track error model with the steering
//! lag ([`lqr::error_model_with_actuator`]) plus the road-curvature disturbance, and a
//! longitudinal model of station error, speed error and the acceleration lag; both
//! discretised by the exact zero-order hold the LQR uses ([`dare::zoh`]).
//!
//! Lateral state `x = [e, ė, e_ψ, ė_ψ, δ]`, input the steering command `u` (road wheel, rad),
//! disturbance the desired yaw rate `ψ̇_des = v κ` (Rajamani eq. 2.45):
//!
//! ```text
//! ẋ = A(v) x + B u + E(v) ψ̇_des,   E = [0, (C_r l_r − C_f l_f)/(m v) − v, 0, −(C_f l_f² + C_r l_r²)/(I v), 0]
//! ```
//!
//! Longitudinal state `x = [Δs, Δv, a]` (station error against the target's station at the
//! same instant, lead positive; speed error; the actuator's acceleration), input the
//! acceleration command, disturbance `w = a_target + resistance(v_target)`:
//!
//! ```text
//! Δṡ = Δv,   Δv̇ = a − w,   ȧ = (u − a)/τ_a
//! ```

use crate::control::dare;
use crate::control::lqr::{self, MODEL_MIN_SPEED_MPS};
use crate::vehicle::VehicleParams;
use nalgebra::{SMatrix, SVector};

/// Lateral state dimension.
pub const NX_LAT: usize = 5;
/// Longitudinal state dimension.
pub const NX_LON: usize = 3;

/// One discrete affine model step `x⁺ = Φ x + Γ u + Γ_d d` of `N` states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AffineStep<const N: usize> {
    /// State transition Φ (row-major).
    pub phi: [[f64; N]; N],
    /// Input column Γ.
    pub gamma: [f64; N],
    /// Disturbance column Γ_d.
    pub gamma_d: [f64; N],
}

impl<const N: usize> AffineStep<N> {
    /// ZOH discretisation of `ẋ = A x + B u + E d` over `h` seconds.
    pub fn zoh(a: &SMatrix<f64, N, N>, b: &SVector<f64, N>, e: &SVector<f64, N>, h: f64) -> Self {
        let mut be = SMatrix::<f64, N, 2>::zeros();
        be.set_column(0, b);
        be.set_column(1, e);
        let d = dare::zoh(a, &be, h);
        let mut s = Self {
            phi: [[0.0; N]; N],
            gamma: [0.0; N],
            gamma_d: [0.0; N],
        };
        for i in 0..N {
            s.gamma[i] = d.gamma[(i, 0)];
            s.gamma_d[i] = d.gamma[(i, 1)];
            for j in 0..N {
                s.phi[i][j] = d.phi[(i, j)];
            }
        }
        s
    }

    /// `Φ x + Γ u + Γ_d d`.
    pub fn apply(&self, x: &[f64; N], u: f64, d: f64) -> [f64; N] {
        let mut o = [0.0; N];
        for (i, oi) in o.iter_mut().enumerate() {
            let row = &self.phi[i];
            *oi = self.gamma[i] * u
                + self.gamma_d[i] * d
                + row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        }
        o
    }

    /// `w·self + (1 − w)·other`, entry by entry.
    fn blend(&self, other: &Self, w: f64) -> Self {
        let mix = |a: f64, b: f64| b + w * (a - b);
        let mut s = *other;
        for i in 0..N {
            s.gamma[i] = mix(self.gamma[i], other.gamma[i]);
            s.gamma_d[i] = mix(self.gamma_d[i], other.gamma_d[i]);
            for j in 0..N {
                s.phi[i][j] = mix(self.phi[i][j], other.phi[i][j]);
            }
        }
        s
    }
}

/// Curvature-disturbance column `E(v)` of the lateral model (per unit `ψ̇_des`, 1/s). Its
/// entries are the LQR model's yaw-rate couplings: `E₁ = A₁₃ − v`, `E₃ = A₃₃` (speed floored at
/// [`MODEL_MIN_SPEED_MPS`] as there).
pub fn curvature_column(p: &VehicleParams, v: f64) -> SVector<f64, NX_LAT> {
    let (a, _) = lqr::error_model(p, v);
    let v = v.max(MODEL_MIN_SPEED_MPS);
    SVector::<f64, NX_LAT>::from([0.0, a[(1, 3)] - v, 0.0, a[(3, 3)], 0.0])
}

/// The discrete lateral model tabulated over speed (every [`LatTable::STEP_MPS`] from
/// [`MODEL_MIN_SPEED_MPS`] to [`LatTable::MAX_MPS`]), linearly interpolated in between, for
/// one discretisation step.
#[derive(Debug, Clone, PartialEq)]
pub struct LatTable {
    points: Vec<AffineStep<NX_LAT>>,
}

impl LatTable {
    /// Table spacing, m/s.
    pub const STEP_MPS: f64 = 0.5;
    /// Highest tabulated speed, m/s.
    pub const MAX_MPS: f64 = 60.0;

    /// Discretises the model of `p` with step `h` s at every tabulated speed.
    pub fn build(p: &VehicleParams, h: f64) -> Self {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((Self::MAX_MPS - MODEL_MIN_SPEED_MPS) / Self::STEP_MPS).round() as usize;
        let points = (0..=n)
            .map(|i| {
                #[allow(clippy::cast_precision_loss)]
                let v = MODEL_MIN_SPEED_MPS + Self::STEP_MPS * i as f64;
                let (a, b) = lqr::error_model_with_actuator(p, v);
                AffineStep::zoh(&a, &b, &curvature_column(p, v), h)
            })
            .collect();
        Self { points }
    }

    /// The model at speed `v` (clamped to the table).
    pub fn at(&self, v: f64) -> AffineStep<NX_LAT> {
        let last = self.points.len().saturating_sub(1);
        #[allow(clippy::cast_precision_loss)]
        let u = ((v - MODEL_MIN_SPEED_MPS) / Self::STEP_MPS).clamp(0.0, last as f64);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = (u.floor() as usize).min(last.saturating_sub(1));
        match (self.points.get(i), self.points.get(i + 1)) {
            #[allow(clippy::cast_precision_loss)]
            (Some(a), Some(b)) => b.blend(a, u - i as f64),
            (Some(a), None) => *a,
            _ => AffineStep {
                phi: [[0.0; NX_LAT]; NX_LAT],
                gamma: [0.0; NX_LAT],
                gamma_d: [0.0; NX_LAT],
            },
        }
    }
}

/// The discrete longitudinal model (time-invariant) for step `h` s.
pub fn longitudinal(p: &VehicleParams, h: f64) -> AffineStep<NX_LON> {
    let tau = p.accel_tau_s;
    #[rustfmt::skip]
    let a = SMatrix::<f64, NX_LON, NX_LON>::new(
        0.0, 1.0, 0.0,
        0.0, 0.0, 1.0,
        0.0, 0.0, -1.0 / tau,
    );
    let b = SVector::<f64, NX_LON>::new(0.0, 0.0, 1.0 / tau);
    let e = SVector::<f64, NX_LON>::new(0.0, -1.0, 0.0);
    AffineStep::zoh(&a, &b, &e, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The curvature column is the disturbance of a steady turn: with `u = δ_ss` and
    /// `ψ̇_des = v κ`, the steady-turn equilibrium of `steady_turn` is a fixed point.
    #[test]
    fn steady_turn_is_a_fixed_point() {
        let p = VehicleParams::default();
        let (v, kappa) = (20.0, 1.0 / 300.0);
        let (dss, ess) = crate::control::steady_turn(&p, kappa, v);
        let m = LatTable::build(&p, 0.1).at(v);
        let x = [0.0, 0.0, ess, 0.0, dss];
        let y = m.apply(&x, dss, v * kappa);
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-9, "{x:?} → {y:?}");
        }
    }

    /// The longitudinal step matches the closed form of a lag driven by a constant command
    /// from rest: a(h) = u(1 − e^{−h/τ}), Δv(h) = u(h − τ(1 − e^{−h/τ})) − w h.
    #[test]
    fn longitudinal_matches_closed_form() {
        let p = VehicleParams::default();
        let (h, u, w) = (0.1, 2.0, 0.5);
        let y = longitudinal(&p, h).apply(&[0.0; 3], u, w);
        let tau = p.accel_tau_s;
        let e = (-h / tau).exp();
        assert!((y[2] - u * (1.0 - e)).abs() < 1e-12);
        assert!((y[1] - (u * (h - tau * (1.0 - e)) - w * h)).abs() < 1e-12);
        let ds = u * (h * h / 2.0 - tau * h + tau * tau * (1.0 - e)) - w * h * h / 2.0;
        assert!((y[0] - ds).abs() < 1e-12);
    }
}
