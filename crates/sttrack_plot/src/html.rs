//! The self-contained offline HTML report (uPlot vendored in `assets/uplot`, inlined).

use crate::RunData;
use crate::spatiotemporal::interp;
use std::fmt::Write as _;
use sttrack::metrics::{ClassShares, Stats, Summary};

static UPLOT_JS: &str = include_str!("../assets/uplot/uPlot.iife.min.js");
static UPLOT_CSS: &str = include_str!("../assets/uplot/uPlot.min.css");
static REPORT_JS: &str = include_str!("report.js");

/// Escapes text for HTML element content and attribute values.
pub(crate) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// A JSON string literal that is safe inside `<script>` (no `</`).
fn js_str(s: &str) -> String {
    serde_json::Value::String(s.to_owned())
        .to_string()
        .replace("</", "<\\/")
        .replace('\u{2028}', "\\u2028")
        .replace('\u{2029}', "\\u2029")
}

/// A JSON number array with `dec` decimals (non-finite values as `null`).
fn arr(values: impl IntoIterator<Item = f64>, dec: usize) -> String {
    let mut s = String::from("[");
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        if v.is_finite() {
            let t = format!("{v:.dec$}");
            // trim trailing zeros for size, deterministically
            let t = if t.contains('.') {
                t.trim_end_matches('0').trim_end_matches('.').to_owned()
            } else {
                t
            };
            s.push_str(if t == "-0" { "0" } else { &t });
        } else {
            s.push_str("null");
        }
    }
    s.push(']');
    s
}

/// Target speed at each judged instant (the actual speed is this plus the speed error).
fn target_speed_at_deviations(run: &RunData) -> Vec<f64> {
    let table: Vec<(f64, f64)> = run.target.samples().iter().map(|s| (s.t, s.v)).collect();
    run.deviations.iter().map(|d| interp(&table, d.t)).collect()
}

fn run_json(run: &RunData) -> String {
    let t0 = run.t0();
    let d = &run.deviations;
    let vt = target_speed_at_deviations(run);
    let mut o = String::from("{");
    let _ = write!(
        o,
        "\"label\":{},\"threshold_m\":{},\"lateral_threshold_m\":{},",
        js_str(&run.label()),
        arr([run.meta.threshold_m], 4).trim_matches(['[', ']']),
        arr([run.meta.lateral_threshold_m], 4).trim_matches(['[', ']']),
    );
    let _ = write!(o, "\"t\":{},", arr(d.iter().map(|x| x.t - t0), 4));
    let _ = write!(o, "\"lead_lag\":{},", arr(d.iter().map(|x| x.lead_lag), 4));
    let _ = write!(o, "\"lateral\":{},", arr(d.iter().map(|x| x.lateral), 4));
    let _ = write!(
        o,
        "\"speed_error\":{},",
        arr(d.iter().map(|x| x.speed_error), 4)
    );
    let _ = write!(
        o,
        "\"heading_error_deg\":{},",
        arr(d.iter().map(|x| x.heading_error.to_degrees()), 3)
    );
    let _ = write!(o, "\"v_target\":{},", arr(vt.iter().copied(), 3));
    let _ = write!(
        o,
        "\"v_actual\":{},",
        arr(vt.iter().zip(d).map(|(v, x)| v + x.speed_error), 3)
    );
    let _ = write!(o, "\"x_target\":{},", arr(d.iter().map(|x| x.x_target), 3));
    let _ = write!(o, "\"y_target\":{},", arr(d.iter().map(|x| x.y_target), 3));
    let _ = write!(o, "\"x\":{},", arr(d.iter().map(|x| x.x), 3));
    let _ = write!(o, "\"y\":{},", arr(d.iter().map(|x| x.y), 3));
    let ts = run.target.samples();
    let acs = run.actual.samples();
    let _ = write!(
        o,
        "\"path_target\":{{\"x\":{},\"y\":{}}},",
        arr(ts.iter().map(|s| s.x), 3),
        arr(ts.iter().map(|s| s.y), 3)
    );
    let _ = write!(
        o,
        "\"path_actual\":{{\"x\":{},\"y\":{}}},",
        arr(acs.iter().map(|s| s.x), 3),
        arr(acs.iter().map(|s| s.y), 3)
    );
    let curves: Vec<String> = run
        .curves
        .iter()
        .map(|&(a, b)| arr([a - t0, b - t0], 3))
        .collect();
    let _ = write!(o, "\"curves\":[{}]", curves.join(","));
    o.push('}');
    o
}

/// One row per (error, run): statistics of the error.
fn stat_rows(
    o: &mut String,
    runs: &[RunData],
    label: &str,
    unit: &str,
    scale: f64,
    pick: fn(&Summary) -> Option<Stats>,
) {
    for r in runs {
        let _ = write!(
            o,
            "<tr><th>{} ({})</th><th>{}</th>",
            esc(label),
            esc(unit),
            esc(&r.label())
        );
        match pick(&r.summary) {
            Some(s) => {
                for v in [s.mean, s.rms, s.p95_abs, s.max_abs, s.min, s.max] {
                    let _ = write!(o, "<td>{:.3}</td>", v * scale);
                }
            }
            None => o.push_str(&"<td>–</td>".repeat(6)),
        }
        o.push_str("</tr>\n");
    }
}

fn share_cell(o: &mut String, c: ClassShares) {
    let _ = write!(o, "<td>{:.1} % ({:.2} s)</td>", 100.0 * c.share, c.time_s);
}

fn summary_table(runs: &[RunData]) -> String {
    let mut o = String::from(
        "<table class=\"summary\" id=\"classes\"><thead><tr><th>run</th><th>judged samples</th><th>judged duration (s)</th>\
         <th>lead</th><th>lag</th><th>on time</th><th>left</th><th>right</th><th>on line</th></tr></thead><tbody>\n",
    );
    for r in runs {
        let s = &r.summary;
        let _ = write!(
            o,
            "<tr><th>{}</th><td>{}</td><td>{:.2}</td>",
            esc(&r.label()),
            s.samples,
            s.duration_s
        );
        for c in [s.lead, s.lag, s.on_time, s.left, s.right, s.on_line] {
            share_cell(&mut o, c);
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</tbody></table>\n<p class=\"note\">Lead: Δp above the threshold; lag: below minus the threshold; left/right likewise for Δn with the lateral threshold. Shares of the judged time.</p>\n");
    o.push_str(
        "<table class=\"summary\" id=\"errors\"><thead><tr><th>error</th><th>run</th><th>mean</th><th>RMS</th>\
         <th>95 % of |·|</th><th>max |·|</th><th>min</th><th>max</th></tr></thead><tbody>\n",
    );
    stat_rows(&mut o, runs, "lead/lag Δp", "m", 1.0, |s| s.lead_lag);
    stat_rows(&mut o, runs, "lateral Δn", "m", 1.0, |s| s.lateral);
    stat_rows(&mut o, runs, "speed error", "m/s", 1.0, |s| s.speed_error);
    stat_rows(
        &mut o,
        runs,
        "heading error",
        "°",
        180.0 / std::f64::consts::PI,
        |s| s.heading_error,
    );
    stat_rows(&mut o, runs, "lead/lag time Δp/v", "s", 1.0, |s| {
        s.lead_lag_time
    });
    stat_rows(&mut o, runs, "cross-track", "m", 1.0, |s| s.cross_track);
    stat_rows(&mut o, runs, "arrival-time error, late +", "s", 1.0, |s| {
        s.arrival_time_error
    });
    o.push_str("</tbody></table>\n");
    for r in runs {
        let l = r.summary.left_out;
        if l.cross_track + l.arrival_time_error > 0 {
            let _ = writeln!(
                o,
                "<p class=\"note left-out\">{}: cross-track left out at {} of {} samples (outside the target's span), arrival time at {} (outside the span, or where the target passed slower than the minimum speed).</p>",
                esc(&r.label()),
                l.cross_track,
                r.summary.samples,
                l.arrival_time_error
            );
        }
    }
    o
}

fn settings_section(runs: &[RunData]) -> String {
    let mut o = String::new();
    for r in runs {
        let m = &r.meta;
        let _ = write!(
            o,
            "<h3>{}</h3>\n<table class=\"settings\"><tbody>\n",
            esc(&r.label())
        );
        let mut rows: Vec<(String, String)> = vec![
            ("scenario".into(), m.scenario.clone()),
            ("controller".into(), m.controller.clone()),
            ("vehicle".into(), m.vehicle.clone()),
            (
                "lead/lag threshold (m)".into(),
                format!("{}", m.threshold_m),
            ),
            (
                "lateral threshold (m)".into(),
                format!("{}", m.lateral_threshold_m),
            ),
            ("target samples".into(), r.target.len().to_string()),
            ("actual samples".into(), r.actual.len().to_string()),
            ("curve stretches".into(), r.curves.len().to_string()),
        ];
        rows.extend(m.settings.iter().cloned());
        for (k, v) in rows {
            let _ = writeln!(o, "<tr><th>{}</th><td>{}</td></tr>", esc(&k), esc(&v));
        }
        o.push_str("</tbody></table>\n");
        if let Some(text) = &m.scenario_text {
            let _ = writeln!(o, "<pre class=\"scenario\">{}</pre>", esc(text));
        }
    }
    o
}

const CSS: &str = r#"
body { font-family: "DejaVu Sans", Verdana, sans-serif; margin: 16px 24px; color: #222; }
h1 { font-size: 22px; } h2 { font-size: 18px; margin-top: 28px; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 13px; }
th, td { border: 1px solid #ddd; padding: 3px 8px; text-align: right; }
th { background: #f4f4f4; text-align: left; font-weight: normal; }
table.settings td { text-align: left; }
pre.scenario { background: #f7f7f7; border: 1px solid #ddd; padding: 8px; font-size: 12px; }
.chart { margin: 8px 0 18px 0; }
#readout { min-height: 40px; margin: 6px 0; position: sticky; top: 0; background: #fff; z-index: 10; }
.note { color: #666; font-size: 13px; }
"#;

/// The self-contained HTML report of one or more runs: summary table (one column per run),
/// interactive time plots (speed, lead/lag, lateral, speed and heading error; drag to zoom,
/// double-click to reset, all synchronised, hovering shows every error of every run at that
/// instant), the path with target and actual, and each run's settings. uPlot and all data are
/// inlined: the file opens from disk with no network. Output is deterministic.
///
/// When its script has drawn every chart, the page sets `<body data-status="ready">` and
/// `data-charts` to the number of charts (6); a script error sets `data-status="error: …"`.
pub fn report_html(runs: &[RunData]) -> String {
    let title = match runs {
        [] => "sttrack report".to_owned(),
        [r] => format!("sttrack report · {}", r.meta.title()),
        _ => format!(
            "sttrack report · comparison of {} runs · {}",
            runs.len(),
            runs.iter()
                .map(RunData::label)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let data: Vec<String> = runs.iter().map(run_json).collect();
    let mut o = String::with_capacity(200_000);
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    let _ = writeln!(o, "<title>{}</title>", esc(&title));
    let _ = writeln!(
        o,
        "<style>\n{UPLOT_CSS}\n</style>\n<style>{CSS}</style>\n</head>"
    );
    o.push_str("<body data-status=\"loading\" data-charts=\"0\">\n");
    let _ = writeln!(o, "<h1>{}</h1>", esc(&title));
    if runs.is_empty() {
        o.push_str("<p class=\"note\">No runs.</p>\n</body>\n</html>\n");
        return o.replace(
            "data-status=\"loading\" data-charts=\"0\"",
            "data-status=\"ready\" data-charts=\"0\"",
        );
    }
    o.push_str("<h2>Summary</h2>\n");
    o.push_str(&summary_table(runs));
    o.push_str("<h2>Time plots</h2>\n<p class=\"note\">Drag to zoom (double-click resets); hover to read every error at an instant. Shaded: curve stretches of the road.</p>\n<div id=\"readout\"></div>\n");
    for id in [
        "chart-speed",
        "chart-leadlag",
        "chart-lateral",
        "chart-speederr",
        "chart-heading",
    ] {
        let _ = writeln!(o, "<div class=\"chart\" id=\"{id}\"></div>");
    }
    o.push_str("<h2>Path</h2>\n<div class=\"chart\"><canvas id=\"path\" width=\"800\" height=\"520\"></canvas></div>\n");
    o.push_str("<h2>Settings</h2>\n");
    o.push_str(&settings_section(runs));
    let _ = writeln!(
        o,
        "<script>\n{}\n</script>",
        UPLOT_JS.replace("</script", "<\\/script")
    );
    let _ = writeln!(
        o,
        "<script>\nvar STTRACK = {{\"runs\":[{}]}};\n</script>",
        data.join(",\n")
    );
    let _ = writeln!(o, "<script>\n{REPORT_JS}\n</script>");
    o.push_str("</body>\n</html>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_are_compact_and_deterministic() {
        assert_eq!(
            arr([1.0, -0.0, 0.12345, f64::NAN, 2.5e3], 3),
            "[1,0,0.123,null,2500]"
        );
        assert_eq!(js_str("a</script>b"), "\"a<\\/script>b\"");
        assert_eq!(esc("<a & 'b'>"), "&lt;a &amp; &#39;b&#39;&gt;");
    }
}
