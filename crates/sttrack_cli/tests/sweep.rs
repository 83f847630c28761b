//! `sttrack sweep`, `sweep merge`, `sweep summarize` run as a binary in a temp dir.

use assert_cmd::Command;
use predicates::prelude::*;

const GRID: &str = "delay_s=0,0.1; noise_m=0,0.1; speed_mps=10,20; seed=1..3; duration_s=2";

fn sttrack() -> Command {
    Command::cargo_bin("sttrack").unwrap()
}

fn sweep(dir: &std::path::Path, extra: &[&str]) {
    sttrack()
        .args([
            "sweep",
            "--scenario",
            "synthetic-offsets",
            "--grid",
            GRID,
            "--out",
        ])
        .arg(dir)
        .args(extra)
        .assert()
        .success();
}

#[test]
fn threads_shards_merge_and_summarize() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path();
    sweep(&p.join("one"), &["--threads", "1"]);
    sweep(&p.join("two"), &["--threads", "2"]);
    sweep(&p.join("s0"), &["--shard", "0/2"]);
    sweep(&p.join("s1"), &["--shard", "1/2"]);
    sttrack()
        .args(["sweep", "merge", "--out"])
        .arg(p.join("merged"))
        .arg(p.join("s0"))
        .arg(p.join("s1"))
        .assert()
        .success()
        .stdout(predicate::str::contains("24 rows"));
    for f in ["results.csv", "results.parquet", "sweep.json"] {
        let one = std::fs::read(p.join("one").join(f)).unwrap();
        assert_eq!(one, std::fs::read(p.join("two").join(f)).unwrap(), "{f}");
        assert_eq!(one, std::fs::read(p.join("merged").join(f)).unwrap(), "{f}");
    }
    // a re-run resumes and has nothing to do
    sttrack()
        .args([
            "sweep",
            "--scenario",
            "synthetic-offsets",
            "--grid",
            GRID,
            "--out",
        ])
        .arg(p.join("one"))
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "24 cases (24 already done, 0 failed)",
        ));
    let out = sttrack()
        .args(["sweep", "summarize"])
        .arg(p.join("one"))
        .args(["--metric", "lead_lag_max_abs", "--figures"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("24 of 24 cases done"), "{text}");
    // numeric axes but seed: delay_s, noise_m, speed_mps, duration_s
    for axis in ["delay_s", "noise_m", "speed_mps", "duration_s"] {
        let svg = std::fs::read_to_string(
            p.join("one/figures")
                .join(format!("lead_lag_max_abs_vs_{axis}.svg")),
        )
        .unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("all cases"),
            "{axis}"
        );
    }
    assert!(!p.join("one/figures/lead_lag_max_abs_vs_seed.svg").exists());
    // delay 0.1 s at 20 m/s lags 2 m: the max over its 12 cases is about 2 m (+ noise)
    let line = text
        .lines()
        .skip_while(|l| l.trim() != "delay_s")
        .find(|l| l.trim_start().starts_with("0.1 "))
        .unwrap()
        .to_string();
    let max: f64 = line.split_whitespace().last().unwrap().parse().unwrap();
    assert!((1.9..2.5).contains(&max), "{line}");
}

#[test]
fn malformed_grids_fail_before_any_output() {
    let t = tempfile::tempdir().unwrap();
    for (grid, msg) in [
        ("bogus=1", "unknown key `bogus`"),
        ("delay_s=0.5:0.1:0.1", "empty range"),
        ("delay_s=0:0:1", "range step must be positive"),
        ("noise_m=0.1.2", "bad number `0.1.2`"),
        ("delay_s=5..1", "empty range 5..1"),
    ] {
        let out = t.path().join("out");
        sttrack()
            .args([
                "sweep",
                "--scenario",
                "synthetic-offsets",
                "--grid",
                grid,
                "--out",
            ])
            .arg(&out)
            .assert()
            .failure()
            .stderr(predicate::str::contains(msg));
        assert!(!out.exists(), "{grid}: no output on a bad grid");
    }
    sttrack()
        .args([
            "sweep",
            "--scenario",
            "synthetic-offsets",
            "--shard",
            "2/2",
            "--out",
        ])
        .arg(t.path().join("x"))
        .assert()
        .failure()
        .stderr(predicate::str::contains("shard `2/2`"));
    assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 0);
}

#[test]
fn closed_loop_scenario_sweep() {
    let t = tempfile::tempdir().unwrap();
    let grid = "controller=paper,speed-pid; localisation=off,real-vehicle";
    for (dir, threads) in [("a", "1"), ("b", "2")] {
        sttrack()
            .args([
                "sweep",
                "--scenario",
                "straight_30",
                "--grid",
                grid,
                "--threads",
                threads,
                "--out",
            ])
            .arg(t.path().join(dir))
            .assert()
            .success()
            .stdout(predicate::str::contains(
                "4 cases (0 already done, 0 failed)",
            ));
    }
    let a = std::fs::read_to_string(t.path().join("a/results.csv")).unwrap();
    assert_eq!(
        a,
        std::fs::read_to_string(t.path().join("b/results.csv")).unwrap()
    );
    // speed-pid has no station loop: its lead/lag differs from paper's in the ideal profile
    let col = |row: usize, name: &str| -> f64 {
        let header: Vec<&str> = a.lines().next().unwrap().split(',').collect();
        let i = header.iter().position(|h| *h == name).unwrap();
        a.lines()
            .nth(row + 1)
            .unwrap()
            .split(',')
            .nth(i)
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(col(0, "lead_lag_max_abs") < col(2, "lead_lag_max_abs"));
    // a bad value of a real key fails before anything runs
    let out = t.path().join("bad");
    sttrack()
        .args([
            "sweep",
            "--scenario",
            "straight_30",
            "--grid",
            "controller=paper,bogus",
            "--out",
        ])
        .arg(&out)
        .assert()
        .failure()
        .stderr(predicate::str::contains("grid axis 1"));
    assert!(!out.exists());
}
