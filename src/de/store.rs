//! The pair-store contract: what the DE subsystem asks of every store of bonded pairs with
//! history (the cohesive links of concrete, the beam links of the bars, the steel–concrete
//! links). A store is made once at t = 0, sorted by rows, evaluated every step in a fixed
//! order, keeps a broken pair in its list (marked) so that per-DE sums keep their order and
//! bits, and logs its ruptures. A new bonded law is a store implementing this contract (most
//! simply a [`crate::laws::BondLaw`] in a [`super::bonds::Bonds`]) and one line in
//! [`super::DeSystem::stores`].

use crate::core::incidence::ForceSource;
use crate::core::vec3::{norm2, sub};
use crate::laws::BondStiffness;
use crate::state::energy::BondEnergy;
use crate::state::spheres::Spheres;

/// The pairs of a store and which are broken: what the contact lists need to leave bonded
/// pairs to their bond.
pub trait Bonded {
    /// Sphere rows (i < j) of every pair, intact or broken, sorted.
    fn pairs(&self) -> &[[u32; 2]];
    /// Whether pair `k` is broken.
    fn is_broken(&self, k: usize) -> bool;
}

/// What one step needs of a store.
#[derive(Debug, Clone, Copy)]
pub struct StoreCtx<'a> {
    /// Time step [s].
    pub dt: f64,
    /// Accumulate the stored (elastic) energy (dissipated terms are always counted).
    pub track_energy: bool,
    /// The DEs whose pairs' energies count (None: all).
    pub counted: Option<&'a [bool]>,
    /// Step and time of the evaluation, for the rupture log [s].
    pub step: u64,
    /// See `step`.
    pub time: f64,
}

/// A store of bonded pairs with history.
pub trait PairStore: Bonded + ForceSource {
    /// Name of its stage in reports.
    const NAME: &'static str;
    /// Intact pairs.
    fn intact(&self) -> usize;
    /// Evaluates every intact pair; returns the energy terms and the pairs in force, and logs
    /// this step's ruptures, whose pairs go to `broke` (in pair order).
    fn evaluate(
        &mut self,
        s: &Spheres,
        ctx: &StoreCtx,
        broke: &mut Vec<[u32; 2]>,
    ) -> (BondEnergy, u64);
    /// The stiffness of intact pair `k` in the current configuration, for the critical time
    /// step.
    fn stiffness(&self, k: usize, s: &Spheres) -> BondStiffness;
    /// Centre distance of the longest intact pair [m] (the reach a distributed run's halo
    /// must cover).
    fn longest(&self, s: &Spheres) -> f64 {
        self.pairs()
            .iter()
            .enumerate()
            .filter(|&(k, _)| !self.is_broken(k))
            .map(|(_, &[a, b])| norm2(sub(s.pos[b as usize], s.pos[a as usize])).sqrt())
            .fold(0.0, f64::max)
    }
}
