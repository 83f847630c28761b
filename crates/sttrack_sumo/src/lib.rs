//! SUMO co-simulation for sttrack.
//!
//! - [`locate`]: finding `sumo` and `netconvert` (`--sumo`, `SUMO_HOME`, `PATH`).
//! - [`traci`]: a small TraCI client (TCP on 127.0.0.1 only).
//! - [`process`]: the SUMO process and its connection.
//! - [`net`] / [`network`] / [`convert`]: reading SUMO networks; converting the scenario's
//!   OpenDRIVE file (netconvert's reasons when it fails), extending it along the scenario's
//!   mainline and matching its lanes.
//! - [`compare`]: runs read back and compared by strategy and demand.
//! - [`cosim`]: the co-simulation loop; [`measure`]: merge gaps and PET; [`outputs`]: SUMO's
//!   own output files; [`demand`]: the route file.
//!
//! The network half of the main use — a SUMO network read back into the scenario's ENU frame
//! (SUMO x, y = ENU + `netOffset`):
//!
//! ```
//! use sttrack_sumo::net::parse_network;
//! let xml = r#"<net version="1.20">
//!   <location netOffset="100.00,-20.00" convBoundary="0,0,50,0" origBoundary="0,0,50,0" projParameter="!"/>
//!   <edge id="main" from="a" to="b">
//!     <lane id="main_0" index="0" speed="27.78" length="50.00" width="3.20" shape="100.00,-20.00 150.00,-20.00"/>
//!   </edge>
//! </net>"#;
//! let net = parse_network(xml, "tiny.net.xml".as_ref()).unwrap();
//! let lane = &net.lanes["main_0"];
//! assert_eq!(lane.shape, vec![[0.0, 0.0], [50.0, 0.0]]);
//! assert_eq!((lane.length_m, lane.index), (50.0, 0));
//! ```
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used)]

pub mod compare;
pub mod convert;
pub mod cosim;
pub mod demand;
pub mod locate;
pub mod measure;
pub mod net;
pub mod network;
pub mod outputs;
pub mod process;
pub mod report;
pub mod routecheck;
pub mod setup;
pub mod traci;
