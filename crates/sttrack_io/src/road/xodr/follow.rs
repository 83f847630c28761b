//! Following links from a start road and lane: the ways on at each road's exit, which one a
//! followed route prefers, and every route reachable through all branches.
//!
//! At a junction every `connection` from the current road with a `laneLink` from the current
//! lane is a way on. They are ranked, best first, by
//! 1. the lane entered on the connecting road has the lane type of the current lane
//!    (`driving` stays `driving`);
//! 2. the road the connecting road leads on to has the road type (`<type type=..>`) that the
//!    current road has at its exit (a motorway stays on the motorway; two roads without type
//!    records count as the same);
//! 3. that onward road has more lanes of the current lane's type on the side travelled (a
//!    five-lane carriageway goes on along the carriageway, rather than turning into a
//!    three-lane street or a one-lane ramp);
//! 4. file order.

use super::{Lane, OpenDrive, Road, RouteStep};
use crate::road::RoadError;
use std::collections::HashMap;
use sttrack::road::ReferencePath;

/// Most roads one route is followed through.
pub const MAX_ROUTE_ROADS: usize = 10_000;

/// Most routes [`OpenDrive::reachable_routes`] lists.
pub const MAX_REACHABLE_ROUTES: usize = 1_000;

/// A way on from a road's exit: the road entered and the lane on it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RouteOption {
    /// Road entered (a junction's connecting road, or the linked road).
    pub road: String,
    /// Lane entered on it (`None` = the reference line).
    pub lane: Option<i32>,
    /// The road a junction's connecting road leads on to (`None` outside junctions).
    pub onward: Option<String>,
}

/// A junction where more than one way on was possible.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RouteBranch {
    /// Index of the route step whose road was left there (0 = the start road).
    pub step: usize,
    /// Junction id.
    pub junction: String,
    /// The way taken.
    pub taken: RouteOption,
    /// The ways not taken, best first.
    pub alternatives: Vec<RouteOption>,
}

/// A route found by following links (see [`OpenDrive::follow_route`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FollowedRoute {
    /// The roads in travel order.
    pub steps: Vec<RouteStep>,
    /// The junctions where another way on existed.
    pub branches: Vec<RouteBranch>,
    /// Why the route ends there.
    pub end: String,
}

/// One route of [`OpenDrive::reachable_routes`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReachableRoute {
    /// The roads in travel order.
    pub steps: Vec<RouteStep>,
    /// Length of each road's piece (lane centre line or reference line), m.
    pub lengths_m: Vec<f64>,
    /// Total length, m.
    pub length_m: f64,
    /// Why the route ends there (a dead end, or a road already on it).
    pub end: String,
}

/// Every route reachable from one road and lane.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReachableRoutes {
    /// The routes, depth first, best way on first: the first one is the route
    /// [`OpenDrive::follow_route`] takes.
    pub routes: Vec<ReachableRoute>,
    /// False when the listing stopped at [`MAX_REACHABLE_ROUTES`].
    pub complete: bool,
}

/// End point (x, y, m) and length (m) of a lane piece.
type PieceEnd = ((f64, f64), f64);

/// Depth-first work: a partial route to extend, or a finished one to list.
enum Frame {
    Expand(Vec<RouteStep>, Vec<f64>),
    Emit(ReachableRoute),
}

/// A way on, with what ranks it.
struct Way<'a> {
    road: &'a Road,
    lane: i32,
    onward: Option<String>,
    /// Whether the connecting road enters the onward road at its start.
    onward_at_start: bool,
    junction: Option<String>,
}

impl Way<'_> {
    fn option(&self) -> RouteOption {
        RouteOption {
            road: self.road.id.clone(),
            lane: (self.lane != 0).then_some(self.lane),
            onward: self.onward.clone(),
        }
    }
}

fn type_at(r: &Road, s: f64) -> Option<&str> {
    r.types
        .iter()
        .rev()
        .find(|(s0, _)| *s0 <= s + 1e-9)
        .or(r.types.first())
        .map(|(_, t)| t.as_str())
}

fn lane_in(r: &Road, section: usize, id: i32) -> Option<&Lane> {
    r.sections
        .get(section)
        .and_then(|s| s.lanes.iter().find(|l| l.id == id))
}

/// Lanes of type `kind` on the side of lane `side` (sign) in section `section` of `r`.
fn lanes_of_kind(r: &Road, section: usize, side: i32, kind: &str) -> usize {
    r.sections.get(section).map_or(0, |s| {
        s.lanes
            .iter()
            .filter(|l| l.id.signum() == side.signum() && l.kind == kind)
            .count()
    })
}

/// Whether the link `l` of a road points at road `id`.
fn links_road(l: &Option<super::Link>, id: &str) -> bool {
    l.as_ref().is_some_and(|l| !l.junction && l.id == id)
}

impl OpenDrive {
    /// The ways on from the exit of road `r` (lane `lane` on entry, `reversed` = travelled
    /// against its reference line), best first (see the module docs).
    fn ways_on<'a>(
        &'a self,
        r: &'a Road,
        lane: i32,
        reversed: bool,
    ) -> Result<Vec<Way<'a>>, RoadError> {
        let (exit_id, exit_link) = self.exit_lane(r, lane, reversed)?;
        let link = if reversed {
            &r.predecessor
        } else {
            &r.successor
        };
        let Some(link) = link else {
            return Ok(Vec::new());
        };
        if !link.junction {
            let next = self.road(&link.id)?;
            let nl = self.next_lane(r, exit_id, exit_link, reversed, next)?;
            return Ok(vec![Way {
                road: next,
                lane: nl,
                onward: None,
                onward_at_start: false,
                junction: None,
            }]);
        }
        let mut ways = Vec::new();
        for c in self
            .junctions
            .iter()
            .filter(|j| j.id == link.id)
            .flat_map(|j| j.connections.iter())
            .filter(|c| c.incoming == r.id)
        {
            let to = if exit_id == 0 {
                0
            } else {
                match c.lane_links.iter().find(|(f, _)| *f == exit_id) {
                    Some(&(_, to)) => to,
                    None => continue,
                }
            };
            let road = self.road(&c.connecting)?;
            let onward = if links_road(&road.predecessor, &r.id) {
                &road.successor
            } else {
                &road.predecessor
            };
            let onward = onward.as_ref().filter(|l| !l.junction);
            let onward_at_start = match onward {
                Some(l) => match l.at_start {
                    Some(s) => s,
                    // no contactPoint: the end of the onward road that links to the junction
                    None => self.road(&l.id).is_ok_and(|on| {
                        on.predecessor
                            .as_ref()
                            .is_some_and(|p| p.junction && p.id == link.id)
                    }),
                },
                None => false,
            };
            ways.push(Way {
                road,
                lane: to,
                onward: onward.map(|l| l.id.clone()),
                onward_at_start,
                junction: Some(link.id.clone()),
            });
        }
        let key = |w: &Way| self.preference(r, reversed, exit_id, w);
        ways.sort_by_key(|w| std::cmp::Reverse(key(w)));
        Ok(ways)
    }

    /// How well way `w` continues lane `exit_id` at the exit of road `r`: lane type kept, road
    /// type kept, lanes of that type on the onward road (larger is better).
    fn preference(&self, r: &Road, reversed: bool, exit_id: i32, w: &Way) -> (bool, bool, usize) {
        let (exit_section, exit_s) = if reversed {
            (0, 0.0)
        } else {
            (r.sections.len().saturating_sub(1), r.length)
        };
        let kind = lane_in(r, exit_section, exit_id).map(|l| l.kind.as_str());
        let forward = links_road(&w.road.predecessor, &r.id);
        let entry = if forward {
            0
        } else {
            w.road.sections.len().saturating_sub(1)
        };
        let lane_kind = lane_in(w.road, entry, w.lane).map(|l| l.kind.as_str());
        let own_type = type_at(r, exit_s);
        let onward = w.onward.as_deref().and_then(|id| self.road(id).ok());
        let Some(on) = onward else {
            return (kind == lane_kind, own_type == type_at(w.road, 0.0), 0);
        };
        // the onward road's end that touches the connecting road, and the lanes there that
        // run our way
        let at_start = w.onward_at_start;
        let (on_s, on_section) = if at_start {
            (0.0, 0)
        } else {
            (on.length, on.sections.len().saturating_sub(1))
        };
        // travelled forwards under right-hand traffic: the right (negative) lanes
        let side = if at_start != on.lht { -1 } else { 1 };
        let k = kind.unwrap_or("driving");
        (
            kind == lane_kind,
            own_type == type_at(on, on_s),
            lanes_of_kind(on, on_section, side, k),
        )
    }

    /// Why no way leads on from road `r` (lane `lane` on entry).
    fn dead_end(&self, r: &Road, lane: i32, reversed: bool) -> Result<String, RoadError> {
        let (exit_id, _) = self.exit_lane(r, lane, reversed)?;
        let end = if reversed { "start" } else { "end" };
        Ok(
            match if reversed {
                &r.predecessor
            } else {
                &r.successor
            } {
                None => format!("road {} has no link at its {end}", r.id),
                Some(l) => format!(
                    "junction {} has no connection from lane {exit_id} of road {}",
                    l.id, r.id
                ),
            },
        )
    }

    /// Follows links from road `start`, lane `lane` (0 = the reference line) to the end, or
    /// until a road would repeat, taking at each junction the best way on and recording the
    /// ways not taken. Ways on are ranked, best first, by
    /// 1. the lane entered on the connecting road has the lane type of the current lane
    ///    (`driving` stays `driving`);
    /// 2. the road the connecting road leads on to has the road type the current road has at
    ///    its exit (a motorway stays on the motorway; no type records on both counts as the
    ///    same);
    /// 3. that onward road has more lanes of the current lane's type on the side travelled (a
    ///    carriageway goes on along the carriageway rather than into a street or a ramp);
    /// 4. file order.
    pub fn follow_route(&self, start: &str, lane: i32) -> Result<FollowedRoute, RoadError> {
        let mut r = self.road(start)?;
        let mut reversed = Self::default_reversed(r, lane);
        let mut lane = lane;
        let mut steps = vec![RouteStep {
            road: r.id.clone(),
            lane: (lane != 0).then_some(lane),
            reversed,
        }];
        let mut branches = Vec::new();
        let end = loop {
            if steps.len() >= MAX_ROUTE_ROADS {
                break format!("stopped after {MAX_ROUTE_ROADS} roads");
            }
            let ways = self.ways_on(r, lane, reversed)?;
            let Some(best) = ways.first() else {
                break self.dead_end(r, lane, reversed)?;
            };
            if steps.iter().any(|s| s.road == best.road.id) {
                break format!("road {} is already on the route", best.road.id);
            }
            if let (Some(j), true) = (&best.junction, ways.len() > 1) {
                branches.push(RouteBranch {
                    step: steps.len() - 1,
                    junction: j.clone(),
                    taken: best.option(),
                    alternatives: ways[1..].iter().map(Way::option).collect(),
                });
            }
            let end = self.piece_end(r, lane, reversed)?;
            let next_rev = self.choose_direction(best.road, best.lane, end)?;
            steps.push(RouteStep {
                road: best.road.id.clone(),
                lane: (best.lane != 0).then_some(best.lane),
                reversed: next_rev,
            });
            (r, lane, reversed) = (best.road, best.lane, next_rev);
        };
        Ok(FollowedRoute {
            steps,
            branches,
            end,
        })
    }

    /// Every route from road `start`, lane `lane` (0 = the reference line): depth first
    /// through every way on at every junction (best first, as [`Self::follow_route`] ranks
    /// them), each route ending at a dead end or where the next road is already on it. At most
    /// [`MAX_REACHABLE_ROUTES`] routes.
    pub fn reachable_routes(&self, start: &str, lane: i32) -> Result<ReachableRoutes, RoadError> {
        let r0 = self.road(start)?;
        let rev0 = Self::default_reversed(r0, lane);
        let mut cache: HashMap<(String, i32, bool), PieceEnd> = HashMap::new();
        let mut piece = |r: &Road, lane: i32, rev: bool| -> Result<PieceEnd, RoadError> {
            let key = (r.id.clone(), lane, rev);
            if let Some(v) = cache.get(&key) {
                return Ok(*v);
            }
            let a = self.lane_piece(r, lane, rev, true)?;
            let p = a.pose_at(a.end_station());
            let v = ((p.x, p.y), a.length());
            cache.insert(key, v);
            Ok(v)
        };
        let first = RouteStep {
            road: r0.id.clone(),
            lane: (lane != 0).then_some(lane),
            reversed: rev0,
        };
        let mut stack = vec![Frame::Expand(vec![first], vec![piece(r0, lane, rev0)?.1])];
        let mut routes = Vec::new();
        while let Some(frame) = stack.pop() {
            let (steps, lengths) = match frame {
                Frame::Emit(route) => {
                    if routes.len() >= MAX_REACHABLE_ROUTES {
                        return Ok(ReachableRoutes {
                            routes,
                            complete: false,
                        });
                    }
                    routes.push(route);
                    continue;
                }
                Frame::Expand(s, l) => (s, l),
            };
            let Some(last) = steps.last() else { continue };
            let r = self.road(&last.road)?;
            let (lane, rev) = (last.lane.unwrap_or(0), last.reversed);
            let mut ends = Vec::new();
            let mut next = Vec::new();
            let mut best_repeats = false;
            match self.ways_on(r, lane, rev) {
                Err(e) => ends.push(e.to_string()),
                Ok(ways) if ways.is_empty() => ends.push(self.dead_end(r, lane, rev)?),
                Ok(ways) if steps.len() >= MAX_ROUTE_ROADS => {
                    ends.push(format!(
                        "stopped after {MAX_ROUTE_ROADS} roads ({} ways on)",
                        ways.len()
                    ));
                }
                Ok(ways) => {
                    for (k, w) in ways.iter().enumerate() {
                        if steps.iter().any(|s| s.road == w.road.id) {
                            ends.push(format!("road {} is already on the route", w.road.id));
                            best_repeats |= k == 0;
                            continue;
                        }
                        let (end, _) = piece(r, lane, rev)?;
                        let nrev = self.choose_direction(w.road, w.lane, end)?;
                        let (_, len) = piece(w.road, w.lane, nrev)?;
                        let mut s = steps.clone();
                        let mut l = lengths.clone();
                        s.push(RouteStep {
                            road: w.road.id.clone(),
                            lane: (w.lane != 0).then_some(w.lane),
                            reversed: nrev,
                        });
                        l.push(len);
                        next.push(Frame::Expand(s, l));
                    }
                }
            }
            // listed where a followed route would stop: before the continuations when the
            // best way on repeats a road, after them otherwise
            let emit = (!ends.is_empty()).then(|| {
                Frame::Emit(ReachableRoute {
                    length_m: lengths.iter().sum(),
                    steps,
                    lengths_m: lengths,
                    end: ends.join("; "),
                })
            });
            if !best_repeats {
                stack.extend(emit);
                stack.extend(next.into_iter().rev());
            } else {
                stack.extend(next.into_iter().rev());
                stack.extend(emit);
            }
        }
        Ok(ReachableRoutes {
            routes,
            complete: true,
        })
    }
}
