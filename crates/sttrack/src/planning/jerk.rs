//! The jerk-limited tracker: the fastest profile under the acceleration envelope whose
//! acceleration changes by at most the jerk limit between cells.

use super::envelope::Grid;
use super::noise::Limits;
use super::{PlanError, PlanSettings};

/// Largest acceleration change between consecutive cells around a node with `u = v²/2`:
/// `j·τ` where `τ = 2h / (v + √(v² + 2A·h))` bounds from below the duration of either cell
/// next to the node (its far end is at most `√(v² + 2A·h)` fast), and hence the time between
/// the cells' centres. Symmetric in the direction of travel.
fn jerk_step(jerk: Option<f64>, u: f64, h: f64, big_a: f64) -> f64 {
    match jerk {
        None => f64::INFINITY,
        Some(j) => {
            let v = (2.0 * u.max(0.0)).sqrt();
            j * 2.0 * h / (v + (v * v + 2.0 * big_a * h).sqrt())
        }
    }
}

/// The jerk-limited tracker: the fastest `u` under `env` from `u0` with zero initial
/// acceleration. `env` must satisfy `env[i+1] ≥ env[i] − a_down·h`. When `env_feasible`, `env`
/// itself obeys this tracker's jerk rule (it is a tracker output run the other way), so a state
/// riding it is safe without simulating a brake.
#[allow(clippy::too_many_arguments)]
fn track(
    env: &[f64],
    u0: f64,
    h: f64,
    a_up: f64,
    a_down: f64,
    jerk: Option<f64>,
    big_a: f64,
    env_feasible: bool,
) -> Vec<f64> {
    let n = env.len();
    let mut u = Vec::with_capacity(n);
    u.push(u0);
    let tol = 1e-9;
    let mut a_prev = 0.0;
    // Fast path: the smallest acceleration step (at the highest speed) bounds the length of
    // any emergency brake, `w` cells; `winmin[i]` is the envelope's minimum over nodes
    // i..=i+w. A state whose brake cannot rise above that minimum is safe without simulating.
    let u_top = env.iter().copied().fold(u0, f64::max);
    let d_min = jerk_step(jerk, u_top, h, big_a);
    let w = if d_min.is_finite() {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let w = ((a_up + a_down) / d_min).ceil() as usize + 2;
        w.min(n)
    } else {
        1
    };
    let winmin = window_min(env, w);
    // Is the state (u_next after applying `a` in the cell starting at node i) safe?
    let safe = |i: usize, ui: f64, a: f64| -> bool {
        let mut uk = ui + a * h;
        let mut k = i + 1;
        if uk > env[k] + tol {
            return false;
        }
        if env_feasible && ui >= env[i] - tol && uk >= env[k] - tol {
            return true;
        }
        let peak = if a <= 0.0 {
            uk
        } else {
            uk + h * (0.5 * a * a / d_min + a)
        };
        if peak <= winmin[k] + tol {
            return true;
        }
        let mut ap = a;
        while ap > -a_down && uk > 0.0 && k + 1 < n {
            ap = (ap - jerk_step(jerk, uk, h, big_a)).max(-a_down);
            uk += ap * h;
            k += 1;
            if uk > env[k] + tol {
                return false;
            }
            let peak = if ap <= 0.0 {
                uk
            } else {
                uk + h * (0.5 * ap * ap / d_min + ap)
            };
            if peak <= winmin[k] + tol {
                return true;
            }
        }
        true
    };
    for i in 0..n.saturating_sub(1) {
        let ui = u[i];
        let delta = jerk_step(jerk, ui, h, big_a);
        let mut lo = (a_prev - delta).max(-a_down);
        let mut hi = (a_prev + delta).min(a_up).min((env[i + 1] - ui) / h);
        // never below rest
        lo = lo.max(-ui / h);
        if lo > hi {
            lo = hi;
        }
        let a = if safe(i, ui, hi) {
            hi
        } else if !safe(i, ui, lo + (hi - lo) * 1e-9) {
            // braking as hard as the jerk allows is the only safe choice (the common case
            // while rounding into a plateau or a braking curve)
            lo
        } else {
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if safe(i, ui, mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let next = (ui + a * h).max(0.0);
        u.push(next);
        a_prev = (next - ui) / h;
    }
    u
}

/// `out[i] = min(x[i..=i+w])` (clamped to the end), by a monotone deque in O(n).
fn window_min(x: &[f64], w: usize) -> Vec<f64> {
    let n = x.len();
    let mut out = vec![0.0; n];
    let mut dq: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
    for i in (0..n).rev() {
        while dq.back().is_some_and(|&j| x[j] >= x[i]) {
            dq.pop_back();
        }
        dq.push_back(i);
        while dq.front().is_some_and(|&j| j > i + w) {
            dq.pop_front();
        }
        out[i] = dq.front().map_or(x[i], |&j| x[j]);
    }
    out
}

/// Step 2 of planning: the jerk-limited tracker run backwards from the final speed at the end,
/// then forwards from the initial speed at the start, riding the backward run's profile.
pub(super) fn jerk_limited(
    env: &[f64],
    settings: &PlanSettings,
    grid: &Grid,
    lim: &Limits,
) -> Result<Vec<f64>, PlanError> {
    let (h, n) = (grid.h, grid.n);
    let (u0, uf) = settings.end_energies();
    let (a_acc, a_dec, jerk, big_a) = (lim.a_acc, lim.a_dec, lim.jerk, lim.big_a);
    let rev: Vec<f64> = env.iter().rev().copied().collect();
    let mut back = track(&rev, uf, h, a_dec, a_acc, jerk, big_a, false);
    back.reverse();
    if back[0] < u0 * (1.0 - 1e-9) - 1e-9 {
        return Err(PlanError::InitialSpeedTooHigh {
            initial_speed: settings.initial_speed,
            max_speed: (2.0 * back[0]).sqrt(),
        });
    }
    let mut fwd = track(&back, u0, h, a_acc, a_dec, jerk, big_a, true);
    let last = fwd[n - 1];
    if (last - uf).abs() > 1e-6 * (uf + 1.0) {
        return Err(PlanError::FinalSpeedUnreachable {
            final_speed: settings.final_speed,
            reachable: (2.0 * last).sqrt(),
            station: grid.end(),
        });
    }
    fwd[n - 1] = uf;
    Ok(fwd)
}
