//! Smooth alignments fitted to points: a cubic smoothing P-spline in chord length.
//!
//! The points are parameterised by their cumulative chord length and fitted by a uniform cubic
//! B-spline (knots [`FitOptions::knot_spacing_m`] apart) with a second-difference penalty
//! weighted by [`FitOptions::smoothing`], solved by a banded Cholesky factorisation in
//! coordinates about the middle of the points' bounding box (survey coordinates would cost the
//! solve digits: a line of points with a 5 km gap at 650 km east, 5800 km north fits to 1 µm
//! about its middle, and 17 m too long in the raw coordinates). The spline
//! is C², so heading and curvature are continuous; the penalty keeps measurement noise from
//! turning into curvature spikes. Each knot interval becomes one `paramPoly3` element stationed
//! by its exact arc length; the alignment starts at station 0.

use super::gaps::{PathGap, gap_warning, path_gaps};
use super::{Alignment, AlignmentError, Element, Geometry, ParamCurve};
use thiserror::Error;

/// Options of [`fit_points`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Knot spacing, m (default 2). Smaller follows the data more closely (and its noise).
    pub knot_spacing_m: f64,
    /// Weight of the second-difference penalty relative to the data (default 1). Larger is
    /// smoother (and cuts corners); 0 is a least-squares spline. On the 1 m Tartu recording the
    /// defaults fit the points to 2 cm RMS, and 5 cm of added noise changes the curvature by at
    /// most 0.015 1/m.
    pub smoothing: f64,
    /// A closed track (default false): the points are a loop (the last joins the first, a
    /// repeated first point is dropped) and the fit is a periodic spline, so position, heading
    /// and curvature are continuous across the start line.
    pub closed: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            knot_spacing_m: 2.0,
            smoothing: 1.0,
            closed: false,
        }
    }
}

/// Why points could not be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FitError {
    /// Fewer distinct points (more than 1 µm apart) than the fit needs.
    #[error("a path needs at least {needed} distinct points, got {got}")]
    TooFewPoints {
        /// Points needed.
        needed: usize,
        /// Distinct points given.
        got: usize,
    },
    /// A point is NaN or infinite.
    #[error("point {index} is not finite")]
    NotFinite {
        /// 0-based index of the point.
        index: usize,
    },
    /// Knot spacing not positive or smoothing negative.
    #[error(
        "knot spacing must be positive and smoothing non-negative (got {knot_spacing_m} m, {smoothing})"
    )]
    BadOptions {
        /// The knot spacing given, m.
        knot_spacing_m: f64,
        /// The smoothing given.
        smoothing: f64,
    },
    /// The path needs more than [`MAX_KNOTS`] knot intervals at the knot spacing.
    #[error(
        "path of {length_m:.3e} m needs more than {MAX_KNOTS} knot intervals at {knot_spacing_m} m spacing: split it or use a larger knot spacing"
    )]
    TooManyKnots {
        /// Chord length of the points, m.
        length_m: f64,
        /// The knot spacing, m.
        knot_spacing_m: f64,
    },
    /// The normal equations are not positive definite.
    #[error("path fit is singular (points too few for the knot spacing)")]
    Singular,
    /// The fitted path is more than [`MAX_FIT_LENGTH_RATIO`] times as long as the polyline
    /// through its points: the solve lost its accuracy (points far too sparse for the knot
    /// spacing, such as six points in two clusters 45 km apart at 2 m knots) and the spline
    /// wanders far from them.
    #[error(
        "the fitted path is {fit_length_m:.3e} m long, more than {MAX_FIT_LENGTH_RATIO} times its points' polyline ({polyline_length_m:.3e} m): the fit is unstable (points too sparse for the knot spacing); use a larger knot spacing"
    )]
    Unstable {
        /// Length of the fitted alignment, m.
        fit_length_m: f64,
        /// Length of the polyline through the distinct points (with the closing chord of a
        /// closed track), m.
        polyline_length_m: f64,
    },
    /// A fitted segment has no length.
    #[error("degenerate fitted segment {0}")]
    Degenerate(usize),
    /// The fitted elements do not form an alignment.
    #[error(transparent)]
    Geometry(#[from] AlignmentError),
}

/// Largest ratio of a fit's length to the length of the polyline through its points
/// ([`FitError::Unstable`]): 3. A smoothing spline follows the polyline or cuts its corners;
/// measured ratios run from 0.04 (a path running back on itself) through 1.0 (the 1 m Tartu
/// recording, and every 100th of its points: 1.017) to 1.065 (the corners of a 100 m square),
/// where the ill-conditioned fit of six points in two clusters 45 km apart at 2 m knots
/// measures 7.6.
pub const MAX_FIT_LENGTH_RATIO: f64 = 3.0;

/// Most knot intervals a fit may have ([`FitError::TooManyKnots`]): 250,000, a 500 km path at
/// the default 2 m spacing. Measured in a release build on a winding path of 1 m points whose
/// polyline is 490 km (245,000 intervals): the fit takes 0.25 s, its [`fit_report`] 0.6 s, and
/// the whole run peaks at 135 MB. Longer drives are better split, or fitted with a larger
/// spacing.
pub const MAX_KNOTS: usize = 250_000;

/// Points with consecutive duplicates (closer than 1 µm) removed.
fn distinct(points: &[(f64, f64)]) -> Result<Vec<(f64, f64)>, FitError> {
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for (index, &p) in points.iter().enumerate() {
        if !(p.0.is_finite() && p.1.is_finite()) {
            return Err(FitError::NotFinite { index });
        }
        if pts
            .last()
            .is_none_or(|q: &(f64, f64)| (q.0 - p.0).hypot(q.1 - p.1) > 1e-6)
        {
            pts.push(p);
        }
    }
    Ok(pts)
}

/// The middle of the points' bounding box, m.
fn bbox_middle(pts: &[(f64, f64)]) -> (f64, f64) {
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for &(x, y) in pts {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    if pts.is_empty() {
        return (0.0, 0.0);
    }
    (0.5 * lo.0 + 0.5 * hi.0, 0.5 * lo.1 + 0.5 * hi.1)
}

/// Cumulative chord length of the points.
fn chord_lengths(pts: &[(f64, f64)]) -> Vec<f64> {
    let mut t = Vec::with_capacity(pts.len());
    t.push(0.0);
    for w in pts.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        t.push(t.last().copied().unwrap_or(0.0) + d);
    }
    t
}

/// Uniform cubic B-spline basis values at local parameter `tau` in [0, 1].
fn basis(tau: f64) -> [f64; 4] {
    let u = 1.0 - tau;
    [
        u * u * u / 6.0,
        (3.0 * tau * tau * tau - 6.0 * tau * tau + 4.0) / 6.0,
        (-3.0 * tau * tau * tau + 3.0 * tau * tau + 3.0 * tau + 1.0) / 6.0,
        tau * tau * tau / 6.0,
    ]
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
                sum -= a[i][m + w - i] * a[j][m + w - j];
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

/// Solves the penalised least-squares problem: B-spline control points (x, y) of `m` knot
/// intervals of width `h` for points `pts` at chord parameters `t`.
fn solve_control_points(
    pts: &[(f64, f64)],
    t: &[f64],
    m: usize,
    h: f64,
    smoothing: f64,
) -> Result<(Vec<f64>, Vec<f64>), FitError> {
    let n = m + 3;
    let w = 3;
    let mut a = vec![vec![0.0; w + 1]; n];
    let mut bx = vec![0.0; n];
    let mut by = vec![0.0; n];
    for (&(px, py), &tj) in pts.iter().zip(t) {
        let i = ((tj / h).floor() as usize).min(m - 1);
        let tau = tj / h - i as f64;
        let b = basis(tau);
        for p in 0..4 {
            for q in 0..=p {
                a[i + p][w - (p - q)] += b[p] * b[q];
            }
            bx[i + p] += b[p] * px;
            by[i + p] += b[p] * py;
        }
    }
    let lambda = smoothing * (pts.len() as f64 / m as f64);
    let d = [1.0, -2.0, 1.0];
    for i in 0..n.saturating_sub(2) {
        for p in 0..3 {
            for q in 0..=p {
                a[i + p][w - (p - q)] += lambda * d[p] * d[q];
            }
        }
    }
    let mut rhs = vec![bx, by];
    if !banded_cholesky_solve(&mut a, w, &mut rhs) {
        return Err(FitError::Singular);
    }
    let by = rhs.pop().unwrap_or_default();
    let bx = rhs.pop().unwrap_or_default();
    Ok((bx, by))
}

/// Monomial coefficients of one uniform cubic B-spline segment from its 4 control values.
fn monomial(c: &[f64]) -> [f64; 4] {
    [
        (c[0] + 4.0 * c[1] + c[2]) / 6.0,
        (-3.0 * c[0] + 3.0 * c[2]) / 6.0,
        (3.0 * c[0] - 6.0 * c[1] + 3.0 * c[2]) / 6.0,
        (-c[0] + 3.0 * c[1] - 3.0 * c[2] + c[3]) / 6.0,
    ]
}

/// Position of cyclic index `k` (0..m) in the interleaved order 0, m−1, 1, m−2, …, which
/// turns a cyclic band of half-width 3 into an ordinary band of half-width 7.
fn interleave(k: usize, m: usize) -> usize {
    if 2 * k < m {
        2 * k
    } else {
        2 * (m - 1 - k) + 1
    }
}

/// Periodic penalised least squares: `m` cyclic control points (x, y) for points `pts` at
/// chord parameters `t` over a loop of `m` intervals of width `h`.
fn solve_cyclic(
    pts: &[(f64, f64)],
    t: &[f64],
    m: usize,
    h: f64,
    smoothing: f64,
) -> Result<(Vec<f64>, Vec<f64>), FitError> {
    const W: usize = 7;
    let mut a = vec![vec![0.0; W + 1]; m];
    let mut bx = vec![0.0; m];
    let mut by = vec![0.0; m];
    let mut add = |i: usize, j: usize, v: f64| {
        let (pi, pj) = (interleave(i % m, m), interleave(j % m, m));
        let (r, c) = if pi >= pj { (pi, pj) } else { (pj, pi) };
        a[r][W - (r - c)] += v;
    };
    for (&(px, py), &tj) in pts.iter().zip(t) {
        let i = ((tj / h).floor() as usize).min(m - 1);
        let b = basis(tj / h - i as f64);
        for p in 0..4 {
            for q in 0..=p {
                // diagonal once, off-diagonal pairs once into the lower band
                let v = b[p] * b[q];
                if (i + p) % m == (i + q) % m && p != q {
                    add(i + p, i + q, 2.0 * v);
                } else {
                    add(i + p, i + q, v);
                }
            }
            bx[interleave((i + p) % m, m)] += b[p] * px;
            by[interleave((i + p) % m, m)] += b[p] * py;
        }
    }
    let lambda = smoothing * (pts.len() as f64 / m as f64);
    let d = [1.0, -2.0, 1.0];
    for i in 0..m {
        for p in 0..3 {
            for q in 0..=p {
                add(i + p, i + q, lambda * d[p] * d[q]);
            }
        }
    }
    let mut rhs = vec![bx, by];
    if !banded_cholesky_solve(&mut a, W, &mut rhs) {
        return Err(FitError::Singular);
    }
    let un = |v: &[f64]| (0..m).map(|k| v[interleave(k, m)]).collect::<Vec<f64>>();
    Ok((un(&rhs[0]), un(&rhs[1])))
}

/// The elements of a spline from its control points: interval `i` uses `c[i..i+4]`
/// (indices modulo the length for a closed spline).
fn spline_elements(
    cx: &[f64],
    cy: &[f64],
    m: usize,
    origin: (f64, f64),
) -> Result<Vec<Element>, FitError> {
    let n = cx.len();
    let mut elements = Vec::with_capacity(m);
    for i in 0..m {
        let pick = |c: &[f64]| [c[i % n], c[(i + 1) % n], c[(i + 2) % n], c[(i + 3) % n]];
        let (mut u, mut v) = (monomial(&pick(cx)), monomial(&pick(cy)));
        let (x0, y0) = (u[0], v[0]);
        u[0] = 0.0;
        v[0] = 0.0;
        let (curve, len) = ParamCurve::cubic_segment(u, v, 1.0);
        if len.is_nan() || len <= 0.0 {
            return Err(FitError::Degenerate(i));
        }
        elements.push(Element {
            x: origin.0 + x0,
            y: origin.1 + y0,
            heading: 0.0,
            length: len,
            geometry: Geometry::ParamPoly3(curve),
        });
    }
    Ok(elements)
}

/// Fits an alignment (station 0 at the first point) to planar points in travel order, ENU m.
///
/// Needs at least 4 distinct points. See the module docs for the method; [`FitOptions`] for
/// the knobs.
///
/// ```
/// use sttrack::road::{fit_points, FitOptions, ReferencePath};
/// // a quarter circle of radius 50 m, one point per metre, with ±1 cm zig-zag noise
/// let pts: Vec<(f64, f64)> = (0..=78)
///     .map(|i| {
///         let t = i as f64 / 50.0;
///         let r = 50.0 + if i % 2 == 0 { 0.01 } else { -0.01 };
///         (r * t.sin(), 50.0 - r * t.cos())
///     })
///     .collect();
/// let a = fit_points(&pts, &FitOptions::default()).unwrap();
/// assert!((a.length() - 78.0).abs() < 0.1);
/// assert!((a.pose_at(39.0).curvature - 0.02).abs() < 0.001);
/// ```
pub fn fit_points(points: &[(f64, f64)], opts: &FitOptions) -> Result<Alignment, FitError> {
    let mut pts = distinct(points)?;
    if opts.closed
        && pts.len() > 1
        && let (Some(f), Some(l)) = (pts.first().copied(), pts.last().copied())
        && (f.0 - l.0).hypot(f.1 - l.1) <= 1e-6
    {
        pts.pop();
    }
    if pts.len() < 4 {
        return Err(FitError::TooFewPoints {
            needed: 4,
            got: pts.len(),
        });
    }
    if opts.knot_spacing_m.is_nan()
        || opts.knot_spacing_m <= 0.0
        || opts.smoothing.is_nan()
        || opts.smoothing < 0.0
    {
        return Err(FitError::BadOptions {
            knot_spacing_m: opts.knot_spacing_m,
            smoothing: opts.smoothing,
        });
    }
    // solved about the middle of the points' bounding box (see the module docs)
    let origin = bbox_middle(&pts);
    for p in &mut pts {
        *p = (p.0 - origin.0, p.1 - origin.1);
    }
    let t = chord_lengths(&pts);
    let closing = match (pts.first(), pts.last()) {
        (Some(f), Some(l)) if opts.closed => (f.0 - l.0).hypot(f.1 - l.1),
        _ => 0.0,
    };
    let total = t.last().copied().unwrap_or(0.0) + closing;
    let knots = (total / opts.knot_spacing_m).ceil();
    if !knots.is_finite() || knots > MAX_KNOTS as f64 {
        return Err(FitError::TooManyKnots {
            length_m: total,
            knot_spacing_m: opts.knot_spacing_m,
        });
    }
    // a closed loop needs at least 8 intervals so that the 4 control points of each are distinct
    let m = (knots as usize).max(if opts.closed { 8 } else { 1 });
    let h = total / m as f64;
    let (cx, cy) = if opts.closed {
        solve_cyclic(&pts, &t, m, h, opts.smoothing)?
    } else {
        solve_control_points(&pts, &t, m, h, opts.smoothing)?
    };
    let a = Alignment::from_placed(0.0, spline_elements(&cx, &cy, m, origin)?)?;
    let fit_length_m = super::ReferencePath::length(&a);
    if fit_length_m.is_nan() || fit_length_m > MAX_FIT_LENGTH_RATIO * total {
        return Err(FitError::Unstable {
            fit_length_m,
            polyline_length_m: total,
        });
    }
    Ok(a)
}

/// How well a fit follows its points ([`fit_report`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Largest distance from the fitted alignment of the input polyline (its points, and
    /// points on each chord at most 1 m apart), m; beyond an end: the distance to that end.
    pub max_deviation_m: f64,
    /// 0-based index of the input point at (or just before) that place.
    pub max_deviation_index: usize,
    /// 0-based indices of points where the path reverses (the chords before and after turn by
    /// more than 90°).
    pub reversals: Vec<usize>,
    /// Chords far longer than the points' spacing, which the fit bridges with no point to
    /// follow ([`path_gaps`]; a closed track's closing chord included).
    pub gaps: Vec<PathGap>,
    /// Median spacing of the points, m (the chords longer than 1 µm).
    pub median_spacing_m: f64,
}

/// Largest deviation worth a warning, m ([`FitReport::warnings`]).
pub const FIT_WARN_DEVIATION_M: f64 = 0.5;

impl FitReport {
    /// Warning texts: a deviation above [`FIT_WARN_DEVIATION_M`], each reversal (at most
    /// five listed) and each gap (at most five, then their count). Point numbers are 1-based.
    pub fn warnings(&self) -> Vec<String> {
        let mut w: Vec<String> = self
            .gaps
            .iter()
            .take(5)
            .map(|g| gap_warning(g, self.median_spacing_m))
            .collect();
        if self.gaps.len() > 5 {
            w.push(format!("{} gaps in all", self.gaps.len()));
        }
        if self.max_deviation_m > FIT_WARN_DEVIATION_M {
            w.push(format!(
                "the fitted path strays {:.3} m from point {} (more than {FIT_WARN_DEVIATION_M} m): use a smaller knot spacing or smoothing",
                self.max_deviation_m,
                self.max_deviation_index + 1
            ));
        }
        if !self.reversals.is_empty() {
            let list: Vec<String> = self
                .reversals
                .iter()
                .take(5)
                .map(|i| (i + 1).to_string())
                .collect();
            w.push(format!(
                "the points reverse direction at point {}{} ({} reversal(s)): a path must run one way",
                list.join(", "),
                if self.reversals.len() > 5 { ", …" } else { "" },
                self.reversals.len()
            ));
        }
        w
    }
}

/// Points where the polyline through `points` turns by more than 90° (0-based, duplicates
/// closer than 1 µm skipped).
pub fn reversals(points: &[(f64, f64)]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut prev: Option<(usize, (f64, f64))> = None; // (index, chord into it)
    let mut last: Option<(usize, (f64, f64))> = None; // last distinct point
    for (i, &p) in points.iter().enumerate() {
        let Some((j, q)) = last else {
            last = Some((i, p));
            continue;
        };
        let d = (p.0 - q.0, p.1 - q.1);
        if d.0.hypot(d.1) <= 1e-6 {
            continue;
        }
        if let Some((_, din)) = prev
            && din.0 * d.0 + din.1 * d.1 < 0.0
        {
            out.push(j);
        }
        prev = Some((i, d));
        last = Some((i, p));
    }
    out
}

/// Distance of `(x, y)` from the fit (the foot's offset, or beyond an end the distance to the
/// nearer end) and the foot's station, projected from the station `hint`.
fn deviation(a: &Alignment, ends: &[(f64, f64); 2], x: f64, y: f64, hint: f64) -> (f64, f64) {
    use super::ReferencePath;
    match a.project(x, y, Some(hint)) {
        Some(q) => (q.offset.abs(), q.pose.s),
        None => {
            let [p0, p1] = ends;
            (
                (x - p0.0).hypot(y - p0.1).min((x - p1.0).hypot(y - p1.1)),
                hint,
            )
        }
    }
}

/// Measures a fit against its points: the largest deviation, the reversals and the gaps
/// (`closed`: the closing chord too, as [`FitOptions::closed`] fits it).
///
/// The points run in travel order from the fit's start: each is projected from the foot of
/// the one before, the first from the start (so the projection samples, which a search
/// without a hint builds for the whole path, are built only where Newton fails). Then each
/// chord's points at most 1 m apart (at most 10,000 a chord) are measured by bisection,
/// projected from the feet of the stretch's ends interpolated: the distance to the fit
/// changes no faster than the point moves, so a stretch whose ends lie `d_a` and `d_b` from
/// the fit, `l` apart, holds no point farther than `(d_a + d_b + l)/2`, and is skipped once
/// that is no more than the largest deviation found. A close fit skips little; a fit that
/// strays kilometres skips most of its chords.
pub fn fit_report(a: &Alignment, points: &[(f64, f64)], closed: bool) -> FitReport {
    use super::ReferencePath;
    let (p0, p1) = (a.pose_at(a.start_station()), a.pose_at(a.end_station()));
    let ends = [(p0.x, p0.y), (p1.x, p1.y)];
    let mut worst = (0.0_f64, 0);
    let note = |d: f64, i: usize, worst: &mut (f64, usize)| {
        if d > worst.0 || d.is_nan() {
            *worst = (d, i);
        }
    };
    let mut at = Vec::with_capacity(points.len());
    let mut hint = a.start_station();
    for (i, &(x, y)) in points.iter().enumerate() {
        let (d, s) = deviation(a, &ends, x, y, hint);
        note(d, i, &mut worst);
        hint = s;
        at.push((d, s));
    }
    for (i, (w, e)) in points.windows(2).zip(at.windows(2)).enumerate() {
        let ((x, y), (nx, ny)) = (w[0], w[1]);
        let chord = (nx - x).hypot(ny - y);
        let n = (chord.ceil() as usize).min(10_000);
        let step = chord / n.max(1) as f64;
        let mut stack = vec![(0, e[0], n, e[1])];
        while let Some((ka, (da, sa), kb, (db, sb))) = stack.pop() {
            if kb - ka < 2 || (da + db + (kb - ka) as f64 * step) / 2.0 <= worst.0 {
                continue;
            }
            let km = ka + (kb - ka) / 2;
            let u = km as f64 / n as f64;
            let f = (km - ka) as f64 / (kb - ka) as f64;
            let (dm, sm) = deviation(
                a,
                &ends,
                x + u * (nx - x),
                y + u * (ny - y),
                sa + f * (sb - sa),
            );
            note(dm, i, &mut worst);
            stack.push((km, (dm, sm), kb, (db, sb)));
            stack.push((ka, (da, sa), km, (dm, sm)));
        }
    }
    let (gaps, median_spacing_m) = path_gaps(points, closed);
    FitReport {
        max_deviation_m: worst.0,
        max_deviation_index: worst.1,
        reversals: reversals(points),
        gaps,
        median_spacing_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::ReferencePath;

    /// Points on a straight line have a zero second-difference penalty, so the exact fit is
    /// that line. Two 100 m runs of 1 m points 5 km apart at survey coordinates (650 km east,
    /// 5800 km north): solved about their middle, the fit stays on the line to 1 µm and its
    /// length is the 5200 m between the end points. (Solved in the raw coordinates, the
    /// same fit came out 5217.4 m long.)
    #[test]
    fn a_line_with_a_gap_at_survey_coordinates_fits_exactly() {
        let (sn, cs) = 0.3_f64.sin_cos();
        let mut s: Vec<f64> = (0..=100).map(f64::from).collect();
        s.extend((0..=100).map(|i| 5100.0 + f64::from(i)));
        let pts: Vec<(f64, f64)> = s
            .iter()
            .map(|&s| (650_000.0 + s * cs, 5_800_000.0 + s * sn))
            .collect();
        let a = fit_points(&pts, &FitOptions::default()).unwrap();
        assert!((a.length() - 5200.0).abs() < 1e-6, "{}", a.length());
        for i in 0..=5200 {
            let p = a.pose_at(f64::from(i));
            let off = -(p.x - 650_000.0) * sn + (p.y - 5_800_000.0) * cs;
            assert!(off.abs() < 1e-6, "station {i}: {off}");
        }
    }

    /// Six points, two clusters 45 km apart with a sharp turn inside the second: at 2 m knots
    /// (23,312 intervals for six points) the solve loses its accuracy and the fit is refused
    /// as unstable; at 200 m knots the same points fit, within 1.1 times the polyline.
    #[test]
    fn a_wandering_fit_of_sparse_points_is_refused() {
        let pts: [(f64, f64); 6] = [
            (6057.374701678622, 1877.7761142552363),
            (50843.323576302275, 76.36236323966364),
            (50828.81029757094, 71.68128331470103),
            (50833.55662945758, 67.48688036683703),
            (50691.18877378181, 1809.313763501706),
            (50705.799841892935, 1837.1795954511517),
        ];
        let poly: f64 = pts
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        match fit_points(&pts, &FitOptions::default()) {
            Err(FitError::Unstable {
                fit_length_m,
                polyline_length_m,
            }) => {
                assert!((polyline_length_m - poly).abs() < 1e-6 * poly);
                assert!(fit_length_m > MAX_FIT_LENGTH_RATIO * poly);
            }
            other => panic!("{other:?}"),
        }
        let wide = FitOptions {
            knot_spacing_m: 200.0,
            ..FitOptions::default()
        };
        let a = fit_points(&pts, &wide).unwrap();
        assert!(a.length() < 1.1 * poly, "{} {poly}", a.length());
    }

    /// A path 500,010 m long needs 250,005 intervals at 2 m: refused before any solve.
    #[test]
    fn a_path_of_too_many_knot_intervals_is_refused() {
        let pts = [(0.0, 0.0), (100.0, 0.0), (200.0, 0.0), (500_010.0, 0.0)];
        let e = fit_points(&pts, &FitOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "path of 5.000e5 m needs more than 250000 knot intervals at 2 m spacing: split it or use a larger knot spacing"
        );
    }
}
