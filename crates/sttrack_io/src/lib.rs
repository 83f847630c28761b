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
