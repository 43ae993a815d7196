//! Frictional contacts of the DEs (YADE's Cundall–Strack law, [`crate::laws::contact`]):
//! sphere–sphere and sphere–wall pairs from the Verlet lists, their history carried across list
//! rebuilds, the pairs held by an intact bond left to the bond (no contact law for them), and
//! the per-DE incidence of the pairs in canonical order (pair order, then walls) for the
//! gather.
//!
//! The history of the sphere pairs is stored in blocks of [`W`] pairs of the Verlet list, field
//! by field, and the law runs on a block's lanes [`Lanes::N`] at a time
//! ([`crate::laws::contact::cundall_strack`] over [`crate::core::lanes::Real`]): 4 in an AVX2
//! register where the CPU has them, all 8 as [`F8`] arrays elsewhere. A lane is a pair of the
//! list; lanes out of contact, held by a bond or past the last pair are masked, and contacts
//! are created (first touch, constants from [`pair_contact`]) and erased (u_N < 0) lane by
//! lane. Every lane computes the bits of the law on one pair (`f64`), whatever the instruction
//! set (tested below). The wall pairs, a few per DE of the boundary, run the law on `f64`.
//!
//! The kernel takes the pairs in its own order, made at each list build: the contacts in force
//! first, then the other free pairs, then those held by a bond (see [`Contacts::place`]), so
//! that a packing at rest fills whole blocks with contacts and leaves the rest to the distance
//! test alone. What each pair gives its two bodies is left in a per-pair [`Slot`] (exact zeros
//! out of contact), which the gather sums DE by DE in the canonical order of the incidence;
//! the energy terms are left per pair too and summed in pair order. Nothing therefore depends
//! on the kernel's order.

use super::critical::{contact_weight, Partner};
use super::store::Bonded;
use crate::core::incidence::{ForceSource, Incidence};
use crate::core::lanes::{gather3, lane, Lanes, F8, W};
use crate::core::par::CHUNK;
use crate::core::vec3::{add, norm2, select, sub, V3};
use crate::laws::contact::{cundall_strack, Bodies, ContactEnergy, ContactHistory, PairForce};
use crate::laws::{pair_contact, Material};
use crate::neighbour::NeighbourList;
use crate::state::energy::Energy;
use crate::state::spheres::{Spheres, Wall};
use rayon::prelude::*;

/// Saved history of the contacts in force, for checkpoints and migration: (pair, history).
pub type SavedContacts = Vec<([u32; 2], ContactHistory)>;

/// History and constants of [`W`] consecutive sphere pairs of the Verlet list, lane by lane
/// (pair k is lane k % W of block k / W): the form the kernel loads and stores whole. Lanes
/// not in contact hold the empty history.
#[derive(Debug, Clone, Copy, Default)]
struct Block {
    normal: [F8; 3],
    shear: [F8; 3],
    kn: F8,
    ks: F8,
    tan_phi: F8,
    /// Lane bits: contact in force.
    active: u8,
    /// Lane bits: left out by the law (a pair held by an intact bond, padding past the last
    /// pair).
    off: u8,
    /// Lane bits: in contact at some evaluation since the pair was listed (kept across list
    /// builds): the pairs the per-DE entries hold (the others' slots are exact zeros).
    touched: u8,
}

impl Block {
    /// History of lane l.
    fn history(&self, l: usize) -> ContactHistory {
        ContactHistory {
            active: self.active >> l & 1 != 0,
            normal: lane(&self.normal, l),
            shear: lane(&self.shear, l),
            kn: self.kn.0[l],
            ks: self.ks.0[l],
            tan_phi: self.tan_phi.0[l],
        }
    }

    /// Sets the history of lane l.
    fn set_history(&mut self, l: usize, h: &ContactHistory) {
        for c in 0..3 {
            self.normal[c].0[l] = h.normal[c];
            self.shear[c].0[l] = h.shear[c];
        }
        self.kn.0[l] = h.kn;
        self.ks.0[l] = h.ks;
        self.tan_phi.0[l] = h.tan_phi;
        self.active = self.active & !(1 << l) | (h.active as u8) << l;
    }
}

/// Empty blocks for `n` pairs (the lanes past the last pair off).
fn empty_blocks(n: usize, blocks: &mut Vec<Block>) {
    let nb = n.div_ceil(W);
    blocks.clear();
    blocks.resize(nb, Block::default());
    if let Some(b) = blocks.last_mut() {
        b.off = !((1u16 << (n - (nb - 1) * W)) - 1) as u8;
    }
}

/// What a pair gives its bodies at the last evaluation, as the gather reads it: row 0 is
/// (f, a1), row 1 (c, a2) (see [`PairForce`]: body 1 receives f and the torque a1·c, body 2
/// −f and a2·c) [N, m, N, m]; exact zeros for a pair out of contact. One cache line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(C, align(64))]
struct Slot([[f64; 4]; 2]);

impl From<PairForce> for Slot {
    fn from(p: PairForce) -> Slot {
        let ([f0, f1, f2], [c0, c1, c2]) = (p.f, p.c);
        Slot([[f0, f1, f2, p.a1], [c0, c1, c2, p.a2]])
    }
}

/// Sphere pairs evaluated per parallel task, and summed per task for the energy terms (in pair
/// order, so that nothing depends on the thread count).
const TASK_PAIRS: usize = CHUNK;

/// Blocks per task.
const TASK_BLOCKS: usize = TASK_PAIRS / W;

/// Pair lists, their history and per-step outputs.
#[derive(Debug, Default)]
pub struct Contacts {
    nl: NeighbourList,
    /// The sphere pairs in the kernel's order, padded to whole blocks with the last.
    pairs: Vec<[u32; 2]>,
    /// Place of each pair of the list in the kernel's order.
    slot_of: Vec<u32>,
    /// History of the sphere pairs in the kernel's order, [`W`] per block.
    blocks: Vec<Block>,
    wall_hist: Vec<ContactHistory>,
    /// Slots of the sphere pairs (kernel's order, padding included), then of the wall pairs.
    out: Vec<Slot>,
    /// Energy terms (elastic, friction) of the sphere pairs in force at the last evaluation
    /// with energies, kernel's order (zeros for pairs whose first DE is not counted) [J].
    energy: Vec<[f64; 2]>,
    /// Force of the DEs on each wall at the last evaluation [N].
    pub wall_force: Vec<V3>,
    /// The DEs' bridging weights (empty: 1): a contact formed between rows i and j has the
    /// contact law's stiffnesses times ½·(w_i + w_j) ([`crate::de::DeSystem::weigh`]).
    pub weight: Vec<f64>,
    /// Per-DE entries (slot << 1 | side), side 0: body 1 of a sphere pair, 1: body 2 or the
    /// sphere of a wall pair: the free sphere pairs that touched since they were listed (the
    /// others' slots are exact zeros, which change no sum; their rows keep room for them) and
    /// the wall pairs.
    incidence: Incidence,
    /// Pair of the list in each slot of the kernel's order.
    canon: Vec<u32>,
    /// Per task of the last evaluation of the sphere pairs ([`Tally`]).
    tallies: Vec<Tally>,
    /// The wall pairs whose contact formed at the last evaluation of the wall pairs.
    walls_formed: Vec<u32>,
    /// Energy terms per task of [`TASK_PAIRS`] pairs of the list.
    task_energy: Vec<ContactEnergy>,
    /// For [`Contacts::place`], in list order: the history, whether held by a bond, whether it
    /// touched since it was listed.
    carried: Vec<ContactHistory>,
    held: Vec<bool>,
    touched: Vec<bool>,
    spare_pairs: Vec<[u32; 2]>,
    spare_wall_pairs: Vec<[u32; 2]>,
    spare_wall_hist: Vec<ContactHistory>,
}

/// Calls `carry(a, k)` for every pair present in both sorted lists (old[a] == new[k]);
/// `active(a)`: whether old pair a is a contact in force (none may be missing from `new`).
fn carry_over(
    old: &[[u32; 2]],
    new: &[[u32; 2]],
    active: impl Fn(usize) -> bool,
    mut carry: impl FnMut(usize, usize),
) {
    let mut a = 0;
    for (k, p) in new.iter().enumerate() {
        while a < old.len() && old[a] < *p {
            debug_assert!(
                !active(a),
                "contact {:?} lost by the neighbour search",
                old[a]
            );
            a += 1;
        }
        if a < old.len() && old[a] == *p {
            carry(a, k);
            a += 1;
        }
    }
}

/// Calls `mark(k)` for the entries k of the sorted `pairs` that are among the sorted pairs of
/// `store` and intact.
fn mark_bonded(pairs: &[[u32; 2]], store: &dyn Bonded, mut mark: impl FnMut(usize)) {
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
            mark(k);
        }
    }
}

/// What every task of a step reads.
struct StepInput<'a> {
    s: &'a Spheres,
    mats: &'a [Material],
    /// The DEs' bridging weights (empty: 1), which scale the contacts they form.
    weight: &'a [f64],
    pairs: &'a [[u32; 2]],
    dt: f64,
    /// Compute the energy terms.
    energy: bool,
    /// The DEs whose pairs' energies count (None: all; the others' are zeros).
    counted: Option<&'a [bool]>,
}

/// What one task counts of its pairs at an evaluation.
#[derive(Debug, Clone, Default, PartialEq)]
struct Tally {
    /// Contacts in force.
    in_force: u64,
    /// Slots of the pairs that touched for the first time since they were listed (their
    /// entries are added before the gather, [`Contacts::refresh`], which empties this).
    firsts: Vec<u32>,
    /// Slots of the pairs whose contact formed at this evaluation (the stiffness of their
    /// DEs rose: [`Contacts::formed`]).
    formed: Vec<u32>,
}

/// What one task writes: its blocks (the first is block b0), their slots and energy terms,
/// and its [`Tally`].
struct Task<'a> {
    b0: usize,
    blocks: &'a mut [Block],
    out: &'a mut [Slot],
    energy: &'a mut [[f64; 2]],
    tally: &'a mut Tally,
}

/// Evaluates the blocks of a task with AVX2 where the CPU has it (every path computes the same
/// bits: see [`crate::core::lanes`]).
fn evaluate_blocks(x: &StepInput, task: &mut Task) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has the features the function is compiled for.
            return unsafe { blocks_avx2(x, task) };
        }
    }
    blocks_simd::<F8>(x, task)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx")]
unsafe fn blocks_avx2(x: &StepInput, task: &mut Task) {
    blocks_simd::<crate::core::lanes::avx::A4>(x, task)
}

/// [`evaluate_blocks`] on lanes `T`, on the instruction set of the caller: per lane, what the
/// law does to one pair (create on first touch, erase when u_N < 0, else evaluate).
#[inline(always)]
fn blocks_simd<T: Lanes>(x: &StepInput, task: &mut Task) {
    let StepInput {
        s,
        mats,
        weight,
        pairs,
        dt,
        energy,
        counted,
    } = *x;
    let Task {
        b0,
        ref mut blocks,
        ref mut out,
        energy: ref mut terms,
        ref mut tally,
    } = *task;
    let zero = T::splat(0.0);
    // arrays cut to n: one bounds check per row instead of one per array
    let n = s.len();
    let (pos, vel, ang_vel, radius) = (&s.pos[..n], &s.vel[..n], &s.ang_vel[..n], &s.radius[..n]);
    let ld3 = |x: &[F8; 3], at: usize| std::array::from_fn(|c| T::load(&x[c], at));
    let st3 = |v: [T; 3], x: &mut [F8; 3], at: usize| {
        for (v, x) in v.into_iter().zip(x) {
            v.store(x, at);
        }
    };
    // the bits of a part's lanes
    let lanes = ((1u16 << T::N) - 1) as u8;
    let parts = out.chunks_exact_mut(W).zip(terms.chunks_exact_mut(W));
    for (r, (blk, (slots, terms))) in blocks.iter_mut().zip(parts).enumerate() {
        if blk.off == u8::MAX {
            continue; // (the pairs of cohesive blocks are all bonded)
        }
        // the block's lanes T::N at a time (lanes at..at + T::N: pairs k..k + T::N)
        for at in (0..W).step_by(T::N) {
            let bits_of = |b: u8| b >> at & lanes;
            let on = !bits_of(blk.off) & lanes;
            if on == 0 {
                continue;
            }
            let k = (b0 + r) * W + at;
            let p = &pairs[k..k + T::N];
            let row = |l: usize, a: usize| if l < T::N { p[l][a] as usize } else { 0 };
            let i: [usize; W] = std::array::from_fn(|l| row(l, 0));
            let j: [usize; W] = std::array::from_fn(|l| row(l, 1));
            let v3 = gather3::<T>;
            let d = sub(v3(pos, &j), v3(pos, &i));
            let d2 = norm2(d);
            let (r1, r2) = (T::from_fn(|l| radius[i[l]]), T::from_fn(|l| radius[j[l]]));
            let rs = r1 + r2;
            let was = bits_of(blk.active) & on;
            let new = on & !was & !T::bits(d2.gt(rs * rs));
            let live = was | new;
            if live == 0 {
                continue; // (the slots of pairs out of contact hold zeros)
            }
            let first = new & !bits_of(blk.touched);
            if first != 0 {
                blk.touched |= first << at;
                tally.firsts.extend(
                    (0..T::N)
                        .filter(|l| first >> l & 1 != 0)
                        .map(|l| (k + l) as u32),
                );
            }
            for l in (0..T::N).filter(|l| new >> l & 1 != 0) {
                let (a, b) = (i[l], j[l]);
                let (kn, ks, tan_phi) = pair_contact(
                    &mats[s.material[a] as usize],
                    radius[a],
                    &mats[s.material[b] as usize],
                    radius[b],
                );
                let w = contact_weight(weight, a, b);
                let (kn, ks) = (w * kn, w * ks);
                let h = ContactHistory {
                    active: true,
                    kn,
                    ks,
                    tan_phi,
                    ..Default::default()
                };
                blk.set_history(at + l, &h);
            }
            let dist = d2.sqrt();
            let un = rs - dist;
            let erased = live & T::bits(un.lt(zero));
            let ok = live & !erased;
            let old = ContactHistory {
                active: T::mask_of(live),
                normal: ld3(&blk.normal, at),
                shear: ld3(&blk.shear, at),
                kn: T::load(&blk.kn, at),
                ks: T::load(&blk.ks, at),
                tan_phi: T::load(&blk.tan_phi, at),
            };
            let mut h = old;
            let (pf, ce) = if ok != 0 {
                let nrm = [d[0] / dist, d[1] / dist, d[2] / dist];
                let b = Bodies {
                    v1: v3(vel, &i),
                    w1: v3(ang_vel, &i),
                    v2: v3(vel, &j),
                    w2: v3(ang_vel, &j),
                };
                cundall_strack(nrm, un, r1, r2, &b, &mut h, T::mask_of(new), dt, energy)
            } else {
                Default::default()
            };
            // contacts in force take the law's history, erased ones the empty one, the other
            // lanes keep theirs
            let ok_lanes = T::mask_of(ok);
            if ok != lanes {
                let gone = T::mask_of(erased);
                let z3 = [zero; 3];
                h.normal = select(ok_lanes, h.normal, select(gone, z3, old.normal));
                h.shear = select(ok_lanes, h.shear, select(gone, z3, old.shear));
                if erased != 0 {
                    T::select(gone, zero, h.kn).store(&mut blk.kn, at);
                    T::select(gone, zero, h.ks).store(&mut blk.ks, at);
                    T::select(gone, zero, h.tan_phi).store(&mut blk.tan_phi, at);
                }
            }
            st3(h.normal, &mut blk.normal, at);
            st3(h.shear, &mut blk.shear, at);
            blk.active = blk.active & !(lanes << at) | (bits_of(blk.active) & !live | ok) << at;
            // (zeros in the slots of the lanes not in force: the law's are garbage there)
            let keep = |x: T| {
                if ok == lanes {
                    x
                } else {
                    T::select(ok_lanes, x, zero)
                }
            };
            let [f, c] = [pf.f, pf.c].map(|v| v.map(keep));
            T::rows([f[0], f[1], f[2], keep(pf.a1)], |l, row| {
                slots[at + l].0[0] = row
            });
            T::rows([c[0], c[1], c[2], keep(pf.a2)], |l, row| {
                slots[at + l].0[1] = row
            });
            tally.in_force += ok.count_ones() as u64;
            let formed = new & ok;
            if formed != 0 {
                tally.formed.extend(
                    (0..T::N)
                        .filter(|l| formed >> l & 1 != 0)
                        .map(|l| (k + l) as u32),
                );
            }
            if energy && ok != 0 {
                let (mut el, mut fr) = (F8::default(), F8::default());
                ce.elastic.store(&mut el, 0);
                ce.friction.store(&mut fr, 0);
                for l in (0..T::N).filter(|l| ok >> l & 1 != 0) {
                    terms[at + l] = if counted.is_none_or(|c| c[i[l]]) {
                        [el.0[l], fr.0[l]]
                    } else {
                        [0.0; 2]
                    };
                }
            }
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

    /// The slot of wall pair k.
    fn wall_slot(&self, k: usize) -> usize {
        self.blocks.len() * W + k
    }

    /// Block and lane of sphere pair k of the list.
    fn lane_of(&self, k: usize) -> (usize, usize) {
        let e = self.slot_of[k] as usize;
        (e / W, e % W)
    }

    /// History of sphere pair k of the list.
    fn history(&self, k: usize) -> ContactHistory {
        let (b, l) = self.lane_of(k);
        self.blocks[b].history(l)
    }

    /// Whether sphere pair k of the list is held by an intact bond.
    pub fn is_held(&self, k: usize) -> bool {
        let (b, l) = self.lane_of(k);
        self.blocks[b].off >> l & 1 != 0
    }

    /// Rebuilds the lists from the current positions, carries the history of the pairs still
    /// listed, marks the pairs held by an intact bond of `stores`, and makes the per-DE entries.
    pub fn rebuild(&mut self, s: &Spheres, walls: &[Wall], stores: &[&dyn Bonded]) {
        std::mem::swap(&mut self.nl.pairs, &mut self.spare_pairs);
        std::mem::swap(&mut self.nl.wall_pairs, &mut self.spare_wall_pairs);
        std::mem::swap(&mut self.wall_hist, &mut self.spare_wall_hist);
        self.nl.build(&s.pos, &s.radius, walls);
        let mut carried = std::mem::take(&mut self.carried);
        carried.clear();
        carried.resize(self.nl.pairs.len(), ContactHistory::default());
        let mut touched = std::mem::take(&mut self.touched);
        touched.clear();
        touched.resize(self.nl.pairs.len(), false);
        carry_over(
            &self.spare_pairs,
            &self.nl.pairs,
            |a| self.history(a).active,
            |a, k| {
                carried[k] = self.history(a);
                let (b, l) = self.lane_of(a);
                touched[k] = self.blocks[b].touched >> l & 1 != 0;
            },
        );
        (self.carried, self.touched) = (carried, touched);
        // pairs held by an intact bond (both lists sorted: merge)
        let held = &mut self.held;
        held.clear();
        held.resize(self.nl.pairs.len(), false);
        for store in stores {
            mark_bonded(&self.nl.pairs, *store, |k| held[k] = true);
        }
        let (old, hist) = (&self.spare_wall_hist, &mut self.wall_hist);
        hist.clear();
        hist.resize(self.nl.wall_pairs.len(), ContactHistory::default());
        carry_over(
            &self.spare_wall_pairs,
            &self.nl.wall_pairs,
            |a| old[a].active,
            |a, k| hist[k] = old[a],
        );
        self.place(s.len());
    }

    /// Puts the sphere pairs of the list, with the history `carried`, held by a bond where
    /// `held`, touched since they were listed where `touched`, in the kernel's order: the free
    /// pairs in force or touched, the other free pairs, the pairs held by a bond, each group in
    /// list order. Zeroes the slots and makes the per-DE entries for `n` DEs.
    fn place(&mut self, n: usize) {
        let np = self.nl.pairs.len();
        let (carried, held, touched) = (&self.carried, &self.held, &self.touched);
        let group = |k: usize| match (held[k], carried[k].active || touched[k]) {
            (false, true) => 0,
            (false, false) => 1,
            (true, _) => 2,
        };
        self.pairs.clear();
        self.canon.clear();
        self.slot_of.clear();
        self.slot_of.resize(np, 0);
        for g in 0..3 {
            for k in (0..np).filter(|&k| group(k) == g) {
                self.slot_of[k] = self.pairs.len() as u32;
                self.pairs.push(self.nl.pairs[k]);
                self.canon.push(k as u32);
            }
        }
        empty_blocks(np, &mut self.blocks);
        if let Some(&last) = self.pairs.last() {
            self.pairs.resize(self.blocks.len() * W, last);
        }
        for k in 0..np {
            let e = self.slot_of[k] as usize;
            let b = &mut self.blocks[e / W];
            b.set_history(e % W, &carried[k]);
            b.off |= (held[k] as u8) << (e % W);
            b.touched |= ((carried[k].active || touched[k]) as u8) << (e % W);
        }
        for t in &mut self.tallies {
            t.firsts.clear(); // (the entries are made anew)
            t.formed.clear();
        }
        self.walls_formed.clear();
        self.energy.clear();
        self.energy.resize(self.pairs.len(), [0.0; 2]);
        self.out.clear();
        self.out
            .resize(self.wall_slot(self.nl.wall_pairs.len()), Slot::default());
        self.index(n);
    }

    /// Per-DE entries of the contacts in canonical order (pair order, then wall pairs): the
    /// free sphere pairs that touched since they were listed, with room for the others, and
    /// every wall pair.
    fn index(&mut self, n: usize) {
        let (pairs, slot_of, w0) = (&self.nl.pairs, &self.slot_of, self.wall_slot(0) as u32);
        let (blocks, walls) = (&self.blocks, &self.nl.wall_pairs);
        self.incidence.build_with_room(n, |visit| {
            for (&[i, j], &e) in pairs.iter().zip(slot_of) {
                let b = &blocks[e as usize / W];
                let held = (b.touched & !b.off) >> (e as usize % W) & 1 != 0;
                visit(i, e << 1, held);
                visit(j, e << 1 | 1, held);
            }
            for (k, &[_, i]) in walls.iter().enumerate() {
                visit(i, (w0 + k as u32) << 1 | 1, true);
            }
        });
    }

    /// Adds the entries of the pairs that touched for the first time at the last evaluation,
    /// each in its place in canonical order (before a gather).
    pub fn refresh(&mut self) {
        let (np, w0) = (self.nl.pairs.len() as u32, self.wall_slot(0) as u32);
        let canon = &self.canon;
        // the position of an entry in canonical order (wall pairs after the sphere pairs)
        let key = |x: u32| {
            let slot = x >> 1;
            if slot < w0 {
                canon[slot as usize]
            } else {
                np + slot - w0
            }
        };
        for t in &self.tallies {
            for &e in &t.firsts {
                let k = canon[e as usize];
                let [i, j] = self.nl.pairs[k as usize];
                self.incidence.insert(i as usize, e << 1, |x| key(x) > k);
                self.incidence
                    .insert(j as usize, e << 1 | 1, |x| key(x) > k);
            }
        }
        for t in &mut self.tallies {
            t.firsts.clear();
        }
    }

    /// Makes the `pairs` (sorted or not; those not listed are ignored) frictional contacts from
    /// now on: their bond broke (their entries come when they first touch).
    pub fn unbond(&mut self, pairs: &[[u32; 2]]) {
        for p in pairs {
            if let Ok(k) = self.nl.pairs.binary_search(p) {
                let (b, l) = self.lane_of(k);
                self.blocks[b].off &= !(1 << l);
            }
        }
    }

    /// Evaluates the sphere–sphere pairs (parallel tasks of [`TASK_PAIRS`] pairs); adds the
    /// energy terms (if `energy`) of the pairs whose first DE is `counted` (None: all) to `e`,
    /// summed in pair order; returns the contacts in force.
    pub fn spheres(
        &mut self,
        s: &Spheres,
        mats: &[Material],
        dt: f64,
        energy: bool,
        counted: Option<&[bool]>,
        e: &mut Energy,
    ) -> u64 {
        let nb = self.blocks.len();
        self.tallies
            .resize_with(nb.div_ceil(TASK_BLOCKS), Default::default);
        let input = StepInput {
            s,
            mats,
            weight: &self.weight,
            pairs: &self.pairs,
            dt,
            energy,
            counted,
        };
        self.blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.out[..nb * W].par_chunks_mut(TASK_PAIRS))
            .zip(self.energy.par_chunks_mut(TASK_PAIRS))
            .zip(self.tallies.par_iter_mut())
            .enumerate()
            .for_each(|(t, (((blocks, out), energy), tally))| {
                tally.in_force = 0;
                tally.formed.clear();
                let mut task = Task {
                    b0: t * TASK_BLOCKS,
                    blocks,
                    out,
                    energy,
                    tally,
                };
                evaluate_blocks(&input, &mut task);
            });
        if energy {
            // in pair order, the pairs in force (the others' terms are stale)
            let (blocks, terms) = (&self.blocks, &self.energy);
            self.task_energy.clear();
            self.task_energy
                .resize(self.slot_of.len().div_ceil(TASK_PAIRS), Default::default());
            self.slot_of
                .par_chunks(TASK_PAIRS)
                .zip(self.task_energy.par_iter_mut())
                .for_each(|(slots, sum)| {
                    for &e in slots {
                        let e = e as usize;
                        if blocks[e / W].active >> (e % W) & 1 != 0 {
                            let [elastic, friction] = terms[e];
                            *sum += ContactEnergy { elastic, friction };
                        }
                    }
                });
            for ce in &self.task_energy {
                e.elastic += ce.elastic;
                e.friction += ce.friction;
            }
        }
        self.tallies.iter().map(|t| t.in_force).sum()
    }

    /// Evaluates the sphere–wall pairs and sums the DEs' force on each wall; energy terms (if
    /// `energy`) and wall forces of the `counted` DEs (None: all); returns the contacts in
    /// force.
    #[allow(clippy::too_many_arguments)]
    pub fn walls(
        &mut self,
        s: &Spheres,
        mats: &[Material],
        walls: &[Wall],
        dt: f64,
        energy: bool,
        counted: Option<&[bool]>,
        e: &mut Energy,
    ) -> u64 {
        let mut active = 0;
        for f in &mut self.wall_force {
            *f = [0.0; 3];
        }
        self.walls_formed.clear();
        let w0 = self.wall_slot(0);
        for (k, &[w, i]) in self.nl.wall_pairs.iter().enumerate() {
            let (w, i) = (w as usize, i as usize);
            let wall = &walls[w];
            let ax = wall.axis as usize;
            let r = s.radius[i];
            let dist = s.pos[i][ax] - wall.position;
            let h = &mut self.wall_hist[k];
            let slot = &mut self.out[w0 + k];
            let is_new = !h.active;
            if is_new {
                if dist.abs() > r {
                    *slot = Slot::default();
                    continue;
                }
                let (kn, ks, tan_phi) = pair_contact(
                    &mats[wall.material as usize],
                    r,
                    &mats[s.material[i] as usize],
                    r,
                );
                let w = contact_weight(&self.weight, i, i);
                let (kn, ks) = (w * kn, w * ks);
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
                *slot = Slot::default();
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
            let (pf, ce) = cundall_strack(n, un, r, r, &b, h, is_new, dt, energy);
            *slot = pf.into();
            if is_new {
                self.walls_formed.push(k as u32);
            }
            if counted.is_none_or(|c| c[i]) {
                self.wall_force[w] = add(self.wall_force[w], pf.f);
                e.elastic += ce.elastic;
                e.friction += ce.friction;
            }
            active += 1;
        }
        active
    }

    /// Calls `f(row)` for both DEs of every sphere pair and the DE of every wall pair whose
    /// contact formed at the last evaluation (a DE may come more than once).
    pub fn formed(&self, mut f: impl FnMut(u32)) {
        for t in &self.tallies {
            for &e in &t.formed {
                let [i, j] = self.pairs[e as usize];
                f(i);
                f(j);
            }
        }
        for &k in &self.walls_formed {
            f(self.nl.wall_pairs[k as usize][1]);
        }
    }

    /// Calls `f` for every sphere and wall that may touch DE row `i` (after the gather of a
    /// step: its free candidate pairs that touched since the list was built, which hold every
    /// pair in contact now, and its wall pairs), in canonical order.
    pub fn partners(&self, i: usize, f: &mut dyn FnMut(Partner)) {
        let w0 = self.wall_slot(0);
        for &x in self.incidence.row(i) {
            let slot = (x >> 1) as usize;
            f(if slot < w0 {
                Partner::Sphere(self.pairs[slot][(x & 1) as usize ^ 1])
            } else {
                Partner::Wall(self.nl.wall_pairs[slot - w0][0])
            });
        }
    }

    /// Candidate sphere pairs of the Verlet list (the contacts in force among them).
    pub fn candidates(&self) -> &[[u32; 2]] {
        &self.nl.pairs
    }

    /// Candidate sphere pairs and sphere–wall pairs ([wall, row]) of the Verlet list.
    pub fn candidate_lists(&self) -> (&[[u32; 2]], &[[u32; 2]]) {
        (&self.nl.pairs, &self.nl.wall_pairs)
    }

    /// Number of contacts in force (sphere–sphere, sphere–wall).
    pub fn count(&self) -> (usize, usize) {
        (
            self.blocks
                .iter()
                .map(|b| b.active.count_ones() as usize)
                .sum(),
            self.wall_hist.iter().filter(|h| h.active).count(),
        )
    }

    /// Contacts in force with their history: (sphere pairs, (wall, sphere) pairs).
    pub fn saved(&self) -> (SavedContacts, SavedContacts) {
        let spheres = (0..self.nl.pairs.len())
            .map(|k| (self.nl.pairs[k], self.history(k)))
            .filter(|(_, h)| h.active)
            .collect();
        let walls = self
            .nl
            .wall_pairs
            .iter()
            .zip(&self.wall_hist)
            .filter(|(_, h)| h.active)
            .map(|(p, h)| (*p, *h))
            .collect();
        (spheres, walls)
    }

    /// Re-attaches saved contacts (sorted, in force) to the pairs of freshly built lists (their
    /// history replaced); returns how many found their pair (those out of the lists' reach are
    /// dropped).
    pub fn reattach(&mut self, saved: (SavedContacts, SavedContacts)) -> usize {
        let (sp, wp) = saved;
        let np = self.nl.pairs.len();
        self.held = (0..np).map(|k| self.is_held(k)).collect();
        self.touched.clear();
        self.touched.resize(np, false);
        let carried = &mut self.carried;
        carried.clear();
        carried.resize(np, ContactHistory::default());
        carry_over(
            &sp.iter().map(|c| c.0).collect::<Vec<_>>(),
            &self.nl.pairs,
            |a| sp[a].1.active,
            |a, k| carried[k] = sp[a].1,
        );
        self.place(self.incidence.rows());
        let hist = &mut self.wall_hist;
        hist.fill(ContactHistory::default());
        carry_over(
            &wp.iter().map(|c| c.0).collect::<Vec<_>>(),
            &self.nl.wall_pairs,
            |a| wp[a].1.active,
            |a, k| hist[k] = wp[a].1,
        );
        let (a, b) = self.count();
        a + b
    }
}

/// The factor of a pair's force on its body 1, 2.
const SIGN: [f64; 2] = [1.0, -1.0];

impl ForceSource for Contacts {
    fn active(&self) -> bool {
        true
    }

    /// Σ over DE i's contact entries in canonical order: +f and a1·c as body 1 of a sphere
    /// pair, −f and a2·c as body 2 or as the sphere of a wall pair. On the slot's rows of four
    /// in lanes (the fourth lane, a sum of arms, is dropped), without a branch on the side:
    /// f + (−1)·x is f − x bit for bit, and the arm is the last number of the slot's row `side`.
    #[inline(always)]
    fn add_forces<T: Lanes>(&self, i: usize, f: &mut V3, t: &mut V3) {
        let four = |x: &[f64; 4]| T::from_fn(|l| if l < 4 { x[l] } else { 0.0 });
        let (mut fs, mut ts) = (
            four(&[f[0], f[1], f[2], 0.0]),
            four(&[t[0], t[1], t[2], 0.0]),
        );
        for &e in self.incidence.row(i) {
            let rows = &self.out[(e >> 1) as usize].0;
            let side = (e & 1) as usize;
            fs = fs + four(&rows[0]) * T::splat(SIGN[side]);
            ts = ts + four(&rows[1]) * T::splat(rows[side][3]);
        }
        let (mut fl, mut tl) = (F8::default(), F8::default());
        fs.store(&mut fl, 0);
        ts.store(&mut tl, 0);
        *f = [fl.0[0], fl.0[1], fl.0[2]];
        *t = [tl.0[0], tl.0[1], tl.0[2]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::vec3::scale;
    use crate::laws::contact::FrictMat;
    use crate::neighbour::tests::lcg;
    use crate::scene::Scene;

    /// Bonds on some listed pairs, intact or broken.
    struct Bonds(Vec<[u32; 2]>, Vec<bool>);

    impl Bonded for Bonds {
        fn pairs(&self) -> &[[u32; 2]] {
            &self.0
        }
        fn is_broken(&self, k: usize) -> bool {
            self.1[k]
        }
    }

    /// What a test evaluates: DEs, materials, walls, and the lists with their history.
    struct Case {
        s: Spheres,
        mats: Vec<Material>,
        walls: Vec<Wall>,
        c: Contacts,
    }

    /// A history in force with the constants of the pair (radii r1, r2, materials m1, m2),
    /// a normal near `n` and a shear force of up to twice the Coulomb cap of penetration `un`.
    fn in_force(seed: &mut u64, m: [&Material; 2], r: [f64; 2], n: V3, un: f64) -> ContactHistory {
        let (kn, ks, tan_phi) = pair_contact(m[0], r[0], m[1], r[1]);
        let cap = 2.0 * tan_phi * kn * un.abs();
        let mut normal = n;
        normal[0] += 0.02 * (lcg(seed) - 0.5);
        ContactHistory {
            active: true,
            normal,
            shear: std::array::from_fn(|_| cap * (lcg(seed) - 0.5)),
            kn,
            ks,
            tan_phi,
        }
    }

    /// `n` random overlapping DEs of two materials with random motion, between three walls (a
    /// moving one, one of each sense), and pairs of the lists in every state: out of reach,
    /// touching for the first time, in contact (sticking, and sliding: shear forces up to twice
    /// the Coulomb cap), separating (in force last step, apart now), held by an intact bond
    /// (and whose bond broke: a contact); wall pairs likewise.
    fn case(seed: u64, n: u64) -> Case {
        let mut seed = seed;
        let mut sc = Scene::default();
        let mat = |young: f64, phi: f64| FrictMat {
            name: format!("m{young}"),
            young,
            poisson: 0.3,
            friction_angle: phi,
            density: 2600.0,
        };
        let ms = [
            sc.add_material(mat(1e7, 0.5)),
            sc.add_material(mat(3e7, 0.3)),
        ];
        let side = 0.012 * (n as f64 / 300.0).cbrt();
        for id in 0..n {
            let mut x = [0.0; 3];
            for c in &mut x {
                *c = side * lcg(&mut seed);
            }
            let m = ms[(lcg(&mut seed) < 0.3) as usize];
            let row = sc.add_sphere(id, x, 1e-3 * (0.7 + 0.6 * lcg(&mut seed)), m);
            for c in 0..3 {
                sc.spheres.vel[row][c] = 2.0 * (lcg(&mut seed) - 0.5);
                sc.spheres.ang_vel[row][c] = 2e3 * (lcg(&mut seed) - 0.5);
            }
        }
        let wall = |axis: u8, sense: i8, position: f64, velocity: f64| Wall {
            id: 0,
            axis,
            sense,
            position,
            velocity,
            material: ms[0],
        };
        let walls = vec![
            wall(2, 1, 0.0, 0.1),
            wall(0, -1, side, 0.0),
            wall(1, 0, 0.5 * side, 0.0),
        ];
        let (s, mats) = (sc.spheres, sc.materials);
        let mut c = Contacts::new(3e-4, walls.len());
        c.rebuild(&s, &walls, &[]);
        // bonds on a sixth of the pairs, a third of them broken
        let mut bonds = Bonds(Vec::new(), Vec::new());
        for p in &c.nl.pairs {
            if lcg(&mut seed) < 1.0 / 6.0 {
                bonds.0.push(*p);
                bonds.1.push(lcg(&mut seed) < 1.0 / 3.0);
            }
        }
        c.rebuild(&s, &walls, &[&bonds]);
        // half the free pairs in force last step, whatever their distance now
        let mat_of = |i: usize| &mats[s.material[i] as usize];
        for k in 0..c.nl.pairs.len() {
            let [i, j] = c.nl.pairs[k].map(|r| r as usize);
            if c.held[k] || lcg(&mut seed) < 0.5 {
                continue;
            }
            let d = sub(s.pos[j], s.pos[i]);
            let dist = norm2(d).sqrt();
            let (m, r) = ([mat_of(i), mat_of(j)], [s.radius[i], s.radius[j]]);
            let n = scale(d, 1.0 / dist);
            c.carried[k] = in_force(&mut seed, m, r, n, r[0] + r[1] - dist);
        }
        c.place(s.len());
        for k in 0..c.nl.wall_pairs.len() {
            let [w, i] = c.nl.wall_pairs[k].map(|r| r as usize);
            if lcg(&mut seed) < 0.5 {
                continue;
            }
            let (wl, r) = (&walls[w], s.radius[i]);
            let mut n = [0.0; 3];
            n[wl.axis as usize] = 1.0;
            let un = r - (s.pos[i][wl.axis as usize] - wl.position).abs();
            let m = [&mats[wl.material as usize], mat_of(i)];
            c.wall_hist[k] = in_force(&mut seed, m, [r, r], n, un);
        }
        Case { s, mats, walls, c }
    }

    /// The bits of a history.
    fn bits(h: &ContactHistory) -> Vec<u64> {
        let mut b = vec![
            h.active as u64,
            h.kn.to_bits(),
            h.ks.to_bits(),
            h.tan_phi.to_bits(),
        ];
        b.extend(h.normal.iter().chain(&h.shear).map(|x| x.to_bits()));
        b
    }

    /// The bits of a slot.
    fn slot_bits(s: &Slot) -> Vec<u64> {
        s.0.iter().flatten().map(|x| x.to_bits()).collect()
    }

    /// The sphere pairs evaluated one by one by the scalar law, in pair order (what
    /// [`Contacts::spheres`] did before it ran W pairs at a time): the histories and pair
    /// forces after the step (None: out of contact), the energy terms summed per task of
    /// [`TASK_PAIRS`] pairs then over the tasks, the contacts in force, those that slid.
    #[allow(clippy::type_complexity)]
    fn scalar_spheres(
        x: &Case,
        dt: f64,
        energy: bool,
        counted: Option<&[bool]>,
    ) -> (
        Vec<(ContactHistory, Option<PairForce>)>,
        ContactEnergy,
        u64,
        usize,
    ) {
        let (s, c) = (&x.s, &x.c);
        let mut out = Vec::new();
        let mut per_task = vec![ContactEnergy::default(); c.nl.pairs.len().div_ceil(TASK_PAIRS)];
        let (mut active, mut slid) = (0, 0);
        for (k, &[i, j]) in c.nl.pairs.iter().enumerate() {
            let mut h = c.history(k);
            if c.is_held(k) {
                out.push((h, None));
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let d = sub(s.pos[j], s.pos[i]);
            let d2 = norm2(d);
            let rs = s.radius[i] + s.radius[j];
            let is_new = !h.active;
            if is_new {
                if d2 > rs * rs {
                    out.push((h, None));
                    continue;
                }
                let (kn, ks, tan_phi) = pair_contact(
                    &x.mats[s.material[i] as usize],
                    s.radius[i],
                    &x.mats[s.material[j] as usize],
                    s.radius[j],
                );
                h = ContactHistory {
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
                out.push((ContactHistory::default(), None));
                continue;
            }
            let n = [d[0] / dist, d[1] / dist, d[2] / dist];
            let b = Bodies {
                v1: s.vel[i],
                w1: s.ang_vel[i],
                v2: s.vel[j],
                w2: s.ang_vel[j],
            };
            let (ri, rj) = (s.radius[i], s.radius[j]);
            let (pf, ce) = cundall_strack(n, un, ri, rj, &b, &mut h, is_new, dt, energy);
            if energy && counted.is_none_or(|c| c[i]) {
                per_task[k / TASK_PAIRS] += ce;
            }
            active += 1;
            slid += (ce.friction > 0.0) as usize;
            out.push((h, Some(pf)));
        }
        let mut total = ContactEnergy::default();
        for e in per_task {
            total += e;
        }
        (out, total, active, slid)
    }

    #[test]
    fn simd_contacts_give_the_scalar_laws_bits() {
        let dt = 1e-5;
        for (seed, n, energy, counting) in [
            (7, 300, true, false),
            (8, 2000, false, false),
            (9, 2000, true, true),
        ] {
            let mut x = case(seed, n);
            let counted: Option<Vec<bool>> =
                counting.then(|| (0..x.s.len()).map(|i| i % 3 != 0).collect());
            let counted = counted.as_deref();
            let (want, want_e, want_active, sliding) = scalar_spheres(&x, dt, energy, counted);
            // every state occurs
            let before: Vec<_> = (0..want.len()).map(|k| x.c.history(k)).collect();
            let created = (0..want.len())
                .filter(|&k| !before[k].active && want[k].1.is_some())
                .count();
            let erased = (0..want.len())
                .filter(|&k| before[k].active && !want[k].0.active)
                .count();
            let held = (0..want.len()).filter(|&k| x.c.is_held(k)).count();
            assert!(
                created > 10 && erased > 10 && sliding > 10 && held > 10,
                "created {created}, erased {erased}, sliding {sliding}, held {held}"
            );
            let (s, mats) = (&x.s, &x.mats);
            let mut e = Energy::default();
            let active = x.c.spheres(s, mats, dt, energy, counted, &mut e);
            assert_eq!(active, want_active);
            for (k, (h, pf)) in want.iter().enumerate() {
                assert_eq!(bits(&x.c.history(k)), bits(h), "history of pair {k}");
                let slot = pf.map_or(Slot::default(), Slot::from);
                let got = &x.c.out[x.c.slot_of[k] as usize];
                assert_eq!(slot_bits(got), slot_bits(&slot), "slot of pair {k}");
            }
            assert_eq!(
                [e.elastic.to_bits(), e.friction.to_bits()],
                [want_e.elastic.to_bits(), want_e.friction.to_bits()]
            );
            if energy {
                assert!(want_e.elastic > 0.0 && want_e.friction > 0.0);
            }
        }
    }

    #[test]
    fn the_gather_sums_each_des_pairs_in_canonical_order() {
        let dt = 1e-5;
        let mut x = case(5, 1000);
        let mut e = Energy::default();
        let walls = x.walls.clone();
        x.c.spheres(&x.s, &x.mats, dt, true, None, &mut e);
        let in_force = x.c.walls(&x.s, &x.mats, &walls, dt, true, None, &mut e);
        assert!(in_force > 10, "wall contacts {in_force}");
        // pairs touched for the first time: their entries are added before the gather
        assert!(x.c.tallies.iter().any(|t| !t.firsts.is_empty()));
        x.c.refresh();
        // the pair forces from the slots, summed in the order of the pairs then of the walls
        let (s, c) = (&x.s, &x.c);
        let pf = |slot: &Slot| {
            let [fa, ca] = slot.0;
            ([fa[0], fa[1], fa[2]], [ca[0], ca[1], ca[2]], fa[3], ca[3])
        };
        let mut want = vec![([0.0; 3], [0.0; 3]); s.len()];
        for (k, &[i, j]) in c.nl.pairs.iter().enumerate() {
            if !c.is_held(k) {
                let (f, cc, a1, a2) = pf(&c.out[c.slot_of[k] as usize]);
                let (fi, ti) = want[i as usize];
                want[i as usize] = (add(fi, f), add(ti, scale(cc, a1)));
                let (fj, tj) = want[j as usize];
                want[j as usize] = (sub(fj, f), add(tj, scale(cc, a2)));
            }
        }
        for (k, &[_, i]) in c.nl.wall_pairs.iter().enumerate() {
            let (f, cc, _, a2) = pf(&c.out[c.wall_slot(k)]);
            let (fi, ti) = want[i as usize];
            want[i as usize] = (sub(fi, f), add(ti, scale(cc, a2)));
        }
        // on F8, and through the gather (AVX2 where the CPU has it)
        let (mut force, mut torque) = (vec![[0.0; 3]; s.len()], vec![[0.0; 3]; s.len()]);
        crate::core::incidence::gather(&(c,), &mut force, &mut torque);
        for (i, (wf, wt)) in want.iter().enumerate() {
            let (mut f, mut t) = ([0.0; 3], [0.0; 3]);
            c.add_forces::<F8>(i, &mut f, &mut t);
            let b = |v: [V3; 2]| v.concat().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(b([f, t]), b([*wf, *wt]), "DE {i}");
            assert_eq!(b([force[i], torque[i]]), b([*wf, *wt]), "DE {i}, gathered");
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let dt = 1e-5;
        let (mut portable, mut dispatched) = (case(11, 2000), case(11, 2000));
        let mut e = Energy::default();
        dispatched
            .c
            .spheres(&dispatched.s, &dispatched.mats, dt, true, None, &mut e);
        // the portable kernel on the same pairs
        let c = &mut portable.c;
        let nb = c.blocks.len();
        c.tallies = vec![Default::default(); nb.div_ceil(TASK_BLOCKS)];
        let input = StepInput {
            s: &portable.s,
            mats: &portable.mats,
            weight: &[],
            pairs: &c.pairs,
            dt,
            energy: true,
            counted: None,
        };
        for (t, (((blocks, out), energy), tally)) in c
            .blocks
            .chunks_mut(TASK_BLOCKS)
            .zip(c.out[..nb * W].chunks_mut(TASK_PAIRS))
            .zip(c.energy.chunks_mut(TASK_PAIRS))
            .zip(&mut c.tallies)
            .enumerate()
        {
            let mut task = Task {
                b0: t * TASK_BLOCKS,
                blocks,
                out,
                energy,
                tally,
            };
            blocks_simd::<F8>(&input, &mut task);
        }
        let all = |c: &Contacts| {
            let h = (0..c.nl.pairs.len()).flat_map(|k| bits(&c.history(k)));
            let e = c.energy.iter().flatten().map(|x| x.to_bits());
            let slots = c.out.iter().flat_map(slot_bits);
            h.chain(slots).chain(e).collect::<Vec<_>>()
        };
        assert_eq!(all(&portable.c), all(&dispatched.c));
        assert_eq!(portable.c.tallies, dispatched.c.tallies);
    }
}
