//! Run directories: the files `sttrack simulate` writes beside the judgement (`actual.csv`,
//! `control.csv`, `run.json`) and the loader that reads a run directory of `sttrack evaluate`
//! or `sttrack simulate` back ([`load_run`]).
//!
//! A run directory must hold `summary.json` (format `sttrack-summary/1`) and `errors.csv`.
//! `target.csv` and `actual.csv` are used when present; without them the two trajectories are
//! rebuilt from `errors.csv` (its target and actual positions at every judged instant; speeds
//! from the positions, the actual speed as target speed plus speed error). Names come from
//! `scenario.toml` when present (`name`/`scenario`, `controller`, `vehicle`, as strings or
//! tables with `name`/`kind`/`type`) or `run.json` (`scenario`, `controller_name`,
//! `vehicle.name`, as `sttrack simulate` writes it), otherwise from the target file and the
//! directory name.

use crate::evaluation::{EvaluationFileError, read_errors_csv, read_summary_json};
use crate::trajectory_csv::{
    CsvError, CsvOptions, HeadingColumn, PositionSource, push_f64, read_trajectory,
};
use std::path::{Path, PathBuf};
use sttrack::Timestamp;
use sttrack::closed_loop::{ActualSample, ClosedLoopRun, RunSetup};
use sttrack::control::ControlTerms;
use sttrack::judgement::Deviation;
use sttrack::metrics::Summary;
use sttrack::trajectory::{Sample, Trajectory, TrajectoryError};
use thiserror::Error;

/// Format marker of `run.json`.
pub const RUN_FORMAT: &str = "sttrack-run/1";

/// Header of `actual.csv`: the trajectory columns of `target.csv` (SI units, `t` in s since the
/// target's epoch) plus yaw rate (rad/s), steering angle and commands.
pub const ACTUAL_HEADER: &str =
    "t,x,y,v,heading,acceleration,curvature,s,yaw_rate,steer_rad,steer_cmd_rad,accel_cmd_mps2";

/// Header of `control.csv`: every controller term per control step; the last two columns are
/// the MPC's solve status code and active constraint rows (0 for the other controllers; see
/// [`sttrack::control::ControlTerms::mpc_status`]).
pub const CONTROL_HEADER: &str = "t,lateral_error_m,lateral_error_rate_mps,heading_error_rad,heading_error_rate_radps,\
steer_feedback_rad,steer_feedforward_rad,steer_cmd_rad,station_error_m,station_p,station_i,station_d,\
speed_correction_mps,speed_error_mps,speed_p,speed_i,speed_d,accel_feedforward_mps2,\
accel_compensation_mps2,accel_cmd_mps2,mpc_status,mpc_active_constraints";

/// Appends one CSV record — the time `t` as an exact decimal ([`sttrack::time::push_secs`]),
/// then shortest round-trip floats — and a newline.
fn push_record(out: &mut String, t: f64, values: &[f64]) {
    sttrack::time::push_secs(out, t);
    for v in values {
        out.push(',');
        push_f64(out, *v);
    }
    out.push('\n');
}

/// The values of one `actual.csv` row after `t` ([`ACTUAL_HEADER`] order). The curvature is
/// the yaw rate over the speed, 0 below 0.1 m/s.
pub fn actual_row(a: &ActualSample) -> [f64; 11] {
    let curv = if a.v > 0.1 { a.yaw_rate / a.v } else { 0.0 };
    [
        a.x,
        a.y,
        a.v,
        a.heading,
        a.accel,
        curv,
        a.s,
        a.yaw_rate,
        a.steer,
        a.steer_cmd,
        a.accel_cmd,
    ]
}

/// `actual.csv` ([`ACTUAL_HEADER`]) of a closed-loop run. The curvature column is the yaw rate
/// over the speed, 0 below 0.1 m/s.
pub fn actual_csv(run: &ClosedLoopRun) -> String {
    let mut out = String::with_capacity(run.actual.len() * 160 + 128);
    out.push_str(ACTUAL_HEADER);
    out.push('\n');
    for a in &run.actual {
        push_record(&mut out, a.t, &actual_row(a));
    }
    out
}

/// The values of one `control.csv` row after `t` ([`CONTROL_HEADER`] order).
pub fn control_row(c: &ControlTerms) -> [f64; 21] {
    [
        c.lateral_error_m,
        c.lateral_error_rate_mps,
        c.heading_error_rad,
        c.heading_error_rate_radps,
        c.steer_feedback_rad,
        c.steer_feedforward_rad,
        c.steer_cmd_rad,
        c.station_error_m,
        c.station_p,
        c.station_i,
        c.station_d,
        c.speed_correction_mps,
        c.speed_error_mps,
        c.speed_p,
        c.speed_i,
        c.speed_d,
        c.accel_feedforward_mps2,
        c.accel_compensation_mps2,
        c.accel_cmd_mps2,
        f64::from(c.mpc_status),
        f64::from(c.mpc_active_constraints),
    ]
}

/// `control.csv` ([`CONTROL_HEADER`]) of a closed-loop run: every controller term per step.
pub fn control_csv(run: &ClosedLoopRun) -> String {
    let mut out = String::with_capacity(run.log.len() * 260 + 400);
    out.push_str(CONTROL_HEADER);
    out.push('\n');
    for c in &run.log {
        push_record(&mut out, c.t, &control_row(c));
    }
    out
}

/// `run.json` (format [`RUN_FORMAT`]): scenario name, run status, controller name and
/// settings, vehicle, simulation settings, the number of control steps and, for a recorded CSV
/// target, its heading column (`target_heading`: column, unit, why); pretty JSON with a
/// trailing newline.
pub fn run_json(
    scenario: &str,
    setup: &RunSetup,
    run: &ClosedLoopRun,
    target_heading: Option<&HeadingColumn>,
) -> String {
    let mut doc = serde_json::json!({
        "format": RUN_FORMAT,
        "scenario": scenario,
        "status": run.status,
        "controller_name": setup.presets.controller,
        "settings": crate::settings::setup_to_json(setup),
        "controller": setup.controller,
        "vehicle": setup.vehicle,
        "controller_model": setup.controller_model(),
        "simulation": setup.sim,
        "steps": run.log.len(),
        "control_faults": run.faults,
    });
    if let (Some(h), Some(map)) = (target_heading, doc.as_object_mut()) {
        map.insert("target_heading".into(), serde_json::json!(h));
    }
    let mut s = format!("{doc:#}");
    s.push('\n');
    s
}

/// Why a run directory could not be read. Every variant names the directory or file.
#[derive(Debug, Error)]
pub enum RunDirError {
    /// The directory does not exist.
    #[error("{0}: no such run directory")]
    NoDirectory(PathBuf),
    /// No `summary.json`: not a run directory at all.
    #[error(
        "{0} is not an sttrack run directory: it has no summary.json (expected the output of `sttrack evaluate` or `sttrack simulate`)"
    )]
    NoSummary(PathBuf),
    /// `summary.json` without `errors.csv`.
    #[error("{0} is not a complete run directory: summary.json is there but errors.csv is missing")]
    NoErrors(PathBuf),
    /// `summary.json` or `errors.csv` is unreadable or malformed.
    #[error(transparent)]
    Evaluation(#[from] EvaluationFileError),
    /// `target.csv` or `actual.csv` is unreadable or malformed.
    #[error(transparent)]
    Trajectory(#[from] CsvError),
    /// The summary's `epoch_s` is not a time.
    #[error("{path}: epoch_s `{epoch}` is not a time in seconds")]
    BadEpoch {
        /// `summary.json`.
        path: PathBuf,
        /// The text.
        epoch: String,
    },
    /// Too few judged rows to rebuild the trajectories from `errors.csv`.
    #[error(
        "{path}: {rows} judged row(s); at least 2 are needed to redraw without target.csv and actual.csv"
    )]
    TooFewRows {
        /// `errors.csv`.
        path: PathBuf,
        /// Rows found.
        rows: usize,
    },
    /// A trajectory rebuilt from `errors.csv` is invalid.
    #[error("{path}: rebuilding the {which}")]
    Rebuild {
        /// `errors.csv`.
        path: PathBuf,
        /// `target` or `actual trajectory`.
        which: &'static str,
        /// Cause.
        #[source]
        source: TrajectoryError,
    },
    /// `scenario.toml` or `run.json` could not be read.
    #[error("reading {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// `scenario.toml` or `run.json` is malformed.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
}

/// One run directory read back: names, judgement settings, report settings, both trajectories,
/// the deviations on the target's time base and the summary.
#[derive(Debug, Clone)]
pub struct RunDir {
    /// Scenario name (`scenario.toml`, `run.json`, else the target file's stem).
    pub scenario: String,
    /// Controller name (empty when unknown).
    pub controller: String,
    /// Vehicle name (empty when unknown).
    pub vehicle: String,
    /// Lead/lag class threshold of the judgement, m.
    pub threshold_m: f64,
    /// Lateral class threshold of the judgement, m.
    pub lateral_threshold_m: f64,
    /// Settings for the report's table, `(name, value)` in display order.
    pub settings: Vec<(String, String)>,
    /// The text of `scenario.toml`, if there is one.
    pub scenario_text: Option<String>,
    /// The directory's own name (the legend label in comparisons).
    pub label: String,
    /// The target trajectory.
    pub target: Trajectory,
    /// The actual trajectory.
    pub actual: Trajectory,
    /// The judged deviations, times on the target's time base.
    pub deviations: Vec<Deviation>,
    /// The judgement summary.
    pub summary: Summary,
}

/// The directory's own name (canonical path's last component), else the path as given.
pub fn dir_name(dir: &Path) -> String {
    dir.canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| dir.display().to_string())
}

/// A string at one of `paths` (each a key path) in a TOML table.
fn toml_name(table: &toml::Table, paths: &[&[&str]]) -> Option<String> {
    for path in paths {
        let mut v: Option<&toml::Value> = None;
        for (i, key) in path.iter().enumerate() {
            v = if i == 0 {
                table.get(*key)
            } else {
                v.and_then(|x| x.get(*key))
            };
        }
        if let Some(s) = v.and_then(toml::Value::as_str) {
            return Some(s.to_owned());
        }
    }
    None
}

/// Times of `devs` moved onto `target`'s time base: the shift (of two candidates: the files
/// keep absolute time, or times relative to the summary epoch) that puts most instants inside
/// the target's span.
fn align(devs: &mut [Deviation], epoch: Timestamp, target: &Trajectory) {
    let candidates = [
        epoch.secs_since(target.epoch()),
        -target.epoch().as_secs_f64(),
    ];
    let inside = |shift: f64| {
        devs.iter()
            .filter(|d| {
                let t = d.t + shift;
                t >= target.start() - 1e-6 && t <= target.end() + 1e-6
            })
            .count()
    };
    let mut best = candidates[0];
    if inside(candidates[1]) > inside(best) {
        best = candidates[1];
    }
    if best != 0.0 {
        for d in devs.iter_mut() {
            d.t += best;
        }
    }
}

/// Target and actual rebuilt from the positions in `errors.csv`.
fn from_errors(
    devs: &[Deviation],
    epoch: Timestamp,
    file: &Path,
) -> Result<(Trajectory, Trajectory), RunDirError> {
    if devs.len() < 2 {
        return Err(RunDirError::TooFewRows {
            path: file.into(),
            rows: devs.len(),
        });
    }
    let rebuild = |which| {
        move |source| RunDirError::Rebuild {
            path: file.into(),
            which,
            source,
        }
    };
    let target = Trajectory::from_positions(
        epoch,
        devs.iter()
            .map(|d| Sample::new(d.t, d.x_target, d.y_target, 0.0, 0.0))
            .collect(),
    )
    .map_err(rebuild("target"))?;
    let actual = Trajectory::new(
        epoch,
        target
            .samples()
            .iter()
            .zip(devs)
            .map(|(s, d)| {
                Sample::new(
                    d.t,
                    d.x,
                    d.y,
                    s.v + d.speed_error,
                    sttrack::angle::wrap_pi(s.heading + d.heading_error),
                )
            })
            .collect(),
    )
    .map_err(rebuild("actual trajectory"))?;
    Ok((target, actual))
}

fn read_text(path: &Path) -> Result<String, RunDirError> {
    std::fs::read_to_string(path).map_err(|source| RunDirError::Io {
        path: path.into(),
        source,
    })
}

/// `scenario.toml` of `dir`: its text and table (empty without the file).
fn read_scenario_toml(dir: &Path) -> Result<(Option<String>, toml::Table), RunDirError> {
    let path = dir.join("scenario.toml");
    if !path.is_file() {
        return Ok((None, toml::Table::new()));
    }
    let text = read_text(&path)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| RunDirError::Syntax {
        path: path.clone(),
        message: e.message().to_owned(),
    })?;
    Ok((Some(text), table))
}

/// `run.json` of `dir` (as `sttrack simulate` writes it), its simulation settings and status
/// appended to `settings`; `None` without the file.
fn read_run_json(
    dir: &Path,
    settings: &mut Vec<(String, String)>,
) -> Result<Option<serde_json::Value>, RunDirError> {
    let path = dir.join("run.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = read_text(&path)?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| RunDirError::Syntax {
        path: path.clone(),
        message: format!("not JSON: {e}"),
    })?;
    if let Some(sim) = v.get("simulation").and_then(serde_json::Value::as_object) {
        for (k, val) in sim {
            settings.push((format!("simulation {k}"), val.to_string()));
        }
    }
    if let Some(st) = v.get("status") {
        settings.push(("status".to_owned(), st.to_string()));
    }
    Ok(Some(v))
}

/// The report's settings table from `summary.json`.
fn summary_settings(
    report: &crate::evaluation::EvaluationReport,
    dir: &Path,
) -> Vec<(String, String)> {
    vec![
        ("target".to_owned(), report.target_description()),
        ("actual".to_owned(), report.actual_description()),
        ("epoch (s)".to_owned(), report.epoch_s.clone()),
        (
            "actual samples outside the target's span".to_owned(),
            format!(
                "{} before, {} after",
                report.skipped_before, report.skipped_after
            ),
        ),
        (
            "minimum speed for Δp/v (m/s)".to_owned(),
            report.settings.min_speed_mps.to_string(),
        ),
        (
            "stopped speed (m/s)".to_owned(),
            report.settings.stopped_speed_mps.to_string(),
        ),
        ("run directory".to_owned(), dir.display().to_string()),
    ]
}

/// The scenario name of a run directory without `scenario.toml` or `run.json` (what
/// `sttrack evaluate` writes): the target file's stem, or with an obstacle, vehicle or topic
/// chosen the title `sttrack evaluate` gave the run ([`EvaluationReport::title`]).
///
/// [`EvaluationReport::title`]: crate::evaluation::EvaluationReport::title
fn default_scenario(report: &crate::evaluation::EvaluationReport) -> String {
    if report.target_selection.is_some() || report.actual_selection.is_some() {
        return report.title();
    }
    let target_file = &report.target;
    Path::new(target_file).file_stem().map_or_else(
        || target_file.to_owned(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Scenario, controller and vehicle names from `scenario.toml`, else `run.json`, else
/// `default_scenario` and empty names.
fn run_names(
    table: &toml::Table,
    run_json: Option<&serde_json::Value>,
    default_scenario: String,
) -> [String; 3] {
    let json_str = |path: &[&str]| -> Option<String> {
        let mut v = run_json?;
        for k in path {
            v = v.get(*k)?;
        }
        v.as_str().map(str::to_owned)
    };
    [
        toml_name(table, &[&["name"], &["scenario", "name"], &["scenario"]])
            .or_else(|| json_str(&["scenario"]))
            .unwrap_or(default_scenario),
        toml_name(
            table,
            &[
                &["controller"],
                &["controller", "name"],
                &["controller", "kind"],
                &["controller", "type"],
            ],
        )
        .or_else(|| json_str(&["controller_name"]))
        .unwrap_or_default(),
        toml_name(
            table,
            &[
                &["vehicle"],
                &["vehicle", "name"],
                &["vehicle", "kind"],
                &["vehicle", "type"],
            ],
        )
        .or_else(|| json_str(&["vehicle", "name"]))
        .unwrap_or_default(),
    ]
}

/// Reads one run directory (see the module docs for what it must and may hold).
pub fn load_run(dir: &Path) -> Result<RunDir, RunDirError> {
    if !dir.is_dir() {
        return Err(RunDirError::NoDirectory(dir.into()));
    }
    let summary_path = dir.join("summary.json");
    if !summary_path.is_file() {
        return Err(RunDirError::NoSummary(dir.into()));
    }
    let report = read_summary_json(&summary_path)?;
    let errors_path = dir.join("errors.csv");
    if !errors_path.is_file() {
        return Err(RunDirError::NoErrors(dir.into()));
    }
    let mut devs = read_errors_csv(&errors_path)?;
    let epoch = Timestamp::parse_secs(&report.epoch_s).map_err(|_| RunDirError::BadEpoch {
        path: summary_path.clone(),
        epoch: report.epoch_s.clone(),
    })?;
    let (tp, ap) = (dir.join("target.csv"), dir.join("actual.csv"));
    let mut settings = summary_settings(&report, dir);
    let (target, actual) = if tp.is_file() && ap.is_file() {
        let opts = CsvOptions {
            positions: PositionSource::Enu,
            ..CsvOptions::default()
        };
        let (target, _) = read_trajectory(&tp, &opts)?;
        let (actual, _) = read_trajectory(&ap, &opts)?;
        align(&mut devs, epoch, &target);
        (target, actual)
    } else {
        settings.push((
            "trajectories".to_owned(),
            "rebuilt from errors.csv (no target.csv/actual.csv)".to_owned(),
        ));
        from_errors(&devs, epoch, &errors_path)?
    };
    let (scenario_text, table) = read_scenario_toml(dir)?;
    let run_json = read_run_json(dir, &mut settings)?;
    let [scenario, controller, vehicle] =
        run_names(&table, run_json.as_ref(), default_scenario(&report));
    Ok(RunDir {
        scenario,
        controller,
        vehicle,
        threshold_m: report.settings.threshold_m,
        lateral_threshold_m: report.settings.lateral_threshold_m,
        settings,
        scenario_text,
        label: dir_name(dir),
        target,
        actual,
        deviations: devs,
        summary: report.summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sttrack::judgement::{JudgementSettings, evaluate};

    fn line(epoch: Timestamp, t0: f64) -> Trajectory {
        Trajectory::new(
            epoch,
            (0..11)
                .map(|k| Sample::new(t0 + f64::from(k), f64::from(k), 0.0, 1.0, 0.0))
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn align_handles_absolute_and_relative_files() {
        let e = Timestamp::parse_secs("100").unwrap();
        let devs = evaluate(&line(e, 0.0), &line(e, 0.0), &JudgementSettings::default()).deviations;
        assert_eq!(devs.len(), 11);
        // a file with absolute times: re-read epoch 100 s, t from 0
        let mut d = devs.clone();
        align(&mut d, e, &line(e, 0.0));
        assert_eq!(d[3].t, 3.0);
        // a file with times relative to the summary epoch, starting at 0: epoch 0
        let mut d = devs.clone();
        align(&mut d, e, &line(Timestamp::default(), 0.0));
        assert_eq!(d[3].t, 3.0);
        // absolute file whose first row is 2 s after the epoch (epoch 102 s, t from 0)
        let mut d = devs;
        align(&mut d, e, &line(Timestamp::parse_secs("102").unwrap(), 0.0));
        assert_eq!(d[3].t, 1.0);
    }

    #[test]
    fn toml_names_from_strings_or_tables() {
        let t: toml::Table =
            toml::from_str("name = \"urban\"\n[controller]\nkind = \"dual-pid\"\n").unwrap();
        assert_eq!(toml_name(&t, &[&["name"]]).as_deref(), Some("urban"));
        assert_eq!(
            toml_name(&t, &[&["controller"], &["controller", "kind"]]).as_deref(),
            Some("dual-pid")
        );
        assert_eq!(toml_name(&t, &[&["vehicle"]]), None);
        let json = serde_json::json!({"scenario": "arc30", "vehicle": {"name": "compact"}});
        assert_eq!(
            run_names(&t, Some(&json), "target".into()),
            ["urban".to_owned(), "dual-pid".into(), "compact".into()]
        );
        assert_eq!(
            run_names(&toml::Table::new(), None, "target".into()),
            ["target".to_owned(), String::new(), String::new()]
        );
    }

    /// A directory of `sttrack evaluate` is named after its target file's stem, or with an
    /// obstacle, vehicle or topic chosen after what was judged (the file named once when both
    /// inputs come from it).
    #[test]
    fn default_scenario_names_what_was_judged() {
        let mut r = crate::evaluation::EvaluationReport {
            format: crate::evaluation::SUMMARY_FORMAT.into(),
            target: "dir/target.csv".into(),
            actual: "dir/actual.csv".into(),
            target_selection: None,
            actual_selection: None,
            target_heading: None,
            actual_heading: None,
            epoch_s: "0.000000000".into(),
            skipped_before: 0,
            skipped_after: 0,
            settings: JudgementSettings::default(),
            summary: sttrack::metrics::Summary::from_deviations(&[]),
        };
        assert_eq!(default_scenario(&r), "target");
        r.target = "d/X.xml".into();
        r.target_selection = Some("obstacle 427".into());
        assert_eq!(default_scenario(&r), "actual.csv vs X.xml obstacle 427");
        r.actual = "d/X.xml".into();
        r.actual_selection = Some("obstacle 442".into());
        assert_eq!(default_scenario(&r), "X.xml obstacle 442 vs obstacle 427");
        assert_eq!(r.target_description(), "d/X.xml obstacle 427");
    }
}
