//! Heading units of recorded CSV files (issue 31 item 2), on Autoware Mini's Tartu waypoints
//! (`x,y,z,yaw,velocity,…`, `yaw` in degrees, −179.88…178.52, no time column): the unit is
//! taken as degrees because the values leave ±2π, said on stderr and in summary.json /
//! run.json, and `--heading-unit rad|deg` chooses it on `plan`, `simulate` and `evaluate`.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn tartu() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/autoware_mini_tartu/waypoints_erm_utm_1m.csv")
        .display()
        .to_string()
}

fn sttrack(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("sttrack").unwrap();
    c.current_dir(dir);
    c
}

/// The `yaw` column of the file (degrees), row by row.
fn yaw_deg() -> Vec<f64> {
    let text = std::fs::read_to_string(tartu()).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect()
}

/// Column `col` of a CSV written by sttrack.
fn column(path: &Path, col: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let i = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == col)
        .unwrap();
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

fn wrap_pi(a: f64) -> f64 {
    let w = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + std::f64::consts::TAU
    } else {
        w
    }
}

/// Largest difference of two angles, rad (wrapped).
fn max_angle_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| wrap_pi(x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn plan_recorded_takes_degrees_beyond_two_pi_and_says_so() {
    let t = tempfile::tempdir().unwrap();
    let out = sttrack(t.path())
        .args([
            "plan",
            "--recorded",
            &tartu(),
            "--time-from-speed",
            "0.5m/s",
        ])
        .args(["--out", "deg.csv"])
        .assert()
        .success()
        .get_output()
        .clone();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains(
            "note: recorded target: heading column `yaw` read in degrees: its values reach 179.88, beyond ±2π (--heading-unit rad|deg chooses)"
        ),
        "{stderr}"
    );
    // the target's heading is the file's yaw in degrees, as radians
    let want: Vec<f64> = yaw_deg().iter().map(|d| d.to_radians()).collect();
    let got = column(&t.path().join("deg.csv"), "heading");
    assert!(max_angle_diff(&got, &want) < 1e-9);
    // --heading-unit rad reads the numbers as radians (wrapped): no note, other headings
    let out = sttrack(t.path())
        .args([
            "plan",
            "--recorded",
            &tartu(),
            "--time-from-speed",
            "0.5m/s",
        ])
        .args(["--heading-unit", "rad", "--out", "rad.csv"])
        .assert()
        .success()
        .get_output()
        .clone();
    assert!(
        !String::from_utf8(out.stderr)
            .unwrap()
            .contains("heading column")
    );
    let got = column(&t.path().join("rad.csv"), "heading");
    assert!(max_angle_diff(&got, &yaw_deg()) < 1e-9);
    // and `deg` is taken as given
    sttrack(t.path())
        .args([
            "-q",
            "plan",
            "--recorded",
            &tartu(),
            "--time-from-speed",
            "0.5m/s",
        ])
        .args(["--heading-unit", "deg", "--out", "deg2.csv"])
        .assert()
        .success();
    assert_eq!(
        std::fs::read(t.path().join("deg.csv")).unwrap(),
        std::fs::read(t.path().join("deg2.csv")).unwrap()
    );
}

/// `simulate` of a scenario whose `[target] recorded` is the waypoint file: run.json and
/// summary.json say which unit was taken and why; `--heading-unit` sets it.
#[test]
fn simulate_records_the_heading_unit_in_run_json() {
    let t = tempfile::tempdir().unwrap();
    std::fs::write(
        t.path().join("tartu.toml"),
        format!(
            "[target]\nrecorded = {:?}\ntime_from_speed = 0.5\n\n[road]\nfile = {:?}\n",
            tartu(),
            tartu()
        ),
    )
    .unwrap();
    for (extra, dir, chosen) in [(None, "auto", "values"), (Some("deg"), "given", "given")] {
        let mut c = sttrack(t.path());
        c.args([
            "simulate",
            "--scenario",
            "tartu.toml",
            "--no-plots",
            "--out",
            dir,
        ]);
        if let Some(u) = extra {
            c.args(["--heading-unit", u]);
        }
        let out = c.assert().success().get_output().clone();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(
            stderr.contains("heading column `yaw` read in degrees"),
            extra.is_none(),
            "{stderr}"
        );
        for f in ["run.json", "summary.json"] {
            let j: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(t.path().join(dir).join(f)).unwrap())
                    .unwrap();
            let h = &j["target_heading"];
            assert_eq!(h["column"], "yaw", "{f}");
            assert_eq!(h["unit"], "deg", "{f}");
            assert_eq!(h["chosen"], chosen, "{f}");
            assert!((h["max_abs"].as_f64().unwrap() - 179.879_550_297_822).abs() < 1e-9);
        }
    }
    // the figures: read in degrees, the closed loop stays within 0.29 m of the
    // waypoints (0.286); read as radians, the target's headings are wrong and it leaves them by
    // 1.31 m
    sttrack(t.path())
        .args(["simulate", "--scenario", "tartu.toml", "--no-plots"])
        .args(["--heading-unit", "rad", "--out", "rad"])
        .assert()
        .success();
    let lateral = |dir: &str| {
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(t.path().join(dir).join("summary.json")).unwrap(),
        )
        .unwrap();
        j["summary"]["lateral"]["max_abs"].as_f64().unwrap()
    };
    assert!(
        (lateral("auto") - 0.286).abs() < 0.005,
        "{}",
        lateral("auto")
    );
    assert!((lateral("rad") - 1.31).abs() < 0.01, "{}", lateral("rad"));
    // a scenario without a recorded target has no heading column to choose a unit for
    let out = sttrack(t.path())
        .args([
            "simulate",
            "--scenario",
            "straight_30",
            "--heading-unit",
            "deg",
        ])
        .args(["--out", "none"])
        .assert()
        .failure()
        .get_output()
        .clone();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("--heading-unit is the unit of a recorded target's heading column"),
        "{stderr}"
    );
    assert!(!t.path().join("none").exists());
}
