//! Poses and projection on an [`Alignment`](super::Alignment): piece lookup, the lazily built
//! projection samples, Newton foot-point iterations with bracketing, and the
//! [`ReferencePath`] implementation.

use super::Alignment;
use crate::road::path::{PathPose, Projection, ReferencePath};

/// Convergence tolerance of the foot-point iterations (m): a few ulps of the coordinates, so
/// that far from the origin (survey coordinates ~1e7 m) rounding noise does not stall them.
fn station_tolerance(x: f64, y: f64) -> f64 {
    1e-11 + 4.0 * f64::EPSILON * (x.abs() + y.abs())
}

/// Projection sample: relative station and position.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    pub(super) sig: f64,
    pub(super) x: f64,
    pub(super) y: f64,
}

impl Alignment {
    /// Piece index and arc length within it for an absolute station (clamped).
    pub(super) fn locate(&self, s: f64) -> (usize, f64) {
        self.locate_near(s, None)
    }

    /// [`Alignment::locate`] walking from the piece index `hint`.
    #[inline]
    fn locate_near(&self, s: f64, hint: Option<usize>) -> (usize, f64) {
        let r = (s - self.start_station).clamp(0.0, self.length);
        let i = super::piece::floor_index(&self.piece_starts, r, hint)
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
        // local minima of the sampled distance, nearest first (at most 4 refined); each
        // distance is computed once and handed on to its neighbours
        let mut cand: Vec<(f64, usize)> = Vec::new();
        let (mut left, mut dj) = (f64::INFINITY, d2(lo));
        for j in lo..hi {
            let right = if j + 1 < hi { d2(j + 1) } else { f64::INFINITY };
            if dj <= left && dj <= right {
                cand.push((dj, j));
            }
            (left, dj) = (dj, right);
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

/// Stations `(lo, hi)` (exclusive) inside one element of a piece without lateral offset,
/// kept [`SPAN_MARGIN_M`] away from the element's and the piece's ends (where the station
/// arithmetic could round into the neighbour), with the curvature law that
/// [`ReferencePath::curvature_at`] follows there: the look-ahead's stations a few metres
/// apart then cost a comparison and, on a clothoid, the general path's arithmetic without its
/// lookups.
#[derive(Debug, Clone, Copy)]
struct Span {
    lo: f64,
    hi: f64,
    law: Law,
}

/// The curvature over a [`Span`].
#[derive(Debug, Clone, Copy)]
enum Law {
    /// A line or an arc: one value (a reversed line's is −0, as the general path gives it).
    Constant(f64),
    /// A clothoid: `k0 + rate·(s_ref − s0)` at the reference station `s_ref` of the station,
    /// computed with the same operations in the same order as the general path (whose clamps
    /// do nothing inside the span), so bit for bit its value.
    Linear {
        /// Alignment start station plus the piece's relative start, split as the general
        /// path subtracts them: `(s − start_station) − piece_start`.
        start_station: f64,
        piece_start: f64,
        /// The piece's first reference station and arc length, and whether it runs backwards.
        s_from: f64,
        length: f64,
        reversed: bool,
        /// The element's start station on the chain, start curvature and curvature rate.
        s0: f64,
        k0: f64,
        rate: f64,
    },
}

impl Span {
    fn curvature(&self, s: f64) -> f64 {
        match self.law {
            Law::Constant(k) => k,
            Law::Linear {
                start_station,
                piece_start,
                s_from,
                length,
                reversed,
                s0,
                k0,
                rate,
            } => {
                let sig = (s - start_station) - piece_start;
                let fwd = if reversed { length - sig } else { sig };
                let k = k0 + rate * ((s_from + fwd) - s0);
                if reversed { -k } else { k }
            }
        }
    }
}

/// Distance a [`Span`] keeps from the ends of its element and piece, m: far above the rounding
/// of the stations (1e-9 m at survey stations of 1e7 m), far below any element.
const SPAN_MARGIN_M: f64 = 1e-6;

impl Alignment {
    /// The [`Span`] of element `j` of piece `i`'s chain, if the piece has no offset and the
    /// element is a line, an arc or a clothoid.
    fn span(&self, i: usize, j: usize) -> Option<Span> {
        use crate::road::element::Geometry;
        let p = self.pieces.get(i).filter(|p| p.offset.is_none())?;
        let e = p.chain.elements.get(j)?;
        let s0 = *p.chain.starts.get(j)?;
        let piece_start = *self.piece_starts.get(i)?;
        let law = match e.geometry {
            Geometry::Line => Law::Constant(if p.reversed { -0.0 } else { 0.0 }),
            Geometry::Arc { curvature } => {
                Law::Constant(if p.reversed { -curvature } else { curvature })
            }
            Geometry::Clothoid {
                curvature_start,
                curvature_end,
            } if e.length > 0.0 => Law::Linear {
                start_station: self.start_station,
                piece_start,
                s_from: p.s_from,
                length: p.length,
                reversed: p.reversed,
                s0,
                k0: curvature_start,
                rate: (curvature_end - curvature_start) / e.length,
            },
            _ => return None,
        };
        let a = s0.max(p.s_from);
        let b = p
            .chain
            .starts
            .get(j + 1)
            .copied()
            .unwrap_or(p.chain.length)
            .min(p.s_to);
        // reference stations to the piece's arc length, then to stations
        let (g0, g1) = if p.reversed {
            (p.length - (b - p.s_from), p.length - (a - p.s_from))
        } else {
            (a - p.s_from, b - p.s_from)
        };
        let base = self.start_station + piece_start;
        let lo = base + g0.max(0.0) + SPAN_MARGIN_M;
        let hi = base + g1.min(p.length) - SPAN_MARGIN_M;
        (lo < hi).then_some(Span { lo, hi, law })
    }
}

impl ReferencePath for Alignment {
    fn start_station(&self) -> f64 {
        self.start_station
    }

    fn has_grade(&self) -> bool {
        self.has_elevation()
    }

    fn curvature_at(&self, s: f64) -> f64 {
        let (i, sig) = self.locate(s);
        self.pieces.get(i).map_or(0.0, |p| p.curvature(sig))
    }

    fn curvatures_at(&self, stations: &[f64], out: &mut [f64]) {
        let (mut piece, mut element) = (None, None);
        let mut span: Option<Span> = None;
        for (o, &s) in out.iter_mut().zip(stations) {
            if let Some(c) = span.filter(|c| s > c.lo && s < c.hi) {
                *o = c.curvature(s);
                continue;
            }
            let (i, sig) = self.locate_near(s, piece);
            piece = Some(i);
            *o = self
                .pieces
                .get(i)
                .map_or(0.0, |p| p.curvature_near(sig, &mut element));
            span = element.and_then(|j| self.span(i, j));
        }
    }

    fn grade_at(&self, s: f64) -> f64 {
        Alignment::grade_at(self, s)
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
        if let Some(h) = hint.filter(|h| h.is_finite()) {
            // fast path: Newton straight from the hint (sequential queries converge in 2–3
            // steps), before the samples, which it does not need, are built
            if let Some(q) = self.newton_from(x, y, h - self.start_station) {
                return Some(q);
            }
            let smp = self.samples();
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
        self.project_in(x, y, 0, self.samples().len())
    }
}
