//! Contact between finite-element surfaces and DEs, and between FE surfaces, by pinballs
//! (Belytschko & Neal 1991; Casadei's hierarchic pinballs, 2003): spheres embedded in the
//! surface faces of tetrahedra and in shell elements (both sides), found by the engine's
//! neighbour search over balls (the DEs' grid and Verlet skin), the contact enforced by
//! Lagrange multipliers (or a penalty), the reactions spread to the face nodes by the shape
//! functions at the pinball centre through the fixed-order gather. The sets come with the FE
//! subsystem; here is their contract.

use crate::core::vec3::V3;

/// Pinballs on the faces of FE surfaces.
pub trait Pinballs {
    /// Centres [m] and radii [m] of the pinballs, in the configuration of the last update:
    /// balls for the neighbour search.
    fn balls(&self) -> (&[V3], &[f64]);
    /// Moves the pinballs with their faces' nodes at `nodes` [m].
    fn update(&mut self, nodes: &[V3]);
    /// Spreads the force `f` [N] acting at pinball `k`'s centre over its face's nodes
    /// (shape functions at the centre): calls `to(node, share)` once per node, in a fixed order.
    fn spread(&self, k: usize, f: V3, to: &mut dyn FnMut(usize, V3));
}
