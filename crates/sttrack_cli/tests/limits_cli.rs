//! Resource limits of `sttrack plan` and `sttrack simulate`: the settings that size an
//! allocation are range-checked, and what a plan would hold is counted before it is allocated
//! (`--max-samples`). Each refusal is one line naming the setting and writes nothing.

use assert_cmd::Command;
use std::path::Path;

fn sttrack(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("sttrack").unwrap();
    c.current_dir(dir);
    c
}

/// A 500 m straight driven at a constant 10 m/s (50 s), with `extra` appended.
const LINE_500M: &str = r#"
[road]
elements = [{ kind = "line", length = 500.0 }]
[profile]
initial_speed = "10m/s"
desired_speed = "10m/s"
final_speed = "10m/s"
"#;

/// Runs `sttrack <args>` in a fresh directory holding `line.toml` ([`LINE_500M`] + `extra`);
/// returns the directory and the output.
fn run(extra: &str, args: &[&str]) -> (tempfile::TempDir, std::process::Output) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("line.toml"), format!("{LINE_500M}{extra}")).unwrap();
    let out = sttrack(tmp.path()).args(args).output().unwrap();
    (tmp, out)
}

/// The one-line error of a refused run in `dir`, which must have written nothing but the
/// scenario file.
fn refusal(dir: &Path, out: &std::process::Output) -> String {
    assert!(!out.status.success(), "expected a refusal");
    let err = String::from_utf8(out.stderr.clone()).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    let files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, ["line.toml"], "nothing may be written");
    err
}

const PLAN: [&str; 5] = ["plan", "--scenario", "line.toml", "--out", "t.csv"];

#[test]
fn out_of_range_steps_are_refused_naming_the_key_and_the_range() {
    let cases: [(&str, &[&str], &str); 5] = [
        (
            "[sampling]\ndt = 1e-12\n",
            &[],
            "setting `sampling.dt` = 1e-12 s: expected a time step in [0.0001, 3600] s",
        ),
        (
            "",
            &["--dt", "1e-9"],
            "setting `sampling.dt` = 1e-9 s: expected a time step in [0.0001, 3600] s",
        ),
        (
            "",
            &["--spacing", "1e-9m"],
            "setting `sampling.spacing` = 1e-9 m: expected a spacing in [0.001, 10000] m",
        ),
        (
            "",
            &["--set", "profile.grid_step=1e-6"],
            "setting `profile.grid_step` = 1e-6 m: expected a grid step in [0.001, 100] m",
        ),
        (
            "",
            &["--set", "profile.laps=1000000"],
            "setting `profile.laps` = 1e6: expected a number of laps in [1, 10000]",
        ),
    ];
    for (extra, args, expected) in cases {
        let mut all = PLAN.to_vec();
        all.extend_from_slice(args);
        let (tmp, out) = run(extra, &all);
        let err = refusal(tmp.path(), &out);
        assert_eq!(err, format!("error: line: {expected}\n"), "{args:?}");
    }
}

#[test]
fn a_plan_beyond_max_samples_is_refused_before_it_is_allocated() {
    // 50 s at 0.1 ms: 500,000 steps (t = 0 .. 49.9999 s) and the end point, 500,001 samples
    let (tmp, out) = run(
        "",
        &[&PLAN[..], &["--dt", "0.1ms", "--max-samples", "500000"]].concat(),
    );
    let err = refusal(tmp.path(), &out);
    assert_eq!(
        err,
        "error: line: profile: `sampling.dt` = 0.0001 s on 50.000 s gives 5.0000e5 samples, more than the limit of 500000 (max_samples, the command line's --max-samples)\n"
    );
    // the station grid counts too: 500 m / 0.001 m = 500,000 cells, 500,001 nodes
    let (tmp, out) = run(
        "",
        &[
            &PLAN[..],
            &["--set", "profile.grid_step=1mm", "--max-samples", "500000"],
        ]
        .concat(),
    );
    let err = refusal(tmp.path(), &out);
    assert!(
        err.contains("`profile.grid_step` = 0.001 m on 500.000 m gives 5.0000e5 grid nodes"),
        "{err}"
    );
    // at the limit it plans, and the file has the counted rows
    let (tmp, out) = run(
        "",
        &[&PLAN[..], &["--dt", "0.1ms", "--max-samples", "500001"]].concat(),
    );
    assert!(out.status.success(), "{out:?}");
    let csv = std::fs::read_to_string(tmp.path().join("t.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 500_001);
}

#[test]
fn a_simulation_beyond_max_steps_is_refused() {
    // 50 s at the 0.01 s control period: 5001 steps (k = 0 .. 5000)
    let sim = |limit: &str| {
        run(
            "",
            &[
                "simulate",
                "--scenario",
                "line.toml",
                "--no-plots",
                "--set",
                &format!("simulation.max_steps={limit}"),
                "--out",
                "run",
            ],
        )
    };
    let (tmp, out) = sim("5000");
    let err = refusal(tmp.path(), &out);
    assert!(
        err.contains(
            "a target of 50.000 s at `simulation.dt_s` = 0.01 s takes 5.0010e3 control steps, more than `simulation.max_steps` = 5000"
        ),
        "{err}"
    );
    let (tmp, out) = sim("5001");
    assert!(out.status.success(), "{out:?}");
    let actual = std::fs::read_to_string(tmp.path().join("run/actual.csv")).unwrap();
    assert_eq!(actual.lines().count(), 1 + 5001);
}

#[test]
fn a_sweep_of_more_cases_than_one_sweep_runs_is_refused_before_any_output() {
    let tmp = tempfile::tempdir().unwrap();
    // 1001 seeds × 1000 noise levels = 1,001,000 cases, over the 10⁶ of MAX_SWEEP_CASES
    let out = sttrack(tmp.path())
        .args([
            "sweep",
            "--scenario",
            "synthetic-offsets",
            "--grid",
            "seed=1..1001; noise_m=0:1:999",
            "--out",
            "sweep",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        err,
        "error: --grid: 1001000 cases to run, more than the 1000000 one sweep runs: split it with --shard i/n (each shard a separate sweep) or narrow the grid\n"
    );
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 0);
}
