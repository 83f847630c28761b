//! The co-simulation network: the scenario's OpenDRIVE file converted by `netconvert`
//! (cached by content hash), extended along the scenario's mainline so that the merge station
//! and the lanes after it exist, its lanes matched to the scenario's mainline and ramp lanes.
//!
//! Frames: SUMO x, y = ENU x, y + `netOffset` (read from the network); every shape here is in
//! ENU. The merge frame is the scenario's: station along the mainline lane (`s`, the front of
//! a vehicle), lateral offset from its centre line (`n`, left positive).

use crate::locate::SumoTools;
use crate::net::{NetEdge, NetError, NetLane, Network, read_network};
use std::collections::BTreeMap;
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
    #[error("netconvert failed on {input}: {message}")]
    Netconvert {
        /// Input file.
        input: PathBuf,
        /// Its last line of output.
        message: String,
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
    /// The network has a shape the co-simulation does not handle.
    #[error("{xodr}: {message}")]
    Unsupported {
        /// The OpenDRIVE file.
        xodr: PathBuf,
        /// What.
        message: String,
    },
}

/// FNV-1a, 64 bit: the cache key of a conversion.
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> NetworkError + '_ {
    move |e| NetworkError::Io {
        path: path.into(),
        message: e.to_string(),
    }
}

/// Runs netconvert on `xodr` plus optional plain-XML `extra` files (name, text), cached in
/// `cache` under the hash of all inputs; returns the network file.
fn convert(
    tools: &SumoTools,
    xodr: &Path,
    extra: &[(&str, String)],
    cache: &Path,
) -> Result<PathBuf, NetworkError> {
    let bytes = std::fs::read(xodr).map_err(io_err(xodr))?;
    let mut parts: Vec<&[u8]> = vec![b"sttrack-net/1", &bytes];
    for (n, t) in extra {
        parts.push(n.as_bytes());
        parts.push(t.as_bytes());
    }
    let key = format!("{:016x}", fnv1a(&parts));
    let out = cache.join(format!("{key}.net.xml"));
    if out.is_file() {
        return Ok(out);
    }
    std::fs::create_dir_all(cache).map_err(io_err(cache))?;
    let work = cache.join(format!("{key}.tmp{}", std::process::id()));
    std::fs::create_dir_all(&work).map_err(io_err(&work))?;
    let mut cmd = std::process::Command::new(&tools.netconvert);
    cmd.env("SUMO_HOME", &tools.home)
        .arg("--opendrive-files")
        .arg(xodr);
    for (name, text) in extra {
        let f = work.join(name);
        std::fs::write(&f, text).map_err(io_err(&f))?;
        let opt = match *name {
            n if n.ends_with(".nod.xml") => "--node-files",
            n if n.ends_with(".edg.xml") => "--edge-files",
            _ => "--connection-files",
        };
        cmd.arg(opt).arg(&f);
    }
    let tmp = work.join("net.xml");
    let res = cmd
        .arg("-o")
        .arg(&tmp)
        .output()
        .map_err(io_err(&tools.netconvert))?;
    if !res.status.success() {
        let text = String::from_utf8_lossy(&res.stderr);
        let _ = std::fs::remove_dir_all(&work);
        return Err(NetworkError::Netconvert {
            input: xodr.into(),
            message: text
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("no output")
                .to_owned(),
        });
    }
    std::fs::rename(&tmp, &out).map_err(io_err(&out))?;
    let _ = std::fs::remove_dir_all(&work);
    Ok(out)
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
    let base_file = convert(tools, xodr, &[], &settings.cache_dir)?;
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
    let net_file = convert(tools, xodr, &ext.files(settings), &settings.cache_dir)?;
    let net = read_network(&net_file)?;
    matches.extend(ramp_matches);
    let lanes = place_lanes(&net, mainline, &merge.id, &accel.id, tol);
    let ramp_offset_m = net
        .lanes
        .get(&accel.id)
        .and_then(|l| l.shape.first())
        .and_then(|p| mainline.project(p[0], p[1], None))
        .map_or(-ext.width, |q| q.offset);
    for id in [&merge.id, &accel.id] {
        if !net.lanes.contains_key(id) {
            return Err(unsupported(format!(
                "lane {id} disappeared from the extended network"
            )));
        }
    }
    Ok(CosimNetwork {
        net_file,
        net,
        merge_lane: merge.id.clone(),
        accel_lane: accel.id.clone(),
        ramp_offset_m,
        mainline_route: vec![
            "st_in".into(),
            ext.up_edge.id.clone(),
            ext.merge_edge.id.clone(),
            "st_acc".into(),
            "st_out".into(),
        ],
        ramp_route: vec![
            ext.ramp_edge.clone(),
            ext.merge_edge.id.clone(),
            "st_acc".into(),
            "st_out".into(),
        ],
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
    /// Left border points (SUMO edge shape, ENU) at the merge edge's end, the acceleration
    /// lane's end and the outflow's end; the inflow's start point.
    e0: [f64; 2],
    acc_end: [f64; 2],
    out_end: [f64; 2],
    in_start: [f64; 2],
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
    if acc_end <= end_station + 10.0 {
        return Err(format!(
            "the merge station {} m must lie at least {} m before the end of the mapped road ({end_station:.1} m)",
            settings.merge_station_m,
            10.0 - settings.accel_tail_m
        ));
    }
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
    let ramp_edge = feeder(&accel.id)?.edge;
    let up_start = junction(&up_edge.from)?;
    let dir = match upstream.shape.as_slice() {
        [a, b, ..] => {
            let l = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
            [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
        }
        _ => [1.0, 0.0],
    };
    Ok(Extension {
        n_lanes,
        up_lanes: base.lanes.values().filter(|l| l.edge == up_edge.id).count(),
        width,
        up_width: upstream.width_m,
        merge_s0,
        e0: border(end_station),
        acc_end: border(acc_end),
        out_end: border(acc_end + settings.out_length_m),
        in_start: [
            up_start[0] - settings.in_length_m * dir[0],
            up_start[1] - settings.in_length_m * dir[1],
        ],
        merge_edge,
        up_edge,
        ramp_edge,
    })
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
        let _ = writeln!(
            edges,
            "  <edge id=\"st_in\" from=\"st_in_start\" to=\"{}\" numLanes=\"{}\" width=\"{}\" speed=\"{v_m}\"/>",
            self.up_edge.from, self.up_lanes, self.up_width
        );
        for e in [&self.up_edge.id, &self.merge_edge.id] {
            let _ = writeln!(edges, "  <edge id=\"{e}\" speed=\"{v_m}\"/>");
        }
        let _ = writeln!(
            edges,
            "  <edge id=\"{}\" speed=\"{}\"/>\n</edges>",
            self.ramp_edge, settings.ramp_speed_mps
        );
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
