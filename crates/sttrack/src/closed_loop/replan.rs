//! Targets that change while driving: a schedule of re-plans.
//!
//! In the paper's system the target comes from a central unit over V2X and is re-planned (a
//! merge coordinator re-plans every second or when a slot moves). Each message is a
//! [`Trajectory`] with its own epoch — its time origin, often the moment it was made, so its
//! sample times restart at 0 — and it arrives late. A [`TargetSchedule`] holds the first target
//! and the re-plans with their arrival times; every target is rebased onto the first one's
//! epoch, so "the target in force at run time t" is the latest plan that has arrived by t, read
//! at t on one time base. (Reading a re-plan's own sample times as run time is the bug that
//! made Autoware's temporal reference jump metres ahead after a re-plan.)
//!
//! ```
//! use sttrack::closed_loop::{Replan, TargetSchedule};
//! use sttrack::time::Timestamp;
//! use sttrack::trajectory::{Sample, Trajectory};
//! // 20 m/s along x from t = 0; a re-plan made at 1 s (its own t = 0 there) arriving at 1.1 s
//! let line = |epoch_s: f64, from: f64| {
//!     let samples = (0..=100).map(|k| {
//!         let t = 0.1 * k as f64;
//!         Sample::new(t, 20.0 * (t + from), 0.0, 20.0, 0.0)
//!     }).collect();
//!     Trajectory::new(Timestamp::from_secs_f64(epoch_s).unwrap(), samples).unwrap()
//! };
//! let s = TargetSchedule::new(line(0.0, 0.0), vec![Replan { arrives_s: 1.1, target: line(1.0, 1.0) }]).unwrap();
//! assert_eq!(s.index_at(1.05), 0);
//! assert_eq!(s.index_at(1.1), 1);
//! // the re-plan read at run time 2 s is its own t = 1 s: x = 40 m, as the first plan says
//! let st = s.in_force(2.0).state_at(2.0).unwrap();
//! assert!((st.x - 40.0).abs() < 1e-9);
//! ```

use super::SetupError;
use crate::time::step_time;
use crate::trajectory::{OutOfSpan, Sample, Trajectory, TrajectoryError};
use std::borrow::Cow;

/// One re-planned target and when it reaches the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan {
    /// Arrival time, s on the first target's time base (its epoch); the plan is in force from
    /// then until the next one arrives. Must be later than the previous re-plan's.
    pub arrives_s: f64,
    /// The new target, with its own epoch (any time origin).
    pub target: Trajectory,
}

/// The first target and its re-plans, all on the first target's time base.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSchedule<'a> {
    /// `(in force from, s; target)`, the first from −∞, arrival times strictly increasing.
    plans: Vec<(f64, Cow<'a, Trajectory>)>,
}

impl<'a> TargetSchedule<'a> {
    /// A schedule of one target that never changes (borrowed, not copied).
    pub fn single(target: &'a Trajectory) -> Self {
        Self {
            plans: vec![(f64::NEG_INFINITY, Cow::Borrowed(target))],
        }
    }

    /// `first` followed by `replans` (in arrival order). Each re-plan is rebased onto
    /// `first`'s epoch. Errors: an arrival time that is not finite or not later than the
    /// previous one (named by its index).
    pub fn new(first: Trajectory, replans: Vec<Replan>) -> Result<Self, SetupError> {
        let epoch = first.epoch();
        let mut plans = vec![(f64::NEG_INFINITY, Cow::Owned(first))];
        for (i, r) in replans.into_iter().enumerate() {
            let last = plans.last().map_or(f64::NEG_INFINITY, |p| p.0);
            if !(r.arrives_s.is_finite() && r.arrives_s > last) {
                return Err(SetupError::Replan {
                    index: i,
                    arrives_s: r.arrives_s,
                });
            }
            plans.push((r.arrives_s, Cow::Owned(r.target.with_epoch(epoch))));
        }
        Ok(Self { plans })
    }

    /// The first target.
    pub fn first(&self) -> &Trajectory {
        &self.plans[0].1
    }

    /// Number of plans (the first one included).
    pub fn len(&self) -> usize {
        self.plans.len()
    }

    /// Always `false`: a schedule holds at least its first target.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Plan `i` (0 = the first), rebased onto the first target's epoch; the last plan for an
    /// index past the end.
    pub fn plan(&self, i: usize) -> &Trajectory {
        let i = i.min(self.plans.len() - 1);
        &self.plans[i].1
    }

    /// Index of the plan in force at run time `t` (s): the last one arrived by then.
    pub fn index_at(&self, t: f64) -> usize {
        self.plans.partition_point(|p| p.0 <= t).saturating_sub(1)
    }

    /// The plan in force at run time `t` (s).
    pub fn in_force(&self, t: f64) -> &Trajectory {
        self.plan(self.index_at(t))
    }

    /// The run's end, s on the first target's time base: the end of the last plan (or of the
    /// first, if later).
    pub fn end(&self) -> f64 {
        self.plans
            .iter()
            .map(|p| p.1.end())
            .fold(self.first().end(), f64::max)
    }

    /// The target in force at each instant `first.start() + k·dt` up to [`Self::end`], as one
    /// trajectory on the first target's epoch (what a run under this schedule is judged
    /// against). Each state is read from its plan with the span clamped (a plan that ends early
    /// holds its last state).
    pub fn composite(&self, dt: f64) -> Result<Trajectory, TrajectoryError> {
        let t0 = self.first().start();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((self.end() - t0) / dt + 1e-9).floor().max(0.0) as usize;
        let samples = (0..=n)
            .map(|k| {
                let t = t0 + step_time(k, dt);
                let st = self.in_force(t).state_at_with(t, OutOfSpan::Clamp)?;
                Ok(Sample {
                    t,
                    x: st.x,
                    y: st.y,
                    v: st.v,
                    heading: st.heading,
                    accel: st.accel,
                    curvature: st.curvature,
                    s: st.s,
                })
            })
            .collect::<Result<Vec<_>, TrajectoryError>>()?;
        Trajectory::new(self.first().epoch(), samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::Timestamp;

    /// 10 m/s along y = `y` from run time `from_s`, for 5 s, with times restarting at 0.
    fn plan(from_s: f64, y: f64) -> Trajectory {
        let samples = (0..=50)
            .map(|k| {
                let t = 0.1 * f64::from(k);
                Sample::new(t, 10.0 * (t + from_s), y, 10.0, 0.0)
            })
            .collect();
        Trajectory::new(Timestamp::from_secs_f64(from_s).unwrap(), samples).unwrap()
    }

    #[test]
    fn arrival_times_must_increase() {
        let r = |a: f64| Replan {
            arrives_s: a,
            target: plan(1.0, 0.0),
        };
        assert!(TargetSchedule::new(plan(0.0, 0.0), vec![r(1.0), r(2.0)]).is_ok());
        for (bad, index) in [
            (vec![r(2.0), r(1.0)], 1),
            (vec![r(1.0), r(1.0)], 1),
            (vec![r(f64::NAN)], 0),
        ] {
            match TargetSchedule::new(plan(0.0, 0.0), bad) {
                Err(SetupError::Replan { index: i, .. }) => assert_eq!(i, index),
                other => panic!("{other:?}"),
            }
        }
    }

    /// The composite holds the first plan (y = 0) before 1.1 s and the re-plan (y = 2, made
    /// at 1 s) from then on, read at run time: at 3 s, x = 30 m on both.
    #[test]
    fn composite_is_the_plan_in_force() {
        let s = TargetSchedule::new(
            plan(0.0, 0.0),
            vec![Replan {
                arrives_s: 1.1,
                target: plan(1.0, 2.0),
            }],
        )
        .unwrap();
        assert!((s.end() - 6.0).abs() < 1e-12);
        let c = s.composite(0.1).unwrap();
        let at = |t: f64| c.state_at(t).unwrap();
        assert_eq!(at(1.0).y, 0.0);
        assert_eq!(at(1.1).y, 2.0);
        assert!((at(3.0).x - 30.0).abs() < 1e-9);
        assert!((c.end() - 6.0).abs() < 1e-9);
    }
}
