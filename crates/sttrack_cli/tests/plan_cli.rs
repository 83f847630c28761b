//! `sttrack plan` and `sttrack scenarios`, run as a binary in a temporary directory.

use assert_cmd::Command;
use predicates::str::contains;
use std::fs;

fn sttrack(dir: &std::path::Path) -> Command {
    let mut c = Command::cargo_bin("sttrack").unwrap();
    c.current_dir(dir);
    c
}

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn scenarios_lists_one_line_each() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sttrack(tmp.path()).arg("scenarios").assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert_eq!(text.lines().count(), 10);
    insta::assert_snapshot!("scenarios_list", text);
    let last = text.lines().last().unwrap();
    assert!(
        last.starts_with("highway100 ") && last.contains("  1594.433 m of the M1K"),
        "{last}"
    );
    sttrack(tmp.path())
        .args(["scenarios", "--show", "mix2010"])
        .assert()
        .success()
        .stdout(contains("max_speed = \"10km/h\""));
}

#[test]
fn plan_builtin_highway_from_any_directory() {
    let tmp = tempfile::tempdir().unwrap();
    sttrack(tmp.path())
        .args(["plan", "--scenario", "highway100", "--out", "target.csv"])
        .assert()
        .success()
        .stdout(contains("1594.433 m (stations 5000.000..6594.433)"));
    let text = fs::read_to_string(tmp.path().join("target.csv")).unwrap();
    assert!(text.starts_with("t,x,y,v,heading,acceleration,curvature,s\n"));
    let r = rows(&text);
    // 0.01 s samples plus the end point
    assert_eq!(r[1][0], 0.01);
    assert_eq!(r[5000][0], 50.0);
    let last = r.last().unwrap();
    assert_eq!(last[7], 6594.433);
    assert_eq!(last[3], 0.0);
    // the curve: R = 1255 m to the right between K5+640.5 and K6+187.3
    let mid = r.iter().find(|x| x[7] > 5900.0).unwrap();
    assert!((mid[6] + 1.0 / 1255.0).abs() < 1e-9, "{}", mid[6]);
    // speeds within 2 % of 100 km/h
    let vmax = r.iter().map(|x| x[3]).fold(0.0, f64::max);
    assert!(
        vmax <= 100.0 / 3.6 * 1.02 + 1e-9 && vmax > 100.0 / 3.6 * 0.99,
        "{vmax}"
    );
    // deterministic: the same bytes again, another seed differs
    sttrack(tmp.path())
        .args([
            "plan",
            "--scenario",
            "highway100",
            "--out",
            "again.csv",
            "-q",
        ])
        .assert()
        .success()
        .stdout("");
    assert_eq!(
        text,
        fs::read_to_string(tmp.path().join("again.csv")).unwrap()
    );
    sttrack(tmp.path())
        .args([
            "plan",
            "--scenario",
            "highway100",
            "--seed",
            "8",
            "--out",
            "s8.csv",
        ])
        .assert()
        .success();
    assert_ne!(text, fs::read_to_string(tmp.path().join("s8.csv")).unwrap());
}

#[test]
fn plan_from_command_line_and_scenario_file() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    fs::create_dir(d.join("roads")).unwrap();
    fs::write(
        d.join("roads/test.ICD"),
        "0.0\n1000.0, 2000.0, 0.0\n1, 100.0\n2, 60.0, 50.0, -1\n0, 0, 0\n",
    )
    .unwrap();
    // command-line form, 1 m spacing, constant speed 36 km/h
    sttrack(d)
        .args([
            "plan",
            "--road",
            "roads/test.ICD",
            "--speed",
            "36km/h",
            "--v0",
            "10m/s",
            "--vf",
            "36km/h",
            "--spacing",
            "1m",
            "--out",
            "out/cl.csv",
        ])
        .assert()
        .success();
    let r = rows(&fs::read_to_string(d.join("out/cl.csv")).unwrap());
    assert_eq!(r.len(), 151);
    // heading north from (x 2000, y 1000): station 50 at y = 1050, t = 5 s exactly
    assert!((r[50][0] - 5.0).abs() < 1e-9 && (r[50][2] - 1050.0).abs() < 1e-9);
    assert!((r[50][1] - 2000.0).abs() < 1e-9);
    // a scenario file with the road relative to it, run from another directory
    fs::write(
        d.join("roads/s.toml"),
        "description = \"mine\"\n[road]\nfile = \"test.ICD\"\n[profile]\ndesired_speed = \"20km/h\"\n[sampling]\ndt = 0.1\n",
    )
    .unwrap();
    sttrack(d)
        .args([
            "plan",
            "--scenario",
            "roads/s.toml",
            "--set",
            "profile.max_accel=0.5",
            "--out",
            "s.csv",
        ])
        .assert()
        .success()
        .stdout(contains("roads/s.toml"));
    let r = rows(&fs::read_to_string(d.join("s.csv")).unwrap());
    assert!(r.iter().all(|x| x[5] <= 0.5 + 1e-12));
    assert!((r[3][0] - 0.3).abs() < 1e-15);
}

#[test]
fn bad_input_is_one_line_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--scenario", "nowhere"],
            "`nowhere` is neither a scenario file nor a built-in",
        ),
        (
            &[
                "--scenario",
                "straight_20",
                "--set",
                "profile.desired_sped=3",
            ],
            "--set `profile.desired_sped`: unknown key",
        ),
        (
            &[
                "--scenario",
                "straight_20",
                "--set",
                "profile.final_speed=40km/h",
            ],
            "final_speed",
        ),
        (
            &["--scenario", "straight_20", "--set", "profile.max_decel=-1"],
            "setting `max_decel` = -1: expected a positive finite number",
        ),
        (
            &["--scenario", "straight_20", "--speed", "0"],
            "desired speed is zero",
        ),
        (
            &[
                "--scenario",
                "curve_10",
                "--set",
                "profile.max_lateral_accel=0.0001",
                "--set",
                "profile.min_curve_speed=1",
            ],
            "allows only",
        ),
        (
            &[
                "--scenario",
                "straight_20",
                "--vf",
                "20km/h",
                "--speed",
                "200km/h",
                "--set",
                "profile.final_speed=200km/h",
            ],
            "final speed 55.556 m/s is unreachable",
        ),
        (&["--road", "missing.JD", "--speed", "10"], "missing.JD"),
        (
            &["--scenario", "straight_20", "--speed", "fast"],
            "not a speed",
        ),
    ];
    for (args, msg) in cases {
        let out = sttrack(d)
            .arg("plan")
            .args(*args)
            .args(["--out", "bad.csv"])
            .assert()
            .failure()
            .stderr(contains(*msg));
        let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        if !msg.contains("not a speed") {
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        }
        assert!(!d.join("bad.csv").exists());
    }
    assert_eq!(fs::read_dir(d).unwrap().count(), 0, "no stray files");
}

#[test]
fn recorded_drive_as_is_and_resampled() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/apollo_garage_rtk/garage_offset.csv");
    let rec = rec.to_str().unwrap();
    sttrack(tmp.path())
        .args(["plan", "--recorded", rec, "--out", "as_is.csv"])
        .assert()
        .success()
        .stdout(contains("2082 samples"));
    let r = rows(&fs::read_to_string(tmp.path().join("as_is.csv")).unwrap());
    // the recording itself: first row of garage_offset.csv, time from its first stamp
    assert_eq!(r[0][..4], [0.0, 0.858607, 0.7357, 0.216667]);
    assert_eq!(r[1][0], 0.0106);
    sttrack(tmp.path())
        .args([
            "plan",
            "--recorded",
            rec,
            "--resample",
            "--speed-smoothing",
            "3m",
            "--spacing",
            "1m",
            "--out",
            "res.csv",
        ])
        .assert()
        .success();
    let r = rows(&fs::read_to_string(tmp.path().join("res.csv")).unwrap());
    // one sample per metre along the fitted path (76.4 m), times increasing
    assert_eq!(r.len(), 78);
    assert!(r.windows(2).all(
        |w| w[1][0] > w[0][0] && (w[1][7] - w[0][7] - 1.0).abs() < 1e-9
            || w[1][7] == r.last().unwrap()[7]
    ));
    let vmax = r.iter().map(|x| x[3]).fold(0.0, f64::max);
    assert!(vmax < 18.5 / 3.6, "{vmax}");
}

/// A waypoint recording without a time column (Autoware Mini's Tartu waypoints: x, y, yaw in
/// degrees, velocity) as the target, its time rebuilt from distance and speed: each step is
/// 2·ds/(vᵢ + vᵢ₊₁) with the speeds floored at 0.5 m/s, summed here from the file itself.
#[test]
fn recorded_waypoints_with_time_from_speed() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/autoware_mini_tartu/waypoints_erm_utm_1m.csv");
    let rec = rec.to_str().unwrap();
    // without a time column and without the option: a one-line error naming the way out
    sttrack(tmp.path())
        .args(["plan", "--recorded", rec, "--out", "no.csv"])
        .assert()
        .failure()
        .stderr(contains("reconstruct time from speed"));
    assert!(!tmp.path().join("no.csv").exists());
    sttrack(tmp.path())
        .args(["plan", "--recorded", rec, "--time-from-speed", "0.5m/s"])
        .args(["--out", "wp.csv"])
        .assert()
        .success()
        .stdout(contains("716 samples"));
    let raw = rows(&fs::read_to_string(rec).unwrap());
    let mut expect = vec![0.0];
    for w in raw.windows(2) {
        let ds = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        let last = *expect.last().unwrap();
        expect.push(last + 2.0 * ds / (w[0][4].max(0.5) + w[1][4].max(0.5)));
    }
    // the output's time column (the optional columns are empty: the file has none)
    let text = fs::read_to_string(tmp.path().join("wp.csv")).unwrap();
    let t: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(t.len(), expect.len());
    for (t, e) in t.iter().zip(&expect) {
        // the CSV prints times to the nanosecond
        assert!((t - e).abs() < 1e-6, "{t} vs {e}");
    }
    // a floor that is not a positive speed is refused
    sttrack(tmp.path())
        .args([
            "plan",
            "--recorded",
            rec,
            "--set",
            "target.time_from_speed=0",
        ])
        .args(["--out", "zero.csv"])
        .assert()
        .failure()
        .stderr(contains("time_from_speed must be a positive speed"));
}

/// `plan` along a followed OpenDRIVE route prints the route taken, the way not taken at the
/// exit junction and nothing with -q.
#[test]
fn plan_prints_the_route_it_follows() {
    let tmp = tempfile::tempdir().unwrap();
    let xodr = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/asam_qc_opendrive/Ex_Entry_Exit.xodr");
    let run = |quiet: bool| {
        let mut c = sttrack(tmp.path());
        if quiet {
            c.arg("-q");
        }
        let out = c
            .arg("plan")
            .arg("--road")
            .arg(&xodr)
            .args([
                "--route",
                "300",
                "--lane=-3",
                "--speed",
                "80km/h",
                "--out",
                "t.csv",
            ])
            .assert()
            .success();
        String::from_utf8(out.get_output().stderr.clone()).unwrap()
    };
    let err = run(false);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert!(lines[0].ends_with(
        "route: road 300 lane -3 (fwd, 407.022 m) → road 305 lane -3 (fwd, 293.928 m); 700.950 m"
    ));
    assert_eq!(
        lines[1],
        "  junction 2 after road 300: took road 305 lane -3; not taken: road 308 lane -1"
    );
    assert_eq!(run(true), "");
}
