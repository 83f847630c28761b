//! Geometric elements of an alignment: line, circular arc, clothoid, OpenDRIVE poly3 and
//! paramPoly3.
//!
//! Every element is placed by its start pose `(x, y, heading)` and evaluated at a distance
//! `ds ∈ [0, length]` from its start. Lines, arcs and clothoids are evaluated in closed form
//! (clothoids through the Fresnel integrals of `spec_math`); the polynomials through an
//! arc-length table refined by Gauss–Legendre quadrature and Newton steps.

use serde::{Deserialize, Serialize};
use spec_math::Fresnel;
use std::f64::consts::PI;

/// Geometry of one element (without its placement).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Geometry {
    /// A straight line.
    Line,
    /// A circular arc of constant curvature (1/m, positive = left turn).
    Arc {
        /// Curvature, 1/m (positive turns left).
        curvature: f64,
    },
    /// A clothoid (Euler spiral): curvature varies linearly with arc length from
    /// `curvature_start` to `curvature_end` (1/m, either may be zero, signs may differ).
    Clothoid {
        /// Curvature at the start, 1/m.
        curvature_start: f64,
        /// Curvature at the end, 1/m.
        curvature_end: f64,
    },
    /// OpenDRIVE `poly3`: `v(u) = a + b·u + c·u² + d·u³` in the local u–v frame.
    Poly3(ParamCurve),
    /// OpenDRIVE `paramPoly3`: `u(p)`, `v(p)` cubic in the local u–v frame.
    ParamPoly3(ParamCurve),
}

/// Parameter range of an OpenDRIVE `paramPoly3`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub enum PRange {
    /// `p ∈ [0, length]`.
    ArcLength,
    /// `p ∈ [0, 1]` (the OpenDRIVE default).
    #[default]
    Normalized,
}

/// Gauss–Legendre nodes and weights on [-1, 1], 8 points.
const GL_X: [f64; 8] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 8] = [
    0.101_228_536_290_376_26,
    0.222_381_034_453_374_47,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_47,
    0.101_228_536_290_376_26,
];

/// Integrates `f` over `[a, b]` with 8-point Gauss–Legendre.
pub(crate) fn gl8(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let h = 0.5 * (b - a);
    let m = 0.5 * (b + a);
    let mut acc = 0.0;
    for i in 0..8 {
        acc += GL_W[i] * f(m + h * GL_X[i]);
    }
    acc * h
}

/// A parametric cubic `u(p) = au + bu·p + cu·p² + du·p³`, `v(p) = av + …` with a table that maps
/// arc length to the parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamCurve {
    /// Coefficients of `u(p)`: `[a, b, c, d]`.
    pub u: [f64; 4],
    /// Coefficients of `v(p)`: `[a, b, c, d]`.
    pub v: [f64; 4],
    /// Largest parameter value (`p` runs over `[0, p_end]`).
    pub p_end: f64,
    /// Parameter nodes of the arc-length table.
    p_nodes: Vec<f64>,
    /// Arc length at each node, m.
    s_nodes: Vec<f64>,
    /// Scale from the declared element length to the curve's true arc length.
    scale: f64,
}

fn cubic(c: &[f64; 4], p: f64) -> f64 {
    c[0] + p * (c[1] + p * (c[2] + p * c[3]))
}
fn cubic_d(c: &[f64; 4], p: f64) -> f64 {
    c[1] + p * (2.0 * c[2] + p * 3.0 * c[3])
}
fn cubic_dd(c: &[f64; 4], p: f64) -> f64 {
    2.0 * c[2] + 6.0 * c[3] * p
}

impl ParamCurve {
    /// The OpenDRIVE `poly3` record `v(u) = a + b·u + c·u² + d·u³` whose arc length from
    /// `u = 0` is `length` (m); `u_end` is found by Newton iteration on the arc length.
    pub fn poly3(a: f64, b: f64, c: f64, d: f64, length: f64) -> Self {
        let u = [0.0, 1.0, 0.0, 0.0];
        let v = [a, b, c, d];
        let speed = |p: f64| (1.0 + cubic_d(&v, p).powi(2)).sqrt();
        // Newton on arc_length(u_end) = length, starting from u_end = length.
        let mut p_end = length.max(0.0);
        for _ in 0..50 {
            let n = 16;
            let mut s = 0.0;
            for i in 0..n {
                let a0 = p_end * i as f64 / n as f64;
                let b0 = p_end * (i + 1) as f64 / n as f64;
                s += gl8(a0, b0, speed);
            }
            let step = (s - length) / speed(p_end);
            p_end -= step;
            if step.abs() <= 1e-13 * length.max(1.0) {
                break;
            }
        }
        Self::build(u, v, p_end, length, 32)
    }

    /// The OpenDRIVE `paramPoly3` record with coefficients `u = [aU, bU, cU, dU]`,
    /// `v = [aV, bV, cV, dV]`, declared length `length` (m) and parameter range kind.
    pub fn param_poly3(u: [f64; 4], v: [f64; 4], length: f64, p_range: PRange) -> Self {
        let p_end = match p_range {
            PRange::ArcLength => length,
            PRange::Normalized => 1.0,
        };
        Self::build(u, v, p_end, length, 32)
    }

    /// A parametric cubic over `p ∈ [0, p_end]` (for example one segment of a fitted spline)
    /// stationed by its true arc length; returns the curve and that length (m).
    pub fn cubic_segment(u: [f64; 4], v: [f64; 4], p_end: f64) -> (Self, f64) {
        let mut c = Self::build(u, v, p_end, 1.0, 8);
        let len = c.s_nodes.last().copied().unwrap_or(0.0);
        c.scale = 1.0;
        (c, len)
    }

    /// True arc length of the curve over its whole parameter range, m.
    pub fn arc_length(&self) -> f64 {
        self.s_nodes.last().copied().unwrap_or(0.0)
    }

    /// `|d(u, v)/dp|`: the plain square root where the squares cannot overflow (cheaper than
    /// `hypot`, which perf put at half the time of fitting and checking a 1727 km fuzz input;
    /// the quadratures call it 8 times per node), `hypot` beyond.
    fn speed(&self, p: f64) -> f64 {
        let (du, dv) = (cubic_d(&self.u, p), cubic_d(&self.v, p));
        if du.abs() < 1e150 && dv.abs() < 1e150 {
            (du * du + dv * dv).sqrt()
        } else {
            du.hypot(dv)
        }
    }

    /// The curve with an arc-length table of `n` intervals (8-point Gauss–Legendre on each):
    /// 32 for OpenDRIVE records, which may run for hundreds of metres; 8 for a fitted spline's
    /// pieces, one knot interval (2 m by default) each (the fit tests' lengths and deviations
    /// hold to their millimetre tolerances with either).
    fn build(u: [f64; 4], v: [f64; 4], p_end: f64, length: f64, n: usize) -> Self {
        let mut c = ParamCurve {
            u,
            v,
            p_end,
            p_nodes: Vec::with_capacity(n + 1),
            s_nodes: Vec::with_capacity(n + 1),
            scale: 1.0,
        };
        let mut s = 0.0;
        c.p_nodes.push(0.0);
        c.s_nodes.push(0.0);
        for i in 0..n {
            let a = p_end * i as f64 / n as f64;
            let b = p_end * (i + 1) as f64 / n as f64;
            s += gl8(a, b, |p| c.speed(p));
            c.p_nodes.push(b);
            c.s_nodes.push(s);
        }
        c.scale = if length > 0.0 && s > 0.0 {
            s / length
        } else {
            1.0
        };
        c
    }

    /// Parameter at true arc length `sa` from the start: a cubic Hermite guess in the node
    /// table (the inverse map's slopes at the nodes are the reciprocal speeds), then Newton
    /// on the arc length. The guess is exact where the speed is constant (a straight piece)
    /// and close on a smooth one; the iteration stops once a step is below 1e-8 of the
    /// parameter range, where the quadratic convergence leaves an error of order 1e-16 after
    /// that step.
    fn param_at_arclength(&self, sa: f64) -> f64 {
        let n = self.s_nodes.len();
        if n < 2 {
            return 0.0;
        }
        let i = match self
            .s_nodes
            .binary_search_by(|x| x.partial_cmp(&sa).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => return self.p_nodes[i.min(n - 1)],
            Err(i) => i.clamp(1, n - 1) - 1,
        };
        let (p0, p1) = (self.p_nodes[i], self.p_nodes[i + 1]);
        let (s0, s1) = (self.s_nodes[i], self.s_nodes[i + 1]);
        let mut p = hermite_guess((p0, p1), (s0, s1), (self.speed(p0), self.speed(p1)), sa);
        for _ in 0..20 {
            let s = s0 + gl8(p0, p, |q| self.speed(q));
            let sp = self.speed(p);
            if sp <= 0.0 {
                break;
            }
            let step = (s - sa) / sp;
            p -= step;
            if step.abs() < 1e-8 * (1.0 + self.p_end.abs()) {
                break;
            }
        }
        p
    }

    /// Largest absolute curvature (1/m) among 17 equally spaced parameter values, ends
    /// included: the parameter needs no arc-length inversion, so this costs 17 cheap
    /// evaluations (projection samples call it once per element).
    fn max_abs_curvature(&self) -> f64 {
        let mut m: f64 = 0.0;
        for i in 0..=16 {
            let p = self.p_end * f64::from(i) / 16.0;
            let (du, dv) = (cubic_d(&self.u, p), cubic_d(&self.v, p));
            let (ddu, ddv) = (cubic_dd(&self.u, p), cubic_dd(&self.v, p));
            let sp2 = du * du + dv * dv;
            if sp2 > 0.0 {
                m = m.max(((du * ddv - dv * ddu) / (sp2 * sp2.sqrt())).abs());
            }
        }
        m
    }

    /// Local pose `(u, v, heading, curvature)` at declared distance `ds` from the start.
    fn local(&self, ds: f64) -> (f64, f64, f64, f64) {
        let (u, v, h, k, _) = self.local_with_rate(ds);
        (u, v, h, k)
    }

    /// [`Self::local`] with the curvature rate `dk/ds` (1/m²), in closed form from the
    /// parameter derivatives: with `r' = (u', v')` and `c = u'v'' − v'u''`, `k = c/|r'|³`
    /// and `dk/dp = (u'v''' − v'u''')/|r'|³ − 3c (u'u'' + v'v'')/|r'|⁵`, then
    /// `dk/ds = scale · (dk/dp)/|r'|` (the declared length is `1/scale` of the arc length).
    fn local_with_rate(&self, ds: f64) -> (f64, f64, f64, f64, f64) {
        let p = self.param_at_arclength(ds * self.scale);
        let (du, dv) = (cubic_d(&self.u, p), cubic_d(&self.v, p));
        let (ddu, ddv) = (cubic_dd(&self.u, p), cubic_dd(&self.v, p));
        let (dddu, dddv) = (6.0 * self.u[3], 6.0 * self.v[3]);
        let sp2 = du * du + dv * dv;
        let cross = du * ddv - dv * ddu;
        let (k, dk) = if sp2 > 0.0 {
            let sp = sp2.sqrt();
            let sp3 = sp2 * sp;
            let dk_dp =
                (du * dddv - dv * dddu) / sp3 - 3.0 * cross * (du * ddu + dv * ddv) / (sp3 * sp2);
            (cross / sp3, self.scale * dk_dp / sp)
        } else {
            (0.0, 0.0)
        };
        (cubic(&self.u, p), cubic(&self.v, p), dv.atan2(du), k, dk)
    }
}

/// Parameter at arc length `sa` between two table nodes at parameters `p`, arc lengths `s` and
/// speeds `v` (m per unit parameter): the cubic Hermite interpolant of the inverse map, whose
/// slopes are `1/v`; linear where a speed is not positive (a cusp), and kept inside the nodes.
fn hermite_guess(p: (f64, f64), s: (f64, f64), v: (f64, f64), sa: f64) -> f64 {
    let ds = s.1 - s.0;
    if ds <= 0.0 {
        return p.0;
    }
    let t = ((sa - s.0) / ds).clamp(0.0, 1.0);
    let linear = p.0 + (p.1 - p.0) * t;
    if v.0 <= 0.0 || v.1 <= 0.0 {
        return linear;
    }
    let (t2, t3) = (t * t, t * t * t);
    let guess = (2.0 * t3 - 3.0 * t2 + 1.0) * p.0
        + (t3 - 2.0 * t2 + t) * ds / v.0
        + (-2.0 * t3 + 3.0 * t2) * p.1
        + (t3 - t2) * ds / v.1;
    if guess.is_finite() {
        guess.clamp(p.0.min(p.1), p.0.max(p.1))
    } else {
        linear
    }
}

/// One placed element of an alignment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Element {
    /// Start east, m.
    pub x: f64,
    /// Start north, m.
    pub y: f64,
    /// Heading at the start (for polynomials: of the local u axis), rad CCW from east.
    pub heading: f64,
    /// Length along the element, m (positive).
    pub length: f64,
    /// The shape.
    pub geometry: Geometry,
}

/// `sin(x)/x`, accurate near zero.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// Position increment of a clothoid with start heading `h0`, start curvature `k0` and
/// curvature rate `c` (1/m²) after arc length `s`.
///
/// Uses the Fresnel integrals (completing the square) when the zero-curvature point of the
/// spiral is within reach of the argument range where they are accurate; otherwise (the
/// `c → 0` limit, a nearly circular arc) a composite 8-point Gauss–Legendre rule over pieces
/// turning at most 0.25 rad, which is exact to rounding for this entire integrand.
pub fn clothoid_delta(h0: f64, k0: f64, c: f64, s: f64) -> (f64, f64) {
    if c == 0.0 {
        let half = 0.5 * k0 * s;
        let chord = s * sinc(half);
        let dir = h0 + half;
        return (chord * dir.cos(), chord * dir.sin());
    }
    let k1 = k0 + c * s;
    let f = FresnelStart::new(h0, k0, c);
    if f.u0.abs().max((k1 * f.u_per_k).abs()) <= FRESNEL_MAX_ARG {
        return f.delta(k1);
    }
    // near-arc limit: quadrature of cos/sin of the quadratic heading
    let turn = k0.abs() * s + 0.5 * c.abs() * s * s;
    let n = ((turn / 0.25).ceil() as usize).clamp(1, 1_000_000);
    let h = s / n as f64;
    let (mut dx, mut dy) = (0.0, 0.0);
    for i in 0..n {
        let t0 = h * i as f64;
        let t1 = t0 + h;
        dx += gl8(t0, t1, |t| (h0 + k0 * t + 0.5 * c * t * t).cos());
        dy += gl8(t0, t1, |t| (h0 + k0 * t + 0.5 * c * t * t).sin());
    }
    (dx, dy)
}

/// Largest Fresnel argument for which the completed-square evaluation is used (phase error
/// below ~1e-12 rad); beyond it the quadrature branch is taken.
const FRESNEL_MAX_ARG: f64 = 60.0;

/// The start-dependent constants of the Fresnel evaluation of one clothoid (saved per element
/// so that each pose needs one Fresnel evaluation instead of two).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FresnelStart {
    /// 1 / √(|c|/π).
    inv_a: f64,
    /// Fresnel argument per unit curvature: sign(c)/√(π|c|).
    u_per_k: f64,
    u0: f64,
    sign: f64,
    cphi: f64,
    sphi: f64,
    f0c: f64,
    f0s: f64,
}

impl FresnelStart {
    fn new(h0: f64, k0: f64, c: f64) -> Self {
        let a = (c.abs() / PI).sqrt();
        let u_per_k = c.signum() / (PI * c.abs()).sqrt();
        let u0 = k0 * u_per_k;
        let phi = h0 - k0 * k0 / (2.0 * c);
        let (sphi, cphi) = phi.sin_cos();
        let f0 = u0.fresnel();
        FresnelStart {
            inv_a: 1.0 / a,
            u_per_k,
            u0,
            sign: c.signum(),
            cphi,
            sphi,
            f0c: f0.c,
            f0s: f0.s,
        }
    }

    /// Position increment to the point of curvature `k1`.
    fn delta(&self, k1: f64) -> (f64, f64) {
        let f1 = (k1 * self.u_per_k).fresnel();
        let dc = f1.c - self.f0c;
        let ds = (f1.s - self.f0s) * self.sign;
        (
            (self.cphi * dc - self.sphi * ds) * self.inv_a,
            (self.sphi * dc + self.cphi * ds) * self.inv_a,
        )
    }
}

/// Pose and curvature of an element at a distance along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementPose {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Heading, rad CCW from east (not wrapped).
    pub heading: f64,
    /// Curvature, 1/m.
    pub curvature: f64,
    /// Derivative of curvature along the arc, 1/m².
    pub curvature_rate: f64,
}

impl Element {
    /// The Fresnel constants of a clothoid element whose whole length is evaluated through
    /// Fresnel integrals (`None` for other elements and near-arc clothoids).
    pub(crate) fn fresnel_start(&self) -> Option<FresnelStart> {
        let Geometry::Clothoid {
            curvature_start,
            curvature_end,
        } = self.geometry
        else {
            return None;
        };
        if self.length <= 0.0 {
            return None;
        }
        let c = (curvature_end - curvature_start) / self.length;
        if c == 0.0 {
            return None;
        }
        let f = FresnelStart::new(self.heading, curvature_start, c);
        let u1 = (curvature_start + c * self.length) * f.u_per_k;
        (f.u0.abs().max(u1.abs()) <= FRESNEL_MAX_ARG).then_some(f)
    }

    /// [`Element::pose_at`] with the element's precomputed constants: the Fresnel start values
    /// of a clothoid (bit-identical result), or `(sin, cos)` of the start heading for lines and
    /// arcs (equal to rounding).
    pub(crate) fn pose_cached(
        &self,
        ds: f64,
        cache: Option<&FresnelStart>,
        start_sin_cos: (f64, f64),
    ) -> ElementPose {
        let (s0, c0) = start_sin_cos;
        match self.geometry {
            Geometry::Line => {
                let ds = ds.clamp(0.0, self.length);
                return ElementPose {
                    x: self.x + ds * c0,
                    y: self.y + ds * s0,
                    heading: self.heading,
                    curvature: 0.0,
                    curvature_rate: 0.0,
                };
            }
            Geometry::Arc { curvature } => {
                let ds = ds.clamp(0.0, self.length);
                let half = 0.5 * curvature * ds;
                let (sh, ch) = half.sin_cos();
                let chord = if half.abs() < 1e-4 {
                    ds * (1.0 - half * half / 6.0)
                } else {
                    ds * (sh / half)
                };
                // direction of the chord: start heading + half the turn
                let (cd, sd) = (c0 * ch - s0 * sh, s0 * ch + c0 * sh);
                return ElementPose {
                    x: self.x + chord * cd,
                    y: self.y + chord * sd,
                    heading: self.heading + curvature * ds,
                    curvature,
                    curvature_rate: 0.0,
                };
            }
            _ => {}
        }
        if let (
            Some(f),
            Geometry::Clothoid {
                curvature_start,
                curvature_end,
            },
        ) = (cache, &self.geometry)
        {
            let ds = ds.clamp(0.0, self.length);
            let c = (curvature_end - curvature_start) / self.length;
            let (dx, dy) = f.delta(curvature_start + c * ds);
            return ElementPose {
                x: self.x + dx,
                y: self.y + dy,
                heading: self.heading + curvature_start * ds + 0.5 * c * ds * ds,
                curvature: curvature_start + c * ds,
                curvature_rate: c,
            };
        }
        self.pose_at(ds)
    }

    /// Pose at distance `ds` (m) from the element's start; `ds` is clamped to `[0, length]`.
    pub fn pose_at(&self, ds: f64) -> ElementPose {
        let ds = ds.clamp(0.0, self.length);
        match &self.geometry {
            Geometry::Line => {
                let (s, c) = self.heading.sin_cos();
                ElementPose {
                    x: self.x + ds * c,
                    y: self.y + ds * s,
                    heading: self.heading,
                    curvature: 0.0,
                    curvature_rate: 0.0,
                }
            }
            Geometry::Arc { curvature } => {
                let (dx, dy) = clothoid_delta(self.heading, *curvature, 0.0, ds);
                ElementPose {
                    x: self.x + dx,
                    y: self.y + dy,
                    heading: self.heading + curvature * ds,
                    curvature: *curvature,
                    curvature_rate: 0.0,
                }
            }
            Geometry::Clothoid {
                curvature_start, ..
            } => {
                let c = self.curvature_rate();
                let (dx, dy) = clothoid_delta(self.heading, *curvature_start, c, ds);
                ElementPose {
                    x: self.x + dx,
                    y: self.y + dy,
                    heading: self.heading + curvature_start * ds + 0.5 * c * ds * ds,
                    curvature: curvature_start + c * ds,
                    curvature_rate: c,
                }
            }
            Geometry::Poly3(pc) | Geometry::ParamPoly3(pc) => {
                let (u, v, h, k, dk) = pc.local_with_rate(ds);
                let (s, c) = self.heading.sin_cos();
                ElementPose {
                    x: self.x + u * c - v * s,
                    y: self.y + u * s + v * c,
                    heading: self.heading + h,
                    curvature: k,
                    curvature_rate: dk,
                }
            }
        }
    }

    /// Curvature at distance `ds` (m) from the element's start (clamped to `[0, length]`),
    /// 1/m: the `curvature` of [`Self::pose_at`] without the position.
    #[inline]
    pub fn curvature_at(&self, ds: f64) -> f64 {
        let ds = ds.clamp(0.0, self.length);
        match &self.geometry {
            Geometry::Line => 0.0,
            Geometry::Arc { curvature } => *curvature,
            Geometry::Clothoid {
                curvature_start, ..
            } => curvature_start + self.curvature_rate() * ds,
            Geometry::Poly3(pc) | Geometry::ParamPoly3(pc) => pc.local(ds).3,
        }
    }

    /// Rate of change of the curvature along a clothoid, 1/m² (0 for every other kind and
    /// for a zero length).
    fn curvature_rate(&self) -> f64 {
        match self.geometry {
            Geometry::Clothoid {
                curvature_start,
                curvature_end,
            } if self.length > 0.0 => (curvature_end - curvature_start) / self.length,
            _ => 0.0,
        }
    }

    /// Pose at the element's end.
    pub fn end_pose(&self) -> ElementPose {
        self.pose_at(self.length)
    }

    /// Largest absolute curvature on the element (1/m), used to choose sampling steps.
    pub fn max_abs_curvature(&self) -> f64 {
        match &self.geometry {
            Geometry::Line => 0.0,
            Geometry::Arc { curvature } => curvature.abs(),
            Geometry::Clothoid {
                curvature_start,
                curvature_end,
            } => curvature_start.abs().max(curvature_end.abs()),
            Geometry::Poly3(pc) | Geometry::ParamPoly3(pc) => pc.max_abs_curvature(),
        }
    }

    /// Short name of the element kind (`line`, `arc`, `clothoid`, `poly3`, `param_poly3`).
    pub fn kind_name(&self) -> &'static str {
        match self.geometry {
            Geometry::Line => "line",
            Geometry::Arc { .. } => "arc",
            Geometry::Clothoid { .. } => "clothoid",
            Geometry::Poly3(_) => "poly3",
            Geometry::ParamPoly3(_) => "param_poly3",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent reference: composite Simpson of `f` over `[0, s]` with `n` (even) panels.
    fn simpson(s: f64, n: usize, f: impl Fn(f64) -> f64) -> f64 {
        let h = s / n as f64;
        let mut acc = 0.0;
        for i in 0..=n {
            let t = h * i as f64;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += w * f(t);
        }
        acc * h / 3.0
    }

    /// The clothoid's displacement by [`simpson`] of `(cos θ, sin θ)`.
    fn clothoid_reference(h0: f64, k0: f64, c: f64, s: f64, n: usize) -> (f64, f64) {
        let th = |t: f64| h0 + k0 * t + 0.5 * c * t * t;
        (
            simpson(s, n, |t| th(t).cos()),
            simpson(s, n, |t| th(t).sin()),
        )
    }

    /// A `poly3` element `v(u) = 0.1·u + 0.002·u² − 1e-5·u³` along east: at each station
    /// the position lies at that arc length (composite Simpson of `√(1 + v'²)` from 0 to the
    /// pose's `u`), and curvature and its rate follow the explicit-graph formulas
    /// `k = v''/(1 + v'²)^{3/2}` and `dk/ds = (v'''(1 + v'²) − 3v'v''²)/(1 + v'²)³`.
    #[test]
    fn poly3_pose_matches_graph_formulas() {
        let (b, c, d) = (0.1, 0.002, -1e-5);
        let e = Element {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            length: 80.0,
            geometry: Geometry::Poly3(ParamCurve::poly3(0.0, b, c, d, 80.0)),
        };
        for i in 0..=16 {
            let ds = 5.0 * i as f64;
            let p = e.pose_at(ds);
            let u = p.x;
            let (v1, v2, v3) = (
                b + 2.0 * c * u + 3.0 * d * u * u,
                2.0 * c + 6.0 * d * u,
                6.0 * d,
            );
            let arc = simpson(u, 2000, |t| {
                (1.0 + (b + 2.0 * c * t + 3.0 * d * t * t).powi(2)).sqrt()
            });
            assert!((arc - ds).abs() < 1e-9, "{ds}: arc {arc}");
            assert!((p.y - (b * u + c * u * u + d * u * u * u)).abs() < 1e-12);
            let g = 1.0 + v1 * v1;
            let k = v2 / g.powf(1.5);
            let dk = (v3 * g - 3.0 * v1 * v2 * v2) / (g * g * g);
            assert!((p.curvature - k).abs() < 1e-14, "{ds}: {} {k}", p.curvature);
            assert!(
                (p.curvature_rate - dk).abs() < 1e-15,
                "{ds}: {} {dk}",
                p.curvature_rate
            );
        }
    }

    #[test]
    fn clothoid_matches_quadrature() {
        let cases = [
            (0.3, 0.0, 1.0 / (1255.0 * 200.0), 200.0),
            (
                0.3,
                1.0 / 1000.0,
                (1.0 / 4000.0 - 1.0 / 1000.0) / 150.0,
                150.0,
            ),
            (-1.0, 0.05, -0.1 / 100.0, 100.0), // sign change
            (2.0, 0.02, 1e-12, 300.0),         // c → 0 limit
            (2.0, -0.02, -1e-9, 300.0),
            (0.0, 0.0, 1.0 / 2500.0, 60.0),
        ];
        for (h0, k0, c, s) in cases {
            let (x, y) = clothoid_delta(h0, k0, c, s);
            let (xr, yr) = clothoid_reference(h0, k0, c, s, 200_000);
            assert!(
                (x - xr).abs() < 1e-9 && (y - yr).abs() < 1e-9,
                "{h0} {k0} {c} {s}: {x} {xr} {y} {yr}"
            );
        }
    }

    #[test]
    fn cached_fresnel_is_identical() {
        for (k0, k1, l) in [
            (0.0, 1.0 / 300.0, 80.0),
            (0.002, -0.001, 150.0),
            (0.01, 0.0, 40.0),
        ] {
            let e = Element {
                x: 480_000.0,
                y: 9_850_000.0,
                heading: 1.2,
                length: l,
                geometry: Geometry::Clothoid {
                    curvature_start: k0,
                    curvature_end: k1,
                },
            };
            let f = e.fresnel_start().unwrap();
            for i in 0..=10 {
                let ds = l * i as f64 / 10.0;
                assert_eq!(
                    e.pose_cached(ds, Some(&f), e.heading.sin_cos()),
                    e.pose_at(ds)
                );
            }
        }
    }

    #[test]
    fn cached_line_and_arc_agree() {
        for g in [
            Geometry::Line,
            Geometry::Arc { curvature: 0.013 },
            Geometry::Arc { curvature: -1e-7 },
        ] {
            let e = Element {
                x: 480_000.0,
                y: 9_850_000.0,
                heading: -2.2,
                length: 300.0,
                geometry: g,
            };
            for i in 0..=10 {
                let ds = 30.0 * i as f64;
                let (a, b) = (e.pose_cached(ds, None, e.heading.sin_cos()), e.pose_at(ds));
                assert!((a.x - b.x).abs() < 1e-8 && (a.y - b.y).abs() < 1e-8);
                assert_eq!((a.heading, a.curvature), (b.heading, b.curvature));
            }
        }
    }

    #[test]
    fn arc_closes_full_circle() {
        let e = Element {
            x: 1.0,
            y: 2.0,
            heading: 0.4,
            length: 2.0 * PI * 50.0,
            geometry: Geometry::Arc { curvature: 0.02 },
        };
        let p = e.end_pose();
        assert!((p.x - 1.0).abs() < 1e-10 && (p.y - 2.0).abs() < 1e-10);
        let q = e.pose_at(PI * 50.0);
        // opposite side of the circle: 100 m away, left of the start heading
        let d = ((q.x - 1.0).powi(2) + (q.y - 2.0).powi(2)).sqrt();
        assert!((d - 100.0).abs() < 1e-10);
    }

    #[test]
    fn poly3_length_and_shape() {
        let pc = ParamCurve::poly3(0.0, 0.0, 1e-3, -2e-6, 100.0);
        let e = Element {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            length: 100.0,
            geometry: Geometry::Poly3(pc.clone()),
        };
        let p = e.end_pose();
        let u = pc.p_end;
        assert!((p.x - u).abs() < 1e-12);
        assert!((p.y - (1e-3 * u * u - 2e-6 * u * u * u)).abs() < 1e-12);
        // same curve as paramPoly3 with normalized range
        let pp = ParamCurve::param_poly3(
            [0.0, u, 0.0, 0.0],
            [0.0, 0.0, 1e-3 * u * u, -2e-6 * u * u * u],
            100.0,
            PRange::Normalized,
        );
        let e2 = Element {
            geometry: Geometry::ParamPoly3(pp),
            ..e.clone()
        };
        for i in 0..=10 {
            let a = e.pose_at(i as f64 * 10.0);
            let b = e2.pose_at(i as f64 * 10.0);
            assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9);
            assert!((a.heading - b.heading).abs() < 1e-11);
            assert!((a.curvature - b.curvature).abs() < 1e-11);
        }
    }
}
