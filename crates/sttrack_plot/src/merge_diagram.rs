//! The merge time–space diagram: station against time for the mainline and ramp vehicles,
//! their error tubes shaded, the merge point marked and violations in red.

use crate::draw::{ACTUAL, DResult, FONT, Figure, GUIDE, LAG, TARGET, err, range, render, stroke};
use crate::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use sttrack::merging::{MergeAnalysis, PlannedVehicle};

/// Draws the time–space diagram of a merge (1200 × 800 px).
///
/// Each vehicle's planned front `s(t)` is a line (mainline blue, ramp orange) over its shaded
/// error tube `[s − lag − length, s + lead]`; the merge station is a dashed line and the ramp
/// vehicle's merge instant a black diamond. For every unsafe pair both vehicles' lines are red
/// over the pair's lateral-overlap window, and a red cross marks the instant of the smallest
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

fn tube(v: &PlannedVehicle) -> Vec<(f64, f64)> {
    let e = v.spec.envelope;
    let s = v.track.samples();
    let upper = s.iter().map(|p| (p.t, p.s + e.max_lead_m));
    let lower = s
        .iter()
        .rev()
        .map(|p| (p.t, p.s - e.max_lag_m - v.spec.length_m));
    upper.chain(lower).collect()
}

fn line_within(v: &PlannedVehicle, t0: f64, t1: f64) -> Vec<(f64, f64)> {
    v.track
        .samples()
        .iter()
        .filter(|p| p.t >= t0 && p.t <= t1)
        .map(|p| (p.t, p.s))
        .collect()
}

impl Figure for MergeFigure<'_> {
    const NAME: &'static str = "merge diagram";

    fn size(&self) -> (u32, u32) {
        (1200, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let all: Vec<&PlannedVehicle> = std::iter::once(self.ramp).chain(self.mainline).collect();
        let (t0, t1) = range(
            all.iter()
                .flat_map(|v| v.track.samples().iter().map(|p| p.t)),
            &[],
        );
        let (s0, s1) = range(
            all.iter().flat_map(|v| {
                v.track.samples().iter().flat_map(move |p| {
                    [
                        p.s + v.spec.envelope.max_lead_m,
                        p.s - v.spec.envelope.max_lag_m - v.spec.length_m,
                    ]
                })
            }),
            &[self.analysis.merge_station_m],
        );
        let a = self.analysis;
        let caption = format!(
            "merge of {} at station {:.1} m — {}",
            a.ramp,
            a.merge_station_m,
            if a.safe { "safe" } else { "UNSAFE" }
        );
        let mut chart = ChartBuilder::on(root)
            .caption(caption, (FONT, 18))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, s0..s1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("station along the merge lane (m)")
            .x_label_formatter(&crate::draw::tick)
            .y_label_formatter(&crate::draw::tick)
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 13))
            .light_line_style(RGBColor(244, 244, 244))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(err)?;
        for (i, v) in all.iter().enumerate() {
            let colour = if i == 0 { LAG } else { TARGET };
            chart
                .draw_series(std::iter::once(Polygon::new(
                    tube(v),
                    colour.mix(0.22).filled(),
                )))
                .map_err(err)?;
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(t0, a.merge_station_m), (t1, a.merge_station_m)],
                8,
                5,
                stroke(GUIDE, 1),
            ))
            .map_err(err)?
            .label("merge station")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], stroke(GUIDE, 1)));
        for (i, v) in all.iter().enumerate() {
            let colour = if i == 0 { LAG } else { TARGET };
            let series = chart
                .draw_series(LineSeries::new(
                    v.track.samples().iter().map(|p| (p.t, p.s)),
                    stroke(colour, 2),
                ))
                .map_err(err)?;
            if i <= 1 {
                let label = if i == 0 {
                    format!("ramp {} (front, error tube shaded)", v.id)
                } else {
                    "mainline vehicles".to_owned()
                };
                series.label(label).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], stroke(colour, 2))
                });
            }
            if let Some(p) = v.track.samples().first() {
                chart
                    .draw_series(std::iter::once(Text::new(
                        v.id.clone(),
                        (p.t, p.s),
                        (FONT, 12).into_font().color(&colour),
                    )))
                    .map_err(err)?;
            }
        }
        let mut labelled = false;
        for p in a.pairs.iter().filter(|p| !p.safe) {
            for id in [&p.leader, &p.follower] {
                if let Some(v) = all.iter().find(|v| &v.id == id) {
                    let series = chart
                        .draw_series(LineSeries::new(
                            line_within(v, p.window_start_s, p.window_end_s),
                            stroke(ACTUAL, 3),
                        ))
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
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font((FONT, 12))
            .draw()
            .map_err(err)?;
        Ok(())
    }
}
