//! Comparison figures of several runs (for example one scenario driven by several controllers).

use crate::axes::{Axes, AxesStyle, chart};
use crate::draw::{
    DResult, FONT, Figure, Guide, Line, TimePanel, clampv, err, range, render, run_colour, stroke,
};
use crate::run::Series;
use crate::{Format, PlotError, RunData};
use plotters::coord::Shift;
use plotters::prelude::*;
use sttrack::metrics::quantile;

fn scenario_title(runs: &[RunData]) -> String {
    let mut names: Vec<&str> = runs.iter().map(|r| r.meta.scenario.as_str()).collect();
    names.dedup();
    names.join(", ")
}

/// Draws lead/lag, lateral and speed error over time of several runs overlaid (one colour per
/// run, labelled by [`RunData::label`]), with the first run's thresholds and curve stretches.
/// 1400 × 1300 px. Errors with [`PlotError::NoRuns`] for an empty slice.
pub fn comparison_figure(runs: &[RunData], format: Format) -> Result<Vec<u8>, PlotError> {
    if runs.is_empty() {
        return Err(PlotError::NoRuns);
    }
    render(&Comparison { runs }, format)
}

/// Draws one box per run for each of lead/lag, lateral and speed error: the box spans the
/// quartiles with the median line, whiskers reach the furthest values within 1.5 × IQR, and
/// values beyond are dots. 1400 × 600 px. Errors with [`PlotError::NoRuns`] for an empty slice.
pub fn boxplot_figure(runs: &[RunData], format: Format) -> Result<Vec<u8>, PlotError> {
    if runs.is_empty() {
        return Err(PlotError::NoRuns);
    }
    render(&Boxes { runs }, format)
}

struct Comparison<'a> {
    runs: &'a [RunData],
}

impl Figure for Comparison<'_> {
    const NAME: &'static str = "the comparison figure";

    fn size(&self) -> (u32, u32) {
        (1400, 1300)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let root = root
            .titled(
                &format!("comparison · scenario {}", scenario_title(self.runs)),
                (FONT, 24),
            )
            .map_err(err)?;
        let series: Vec<Series> = self.runs.iter().map(Series::of).collect();
        let t_end = series.iter().map(|s| s.t_range.1).fold(0.0, f64::max);
        let t_range = (0.0, if t_end > 0.0 { t_end } else { 1.0 });
        let first = &self.runs[0];
        let curves = series.first().map(|s| s.curves.as_slice()).unwrap_or(&[]);
        let panels = root.split_evenly((3, 1));
        let th = first.meta.threshold_m;
        let lat = first.meta.lateral_threshold_m;
        type Pick = fn(&Series) -> &Vec<(f64, f64)>;
        let specs: [(String, &str, Pick, f64); 3] = [
            (
                format!("lead/lag error (lead +, lag −; ±{th} m)"),
                "lead/lag error Δp (m)",
                |s| &s.lead_lag,
                th,
            ),
            (
                format!("lateral error (left +, right −; ±{lat} m)"),
                "lateral error Δn (m)",
                |s| &s.lateral,
                lat,
            ),
            (
                "speed error".to_owned(),
                "speed error v′ − v (m/s)",
                |s| &s.speed_error,
                0.0,
            ),
        ];
        for (area, (caption, y_desc, pick, band)) in panels.iter().zip(specs) {
            let lines = self
                .runs
                .iter()
                .zip(&series)
                .enumerate()
                .map(|(i, (r, s))| Line {
                    label: r.label(),
                    colour: run_colour(i),
                    points: pick(s).as_slice(),
                })
                .collect();
            let guides = if band > 0.0 {
                Guide::zero_and_band(band)
            } else {
                vec![Guide::ZERO]
            };
            TimePanel {
                caption,
                y_desc,
                t_range,
                lines,
                guides,
                shaded: curves,
                lead_lag_fill: false,
                empty_note: Some("no judged samples"),
            }
            .draw(area)?;
        }
        Ok(())
    }
}

/// Box-plot statistics of a sample: `(q1, median, q3, whisker_low, whisker_high, outliers)`.
pub(crate) fn box_stats(values: &[f64]) -> Option<(f64, f64, f64, f64, f64, Vec<f64>)> {
    if values.is_empty() {
        return None;
    }
    let mut v: Vec<f64> = values.iter().map(|&x| clampv(x)).collect();
    v.sort_by(f64::total_cmp);
    let q1 = quantile(&mut v, 0.25);
    let q2 = quantile(&mut v, 0.5);
    let q3 = quantile(&mut v, 0.75);
    // `quantile` may reorder its input
    v.sort_by(f64::total_cmp);
    let iqr = q3 - q1;
    let (lo_f, hi_f) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
    let lo = v.iter().copied().find(|&x| x >= lo_f).unwrap_or(q1);
    let hi = v.iter().rev().copied().find(|&x| x <= hi_f).unwrap_or(q3);
    let out = v.iter().copied().filter(|&x| x < lo || x > hi).collect();
    Some((q1, q2, q3, lo, hi, out))
}

struct Boxes<'a> {
    runs: &'a [RunData],
}

impl Boxes<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        y_desc: &str,
        pick: fn(&sttrack::judgement::Deviation) -> f64,
    ) -> DResult {
        let n = self.runs.len();
        let stats: Vec<_> = self
            .runs
            .iter()
            .map(|r| box_stats(&r.deviations.iter().map(pick).collect::<Vec<_>>()))
            .collect();
        let yr = range(
            stats
                .iter()
                .flatten()
                .flat_map(|s| [s.3, s.4].into_iter().chain(s.5.iter().copied())),
            &[0.0],
        );
        let labels: Vec<String> = self.runs.iter().map(RunData::label).collect();
        let run_label = |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let axes = Axes {
            x_labels: Some((n.max(1), &run_label)),
            ..Axes::new(
                caption,
                ("run (controller)", y_desc),
                (-0.5, n as f64 - 0.5),
                yr,
                AxesStyle::PANEL.label_areas(44, 62),
            )
        };
        let mut chart = chart(area, &axes)?;
        chart
            .draw_series(LineSeries::new(
                [(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
                stroke(BLACK, 1),
            ))
            .map_err(err)?;
        for (i, s) in stats.iter().enumerate() {
            let Some((q1, q2, q3, lo, hi, out)) = s else {
                continue;
            };
            let x = i as f64;
            let c = run_colour(i);
            let hw = 0.3;
            chart
                .draw_series([
                    Rectangle::new([(x - hw, *q1), (x + hw, *q3)], c.mix(0.3).filled()),
                    Rectangle::new([(x - hw, *q1), (x + hw, *q3)], stroke(c, 2)),
                ])
                .map_err(err)?;
            chart
                .draw_series([
                    PathElement::new(vec![(x - hw, *q2), (x + hw, *q2)], stroke(c, 3)),
                    PathElement::new(vec![(x, *q3), (x, *hi)], stroke(c, 1)),
                    PathElement::new(vec![(x, *q1), (x, *lo)], stroke(c, 1)),
                    PathElement::new(vec![(x - 0.5 * hw, *hi), (x + 0.5 * hw, *hi)], stroke(c, 1)),
                    PathElement::new(vec![(x - 0.5 * hw, *lo), (x + 0.5 * hw, *lo)], stroke(c, 1)),
                ])
                .map_err(err)?;
            chart
                .draw_series(out.iter().map(|&y| Circle::new((x, y), 2, c.filled())))
                .map_err(err)?;
        }
        Ok(())
    }
}

impl Figure for Boxes<'_> {
    const NAME: &'static str = "the box plot";

    fn size(&self) -> (u32, u32) {
        (1400, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let root = root
            .titled(
                &format!(
                    "error distribution per run · scenario {}",
                    scenario_title(self.runs)
                ),
                (FONT, 22),
            )
            .map_err(err)?;
        let panels = root.split_evenly((1, 3));
        let [a, b, c] = panels.as_slice() else {
            return Err("panel layout".to_owned());
        };
        self.panel(a, "lead/lag error", "Δp (m)", |d| d.lead_lag)?;
        self.panel(b, "lateral error", "Δn (m)", |d| d.lateral)?;
        self.panel(c, "speed error", "v′ − v (m/s)", |d| d.speed_error)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_stats_tukey() {
        let mut v: Vec<f64> = (1..=9).rev().map(f64::from).collect();
        v.insert(4, 100.0);
        let (q1, q2, q3, lo, hi, out) = box_stats(&v).unwrap();
        assert_eq!((q1, q2, q3), (3.25, 5.5, 7.75));
        assert_eq!((lo, hi), (1.0, 9.0));
        assert_eq!(out, vec![100.0]);
        assert!(box_stats(&[]).is_none());
    }
}
