//! The finite-element subsystem: explicit elements where the structure stays elastic or deforms
//! without fragmenting (tetrahedra T4 and T10, Belytschko–Lin–Tsay and C0-triangle shells,
//! elastic and J2 materials, rigid parts), with the DEs' time loop, energy balance, files and
//! determinism. It comes as new files implementing the contracts below and the subsystem
//! contract ([`crate::system::Subsystem`]):
//!
//! - an element type implements [`Element`] (`fe/element/tet4.rs`, `tet10.rs`, `shell_blt.rs`,
//!   `shell_tri.rs`): reference geometry, lumped masses, characteristic length, internal
//!   forces at its integration points;
//! - a material implements [`FeMaterial`] (`fe/material/elastic.rs`, `j2.rs`): the stress
//!   update at one integration point, its wave speed;
//! - elements are stored in groups of one (element type, material), at most a block of
//!   elements each, the kernel chosen once per group (OpenRadioss' element groups); every
//!   element writes its nodal forces to its own slots, summed per node in element order by the
//!   fixed-order gather ([`crate::core::incidence`]), so the FE forces inherit the bit-for-bit
//!   thread and rank invariance of the DE ones;
//! - the nodes are points for the integrator ([`crate::state::kinematics::Points`]; shell
//!   nodes with rotations), the meshes come from gmsh files ([`crate::io::msh`]).

use crate::core::vec3::V3;
use serde::{de::DeserializeOwned, Serialize};

/// A symmetric 3×3 tensor in Voigt order (xx, yy, zz, yz, xz, xy); strains with engineering
/// shears (γ = 2ε) [-], stresses [Pa].
pub type Voigt = [f64; 6];

/// The stress update of a material at one integration point.
pub trait FeMaterial {
    /// Constants.
    type Params: Copy + Send + Sync;
    /// History at one integration point (plastic strain, hardening), saved in checkpoints and
    /// migrations.
    type State: Copy + Default + Send + Sync + Serialize + DeserializeOwned;
    /// The Cauchy stress after the strain increment `de` over `dt` [s] from the state (updated);
    /// returns it and the plastic work density of the increment [Pa, J/m³].
    fn update(p: &Self::Params, s: &mut Self::State, de: &Voigt, dt: f64) -> (Voigt, f64);
    /// Density ρ [kg/m³].
    fn density(p: &Self::Params) -> f64;
    /// Dilatational wave speed √((λ + 2μ)/ρ), for the critical time step [m/s].
    fn wave_speed(p: &Self::Params) -> f64;
}

/// An element type.
pub trait Element {
    /// Nodes per element.
    const NODES: usize;
    /// Integration points per element.
    const POINTS: usize;
    /// VTK cell type of the element in the output pieces.
    const VTK_CELL: u8;
    /// What is computed once from the reference configuration (volume, shape-function
    /// gradients, …).
    type Geometry: Copy + Send + Sync;
    /// The reference geometry of an element with its NODES nodes at `x` [m]; an inverted or
    /// degenerate element is an error saying why.
    fn geometry(x: &[V3]) -> Result<Self::Geometry, &'static str>;
    /// Lumped mass of each node for density `rho` [kg/m³], into `m` (NODES entries, each
    /// > 0) [kg].
    fn lumped_masses(g: &Self::Geometry, rho: f64, m: &mut [f64]);
    /// Characteristic length of the element in the configuration `x`: its critical time step
    /// is this over the material's wave speed [m].
    fn characteristic_length(g: &Self::Geometry, x: &[V3]) -> f64;
    /// Internal nodal forces −∫Bᵀ·σ dV from the nodal positions `x` and velocities `v`,
    /// updating the material state at the POINTS integration points; writes NODES forces into
    /// `f` [N] and returns the internal work of the step [J]. An element inverted during the
    /// run is an error saying why.
    #[allow(clippy::too_many_arguments)]
    fn internal_forces<M: FeMaterial>(
        g: &Self::Geometry,
        x: &[V3],
        v: &[V3],
        p: &M::Params,
        state: &mut [M::State],
        dt: f64,
        f: &mut [V3],
    ) -> Result<f64, &'static str>;
}
