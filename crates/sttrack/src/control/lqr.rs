//! LQR lateral control on the error model of the dynamic bicycle.
//!
//! State `x = [e, ė, e_ψ, ė_ψ]` (lateral error of the centre of gravity, left positive; its
//! rate; heading error ψ − ψ_path; its rate), input the road-wheel angle δ (Rajamani,
//! *Vehicle Dynamics and Control*, §2.5 and §3.2, with per-axle cornering stiffnesses):
//!
//! ```text
//!      ⎡0        1                0            0               ⎤      ⎡0       ⎤
//! A =  ⎢0  −(C_f+C_r)/(m v)   (C_f+C_r)/m   (C_r l_r−C_f l_f)/(m v)⎥  B = ⎢C_f/m   ⎥
//!      ⎢0        0                0            1               ⎥      ⎢0       ⎥
//!      ⎣0 (C_r l_r−C_f l_f)/(I v) (C_f l_f−C_r l_r)/I −(C_f l_f²+C_r l_r²)/(I v)⎦ ⎣C_f l_f/I⎦
//! ```
//!
//! With [`LqrSettings::actuator_state`] the steering lag of the plant is appended as a fifth
//! state `δ` (`δ̇ = (u − δ)/τ`, input `u` the command), so the design model matches the plant
//! the controller drives. The pure steering delay is handled by predicting the error state
//! over the delay with the same discrete model and the commands already sent
//! ([`LqrSettings::delay_compensation`]). Both rules are discretised consistently (exact
//! zero-order hold by default, or bilinear for both matrices).

use super::dare::{self, DareError, DareOptions, Discrete, LqrDesign};
use crate::vehicle::VehicleParams;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Discretisation rule (applied to both A and B).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Discretisation {
    /// Exact zero-order hold (matrix exponential).
    #[default]
    Zoh,
    /// Bilinear (Tustin) for both matrices.
    Bilinear,
}

/// How the gain follows the speed.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Scheduling {
    /// Gains precomputed every 0.5 m/s up to 60 m/s, linearly interpolated.
    #[default]
    Table,
    /// A fresh discretisation and Riccati solve at every step.
    PerStep,
}

/// LQR lateral controller settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct LqrSettings {
    /// Diagonal state weights for `[e, ė, e_ψ, ė_ψ]`. Raise `q[0]` for tighter lateral
    /// tracking, `q[2]` for tighter heading; keep rates small.
    pub q: [f64; 4],
    /// Weight on the steering-lag state when [`Self::actuator_state`] is on.
    pub q_steer: f64,
    /// Input weight. Larger = gentler steering.
    pub r: f64,
    /// Append the plant's steering lag as a fifth model state.
    pub actuator_state: bool,
    /// Predict the error state over the steering delay before applying the gain.
    pub delay_compensation: bool,
    /// Curvature feedforward taken this many seconds ahead of the matched point, s
    /// (compensates for actuator lag when entering curves; 0 = at the matched point).
    pub lookahead_time_s: f64,
    /// Take the steady-turn steering and curvature feedforward at the point reached after the
    /// model's steering delay (`v·steer_delay_s` further along the path, added to
    /// [`Self::lookahead_time_s`]); off: at the matched point (the behaviour before).
    pub feedforward_at_delay: bool,
    /// Discretisation rule.
    pub discretisation: Discretisation,
    /// Gain scheduling mode.
    pub scheduling: Scheduling,
    /// Cut-off of a first-order low-pass on the steering command, Hz (0 = off).
    pub lowpass_hz: f64,
}

impl Default for LqrSettings {
    fn default() -> Self {
        Self {
            q: [1.0, 0.0, 1.0, 0.0],
            q_steer: 0.0,
            r: 10.0,
            actuator_state: true,
            delay_compensation: true,
            lookahead_time_s: 0.0,
            feedforward_at_delay: true,
            discretisation: Discretisation::Zoh,
            scheduling: Scheduling::Table,
            lowpass_hz: 0.0,
        }
    }
}

/// Lowest speed used in the error model (it divides by v), m/s.
pub const MODEL_MIN_SPEED_MPS: f64 = 1.0;

/// Continuous 4-state error model `(A, B)` at speed `v` (floored at
/// [`MODEL_MIN_SPEED_MPS`]).
pub fn error_model(p: &VehicleParams, v: f64) -> (SMatrix<f64, 4, 4>, SVector<f64, 4>) {
    let v = v.max(MODEL_MIN_SPEED_MPS);
    let (m, iz, lf, lr, cf, cr) = (
        p.mass_kg,
        p.yaw_inertia_kgm2,
        p.lf_m,
        p.lr_m,
        p.cf_n_per_rad,
        p.cr_n_per_rad,
    );
    #[rustfmt::skip]
    let a = SMatrix::<f64, 4, 4>::new(
        0.0, 1.0, 0.0, 0.0,
        0.0, -(cf + cr) / (m * v), (cf + cr) / m, (cr * lr - cf * lf) / (m * v),
        0.0, 0.0, 0.0, 1.0,
        0.0, (cr * lr - cf * lf) / (iz * v), (cf * lf - cr * lr) / iz, -(cf * lf * lf + cr * lr * lr) / (iz * v),
    );
    let b = SVector::<f64, 4>::new(0.0, cf / m, 0.0, cf * lf / iz);
    (a, b)
}

/// The 5-state model with the steering lag `δ̇ = (u − δ)/τ` appended.
pub fn error_model_with_actuator(
    p: &VehicleParams,
    v: f64,
) -> (SMatrix<f64, 5, 5>, SVector<f64, 5>) {
    let (a4, b4) = error_model(p, v);
    let mut a = SMatrix::<f64, 5, 5>::zeros();
    a.fixed_view_mut::<4, 4>(0, 0).copy_from(&a4);
    a.fixed_view_mut::<4, 1>(0, 4).copy_from(&b4);
    a[(4, 4)] = -1.0 / p.steer_tau_s;
    let mut b = SVector::<f64, 5>::zeros();
    b[4] = 1.0 / p.steer_tau_s;
    (a, b)
}

fn discretise<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    h: f64,
    rule: Discretisation,
) -> Result<Discrete<N, 1>, DareError> {
    match rule {
        Discretisation::Zoh => Ok(dare::zoh(a, b, h)),
        Discretisation::Bilinear => dare::bilinear(a, b, h).ok_or(DareError::Singular("I − Ah/2")),
    }
}

/// Designs the 4-state LQR at speed `v` for control period `h`.
///
/// ```
/// use sttrack::control::lqr::{design4, LqrSettings};
/// let d = design4(&sttrack::vehicle::VehicleParams::default(), 27.78, 0.01, &LqrSettings::default()).unwrap();
/// assert!(d.dare.residual < 1e-9 && d.closed_loop_radius < 1.0);
/// assert!(d.k[0] > 0.0); // left of the path → steer right
/// ```
pub fn design4(
    p: &VehicleParams,
    v: f64,
    h: f64,
    s: &LqrSettings,
) -> Result<LqrDesign<4>, DareError> {
    let (a, b) = error_model(p, v);
    let q = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::from(s.q));
    dare::design(
        discretise(&a, &b, h, s.discretisation)?,
        q,
        s.r,
        &DareOptions::default(),
    )
}

/// Designs the 5-state (actuator-augmented) LQR at speed `v` for control period `h`.
pub fn design5(
    p: &VehicleParams,
    v: f64,
    h: f64,
    s: &LqrSettings,
) -> Result<LqrDesign<5>, DareError> {
    let (a, b) = error_model_with_actuator(p, v);
    let q = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::<f64, 5>::new(
        s.q[0], s.q[1], s.q[2], s.q[3], s.q_steer,
    ));
    dare::design(
        discretise(&a, &b, h, s.discretisation)?,
        q,
        s.r,
        &DareOptions::default(),
    )
}

/// Gain and discrete model at one speed, padded to 5 states (the 5th entry is 0 for the
/// 4-state model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainPoint {
    /// Speed, m/s.
    pub v: f64,
    /// Gain row.
    pub k: [f64; 5],
    /// Discrete Φ (padded).
    pub phi: [[f64; 5]; 5],
    /// Discrete Γ (padded).
    pub gamma: [f64; 5],
}

fn pad<const N: usize>(v: f64, d: &LqrDesign<N>) -> GainPoint {
    let mut g = GainPoint {
        v,
        k: [0.0; 5],
        phi: [[0.0; 5]; 5],
        gamma: [0.0; 5],
    };
    for i in 0..N.min(5) {
        g.k[i] = d.k[i];
        g.gamma[i] = d.model.gamma[i];
        for j in 0..N.min(5) {
            g.phi[i][j] = d.model.phi[(i, j)];
        }
    }
    g
}

/// Designs the LQR configured by `s` at one speed and returns it padded.
pub fn gain_point(
    p: &VehicleParams,
    v: f64,
    h: f64,
    s: &LqrSettings,
) -> Result<GainPoint, DareError> {
    if s.actuator_state {
        design5(p, v, h, s).map(|d| pad(v, &d))
    } else {
        design4(p, v, h, s).map(|d| pad(v, &d))
    }
}

/// A precomputed gain table over speed with linear interpolation.
#[derive(Debug, Clone, PartialEq)]
pub struct GainTable {
    points: Vec<GainPoint>,
    step: f64,
}

impl GainTable {
    /// Table spacing, m/s.
    pub const STEP_MPS: f64 = 0.5;
    /// Highest tabulated speed, m/s.
    pub const MAX_MPS: f64 = 60.0;

    /// Builds the table for `[MODEL_MIN_SPEED, MAX]` every [`Self::STEP_MPS`].
    pub fn build(p: &VehicleParams, h: f64, s: &LqrSettings) -> Result<Self, DareError> {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((Self::MAX_MPS - MODEL_MIN_SPEED_MPS) / Self::STEP_MPS).round() as usize;
        let points = (0..=n)
            .map(|i| {
                #[allow(clippy::cast_precision_loss)]
                let v = MODEL_MIN_SPEED_MPS + Self::STEP_MPS * i as f64;
                gain_point(p, v, h, s)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            points,
            step: Self::STEP_MPS,
        })
    }

    /// Interpolated gain and model at speed `v` (clamped to the table).
    pub fn at(&self, v: f64) -> GainPoint {
        let n = self.points.len();
        let Some(first) = self.points.first() else {
            return GainPoint {
                v,
                k: [0.0; 5],
                phi: [[0.0; 5]; 5],
                gamma: [0.0; 5],
            };
        };
        let u = ((v - first.v) / self.step).clamp(0.0, (n - 1) as f64);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = (u.floor() as usize).min(n.saturating_sub(2));
        let (Some(a), Some(b)) = (self.points.get(i), self.points.get(i + 1)) else {
            return *first;
        };
        #[allow(clippy::cast_precision_loss)]
        let w = u - i as f64;
        let mut g = *a;
        g.v = v;
        for r in 0..5 {
            g.k[r] = a.k[r] + w * (b.k[r] - a.k[r]);
            g.gamma[r] = a.gamma[r] + w * (b.gamma[r] - a.gamma[r]);
            for c in 0..5 {
                g.phi[r][c] = a.phi[r][c] + w * (b.phi[r][c] - a.phi[r][c]);
            }
        }
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_and_bilinear_agree_for_small_steps() {
        let p = VehicleParams::default();
        let (a, b) = error_model(&p, 20.0);
        let z = dare::zoh(&a, &b, 0.001);
        let t = dare::bilinear(&a, &b, 0.001).unwrap();
        assert!((z.phi - t.phi).norm() < 1e-6);
        assert!((z.gamma - t.gamma).norm() < 1e-6);
    }

    #[test]
    fn designs_converge_over_speed_and_period() {
        let p = VehicleParams::default();
        for &h in &[0.01, 0.02, 0.05, 0.1] {
            for &v in &[1.0, 5.0, 10.0, 20.0, 30.0, 45.0] {
                // the gains themselves (4- and 5-state, every preset) are checked against
                // scipy in tests/lqr_reference.rs; here: the doubling converges quickly
                let d = design4(&p, v, h, &LqrSettings::default()).unwrap();
                assert!(d.dare.residual < 1e-9, "{}", d.dare.residual);
                assert!(d.dare.iterations <= 20, "{}", d.dare.iterations);
                let d5 = design5(&p, v, h, &LqrSettings::default()).unwrap();
                assert!(d5.dare.residual < 1e-9, "{}", d5.dare.residual);
                assert!(d5.dare.iterations <= 20, "{}", d5.dare.iterations);
            }
        }
    }

    #[test]
    fn table_interpolates_between_designs() {
        let p = VehicleParams::default();
        let s = LqrSettings::default();
        let t = GainTable::build(&p, 0.01, &s).unwrap();
        let exact = gain_point(&p, 20.0, 0.01, &s).unwrap();
        assert!((t.at(20.0).k[0] - exact.k[0]).abs() < 1e-12);
        let mid = gain_point(&p, 20.25, 0.01, &s).unwrap();
        assert!((t.at(20.25).k[0] - mid.k[0]).abs() < 1e-3 * mid.k[0].abs());
    }
}
