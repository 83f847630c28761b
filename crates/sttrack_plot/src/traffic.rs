//! The time–space figure of a merge area in traffic (a co-simulation): every vehicle's front
//! station against time, mainline and ramp vehicles told apart by colour, connected and
//! human-driven ones by line width, the merge station and each merge marked.

use crate::axes::{Axes, AxesStyle, LEGEND_BORDER, chart, draw_legend};
use crate::draw::{DResult, Figure, GUIDE, LAG, TARGET, err, range, render, stroke, thin};
use crate::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One vehicle's front in the merge area.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficTrack {
    /// Vehicle id.
    pub id: String,
    /// It came from the ramp.
    pub ramp: bool,
    /// It is connected (driven by sttrack) rather than human-driven.
    pub connected: bool,
    /// `(t, s)`: time (s) and station of the front along the merge lane (m), in time order.
    pub samples: Vec<(f64, f64)>,
}

/// A merge: a ramp vehicle's lane change into the mainline lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficMerge {
    /// Time of the lane change, s.
    pub t_s: f64,
    /// Station of the front then, m.
    pub s_m: f64,
    /// Planned by the coordinator.
    pub coordinated: bool,
}

/// Draws the time–space figure of a co-simulation (1400 × 800 px): one line per vehicle
/// (mainline blue, ramp orange; connected 2 px, human-driven 1 px), the merge station dashed,
/// each merge a diamond at the time and station of its lane change (filled when the
/// coordinator planned it, hollow when it did not). The legend names every kind of line and
/// mark the figure holds. Lines are thinned to at most 400 points; a track with fewer than two
/// samples is left out.
///
/// ```
/// use sttrack_plot::{Format, TrafficMerge, TrafficTrack, traffic_time_space};
/// let car = |id: &str, ramp, s0: f64| TrafficTrack {
///     id: id.into(), ramp, connected: true,
///     samples: (0..=100).map(|i| (i as f64 * 0.1, s0 + 2.5 * i as f64)).collect(),
/// };
/// let merges = [TrafficMerge { t_s: 6.0, s_m: 230.0, coordinated: true }];
/// let svg = traffic_time_space(&[car("m1", false, 100.0), car("r1", true, 80.0)], &merges,
///     250.0, "180 s at 1500 + 400 veh/h", Format::Svg).unwrap();
/// assert!(svg.starts_with(b"<svg"));
/// ```
pub fn traffic_time_space(
    tracks: &[TrafficTrack],
    merges: &[TrafficMerge],
    merge_station_m: f64,
    caption: &str,
    format: Format,
) -> Result<Vec<u8>, PlotError> {
    render(
        &TrafficFigure {
            tracks,
            merges,
            merge_station_m,
            caption,
        },
        format,
    )
}

struct TrafficFigure<'a> {
    tracks: &'a [TrafficTrack],
    merges: &'a [TrafficMerge],
    merge_station_m: f64,
    caption: &'a str,
}

/// At most this many points per line.
const MAX_POINTS: usize = 400;

impl Figure for TrafficFigure<'_> {
    const NAME: &'static str = "traffic time–space figure";

    fn size(&self) -> (u32, u32) {
        (1400, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let pts = || self.tracks.iter().flat_map(|t| t.samples.iter());
        let t = range(pts().map(|p| p.0), &[]);
        let s = range(pts().map(|p| p.1), &[self.merge_station_m]);
        let axes = Axes::new(
            self.caption,
            ("time (s)", "station of the front along the merge lane (m)"),
            t,
            s,
            AxesStyle::PANEL.label_areas(40, 70),
        );
        let mut chart = chart(root, &axes)?;
        chart
            .draw_series(DashedLineSeries::new(
                [(t.0, self.merge_station_m), (t.1, self.merge_station_m)],
                8,
                5,
                stroke(GUIDE, 1),
            ))
            .map_err(err)?
            .label("merge station")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], stroke(GUIDE, 1)));
        let mut labelled = [false; 4];
        for tr in self.tracks.iter().filter(|t| t.samples.len() > 1) {
            let colour = if tr.ramp { LAG } else { TARGET };
            let width = if tr.connected { 2 } else { 1 };
            let series = chart
                .draw_series(LineSeries::new(
                    thin(&tr.samples, MAX_POINTS),
                    stroke(colour, width),
                ))
                .map_err(err)?;
            let k = usize::from(tr.ramp) * 2 + usize::from(tr.connected);
            if !labelled[k] {
                labelled[k] = true;
                let name = format!(
                    "{} {}",
                    if tr.ramp { "ramp" } else { "mainline" },
                    if tr.connected { "connected" } else { "human" }
                );
                series.label(name).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], stroke(colour, width))
                });
            }
        }
        let half = ((t.1 - t.0) / 250.0, (s.1 - s.0) / 140.0);
        let at = |coordinated: bool| {
            self.merges
                .iter()
                .filter(move |m| m.coordinated == coordinated)
                .map(move |m| diamond(m.t_s, m.s_m, half.0, half.1))
        };
        // a legend icon: the diamond in pixels around the icon's left end (x, y)
        let icon =
            |(x, y): (i32, i32)| vec![(x + 4, y), (x + 9, y - 5), (x + 14, y), (x + 9, y + 5)];
        if at(true).next().is_some() {
            chart
                .draw_series(at(true).map(|d| Polygon::new(d, BLACK.filled())))
                .map_err(err)?
                .label("merge planned by the coordinator (at its lane change)")
                .legend(move |p| Polygon::new(icon(p), BLACK.filled()));
        }
        if at(false).next().is_some() {
            // hollow: a white diamond with a black outline (plotters fills every polygon)
            chart
                .draw_series(at(false).map(|d| Polygon::new(d, WHITE.filled())))
                .map_err(err)?;
            chart
                .draw_series(at(false).map(|d| PathElement::new(closed(d), stroke(BLACK, 1))))
                .map_err(err)?
                .label("merge not planned by the coordinator (SUMO's lane change)")
                .legend(move |p| PathElement::new(closed(icon(p)), stroke(BLACK, 1)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, LEGEND_BORDER)
    }
}

/// The outline of `points` closed (its first point appended).
fn closed<T: Copy>(mut points: Vec<T>) -> Vec<T> {
    if let Some(&p) = points.first() {
        points.push(p);
    }
    points
}

/// A diamond around `(t, s)` with half-widths `dt`, `ds` in data units.
fn diamond(t: f64, s: f64, dt: f64, ds: f64) -> Vec<(f64, f64)> {
    vec![(t - dt, s), (t, s + ds), (t + dt, s), (t, s - ds)]
}
