//! Interaction laws, each a pure kernel evaluated on one pair: geometry in, forces and updated
//! history out, unit-tested on hand-built pairs with analytic answers.

pub mod concrete;
pub mod contact;
pub mod interface;
pub mod solid;
pub mod steel;

use concrete::ConcreteMat;
use contact::{Bodies, FrictMat};
use steel::SteelMat;

use crate::core::vec3::V3;
use crate::state::energy::BondEnergy;
use serde::{de::DeserializeOwned, Serialize};

/// A material: YADE's FrictMat, cohesive concrete or reinforcing steel.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind")]
pub enum Material {
    /// Elastic-frictional (Cundall–Strack contacts).
    FrictMat(FrictMat),
    /// Cohesive concrete (links at t = 0, frictional contacts after).
    Concrete(ConcreteMat),
    /// Reinforcing steel (beam links along bars, frictional contacts otherwise).
    Steel(SteelMat),
}

impl Material {
    /// Name of the material.
    pub fn name(&self) -> &str {
        match self {
            Material::FrictMat(m) => &m.name,
            Material::Concrete(m) => &m.name,
            Material::Steel(m) => &m.name,
        }
    }
    /// Density [kg/m³].
    pub fn density(&self) -> f64 {
        match self {
            Material::FrictMat(m) => m.density,
            Material::Concrete(m) => m.density,
            Material::Steel(m) => m.density,
        }
    }

    /// The FrictMat this material behaves as in contacts with other materials.
    pub fn as_frict(&self) -> FrictMat {
        match self {
            Material::FrictMat(m) => m.clone(),
            Material::Concrete(m) => m.as_frict(),
            Material::Steel(m) => m.as_frict(),
        }
    }
}

impl From<SteelMat> for Material {
    fn from(m: SteelMat) -> Self {
        Material::Steel(m)
    }
}

impl From<FrictMat> for Material {
    fn from(m: FrictMat) -> Self {
        Material::FrictMat(m)
    }
}

impl From<ConcreteMat> for Material {
    fn from(m: ConcreteMat) -> Self {
        Material::Concrete(m)
    }
}

/// A pair law with history, evaluated by a bond store (`crate::de::bonds::Bonds`).
pub trait BondLaw {
    /// Constants of one bond (serialised bit for bit in checkpoints and migrations).
    type Params: Copy + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned;
    /// History of one bond.
    type State: Copy + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned;
    /// How a bond broke.
    type Mode: Copy + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned;
    /// Name of the stage, for reports ("steel beam links", …).
    const NAME: &'static str;
    /// Whether the bond is broken.
    fn broken(s: &Self::State) -> bool;
    /// Evaluates an intact bond of unit normal `n` (from 1 to 2) at centre distance `d`,
    /// radii `r1`, `r2`.
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        n: V3,
        d: f64,
        r1: f64,
        r2: f64,
        b: &Bodies,
        p: &Self::Params,
        s: &mut Self::State,
        dt: f64,
    ) -> (BondForce, BondEnergy, Option<Self::Mode>);
    /// Translational stiffnesses (normal, shear) [N/m] and lever arms of the shear force on
    /// each body [m], and the rotational stiffnesses (bending, twist) [N·m/rad], for the
    /// critical time step.
    fn stiffness(p: &Self::Params, d: f64, r1: f64, r2: f64) -> BondStiffness;
    /// Whether a bond of constants `p` may join DEs of materials `m1`, `m2` (indices into
    /// `mats`): the check of bonds installed from a checkpoint or a migration.
    fn joins(m1: u32, m2: u32, mats: &[Material], p: &Self::Params) -> bool;
}

/// Stiffnesses of one bond for [`crate::de::critical`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondStiffness {
    /// Normal and shear stiffness [N/m].
    pub kn: f64,
    /// See `kn`.
    pub ks: f64,
    /// Lever arms of the shear force on bodies 1, 2 [m].
    pub arms: [f64; 2],
    /// Relative-rotation stiffness across and along the normal [N·m/rad].
    pub k_bend: f64,
    /// See `k_bend`.
    pub k_twist: f64,
}

/// Force and torques of one bonded pair (a beam or interface link): `f` on body 1 (−f on
/// body 2), the torque on each body [N, N·m].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BondForce {
    /// Force on body 1 [N].
    pub f: V3,
    /// Torque on body 1 [N·m].
    pub t1: V3,
    /// Torque on body 2 [N·m].
    pub t2: V3,
}

/// Contact stiffnesses and friction (kn [N/m], ks [N/m], tan φ) of two bodies of radii r1, r2 [m]
/// (a wall takes the sphere's radius), by material pair:
/// - FrictMat–FrictMat: YADE's `Ip2_FrictMat_FrictMat_FrictPhys`;
/// - concrete–concrete: the micro–macro stiffnesses of a link of length r1 + r2 and section
///   π·min(r1, r2)² (the harmonic mean of each material's if they differ), friction angle Φc;
/// - any other pair (concrete–FrictMat, steel with anything): YADE's formula with each side's
///   FrictMat equivalent ([`Material::as_frict`]); steel DEs joined by a beam
///   link, and steel–concrete pairs joined by an interface link, have no contact while bonded.
pub fn pair_contact(m1: &Material, r1: f64, m2: &Material, r2: f64) -> (f64, f64, f64) {
    match (m1, m2) {
        (Material::FrictMat(a), Material::FrictMat(b)) => contact::frict_phys(a, r1, b, r2),
        (Material::Concrete(a), Material::Concrete(b)) => {
            let s = std::f64::consts::PI * r1.min(r2).powi(2);
            let (kna, ksa) = a.stiffness(s, r1 + r2);
            if a == b {
                (kna, ksa, a.residual_friction_angle.tan())
            } else {
                let (knb, ksb) = b.stiffness(s, r1 + r2);
                let h = |x: f64, y: f64| {
                    if x + y > 0.0 {
                        2.0 * x * y / (x + y)
                    } else {
                        0.0
                    }
                };
                (
                    h(kna, knb),
                    h(ksa, ksb),
                    a.residual_friction_angle
                        .min(b.residual_friction_angle)
                        .tan(),
                )
            }
        }
        // any other pair (steel included): YADE's formula with each side's FrictMat equivalent
        _ => contact::frict_phys(&m1.as_frict(), r1, &m2.as_frict(), r2),
    }
}
