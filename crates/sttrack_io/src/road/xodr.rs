//! OpenDRIVE 1.4–1.8: plan views, lane centre lines and routes through junctions.
//!
//! Lane centre lines are the reference line offset by `laneOffset` plus the widths of the
//! lanes between the centre lane and the chosen lane plus half its own width (lanes with
//! positive ids lie left). With right-hand traffic (the default; `rule="LHT"` on a road swaps
//! it) a lane with a negative id is driven along the reference line and one with a positive id
//! against it, so the latter comes out reversed.
//!
//! Routes follow road-level `successor` / `predecessor` links, lane links and junction
//! `connection` / `laneLink` records; each road is traversed forwards or backwards as its
//! geometry requires. For example the esmini `highway_merge.xodr` on-ramp (road 1, lane −1)
//! through the junction (connecting road 4) into the mainline's merge lane (road 2, lane −3):
//!
//! ```
//! use sttrack::road::ReferencePath;
//! use sttrack_io::road::{parse_road, RoadOptions};
//! # let xodr = include_bytes!("../../tests/fixtures/esmini/highway_merge.xodr");
//! let opts = RoadOptions {
//!     lane: Some(-1),
//!     route: Some(vec!["1".into(), "4".into(), "2".into()]),
//!     ..Default::default()
//! };
//! let ramp = parse_road(xodr, "highway_merge.xodr", &opts).unwrap();
//! assert!((ramp.length() - 230.0).abs() < 1.0);
//! // or found from the start road and lane alone:
//! let auto = RoadOptions { lane: Some(-1), route: Some(vec!["1".into()]), ..Default::default() };
//! let same = parse_road(xodr, "highway_merge.xodr", &auto).unwrap();
//! assert!((same.length() - ramp.length()).abs() < 1e-9);
//! ```

use super::{RoadError, RoadOptions, geometry_err};
use roxmltree::{Document, Node};
use sttrack::road::{
    Alignment, CubicProfile, CubicRecord, Element, Geometry, LateralOffset, PRange, ParamCurve,
    ReferencePath,
};

/// A road-level link.
#[derive(Debug, Clone, PartialEq)]
struct Link {
    junction: bool,
    id: String,
}

/// A lane of one lane section.
#[derive(Debug, Clone, PartialEq)]
struct Lane {
    id: i32,
    kind: String,
    widths: Vec<CubicRecord>,
    predecessor: Option<i32>,
    successor: Option<i32>,
}

#[derive(Debug, Clone, PartialEq)]
struct Section {
    s: f64,
    lanes: Vec<Lane>,
}

#[derive(Debug, Clone, PartialEq)]
struct Road {
    id: String,
    name: String,
    length: f64,
    junction: String,
    lht: bool,
    predecessor: Option<Link>,
    successor: Option<Link>,
    geometry: Vec<Element>,
    lane_offset: Vec<CubicRecord>,
    sections: Vec<Section>,
    path: String,
}

#[derive(Debug, Clone, PartialEq)]
struct Connection {
    incoming: String,
    connecting: String,
    lane_links: Vec<(i32, i32)>,
}

#[derive(Debug, Clone, PartialEq)]
struct Junction {
    id: String,
    connections: Vec<Connection>,
}

/// Summary of one lane (for `sttrack alignment info`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LaneInfo {
    /// Start of the lane section, m along the road.
    pub section_s: f64,
    /// Lane id (positive left, negative right).
    pub id: i32,
    /// Lane type (`driving`, `shoulder`, …).
    pub kind: String,
    /// Width at the section start, m.
    pub width_start: f64,
}

/// Summary of one road (for `sttrack alignment info`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RoadInfo {
    /// Road id.
    pub id: String,
    /// Road name.
    pub name: String,
    /// Declared length, m.
    pub length: f64,
    /// Junction id (`-1` outside junctions).
    pub junction: String,
    /// Number of planView geometry records.
    pub geometry_records: usize,
    /// Predecessor (`road 3` / `junction 1`), if any.
    pub predecessor: Option<String>,
    /// Successor, if any.
    pub successor: Option<String>,
    /// Lanes of every section (centre lane excluded).
    pub lanes: Vec<LaneInfo>,
}

/// One step of a route: a road, the lane on it (None = reference line) and the direction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RouteStep {
    /// Road id.
    pub road: String,
    /// Lane id on entry (lane ids can change between lane sections).
    pub lane: Option<i32>,
    /// Whether the road is traversed against its reference line.
    pub reversed: bool,
}

/// A parsed OpenDRIVE file.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenDrive {
    file: String,
    roads: Vec<Road>,
    junctions: Vec<Junction>,
}

use super::xml::Ctx;

impl Ctx<'_> {
    fn int(&self, n: Node, path: &str, attr: &str) -> Result<i32, RoadError> {
        let v = n
            .attribute(attr)
            .ok_or_else(|| self.err(path, format!("missing attribute `{attr}`")))?;
        v.trim().parse::<i32>().map_err(|_| {
            self.err(
                path,
                format!("attribute `{attr}`: expected an integer, got {v:?}"),
            )
        })
    }
    fn cubic(&self, n: Node, path: &str, s0: f64, s_attr: &str) -> Result<CubicRecord, RoadError> {
        Ok(CubicRecord {
            s: s0 + self.num(n, path, s_attr)?,
            a: self.num(n, path, "a")?,
            b: self.num(n, path, "b")?,
            c: self.num(n, path, "c")?,
            d: self.num(n, path, "d")?,
        })
    }
}

fn children<'a, 'i>(n: Node<'a, 'i>, tag: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &'static str) -> Option<Node<'a, 'i>> {
    children(n, tag).next()
}

fn parse_link(n: Option<Node>) -> Option<Link> {
    let n = n?;
    let id = n.attribute("elementId")?.to_string();
    Some(Link {
        junction: n.attribute("elementType") == Some("junction"),
        id,
    })
}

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
    /// Parses an OpenDRIVE document; `file` names it in error messages.
    pub fn parse(text: &str, file: &str) -> Result<OpenDrive, RoadError> {
        let cx = Ctx { file };
        let doc =
            Document::parse(text).map_err(|e| cx.err("/", format!("not well-formed XML: {e}")))?;
        let root = doc.root_element();
        if root.tag_name().name() != "OpenDRIVE" {
            return Err(cx.err(
                &format!("/{}", root.tag_name().name()),
                "expected the root element <OpenDRIVE>".into(),
            ));
        }
        let mut roads = Vec::new();
        for (ri, rn) in children(root, "road").enumerate() {
            let id = rn.attribute("id").unwrap_or("").to_string();
            let path = if id.is_empty() {
                format!("/OpenDRIVE/road[{}]", ri + 1)
            } else {
                format!("/OpenDRIVE/road[@id='{id}']")
            };
            if id.is_empty() {
                return Err(cx.err(&path, "missing attribute `id`".into()));
            }
            let length = cx.num(rn, &path, "length")?;
            let link = child(rn, "link");
            let predecessor = parse_link(link.and_then(|l| child(l, "predecessor")));
            let successor = parse_link(link.and_then(|l| child(l, "successor")));
            let pv_path = format!("{path}/planView");
            let pv = child(rn, "planView")
                .ok_or_else(|| cx.err(&pv_path, "missing <planView>".into()))?;
            let mut geometry = Vec::new();
            for (gi, g) in children(pv, "geometry").enumerate() {
                let gp = format!("{pv_path}/geometry[{}]", gi + 1);
                let x = cx.num(g, &gp, "x")?;
                let y = cx.num(g, &gp, "y")?;
                let heading = cx.num(g, &gp, "hdg")?;
                let len = cx.num(g, &gp, "length")?;
                cx.num(g, &gp, "s")?;
                if len < 0.0 {
                    return Err(cx.err(&gp, format!("negative length {len}")));
                }
                let shape = g.children().find(|c| c.is_element()).ok_or_else(|| {
                    cx.err(
                        &gp,
                        "expected one of <line>, <arc>, <spiral>, <poly3>, <paramPoly3>".into(),
                    )
                })?;
                let sp = format!("{gp}/{}", shape.tag_name().name());
                let geometry_kind = match shape.tag_name().name() {
                    "line" => Geometry::Line,
                    "arc" => Geometry::Arc {
                        curvature: cx.num(shape, &sp, "curvature")?,
                    },
                    "spiral" => Geometry::Clothoid {
                        curvature_start: cx.num(shape, &sp, "curvStart")?,
                        curvature_end: cx.num(shape, &sp, "curvEnd")?,
                    },
                    "poly3" => Geometry::Poly3(ParamCurve::poly3(
                        cx.num(shape, &sp, "a")?,
                        cx.num(shape, &sp, "b")?,
                        cx.num(shape, &sp, "c")?,
                        cx.num(shape, &sp, "d")?,
                        len,
                    )),
                    "paramPoly3" => {
                        let pr = match shape.attribute("pRange") {
                            None | Some("normalized") => PRange::Normalized,
                            Some("arcLength") => PRange::ArcLength,
                            Some(o) => {
                                return Err(cx.err(
                                    &sp,
                                    format!(
                                        "pRange must be `arcLength` or `normalized`, got {o:?}"
                                    ),
                                ));
                            }
                        };
                        let mut u = [0.0; 4];
                        let mut v = [0.0; 4];
                        for (k, n) in ["a", "b", "c", "d"].iter().enumerate() {
                            u[k] = cx.num(shape, &sp, &format!("{n}U"))?;
                            v[k] = cx.num(shape, &sp, &format!("{n}V"))?;
                        }
                        Geometry::ParamPoly3(ParamCurve::param_poly3(u, v, len, pr))
                    }
                    other => {
                        return Err(cx.err(&sp, format!("unknown geometry <{other}>, expected line, arc, spiral, poly3 or paramPoly3")));
                    }
                };
                if len <= 1e-9 {
                    continue; // zero-length records carry no geometry
                }
                geometry.push(Element {
                    x,
                    y,
                    heading,
                    length: len,
                    geometry: geometry_kind,
                });
            }
            if geometry.is_empty() {
                return Err(cx.err(&pv_path, "no geometry record of positive length".into()));
            }
            let lanes_path = format!("{path}/lanes");
            let mut lane_offset = Vec::new();
            let mut sections = Vec::new();
            if let Some(ln) = child(rn, "lanes") {
                for (oi, o) in children(ln, "laneOffset").enumerate() {
                    lane_offset.push(cx.cubic(
                        o,
                        &format!("{lanes_path}/laneOffset[{}]", oi + 1),
                        0.0,
                        "s",
                    )?);
                }
                for (si, sn) in children(ln, "laneSection").enumerate() {
                    let secp = format!("{lanes_path}/laneSection[{}]", si + 1);
                    let s0 = cx.num(sn, &secp, "s")?;
                    let mut lanes = Vec::new();
                    for side in ["left", "center", "right"] {
                        let Some(sd) = sn
                            .children()
                            .find(|c| c.is_element() && c.tag_name().name() == side)
                        else {
                            continue;
                        };
                        for l in children(sd, "lane") {
                            let lp = format!(
                                "{secp}/{side}/lane[@id='{}']",
                                l.attribute("id").unwrap_or("?")
                            );
                            let id = cx.int(l, &lp, "id")?;
                            let mut widths = Vec::new();
                            for (wi, w) in children(l, "width").enumerate() {
                                widths.push(cx.cubic(
                                    w,
                                    &format!("{lp}/width[{}]", wi + 1),
                                    s0,
                                    "sOffset",
                                )?);
                            }
                            let lk = child(l, "link");
                            let pred = lk.and_then(|k| child(k, "predecessor"));
                            let succ = lk.and_then(|k| child(k, "successor"));
                            let predecessor = match pred {
                                Some(p) => {
                                    Some(cx.int(p, &format!("{lp}/link/predecessor"), "id")?)
                                }
                                None => None,
                            };
                            let successor = match succ {
                                Some(p) => {
                                    Some(cx.int(p, &format!("{lp}/link/successor"), "id")?)
                                }
                                None => None,
                            };
                            lanes.push(Lane {
                                id,
                                kind: l.attribute("type").unwrap_or("none").to_string(),
                                widths,
                                predecessor,
                                successor,
                            });
                        }
                    }
                    sections.push(Section { s: s0, lanes });
                }
            }
            lane_offset.sort_by(|a, b| a.s.total_cmp(&b.s));
            roads.push(Road {
                id,
                name: rn.attribute("name").unwrap_or("").to_string(),
                length,
                junction: rn.attribute("junction").unwrap_or("-1").to_string(),
                lht: rn.attribute("rule") == Some("LHT"),
                predecessor,
                successor,
                geometry,
                lane_offset,
                sections,
                path,
            });
        }
        if roads.is_empty() {
            return Err(cx.err("/OpenDRIVE", "no <road>".into()));
        }
        let mut junctions = Vec::new();
        for (ji, jn) in children(root, "junction").enumerate() {
            let jp = format!("/OpenDRIVE/junction[{}]", ji + 1);
            let id = jn
                .attribute("id")
                .ok_or_else(|| cx.err(&jp, "missing attribute `id`".into()))?
                .to_string();
            let mut connections = Vec::new();
            for (ci, c) in children(jn, "connection").enumerate() {
                let cp = format!("/OpenDRIVE/junction[@id='{id}']/connection[{}]", ci + 1);
                let incoming = c.attribute("incomingRoad").unwrap_or("").to_string();
                let connecting = c
                    .attribute("connectingRoad")
                    .or(c.attribute("linkedRoad"))
                    .ok_or_else(|| cx.err(&cp, "missing attribute `connectingRoad`".into()))?
                    .to_string();
                let mut lane_links = Vec::new();
                for (li, l) in children(c, "laneLink").enumerate() {
                    let lp = format!("{cp}/laneLink[{}]", li + 1);
                    lane_links.push((cx.int(l, &lp, "from")?, cx.int(l, &lp, "to")?));
                }
                connections.push(Connection {
                    incoming,
                    connecting,
                    lane_links,
                });
            }
            junctions.push(Junction { id, connections });
        }
        Ok(OpenDrive {
            file: file.to_string(),
            roads,
            junctions,
        })
    }

    fn not_found(&self, message: String) -> RoadError {
        RoadError::NotFound {
            file: self.file.clone(),
            message,
        }
    }

    fn road(&self, id: &str) -> Result<&Road, RoadError> {
        self.roads.iter().find(|r| r.id == id).ok_or_else(|| {
            let ids: Vec<&str> = self.roads.iter().take(20).map(|r| r.id.as_str()).collect();
            self.not_found(format!(
                "no road with id {id:?} (roads: {})",
                ids.join(", ")
            ))
        })
    }

    /// Ids of all roads, in file order.
    pub fn road_ids(&self) -> Vec<&str> {
        self.roads.iter().map(|r| r.id.as_str()).collect()
    }

    /// Summaries of all roads.
    pub fn roads_info(&self) -> Vec<RoadInfo> {
        let link = |l: &Option<Link>| {
            l.as_ref()
                .map(|l| format!("{} {}", if l.junction { "junction" } else { "road" }, l.id))
        };
        self.roads
            .iter()
            .map(|r| RoadInfo {
                id: r.id.clone(),
                name: r.name.clone(),
                length: r.length,
                junction: r.junction.clone(),
                geometry_records: r.geometry.len(),
                predecessor: link(&r.predecessor),
                successor: link(&r.successor),
                lanes: r
                    .sections
                    .iter()
                    .flat_map(|s| {
                        s.lanes.iter().filter(|l| l.id != 0).map(move |l| LaneInfo {
                            section_s: s.s,
                            id: l.id,
                            kind: l.kind.clone(),
                            width_start: l.widths.first().map_or(0.0, |w| w.a),
                        })
                    })
                    .collect(),
            })
            .collect()
    }

    /// The planView records of road `id` as placed elements (each with its own start pose).
    pub fn geometry_records(&self, id: &str) -> Result<Vec<Element>, RoadError> {
        Ok(self.road(id)?.geometry.clone())
    }

    /// The reference line of road `id` (stations = road `s`, from 0).
    pub fn reference_line(&self, id: &str) -> Result<Alignment, RoadError> {
        let r = self.road(id)?;
        Alignment::from_placed(0.0, r.geometry.clone()).map_err(geometry_err(&self.file))
    }

    /// Lane ids per section of road `r`, given lane `lane` in section `known`; follows lane
    /// links between sections both ways (same id when no link is given).
    fn lane_ids(&self, r: &Road, known: usize, lane: i32) -> Result<Vec<Option<i32>>, RoadError> {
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
    fn lane_piece(
        &self,
        r: &Road,
        lane: i32,
        reversed: bool,
        strict: bool,
    ) -> Result<Alignment, RoadError> {
        let reference =
            Alignment::from_placed(0.0, r.geometry.clone()).map_err(geometry_err(&self.file))?;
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

    /// Lane id at the exit of road `r` (last section if forward, first if reversed).
    fn exit_lane(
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
    fn next_lane(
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

    fn default_reversed(r: &Road, lane: i32) -> bool {
        (lane > 0) != r.lht
    }

    /// Finds the route from road `start` and lane `lane` by following links to the end (or
    /// until a road repeats): at junctions the first connection (in file order) with a lane
    /// link from the current lane is taken.
    pub fn find_route(&self, start: &str, lane: i32) -> Result<Vec<RouteStep>, RoadError> {
        let mut r = self.road(start)?;
        let mut reversed = Self::default_reversed(r, lane);
        let mut lane = lane;
        let mut steps = vec![RouteStep {
            road: r.id.clone(),
            lane: (lane != 0).then_some(lane),
            reversed,
        }];
        for _ in 0..10_000 {
            let (exit_id, exit_link) = self.exit_lane(r, lane, reversed)?;
            let link = if reversed {
                &r.predecessor
            } else {
                &r.successor
            };
            let Some(link) = link else { break };
            let next_id = if link.junction {
                let cand = self
                    .junctions
                    .iter()
                    .filter(|j| j.id == link.id)
                    .flat_map(|j| j.connections.iter())
                    .find(|c| {
                        c.incoming == r.id
                            && (exit_id == 0 || c.lane_links.iter().any(|(f, _)| *f == exit_id))
                    });
                match cand {
                    Some(c) => c.connecting.clone(),
                    None => break,
                }
            } else {
                link.id.clone()
            };
            let next = self.road(&next_id)?;
            if steps.iter().any(|s| s.road == next.id) {
                break;
            }
            let next_lane = self.next_lane(r, exit_id, exit_link, reversed, next)?;
            let end = self.piece_end(r, lane, reversed)?;
            let next_rev = self.choose_direction(next, next_lane, end)?;
            steps.push(RouteStep {
                road: next.id.clone(),
                lane: (next_lane != 0).then_some(next_lane),
                reversed: next_rev,
            });
            r = next;
            lane = next_lane;
            reversed = next_rev;
        }
        Ok(steps)
    }

    fn piece_end(&self, r: &Road, lane: i32, reversed: bool) -> Result<(f64, f64), RoadError> {
        let a = self.lane_piece(r, lane, reversed, true)?;
        let p = a.pose_at(a.end_station());
        Ok((p.x, p.y))
    }

    /// Whether `next` must be reversed so that it starts near `end`.
    fn choose_direction(&self, next: &Road, lane: i32, end: (f64, f64)) -> Result<bool, RoadError> {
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
        let mut parts = Vec::with_capacity(steps.len());
        for st in steps {
            let r = self.road(&st.road)?;
            parts.push(self.lane_piece(r, st.lane.unwrap_or(0), st.reversed, true)?);
        }
        Alignment::concat(&parts, 0.0).map_err(geometry_err(&self.file))
    }

    /// The alignment selected by `opts`: a route (`opts.route`, several ids, or one id to follow
    /// links automatically), a lane centre line (`opts.road` + `opts.lane`), or a reference line
    /// (`opts.road`, default the first road).
    pub fn alignment(&self, opts: &RoadOptions) -> Result<Alignment, RoadError> {
        if let Some(route) = &opts.route {
            let steps = if route.len() == 1 {
                self.find_route(&route[0], opts.lane.unwrap_or(0))?
            } else {
                self.route_steps(route, opts.lane)?
            };
            return self.route_alignment(&steps);
        }
        let id = match &opts.road {
            Some(id) => id.clone(),
            None => self.roads.first().map(|r| r.id.clone()).unwrap_or_default(),
        };
        match opts.lane {
            None => self.reference_line(&id),
            Some(l) => {
                let r = self.road(&id)?;
                let rev = Self::default_reversed(r, l);
                self.lane_piece(r, l, rev, false)
            }
        }
    }
}
