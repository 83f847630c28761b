//! `sttrack sweep`: run a scenario over a grid of `--set` parameters in parallel, resumably;
//! `sttrack sweep merge` joins shard directories; `sttrack sweep summarize` prints
//! per-parameter statistics.

use crate::Global;
use crate::progress::{Eta, format_left};
use anyhow::bail;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use sttrack::sweep::{Grid, Outcome, Value, ineffective_axes};
use sttrack_io::executor::run_cases;
use sttrack_io::results::{self, ResultsWriter};
use sttrack_io::sweep::Sweep;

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
    let sweep = Sweep::prepare(&scenario, &a.set, &a.grid, a.shard.as_deref())?;
    let inert = sweep.inert_axes();
    for key in &inert {
        eprintln!(
            "warning: grid axis `{key}` changes nothing under this scenario's settings: each of its values resolves to the same settings (with the other axes and --set), so its cases differ at most in their random seeds"
        );
    }
    let Sweep {
        runner,
        grid,
        shard,
        manifest,
    } = sweep;
    let (writer, done) = ResultsWriter::open(&out, &manifest)?;
    let todo = results::remaining(shard.cases(&grid), &done);
    let total = todo.len() + done.len();
    let eta = Arc::new(Mutex::new(Eta::new(todo.len())));
    let started = Instant::now();
    let bar = sweep_bar(global, total, &eta, started);
    bar.set_position(done.len() as u64);
    let saved = Arc::new(AtomicUsize::new(done.len()));
    resume_on_interrupt(bar.clone(), &out, Arc::clone(&saved), total)?;
    let write_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let outcomes = run_cases(
        &todo,
        a.threads,
        |c| {
            let _timing = Timing::start(&eta, started, c.index);
            runner.run(c)
        },
        |o| {
            match writer.append(o) {
                Ok(()) => {
                    saved.fetch_add(1, Ordering::Relaxed);
                }
                Err(e) => {
                    if let Ok(mut slot) = write_error.lock() {
                        slot.get_or_insert(e.into());
                    }
                }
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
    warn_ineffective(&grid, &all, &inert);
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

/// Relative tolerance under which a grid axis that moved no metric is warned about.
const INEFFECTIVE_REL_TOL: f64 = 1e-6;

/// Warns of the grid axes (not `seed`, not those already warned of as `inert`) whose values
/// changed no metric by more than [`INEFFECTIVE_REL_TOL`] in the cases run (all of the grid).
fn warn_ineffective(grid: &Grid, all: &[Outcome<Vec<f64>>], inert: &[String]) {
    for k in ineffective_axes(grid, all, INEFFECTIVE_REL_TOL) {
        let Some(axis) = grid.axes.get(k) else {
            continue;
        };
        if axis.key == "seed" || inert.contains(&axis.key) {
            continue;
        }
        eprintln!(
            "warning: grid axis `{}` changed no metric by more than 1 part in 10⁶ in these cases: under this scenario's settings its values have no effect (a localisation latency the controller compensates exactly, for example)",
            axis.key
        );
    }
}

/// The sweep's progress bar (hidden with `--quiet` or off a terminal): cases done of `total`
/// and the time left by [`Eta`] (the mean of the cases finished in this run, over the workers)
/// from `started`.
fn sweep_bar(global: Global, total: usize, eta: &Arc<Mutex<Eta>>, started: Instant) -> ProgressBar {
    if global.quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total as u64);
    let eta = Arc::clone(eta);
    let left = move |_: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
        let now = started.elapsed().as_secs_f64();
        let s = eta.lock().ok().and_then(|e| e.left_s(now));
        let _ = w.write_str(&format_left(s));
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} cases, {per_sec}, eta {left} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .with_key("left", left)
        .progress_chars("=> "),
    );
    bar.enable_steady_tick(Duration::from_millis(500));
    bar
}

/// Marks a case as running in the [`Eta`] until dropped (also when the case panics).
struct Timing<'a> {
    eta: &'a Mutex<Eta>,
    started: Instant,
    id: usize,
}

impl<'a> Timing<'a> {
    fn start(eta: &'a Mutex<Eta>, started: Instant, id: usize) -> Self {
        if let Ok(mut e) = eta.lock() {
            e.start(id, started.elapsed().as_secs_f64());
        }
        Self { eta, started, id }
    }
}

impl Drop for Timing<'_> {
    fn drop(&mut self) {
        if let Ok(mut e) = self.eta.lock() {
            e.finish(self.id, self.started.elapsed().as_secs_f64());
        }
    }
}

/// On Ctrl-C (SIGINT): clears the bar, says how many cases are saved and the command that
/// resumes the sweep (this process's own command line, quoted for a POSIX shell), and exits
/// with 130 as a shell reports a process ended by SIGINT. A re-run skips the saved cases; a
/// case in flight is run again.
fn resume_on_interrupt(
    bar: ProgressBar,
    out: &Path,
    saved: Arc<AtomicUsize>,
    total: usize,
) -> anyhow::Result<()> {
    let csv = out.join(results::CSV_NAME);
    let command = resume_command(std::env::args_os());
    ctrlc::set_handler(move || {
        bar.finish_and_clear();
        eprintln!(
            "interrupted: {} of {total} cases are saved in {}; resume with: {command}",
            saved.load(Ordering::Relaxed),
            csv.display()
        );
        std::process::exit(130);
    })
    .map_err(|e| anyhow::anyhow!("cannot catch Ctrl-C: {e}"))
}

/// The command line `args` quoted for a POSIX shell (each word as it was given).
fn resume_command(args: impl Iterator<Item = std::ffi::OsString>) -> String {
    let words: Vec<String> = args.map(|a| a.to_string_lossy().into_owned()).collect();
    shlex::try_join(words.iter().map(String::as_str)).unwrap_or_else(|_| words.join(" "))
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
