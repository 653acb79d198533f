//! numpy ↔ Rust: any array-like in (lists, float32 or float64 arrays, any strides), checked
//! shapes, fresh numpy arrays out.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::input;

/// A C-contiguous array of `dtype` made from `obj` (`numpy.ascontiguousarray`): a float32
/// ARKit matrix, a nested list or a strided view all arrive the same way.
fn contiguous<'py>(obj: &Bound<'py, PyAny>, dtype: &str) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", dtype)?;
    py.import("numpy")?
        .call_method("ascontiguousarray", (obj,), Some(&kwargs))
}

/// The values and shape of `obj` as float64, naming `field` when it is not numeric.
pub fn f64_array(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let arr = contiguous(obj, "float64")
        .map_err(|e| input(format!("{field}: not an array of numbers ({e})")))?;
    let arr: PyReadonlyArrayDyn<'_, f64> = arr.extract()?;
    let shape = arr.shape().to_vec();
    Ok((arr.as_slice()?.to_vec(), shape))
}

/// `obj` as float64 of exactly `shape` (`None` = any length on that axis).
pub fn f64_shaped(
    obj: &Bound<'_, PyAny>,
    field: &str,
    shape: &[Option<usize>],
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let (values, got) = f64_array(obj, field)?;
    let fits = got.len() == shape.len()
        && got
            .iter()
            .zip(shape)
            .all(|(g, s)| s.is_none_or(|s| s == *g));
    if !fits {
        let want: Vec<String> = shape
            .iter()
            .map(|s| s.map_or("N".to_owned(), |s| s.to_string()))
            .collect();
        return Err(input(format!(
            "{field}: expected shape ({}), got {got:?}",
            want.join(", ")
        )));
    }
    Ok((values, got))
}

/// Three finite numbers.
pub fn vec3(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<[f64; 3]> {
    let (v, _) = f64_shaped(obj, field, &[Some(3)])?;
    Ok([v[0], v[1], v[2]])
}

/// `obj` as a C-contiguous uint8 array: its bytes and shape. Refuses other dtypes rather than
/// casting them (a float image in [0, 1] cast to uint8 would be black).
pub fn u8_array(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<(Vec<u8>, Vec<usize>)> {
    let dtype: String = obj
        .getattr("dtype")
        .and_then(|d| d.str().map(|s| s.to_string()))
        .map_err(|_| input(format!("{field}: expected a numpy uint8 array")))?;
    if dtype != "uint8" {
        return Err(input(format!("{field}: expected dtype uint8, got {dtype}")));
    }
    let arr = contiguous(obj, "uint8")?;
    let arr: PyReadonlyArrayDyn<'_, u8> = arr.extract()?;
    let shape = arr.shape().to_vec();
    Ok((arr.as_slice()?.to_vec(), shape))
}

/// A fresh float64 array of `shape` holding `values` (row-major).
pub fn f64_out<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, values).reshape(shape)?.into_any())
}

/// A fresh uint8 array of `shape` holding `values` (row-major).
pub fn u8_out<'py>(
    py: Python<'py>,
    values: Vec<u8>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, values).reshape(shape)?.into_any())
}
