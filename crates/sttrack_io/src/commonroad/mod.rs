//! CommonRoad scenarios (`<commonRoad commonRoadVersion="2018b" | "2020a">`): lanelets as roads,
//! obstacle trajectories as trajectories.
//!
//! - **Obstacles**: 2018b `<obstacle id><role>dynamic|static</role>` and 2020a
//!   `<dynamicObstacle id>` / `<staticObstacle id>` (also `environmentObstacle`,
//!   `phantomObstacle`). A dynamic obstacle's `<initialState>` (when present) and its
//!   `<trajectory><state>` records become one [`Trajectory`](sttrack::Trajectory): time `time_step × timeStepSize`
//!   (exact integer nanoseconds; the epoch is the first state's time, so `t = 0` there),
//!   position `<point><x><y>`, heading `<orientation>` (rad counter-clockwise from east, the
//!   ENU convention already), speed `<velocity>` (m/s along the heading), `<acceleration>`
//!   (m/s²) when given. Without orientation or velocity both are derived from the positions.
//! - **Uncertain states** — an `<intervalStart>/<intervalEnd>` instead of `<exact>`, or a
//!   position given as a shape (`<rectangle>`, `<circle>`, `<polygon>`, `<lanelet ref>`), as in
//!   DEU_A9 — are *not* turned into a trajectory: the obstacle is listed, and asking for its
//!   trajectory is an error naming the element (documented choice: sttrack needs one exact
//!   pose per instant to judge against; picking an interval's middle would invent data).
//! - **Lanelets**: top-level `<lanelet id>` with `<leftBound>` / `<rightBound>` polylines,
//!   `<predecessor ref>`, `<successor ref>`, `<adjacentLeft|adjacentRight ref drivingDir>` and
//!   (2020a) `<laneletType>`. The centre line is the mean of the two bounds point by point
//!   (bounds with different point counts are first resampled at the union of both bounds'
//!   normalised arc-length positions); see [`lanelet`] for routes and the fitted alignment.
//!
//! Coordinates are local metres (x east, y north) as in the file; a 2020a `<location>`
//! latitude/longitude is kept as a hint only ([`CommonRoad::location`]).

pub mod lanelet;
mod obstacle;

pub use lanelet::{LaneletRoute, RouteLink};
pub use obstacle::{Obstacle, ObstacleState, StateError};

use crate::road::RoadError;
use crate::road::xml::Ctx;
use roxmltree::Node;

/// A parsed CommonRoad scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct CommonRoad {
    /// File name as shown in messages.
    pub file: String,
    /// `commonRoadVersion` (`2018b`, `2020a`, …).
    pub version: String,
    /// `benchmarkID` (2018b, 2020a) or empty.
    pub benchmark_id: String,
    /// `timeStepSize`, exact nanoseconds.
    pub time_step_ns: i64,
    /// 2020a `<location>` `gpsLatitude, gpsLongitude` in degrees (a hint, not a georeference).
    pub location: Option<(f64, f64)>,
    /// Lanelets in file order.
    pub lanelets: Vec<Lanelet>,
    /// Obstacles in file order.
    pub obstacles: Vec<Obstacle>,
}

/// One lanelet: its bounds and links.
#[derive(Debug, Clone, PartialEq)]
pub struct Lanelet {
    /// `id`.
    pub id: String,
    /// Left bound points, ENU m, in driving direction.
    pub left: Vec<(f64, f64)>,
    /// Right bound points, ENU m.
    pub right: Vec<(f64, f64)>,
    /// `<predecessor ref>` ids.
    pub predecessors: Vec<String>,
    /// `<successor ref>` ids.
    pub successors: Vec<String>,
    /// `<adjacentLeft ref drivingDir>`: (id, same direction).
    pub adjacent_left: Option<(String, bool)>,
    /// `<adjacentRight ref drivingDir>`: (id, same direction).
    pub adjacent_right: Option<(String, bool)>,
    /// 2020a `<laneletType>` values (`highway`, `urban`, `intersection`, …).
    pub types: Vec<String>,
}

/// Whether `text` is a CommonRoad scenario (its root element is `<commonRoad>`). Cheap: looks
/// only at the first element tag.
pub fn is_commonroad(text: &str) -> bool {
    crate::road::xml::root_is(text, "commonRoad")
}

/// The element children of `n` named `name`.
pub(crate) fn children<'a, 'i>(
    n: Node<'a, 'i>,
    name: &'static str,
) -> impl Iterator<Item = Node<'a, 'i>> + use<'a, 'i> {
    n.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name)
}

/// The first element child of `n` named `name`.
pub(crate) fn child<'a, 'i>(n: Node<'a, 'i>, name: &'static str) -> Option<Node<'a, 'i>> {
    children(n, name).next()
}

impl Ctx<'_> {
    /// The finite number in the text of element `n`.
    pub(crate) fn text_num(&self, n: Node, path: &str) -> Result<f64, RoadError> {
        let t = n.text().unwrap_or("").trim();
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(path, format!("expected a number, got {t:?}")))
    }

    /// The number in child `name` of `n`.
    pub(crate) fn child_num(
        &self,
        n: Node,
        path: &str,
        name: &'static str,
    ) -> Result<f64, RoadError> {
        let c =
            child(n, name).ok_or_else(|| self.err(path, format!("missing element <{name}>")))?;
        self.text_num(c, &format!("{path}/{name}"))
    }

    /// A `<point><x/><y/></point>`.
    pub(crate) fn xy_point(&self, n: Node, path: &str) -> Result<(f64, f64), RoadError> {
        Ok((self.child_num(n, path, "x")?, self.child_num(n, path, "y")?))
    }
}

impl CommonRoad {
    /// Parses CommonRoad XML text; `file` names it in messages.
    pub fn parse(text: &str, file: &str) -> Result<Self, RoadError> {
        let cx = Ctx { file };
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| cx.err("/", format!("not well-formed XML: {e}")))?;
        let root = doc.root_element();
        if root.tag_name().name() != "commonRoad" {
            return Err(cx.err(
                &format!("/{}", root.tag_name().name()),
                "expected the root element <commonRoad>".into(),
            ));
        }
        let dt = root
            .attribute("timeStepSize")
            .ok_or_else(|| cx.err("/commonRoad", "missing attribute `timeStepSize`".into()))?;
        let time_step_ns = sttrack::Timestamp::parse_secs(dt)
            .ok()
            .map(|t| t.0)
            .filter(|&ns| ns > 0)
            .ok_or_else(|| {
                cx.err(
                    "/commonRoad",
                    format!("attribute `timeStepSize`: expected a positive number of seconds, got {dt:?}"),
                )
            })?;
        let location = child(root, "location").and_then(|l| {
            let num = |name| child(l, name)?.text()?.trim().parse::<f64>().ok();
            Some((num("gpsLatitude")?, num("gpsLongitude")?))
        });
        let mut lanelets = Vec::new();
        let mut obstacles = Vec::new();
        for (k, n) in root.children().filter(Node::is_element).enumerate() {
            match n.tag_name().name() {
                "lanelet" => lanelets.push(cx.lanelet(n, k)?),
                "obstacle"
                | "dynamicObstacle"
                | "staticObstacle"
                | "environmentObstacle"
                | "phantomObstacle" => obstacles.push(cx.obstacle(n)?),
                _ => {}
            }
        }
        Ok(CommonRoad {
            file: file.to_string(),
            version: root
                .attribute("commonRoadVersion")
                .unwrap_or("")
                .to_string(),
            benchmark_id: root.attribute("benchmarkID").unwrap_or("").to_string(),
            time_step_ns,
            location,
            lanelets,
            obstacles,
        })
    }

    /// The time step, s.
    pub fn time_step_s(&self) -> f64 {
        sttrack::Timestamp(self.time_step_ns).as_secs_f64()
    }

    /// An error about a missing lanelet or obstacle.
    pub(crate) fn not_found(&self, message: String) -> RoadError {
        RoadError::NotFound {
            file: self.file.clone(),
            message,
        }
    }
}

impl Ctx<'_> {
    /// One top-level `<lanelet>` (the `k`-th element child of the root).
    fn lanelet(&self, n: Node, k: usize) -> Result<Lanelet, RoadError> {
        let id = n.attribute("id").unwrap_or("").to_string();
        let path = if id.is_empty() {
            format!("/commonRoad/*[{}]", k + 1)
        } else {
            format!("/commonRoad/lanelet[@id='{id}']")
        };
        if id.is_empty() {
            return Err(self.err(&path, "lanelet without attribute `id`".into()));
        }
        let bound = |name: &'static str| -> Result<Vec<(f64, f64)>, RoadError> {
            let b = child(n, name)
                .ok_or_else(|| self.err(&path, format!("missing element <{name}>")))?;
            let pts = children(b, "point")
                .enumerate()
                .map(|(i, p)| self.xy_point(p, &format!("{path}/{name}/point[{}]", i + 1)))
                .collect::<Result<Vec<_>, _>>()?;
            if pts.len() < 2 {
                return Err(self.err(
                    &format!("{path}/{name}"),
                    format!("a bound needs at least 2 points, got {}", pts.len()),
                ));
            }
            Ok(pts)
        };
        let refs = |name: &'static str| -> Vec<String> {
            children(n, name)
                .filter_map(|c| c.attribute("ref").map(str::to_string))
                .collect()
        };
        let adjacent = |name: &'static str| {
            child(n, name).and_then(|c| {
                let same = c.attribute("drivingDir") != Some("opposite");
                Some((c.attribute("ref")?.to_string(), same))
            })
        };
        Ok(Lanelet {
            left: bound("leftBound")?,
            right: bound("rightBound")?,
            predecessors: refs("predecessor"),
            successors: refs("successor"),
            adjacent_left: adjacent("adjacentLeft"),
            adjacent_right: adjacent("adjacentRight"),
            types: children(n, "laneletType")
                .filter_map(|c| c.text().map(|t| t.trim().to_string()))
                .collect(),
            id,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_the_root_element() {
        assert!(is_commonroad(
            "<?xml version=\"1.0\" ?>\n<commonRoad timeStepSize=\"0.1\">"
        ));
        assert!(is_commonroad("<!-- c --><commonRoad>"));
        assert!(!is_commonroad("<LandXML><commonRoad/></LandXML>"));
        assert!(!is_commonroad("<commonRoadX>"));
    }

    #[test]
    fn errors_name_the_element() {
        let e = CommonRoad::parse("<commonRoad/>", "a.xml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.xml: /commonRoad: missing attribute `timeStepSize`"
        );
        let e = CommonRoad::parse(
            "<commonRoad timeStepSize=\"0.1\"><lanelet id=\"3\"><leftBound><point><x>1</x><y>z</y></point></leftBound></lanelet></commonRoad>",
            "a.xml",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.xml: /commonRoad/lanelet[@id='3']/leftBound/point[1]/y: expected a number, got \"z\""
        );
    }
}
