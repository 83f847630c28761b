//! `sttrack evaluate` run as a binary in a temporary directory, on the real fixtures.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn fixture(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures")
        .join(p)
}

fn sttrack() -> Command {
    Command::cargo_bin("sttrack").unwrap()
}

#[test]
fn comma2k19_gnss_against_fused_pose() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let assert = sttrack()
        .current_dir(tmp.path())
        .args(["evaluate", "--target"])
        .arg(fixture("comma2k19/global_pose.csv"))
        .arg("--actual")
        .arg(fixture("comma2k19/gnss_ublox.csv"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("evaluated 579 of 579 actual samples (0 skipped"),
        "{stdout}"
    );
    assert!(
        stdout.contains("lead/lag                 m    -2.4411    -0.6604    -1.3936"),
        "{stdout}"
    );
    let errors = std::fs::read_to_string(out.join("errors.csv")).unwrap();
    let mut lines = errors.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,x_target,y_target,x,y,lead_lag,lateral,speed_error,heading_error,lead_lag_time,cross_track,arrival_time_error,longitudinal_class,lateral_class"
    );
    assert_eq!(lines.count(), 579);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["format"], "sttrack-summary/1");
    assert_eq!(summary["epoch_s"], "46408.547498000");
    let ll = &summary["summary"]["lead_lag"];
    assert!((ll["mean"].as_f64().unwrap() + 1.3936).abs() < 1e-4);
    assert!(summary["summary"]["lag"]["share"].as_f64().unwrap() > 0.999);
}

#[test]
fn apollo_against_itself_is_all_zero_and_deterministic() {
    let tmp = tempfile::tempdir().unwrap();
    let f = fixture("apollo_garage_rtk/garage_offset.csv");
    for run in ["a", "b"] {
        sttrack()
            .current_dir(tmp.path())
            .args(["-q", "evaluate", "--target"])
            .arg(&f)
            .arg("--actual")
            .arg(&f)
            .args(["--out", run])
            .assert()
            .success()
            .stdout("");
    }
    let a = std::fs::read(tmp.path().join("a/errors.csv")).unwrap();
    let b = std::fs::read(tmp.path().join("b/errors.csv")).unwrap();
    assert_eq!(a, b);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("a/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["summary"]["samples"], 2082);
    assert_eq!(s["summary"]["lead_lag"]["max_abs"], 0.0);
    assert_eq!(s["summary"]["on_time"]["share"], 1.0);
}

#[test]
fn tartu_waypoints_with_degrees_and_time_from_speed() {
    let tmp = tempfile::tempdir().unwrap();
    let f = fixture("autoware_mini_tartu/waypoints_erm_utm_1m.csv");
    sttrack()
        .current_dir(tmp.path())
        .args([
            "evaluate",
            "--heading-unit",
            "deg",
            "--time-from-speed",
            "0.5m/s",
            "--target",
        ])
        .arg(&f)
        .arg("--actual")
        .arg(&f)
        .args(["--out", "run"])
        .assert()
        .success();
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("run/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(s["summary"]["samples"], 716);
    assert_eq!(s["summary"]["heading_error"]["max_abs"], 0.0);
}

/// Runs evaluate on bad input and checks: non-zero exit, one-line message containing `expect`,
/// no output directory.
fn rejects(target: &str, actual: &str, expect: &str) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("target.csv"), target).unwrap();
    std::fs::write(tmp.path().join("actual.csv"), actual).unwrap();
    let out = sttrack()
        .current_dir(tmp.path())
        .args([
            "evaluate",
            "--target",
            "target.csv",
            "--actual",
            "actual.csv",
            "--out",
            "out",
        ])
        .assert()
        .failure()
        .get_output()
        .clone();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(expect), "expected `{expect}` in: {stderr}");
    assert!(!tmp.path().join("out").exists(), "no output on bad input");
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 2, "{leftovers:?}");
}

const OK: &str = "t,x,y,v,heading\n0,0,0,1,0\n1,1,0,1,0\n2,2,0,1,0\n";

#[test]
fn bad_input_is_one_line_and_writes_nothing() {
    rejects(
        OK,
        "t,x,y,v,heading\n0,0,0,1,0\n1,zz,0,1,0\n",
        "actual.csv: line 3, column `x`: `zz` is not a finite number",
    );
    rejects(
        OK,
        "t,x,y,v,heading\n0,0,0,1,0\n1,inf,0,1,0\n",
        "line 3, column `x`: `inf` is not a finite number",
    );
    rejects(
        "t,x,v\n0,0,1\n1,1,1\n",
        OK,
        "target.csv: no y (north) column",
    );
    rejects(
        OK,
        "t,x,y\n0,0,0\n2,0,0\n1,0,0\n",
        "actual.csv: line 4: sample 2: time 1 s does not increase after 2 s",
    );
    rejects(
        OK,
        "t,x,y\n0,0,0\n0,0,0\n",
        "actual.csv: line 3: sample 1: time 0 s does not increase",
    );
    rejects(OK, "t,x,y\n10,0,0\n11,1,0\n", "no time overlap");
    rejects("", OK, "target.csv: no data rows");
    rejects(OK, "t,x,y\n", "actual.csv: no data rows");
}

#[test]
fn missing_file_is_reported_once() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sttrack()
        .current_dir(tmp.path())
        .args([
            "evaluate", "--target", "nope.csv", "--actual", "nope.csv", "--out", "o",
        ])
        .assert()
        .failure()
        .get_output()
        .clone();
    assert_eq!(
        String::from_utf8(out.stderr).unwrap(),
        "error: reading the target: nope.csv: No such file or directory (os error 2)\n"
    );
}

#[test]
fn ros2_mcap_log_odometry_against_fixes() {
    let tmp = tempfile::tempdir().unwrap();
    let log = fixture("comma2k19/comma2k19_segment40_odom_fix.mcap");
    // without the odometry frame's geodetic origin the fixes cannot be placed
    let out = sttrack()
        .current_dir(tmp.path())
        .args([
            "evaluate",
            "--actual-topic",
            "/gps/fix",
            "--out",
            "o",
            "--target",
        ])
        .arg(&log)
        .arg("--actual")
        .arg(&log)
        .assert()
        .failure()
        .get_output()
        .clone();
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("give --origin LAT,LON[,H]")
    );
    assert!(!tmp.path().join("o").exists());
    let out = sttrack()
        .current_dir(tmp.path())
        .args([
            "evaluate",
            "--actual-topic",
            "/gps/fix",
            "--origin",
            "37.721000009,-122.472299089,31.639247387",
        ])
        .args(["--out", "o", "--target"])
        .arg(&log)
        .arg("--actual")
        .arg(&log)
        .assert()
        .success()
        .get_output()
        .clone();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("evaluated 579 of 579"), "{stdout}");
    assert!(
        stdout.contains("lead/lag                 m    -2.4400    -0.6573    -1.3915"),
        "{stdout}"
    );
}
