//! `sttrack demo`: the main job on built-in data.
//!
//! Judges a real drive bundled with the binary — 60 s of the comma2k19 example segment — : the
//! u-blox GNSS fixes (10 Hz) as the *actual* trajectory against the fused 20 Hz pose of the same
//! drive as the *target*, and writes `errors.csv` and `summary.json` under `./sttrack-demo/`.

use crate::Global;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use sttrack::judgement::{self, JudgementSettings};
use sttrack::metrics::Summary;
use sttrack_io::evaluation::{self, EvaluationReport, SUMMARY_FORMAT};
use sttrack_io::output::StagedDir;
use sttrack_io::trajectory_csv::{self, CsvOptions, PositionSource};

const POSE: &[u8] = include_bytes!("../../../sttrack_io/tests/fixtures/comma2k19/global_pose.csv");
const GNSS: &[u8] = include_bytes!("../../../sttrack_io/tests/fixtures/comma2k19/gnss_ublox.csv");

/// Arguments of `sttrack demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "sttrack-demo")]
    pub out: PathBuf,
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    let geo = CsvOptions {
        positions: PositionSource::Geodetic,
        ..CsvOptions::default()
    };
    let (target, info) =
        trajectory_csv::parse_trajectory(POSE, Path::new("comma2k19/global_pose.csv"), &geo)
            .context("built-in target")?;
    let opts = CsvOptions {
        origin: info.origin,
        ..geo
    };
    let (actual, _) =
        trajectory_csv::parse_trajectory(GNSS, Path::new("comma2k19/gnss_ublox.csv"), &opts)
            .context("built-in actual")?;
    let settings = JudgementSettings::default();
    let ev = judgement::evaluate(&target, &actual, &settings);
    let report = EvaluationReport {
        format: SUMMARY_FORMAT.to_string(),
        target: "built-in comma2k19 segment 40: fused global pose (20 Hz)".into(),
        actual: "built-in comma2k19 segment 40: u-blox GNSS fixes (10 Hz)".into(),
        epoch_s: target.epoch().to_string(),
        skipped_before: ev.skipped_before,
        skipped_after: ev.skipped_after,
        settings,
        summary: Summary::from_deviations(&ev.deviations),
    };
    let stage = StagedDir::new(&args.out)?;
    stage.write("errors.csv", evaluation::errors_to_csv(&ev.deviations))?;
    stage.write("summary.json", evaluation::report_to_json(&report))?;
    stage.commit()?;
    if !global.quiet {
        println!(
            "sttrack demo: real GNSS fixes judged against the fused pose of the same drive (comma2k19)"
        );
        print!("{}", evaluation::summary_table(&report.summary));
        println!("wrote {}/errors.csv and summary.json", args.out.display());
    }
    Ok(())
}
