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
    assert!(svg.contains("global_pose · controller run · vehicle –"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // the summary table carries summary.json's numbers: a steady lag of about −1.39 m
    assert!(html.contains("<td>-1.394</td>"), "mean lead/lag missing");
    assert!(html.contains("rebuilt from errors.csv"));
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
