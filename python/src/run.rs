//! `plan`, `simulate` (`Run`) and `evaluate` (`Evaluation`): the jobs of `sttrack plan`,
//! `sttrack simulate` and `sttrack evaluate`, with the same library calls.

use crate::convert::columns_dict;
use crate::errors;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sttrack::judgement::Deviation;
use sttrack_io::columns::{self, TrajectoryArrays, trajectory_from_arrays};
use sttrack_io::evaluation::{self, EvaluationReport};
use sttrack_io::output::StagedDir;
use sttrack_io::scenario::ScenarioSource;
use sttrack_io::simulation::{self, Loaded, Simulation};

/// The target of a scenario (built-in name or TOML file) with `key=value` overrides, as the
/// columns of `sttrack plan`'s CSV.
#[pyfunction]
pub fn plan<'py>(
    py: Python<'py>,
    scenario: String,
    sets: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let cols = py.detach(|| -> PyResult<_> {
        let err = |e| errors::scenario_in("plan", &e);
        let mut src = ScenarioSource::open(&scenario).map_err(err)?;
        src.set_all(&sets).map_err(err)?;
        let sc = src.parse().map_err(err)?;
        let (_, target) = sc.plan_target(src.base_dir()).map_err(err)?;
        Ok(columns::trajectory_columns(&target))
    })?;
    columns_dict(py, cols)
}

/// Reads a trajectory file (CSV, ROS 2 MCAP, CommonRoad obstacle) as `sttrack evaluate`
/// reads its inputs: `positions` `auto` (default), `enu` or `latlon`; `origin` the ENU origin
/// `(lat °, lon °, h m)` of latitude/longitude positions (default: the first row). Returns
/// the trajectory CSV columns with `t` absolute ([`columns::absolute_trajectory_columns`])
/// and the origin used, if positions were geodetic.
#[pyfunction]
#[pyo3(signature = (path, positions, origin, topic, obstacle))]
#[allow(clippy::type_complexity)]
pub fn read_trajectory<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    positions: Option<String>,
    origin: Option<(f64, f64, f64)>,
    topic: Option<String>,
    obstacle: Option<String>,
) -> PyResult<(Bound<'py, PyDict>, Option<(f64, f64, f64)>)> {
    use sttrack_io::trajectory_csv::{CsvOptions, GeoOrigin, PositionSource};
    let positions = match positions.as_deref() {
        None | Some("auto") => PositionSource::Auto,
        Some("enu") => PositionSource::Enu,
        Some("latlon") => PositionSource::Geodetic,
        Some(other) => {
            return Err(errors::EvaluationError::new_err(format!(
                "positions `{other}`: expected auto, enu or latlon"
            )));
        }
    };
    let csv = CsvOptions {
        positions,
        origin: origin.map(|(lat_deg, lon_deg, alt_m)| GeoOrigin {
            lat_deg,
            lon_deg,
            alt_m,
        }),
        ..CsvOptions::default()
    };
    let source = sttrack_io::trajectory_file::Source {
        topic: topic.as_deref(),
        obstacle: obstacle.as_deref(),
        obstacle_option: "obstacle",
        ..Default::default()
    };
    let (traj, used) = py
        .detach(|| sttrack_io::trajectory_file::read_trajectory_file(&path, &source, &csv))
        .map_err(|e| errors::evaluation(&e))?;
    let cols = columns::absolute_trajectory_columns(&traj);
    Ok((
        columns_dict(py, cols)?,
        used.map(|o| (o.lat_deg, o.lon_deg, o.alt_m)),
    ))
}

/// A finished closed-loop run (a diverged one too: see `status`).
#[pyclass(frozen, module = "sttrack._native")]
pub struct Run {
    loaded: Loaded,
    sim: Simulation,
}

/// Runs a scenario with a controller (a preset name, `None` for the scenario's own) and
/// `key=value` overrides, as `sttrack simulate`.
#[pyfunction]
#[pyo3(signature = (scenario, controller, sets))]
pub fn simulate(
    py: Python<'_>,
    scenario: String,
    controller: Option<String>,
    sets: Vec<String>,
) -> PyResult<Run> {
    py.detach(|| {
        let loaded = simulation::load(&scenario, controller.as_deref(), None, &sets)
            .map_err(|e| errors::scenario_in("simulate", &e))?;
        let sim = simulation::simulate(&loaded.name, &loaded.road, &loaded.target, &loaded.setup)
            .map_err(|e| errors::simulation(&e))?;
        Ok(Run { loaded, sim })
    })
}

#[pymethods]
impl Run {
    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.loaded.name
    }

    /// How the run ended (`completed`, or why it diverged).
    #[getter]
    fn status(&self) -> String {
        self.sim.run.status.to_string()
    }

    /// Whether the run completed.
    #[getter]
    fn completed(&self) -> bool {
        self.sim.run.status == sttrack::closed_loop::RunStatus::Completed
    }

    /// `summary.json` as text.
    fn summary_json(&self) -> String {
        evaluation::report_to_json(&self.sim.report)
    }

    /// `run.json` as text.
    fn run_json(&self) -> String {
        sttrack_io::run_dir::run_json(
            &self.loaded.name,
            &self.loaded.setup,
            &self.sim.run,
            self.loaded.target_heading.as_ref(),
        )
    }

    /// The columns of `target.csv`.
    fn target<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_dict(py, columns::trajectory_columns(&self.loaded.target))
    }

    /// The columns of `actual.csv`.
    fn actual<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_dict(py, columns::actual_columns(&self.sim.run))
    }

    /// The columns of `control.csv`.
    fn control<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_dict(py, columns::control_columns(&self.sim.run))
    }

    /// The columns of `errors.csv` (classes as codes, see `errors_columns`).
    fn errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        errors_dict(py, &self.sim.evaluation.deviations)
    }

    /// Writes the run directory of `sttrack simulate --no-plots` into `dir` (staged: all files
    /// or none).
    fn write(&self, py: Python<'_>, dir: std::path::PathBuf) -> PyResult<()> {
        py.detach(|| {
            let stage = StagedDir::new(&dir).map_err(|e| errors::output(&e))?;
            simulation::write_run_files(
                &stage,
                &self.loaded.name,
                &self.loaded.target,
                &self.loaded.setup,
                &self.sim,
            )
            .map_err(|e| errors::output(&e))?;
            stage.commit().map_err(|e| errors::output(&e))?;
            Ok(())
        })
    }
}

/// `errors.csv` as columns: floats, then `longitudinal_class` and `lateral_class` as uint8
/// codes into `LONGITUDINAL_CLASSES` / `LATERAL_CLASSES`.
fn errors_dict<'py>(py: Python<'py>, d: &[Deviation]) -> PyResult<Bound<'py, PyDict>> {
    let (cols, lon, lat) = py.detach(|| columns::errors_columns(d));
    let out = columns_dict(py, cols)?;
    out.set_item("longitudinal_class", lon.into_pyarray(py))?;
    out.set_item("lateral_class", lat.into_pyarray(py))?;
    Ok(out)
}

/// A judgement of an actual trajectory against a target.
#[pyclass(frozen, module = "sttrack._native")]
pub struct Evaluation {
    deviations: Vec<Deviation>,
    report: EvaluationReport,
}

#[pymethods]
impl Evaluation {
    /// `summary.json` as text.
    fn summary_json(&self) -> String {
        evaluation::report_to_json(&self.report)
    }

    /// The columns of `errors.csv` (classes as codes).
    fn errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        errors_dict(py, &self.deviations)
    }
}

/// The float64 column `key` of `d`, if present.
fn column<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<PyReadonlyArray1<'py, f64>>> {
    match d.get_item(key)? {
        Some(v) => Ok(Some(v.extract()?)),
        None => Ok(None),
    }
}

/// The columns of one trajectory (`t`, `x`, `y` required).
struct Cols<'py> {
    all: Vec<Option<PyReadonlyArray1<'py, f64>>>,
}

const NAMES: [&str; 8] = [
    "t",
    "x",
    "y",
    "v",
    "heading",
    "acceleration",
    "curvature",
    "s",
];

impl<'py> Cols<'py> {
    fn read(d: &Bound<'py, PyDict>, name: &str) -> PyResult<Self> {
        let all = NAMES
            .iter()
            .map(|k| column(d, k))
            .collect::<PyResult<Vec<_>>>()?;
        for k in ["t", "x", "y"] {
            if d.get_item(k)?.is_none() {
                return Err(errors::EvaluationError::new_err(format!(
                    "{name}: no `{k}` column (need t, x, y; v, heading, acceleration, curvature, s optional)"
                )));
            }
        }
        Ok(Self { all })
    }

    fn slices(&self) -> PyResult<Vec<Option<&[f64]>>> {
        self.all
            .iter()
            .map(|c| c.as_ref().map(|a| a.as_slice()).transpose())
            .collect::<Result<Vec<_>, _>>()
            .map_err(Into::into)
    }
}

fn arrays<'a>(s: &[Option<&'a [f64]>]) -> TrajectoryArrays<'a> {
    let get = |i: usize| s.get(i).copied().flatten();
    TrajectoryArrays {
        t: get(0).unwrap_or_default(),
        x: get(1).unwrap_or_default(),
        y: get(2).unwrap_or_default(),
        v: get(3),
        heading: get(4),
        acceleration: get(5),
        curvature: get(6),
        s: get(7),
    }
}

/// Judges `actual` against `target` (dicts of contiguous float64 arrays, the trajectory CSV
/// columns) with the lead/lag threshold `threshold_m`, as `sttrack evaluate`.
#[pyfunction]
#[pyo3(signature = (target, actual, threshold_m, target_name, actual_name))]
pub fn evaluate(
    py: Python<'_>,
    target: &Bound<'_, PyDict>,
    actual: &Bound<'_, PyDict>,
    threshold_m: f64,
    target_name: String,
    actual_name: String,
) -> PyResult<Evaluation> {
    let (tc, ac) = (
        Cols::read(target, &target_name)?,
        Cols::read(actual, &actual_name)?,
    );
    let (ts, as_) = (tc.slices()?, ac.slices()?);
    let (ta, aa) = (arrays(&ts), arrays(&as_));
    py.detach(|| {
        let settings =
            evaluation::judgement_settings(threshold_m).map_err(|e| errors::evaluation(&e))?;
        // the two trajectories are independent: build them at once, as `sttrack evaluate`
        // reads its two files at once
        let (t, a) = rayon::join(
            || trajectory_from_arrays(&ta, &target_name),
            || trajectory_from_arrays(&aa, &actual_name),
        );
        let t = t.map_err(|e| errors::evaluation(&e))?;
        let a = a.map_err(|e| errors::evaluation(&e))?;
        let (ev, report) = evaluation::judge(&t, &a, &settings, &target_name, &actual_name)
            .map_err(|e| errors::evaluation(&e))?;
        Ok(Evaluation {
            deviations: ev.deviations,
            report,
        })
    })
}
