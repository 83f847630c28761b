//! `.JD` PI files (HintCAD / EICAD) and the curve table (直线、曲线及转角表).
//!
//! Rows: `-1 X Y K0` start point and station; `3 X Y R_in L<Ls1> R L<Ls2> R_out` one PI
//! (radius ≥ 1e9 means infinite; a finite `R_in` / `R_out` with a spiral makes an egg-shaped
//! curve whose spiral runs between two finite radii); `-2 X Y` end point. X is north, Y east.
//!
//! Each curve (spiral – arc – spiral, any of them possibly absent, spirals possibly
//! asymmetric or between finite radii) is built exactly (Fresnel clothoids) in the frame of
//! its incoming tangent; its tangent lengths T1, T2 then follow from requiring that it starts on
//! the incoming and ends on the outgoing tangent: `T1·u_in + T2·u_out = chord(ZH → HZ)`. For
//! the symmetric textbook case this is `T = (R + p)·tan(α/2) + q`.

use super::{RoadError, geometry_err, parse_station};
use sttrack::road::{Alignment, Element, Geometry, clothoid_delta};

/// Radius at or above which a JD radius means "infinite" (a tangent).
const INFINITE_RADIUS: f64 = 1e9;

/// Overlap of consecutive curves (m) accepted as rounding in the table and treated as a zero
/// tangent (real tables have back-to-back spirals that overlap by ~2e-6 m).
const OVERLAP_TOLERANCE: f64 = 1e-4;

/// One curve of the PI table, all lengths in metres and stations in metres.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurveRow {
    /// PI number (1 = first PI after the start point).
    pub pi: usize,
    /// Survey X (north) of the PI, m.
    pub north: f64,
    /// Survey Y (east) of the PI, m.
    pub east: f64,
    /// Station of the PI (ZH + T1), m.
    pub station: f64,
    /// Deflection angle, degrees, right turn positive (Chinese convention).
    pub deflection_deg: f64,
    /// Circular radius R, m.
    pub radius: f64,
    /// Radius at the first spiral's start (`None` = infinite), m.
    pub radius_in: Option<f64>,
    /// Radius at the second spiral's end (`None` = infinite), m.
    pub radius_out: Option<f64>,
    /// First spiral length Ls1, m.
    pub ls1: f64,
    /// Second spiral length Ls2, m.
    pub ls2: f64,
    /// Shift of the circle by the first spiral, p1, m.
    pub p1: f64,
    /// Tangent increment of the first spiral, q1, m.
    pub q1: f64,
    /// Shift by the second spiral, p2, m.
    pub p2: f64,
    /// Tangent increment of the second spiral, q2, m.
    pub q2: f64,
    /// First tangent length T1 (PI → ZH), m.
    pub t1: f64,
    /// Second tangent length T2 (PI → HZ), m.
    pub t2: f64,
    /// Curve length L (ZH → HZ), m.
    pub length: f64,
    /// Length of the circular arc, m.
    pub arc_length: f64,
    /// External distance E (PI to the circle), m.
    pub external: f64,
    /// Correction J = T1 + T2 − L, m.
    pub correction: f64,
    /// Straight length from the previous HZ (or start) to this ZH, m.
    pub tangent_before: f64,
    /// ZH (ZY for a plain circle), m.
    pub zh: f64,
    /// HY, m (equals ZH without a first spiral).
    pub hy: f64,
    /// QZ = ZH + L/2, m.
    pub qz: f64,
    /// YH, m.
    pub yh: f64,
    /// HZ (YZ for a plain circle), m.
    pub hz: f64,
}

impl CurveRow {
    /// Whether the curve has no spirals (main points ZY / QZ / YZ).
    pub fn is_plain_circle(&self) -> bool {
        self.ls1 == 0.0 && self.ls2 == 0.0
    }
}

/// A parsed and computed PI table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PiTable {
    /// Start station, m.
    pub start_station: f64,
    /// Start point survey (X north, Y east), m.
    pub start: (f64, f64),
    /// End point survey (X north, Y east), m.
    pub end: (f64, f64),
    /// End station, m.
    pub end_station: f64,
    /// The curves.
    pub curves: Vec<CurveRow>,
    /// Length of the last straight (last HZ → end point), m.
    pub tangent_after: f64,
    #[serde(skip)]
    elements: Vec<Element>,
}

impl PiTable {
    /// The alignment through the table's elements (ENU: x = east, y = north).
    pub fn alignment(&self, name: &str) -> Result<Alignment, RoadError> {
        Alignment::from_placed(self.start_station, self.elements.clone())
            .map_err(geometry_err(name))
    }
}

struct Pi {
    line: usize,
    n: f64,
    e: f64,
    r_in: f64,
    ls1: f64,
    r: f64,
    ls2: f64,
    r_out: f64,
}

fn unit(dx: f64, dy: f64) -> (f64, f64) {
    let d = dx.hypot(dy);
    (dx / d, dy / d)
}

fn chain(
    x: f64,
    y: f64,
    h: f64,
    parts: &[(f64, f64, f64)],
) -> Result<(Vec<Element>, f64, f64, f64), sttrack::road::AlignmentError> {
    // parts: (length, k0, k1)
    let (mut x, mut y, mut h) = (x, y, h);
    let mut out = Vec::new();
    for &(l, k0, k1) in parts {
        if l <= 0.0 {
            continue;
        }
        let geometry = if k0 == 0.0 && k1 == 0.0 {
            Geometry::Line
        } else if k0 == k1 {
            Geometry::Arc { curvature: k0 }
        } else {
            Geometry::Clothoid {
                curvature_start: k0,
                curvature_end: k1,
            }
        };
        let e = Element {
            x,
            y,
            heading: h,
            length: l,
            geometry,
        };
        e.check(out.len())?;
        let p = e.end_pose();
        x = p.x;
        y = p.y;
        h = p.heading;
        out.push(e);
    }
    Ok((out, x, y, h))
}

/// Parses a `.JD` text and computes its curve table and elements.
///
/// ```
/// // one right-hand curve, R = 500 m with 100 m spirals, deflection 90°
/// let jd = "-1 0 0 K1+000\n3 1000 0 1e10 L100 500 L100 1e10\n-2 1000 1000\n";
/// let t = sttrack_io::road::parse_jd_table(jd, "demo.JD").unwrap();
/// let c = &t.curves[0];
/// assert!((c.deflection_deg - 90.0).abs() < 1e-9); // right turn positive
/// let (p, q) = (c.p1, c.q1);
/// let tangent = (500.0 + p) * (45f64).to_radians().tan() + q;
/// assert!((c.t1 - tangent).abs() < 1e-9 && (c.t2 - tangent).abs() < 1e-9);
/// assert!((c.zh - (2000.0 - c.t1)).abs() < 1e-9); // JD1 at K2+000
/// ```
pub fn parse_jd_table(text: &str, name: &str) -> Result<PiTable, RoadError> {
    let rows = read_rows(text, name)?;
    let (sn, se, k0) = rows.start;
    let (en, ee) = rows.end;
    let pis = &rows.pis;
    // PI positions in ENU (x = east, y = north)
    let mut pts = vec![(se, sn)];
    pts.extend(pis.iter().map(|p| (p.e, p.n)));
    pts.push((ee, en));
    check_distinct(&pts, pis, name)?;
    let pi_err = |pi: usize, message: String| RoadError::Pi {
        file: name.to_string(),
        pi,
        message,
    };
    let mut curves = Vec::with_capacity(pis.len());
    let mut elements = Vec::new();
    let mut station_prev_end = k0; // station of the previous HZ (or start)
    let mut pos_prev_end = pts[0]; // point of the previous HZ (or start)
    let mut t2_prev = 0.0;
    for (i, p) in pis.iter().enumerate() {
        let pi = i + 1;
        let (a, b) = (pts[i], pts[i + 1]);
        let fit = fit_curve(p, a, b, pts[i + 2]).map_err(|m| pi_err(pi, m))?;
        let dist_in = (b.0 - a.0).hypot(b.1 - a.1);
        let tangent = dist_in - t2_prev - fit.t1;
        if tangent < -OVERLAP_TOLERANCE {
            return Err(pi_err(
                pi,
                format!(
                    "tangent JD{}→JD{pi} is {dist_in:.6} m, shorter than T2(JD{}) + T1(JD{pi}) = {:.6} m (curves overlap)",
                    pi - 1,
                    pi - 1,
                    t2_prev + fit.t1
                ),
            ));
        }
        let tangent = snap_tangent(tangent);
        // the straight before the curve
        elements.extend(straight(pos_prev_end, fit.h_in, tangent).map_err(|e| pi_err(pi, e))?);
        let zh_pt = (b.0 - fit.t1 * fit.u_in.0, b.1 - fit.t1 * fit.u_in.1);
        let (curve_elems, _, _, _) =
            chain(zh_pt.0, zh_pt.1, fit.h_in, &fit.parts).map_err(|e| pi_err(pi, e.to_string()))?;
        elements.extend(curve_elems);
        let row = curve_row(p, pi, &fit, b, zh_pt, station_prev_end + tangent, tangent)
            .map_err(|m| pi_err(pi, m))?;
        station_prev_end = row.hz;
        pos_prev_end = (b.0 + fit.t2 * fit.u_out.0, b.1 + fit.t2 * fit.u_out.1);
        t2_prev = fit.t2;
        curves.push(row);
    }
    let n = pts.len();
    let (a, b) = (pts[n - 2], pts[n - 1]);
    let dist = (b.0 - a.0).hypot(b.1 - a.1);
    let tangent_after = dist - t2_prev;
    if tangent_after < -OVERLAP_TOLERANCE {
        return Err(pi_err(
            pis.len(),
            format!("end point lies inside the curve: distance {dist:.3} m < T2 = {t2_prev:.3} m"),
        ));
    }
    let tangent_after = snap_tangent(tangent_after);
    let u = unit(b.0 - a.0, b.1 - a.1);
    elements.extend(
        straight(pos_prev_end, u.1.atan2(u.0), tangent_after)
            .map_err(|e| pi_err(pis.len() + 1, format!("last straight: {e}")))?,
    );
    Ok(PiTable {
        start_station: k0,
        start: (sn, se),
        end: (en, ee),
        end_station: station_prev_end + tangent_after,
        curves,
        tangent_after,
        elements,
    })
}

/// A tangent length within [`OVERLAP_TOLERANCE`] of zero is rounding of the table: no
/// straight.
fn snap_tangent(t: f64) -> f64 {
    if t.abs() < OVERLAP_TOLERANCE { 0.0 } else { t }
}

/// The straight of `length` m from `from` at `heading` (none when `length` is not positive).
fn straight(from: (f64, f64), heading: f64, length: f64) -> Result<Vec<Element>, String> {
    if length <= 0.0 {
        return Ok(Vec::new());
    }
    chain(from.0, from.1, heading, &[(length, 0.0, 0.0)])
        .map(|c| c.0)
        .map_err(|e| e.to_string())
}

/// The rows of a `.JD` file: the start point (X north, Y east, K0), the end point and the PIs.
struct Rows {
    start: (f64, f64, f64),
    end: (f64, f64),
    pis: Vec<Pi>,
}

/// Reads and checks the rows of a `.JD` file (row codes −1, 3, −2, in that order).
fn read_rows(text: &str, name: &str) -> Result<Rows, RoadError> {
    let err = |line: usize, message: String| RoadError::Line {
        file: name.to_string(),
        line,
        message,
    };
    let mut start: Option<(f64, f64, f64)> = None;
    let mut end: Option<(f64, f64)> = None;
    let mut pis = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let ln = i + 1;
        let f: Vec<&str> = raw
            .split([' ', '\t', ','])
            .filter(|s| !s.is_empty())
            .collect();
        if f.is_empty() {
            continue;
        }
        if end.is_some() {
            return Err(err(ln, "data after the `-2` end point".into()));
        }
        let num = |s: &str, what: &str| -> Result<f64, RoadError> {
            s.trim_start_matches(['L', 'l'])
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(ln, format!("expected a number for {what}, got {s:?}")))
        };
        match f[0] {
            "-1" => {
                if f.len() != 4 {
                    return Err(err(
                        ln,
                        format!("start row expects `-1 X Y K0`, got {} fields", f.len()),
                    ));
                }
                if start.is_some() {
                    return Err(err(ln, "second `-1` start row".into()));
                }
                let k0 = parse_station(f[3])
                    .ok_or_else(|| err(ln, format!("expected a station for K0, got {:?}", f[3])))?;
                start = Some((num(f[1], "X")?, num(f[2], "Y")?, k0));
            }
            "-2" => {
                if f.len() != 3 {
                    return Err(err(
                        ln,
                        format!("end row expects `-2 X Y`, got {} fields", f.len()),
                    ));
                }
                end = Some((num(f[1], "X")?, num(f[2], "Y")?));
            }
            "3" => {
                if start.is_none() {
                    return Err(err(ln, "PI row before the `-1` start row".into()));
                }
                pis.push(pi_row(&f, ln, &num).map_err(|m| err(ln, m))?);
            }
            other => {
                return Err(err(
                    ln,
                    format!("unknown row code {other:?}, expected -1, 3 or -2"),
                ));
            }
        }
    }
    let start = start.ok_or_else(|| err(1, "missing `-1 X Y K0` start row".into()))?;
    let last_line = text.lines().count().max(1);
    let end = end.ok_or_else(|| err(last_line, "missing `-2 X Y` end row".into()))?;
    Ok(Rows { start, end, pis })
}

/// One `3 X Y R_in L<Ls1> R L<Ls2> R_out` row (fields `f`, line `ln`); `num` parses a field.
fn pi_row(
    f: &[&str],
    ln: usize,
    num: &dyn Fn(&str, &str) -> Result<f64, RoadError>,
) -> Result<Pi, String> {
    if f.len() != 8 {
        return Err(format!(
            "PI row expects `3 X Y R_in L<Ls1> R L<Ls2> R_out`, got {} fields",
            f.len()
        ));
    }
    if !f[4].starts_with(['L', 'l']) || !f[6].starts_with(['L', 'l']) {
        return Err("spiral lengths must be written `L<length>`".into());
    }
    let field = |k: usize, what: &str| num(f[k], what).map_err(|e| line_message(&e));
    let p = Pi {
        line: ln,
        n: field(1, "X")?,
        e: field(2, "Y")?,
        r_in: field(3, "R_in")?,
        ls1: field(4, "Ls1")?,
        r: field(5, "R")?,
        ls2: field(6, "Ls2")?,
        r_out: field(7, "R_out")?,
    };
    if p.r <= 0.0 || p.r_in <= 0.0 || p.r_out <= 0.0 {
        return Err("radii must be positive".into());
    }
    if p.r >= INFINITE_RADIUS {
        return Err("the circular radius R must be finite".into());
    }
    if p.ls1 < 0.0 || p.ls2 < 0.0 {
        return Err("spiral lengths must not be negative".into());
    }
    Ok(p)
}

/// The message of a line error (the caller adds file and line again).
fn line_message(e: &RoadError) -> String {
    match e {
        RoadError::Line { message, .. } => message.clone(),
        other => other.to_string(),
    }
}

/// Consecutive points (start, PIs, end; ENU) must be distinct.
fn check_distinct(pts: &[(f64, f64)], pis: &[Pi], name: &str) -> Result<(), RoadError> {
    for w in 1..pts.len() {
        let (a, b) = (pts[w - 1], pts[w]);
        if (b.0 - a.0).hypot(b.1 - a.1) < 1e-6 {
            let line = pis
                .get(w - 1)
                .or(pis.get(w.saturating_sub(2)))
                .map_or(1, |p| p.line);
            return Err(RoadError::Line {
                file: name.to_string(),
                line,
                message: format!("JD{} coincides with the previous point", w),
            });
        }
    }
    Ok(())
}

/// The curve at one PI, solved in a local frame: spiral, arc, spiral and the tangent lengths.
struct CurveFit {
    /// `(length, κ_start, κ_end)` of the first spiral, the arc and the second spiral.
    parts: [(f64, f64, f64); 3],
    /// Unit vectors and heading of the incoming and outgoing tangents.
    u_in: (f64, f64),
    u_out: (f64, f64),
    h_in: f64,
    /// Deflection angle, rad, left positive, and its sign.
    alpha: f64,
    sign: f64,
    /// Edge curvatures (signed) and arc length.
    k_in: f64,
    k_out: f64,
    arc_length: f64,
    /// Tangent lengths T1 (ZH → PI) and T2 (PI → HZ), m.
    t1: f64,
    t2: f64,
}

/// Fits the curve of PI `p` at `b` between the previous point `a` and the next point `c`:
/// `T1·u_in + T2·u_out = chord(ZH→HZ)`.
fn fit_curve(p: &Pi, a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Result<CurveFit, String> {
    let u_in = unit(b.0 - a.0, b.1 - a.1);
    let u_out = unit(c.0 - b.0, c.1 - b.1);
    let h_in = u_in.1.atan2(u_in.0);
    let h_out = u_out.1.atan2(u_out.0);
    let alpha = sttrack::angle::wrap_pi(h_out - h_in);
    if alpha.abs() < 1e-10 {
        return Err("deflection angle is zero: no curve can be fitted".into());
    }
    if (alpha.abs() - std::f64::consts::PI).abs() < 1e-10 {
        return Err("deflection angle is 180°".into());
    }
    let sg = alpha.signum();
    let kc = sg / p.r;
    let k_edge = |r: f64| if r >= INFINITE_RADIUS { 0.0 } else { sg / r };
    let (kin, kout) = (k_edge(p.r_in), k_edge(p.r_out));
    let th1 = p.ls1 * (kin + kc) / 2.0;
    let th2 = p.ls2 * (kc + kout) / 2.0;
    let thc = alpha - th1 - th2;
    if thc * sg < -1e-12 {
        return Err(format!(
            "spirals Ls1 = {:.3} m and Ls2 = {:.3} m turn {:.4}°, more than the deflection {:.4}° allows",
            p.ls1,
            p.ls2,
            (th1 + th2).abs().to_degrees(),
            alpha.abs().to_degrees()
        ));
    }
    let lc = (thc / kc).max(0.0);
    let parts = [(p.ls1, kin, kc), (lc, kc, kc), (p.ls2, kc, kout)];
    let (_, ex, ey, _) = chain(0.0, 0.0, h_in, &parts).map_err(|e| e.to_string())?;
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
    let det = cross(u_in, u_out);
    let t1 = cross((ex, ey), u_out) / det;
    let t2 = cross(u_in, (ex, ey)) / det;
    if !(t1 > 0.0 && t2 > 0.0) {
        return Err(format!(
            "curve does not fit the PI: T1 = {t1:.3} m, T2 = {t2:.3} m"
        ));
    }
    Ok(CurveFit {
        parts,
        u_in,
        u_out,
        h_in,
        alpha,
        sign: sg,
        k_in: kin,
        k_out: kout,
        arc_length: lc,
        t1,
        t2,
    })
}

/// The curve-table row of a fitted curve: PI `b`, ZH point `zh_pt` at station `zh`.
fn curve_row(
    p: &Pi,
    pi: usize,
    fit: &CurveFit,
    b: (f64, f64),
    zh_pt: (f64, f64),
    zh: f64,
    tangent: f64,
) -> Result<CurveRow, String> {
    // circle centre: from HY, towards the inside
    let hy_local = chain(0.0, 0.0, fit.h_in, &fit.parts[..1]).map_err(|e| e.to_string())?;
    let (hx, hy_, hh) = (hy_local.1, hy_local.2, hy_local.3);
    let centre = (
        zh_pt.0 + hx - p.r * fit.sign * hh.sin(),
        zh_pt.1 + hy_ + p.r * fit.sign * hh.cos(),
    );
    let external = (b.0 - centre.0).hypot(b.1 - centre.1) - p.r;
    let pq = |ls: f64, kedge: f64| -> (f64, f64) {
        if ls <= 0.0 {
            return (0.0, 0.0);
        }
        let k0 = kedge.abs();
        let k1 = 1.0 / p.r;
        let (x, y) = clothoid_delta(0.0, k0, (k1 - k0) / ls, ls);
        let beta = ls * (k0 + k1) / 2.0;
        (y - p.r * (1.0 - beta.cos()), x - p.r * beta.sin())
    };
    let (p1, q1) = pq(p.ls1, fit.k_in);
    let (p2, q2) = pq(p.ls2, fit.k_out);
    let lc = fit.arc_length;
    let length = p.ls1 + lc + p.ls2;
    Ok(CurveRow {
        pi,
        north: p.n,
        east: p.e,
        station: zh + fit.t1,
        deflection_deg: -fit.alpha.to_degrees(),
        radius: p.r,
        radius_in: (p.r_in < INFINITE_RADIUS).then_some(p.r_in),
        radius_out: (p.r_out < INFINITE_RADIUS).then_some(p.r_out),
        ls1: p.ls1,
        ls2: p.ls2,
        p1,
        q1,
        p2,
        q2,
        t1: fit.t1,
        t2: fit.t2,
        length,
        arc_length: lc,
        external,
        correction: fit.t1 + fit.t2 - length,
        tangent_before: tangent,
        zh,
        hy: zh + p.ls1,
        qz: zh + length / 2.0,
        yh: zh + p.ls1 + lc,
        hz: zh + length,
    })
}
