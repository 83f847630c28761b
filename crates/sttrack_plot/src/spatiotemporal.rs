//! The spatiotemporal diagram (the paper's figure 6) and the distance–time view.

use crate::axes::{Axes, AxesStyle, LEGEND_BORDER, chart, draw_legend};
use crate::draw::{
    ACTUAL, DResult, FONT, Figure, TARGET, clampv, equal_aspect, err, note, range, render, stroke,
    time_colour,
};
use crate::{Format, PlotError, RunData};
use plotters::coord::Shift;
use plotters::prelude::*;
use sttrack::judgement::Deviation;
use sttrack::trajectory::Trajectory;

/// A time window of the spatiotemporal diagram, seconds relative to the target's first sample
/// (the time origin of every figure).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
}

/// At most this many instants are joined per window (evenly strided), so the eye can follow them.
pub const MAX_INSTANTS_PER_WINDOW: usize = 21;

/// The paper's windows: the first 10 s and the last 4 s of the judged span (one window when the
/// judged span is at most 10 s; none when nothing was judged).
pub fn default_windows(run: &RunData) -> Vec<Window> {
    let t0 = run.t0();
    let (Some(first), Some(last)) = (run.deviations.first(), run.deviations.last()) else {
        return Vec::new();
    };
    let (a, b) = (first.t - t0, last.t - t0);
    if b - a <= 10.0 {
        return vec![Window {
            start_s: a,
            end_s: b,
        }];
    }
    vec![
        Window {
            start_s: a,
            end_s: a + 10.0,
        },
        Window {
            start_s: b - 4.0,
            end_s: b,
        },
    ]
}

/// Draws the spatiotemporal diagram of a run: one panel per window in which target points
/// (●) and actual points (▲) of the same instants are joined by segments coloured by time
/// (dark violet early → yellow late), at most [`MAX_INSTANTS_PER_WINDOW`] instants each; below,
/// the distance–time view: the target's station s(t) along its own path and the actual
/// station s(t) + Δp(t) over the same window (the lead/lag is the vertical gap). 1400 × 1150 px.
pub fn spatiotemporal_figure(
    run: &RunData,
    windows: &[Window],
    format: Format,
) -> Result<Vec<u8>, PlotError> {
    render(&SpatioFigure { run, windows }, format)
}

struct SpatioFigure<'a> {
    run: &'a RunData,
    windows: &'a [Window],
}

/// Cumulative arc length of the target at its samples, m (its `s` column when every sample
/// has one, shifted to start at 0; chord lengths otherwise).
pub(crate) fn target_stations(target: &Trajectory) -> Vec<(f64, f64)> {
    let s = target.samples();
    if s.iter().all(|p| p.s.is_some()) {
        let base = s.first().and_then(|p| p.s).unwrap_or(0.0);
        return s
            .iter()
            .map(|p| (p.t, p.s.unwrap_or(base) - base))
            .collect();
    }
    let mut acc = 0.0;
    let mut out = Vec::with_capacity(s.len());
    for (i, p) in s.iter().enumerate() {
        if i > 0 {
            let q = s[i - 1];
            acc += (p.x - q.x).hypot(p.y - q.y);
        }
        out.push((p.t, acc));
    }
    out
}

/// Linear interpolation in a time-sorted table `(t, value)`, clamped at the ends.
pub(crate) fn interp(table: &[(f64, f64)], t: f64) -> f64 {
    let i = table.partition_point(|p| p.0 < t);
    match (i.checked_sub(1).and_then(|j| table.get(j)), table.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0),
        (_, Some(b)) => b.1,
        (Some(a), None) => a.1,
        (None, None) => 0.0,
    }
}

fn window_instants<'a>(devs: &'a [Deviation], t0: f64, w: &Window) -> Vec<&'a Deviation> {
    let inside: Vec<&Deviation> = devs
        .iter()
        .filter(|d| d.t - t0 >= w.start_s - 1e-9 && d.t - t0 <= w.end_s + 1e-9)
        .collect();
    let stride = inside.len().div_ceil(MAX_INSTANTS_PER_WINDOW).max(1);
    let mut picked: Vec<&Deviation> = inside.iter().step_by(stride).copied().collect();
    if let (Some(last), Some(p)) = (inside.last(), picked.last())
        && !std::ptr::eq(*last, *p)
    {
        picked.push(last);
    }
    picked
}

fn draw_window<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &RunData,
    w: &Window,
) -> DResult {
    let t0 = run.t0();
    let pts = window_instants(&run.deviations, t0, w);
    let caption = format!(
        "target ● and actual ▲ at the same instants, {:.1}–{:.1} s",
        w.start_s, w.end_s
    );
    if pts.is_empty() {
        return note(area, &format!("{caption}: no judged samples"));
    }
    let xs = pts.iter().flat_map(|d| [clampv(d.x_target), clampv(d.x)]);
    let ys = pts.iter().flat_map(|d| [clampv(d.y_target), clampv(d.y)]);
    let (xr, yr) = (range(xs, &[]), range(ys, &[]));
    let (pw, ph) = area.dim_in_pixel();
    let (xr, yr) = equal_aspect(
        xr,
        yr,
        (pw.saturating_sub(62 + 20), ph.saturating_sub(40 + 30 + 20)),
    );
    let axes = Axes::new(
        &caption,
        ("east x (m)", "north y (m)"),
        xr,
        yr,
        AxesStyle::PANEL.caption(16),
    );
    let mut chart = chart(area, &axes)?;
    let span = (w.end_s - w.start_s).max(1e-9);
    let colour = |d: &Deviation| time_colour((d.t - t0 - w.start_s) / span);
    chart
        .draw_series(pts.iter().map(|d| {
            PathElement::new(
                vec![
                    (clampv(d.x_target), clampv(d.y_target)),
                    (clampv(d.x), clampv(d.y)),
                ],
                stroke(colour(d), 2),
            )
        }))
        .map_err(err)?;
    chart
        .draw_series(pts.iter().map(|d| {
            Circle::new(
                (clampv(d.x_target), clampv(d.y_target)),
                3,
                colour(d).filled(),
            )
        }))
        .map_err(err)?
        .label("target")
        .legend(|(x, y)| Circle::new((x + 9, y), 4, TARGET.filled()));
    chart
        .draw_series(
            pts.iter()
                .map(|d| TriangleMarker::new((clampv(d.x), clampv(d.y)), 5, colour(d).filled())),
        )
        .map_err(err)?
        .label("actual")
        .legend(|(x, y)| TriangleMarker::new((x + 9, y), 6, ACTUAL.filled()));
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, LEGEND_BORDER)?;
    Ok(())
}

fn draw_distance_time<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &RunData,
    window: Option<&Window>,
) -> DResult {
    let t0 = run.t0();
    let table = target_stations(&run.target);
    let inside = |t: f64| window.is_none_or(|w| t >= w.start_s - 1e-9 && t <= w.end_s + 1e-9);
    let target: Vec<(f64, f64)> = table
        .iter()
        .map(|&(t, s)| (t - t0, clampv(s)))
        .filter(|p| inside(p.0))
        .collect();
    let actual: Vec<(f64, f64)> = run
        .deviations
        .iter()
        .map(|d| (d.t - t0, clampv(interp(&table, d.t) + d.lead_lag)))
        .filter(|p| inside(p.0))
        .collect();
    let tr = match window {
        Some(w) if w.end_s > w.start_s => (w.start_s, w.end_s),
        _ => range(target.iter().map(|p| p.0), &[]),
    };
    let sr = range(target.iter().chain(&actual).map(|p| p.1), &[]);
    let caption = match window {
        Some(w) => format!(
            "distance–time, {:.1}–{:.1} s (vertical gap = lead/lag)",
            w.start_s, w.end_s
        ),
        None => "distance–time (vertical gap = lead/lag)".to_owned(),
    };
    let axes = Axes::new(
        &caption,
        ("time (s)", "station along the target path s (m)"),
        tr,
        sr,
        AxesStyle::PANEL.caption(16).label_areas(40, 70),
    );
    let mut chart = chart(area, &axes)?;
    chart
        .draw_series(LineSeries::new(target, stroke(TARGET, 2)))
        .map_err(err)?
        .label("target s(t)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], stroke(TARGET, 2)));
    chart
        .draw_series(LineSeries::new(actual, stroke(ACTUAL, 2)))
        .map_err(err)?
        .label("actual s(t) + Δp(t)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], stroke(ACTUAL, 2)));
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, LEGEND_BORDER)?;
    Ok(())
}

impl Figure for SpatioFigure<'_> {
    const NAME: &'static str = "the spatiotemporal diagram";

    fn size(&self) -> (u32, u32) {
        (1400, 1150)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult {
        let root = root
            .titled(
                &format!("spatiotemporal diagram · {}", self.run.meta.title()),
                (FONT, 22),
            )
            .map_err(err)?;
        let (top, bottom) = root.split_vertically(640);
        if self.windows.is_empty() {
            note(
                &top,
                "no judged samples: target and actual do not overlap in time",
            )?;
            draw_distance_time(&bottom, self.run, None)
        } else {
            let n = self.windows.len();
            let cols = top.split_evenly((1, n));
            let lower = bottom.split_evenly((1, n));
            for ((area, low), w) in cols.iter().zip(&lower).zip(self.windows) {
                draw_window(area, self.run, w)?;
                draw_distance_time(low, self.run, Some(w))?;
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interp_clamps_and_interpolates() {
        let t = [(0.0, 0.0), (1.0, 10.0), (2.0, 30.0)];
        assert_eq!(interp(&t, -1.0), 0.0);
        assert_eq!(interp(&t, 0.5), 5.0);
        assert_eq!(interp(&t, 1.5), 20.0);
        assert_eq!(interp(&t, 3.0), 30.0);
        assert_eq!(interp(&[], 3.0), 0.0);
    }
}
