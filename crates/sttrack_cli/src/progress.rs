//! A small shared progress helper for long work: an indicatif bar on stderr (items done, rate,
//! time left) that appears only once the work has run for more than a second, only on a
//! terminal and never with `--quiet`.
//!
//! ```ignore
//! let p = Progress::new(global, Some(runs.len() as u64), "simulating");
//! for r in runs { /* ... */ p.inc(1); }
//! p.finish();
//! ```
#![allow(dead_code)] // a shared helper: not every method is used by every command yet

use crate::Global;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Work shorter than this shows no bar.
pub const SHOW_AFTER: Duration = Duration::from_secs(1);

/// Progress of a counted (or open-ended) piece of work.
#[derive(Debug)]
pub struct Progress {
    bar: Option<ProgressBar>,
    started: Instant,
    shown: std::cell::Cell<bool>,
}

impl Progress {
    /// A progress for `total` items (`None`: a spinner) labelled `what`. Silent when `--quiet`
    /// is given or stderr is not a terminal.
    pub fn new(global: Global, total: Option<u64>, what: &str) -> Self {
        let enabled = !global.quiet && std::io::stderr().is_terminal();
        Self::with_enabled(enabled, total, what)
    }

    /// As [`Progress::new`] with the terminal decision made by the caller (tests).
    pub fn with_enabled(enabled: bool, total: Option<u64>, what: &str) -> Self {
        let bar = enabled.then(|| {
            let bar = match total {
                Some(n) => ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::hidden())
                    .with_style(
                        ProgressStyle::with_template(
                            "{msg} [{bar:30}] {pos}/{len} ({per_sec}, {eta} left)",
                        )
                        .unwrap_or_else(|_| ProgressStyle::default_bar())
                        .progress_chars("=> "),
                    ),
                None => ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
                    .with_style(
                        ProgressStyle::with_template("{spinner} {msg} {pos} ({per_sec})")
                            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                    ),
            };
            bar.set_message(what.to_owned());
            bar
        });
        Self {
            bar,
            started: Instant::now(),
            shown: std::cell::Cell::new(false),
        }
    }

    /// Whether a bar will be drawn (a terminal without `--quiet`).
    pub fn is_enabled(&self) -> bool {
        self.bar.is_some()
    }

    /// Counts `n` more items done; the bar appears once the work has run for [`SHOW_AFTER`].
    pub fn inc(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
            if !self.shown.get() && self.started.elapsed() >= SHOW_AFTER {
                self.shown.set(true);
                bar.set_draw_target(ProgressDrawTarget::stderr());
            }
        }
    }

    /// Replaces the label.
    pub fn set_message(&self, what: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(what.to_owned());
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The time left of a run of cases on parallel workers, from the cases finished so far (not
/// from the first one alone, nor from cases resumed from an earlier run).
///
/// Model: every case still to do lasts the mean duration of the cases finished, a running case
/// that mean less what it has run (at least 0), and each queued case goes to the first worker to
/// become free. The workers are as many as were ever running at once. Times are seconds from
/// the start of the run. With `n` workers free after `f₁ ≤ … ≤ fₙ` (every `fⱼ` at most the mean
/// `d`) and `q` cases queued, the last queued case starts at `f_{(q−1) mod n} + ⌊(q−1)/n⌋·d`,
/// so the run ends at the larger of that plus `d` and `fₙ`.
#[derive(Debug, Clone, Default)]
pub struct Eta {
    queued: usize,
    running: std::collections::BTreeMap<usize, f64>,
    finished: usize,
    busy_s: f64,
    workers: usize,
}

impl Eta {
    /// An estimator for `cases` cases, none started.
    pub fn new(cases: usize) -> Self {
        Self {
            queued: cases,
            ..Self::default()
        }
    }

    /// Case `id` started at `now_s`.
    pub fn start(&mut self, id: usize, now_s: f64) {
        self.queued = self.queued.saturating_sub(1);
        self.running.insert(id, now_s);
        self.workers = self.workers.max(self.running.len());
    }

    /// Case `id` finished at `now_s`.
    pub fn finish(&mut self, id: usize, now_s: f64) {
        if let Some(t0) = self.running.remove(&id) {
            self.finished += 1;
            self.busy_s += (now_s - t0).max(0.0);
        }
    }

    /// Seconds left at `now_s`; `None` until a case has finished.
    pub fn left_s(&self, now_s: f64) -> Option<f64> {
        if self.finished == 0 {
            return None;
        }
        #[allow(clippy::cast_precision_loss)]
        let mean = self.busy_s / self.finished as f64;
        let workers = self.workers.max(1);
        let mut free: Vec<f64> = self
            .running
            .values()
            .map(|t0| (mean - (now_s - t0)).max(0.0))
            .collect();
        free.resize(workers, 0.0);
        free.sort_by(f64::total_cmp);
        let busy_until = free.last().copied().unwrap_or(0.0);
        if self.queued == 0 {
            return Some(busy_until);
        }
        let last = self.queued - 1;
        #[allow(clippy::cast_precision_loss)]
        let rounds = (last / workers) as f64;
        let last_start = free.get(last % workers).copied().unwrap_or(0.0) + rounds * mean;
        Some(busy_until.max(last_start + mean))
    }
}

/// A time left as the progress bar shows it: `?` when unknown, `42s`, `3m07s`, `2h05m`.
pub fn format_left(left_s: Option<f64>) -> String {
    let Some(s) = left_s.filter(|s| s.is_finite()) else {
        return "?".into();
    };
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let s = s.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, s % 3600 / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two workers, five cases of 2 s each: cases 0 and 1 run over 0–2 s, 2 and 3 over 2–4 s,
    /// case 4 over 4–6 s; the estimate is the true time left at every step.
    #[test]
    fn eta_of_equal_cases_on_two_workers_is_exact() {
        let mut e = Eta::new(5);
        e.start(0, 0.0);
        e.start(1, 0.0);
        assert_eq!(e.left_s(1.0), None, "nothing finished yet");
        e.finish(0, 2.0);
        e.finish(1, 2.0);
        e.start(2, 2.0);
        e.start(3, 2.0);
        // running 2 s more on both workers, then case 4 for 2 s: 4 s
        assert_eq!(e.left_s(2.0), Some(4.0));
        assert_eq!(e.left_s(3.0), Some(3.0));
        e.finish(2, 4.0);
        e.finish(3, 4.0);
        e.start(4, 4.0);
        assert_eq!(e.left_s(4.0), Some(2.0));
        assert_eq!(e.left_s(5.5), Some(0.5));
        e.finish(4, 6.0);
        assert_eq!(e.left_s(6.0), Some(0.0));
    }

    /// One worker, four cases lasting 1, 3, 3 and 3 s (finished at 1, 4, 7 and 10 s). A rate
    /// taken from the first case alone says 3 s at t = 1 with 9 s left; the mean of the finished
    /// cases gets there: at t = 4 the mean is 2 s, so 2 s for case 2 and 2 s for case 3 make
    /// 4 s (6 s left); at t = 7 the mean is 7/3 s for case 3 alone (3 s left).
    #[test]
    fn eta_follows_the_mean_of_finished_cases() {
        let mut e = Eta::new(4);
        e.start(0, 0.0);
        e.finish(0, 1.0);
        e.start(1, 1.0);
        assert_eq!(e.left_s(1.0), Some(3.0));
        e.finish(1, 4.0);
        e.start(2, 4.0);
        assert_eq!(e.left_s(4.0), Some(4.0));
        // 1 s into case 2: 1 s of it and 2 s of case 3
        assert_eq!(e.left_s(5.0), Some(3.0));
        // case 2 overruns the mean: it counts as about to finish, case 3 still 2 s
        assert_eq!(e.left_s(6.5), Some(2.0));
        e.finish(2, 7.0);
        e.start(3, 7.0);
        let left = e.left_s(7.0).unwrap();
        assert!((left - 7.0 / 3.0).abs() < 1e-12, "{left}");
    }

    /// Three workers, eight cases of 4 s. At t = 4 cases 0–2 have finished and 3 and 4 have
    /// started; the third worker has not picked up case 5 yet. Three queued cases go to the
    /// workers free after 0, 4 and 4 s: case 5 runs over 0–4 s from now, cases 6 and 7 over
    /// 4–8 s, so 8 s are left (cases 3, 4, 5 end at t = 8, cases 6 and 7 at t = 12).
    #[test]
    fn eta_assigns_the_queue_round_the_workers() {
        let mut e = Eta::new(8);
        for id in 0..3 {
            e.start(id, 0.0);
        }
        for id in 0..3 {
            e.finish(id, 4.0);
        }
        // two restarted at 4 s, the third worker idle (not yet picked up): free after 4, 4, 0
        e.start(3, 4.0);
        e.start(4, 4.0);
        // three queued: on the idle worker at 0, then at 4 and 4 (sorted 0, 4, 4): the last
        // starts at 4 and ends at 8
        assert_eq!(e.left_s(4.0), Some(8.0));
        e.start(5, 4.0);
        // two queued, free after 4, 4, 4: the second starts at 4, ends at 8
        assert_eq!(e.left_s(4.0), Some(8.0));
        assert_eq!(format_left(e.left_s(4.0)), "8s");
        assert_eq!(format_left(None), "?");
        assert_eq!(format_left(Some(187.4)), "3m07s");
        assert_eq!(format_left(Some(7500.0)), "2h05m");
    }

    #[test]
    fn quiet_or_disabled_progress_draws_nothing() {
        let p = Progress::new(Global { quiet: true }, Some(3), "x");
        assert!(!p.is_enabled());
        p.inc(3);
        p.finish();
        let p = Progress::with_enabled(true, Some(2), "x");
        assert!(p.is_enabled());
        p.inc(1);
        assert!(!p.shown.get(), "a bar must not appear before one second");
        p.finish();
    }
}
