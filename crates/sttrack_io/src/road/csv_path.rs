//! Recorded path CSV → smooth alignment.
//!
//! The points (columns `x, y` — also `x_m, y_m`, `east, north`, `easting, northing` — in
//! [`CsvPathOptions::length_unit`], or `lat|latitude, lon|lng|longitude` in degrees,
//! converted to a local ENU frame at the first point with `map_3d`) are fitted by
//! [`sttrack::road::fit_points`]: a cubic smoothing P-spline in chord length, C², one
//! `paramPoly3` per knot interval. A header line may start with `#` (the race-track database
//! format `# x_m,y_m,w_tr_right_m,w_tr_left_m`); later `#` lines are comments.

use super::RoadError;
use crate::units::{LengthUnit, hash_header};
use sttrack::road::{Alignment, FitError, FitOptions, FitReport, fit_points, fit_report};

/// How to read and fit a path CSV.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CsvPathOptions {
    /// The spline fit (knot spacing, smoothing).
    pub fit: FitOptions,
    /// Unit of the `x, y` columns (default metres; latitude/longitude are always degrees).
    pub length_unit: LengthUnit,
}

impl CsvPathOptions {
    /// The options of a `[road]` section or the command line: the fit's defaults where
    /// `knot_spacing_m` (m) or `smoothing` are not given.
    pub fn new(
        length_unit: LengthUnit,
        knot_spacing_m: Option<f64>,
        smoothing: Option<f64>,
        closed: bool,
    ) -> Self {
        let d = FitOptions::default();
        Self {
            fit: FitOptions {
                knot_spacing_m: knot_spacing_m.unwrap_or(d.knot_spacing_m),
                smoothing: smoothing.unwrap_or(d.smoothing),
                closed,
            },
            length_unit,
        }
    }
}

const X_NAMES: &[&str] = &["x", "x_m", "east", "easting", "east_m"];
const Y_NAMES: &[&str] = &["y", "y_m", "north", "northing", "north_m"];

pub(crate) fn read_points(
    text: &str,
    name: &str,
    unit: LengthUnit,
) -> Result<Vec<(f64, f64)>, RoadError> {
    let err = |line: usize, message: String| RoadError::Line {
        file: name.to_string(),
        line,
        message,
    };
    let text = hash_header(text.as_bytes());
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(&*text);
    let headers = rdr
        .headers()
        .map_err(|e| err(1, format!("unreadable header: {e}")))?
        .clone();
    let col = |names: &[&str]| {
        headers
            .iter()
            .position(|h| names.iter().any(|n| h.eq_ignore_ascii_case(n)))
    };
    let (ix, iy, geo) = match (col(X_NAMES), col(Y_NAMES)) {
        (Some(x), Some(y)) => (x, y, false),
        _ => match (col(&["lat", "latitude"]), col(&["lon", "lng", "longitude"])) {
            (Some(la), Some(lo)) => (lo, la, true),
            _ => {
                let found: Vec<&str> = headers.iter().collect();
                return Err(err(
                    1,
                    format!(
                        "expected columns `x, y` ({} / {}) or `latitude, longitude`; found `{}`",
                        X_NAMES.join(", "),
                        Y_NAMES.join(", "),
                        found.join(",")
                    ),
                ));
            }
        },
    };
    let scale = unit.metres();
    let mut pts = Vec::new();
    let mut origin = None;
    for (k, rec) in rdr.records().enumerate() {
        let line = rec
            .as_ref()
            .ok()
            .and_then(|r| r.position())
            .map_or(k + 2, |p| p.line() as usize);
        let rec = rec.map_err(|e| err(line, format!("unreadable row: {e}")))?;
        let get = |i: usize, what: &str| -> Result<f64, RoadError> {
            let s = rec.get(i).unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(line, format!("expected a number for {what}, got {s:?}")))
        };
        let a = get(ix, if geo { "longitude" } else { "x" })?;
        let b = get(iy, if geo { "latitude" } else { "y" })?;
        if geo {
            if !(-90.0..=90.0).contains(&b) || !(-180.0..=180.0).contains(&a) {
                return Err(err(
                    line,
                    format!("latitude/longitude out of range: {b}, {a}"),
                ));
            }
            let (la0, lo0) = *origin.get_or_insert((b.to_radians(), a.to_radians()));
            let (e, n, _) = map_3d::geodetic2enu(
                b.to_radians(),
                a.to_radians(),
                0.0,
                la0,
                lo0,
                0.0,
                map_3d::Ellipsoid::WGS84,
            );
            pts.push((e, n));
        } else {
            pts.push((a * scale, b * scale));
        }
    }
    Ok(pts)
}

/// The error of a fit of the points of file `name`.
pub(crate) fn fit_err(name: &str) -> impl FnOnce(FitError) -> RoadError + '_ {
    move |e| match e {
        FitError::Geometry(cause) => RoadError::Geometry {
            file: name.to_string(),
            cause,
        },
        other => RoadError::Line {
            file: name.to_string(),
            line: 1,
            message: other.to_string(),
        },
    }
}

/// Fits the path of a CSV text `text` named `name` into an alignment starting at station 0.
///
/// ```
/// use sttrack::road::ReferencePath;
/// use sttrack_io::road::{fit_path, CsvPathOptions};
/// // a quarter circle of radius 50 m, one point per metre, with ±1 cm zig-zag noise
/// let mut csv = String::from("x,y\n");
/// for i in 0..=78 {
///     let t = i as f64 / 50.0;
///     let r = 50.0 + if i % 2 == 0 { 0.01 } else { -0.01 };
///     csv += &format!("{},{}\n", r * t.sin(), 50.0 - r * t.cos());
/// }
/// let a = fit_path(&csv, "arc.csv", &CsvPathOptions::default()).unwrap();
/// assert!((a.length() - 78.0).abs() < 0.1);
/// let k = a.pose_at(39.0).curvature;
/// assert!((k - 0.02).abs() < 0.001, "{k}");
/// ```
pub fn fit_path(text: &str, name: &str, opts: &CsvPathOptions) -> Result<Alignment, RoadError> {
    Ok(fit_path_report(text, name, opts)?.0)
}

/// [`fit_path`], with how well the fit follows the points ([`FitReport::warnings`]).
pub fn fit_path_report(
    text: &str,
    name: &str,
    opts: &CsvPathOptions,
) -> Result<(Alignment, FitReport), RoadError> {
    let pts = read_points(text, name, opts.length_unit)?;
    let a = fit_points(&pts, &opts.fit).map_err(fit_err(name))?;
    let report = fit_report(&a, &pts, opts.fit.closed);
    Ok((a, report))
}
