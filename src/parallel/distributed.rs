//! A simulation split over ranks, with results identical to the serial run bit for bit.
//!
//! Each rank holds a local [`Simulation`] over its own DEs and the ghosts (remote DEs within
//! `halo` of its box, [`Partition::distance`]), in **global row order**, so that local pair
//! lists and per-DE sums run in the serial order. Every pair (contact, cohesive link, or a bar's
//! beam or steel–concrete link) with one DE on
//! the rank is evaluated there from bit-identical copies, so a pair across a border is
//! evaluated by both ranks with the same history and the same breakage decision (the approach
//! of YADE's mpy). Ghosts are fully blocked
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
//! forces ([`crate::de::DeSystem::set_rank_rows`]), and keeps what its earlier local simulations
//! accumulated; [`Distributed::energy`] sums the ranks (the serial values to round-off). Wall
//! forces are the rank's part of the sum.
//!
//! What travels: each DE as a [`DeRow`] with its global row and owner, and the
//! [`PairRecords`] of the pairs whose first DE the sender owns (the DE subsystem's one
//! serialisable form, postcard-encoded, shared with checkpoints): this module names no store.
//!
//! Limit of this version: a pair across a border is evaluated on both sides (see
//! BENCHMARKS.md for what that costs).

use super::rcb::Partition;
use super::Comm;
use crate::core::error::{FracasError, Result};
use crate::core::vec3::{norm2, sub, V3};
use crate::de::records::{spheres_of, DeRow, PairRecords};
use crate::laws::Material;
use crate::model::CheckSchedule;
use crate::scene::{InterfaceSpec, Scene, Settings};
use crate::simulation::{RunState, SimOptions, Simulation};
use crate::state::energy::Energy;
use crate::state::kinematics::DOF_ALL;
use crate::state::spheres::Wall;
use crate::system::Health;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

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

/// One DE as sent between ranks: its global row, whether the receiver owns it (else it is a
/// ghost there), its owner after the decomposition, its state.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Sent {
    global: u32,
    owned: bool,
    owner: u32,
    row: DeRow,
}

/// What one rank sends another at a decomposition (or to rank 0 when gathering): DEs, pair
/// records in global rows, and (gathering) the ruptures it logged.
#[derive(Debug, Default, Serialize, Deserialize)]
struct Message {
    des: Vec<Sent>,
    pairs: PairRecords,
}

fn encode<T: Serialize>(x: &T) -> Vec<u8> {
    postcard::to_allocvec(x).expect("rank messages serialise")
}

fn decode<'a, T: Deserialize<'a>>(bytes: &'a [u8], what: &str) -> Result<T> {
    postcard::from_bytes(bytes).map_err(|e| FracasError::format(what, e.to_string()))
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
    interfaces: Vec<InterfaceSpec>,
    settings: Settings,
    opts: SimOptions,
    dt: f64,
    dt_crit: f64,
    /// The largest dt/dt_crit of the run's steps so far ([`crate::model::Clock::worst_ratio`],
    /// carried into each new local simulation) [-].
    worst_ratio: f64,
    /// The run's check schedule (carried into each new local simulation).
    checks: CheckSchedule,
    skin: f64,
    r_max: f64,
    /// Longest intact bond at the last decomposition (all ranks) [m].
    link_reach: f64,
    /// The guards' scales of the whole run (see [`Simulation::guard_scales`]).
    guard_scales: (f64, f64),
    /// `stats.compute_seconds` at the last decomposition.
    compute_at_decomposition: f64,
    /// Ruptures of the pairs whose first DE this rank owned when they broke (each logged once
    /// over the ranks).
    log: PairRecords,
    /// Pairs whose first DE this rank owned at a decomposition while no rank held both DEs
    /// (broken links whose DEs separated), in global rows: inert, carried to the gathered
    /// state so that it holds every pair at any rank count.
    dangling: PairRecords,
    id_row: HashMap<u64, u32>,
    stats: Stats,
    rebalance: Rebalance,
    last_cut: u64,
    /// Energy terms accumulated by this rank's earlier local simulations (and, on rank 0, the
    /// state the run started from): friction, fracture, damping, gravity and imposed works.
    energy_before: Energy,
    /// The invariant and the pair account of the whole run at its first step (known to every
    /// rank once set; [`Energy::initial`], [`Energy::pair_initial`]).
    initial: Option<[f64; 2]>,
    /// Kinetic and elastic energies of the previous local simulation, reported until the new
    /// one has made a step (they are those of the last force evaluation) [J].
    last_state_energy: [f64; 3],
}

impl<C: Comm> Distributed<C> {
    /// Splits `global` (the same simulation on every rank: built from the scene or read from a
    /// checkpoint) over the ranks: weighted RCB of the DEs (weights: their loads, see
    /// [`crate::de::DeSystem::loads`]), then each rank keeps its DEs and ghosts.
    /// `opts.threads` is the thread count within a rank.
    pub fn new(global: &Simulation, comm: C, opts: SimOptions) -> Result<Self> {
        if !global.fe().desc.is_empty() {
            return Err(crate::core::error::FracasError::scene(
                "fe",
                None,
                format!("{} finite elements", global.fe().facts().elements),
                "a DE-only scene for a distributed run (finite elements under MPI come with the FE decomposition; run them with one rank)",
            ));
        }
        let de = global.de();
        let s = &de.spheres;
        let n = s.len();
        let partition = Partition::rcb(&s.pos, &de.loads(), comm.size());
        let scene = global.to_scene();
        let mut d = Distributed {
            sim: Simulation::new(
                Scene {
                    settings: scene.settings.clone(),
                    ..Scene::default()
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
            materials: scene.materials,
            interfaces: scene.interfaces,
            settings: scene.settings,
            opts,
            dt: global.dt(),
            dt_crit: global.dt_crit(),
            worst_ratio: global.run_state().worst_ratio,
            checks: global.run_state().checks,
            skin: de.verlet_skin(),
            r_max: s.radius.iter().copied().fold(0.0, f64::max),
            link_reach: de.longest_bond(),
            guard_scales: global.guard_scales(),
            compute_at_decomposition: 0.0,
            log: PairRecords::default(),
            dangling: PairRecords::default(),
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
            d.initial = Some([e0.initial, e0.pair_initial]);
            if d.comm.rank() == 0 {
                d.energy_before = cumulative(&e0);
            }
        }
        // every rank knows everything: read its part directly
        let me = d.comm.rank();
        let owner: Vec<usize> = s.pos.iter().map(|&p| d.partition.owner(p)).collect();
        let take: Vec<bool> = (0..n)
            .map(|i| owner[i] == me || d.partition.distance(me, s.pos[i]) <= d.reach(s.radius[i]))
            .collect();
        let mut got = Message::default();
        for i in (0..n).filter(|&i| take[i]) {
            got.des.push(Sent {
                global: i as u32,
                owned: owner[i] == me,
                owner: owner[i] as u32,
                row: de.row(i),
            });
        }
        got.pairs = de.records();
        // the ruptures so far, each kept by the owner of its first DE
        let row_of: HashMap<u64, usize> = s.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
        d.log = got.pairs.take_breaks();
        d.log
            .retain_breaks(|ids| row_of.get(&ids[0]).is_some_and(|&k| owner[k] == me));
        d.stats.halo = d.reach(d.r_max);
        // each rank builds its own part: agree, so that a failure stops every rank
        let walls = de.walls.clone();
        let r = d.assemble(got, walls, global.step_count(), global.time());
        d.agree(r)?;
        Ok(d)
    }

    /// How far from a rank's box a DE of radius `r` is a ghost there: wherever it can become
    /// the partner of one of the rank's DEs before the next decomposition, i.e. the reach of a
    /// Verlet-list pair (r + R_max + skin) or the longest intact bond, plus the decomposition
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

    /// Builds the local simulation from what this rank received (DEs and pairs in global
    /// rows).
    fn assemble(&mut self, mut got: Message, walls: Vec<Wall>, step: u64, time: f64) -> Result<()> {
        got.des.sort_by_key(|r| r.global);
        if let Some(w) = got.des.windows(2).find(|w| w[0].global == w[1].global) {
            return Err(FracasError::format(
                "decomposition",
                format!("DE row {} received twice", w[0].global),
            ));
        }
        let n = got.des.len();
        // built aside, committed once the local simulation exists (a failure leaves the
        // previous state whole, for the failure dump)
        let me = self.comm.rank() as u32;
        let global: Vec<u32> = got.des.iter().map(|r| r.global).collect();
        let owner: Vec<u32> = got.des.iter().map(|r| r.owner).collect();
        let rows: Vec<DeRow> = got
            .des
            .iter()
            .map(|r| DeRow {
                blocked: if r.owned { r.row.blocked } else { DOF_ALL },
                ..r.row
            })
            .collect();
        let mut pairs = got.pairs;
        let local = |g: u32| global.binary_search(&g).ok();
        let dangling = pairs.take_dangling(
            |g| local(g).is_some_and(|x| owner[x] == me),
            |g| local(g).is_some(),
        );
        pairs.map_rows(|g| local(g).map(|x| x as u32));
        // bonds between two ghosts are not evaluated here (their owners do it; their history
        // comes back with the next decomposition)
        let mine = |r: u32| owner[r as usize] == me;
        pairs.retain_bonds(|[a, b]| mine(a) || mine(b));
        // contacts pulled out of reach within one step (possible only with an unstable dt)
        // are dropped, as the serial list rebuild drops them
        let mut sim =
            self.simulation_of(&rows, pairs, walls, (step, time), Energy::default(), false)?;
        let scene_blocked = got.des.iter().map(|r| r.row.blocked).collect();
        sim.de_mut().set_rank_rows(Some((
            owner.iter().map(|&o| o == me).collect(),
            scene_blocked,
        )))?;
        self.sim = sim;
        self.dangling.append(dangling);
        self.blocked = got.des.iter().map(|r| r.row.blocked).collect();
        self.id_row = got
            .des
            .iter()
            .enumerate()
            .map(|(k, r)| (r.row.id, k as u32))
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
        self.stats.decompositions += 1;
        self.stats.owned = self.owner.iter().filter(|&&o| o == me).count();
        self.stats.ghosts = n - self.stats.owned;
        log::debug!(
            "rank {me}: decomposition {} at step {step}: {} owned DEs, {} ghosts, halo {:e} m",
            self.stats.decompositions,
            self.stats.owned,
            self.stats.ghosts,
            self.stats.halo
        );
        Ok(())
    }

    /// A simulation of the DEs `rows` (in their order) with the `pairs` given in its rows, at
    /// (step, time) with `energy`; `strict`: refuse saved contacts out of the neighbour
    /// search's reach (else they are dropped).
    fn simulation_of(
        &self,
        rows: &[DeRow],
        mut pairs: PairRecords,
        walls: Vec<Wall>,
        (step, time): (u64, f64),
        energy: Energy,
        strict: bool,
    ) -> Result<Simulation> {
        pairs.sort();
        let (spheres, counts) = spheres_of(rows);
        let mut settings = self.settings.clone();
        settings.verlet_skin = Some(self.skin);
        settings.dt = Some(self.dt);
        let scene = Scene {
            materials: self.materials.clone(),
            spheres,
            walls,
            settings,
            beams: vec![],
            interfaces: self.interfaces.clone(),
            fe: Default::default(),
        };
        let run = RunState {
            step,
            time,
            dt: self.dt,
            dt_crit: self.dt_crit,
            energy,
            track_energy: self.opts.track_energy,
            checks: self.checks,
            worst_ratio: self.worst_ratio,
        };
        let mut sim = Simulation::resume(scene, &counts, pairs, run, self.opts.threads, strict)?;
        sim.set_checks_by_caller();
        sim.set_guard_scales(self.guard_scales);
        sim.set_allow_unstable(self.opts.allow_unstable);
        Ok(sim)
    }

    /// The largest dt/dt_crit of the run's steps ([`Simulation::worst_dt_ratio`]); the same on
    /// every rank [-].
    pub fn worst_dt_ratio(&self) -> f64 {
        self.worst_ratio.max(self.dt / self.dt_crit)
    }

    /// The worst health over the ranks (collective; the same on every rank).
    fn health(&mut self) -> Health {
        let mine = self.sim.health();
        self.comm
            .all_gather(encode(&mine))
            .iter()
            .map(|b| decode(b, "health").unwrap_or_default())
            .fold(Health::default(), Health::worse)
    }

    /// One step on every rank; a failure on any rank fails every rank with the same error.
    pub fn step(&mut self) -> Result<()> {
        let t0 = std::time::Instant::now();
        let r = self.sim.forces();
        self.stats.compute_seconds += t0.elapsed().as_secs_f64();
        let t0 = std::time::Instant::now();
        let formed = if r.is_ok() {
            self.sim.formed_dt_crit()
        } else {
            None
        };
        // one collective for the errors and the tripwire's figure of the whole run (the
        // smallest of the ranks': each holds its own DEs' rows), then the stability check on
        // the whole run: every rank takes the same decision
        let (r, formed) = self.agree_min(r, formed);
        r?;
        let tripped = self.sim.tripwire(formed);
        let checked = tripped || self.sim.check_due();
        if checked {
            let (h, e) = (self.health(), self.energy());
            let r = self.sim.check(&h, &e, tripped);
            self.agree(r)?;
        }
        self.sim.count_check(checked, t0.elapsed().as_secs_f64());
        let run = self.sim.run_state();
        (self.dt, self.dt_crit, self.checks, self.worst_ratio) =
            (run.dt, run.dt_crit, run.checks, run.worst_ratio);
        let t0 = std::time::Instant::now();
        let stepped = self.sim.advance();
        self.stats.compute_seconds += t0.elapsed().as_secs_f64();
        // the ghost exchange is collective: every rank makes it, even after a failed step
        let r = stepped.and(self.update_ghosts());
        let me = self.comm.rank() as u32;
        let half2 = 0.25 * self.decomposition_skin().powi(2);
        // `!(d² < h²)`: a non-finite displacement counts as moved
        let pos = &self.sim.de().spheres.pos;
        let moved = (0..self.global.len())
            .any(|k| self.owner[k] == me && !(norm2(sub(pos[k], self.ref_pos[k])) < half2));
        // one collective for the errors and the decomposition vote
        let (r, any_moved) = self.agree_vote(r, moved);
        r?;
        if self.initial.is_none() && self.sim.tracks_energy() {
            // the first step of the run: the invariant of the whole at its start
            let e = self.sim.energy();
            let sum = self.sum_over_ranks(&[e.initial, e.pair_initial]);
            self.initial = Some([sum[0], sum[1]]);
        }
        // the ghosts' true displacements count for the local list rebuilds
        self.sim.de_mut().refresh_max_displacement();
        self.harvest_breaks();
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
        let (r, any, _) = self.agree_with(r, vote, f64::INFINITY);
        (r, any)
    }

    /// [`Distributed::agree`], and the smallest of the ranks' `x` (one collective).
    fn agree_min<T>(&self, r: Result<T>, x: Option<f64>) -> (Result<T>, Option<f64>) {
        let (r, _, min) = self.agree_with(r, false, x.unwrap_or(f64::INFINITY));
        (r, (min < f64::INFINITY).then_some(min))
    }

    /// [`Distributed::agree`], whether some rank votes `vote`, and the smallest of the ranks'
    /// `x` (one collective).
    fn agree_with<T>(&self, r: Result<T>, vote: bool, x: f64) -> (Result<T>, bool, f64) {
        const HEAD: usize = 9;
        let mut msg = vec![vote as u8];
        msg.extend_from_slice(&x.to_le_bytes());
        if let Err(e) = &r {
            msg.extend_from_slice(format!("rank {}: {e}", self.comm.rank()).as_bytes());
        }
        let all = self.comm.all_gather(msg);
        let any = all.iter().any(|m| m[0] != 0);
        let min = all
            .iter()
            .map(|m| f64::from_le_bytes(m[1..HEAD].try_into().expect("8 bytes")))
            .fold(f64::INFINITY, f64::min);
        match all.iter().find(|m| m.len() > HEAD) {
            Some(first) => (
                Err(FracasError::Rank {
                    message: String::from_utf8_lossy(&first[HEAD..]).into_owned(),
                }),
                any,
                min,
            ),
            None => (r, any, min),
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
                let states: Vec<[V3; 3]> = rows
                    .iter()
                    .map(|&k| {
                        let k = k as usize;
                        [s.pos[k], s.vel[k], s.ang_vel[k]]
                    })
                    .collect();
                encode(&states)
            })
            .collect();
        self.stats.ghost_bytes += msgs.iter().map(|m| m.len() as u64).sum::<u64>();
        let got = self.comm.all_to_all(msgs);
        let s = &mut self.sim.de_mut().spheres;
        for (rows, bytes) in self.recv.iter().zip(&got) {
            let states: Vec<[V3; 3]> = decode(bytes, "ghost update")?;
            if states.len() != rows.len() {
                return Err(FracasError::format("ghost update", "size mismatch"));
            }
            for (&k, [p, v, w]) in rows.iter().zip(states) {
                let k = k as usize;
                s.pos[k] = p;
                s.vel[k] = v;
                s.ang_vel[k] = w;
            }
        }
        Ok(())
    }

    /// Ruptures of pairs whose first DE this rank owns (each logged once over the ranks).
    fn harvest_breaks(&mut self) {
        let me = self.comm.rank() as u32;
        let mut new = self.sim.de_mut().take_breaks();
        let (id_row, owner) = (&self.id_row, &self.owner);
        new.retain_breaks(|ids| {
            id_row
                .get(&ids[0])
                .is_some_and(|&k| owner[k as usize] == me)
        });
        self.log.append(new);
    }

    /// Sets when to repartition (default: imbalance above 1.2, at most every 100 steps).
    pub fn set_rebalance(&mut self, r: Rebalance) {
        self.rebalance = r;
    }

    /// This rank's load: the sum of its owned DEs' loads ([`crate::de::DeSystem::loads`]).
    pub fn load(&self) -> f64 {
        let me = self.comm.rank() as u32;
        self.sim
            .de()
            .loads()
            .iter()
            .zip(&self.owner)
            .filter(|(_, &o)| o == me)
            .map(|(w, _)| w)
            .sum()
    }

    /// New RCB cuts from the positions and loads of all DEs (every rank computes the same).
    fn repartition(&mut self, loads: &[f64]) -> Result<()> {
        let me = self.comm.rank() as u32;
        let mine: Vec<(u32, V3, f64)> = (0..self.global.len())
            .filter(|&k| self.owner[k] == me)
            .map(|k| (self.global[k], self.sim.de().spheres.pos[k], loads[k]))
            .collect();
        let mut all = Vec::new();
        for b in self.comm.all_gather(encode(&mine)) {
            all.extend(decode::<Vec<(u32, V3, f64)>>(&b, "repartition")?);
        }
        all.sort_by_key(|x| x.0);
        let pos: Vec<V3> = all.iter().map(|x| x.1).collect();
        let w: Vec<f64> = all.iter().map(|x| x.2).collect();
        self.partition = Partition::rcb(&pos, &w, self.comm.size());
        self.stats.repartitions += 1;
        self.last_cut = self.sim.step_count();
        log::info!(
            "rank {me}: new sub-domains at step {} (load max/mean {:.3}, compute time {:.3})",
            self.last_cut,
            self.stats.imbalance,
            self.stats.time_imbalance
        );
        Ok(())
    }

    /// Migration and new ghost sets (after new cuts if the load is uneven); returns whether it
    /// repartitioned.
    fn redecompose(&mut self) -> Result<bool> {
        let me = self.comm.rank() as u32;
        let size = self.comm.size();
        // rebalance first if the load is uneven enough (the imbalance is known to every rank)
        let loads = self.sim.de().loads();
        let mine: f64 = loads
            .iter()
            .zip(&self.owner)
            .filter(|(_, &o)| o == me)
            .map(|(w, _)| w)
            .sum();
        let per = self.gather_f64(mine);
        let mean = per.iter().sum::<f64>() / size as f64;
        self.stats.imbalance =
            per.iter().copied().fold(0.0, f64::max) / mean.max(f64::MIN_POSITIVE);
        // measured: compute time since the last decomposition
        let spent = self.stats.compute_seconds - self.compute_at_decomposition;
        self.compute_at_decomposition = self.stats.compute_seconds;
        let times = self.gather_f64(spent);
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
        let de = self.sim.de();
        let s = &de.spheres;
        self.link_reach = self.comm.max_f64(de.longest_bond());
        self.stats.halo = self.reach(self.r_max);
        let mut msgs: Vec<Message> = (0..size).map(|_| Message::default()).collect();
        let mut dests: Vec<Vec<u32>> = vec![vec![]; s.len()];
        for k in (0..s.len()).filter(|&k| self.owner[k] == me) {
            let p = s.pos[k];
            let o = self.partition.owner(p);
            let reach = self.reach(s.radius[k]);
            for (d, msg) in msgs.iter_mut().enumerate() {
                if d == o || self.partition.distance(d, p) <= reach {
                    msg.des.push(Sent {
                        global: self.global[k],
                        owned: d == o,
                        owner: o as u32,
                        row: DeRow {
                            blocked: self.blocked[k],
                            ..de.row(k)
                        },
                    });
                    dests[k].push(d as u32);
                }
            }
        }
        let global = &self.global;
        for (msg, mut pairs) in msgs.iter_mut().zip(de.records().route(&dests, size)) {
            pairs.map_rows(|r| Some(global[r as usize]));
            msg.pairs = pairs;
        }
        let bytes: Vec<Vec<u8>> = msgs.iter().map(encode).collect();
        self.stats.decomposition_bytes += bytes.iter().map(|m| m.len() as u64).sum::<u64>();
        let mut got = Message::default();
        for b in self.comm.all_to_all(bytes) {
            let m: Message = decode(&b, "rank message")?;
            got.des.extend(m.des);
            got.pairs.append(m.pairs);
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

    /// Every rank's `x`, by rank (collective).
    fn gather_f64(&self, x: f64) -> Vec<f64> {
        self.comm
            .all_gather(x.to_le_bytes().to_vec())
            .iter()
            .map(|b| f64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .collect()
    }

    /// Sums of `x` over the ranks, in rank order (collective).
    fn sum_over_ranks(&self, x: &[f64]) -> Vec<f64> {
        let mut sum = vec![0.0; x.len()];
        for b in self.comm.all_gather(encode(&x)) {
            let v: Vec<f64> = decode(&b, "energy sum").unwrap_or_else(|_| vec![f64::NAN; x.len()]);
            for (s, v) in sum.iter_mut().zip(v) {
                *s += v;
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
        let v: [f64; 19] = self
            .sum_over_ranks(&e.to_row())
            .try_into()
            .expect("19 terms");
        let [initial, pair_initial] = self.initial.unwrap_or_default();
        Energy {
            initial,
            pair_initial,
            started: self.initial.is_some(),
            ..Energy::from_row(&v)
        }
    }

    /// Load imbalance max/mean over the ranks (collective).
    pub fn imbalance(&self) -> f64 {
        let per = self.gather_f64(self.load());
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
    /// DEs in global row order, the contacts and bonds with their histories, the ruptures of
    /// every rank (sorted by step, then ids), the per-DE link counts and the run's energy
    /// accounts. For output and checkpoints, which therefore restart with any number of
    /// ranks.
    pub fn gather_simulation(&self) -> Result<Option<Simulation>> {
        let energy = self.energy();
        let me = self.comm.rank() as u32;
        let de = self.sim.de();
        let mut msg = Message::default();
        let owned = |k: usize| self.owner[k] == me;
        for k in (0..self.global.len()).filter(|&k| owned(k)) {
            msg.des.push(Sent {
                global: self.global[k],
                owned: true,
                owner: 0,
                row: DeRow {
                    blocked: self.blocked[k],
                    ..de.row(k)
                },
            });
        }
        let to_rank0: Vec<Vec<u32>> = (0..self.global.len())
            .map(|k| if owned(k) { vec![0] } else { vec![] })
            .collect();
        let mut pairs = de.records().route(&to_rank0, 1).remove(0);
        pairs.map_rows(|r| Some(self.global[r as usize]));
        pairs.append(self.log.clone());
        pairs.append(self.dangling.clone());
        msg.pairs = pairs;
        let mut msgs = vec![vec![]; self.comm.size()];
        msgs[0] = encode(&msg);
        let got = self.comm.all_to_all(msgs);
        if me != 0 {
            return Ok(None);
        }
        let mut all = Message::default();
        for b in &got {
            let m: Message = decode(b, "gather")?;
            all.des.extend(m.des);
            all.pairs.append(m.pairs);
        }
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
        let rows: Vec<DeRow> = all.des.iter().map(|r| r.row).collect();
        let walls = self.sim.de().walls.clone();
        let at = (self.sim.step_count(), self.sim.time());
        Ok(Some(self.simulation_of(
            &rows, all.pairs, walls, at, energy, true,
        )?))
    }
}

/// The accumulated terms of `e` (its forward halves of the last step included).
fn cumulative(e: &Energy) -> Energy {
    Energy {
        friction: e.friction,
        fracture: e.fracture,
        plastic: e.plastic,
        contact: e.contact,
        damping: e.damping + e.carried[1],
        gravity_work: e.gravity_work + e.carried[0],
        imposed_work: e.imposed_work + e.carried[2],
        pair_work: e.pair_work + e.carried[3],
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
        contact: a.contact + b.contact,
        damping: a.damping + b.damping,
        gravity_work: a.gravity_work + b.gravity_work,
        imposed_work: a.imposed_work + b.imposed_work,
        pair_work: a.pair_work + b.pair_work,
        ..*b
    }
}
