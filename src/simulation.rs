//! A running simulation: the model built from a validated scene, the pipeline built once from
//! the model's facts, and `step()` that only iterates it. Determinism and the energy accounts
//! are documented where they are made: [`crate::de`] (the fixed-order sums) and
//! [`crate::model`] (the trapezoidal balance).

use crate::contact::ContactSystem;
use crate::core::error::{FracasError, Result};
use crate::coupling::bridging::BridgingZone;
use crate::de::records::PairRecords;
use crate::de::DeSystem;
use crate::fe::FeSystem;
use crate::model::{CheckSchedule, Clock, Model};
use crate::pipeline::Pipeline;
use crate::scene::{DtPolicy, Scene, Settings};
use crate::state::energy::Energy;
use crate::system::Piece;
use std::sync::Arc;
use std::time::Instant;

/// How a simulation is set up beyond its scene.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Time step; overrides the scene's. None: the scene's, else safety·dt_crit [s].
    pub dt: Option<f64>,
    /// Fraction of dt_crit taken when no dt is given and kept by [`DtPolicy::Adapt`];
    /// overrides the scene's (None: the scene's, else 0.5) [-].
    pub dt_safety: Option<f64>,
    /// What a new dt_crit does to dt; overrides the scene's (None: adapt when no dt is
    /// given, stop when one is).
    pub dt_policy: Option<DtPolicy>,
    /// Run even if dt > dt_crit (the guards stay on).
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
            dt_safety: None,
            dt_policy: None,
            allow_unstable: false,
            track_energy: true,
            threads: None,
            create_links: true,
        }
    }
}

/// Per-link constants for [`Simulation::set_link_constants`], each in the order of
/// [`crate::de::links::Links::pairs`] (None keeps the current values).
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

/// Where a resumed run stands (what a checkpoint or a decomposition carries besides the state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunState {
    /// Steps done.
    pub step: u64,
    /// Simulated time [s].
    pub time: f64,
    /// Time step, kept as is (the run that chose it accepted it) [s].
    pub dt: f64,
    /// Critical time step of the run [s].
    pub dt_crit: f64,
    /// The run's energy accounts.
    pub energy: Energy,
    /// Whether the energy terms are accumulated.
    pub track_energy: bool,
    /// When the next stability check comes.
    pub checks: CheckSchedule,
    /// The largest dt/dt_crit of the run's steps so far ([`Clock::worst_ratio`]) [-].
    pub worst_ratio: f64,
}

/// A running simulation.
pub struct Simulation {
    model: Model,
    pipeline: Pipeline,
    pool: Option<Arc<rayon::ThreadPool>>,
    allow_unstable: bool,
    checks_by_caller: bool,
}

impl Simulation {
    /// Validates the scene, builds the model and the pipeline, estimates dt_crit and checks dt
    /// against it.
    pub fn new(scene: Scene, opts: SimOptions) -> Result<Simulation> {
        scene.validate()?;
        if let Some(dt) = opts.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(FracasError::scene("dt", None, dt, "a finite value > 0"));
            }
        }
        let mut scene = scene;
        let st = &mut scene.settings;
        st.dt = opts.dt.or(st.dt);
        st.dt_safety = opts.dt_safety.or(st.dt_safety);
        st.dt_policy = Some(
            opts.dt_policy
                .or(st.dt_policy)
                .unwrap_or(if st.dt.is_some() {
                    DtPolicy::Stop
                } else {
                    DtPolicy::Adapt
                }),
        );
        scene.validate()?;
        let pool = pool(opts.threads)?;
        let Scene {
            materials,
            spheres,
            walls,
            settings,
            beams,
            interfaces,
            fe,
        } = scene;
        let mut fe_sys = FeSystem::new(&fe, settings.gravity)?;
        let build = || {
            DeSystem::new(
                materials,
                spheres,
                walls,
                &settings,
                &beams,
                interfaces,
                opts.create_links,
            )
        };
        let mut de = match &pool {
            Some(p) => p.install(build),
            None => build(),
        };
        let bridges = bridging_zones(&fe, &mut de, &mut fe_sys, true, &settings)?;
        let contact = ContactSystem::new(&fe, &fe_sys)?;
        let fe = fe_sys;
        let clock = Clock {
            step: 0,
            time: 0.0,
            dt: 0.0,
            dt_prev: 0.0,
            dt_crit: f64::INFINITY,
            policy: settings.dt_policy.unwrap_or(DtPolicy::Adapt),
            safety: settings.dt_safety,
            worst_ratio: 0.0,
            checks: CheckSchedule::start(settings.check_interval),
        };
        let mut model = Model {
            de,
            fe,
            contact,
            bridges,
            settings,
            clock,
            energy: Energy::default(),
            track_energy: opts.track_energy,
            speed_scale: 0.0,
            energy_floor: 0.0,
        };
        model.set_guard_scales();
        let dt_crit = model.dt_crit();
        let safety = model.clock.safety();
        let dt = match model.settings.dt {
            Some(dt) => dt,
            None if dt_crit.is_finite() => safety * dt_crit,
            None => {
                return Err(FracasError::scene(
                    "dt",
                    None,
                    "unset",
                    "a time step: nothing in the scene bounds it (no stiffness)",
                ))
            }
        };
        let dt = match model.clock.policy {
            DtPolicy::Stop if dt > dt_crit && !opts.allow_unstable => {
                return Err(FracasError::TimeStep {
                    step: 0,
                    dt,
                    dt_crit,
                })
            }
            // a given dt above the target starts at it
            DtPolicy::Adapt => dt.min(safety * dt_crit),
            _ => dt,
        };
        model.clock.dt = dt;
        model.clock.dt_prev = dt;
        model.clock.dt_crit = dt_crit;
        model.clock.worst_ratio = dt / dt_crit;
        model.settings.dt = Some(dt);
        let pipeline = Pipeline::build(&model.facts());
        log::info!(
            "{} points, dt = {dt:e} s = {:.4} dt_crit (dt_crit = {dt_crit:e} s), {} stages",
            model.points(),
            dt / dt_crit,
            pipeline.stages.len()
        );
        Ok(Simulation {
            pipeline,
            model,
            pool,
            allow_unstable: opts.allow_unstable,
            checks_by_caller: false,
        })
    }

    /// Resumes a run from its parts: the scene as it stands (its bars' pairs are ignored: the
    /// bonds come with their history in `records`), the DEs' link counts, the pair records,
    /// the run's state; `threads` as in [`SimOptions`]; `strict` as in
    /// [`DeSystem::from_records`]. Continues bit-identically where the run that saved them was.
    pub fn resume(
        scene: Scene,
        link_counts: &[[u32; 2]],
        records: PairRecords,
        run: RunState,
        threads: Option<usize>,
        strict: bool,
    ) -> Result<Simulation> {
        let Scene {
            materials,
            spheres,
            walls,
            settings,
            beams: _,
            interfaces,
            fe,
        } = scene;
        let scene = Scene {
            materials,
            spheres,
            walls,
            settings,
            beams: vec![],
            interfaces,
            fe,
        };
        // the values only: the DEs are where the run has pressed them, not a set-up
        scene.validate_values()?;
        if !(run.dt.is_finite() && run.dt > 0.0) {
            return Err(FracasError::scene("dt", None, run.dt, "a finite value > 0"));
        }
        let pool = pool(threads)?;
        let Scene {
            materials,
            spheres,
            walls,
            mut settings,
            interfaces,
            fe,
            ..
        } = scene;
        let mut fe_sys = FeSystem::new(&fe, settings.gravity)?;
        let build = || {
            DeSystem::from_records(
                materials,
                spheres,
                link_counts,
                walls,
                &settings,
                interfaces,
                records,
                strict,
            )
        };
        let mut de = match &pool {
            Some(p) => p.install(build),
            None => build(),
        }?;
        let bridges = bridging_zones(&fe, &mut de, &mut fe_sys, false, &settings)?;
        let contact = ContactSystem::new(&fe, &fe_sys)?;
        let fe = fe_sys;
        settings.dt = Some(run.dt);
        let clock = Clock {
            step: run.step,
            time: run.time,
            dt: run.dt,
            dt_prev: run.dt,
            dt_crit: run.dt_crit,
            policy: settings.dt_policy.unwrap_or(DtPolicy::Stop),
            safety: settings.dt_safety,
            worst_ratio: run.worst_ratio,
            checks: run.checks,
        };
        let mut model = Model {
            de,
            fe,
            contact,
            bridges,
            settings,
            clock,
            energy: run.energy,
            track_energy: run.track_energy,
            speed_scale: 0.0,
            energy_floor: 0.0,
        };
        model.set_guard_scales();
        Ok(Simulation {
            pipeline: Pipeline::build(&model.facts()),
            model,
            pool,
            allow_unstable: false,
            checks_by_caller: false,
        })
    }

    /// Where the run stands (for checkpoints and decompositions).
    pub fn run_state(&self) -> RunState {
        let c = &self.model.clock;
        RunState {
            step: c.step,
            time: c.time,
            dt: c.dt,
            dt_crit: c.dt_crit,
            energy: self.model.energy,
            track_energy: self.model.track_energy,
            checks: c.checks,
            worst_ratio: c.worst_ratio,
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

    /// One step of the pipeline: its forces, then the stability check when one is due
    /// ([`Settings::check_interval`]) or when a contact formed at this step lowered dt_crit
    /// past the policy's limit ([`Model::tripwire`]), then its advance (a distributed run
    /// makes the check over all ranks instead, see [`Simulation::set_checks_by_caller`]).
    pub fn step(&mut self) -> Result<()> {
        self.pipeline.forces(&mut self.model)?;
        if !self.checks_by_caller {
            let t0 = Instant::now();
            let formed = self.model.formed_dt_crit();
            let tripped = self.model.tripwire(formed, self.allow_unstable);
            let checked = tripped || self.model.check_due();
            if checked {
                let h = self.model.health();
                let e = self.model.energy;
                self.model.check(&h, &e, self.allow_unstable, tripped)?;
            }
            self.pipeline
                .count_check(checked, t0.elapsed().as_secs_f64());
        }
        self.pipeline.advance(&mut self.model)
    }

    /// The forces of the coming step (the first half of [`Simulation::step`], for a caller
    /// that makes the checks: a distributed run).
    pub fn forces(&mut self) -> Result<()> {
        self.install(|s| s.pipeline.forces(&mut s.model))
    }

    /// Counts the check of a caller that makes them ([`Pipeline::count_check`]).
    pub fn count_check(&mut self, checked: bool, seconds: f64) {
        self.pipeline.count_check(checked, seconds);
    }

    /// The advance of the step whose forces [`Simulation::forces`] made.
    pub fn advance(&mut self) -> Result<()> {
        self.install(|s| s.pipeline.advance(&mut s.model))
    }

    /// Leaves the stability checks to the caller, which calls [`Simulation::check`] with
    /// the whole run's health and energy between [`Simulation::forces`] and
    /// [`Simulation::advance`] when [`Simulation::check_due`] or when the tripwire on the
    /// smallest [`Simulation::formed_dt_crit`] of the ranks says so (a distributed run).
    pub fn set_checks_by_caller(&mut self) {
        self.checks_by_caller = true;
    }

    /// Whether the coming step has a scheduled stability check.
    pub fn check_due(&self) -> bool {
        self.model.check_due()
    }

    /// The critical time step of the counted DEs that gained a contact at the pending step's
    /// forces (None: none did) [s] ([`Model::formed_dt_crit`]).
    pub fn formed_dt_crit(&mut self) -> Option<f64> {
        self.install(|s| s.model.formed_dt_crit())
    }

    /// Whether `formed` (the whole run's [`Simulation::formed_dt_crit`]) calls for a check
    /// now ([`Model::tripwire`]).
    pub fn tripwire(&mut self, formed: Option<f64>) -> bool {
        self.model.tripwire(formed, self.allow_unstable)
    }

    /// This simulation's health: dt_crit, fastest DE, deepest contact (over its counted rows).
    pub fn health(&mut self) -> crate::system::Health {
        self.install(|s| s.model.health())
    }

    /// The stability check on the health `h` and energy `e` of the whole run (guards, then
    /// the time-step policy; [`crate::model`]); `tripped`: called by the tripwire.
    pub fn check(&mut self, h: &crate::system::Health, e: &Energy, tripped: bool) -> Result<()> {
        self.model.check(h, e, self.allow_unstable, tripped)
    }

    /// Estimates dt_crit of the state as it stands (a run read from a file: `fracas check`,
    /// `run` and `run --restart` then report the same figure for the same file); dt stays.
    pub fn estimate_dt_crit(&mut self) -> f64 {
        self.model.clock.dt_crit = self.model.dt_crit();
        self.model.clock.dt_crit
    }

    /// Lets dt exceed dt_crit under [`DtPolicy::Stop`] (the guards stay on).
    pub fn set_allow_unstable(&mut self, allow: bool) {
        self.allow_unstable = allow;
    }

    /// Sets the scales of the speed and energy guards (the whole run's, for a rank): [m/s], [J].
    pub fn set_guard_scales(&mut self, (speed, energy): (f64, f64)) {
        self.model.speed_scale = speed;
        self.model.energy_floor = energy;
    }

    /// The scales of the speed and energy guards [m/s], [J].
    pub fn guard_scales(&self) -> (f64, f64) {
        (self.model.speed_scale, self.model.energy_floor)
    }

    /// The FE subsystem (nodes, element groups, conditions; empty in a DE-only scene).
    pub fn fe(&self) -> &FeSystem {
        &self.model.fe
    }

    /// The FE subsystem, to change its state (a restored checkpoint, imposed motion).
    pub fn fe_mut(&mut self) -> &mut FeSystem {
        &mut self.model.fe
    }

    /// The DE subsystem (spheres, walls, forces, contacts, bond stores).
    pub fn de(&self) -> &DeSystem {
        &self.model.de
    }

    /// The DE subsystem, to change what may change during a run (imposed motion, broken
    /// links, counted rows).
    pub fn de_mut(&mut self) -> &mut DeSystem {
        &mut self.model.de
    }

    /// The model (subsystems, clock, energy accounts).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The model, to take up a checkpoint's state.
    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }

    /// Breaks the links `indices` (see [`DeSystem::break_links`]).
    pub fn break_links(&mut self, indices: &[usize]) -> Result<usize> {
        self.model.de.break_links(indices)
    }

    /// Replaces the constants of every link, before the first step (e.g. the stiffnesses and
    /// strengths of another code's bonds, or random link strengths). Each given array has one
    /// finite value per link, in link order: kn > 0, ks, tension, cohesion ≥ 0 (the bounds of
    /// the scene's concrete parameters). dt_crit is estimated again; a time step that was not
    /// given (dt = dt_safety·dt_crit) follows it, a given one above it is refused with
    /// [`FracasError::TimeStep`] unless the simulation allows unstable steps. On error nothing
    /// changes. Checkpoints keep the constants (they store every link's).
    pub fn set_link_constants(&mut self, c: LinkConstants) -> Result<()> {
        let m = self.model.de.links().len();
        let fields = [
            ("kn", &c.kn, true),
            ("ks", &c.ks, false),
            ("tension", &c.tension, false),
            ("cohesion", &c.cohesion, false),
        ];
        for (name, v, positive) in fields {
            let Some(v) = v else { continue };
            if !self.model.bridges.is_empty() {
                return Err(FracasError::scene(
                    format!("link {name}"),
                    None,
                    "set in a scene with bridging zones",
                    "link constants set before the zones weigh them (a scene without zones)",
                ));
            }
            if self.model.clock.step > 0 {
                return Err(FracasError::scene(
                    format!("link {name}"),
                    None,
                    format!("set at step {}", self.model.clock.step),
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
        let links = self.model.de.links_mut();
        let old = links.all_params();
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
            let law = links.law(k);
            links.set_params(k, p, law);
        }
        let dt_crit = self.model.dt_crit();
        let clock = &mut self.model.clock;
        let safety = clock.safety();
        let dt = match clock.policy {
            DtPolicy::Adapt if dt_crit.is_finite() => safety * dt_crit,
            _ => clock.dt,
        };
        if dt > dt_crit && !self.allow_unstable {
            let links = self.model.de.links_mut();
            for (k, &p) in old.iter().enumerate() {
                let law = links.law(k);
                links.set_params(k, p, law);
            }
            return Err(FracasError::TimeStep {
                step: 0,
                dt,
                dt_crit,
            });
        }
        clock.dt_crit = dt_crit;
        clock.dt = dt;
        clock.dt_prev = dt;
        clock.worst_ratio = dt / dt_crit;
        self.model.settings.dt = Some(dt);
        log::info!("link constants replaced: dt_crit = {dt_crit:e} s, dt = {dt:e} s");
        Ok(())
    }

    // ---- accessors ----

    /// Time step [s].
    pub fn dt(&self) -> f64 {
        self.model.clock.dt
    }
    /// The speed guard's bound before its tolerance: wave, initial and imposed speeds + |g|·t
    /// [m/s].
    pub fn speed_bound(&self) -> f64 {
        self.model.speed_bound()
    }
    /// The largest dt/dt_crit of the run's steps ([`crate::model::Clock::worst_ratio`]) and
    /// now [-].
    pub fn worst_dt_ratio(&self) -> f64 {
        let c = &self.model.clock;
        c.worst_ratio.max(c.dt / c.dt_crit)
    }
    /// Critical time step at the last estimate (start, restart, stability checks) [s].
    pub fn dt_crit(&self) -> f64 {
        self.model.clock.dt_crit
    }
    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.model.clock.step
    }
    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.model.clock.time
    }
    /// Energy terms (see [`Energy`]); all zero until a step has run or when tracking is off.
    pub fn energy(&self) -> Energy {
        self.model.energy
    }
    /// Whether energies are tracked.
    pub fn tracks_energy(&self) -> bool {
        self.model.track_energy
    }
    /// The pipeline and its counters.
    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }
    /// Settings (dt filled in).
    pub fn settings(&self) -> &Settings {
        &self.model.settings
    }
    /// Output pieces (VTK) of the DEs `rows` (None: all) and of every subsystem.
    pub fn output(&self, rows: Option<&[usize]>) -> Vec<Piece> {
        self.model.output(rows)
    }

    /// The current state as a scene (for checkpoints and export): dt the current one, with
    /// the run's time-step policy.
    pub fn to_scene(&self) -> Scene {
        let de = &self.model.de;
        let mut settings = self.model.settings.clone();
        settings.dt = Some(self.model.clock.dt);
        settings.dt_policy = Some(self.model.clock.policy);
        settings.dt_safety = self.model.clock.safety;
        let mut fe = self.model.fe.desc.clone();
        for (spec, z) in fe.bridges.iter_mut().zip(&self.model.bridges) {
            spec.overlap.clone_from(&z.overlap);
        }
        Scene {
            materials: de.materials().to_vec(),
            spheres: de.scene_spheres(),
            walls: de.walls.clone(),
            settings,
            beams: de.beams().pairs.clone(),
            interfaces: de.interface_specs().to_vec(),
            fe,
        }
    }
}

/// The bridging zones of the scene `fe` between `de` and `fe_sys` (both weighed here; the
/// cohesive links too when `fresh`, a resumed run's links carrying their weights). Damping
/// is refused with a zone ([`crate::coupling::bridging`]), a part may have one zone, and a DE
/// belong to one.
fn bridging_zones(
    fe: &crate::scene::fe::FeScene,
    de: &mut DeSystem,
    fe_sys: &mut FeSystem,
    fresh: bool,
    settings: &crate::scene::Settings,
) -> Result<Vec<BridgingZone>> {
    if fe.bridges.is_empty() {
        return Ok(vec![]);
    }
    if settings.damping != 0.0 {
        return Err(FracasError::scene(
            "settings.damping",
            None,
            settings.damping,
            "0 in a scene with bridging zones (the multipliers' energy booking needs undamped \
             points)",
        ));
    }
    let mut zones: Vec<BridgingZone> = vec![];
    // the zone each DE is tied by
    let mut zone_of: Vec<Option<usize>> = vec![None; de.spheres.len()];
    for (k, b) in fe.bridges.iter().enumerate() {
        if let Some(j) = fe.bridges[..k].iter().position(|o| o.part == b.part) {
            return Err(FracasError::scene(
                format!("fe.bridges[{k}].part"),
                None,
                format!("{:?}, the part of zone {j} too", b.part),
                "one zone per part (one ramp covering both regions)",
            ));
        }
        let z = BridgingZone::new(k, b, de, fe_sys, fresh, settings.gravity)?;
        for &i in &z.des {
            if let Some(j) = zone_of[i as usize].replace(k) {
                return Err(FracasError::scene(
                    format!("fe.bridges[{k}].ramp"),
                    Some(de.spheres.id[i as usize]),
                    format!("a DE in the overlap of zone {j} too"),
                    "zones whose overlaps hold distinct DEs",
                ));
            }
        }
        zones.push(z);
    }
    Ok(zones)
}

/// The simulation's own pool of `threads` threads (None: the ambient rayon pool).
fn pool(threads: Option<usize>) -> Result<Option<Arc<rayon::ThreadPool>>> {
    match threads {
        None => Ok(None),
        Some(0) => Err(FracasError::scene("threads", None, 0, "at least 1")),
        Some(n) => Ok(Some(Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .thread_name(|i| format!("fracas-{i}"))
                .build()
                .map_err(|e| {
                    FracasError::scene("threads", None, n, format!("a pool that can start ({e})"))
                })?,
        ))),
    }
}
