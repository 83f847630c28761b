//! `sttrack merge plan / check / simulate` run as a binary in a temporary directory on the
//! shipped scenario `scenarios/merge/highway_merge_100`.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn scenario_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/merge/highway_merge_100")
}

fn sttrack() -> Command {
    Command::cargo_bin("sttrack").unwrap()
}

fn plan(out: &Path) {
    sttrack()
        .args(["merge", "plan", "--scenario"])
        .arg(scenario_dir().join("merge.toml"))
        .arg("--out")
        .arg(out)
        .assert()
        .success();
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn plan_takes_the_gap_after_m4_and_writes_every_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    plan(&out);
    for f in [
        "merge.json",
        "plan.json",
        "pairs.csv",
        "summary.json",
        "diagram.svg",
        "r1.csv",
        "r1.track.csv",
        "m6.track.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let slot = json(&out.join("plan.json"));
    let t = slot["merge_time_s"].as_f64().unwrap();
    // m4 passes 250 m at 12.5 s; required gap ahead 1 + 0.5 + 2 + 27.78 = 31.28 m →
    // the ramp cannot pass before 12.5 + (4.8 + 31.28) / 27.78 = 13.80 s
    assert!((13.80..14.5).contains(&t), "{t}");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["analysis"]["safe"], true);
    let pairs = std::fs::read_to_string(out.join("pairs.csv")).unwrap();
    let rows: Vec<&str> = pairs.lines().collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[1].starts_with("ahead,m4,r1,") && rows[2].starts_with("behind,r1,m5,"));
}

#[test]
fn check_flags_envelopes_that_the_plan_cannot_absorb() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    plan(&out);
    let env = tmp.path().join("env.toml");
    std::fs::write(
        &env,
        "[default]\nmax_lead_m = 0.5\nmax_lag_m = 1.0\nmax_lateral_m = 0.1\n[vehicles.r1]\nmax_lead_m = 3.0\nmax_lag_m = 3.0\nmax_lateral_m = 0.3\n",
    )
    .unwrap();
    let assert = sttrack()
        .args(["merge", "check", "--plans"])
        .arg(&out)
        .arg("--envelopes")
        .arg(&env)
        .args(["--out"])
        .arg(tmp.path().join("check"))
        .args(["--format", "png"])
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("UNSAFE") && stdout.contains("m4 → r1") && stdout.contains("VIOLATED"),
        "{stdout}"
    );
    let summary = json(&tmp.path().join("check/summary.json"));
    assert_eq!(summary["analysis"]["safe"], false);
    assert_eq!(summary["envelopes"]["r1"]["max_lead_m"], 3.0);
    let png = std::fs::read(tmp.path().join("check/diagram.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn negative_envelope_is_one_line_error_without_output() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    plan(&out);
    let env = tmp.path().join("env.toml");
    std::fs::write(
        &env,
        "[default]\nmax_lead_m = 0.5\nmax_lag_m = -1.0\nmax_lateral_m = 0.1\n",
    )
    .unwrap();
    let check = tmp.path().join("check");
    let assert = sttrack()
        .args(["merge", "check", "--plans"])
        .arg(&out)
        .arg("--envelopes")
        .arg(&env)
        .arg("--out")
        .arg(&check)
        .assert()
        .failure();
    let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("env.toml")
            && stderr.contains("max_lag_m must be a finite non-negative number, got -1"),
        "{stderr}"
    );
    assert!(!check.exists());
}

#[test]
fn merge_station_off_the_road_is_rejected() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario_dir().join("merge.toml"))
        .unwrap()
        .replace("merge_station_m = 250.0", "merge_station_m = 5000.0")
        .replace(
            "file = \"highway_merge.xodr\"",
            &format!("file = {:?}", scenario_dir().join("highway_merge.xodr")),
        );
    let sc = tmp.path().join("merge.toml");
    std::fs::write(&sc, text).unwrap();
    let out = tmp.path().join("plan");
    let assert = sttrack()
        .args(["merge", "plan", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure();
    let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("merge station 5000 m is off the road (stations -1500 .. 1600 m)"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn simulate_measures_envelopes_that_check_accepts() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    plan(&out);
    let sim = tmp.path().join("sim");
    sttrack()
        .args(["merge", "simulate", "--plans"])
        .arg(&out)
        .arg("--out")
        .arg(&sim)
        .args(["--seeds", "1", "--controller", "paper"])
        .assert()
        .success();
    let runs = std::fs::read_to_string(sim.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 3, "{runs}");
    let s = json(&sim.join("summary.json"));
    let e = &s["envelope"];
    let (lead, lag, lat) = (
        e["max_lead_m"].as_f64().unwrap(),
        e["max_lag_m"].as_f64().unwrap(),
        e["max_lateral_m"].as_f64().unwrap(),
    );
    // `merge simulate` uses the real-vehicle localisation (50 ms latency). Without latency
    // compensation the station loop drove the *measured* Δp to 0, so the true car led by
    // v·latency = 27.78 m/s · 0.05 s = 1.39 m on the mainline (measured 2.085 m). With the
    // measurement predicted to the present the lead must stay well below that (issue 12:
    // ≤ 0.6 m). Regression detectors, +3 % over the values measured with this code (seed 0):
    // lead 0.385 m, lag 0.425 m, lateral 0.101 m (before: 2.085, 0.362, 0.113)
    assert!(lead <= 0.6, "max lead {lead}");
    assert!(lead <= 0.385 * 1.03, "max lead {lead}");
    assert!(lag <= 0.425 * 1.03 && lag > 0.0, "max lag {lag}");
    assert!(lat <= 0.101 * 1.03, "max lateral {lat}");
    // the measured envelopes feed straight into `merge check`
    sttrack()
        .args(["merge", "check", "--plans"])
        .arg(&out)
        .arg("--envelopes")
        .arg(sim.join("envelopes.toml"))
        .arg("--out")
        .arg(tmp.path().join("check"))
        .assert()
        .success();
}
