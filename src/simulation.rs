//! A running simulation: the validated scene's state, the pipeline built from it, and `step()`.
//!
//! Determinism: pair forces are computed in parallel into per-pair slots, then every DE sums
//! its pairs in a fixed order (contact partners by increasing row, then walls, then cohesive
//! links by link index), and every reduction is
//! made over fixed chunks of [`CHUNK`] items summed in chunk order. The bits therefore do not
//! depend on the number of threads, nor on when the Verlet lists were rebuilt (a pair out of
//! contact adds an exact zero), which also makes a restart from a checkpoint bit-identical.

use crate::core::error::{FracasError, Result};
use crate::core::par::CHUNK;
use crate::core::vec3::{add, norm2, scale, sub, V3};
use crate::de::bonds::Bonds;
use crate::de::critical::critical_dt;
use crate::de::links::{Crack, Links};
use crate::de::rebar;
use crate::integrate::{ChunkReport, Leapfrog};
use crate::laws::contact::{cundall_strack, Bodies, ContactEnergy, ContactHistory, PairForce};
use crate::laws::interface::InterfaceLaw;
use crate::laws::pair_contact;
use crate::laws::steel::BeamLaw;
use crate::laws::Material;
use crate::laws::{BondLaw, BondStiffness};
use crate::neighbour::NeighbourList;
use crate::pipeline::{Pipeline, SceneFacts, Stage};
use crate::scene::{InterfaceSpec, Scene, Settings};
use crate::state::energy::Energy;
use crate::state::spheres::{Spheres, Wall};
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// How a simulation is set up beyond its scene.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Time step; overrides the scene's. None: the scene's, else `dt_safety`·dt_crit [s].
    pub dt: Option<f64>,
    /// Fraction of dt_crit taken when no time step is given [-].
    pub dt_safety: f64,
    /// Run even if dt > dt_crit.
    pub allow_unstable: bool,
    /// Accumulate the energy terms (a few flops per DE and contact).
    pub track_energy: bool,
    /// Threads of the simulation's own pool; None uses the ambient rayon pool.
    pub threads: Option<usize>,
    /// Make the cohesive links of concrete DEs at t = 0 (false: concrete is never bonded).
    pub create_links: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: None,
            dt_safety: 0.5,
            allow_unstable: false,
            track_energy: true,
            threads: None,
            create_links: true,
        }
    }
}

/// Pair lists' history and per-step outputs, parallel to the neighbour lists.
#[derive(Debug, Default)]
struct Contacts {
    hist: Vec<ContactHistory>,
    out: Vec<PairForce>,
    wall_hist: Vec<ContactHistory>,
    wall_out: Vec<PairForce>,
    /// Pairs of the sphere list held by an intact link (no contact law for them).
    bonded: Vec<bool>,
    /// Per-DE entries (pair index << 2 | kind), kind 0: body 1 of a sphere pair, 1: body 2,
    /// 2: sphere of a wall pair; bonded pairs are left out (their force is zero).
    csr_start: Vec<u32>,
    /// A link broke since the entries were made: they must be made again.
    csr_stale: bool,
    csr: Vec<u32>,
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

/// A running simulation.
pub struct Simulation {
    materials: Vec<Material>,
    settings: Settings,
    /// DE state (positions, velocities, … in scene row order).
    pub spheres: Spheres,
    /// Walls with their current positions.
    pub walls: Vec<Wall>,
    /// Force on each DE at the last evaluation [N].
    pub force: Vec<V3>,
    /// Torque on each DE at the last evaluation [N·m].
    pub torque: Vec<V3>,
    /// Force of the DEs on each wall at the last evaluation [N].
    pub wall_force: Vec<V3>,
    nl: NeighbourList,
    contacts: Contacts,
    links: Links,
    beams: Bonds<BeamLaw>,
    interfaces: Bonds<InterfaceLaw>,
    interface_specs: Vec<InterfaceSpec>,
    broken_now: Vec<[u32; 2]>,
    pipeline: Pipeline,
    reports: Vec<ChunkReport>,
    max_disp2: f64,
    energy: Energy,
    step: u64,
    time: f64,
    dt: f64,
    dt_crit: f64,
    track_energy: bool,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// Forward halves of this step's works, filled by the integration stage [J].
    step_fwd: [f64; 3],
    /// Some(dt_safety) when dt was not given (dt = dt_safety·dt_crit follows dt_crit).
    dt_auto: Option<f64>,
    allow_unstable: bool,
    /// Rows whose energy terms count (None: all): a rank of a distributed run counts its own
    /// DEs, the pairs whose first DE is its own, and their wall forces.
    counted: Option<Vec<bool>>,
}

/// Per-link constants for [`Simulation::set_link_constants`], each in the order of
/// [`Links::pairs`] (None keeps the current values).
#[derive(Debug, Clone, Default)]
pub struct LinkConstants {
    /// Normal stiffness Kn [N/m], > 0.
    pub kn: Option<Vec<f64>>,
    /// Shear stiffness Ks [N/m], ≥ 0.
    pub ks: Option<Vec<f64>>,
    /// Tensile force limit (S_int·T for the built-in links) [N], ≥ 0.
    pub tension: Option<Vec<f64>>,
    /// Cohesive shear force (S_int·C0) [N], ≥ 0.
    pub cohesion: Option<Vec<f64>>,
}

/// Saved history of the contacts in force, for checkpoints: (pair, history).
pub type SavedContacts = Vec<([u32; 2], ContactHistory)>;

impl Simulation {
    /// Validates the scene, builds the pipeline, estimates dt_crit and checks dt against it.
    pub fn new(scene: Scene, opts: SimOptions) -> Result<Simulation> {
        scene.validate()?;
        if let Some(dt) = opts.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(FracasError::scene("dt", None, dt, "a finite value > 0"));
            }
        }
        if !(opts.dt_safety > 0.0 && opts.dt_safety <= 1.0) {
            return Err(FracasError::scene(
                "dt_safety",
                None,
                opts.dt_safety,
                "a value in (0, 1]",
            ));
        }
        let pool = match opts.threads {
            None => None,
            Some(0) => return Err(FracasError::scene("threads", None, 0, "at least 1")),
            Some(n) => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .thread_name(|i| format!("fracas-{i}"))
                    .build()
                    .map_err(|e| {
                        FracasError::scene(
                            "threads",
                            None,
                            n,
                            format!("a pool that can start ({e})"),
                        )
                    })?,
            )),
        };
        let Scene {
            materials,
            spheres,
            walls,
            settings,
            beams,
            interfaces,
        } = scene;
        let n = spheres.len();
        let mean_r = if n > 0 {
            spheres.radius.iter().sum::<f64>() / n as f64
        } else {
            1.0
        };
        let skin = settings.verlet_skin.unwrap_or(0.25 * mean_r);
        let links = if opts.create_links {
            Links::create(&spheres, &materials)
        } else {
            Links::create(&spheres, &[])
        };
        let beams = rebar::beam_links(&spheres, &materials, &beams);
        let interface_specs = interfaces;
        let interfaces = if opts.create_links {
            rebar::interface_links(&spheres, &materials, &beams, &interface_specs)
        } else {
            rebar::interface_links(&spheres, &materials, &beams, &[])
        };
        let pipeline = Pipeline::build(SceneFacts {
            spheres: n,
            walls: walls.len(),
            moving_walls: walls.iter().any(|w| w.velocity != 0.0),
            links: links.len(),
            beams: beams.len(),
            interfaces: interfaces.len(),
            contacts: settings.contacts,
        });
        let mut sim = Simulation {
            materials,
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            wall_force: vec![[0.0; 3]; walls.len()],
            spheres,
            walls,
            nl: NeighbourList::new(skin, 1.0),
            contacts: Contacts::default(),
            links,
            beams,
            interfaces,
            interface_specs,
            broken_now: Vec::new(),
            pipeline,
            reports: Vec::new(),
            max_disp2: 0.0,
            energy: Energy::default(),
            step: 0,
            time: 0.0,
            dt: 0.0,
            dt_crit: f64::INFINITY,
            track_energy: opts.track_energy,
            pool,
            step_fwd: [0.0; 3],
            dt_auto: None,
            allow_unstable: opts.allow_unstable,
            counted: None,
            settings,
        };
        sim.install(|s| s.rebuild_neighbours());
        sim.dt_crit = sim.estimate_dt_crit();
        let dt = match opts.dt.or(sim.settings.dt) {
            Some(dt) => dt,
            None if sim.dt_crit.is_finite() => {
                sim.dt_auto = Some(opts.dt_safety);
                opts.dt_safety * sim.dt_crit
            }
            None => {
                return Err(FracasError::scene(
                    "dt",
                    None,
                    "unset",
                    "a time step: nothing in the scene bounds it (no stiffness)",
                ))
            }
        };
        if dt > sim.dt_crit && !opts.allow_unstable {
            return Err(FracasError::TimeStep {
                dt,
                dt_crit: sim.dt_crit,
            });
        }
        sim.dt = dt;
        sim.settings.dt = Some(dt);
        Ok(sim)
    }

    /// What the pipeline is built from, as the simulation stands.
    fn facts(&self) -> SceneFacts {
        SceneFacts {
            spheres: self.spheres.len(),
            walls: self.walls.len(),
            moving_walls: self.walls.iter().any(|w| w.velocity != 0.0),
            links: self.links.len(),
            beams: self.beams.len(),
            interfaces: self.interfaces.len(),
            contacts: self.settings.contacts,
        }
    }

    fn install<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        match self.pool.clone() {
            Some(p) => p.install(|| f(self)),
            None => f(self),
        }
    }

    /// Runs `steps` steps; stops at the first non-finite value with an error saying where.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        self.install(|s| {
            for _ in 0..steps {
                s.step()?;
            }
            Ok(())
        })
    }

    /// Runs `steps` steps calling `each(sim)` after every `every` steps (outputs, progress).
    pub fn run_with(
        &mut self,
        steps: u64,
        every: u64,
        mut each: impl FnMut(&Simulation) -> Result<()> + Send,
    ) -> Result<()> {
        self.install(|s| {
            for k in 1..=steps {
                s.step()?;
                if every > 0 && k % every == 0 {
                    each(s)?;
                }
            }
            Ok(())
        })
    }

    /// One step of the pipeline.
    pub fn step(&mut self) -> Result<()> {
        let mut step_energy = Energy::default();
        for si in 0..self.pipeline.stages.len() {
            let t0 = Instant::now();
            let items = match self.pipeline.stages[si].stage {
                Stage::NeighbourSearch => {
                    if self.nl.needs_rebuild(self.max_disp2, &self.walls) {
                        self.rebuild_neighbours();
                        self.max_disp2 = 0.0;
                        1
                    } else {
                        0
                    }
                }
                Stage::SphereContacts => self.sphere_contacts(&mut step_energy),
                Stage::WallContacts => self.wall_contacts(&mut step_energy),
                Stage::CohesiveLinks => self.cohesive_links(&mut step_energy),
                Stage::SteelBeams => self.steel_beams(&mut step_energy),
                Stage::SteelConcrete => self.steel_concrete(&mut step_energy),
                Stage::GatherForces => self.gather_forces(),
                Stage::Integrate => self.integrate(&mut step_energy)?,
                Stage::MoveWalls => {
                    for w in &mut self.walls {
                        w.position += w.velocity * self.dt;
                    }
                    self.walls.len() as u64
                }
            };
            let c = &mut self.pipeline.stages[si];
            c.calls += 1;
            c.items += items;
            c.seconds += t0.elapsed().as_secs_f64();
        }
        if self.track_energy {
            let fwd = self.step_fwd;
            self.account_energy(&step_energy, fwd);
        }
        self.step += 1;
        self.time += self.dt;
        Ok(())
    }

    fn account_energy(&mut self, e: &Energy, fwd: [f64; 3]) {
        // The balance of t_n (kinetic ½·m·v_{n−½}·v_{n+½}, elastic at x_n) takes the trapezoidal
        // work ½·(F_{n−1} + F_n)·(x_n − x_{n−1}): the back half of this step's forces (`e`) and
        // the forward half of the last step's (`carried`); this step's forward half waits.
        let en = &mut self.energy;
        en.kinetic_trans = e.kinetic_trans;
        en.kinetic_rot = e.kinetic_rot;
        en.elastic = e.elastic;
        en.friction += e.friction;
        en.fracture += e.fracture;
        en.plastic += e.plastic;
        en.gravity_work += e.gravity_work + en.carried[0];
        en.damping += e.damping + en.carried[1];
        en.imposed_work += e.imposed_work + en.carried[2];
        let mut next = fwd;
        for (w, f) in self.walls.iter().zip(&self.wall_force) {
            let half = 0.5 * f[w.axis as usize] * w.velocity * self.dt;
            en.imposed_work -= half;
            next[2] -= half;
        }
        // the back halves of the first step (x_{−1} → x_0) are part of the initial state
        if !en.started {
            en.initial = en.invariant();
            en.started = true;
        }
        en.carried = next;
    }

    fn rebuild_neighbours(&mut self) {
        let c = &mut self.contacts;
        std::mem::swap(&mut self.nl.pairs, &mut c.spare_pairs);
        std::mem::swap(&mut self.nl.wall_pairs, &mut c.spare_wall_pairs);
        self.nl
            .build(&self.spheres.pos, &self.spheres.radius, &self.walls);
        carry_history(&c.spare_pairs, &c.hist, &self.nl.pairs, &mut c.spare_hist);
        std::mem::swap(&mut c.hist, &mut c.spare_hist);
        carry_history(
            &c.spare_wall_pairs,
            &c.wall_hist,
            &self.nl.wall_pairs,
            &mut c.spare_hist,
        );
        std::mem::swap(&mut c.wall_hist, &mut c.spare_hist);
        c.out.clear();
        c.out.resize(self.nl.pairs.len(), PairForce::default());
        // pairs held by an intact link (both lists sorted: merge)
        c.bonded.clear();
        c.bonded.resize(self.nl.pairs.len(), false);
        let links = &self.links;
        mark_bonded(
            &self.nl.pairs,
            &links.pairs,
            |a| !links.is_broken(a),
            &mut c.bonded,
        );
        let (bp, bs) = (&self.beams.pairs, &self.beams.state);
        mark_bonded(&self.nl.pairs, bp, |a| !bs[a].broken, &mut c.bonded);
        let (ip, is) = (&self.interfaces.pairs, &self.interfaces.state);
        mark_bonded(&self.nl.pairs, ip, |a| !is[a].law.broken, &mut c.bonded);
        c.wall_out.clear();
        c.wall_out
            .resize(self.nl.wall_pairs.len(), PairForce::default());
        self.index_contacts();
    }

    /// Per-DE entry lists of the contacts in canonical order (pair order), without the pairs
    /// held by an intact link.
    fn index_contacts(&mut self) {
        let c = &mut self.contacts;
        c.csr_stale = false;
        let n = self.spheres.len();
        c.csr_start.clear();
        c.csr_start.resize(n + 1, 0);
        for (&[i, j], _) in self.nl.pairs.iter().zip(&c.bonded).filter(|(_, &b)| !b) {
            c.csr_start[i as usize + 1] += 1;
            c.csr_start[j as usize + 1] += 1;
        }
        for &[_, i] in &self.nl.wall_pairs {
            c.csr_start[i as usize + 1] += 1;
        }
        for i in 0..n {
            c.csr_start[i + 1] += c.csr_start[i];
        }
        c.csr.clear();
        c.csr.resize(c.csr_start[n] as usize, 0);
        let mut fill = std::mem::take(&mut c.spare_pairs);
        fill.clear();
        fill.extend(c.csr_start[..n].iter().map(|&s| [s, 0]));
        for (k, &[i, j]) in self.nl.pairs.iter().enumerate() {
            if c.bonded[k] {
                continue;
            }
            for (b, kind) in [(i, 0u32), (j, 1)] {
                let slot = &mut fill[b as usize][0];
                c.csr[*slot as usize] = (k as u32) << 2 | kind;
                *slot += 1;
            }
        }
        for (k, &[_, i]) in self.nl.wall_pairs.iter().enumerate() {
            let slot = &mut fill[i as usize][0];
            c.csr[*slot as usize] = (k as u32) << 2 | 2;
            *slot += 1;
        }
        c.spare_pairs = fill;
    }

    fn sphere_contacts(&mut self, e: &mut Energy) -> u64 {
        let s = &self.spheres;
        let mats = &self.materials;
        let dt = self.dt;
        let c = &mut self.contacts;
        let counted = self.counted.as_deref();
        let np = self.nl.pairs.len();
        c.chunk_energy.clear();
        c.chunk_energy
            .resize(np.div_ceil(CHUNK), Default::default());
        self.nl
            .pairs
            .par_chunks(CHUNK)
            .zip(c.bonded.par_chunks(CHUNK))
            .zip(c.hist.par_chunks_mut(CHUNK))
            .zip(c.out.par_chunks_mut(CHUNK))
            .zip(c.chunk_energy.par_iter_mut())
            .for_each(|((((pairs, bonded), hist), out), (energy, active))| {
                *energy = ContactEnergy::default();
                *active = 0;
                if bonded.iter().all(|&b| b) {
                    return; // (a scan the compiler vectorizes: cohesive blocks are all bonded)
                }
                for k in 0..pairs.len() {
                    if bonded[k] {
                        continue; // the link carries this pair (its slot stays zero)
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
        for (ce, a) in &c.chunk_energy {
            e.elastic += ce.elastic;
            e.friction += ce.friction;
            active += a;
        }
        active
    }

    fn wall_contacts(&mut self, e: &mut Energy) -> u64 {
        let s = &self.spheres;
        let mats = &self.materials;
        let walls = &self.walls;
        let dt = self.dt;
        let c = &mut self.contacts;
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
            let h = &mut c.wall_hist[k];
            let is_new = !h.active;
            if is_new {
                if dist.abs() > r {
                    c.wall_out[k] = PairForce::default();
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
                c.wall_out[k] = PairForce::default();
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
            c.wall_out[k] = pf;
            if self.counted.as_ref().is_none_or(|c| c[i]) {
                self.wall_force[w] = add(self.wall_force[w], pf.f);
                e.elastic += ce.elastic;
                e.friction += ce.friction;
            }
            active += 1;
        }
        active
    }

    fn cohesive_links(&mut self, e: &mut Energy) -> u64 {
        let (le, active) = self.links.evaluate(
            &self.spheres,
            self.dt,
            self.track_energy,
            self.counted.as_deref(),
        );
        e.elastic += le.elastic;
        e.fracture += le.fracture;
        e.friction += le.friction;
        self.links
            .ruptures(&self.spheres, self.step, self.time, &mut self.broken_now);
        self.unbond(); // from now on the pair is a frictional contact
        active
    }

    fn steel_beams(&mut self, e: &mut Energy) -> u64 {
        let (be, active) = self
            .beams
            .evaluate(&self.spheres, self.dt, self.counted.as_deref());
        e.add_bonds(&be);
        self.beams
            .ruptures(&self.spheres, self.step, self.time, &mut self.broken_now);
        self.unbond(); // a broken bar's two DEs are in contact from now on
        active
    }

    fn steel_concrete(&mut self, e: &mut Energy) -> u64 {
        let (be, active) =
            self.interfaces
                .evaluate(&self.spheres, self.dt, self.counted.as_deref());
        e.add_bonds(&be);
        self.interfaces
            .ruptures(&self.spheres, self.step, self.time, &mut self.broken_now);
        self.unbond(); // debonded in traction: a frictional contact from now on
        active
    }

    /// Makes the pairs of `broken_now` frictional contacts.
    fn unbond(&mut self) {
        for p in &self.broken_now {
            if let Ok(k) = self.nl.pairs.binary_search(p) {
                self.contacts.bonded[k] = false;
                self.contacts.csr_stale = true;
            }
        }
    }

    fn gather_forces(&mut self) -> u64 {
        if self.contacts.csr_stale {
            self.index_contacts();
        }
        let c = &self.contacts;
        let l = &self.links;
        let has_links = !l.is_empty();
        let bm = &self.beams;
        let has_beams = !bm.is_empty();
        let it = &self.interfaces;
        let has_interfaces = !it.is_empty();
        let n = self.spheres.len();
        self.force
            .par_chunks_mut(CHUNK)
            .zip(self.torque.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ch, (force, torque))| {
                for k in 0..force.len() {
                    let i = ch * CHUNK + k;
                    let mut f = [0.0; 3];
                    let mut t = [0.0; 3];
                    for &e in &c.csr[c.csr_start[i] as usize..c.csr_start[i + 1] as usize] {
                        let idx = (e >> 2) as usize;
                        match e & 3 {
                            0 => {
                                let p = &c.out[idx];
                                f = add(f, p.f);
                                t = add(t, scale(p.c, p.a1));
                            }
                            1 => {
                                let p = &c.out[idx];
                                f = sub(f, p.f);
                                t = add(t, scale(p.c, p.a2));
                            }
                            _ => {
                                let p = &c.wall_out[idx];
                                f = sub(f, p.f);
                                t = add(t, scale(p.c, p.a2));
                            }
                        }
                    }
                    if has_links {
                        l.add_forces(i, &mut f, &mut t);
                    }
                    if has_beams {
                        bm.add_forces(i, &mut f, &mut t);
                    }
                    if has_interfaces {
                        it.add_forces(i, &mut f, &mut t);
                    }
                    force[k] = f;
                    torque[k] = t;
                }
            });
        n as u64
    }

    fn integrate(&mut self, e: &mut Energy) -> Result<u64> {
        let lf = Leapfrog {
            dt: self.dt,
            gravity: self.settings.gravity,
            damping: self.settings.damping,
            track_energy: self.track_energy,
        };
        lf.step(
            &mut self.spheres,
            &self.force,
            &self.torque,
            self.nl.reference_positions(),
            self.counted.as_deref(),
            &mut self.reports,
        );
        let mut max_disp2: f64 = 0.0;
        self.step_fwd = [0.0; 3];
        for r in &self.reports {
            if let Some((i, field, value)) = r.bad {
                return Err(FracasError::Numeric {
                    step: self.step,
                    time: self.time,
                    field: field.to_string(),
                    id: self.spheres.id[i],
                    value,
                });
            }
            e.kinetic_trans += r.kinetic_trans;
            e.kinetic_rot += r.kinetic_rot;
            e.gravity_work += r.gravity_work;
            e.damping += r.damping;
            e.imposed_work += r.imposed_work;
            self.step_fwd[0] += r.gravity_fwd;
            self.step_fwd[1] += r.damping_fwd;
            self.step_fwd[2] += r.imposed_fwd;
            max_disp2 = max_disp2.max(r.max_disp2);
        }
        self.max_disp2 = max_disp2;
        Ok(self.spheres.len() as u64)
    }

    fn estimate_dt_crit(&self) -> f64 {
        let (l, s) = (&self.links, &self.spheres);
        // a link's forces act at the contact point of ScGeom (arms r − un/2)
        let mut bonds: Vec<([u32; 2], BondStiffness)> = (0..l.len())
            .filter(|&k| !l.is_broken(k))
            .map(|k| {
                let [i, j] = l.pairs[k];
                let (ri, rj) = (s.radius[i as usize], s.radius[j as usize]);
                let d = norm2(sub(s.pos[j as usize], s.pos[i as usize])).sqrt();
                let un = ri + rj - d;
                let k = BondStiffness {
                    kn: l.params(k).kn,
                    ks: l.params(k).ks,
                    arms: [ri - 0.5 * un, rj - 0.5 * un],
                    k_bend: 0.0,
                    k_twist: 0.0,
                };
                ([i, j], k)
            })
            .collect();
        bonds.extend(self.beams.stiffnesses(s));
        bonds.extend(self.interfaces.stiffnesses(s));
        critical_dt(s, &self.walls, &self.materials, &self.nl.pairs, &bonds)
    }

    /// The cohesive links (read-only).
    pub fn links(&self) -> &Links {
        &self.links
    }

    /// The beam links of the bars (read-only), in the order of [`Scene::beams`] sorted.
    pub fn beams(&self) -> &Bonds<BeamLaw> {
        &self.beams
    }

    /// Installs the beam links of a running simulation (constants, history, rupture log: from
    /// a checkpoint or a migration) in one built without them, before
    /// [`Simulation::restore`]. Their geometry is not checked again (a bar may have yielded or
    /// broken since t = 0); each must join two DEs of one steel material.
    pub(crate) fn replace_beams(&mut self, beams: Bonds<BeamLaw>) -> Result<()> {
        self.check_saved(
            &beams,
            "saved beam link",
            "rows i < j of two DEs of one steel material",
        )?;
        self.beams = beams;
        self.pipeline = Pipeline::build(self.facts());
        Ok(())
    }

    /// Refuses saved bonds whose rows are not i < j of this scene's DEs of materials the law
    /// joins.
    fn check_saved<L: BondLaw>(&self, b: &Bonds<L>, what: &str, expected: &str) -> Result<()> {
        let mat = |i: u32| self.spheres.material.get(i as usize).copied();
        for (k, &[a, c]) in b.pairs.iter().enumerate() {
            let ok = a < c
                && match (mat(a), mat(c)) {
                    (Some(x), Some(y)) => L::joins(x, y, &self.materials, &b.params[k]),
                    _ => false,
                };
            if !ok {
                return Err(FracasError::scene(
                    what,
                    None,
                    format!("rows [{a}, {c}]"),
                    expected,
                ));
            }
        }
        Ok(())
    }

    /// The steel–concrete interface links (read-only).
    pub fn interfaces(&self) -> &Bonds<InterfaceLaw> {
        &self.interfaces
    }

    /// Installs the interface links of a running simulation (from a checkpoint or a migration)
    /// in one built without them, before [`Simulation::restore`]; each must join a steel and a
    /// concrete DE, the steel on the side its flag says.
    pub(crate) fn replace_interfaces(&mut self, links: Bonds<InterfaceLaw>) -> Result<()> {
        self.check_saved(
            &links,
            "saved interface link",
            "rows i < j of a steel and a concrete DE",
        )?;
        self.interfaces = links;
        self.pipeline = Pipeline::build(self.facts());
        Ok(())
    }

    /// Breaks the links `indices` (into [`Links::pairs`]) before or during a run, e.g. to cut a
    /// notch; a broken pair then follows the contact law. Returns how many were intact.
    pub fn break_links(&mut self, indices: &[usize]) -> Result<usize> {
        let n = self.links.len();
        if let Some(&bad) = indices.iter().find(|&&k| k >= n) {
            return Err(FracasError::scene(
                "link index",
                Some(bad as u64),
                bad,
                format!("an index below {n} (the number of links)"),
            ));
        }
        let mut count = 0;
        for &k in indices {
            if self.links.break_link(k) {
                count += 1;
                if let Ok(p) = self.nl.pairs.binary_search(&self.links.pairs[k]) {
                    self.contacts.bonded[p] = false;
                    self.contacts.csr_stale = true;
                }
            }
        }
        Ok(count)
    }

    /// Replaces the constants of every link, before the first step (e.g. the stiffnesses and
    /// strengths of another code's bonds, or random link strengths). Each given array has one
    /// finite value per link, in link order: kn > 0, ks, tension, cohesion ≥ 0 (the bounds of
    /// the scene's concrete parameters). dt_crit is estimated again; a time step that was not
    /// given (dt = dt_safety·dt_crit) follows it, a given one above it is refused with
    /// [`FracasError::TimeStep`] unless the simulation allows unstable steps. On error nothing
    /// changes. Checkpoints keep the constants (they store every link's).
    pub fn set_link_constants(&mut self, c: LinkConstants) -> Result<()> {
        let m = self.links.len();
        let fields = [
            ("kn", &c.kn, true),
            ("ks", &c.ks, false),
            ("tension", &c.tension, false),
            ("cohesion", &c.cohesion, false),
        ];
        for (name, v, positive) in fields {
            let Some(v) = v else { continue };
            if self.step > 0 {
                return Err(FracasError::scene(
                    format!("link {name}"),
                    None,
                    format!("set at step {}", self.step),
                    "link constants set before the first step",
                ));
            }
            if v.len() != m {
                return Err(FracasError::scene(
                    format!("link {name} length"),
                    None,
                    v.len(),
                    format!("one value per link ({m}, in the order of links())"),
                ));
            }
            let bad = |x: f64| !x.is_finite() || if positive { x <= 0.0 } else { x < 0.0 };
            if let Some(k) = v.iter().position(|&x| bad(x)) {
                let want = if positive {
                    "a finite value > 0"
                } else {
                    "a finite value >= 0"
                };
                return Err(FracasError::scene(
                    format!("link {name}[{k}]"),
                    None,
                    v[k],
                    want,
                ));
            }
        }
        let old = self.links.all_params();
        for (k, &was) in old.iter().enumerate() {
            let mut p = was;
            for (v, field) in [
                (&c.kn, &mut p.kn),
                (&c.ks, &mut p.ks),
                (&c.tension, &mut p.tension),
                (&c.cohesion, &mut p.cohesion),
            ] {
                if let Some(v) = v {
                    *field = v[k];
                }
            }
            let law = self.links.law(k);
            self.links.set_params(k, p, law);
        }
        let dt_crit = self.estimate_dt_crit();
        let dt = match self.dt_auto {
            Some(safety) if dt_crit.is_finite() => safety * dt_crit,
            _ => self.dt,
        };
        if dt > dt_crit && !self.allow_unstable {
            for (k, &p) in old.iter().enumerate() {
                let law = self.links.law(k);
                self.links.set_params(k, p, law);
            }
            return Err(FracasError::TimeStep { dt, dt_crit });
        }
        self.dt_crit = dt_crit;
        self.dt = dt;
        self.settings.dt = Some(dt);
        Ok(())
    }

    /// Damage per DE: broken / initial links.
    pub fn damage(&self) -> Vec<f64> {
        self.links.damage()
    }

    /// Ruptures so far.
    pub fn cracks(&self) -> &[Crack] {
        &self.links.cracks
    }

    // ---- accessors ----

    /// Time step [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Critical time step estimated at start [s].
    pub fn dt_crit(&self) -> f64 {
        self.dt_crit
    }
    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Energy terms (see [`Energy`]); all zero until a step has run or when tracking is off.
    pub fn energy(&self) -> Energy {
        self.energy
    }
    /// Whether energies are tracked.
    pub fn tracks_energy(&self) -> bool {
        self.track_energy
    }
    /// The pipeline and its counters.
    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }
    /// Number of neighbour-list builds.
    pub fn neighbour_builds(&self) -> u64 {
        self.nl.builds
    }
    /// Materials.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }
    /// Settings (dt filled in).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }
    /// Verlet skin in use [m].
    pub fn verlet_skin(&self) -> f64 {
        self.nl.skin()
    }

    /// Counts the energy terms of these rows only (and the pairs whose first row is one of
    /// them, and their wall forces); None: all rows. For the ranks of a distributed run, whose
    /// energies then add up to the whole simulation's.
    pub fn set_counted(&mut self, counted: Option<Vec<bool>>) -> Result<()> {
        if let Some(c) = &counted {
            if c.len() != self.spheres.len() {
                return Err(FracasError::scene(
                    "counted rows",
                    None,
                    c.len(),
                    format!("one flag per sphere ({})", self.spheres.len()),
                ));
            }
        }
        self.counted = counted;
        Ok(())
    }

    /// Recomputes the largest displacement since the last list build from the current
    /// positions (after positions were set from outside, e.g. ghost updates).
    pub fn refresh_max_displacement(&mut self) {
        let r = self.nl.reference_positions();
        if r.len() == self.spheres.len() {
            self.max_disp2 = self
                .spheres
                .pos
                .iter()
                .zip(r)
                .map(|(p, q)| norm2(sub(*p, *q)))
                .fold(0.0, f64::max);
        }
    }

    /// Whether the Verlet lists are due for a rebuild at the next step.
    pub fn wants_rebuild(&self) -> bool {
        self.pipeline.has(Stage::NeighbourSearch)
            && self.nl.needs_rebuild(self.max_disp2, &self.walls)
    }

    /// Number of contacts in force (sphere–sphere, sphere–wall).
    pub fn contact_count(&self) -> (usize, usize) {
        (
            self.contacts.hist.iter().filter(|h| h.active).count(),
            self.contacts.wall_hist.iter().filter(|h| h.active).count(),
        )
    }

    /// The current state as a scene (for checkpoints and export).
    pub fn to_scene(&self) -> Scene {
        Scene {
            materials: self.materials.clone(),
            spheres: self.spheres.clone(),
            walls: self.walls.clone(),
            settings: self.settings.clone(),
            beams: self.beams.pairs.clone(),
            interfaces: self.interface_specs.clone(),
        }
    }

    /// Contacts in force with their history: (sphere pairs, (wall, sphere) pairs).
    pub fn saved_contacts(&self) -> (SavedContacts, SavedContacts) {
        let take = |p: &[[u32; 2]], h: &[ContactHistory]| {
            p.iter()
                .zip(h)
                .filter(|(_, h)| h.active)
                .map(|(p, h)| (*p, *h))
                .collect::<Vec<_>>()
        };
        (
            take(&self.nl.pairs, &self.contacts.hist),
            take(&self.nl.wall_pairs, &self.contacts.wall_hist),
        )
    }

    /// Restores counters and contact history saved by a checkpoint into a simulation freshly
    /// built from the checkpoint's scene.
    pub fn restore(
        &mut self,
        step: u64,
        time: f64,
        dt_crit: f64,
        energy: Energy,
        contacts: (SavedContacts, SavedContacts),
        links: Links,
    ) -> Result<()> {
        self.restore_checked(step, time, dt_crit, energy, contacts, links, true)
    }

    /// [`Simulation::restore`]; with `strict` false, saved contacts between bodies out of reach
    /// of the neighbour search are dropped instead of refused (as a list rebuild drops them:
    /// for the re-decompositions of a distributed run).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn restore_checked(
        &mut self,
        step: u64,
        time: f64,
        dt_crit: f64,
        energy: Energy,
        contacts: (SavedContacts, SavedContacts),
        links: Links,
        strict: bool,
    ) -> Result<()> {
        let n = self.spheres.len() as u32;
        let nw = self.walls.len() as u32;
        let (sp, wp) = contacts;
        for (p, _) in &sp {
            if p[0] >= p[1] || p[1] >= n {
                return Err(FracasError::scene(
                    "checkpoint contact",
                    None,
                    format!("{p:?}"),
                    "a pair i < j of sphere rows",
                ));
            }
        }
        for (p, _) in &wp {
            if p[0] >= nw || p[1] >= n {
                return Err(FracasError::scene(
                    "checkpoint wall contact",
                    None,
                    format!("{p:?}"),
                    "a (wall, sphere) pair",
                ));
            }
        }
        let (pairs, hist): (Vec<_>, Vec<_>) = sp.into_iter().unzip();
        let (wpairs, whist): (Vec<_>, Vec<_>) = wp.into_iter().unzip();
        if pairs.windows(2).any(|w| w[0] >= w[1]) || wpairs.windows(2).any(|w| w[0] >= w[1]) {
            return Err(FracasError::scene(
                "checkpoint contacts",
                None,
                "unsorted",
                "pairs sorted by (i, j)",
            ));
        }
        if links.initial.len() != self.spheres.len() {
            return Err(FracasError::scene(
                "checkpoint links",
                None,
                links.initial.len(),
                "links indexed for every sphere",
            ));
        }
        let relink = !links.is_empty() && !self.pipeline.has(Stage::CohesiveLinks);
        self.links = links;
        if relink {
            self.pipeline = Pipeline::build(self.facts());
        }
        self.rebuild_neighbours();
        let c = &mut self.contacts;
        carry_history(&pairs, &hist, &self.nl.pairs, &mut c.hist);
        carry_history(&wpairs, &whist, &self.nl.wall_pairs, &mut c.wall_hist);
        let kept = c.hist.iter().filter(|h| h.active).count()
            + c.wall_hist.iter().filter(|h| h.active).count();
        if strict && kept != pairs.len() + wpairs.len() {
            return Err(FracasError::scene(
                "checkpoint contacts",
                None,
                format!(
                    "{} saved, {} between bodies within reach",
                    pairs.len() + wpairs.len(),
                    kept
                ),
                "contacts only between touching bodies",
            ));
        }
        self.step = step;
        self.time = time;
        self.dt_crit = dt_crit;
        self.energy = energy;
        Ok(())
    }
}

/// Marks the entries of the sorted `pairs` that are among the sorted `bonds` and intact.
fn mark_bonded(
    pairs: &[[u32; 2]],
    bonds: &[[u32; 2]],
    intact: impl Fn(usize) -> bool,
    bonded: &mut [bool],
) {
    if bonds.is_empty() {
        return;
    }
    let mut a = 0;
    for (k, p) in pairs.iter().enumerate() {
        while a < bonds.len() && bonds[a] < *p {
            a += 1;
        }
        if a < bonds.len() && bonds[a] == *p && intact(a) {
            bonded[k] = true;
        }
    }
}
