//! Recorded path CSV → smooth alignment.
//!
//! The points (columns `x, y`, or `lat|latitude, lon|lng|longitude` in degrees, converted to a
//! local ENU frame at the first point with `map_3d`) are fitted by a cubic smoothing P-spline
//! in chord length (uniform knots, second-difference penalty, banded Cholesky solve). The
//! spline is C², so heading and curvature are continuous; the penalty keeps GNSS noise from
//! turning into curvature spikes. Each knot interval becomes one `paramPoly3` element stationed
//! by its exact arc length.

use super::{RoadError, geometry_err};
use sttrack::road::{Alignment, Element, Geometry, ParamCurve};

/// Fitting options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CsvPathOptions {
    /// Knot spacing, m (default 2). Smaller follows the data more closely.
    pub knot_spacing_m: f64,
    /// Weight of the second-difference penalty relative to the data (default 1). Larger is
    /// smoother (and cuts corners); 0 is a least-squares spline. On the 1 m Tartu recording the
    /// defaults fit the points to 2 cm RMS, and 5 cm of added noise changes the curvature by at
    /// most 0.01 1/m.
    pub smoothing: f64,
}

impl Default for CsvPathOptions {
    fn default() -> Self {
        CsvPathOptions {
            knot_spacing_m: 2.0,
            smoothing: 1.0,
        }
    }
}

fn read_points(text: &str, name: &str) -> Result<Vec<(f64, f64)>, RoadError> {
    let err = |line: usize, message: String| RoadError::Line {
        file: name.to_string(),
        line,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| err(1, format!("unreadable header: {e}")))?
        .clone();
    let col = |names: &[&str]| {
        headers
            .iter()
            .position(|h| names.iter().any(|n| h.eq_ignore_ascii_case(n)))
    };
    let (ix, iy, geo) = match (
        col(&["x", "east", "easting"]),
        col(&["y", "north", "northing"]),
    ) {
        (Some(x), Some(y)) => (x, y, false),
        _ => match (col(&["lat", "latitude"]), col(&["lon", "lng", "longitude"])) {
            (Some(la), Some(lo)) => (lo, la, true),
            _ => {
                return Err(err(
                    1,
                    "expected columns `x, y` or `latitude, longitude`".into(),
                ));
            }
        },
    };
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
            pts.push((a, b));
        }
    }
    Ok(pts)
}

/// Banded symmetric positive definite solve (half-bandwidth `w`), in place on `rhs` columns.
fn banded_cholesky_solve(a: &mut [Vec<f64>], w: usize, rhs: &mut [Vec<f64>]) -> bool {
    // a[i][k] holds A[i][i - w + k] for k in 0..=w (lower band)
    let n = a.len();
    for i in 0..n {
        for k in 0..=w {
            let j = i + k;
            if j < w {
                continue;
            }
            let j = j - w; // column index
            if j > i {
                continue;
            }
            let mut sum = a[i][k];
            let lo = i.saturating_sub(w).max(j.saturating_sub(w));
            for m in lo..j {
                let lim = a[i][m + w - i];
                let ljm = a[j][m + w - j];
                sum -= lim * ljm;
            }
            if j == i {
                if sum <= 0.0 {
                    return false;
                }
                a[i][w] = sum.sqrt();
            } else {
                a[i][k] = sum / a[j][w];
            }
        }
    }
    for b in rhs.iter_mut() {
        for i in 0..n {
            let mut s = b[i];
            for m in i.saturating_sub(w)..i {
                s -= a[i][m + w - i] * b[m];
            }
            b[i] = s / a[i][w];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for m in i + 1..(i + w + 1).min(n) {
                s -= a[m][i + w - m] * b[m];
            }
            b[i] = s / a[i][w];
        }
    }
    true
}

/// Fits a recorded path CSV (see the module docs) with default options.
pub(crate) fn fit_path_default(text: &str, name: &str) -> Result<Alignment, RoadError> {
    fit_path(text, name, &CsvPathOptions::default())
}

/// Fits the path of a CSV text `text` named `name` into an alignment starting at station 0.
pub fn fit_path(text: &str, name: &str, opts: &CsvPathOptions) -> Result<Alignment, RoadError> {
    let raw = read_points(text, name)?;
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(raw.len());
    for p in raw {
        if pts
            .last()
            .is_none_or(|q: &(f64, f64)| (q.0 - p.0).hypot(q.1 - p.1) > 1e-6)
        {
            pts.push(p);
        }
    }
    let err = |message: String| RoadError::Line {
        file: name.to_string(),
        line: 1,
        message,
    };
    if pts.len() < 4 {
        return Err(err(format!(
            "a path needs at least 4 distinct points, got {}",
            pts.len()
        )));
    }
    let mut t = vec![0.0];
    for w in pts.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        t.push(t.last().copied().unwrap_or(0.0) + d);
    }
    let total = t.last().copied().unwrap_or(0.0);
    if opts.knot_spacing_m.is_nan()
        || opts.knot_spacing_m <= 0.0
        || opts.smoothing.is_nan()
        || opts.smoothing < 0.0
    {
        return Err(err(
            "knot spacing must be positive and smoothing non-negative".into(),
        ));
    }
    let m = ((total / opts.knot_spacing_m).ceil() as usize).max(1);
    let h = total / m as f64;
    let n = m + 3;
    let w = 3;
    let mut a = vec![vec![0.0; w + 1]; n];
    let mut bx = vec![0.0; n];
    let mut by = vec![0.0; n];
    let basis = |tau: f64| {
        let u = 1.0 - tau;
        [
            u * u * u / 6.0,
            (3.0 * tau * tau * tau - 6.0 * tau * tau + 4.0) / 6.0,
            (-3.0 * tau * tau * tau + 3.0 * tau * tau + 3.0 * tau + 1.0) / 6.0,
            tau * tau * tau / 6.0,
        ]
    };
    for (j, &tj) in t.iter().enumerate() {
        let i = ((tj / h).floor() as usize).min(m - 1);
        let tau = tj / h - i as f64;
        let b = basis(tau);
        for p in 0..4 {
            for q in 0..=p {
                a[i + p][w - (p - q)] += b[p] * b[q];
            }
            bx[i + p] += b[p] * pts[j].0;
            by[i + p] += b[p] * pts[j].1;
        }
    }
    let lambda = opts.smoothing * (pts.len() as f64 / m as f64);
    for i in 0..n.saturating_sub(2) {
        let d = [1.0, -2.0, 1.0];
        for p in 0..3 {
            for q in 0..=p {
                a[i + p][w - (p - q)] += lambda * d[p] * d[q];
            }
        }
    }
    let mut rhs = vec![bx, by];
    if !banded_cholesky_solve(&mut a, w, &mut rhs) {
        return Err(err(
            "path fit is singular (points too few for the knot spacing)".into(),
        ));
    }
    let (cx, cy) = (&rhs[0], &rhs[1]);
    let mono = |c: &[f64]| {
        [
            (c[0] + 4.0 * c[1] + c[2]) / 6.0,
            (-3.0 * c[0] + 3.0 * c[2]) / 6.0,
            (3.0 * c[0] - 6.0 * c[1] + 3.0 * c[2]) / 6.0,
            (-c[0] + 3.0 * c[1] - 3.0 * c[2] + c[3]) / 6.0,
        ]
    };
    let mut elements = Vec::with_capacity(m);
    for i in 0..m {
        let mut u = mono(&cx[i..i + 4]);
        let mut v = mono(&cy[i..i + 4]);
        let (x0, y0) = (u[0], v[0]);
        u[0] = 0.0;
        v[0] = 0.0;
        let (curve, len) = ParamCurve::cubic_segment(u, v, 1.0);
        if len.is_nan() || len <= 0.0 {
            return Err(err(format!("degenerate fitted segment {i}")));
        }
        elements.push(Element {
            x: x0,
            y: y0,
            heading: 0.0,
            length: len,
            geometry: Geometry::ParamPoly3(curve),
        });
    }
    Alignment::from_placed(0.0, elements).map_err(geometry_err(name))
}
