//! Independent checks shared by the real-drive tests (no judgement code involved).

use sttrack::trajectory::Trajectory;

/// Position of `tr` at `t` (s since its epoch) by linear interpolation between its samples;
/// `None` outside its span.
fn position_at(tr: &Trajectory, t: f64) -> Option<(f64, f64)> {
    let s = tr.samples();
    let i = s.partition_point(|p| p.t <= t);
    if i == 0 || i >= s.len() {
        return None;
    }
    let (a, b) = (&s[i - 1], &s[i]);
    let w = (t - a.t) / (b.t - a.t);
    Some((a.x + w * (b.x - a.x), a.y + w * (b.y - a.y)))
}

/// Mean squared distance between `late`'s positions at its sample times t and `reference`'s
/// positions at t + `tau` (common time base through the epochs).
fn misfit(reference: &Trajectory, late: &Trajectory, tau: f64) -> f64 {
    let off = late.epoch().secs_since(reference.epoch());
    let (mut sum, mut n) = (0.0, 0.0);
    for p in late.samples() {
        if let Some((x, y)) = position_at(reference, p.t + off + tau) {
            sum += (p.x - x).powi(2) + (p.y - y).powi(2);
            n += 1.0;
        }
    }
    sum / n
}

/// The time shift τ, s, that best aligns `late` with `reference` by position alone: the
/// minimum of the mean squared distance between `late`(t) and `reference`(t + τ), searched on a
/// 1 ms grid over ±`span_s` and refined by a parabola through the best grid point and its
/// neighbours. τ < 0 means `late` shows where `reference` was |τ| earlier. A constant offset
/// between the two (an antenna lever arm) adds a constant to the misfit and does not move the
/// minimum.
pub fn position_delay_s(reference: &Trajectory, late: &Trajectory, span_s: f64) -> f64 {
    #[allow(clippy::cast_possible_truncation)]
    let k_max = (span_s * 1000.0).round() as i32;
    let cost = |k: i32| misfit(reference, late, f64::from(k) * 1e-3);
    let best = (-k_max..=k_max)
        .min_by(|&a, &b| cost(a).total_cmp(&cost(b)))
        .unwrap();
    assert!(best.abs() < k_max, "minimum at the edge of the search");
    let (c0, c1, c2) = (cost(best - 1), cost(best), cost(best + 1));
    let shift = 0.5 * (c0 - c2) / (c0 - 2.0 * c1 + c2);
    (f64::from(best) + shift) * 1e-3
}
