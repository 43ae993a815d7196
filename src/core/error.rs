//! Errors: every user, data or numerical problem is a [`FracasError`] naming what is wrong
//! (field, id, value, what was expected). The library never panics on user input.

use std::fmt;

/// The one error type of fracas. Python sees a `fracas.FracasError` subclass per variant.
/// (Variant fields are named by the variant docs.)
#[allow(missing_docs)]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FracasError {
    /// Invalid scene description: `field` of item `id` has `value`, `expected` says what is allowed.
    #[error("invalid scene: {field}{} is {value}; expected {expected}", id.map_or(String::new(), |i| format!(" of id {i}")))]
    Scene {
        field: String,
        id: Option<u64>,
        value: String,
        expected: String,
    },
    /// The time step is above the critical one (at `step`) and the run was not told to go on.
    #[error(
        "time step dt = {dt:e} s exceeds the critical time step dt_crit = {dt_crit:e} s at step \
         {step} (dt/dt_crit = {:.3}); lower dt, let it adapt (dt_policy \"adapt\") or allow it \
         explicitly (allow_unstable / --allow-unstable)",
        dt / dt_crit
    )]
    TimeStep { step: u64, dt: f64, dt_crit: f64 },
    /// A guard against a blow-up that stays finite tripped (`crate::scene::Guards`).
    #[error(
        "run stopped by the {guard} guard at step {step} (t = {time:e} s): {detail} \
         (tolerance guards.{guard} = {tolerance})"
    )]
    Guard {
        guard: String,
        step: u64,
        time: f64,
        detail: String,
        tolerance: f64,
    },
    /// A scene or checkpoint file that cannot be read (corrupt, truncated, wrong version).
    #[error("cannot read {path}: {reason}")]
    Format { path: String, reason: String },
    /// Operating-system I/O error.
    #[error("I/O error on {path}: {reason}")]
    Io { path: String, reason: String },
    /// Another rank failed (distributed runs: every rank reports the first failure).
    #[error("{message}")]
    Rank { message: String },
    /// A non-finite value appeared during a run (`body`: "DE", "FE node").
    #[error("numerical blow-up at step {step} (t = {time:e} s): {field} of {body} id {id} is {value}")]
    Numeric {
        step: u64,
        time: f64,
        field: String,
        body: String,
        id: u64,
        value: f64,
    },
    /// A finite element failed during a run (inverted, degenerate).
    #[error(
        "element failure at step {step} (t = {time:e} s): {kind} element id {element} of part \"{part}\" {reason}"
    )]
    Element {
        step: u64,
        time: f64,
        part: String,
        kind: String,
        element: u64,
        reason: String,
    },
}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, FracasError>;

impl FracasError {
    /// A scene error about `field` of item `id` (None for scene-wide settings).
    pub fn scene(
        field: impl Into<String>,
        id: Option<u64>,
        value: impl fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        FracasError::Scene {
            field: field.into(),
            id,
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// A file-format error for `path`.
    pub fn format(path: impl Into<String>, reason: impl Into<String>) -> Self {
        FracasError::Format {
            path: path.into(),
            reason: reason.into(),
        }
    }

    /// Wraps an I/O error on `path`.
    pub fn io(path: impl AsRef<std::path::Path>, err: std::io::Error) -> Self {
        FracasError::Io {
            path: path.as_ref().display().to_string(),
            reason: err.to_string(),
        }
    }
}
