//! Reading a SUMO network (`.net.xml`): offset, lanes, connections.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A lane of a SUMO network, its shape in the scenario's ENU frame.
#[derive(Debug, Clone, PartialEq)]
pub struct NetLane {
    /// Lane id (`<edge>_<index>`; internal lanes start with `:`).
    pub id: String,
    /// Edge id.
    pub edge: String,
    /// Index on the edge (0 = rightmost).
    pub index: u32,
    /// Length, m.
    pub length_m: f64,
    /// Width, m.
    pub width_m: f64,
    /// Shape in ENU (SUMO coordinates minus the network offset), m.
    pub shape: Vec<[f64; 2]>,
    /// Whether the lane lies inside a junction.
    pub internal: bool,
}

/// A connection between two lanes (`via` the internal lane of the junction).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetConnection {
    /// Incoming lane id.
    pub from_lane: String,
    /// Outgoing lane id.
    pub to_lane: String,
    /// Internal lane id, if any.
    pub via: Option<String>,
}

/// A non-internal edge.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetEdge {
    /// Edge id.
    pub id: String,
    /// From node.
    pub from: String,
    /// To node.
    pub to: String,
}

/// The parts of a network the co-simulation uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    /// `netOffset`: SUMO x, y = ENU x, y + offset, m.
    pub offset: [f64; 2],
    /// Lanes by id.
    pub lanes: BTreeMap<String, NetLane>,
    /// Non-internal edges by id.
    pub edges: BTreeMap<String, NetEdge>,
    /// Connections.
    pub connections: Vec<NetConnection>,
    /// Junction (node) positions in ENU by id, m.
    pub junctions: BTreeMap<String, [f64; 2]>,
    /// Ids of the junctions with a traffic light (`type="traffic_light…"`).
    pub signals: std::collections::BTreeSet<String>,
}

/// A network file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct NetError {
    /// File.
    pub path: PathBuf,
    /// What is wrong (element, line).
    pub message: String,
}

fn attr<'a>(n: roxmltree::Node<'a, 'a>, name: &str, path: &Path) -> Result<&'a str, NetError> {
    n.attribute(name).ok_or_else(|| NetError {
        path: path.into(),
        message: format!(
            "line {}: <{}> has no `{name}`",
            n.document().text_pos_at(n.range().start).row,
            n.tag_name().name()
        ),
    })
}

fn num(n: roxmltree::Node<'_, '_>, v: &str, path: &Path) -> Result<f64, NetError> {
    v.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| NetError {
            path: path.into(),
            message: format!(
                "line {}: `{v}` is not a number",
                n.document().text_pos_at(n.range().start).row
            ),
        })
}

fn shape(
    n: roxmltree::Node<'_, '_>,
    text: &str,
    off: [f64; 2],
    path: &Path,
) -> Result<Vec<[f64; 2]>, NetError> {
    text.split_whitespace()
        .map(|p| {
            let mut it = p.split(',');
            let x = num(n, it.next().unwrap_or(""), path)?;
            let y = num(n, it.next().unwrap_or(""), path)?;
            Ok([x - off[0], y - off[1]])
        })
        .collect()
}

/// Parses a network's text (`path` names it in errors).
pub fn parse_network(text: &str, path: &Path) -> Result<Network, NetError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| NetError {
        path: path.into(),
        message: format!("not XML: {e}"),
    })?;
    let root = doc.root_element();
    let loc = root
        .children()
        .find(|n| n.has_tag_name("location"))
        .ok_or_else(|| NetError {
            path: path.into(),
            message: "no <location> (not a SUMO network)".into(),
        })?;
    let o = attr(loc, "netOffset", path)?;
    let mut it = o.split(',');
    let offset = [
        num(loc, it.next().unwrap_or(""), path)?,
        num(loc, it.next().unwrap_or(""), path)?,
    ];
    let mut lanes = BTreeMap::new();
    let mut edges = BTreeMap::new();
    let mut connections = Vec::new();
    for e in root.children().filter(|n| n.has_tag_name("edge")) {
        let eid = attr(e, "id", path)?;
        let internal = e.attribute("function") == Some("internal");
        if !internal {
            edges.insert(
                eid.to_owned(),
                NetEdge {
                    id: eid.into(),
                    from: attr(e, "from", path)?.into(),
                    to: attr(e, "to", path)?.into(),
                },
            );
        }
        for l in e.children().filter(|n| n.has_tag_name("lane")) {
            let id = attr(l, "id", path)?;
            let index = num(l, attr(l, "index", path)?, path)?;
            lanes.insert(
                id.to_owned(),
                NetLane {
                    id: id.into(),
                    edge: eid.into(),
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    index: index.max(0.0) as u32,
                    length_m: num(l, attr(l, "length", path)?, path)?,
                    width_m: match l.attribute("width") {
                        Some(w) => num(l, w, path)?,
                        None => 3.2,
                    },
                    shape: shape(l, attr(l, "shape", path)?, offset, path)?,
                    internal,
                },
            );
        }
    }
    for c in root.children().filter(|n| n.has_tag_name("connection")) {
        let from = attr(c, "from", path)?;
        let to = attr(c, "to", path)?;
        let fl = attr(c, "fromLane", path)?;
        let tl = attr(c, "toLane", path)?;
        connections.push(NetConnection {
            from_lane: format!("{from}_{fl}"),
            to_lane: format!("{to}_{tl}"),
            via: c.attribute("via").map(str::to_owned),
        });
    }
    let mut junctions = BTreeMap::new();
    let mut signals = std::collections::BTreeSet::new();
    for j in root.children().filter(|n| n.has_tag_name("junction")) {
        if j.attribute("type")
            .is_some_and(|t| t.starts_with("traffic_light"))
        {
            signals.insert(attr(j, "id", path)?.to_owned());
        }
        let x = num(j, attr(j, "x", path)?, path)?;
        let y = num(j, attr(j, "y", path)?, path)?;
        junctions.insert(
            attr(j, "id", path)?.to_owned(),
            [x - offset[0], y - offset[1]],
        );
    }
    Ok(Network {
        junctions,
        signals,
        offset,
        lanes,
        edges,
        connections,
    })
}

/// Reads and parses a network file.
pub fn read_network(path: &Path) -> Result<Network, NetError> {
    let text = std::fs::read_to_string(path).map_err(|e| NetError {
        path: path.into(),
        message: e.to_string(),
    })?;
    parse_network(&text, path)
}
