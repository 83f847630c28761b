//! Discrete-time algebraic Riccati equation, discretisation and LQR gains.
//!
//! [`solve_dare`] solves `X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q` by the structure-preserving
//! doubling algorithm (SDA; Chu, Fan, Lin & Wang 2004, *Linear Algebra Appl.* 396): with
//! `A₀ = A`, `G₀ = B R⁻¹ Bᵀ`, `H₀ = Q`,
//!
//! ```text
//! W  = I + G_k H_k
//! A_{k+1} = A_k W⁻¹ A_k
//! G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ
//! H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k      → X
//! ```
//!
//! It converges quadratically (about 10–15 doublings for vehicle error models; each doubling
//! covers twice as many steps of the fixed-point iteration Apollo uses, which needs hundreds)
//! and needs no invertible `A`. The result is checked: symmetric part taken, relative residual
//! `‖R(X)‖_F / ‖X‖_F` below [`DareOptions::residual_tol`] and a stable closed loop
//! (spectral radius of `A − BK` below 1), or a typed [`DareError`].

use nalgebra::{SMatrix, SVector};
use thiserror::Error;

/// Why no LQR gain could be computed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum DareError {
    /// A matrix to be inverted was singular (the pair is not stabilisable/detectable, or `R`
    /// is not positive definite).
    #[error("DARE: singular matrix in {0} (not stabilisable or R not positive definite)")]
    Singular(&'static str),
    /// The doubling did not converge in the iteration budget.
    #[error("DARE: no convergence after {iterations} doublings (last relative change {change:e})")]
    NoConvergence {
        /// Doublings performed.
        iterations: usize,
        /// Last relative change of X.
        change: f64,
    },
    /// Non-finite numbers appeared (inputs not finite, or divergence).
    #[error("DARE: non-finite values")]
    NonFinite,
    /// The solution's residual is too large.
    #[error("DARE: relative residual {0:e} above tolerance")]
    Residual(f64),
    /// The closed loop `A − BK` is not stable (the pair is not stabilisable).
    #[error("DARE: closed loop not stable (spectral radius {0})")]
    NotStabilisable(f64),
}

/// Options of [`solve_dare`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DareOptions {
    /// Stop when ‖H_{k+1} − H_k‖_F ≤ tol·‖H_{k+1}‖_F.
    pub tol: f64,
    /// Maximum number of doublings.
    pub max_iterations: usize,
    /// Largest accepted relative residual.
    pub residual_tol: f64,
}

impl Default for DareOptions {
    fn default() -> Self {
        Self {
            tol: 1e-13,
            max_iterations: 40,
            residual_tol: 1e-9,
        }
    }
}

/// A solved DARE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DareSolution<const N: usize> {
    /// The stabilising solution X (symmetric).
    pub x: SMatrix<f64, N, N>,
    /// Doublings used.
    pub iterations: usize,
    /// Relative residual ‖R(X)‖_F / max(‖X‖_F, 1).
    pub residual: f64,
}

/// Solves the DARE for `(A, B, Q, R)` by structure-preserving doubling (see the module docs).
///
/// ```
/// use nalgebra::{Matrix1, Matrix2, Matrix2x1};
/// use sttrack::control::dare::{solve_dare, DareOptions};
/// // double integrator, h = 0.1
/// let a = Matrix2::new(1.0, 0.1, 0.0, 1.0);
/// let b = Matrix2x1::new(0.005, 0.1);
/// let s = solve_dare(&a, &b, &Matrix2::identity(), &Matrix1::new(1.0), &DareOptions::default()).unwrap();
/// assert!(s.residual < 1e-12 && s.iterations < 20);
/// ```
pub fn solve_dare<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
    opts: &DareOptions,
) -> Result<DareSolution<N>, DareError> {
    if !(a.iter().chain(b.iter()).chain(q.iter()).chain(r.iter())).all(|v| v.is_finite()) {
        return Err(DareError::NonFinite);
    }
    let r_inv = r.try_inverse().ok_or(DareError::Singular("R"))?;
    let eye = SMatrix::<f64, N, N>::identity();
    let mut ak = *a;
    let mut gk = b * r_inv * b.transpose();
    let mut hk = 0.5 * (q + q.transpose());
    let mut change = f64::INFINITY;
    let mut iterations = 0;
    while iterations < opts.max_iterations {
        iterations += 1;
        let w = eye + gk * hk;
        let w_inv = w.try_inverse().ok_or(DareError::Singular("I + G H"))?;
        let aw = ak * w_inv;
        let g_next = gk + aw * gk * ak.transpose();
        let h_next = hk + ak.transpose() * hk * w_inv * ak;
        let a_next = aw * ak;
        let h_next = 0.5 * (h_next + h_next.transpose());
        let g_next = 0.5 * (g_next + g_next.transpose());
        change = (h_next - hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(DareError::NonFinite);
        }
        if change <= opts.tol {
            break;
        }
    }
    if change > opts.tol.max(1e-10) {
        return Err(DareError::NoConvergence { iterations, change });
    }
    let residual = dare_residual(a, b, q, r, &hk)?;
    if residual > opts.residual_tol {
        return Err(DareError::Residual(residual));
    }
    Ok(DareSolution {
        x: hk,
        iterations,
        residual,
    })
}

/// Relative residual ‖AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q‖_F / max(‖X‖_F, 1).
pub fn dare_residual<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
    x: &SMatrix<f64, N, N>,
) -> Result<f64, DareError> {
    let s = (r + b.transpose() * x * b)
        .try_inverse()
        .ok_or(DareError::Singular("R + BᵀXB"))?;
    let xa = x * a;
    let btxa = b.transpose() * xa;
    let res = a.transpose() * xa - x - btxa.transpose() * s * btxa + q;
    Ok(res.norm() / x.norm().max(1.0))
}

/// The LQR gain `K = (R + BᵀXB)⁻¹ BᵀXA` (control `u = −K x`).
pub fn lqr_gain<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    r: &SMatrix<f64, M, M>,
    x: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, M, N>, DareError> {
    let s = (r + b.transpose() * x * b)
        .try_inverse()
        .ok_or(DareError::Singular("R + BᵀXB"))?;
    Ok(s * b.transpose() * x * a)
}

/// Spectral radius of `F`, from Gelfand's formula ‖F^(2^k)‖^(1/2^k) by repeated squaring with
/// renormalisation (k = 24; the non-normality factor κ^(1/2^k) is then below 1 + 1e-6 for any
/// condition number κ < 1e7).
pub fn spectral_radius<const N: usize>(f: &SMatrix<f64, N, N>) -> f64 {
    let mut m = *f;
    let mut log_scale = 0.0_f64;
    let mut k = 1.0_f64;
    for _ in 0..24 {
        let n = m.norm();
        if n == 0.0 || !n.is_finite() {
            return if n == 0.0 { 0.0 } else { f64::INFINITY };
        }
        m /= n;
        log_scale += n.ln() / k;
        m = m * m;
        k *= 2.0;
    }
    (log_scale + m.norm().ln() / k).exp()
}

/// A discretised linear model `x_{k+1} = Φ x_k + Γ u_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discrete<const N: usize, const M: usize> {
    /// State transition Φ.
    pub phi: SMatrix<f64, N, N>,
    /// Input matrix Γ.
    pub gamma: SMatrix<f64, N, M>,
}

/// Exact zero-order-hold discretisation: `Φ = e^{Ah}`, `Γ = ∫₀ʰ e^{Aτ} dτ B`, by Taylor series
/// on `h/2^s` (‖A h/2^s‖ ≤ 1/4, 12 terms, error < 1e-16) and `s` doublings
/// `Γ(2h) = (I + Φ(h)) Γ(h)`, `Φ(2h) = Φ(h)²`.
pub fn zoh<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    h: f64,
) -> Discrete<N, M> {
    let norm = (a * h).norm();
    let mut s = 0_i32;
    while norm / f64::from(1 << s.min(30)) > 0.25 && s < 30 {
        s += 1;
    }
    let hs = h / f64::from(1 << s);
    let ah = a * hs;
    let eye = SMatrix::<f64, N, N>::identity();
    // Φ = Σ (Ah)^k/k!, Ψ = Σ (Ah)^k/(k+1)!  (so Γ = Ψ B h)
    let mut term = eye;
    let mut phi = eye;
    let mut psi = eye;
    for k in 1..=12 {
        term = term * ah / f64::from(k);
        phi += term;
        psi += term / f64::from(k + 1);
    }
    let mut gamma = psi * b * hs;
    for _ in 0..s {
        gamma = (eye + phi) * gamma;
        phi = phi * phi;
    }
    Discrete { phi, gamma }
}

/// Bilinear (Tustin) discretisation applied consistently to both matrices:
/// `Φ = (I − Ah/2)⁻¹ (I + Ah/2)`, `Γ = (I − Ah/2)⁻¹ B h`.
pub fn bilinear<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    h: f64,
) -> Option<Discrete<N, M>> {
    let eye = SMatrix::<f64, N, N>::identity();
    let inv = (eye - a * (0.5 * h)).try_inverse()?;
    Some(Discrete {
        phi: inv * (eye + a * (0.5 * h)),
        gamma: inv * b * h,
    })
}

/// A complete discrete LQR design: discretised model, weights, Riccati solution and gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrDesign<const N: usize> {
    /// Discrete model.
    pub model: Discrete<N, 1>,
    /// State weight.
    pub q: SMatrix<f64, N, N>,
    /// Input weight.
    pub r: f64,
    /// Riccati solution.
    pub dare: DareSolution<N>,
    /// Gain row `K` (`u = −K x`).
    pub k: SVector<f64, N>,
    /// Spectral radius of the closed loop `Φ − ΓK`.
    pub closed_loop_radius: f64,
}

/// Designs the single-input LQR for a discrete model, checking closed-loop stability.
pub fn design<const N: usize>(
    model: Discrete<N, 1>,
    q: SMatrix<f64, N, N>,
    r: f64,
    opts: &DareOptions,
) -> Result<LqrDesign<N>, DareError> {
    let rm = SMatrix::<f64, 1, 1>::new(r);
    let dare = solve_dare(&model.phi, &model.gamma, &q, &rm, opts)?;
    let k = lqr_gain(&model.phi, &model.gamma, &rm, &dare.x)?;
    let cl = model.phi - model.gamma * k;
    let rho = spectral_radius(&cl);
    if rho.is_nan() || rho >= 1.0 {
        return Err(DareError::NotStabilisable(rho));
    }
    Ok(LqrDesign {
        model,
        q,
        r,
        dare,
        k: k.transpose(),
        closed_loop_radius: rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Matrix2, Matrix2x1};

    #[test]
    fn scalar_dare_closed_form() {
        // x = a²x − a²b²x²/(r + b²x) + q ; a = 1.2, b = 1, q = r = 1
        let (a, b, q, r) = (1.2_f64, 1.0, 1.0, 1.0);
        let s = solve_dare(
            &Matrix1::new(a),
            &Matrix1::new(b),
            &Matrix1::new(q),
            &Matrix1::new(r),
            &DareOptions::default(),
        )
        .unwrap();
        // b²x² − (a²−1)·r·x... closed form of x² − (a² − 1 + q)x − q = 0 for b = r = 1
        let c = a * a - 1.0 + q;
        let x = 0.5 * (c + (c * c + 4.0 * q).sqrt());
        assert!((s.x[0] - x).abs() < 1e-12, "{} {x}", s.x[0]);
    }

    #[test]
    fn unstabilisable_pair_is_a_typed_error() {
        // unstable mode 2.0 not reachable from the input
        let a = Matrix2::new(2.0, 0.0, 0.0, 0.5);
        let b = Matrix2x1::new(0.0, 1.0);
        let e = design(
            Discrete { phi: a, gamma: b },
            Matrix2::identity(),
            1.0,
            &DareOptions::default(),
        );
        assert!(e.is_err(), "{e:?}");
    }

    #[test]
    fn zoh_matches_closed_form_double_integrator() {
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let b = Matrix2x1::new(0.0, 1.0);
        let d = zoh(&a, &b, 0.3);
        assert!((d.phi - Matrix2::new(1.0, 0.3, 0.0, 1.0)).norm() < 1e-15);
        assert!((d.gamma - Matrix2x1::new(0.045, 0.3)).norm() < 1e-15);
        // first-order lag: Φ = e^{-h/τ}, Γ = 1 − e^{-h/τ}
        let d = zoh(&Matrix1::new(-5.0), &Matrix1::new(5.0), 0.7);
        assert!((d.phi[0] - (-3.5_f64).exp()).abs() < 1e-14);
        assert!((d.gamma[0] - (1.0 - (-3.5_f64).exp())).abs() < 1e-14);
    }

    #[test]
    fn spectral_radius_estimate() {
        let f = Matrix2::new(0.9, 5.0, 0.0, 0.5);
        assert!((spectral_radius(&f) - 0.9).abs() < 0.05);
        assert!(spectral_radius(&Matrix2::new(1.01, 0.0, 0.0, 0.2)) > 1.0);
    }
}
