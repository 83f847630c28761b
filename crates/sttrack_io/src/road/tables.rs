//! The curve table of a PI file and the element list of any road as CSV or JSON (what
//! `sttrack alignment table --format csv|json` writes). Curvatures at element boundaries
//! follow the one rule of [`boundary_curvatures`](super::boundary_curvatures): each row's
//! `curvature_start` is the curvature of that element at its start, `curvature_end` at its
//! end, in travel direction.

use super::jd::PiTable;
use sttrack::road::{Alignment, ElementRow, ReferencePath};

/// Why a table could not be written (a serialiser failure; not expected for finite tables).
#[derive(Debug, thiserror::Error)]
#[error("cannot write the table: {0}")]
pub struct TableError(String);

/// One element-list row with its length, for CSV and JSON.
#[derive(serde::Serialize)]
struct ElementLine<'a> {
    index: usize,
    kind: &'a str,
    station_start: f64,
    station_end: f64,
    length: f64,
    curvature_start: f64,
    curvature_end: f64,
}

fn element_lines(a: &Alignment) -> Vec<(ElementRow, usize)> {
    a.element_table()
        .into_iter()
        .enumerate()
        .map(|(i, r)| (r, i + 1))
        .collect()
}

fn line(r: &ElementRow, index: usize) -> ElementLine<'_> {
    ElementLine {
        index,
        kind: r.kind,
        station_start: r.station_start,
        station_end: r.station_end,
        length: r.station_end - r.station_start,
        // `+ 0.0` writes −0 as 0
        curvature_start: r.curvature_start + 0.0,
        curvature_end: r.curvature_end + 0.0,
    }
}

/// The element list as CSV: `index,kind,station_start,station_end,length,curvature_start,
/// curvature_end` (m, 1/m left positive), one row per element in travel order.
///
/// ```
/// use sttrack::road::{Alignment, ElementSpec};
/// let a = Alignment::from_elements(0.0, 0.0, 0.0, 100.0, &[
///     ElementSpec::Line { length: 10.0 },
///     ElementSpec::Arc { length: 5.0, curvature: -0.02 },
/// ]).unwrap();
/// let csv = sttrack_io::road::element_table_csv(&a).unwrap();
/// assert_eq!(csv.lines().nth(2), Some("2,arc,110.0,115.0,5.0,-0.02,-0.02"));
/// ```
pub fn element_table_csv(a: &Alignment) -> Result<String, TableError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for (r, i) in element_lines(a) {
        w.serialize(line(&r, i))
            .map_err(|e| TableError(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| TableError(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| TableError(e.to_string()))
}

/// The element list as JSON: `{"start_station", "end_station", "length", "elements": [...]}`
/// with the fields of [`element_table_csv`].
pub fn element_table_json(a: &Alignment) -> Result<String, TableError> {
    let rows = element_lines(a);
    let elements: Vec<ElementLine> = rows.iter().map(|(r, i)| line(r, *i)).collect();
    let v = serde_json::json!({
        "start_station": a.start_station(),
        "end_station": a.end_station(),
        "length": a.length(),
        "elements": elements,
    });
    serde_json::to_string_pretty(&v)
        .map(|s| s + "\n")
        .map_err(|e| TableError(e.to_string()))
}

/// The curve table (直线、曲线及转角表) as CSV: one row per PI with every field of
/// [`CurveRow`](super::CurveRow) (survey X north / Y east, m; deflection in degrees, right positive; stations in
/// m); an infinite edge radius is an empty cell.
pub fn curve_table_csv(t: &PiTable) -> Result<String, TableError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for c in &t.curves {
        w.serialize(c).map_err(|e| TableError(e.to_string()))?;
    }
    if t.curves.is_empty() {
        // a header even without curves
        w.write_record(CURVE_FIELDS)
            .map_err(|e| TableError(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| TableError(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| TableError(e.to_string()))
}

/// The column names of [`curve_table_csv`], in order.
const CURVE_FIELDS: [&str; 26] = [
    "pi",
    "north",
    "east",
    "station",
    "deflection_deg",
    "radius",
    "radius_in",
    "radius_out",
    "ls1",
    "ls2",
    "p1",
    "q1",
    "p2",
    "q2",
    "t1",
    "t2",
    "length",
    "arc_length",
    "external",
    "correction",
    "tangent_before",
    "zh",
    "hy",
    "qz",
    "yh",
    "hz",
];

/// The whole PI table as JSON: start and end (survey X, Y and station), the last straight
/// and every curve row.
pub fn curve_table_json(t: &PiTable) -> Result<String, TableError> {
    serde_json::to_string_pretty(t)
        .map(|s| s + "\n")
        .map_err(|e| TableError(e.to_string()))
}
