//! Tables to Python: named columns as a dict of numpy arrays (each `Vec` moved into its array,
//! no copy).

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sttrack_io::columns::Columns;

/// `{name: numpy.ndarray[float64]}` in column order (dicts keep insertion order).
pub fn columns_dict<'py>(py: Python<'py>, cols: Columns) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in cols {
        d.set_item(name, values.into_pyarray(py))?;
    }
    Ok(d)
}
