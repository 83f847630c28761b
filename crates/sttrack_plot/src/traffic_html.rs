//! The static HTML report of a co-simulation: its figures, key figures and tables.

use crate::html::esc;
use std::fmt::Write as _;

/// One row of a traffic report's key-figures table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fact<'a> {
    /// Group heading; a heading row is drawn where it changes.
    pub group: &'a str,
    /// What the figure is.
    pub name: &'a str,
    /// Its value, already rounded for reading.
    pub value: &'a str,
    /// Its unit (empty for counts and text).
    pub unit: &'a str,
}

/// What a traffic report shows.
#[derive(Debug, Clone, Copy)]
pub struct TrafficReport<'a> {
    /// Page title.
    pub title: &'a str,
    /// Key figures, in order (shown below the figure as a table of name, value and unit).
    pub facts: &'a [Fact<'a>],
    /// The time–space figure as SVG ([`crate::traffic_time_space`]), inlined.
    pub figure_svg: &'a str,
    /// Tables as (caption, CSV text with a header line); at most 500 rows each are shown.
    pub tables: &'a [(&'a str, &'a str)],
}

/// Rows of a table shown in the report.
const MAX_ROWS: usize = 500;

/// The self-contained, script-free HTML page of a co-simulation (deterministic output): the
/// title, the time–space figure, the key figures (name, value, unit; a heading row per group),
/// then the tables.
///
/// ```
/// use sttrack_plot::Fact;
/// let facts = [
///     Fact { group: "Safety", name: "collisions", value: "0", unit: "" },
///     Fact { group: "Safety", name: "TTC (SSM), smallest", value: "1.42", unit: "s" },
/// ];
/// let html = sttrack_plot::traffic_report_html(&sttrack_plot::TrafficReport {
///     title: "merge cosim", facts: &facts, figure_svg: "<svg></svg>",
///     tables: &[("merges", "id,t_s\nr1,13.95\n")],
/// });
/// assert!(html.contains("<tr><th colspan=\"3\">Safety</th></tr>\n<tr><td>collisions</td><td>0</td><td></td></tr>"));
/// assert!(html.contains("<tr><td>TTC (SSM), smallest</td><td>1.42</td><td>s</td></tr>"));
/// assert!(html.find("<svg").unwrap() < html.find("Key figures").unwrap());
/// assert!(html.contains("<td>r1</td><td>13.95</td>"));
/// ```
pub fn traffic_report_html(r: &TrafficReport<'_>) -> String {
    let mut o = String::with_capacity(64 * 1024 + r.figure_svg.len());
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    let _ = writeln!(o, "<title>{}</title>", esc(r.title));
    o.push_str("<style>body{font-family:'DejaVu Sans',sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}th{background:#f0f0f0}td:first-child{text-align:left}table.facts td:last-child{text-align:left}table.facts th{text-align:left}svg{max-width:100%;height:auto}.note{color:#666}</style>\n</head>\n<body>\n");
    let _ = writeln!(o, "<h1>{}</h1>", esc(r.title));
    o.push_str("<h2>Time–space figure</h2>\n");
    o.push_str(r.figure_svg);
    o.push_str("\n<h2>Key figures</h2>\n<table class=\"facts\">\n");
    o.push_str("<tr><th>figure</th><th>value</th><th>unit</th></tr>\n");
    let mut group = None;
    for f in r.facts {
        if group != Some(f.group) {
            group = Some(f.group);
            let _ = writeln!(o, "<tr><th colspan=\"3\">{}</th></tr>", esc(f.group));
        }
        let _ = writeln!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(f.name),
            esc(f.value),
            esc(f.unit)
        );
    }
    o.push_str("</table>\n");
    for (caption, csv) in r.tables {
        let _ = writeln!(o, "<h2>{}</h2>", esc(caption));
        table(&mut o, csv);
    }
    o.push_str("</body>\n</html>\n");
    o
}

/// A CSV text as an HTML table (header row, then at most [`MAX_ROWS`] rows).
fn table(o: &mut String, csv: &str) {
    let mut lines = csv.lines();
    let Some(head) = lines.next() else {
        o.push_str("<p class=\"note\">(empty)</p>\n");
        return;
    };
    o.push_str("<table>\n<tr>");
    for h in head.split(',') {
        let _ = write!(o, "<th>{}</th>", esc(h));
    }
    o.push_str("</tr>\n");
    let rows: Vec<&str> = lines.collect();
    for row in rows.iter().take(MAX_ROWS) {
        o.push_str("<tr>");
        for c in row.split(',') {
            let _ = write!(o, "<td>{}</td>", esc(c));
        }
        o.push_str("</tr>\n");
    }
    o.push_str("</table>\n");
    if rows.len() > MAX_ROWS {
        let _ = writeln!(
            o,
            "<p class=\"note\">{} more rows in the CSV file.</p>",
            rows.len() - MAX_ROWS
        );
    }
}
