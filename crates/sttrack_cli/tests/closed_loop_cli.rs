//! `sttrack simulate`, `sttrack gains` and `sttrack demo`, run as a binary in a temporary
//! directory: the must-show results of the closed loop on the built-in scenarios.

use assert_cmd::Command;
use predicates::str::contains;
use std::fs;
use std::path::Path;

fn sttrack(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("sttrack").unwrap();
    c.current_dir(dir);
    c
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str::<serde_json::Value>(&text).unwrap()["summary"].clone()
}

/// Column `name` of a CSV file as numbers.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

/// Regression detector: `value` may not exceed the value `measured` with this code (recorded
/// in the call) by more than `rel`. Used where no independent bound exists.
fn regression(value: f64, measured: f64, rel: f64, what: &str) {
    eprintln!("{what}: measured {value}");
    assert!(
        value <= measured * (1.0 + rel),
        "{what}: {value} (recorded {measured}, allowed +{}%)",
        rel * 100.0
    );
}

#[test]
fn highway100_paper_beats_the_papers_bounds_without_limit_chattering() {
    let tmp = tempfile::tempdir().unwrap();
    sttrack(tmp.path())
        .args([
            "simulate",
            "--scenario",
            "highway100",
            "--controller",
            "paper",
            "--out",
            "hw",
        ])
        .assert()
        .success()
        .stdout(contains("completed"));
    let out = tmp.path().join("hw");
    for f in [
        "target.csv",
        "actual.csv",
        "errors.csv",
        "summary.json",
        "control.csv",
        "run.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let s = summary(&out);
    let ll = s["lead_lag"]["max_abs"].as_f64().unwrap();
    let lat_rms = s["lateral"]["rms"].as_f64().unwrap();
    let lat_max = s["lateral"]["max_abs"].as_f64().unwrap();
    // Dead-band argument: below eq. 7's 0.5 m threshold the compensation must be exactly 0 at
    // every step (paper: 1.21 m)
    assert!(ll < 0.5, "max |Δp| {ll}");
    let comp = column(&out.join("control.csv"), "accel_compensation_mps2");
    assert!(comp.iter().all(|a| *a == 0.0));
    // Regression detectors, +3 % over the values measured with this code (no independent
    // bound): max |Δp| 0.0843 m, lateral RMS 0.390 mm, max |lateral| 1.311 mm (before latency
    // compensation and the actuator-aware loop: 0.3039 m, 0.697 mm, 2.109 mm)
    regression(ll, 0.0843, 0.03, "max |Δp|");
    regression(lat_rms, 0.390e-3, 0.03, "lateral RMS");
    regression(lat_max, 1.311e-3, 0.03, "max |lateral|");
    // Steering: holding the tightest curve at its speed needs the steady-turn angle
    // δ_ss = (L + K_V v²)|κ| (Rajamani; default car L = 2.7 m, K_V = m l_r/(C_f L) − m l_f/(C_r L)
    // = 2.4476e-3 rad/(m/s²)), evaluated on the target's own v and κ: 3.687 mrad. The command
    // must reach it (the car does follow the curve) and, with feedback on top, stays within
    // +10 % of it (measured 3.912 mrad, +6 %). Far below the ±0.55 rad limit.
    let steer = column(&out.join("control.csv"), "steer_cmd_rad");
    let (v, kappa) = (
        column(&out.join("target.csv"), "v"),
        column(&out.join("target.csv"), "curvature"),
    );
    let k_v = 1500.0 * 1.5 / (110_000.0 * 2.7) - 1500.0 * 1.2 / (130_000.0 * 2.7);
    let delta_ss = v
        .iter()
        .zip(&kappa)
        .map(|(v, k)| (2.7 + k_v * v * v) * k.abs())
        .fold(0.0, f64::max);
    let steer_max = steer.iter().map(|d| d.abs()).fold(0.0, f64::max);
    assert!(
        steer_max >= 0.98 * delta_ss && steer_max <= 1.1 * delta_ss,
        "max |steer| {steer_max} vs steady-turn {delta_ss}"
    );
    // acceleration commands: regression detectors over the measured range −0.852..2.068 m/s²
    // (+3 %), inside the −6..3 m/s² limits (before the actuator-aware loop: −0.759..1.133; the
    // launch peak is the lag speed-up u = â + 2(a_des − â) meeting the target's 0.82 m/s² step)
    let accel = column(&out.join("control.csv"), "accel_cmd_mps2");
    let (amin, amax) = accel
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    regression(-amin, 0.8520, 0.03, "strongest braking command");
    regression(amax, 2.0684, 0.03, "strongest acceleration command");
    // no limit chattering: the lag speed-up (k = 2) doubles the ripple of the loop, measured
    // 752 reversals of the acceleration change in 9137 steps (k = 1: 60), median step at a
    // reversal 1.7e-3 m/s², largest 0.067 m/s²; regression detectors +3 % on both
    let steps: Vec<f64> = accel
        .windows(3)
        .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < -1e-6)
        .map(|w| (w[2] - w[1]).abs())
        .collect();
    let reversals = steps.len();
    assert!(reversals <= 775, "{reversals} reversals");
    let largest = steps.iter().fold(0.0_f64, |a, b| a.max(*b));
    regression(largest, 0.067, 0.03, "largest step at a reversal");
}

#[test]
fn highway100_at_a_tenth_of_a_second_keeps_lateral_near_3mm() {
    let tmp = tempfile::tempdir().unwrap();
    sttrack(tmp.path())
        .args([
            "simulate",
            "--scenario",
            "highway100",
            "--set",
            "dt=0.1",
            "--out",
            "o",
        ])
        .assert()
        .success();
    let lat = summary(&tmp.path().join("o"))["lateral"]["max_abs"]
        .as_f64()
        .unwrap();
    // regression detector: 2.807 mm measured with this code (+3 %), against 2.109 mm at 0.01 s
    regression(lat, 2.807e-3, 0.03, "max |lateral| at dt 0.1 s");
}

#[test]
fn same_scenario_and_seed_give_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    for d in ["a", "b"] {
        sttrack(tmp.path())
            .args([
                "simulate",
                "--scenario",
                "highway100",
                "--set",
                "localisation=real-vehicle",
            ])
            .args(["--set", "seed=7", "--out", d])
            .assert()
            .success();
    }
    for f in [
        "target.csv",
        "actual.csv",
        "errors.csv",
        "summary.json",
        "control.csv",
        "run.json",
    ] {
        let (a, b) = (
            fs::read(tmp.path().join("a").join(f)).unwrap(),
            fs::read(tmp.path().join("b").join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs");
    }
    sttrack(tmp.path())
        .args([
            "simulate",
            "--scenario",
            "highway100",
            "--set",
            "localisation=real-vehicle",
            "--set",
            "seed=8",
            "--out",
            "c",
        ])
        .assert()
        .success();
    assert_ne!(
        fs::read(tmp.path().join("a/actual.csv")).unwrap(),
        fs::read(tmp.path().join("c/actual.csv")).unwrap()
    );
}

#[test]
fn nine_test_field_scenarios_run() {
    let tmp = tempfile::tempdir().unwrap();
    // Regression detectors, +3 % over max |Δp| and max |lateral| measured with this code
    // (lateral +3 % or 0.1 mm on the straights, where it is exactly 0). Before latency
    // compensation, the actuator-aware loop and the anti-windup: max |Δp| 0.331–0.338 m; max
    // |lateral| 7.4–9.97 mm on the curves (now 9.6–15.5 mm: the steady-turn feedforward taken
    // after the 0.1 s steering delay costs up to 5 mm at 10 km/h on 10 m spirals, and gains
    // 0.8 mm at 100 km/h on highway100). Dead band: every
    // max |Δp| is below eq. 7's 0.5 m threshold, so eq. 7 never acts here.
    for (sc, ll_max, lat_max) in [
        ("straight_20", 0.0965, 0.0_f64),
        ("straight_25", 0.0953, 0.0),
        ("straight_30", 0.0976, 0.0),
        ("curve_10", 0.1015, 1.528e-2),
        ("curve_12", 0.0951, 1.361e-2),
        ("curve_15", 0.0959, 1.000e-2),
        ("mix2010", 0.0964, 1.547e-2),
        ("mix2512", 0.0955, 1.361e-2),
        ("mix3015", 0.0950, 9.601e-3),
    ] {
        sttrack(tmp.path())
            .args(["-q", "simulate", "--scenario", sc, "--out", sc])
            .assert()
            .success();
        let s = summary(&tmp.path().join(sc));
        let ll = s["lead_lag"]["max_abs"].as_f64().unwrap();
        let lat = s["lateral"]["max_abs"].as_f64().unwrap();
        assert!(ll < 0.5, "{sc}: max |Δp| {ll}");
        regression(ll, ll_max, 0.03, &format!("{sc} max |Δp|"));
        assert!(
            lat <= (lat_max * 1.03).max(1e-4),
            "{sc}: max |lateral| {lat} (recorded {lat_max})"
        );
    }
}

#[test]
fn divergence_writes_files_and_fails() {
    // the textbook 4-state LQR, blind to the actuator, at 0.1 s and 100 km/h
    let tmp = tempfile::tempdir().unwrap();
    sttrack(tmp.path())
        .args(["simulate", "--scenario", "highway100", "--set", "dt=0.1"])
        .args([
            "--set",
            "lqr.actuator_state=false",
            "--set",
            "lqr.delay_compensation=false",
            "--out",
            "d",
        ])
        .assert()
        .failure()
        .stderr(contains("diverged at t = "))
        .stderr(contains("lateral error"));
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(tmp.path().join("d/run.json")).unwrap()).unwrap();
    assert_eq!(run["status"]["status"], "diverged");
    assert!(tmp.path().join("d/actual.csv").is_file());
}

#[test]
fn bad_settings_fail_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    for (set, msg) in [
        ("comp.t_omega=0", "t_omega_s"),
        ("vehicle.mass_kg=-5", "mass_kg"),
        ("vehicle.wheelbase=3", "unknown setting `vehicle.wheelbase`"),
        ("controller=lqg", "unknown controller `lqg`"),
        ("vehicle=tractor", "unknown vehicle `tractor`"),
        ("seed=abc", "seed"),
        ("vehicle.steer_delay_s=1000", "steer_delay_s"),
    ] {
        sttrack(tmp.path())
            .args([
                "simulate",
                "--scenario",
                "highway100",
                "--set",
                set,
                "--out",
                "x",
            ])
            .assert()
            .failure()
            .stderr(contains(msg));
        assert!(!tmp.path().join("x").exists(), "{set} left output");
    }
}

/// `simulate --road FILE --speed` without a scenario file: esmini's straight 500 m road, lane −1
/// (3.07 m wide, so its centre line is y = −1.535 m), at 60 km/h; the same as the scenario file
/// holding those keys, byte for byte.
#[test]
fn simulate_a_road_file_without_a_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let road = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/esmini/straight_500m.xodr");
    let road = road.to_str().unwrap();
    sttrack(tmp.path())
        .args([
            "-q",
            "simulate",
            "--road",
            road,
            "--road-id",
            "1",
            "--lane",
            "-1",
        ])
        .args(["--speed", "60km/h", "--out", "cli", "--no-plots"])
        .assert()
        .success();
    let target = tmp.path().join("cli/target.csv");
    let (x, y, v) = (
        column(&target, "x"),
        column(&target, "y"),
        column(&target, "v"),
    );
    assert!(
        y.iter().all(|y| (y + 1.535).abs() < 1e-9),
        "{:?}",
        y.first()
    );
    assert!((x.last().unwrap() - 500.0).abs() < 1e-6, "{:?}", x.last());
    let vmax = v.iter().copied().fold(0.0, f64::max);
    assert!((vmax - 60.0 / 3.6).abs() < 1e-9, "{vmax}");
    let toml = format!(
        "[road]\nfile = {road:?}\nroad = \"1\"\nlane = -1\n\n[profile]\ndesired_speed = \"60km/h\"\n"
    );
    fs::write(tmp.path().join("s.toml"), toml).unwrap();
    sttrack(tmp.path())
        .args([
            "-q",
            "simulate",
            "--scenario",
            "s.toml",
            "--out",
            "file",
            "--no-plots",
        ])
        .assert()
        .success();
    for f in ["target.csv", "actual.csv", "errors.csv"] {
        assert_eq!(
            fs::read(tmp.path().join("cli").join(f)).unwrap(),
            fs::read(tmp.path().join("file").join(f)).unwrap(),
            "{f}"
        );
    }
    // a road without a speed, and neither a road nor a scenario, are one-line errors
    sttrack(tmp.path())
        .args(["simulate", "--road", road, "--out", "x"])
        .assert()
        .failure()
        .stderr(contains("--road needs --speed"));
    sttrack(tmp.path())
        .args(["simulate", "--out", "x"])
        .assert()
        .failure()
        .stderr(contains("--scenario"));
    assert!(!tmp.path().join("x").exists());
}

#[test]
fn scenario_file_sections() {
    let tmp = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper/straight_20.toml"
    ))
    .unwrap();
    let file = format!(
        "{text}\n[vehicle]\npreset = \"lincoln-mkz\"\nsteer_delay_s = 0.15\n\n[controller]\nname = \"speed-pid+comp\"\ncomp.t_omega_s = 2.0\n\n[simulation]\ndt = 0.02\nseed = 3\n"
    );
    fs::write(tmp.path().join("s.toml"), file).unwrap();
    sttrack(tmp.path())
        .args(["-q", "simulate", "--scenario", "s.toml", "--out", "o"])
        .assert()
        .success();
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(tmp.path().join("o/run.json")).unwrap()).unwrap();
    assert_eq!(run["vehicle"]["name"], "lincoln-mkz");
    assert_eq!(run["vehicle"]["steer_delay_s"], 0.15);
    assert_eq!(run["controller_name"], "speed-pid+comp");
    assert_eq!(run["controller"]["compensation"]["t_omega_s"], 2.0);
    assert_eq!(run["controller"]["longitudinal"]["station_loop"], false);
    assert_eq!(run["simulation"]["dt_s"], 0.02);
    fs::write(
        tmp.path().join("bad.toml"),
        format!("{text}\n[simulation]\ndt = \"fast\"\n"),
    )
    .unwrap();
    sttrack(tmp.path())
        .args(["simulate", "--scenario", "bad.toml", "--out", "b"])
        .assert()
        .failure()
        .stderr(contains(
            "bad: setting `simulation.dt_s` = fast: expected a duration (a number, with an optional unit: s, ms, min)",
        ));
}

#[test]
fn gains_json() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sttrack(tmp.path())
        .args([
            "gains",
            "--vehicle",
            "lincoln-mkz",
            "--speeds",
            "1,5,10,20,30",
        ])
        .assert()
        .success();
    let doc: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let d = doc["designs"].as_array().unwrap();
    assert_eq!(d.len(), 5);
    for e in d {
        assert_eq!(e["k"].as_array().unwrap().len(), 5);
        assert_eq!(e["a"].as_array().unwrap().len(), 5);
        assert!(e["dare_relative_residual"].as_f64().unwrap() < 1e-9);
        assert!(e["closed_loop_spectral_radius"].as_f64().unwrap() < 1.0);
    }
    // the same numbers as the scipy reference (lincoln-mkz, dt 0.01 s, 20 m/s, 5 states)
    let reference: serde_json::Value = serde_json::from_str(
        &fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sttrack/tests/reference/lqr_gains.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let case = reference["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| {
            c["vehicle"] == "lincoln-mkz"
                && c["dt"] == 0.01
                && c["v"] == 20.0
                && c["actuator_state"] == true
        })
        .unwrap();
    for (a, b) in d[3]["k"]
        .as_array()
        .unwrap()
        .iter()
        .zip(case["k"].as_array().unwrap())
    {
        assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-6);
    }
    sttrack(tmp.path())
        .args(["gains", "--speeds", "0"])
        .assert()
        .failure()
        .stderr(contains("positive"));
}

#[test]
fn demo_writes_everything_under_sttrack_demo() {
    let tmp = tempfile::tempdir().unwrap();
    sttrack(tmp.path())
        .arg("demo")
        .assert()
        .success()
        .stdout(contains("paper"))
        .stdout(contains("dual-pid"))
        .stdout(contains(
            "the paper's published §4 figures (not this run's): max |Δp| ≈ 1.21 m",
        ));
    let cmp = fs::read_to_string(tmp.path().join("sttrack-demo/comparison.csv")).unwrap();
    assert_eq!(cmp.lines().count(), 6);
    // the README's report.html: the five runs side by side, at the top of the demo's folder
    let html = fs::read_to_string(tmp.path().join("sttrack-demo/report.html")).unwrap();
    assert!(html.contains("comparison of 5 runs"), "{}", &html[..200]);
    for c in ["paper", "dual-pid", "speed-pid", "speed-pid+comp", "mpc"] {
        assert!(
            html.contains(&format!("\"{c}\"")),
            "{c} missing from report.html"
        );
    }
    for c in ["paper", "dual-pid", "speed-pid", "speed-pid+comp", "mpc"] {
        assert!(
            tmp.path()
                .join("sttrack-demo")
                .join(c)
                .join("summary.json")
                .is_file()
        );
    }
}

/// Issue 12's done-when cases on highway100 with `paper`, measured with this code; asserted at
/// +5 % over the measured values (and within the targets where reached):
///
/// | case | max \|Δp\|, m | max \|Δn\|, m | target |
/// |---|---|---|---|
/// | ideal sensing | 0.0843 | 0.0013 | ≤ 0.15 / ≤ 0.01 |
/// | `localisation.latency_s=0.1` | 0.0843 | 0.0013 | ≤ 0.30 / ≤ 0.05 |
/// | `localisation=real-vehicle` | 0.205 | 0.0698 | ≤ 0.40 / ≤ 0.06 (Δn not reached; 0.0978 without the heading filter) |
/// | the same with a 10 Hz GNSS 83 ms late, 20 ms jitter | 0.136 | 0.0598 | |
/// | plant C −30 %, 1800 kg, steer delay 0.15 s, accel lag 0.45 s, model `default` | 0.191 | 0.0355 | ≤ 0.5 / ≤ 0.10 |
#[test]
fn highway100_done_when_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let plant = [
        "vehicle.cf_n_per_rad=77000",
        "vehicle.cr_n_per_rad=91000",
        "vehicle.mass_kg=1800",
        "vehicle.steer_delay_s=0.15",
        "vehicle.accel_tau_s=0.45",
        "controller.model=default",
    ];
    let gnss = [
        "localisation=real-vehicle",
        "localisation.rate_hz=10",
        "localisation.latency_s=83ms",
        "localisation.latency_jitter_s=20ms",
    ];
    let cases: [(&str, &[&str], f64, f64); 5] = [
        ("ideal", &[], 0.0843, 0.0013),
        ("latency", &["localisation.latency_s=0.1"], 0.0843, 0.0013),
        ("real", &["localisation=real-vehicle"], 0.205, 0.0698),
        ("gnss", &gnss, 0.136, 0.0598),
        ("model", &plant, 0.191, 0.0355),
    ];
    for (name, sets, dp, dn) in cases {
        let mut c = sttrack(tmp.path());
        c.args(["-q", "simulate", "--scenario", "highway100", "--no-plots"]);
        for s in sets {
            c.args(["--set", s]);
        }
        c.args(["--out", name]).assert().success();
        let s = summary(&tmp.path().join(name));
        let got_dp = s["lead_lag"]["max_abs"].as_f64().unwrap();
        let got_dn = s["lateral"]["max_abs"].as_f64().unwrap();
        assert!(
            got_dp <= 1.05 * dp,
            "{name}: max |Δp| {got_dp} (recorded {dp})"
        );
        assert!(
            got_dn <= 1.05 * dn,
            "{name}: max |Δn| {got_dn} (recorded {dn})"
        );
    }
}

/// `simulate --replan`: the planned highway100 target re-sent every 10 s, each message made at
/// k·10 s with its times restarting at 0 (`epoch_s` = k·10) and arriving 0.1 s later. It
/// describes the motion the first target had, so the run and its judgement must be the plain
/// run's (max |Δp|, max |Δn| within 1e-6 m). A schedule whose arrival times go back is a
/// one-line error naming the file and the re-plan, with nothing written.
#[test]
fn simulate_replan_schedule_of_the_same_motion_changes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    sttrack(tmp.path())
        .args(["-q", "simulate", "--scenario", "highway100", "--no-plots"])
        .args(["--out", "plain"])
        .assert()
        .success();
    let text = fs::read_to_string(tmp.path().join("plain/target.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let rows: Vec<(f64, &str)> = lines
        .map(|l| {
            let (t, rest) = l.split_once(',').unwrap();
            (t.parse::<f64>().unwrap(), rest)
        })
        .collect();
    let mut schedule = String::from("arrives_s,epoch_s,target\n");
    for k in 1..9u32 {
        let made = f64::from(10 * k);
        let mut f = format!("{header}\n");
        for (t, rest) in rows.iter().filter(|(t, _)| *t >= made - 1e-9) {
            f.push_str(&format!("{},{rest}\n", t - made));
        }
        let name = format!("plan-{k}.csv");
        fs::write(tmp.path().join(&name), f).unwrap();
        schedule.push_str(&format!("{},{made},{name}\n", made + 0.1));
    }
    fs::write(tmp.path().join("replan.csv"), &schedule).unwrap();
    sttrack(tmp.path())
        .args(["-q", "simulate", "--scenario", "highway100", "--no-plots"])
        .args(["--replan", "replan.csv", "--out", "replanned"])
        .assert()
        .success();
    let (a, b) = (
        summary(&tmp.path().join("plain")),
        summary(&tmp.path().join("replanned")),
    );
    for series in ["lead_lag", "lateral"] {
        let (x, y) = (
            a[series]["max_abs"].as_f64().unwrap(),
            b[series]["max_abs"].as_f64().unwrap(),
        );
        assert!((x - y).abs() < 1e-6, "{series}: {x} plain, {y} re-planned");
    }
    // arrival times that go back
    let bad = schedule.replacen("20.1,20,", "5,20,", 1);
    fs::write(tmp.path().join("bad.csv"), bad).unwrap();
    sttrack(tmp.path())
        .args(["-q", "simulate", "--scenario", "highway100", "--no-plots"])
        .args(["--replan", "bad.csv", "--out", "bad"])
        .assert()
        .failure()
        .stderr(contains("bad.csv: re-plan 1: arrival time 5 s"));
    assert!(!tmp.path().join("bad").exists());
}
