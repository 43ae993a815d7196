//! The pair-store contract: what the DE subsystem asks of every store of bonded pairs with
//! history (the cohesive links of concrete, the beam links of the bars, the steel–concrete
//! links). A store is made once at t = 0, sorted by rows, evaluated every step in a fixed
//! order, keeps a broken pair in its list (marked) so that per-DE sums keep their order and
//! bits, and logs its ruptures. A new bonded law is a store implementing this contract (most
//! simply a [`crate::laws::BondLaw`] in a [`super::bonds::Bonds`]) and one line in
//! [`super::DeSystem::visit_stores`].

use crate::core::incidence::ForceSource;
use crate::core::vec3::{norm2, sub, V3};
use crate::laws::{BondStiffness, Material};
use crate::state::energy::BondEnergy;
use crate::state::spheres::Spheres;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// One pair of a store: the rows of its two DEs (i < j), its constants and history. The one
/// record form of checkpoints and migrations (serde; postcard keeps every float's bits).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Record<P, S> {
    /// Sphere rows (i < j).
    pub pair: [u32; 2],
    /// Constants.
    pub params: P,
    /// History.
    pub state: S,
}

/// One rupture of a bonded pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Break<M> {
    /// Step at which it broke.
    pub step: u64,
    /// Time [s].
    pub time: f64,
    /// Body ids of the two DEs.
    pub ids: [u64; 2],
    /// How it broke.
    pub mode: M,
    /// Midpoint of the two centres [m].
    pub position: V3,
}

/// The records and rupture log of one store.
#[derive(Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct StoreRecords<S: PairStore> {
    /// Every pair, intact or broken.
    pub pairs: Vec<Record<S::Params, S::State>>,
    /// Ruptures, in order.
    pub breaks: Vec<Break<S::Mode>>,
}

impl<S: PairStore> Default for StoreRecords<S> {
    fn default() -> Self {
        StoreRecords {
            pairs: Vec::new(),
            breaks: Vec::new(),
        }
    }
}

impl<S: PairStore> Clone for StoreRecords<S> {
    fn clone(&self) -> Self {
        StoreRecords {
            pairs: self.pairs.clone(),
            breaks: self.breaks.clone(),
        }
    }
}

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
pub trait PairStore: Bonded + ForceSource + Sized {
    /// Name of its stage in reports.
    const NAME: &'static str;
    /// Constants of one pair.
    type Params: Copy + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned;
    /// History of one pair.
    type State: Copy + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned;
    /// How a pair broke.
    type Mode: Copy + Send + Sync + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned;
    /// Pair `k` as a record.
    fn record(&self, k: usize) -> Record<Self::Params, Self::State>;
    /// The rupture log, in order.
    fn breaks(&self) -> &[Break<Self::Mode>];
    /// Takes the rupture log out (the store logs on from empty).
    fn take_breaks(&mut self) -> Vec<Break<Self::Mode>>;
    /// A store of `records` (any order: sorted here) with the rupture log `breaks`, indexed
    /// for `n` DEs. The records' rows must be i < j < n, each pair once (checked by
    /// [`StoreRecords::check`]).
    fn from_records(
        records: Vec<Record<Self::Params, Self::State>>,
        breaks: Vec<Break<Self::Mode>>,
        n: usize,
    ) -> Self;
    /// Whether a pair of constants `p` may join DEs of materials `m1`, `m2` (indices into
    /// `mats`): the check of records installed from a checkpoint or a migration.
    fn joins(m1: u32, m2: u32, mats: &[Material], p: &Self::Params) -> bool;
    /// All of the store as records.
    fn to_records(&self) -> StoreRecords<Self> {
        StoreRecords {
            pairs: (0..self.pairs().len()).map(|k| self.record(k)).collect(),
            breaks: self.breaks().to_vec(),
        }
    }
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
    /// Calls `f(k)` for every pair k (intact or broken) of DE row `i`: as body 1, then as
    /// body 2, each in pair order.
    fn pairs_of(&self, i: usize, f: &mut dyn FnMut(usize));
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

impl<S: PairStore> StoreRecords<S> {
    /// Refuses records whose rows are not i < j of the DEs of `material` (one entry per DE,
    /// indices into `mats`) that the store's law joins, or that repeat a pair; `what` names the
    /// store in the message.
    pub fn check(&self, material: &[u32], mats: &[Material]) -> crate::core::error::Result<()> {
        let mut pairs: Vec<[u32; 2]> = self.pairs.iter().map(|r| r.pair).collect();
        pairs.sort_unstable();
        if let Some(w) = pairs.windows(2).find(|w| w[0] == w[1]) {
            return Err(crate::core::error::FracasError::scene(
                format!("saved {}", S::NAME),
                None,
                format!("rows {:?} twice", w[0]),
                "each pair once",
            ));
        }
        let mat = |i: u32| material.get(i as usize).copied();
        for r in &self.pairs {
            let [a, b] = r.pair;
            let ok = a < b
                && match (mat(a), mat(b)) {
                    (Some(x), Some(y)) => S::joins(x, y, mats, &r.params),
                    _ => false,
                };
            if !ok {
                return Err(crate::core::error::FracasError::scene(
                    format!("saved {}", S::NAME),
                    None,
                    format!("rows [{a}, {b}]"),
                    format!(
                        "rows i < j below {} of DEs whose materials the law joins",
                        material.len()
                    ),
                ));
            }
        }
        Ok(())
    }
}
