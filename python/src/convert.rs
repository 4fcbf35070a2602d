//! Conversions at the Python edge: array arguments in, numpy arrays and plain objects out, and the
//! mapping of the library's errors onto Python exceptions (the CLI's message, unchanged).

use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// `ValueError` with the library's message (what the CLI prints after its `error:` prefix).
pub fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// `FileNotFoundError` with the library's message.
pub fn not_found(message: impl std::fmt::Display) -> PyErr {
    PyFileNotFoundError::new_err(message.to_string())
}

/// An array argument of float64 values, 1-D or 2-D (lists, tuples and arrays of other dtypes are
/// converted as `numpy.asarray(x, dtype=float)` would). Shapes and finiteness are checked by the
/// caller, which knows the robot.
pub struct Floats {
    /// Row-major values.
    pub data: Vec<f64>,
    /// The shape (one or two entries).
    pub shape: Vec<usize>,
}

impl Floats {
    /// Read `obj` as an array of numbers named `name` in errors.
    pub fn extract(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Floats> {
        let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|e: PyErr| {
            PyTypeError::new_err(format!(
                "{name}: expected an array of numbers ({})",
                e.value(obj.py())
            ))
        })?;
        let shape = arr.shape().to_vec();
        if shape.is_empty() || shape.len() > 2 {
            return Err(value_error(format!(
                "{name}: expected a 1-D array (one state) or a 2-D array (a batch, one state per row), got {} dimensions",
                shape.len()
            )));
        }
        let data = match arr.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => arr.as_array().iter().copied().collect(),
        };
        Ok(Floats { data, shape })
    }

    /// A 1-D argument of length `n` (the length check is left to the library when `n` is `None`).
    pub fn vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<DVector<f64>> {
        let f = Floats::extract(obj, name)?;
        if f.shape.len() != 1 {
            return Err(value_error(format!(
                "{name}: expected a 1-D array, got shape {:?}",
                f.shape
            )));
        }
        Ok(DVector::from_vec(f.data))
    }
}

/// A 3-vector argument (e.g. a surface normal).
pub fn vector3(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let v = Floats::vector(obj, name)?;
    if v.len() != 3 {
        return Err(value_error(format!(
            "{name}: expected 3 values, got {}",
            v.len()
        )));
    }
    Ok([v[0], v[1], v[2]])
}

/// A vector as a 1-D numpy array.
pub fn vec_to_py<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A matrix as a 2-D numpy array (row-major copy of nalgebra's column-major storage).
pub fn mat_to_py<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = m.shape();
    let a = Array2::from_shape_fn((r, c), |(i, j)| m[(i, j)]);
    PyArray2::from_owned_array(py, a)
}

/// Row-major samples × columns values as a 2-D numpy array.
pub fn rows_to_py<'py>(
    py: Python<'py>,
    data: &[f64],
    columns: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows = data.len().checked_div(columns).unwrap_or(0);
    let a = Array2::from_shape_vec((rows, columns), data.to_vec())
        .map_err(|e| value_error(format!("internal error: array shape: {e}")))?;
    Ok(PyArray2::from_owned_array(py, a))
}

/// Plain values as a 1-D numpy array.
pub fn slice_to_py<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_owned_array(py, Array1::from(v.to_vec()))
}

/// A JSON value (a serialised library result) as Python objects: objects become dicts, arrays of
/// numbers become float64 arrays (1-D, or 2-D when every element is an equal-length array of
/// numbers), other arrays lists.
pub fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        Value::Number(n) => match n.as_i64() {
            Some(i) if !n.is_f64() => PyInt::new(py, i).into_any().unbind(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN))
                .into_any()
                .unbind(),
        },
        Value::String(s) => PyString::new(py, s).into_any().unbind(),
        Value::Array(items) => {
            let numbers: Option<Vec<f64>> = items.iter().map(Value::as_f64).collect();
            if let (Some(x), false) = (numbers, items.is_empty()) {
                return Ok(slice_to_py(py, &x).into_any().unbind());
            }
            let rows: Option<Vec<Vec<f64>>> = items
                .iter()
                .map(|r| r.as_array()?.iter().map(Value::as_f64).collect())
                .collect();
            if let Some(rows) = rows
                && let Some(first) = rows.first()
                && !first.is_empty()
                && rows.iter().all(|r| r.len() == first.len())
            {
                let flat: Vec<f64> = rows.concat();
                return Ok(rows_to_py(py, &flat, first.len())?.into_any().unbind());
            }
            let list = PyList::empty(py);
            for x in items {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any().unbind()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, x) in map {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A serialisable library result as Python objects (see [`json_to_py`]).
pub fn to_py<T: serde::Serialize>(py: Python<'_>, v: &T) -> PyResult<Py<PyAny>> {
    let value = serde_json::to_value(v)
        .map_err(|e| value_error(format!("result not representable: {e}")))?;
    json_to_py(py, &value)
}

/// Python keyword values as JSON (for settings overlaid on a scenario's), naming `key` in errors.
pub fn py_to_json(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(value_error(format!("{key}: integer out of range")));
    }
    if let Ok(x) = obj.extract::<f64>()
        && !obj.is_instance_of::<PyString>()
    {
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| value_error(format!("{key} = {x}: must be a finite number")));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            out.push(py_to_json(&x?, &format!("{key}[{i}]"))?);
        }
        return Ok(Value::Array(out));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut out = serde_json::Map::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| value_error(format!("{key}: keys must be strings")))?;
            let v = py_to_json(&x, &format!("{key}[{k:?}]"))?;
            out.insert(k, v);
        }
        return Ok(Value::Object(out));
    }
    // a numpy array (or scalar): through its nested lists
    if let Ok(list) = obj.call_method0("tolist")
        && !list.is(obj)
    {
        return py_to_json(&list, key);
    }
    Err(PyTypeError::new_err(format!(
        "{key}: unsupported value of type {}",
        obj.get_type().name()?
    )))
}
