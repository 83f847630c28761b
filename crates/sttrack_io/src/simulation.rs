//! One closed-loop simulation of a scenario, as `sttrack simulate` and the Python package run
//! it: open the scenario with its overrides ([`load`]), drive the vehicle and judge the drive
//! ([`simulate`]), write the run directory's files ([`write_run_files`]).

use crate::evaluation::{self, EvaluationReport, SUMMARY_FORMAT};
use crate::output::{OutputError, StagedDir};
use crate::run_dir;
use crate::scenario::{ScenarioError, ScenarioSource};
use crate::trajectory_csv::{HeadingColumn, trajectory_to_csv};
use sttrack::closed_loop::{self, ClosedLoopRun, RunSetup, SetupError, TargetSchedule};
use sttrack::judgement::{self, Evaluation, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack::road::{Alignment, ReferencePath};
use sttrack::trajectory::{Trajectory, TrajectoryError};
use thiserror::Error;

/// A scenario ready to run: its name, road, target and closed-loop setup.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// Scenario name (its `name`, else the built-in name or file as given).
    pub name: String,
    /// The road.
    pub road: Alignment,
    /// The planned target.
    pub target: Trajectory,
    /// Vehicle, controller and simulation settings.
    pub setup: RunSetup,
    /// Limits of the requested profile (capped) or of the recorded target beyond the
    /// vehicle's.
    pub warnings: Vec<sttrack::planning::vehicle_limits::LimitWarning>,
    /// Whether the target is a recorded one (checked) rather than planned (capped).
    pub recorded: bool,
    /// What reading the road noticed (the route an OpenDRIVE route took, its joints; see
    /// [`crate::scenario::Scenario::road_notes`]).
    pub road_notes: Vec<String>,
    /// A recorded CSV target's heading column: the unit taken and why.
    pub target_heading: Option<HeadingColumn>,
}

/// Opens a scenario (built-in name or TOML file), sets `controller` and `vehicle` (preset
/// names, when given), applies the `key=value` overrides `sets` through the scenario's one
/// override function, validates every setting and plans the target — all before anything runs.
///
/// ```
/// let sc = sttrack_io::simulation::load("highway100", Some("paper"), None, &["seed=3"]).unwrap();
/// assert_eq!(sc.setup.sim.seed, 3);
/// ```
pub fn load<S: AsRef<str>>(
    scenario: &str,
    controller: Option<&str>,
    vehicle: Option<&str>,
    sets: &[S],
) -> Result<Loaded, ScenarioError> {
    load_source(ScenarioSource::open(scenario)?, controller, vehicle, sets)
}

/// [`load`] of a scenario source already opened (a file, a built-in, or one built from
/// command-line options with [`ScenarioSource::from_text`]).
pub fn load_source<S: AsRef<str>>(
    mut src: ScenarioSource,
    controller: Option<&str>,
    vehicle: Option<&str>,
    sets: &[S],
) -> Result<Loaded, ScenarioError> {
    if let Some(c) = controller {
        src.set("controller", c)?;
    }
    if let Some(v) = vehicle {
        src.set("vehicle", v)?;
    }
    src.set_all(sets)?;
    let sc = src.parse()?;
    let setup = sc.run_setup()?;
    let planned = sc.plan(
        src.base_dir(),
        Some((setup.controller_model(), setup.sim.road_grade)),
    )?;
    Ok(Loaded {
        name: sc.display_name(&src.name).to_string(),
        road: planned.road,
        target: planned.target,
        setup,
        warnings: planned.warnings,
        recorded: sc.target.is_some(),
        road_notes: sc.road_notes(src.base_dir()),
        target_heading: planned.target_heading,
    })
}

/// Why a simulation could not run.
#[derive(Debug, Error)]
pub enum SimulateError {
    /// The settings were rejected before the first step.
    #[error("cannot start the run: {0}")]
    Start(#[source] SetupError),
    /// The driven samples do not form a trajectory.
    #[error("actual trajectory: {0}")]
    Actual(#[source] TrajectoryError),
}

/// Everything one closed-loop run produced.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The run: driven states, controller log, status.
    pub run: ClosedLoopRun,
    /// The driven trajectory.
    pub actual: Trajectory,
    /// The judgement of the drive against the target (default settings).
    pub evaluation: Evaluation,
    /// The `summary.json` content.
    pub report: EvaluationReport,
}

impl Simulation {
    /// The judgement summary.
    pub fn summary(&self) -> &Summary {
        &self.report.summary
    }
}

/// Drives the simulated vehicle along `target` on `path` with `setup` and judges the drive
/// with the default [`JudgementSettings`]. A diverged run is returned too (its status says so).
pub fn simulate(
    scenario_name: &str,
    path: &dyn ReferencePath,
    target: &Trajectory,
    setup: &RunSetup,
) -> Result<Simulation, SimulateError> {
    let run = closed_loop::run_setup(target, path, setup).map_err(SimulateError::Start)?;
    judge(scenario_name, target, run, setup)
}

/// [`simulate`] with a target re-planned while driving: runs
/// [`closed_loop::run_schedule`] and judges the drive against the target in force at each
/// instant ([`TargetSchedule::composite`] on the control grid), which it returns with the
/// simulation (write it as the run's `target.csv`).
pub fn simulate_schedule(
    scenario_name: &str,
    path: &dyn ReferencePath,
    schedule: &TargetSchedule<'_>,
    setup: &RunSetup,
) -> Result<(Trajectory, Simulation), SimulateError> {
    let run = closed_loop::run_schedule(
        schedule,
        path,
        &setup.vehicle,
        setup.controller_model(),
        &setup.controller,
        &setup.sim,
    )
    .map_err(SimulateError::Start)?;
    let target = schedule
        .composite(setup.sim.dt_s)
        .map_err(|e| SimulateError::Start(SetupError::Target(e)))?;
    let sim = judge(scenario_name, &target, run, setup)?;
    Ok((target, sim))
}

/// Judges a finished run against `target` (default settings) and builds its report.
fn judge(
    scenario_name: &str,
    target: &Trajectory,
    run: ClosedLoopRun,
    setup: &RunSetup,
) -> Result<Simulation, SimulateError> {
    let actual = run.trajectory(target).map_err(SimulateError::Actual)?;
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
        target_selection: None,
        actual_selection: None,
        epoch_s: target.epoch().to_string(),
        skipped_before: ev.skipped_before,
        skipped_after: ev.skipped_after,
        settings,
        summary,
        target_heading: None,
        actual_heading: None,
    };
    Ok(Simulation {
        run,
        actual,
        evaluation: ev,
        report,
    })
}

/// Writes the files of a run directory into `stage`: `target.csv`, `actual.csv`, `errors.csv`,
/// `summary.json`, `control.csv` and `run.json` (figures are the caller's). A recorded target's
/// heading column (`sim.report.target_heading`, set it from [`Loaded::target_heading`]) is
/// written to `summary.json` and `run.json`.
pub fn write_run_files(
    stage: &StagedDir,
    scenario_name: &str,
    target: &Trajectory,
    setup: &RunSetup,
    sim: &Simulation,
) -> Result<(), OutputError> {
    stage.write("target.csv", trajectory_to_csv(target))?;
    stage.write("actual.csv", run_dir::actual_csv(&sim.run))?;
    stage.write(
        "errors.csv",
        evaluation::errors_to_csv(&sim.evaluation.deviations),
    )?;
    stage.write("summary.json", evaluation::report_to_json(&sim.report))?;
    stage.write("control.csv", run_dir::control_csv(&sim.run))?;
    stage.write(
        "run.json",
        run_dir::run_json(
            scenario_name,
            setup,
            &sim.run,
            sim.report.target_heading.as_ref(),
        ),
    )?;
    Ok(())
}
