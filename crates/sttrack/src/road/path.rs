//! The reference-path interface.

use serde::{Deserialize, Serialize};

/// Pose of a reference path at a station.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PathPose {
    /// Station (arc length from the path's start station), m.
    pub s: f64,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Heading of the tangent, rad, counter-clockwise from east.
    pub heading: f64,
    /// Curvature, 1/m (positive = turning left).
    pub curvature: f64,
}

/// The foot point of a point projected onto a reference path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Pose of the path at the foot point (its station is `pose.s`).
    pub pose: PathPose,
    /// Signed lateral offset of the point from the path, m (left of the direction of travel positive).
    pub offset: f64,
}

/// A station that is NaN or outside a path's station range (from
/// [`ReferencePath::checked_pose_at`]). Stations are printed in Rust's shortest round-trip
/// form, so the message shows the exact values compared.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{}", out_of_range_message(self))]
pub struct StationOutOfRange {
    /// The station asked for, m (may be NaN).
    pub station: f64,
    /// The path's start station, m.
    pub start: f64,
    /// The path's end station, m.
    pub end: f64,
}

fn out_of_range_message(e: &StationOutOfRange) -> String {
    if e.station.is_nan() {
        format!(
            "station NaN is not a number; the road's stations are {}..{} m",
            e.start, e.end
        )
    } else {
        format!(
            "station {} m is outside the road's stations {}..{} m",
            e.station, e.start, e.end
        )
    }
}

/// An arc-length-parameterised planar path in the local ENU frame.
///
/// Stations run from [`ReferencePath::start_station`] to `start_station + length`.
pub trait ReferencePath {
    /// Station of the path's start, m (for example 5000.0 for a stretch starting at K5+000).
    fn start_station(&self) -> f64;

    /// Length of the path, m.
    fn length(&self) -> f64;

    /// Pose and curvature at station `s`, **clamped** to the path's station range: a station
    /// before the start gives the start pose, one after the end the end pose, and NaN gives
    /// an unspecified pose. This is the closed loop's hot path (no check, no `Result`); code
    /// that takes stations from a user calls [`ReferencePath::checked_pose_at`] instead.
    fn pose_at(&self, s: f64) -> PathPose;

    /// Pose and curvature at station `s`, or [`StationOutOfRange`] when `s` is NaN or outside
    /// `start_station()..=end_station()` (both ends included). Inside the range it is
    /// [`ReferencePath::pose_at`] bit for bit.
    ///
    /// ```
    /// use sttrack::road::{Alignment, ElementSpec, ReferencePath};
    /// let road = Alignment::from_elements(0.0, 0.0, 0.0, 100.0, &[ElementSpec::Line { length: 50.0 }]).unwrap();
    /// assert_eq!(road.checked_pose_at(120.0).unwrap().x, 20.0);
    /// let err = road.checked_pose_at(151.0).unwrap_err();
    /// assert_eq!(err.to_string(), "station 151 m is outside the road's stations 100..150 m");
    /// let err = road.checked_pose_at(f64::NAN).unwrap_err();
    /// assert_eq!(err.to_string(), "station NaN is not a number; the road's stations are 100..150 m");
    /// ```
    fn checked_pose_at(&self, s: f64) -> Result<PathPose, StationOutOfRange> {
        let (start, end) = (self.start_station(), self.end_station());
        if s >= start && s <= end {
            Ok(self.pose_at(s))
        } else {
            Err(StationOutOfRange {
                station: s,
                start,
                end,
            })
        }
    }

    /// Projects `(x, y)` onto the path. `hint` is a station near the expected answer (for
    /// example the previous control step's); implementations search locally around it so that
    /// sequential queries cost O(1), and globally when it is `None`. Returns `None` if no
    /// foot point exists.
    fn project(&self, x: f64, y: f64, hint: Option<f64>) -> Option<Projection>;

    /// Station of the path's end, m.
    fn end_station(&self) -> f64 {
        self.start_station() + self.length()
    }

    /// Curvature at station `s` (clamped), 1/m: `pose_at(s).curvature`, which an
    /// implementation may compute without the position.
    fn curvature_at(&self, s: f64) -> f64 {
        self.pose_at(s).curvature
    }

    /// Curvatures at several stations, 1/m: `out[i] = curvature_at(stations[i])` bit for bit
    /// (as many as the shorter of the two slices holds). An implementation may walk from one
    /// station to the next instead of searching for each; the controller's look-ahead asks
    /// for six increasing stations a few metres apart every step.
    fn curvatures_at(&self, stations: &[f64], out: &mut [f64]) {
        for (o, &s) in out.iter_mut().zip(stations) {
            *o = self.curvature_at(s);
        }
    }

    /// `true` when the path has a vertical profile (the default: none, a flat road).
    fn has_grade(&self) -> bool {
        false
    }

    /// Grade in the direction of travel at station `s`, dz/ds (0.04 is a 4 % climb); the
    /// default is a flat road.
    fn grade_at(&self, _s: f64) -> f64 {
        0.0
    }
}
