//! Vehicle models: kinematic and dynamic single-track ("bicycle") models with actuator
//! dynamics, integrated by fixed-step RK4 with sub-steps.
//!
//! - [`VehicleParams`] holds the physical and actuator parameters; [`VehicleParams::preset`]
//!   returns the named, sourced sets (`default`, `bmw320i`, `lincoln-mkz`, `ideal`).
//! - [`Vehicle`] is the plant: state ([`VehicleState`]), commands in, RK4 sub-steps out.
//!   Commands pass through a pure delay, then a first-order lag (and for steering a rate and an
//!   angle limit), so the plant is *not* the controller's ideal point mass.
//! - [`TyreModel`] chooses linear or saturating (Fiala) tyres; [`axle_loads`] shifts the
//!   axle loads with the acceleration when the centre of gravity has a height.
//! - [`sensor::Localisation`] adds seeded position/heading noise and latency to what a
//!   controller sees (off by default; on in the `real-vehicle` profile).
//!
//! Coordinates: local ENU, `x` east, `y` north, yaw counter-clockwise from east; body speeds
//! `vx` (forward) and `vy` (left) at the centre of gravity.

mod braking;
mod model;
mod params;
pub mod sensor;
mod tyre;

pub use braking::BrakingResponse;
pub use model::{Commands, ModelKind, Vehicle, VehicleState, grade_decel_mps2};
pub use params::{G, PRESET_NAMES, ParamError, VehicleParams};
pub use sensor::{Localisation, LocalisationSettings, Measured};
pub use tyre::{TyreModel, axle_loads, fiala_force, lateral_mu};
