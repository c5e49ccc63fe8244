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

/// A whole-number argument (`seed`, `steps`) from Python, or a `ScenarioError` naming it as
/// the command line does (`--seed`) when it is not an int in the type's range: a negative or
/// huge int would otherwise raise a bare `OverflowError`.
pub fn whole_arg<T: TryFrom<i64> + TryFrom<u64>>(
    name: &str,
    v: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<T>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    let whole = v.cast::<pyo3::types::PyInt>().is_ok() && v.cast::<pyo3::types::PyBool>().is_err();
    let value = whole
        .then(|| {
            v.extract::<u64>()
                .ok()
                .and_then(|u| T::try_from(u).ok())
                .or_else(|| v.extract::<i64>().ok().and_then(|i| T::try_from(i).ok()))
        })
        .flatten();
    value.map(Some).ok_or_else(|| {
        let shown = v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string());
        ScenarioError::new_err(format!(
            "invalid value `{shown}` for `--{name}`: a whole number in 0..={} is required",
            max_of::<T>()
        ))
    })
}

/// The largest value of `T` a `u64` reaches (the range `whole_arg` names).
fn max_of<T: TryFrom<u64>>() -> u64 {
    let (mut lo, mut hi) = (0u64, u64::MAX);
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        if T::try_from(mid).is_ok() {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// A real-number argument (`rho`) from Python, or a `ScenarioError` naming it as the command
/// line does when it is not an int or a float.
pub fn real_arg(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    let number = v.cast::<pyo3::types::PyBool>().is_err() && v.extract::<f64>().is_ok();
    if number {
        return Ok(v.extract::<f64>().ok());
    }
    let shown = v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string());
    Err(ScenarioError::new_err(format!(
        "invalid value `{shown}` for `--{name}`: a number is required"
    )))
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
