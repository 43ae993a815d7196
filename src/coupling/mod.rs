//! Couplings between subsystems, joined in the step between the velocity predict and the
//! position finish (`crate::pipeline`): the bridging domain between DEs and finite elements
//! (Xiao & Belytschko 2004; Frangin et al. 2006 for DEs and tetrahedra, Rousseau et al. 2010
//! for DEs and shells). A zone is its own object holding only its own data (weights, the
//! constraint operator G, the factored multiplier system A = G·M⁻¹·Gᵀ, the multipliers); it
//! borrows the two subsystems' points for the length of one call and never integrates.
//!
//! Here are their contract ([`VelocityCorrection`]), the zones between DEs and tetrahedra
//! ([`bridging`]) and the factored sparse SPD solver they use ([`spd`]).

pub mod bridging;
pub mod spd;

use crate::core::error::Result;
use crate::state::energy::Energy;
use crate::state::kinematics::Points;
use crate::system::StepCtx;

/// A constraint on the velocities of two subsystems' points, enforced between predict and
/// finish: after [`crate::system::Phase::Predict`] both hold v_{n+½}; `correct` changes them so
/// that the constraints hold (e.g. each overlap DE moves with the FE interpolation at its
/// position), adds the constraint work to `e` and returns the constraints enforced. Its
/// presence in the scene makes the pipeline split the integration
/// (`crate::model::ModelFacts::velocity_corrections`).
pub trait VelocityCorrection {
    /// Name in reports.
    fn name(&self) -> &'static str;
    /// Corrects the predicted velocities of `a` and `b`.
    fn correct(&mut self, a: Points, b: Points, ctx: &StepCtx, e: &mut Energy) -> Result<u64>;
}
