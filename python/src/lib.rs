//! The native part of the `sttrack` Python package: a thin layer over the `sttrack` and
//! `sttrack_io` crates (the same library calls as the `sttrack` binary), handing tables over
//! as numpy arrays (Rust vectors moved into numpy, no copy) and errors over as
//! `sttrack.SttrackError` subclasses carrying the binary's one-line messages. The Python
//! modules in `python/sttrack/` turn the arrays into pandas DataFrames.

mod convert;
mod errors;
mod road;
mod run;
mod sweep;

use pyo3::prelude::*;

/// The allocator of the extension's Rust code: mimalloc keeps the memory a call freed and
/// hands it to the next one, where the system allocator returns large blocks to the kernel
/// and every call pays page faults on fresh pages again (the 10⁶-sample `evaluate` builds and
/// drops about 400 MB). The arrays handed to numpy are freed through it too (rust-numpy drops
/// the Rust vector).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The extension module `sttrack._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<road::Road>()?;
    m.add_class::<run::Run>()?;
    m.add_class::<run::Evaluation>()?;
    m.add_class::<sweep::SweepPlan>()?;
    m.add_function(wrap_pyfunction!(road::load_road, m)?)?;
    m.add_function(wrap_pyfunction!(run::plan, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(run::read_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(parse_length, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// A length with a unit suffix (`0.5m`, `50cm`, `1.5km`; a bare number is metres) in metres,
/// by the parser of scenario files and the command line.
#[pyfunction]
fn parse_length(text: &str) -> PyResult<f64> {
    sttrack_io::scenario::parse_quantity(text, sttrack_io::scenario::LENGTH_UNITS, "length")
        .map_err(errors::EvaluationError::new_err)
}
