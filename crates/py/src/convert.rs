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
