//! [`Alignment`]: the one concrete, arc-length-parameterised road path of sttrack.
//!
//! Built from elements ([`Alignment::from_elements`], [`Alignment::from_placed`]); edited into
//! lane centre lines, reversed, concatenated and cut (`edit`); projected onto and sampled
//! (`project`). The pieces it is made of are in `piece`; the vertical profile (elevation and
//! grade along the road) in `vertical`.

mod edit;
mod piece;
mod project;
#[cfg(test)]
mod tests;
mod vertical;

use super::element::{Element, Geometry};
use piece::{Chain, Piece};
use project::Sample;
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
    /// A clothoid turns more than [`MAX_SPIRAL_TURNING`]: a spiral that winds like that is no
    /// road, and a nearly circular one is evaluated piecewise at a cost that grows with its
    /// turning (a fuzzed 5 km spiral at 1 m radius made one import run for minutes).
    #[error(
        "element {index}: spiral turns {turning_rad} rad over {length} m; a road spiral turns at most {max} rad",
        max = MAX_SPIRAL_TURNING
    )]
    SpiralTooLong {
        /// 0-based element index.
        index: usize,
        /// Turning, rad (mean absolute curvature times length, an upper bound).
        turning_rad: f64,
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
    /// [`Alignment::with_elevation`] of an alignment that is already offset, reversed, cut or
    /// concatenated (give the reference line its profile first, then edit it).
    #[error(
        "only a plain reference alignment can be given a vertical profile (this one is offset, reversed, cut or concatenated)"
    )]
    ElevationOfComposite,
    /// A vertical profile record with a non-finite value or out of station order.
    #[error("vertical profile record {index}: {what}")]
    BadElevation {
        /// 0-based record index.
        index: usize,
        /// What is wrong.
        what: &'static str,
    },
}

/// One element of an [`Alignment::from_elements`] chain, chained G1 to the previous one.
///
/// Curvatures are 1/m, positive turning left (counter-clockwise). In TOML:
/// `{ kind = "clothoid", length = 100.0, curvature_start = 0.0, curvature_end = 0.002 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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

/// Position gap above which a route joint is reported, m (1 mm).
pub const JOINT_GAP_REPORT_M: f64 = 1e-3;
/// Heading kink above which a route joint is reported, rad (0.1°).
pub const JOINT_KINK_REPORT_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;

/// Where one part of a route meets the next (see [`Alignment::joints`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    /// Index of the part that ends here (the next one starts here), from 0.
    pub index: usize,
    /// Distance from the end of part `index` to the start of part `index + 1`, m.
    pub gap_m: f64,
    /// Heading of the next part's start minus heading of this part's end, rad in (−π, π].
    pub kink_rad: f64,
}

impl Joint {
    /// Whether the gap exceeds [`JOINT_GAP_REPORT_M`] or the kink [`JOINT_KINK_REPORT_RAD`].
    pub fn worth_reporting(&self) -> bool {
        self.gap_m > JOINT_GAP_REPORT_M || self.kink_rad.abs() > JOINT_KINK_REPORT_RAD
    }
}

/// Longest accepted element, m (real roads: a few km; this bounds the work on absurd input).
pub const MAX_ELEMENT_LENGTH: f64 = 1e6;
/// Largest accepted curvature, 1/m (radius 1 mm).
pub const MAX_CURVATURE: f64 = 1e3;
/// Largest accepted turning of one element, rad (about 1600 full circles).
pub const MAX_TURNING: f64 = 1e4;
/// Largest accepted turning of one clothoid, rad (8 full turns; road spirals turn well under
/// one). A nearly circular clothoid is integrated in pieces of at most 0.25 rad, so this
/// bounds the work of every pose on it.
pub const MAX_SPIRAL_TURNING: f64 = 50.0;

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
    if let Geometry::Clothoid {
        curvature_start,
        curvature_end,
    } = e.geometry
    {
        let turning_rad = 0.5 * (curvature_start.abs() + curvature_end.abs()) * e.length;
        if turning_rad > MAX_SPIRAL_TURNING {
            return Err(AlignmentError::SpiralTooLong {
                index: i,
                turning_rad,
                length: e.length,
            });
        }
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
            elevation: None,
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
}
