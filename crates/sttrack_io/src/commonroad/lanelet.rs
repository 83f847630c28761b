//! Lanelet centre lines, routes through successors, and their fitted alignments.
//!
//! A lanelet's centre line is the polyline of the mid-points of its left and right bounds. A
//! route joins the centre lines of lanelets each of which is a `<successor>` of the one before
//! (one id alone follows the chain of *unique* successors until a lanelet has none, several,
//! or one already on the route). The joined polyline is densified to points at most
//! [`DENSIFY_M`] apart and fitted by [`sttrack::road::fit_points`] (knots 2 m): one smooth
//! alignment, station 0 at the start of the first lanelet, with continuous heading and
//! curvature across lanelet joints.

use super::{CommonRoad, Lanelet};
use crate::road::RoadError;
use crate::road::csv_path::fit_err;
use sttrack::road::{Alignment, FitOptions, fit_points};

/// Largest spacing of the densified centre polyline before fitting, m.
pub const DENSIFY_M: f64 = 0.5;

/// Longest route fitted, m (longer input is rejected, not ground through).
pub const MAX_ROUTE_M: f64 = 1e6;

/// One joint of a route.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteLink {
    /// The lanelet left.
    pub from: String,
    /// The lanelet entered.
    pub to: String,
    /// Distance between the end of `from`'s centre line and the start of `to`'s, m.
    pub gap_m: f64,
}

/// A route through lanelets.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneletRoute {
    /// Lanelet ids in travel order.
    pub ids: Vec<String>,
    /// Centre-line polyline length of each lanelet, m.
    pub lengths_m: Vec<f64>,
    /// The joints.
    pub links: Vec<RouteLink>,
    /// Why a followed route ended (`None` for a route given in full).
    pub end: Option<String>,
}

impl LaneletRoute {
    /// One line per lanelet and joint, for printing.
    pub fn describe(&self) -> String {
        let mut out = String::new();
        for (i, (id, len)) in self.ids.iter().zip(&self.lengths_m).enumerate() {
            out += &format!("lanelet {id}: {len:.3} m\n");
            if let Some(l) = self.links.get(i) {
                out += &format!("  -> {} (gap {:.4} m)\n", l.to, l.gap_m);
            }
        }
        if let Some(e) = &self.end {
            out += &format!("route ends: {e}\n");
        }
        out
    }
}

fn polyline_length(p: &[(f64, f64)]) -> f64 {
    p.windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum()
}

/// Normalised arc-length position (0..1) of every vertex.
fn fractions(p: &[(f64, f64)]) -> Vec<f64> {
    let total = polyline_length(p);
    let mut acc = 0.0;
    let mut out = vec![0.0];
    for w in p.windows(2) {
        acc += (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        out.push(if total > 0.0 { acc / total } else { 0.0 });
    }
    out
}

/// The point at normalised arc-length position `f` of a polyline.
fn at_fraction(p: &[(f64, f64)], fr: &[f64], f: f64) -> (f64, f64) {
    let i = fr.partition_point(|&x| x <= f).clamp(1, p.len() - 1);
    let (f0, f1) = (fr[i - 1], fr[i]);
    let u = if f1 > f0 { (f - f0) / (f1 - f0) } else { 0.0 };
    let (a, b) = (p[i - 1], p[i]);
    (a.0 + u * (b.0 - a.0), a.1 + u * (b.1 - a.1))
}

/// The centre line of a lanelet: mid-points of the bounds (resampled first when the bounds
/// have different point counts).
pub fn centre_line(l: &Lanelet) -> Vec<(f64, f64)> {
    let mid = |a: (f64, f64), b: (f64, f64)| ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
    if l.left.len() == l.right.len() {
        return l
            .left
            .iter()
            .zip(&l.right)
            .map(|(&a, &b)| mid(a, b))
            .collect();
    }
    let (fl, fr) = (fractions(&l.left), fractions(&l.right));
    let mut all: Vec<f64> = fl.iter().chain(&fr).copied().collect();
    all.sort_by(f64::total_cmp);
    all.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    all.iter()
        .map(|&f| mid(at_fraction(&l.left, &fl, f), at_fraction(&l.right, &fr, f)))
        .collect()
}

/// Inserts points so that consecutive points are at most `step` apart.
fn densify(p: &[(f64, f64)], step: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(p.len());
    for w in p.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        let n = (d / step).ceil().clamp(1.0, 1e6) as usize;
        for k in 0..n {
            let u = k as f64 / n as f64;
            out.push((
                w[0].0 + u * (w[1].0 - w[0].0),
                w[0].1 + u * (w[1].1 - w[0].1),
            ));
        }
    }
    if let Some(&last) = p.last() {
        out.push(last);
    }
    out
}

impl CommonRoad {
    /// The lanelet with id `id`, or an error listing the lanelets.
    pub fn lanelet(&self, id: &str) -> Result<&Lanelet, RoadError> {
        self.lanelets.iter().find(|l| l.id == id).ok_or_else(|| {
            let ids: Vec<&str> = self.lanelets.iter().map(|l| l.id.as_str()).collect();
            self.not_found(format!("no lanelet `{id}` (lanelets: {})", ids.join(", ")))
        })
    }

    /// Extends a one-lanelet route along unique successors; returns why it stopped.
    fn follow(&self, ids: &mut Vec<String>) -> Result<String, RoadError> {
        loop {
            let last = ids.last().cloned().unwrap_or_default();
            let l = self.lanelet(&last)?;
            match l.successors.as_slice() {
                [] => return Ok(format!("lanelet {last} has no successor")),
                [next] if ids.contains(next) => {
                    return Ok(format!("lanelet {last} leads back to {next}"));
                }
                [next] => ids.push(next.clone()),
                many => {
                    return Ok(format!(
                        "lanelet {last} branches to {} (give --route {},ID to choose)",
                        many.join(", "),
                        ids.join(",")
                    ));
                }
            }
        }
    }

    /// Resolves a route: several ids are checked to be successors in turn; one id with
    /// `follow` extends along unique successors (see the module docs).
    pub fn route(&self, ids: &[String], follow: bool) -> Result<LaneletRoute, RoadError> {
        let mut ids = ids.to_vec();
        if ids.is_empty() {
            return Err(self.not_found("an empty lanelet route".into()));
        }
        let end = if follow && ids.len() == 1 {
            Some(self.follow(&mut ids)?)
        } else {
            None
        };
        let mut lengths_m = Vec::with_capacity(ids.len());
        let mut links = Vec::new();
        for (i, id) in ids.iter().enumerate() {
            let l = self.lanelet(id)?;
            let c = centre_line(l);
            lengths_m.push(polyline_length(&c));
            let Some(next) = ids.get(i + 1) else { continue };
            if !l.successors.contains(next) {
                return Err(self.not_found(format!(
                    "lanelet {next} is not a successor of lanelet {id} (successors: {})",
                    if l.successors.is_empty() {
                        "none".into()
                    } else {
                        l.successors.join(", ")
                    }
                )));
            }
            let n = centre_line(self.lanelet(next)?);
            let gap_m = match (c.last(), n.first()) {
                (Some(a), Some(b)) => (a.0 - b.0).hypot(a.1 - b.1),
                _ => 0.0,
            };
            links.push(RouteLink {
                from: id.clone(),
                to: next.clone(),
                gap_m,
            });
        }
        Ok(LaneletRoute {
            ids,
            lengths_m,
            links,
            end,
        })
    }

    /// The joined centre polyline of a resolved route.
    pub fn route_polyline(&self, route: &LaneletRoute) -> Result<Vec<(f64, f64)>, RoadError> {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for id in &route.ids {
            for p in centre_line(self.lanelet(id)?) {
                if pts
                    .last()
                    .is_none_or(|q| (q.0 - p.0).hypot(q.1 - p.1) > 1e-3)
                {
                    pts.push(p);
                }
            }
        }
        Ok(pts)
    }

    /// The fitted alignment of a route (`follow` as in [`CommonRoad::route`]).
    pub fn route_alignment(
        &self,
        ids: &[String],
        follow: bool,
        opts: &FitOptions,
    ) -> Result<(Alignment, LaneletRoute), RoadError> {
        let route = self.route(ids, follow)?;
        let poly = self.route_polyline(&route)?;
        let total = polyline_length(&poly);
        if total.is_nan() || total > MAX_ROUTE_M {
            return Err(self.not_found(format!(
                "route {} is {total:.3e} m long (at most {MAX_ROUTE_M} m)",
                route.ids.join(",")
            )));
        }
        let pts = densify(&poly, DENSIFY_M);
        let a = fit_points(&pts, opts).map_err(fit_err(&self.file))?;
        Ok((a, route))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unequal_bounds_are_resampled() {
        let l = Lanelet {
            id: "1".into(),
            left: vec![(0.0, 2.0), (10.0, 2.0)],
            right: vec![(0.0, 0.0), (5.0, 0.0), (10.0, 0.0)],
            predecessors: vec![],
            successors: vec![],
            adjacent_left: None,
            adjacent_right: None,
            types: vec![],
        };
        assert_eq!(centre_line(&l), vec![(0.0, 1.0), (5.0, 1.0), (10.0, 1.0)]);
        let d = densify(&centre_line(&l), 0.5);
        assert_eq!(d.len(), 21);
        assert_eq!(d[1], (0.5, 1.0));
    }
}
