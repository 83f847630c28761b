//! `sttrack sweep`: run a scenario over a grid of `--set` parameters in parallel, resumably;
//! `sttrack sweep merge` joins shard directories; `sttrack sweep summarize` prints
//! per-parameter statistics.

use crate::Global;
use anyhow::{Context, bail};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use sttrack::closed_loop::{self, RunStatus};
use sttrack::judgement::{self, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack::road::Alignment;
use sttrack::sweep::{
    Case, Grid, Shard, Value, fnv1a64, judgement_case, summary_metric_names, summary_metrics,
};
use sttrack::trajectory::Trajectory;
use sttrack_io::executor::run_cases;
use sttrack_io::results::{self, Manifest, ResultsWriter};
use sttrack_io::scenario::ScenarioSource;
use sttrack_io::settings::canonical_key;

/// Arguments of `sttrack sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    action: Option<Action>,
    #[command(flatten)]
    run: RunArgs,
}

/// Running a sweep.
#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Scenario: a built-in name (`sttrack scenarios`), a scenario TOML file, or
    /// `synthetic-offsets` (no vehicle: the
    /// judgement of a target against a copy of itself with given lead/lateral offsets, delay
    /// and position noise; keys speed_mps, radius_m, duration_s, lead_m, lateral_m, delay_s,
    /// noise_m, threshold_m, seed).
    #[arg(long, required = true)]
    scenario: Option<String>,
    /// The grid: `key=v1,v2; key=a:step:b; key=1..200` with the `--set` keys of `simulate`.
    #[arg(long, default_value = "")]
    grid: String,
    /// A fixed override for every case, `key=value` (repeatable), as in `simulate`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory (created; a re-run into it resumes and skips the cases already done).
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Run only the cases whose index mod n is i (`i/n`, 0 ≤ i < n).
    #[arg(long)]
    shard: Option<String>,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

#[derive(Debug, clap::Subcommand)]
enum Action {
    /// Join the results of shard directories into one unsharded result.
    Merge {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// The shard directories.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
    /// Print the mean, p95 and max of metrics for every value of every parameter.
    Summarize {
        /// A sweep directory.
        dir: PathBuf,
        /// Metrics to show (default: the max_abs of lead_lag, lateral, speed_error, heading_error).
        #[arg(long, value_delimiter = ',')]
        metric: Vec<String>,
        /// Also draw `DIR/figures/<metric>_vs_<parameter>.svg`: the mean of each metric against
        /// each numeric parameter (except `seed`), one line per controller.
        #[arg(long)]
        figures: bool,
    },
}

/// What a case runs.
pub(crate) enum Runner {
    /// [`judgement_case`]: the judgement of a perturbed copy of a planned target.
    Synthetic,
    /// A closed-loop scenario (as `sttrack simulate`), with the case's parameters as `--set`
    /// overrides.
    Scenario(Box<ScenarioRunner>),
}

/// A scenario with the overrides common to every case applied.
pub(crate) struct ScenarioRunner {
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

impl Runner {
    /// The runner of `scenario` with the fixed overrides `sets`; `grid_keys` decides whether
    /// the target can be planned once for all cases.
    pub(crate) fn load(scenario: &str, sets: &[String], grid: &str) -> anyhow::Result<Self> {
        if scenario == "synthetic-offsets" {
            if !sets.is_empty() {
                bail!("--set: synthetic-offsets takes its parameters from --grid only");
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

    pub(crate) fn check(&self, key: &str, value: &Value) -> Result<(), String> {
        match self {
            Self::Synthetic => judgement_case::check(key, value),
            Self::Scenario(r) => {
                let mut src = r.base.clone();
                src.set(key, &value.canonical())
                    .map_err(|e| e.to_string())?;
                let sc = src.parse().map_err(|e| e.to_string())?;
                sc.run_setup().map(|_| ()).map_err(|e| e.to_string())
            }
        }
    }

    /// A fingerprint of everything a case depends on besides its parameters.
    pub(crate) fn fingerprint(&self) -> String {
        match self {
            Self::Synthetic => format!("{:016x}", fnv1a64(b"synthetic-offsets v1")),
            Self::Scenario(r) => format!("{:016x}", fnv1a64(r.base.table.to_string().as_bytes())),
        }
    }

    pub(crate) fn metrics(&self) -> Vec<String> {
        summary_metric_names()
    }

    /// Runs one case to its summary.
    pub(crate) fn summary(&self, case: &Case) -> Result<Summary, String> {
        match self {
            Self::Synthetic => judgement_case::run(case),
            Self::Scenario(r) => r.run(case),
        }
    }

    pub(crate) fn run(&self, case: &Case) -> Result<Vec<f64>, String> {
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
                planned = sc
                    .plan_target_for(src.base_dir(), setup.controller_model())
                    .map_err(|x| e(&x))?;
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

/// Runs the command.
pub fn run(args: Args, global: Global) -> anyhow::Result<()> {
    match args.action {
        Some(Action::Merge { out, shards }) => merge(&shards, &out, global),
        Some(Action::Summarize {
            dir,
            metric,
            figures,
        }) => summarize(&dir, &metric, figures, global),
        None => sweep(args.run, global),
    }
}

fn sweep(a: RunArgs, global: Global) -> anyhow::Result<()> {
    let (Some(scenario), Some(out)) = (a.scenario, a.out) else {
        bail!("--scenario and --out are required");
    };
    let runner = Runner::load(&scenario, &a.set, &a.grid)?;
    let grid = Grid::parse(&a.grid, |k, v| runner.check(k, v)).context("--grid")?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).context("--shard")?,
        None => Shard::ALL,
    };
    let manifest = Manifest {
        scenario: std::iter::once(scenario.clone())
            .chain(a.set.iter().map(|s| format!("--set {s}")))
            .collect::<Vec<_>>()
            .join(" "),
        fingerprint: runner.fingerprint(),
        grid: a.grid.clone(),
        shard: (shard.count > 1).then(|| shard.to_string()),
        metrics: runner.metrics(),
    };
    let (writer, done) = ResultsWriter::open(&out, &manifest)?;
    let todo = results::remaining(shard.cases(&grid), &done);
    let total = todo.len() + done.len();
    let bar = if global.quiet || !std::io::stderr().is_terminal() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(total as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} cases, {per_sec}, eta {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_position(done.len() as u64);
    let write_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let outcomes = run_cases(
        &todo,
        a.threads,
        |c| runner.run(c),
        |o| {
            if let (Err(e), Ok(mut slot)) = (writer.append(o), write_error.lock()) {
                slot.get_or_insert(e.into());
            }
            bar.inc(1);
        },
    )?;
    bar.finish_and_clear();
    if let Some(e) = write_error.into_inner().ok().flatten() {
        return Err(e.context("appending results"));
    }
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count()
        + done.iter().filter(|o| o.result.is_err()).count();
    let resumed = done.len();
    let mut all = done;
    all.extend(outcomes);
    writer.finish(&all)?;
    if !global.quiet {
        println!(
            "{total} cases ({resumed} already done, {failed} failed) -> {}",
            out.join(results::CSV_NAME).display()
        );
    }
    if failed > 0 {
        eprintln!(
            "warning: {failed} case(s) failed; their errors are in the `error` column of {}",
            out.join(results::CSV_NAME).display()
        );
    }
    Ok(())
}

fn merge(shards: &[PathBuf], out: &std::path::Path, global: Global) -> anyhow::Result<()> {
    let rep = results::merge(shards, out)?;
    if !global.quiet {
        println!(
            "{} rows -> {}",
            rep.rows,
            out.join(results::CSV_NAME).display()
        );
    }
    if rep.missing > 0 {
        eprintln!(
            "warning: {} case(s) of the grid are in no shard",
            rep.missing
        );
    }
    Ok(())
}

fn summarize(
    dir: &std::path::Path,
    metric: &[String],
    figures: bool,
    global: Global,
) -> anyhow::Result<()> {
    let (manifest, grid, rows) = results::read_dir(dir)?;
    let wanted: Vec<String> = if metric.is_empty() {
        ["lead_lag", "lateral", "speed_error", "heading_error"]
            .iter()
            .map(|s| format!("{s}_max_abs"))
            .filter(|m| manifest.metrics.contains(m))
            .collect()
    } else {
        metric.to_vec()
    };
    for m in &wanted {
        if !manifest.metrics.contains(m) {
            bail!(
                "--metric `{m}`: not a metric of {} (known: {})",
                dir.display(),
                manifest.metrics.join(", ")
            );
        }
    }
    let stats = results::summarize(&grid, &manifest.metrics, &rows);
    if figures {
        let n = draw_figures(dir, &grid, &manifest.metrics, &wanted, &rows)?;
        if !global.quiet {
            println!("{n} figures -> {}", dir.join("figures").display());
        }
    }
    if global.quiet {
        return Ok(());
    }
    print!("{}", render_table(&stats, &wanted, rows.len(), grid.len()));
    Ok(())
}

/// Sensitivity figures: for every numeric axis but `seed` and every wanted metric, the mean over
/// the successful cases at each value, one line per controller (or one line when the grid has
/// no controller axis). Returns the number of figures.
fn draw_figures(
    dir: &std::path::Path,
    grid: &Grid,
    metrics: &[String],
    wanted: &[String],
    rows: &[results::Row],
) -> anyhow::Result<usize> {
    use sttrack_plot::{Format, SensitivityLine, sensitivity_figure};
    let ctl_axis = grid.axes.iter().position(|a| a.key == "controller");
    let groups: Vec<Option<&Value>> = match ctl_axis {
        Some(k) => grid.axes[k].values.iter().map(Some).collect(),
        None => vec![None],
    };
    let stage = sttrack_io::output::StagedDir::new(dir.join("figures"))?;
    let mut n = 0;
    for (k, axis) in grid.axes.iter().enumerate() {
        if axis.key == "seed" || axis.values.iter().any(|v| v.as_f64().is_none()) {
            continue;
        }
        for m in wanted {
            let Some(mi) = metrics.iter().position(|x| x == m) else {
                continue;
            };
            let lines: Vec<SensitivityLine> = groups
                .iter()
                .map(|g| SensitivityLine {
                    label: g.map_or_else(|| "all cases".to_string(), Value::canonical),
                    points: axis
                        .values
                        .iter()
                        .map(|x| {
                            let ys: Vec<f64> = rows
                                .iter()
                                .filter(|r| r.case.params.get(k).map(|p| &p.1) == Some(x))
                                .filter(|r| {
                                    g.is_none_or(|g| {
                                        ctl_axis.and_then(|c| r.case.params.get(c)).map(|p| &p.1)
                                            == Some(g)
                                    })
                                })
                                .filter_map(|r| r.result.as_ref().ok()?.get(mi).copied())
                                .filter(|y| y.is_finite())
                                .collect();
                            #[allow(clippy::cast_precision_loss)]
                            let mean = ys.iter().sum::<f64>() / ys.len() as f64;
                            (x.as_f64().unwrap_or(f64::NAN), mean)
                        })
                        .collect(),
                })
                .collect();
            let Ok(svg) =
                sensitivity_figure(&axis.key, &format!("{m} (mean)"), &lines, Format::Svg)
            else {
                continue;
            };
            stage.write(&format!("{m}_vs_{}.svg", axis.key), svg)?;
            n += 1;
        }
    }
    stage.commit()?;
    Ok(n)
}

/// The summary table as text (one block per parameter).
fn render_table(
    stats: &[results::ParamStats],
    wanted: &[String],
    rows: usize,
    cases: usize,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "{rows} of {cases} cases done");
    for p in stats {
        let _ = writeln!(s, "\n{}", p.key);
        let _ = write!(s, "  {:>14} {:>6} {:>6}", "value", "cases", "failed");
        for m in wanted {
            let _ = write!(s, " | {m:^38}");
        }
        let _ = writeln!(s);
        let _ = write!(s, "  {:>14} {:>6} {:>6}", "", "", "");
        for _ in wanted {
            let _ = write!(s, " | {:>12} {:>12} {:>12}", "mean", "p95", "max");
        }
        let _ = writeln!(s);
        for v in &p.values {
            let _ = write!(
                s,
                "  {:>14} {:>6} {:>6}",
                v.value.canonical(),
                v.cases,
                v.failed
            );
            for m in wanted {
                if let Some(ms) = v.metrics.iter().find(|x| &x.metric == m) {
                    let _ = write!(s, " | {:>12.6} {:>12.6} {:>12.6}", ms.mean, ms.p95, ms.max);
                }
            }
            let _ = writeln!(s);
        }
    }
    s
}
