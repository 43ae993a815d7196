//! The bottom layer: small vectors and SIMD lanes, small matrices (nalgebra), the error
//! type, fixed work chunks and the one fixed-order incidence and gather. Imports nothing from
//! the crate.

pub mod error;
pub mod incidence;
pub mod lanes;
pub mod math;
pub mod par;
pub mod vec3;
