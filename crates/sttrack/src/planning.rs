//! Target trajectories: speed profiles on a reference path and their time parameterisation.
//!
//! [`plan`] turns a [`ReferencePath`](crate::road::ReferencePath) and [`PlanSettings`] into a
//! time-indexed target [`Trajectory`](crate::trajectory::Trajectory), the way the paper builds its expressway target: accelerate from the initial
//! speed to the desired speed, hold it (slowing for curves so that the lateral acceleration
//! `v²·|κ|` stays below its limit, and braking *before* each curve), decelerate towards the end,
//! and superimpose a seeded, band-limited relative speed error (2 % in the paper).
//!
//! # Method
//!
//! The profile lives on a uniform station grid (spacing [`PlanSettings::grid_step_m`], default
//! 0.5 m, adjusted so that the last node is the path's end) as `u = v²/2`, piecewise linear in
//! the station: inside each cell the acceleration `a = du/ds` is constant, so the motion is exact
//! constant-acceleration kinematics and distance equals `∫ v dt` to rounding.
//!
//! 1. Envelope: `u ≤ min(v_des², a_lat/|κ|)/2` at every node (curvature taken as the largest of
//!    the node and its neighbours, which bounds it over the whole cell for lines, arcs and
//!    clothoids); a forward pass (`u_{i+1} ≤ u_i + a_acc·h`) from the initial speed and a backward
//!    pass (`u_i ≤ u_{i+1} + a_dec·h`) from the final speed give the fastest acceleration-limited
//!    profile — the backward pass is the look-ahead that brakes before curves and the end.
//! 2. Jerk: a jerk-limited tracker runs backwards from the end and then forwards from the start,
//!    each time choosing the largest acceleration whose change from the previous cell stays within
//!    `j·Δt` (Δt bounded below from the node speed) and from which a jerk-limited emergency brake still stays
//!    under the envelope. The forward run starts with zero acceleration and, riding the backward
//!    run's profile, reaches the final speed at the end.
//! 3. Noise: `v ← v·(1 + ε(s))` with ε a uniform cubic B-spline whose control points are seeded
//!    ChaCha8 draws in `[-amplitude, amplitude]`, spaced `v_des·τ_c` metres apart (τ_c the
//!    correlation time). ε and its first two derivatives vanish at both ends, so the initial and
//!    final speeds are exact. The limits used in steps 1–2 are reduced by the noise's measured
//!    derivative bounds so that the noisy profile's acceleration and jerk stay within the limits;
//!    only speed and lateral acceleration may exceed theirs, by at most the amplitude.
//! 4. Sampling at a fixed time step (times `k·dt` by [`step_time`](crate::time::step_time), plus the end point) or a fixed
//!    spacing: the station of each sample follows from the cell's kinematics and `x, y, heading,
//!    curvature` from [`ReferencePath::pose_at`](crate::road::ReferencePath::pose_at) at that station, so positions never drift from
//!    the stations.
//!
//! "Jerk" is discrete: the acceleration of consecutive cells differs by at most `j` times the
//! time between the cells' centres.

mod envelope;
mod error;
mod jerk;
mod noise;
mod profile;
mod sample;
mod settings;
pub mod vehicle_limits;

pub use error::PlanError;
pub use profile::{ProfilePoint, SpeedProfile};
pub use sample::{plan, resample_recorded, sample};
pub use settings::{
    DEFAULT_MAX_SAMPLES, DecelStart, MAX_SPEED_MPS, PlanSettings, SampleEstimate, Sampling,
    SpeedNoise, SpeedZone,
};

#[cfg(test)]
mod tests;
