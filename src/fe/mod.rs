//! The finite-element subsystem: explicit elements where the structure stays elastic or deforms
//! without fragmenting (tetrahedra T4 and T10, Belytschko–Lin–Tsay and C0-triangle shells,
//! elastic and J2 materials, rigid parts), with the DEs' time loop, energy balance, files and
//! determinism.
//!
//! - an element type implements [`element::Solid`] or [`element::Shell`] (`fe/element/`);
//! - a material is a [`crate::laws::solid::SolidMat`] (stress update at one integration point);
//! - elements are stored in groups of one (element type, material, properties), the kernel
//!   chosen once per group (OpenRadioss' element groups); every element writes its nodal
//!   forces to its own slots, summed per node in element order by the fixed-order gather
//!   ([`crate::core::incidence`]), so the FE forces inherit the bit-for-bit thread and rank
//!   invariance of the DE ones;
//! - the nodes are points for the integrator ([`crate::state::kinematics::Points`]; shell
//!   nodes with rotations), the meshes come from gmsh files.

pub mod element;
