//! # sttrack — spatiotemporal trajectory tracking
//!
//! Pure computation, no file I/O. Frame: local East-North-Up metres, `x` east, `y` north,
//! heading in radians counter-clockwise from east. Errors are *actual minus target*; lead
//! (ahead in time along the target's direction) is positive, left of the target is positive.
//!
//! Data flows one way: road → target trajectory → closed loop (vehicle + controller) → actual
//! trajectory → [`judgement`] → [`metrics`] → figures and reports.
#![warn(missing_docs, clippy::unwrap_used, clippy::expect_used)]

pub mod angle;
pub mod closed_loop;
pub mod control;
pub mod judgement;
pub mod merging;
pub mod metrics;
pub mod planning;
pub mod road;
pub mod sweep;
pub mod time;
pub mod trajectory;
pub mod vehicle;

pub use judgement::{Deviation, JudgementSettings, LateralClass, LongitudinalClass};
pub use time::Timestamp;
pub use trajectory::{Sample, State, Trajectory, TrajectoryError};
