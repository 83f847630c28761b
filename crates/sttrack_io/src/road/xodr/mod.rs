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
//! geometry requires. Where a junction offers several ways on, a followed route takes the one
//! that keeps the lane type, then the road type, then the larger carriageway, then file order
//! (see [`OpenDrive::follow_route`] and the rule in full in `follow.rs`), and reports the others
//! ([`RouteBranch`]); [`OpenDrive::reachable_routes`] lists every route through all branches.
//! [`OpenDrive::route_with_notes`] describes a route for the user, including joints whose gap
//! or kink exceeds 1 mm / 0.1° ([`sttrack::road::Alignment::joints`]). For example the esmini `highway_merge.xodr` on-ramp (road 1, lane −1)
//! through the junction (connecting road 4) into the mainline's merge lane (road 2, lane −3):
//!
//! ```
//! use sttrack::road::ReferencePath;
//! use sttrack_io::road::{parse_road, RoadOptions};
//! # let xodr = include_bytes!("../../../tests/fixtures/esmini/highway_merge.xodr");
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

mod follow;
mod lanes;
mod parse;
mod report;
mod route;

pub use follow::{
    FollowedRoute, MAX_REACHABLE_ROUTES, MAX_ROUTE_ROADS, ReachableRoute, ReachableRoutes,
    RouteBranch, RouteOption,
};
pub use report::{describe_branch, describe_steps};

use super::{RoadError, RoadOptions, geometry_err};
use sttrack::road::{Alignment, CubicProfile, CubicRecord, Element};

/// A road-level link.
#[derive(Debug, Clone, PartialEq)]
struct Link {
    junction: bool,
    id: String,
    /// `contactPoint`: `Some(true)` = the linked road's start, `Some(false)` = its end.
    at_start: Option<bool>,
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
    /// Road types (`motorway`, `town`, …) from `<type s=.. type=..>`, sorted by station.
    types: Vec<(f64, String)>,
    predecessor: Option<Link>,
    successor: Option<Link>,
    geometry: Vec<Element>,
    lane_offset: Vec<CubicRecord>,
    /// `<elevationProfile>` records, sorted by station.
    elevation: Vec<CubicRecord>,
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

impl OpenDrive {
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

    /// The reference line of road `id` (stations = road `s`, from 0), with the road's
    /// `elevationProfile` as its vertical profile when it has one.
    pub fn reference_line(&self, id: &str) -> Result<Alignment, RoadError> {
        self.reference_of(self.road(id)?)
    }

    /// The reference line of `r` with its vertical profile.
    fn reference_of(&self, r: &Road) -> Result<Alignment, RoadError> {
        let a =
            Alignment::from_placed(0.0, r.geometry.clone()).map_err(geometry_err(&self.file))?;
        if r.elevation.is_empty() {
            return Ok(a);
        }
        a.with_elevation(CubicProfile {
            records: r.elevation.clone(),
            factor: 1.0,
        })
        .map_err(geometry_err(&self.file))
    }

    /// The alignment selected by `opts`: a route (`opts.route`, several ids, or one id to follow
    /// links automatically), a lane centre line (`opts.road` + `opts.lane`; the road may be left
    /// out only in a file of one road), or a reference line (`opts.road`, default the first
    /// road).
    pub fn alignment(&self, opts: &RoadOptions) -> Result<Alignment, RoadError> {
        Ok(self.alignment_with_notes(opts)?.0)
    }

    /// [`Self::alignment`] with the notes of a route (see [`Self::route_with_notes`]; none for
    /// a single lane or reference line).
    pub fn alignment_with_notes(
        &self,
        opts: &RoadOptions,
    ) -> Result<(Alignment, Vec<String>), RoadError> {
        if let Some(route) = &opts.route {
            return self.route_with_notes(route, opts.lane);
        }
        let id = match (&opts.road, opts.lane) {
            (Some(id), _) => id.clone(),
            // a lane id means nothing without its road, unless the file has only one
            (None, Some(lane)) if self.roads.len() > 1 => {
                let ids = self.road_ids();
                let shown: Vec<&str> = ids.iter().take(20).copied().collect();
                return Err(self.not_found(format!(
                    "lane {lane} needs a road id (`--road-id`): the file has {} roads ({}{})",
                    ids.len(),
                    shown.join(", "),
                    if ids.len() > 20 { ", ..." } else { "" }
                )));
            }
            (None, _) => self.roads.first().map(|r| r.id.clone()).unwrap_or_default(),
        };
        let a = match opts.lane {
            None => self.reference_line(&id)?,
            Some(l) => {
                let r = self.road(&id)?;
                let rev = Self::default_reversed(r, l);
                self.lane_piece(r, l, rev, false)?
            }
        };
        Ok((a, Vec::new()))
    }
}
