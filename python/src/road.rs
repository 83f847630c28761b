//! `sttrack.load_road` and `Road`: a road alignment, vectorised over numpy arrays.

use crate::errors;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::scenario::{Origin, ScenarioError, ScenarioSource};

/// A float64 numpy array handed to Python.
type Array<'py> = Bound<'py, PyArray1<f64>>;

/// A road alignment (stations in metres, ENU positions, heading rad CCW from east, curvature
/// 1/m positive left).
#[pyclass(frozen, module = "sttrack._native")]
pub struct Road {
    inner: Alignment,
}

/// Reads a road file as `sttrack plan --road FILE` does (same messages), with `[road]` scenario
/// keys as options (`format`, `road`, `lane`, `route`, `from_station`, `to_station`): Python
/// values (an id as `"40"` or `40`, a route as a list, a station as a number or text with a
/// unit such as `"5km"`). A bad option raises `ScenarioError` naming it as the Python argument
/// (`load_road(lane='left'): ...`).
#[pyfunction]
#[pyo3(signature = (path, opts))]
pub fn load_road(
    py: Python<'_>,
    path: std::path::PathBuf,
    opts: Vec<(String, Bound<'_, PyAny>)>,
) -> PyResult<Road> {
    let typed = opts
        .iter()
        .map(|(k, v)| Ok((k.clone(), v.repr()?.to_string(), to_toml(k, v)?)))
        .collect::<PyResult<Vec<_>>>()?;
    py.detach(|| {
        let mut src = ScenarioSource::from_text("", "sttrack.load_road", Origin::CommandLine)
            .map_err(|e| errors::scenario(&e))?;
        let abs = std::path::absolute(&path).unwrap_or(path);
        src.set_typed(
            "road.file",
            toml::Value::String(abs.to_string_lossy().into_owned()),
        )
        .map_err(|e| errors::scenario(&e))?;
        for (k, shown, v) in typed {
            let bad = |e: ScenarioError| {
                errors::ScenarioError::new_err(format!(
                    "load_road({k}={shown}): {}",
                    option_message(&e)
                ))
            };
            src.set_typed(&format!("road.{k}"), v).map_err(bad)?;
            // parsed after each option, so that a bad value is named by its own argument
            src.parse().map_err(bad)?;
        }
        let sc = src.parse().map_err(|e| errors::scenario(&e))?;
        let inner = sc.load_road(None).map_err(|e| errors::road(&e))?;
        Ok(Road { inner })
    })
}

/// What the scenario's parser said about one option, without the scenario's name and the
/// override's key (the Python message names the argument instead).
fn option_message(e: &ScenarioError) -> String {
    match e {
        ScenarioError::Parse { message, .. }
        | ScenarioError::UnknownKey { message, .. }
        | ScenarioError::BadSet { message, .. } => message.clone(),
        other => sttrack_io::one_line(other),
    }
}

/// A `load_road` option as a TOML value: a bool, an integer, a float, a string, or a list or
/// tuple of those (a route); anything else is a `TypeError` naming the argument.
fn to_toml(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyTypeError::new_err(format!("load_road({key}=...): integer out of range"))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        return v
            .try_iter()?
            .map(|item| to_toml(key, &item?))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    Err(PyTypeError::new_err(format!(
        "load_road({key}=...): expected a number, a string or a list, got {}",
        v.get_type().name()?
    )))
}

#[pymethods]
impl Road {
    /// Length, m.
    #[getter]
    fn length(&self) -> f64 {
        self.inner.length()
    }

    /// Station of the start, m.
    #[getter]
    fn start_station(&self) -> f64 {
        self.inner.start_station()
    }

    /// Station of the end, m.
    #[getter]
    fn end_station(&self) -> f64 {
        self.inner.end_station()
    }

    /// `(x, y, heading, curvature)` arrays at the stations `s`; a station that is NaN or
    /// outside the road raises `ValueError` naming it and the road's stations (with its index
    /// `s[i]` unless `scalar`: the Python caller passed one number).
    fn pose_at<'py>(
        &self,
        py: Python<'py>,
        s: PyReadonlyArray1<'py, f64>,
        scalar: bool,
    ) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
        let s = s.as_slice()?;
        let (mut x, mut y, mut h, mut k) = (
            Vec::with_capacity(s.len()),
            Vec::with_capacity(s.len()),
            Vec::with_capacity(s.len()),
            Vec::with_capacity(s.len()),
        );
        py.detach(|| {
            for (i, &st) in s.iter().enumerate() {
                let p = self.inner.checked_pose_at(st).map_err(|e| {
                    PyValueError::new_err(if scalar {
                        e.to_string()
                    } else {
                        format!("s[{i}]: {e}")
                    })
                })?;
                x.push(p.x);
                y.push(p.y);
                h.push(p.heading);
                k.push(p.curvature);
            }
            Ok::<_, PyErr>(())
        })?;
        Ok((
            x.into_pyarray(py),
            y.into_pyarray(py),
            h.into_pyarray(py),
            k.into_pyarray(py),
        ))
    }

    /// `(station, offset)` arrays of the points `(x, y)` projected onto the road (offset m,
    /// left positive); NaN where a point has no foot point.
    fn project<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        y: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Array<'py>, Array<'py>)> {
        let (x, y) = (x.as_slice()?, y.as_slice()?);
        if x.len() != y.len() {
            return Err(PyValueError::new_err(format!(
                "x has {} values, y has {}",
                x.len(),
                y.len()
            )));
        }
        let (s, o): (Vec<f64>, Vec<f64>) = py.detach(|| {
            x.iter()
                .zip(y)
                .map(|(&px, &py_)| {
                    self.inner
                        .project(px, py_, None)
                        .map_or((f64::NAN, f64::NAN), |p| (p.pose.s, p.offset))
                })
                .unzip()
        });
        Ok((s.into_pyarray(py), o.into_pyarray(py)))
    }

    /// The stakeout stations of `step` (m) with their poses: `{station, x, y, heading,
    /// curvature}` arrays (full precision; `sttrack alignment stakeout` prints them rounded).
    fn stakeout<'py>(&self, py: Python<'py>, step: f64) -> PyResult<Bound<'py, PyDict>> {
        let stations = sttrack_io::road::checked_stakeout_stations(&self.inner, step)
            .map_err(|e| errors::road(&e))?;
        let mut cols: sttrack_io::columns::Columns = ["x", "y", "heading", "curvature"]
            .iter()
            .map(|n| (n.to_string(), Vec::with_capacity(stations.len())))
            .collect();
        for &st in &stations {
            let p = self.inner.pose_at(st);
            for (c, v) in cols.iter_mut().zip([p.x, p.y, p.heading, p.curvature]) {
                c.1.push(v);
            }
        }
        cols.insert(0, ("station".into(), stations));
        crate::convert::columns_dict(py, cols)
    }

    fn __repr__(&self) -> String {
        format!(
            "Road(stations {:.3}..{:.3} m, length {:.3} m)",
            self.inner.start_station(),
            self.inner.end_station(),
            self.inner.length()
        )
    }
}
