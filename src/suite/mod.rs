//! Check suites that run whole scenes and report against thresholds: [`stability`] (hard
//! cases stay numerically stable), on the deterministic scenes of [`scenes`] that the
//! integration tests share.

pub mod scenes;
pub mod stability;
