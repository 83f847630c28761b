//! `sttrack report DIR... [--out DIR]`: (re)draws the figures and `report.html` from the output
//! directories of `sttrack evaluate` or `sttrack simulate`; with several directories, the
//! comparison of the runs. What a run directory holds and how it is read:
//! [`sttrack_io::run_dir`].

use crate::Global;
use crate::progress::Progress;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use sttrack_io::output::StagedDir;
use sttrack_io::run_dir::{self, dir_name};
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

/// Reads one run directory ([`sttrack_io::run_dir::load_run`]) as the figures' run data.
pub fn load_run(dir: &Path) -> Result<RunData> {
    let r = run_dir::load_run(dir)?;
    let meta = RunMeta {
        scenario: r.scenario,
        controller: r.controller,
        vehicle: r.vehicle,
        threshold_m: r.threshold_m,
        lateral_threshold_m: r.lateral_threshold_m,
        settings: r.settings,
        scenario_text: r.scenario_text,
        label: Some(r.label),
    };
    Ok(RunData::new(
        meta,
        r.target,
        r.actual,
        r.deviations,
        r.summary,
    ))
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
}
