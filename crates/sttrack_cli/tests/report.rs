//! `sttrack report` run as a binary in a temporary directory.

use assert_cmd::Command;
use predicates::str::contains;
use std::path::{Path, PathBuf};

fn fixture(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures")
        .join(p)
}

fn sttrack() -> Command {
    Command::cargo_bin("sttrack").unwrap()
}

/// Evaluates the comma2k19 GNSS fixes against the fused pose into `dir/name`.
fn evaluated(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    sttrack()
        .current_dir(dir)
        .args(["--quiet", "evaluate", "--target"])
        .arg(fixture("comma2k19/global_pose.csv"))
        .arg("--actual")
        .arg(fixture("comma2k19/gnss_ublox.csv"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    out
}

#[test]
fn report_redraws_one_run_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let run = evaluated(tmp.path(), "run");
    let out = tmp.path().join("figs");
    sttrack()
        .arg("report")
        .arg(&run)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(contains("drew 1 run(s)"));
    for f in [
        "run.png",
        "run.svg",
        "spatiotemporal.png",
        "spatiotemporal.svg",
        "report.html",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let svg = std::fs::read_to_string(out.join("run.svg")).unwrap();
    assert!(
        svg.contains(">\nglobal_pose\n<") || svg.contains(">global_pose<"),
        "title is the target name alone"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // the summary table carries summary.json's numbers: a steady lag of about −1.39 m
    assert!(html.contains("<td>-1.394</td>"), "mean lead/lag missing");
    assert!(html.contains("rebuilt from errors.csv"));
    // chosen windows of the spatiotemporal diagram
    let win = tmp.path().join("win");
    sttrack()
        .args([
            "--quiet", "report", "--window", "20..25s", "--window", "30s..32s",
        ])
        .arg(&run)
        .arg("--out")
        .arg(&win)
        .assert()
        .success();
    let st = std::fs::read_to_string(win.join("spatiotemporal.svg")).unwrap();
    assert!(st.contains("20.0–25.0 s") && st.contains("30.0–32.0 s"));
    sttrack()
        .args(["report", "--window", "5..1"])
        .arg(&run)
        .assert()
        .failure()
        .stderr(contains("the end must be after the start"));
    // same input, same bytes
    let again = tmp.path().join("figs2");
    sttrack()
        .args(["--quiet", "report"])
        .arg(&run)
        .arg("--out")
        .arg(&again)
        .assert()
        .success()
        .stdout("");
    for f in ["run.png", "run.svg", "report.html"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f} differs between two runs"
        );
    }
}

#[test]
fn report_compares_several_run_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let a = evaluated(tmp.path(), "a");
    let b = evaluated(tmp.path(), "b");
    let out = tmp.path().join("cmp");
    sttrack()
        .args(["--quiet", "report"])
        .arg(&a)
        .arg(&b)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    for f in [
        "compare.png",
        "compare.svg",
        "boxplot.png",
        "boxplot.svg",
        "report.html",
        "a/run.png",
        "b/spatiotemporal.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("comparison of 2 runs · a, b"));
    // several directories without --out: a clear error, nothing written
    sttrack()
        .current_dir(tmp.path())
        .arg("report")
        .arg(&a)
        .arg(&b)
        .assert()
        .failure()
        .stderr(contains("a comparison needs --out DIR"));
}

#[test]
fn missing_or_foreign_directories_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    sttrack()
        .arg("report")
        .arg(tmp.path().join("nothere"))
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(contains("nothere: no such run directory"));
    let foreign = tmp.path().join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "hello").unwrap();
    sttrack()
        .arg("report")
        .arg(&foreign)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(contains(
            "is not an sttrack run directory: it has no summary.json",
        ));
    std::fs::write(foreign.join("summary.json"), "{\"format\": \"other/1\"}").unwrap();
    sttrack()
        .arg("report")
        .arg(&foreign)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .stderr(contains("summary.json"));
    // a good run followed by a bad one writes nothing
    let good = evaluated(tmp.path(), "good");
    sttrack()
        .arg("report")
        .arg(&good)
        .arg(&foreign)
        .arg("--out")
        .arg(&out)
        .assert()
        .failure();
    assert!(!out.exists(), "partial output written");
}

/// A CSV of a 40 m straight then a 30 m-radius left arc at 10 m/s, 20 Hz, with the actual
/// `lag_m` behind and 0.2 m to the left.
fn road_csv(lag_m: f64, lateral_m: f64) -> String {
    let mut s = String::from("t,x,y,v,heading,acceleration,curvature,s\n");
    for k in 0..160 {
        let t = f64::from(k) * 0.05;
        let st = 10.0 * t - lag_m;
        let (x, y, h, c) = if st <= 40.0 {
            (st, 0.0, 0.0, 0.0)
        } else {
            let a = (st - 40.0) / 30.0;
            (40.0 + 30.0 * a.sin(), 30.0 * (1.0 - a.cos()), a, 1.0 / 30.0)
        };
        let (x, y) = (x - lateral_m * h.sin(), y + lateral_m * h.cos());
        s.push_str(&format!("{t},{x},{y},10,{h},0,{c},{st}\n"));
    }
    s
}

#[test]
fn report_reads_simulate_style_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let (tp, ap) = (tmp.path().join("t.csv"), tmp.path().join("a.csv"));
    std::fs::write(&tp, road_csv(0.0, 0.0)).unwrap();
    std::fs::write(&ap, road_csv(0.8, 0.2)).unwrap();
    let run = tmp.path().join("sim");
    sttrack()
        .args(["--quiet", "evaluate", "--target"])
        .arg(&tp)
        .arg("--actual")
        .arg(&ap)
        .arg("--out")
        .arg(&run)
        .assert()
        .success();
    std::fs::copy(&tp, run.join("target.csv")).unwrap();
    std::fs::copy(&ap, run.join("actual.csv")).unwrap();
    std::fs::write(
        run.join("run.json"),
        r#"{"format": "sttrack-run/1", "scenario": "arc30", "status": "completed",
            "controller_name": "dual-pid", "vehicle": {"name": "compact"},
            "simulation": {"dt_s": 0.05, "seed": 7}}"#,
    )
    .unwrap();
    sttrack()
        .args(["--quiet", "report"])
        .arg(&run)
        .assert()
        .success();
    let svg = std::fs::read_to_string(run.join("run.svg")).unwrap();
    assert!(svg.contains("arc30 · controller dual-pid · vehicle compact"));
    let html = std::fs::read_to_string(run.join("report.html")).unwrap();
    // one curve stretch from the target's curvature column; run.json's settings shown
    assert!(html.contains("<tr><th>curve stretches</th><td>1</td></tr>"));
    assert!(html.contains("<tr><th>simulation seed</th><td>7</td></tr>"));
    assert!(!html.contains("rebuilt from errors.csv"));
    // the curve starts where the target reaches station 40 m at 10 m/s: t = 4 s
    let curves = html.split("\"curves\":[[").nth(1).unwrap();
    let start: f64 = curves.split(',').next().unwrap().parse().unwrap();
    assert!((start - 4.0).abs() < 0.06, "curve starts at {start} s");
}
