//! `heavyhaul._heavyhaul`: the Rust side of the Python package. A thin layer: every function
//! converts its arguments, calls the library with the GIL released, and converts the result.
//! No simulation logic lives here (the ALTRIOS core / py split).

mod batch_py;
mod convert;
mod loop_py;
mod risk_py;
mod run_py;
mod scenario_py;

use pyo3::prelude::*;

pyo3::create_exception!(
    _heavyhaul,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario, track or argument that heavyhaul cannot use; the message names the file, the key, the value and what is allowed."
);

pyo3::create_exception!(
    _heavyhaul,
    SimulationError,
    pyo3::exceptions::PyRuntimeError,
    "A run that could not be carried out (for example an i/o failure)."
);

#[pymodule]
fn _heavyhaul(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario_py::Scenario>()?;
    m.add_class::<run_py::Run>()?;
    m.add_class::<loop_py::ClosedLoop>()?;
    m.add_function(wrap_pyfunction!(run_py::run, m)?)?;
    m.add_function(wrap_pyfunction!(batch_py::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_py::adhesion, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_py::check, m)?)?;
    m.add_function(wrap_pyfunction!(risk_py::risk, m)?)?;
    m.add_function(wrap_pyfunction!(risk_py::merge_risk, m)?)?;
    Ok(())
}
