//! `run_batch`: many runs of one scenario in one call, the GIL released for all of them. A
//! sweep's task is one batch, so the Python side pays its overhead once per batch.

use crate::convert::{json_to_py, real_arg, seed_arg, sim_err, steps_arg, to_py_err};
use crate::scenario_py::{resolve_scenario, OverrideArgs, Scenario};
use crate::ScenarioError;
use heavyhaul::sim::RunSpec;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The keys a run of a batch may set (the arguments of `heavyhaul.run`).
const RUN_KEYS: [&str; 6] = ["controller", "condition", "rho", "seed", "steps", "solver"];

/// Runs each of `runs` (dicts of `heavyhaul.run`'s override arguments) on `scenario`, one after
/// the other on this thread, and returns their metrics (each exactly metrics.json's content).
///
/// Every run is checked before the first starts. The followers of a step decide on this
/// thread (a sweep gives each worker process one core), and solve times are not recorded, so
/// the metrics equal `heavyhaul.run`'s for the same arguments.
#[pyfunction]
pub fn run_batch(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    runs: &Bound<'_, PyList>,
) -> PyResult<Py<PyAny>> {
    let scenario = resolve_scenario(scenario)?;
    let mut specs = Vec::with_capacity(runs.len());
    for (at, item) in runs.iter().enumerate() {
        let in_batch = |e: PyErr| {
            let msg = e.value(py).to_string();
            ScenarioError::new_err(format!("run {at} of the batch: {msg}"))
        };
        let run = item.cast::<PyDict>().map_err(|_| {
            in_batch(ScenarioError::new_err(format!(
                "expected a dict of {}",
                RUN_KEYS.join(", ")
            )))
        })?;
        let mut spec = batch_run_spec(&scenario, run).map_err(in_batch)?;
        spec.parallel_followers = false;
        specs.push(spec);
    }
    let s = &scenario.inner;
    let metrics = py
        .detach(|| {
            specs
                .iter()
                .map(|spec| run_metrics(s, *spec))
                .collect::<heavyhaul::error::Result<Vec<_>>>()
        })
        .map_err(to_py_err)?;
    let list = PyList::empty(py);
    for m in &metrics {
        list.append(json_to_py(py, &serde_json::to_value(m).map_err(sim_err)?)?)?;
    }
    Ok(list.into_any().unbind())
}

/// One run's scenario and checked specification from its dict.
fn batch_run_spec(scenario: &Scenario, run: &Bound<'_, PyDict>) -> PyResult<RunSpec> {
    for key in run.keys() {
        let key: String = key.extract()?;
        if !RUN_KEYS.contains(&key.as_str()) {
            return Err(ScenarioError::new_err(format!(
                "unknown key `{key}`; allowed: {}",
                RUN_KEYS.join(", ")
            )));
        }
    }
    let text = |k: &str| -> PyResult<Option<String>> {
        run.get_item(k)?
            .filter(|v| !v.is_none())
            .map(|v| v.extract())
            .transpose()
    };
    let number = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        Ok(run.get_item(k)?.filter(|v| !v.is_none()))
    };
    let (controller, condition, solver) =
        (text("controller")?, text("condition")?, text("solver")?);
    let args = OverrideArgs {
        controller: controller.as_deref(),
        condition: condition.as_deref(),
        solver: solver.as_deref(),
        rho: real_arg("rho", number("rho")?.as_ref())?,
        seed: seed_arg(number("seed")?.as_ref())?,
        steps: steps_arg(number("steps")?.as_ref())?,
    };
    let mut spec = args
        .over(scenario.overrides)?
        .run_spec(&scenario.inner)
        .map_err(|e| to_py_err(e.into()))?;
    spec.record_timing = false;
    Ok(spec)
}

fn run_metrics(
    s: &heavyhaul::scenario::Scenario,
    spec: RunSpec,
) -> heavyhaul::error::Result<heavyhaul::metrics::Metrics> {
    let result = heavyhaul::sim::run(s, spec)?;
    Ok(heavyhaul::metrics::compute(
        &result,
        s.metrics.steady_state_start_s,
    ))
}
