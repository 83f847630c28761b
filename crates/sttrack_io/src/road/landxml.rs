//! LandXML 1.2 `<Alignment>`: `<CoordGeom>` with `<Line>`, `<Curve>` and `<Spiral>`; points are
//! written "northing easting".

use super::{RoadError, geometry_err};
use roxmltree::{Document, Node};
use sttrack::road::{Alignment, Element, Geometry};

use super::xml::Ctx;

impl Ctx<'_> {
    fn point(&self, n: Node, path: &str, tag: &str) -> Result<Option<(f64, f64)>, RoadError> {
        let Some(c) = n
            .children()
            .find(|c| c.is_element() && c.tag_name().name() == tag)
        else {
            return Ok(None);
        };
        let p = format!("{path}/{tag}");
        let txt = c.text().unwrap_or("");
        let v: Vec<f64> = txt
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| self.err(&p, format!("expected \"northing easting\", got {txt:?}")))?;
        if v.len() < 2 {
            return Err(self.err(&p, format!("expected \"northing easting\", got {txt:?}")));
        }
        Ok(Some((v[1], v[0]))) // ENU (east, north)
    }
    fn need_point(&self, n: Node, path: &str, tag: &str) -> Result<(f64, f64), RoadError> {
        self.point(n, path, tag)?
            .ok_or_else(|| self.err(path, format!("missing <{tag}>")))
    }
    /// Curvature magnitude from a radius attribute (`INF` or absent = 0).
    fn inv_radius(&self, n: Node, path: &str, attr: &str) -> Result<f64, RoadError> {
        match n.attribute(attr).map(str::trim) {
            None => Ok(0.0),
            Some(v) if v.eq_ignore_ascii_case("inf") || v.eq_ignore_ascii_case("infinity") => {
                Ok(0.0)
            }
            Some(_) => {
                let r = self.num(n, path, attr)?;
                if r <= 0.0 {
                    return Err(self.err(
                        path,
                        format!("attribute `{attr}` must be positive, got {r}"),
                    ));
                }
                Ok(if r >= 1e9 { 0.0 } else { 1.0 / r })
            }
        }
    }
    fn rot(&self, n: Node, path: &str) -> Result<f64, RoadError> {
        match n.attribute("rot") {
            Some("cw") => Ok(-1.0),
            Some("ccw") => Ok(1.0),
            Some(o) => Err(self.err(
                path,
                format!("attribute `rot` must be `cw` or `ccw`, got {o:?}"),
            )),
            None => Err(self.err(path, "missing attribute `rot`".into())),
        }
    }
}

/// Parses the alignment named `name` (default: the first) of a LandXML document.
pub(crate) fn parse_landxml(
    text: &str,
    file: &str,
    name: Option<&str>,
) -> Result<Alignment, RoadError> {
    let cx = Ctx { file };
    let doc =
        Document::parse(text).map_err(|e| cx.err("/", format!("not well-formed XML: {e}")))?;
    let al = find_alignment(&cx, &doc, name)?;
    let ap = format!(
        "/LandXML/Alignments/Alignment[@name='{}']",
        al.attribute("name").unwrap_or("")
    );
    let start_station = if al.attribute("staStart").is_some() {
        cx.num(al, &ap, "staStart")?
    } else {
        0.0
    };
    let cg = al
        .children()
        .find(|c| c.is_element() && c.tag_name().name() == "CoordGeom")
        .ok_or_else(|| cx.err(&ap, "missing <CoordGeom>".into()))?;
    let cgp = format!("{ap}/CoordGeom");
    let mut elements: Vec<Element> = Vec::new();
    let mut seen: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
    for g in cg.children().filter(|c| c.is_element()) {
        let tag = g.tag_name().name();
        // XPath numbering: the n-th element of its own kind
        let nth = seen.entry(tag).or_insert(0);
        *nth += 1;
        let gp = format!("{cgp}/{tag}[{nth}]");
        let start = cx.need_point(g, &gp, "Start")?;
        let prev_heading = elements.last().map(|e: &Element| e.end_pose().heading);
        let (length, heading, geometry) = match tag {
            "Line" => {
                let end = cx.need_point(g, &gp, "End")?;
                let l = (end.0 - start.0).hypot(end.1 - start.1);
                (l, (end.1 - start.1).atan2(end.0 - start.0), Geometry::Line)
            }
            "Curve" => curve(&cx, g, &gp, start)?,
            "Spiral" => spiral(&cx, g, &gp, start, prev_heading)?,
            other => {
                return Err(cx.err(
                    &gp,
                    format!("unknown element <{other}>, expected Line, Curve or Spiral"),
                ));
            }
        };
        if length.is_nan() || length <= 0.0 {
            return Err(cx.err(&gp, format!("length must be positive, got {length}")));
        }
        let e = Element {
            x: start.0,
            y: start.1,
            heading,
            length,
            geometry,
        };
        e.check(elements.len())
            .map_err(|cause| cx.err(&gp, cause.to_string()))?;
        elements.push(e);
    }
    Alignment::from_placed(start_station, elements).map_err(geometry_err(file))
}

/// The `<Alignment>` named `name`, or the first one.
fn find_alignment<'a, 'i>(
    cx: &Ctx,
    doc: &'a Document<'i>,
    name: Option<&str>,
) -> Result<Node<'a, 'i>, RoadError> {
    let all: Vec<Node> = doc
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "Alignment")
        .collect();
    match name {
        Some(nm) => all
            .iter()
            .find(|a| a.attribute("name") == Some(nm))
            .copied()
            .ok_or_else(|| {
                let names: Vec<&str> = all.iter().filter_map(|a| a.attribute("name")).collect();
                RoadError::NotFound {
                    file: cx.file.to_string(),
                    message: format!(
                        "no <Alignment name={nm:?}> (alignments: {})",
                        names.join(", ")
                    ),
                }
            }),
        None => all
            .first()
            .copied()
            .ok_or_else(|| cx.err("/LandXML/Alignments", "no <Alignment>".into())),
    }
}

/// Largest accepted difference, m, between a `<Curve>`'s stated `length` and the arc its
/// `<Start>`, `<Center>` and `<End>` give when it has no `radius` (1 mm, or 1e-6 of the length).
const CURVE_LENGTH_TOLERANCE_M: f64 = 1e-3;

/// A `<Curve>` (circular arc) starting at `start` (ENU): length, start heading, geometry. The
/// radius is the `radius` attribute or, without one, the distance from `<Start>` to
/// `<Center>` (then checked against a stated `length`); the length is the `length` attribute or
/// the angle swept to `<End>` times the radius.
fn curve(
    cx: &Ctx,
    g: Node,
    gp: &str,
    start: (f64, f64),
) -> Result<(f64, f64, Geometry), RoadError> {
    let centre = cx.need_point(g, gp, "Center")?;
    let sg = cx.rot(g, gp)?;
    let r = if g.attribute("radius").is_some() {
        cx.num(g, gp, "radius")?
    } else {
        (start.0 - centre.0).hypot(start.1 - centre.1)
    };
    if r.is_nan() || r <= 0.0 {
        return Err(cx.err(gp, format!("radius must be positive, got {r}")));
    }
    let swept = |end: (f64, f64)| {
        let a0 = (start.1 - centre.1).atan2(start.0 - centre.0);
        let a1 = (end.1 - centre.1).atan2(end.0 - centre.0);
        ((a1 - a0) * sg).rem_euclid(std::f64::consts::TAU) * r
    };
    let l = match (g.attribute("length").is_some(), cx.point(g, gp, "End")?) {
        (true, end) => {
            let l = cx.num(g, gp, "length")?;
            // a radius taken from the geometry must agree with the stated length
            if let (false, Some(end)) = (g.attribute("radius").is_some(), end) {
                let arc = swept(end);
                if (arc - l).abs() > CURVE_LENGTH_TOLERANCE_M.max(1e-6 * l) {
                    return Err(cx.err(
                        gp,
                        format!(
                            "no `radius`: the radius from <Start>/<Center> ({r:.4} m) gives an arc of {arc:.4} m to <End>, but `length` is {l}"
                        ),
                    ));
                }
            }
            l
        }
        (false, Some(end)) => swept(end),
        (false, None) => {
            return Err(cx.err(gp, "needs a `length` attribute or an <End>".into()));
        }
    };
    let radial = (start.1 - centre.1).atan2(start.0 - centre.0);
    Ok((
        l,
        radial + sg * std::f64::consts::FRAC_PI_2,
        Geometry::Arc { curvature: sg / r },
    ))
}

/// A `<Spiral>` (clothoid only) starting at `start`: its start direction from `<PI>` or, for a
/// spiral that continues an element, that element's end heading.
fn spiral(
    cx: &Ctx,
    g: Node,
    gp: &str,
    start: (f64, f64),
    prev_heading: Option<f64>,
) -> Result<(f64, f64, Geometry), RoadError> {
    let sg = cx.rot(g, gp)?;
    if let Some(t) = g.attribute("spiType").filter(|t| *t != "clothoid") {
        return Err(cx.err(
            gp,
            format!("spiType {t:?} is not supported, expected clothoid"),
        ));
    }
    let l = cx.num(g, gp, "length")?;
    let k0 = cx.inv_radius(g, gp, "radiusStart")?;
    let k1 = cx.inv_radius(g, gp, "radiusEnd")?;
    let heading = match cx.point(g, gp, "PI")? {
        Some(pi) => (pi.1 - start.1).atan2(pi.0 - start.0),
        None => prev_heading.ok_or_else(|| {
            cx.err(
                gp,
                "a leading <Spiral> needs a <PI> for its start direction".into(),
            )
        })?,
    };
    Ok((
        l,
        heading,
        Geometry::Clothoid {
            curvature_start: sg * k0,
            curvature_end: sg * k1,
        },
    ))
}
