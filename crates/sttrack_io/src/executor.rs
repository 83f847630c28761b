//! The parallel sweep executor: runs the cases of a [`sttrack::sweep::Grid`] on a rayon thread
//! pool, records a failing or panicking case in its [`Outcome`] and goes on.
//!
//! The grid language, the cases and their seeds are in [`sttrack::sweep`] (pure computation);
//! this module owns the threads.

use rayon::prelude::*;
use sttrack::sweep::{Case, Outcome};
use thiserror::Error;

/// A failure to set up the executor (not a failing case, which is recorded in its outcome).
#[derive(Debug, Error)]
#[error("cannot start {threads} worker threads: {message}")]
pub struct ExecutorError {
    /// Requested threads.
    pub threads: usize,
    /// The cause.
    pub message: String,
}

/// Runs `run` on every case in parallel on `threads` worker threads (0: one per core) and
/// returns the outcomes sorted by case index. A case that returns an error or panics is
/// recorded with its message and the sweep goes on. `progress` is called once per finished
/// case, from the worker thread, as soon as it finishes (use it to append results so that a
/// kill loses at most the cases in flight). Because every case is seeded from its own
/// parameters, the outcomes do not depend on `threads`.
///
/// ```
/// use sttrack::sweep::Grid;
/// use sttrack_io::executor::run_cases;
/// let grid = Grid::parse("x=1..4", |_, _| Ok(())).unwrap();
/// let out = run_cases(&grid.cases(), 2, |c| {
///     let x = c.get("x").and_then(|v| v.as_f64()).unwrap_or(0.0);
///     if x == 3.0 { Err("three".to_string()) } else { Ok(x * x) }
/// }, |_| {}).unwrap();
/// assert_eq!(out[1].result, Ok(4.0));
/// assert_eq!(out[2].result, Err("three".to_string()));
/// ```
pub fn run_cases<M, F, P>(
    cases: &[Case],
    threads: usize,
    run: F,
    progress: P,
) -> Result<Vec<Outcome<M>>, ExecutorError>
where
    M: Send,
    F: Fn(&Case) -> Result<M, String> + Sync,
    P: Fn(&Outcome<M>) + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ExecutorError {
            threads,
            message: e.to_string(),
        })?;
    let mut out: Vec<Outcome<M>> = pool.install(|| {
        cases
            .par_iter()
            .with_max_len(1)
            .map(|case| {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(case)))
                    .unwrap_or_else(|p| {
                        let msg = p
                            .downcast_ref::<&str>()
                            .map(|s| (*s).to_string())
                            .or_else(|| p.downcast_ref::<String>().cloned())
                            .unwrap_or_else(|| "unknown panic".into());
                        Err(format!("panicked: {msg}"))
                    })
                    .map_err(|e| e.replace(['\n', '\r'], " "));
                let o = Outcome {
                    case: case.clone(),
                    result,
                };
                progress(&o);
                o
            })
            .collect()
    });
    out.sort_by_key(|o| o.case.index);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sttrack::sweep::{Grid, Value};

    fn ok(_: &str, _: &Value) -> Result<(), String> {
        Ok(())
    }

    #[test]
    fn independent_of_threads_and_records_failures() {
        let g = Grid::parse("a=1..50; b=0.5,1.5", ok).unwrap();
        let f = |c: &Case| -> Result<u64, String> {
            if c.index == 7 {
                panic!("boom");
            }
            if c.get("a") == Some(&Value::Int(3)) {
                return Err("bad\ncase".into());
            }
            Ok(c.seed() ^ c.index as u64)
        };
        let seen = std::sync::atomic::AtomicUsize::new(0);
        let one = run_cases(&g.cases(), 1, f, |_| {
            seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        let two = run_cases(&g.cases(), 2, f, |_| {}).unwrap();
        assert_eq!(seen.into_inner(), 100);
        assert_eq!(one, two);
        assert_eq!(one[7].result, Err("panicked: boom".into()));
        assert_eq!(one[4].result, Err("bad case".into()));
        assert!(one.windows(2).all(|w| w[0].case.index < w[1].case.index));
    }
}
