//! The co-simulation's figures by their SVG structure (elements, attributes, texts; no
//! pixels): the capacity figure as bars at one demand level and as lines over the demands run
//! at several, and the time–space figure's legend naming its marks.

use sttrack_plot::{
    Format, SensitivityLine, TrafficMerge, TrafficTrack, capacity_figure, traffic_time_space,
};

/// The first colours of the figures' run palette (`run_colour(0..3)`), as SVG writes them.
const PALETTE: [&str; 3] = ["#1F77B4", "#D62728", "#2CA02C"];

fn svg(bytes: Vec<u8>) -> String {
    String::from_utf8(bytes).unwrap()
}

fn num(n: roxmltree::Node<'_, '_>, attr: &str) -> f64 {
    n.attribute(attr).unwrap().parse().unwrap()
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<(f64, f64, String)> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            (
                num(n, "x"),
                num(n, "y"),
                n.text().unwrap_or("").trim().to_owned(),
            )
        })
        .collect()
}

fn polyline_points(n: roxmltree::Node<'_, '_>) -> Vec<(f64, f64)> {
    n.attribute("points")
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

fn line(label: &str, points: &[(f64, f64)]) -> SensitivityLine {
    SensitivityLine {
        label: label.into(),
        points: points.to_vec(),
    }
}

/// One demand level (1500 + 400 veh/h), three strategies at the chapter table's throughputs:
/// one bar each, on a common baseline, heights in proportion to the throughputs (the y axis
/// starts at 0), the strategies named, no line and no axis of a single demand ±0.5 veh/h.
#[test]
fn capacity_at_one_demand_is_a_bar_per_strategy_from_zero() {
    let q = [1900.0, 1853.0, 1777.0];
    let names = ["sumo", "paper", "mpc"];
    let lines: Vec<SensitivityLine> = names
        .iter()
        .zip(q)
        .map(|(n, q)| line(n, &[(1900.0, q)]))
        .collect();
    let text = svg(capacity_figure(&lines, Format::Svg).unwrap());
    let doc = roxmltree::Document::parse(&text).unwrap();
    let bars: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect"))
        .filter(|n| n.attribute("fill").is_some_and(|f| PALETTE.contains(&f)))
        .collect();
    assert_eq!(bars.len(), 3, "one bar per strategy");
    for (b, colour) in bars.iter().zip(PALETTE) {
        assert_eq!(
            b.attribute("fill"),
            Some(colour),
            "bars in the strategies' order"
        );
    }
    let bottom = |b: &roxmltree::Node<'_, '_>| num(*b, "y") + num(*b, "height");
    let (h0, b0) = (num(bars[0], "height"), bottom(&bars[0]));
    for (b, qi) in bars.iter().zip(q) {
        assert!((bottom(b) - b0).abs() <= 1.0, "a common baseline");
        // pixel heights are whole pixels: the ratio to within one pixel of the tallest bar
        assert!(
            (num(*b, "height") / h0 - qi / q[0]).abs() <= 1.0 / h0,
            "height {} against {h0} for {qi} veh/h",
            num(*b, "height")
        );
        assert!((num(*b, "width") - num(bars[0], "width")).abs() <= 1.0);
    }
    assert!(num(bars[0], "x") < num(bars[1], "x") && num(bars[1], "x") < num(bars[2], "x"));
    let labels = labels(&doc);
    for n in names {
        assert!(labels.iter().any(|l| l == n), "{n} named: {labels:?}");
    }
    for v in ["1900", "1853", "1777"] {
        assert!(
            labels.iter().any(|l| l == v),
            "value {v} above its bar: {labels:?}"
        );
    }
    assert!(
        labels
            .iter()
            .any(|l| l.contains("at a demand of 1900 veh/h")),
        "{labels:?}"
    );
    assert!(
        !labels
            .iter()
            .any(|l| l.contains("1899.5") || l.contains("1900.5"))
    );
    // no data line: every polyline is grey (the demand's dashes), none in a strategy's colour
    assert!(
        doc.descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .all(|n| n.attribute("stroke").is_none_or(|s| !PALETTE.contains(&s)))
    );
}

/// Three demand levels: one line per strategy through its three points in ascending demand,
/// and an x axis over the demands run (1250–2550 veh/h, padded by 5 %: 1185–2615), not from 0.
#[test]
fn capacity_at_several_demands_is_a_line_per_strategy_over_the_demands_run() {
    let lines = [
        line(
            "sumo",
            &[(2550.0, 2496.0), (1250.0, 1321.0), (1900.0, 1900.0)],
        ),
        line(
            "paper",
            &[(1250.0, 1309.0), (1900.0, 1853.0), (2550.0, 2243.0)],
        ),
    ];
    let text = svg(capacity_figure(&lines, Format::Svg).unwrap());
    let doc = roxmltree::Document::parse(&text).unwrap();
    for colour in &PALETTE[..2] {
        // the strategy's line and its two-point legend icon
        let mut l: Vec<Vec<(f64, f64)>> = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(colour))
            .map(polyline_points)
            .collect();
        l.sort_by_key(Vec::len);
        assert_eq!(
            l.iter().map(Vec::len).collect::<Vec<_>>(),
            [2, 3],
            "{colour}: {l:?}"
        );
        let p = &l[1];
        assert!(
            p[0].0 < p[1].0 && p[1].0 < p[2].0,
            "ascending demand: {p:?}"
        );
    }
    assert!(
        !doc.descendants()
            .any(|n| n.has_tag_name("rect")
                && n.attribute("fill").is_some_and(|f| PALETTE.contains(&f))),
        "no bars"
    );
    // the x tick labels: the numeric texts that share one baseline below the plot
    let numeric: Vec<(f64, f64)> = texts(&doc)
        .into_iter()
        .filter_map(|(_, y, t)| t.parse::<f64>().ok().map(|v| (y, v)))
        .collect();
    let bottom = numeric.iter().map(|p| p.0).fold(f64::MIN, f64::max);
    let x_ticks: Vec<f64> = numeric
        .iter()
        .filter(|p| (p.0 - bottom).abs() < 0.5)
        .map(|p| p.1)
        .collect();
    assert!(x_ticks.len() >= 3, "{x_ticks:?}");
    assert!(
        x_ticks.iter().all(|&v| (1185.0..=2615.0).contains(&v)),
        "{x_ticks:?}"
    );
    let (lo, hi) = x_ticks
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(lo <= 1400.0 && hi >= 2400.0, "{x_ticks:?}");
    assert!(labels(&doc).iter().any(|l| l == "demand (all served)"));
    assert!(capacity_figure(&[line("x", &[(f64::NAN, 1.0)])], Format::Svg).is_err());
}

fn track(id: &str, ramp: bool, s0: f64) -> TrafficTrack {
    TrafficTrack {
        id: id.into(),
        ramp,
        connected: true,
        samples: (0..=100)
            .map(|i| (f64::from(i) * 0.1, s0 + 2.5 * f64::from(i)))
            .collect(),
    }
}

fn time_space(merges: &[TrafficMerge]) -> String {
    svg(traffic_time_space(
        &[track("m1", false, 100.0), track("r1", true, 80.0)],
        merges,
        250.0,
        "test",
        Format::Svg,
    )
    .unwrap())
}

fn labels(doc: &roxmltree::Document<'_>) -> Vec<String> {
    texts(doc).into_iter().map(|t| t.2).collect()
}

const PLANNED: &str = "merge planned by the coordinator (at its lane change)";
const UNPLANNED: &str = "merge not planned by the coordinator (SUMO's lane change)";

/// The legend names the merge marks the figure holds: a planned merge is a filled black
/// diamond, an unplanned one an outlined (white) diamond, each with its legend entry, and no
/// entry for a kind of mark the figure does not hold.
#[test]
fn time_space_legend_explains_its_merge_marks() {
    let planned = TrafficMerge {
        t_s: 6.0,
        s_m: 230.0,
        coordinated: true,
    };
    let unplanned = TrafficMerge {
        coordinated: false,
        t_s: 8.0,
        ..planned
    };
    let black_polygons = |doc: &roxmltree::Document<'_>| {
        doc.descendants()
            .filter(|n| n.has_tag_name("polygon") && n.attribute("fill") == Some("#000000"))
            .count()
    };
    let text = time_space(&[planned, unplanned]);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let l = labels(&doc);
    for want in [
        "merge station",
        "mainline connected",
        "ramp connected",
        PLANNED,
        UNPLANNED,
    ] {
        assert!(l.iter().any(|x| x == want), "{want}: {l:?}");
    }
    // the planned merge and its legend icon
    assert_eq!(black_polygons(&doc), 2);
    // the unplanned one and its icon: a closed black outline of five points
    let outlines = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#000000"))
        .filter(|n| {
            let p = polyline_points(*n);
            p.len() == 5 && p[0] == p[4]
        })
        .count();
    assert_eq!(outlines, 2);
    let text = time_space(&[planned]);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let l = labels(&doc);
    assert!(l.iter().any(|x| x == PLANNED));
    assert!(!l.iter().any(|x| x == UNPLANNED), "{l:?}");
    assert_eq!(black_polygons(&doc), 2);
    let text = time_space(&[]);
    let l = labels(&roxmltree::Document::parse(&text).unwrap());
    assert!(!l.iter().any(|x| x == PLANNED || x == UNPLANNED));
}
