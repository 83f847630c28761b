//! `sttrack report DIR... [--out DIR]`: (re)draws the figures and `report.html` from the output
//! directories of `sttrack evaluate` or `sttrack simulate`; with several directories, the
//! comparison of the runs.
//!
//! A run directory must hold `summary.json` (format `sttrack-summary/1`) and `errors.csv`.
//! `target.csv` and `actual.csv` are used when present; without them the two trajectories are
//! rebuilt from `errors.csv` (its target and actual positions at every judged instant; speeds
//! from the positions, the actual speed as target speed plus speed error). Names come from
//! `scenario.toml` when present (`name`/`scenario`, `controller`, `vehicle`, as strings or
//! tables with `name`/`kind`/`type`) or `run.json` (`scenario`, `controller_name`,
//! `vehicle.name`, as `sttrack simulate` writes it), otherwise from the target file and the
//! directory name.

use crate::Global;
use crate::progress::Progress;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use sttrack::Timestamp;
use sttrack::judgement::Deviation;
use sttrack::trajectory::{Sample, Trajectory};
use sttrack_io::evaluation::{read_errors_csv, read_summary_json};
use sttrack_io::output::StagedDir;
use sttrack_io::trajectory_csv::{CsvOptions, PositionSource, read_trajectory};
use sttrack_plot::{RunData, RunFigures, RunMeta, Window, render_comparison, report_html};

/// Arguments of `sttrack report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Run directories (outputs of `sttrack evaluate` or `sttrack simulate`).
    #[arg(required = true, num_args = 1..)]
    pub dirs: Vec<PathBuf>,
    /// Output directory (default: the run directory itself for one run; required for several).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A window `START..END` of the spatiotemporal diagram, seconds since the target's first
    /// sample (unit suffixes accepted, e.g. `0..10s`, `1min..70s`); repeat for several.
    /// Default: the first 10 s and the last 4 s.
    #[arg(long = "window", value_parser = parse_window)]
    pub windows: Vec<Window>,
}

fn parse_window(text: &str) -> Result<Window, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("`{text}`: expected START..END, e.g. 0..10s"))?;
    let (start_s, end_s) = (
        crate::units::duration(a.trim())?,
        crate::units::duration(b.trim())?,
    );
    if end_s.partial_cmp(&start_s) != Some(std::cmp::Ordering::Greater) {
        return Err(format!("`{text}`: the end must be after the start"));
    }
    Ok(Window { start_s, end_s })
}

fn dir_name(dir: &Path) -> String {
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
) -> Result<(Trajectory, Trajectory)> {
    if devs.len() < 2 {
        bail!(
            "{}: {} judged row(s); at least 2 are needed to redraw without target.csv and actual.csv",
            file.display(),
            devs.len()
        );
    }
    let target = Trajectory::from_positions(
        epoch,
        devs.iter()
            .map(|d| Sample::new(d.t, d.x_target, d.y_target, 0.0, 0.0))
            .collect(),
    )
    .with_context(|| format!("{}: rebuilding the target", file.display()))?;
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
    .with_context(|| format!("{}: rebuilding the actual trajectory", file.display()))?;
    Ok((target, actual))
}

/// Reads one run directory.
pub fn load_run(dir: &Path) -> Result<RunData> {
    if !dir.is_dir() {
        bail!("{}: no such run directory", dir.display());
    }
    let summary_path = dir.join("summary.json");
    if !summary_path.is_file() {
        bail!(
            "{} is not an sttrack run directory: it has no summary.json (expected the output of `sttrack evaluate` or `sttrack simulate`)",
            dir.display()
        );
    }
    let report = read_summary_json(&summary_path)?;
    let errors_path = dir.join("errors.csv");
    if !errors_path.is_file() {
        bail!(
            "{} is not a complete run directory: summary.json is there but errors.csv is missing",
            dir.display()
        );
    }
    let mut devs = read_errors_csv(&errors_path)?;
    let epoch = Timestamp::parse_secs(&report.epoch_s).map_err(|_| {
        anyhow::anyhow!(
            "{}: epoch_s `{}` is not a time in seconds",
            summary_path.display(),
            report.epoch_s
        )
    })?;
    let (tp, ap) = (dir.join("target.csv"), dir.join("actual.csv"));
    let mut settings = vec![
        ("target".to_owned(), report.target.clone()),
        ("actual".to_owned(), report.actual.clone()),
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
    ];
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
    let scenario_path = dir.join("scenario.toml");
    let (scenario_text, table) = if scenario_path.is_file() {
        let text = std::fs::read_to_string(&scenario_path)
            .with_context(|| format!("reading {}", scenario_path.display()))?;
        let table: toml::Table = toml::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}: {}", scenario_path.display(), e.message()))?;
        (Some(text), table)
    } else {
        (None, toml::Table::new())
    };
    // `sttrack simulate` writes run.json: scenario, controller_name, vehicle.name, simulation, status
    let run_json_path = dir.join("run.json");
    let run_json: Option<serde_json::Value> = if run_json_path.is_file() {
        let text = std::fs::read_to_string(&run_json_path)
            .with_context(|| format!("reading {}", run_json_path.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("{}: not JSON", run_json_path.display()))?;
        if let Some(sim) = v.get("simulation").and_then(serde_json::Value::as_object) {
            for (k, val) in sim {
                settings.push((format!("simulation {k}"), val.to_string()));
            }
        }
        if let Some(st) = v.get("status") {
            settings.push(("status".to_owned(), st.to_string()));
        }
        Some(v)
    } else {
        None
    };
    let json_str = |path: &[&str]| -> Option<String> {
        let mut v = run_json.as_ref()?;
        for k in path {
            v = v.get(*k)?;
        }
        v.as_str().map(str::to_owned)
    };
    let stem = Path::new(&report.target).file_stem().map_or_else(
        || report.target.clone(),
        |s| s.to_string_lossy().into_owned(),
    );
    let meta = RunMeta {
        scenario: toml_name(&table, &[&["name"], &["scenario", "name"], &["scenario"]])
            .or_else(|| json_str(&["scenario"]))
            .unwrap_or(stem),
        controller: toml_name(
            &table,
            &[
                &["controller"],
                &["controller", "name"],
                &["controller", "kind"],
                &["controller", "type"],
            ],
        )
        .or_else(|| json_str(&["controller_name"]))
        .unwrap_or_default(),
        vehicle: toml_name(
            &table,
            &[
                &["vehicle"],
                &["vehicle", "name"],
                &["vehicle", "kind"],
                &["vehicle", "type"],
            ],
        )
        .or_else(|| json_str(&["vehicle", "name"]))
        .unwrap_or_default(),
        threshold_m: report.settings.threshold_m,
        lateral_threshold_m: report.settings.lateral_threshold_m,
        settings,
        scenario_text,
        label: Some(dir_name(dir)),
    };
    Ok(RunData::new(meta, target, actual, devs, report.summary))
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    let out = match (&args.out, args.dirs.as_slice()) {
        (Some(o), _) => o.clone(),
        (None, [one]) => one.clone(),
        (None, _) => bail!(
            "{} run directories given: a comparison needs --out DIR",
            args.dirs.len()
        ),
    };
    let total = args.dirs.len() as u64;
    let figures = |run: &RunData| {
        if args.windows.is_empty() {
            RunFigures::render(run)
        } else {
            RunFigures::render_with_windows(run, &args.windows)
        }
    };
    let progress = Progress::new(global, Some(2 * total + 1), "report");
    let mut runs = Vec::with_capacity(args.dirs.len());
    for dir in &args.dirs {
        progress.set_message(&format!("reading {}", dir.display()));
        runs.push(load_run(dir)?);
        progress.inc(1);
    }
    let stage = StagedDir::new(&out).with_context(|| format!("preparing {}", out.display()))?;
    let mut written = Vec::new();
    if let [run] = runs.as_slice() {
        progress.set_message("drawing");
        for (name, bytes) in figures(run)? {
            stage.write(&name, bytes)?;
            written.push(name);
        }
        progress.inc(1);
    } else {
        let mut used: Vec<String> = Vec::new();
        for (run, dir) in runs.iter().zip(&args.dirs) {
            progress.set_message(&format!("drawing {}", dir.display()));
            let mut sub = dir_name(dir);
            if used.contains(&sub) {
                sub = format!("{sub}-{}", used.len() + 1);
            }
            used.push(sub.clone());
            for (name, bytes) in figures(run)? {
                let rel = format!("{sub}/{name}");
                stage.write(&rel, bytes)?;
                written.push(rel);
            }
            progress.inc(1);
        }
        progress.set_message("drawing the comparison");
        for (name, bytes) in render_comparison(&runs)? {
            stage.write(&name, bytes)?;
            written.push(name);
        }
    }
    stage.write("report.html", report_html(&runs))?;
    written.push("report.html".to_owned());
    progress.inc(total.max(1));
    let out = stage.commit()?;
    progress.finish();
    if !global.quiet {
        println!(
            "drew {} run(s) into {}: {}",
            runs.len(),
            out.display(),
            written.join(", ")
        );
    }
    Ok(())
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
    fn windows_parse_with_units() {
        assert_eq!(
            parse_window("0..10s").unwrap(),
            Window {
                start_s: 0.0,
                end_s: 10.0
            }
        );
        assert_eq!(parse_window("1min..70").unwrap().start_s, 60.0);
        assert!(parse_window("5..5").is_err());
        assert!(parse_window("5").unwrap_err().contains("START..END"));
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
    }
}
