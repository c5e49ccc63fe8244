//! `heavyhaul.ClosedLoop`: the closed loop stepped from Python, one control step at a time.

use crate::convert::{json_to_py, real_arg, seed_arg, sim_err, steps_arg, to_py_err};
use crate::run_py::{run_spec, Run};
use crate::scenario_py::OverrideArgs;
use crate::SimulationError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A closed-loop run driven by the caller: `step()` advances every train by one control step
/// and returns that step's records; `finish()` gives the `Run` (also of a run stopped early).
#[pyclass(module = "heavyhaul._heavyhaul", unsendable)]
pub struct ClosedLoop {
    inner: Option<heavyhaul::sim::ClosedLoop>,
    window_start_s: f64,
}

#[pymethods]
impl ClosedLoop {
    #[new]
    #[pyo3(signature = (scenario, controller=None, condition=None, rho=None, seed=None, steps=None, solver=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        controller: Option<&str>,
        condition: Option<&str>,
        rho: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
        solver: Option<&str>,
    ) -> PyResult<Self> {
        let args = OverrideArgs {
            condition,
            rho: real_arg("rho", rho)?,
            seed: seed_arg(seed)?,
            controller,
            solver,
            steps: steps_arg(steps)?,
        };
        let (scenario, spec) = run_spec(scenario, &args, false)?;
        let window_start_s = scenario.metrics.steady_state_start_s;
        let inner = py
            .detach(|| heavyhaul::sim::ClosedLoop::new(&scenario, spec))
            .map_err(to_py_err)?;
        Ok(ClosedLoop {
            inner: Some(inner),
            window_start_s,
        })
    }

    /// Advances one control step: a dict with `step`, `time_s`, `rows` (one dict per train,
    /// leader first, with timeseries.csv's columns) and `events`.
    fn step<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.running()?;
        let record = inner.step().map_err(to_py_err)?;
        let out = PyDict::new(py);
        out.set_item("step", record.step)?;
        out.set_item("time_s", record.time_s)?;
        out.set_item("string_infeasible", record.string_infeasible)?;
        let rows = serde_json::to_value(record.rows).map_err(sim_err)?;
        out.set_item("rows", json_to_py(py, &rows)?)?;
        let events = serde_json::to_value(record.events).map_err(sim_err)?;
        out.set_item("events", json_to_py(py, &events)?)?;
        Ok(out)
    }

    /// True when every step of the run is done.
    #[getter]
    fn done(&self) -> bool {
        self.inner.as_ref().is_none_or(|l| l.is_done())
    }

    /// The number of steps done so far.
    #[getter]
    fn steps_done(&self) -> usize {
        self.inner.as_ref().map_or(0, |l| l.current_step())
    }

    /// Ends the run and gives its `Run` (metrics over the steps done).
    fn finish(&mut self) -> PyResult<Run> {
        let inner = self
            .inner
            .take()
            .ok_or_else(|| SimulationError::new_err("this loop is already finished"))?;
        Run::from_result(inner.finish(), self.window_start_s)
    }
}

impl ClosedLoop {
    fn running(&mut self) -> PyResult<&mut heavyhaul::sim::ClosedLoop> {
        self.inner
            .as_mut()
            .ok_or_else(|| SimulationError::new_err("this loop is already finished"))
    }
}
