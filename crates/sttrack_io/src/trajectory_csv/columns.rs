//! Column headers: aliases, lookup, and the conventions a header name implies.

use super::{AngleUnit, CsvError, CsvOptions, HeadingFrom, HeadingUnitChoice};
use crate::units::hash_header;
use std::io::Read;
use std::path::Path;

pub(super) const T_S: &[&str] = &[
    "t",
    "time",
    "timestamp",
    "stamp",
    "t_s",
    "time_s",
    "timestamp_s",
    "boot_time_s",
];
pub(super) const T_MS: &[&str] = &["timestamp_ms", "time_ms", "t_ms"];
pub(super) const X: &[&str] = &["x", "east", "e", "x_m", "east_m", "enu_e_m"];
pub(super) const Y: &[&str] = &["y", "north", "n", "y_m", "north_m", "enu_n_m"];
pub(super) const LAT: &[&str] = &["lat", "latitude", "lat_deg"];
pub(super) const LON: &[&str] = &["lon", "lng", "long", "longitude", "lon_deg"];
pub(super) const ALT: &[&str] = &["alt", "alt_m", "altitude", "h", "height", "h_ellipsoid_m"];
pub(super) const V: &[&str] = &["v", "speed", "velocity", "vel", "v_mps", "speed_mps"];
pub(super) const HEADING: &[&str] = &[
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
pub(super) const ACCEL: &[&str] = &["acceleration", "accel", "a", "acc"];
pub(super) const CURV: &[&str] = &["curvature", "kappa", "k"];
pub(super) const STATION: &[&str] = &["s", "station"];

/// Index of the first header matching one of `names` (case-insensitive).
pub(super) fn find(headers: &[String], names: &[&str]) -> Option<usize> {
    names
        .iter()
        .find_map(|n| headers.iter().position(|h| h.eq_ignore_ascii_case(n)))
}

/// The column of each quantity (time with its factor to seconds).
pub(super) struct Cols {
    pub(super) t: Option<(usize, f64)>,
    pub(super) x: Option<usize>,
    pub(super) y: Option<usize>,
    pub(super) lat: Option<usize>,
    pub(super) lon: Option<usize>,
    pub(super) alt: Option<usize>,
    pub(super) v: Option<usize>,
    pub(super) heading: Option<usize>,
    pub(super) accel: Option<usize>,
    pub(super) curv: Option<usize>,
    pub(super) s: Option<usize>,
}

impl Cols {
    pub(super) fn find(headers: &[String]) -> Cols {
        Cols {
            t: find(headers, T_S)
                .map(|i| (i, 1.0))
                .or_else(|| find(headers, T_MS).map(|i| (i, 1e-3))),
            x: find(headers, X),
            y: find(headers, Y),
            lat: find(headers, LAT),
            lon: find(headers, LON),
            alt: find(headers, ALT),
            v: find(headers, V),
            heading: find(headers, HEADING),
            accel: find(headers, ACCEL),
            curv: find(headers, CURV),
            s: find(headers, STATION),
        }
    }
}

/// The heading column's header, its unit when the options or its name decide it (`None`: by
/// its values) and its convention.
pub(super) struct HeadingConvention {
    pub(super) column: String,
    pub(super) unit: Option<(AngleUnit, HeadingUnitChoice)>,
    pub(super) from: HeadingFrom,
}

/// Unit and convention of the heading column: the options, else what its name implies.
pub(super) fn heading_convention(
    headers: &[String],
    cols: &Cols,
    opts: &CsvOptions,
) -> Option<HeadingConvention> {
    let column = cols.heading.and_then(|i| headers.get(i))?.clone();
    let h = column.to_ascii_lowercase();
    let compass = h.contains("bearing") || h.contains("course");
    let unit = match opts.heading_unit {
        Some(u) => Some((u, HeadingUnitChoice::Given)),
        None if h.ends_with("_deg") || h.contains("_deg_") || compass => {
            Some((AngleUnit::Deg, HeadingUnitChoice::Header))
        }
        None if h.ends_with("_rad") => Some((AngleUnit::Rad, HeadingUnitChoice::Header)),
        None => None,
    };
    let from = opts
        .heading_from
        .unwrap_or(if compass || h.contains("from_north") {
            HeadingFrom::NorthCw
        } else {
            HeadingFrom::EastCcw
        });
    Some(HeadingConvention { column, unit, from })
}

/// The column headers of a CSV file (for choosing options before reading it). Reads only the
/// start of the file; a header line starting with `#` counts.
pub fn read_headers(path: &Path) -> Result<Vec<String>, CsvError> {
    let io = |source| CsvError::Io {
        path: path.into(),
        source,
    };
    let f = std::fs::File::open(path).map_err(io)?;
    let mut head = Vec::with_capacity(65_536);
    f.take(65_536).read_to_end(&mut head).map_err(io)?;
    let text = hash_header(&head);
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(&*text);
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
