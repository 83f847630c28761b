//! One set of road options on every command that takes a road (issue 31 item 7): `plan` and
//! `simulate` take `--length-unit`, `--closed`, `--knot-spacing`, `--smoothing` and `--lanelet`
//! with the spelling and meaning of `alignment` and of the `[road]` keys, and `alignment info`
//! reports a feet file in metres.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures")
        .join(rel)
}

fn sttrack(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("sttrack").unwrap();
    c.current_dir(dir);
    c
}

/// The rows of a plan CSV (`t,x,y,…`) as numbers.
fn rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// The length `alignment info` prints (`…, length 734.0171 m`).
fn info_length(dir: &Path, file: &Path, unit: &str) -> f64 {
    let out = sttrack(dir)
        .args(["alignment", "info"])
        .arg(file)
        .args(["--length-unit", unit])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    let tail = text.split("length ").nth(1).unwrap();
    tail.trim_end().trim_end_matches(" m").parse().unwrap()
}

/// NGSIM's centre line (x, y in international feet): `alignment info --length-unit ft` gives
/// 0.3048 of the length read as metres (the fits differ in their knots, by 3 mm over 734 m), and
/// `plan --length-unit ft` ends on the last point times 0.3048.
#[test]
fn a_feet_path_is_read_in_feet_by_alignment_info_and_plan() {
    let t = tempfile::tempdir().unwrap();
    let file = fixture("ngsim_jl/centerline1_ft.csv");
    let in_m = info_length(t.path(), &file, "m");
    let in_ft = info_length(t.path(), &file, "ft");
    assert!((in_ft - 0.3048 * in_m).abs() < 0.01, "{in_ft} vs {in_m}");
    sttrack(t.path())
        .arg("plan")
        .arg("--road")
        .arg(&file)
        .args([
            "--length-unit",
            "ft",
            "--speed",
            "20m/s",
            "--spacing",
            "10m",
        ])
        .args(["--out", "ft.csv"])
        .assert()
        .success();
    let r = rows(&t.path().join("ft.csv"));
    let last = r.last().unwrap();
    // the file's last point, 6452880.455375 ft east, 1871822.979461 ft north
    assert!(
        (last[1] - 6_452_880.455_375 * 0.3048).abs() < 1e-3,
        "{last:?}"
    );
    assert!(
        (last[2] - 1_871_822.979_461 * 0.3048).abs() < 1e-3,
        "{last:?}"
    );
}

/// The Norisring centre line: `plan --closed` fits it periodically, so the plan ends where it
/// starts (to 1 µm) and is one closing chord (about 5 m) longer than the open fit, which ends
/// 5 m from its start; `simulate` takes the same options.
#[test]
fn plan_and_simulate_take_closed_and_the_fit_options() {
    let t = tempfile::tempdir().unwrap();
    let file = fixture("tumftm_racetrack/Norisring.csv");
    let plan = |name: &str, extra: &[&str]| {
        sttrack(t.path())
            .arg("plan")
            .arg("--road")
            .arg(&file)
            .args(["--speed", "10m/s", "--spacing", "5m"])
            .args(extra)
            .args(["--out", name])
            .assert()
            .success();
        rows(&t.path().join(name))
    };
    let open = plan("open.csv", &[]);
    let closed = plan("closed.csv", &["--closed"]);
    let gap = |r: &[Vec<f64>]| {
        let (a, b) = (&r[0], r.last().unwrap());
        (a[1] - b[1]).hypot(a[2] - b[2])
    };
    assert!(gap(&closed) < 1e-6, "{}", gap(&closed));
    assert!(gap(&open) > 4.0, "{}", gap(&open));
    let (s_open, s_closed) = (open.last().unwrap()[7], closed.last().unwrap()[7]);
    assert!(
        (s_closed - s_open - gap(&open)).abs() < 0.5,
        "{s_open} {s_closed}"
    );
    // a stiffer fit is another road: the option reaches the fit
    let stiff = plan(
        "stiff.csv",
        &["--closed", "--knot-spacing", "20m", "--smoothing", "100"],
    );
    assert!((stiff.last().unwrap()[7] - s_closed).abs() > 0.5);
    sttrack(t.path())
        .args(["-q", "simulate", "--no-plots", "--road"])
        .arg(&file)
        .args(["--closed", "--speed", "10m/s", "--out", "sim"])
        .assert()
        .success();
    // its target is the closed plan: it ends where it starts, at the closed length
    let target = rows(&t.path().join("sim/target.csv"));
    assert!(gap(&target) < 1e-6, "{}", gap(&target));
    assert!((target.last().unwrap()[7] - s_closed).abs() < 1e-6);
}
