//! Why a target could not be planned.

use crate::trajectory::TrajectoryError;
use thiserror::Error;

/// Why a target could not be planned. Speeds in m/s, stations in m.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// A setting is out of range.
    #[error("setting `{name}` = {value}: expected {expected}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The path has no length.
    #[error("the path is empty (length {length} m)")]
    EmptyPath {
        /// Its length, m.
        length: f64,
    },
    /// The path returned a non-finite pose.
    #[error("the path has a non-finite pose at station {station:.3} m")]
    NonFinitePath {
        /// Station, m.
        station: f64,
    },
    /// The desired speed is zero on a non-empty path.
    #[error("desired speed is zero on a path of {length:.3} m: the target would never move")]
    ZeroDesiredSpeed {
        /// Path length, m.
        length: f64,
    },
    /// A curve allows less than the minimum curve speed under the lateral limit.
    #[error(
        "curve at station {station:.3} m (radius {radius:.3} m) allows only {max_speed:.3} m/s under the lateral-acceleration limit, below the minimum curve speed {min_speed} m/s"
    )]
    CurveTooTight {
        /// Station of the tightest point, m.
        station: f64,
        /// Its radius, m.
        radius: f64,
        /// Largest speed there, m/s.
        max_speed: f64,
        /// The minimum curve speed, m/s.
        min_speed: f64,
    },
    /// The initial speed exceeds what the start allows or what can be braked for what follows.
    #[error(
        "initial speed {initial_speed:.3} m/s is too high: at most {max_speed:.3} m/s can be braked for the limits ahead"
    )]
    InitialSpeedTooHigh {
        /// Requested initial speed, m/s.
        initial_speed: f64,
        /// Largest feasible initial speed, m/s.
        max_speed: f64,
    },
    /// The final speed cannot be reached in the remaining length.
    #[error(
        "final speed {final_speed:.3} m/s is unreachable: at most {reachable:.3} m/s can be reached at the end station {station:.3} m"
    )]
    FinalSpeedUnreachable {
        /// Requested final speed, m/s.
        final_speed: f64,
        /// Reachable speed at the end, m/s.
        reachable: f64,
        /// End station, m.
        station: f64,
    },
    /// The deceleration start station is not on the path.
    #[error(
        "deceleration start station {station:.3} m is outside the path [{start:.3}, {end:.3}] m"
    )]
    DecelStartOutside {
        /// The station, m.
        station: f64,
        /// Path start, m.
        start: f64,
        /// Path end, m.
        end: f64,
    },
    /// Decelerating from the given station to the final speed needs more than the limit.
    #[error(
        "decelerating from station {station:.3} m to {final_speed:.3} m/s at the end needs {needed:.3} m/s², more than the limit {limit} m/s²"
    )]
    DecelTooStrong {
        /// Deceleration start station, m.
        station: f64,
        /// Final speed, m/s.
        final_speed: f64,
        /// Needed deceleration, m/s².
        needed: f64,
        /// The limit, m/s².
        limit: f64,
    },
    /// The noise's own acceleration or jerk leaves no room within the limits.
    #[error(
        "speed noise (amplitude {amplitude}, correlation time {correlation_time_s} s) needs {needed:.3} of the {limit} {what} limit: lower the amplitude or lengthen the correlation time"
    )]
    NoiseTooStrong {
        /// Noise amplitude.
        amplitude: f64,
        /// Correlation time, s.
        correlation_time_s: f64,
        /// `"acceleration"` or `"jerk"`.
        what: &'static str,
        /// What the noise alone needs.
        needed: f64,
        /// The limit.
        limit: f64,
    },
    /// The target would come to rest before the end of the path.
    #[error("the target stops at station {station:.3} m before the end of the path")]
    Stalled {
        /// Station, m.
        station: f64,
    },
    /// A recorded sample has no foot point on the path.
    #[error("recorded sample {index} at ({x:.3}, {y:.3}) m does not project onto the path")]
    OffPath {
        /// 0-based sample index.
        index: usize,
        /// East, m.
        x: f64,
        /// North, m.
        y: f64,
    },
    /// A setting would make the plan hold more points than its limit
    /// ([`PlanSettings::max_samples`](super::PlanSettings::max_samples)): checked from the
    /// path's length or the profile's duration before anything is allocated.
    #[error(
        "`{setting}` = {value} {unit} on {extent:.3} {extent_unit} gives {count:.4e} {what}, more than the limit of {limit} (max_samples, the command line's --max-samples)"
    )]
    TooManySamples {
        /// The scenario key of the setting that sizes the allocation (`sampling.dt`,
        /// `sampling.spacing`, `profile.grid_step`).
        setting: &'static str,
        /// Its value, in `unit`.
        value: f64,
        /// Its unit (`s` or `m`).
        unit: &'static str,
        /// The length (m) or duration (s) it divides.
        extent: f64,
        /// `m` or `s`.
        extent_unit: &'static str,
        /// What would be held: `samples` or `grid nodes`.
        what: &'static str,
        /// How many, estimated before allocating.
        count: f64,
        /// The limit.
        limit: u64,
    },
    /// The samples do not form a valid trajectory (a bug if it ever happens).
    #[error("planned samples are not a valid trajectory: {0}")]
    Trajectory(#[from] TrajectoryError),
}
