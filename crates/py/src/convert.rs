//! Conversion of Python arguments, with voxrs errors instead of raw extraction errors.
//!
//! Arrays are converted when numpy casts them without loss (`np.can_cast(..., "safe")`:
//! int32 to int64, float32 or integers to float64, lists and tuples of numbers) and
//! refused otherwise; counts are Python integers in a stated range. Each message names
//! the argument, what was given and what is allowed, like the case-file errors.

use crate::errors::InputError;
use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};

/// `obj` as a read-only array of `dtype` ("float64" or "int64"), converted if lossless.
fn array<'py, T: numpy::Element>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    dtype: &str,
    allowed: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, T>> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, T>>() {
        return Ok(a);
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let refuse =
        |given: String| InputError::new_err(format!("{what}: got {given}; allowed: {allowed}"));
    let arr = np.call_method1("asarray", (obj,)).map_err(|_| {
        refuse(format!(
            "a {} that is not an array of numbers",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let from = arr.getattr("dtype")?;
    let safe: bool = np
        .call_method1("can_cast", (&from, dtype, "safe"))?
        .extract()?;
    let is_bool = from.getattr("kind")?.extract::<String>()? == "b";
    if !safe || is_bool {
        return Err(refuse(format!("an array of {}", from.str()?)));
    }
    let from_name = from.str()?.to_string();
    arr.call_method1("astype", (dtype,))?
        .extract::<PyReadonlyArrayDyn<'py, T>>()
        .map_err(|_| refuse(format!("an array of {from_name}")))
}

/// `obj` as float64 values (metres, newtons, ...), converted from any lossless type.
pub fn f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    array(
        obj,
        what,
        "float64",
        "an array (or list) of float64 values, or of a type that converts to float64 without loss (float32, integers)",
    )
}

/// `obj` as int64 indices, converted from any lossless integer type.
pub fn i64_array<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, i64>> {
    array(
        obj,
        what,
        "int64",
        "an array (or list) of integers (int64, int32, ...; floats are not converted)",
    )
}

/// Checks that `a` has `ndim` dimensions and, where `cols` is given, that many columns.
pub fn check_shape(
    a: &PyReadonlyArrayDyn<'_, impl numpy::Element>,
    what: &str,
    want: &str,
    ndim: usize,
    cols: Option<&[usize]>,
) -> PyResult<()> {
    let shape = a.shape();
    let ok = shape.len() == ndim
        && match cols {
            Some(c) => c.contains(&shape[ndim - 1]),
            None => true,
        };
    if ok {
        Ok(())
    } else {
        Err(InputError::new_err(format!(
            "{what}: got an array of shape {}; allowed: shape {want}",
            fmt_shape(shape)
        )))
    }
}

/// `(3, 2)` as Python writes shapes.
pub fn fmt_shape(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `obj` as a count in `lo..=hi` (a Python int, not a bool or a float).
pub fn count(obj: &Bound<'_, PyAny>, what: &str, lo: usize, hi: usize) -> PyResult<usize> {
    let allowed = format!("an integer from {lo} to {hi}");
    let given = || {
        obj.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into())
    };
    if obj.is_instance_of::<PyBool>() || !obj.is_instance_of::<PyInt>() {
        return Err(InputError::new_err(format!(
            "{what}: got {} ({}); allowed: {allowed}",
            given(),
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        )));
    }
    match obj.extract::<i128>() {
        Ok(v) if v >= lo as i128 && v <= hi as i128 => Ok(v as usize),
        _ => Err(InputError::new_err(format!(
            "{what}: got {}; allowed: {allowed}",
            given()
        ))),
    }
}

/// `v` (an integer argument with a default) as a count in `lo..=hi`.
pub fn count_i64(v: i64, what: &str, lo: usize, hi: usize) -> PyResult<usize> {
    if v >= 0 && (v as u64) >= lo as u64 && (v as u64) <= hi as u64 {
        Ok(v as usize)
    } else {
        Err(InputError::new_err(format!(
            "{what}: got {v}; allowed: an integer from {lo} to {hi}"
        )))
    }
}

/// The Python type name of `obj` and its repr, for messages.
fn given(obj: &Bound<'_, PyAny>) -> String {
    let repr = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    let repr = if repr.chars().count() > 60 {
        format!("{}...", repr.chars().take(60).collect::<String>())
    } else {
        repr
    };
    format!("{repr} ({ty})")
}

// Argument converters for `#[pyo3(from_py_with = ...)]`: a value of the wrong type is a
// voxrs `InputError` saying what was given and what is allowed, instead of pyo3's raw
// `TypeError` or `OverflowError`; pyo3 adds the note "while processing '<argument>'"
// that names the argument (shown in the traceback, `err.__notes__` from Python).

/// A real number: a Python float or int (or a numpy scalar), not a bool.
pub fn real(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if !obj.is_instance_of::<PyBool>() {
        if let Ok(v) = obj.extract::<f64>() {
            return Ok(v);
        }
    }
    Err(InputError::new_err(format!(
        "got {}; allowed: a real number (float or int)",
        given(obj)
    )))
}

/// `None` or a real number.
pub fn real_or_none(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        real(obj).map(Some)
    }
}

/// A pair of real numbers (a tuple or list of two).
pub fn real_pair(obj: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    let refuse = || {
        InputError::new_err(format!(
            "got {}; allowed: a pair of real numbers, e.g. (0.0, 1.0)",
            given(obj)
        ))
    };
    let seq = obj
        .cast::<pyo3::types::PySequence>()
        .map_err(|_| refuse())?;
    if obj.is_instance_of::<pyo3::types::PyString>() || seq.len().ok() != Some(2) {
        return Err(refuse());
    }
    let a = real(&seq.get_item(0)?).map_err(|_| refuse())?;
    let b = real(&seq.get_item(1)?).map_err(|_| refuse())?;
    Ok((a, b))
}

/// A Python int (or numpy integer), not a bool or a float, as i64.
pub fn integer(obj: &Bound<'_, PyAny>) -> PyResult<i64> {
    let int_like = !obj.is_instance_of::<PyBool>()
        && (obj.is_instance_of::<PyInt>() || obj.hasattr("__index__").unwrap_or(false));
    if int_like {
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(v);
        }
    }
    Err(InputError::new_err(format!(
        "got {}; allowed: an integer",
        given(obj)
    )))
}

/// A non-negative Python int, as usize.
pub fn non_negative(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let v = integer(obj)?;
    usize::try_from(v)
        .map_err(|_| InputError::new_err(format!("got {v}; allowed: an integer >= 0")))
}

/// A string (for names, tags, paths and options).
pub fn text(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return obj.extract::<String>();
    }
    Err(InputError::new_err(format!(
        "got {}; allowed: a string",
        given(obj)
    )))
}

/// A bool (True or False, or a numpy bool).
pub fn flag(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    obj.extract::<bool>()
        .map_err(|_| InputError::new_err(format!("got {}; allowed: True or False", given(obj))))
}

/// `None` or a string.
pub fn text_or_none(obj: &Bound<'_, PyAny>) -> PyResult<Option<String>> {
    if obj.is_none() {
        Ok(None)
    } else {
        text(obj).map(Some)
    }
}

/// `None` or a pair of real numbers.
pub fn real_pair_or_none(obj: &Bound<'_, PyAny>) -> PyResult<Option<(f64, f64)>> {
    if obj.is_none() {
        Ok(None)
    } else {
        real_pair(obj).map(Some)
    }
}

/// A 1-D sequence or array of real numbers.
pub fn reals(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let a = f64_array(obj, "values")?;
    if a.shape().len() != 1 {
        return Err(InputError::new_err(format!(
            "got an array of shape {}; allowed: a 1-D sequence of real numbers",
            fmt_shape(a.shape())
        )));
    }
    Ok(a.as_array().iter().copied().collect())
}

/// A 1-D sequence or array of non-negative integers (node or element indices).
pub fn indices(obj: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    let a = i64_array(obj, "indices")?;
    if a.shape().len() != 1 {
        return Err(InputError::new_err(format!(
            "got an array of shape {}; allowed: a 1-D sequence of indices",
            fmt_shape(a.shape())
        )));
    }
    a.as_array()
        .iter()
        .map(|&v| {
            usize::try_from(v).map_err(|_| {
                InputError::new_err(format!("got the index {v}; allowed: indices >= 0"))
            })
        })
        .collect()
}
