//! fracas: discrete/finite element simulation of impacts on reinforced-concrete structures,
//! after the EUROPLEXUS DE/FE method, as a YADE plug-in (Python module) and an `mpirun`-able
//! binary. This is the DE engine core: rigid spheres, YADE's frictional contact law, walls,
//! leapfrog integration with rotations, Verlet neighbour lists, energy bookkeeping, scene
//! files, VTK output and checkpoints.
#![warn(missing_docs)]

pub mod contact;
pub mod core;
pub mod coupling;
pub mod de;
pub mod fe;
pub mod integrate;
pub mod io;
pub mod laws;
pub mod model;
pub mod neighbour;
pub mod parallel;
pub mod pipeline;
pub mod scene;
pub mod simulation;
pub mod state;
pub mod suite;
pub mod system;

#[cfg(feature = "python")]
mod python;

pub use crate::core::error::{FracasError, Result};
pub use scene::Scene;
pub use simulation::{LinkConstants, SimOptions, Simulation};
pub use state::energy::Energy;
