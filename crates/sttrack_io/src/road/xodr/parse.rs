//! Reading an OpenDRIVE document into [`OpenDrive`]: roads (links, plan view, lane sections,
//! lane offsets) and junctions (connections and lane links). Every error names the element
//! by its XPath-like path.

use super::{Connection, Junction, Lane, Link, OpenDrive, Road, Section};
use crate::road::RoadError;
use crate::road::xml::Ctx;
use roxmltree::{Document, Node};
use sttrack::road::{CubicRecord, Element, Geometry, PRange, ParamCurve};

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
    fn opt_int(&self, n: Option<Node>, path: &str) -> Result<Option<i32>, RoadError> {
        n.map(|n| self.int(n, path, "id")).transpose()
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
        at_start: match n.attribute("contactPoint") {
            Some("start") => Some(true),
            Some("end") => Some(false),
            _ => None,
        },
    })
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
        let roads = children(root, "road")
            .enumerate()
            .map(|(ri, rn)| parse_road(&cx, rn, ri))
            .collect::<Result<Vec<_>, _>>()?;
        if roads.is_empty() {
            return Err(cx.err("/OpenDRIVE", "no <road>".into()));
        }
        let junctions = children(root, "junction")
            .enumerate()
            .map(|(ji, jn)| parse_junction(&cx, jn, ji))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(OpenDrive {
            file: file.to_string(),
            roads,
            junctions,
        })
    }
}

/// One `<road>` (the `ri`-th, from 0).
fn parse_road(cx: &Ctx, rn: Node, ri: usize) -> Result<Road, RoadError> {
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
    let pv_path = format!("{path}/planView");
    let pv = child(rn, "planView").ok_or_else(|| cx.err(&pv_path, "missing <planView>".into()))?;
    let geometry = parse_plan_view(cx, pv, &pv_path)?;
    let (mut lane_offset, sections) = match child(rn, "lanes") {
        Some(ln) => parse_lanes(cx, ln, &format!("{path}/lanes"))?,
        None => (Vec::new(), Vec::new()),
    };
    lane_offset.sort_by(|a, b| a.s.total_cmp(&b.s));
    let mut elevation = Vec::new();
    if let Some(ep) = child(rn, "elevationProfile") {
        for (ei, e) in children(ep, "elevation").enumerate() {
            let p = format!("{path}/elevationProfile/elevation[{}]", ei + 1);
            elevation.push(cx.cubic(e, &p, 0.0, "s")?);
        }
    }
    elevation.sort_by(|a, b| a.s.total_cmp(&b.s));
    let mut types = Vec::new();
    for (ti, t) in children(rn, "type").enumerate() {
        let tp = format!("{path}/type[{}]", ti + 1);
        let s = if t.attribute("s").is_some() {
            cx.num(t, &tp, "s")?
        } else {
            0.0
        };
        types.push((s, t.attribute("type").unwrap_or("unknown").to_string()));
    }
    types.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Road {
        id,
        name: rn.attribute("name").unwrap_or("").to_string(),
        length,
        junction: rn.attribute("junction").unwrap_or("-1").to_string(),
        lht: rn.attribute("rule") == Some("LHT"),
        types,
        predecessor: parse_link(link.and_then(|l| child(l, "predecessor"))),
        successor: parse_link(link.and_then(|l| child(l, "successor"))),
        geometry,
        lane_offset,
        elevation,
        sections,
        path,
    })
}

/// The `<geometry>` records of a `<planView>` with positive length, as placed elements.
fn parse_plan_view(cx: &Ctx, pv: Node, pv_path: &str) -> Result<Vec<Element>, RoadError> {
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
        let kind = parse_shape(cx, shape, &gp, len)?;
        if len <= 1e-9 {
            continue; // zero-length records carry no geometry
        }
        geometry.push(Element {
            x,
            y,
            heading,
            length: len,
            geometry: kind,
        });
    }
    if geometry.is_empty() {
        return Err(cx.err(pv_path, "no geometry record of positive length".into()));
    }
    Ok(geometry)
}

/// The shape element of one geometry record (`len` m long) at path `gp`.
fn parse_shape(cx: &Ctx, shape: Node, gp: &str, len: f64) -> Result<Geometry, RoadError> {
    let sp = format!("{gp}/{}", shape.tag_name().name());
    Ok(match shape.tag_name().name() {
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
                        format!("pRange must be `arcLength` or `normalized`, got {o:?}"),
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
            return Err(cx.err(
                &sp,
                format!(
                    "unknown geometry <{other}>, expected line, arc, spiral, poly3 or paramPoly3"
                ),
            ));
        }
    })
}

/// The `<laneOffset>` records and `<laneSection>`s of a road's `<lanes>`.
fn parse_lanes(
    cx: &Ctx,
    ln: Node,
    lanes_path: &str,
) -> Result<(Vec<CubicRecord>, Vec<Section>), RoadError> {
    let mut lane_offset = Vec::new();
    for (oi, o) in children(ln, "laneOffset").enumerate() {
        let op = format!("{lanes_path}/laneOffset[{}]", oi + 1);
        lane_offset.push(cx.cubic(o, &op, 0.0, "s")?);
    }
    let mut sections = Vec::new();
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
                lanes.push(parse_lane(cx, l, &lp, s0)?);
            }
        }
        sections.push(Section { s: s0, lanes });
    }
    Ok((lane_offset, sections))
}

/// One `<lane>` of a section starting at road station `s0`.
fn parse_lane(cx: &Ctx, l: Node, lp: &str, s0: f64) -> Result<Lane, RoadError> {
    let id = cx.int(l, lp, "id")?;
    let mut widths = Vec::new();
    for (wi, w) in children(l, "width").enumerate() {
        widths.push(cx.cubic(w, &format!("{lp}/width[{}]", wi + 1), s0, "sOffset")?);
    }
    let lk = child(l, "link");
    let pred = lk.and_then(|k| child(k, "predecessor"));
    let succ = lk.and_then(|k| child(k, "successor"));
    Ok(Lane {
        id,
        kind: l.attribute("type").unwrap_or("none").to_string(),
        widths,
        predecessor: cx.opt_int(pred, &format!("{lp}/link/predecessor"))?,
        successor: cx.opt_int(succ, &format!("{lp}/link/successor"))?,
    })
}

/// One `<junction>` (the `ji`-th, from 0) with its connections and lane links.
fn parse_junction(cx: &Ctx, jn: Node, ji: usize) -> Result<Junction, RoadError> {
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
    Ok(Junction { id, connections })
}
