//! Alignment editing: lateral offsets (lane centre lines), reversal, concatenation, laps, cuts,
//! and the element table.

use super::piece::{OffsetMap, Piece};
use super::{Alignment, AlignmentError, ElementRow, Joint};
use crate::road::element::{Geometry, gl8};
use crate::road::offset::LateralOffset;
use crate::road::path::ReferencePath;
use std::sync::Arc;

impl Alignment {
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

    /// The joints between consecutive `parts` of a route: for each pair, the distance from the
    /// end of one part to the start of the next and the heading change there (see [`Joint`]).
    /// [`Alignment::concat`] joins the parts whatever these are; a joint above
    /// [`JOINT_GAP_REPORT_M`](crate::road::JOINT_GAP_REPORT_M) or
    /// [`JOINT_KINK_REPORT_RAD`](crate::road::JOINT_KINK_REPORT_RAD) is worth reporting.
    pub fn joints(parts: &[Alignment]) -> Vec<Joint> {
        parts
            .windows(2)
            .enumerate()
            .map(|(index, w)| {
                let a = w[0].pose_at(w[0].end_station());
                let b = w[1].pose_at(w[1].start_station());
                Joint {
                    index,
                    gap_m: (b.x - a.x).hypot(b.y - a.y),
                    kink_rad: crate::angle::wrap_pi(b.heading - a.heading),
                }
            })
            .collect()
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
}
