//! The path a connected vehicle follows through a straight merge area: the mainline lane's
//! centre line shifted by the slot's lateral offset (the cubic taper of [`taper_offset`] for a
//! ramp vehicle, zero for a mainline vehicle), and the target state on it.

use super::{SlotTarget, taper_offset};
use crate::road::{PathPose, Projection, ReferencePath};
use crate::trajectory::State;

/// A straight mainline lane centre line with a lateral offset `n(s)` that closes on a cubic
/// taper to zero at the merge station. Stations are the mainline's; the offset is evaluated at
/// `station + front_offset_m` (the plans describe the vehicle's front, the controller its
/// centre of gravity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaperedLane {
    /// A point of the centre line, ENU m.
    pub origin: [f64; 2],
    /// Station of `origin`, m.
    pub origin_station_m: f64,
    /// Heading of the centre line, rad.
    pub heading_rad: f64,
    /// First and last station of the path, m.
    pub stations_m: [f64; 2],
    /// Merge station (the offset is zero from here), m.
    pub merge_station_m: f64,
    /// Taper length, m.
    pub taper_m: f64,
    /// Offset before the taper, m (0 for a mainline vehicle).
    pub offset_m: f64,
    /// Distance from the centre of gravity to the front, m.
    pub front_offset_m: f64,
}

impl TaperedLane {
    fn offset(&self, s: f64) -> [f64; 3] {
        taper_offset(
            self.merge_station_m - (s + self.front_offset_m),
            self.taper_m,
            self.offset_m,
        )
    }

    fn point(&self, s: f64, n: f64) -> [f64; 2] {
        let (sh, ch) = self.heading_rad.sin_cos();
        let d = s - self.origin_station_m;
        [
            self.origin[0] + d * ch - n * sh,
            self.origin[1] + d * sh + n * ch,
        ]
    }

    /// Merge-frame coordinates `(s, n)` of an ENU point (n from the mainline centre line).
    pub fn frame(&self, x: f64, y: f64) -> (f64, f64) {
        let (sh, ch) = self.heading_rad.sin_cos();
        let (dx, dy) = (x - self.origin[0], y - self.origin[1]);
        (
            self.origin_station_m + dx * ch + dy * sh,
            -dx * sh + dy * ch,
        )
    }

    /// The target state of the centre of gravity for a slot target (front station `s`).
    pub fn target_state(&self, t: f64, target: &SlotTarget) -> State {
        let s = target.profile.s - self.front_offset_m;
        let [n, slope, bend] = target.offset;
        let p = self.point(s, n);
        let heading = self.heading_rad + slope.atan();
        let v = target.profile.v;
        State {
            t,
            x: p[0],
            y: p[1],
            v,
            heading,
            vx: v * heading.cos(),
            vy: v * heading.sin(),
            accel: Some(target.profile.a),
            curvature: Some(bend),
            s: Some(s),
        }
    }
}

impl ReferencePath for TaperedLane {
    fn start_station(&self) -> f64 {
        self.stations_m[0]
    }

    fn length(&self) -> f64 {
        self.stations_m[1] - self.stations_m[0]
    }

    fn pose_at(&self, s: f64) -> PathPose {
        let s = s.clamp(self.stations_m[0], self.stations_m[1]);
        let [n, slope, bend] = self.offset(s);
        let p = self.point(s, n);
        PathPose {
            s,
            x: p[0],
            y: p[1],
            heading: self.heading_rad + slope.atan(),
            curvature: bend,
        }
    }

    fn project(&self, x: f64, y: f64, _hint: Option<f64>) -> Option<Projection> {
        let (s, n) = self.frame(x, y);
        if !(s >= self.stations_m[0] && s <= self.stations_m[1]) {
            return None;
        }
        let pose = self.pose_at(s);
        // the taper's slope is below 0.05: the offset measured across the centre line differs
        // from the normal distance by under 0.15 %
        let along = n - self.offset(s)[0];
        Some(Projection {
            pose,
            offset: along * (pose.heading - self.heading_rad).cos(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::merging::ProfileState;

    fn lane() -> TaperedLane {
        TaperedLane {
            origin: [10.0, 5.0],
            origin_station_m: 0.0,
            heading_rad: 0.3,
            stations_m: [-100.0, 500.0],
            merge_station_m: 250.0,
            taper_m: 150.0,
            offset_m: -3.0,
            front_offset_m: 2.4,
        }
    }

    #[test]
    fn offset_closes_at_the_merge_station_and_projection_inverts() {
        let l = lane();
        // before the taper: 3 m to the right of the centre line
        let p = l.pose_at(50.0);
        let (s, n) = l.frame(p.x, p.y);
        assert!((s - 50.0).abs() < 1e-9 && (n + 3.0).abs() < 1e-9);
        // the front is at the merge station: offset zero
        let q = l.pose_at(250.0 - 2.4);
        assert!(l.frame(q.x, q.y).1.abs() < 1e-12);
        // half-way through the taper: −1.5 m
        let h = l.pose_at(175.0 - 2.4);
        assert!((l.frame(h.x, h.y).1 + 1.5).abs() < 1e-9);
        // a point 0.2 m left of the path projects with offset 0.2
        let (sh, ch) = p.heading.sin_cos();
        let pr = l.project(p.x - 0.2 * sh, p.y + 0.2 * ch, None).unwrap();
        assert!((pr.offset - 0.2).abs() < 1e-9 && (pr.pose.s - 50.0).abs() < 1e-9);
    }

    #[test]
    fn target_state_is_on_the_path() {
        let l = lane();
        let tg = SlotTarget {
            profile: ProfileState {
                t: 1.0,
                s: 200.0,
                v: 20.0,
                a: 0.5,
                j: 0.0,
            },
            offset: taper_offset(50.0, 150.0, -3.0),
        };
        let st = l.target_state(1.0, &tg);
        let pr = l.project(st.x, st.y, None).unwrap();
        assert!(pr.offset.abs() < 1e-9);
        assert!((pr.pose.s - (200.0 - 2.4)).abs() < 1e-9);
    }
}
