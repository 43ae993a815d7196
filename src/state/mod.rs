//! The state of what moves: field-per-array stores with no physics (spheres, walls) and the
//! energy accounts. Imports only `core`.

pub mod energy;
pub mod spheres;
