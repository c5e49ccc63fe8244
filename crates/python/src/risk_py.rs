//! `heavyhaul.risk` and `heavyhaul.merge_risk`: the command line's `risk` and `merge-risk`,
//! returning the content of risk.json as a dict.

use crate::convert::{count_arg, json_to_py, real_arg, seed_arg, steps_arg, to_py_err};
use crate::run_py::run_spec;
use crate::scenario_py::OverrideArgs;
use crate::ScenarioError;
use heavyhaul::experiments::risk as lib;
use heavyhaul::experiments::risk::{RiskEvent, RiskReport, SettingsKey, SubsetSettings};
use heavyhaul::experiments::shard::Shard;
use pyo3::prelude::*;

/// Estimates the probability of `event` ("safety", "speed" or "coupler") per train-km by
/// subset simulation over the disturbance draws (the GIL is released while it runs), as
/// `heavyhaul risk` does. `runs` bounds the runs taken (default 20,000), `per_level` is the
/// runs per level (a multiple of 10, default 500), `shard` ("K/N") makes it shard K's independent estimate for `merge_risk`.
#[pyfunction]
#[pyo3(signature = (scenario, event, controller=None, condition=None, rho=None, seed=None, steps=None, runs=None, per_level=None, shard=None))]
#[allow(clippy::too_many_arguments)]
pub fn risk(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    event: &str,
    controller: Option<&str>,
    condition: Option<&str>,
    rho: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    steps: Option<&Bound<'_, PyAny>>,
    runs: Option<&Bound<'_, PyAny>>,
    per_level: Option<&Bound<'_, PyAny>>,
    shard: Option<&str>,
) -> PyResult<Py<PyAny>> {
    let event: RiskEvent = event
        .parse()
        .map_err(|e: String| ScenarioError::new_err(format!("argument `event`: {e}")))?;
    let shard: Option<Shard> = shard
        .map(str::parse)
        .transpose()
        .map_err(|e: String| ScenarioError::new_err(format!("argument `shard`: {e}")))?;
    let args = OverrideArgs {
        condition,
        rho: real_arg("rho", rho)?,
        seed: seed_arg(seed)?,
        controller,
        solver: None,
        steps: steps_arg(steps)?,
    };
    let (scenario, spec) = run_spec(scenario, &args, false)?;
    let per_level = count_arg("per_level", per_level, 10_000_000)?.unwrap_or(500);
    let runs = count_arg("runs", runs, 1_000_000_000)?.unwrap_or(20_000);
    let settings = SubsetSettings {
        samples_per_level: per_level,
        max_evaluations: runs,
        seed: spec.seed,
        ..SubsetSettings::default()
    };
    if let Some((key, msg)) = settings.problem() {
        let name = match key {
            SettingsKey::SamplesPerLevel => "per_level",
            SettingsKey::MaxEvaluations => "runs",
            SettingsKey::LevelProbability => "level_probability",
        };
        return Err(ScenarioError::new_err(format!("argument `{name}`: {msg}")));
    }
    let report = py
        .detach(|| {
            let cfg = lib::RiskConfig {
                settings,
                shard,
                ..lib::RiskConfig::default()
            };
            lib::estimate(&scenario, spec, event, &cfg)
        })
        .map_err(to_py_err)?;
    to_dict(py, &report)
}

/// The shards' estimates (dicts of `risk(..., shard="K/N")`, K = 1..N, any order) as one.
#[pyfunction]
pub fn merge_risk(py: Python<'_>, parts: Vec<Bound<'_, PyAny>>) -> PyResult<Py<PyAny>> {
    let json = py.import("json")?;
    let reports = parts
        .iter()
        .map(|p| {
            let text: String = json.call_method1("dumps", (p,))?.extract()?;
            serde_json::from_str::<RiskReport>(&text).map_err(|e| {
                ScenarioError::new_err(format!("argument `parts`: not a risk estimate ({e})"))
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let merged = lib::merge(&reports).map_err(to_py_err)?;
    to_dict(py, &merged)
}

fn to_dict(py: Python<'_>, r: &RiskReport) -> PyResult<Py<PyAny>> {
    let value = serde_json::to_value(r).map_err(crate::convert::sim_err)?;
    json_to_py(py, &value)
}
