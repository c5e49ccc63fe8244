//! `heavyhaul.run`: one closed-loop run, its metrics, time series and events.

use crate::convert::{json_to_py, real_arg, seed_arg, sim_err, steps_arg, to_py_err};
use crate::scenario_py::{resolve_scenario, OverrideArgs};
use heavyhaul::sim::record::Row;
use heavyhaul::sim::RunSpec;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// A finished run: `metrics` (the content of metrics.json), `timeseries` (one NumPy array per
/// timeseries.csv column), `events` (one dict per logged event).
#[pyclass(module = "heavyhaul._heavyhaul", frozen)]
pub struct Run {
    metrics: Value,
    events: Value,
    rows: Vec<Row>,
}

#[pymethods]
impl Run {
    /// The metrics, exactly as metrics.json holds them.
    #[getter]
    fn metrics(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_py(py, &self.metrics)
    }

    /// One NumPy array per timeseries.csv column, all of the same length (one row per train per
    /// step). Text columns are arrays of `str`.
    #[getter]
    fn timeseries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns(py, &self.rows)
    }

    /// The logged events (faults, fallbacks, mode changes), in order.
    #[getter]
    fn events(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_py(py, &self.events)
    }

    /// The time series as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("pandas")?
            .getattr("DataFrame")?
            .call1((columns(py, &self.rows)?,))
    }

    /// The time series as a polars DataFrame (needs polars).
    fn to_polars<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("polars")?
            .getattr("DataFrame")?
            .call1((columns(py, &self.rows)?,))
    }

    fn __repr__(&self) -> String {
        let get = |k: &str| {
            self.metrics
                .get(k)
                .map(|v| v.to_string())
                .unwrap_or_default()
        };
        format!(
            "Run(controller={}, condition={}, rho={}, seed={}, rows={})",
            get("controller"),
            get("condition"),
            get("rho"),
            get("seed"),
            self.rows.len()
        )
    }
}

impl Run {
    pub fn from_result(result: heavyhaul::sim::RunResult, window_start_s: f64) -> PyResult<Self> {
        let metrics = heavyhaul::metrics::compute(&result, window_start_s);
        Ok(Run {
            metrics: serde_json::to_value(&metrics).map_err(sim_err)?,
            events: serde_json::to_value(&result.events).map_err(sim_err)?,
            rows: result.rows,
        })
    }
}

/// The rows as columns, in timeseries.csv's order, with its column names.
fn columns<'py>(py: Python<'py>, rows: &[Row]) -> PyResult<Bound<'py, PyDict>> {
    let records: Vec<Value> = rows
        .iter()
        .map(serde_json::to_value)
        .collect::<Result<_, _>>()
        .map_err(sim_err)?;
    let names = match rows.first() {
        Some(row) => csv_header(row)?,
        None => Vec::new(),
    };
    let numpy = py.import("numpy")?;
    let out = PyDict::new(py);
    for name in &names {
        let cells = records.iter().map(|r| &r[name.as_str()]);
        out.set_item(name, column(py, &numpy, cells)?)?;
    }
    Ok(out)
}

/// The column names timeseries.csv gives a row, in its order.
fn csv_header(row: &Row) -> PyResult<Vec<String>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(row).map_err(sim_err)?;
    let bytes = w.into_inner().map_err(|e| sim_err(e.into_error()))?;
    let text = String::from_utf8_lossy(&bytes);
    Ok(text
        .lines()
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_string)
        .collect())
}

/// One column as a NumPy array of the column's type: float64, int64, bool or str.
fn column<'a, 'py>(
    py: Python<'py>,
    numpy: &Bound<'py, PyModule>,
    cells: impl Iterator<Item = &'a Value> + Clone,
) -> PyResult<Bound<'py, PyAny>> {
    let first = cells.clone().next();
    // A column the CSV leaves empty on every row (the multi-mass coupler columns of a rigid
    // run): strings, as the CSV reads.
    if first.is_some_and(Value::is_null) && cells.clone().all(Value::is_null) {
        let list = PyList::new(py, cells.map(|_| ""))?;
        return numpy.getattr("array")?.call1((list, "str"));
    }
    Ok(match first {
        Some(Value::Bool(_)) => {
            let v: Vec<bool> = cells.map(|c| c.as_bool().unwrap_or(false)).collect();
            v.into_pyarray(py).into_any()
        }
        Some(Value::Number(n)) if n.is_u64() || n.is_i64() => {
            let v: Vec<i64> = cells.map(|c| c.as_i64().unwrap_or(0)).collect();
            v.into_pyarray(py).into_any()
        }
        Some(Value::String(_)) => {
            let list = PyList::new(py, cells.map(|c| c.as_str().unwrap_or("")))?;
            numpy.getattr("array")?.call1((list, "str"))?
        }
        _ => {
            let v: Vec<f64> = cells.map(|c| c.as_f64().unwrap_or(f64::NAN)).collect();
            v.into_pyarray(py).into_any()
        }
    })
}

/// Runs one closed-loop simulation (the GIL is released while it runs).
///
/// `scenario` is a `Scenario` or a path to a scenario file. The other arguments override the
/// scenario's values (and its `with_overrides`), as the command line's options do; the
/// controller defaults to Tube-MPC.
#[pyfunction]
#[pyo3(signature = (scenario, controller=None, condition=None, rho=None, seed=None, steps=None, solver=None, record_timing=false))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    controller: Option<&str>,
    condition: Option<&str>,
    rho: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    steps: Option<&Bound<'_, PyAny>>,
    solver: Option<&str>,
    record_timing: bool,
) -> PyResult<Run> {
    let args = OverrideArgs {
        condition,
        rho: real_arg("rho", rho)?,
        seed: seed_arg(seed)?,
        controller,
        solver,
        steps: steps_arg(steps)?,
    };
    let (scenario, spec) = run_spec(scenario, &args, record_timing)?;
    let window = scenario.metrics.steady_state_start_s;
    let result = py
        .detach(|| heavyhaul::sim::run(&scenario, spec))
        .map_err(to_py_err)?;
    Run::from_result(result, window)
}

/// The scenario and the checked run specification of a call.
pub fn run_spec(
    scenario: &Bound<'_, PyAny>,
    args: &OverrideArgs<'_>,
    record_timing: bool,
) -> PyResult<(heavyhaul::scenario::Scenario, RunSpec)> {
    let scenario = resolve_scenario(scenario)?;
    let overrides = args.over(scenario.overrides)?;
    let mut spec = overrides
        .run_spec(&scenario.inner)
        .map_err(|e| to_py_err(e.into()))?;
    spec.record_timing = record_timing;
    Ok((scenario.inner, spec))
}
