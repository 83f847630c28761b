//! The capacity figure of a co-simulation comparison (`sttrack merge compare`): throughput
//! after the merge against total demand, one series per merge strategy. At one demand level
//! it is a bar chart (a line over a single demand would have no x extent); at several, lines
//! over the demands actually run.

use crate::axes::{Axes, AxesStyle, LEGEND_BORDER, chart, draw_legend};
use crate::draw::{DResult, FONT, Figure, GUIDE, err, range, render, run_colour, stroke};
use crate::{Format, PlotError, SensitivityLine};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Draws throughput (y, veh/h) against total demand (x, veh/h), 900 × 600 px, one colour per
/// strategy (`lines[i].label`, points `(demand, throughput)`; non-finite points are skipped).
///
/// - Several demand levels: a line with markers per strategy over the demands run (the x axis
///   spans them, padded by 5 %), and the dashed diagonal *demand (all served)* from the
///   smallest to the largest demand: what a merge that loses nothing would carry.
/// - One demand level: a bar per strategy (in `lines` order, its throughput written above
///   it) on a y axis from 0, the strategies named on the x axis, and the demand as a dashed
///   horizontal line.
///
/// Errors with [`PlotError::NoRuns`] when no line has a finite point.
///
/// ```
/// use sttrack_plot::{Format, SensitivityLine, capacity_figure};
/// let line = |label: &str, q| SensitivityLine { label: label.into(), points: vec![(1900.0, q)] };
/// let svg = capacity_figure(&[line("sumo", 1900.0), line("paper", 1853.0)], Format::Svg).unwrap();
/// let svg = String::from_utf8(svg).unwrap();
/// assert!(svg.contains("at a demand of 1900 veh/h") && !svg.contains("1899.5"));
/// ```
pub fn capacity_figure(lines: &[SensitivityLine], format: Format) -> Result<Vec<u8>, PlotError> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let series: Vec<(&str, Vec<(f64, f64)>)> = lines
        .iter()
        .map(|l| {
            let mut p: Vec<(f64, f64)> = l.points.iter().copied().filter(finite).collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            (l.label.as_str(), p)
        })
        .collect();
    let mut demands: Vec<f64> = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.0))
        .collect();
    demands.sort_by(f64::total_cmp);
    demands.dedup();
    let (Some(&lo), Some(&hi)) = (demands.first(), demands.last()) else {
        return Err(PlotError::NoRuns);
    };
    render(
        &Capacity {
            series,
            demand: (lo, hi),
        },
        format,
    )
}

struct Capacity<'a> {
    /// Strategy and its finite points in ascending demand.
    series: Vec<(&'a str, Vec<(f64, f64)>)>,
    /// Smallest and largest demand, veh/h.
    demand: (f64, f64),
}

const STYLE: AxesStyle = AxesStyle::FIGURE;

const THROUGHPUT: &str = "throughput after the merge (veh/h)";

impl Capacity<'_> {
    fn lines<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let (lo, hi) = self.demand;
        let pts = || self.series.iter().flat_map(|s| s.1.iter());
        let x = range(pts().map(|p| p.0), &[]);
        let y = range(pts().map(|p| p.1), &[0.0, lo, hi]);
        let axes = Axes::new(
            "throughput after the merge against demand",
            ("total demand (veh/h)", THROUGHPUT),
            x,
            y,
            STYLE,
        );
        let mut chart = chart(root, &axes)?;
        for (i, (label, p)) in self.series.iter().enumerate() {
            let c = run_colour(i);
            chart
                .draw_series(LineSeries::new(p.clone(), stroke(c, 2)))
                .map_err(err)?
                .label(*label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(c, 2)));
            chart
                .draw_series(p.iter().map(|q| Circle::new(*q, 4, c.filled())))
                .map_err(err)?;
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(lo, lo), (hi, hi)],
                8,
                5,
                stroke(GUIDE, 1),
            ))
            .map_err(err)?
            .label("demand (all served)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(GUIDE, 1)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, LEGEND_BORDER)
    }

    fn bars<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let demand = self.demand.0;
        let bars: Vec<(&str, f64)> = self
            .series
            .iter()
            .filter_map(|(label, p)| p.first().map(|q| (*label, q.1)))
            .collect();
        #[allow(clippy::cast_precision_loss)]
        let n = bars.len() as f64;
        // headroom for the values above the bars and the legend
        let top = 1.2 * bars.iter().map(|b| b.1).fold(demand, f64::max).max(1.0);
        let caption = format!(
            "throughput after the merge at a demand of {} veh/h",
            crate::draw::tick(demand, 0)
        );
        let label = |x: &f64| {
            let i = x.round();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let name = (i >= 0.0 && (x - i).abs() < 1e-6)
                .then(|| bars.get(i as usize).map(|b| b.0.to_owned()))
                .flatten();
            name.unwrap_or_default()
        };
        let axes = Axes {
            x_labels: Some((bars.len(), &label)),
            ..Axes::new(
                &caption,
                ("merge strategy", THROUGHPUT),
                (-0.5, n - 0.5),
                (0.0, top),
                STYLE,
            )
        };
        let mut chart = chart(root, &axes)?;
        let above =
            TextStyle::from((FONT, 14).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        for (i, (_, q)) in bars.iter().enumerate() {
            #[allow(clippy::cast_precision_loss)]
            let x = i as f64;
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.3, 0.0), (x + 0.3, *q)],
                    run_colour(i).filled(),
                )])
                .map_err(err)?;
            chart
                .draw_series([Text::new(format!("{q:.0}"), (x, *q), above.clone())])
                .map_err(err)?;
        }
        chart
            .draw_series(DashedLineSeries::new(
                [(-0.5, demand), (n - 0.5, demand)],
                8,
                5,
                stroke(GUIDE, 1),
            ))
            .map_err(err)?
            .label("demand (all served)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], stroke(GUIDE, 1)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, LEGEND_BORDER)
    }
}

impl Figure for Capacity<'_> {
    const NAME: &'static str = "the capacity figure";

    fn size(&self) -> (u32, u32) {
        (900, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        if self.demand.0 == self.demand.1 {
            self.bars(root)
        } else {
            self.lines(root)
        }
    }
}
