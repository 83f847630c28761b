//! `SweepPlan`: a sweep set up as `sttrack sweep` sets it up, whose cases run here (on worker
//! threads) or in other processes (the Python layer sends chunks of case indices to Ray tasks,
//! each of which opens the same plan), and whose rows become the `results.csv` table.

use crate::errors;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyList;
use sttrack_io::results::{self, Column, Row};
use sttrack_io::sweep::Sweep;

/// A case's result as handed to Python: `(index, metrics, None)` or `(index, None, error)`.
type PyRow = (usize, Option<Vec<f64>>, Option<String>);

/// A sweep of a scenario over a grid (the `--grid` text of `sttrack sweep`), with fixed
/// `key=value` overrides and an optional shard `i/n`.
#[pyclass(frozen, module = "sttrack._native")]
pub struct SweepPlan {
    sweep: Sweep,
}

#[pymethods]
impl SweepPlan {
    #[new]
    #[pyo3(signature = (scenario, grid, sets, shard))]
    fn new(
        py: Python<'_>,
        scenario: String,
        grid: String,
        sets: Vec<String>,
        shard: Option<String>,
    ) -> PyResult<Self> {
        py.detach(|| {
            Sweep::prepare(&scenario, &sets, &grid, shard.as_deref())
                .map(|sweep| Self { sweep })
                .map_err(|e| errors::sweep_setup(&e))
        })
    }

    /// The grid indices of the shard's cases, in order.
    fn indices(&self) -> Vec<usize> {
        self.sweep.cases().iter().map(|c| c.index).collect()
    }

    /// Number of cases in the full grid.
    #[getter]
    fn grid_len(&self) -> usize {
        self.sweep.grid.len()
    }

    /// The metric names, in row order.
    #[getter]
    fn metrics(&self) -> Vec<String> {
        self.sweep.manifest.metrics.clone()
    }

    /// `sweep.json` as `sttrack sweep` writes it.
    fn manifest_json(&self) -> String {
        self.sweep.manifest.to_json()
    }

    /// Runs the cases `indices` on `threads` worker threads (0: one per core); one
    /// `(index, metrics, error)` tuple per case, in index order.
    fn run(&self, py: Python<'_>, indices: Vec<usize>, threads: usize) -> PyResult<Vec<PyRow>> {
        let rows = py
            .detach(|| self.sweep.run_indices(&indices, threads))
            .map_err(|e| errors::sweep(&e))?;
        Ok(rows
            .into_iter()
            .map(|r| match r.result {
                Ok(m) => (r.case.index, Some(m), None),
                Err(e) => (r.case.index, None, Some(e)),
            })
            .collect())
    }

    /// The `results.csv` table of `rows` (from `run`, any order): `[(name, values)]` in column
    /// order, rows in case order; integer columns as int64 arrays, `case_seed` uint64, floats
    /// float64 (NaN where missing), booleans as bool arrays, text as lists (`None` where
    /// missing).
    fn table<'py>(&self, py: Python<'py>, rows: Vec<PyRow>) -> PyResult<Bound<'py, PyList>> {
        let mut full: Vec<Row> = Vec::with_capacity(rows.len());
        for (index, metrics, error) in rows {
            let result = match (metrics, error) {
                (Some(m), None) => Ok(m),
                (_, Some(e)) => Err(e),
                (None, None) => Err(String::new()),
            };
            let row = self.sweep.row(index, result).ok_or_else(|| {
                errors::SweepError::new_err(format!("case {index} is not in the grid"))
            })?;
            full.push(row);
        }
        full.sort_by_key(|r| r.case.index);
        if let Some(w) = full.windows(2).find(|w| w[0].case.index == w[1].case.index) {
            return Err(errors::SweepError::new_err(format!(
                "case {} given twice",
                w[0].case.index
            )));
        }
        let refs: Vec<&Row> = full.iter().collect();
        let out = PyList::empty(py);
        for (name, col) in results::table(&self.sweep.grid, &self.sweep.manifest.metrics, &refs) {
            let values: Bound<'py, PyAny> = match col {
                Column::Int(v) if v.iter().all(Option::is_some) => v
                    .into_iter()
                    .flatten()
                    .collect::<Vec<i64>>()
                    .into_pyarray(py)
                    .into_any(),
                Column::Int(v) => v.into_pyobject(py)?.into_any(),
                Column::UInt(v) => v.into_pyarray(py).into_any(),
                Column::Float(v) => v
                    .into_iter()
                    .map(|x| x.unwrap_or(f64::NAN))
                    .collect::<Vec<f64>>()
                    .into_pyarray(py)
                    .into_any(),
                Column::Bool(v) => v.into_pyobject(py)?.into_any(),
                Column::Str(v) => v.into_pyobject(py)?.into_any(),
            };
            out.append((name, values))?;
        }
        Ok(out)
    }
}
