//! Shared drawing machinery: the embedded font, PNG/SVG rendering of one drawing function,
//! safe axis ranges, colours and the time-series panel used by several figures.

use crate::axes::{Axes, AxesStyle, LEGEND_BORDER, chart, draw_legend};
use crate::{Format, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::OnceLock;

/// Family name under which the embedded font is registered (and named in SVG output).
pub(crate) const FONT: &str = "DejaVu Sans";

static FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static FONT_OK: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded font with plotters once.
fn ensure_font() -> Result<(), String> {
    FONT_OK
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVu Sans font is invalid".to_owned())
        })
        .clone()
}

/// Converts any displayable drawing error into a message.
pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Drawing result inside a figure function.
pub(crate) type DResult = Result<(), String>;

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Name used in error messages.
    const NAME: &'static str;
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws onto the whole area.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DResult;
}

/// Renders a figure to PNG or SVG bytes.
pub(crate) fn render<F: Figure>(fig: &F, format: Format) -> Result<Vec<u8>, PlotError> {
    let draw_err = |message: String| PlotError::Draw {
        figure: F::NAME,
        message,
    };
    ensure_font().map_err(draw_err)?;
    let (w, h) = fig.size();
    match format {
        Format::Svg => {
            let mut s = String::new();
            {
                let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
                root.fill(&WHITE).map_err(err).map_err(draw_err)?;
                fig.draw(&root).map_err(draw_err)?;
                root.present().map_err(err).map_err(draw_err)?;
            }
            Ok(s.into_bytes())
        }
        Format::Png => {
            let mut buf = vec![0u8; (w as usize) * (h as usize) * 3];
            {
                let backend = crate::text::TextFix::new(
                    BitMapBackend::with_buffer(&mut buf, (w, h)),
                    FONT_BYTES,
                )
                .map_err(draw_err)?;
                let root = backend.into_drawing_area();
                root.fill(&WHITE).map_err(err).map_err(draw_err)?;
                fig.draw(&root).map_err(draw_err)?;
                root.present().map_err(err).map_err(draw_err)?;
            }
            encode_png(&buf, w, h).map_err(|message| PlotError::Encode {
                figure: F::NAME,
                message,
            })
        }
    }
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(rgb).map_err(err)?;
        writer.finish().map_err(err)?;
    }
    Ok(out)
}

/// Tick-label formatter for an axis spanning `range`: as many decimals as the span needs
/// (three significant digits of the span, 0…6 decimals), no trailing zeros, never `-0`;
/// scientific notation only from 1e9.
pub(crate) fn ticks(range: (f64, f64)) -> impl Fn(&f64) -> String {
    let span = (range.1 - range.0).abs();
    let decimals = if span > 0.0 && span.is_finite() {
        (2.0 - span.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        3
    };
    move |v: &f64| tick(*v, decimals)
}

/// One tick label with `decimals` decimals (see [`ticks`]).
pub(crate) fn tick(v: f64, decimals: usize) -> String {
    if v.abs() >= 1e9 {
        return format!("{v:.3e}");
    }
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s.as_str()
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// Largest magnitude drawn; larger values are clamped so axis arithmetic stays finite.
pub(crate) const LIMIT: f64 = 1e12;

/// Clamps a value into ±[`LIMIT`] (NaN becomes 0).
pub(crate) fn clampv(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-LIMIT, LIMIT)
    }
}

/// A padded, non-degenerate axis range covering `values` and `include`.
pub(crate) fn range(values: impl IntoIterator<Item = f64>, include: &[f64]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.into_iter().chain(include.iter().copied()) {
        if v.is_finite() {
            let v = clampv(v);
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let magnitude = lo.abs().max(hi.abs());
    // a span this small against the values (or zero) is a constant: ±0.5 (more for huge
    // values, so the axis stays resolvable in f64); UTM-sized coordinates keep metre spans
    if span < 1e-9 * magnitude.max(1.0) {
        let c = 0.5 * (lo + hi);
        let half = (1e-6 * magnitude).max(0.5);
        return (c - half, c + half);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Expands `(x, y)` ranges so that one metre has the same length on both axes for a plot
/// area of `px` pixels.
pub(crate) fn equal_aspect(
    x: (f64, f64),
    y: (f64, f64),
    px: (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let (pw, ph) = (f64::from(px.0.max(1)), f64::from(px.1.max(1)));
    let (w, h) = (x.1 - x.0, y.1 - y.0);
    let scale = (w / pw).max(h / ph);
    let (nw, nh) = (scale * pw, scale * ph);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    (
        (cx - 0.5 * nw, cx + 0.5 * nw),
        (cy - 0.5 * nh, cy + 0.5 * nh),
    )
}

/// Target colour (blue).
pub(crate) const TARGET: RGBColor = RGBColor(31, 119, 180);
/// Actual colour (red).
pub(crate) const ACTUAL: RGBColor = RGBColor(214, 39, 40);
/// Lead shading (green).
pub(crate) const LEAD: RGBColor = RGBColor(44, 160, 44);
/// Lag shading (orange).
pub(crate) const LAG: RGBColor = RGBColor(255, 127, 14);
/// Threshold lines (dark grey).
pub(crate) const GUIDE: RGBColor = RGBColor(90, 90, 90);

/// Distinct colours for runs in comparisons.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Colour of run `i` in comparisons.
pub(crate) fn run_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A viridis-like colour for `u` in 0..1.
pub(crate) fn time_colour(u: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = u * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Line style of a given colour and width.
pub(crate) fn stroke(c: RGBColor, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: c.to_rgba(),
        filled: false,
        stroke_width: width,
    }
}

/// One line of a time panel.
pub(crate) struct Line<'a> {
    /// Legend label (no legend entry when empty).
    pub label: String,
    /// Colour.
    pub colour: RGBColor,
    /// Points `(t, value)`, t relative to the plot origin.
    pub points: &'a [(f64, f64)],
}

/// A horizontal guide line (threshold or zero).
pub(crate) struct Guide {
    /// Value.
    pub y: f64,
    /// Dashed rather than solid.
    pub dashed: bool,
}

impl Guide {
    /// The solid zero line.
    pub(crate) const ZERO: Guide = Guide {
        y: 0.0,
        dashed: false,
    };

    /// The solid zero line and dashed lines at `±half_width` (a class threshold band).
    pub(crate) fn zero_and_band(half_width: f64) -> Vec<Guide> {
        vec![
            Guide::ZERO,
            Guide {
                y: half_width,
                dashed: true,
            },
            Guide {
                y: -half_width,
                dashed: true,
            },
        ]
    }
}

/// A time-series panel.
pub(crate) struct TimePanel<'a> {
    /// Caption above the panel.
    pub caption: String,
    /// Y axis description with unit.
    pub y_desc: &'a str,
    /// Time range, s.
    pub t_range: (f64, f64),
    /// Lines.
    pub lines: Vec<Line<'a>>,
    /// Guides.
    pub guides: Vec<Guide>,
    /// Shaded intervals `(start, end)` relative to the origin (curve stretches).
    pub shaded: &'a [(f64, f64)],
    /// Fill between the first line and zero: positive in green (lead), negative in orange (lag).
    pub lead_lag_fill: bool,
    /// Placeholder text when there is nothing to draw.
    pub empty_note: Option<&'a str>,
}

/// A list of points.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// Splits `(t, e)` into the parts above and below zero, inserting the zero crossings, each as a
/// closed polygon on the zero baseline.
pub(crate) fn sign_polygons(points: &[(f64, f64)]) -> (Polyline, Polyline) {
    let mut pos = Vec::with_capacity(points.len() + 2);
    let mut neg = Vec::with_capacity(points.len() + 2);
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return (pos, neg);
    };
    pos.push((first.0, 0.0));
    neg.push((first.0, 0.0));
    for (i, &(t, e)) in points.iter().enumerate() {
        if i > 0 {
            let (tp, ep) = points[i - 1];
            if (ep > 0.0 && e < 0.0) || (ep < 0.0 && e > 0.0) {
                let tc = tp + (t - tp) * ep / (ep - e);
                pos.push((tc, 0.0));
                neg.push((tc, 0.0));
            }
        }
        pos.push((t, e.max(0.0)));
        neg.push((t, e.min(0.0)));
    }
    pos.push((last.0, 0.0));
    neg.push((last.0, 0.0));
    (pos, neg)
}

impl TimePanel<'_> {
    /// The y axis: it follows the data (and the solid zero line), so that a 1.3 mm lateral
    /// error is not a flat line on a ±0.5 m axis; a dashed threshold is drawn only when it
    /// falls in view.
    fn y_range(&self) -> (f64, f64) {
        let solid: Vec<f64> = self
            .guides
            .iter()
            .filter(|g| !g.dashed)
            .map(|g| g.y)
            .collect();
        range(
            self.lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)),
            &solid,
        )
    }

    /// Draws the panel on `area`.
    pub(crate) fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DResult {
        let (y0, y1) = self.y_range();
        let (t0, t1) = self.t_range;
        // a threshold the data stay well inside is not drawn: the caption says so
        let caption = if self
            .guides
            .iter()
            .any(|g| g.dashed && !(y0..=y1).contains(&g.y))
        {
            format!("{} · threshold off scale", self.caption)
        } else {
            self.caption.clone()
        };
        let axes = Axes::new(
            &caption,
            ("time (s)", self.y_desc),
            (t0, t1),
            (y0, y1),
            AxesStyle::PANEL,
        );
        let mut chart = chart(area, &axes)?;
        // curve stretches
        let shade = RGBColor(120, 120, 160).mix(0.13).filled();
        let curves = chart
            .draw_series(
                self.shaded
                    .iter()
                    .map(|&(a, b)| Rectangle::new([(a.max(t0), y0), (b.min(t1), y1)], shade)),
            )
            .map_err(err)?;
        let mut labelled = self.lead_lag_fill;
        if !self.shaded.is_empty() {
            labelled = true;
            curves
                .label("curve")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], shade));
        }
        if self.lead_lag_fill
            && let Some(first) = self.lines.first()
        {
            {
                let (pos, neg) = sign_polygons(first.points);
                if pos.len() > 2 {
                    chart
                        .draw_series(std::iter::once(Polygon::new(pos, LEAD.mix(0.35).filled())))
                        .map_err(err)?
                        .label("lead")
                        .legend(|(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 18, y + 5)], LEAD.mix(0.35).filled())
                        });
                    chart
                        .draw_series(std::iter::once(Polygon::new(neg, LAG.mix(0.35).filled())))
                        .map_err(err)?
                        .label("lag")
                        .legend(|(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 18, y + 5)], LAG.mix(0.35).filled())
                        });
                }
            }
        }
        for g in self.guides.iter().filter(|g| g.y >= y0 && g.y <= y1) {
            let pts = [(t0, g.y), (t1, g.y)];
            if g.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, stroke(GUIDE, 1)))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(pts, stroke(BLACK, 1)))
                    .map_err(err)?;
            }
        }
        for l in &self.lines {
            let series = chart
                .draw_series(LineSeries::new(
                    l.points.iter().copied(),
                    stroke(l.colour, 2),
                ))
                .map_err(err)?;
            if !l.label.is_empty() {
                labelled = true;
                let c = l.colour;
                series.label(l.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], stroke(c, 2))
                });
            }
        }
        if let Some(note) = self.empty_note
            && self.lines.iter().all(|l| l.points.is_empty())
        {
            {
                let c = ((t0 + t1) * 0.5, (y0 + y1) * 0.5);
                chart
                    .draw_series(std::iter::once(Text::new(
                        note.to_owned(),
                        c,
                        (FONT, 15).into_font().color(&GUIDE),
                    )))
                    .map_err(err)?;
            }
        }
        if labelled {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight, LEGEND_BORDER)?;
        }
        Ok(())
    }
}

/// Draws a centred note on an otherwise empty panel.
pub(crate) fn note<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str) -> DResult {
    let (w, h) = area.dim_in_pixel();
    let style = TextStyle::from((FONT, 16).into_font()).color(&GUIDE).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ),
    );
    area.draw(&Text::new(
        text.to_owned(),
        ((w / 2) as i32, (h / 2) as i32),
        style,
    ))
    .map_err(err)
}

/// At most about `max` of `points`, evenly strided, the last point always kept.
pub(crate) fn thin<T: Copy>(points: &[T], max: usize) -> Vec<T> {
    let step = points.len().div_ceil(max.max(1)).max(1);
    let mut out: Vec<T> = points.iter().step_by(step).copied().collect();
    if let (Some(&last), true) = (
        points.last(),
        !points.len().saturating_sub(1).is_multiple_of(step),
    ) {
        out.push(last);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_pads_and_survives_degenerate_input() {
        assert_eq!(range([], &[]), (-1.0, 1.0));
        let (a, b) = range([2.0, 2.0], &[]);
        assert!(a < 2.0 && b > 2.0);
        let (a, b) = range([0.0, 10.0], &[]);
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
        // UTM northings a few metres apart keep their own span
        let (a, b) = range([9_849_020.0, 9_849_026.0], &[]);
        assert!(
            (a - 9_849_019.7).abs() < 1e-6 && (b - 9_849_026.3).abs() < 1e-6,
            "{a} {b}"
        );
        let (a, b) = range([f64::MAX, -f64::MAX], &[]);
        assert!(a.is_finite() && b.is_finite() && b - a > 1e12);
    }

    #[test]
    fn equal_aspect_matches_pixels() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 100.0), (0.0, 10.0), (400, 200));
        assert!(((x1 - x0) / 400.0 - (y1 - y0) / 200.0).abs() < 1e-12);
        assert!((x1 - x0 - 100.0).abs() < 1e-9);
    }

    #[test]
    fn sign_polygons_insert_crossings() {
        let (pos, neg) = sign_polygons(&[(0.0, 1.0), (1.0, -1.0)]);
        assert_eq!(
            pos,
            vec![(0.0, 0.0), (0.0, 1.0), (0.5, 0.0), (1.0, 0.0), (1.0, 0.0)]
        );
        assert_eq!(
            neg,
            vec![(0.0, 0.0), (0.0, 0.0), (0.5, 0.0), (1.0, -1.0), (1.0, 0.0)]
        );
    }

    #[test]
    fn tick_labels_follow_the_span() {
        let f = ticks((9_850_000.0, 9_851_200.0));
        assert_eq!(f(&9_850_400.0), "9850400");
        let f = ticks((-0.6, 0.6));
        assert_eq!(f(&-0.25), "-0.25");
        assert_eq!(f(&-0.0001), "0");
        assert_eq!(ticks((0.0, 40.0))(&12.5), "12.5");
        assert_eq!(tick(2.5e12, 0), "2.500e12");
    }

    #[test]
    fn time_colour_ends() {
        assert_eq!(time_colour(0.0), RGBColor(68, 1, 84));
        assert_eq!(time_colour(1.0), RGBColor(253, 231, 37));
    }

    /// The demo's lateral error (about 1.3 mm) against a ±0.5 m threshold: the axis spans the
    /// data and zero, 5 % padded (−0.0013 − 0.00013 … 0.0013 + 0.00013 m), not ±0.5 m; an error
    /// of 0.8 m shows the threshold band.
    #[test]
    fn an_error_panel_scales_to_its_data_not_to_its_threshold() {
        let pts: Vec<(f64, f64)> = (0..=100)
            .map(|k| {
                (
                    f64::from(k) * 0.1,
                    0.0013 * (f64::from(k) * 0.2).sin().signum(),
                )
            })
            .collect();
        let panel = |points: &'static [(f64, f64)]| TimePanel {
            caption: String::new(),
            y_desc: "",
            t_range: (0.0, 10.0),
            lines: vec![Line {
                label: String::new(),
                colour: BLACK,
                points,
            }],
            guides: Guide::zero_and_band(0.5),
            shaded: &[],
            lead_lag_fill: false,
            empty_note: None,
        };
        let small: &'static [(f64, f64)] = Box::leak(pts.into_boxed_slice());
        let (y0, y1) = panel(small).y_range();
        assert!(
            (y0 + 0.00143).abs() < 1e-12 && (y1 - 0.00143).abs() < 1e-12,
            "{y0} {y1}"
        );
        let large: &'static [(f64, f64)] =
            Box::leak(vec![(0.0, 0.0), (5.0, 0.8)].into_boxed_slice());
        let (y0, y1) = panel(large).y_range();
        assert!(
            (y0 + 0.04).abs() < 1e-12 && (y1 - 0.84).abs() < 1e-12,
            "{y0} {y1}"
        );
        assert!(y0 < 0.5 && 0.5 < y1, "the +0.5 m threshold is in view");
    }
}
