//! The model: one value per subsystem (the DEs today; the finite elements, bridging zones and
//! pinball sets join as fields of their own), the clock and the energy accounts. A stage of
//! the pipeline borrows the subsystems it needs as disjoint fields (`&mut model.de`, later
//! `&mut model.fe` at once), without `RefCell` or `Rc`; what all subsystems share goes through
//! [`crate::system::Subsystem`].
//!
//! **Energy accounts.** The balance of t_n (kinetic ½·m·v_{n−½}·v_{n+½}, elastic at x_n) takes
//! the work of every force F_n (gravity, damping, supports, pairs) in the leapfrog's quadrature,
//! ½·F_n·(v_{n−½} + v_{n+½})·h_n with h_n = ½·(dt_{n−1} + dt_n) (the trapezoidal rule
//! ½·(F_{n−1} + F_n)·(x_n − x_{n−1}) while dt stays): the back half ½·F_n·v_{n−½}·h_n of this
//! step's forces and the forward half of the last step's (carried); this step's forward half
//! waits for the next balance. The kinetic energy changes by exactly these works. The back
//! halves of the first step (x_{−1} → x_0) are part of the initial state. The balance then reads kinetic + elastic +
//! friction + fracture + plastic + hourglass + contact + damping − gravity work − imposed work − switching =
//! constant, to round-off ([`crate::state::energy::Energy`]).

mod stability;
pub use stability::CheckSchedule;

use crate::contact::{ContactFacts, ContactSystem};
use crate::coupling::bridging::BridgingZone;
use crate::de::{DeFacts, DeSystem};
use crate::fe::{FeFacts, FeSystem};
use crate::scene::{DtPolicy, Settings};
use crate::state::energy::Energy;
use crate::system::{Health, Piece, StepCtx, Subsystem};

/// Where a run is in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// Steps done.
    pub step: u64,
    /// Simulated time [s].
    pub time: f64,
    /// Time step of the coming step [s].
    pub dt: f64,
    /// Time step of the last step made (= dt unless a stability check just changed it) [s].
    pub dt_prev: f64,
    /// Critical time step at the last estimate (the smallest of the subsystems') [s].
    pub dt_crit: f64,
    /// What a new estimate of dt_crit does to dt.
    pub policy: DtPolicy,
    /// The fraction of dt_crit the user gave (None: 0.5, see [`Clock::safety`]).
    pub safety: Option<f64>,
    /// The largest dt/dt_crit of the run's steps: at the start, at every stability check (the
    /// dt of the coming step, and the dt in use up to a scheduled check) and at every tripwire
    /// that did not call one ([`Model::tripwire`]) [-].
    pub worst_ratio: f64,
    /// When the next stability check comes ([`CheckSchedule`]).
    pub checks: CheckSchedule,
}

impl Clock {
    /// The fraction of dt_crit taken when no dt is given, and the target of
    /// [`DtPolicy::Adapt`]: as given, else 0.5 [-].
    pub fn safety(&self) -> f64 {
        self.safety.unwrap_or(0.5)
    }
}

/// What the pipeline is built from (evaluated once, by `crate::pipeline::Pipeline::build`).
#[derive(Debug, Clone, Copy, Default)]
pub struct ModelFacts {
    /// The DE subsystem's facts.
    pub de: DeFacts,
    /// The FE subsystem's facts.
    pub fe: FeFacts,
    /// The contact's facts.
    pub contact: ContactFacts,
    /// Velocity corrections between predict and finish (bridging zones).
    pub velocity_corrections: usize,
}

/// Subsystems, clock and energy accounts of a run.
#[derive(Debug)]
pub struct Model {
    /// The discrete elements.
    pub de: DeSystem,
    /// The finite elements (empty in a DE-only scene).
    pub fe: FeSystem,
    /// Contact between the DEs and the FE surfaces (empty without).
    pub contact: ContactSystem,
    /// Bridging zones between the DEs and FE parts.
    pub bridges: Vec<BridgingZone>,
    /// Scene-wide settings (dt filled in).
    pub settings: Settings,
    /// Step, time, dt.
    pub clock: Clock,
    /// The run's energy accounts.
    pub energy: Energy,
    /// Whether the energy terms are accumulated.
    pub track_energy: bool,
    /// The speed that bounds the points' motion before the guard's factor and the
    /// gravity term (see [`crate::scene::Guards::speed`]) [m/s].
    pub speed_scale: f64,
    /// The smallest energy scale of the energy guard: 1e-12·½·M·speed_scale² (M the points'
    /// mass) [J].
    pub energy_floor: f64,
}

impl Model {
    /// What the pipeline is built from, as the model stands.
    pub fn facts(&self) -> ModelFacts {
        ModelFacts {
            de: self.de.facts(),
            fe: self.fe.facts(),
            contact: self.contact.facts(),
            velocity_corrections: self.bridges.len(),
        }
    }

    /// Every subsystem, through the shared contract (the one list of them).
    pub fn subsystems(&self) -> [&dyn Subsystem; 2] {
        [&self.de, &self.fe]
    }

    /// See [`Model::subsystems`].
    pub fn subsystems_mut(&mut self) -> [&mut dyn Subsystem; 2] {
        [&mut self.de, &mut self.fe]
    }

    /// The smallest critical time step of the subsystems and of the contact's penalty springs [s].
    pub fn dt_crit(&self) -> f64 {
        self.subsystems()
            .iter()
            .map(|s| s.dt_crit())
            .fold(self.contact.dt_crit(&self.de.spheres, &self.fe), f64::min)
    }

    /// The smallest of the subsystems' [`Subsystem::formed_dt_crit`] and the contact's springs
    /// that formed (None: no stiffness rose at this step's force stages) [s].
    pub fn formed_dt_crit(&mut self) -> Option<f64> {
        let contact = self.contact.formed_dt_crit(&self.de.spheres, &self.fe);
        self.subsystems_mut()
            .into_iter()
            .filter_map(|s| s.formed_dt_crit())
            .chain(contact)
            .reduce(f64::min)
    }

    /// The worst of the subsystems' health reports (the contact's springs in dt_crit).
    pub fn health(&mut self) -> Health {
        let mut h = self
            .subsystems_mut()
            .into_iter()
            .map(|s| s.health())
            .fold(Health::default(), Health::worse);
        h.dt_crit = h
            .dt_crit
            .min(self.contact.dt_crit(&self.de.spheres, &self.fe));
        h
    }

    /// The fastest wave, current and imposed speed of the subsystems [m/s].
    pub fn speed_scale_now(&self) -> f64 {
        self.subsystems()
            .iter()
            .map(|s| s.speed_scale())
            .fold(0.0, f64::max)
    }

    /// Sets the guards' scales from the subsystems as they stand.
    pub fn set_guard_scales(&mut self) {
        self.speed_scale = self.speed_scale_now();
        let mass: f64 = self.subsystems().iter().map(|s| s.mass()).sum();
        self.energy_floor = 1e-12 * 0.5 * mass * self.speed_scale.powi(2);
    }

    /// Points moved by all subsystems (DEs, FE nodes).
    pub fn points(&self) -> usize {
        self.subsystems().iter().map(|s| s.points()).sum()
    }

    /// What every stage of the coming step reads.
    pub fn ctx(&self) -> StepCtx {
        StepCtx {
            step: self.clock.step,
            time: self.clock.time,
            dt: self.clock.dt,
            dt_prev: self.clock.dt_prev,
            track_energy: self.track_energy,
        }
    }

    /// Books one step's terms `e` (its `carried` field holds the step's forward halves) in the
    /// run's accounts, trapezoidally (module doc).
    pub fn account(&mut self, ctx: &StepCtx, e: &Energy) {
        let mut en = self.energy;
        en.kinetic_trans = e.kinetic_trans;
        en.kinetic_rot = e.kinetic_rot;
        en.elastic = e.elastic;
        en.friction += e.friction;
        en.fracture += e.fracture;
        en.plastic += e.plastic;
        en.contact += e.contact;
        en.hourglass = e.hourglass;
        en.gravity_work += e.gravity_work + en.carried[0];
        en.damping += e.damping + en.carried[1];
        en.imposed_work += e.imposed_work + en.carried[2];
        en.pair_work += e.pair_work + en.carried[3];
        let mut next = e.carried;
        for s in self.subsystems_mut() {
            s.end_step(ctx, &mut en, &mut next);
        }
        if !en.started {
            en.initial = en.invariant();
            en.pair_initial = en.pair_account();
            en.started = true;
        }
        en.carried = next;
        self.energy = en;
    }

    /// Output pieces of every subsystem (`rows`: the DEs to write, None: all).
    pub fn output(&self, rows: Option<&[usize]>) -> Vec<Piece> {
        self.subsystems()
            .iter()
            .flat_map(|s| s.output(rows))
            .collect()
    }
}
