//! `sttrack alignment stakeout|table|info|routes`: road alignments from PI tables, element
//! lists, LandXML, OpenDRIVE and recorded paths.

use crate::Global;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::PathBuf;
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::commonroad::{CommonRoad, is_commonroad, lanelet::centre_line};
use sttrack_io::output::write_file_atomic;
use sttrack_io::road::{
    CsvPathOptions, MAX_REACHABLE_ROUTES, OpenDrive, RoadFormat, RoadOptions,
    checked_stakeout_stations, curve_table_csv, curve_table_json, decode_text, describe_steps,
    element_table_csv, element_table_json, format_station, load_road_with, parse_jd_table,
    parse_station, stakeout_csv,
};
use sttrack_io::units::LengthUnit;

/// Arguments of `sttrack alignment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Write station, x, y, heading, curvature at an interval plus every element boundary.
    Stakeout(StakeoutArgs),
    /// Print the curve table (直线、曲线及转角表) of a PI file, or the element list of any road.
    Table(TableArgs),
    /// List the roads, lanes and lengths of an OpenDRIVE file (or summarise any road file).
    Info(InfoArgs),
    /// List every route reachable from an OpenDRIVE road and lane through all junction
    /// branches, one a line with its roads, lanes and length.
    Routes(RoutesArgs),
}

/// Which road of a file, and which stretch.
#[derive(Debug, clap::Args)]
struct Select {
    /// Road file (.JD, .ICD, LandXML .xml, OpenDRIVE .xodr, path .csv).
    input: PathBuf,
    /// Road file format: jd, icd, landxml, xodr, csv or commonroad (default: from the
    /// extension).
    #[arg(long = "road-format", value_parser = parse_format)]
    road_format: Option<RoadFormat>,
    /// OpenDRIVE road id or LandXML alignment name (default: the first).
    #[arg(long = "road-id")]
    road_id: Option<String>,
    /// CommonRoad lanelet id: the centre line of that one lanelet.
    #[arg(long, conflicts_with_all = ["road_id", "route"])]
    lanelet: Option<String>,
    /// OpenDRIVE lane id (negative right, positive left) whose centre line to follow.
    #[arg(long, allow_hyphen_values = true)]
    lane: Option<i32>,
    /// OpenDRIVE route: road ids in travel order, comma separated (`1,4,2`); one id follows
    /// the links from that road (with --lane) to the end. CommonRoad: lanelet ids, each a
    /// successor of the one before; one id follows the unique successors.
    #[arg(long, value_delimiter = ',')]
    route: Option<Vec<String>>,
    /// First station (`K5+000`, `5000`, `5km`).
    #[arg(long = "from", value_parser = parse_station_arg, allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last station.
    #[arg(long = "to", value_parser = parse_station_arg, allow_hyphen_values = true)]
    to: Option<f64>,
    #[command(flatten)]
    path: PathFitArgs,
}

/// How path CSV files (and CommonRoad lanelet centre lines) are read and fitted.
#[derive(Debug, Clone, clap::Args)]
pub struct PathFitArgs {
    /// Unit of the x/y columns of a path CSV: m, ft (0.3048 m) or us-ft (1200/3937 m).
    #[arg(long, value_parser = crate::units::length_unit, default_value = "m")]
    pub length_unit: LengthUnit,
    /// Knot spacing of the path fit (default 2 m); smaller follows the points more closely.
    #[arg(long, value_parser = crate::units::length)]
    pub knot_spacing: Option<f64>,
    /// Smoothing weight of the path fit (default 1); 0 is a least-squares spline.
    #[arg(long)]
    pub smoothing: Option<f64>,
    /// The path is a closed track: a periodic fit, continuous across the start line.
    #[arg(long)]
    pub closed: bool,
}

impl PathFitArgs {
    /// The path-CSV options.
    pub fn options(&self) -> CsvPathOptions {
        CsvPathOptions::new(
            self.length_unit,
            self.knot_spacing,
            self.smoothing,
            self.closed,
        )
    }
}

#[derive(Debug, clap::Args)]
struct StakeoutArgs {
    #[command(flatten)]
    select: Select,
    /// Interval between stations (`1.0`, `20m`); stations are multiples of it.
    #[arg(long, default_value = "1.0", value_parser = crate::units::length)]
    step: f64,
    /// Output CSV.
    #[arg(long)]
    out: PathBuf,
    /// Survey layout (逐桩坐标表): X north, Y east, azimuth clockwise from north in degrees.
    #[arg(long)]
    survey: bool,
}

#[derive(Debug, clap::Args)]
struct InfoArgs {
    /// The road file and, for a summary of one road, the same selection and path-fit options
    /// as every command that takes a road (an OpenDRIVE file without `--road-id`/`--route`
    /// lists all its roads; a CommonRoad file its lanelets and obstacles).
    #[command(flatten)]
    select: Select,
}

#[derive(Debug, clap::Args)]
struct RoutesArgs {
    /// OpenDRIVE file (.xodr).
    input: PathBuf,
    /// Start road id.
    #[arg(long = "road-id")]
    road_id: String,
    /// Lane id on the start road (negative right, positive left; default: the reference line).
    #[arg(long, allow_hyphen_values = true)]
    lane: Option<i32>,
    /// Output: `text` (one route a line) or `json` (every field).
    #[arg(long, default_value = "text", value_parser = ["text", "json"])]
    format: String,
}

#[derive(Debug, clap::Args)]
struct TableArgs {
    #[command(flatten)]
    select: Select,
    /// Output: `text` (an aligned table), `csv` or `json` (every field, full precision).
    #[arg(long, default_value = "text", value_parser = ["text", "csv", "json"])]
    format: String,
}

fn parse_format(s: &str) -> Result<RoadFormat, String> {
    RoadFormat::parse(s)
        .ok_or_else(|| format!("unknown format `{s}` (expected jd, icd, landxml, xodr or csv)"))
}

fn parse_station_arg(s: &str) -> Result<f64, String> {
    parse_station(s)
        .ok_or(())
        .or_else(|_| crate::units::length(s))
        .map_err(|_| format!("`{s}` is not a station (expected K12+345.678 or metres)"))
}

impl Select {
    fn options(&self) -> RoadOptions {
        RoadOptions {
            format: self.road_format,
            road: self.road_id.clone().or_else(|| self.lanelet.clone()),
            lane: self.lane,
            route: self.route.clone(),
            from_station: self.from,
            to_station: self.to,
        }
    }
    /// Loads the road and prints its notes (route taken, fit warnings) to stderr.
    fn load(&self, global: Global) -> anyhow::Result<Alignment> {
        let r = load_road_with(&self.input, &self.options(), &self.path.options())?;
        if !global.quiet {
            crate::commands::print_notes(&r.notes);
        }
        Ok(r.alignment)
    }
    fn format(&self) -> Option<RoadFormat> {
        self.road_format
            .or_else(|| RoadFormat::from_name(&self.input.display().to_string()))
    }
}

/// Runs the command.
pub fn run(args: Args, global: Global) -> anyhow::Result<()> {
    match args.command {
        Sub::Stakeout(a) => stakeout(a, global),
        Sub::Table(a) => {
            print!("{}", table(&a, global)?);
            Ok(())
        }
        Sub::Info(a) => {
            print!("{}", info(&a)?);
            Ok(())
        }
        Sub::Routes(a) => {
            print!("{}", routes(&a)?);
            Ok(())
        }
    }
}

/// `alignment routes`: every route reachable from a road and lane.
fn routes(a: &RoutesArgs) -> anyhow::Result<String> {
    let name = a.input.display().to_string();
    let bytes = std::fs::read(&a.input).with_context(|| name.clone())?;
    let od = OpenDrive::parse(&decode_text(&bytes), &name)?;
    let lane = a.lane.unwrap_or(0);
    let found = od.reachable_routes(&a.road_id, lane)?;
    if a.format == "json" {
        return Ok(serde_json::to_string_pretty(&found)? + "\n");
    }
    let mut out = String::new();
    let start = match a.lane {
        Some(l) => format!("road {} lane {l}", a.road_id),
        None => format!("road {}", a.road_id),
    };
    let _ = writeln!(out, "{name}: {} routes from {start}", found.routes.len());
    for (i, r) in found.routes.iter().enumerate() {
        let _ = writeln!(
            out,
            "{}: {} (ends: {})",
            i + 1,
            describe_steps(&r.steps, &r.lengths_m),
            r.end
        );
    }
    if !found.complete {
        let _ = writeln!(out, "(stopped after {MAX_REACHABLE_ROUTES} routes)");
    }
    Ok(out)
}

fn stakeout(a: StakeoutArgs, global: Global) -> anyhow::Result<()> {
    let road = a.select.load(global)?;
    let stations = checked_stakeout_stations(&road, a.step)?;
    let out = stakeout_csv(&road, &stations, a.survey);
    write_file_atomic(&a.out, out.as_bytes()).context("writing the stakeout table")?;
    if !global.quiet {
        eprintln!(
            "{} stations {}..{} → {}",
            stations.len(),
            format_station(road.start_station(), 3),
            format_station(road.end_station(), 3),
            a.out.display()
        );
    }
    Ok(())
}

/// Degrees as `12°34′56.7″`.
fn dms(deg: f64) -> String {
    let total = (deg.abs() * 36000.0).round() as i64; // tenths of a second
    let (d, rest) = (total / 36000, total % 36000);
    let (m, s10) = (rest / 600, rest % 600);
    format!("{d}°{m:02}′{:02}.{}″", s10 / 10, s10 % 10)
}

/// The curve table of a whole PI table (JD), or the element list of any road, as text, CSV or
/// JSON.
fn table(args: &TableArgs, global: Global) -> anyhow::Result<String> {
    let sel = &args.select;
    let whole_pi_table =
        sel.format() == Some(RoadFormat::Jd) && sel.from.is_none() && sel.to.is_none();
    if whole_pi_table && args.format != "text" {
        let bytes = std::fs::read(&sel.input).with_context(|| sel.input.display().to_string())?;
        let t = parse_jd_table(&decode_text(&bytes), &sel.input.display().to_string())?;
        return Ok(if args.format == "csv" {
            curve_table_csv(&t)?
        } else {
            curve_table_json(&t)?
        });
    }
    match (whole_pi_table, args.format.as_str()) {
        (true, _) => curve_table(sel),
        (false, "csv") => Ok(element_table_csv(&sel.load(global)?)?),
        (false, "json") => Ok(element_table_json(&sel.load(global)?)?),
        (false, _) => element_list(sel, global),
    }
}

/// 直线、曲线及转角表: every PI of a JD file with its curve elements and main points.
fn curve_table(sel: &Select) -> anyhow::Result<String> {
    let mut out = String::new();
    let bytes = std::fs::read(&sel.input).with_context(|| sel.input.display().to_string())?;
    let name = sel.input.display().to_string();
    let t = parse_jd_table(&decode_text(&bytes), &name)?;
    let _ = writeln!(out, "直线、曲线及转角表 (curve table): {name}");
    let _ = writeln!(
        out,
        "{:<5} {:>14} {:>13} {:>13} {:>17} {:>10} {:>8} {:>8} {:>10} {:>10} {:>10} {:>9} {:>8} {:>13} {:>13} {:>13} {:>13} {:>13} {:>10}",
        "PI",
        "X(N)",
        "Y(E)",
        "station",
        "deflection",
        "R",
        "Ls1",
        "Ls2",
        "T1",
        "T2",
        "L",
        "E",
        "J",
        "ZH/ZY",
        "HY",
        "QZ",
        "YH",
        "HZ/YZ",
        "straight"
    );
    let _ = writeln!(
        out,
        "{:<5} {:>14.4} {:>13.4} {:>13}",
        "JD0",
        t.start.0,
        t.start.1,
        format_station(t.start_station, 3)
    );
    for c in &t.curves {
        let side = if c.deflection_deg >= 0.0 {
            "右"
        } else {
            "左"
        };
        let plain = c.is_plain_circle();
        let _ = writeln!(
            out,
            "{:<5} {:>14.4} {:>13.4} {:>13} {:>15}{} {:>10.3} {:>8.3} {:>8.3} {:>10.4} {:>10.4} {:>10.4} {:>9.4} {:>8.4} {:>13} {:>13} {:>13} {:>13} {:>13} {:>10.4}",
            format!("JD{}", c.pi),
            c.north,
            c.east,
            format_station(c.station, 3),
            dms(c.deflection_deg),
            side,
            c.radius,
            c.ls1,
            c.ls2,
            c.t1,
            c.t2,
            c.length,
            c.external,
            c.correction,
            format_station(c.zh, 3),
            if plain {
                "-".to_string()
            } else {
                format_station(c.hy, 3)
            },
            format_station(c.qz, 3),
            if plain {
                "-".to_string()
            } else {
                format_station(c.yh, 3)
            },
            format_station(c.hz, 3),
            c.tangent_before
        );
    }
    let _ = writeln!(
        out,
        "{:<5} {:>14.4} {:>13.4} {:>13} {:>180.4}",
        format!("JD{}", t.curves.len() + 1),
        t.end.0,
        t.end.1,
        format_station(t.end_station, 3),
        t.tangent_after
    );
    Ok(out)
}

/// Every element of the road with its stations, length and curvatures.
fn element_list(sel: &Select, global: Global) -> anyhow::Result<String> {
    let mut out = String::new();
    let a = sel.load(global)?;
    let _ = writeln!(out, "element list: {}", sel.input.display());
    let _ = writeln!(
        out,
        "{:>4} {:<12} {:>13} {:>13} {:>12} {:>14} {:>14}",
        "#", "kind", "start", "end", "length", "k_start", "k_end"
    );
    for (i, r) in a.element_table().iter().enumerate() {
        let _ = writeln!(
            out,
            "{:>4} {:<12} {:>13} {:>13} {:>12.4} {:>14.9} {:>14.9}",
            i + 1,
            r.kind,
            format_station(r.station_start, 3),
            format_station(r.station_end, 3),
            r.station_end - r.station_start,
            r.curvature_start + 0.0,
            r.curvature_end + 0.0
        );
    }
    let _ = writeln!(out, "total length {:.4} m", a.length());
    Ok(out)
}

fn info(a: &InfoArgs) -> anyhow::Result<String> {
    let sel = &a.select;
    let name = sel.input.display().to_string();
    let format = sel.format();
    let one_road = sel.road_id.is_some() || sel.route.is_some() || sel.lanelet.is_some();
    let mut out = String::new();
    if !one_road && matches!(format, Some(RoadFormat::LandXml | RoadFormat::CommonRoad)) {
        let bytes = std::fs::read(&sel.input).with_context(|| name.clone())?;
        let text = decode_text(&bytes);
        if format == Some(RoadFormat::CommonRoad) || is_commonroad(&text) {
            return Ok(commonroad_info(&CommonRoad::parse(&text, &name)?));
        }
    }
    if !one_road && format == Some(RoadFormat::Xodr) {
        let bytes = std::fs::read(&sel.input).with_context(|| name.clone())?;
        let od = OpenDrive::parse(&decode_text(&bytes), &name)?;
        let roads = od.roads_info();
        let _ = writeln!(out, "{name}: {} roads", roads.len());
        for r in &roads {
            let _ = writeln!(
                out,
                "road {} {:?}: length {:.3} m, junction {}, {} geometry records, predecessor {}, successor {}",
                r.id,
                r.name,
                r.length,
                r.junction,
                r.geometry_records,
                r.predecessor.as_deref().unwrap_or("-"),
                r.successor.as_deref().unwrap_or("-")
            );
            let mut last = f64::NAN;
            let mut line = String::new();
            for l in &r.lanes {
                if l.section_s != last {
                    if !line.is_empty() {
                        let _ = writeln!(out, "{line}");
                    }
                    line = format!("  section s={:.3}:", l.section_s);
                    last = l.section_s;
                }
                let _ = write!(line, " {} {} {:.2}m;", l.id, l.kind, l.width_start);
            }
            if !line.is_empty() {
                let _ = writeln!(out, "{line}");
            }
        }
        return Ok(out);
    }
    // a path CSV in feet is read in feet (`--length-unit`) and reported in metres
    let road = load_road_with(&sel.input, &sel.options(), &sel.path.options())?.alignment;
    let elems = road.element_table();
    let _ = writeln!(
        out,
        "{name}: {} elements, stations {}..{}, length {:.4} m",
        elems.len(),
        format_station(road.start_station(), 3),
        format_station(road.end_station(), 3),
        road.length()
    );
    Ok(out)
}

/// `step × step_ns` nanoseconds as exact decimal seconds without trailing zeros.
fn exact_secs(step: i64, step_ns: i64) -> String {
    let t = sttrack::Timestamp(step.saturating_mul(step_ns)).to_string();
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// `alignment info` of a CommonRoad scenario: lanelets and obstacles.
fn commonroad_info(cr: &CommonRoad) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: CommonRoad {} {}, time step {} s, {} lanelets, {} obstacles",
        cr.file,
        cr.version,
        cr.benchmark_id,
        exact_secs(1, cr.time_step_ns),
        cr.lanelets.len(),
        cr.obstacles.len()
    );
    let list = |v: &[String]| {
        if v.is_empty() {
            "-".to_string()
        } else {
            v.join(",")
        }
    };
    let adj = |a: &Option<(String, bool)>| match a {
        Some((id, true)) => id.clone(),
        Some((id, false)) => format!("{id}(opposite)"),
        None => "-".into(),
    };
    for l in &cr.lanelets {
        let c = centre_line(l);
        let len: f64 = c
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        let types = if l.types.is_empty() {
            String::new()
        } else {
            format!(", type {}", l.types.join(","))
        };
        let _ = writeln!(
            out,
            "lanelet {}: length {len:.3} m, predecessors {}, successors {}, left {}, right {}{types}",
            l.id,
            list(&l.predecessors),
            list(&l.successors),
            adj(&l.adjacent_left),
            adj(&l.adjacent_right),
        );
    }
    for o in &cr.obstacles {
        let span = match (o.states.first(), o.states.last()) {
            _ if o.uncertain.is_some() => format!(
                "uncertain state, no trajectory ({})",
                o.uncertain.as_ref().map_or("", |u| u.message.as_str())
            ),
            (Some(a), Some(b)) if o.states.len() >= 2 => format!(
                "t {}..{} s, {} samples",
                exact_secs(a.time_step, cr.time_step_ns),
                exact_secs(b.time_step, cr.time_step_ns),
                o.states.len()
            ),
            _ => format!("{} state(s), no trajectory", o.states.len()),
        };
        let _ = writeln!(out, "obstacle {} {} {}: {span}", o.id, o.role, o.kind);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dms_formats() {
        assert_eq!(dms(12.582_5), "12°34′57.0″");
        assert_eq!(dms(-0.5), "0°30′00.0″");
    }
}
