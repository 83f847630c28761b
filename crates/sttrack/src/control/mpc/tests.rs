//! The condensed QP and its Clarabel solve against independent solutions: the backward
//! Riccati recursion of the same finite-horizon LQR (unconstrained), and an enumeration of
//! active sets (constrained).

use super::qp::{self, Block, Condensed, RateBound};
use super::solver::{MpcStatus, QpSolver};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

/// A double integrator with a lag on the input (position, speed; h = 0.1 s) as a block.
fn small_block(n: usize, x0: [f64; 2]) -> Block {
    let h = 0.1;
    Block {
        nx: 2,
        x0: x0.to_vec(),
        phi: (0..n).flat_map(|_| [1.0, h, 0.0, 0.95]).collect(),
        gamma: (0..n).flat_map(|_| [0.5 * h * h, h]).collect(),
        c: vec![0.0; 2 * n],
        q: vec![3.0, 0.5],
        q_terminal: vec![30.0, 5.0],
        x_ref: vec![0.0; 2 * n],
        r: 0.2,
        u_ref: vec![0.0; n],
        s: 0.0,
        u_prev: 0.0,
        u_bounds: None,
        rate: None,
        state_bound: None,
    }
}

/// First move of the finite-horizon LQR by the backward Riccati recursion
/// `P_N = Q_N, K_k = (R + BᵀP_{k+1}B)⁻¹BᵀP_{k+1}A, P_k = Q + AᵀP_{k+1}(A − BK_k)`.
fn riccati_first_move(b: &Block) -> f64 {
    let a = Matrix2::new(b.phi[0], b.phi[1], b.phi[2], b.phi[3]);
    let bb = Vector2::new(b.gamma[0], b.gamma[1]);
    let q = Matrix2::from_diagonal(&Vector2::new(b.q[0], b.q[1]));
    let mut p = Matrix2::from_diagonal(&Vector2::new(b.q_terminal[0], b.q_terminal[1]));
    let mut k0 = Vector2::zeros().transpose();
    for _ in 0..b.horizon() {
        let s = b.r + (bb.transpose() * p * bb)[(0, 0)];
        let k = (bb.transpose() * p * a) / s;
        p = q + a.transpose() * p * (a - bb * k);
        k0 = k;
    }
    -(k0 * Vector2::new(b.x0[0], b.x0[1]))[(0, 0)]
}

#[test]
fn unconstrained_first_move_equals_the_riccati_recursion() {
    for (n, x0) in [(5, [1.0, 0.0]), (20, [-0.3, 0.8]), (40, [2.0, -1.5])] {
        let mut b = small_block(n, x0);
        // bounds far from active, so that Clarabel has constraint rows to carry
        b.u_bounds = Some((-1e3, 1e3));
        let c = qp::condense(&b);
        let expected = riccati_first_move(&b);
        // both the screened path (Cholesky) and Clarabel itself
        for (screen, status) in [(true, MpcStatus::Unconstrained), (false, MpcStatus::Solved)] {
            let sol = QpSolver::new(50, screen).solve(&[&c]);
            assert_eq!(sol.status, status);
            assert!(
                (sol.u[0] - expected).abs() < 1e-6,
                "N = {n}, screen {screen}: {} vs Riccati {expected}",
                sol.u[0]
            );
            assert_eq!(sol.active, 0);
        }
    }
}

/// The exact minimiser of `uᵀHu + 2gᵀu` s.t. `A u ≤ b` by enumerating every active set
/// (equality-constrained KKT solve; feasible primal and non-negative multipliers).
fn brute_force(c: &Condensed) -> Vec<f64> {
    let n = c.n;
    let h = DMatrix::from_row_slice(n, n, &c.h);
    let g = DVector::from_column_slice(&c.g);
    let rows: Vec<(DVector<f64>, f64)> = c
        .rows
        .iter()
        .map(|r| {
            let mut a = DVector::zeros(n);
            for (i, v) in r.coef.iter().enumerate() {
                a[r.lo + i] = *v;
            }
            (a, r.b)
        })
        .collect();
    let m = rows.len();
    let mut best: Option<(f64, DVector<f64>)> = None;
    for mask in 0u32..(1 << m) {
        let act: Vec<usize> = (0..m).filter(|i| mask & (1 << i) != 0).collect();
        let k = act.len();
        if k > n {
            continue;
        }
        let mut kkt = DMatrix::zeros(n + k, n + k);
        let mut rhs = DVector::zeros(n + k);
        kkt.view_mut((0, 0), (n, n)).copy_from(&(&h * 2.0));
        rhs.rows_mut(0, n).copy_from(&(-&g * 2.0));
        for (j, &i) in act.iter().enumerate() {
            kkt.view_mut((0, n + j), (n, 1)).copy_from(&rows[i].0);
            kkt.view_mut((n + j, 0), (1, n))
                .copy_from(&rows[i].0.transpose());
            rhs[n + j] = rows[i].1;
        }
        let Some(sol) = kkt.lu().solve(&rhs) else {
            continue;
        };
        let u = sol.rows(0, n).into_owned();
        let feasible = rows.iter().all(|(a, bi)| a.dot(&u) <= bi + 1e-9);
        let dual_ok = (0..k).all(|j| sol[n + j] >= -1e-9);
        if feasible && dual_ok {
            let f = (u.transpose() * &h * &u)[(0, 0)] + 2.0 * g.dot(&u);
            if best.as_ref().is_none_or(|(bf, _)| f < *bf - 1e-12) {
                best = Some((f, u));
            }
        }
    }
    best.map(|(_, u)| u.iter().copied().collect())
        .unwrap_or_default()
}

#[test]
fn binding_constraints_match_the_enumerated_active_set() {
    // three inputs; a bound and a rate limit on the second state (an actuator lag) bind
    let mut b = small_block(3, [1.0, 0.0]);
    b.phi = (0..3).flat_map(|_| [0.8, 0.1, 0.0, 0.6]).collect();
    b.gamma = (0..3).flat_map(|_| [0.0, 0.4]).collect();
    b.q = vec![10.0, 0.0];
    b.q_terminal = vec![50.0, 0.0];
    b.s = 0.3;
    b.u_prev = 0.1;
    b.u_bounds = Some((-1.5, 1.5));
    b.rate = Some(RateBound {
        state: 1,
        tau: 0.25,
        max_rate: 4.0,
    });
    let c = qp::condense(&b);
    let expected = brute_force(&c);
    let sol = QpSolver::new(50, true).solve(&[&c]);
    assert_eq!(sol.status, MpcStatus::Solved);
    assert!(sol.active > 0, "the test must bind a constraint");
    for (u, e) in sol.u.iter().zip(&expected) {
        assert!((u - e).abs() < 1e-6, "{:?} vs {expected:?}", sol.u);
    }
    // the unconstrained optimum differs, so the constraint really shaped the move
    let mut free = b.clone();
    free.u_bounds = Some((-1e3, 1e3));
    free.rate = None;
    let fs = QpSolver::new(50, true).solve(&[&qp::condense(&free)]);
    assert!(
        (fs.u[0] - sol.u[0]).abs() > 1e-3,
        "{:?} vs {:?}",
        fs.u,
        sol.u
    );
}

#[test]
fn infeasible_corridor_is_a_typed_status() {
    let mut b = small_block(10, [5.0, 2.0]);
    b.u_bounds = Some((-0.1, 0.1));
    b.state_bound = Some((0, 0.5));
    let sol = QpSolver::new(50, true).solve(&[&qp::condense(&b)]);
    assert_eq!(sol.status, MpcStatus::Infeasible);
    assert!(sol.u.is_empty());
}

#[test]
fn predicted_states_match_a_direct_simulation() {
    let mut b = small_block(6, [0.4, -0.2]);
    b.c = (0..6).flat_map(|k| [0.01 * f64::from(k), -0.02]).collect();
    let c = qp::condense(&b);
    let u = [0.3, -0.1, 0.2, 0.0, 0.5, -0.4];
    let pred = qp::predict(&c, 2, &u);
    let mut x = [0.4, -0.2];
    for k in 0..6 {
        let p = &b.phi[4 * k..4 * k + 4];
        x = [
            p[0] * x[0] + p[1] * x[1] + b.gamma[2 * k] * u[k] + b.c[2 * k],
            p[2] * x[0] + p[3] * x[1] + b.gamma[2 * k + 1] * u[k] + b.c[2 * k + 1],
        ];
        assert!((pred[2 * k] - x[0]).abs() < 1e-12 && (pred[2 * k + 1] - x[1]).abs() < 1e-12);
    }
}

/// On a time-varying block, `uᵀHu + 2gᵀu` equals the directly simulated cost minus the cost
/// of `u = 0`, for arbitrary inputs.
#[test]
#[allow(clippy::needless_range_loop)]
fn condensed_cost_equals_the_simulated_cost_on_a_time_varying_block() {
    let n = 7;
    let mut b = small_block(n, [0.7, -0.4]);
    #[allow(clippy::cast_precision_loss)]
    for k in 0..n {
        let f = k as f64;
        b.phi[4 * k..4 * k + 4].copy_from_slice(&[1.0 + 0.01 * f, 0.1, -0.02 * f, 0.9 - 0.01 * f]);
        b.gamma[2 * k..2 * k + 2].copy_from_slice(&[0.004 * (1.0 + f), 0.1 + 0.01 * f]);
        b.c[2 * k..2 * k + 2].copy_from_slice(&[0.003 * f, -0.01]);
        b.x_ref[2 * k..2 * k + 2].copy_from_slice(&[0.1 * f, 0.05]);
        b.u_ref[k] = 0.02 * f;
    }
    b.s = 0.7;
    b.u_prev = 0.2;
    let cost = |u: &[f64]| {
        let mut x = [b.x0[0], b.x0[1]];
        let mut j = 0.0;
        let mut prev = b.u_prev;
        for k in 0..n {
            let p = &b.phi[4 * k..4 * k + 4];
            x = [
                p[0] * x[0] + p[1] * x[1] + b.gamma[2 * k] * u[k] + b.c[2 * k],
                p[2] * x[0] + p[3] * x[1] + b.gamma[2 * k + 1] * u[k] + b.c[2 * k + 1],
            ];
            let w = if k + 1 == n { &b.q_terminal } else { &b.q };
            for l in 0..2 {
                j += w[l] * (x[l] - b.x_ref[2 * k + l]).powi(2);
            }
            j += b.r * (u[k] - b.u_ref[k]).powi(2) + b.s * (u[k] - prev).powi(2);
            prev = u[k];
        }
        j
    };
    let c = qp::condense(&b);
    let j0 = cost(&[0.0; 7]);
    for u in [
        [0.3, -0.2, 0.1, 0.5, -0.7, 0.0, 0.25],
        [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
    ] {
        let mut quad = 0.0;
        for i in 0..n {
            quad += 2.0 * c.g[i] * u[i];
            for j in 0..n {
                quad += u[i] * c.h[i * n + j] * u[j];
            }
        }
        let direct = cost(&u) - j0;
        assert!(
            (quad - direct).abs() < 1e-10 * direct.abs().max(1.0),
            "{quad} vs {direct}"
        );
    }
}
