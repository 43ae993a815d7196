//! Bonded pairs other than the concrete links: the beam links of the bars
//! ([`crate::laws::steel`]) and the steel–concrete interface links. A store holds one law's
//! bonds, made once at t = 0, sorted by rows, evaluated every step in a fixed order; a broken
//! bond stays in the list, marked, so that the per-DE sums keep their order and bits (as
//! [`crate::de::links::Links`] does for concrete). Work is split by DE: DE i evaluates the bonds
//! where it is body 1 and sums them on the spot; body 2's share goes through a per-bond slot.
//! Bars are a few per cent of the DEs: every per-DE array covers only the DEs that have bonds,
//! so a step costs what the bonds cost.

use super::store::{Bonded, Break, PairStore, Record, StoreCtx};
use crate::core::incidence::{ForceSource, Incidence};
use crate::core::lanes::Lanes;
use crate::core::par::CHUNK;
use crate::core::vec3::{add, norm2, scale, sub, V3};
use crate::laws::contact::Bodies;
use crate::laws::{BondLaw, BondStiffness, Material};
use crate::state::energy::BondEnergy;
use crate::state::spheres::Spheres;
use rayon::prelude::*;

/// The bonds of one law (field-per-array, parallel to `pairs`) and their per-DE views.
#[derive(Debug)]
pub struct Bonds<L: BondLaw> {
    /// Sphere rows (i < j), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Constants per bond.
    pub params: Vec<L::Params>,
    /// History per bond.
    pub state: Vec<L::State>,
    /// Rupture log, in order.
    pub breaks: Vec<Break<L::Mode>>,
    /// Intact bonds.
    pub intact: usize,
    /// What body 2 of each bond received at the last evaluation: force, torque.
    out: Vec<[V3; 2]>,
    /// The DEs that are body 1 of some bond (increasing), their bonds
    /// `own_start[r]..own_start[r + 1]` (contiguous: pairs are sorted) and what they received
    /// from them at the last evaluation.
    own_rows: Vec<u32>,
    own_start: Vec<u32>,
    own_sum: Vec<[V3; 2]>,
    /// The DEs of any bond (increasing); `slot[i]` is DE i's index in it (NONE: no bond).
    touched: Vec<u32>,
    slot: Vec<u32>,
    /// Per touched DE: its bonds as body 2 in bond order, its index in `own_rows` (NONE: none),
    /// and the total it received.
    incoming: Incidence,
    own_of: Vec<u32>,
    total: Vec<[V3; 2]>,
    chunk: Vec<(BondEnergy, u64, Vec<(u32, L::Mode)>)>,
}

const NONE: u32 = u32::MAX;

impl<L: BondLaw> Default for Bonds<L> {
    fn default() -> Self {
        Bonds {
            pairs: Vec::new(),
            params: Vec::new(),
            state: Vec::new(),
            breaks: Vec::new(),
            intact: 0,
            out: Vec::new(),
            own_rows: Vec::new(),
            own_start: Vec::new(),
            own_sum: Vec::new(),
            touched: Vec::new(),
            slot: Vec::new(),
            incoming: Incidence::default(),
            own_of: Vec::new(),
            total: Vec::new(),
            chunk: Vec::new(),
        }
    }
}

impl<L: BondLaw> Bonds<L> {
    /// Appends a bond (pairs must come sorted; call [`Bonds::index`] after the last).
    pub fn push(&mut self, pair: [u32; 2], p: L::Params, s: L::State) {
        self.pairs.push(pair);
        self.params.push(p);
        self.state.push(s);
    }

    /// Builds the per-DE views for `n` DEs.
    pub fn index(&mut self, n: usize) {
        debug_assert!(self.pairs.windows(2).all(|w| w[0] < w[1]), "bonds sorted");
        self.out = vec![[[0.0; 3]; 2]; self.pairs.len()];
        self.own_rows.clear();
        self.own_start.clear();
        for (k, &[i, _]) in self.pairs.iter().enumerate() {
            if self.own_rows.last() != Some(&i) {
                self.own_rows.push(i);
                self.own_start.push(k as u32);
            }
        }
        self.own_start.push(self.pairs.len() as u32);
        self.own_sum = vec![[[0.0; 3]; 2]; self.own_rows.len()];
        let mut touched: Vec<u32> = self.pairs.iter().flatten().copied().collect();
        touched.sort_unstable();
        touched.dedup();
        self.slot = vec![NONE; n];
        for (t, &i) in touched.iter().enumerate() {
            self.slot[i as usize] = t as u32;
        }
        let m = touched.len();
        self.own_of = vec![NONE; m];
        for (r, &i) in self.own_rows.iter().enumerate() {
            self.own_of[self.slot[i as usize] as usize] = r as u32;
        }
        let (pairs, slot) = (&self.pairs, &self.slot);
        self.incoming.build(m, |visit| {
            for (k, &[_, j]) in pairs.iter().enumerate() {
                visit(slot[j as usize], k as u32);
            }
        });
        self.total = vec![[[0.0; 3]; 2]; m];
        self.touched = touched;
        self.intact = self.state.iter().filter(|s| !L::broken(s)).count();
    }

    /// Number of bonds (intact or broken).
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// No bond at all.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Evaluates every intact bond; returns the energy terms (those of DEs `counted` only, all
    /// if None) and the bonds in force. Energies and ruptures are kept per chunk of CHUNK
    /// bond-holding DEs, so nothing depends on the thread count; the ruptures wait for
    /// `Bonds::log_ruptures`. Then sums what each DE received, for the gather.
    fn compute(&mut self, s: &Spheres, dt: f64, counted: Option<&[bool]>) -> (BondEnergy, u64) {
        let nchunks = self.own_rows.len().div_ceil(CHUNK);
        self.chunk
            .resize_with(nchunks, || (BondEnergy::default(), 0, Vec::new()));
        let (mut params, mut state, mut out) =
            (&self.params[..], &mut self.state[..], &mut self.out[..]);
        let mut work = Vec::with_capacity(nchunks);
        for (ch, own) in self.own_sum.chunks_mut(CHUNK).enumerate() {
            let r0 = ch * CHUNK;
            let m = (self.own_start[r0 + own.len()] - self.own_start[r0]) as usize;
            let (p, rest_p) = params.split_at(m);
            let (st, rest_s) = std::mem::take(&mut state).split_at_mut(m);
            let (o, rest_o) = std::mem::take(&mut out).split_at_mut(m);
            (params, state, out) = (rest_p, rest_s, rest_o);
            work.push((r0, own, p, st, o));
        }
        let (pairs, own_start, own_rows) =
            (&self.pairs[..], &self.own_start[..], &self.own_rows[..]);
        work.into_par_iter()
            .zip(self.chunk.par_iter_mut())
            .for_each(
                |((r0, own, params, state, out), (energy, active, breaks))| {
                    *energy = BondEnergy::default();
                    *active = 0;
                    breaks.clear();
                    let k0 = own_start[r0] as usize;
                    for (dr, sum) in own.iter_mut().enumerate() {
                        let r = r0 + dr;
                        let i = own_rows[r] as usize;
                        let counts = counted.is_none_or(|c| c[i]);
                        let (mut f, mut t) = ([0.0; 3], [0.0; 3]);
                        for k in own_start[r] as usize..own_start[r + 1] as usize {
                            let kl = k - k0;
                            let st = &mut state[kl];
                            if L::broken(st) {
                                continue;
                            }
                            let j = pairs[k][1] as usize;
                            let dv = sub(s.pos[j], s.pos[i]);
                            let d = norm2(dv).sqrt();
                            let b = Bodies {
                                v1: s.vel[i],
                                w1: s.ang_vel[i],
                                v2: s.vel[j],
                                w2: s.ang_vel[j],
                            };
                            let (bf, e, rupture) = L::evaluate(
                                scale(dv, 1.0 / d),
                                d,
                                s.radius[i],
                                s.radius[j],
                                &b,
                                &params[kl],
                                st,
                                dt,
                            );
                            f = add(f, bf.f);
                            t = add(t, bf.t1);
                            out[kl] = [scale(bf.f, -1.0), bf.t2];
                            if counts {
                                *energy += e;
                            }
                            match rupture {
                                Some(mode) => breaks.push((k as u32, mode)),
                                None => *active += 1,
                            }
                        }
                        *sum = [f, t];
                    }
                },
            );
        // per DE: as body 2 (in bond order), then as body 1
        let (out, own_sum) = (&self.out[..], &self.own_sum[..]);
        let (incoming, own_of) = (&self.incoming, &self.own_of[..]);
        self.total
            .par_iter_mut()
            .enumerate()
            .for_each(|(t, total)| {
                let (mut fb, mut tb) = ([0.0; 3], [0.0; 3]);
                for &k in incoming.row(t) {
                    let [fo, to] = out[k as usize];
                    fb = add(fb, fo);
                    tb = add(tb, to);
                }
                let [fo, to] = match own_of[t] {
                    NONE => [[0.0; 3]; 2],
                    r => own_sum[r as usize],
                };
                *total = [add(fb, fo), add(tb, to)];
            });
        let mut total = BondEnergy::default();
        let mut active = 0;
        for (e, a, _) in &self.chunk {
            total += *e;
            active += a;
        }
        (total, active)
    }

    /// Logs the ruptures of the last [`Bonds::evaluate`]; `out` receives the pairs that broke,
    /// in bond order.
    fn log_ruptures(&mut self, s: &Spheres, step: u64, time: f64, out: &mut Vec<[u32; 2]>) {
        out.clear();
        for (_, _, breaks) in &self.chunk {
            for &(k, mode) in breaks {
                let [i, j] = self.pairs[k as usize];
                let (i, j) = (i as usize, j as usize);
                self.intact -= 1;
                self.breaks.push(Break {
                    step,
                    time,
                    ids: [s.id[i], s.id[j]],
                    mode,
                    position: scale(add(s.pos[i], s.pos[j]), 0.5),
                });
                out.push([i as u32, j as u32]);
            }
        }
    }
}

impl<L: BondLaw> Bonded for Bonds<L> {
    fn pairs(&self) -> &[[u32; 2]] {
        &self.pairs
    }
    fn is_broken(&self, k: usize) -> bool {
        L::broken(&self.state[k])
    }
}

impl<L: BondLaw> ForceSource for Bonds<L> {
    fn active(&self) -> bool {
        !self.is_empty()
    }

    /// Adds what DE `i` received from its bonds at the last evaluation to `f`, `t`.
    #[inline(always)]
    fn add_forces<T: Lanes>(&self, i: usize, f: &mut V3, t: &mut V3) {
        let slot = self.slot[i];
        if slot != NONE {
            let [fo, to] = self.total[slot as usize];
            *f = add(*f, fo);
            *t = add(*t, to);
        }
    }
}

impl<L: BondLaw> PairStore for Bonds<L> {
    const NAME: &'static str = L::NAME;
    type Params = L::Params;
    type State = L::State;
    type Mode = L::Mode;

    fn record(&self, k: usize) -> Record<L::Params, L::State> {
        Record {
            pair: self.pairs[k],
            params: self.params[k],
            state: self.state[k],
        }
    }

    fn breaks(&self) -> &[Break<L::Mode>] {
        &self.breaks
    }

    fn take_breaks(&mut self) -> Vec<Break<L::Mode>> {
        std::mem::take(&mut self.breaks)
    }

    fn from_records(
        mut records: Vec<Record<L::Params, L::State>>,
        breaks: Vec<Break<L::Mode>>,
        n: usize,
    ) -> Self {
        records.sort_by_key(|r| r.pair);
        let mut b = Bonds::default();
        for r in records {
            b.push(r.pair, r.params, r.state);
        }
        b.breaks = breaks;
        b.index(n);
        b
    }

    fn joins(m1: u32, m2: u32, mats: &[Material], p: &L::Params) -> bool {
        L::joins(m1, m2, mats, p)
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
        let r = self.compute(s, ctx.dt, ctx.counted);
        self.log_ruptures(s, ctx.step, ctx.time, broke);
        r
    }

    fn pairs_of(&self, i: usize, f: &mut dyn FnMut(usize)) {
        let Some(&t) = self.slot.get(i).filter(|&&t| t != NONE) else {
            return;
        };
        let r = self.own_of[t as usize];
        if r != NONE {
            let r = r as usize;
            (self.own_start[r]..self.own_start[r + 1]).for_each(|k| f(k as usize));
        }
        self.incoming.row(t as usize).iter().for_each(|&k| f(k as usize));
    }

    fn stiffness(&self, k: usize, s: &Spheres) -> BondStiffness {
        let [i, j] = self.pairs[k];
        let (iu, ju) = (i as usize, j as usize);
        let d = norm2(sub(s.pos[ju], s.pos[iu])).sqrt();
        L::stiffness(&self.params[k], d, s.radius[iu], s.radius[ju])
    }
}
