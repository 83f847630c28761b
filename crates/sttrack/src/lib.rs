//! # sttrack — spatiotemporal trajectory tracking
//!
//! Pure computation, no file I/O, no threads. Frame: local East-North-Up metres, `x` east, `y`
//! north, heading in radians counter-clockwise from east. Errors are *actual minus target*;
//! lead (ahead in time along the target's direction) is positive, left of the target is
//! positive.
//!
//! Data flows one way: road → target trajectory → closed loop (vehicle + controller) → actual
//! trajectory → [`judgement`] → [`metrics`] → figures and reports.
//!
//! | module | job |
//! |---|---|
//! | [`time`], [`angle`] | integer-nanosecond time stamps, exact decimal printing; angle wrapping |
//! | [`road`] | [`road::Alignment`]: lines, arcs, clothoids, OpenDRIVE polynomials, offsets, routes, projection; point fits |
//! | [`trajectory`] | time-indexed [`Trajectory`] with Hermite interpolation |
//! | [`planning`] | speed profiles on a road (look-ahead, jerk limit, seeded noise) sampled into targets |
//! | [`vehicle`] | vehicle parameters and presets, the single-track plant with actuators, localisation |
//! | [`control`] | LQR (own DARE solver), Stanley, pure pursuit, dual PID, the eq. 7 compensation |
//! | [`closed_loop`] | the one loop that steps plant and controller along a target |
//! | [`judgement`], [`metrics`] | the paper's lead–lag judgement and error statistics |
//! | [`sweep`] | the grid language and case seeds of parameter sweeps |
//! | [`merging`] | safe spatiotemporal distances, merge checks and slot planning, the coordinator |
//!
//! The main use: a target on a road, judged against what a vehicle did. Here the "vehicle"
//! drove the target's path 1 m ahead of it and 0.3 m to its left:
//!
//! ```
//! use sttrack::planning::{plan, PlanSettings, Sampling};
//! use sttrack::road::{Alignment, ElementSpec};
//! use sttrack::judgement::{evaluate, JudgementSettings};
//! use sttrack::metrics::Summary;
//! use sttrack::Trajectory;
//!
//! let road = Alignment::from_elements(0.0, 0.0, 0.0, 0.0, &[ElementSpec::Line { length: 200.0 }]).unwrap();
//! let v = 20.0;
//! let settings = PlanSettings { initial_speed: v, desired_speed: v, final_speed: v, ..PlanSettings::default() };
//! let target = plan(&road, &settings, Sampling::Time { dt: 0.1 }).unwrap();
//! let ahead: Vec<_> = target.samples().iter().map(|s| {
//!     let mut a = *s;
//!     a.x += 1.0; // east = along the road: a lead
//!     a.y += 0.3; // north = left of an eastbound target
//!     a
//! }).collect();
//! let actual = Trajectory::new(target.epoch(), ahead).unwrap();
//! let ev = evaluate(&target, &actual, &JudgementSettings::default());
//! let s = Summary::from_deviations(&ev.deviations);
//! assert!((s.lead_lag.unwrap().mean - 1.0).abs() < 1e-9);
//! assert!((s.lateral.unwrap().mean - 0.3).abs() < 1e-9);
//! // 1 m at 20 m/s is 50 ms early
//! assert!((s.lead_lag_time.unwrap().mean - 0.05).abs() < 1e-9);
//! ```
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
