//! Merge plans on the real road: the ramp vehicle's plan turned into an ENU trajectory along
//! its ramp and the mainline lane, and mainline plans turned into ENU trajectories along their
//! lane.
//!
//! The planner ([`plan_merge`](super::plan_merge)) works in the merge frame with an idealised
//! ramp (a constant lateral offset closing on a taper). [`MergeRoads::ramp_on_road`] puts the
//! ramp vehicle on its real alignment until the taper starts, measuring its real lateral offset
//! from the mainline lane, and then along the mainline lane with the taper's offset.

use super::{JerkProfile, LaneTrack, MergeError, PlannedVehicle, TrackSample, taper_offset};
use crate::road::{Alignment, ReferencePath};
use crate::time::Timestamp;
use crate::trajectory::{Sample, Trajectory};

/// Lateral offset used where the ramp does not project onto the mainline lane, m (one lane
/// width to the right).
pub const UNPROJECTED_RAMP_OFFSET_M: f64 = -3.5;

/// The two lanes of a merge and the merge point on each.
#[derive(Debug, Clone, Copy)]
pub struct MergeRoads<'a> {
    /// Centre line of the mainline lane the ramp joins (the merge frame's station axis).
    pub mainline: &'a Alignment,
    /// Centre line of the ramp lane.
    pub ramp: &'a Alignment,
    /// Merge station on the mainline lane, m.
    pub merge_station_m: f64,
    /// Station on the ramp abreast of the merge station, m.
    pub ramp_merge_station_m: f64,
}

impl MergeRoads<'_> {
    /// Lateral offset of the ramp lane from the mainline lane where a taper of `taper_length_m`
    /// starts, m (left positive; typically about −3.5 for a ramp on the right). The ramp point
    /// is `taper_length_m` before the ramp merge station (not before the ramp's start);
    /// [`UNPROJECTED_RAMP_OFFSET_M`] where it does not project onto the mainline lane.
    pub fn ramp_offset_m(&self, taper_length_m: f64) -> f64 {
        let s = (self.ramp_merge_station_m - taper_length_m).max(self.ramp.start_station());
        let p = self.ramp.pose_at(s);
        self.mainline
            .project(p.x, p.y, Some(self.merge_station_m - taper_length_m))
            .map_or(UNPROJECTED_RAMP_OFFSET_M, |q| q.offset)
    }

    /// The ramp vehicle's ENU trajectory and merge-frame track at the times of its planned
    /// track, following `profile` (merge-frame station, speed, acceleration): on the ramp
    /// alignment while more than `taper_length_m` remain to the merge station (lateral offset
    /// measured by projection onto the mainline lane, `ramp_offset_m` where it does not
    /// project), then along the mainline lane with the taper's lateral offset closing smoothly
    /// to zero at the merge station ([`taper_offset`]; heading and curvature include the
    /// taper's slope and bend), then in the mainline lane. The trajectory's station column is
    /// the ramp station (continued past the ramp merge station); its epoch is 0.
    pub fn ramp_on_road(
        &self,
        ramp: &PlannedVehicle,
        profile: &JerkProfile,
        taper_length_m: f64,
        ramp_offset_m: f64,
    ) -> Result<(Trajectory, LaneTrack), MergeError> {
        let mut samples = Vec::with_capacity(ramp.track.samples().len());
        let mut track = Vec::with_capacity(ramp.track.samples().len());
        let mut hint = None;
        for p in ramp.track.samples() {
            let st = profile.state_at(p.t);
            let to_go = self.merge_station_m - st.s;
            let station = self.ramp_merge_station_m - to_go;
            let (pose, n) = if to_go >= taper_length_m {
                let pose = self.ramp.pose_at(station);
                let q = self.mainline.project(pose.x, pose.y, hint);
                hint = q.map(|q| q.pose.s);
                (pose, q.map_or(ramp_offset_m, |q| q.offset))
            } else {
                let mut pose = self.mainline.pose_at(st.s);
                let [n, slope, bend] = taper_offset(to_go, taper_length_m, ramp_offset_m);
                let (sn, cs) = pose.heading.sin_cos();
                pose.x -= n * sn;
                pose.y += n * cs;
                pose.heading += slope.atan();
                pose.curvature += bend;
                (pose, n)
            };
            let mut smp = Sample::new(p.t, pose.x, pose.y, st.v, pose.heading);
            smp.accel = Some(st.a);
            smp.curvature = Some(pose.curvature);
            smp.s = Some(station);
            samples.push(smp);
            track.push(TrackSample {
                t: p.t,
                s: st.s,
                n,
                v: st.v,
            });
        }
        let trajectory = Trajectory::new(Timestamp::default(), samples).map_err(|source| {
            MergeError::Trajectory {
                vehicle: ramp.id.clone(),
                source,
            }
        })?;
        Ok((trajectory, LaneTrack::new(&ramp.id, track)?))
    }
}

/// The ENU trajectory of `vehicle`'s merge-frame `track` on the centre line of `lane`: position,
/// heading and curvature of the lane at the track's station (the lateral offset is not applied),
/// the track's speed, zero acceleration, station column the lane station; epoch 0.
pub fn lane_trajectory(
    vehicle: &str,
    lane: &Alignment,
    track: &LaneTrack,
) -> Result<Trajectory, MergeError> {
    let samples = track
        .samples()
        .iter()
        .map(|p| {
            let pose = lane.pose_at(p.s);
            let mut smp = Sample::new(p.t, pose.x, pose.y, p.v, pose.heading);
            smp.accel = Some(0.0);
            smp.curvature = Some(pose.curvature);
            smp.s = Some(p.s);
            smp
        })
        .collect();
    Trajectory::new(Timestamp::default(), samples).map_err(|source| MergeError::Trajectory {
        vehicle: vehicle.into(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::merging::{Envelope, VehicleSpec};
    use crate::road::ElementSpec;

    fn line(y: f64) -> Alignment {
        Alignment::from_elements(0.0, y, 0.0, 0.0, &[ElementSpec::Line { length: 1000.0 }]).unwrap()
    }

    /// Mainline along y = 0, a parallel ramp along y = −3.5, both stationed from x = 0; merge at
    /// station 500 on both; taper 100 m. The ramp vehicle starts at merge-frame station 300 at
    /// 20 m/s (constant speed), so at t it is at s = 300 + 20 t.
    #[test]
    fn parallel_ramp_hand_worked() {
        let (mainline, ramp_lane) = (line(0.0), line(-3.5));
        let roads = MergeRoads {
            mainline: &mainline,
            ramp: &ramp_lane,
            merge_station_m: 500.0,
            ramp_merge_station_m: 500.0,
        };
        // the ramp at station 400 is (400, −3.5): 3.5 m right of the mainline
        assert!((roads.ramp_offset_m(100.0) + 3.5).abs() < 1e-9);
        let times = [0.0, 2.5, 5.0, 7.5, 10.0, 12.0];
        let track = times
            .iter()
            .map(|&t| TrackSample {
                t,
                s: 300.0 + 20.0 * t,
                n: -3.5,
                v: 20.0,
            })
            .collect();
        let vehicle = PlannedVehicle {
            id: "r".into(),
            spec: VehicleSpec {
                length_m: 4.5,
                width_m: 1.8,
                envelope: Envelope::ZERO,
            },
            track: LaneTrack::new("r", track).unwrap(),
        };
        let profile = JerkProfile {
            t0: 0.0,
            s0: 300.0,
            v0: 20.0,
            a0: 0.0,
            segments: Vec::new(),
        };
        let (traj, track) = roads.ramp_on_road(&vehicle, &profile, 100.0, -3.5).unwrap();
        let got: Vec<_> = traj.samples().iter().map(|p| (p.x, p.y)).collect();
        // t = 0, 2.5: on the ramp (200 m, 150 m to go); t = 5: taper start, offset −3.5;
        // t = 7.5: half-way down the taper, 3u² − 2u³ = 1/2 at u = 1/2 → −1.75;
        // t = 10: at the merge station, 0; t = 12: in the mainline lane
        let want = [
            (300.0, -3.5),
            (350.0, -3.5),
            (400.0, -3.5),
            (450.0, -1.75),
            (500.0, 0.0),
            (540.0, 0.0),
        ];
        for ((x, y), (wx, wy)) in got.iter().zip(want) {
            assert!((x - wx).abs() < 1e-9 && (y - wy).abs() < 1e-9, "{x},{y}");
        }
        let n: Vec<f64> = track.samples().iter().map(|p| p.n).collect();
        for (a, b) in n.iter().zip([-3.5, -3.5, -3.5, -1.75, 0.0, 0.0]) {
            assert!((a - b).abs() < 1e-9, "{n:?}");
        }
        // half-way: dn/ds = −3.5 · (−6 u (1 − u)) / 100 = 0.0525, heading atan(0.0525)
        let mid = &traj.samples()[3];
        assert!((mid.heading - 0.0525f64.atan()).abs() < 1e-12);
        // stations continue along the ramp: 500 − to_go
        assert_eq!(traj.samples()[5].s, Some(540.0));
        let lane = lane_trajectory("r", &mainline, &track).unwrap();
        assert_eq!((lane.samples()[1].x, lane.samples()[1].y), (350.0, 0.0));
    }
}
