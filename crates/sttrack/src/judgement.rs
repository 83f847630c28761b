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
    /// Minimum target speed, m/s, above which lead–lag is also expressed as time Δp / v (default 0.5).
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
    /// Signed distance from the target path (left positive), m.
    pub cross_track: Option<f64>,
    /// t₀ − (time the target passed the projected point), s: positive late.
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
        cross_track: cross.map(|c| c.offset),
        arrival_time_error: cross.map(|c| target.t - c.t),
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
}

/// Projects points onto a trajectory's polyline, warm-started from the previous answer so
/// that a sequence of nearby points costs O(1) each (the first call scans the whole path).
#[derive(Debug, Clone)]
pub struct PathProjector<'a> {
    samples: &'a [crate::trajectory::Sample],
    last: Option<usize>,
}

impl<'a> PathProjector<'a> {
    /// A projector over the samples of `target`.
    pub fn new(target: &'a Trajectory) -> Self {
        Self {
            samples: target.samples(),
            last: None,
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
        Some(PathPoint {
            offset,
            t: a.t + u * (b.t - a.t),
            segment: best,
            u,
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
