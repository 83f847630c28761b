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
    /// Factor on the lateral weight `q[0]` at standstill, blended linearly back to 1 at
    /// [`Self::low_speed_mps`]. Default 1 (off). One `q[0]` for every speed leaves the
    /// feedback soft where paths are tightest, in slow hairpins: on the 25 TUMFTM race tracks
    /// at 4 m/s² lateral, `paper`'s largest lateral error is 0.434 m (Shanghai's hairpin at
    /// 5.8 m/s, lincoln-mkz) with 1 and 0.259 m with 10 up to 20 m/s, no track worse;
    /// highway100 at 100 km/h changes by 10⁻¹⁰ m, but the paper's test-field runs at 10 km/h
    /// do too (curve_10: 15.3 mm → 4.8 mm lateral), so it is not on by default yet.
    pub low_speed_q_factor: f64,
    /// Speed up to which [`Self::low_speed_q_factor`] acts, m/s. Default 20.
    pub low_speed_mps: f64,
}

impl LqrSettings {
    /// The state weights the design at speed `v` (m/s) uses: `q` with `q[0]` scaled by
    /// [`Self::low_speed_q_factor`] below [`Self::low_speed_mps`].
    ///
    /// ```
    /// use sttrack::control::lqr::LqrSettings;
    /// let s = LqrSettings { low_speed_q_factor: 10.0, low_speed_mps: 10.0, ..LqrSettings::default() };
    /// assert_eq!(s.weights(0.0)[0], 10.0);
    /// assert_eq!(s.weights(5.0)[0], 5.5); // half-way: 1 + 9 · 0.5
    /// assert_eq!(s.weights(12.0)[0], 1.0);
    /// ```
    pub fn weights(&self, v: f64) -> [f64; 4] {
        let mut q = self.q;
        if self.low_speed_mps > 0.0 {
            let share = (1.0 - v / self.low_speed_mps).clamp(0.0, 1.0);
            q[0] *= 1.0 + (self.low_speed_q_factor - 1.0) * share;
        }
        q
    }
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
            low_speed_q_factor: 1.0,
            low_speed_mps: 20.0,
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
    let q = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::<f64, 4>::from(s.weights(v)));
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
    let w = s.weights(v);
    let q = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::<f64, 5>::new(
        w[0], w[1], w[2], w[3], s.q_steer,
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

/// A gain table over speed with linear interpolation: a design every [`Self::STEP_MPS`]
/// from [`MODEL_MIN_SPEED_MPS`] to [`Self::MAX_MPS`] (119 speeds), each designed either up
/// front ([`Self::build`]) or when a run first reaches it ([`Self::lazy`], what the controller
/// uses: a run at 100 km/h designs the 56 nodes up to its speed instead of all 119; each node
/// is the same design either way, so the runs are bit for bit the same).
#[derive(Debug, Clone, PartialEq)]
pub struct GainTable {
    /// One slot per speed: `None` until designed.
    nodes: Vec<Option<Result<GainPoint, DareError>>>,
    step: f64,
    model: VehicleParams,
    h: f64,
    settings: LqrSettings,
}

impl GainTable {
    /// Table spacing, m/s.
    pub const STEP_MPS: f64 = 0.5;
    /// Highest tabulated speed, m/s.
    pub const MAX_MPS: f64 = 60.0;

    /// Speed of node `i`, m/s.
    fn speed(i: usize) -> f64 {
        #[allow(clippy::cast_precision_loss)]
        let v = MODEL_MIN_SPEED_MPS + Self::STEP_MPS * i as f64;
        v
    }

    /// A table whose nodes are designed on first use, checked by designing the node nearest
    /// 20 m/s now (the error of that design if it fails).
    pub fn lazy(p: &VehicleParams, h: f64, s: &LqrSettings) -> Result<Self, DareError> {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((Self::MAX_MPS - MODEL_MIN_SPEED_MPS) / Self::STEP_MPS).round() as usize;
        let mut t = Self {
            nodes: vec![None; n + 1],
            step: Self::STEP_MPS,
            model: p.clone(),
            h,
            settings: *s,
        };
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let check = ((20.0 - MODEL_MIN_SPEED_MPS) / Self::STEP_MPS).round() as usize;
        t.node(check)?;
        Ok(t)
    }

    /// Designs the table for `[MODEL_MIN_SPEED, MAX]` every [`Self::STEP_MPS`] up front (the
    /// first failed design's error).
    pub fn build(p: &VehicleParams, h: f64, s: &LqrSettings) -> Result<Self, DareError> {
        let mut t = Self::lazy(p, h, s)?;
        for i in 0..t.nodes.len() {
            t.node(i)?;
        }
        Ok(t)
    }

    /// Node `i`, designed now if it was not yet.
    fn node(&mut self, i: usize) -> Result<GainPoint, DareError> {
        let Some(slot) = self.nodes.get_mut(i) else {
            return Err(DareError::NonFinite);
        };
        *slot.get_or_insert_with(|| gain_point(&self.model, Self::speed(i), self.h, &self.settings))
    }

    /// Gain and model at speed `v` (clamped to the table), interpolated between the two
    /// nodes around it; the error of either node's design if it failed.
    pub fn at(&mut self, v: f64) -> Result<GainPoint, DareError> {
        let n = self.nodes.len();
        let u = ((v - Self::speed(0)) / self.step).clamp(0.0, n.saturating_sub(1) as f64);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let i = (u.floor() as usize).min(n.saturating_sub(2));
        let (a, b) = (self.node(i)?, self.node(i + 1)?);
        #[allow(clippy::cast_precision_loss)]
        let w = u - i as f64;
        let mut g = a;
        g.v = v;
        for r in 0..5 {
            g.k[r] = a.k[r] + w * (b.k[r] - a.k[r]);
            g.gamma[r] = a.gamma[r] + w * (b.gamma[r] - a.gamma[r]);
            for c in 0..5 {
                g.phi[r][c] = a.phi[r][c] + w * (b.phi[r][c] - a.phi[r][c]);
            }
        }
        Ok(g)
    }

    /// How many nodes have been designed so far (119 after [`Self::build`]).
    pub fn designed(&self) -> usize {
        self.nodes.iter().filter(|n| n.is_some()).count()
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
        let mut t = GainTable::build(&p, 0.01, &s).unwrap();
        assert_eq!(t.designed(), 119);
        let exact = gain_point(&p, 20.0, 0.01, &s).unwrap();
        assert!((t.at(20.0).unwrap().k[0] - exact.k[0]).abs() < 1e-12);
        let mid = gain_point(&p, 20.25, 0.01, &s).unwrap();
        assert!((t.at(20.25).unwrap().k[0] - mid.k[0]).abs() < 1e-3 * mid.k[0].abs());
    }

    /// A lazy table designs only the nodes asked for (the check at 20 m/s, then the two
    /// around each speed) and interpolates bit for bit as the table designed up front.
    #[test]
    fn lazy_table_designs_on_first_use_the_same_gains() {
        let p = VehicleParams::default();
        let s = LqrSettings::default();
        let mut eager = GainTable::build(&p, 0.01, &s).unwrap();
        let mut lazy = GainTable::lazy(&p, 0.01, &s).unwrap();
        assert_eq!(lazy.designed(), 1);
        let a = lazy.at(27.3).unwrap();
        assert_eq!(lazy.designed(), 3, "20 m/s, 27.0 and 27.5 m/s");
        for v in [27.3, 0.0, 0.7, 13.26, 59.9, 75.0] {
            let (l, e) = (lazy.at(v).unwrap(), eager.at(v).unwrap());
            assert_eq!(l, e, "v = {v}");
        }
        assert_eq!(a, eager.at(27.3).unwrap());
        assert_eq!(
            lazy.designed(),
            3 + 2 + 2 + 2,
            "nodes 0, 1, 24, 25, 117, 118 added"
        );
    }
}
