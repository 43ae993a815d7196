//! A simulation split over ranks, with results identical to the serial run bit for bit.
//!
//! Each rank holds a local [`Simulation`] over its own DEs and the ghosts (remote DEs within
//! `halo` of its box, [`Partition::distance`]), in **global row order**, so that local pair
//! lists and per-DE sums run in the serial order. Every pair (contact, cohesive link, or a bar's
//! beam or steel–concrete link) with one DE on
//! the rank is evaluated there from bit-identical copies, so a pair across a border is
//! evaluated by both ranks with the same history and the same breakage decision (the approach
//! of YADE's mpy; ../shared/reference/state-of-the-art.md §3.9). Ghosts are fully blocked
//! locally and overwritten after every step by their owners' values (position, velocity,
//! angular velocity).
//!
//! Each rank rebuilds its local Verlet lists when its DEs need it (the bits do not depend on
//! when lists are rebuilt: a pair out of contact adds an exact zero). When an owned DE has
//! moved by half the decomposition skin (four Verlet skins) since the last decomposition,
//! every rank **re-decomposes** at the same step: each sends its DEs to their (new) owners and
//! as ghosts to every rank whose box is within the halo, with the authoritative history of
//! the pairs whose first DE (lower global row) it owns; the local simulations are rebuilt from
//! that. A DE of radius r is a ghost within max(r + R_max + skin, longest intact bond) +
//! decomposition skin of a box (recomputed at every decomposition), so that every partner of
//! an owned DE is local until the next decomposition; decompositions do not change the bits
//! either.
//!
//! The sub-domains are cut again (weighted RCB of the current positions, loads 1 + intact
//! links and bar bonds + contacts per DE) when the load max/mean exceeds [`Rebalance::threshold`] at a
//! decomposition, at most every [`Rebalance::min_interval`] steps; the imbalance is that of
//! the counted load or of the measured compute time ([`Imbalance`]). The cuts never change the
//! bits.
//!
//! Energies: each rank counts its own DEs, the pairs whose first DE it owns and their wall
//! forces ([`Simulation::set_counted`]), and keeps what its earlier local simulations
//! accumulated; [`Distributed::energy`] sums the ranks (the serial values to round-off). Wall
//! forces are the rank's part of the sum.
//!
//! Limit of this version: a pair across a border is evaluated on both sides (see
//! BENCHMARKS.md for what that costs).

use super::codec::{In, Out};
use super::rcb::Partition;
use super::Comm;
use crate::core::error::{FracasError, Result};
use crate::core::vec3::{norm2, sub, V3};
use crate::de::bonds::{BondBreak, BondRec, Bonds};
use crate::de::contacts::SavedContacts;
use crate::de::links::{Crack, Links};
use crate::laws::concrete::{LinkLaw, LinkParams, LinkState, Rupture};
use crate::laws::contact::ContactHistory;
use crate::laws::interface::InterfaceLaw;
use crate::laws::steel::BeamLaw;
use crate::laws::BondLaw;
use crate::laws::Material;
use crate::scene::{Scene, Settings};
use crate::simulation::{SimOptions, Simulation};
use crate::state::energy::Energy;
use crate::state::spheres::{Spheres, Wall};
use std::collections::HashMap;

/// All six DOFs blocked (ghosts move only by their owners' updates).
const ALL_DOFS: u8 = 0b11_1111;

/// Counters of a distributed run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stats {
    /// Re-decompositions (migration and new ghost sets), the initial one included.
    pub decompositions: u64,
    /// DEs this rank owns now.
    pub owned: usize,
    /// Ghosts this rank holds now.
    pub ghosts: usize,
    /// DEs that arrived from another owner, summed over the run.
    pub migrated_in: u64,
    /// Bytes sent by this rank for ghost updates, summed over the steps.
    pub ghost_bytes: u64,
    /// Bytes sent by this rank at decompositions.
    pub decomposition_bytes: u64,
    /// Current halo width for the largest DE [m] (a DE of radius r is a ghost within
    /// max(r + R_max + skin, longest link) + decomposition skin of a box).
    pub halo: f64,
    /// Repartitions (new RCB cuts from the current positions and loads).
    pub repartitions: u64,
    /// Load imbalance max/mean over the ranks at the last decomposition, and right after the
    /// last repartition (load: see [`Distributed::load`]).
    pub imbalance: f64,
    /// See `imbalance`.
    pub imbalance_after_repartition: f64,
    /// Wall time of this rank's local steps (forces and integration) [s].
    pub compute_seconds: f64,
    /// Imbalance max/mean of the compute time between the last two decompositions.
    pub time_imbalance: f64,
}

/// When to cut the sub-domains again: the imbalance max/mean over the ranks must exceed
/// `threshold` at a decomposition, `min_interval` steps at least after the previous cut
/// (hysteresis). The new cuts always weigh the DEs by their counted load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rebalance {
    /// Imbalance max/mean above which to repartition [-] (infinity: never).
    pub threshold: f64,
    /// Fewest steps between two repartitions.
    pub min_interval: u64,
    /// What the imbalance measures.
    pub measure: Imbalance,
}

/// The imbalance that triggers a repartition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Imbalance {
    /// The counted load (1 + intact links + contacts per owned DE): the same run makes the
    /// same cuts.
    Load,
    /// The measured compute time of the local steps since the last decomposition (what the
    /// machine really spends; the cuts then vary from run to run, the bits do not).
    Time,
}

impl Default for Rebalance {
    /// Imbalance of the counted load above 1.2, at most every 100 steps.
    fn default() -> Self {
        Rebalance {
            threshold: 1.2,
            min_interval: 100,
            measure: Imbalance::Load,
        }
    }
}

/// One DE as sent between ranks.
#[derive(Debug, Clone, Copy)]
struct DeRec {
    global: u32,
    /// The receiver owns it (else it is a ghost there).
    owned: bool,
    /// Its owner (after the decomposition).
    owner: u32,
    id: u64,
    pos: V3,
    vel: V3,
    ang_vel: V3,
    inertia: V3,
    radius: f64,
    mass: f64,
    material: u32,
    blocked: u8,
    initial_links: u32,
    broken_links: u32,
}

impl DeRec {
    fn put(&self, o: &mut Out) {
        o.u32(self.global);
        o.u8(self.owned as u8);
        o.u32(self.owner);
        o.u64(self.id);
        for v in [self.pos, self.vel, self.ang_vel, self.inertia] {
            o.v3(v);
        }
        o.f64(self.radius);
        o.f64(self.mass);
        o.u32(self.material);
        o.u8(self.blocked);
        o.u32(self.initial_links);
        o.u32(self.broken_links);
    }
    fn get(i: &mut In) -> Result<DeRec> {
        Ok(DeRec {
            global: i.u32()?,
            owned: i.u8()? != 0,
            owner: i.u32()?,
            id: i.u64()?,
            pos: i.v3()?,
            vel: i.v3()?,
            ang_vel: i.v3()?,
            inertia: i.v3()?,
            radius: i.f64()?,
            mass: i.f64()?,
            material: i.u32()?,
            blocked: i.u8()?,
            initial_links: i.u32()?,
            broken_links: i.u32()?,
        })
    }
}

fn put_contact(o: &mut Out, a: u32, b: u32, h: &ContactHistory) {
    o.u32(a);
    o.u32(b);
    o.u8(h.active as u8);
    o.v3(h.normal);
    o.v3(h.shear);
    o.f64(h.kn);
    o.f64(h.ks);
    o.f64(h.tan_phi);
}

fn get_contact(i: &mut In) -> Result<([u32; 2], ContactHistory)> {
    Ok((
        [i.u32()?, i.u32()?],
        ContactHistory {
            active: i.u8()? != 0,
            normal: i.v3()?,
            shear: i.v3()?,
            kn: i.f64()?,
            ks: i.f64()?,
            tan_phi: i.f64()?,
        },
    ))
}

type LinkRec = ([u32; 2], LinkParams, LinkLaw, LinkState);

fn put_link(o: &mut Out, a: u32, b: u32, p: &LinkParams, l: &LinkLaw, s: &LinkState) {
    o.u32(a);
    o.u32(b);
    for x in [
        p.kn,
        p.ks,
        p.d_init,
        p.tension,
        p.cohesion,
        l.tan_phi_i,
        l.zeta,
        s.d0,
        s.fn_last,
    ] {
        o.f64(x);
    }
    o.v3(s.shear);
    o.v3(s.normal);
    o.u8(s.sliding as u8 | (s.broken as u8) << 1 | (s.started as u8) << 2);
}

fn get_link(i: &mut In) -> Result<LinkRec> {
    let pair = [i.u32()?, i.u32()?];
    let mut x = [0.0; 9];
    for v in &mut x {
        *v = i.f64()?;
    }
    let (shear, normal, flags) = (i.v3()?, i.v3()?, i.u8()?);
    Ok((
        pair,
        LinkParams {
            kn: x[0],
            ks: x[1],
            d_init: x[2],
            tension: x[3],
            cohesion: x[4],
        },
        LinkLaw {
            tan_phi_i: x[5],
            zeta: x[6],
        },
        LinkState {
            d0: x[7],
            fn_last: x[8],
            shear,
            normal,
            sliding: flags & 1 != 0,
            broken: flags & 2 != 0,
            started: flags & 4 != 0,
        },
    ))
}

fn put_bond<L: BondLaw>(o: &mut Out, a: u32, b: u32, p: &L::Params, s: &L::State) {
    o.u32(a);
    o.u32(b);
    let mut x = Vec::with_capacity(L::FLOATS);
    let flags = L::pack(p, s, &mut x);
    for v in x {
        o.f64(v);
    }
    o.u8(flags);
}

fn get_bond<L: BondLaw>(i: &mut In) -> Result<BondRec<L>> {
    let pair = [i.u32()?, i.u32()?];
    let mut x = vec![0.0; L::FLOATS];
    for v in &mut x {
        *v = i.f64()?;
    }
    let (p, s) = L::unpack(&x, i.u8()?);
    Ok((pair, p, s))
}

fn put_breaks<L: BondLaw>(o: &mut Out, log: &[BondBreak<L::Mode>]) {
    o.u32(log.len() as u32);
    for k in log {
        o.u64(k.step);
        o.f64(k.time);
        o.u64(k.ids[0]);
        o.u64(k.ids[1]);
        o.u8(L::mode_code(k.mode));
        o.v3(k.position);
    }
}

fn get_breaks<L: BondLaw>(i: &mut In, out: &mut Vec<BondBreak<L::Mode>>) -> Result<()> {
    for _ in 0..i.u32()? {
        let (step, time, a, b) = (i.u64()?, i.f64()?, i.u64()?, i.u64()?);
        let mode = L::mode_from(i.u8()?)
            .ok_or_else(|| FracasError::format("rank message", "unknown rupture mode"))?;
        out.push(BondBreak {
            step,
            time,
            ids: [a, b],
            mode,
            position: i.v3()?,
        });
    }
    Ok(())
}

/// The bonds of the bars held by a rank, with the ruptures it logged (of bonds whose first DE
/// it owned when they broke): beam links and steel–concrete links.
#[derive(Default)]
struct BarBonds {
    beams: Vec<BondRec<BeamLaw>>,
    interfaces: Vec<BondRec<InterfaceLaw>>,
    beam_breaks: Vec<BondBreak<<BeamLaw as BondLaw>::Mode>>,
    interface_breaks: Vec<BondBreak<<InterfaceLaw as BondLaw>::Mode>>,
}

/// What one rank receives at a decomposition.
#[derive(Default)]
struct Received {
    des: Vec<DeRec>,
    contacts: SavedContacts,
    wall_contacts: SavedContacts,
    links: Vec<LinkRec>,
    bars: BarBonds,
}

impl Received {
    fn read(&mut self, bytes: &[u8]) -> Result<()> {
        let mut i = In::new(bytes);
        self.read_from(&mut i)?;
        if !i.done() {
            return Err(FracasError::format("rank message", "trailing bytes"));
        }
        Ok(())
    }

    fn read_from(&mut self, i: &mut In) -> Result<()> {
        for _ in 0..i.u32()? {
            self.des.push(DeRec::get(i)?);
        }
        for _ in 0..i.u32()? {
            self.contacts.push(get_contact(i)?);
        }
        for _ in 0..i.u32()? {
            self.wall_contacts.push(get_contact(i)?);
        }
        for _ in 0..i.u32()? {
            self.links.push(get_link(i)?);
        }
        for _ in 0..i.u32()? {
            self.bars.beams.push(get_bond::<BeamLaw>(i)?);
        }
        for _ in 0..i.u32()? {
            self.bars.interfaces.push(get_bond::<InterfaceLaw>(i)?);
        }
        Ok(())
    }
}

/// Messages being written to every rank at a decomposition.
struct Outbox {
    des: Vec<(u32, Out)>,
    contacts: Vec<(u32, Out)>,
    wall_contacts: Vec<(u32, Out)>,
    links: Vec<(u32, Out)>,
    beams: Vec<(u32, Out)>,
    interfaces: Vec<(u32, Out)>,
}

impl Outbox {
    fn new(n: usize) -> Self {
        let e = || vec![(0, Out::default()); n];
        Outbox {
            des: e(),
            contacts: e(),
            wall_contacts: e(),
            links: e(),
            beams: e(),
            interfaces: e(),
        }
    }
    /// Queues each bond of `store` for the ranks `dests[first DE]` (local rows, sent as the
    /// global rows `global`).
    fn bonds<L: BondLaw>(
        section: &mut [(u32, Out)],
        store: &Bonds<L>,
        dests: impl Fn(usize) -> Vec<u32>,
        global: &[u32],
    ) {
        for (k, &[a, b]) in store.pairs.iter().enumerate() {
            for d in dests(a as usize) {
                let (ga, gb) = (global[a as usize], global[b as usize]);
                put_bond::<L>(
                    &mut section[d as usize].1,
                    ga,
                    gb,
                    &store.params[k],
                    &store.state[k],
                );
                section[d as usize].0 += 1;
            }
        }
    }

    fn finish(self) -> Vec<Vec<u8>> {
        let mut msgs = Vec::new();
        for (((((d, c), w), l), b), f) in self
            .des
            .into_iter()
            .zip(self.contacts)
            .zip(self.wall_contacts)
            .zip(self.links)
            .zip(self.beams)
            .zip(self.interfaces)
        {
            let mut m = Out::default();
            for (count, body) in [d, c, w, l, b, f] {
                m.u32(count);
                m.0.extend_from_slice(&body.0);
            }
            msgs.push(m.0);
        }
        msgs
    }
}

/// A simulation distributed over the ranks of `C`.
pub struct Distributed<C: Comm> {
    comm: C,
    sim: Simulation,
    /// Global row of each local row (increasing).
    global: Vec<u32>,
    /// Owner rank of each local row.
    owner: Vec<u32>,
    /// Blocked DOFs of each local row as the scene says (ghosts are fully blocked locally).
    blocked: Vec<u8>,
    /// Positions of the owned DEs at the last decomposition (migration criterion).
    ref_pos: Vec<V3>,
    /// Per rank: local rows of owned DEs that are ghosts there, and the ghosts owned there.
    send: Vec<Vec<u32>>,
    recv: Vec<Vec<u32>>,
    partition: Partition,
    materials: Vec<Material>,
    settings: Settings,
    opts: SimOptions,
    dt: f64,
    dt_crit: f64,
    skin: f64,
    r_max: f64,
    /// Longest intact link at the last decomposition (all ranks) [m].
    link_reach: f64,
    /// `stats.compute_seconds` at the last decomposition.
    compute_at_decomposition: f64,
    cracks: Vec<Crack>,
    cracks_seen: usize,
    /// Ruptures of bar bonds whose first DE this rank owned (each logged once over the ranks).
    bar_breaks: BarBonds,
    /// Entries of the local beam and interface rupture logs already harvested.
    breaks_seen: [usize; 2],
    id_row: HashMap<u64, u32>,
    stats: Stats,
    rebalance: Rebalance,
    last_cut: u64,
    /// Energy terms accumulated by this rank's earlier local simulations (and, on rank 0, the
    /// state the run started from): friction, fracture, damping, gravity and imposed works.
    energy_before: Energy,
    /// The invariant of the whole run at its first step (known to every rank once set).
    initial: Option<f64>,
    /// Kinetic and elastic energies of the previous local simulation, reported until the new
    /// one has made a step (they are those of the last force evaluation) [J].
    last_state_energy: [f64; 3],
}

impl<C: Comm> Distributed<C> {
    /// Splits `global` (the same simulation on every rank: built from the scene or read from a
    /// checkpoint) over the ranks: weighted RCB of the DEs (weight 1 + links per DE), then
    /// each rank keeps its DEs and ghosts. `opts.threads` is the thread count within a rank.
    pub fn new(global: &Simulation, comm: C, opts: SimOptions) -> Result<Self> {
        let s = &global.de().spheres;
        let n = s.len();
        let l = global.de().links();
        let bars = bar_bonds_per_de(global);
        let weights: Vec<f64> = (0..n)
            .map(|i| 1.0 + l.initial.get(i).copied().unwrap_or(0) as f64 + bars[i])
            .collect();
        let partition = Partition::rcb(&s.pos, &weights, comm.size());
        let settings = global.settings().clone();
        let skin = global.de().verlet_skin();
        let r_max = s.radius.iter().copied().fold(0.0, f64::max);
        let mut d = Distributed {
            sim: Simulation::new(
                Scene {
                    materials: vec![],
                    spheres: Spheres::default(),
                    walls: vec![],
                    settings: settings.clone(),
                    beams: vec![],
                    interfaces: vec![],
                },
                SimOptions {
                    dt: Some(global.dt()),
                    allow_unstable: true,
                    ..opts.clone()
                },
            )?,
            comm,
            global: vec![],
            owner: vec![],
            blocked: vec![],
            ref_pos: vec![],
            send: vec![],
            recv: vec![],
            partition,
            materials: global.to_scene().materials,
            settings,
            opts,
            dt: global.dt(),
            dt_crit: global.dt_crit(),
            skin,
            r_max,
            link_reach: 0.0,
            compute_at_decomposition: 0.0,
            cracks: vec![],
            cracks_seen: 0,
            bar_breaks: BarBonds::default(),
            breaks_seen: [0; 2],
            id_row: HashMap::new(),
            stats: Stats::default(),
            rebalance: Rebalance::default(),
            last_cut: global.step_count(),
            energy_before: Energy::default(),
            initial: None,
            last_state_energy: [0.0; 3],
        };
        // the run continues the energy accounts of the state it starts from (once: rank 0)
        let e0 = global.energy();
        if e0.started {
            d.initial = Some(e0.initial);
            if d.comm.rank() == 0 {
                d.energy_before = cumulative(&e0);
            }
        }
        d.link_reach = longest_bond(global);
        // every rank knows everything: read its part directly
        let me = d.comm.rank();
        let take: Vec<bool> = (0..n)
            .map(|i| {
                d.partition.owner(s.pos[i]) == me
                    || d.partition.distance(me, s.pos[i]) <= d.reach(s.radius[i])
            })
            .collect();
        let halo = d.reach(d.r_max);
        let mut got = Received::default();
        for i in (0..n).filter(|&i| take[i]) {
            let owner = d.partition.owner(s.pos[i]) as u32;
            got.des
                .push(de_rec(s, l, i, i as u32, owner as usize == me, owner));
        }
        let (sp, wp) = global.de().saved_contacts();
        got.contacts = sp
            .into_iter()
            .filter(|(p, _)| take[p[0] as usize] && take[p[1] as usize])
            .collect();
        got.wall_contacts = wp
            .into_iter()
            .filter(|(p, _)| take[p[1] as usize])
            .collect();
        for k in 0..l.len() {
            let [a, b] = l.pairs[k];
            if take[a as usize] && take[b as usize] {
                got.links.push(([a, b], l.params(k), l.law(k), l.state(k)));
            }
        }
        let both = |p: [u32; 2]| take[p[0] as usize] && take[p[1] as usize];
        got.bars.beams = global
            .de()
            .beams()
            .records()
            .filter(|r| both(r.0))
            .collect();
        got.bars.interfaces = global
            .de()
            .interfaces()
            .records()
            .filter(|r| both(r.0))
            .collect();
        // the cracks so far, each kept by the owner of its first DE
        let row_of: HashMap<u64, usize> = s.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
        let first_mine = |ids: &[u64; 2]| {
            row_of
                .get(&ids[0])
                .is_some_and(|&k| d.partition.owner(s.pos[k]) == me)
        };
        d.bar_breaks.beam_breaks = global
            .de()
            .beams()
            .breaks
            .iter()
            .filter(|b| first_mine(&b.ids))
            .copied()
            .collect();
        d.bar_breaks.interface_breaks = global
            .de()
            .interfaces()
            .breaks
            .iter()
            .filter(|b| first_mine(&b.ids))
            .copied()
            .collect();
        d.cracks = l
            .cracks
            .iter()
            .filter(|c| {
                row_of
                    .get(&c.ids[0])
                    .is_some_and(|&k| d.partition.owner(s.pos[k]) == me)
            })
            .copied()
            .collect();
        d.stats.halo = halo;
        // each rank builds its own part: agree, so that a failure stops every rank
        let r = d.assemble(
            got,
            global.de().walls.clone(),
            global.step_count(),
            global.time(),
        );
        d.agree(r)?;
        Ok(d)
    }

    /// How far from a rank's box a DE of radius `r` is a ghost there: wherever it can become
    /// the partner of one of the rank's DEs before the next decomposition, i.e. the reach of a
    /// Verlet-list pair (r + R_max + skin) or the longest intact link, plus the decomposition
    /// skin (what DEs may move between decompositions, twice over) [m].
    fn reach(&self, r: f64) -> f64 {
        (r + self.r_max + self.skin).max(self.link_reach) + self.decomposition_skin()
    }

    /// A decomposition holds until some owned DE moved by half of this [m]: 4 Verlet skins, so
    /// that the local lists are rebuilt (by each rank, when its DEs need it) about four times
    /// per decomposition.
    fn decomposition_skin(&self) -> f64 {
        4.0 * self.skin
    }

    /// Builds the local simulation from what this rank received.
    fn assemble(
        &mut self,
        mut got: Received,
        walls: Vec<Wall>,
        step: u64,
        time: f64,
    ) -> Result<()> {
        got.des.sort_by_key(|r| r.global);
        if let Some(w) = got.des.windows(2).find(|w| w[0].global == w[1].global) {
            return Err(FracasError::format(
                "decomposition",
                format!("DE row {} received twice", w[0].global),
            ));
        }
        let n = got.des.len();
        let sp = spheres_of(&got.des, |r| if r.owned { r.blocked } else { ALL_DOFS });
        // built aside, committed once the local simulation exists (a failure leaves the
        // previous state whole, for the failure dump)
        let me = self.comm.rank() as u32;
        let global: Vec<u32> = got.des.iter().map(|r| r.global).collect();
        let owner: Vec<u32> = got.des.iter().map(|r| r.owner).collect();
        let row = |g: u32| global.binary_search(&g).ok().map(|x| x as u32);
        let map_pairs = |v: SavedContacts, wall: bool| -> SavedContacts {
            v.into_iter()
                .filter_map(|([a, b], h)| {
                    let a = if wall { Some(a) } else { row(a) };
                    Some(([a?, row(b)?], h))
                })
                .collect()
        };
        let contacts = map_pairs(std::mem::take(&mut got.contacts), false);
        let wall_contacts = map_pairs(std::mem::take(&mut got.wall_contacts), true);
        // links between two ghosts are not evaluated here (their owners do it; their history
        // comes back with the next decomposition)
        let mine = |r: u32| owner[r as usize] == me;
        let recs: Vec<LinkRec> = got
            .links
            .into_iter()
            .filter_map(|(p, a, b, c)| Some(([row(p[0])?, row(p[1])?], a, b, c)))
            .filter(|(p, ..)| mine(p[0]) || mine(p[1]))
            .collect();
        fn local<L: BondLaw>(
            v: Vec<BondRec<L>>,
            row: impl Fn(u32) -> Option<u32>,
            mine: impl Fn(u32) -> bool,
        ) -> Vec<BondRec<L>> {
            v.into_iter()
                .filter_map(|(p, a, b)| Some(([row(p[0])?, row(p[1])?], a, b)))
                .filter(|(p, ..)| mine(p[0]) || mine(p[1]))
                .collect()
        }
        let bars = BarBonds {
            beams: local::<BeamLaw>(std::mem::take(&mut got.bars.beams), row, mine),
            interfaces: local::<InterfaceLaw>(std::mem::take(&mut got.bars.interfaces), row, mine),
            ..Default::default()
        };
        // contacts pulled out of reach within one step (possible only with an unstable dt)
        // are dropped, as the serial list rebuild drops them
        let mut sim = self.simulation_of(
            &got.des,
            sp,
            (contacts, wall_contacts),
            recs,
            bars,
            vec![],
            walls,
            (step, time),
            Energy::default(),
            false,
        )?;
        sim.de_mut()
            .set_counted(Some(owner.iter().map(|&o| o == me).collect()))?;
        self.sim = sim;
        self.blocked = got.des.iter().map(|r| r.blocked).collect();
        self.id_row = got
            .des
            .iter()
            .enumerate()
            .map(|(k, r)| (r.id, k as u32))
            .collect();
        self.global = global;
        self.owner = owner;
        // ghost lists: per rank, in global row order
        let size = self.comm.size();
        self.send = vec![vec![]; size];
        self.recv = vec![vec![]; size];
        self.ref_pos.clear();
        for k in 0..n {
            let p = self.sim.de().spheres.pos[k];
            let reach = self.reach(self.sim.de().spheres.radius[k]);
            if self.owner[k] == me {
                for s in (0..size).filter(|&s| s != me as usize) {
                    if self.partition.distance(s, p) <= reach && self.partition.owner(p) != s {
                        self.send[s].push(k as u32);
                    }
                }
            } else {
                self.recv[self.owner[k] as usize].push(k as u32);
            }
            self.ref_pos.push(p);
        }
        self.cracks_seen = 0;
        self.breaks_seen = [0; 2];
        self.stats.decompositions += 1;
        self.stats.owned = self.owner.iter().filter(|&&o| o == me).count();
        self.stats.ghosts = n - self.stats.owned;
        Ok(())
    }

    /// A simulation of `spheres` (the DEs of `des`, in their order) with the contacts and links
    /// given in its rows, the per-DE link counts of `des`, the crack log, at (step, time) with
    /// `energy`; `strict`: refuse saved contacts out of the neighbour search's reach (else
    /// they are dropped).
    #[allow(clippy::too_many_arguments)]
    fn simulation_of(
        &self,
        des: &[DeRec],
        spheres: Spheres,
        contacts: (SavedContacts, SavedContacts),
        mut links_in: Vec<LinkRec>,
        bars: BarBonds,
        cracks: Vec<Crack>,
        walls: Vec<Wall>,
        (step, time): (u64, f64),
        energy: Energy,
        strict: bool,
    ) -> Result<Simulation> {
        let (mut sp, mut wp) = contacts;
        sp.sort_by_key(|(p, _)| *p);
        wp.sort_by_key(|(p, _)| *p);
        links_in.sort_by_key(|r| r.0);
        let mut links = Links::default();
        for (p, a, b, c) in links_in {
            links.push(p, a, b, c);
        }
        links.index(des.len());
        for (k, r) in des.iter().enumerate() {
            // counts of the whole DE (broken links whose partner is far away are not held here)
            links.initial[k] = r.initial_links;
            links.broken[k] = r.broken_links;
        }
        links.cracks = cracks;
        let mut settings = self.settings.clone();
        settings.verlet_skin = Some(self.skin);
        settings.dt = Some(self.dt);
        let scene = Scene {
            materials: self.materials.clone(),
            spheres,
            walls,
            settings,
            beams: vec![],
            interfaces: vec![],
        };
        let opts = SimOptions {
            dt: Some(self.dt),
            allow_unstable: true,
            create_links: false,
            ..self.opts.clone()
        };
        let mut sim = Simulation::new(scene, opts)?;
        let n = des.len();
        sim.replace_bar_bonds(
            Bonds::from_records(bars.beams, bars.beam_breaks, n),
            Bonds::from_records(bars.interfaces, bars.interface_breaks, n),
        )?;
        sim.restore_checked(step, time, self.dt_crit, energy, (sp, wp), links, strict)?;
        Ok(sim)
    }

    /// One step on every rank; a failure on any rank fails every rank with the same error.
    pub fn step(&mut self) -> Result<()> {
        let t0 = std::time::Instant::now();
        let stepped = self.sim.run(1);
        self.stats.compute_seconds += t0.elapsed().as_secs_f64();
        // the ghost exchange is collective: every rank makes it, even after a failed step
        let r = stepped.and(self.update_ghosts());
        let me = self.comm.rank() as u32;
        let half2 = 0.25 * self.decomposition_skin().powi(2);
        // `!(d² < h²)`: a non-finite displacement counts as moved
        let moved = (0..self.global.len()).any(|k| {
            self.owner[k] == me
                && !(norm2(sub(self.sim.de().spheres.pos[k], self.ref_pos[k])) < half2)
        });
        // one collective for the errors and the decomposition vote
        let (r, any_moved) = self.agree_vote(r, moved);
        r?;
        if self.initial.is_none() && self.sim.tracks_energy() {
            // the first step of the run: the invariant of the whole at its start
            let mine = self.sim.energy().initial;
            self.initial = Some(self.sum_over_ranks(&[mine])[0]);
        }
        // the ghosts' true displacements count for the local list rebuilds
        self.sim.de_mut().refresh_max_displacement();
        self.harvest_cracks();
        self.harvest_bar_breaks();
        if any_moved {
            // its collectives come before anything that can fail
            let r = self.redecompose();
            if self.agree(r)? {
                self.stats.imbalance_after_repartition = self.imbalance();
            }
        }
        Ok(())
    }

    /// Makes every rank return the first (by rank) of the ranks' errors, or Ok (collective:
    /// for what every rank does, e.g. writing its output piece).
    pub fn agree<T>(&self, r: Result<T>) -> Result<T> {
        self.agree_vote(r, false).0
    }

    /// [`Distributed::agree`], and whether some rank votes `vote` (one collective).
    fn agree_vote<T>(&self, r: Result<T>, vote: bool) -> (Result<T>, bool) {
        let mut msg = vec![vote as u8];
        if let Err(e) = &r {
            msg.extend_from_slice(format!("rank {}: {e}", self.comm.rank()).as_bytes());
        }
        let all = self.comm.all_gather(msg);
        let any = all.iter().any(|m| m[0] != 0);
        match all.iter().find(|m| m.len() > 1) {
            Some(first) => (
                Err(FracasError::Rank {
                    message: String::from_utf8_lossy(&first[1..]).into_owned(),
                }),
                any,
            ),
            None => (r, any),
        }
    }

    /// Runs `steps` steps.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    fn update_ghosts(&mut self) -> Result<()> {
        let s = &self.sim.de().spheres;
        let msgs: Vec<Vec<u8>> = self
            .send
            .iter()
            .map(|rows| {
                let mut o = Out(Vec::with_capacity(rows.len() * 72));
                for &k in rows {
                    let k = k as usize;
                    o.v3(s.pos[k]);
                    o.v3(s.vel[k]);
                    o.v3(s.ang_vel[k]);
                }
                o.0
            })
            .collect();
        self.stats.ghost_bytes += msgs.iter().map(|m| m.len() as u64).sum::<u64>();
        let got = self.comm.all_to_all(msgs);
        let s = &mut self.sim.de_mut().spheres;
        for (rows, bytes) in self.recv.iter().zip(&got) {
            let mut i = In::new(bytes);
            for &k in rows {
                let k = k as usize;
                s.pos[k] = i.v3()?;
                s.vel[k] = i.v3()?;
                s.ang_vel[k] = i.v3()?;
            }
            if !i.done() {
                return Err(FracasError::format("ghost update", "size mismatch"));
            }
        }
        Ok(())
    }

    /// Ruptures of bar bonds whose first DE this rank owns (each logged once over the ranks).
    fn harvest_bar_breaks(&mut self) {
        let me = self.comm.rank() as u32;
        let mine = |ids: &[u64; 2]| {
            self.id_row
                .get(&ids[0])
                .is_some_and(|&k| self.owner[k as usize] == me)
        };
        let (b, i) = (
            &self.sim.de().beams().breaks,
            &self.sim.de().interfaces().breaks,
        );
        let out = &mut self.bar_breaks;
        out.beam_breaks
            .extend(b[self.breaks_seen[0]..].iter().filter(|x| mine(&x.ids)));
        out.interface_breaks
            .extend(i[self.breaks_seen[1]..].iter().filter(|x| mine(&x.ids)));
        self.breaks_seen = [b.len(), i.len()];
    }

    /// Cracks of links whose first DE this rank owns (each rupture logged once over the ranks).
    fn harvest_cracks(&mut self) {
        let me = self.comm.rank() as u32;
        let log = &self.sim.de().links().cracks;
        for c in &log[self.cracks_seen..] {
            if self
                .id_row
                .get(&c.ids[0])
                .is_some_and(|&k| self.owner[k as usize] == me)
            {
                self.cracks.push(*c);
            }
        }
        self.cracks_seen = log.len();
    }

    /// Sets when to repartition (default: imbalance above 1.2, at most every 100 steps).
    pub fn set_rebalance(&mut self, r: Rebalance) {
        self.rebalance = r;
    }

    /// Load of each local DE, the cost model of the weighted RCB: 1 + its intact links + its
    /// contacts in force (a link or contact costs about as much as integrating a DE).
    fn loads(&self) -> Vec<f64> {
        let l = self.sim.de().links();
        let mut w: Vec<f64> = (0..self.global.len())
            .map(|k| 1.0 + l.initial.get(k).map_or(0.0, |&i| (i - l.broken[k]) as f64))
            .collect();
        let (sp, wp) = self.sim.de().saved_contacts();
        for ([a, b], _) in &sp {
            w[*a as usize] += 1.0;
            w[*b as usize] += 1.0;
        }
        for ([_, b], _) in &wp {
            w[*b as usize] += 1.0;
        }
        for (w, b) in w.iter_mut().zip(bar_bonds_per_de(&self.sim)) {
            *w += b;
        }
        w
    }

    /// This rank's load: the sum of its owned DEs' loads.
    pub fn load(&self) -> f64 {
        let me = self.comm.rank() as u32;
        self.loads()
            .iter()
            .zip(&self.owner)
            .filter(|(_, &o)| o == me)
            .map(|(w, _)| w)
            .sum()
    }

    /// New RCB cuts from the positions and loads of all DEs (every rank computes the same).
    fn repartition(&mut self, loads: &[f64]) -> Result<()> {
        let me = self.comm.rank() as u32;
        let mut o = Out::default();
        for k in (0..self.global.len()).filter(|&k| self.owner[k] == me) {
            o.u32(self.global[k]);
            o.v3(self.sim.de().spheres.pos[k]);
            o.f64(loads[k]);
        }
        let mut all = Vec::new();
        for b in self.comm.all_gather(o.0) {
            let mut i = In::new(&b);
            while !i.done() {
                all.push((i.u32()?, i.v3()?, i.f64()?));
            }
        }
        all.sort_by_key(|x| x.0);
        let pos: Vec<V3> = all.iter().map(|x| x.1).collect();
        let w: Vec<f64> = all.iter().map(|x| x.2).collect();
        self.partition = Partition::rcb(&pos, &w, self.comm.size());
        self.stats.repartitions += 1;
        self.last_cut = self.sim.step_count();
        Ok(())
    }

    /// Migration and new ghost sets (after new cuts if the load is uneven); returns whether it
    /// repartitioned.
    fn redecompose(&mut self) -> Result<bool> {
        let me = self.comm.rank() as u32;
        let size = self.comm.size();
        // rebalance first if the load is uneven enough (the imbalance is known to every rank)
        let loads = self.loads();
        let mine: f64 = loads
            .iter()
            .zip(&self.owner)
            .filter(|(_, &o)| o == me)
            .map(|(w, _)| w)
            .sum();
        let all = self.comm.all_gather(mine.to_le_bytes().to_vec());
        let per: Vec<f64> = all
            .iter()
            .map(|b| f64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .collect();
        let mean = per.iter().sum::<f64>() / size as f64;
        self.stats.imbalance =
            per.iter().copied().fold(0.0, f64::max) / mean.max(f64::MIN_POSITIVE);
        // measured: compute time since the last decomposition
        let spent = self.stats.compute_seconds - self.compute_at_decomposition;
        self.compute_at_decomposition = self.stats.compute_seconds;
        let times: Vec<f64> = self
            .comm
            .all_gather(spent.to_le_bytes().to_vec())
            .iter()
            .map(|b| f64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .collect();
        let mean_t = times.iter().sum::<f64>() / size as f64;
        self.stats.time_imbalance =
            times.iter().copied().fold(0.0, f64::max) / mean_t.max(f64::MIN_POSITIVE);
        let measured = match self.rebalance.measure {
            Imbalance::Load => self.stats.imbalance,
            Imbalance::Time => self.stats.time_imbalance,
        };
        let cut = measured > self.rebalance.threshold
            && self.sim.step_count() >= self.last_cut + self.rebalance.min_interval;
        if cut {
            self.repartition(&loads)?;
        }
        let s = &self.sim.de().spheres;
        let l = self.sim.de().links();
        self.link_reach = self.comm.max_f64(longest_bond(&self.sim));
        self.stats.halo = self.reach(self.r_max);
        let mut ob = Outbox::new(size);
        let mut dests: Vec<Vec<u32>> = vec![vec![]; s.len()];
        for k in (0..s.len()).filter(|&k| self.owner[k] == me) {
            let p = s.pos[k];
            let o = self.partition.owner(p);
            let reach = self.reach(s.radius[k]);
            for d in 0..size {
                if d == o || self.partition.distance(d, p) <= reach {
                    let mut r = de_rec(s, l, k, self.global[k], d == o, o as u32);
                    r.blocked = self.blocked[k];
                    r.put(&mut ob.des[d].1);
                    ob.des[d].0 += 1;
                    dests[k].push(d as u32);
                }
            }
        }
        let (sp, wp) = self.sim.de().saved_contacts();
        for ([a, b], h) in &sp {
            for &d in &dests[*a as usize] {
                put_contact(
                    &mut ob.contacts[d as usize].1,
                    self.global[*a as usize],
                    self.global[*b as usize],
                    h,
                );
                ob.contacts[d as usize].0 += 1;
            }
        }
        for ([w, b], h) in &wp {
            for &d in &dests[*b as usize] {
                put_contact(
                    &mut ob.wall_contacts[d as usize].1,
                    *w,
                    self.global[*b as usize],
                    h,
                );
                ob.wall_contacts[d as usize].0 += 1;
            }
        }
        for k in 0..l.len() {
            let [a, b] = l.pairs[k];
            for &d in &dests[a as usize] {
                let (ga, gb) = (self.global[a as usize], self.global[b as usize]);
                put_link(
                    &mut ob.links[d as usize].1,
                    ga,
                    gb,
                    &l.params(k),
                    &l.law(k),
                    &l.state(k),
                );
                ob.links[d as usize].0 += 1;
            }
        }
        let to = |a: usize| dests[a].clone();
        Outbox::bonds(&mut ob.beams, self.sim.de().beams(), to, &self.global);
        Outbox::bonds(
            &mut ob.interfaces,
            self.sim.de().interfaces(),
            to,
            &self.global,
        );
        let msgs = ob.finish();
        self.stats.decomposition_bytes += msgs.iter().map(|m| m.len() as u64).sum::<u64>();
        let got_bytes = self.comm.all_to_all(msgs);
        let mut got = Received::default();
        for b in &got_bytes {
            got.read(b)?;
        }
        let before: std::collections::HashSet<u32> = (0..self.global.len())
            .filter(|&k| self.owner[k] == me)
            .map(|k| self.global[k])
            .collect();
        self.stats.migrated_in += got
            .des
            .iter()
            .filter(|r| r.owned && !before.contains(&r.global))
            .count() as u64;
        let (walls, step, time) = (
            self.sim.de().walls.clone(),
            self.sim.step_count(),
            self.sim.time(),
        );
        let old = self.sim.energy();
        let before = add_energy(&self.energy_before, &cumulative(&old));
        self.assemble(got, walls, step, time)?;
        self.energy_before = before;
        self.last_state_energy = [old.kinetic_trans, old.kinetic_rot, old.elastic];
        Ok(cut)
    }

    /// Sums of `x` over the ranks, in rank order (collective).
    fn sum_over_ranks(&self, x: &[f64]) -> Vec<f64> {
        let mut o = Out::default();
        for &v in x {
            o.f64(v);
        }
        let mut sum = vec![0.0; x.len()];
        for b in self.comm.all_gather(o.0) {
            let mut i = In::new(&b);
            for s in sum.iter_mut() {
                *s += i.f64().unwrap_or(f64::NAN);
            }
        }
        sum
    }

    /// The energy accounts of the whole run (collective): each rank counts its own DEs and the
    /// pairs whose first DE it owns, so the terms add up over the ranks (in rank order; they
    /// differ from the serial run's by round-off). All zero when energies are not tracked.
    pub fn energy(&self) -> Energy {
        let mut local = self.sim.energy();
        if !local.started {
            // decomposed since the last step: the state energies are the previous simulation's
            [local.kinetic_trans, local.kinetic_rot, local.elastic] = self.last_state_energy;
        }
        let e = add_energy(&self.energy_before, &local);
        let v: [f64; 14] = self
            .sum_over_ranks(&e.to_row())
            .try_into()
            .expect("14 terms");
        Energy {
            initial: self.initial.unwrap_or(0.0),
            started: self.initial.is_some(),
            ..Energy::from_row(&v)
        }
    }

    /// Load imbalance max/mean over the ranks (collective).
    pub fn imbalance(&self) -> f64 {
        let all = self.comm.all_gather(self.load().to_le_bytes().to_vec());
        let per: Vec<f64> = all
            .iter()
            .map(|b| f64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .collect();
        let mean = per.iter().sum::<f64>() / per.len() as f64;
        per.iter().copied().fold(0.0, f64::max) / mean.max(f64::MIN_POSITIVE)
    }

    /// The local simulation (owned DEs and ghosts, in global row order).
    pub fn local(&self) -> &Simulation {
        &self.sim
    }

    /// Rows of the local simulation that this rank owns.
    pub fn owned_rows(&self) -> Vec<usize> {
        let me = self.comm.rank() as u32;
        (0..self.owner.len())
            .filter(|&k| self.owner[k] == me)
            .collect()
    }

    /// Counters of this rank.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// This rank's communicator.
    pub fn comm(&self) -> &C {
        &self.comm
    }

    /// The whole simulation on rank 0 (None elsewhere), as the serial run would hold it:
    /// DEs in global row order, the contacts and links with their histories, the cracks of
    /// every rank (sorted by step, then ids) and the per-DE link counts (links broken long
    /// ago between DEs now far apart are not held by any rank; the counts keep them). For
    /// output and checkpoints, which therefore restart with any number of ranks.
    pub fn gather_simulation(&self) -> Result<Option<Simulation>> {
        let energy = self.energy();
        let me = self.comm.rank() as u32;
        let s = &self.sim.de().spheres;
        let l = self.sim.de().links();
        let mut ob = Outbox::new(1);
        let owned = |k: u32| self.owner[k as usize] == me;
        for k in (0..s.len()).filter(|&k| owned(k as u32)) {
            let mut r = de_rec(s, l, k, self.global[k], true, 0);
            r.blocked = self.blocked[k];
            r.put(&mut ob.des[0].1);
            ob.des[0].0 += 1;
        }
        let (sp, wp) = self.sim.de().saved_contacts();
        for ([a, b], h) in sp.iter().filter(|(p, _)| owned(p[0])) {
            put_contact(
                &mut ob.contacts[0].1,
                self.global[*a as usize],
                self.global[*b as usize],
                h,
            );
            ob.contacts[0].0 += 1;
        }
        for ([w, b], h) in wp.iter().filter(|(p, _)| owned(p[1])) {
            put_contact(&mut ob.wall_contacts[0].1, *w, self.global[*b as usize], h);
            ob.wall_contacts[0].0 += 1;
        }
        for k in (0..l.len()).filter(|&k| owned(l.pairs[k][0])) {
            let [a, b] = l.pairs[k];
            put_link(
                &mut ob.links[0].1,
                self.global[a as usize],
                self.global[b as usize],
                &l.params(k),
                &l.law(k),
                &l.state(k),
            );
            ob.links[0].0 += 1;
        }
        let first = |a: usize| if owned(a as u32) { vec![0] } else { vec![] };
        Outbox::bonds(&mut ob.beams, self.sim.de().beams(), first, &self.global);
        Outbox::bonds(
            &mut ob.interfaces,
            self.sim.de().interfaces(),
            first,
            &self.global,
        );
        let mut msg = ob.finish().pop().expect("one message");
        let mut c = Out::default();
        c.u32(self.cracks.len() as u32);
        for k in &self.cracks {
            c.u64(k.step);
            c.f64(k.time);
            c.u64(k.ids[0]);
            c.u64(k.ids[1]);
            c.u8((k.mode == Rupture::Shear) as u8);
            c.v3(k.position);
        }
        put_breaks::<BeamLaw>(&mut c, &self.bar_breaks.beam_breaks);
        put_breaks::<InterfaceLaw>(&mut c, &self.bar_breaks.interface_breaks);
        msg.extend_from_slice(&c.0);
        let mut msgs = vec![vec![]; self.comm.size()];
        msgs[0] = msg;
        let got = self.comm.all_to_all(msgs);
        if me != 0 {
            return Ok(None);
        }
        let mut all = Received::default();
        let mut cracks = Vec::new();
        for b in &got {
            let mut i = In::new(b);
            all.read_from(&mut i)?;
            for _ in 0..i.u32()? {
                let (step, time, a, b) = (i.u64()?, i.f64()?, i.u64()?, i.u64()?);
                let mode = if i.u8()? != 0 {
                    Rupture::Shear
                } else {
                    Rupture::Tension
                };
                cracks.push(Crack {
                    step,
                    time,
                    ids: [a, b],
                    mode,
                    position: i.v3()?,
                });
            }
            get_breaks::<BeamLaw>(&mut i, &mut all.bars.beam_breaks)?;
            get_breaks::<InterfaceLaw>(&mut i, &mut all.bars.interface_breaks)?;
        }
        cracks.sort_by_key(|c| (c.step, c.ids));
        all.bars.beam_breaks.sort_by_key(|c| (c.step, c.ids));
        all.bars.interface_breaks.sort_by_key(|c| (c.step, c.ids));
        all.des.sort_by_key(|r| r.global);
        if all
            .des
            .iter()
            .enumerate()
            .any(|(k, r)| r.global != k as u32)
        {
            return Err(FracasError::format(
                "gather",
                "the ranks do not hold every DE exactly once",
            ));
        }
        let sp = spheres_of(&all.des, |r| r.blocked);
        let (walls, at) = (
            self.sim.de().walls.clone(),
            (self.sim.step_count(), self.sim.time()),
        );
        let sim = self.simulation_of(
            &all.des,
            sp,
            (all.contacts, all.wall_contacts),
            all.links,
            all.bars,
            cracks,
            walls,
            at,
            energy,
            true,
        )?;
        Ok(Some(sim))
    }
}

/// The accumulated terms of `e` (its forward halves of the last step included).
fn cumulative(e: &Energy) -> Energy {
    Energy {
        friction: e.friction,
        fracture: e.fracture,
        plastic: e.plastic,
        damping: e.damping + e.carried[1],
        gravity_work: e.gravity_work + e.carried[0],
        imposed_work: e.imposed_work + e.carried[2],
        ..Energy::default()
    }
}

/// Term-by-term sum of the accumulated terms of `a` and all the terms of `b` (b's state flags).
fn add_energy(a: &Energy, b: &Energy) -> Energy {
    Energy {
        kinetic_trans: a.kinetic_trans + b.kinetic_trans,
        kinetic_rot: a.kinetic_rot + b.kinetic_rot,
        elastic: a.elastic + b.elastic,
        friction: a.friction + b.friction,
        fracture: a.fracture + b.fracture,
        plastic: a.plastic + b.plastic,
        damping: a.damping + b.damping,
        gravity_work: a.gravity_work + b.gravity_work,
        imposed_work: a.imposed_work + b.imposed_work,
        ..*b
    }
}

/// Spheres of DE records (in their order), with the blocked DOFs `blocked` gives.
fn spheres_of(des: &[DeRec], blocked: impl Fn(&DeRec) -> u8) -> Spheres {
    let mut sp = Spheres::default();
    for r in des {
        sp.id.push(r.id);
        sp.pos.push(r.pos);
        sp.vel.push(r.vel);
        sp.ang_vel.push(r.ang_vel);
        sp.radius.push(r.radius);
        sp.mass.push(r.mass);
        sp.inertia.push(r.inertia);
        sp.material.push(r.material);
        sp.blocked.push(blocked(r));
    }
    sp
}

fn de_rec(s: &Spheres, l: &Links, k: usize, global: u32, owned: bool, owner: u32) -> DeRec {
    DeRec {
        global,
        owned,
        owner,
        id: s.id[k],
        pos: s.pos[k],
        vel: s.vel[k],
        ang_vel: s.ang_vel[k],
        inertia: s.inertia[k],
        radius: s.radius[k],
        mass: s.mass[k],
        material: s.material[k],
        blocked: s.blocked[k],
        initial_links: l.initial.get(k).copied().unwrap_or(0),
        broken_links: l.broken.get(k).copied().unwrap_or(0),
    }
}

/// Longest intact bond (cohesive, beam or interface link; centre distance) [m].
fn longest_bond(sim: &Simulation) -> f64 {
    let (s, l) = (&sim.de().spheres, sim.de().links());
    (0..l.len())
        .filter(|&k| !l.is_broken(k))
        .map(|k| {
            let [a, b] = l.pairs[k];
            norm2(sub(s.pos[b as usize], s.pos[a as usize])).sqrt()
        })
        .fold(0.0, f64::max)
        .max(sim.de().longest_bond())
}

/// Intact beam and interface links of each DE (loads of the weighted RCB).
fn bar_bonds_per_de(sim: &Simulation) -> Vec<f64> {
    let mut w = vec![0.0; sim.de().spheres.len()];
    let mut add = |pairs: &[[u32; 2]], intact: &dyn Fn(usize) -> bool| {
        for (k, &[a, b]) in pairs.iter().enumerate() {
            if intact(k) {
                w[a as usize] += 1.0;
                w[b as usize] += 1.0;
            }
        }
    };
    let (bm, it) = (sim.de().beams(), sim.de().interfaces());
    add(&bm.pairs, &|k| !bm.state[k].broken);
    add(&it.pairs, &|k| !it.state[k].law.broken);
    w
}
