//! Readers and writers for sttrack: every file the library's types come from or go to. Every
//! error names the file and the row, line or element; output is written whole or not at all.
//!
//! | module | job |
//! |---|---|
//! | [`road`] | `.JD`, `.ICD`, LandXML, OpenDRIVE, path CSV and CommonRoad lanelets into an [`Alignment`](sttrack::road::Alignment); stakeout tables |
//! | [`trajectory_csv`], [`trajectory_file`], [`mcap_log`], [`commonroad`], [`sumo_fcd`] | trajectories from CSV (aliases, units, lat/lon), ROS 2 MCAP, CommonRoad obstacles, SUMO FCD |
//! | [`evaluation`] | `sttrack evaluate`: read two trajectories, judge them, `errors.csv` and `summary.json` |
//! | [`scenario`], [`settings`], [`quantity`], [`units`] | scenario TOML, the one settings vocabulary (dotted keys, aliases, units) |
//! | [`run_dir`], [`output`], [`results`] | run directories (`actual.csv`, `control.csv`, `run.json`), staged atomic output, sweep results (CSV, Parquet) |
//! | [`executor`] | the parallel, resumable, shardable sweep executor |
//! | [`merging`] | merge scenarios, envelope files, plans and their outputs |
//!
//! The main use, judging a recorded drive (what `sttrack evaluate` does):
//!
//! ```
//! use sttrack::judgement::JudgementSettings;
//! use sttrack_io::evaluation::evaluate_files;
//! use sttrack_io::trajectory_csv::CsvOptions;
//! # let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/comma2k19");
//! // the comma2k19 u-blox GNSS fixes against the fused pose of the same drive
//! let ev = evaluate_files(&dir.join("global_pose.csv"), &dir.join("gnss_ublox.csv"),
//!                         &CsvOptions::default(), &JudgementSettings::default()).unwrap();
//! let lag_s = ev.report.summary.lead_lag_time.unwrap().mean;
//! assert!((-0.09..-0.075).contains(&lag_s)); // the receiver's ≈ 83 ms latency, as a lag
//! ```
#![warn(missing_docs, clippy::unwrap_used, clippy::expect_used)]

pub mod columns;
pub mod commonroad;
pub mod evaluation;
pub mod executor;
pub mod mcap_log;
pub mod merging;
pub mod output;
pub mod quantity;
pub mod replan_schedule;
pub mod results;
pub mod road;
pub mod run_dir;
pub mod scenario;
pub mod settings;
pub mod simulation;
pub mod sumo_fcd;
pub mod sweep;
pub mod trajectory_csv;
pub mod trajectory_file;
pub mod units;

/// An error and its causes on one line, joined by `: `, skipping a cause whose text the
/// message before it already contains (library errors often display their source too): the
/// one-line message `sttrack` prints after `error: ` and the Python package raises.
///
/// ```
/// let e = sttrack_io::scenario::ScenarioSource::open("no-such-scenario").unwrap_err();
/// assert!(!sttrack_io::one_line(&e).contains('\n'));
/// ```
pub fn one_line(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = String::new();
    let mut cause = Some(e);
    while let Some(c) = cause {
        let msg = c.to_string().replace('\n', " ");
        if !out.contains(msg.as_str()) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&msg);
        }
        cause = c.source();
    }
    out
}
