//! The exception hierarchy: `SttrackError` and one subclass per kind of failure, each carrying
//! the one-line message `sttrack` prints after `error: ` ([`sttrack_io::one_line`]).

use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(sttrack, SttrackError, PyException, "Any sttrack failure.");
pyo3::create_exception!(
    sttrack,
    ScenarioError,
    SttrackError,
    "A scenario, a setting or a key=value override is invalid."
);
pyo3::create_exception!(
    sttrack,
    RoadError,
    SttrackError,
    "A road file could not be read."
);
pyo3::create_exception!(
    sttrack,
    EvaluationError,
    SttrackError,
    "Trajectories could not be judged (bad columns, no time overlap, bad threshold)."
);
pyo3::create_exception!(
    sttrack,
    SimulationError,
    SttrackError,
    "A closed-loop run could not start."
);
pyo3::create_exception!(
    sttrack,
    SweepError,
    SttrackError,
    "A sweep's scenario, grid or shard is invalid."
);
pyo3::create_exception!(
    sttrack,
    OutputError,
    SttrackError,
    "Output files could not be written."
);

/// Adds the exception types to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SttrackError", py.get_type::<SttrackError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RoadError", py.get_type::<RoadError>())?;
    m.add("EvaluationError", py.get_type::<EvaluationError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("SweepError", py.get_type::<SweepError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    Ok(())
}

/// The one-line message of an error and its causes.
fn message(e: &(dyn std::error::Error + 'static)) -> String {
    sttrack_io::one_line(e)
}

/// A scenario or settings failure as `ScenarioError`.
pub fn scenario(e: &(dyn std::error::Error + 'static)) -> PyErr {
    ScenarioError::new_err(message(e))
}

/// The one-line message of a scenario failure of the Python function `function`, with the
/// command line's `--set` named as that function's `set=` argument.
pub fn scenario_message(function: &str, e: &sttrack_io::scenario::ScenarioError) -> String {
    use sttrack_io::scenario::ScenarioError as E;
    match e {
        E::BadSet { arg, message } => format!("{function}(set=...): `{arg}`: {message}"),
        E::UnknownKey { file, key, message } => {
            format!("{file}: {function}(set=...): `{key}`: unknown key ({message})")
        }
        other => sttrack_io::one_line(other),
    }
}

/// A scenario failure of the Python function `function` as `ScenarioError`
/// ([`scenario_message`]).
pub fn scenario_in(function: &str, e: &sttrack_io::scenario::ScenarioError) -> PyErr {
    ScenarioError::new_err(scenario_message(function, e))
}

/// A sweep set-up failure of `sttrack.sweep` as `SweepError`, naming its Python arguments
/// (`grid=`, `shard=`, `set=`) where the command line's message names `--grid`, `--shard`
/// and `--set`.
pub fn sweep_setup(e: &sttrack_io::sweep::SweepError) -> PyErr {
    use sttrack_io::sweep::SweepError as E;
    SweepError::new_err(match e {
        E::Scenario(s) => scenario_message("sweep", s),
        E::SyntheticSet => {
            "sweep(set=...): synthetic-offsets takes its parameters from grid= only".to_string()
        }
        E::Grid(g) => format!("sweep(grid=...): {g}"),
        E::Shard(g) => format!("sweep(shard=...): {g}"),
        other => message(other),
    })
}

/// A road failure as `RoadError`.
pub fn road(e: &(dyn std::error::Error + 'static)) -> PyErr {
    RoadError::new_err(message(e))
}

/// A judgement failure as `EvaluationError`.
pub fn evaluation(e: &(dyn std::error::Error + 'static)) -> PyErr {
    EvaluationError::new_err(message(e))
}

/// A run that could not start as `SimulationError`.
pub fn simulation(e: &(dyn std::error::Error + 'static)) -> PyErr {
    SimulationError::new_err(message(e))
}

/// A sweep set-up failure as `SweepError`.
pub fn sweep(e: &(dyn std::error::Error + 'static)) -> PyErr {
    SweepError::new_err(message(e))
}

/// A write failure as `OutputError`.
pub fn output(e: &(dyn std::error::Error + 'static)) -> PyErr {
    OutputError::new_err(message(e))
}
