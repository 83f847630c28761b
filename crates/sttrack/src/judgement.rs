//! The lead–lag judgement (paper §2.1, equations 1–6) and the same-place view beside it.
//!
//! For an actual position P′ at time t₀ and the target point P at the same t₀:
//! `PP′ = P′ − P`; `U_τ` is the unit vector of the target's instantaneous velocity at t₀
//! (the derivative of the interpolated target position, equations 2–3); `U_n = (−U_τy, U_τx)`
//! (equation 5). Then
//! - longitudinal deviation `Δp = PP′·U_τ`: positive **lead**, negative **lag** (equation 4);
//! - lateral deviation `Δn = PP′·U_n`: positive **left**, negative **right** (equation 6).
//!
//! **Degenerate tangent.** Where the target's velocity vanishes (|v| below
//! [`JudgementSettings::stopped_speed_mps`], for example a planned stop), `U_τ` is taken from the
//! target's interpolated *heading* instead, so the judgement is never NaN and never divides by
//! zero.
//!
//! Beyond the paper, [`PathProjector`] gives the *same-place* view: P′ projected onto the
//! target's path (the polyline of its samples) gives the cross-track error and the time at
//! which the target passed that point; `arrival_time_error = t₀ − t_pass` (positive: the vehicle
//! arrives **late** there, which is the same situation as a negative lead–lag).
//!
//! **Where the same-place errors are defined.** Both need the foot point inside the target's
//! span: P′ before the path's first point or beyond its last has no foot on the path (its
//! nearest point is an end, whose distance is no cross-track error), so both are `None` there.
//! So is P′ beyond a point where the path reverses (arrives and leaves turning by more than
//! 90°, as the position noise of a target coming to a stop makes it do): the target went no
//! farther, and that tip is an end like the last point. A foot at a corner of the path (a turn
//! of at most 90°) is within the span.
//! The arrival time needs, beyond that, a target that *moves past* the foot point: the target's
//! mean speed over the path segment holding the foot (its length over its duration) must be
//! at least [`JudgementSettings::min_speed_mps`] — at a foot on a sample point, the mean speed
//! through it: the moving segments arriving and leaving over the time from the start of the one
//! to the end of the other (a repeated sample costs nothing, time stood there counts). Where the target stands still every time of its stop is a time it
//! "passed" that point, so no arrival time is defined (a CommonRoad obstacle standing for 3 s
//! judged against itself gave arrival-time errors up to 2.9 s before this rule).

use crate::angle::wrap_pi;
use crate::trajectory::{OutOfSpan, State, Trajectory};
use serde::{Deserialize, Serialize};

/// Settings of the judgement, with the paper's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JudgementSettings {
    /// Longitudinal class threshold, m (paper: 0.5): |Δp| ≤ threshold is *on time*.
    pub threshold_m: f64,
    /// Lateral class threshold, m (default 0.5, like the longitudinal one): |Δn| ≤ threshold is *on line*.
    pub lateral_threshold_m: f64,
    /// Minimum target speed, m/s (default 0.5), for the two errors in seconds: lead–lag is also
    /// expressed as time Δp / v where the target's speed at t is at least this, and the
    /// arrival-time error is defined where the target passed the foot point at least this fast
    /// (the mean speed of the path segment holding it). Below it a small speed would blow a
    /// small distance up into a large time, and a standing target has no time of passage.
    pub min_speed_mps: f64,
    /// Target speed, m/s, below which the tangent comes from the heading (default 1e-3).
    pub stopped_speed_mps: f64,
}

impl Default for JudgementSettings {
    fn default() -> Self {
        Self {
            threshold_m: 0.5,
            lateral_threshold_m: 0.5,
            min_speed_mps: 0.5,
            stopped_speed_mps: 1e-3,
        }
    }
}

/// Longitudinal class of a sample (paper equation 4 with the ±threshold band).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LongitudinalClass {
    /// Ahead of the target by more than the threshold.
    Lead,
    /// Behind the target by more than the threshold.
    Lag,
    /// Within ±threshold.
    OnTime,
}

/// Lateral class of a sample (paper equation 6 with the ±threshold band).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LateralClass {
    /// Left of the target by more than the threshold.
    Left,
    /// Right of the target by more than the threshold.
    Right,
    /// Within ±threshold.
    OnLine,
}

/// Unit tangent `U_τ` of the target at a state: its velocity direction, or its heading where
/// the speed is below `stopped_speed_mps`.
#[inline]
pub fn tangent(target: &State, stopped_speed_mps: f64) -> (f64, f64) {
    let speed = (target.vx * target.vx + target.vy * target.vy).sqrt(); // speeds never overflow: no need for hypot
    if speed > stopped_speed_mps && speed.is_finite() {
        (target.vx / speed, target.vy / speed)
    } else {
        let (s, c) = target.heading.sin_cos();
        (c, s)
    }
}

/// The paper's judgement for one point: `(Δp, Δn)` = (longitudinal, lateral) deviation in metres
/// of the actual position `(x, y)` from the target state at the same instant.
///
/// ```
/// use sttrack::judgement::lead_lag;
/// use sttrack::trajectory::State;
/// // Apollo's trajectory-analyser vector: reference at (1, 0) heading 0 at 1 m/s, vehicle at (2, 1).
/// let target = State { t: 0.0, x: 1.0, y: 0.0, v: 1.0, heading: 0.0, vx: 1.0, vy: 0.0,
///                      accel: None, curvature: None, s: None };
/// assert_eq!(lead_lag(&target, 2.0, 1.0, 1e-3), (1.0, 1.0));
/// ```
#[inline]
pub fn lead_lag(target: &State, x: f64, y: f64, stopped_speed_mps: f64) -> (f64, f64) {
    let (ux, uy) = tangent(target, stopped_speed_mps);
    let (dx, dy) = (x - target.x, y - target.y);
    (dx * ux + dy * uy, -dx * uy + dy * ux)
}

/// The classes of a `(Δp, Δn)` pair.
pub fn classify(dp: f64, dn: f64, s: &JudgementSettings) -> (LongitudinalClass, LateralClass) {
    let lon = if dp > s.threshold_m {
        LongitudinalClass::Lead
    } else if dp < -s.threshold_m {
        LongitudinalClass::Lag
    } else {
        LongitudinalClass::OnTime
    };
    let lat = if dn > s.lateral_threshold_m {
        LateralClass::Left
    } else if dn < -s.lateral_threshold_m {
        LateralClass::Right
    } else {
        LateralClass::OnLine
    };
    (lon, lat)
}

/// Every error of one actual sample against the target. All errors are actual minus target, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Deviation {
    /// Time, s since the target's epoch.
    pub t: f64,
    /// Target east at t, m.
    pub x_target: f64,
    /// Target north at t, m.
    pub y_target: f64,
    /// Actual east, m.
    pub x: f64,
    /// Actual north, m.
    pub y: f64,
    /// Δp = PP′·U_τ, m: positive lead, negative lag.
    pub lead_lag: f64,
    /// Δn = PP′·U_n, m: positive left, negative right.
    pub lateral: f64,
    /// v′ − v, m/s.
    pub speed_error: f64,
    /// ψ′ − ψ wrapped to (−π, π], rad.
    pub heading_error: f64,
    /// Δp / v, s, where the target speed is at least the minimum speed.
    pub lead_lag_time: Option<f64>,
    /// Signed distance from the target path (left positive), m; `None` where P′ lies before
    /// the path's first point or beyond its last (see the module docs).
    pub cross_track: Option<f64>,
    /// t₀ − (time the target passed the projected point), s: positive late; `None` outside the
    /// path's span and where the target passed the foot point slower than
    /// [`JudgementSettings::min_speed_mps`] (see the module docs).
    pub arrival_time_error: Option<f64>,
    /// Longitudinal class.
    pub longitudinal: LongitudinalClass,
    /// Lateral class.
    pub lateral_class: LateralClass,
}

/// Result of judging a whole actual trajectory against a target.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// One deviation per actual sample inside the target's span, in time order.
    pub deviations: Vec<Deviation>,
    /// Actual samples before the target's span (not evaluated).
    pub skipped_before: usize,
    /// Actual samples after the target's span (not evaluated).
    pub skipped_after: usize,
}

/// Judges the actual state `(t, x, y, v, heading)` (time in the target's base) against the
/// target state at the same time. `cross` is the same-place result, if computed.
pub fn deviation(
    target: &State,
    actual: (f64, f64, f64, f64),
    cross: Option<PathPoint>,
    settings: &JudgementSettings,
) -> Deviation {
    let (x, y, v, heading) = actual;
    let (dp, dn) = lead_lag(target, x, y, settings.stopped_speed_mps);
    let (lon, lat) = classify(dp, dn, settings);
    let speed = (target.vx * target.vx + target.vy * target.vy).sqrt();
    Deviation {
        t: target.t,
        x_target: target.x,
        y_target: target.y,
        x,
        y,
        lead_lag: dp,
        lateral: dn,
        speed_error: v - target.v,
        heading_error: wrap_pi(heading - target.heading),
        lead_lag_time: (speed >= settings.min_speed_mps).then(|| dp / speed),
        cross_track: cross.filter(|c| c.within_span).map(|c| c.offset),
        arrival_time_error: cross
            .filter(|c| c.within_span && c.passing_speed_mps >= settings.min_speed_mps)
            .map(|c| target.t - c.t),
        longitudinal: lon,
        lateral_class: lat,
    }
}

/// Judges every actual sample that falls inside the target's time span (times are joined
/// exactly through the two epochs).
pub fn evaluate(
    target: &Trajectory,
    actual: &Trajectory,
    settings: &JudgementSettings,
) -> Evaluation {
    let mut deviations = Vec::with_capacity(actual.len());
    let (mut skipped_before, mut skipped_after) = (0, 0);
    let mut cursor = target.cursor();
    let mut projector = PathProjector::new(target);
    let (ea, et) = (actual.epoch(), target.epoch());
    for a in actual.samples() {
        // join in integer nanoseconds so that Unix-time stamps do not pick up rounding noise
        let t = if ea == et {
            a.t
        } else {
            ea.offset_secs(a.t).secs_since(et)
        };
        if t < target.start() {
            skipped_before += 1;
            continue;
        }
        if t > target.end() {
            skipped_after += 1;
            continue;
        }
        let Ok(st) = cursor.state_at(t, OutOfSpan::Error) else {
            skipped_after += 1;
            continue;
        };
        let cross = projector.project(a.x, a.y);
        deviations.push(deviation(&st, (a.x, a.y, a.v, a.heading), cross, settings));
    }
    Evaluation {
        deviations,
        skipped_before,
        skipped_after,
    }
}

/// A point of the target path found by projection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Signed distance of the projected point from the path, m (left positive).
    pub offset: f64,
    /// Time at which the target passed the foot point, s since its epoch.
    pub t: f64,
    /// Index of the segment `[i, i+1]` holding the foot point.
    pub segment: usize,
    /// Fraction along that segment, in [0, 1].
    pub u: f64,
    /// Whether the foot lies within the path's span: `false` when the point lies before the
    /// path's first point, beyond its last or beyond a reversal (the foot is then that end or
    /// tip, and `offset` the distance to it), or the path never moves.
    pub within_span: bool,
    /// The target's mean speed where it passed the foot, m/s: the length over the duration of
    /// the segment holding it, the smaller of the two at a foot on a sample point (0 on a
    /// stretch where the target stood).
    pub passing_speed_mps: f64,
}

/// Projects points onto a trajectory's polyline, warm-started from the previous answer so
/// that a sequence of nearby points costs O(1) each (the first call scans the whole path).
#[derive(Debug, Clone)]
pub struct PathProjector<'a> {
    samples: &'a [crate::trajectory::Sample],
    last: Option<usize>,
    /// For each sample, the last segment of non-zero length ending at or before it and the
    /// first starting at or after it (`usize::MAX`: none), so that the directions the path
    /// arrives and leaves a sample point with are found in O(1) across a stop's repeated points.
    moving_in: Vec<usize>,
    moving_out: Vec<usize>,
}

impl<'a> PathProjector<'a> {
    /// A projector over the samples of `target`.
    pub fn new(target: &'a Trajectory) -> Self {
        let samples = target.samples();
        let n = samples.len();
        let moves = |i: usize| samples[i].x != samples[i + 1].x || samples[i].y != samples[i + 1].y;
        let mut moving_in = vec![usize::MAX; n];
        for k in 1..n {
            moving_in[k] = if moves(k - 1) {
                k - 1
            } else {
                moving_in[k - 1]
            };
        }
        let mut moving_out = vec![usize::MAX; n];
        for k in (0..n.saturating_sub(1)).rev() {
            moving_out[k] = if moves(k) { k } else { moving_out[k + 1] };
        }
        Self {
            samples,
            last: None,
            moving_in,
            moving_out,
        }
    }

    /// The direction (not normalised) of segment `i`, if it exists.
    fn direction(&self, i: usize) -> Option<(f64, f64)> {
        let (a, b) = (self.samples.get(i)?, self.samples.get(i.checked_add(1)?)?);
        Some((b.x - a.x, b.y - a.y))
    }

    /// Mean speed of the target through sample point `k`, m/s: the lengths of the moving
    /// segments arriving at and leaving its position over the time from the start of the one to
    /// the end of the other, so that repeated samples (a zero-length segment in a 100 Hz
    /// recording) cost nothing while the time the target stood there counts (a stop); from the
    /// path's first or to its last sample where it stood at either end.
    fn speed_through(&self, k: usize) -> f64 {
        let valid = |i: &usize| *i != usize::MAX;
        let inc = self.moving_in.get(k).copied().filter(valid);
        let out = self.moving_out.get(k).copied().filter(valid);
        let len = |i: usize| self.direction(i).map_or(0.0, |(dx, dy)| dx.hypot(dy));
        let t = |i: usize| self.samples.get(i).map_or(f64::NAN, |s| s.t);
        let last = self.samples.len().saturating_sub(1);
        let (l, t0, t1) = match (inc, out) {
            (Some(i), Some(o)) => (len(i) + len(o), t(i), t(o + 1)),
            (Some(i), None) => (len(i), t(i), t(last)),
            (None, Some(o)) => (len(o), t(0), t(o + 1)),
            (None, None) => return 0.0,
        };
        if t1 > t0 {
            l / (t1 - t0)
        } else {
            f64::INFINITY
        }
    }

    /// Mean speed of the target over segment `i`, m/s (`∞` for a segment that does not exist).
    fn segment_speed(&self, i: Option<usize>) -> f64 {
        match i.and_then(|i| Some((self.samples.get(i)?, self.samples.get(i + 1)?))) {
            Some((a, b)) => (b.x - a.x).hypot(b.y - a.y) / (b.t - a.t),
            None => f64::INFINITY,
        }
    }

    /// Whether the foot `(segment, u)` of `(x, y)` lies within the path's span (see
    /// [`PathPoint::within_span`]): a foot inside a segment always; a foot on sample point V
    /// unless the point lies before the path's start at V, beyond its end at V, or beyond a
    /// reversal at V (the path arrives and leaves V turning by more than 90°, a tip it went
    /// no farther than). Segments of zero length (a stop) are passed over.
    fn within_span(&self, segment: usize, u: f64, x: f64, y: f64) -> bool {
        let Some(step) = self.direction(segment) else {
            return false;
        };
        let moving = step != (0.0, 0.0);
        if moving && u > 0.0 && u < 1.0 {
            return true;
        }
        let k = if moving && u == 1.0 {
            segment + 1
        } else {
            segment
        };
        let Some(v) = self.samples.get(k) else {
            return false;
        };
        let (px, py) = (x - v.x, y - v.y);
        let dot = |d: (f64, f64)| px * d.0 + py * d.1;
        let dir = |table: &[usize]| table.get(k).and_then(|&i| self.direction(i));
        match (dir(&self.moving_in), dir(&self.moving_out)) {
            (None, None) => false,
            (None, Some(out)) => dot(out) >= 0.0,
            (Some(inc), None) => dot(inc) <= 0.0,
            (Some(inc), Some(out)) => {
                inc.0 * out.0 + inc.1 * out.1 >= 0.0 || !(dot(inc) > 0.0 && dot(out) < 0.0)
            }
        }
    }

    /// Squared distance from `(x, y)` to segment `i`, with the fraction and the cross product sign.
    #[inline]
    fn seg(&self, i: usize, x: f64, y: f64) -> (f64, f64, f64) {
        let a = &self.samples[i];
        let b = &self.samples[i + 1];
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        let l2 = ex * ex + ey * ey;
        let (px, py) = (x - a.x, y - a.y);
        let u = if l2 > 0.0 {
            ((px * ex + py * ey) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (fx, fy) = (px - u * ex, py - u * ey);
        (fx * fx + fy * fy, u, ex * py - ey * px)
    }

    /// The foot point of `(x, y)` on the path, or `None` for a path with no extent.
    pub fn project(&mut self, x: f64, y: f64) -> Option<PathPoint> {
        let nseg = self.samples.len().checked_sub(1)?;
        if nseg == 0 {
            return None;
        }
        let best = match self.last {
            None => (0..nseg)
                .map(|i| (i, self.seg(i, x, y).0))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)?,
            Some(start) => {
                // Hill-climb forward first (vehicles move forward along their target), backward
                // only if forward does not improve. A strictly worse segment is a miss; a few
                // misses in a row end the search (tolerates small non-convexities), equal
                // distances (zero-length segments of a stop) do not count.
                const SLACK: usize = 3;
                let mut best = start;
                let mut best_d = self.seg(start, x, y).0;
                for dir in [1isize, -1] {
                    let mut i = start;
                    let mut misses = 0;
                    while let Some(j) = i.checked_add_signed(dir).filter(|&j| j < nseg) {
                        i = j;
                        let d = self.seg(i, x, y).0;
                        if d < best_d {
                            best_d = d;
                            best = i;
                            misses = 0;
                        } else if d > best_d {
                            misses += 1;
                            if misses > SLACK {
                                break;
                            }
                        }
                    }
                    if best != start {
                        break;
                    }
                }
                best
            }
        };
        self.last = Some(best);
        let (d2, u, cross) = self.seg(best, x, y);
        let a = &self.samples[best];
        let b = &self.samples[best + 1];
        let dist = d2.sqrt();
        let offset = if cross >= 0.0 { dist } else { -dist };
        // at a sample point, the target passed it over the moving segments meeting there
        let passing_speed_mps = if u == 0.0 {
            self.speed_through(best)
        } else if u == 1.0 {
            self.speed_through(best + 1)
        } else {
            self.segment_speed(Some(best))
        };
        Some(PathPoint {
            offset,
            t: a.t + u * (b.t - a.t),
            segment: best,
            u,
            within_span: self.within_span(best, u, x, y),
            passing_speed_mps,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::Timestamp;
    use crate::trajectory::Sample;
    use approx::assert_relative_eq;

    fn straight(v: f64) -> Trajectory {
        let s = (0..=100).map(|k| {
            let t = f64::from(k) * 0.1;
            Sample::new(t, v * t, 0.0, v, 0.0)
        });
        Trajectory::new(Timestamp(0), s.collect()).unwrap()
    }

    fn shifted(target: &Trajectory, dx: f64, dy: f64) -> Trajectory {
        let s = target.samples().iter().map(|s| Sample {
            x: s.x + dx,
            y: s.y + dy,
            ..*s
        });
        Trajectory::new(target.epoch(), s.collect()).unwrap()
    }

    #[test]
    fn exactly_on_target() {
        let tg = straight(10.0);
        let ev = evaluate(&tg, &tg, &JudgementSettings::default());
        assert_eq!(ev.deviations.len(), 101);
        for d in &ev.deviations {
            assert_eq!(
                (d.lead_lag, d.lateral, d.speed_error, d.heading_error),
                (0.0, 0.0, 0.0, 0.0)
            );
            assert_eq!(d.longitudinal, LongitudinalClass::OnTime);
            assert_eq!(d.cross_track, Some(0.0));
            assert_relative_eq!(d.arrival_time_error.unwrap(), 0.0, epsilon = 1e-12);
        }
    }

    #[test]
    fn ahead_behind_left_right() {
        let tg = straight(10.0);
        let st = JudgementSettings::default();
        for (dx, dy, lon, lat) in [
            (2.0, 0.0, LongitudinalClass::Lead, LateralClass::OnLine),
            (-2.0, 0.0, LongitudinalClass::Lag, LateralClass::OnLine),
            (0.0, 0.75, LongitudinalClass::OnTime, LateralClass::Left),
            (0.0, -0.75, LongitudinalClass::OnTime, LateralClass::Right),
        ] {
            let ac = shifted(&tg, dx, dy);
            let ev = evaluate(&tg, &ac, &st);
            let d = ev.deviations[50];
            assert_relative_eq!(d.lead_lag, dx, epsilon = 1e-12);
            assert_relative_eq!(d.lateral, dy, epsilon = 1e-12);
            assert_relative_eq!(d.lead_lag_time.unwrap(), dx / 10.0, epsilon = 1e-12);
            assert_eq!((d.longitudinal, d.lateral_class), (lon, lat));
            assert_relative_eq!(d.cross_track.unwrap(), dy, epsilon = 1e-12);
            // 2 m ahead on a 10 m/s path: the target passed here 0.2 s later → arrival error −0.2 s
            assert_relative_eq!(d.arrival_time_error.unwrap(), -dx / 10.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn circle_lead_is_along_tangent() {
        // target on a circle r = 20 m at 5 m/s, counter-clockwise; actual = target rotated by +0.05 rad
        let r = 20.0;
        let mk = |phase: f64| {
            let s = (0..=200).map(|k| {
                let t = f64::from(k) * 0.05;
                let a = t * 5.0 / r + phase;
                Sample::new(
                    t,
                    r * a.cos(),
                    r * a.sin(),
                    5.0,
                    a + std::f64::consts::FRAC_PI_2,
                )
            });
            Trajectory::new(Timestamp(0), s.collect()).unwrap()
        };
        let ev = evaluate(&mk(0.0), &mk(0.05), &JudgementSettings::default());
        let d = ev.deviations[100];
        // chord of angle 0.05 on r = 20: along-tangent r·sin(0.05), towards the centre (left) −r(1−cos 0.05)
        assert_relative_eq!(d.lead_lag, r * 0.05f64.sin(), epsilon = 1e-6);
        assert_relative_eq!(d.lateral, r * (1.0 - 0.05f64.cos()), epsilon = 1e-6);
        assert_relative_eq!(d.heading_error, 0.05, epsilon = 1e-12);
        // same place: on the path, 0.2 s early
        assert!(d.cross_track.unwrap().abs() < 2e-3);
        assert_relative_eq!(d.arrival_time_error.unwrap(), -0.2, epsilon = 1e-6);
    }

    #[test]
    fn stopped_target_uses_heading() {
        let s = vec![
            Sample::new(0.0, 0.0, 0.0, 0.0, 0.5),
            Sample::new(1.0, 0.0, 0.0, 0.0, 0.5),
        ];
        let tg = Trajectory::new(Timestamp(0), s).unwrap();
        let st = tg.state_at(0.5).unwrap();
        let (dp, dn) = lead_lag(&st, 0.5f64.cos(), 0.5f64.sin(), 1e-3);
        assert_relative_eq!(dp, 1.0, epsilon = 1e-12);
        assert_relative_eq!(dn, 0.0, epsilon = 1e-12);
        let d = deviation(
            &st,
            (1.0, 0.0, 0.0, 0.5),
            None,
            &JudgementSettings::default(),
        );
        // actual 1 m east of a stopped target heading 0.5 rad: along its heading cos 0.5,
        // to its right sin 0.5; no lead–lag time without target speed
        assert_relative_eq!(d.lead_lag, 0.5f64.cos(), epsilon = 1e-12);
        assert_relative_eq!(d.lateral, -(0.5f64.sin()), epsilon = 1e-12);
        assert!(d.lead_lag_time.is_none());
    }

    /// A target at 1 m/s along x for 10 s, standing at x = 10 from t = 10 s to 13 s, then on
    /// at 1 m/s to x = 15; judged against itself every error is 0 where defined. The arrival
    /// time is left out at the four samples t = 10, 11, 12, 13 s, where a segment of the stop
    /// (speed 0) meets the foot; the cross-track is defined everywhere.
    #[test]
    fn a_standing_target_has_no_arrival_time() {
        let s = (0..=18).map(|k| {
            let t = f64::from(k);
            let x = if k <= 10 { t } else { (t - 3.0).max(10.0) };
            Sample::new(t, x, 0.0, 1.0, 0.0)
        });
        let tg = Trajectory::new(Timestamp(0), s.collect()).unwrap();
        let ev = evaluate(&tg, &tg, &JudgementSettings::default());
        let undefined: Vec<f64> = ev
            .deviations
            .iter()
            .filter(|d| d.arrival_time_error.is_none())
            .map(|d| d.t)
            .collect();
        assert_eq!(undefined, [10.0, 11.0, 12.0, 13.0]);
        for d in &ev.deviations {
            assert_eq!(d.cross_track, Some(0.0));
            if let Some(e) = d.arrival_time_error {
                assert!(e.abs() < 1e-12, "{} {e}", d.t);
            }
        }
        // an actual standing 0.5 m left of the stop from t = 9 s to 14 s: its foot is the stop,
        // the target's time there is undefined, not "late by up to 4 s"
        let ac: Vec<Sample> = (9..=14)
            .map(|k| Sample::new(f64::from(k), 10.0, 0.5, 0.0, 0.0))
            .collect();
        let ac = Trajectory::new(Timestamp(0), ac).unwrap();
        let ev = evaluate(&tg, &ac, &JudgementSettings::default());
        for d in &ev.deviations {
            assert_eq!((d.cross_track, d.arrival_time_error), (Some(0.5), None));
        }
    }

    /// Before the target's first point and beyond its last the nearest point of the path is an
    /// end: no cross-track or arrival time there. On a 10 m/s line from x = 0 to 100 m, an
    /// actual 20 m behind and 1 m left is before the start for the first 2 s (t = 0..1.9 s,
    /// 20 samples; at t = 2 s its foot is the first point, square to the path); 20 m ahead and
    /// 1 m right it is beyond the end for the last 2 s.
    #[test]
    fn same_place_errors_are_left_out_beyond_the_path_ends() {
        let tg = straight(10.0);
        for (dx, dy, outside) in [(-20.0, 1.0, 0..20), (20.0, -1.0, 81..101)] {
            let ev = evaluate(&tg, &shifted(&tg, dx, dy), &JudgementSettings::default());
            for (k, d) in ev.deviations.iter().enumerate() {
                if outside.contains(&k) {
                    assert_eq!((d.cross_track, d.arrival_time_error), (None, None), "{k}");
                } else {
                    assert_relative_eq!(d.cross_track.unwrap(), dy, epsilon = 1e-12);
                    let e = d.arrival_time_error.unwrap();
                    assert_relative_eq!(e, -dx / 10.0, epsilon = 1e-9);
                }
                assert_relative_eq!(d.lateral, dy, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn skips_outside_span_with_exact_epochs() {
        let tg = straight(1.0);
        let late = Trajectory::new(Timestamp(5_000_000_000), tg.samples().to_vec()).unwrap();
        let ev = evaluate(&tg, &late, &JudgementSettings::default());
        assert_eq!(ev.deviations.len(), 51);
        assert_eq!(ev.skipped_after, 50);
        assert_eq!(ev.deviations[0].t, 5.0);
        // actual at t=5 s is at x=0, target at x=5: 5 m lag
        assert_relative_eq!(ev.deviations[0].lead_lag, -5.0, epsilon = 1e-12);
    }
}
