//! `sttrack simulate`: drive the simulated vehicle along a scenario's target and judge it.
//!
//! Writes `target.csv`, `actual.csv`, `errors.csv`, `summary.json` (the formats of
//! `sttrack evaluate`), `control.csv` (every controller term per step) and `run.json`
//! (status, vehicle, controller and simulation settings). A diverged run writes what it has
//! and exits non-zero.

use crate::Global;
use anyhow::{Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use sttrack::closed_loop::{ClosedLoopRun, RunStatus, TargetSchedule};
use sttrack::metrics::Summary;
use sttrack::trajectory::Trajectory;
use sttrack_io::output::StagedDir;
use sttrack_io::scenario::{Origin, ScenarioSource};
use sttrack_io::simulation;
use sttrack_plot::{RunData, RunMeta};

/// Arguments of `sttrack simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in scenario name (e.g. `highway100`) or a scenario TOML file.
    #[arg(long, required_unless_present = "road", conflicts_with = "road")]
    pub scenario: Option<String>,
    /// A road and desired speed instead of a scenario: `--road FILE [--road-id R --lane L
    /// --route R,R] --speed 100km/h` (the other scenario keys by `--set`, e.g.
    /// `--set profile.max_accel=1.5m/s2`).
    #[command(flatten)]
    pub road: crate::commands::plan::RoadArgs,
    /// Unit of a recorded target's heading column (a scenario with `[target] recorded`;
    /// default: degrees for `*_deg`, `bearing`, `course` headers or values beyond ±2π, radians
    /// otherwise); `[target] heading_unit`.
    #[arg(long, value_enum)]
    pub heading_unit: Option<crate::commands::evaluate::HeadingUnitArg>,
    /// Controller configuration: paper, dual-pid, speed-pid, speed-pid+comp, stanley, pure-pursuit, mpc.
    #[arg(long)]
    pub controller: Option<String>,
    /// Vehicle parameter set: default, bmw320i, lincoln-mkz, ideal.
    #[arg(long)]
    pub vehicle: Option<String>,
    /// Override a setting, `key=value` (repeatable), e.g. `comp.t_omega=2.5`, `seed=7`, `dt=0.1`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Skip the figures (run.png/svg, spatiotemporal.png/svg) and report.html.
    #[arg(long)]
    pub no_plots: bool,
    /// Make a target beyond the vehicle's limits (acceleration after driving resistance,
    /// braking, lateral μ·g) an error instead of a warning.
    #[arg(long)]
    pub strict: bool,
    /// Re-plan schedule: a CSV `arrives_s,epoch_s,target` (one row per re-plan, `target` a
    /// trajectory CSV relative to it); each plan is in force from its arrival, its times are
    /// the file's plus `epoch_s`. The run is judged against the target in force, which is
    /// written as `target.csv`.
    #[arg(long, value_name = "FILE")]
    pub replan: Option<PathBuf>,
    /// Largest number of points the planned target may hold, its station grid and its
    /// samples each; as `plan --max-samples`.
    #[arg(long = "max-samples", value_name = "N", default_value_t = sttrack::planning::DEFAULT_MAX_SAMPLES)]
    pub max_samples: u64,
}

/// Everything one finished run produced.
pub struct Outcome {
    /// The run.
    pub run: ClosedLoopRun,
    /// Judgement summary.
    pub summary: Summary,
}

pub use sttrack_io::simulation::Loaded;

/// Opens a scenario (built-in name or file) with `--controller`, `--vehicle` and the `--set`
/// overrides, validated and planned ([`sttrack_io::simulation::load`]).
pub fn load(
    scenario: &str,
    controller: Option<&str>,
    vehicle: Option<&str>,
    sets: &[String],
) -> Result<Loaded> {
    Ok(simulation::load(scenario, controller, vehicle, sets)?)
}

/// Runs one simulation of a loaded scenario and writes every file into `out` (staged: nothing
/// is written if the run cannot start), with the figures and `report.html` when `plots` is
/// set. Returns the outcome; a diverged run's files are written too.
pub fn execute(sc: &Loaded, out: &Path, plots: bool) -> Result<Outcome> {
    let sim = simulation::simulate(&sc.name, &sc.road, &sc.target, &sc.setup)?;
    finish(sc, &sc.target, sim, out, plots)
}

/// [`execute`] along a target re-planned by `schedule`: judged against, and writing as
/// `target.csv`, the target in force at each instant.
pub fn execute_schedule(
    sc: &Loaded,
    schedule: &TargetSchedule<'_>,
    out: &Path,
    plots: bool,
) -> Result<Outcome> {
    let (target, sim) = simulation::simulate_schedule(&sc.name, &sc.road, schedule, &sc.setup)?;
    finish(sc, &target, sim, out, plots)
}

/// Writes a simulated run's files (and figures when `plots`) into `out`, staged; the recorded
/// target's heading column (if any) goes into `summary.json` and `run.json`.
fn finish(
    sc: &Loaded,
    target: &Trajectory,
    mut sim: simulation::Simulation,
    out: &Path,
    plots: bool,
) -> Result<Outcome> {
    let (scenario_name, setup) = (sc.name.as_str(), &sc.setup);
    sim.report.target_heading.clone_from(&sc.target_heading);
    let stage = StagedDir::new(out)?;
    simulation::write_run_files(&stage, scenario_name, target, setup, &sim)?;
    let simulation::Simulation {
        run,
        actual,
        evaluation,
        report,
    } = sim;
    if plots {
        let mut meta = RunMeta::named(
            scenario_name,
            &setup.presets.controller,
            &setup.vehicle.name,
        );
        meta.settings = vec![
            ("dt_s".into(), setup.sim.dt_s.to_string()),
            ("seed".into(), setup.sim.seed.to_string()),
            ("status".into(), run.status.to_string()),
        ];
        let data = RunData::new(
            meta,
            target.clone(),
            actual,
            evaluation.deviations,
            report.summary.clone(),
        );
        crate::commands::write_figures(&stage, &data)?;
    }
    stage.commit()?;
    Ok(Outcome {
        run,
        summary: report.summary,
    })
}

/// The warning to print before a run whose files will be over
/// [`LARGE_OUTPUT_BYTES`](crate::commands::plan::LARGE_OUTPUT_BYTES): `duration_s / dt_s`
/// control steps make three files of a row each (`actual.csv`, `errors.csv`, `control.csv`),
/// beside the target's `target_rows`, each row estimated as
/// [`csv_size_estimate`](sttrack_io::trajectory_csv::csv_size_estimate) does.
fn large_run_warning(duration_s: f64, dt_s: f64, target_rows: usize, out: &Path) -> Option<String> {
    if !(dt_s > 0.0 && duration_s.is_finite()) {
        return None;
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (duration_s / dt_s).ceil().min(1e15) as usize;
    let size = sttrack_io::trajectory_csv::csv_size_estimate(steps)
        .saturating_mul(3)
        .saturating_add(sttrack_io::trajectory_csv::csv_size_estimate(target_rows));
    #[allow(clippy::cast_precision_loss)]
    (size > crate::commands::plan::LARGE_OUTPUT_BYTES).then(|| {
        format!(
            "warning: the run will write about {:.1} GB ({steps} control steps of {dt_s} s) to {}",
            size as f64 / 1e9,
            out.display()
        )
    })
}

/// One line of the comparison table.
pub fn table_row(name: &str, o: &Outcome) -> String {
    let mut s = String::new();
    let f = |st: &Option<sttrack::metrics::Stats>, g: fn(&sttrack::metrics::Stats) -> f64| {
        st.as_ref().map_or(f64::NAN, g)
    };
    let _ = write!(
        s,
        "{:<16} {:>10.3} {:>10.3} {:>10.4} {:>10.4} {:>10.3} {:>10.4}  {}",
        name,
        f(&o.summary.lead_lag, |x| x.max_abs),
        f(&o.summary.lead_lag, |x| x.rms),
        f(&o.summary.lateral, |x| x.max_abs),
        f(&o.summary.lateral, |x| x.rms),
        f(&o.summary.speed_error, |x| x.rms),
        f(&o.summary.heading_error, |x| x.max_abs),
        o.run.status
    );
    s
}

/// Header of the comparison table.
pub fn table_header() -> String {
    format!(
        "{:<16} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}  status\n{:<16} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "controller",
        "|Δp| max",
        "Δp rms",
        "|Δn| max",
        "Δn rms",
        "Δv rms",
        "|Δψ| max",
        "",
        "m",
        "m",
        "m",
        "m",
        "m/s",
        "rad"
    )
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    let mut src = match &args.scenario {
        Some(name) => ScenarioSource::open(name)?,
        None => ScenarioSource::from_text("", "command line", Origin::CommandLine)?,
    };
    args.road.apply(&mut src, false)?;
    crate::commands::plan::set_heading_unit(&mut src, args.heading_unit)?;
    src.max_samples = args.max_samples;
    let sc = simulation::load_source(
        src,
        args.controller.as_deref(),
        args.vehicle.as_deref(),
        &args.set,
    )?;
    let setup = &sc.setup;
    if !global.quiet {
        crate::commands::print_notes(&sc.road_notes);
        if let Some(h) = &sc.target_heading {
            crate::commands::print_heading_note("recorded target", h);
        }
    }
    let what = if sc.warnings.is_empty() {
        ""
    } else if sc.recorded {
        "recorded target"
    } else {
        "requested profile (capped)"
    };
    if let Some(w) = large_run_warning(
        sc.target.duration(),
        setup.sim.dt_s,
        sc.target.len(),
        &args.out,
    ) {
        eprintln!("{w}");
    }
    for w in &sc.warnings {
        if args.strict {
            bail!("{}: {what}: {w}", sc.name);
        }
        eprintln!("warning: {}: {what}: {w}", sc.name);
    }
    let o = match &args.replan {
        Some(file) => {
            let replans = sttrack_io::replan_schedule::read_schedule(file, sc.target.epoch())?;
            let schedule = TargetSchedule::new(sc.target.clone(), replans)
                .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
            execute_schedule(&sc, &schedule, &args.out, !args.no_plots)?
        }
        None => execute(&sc, &args.out, !args.no_plots)?,
    };
    if !global.quiet {
        println!("{}", table_header());
        println!("{}", table_row(&setup.presets.controller, &o));
        println!("wrote {}", args.out.display());
    }
    if let RunStatus::Diverged { .. } = o.run.status {
        bail!(
            "run {} (files written to {})",
            o.run.status,
            args.out.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 10⁷ steps (a day at 0.01 s is 8.64·10⁶) make three files of 10⁷ rows: over 1 GB at the
    /// estimate's bytes a row; the demo's 75 s at 0.01 s does not warn.
    #[test]
    fn a_run_over_a_gigabyte_is_announced() {
        let per_row = sttrack_io::trajectory_csv::csv_size_estimate(1) - 64;
        let w = large_run_warning(1e5, 0.01, 0, Path::new("out")).unwrap();
        let gb = (3 * (10_000_000 * per_row + 64) + 64) as f64 / 1e9;
        assert!(
            w.contains(&format!("about {gb:.1} GB (10000000 control steps")),
            "{w}"
        );
        assert!(large_run_warning(75.0, 0.01, 7500, Path::new("out")).is_none());
    }
}
