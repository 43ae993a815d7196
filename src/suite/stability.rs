//! The stability suite: hard cases run to the end, each reporting what a blow-up would show —
//! an error (NaN, a guard, the time-step limit), dt/dt_crit after the checks (the policy's
//! limit kept) and before them (what a contact formed between two checks did), the momentum
//! error of
//! a free system, the energy balance (the switching term booked) and the switching term
//! itself, the fastest DE against the speed guard's bound, the fraction of links broken, and
//! for the distributed case whether 2 ranks give the serial run's bits. `fracas stability`
//! prints the table (docs/stability.md holds one, with the command); tests/stability.rs runs
//! the small versions against [`Outcome::failures`]' thresholds. The FE, bridging and contact
//! issues add their hard cases here; the finite elements' are free bars and plates at 0.9 of
//! their critical time step, a stiffness ratio of 100 across a material interface, a bar and a
//! thin tube crushed plastically (the critical time step following the elements: dt/dt_crit is
//! measured at every step of a scene with finite elements, against the current elements), and
//! an element driven to inversion, whose run must stop naming it; the bridging's are a DE bar
//! joined to a T4 bar at 0.9 of the coupled critical time step, elastic and with links
//! breaking in the overlap, and the same above the critical time step, refused naming it; the contact's are balls
//! bouncing on a plate by penalty contact at 0.9 of the critical time step (contacts opening
//! and closing) and a rigid projectile at 500 m/s on a block of DEs by multipliers.

use super::scenes::{
    balls_on_a_plate, big_on_small, bridged_bar, drop_into_box, fe_bar, fe_bimaterial_bar, fe_crushed_bar,
    fe_crushed_tube, fe_inverted_cube, fe_plate, projectile_on_des, rattling_box, Impact,
};
use crate::scene::fe::ElementKind;
use crate::core::error::FracasError;
use crate::parallel::distributed::Distributed;
use crate::parallel::ThreadComm;
use crate::scene::Scene;
use crate::{SimOptions, Simulation};
use std::time::Instant;

/// Momentum error allowed to a free system, relative to its initial momentum [-].
pub const MOMENTUM: f64 = 1e-12;
/// Energy balance error allowed (the switching term booked), relative to the largest term [-].
pub const BALANCE: f64 = 5e-3;

/// The small versions (seconds each, for the tests) or the full ones (the table in docs/).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Size {
    /// 864-DE blocks, a few thousand steps.
    Small,
    /// 4000-DE blocks, up to 10⁵ steps.
    Full,
}

/// One case: a scene, the steps to run, options, and on how many ranks.
pub struct Case {
    /// What the case is.
    pub name: String,
    /// The scene.
    pub scene: Scene,
    /// Steps to run.
    pub steps: u64,
    /// Time-step options (dt safety, policy).
    pub opts: SimOptions,
    /// 1: serial; more: a distributed run on that many ranks (threads of this process),
    /// compared with the serial run bit for bit.
    pub ranks: usize,
    /// Words the error that must stop the run names (a case driven to a failure); None: the
    /// run must reach its end.
    pub stops_with: Option<&'static [&'static str]>,
}

/// What one case gave.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The case's name.
    pub name: String,
    /// DEs of the scene.
    pub des: usize,
    /// Finite-element nodes of the scene.
    pub fe_nodes: usize,
    /// Steps run.
    pub steps: u64,
    /// Simulated time at the end [s].
    pub time: f64,
    /// The error that stopped the run (NaN, guard, time step), if any.
    pub error: Option<String>,
    /// The words that error must name ([`Case::stops_with`]).
    pub stops_with: Option<&'static [&'static str]>,
    /// dt at the end over dt at the start (scenes with finite elements: how far dt followed
    /// the deforming elements) [-].
    pub dt_change: Option<f64>,
    /// Largest dt/dt_crit of the run's steps ([`Simulation::worst_dt_ratio`]) over the
    /// policy's limit (dt_safety when adapting, 1 when stopping; 1: dt sat at its limit) [-].
    pub dt_ratio: f64,
    /// Largest |P − P₀|/|P₀| (systems without walls, gravity or supports) [-].
    pub momentum: Option<f64>,
    /// Largest balance error with the switching booked, relative [-].
    pub balance: f64,
    /// |switching| at the end relative to the largest energy term [-].
    pub switching: f64,
    /// Largest speed over the speed guard's bound (before its tolerance) [-].
    pub speed: f64,
    /// Broken / initial cohesive links at the end (scenes with links).
    pub broken: Option<f64>,
    /// Whether the distributed run gave the serial run's positions and velocities bit for bit.
    pub identical: Option<bool>,
    /// Wall-clock time [s].
    pub seconds: f64,
}

impl Outcome {
    /// The outcome of a case before its first step: `des` DEs, `fe_nodes` FE nodes.
    fn start(
        name: String,
        des: usize,
        fe_nodes: usize,
        stops_with: Option<&'static [&'static str]>,
    ) -> Outcome {
        Outcome {
            name,
            des,
            fe_nodes,
            steps: 0,
            time: 0.0,
            error: None,
            stops_with,
            dt_change: None,
            dt_ratio: 0.0,
            momentum: None,
            balance: 0.0,
            switching: 0.0,
            speed: 0.0,
            broken: None,
            identical: None,
            seconds: 0.0,
        }
    }

    /// The thresholds this outcome misses (empty: it passes): no error, dt within the policy's
    /// limit after every check, momentum
    /// within [`MOMENTUM`], balance within [`BALANCE`], speeds within their bound, the same
    /// bits on 2 ranks.
    pub fn failures(&self) -> Vec<String> {
        let mut out = vec![];
        match (&self.error, self.stops_with) {
            (Some(e), None) => out.push(format!("stopped: {e}")),
            (Some(e), Some(words)) if !words.iter().all(|w| e.contains(w)) => {
                out.push(format!("stopped by \"{e}\", which does not name {words:?}"))
            }
            (None, Some(words)) => out.push(format!("ran to its end: no error naming {words:?}")),
            _ => {}
        }
        // (1e-12: the rounding of dt/dt_crit/safety where dt sits at its limit; a case driven
        // to a failure is judged by its error alone)
        if !(self.dt_ratio <= 1.0 + 1e-12) && self.stops_with.is_none() {
            out.push(format!(
                "dt at {:.3} of its limit at a step",
                self.dt_ratio
            ));
        }
        if let Some(p) = self.momentum.filter(|&p| !(p <= MOMENTUM)) {
            out.push(format!("momentum error {p:.2e} > {MOMENTUM:e}"));
        }
        if !(self.balance <= BALANCE) {
            out.push(format!("balance error {:.2e} > {BALANCE:e}", self.balance));
        }
        if !(self.speed <= 1.0) {
            out.push(format!("speed {:.3} of its bound", self.speed));
        }
        if self.identical == Some(false) {
            out.push("2 ranks differ from the serial run".into());
        }
        out
    }
}

/// The cases of the suite at `size`.
pub fn cases(size: Size) -> Vec<Case> {
    let pick = |small: u64, full: u64| if size == Size::Small { small } else { full };
    let cells = if size == Size::Small { 6 } else { 10 };
    let impact = |speed: f64, steel_young: f64, radius_ratio: f64| Impact {
        cells,
        spread: 0.2,
        speed,
        steel_young,
        radius_ratio,
    };
    let adapting = SimOptions::default();
    let case = |name: String, scene: Scene, steps: u64, opts: SimOptions, ranks: usize| Case {
        name,
        scene,
        steps,
        opts,
        ranks,
        stops_with: None,
    };
    let blocks = pick(2000, 4000);
    // the coupled critical time step of the bridged bar (weighted masses, links, elements)
    let bridged_dt_crit = Simulation::new(bridged_bar(|_| [0.0; 3]), SimOptions::default())
        .map_or(f64::NAN, |s| s.dt_crit());
    // the finite elements' cases: dt = 0.9·dt_crit at the start, kept (the stop policy: a
    // dt_crit that falls below it as the elements deform stops the run)
    let at_limit = SimOptions {
        dt_safety: Some(0.9),
        dt_policy: Some(crate::scene::DtPolicy::Stop),
        ..SimOptions::default()
    };
    // the crushed bars and tube: dt follows dt_crit as the elements shorten
    let crushing = SimOptions {
        dt_safety: Some(0.9),
        ..SimOptions::default()
    };
    vec![
        case(
            "steel sphere (3·R0) into a free concrete block at 50 m/s".into(),
            impact(50.0, 200e9, 3.0).scene().0,
            blocks,
            adapting.clone(),
            1,
        ),
        case(
            "the same at 200 m/s".into(),
            impact(200.0, 200e9, 3.0).scene().0,
            blocks,
            adapting.clone(),
            1,
        ),
        case(
            "steel/concrete stiffness ratio 10 (E 300 GPa), 100 m/s".into(),
            impact(100.0, 300e9, 3.0).scene().0,
            blocks,
            adapting.clone(),
            1,
        ),
        case(
            "steel/concrete stiffness ratio 100 (E 3 TPa), 100 m/s".into(),
            impact(100.0, 3e12, 3.0).scene().0,
            blocks,
            adapting.clone(),
            1,
        ),
        case(
            "radius ratio 10: a 10 mm grain dropped on 1 mm grains, undamped".into(),
            big_on_small(),
            pick(5000, 20000),
            adapting.clone(),
            1,
        ),
        case(
            "dt = 0.9·dt_crit (adapting) while a pour forms its contacts".into(),
            drop_into_box(),
            pick(4000, 20000),
            SimOptions {
                dt_safety: Some(0.9),
                ..SimOptions::default()
            },
            1,
        ),
        case(
            "long undamped run: grains rattling in a closed box".into(),
            rattling_box(),
            pick(20000, 100000),
            adapting.clone(),
            1,
        ),
        case(
            "T4 bar at 0.9·dt_crit (stop policy), free vibration".into(),
            fe_bar(ElementKind::Tet4),
            pick(5000, 100_000),
            at_limit.clone(),
            1,
        ),
        case(
            "T10 bar at 0.9·dt_crit (stop policy), free vibration".into(),
            fe_bar(ElementKind::Tet10),
            pick(5000, 100_000),
            at_limit.clone(),
            1,
        ),
        case(
            "shell4 plate at 0.9·dt_crit (stop policy), free vibration".into(),
            fe_plate(),
            pick(5000, 100_000),
            at_limit.clone(),
            1,
        ),
        case(
            "T4 bar, stiffness ratio 100 across a material interface, 0.9·dt_crit".into(),
            fe_bimaterial_bar(),
            pick(5000, 100_000),
            at_limit,
            1,
        ),
        case(
            "J2 T4 bar crushed at 100 m/s to 60 % of its length, then held (adapting, 0.9)".into(),
            fe_crushed_bar(ElementKind::Tet4, pick(10, 20) as usize),
            pick(2000, 4000),
            crushing.clone(),
            1,
        ),
        case(
            "J2 T10 bar crushed at 100 m/s to 60 % of its length, then held (adapting, 0.9)".into(),
            fe_crushed_bar(ElementKind::Tet10, pick(5, 10) as usize),
            pick(4000, 8000),
            crushing.clone(),
            1,
        ),
        case(
            "J2 shell4 tube (r 30 mm, wall 1 mm) crushed at 235 m/s to 60 %, folding on itself by self-contact, then held (adapting, 0.9)".into(),
            fe_crushed_tube(pick(24, 48) as usize, pick(16, 32) as usize),
            pick(600, 1200),
            crushing.clone(),
            1,
        ),
        case(
            "steel balls bouncing on a shell plate, penalty contact, 0.9·dt_crit (adapting)".into(),
            balls_on_a_plate(),
            pick(20_000, 100_000),
            SimOptions {
                dt_safety: Some(0.9),
                ..SimOptions::default()
            },
            1,
        ),
        case(
            "a rigid projectile at 500 m/s on a DE block, contact by multipliers".into(),
            projectile_on_des(500.0, crate::scene::contact::ContactMethod::Lagrange),
            pick(1500, 3000),
            adapting.clone(),
            1,
        ),
        case(
            "a DE bar bridged into a T4 bar, its end thrown at 0.1 m/s, 0.9·dt_crit (stop policy)".into(),
            bridged_bar(|x| [if x[0] < 0.03 { 0.1 } else { 0.0 }, 0.0, 0.0]),
            pick(5000, 100_000),
            SimOptions {
                dt_safety: Some(0.9),
                dt_policy: Some(crate::scene::DtPolicy::Stop),
                ..SimOptions::default()
            },
            1,
        ),
        case(
            "the bridged bar at 10 m/s: links breaking in the overlap, 0.9·dt_crit (adapting)".into(),
            bridged_bar(|x| [if x[0] < 0.03 { 10.0 } else { 0.0 }, 0.0, 0.0]),
            pick(5000, 100_000),
            crushing,
            1,
        ),
        Case {
            stops_with: Some(&["exceeds the critical time step", "dt/dt_crit"]),
            ..case(
                "the bridged bar at 1.1·dt_crit (stop policy): refused naming the time step".into(),
                bridged_bar(|_| [0.0; 3]),
                10,
                SimOptions {
                    dt: Some(1.1 * bridged_dt_crit),
                    dt_policy: Some(crate::scene::DtPolicy::Stop),
                    ..SimOptions::default()
                },
                1,
            )
        },
        Case {
            stops_with: Some(&["element failure", "element id", "part \"cube\"", "invert"]),
            ..case(
                "a T4 cube crushed through itself at 2 km/s: stops naming the inverted element".into(),
                fe_inverted_cube(),
                10_000,
                SimOptions::default(),
                1,
            )
        },
        case(
            "the 200 m/s impact on 2 ranks".into(),
            impact(200.0, 200e9, 3.0).scene().0,
            blocks,
            adapting,
            2,
        ),
    ]
}

/// Σ m·v over the DEs, the FE nodes and the rigid parts [kg·m/s].
fn momentum(sim: &Simulation) -> [f64; 3] {
    let (s, fe) = (&sim.de().spheres, sim.fe());
    let mut p = [0.0; 3];
    // (a node whose translations are all blocked moves with a support or a rigid body: its
    // momentum is theirs)
    let nodes = (0..fe.pos.len()).filter(|&i| fe.blocked[i] & 7 != 7);
    let points = s.mass.iter().zip(&s.vel).chain(nodes.map(|i| (&fe.mass[i], &fe.vel[i])));
    for (m, v) in points {
        for k in 0..3 {
            p[k] += m * v[k];
        }
    }
    for b in &fe.bodies {
        for k in 0..3 {
            p[k] += b.mass * b.velocity[k];
        }
    }
    p
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Whether the scene conserves momentum: no walls, no gravity, no blocked DOF, no FE
/// condition but initial velocities.
fn free(sc: &Scene) -> bool {
    use crate::scene::fe::FeCondition;
    sc.walls.is_empty()
        && sc.settings.gravity == [0.0; 3]
        && sc.spheres.blocked.iter().all(|&b| b == 0)
        && sc
            .fe
            .conditions
            .iter()
            .all(|c| matches!(c, FeCondition::Initial { .. }))
}

/// What the samples of a run tracked.
struct Track {
    p0: [f64; 3],
    /// The policy's limit on dt/dt_crit (dt_safety when adapting, 1 when stopping).
    limit: f64,
    dt_ratio: f64,
    momentum: f64,
    balance: f64,
    speed: f64,
}

impl Track {
    fn sample(&mut self, sim: &Simulation) {
        self.dt_ratio = self.dt_ratio.max(sim.worst_dt_ratio() / self.limit);
        let dp = momentum(sim);
        let err = norm([0, 1, 2].map(|k| dp[k] - self.p0[k])) / norm(self.p0);
        self.momentum = self.momentum.max(err);
        self.balance = self.balance.max(sim.energy().balance_error());
        let fastest = sim
            .de()
            .spheres
            .vel
            .iter()
            .map(|&v| norm(v))
            .fold(0.0, f64::max);
        self.speed = self.speed.max(fastest / sim.speed_bound());
    }
}

fn broken(sim: &Simulation) -> Option<f64> {
    let l = sim.de().links();
    (l.len() > 0).then(|| 1.0 - l.intact as f64 / l.len() as f64)
}

/// Runs `case` (serially, sampling at every stability check; or on `case.ranks` ranks and
/// serially, comparing the final states).
pub fn run(case: &Case) -> Outcome {
    let start = Instant::now();
    let mut out = Outcome::start(
        case.name.clone(),
        case.scene.spheres.len(),
        case.scene.fe.nodes.len(),
        case.stops_with,
    );
    let opts = SimOptions {
        track_energy: true,
        ..case.opts.clone()
    };
    let serial = match Simulation::new(case.scene.clone(), opts.clone()) {
        Ok(s) => s,
        Err(e) => {
            out.error = Some(e.to_string());
            return out;
        }
    };
    let limit = serial.model().dt_limit();
    let mut track = Track {
        p0: momentum(&serial),
        limit,
        dt_ratio: 0.0,
        momentum: 0.0,
        balance: 0.0,
        speed: 0.0,
    };
    let mut sim = serial;
    // with finite elements, at every step the dt of its advance over the elements' exact
    // dt_crit where it starts (the engine estimates it at its checks and trips on the bound of
    // fe::tripwire between them)
    let with_fe = !case.scene.fe.is_empty();
    let chunk = if with_fe {
        1
    } else {
        case.scene.settings.check_interval.max(1)
    };
    let dt0 = sim.dt();
    let result = if case.ranks > 1 {
        distributed(case, &opts)
    } else {
        Ok(None)
    };
    // the serial run (the reference of a distributed case)
    while out.steps < case.steps && out.error.is_none() {
        let k = chunk.min(case.steps - out.steps);
        // the elements' exact dt_crit at the positions the step advances from
        let crit = if with_fe { sim.model().dt_crit() } else { 0.0 };
        match sim.run(k) {
            Ok(()) => out.steps += k,
            Err(e) => out.error = Some(e.to_string()),
        }
        track.sample(&sim);
        if with_fe && out.error.is_none() {
            // the dt of that advance (the step's check may have changed it)
            track.dt_ratio = track.dt_ratio.max(sim.dt() / crit / limit);
        }
    }
    if with_fe {
        out.dt_change = Some(sim.dt() / dt0);
    }
    out.time = sim.time();
    let mut last = sim;
    match result {
        Ok(Some(d)) => {
            let same = |a: &[[f64; 3]], b: &[[f64; 3]]| {
                a.iter()
                    .flatten()
                    .map(|x| x.to_bits())
                    .eq(b.iter().flatten().map(|x| x.to_bits()))
            };
            let (a, b) = (&d.de().spheres, &last.de().spheres);
            out.identical = Some(same(&a.pos, &b.pos) && same(&a.vel, &b.vel));
            // the distributed run's own figures
            track.sample(&d);
            last = d;
        }
        Ok(None) => {}
        Err(e) => out.error = Some(format!("on {} ranks: {e}", case.ranks)),
    }
    let e = last.energy();
    out.switching = e.switching().abs() / e.scale();
    out.dt_ratio = track.dt_ratio;
    out.momentum = free(&case.scene).then_some(track.momentum);
    out.balance = track.balance;
    out.speed = track.speed;
    out.broken = broken(&last);
    out.seconds = start.elapsed().as_secs_f64();
    out
}

/// `case` on `case.ranks` ranks (threads of this process): the gathered final state (with the
/// run's energy accounts).
fn distributed(case: &Case, opts: &SimOptions) -> Result<Option<Simulation>, FracasError> {
    let handles: Vec<_> = ThreadComm::world(case.ranks)
        .into_iter()
        .map(|comm| {
            let (scene, steps) = (case.scene.clone(), case.steps);
            let opts = SimOptions {
                threads: Some(1),
                ..opts.clone()
            };
            std::thread::spawn(move || -> Result<Option<Simulation>, FracasError> {
                let global = Simulation::new(scene, opts.clone())?;
                let mut d = Distributed::new(&global, comm, opts)?;
                drop(global);
                d.run(steps)?;
                d.gather_simulation()
            })
        })
        .collect();
    let mut gathered = None;
    for h in handles {
        match h.join() {
            Ok(r) => {
                if let Some(s) = r? {
                    gathered = Some(s);
                }
            }
            Err(_) => return Err(FracasError::format("stability suite", "a rank panicked")),
        }
    }
    Ok(gathered)
}

/// The outcomes as a Markdown table (one row per case), with a verdict column.
pub fn table(outcomes: &[Outcome]) -> String {
    let mut t = String::from(
        "| case | DEs | FE nodes | steps | t [s] | stopped by | dt/dt_crit / limit | dt end / start | momentum error | balance error | switching | max speed / bound | links broken | np 2 = np 1 | verdict | s |\n\
         |---|--:|--:|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|---|---|--:|\n",
    );
    let opt = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map_or("—".to_string(), f);
    for o in outcomes {
        let fails = o.failures();
        t += &format!(
            "| {} | {} | {} | {} | {:.3e} | {} | {:.3} | {} | {} | {:.1e} | {:.2e} | {:.3} | {} | {} | {} | {:.1} |\n",
            o.name,
            o.des,
            o.fe_nodes,
            o.steps,
            o.time,
            o.error.as_deref().unwrap_or("—"),
            o.dt_ratio,
            opt(o.dt_change, &|r| format!("{r:.3}")),
            opt(o.momentum, &|p| format!("{p:.1e}")),
            o.balance,
            o.switching,
            o.speed,
            opt(o.broken, &|b| format!("{:.1} %", 100.0 * b)),
            o.identical.map_or("—", |s| if s { "yes" } else { "NO" }),
            if fails.is_empty() {
                "pass".to_string()
            } else {
                format!("FAIL: {}", fails.join("; "))
            },
            o.seconds
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_outcome_past_any_threshold_fails_naming_it() {
        let ok = Outcome {
            name: "x".into(),
            des: 1,
            fe_nodes: 0,
            steps: 1,
            time: 0.0,
            error: None,
            stops_with: None,
            dt_change: None,
            dt_ratio: 1.0,
            momentum: Some(1e-15),
            balance: 1e-14,
            switching: 0.1,
            speed: 0.5,
            broken: None,
            identical: Some(true),
            seconds: 0.0,
        };
        assert!(ok.failures().is_empty());
        let bad: [(&str, fn(&mut Outcome)); 7] = [
            ("stopped", |o| o.error = Some("guard".into())),
            ("of its limit", |o| o.dt_ratio = 1.01),
            ("momentum", |o| o.momentum = Some(2e-12)),
            ("momentum", |o| o.momentum = Some(f64::NAN)),
            ("balance", |o| o.balance = 6e-3),
            ("speed", |o| o.speed = f64::NAN),
            ("2 ranks", |o| o.identical = Some(false)),
        ];
        for (what, f) in bad {
            let mut o = ok.clone();
            f(&mut o);
            let fails = o.failures();
            assert!(
                fails.len() == 1 && fails[0].contains(what),
                "{what}: {fails:?}"
            );
        }
    }

    #[test]
    fn a_case_driven_to_a_failure_passes_only_when_its_error_names_it() {
        let words: &'static [&'static str] = &["element id", "inverted"];
        let o = |error: Option<&str>| Outcome {
            error: error.map(String::from),
            dt_change: Some(1.0),
            dt_ratio: 1.0,
            ..Outcome::start("x".into(), 0, 8, Some(words))
        };
        assert!(o(Some("element failure: tet4 element id 3 of part \"c\" inverted")).failures().is_empty());
        let f = o(Some("NaN in the forces")).failures();
        assert!(f.len() == 1 && f[0].contains("does not name"), "{f:?}");
        let f = o(None).failures();
        assert!(f.len() == 1 && f[0].contains("ran to its end"), "{f:?}");
    }
}
