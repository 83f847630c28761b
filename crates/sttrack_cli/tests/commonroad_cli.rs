//! CommonRoad scenarios through the CLI: `evaluate` on obstacles, `alignment info`,
//! `alignment stakeout --lanelet / --route`. Expected values computed by hand from the XML
//! (see crates/sttrack_io/tests/commonroad_real.rs).

use assert_cmd::Command;
use std::path::PathBuf;

fn fx(p: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/commonroad")
        .join(p)
        .display()
        .to_string()
}

fn sttrack() -> Command {
    Command::cargo_bin("sttrack").unwrap()
}

const US101: &str = "USA_US101-3_3_T-1.xml";
const PEACH: &str = "USA_Peach-4_8_T-1.xml";

#[test]
fn evaluate_one_obstacle_against_another() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    sttrack()
        .args(["-q", "evaluate", "--no-plots", "--target", &fx(US101)])
        .args(["--target-obstacle", "363", "--actual", &fx(US101)])
        .args(["--actual-obstacle", "376", "--out"])
        .arg(&out)
        .assert()
        .success();
    let errors = std::fs::read_to_string(out.join("errors.csv")).unwrap();
    let rows: Vec<&str> = errors.lines().skip(1).collect();
    assert_eq!(rows.len(), 32);
    let first: Vec<f64> = rows[0]
        .split(',')
        .take(9)
        .map(|c| c.parse().unwrap())
        .collect();
    // t=0: 376 at (9.4490, -7.8129) behind 363 at (20.3796, -18.5216) heading -0.7727:
    // (dx, dy)·(cos ψ, sin ψ) = -15.30205, (dx, dy)·(-sin ψ, cos ψ) = 0.03740
    assert_eq!(first[0], 0.0);
    assert!((first[5] + 15.302_054_5).abs() < 1e-6, "{}", rows[0]);
    assert!((first[6] - 0.037_398_8).abs() < 1e-6, "{}", rows[0]);
    assert!((first[7] + 1.3801).abs() < 1e-9, "{}", rows[0]);
    assert!((first[8] - 0.0582).abs() < 1e-9, "{}", rows[0]);
}

/// `summary.json`, the figures and the report say which obstacles were judged, not only the
/// file (once, as both come from it): "USA_US101-4_1_T-1.xml obstacle 442 vs obstacle 427".
/// The printed table says how many samples the same-place errors leave out (62 before 427's
/// first point, see crates/sttrack_io/tests/same_place.rs).
#[test]
fn evaluate_names_the_obstacles_it_judged() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let f = fx("USA_US101-4_1_T-1.xml");
    let a = sttrack()
        .args(["evaluate", "--target", &f, "--target-obstacle", "427"])
        .args(["--actual", &f, "--actual-obstacle", "442", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    assert!(
        stdout.contains(
            "left out: cross-track at 62 samples (outside the target's span), arrival time at 62"
        ),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["target"], f.as_str());
    assert_eq!(summary["target_selection"], "obstacle 427");
    assert_eq!(summary["actual_selection"], "obstacle 442");
    assert_eq!(summary["summary"]["left_out"]["cross_track"], 62);
    let title = "USA_US101-4_1_T-1.xml obstacle 442 vs obstacle 427";
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains(&format!("<title>sttrack report · {title}</title>")));
    assert!(
        html.contains(&format!("{f} obstacle 427")),
        "target row of the settings"
    );
    assert!(html.contains("cross-track left out at 62 of 101 samples"));
    let svg = std::fs::read_to_string(out.join("run.svg")).unwrap();
    assert!(svg.contains(title), "run.svg title");
}

#[test]
fn evaluate_needs_an_obstacle_and_names_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let a = sttrack()
        .args([
            "evaluate",
            "--target",
            &fx(PEACH),
            "--actual",
            &fx(PEACH),
            "--out",
        ])
        .arg(&out)
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("a CommonRoad scenario: choose an obstacle with --target-obstacle ID (dynamic obstacles: 507, 512, 520, 560, 564, 566, 569, 601, 605)"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn info_lists_lanelets_and_obstacles() {
    let a = sttrack()
        .args(["alignment", "info", &fx(US101)])
        .assert()
        .success();
    let out = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(
        out.contains(
            "CommonRoad 2018b USA_US101-3_3_T-1, time step 0.1 s, 12 lanelets, 12 obstacles"
        ),
        "{out}"
    );
    assert!(
        out.contains(
            "lanelet 31: length 175.360 m, predecessors -, successors 29, left -, right 33\n"
        ),
        "{out}"
    );
    assert!(
        out.contains("obstacle 363 dynamic car: t 0..3.1 s, 32 samples\n"),
        "{out}"
    );
    let a = sttrack()
        .args(["alignment", "info", &fx(PEACH)])
        .assert()
        .success();
    let out = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(
        out.contains("lanelet 43349: length 54.973 m, predecessors -, successors 43590, left 43341(opposite), right 43208, type urban\n"),
        "{out}"
    );
    assert!(
        out.contains("obstacle 507 dynamic car: t 0..0.2 s, 3 samples\n"),
        "{out}"
    );
}

#[test]
fn stakeout_lanelet_and_route() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("l.csv");
    sttrack()
        .args([
            "-q",
            "alignment",
            "stakeout",
            &fx(US101),
            "--lanelet",
            "29",
            "--step",
            "5m",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let first: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    // lanelet 29 starts where 31 ends: centre (85.85935, -74.93515)
    assert_eq!(first[0], 0.0);
    assert!(
        (first[1] - 85.85935).abs() < 0.02 && (first[2] + 74.93515).abs() < 0.02,
        "{first:?}"
    );
    let a = sttrack()
        .args([
            "alignment",
            "stakeout",
            &fx(PEACH),
            "--route",
            "43349",
            "--step",
            "10m",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.starts_with(
            "lanelet 43349: 54.973 m\n  -> 43590 (gap 0.0000 m)\nlanelet 43590: 10.990 m\n"
        ),
        "{err}"
    );
    assert!(
        err.contains("route ends: lanelet 43486 has no successor\n"),
        "{err}"
    );
}

/// `plan --recorded X.xml --obstacle ID`: an obstacle's trajectory as the target, as written.
#[test]
fn plan_from_a_commonroad_obstacle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("target.csv");
    sttrack()
        .args([
            "plan",
            "--recorded",
            &fx(US101),
            "--obstacle",
            "363",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 33); // header + 32 states
    // the first state's position as written in the XML
    assert!(rows[1].starts_with("0,20.3796,"), "{}", rows[1]);
    // without --obstacle: one line listing the obstacles, no output
    let out2 = dir.path().join("none.csv");
    let a = sttrack()
        .args(["plan", "--recorded", &fx(US101), "--out"])
        .arg(&out2)
        .assert()
        .failure();
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("choose an obstacle") && err.contains("363"),
        "{err}"
    );
    assert!(!out2.exists());
}
