//! The discrete-element subsystem: rigid spheres with rotations, walls, frictional contacts
//! from Verlet lists ([`contacts`]), and the stores of bonded pairs ([`store`]): the cohesive
//! links of concrete ([`links`]), the beam links of the bars and the steel–concrete links
//! ([`bonds`], made at t = 0 by [`rebar`]). Its force stages are [`DeStage`]; which of them a
//! scene runs is decided once from [`DeFacts`] by the pipeline's rules.
//!
//! Determinism: pair forces are computed in parallel into per-pair slots, then every DE sums
//! its pairs in a fixed order (the gather, [`crate::core::incidence`]: contact partners by
//! increasing row, then walls; then the stores in the order of [`DeSystem::visit_stores`], each
//! by increasing pair index), and every reduction is made over fixed chunks of
//! [`crate::core::par::CHUNK`] items summed in chunk order. The bits therefore do not depend on
//! the number of threads, nor on when the Verlet lists were rebuilt (a pair out of contact
//! adds an exact zero), which also makes a restart from a checkpoint bit-identical.

pub mod bonds;
pub mod contacts;
pub mod critical;
pub mod health;
pub mod links;
pub mod rebar;
pub mod records;
pub mod store;

use crate::core::error::{FracasError, Result};
use crate::core::incidence::gather;
use crate::core::vec3::{norm2, sub, V3};
use crate::integrate::{ChunkReport, Leapfrog};
use crate::laws::interface::InterfaceLaw;
use crate::laws::steel::BeamLaw;
use crate::laws::{BondStiffness, Material};
use crate::scene::{InterfaceSpec, Settings};
use crate::state::energy::Energy;
use crate::state::spheres::{Spheres, Wall};
use crate::system::{Field, Health, Phase, Piece, StepCtx, Subsystem, Values};
use bonds::Bonds;
use contacts::{Contacts, SavedContacts};
use links::Links;
use records::{DeRow, PairRecords};
use store::{Bonded, PairStore, StoreCtx};

/// The force stages of the DE subsystem, in the order a step runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeStage {
    /// Verlet-list rebuild when the skin may have closed (items: rebuilds).
    NeighbourSearch,
    /// Sphere–sphere frictional contacts, Cundall–Strack (items: contacts in force).
    SphereContacts,
    /// Sphere–wall frictional contacts (items: contacts in force).
    WallContacts,
    /// Cohesive concrete links (items: intact links).
    CohesiveLinks,
    /// Beam links of the steel bars (items: intact links).
    SteelBeams,
    /// Steel–concrete interface links (items: intact links).
    SteelConcrete,
    /// Per-DE sum of the pair forces in a fixed order (items: DEs).
    Gather,
    /// Walls moved by their imposed velocity (items: walls).
    MoveWalls,
}

impl DeStage {
    /// Name used in reports and in Python.
    pub fn name(self) -> &'static str {
        match self {
            DeStage::NeighbourSearch => "neighbour search",
            DeStage::SphereContacts => "sphere contacts",
            DeStage::WallContacts => "wall contacts",
            DeStage::CohesiveLinks => Links::NAME,
            DeStage::SteelBeams => Bonds::<BeamLaw>::NAME,
            DeStage::SteelConcrete => Bonds::<InterfaceLaw>::NAME,
            DeStage::Gather => "gather forces",
            DeStage::MoveWalls => "move walls",
        }
    }
}

/// What the pipeline's rules read of the DE subsystem.
#[derive(Debug, Clone, Copy, Default)]
pub struct DeFacts {
    /// Number of spheres.
    pub spheres: usize,
    /// Number of walls.
    pub walls: usize,
    /// Some wall has a non-zero imposed velocity.
    pub moving_walls: bool,
    /// Number of cohesive links made at t = 0.
    pub links: usize,
    /// Number of beam links of the bars.
    pub beams: usize,
    /// Number of steel–concrete interface links made at t = 0.
    pub interfaces: usize,
    /// Contacts enabled (`Settings::contacts`).
    pub contacts: bool,
}

/// Something done to every pair store in turn (the order of the gather).
pub trait StoreVisitor {
    /// Called once per store.
    fn visit<S: PairStore>(&mut self, store: &S);
}

/// Hands the intact bonds of DE row `i` to `f` as [`critical::Partner`]s.
struct BondsOf<'a> {
    s: &'a Spheres,
    i: u32,
    f: &'a mut dyn FnMut(critical::Partner),
}

impl StoreVisitor for BondsOf<'_> {
    fn visit<S: PairStore>(&mut self, store: &S) {
        store.pairs_of(self.i as usize, &mut |k| {
            if !store.is_broken(k) {
                (self.f)(critical::Partner::Bond(
                    store.pairs()[k],
                    store.stiffness(k, self.s),
                ));
            }
        });
    }
}

/// The DE subsystem.
#[derive(Debug)]
pub struct DeSystem {
    materials: Vec<Material>,
    /// DE state (positions, velocities, … in scene row order).
    pub spheres: Spheres,
    /// Walls with their current positions.
    pub walls: Vec<Wall>,
    /// Force on each DE at the last gather [N].
    pub force: Vec<V3>,
    /// Torque on each DE at the last gather [N·m].
    pub torque: Vec<V3>,
    contacts: Contacts,
    links: Links,
    beams: Bonds<BeamLaw>,
    interfaces: Bonds<InterfaceLaw>,
    interface_specs: Vec<InterfaceSpec>,
    gravity: V3,
    damping: f64,
    contacts_on: bool,
    broken_now: Vec<[u32; 2]>,
    reports: Vec<ChunkReport>,
    max_disp2: f64,
    /// Rows whose energy terms count and that bound dt_crit (None: all).
    counted: Option<Vec<bool>>,
    /// Blocked DOFs of the rows as the scene has them, for dt_crit (None: as they are).
    scene_blocked: Option<Vec<u8>>,
    /// What dt_crit needs of each DE beyond its pairs (made with `scene_blocked`).
    floors: critical::Floors,
    /// The rows of [`DeSystem::formed_dt_crit`] (kept to reuse its memory).
    formed: Vec<u32>,
    /// The masses and inertias of the scene before bridging weights scaled them
    /// ([`DeSystem::weigh`]; None: none did).
    unweighted: Option<(Vec<f64>, Vec<V3>)>,
}

impl DeSystem {
    /// The DEs of a validated scene with their bonds made at t = 0 (cohesive and interface
    /// links only if `create_links`; the bars' beam links always) and the contact lists built.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        materials: Vec<Material>,
        spheres: Spheres,
        walls: Vec<Wall>,
        settings: &Settings,
        bars: &[[u32; 2]],
        interface_specs: Vec<InterfaceSpec>,
        create_links: bool,
    ) -> DeSystem {
        let n = spheres.len();
        let mean_r = if n > 0 {
            spheres.radius.iter().sum::<f64>() / n as f64
        } else {
            1.0
        };
        let skin = settings.verlet_skin.unwrap_or(0.25 * mean_r);
        let links = Links::create(&spheres, if create_links { &materials } else { &[] });
        let beams = rebar::beam_links(&spheres, &materials, bars);
        let specs: &[InterfaceSpec] = if create_links { &interface_specs } else { &[] };
        let interfaces = rebar::interface_links(&spheres, &materials, &beams, specs);
        let mut de = DeSystem {
            materials,
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            contacts: Contacts::new(skin, walls.len()),
            spheres,
            walls,
            links,
            beams,
            interfaces,
            interface_specs,
            gravity: settings.gravity,
            damping: settings.damping,
            contacts_on: settings.contacts,
            broken_now: Vec::new(),
            reports: Vec::new(),
            max_disp2: 0.0,
            counted: None,
            scene_blocked: None,
            floors: critical::Floors::default(),
            formed: Vec::new(),
            unweighted: None,
        };
        de.rebuild_floors();
        de.rebuild_neighbours();
        de
    }

    /// Visits every pair store, in the order of the gather: the one list of the stores.
    pub fn visit_stores(&self, v: &mut impl StoreVisitor) {
        v.visit(&self.links);
        v.visit(&self.beams);
        v.visit(&self.interfaces);
    }

    /// What the pipeline's rules read.
    pub fn facts(&self) -> DeFacts {
        DeFacts {
            spheres: self.spheres.len(),
            walls: self.walls.len(),
            moving_walls: self.walls.iter().any(|w| w.velocity != 0.0),
            links: self.links.len(),
            beams: self.beams.len(),
            interfaces: self.interfaces.len(),
            contacts: self.contacts_on,
        }
    }

    /// Runs one force stage; adds its energy terms to `e`; returns the items it processed.
    pub fn run(&mut self, stage: DeStage, ctx: &StepCtx, e: &mut Energy) -> Result<u64> {
        let counted = self.counted.as_deref();
        let store_ctx = StoreCtx {
            dt: ctx.dt,
            track_energy: ctx.track_energy,
            counted,
            step: ctx.step,
            time: ctx.time,
        };
        let (s, c, broke) = (&self.spheres, &mut self.contacts, &mut self.broken_now);
        Ok(match stage {
            DeStage::NeighbourSearch => self.refresh_neighbours() as u64,
            DeStage::SphereContacts => {
                c.spheres(s, &self.materials, ctx.dt, ctx.track_energy, counted, e)
            }
            DeStage::WallContacts => c.walls(
                s,
                &self.materials,
                &self.walls,
                ctx.dt,
                ctx.track_energy,
                counted,
                e,
            ),
            DeStage::CohesiveLinks => bond_stage(&mut self.links, s, c, &store_ctx, broke, e),
            DeStage::SteelBeams => bond_stage(&mut self.beams, s, c, &store_ctx, broke, e),
            DeStage::SteelConcrete => bond_stage(&mut self.interfaces, s, c, &store_ctx, broke, e),
            DeStage::Gather => {
                c.refresh();
                let sources = (&*c, &self.links, &self.beams, &self.interfaces);
                gather(&sources, &mut self.force, &mut self.torque)
            }
            DeStage::MoveWalls => {
                for w in &mut self.walls {
                    w.position += w.velocity * ctx.dt;
                }
                self.walls.len() as u64
            }
        })
    }

    /// Rebuilds the Verlet lists if the skin may have closed; returns whether it did.
    fn refresh_neighbours(&mut self) -> bool {
        if !(self.contacts_on && self.contacts.needs_rebuild(self.max_disp2, &self.walls)) {
            return false;
        }
        self.rebuild_neighbours();
        self.max_disp2 = 0.0;
        log::debug!(
            "Verlet lists rebuilt, {} candidate pairs",
            self.contacts.candidates().len()
        );
        true
    }

    fn rebuild_neighbours(&mut self) {
        let bonded: [&dyn Bonded; 3] = [&self.links, &self.beams, &self.interfaces];
        self.contacts.rebuild(&self.spheres, &self.walls, &bonded);
    }

    /// Critical time step of the DEs with their current contacts and intact bonds [s].
    pub fn dt_crit(&self) -> f64 {
        self.dt_crit_of(self.counted.as_deref())
    }

    /// [`DeSystem::dt_crit`] bounded by the rows `rows` only (None: all; the springs with no
    /// such row are skipped) [s].
    fn dt_crit_of(&self, rows: Option<&[bool]>) -> f64 {
        struct Bonds<'a>(&'a Spheres, Option<&'a [bool]>, Vec<([u32; 2], BondStiffness)>);
        impl StoreVisitor for Bonds<'_> {
            fn visit<S: PairStore>(&mut self, store: &S) {
                let wanted = |i: u32| self.1.is_none_or(|r| r[i as usize]);
                for (k, &p) in store.pairs().iter().enumerate() {
                    if (wanted(p[0]) || wanted(p[1])) && !store.is_broken(k) {
                        self.2.push((p, store.stiffness(k, self.0)));
                    }
                }
            }
        }
        let mut bonds = Bonds(&self.spheres, rows, Vec::new());
        self.visit_stores(&mut bonds);
        let (pairs, wall_pairs) = self.contacts.candidate_lists();
        let springs = critical::Springs {
            pairs,
            free: &|k| !self.contacts.is_held(k),
            wall_pairs,
            walls: &self.walls,
            bonds: &bonds.2,
        };
        critical::critical_dt(
            &self.spheres,
            self.scene_blocked.as_deref(),
            rows,
            &self.floors,
            &self.materials,
            &springs,
        )
    }

    /// The critical time step of the counted DEs that gained a contact at this step's
    /// evaluation of the contacts, with all their springs as they stand (None: no such DE)
    /// [s]: what a contact formed between two stability checks did to dt_crit (a DE's row
    /// sums hold its own springs only, so the others' did not change), the tripwire of
    /// [`crate::model::Model::tripwire`]. The same bits as [`DeSystem::dt_crit`] with only
    /// those DEs counted, at the cost of their springs alone (after the step's gather).
    pub fn formed_dt_crit(&mut self) -> Option<f64> {
        let mut des = std::mem::take(&mut self.formed);
        des.clear();
        let counted = self.counted.as_deref();
        self.contacts.formed(|i| {
            if counted.is_none_or(|c| c[i as usize]) {
                des.push(i);
            }
        });
        des.sort_unstable();
        des.dedup();
        let dt = (!des.is_empty()).then(|| {
            let (s, c) = (&self.spheres, &self.contacts);
            critical::critical_dt_of(
                s,
                self.scene_blocked.as_deref(),
                &self.floors,
                &self.materials,
                &self.walls,
                &des,
                |i, f| {
                    c.partners(i as usize, f);
                    self.visit_stores(&mut BondsOf { s, i, f });
                },
            )
        });
        self.formed = des;
        dt
    }

    /// Longest intact bond of any store (centre distance) [m].
    pub fn longest_bond(&self) -> f64 {
        struct Longest<'a>(&'a Spheres, f64);
        impl StoreVisitor for Longest<'_> {
            fn visit<S: PairStore>(&mut self, store: &S) {
                self.1 = self.1.max(store.longest(self.0));
            }
        }
        let mut l = Longest(&self.spheres, 0.0);
        self.visit_stores(&mut l);
        l.1
    }

    /// Load of each DE, the cost model of a domain decomposition: 1 + its intact bonds (all
    /// stores) + its contacts in force (a bond or contact costs about as much as integrating
    /// a DE).
    pub fn loads(&self) -> Vec<f64> {
        struct Count(Vec<f64>);
        impl StoreVisitor for Count {
            fn visit<S: PairStore>(&mut self, store: &S) {
                for (k, &[a, b]) in store.pairs().iter().enumerate() {
                    if !store.is_broken(k) {
                        self.0[a as usize] += 1.0;
                        self.0[b as usize] += 1.0;
                    }
                }
            }
        }
        let mut c = Count(vec![1.0; self.spheres.len()]);
        self.visit_stores(&mut c);
        let (sp, wp) = self.saved_contacts();
        for ([a, b], _) in &sp {
            c.0[*a as usize] += 1.0;
            c.0[*b as usize] += 1.0;
        }
        for ([_, b], _) in &wp {
            c.0[*b as usize] += 1.0;
        }
        c.0
    }

    /// The materials.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The steel–concrete interface laws of the scene.
    pub fn interface_specs(&self) -> &[InterfaceSpec] {
        &self.interface_specs
    }

    /// The cohesive links (read-only).
    pub fn links(&self) -> &Links {
        &self.links
    }

    /// The beam links of the bars (read-only).
    pub fn beams(&self) -> &Bonds<BeamLaw> {
        &self.beams
    }

    /// The steel–concrete interface links (read-only).
    pub fn interfaces(&self) -> &Bonds<InterfaceLaw> {
        &self.interfaces
    }

    /// Scales the masses and inertias of the DEs by their bridging weights `w` (one per DE, 1
    /// outside the zones) and, with `links`, the constants of the cohesive links by the
    /// weight `links(midpoint)` at their midpoints at t = 0 (a resumed run's links carry
    /// theirs). The Hentz law is homogeneous of degree 1 in its force constants (Kn, Ks, the
    /// tensile and cohesive limits), so a link so scaled gives w·F and w·energy at every
    /// displacement. The contacts the DEs form later are weighted by the mean of their two
    /// weights ([`critical::contact_weight`]), their time-step floors likewise.
    pub fn weigh(&mut self, w: &[f64], links: Option<&dyn Fn(V3) -> f64>) {
        let s = &mut self.spheres;
        self.unweighted
            .get_or_insert_with(|| (s.mass.clone(), s.inertia.clone()));
        let weight = &mut self.contacts.weight;
        if weight.is_empty() {
            *weight = vec![1.0; s.len()];
        }
        for (i, &wi) in w.iter().enumerate() {
            weight[i] *= wi;
            s.mass[i] *= wi;
            let j = s.inertia[i];
            s.inertia[i] = [wi * j[0], wi * j[1], wi * j[2]];
        }
        if let Some(at) = links {
            for k in 0..self.links.len() {
                let [a, b] = self.links.pairs()[k].map(|i| s.pos[i as usize]);
                let wk = at(crate::core::vec3::scale(crate::core::vec3::add(a, b), 0.5));
                if wk != 1.0 {
                    let (mut p, law) = (self.links.params(k), self.links.law(k));
                    p.kn *= wk;
                    p.ks *= wk;
                    p.tension *= wk;
                    p.cohesion *= wk;
                    self.links.set_params(k, p, law);
                }
            }
        }
        self.rebuild_floors();
    }

    /// The time-step floors of the DEs as they stand (masses, blocked DOFs as the scene has
    /// them, walls, materials, weights).
    fn rebuild_floors(&mut self) {
        self.floors = critical::Floors::new(
            &self.spheres,
            self.scene_blocked.as_deref(),
            &self.walls,
            &self.materials,
            &self.contacts.weight,
        );
    }

    /// The spheres as the scene gave them (masses and inertias before bridging weights).
    pub fn scene_spheres(&self) -> Spheres {
        let mut s = self.spheres.clone();
        if let Some((m, j)) = &self.unweighted {
            s.mass.clone_from(m);
            s.inertia.clone_from(j);
        }
        s
    }

    /// The cohesive links, to change their constants (see `Simulation::set_link_constants`).
    pub(crate) fn links_mut(&mut self) -> &mut Links {
        &mut self.links
    }

    /// Force of the DEs on each wall at the last evaluation [N].
    pub fn wall_force(&self) -> &[V3] {
        &self.contacts.wall_force
    }

    /// Verlet skin in use [m].
    pub fn verlet_skin(&self) -> f64 {
        self.contacts.skin()
    }

    /// Number of neighbour-list builds.
    pub fn neighbour_builds(&self) -> u64 {
        self.contacts.builds()
    }

    /// Number of contacts in force (sphere–sphere, sphere–wall).
    pub fn contact_count(&self) -> (usize, usize) {
        self.contacts.count()
    }

    /// Number of candidate sphere pairs in the Verlet list.
    pub fn candidate_count(&self) -> usize {
        self.contacts.candidates().len()
    }

    /// Contacts in force with their history: (sphere pairs, (wall, sphere) pairs).
    pub fn saved_contacts(&self) -> (SavedContacts, SavedContacts) {
        self.contacts.saved()
    }

    /// Damage per DE: broken / initial links.
    pub fn damage(&self) -> Vec<f64> {
        self.links.damage()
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
        let mut broke = Vec::new();
        for &k in indices {
            if self.links.break_link(k) {
                broke.push(self.links.pairs[k]);
            }
        }
        self.contacts.unbond(&broke);
        Ok(broke.len())
    }

    /// Counts the energy terms of these rows only (and the pairs whose first row is one of
    /// them, and their wall forces), and bounds the critical time step by them only, with the
    /// blocked DOFs `scene_blocked` (None: all rows, as they are). For the ranks of a
    /// distributed run, whose energies then add up to the whole simulation's and whose ghosts,
    /// blocked locally, enter the estimate as the scene has them.
    pub fn set_rank_rows(&mut self, rows: Option<(Vec<bool>, Vec<u8>)>) -> Result<()> {
        if let Some((c, b)) = &rows {
            for (what, len) in [("counted rows", c.len()), ("scene blocked DOFs", b.len())] {
                if len != self.spheres.len() {
                    return Err(FracasError::scene(
                        what,
                        None,
                        len,
                        format!("one value per sphere ({})", self.spheres.len()),
                    ));
                }
            }
        }
        (self.counted, self.scene_blocked) = rows.unzip();
        self.rebuild_floors();
        Ok(())
    }

    /// Recomputes the largest displacement since the last list build from the current
    /// positions (after positions were set from outside, e.g. ghost updates).
    pub fn refresh_max_displacement(&mut self) {
        let r = self.contacts.reference_positions();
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

    /// DE `k` as a row (state and link counts).
    pub fn row(&self, k: usize) -> DeRow {
        let s = &self.spheres;
        let l = &self.links;
        DeRow {
            id: s.id[k],
            pos: s.pos[k],
            vel: s.vel[k],
            ang_vel: s.ang_vel[k],
            inertia: s.inertia[k],
            radius: s.radius[k],
            mass: s.mass[k],
            material: s.material[k],
            blocked: s.blocked[k],
            link_counts: [l.initial[k], l.broken[k]],
        }
    }

    /// The contacts in force and every store's pairs and rupture logs, in sphere rows.
    pub fn records(&self) -> PairRecords {
        let (contacts, wall_contacts) = self.saved_contacts();
        PairRecords {
            contacts,
            wall_contacts,
            links: self.links.to_records(),
            beams: self.beams.to_records(),
            interfaces: self.interfaces.to_records(),
        }
    }

    /// Takes the rupture logs out of the stores (they log on from empty): a distributed run
    /// keeps those of the pairs its DEs own as its local systems are rebuilt.
    pub fn take_breaks(&mut self) -> PairRecords {
        let mut r = PairRecords::default();
        r.links.breaks = self.links.take_breaks();
        r.beams.breaks = self.beams.take_breaks();
        r.interfaces.breaks = self.interfaces.take_breaks();
        r
    }

    /// A running system from records (a checkpoint, or a rank's part after a decomposition):
    /// the DEs `rows` of `spheres` (sphere rows index them), the stores built from `records`
    /// (checked: rows i < j of DEs whose materials each law joins) with the DEs' link counts,
    /// the lists built and the contacts' history re-attached. With `strict`, saved contacts
    /// between bodies out of the lists' reach are refused; else dropped (as a list rebuild
    /// drops them). The scene parts are validated by the caller.
    #[allow(clippy::too_many_arguments)]
    pub fn from_records(
        materials: Vec<Material>,
        spheres: Spheres,
        link_counts: &[[u32; 2]],
        walls: Vec<Wall>,
        settings: &Settings,
        interface_specs: Vec<InterfaceSpec>,
        records: PairRecords,
        strict: bool,
    ) -> Result<DeSystem> {
        let n = spheres.len() as u32;
        let nw = walls.len() as u32;
        let PairRecords {
            contacts,
            wall_contacts,
            links,
            beams,
            interfaces,
        } = records;
        for (p, _) in &contacts {
            if p[0] >= p[1] || p[1] >= n {
                return Err(FracasError::scene(
                    "saved contact",
                    None,
                    format!("{p:?}"),
                    "a pair i < j of sphere rows",
                ));
            }
        }
        for (p, _) in &wall_contacts {
            if p[0] >= nw || p[1] >= n {
                return Err(FracasError::scene(
                    "saved wall contact",
                    None,
                    format!("{p:?}"),
                    "a (wall, sphere) pair",
                ));
            }
        }
        let sorted = |v: &SavedContacts| v.windows(2).all(|w| w[0].0 < w[1].0);
        if !sorted(&contacts) || !sorted(&wall_contacts) {
            return Err(FracasError::scene(
                "saved contacts",
                None,
                "unsorted or repeated",
                "pairs sorted by (i, j), each once",
            ));
        }
        links.check(&spheres.material, &materials)?;
        beams.check(&spheres.material, &materials)?;
        interfaces.check(&spheres.material, &materials)?;
        let n = n as usize;
        let mut de = DeSystem::new(
            materials,
            spheres,
            walls,
            settings,
            &[],
            interface_specs,
            false,
        );
        de.links = Links::from_records(links.pairs, links.breaks, n);
        de.links.set_counts(link_counts)?;
        de.beams = Bonds::from_records(beams.pairs, beams.breaks, n);
        de.interfaces = Bonds::from_records(interfaces.pairs, interfaces.breaks, n);
        de.rebuild_neighbours();
        let saved = contacts.len() + wall_contacts.len();
        let kept = de.contacts.reattach((contacts, wall_contacts));
        if strict && kept != saved {
            return Err(FracasError::scene(
                "saved contacts",
                None,
                format!("{saved} saved, {kept} between bodies within reach"),
                "contacts only between touching bodies",
            ));
        }
        Ok(de)
    }
}

/// A store's stage: evaluates it, books its energy terms and makes the pairs that broke
/// frictional contacts.
fn bond_stage<S: PairStore>(
    store: &mut S,
    s: &Spheres,
    contacts: &mut Contacts,
    ctx: &StoreCtx,
    broke: &mut Vec<[u32; 2]>,
    e: &mut Energy,
) -> u64 {
    let (be, active) = store.evaluate(s, ctx, broke);
    e.add_bonds(&be);
    contacts.unbond(broke);
    active
}

impl Subsystem for DeSystem {
    fn name(&self) -> &'static str {
        "DEs"
    }

    fn points(&self) -> usize {
        self.spheres.len()
    }

    fn mass(&self) -> f64 {
        self.spheres.mass.iter().sum()
    }

    fn dt_crit(&self) -> f64 {
        DeSystem::dt_crit(self)
    }

    fn formed_dt_crit(&mut self) -> Option<f64> {
        DeSystem::formed_dt_crit(self)
    }

    fn health(&mut self) -> Health {
        self.refresh_neighbours();
        let counted = self.counted.as_deref();
        let (pairs, wall_pairs) = self.contacts.candidate_lists();
        Health {
            dt_crit: self.dt_crit(),
            fastest: health::fastest(&self.spheres, counted),
            deepest: health::deepest(&self.spheres, &self.walls, pairs, wall_pairs, counted),
        }
    }

    fn speed_scale(&self) -> f64 {
        health::speed_scale(&self.spheres, &self.walls, &self.materials)
    }

    fn integrate(&mut self, phase: Phase, ctx: &StepCtx, e: &mut Energy) -> Result<u64> {
        let lf = Leapfrog {
            dt: ctx.dt,
            dt_prev: ctx.dt_prev,
            gravity: self.gravity,
            damping: self.damping,
            track_energy: ctx.track_energy,
        };
        lf.step(
            phase,
            self.spheres.points(&self.force, &self.torque),
            self.contacts.reference_positions(),
            self.counted.as_deref(),
            &mut self.reports,
        );
        if phase != Phase::Predict {
            if let Some((i, field, value)) = self.reports.iter().find_map(|r| r.bad) {
                return Err(FracasError::Numeric {
                    step: ctx.step,
                    time: ctx.time,
                    field: field.to_string(),
                    body: "DE".to_string(),
                    id: self.spheres.id[i],
                    value,
                });
            }
            self.max_disp2 = self.reports.iter().map(|r| r.max_disp2).fold(0.0, f64::max);
        }
        if phase != Phase::Finish {
            for r in &self.reports {
                r.book(e);
            }
        }
        Ok(self.spheres.len() as u64)
    }

    fn end_step(&mut self, ctx: &StepCtx, e: &mut Energy, fwd: &mut [f64; 4]) {
        // the walls' imposed work, trapezoidal: back half here, forward half to the next step;
        // the contacts' forces on the walls work the opposite (pair work)
        for (w, f) in self.walls.iter().zip(&self.contacts.wall_force) {
            let push = |dt: f64| 0.5 * f[w.axis as usize] * w.velocity * dt;
            e.imposed_work -= push(ctx.dt_prev);
            e.pair_work += push(ctx.dt_prev);
            fwd[2] -= push(ctx.dt);
            fwd[3] += push(ctx.dt);
        }
    }

    /// Two pieces: `des` (points at the centres, a vertex cell each; `radius` [m], `velocity`
    /// [m/s], `angular_velocity` [rad/s], `force` [N], `id`, and with concrete `damage`
    /// (broken / initial links), with steel `steel_stress` (the axial stress of the DE's most
    /// stressed beam link, tension positive [Pa])) of the DEs `rows`, and `contacts` (lines
    /// between the centres of the contacts in force whose first DE is in `rows`, over all
    /// DEs; cell field `normal_force` [N]). The fields depend on the materials only, so every
    /// rank of a distributed run writes the same.
    fn output(&self, rows: Option<&[usize]>) -> Vec<Piece> {
        let s = &self.spheres;
        let all: Vec<usize>;
        let rows = match rows {
            Some(r) => r,
            None => {
                all = (0..s.len()).collect();
                &all
            }
        };
        let pick = |a: &[V3]| rows.iter().map(|&i| a[i]).collect::<Vec<V3>>();
        let scalar =
            |f: &dyn Fn(usize) -> f64| Values::Scalar(rows.iter().map(|&i| f(i)).collect());
        let mut fields = vec![
            Field {
                name: "radius",
                values: scalar(&|i| s.radius[i]),
            },
            Field {
                name: "velocity",
                values: Values::Vector(pick(&s.vel)),
            },
            Field {
                name: "angular_velocity",
                values: Values::Vector(pick(&s.ang_vel)),
            },
            Field {
                name: "force",
                values: Values::Vector(pick(&self.force)),
            },
            Field {
                name: "id",
                values: Values::Id(rows.iter().map(|&i| s.id[i]).collect()),
            },
        ];
        let has = |f: fn(&Material) -> bool| self.materials.iter().any(f);
        if has(|m| matches!(m, Material::Concrete(_))) {
            let dmg = self.damage();
            fields.push(Field {
                name: "damage",
                values: scalar(&|i| dmg[i]),
            });
        }
        if !self.contacts.weight.is_empty() {
            // the DE side's bridging weight
            let w = &self.contacts.weight;
            fields.push(Field {
                name: "bridging_weight",
                values: scalar(&|i| w[i]),
            });
        }
        if has(|m| matches!(m, Material::Steel(_))) {
            let mut stress = vec![0.0f64; s.len()];
            let b = &self.beams;
            for (&[i, j], st) in b.pairs.iter().zip(&b.state) {
                for k in [i as usize, j as usize] {
                    if st.stress.abs() > stress[k].abs() {
                        stress[k] = st.stress;
                    }
                }
            }
            fields.push(Field {
                name: "steel_stress",
                values: scalar(&|i| stress[i]),
            });
        }
        let des = Piece {
            series: "des",
            points: pick(&s.pos),
            cells: (0..rows.len() as i64).collect(),
            per_cell: 1,
            cell_type: 1,
            point_fields: fields,
            cell_fields: vec![],
        };
        let mut first = vec![false; s.len()];
        for &i in rows {
            first[i] = true;
        }
        let (sp, _) = self.saved_contacts();
        let mut lines = Vec::with_capacity(2 * sp.len());
        let mut fnorm = Vec::with_capacity(sp.len());
        for ([i, j], h) in sp.iter().filter(|(p, _)| first[p[0] as usize]) {
            let (i, j) = (*i as usize, *j as usize);
            let un = s.radius[i] + s.radius[j] - norm2(sub(s.pos[j], s.pos[i])).sqrt();
            lines.extend([i as i64, j as i64]);
            fnorm.push(h.kn * un.max(0.0));
        }
        let contacts = Piece {
            series: "contacts",
            points: s.pos.clone(),
            cells: lines,
            per_cell: 2,
            cell_type: 3,
            point_fields: vec![],
            cell_fields: vec![Field {
                name: "normal_force",
                values: Values::Scalar(fnorm),
            }],
        };
        vec![des, contacts]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::concrete::ConcreteMat;
    use crate::laws::contact::FrictMat;
    use crate::scene::Scene;

    #[test]
    fn the_tripwire_figure_is_the_full_estimate_on_the_des_that_gained_a_contact() {
        // a bonded concrete cluster, loose grains and a floor, all overlapping at random
        let mut sc = Scene::default();
        let concrete = sc.add_material(ConcreteMat::ordinary(1.3));
        let grain = sc.add_material(FrictMat {
            name: "grain".into(),
            young: 1e8,
            poisson: 0.3,
            friction_angle: 0.5,
            density: 2600.0,
        });
        let mut seed = 3u64;
        let mut rnd = || crate::neighbour::tests::lcg(&mut seed);
        for k in 0..120u64 {
            let p = [0.04 * rnd(), 0.04 * rnd(), 0.004 + 0.03 * rnd()];
            let m = if k % 3 == 0 { grain } else { concrete };
            sc.add_sphere(k, p, 0.004 + 0.002 * rnd(), m);
        }
        sc.walls.push(Wall {
            id: 200,
            axis: 2,
            sense: 1,
            position: 0.0,
            velocity: 0.0,
            material: grain,
        });
        let Scene {
            materials,
            spheres,
            walls,
            settings,
            ..
        } = sc;
        let mut de = DeSystem::new(materials, spheres, walls, &settings, &[], vec![], true);
        assert!(de.links.intact() > 20, "bonds: {}", de.links.intact());
        let ctx = StepCtx {
            step: 0,
            time: 0.0,
            dt: 1e-7,
            dt_prev: 1e-7,
            track_energy: false,
        };
        let mut e = Energy::default();
        use DeStage::*;
        for st in [NeighbourSearch, SphereContacts, WallContacts, CohesiveLinks, Gather] {
            de.run(st, &ctx, &mut e).unwrap();
        }
        let got = de.formed_dt_crit().expect("contacts formed");
        let mut rows = vec![false; de.spheres.len()];
        de.contacts.formed(|i| rows[i as usize] = true);
        let (formed, walls) = (rows.iter().filter(|&&x| x).count(), de.contacts.count().1);
        assert!(formed > 10 && walls > 0, "{formed} DEs, {walls} wall contacts");
        assert_eq!(got.to_bits(), de.dt_crit_of(Some(&rows)).to_bits());
        // the full figure is the smallest over the rows (every DE touches something here or
        // has only its floor)
        assert!(de.dt_crit() <= got);
    }
}
