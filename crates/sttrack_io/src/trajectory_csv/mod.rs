//! Trajectory CSV files: reading with header aliases, units and conventions; writing.
//!
//! Columns are found by header name, case-insensitively, with common aliases:
//!
//! | field | accepted headers |
//! |---|---|
//! | time, s | `t`, `time`, `timestamp`, `stamp`, `t_s`, `time_s`, `timestamp_s`, `boot_time_s`; `timestamp_ms`, `time_ms`, `t_ms` (milliseconds) |
//! | east, m | `x`, `east`, `e`, `x_m`, `east_m`, `enu_e_m` |
//! | north, m | `y`, `north`, `n`, `y_m`, `north_m`, `enu_n_m` |
//! | latitude, ° | `lat`, `latitude`, `lat_deg` |
//! | longitude, ° | `lon`, `lng`, `long`, `longitude`, `lon_deg` |
//! | altitude, m | `alt`, `alt_m`, `altitude`, `h`, `height`, `h_ellipsoid_m` |
//! | speed | `v`, `speed`, `velocity`, `vel`, `v_mps`, `speed_mps` |
//! | heading | `heading`, `theta`, `yaw`, `psi`, `heading_rad`, `yaw_rad`, `psi_rad`, `heading_deg`, `yaw_deg`, `bearing`, `bearing_deg`, `course`, `course_deg`, `course_deg_cw_from_north` |
//! | acceleration, m/s² | `acceleration`, `accel`, `a`, `acc` |
//! | curvature, 1/m | `curvature`, `kappa`, `k` |
//! | station, m | `s`, `station` |
//!
//! Units and conventions: heading in radians counter-clockwise from east unless
//! [`CsvOptions::heading_unit`] / [`CsvOptions::heading_from`] say otherwise; when they are not
//! given, a header ending in `_deg` means degrees, `bearing` and `course` mean degrees clockwise from
//! north and `…from_north` means clockwise from north; a heading column that leaves ±2π is in
//! degrees (a heading in radians never does; [`CsvInfo::heading`] says which unit was taken and
//! why). Speed in m/s unless [`CsvOptions::speed_unit`].
//! Positions and stations in metres unless [`CsvOptions::length_unit`] (feet, US survey feet;
//! curvature is converted with them). The header line may start with `#`. When `x`/`y` are absent
//! and latitude/longitude are present, positions are converted to local ENU (WGS-84) about
//! [`CsvOptions::origin`] or the first row. Without speed and heading columns, both are derived
//! from the positions and positions are interpolated linearly.

mod columns;
mod read;
mod write;

pub use columns::{has_geodetic, read_headers};
pub use read::{parse_trajectory, read_trajectory};
pub use write::{
    CSV_BYTES_PER_ROW, TRAJECTORY_COLUMNS, csv_size_estimate, push_f64, push_opt, sample_row,
    trajectory_to_csv, trajectory_to_csv_counting,
};

pub use crate::units::LengthUnit;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use sttrack::trajectory::TrajectoryError;
use thiserror::Error;

/// Angle unit of a heading column (`"rad"` / `"deg"` in JSON).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AngleUnit {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

impl AngleUnit {
    /// `rad` or `deg`.
    pub fn parse(text: &str) -> Option<Self> {
        match text.to_ascii_lowercase().as_str() {
            "rad" | "radian" | "radians" => Some(Self::Rad),
            "deg" | "degree" | "degrees" => Some(Self::Deg),
            _ => None,
        }
    }

    /// `radians` or `degrees`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rad => "radians",
            Self::Deg => "degrees",
        }
    }
}

/// How the unit of a heading column was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingUnitChoice {
    /// Given by the caller ([`CsvOptions::heading_unit`]).
    Given,
    /// Implied by the column's name (`…_deg`, `bearing`, `course`).
    Header,
    /// Degrees, because the values leave ±2π, which headings in radians never do.
    Values,
    /// Radians, the default: nothing says otherwise and the values stay within ±2π.
    Default,
}

/// The heading column of a file as read: which column, the unit taken and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeadingColumn {
    /// The column's header.
    pub column: String,
    /// The unit the values were read in.
    pub unit: AngleUnit,
    /// Why that unit.
    pub chosen: HeadingUnitChoice,
    /// The largest absolute value in the column, in the file's unit.
    pub max_abs: f64,
}

impl HeadingColumn {
    /// One line for the user: `heading column `yaw` read in degrees: its values reach 159.3,
    /// beyond ±2π`.
    pub fn describe(&self) -> String {
        let why = match self.chosen {
            HeadingUnitChoice::Given => "as given".to_string(),
            HeadingUnitChoice::Header => "as its name says".to_string(),
            HeadingUnitChoice::Values => {
                format!("its values reach {:.2}, beyond ±2π", self.max_abs)
            }
            HeadingUnitChoice::Default => {
                format!(
                    "the default, its values within ±2π (largest {:.4})",
                    self.max_abs
                )
            }
        };
        format!(
            "heading column `{}` read in {}: {why}",
            self.column,
            self.unit.name()
        )
    }
}

/// Reference and sense of a heading column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum HeadingFrom {
    /// Counter-clockwise from east (the ENU / maths convention, sttrack's own).
    EastCcw,
    /// Clockwise from north (compass, survey and GNSS course convention).
    NorthCw,
}

/// Unit of a speed column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SpeedUnit {
    /// Metres per second.
    Mps,
    /// Kilometres per hour.
    Kmh,
}

/// A geodetic origin for the local ENU frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GeoOrigin {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Ellipsoidal height, m.
    pub alt_m: f64,
}

/// Which columns give positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum PositionSource {
    /// ENU `x`/`y` columns when present, latitude/longitude otherwise.
    #[default]
    Auto,
    /// ENU `x`/`y` columns.
    Enu,
    /// Latitude/longitude columns, converted to ENU about the origin.
    Geodetic,
}

impl GeoOrigin {
    /// East and north, m, of a WGS-84 point (degrees, ellipsoidal height in m) in the local ENU
    /// frame about this origin.
    ///
    /// ```
    /// use sttrack_io::trajectory_csv::GeoOrigin;
    /// let o = GeoOrigin { lat_deg: 37.7, lon_deg: -122.4, alt_m: 0.0 };
    /// let (e, n) = o.enu(37.701, -122.4, 0.0);
    /// assert!(e.abs() < 1e-6 && (n - 110.99).abs() < 0.05);
    /// ```
    pub fn enu(&self, lat_deg: f64, lon_deg: f64, alt_m: f64) -> (f64, f64) {
        let (e, n, _u) = map_3d::geodetic2enu(
            lat_deg.to_radians(),
            lon_deg.to_radians(),
            alt_m,
            self.lat_deg.to_radians(),
            self.lon_deg.to_radians(),
            self.alt_m,
            map_3d::Ellipsoid::WGS84,
        );
        (e, n)
    }
}

/// How to read a trajectory CSV. `None` fields are inferred from the headers (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct CsvOptions {
    /// Which columns give positions.
    pub positions: PositionSource,
    /// Heading unit; `None`: degrees when the column's name says so (`…_deg`, `bearing`,
    /// `course`) or its values leave ±2π, radians otherwise.
    pub heading_unit: Option<AngleUnit>,
    /// Heading convention.
    pub heading_from: Option<HeadingFrom>,
    /// Speed unit.
    pub speed_unit: Option<SpeedUnit>,
    /// Unit of the x/y and station columns (default metres).
    pub length_unit: LengthUnit,
    /// ENU origin for latitude/longitude files (default: the first row).
    pub origin: Option<GeoOrigin>,
    /// Reconstruct time from distance and speed (`dt = 2·ds / (vᵢ + vᵢ₊₁)`, speeds floored at
    /// this value in m/s) for files without a time column, such as waypoint recordings.
    pub time_from_speed_min_mps: Option<f64>,
}

/// Why a trajectory CSV could not be read. Rows are file line numbers (the header is line 1).
#[derive(Debug, Error)]
pub enum CsvError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// The CSV structure is broken (unbalanced quotes, ragged rows…).
    #[error("{path}: line {line}: {message}")]
    Malformed {
        /// File.
        path: PathBuf,
        /// Line.
        line: u64,
        /// What the CSV parser said.
        message: String,
    },
    /// No header or no data rows.
    #[error("{path}: no data rows (expected a header line and at least two rows)")]
    Empty {
        /// File.
        path: PathBuf,
    },
    /// A required column is missing.
    #[error("{path}: no {what} column (expected one of: {expected})")]
    MissingColumn {
        /// File.
        path: PathBuf,
        /// Which quantity.
        what: &'static str,
        /// The accepted header names.
        expected: String,
    },
    /// A cell is not a finite number.
    #[error("{path}: line {line}, column `{column}`: `{text}` is not a finite number")]
    BadCell {
        /// File.
        path: PathBuf,
        /// Line.
        line: u64,
        /// Column header.
        column: String,
        /// Cell text.
        text: String,
    },
    /// A time cell beyond what integer nanoseconds hold.
    #[error("{path}: line {line}, column `{column}`: {source}")]
    BadTime {
        /// File.
        path: PathBuf,
        /// Line.
        line: u64,
        /// Column header.
        column: String,
        /// What is wrong, with the limit.
        #[source]
        source: Box<sttrack::time::ParseTimeError>,
    },
    /// The rows do not form a valid trajectory (too few rows, time not increasing…).
    #[error("{path}: line {line}: {source}")]
    Trajectory {
        /// File.
        path: PathBuf,
        /// Line of the offending row (1 when not row-specific).
        line: u64,
        /// Cause.
        #[source]
        source: TrajectoryError,
    },
}

/// What was read and how it was interpreted (for messages and reports).
#[derive(Debug, Clone, Serialize)]
pub struct CsvInfo {
    /// Data rows read.
    pub rows: usize,
    /// Heading unit used, if a heading column was read.
    pub heading_unit: Option<AngleUnit>,
    /// The heading column read, its unit and why (`None` without a heading column).
    pub heading: Option<HeadingColumn>,
    /// Heading convention used, if a heading column was read.
    pub heading_from: Option<HeadingFrom>,
    /// ENU origin used for a latitude/longitude file.
    pub origin: Option<GeoOrigin>,
    /// Whether time was reconstructed from speed.
    pub time_from_speed: bool,
}

#[cfg(test)]
mod tests;
