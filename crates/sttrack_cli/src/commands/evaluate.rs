//! `sttrack evaluate`: judge an actual trajectory against its target.

use crate::{Global, units};
use anyhow::{Context, Result};
use clap::ValueEnum;
use std::path::PathBuf;
use sttrack_io::evaluation::{self, FileEvaluation, InputOptions};
use sttrack_io::output::StagedDir;
use sttrack_io::trajectory_csv::{
    AngleUnit, CsvOptions, GeoOrigin, HeadingFrom, LengthUnit, PositionSource, SpeedUnit,
};
use sttrack_plot::{RunData, RunMeta};

/// Heading unit on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum HeadingUnitArg {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

impl HeadingUnitArg {
    /// The reader's unit.
    pub fn unit(self) -> AngleUnit {
        match self {
            Self::Rad => AngleUnit::Rad,
            Self::Deg => AngleUnit::Deg,
        }
    }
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
    /// Target trajectory: CSV, a ROS 2 MCAP log (`.mcap`, nav_msgs/Odometry or
    /// sensor_msgs/NavSatFix), or a CommonRoad scenario `.xml` (with --target-obstacle).
    #[arg(long)]
    pub target: PathBuf,
    /// Actual trajectory (the recorded or simulated drive): CSV, ROS 2 MCAP or CommonRoad.
    #[arg(long)]
    pub actual: PathBuf,
    /// Obstacle id of a CommonRoad target (`sttrack alignment info FILE.xml` lists them).
    #[arg(long)]
    pub target_obstacle: Option<String>,
    /// Obstacle id of a CommonRoad actual trajectory.
    #[arg(long)]
    pub actual_obstacle: Option<String>,
    /// Vehicle id of a SUMO FCD target (`--fcd-output` of any SUMO run, positions of the front
    /// bumper).
    #[arg(long)]
    pub target_vehicle: Option<String>,
    /// Vehicle id of a SUMO FCD actual trajectory.
    #[arg(long)]
    pub actual_vehicle: Option<String>,
    /// SUMO's network offset `X,Y` (m, the `netOffset` of the `.net.xml`), subtracted from FCD
    /// positions to put them in the road's frame; default 0,0 (SUMO's frame, enough when both
    /// files are FCD).
    #[arg(long, value_parser = parse_offset, default_value = "0,0")]
    pub fcd_offset: [f64; 2],
    /// Output directory for errors.csv and summary.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Unit of the heading columns of both files (default: degrees for `*_deg`, `bearing`,
    /// `course` headers or values beyond ±2π, radians otherwise; the unit taken is printed and
    /// in summary.json); `--target-heading-unit` / `--actual-heading-unit` set one file.
    #[arg(long, value_enum)]
    pub heading_unit: Option<HeadingUnitArg>,
    /// Heading unit of the target file only (overrides --heading-unit).
    #[arg(long, value_enum)]
    pub target_heading_unit: Option<HeadingUnitArg>,
    /// Heading unit of the actual file only (overrides --heading-unit).
    #[arg(long, value_enum)]
    pub actual_heading_unit: Option<HeadingUnitArg>,
    /// Convention of the heading columns of both files (default: counter-clockwise from east,
    /// or clockwise from north for `bearing`, `course`, `*from_north` headers).
    #[arg(long, value_enum)]
    pub heading_from: Option<HeadingFromArg>,
    /// Heading convention of the target file only.
    #[arg(long, value_enum)]
    pub target_heading_from: Option<HeadingFromArg>,
    /// Heading convention of the actual file only.
    #[arg(long, value_enum)]
    pub actual_heading_from: Option<HeadingFromArg>,
    /// Unit of the speed columns of both files (default m/s).
    #[arg(long, value_enum)]
    pub speed_unit: Option<SpeedUnitArg>,
    /// Speed unit of the target file only.
    #[arg(long, value_enum)]
    pub target_speed_unit: Option<SpeedUnitArg>,
    /// Speed unit of the actual file only.
    #[arg(long, value_enum)]
    pub actual_speed_unit: Option<SpeedUnitArg>,
    /// Unit of the x/y and station columns of both files: m, ft, us-ft (1200/3937 m).
    #[arg(long, value_parser = crate::units::length_unit)]
    pub length_unit: Option<LengthUnit>,
    /// Length unit of the target file only.
    #[arg(long, value_parser = crate::units::length_unit)]
    pub target_length_unit: Option<LengthUnit>,
    /// Length unit of the actual file only.
    #[arg(long, value_parser = crate::units::length_unit)]
    pub actual_length_unit: Option<LengthUnit>,
    /// Which columns give positions.
    #[arg(long, value_enum, default_value = "auto")]
    pub positions: PositionsArg,
    /// ENU origin `LAT,LON[,H]` (degrees, metres) for latitude/longitude files; default: the target's first row.
    #[arg(long, value_parser = parse_origin)]
    pub origin: Option<GeoOrigin>,
    /// Lead/lag class threshold (paper: 0.5 m); unit suffixes accepted.
    #[arg(long, default_value = "0.5", value_parser = crate::units::length)]
    pub threshold: f64,
    /// Skip the figures (run.png/svg, spatiotemporal.png/svg) and report.html.
    #[arg(long)]
    pub no_plots: bool,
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

/// Per-file units and conventions (the file's own option, else the shared one).
struct FileUnits {
    heading_unit: Option<HeadingUnitArg>,
    heading_from: Option<HeadingFromArg>,
    speed_unit: Option<SpeedUnitArg>,
    length_unit: Option<LengthUnit>,
}

impl Args {
    fn csv_options(&self, u: &FileUnits) -> CsvOptions {
        CsvOptions {
            heading_unit: u.heading_unit.map(HeadingUnitArg::unit),
            heading_from: u.heading_from.map(|h| match h {
                HeadingFromArg::EastCcw => HeadingFrom::EastCcw,
                HeadingFromArg::NorthCw => HeadingFrom::NorthCw,
            }),
            speed_unit: Some(match u.speed_unit {
                Some(SpeedUnitArg::Kmh) => SpeedUnit::Kmh,
                Some(SpeedUnitArg::Mps) | None => SpeedUnit::Mps,
            }),
            length_unit: u.length_unit.unwrap_or_default(),
            positions: match self.positions {
                PositionsArg::Auto => PositionSource::Auto,
                PositionsArg::Enu => PositionSource::Enu,
                PositionsArg::Latlon => PositionSource::Geodetic,
            },
            origin: self.origin,
            time_from_speed_min_mps: self.time_from_speed,
        }
    }

    fn target_units(&self) -> FileUnits {
        FileUnits {
            heading_unit: self.target_heading_unit.or(self.heading_unit),
            heading_from: self.target_heading_from.or(self.heading_from),
            speed_unit: self.target_speed_unit.or(self.speed_unit),
            length_unit: self.target_length_unit.or(self.length_unit),
        }
    }

    fn actual_units(&self) -> FileUnits {
        FileUnits {
            heading_unit: self.actual_heading_unit.or(self.heading_unit),
            heading_from: self.actual_heading_from.or(self.heading_from),
            speed_unit: self.actual_speed_unit.or(self.speed_unit),
            length_unit: self.actual_length_unit.or(self.length_unit),
        }
    }
}

/// `X,Y` in metres (each with an optional length unit, `12.5m`).
fn parse_offset(s: &str) -> std::result::Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y] = parts.as_slice() else {
        return Err(format!("expected X,Y in metres, got {s:?}"));
    };
    Ok([units::length(x.trim())?, units::length(y.trim())?])
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    let settings = evaluation::judgement_settings(args.threshold)?;
    let opts = InputOptions {
        csv: args.csv_options(&args.target_units()),
        actual_csv: Some(args.csv_options(&args.actual_units())),
        target_topic: args.target_topic.clone(),
        actual_topic: args.actual_topic.clone(),
        target_obstacle: args.target_obstacle.clone(),
        actual_obstacle: args.actual_obstacle.clone(),
        target_vehicle: args.target_vehicle.clone(),
        actual_vehicle: args.actual_vehicle.clone(),
        fcd_offset_m: args.fcd_offset,
    };
    let FileEvaluation {
        target,
        actual,
        evaluation: ev,
        report,
    } = evaluation::evaluate_inputs(&args.target, &args.actual, &opts, &settings)?;
    let stage =
        StagedDir::new(&args.out).with_context(|| format!("preparing {}", args.out.display()))?;
    stage.write("errors.csv", evaluation::errors_to_csv(&ev.deviations))?;
    stage.write("summary.json", evaluation::report_to_json(&report))?;
    let (n_actual, n_eval) = (actual.len(), ev.deviations.len());
    let (skipped_before, skipped_after) = (ev.skipped_before, ev.skipped_after);
    if !args.no_plots {
        let mut meta = RunMeta::named(&report.title(), "", "");
        meta.threshold_m = settings.threshold_m;
        meta.settings = vec![
            ("target".into(), report.target_description()),
            ("actual".into(), report.actual_description()),
            ("epoch_s".into(), report.epoch_s.clone()),
        ];
        let data = RunData::new(meta, target, actual, ev.deviations, report.summary.clone());
        crate::commands::write_figures(&stage, &data)?;
    }
    stage.commit()?;
    if !global.quiet {
        for (what, h) in [
            ("target", &report.target_heading),
            ("actual", &report.actual_heading),
        ] {
            if let Some(h) = h {
                crate::commands::print_heading_note(what, h);
            }
        }
        println!(
            "evaluated {n_eval} of {n_actual} actual samples ({} skipped outside the target's span: {skipped_before} before, {skipped_after} after)",
            skipped_before + skipped_after,
        );
        print!("{}", evaluation::summary_table(&report.summary));
        let figures = if args.no_plots {
            ""
        } else {
            ", figures and report.html"
        };
        println!(
            "wrote {}/errors.csv, summary.json{figures}",
            args.out.display()
        );
    }
    Ok(())
}
