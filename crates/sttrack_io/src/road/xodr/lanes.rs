//! Lane centre lines: lane ids across lane sections, the lateral offset of a lane's centre
//! (laneOffset + inner widths + half its own width), and the lane piece of one road.

use super::{Lane, OpenDrive, Road};
use crate::road::{RoadError, geometry_err};
use sttrack::road::{Alignment, CubicProfile, CubicRecord, LateralOffset, ReferencePath};

/// Shifts cubic `a + b t + c t² + d t³` (t = s − s0) to be expanded around `s0 + delta`.
fn shift_cubic(r: &CubicRecord, delta: f64) -> [f64; 4] {
    let (a, b, c, d) = (r.a, r.b, r.c, r.d);
    [
        a + delta * (b + delta * (c + delta * d)),
        b + delta * (2.0 * c + 3.0 * d * delta),
        c + 3.0 * d * delta,
        d,
    ]
}

impl OpenDrive {
    /// Lane ids per section of road `r`, given lane `lane` in section `known`; follows lane
    /// links between sections both ways (same id when no link is given).
    pub(super) fn lane_ids(
        &self,
        r: &Road,
        known: usize,
        lane: i32,
    ) -> Result<Vec<Option<i32>>, RoadError> {
        let n = r.sections.len();
        let mut ids = vec![None; n];
        let find = |si: usize, id: i32| -> Option<&Lane> {
            r.sections
                .get(si)
                .and_then(|s| s.lanes.iter().find(|l| l.id == id))
        };
        if find(known, lane).is_none() {
            return Err(self.not_found(format!(
                "{}/lanes/laneSection[{}]: no lane with id {lane}",
                r.path,
                known + 1
            )));
        }
        if let Some(slot) = ids.get_mut(known) {
            *slot = Some(lane);
        }
        // follow the lane links until the lane ends
        for si in known + 1..n {
            let Some(prev) = ids[si - 1].and_then(|id| find(si - 1, id)) else {
                break;
            };
            let id = prev.successor.unwrap_or(prev.id);
            ids[si] = find(si, id).map(|l| l.id);
        }
        for si in (0..known).rev() {
            let Some(next) = ids[si + 1].and_then(|id| find(si + 1, id)) else {
                break;
            };
            let id = next.predecessor.unwrap_or(next.id);
            ids[si] = find(si, id).map(|l| l.id);
        }
        Ok(ids)
    }

    /// The offset of lane centre line: laneOffset + inner lane widths + half the lane width.
    fn lane_offset(&self, r: &Road, ids: &[Option<i32>]) -> Result<LateralOffset, RoadError> {
        let mut records = Vec::new();
        for (si, sec) in r.sections.iter().enumerate() {
            let Some(id) = ids.get(si).copied().flatten() else {
                continue;
            };
            let s_end = r.sections.get(si + 1).map_or(f64::INFINITY, |n| n.s);
            let sign = if id > 0 { 1.0 } else { -1.0 };
            let involved: Vec<(&Lane, f64)> = sec
                .lanes
                .iter()
                .filter(|l| id != 0 && l.id.signum() == id.signum() && l.id.abs() <= id.abs())
                .map(|l| (l, if l.id == id { 0.5 } else { 1.0 }))
                .collect();
            // breakpoints: section start and every width record start inside the section
            let mut brk = vec![sec.s];
            for (l, _) in &involved {
                for w in &l.widths {
                    if w.s > sec.s && w.s < s_end {
                        brk.push(w.s);
                    }
                }
            }
            brk.sort_by(f64::total_cmp);
            brk.dedup();
            for &b in &brk {
                let mut sum = [0.0; 4];
                for (l, f) in &involved {
                    let idx = l.widths.partition_point(|w| w.s <= b + 1e-12);
                    let Some(w) = l.widths.get(idx.saturating_sub(1)) else {
                        continue;
                    };
                    let c = shift_cubic(w, b - w.s);
                    for k in 0..4 {
                        sum[k] += f * sign * c[k];
                    }
                }
                records.push(CubicRecord {
                    s: b,
                    a: sum[0],
                    b: sum[1],
                    c: sum[2],
                    d: sum[3],
                });
            }
        }
        let mut terms = vec![CubicProfile {
            records,
            factor: 1.0,
        }];
        if !r.lane_offset.is_empty() {
            terms.push(CubicProfile {
                records: r.lane_offset.clone(),
                factor: 1.0,
            });
        }
        Ok(LateralOffset { terms })
    }

    /// The centre line of lane `lane` of road `id` in the reference direction, over the lane
    /// sections where the lane exists from the first one that has it (stations = the lane's own
    /// arc length from 0).
    pub fn lane_centre(&self, id: &str, lane: i32) -> Result<Alignment, RoadError> {
        let r = self.road(id)?;
        self.lane_piece(r, lane, false, false)
    }

    /// Lane piece of road `r`. `lane` is the id at the entry section (first if forward, last if
    /// reversed) when `strict`, otherwise in the first section (in travel order) that has it.
    pub(super) fn lane_piece(
        &self,
        r: &Road,
        lane: i32,
        reversed: bool,
        strict: bool,
    ) -> Result<Alignment, RoadError> {
        let reference = self.reference_of(r)?;
        if lane == 0 && r.lane_offset.is_empty() {
            return Ok(if reversed {
                reference.reversed(0.0)
            } else {
                reference
            });
        }
        if r.sections.is_empty() {
            return Err(self.not_found(format!("{}: no lane sections, no lane {lane}", r.path)));
        }
        let n = r.sections.len();
        let entry = if reversed { n - 1 } else { 0 };
        let has = |si: usize| r.sections[si].lanes.iter().any(|l| l.id == lane);
        let known = if strict {
            entry
        } else if reversed {
            (0..n).rev().find(|&si| has(si)).unwrap_or(entry)
        } else {
            (0..n).find(|&si| has(si)).unwrap_or(entry)
        };
        let ids = self.lane_ids(r, known, lane)?;
        let first = ids.iter().position(Option::is_some).unwrap_or(0);
        let last = ids.iter().rposition(Option::is_some).unwrap_or(n - 1);
        let s_a = if first == 0 { 0.0 } else { r.sections[first].s };
        let s_b = r
            .sections
            .get(last + 1)
            .map_or(reference.end_station(), |x| {
                x.s.min(reference.end_station())
            });
        let base = if first == 0 && last + 1 == n {
            reference
        } else {
            reference.sub(s_a, s_b).map_err(geometry_err(&self.file))?
        };
        let off = self.lane_offset(r, &ids)?;
        let a = base.offset(off, 0.0).map_err(geometry_err(&self.file))?;
        Ok(if reversed { a.reversed(0.0) } else { a })
    }
}
