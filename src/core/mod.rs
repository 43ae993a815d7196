//! The bottom layer: small vectors and SIMD lanes, the error type, fixed work chunks. Imports
//! nothing from the crate.

pub mod error;
pub mod incidence;
pub mod lanes;
pub mod par;
pub mod vec3;
