//! `heavyhaul.Scenario` (a checked scenario plus the overrides a run will apply) and the
//! `adhesion` and `check` reports.

use crate::convert::{json_to_py, py_to_json, real_arg, seed_arg, sim_err, steps_arg, to_py_err};
use crate::ScenarioError;
use heavyhaul::scenario::Scenario as CoreScenario;
use heavyhaul::sim::Overrides;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A checked scenario (SI inside), loaded from a TOML file or built from a dict, with the
/// overrides (`with_overrides`) that runs of it apply.
#[pyclass(module = "heavyhaul._heavyhaul", frozen, eq)]
#[derive(Clone)]
pub struct Scenario {
    pub inner: CoreScenario,
    pub overrides: Overrides,
}

/// Equal when every setting, the track and the overrides are: where it was read from is not
/// part of a scenario's value.
impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        let unplaced = |s: &CoreScenario| {
            let mut s = s.clone();
            s.source = PathBuf::new();
            s
        };
        self.overrides == other.overrides && unplaced(&self.inner) == unplaced(&other.inner)
    }
}

#[pymethods]
impl Scenario {
    /// Loads and checks a scenario file; every problem is reported at once in a `ScenarioError`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py
            .detach(|| heavyhaul::scenario::load(&path))
            .map_err(|e| to_py_err(e.into()))?;
        Ok(Scenario::plain(inner))
    }

    /// Builds a scenario from a dict of the file's sections (as `to_dict` gives), checked as a
    /// file is. A relative `track_file` is taken from `base_dir` (default: the working folder).
    #[staticmethod]
    #[pyo3(signature = (d, base_dir=None))]
    fn from_dict(
        py: Python<'_>,
        d: &Bound<'_, PyDict>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let text = toml_text(strip_nulls(py_to_json(d.as_any())?))?;
        let source = base_dir
            .unwrap_or_else(|| PathBuf::from("."))
            .join("<dict>");
        let inner = py
            .detach(|| CoreScenario::from_toml_str(&text, &source))
            .map_err(|e| to_py_err(e.into()))?;
        Ok(Scenario::plain(inner))
    }

    /// The scenario as a dict of the file's sections, units in the keys (`mass_t`, `speed_kmh`).
    /// `track_file` is the resolved path, so the dict reads back the same from any folder.
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let mut config = self.inner.to_config();
        config.scenario.track_file = self.inner.track_file.to_string_lossy().into_owned();
        let value = serde_json::to_value(config).map_err(sim_err)?;
        json_to_py(py, &strip_nulls(value))
    }

    /// The scenario as TOML text, every key written out.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// A copy whose runs use these values instead of the scenario's (None keeps the current one).
    #[pyo3(signature = (condition=None, rho=None, seed=None, controller=None, solver=None, steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn with_overrides(
        &self,
        condition: Option<&str>,
        rho: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        controller: Option<&str>,
        solver: Option<&str>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let args = OverrideArgs {
            condition,
            rho: real_arg("rho", rho)?,
            seed: seed_arg(seed)?,
            controller,
            solver,
            steps: steps_arg(steps)?,
        };
        let overrides = args.over(self.overrides)?;
        overrides
            .validate(&self.inner)
            .map_err(|e| to_py_err(e.into()))?;
        Ok(Scenario {
            inner: self.inner.clone(),
            overrides,
        })
    }

    /// Checks the settings against each other as `heavyhaul check` does (Theorem 1 for
    /// `k_tube`, tightened input sets, initial spacing); raises `ScenarioError` naming them.
    fn check_consistency(&self, py: Python<'_>) -> PyResult<()> {
        let s = &self.inner;
        py.detach(|| heavyhaul::check::consistency_report(s, &s.source))
            .map(|_| ())
            .map_err(to_py_err)
    }

    /// The overrides set by `with_overrides` (None where the scenario's own value applies).
    #[getter]
    fn overrides<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = &self.overrides;
        let d = PyDict::new(py);
        d.set_item("condition", o.condition.map(|c| c.name()))?;
        d.set_item("rho", o.rho)?;
        d.set_item("seed", o.seed)?;
        d.set_item("controller", o.controller.map(|c| c.name()))?;
        d.set_item("solver", o.solver.map(|b| b.to_string()))?;
        d.set_item("steps", o.steps)?;
        Ok(d)
    }

    /// The scenario's name (`[scenario] name`).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The number of trains in the platoon.
    #[getter]
    fn trains(&self) -> usize {
        self.inner.platoon.trains
    }

    /// The rail condition runs use (`dry`, `wet` or `snow`), after the overrides.
    #[getter]
    fn condition(&self) -> String {
        self.overrides
            .resolve(&self.inner)
            .condition
            .name()
            .to_string()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, trains={}, condition={})",
            self.inner.name,
            self.inner.platoon.trains,
            self.condition()
        )
    }
}

impl Scenario {
    fn plain(inner: CoreScenario) -> Self {
        Scenario {
            inner,
            overrides: Overrides::default(),
        }
    }
}

/// Override values as Python gives them, before parsing.
pub struct OverrideArgs<'a> {
    pub condition: Option<&'a str>,
    pub rho: Option<f64>,
    pub seed: Option<u64>,
    pub controller: Option<&'a str>,
    pub solver: Option<&'a str>,
    pub steps: Option<usize>,
}

impl OverrideArgs<'_> {
    /// `base` with every value given here put over it; names are parsed as the CLI parses them.
    pub fn over(&self, base: Overrides) -> PyResult<Overrides> {
        fn parse<T: std::str::FromStr>(key: &str, v: Option<&str>) -> PyResult<Option<T>>
        where
            T::Err: std::fmt::Display,
        {
            v.map(|s| s.parse::<T>())
                .transpose()
                .map_err(|e| ScenarioError::new_err(format!("argument `{key}`: {e}")))
        }
        Ok(Overrides {
            condition: parse("condition", self.condition)?.or(base.condition),
            rho: self.rho.or(base.rho),
            seed: self.seed.or(base.seed),
            solver: parse("solver", self.solver)?.or(base.solver),
            controller: parse("controller", self.controller)?.or(base.controller),
            steps: self.steps.or(base.steps),
        })
    }
}

/// A `Scenario` as given, or loaded from a path.
pub fn resolve_scenario(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = obj.cast::<Scenario>() {
        return Ok(s.get().clone());
    }
    match obj.extract::<PathBuf>() {
        Ok(path) => Scenario::from_file(obj.py(), path),
        Err(_) => Err(ScenarioError::new_err(format!(
            "expected a heavyhaul.Scenario or a path to a scenario file, got `{}`",
            obj.get_type().name()?
        ))),
    }
}

/// TOML has no null: an absent optional key is left out, as the file would.
fn strip_nulls(v: Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.into_iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, v)| (k, strip_nulls(v)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.into_iter().map(strip_nulls).collect()),
        other => other,
    }
}

/// A dict of sections as TOML text, so that it is checked exactly as a file is.
fn toml_text(v: Value) -> PyResult<String> {
    if !v.is_object() {
        return Err(ScenarioError::new_err(
            "a scenario dict maps section names to dicts of keys",
        ));
    }
    toml::to_string(&v)
        .map_err(|e| ScenarioError::new_err(format!("cannot read the scenario dict: {e}")))
}

/// Peak creep speed, μ0, adhesion force limit, U_max/U_min at cruise and η for each rail
/// condition, for the scenario given (a `Scenario` or a path) or the default configuration.
#[pyfunction]
#[pyo3(signature = (scenario=None))]
pub fn adhesion(py: Python<'_>, scenario: Option<&Bound<'_, PyAny>>) -> PyResult<Py<PyAny>> {
    use heavyhaul::adhesion::summary;
    let rows = match scenario {
        Some(s) => summary::for_scenario(&resolve_scenario(s)?.inner),
        None => summary::for_default_configuration(),
    };
    json_to_py(py, &serde_json::to_value(rows).map_err(sim_err)?)
}

/// Checks a scenario file as `heavyhaul check` does: raises `ScenarioError` with every problem,
/// or returns the offline design per rail condition (η, tube, terminal gain, stability) and
/// the report's text.
#[pyfunction]
pub fn check(py: Python<'_>, path: PathBuf) -> PyResult<Py<PyAny>> {
    let report = py
        .detach(|| heavyhaul::check::check(Path::new(&path)))
        .map_err(to_py_err)?;
    json_to_py(py, &serde_json::to_value(report).map_err(sim_err)?)
}
