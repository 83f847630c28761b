//! Judge a real drive: the comma2k19 u-blox GNSS fixes against the fused pose of the same drive
//! (both bundled), with the paper's lead–lag judgement. The receiver's latency shows as a steady
//! lag of about 83 ms, its antenna lever arm as about 0.39 m to the left.
//!
//! `cargo run -p sttrack_io --example evaluate_drive`

use std::path::{Path, PathBuf};
use sttrack::judgement::JudgementSettings;
use sttrack_io::evaluation::{EvaluateError, FileEvaluation, evaluate_files, summary_table};
use sttrack_io::trajectory_csv::CsvOptions;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/comma2k19")
        .join(name)
}

/// Reads both files (latitude/longitude columns become local ENU about the target's first
/// fix) and judges every GNSS fix inside the pose's time span.
fn judge() -> Result<FileEvaluation, EvaluateError> {
    evaluate_files(
        &fixture("global_pose.csv"),
        &fixture("gnss_ublox.csv"),
        &CsvOptions::default(),
        &JudgementSettings::default(),
    )
}

fn main() -> Result<(), EvaluateError> {
    let ev = judge()?;
    print!("{}", summary_table(&ev.report.summary));
    Ok(())
}

#[test]
fn the_fixes_lag_by_the_receiver_latency() {
    let ev = judge().unwrap();
    let s = &ev.report.summary;
    assert_eq!(s.samples, 579);
    // An independent estimate of the delay (position cross-correlation, in
    // `tests/real_drives.rs`) puts it between −90 and −75 ms; the judgement's mean lead–lag time
    // must lie there too.
    let llt = s.lead_lag_time.unwrap().mean;
    assert!((-0.090..-0.075).contains(&llt), "{llt}");
    // change detector (measured with this code on this file): mean lateral +0.3877 m
    assert!((s.lateral.unwrap().mean - 0.3877).abs() < 1e-4);
}
