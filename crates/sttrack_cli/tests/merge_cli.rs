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
    let assert = sttrack()
        .args(["merge", "simulate", "--plans"])
        .arg(&out)
        .arg("--out")
        .arg(&sim)
        .args(["--seeds", "1", "--controller", "paper"])
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    let runs = std::fs::read_to_string(sim.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 3, "{runs}");
    // issue 36 item 8: the printed figures say where they hold, and the closing line
    // compares like with like: the smallest margin it quotes is the smallest of runs.csv's
    // measured_min_margin_m (gap minus the gap required at the same instant)
    let col = |name: &str| {
        let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
        let i = header.iter().position(|h| *h == name).unwrap();
        runs.lines()
            .skip(1)
            .map(|l| l.split(',').nth(i).unwrap().parse::<f64>().unwrap())
            .collect::<Vec<f64>>()
    };
    let least = |v: Vec<f64>| v.into_iter().fold(f64::INFINITY, f64::min);
    let margin = least(col("measured_min_margin_m"));
    assert!(margin >= 0.0, "{runs}");
    assert!(
        stdout.contains(&format!(
            "no run had a measured gap below the gap required at the same instant anywhere in the lateral-overlap window (smallest margin {margin:.2} m)"
        )),
        "{stdout}"
    );
    let line = stdout.lines().find(|l| l.contains("m4 → r1:")).unwrap();
    let m4_gap = col("measured_min_gap_m")[0];
    let m4_margin = col("measured_min_margin_m")[0];
    assert!(
        line.contains("at the merge point: required ")
            && line.contains("over the lateral-overlap window: planned worst-case min gap ")
            && line.contains(&format!("measured min gap {m4_gap:.2} m"))
            && line.contains(&format!(
                "smallest measured margin {m4_margin:.2} m (gap − the gap required at the same instant)"
            )),
        "{line}"
    );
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

/// Every file of a directory with its bytes (sorted by name).
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// The shipped scenario with its `[spacing]` replaced and the road file's path made absolute,
/// written to `dir/merge.toml`.
fn scenario_with_spacing(dir: &Path, spacing: &str) -> PathBuf {
    let text = std::fs::read_to_string(scenario_dir().join("merge.toml"))
        .unwrap()
        .replace(
            "rule = \"time_gap\"\ntime_gap_s = 1.0\nstandstill_m = 2.0\n",
            spacing,
        )
        .replace(
            "file = \"highway_merge.xodr\"",
            &format!("file = {:?}", scenario_dir().join("highway_merge.xodr")),
        );
    assert!(text.contains(spacing));
    let sc = dir.join("merge.toml");
    std::fs::write(&sc, text).unwrap();
    sc
}

/// The cells of the pairs.csv row of `side` by column name.
fn pair_row(pairs: &str, side: &str) -> std::collections::BTreeMap<String, String> {
    let mut lines = pairs.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row = lines.find(|l| l.starts_with(side)).unwrap();
    header
        .iter()
        .map(|h| h.to_string())
        .zip(row.split(',').map(str::to_string))
        .collect()
}

/// Issue 36 item 1. A plan made with an RSS rule (ρ 0.5 s, a_accel 2, b_min 5, b_max 8 m/s²)
/// is checked by that rule when `--spacing` is not given. Hand-computed RSS (Shalev-Shwartz et
/// al. 2017, Definition 1) at the merge point, where the ramp vehicle and the mainline are
/// both at the merge speed v = 250/9 m/s:
/// `d = v ρ + ½ a ρ² + (v + ρ a)² / (2 b_min) − v² / (2 b_max)` = 13.889 + 0.25 + 82.827 −
/// 48.225 = 48.741 m, plus the leader's lag 1.0 m and the follower's lead 0.5 m: 50.241 m
/// (the time-gap default would say 1.5 + 2 + 27.78 = 31.28 m). The plan directory is
/// byte-identical afterwards, and `--out` equal to it is refused in one line.
#[test]
fn check_judges_a_plan_by_its_own_rule_and_never_overwrites_it() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scenario_with_spacing(
        tmp.path(),
        "rule = \"rss\"\nresponse_time_s = 0.5\naccel_max_mps2 = 2.0\nbrake_min_mps2 = 5.0\nbrake_max_mps2 = 8.0\n",
    );
    let out = tmp.path().join("plan");
    sttrack()
        .args(["merge", "plan", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let before = snapshot(&out);
    let env = tmp.path().join("env.toml");
    std::fs::write(
        &env,
        "[default]\nmax_lead_m = 0.5\nmax_lag_m = 1.0\nmax_lateral_m = 0.1\n",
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
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains(
            "spacing rule rss (response_time_s 0.5, accel_max_mps2 2, brake_min_mps2 5, brake_max_mps2 8), the plan's, from"
        ),
        "{stdout}"
    );
    let (rho, a, b_min, b_max) = (0.5, 2.0, 5.0, 8.0);
    let rss = |v_rear: f64, v_front: f64| {
        (v_rear * rho + 0.5 * a * rho * rho + (v_rear + rho * a).powi(2) / (2.0 * b_min)
            - v_front * v_front / (2.0 * b_max))
            .max(0.0)
    };
    let v = 250.0_f64 / 9.0;
    let pairs = std::fs::read_to_string(check.join("pairs.csv")).unwrap();
    for side in ["ahead", "behind"] {
        let row = pair_row(&pairs, side);
        let num = |k: &str| row[k].parse::<f64>().unwrap();
        // the plan's speeds at the merge point (the follower's crossing)
        let (v_f, v_l) = (num("follower_speed_mps"), num("leader_speed_mps"));
        assert!(
            (v_f - v).abs() < 0.01 && (v_l - v).abs() < 0.01,
            "{v_f} {v_l}"
        );
        let want = 1.0 + 0.5 + rss(v_f, v_l);
        let got = num("required_gap_m");
        assert!((got - want).abs() < 1e-6, "{side}: {got} against {want}");
        assert!((got - 50.241).abs() < 0.1, "{side}: {got}");
    }
    assert_eq!(json(&check.join("summary.json"))["spacing"]["rule"], "rss");
    assert_eq!(
        snapshot(&out),
        before,
        "the check changed the plan directory"
    );
    // --out = the plan directory: refused, one line, nothing written anywhere
    let entries = || {
        let mut v: Vec<_> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        v.sort();
        v
    };
    let around = entries();
    let assert = sttrack()
        .args(["merge", "check", "--plans"])
        .arg(&out)
        .arg("--envelopes")
        .arg(&env)
        .arg("--out")
        .arg(tmp.path().join("./plan"))
        .assert()
        .failure();
    let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("is the plan directory"), "{stderr}");
    assert_eq!(snapshot(&out), before);
    assert_eq!(entries(), around);
    // an explicit rule on the command line wins and is named
    let assert = sttrack()
        .args(["merge", "check", "--plans"])
        .arg(&out)
        .arg("--envelopes")
        .arg(&env)
        .arg("--out")
        .arg(tmp.path().join("check-tg"))
        .args(["--spacing", "time-gap"])
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains(
            "spacing rule time_gap (time_gap_s 1, standstill_m 2), from the command line"
        ),
        "{stdout}"
    );
    let pairs = std::fs::read_to_string(tmp.path().join("check-tg/pairs.csv")).unwrap();
    let got: f64 = pair_row(&pairs, "ahead")["required_gap_m"].parse().unwrap();
    // the follower drives the plan's 100 km/h at the merge point to within 0.1 mm/s
    assert!((got - (1.5 + 2.0 + v)).abs() < 1e-4, "{got}");
}

fn ex_entry_exit() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sttrack_io/tests/fixtures/asam_qc_opendrive/merge_entry_fast_ramp.toml")
}

/// The first number after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text.find(key).unwrap_or_else(|| panic!("{key} in {text}")) + key.len()..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .unwrap_or(rest.len());
    rest[..end].parse().unwrap()
}

/// Issue 36 item 2. On ASAM's Ex_Entry_Exit with the ramp vehicle 40 m down the on-ramp at
/// 25 m/s (`merge_entry_fast_ramp.toml`) no car can follow the plan: `merge plan` refuses it
/// in one line naming the vehicle, the station, v²/R needed against the allowed 2 m/s² and
/// what would work, and writes nothing. The figure is checked by hand from the speed and
/// radius it names, and the radius against the file: road 292's arcs have radii 1/0.018718 =
/// 53.4 m and 1/0.030773 = 32.5 m (and 39.9 m), the centre line of lane −1 (inside the right
/// turn) a few metres less. Starting the ramp vehicle after the station the message names
/// gives a plan.
#[test]
fn an_impossible_ramp_plan_is_refused_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    let assert = sttrack()
        .args(["merge", "plan", "--scenario"])
        .arg(ex_entry_exit())
        .arg("--out")
        .arg(&out)
        .assert()
        .failure();
    let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    // the road notes (routes, joints) come first; the refusal is one line, the last
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert_eq!(stderr.lines().last(), errors.first().copied(), "{stderr}");
    assert!(
        stderr.contains("merge_entry_fast_ramp.toml: vehicle `r1` at station "),
        "{stderr}"
    );
    assert!(!out.exists());
    let v = number_after(&stderr, "lateral acceleration v²/R = (");
    let r = number_after(&stderr, "m/s)² / ");
    let needed = number_after(&stderr, " m = ");
    assert!(
        (needed - v * v / r).abs() < 0.05,
        "{v}²/{r} = {} against {needed}",
        v * v / r
    );
    assert!(
        stderr.contains("m/s² needed, 2.00 m/s² allowed"),
        "{stderr}"
    );
    let arcs = [
        1.0 / 0.018_717_933_839_591_05,
        1.0 / 0.030_773_397_013_749_55,
        1.0 / 0.025_070_447_958_764_126,
    ];
    assert!(
        arcs.iter().any(|a| (a - 4.0..=*a).contains(&r)),
        "radius {r} is no lane radius of road 292's arcs {arcs:?}"
    );
    // the curve's own speed limit, √(2 · R)
    let allowed = number_after(&stderr, "the curve allows at most ");
    assert!((allowed - (2.0 * r).sqrt()).abs() < 0.02, "{allowed}");
    // what would work: a start after the named station
    let after = number_after(&stderr, "start the ramp vehicle after ramp station ");
    let text = std::fs::read_to_string(ex_entry_exit())
        .unwrap()
        .replace(
            "station_m = 40.0",
            &format!("station_m = {}", after.ceil() + 1.0),
        )
        .replace(
            "file = \"Ex_Entry_Exit.xodr\"",
            &format!(
                "file = {:?}",
                ex_entry_exit().with_file_name("Ex_Entry_Exit.xodr")
            ),
        );
    let sc = tmp.path().join("later.toml");
    std::fs::write(&sc, text).unwrap();
    let assert = sttrack()
        .args(["merge", "plan", "--scenario"])
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains(": safe"), "{stdout}");
}

/// Issue 36 item 2: a run below the required gap makes `merge simulate` fail after writing
/// its outputs, saying they are the evidence. The plan's summary.json is hand-edited to a
/// 3 s time gap (2 + 3 · 27.78 = 85.3 m required, against the planned ~31 m behind m4):
/// `merge simulate` judges by the plan's rule, so the run violates it.
#[test]
fn simulate_fails_on_a_violation_after_writing_the_evidence() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    plan(&out);
    let summary = out.join("summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    let edited = text.replacen("\"time_gap_s\": 1.0", "\"time_gap_s\": 3.0", 1);
    assert_ne!(text, edited);
    std::fs::write(&summary, edited).unwrap();
    let sim = tmp.path().join("sim");
    let assert = sttrack()
        .args(["merge", "simulate", "--plans"])
        .arg(&out)
        .arg("--out")
        .arg(&sim)
        .args(["--seeds", "1"])
        .assert()
        .failure();
    let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("1 of 1 runs violated the merge") && stderr.contains("are the evidence"),
        "{stderr}"
    );
    assert!(
        stdout.contains("spacing rule time_gap (time_gap_s 3, standstill_m 2), the plan's")
            && stdout.contains("VIOLATION seed 0: m4 → r1"),
        "{stdout}"
    );
    let runs = std::fs::read_to_string(sim.join("runs.csv")).unwrap();
    assert!(runs.lines().any(|l| l.ends_with(",true")), "{runs}");
    assert_eq!(
        json(&sim.join("summary.json"))["spacing"]["time_gap_s"],
        3.0
    );
}

/// Issue 36 item 8: `merge simulate` shows a progress bar on a terminal (the book's promise
/// for long work). The binary runs under `script` (util-linux), which gives it a
/// pseudo-terminal; the MPC over 7 vehicles takes well over the bar's one-second delay.
#[test]
fn simulate_shows_a_progress_bar_on_a_terminal() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("plan");
    plan(&out);
    let bin = assert_cmd::cargo::cargo_bin("sttrack");
    let cmd = format!(
        "stty cols 150; exec {:?} merge simulate --plans {:?} --out {:?} --controller mpc --seeds 1",
        bin,
        out,
        tmp.path().join("sim")
    );
    let run = std::process::Command::new("script")
        .args(["-q", "-e", "-c", &cmd, "/dev/null"])
        .output()
        .expect("`script` (util-linux) runs the binary on a pseudo-terminal: apt-get install util-linux");
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{text}");
    assert!(
        text.contains("merge simulate (mpc): seed 0,") && text.contains("/7 ("),
        "no progress bar in {text}"
    );
    // without a terminal (assert_cmd's pipes) there is none
    let assert = sttrack()
        .args(["merge", "simulate", "--plans"])
        .arg(&out)
        .arg("--out")
        .arg(tmp.path().join("sim2"))
        .args(["--seeds", "1", "--controller", "paper"])
        .assert()
        .success();
    assert!(assert.get_output().stderr.is_empty());
}
