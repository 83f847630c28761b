//! One entry point for every trajectory file sttrack reads: trajectory CSV, ROS 2 MCAP logs
//! (`.mcap`), CommonRoad scenarios (`.xml` whose root is `<commonRoad>`, one obstacle) and SUMO
//! FCD output (`.xml` whose root is `<fcd-export>`, one vehicle).

use crate::commonroad::{CommonRoad, is_commonroad};
use crate::mcap_log::{McapError, read_mcap_trajectory};
use crate::road::RoadError;
use crate::sumo_fcd::{FcdError, fcd_vehicle_ids, is_fcd, parse_fcd};
use crate::trajectory_csv::{self, CsvError, CsvOptions, GeoOrigin, HeadingColumn};
use std::path::Path;
use sttrack::Trajectory;
use thiserror::Error;

/// Why one input trajectory could not be read.
#[derive(Debug, Error)]
pub enum InputError {
    /// A CSV file.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// An MCAP log.
    #[error(transparent)]
    Mcap(#[from] McapError),
    /// A CommonRoad scenario (malformed, or no such obstacle, or an uncertain one).
    #[error(transparent)]
    CommonRoad(#[from] RoadError),
    /// A CommonRoad scenario without an obstacle chosen.
    #[error(
        "{file}: a CommonRoad scenario: choose an obstacle with {option} ID (dynamic obstacles: {ids})"
    )]
    NeedsObstacle {
        /// File.
        file: String,
        /// The command-line option that chooses it.
        option: &'static str,
        /// The obstacles with a trajectory.
        ids: String,
    },
    /// An obstacle chosen for a file that is not a CommonRoad scenario.
    #[error("{file}: {option} is only for CommonRoad scenarios (.xml with a <commonRoad> root)")]
    NotCommonRoad {
        /// File.
        file: String,
        /// The option given.
        option: &'static str,
    },
    /// A SUMO FCD file.
    #[error(transparent)]
    Fcd(#[from] FcdError),
    /// A SUMO FCD file without a vehicle chosen.
    #[error("{file}: SUMO FCD output: choose a vehicle with {option} ID (vehicles: {ids})")]
    NeedsVehicle {
        /// File.
        file: String,
        /// The command-line option that chooses it.
        option: &'static str,
        /// The first vehicle ids of the file.
        ids: String,
    },
    /// A vehicle chosen for a file that is not SUMO FCD output.
    #[error("{file}: {option} is only for SUMO FCD output (.xml with an <fcd-export> root)")]
    NotFcd {
        /// File.
        file: String,
        /// The option given.
        option: &'static str,
    },
    /// Latitude/longitude input that cannot be placed in the other file's ENU frame.
    #[error(
        "{0}: latitude/longitude positions need the ENU origin of the target's x/y frame: give --origin LAT,LON[,H]"
    )]
    NeedsOrigin(String),
}

/// Which trajectory of a file to read, beyond the CSV options.
#[derive(Debug, Clone, Default)]
pub struct Source<'a> {
    /// MCAP topic (default: the first Odometry topic, else the first NavSatFix topic).
    pub topic: Option<&'a str>,
    /// CommonRoad obstacle id (required for a CommonRoad file).
    pub obstacle: Option<&'a str>,
    /// Name of the option that chooses the obstacle, for messages (`--obstacle`).
    pub obstacle_option: &'static str,
    /// SUMO vehicle id (required for an FCD file).
    pub vehicle: Option<&'a str>,
    /// Name of the option that chooses the vehicle, for messages (`--target-vehicle`).
    pub vehicle_option: &'static str,
    /// SUMO's network offset (`netOffset` of the `.net.xml`, m) subtracted from FCD positions,
    /// which puts them in the scenario's frame; `[0, 0]` leaves SUMO's frame.
    pub fcd_offset_m: [f64; 2],
}

/// Whether a path names a ROS 2 MCAP log (by its extension).
pub fn is_mcap(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

/// Whether a path is an `.xml` file (a CommonRoad candidate).
pub fn is_xml(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
}

/// Reads one trajectory: (trajectory, the ENU origin used if positions were geodetic).
pub fn read_trajectory_file(
    path: &Path,
    src: &Source,
    csv: &CsvOptions,
) -> Result<(Trajectory, Option<GeoOrigin>), InputError> {
    read_input(path, src, csv).map(|r| (r.trajectory, r.origin))
}

/// One trajectory as read by [`read_input`], with what of its file it is.
#[derive(Debug, Clone)]
pub struct InputTrajectory {
    /// The trajectory.
    pub trajectory: Trajectory,
    /// The ENU origin used if positions were geodetic.
    pub origin: Option<GeoOrigin>,
    /// Which trajectory of the file it is: `obstacle ID` (CommonRoad), `vehicle ID` (SUMO
    /// FCD), `topic NAME` (MCAP, the topic chosen by default too); `None` for a CSV file,
    /// which holds one.
    pub selection: Option<String>,
    /// A CSV file's heading column: the unit taken and why (`None` for other formats).
    pub heading: Option<HeadingColumn>,
}

/// [`read_trajectory_file`], naming the obstacle, vehicle or topic that was read.
pub fn read_input(
    path: &Path,
    src: &Source,
    csv: &CsvOptions,
) -> Result<InputTrajectory, InputError> {
    let file = path.display().to_string();
    let chosen = |trajectory, origin, selection: String| InputTrajectory {
        heading: None,
        trajectory,
        origin,
        selection: Some(selection),
    };
    if is_mcap(path) {
        let (t, info) = read_mcap_trajectory(path, src.topic, csv.origin)?;
        return Ok(chosen(t, info.origin, format!("topic {}", info.topic)));
    }
    if is_xml(path) {
        let bytes = std::fs::read(path).map_err(|cause| RoadError::Io {
            file: file.clone(),
            cause,
        })?;
        let text = crate::road::decode_text(&bytes);
        if is_fcd(&text) {
            if src.obstacle.is_some() {
                return Err(InputError::NotCommonRoad {
                    file,
                    option: src.obstacle_option,
                });
            }
            let Some(id) = src.vehicle else {
                return Err(InputError::NeedsVehicle {
                    file,
                    option: src.vehicle_option,
                    ids: fcd_vehicle_ids(&text, 20).join(", "),
                });
            };
            let t = parse_fcd(&text, path, id, src.fcd_offset_m)?;
            return Ok(chosen(t, None, format!("vehicle {id}")));
        }
        if is_commonroad(&text) {
            let cr = CommonRoad::parse(&text, &file)?;
            let Some(id) = src.obstacle else {
                return Err(InputError::NeedsObstacle {
                    file,
                    option: src.obstacle_option,
                    ids: cr.dynamic_ids(),
                });
            };
            let t = cr.obstacle_trajectory(id)?;
            return Ok(chosen(t, None, format!("obstacle {id}")));
        }
    }
    if src.obstacle.is_some() {
        return Err(InputError::NotCommonRoad {
            file,
            option: src.obstacle_option,
        });
    }
    if src.vehicle.is_some() {
        return Err(InputError::NotFcd {
            file,
            option: src.vehicle_option,
        });
    }
    let (trajectory, info) = trajectory_csv::read_trajectory(path, csv)?;
    Ok(InputTrajectory {
        trajectory,
        origin: info.origin,
        selection: None,
        heading: info.heading,
    })
}
