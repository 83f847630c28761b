//! SUMO co-simulation for sttrack.
//!
//! - [`locate`]: finding `sumo` and `netconvert` (`--sumo`, `SUMO_HOME`, `PATH`).
//! - [`traci`]: a small TraCI client (TCP on 127.0.0.1 only).
//! - [`process`]: the SUMO process and its connection.
//! - [`net`] / [`network`]: reading SUMO networks; converting the scenario's OpenDRIVE file,
//!   extending it along the scenario's mainline and matching its lanes.
//! - [`cosim`]: the co-simulation loop; [`measure`]: merge gaps and PET; [`outputs`]: SUMO's
//!   own output files; [`demand`]: the route file.
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod cosim;
pub mod demand;
pub mod locate;
pub mod measure;
pub mod net;
pub mod network;
pub mod outputs;
pub mod process;
pub mod report;
pub mod setup;
pub mod traci;
