//! The `fracas.FracasError` hierarchy: `SceneError(FracasError, ValueError)` ⊃ `TimeStepError`,
//! `FormatError(FracasError, ValueError)`, `FracasIOError(FracasError, OSError)`,
//! `NumericError(FracasError, ArithmeticError)` ⊃ `GuardError`, made once at module init; the library's
//! errors become them by kind ([`to_py`]), keeping the message (field, id, value).

use crate::core::error::FracasError as RErr;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

static ERRORS: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();
const ERROR_NAMES: [&str; 7] = [
    "FracasError",
    "SceneError",
    "TimeStepError",
    "FormatError",
    "FracasIOError",
    "NumericError",
    "GuardError",
];

fn make_errors(py: Python<'_>) -> PyResult<Vec<Py<PyType>>> {
    let b = py.import("builtins")?;
    let ty = b.getattr("type")?;
    let mk = |name: &str, bases: Vec<Bound<'_, PyAny>>, doc: &str| -> PyResult<Py<PyType>> {
        let d = PyDict::new(py);
        d.set_item("__module__", "fracas")?;
        d.set_item("__doc__", doc)?;
        let bases = pyo3::types::PyTuple::new(py, bases)?;
        Ok(ty.call1((name, bases, d))?.cast_into::<PyType>()?.unbind())
    };
    let base = mk(
        "FracasError",
        vec![b.getattr("Exception")?],
        "Base class of every fracas error.",
    )?;
    let scene = mk(
        "SceneError",
        vec![base.bind(py).clone().into_any(), b.getattr("ValueError")?],
        "Invalid scene or argument; the message names the field, the id and the value.",
    )?;
    let dt = mk(
        "TimeStepError",
        vec![scene.bind(py).clone().into_any()],
        "dt exceeds the critical time step.",
    )?;
    let fmt = mk(
        "FormatError",
        vec![base.bind(py).clone().into_any(), b.getattr("ValueError")?],
        "A scene or checkpoint file that cannot be read (corrupt, truncated, wrong version).",
    )?;
    let io = mk(
        "FracasIOError",
        vec![base.bind(py).clone().into_any(), b.getattr("OSError")?],
        "I/O failure.",
    )?;
    let num = mk(
        "NumericError",
        vec![
            base.bind(py).clone().into_any(),
            b.getattr("ArithmeticError")?,
        ],
        "A non-finite value appeared during a run; the message says where and when.",
    )?;
    let guard = mk(
        "GuardError",
        vec![num.bind(py).clone().into_any()],
        "A guard stopped a run blowing up while its values stayed finite (energy created, \
         speed, overlap); the message names the guard, the step, the ids and the tolerance.",
    )?;
    Ok(vec![base, scene, dt, fmt, io, num, guard])
}

/// Creates the exception classes (once) and adds them to the module `m`.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let errs = ERRORS.get_or_try_init(py, || make_errors(py))?;
    for (name, cls) in ERROR_NAMES.iter().zip(errs) {
        m.add(*name, cls.bind(py))?;
    }
    Ok(())
}

fn err_class(py: Python<'_>, k: usize) -> Bound<'_, PyType> {
    ERRORS.get(py).expect("errors created at module init")[k]
        .bind(py)
        .clone()
}

/// The Python exception of a library error, by kind, with its message.
pub(super) fn to_py(e: RErr) -> PyErr {
    Python::attach(|py| {
        let k = match e {
            RErr::Scene { .. } => 1,
            RErr::TimeStep { .. } => 2,
            RErr::Format { .. } => 3,
            RErr::Io { .. } => 4,
            RErr::Numeric { .. } | RErr::Element { .. } => 5,
            RErr::Guard { .. } => 6,
            RErr::Rank { .. } => 0,
        };
        PyErr::from_type(err_class(py, k), e.to_string())
    })
}

/// A SceneError for `field` (no id) of `value`, saying what was `expected`.
pub(super) fn scene_err(field: &str, value: impl std::fmt::Display, expected: &str) -> PyErr {
    to_py(RErr::scene(field, None, value, expected))
}

/// The error `e` of a scene check with its id set to `id` (a material checked alone, as
/// index 0, reported as the index it gets).
pub(super) fn relabel(e: RErr, id: usize) -> RErr {
    match e {
        RErr::Scene {
            field,
            value,
            expected,
            ..
        } => RErr::Scene {
            field,
            id: Some(id as u64),
            value,
            expected,
        },
        e => e,
    }
}
