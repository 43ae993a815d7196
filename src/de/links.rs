//! The cohesive links of a scene: created once at t = 0 between concrete DEs within the
//! interaction range, evaluated every step, never created again. A broken link stays in the
//! list, marked (its slot then contributes an exact zero), so the per-DE sums keep their order
//! and bits; damage per DE is broken / initial links, and every rupture is logged as a
//! [`Crack`].
//!
//! The links' constants and history are stored in blocks of [`W`] links, field by field, and
//! evaluated a block at a time by [`crate::laws::concrete::cohesive_links`]: 4 lanes at a time
//! in an AVX2 register ([`crate::core::lanes::avx::A4`]) where the CPU has them, all 8 as
//! [`crate::core::lanes::F8`] arrays elsewhere. Every lane computes the bits of the scalar law
//! [`crate::laws::concrete::cohesive_link`], whatever the instruction set (tested below), so the
//! results do not depend on the machine's vector width either.

use super::store::{Bonded, Break, PairStore, Record, StoreCtx};
use crate::core::error::{FracasError, Result};
use crate::core::incidence::{ForceSource, Incidence};
use crate::core::lanes::{gather3, lane, prefetch, Lanes, F8, W};
use crate::core::vec3::{add, norm2, scale, select, sub, V3};
use crate::laws::concrete::ConcreteMat;
use crate::laws::concrete::{
    cohesive_links, LinkEnergy, LinkLaw, LinkParams, LinkState, Rupture, TensionLimits,
};
use crate::laws::contact::Bodies;
use crate::laws::BondStiffness;
use crate::laws::Material;
use crate::neighbour::NeighbourList;
use crate::state::energy::BondEnergy;
use crate::state::spheres::Spheres;
use rayon::prelude::*;

/// Constants and history of [`W`] consecutive links, lane by lane (link k is lane k % W of
/// block k / W): the form the SIMD kernel loads and stores whole. Lanes past the last link are
/// broken padding.
#[derive(Debug, Clone, Copy, Default)]
struct Block {
    /// Kn, Ks, S_int·T, S_int·C0 (D_init, which the kernel does not need, is kept apart).
    kn: F8,
    ks: F8,
    tension: F8,
    cohesion: F8,
    law: LinkLaw<F8>,
    lim: TensionLimits<F8>,
    d0: F8,
    fn_last: F8,
    shear: [F8; 3],
    normal: [F8; 3],
    /// Lane bits of LinkState::sliding, broken, started.
    sliding: u8,
    broken: u8,
    started: u8,
}

/// What the [`W`] links of a block give their DEs this step, lane by lane (as the kernel
/// computes them, stored whole): body 1 receives `f` and the torque t1 (kept only while the
/// task sums its DEs' forces), body 2 receives −f and the torque `t2` [N, N·m]. Lanes of broken
/// links are exact zeros.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct BlockForce {
    f: [F8; 3],
    t2: [F8; 3],
}

/// Blocks evaluated per parallel task (energies and ruptures are tallied per task, in order,
/// so that nothing depends on the thread count).
const TASK_BLOCKS: usize = 128;

/// Links per task.
const TASK_LINKS: usize = TASK_BLOCKS * W;

/// What a task tallies: energy, links in force, ruptures.
#[derive(Debug, Default, PartialEq)]
struct Tally {
    energy: LinkEnergy,
    active: u64,
    breaks: Vec<(u32, Rupture)>,
    /// Torques t1 of the task's links whose DE's links span tasks (in link order: that DE
    /// sums its forces after the tasks).
    carried: Vec<V3>,
}

/// Blocks ahead of the one evaluated whose lines are requested (a block is 17 cache lines, the
/// kernel takes ~150 ns on it: enough for the lines to come from L3 in time).
const PREFETCH: usize = 2;

/// What every task of a step reads.
struct StepInput<'a> {
    s: &'a Spheres,
    pairs: &'a [[u32; 2]],
    dt: f64,
    /// Track the elastic energy.
    energy: bool,
    /// The DEs whose links' energies count (None: all).
    counted: Option<&'a [bool]>,
}

/// What one task writes: its blocks (the first is block b0), their force slots, the torques
/// t1 of its links on body 1 (a block's lanes each), its tally.
struct Task<'a> {
    b0: usize,
    blocks: &'a mut [Block],
    out: &'a mut [BlockForce],
    t1: &'a mut [[F8; 3]],
    tally: &'a mut Tally,
}

/// Evaluates the blocks of a task with AVX2 where the CPU has it (every path computes the same
/// bits: see [`crate::core::lanes`]). On the development machine (a Xeon with AVX-512) the law on a
/// block's 8 lanes in two AVX registers ([`crate::core::lanes::avx::A8`]) spilled a quarter of its
/// instructions to the stack and ran ~7 % slower than on 4 lanes at a time in one; AVX-512
/// ran 1.7–2× slower than AVX2.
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

/// [`evaluate_blocks`] on lanes `T`, on the instruction set of the caller.
#[inline(always)]
fn blocks_simd<T: Lanes>(x: &StepInput, task: &mut Task) {
    let StepInput {
        s,
        pairs,
        dt,
        energy,
        counted,
    } = *x;
    let Task {
        b0,
        ref mut blocks,
        ref mut out,
        ref mut t1,
        ref mut tally,
    } = *task;
    let last = pairs.len() - 1;
    let zero = T::splat(0.0);
    // rows clamped below n (they are, by construction) and arrays cut to n: one bounds check
    // per row instead of one per array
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
    let ahead = blocks.as_ptr();
    let nb = blocks.len();
    for (r, (blk, slot)) in blocks.iter_mut().zip(out.iter_mut()).enumerate() {
        if r + PREFETCH < nb {
            // SAFETY: the block is inside the slice
            prefetch(unsafe { ahead.add(r + PREFETCH) });
        }
        if blk.broken == u8::MAX {
            continue;
        }
        // the block's lanes T::N at a time (lanes at..at + T::N: links k..k + T::N)
        for at in (0..W).step_by(T::N) {
            let live = !blk.broken >> at & lanes;
            if live == 0 {
                continue;
            }
            let k = (b0 + r) * W + at;
            // padding lanes read the last link (and are never written)
            let row = |l: usize, a: usize| (pairs[(k + l).min(last)][a] as usize).min(n - 1);
            let i: [usize; W] = std::array::from_fn(|l| if l < T::N { row(l, 0) } else { 0 });
            let j: [usize; W] = std::array::from_fn(|l| if l < T::N { row(l, 1) } else { 0 });
            let v3 = gather3::<T>;
            let dv = sub(v3(pos, &j), v3(pos, &i));
            let d = norm2(dv).sqrt();
            let nrm = scale(dv, T::splat(1.0) / d);
            let b = Bodies {
                v1: v3(vel, &i),
                w1: v3(ang_vel, &i),
                v2: v3(vel, &j),
                w2: v3(ang_vel, &j),
            };
            let bits_of = |b: u8| b >> at & lanes;
            let old = LinkState {
                d0: T::load(&blk.d0, at),
                fn_last: T::load(&blk.fn_last, at),
                shear: ld3(&blk.shear, at),
                normal: ld3(&blk.normal, at),
                sliding: T::mask_of(bits_of(blk.sliding)),
                broken: T::mask(false),
                started: T::mask_of(bits_of(blk.started)),
            };
            let p = LinkParams {
                kn: T::load(&blk.kn, at),
                ks: T::load(&blk.ks, at),
                d_init: zero, // not used: Dmax is in `lim`
                tension: T::load(&blk.tension, at),
                cohesion: T::load(&blk.cohesion, at),
            };
            let law = LinkLaw {
                tan_phi_i: T::load(&blk.law.tan_phi_i, at),
                zeta: T::load(&blk.law.zeta, at),
            };
            let lim = TensionLimits {
                d_max: T::load(&blk.lim.d_max, at),
                soft_slope: T::load(&blk.lim.soft_slope, at),
            };
            let mut st = old;
            let (pf, e, broke) = cohesive_links(
                nrm,
                d,
                T::from_fn(|l| radius[i[l]]),
                T::from_fn(|l| radius[j[l]]),
                &b,
                &p,
                &law,
                &lim,
                &mut st,
                dt,
                energy,
            );
            // broken and padding lanes keep their bits, and their force slots stay zero
            let live_lanes = T::mask_of(live);
            if live != lanes {
                st.d0 = T::select(live_lanes, st.d0, old.d0);
                st.fn_last = T::select(live_lanes, st.fn_last, old.fn_last);
                st.shear = select(live_lanes, st.shear, old.shear);
                st.normal = select(live_lanes, st.normal, old.normal);
            }
            st.d0.store(&mut blk.d0, at);
            st.fn_last.store(&mut blk.fn_last, at);
            st3(st.shear, &mut blk.shear, at);
            st3(st.normal, &mut blk.normal, at);
            let was_sliding = bits_of(blk.sliding);
            let put = |bits: &mut u8, new: T::Mask| {
                let merged = T::bits(new) & live | bits_of(*bits) & !live;
                *bits = *bits & !(lanes << at) | merged << at;
            };
            put(&mut blk.sliding, st.sliding);
            put(&mut blk.started, st.started);
            let broke = T::bits(broke) & live;
            blk.broken |= broke << at;
            // (zeros in the lanes of broken links: the law's are garbage there)
            let keep = |x: [T; 3]| {
                if live == lanes {
                    x
                } else {
                    select(live_lanes, x, [zero; 3])
                }
            };
            st3(keep(pf.f), &mut slot.f, at);
            st3(keep(scale(pf.c, pf.a2)), &mut slot.t2, at);
            st3(keep(scale(pf.c, pf.a1)), &mut t1[r], at);
            tally.active += (live & !broke).count_ones() as u64;
            // energies in link order (a zero term changes no bit of the sum: skipped)
            if energy || T::any(e.fracture.ne(zero) | e.friction.ne(zero)) {
                let mut terms = [F8::default(); 3];
                for (t, x) in [e.elastic, e.fracture, e.friction]
                    .into_iter()
                    .zip(&mut terms)
                {
                    t.store(x, 0);
                }
                let [el, fr, fi] = terms;
                for l in (0..T::N).filter(|l| live >> l & 1 != 0) {
                    if counted.is_none_or(|c| c[i[l]]) {
                        tally.energy += LinkEnergy {
                            elastic: el.0[l],
                            fracture: fr.0[l],
                            friction: fi.0[l],
                        };
                    }
                }
            }
            for l in (0..T::N).filter(|l| broke >> l & 1 != 0) {
                let mode = if was_sliding >> l & 1 != 0 {
                    Rupture::Shear
                } else {
                    Rupture::Tension
                };
                tally.breaks.push(((k + l) as u32, mode));
            }
        }
    }
}

/// Sums what a DE receives as body 1 from its links `own` (`f`, `t1`: the force and the torque
/// of link k), in link order (a broken link's slot is an exact zero and changes no bit).
#[inline(always)]
fn own_forces(
    own: std::ops::Range<usize>,
    f: impl Fn(usize) -> V3,
    t1: impl Fn(usize) -> V3,
) -> [V3; 2] {
    let (mut fs, mut ts) = ([0.0; 3], [0.0; 3]);
    for k in own {
        fs = add(fs, f(k));
        ts = add(ts, t1(k));
    }
    [fs, ts]
}

/// Link k's lane of per-block vectors.
#[inline(always)]
fn lane_of(x: &[[F8; 3]], k: usize) -> V3 {
    lane(&x[k / W], k % W)
}

/// The force and the torque t2 of link k's slot in `out` (the slots of blocks 0..).
#[inline(always)]
fn slot_of(out: &[BlockForce], k: usize) -> [V3; 2] {
    let p = &out[k / W];
    [lane(&p.f, k % W), lane(&p.t2, k % W)]
}

/// One rupture of a link (tension, or shear when it was sliding).
pub type Crack = Break<Rupture>;

/// The link store (field-per-array, parallel to `pairs`) and its per-DE views.
#[derive(Debug, Default)]
pub struct Links {
    /// Sphere rows (i < j), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Constants and history, [`W`] links per block (see [`Links::params`], [`Links::state`]).
    blocks: Vec<Block>,
    /// Centre distance at creation D_init per link [m].
    d_init: Vec<f64>,
    /// Per-step force slots, a block's links each (zero for a broken link).
    out: Vec<BlockForce>,
    /// Links of DE i as body 1 (pairs sorted by first row): own_start[i]..own_start[i + 1].
    pub own_start: Vec<u32>,
    /// Force and torque DE i receives from its links as body 1 at the last evaluation, summed
    /// in link order.
    pub own_sum: Vec<[V3; 2]>,
    /// Links of DE i as body 2, in link order.
    incoming: Incidence,
    /// Links per DE at t = 0 (with those broken between DEs now held by no rank of a
    /// distributed run, see [`Links::set_counts`]).
    pub initial: Vec<u32>,
    /// Broken links per DE.
    pub broken: Vec<u32>,
    /// Rupture log, in order.
    pub cracks: Vec<Crack>,
    /// Intact links.
    pub intact: usize,
    tallies: Vec<Tally>,
    /// The DEs whose links as body 1 all lie in task t: rows task_des[t][0]..task_des[t][1]
    /// (they sum their forces in the task, while its slots are in cache); the others are in
    /// `straddle`.
    task_des: Vec<[u32; 2]>,
    /// DEs whose links as body 1 span tasks (or lie past the last), summed after them.
    straddle: Vec<u32>,
    /// Per task, the ranges of its links (from the task's first) that belong to `straddle` DEs.
    carry: Vec<Vec<std::ops::Range<usize>>>,
}

/// Mean of two concrete materials, field by field (the same material gives itself).
fn blend(a: &ConcreteMat, b: &ConcreteMat) -> ConcreteMat {
    if a == b {
        return a.clone();
    }
    let m = |x: f64, y: f64| 0.5 * (x + y);
    ConcreteMat {
        name: format!("{}+{}", a.name, b.name),
        young: m(a.young, b.young),
        poisson: m(a.poisson, b.poisson),
        density: m(a.density, b.density),
        alpha: m(a.alpha, b.alpha),
        beta: m(a.beta, b.beta),
        gamma: m(a.gamma, b.gamma),
        tensile_strength: m(a.tensile_strength, b.tensile_strength),
        cohesion: m(a.cohesion, b.cohesion),
        friction_angle: m(a.friction_angle, b.friction_angle),
        softening: m(a.softening, b.softening),
        residual_friction_angle: m(a.residual_friction_angle, b.residual_friction_angle),
        interaction_range: a.interaction_range.min(b.interaction_range),
    }
}

/// Constants of a link between materials `a`, `b` (radii ra, rb) at distance `d` [m].
pub fn link_constants(
    a: &ConcreteMat,
    ra: f64,
    b: &ConcreteMat,
    rb: f64,
    d: f64,
) -> (LinkParams, LinkLaw) {
    let c = blend(a, b);
    let s_int = std::f64::consts::PI * ra.min(rb).powi(2);
    let (kn, ks) = c.stiffness(s_int, d);
    (
        LinkParams {
            kn,
            ks,
            d_init: d,
            tension: s_int * c.tensile_strength,
            cohesion: s_int * c.cohesion,
        },
        LinkLaw {
            tan_phi_i: c.friction_angle.tan(),
            zeta: c.softening,
        },
    )
}

impl Links {
    /// Links of a scene at t = 0: concrete pairs with D ≤ γ_int·(Ra + Rb) (γ_int the smaller of
    /// the two materials').
    pub fn create(s: &Spheres, mats: &[Material]) -> Links {
        let concrete = |i: usize| match &mats[s.material[i] as usize] {
            Material::Concrete(c) => Some(c),
            _ => None,
        };
        let range = mats
            .iter()
            .filter_map(|m| {
                if let Material::Concrete(c) = m {
                    Some(c.interaction_range)
                } else {
                    None
                }
            })
            .fold(0.0, f64::max);
        let mut links = Links::default();
        if range > 0.0 {
            let mut nl = NeighbourList::new(0.0, range);
            nl.build(&s.pos, &s.radius, &[]);
            for &[i, j] in &nl.pairs {
                let (iu, ju) = (i as usize, j as usize);
                let (Some(a), Some(b)) = (concrete(iu), concrete(ju)) else {
                    continue;
                };
                let d = norm2(sub(s.pos[ju], s.pos[iu])).sqrt();
                if d == 0.0
                    || d > a.interaction_range.min(b.interaction_range)
                        * (s.radius[iu] + s.radius[ju])
                {
                    continue;
                }
                let (p, law) = link_constants(a, s.radius[iu], b, s.radius[ju], d);
                links.push([i, j], p, law, LinkState::new(&p));
            }
        }
        links.index(s.len());
        links
    }

    /// Appends a link (call [`Links::index`] after the last).
    pub fn push(&mut self, pair: [u32; 2], p: LinkParams, law: LinkLaw, state: LinkState) {
        let k = self.pairs.len();
        self.pairs.push(pair);
        self.d_init.push(p.d_init);
        if k.is_multiple_of(W) {
            self.blocks.push(Block {
                broken: u8::MAX, // padding
                ..Default::default()
            });
        }
        self.set_params(k, p, law);
        self.set_state(k, &state);
    }

    /// Constants of link k.
    pub fn params(&self, k: usize) -> LinkParams {
        let (b, l) = (&self.blocks[k / W], k % W);
        LinkParams {
            kn: b.kn.0[l],
            ks: b.ks.0[l],
            d_init: self.d_init[k],
            tension: b.tension.0[l],
            cohesion: b.cohesion.0[l],
        }
    }

    /// Material-pair constants of link k.
    pub fn law(&self, k: usize) -> LinkLaw {
        let (b, l) = (&self.blocks[k / W].law, k % W);
        LinkLaw {
            tan_phi_i: b.tan_phi_i.0[l],
            zeta: b.zeta.0[l],
        }
    }

    /// History of link k.
    pub fn state(&self, k: usize) -> LinkState {
        let (b, l) = (&self.blocks[k / W], k % W);
        LinkState {
            d0: b.d0.0[l],
            fn_last: b.fn_last.0[l],
            shear: lane(&b.shear, l),
            normal: lane(&b.normal, l),
            sliding: b.sliding >> l & 1 != 0,
            broken: b.broken >> l & 1 != 0,
            started: b.started >> l & 1 != 0,
        }
    }

    /// Whether link k is broken.
    pub fn is_broken(&self, k: usize) -> bool {
        self.blocks[k / W].broken >> (k % W) & 1 != 0
    }

    /// The constants of every link, in order.
    pub fn all_params(&self) -> Vec<LinkParams> {
        (0..self.len()).map(|k| self.params(k)).collect()
    }

    /// The history of every link, in order.
    pub fn all_states(&self) -> Vec<LinkState> {
        (0..self.len()).map(|k| self.state(k)).collect()
    }

    /// Sets the constants of link k (the per-DE views are unchanged).
    pub fn set_params(&mut self, k: usize, p: LinkParams, law: LinkLaw) {
        self.d_init[k] = p.d_init;
        let (b, l) = (&mut self.blocks[k / W], k % W);
        b.kn.0[l] = p.kn;
        b.ks.0[l] = p.ks;
        b.tension.0[l] = p.tension;
        b.cohesion.0[l] = p.cohesion;
        b.law.tan_phi_i.0[l] = law.tan_phi_i;
        b.law.zeta.0[l] = law.zeta;
        let lim = TensionLimits::of(&p, &law);
        b.lim.d_max.0[l] = lim.d_max;
        b.lim.soft_slope.0[l] = lim.soft_slope;
    }

    /// Sets the history of link k (call [`Links::index`] after changing whether it is broken).
    pub fn set_state(&mut self, k: usize, s: &LinkState) {
        let (b, l) = (&mut self.blocks[k / W], k % W);
        b.d0.0[l] = s.d0;
        b.fn_last.0[l] = s.fn_last;
        for a in 0..3 {
            b.shear[a].0[l] = s.shear[a];
            b.normal[a].0[l] = s.normal[a];
        }
        let set = |bits: &mut u8, on: bool| *bits = *bits & !(1 << l) | (on as u8) << l;
        set(&mut b.sliding, s.sliding);
        set(&mut b.broken, s.broken);
        set(&mut b.started, s.started);
    }

    /// Builds the per-DE views and counts for `n` DEs.
    pub fn index(&mut self, n: usize) {
        debug_assert!(
            self.pairs.windows(2).all(|w| w[0] < w[1]),
            "links sorted by rows"
        );
        self.out = vec![BlockForce::default(); self.blocks.len()];
        self.own_sum = vec![[[0.0; 3]; 2]; n];
        self.initial = vec![0; n];
        self.broken = vec![0; n];
        self.own_start = vec![0; n + 1];
        for (k, &[i, j]) in self.pairs.iter().enumerate() {
            let broken = self.is_broken(k);
            self.own_start[i as usize + 1] += 1;
            for b in [i, j] {
                self.initial[b as usize] += 1;
                if broken {
                    self.broken[b as usize] += 1;
                }
            }
        }
        for i in 0..n {
            self.own_start[i + 1] += self.own_start[i];
        }
        let pairs = &self.pairs;
        self.incoming.build(n, |visit| {
            for (k, &[_, j]) in pairs.iter().enumerate() {
                visit(j, k as u32);
            }
        });
        self.intact = (0..self.len()).filter(|&k| !self.is_broken(k)).count();
        // which task sums each DE's forces as body 1
        let ntasks = self.blocks.len().div_ceil(TASK_BLOCKS);
        self.task_des = vec![[u32::MAX, 0]; ntasks];
        self.straddle.clear();
        for i in 0..n {
            let (a, b) = (self.own_start[i] as usize, self.own_start[i + 1] as usize);
            let t = a / TASK_LINKS;
            if t < ntasks && b <= (t + 1) * TASK_LINKS {
                let r = &mut self.task_des[t];
                r[0] = r[0].min(i as u32);
                r[1] = i as u32 + 1;
            } else {
                self.straddle.push(i as u32);
            }
        }
        self.carry = vec![Vec::new(); ntasks];
        for &i in &self.straddle {
            let (a, b) = (
                self.own_start[i as usize] as usize,
                self.own_start[i as usize + 1] as usize,
            );
            if a < b {
                for t in a / TASK_LINKS..=(b - 1) / TASK_LINKS {
                    let k0 = t * TASK_LINKS;
                    self.carry[t].push(a.max(k0) - k0..b.min(k0 + TASK_LINKS) - k0);
                }
            }
        }
        let mut end = 0;
        for r in &mut self.task_des {
            if r[0] == u32::MAX {
                *r = [end; 2];
            }
            end = r[1];
        }
    }

    /// Number of links (intact or broken).
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// No link at all.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Damage of each DE: broken / initial links (0 for a DE that had none).
    pub fn damage(&self) -> Vec<f64> {
        self.initial
            .iter()
            .zip(&self.broken)
            .map(|(&i, &b)| if i > 0 { b as f64 / i as f64 } else { 0.0 })
            .collect()
    }

    /// Replaces the per-DE counts (links at t = 0, broken) by those a DE carries from a
    /// checkpoint or another rank (they include links this store no longer holds); each must
    /// count at least the links held and broken here, and no more broken than initial.
    pub fn set_counts(&mut self, counts: &[[u32; 2]]) -> Result<()> {
        if counts.len() != self.initial.len() {
            return Err(FracasError::scene(
                "link counts",
                None,
                counts.len(),
                format!("one (initial, broken) pair per DE ({})", self.initial.len()),
            ));
        }
        for (k, &[i, b]) in counts.iter().enumerate() {
            if i < self.initial[k] || b < self.broken[k] || b > i {
                return Err(FracasError::scene(
                    "link counts",
                    Some(k as u64),
                    format!("[{i}, {b}]"),
                    format!(
                        "at least the {} links held and {} broken here, broken <= initial",
                        self.initial[k], self.broken[k]
                    ),
                ));
            }
        }
        for (k, &[i, b]) in counts.iter().enumerate() {
            self.initial[k] = i;
            self.broken[k] = b;
        }
        Ok(())
    }

    /// Marks link `k` broken by the user (e.g. a notch); no crack is logged, no energy counted.
    /// Returns whether it was intact.
    pub fn break_link(&mut self, k: usize) -> bool {
        let mut st = self.state(k);
        if st.broken {
            return false;
        }
        st.broken = true;
        st.fn_last = 0.0;
        st.shear = [0.0; 3];
        self.set_state(k, &st);
        for b in self.pairs[k] {
            self.broken[b as usize] += 1;
        }
        let slot = &mut self.out[k / W];
        for c in 0..3 {
            slot.f[c].0[k % W] = 0.0;
            slot.t2[c].0[k % W] = 0.0;
        }
        self.intact -= 1;
        true
    }

    /// Evaluates every intact link; returns the energy terms and the links in force, and leaves
    /// the ruptures of this step in order for [`Links::ruptures`]. The links are evaluated
    /// [`W`] at a time (SIMD), in tasks of [`TASK_LINKS`] links whose energies and ruptures are
    /// tallied apart, so that nothing depends on the thread count. Each DE then sums what it
    /// receives as body 1 (`own_sum`, in link order): within the task that holds all its links,
    /// or after the tasks if they span several. What body 2 receives stays in `out`, for
    /// [`Links::add_forces`]. `counted`: the DEs whose links' energies count (None: all).
    fn compute(
        &mut self,
        s: &Spheres,
        dt: f64,
        track_energy: bool,
        counted: Option<&[bool]>,
    ) -> (LinkEnergy, u64) {
        let ntasks = self.blocks.len().div_ceil(TASK_BLOCKS);
        self.tallies.resize_with(ntasks, Default::default);
        // the own sums of each task's DEs
        let mut sums = Vec::with_capacity(ntasks);
        let (mut rest, mut at) = (&mut self.own_sum[..], 0);
        for &[a, b] in &self.task_des {
            let (a, b) = (a as usize, b as usize);
            let (_, tail) = std::mem::take(&mut rest).split_at_mut(a - at);
            let (mine, tail) = tail.split_at_mut(b - a);
            sums.push((a, mine));
            (rest, at) = (tail, b);
        }
        let (own_start, carry) = (&self.own_start[..], &self.carry);
        let input = StepInput {
            s,
            pairs: &self.pairs,
            dt,
            energy: track_energy,
            counted,
        };
        self.blocks
            .par_chunks_mut(TASK_BLOCKS)
            .zip(self.out.par_chunks_mut(TASK_BLOCKS))
            .zip(self.tallies.par_iter_mut())
            .zip(sums)
            .enumerate()
            .for_each(|(t, (((blocks, out), tally), (i0, sums)))| {
                let mut t1 = [[F8::default(); 3]; TASK_BLOCKS];
                tally.energy = LinkEnergy::default();
                tally.active = 0;
                tally.breaks.clear();
                let mut task = Task {
                    b0: t * TASK_BLOCKS,
                    blocks,
                    out: &mut *out,
                    t1: &mut t1,
                    tally: &mut *tally,
                };
                evaluate_blocks(&input, &mut task);
                let k0 = t * TASK_LINKS;
                let own = |i: usize| own_start[i] as usize - k0..own_start[i + 1] as usize - k0;
                for (r, sum) in sums.iter_mut().enumerate() {
                    *sum = own_forces(own(i0 + r), |k| slot_of(out, k)[0], |k| lane_of(&t1, k));
                }
                tally.carried.clear();
                for r in &carry[t] {
                    tally.carried.extend(r.clone().map(|k| lane_of(&t1, k)));
                }
            });
        // the DEs whose links span tasks, in order: each takes its links' torques from the
        // tasks it spans, in order
        let mut cursor = vec![0; self.tallies.len()];
        for &i in &self.straddle {
            let i = i as usize;
            let own = self.own_start[i] as usize..self.own_start[i + 1] as usize;
            let mut t1 = Vec::with_capacity(own.len());
            let mut k = own.start;
            while k < own.end {
                let t = k / TASK_LINKS;
                let m = own.end.min((t + 1) * TASK_LINKS) - k;
                t1.extend_from_slice(&self.tallies[t].carried[cursor[t]..cursor[t] + m]);
                cursor[t] += m;
                k += m;
            }
            let k0 = own.start;
            self.own_sum[i] = own_forces(own, |k| slot_of(&self.out, k)[0], |k| t1[k - k0]);
        }
        let mut total = LinkEnergy::default();
        let mut active = 0;
        for x in &self.tallies {
            total += x.energy;
            active += x.active;
        }
        (total, active)
    }

    /// Adds what DE `i` received from its links at the last evaluation to `f`, `t`: as body 2
    /// (Σ −f, Σ a2·c in link order), then as body 1 (`own_sum`).
    #[inline(always)]
    fn add_own_forces(&self, i: usize, f: &mut V3, t: &mut V3) {
        let (mut fl, mut tl) = ([0.0; 3], [0.0; 3]);
        for &k in self.incoming.row(i) {
            let [f, t2] = slot_of(&self.out, k as usize);
            fl = sub(fl, f);
            tl = add(tl, t2);
        }
        let [fo, to] = self.own_sum[i];
        *f = add(*f, add(fl, fo));
        *t = add(*t, add(tl, to));
    }

    /// Records the ruptures of the last evaluation (counts, crack log); `out` receives the
    /// pairs that broke, in link order.
    fn log_ruptures(&mut self, s: &Spheres, step: u64, time: f64, out: &mut Vec<[u32; 2]>) {
        out.clear();
        for x in &self.tallies {
            for &(k, mode) in &x.breaks {
                let [i, j] = self.pairs[k as usize];
                self.broken[i as usize] += 1;
                self.broken[j as usize] += 1;
                self.intact -= 1;
                let position = scale(add(s.pos[i as usize], s.pos[j as usize]), 0.5);
                self.cracks.push(Crack {
                    step,
                    time,
                    ids: [s.id[i as usize], s.id[j as usize]],
                    mode,
                    position,
                });
                out.push([i, j]);
            }
        }
    }
}

impl Bonded for Links {
    fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }
    fn is_broken(&self, k: usize) -> bool {
        Links::is_broken(self, k)
    }
}

impl ForceSource for Links {
    fn active(&self) -> bool {
        !self.is_empty()
    }
    #[inline(always)]
    fn add_forces<T: Lanes>(&self, i: usize, f: &mut V3, t: &mut V3) {
        self.add_own_forces(i, f, t)
    }
}

impl PairStore for Links {
    const NAME: &'static str = "cohesive links";
    type Params = (LinkParams, LinkLaw);
    type State = LinkState;
    type Mode = Rupture;

    fn record(&self, k: usize) -> Record<(LinkParams, LinkLaw), LinkState> {
        Record {
            pair: self.pairs[k],
            params: (self.params(k), self.law(k)),
            state: self.state(k),
        }
    }

    fn breaks(&self) -> &[Crack] {
        &self.cracks
    }

    fn take_breaks(&mut self) -> Vec<Crack> {
        std::mem::take(&mut self.cracks)
    }

    fn from_records(
        mut records: Vec<Record<(LinkParams, LinkLaw), LinkState>>,
        breaks: Vec<Crack>,
        n: usize,
    ) -> Self {
        records.sort_by_key(|r| r.pair);
        let mut links = Links::default();
        for r in records {
            links.push(r.pair, r.params.0, r.params.1, r.state);
        }
        links.cracks = breaks;
        links.index(n);
        links
    }

    fn joins(m1: u32, m2: u32, mats: &[Material], _: &(LinkParams, LinkLaw)) -> bool {
        let concrete = |m: u32| matches!(mats.get(m as usize), Some(Material::Concrete(_)));
        concrete(m1) && concrete(m2)
    }

    fn intact(&self) -> usize {
        self.intact
    }

    fn evaluate(
        &mut self,
        s: &Spheres,
        ctx: &StoreCtx,
        broke: &mut Vec<[u32; 2]>,
    ) -> (BondEnergy, u64) {
        let (e, active) = self.compute(s, ctx.dt, ctx.track_energy, ctx.counted);
        self.log_ruptures(s, ctx.step, ctx.time, broke);
        let e = BondEnergy {
            elastic: e.elastic,
            plastic: 0.0,
            friction: e.friction,
            fracture: e.fracture,
        };
        (e, active)
    }

    fn pairs_of(&self, i: usize, f: &mut dyn FnMut(usize)) {
        (self.own_start[i]..self.own_start[i + 1]).for_each(|k| f(k as usize));
        self.incoming.row(i).iter().for_each(|&k| f(k as usize));
    }

    /// Kn, Ks of the link, its forces acting at the contact point of ScGeom (arms r − un/2).
    fn stiffness(&self, k: usize, s: &Spheres) -> BondStiffness {
        let [i, j] = self.pairs[k];
        let (ri, rj) = (s.radius[i as usize], s.radius[j as usize]);
        let d = norm2(sub(s.pos[j as usize], s.pos[i as usize])).sqrt();
        let un = ri + rj - d;
        let p = self.params(k);
        BondStiffness {
            kn: p.kn,
            ks: p.ks,
            arms: [ri - 0.5 * un, rj - 0.5 * un],
            k_bend: 0.0,
            k_twist: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::concrete::cohesive_link;
    use crate::neighbour::tests::lcg;
    use crate::scene::Scene;

    /// `n` random DEs with random motion, and links in every state: fresh, started, sliding, on
    /// the softening branch, past Dmax, broken; a third of the material pairs brittle (ζ = 0).
    /// With `big`, the first DE is 20 times larger, in the middle, and linked to most DEs (its
    /// links fill whole tasks).
    fn scene(seed: u64, n: u64, big: bool) -> (Spheres, Links) {
        let mut seed = seed;
        let mut sc = Scene::default();
        let mat = |zeta: f64| ConcreteMat {
            name: format!("c{zeta}"),
            softening: zeta,
            ..ConcreteMat::ordinary(1.5)
        };
        let ms = [sc.add_material(mat(1.0)), sc.add_material(mat(0.0))];
        let side = 0.02 * (n as f64 / 300.0).cbrt();
        for id in 0..n {
            let mut x = [0.0; 3];
            for c in &mut x {
                *c = side * lcg(&mut seed);
            }
            let m = ms[(lcg(&mut seed) < 0.3) as usize];
            let r = 1e-3 * (0.8 + 0.4 * lcg(&mut seed)) * if big && id == 0 { 20.0 } else { 1.0 };
            if big && id == 0 {
                x = [0.5 * side; 3];
            }
            let row = sc.add_sphere(id, x, r, m);
            for c in 0..3 {
                sc.spheres.vel[row][c] = 20.0 * (lcg(&mut seed) - 0.5);
                sc.spheres.ang_vel[row][c] = 2e4 * (lcg(&mut seed) - 0.5);
            }
        }
        let mut links = Links::create(&sc.spheres, &sc.materials);
        for k in 0..links.len() {
            let (p, law) = (links.params(k), links.law(k));
            let mut st = links.state(k);
            let u = lcg(&mut seed);
            // D0 from well inside compression to past Dmax
            let lim = TensionLimits::of(&p, &law);
            st.d0 = p.d_init - (lim.d_max - p.d_init) * (4.0 * u - 2.0);
            if lcg(&mut seed) < 0.8 {
                st.started = true;
                let [i, j] = links.pairs[k];
                let s = &sc.spheres;
                let dv = sub(s.pos[j as usize], s.pos[i as usize]);
                st.normal = scale(dv, 1.0 / norm2(dv).sqrt());
                st.normal[0] += 0.01 * lcg(&mut seed);
                let fs = p.cohesion * 2.0 * lcg(&mut seed);
                st.shear = [
                    fs * lcg(&mut seed),
                    -fs * lcg(&mut seed),
                    fs * lcg(&mut seed),
                ];
                st.sliding = lcg(&mut seed) < 0.3;
                st.fn_last = p.tension * (lcg(&mut seed) - 0.5);
            }
            st.broken = lcg(&mut seed) < 0.1;
            links.set_state(k, &st);
        }
        links.index(sc.spheres.len());
        (sc.spheres, links)
    }

    #[test]
    fn simd_links_give_the_scalar_laws_bits() {
        let dt = 1e-7;
        for (energy, big) in [(true, false), (false, false), (true, true)] {
            let (s, mut links) = if big {
                scene(3, 3000, true)
            } else {
                scene(7, 300, false)
            };
            if big {
                let own = links.own_start[1] as usize;
                assert!(
                    own > 2 * TASK_LINKS,
                    "the big DE's links fill a task: {own}"
                );
            }
            let mut own = vec![([0.0; 3], [0.0; 3]); s.len()];
            // the scalar law, link by link, in link order
            let mut want = Vec::new();
            // energies are summed per task, then over the tasks
            let mut per_task = vec![LinkEnergy::default(); links.len().div_ceil(TASK_LINKS)];
            let mut cracks = Vec::new();
            let mut softened = 0;
            for k in 0..links.len() {
                let mut st = links.state(k);
                if st.broken {
                    want.push((st, [[0.0; 3]; 2]));
                    continue;
                }
                let [i, j] = links.pairs[k].map(|r| r as usize);
                let dv = sub(s.pos[j], s.pos[i]);
                let d = norm2(dv).sqrt();
                let b = Bodies {
                    v1: s.vel[i],
                    w1: s.ang_vel[i],
                    v2: s.vel[j],
                    w2: s.ang_vel[j],
                };
                let (p, law) = (links.params(k), links.law(k));
                let (pf, e, r) = cohesive_link(
                    scale(dv, 1.0 / d),
                    d,
                    s.radius[i],
                    s.radius[j],
                    &b,
                    &p,
                    &law,
                    &mut st,
                    dt,
                    energy,
                );
                per_task[k / TASK_LINKS] += e;
                own[i] = (add(own[i].0, pf.f), add(own[i].1, scale(pf.c, pf.a1)));
                if let Some(mode) = r {
                    cracks.push((k as u32, mode));
                } else if e.fracture > 0.0 {
                    softened += 1;
                }
                want.push((st, [pf.f, scale(pf.c, pf.a2)]));
            }
            let mut total = LinkEnergy::default();
            for e in per_task {
                total += e;
            }
            let (got_e, active) = links.compute(&s, dt, energy, None);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            for (k, (st, pf)) in want.iter().enumerate() {
                assert_eq!(links.state(k), *st, "state of link {k}");
                let got = slot_of(&links.out, k);
                assert_eq!(bits(&got.concat()), bits(&pf.concat()), "force of link {k}");
            }
            for (i, (f, t)) in own.iter().enumerate() {
                let [fo, to] = links.own_sum[i];
                assert_eq!(bits(&[*f, *t].concat()), bits(&[fo, to].concat()), "DE {i}");
            }
            let e3 = |e: LinkEnergy| [e.elastic, e.fracture, e.friction];
            assert_eq!(bits(&e3(got_e)), bits(&e3(total)));
            let got: Vec<_> = links
                .tallies
                .iter()
                .flat_map(|t| t.breaks.clone())
                .collect();
            assert_eq!(got, cracks);
            let broken = want.iter().filter(|(st, _)| st.broken).count();
            assert_eq!(active as usize, links.len() - broken);
            // every branch was taken
            let n_tension = cracks.iter().filter(|c| c.1 == Rupture::Tension).count();
            assert!(n_tension > 10 && cracks.len() > n_tension, "{cracks:?}");
            assert!(
                want.iter()
                    .filter(|(st, _)| st.sliding && !st.broken)
                    .count()
                    > 10
            );
            assert!(softened > 10, "links on the softening branch: {softened}");
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let (s, mut portable) = scene(11, 300, false);
        let (_, mut dispatched) = scene(11, 300, false);
        let dt = 1e-7;
        dispatched.compute(&s, dt, true, None);
        // the portable kernel on the same links
        let n = portable.blocks.len().div_ceil(TASK_BLOCKS);
        portable.tallies.resize_with(n, Default::default);
        let pairs = portable.pairs.clone();
        for (t, ((blocks, out), tally)) in portable
            .blocks
            .chunks_mut(TASK_BLOCKS)
            .zip(portable.out.chunks_mut(TASK_BLOCKS))
            .zip(&mut portable.tallies)
            .enumerate()
        {
            let input = StepInput {
                s: &s,
                pairs: &pairs,
                dt,
                energy: true,
                counted: None,
            };
            let mut task = Task {
                b0: t * TASK_BLOCKS,
                blocks,
                out,
                t1: &mut [[F8::default(); 3]; TASK_BLOCKS],
                tally,
            };
            blocks_simd::<F8>(&input, &mut task);
        }
        assert_eq!(portable.all_states(), dispatched.all_states());
        let bits = |l: &Links| {
            (0..l.len())
                .flat_map(|k| slot_of(&l.out, k).concat())
                .map(f64::to_bits)
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&portable), bits(&dispatched));
        assert_eq!(portable.tallies, dispatched.tallies);
    }
}
