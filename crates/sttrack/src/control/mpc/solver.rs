//! The Clarabel wrapper: stacks condensed blocks into one QP
//! `min ½ uᵀPu + qᵀu  s.t.  A u ≤ b` (P = 2·blockdiag(H), q = 2·g) and solves it.
//!
//! With screening on (the default), each block's unconstrained minimiser `u = −H⁻¹g`
//! (Cholesky) is computed first; when it satisfies every constraint row it *is* the QP's
//! solution (the QP is convex), exactly, and Clarabel is not called. Otherwise — some limit
//! would be violated — Clarabel solves the constrained QP.
//!
//! Clarabel is an interior-point solver and has no primal–dual warm start; what it allows
//! is re-using a solver object whose data are overwritten in place (`update_P`, `update_q`,
//! `update_A`, `update_b`), which keeps the KKT system's symbolic factorisation and every
//! allocation. The wrapper does that whenever the sparsity pattern is unchanged (it is fixed
//! by the horizon and the constraint switches), with presolve and zero-dropping off so that
//! updates are always accepted, and one thread so that results are deterministic.

use super::qp::Condensed;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use serde::{Deserialize, Serialize};

/// The outcome of one MPC solve (`control.csv` column `mpc_status`: the code in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MpcStatus {
    /// No MPC ran this step (another law is configured) (code 0).
    #[default]
    NotRun,
    /// The unconstrained minimiser satisfied every constraint: it is the solution (code 1).
    Unconstrained,
    /// Solved by Clarabel to full accuracy (code 2).
    Solved,
    /// Solved by Clarabel to its reduced accuracy; the solution is used (code 3).
    AlmostSolved,
    /// The constraints cannot all hold (primal infeasible); fallback law used (code 4).
    Infeasible,
    /// The iteration limit was reached; fallback law used (code 5).
    MaxIterations,
    /// A numerical failure (KKT factorisation, lack of progress, non-finite data or
    /// solution, a solver that could not be built); fallback law used (code 6).
    NumericalError,
}

impl MpcStatus {
    /// Whether the solution is used.
    pub fn is_ok(self) -> bool {
        matches!(
            self,
            Self::Unconstrained | Self::Solved | Self::AlmostSolved
        )
    }

    /// The numeric code of `control.csv`.
    pub fn code(self) -> u8 {
        match self {
            Self::NotRun => 0,
            Self::Unconstrained => 1,
            Self::Solved => 2,
            Self::AlmostSolved => 3,
            Self::Infeasible => 4,
            Self::MaxIterations => 5,
            Self::NumericalError => 6,
        }
    }

    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => Self::Solved,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Self::Infeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => Self::MaxIterations,
            _ => Self::NumericalError,
        }
    }
}

/// The solution of one solve.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// Status.
    pub status: MpcStatus,
    /// The inputs of every block, stacked (empty unless the status is ok).
    pub u: Vec<f64>,
    /// Constraint rows holding with equality (slack below 1e-7·max(1, |b|)).
    pub active: usize,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// A reusable QP solver for a fixed block layout.
pub struct QpSolver {
    screen: bool,
    solver: Option<DefaultSolver<f64>>,
    pattern: Vec<(usize, usize)>,
    max_iter: u32,
    p: Vec<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
}

impl QpSolver {
    /// A solver allowing `max_iter` interior-point iterations per solve; `screen`: try the
    /// unconstrained minimiser first (see the module documentation).
    pub fn new(max_iter: u32, screen: bool) -> Self {
        Self {
            screen,
            solver: None,
            pattern: Vec::new(),
            max_iter,
            p: Vec::new(),
            q: Vec::new(),
            a: CscMatrix::zeros((0, 0)),
            b: Vec::new(),
        }
    }

    fn settings(&self) -> DefaultSettings<f64> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.max_iter)
            .max_threads(1)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .build()
            .unwrap_or_default()
    }

    /// Solves the stacked QP of `blocks`.
    pub fn solve(&mut self, blocks: &[&Condensed]) -> QpSolution {
        let fail = |status| QpSolution {
            status,
            u: Vec::new(),
            active: 0,
            iterations: 0,
        };
        let finite = blocks.iter().all(|c| {
            c.h.iter().chain(&c.g).all(|v| v.is_finite())
                && c.rows
                    .iter()
                    .all(|r| r.b.is_finite() && r.coef.iter().all(|v| v.is_finite()))
        });
        if !finite {
            return fail(MpcStatus::NumericalError);
        }
        if self.screen
            && let Some(u) = unconstrained(blocks)
        {
            return QpSolution {
                status: MpcStatus::Unconstrained,
                u,
                active: 0,
                iterations: 0,
            };
        }
        let pattern: Vec<(usize, usize)> = blocks.iter().map(|c| (c.n, c.rows.len())).collect();
        let (pm, a) = assemble(blocks, &mut self.q, &mut self.b);
        self.p = pm.nzval.clone();
        let reuse = self.solver.is_some() && pattern == self.pattern && same_pattern(&self.a, &a);
        if reuse {
            if let Some(s) = self.solver.as_mut() {
                let ok = s.update_P(&self.p).is_ok()
                    && s.update_q(&self.q).is_ok()
                    && s.update_A(&a.nzval).is_ok()
                    && s.update_b(&self.b).is_ok();
                if !ok {
                    self.solver = None;
                }
            }
        } else {
            self.solver = None;
        }
        if self.solver.is_none() {
            let cones = [NonnegativeConeT(self.b.len())];
            self.solver =
                DefaultSolver::new(&pm, &self.q, &a, &self.b, &cones, self.settings()).ok();
            self.pattern = pattern;
        }
        self.a = a;
        let Some(s) = self.solver.as_mut() else {
            return fail(MpcStatus::NumericalError);
        };
        s.solve();
        let mut status = MpcStatus::from_clarabel(s.solution.status);
        let u = s.solution.x.clone();
        if status.is_ok() && !u.iter().all(|v| v.is_finite()) {
            status = MpcStatus::NumericalError;
        }
        if !status.is_ok() {
            return QpSolution {
                iterations: s.solution.iterations,
                ..fail(status)
            };
        }
        let active = count_active(&self.a, &self.b, &u);
        QpSolution {
            status,
            u,
            active,
            iterations: s.solution.iterations,
        }
    }
}

/// The stacked unconstrained minimisers, when every block's H is positive definite and the
/// minimiser satisfies every row (strictly, by a relative 1e-9).
fn unconstrained(blocks: &[&Condensed]) -> Option<Vec<f64>> {
    let mut out: Vec<f64> = Vec::with_capacity(blocks.iter().map(|c| c.n).sum());
    for c in blocks {
        let h = nalgebra::DMatrix::from_row_slice(c.n, c.n, &c.h);
        let g = nalgebra::DVector::from_column_slice(&c.g);
        let u = h.cholesky()?.solve(&(-g));
        for r in &c.rows {
            let au: f64 = r
                .coef
                .iter()
                .zip(u.iter().skip(r.lo))
                .map(|(a, x)| a * x)
                .sum();
            if au > r.b - 1e-9 * r.b.abs().max(1.0) {
                return None;
            }
        }
        out.extend(u.iter().copied());
    }
    out.iter().all(|v| v.is_finite()).then_some(out)
}

fn same_pattern(x: &CscMatrix<f64>, y: &CscMatrix<f64>) -> bool {
    x.m == y.m && x.n == y.n && x.colptr == y.colptr && x.rowval == y.rowval
}

/// Builds P (upper triangle of 2·blockdiag(H)), q, A and b.
fn assemble(
    blocks: &[&Condensed],
    q: &mut Vec<f64>,
    b: &mut Vec<f64>,
) -> (CscMatrix<f64>, CscMatrix<f64>) {
    let n: usize = blocks.iter().map(|c| c.n).sum();
    q.clear();
    b.clear();
    let (mut pcol, mut prow, mut pval) = (vec![0], Vec::new(), Vec::new());
    // (global row, global first column, coefficients) of every constraint row
    let mut rows = Vec::new();
    let mut off = 0;
    for c in blocks {
        for j in 0..c.n {
            for i in 0..=j {
                prow.push(off + i);
                pval.push(2.0 * c.h[i * c.n + j]);
            }
            pcol.push(prow.len());
        }
        q.extend(c.g.iter().map(|v| 2.0 * v));
        for r in &c.rows {
            rows.push((b.len(), off + r.lo, &r.coef));
            b.push(r.b);
        }
        off += c.n;
    }
    let m = b.len();
    let (mut acol, mut arow, mut aval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..n {
        for &(r, lo, coef) in &rows {
            if j >= lo && j < lo + coef.len() {
                arow.push(r);
                aval.push(coef[j - lo]);
            }
        }
        acol.push(arow.len());
    }
    (
        CscMatrix::new(n, n, pcol, prow, pval),
        CscMatrix::new(m, n, acol, arow, aval),
    )
}

fn count_active(a: &CscMatrix<f64>, b: &[f64], u: &[f64]) -> usize {
    let mut au = vec![0.0; b.len()];
    for (j, uj) in u.iter().enumerate() {
        let (s, e) = (a.colptr[j], a.colptr[j + 1]);
        for k in s..e {
            au[a.rowval[k]] += a.nzval[k] * uj;
        }
    }
    au.iter()
        .zip(b)
        .filter(|(x, bi)| *bi - *x <= 1e-7 * bi.abs().max(1.0))
        .count()
}
