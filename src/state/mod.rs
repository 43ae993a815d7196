//! The state of what moves: field-per-array stores with no physics (spheres, walls), the view
//! of any set of points the integrator works on, and the energy accounts. Imports only `core`.

pub mod energy;
pub mod kinematics;
pub mod spheres;
