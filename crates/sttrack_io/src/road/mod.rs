//! Road importers: PI tables (.JD), element lists (.ICD), LandXML, OpenDRIVE and recorded path
//! CSV. Every importer returns a [`sttrack::road::Alignment`] in the local ENU frame (x east,
//! y north, heading counter-clockwise from east); Chinese survey coordinates (X north, Y east,
//! azimuth clockwise from north) are converted on input.
//!
//! ```
//! use sttrack::road::ReferencePath;
//! use sttrack_io::road::{parse_road, RoadOptions};
//! let icd = "100.0\n1000.0, 2000.0, 0.0\n1, 50.0\n2, 100.0, 30.0, 1\n0, 0, 0\n";
//! let road = parse_road(icd.as_bytes(), "demo.ICD", &RoadOptions::default()).unwrap();
//! assert_eq!(road.start_station(), 100.0);
//! // azimuth 0 = north: the road starts heading north (ENU heading π/2) at x = 2000 (east)
//! let p = road.pose_at(150.0);
//! assert!((p.x - 2000.0).abs() < 1e-9 && (p.y - 1050.0).abs() < 1e-9);
//! assert!(p.curvature < 0.0); // a right turn
//! ```

pub(crate) mod csv_path;
mod icd;
mod jd;
mod landxml;
mod sqx;
mod stakeout;
mod tables;
mod text;
pub(crate) mod xml;
mod xodr;

pub use csv_path::{CsvPathOptions, fit_path, fit_path_report};
pub use jd::{CurveRow, PiTable, parse_jd_table};
pub use sqx::{VerticalProfile, parse_sqx};
pub use stakeout::{
    STAKEOUT_MERGE_M, StakeoutError, boundary_curvatures, checked_stakeout_stations, stakeout_csv,
    stakeout_stations,
};
pub use tables::{
    TableError, curve_table_csv, curve_table_json, element_table_csv, element_table_json,
};
pub use text::{decode_text, format_station, parse_station};
pub use xodr::{
    FollowedRoute, LaneInfo, MAX_REACHABLE_ROUTES, MAX_ROUTE_ROADS, OpenDrive, ReachableRoute,
    ReachableRoutes, RoadInfo, RouteBranch, RouteOption, RouteStep, describe_branch,
    describe_steps,
};

use std::path::Path;
use sttrack::road::{Alignment, AlignmentError, ReferencePath};
use thiserror::Error;

/// A road file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RoadFormat {
    /// HintCAD / EICAD PI file (`.JD`).
    Jd,
    /// Element list (`.ICD`).
    Icd,
    /// LandXML 1.2 `<Alignment>` (`.xml`, `.landxml`).
    LandXml,
    /// OpenDRIVE 1.4–1.8 (`.xodr`).
    Xodr,
    /// Recorded path CSV (`x, y` or `latitude, longitude` columns).
    Csv,
    /// CommonRoad scenario (`.xml` whose root is `<commonRoad>`): a lanelet or a route of
    /// lanelets (see [`crate::commonroad`]).
    #[serde(rename = "commonroad")]
    CommonRoad,
}

impl RoadFormat {
    /// Guesses the format from a file name's extension (case-insensitive).
    pub fn from_name(name: &str) -> Option<RoadFormat> {
        let ext = Path::new(name).extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "jd" => Some(RoadFormat::Jd),
            "icd" => Some(RoadFormat::Icd),
            "xml" | "landxml" => Some(RoadFormat::LandXml),
            "xodr" => Some(RoadFormat::Xodr),
            "csv" | "txt" => Some(RoadFormat::Csv),
            _ => None,
        }
    }

    /// Parses `jd`, `icd`, `landxml`, `xodr`, `csv` or `commonroad`.
    pub fn parse(s: &str) -> Option<RoadFormat> {
        match s.to_ascii_lowercase().as_str() {
            "jd" => Some(RoadFormat::Jd),
            "icd" => Some(RoadFormat::Icd),
            "landxml" | "xml" => Some(RoadFormat::LandXml),
            "xodr" | "opendrive" => Some(RoadFormat::Xodr),
            "csv" => Some(RoadFormat::Csv),
            "commonroad" => Some(RoadFormat::CommonRoad),
            _ => None,
        }
    }
}

/// What to take from a road file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoadOptions {
    /// Format; guessed from the file extension when `None`.
    pub format: Option<RoadFormat>,
    /// OpenDRIVE road id, LandXML alignment name (default: the first one) or CommonRoad
    /// lanelet id (that one lanelet).
    pub road: Option<String>,
    /// OpenDRIVE lane id (positive left, negative right) whose centre line to follow; `None`
    /// is the reference line.
    pub lane: Option<i32>,
    /// OpenDRIVE route: road ids in travel order (with `lane` the lane on the first road);
    /// CommonRoad route: lanelet ids, each a successor of the one before (one id follows the
    /// unique successors).
    pub route: Option<Vec<String>>,
    /// Keep only the stretch from this station, m.
    pub from_station: Option<f64>,
    /// Keep only the stretch up to this station, m.
    pub to_station: Option<f64>,
}

/// Why a road could not be read.
#[derive(Debug, Error)]
pub enum RoadError {
    /// The file could not be read.
    #[error("{file}: {cause}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        cause: std::io::Error,
    },
    /// The format is neither given nor recognisable from the extension.
    #[error(
        "{file}: unknown road format (give --road-format jd|icd|landxml|xodr|csv|commonroad, or `road.format` in a scenario)"
    )]
    UnknownFormat {
        /// The file.
        file: String,
    },
    /// An `.SQX` file given as the road: it holds only a vertical profile.
    #[error(
        "{file}: an .SQX file is a vertical profile, not a road; give the .JD or .ICD file of the same name beside it (its .SQX is read with it)"
    )]
    VerticalProfileOnly {
        /// The file.
        file: String,
    },
    /// A malformed line of a text format.
    #[error("{file}:{line}: {message}")]
    Line {
        /// The file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What was wrong and what was expected.
        message: String,
    },
    /// A malformed or missing XML element or attribute.
    #[error("{file}: {path}: {message}")]
    Xml {
        /// The file.
        file: String,
        /// XML path of the element (for example `/OpenDRIVE/road[@id='3']/planView/geometry[2]`).
        path: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// An inconsistent PI table (overlapping curves, spirals too long, …).
    #[error("{file}: JD{pi}: {message}")]
    Pi {
        /// The file.
        file: String,
        /// PI number (JD1 is the first PI after the start point).
        pi: usize,
        /// What is inconsistent.
        message: String,
    },
    /// A road, lane or route that does not exist or does not connect.
    #[error("{file}: {message}")]
    NotFound {
        /// The file.
        file: String,
        /// What was asked for and what exists.
        message: String,
    },
    /// An option that does not apply to the file's format (`closed` on anything but a
    /// path CSV or a CommonRoad lanelet centre line).
    #[error("{file}: {message}")]
    NotApplicable {
        /// The file.
        file: String,
        /// The option, the format and what to do.
        message: String,
    },
    /// The elements do not form a valid alignment.
    #[error("{file}: {cause}")]
    Geometry {
        /// The file.
        file: String,
        /// The cause.
        cause: AlignmentError,
    },
}

/// Reads a road file (see [`parse_road`]).
pub fn load_road(path: &Path, opts: &RoadOptions) -> Result<Alignment, RoadError> {
    Ok(load_road_with(path, opts, &CsvPathOptions::default())?.alignment)
}

/// A road as read, with what was noticed on the way.
#[derive(Debug, Clone)]
pub struct LoadedRoad {
    /// The road.
    pub alignment: Alignment,
    /// Lines worth showing the user: the route a followed route took, fit warnings of a
    /// path CSV (a fit straying more than 0.5 m, points reversing).
    pub notes: Vec<String>,
}

/// Reads a road file with path-CSV options (see [`parse_road_with`]). A `.JD` or `.ICD` file
/// with an `.SQX` of the same stem beside it gets that vertical profile (see [`parse_sqx`]).
pub fn load_road_with(
    path: &Path,
    opts: &RoadOptions,
    path_opts: &CsvPathOptions,
) -> Result<LoadedRoad, RoadError> {
    let name = path.display().to_string();
    let read = |p: &Path, name: &str| {
        std::fs::read(p).map_err(|cause| RoadError::Io {
            file: name.to_string(),
            cause,
        })
    };
    let bytes = read(path, &name)?;
    let (mut a, format, mut notes) = parse_uncut(&bytes, &name, opts, path_opts)?;
    let pi_file = matches!(format, RoadFormat::Jd | RoadFormat::Icd);
    if let Some(sqx) = sibling_sqx(path).filter(|_| pi_file) {
        let sqx_name = sqx.display().to_string();
        let v = sqx::parse_sqx(&decode_text(&read(&sqx, &sqx_name)?), &sqx_name)?;
        a = a
            .with_elevation(v.profile)
            .map_err(geometry_err(&sqx_name))?;
        notes.push(format!(
            "{sqx_name}: vertical profile of {} PVIs, grades {:+.2} % to {:+.2} %",
            v.pvis,
            100.0 * v.grade_range.0,
            100.0 * v.grade_range.1
        ));
    }
    Ok(LoadedRoad {
        alignment: cut(a, &name, opts)?,
        notes,
    })
}

/// The `.SQX` vertical profile beside a `.JD`/`.ICD` file (same stem, extension in either
/// case), if there is one.
fn sibling_sqx(path: &Path) -> Option<std::path::PathBuf> {
    ["SQX", "sqx"]
        .iter()
        .map(|ext| path.with_extension(ext))
        .find(|p| p.is_file())
}

/// Parses road data `text_bytes` (UTF-8 or GBK) named `name` (used for error messages and, when
/// `opts.format` is `None`, for the format guess) into an alignment, cut to
/// `opts.from_station..opts.to_station` if given.
pub fn parse_road(
    text_bytes: &[u8],
    name: &str,
    opts: &RoadOptions,
) -> Result<Alignment, RoadError> {
    Ok(parse_road_with(text_bytes, name, opts, &CsvPathOptions::default())?.alignment)
}

/// The format of a file: `opts.format`, else from the name; an `.xml` whose root is
/// `<commonRoad>` is CommonRoad, not LandXML.
fn detect_format(text: &str, name: &str, opts: &RoadOptions) -> Result<RoadFormat, RoadError> {
    if let Some(f) = opts.format {
        return Ok(f);
    }
    match RoadFormat::from_name(name) {
        Some(RoadFormat::LandXml) if crate::commonroad::is_commonroad(text) => {
            Ok(RoadFormat::CommonRoad)
        }
        Some(f) => Ok(f),
        None if Path::new(name)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("sqx")) =>
        {
            Err(RoadError::VerticalProfileOnly {
                file: name.to_string(),
            })
        }
        None => Err(RoadError::UnknownFormat {
            file: name.to_string(),
        }),
    }
}

/// [`parse_road`] with path-CSV options (length unit, fit), reporting notes.
pub fn parse_road_with(
    text_bytes: &[u8],
    name: &str,
    opts: &RoadOptions,
    path_opts: &CsvPathOptions,
) -> Result<LoadedRoad, RoadError> {
    let (a, _, notes) = parse_uncut(text_bytes, name, opts, path_opts)?;
    Ok(LoadedRoad {
        alignment: cut(a, name, opts)?,
        notes,
    })
}

/// The road of `text_bytes` before the station cut, its format and the notes.
fn parse_uncut(
    text_bytes: &[u8],
    name: &str,
    opts: &RoadOptions,
    path_opts: &CsvPathOptions,
) -> Result<(Alignment, RoadFormat, Vec<String>), RoadError> {
    let text = decode_text(text_bytes);
    let format = detect_format(&text, name, opts)?;
    check_closed(format, name, path_opts)?;
    let mut notes = Vec::new();
    let a = match format {
        RoadFormat::Jd => jd::parse_jd_table(&text, name)?.alignment(name)?,
        RoadFormat::Icd => icd::parse_icd(&text, name)?,
        RoadFormat::LandXml => landxml::parse_landxml(&text, name, opts.road.as_deref())?,
        RoadFormat::Xodr => {
            let od = OpenDrive::parse(&text, name)?;
            let (a, route) = od.alignment_with_notes(opts)?;
            notes.extend(route);
            a
        }
        RoadFormat::Csv => {
            let (a, report) = csv_path::fit_path_report(&text, name, path_opts)?;
            notes.extend(
                report
                    .warnings()
                    .into_iter()
                    .map(|w| format!("{name}: {w}")),
            );
            a
        }
        RoadFormat::CommonRoad => {
            let (a, route) = commonroad_road(&text, name, opts, path_opts)?;
            notes.extend(route);
            a
        }
    };
    Ok((a, format, notes))
}

/// `closed` makes the fit of points periodic: it applies to a path CSV and to the fitted
/// centre line of a CommonRoad lanelet route, and is refused for the formats whose geometry is
/// given (`.JD`, `.ICD`, LandXML, OpenDRIVE), where it would be ignored.
fn check_closed(
    format: RoadFormat,
    name: &str,
    path_opts: &CsvPathOptions,
) -> Result<(), RoadError> {
    let what = match format {
        RoadFormat::Csv | RoadFormat::CommonRoad => return Ok(()),
        _ if !path_opts.fit.closed => return Ok(()),
        RoadFormat::Jd => "a .JD PI table",
        RoadFormat::Icd => "an .ICD element list",
        RoadFormat::LandXml => "a LandXML alignment",
        RoadFormat::Xodr => "an OpenDRIVE road",
    };
    Err(RoadError::NotApplicable {
        file: name.to_string(),
        message: format!(
            "`closed` (--closed, [road] closed) applies to path CSV files and CommonRoad lanelets only, whose points are fitted; {what} gives its geometry and is not fitted: leave `closed` out"
        ),
    })
}

/// The lanelet (`opts.road`) or lanelet route (`opts.route`) of a CommonRoad scenario.
fn commonroad_road(
    text: &str,
    name: &str,
    opts: &RoadOptions,
    path_opts: &CsvPathOptions,
) -> Result<(Alignment, Option<String>), RoadError> {
    let cr = crate::commonroad::CommonRoad::parse(text, name)?;
    let (ids, follow) = match (&opts.road, &opts.route) {
        (Some(id), None) => (vec![id.clone()], false),
        (None, Some(route)) => (route.clone(), true),
        _ => {
            let ids: Vec<&str> = cr.lanelets.iter().map(|l| l.id.as_str()).collect();
            return Err(RoadError::NotFound {
                file: name.to_string(),
                message: format!(
                    "a CommonRoad scenario needs one lanelet (--road-id ID, `road.road` in a scenario) or a route of lanelets (--route ID,ID,..., `road.route`); lanelets: {}",
                    ids.join(", ")
                ),
            });
        }
    };
    let (a, route) = cr.route_alignment(&ids, follow, &path_opts.fit)?;
    Ok((a, follow.then(|| route.describe())))
}

fn cut(a: Alignment, name: &str, opts: &RoadOptions) -> Result<Alignment, RoadError> {
    if opts.from_station.is_none() && opts.to_station.is_none() {
        return Ok(a);
    }
    let from = opts.from_station.unwrap_or(a.start_station());
    let to = opts.to_station.unwrap_or(a.end_station());
    a.sub(from, to).map_err(|cause| RoadError::Geometry {
        file: name.to_string(),
        cause,
    })
}

pub(crate) fn geometry_err(name: &str) -> impl FnOnce(AlignmentError) -> RoadError + '_ {
    move |cause| RoadError::Geometry {
        file: name.to_string(),
        cause,
    }
}
