//! Re-plan schedules: the targets a central unit sends while the vehicle drives.
//!
//! A schedule is a CSV file with one row per re-plan, in arrival order:
//!
//! ```text
//! arrives_s,epoch_s,target
//! 1.1,1.0,plan-001.csv
//! 2.1,2.0,plan-002.csv
//! ```
//!
//! - `arrives_s`: when the plan reaches the vehicle, s on the run's time base (the first
//!   target's epoch); it is in force from then until the next row's.
//! - `epoch_s`: the run time of the plan file's own `t = 0`, s (a plan made at 1 s whose times
//!   restart at 0 has `epoch_s = 1`; a file that already uses the run's times has 0).
//! - `target`: a trajectory CSV (the `evaluate` format), relative to the schedule's folder.
//!
//! Errors name the schedule file and row, or the target file.
//!
//! ```
//! let dir = tempfile::tempdir().unwrap();
//! std::fs::write(dir.path().join("p1.csv"), "t,x,y\n0,10,0\n1,30,0\n2,50,0\n").unwrap();
//! std::fs::write(dir.path().join("replan.csv"), "arrives_s,epoch_s,target\n1.1,1.0,p1.csv\n2.1,2.0,p1.csv\n").unwrap();
//! let r = sttrack_io::replan_schedule::read_schedule(&dir.path().join("replan.csv"), sttrack::Timestamp(0)).unwrap();
//! assert_eq!(r.len(), 2);
//! assert_eq!(r[0].arrives_s, 1.1);
//! // the file's t = 0 is run time 1 s
//! assert_eq!(r[0].target.epoch(), sttrack::Timestamp(1_000_000_000));
//! // the second row names the same file (read once) at epoch 2 s
//! assert_eq!(r[1].target.epoch(), sttrack::Timestamp(2_000_000_000));
//! assert_eq!(r[1].target.samples(), r[0].target.samples());
//! ```

use crate::trajectory_csv::{CsvError, CsvInfo, CsvOptions, parse_trajectory, read_trajectory};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use sttrack::closed_loop::Replan;
use sttrack::{Timestamp, Trajectory};
use thiserror::Error;

/// Why a re-plan schedule could not be read.
#[derive(Debug, Error)]
pub enum ScheduleError {
    /// The schedule file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// A row that is not `arrives_s,epoch_s,target` with two finite numbers.
    #[error("{path}: line {line}: {message} (expected columns arrives_s,epoch_s,target)")]
    Row {
        /// File.
        path: PathBuf,
        /// Line (1-based, the header is line 1).
        line: u64,
        /// What was wrong.
        message: String,
    },
    /// A schedule without rows.
    #[error(
        "{path}: no re-plans (expected a header arrives_s,epoch_s,target and one row per re-plan)"
    )]
    Empty {
        /// File.
        path: PathBuf,
    },
    /// A target file named by the schedule.
    #[error("{schedule}: line {line}: {source}")]
    Target {
        /// The schedule file.
        schedule: PathBuf,
        /// Its line.
        line: u64,
        /// The target file's error.
        #[source]
        source: CsvError,
    },
}

#[derive(Deserialize)]
struct Row {
    arrives_s: f64,
    epoch_s: f64,
    target: String,
}

/// Reads the schedule at `path`; every target's epoch is placed on the time base whose
/// epoch is `base` (the first target's). A target file that several rows name is read once.
pub fn read_schedule(path: &Path, base: Timestamp) -> Result<Vec<Replan>, ScheduleError> {
    let bytes = std::fs::read(path).map_err(|source| ScheduleError::Io {
        path: path.into(),
        source,
    })?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let mut read: HashMap<PathBuf, Trajectory> = HashMap::new();
    parse_schedule(&bytes, path, base, |line, file| {
        let file = dir.join(file);
        if let Some(t) = read.get(&file) {
            return Ok(t.clone());
        }
        let t = target_of(path, line, read_trajectory(&file, &CsvOptions::default()))?;
        read.insert(file, t.clone());
        Ok(t)
    })
}

/// A target CSV's trajectory, or its error attributed to `line` of the schedule `path`.
fn target_of(
    path: &Path,
    line: u64,
    read: Result<(Trajectory, CsvInfo), CsvError>,
) -> Result<Trajectory, ScheduleError> {
    read.map(|(t, _)| t)
        .map_err(|source| ScheduleError::Target {
            schedule: path.into(),
            line,
            source,
        })
}

/// Parses schedule text; `path` names it in messages and `target(line, file)` reads the
/// trajectory a row names (a fuzz target passes in-memory files). Arrival order and times are
/// checked when the schedule is built ([`sttrack::closed_loop::TargetSchedule::new`]).
pub fn parse_schedule(
    bytes: &[u8],
    path: &Path,
    base: Timestamp,
    mut target: impl FnMut(u64, &str) -> Result<Trajectory, ScheduleError>,
) -> Result<Vec<Replan>, ScheduleError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let bad = |line: u64, message: String| ScheduleError::Row {
        path: path.into(),
        line,
        message,
    };
    let headers = rdr.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let mut out = Vec::new();
    for rec in rdr.records() {
        let line_of = |p: Option<&csv::Position>| p.map_or(1, csv::Position::line);
        let rec = rec.map_err(|e| bad(line_of(e.position()), e.to_string()))?;
        let line = line_of(rec.position());
        let row: Row = rec
            .deserialize(Some(&headers))
            .map_err(|e| bad(line, e.to_string()))?;
        if !(row.arrives_s.is_finite() && row.epoch_s.is_finite()) {
            return Err(bad(line, "arrives_s and epoch_s must be finite".into()));
        }
        let plan = target(line, &row.target)?;
        // the file's time τ is run time τ + epoch_s: same samples, origin moved
        let epoch = Timestamp(base.0.saturating_add(plan.epoch().0)).offset_secs(row.epoch_s);
        out.push(Replan {
            arrives_s: row.arrives_s,
            target: plan.with_origin(epoch),
        });
    }
    if out.is_empty() {
        return Err(ScheduleError::Empty { path: path.into() });
    }
    Ok(out)
}

/// [`parse_schedule`] with every row's target parsed from the same CSV text `target` instead
/// of the disk: what the fuzz target drives. The text is parsed once, for the first row (its
/// error names that row and its file), as [`read_schedule`] reads a file once.
pub fn parse_schedule_in_memory(bytes: &[u8], target: &[u8]) -> Result<Vec<Replan>, ScheduleError> {
    let path = Path::new("replan.csv");
    let mut parsed: Option<Trajectory> = None;
    parse_schedule(bytes, path, Timestamp(0), |line, name| {
        if let Some(t) = &parsed {
            return Ok(t.clone());
        }
        let t = target_of(
            path,
            line,
            parse_trajectory(target, Path::new(name), &CsvOptions::default()),
        )?;
        parsed = Some(t.clone());
        Ok(t)
    })
}
