//! `sttrack simulate`: drive the simulated vehicle along a scenario's target and judge it.
//!
//! Writes `target.csv`, `actual.csv`, `errors.csv`, `summary.json` (the formats of
//! `sttrack evaluate`), `control.csv` (every controller term per step) and `run.json`
//! (status, vehicle, controller and simulation settings). A diverged run writes what it has
//! and exits non-zero.

use crate::Global;
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use sttrack::closed_loop::{self, ClosedLoopRun, RunSetup, RunStatus};
use sttrack::judgement::{self, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack::road::ReferencePath;
use sttrack::trajectory::Trajectory;
use sttrack_io::evaluation::{self, EvaluationReport, SUMMARY_FORMAT};
use sttrack_io::output::StagedDir;
use sttrack_io::run_dir;
use sttrack_io::scenario::ScenarioSource;
use sttrack_io::trajectory_csv::trajectory_to_csv;
use sttrack_plot::{RunData, RunMeta};

/// Arguments of `sttrack simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in scenario name (e.g. `highway100`) or a scenario TOML file.
    #[arg(long)]
    pub scenario: String,
    /// Controller configuration: paper, dual-pid, speed-pid, speed-pid+comp, stanley, pure-pursuit.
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
}

/// Everything one finished run produced.
pub struct Outcome {
    /// The run.
    pub run: ClosedLoopRun,
    /// Judgement summary.
    pub summary: Summary,
}

/// A scenario ready to run: its name, road, target and closed-loop setup.
pub struct Loaded {
    /// Scenario name.
    pub name: String,
    /// The road.
    pub road: sttrack::road::Alignment,
    /// The planned target.
    pub target: Trajectory,
    /// Vehicle, controller and simulation settings.
    pub setup: RunSetup,
    /// Limits of the requested profile (capped) or of the recorded target beyond the
    /// vehicle's.
    pub warnings: Vec<sttrack::planning::vehicle_limits::LimitWarning>,
    /// Whether the target is a recorded one (checked) rather than planned (capped).
    pub recorded: bool,
}

/// Opens a scenario (built-in name or file), applies `--controller`, `--vehicle` and the
/// `--set` overrides through the scenario's one override function, validates every setting
/// and plans the target — all before anything runs.
pub fn load(
    scenario: &str,
    controller: Option<&str>,
    vehicle: Option<&str>,
    sets: &[String],
) -> Result<Loaded> {
    let mut src = ScenarioSource::open(scenario)?;
    if let Some(c) = controller {
        src.set("controller", c)?;
    }
    if let Some(v) = vehicle {
        src.set("vehicle", v)?;
    }
    src.set_all(sets)?;
    let sc = src.parse()?;
    let setup = sc.run_setup()?;
    let (road, target, warnings) = sc.plan_target_for(src.base_dir(), setup.controller_model())?;
    Ok(Loaded {
        name: sc.display_name(&src.name).to_string(),
        road,
        target,
        setup,
        warnings,
        recorded: sc.target.is_some(),
    })
}

/// Runs one simulation and writes every file into `out` (staged: nothing is written if the
/// run cannot start), with the figures and `report.html` when `plots` is set. Returns the
/// outcome; a diverged run's files are written too.
pub fn execute(
    scenario_name: &str,
    path: &dyn ReferencePath,
    target: &Trajectory,
    setup: &RunSetup,
    out: &Path,
    plots: bool,
) -> Result<Outcome> {
    let run = closed_loop::run_setup(target, path, setup).context("cannot start the run")?;
    let actual = run.trajectory(target).context("actual trajectory")?;
    let settings = JudgementSettings::default();
    let ev = judgement::evaluate(target, &actual, &settings);
    let summary = Summary::from_deviations(&ev.deviations);
    let report = EvaluationReport {
        format: SUMMARY_FORMAT.to_string(),
        target: format!("scenario {scenario_name}: planned target"),
        actual: format!(
            "closed loop: controller {}, vehicle {}, dt {} s, seed {} ({})",
            setup.presets.controller,
            setup.vehicle.name,
            setup.sim.dt_s,
            setup.sim.seed,
            run.status
        ),
        epoch_s: target.epoch().to_string(),
        skipped_before: ev.skipped_before,
        skipped_after: ev.skipped_after,
        settings,
        summary: summary.clone(),
    };
    let stage = StagedDir::new(out)?;
    stage.write("target.csv", trajectory_to_csv(target))?;
    stage.write("actual.csv", run_dir::actual_csv(&run))?;
    stage.write("errors.csv", evaluation::errors_to_csv(&ev.deviations))?;
    stage.write("summary.json", evaluation::report_to_json(&report))?;
    stage.write("control.csv", run_dir::control_csv(&run))?;
    stage.write("run.json", run_dir::run_json(scenario_name, setup, &run))?;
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
        let data = RunData::new(meta, target.clone(), actual, ev.deviations, summary.clone());
        crate::commands::write_figures(&stage, &data)?;
    }
    stage.commit()?;
    Ok(Outcome { run, summary })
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
    let sc = load(
        &args.scenario,
        args.controller.as_deref(),
        args.vehicle.as_deref(),
        &args.set,
    )?;
    let setup = &sc.setup;
    let what = if sc.warnings.is_empty() {
        ""
    } else if sc.recorded {
        "recorded target"
    } else {
        "requested profile (capped)"
    };
    for w in &sc.warnings {
        if args.strict {
            bail!("{}: {what}: {w}", sc.name);
        }
        eprintln!("warning: {}: {what}: {w}", sc.name);
    }
    let o = execute(
        &sc.name,
        &sc.road,
        &sc.target,
        setup,
        &args.out,
        !args.no_plots,
    )?;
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
