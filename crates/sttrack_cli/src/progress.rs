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

#[cfg(test)]
mod tests {
    use super::*;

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
