//! What a route through links says to the user: the roads taken with lanes, directions and
//! lengths, the ways not taken at each branch, why a followed route ends, and the joints whose
//! gap or kink exceeds [`sttrack::road::JOINT_GAP_REPORT_M`] /
//! [`sttrack::road::JOINT_KINK_REPORT_RAD`].

use super::follow::{RouteBranch, RouteOption};
use super::{OpenDrive, RouteStep};
use crate::road::{RoadError, geometry_err};
use sttrack::road::{Alignment, ReferencePath};

/// `road 4 lane -1` (or `road 4` for the reference line).
fn road_lane(road: &str, lane: Option<i32>) -> String {
    match lane {
        Some(l) => format!("road {road} lane {l}"),
        None => format!("road {road}"),
    }
}

fn option(o: &RouteOption) -> String {
    match &o.onward {
        Some(on) => format!("{} (→ road {on})", road_lane(&o.road, o.lane)),
        None => road_lane(&o.road, o.lane),
    }
}

/// `route: road 1 lane -1 (fwd, 100.000 m) → road 4 lane -1 (fwd, 30.000 m); 130.000 m`.
pub fn describe_steps(steps: &[RouteStep], lengths_m: &[f64]) -> String {
    let parts: Vec<String> = steps
        .iter()
        .zip(lengths_m)
        .map(|(s, len)| {
            let dir = if s.reversed { "rev" } else { "fwd" };
            format!("{} ({dir}, {len:.3} m)", road_lane(&s.road, s.lane))
        })
        .collect();
    let total: f64 = lengths_m.iter().sum();
    format!("{}; {total:.3} m", parts.join(" → "))
}

/// `junction 2 after road 1: took …; not taken: …`.
pub fn describe_branch(steps: &[RouteStep], b: &RouteBranch) -> String {
    let from = steps.get(b.step).map_or("?", |s| s.road.as_str());
    let alts: Vec<String> = b.alternatives.iter().map(option).collect();
    format!(
        "junction {} after road {from}: took {}; not taken: {}",
        b.junction,
        option(&b.taken),
        alts.join(", ")
    )
}

impl OpenDrive {
    /// The lane piece (or reference line) of every step, in travel order.
    pub fn route_pieces(&self, steps: &[RouteStep]) -> Result<Vec<Alignment>, RoadError> {
        steps
            .iter()
            .map(|st| {
                let r = self.road(&st.road)?;
                self.lane_piece(r, st.lane.unwrap_or(0), st.reversed, true)
            })
            .collect()
    }

    /// The alignment of route `route` (one id: followed from that road, see
    /// [`Self::follow_route`]; several: the roads in travel order) with lane `lane` on the
    /// first road, and the notes to show: the route taken with lengths, the ways not taken at
    /// branches, why a followed route ends, and the joints worth reporting
    /// (`joint road 3 → road 5: gap 19.7 mm, kink 1.06°`).
    pub fn route_with_notes(
        &self,
        route: &[String],
        lane: Option<i32>,
    ) -> Result<(Alignment, Vec<String>), RoadError> {
        let (steps, branches, end) = match route {
            [one] => {
                let f = self.follow_route(one, lane.unwrap_or(0))?;
                (f.steps, f.branches, Some(f.end))
            }
            _ => (self.route_steps(route, lane)?, Vec::new(), None),
        };
        let parts = self.route_pieces(&steps)?;
        let lengths: Vec<f64> = parts.iter().map(|p| p.length()).collect();
        let mut notes = vec![format!(
            "{}: route: {}",
            self.file,
            describe_steps(&steps, &lengths)
        )];
        notes.extend(
            branches
                .iter()
                .map(|b| format!("  {}", describe_branch(&steps, b))),
        );
        if let Some(e) = end {
            notes.push(format!("  route ends: {e}"));
        }
        for j in Alignment::joints(&parts) {
            if !j.worth_reporting() {
                continue;
            }
            let (Some(a), Some(b)) = (steps.get(j.index), steps.get(j.index + 1)) else {
                continue;
            };
            notes.push(format!(
                "  joint road {} → road {}: gap {:.1} mm, kink {:.2}°",
                a.road,
                b.road,
                j.gap_m * 1e3,
                j.kink_rad.abs().to_degrees()
            ));
        }
        let a = Alignment::concat(&parts, 0.0).map_err(geometry_err(&self.file))?;
        Ok((a, notes))
    }
}
