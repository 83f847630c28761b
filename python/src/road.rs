//! `sttrack.load_road` and `Road`: a road alignment, vectorised over numpy arrays.

use crate::errors;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sttrack::road::{Alignment, ReferencePath};
use sttrack_io::scenario::{Origin, ScenarioSource};

/// A float64 numpy array handed to Python.
type Array<'py> = Bound<'py, PyArray1<f64>>;

/// A road alignment (stations in metres, ENU positions, heading rad CCW from east, curvature
/// 1/m positive left).
#[pyclass(frozen, module = "sttrack._native")]
pub struct Road {
    inner: Alignment,
}

/// Reads a road file as `sttrack plan --road FILE` does (same messages), with `[road]` scenario keys as options (`format`, `road`, `lane`,
/// `route`, `from_station`, `to_station`; values as on the command line, e.g. `"5km"`).
#[pyfunction]
#[pyo3(signature = (path, opts))]
pub fn load_road(
    py: Python<'_>,
    path: std::path::PathBuf,
    opts: Vec<(String, String)>,
) -> PyResult<Road> {
    py.detach(|| {
        let mut src = ScenarioSource::from_text("", "command line", Origin::CommandLine)
            .map_err(|e| errors::scenario(&e))?;
        let abs = std::path::absolute(&path).unwrap_or(path);
        src.set_typed(
            "road.file",
            toml::Value::String(abs.to_string_lossy().into_owned()),
        )
        .map_err(|e| errors::scenario(&e))?;
        for (k, v) in &opts {
            src.set(&format!("road.{k}"), v)
                .map_err(|e| errors::scenario(&e))?;
        }
        let sc = src.parse().map_err(|e| errors::scenario(&e))?;
        let inner = sc.load_road(None).map_err(|e| errors::road(&e))?;
        Ok(Road { inner })
    })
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

    /// `(x, y, heading, curvature)` arrays at the stations `s` (clamped to the road).
    fn pose_at<'py>(
        &self,
        py: Python<'py>,
        s: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
        let s = s.as_slice()?;
        let (mut x, mut y, mut h, mut k) = (
            Vec::with_capacity(s.len()),
            Vec::with_capacity(s.len()),
            Vec::with_capacity(s.len()),
            Vec::with_capacity(s.len()),
        );
        py.detach(|| {
            for &st in s {
                let p = self.inner.pose_at(st);
                x.push(p.x);
                y.push(p.y);
                h.push(p.heading);
                k.push(p.curvature);
            }
        });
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
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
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
