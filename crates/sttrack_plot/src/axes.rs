//! The frame of every chart: caption, label areas, axis descriptions, tick labels and grid
//! lines, built the same way for every figure ([`chart`]).

use crate::draw::{DResult, FONT, err, ticks};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// A chart on `f64 × f64` axes.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Sizes and grid of a chart frame: fonts in points, areas in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AxesStyle {
    /// Caption font size.
    pub caption_pt: u32,
    /// Margin around the chart.
    pub margin_px: u32,
    /// Height of the x label area.
    pub x_label_px: u32,
    /// Width of the y label area.
    pub y_label_px: u32,
    /// Tick label font size.
    pub label_pt: u32,
    /// Axis description font size.
    pub desc_pt: u32,
    /// Grey grid lines (light 244, bold 215) instead of plotters' defaults.
    pub grey_grid: bool,
    /// Light lines between two bold ones (`None`: plotters' default).
    pub max_light_lines: Option<usize>,
}

impl AxesStyle {
    /// The panels of the run, spatiotemporal and comparison figures: caption 17 pt, margin
    /// 10 px, label areas 40 × 62 px, labels 12 pt, descriptions 13 pt, grey grid with two light
    /// lines.
    pub const PANEL: AxesStyle = AxesStyle {
        caption_pt: 17,
        margin_px: 10,
        x_label_px: 40,
        y_label_px: 62,
        label_pt: 12,
        desc_pt: 13,
        grey_grid: true,
        max_light_lines: Some(2),
    };

    /// Single-chart figures (capacity against demand, a metric against a sweep parameter):
    /// caption 22 pt, margin 16 px, label areas 48 × 72 px, labels 14 pt, descriptions 16 pt,
    /// the plotters grid.
    pub const FIGURE: AxesStyle = AxesStyle {
        caption_pt: 22,
        margin_px: 16,
        x_label_px: 48,
        y_label_px: 72,
        label_pt: 14,
        desc_pt: 16,
        grey_grid: false,
        max_light_lines: None,
    };

    /// The same style with another caption size.
    pub const fn caption(self, pt: u32) -> Self {
        Self {
            caption_pt: pt,
            ..self
        }
    }

    /// The same style with other label areas (x height, y width).
    pub const fn label_areas(self, x_px: u32, y_px: u32) -> Self {
        Self {
            x_label_px: x_px,
            y_label_px: y_px,
            ..self
        }
    }
}

/// Custom x tick labels: how many, and the label of each tick value (the x grid is then left
/// out; for categorical axes).
pub(crate) type XLabels<'a> = (usize, &'a dyn Fn(&f64) -> String);

/// One chart's frame: caption, axis descriptions, ranges and style.
pub(crate) struct Axes<'a> {
    /// Caption above the chart.
    pub caption: &'a str,
    /// Description of the x axis.
    pub x_desc: &'a str,
    /// Description of the y axis.
    pub y_desc: &'a str,
    /// x range.
    pub x: (f64, f64),
    /// y range.
    pub y: (f64, f64),
    /// Sizes and grid.
    pub style: AxesStyle,
    /// Custom x tick labels (default: [`ticks`] of the x range).
    pub x_labels: Option<XLabels<'a>>,
}

impl<'a> Axes<'a> {
    /// A frame in `style` with [`ticks`] on both axes.
    pub fn new(
        caption: &'a str,
        (x_desc, y_desc): (&'a str, &'a str),
        x: (f64, f64),
        y: (f64, f64),
        style: AxesStyle,
    ) -> Self {
        Self {
            caption,
            x_desc,
            y_desc,
            x,
            y,
            style,
            x_labels: None,
        }
    }
}

/// Builds the chart of `axes` on `area` and draws its mesh (grid, ticks, axis descriptions).
pub(crate) fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    axes: &Axes<'_>,
) -> Result<Chart<'a, DB>, String> {
    let st = axes.style;
    let (x, y) = (axes.x, axes.y);
    let mut chart = ChartBuilder::on(area)
        .caption(axes.caption, (FONT, st.caption_pt))
        .margin(st.margin_px)
        .x_label_area_size(st.x_label_px)
        .y_label_area_size(st.y_label_px)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    draw_mesh(&mut chart, axes)?;
    Ok(chart)
}

fn draw_mesh<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, axes: &Axes<'_>) -> DResult {
    let st = axes.style;
    let x_ticks = ticks(axes.x);
    let y_ticks = ticks(axes.y);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(axes.x_desc)
        .y_desc(axes.y_desc)
        .y_label_formatter(&y_ticks)
        .label_style((FONT, st.label_pt))
        .axis_desc_style((FONT, st.desc_pt));
    match axes.x_labels {
        Some((count, label)) => {
            mesh.disable_x_mesh()
                .x_labels(count)
                .x_label_formatter(label);
        }
        None => {
            mesh.x_label_formatter(&x_ticks);
        }
    }
    if st.grey_grid {
        mesh.light_line_style(RGBColor(244, 244, 244))
            .bold_line_style(RGBColor(215, 215, 215));
    }
    if let Some(n) = st.max_light_lines {
        mesh.max_light_lines(n);
    }
    mesh.draw().map_err(err)
}

/// Grey of the legend box's border.
pub(crate) const LEGEND_BORDER: RGBColor = RGBColor(180, 180, 180);

/// Draws the legend of `chart`'s labelled series at `position`: 12 pt labels on a white box
/// (85 % opaque) with a `border` frame.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
    border: RGBColor,
) -> DResult {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(border)
        .label_font((FONT, 12))
        .draw()
        .map_err(err)
}
