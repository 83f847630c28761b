//! Checking the built co-simulation network against the scenario: the lanes a vehicle of each
//! route drives in SUMO — from the approach to the exit, lane by lane along SUMO's connections
//! — lie on the scenario's lane sttrack plans on, and the approach continues the lanes it
//! leads into.
//!
//! - Every non-internal lane of the chain from its first lane on a mapped road on (the mapped
//!   roads and the straight extension after them) lies within the network's tolerance
//!   (`NetworkSettings::tolerance_m`, 5 cm) of the scenario's lane centre line over its whole
//!   length, and runs in its direction.
//! - Every internal (junction) lane of the chain from the merge edge on (where sttrack drives)
//!   lies within [`INTERNAL_TOLERANCE_M`] of it: netconvert draws junction lanes itself, from
//!   the lanes' ends, not from the OpenDRIVE connecting road (those before the merge edge are
//!   SUMO's to drive and are not checked).
//! - The inserted approach (`st_in`) continues each lane it leads into: its lanes' ends lie
//!   within the tolerance of the straight backward extension of the next lane.
//! - The ramp vehicles depart on lane 0 of the ramp's first edge: that lane leads to the
//!   acceleration lane.

use crate::net::{NetLane, Network};
use crate::network::lane_deviation;
use std::collections::BTreeSet;
use sttrack::road::ReferencePath;

/// Largest distance of a junction (internal) lane of a route from the merge edge on from the
/// scenario's lane centre line, m.
pub const INTERNAL_TOLERANCE_M: f64 = 0.5;

/// What [`check_route`] checks a route against.
pub(crate) struct RouteSpec<'a> {
    /// `mainline` or `ramp`.
    pub which: &'static str,
    /// The scenario's lane centre line.
    pub path: &'a dyn ReferencePath,
    /// Edges of the base network with a lane matched to the scenario's lane (the mapped
    /// roads): the chain is checked from its first lane on one of them on.
    pub mapped_edges: &'a BTreeSet<String>,
    /// Edges of the route, upstream to downstream.
    pub route: &'a [String],
    /// The lane of the route on the merge edge (merge lane or acceleration lane).
    pub anchor: &'a str,
    /// Tolerance of non-internal lanes, m.
    pub tolerance_m: f64,
    /// Lane index vehicles of this route depart on (`None`: any).
    pub depart_lane: Option<u32>,
}

fn edge_of(lane: &str) -> &str {
    lane.rsplit_once('_').map_or(lane, |(e, _)| e)
}

/// Deviation used to pick among lanes (a lane off the path ranks last).
fn rank(net: &Network, id: &str, path: &dyn ReferencePath) -> f64 {
    net.lanes
        .get(id)
        .and_then(|l| lane_deviation(l, path))
        .map_or(f64::INFINITY, |d| d.0)
}

/// The lanes (with the internal lanes between them) a vehicle in `anchor` drives along
/// `route`: back to the route's first edge and on to its last, at each junction the connected
/// lane closest to `path`. Forward, the chain ends where the lane has no connection onward
/// (the acceleration lane's end).
pub(crate) fn lane_chain(
    net: &Network,
    route: &[String],
    anchor: &str,
    path: &dyn ReferencePath,
) -> Result<Vec<String>, String> {
    let at = route
        .iter()
        .position(|e| e == edge_of(anchor))
        .ok_or_else(|| format!("lane {anchor} is not on the route {}", route.join(" ")))?;
    let mut back: Vec<String> = Vec::new();
    let mut cur = anchor.to_owned();
    for edge in route[..at].iter().rev() {
        let c = net
            .connections
            .iter()
            .filter(|c| c.to_lane == cur && edge_of(&c.from_lane) == edge)
            .min_by(|a, b| rank(net, &a.from_lane, path).total_cmp(&rank(net, &b.from_lane, path)))
            .ok_or_else(|| format!("no lane of edge {edge} leads into lane {cur}"))?;
        back.extend(c.via.clone());
        back.push(c.from_lane.clone());
        cur = c.from_lane.clone();
    }
    back.reverse();
    back.push(anchor.to_owned());
    let mut cur = anchor.to_owned();
    for edge in &route[at + 1..] {
        let Some(c) = net
            .connections
            .iter()
            .filter(|c| c.from_lane == cur && edge_of(&c.to_lane) == edge)
            .min_by(|a, b| rank(net, &a.to_lane, path).total_cmp(&rank(net, &b.to_lane, path)))
        else {
            break;
        };
        back.extend(c.via.clone());
        back.push(c.to_lane.clone());
        cur = c.to_lane.clone();
    }
    Ok(back)
}

/// Lateral distance of `lane`'s last point from the straight backward extension of `next`'s
/// first segment, m.
fn continuation_offset(lane: &NetLane, next: &NetLane) -> Option<f64> {
    let (p, [a, b]) = (
        lane.shape.last()?,
        [*next.shape.first()?, *next.shape.get(1)?],
    );
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    (len > 1e-9).then(|| ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])) / len)
}

/// Checks one route (see the module); `Err` says which SUMO lane is wrong, by how much, and
/// which lane was expected.
pub(crate) fn check_route(net: &Network, spec: &RouteSpec<'_>) -> Result<Vec<String>, String> {
    let chain = lane_chain(net, spec.route, spec.anchor, spec.path)?;
    if let (Some(want), Some(first)) = (spec.depart_lane, chain.first())
        && let Some(l) = net.lanes.get(first)
        && l.index != want
    {
        return Err(format!(
            "{} vehicles depart on lane {want} of edge {}, but the lane leading to {} is {first} (index {})",
            spec.which, l.edge, spec.anchor, l.index
        ));
    }
    let first_mapped = chain
        .iter()
        .position(|id| spec.mapped_edges.contains(edge_of(id)))
        .ok_or_else(|| {
            format!(
                "the route {} has no lane on the mapped roads",
                spec.route.join(" ")
            )
        })?;
    let anchor_at = chain.iter().position(|id| id == spec.anchor).unwrap_or(0);
    for (k, id) in chain.iter().enumerate() {
        let Some(l) = net.lanes.get(id) else {
            return Err(format!("lane {id} of the route is not in the network"));
        };
        if l.edge == "st_in" {
            let next = chain.get(k + 1..).and_then(|r| {
                r.iter()
                    .filter_map(|n| net.lanes.get(n))
                    .find(|n| !n.internal)
            });
            if let Some(n) = next
                && let Some(off) = continuation_offset(l, n)
                && off.abs() > spec.tolerance_m
            {
                return Err(format!(
                    "the inserted approach's lane {id} ends {:.2} m to the {} of the line of {}, the lane it leads into (expected within {} m)",
                    off.abs(),
                    if off > 0.0 { "left" } else { "right" },
                    n.id,
                    spec.tolerance_m
                ));
            }
            continue;
        }
        if k < first_mapped || (l.internal && k < anchor_at) {
            // upstream of the mapped roads: SUMO's own lanes, not planned on; junction lanes
            // before the merge edge, which netconvert draws itself, are driven by SUMO
            continue;
        }
        let dev = lane_deviation(l, spec.path);
        let tol = if l.internal {
            INTERNAL_TOLERANCE_M
        } else {
            spec.tolerance_m
        };
        match dev {
            Some((d, _, true)) if d <= tol => {}
            Some((d, s0, aligned)) => {
                return Err(format!(
                    "SUMO lane {id} of the route lies up to {d:.2} m from the scenario's {} lane{} (from station {s0:.1} m; expected within {tol} m){}",
                    spec.which,
                    if aligned {
                        ""
                    } else {
                        " and against its direction"
                    },
                    expected_lane(net, l, spec)
                ));
            }
            None => {
                return Err(format!(
                    "SUMO lane {id} of the route leaves the scenario's {} lane{}",
                    spec.which,
                    expected_lane(net, l, spec)
                ));
            }
        }
    }
    Ok(chain)
}

/// `; the lane of edge E on the scenario's lane is E_k` (or that none is).
fn expected_lane(net: &Network, got: &NetLane, spec: &RouteSpec<'_>) -> String {
    let best = net
        .lanes
        .values()
        .filter(|l| l.edge == got.edge && l.id != got.id)
        .filter_map(|l| lane_deviation(l, spec.path).map(|d| (l, d.0)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((l, d)) if d <= spec.tolerance_m.max(INTERNAL_TOLERANCE_M) => format!(
            "; expected {} (lane {} of edge {}, {d:.2} m from it), which the route does not reach",
            l.id, l.index, l.edge
        ),
        _ => format!("; no lane of edge {} lies on it", got.edge),
    }
}

/// The non-internal lane of `edges` whose centre line passes closest to `p` (ENU) among those
/// `p` projects onto (within a lane's length), and its distance, m: the SUMO lane a vehicle
/// sttrack drives at `p` is on. `moveToXY` is given this lane, so that SUMO puts the vehicle
/// into the lane it is in (given the lane it was in before, SUMO kept a merging vehicle on the
/// acceleration lane until that lane ended).
pub fn nearest_lane<'a>(
    net: &'a Network,
    edges: &[String],
    p: [f64; 2],
) -> Option<(&'a NetLane, f64)> {
    net.lanes
        .values()
        .filter(|l| !l.internal && edges.contains(&l.edge))
        .filter_map(|l| {
            l.shape
                .windows(2)
                .filter_map(|w| {
                    let (a, b) = (w[0], w[1]);
                    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                    let len2 = dx * dx + dy * dy;
                    if len2 < 1e-18 {
                        return None;
                    }
                    let u = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2;
                    (-1e-9..=1.0 + 1e-9)
                        .contains(&u)
                        .then(|| (p[0] - a[0] - u * dx).hypot(p[1] - a[1] - u * dy))
                })
                .reduce(f64::min)
                .map(|d| (l, d))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::parse_network;
    use sttrack::road::{Alignment, ElementSpec};

    /// Edge `A` (lanes 3.2 m wide, lane 1 on the scenario's lane y = 0, lane 0 at y = −3.2)
    /// fed by an approach `st_in` whose lanes lie `shift` m to the right of `A`'s.
    fn net(shift: f64) -> Network {
        let lane = |id: &str, i: u32, y: f64, x0: f64, x1: f64| {
            format!(
                r#"<lane id="{id}" index="{i}" speed="27" length="{}" width="3.2" shape="{x0},{y} {x1},{y}"/>"#,
                x1 - x0
            )
        };
        let xml = format!(
            r#"<net><location netOffset="0,0"/>
            <edge id="st_in" from="a" to="b">{}{}</edge>
            <edge id="A" from="b" to="c">{}{}</edge>
            <connection from="st_in" to="A" fromLane="0" toLane="0"/>
            <connection from="st_in" to="A" fromLane="1" toLane="1"/>
            <junction id="a" x="0" y="0"/><junction id="b" x="100" y="0"/><junction id="c" x="200" y="0"/>
            </net>"#,
            lane("st_in_0", 0, -3.2 - shift, 0.0, 95.0),
            lane("st_in_1", 1, -shift, 0.0, 95.0),
            lane("A_0", 0, -3.2, 100.0, 200.0),
            lane("A_1", 1, 0.0, 100.0, 200.0),
        );
        parse_network(&xml, "t.net.xml".as_ref()).unwrap()
    }

    fn check(net: &Network, anchor: &str) -> Result<Vec<String>, String> {
        let path = Alignment::from_elements(
            -500.0,
            0.0,
            0.0,
            -500.0,
            &[ElementSpec::Line { length: 800.0 }],
        )
        .unwrap();
        let mapped: BTreeSet<String> = ["A".to_string()].into();
        let route = ["st_in".to_string(), "A".to_string()];
        check_route(
            net,
            &RouteSpec {
                which: "mainline",
                path: &path,
                mapped_edges: &mapped,
                route: &route,
                anchor,
                tolerance_m: 0.05,
                depart_lane: None,
            },
        )
    }

    #[test]
    fn an_approach_off_the_lanes_it_leads_into_is_refused() {
        assert_eq!(check(&net(0.0), "A_1").unwrap(), ["st_in_1", "A_1"]);
        // shifted one lane to the right: st_in_1 lies where A_0 runs on, yet leads into A_1
        let e = check(&net(3.2), "A_1").unwrap_err();
        assert_eq!(
            e,
            "the inserted approach's lane st_in_1 ends 3.20 m to the right of the line of A_1, the lane it leads into (expected within 0.05 m)"
        );
    }

    #[test]
    fn a_route_lane_off_the_scenario_lane_names_the_lane_expected() {
        // anchored on A_0 (3.2 m right of the scenario's lane): A_1 is the lane on it
        let e = check(&net(0.0), "A_0").unwrap_err();
        assert_eq!(
            e,
            "SUMO lane A_0 of the route lies up to 3.20 m from the scenario's mainline lane (from station 100.0 m; expected within 0.05 m); expected A_1 (lane 1 of edge A, 0.00 m from it), which the route does not reach"
        );
    }

    #[test]
    fn the_nearest_lane_is_the_one_a_point_lies_in() {
        let n = net(0.0);
        let edges = ["st_in".to_string(), "A".to_string()];
        let (l, d) = nearest_lane(&n, &edges, [150.0, -1.0]).unwrap();
        assert_eq!((l.id.as_str(), d), ("A_1", 1.0));
        let (l, _) = nearest_lane(&n, &edges, [150.0, -2.0]).unwrap();
        assert_eq!(l.id, "A_0");
        assert!(nearest_lane(&n, &edges, [97.0, 0.0]).is_none());
    }
}
