//! The merge time–space diagram: station against time for the mainline and ramp vehicles,
//! their error tubes shaded, the merge point marked and violations in red.

use crate::axes::{Axes, AxesStyle, Chart, chart, draw_legend};
use crate::draw::{
    ACTUAL, DResult, FONT, Figure, GUIDE, LAG, TARGET, err, range, render, stroke, thin,
};
use crate::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use sttrack::merging::{MergeAnalysis, PlannedVehicle};

/// Draws the time–space diagram of a merge (1200 × 900 px): all vehicles on top, the ±6 s
/// around the ramp vehicle's merge instant below.
///
/// Each vehicle's planned front `s(t)` is a line (mainline blue, ramp orange) over its shaded
/// error tube `[s − lag − length, s + lead]`; the merge station is a dashed line and the ramp
/// vehicle's merge instant a black diamond. For every unsafe pair both vehicles' lines are red
/// where the gap is below the required one, and a red cross marks the instant of the smallest
/// margin.
///
/// ```
/// use sttrack::merging::*;
/// let spec = VehicleSpec::car(Envelope { max_lead_m: 0.5, max_lag_m: 1.0, max_lateral_m: 0.1 });
/// let m = PlannedVehicle { id: "m1".into(), spec,
///     track: LaneTrack::constant_speed("m1", 0.0, 10.0, 0.5, 250.0, 25.0, 0.0).unwrap() };
/// let r = PlannedVehicle { id: "r".into(), spec,
///     track: LaneTrack::constant_speed("r", 0.0, 10.0, 0.5, 200.0, 25.0, 0.0).unwrap() };
/// let geo = MergeGeometry { merge_station_m: 300.0, road_start_m: 0.0, road_end_m: 600.0 };
/// let rule = SpacingRule::TimeGap { time_gap_s: 1.0, standstill_m: 2.0 };
/// let a = analyze_merge(&r, &[m.clone()], &geo, &rule, 0.1).unwrap();
/// let svg = sttrack_plot::merge_diagram(&r, &[m], &a, sttrack_plot::Format::Svg).unwrap();
/// assert!(svg.starts_with(b"<svg"));
/// ```
pub fn merge_diagram(
    ramp: &PlannedVehicle,
    mainline: &[PlannedVehicle],
    analysis: &MergeAnalysis,
    format: Format,
) -> Result<Vec<u8>, PlotError> {
    render(
        &MergeFigure {
            ramp,
            mainline,
            analysis,
        },
        format,
    )
}

struct MergeFigure<'a> {
    ramp: &'a PlannedVehicle,
    mainline: &'a [PlannedVehicle],
    analysis: &'a MergeAnalysis,
}

/// At most this many points per drawn line (evenly strided; the last point is kept).
const MAX_POINTS: usize = 600;

fn within(v: &PlannedVehicle, t: (f64, f64)) -> Vec<(f64, f64, f64, f64)> {
    let e = v.spec.envelope;
    let pts: Vec<_> = v
        .track
        .samples()
        .iter()
        .filter(|p| p.t >= t.0 && p.t <= t.1)
        .map(|p| {
            (
                p.t,
                p.s,
                p.s + e.max_lead_m,
                p.s - e.max_lag_m - v.spec.length_m,
            )
        })
        .collect();
    thin(&pts, MAX_POINTS)
}

fn tube(pts: &[(f64, f64, f64, f64)]) -> Vec<(f64, f64)> {
    pts.iter()
        .map(|p| (p.0, p.2))
        .chain(pts.iter().rev().map(|p| (p.0, p.3)))
        .collect()
}

impl Figure for MergeFigure<'_> {
    const NAME: &'static str = "merge diagram";

    fn size(&self) -> (u32, u32) {
        (1200, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let a = self.analysis;
        let title = format!(
            "merge of {} at station {:.1} m — {}",
            a.ramp,
            a.merge_station_m,
            if a.safe { "safe" } else { "UNSAFE" }
        );
        let root = root.titled(&title, (FONT, 18)).map_err(err)?;
        let (top, bottom) = root.split_vertically(360);
        let all: Vec<&PlannedVehicle> = std::iter::once(self.ramp).chain(self.mainline).collect();
        let t_all = range(
            all.iter()
                .flat_map(|v| v.track.samples().iter().map(|p| p.t)),
            &[],
        );
        self.panel(&top, &all, t_all, None, "all vehicles")?;
        // zoom: ±6 s around the ramp's merge instant, stations the ramp covers then ± 60 m
        let tz = (a.ramp_merge_time_s - 6.0, a.ramp_merge_time_s + 6.0);
        let ramp_s: Vec<f64> = self
            .ramp
            .track
            .samples()
            .iter()
            .filter(|p| p.t >= tz.0 && p.t <= tz.1)
            .map(|p| p.s)
            .collect();
        let sz = range(ramp_s.iter().copied(), &[a.merge_station_m]);
        let sz = (sz.0 - 60.0, sz.1 + 60.0);
        self.panel(&bottom, &all, tz, Some(sz), "around the merge point")?;
        Ok(())
    }
}

/// A merge-frame point `(t, s_front, s_tube_lo, s_tube_hi)` overlaps the stations `s`.
fn overlaps(p: &(f64, f64, f64, f64), s: (f64, f64)) -> bool {
    p.3 >= s.0 && p.2 <= s.1
}

/// The ramp vehicle (index 0) in the lag colour, mainline vehicles in the target colour.
fn vehicle_colour(i: usize) -> RGBColor {
    if i == 0 { LAG } else { TARGET }
}

impl MergeFigure<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        all: &[&PlannedVehicle],
        t: (f64, f64),
        s_range: Option<(f64, f64)>,
        caption: &str,
    ) -> DResult {
        let a = self.analysis;
        let lines: Vec<Vec<(f64, f64, f64, f64)>> = all.iter().map(|v| within(v, t)).collect();
        let (s0, s1) = s_range.unwrap_or_else(|| {
            range(
                lines.iter().flat_map(|l| l.iter().flat_map(|p| [p.2, p.3])),
                &[a.merge_station_m],
            )
        });
        let style = AxesStyle {
            max_light_lines: None,
            ..AxesStyle::PANEL.caption(14).label_areas(40, 70)
        };
        let axes = Axes::new(
            caption,
            ("time (s)", "station along the merge lane (m)"),
            t,
            (s0, s1),
            style,
        );
        let mut chart = chart(area, &axes)?;
        for (i, l) in lines.iter().enumerate() {
            let l: Vec<_> = l
                .iter()
                .copied()
                .filter(|p| overlaps(p, (s0, s1)))
                .collect();
            if l.len() > 1 {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        tube(&l),
                        vehicle_colour(i).mix(0.3).filled(),
                    )))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(t.0, a.merge_station_m), (t.1, a.merge_station_m)],
                8,
                5,
                stroke(GUIDE, 1),
            ))
            .map_err(err)?
            .label("merge station")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], stroke(GUIDE, 1)));
        draw_fronts(&mut chart, all, &lines, (s0, s1))?;
        self.draw_violations(&mut chart, all, t, (s0, s1))?;
        self.draw_merge_point(&mut chart)
    }

    /// The unsafe pairs' violation windows on both vehicles' fronts and a cross at each
    /// follower's smallest margin.
    fn draw_violations<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
        all: &[&PlannedVehicle],
        t: (f64, f64),
        s: (f64, f64),
    ) -> DResult {
        let mut labelled = false;
        for p in self.analysis.pairs.iter().filter(|p| !p.safe) {
            for w in &p.violations_s {
                for id in [&p.leader, &p.follower] {
                    let Some(v) = all.iter().find(|v| &v.id == id) else {
                        continue;
                    };
                    let pts: Vec<_> = within(v, (w[0].max(t.0), w[1].min(t.1)))
                        .into_iter()
                        .filter(|p| overlaps(p, s))
                        .map(|p| (p.0, p.1))
                        .collect();
                    let series = chart
                        .draw_series(LineSeries::new(pts, stroke(ACTUAL, 3)))
                        .map_err(err)?;
                    if !labelled {
                        series
                            .label("violation (gap below required)")
                            .legend(|(x, y)| {
                                PathElement::new([(x, y), (x + 18, y)], stroke(ACTUAL, 3))
                            });
                        labelled = true;
                    }
                }
            }
            if let Some(f) = all
                .iter()
                .find(|v| v.id == p.follower)
                .and_then(|v| v.track.at(p.min_margin_time_s))
                .filter(|f| f.t >= t.0 && f.t <= t.1 && f.s >= s.0 && f.s <= s.1)
            {
                chart
                    .draw_series(std::iter::once(Cross::new(
                        (p.min_margin_time_s, f.s),
                        7,
                        stroke(ACTUAL, 3),
                    )))
                    .map_err(err)?;
            }
        }
        Ok(())
    }

    /// The ramp vehicle's merge point and the legend.
    fn draw_merge_point<'a, DB: DrawingBackend + 'a>(&self, chart: &mut Chart<'a, DB>) -> DResult {
        let a = self.analysis;
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((a.ramp_merge_time_s, a.merge_station_m))
                    + Polygon::new(vec![(0, -7), (7, 0), (0, 7), (-7, 0)], BLACK.filled()),
            ))
            .map_err(err)?
            .label("merge point")
            .legend(|(x, y)| {
                Polygon::new(
                    vec![(x + 9, y - 6), (x + 15, y), (x + 9, y + 6), (x + 3, y)],
                    BLACK.filled(),
                )
            });
        draw_legend(
            chart,
            SeriesLabelPosition::UpperLeft,
            RGBColor(200, 200, 200),
        )
    }
}

/// Every vehicle's front line, labelled with its id where it first enters the panel; legend
/// entries for the ramp vehicle and the mainline vehicles.
fn draw_fronts<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    all: &[&PlannedVehicle],
    lines: &[Vec<(f64, f64, f64, f64)>],
    s: (f64, f64),
) -> DResult {
    for (i, (v, l)) in all.iter().zip(lines).enumerate() {
        let colour = vehicle_colour(i);
        let l: Vec<_> = l.iter().copied().filter(|p| overlaps(p, s)).collect();
        let series = chart
            .draw_series(LineSeries::new(
                l.iter().map(|p| (p.0, p.1)),
                stroke(colour, 2),
            ))
            .map_err(err)?;
        if i <= 1 {
            let label = if i == 0 {
                format!("ramp {} (front; error tube shaded)", v.id)
            } else {
                "mainline vehicles".to_owned()
            };
            series
                .label(label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], stroke(colour, 2)));
        }
        if let Some(p) = l.iter().find(|p| p.1 >= s.0 && p.1 <= s.1) {
            chart
                .draw_series(std::iter::once(Text::new(
                    v.id.clone(),
                    (p.0, p.1),
                    (FONT, 12).into_font().color(&colour),
                )))
                .map_err(err)?;
        }
    }
    Ok(())
}
