//! `sttrack merge cosim` end to end with SUMO. Needs SUMO in the workspace `.venv` (or
//! `SUMO_HOME` / `PATH`): `python3 -m venv .venv && .venv/bin/pip install -r
//! scripts/requirements-test.txt`; without it the runs fail with that instruction.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario() -> PathBuf {
    root().join("scenarios/merge/highway_merge_100/merge.toml")
}

/// `--sumo` pointing at the workspace venv when it has SUMO (else SUMO_HOME / PATH decide).
fn sumo_args() -> Vec<String> {
    let v = root().join(".venv/bin/sumo");
    if v.is_file() {
        vec!["--sumo".into(), v.display().to_string()]
    } else {
        Vec::new()
    }
}

fn cosim(out: &Path, cache: &Path, duration: &str, seed: &str) -> std::process::Output {
    Command::cargo_bin("sttrack")
        .unwrap()
        .args(["merge", "cosim", "--scenario"])
        .arg(scenario())
        .args([
            "--duration",
            duration,
            "--demand",
            "mainline=1500/h,ramp=400/h",
        ])
        .args(["--seed", seed, "--step", "0.05s", "--out"])
        .arg(out)
        .arg("--cache")
        .arg(cache)
        .args(sumo_args())
        .output()
        .unwrap()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn run_180(tmp: &Path, name: &str) -> (PathBuf, serde_json::Value) {
    let out = tmp.join(name);
    let o = cosim(&out, &tmp.join("cache"), "180s", "7");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = json(&out.join("summary.json"));
    (out, s)
}

#[test]
fn three_minutes_at_1500_plus_400_merge_plan_safe_slots_and_repeat_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, s) = run_180(tmp.path(), "a");
    assert!(s["merges"].as_u64().unwrap() >= 1, "{s}");
    assert!(s["coordinated_merges"].as_u64().unwrap() >= 1, "{s}");
    assert_eq!(s["diverged"], 0, "{s}");
    // issue 15's done-when: no collision, no merge pair below the spacing rule's gap, measured
    // where the ramp vehicle's front enters the mainline lane (SUMO is told the lane sttrack
    // drives it in); without the lane-change gate `ramp_cav.10`, re-planned behind a braking
    // `mainline_cav.29`, entered 11.7 m behind it where 15.6 m were required
    assert_eq!(s["collisions"], 0, "{s}");
    assert_eq!(s["gaps_below_required"], 0, "{s}");
    assert!(s["gate_deferrals"].as_u64().unwrap() >= 1, "{s}");
    for f in [
        "sumo-fcd.xml",
        "sumo-ssm.xml",
        "vehicles.csv",
        "merges.csv",
        "time-space.svg",
        "time-space.png",
        "report.html",
    ] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    // the report: the time–space figure first, then the summary's figures as named rows
    // with units, rounded (the mean delay to 0.01 s, the throughput to 1 veh/h)
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    let row = |name: &str, value: String, unit: &str| {
        format!("<tr><td>{name}</td><td>{value}</td><td>{unit}</td></tr>")
    };
    let f = |k: &str| s[k].as_f64().unwrap();
    for want in [
        row("collisions", "0".into(), ""),
        row("merges", s["merges"].to_string(), ""),
        row("delay, mean", format!("{:.2}", f("delay_mean_s")), "s"),
        row(
            "throughput",
            format!("{:.0}", f("throughput_veh_h")),
            "veh/h",
        ),
        row("version", s["sumo"].as_str().unwrap().into(), ""),
    ] {
        assert!(html.contains(&want), "report.html lacks {want}");
    }
    assert!(!html.contains("<td>{"), "no JSON object as a value");
    assert!(html.find("<svg").unwrap() < html.find("Key figures").unwrap());
    assert!(html.contains("merge station") && html.contains("merge planned by the coordinator"));
    // every coordinated merge pair was planned with at least the safe distance
    let merges = std::fs::read_to_string(a.join("merges.csv")).unwrap();
    let mut rows = 0;
    for line in merges.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c[2] != "true" || c[5].is_empty() || c[10].is_empty() {
            continue;
        }
        rows += 1;
        let required: f64 = c[8].parse().unwrap();
        let planned: f64 = c[10].parse().unwrap();
        assert!(planned >= required - 0.05, "{line}");
    }
    assert!(rows >= 1);
    // same seed: byte-identical summary
    let (b, _) = run_180(tmp.path(), "b");
    assert_eq!(
        std::fs::read(a.join("summary.json")).unwrap(),
        std::fs::read(b.join("summary.json")).unwrap()
    );
    // the two runs compared: one group of two runs of one strategy, at the runs' figures
    let cmp = tmp.path().join("cmp");
    let o = Command::cargo_bin("sttrack")
        .unwrap()
        .args(["merge", "compare"])
        .args([&a, &b])
        .arg("--out")
        .arg(&cmp)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(cmp.join("comparison.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 1, "{csv}");
    let r = &rows[0];
    assert_eq!(
        (r[0], r[1], r[2], r[3]),
        ("paper + scenario envelopes", "1500", "400", "2")
    );
    let q: f64 = r[4].parse().unwrap();
    assert!(
        (q - s["throughput_veh_h"].as_f64().unwrap()).abs() < 0.05,
        "{csv}"
    );
    assert_eq!(r[10], (2 * s["merges"].as_u64().unwrap()).to_string());
    assert!(cmp.join("capacity.svg").is_file() && cmp.join("capacity.png").is_file());
    // one demand level: a bar, not a line over 1899.5–1900.5 veh/h
    let capacity = std::fs::read_to_string(cmp.join("capacity.svg")).unwrap();
    assert!(capacity.contains("at a demand of 1900 veh/h"), "{capacity}");
    assert!(!capacity.contains("1899.5"), "{capacity}");
    assert!(
        String::from_utf8_lossy(&o.stdout)
            .contains("| 1500 + 400 | paper + scenario envelopes | 2 |")
    );
}

/// docs/src/cosim.md with its whitespace collapsed (the chapter wraps its lines anywhere).
fn chapter() -> String {
    let text = std::fs::read_to_string(root().join("docs/src/cosim.md")).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Fails unless the co-simulation chapter states `want` (a figure as just measured).
fn chapter_states(chapter: &str, want: &str) {
    assert!(
        chapter.contains(want),
        "docs/src/cosim.md must state `{want}`, as this build and the SUMO installed measure \
         it: re-measure and update the chapter"
    );
}

/// The co-simulation chapter's 180 s run (seed 7, 1500 + 400 veh/h, the chapter's command)
/// as this build and the installed SUMO measure it: the chapter states each figure, the SUMO
/// version and the number of SUMO's "emergency stop at the end of lane" warnings.
#[test]
fn the_cosim_chapter_states_its_180_s_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, s) = run_180(tmp.path(), "a");
    let book = chapter();
    let u = |k: &str| s[k].as_u64().unwrap();
    let f = |k: &str| s[k].as_f64().unwrap();
    assert_eq!(s["merges"], s["coordinated_merges"], "{s}");
    assert_eq!(
        (u("collisions"), u("gaps_below_required"), u("no_safe_slot")),
        (0, 0, 0)
    );
    let log = std::fs::read_to_string(dir.join("sumo-log.txt")).unwrap();
    let stops = log
        .matches("performs emergency stop at the end of lane")
        .count();
    for want in [
        format!("`\"sumo\": {}`", s["sumo"]),
        format!("with {}", s["sumo"].as_str().unwrap()),
        format!(
            "{} vehicles, **0 collisions, {} merge pair{} below",
            u("vehicles"),
            u("gaps_below_required"),
            if u("gaps_below_required") == 1 {
                ""
            } else {
                "s"
            }
        ),
        format!(
            "{} merges, all {} planned by the coordinator",
            u("merges"),
            u("merges")
        ),
        format!(
            "{} re-plans, {} holds, {} guard episodes, {} lane changes made to wait",
            u("replans"),
            u("held"),
            u("guard_actions"),
            u("gate_deferrals")
        ),
        format!(
            "{} re-checks that found a slot infeasible",
            u("infeasible_kept")
        ),
        format!("throughput {:.0} veh/h", f("throughput_veh_h")),
        format!(
            "delay mean {:.2} s / p95 {:.2} s ({} arrived)",
            f("delay_mean_s"),
            f("delay_p95_s"),
            u("arrived")
        ),
        format!("min merge PET {:.2} s", f("min_merge_pet_s")),
        format!("SSM min TTC {:.2} s", f("min_ttc_s")),
        format!("{} emergency brakings", u("emergency_braking")),
        format!("({stops} in the 180 s run)"),
    ] {
        chapter_states(&book, &want);
    }
}

/// The chapter's sentence for a ten-minute run of `seed`, from its summary.
fn ten_minute_sentence(seed: u64, s: &serde_json::Value) -> String {
    format!(
        "seed {seed}: {} vehicles, {} merges, {:.0} veh/h, delay {:.2} / {:.2} s ({} pair",
        s["vehicles"],
        s["merges"],
        s["throughput_veh_h"].as_f64().unwrap(),
        s["delay_mean_s"].as_f64().unwrap(),
        s["delay_p95_s"].as_f64().unwrap(),
        s["gaps_below_required"]
    )
}

/// The chapter's ten-minute runs of seeds 7 and 3 (seed 11 has its own test below): safe
/// (no merge pair below the spacing rule's gap where the ramp vehicle enters the lane; 4 and
/// 9 before the lane-change gate), every merge coordinated, and stated in the chapter as
/// measured.
#[test]
fn the_cosim_chapter_states_its_ten_minute_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let book = chapter();
    for seed in ["7", "3"] {
        let out = tmp.path().join(seed);
        let o = cosim(&out, &tmp.path().join("cache"), "10min", seed);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = json(&out.join("summary.json"));
        assert_eq!(
            (s["collisions"].as_u64(), s["gaps_below_required"].as_u64()),
            (Some(0), Some(0)),
            "{s}"
        );
        assert_eq!(s["diverged"], 0, "{s}");
        assert_eq!(s["merges"], s["coordinated_merges"], "{s}");
        chapter_states(&book, &ten_minute_sentence(seed.parse().unwrap(), &s));
    }
}

/// Ten minutes at 1500 + 400 veh/h with seed 11: before the coordinator's connected vehicles
/// kept their lanes, the guard could brake harder and braked slots resumed their speed, this
/// run had 2 collisions and 7 merge pairs below the spacing rule's gap (measured at the
/// acceleration lane's end); measured where the ramp vehicle enters the lane, 4 pairs before
/// the lane-change gate, 0 with it.
#[test]
fn ten_minutes_at_1500_plus_400_with_seed_11_are_safe() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = cosim(&out, &tmp.path().join("cache"), "10min", "11");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["collisions"], 0, "{s}");
    assert_eq!(s["gaps_below_required"], 0, "{s}");
    assert_eq!(s["diverged"], 0, "{s}");
    assert_eq!(s["merges"], s["coordinated_merges"], "{s}");
    assert!(s["merges"].as_u64().unwrap() >= 30, "{s}");
    chapter_states(&chapter(), &ten_minute_sentence(11, &s));
}

#[test]
fn compare_of_a_directory_without_a_summary_is_a_one_line_error_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = tmp.path().join("cmp");
    let o = Command::cargo_bin("sttrack")
        .unwrap()
        .args(["merge", "compare"])
        .arg(&empty)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("summary.json"), "{err}");
    assert!(!out.exists());
}

#[test]
fn ninety_seconds_at_1500_plus_400_are_safe_with_guard_and_hold_acting() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = cosim(&out, &tmp.path().join("cache"), "90s", "7");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["collisions"], 0, "{s}");
    assert_eq!(s["gaps_below_required"], 0, "{s}");
    assert!(s["merges"].as_u64().unwrap() >= 1, "{s}");
    // the printed line says what summary.json has (issue 36: it printed `min PET –` while
    // summary.json had min_merge_pet_s 1.208)
    let line = String::from_utf8_lossy(&o.stdout);
    let pet = s["min_merge_pet_s"].as_f64().expect("a merge PET");
    assert!(
        line.contains(&format!("min merge PET {pet:.2} s")),
        "{line}"
    );
    // SUMO's warnings as its log has them, counted here by grep-like matching of the log
    let log = std::fs::read_to_string(out.join("sumo-log.txt")).unwrap();
    let w = &s["sumo_warnings"];
    assert_sumo_warnings(&log, w);
    assert!(
        line.contains(&format!(
            "SUMO: {} emergency brakings",
            w["emergency_brakings"]
        )),
        "{line}"
    );
    // the safety mechanisms were exercised, not bypassed: ramp vehicles were held and the
    // following guard braked
    assert!(s["held"].as_u64().unwrap() >= 1, "{s}");
    assert!(s["guard_actions"].as_u64().unwrap() >= 1, "{s}");
    // nobody was released into traffic without a safe slot
    assert_eq!(s["no_safe_slot"], 0, "{s}");
}

#[test]
fn missing_sumo_is_a_one_line_error_naming_the_install_step() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::cargo_bin("sttrack")
        .unwrap()
        .args(["merge", "cosim", "--scenario"])
        .arg(scenario())
        .args(["--duration", "10s", "--sumo", "/nonexistent/sumo", "--out"])
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("SUMO not found"), "{err}");
    assert!(
        err.contains("pip install -r scripts/requirements-test.txt"),
        "{err}"
    );
    assert!(!tmp.path().join("out").exists());
}

/// Children of a process (Linux `/proc`).
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

#[test]
fn sumo_dying_mid_run_is_a_one_line_error_and_the_output_is_marked_incomplete() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let bin = assert_cmd::cargo::cargo_bin("sttrack");
    let child = std::process::Command::new(bin)
        .args(["merge", "cosim", "--scenario"])
        .arg(scenario())
        .args(["--duration", "60min", "--out"])
        .arg(&out)
        .arg("--cache")
        .arg(tmp.path().join("cache"))
        .args(sumo_args())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait for SUMO to start, let it run, kill it (by its pid)
    let start = Instant::now();
    let sumo = loop {
        // netconvert runs first; wait for the `sumo` process itself
        if let Some(p) = children(child.id()).into_iter().find(|p| {
            std::fs::read_to_string(format!("/proc/{p}/comm")).is_ok_and(|c| c.trim() == "sumo")
        }) {
            break p;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "SUMO never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    std::thread::sleep(Duration::from_secs(2));
    let st = std::process::Command::new("kill")
        .args(["-9", &sumo.to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("SUMO stopped at t = "), "{err}");
    assert!(err.contains("marked INCOMPLETE"), "{err}");
    assert!(out.join("INCOMPLETE").is_file());
    assert!(!out.join("summary.json").exists());
}

/// `evaluate` judges any SUMO run: 40 s of SUMO's own drivers (`--cav-share 0`), the target one
/// mainline vehicle of the FCD output and the actual another. Where the target drives straight
/// (the mainline), the lead–lag and lateral deviations are the other car's offset resolved along
/// and across the target's heading at the same instant: `Δp = d·(cos h, sin h)`,
/// `Δn = d·(−sin h, cos h)` with `d` = actual − target position; checked against that for every
/// judged sample. Without a vehicle the error lists the file's vehicles.
#[test]
fn evaluate_judges_sumo_fcd_output() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cs");
    let o = Command::cargo_bin("sttrack")
        .unwrap()
        .args(["merge", "cosim", "--scenario"])
        .arg(scenario())
        .args([
            "--duration",
            "40s",
            "--demand",
            "mainline=1500/h,ramp=400/h",
        ])
        .args(["--cav-share", "0", "--seed", "7", "--out"])
        .arg(&out)
        .arg("--cache")
        .arg(tmp.path().join("cache"))
        .args(sumo_args())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // no connected vehicle: nothing of sttrack's ran, and summary.json says so (it said
    // "coordinated": true, "controller": "paper")
    let s = json(&out.join("summary.json"));
    assert_eq!(s["coordinated"], false, "{s}");
    assert_eq!(s["controller"], "none", "{s}");
    assert_eq!(s["coordinated_merges"], 0, "{s}");
    let log = std::fs::read_to_string(out.join("sumo-log.txt")).unwrap();
    assert_sumo_warnings(&log, &s["sumo_warnings"]);
    let fcd = out.join("sumo-fcd.xml");
    let (lead, follow) = ("mainline_human.1", "mainline_human.2");
    let ev = tmp.path().join("ev");
    Command::cargo_bin("sttrack")
        .unwrap()
        .arg("evaluate")
        .arg("--target")
        .arg(&fcd)
        .args(["--target-vehicle", lead, "--actual"])
        .arg(&fcd)
        .args(["--actual-vehicle", follow, "--no-plots", "--out"])
        .arg(&ev)
        .assert()
        .success();
    let target = sttrack_io::sumo_fcd::read_fcd(&fcd, lead, [0.0, 0.0]).unwrap();
    let actual = sttrack_io::sumo_fcd::read_fcd(&fcd, follow, [0.0, 0.0]).unwrap();
    let at = |tr: &sttrack::Trajectory, t: f64| {
        tr.samples()
            .iter()
            .find(|s| (s.t - t).abs() < 1e-9)
            .copied()
    };
    let errors = std::fs::read_to_string(ev.join("errors.csv")).unwrap();
    let mut checked = 0;
    for line in errors.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let t: f64 = c[0].parse().unwrap();
        let (Some(g), Some(a)) = (at(&target, t), at(&actual, t)) else {
            continue;
        };
        // straight driving: the target's heading is the same a step before and after
        let straight = [t - 0.5, t + 0.5]
            .iter()
            .all(|&u| at(&target, u).is_some_and(|n| (n.heading - g.heading).abs() < 1e-12));
        if !straight {
            continue;
        }
        let (dx, dy) = (a.x - g.x, a.y - g.y);
        let (sh, ch) = g.heading.sin_cos();
        let dp: f64 = c[5].parse().unwrap();
        let dn: f64 = c[6].parse().unwrap();
        assert!((dp - (dx * ch + dy * sh)).abs() < 1e-6, "{line}");
        assert!((dn - (-dx * sh + dy * ch)).abs() < 1e-6, "{line}");
        checked += 1;
    }
    assert!(checked >= 20, "{checked} straight samples");
    // no vehicle chosen: a one-line error listing the vehicles
    let o = Command::cargo_bin("sttrack")
        .unwrap()
        .arg("evaluate")
        .arg("--target")
        .arg(&fcd)
        .arg("--actual")
        .arg(&fcd)
        .arg("--out")
        .arg(tmp.path().join("none"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("choose a vehicle with --target-vehicle ID (vehicles: mainline_human.0, "),
        "{err}"
    );
    assert!(!tmp.path().join("none").exists());
}

/// A user's merge scenario: the shipped one with its road replaced by `road` (OpenDRIVE file,
/// routes and lanes), the merge at `merge_m` and the ramp vehicle starting at `ramp_m`.
fn user_scenario(
    dir: &Path,
    xodr: &Path,
    [main_route, main_lane, ramp_route, ramp_lane]: [&str; 4],
    merge_m: f64,
    ramp_m: f64,
) -> PathBuf {
    let text = std::fs::read_to_string(scenario()).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let l = match line.split_once(" = ").map(|(k, _)| k) {
            Some("reference_station_m" | "merge_station_m") => {
                format!("{} = {merge_m:?}", line.split_once(" = ").unwrap().0)
            }
            Some("file") => format!("file = {:?}", xodr.display().to_string()),
            Some("mainline_route") => format!("mainline_route = {main_route}"),
            Some("mainline_lane") => format!("mainline_lane = {main_lane}"),
            Some("ramp_route") => format!("ramp_route = {ramp_route}"),
            Some("ramp_lane") => format!("ramp_lane = {ramp_lane}"),
            Some("station_m") => format!("station_m = {ramp_m:?}"),
            _ => line.to_owned(),
        };
        out.push_str(&l);
        out.push('\n');
    }
    let p = dir.join("user-merge.toml");
    std::fs::write(&p, out).unwrap();
    p
}

fn fixture(rel: &str) -> PathBuf {
    root().join("crates/sttrack_io/tests/fixtures").join(rel)
}

/// `sttrack merge cosim` on `scenario` with a short, light run and the given extra arguments.
fn cosim_on(scenario: &Path, tmp: &Path, extra: &[&str]) -> std::process::Output {
    Command::cargo_bin("sttrack")
        .unwrap()
        .args(["merge", "cosim", "--scenario"])
        .arg(scenario)
        .args(["--out"])
        .arg(tmp.join("out"))
        .arg("--cache")
        .arg(tmp.join("cache"))
        .args(sumo_args())
        .args(extra)
        .output()
        .unwrap()
}

/// The `netconvert` of the workspace venv (or of `SUMO_HOME`), as the tests find SUMO.
fn netconvert() -> (PathBuf, PathBuf) {
    let t = sttrack_sumo::locate::locate(None, &[root().join(".venv/bin")])
        .unwrap_or_else(|e| panic!("{e}"));
    (t.netconvert, t.home)
}

/// ASAM's Ex_Entry_Exit: netconvert refuses the file. The error carries netconvert's own
/// error lines (each line netconvert prints when run by hand, found here by running it) and
/// names the two constructs: centre lanes without `type` and the direct junctions 1 and 2.
#[test]
fn ex_entry_exit_shows_netconverts_reasons_and_the_constructs_it_cannot_take() {
    let tmp = tempfile::tempdir().unwrap();
    let xodr = fixture("asam_qc_opendrive/Ex_Entry_Exit.xodr");
    let sc = user_scenario(
        tmp.path(),
        &xodr,
        ["[\"315\", \"313\"]", "-3", "[\"292\", \"313\"]", "-1"],
        400.0,
        100.0,
    );
    let o = cosim_on(&sc, tmp.path(), &["--duration", "10s"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let (nc, home) = netconvert();
    let by_hand = std::process::Command::new(nc)
        .env("SUMO_HOME", home)
        .arg("--opendrive-files")
        .arg(&xodr)
        .arg("-o")
        .arg(tmp.path().join("by-hand.net.xml"))
        .output()
        .unwrap();
    assert!(!by_hand.status.success());
    let lines = String::from_utf8_lossy(&by_hand.stderr).into_owned();
    let errors: Vec<&str> = lines.lines().filter(|l| l.starts_with("Error:")).collect();
    assert!(errors.len() >= 2, "{lines}");
    for e in errors {
        assert!(err.contains(e), "{e} missing from: {err}");
    }
    assert!(err.contains("Quitting (on error)."), "{err}");
    assert!(
        err.contains(
            "centre lanes (lane 0) without a `type` on roads 300, 305, 308, 313, 292, 315"
        ),
        "{err}"
    );
    assert!(
        err.contains("direct junctions 1, 2 (type=\"direct\""),
        "{err}"
    );
    assert!(!tmp.path().join("out").exists());
}

/// CARLA's Town06 as a user's merge scenario: lane −7 of roads 39/1190/40 merging into −6
/// at `merge_m`, the ramp vehicle from 100 m.
fn town06_scenario(dir: &Path, merge_m: f64) -> PathBuf {
    let route = "[\"39\", \"1190\", \"40\"]";
    user_scenario(
        dir,
        &fixture("carla/Town06.xodr"),
        [route, "-6", route, "-7"],
        merge_m,
        100.0,
    )
}

/// CARLA's Town06, lane −7 of roads 39/1190/40 merging into −6, the merge at 350 m. The mapped
/// road is 50.49 + 55.65 + 470.58 = 576.72 m long (the file's road lengths). The acceleration
/// lane ends 50 m after the merge station and at least 10 m into the extension after the
/// road, so the merge station must lie above 576.72 − 50 + 10 = 536.72 m; the scenario's
/// mainline ends 1500 m (extend_m) after the road and must hold the lane's end and the 500 m
/// exit: at most 576.72 + 1500 − 50 − 500 = 1526.72 m.
#[test]
fn town06_merge_too_far_before_the_road_end_names_the_valid_range() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = town06_scenario(tmp.path(), 350.0);
    let o = cosim_on(&sc, tmp.path(), &["--duration", "10s"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("the merge station 350 m lies 226.7 m before the end of the mapped road (576.7 m), at most 40.0 m is possible"), "{err}");
    assert!(
        err.contains("merge stations that work on this road: above 536.7 m and up to 1526.7 m"),
        "{err}"
    );
    assert!(!err.contains("-40 m"), "{err}");
    assert!(!tmp.path().join("out").exists());
}

/// CARLA's Town06 with the merge at 560 m, the issue's run (120 s, 1500 + 400 veh/h, seed 7):
/// it runs with every lane matched and no warning from SUMO. Before, the approach joined
/// SUMO's lane `-40_4`, mainline vehicles waited 40 s, and SUMO logged 41–93 emergency
/// brakings of 70–555 m/s²: road 71, the file's continuation of road 40, left in beside the
/// extension, split junction 71.40 into one internal edge per connection and SUMO mapped each
/// vehicle there back onto the end of road 40; with road 71 removed and the extension starting
/// where it started, none. Throughput 1846 veh/h of the 1950 veh/h SUMO loaded (95 %).
#[test]
fn town06_merge_at_560_m_runs_without_an_emergency_braking() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = town06_scenario(tmp.path(), 560.0);
    let o = cosim_on(
        &sc,
        tmp.path(),
        &[
            "--duration",
            "120s",
            "--demand",
            "mainline=1500/h,ramp=400/h",
            "--seed",
            "7",
            "--step",
            "0.05s",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = tmp.path().join("out");
    let s = json(&out.join("summary.json"));
    let log = std::fs::read_to_string(out.join("sumo-log.txt")).unwrap();
    assert_sumo_warnings(&log, &s["sumo_warnings"]);
    let w = &s["sumo_warnings"];
    assert_eq!(
        (
            w["emergency_brakings"].as_u64(),
            w["teleports"].as_u64(),
            w["long_waits"].as_u64()
        ),
        (Some(0), Some(0), Some(0)),
        "{s}"
    );
    assert_eq!(s["collisions"], 0, "{s}");
    assert_eq!(s["gaps_below_required"], 0, "{s}");
    assert_eq!(s["throughput_check"]["below_demand"], false, "{s}");
    assert!(s["merges"].as_u64().unwrap() >= 8, "{s}");
    assert!(!log.contains("emergency"), "{log}");
}

/// The summary's `sumo_warnings` against SUMO's log, counted line by line here: the
/// emergency-braking warnings, the largest `decel=` among them, the teleports.
fn assert_sumo_warnings(log: &str, w: &serde_json::Value) {
    let braking: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("Warning: ") && l.contains(" performs emergency braking "))
        .collect();
    assert_eq!(w["emergency_brakings"], braking.len(), "{w}");
    let max = braking
        .iter()
        .filter_map(|l| {
            let v = l.split("decel=").nth(1)?.split(',').next()?;
            v.parse::<f64>().ok()
        })
        .reduce(f64::max);
    assert_eq!(w["max_emergency_decel_mps2"].as_f64(), max, "{w}");
    let teleports = log
        .lines()
        .filter(|l| l.starts_with("Warning: Teleporting "))
        .count();
    assert_eq!(w["teleports"], teleports, "{w}");
}

/// `--duration 1s` runs (it failed reading a `sumo-ssm.xml` SUMO never wrote, as no vehicle
/// carried the SSM device yet): no conflicts, and the throughput check has nothing to judge.
#[test]
fn a_one_second_run_completes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let o = cosim(&out, &tmp.path().join("cache"), "1s", "7");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = json(&out.join("summary.json"));
    assert_eq!(s["duration_s"], 1.0, "{s}");
    assert_eq!(s["min_ttc_s"], serde_json::Value::Null, "{s}");
    assert_eq!(s["merges"], 0, "{s}");
    assert_eq!(s["throughput_check"]["below_demand"], false, "{s}");
}

/// A bad share is refused before anything is created (it was refused after the output
/// directory was made and marked INCOMPLETE).
#[test]
fn a_bad_cav_share_is_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let o = cosim_on(
        &scenario(),
        tmp.path(),
        &["--duration", "10s", "--cav-share", "1.5"],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("cav share 1.5 must be in [0, 1]"), "{err}");
    assert!(!tmp.path().join("out").exists());
    assert!(!tmp.path().join("cache").exists());
}

/// A run directory holding only the `summary.json` fields `merge compare` reads.
fn fake_run(dir: &Path, cav_share: f64, seed: u64, demand: (f64, f64), throughput: f64) {
    std::fs::create_dir_all(dir).unwrap();
    let s = serde_json::json!({
        "format": "sttrack-merge-cosim/1", "seed": seed, "duration_s": 600.0,
        "demand_mainline_veh_h": demand.0, "demand_ramp_veh_h": demand.1,
        "cav_share": cav_share, "coordinated": true, "controller": "paper",
        "envelopes_source": "sim/envelopes.toml", "throughput_veh_h": throughput,
        "collisions": 0, "gaps_below_required": 0, "merges": 50, "coordinated_merges": 50,
        "delay_mean_s": 2.0, "delay_p95_s": 8.0, "min_merge_pet_s": 1.2
    });
    std::fs::write(dir.join("summary.json"), s.to_string()).unwrap();
}

fn compare_svg(tmp: &Path, runs: &[PathBuf]) -> String {
    let out = tmp.join("cmp");
    Command::cargo_bin("sttrack")
        .unwrap()
        .args(["-q", "merge", "compare"])
        .args(runs)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    std::fs::read_to_string(out.join("capacity.svg")).unwrap()
}

/// Elements `<TAG ...>` of an SVG text whose attributes include `attr` (e.g. `fill="#1F77B4"`).
fn svg_elements(svg: &str, tag: &str, attr: &str) -> usize {
    svg.split(&format!("<{tag} "))
        .skip(1)
        .filter(|e| e.split('>').next().is_some_and(|a| a.contains(attr)))
        .count()
}

/// `merge compare` of runs at one demand level draws bars (one per strategy, in the first
/// two colours of the palette, `#1F77B4` and `#D62728`) and no line, not a line over an axis
/// of the one demand ± 0.5 veh/h; at three demand levels one line per strategy (and its
/// legend icon), no bar.
#[test]
fn compare_draws_bars_at_one_demand_and_lines_over_several() {
    let (blue, red) = ("\"#1F77B4\"", "\"#D62728\"");
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    fake_run(&a, 0.0, 1, (1500.0, 400.0), 1900.0);
    fake_run(&b, 1.0, 1, (1500.0, 400.0), 1853.0);
    let svg = compare_svg(tmp.path(), &[a, b]);
    assert_eq!(
        svg_elements(&svg, "rect", &format!("fill={blue}")),
        1,
        "{svg}"
    );
    assert_eq!(
        svg_elements(&svg, "rect", &format!("fill={red}")),
        1,
        "{svg}"
    );
    assert_eq!(
        svg_elements(&svg, "polyline", &format!("stroke={blue}")),
        0,
        "{svg}"
    );
    assert!(svg.contains("at a demand of 1900 veh/h"));
    assert!(!svg.contains("1899.5") && !svg.contains("1900.5"));
    let tmp = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (i, d) in [(1000.0, 250.0), (1500.0, 400.0), (2000.0, 550.0)]
        .into_iter()
        .enumerate()
    {
        for (share, q) in [(0.0, d.0 + d.1), (1.0, 0.9 * (d.0 + d.1))] {
            let dir = tmp.path().join(format!("{i}-{share}"));
            fake_run(&dir, share, 1, d, q);
            runs.push(dir);
        }
    }
    let svg = compare_svg(tmp.path(), &runs);
    assert!(svg.contains("against demand"), "{svg}");
    // each strategy's line and its legend icon
    assert_eq!(
        svg_elements(&svg, "polyline", &format!("stroke={blue}")),
        2,
        "{svg}"
    );
    assert_eq!(
        svg_elements(&svg, "polyline", &format!("stroke={red}")),
        2,
        "{svg}"
    );
    assert_eq!(
        svg_elements(&svg, "rect", &format!("fill={blue}")),
        0,
        "{svg}"
    );
}
