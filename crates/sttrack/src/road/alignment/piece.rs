//! The pieces an [`Alignment`](super::Alignment) is made of: a shared chain of placed elements
//! (reference stations from 0), a stretch of it, possibly offset laterally (with its arc-length
//! map) and reversed.

use crate::road::element::{Element, FresnelStart, gl8};
use crate::road::offset::{CubicProfile, LateralOffset};
use std::sync::Arc;

/// A chain of placed elements; reference station 0 at the first element's start.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Chain {
    pub(super) elements: Vec<Element>,
    /// Reference station of each element's start.
    pub(super) starts: Vec<f64>,
    pub(super) length: f64,
    /// Fresnel constants of each clothoid element (one Fresnel evaluation per pose).
    pub(super) fresnel: Vec<Option<FresnelStart>>,
    /// `(sin, cos)` of each element's start heading.
    pub(super) start_sin_cos: Vec<(f64, f64)>,
    /// Elevation of the reference line over its reference station (m), if the road has a
    /// vertical profile.
    pub(super) elevation: Option<CubicProfile>,
}

/// Pose on the reference chain (heading unwrapped) with curvature rate.
#[derive(Debug, Clone, Copy)]
pub(super) struct RefPose {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) heading: f64,
    pub(super) k: f64,
    pub(super) dk: f64,
}

/// Largest steps [`floor_index`] walks from its hint before it falls back to a binary search.
const MAX_WALK: usize = 8;

/// `starts.partition_point(|&a| a <= x).saturating_sub(1)` for non-decreasing `starts` (the
/// last index whose start is at or below `x`, 0 below the first), found by walking from `hint`
/// when given: the same index, without the binary search's chain of dependent loads, for a
/// run of nearby queries (the controller's look-ahead asks for six stations a few metres apart).
#[inline]
pub(super) fn floor_index(starts: &[f64], x: f64, hint: Option<usize>) -> usize {
    let search = || starts.partition_point(|&a| a <= x).saturating_sub(1);
    let Some(h) = hint.filter(|_| !x.is_nan() && !starts.is_empty()) else {
        return search();
    };
    let below = |i: usize| starts.get(i).is_some_and(|&a| a <= x);
    let mut i = h.min(starts.len() - 1);
    for _ in 0..MAX_WALK {
        if below(i) {
            if !below(i + 1) {
                return i;
            }
            i += 1;
        } else if i == 0 {
            return 0;
        } else {
            i -= 1;
            if below(i) {
                return i;
            }
        }
    }
    search()
}

impl Chain {
    pub(super) fn index_at(&self, s: f64) -> usize {
        self.index_near(s, None)
    }

    /// [`Chain::index_at`] walking from the element index `hint`.
    #[inline]
    pub(super) fn index_near(&self, s: f64, hint: Option<usize>) -> usize {
        floor_index(&self.starts, s, hint).min(self.elements.len().saturating_sub(1))
    }
    pub(super) fn pose(&self, s: f64) -> RefPose {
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

impl Chain {
    /// Curvature at reference station `s`, 1/m (as [`Chain::pose`] gives it), the element
    /// index walked from `*hint` (`None`: searched), which it updates.
    #[inline]
    pub(super) fn curvature_near(&self, s: f64, hint: &mut Option<usize>) -> f64 {
        let i = self.index_near(s, *hint);
        *hint = Some(i);
        match (self.elements.get(i), self.starts.get(i)) {
            (Some(e), Some(&s0)) => e.curvature_at(s - s0),
            _ => 0.0,
        }
    }
}

/// Arc-length map of a laterally offset piece.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct OffsetMap {
    pub(super) offset: LateralOffset,
    /// Offset argument = reference chain station + `shift`.
    pub(super) shift: f64,
    /// Reference stations of the nodes (increasing, from `s_from` to `s_to`).
    pub(super) s_nodes: Vec<f64>,
    /// Arc length of the offset curve from `s_from` at each node.
    pub(super) sig_nodes: Vec<f64>,
}

/// A piece of an alignment: a stretch of a reference chain, possibly offset and reversed.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Piece {
    pub(super) chain: Arc<Chain>,
    pub(super) s_from: f64,
    pub(super) s_to: f64,
    pub(super) reversed: bool,
    pub(super) offset: Option<Arc<OffsetMap>>,
    /// Arc length of the piece, m.
    pub(super) length: f64,
}

impl Piece {
    pub(super) fn offset_speed(chain: &Chain, off: &LateralOffset, shift: f64, s: f64) -> f64 {
        let r = chain.pose(s);
        let (o, d1, _) = off.eval(s + shift);
        (1.0 - r.k * o).hypot(d1)
    }

    /// Reference station from forward arc length `sig` (offset pieces).
    pub(super) fn s_of_sigma(&self, m: &OffsetMap, sig: f64) -> f64 {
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
    pub(super) fn sigma_of_s(&self, m: &OffsetMap, s: f64) -> f64 {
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
    #[inline]
    pub(super) fn ref_station(&self, sig: f64) -> f64 {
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
    pub(super) fn sigma_of_ref(&self, s: f64) -> f64 {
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
    pub(super) fn pose(&self, sig: f64) -> (f64, f64, f64, f64) {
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

    /// Curvature at arc length `sig` of the piece, 1/m (as [`Piece::pose`] gives it; an
    /// offset piece takes the whole pose).
    pub(super) fn curvature(&self, sig: f64) -> f64 {
        self.curvature_near(sig, &mut None)
    }

    /// [`Piece::curvature`] with the chain's element index walked from `*hint` (updated).
    #[inline]
    pub(super) fn curvature_near(&self, sig: f64, hint: &mut Option<usize>) -> f64 {
        if self.offset.is_some() {
            return self.pose(sig).3;
        }
        let k = self
            .chain
            .curvature_near(self.ref_station(sig.clamp(0.0, self.length)), hint);
        if self.reversed { -k } else { k }
    }

    /// A projection sample at reference station `s`: an exact point of the piece and its
    /// station, exact without offset and linearly interpolated in the arc-length table with one
    /// (samples only seed the foot-point iteration, which uses exact poses).
    pub(super) fn sample_at_ref(&self, s: f64) -> (f64, f64, f64) {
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
    pub(super) fn joins(&self) -> Vec<f64> {
        self.chain
            .starts
            .iter()
            .copied()
            .filter(|&a| a > self.s_from + 1e-9 && a < self.s_to - 1e-9)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::floor_index;

    /// The walk finds the index the binary search finds, from every hint, with repeated starts
    /// (zero-length elements), below the first and above the last start, and for NaN.
    #[test]
    fn floor_index_is_the_binary_search_from_any_hint() {
        let starts = [
            0.0, 1.0, 1.0, 2.5, 4.0, 4.0, 4.0, 7.0, 8.0, 9.0, 10.0, 30.0, 31.0,
        ];
        let xs = [
            -1.0, 0.0, 0.5, 1.0, 2.0, 2.5, 3.9, 4.0, 5.0, 7.0, 9.5, 20.0, 30.5, 31.0, 99.0,
        ];
        for x in xs
            .into_iter()
            .chain([f64::NAN, f64::INFINITY, f64::NEG_INFINITY])
        {
            let want = starts.partition_point(|&a| a <= x).saturating_sub(1);
            assert_eq!(floor_index(&starts, x, None), want, "x = {x}");
            for h in 0..starts.len() + 3 {
                assert_eq!(floor_index(&starts, x, Some(h)), want, "x = {x}, hint {h}");
            }
        }
        assert_eq!(floor_index(&[], 1.0, Some(3)), 0);
    }
}
