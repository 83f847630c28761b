//! Sensitivity figures of a parameter sweep: one metric against one parameter, one line per
//! group (typically per controller).

use crate::axes::{Axes, AxesStyle, chart};
use crate::draw::{DResult, FONT, Figure, err, range, render, run_colour, stroke};
use crate::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a sensitivity figure: a label and `(parameter value, metric value)` points
/// (drawn in the given order; non-finite points are skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityLine {
    /// Legend label (e.g. the controller name).
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
}

/// Draws `metric` (y) against `parameter` (x), one line with markers per [`SensitivityLine`],
/// 900 × 600 px. Errors with [`PlotError::NoRuns`] when no line has a finite point.
///
/// ```
/// use sttrack_plot::{Format, SensitivityLine, sensitivity_figure};
/// let lines = vec![SensitivityLine { label: "paper".into(), points: vec![(1.0, 0.4), (2.0, 0.3)] }];
/// let svg = sensitivity_figure("comp.t_omega", "lead_lag_rms (mean)", &lines, Format::Svg).unwrap();
/// assert!(svg.starts_with(b"<svg"));
/// ```
pub fn sensitivity_figure(
    parameter: &str,
    metric: &str,
    lines: &[SensitivityLine],
    format: Format,
) -> Result<Vec<u8>, PlotError> {
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if !lines.iter().any(|l| l.points.iter().any(|p| finite(&p))) {
        return Err(PlotError::NoRuns);
    }
    render(
        &Sensitivity {
            parameter,
            metric,
            lines,
        },
        format,
    )
}

struct Sensitivity<'a> {
    parameter: &'a str,
    metric: &'a str,
    lines: &'a [SensitivityLine],
}

impl Figure for Sensitivity<'_> {
    const NAME: &'static str = "the sensitivity figure";

    fn size(&self) -> (u32, u32) {
        (900, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let pts = || {
            self.lines
                .iter()
                .flat_map(|l| l.points.iter())
                .filter(|p| p.0.is_finite() && p.1.is_finite())
        };
        let (x0, x1) = range(pts().map(|p| p.0), &[]);
        let (y0, y1) = range(pts().map(|p| p.1), &[0.0]);
        let caption = format!("{} against {}", self.metric, self.parameter);
        let style = AxesStyle::FIGURE;
        let axes = Axes::new(
            &caption,
            (self.parameter, self.metric),
            (x0, x1),
            (y0, y1),
            style,
        );
        let mut chart = chart(root, &axes)?;
        for (i, l) in self.lines.iter().enumerate() {
            let c = run_colour(i);
            let p: Vec<(f64, f64)> = l
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(p.clone(), stroke(c, 2)))
                .map_err(err)?
                .label(l.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(c, 2)));
            chart
                .draw_series(p.into_iter().map(|q| Circle::new(q, 4, c.filled())))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()
            .map_err(err)?;
        Ok(())
    }
}
