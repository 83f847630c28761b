//! Figures (PNG and SVG) and the offline HTML report for sttrack.
//!
//! Everything is drawn from in-memory sttrack types gathered in a [`RunData`]: the target and
//! actual [`Trajectory`], the per-sample [`Deviation`]s, the [`Summary`] and a little metadata
//! ([`RunMeta`]: scenario, controller and vehicle names, thresholds, settings).
//!
//! - [`run_figure`]: the paper's six-panel figure (a) path, (b) speed, (c) speed-error
//!   histogram, (d) heading error, (e) lateral error, (f) lead/lag error.
//! - [`spatiotemporal_figure`]: target and actual points of the same instants joined by
//!   segments, coloured by time, for chosen windows (default the first 10 s and the last 4 s),
//!   plus the distance–time view.
//! - [`comparison_figure`] and [`boxplot_figure`]: several runs of one scenario overlaid.
//! - [`sensitivity_figure`]: a metric of a parameter sweep against one parameter, one line per
//!   controller (`sttrack sweep summarize --figures`).
//! - [`traffic_time_space`], [`traffic_report_html`] and [`capacity_figure`]: a SUMO
//!   co-simulation's time–space figure and report, and the throughput of several runs against
//!   demand (bars at one demand level, lines over several).
//! - [`report_html`]: one self-contained, offline HTML file with interactive charts (uPlot,
//!   vendored and inlined).
//!
//! PNG and SVG come from the same drawing code. Text is laid out and rasterised with the
//! embedded DejaVu Sans font (registered with plotters' ab_glyph backend), so PNG output is
//! byte-identical on every machine and needs no system fonts; SVG text names the family
//! `DejaVu Sans` with positions computed from the embedded font's metrics.
//!
//! Figures are a separate call from any evaluation, so a `--no-plots` caller simply does not
//! call them. Rendering is all in memory ([`RunFigures::render`] returns the files' bytes), so a
//! caller that stages its output (for example with `sttrack_io::output::StagedDir`) writes
//! nothing when rendering fails.
//!
//! ```
//! use sttrack::judgement::JudgementSettings;
//! use sttrack::time::Timestamp;
//! use sttrack::trajectory::{Sample, Trajectory};
//! use sttrack_plot::{run_figure, Format, RunData, RunMeta};
//!
//! let target: Vec<Sample> = (0..50).map(|k| Sample::new(0.1 * k as f64, k as f64, 0.0, 10.0, 0.0)).collect();
//! let actual: Vec<Sample> = (0..50).map(|k| Sample::new(0.1 * k as f64, k as f64 + 0.3, 0.1, 10.0, 0.0)).collect();
//! let run = RunData::from_evaluation(
//!     RunMeta::named("straight", "paper", "sedan"),
//!     Trajectory::new(Timestamp::default(), target).unwrap(),
//!     Trajectory::new(Timestamp::default(), actual).unwrap(),
//!     &JudgementSettings::default(),
//! );
//! let svg = run_figure(&run, Format::Svg).unwrap();
//! assert!(svg.starts_with(b"<svg"));
//! ```
#![warn(missing_docs, clippy::unwrap_used, clippy::expect_used)]

mod axes;
mod capacity;
mod compare;
mod draw;
mod html;
mod merge_diagram;
mod run;
mod sensitivity;
mod spatiotemporal;
mod text;
mod traffic;
mod traffic_html;

pub use capacity::capacity_figure;
pub use compare::{boxplot_figure, comparison_figure};
pub use html::report_html;
pub use merge_diagram::merge_diagram;
pub use run::run_figure;
pub use sensitivity::{SensitivityLine, sensitivity_figure};
pub use spatiotemporal::{MAX_INSTANTS_PER_WINDOW, Window, default_windows, spatiotemporal_figure};
pub use traffic::{TrafficMerge, TrafficTrack, traffic_time_space};
pub use traffic_html::{Fact, TrafficReport, traffic_report_html};

use std::path::{Path, PathBuf};
use sttrack::judgement::{Deviation, JudgementSettings, evaluate};
use sttrack::metrics::Summary;
use sttrack::trajectory::Trajectory;
use thiserror::Error;

/// Curvature magnitude, 1/m, above which the target is taken to be in a curve (radius < 10 km).
pub const CURVE_CURVATURE_PER_M: f64 = 1e-4;

/// Why a figure or report could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The drawing backend failed (for example a font could not be laid out).
    #[error("drawing {figure}: {message}")]
    Draw {
        /// Which figure.
        figure: &'static str,
        /// The backend's message.
        message: String,
    },
    /// PNG encoding failed.
    #[error("encoding {figure} as PNG: {message}")]
    Encode {
        /// Which figure.
        figure: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// A comparison was asked for without runs.
    #[error("a comparison needs at least one run")]
    NoRuns,
    /// Writing a file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Output format of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Portable Network Graphics (RGB, 8 bit).
    Png,
    /// Scalable Vector Graphics.
    Svg,
}

impl Format {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Names and settings of a run, shown in titles, legends and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMeta {
    /// Scenario name (for example `paper-urban`).
    pub scenario: String,
    /// Controller name (for example `paper`, `dual-pid`); the legend label in comparisons.
    pub controller: String,
    /// Vehicle name.
    pub vehicle: String,
    /// Lead/lag class threshold, m (paper: 0.5).
    pub threshold_m: f64,
    /// Lateral class threshold, m.
    pub lateral_threshold_m: f64,
    /// Further settings shown as a table in the report, in the given order.
    pub settings: Vec<(String, String)>,
    /// The scenario file's text (for example `scenario.toml`), shown verbatim in the report.
    pub scenario_text: Option<String>,
    /// Legend label in comparisons (default: the controller, else the scenario).
    pub label: Option<String>,
}

impl RunMeta {
    /// Metadata with the given names and the paper's 0.5 m thresholds.
    pub fn named(scenario: &str, controller: &str, vehicle: &str) -> Self {
        let d = JudgementSettings::default();
        Self {
            scenario: scenario.to_owned(),
            controller: controller.to_owned(),
            vehicle: vehicle.to_owned(),
            threshold_m: d.threshold_m,
            lateral_threshold_m: d.lateral_threshold_m,
            settings: Vec::new(),
            scenario_text: None,
            label: None,
        }
    }

    /// The figure title: `scenario · controller NAME · vehicle NAME` (empty names left out).
    pub fn title(&self) -> String {
        let mut t = self.scenario.clone();
        if !self.controller.is_empty() {
            t.push_str(&format!(" · controller {}", self.controller));
        }
        if !self.vehicle.is_empty() {
            t.push_str(&format!(" · vehicle {}", self.vehicle));
        }
        t
    }
}

/// Everything drawn for one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunData {
    /// Names and settings.
    pub meta: RunMeta,
    /// The target trajectory.
    pub target: Trajectory,
    /// The actual (driven) trajectory.
    pub actual: Trajectory,
    /// One deviation per judged actual sample, times in seconds since the target's epoch.
    pub deviations: Vec<Deviation>,
    /// The summary of the deviations.
    pub summary: Summary,
    /// Curve stretches of the road as `(start, end)` times, s since the target's epoch
    /// (shaded in the time plots). [`RunData::new`] derives them with [`curve_stretches`].
    pub curves: Vec<(f64, f64)>,
}

impl RunData {
    /// Gathers a run; the curve stretches come from the target's curvature column
    /// ([`curve_stretches`] with [`CURVE_CURVATURE_PER_M`]).
    pub fn new(
        meta: RunMeta,
        target: Trajectory,
        actual: Trajectory,
        deviations: Vec<Deviation>,
        summary: Summary,
    ) -> Self {
        let curves = curve_stretches(&target, CURVE_CURVATURE_PER_M);
        Self {
            meta,
            target,
            actual,
            deviations,
            summary,
            curves,
        }
    }

    /// Judges `actual` against `target` with `settings` (thresholds copied into the metadata)
    /// and gathers the run.
    pub fn from_evaluation(
        mut meta: RunMeta,
        target: Trajectory,
        actual: Trajectory,
        settings: &JudgementSettings,
    ) -> Self {
        let ev = evaluate(&target, &actual, settings);
        let summary = Summary::from_deviations(&ev.deviations);
        meta.threshold_m = settings.threshold_m;
        meta.lateral_threshold_m = settings.lateral_threshold_m;
        Self::new(meta, target, actual, ev.deviations, summary)
    }

    /// Time origin of the plots, s since the target's epoch: the target's first sample.
    pub fn t0(&self) -> f64 {
        self.target.start()
    }

    /// Label of the run in comparisons: [`RunMeta::label`], else the controller, else the scenario.
    pub fn label(&self) -> String {
        if let Some(l) = &self.meta.label {
            l.clone()
        } else if self.meta.controller.is_empty() {
            self.meta.scenario.clone()
        } else {
            self.meta.controller.clone()
        }
    }
}

/// The time intervals `(start, end)` (s since the target's epoch) where the target's curvature
/// magnitude exceeds `min_curvature_per_m` (1/m). Empty when the target has no curvature
/// column. Each interval spans from the first to the last sample above the limit.
///
/// ```
/// use sttrack::time::Timestamp;
/// use sttrack::trajectory::{Sample, Trajectory};
/// let samples: Vec<Sample> = (0..6)
///     .map(|k| Sample { curvature: Some(if (2..4).contains(&k) { 0.01 } else { 0.0 }),
///                       ..Sample::new(k as f64, k as f64, 0.0, 1.0, 0.0) })
///     .collect();
/// let tr = Trajectory::new(Timestamp::default(), samples).unwrap();
/// assert_eq!(sttrack_plot::curve_stretches(&tr, 1e-4), vec![(2.0, 3.0)]);
/// ```
pub fn curve_stretches(target: &Trajectory, min_curvature_per_m: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for s in target.samples() {
        let curved = s.curvature.is_some_and(|k| k.abs() > min_curvature_per_m);
        match (curved, open) {
            (true, None) => open = Some((s.t, s.t)),
            (true, Some((a, _))) => open = Some((a, s.t)),
            (false, Some(iv)) => {
                out.push(iv);
                open = None;
            }
            (false, None) => {}
        }
    }
    if let Some(iv) = open {
        out.push(iv);
    }
    out
}

/// The figure files of one run, rendered in memory.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunFigures;

impl RunFigures {
    /// File names and bytes of the run's figures: `run.png`, `run.svg` (six panels) and
    /// `spatiotemporal.png`, `spatiotemporal.svg` (default windows).
    pub fn render(run: &RunData) -> Result<Vec<(String, Vec<u8>)>, PlotError> {
        Self::render_with_windows(run, &default_windows(run))
    }

    /// As [`RunFigures::render`] with the spatiotemporal diagram over `windows` (seconds since
    /// the target's first sample) instead of the default first 10 s and last 4 s.
    pub fn render_with_windows(
        run: &RunData,
        windows: &[Window],
    ) -> Result<Vec<(String, Vec<u8>)>, PlotError> {
        let mut files = Vec::with_capacity(4);
        for format in [Format::Png, Format::Svg] {
            files.push((
                format!("run.{}", format.extension()),
                run_figure(run, format)?,
            ));
            files.push((
                format!("spatiotemporal.{}", format.extension()),
                spatiotemporal_figure(run, windows, format)?,
            ));
        }
        files.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(files)
    }

    /// The six-panel figure alone, in one format.
    pub fn draw(run: &RunData, format: Format) -> Result<Vec<u8>, PlotError> {
        run_figure(run, format)
    }
}

/// Renders the comparison files of several runs: `compare.png`/`.svg` (errors over time
/// overlaid) and `boxplot.png`/`.svg` (one box per run and error).
pub fn render_comparison(runs: &[RunData]) -> Result<Vec<(String, Vec<u8>)>, PlotError> {
    let mut files = Vec::with_capacity(4);
    for format in [Format::Png, Format::Svg] {
        files.push((
            format!("boxplot.{}", format.extension()),
            boxplot_figure(runs, format)?,
        ));
        files.push((
            format!("compare.{}", format.extension()),
            comparison_figure(runs, format)?,
        ));
    }
    files.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(files)
}

fn write_files(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(name);
        std::fs::write(&path, bytes).map_err(|source| PlotError::Io {
            path: path.clone(),
            source,
        })?;
        out.push(path);
    }
    Ok(out)
}

/// Renders the run's figures ([`RunFigures::render`]) and the one-run `report.html`, then
/// writes them into `dir` (created if missing). Nothing is written if rendering fails.
/// Returns the written paths.
pub fn write_run_figures(dir: &Path, run: &RunData) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = RunFigures::render(run)?;
    files.push((
        "report.html".to_owned(),
        report_html(std::slice::from_ref(run)).into_bytes(),
    ));
    write_files(dir, &files)
}

/// Renders the comparison figures ([`render_comparison`]) and a `report.html` of all runs,
/// then writes them into `dir`. Nothing is written if rendering fails.
pub fn write_comparison(dir: &Path, runs: &[RunData]) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = render_comparison(runs)?;
    files.push(("report.html".to_owned(), report_html(runs).into_bytes()));
    write_files(dir, &files)
}

/// Writes [`report_html`] of `runs` to `path`.
pub fn write_report_html(path: &Path, runs: &[RunData]) -> Result<(), PlotError> {
    std::fs::write(path, report_html(runs)).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}
