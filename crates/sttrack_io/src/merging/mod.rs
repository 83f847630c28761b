//! Files of the merge commands: envelope files, merge scenarios, plan directories, `pairs.csv`
//! and the merge `summary.json`.
//!
//! A **plan directory** holds `merge.json` (format `sttrack-merge-plan/1`: the merge geometry,
//! the ramp vehicle's id and every vehicle's role, dimensions and files), one merge-frame track
//! per vehicle (`<id>.track.csv`, columns `t,s,n,v`: time s, station of the front along the
//! merge lane m, lateral offset m, speed m/s) and, when written by `sttrack merge plan`, the
//! ENU target trajectory (`<id>.csv`, the trajectory CSV format), and the plan's own check
//! (`summary.json`, format `sttrack-merge-summary/1`, whose `spacing` is the rule and
//! parameters the plan was made with: `sttrack merge check` and `merge simulate` judge the plan
//! by it unless told otherwise, [`read_plan_spacing`]).
//!
//! An **envelope file** (TOML) gives each vehicle's tracking-error envelope, by hand or from a
//! judged run's `summary.json` (paths relative to the envelope file):
//!
//! ```toml
//! [default]
//! max_lead_m = 0.6
//! max_lag_m = 1.2
//! max_lateral_m = 0.15
//!
//! [vehicles.r]
//! summary = "runs/ramp/summary.json"
//!
//! [vehicles.m1]            # p99.9 over the seeds of a sweep, `paper` cases only
//! sweep = "sweeps/highway"
//! quantile = 0.999
//! where = { controller = "paper" }
//! ```

mod envelopes;
mod limits;
mod outputs;
mod plans;
mod reference;
mod scenario;
#[cfg(test)]
mod tests;

pub use envelopes::{
    EnvelopeEntry, Envelopes, envelope_from_sweep, parse_envelopes, read_envelopes,
};
pub use limits::ScenarioLimits;
pub use outputs::{
    MergeSimulationSummary, MergeSummary, PAIRS_HEADER, RUNS_HEADER, SIMULATION_FORMAT,
    SLOT_FORMAT, SlotReport, envelopes_to_toml, pairs_to_csv, runs_to_csv, to_json, violations,
};
pub use plans::{
    PlanManifest, PlanSet, PlanTarget, PlanVehicle, Role, TRACK_HEADER, manifest_to_json,
    parse_track_csv, read_plan_spacing, read_plan_targets, read_plans, track_to_csv,
};
pub use reference::{
    PrioritySchema, SpacingSchema, check_scenario_table, merge_scenario_keys,
    merge_scenario_markdown,
};
pub use scenario::{
    Dimensions, EnvelopeEntries, InlineAlignment, LoadedScenario, MergeInputs, MergeScenario,
    ScenarioMainline, ScenarioPlanning, ScenarioRamp, ScenarioRoad, StartPose, XodrRoads,
    ramp_merge_station, read_scenario,
};

use std::path::{Path, PathBuf};
use sttrack::merging::MergeError;
use sttrack::road::AlignmentError;
use thiserror::Error;

/// Format marker of `merge.json`.
pub const PLAN_FORMAT: &str = "sttrack-merge-plan/1";
/// Format marker of the merge `summary.json`.
pub const SUMMARY_FORMAT: &str = "sttrack-merge-summary/1";

/// Why a merge file could not be read or used. Every variant names the file.
#[derive(Debug, Error)]
pub enum MergeFileError {
    /// I/O failure.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// Bad TOML or JSON, or a value of the wrong type.
    #[error("{path}: {message}")]
    Syntax {
        /// File.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A CSV line is wrong.
    #[error("{path}: line {line}: {message}")]
    Line {
        /// File.
        path: PathBuf,
        /// Line (1 = header).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A value is semantically wrong (for example a negative envelope).
    #[error("{path}: {source}")]
    Merge {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: MergeError,
    },
    /// A road alignment of a scenario is invalid.
    #[error("{path}: road `{which}`: {source}")]
    Road {
        /// File.
        path: PathBuf,
        /// `mainline` or `ramp`.
        which: &'static str,
        /// Cause.
        #[source]
        source: AlignmentError,
    },
    /// A referenced `summary.json` could not be read.
    #[error("{path}: vehicle `{vehicle}`: {source}")]
    Summary {
        /// Envelope file.
        path: PathBuf,
        /// Vehicle id.
        vehicle: String,
        /// Cause.
        #[source]
        source: crate::evaluation::EvaluationFileError,
    },
    /// A target trajectory of a plan directory could not be read.
    #[error(transparent)]
    Trajectory(#[from] crate::trajectory_csv::CsvError),
    /// No reference path could be fitted to a vehicle's target trajectory.
    #[error("{path}: vehicle `{vehicle}`: fitting its target path")]
    TargetPath {
        /// The trajectory file.
        path: PathBuf,
        /// Vehicle id.
        vehicle: String,
        /// Cause.
        #[source]
        source: crate::road::RoadError,
    },
}

fn read_text(path: &Path) -> Result<String, MergeFileError> {
    std::fs::read_to_string(path).map_err(|source| MergeFileError::Io {
        path: path.into(),
        source,
    })
}

fn syntax(path: &Path, message: impl std::fmt::Display) -> MergeFileError {
    MergeFileError::Syntax {
        path: path.into(),
        message: message.to_string().trim_end().replace('\n', " "),
    }
}
