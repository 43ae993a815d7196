//! Frictional contacts of the DEs (YADE's Cundall–Strack law, [`crate::laws::contact`]):
//! sphere–sphere and sphere–wall pairs from the Verlet lists, their history carried across list
//! rebuilds, the pairs held by an intact bond left to the bond (no contact law for them), and
//! the per-DE incidence of the pairs in canonical order (pair order, then walls) for the
//! gather.

use super::store::Bonded;
use crate::core::incidence::{ForceSource, Incidence};
use crate::core::par::CHUNK;
use crate::core::vec3::{add, norm2, scale, sub, V3};
use crate::laws::contact::{cundall_strack, Bodies, ContactEnergy, ContactHistory, PairForce};
use crate::laws::{pair_contact, Material};
use crate::neighbour::NeighbourList;
use crate::state::energy::Energy;
use crate::state::spheres::{Spheres, Wall};
use rayon::prelude::*;

/// Saved history of the contacts in force, for checkpoints and migration: (pair, history).
pub type SavedContacts = Vec<([u32; 2], ContactHistory)>;

/// Pair lists, their history and per-step outputs (parallel to the lists).
#[derive(Debug, Default)]
pub struct Contacts {
    nl: NeighbourList,
    hist: Vec<ContactHistory>,
    out: Vec<PairForce>,
    wall_hist: Vec<ContactHistory>,
    wall_out: Vec<PairForce>,
    /// Force of the DEs on each wall at the last evaluation [N].
    pub wall_force: Vec<V3>,
    /// Pairs of the sphere list held by an intact bond (no contact law for them).
    bonded: Vec<bool>,
    /// Per-DE entries (pair index << 2 | kind), kind 0: body 1 of a sphere pair, 1: body 2,
    /// 2: sphere of a wall pair; bonded pairs are left out (their force is zero).
    incidence: Incidence,
    /// A bond broke since the entries were made: they must be made again.
    stale: bool,
    chunk_energy: Vec<(ContactEnergy, u64)>,
    spare_pairs: Vec<[u32; 2]>,
    spare_wall_pairs: Vec<[u32; 2]>,
    spare_hist: Vec<ContactHistory>,
}

/// Carries the history of pairs present in both sorted lists.
fn carry_history(
    old: &[[u32; 2]],
    old_h: &[ContactHistory],
    new: &[[u32; 2]],
    new_h: &mut Vec<ContactHistory>,
) {
    new_h.clear();
    new_h.resize(new.len(), ContactHistory::default());
    let mut a = 0;
    for (k, p) in new.iter().enumerate() {
        while a < old.len() && old[a] < *p {
            debug_assert!(
                !old_h[a].active,
                "contact {:?} lost by the neighbour search",
                old[a]
            );
            a += 1;
        }
        if a < old.len() && old[a] == *p {
            new_h[k] = old_h[a];
            a += 1;
        }
    }
}

/// Marks the entries of the sorted `pairs` that are among the sorted pairs of `store` and
/// intact.
fn mark_bonded(pairs: &[[u32; 2]], store: &dyn Bonded, bonded: &mut [bool]) {
    let bonds = store.pairs();
    if bonds.is_empty() {
        return;
    }
    let mut a = 0;
    for (k, p) in pairs.iter().enumerate() {
        while a < bonds.len() && bonds[a] < *p {
            a += 1;
        }
        if a < bonds.len() && bonds[a] == *p && !store.is_broken(a) {
            bonded[k] = true;
        }
    }
}

impl Contacts {
    /// No contacts yet, Verlet lists with skin `skin` [m] for `walls` walls.
    pub fn new(skin: f64, walls: usize) -> Self {
        Contacts {
            nl: NeighbourList::new(skin, 1.0),
            wall_force: vec![[0.0; 3]; walls],
            ..Default::default()
        }
    }

    /// Verlet skin [m].
    pub fn skin(&self) -> f64 {
        self.nl.skin()
    }

    /// Number of list builds so far.
    pub fn builds(&self) -> u64 {
        self.nl.builds
    }

    /// Positions at the last list build.
    pub fn reference_positions(&self) -> &[V3] {
        self.nl.reference_positions()
    }

    /// Whether the lists must be rebuilt (see [`NeighbourList::needs_rebuild`]).
    pub fn needs_rebuild(&self, max_disp2: f64, walls: &[Wall]) -> bool {
        self.nl.needs_rebuild(max_disp2, walls)
    }

    /// Rebuilds the lists from the current positions, carries the history of the pairs still
    /// listed, marks the pairs held by an intact bond of `stores`, and makes the per-DE entries.
    pub fn rebuild(&mut self, s: &Spheres, walls: &[Wall], stores: &[&dyn Bonded]) {
        std::mem::swap(&mut self.nl.pairs, &mut self.spare_pairs);
        std::mem::swap(&mut self.nl.wall_pairs, &mut self.spare_wall_pairs);
        self.nl.build(&s.pos, &s.radius, walls);
        carry_history(
            &self.spare_pairs,
            &self.hist,
            &self.nl.pairs,
            &mut self.spare_hist,
        );
        std::mem::swap(&mut self.hist, &mut self.spare_hist);
        carry_history(
            &self.spare_wall_pairs,
            &self.wall_hist,
            &self.nl.wall_pairs,
            &mut self.spare_hist,
        );
        std::mem::swap(&mut self.wall_hist, &mut self.spare_hist);
        self.out.clear();
        self.out.resize(self.nl.pairs.len(), PairForce::default());
        // pairs held by an intact bond (both lists sorted: merge)
        self.bonded.clear();
        self.bonded.resize(self.nl.pairs.len(), false);
        for store in stores {
            mark_bonded(&self.nl.pairs, *store, &mut self.bonded);
        }
        self.wall_out.clear();
        self.wall_out
            .resize(self.nl.wall_pairs.len(), PairForce::default());
        self.index(s.len());
    }

    /// Per-DE entries of the contacts in canonical order (pair order, then wall pairs),
    /// without the pairs held by an intact bond.
    fn index(&mut self, n: usize) {
        self.stale = false;
        let (pairs, walls, bonded) = (&self.nl.pairs, &self.nl.wall_pairs, &self.bonded);
        self.incidence.build(n, |visit| {
            for (k, &[i, j]) in pairs.iter().enumerate() {
                if !bonded[k] {
                    visit(i, (k as u32) << 2);
                    visit(j, (k as u32) << 2 | 1);
                }
            }
            for (k, &[_, i]) in walls.iter().enumerate() {
                visit(i, (k as u32) << 2 | 2);
            }
        });
    }

    /// Makes the entries again if a bond broke since they were made (before a gather).
    pub fn refresh(&mut self, n: usize) {
        if self.stale {
            self.index(n);
        }
    }

    /// Makes the `pairs` (sorted or not; those not listed are ignored) frictional contacts from
    /// now on: their bond broke.
    pub fn unbond(&mut self, pairs: &[[u32; 2]]) {
        for p in pairs {
            if let Ok(k) = self.nl.pairs.binary_search(p) {
                self.bonded[k] = false;
                self.stale = true;
            }
        }
    }

    /// Evaluates the sphere–sphere pairs (parallel chunks of [`CHUNK`] pairs); adds the energy
    /// terms of the pairs whose first DE is `counted` (None: all) to `e`; returns the contacts
    /// in force.
    pub fn spheres(
        &mut self,
        s: &Spheres,
        mats: &[Material],
        dt: f64,
        counted: Option<&[bool]>,
        e: &mut Energy,
    ) -> u64 {
        let np = self.nl.pairs.len();
        self.chunk_energy.clear();
        self.chunk_energy
            .resize(np.div_ceil(CHUNK), Default::default());
        self.nl
            .pairs
            .par_chunks(CHUNK)
            .zip(self.bonded.par_chunks(CHUNK))
            .zip(self.hist.par_chunks_mut(CHUNK))
            .zip(self.out.par_chunks_mut(CHUNK))
            .zip(self.chunk_energy.par_iter_mut())
            .for_each(|((((pairs, bonded), hist), out), (energy, active))| {
                *energy = ContactEnergy::default();
                *active = 0;
                if bonded.iter().all(|&b| b) {
                    return; // (a scan the compiler vectorizes: cohesive blocks are all bonded)
                }
                for k in 0..pairs.len() {
                    if bonded[k] {
                        continue; // the bond carries this pair (its slot stays zero)
                    }
                    let [i, j] = pairs[k];
                    let (i, j) = (i as usize, j as usize);
                    let d = sub(s.pos[j], s.pos[i]);
                    let d2 = norm2(d);
                    let rs = s.radius[i] + s.radius[j];
                    let h = &mut hist[k];
                    let is_new = !h.active;
                    if is_new {
                        if d2 > rs * rs {
                            out[k] = PairForce::default();
                            continue;
                        }
                        let (kn, ks, tan_phi) = pair_contact(
                            &mats[s.material[i] as usize],
                            s.radius[i],
                            &mats[s.material[j] as usize],
                            s.radius[j],
                        );
                        *h = ContactHistory {
                            active: true,
                            kn,
                            ks,
                            tan_phi,
                            ..Default::default()
                        };
                    }
                    let dist = d2.sqrt();
                    let un = rs - dist;
                    if un < 0.0 {
                        *h = ContactHistory::default();
                        out[k] = PairForce::default();
                        continue;
                    }
                    let n = [d[0] / dist, d[1] / dist, d[2] / dist];
                    let b = Bodies {
                        v1: s.vel[i],
                        w1: s.ang_vel[i],
                        v2: s.vel[j],
                        w2: s.ang_vel[j],
                    };
                    let (pf, ce) =
                        cundall_strack(n, un, s.radius[i], s.radius[j], &b, h, is_new, dt);
                    out[k] = pf;
                    if counted.is_none_or(|c| c[i]) {
                        *energy += ce;
                    }
                    *active += 1;
                }
            });
        let mut active = 0;
        for (ce, a) in &self.chunk_energy {
            e.elastic += ce.elastic;
            e.friction += ce.friction;
            active += a;
        }
        active
    }

    /// Evaluates the sphere–wall pairs and sums the DEs' force on each wall; energy terms and
    /// wall forces of the `counted` DEs (None: all); returns the contacts in force.
    pub fn walls(
        &mut self,
        s: &Spheres,
        mats: &[Material],
        walls: &[Wall],
        dt: f64,
        counted: Option<&[bool]>,
        e: &mut Energy,
    ) -> u64 {
        let mut active = 0;
        for f in &mut self.wall_force {
            *f = [0.0; 3];
        }
        for (k, &[w, i]) in self.nl.wall_pairs.iter().enumerate() {
            let (w, i) = (w as usize, i as usize);
            let wall = &walls[w];
            let ax = wall.axis as usize;
            let r = s.radius[i];
            let dist = s.pos[i][ax] - wall.position;
            let h = &mut self.wall_hist[k];
            let is_new = !h.active;
            if is_new {
                if dist.abs() > r {
                    self.wall_out[k] = PairForce::default();
                    continue;
                }
                let (kn, ks, tan_phi) = pair_contact(
                    &mats[wall.material as usize],
                    r,
                    &mats[s.material[i] as usize],
                    r,
                );
                *h = ContactHistory {
                    active: true,
                    kn,
                    ks,
                    tan_phi,
                    ..Default::default()
                };
            }
            let un = -(dist.abs() - r);
            if un < 0.0 {
                *h = ContactHistory::default();
                self.wall_out[k] = PairForce::default();
                continue;
            }
            let mut n = [0.0; 3];
            n[ax] = match wall.sense {
                0 if dist > 0.0 => 1.0,
                0 => -1.0,
                1 => 1.0,
                _ => -1.0,
            };
            let mut wv = [0.0; 3];
            wv[ax] = wall.velocity;
            let b = Bodies {
                v1: wv,
                w1: [0.0; 3],
                v2: s.vel[i],
                w2: s.ang_vel[i],
            };
            let (pf, ce) = cundall_strack(n, un, r, r, &b, h, is_new, dt);
            self.wall_out[k] = pf;
            if counted.is_none_or(|c| c[i]) {
                self.wall_force[w] = add(self.wall_force[w], pf.f);
                e.elastic += ce.elastic;
                e.friction += ce.friction;
            }
            active += 1;
        }
        active
    }

    /// Candidate sphere pairs of the Verlet list (the contacts in force among them).
    pub fn candidates(&self) -> &[[u32; 2]] {
        &self.nl.pairs
    }

    /// Number of contacts in force (sphere–sphere, sphere–wall).
    pub fn count(&self) -> (usize, usize) {
        (
            self.hist.iter().filter(|h| h.active).count(),
            self.wall_hist.iter().filter(|h| h.active).count(),
        )
    }

    /// Contacts in force with their history: (sphere pairs, (wall, sphere) pairs).
    pub fn saved(&self) -> (SavedContacts, SavedContacts) {
        let take = |p: &[[u32; 2]], h: &[ContactHistory]| {
            p.iter()
                .zip(h)
                .filter(|(_, h)| h.active)
                .map(|(p, h)| (*p, *h))
                .collect::<Vec<_>>()
        };
        (
            take(&self.nl.pairs, &self.hist),
            take(&self.nl.wall_pairs, &self.wall_hist),
        )
    }

    /// Re-attaches saved contacts (sorted, in force) to the pairs of freshly built lists;
    /// returns how many found their pair (those out of the lists' reach are dropped).
    pub fn reattach(&mut self, saved: (SavedContacts, SavedContacts)) -> usize {
        let (sp, wp) = saved;
        let (pairs, hist): (Vec<_>, Vec<_>) = sp.into_iter().unzip();
        let (wpairs, whist): (Vec<_>, Vec<_>) = wp.into_iter().unzip();
        carry_history(&pairs, &hist, &self.nl.pairs, &mut self.hist);
        carry_history(&wpairs, &whist, &self.nl.wall_pairs, &mut self.wall_hist);
        let (a, b) = self.count();
        a + b
    }
}

impl ForceSource for Contacts {
    fn active(&self) -> bool {
        true
    }

    /// Σ over DE i's contact entries in canonical order: +f and a1·c as body 1, −f and a2·c as
    /// body 2 of a sphere pair or as the sphere of a wall pair.
    #[inline(always)]
    fn add_forces(&self, i: usize, f: &mut V3, t: &mut V3) {
        for &e in self.incidence.row(i) {
            let idx = (e >> 2) as usize;
            match e & 3 {
                0 => {
                    let p = &self.out[idx];
                    *f = add(*f, p.f);
                    *t = add(*t, scale(p.c, p.a1));
                }
                1 => {
                    let p = &self.out[idx];
                    *f = sub(*f, p.f);
                    *t = add(*t, scale(p.c, p.a2));
                }
                _ => {
                    let p = &self.wall_out[idx];
                    *f = sub(*f, p.f);
                    *t = add(*t, scale(p.c, p.a2));
                }
            }
        }
    }
}
