//! `sttrack plan`: a target trajectory from a scenario or from a road and speeds given on the
//! command line.
//!
//! The command-line options are overrides of scenario keys (`--speed` is
//! `profile.desired_speed`, `--seed` is `profile.noise.seed`, ...), applied after the scenario
//! file and before the generic `--set KEY=VALUE` overrides, so
//! `sttrack plan --scenario highway100 --seed 8 --out t.csv` works as expected.

use crate::Global;
use crate::units;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use sttrack::road::ReferencePath;
use sttrack_io::output::write_file_atomic;
use sttrack_io::scenario::{Origin, ScenarioSource, remove_key};
use sttrack_io::trajectory_csv;

/// Arguments of `sttrack plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file or built-in name (see `sttrack scenarios`).
    #[arg(long, conflicts_with = "road")]
    pub scenario: Option<String>,
    /// The road and desired speed, instead of a scenario.
    #[command(flatten)]
    pub road: RoadArgs,
    /// Initial speed (default 0).
    #[arg(long, value_parser = units::speed, allow_hyphen_values = true)]
    pub v0: Option<f64>,
    /// Final speed (default 0).
    #[arg(long, value_parser = units::speed, allow_hyphen_values = true)]
    pub vf: Option<f64>,
    /// Largest acceleration (`1m/s2`).
    #[arg(long, value_parser = units::acceleration)]
    pub accel: Option<f64>,
    /// Largest deceleration magnitude.
    #[arg(long, value_parser = units::acceleration)]
    pub decel: Option<f64>,
    /// Largest jerk, m/s³, or `none`.
    #[arg(long)]
    pub jerk: Option<String>,
    /// Largest lateral acceleration, or `none`.
    #[arg(long)]
    pub lateral: Option<String>,
    /// Station where the final deceleration starts, or `auto`.
    #[arg(long = "decel-start")]
    pub decel_start: Option<String>,
    /// Relative speed-noise amplitude (`0.02`, `2%`); 0 turns the noise off.
    #[arg(long)]
    pub noise: Option<String>,
    /// Seed of the speed noise.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Correlation time of the speed noise (`4s`).
    #[arg(long = "noise-time", value_parser = units::duration)]
    pub noise_time: Option<f64>,
    /// Output time step (`0.01`, `10ms`).
    #[arg(long, value_parser = units::duration, conflicts_with = "spacing")]
    pub dt: Option<f64>,
    /// Output spacing along the road instead of a time step (`1m`).
    #[arg(long, value_parser = units::length)]
    pub spacing: Option<f64>,
    /// A recorded drive (trajectory CSV) as the target; without --road or --scenario its own
    /// fitted path is the road.
    #[arg(long)]
    pub recorded: Option<PathBuf>,
    /// Resample and smooth the recorded drive onto the road (with --dt / --spacing).
    #[arg(long, requires = "recorded")]
    pub resample: bool,
    /// The obstacle whose trajectory is the target when --recorded is a CommonRoad scenario.
    #[arg(long, requires = "recorded")]
    pub obstacle: Option<String>,
    /// A recorded CSV without a time column (waypoints): reconstruct time from distance and
    /// speed, speeds floored at this value (`0.5m/s`); `[target] time_from_speed`.
    #[arg(long = "time-from-speed", value_parser = units::speed, requires = "recorded")]
    pub time_from_speed: Option<f64>,
    /// Unit of the recorded CSV's heading column (default: degrees for `*_deg`, `bearing`,
    /// `course` headers or values beyond ±2π, radians otherwise); `[target] heading_unit`.
    #[arg(long, value_enum, requires = "recorded")]
    pub heading_unit: Option<crate::commands::evaluate::HeadingUnitArg>,
    /// Speed smoothing window along the road when resampling (`5m`); `[target] smoothing`.
    /// (`--smoothing` is the road's path-fit weight, as on every command that takes a road.)
    #[arg(long = "speed-smoothing", value_parser = units::length, requires = "resample")]
    pub speed_smoothing: Option<f64>,
    /// Override any scenario key: `--set profile.noise.seed=8` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output CSV (`t,x,y,v,heading,acceleration,curvature,s`).
    #[arg(long)]
    pub out: PathBuf,
    /// Largest number of points the plan may hold, the station grid and the target's samples
    /// each (10⁷ samples make about 1 GB of CSV). Counted before anything is allocated: a
    /// `sampling.dt`, `sampling.spacing`, `profile.grid_step` or `profile.laps` that would give
    /// more is refused, naming the setting and the count.
    #[arg(long = "max-samples", value_name = "N", default_value_t = sttrack::planning::DEFAULT_MAX_SAMPLES)]
    pub max_samples: u64,
}

/// Outputs larger than this are announced on stderr before they are written, bytes.
pub const LARGE_OUTPUT_BYTES: u64 = 1_000_000_000;

/// A road file and a desired speed given on the command line instead of a scenario (shared by
/// `plan` and `simulate`): the `[road]` keys and `profile.desired_speed`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RoadArgs {
    /// Road file (.JD, .ICD, LandXML, OpenDRIVE, path CSV), instead of a scenario.
    #[arg(long)]
    pub road: Option<PathBuf>,
    /// Road file format when the extension does not tell: jd, icd, landxml, xodr, csv.
    #[arg(long = "road-format")]
    pub format: Option<String>,
    /// OpenDRIVE road id or LandXML alignment name.
    #[arg(long = "road-id")]
    pub road_id: Option<String>,
    /// OpenDRIVE lane id to follow (positive left).
    #[arg(long, allow_hyphen_values = true)]
    pub lane: Option<i32>,
    /// OpenDRIVE route: comma-separated road ids in travel order.
    #[arg(long, value_delimiter = ',')]
    pub route: Option<Vec<String>>,
    /// CommonRoad lanelet id: the centre line of that one lanelet (`road.road`).
    #[arg(long, conflicts_with_all = ["road_id", "route"])]
    pub lanelet: Option<String>,
    /// Unit of a path CSV's x/y columns: m, ft (0.3048 m) or us-ft (1200/3937 m);
    /// `road.length_unit`.
    #[arg(long = "length-unit", value_parser = ["m", "ft", "us-ft"])]
    pub length_unit: Option<String>,
    /// Knot spacing of a path CSV's fit (`2m`, the default); smaller follows the points more
    /// closely; `road.knot_spacing`.
    #[arg(long = "knot-spacing", value_parser = units::length)]
    pub knot_spacing: Option<f64>,
    /// Smoothing weight of a path CSV's fit (default 1); 0 is a least-squares spline;
    /// `road.smoothing`.
    #[arg(long)]
    pub smoothing: Option<f64>,
    /// The path is a closed track (path CSV, CommonRoad lanelet route): a periodic fit,
    /// continuous across the start line; `road.closed`.
    #[arg(long)]
    pub closed: bool,
    /// Keep the road from this station (`5000`, `5km`, `-200m`).
    #[arg(long, value_parser = units::length, allow_hyphen_values = true)]
    pub from: Option<f64>,
    /// Keep the road up to this station.
    #[arg(long, value_parser = units::length, allow_hyphen_values = true)]
    pub to: Option<f64>,
    /// Desired speed (`100km/h`, `27.8m/s`), at most 540 km/h.
    #[arg(long, value_parser = units::speed, allow_hyphen_values = true)]
    pub speed: Option<f64>,
}

impl RoadArgs {
    /// Sets the road file (absolute), its selection keys and the desired speed on `src`.
    /// `--road` needs `--speed` unless `recorded` gives the pace.
    pub fn apply(&self, src: &mut ScenarioSource, recorded: bool) -> Result<()> {
        if let Some(road) = &self.road {
            if self.speed.is_none() && !recorded {
                bail!("--road needs --speed (the desired speed, for example --speed 100km/h)");
            }
            for k in ["road.builtin", "road.elements", "road.file"] {
                remove_key(&mut src.table, k);
            }
            let abs = std::path::absolute(road).unwrap_or_else(|_| road.clone());
            src.set_typed("road.file", s(&abs.to_string_lossy()))?;
        }
        for (k, v) in self.typed() {
            src.set_typed(k, v)?;
        }
        Ok(())
    }

    /// The road selection and desired speed as typed scenario values.
    fn typed(&self) -> Vec<(&'static str, toml::Value)> {
        let mut typed: Vec<(&'static str, toml::Value)> = Vec::new();
        if let Some(v) = &self.format {
            typed.push(("road.format", s(&v.to_ascii_lowercase())));
        }
        if let Some(v) = self.road_id.as_ref().or(self.lanelet.as_ref()) {
            typed.push(("road.road", s(v)));
        }
        if let Some(v) = &self.length_unit {
            typed.push(("road.length_unit", s(v)));
        }
        if self.closed {
            typed.push(("road.closed", toml::Value::Boolean(true)));
        }
        if let Some(v) = self.lane {
            typed.push(("road.lane", toml::Value::Integer(i64::from(v))));
        }
        if let Some(v) = &self.route {
            typed.push((
                "road.route",
                toml::Value::Array(v.iter().map(|r| s(r)).collect()),
            ));
        }
        let opt_f = [
            ("road.knot_spacing", self.knot_spacing),
            ("road.smoothing", self.smoothing),
            ("road.from_station", self.from),
            ("road.to_station", self.to),
            ("profile.desired_speed", self.speed),
        ];
        typed.extend(opt_f.into_iter().filter_map(|(k, v)| v.map(|v| (k, f(v)))));
        typed
    }
}

fn f(v: f64) -> toml::Value {
    toml::Value::Float(v)
}

fn s(v: &str) -> toml::Value {
    toml::Value::String(v.to_string())
}

/// Builds the scenario source from the arguments.
pub fn source(args: &Args) -> Result<ScenarioSource> {
    let mut src = match (&args.scenario, &args.road.road) {
        (Some(name), _) => ScenarioSource::open(name)?,
        (None, Some(_)) => ScenarioSource::from_text("", "command line", Origin::CommandLine)?,
        (None, None) if args.recorded.is_some() => {
            ScenarioSource::from_text("", "command line", Origin::CommandLine)?
        }
        (None, None) => {
            bail!("give --scenario FILE|NAME, --road FILE with --speed, or --recorded FILE")
        }
    };
    set_recorded(&mut src, args)?;
    args.road.apply(&mut src, args.recorded.is_some())?;
    for (k, v) in typed_settings(args) {
        src.set_typed(k, v)?;
    }
    set_noise_and_sampling(&mut src, args)?;
    src.set_all(&args.sets)?;
    Ok(src)
}

/// `--recorded` (as an absolute path) and its options.
fn set_recorded(src: &mut ScenarioSource, args: &Args) -> Result<()> {
    if let Some(rec) = &args.recorded {
        let rec = std::path::absolute(rec).unwrap_or_else(|_| rec.clone());
        src.set_typed("target.recorded", s(&rec.to_string_lossy()))?;
        if args.resample {
            src.set_typed("target.resample", toml::Value::Boolean(true))?;
        }
        if let Some(w) = args.speed_smoothing {
            src.set_typed("target.smoothing", f(w))?;
        }
        if let Some(o) = &args.obstacle {
            src.set_typed("target.obstacle", s(o))?;
        }
        if let Some(v) = args.time_from_speed {
            src.set_typed("target.time_from_speed", f(v))?;
        }
        set_heading_unit(src, args.heading_unit)?;
        // a recorded CSV is also its own road; an MCAP log or a CommonRoad obstacle drives
        // the path fitted to its positions (the scenario's rule for a target without a road)
        let csv = !(sttrack_io::trajectory_file::is_mcap(&rec)
            || sttrack_io::trajectory_file::is_xml(&rec));
        if args.scenario.is_none() && args.road.road.is_none() && csv {
            src.set_typed("road.file", s(&rec.to_string_lossy()))?;
        }
    }
    Ok(())
}

/// `--heading-unit` of a recorded target: `target.heading_unit` (the scenario must have a
/// `[target]`).
pub fn set_heading_unit(
    src: &mut ScenarioSource,
    unit: Option<crate::commands::evaluate::HeadingUnitArg>,
) -> Result<()> {
    let Some(u) = unit else {
        return Ok(());
    };
    if src.table.get("target").is_none() {
        bail!(
            "--heading-unit is the unit of a recorded target's heading column: {} has no [target] recorded",
            src.label()
        );
    }
    let name = match u.unit() {
        sttrack_io::trajectory_csv::AngleUnit::Rad => "rad",
        sttrack_io::trajectory_csv::AngleUnit::Deg => "deg",
    };
    src.set_typed("target.heading_unit", s(name))?;
    Ok(())
}

/// The profile settings given as plain options, as typed scenario values.
fn typed_settings(args: &Args) -> Vec<(&'static str, toml::Value)> {
    let mut typed: Vec<(&'static str, toml::Value)> = Vec::new();
    let opt_f = [
        ("profile.initial_speed", args.v0),
        ("profile.final_speed", args.vf),
        ("profile.max_accel", args.accel),
        ("profile.max_decel", args.decel),
    ];
    for (k, v) in opt_f {
        if let Some(v) = v {
            typed.push((k, f(v)));
        }
    }
    for (k, v) in [
        ("profile.max_jerk", &args.jerk),
        ("profile.max_lateral_accel", &args.lateral),
        ("profile.decel_start", &args.decel_start),
    ] {
        if let Some(v) = v {
            typed.push((k, sttrack_io::scenario::parse_value(v)));
        }
    }
    typed
}

/// `--noise`, `--seed`, `--noise-time` (which need noise) and the sampling options.
fn set_noise_and_sampling(src: &mut ScenarioSource, args: &Args) -> Result<()> {
    if let Some(n) = &args.noise {
        let amp = sttrack_io::scenario::parse_quantity(
            n,
            sttrack_io::scenario::FRACTION_UNITS,
            "noise amplitude",
        )
        .map_err(anyhow::Error::msg)
        .context("--noise")?;
        if amp == 0.0 {
            remove_key(&mut src.table, "profile.noise");
        } else {
            src.set_typed("profile.noise.amplitude", f(amp))?;
        }
    }
    let has_noise = src
        .table
        .get("profile")
        .and_then(|p| p.get("noise"))
        .is_some();
    if let Some(seed) = args.seed {
        if !has_noise {
            bail!(
                "--seed needs speed noise (give --noise 0.02 or a scenario with [profile.noise])"
            );
        }
        let seed = i64::try_from(seed).context("--seed must be below 2^63")?;
        src.set_typed("profile.noise.seed", toml::Value::Integer(seed))?;
    }
    if let Some(t) = args.noise_time {
        if !has_noise {
            bail!("--noise-time needs speed noise (give --noise 0.02)");
        }
        src.set_typed("profile.noise.correlation_time", f(t))?;
    }
    if let Some(dt) = args.dt {
        remove_key(&mut src.table, "sampling.spacing");
        src.set_typed("sampling.dt", f(dt))?;
    }
    if let Some(sp) = args.spacing {
        remove_key(&mut src.table, "sampling.dt");
        src.set_typed("sampling.spacing", f(sp))?;
    }
    Ok(())
}

/// Writes `contents` to `path` all at once, creating its directory if needed.
fn write_atomically(path: &Path, contents: &str) -> Result<()> {
    if path.file_name().is_none() {
        bail!("{}: not a file name", path.display());
    }
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(write_file_atomic(path, contents)?)
}

/// The warning to print before writing a target CSV of `samples` rows to `out` when it will
/// be over [`LARGE_OUTPUT_BYTES`] (estimated by [`trajectory_csv::csv_size_estimate`]).
fn large_output_warning(samples: usize, out: &Path) -> Option<String> {
    let size = trajectory_csv::csv_size_estimate(samples);
    #[allow(clippy::cast_precision_loss)]
    (size > LARGE_OUTPUT_BYTES).then(|| {
        format!(
            "warning: writing about {:.1} GB ({samples} samples) to {}",
            size as f64 / 1e9,
            out.display()
        )
    })
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> Result<()> {
    let mut src = source(&args)?;
    src.max_samples = args.max_samples;
    let scenario = src.parse()?;
    let planned = scenario.plan(src.base_dir(), None)?;
    let (road, target) = (planned.road, planned.target);
    if !global.quiet {
        crate::commands::print_notes(&scenario.road_notes(src.base_dir()));
        if let Some(h) = &planned.target_heading {
            crate::commands::print_heading_note("recorded target", h);
        }
    }
    if let Some(w) = large_output_warning(target.len(), &args.out)
        && !global.quiet
    {
        eprintln!("{w}");
    }
    let p = crate::progress::Progress::new(global, Some(target.len() as u64), "writing CSV rows");
    let csv = trajectory_csv::trajectory_to_csv_counting(&target, &mut |n| p.inc(n));
    p.finish();
    write_atomically(&args.out, &csv)?;
    if !global.quiet {
        let vmax = target.samples().iter().map(|s| s.v).fold(0.0, f64::max);
        println!(
            "{}: {} samples, {:.3} m (stations {:.3}..{:.3}) in {:.3} s, top speed {:.2} km/h -> {}",
            src.label(),
            target.len(),
            road.length(),
            road.start_station(),
            road.end_station(),
            target.duration(),
            vmax * 3.6,
            args.out.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_over_a_gigabyte_are_announced() {
        // 96 bytes a row and 64 of header: 10⁷ rows are 0.96 GB, 10,416,666 rows 1.000000 GB
        // (999,999,936 + 64 = 10⁹ exactly, not over), one more row is over
        let out = Path::new("t.csv");
        assert_eq!(large_output_warning(10_000_000, out), None);
        assert_eq!(large_output_warning(10_416_666, out), None);
        assert_eq!(
            large_output_warning(15_000_000, out).as_deref(),
            Some("warning: writing about 1.4 GB (15000000 samples) to t.csv")
        );
        assert!(large_output_warning(10_416_667, out).is_some());
    }
}
