//! The DE subsystem as records: one [`DeRow`] per DE and the [`PairRecords`] of its contacts
//! and stores, the one serialisable form (serde; postcard keeps every float's bits) that
//! checkpoints and MPI migrations use, with the operations a decomposition needs (route by
//! first DE, map rows, merge). Only this file and [`super::DeSystem`] name the stores.

use super::contacts::SavedContacts;
use super::store::{PairStore, StoreRecords};
use super::{bonds::Bonds, links::Links};
use crate::core::vec3::V3;
use crate::laws::interface::InterfaceLaw;
use crate::laws::steel::BeamLaw;
use crate::state::spheres::Spheres;
use serde::{Deserialize, Serialize};

/// One DE with what it carries of its stores (the cohesive-link counts that make its damage:
/// links at t = 0 and broken, including those no longer held by anyone).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeRow {
    /// Global body id.
    pub id: u64,
    /// Position [m], velocity [m/s], angular velocity [rad/s], principal inertia [kg·m²].
    pub pos: V3,
    /// See `pos`.
    pub vel: V3,
    /// See `pos`.
    pub ang_vel: V3,
    /// See `pos`.
    pub inertia: V3,
    /// Radius [m] and mass [kg].
    pub radius: f64,
    /// See `radius`.
    pub mass: f64,
    /// Material index.
    pub material: u32,
    /// Blocked DOFs.
    pub blocked: u8,
    /// Cohesive links at t = 0 and broken.
    pub link_counts: [u32; 2],
}

/// Spheres of DE rows (in their order) and their link counts.
pub fn spheres_of(rows: &[DeRow]) -> (Spheres, Vec<[u32; 2]>) {
    let mut sp = Spheres::default();
    for r in rows {
        sp.id.push(r.id);
        sp.pos.push(r.pos);
        sp.vel.push(r.vel);
        sp.ang_vel.push(r.ang_vel);
        sp.radius.push(r.radius);
        sp.mass.push(r.mass);
        sp.inertia.push(r.inertia);
        sp.material.push(r.material);
        sp.blocked.push(r.blocked);
    }
    (sp, rows.iter().map(|r| r.link_counts).collect())
}

/// The pair state of DEs: the contacts in force with their history, every store's pairs and
/// rupture logs. Rows are those of the DEs they belong with (sphere rows of one system, or
/// global rows in transit).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PairRecords {
    /// Sphere–sphere contacts in force: (rows i < j, history).
    pub contacts: SavedContacts,
    /// Sphere–wall contacts in force: ((wall, sphere row), history).
    pub wall_contacts: SavedContacts,
    /// Cohesive links.
    pub links: StoreRecords<Links>,
    /// Beam links of the bars.
    pub beams: StoreRecords<Bonds<BeamLaw>>,
    /// Steel–concrete links.
    pub interfaces: StoreRecords<Bonds<InterfaceLaw>>,
}

/// Calls `$m!(args…, field)` for the field of every store of [`PairRecords`], in store order:
/// the one list of the stores' records.
macro_rules! for_each_store {
    ($m:ident!($($a:tt)*)) => {
        $m!($($a)* links);
        $m!($($a)* beams);
        $m!($($a)* interfaces);
    };
}

/// Keeps the records whose rows all map, and maps them.
fn map_pairs<S: PairStore>(r: &mut StoreRecords<S>, f: &impl Fn(u32) -> Option<u32>) {
    r.pairs.retain_mut(|x| match (f(x.pair[0]), f(x.pair[1])) {
        (Some(a), Some(b)) => {
            x.pair = [a, b];
            true
        }
        _ => false,
    });
}

fn sort<S: PairStore>(r: &mut StoreRecords<S>) {
    r.pairs.sort_by_key(|x| x.pair);
    r.breaks.sort_by_key(|b| (b.step, b.ids));
}

impl PairRecords {
    /// Maps every DE row by `f`, dropping the records of which a row does not map (walls stay).
    pub fn map_rows(&mut self, f: impl Fn(u32) -> Option<u32>) {
        self.contacts.retain_mut(|(p, _)| match (f(p[0]), f(p[1])) {
            (Some(a), Some(b)) => {
                *p = [a, b];
                true
            }
            _ => false,
        });
        self.wall_contacts.retain_mut(|(p, _)| match f(p[1]) {
            Some(b) => {
                p[1] = b;
                true
            }
            None => false,
        });
        macro_rules! map {
            ($s:ident, $f:ident, $store:ident) => {
                map_pairs(&mut $s.$store, &$f)
            };
        }
        for_each_store!(map!(self, f,));
    }

    /// Keeps the store pairs (not the contacts) whose rows `keep` accepts.
    pub fn retain_bonds(&mut self, keep: impl Fn([u32; 2]) -> bool) {
        macro_rules! retain {
            ($s:ident, $k:ident, $store:ident) => {
                $s.$store.pairs.retain(|x| $k(x.pair))
            };
        }
        for_each_store!(retain!(self, keep,));
    }

    /// Keeps the ruptures whose DE ids `keep` accepts.
    pub fn retain_breaks(&mut self, keep: impl Fn(&[u64; 2]) -> bool) {
        macro_rules! retain {
            ($s:ident, $k:ident, $store:ident) => {
                $s.$store.breaks.retain(|x| $k(&x.ids))
            };
        }
        for_each_store!(retain!(self, keep,));
    }

    /// Takes out the store pairs (not the contacts) whose first row `ours` accepts and whose
    /// second row is not `present`: pairs that only the owner of their first DE carries
    /// forward (a broken link between DEs that separated beyond a rank's reach), kept aside
    /// so that a gathered state holds every pair whatever the decomposition.
    pub fn take_dangling(
        &mut self,
        ours: impl Fn(u32) -> bool,
        present: impl Fn(u32) -> bool,
    ) -> PairRecords {
        let mut out = PairRecords::default();
        macro_rules! take {
            ($s:ident, $o:ident, $store:ident) => {
                let (away, kept) = std::mem::take(&mut $s.$store.pairs)
                    .into_iter()
                    .partition(|x| ours(x.pair[0]) && !present(x.pair[1]));
                $s.$store.pairs = kept;
                $o.$store.pairs = away;
            };
        }
        for_each_store!(take!(self, out,));
        out
    }

    /// Appends `other`'s records and ruptures.
    pub fn append(&mut self, mut other: PairRecords) {
        self.contacts.append(&mut other.contacts);
        self.wall_contacts.append(&mut other.wall_contacts);
        macro_rules! append {
            ($s:ident, $o:ident, $store:ident) => {
                $s.$store.pairs.append(&mut $o.$store.pairs);
                $s.$store.breaks.append(&mut $o.$store.breaks);
            };
        }
        for_each_store!(append!(self, other,));
    }

    /// Sorts the records by rows and the ruptures by (step, ids): the order stores are built
    /// in, whatever the order of arrival.
    pub fn sort(&mut self) {
        self.contacts.sort_by_key(|(p, _)| *p);
        self.wall_contacts.sort_by_key(|(p, _)| *p);
        macro_rules! sort {
            ($s:ident, $store:ident) => {
                sort(&mut $s.$store)
            };
        }
        for_each_store!(sort!(self,));
    }

    /// The records (not the ruptures) split over `n` destinations: each record goes to every
    /// destination of its first DE (the sphere of a wall contact), `dests[row]`.
    pub fn route(&self, dests: &[Vec<u32>], n: usize) -> Vec<PairRecords> {
        let mut out = vec![PairRecords::default(); n];
        for c in &self.contacts {
            for &d in &dests[c.0[0] as usize] {
                out[d as usize].contacts.push(*c);
            }
        }
        for c in &self.wall_contacts {
            for &d in &dests[c.0[1] as usize] {
                out[d as usize].wall_contacts.push(*c);
            }
        }
        macro_rules! route {
            ($s:ident, $out:ident, $dests:ident, $store:ident) => {
                for r in &$s.$store.pairs {
                    for &d in &$dests[r.pair[0] as usize] {
                        $out[d as usize].$store.pairs.push(*r);
                    }
                }
            };
        }
        for_each_store!(route!(self, out, dests,));
        out
    }

    /// Takes the rupture logs out (returned as records with no pairs).
    pub fn take_breaks(&mut self) -> PairRecords {
        let mut out = PairRecords::default();
        macro_rules! take {
            ($s:ident, $o:ident, $store:ident) => {
                $o.$store.breaks = std::mem::take(&mut $s.$store.breaks)
            };
        }
        for_each_store!(take!(self, out,));
        out
    }
}
