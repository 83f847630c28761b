//! Comparing co-simulation runs: their `summary.json` files read back, grouped by merge
//! strategy and demand (seeds averaged), as a table and as the points of a
//! capacity-versus-demand figure.
//!
//! A run's strategy is `sumo` when SUMO merged on its own (no connected vehicles or no
//! coordinator), `perfect` when the slots assumed perfect tracking (all-zero envelopes), else
//! the connected vehicles' controller (with `+ scenario envelopes` when the slots used the
//! scenario's envelopes rather than a measured file).
//!
//! ```
//! use sttrack_sumo::compare::{Outcome, RunResult, group};
//! let run = |strategy: &str, seed, q| RunResult {
//!     dir: format!("{strategy}-{seed}").into(), strategy: strategy.into(), seed,
//!     mainline_veh_h: 1500.0, ramp_veh_h: 400.0, duration_s: 600.0,
//!     outcome: Outcome { throughput_veh_h: q, delay_mean_s: Some(2.0), delay_p95_s: Some(8.0),
//!         min_merge_pet_s: Some(1.2 + q / 1e4), collisions: 0, gaps_below_required: 0,
//!         merges: 50, coordinated_merges: 50 } };
//! let g = group(&[run("paper", 1, 1900.0), run("paper", 2, 1950.0), run("sumo", 1, 2000.0)]);
//! assert_eq!(g.len(), 2);
//! assert_eq!((g[0].strategy.as_str(), g[0].runs, g[0].outcome.merges), ("paper", 2, 100));
//! assert!((g[0].outcome.throughput_veh_h - 1925.0).abs() < 1e-9);
//! assert!((g[0].outcome.min_merge_pet_s.unwrap() - 1.39).abs() < 1e-9); // the smaller one
//! ```

use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A run directory that cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// `summary.json` could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// `summary.json` is not a co-simulation summary.
    #[error("{path}: not a `sttrack merge cosim` summary: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
}

/// The fields of `summary.json` a comparison needs (the rest is ignored).
#[derive(Debug, Deserialize)]
struct SummaryIn {
    format: String,
    seed: u64,
    duration_s: f64,
    demand_mainline_veh_h: f64,
    demand_ramp_veh_h: f64,
    cav_share: f64,
    coordinated: bool,
    controller: String,
    envelopes_source: String,
    throughput_veh_h: f64,
    collisions: usize,
    gaps_below_required: usize,
    merges: usize,
    coordinated_merges: usize,
    delay_mean_s: Option<f64>,
    delay_p95_s: Option<f64>,
    min_merge_pet_s: Option<f64>,
}

/// What a run (or a group of runs) came to.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Throughput after the merge, veh/h (of a group: the mean).
    pub throughput_veh_h: f64,
    /// Mean delay against free flow, s (of a group: the mean of the runs that have one).
    pub delay_mean_s: Option<f64>,
    /// 95th percentile of the delay, s (of a group: the mean).
    pub delay_p95_s: Option<f64>,
    /// Smallest post-encroachment time of a merge pair, s (of a group: the smallest).
    pub min_merge_pet_s: Option<f64>,
    /// Collisions (SUMO's count; of a group: the sum, as for the counts below).
    pub collisions: usize,
    /// Merge pairs closer than the spacing rule's gap.
    pub gaps_below_required: usize,
    /// Merges.
    pub merges: usize,
    /// Merges the coordinator planned.
    pub coordinated_merges: usize,
}

/// The CSV columns of an [`Outcome`].
const OUTCOME_COLUMNS: &str = "throughput_veh_h,delay_mean_s,delay_p95_s,min_merge_pet_s,collisions,gaps_below_required,merges,coordinated_merges";

impl Outcome {
    fn csv(&self) -> String {
        format!(
            "{:.1},{},{},{},{},{},{},{}",
            self.throughput_veh_h,
            opt(self.delay_mean_s, 2),
            opt(self.delay_p95_s, 2),
            opt(self.min_merge_pet_s, 3),
            self.collisions,
            self.gaps_below_required,
            self.merges,
            self.coordinated_merges
        )
    }
}

/// One run, as compared.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Its directory.
    pub dir: PathBuf,
    /// Merge strategy (see the module documentation).
    pub strategy: String,
    /// Seed.
    pub seed: u64,
    /// Mainline demand, veh/h.
    pub mainline_veh_h: f64,
    /// Ramp demand, veh/h.
    pub ramp_veh_h: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// What it came to.
    pub outcome: Outcome,
}

/// Reads `DIR/summary.json` of a `sttrack merge cosim` run.
pub fn read_run(dir: &Path) -> Result<RunResult, CompareError> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|source| CompareError::Read {
        path: path.clone(),
        source,
    })?;
    let s: SummaryIn = serde_json::from_str(&text).map_err(|e| CompareError::Parse {
        path: path.clone(),
        message: e.to_string(),
    })?;
    if s.format != crate::report::SUMMARY_FORMAT {
        return Err(CompareError::Parse {
            path,
            message: format!(
                "format `{}`, expected `{}`",
                s.format,
                crate::report::SUMMARY_FORMAT
            ),
        });
    }
    let strategy = if s.cav_share <= 0.0 || !s.coordinated {
        "sumo".to_string()
    } else if s.envelopes_source == "perfect" {
        "perfect".to_string()
    } else if s.envelopes_source == "scenario" {
        format!("{} + scenario envelopes", s.controller)
    } else {
        s.controller.clone()
    };
    Ok(RunResult {
        dir: dir.into(),
        strategy,
        seed: s.seed,
        mainline_veh_h: s.demand_mainline_veh_h,
        ramp_veh_h: s.demand_ramp_veh_h,
        duration_s: s.duration_s,
        outcome: Outcome {
            throughput_veh_h: s.throughput_veh_h,
            delay_mean_s: s.delay_mean_s,
            delay_p95_s: s.delay_p95_s,
            min_merge_pet_s: s.min_merge_pet_s,
            collisions: s.collisions,
            gaps_below_required: s.gaps_below_required,
            merges: s.merges,
            coordinated_merges: s.coordinated_merges,
        },
    })
}

/// The runs of one strategy at one demand, seeds taken together.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupResult {
    /// Merge strategy.
    pub strategy: String,
    /// Mainline demand, veh/h.
    pub mainline_veh_h: f64,
    /// Ramp demand, veh/h.
    pub ramp_veh_h: f64,
    /// Number of runs (seeds).
    pub runs: usize,
    /// What they came to together.
    pub outcome: Outcome,
}

impl GroupResult {
    /// Total demand, veh/h.
    pub fn demand_veh_h(&self) -> f64 {
        self.mainline_veh_h + self.ramp_veh_h
    }
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (n, sum) = v.fold((0u32, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| sum / f64::from(n))
}

/// Groups `runs` by strategy and demand: in ascending total demand, and at one demand the
/// strategies in the order they first appear in `runs`.
pub fn group(runs: &[RunResult]) -> Vec<GroupResult> {
    let mut strategies: Vec<&str> = Vec::new();
    let mut keys: Vec<(&str, f64, f64)> = Vec::new();
    for r in runs {
        if !strategies.contains(&r.strategy.as_str()) {
            strategies.push(&r.strategy);
        }
        let k = (r.strategy.as_str(), r.mainline_veh_h, r.ramp_veh_h);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let rank = |s: &str| {
        strategies
            .iter()
            .position(|x| *x == s)
            .unwrap_or(usize::MAX)
    };
    keys.sort_by(|a, b| {
        (a.1 + a.2)
            .total_cmp(&(b.1 + b.2))
            .then(rank(a.0).cmp(&rank(b.0)))
    });
    keys.into_iter()
        .map(|(strategy, m, q)| {
            let g: Vec<&RunResult> = runs
                .iter()
                .filter(|r| r.strategy == strategy && r.mainline_veh_h == m && r.ramp_veh_h == q)
                .collect();
            let o = || g.iter().map(|r| &r.outcome);
            let sum = |f: fn(&Outcome) -> usize| o().map(f).sum::<usize>();
            GroupResult {
                strategy: strategy.into(),
                mainline_veh_h: m,
                ramp_veh_h: q,
                runs: g.len(),
                outcome: Outcome {
                    throughput_veh_h: mean(o().map(|r| r.throughput_veh_h)).unwrap_or(f64::NAN),
                    delay_mean_s: mean(o().filter_map(|r| r.delay_mean_s)),
                    delay_p95_s: mean(o().filter_map(|r| r.delay_p95_s)),
                    min_merge_pet_s: o().filter_map(|r| r.min_merge_pet_s).min_by(f64::total_cmp),
                    collisions: sum(|r| r.collisions),
                    gaps_below_required: sum(|r| r.gaps_below_required),
                    merges: sum(|r| r.merges),
                    coordinated_merges: sum(|r| r.coordinated_merges),
                },
            }
        })
        .collect()
}

/// Strategies in the order of their first group, each with its `(total demand, throughput)`
/// points in ascending demand: the lines of the capacity-versus-demand figure.
pub fn capacity_lines(groups: &[GroupResult]) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for g in groups {
        let p = (g.demand_veh_h(), g.outcome.throughput_veh_h);
        match out.iter_mut().find(|(s, _)| *s == g.strategy) {
            Some((_, pts)) => pts.push(p),
            None => out.push((g.strategy.clone(), vec![p])),
        }
    }
    for (_, pts) in &mut out {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(String::new, |v| format!("{v:.decimals$}"))
}

/// `comparison.csv`: one row per group.
pub fn groups_csv(groups: &[GroupResult]) -> String {
    let mut s = format!("strategy,mainline_veh_h,ramp_veh_h,runs,{OUTCOME_COLUMNS}\n");
    for g in groups {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            g.strategy,
            g.mainline_veh_h,
            g.ramp_veh_h,
            g.runs,
            g.outcome.csv()
        );
    }
    s
}

/// `runs.csv`: one row per run.
pub fn runs_csv(runs: &[RunResult]) -> String {
    let mut s =
        format!("dir,strategy,seed,mainline_veh_h,ramp_veh_h,duration_s,{OUTCOME_COLUMNS}\n");
    for r in runs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.dir.display(),
            r.strategy,
            r.seed,
            r.mainline_veh_h,
            r.ramp_veh_h,
            r.duration_s,
            r.outcome.csv()
        );
    }
    s
}

/// The groups as a Markdown table (what `sttrack merge compare` prints).
pub fn groups_markdown(groups: &[GroupResult]) -> String {
    let mut s = String::from(
        "| demand mainline + ramp (veh/h) | strategy | runs | throughput (veh/h) | delay mean / p95 (s) | min merge PET (s) | collisions | gaps below required | merges (coordinated) |\n|---|---|---:|---:|---|---:|---:|---:|---|\n",
    );
    for g in groups {
        let o = &g.outcome;
        let _ = writeln!(
            s,
            "| {} + {} | {} | {} | {:.0} | {} / {} | {} | {} | {} | {} ({}) |",
            g.mainline_veh_h,
            g.ramp_veh_h,
            g.strategy,
            g.runs,
            o.throughput_veh_h,
            opt(o.delay_mean_s, 2),
            opt(o.delay_p95_s, 2),
            opt(o.min_merge_pet_s, 2),
            o.collisions,
            o.gaps_below_required,
            o.merges,
            o.coordinated_merges
        );
    }
    s
}
