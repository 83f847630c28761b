//! Errors of the merging analysis and planning.

use crate::trajectory::TrajectoryError;
use thiserror::Error;

/// Why a merge could not be analysed or planned. Every variant names the vehicle(s) or value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MergeError {
    /// An envelope or dimension value is negative, not finite or missing.
    #[error("vehicle `{vehicle}`: {field} must be a finite non-negative number, got {value}")]
    InvalidValue {
        /// Vehicle id.
        vehicle: String,
        /// The field (`max_lead_m`, `length_m`, ...).
        field: &'static str,
        /// The offending value (NaN when missing).
        value: f64,
    },
    /// A tracking-error envelope could not be derived (for example the summary has no lead–lag
    /// statistics).
    #[error("vehicle `{vehicle}`: no tracking-error envelope: {reason}")]
    MissingEnvelope {
        /// Vehicle id.
        vehicle: String,
        /// What was missing.
        reason: String,
    },
    /// A track has fewer than two samples, non-finite values or non-increasing time.
    #[error("vehicle `{vehicle}`: invalid track at sample {index}: {reason}")]
    InvalidTrack {
        /// Vehicle id.
        vehicle: String,
        /// Sample index.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// A trajectory point could not be projected onto the merge lane's reference path.
    #[error(
        "vehicle `{vehicle}`: sample {index} at t = {t_s} s cannot be projected onto the merge lane"
    )]
    Unprojectable {
        /// Vehicle id.
        vehicle: String,
        /// Sample index.
        index: usize,
        /// Sample time, s.
        t_s: f64,
    },
    /// The merge station lies outside the merge lane's station range.
    #[error("merge station {station_m} m is off the road (stations {start_m} .. {end_m} m)")]
    MergeStationOffRoad {
        /// The requested merge station, m.
        station_m: f64,
        /// First station of the road, m.
        start_m: f64,
        /// Last station of the road, m.
        end_m: f64,
    },
    /// A vehicle never reaches the merge station within its plan.
    #[error(
        "vehicle `{vehicle}` never reaches the merge station {station_m} m (its plan covers {from_m} .. {to_m} m)"
    )]
    MissesMergeStation {
        /// Vehicle id.
        vehicle: String,
        /// Merge station, m.
        station_m: f64,
        /// First planned station, m.
        from_m: f64,
        /// Last planned station, m.
        to_m: f64,
    },
    /// The lateral bands of the two vehicles never overlap while both are planned: their paths
    /// never meet.
    #[error(
        "the paths of `{ramp}` and `{mainline}` never meet (their lateral bands never overlap)"
    )]
    PathsNeverMeet {
        /// Ramp vehicle id.
        ramp: String,
        /// Mainline vehicle id.
        mainline: String,
    },
    /// The ramp plan and the mainline plans share no time.
    #[error(
        "the plan of `{ramp}` ({ramp_from_s} .. {ramp_to_s} s) overlaps no mainline plan in time"
    )]
    NoTimeOverlap {
        /// Ramp vehicle id.
        ramp: String,
        /// Start of the ramp plan, s.
        ramp_from_s: f64,
        /// End of the ramp plan, s.
        ramp_to_s: f64,
    },
    /// A planning setting is out of range.
    #[error("invalid setting {field} = {value}: {expected}")]
    InvalidSetting {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// A vehicle's plan does not cover an instant the analysis needs.
    #[error(
        "the plan of `{vehicle}` does not cover t = {t_s} s, when `{other}` passes the merge point"
    )]
    PlanTooShort {
        /// The vehicle whose plan is too short.
        vehicle: String,
        /// The instant, s.
        t_s: f64,
        /// The vehicle passing the merge point then.
        other: String,
    },
    /// A closed-loop run could not be set up.
    #[error("vehicle `{vehicle}`: closed-loop run: {message}")]
    Simulation {
        /// Vehicle id.
        vehicle: String,
        /// The runner's message.
        message: String,
    },
    /// Two vehicles share an id.
    #[error("vehicle id `{0}` is used twice")]
    DuplicateId(String),
    /// A vehicle's ENU trajectory on the road is invalid (for example time not increasing).
    #[error("vehicle `{vehicle}`: trajectory on the road")]
    Trajectory {
        /// Vehicle id.
        vehicle: String,
        /// Cause.
        #[source]
        source: TrajectoryError,
    },
    /// A plan asks more of a vehicle than it has (lateral acceleration on a curve,
    /// acceleration or braking).
    #[error("{0}")]
    Infeasible(Box<super::feasibility::Infeasible>),
}
