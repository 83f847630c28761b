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
//! north and `…from_north` means clockwise from north. Speed in m/s unless [`CsvOptions::speed_unit`]. When `x`/`y` are absent
//! and latitude/longitude are present, positions are converted to local ENU (WGS-84) about
//! [`CsvOptions::origin`] or the first row. Without speed and heading columns, both are derived
//! from the positions and positions are interpolated linearly.

use serde::Serialize;
use std::fmt::Write as _;
use std::io::Read;
use std::path::{Path, PathBuf};
use sttrack::Timestamp;
use sttrack::trajectory::{Sample, Trajectory, TrajectoryError};
use thiserror::Error;

/// Angle unit of a heading column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum AngleUnit {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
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

/// The column headers of a CSV file (for choosing options before reading it).
pub fn read_headers(path: &Path) -> Result<Vec<String>, CsvError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| match e.into_kind() {
            csv::ErrorKind::Io(source) => CsvError::Io {
                path: path.into(),
                source,
            },
            other => CsvError::Malformed {
                path: path.into(),
                line: 1,
                message: format!("{other:?}"),
            },
        })?;
    let h = rdr.headers().map_err(|e| CsvError::Malformed {
        path: path.into(),
        line: 1,
        message: e.to_string(),
    })?;
    Ok(h.iter().map(str::to_string).collect())
}

/// Whether headers include latitude and longitude columns.
pub fn has_geodetic(headers: &[String]) -> bool {
    find(headers, LAT).is_some() && find(headers, LON).is_some()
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
    /// Heading unit.
    pub heading_unit: Option<AngleUnit>,
    /// Heading convention.
    pub heading_from: Option<HeadingFrom>,
    /// Speed unit.
    pub speed_unit: Option<SpeedUnit>,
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

const T_S: &[&str] = &[
    "t",
    "time",
    "timestamp",
    "stamp",
    "t_s",
    "time_s",
    "timestamp_s",
    "boot_time_s",
];
const T_MS: &[&str] = &["timestamp_ms", "time_ms", "t_ms"];
const X: &[&str] = &["x", "east", "e", "x_m", "east_m", "enu_e_m"];
const Y: &[&str] = &["y", "north", "n", "y_m", "north_m", "enu_n_m"];
const LAT: &[&str] = &["lat", "latitude", "lat_deg"];
const LON: &[&str] = &["lon", "lng", "long", "longitude", "lon_deg"];
const ALT: &[&str] = &["alt", "alt_m", "altitude", "h", "height", "h_ellipsoid_m"];
const V: &[&str] = &["v", "speed", "velocity", "vel", "v_mps", "speed_mps"];
const HEADING: &[&str] = &[
    "heading",
    "theta",
    "yaw",
    "psi",
    "heading_rad",
    "yaw_rad",
    "psi_rad",
    "heading_deg",
    "yaw_deg",
    "bearing",
    "bearing_deg",
    "course",
    "course_deg",
    "course_deg_cw_from_north",
];
const ACCEL: &[&str] = &["acceleration", "accel", "a", "acc"];
const CURV: &[&str] = &["curvature", "kappa", "k"];
const STATION: &[&str] = &["s", "station"];

fn find(headers: &[String], names: &[&str]) -> Option<usize> {
    names
        .iter()
        .find_map(|n| headers.iter().position(|h| h.eq_ignore_ascii_case(n)))
}

/// What was read and how it was interpreted (for messages and reports).
#[derive(Debug, Clone, Serialize)]
pub struct CsvInfo {
    /// Data rows read.
    pub rows: usize,
    /// Heading unit used, if a heading column was read.
    pub heading_unit: Option<AngleUnit>,
    /// Heading convention used, if a heading column was read.
    pub heading_from: Option<HeadingFrom>,
    /// ENU origin used for a latitude/longitude file.
    pub origin: Option<GeoOrigin>,
    /// Whether time was reconstructed from speed.
    pub time_from_speed: bool,
}

/// Reads a trajectory CSV file.
pub fn read_trajectory(path: &Path, opts: &CsvOptions) -> Result<(Trajectory, CsvInfo), CsvError> {
    let mut f = std::fs::File::open(path).map_err(|source| CsvError::Io {
        path: path.into(),
        source,
    })?;
    let mut bytes = Vec::new();
    f.read_to_end(&mut bytes).map_err(|source| CsvError::Io {
        path: path.into(),
        source,
    })?;
    parse_trajectory(&bytes, path, opts)
}

struct Cols {
    t: Option<(usize, f64)>,
    x: Option<usize>,
    y: Option<usize>,
    lat: Option<usize>,
    lon: Option<usize>,
    alt: Option<usize>,
    v: Option<usize>,
    heading: Option<usize>,
    accel: Option<usize>,
    curv: Option<usize>,
    s: Option<usize>,
}

/// Parses trajectory CSV text; `path` names the source in messages.
pub fn parse_trajectory(
    bytes: &[u8],
    path: &Path,
    opts: &CsvOptions,
) -> Result<(Trajectory, CsvInfo), CsvError> {
    let p = || path.to_path_buf();
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::Headers)
        .flexible(false)
        .from_reader(bytes);
    let malformed = |e: csv::Error| CsvError::Malformed {
        path: p(),
        line: e.position().map_or(1, csv::Position::line),
        message: e.to_string(),
    };
    let headers: Vec<String> = rdr
        .headers()
        .map_err(malformed)?
        .iter()
        .map(str::to_string)
        .collect();
    if headers.iter().all(String::is_empty) {
        return Err(CsvError::Empty { path: p() });
    }
    let cols = Cols {
        t: find(&headers, T_S)
            .map(|i| (i, 1.0))
            .or_else(|| find(&headers, T_MS).map(|i| (i, 1e-3))),
        x: find(&headers, X),
        y: find(&headers, Y),
        lat: find(&headers, LAT),
        lon: find(&headers, LON),
        alt: find(&headers, ALT),
        v: find(&headers, V),
        heading: find(&headers, HEADING),
        accel: find(&headers, ACCEL),
        curv: find(&headers, CURV),
        s: find(&headers, STATION),
    };
    let names = |v: &[&str]| v.join(", ");
    let position = match (opts.positions, cols.x, cols.y, cols.lat, cols.lon) {
        (PositionSource::Auto | PositionSource::Enu, Some(x), Some(y), _, _) => Position::Enu(x, y),
        (PositionSource::Auto | PositionSource::Geodetic, _, _, Some(la), Some(lo)) => {
            Position::Geo(la, lo)
        }
        (PositionSource::Geodetic, ..) => {
            return Err(CsvError::MissingColumn {
                path: p(),
                what: "latitude/longitude",
                expected: format!("{} and {}", names(LAT), names(LON)),
            });
        }
        (_, x, ..) => {
            let what = if x.is_none() { "x (east)" } else { "y (north)" };
            return Err(CsvError::MissingColumn {
                path: p(),
                what,
                expected: format!(
                    "{}; or latitude and longitude columns",
                    names(if x.is_none() { X } else { Y })
                ),
            });
        }
    };
    let geo = matches!(position, Position::Geo(..));
    if cols.t.is_none() && opts.time_from_speed_min_mps.is_none() {
        return Err(CsvError::MissingColumn {
            path: p(),
            what: "time",
            expected: format!(
                "{}, {} (or reconstruct time from speed)",
                names(T_S),
                names(T_MS)
            ),
        });
    }
    if cols.t.is_none() && cols.v.is_none() {
        return Err(CsvError::MissingColumn {
            path: p(),
            what: "speed",
            expected: names(V),
        });
    }
    let heading_name = cols
        .heading
        .and_then(|i| headers.get(i))
        .map(|h| h.to_ascii_lowercase());
    let heading_unit = heading_name.as_ref().map(|h| {
        let compass = h.contains("bearing") || h.contains("course");
        opts.heading_unit
            .unwrap_or(if h.ends_with("_deg") || h.contains("_deg_") || compass {
                AngleUnit::Deg
            } else {
                AngleUnit::Rad
            })
    });
    let heading_from = heading_name.as_ref().map(|h| {
        opts.heading_from.unwrap_or(
            if h.contains("bearing") || h.contains("course") || h.contains("from_north") {
                HeadingFrom::NorthCw
            } else {
                HeadingFrom::EastCcw
            },
        )
    });
    let speed_factor = match opts.speed_unit {
        Some(SpeedUnit::Kmh) => 1.0 / 3.6,
        _ => 1.0,
    };

    // raw rows
    let mut times: Vec<Timestamp> = Vec::new();
    let mut samples: Vec<Sample> = Vec::new();
    let mut lines: Vec<u64> = Vec::new();
    let mut geo_rows: Vec<(f64, f64, f64)> = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        match rdr.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(malformed(e)),
        }
        let line = record.position().map_or(0, csv::Position::line);
        let cell = |i: usize| -> Result<f64, CsvError> {
            let text = record.get(i).unwrap_or("").trim();
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(CsvError::BadCell {
                    path: p(),
                    line,
                    column: headers.get(i).cloned().unwrap_or_default(),
                    text: text.to_string(),
                }),
            }
        };
        let opt_cell =
            |i: Option<usize>| -> Result<Option<f64>, CsvError> { i.map(cell).transpose() };
        // optional quantities: an empty cell means "not known"
        let maybe_cell = |i: Option<usize>| -> Result<Option<f64>, CsvError> {
            match i {
                Some(i) if !record.get(i).unwrap_or("").trim().is_empty() => cell(i).map(Some),
                _ => Ok(None),
            }
        };
        if let Some((ti, factor)) = cols.t {
            let text = record.get(ti).unwrap_or("").trim();
            let bad = || CsvError::BadCell {
                path: p(),
                line,
                column: headers.get(ti).cloned().unwrap_or_default(),
                text: text.to_string(),
            };
            let ts = if factor == 1.0 {
                Timestamp::parse_secs(text).map_err(|_| bad())?
            } else {
                // milliseconds: exact for integers and decimals via the seconds parser
                let ns = Timestamp::parse_secs(text).map_err(|_| bad())?;
                Timestamp(ns.0 / 1000)
            };
            times.push(ts);
        }
        let (x, y) = match position {
            Position::Geo(la, lo) => {
                let alt = opt_cell(cols.alt)?.unwrap_or(0.0);
                geo_rows.push((cell(la)?, cell(lo)?, alt));
                (0.0, 0.0)
            }
            Position::Enu(xi, yi) => (cell(xi)?, cell(yi)?),
        };
        let v = opt_cell(cols.v)?.map(|v| v * speed_factor);
        let heading = match (cols.heading, heading_unit, heading_from) {
            (Some(i), Some(u), Some(f)) => {
                let raw = cell(i)?;
                let rad = if u == AngleUnit::Deg {
                    raw.to_radians()
                } else {
                    raw
                };
                Some(match f {
                    HeadingFrom::EastCcw => sttrack::angle::wrap_pi(rad),
                    HeadingFrom::NorthCw => sttrack::angle::enu_heading_from_azimuth(rad),
                })
            }
            _ => None,
        };
        let mut s = Sample::new(0.0, x, y, v.unwrap_or(0.0), heading.unwrap_or(0.0));
        s.accel = maybe_cell(cols.accel)?;
        s.curvature = maybe_cell(cols.curv)?;
        s.s = maybe_cell(cols.s)?;
        samples.push(s);
        lines.push(line);
    }
    if samples.is_empty() {
        return Err(CsvError::Empty { path: p() });
    }
    let mut origin = None;
    if geo {
        let o = opts.origin.unwrap_or_else(|| {
            let (lat, lon, alt) = geo_rows.first().copied().unwrap_or((0.0, 0.0, 0.0));
            GeoOrigin {
                lat_deg: lat,
                lon_deg: lon,
                alt_m: alt,
            }
        });
        for (s, &(lat, lon, alt)) in samples.iter_mut().zip(&geo_rows) {
            (s.x, s.y) = o.enu(lat, lon, alt);
        }
        origin = Some(o);
    }
    let epoch;
    let time_from_speed = cols.t.is_none();
    if let Some(min_v) = opts.time_from_speed_min_mps.filter(|_| time_from_speed) {
        epoch = Timestamp(0);
        let mut t = 0.0;
        let floor = min_v.max(1e-6);
        let mut prev: Option<Sample> = None;
        for s in &mut samples {
            if let Some(pr) = prev {
                let ds = (s.x - pr.x).hypot(s.y - pr.y);
                t += 2.0 * ds / (pr.v.max(floor) + s.v.max(floor));
            }
            s.t = t;
            prev = Some(*s);
        }
    } else {
        epoch = times.first().copied().unwrap_or_default();
        for (s, ts) in samples.iter_mut().zip(&times) {
            s.t = ts.secs_since(epoch);
        }
    }
    let line_of = |e: &TrajectoryError| match e {
        TrajectoryError::NotFinite { index, .. }
        | TrajectoryError::TimeNotIncreasing { index, .. } => {
            lines.get(*index).copied().unwrap_or(1)
        }
        _ => 1,
    };
    let has_velocity = cols.v.is_some() && cols.heading.is_some();
    let traj = if has_velocity {
        Trajectory::new(epoch, samples)
    } else {
        Trajectory::from_positions(epoch, samples)
    };
    let traj = traj.map_err(|source| CsvError::Trajectory {
        path: p(),
        line: line_of(&source),
        source,
    })?;
    let info = CsvInfo {
        rows: traj.len(),
        heading_unit,
        heading_from,
        origin,
        time_from_speed,
    };
    Ok((traj, info))
}

/// Where positions come from: ENU columns or latitude/longitude columns.
#[derive(Clone, Copy)]
enum Position {
    Enu(usize, usize),
    Geo(usize, usize),
}

/// Appends a float to `out` in the shortest representation that round-trips (deterministic).
#[inline]
pub fn push_f64(out: &mut String, v: f64) {
    if v.is_finite() {
        let mut b = ryu::Buffer::new();
        let s = b.format_finite(v);
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Appends an optional float (empty cell for `None`).
#[inline]
pub fn push_opt(out: &mut String, v: Option<f64>) {
    if let Some(v) = v {
        push_f64(out, v);
    }
}

/// Writes a trajectory as CSV with header `t,x,y,v,heading,acceleration,curvature,s`
/// (t in seconds since the trajectory epoch; empty cells for absent optional fields).
pub fn trajectory_to_csv(traj: &Trajectory) -> String {
    let mut out = String::with_capacity(traj.len() * 96 + 64);
    out.push_str("t,x,y,v,heading,acceleration,curvature,s\n");
    for s in traj.samples() {
        sttrack::time::push_secs(&mut out, s.t);
        for v in [
            Some(s.x),
            Some(s.y),
            Some(s.v),
            Some(s.heading),
            s.accel,
            s.curvature,
            s.s,
        ] {
            out.push(',');
            push_opt(&mut out, v);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str, opts: &CsvOptions) -> Result<(Trajectory, CsvInfo), CsvError> {
        parse_trajectory(text.as_bytes(), Path::new("in.csv"), opts)
    }

    #[test]
    fn aliases_units_and_conventions() {
        let (tr, info) = parse(
            "Time,East,North,Speed,Yaw_deg\n100.0,0,0,36,90\n100.5,0,5,36,90\n",
            &CsvOptions {
                speed_unit: Some(SpeedUnit::Kmh),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(info.heading_unit, Some(AngleUnit::Deg));
        assert_eq!(tr.epoch(), Timestamp(100_000_000_000));
        let s = tr.samples()[1];
        assert_eq!(s.t, 0.5);
        assert!((s.v - 10.0).abs() < 1e-12);
        assert!((s.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // course clockwise from north: 90° = east = heading 0
        let (tr, _) = parse(
            "t,x,y,v,course\n0,0,0,1,90\n1,1,0,1,90\n",
            &CsvOptions::default(),
        )
        .unwrap();
        assert!(tr.samples()[0].heading.abs() < 1e-12);
        let (tr, _) = parse(
            "t,x,y,v,heading\n0,0,0,1,0\n1,0,1,1,0\n",
            &CsvOptions {
                heading_from: Some(HeadingFrom::NorthCw),
                ..Default::default()
            },
        )
        .unwrap();
        assert!((tr.samples()[0].heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn latlon_to_enu() {
        // 0.001° of latitude is about 110.99 m at 37.7° N (WGS-84 meridian arc)
        let (tr, info) = parse(
            "t,lat,lon\n0,37.7,-122.4\n10,37.701,-122.4\n",
            &CsvOptions::default(),
        )
        .unwrap();
        let s = tr.samples()[1];
        assert!(s.x.abs() < 1e-6);
        assert!((s.y - 110.99).abs() < 0.05, "{}", s.y);
        assert!(info.origin.is_some());
        assert!((s.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = parse("t,x,y\n0,0,0\n1,abc,0\n", &CsvOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "in.csv: line 3, column `x`: `abc` is not a finite number"
        );
        let e = parse("t,x,y\n0,0,0\n1,NaN,0\n", &CsvOptions::default()).unwrap_err();
        assert!(e.to_string().contains("`NaN` is not a finite number"));
        let e = parse("t,x\n0,0\n", &CsvOptions::default()).unwrap_err();
        assert!(
            e.to_string().starts_with("in.csv: no y (north) column"),
            "{e}"
        );
        let e = parse("x,y\n0,0\n1,1\n", &CsvOptions::default()).unwrap_err();
        assert!(e.to_string().starts_with("in.csv: no time column"), "{e}");
        let e = parse("t,x,y\n0,0,0\n1,1,0\n1,2,0\n", &CsvOptions::default()).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("in.csv: line 4: sample 2: time 1 s does not increase"),
            "{e}"
        );
        let e = parse("", &CsvOptions::default()).unwrap_err();
        assert!(matches!(e, CsvError::Empty { .. }), "{e}");
        let e = parse("t,x,y\n", &CsvOptions::default()).unwrap_err();
        assert!(matches!(e, CsvError::Empty { .. }), "{e}");
        let e = parse("t,x,y\n0,0,0\n1,1\n", &CsvOptions::default()).unwrap_err();
        assert!(matches!(e, CsvError::Malformed { line: 3, .. }), "{e}");
    }

    #[test]
    fn time_from_speed() {
        let (tr, info) = parse(
            "x,y,v,yaw\n0,0,1,0\n1,0,1,0\n3,0,3,0\n",
            &CsvOptions {
                time_from_speed_min_mps: Some(0.1),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(info.time_from_speed);
        let t: Vec<f64> = tr.samples().iter().map(|s| s.t).collect();
        assert_eq!(t, vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn write_round_trip() {
        let (tr, _) = parse(
            "t,x,y,v,heading,s\n0,0.1,0,1,0.25,0\n1,1.1,0,1,0.25,1\n",
            &CsvOptions::default(),
        )
        .unwrap();
        let text = trajectory_to_csv(&tr);
        assert_eq!(
            text,
            "t,x,y,v,heading,acceleration,curvature,s\n0,0.1,0,1,0.25,,,0\n1,1.1,0,1,0.25,,,1\n"
        );
        let (back, _) = parse(&text, &CsvOptions::default()).unwrap();
        assert_eq!(back.samples(), tr.samples());
    }
}
