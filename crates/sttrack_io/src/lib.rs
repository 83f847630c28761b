//! Readers and writers for sttrack: trajectory CSV, OpenDRIVE, PI tables, LandXML, scenario TOML,
//! Parquet and MCAP. Every error names the file and the row, line or element.
#![warn(missing_docs, clippy::unwrap_used, clippy::expect_used)]

pub mod evaluation;
pub mod mcap_log;
pub mod merging;
pub mod output;
pub mod results;
pub mod road;
pub mod scenario;
pub mod sumo_fcd;
pub mod trajectory_csv;
