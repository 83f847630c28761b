//! [`Alignment`]: the one concrete, arc-length-parameterised road path of sttrack.

use super::element::{Element, FresnelStart, Geometry, gl8};
use super::offset::LateralOffset;
use super::path::{PathPose, Projection, ReferencePath};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, OnceLock};
use thiserror::Error;

/// Why an alignment could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AlignmentError {
    /// No elements at all.
    #[error("alignment has no elements")]
    Empty,
    /// An element has a zero, negative, non-finite or absurd (> 1e6 m) length.
    #[error("element {index}: length must be positive and at most 1e6 m, got {length}")]
    BadLength {
        /// 0-based element index.
        index: usize,
        /// The offending length, m.
        length: f64,
    },
    /// An element has a non-finite coordinate, heading, curvature or coefficient.
    #[error("element {index}: non-finite {what}")]
    NonFinite {
        /// 0-based element index.
        index: usize,
        /// Which value.
        what: &'static str,
    },
    /// An element curves more tightly than [`MAX_CURVATURE`] or turns more than
    /// [`MAX_TURNING`].
    #[error(
        "element {index}: curvature {curvature} 1/m over {length} m is beyond any road (at most 1e3 1/m and 1e4 rad)"
    )]
    TooTight {
        /// 0-based element index.
        index: usize,
        /// Largest absolute curvature, 1/m.
        curvature: f64,
        /// Length, m.
        length: f64,
    },
    /// A station range outside the alignment or empty.
    #[error(
        "station range {from:.3}..{to:.3} m is empty or outside the alignment {start:.3}..{end:.3} m"
    )]
    BadRange {
        /// Requested start, m.
        from: f64,
        /// Requested end, m.
        to: f64,
        /// Alignment start station, m.
        start: f64,
        /// Alignment end station, m.
        end: f64,
    },
    /// [`Alignment::offset`] of an alignment that is already offset or concatenated.
    #[error(
        "only a plain reference alignment can be offset (this one is offset, reversed or concatenated)"
    )]
    OffsetOfComposite,
    /// A lateral offset makes the offset curve degenerate (offset ≥ radius of curvature).
    #[error(
        "lateral offset {offset:.3} m at reference station {s:.3} m exceeds the radius of curvature"
    )]
    DegenerateOffset {
        /// Reference station, m.
        s: f64,
        /// Offset, m.
        offset: f64,
    },
}

/// One element of an [`Alignment::from_elements`] chain, chained G1 to the previous one.
///
/// Curvatures are 1/m, positive turning left (counter-clockwise). In TOML:
/// `{ kind = "clothoid", length = 100.0, curvature_start = 0.0, curvature_end = 0.002 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ElementSpec {
    /// A straight line of `length` m.
    Line {
        /// Length, m.
        length: f64,
    },
    /// A circular arc.
    Arc {
        /// Length, m.
        length: f64,
        /// Curvature, 1/m (positive left; radius = 1/|curvature|).
        curvature: f64,
    },
    /// A clothoid with linearly varying curvature.
    Clothoid {
        /// Length, m.
        length: f64,
        /// Curvature at the start, 1/m.
        curvature_start: f64,
        /// Curvature at the end, 1/m.
        curvature_end: f64,
    },
}

impl ElementSpec {
    fn length(&self) -> f64 {
        match *self {
            ElementSpec::Line { length }
            | ElementSpec::Arc { length, .. }
            | ElementSpec::Clothoid { length, .. } => length,
        }
    }
    fn geometry(&self) -> Geometry {
        match *self {
            ElementSpec::Line { .. } => Geometry::Line,
            ElementSpec::Arc { curvature, .. } => Geometry::Arc { curvature },
            ElementSpec::Clothoid {
                curvature_start,
                curvature_end,
                ..
            } => Geometry::Clothoid {
                curvature_start,
                curvature_end,
            },
        }
    }
}

/// A chain of placed elements; reference station 0 at the first element's start.
#[derive(Debug, Clone, PartialEq)]
struct Chain {
    elements: Vec<Element>,
    /// Reference station of each element's start.
    starts: Vec<f64>,
    length: f64,
    /// Fresnel constants of each clothoid element (one Fresnel evaluation per pose).
    fresnel: Vec<Option<FresnelStart>>,
    /// `(sin, cos)` of each element's start heading.
    start_sin_cos: Vec<(f64, f64)>,
}

/// Pose on the reference chain (heading unwrapped) with curvature rate.
#[derive(Debug, Clone, Copy)]
struct RefPose {
    x: f64,
    y: f64,
    heading: f64,
    k: f64,
    dk: f64,
}

impl Chain {
    fn index_at(&self, s: f64) -> usize {
        self.starts
            .partition_point(|&a| a <= s)
            .saturating_sub(1)
            .min(self.elements.len().saturating_sub(1))
    }
    fn pose(&self, s: f64) -> RefPose {
        let i = self.index_at(s);
        match (self.elements.get(i), self.starts.get(i)) {
            (Some(e), Some(&s0)) => {
                let p = e.pose_cached(
                    s - s0,
                    self.fresnel.get(i).and_then(Option::as_ref),
                    self.start_sin_cos
                        .get(i)
                        .copied()
                        .unwrap_or_else(|| e.heading.sin_cos()),
                );
                RefPose {
                    x: p.x,
                    y: p.y,
                    heading: p.heading,
                    k: p.curvature,
                    dk: p.curvature_rate,
                }
            }
            _ => RefPose {
                x: 0.0,
                y: 0.0,
                heading: 0.0,
                k: 0.0,
                dk: 0.0,
            },
        }
    }
}

/// Arc-length map of a laterally offset piece.
#[derive(Debug, Clone, PartialEq)]
struct OffsetMap {
    offset: LateralOffset,
    /// Offset argument = reference chain station + `shift`.
    shift: f64,
    /// Reference stations of the nodes (increasing, from `s_from` to `s_to`).
    s_nodes: Vec<f64>,
    /// Arc length of the offset curve from `s_from` at each node.
    sig_nodes: Vec<f64>,
}

/// A piece of an alignment: a stretch of a reference chain, possibly offset and reversed.
#[derive(Debug, Clone, PartialEq)]
struct Piece {
    chain: Arc<Chain>,
    s_from: f64,
    s_to: f64,
    reversed: bool,
    offset: Option<Arc<OffsetMap>>,
    /// Arc length of the piece, m.
    length: f64,
}

impl Piece {
    fn offset_speed(chain: &Chain, off: &LateralOffset, shift: f64, s: f64) -> f64 {
        let r = chain.pose(s);
        let (o, d1, _) = off.eval(s + shift);
        (1.0 - r.k * o).hypot(d1)
    }

    /// Reference station from forward arc length `sig` (offset pieces).
    fn s_of_sigma(&self, m: &OffsetMap, sig: f64) -> f64 {
        let n = m.sig_nodes.len();
        if n < 2 {
            return self.s_from;
        }
        let i = m.sig_nodes.partition_point(|&a| a <= sig).clamp(1, n - 1) - 1;
        let (s0, s1) = (m.s_nodes[i], m.s_nodes[i + 1]);
        let (g0, g1) = (m.sig_nodes[i], m.sig_nodes[i + 1]);
        let mut s = if g1 > g0 {
            s0 + (s1 - s0) * (sig - g0) / (g1 - g0)
        } else {
            s0
        };
        for _ in 0..8 {
            let g = g0
                + gl8(s0, s, |t| {
                    Self::offset_speed(&self.chain, &m.offset, m.shift, t)
                });
            let sp = Self::offset_speed(&self.chain, &m.offset, m.shift, s);
            if sp <= 0.0 {
                break;
            }
            let step = (g - sig) / sp;
            s = (s - step).clamp(s0, s1);
            if step.abs() < 1e-12 {
                break;
            }
        }
        s
    }

    /// Forward arc length from reference station (offset pieces).
    fn sigma_of_s(&self, m: &OffsetMap, s: f64) -> f64 {
        let n = m.s_nodes.len();
        if n < 2 {
            return 0.0;
        }
        let i = m.s_nodes.partition_point(|&a| a <= s).clamp(1, n - 1) - 1;
        m.sig_nodes[i]
            + gl8(m.s_nodes[i], s, |t| {
                Self::offset_speed(&self.chain, &m.offset, m.shift, t)
            })
    }

    /// Reference station for piece arc length `sig` (in the travel direction).
    fn ref_station(&self, sig: f64) -> f64 {
        let fwd = if self.reversed {
            self.length - sig
        } else {
            sig
        };
        match &self.offset {
            None => self.s_from + fwd,
            Some(m) => self.s_of_sigma(m, fwd),
        }
    }

    /// Piece arc length (travel direction) of reference station `s`.
    fn sigma_of_ref(&self, s: f64) -> f64 {
        let fwd = match &self.offset {
            None => s - self.s_from,
            Some(m) => self.sigma_of_s(m, s),
        };
        if self.reversed {
            self.length - fwd
        } else {
            fwd
        }
    }

    /// Pose at piece arc length `sig`: (x, y, heading, curvature).
    fn pose(&self, sig: f64) -> (f64, f64, f64, f64) {
        let s = self.ref_station(sig.clamp(0.0, self.length));
        let r = self.chain.pose(s);
        let (x, y, h, k) = match &self.offset {
            None => (r.x, r.y, r.heading, r.k),
            Some(m) => {
                let (o, d1, d2) = m.offset.eval(s + m.shift);
                let (sn, cs) = r.heading.sin_cos();
                let a = 1.0 - r.k * o;
                let b = d1;
                let c = -r.dk * o - 2.0 * r.k * d1;
                let d = r.k * a + d2;
                let n2 = a * a + b * b;
                let k = if n2 > 0.0 {
                    (a * d - b * c) / (n2 * n2.sqrt())
                } else {
                    0.0
                };
                (r.x - o * sn, r.y + o * cs, r.heading + b.atan2(a), k)
            }
        };
        if self.reversed {
            (x, y, h + std::f64::consts::PI, -k)
        } else {
            (x, y, h, k)
        }
    }

    /// A projection sample at reference station `s`: an exact point of the piece and its
    /// station, exact without offset and linearly interpolated in the arc-length table with one
    /// (samples only seed the foot-point iteration, which uses exact poses).
    fn sample_at_ref(&self, s: f64) -> (f64, f64, f64) {
        let r = self.chain.pose(s);
        let (x, y, fwd) = match &self.offset {
            None => (r.x, r.y, s - self.s_from),
            Some(m) => {
                let (o, _, _) = m.offset.eval(s + m.shift);
                let (sn, cs) = r.heading.sin_cos();
                let n = m.s_nodes.len();
                let g = if n < 2 {
                    0.0
                } else {
                    let i = m.s_nodes.partition_point(|&a| a <= s).clamp(1, n - 1) - 1;
                    let (s0, s1) = (m.s_nodes[i], m.s_nodes[i + 1]);
                    let (g0, g1) = (m.sig_nodes[i], m.sig_nodes[i + 1]);
                    if s1 > s0 {
                        g0 + (g1 - g0) * (s - s0) / (s1 - s0)
                    } else {
                        g0
                    }
                };
                (r.x - o * sn, r.y + o * cs, g)
            }
        };
        let sig = if self.reversed {
            self.length - fwd
        } else {
            fwd
        };
        (sig, x, y)
    }

    /// Reference stations of the element joins strictly inside the piece.
    fn joins(&self) -> Vec<f64> {
        self.chain
            .starts
            .iter()
            .copied()
            .filter(|&a| a > self.s_from + 1e-9 && a < self.s_to - 1e-9)
            .collect()
    }
}

/// Convergence tolerance of the foot-point iterations (m): a few ulps of the coordinates, so
/// that far from the origin (survey coordinates ~1e7 m) rounding noise does not stall them.
fn station_tolerance(x: f64, y: f64) -> f64 {
    1e-11 + 4.0 * f64::EPSILON * (x.abs() + y.abs())
}

/// Projection sample: relative station and position.
#[derive(Debug, Clone, Copy)]
struct Sample {
    sig: f64,
    x: f64,
    y: f64,
}

/// One row of an alignment's element list ([`Alignment::element_table`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElementRow {
    /// Station at the element's start (travel direction), m.
    pub station_start: f64,
    /// Station at the element's end, m.
    pub station_end: f64,
    /// Element kind (`line`, `arc`, `clothoid`, `poly3`, `param_poly3`).
    pub kind: &'static str,
    /// Curvature at the start, 1/m.
    pub curvature_start: f64,
    /// Curvature at the end, 1/m.
    pub curvature_end: f64,
}

/// An arc-length-parameterised road path: a chain of elements (lines, arcs, clothoids,
/// OpenDRIVE polynomials), optionally offset laterally (lane centre lines), and optionally a
/// concatenation of such pieces traversed forwards or backwards (multi-road routes).
///
/// Stations are absolute (`start_station()` may be 5000.0 for a stretch from K5+000). It is
/// cheap to clone (pieces are shared).
///
/// ```
/// use sttrack::road::{Alignment, ElementSpec, ReferencePath};
/// let road = Alignment::from_elements(0.0, 0.0, 0.0, 1000.0, &[
///     ElementSpec::Line { length: 100.0 },
///     ElementSpec::Clothoid { length: 50.0, curvature_start: 0.0, curvature_end: 0.01 },
///     ElementSpec::Arc { length: 100.0, curvature: 0.01 },
/// ]).unwrap();
/// assert_eq!(road.end_station(), 1250.0);
/// let p = road.pose_at(1100.0);
/// assert!((p.x - 100.0).abs() < 1e-12 && p.y.abs() < 1e-12);
/// let q = road.project(50.0, 2.0, None).unwrap();
/// assert!((q.pose.s - 1050.0).abs() < 1e-9 && (q.offset - 2.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Alignment {
    start_station: f64,
    pieces: Vec<Piece>,
    /// Relative station at each piece's start.
    piece_starts: Vec<f64>,
    length: f64,
    samples: Arc<OnceLock<Vec<Sample>>>,
}

impl PartialEq for Alignment {
    fn eq(&self, other: &Self) -> bool {
        self.start_station == other.start_station && self.pieces == other.pieces
    }
}

/// Longest accepted element, m (real roads: a few km; this bounds the work on absurd input).
pub const MAX_ELEMENT_LENGTH: f64 = 1e6;
/// Largest accepted curvature, 1/m (radius 1 mm).
pub const MAX_CURVATURE: f64 = 1e3;
/// Largest accepted turning of one element, rad (about 1600 full circles).
pub const MAX_TURNING: f64 = 1e4;

impl Element {
    /// Checks that the element is usable (positive length ≤ [`MAX_ELEMENT_LENGTH`], finite
    /// values, curvature and turning within [`MAX_CURVATURE`] / [`MAX_TURNING`]); `index`
    /// names it in the error. Importers call this before evaluating an element.
    pub fn check(&self, index: usize) -> Result<(), AlignmentError> {
        check_element(index, self)
    }
}

fn check_element(i: usize, e: &Element) -> Result<(), AlignmentError> {
    if !(e.length.is_finite() && e.length > 0.0 && e.length <= MAX_ELEMENT_LENGTH) {
        return Err(AlignmentError::BadLength {
            index: i,
            length: e.length,
        });
    }
    if !(e.x.is_finite() && e.y.is_finite() && e.heading.is_finite()) {
        return Err(AlignmentError::NonFinite {
            index: i,
            what: "start pose",
        });
    }
    let ok = match &e.geometry {
        Geometry::Line => true,
        Geometry::Arc { curvature } => curvature.is_finite(),
        Geometry::Clothoid {
            curvature_start,
            curvature_end,
        } => curvature_start.is_finite() && curvature_end.is_finite(),
        Geometry::Poly3(p) | Geometry::ParamPoly3(p) => {
            p.u.iter().chain(p.v.iter()).all(|c| c.is_finite()) && p.p_end.is_finite()
        }
    };
    if !ok {
        return Err(AlignmentError::NonFinite {
            index: i,
            what: "curvature or coefficient",
        });
    }
    let kmax = match &e.geometry {
        Geometry::Arc { curvature } => curvature.abs(),
        Geometry::Clothoid {
            curvature_start,
            curvature_end,
        } => curvature_start.abs().max(curvature_end.abs()),
        _ => 0.0,
    };
    if kmax > MAX_CURVATURE || kmax * e.length > MAX_TURNING {
        return Err(AlignmentError::TooTight {
            index: i,
            curvature: kmax,
            length: e.length,
        });
    }
    Ok(())
}

impl Alignment {
    /// Chains `specs` G1-continuously from the start pose `(start_x, start_y)` (m, ENU),
    /// `start_heading` (rad CCW from east), with station `start_station` (m) at the start.
    pub fn from_elements(
        start_x: f64,
        start_y: f64,
        start_heading: f64,
        start_station: f64,
        specs: &[ElementSpec],
    ) -> Result<Alignment, AlignmentError> {
        let mut elements = Vec::with_capacity(specs.len());
        let (mut x, mut y, mut h) = (start_x, start_y, start_heading);
        for (i, sp) in specs.iter().enumerate() {
            let e = Element {
                x,
                y,
                heading: h,
                length: sp.length(),
                geometry: sp.geometry(),
            };
            check_element(i, &e)?;
            let end = e.end_pose();
            x = end.x;
            y = end.y;
            h = end.heading;
            elements.push(e);
        }
        Self::from_placed(start_station, elements)
    }

    /// An alignment from elements that carry their own start poses (OpenDRIVE geometry
    /// records, or a walked element list); station `start_station` (m) at the first one's start.
    pub fn from_placed(
        start_station: f64,
        elements: Vec<Element>,
    ) -> Result<Alignment, AlignmentError> {
        if elements.is_empty() {
            return Err(AlignmentError::Empty);
        }
        if !start_station.is_finite() {
            return Err(AlignmentError::NonFinite {
                index: 0,
                what: "start station",
            });
        }
        let mut starts = Vec::with_capacity(elements.len());
        let mut s = 0.0;
        for (i, e) in elements.iter().enumerate() {
            check_element(i, e)?;
            starts.push(s);
            s += e.length;
        }
        let fresnel = elements.iter().map(Element::fresnel_start).collect();
        let start_sin_cos = elements.iter().map(|e| e.heading.sin_cos()).collect();
        let chain = Arc::new(Chain {
            elements,
            starts,
            length: s,
            fresnel,
            start_sin_cos,
        });
        Ok(Self::from_pieces(
            start_station,
            vec![Piece {
                chain,
                s_from: 0.0,
                s_to: s,
                reversed: false,
                offset: None,
                length: s,
            }],
        ))
    }

    fn from_pieces(start_station: f64, pieces: Vec<Piece>) -> Alignment {
        let mut piece_starts = Vec::with_capacity(pieces.len());
        let mut acc = 0.0;
        for p in &pieces {
            piece_starts.push(acc);
            acc += p.length;
        }
        Alignment {
            start_station,
            pieces,
            piece_starts,
            length: acc,
            samples: Arc::new(OnceLock::new()),
        }
    }

    /// The curve at lateral distance `offset(s)` (m, left positive) from this alignment, where
    /// `s` is this alignment's station; re-parameterised by its own arc length, starting at
    /// station `start_station`. Used for lane centre lines (OpenDRIVE `laneOffset` plus lane
    /// widths). Only for alignments that are not already offset or concatenated.
    pub fn offset(
        &self,
        offset: LateralOffset,
        start_station: f64,
    ) -> Result<Alignment, AlignmentError> {
        let mut out = Vec::new();
        for (pi, p) in self.pieces.iter().enumerate() {
            // offset argument = this alignment's station at reference station s
            let base = self.start_station + self.piece_starts.get(pi).copied().unwrap_or(0.0);
            let shift = base - p.s_from;
            if p.offset.is_some() || p.reversed {
                return Err(AlignmentError::OffsetOfComposite);
            }
            // nodes: element joins and offset record starts, subdivided to ≤ 5 m
            let mut brk = vec![p.s_from, p.s_to];
            brk.extend(p.joins());
            for t in &offset.terms {
                for r in &t.records {
                    let s = r.s - shift;
                    if s > p.s_from && s < p.s_to {
                        brk.push(s);
                    }
                }
            }
            brk.sort_by(f64::total_cmp);
            brk.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            let mut s_nodes = vec![p.s_from];
            let mut sig_nodes = vec![0.0];
            let mut sig = 0.0;
            for w in brk.windows(2) {
                let (a, b) = (w[0], w[1]);
                let n = ((b - a) / 5.0).ceil().max(1.0) as usize;
                for j in 0..n {
                    let s0 = a + (b - a) * j as f64 / n as f64;
                    let s1 = if j + 1 == n {
                        b
                    } else {
                        a + (b - a) * (j + 1) as f64 / n as f64
                    };
                    let r = p.chain.pose(s0);
                    let (o, _, _) = offset.eval(s0 + shift);
                    if r.k * o >= 1.0 {
                        return Err(AlignmentError::DegenerateOffset {
                            s: s0 + shift,
                            offset: o,
                        });
                    }
                    sig += gl8(s0, s1, |t| Piece::offset_speed(&p.chain, &offset, shift, t));
                    s_nodes.push(s1);
                    sig_nodes.push(sig);
                }
            }
            out.push(Piece {
                chain: p.chain.clone(),
                s_from: p.s_from,
                s_to: p.s_to,
                reversed: false,
                offset: Some(Arc::new(OffsetMap {
                    offset: offset.clone(),
                    shift,
                    s_nodes,
                    sig_nodes,
                })),
                length: sig,
            });
        }
        Ok(Self::from_pieces(start_station, out))
    }

    /// This alignment traversed backwards (heading + π, curvature negated, left/right
    /// swapped), with station `start_station` at its new start (the old end).
    pub fn reversed(&self, start_station: f64) -> Alignment {
        let pieces = self
            .pieces
            .iter()
            .rev()
            .map(|p| Piece {
                reversed: !p.reversed,
                ..p.clone()
            })
            .collect();
        Self::from_pieces(start_station, pieces)
    }

    /// Concatenates alignments end to end (each should start where the previous ends; a route
    /// through several roads, some reversed with [`Alignment::reversed`]); the result starts at
    /// `start_station`.
    pub fn concat(parts: &[Alignment], start_station: f64) -> Result<Alignment, AlignmentError> {
        let pieces: Vec<Piece> = parts
            .iter()
            .flat_map(|a| a.pieces.iter().cloned())
            .collect();
        if pieces.is_empty() {
            return Err(AlignmentError::Empty);
        }
        Ok(Self::from_pieces(start_station, pieces))
    }

    /// `n` laps of a closed track (one alignment driven `n` times, stations continuing from
    /// this one's start). Errors for `n = 0`.
    pub fn laps(&self, n: usize) -> Result<Alignment, AlignmentError> {
        let parts = vec![self.clone(); n];
        Self::concat(&parts, self.start_station)
    }

    /// The stretch from station `from` to `to` (absolute, m), keeping absolute stations.
    pub fn sub(&self, from: f64, to: f64) -> Result<Alignment, AlignmentError> {
        let (s0, s1) = (self.start_station, self.end_station());
        let tol = 1e-9 * (1.0 + s1.abs());
        if !(from.is_finite() && to.is_finite()) || from < s0 - tol || to > s1 + tol || to <= from {
            return Err(AlignmentError::BadRange {
                from,
                to,
                start: s0,
                end: s1,
            });
        }
        let (a, b) = (from - s0, (to - s0).min(self.length));
        let a = a.max(0.0);
        let mut out = Vec::new();
        for (i, p) in self.pieces.iter().enumerate() {
            let ps = self.piece_starts[i];
            let pe = ps + p.length;
            if pe <= a || ps >= b {
                continue;
            }
            let la = (a - ps).max(0.0);
            let lb = (b - ps).min(p.length);
            if lb - la <= 0.0 {
                continue;
            }
            let ra = p.ref_station(la);
            let rb = p.ref_station(lb);
            let (r0, r1) = if ra <= rb { (ra, rb) } else { (rb, ra) };
            let offset = p.offset.as_ref().map(|m| {
                // keep nodes inside [r0, r1], re-based to start at r0
                let b0 = p.sigma_of_s(m, r0);
                let b1 = p.sigma_of_s(m, r1);
                let mut s_nodes = vec![r0];
                let mut sig_nodes = vec![0.0];
                for (k, &sn) in m.s_nodes.iter().enumerate() {
                    if sn > r0 + 1e-12 && sn < r1 - 1e-12 {
                        s_nodes.push(sn);
                        sig_nodes.push(m.sig_nodes[k] - b0);
                    }
                }
                s_nodes.push(r1);
                sig_nodes.push(b1 - b0);
                Arc::new(OffsetMap {
                    offset: m.offset.clone(),
                    shift: m.shift,
                    s_nodes,
                    sig_nodes,
                })
            });
            out.push(Piece {
                chain: p.chain.clone(),
                s_from: r0,
                s_to: r1,
                reversed: p.reversed,
                offset,
                length: lb - la,
            });
        }
        if out.is_empty() {
            return Err(AlignmentError::BadRange {
                from,
                to,
                start: s0,
                end: s1,
            });
        }
        Ok(Self::from_pieces(s0 + a, out))
    }

    /// Absolute stations of every element boundary (start, joins, end), increasing.
    pub fn boundaries(&self) -> Vec<f64> {
        let mut out = vec![self.start_station];
        for (i, p) in self.pieces.iter().enumerate() {
            let base = self.start_station + self.piece_starts[i];
            let mut js: Vec<f64> = p
                .joins()
                .into_iter()
                .map(|s| base + p.sigma_of_ref(s))
                .collect();
            js.sort_by(f64::total_cmp);
            out.extend(js);
            out.push(base + p.length);
        }
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        out
    }

    /// The element list in travel order: start/end station, kind and curvatures (of the
    /// reference elements; for offset pieces the curvatures are those of the offset curve).
    pub fn element_table(&self) -> Vec<ElementRow> {
        let b = self.boundaries();
        let mut rows = Vec::new();
        for w in b.windows(2) {
            let (s0, s1) = (w[0], w[1]);
            let mid = 0.5 * (s0 + s1);
            let (pi, sig) = self.locate(mid);
            let e = 1e-9 * (s1 - s0);
            let mut kind = "line";
            let mut ks = self.pose_at(s0 + e).curvature;
            let mut ke = self.pose_at(s1 - e).curvature;
            if let Some(p) = self.pieces.get(pi) {
                let s = p.ref_station(sig);
                if let Some(el) = p.chain.elements.get(p.chain.index_at(s)) {
                    kind = el.kind_name();
                    let exact = match el.geometry {
                        Geometry::Line => Some((0.0, 0.0)),
                        Geometry::Arc { curvature } => Some((curvature, curvature)),
                        Geometry::Clothoid {
                            curvature_start,
                            curvature_end,
                        } => Some((curvature_start, curvature_end)),
                        _ => None,
                    };
                    // whole reference elements without offset: the exact curvatures
                    let whole = (s1 - s0 - el.length).abs() < 1e-9;
                    if let (Some((a, b)), None, true) = (exact, &p.offset, whole) {
                        (ks, ke) = if p.reversed { (-b, -a) } else { (a, b) };
                    }
                }
            }
            rows.push(ElementRow {
                station_start: s0,
                station_end: s1,
                kind,
                curvature_start: ks,
                curvature_end: ke,
            });
        }
        rows
    }

    /// Piece index and arc length within it for an absolute station (clamped).
    fn locate(&self, s: f64) -> (usize, f64) {
        let r = (s - self.start_station).clamp(0.0, self.length);
        let i = self
            .piece_starts
            .partition_point(|&a| a <= r)
            .saturating_sub(1)
            .min(self.pieces.len().saturating_sub(1));
        (i, r - self.piece_starts.get(i).copied().unwrap_or(0.0))
    }

    fn samples(&self) -> &[Sample] {
        self.samples.get_or_init(|| {
            let mut out = Vec::new();
            for (i, p) in self.pieces.iter().enumerate() {
                let base = self.piece_starts[i];
                // sample each element span of the piece with a curvature-dependent step
                let mut brk = vec![p.s_from, p.s_to];
                brk.extend(p.joins());
                brk.sort_by(f64::total_cmp);
                let omax = p.offset.as_ref().map_or(0.0, |m| {
                    m.s_nodes
                        .iter()
                        .map(|&s| m.offset.eval(s + m.shift).0.abs())
                        .fold(0.0, f64::max)
                });
                for w in brk.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    let k = {
                        let j = p.chain.index_at(0.5 * (a + b));
                        p.chain
                            .elements
                            .get(j)
                            .map_or(0.0, |e| e.max_abs_curvature())
                    };
                    let keff = k / (1.0 - k * omax).max(0.05);
                    // at most 2e5 samples per element span (bounds absurd inputs)
                    let step = (0.05 / keff.max(1e-9)).clamp(0.01, 2.0).max((b - a) / 2e5);
                    let n = ((b - a) / step).ceil().max(1.0) as usize;
                    for j in 0..n {
                        let s = a + (b - a) * j as f64 / n as f64;
                        let (sig, x, y) = p.sample_at_ref(s);
                        out.push(Sample {
                            sig: base + sig,
                            x,
                            y,
                        });
                    }
                }
            }
            let (x, y, _, _) = self
                .pieces
                .last()
                .map_or((0.0, 0.0, 0.0, 0.0), |p| p.pose(p.length));
            out.push(Sample {
                sig: self.length,
                x,
                y,
            });
            out.sort_by(|a, b| a.sig.total_cmp(&b.sig));
            out
        })
    }

    /// Pose at a relative station with the unwrapped heading.
    fn pose_rel(&self, r: f64) -> (f64, f64, f64, f64) {
        let (i, sig) = self.locate(self.start_station + r);
        self.pieces
            .get(i)
            .map_or((0.0, 0.0, 0.0, 0.0), |p| p.pose(sig))
    }

    /// Plain Newton for the foot point from station `r0` (relative); `None` when it leaves the
    /// path, jumps far, nears a centre of curvature or does not converge in 8 steps, so that the
    /// caller falls back to the sampled search.
    fn newton_from(&self, x: f64, y: f64, r0: f64) -> Option<Projection> {
        let mut r = r0.clamp(0.0, self.length);
        let tol = station_tolerance(x, y);
        for _ in 0..8 {
            let (px, py, h, k) = self.pose_rel(r);
            let (sn, cs) = h.sin_cos();
            let (dx, dy) = (x - px, y - py);
            let along = dx * cs + dy * sn;
            let lat = -dx * sn + dy * cs;
            let denom = 1.0 - k * lat;
            if denom < 0.05 {
                return None;
            }
            let step = along / denom;
            if step.abs() < 1e-6 && r + step >= 0.0 && r + step <= self.length {
                // last step applied to first order: the neglected terms are O(κ·step²) < 1e-12 m
                let rn = r + step;
                return Some(Projection {
                    pose: PathPose {
                        s: self.start_station + rn,
                        x: px + step * cs,
                        y: py + step * sn,
                        heading: crate::angle::wrap_pi(h + k * step),
                        curvature: k,
                    },
                    offset: lat,
                });
            }
            if step.abs() < tol {
                return Some(Projection {
                    pose: PathPose {
                        s: self.start_station + r,
                        x: px,
                        y: py,
                        heading: crate::angle::wrap_pi(h),
                        curvature: k,
                    },
                    offset: lat,
                });
            }
            let rn = r + step;
            if step.abs() > 20.0 || rn < 0.0 || rn > self.length {
                return None;
            }
            r = rn;
        }
        None
    }

    /// Safeguarded Newton for the foot point in `[a, b]` (relative stations) starting at `r`.
    fn refine(&self, x: f64, y: f64, mut a: f64, mut b: f64, mut r: f64) -> f64 {
        let tol = station_tolerance(x, y);
        let g = |r: f64| {
            let (px, py, h, k) = self.pose_rel(r);
            let (s, c) = h.sin_cos();
            let (dx, dy) = (x - px, y - py);
            let along = dx * c + dy * s;
            let lat = -dx * s + dy * c;
            (along, -1.0 + k * lat)
        };
        let (ga, _) = g(a);
        let (gb, _) = g(b);
        if ga <= 0.0 {
            return a;
        }
        if gb >= 0.0 {
            return b;
        }
        for _ in 0..60 {
            let (gv, dg) = g(r);
            if gv == 0.0 {
                return r;
            }
            if gv > 0.0 {
                a = r;
            } else {
                b = r;
            }
            let mut next = if dg < 0.0 { r - gv / dg } else { f64::NAN };
            if !(next > a && next < b) {
                next = 0.5 * (a + b);
            }
            if (next - r).abs() < tol || b - a < tol {
                return next;
            }
            r = next;
        }
        r
    }

    /// Refines the foot point near sample `best`: the projection, its distance and whether it
    /// is a true foot point (not a clamped end beyond which the point lies).
    fn foot_near(&self, x: f64, y: f64, best: usize) -> Option<(Projection, f64, bool)> {
        let smp = self.samples();
        let a = smp.get(best.saturating_sub(1))?.sig;
        let b = smp.get((best + 1).min(smp.len().saturating_sub(1)))?.sig;
        let r = self.refine(x, y, a, b, smp.get(best)?.sig);
        let (px, py, h, k) = self.pose_rel(r);
        let (s, c) = h.sin_cos();
        let (dx, dy) = (x - px, y - py);
        let along = dx * c + dy * s;
        let dist = dx.hypot(dy);
        let tol = END_TOLERANCE_M.max(1e-6 * (1.0 + dist));
        let valid = !((r <= 0.0 || r >= self.length) && along.abs() > tol);
        let q = Projection {
            pose: PathPose {
                s: self.start_station + r,
                x: px,
                y: py,
                heading: crate::angle::wrap_pi(h),
                curvature: k,
            },
            offset: -dx * s + dy * c,
        };
        Some((q, dist, valid))
    }

    /// Nearest foot point among the local distance minima of samples `lo..hi`.
    fn project_in(&self, x: f64, y: f64, lo: usize, hi: usize) -> Option<Projection> {
        let smp = self.samples();
        let hi = hi.min(smp.len());
        if lo >= hi {
            return None;
        }
        let d2 = |j: usize| {
            smp.get(j)
                .map_or(f64::INFINITY, |sp| (sp.x - x).powi(2) + (sp.y - y).powi(2))
        };
        // local minima of the sampled distance, nearest first (at most 4 refined)
        let mut cand: Vec<(f64, usize)> = Vec::new();
        for j in lo..hi {
            let dj = d2(j);
            let left = if j > lo { d2(j - 1) } else { f64::INFINITY };
            let right = if j + 1 < hi { d2(j + 1) } else { f64::INFINITY };
            if dj <= left && dj <= right {
                cand.push((dj, j));
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        // the nearest candidate wins; if it is an end beyond which the point lies, there is
        // no foot point (a farther foot elsewhere is not substituted)
        let mut best: Option<(Projection, f64, bool)> = None;
        for &(_, j) in cand.iter().take(4) {
            if let Some(q) = self.foot_near(x, y, j)
                && best.as_ref().is_none_or(|b| q.1 < b.1)
            {
                best = Some(q);
            }
        }
        best.filter(|b| b.2).map(|b| b.0)
    }
}

/// How far beyond either end a point may lie and still project onto that end, m: a rounding
/// error (a recorded first sample 36 µm before the start of the path fitted through it), not a
/// real overshoot.
pub const END_TOLERANCE_M: f64 = 1e-3;

impl ReferencePath for Alignment {
    fn start_station(&self) -> f64 {
        self.start_station
    }

    fn length(&self) -> f64 {
        self.length
    }

    fn pose_at(&self, s: f64) -> PathPose {
        let (i, sig) = self.locate(s);
        let (x, y, h, k) = self
            .pieces
            .get(i)
            .map_or((0.0, 0.0, 0.0, 0.0), |p| p.pose(sig));
        PathPose {
            s: s.clamp(self.start_station, self.end_station()),
            x,
            y,
            heading: crate::angle::wrap_pi(h),
            curvature: k,
        }
    }

    fn project(&self, x: f64, y: f64, hint: Option<f64>) -> Option<Projection> {
        let smp = self.samples();
        if let Some(h) = hint.filter(|h| h.is_finite()) {
            // fast path: Newton straight from the hint (sequential queries converge in 2–3 steps)
            if let Some(q) = self.newton_from(x, y, h - self.start_station) {
                return Some(q);
            }
            let p = self.pose_at(h);
            let d = (p.x - x).hypot(p.y - y);
            let r = h - self.start_station;
            let w = 2.0 * d + 4.0;
            let lo = smp.partition_point(|sp| sp.sig < r - w).saturating_sub(1);
            let hi = smp.partition_point(|sp| sp.sig <= r + w) + 1;
            if let Some(q) = self.project_in(x, y, lo, hi) {
                // accept a local answer only if it is not at the window's edge
                let edge_lo = smp.get(lo).map_or(0.0, |sp| sp.sig);
                let edge_hi = smp.get(hi.min(smp.len()) - 1).map_or(0.0, |sp| sp.sig);
                let rq = q.pose.s - self.start_station;
                if (rq > edge_lo + 1e-9 || lo == 0) && (rq < edge_hi - 1e-9 || hi >= smp.len()) {
                    return Some(q);
                }
            }
        }
        self.project_in(x, y, 0, smp.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_road() -> Alignment {
        Alignment::from_elements(
            10.0,
            20.0,
            0.3,
            5000.0,
            &[
                ElementSpec::Line { length: 100.0 },
                ElementSpec::Clothoid {
                    length: 60.0,
                    curvature_start: 0.0,
                    curvature_end: 1.0 / 150.0,
                },
                ElementSpec::Arc {
                    length: 200.0,
                    curvature: 1.0 / 150.0,
                },
                ElementSpec::Clothoid {
                    length: 80.0,
                    curvature_start: 1.0 / 150.0,
                    curvature_end: -1.0 / 300.0,
                },
                ElementSpec::Arc {
                    length: 100.0,
                    curvature: -1.0 / 300.0,
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn stations_and_round_trip() {
        let a = test_road();
        assert_eq!(a.start_station(), 5000.0);
        assert!((a.length() - 540.0).abs() < 1e-12);
        for i in 0..=540 {
            let s = 5000.0 + i as f64;
            let p = a.pose_at(s);
            let (sn, cs) = p.heading.sin_cos();
            for off in [-3.0, 0.0, 2.5] {
                let (x, y) = (p.x - off * sn, p.y + off * cs);
                let q = a.project(x, y, None).unwrap();
                assert!((q.pose.s - s).abs() < 1e-7, "{s} {off} {}", q.pose.s);
                assert!((q.offset - off).abs() < 1e-7);
                let q2 = a.project(x, y, Some(s - 3.0)).unwrap();
                assert!((q2.pose.s - s).abs() < 1e-7);
            }
        }
        assert!(a.project(0.0, 0.0, None).is_none());
    }

    #[test]
    fn is_shareable() {
        fn check<T: Clone + Send + Sync + std::fmt::Debug + 'static>() {}
        check::<Alignment>();
        let a = test_road();
        assert_eq!(
            a.reversed(0.0).offset(LateralOffset::constant(1.0), 0.0),
            Err(AlignmentError::OffsetOfComposite)
        );
    }

    #[test]
    fn tight_curves_and_joins() {
        // a hairpin: line, R 5 m half circle without spirals, line back, R 8 m the other way
        let a = Alignment::from_elements(
            0.0,
            0.0,
            0.0,
            0.0,
            &[
                ElementSpec::Line { length: 20.0 },
                ElementSpec::Arc {
                    length: std::f64::consts::PI * 5.0,
                    curvature: 0.2,
                },
                ElementSpec::Line { length: 20.0 },
                ElementSpec::Arc {
                    length: std::f64::consts::PI * 8.0,
                    curvature: -0.125,
                },
            ],
        )
        .unwrap();
        let mut s = 0.05;
        while s < a.length() - 0.05 {
            let p = a.pose_at(s);
            let r = 1.0 / p.curvature.abs().max(1e-9);
            for off in [-4.0, -1.0, 0.0, 1.0, 4.0] {
                // the other straight of the hairpin is 10 m away: stay nearer than 5 m
                if p.curvature != 0.0 && off * p.curvature.signum() >= r - 0.5 {
                    continue;
                }
                let (sn, cs) = p.heading.sin_cos();
                let (x, y) = (p.x - off * sn, p.y + off * cs);
                for hint in [None, Some(s - 0.3), Some(s + 2.0)] {
                    let q = a.project(x, y, hint).unwrap();
                    assert!(
                        (q.pose.s - s).abs() < 1e-7 && (q.offset - off).abs() < 1e-7,
                        "s {s} off {off} hint {hint:?}: {q:?}"
                    );
                }
            }
            s += 0.37;
        }
    }

    #[test]
    fn sub_keeps_stations() {
        let a = test_road();
        let b = a.sub(5050.0, 5300.0).unwrap();
        assert_eq!(b.start_station(), 5050.0);
        assert!((b.length() - 250.0).abs() < 1e-12);
        for s in [5050.0, 5123.4, 5299.0] {
            let (p, q) = (a.pose_at(s), b.pose_at(s));
            assert!((p.x - q.x).abs() < 1e-12 && (p.heading - q.heading).abs() < 1e-12);
        }
        assert_eq!(b.boundaries(), vec![5050.0, 5100.0, 5160.0, 5300.0]);
        assert!(a.sub(4000.0, 5100.0).is_err());
    }

    #[test]
    fn offset_circle_has_scaled_length() {
        let r = 100.0;
        let c = Alignment::from_elements(
            0.0,
            0.0,
            0.0,
            0.0,
            &[ElementSpec::Arc {
                length: 2.0 * std::f64::consts::PI * r,
                curvature: 1.0 / r,
            }],
        )
        .unwrap();
        let lane = c.offset(LateralOffset::constant(-3.5), 0.0).unwrap();
        let expect = 2.0 * std::f64::consts::PI * (r + 3.5);
        assert!((lane.length() - expect).abs() < 1e-9);
        let p = lane.pose_at(0.25 * expect);
        assert!((p.curvature - 1.0 / (r + 3.5)).abs() < 1e-12);
        assert!((p.x - (r + 3.5)).abs() < 1e-9 && (p.y - r).abs() < 1e-9);
        // reversed: same points, opposite heading, negative curvature
        let rev = lane.reversed(0.0);
        let q = rev.pose_at(0.75 * expect);
        assert!((q.x - p.x).abs() < 1e-9 && (q.y - p.y).abs() < 1e-9);
        assert!((q.curvature + 1.0 / (r + 3.5)).abs() < 1e-12);
        assert!(
            (crate::angle::wrap_pi(q.heading - p.heading).abs() - std::f64::consts::PI).abs()
                < 1e-9
        );
        let pr = rev.project(p.x - 0.2, p.y, None).unwrap();
        assert!((pr.pose.s - 0.75 * expect).abs() < 1e-6);
    }

    #[test]
    fn sub_of_lanes_and_reversed_pieces() {
        let a = test_road();
        let lane = a.offset(LateralOffset::constant(-3.5), 0.0).unwrap();
        let rev = lane.reversed(100.0);
        for road in [&lane, &rev] {
            let (s0, s1) = (road.start_station() + 37.0, road.end_station() - 55.5);
            let part = road.sub(s0, s1).unwrap();
            assert!((part.start_station() - s0).abs() < 1e-12);
            assert!(
                (part.length() - (s1 - s0)).abs() < 1e-9,
                "{}",
                part.length()
            );
            for k in 0..=20 {
                let s = s0 + (s1 - s0) * k as f64 / 20.0;
                let (p, q) = (road.pose_at(s), part.pose_at(s));
                assert!((p.x - q.x).hypot(p.y - q.y) < 1e-9, "{s}");
                assert!(crate::angle::wrap_pi(p.heading - q.heading).abs() < 1e-12);
                assert!((p.curvature - q.curvature).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn concat_and_reverse() {
        let a = test_road();
        let end = a.pose_at(a.end_station());
        let b = Alignment::from_elements(
            end.x,
            end.y,
            end.heading,
            0.0,
            &[ElementSpec::Line { length: 50.0 }],
        )
        .unwrap();
        let ab = Alignment::concat(&[a.clone(), b], 0.0).unwrap();
        assert!((ab.length() - 590.0).abs() < 1e-12);
        let p = ab.pose_at(565.0);
        let q = ab.project(p.x, p.y, None).unwrap();
        assert!((q.pose.s - 565.0).abs() < 1e-8);
        let r = a.reversed(0.0);
        let pa = a.pose_at(5100.0);
        let pr = r.pose_at(440.0);
        assert!((pa.x - pr.x).abs() < 1e-10 && (pa.y - pr.y).abs() < 1e-10);
    }

    #[test]
    fn spec_from_toml_like_json() {
        let s: ElementSpec = serde_json::from_str(
            r#"{"kind":"clothoid","length":10,"curvature_start":0,"curvature_end":0.1}"#,
        )
        .unwrap();
        assert_eq!(
            s,
            ElementSpec::Clothoid {
                length: 10.0,
                curvature_start: 0.0,
                curvature_end: 0.1
            }
        );
        assert!(
            serde_json::from_str::<ElementSpec>(r#"{"kind":"line","length":10,"radius":3}"#)
                .is_err()
        );
    }
}
