//! Condensed QP of one single-input block of the horizon: the states are eliminated through
//! the prediction `x_k = z_k + Σ_{j<k} G_{k,j} u_j` (free response `z`, impulse responses `G`),
//! leaving the `N` inputs as the only variables.
//!
//! Cost (`k` = 1…N for states, 0…N−1 for inputs, `u_{−1}` the last command sent):
//!
//! ```text
//! Σ_k (x_k − r_k)ᵀ diag(w_k) (x_k − r_k) + Σ_k ρ (u_k − ū_k)² + σ (u_k − u_{k−1})²
//! ```
//!
//! with `w_k = q` for `k < N` and `q_N` at the end, written as `uᵀHu + 2gᵀu + const`.
//! Constraints are rows `a·u ≤ b` whose non-zeros lie in one contiguous column range fixed by
//! the configuration (so the sparsity pattern never changes between steps).

/// One constraint row `Σ_j coef[j − lo] u_j ≤ b` over the columns `lo..lo + coef.len()`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// First column.
    pub lo: usize,
    /// Coefficients of columns `lo..lo + coef.len()`.
    pub coef: Vec<f64>,
    /// Right-hand side.
    pub b: f64,
}

/// A bound on the rate of one actuator state `i` (a first-order lag of time constant `tau`
/// driven by the input): `|(u_k − x_k[i])/τ| ≤ max_rate` at the start of every interval,
/// where the rate of the lag is largest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateBound {
    /// Index of the actuator state.
    pub state: usize,
    /// Its time constant, s.
    pub tau: f64,
    /// Largest rate, state units per second.
    pub max_rate: f64,
}

/// The data of one block over a horizon of `N` steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// State dimension.
    pub nx: usize,
    /// Initial state (`nx`).
    pub x0: Vec<f64>,
    /// Φ_k, row-major, `N·nx·nx`.
    pub phi: Vec<f64>,
    /// Γ_k, `N·nx`.
    pub gamma: Vec<f64>,
    /// Affine term c_k, `N·nx`.
    pub c: Vec<f64>,
    /// Stage state weights (diagonal, `nx`).
    pub q: Vec<f64>,
    /// Terminal state weights (diagonal, `nx`).
    pub q_terminal: Vec<f64>,
    /// State references r_1…r_N, `N·nx`.
    pub x_ref: Vec<f64>,
    /// Input weight ρ.
    pub r: f64,
    /// Input references ū_0…ū_{N−1}.
    pub u_ref: Vec<f64>,
    /// Input-change weight σ.
    pub s: f64,
    /// The last input sent, u_{−1}.
    pub u_prev: f64,
    /// Input bounds `(min, max)`.
    pub u_bounds: Option<(f64, f64)>,
    /// Actuator rate bound.
    pub rate: Option<RateBound>,
    /// State bound `|x_k[i]| ≤ bound` for k = 1…N: `(i, bound)`.
    pub state_bound: Option<(usize, f64)>,
}

impl Block {
    /// Horizon length N.
    pub fn horizon(&self) -> usize {
        self.u_ref.len()
    }
}

/// The condensed QP of one block: `min uᵀHu + 2gᵀu` subject to `rows`.
#[derive(Debug, Clone, PartialEq)]
pub struct Condensed {
    /// Number of variables N.
    pub n: usize,
    /// H, dense symmetric, row-major `N·N`.
    pub h: Vec<f64>,
    /// g, `N`.
    pub g: Vec<f64>,
    /// Constraint rows.
    pub rows: Vec<Row>,
    /// Free response z_1…z_N (`N·nx`), for reporting predicted states.
    pub free: Vec<f64>,
    /// Impulse responses: `G_{k,j}` at `((k − 1)·N + j)·nx` for `j < k`.
    pub impulse: Vec<f64>,
}

/// Condenses `b` (see the module documentation).
///
/// With `T_{k,m} = Φ_{k−1}⋯Φ_m` the impulse response is `G_{k,i} = T_{k,i+1} Γ_i`, so for
/// `i ≥ j` `H_ij = Γ_iᵀ P_{i+1} G_{i+1,j}` and `g_i = Γ_iᵀ μ_{i+1}` with the backward
/// recursions `P_N = W_N, P_m = W_m + Φ_mᵀ P_{m+1} Φ_m` and
/// `μ_N = W_N d_N, μ_m = W_m d_m + Φ_mᵀ μ_{m+1}` (`d_k = z_k − r_k`): O(N²·nx²) work.
pub fn condense(b: &Block) -> Condensed {
    let (n, nx) = (b.horizon(), b.nx);
    let free = free_response(b);
    let impulse = impulse_responses(b);
    let mut h = vec![0.0; n * n];
    let mut g = vec![0.0; n];
    // P_m and μ_m for m = N down to 1; at each m, use them for input i = m − 1
    let mut p = vec![0.0; nx * nx];
    let mut mu = vec![0.0; nx];
    let mut tmp = vec![0.0; nx * nx];
    let mut lam = vec![0.0; nx];
    for m in (1..=n).rev() {
        let w = if m == n { &b.q_terminal } else { &b.q };
        let dev = |l: usize| free[(m - 1) * nx + l] - b.x_ref[(m - 1) * nx + l];
        if m == n {
            for l in 0..nx {
                p[l * nx + l] = w[l];
                mu[l] = w[l] * dev(l);
            }
        } else {
            let phi = &b.phi[m * nx * nx..(m + 1) * nx * nx];
            // tmp = P Φ
            for r in 0..nx {
                for c in 0..nx {
                    tmp[r * nx + c] = (0..nx).map(|k| p[r * nx + k] * phi[k * nx + c]).sum();
                }
            }
            // P = W + Φᵀ tmp, μ = W d + Φᵀ μ
            let mu_old = mu.clone();
            for r in 0..nx {
                for c in 0..nx {
                    p[r * nx + c] = (0..nx).map(|k| phi[k * nx + r] * tmp[k * nx + c]).sum();
                }
                p[r * nx + r] += w[r];
                mu[r] = w[r] * dev(r) + (0..nx).map(|k| phi[k * nx + r] * mu_old[k]).sum::<f64>();
            }
        }
        let i = m - 1;
        let gam = &b.gamma[i * nx..(i + 1) * nx];
        for (r, l) in lam.iter_mut().enumerate() {
            *l = dot(&p[r * nx..(r + 1) * nx], gam);
        }
        g[i] = dot(gam, &mu);
        for j in 0..=i {
            let base = (i * n + j) * nx;
            h[i * n + j] = dot(&lam, &impulse[base..base + nx]);
        }
    }
    for k in 0..n {
        h[k * n + k] += b.r + b.s;
        g[k] -= b.r * b.u_ref[k];
        if k + 1 < n {
            h[k * n + k] += b.s;
            h[(k + 1) * n + k] -= b.s;
        }
    }
    g[0] -= b.s * b.u_prev;
    for i in 0..n {
        for j in 0..i {
            h[j * n + i] = h[i * n + j];
        }
    }
    let rows = constraint_rows(b, &free, &impulse);
    Condensed {
        n,
        h,
        g,
        rows,
        free,
        impulse,
    }
}

/// The inputs' predicted states `x_1…x_N` (`N·nx`) for inputs `u`.
pub fn predict(c: &Condensed, nx: usize, u: &[f64]) -> Vec<f64> {
    let n = c.n;
    let mut x = c.free.clone();
    for k in 1..=n {
        for (j, uj) in u.iter().enumerate().take(k) {
            let base = ((k - 1) * n + j) * nx;
            for l in 0..nx {
                x[(k - 1) * nx + l] += c.impulse[base + l] * uj;
            }
        }
    }
    x
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn free_response(b: &Block) -> Vec<f64> {
    let (n, nx) = (b.horizon(), b.nx);
    let mut z = vec![0.0; n * nx];
    let mut x = b.x0.clone();
    for k in 0..n {
        let phi = &b.phi[k * nx * nx..(k + 1) * nx * nx];
        for i in 0..nx {
            let row = &phi[i * nx..(i + 1) * nx];
            z[k * nx + i] = b.c[k * nx + i] + row.iter().zip(&x).map(|(a, c)| a * c).sum::<f64>();
        }
        x.copy_from_slice(&z[k * nx..(k + 1) * nx]);
    }
    z
}

fn impulse_responses(b: &Block) -> Vec<f64> {
    let (n, nx) = (b.horizon(), b.nx);
    let mut out = vec![0.0; n * n * nx];
    let mut v = vec![0.0; nx];
    for j in 0..n {
        let mut cur = b.gamma[j * nx..(j + 1) * nx].to_vec();
        for k in (j + 1)..=n {
            out[((k - 1) * n + j) * nx..((k - 1) * n + j + 1) * nx].copy_from_slice(&cur);
            if k < n {
                let phi = &b.phi[k * nx * nx..(k + 1) * nx * nx];
                for (i, vi) in v.iter_mut().enumerate() {
                    *vi = phi[i * nx..(i + 1) * nx]
                        .iter()
                        .zip(&cur)
                        .map(|(a, c)| a * c)
                        .sum();
                }
                cur.copy_from_slice(&v);
            }
        }
    }
    out
}

fn constraint_rows(b: &Block, free: &[f64], impulse: &[f64]) -> Vec<Row> {
    let (n, nx) = (b.horizon(), b.nx);
    let mut rows = Vec::new();
    if let Some((lo, hi)) = b.u_bounds {
        for k in 0..n {
            rows.push(Row {
                lo: k,
                coef: vec![1.0],
                b: hi,
            });
            rows.push(Row {
                lo: k,
                coef: vec![-1.0],
                b: -lo,
            });
        }
    }
    // state i at step k (k ≥ 1) is z_k[i] + Σ_{j<k} G_{k,j}[i] u_j
    let state_row = |k: usize, i: usize| -> Vec<f64> {
        (0..k)
            .map(|j| impulse[((k - 1) * n + j) * nx + i])
            .collect()
    };
    let state_free = |k: usize, i: usize| {
        if k == 0 {
            b.x0[i]
        } else {
            free[(k - 1) * nx + i]
        }
    };
    if let Some(rb) = b.rate {
        let lim = rb.tau * rb.max_rate;
        for k in 0..n {
            // u_k − x_k[i] ≤ τ r and x_k[i] − u_k ≤ τ r
            let mut coef: Vec<f64> = state_row(k, rb.state).iter().map(|v| -v).collect();
            coef.push(1.0);
            let z = state_free(k, rb.state);
            let neg: Vec<f64> = coef.iter().map(|v| -v).collect();
            rows.push(Row {
                lo: 0,
                coef,
                b: lim + z,
            });
            rows.push(Row {
                lo: 0,
                coef: neg,
                b: lim - z,
            });
        }
    }
    if let Some((i, bound)) = b.state_bound {
        for k in 1..=n {
            let coef = state_row(k, i);
            let neg: Vec<f64> = coef.iter().map(|v| -v).collect();
            let z = state_free(k, i);
            rows.push(Row {
                lo: 0,
                coef,
                b: bound - z,
            });
            rows.push(Row {
                lo: 0,
                coef: neg,
                b: bound + z,
            });
        }
    }
    rows
}
