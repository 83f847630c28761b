//! The co-simulation network: the scenario's OpenDRIVE file converted by `netconvert`
//! (cached by content hash), extended along the scenario's mainline so that the merge station
//! and the lanes after it exist, its lanes matched to the scenario's mainline and ramp lanes.
//!
//! Frames: SUMO x, y = ENU x, y + `netOffset` (read from the network); every shape here is in
//! ENU. The merge frame is the scenario's: station along the mainline lane (`s`, the front of
//! a vehicle), lateral offset from its centre line (`n`, left positive).

use crate::convert::convert;
use crate::locate::SumoTools;
use crate::net::{NetEdge, NetError, NetLane, Network, read_network};
use crate::routecheck::{RouteSpec, check_route};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use sttrack::road::ReferencePath;

/// How the co-simulation network is built.
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkSettings {
    /// Station of the merge point, m (merge frame).
    pub merge_station_m: f64,
    /// The acceleration lane ends this far after the merge station, m (SUMO's human drivers
    /// must have changed lanes by then). 50–100 m.
    pub accel_tail_m: f64,
    /// Length of the mainline after the end of the acceleration lane, m.
    pub out_length_m: f64,
    /// Length of the mainline inserted before the first mapped mainline road, m.
    pub in_length_m: f64,
    /// Speed limit of the mainline edges, m/s.
    pub mainline_speed_mps: f64,
    /// Speed limit of the ramp edges, m/s.
    pub ramp_speed_mps: f64,
    /// Largest distance between a SUMO lane shape and the scenario's lane centre line for the
    /// two to match, m.
    pub tolerance_m: f64,
    /// Directory of the converted networks (named by content hash).
    pub cache_dir: PathBuf,
}

/// The role of a lane in the merge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneKind {
    /// The mainline lane the ramp joins, or a lane leading into it or following it.
    Merge,
    /// The ramp lane, the acceleration lane, or a lane leading into them.
    Ramp,
    /// Anything else (other mainline lanes, the opposite direction).
    Other,
}

/// Where a lane lies in the merge frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneInfo {
    /// Merge-frame station of the lane's start, m: a vehicle at lane position `p` has its front
    /// at station `start_station_m + p` (upstream lanes: along the route to the merge).
    pub start_station_m: f64,
    /// Role.
    pub kind: LaneKind,
}

/// A SUMO lane matched to a scenario lane.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneMatch {
    /// `mainline` or `ramp`.
    pub which: &'static str,
    /// SUMO lane id.
    pub lane: String,
    /// Largest distance of the SUMO lane shape from the scenario's centre line, m.
    pub max_deviation_m: f64,
}

/// The network of a co-simulation.
#[derive(Debug, Clone)]
pub struct CosimNetwork {
    /// The network file.
    pub net_file: PathBuf,
    /// Its contents.
    pub net: Network,
    /// The SUMO lane of the scenario's mainline lane (on the merge edge).
    pub merge_lane: String,
    /// The SUMO lane of the acceleration lane (the ramp lane on the merge edge).
    pub accel_lane: String,
    /// Lateral offset of the acceleration lane from the mainline lane, m (negative: right).
    pub ramp_offset_m: f64,
    /// Mainline route (edge ids, upstream to downstream).
    pub mainline_route: Vec<String>,
    /// Ramp route.
    pub ramp_route: Vec<String>,
    /// Merge-frame placement of every lane reached from the merge area.
    pub lanes: BTreeMap<String, LaneInfo>,
    /// The matches of the scenario's lanes (mapped part of the road) to SUMO lanes.
    pub matches: Vec<LaneMatch>,
    /// Station where the mapped mainline road starts (the merge edge's start), m.
    pub zone_start_m: f64,
}

/// The network could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// netconvert failed.
    #[error("netconvert failed on {input}: {message}{hint}")]
    Netconvert {
        /// Input file.
        input: PathBuf,
        /// netconvert's own error lines (repeated lines once, with their count) and its last
        /// line, joined by `; `.
        message: String,
        /// What in the file netconvert does not take and how to work around it (empty when
        /// not known), starting with ` — `.
        hint: String,
    },
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        message: String,
    },
    /// The network could not be read.
    #[error(transparent)]
    Net(#[from] NetError),
    /// A scenario lane has no counterpart in SUMO's network.
    #[error(
        "{xodr}: the scenario's {which} lane has no lane in SUMO's network within {tolerance_m} m (closest: {closest})"
    )]
    LaneMissing {
        /// The OpenDRIVE file.
        xodr: PathBuf,
        /// `mainline` or `ramp`.
        which: &'static str,
        /// Tolerance, m.
        tolerance_m: f64,
        /// The closest lane and its deviation.
        closest: String,
    },
    /// A route's lanes in SUMO do not follow the scenario's lane (see [`crate::routecheck`]).
    #[error(
        "{xodr}: the {which} route in SUMO's network does not follow the scenario's {which} lane: {message}"
    )]
    RouteLane {
        /// The OpenDRIVE file.
        xodr: PathBuf,
        /// `mainline` or `ramp`.
        which: &'static str,
        /// Which SUMO lane is wrong, by how much, and which was expected.
        message: String,
    },
    /// The network has a shape the co-simulation does not handle.
    #[error("{xodr}: {message}")]
    Unsupported {
        /// The OpenDRIVE file.
        xodr: PathBuf,
        /// What.
        message: String,
    },
}

/// Largest distance of a lane's shape (sampled every metre) from `path`, the station of its
/// first point, and whether it runs in the path's direction. `None` when a point does not
/// project onto the path.
pub fn lane_deviation(lane: &NetLane, path: &dyn ReferencePath) -> Option<(f64, f64, bool)> {
    let mut max = 0.0f64;
    let mut first = None;
    let mut aligned = true;
    let mut hint = None;
    for w in lane.shape.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        if len < 1e-9 {
            continue;
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (len.ceil() as usize).max(1);
        let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
        for k in 0..=n {
            let u = k as f64 / n as f64;
            let (x, y) = (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]));
            let q = path.project(x, y, hint)?;
            hint = Some(q.pose.s);
            first.get_or_insert(q.pose.s);
            max = max.max(q.offset.abs());
            if sttrack::angle::wrap_pi(heading - q.pose.heading).abs() > 0.5 {
                aligned = false;
            }
        }
    }
    if first.is_none() {
        // a lane of no length (netconvert's 0.1 m junction lanes, written with coincident
        // points): its position alone, with no direction to disagree
        let p = lane.shape.first()?;
        let q = path.project(p[0], p[1], None)?;
        return Some((q.offset.abs(), q.pose.s, true));
    }
    Some((max, first?, aligned))
}

/// The SUMO lane that best matches `path` over stations `[from, to]`: non-internal, in the
/// path's direction, inside the station range; error when none lies within `tol`.
fn match_lane(
    net: &Network,
    path: &dyn ReferencePath,
    range: [f64; 2],
    tol: f64,
    which: &'static str,
    xodr: &Path,
) -> Result<Vec<LaneMatch>, NetworkError> {
    let mut found = Vec::new();
    let mut closest: Option<(String, f64)> = None;
    for l in net.lanes.values().filter(|l| !l.internal) {
        let Some((dev, s0, aligned)) = lane_deviation(l, path) else {
            continue;
        };
        let s1 = s0 + l.length_m;
        if !aligned || s0 < range[0] - 2.0 || s1 > range[1] + 2.0 {
            continue;
        }
        if closest.as_ref().is_none_or(|c| dev < c.1) {
            closest = Some((l.id.clone(), dev));
        }
        if dev <= tol {
            found.push(LaneMatch {
                which,
                lane: l.id.clone(),
                max_deviation_m: dev,
            });
        }
    }
    if found.is_empty() {
        return Err(NetworkError::LaneMissing {
            xodr: xodr.into(),
            which,
            tolerance_m: tol,
            closest: closest.map_or_else(
                || "no lane along it".into(),
                |(id, d)| format!("lane {id} at {d:.2} m"),
            ),
        });
    }
    Ok(found)
}

/// Builds (or takes from the cache) the co-simulation network of a scenario whose mainline
/// and ramp lane centre lines are `mainline` and `ramp` (stations of the mapped roads in
/// `mapped_mainline` / `mapped_ramp`).
#[allow(clippy::too_many_arguments)]
pub fn build_network(
    tools: &SumoTools,
    xodr: &Path,
    mainline: &dyn ReferencePath,
    mapped_mainline: [f64; 2],
    ramp: &dyn ReferencePath,
    mapped_ramp: [f64; 2],
    settings: &NetworkSettings,
) -> Result<CosimNetwork, NetworkError> {
    let base_file = convert(tools, xodr, &[], &[], &settings.cache_dir)?;
    let base = read_network(&base_file)?;
    let tol = settings.tolerance_m;
    let mut matches = match_lane(&base, mainline, mapped_mainline, tol, "mainline", xodr)?;
    let ramp_matches = match_lane(&base, ramp, mapped_ramp, tol, "ramp", xodr)?;
    let unsupported = |message: String| NetworkError::Unsupported {
        xodr: xodr.into(),
        message,
    };
    let (merge, accel) =
        merge_lanes(&base, mainline, &matches, &ramp_matches).map_err(unsupported)?;
    let ext = plan_extension(&base, mainline, &merge, &accel, settings).map_err(unsupported)?;
    let mut args: Vec<String> = ext
        .unset_signal
        .iter()
        .flat_map(|j| ["--tls.unset".to_owned(), j.clone()])
        .collect();
    if !ext.continuations.is_empty() {
        args.push("--remove-edges.explicit".to_owned());
        args.push(ext.continuations.join(","));
    }
    let net_file = convert(
        tools,
        xodr,
        &ext.files(settings),
        &args,
        &settings.cache_dir,
    )?;
    let net = read_network(&net_file)?;
    for id in [&merge.id, &accel.id] {
        if !net.lanes.contains_key(id) {
            return Err(unsupported(format!(
                "lane {id} disappeared from the extended network"
            )));
        }
    }
    let route = |first: &[&String]| -> Vec<String> {
        first
            .iter()
            .map(|e| (*e).clone())
            .chain([ext.merge_edge.id.clone(), "st_acc".into(), "st_out".into()])
            .collect()
    };
    let st_in = "st_in".to_owned();
    let mainline_route = route(&[&st_in, &ext.up_edge.id]);
    let ramp_route = route(&[&ext.ramp_edge]);
    let edges = |m: &[LaneMatch]| -> BTreeSet<String> {
        m.iter()
            .filter_map(|m| base.lanes.get(&m.lane).map(|l| l.edge.clone()))
            .collect()
    };
    for (which, path, route, anchor, m, depart) in [
        (
            "mainline",
            mainline,
            &mainline_route,
            &merge.id,
            &matches,
            None,
        ),
        ("ramp", ramp, &ramp_route, &accel.id, &ramp_matches, Some(0)),
    ] {
        let spec = RouteSpec {
            which,
            path,
            mapped_edges: &edges(m),
            route,
            anchor,
            tolerance_m: tol,
            depart_lane: depart,
        };
        check_route(&net, &spec).map_err(|message| NetworkError::RouteLane {
            xodr: xodr.into(),
            which,
            message,
        })?;
    }
    matches.extend(ramp_matches);
    let lanes = place_lanes(&net, mainline, &merge.id, &accel.id, tol);
    let ramp_offset_m = net
        .lanes
        .get(&accel.id)
        .and_then(|l| l.shape.first())
        .and_then(|p| mainline.project(p[0], p[1], None))
        .map_or(-ext.width, |q| q.offset);
    Ok(CosimNetwork {
        net_file,
        net,
        merge_lane: merge.id.clone(),
        accel_lane: accel.id.clone(),
        ramp_offset_m,
        mainline_route,
        ramp_route,
        lanes,
        matches,
        zone_start_m: ext.merge_s0,
    })
}

/// The merge lane (the last matched mainline lane downstream, index 1 of its edge) and the
/// acceleration lane beside it (a matched ramp lane, index 0 of the same edge).
fn merge_lanes(
    base: &Network,
    mainline: &dyn ReferencePath,
    matches: &[LaneMatch],
    ramp_matches: &[LaneMatch],
) -> Result<(NetLane, NetLane), String> {
    let merge = matches
        .iter()
        .filter_map(|m| base.lanes.get(&m.lane))
        .max_by(|a, b| {
            let sa = lane_deviation(a, mainline).map_or(0.0, |d| d.1);
            let sb = lane_deviation(b, mainline).map_or(0.0, |d| d.1);
            sa.total_cmp(&sb)
        })
        .cloned()
        .ok_or_else(|| "no mainline lane".to_string())?;
    let accel = ramp_matches
        .iter()
        .filter_map(|m| base.lanes.get(&m.lane))
        .find(|l| l.edge == merge.edge)
        .cloned()
        .ok_or_else(|| {
            format!(
                "no ramp lane runs beside the mainline lane {} (no acceleration lane)",
                merge.id
            )
        })?;
    if accel.index != 0 || merge.index != 1 {
        return Err(format!(
            "the acceleration lane must be lane 0 and the mainline lane lane 1 of edge {} (got {} and {})",
            merge.edge, accel.index, merge.index
        ));
    }
    Ok((merge, accel))
}

/// The straight extension of the network past the merge edge and before the upstream edge:
/// where its nodes go and which edges and lanes it joins.
struct Extension {
    /// Edges of the user's road that leave the merge edge's end node in the direction of
    /// travel (the mapped road's continuation): the straight extension `st_acc` takes their
    /// place and they are removed (`--remove-edges.explicit`). Left in, they split the
    /// junction's lanes into one internal edge per connection, SUMO maps a vehicle in the
    /// junction back onto the merge edge's end, and sees it brake at 300–500 m/s² (Town06's
    /// road 71 after road 40: 52 emergency brakings in 120 s).
    continuations: Vec<String>,
    /// Lanes of the merge edge and of the upstream mainline edge.
    n_lanes: usize,
    up_lanes: usize,
    /// Lane width on the merge edge and upstream, m.
    width: f64,
    up_width: f64,
    /// Station of the merge lane's start on the scenario mainline, m.
    merge_s0: f64,
    merge_edge: NetEdge,
    up_edge: NetEdge,
    ramp_edge: String,
    /// Index of the ramp lane on `ramp_edge` (its own speed limit when the ramp edge is the
    /// upstream mainline edge too).
    ramp_lane: u32,
    /// Left border points (SUMO edge shape, ENU) at the merge edge's end, the acceleration
    /// lane's end and the outflow's end; the inflow's start point.
    e0: [f64; 2],
    acc_end: [f64; 2],
    out_end: [f64; 2],
    in_start: [f64; 2],
    /// The upstream edge's left border at its start, when its start node lies off it (the
    /// inflow then gets this border as its shape, so that its lanes continue the upstream
    /// edge's lanes).
    in_border: Option<[f64; 2]>,
    /// The upstream edge's start node when it has a traffic light: netconvert is told to
    /// leave it unsignalised (`--tls.unset`), so that the approach's vehicles are not stopped
    /// by a signal of the user's road upstream of the merge area.
    unset_signal: Option<String>,
}

/// The acceleration lane ends at least this far into the straight extension after the mapped
/// road, m (its end is a node of the extension).
pub const MIN_EXTENSION_M: f64 = 10.0;

/// The merge stations the co-simulation network can be built for, m: above
/// `road_end − accel_tail + MIN_EXTENSION_M` (the acceleration lane ends in the extension after
/// the mapped road ending at `road_end`) and up to `path_end − accel_tail − out_length` (the
/// lane's end and the exit lie on the scenario's mainline, which ends at `path_end`).
pub fn merge_station_range(road_end_m: f64, path_end_m: f64, s: &NetworkSettings) -> [f64; 2] {
    [
        road_end_m - s.accel_tail_m + MIN_EXTENSION_M,
        path_end_m - s.accel_tail_m - s.out_length_m,
    ]
}

/// The merge station lies in [`merge_station_range`] of a mapped road ending at `road_end_m`
/// and a scenario mainline ending at `path_end_m`; the error says what is wrong and the range.
fn check_merge_station(
    end_station: f64,
    path_end_m: f64,
    settings: &NetworkSettings,
) -> Result<(), String> {
    let [lo, hi] = merge_station_range(end_station, path_end_m, settings);
    if !(settings.merge_station_m > lo && settings.merge_station_m <= hi) {
        let why = if settings.merge_station_m <= lo {
            format!(
                "lies {:.1} m before the end of the mapped road ({end_station:.1} m), at most {:.1} m is possible: the co-simulation ends the acceleration lane {} m after the merge station, at least {MIN_EXTENSION_M} m into the straight extension after the mapped road",
                end_station - settings.merge_station_m,
                settings.accel_tail_m - MIN_EXTENSION_M,
                settings.accel_tail_m,
            )
        } else {
            format!(
                "leaves no room for the acceleration lane's last {} m and the {} m exit before the scenario's mainline ends ({:.1} m, extend_m included)",
                settings.accel_tail_m, settings.out_length_m, path_end_m
            )
        };
        return Err(format!(
            "the merge station {} m {why}; merge stations that work on this road: above {lo:.1} m and up to {hi:.1} m",
            settings.merge_station_m
        ));
    }
    Ok(())
}

/// Checks that the merge area is straight and long enough and places the extension.
fn plan_extension(
    base: &Network,
    mainline: &dyn ReferencePath,
    merge: &NetLane,
    accel: &NetLane,
    settings: &NetworkSettings,
) -> Result<Extension, String> {
    let n_lanes = base.lanes.values().filter(|l| l.edge == merge.edge).count();
    let width = merge.width_m;
    let (_, merge_s0, _) = lane_deviation(merge, mainline)
        .ok_or_else(|| "mainline lane off the scenario road".to_string())?;
    let edge = |id: &str| {
        base.edges
            .get(id)
            .cloned()
            .ok_or_else(|| format!("edge {id} missing"))
    };
    let junction = |id: &str| {
        base.junctions
            .get(id)
            .copied()
            .ok_or_else(|| format!("junction {id} missing"))
    };
    let merge_edge = edge(&merge.edge)?;
    let end_node = junction(&merge_edge.to)?;
    let end_station = mainline
        .project(end_node[0], end_node[1], None)
        .map_or(merge_s0 + merge.length_m, |q| q.pose.s);
    let acc_end = settings.merge_station_m + settings.accel_tail_m;
    check_merge_station(end_station, mainline.end_station(), settings)?;
    // straight mainline over the merge area
    for s in [end_station, acc_end, acc_end + settings.out_length_m] {
        let k = mainline.pose_at(s).curvature;
        if k.abs() > 1e-9 {
            return Err(format!(
                "the mainline is curved at station {s:.1} m (κ = {k}); the co-simulation needs a straight merge area"
            ));
        }
    }
    // left border of the leftmost lane: the edge shape of SUMO's right-spread lanes
    let left = width * (0.5 + (n_lanes - 1 - merge.index as usize) as f64);
    let border = |s: f64| {
        let p = mainline.pose_at(s);
        let (sh, ch) = p.heading.sin_cos();
        [p.x - left * sh, p.y + left * ch]
    };
    // the mainline lane leading into the merge edge, and the ramp edge leading into the
    // acceleration lane
    let feeder = |to: &str| {
        base.connections
            .iter()
            .find(|c| c.to_lane == to)
            .and_then(|c| base.lanes.get(&c.from_lane))
            .cloned()
            .ok_or_else(|| format!("nothing leads into {to}"))
    };
    let upstream = feeder(&merge.id)?;
    let up_edge = edge(&upstream.edge)?;
    let ramp_feeder = feeder(&accel.id)?;
    let up_start = junction(&up_edge.from)?;
    let dir = match upstream.shape.as_slice() {
        [a, b, ..] => {
            let l = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
            [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
        }
        _ => [1.0, 0.0],
    };
    let continuations = continuations(base, &merge_edge, mainline.pose_at(end_station).heading);
    // the extension starts where the road's continuation started: drawn from the node itself,
    // netconvert makes a junction of no length with 0.1 m lanes, SUMO counts those 0.1 m when
    // it moves a vehicle across and sees it brake at 20–40 m/s² (Town06: 15 in 120 s)
    let acc_start = continuations
        .iter()
        .flat_map(|e| base.lanes.values().filter(move |l| l.edge == *e))
        .filter_map(|l| l.shape.first())
        .filter_map(|p| mainline.project(p[0], p[1], None).map(|q| q.pose.s))
        .reduce(f64::min)
        .map_or(end_station, |s| s.max(end_station));
    let in_border = approach_border(base, &up_edge.id, up_start, settings.tolerance_m);
    let in_start = match in_border {
        Some((b, d)) => [
            b[0] - settings.in_length_m * d[0],
            b[1] - settings.in_length_m * d[1],
        ],
        None => [
            up_start[0] - settings.in_length_m * dir[0],
            up_start[1] - settings.in_length_m * dir[1],
        ],
    };
    Ok(Extension {
        continuations,
        n_lanes,
        up_lanes: base.lanes.values().filter(|l| l.edge == up_edge.id).count(),
        width,
        up_width: upstream.width_m,
        merge_s0,
        e0: border(acc_start),
        acc_end: border(acc_end),
        out_end: border(acc_end + settings.out_length_m),
        in_start,
        in_border: in_border.map(|b| b.0),
        unset_signal: base
            .signals
            .contains(&up_edge.from)
            .then(|| up_edge.from.clone()),
        merge_edge,
        up_edge,
        ramp_edge: ramp_feeder.edge,
        ramp_lane: ramp_feeder.index,
    })
}

/// The edges leaving `merge_edge`'s end node within 30° of `heading` (rad, ENU): the road's
/// own continuation past the mapped stretch, which the co-simulation's extension replaces.
fn continuations(base: &Network, merge_edge: &NetEdge, heading: f64) -> Vec<String> {
    let (sh, ch) = heading.sin_cos();
    base.edges
        .values()
        .filter(|e| e.from == merge_edge.to && e.id != merge_edge.id)
        .filter(|e| {
            base.lanes
                .values()
                .filter(|l| l.edge == e.id)
                .find_map(|l| match l.shape.as_slice() {
                    [a, b, ..] => {
                        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                        let len = dx.hypot(dy);
                        (len > 1e-9).then(|| (dx * ch + dy * sh) / len)
                    }
                    _ => None,
                })
                .is_some_and(|cos| cos > 30f64.to_radians().cos())
        })
        .map(|e| e.id.clone())
        .collect()
}

/// The left border of edge `edge`'s leftmost lane at its start and the lane's direction
/// there, when the edge's start node `node` lies more than `tol` to the side of that border
/// (SUMO places an edge of a node file with lanes spread to the right of the line between its
/// nodes; a junction node in the middle of a wide junction is not on the border).
fn approach_border(
    base: &Network,
    edge: &str,
    node: [f64; 2],
    tol: f64,
) -> Option<([f64; 2], [f64; 2])> {
    let left = base
        .lanes
        .values()
        .filter(|l| l.edge == edge)
        .max_by_key(|l| l.index)?;
    let (a, b) = (*left.shape.first()?, *left.shape.get(1)?);
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    if len < 1e-9 {
        return None;
    }
    let d = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
    let half = 0.5 * left.width_m;
    let border = [a[0] - half * d[1], a[1] + half * d[0]];
    let off = d[0] * (node[1] - border[1]) - d[1] * (node[0] - border[0]);
    (off.abs() > tol).then_some((border, d))
}

impl Extension {
    /// The netconvert input files of the extension: nodes, edges (with the scenario's speed
    /// limits) and lane connections.
    fn files(&self, settings: &NetworkSettings) -> [(&'static str, String); 3] {
        let (a, o, i0, e0) = (self.acc_end, self.out_end, self.in_start, self.e0);
        let nodes = format!(
            "<nodes>\n  <node id=\"st_acc_end\" x=\"{:.3}\" y=\"{:.3}\"/>\n  <node id=\"st_out_end\" x=\"{:.3}\" y=\"{:.3}\"/>\n  <node id=\"st_in_start\" x=\"{:.3}\" y=\"{:.3}\"/>\n</nodes>\n",
            a[0], a[1], o[0], o[1], i0[0], i0[1]
        );
        let v_m = settings.mainline_speed_mps;
        let (n_lanes, width) = (self.n_lanes, self.width);
        let mut edges = String::from("<edges>\n");
        let _ = writeln!(
            edges,
            "  <edge id=\"st_acc\" from=\"{}\" to=\"st_acc_end\" numLanes=\"{n_lanes}\" width=\"{width}\" speed=\"{v_m}\" shape=\"{:.3},{:.3} {:.3},{:.3}\"/>",
            self.merge_edge.to, e0[0], e0[1], a[0], a[1]
        );
        let _ = writeln!(
            edges,
            "  <edge id=\"st_out\" from=\"st_acc_end\" to=\"st_out_end\" numLanes=\"{}\" width=\"{width}\" speed=\"{v_m}\"/>",
            n_lanes - 1
        );
        let shape = self.in_border.map_or_else(String::new, |b| {
            format!(
                " shape=\"{:.3},{:.3} {:.3},{:.3}\"",
                i0[0], i0[1], b[0], b[1]
            )
        });
        let _ = writeln!(
            edges,
            "  <edge id=\"st_in\" from=\"st_in_start\" to=\"{}\" numLanes=\"{}\" width=\"{}\" speed=\"{v_m}\"{shape}/>",
            self.up_edge.from, self.up_lanes, self.up_width
        );
        for e in [&self.up_edge.id, &self.merge_edge.id] {
            if *e != self.ramp_edge {
                let _ = writeln!(edges, "  <edge id=\"{e}\" speed=\"{v_m}\"/>");
            }
        }
        let v_r = settings.ramp_speed_mps;
        if self.ramp_edge == self.up_edge.id {
            // mainline and ramp share the edge: the ramp's speed on the ramp lane only
            let _ = writeln!(
                edges,
                "  <edge id=\"{}\" speed=\"{v_m}\">\n    <lane index=\"{}\" speed=\"{v_r}\"/>\n  </edge>\n</edges>",
                self.ramp_edge, self.ramp_lane
            );
        } else {
            let _ = writeln!(
                edges,
                "  <edge id=\"{}\" speed=\"{v_r}\"/>\n</edges>",
                self.ramp_edge
            );
        }
        let mut cons = String::from("<connections>\n");
        for i in 0..n_lanes {
            let _ = writeln!(
                cons,
                "  <connection from=\"{}\" to=\"st_acc\" fromLane=\"{i}\" toLane=\"{i}\"/>",
                self.merge_edge.id
            );
            if i > 0 {
                let _ = writeln!(
                    cons,
                    "  <connection from=\"st_acc\" to=\"st_out\" fromLane=\"{i}\" toLane=\"{}\"/>",
                    i - 1
                );
            }
        }
        for i in 0..self.up_lanes {
            let _ = writeln!(
                cons,
                "  <connection from=\"st_in\" to=\"{}\" fromLane=\"{i}\" toLane=\"{i}\"/>",
                self.up_edge.id
            );
        }
        cons.push_str("</connections>\n");
        [
            ("ext.nod.xml", nodes),
            ("ext.edg.xml", edges),
            ("ext.con.xml", cons),
        ]
    }
}

/// Merge-frame placement of the lanes: lanes along the straight mainline by projection, the
/// lanes leading into them by their lengths along the connections.
fn place_lanes(
    net: &Network,
    mainline: &dyn ReferencePath,
    merge_lane: &str,
    accel_lane: &str,
    tol: f64,
) -> BTreeMap<String, LaneInfo> {
    let mut out: BTreeMap<String, LaneInfo> = BTreeMap::new();
    let (merge_s0, _) = match net
        .lanes
        .get(merge_lane)
        .and_then(|l| lane_deviation(l, mainline))
    {
        Some((_, s0, _)) => (s0, ()),
        None => return out,
    };
    let width = net.lanes.get(merge_lane).map_or(3.2, |l| l.width_m);
    for l in net.lanes.values() {
        let Some((dev, s0, aligned)) = lane_deviation(l, mainline) else {
            continue;
        };
        if !aligned || s0 < merge_s0 - 2.0 {
            continue;
        }
        let n = l
            .shape
            .first()
            .and_then(|p| mainline.project(p[0], p[1], None))
            .map_or(f64::NAN, |q| q.offset);
        let kind = if dev <= tol {
            LaneKind::Merge
        } else if (n + width).abs() <= tol {
            LaneKind::Ramp
        } else {
            LaneKind::Other
        };
        out.insert(
            l.id.clone(),
            LaneInfo {
                start_station_m: s0,
                kind,
            },
        );
    }
    // upstream: back along the connections, lane by lane
    let mut changed = true;
    while changed {
        changed = false;
        for c in &net.connections {
            let Some(to) = out.get(&c.to_lane).copied() else {
                continue;
            };
            if out.contains_key(&c.from_lane) {
                continue;
            }
            let kind = if c.to_lane == merge_lane
                || (to.kind == LaneKind::Merge && to.start_station_m < merge_s0 + 1.0)
            {
                LaneKind::Merge
            } else if c.to_lane == accel_lane
                || (to.kind == LaneKind::Ramp && to.start_station_m < merge_s0 + 1.0)
            {
                LaneKind::Ramp
            } else {
                LaneKind::Other
            };
            let mut s = to.start_station_m;
            if let Some(via) = &c.via
                && let Some(v) = net.lanes.get(via)
            {
                s -= v.length_m;
                out.entry(via.clone()).or_insert(LaneInfo {
                    start_station_m: s,
                    kind,
                });
            }
            if let Some(f) = net.lanes.get(&c.from_lane) {
                out.insert(
                    c.from_lane.clone(),
                    LaneInfo {
                        start_station_m: s - f.length_m,
                        kind,
                    },
                );
                changed = true;
            }
        }
    }
    out
}
