//! A sweep ready to run: the scenario with its fixed overrides, the grid and the shard, as
//! `sttrack sweep` and the Python package (in-process or as Ray tasks) run it. Every case is
//! seeded from its own parameters, so any split of the cases over threads, processes or
//! machines gives the same rows.

use crate::executor::{ExecutorError, run_cases};
use crate::results::{Manifest, Row};
use crate::scenario::{ScenarioError, ScenarioSource};
use crate::settings::canonical_key;
use sttrack::closed_loop::{self, RunStatus};
use sttrack::judgement::{self, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack::road::Alignment;
use sttrack::sweep::{
    Case, Grid, GridError, Outcome, Shard, Value, fnv1a64, inert_axes, judgement_case,
    summary_metric_names, summary_metrics,
};
use sttrack::trajectory::Trajectory;
use thiserror::Error;

/// The pseudo-scenario of [`judgement_case`]: no vehicle, the judgement of a perturbed copy of
/// a planned target.
pub const SYNTHETIC: &str = "synthetic-offsets";

/// The largest grid (without its `seed` axis) whose axes [`Sweep::inert_axes`] checks: it
/// resolves the settings of every case once.
pub const INERT_CHECK_MAX_CASES: usize = 4096;

/// Why a sweep could not be set up.
#[derive(Debug, Error)]
pub enum SweepError {
    /// The scenario or a fixed override is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// `synthetic-offsets` was given fixed overrides.
    #[error("--set: synthetic-offsets takes its parameters from --grid only")]
    SyntheticSet,
    /// The grid text is malformed or a value is rejected.
    #[error("--grid: {0}")]
    Grid(#[source] GridError),
    /// The shard text is malformed.
    #[error("--shard: {0}")]
    Shard(#[source] GridError),
    /// The worker threads could not start.
    #[error(transparent)]
    Executor(#[from] ExecutorError),
    /// The shard holds more cases than one sweep runs ([`MAX_SWEEP_CASES`]).
    #[error(
        "--grid: {cases} cases to run, more than the {limit} one sweep runs: split it with --shard i/n (each shard a separate sweep) or narrow the grid"
    )]
    TooManyCases {
        /// Cases in the shard.
        cases: usize,
        /// [`MAX_SWEEP_CASES`].
        limit: usize,
    },
}

/// Most cases one sweep (one shard) runs: its case list and result rows are held in memory
/// (about 0.3 kB a case), and at 10 ms a case 10⁶ cases take 2.8 hours on one core.
pub const MAX_SWEEP_CASES: usize = 1_000_000;

/// What a case runs.
pub enum Runner {
    /// [`judgement_case`]: the judgement of a perturbed copy of a planned target.
    Synthetic,
    /// A closed-loop scenario (as `sttrack simulate`), with the case's parameters as `--set`
    /// overrides.
    Scenario(Box<ScenarioRunner>),
}

/// A scenario with the overrides common to every case applied.
pub struct ScenarioRunner {
    base: ScenarioSource,
    /// Road and target planned once, when no grid key can change them.
    fixed: Option<(Alignment, Trajectory)>,
    seed_axis: bool,
}

/// Whether a `--set` key (after its alias is resolved) leaves road, profile and sampling alone.
fn closed_loop_only(key: &str) -> bool {
    let k = canonical_key(key);
    ["controller.", "vehicle.", "simulation."]
        .iter()
        .any(|p| k.starts_with(p))
}

/// A grid value's rejection, without the `--set` of an override's message (the value came
/// from the grid, whose axis the message is prefixed with).
fn grid_message(e: ScenarioError) -> String {
    match e {
        ScenarioError::BadSet { arg, message } => format!("`{arg}`: {message}"),
        ScenarioError::UnknownKey { file, key, message } => {
            format!("{file}: unknown key `{key}` ({message})")
        }
        other => other.to_string(),
    }
}

impl Runner {
    /// The runner of `scenario` (a built-in name, a TOML file or [`SYNTHETIC`]) with the fixed
    /// overrides `sets`; the keys of `grid` decide whether the target is planned once for all
    /// cases.
    pub fn load<S: AsRef<str>>(scenario: &str, sets: &[S], grid: &str) -> Result<Self, SweepError> {
        if scenario == SYNTHETIC {
            if !sets.is_empty() {
                return Err(SweepError::SyntheticSet);
            }
            return Ok(Self::Synthetic);
        }
        let mut base = ScenarioSource::open(scenario)?;
        base.set_all(sets)?;
        let sc = base.parse()?;
        sc.run_setup()?;
        // keys only, to decide about planning once (values are checked by `check`)
        let keys: Vec<&str> = grid
            .split(';')
            .filter_map(|a| a.split_once('=').map(|(k, _)| k.trim()))
            .collect();
        let fixed = if keys.iter().all(|k| closed_loop_only(k)) {
            Some(sc.plan_target(base.base_dir())?)
        } else {
            None
        };
        Ok(Self::Scenario(Box::new(ScenarioRunner {
            base,
            fixed,
            seed_axis: keys.contains(&"seed"),
        })))
    }

    /// Checks one grid value of `key`: the message says why it is rejected.
    pub fn check(&self, key: &str, value: &Value) -> Result<(), String> {
        match self {
            Self::Synthetic => judgement_case::check(key, value),
            Self::Scenario(r) => {
                let mut src = r.base.clone();
                src.set(key, &value.canonical()).map_err(grid_message)?;
                let sc = src.parse().map_err(grid_message)?;
                sc.run_setup().map(|_| ()).map_err(grid_message)
            }
        }
    }

    /// A fingerprint of everything a case depends on besides its parameters.
    pub fn fingerprint(&self) -> String {
        match self {
            Self::Synthetic => format!("{:016x}", fnv1a64(b"synthetic-offsets v1")),
            Self::Scenario(r) => format!("{:016x}", fnv1a64(r.base.table.to_string().as_bytes())),
        }
    }

    /// The metric names of a row, in order.
    pub fn metrics(&self) -> Vec<String> {
        summary_metric_names()
    }

    /// Runs one case to its summary.
    pub fn summary(&self, case: &Case) -> Result<Summary, String> {
        match self {
            Self::Synthetic => judgement_case::run(case),
            Self::Scenario(r) => r.run(case),
        }
    }

    /// What a case with the parameters `params` runs with, as canonical JSON: the scenario's
    /// `road`, `profile`, `sampling` and `target` sections and the closed-loop settings after
    /// profiles, aliases and defaults are resolved, without the per-case seed and with the
    /// controller settings its modes do not read at their defaults
    /// ([`sttrack::control::ControllerConfig::in_use`]). Two cases with equal inputs run alike
    /// up to their random draws. `None` for [`Runner::Synthetic`] (its
    /// parameters are its inputs) and for parameters that do not resolve.
    pub fn resolved_inputs(&self, params: &[(String, Value)]) -> Option<String> {
        let Self::Scenario(r) = self else {
            return None;
        };
        let mut src = r.base.clone();
        for (k, v) in params {
            src.set(k, &v.canonical()).ok()?;
        }
        let mut sc = src.parse().ok()?;
        let mut setup = sc.run_setup().ok()?;
        setup.sim.seed = 0;
        setup.controller = setup.controller.in_use();
        (sc.name, sc.vehicle, sc.controller, sc.simulation) = (None, None, None, None);
        sc.description.clear();
        serde_json::to_string(&(sc, setup)).ok()
    }

    /// Runs one case to its metrics ([`Runner::metrics`] order).
    pub fn run(&self, case: &Case) -> Result<Vec<f64>, String> {
        self.summary(case).map(|s| summary_metrics(&s))
    }
}

impl ScenarioRunner {
    fn run(&self, case: &Case) -> Result<Summary, String> {
        let e = |e: &dyn std::fmt::Display| e.to_string();
        let mut src = self.base.clone();
        for (k, v) in &case.params {
            src.set(k, &v.canonical()).map_err(|x| e(&x))?;
        }
        if !self.seed_axis {
            src.set("seed", &case.seed().to_string())
                .map_err(|x| e(&x))?;
        }
        let sc = src.parse().map_err(|x| e(&x))?;
        let setup = sc.run_setup().map_err(|x| e(&x))?;
        let planned;
        let (road, target) = match &self.fixed {
            Some((r, t)) => (r, t),
            None => {
                // planned within the vehicle's limits, as `simulate` does
                let (r, t, _) = sc
                    .plan_target_for(
                        src.base_dir(),
                        setup.controller_model(),
                        setup.sim.road_grade,
                    )
                    .map_err(|x| e(&x))?;
                planned = (r, t);
                (&planned.0, &planned.1)
            }
        };
        let run = closed_loop::run_setup(target, road, &setup).map_err(|x| e(&x))?;
        if run.status != RunStatus::Completed {
            return Err(run.status.to_string());
        }
        let actual = run.trajectory(target).map_err(|x| e(&x))?;
        let ev = judgement::evaluate(target, &actual, &JudgementSettings::default());
        Ok(Summary::from_deviations(&ev.deviations))
    }
}

/// A sweep ready to run: runner, grid, shard and the manifest of its results directory.
pub struct Sweep {
    /// What each case runs.
    pub runner: Runner,
    /// The full grid.
    pub grid: Grid,
    /// The part of the grid to run ([`Shard::ALL`] by default).
    pub shard: Shard,
    /// The `sweep.json` content.
    pub manifest: Manifest,
}

impl Sweep {
    /// Opens `scenario` with the fixed overrides `sets`, parses `grid` (every value checked
    /// against the scenario) and `shard` (`i/n`, `None` for all cases).
    pub fn prepare<S: AsRef<str>>(
        scenario: &str,
        sets: &[S],
        grid: &str,
        shard: Option<&str>,
    ) -> Result<Self, SweepError> {
        let runner = Runner::load(scenario, sets, grid)?;
        let parsed = Grid::parse(grid, |k, v| runner.check(k, v)).map_err(SweepError::Grid)?;
        let shard = match shard {
            Some(s) => Shard::parse(s).map_err(SweepError::Shard)?,
            None => Shard::ALL,
        };
        // counted before the case list is built: the cases with index ≡ shard.index (mod count)
        let cases = parsed
            .len()
            .saturating_sub(shard.index)
            .div_ceil(shard.count);
        if cases > MAX_SWEEP_CASES {
            return Err(SweepError::TooManyCases {
                cases,
                limit: MAX_SWEEP_CASES,
            });
        }
        let manifest = Manifest {
            scenario: std::iter::once(scenario.to_string())
                .chain(sets.iter().map(|s| format!("--set {}", s.as_ref())))
                .collect::<Vec<_>>()
                .join(" "),
            fingerprint: runner.fingerprint(),
            grid: grid.to_string(),
            shard: (shard.count > 1).then(|| shard.to_string()),
            metrics: runner.metrics(),
        };
        Ok(Self {
            runner,
            grid: parsed,
            shard,
            manifest,
        })
    }

    /// The keys of the grid axes that change nothing under the scenario's settings: every value
    /// of the axis resolves to the same inputs ([`Runner::resolved_inputs`]) for each
    /// combination of the other axes (`localisation.latency_s` under a localisation that
    /// ignores it, a key the controller in use does not read). The `seed` axis is left out (its
    /// effect is in the random draws, not in the settings), and so is every axis when the grid
    /// without it has more than [`INERT_CHECK_MAX_CASES`] cases or the runner is
    /// [`Runner::Synthetic`].
    pub fn inert_axes(&self) -> Vec<String> {
        let axes: Vec<_> = self
            .grid
            .axes
            .iter()
            .filter(|a| a.key != "seed")
            .cloned()
            .collect();
        let grid = Grid { axes };
        if matches!(self.runner, Runner::Synthetic) || grid.len() > INERT_CHECK_MAX_CASES {
            return Vec::new();
        }
        let inputs: Vec<Option<String>> = grid
            .cases()
            .iter()
            .map(|c| self.runner.resolved_inputs(&c.params))
            .collect();
        inert_axes(&grid, &inputs)
            .into_iter()
            .filter_map(|k| grid.axes.get(k).map(|a| a.key.clone()))
            .collect()
    }

    /// The cases of the shard, in index order.
    pub fn cases(&self) -> Vec<Case> {
        self.shard.cases(&self.grid)
    }

    /// Runs the cases with the grid indices `indices` (indices outside the grid are skipped)
    /// on `threads` worker threads (0: one per core); rows in index order.
    pub fn run_indices(&self, indices: &[usize], threads: usize) -> Result<Vec<Row>, SweepError> {
        let cases: Vec<Case> = indices.iter().filter_map(|&i| self.grid.case(i)).collect();
        Ok(run_cases(&cases, threads, |c| self.runner.run(c), |_| {})?)
    }

    /// A row from a case index and its result (as [`Sweep::run_indices`] gives it), or `None`
    /// for an index outside the grid.
    pub fn row(&self, index: usize, result: Result<Vec<f64>, String>) -> Option<Row> {
        Some(Outcome {
            case: self.grid.case(index)?,
            result,
        })
    }
}
