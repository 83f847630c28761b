//! Reading trajectory CSV: rows → samples → a validated [`Trajectory`].

use super::columns::{Cols, HeadingConvention, LAT, LON, T_MS, T_S, V, X, Y, heading_convention};
use super::{
    AngleUnit, CsvError, CsvInfo, CsvOptions, GeoOrigin, HeadingColumn, HeadingFrom,
    HeadingUnitChoice, PositionSource, SpeedUnit,
};
use crate::units::hash_header;
use std::io::Read;
use std::path::Path;
use sttrack::Timestamp;
use sttrack::time::ParseTimeError;
use sttrack::trajectory::{Sample, Trajectory, TrajectoryError};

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

/// Where positions come from: ENU columns or latitude/longitude columns.
#[derive(Clone, Copy)]
enum Position {
    Enu(usize, usize),
    Geo(usize, usize),
}

fn names(v: &[&str]) -> String {
    v.join(", ")
}

/// The position columns, or the error naming what is missing.
fn position_columns(cols: &Cols, opts: &CsvOptions, path: &Path) -> Result<Position, CsvError> {
    let missing = |what, expected| CsvError::MissingColumn {
        path: path.into(),
        what,
        expected,
    };
    match (opts.positions, cols.x, cols.y, cols.lat, cols.lon) {
        (PositionSource::Auto | PositionSource::Enu, Some(x), Some(y), _, _) => {
            Ok(Position::Enu(x, y))
        }
        (PositionSource::Auto | PositionSource::Geodetic, _, _, Some(la), Some(lo)) => {
            Ok(Position::Geo(la, lo))
        }
        (PositionSource::Geodetic, ..) => Err(missing(
            "latitude/longitude",
            format!("{} and {}", names(LAT), names(LON)),
        )),
        (_, x, ..) => Err(missing(
            if x.is_none() { "x (east)" } else { "y (north)" },
            format!(
                "{}; or latitude and longitude columns",
                names(if x.is_none() { X } else { Y })
            ),
        )),
    }
}

/// Time and speed: a time column, or a speed column to reconstruct time from.
fn check_time(cols: &Cols, opts: &CsvOptions, path: &Path) -> Result<(), CsvError> {
    if cols.t.is_none() && opts.time_from_speed_min_mps.is_none() {
        return Err(CsvError::MissingColumn {
            path: path.into(),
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
            path: path.into(),
            what: "speed",
            expected: names(V),
        });
    }
    Ok(())
}

/// How to turn one record into a sample.
struct RowReader<'a> {
    path: &'a Path,
    headers: &'a [String],
    cols: &'a Cols,
    position: Position,
    speed_factor: f64,
    length_factor: f64,
}

/// The rows read.
#[derive(Default)]
struct Rows {
    times: Vec<Timestamp>,
    samples: Vec<Sample>,
    lines: Vec<u64>,
    geo: Vec<(f64, f64, f64)>,
    /// The heading column's values as written (unit and convention applied after all rows).
    raw_heading: Vec<f64>,
}

impl RowReader<'_> {
    fn bad(&self, line: u64, i: usize, text: &str) -> CsvError {
        CsvError::BadCell {
            path: self.path.into(),
            line,
            column: self.headers.get(i).cloned().unwrap_or_default(),
            text: text.to_string(),
        }
    }

    fn cell(&self, r: &csv::StringRecord, line: u64, i: usize) -> Result<f64, CsvError> {
        let text = r.get(i).unwrap_or("").trim();
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.bad(line, i, text)),
        }
    }

    /// An optional quantity: an empty cell means "not known".
    fn maybe(
        &self,
        r: &csv::StringRecord,
        line: u64,
        i: Option<usize>,
    ) -> Result<Option<f64>, CsvError> {
        match i {
            Some(i) if !r.get(i).unwrap_or("").trim().is_empty() => self.cell(r, line, i).map(Some),
            _ => Ok(None),
        }
    }

    fn time(
        &self,
        r: &csv::StringRecord,
        line: u64,
        ti: usize,
        factor: f64,
    ) -> Result<Timestamp, CsvError> {
        let text = r.get(ti).unwrap_or("").trim();
        let parsed = if factor == 1.0 {
            Timestamp::parse_secs(text)
        } else {
            Timestamp::parse_millis(text)
        };
        parsed.map_err(|e| match e {
            ParseTimeError::OutOfRange { .. } => CsvError::BadTime {
                path: self.path.into(),
                line,
                column: self.headers.get(ti).cloned().unwrap_or_default(),
                source: Box::new(e),
            },
            ParseTimeError::NotANumber { .. } => self.bad(line, ti, text),
        })
    }

    fn row(&self, r: &csv::StringRecord, rows: &mut Rows) -> Result<(), CsvError> {
        let line = r.position().map_or(0, csv::Position::line);
        if let Some((ti, factor)) = self.cols.t {
            rows.times.push(self.time(r, line, ti, factor)?);
        }
        let k = self.length_factor;
        let (x, y) = match self.position {
            Position::Geo(la, lo) => {
                let alt = match self.cols.alt {
                    Some(i) => self.cell(r, line, i)?,
                    None => 0.0,
                };
                rows.geo
                    .push((self.cell(r, line, la)?, self.cell(r, line, lo)?, alt));
                (0.0, 0.0)
            }
            Position::Enu(xi, yi) => (self.cell(r, line, xi)? * k, self.cell(r, line, yi)? * k),
        };
        let v = match self.cols.v {
            Some(i) => Some(self.cell(r, line, i)? * self.speed_factor),
            None => None,
        };
        if let Some(i) = self.cols.heading {
            rows.raw_heading.push(self.cell(r, line, i)?);
        }
        let mut s = Sample::new(0.0, x, y, v.unwrap_or(0.0), 0.0);
        s.accel = self.maybe(r, line, self.cols.accel)?;
        s.curvature = self.maybe(r, line, self.cols.curv)?.map(|c| c / k);
        s.s = self.maybe(r, line, self.cols.s)?.map(|v| v * k);
        rows.samples.push(s);
        rows.lines.push(line);
        Ok(())
    }
}

/// Sets each sample's heading from the raw column: in the unit of `conv`, else in degrees when
/// the values leave ±2π (radians never do) and radians otherwise; then to ENU radians.
fn apply_headings(rows: &mut Rows, conv: HeadingConvention) -> HeadingColumn {
    let max_abs = rows.raw_heading.iter().fold(0.0_f64, |m, h| m.max(h.abs()));
    let (unit, chosen) = conv.unit.unwrap_or(if max_abs > std::f64::consts::TAU {
        (AngleUnit::Deg, HeadingUnitChoice::Values)
    } else {
        (AngleUnit::Rad, HeadingUnitChoice::Default)
    });
    for (s, &raw) in rows.samples.iter_mut().zip(&rows.raw_heading) {
        let rad = match unit {
            AngleUnit::Deg => raw.to_radians(),
            AngleUnit::Rad => raw,
        };
        s.heading = match conv.from {
            HeadingFrom::EastCcw => sttrack::angle::wrap_pi(rad),
            HeadingFrom::NorthCw => sttrack::angle::enu_heading_from_azimuth(rad),
        };
    }
    HeadingColumn {
        column: conv.column,
        unit,
        chosen,
        max_abs,
    }
}

/// Positions of a latitude/longitude file in ENU about the origin (given, else the first row).
fn place_geodetic(rows: &mut Rows, origin: Option<GeoOrigin>) -> GeoOrigin {
    let o = origin.unwrap_or_else(|| {
        let (lat, lon, alt) = rows.geo.first().copied().unwrap_or((0.0, 0.0, 0.0));
        GeoOrigin {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: alt,
        }
    });
    for (s, &(lat, lon, alt)) in rows.samples.iter_mut().zip(&rows.geo) {
        (s.x, s.y) = o.enu(lat, lon, alt);
    }
    o
}

/// Sets each sample's time: from the time column, or reconstructed from distance and speed.
/// Returns the epoch.
fn assign_times(rows: &mut Rows, from_speed: Option<f64>) -> Timestamp {
    if let Some(min_v) = from_speed {
        let floor = min_v.max(1e-6);
        let mut t = 0.0;
        let mut prev: Option<Sample> = None;
        for s in &mut rows.samples {
            if let Some(pr) = prev {
                let ds = (s.x - pr.x).hypot(s.y - pr.y);
                t += 2.0 * ds / (pr.v.max(floor) + s.v.max(floor));
            }
            s.t = t;
            prev = Some(*s);
        }
        return Timestamp(0);
    }
    let epoch = rows.times.first().copied().unwrap_or_default();
    for (s, ts) in rows.samples.iter_mut().zip(&rows.times) {
        s.t = ts.secs_since(epoch);
    }
    epoch
}

/// Parses trajectory CSV text; `path` names the source in messages.
pub fn parse_trajectory(
    bytes: &[u8],
    path: &Path,
    opts: &CsvOptions,
) -> Result<(Trajectory, CsvInfo), CsvError> {
    let bytes = hash_header(bytes);
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::Headers)
        .flexible(false)
        .from_reader(&*bytes);
    let malformed = |e: csv::Error| CsvError::Malformed {
        path: path.into(),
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
        return Err(CsvError::Empty { path: path.into() });
    }
    let cols = Cols::find(&headers);
    let position = position_columns(&cols, opts, path)?;
    check_time(&cols, opts, path)?;
    let heading_conv = heading_convention(&headers, &cols, opts);
    let heading_from = heading_conv.as_ref().map(|c| c.from);
    let reader = RowReader {
        path,
        headers: &headers,
        cols: &cols,
        position,
        speed_factor: match opts.speed_unit {
            Some(SpeedUnit::Kmh) => 1.0 / 3.6,
            _ => 1.0,
        },
        length_factor: opts.length_unit.metres(),
    };
    let mut rows = Rows::default();
    let mut record = csv::StringRecord::new();
    while rdr.read_record(&mut record).map_err(malformed)? {
        reader.row(&record, &mut rows)?;
    }
    if rows.samples.is_empty() {
        return Err(CsvError::Empty { path: path.into() });
    }
    let heading = heading_conv.map(|c| apply_headings(&mut rows, c));
    let origin =
        matches!(position, Position::Geo(..)).then(|| place_geodetic(&mut rows, opts.origin));
    let time_from_speed = cols.t.is_none();
    let epoch = assign_times(
        &mut rows,
        opts.time_from_speed_min_mps.filter(|_| time_from_speed),
    );
    let line_of = |e: &TrajectoryError| match e {
        TrajectoryError::NotFinite { index, .. }
        | TrajectoryError::TimeNotIncreasing { index, .. } => {
            rows.lines.get(*index).copied().unwrap_or(1)
        }
        _ => 1,
    };
    let samples = std::mem::take(&mut rows.samples);
    let traj = if cols.v.is_some() && cols.heading.is_some() {
        Trajectory::new(epoch, samples)
    } else {
        Trajectory::from_positions(epoch, samples)
    }
    .map_err(|source| CsvError::Trajectory {
        path: path.into(),
        line: line_of(&source),
        source,
    })?;
    let info = CsvInfo {
        rows: traj.len(),
        heading_unit: heading.as_ref().map(|h| h.unit),
        heading,
        heading_from,
        origin,
        time_from_speed,
    };
    Ok((traj, info))
}
