//! numpy conversion and checking: arrays (or sequences) come in checked for dtype and shape,
//! naming the field in the SceneError; results go out as new numpy arrays.

use super::errors::{scene_err, to_py};
use crate::core::error::FracasError as RErr;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Float64 array of shape (rows, cols) (cols None: 1-D), rows checked if given.
pub(super) fn f64_array(
    obj: &Bound<'_, PyAny>,
    field: &str,
    cols: Option<usize>,
    rows: Option<usize>,
) -> PyResult<(Vec<f64>, usize)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        scene_err(
            field,
            format!("an object numpy cannot read ({e})"),
            "a float64 array",
        )
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let size: usize = dtype.getattr("itemsize")?.extract()?;
    let name: String = dtype.getattr("name")?.extract()?;
    let is_list = !obj.is_instance(&np.getattr("ndarray")?)?;
    // float64 as is; integers (exact) and lists of numbers converted; float32 and others refused
    let arr = if kind == "f" && size == 8 {
        arr
    } else if kind == "i" || kind == "u" || (is_list && kind == "f") {
        np.call_method1("asarray", (obj, "float64"))?
    } else {
        return Err(scene_err(
            &format!("{field} dtype"),
            name,
            "float64 (convert with numpy.asarray(x, dtype=numpy.float64))",
        ));
    };
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let ok = match cols {
        Some(c) => shape.len() == 2 && shape[1] == c,
        None => shape.len() == 1,
    };
    let want = match cols {
        Some(c) => format!(
            "shape ({}, {c})",
            rows.map_or("n".into(), |r| r.to_string())
        ),
        None => format!("shape ({},)", rows.map_or("n".into(), |r| r.to_string())),
    };
    if !ok || rows.is_some_and(|r| shape.first() != Some(&r)) {
        return Err(scene_err(
            &format!("{field} shape"),
            format!("{shape:?}"),
            &want,
        ));
    }
    let a = arr
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| scene_err(field, name, "a float64 array"))?;
    let ro = a.readonly();
    let data: Vec<f64> = ro.as_array().iter().copied().collect();
    Ok((data, shape[0]))
}

/// Float64 array of shape (rows, 3) (any rows if None) as vectors.
pub(super) fn v3_array(
    obj: &Bound<'_, PyAny>,
    field: &str,
    rows: Option<usize>,
) -> PyResult<Vec<[f64; 3]>> {
    let (d, _) = f64_array(obj, field, Some(3), rows)?;
    Ok(d.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Integer array (any integer dtype) of shape (rows,), values in [0, max].
pub(super) fn int_array(
    obj: &Bound<'_, PyAny>,
    field: &str,
    rows: usize,
    max: u64,
) -> PyResult<Vec<u64>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        scene_err(
            field,
            format!("an object numpy cannot read ({e})"),
            "an integer array",
        )
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let name: String = dtype.getattr("name")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(scene_err(
            &format!("{field} dtype"),
            name,
            "an integer dtype",
        ));
    }
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape != [rows] {
        return Err(scene_err(
            &format!("{field} shape"),
            format!("{shape:?}"),
            &format!("shape ({rows},)"),
        ));
    }
    let list: Vec<i128> = arr.call_method0("tolist")?.extract()?;
    list.into_iter()
        .map(|v| {
            if v < 0 || v as u128 > max as u128 {
                Err(scene_err(field, v, &format!("an integer in [0, {max}]")))
            } else {
                Ok(v as u64)
            }
        })
        .collect()
}

/// The sphere rows of the body ids `ids` (any integer array), or a SceneError naming the first
/// unknown id.
pub(super) fn rows_of_ids(ids: &Bound<'_, PyAny>, id: &[u64]) -> PyResult<Vec<usize>> {
    let np = ids.py().import("numpy")?;
    let k: usize = np
        .call_method1("size", (ids,))
        .and_then(|v| v.extract())
        .map_err(|e| scene_err("ids", e, "an integer array of body ids"))?;
    let want = int_array(&np.call_method1("ravel", (ids,))?, "ids", k, u64::MAX)?;
    let row_of: std::collections::HashMap<u64, usize> =
        id.iter().enumerate().map(|(r, &i)| (i, r)).collect();
    want.iter()
        .map(|i| {
            row_of.get(i).copied().ok_or_else(|| {
                to_py(RErr::scene(
                    "ids",
                    Some(*i),
                    i,
                    "the id of an existing sphere",
                ))
            })
        })
        .collect()
}

/// The flat pairs `flat` (2·m values) as an (m,2) array.
pub(super) fn m2_out<'py>(py: Python<'py>, flat: Vec<u64>) -> Bound<'py, PyArray2<u64>> {
    let m = flat.len() / 2;
    Array2::from_shape_vec((m, 2), flat)
        .expect("m×2")
        .into_pyarray(py)
}

/// Sets `rows` and `ids` (m,2) of the pairs `pairs` (sphere rows) in `d`.
pub(super) fn pair_arrays(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    pairs: &[[u32; 2]],
    id: &[u64],
) -> PyResult<()> {
    let rows: Vec<u64> = pairs
        .iter()
        .flat_map(|p| [p[0] as u64, p[1] as u64])
        .collect();
    let ids: Vec<u64> = pairs
        .iter()
        .flat_map(|p| [id[p[0] as usize], id[p[1] as usize]])
        .collect();
    d.set_item("rows", m2_out(py, rows))?;
    d.set_item("ids", m2_out(py, ids))?;
    Ok(())
}

/// Vectors as an (n,3) float64 array.
pub(super) fn v3_out<'py>(py: Python<'py>, a: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = a.iter().flat_map(|v| v.iter().copied()).collect();
    Array2::from_shape_vec((a.len(), 3), flat)
        .expect("n×3")
        .into_pyarray(py)
}
