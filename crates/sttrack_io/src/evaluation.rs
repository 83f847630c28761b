//! Evaluation outputs: `errors.csv` (one row per judged sample) and `summary.json`.

use crate::trajectory_csv::HeadingColumn;
use crate::trajectory_csv::{self, CsvOptions, PositionSource, push_f64, push_opt};
use crate::trajectory_file::{InputTrajectory, Source, is_mcap, is_xml, read_input};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use sttrack::Trajectory;
use sttrack::judgement::Evaluation;
use sttrack::judgement::{Deviation, JudgementSettings, LateralClass, LongitudinalClass};
use sttrack::metrics::Summary;
use thiserror::Error;

/// Columns of `errors.csv`, in order (SI units; empty cell where undefined).
pub const ERRORS_HEADER: &str = "t,x_target,y_target,x,y,lead_lag,lateral,speed_error,heading_error,lead_lag_time,cross_track,arrival_time_error,longitudinal_class,lateral_class";

/// The numeric values of one `errors.csv` row after `t` ([`ERRORS_HEADER`] order): the eight
/// always-defined ones, then `lead_lag_time`, `cross_track` and `arrival_time_error`.
pub fn deviation_row(r: &Deviation) -> ([f64; 8], [Option<f64>; 3]) {
    (
        [
            r.x_target,
            r.y_target,
            r.x,
            r.y,
            r.lead_lag,
            r.lateral,
            r.speed_error,
            r.heading_error,
        ],
        [r.lead_lag_time, r.cross_track, r.arrival_time_error],
    )
}

/// The names of the longitudinal classes as `errors.csv` writes them, in code order.
pub const LONGITUDINAL_CLASSES: [&str; 3] = ["lead", "lag", "on_time"];
/// The names of the lateral classes as `errors.csv` writes them, in code order.
pub const LATERAL_CLASSES: [&str; 3] = ["left", "right", "on_line"];

/// The index of a longitudinal class in [`LONGITUDINAL_CLASSES`].
pub fn longitudinal_code(c: LongitudinalClass) -> u8 {
    match c {
        LongitudinalClass::Lead => 0,
        LongitudinalClass::Lag => 1,
        LongitudinalClass::OnTime => 2,
    }
}

/// The index of a lateral class in [`LATERAL_CLASSES`].
pub fn lateral_code(c: LateralClass) -> u8 {
    match c {
        LateralClass::Left => 0,
        LateralClass::Right => 1,
        LateralClass::OnLine => 2,
    }
}

fn lon_name(c: LongitudinalClass) -> &'static str {
    LONGITUDINAL_CLASSES[usize::from(longitudinal_code(c))]
}

fn lat_name(c: LateralClass) -> &'static str {
    LATERAL_CLASSES[usize::from(lateral_code(c))]
}

/// Renders deviations as `errors.csv` text (deterministic float formatting). Large inputs are
/// rendered in parallel chunks and joined in order, so the text never depends on thread count.
pub fn errors_to_csv(d: &[Deviation]) -> String {
    use rayon::prelude::*;
    const CHUNK: usize = 32_768;
    let parts: Vec<String> = d.par_chunks(CHUNK).map(error_rows).collect();
    let mut out = String::with_capacity(
        parts.iter().map(String::len).sum::<usize>() + ERRORS_HEADER.len() + 1,
    );
    out.push_str(ERRORS_HEADER);
    out.push('\n');
    for p in &parts {
        out.push_str(p);
    }
    out
}

fn error_rows(d: &[Deviation]) -> String {
    let mut out = String::with_capacity(d.len() * 200);
    for r in d {
        sttrack::time::push_secs(&mut out, r.t);
        out.push(',');
        let (values, optional) = deviation_row(r);
        for v in values {
            push_f64(&mut out, v);
            out.push(',');
        }
        for v in optional {
            push_opt(&mut out, v);
            out.push(',');
        }
        out.push_str(lon_name(r.longitudinal));
        out.push(',');
        out.push_str(lat_name(r.lateral_class));
        out.push('\n');
    }
    out
}

/// Why an evaluation file could not be read.
#[derive(Debug, Error)]
pub enum EvaluationFileError {
    /// I/O failure.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// Not an sttrack `errors.csv`.
    #[error("{path}: line {line}: {message}")]
    Format {
        /// File.
        path: PathBuf,
        /// Line (1 = header).
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// Not an sttrack `summary.json`.
    #[error("{path}: not an sttrack summary.json: {source}")]
    Json {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: serde_json::Error,
    },
}

/// Reads an `errors.csv` written by [`errors_to_csv`].
pub fn read_errors_csv(path: &Path) -> Result<Vec<Deviation>, EvaluationFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| EvaluationFileError::Io {
        path: path.into(),
        source,
    })?;
    parse_errors_csv(&text, path)
}

/// Parses `errors.csv` text; `path` names it in messages.
pub fn parse_errors_csv(text: &str, path: &Path) -> Result<Vec<Deviation>, EvaluationFileError> {
    let fmt = |line: u64, message: String| EvaluationFileError::Format {
        path: path.into(),
        line,
        message,
    };
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    if header.trim() != ERRORS_HEADER {
        return Err(fmt(1, format!("expected the header `{ERRORS_HEADER}`")));
    }
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        let ln = i as u64 + 2;
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != 14 {
            return Err(fmt(ln, format!("expected 14 cells, found {}", cells.len())));
        }
        let num = |k: usize| -> Result<f64, EvaluationFileError> {
            let c = cells.get(k).copied().unwrap_or("");
            c.parse::<f64>()
                .map_err(|_| fmt(ln, format!("`{c}` in column {} is not a number", k + 1)))
        };
        let opt = |k: usize| -> Result<Option<f64>, EvaluationFileError> {
            if cells.get(k).is_some_and(|c| c.is_empty()) {
                Ok(None)
            } else {
                num(k).map(Some)
            }
        };
        let longitudinal = match cells.get(12).copied() {
            Some("lead") => LongitudinalClass::Lead,
            Some("lag") => LongitudinalClass::Lag,
            Some("on_time") => LongitudinalClass::OnTime,
            other => {
                return Err(fmt(
                    ln,
                    format!("`{}` is not lead, lag or on_time", other.unwrap_or("")),
                ));
            }
        };
        let lateral_class = match cells.get(13).copied() {
            Some("left") => LateralClass::Left,
            Some("right") => LateralClass::Right,
            Some("on_line") => LateralClass::OnLine,
            other => {
                return Err(fmt(
                    ln,
                    format!("`{}` is not left, right or on_line", other.unwrap_or("")),
                ));
            }
        };
        out.push(Deviation {
            t: num(0)?,
            x_target: num(1)?,
            y_target: num(2)?,
            x: num(3)?,
            y: num(4)?,
            lead_lag: num(5)?,
            lateral: num(6)?,
            speed_error: num(7)?,
            heading_error: num(8)?,
            lead_lag_time: opt(9)?,
            cross_track: opt(10)?,
            arrival_time_error: opt(11)?,
            longitudinal,
            lateral_class,
        });
    }
    Ok(out)
}

/// The content of `summary.json`: where the data came from, the settings and the statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluationReport {
    /// Format marker, always `"sttrack-summary/1"`.
    pub format: String,
    /// Target file or description.
    pub target: String,
    /// Actual file or description.
    pub actual: String,
    /// Which trajectory of the target file was judged: `obstacle ID` (CommonRoad), `vehicle
    /// ID` (SUMO FCD) or `topic NAME` (MCAP); absent for a CSV file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_selection: Option<String>,
    /// Which trajectory of the actual file was judged, as `target_selection`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actual_selection: Option<String>,
    /// Absolute time of `t = 0` in `errors.csv` (the target's epoch), seconds with 9 decimals.
    pub epoch_s: String,
    /// Actual samples before the target's span (not evaluated).
    pub skipped_before: usize,
    /// Actual samples after the target's span (not evaluated).
    pub skipped_after: usize,
    /// Judgement settings used.
    pub settings: JudgementSettings,
    /// Statistics of every error and the class shares.
    pub summary: Summary,
    /// The target file's heading column: the unit taken and why (CSV files with one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_heading: Option<HeadingColumn>,
    /// The actual file's heading column, as [`Self::target_heading`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actual_heading: Option<HeadingColumn>,
}

/// The format marker of [`EvaluationReport::format`].
pub const SUMMARY_FORMAT: &str = "sttrack-summary/1";

/// `name`, followed by `selection` if there is one.
fn with_selection(name: &str, selection: Option<&str>) -> String {
    match selection {
        Some(sel) => format!("{name} {sel}"),
        None => name.to_owned(),
    }
}

/// The file name of a path (the whole text when it has none).
fn file_name(path: &str) -> &str {
    Path::new(path)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(path)
}

impl EvaluationReport {
    /// The target with what of it was judged: `DIR/USA_US101-4_1_T-1.xml obstacle 427`.
    pub fn target_description(&self) -> String {
        with_selection(&self.target, self.target_selection.as_deref())
    }

    /// The actual trajectory with what of it was judged, as [`Self::target_description`].
    pub fn actual_description(&self) -> String {
        with_selection(&self.actual, self.actual_selection.as_deref())
    }

    /// The title of the figures and the report: `ACTUAL vs TARGET` by file name and what of
    /// each was judged, the file named once when both come from it:
    /// `USA_US101-4_1_T-1.xml obstacle 442 vs obstacle 427`.
    pub fn title(&self) -> String {
        let (actual, target) = (file_name(&self.actual), file_name(&self.target));
        let actual = with_selection(actual, self.actual_selection.as_deref());
        match &self.target_selection {
            Some(sel) if self.actual_selection.is_some() && self.target == self.actual => {
                format!("{actual} vs {sel}")
            }
            sel => format!("{actual} vs {}", with_selection(target, sel.as_deref())),
        }
    }
}

/// Renders a report as pretty JSON (stable field order).
pub fn report_to_json(r: &EvaluationReport) -> String {
    let mut s =
        serde_json::to_string_pretty(r).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

/// Reads a `summary.json`.
pub fn read_summary_json(path: &Path) -> Result<EvaluationReport, EvaluationFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| EvaluationFileError::Io {
        path: path.into(),
        source,
    })?;
    let r: EvaluationReport =
        serde_json::from_str(&text).map_err(|source| EvaluationFileError::Json {
            path: path.into(),
            source,
        })?;
    if r.format != SUMMARY_FORMAT {
        return Err(EvaluationFileError::Format {
            path: path.into(),
            line: 1,
            message: format!("format is `{}`, expected `{SUMMARY_FORMAT}`", r.format),
        });
    }
    Ok(r)
}

pub use crate::trajectory_file::InputError;

/// Why two trajectory files could not be judged.
#[derive(Debug, Error)]
pub enum EvaluateError {
    /// The target file could not be read.
    #[error("reading the target: {0}")]
    Target(InputError),
    /// The actual file could not be read.
    #[error("reading the actual trajectory: {0}")]
    Actual(InputError),
    /// The lead/lag class threshold is negative or not finite.
    #[error("--threshold must be a non-negative length, got {0}")]
    BadThreshold(f64),
    /// The two trajectories share no time.
    #[error(
        "{target} and {actual}: no time overlap (target spans {target_span}, actual {actual_span}, absolute seconds)"
    )]
    NoOverlap {
        /// Target file.
        target: String,
        /// Actual file.
        actual: String,
        /// Target span text.
        target_span: String,
        /// Actual span text.
        actual_span: String,
    },
}

/// Everything `sttrack evaluate` computes from two files.
#[derive(Debug, Clone)]
pub struct FileEvaluation {
    /// The target as read.
    pub target: Trajectory,
    /// The actual trajectory as read.
    pub actual: Trajectory,
    /// Per-sample deviations and skip counts.
    pub evaluation: Evaluation,
    /// The `summary.json` content.
    pub report: EvaluationReport,
}

/// How to read the two inputs of an evaluation.
#[derive(Debug, Clone, Default)]
pub struct InputOptions {
    /// Options for CSV files: the target's, and the actual's unless `actual_csv` is given.
    pub csv: CsvOptions,
    /// Options for an actual CSV file when its units or conventions differ from the target's
    /// (positions and origin are always the target's).
    pub actual_csv: Option<CsvOptions>,
    /// Topic of an MCAP target (default: the first Odometry topic, else the first NavSatFix topic).
    pub target_topic: Option<String>,
    /// Topic of an MCAP actual trajectory.
    pub actual_topic: Option<String>,
    /// Obstacle id when the target is a CommonRoad scenario.
    pub target_obstacle: Option<String>,
    /// Obstacle id when the actual trajectory is a CommonRoad scenario.
    pub actual_obstacle: Option<String>,
    /// Vehicle id when the target is SUMO FCD output.
    pub target_vehicle: Option<String>,
    /// Vehicle id when the actual trajectory is SUMO FCD output.
    pub actual_vehicle: Option<String>,
    /// SUMO network offset subtracted from FCD positions, m (`[0, 0]`: SUMO's frame).
    pub fcd_offset_m: [f64; 2],
}

impl InputOptions {
    fn target_source(&self) -> Source<'_> {
        Source {
            topic: self.target_topic.as_deref(),
            obstacle: self.target_obstacle.as_deref(),
            obstacle_option: "--target-obstacle",
            vehicle: self.target_vehicle.as_deref(),
            vehicle_option: "--target-vehicle",
            fcd_offset_m: self.fcd_offset_m,
        }
    }
    fn actual_source(&self) -> Source<'_> {
        Source {
            topic: self.actual_topic.as_deref(),
            obstacle: self.actual_obstacle.as_deref(),
            obstacle_option: "--actual-obstacle",
            vehicle: self.actual_vehicle.as_deref(),
            vehicle_option: "--actual-vehicle",
            fcd_offset_m: self.fcd_offset_m,
        }
    }
}

/// Reads a target and an actual trajectory CSV and judges them (see [`evaluate_inputs`]).
pub fn evaluate_files(
    target_path: &Path,
    actual_path: &Path,
    opts: &CsvOptions,
    settings: &JudgementSettings,
) -> Result<FileEvaluation, EvaluateError> {
    let opts = InputOptions {
        csv: opts.clone(),
        ..InputOptions::default()
    };
    evaluate_inputs(target_path, actual_path, &opts, settings)
}

/// Reads the target and the actual trajectory, both in one ENU frame (see [`evaluate_inputs`]).
pub fn read_pair(
    target_path: &Path,
    actual_path: &Path,
    opts: &InputOptions,
) -> Result<(Trajectory, Trajectory), EvaluateError> {
    let [t, a] = read_inputs(target_path, actual_path, opts)?;
    Ok((t.trajectory, a.trajectory))
}

/// [`read_pair`], with what of each file was read.
fn read_inputs(
    target_path: &Path,
    actual_path: &Path,
    opts: &InputOptions,
) -> Result<[InputTrajectory; 2], EvaluateError> {
    let mut tcsv = opts.csv.clone();
    let mut acsv = opts.actual_csv.clone().unwrap_or_else(|| opts.csv.clone());
    acsv.positions = tcsv.positions;
    acsv.origin = tcsv.origin;
    let csv_file = |p: &Path| !is_mcap(p) && !is_xml(p);
    if tcsv.positions == PositionSource::Auto && csv_file(target_path) && csv_file(actual_path) {
        let th = trajectory_csv::read_headers(target_path)
            .map_err(|e| EvaluateError::Target(e.into()))?;
        let ah = trajectory_csv::read_headers(actual_path)
            .map_err(|e| EvaluateError::Actual(e.into()))?;
        if trajectory_csv::has_geodetic(&th) && trajectory_csv::has_geodetic(&ah) {
            tcsv.positions = PositionSource::Geodetic;
            acsv.positions = PositionSource::Geodetic;
        }
    }
    let given_origin = tcsv.origin;
    // Read both files at once; an actual file in latitude/longitude read about its own first
    // row is read again about the target's origin (only then does it depend on the target).
    let (tr, ar) = rayon::join(
        || read_input(target_path, &opts.target_source(), &tcsv),
        || read_input(actual_path, &opts.actual_source(), &acsv),
    );
    let target = tr.map_err(EvaluateError::Target)?;
    let mut actual = ar.map_err(EvaluateError::Actual)?;
    let (target_origin, actual_origin) = (target.origin, actual.origin);
    if given_origin.is_none() && target_origin.is_some() && actual_origin.is_some() {
        acsv.origin = target_origin;
        actual =
            read_input(actual_path, &opts.actual_source(), &acsv).map_err(EvaluateError::Actual)?;
    }
    if actual_origin.is_some() && target_origin.is_none() && given_origin.is_none() {
        return Err(EvaluateError::Actual(InputError::NeedsOrigin(
            actual_path.display().to_string(),
        )));
    }
    Ok([target, actual])
}

/// Reads a target and an actual trajectory (CSV files, ROS 2 MCAP logs by their `.mcap`
/// extension, or an obstacle of a CommonRoad scenario) and judges them.
///
/// With [`PositionSource::Auto`], two CSV files that both carry latitude/longitude are read from
/// those, about one origin (the given one or the target's first row), whatever else they carry.
/// The actual trajectory always uses the target's origin; geodetic actual positions against a
/// target in its own x/y frame need the origin of that frame (`InputError::NeedsOrigin`).
pub fn evaluate_inputs(
    target_path: &Path,
    actual_path: &Path,
    opts: &InputOptions,
    settings: &JudgementSettings,
) -> Result<FileEvaluation, EvaluateError> {
    let [target, actual] = read_inputs(target_path, actual_path, opts)?;
    let (target_name, actual_name) = (
        target_path.display().to_string(),
        actual_path.display().to_string(),
    );
    let (ts, as_) = (target.selection, actual.selection);
    // the obstacles, vehicles or topics named in a "no time overlap" error too
    let (evaluation, mut report) = judge(
        &target.trajectory,
        &actual.trajectory,
        settings,
        &with_selection(&target_name, ts.as_deref()),
        &with_selection(&actual_name, as_.as_deref()),
    )?;
    report.target = target_name;
    report.actual = actual_name;
    report.target_selection = ts;
    report.actual_selection = as_;
    report.target_heading = target.heading.clone();
    report.actual_heading = actual.heading.clone();
    let (target, actual) = (target.trajectory, actual.trajectory);
    Ok(FileEvaluation {
        target,
        actual,
        evaluation,
        report,
    })
}

/// Judges `actual` against `target` (trajectories already in one frame) and builds the
/// `summary.json` content; `target_name` and `actual_name` name the inputs in the report and
/// in the error when the two share no time.
pub fn judge(
    target: &Trajectory,
    actual: &Trajectory,
    settings: &JudgementSettings,
    target_name: &str,
    actual_name: &str,
) -> Result<(Evaluation, EvaluationReport), EvaluateError> {
    let evaluation = sttrack::judgement::evaluate(target, actual, settings);
    if evaluation.deviations.is_empty() {
        let span = |t: &Trajectory| {
            format!(
                "{} .. {}",
                t.epoch().offset_secs(t.start()),
                t.epoch().offset_secs(t.end())
            )
        };
        return Err(EvaluateError::NoOverlap {
            target: target_name.to_string(),
            actual: actual_name.to_string(),
            target_span: span(target),
            actual_span: span(actual),
        });
    }
    let report = EvaluationReport {
        format: SUMMARY_FORMAT.to_string(),
        target: target_name.to_string(),
        actual: actual_name.to_string(),
        target_selection: None,
        actual_selection: None,
        epoch_s: target.epoch().to_string(),
        skipped_before: evaluation.skipped_before,
        skipped_after: evaluation.skipped_after,
        settings: *settings,
        summary: Summary::from_deviations(&evaluation.deviations),
        target_heading: None,
        actual_heading: None,
    };
    Ok((evaluation, report))
}

/// The judgement settings of `sttrack evaluate`: the defaults with the lead/lag class
/// threshold `threshold_m` (m, finite and non-negative; the paper's 0.5 m by default).
pub fn judgement_settings(threshold_m: f64) -> Result<JudgementSettings, EvaluateError> {
    if !(threshold_m.is_finite() && threshold_m >= 0.0) {
        return Err(EvaluateError::BadThreshold(threshold_m));
    }
    Ok(JudgementSettings {
        threshold_m,
        ..JudgementSettings::default()
    })
}

/// A plain-text table of a summary (what `sttrack evaluate` prints).
pub fn summary_table(s: &Summary) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<20} {:>5} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "error", "unit", "min", "max", "mean", "rms", "p95 |.|", "max |.|"
    );
    let rows = [
        ("lead/lag", "m", s.lead_lag),
        ("lateral", "m", s.lateral),
        ("speed", "m/s", s.speed_error),
        ("heading", "rad", s.heading_error),
        ("lead/lag time", "s", s.lead_lag_time),
        ("cross-track", "m", s.cross_track),
        ("arrival time", "s", s.arrival_time_error),
    ];
    for (name, unit, st) in rows {
        match st {
            Some(st) => {
                let _ = writeln!(
                    out,
                    "{name:<20} {unit:>5} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
                    st.min, st.max, st.mean, st.rms, st.p95_abs, st.max_abs
                );
            }
            None => {
                let _ = writeln!(out, "{name:<20} {unit:>5} {:>10}", "n/a");
            }
        }
    }
    let _ = writeln!(
        out,
        "time shares: lead {:.1} %, lag {:.1} %, on time {:.1} %; left {:.1} %, right {:.1} %, on line {:.1} % ({} samples, {:.2} s)",
        100.0 * s.lead.share,
        100.0 * s.lag.share,
        100.0 * s.on_time.share,
        100.0 * s.left.share,
        100.0 * s.right.share,
        100.0 * s.on_line.share,
        s.samples,
        s.duration_s
    );
    let l = s.left_out;
    if l.cross_track + l.arrival_time_error > 0 {
        let _ = writeln!(
            out,
            "left out: cross-track at {} samples (outside the target's span), arrival time at {} (outside the span, or the target passed slower than min_speed_mps)",
            l.cross_track, l.arrival_time_error
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sttrack::trajectory::{Sample, Trajectory};
    use sttrack::{Timestamp, judgement};

    #[test]
    fn errors_round_trip() {
        let s: Vec<Sample> = (0..5)
            .map(|k| Sample::new(f64::from(k), f64::from(k), 0.0, 1.0, 0.0))
            .collect();
        let tg = Trajectory::new(Timestamp(0), s.clone()).unwrap();
        let ac: Vec<Sample> = s
            .iter()
            .map(|s| Sample {
                x: s.x + 0.75,
                y: -0.2,
                ..*s
            })
            .collect();
        let ac = Trajectory::new(Timestamp(0), ac).unwrap();
        let ev = judgement::evaluate(&tg, &ac, &JudgementSettings::default());
        let text = errors_to_csv(&ev.deviations);
        assert!(
            text.lines()
                .nth(1)
                .unwrap()
                .starts_with("0,0,0,0.75,-0.2,0.75,-0.2,0,0,0.75,")
        );
        let back = parse_errors_csv(&text, Path::new("errors.csv")).unwrap();
        assert_eq!(back, ev.deviations);
        let e = parse_errors_csv("t,x\n", Path::new("e.csv")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("e.csv: line 1: expected the header")
        );
    }
}
