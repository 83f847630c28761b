//! `sttrack evaluate`: judge an actual trajectory against its target.

use crate::Global;
use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use std::path::PathBuf;
use sttrack::judgement::JudgementSettings;
use sttrack_io::evaluation::{self, FileEvaluation, InputOptions};
use sttrack_io::output::StagedDir;
use sttrack_io::trajectory_csv::{
    AngleUnit, CsvOptions, GeoOrigin, HeadingFrom, PositionSource, SpeedUnit,
};

/// Heading unit on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum HeadingUnitArg {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

/// Heading convention on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum HeadingFromArg {
    /// Counter-clockwise from east (ENU).
    EastCcw,
    /// Clockwise from north (compass / survey).
    NorthCw,
}

/// Speed unit on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SpeedUnitArg {
    /// Metres per second.
    #[value(name = "m/s")]
    Mps,
    /// Kilometres per hour.
    #[value(name = "km/h")]
    Kmh,
}

/// Position columns on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum PositionsArg {
    /// Latitude/longitude for both files when both have them, else each file's x/y (or lat/lon).
    Auto,
    /// The x/y (east/north) columns.
    Enu,
    /// The latitude/longitude columns (WGS-84), converted to ENU about one origin.
    Latlon,
}

/// Arguments of `sttrack evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Target trajectory: CSV, or a ROS 2 MCAP log (`.mcap`, nav_msgs/Odometry or sensor_msgs/NavSatFix).
    #[arg(long)]
    pub target: PathBuf,
    /// Actual trajectory (the recorded or simulated drive): CSV or ROS 2 MCAP.
    #[arg(long)]
    pub actual: PathBuf,
    /// Output directory for errors.csv and summary.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Unit of the heading columns (default: radians, or degrees for `*_deg`, `bearing`, `course` headers).
    #[arg(long, value_enum)]
    pub heading_unit: Option<HeadingUnitArg>,
    /// Convention of the heading columns (default: counter-clockwise from east, or clockwise from
    /// north for `bearing`, `course`, `*from_north` headers).
    #[arg(long, value_enum)]
    pub heading_from: Option<HeadingFromArg>,
    /// Unit of the speed columns.
    #[arg(long, value_enum, default_value = "m/s")]
    pub speed_unit: SpeedUnitArg,
    /// Which columns give positions.
    #[arg(long, value_enum, default_value = "auto")]
    pub positions: PositionsArg,
    /// ENU origin `LAT,LON[,H]` (degrees, metres) for latitude/longitude files; default: the target's first row.
    #[arg(long, value_parser = parse_origin)]
    pub origin: Option<GeoOrigin>,
    /// Lead/lag class threshold (paper: 0.5 m); unit suffixes accepted.
    #[arg(long, default_value = "0.5", value_parser = crate::units::length)]
    pub threshold: f64,
    /// Topic to read from an MCAP target (default: the first nav_msgs/Odometry topic, else the first NavSatFix).
    #[arg(long)]
    pub target_topic: Option<String>,
    /// Topic to read from an MCAP actual log.
    #[arg(long)]
    pub actual_topic: Option<String>,
    /// Reconstruct time from distance and speed for files without a time column (waypoint
    /// recordings); speeds are floored at this value (m/s).
    #[arg(long, value_parser = crate::units::speed)]
    pub time_from_speed: Option<f64>,
}

fn parse_origin(text: &str) -> Result<GeoOrigin, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let num = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| format!("`{s}` is not a number in `{text}` (expected LAT,LON[,H])"))
    };
    match parts.as_slice() {
        [la, lo] => Ok(GeoOrigin {
            lat_deg: num(la)?,
            lon_deg: num(lo)?,
            alt_m: 0.0,
        }),
        [la, lo, h] => Ok(GeoOrigin {
            lat_deg: num(la)?,
            lon_deg: num(lo)?,
            alt_m: num(h)?,
        }),
        _ => Err(format!("`{text}`: expected LAT,LON or LAT,LON,H")),
    }
}

impl Args {
    fn csv_options(&self) -> CsvOptions {
        CsvOptions {
            heading_unit: self.heading_unit.map(|u| match u {
                HeadingUnitArg::Rad => AngleUnit::Rad,
                HeadingUnitArg::Deg => AngleUnit::Deg,
            }),
            heading_from: self.heading_from.map(|h| match h {
                HeadingFromArg::EastCcw => HeadingFrom::EastCcw,
                HeadingFromArg::NorthCw => HeadingFrom::NorthCw,
            }),
            speed_unit: Some(match self.speed_unit {
                SpeedUnitArg::Mps => SpeedUnit::Mps,
                SpeedUnitArg::Kmh => SpeedUnit::Kmh,
            }),
            positions: match self.positions {
                PositionsArg::Auto => PositionSource::Auto,
                PositionsArg::Enu => PositionSource::Enu,
                PositionsArg::Latlon => PositionSource::Geodetic,
            },
            origin: self.origin,
            time_from_speed_min_mps: self.time_from_speed,
        }
    }
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    if !(args.threshold.is_finite() && args.threshold >= 0.0) {
        bail!(
            "--threshold must be a non-negative length, got {}",
            args.threshold
        );
    }
    let opts = InputOptions {
        csv: args.csv_options(),
        target_topic: args.target_topic.clone(),
        actual_topic: args.actual_topic.clone(),
    };
    let settings = JudgementSettings {
        threshold_m: args.threshold,
        ..JudgementSettings::default()
    };
    let FileEvaluation {
        actual,
        evaluation: ev,
        report,
        ..
    } = evaluation::evaluate_inputs(&args.target, &args.actual, &opts, &settings)?;
    let stage =
        StagedDir::new(&args.out).with_context(|| format!("preparing {}", args.out.display()))?;
    stage.write("errors.csv", evaluation::errors_to_csv(&ev.deviations))?;
    stage.write("summary.json", evaluation::report_to_json(&report))?;
    stage.commit()?;
    if !global.quiet {
        let skipped = ev.skipped_before + ev.skipped_after;
        println!(
            "evaluated {} of {} actual samples ({} skipped outside the target's span: {} before, {} after)",
            ev.deviations.len(),
            actual.len(),
            skipped,
            ev.skipped_before,
            ev.skipped_after
        );
        print!("{}", evaluation::summary_table(&report.summary));
        println!("wrote {}/errors.csv and summary.json", args.out.display());
    }
    Ok(())
}
