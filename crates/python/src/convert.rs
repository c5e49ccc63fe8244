//! Conversions between the library's serde data and Python objects, and of library errors into
//! Python exceptions.

use crate::{ScenarioError, SimulationError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// A JSON value as the Python object `json.loads` would give.
pub fn json_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any().unbind(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any().unbind(),
            _ => n
                .as_f64()
                .unwrap_or(f64::NAN)
                .into_pyobject(py)?
                .into_any()
                .unbind(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any().unbind()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, json_to_py(py, item)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

/// A Python object (dicts, lists, str, int, float, bool, None) as a JSON value.
pub fn py_to_json(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = obj.extract::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(serde_json::Number::from_f64(f).map_or(Value::Null, Value::Number));
    }
    if let Ok(s) = obj.extract::<String>() {
        return Ok(Value::String(s));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            map.insert(k.extract::<String>()?, py_to_json(&v)?);
        }
        return Ok(Value::Object(map));
    }
    if let Ok(iter) = obj.try_iter() {
        return iter
            .map(|item| py_to_json(&item?))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    Err(ScenarioError::new_err(format!(
        "cannot use a value of type `{}` in a scenario; allowed: dict, list, str, int, float, bool",
        obj.get_type().name()?
    )))
}

/// A whole-number argument (`seed`, `steps`) from Python, at most `max`, or a `ScenarioError`
/// naming it as the command line does (`--seed`) when it is not an int in 0..=`max`: a
/// negative or huge int would otherwise raise a bare `OverflowError`.
fn whole_arg(name: &str, v: Option<&Bound<'_, PyAny>>, max: u64) -> PyResult<Option<u64>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    let int = v.cast::<pyo3::types::PyInt>().is_ok() && v.cast::<pyo3::types::PyBool>().is_err();
    match v.extract::<u64>() {
        Ok(n) if int && n <= max => Ok(Some(n)),
        _ => Err(ScenarioError::new_err(format!(
            "invalid value `{}` for `--{name}`: a whole number in 0..={max} is required",
            shown(v)
        ))),
    }
}

/// The `seed` argument: any 64-bit seed.
pub fn seed_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    whole_arg("seed", v, u64::MAX)
}

/// The `steps` argument: a count a `usize` holds (the cast back is lossless).
pub fn steps_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    Ok(whole_arg("steps", v, usize::MAX as u64)?.map(|n| n as usize))
}

/// A count argument of at most `max` (≤ `usize::MAX`, so the cast is lossless).
pub fn count_arg(name: &str, v: Option<&Bound<'_, PyAny>>, max: u64) -> PyResult<Option<usize>> {
    Ok(whole_arg(name, v, max)?.map(|n| n as usize))
}

/// `repr(v)`, for messages.
fn shown(v: &Bound<'_, PyAny>) -> String {
    v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
}

/// A real-number argument (`rho`) from Python, or a `ScenarioError` naming it as the command
/// line does when it is not an int or a float.
pub fn real_arg(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    match v.extract::<f64>() {
        Ok(x) if v.cast::<pyo3::types::PyBool>().is_err() => Ok(Some(x)),
        _ => Err(ScenarioError::new_err(format!(
            "invalid value `{}` for `--{name}`: a number is required",
            shown(v)
        ))),
    }
}

/// A library error as a Python exception: input problems are `ScenarioError`, with the message
/// the command line prints.
pub fn to_py_err(e: heavyhaul::Error) -> PyErr {
    match e {
        heavyhaul::Error::Input(_) | heavyhaul::Error::Inconsistent(_) => {
            ScenarioError::new_err(e.to_string())
        }
        other => SimulationError::new_err(other.to_string()),
    }
}

/// Any other failure (serialisation, i/o) as a `SimulationError`.
pub fn sim_err(e: impl std::fmt::Display) -> PyErr {
    SimulationError::new_err(e.to_string())
}
