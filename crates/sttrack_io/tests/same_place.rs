//! The same-place errors (cross-track, arrival time) where they are defined, and the names of
//! what was judged, on NGSIM US-101 vehicles of CommonRoad's `USA_US101-4_1_T-1.xml`: obstacle
//! 427 stands still from 5.9 s to 8.9 s; 442 drives up behind it and stops close behind. The
//! expected figures were read off the XML by hand (the 0.1 s steps) or computed from its states
//! by a separate script (a Python projection onto every segment of the target's polyline, with
//! the span rule of `sttrack::judgement`).

use std::path::{Path, PathBuf};
use sttrack::judgement::JudgementSettings;
use sttrack_io::evaluation::{FileEvaluation, InputOptions, evaluate_inputs, report_to_json};

fn fx(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/commonroad")
        .join(name)
}

const US101_4_1: &str = "USA_US101-4_1_T-1.xml";

/// Obstacle `actual` judged against obstacle `target` of the same scenario.
fn judged(target: &str, actual: &str) -> FileEvaluation {
    let f = fx(US101_4_1);
    let opts = InputOptions {
        target_obstacle: Some(target.into()),
        actual_obstacle: Some(actual.into()),
        ..InputOptions::default()
    };
    evaluate_inputs(&f, &f, &opts, &JudgementSettings::default()).unwrap()
}

/// Obstacle 427 against itself: every error is 0 where defined. Its arrival time is left out
/// at the 41 samples where the target passes slower than the 0.5 m/s `min_speed_mps` (the two
/// 0.1 s steps through the sample under 0.1 m together): 4.0–4.3 s (steps of 0.020, 0.019 and
/// 0.009 m ending at 4.1, 4.2, 4.3 s) and 5.6–9.2 s (the stop from 5.9 s to 8.9 s, with
/// creeping steps of 0.032–0.018 m before it and jitter of 0.010–0.049 m after; at 5.5 and
/// 9.3 s the step on the far side is long enough). Before
/// the rule the standing samples gave arrival-time errors up to 2.9 s (8.8 s − 5.9 s).
#[test]
fn a_standing_obstacle_against_itself_has_no_arrival_time_while_it_stands() {
    let e = judged("427", "427");
    let d = &e.evaluation.deviations;
    assert_eq!(d.len(), 101);
    let mut left_out = Vec::new();
    for r in d {
        assert_eq!((r.lead_lag, r.lateral), (0.0, 0.0), "{}", r.t);
        assert_eq!(r.cross_track, Some(0.0), "{}", r.t);
        match r.arrival_time_error {
            Some(a) => assert!(a.abs() < 1e-9, "{} {a}", r.t),
            None => left_out.push((r.t * 10.0).round() / 10.0),
        }
    }
    let expected: Vec<f64> = [40, 41, 42, 43]
        .into_iter()
        .chain(56..=92)
        .map(|k| f64::from(k) / 10.0)
        .collect();
    assert_eq!(left_out, expected);
    let s = &e.report.summary;
    assert_eq!(s.left_out.arrival_time_error, 41);
    assert_eq!(s.left_out.cross_track, 0);
    let a = s.arrival_time_error.unwrap();
    assert_eq!(a.count, 60); // 101 − 41
    assert!(a.max_abs < 1e-9, "{}", a.max_abs);
}

/// Obstacle 442 judged against 427 (the US-101 pair): 442 starts 12.38 m behind 427's
/// first point, which is what the cross-track error was for the first 6.2 s before the rule.
/// Now the 62 samples 0.0–6.1 s, before the start of 427's path, have no cross-track; the
/// other 39 lie within it, and the largest |cross-track| among them is 0.7827 m at 6.3 s
/// (separate script), where the same-time distance |PP′| is 9.24 m. Wherever it is defined
/// the cross-track can be no larger than |PP′|: the target's position at the same time is a
/// point of its path, and the foot is the nearest one.
#[test]
fn cross_track_is_defined_within_the_targets_span_only() {
    let e = judged("427", "442");
    let d = &e.evaluation.deviations;
    assert_eq!(d.len(), 101);
    let outside: Vec<&sttrack::judgement::Deviation> =
        d.iter().filter(|r| r.cross_track.is_none()).collect();
    assert_eq!(outside.len(), 62);
    assert!(
        outside
            .iter()
            .all(|r| r.t < 6.15 && r.arrival_time_error.is_none())
    );
    for r in d {
        if let Some(c) = r.cross_track {
            let pp = (r.x - r.x_target).hypot(r.y - r.y_target);
            assert!(c.abs() <= pp + 1e-12, "{}: {c} > {pp}", r.t);
        }
    }
    let s = &e.report.summary;
    assert_eq!(s.left_out.cross_track, 62);
    let ct = s.cross_track.unwrap();
    assert_eq!(ct.count, 39);
    assert!((ct.max_abs - 0.7827).abs() < 5e-5, "{}", ct.max_abs);
    // the same-time lateral error is defined everywhere: its 1.75 m is unchanged
    let lat = s.lateral.unwrap();
    assert_eq!(lat.count, 101);
    assert!((lat.max_abs - 1.7531).abs() < 5e-5, "{}", lat.max_abs);
}

/// `summary.json` names the obstacles, and the title names them with the file once.
#[test]
fn the_report_names_the_obstacles() {
    let e = judged("427", "442");
    let r = &e.report;
    assert_eq!(r.target_selection.as_deref(), Some("obstacle 427"));
    assert_eq!(r.actual_selection.as_deref(), Some("obstacle 442"));
    assert_eq!(
        r.title(),
        "USA_US101-4_1_T-1.xml obstacle 442 vs obstacle 427"
    );
    assert!(
        r.target_description()
            .ends_with("USA_US101-4_1_T-1.xml obstacle 427")
    );
    let json = report_to_json(r);
    assert!(
        json.contains("\"target_selection\": \"obstacle 427\""),
        "{json}"
    );
    assert!(
        json.contains("\"actual_selection\": \"obstacle 442\""),
        "{json}"
    );
    assert!(json.contains("\"left_out\": {"), "{json}");
}

/// An MCAP log names the topic read, the default one too; a CSV file holds one trajectory.
#[test]
fn an_mcap_input_names_its_topic() {
    use sttrack_io::trajectory_csv::CsvOptions;
    use sttrack_io::trajectory_file::{Source, read_input};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/comma2k19");
    let log = dir.join("comma2k19_segment40_odom_fix.mcap");
    let (src, csv) = (Source::default(), CsvOptions::default());
    let odom = read_input(&log, &src, &csv).unwrap();
    assert_eq!(odom.selection.as_deref(), Some("topic /odom"));
    let csv_file = read_input(&dir.join("global_pose.csv"), &src, &csv).unwrap();
    assert_eq!(csv_file.selection, None);
}
