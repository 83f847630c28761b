//! The paper's six-panel run figure (figures 2–5 of the paper).

use crate::axes::{Axes, AxesStyle, LEGEND_BORDER, chart, draw_legend};
use crate::draw::{
    ACTUAL, DResult, FONT, Figure, Guide, Line, TARGET, TimePanel, clampv, equal_aspect, err,
    range, render, stroke,
};
use crate::{Format, PlotError, RunData};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Draws the six-panel figure of one run: (a) path (target and actual, equal scales),
/// (b) target and actual speed, (c) speed-error histogram, (d) heading error, (e) lateral
/// error with zero and ±lateral-threshold lines, (f) lead/lag error with zero and ±threshold
/// lines, lead shaded green and lag orange. Curve stretches ([`RunData::curves`]) are shaded
/// in the time plots; the title names scenario, controller and vehicle. 1400 × 1450 px.
///
/// Degenerate runs (no deviations, one deviation, constant or extreme values) draw with notes
/// instead of failing.
pub fn run_figure(run: &RunData, format: Format) -> Result<Vec<u8>, PlotError> {
    render(&RunFigure { run }, format)
}

struct RunFigure<'a> {
    run: &'a RunData,
}

/// Series of a run prepared for drawing (times relative to the target's start).
pub(crate) struct Series {
    pub t_range: (f64, f64),
    pub target_path: Vec<(f64, f64)>,
    pub actual_path: Vec<(f64, f64)>,
    pub target_speed: Vec<(f64, f64)>,
    pub actual_speed: Vec<(f64, f64)>,
    pub lead_lag: Vec<(f64, f64)>,
    pub lateral: Vec<(f64, f64)>,
    pub speed_error: Vec<(f64, f64)>,
    pub heading_error_deg: Vec<(f64, f64)>,
    pub curves: Vec<(f64, f64)>,
}

impl Series {
    pub(crate) fn of(run: &RunData) -> Self {
        let t0 = run.t0();
        let tgt = run.target.samples();
        let shift = run.actual.epoch().secs_since(run.target.epoch());
        let t_end = run.target.end() - t0;
        let t_range = if t_end > 0.0 {
            (0.0, t_end)
        } else {
            (0.0, 1.0)
        };
        let in_span = |t: f64| t >= t_range.0 && t <= t_range.1;
        let dev = |f: fn(&sttrack::judgement::Deviation) -> f64| -> Vec<(f64, f64)> {
            run.deviations
                .iter()
                .map(|d| (d.t - t0, clampv(f(d))))
                .collect()
        };
        Self {
            t_range,
            target_path: tgt.iter().map(|s| (clampv(s.x), clampv(s.y))).collect(),
            actual_path: run
                .actual
                .samples()
                .iter()
                .map(|s| (clampv(s.x), clampv(s.y)))
                .collect(),
            target_speed: tgt.iter().map(|s| (s.t - t0, clampv(s.v))).collect(),
            actual_speed: run
                .actual
                .samples()
                .iter()
                .map(|s| (s.t + shift - t0, clampv(s.v)))
                .filter(|p| in_span(p.0))
                .collect(),
            lead_lag: dev(|d| d.lead_lag),
            lateral: dev(|d| d.lateral),
            speed_error: dev(|d| d.speed_error),
            heading_error_deg: dev(|d| d.heading_error.to_degrees()),
            curves: run.curves.iter().map(|&(a, b)| (a - t0, b - t0)).collect(),
        }
    }
}

impl Figure for RunFigure<'_> {
    const NAME: &'static str = "the run figure";

    fn size(&self) -> (u32, u32) {
        (1400, 1450)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let run = self.run;
        let s = Series::of(run);
        let root = root.titled(&run.meta.title(), (FONT, 24)).map_err(err)?;
        let panels = root.split_evenly((3, 2));
        let [pa, pb, pc, pd, pe, pf] = panels.as_slice() else {
            return Err("panel layout".to_owned());
        };
        draw_path(pa, &s)?;
        TimePanel {
            caption: "(b) speed".to_owned(),
            y_desc: "speed (m/s)",
            t_range: s.t_range,
            lines: vec![
                Line {
                    label: "target".to_owned(),
                    colour: TARGET,
                    points: &s.target_speed,
                },
                Line {
                    label: "actual".to_owned(),
                    colour: ACTUAL,
                    points: &s.actual_speed,
                },
            ],
            guides: vec![],
            shaded: &s.curves,
            lead_lag_fill: false,
            empty_note: None,
        }
        .draw(pb)?;
        draw_histogram(pc, &s.speed_error)?;
        let (lat, th) = (run.meta.lateral_threshold_m, run.meta.threshold_m);
        let panels = [
            (
                "(d) heading error".to_owned(),
                "heading error (°)",
                ACTUAL,
                &s.heading_error_deg,
                vec![Guide::ZERO],
                false,
                pd,
            ),
            (
                format!("(e) lateral error (left +, right −; ±{lat} m)"),
                "lateral error Δn (m)",
                ACTUAL,
                &s.lateral,
                Guide::zero_and_band(lat),
                false,
                pe,
            ),
            (
                format!("(f) lead/lag error (lead +, lag −; ±{th} m)"),
                "lead/lag error Δp (m)",
                RGBColor(40, 40, 40),
                &s.lead_lag,
                Guide::zero_and_band(th),
                true,
                pf,
            ),
        ];
        // (d)–(f): one error series each; lead (green) / lag (orange) fill on (f)
        for (caption, y_desc, colour, points, guides, lead_lag_fill, area) in panels {
            TimePanel {
                caption,
                y_desc,
                t_range: s.t_range,
                lines: vec![Line {
                    label: String::new(),
                    colour,
                    points,
                }],
                guides,
                shaded: &s.curves,
                lead_lag_fill,
                empty_note: Some("no overlap of target and actual"),
            }
            .draw(area)?;
        }
        Ok(())
    }
}

/// Panel (a): target and actual path with equal scales and start markers.
pub(crate) fn draw_path<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &Series) -> DResult {
    let xr = range(s.target_path.iter().chain(&s.actual_path).map(|p| p.0), &[]);
    let yr = range(s.target_path.iter().chain(&s.actual_path).map(|p| p.1), &[]);
    let (w, h) = area.dim_in_pixel();
    // plot area ≈ panel minus caption, label areas and margins
    let px = (w.saturating_sub(62 + 20), h.saturating_sub(40 + 30 + 20));
    let (xr, yr) = equal_aspect(xr, yr, px);
    let axes = Axes::new(
        "(a) path",
        ("east x (m)", "north y (m)"),
        xr,
        yr,
        AxesStyle::PANEL,
    );
    let mut chart = chart(area, &axes)?;
    chart
        .draw_series(LineSeries::new(
            s.target_path.iter().copied(),
            stroke(TARGET, 3),
        ))
        .map_err(err)?
        .label("target")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], stroke(TARGET, 3)));
    chart
        .draw_series(LineSeries::new(
            s.actual_path.iter().copied(),
            stroke(ACTUAL, 1),
        ))
        .map_err(err)?
        .label("actual")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], stroke(ACTUAL, 2)));
    if let Some(&p) = s.target_path.first() {
        chart
            .draw_series(std::iter::once(Circle::new(p, 5, TARGET.filled())))
            .map_err(err)?
            .label("start")
            .legend(|(x, y)| Circle::new((x + 9, y), 4, TARGET.filled()));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, LEGEND_BORDER)?;
    Ok(())
}

/// Histogram bins `(lower edge, upper edge, count)` of `values`: √n bins (5…40) over their
/// range; one bin around a constant value.
pub(crate) fn histogram(values: &[f64]) -> Vec<(f64, f64, usize)> {
    if values.is_empty() {
        return Vec::new();
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = hi - lo;
    if span <= 1e-9 * lo.abs().max(1.0) {
        let half = (0.05 * lo.abs()).max(0.005);
        return vec![(lo - half, lo + half, values.len())];
    }
    let n = ((values.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
    let width = span / n as f64;
    let mut counts = vec![0usize; n];
    for &v in values {
        let i = (((v - lo) / width).floor() as usize).min(n - 1);
        if let Some(c) = counts.get_mut(i) {
            *c += 1;
        }
    }
    counts
        .into_iter()
        .enumerate()
        .map(|(i, c)| (lo + i as f64 * width, lo + (i + 1) as f64 * width, c))
        .collect()
}

/// Panel (c): histogram of the speed error with mean and zero lines.
fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    speed_error: &[(f64, f64)],
) -> DResult {
    let values: Vec<f64> = speed_error.iter().map(|p| p.1).collect();
    let bins = histogram(&values);
    let xr = range(bins.iter().flat_map(|b| [b.0, b.1]), &[0.0]);
    let top = bins.iter().map(|b| b.2).max().unwrap_or(0).max(1) as f64;
    let axes = Axes::new(
        "(c) speed error distribution",
        ("speed error v′ − v (m/s)", "samples"),
        xr,
        (0.0, top * 1.08),
        AxesStyle::PANEL,
    );
    let mut chart = chart(area, &axes)?;
    chart
        .draw_series(
            bins.iter().map(|&(a, b, c)| {
                Rectangle::new([(a, 0.0), (b, c as f64)], TARGET.mix(0.7).filled())
            }),
        )
        .map_err(err)?;
    chart
        .draw_series(
            bins.iter()
                .map(|&(a, b, c)| Rectangle::new([(a, 0.0), (b, c as f64)], stroke(WHITE, 1))),
        )
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 0.0), (0.0, top * 1.08)],
            stroke(BLACK, 1),
        ))
        .map_err(err)?;
    if !values.is_empty() {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        chart
            .draw_series(DashedLineSeries::new(
                [(mean, 0.0), (mean, top * 1.08)],
                8,
                5,
                stroke(ACTUAL, 2),
            ))
            .map_err(err)?
            .label(format!("mean {mean:.3} m/s"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], stroke(ACTUAL, 2)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, LEGEND_BORDER)?;
    } else {
        crate::draw::note(area, "no overlap of target and actual")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_value() {
        let v: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.01).collect();
        let h = histogram(&v);
        assert_eq!(h.len(), 10);
        assert_eq!(h.iter().map(|b| b.2).sum::<usize>(), 100);
        assert!(h.iter().all(|b| b.2 == 10));
        assert_eq!(histogram(&[3.0; 7]), vec![(2.85, 3.15, 7)]);
        assert!(histogram(&[]).is_empty());
    }
}
