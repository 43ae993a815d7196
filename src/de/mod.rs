//! The discrete-element subsystem.

pub mod bonds;
pub mod critical;
pub mod links;
pub mod rebar;
