//! Vehicle plans in the merge frame (station and lateral offset along the merge lane).

use super::MergeError;
use crate::road::ReferencePath;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};

/// One sample of a [`LaneTrack`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackSample {
    /// Time, s (one time base shared by all vehicles of a merge).
    pub t: f64,
    /// Station of the vehicle's front along the merge lane, m.
    pub s: f64,
    /// Lateral offset of the vehicle's centre from the merge lane centre line, m (left positive).
    pub n: f64,
    /// Speed, m/s.
    pub v: f64,
}

/// A vehicle's planned motion in the merge frame: station, lateral offset and speed over time,
/// linearly interpolated between samples. Validated: at least two samples, finite values,
/// strictly increasing time.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneTrack {
    samples: Vec<TrackSample>,
}

impl LaneTrack {
    /// Validates and wraps samples; `vehicle` names the vehicle in errors.
    pub fn new(vehicle: &str, samples: Vec<TrackSample>) -> Result<Self, MergeError> {
        let bad = |index, reason| MergeError::InvalidTrack {
            vehicle: vehicle.into(),
            index,
            reason,
        };
        if samples.len() < 2 {
            return Err(bad(samples.len(), "a track needs at least two samples"));
        }
        for (i, p) in samples.iter().enumerate() {
            if !(p.t.is_finite() && p.s.is_finite() && p.n.is_finite() && p.v.is_finite()) {
                return Err(bad(i, "non-finite value"));
            }
            if i > 0 && samples.get(i - 1).is_some_and(|q| q.t >= p.t) {
                return Err(bad(i, "time must increase strictly"));
            }
        }
        Ok(Self { samples })
    }

    /// A constant-speed track on a grid of step `dt_s` from `t0_s` to `t1_s` (the last sample
    /// exactly at `t1_s`), front at `s0_m` at `t0_s`, lateral offset `n_m`.
    pub fn constant_speed(
        vehicle: &str,
        t0_s: f64,
        t1_s: f64,
        dt_s: f64,
        s0_m: f64,
        v_mps: f64,
        n_m: f64,
    ) -> Result<Self, MergeError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(MergeError::InvalidSetting {
                field: "dt_s",
                value: dt_s,
                expected: "a finite positive step",
            });
        }
        let mut samples = Vec::new();
        let mut k = 0u32;
        loop {
            let t = (t0_s + f64::from(k) * dt_s).min(t1_s);
            samples.push(TrackSample {
                t,
                s: s0_m + v_mps * (t - t0_s),
                n: n_m,
                v: v_mps,
            });
            if t >= t1_s || k == u32::MAX {
                break;
            }
            k += 1;
        }
        Self::new(vehicle, samples)
    }

    /// Projects a planned trajectory onto the merge lane's reference path: `s` is the foot
    /// point's station, `n` the signed offset, `v` the planned speed; times are the trajectory's
    /// (give every vehicle of a merge the same epoch first, [`Trajectory::with_epoch`]).
    ///
    /// `front_offset_m` is the distance from the trajectory's reference point to the vehicle's
    /// front (for example half the length for a centre reference point).
    pub fn from_trajectory(
        vehicle: &str,
        trajectory: &Trajectory,
        lane: &dyn ReferencePath,
        front_offset_m: f64,
    ) -> Result<Self, MergeError> {
        let mut hint = None;
        let mut samples = Vec::with_capacity(trajectory.len());
        for (index, p) in trajectory.samples().iter().enumerate() {
            let proj = lane
                .project(p.x, p.y, hint)
                .ok_or_else(|| MergeError::Unprojectable {
                    vehicle: vehicle.into(),
                    index,
                    t_s: p.t,
                })?;
            hint = Some(proj.pose.s);
            samples.push(TrackSample {
                t: p.t,
                s: proj.pose.s + front_offset_m,
                n: proj.offset,
                v: p.v,
            });
        }
        Self::new(vehicle, samples)
    }

    /// The samples in time order.
    pub fn samples(&self) -> &[TrackSample] {
        &self.samples
    }

    /// First sample time, s.
    pub fn start(&self) -> f64 {
        self.samples.first().map_or(0.0, |p| p.t)
    }

    /// Last sample time, s.
    pub fn end(&self) -> f64 {
        self.samples.last().map_or(0.0, |p| p.t)
    }

    /// Smallest and largest station, m.
    pub fn station_range(&self) -> (f64, f64) {
        self.samples
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.s), b.max(p.s))
            })
    }

    /// The same track `dt_s` later.
    pub fn delayed(&self, dt_s: f64) -> Self {
        Self {
            samples: self
                .samples
                .iter()
                .map(|p| TrackSample {
                    t: p.t + dt_s,
                    ..*p
                })
                .collect(),
        }
    }

    /// The interpolated sample at `t`, `None` outside the span.
    pub fn at(&self, t: f64) -> Option<TrackSample> {
        if !(t >= self.start() && t <= self.end()) {
            return None;
        }
        let i = self.samples.partition_point(|p| p.t <= t);
        let i = i.clamp(1, self.samples.len() - 1);
        let (a, b) = (self.samples.get(i - 1)?, self.samples.get(i)?);
        let u = (t - a.t) / (b.t - a.t);
        let lerp = |x: f64, y: f64| x + u * (y - x);
        Some(TrackSample {
            t,
            s: lerp(a.s, b.s),
            n: lerp(a.n, b.n),
            v: lerp(a.v, b.v),
        })
    }

    /// The first time the front reaches station `s_m` (linear between samples); `None` if it
    /// never does within the span (also when it starts beyond `s_m`).
    pub fn time_at_station(&self, s_m: f64) -> Option<f64> {
        let first = self.samples.first()?;
        if first.s > s_m {
            return None;
        }
        if first.s == s_m {
            return Some(first.t);
        }
        self.samples.windows(2).find_map(|w| match w {
            [a, b] if a.s < s_m && b.s >= s_m => {
                Some(a.t + (s_m - a.s) / (b.s - a.s) * (b.t - a.t))
            }
            _ => None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_speed_track_interpolates_exactly() {
        let tr = LaneTrack::constant_speed("a", 0.0, 10.0, 0.3, 100.0, 20.0, 0.5).unwrap();
        assert_eq!(tr.end(), 10.0);
        let p = tr.at(4.15).unwrap();
        assert!((p.s - 183.0).abs() < 1e-9);
        assert_eq!(p.n, 0.5);
        assert!((tr.time_at_station(250.0).unwrap() - 7.5).abs() < 1e-12);
        assert_eq!(tr.time_at_station(99.0), None);
        assert_eq!(tr.time_at_station(400.0), None);
        assert_eq!(tr.at(10.5), None);
        let d = tr.delayed(2.0);
        assert!((d.time_at_station(250.0).unwrap() - 9.5).abs() < 1e-12);
    }

    #[test]
    fn bad_tracks_are_rejected() {
        let p = TrackSample {
            t: 0.0,
            s: 0.0,
            n: 0.0,
            v: 1.0,
        };
        assert!(matches!(
            LaneTrack::new("x", vec![p]),
            Err(MergeError::InvalidTrack { index: 1, .. })
        ));
        assert!(matches!(
            LaneTrack::new("x", vec![p, p]),
            Err(MergeError::InvalidTrack { index: 1, .. })
        ));
        let q = TrackSample {
            t: 1.0,
            s: f64::NAN,
            ..p
        };
        assert!(matches!(
            LaneTrack::new("x", vec![p, q]),
            Err(MergeError::InvalidTrack { index: 1, .. })
        ));
    }
}
