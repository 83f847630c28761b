//! Routes through road links and junctions: the lane at each road's exit, the next road and
//! lane, the direction each road is traversed in, and the concatenated route alignment.

use super::{OpenDrive, Road, RouteStep};
use crate::road::{RoadError, geometry_err};
use sttrack::road::{Alignment, ReferencePath};

impl OpenDrive {
    /// Lane id at the exit of road `r` (last section if forward, first if reversed).
    pub(super) fn exit_lane(
        &self,
        r: &Road,
        entry: i32,
        reversed: bool,
    ) -> Result<(i32, Option<i32>), RoadError> {
        if r.sections.is_empty() || entry == 0 {
            return Ok((entry, None));
        }
        let known = if reversed { r.sections.len() - 1 } else { 0 };
        let ids = self.lane_ids(r, known, entry)?;
        let si = if reversed { 0 } else { r.sections.len() - 1 };
        let id = ids.get(si).copied().flatten().ok_or_else(|| {
            self.not_found(format!(
                "lane {entry} of road {} ends before the road does",
                r.id
            ))
        })?;
        let link = r
            .sections
            .get(si)
            .and_then(|s| s.lanes.iter().find(|l| l.id == id))
            .and_then(|l| if reversed { l.predecessor } else { l.successor });
        Ok((id, link))
    }

    /// The routes' next road from `r` (exit link) towards `next` and the lane on it.
    pub(super) fn next_lane(
        &self,
        r: &Road,
        exit_id: i32,
        exit_link: Option<i32>,
        reversed: bool,
        next: &Road,
    ) -> Result<i32, RoadError> {
        let link = if reversed {
            &r.predecessor
        } else {
            &r.successor
        };
        let other = if reversed {
            &r.successor
        } else {
            &r.predecessor
        };
        // which link of `r` leads to `next`?
        let via = [link, other].into_iter().flatten().find(|l| {
            if l.junction {
                next.junction == l.id || self.junction_connects(&l.id, &r.id, &next.id)
            } else {
                l.id == next.id
            }
        });
        // or `next` (a connecting road) links back to `r`
        let back = [&next.predecessor, &next.successor]
            .into_iter()
            .flatten()
            .any(|l| !l.junction && l.id == r.id);
        if via.is_none() && !back {
            return Err(self.not_found(format!(
                "road {} does not connect to road {}",
                r.id, next.id
            )));
        }
        if exit_id == 0 {
            return Ok(0);
        }
        if let Some(l) = via.filter(|l| l.junction)
            && let Some(j) = self.junctions.iter().find(|j| j.id == l.id)
        {
            {
                for c in &j.connections {
                    if c.incoming == r.id && c.connecting == next.id {
                        if let Some(&(_, to)) = c.lane_links.iter().find(|(f, _)| *f == exit_id) {
                            return Ok(to);
                        }
                        return Err(self.not_found(format!(
                            "junction {}: no laneLink from lane {exit_id} of road {} into road {}",
                            j.id, r.id, next.id
                        )));
                    }
                }
            }
        }
        if let Some(l) = exit_link {
            return Ok(l);
        }
        // `next` is a connecting road whose lanes link back to our lane
        for sec in &next.sections {
            for l in &sec.lanes {
                if l.predecessor == Some(exit_id) || l.successor == Some(exit_id) {
                    return Ok(l.id);
                }
            }
        }
        Ok(exit_id)
    }

    fn junction_connects(&self, junction: &str, incoming: &str, connecting: &str) -> bool {
        self.junctions
            .iter()
            .filter(|j| j.id == junction)
            .flat_map(|j| j.connections.iter())
            .any(|c| c.incoming == incoming && c.connecting == connecting)
    }

    pub(super) fn default_reversed(r: &Road, lane: i32) -> bool {
        (lane > 0) != r.lht
    }

    /// Finds the route from road `start` and lane `lane` by following links to the end (or
    /// until a road repeats), at each junction taking the best way on (see
    /// [`Self::follow_route`], which also reports the ways not taken).
    pub fn find_route(&self, start: &str, lane: i32) -> Result<Vec<RouteStep>, RoadError> {
        Ok(self.follow_route(start, lane)?.steps)
    }

    pub(super) fn piece_end(
        &self,
        r: &Road,
        lane: i32,
        reversed: bool,
    ) -> Result<(f64, f64), RoadError> {
        let a = self.lane_piece(r, lane, reversed, true)?;
        let p = a.pose_at(a.end_station());
        Ok((p.x, p.y))
    }

    /// Whether `next` must be reversed so that it starts near `end`.
    pub(super) fn choose_direction(
        &self,
        next: &Road,
        lane: i32,
        end: (f64, f64),
    ) -> Result<bool, RoadError> {
        let reference =
            Alignment::from_placed(0.0, next.geometry.clone()).map_err(geometry_err(&self.file))?;
        let (a, b) = (
            reference.pose_at(0.0),
            reference.pose_at(reference.end_station()),
        );
        let _ = lane;
        let da = (a.x - end.0).hypot(a.y - end.1);
        let db = (b.x - end.0).hypot(b.y - end.1);
        Ok(db < da)
    }

    /// Resolves an explicit list of road ids (travel order) with lane `lane` on the first.
    pub fn route_steps(
        &self,
        roads: &[String],
        lane: Option<i32>,
    ) -> Result<Vec<RouteStep>, RoadError> {
        let first = roads
            .first()
            .ok_or_else(|| self.not_found("empty route".into()))?;
        let r0 = self.road(first)?;
        let lane0 = lane.unwrap_or(0);
        // direction of the first road: the end that touches the second road
        let mut reversed = match roads.get(1) {
            Some(n) => {
                let next = self.road(n)?;
                let nr = Alignment::from_placed(0.0, next.geometry.clone())
                    .map_err(geometry_err(&self.file))?;
                let own = Alignment::from_placed(0.0, r0.geometry.clone())
                    .map_err(geometry_err(&self.file))?;
                let (ns, ne) = (nr.pose_at(0.0), nr.pose_at(nr.end_station()));
                let (os, oe) = (own.pose_at(0.0), own.pose_at(own.end_station()));
                let d = |p: &sttrack::road::PathPose| {
                    (p.x - ns.x)
                        .hypot(p.y - ns.y)
                        .min((p.x - ne.x).hypot(p.y - ne.y))
                };
                d(&os) < d(&oe)
            }
            None => Self::default_reversed(r0, lane0),
        };
        let mut steps = Vec::new();
        let mut lane_id = lane0;
        let mut r = r0;
        for (k, id) in roads.iter().enumerate() {
            if k > 0 {
                let next = self.road(id)?;
                let (exit_id, exit_link) = self.exit_lane(r, lane_id, reversed)?;
                let nl = self.next_lane(r, exit_id, exit_link, reversed, next)?;
                let end = self.piece_end(r, lane_id, reversed)?;
                reversed = self.choose_direction(next, nl, end)?;
                lane_id = nl;
                r = next;
            }
            steps.push(RouteStep {
                road: r.id.clone(),
                lane: (lane_id != 0).then_some(lane_id),
                reversed,
            });
        }
        Ok(steps)
    }

    /// The alignment of a resolved route (stations from 0).
    pub fn route_alignment(&self, steps: &[RouteStep]) -> Result<Alignment, RoadError> {
        let parts = self.route_pieces(steps)?;
        Alignment::concat(&parts, 0.0).map_err(geometry_err(&self.file))
    }
}
