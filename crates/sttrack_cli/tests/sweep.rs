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

/// The status, error and metric columns of each row of a results.csv (from `status` on: the
/// case number, id, seed and grid columns left out).
fn metric_rows(csv: &str) -> Vec<Vec<String>> {
    let skip = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "status")
        .unwrap();
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').skip(skip).map(str::to_string).collect())
        .collect()
}

/// `straight_30` drives `paper` (LQR lateral control), which never reads the Stanley gain: a
/// grid over it is warned about, naming the axis — and its rows are indeed identical. With
/// `controller=stanley` beside it the gain matters: no warning, and the Stanley rows differ.
#[test]
fn an_axis_that_changes_nothing_is_warned_about() {
    let t = tempfile::tempdir().unwrap();
    let run = |dir: &str, grid: &str| {
        let out = sttrack()
            .args(["sweep", "--scenario", "straight_30", "--grid", grid])
            .arg("--out")
            .arg(t.path().join(dir))
            .assert()
            .success()
            .get_output()
            .clone();
        let csv = std::fs::read_to_string(t.path().join(dir).join("results.csv")).unwrap();
        (String::from_utf8(out.stderr).unwrap(), csv)
    };
    let (stderr, csv) = run("inert", "controller.stanley.k=0.5,2");
    assert!(
        stderr.contains(
            "warning: grid axis `controller.stanley.k` changes nothing under this scenario's settings"
        ),
        "{stderr}"
    );
    let rows = metric_rows(&csv);
    assert_eq!(rows.len(), 2);
    assert_eq!(
        rows[0], rows[1],
        "the warning is true: both values give the same run"
    );
    let (stderr, csv) = run(
        "live",
        "controller=paper,stanley; controller.stanley.k=0.5,2",
    );
    assert!(!stderr.contains("changes nothing"), "{stderr}");
    let rows = metric_rows(&csv);
    assert_eq!(rows[0], rows[1], "paper ignores the gain");
}

/// The example: `localisation.latency_s` with localisation `off` (no noise). Its
/// values resolve to different settings, but the controller's latency compensation (told the
/// run's latency) predicts the delayed state exactly, so 0 and 0.1 s give the same metrics to
/// about 10⁻¹⁰: warned about after the run. A latency under noise (the `real-vehicle`
/// profile's) moves the metrics and is not.
#[test]
fn an_axis_whose_values_move_no_metric_is_warned_about_after_the_run() {
    let t = tempfile::tempdir().unwrap();
    let run = |dir: &str, set: &[&str]| {
        let mut c = sttrack();
        c.args(["sweep", "--scenario", "straight_30", "--grid"])
            .arg("localisation.latency_s=0,0.1");
        for s in set {
            c.args(["--set", s]);
        }
        let out = c
            .arg("--out")
            .arg(t.path().join(dir))
            .assert()
            .success()
            .get_output()
            .clone();
        let csv = std::fs::read_to_string(t.path().join(dir).join("results.csv")).unwrap();
        (String::from_utf8(out.stderr).unwrap(), metric_rows(&csv))
    };
    let warning =
        "warning: grid axis `localisation.latency_s` changed no metric by more than 1 part in 10⁶";
    let (stderr, rows) = run("off", &[]);
    assert!(stderr.contains(warning), "{stderr}");
    assert!(!stderr.contains("changes nothing under"), "{stderr}");
    assert_ne!(
        rows[0], rows[1],
        "the settings differ, so the rows do in their last digits"
    );
    let (stderr, _) = run("noisy", &["simulation.localisation.position_sigma_m=0.05"]);
    assert!(!stderr.contains(warning), "{stderr}");
}

/// Ctrl-C (SIGINT, sent here with `kill -INT`) on a running sweep: exit status 130 and a
/// message with the number of saved cases and the exact command that resumes it; that command,
/// run as printed, finishes the sweep with the same results as an uninterrupted run.
#[test]
fn interrupt_names_the_resume_command() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("run dir"); // a space: the command must be quoted
    let bin = assert_cmd::cargo::cargo_bin("sttrack");
    let grid = "delay_s=0,0.1; speed_mps=10,20; seed=1..100; duration_s=60";
    let args: Vec<String> = [
        "sweep",
        "--scenario",
        "synthetic-offsets",
        "--grid",
        grid,
        "--threads",
        "1",
        "--out",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .chain([out.display().to_string()])
    .collect();
    let child = std::process::Command::new(&bin)
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let csv = out.join("results.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 2 {
        assert!(started.elapsed().as_secs() < 120, "no case finished");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("`kill` (procps) sends the SIGINT");
    assert!(kill.success());
    let done = child.wait_with_output().unwrap();
    assert_eq!(done.status.code(), Some(130), "{done:?}");
    let stderr = String::from_utf8(done.stderr).unwrap();
    let line = stderr
        .lines()
        .find(|l| l.starts_with("interrupted: "))
        .unwrap();
    let saved: usize = line["interrupted: ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (1..400).contains(&saved),
        "the sweep was stopped midway: {line}"
    );
    assert!(
        line.contains(&format!(" of 400 cases are saved in {}", csv.display())),
        "{line}"
    );
    let command = line.split("; resume with: ").nth(1).unwrap();
    let words = shlex::split(command).unwrap();
    assert_eq!(words[0], bin.display().to_string(), "{command}");
    assert_eq!(words[1..], args[..], "{command}");
    // resumed as printed, it does the rest
    let resumed = std::process::Command::new(&words[0])
        .args(&words[1..])
        .output()
        .unwrap();
    assert!(resumed.status.success(), "{resumed:?}");
    let text = String::from_utf8(resumed.stdout).unwrap();
    assert!(text.contains("400 cases ("), "{text}");
    assert!(!text.contains("(0 already done"), "{text}");
    let whole = t.path().join("whole");
    sweep_grid(&whole, grid);
    for f in ["results.csv", "results.parquet"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
}

fn sweep_grid(dir: &std::path::Path, grid: &str) {
    sttrack()
        .args(["sweep", "--scenario", "synthetic-offsets", "--grid", grid])
        .args(["--threads", "1", "--out"])
        .arg(dir)
        .assert()
        .success();
}
