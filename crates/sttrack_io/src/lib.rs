//! Readers and writers for sttrack: trajectory CSV, OpenDRIVE, PI tables, LandXML, scenario TOML,
//! Parquet and MCAP. Every error names the file and the row, line or element.
#![warn(missing_docs, clippy::unwrap_used, clippy::expect_used)]

pub mod columns;
pub mod commonroad;
pub mod evaluation;
pub mod executor;
pub mod mcap_log;
pub mod merging;
pub mod output;
pub mod quantity;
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
