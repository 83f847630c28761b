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

mod csv_path;
mod icd;
mod jd;
mod landxml;
mod stakeout;
mod text;
mod xml;
mod xodr;

pub use csv_path::{CsvPathOptions, fit_path};
pub use jd::{CurveRow, PiTable, parse_jd_table};
pub use stakeout::{stakeout_csv, stakeout_stations};
pub use text::{decode_text, format_station, parse_station};
pub use xodr::{LaneInfo, OpenDrive, RoadInfo, RouteStep};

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

    /// Parses `jd`, `icd`, `landxml`, `xodr` or `csv`.
    pub fn parse(s: &str) -> Option<RoadFormat> {
        match s.to_ascii_lowercase().as_str() {
            "jd" => Some(RoadFormat::Jd),
            "icd" => Some(RoadFormat::Icd),
            "landxml" | "xml" => Some(RoadFormat::LandXml),
            "xodr" | "opendrive" => Some(RoadFormat::Xodr),
            "csv" => Some(RoadFormat::Csv),
            _ => None,
        }
    }
}

/// What to take from a road file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RoadOptions {
    /// Format; guessed from the file extension when `None`.
    pub format: Option<RoadFormat>,
    /// OpenDRIVE road id or LandXML alignment name (default: the first one).
    pub road: Option<String>,
    /// OpenDRIVE lane id (positive left, negative right) whose centre line to follow; `None`
    /// is the reference line.
    pub lane: Option<i32>,
    /// OpenDRIVE route: road ids in travel order (with `lane` the lane on the first road).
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
    #[error("{file}: unknown road format (use --format jd|icd|landxml|xodr|csv)")]
    UnknownFormat {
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
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|cause| RoadError::Io {
        file: name.clone(),
        cause,
    })?;
    parse_road(&bytes, &name, opts)
}

/// Parses road data `text_bytes` (UTF-8 or GBK) named `name` (used for error messages and, when
/// `opts.format` is `None`, for the format guess) into an alignment, cut to
/// `opts.from_station..opts.to_station` if given.
pub fn parse_road(
    text_bytes: &[u8],
    name: &str,
    opts: &RoadOptions,
) -> Result<Alignment, RoadError> {
    let format = opts
        .format
        .or_else(|| RoadFormat::from_name(name))
        .ok_or_else(|| RoadError::UnknownFormat {
            file: name.to_string(),
        })?;
    let text = decode_text(text_bytes);
    let a = match format {
        RoadFormat::Jd => jd::parse_jd_table(&text, name)?.alignment(name)?,
        RoadFormat::Icd => icd::parse_icd(&text, name)?,
        RoadFormat::LandXml => landxml::parse_landxml(&text, name, opts.road.as_deref())?,
        RoadFormat::Xodr => {
            let od = OpenDrive::parse(&text, name)?;
            od.alignment(opts)?
        }
        RoadFormat::Csv => csv_path::fit_path_default(&text, name)?,
    };
    cut(a, name, opts)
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
