//! The finite-element subsystem: explicit elements where the structure stays elastic or deforms
//! without fragmenting (tetrahedra T4 and T10, Belytschko–Lin–Tsay and C0-triangle shells,
//! elastic and J2 materials), with the DEs' time loop, energy balance, files and determinism.
//!
//! - an element type implements [`element::Solid`] or [`element::Shell`] (`fe/element/`);
//! - a material is a [`crate::laws::solid::SolidMat`] (stress update at one integration point);
//! - elements are stored in groups of one part (element type, material, properties), the
//!   kernel chosen once per group (OpenRadioss' element groups, [`group`]); every element
//!   writes its nodal forces to its own slots, summed per node in element order by the
//!   fixed-order gather ([`crate::core::incidence`]) after the applied loads of the node; so
//!   the FE forces have the same bits whatever the thread count;
//! - the nodes are points for the shared integrator ([`crate::integrate`]), with rotations when
//!   the scene has shells (the rotations of solid-only nodes are blocked);
//! - conditions on node sets: fixed DOFs, imposed velocities v(t) (set at t_n + ½dt on blocked
//!   DOFs; the kinetic energy they give the nodes is imposed work), initial velocities, nodal
//!   loads and pressure on shells (applied loads: their work is taken from the pair work, in
//!   the integrator's quadrature, and booked as external work with the supports').
//!
//! **Energy.** Kinetic energy and the works of gravity and of the supports come from the
//! integrator as for the DEs; the elements give the elastic energy ∫½σ:C⁻¹:σ dV at t_n, the
//! plastic work and the shells' hourglass energy (an element that erodes — all its points past
//! the erosion strain — keeps its mass on the nodes, and the elastic energy it held is booked
//! as fracture); the work of the internal forces on the nodes
//! is pair work, so that the switching term measures the time discretisation of the elements
//! as it does for the pairs ([`crate::state::energy::Energy`]).

pub mod element;
pub mod group;
pub mod rigid;
pub mod tripwire;

use crate::core::error::{FracasError, Result};
use crate::core::incidence::{gather, ForceSource, Incidence};
use crate::core::lanes::Lanes;
use crate::core::vec3::{add, cross, norm2, scale, sub, V3};
use crate::integrate::{ChunkReport, Leapfrog};
use crate::scene::fe::{ElementKind, FeCondition, FeScene, History};
use crate::state::energy::Energy;
use crate::state::kinematics::{Points, Rotations, DOF_X};
use crate::system::{Fastest, Field, Health, Phase, Piece, StepCtx, Subsystem, Values};
use element::Work;
use group::Group;
use rigid::{RigidBody, RigidState};

/// Rotational DOFs rx, ry, rz.
const DOF_ROT: u8 = 0b11_1000;

/// The FE subsystem's force stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeStage {
    /// Internal forces of every element group, and the applied loads of the step.
    Elements,
    /// Sums every node's loads and element slots in a fixed order.
    Gather,
}

impl FeStage {
    /// Name in reports and in Python.
    pub fn name(self) -> &'static str {
        match self {
            FeStage::Elements => "finite elements",
            FeStage::Gather => "fe gather",
        }
    }
}

/// What the pipeline's rules read of the FE subsystem.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FeFacts {
    /// Elements.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
}

/// An imposed velocity on DOFs of a node.
#[derive(Debug, Clone, PartialEq)]
struct Imposed {
    node: u32,
    dofs: u8,
    velocity: V3,
    history: usize,
}

/// A nodal load.
#[derive(Debug, Clone, PartialEq)]
struct Load {
    node: u32,
    force: V3,
    moment: V3,
    history: usize,
}

/// A pressure on a shell group.
#[derive(Debug, Clone, PartialEq)]
struct Pressure {
    group: usize,
    pressure: f64,
    history: usize,
}

/// Element slots and the per-node loads, as a force source of the gather.
#[derive(Debug, Clone, Default)]
struct Slots {
    /// Node → force slots (global slot index), in group then element order.
    inc: Incidence,
    /// Forces, one per element node [N].
    forces: Vec<V3>,
    /// Moments, one per element node (shells; zero elsewhere) [N·m].
    moments: Vec<V3>,
    /// Applied loads per node at this step (empty when none) [N].
    loads: Vec<V3>,
    /// Applied moments per node at this step (empty when none) [N·m].
    load_moments: Vec<V3>,
    /// Whether the scene has shells (moments to sum).
    shells: bool,
}

impl ForceSource for Slots {
    fn active(&self) -> bool {
        !self.forces.is_empty() || !self.loads.is_empty()
    }

    #[inline(always)]
    fn add_forces<T: Lanes>(&self, i: usize, f: &mut V3, t: &mut V3) {
        if let Some(l) = self.loads.get(i) {
            for c in 0..3 {
                f[c] += l[c];
            }
        }
        if let Some(m) = self.load_moments.get(i) {
            for c in 0..3 {
                t[c] += m[c];
            }
        }
        for &s in self.inc.row(i) {
            let s = s as usize;
            let g = self.forces[s];
            for c in 0..3 {
                f[c] += g[c];
            }
            if self.shells {
                let m = self.moments[s];
                for c in 0..3 {
                    t[c] += m[c];
                }
            }
        }
    }
}

/// The finite elements of a run: nodes, element groups, conditions.
#[derive(Debug, Clone, Default)]
pub struct FeSystem {
    /// Node positions [m].
    pub pos: Vec<V3>,
    /// Node positions at t = 0 [m].
    pub pos0: Vec<V3>,
    /// Node velocities (half a step back) [m/s].
    pub vel: Vec<V3>,
    /// Node angular velocities (shell nodes) [rad/s].
    pub ang_vel: Vec<V3>,
    /// Lumped masses [kg].
    pub mass: Vec<f64>,
    /// Lumped rotary inertias (isotropic; 1 where rotations are blocked) [kg·m²].
    pub inertia: Vec<V3>,
    /// Blocked DOFs, bits x, y, z, rx, ry, rz.
    pub blocked: Vec<u8>,
    /// Forces of the last gather [N].
    pub force: Vec<V3>,
    /// Torques of the last gather [N·m].
    pub torque: Vec<V3>,
    /// Node ids.
    pub node_ids: Vec<u64>,
    /// Element groups, one per part.
    pub groups: Vec<Group>,
    slots: Slots,
    histories: Vec<History>,
    imposed: Vec<Imposed>,
    loads: Vec<Load>,
    pressures: Vec<Pressure>,
    /// Nodes that carry loads, increasing.
    loaded: Vec<u32>,
    /// Whether a load has a moment.
    moments: bool,
    gravity: V3,
    rotations: bool,
    reports: Vec<ChunkReport>,
    /// The step's element terms (of the last force stage).
    work: Work,
    /// Hourglass energy dissipated by the viscous form so far [J].
    pub hourglass_dissipated: f64,
    /// Elements eroded so far.
    pub eroded: u64,
    /// The elastic energy of the elements eroded at the last force stage (booked as
    /// fracture: the energy erosion takes out of the balance) [J].
    removed: f64,
    /// The fastest speed a condition imposes [m/s].
    imposed_speed: f64,
    /// The description the subsystem was built from (nodes at t = 0).
    pub desc: FeScene,
    /// Rigid parts.
    pub bodies: Vec<RigidBody>,
    /// The configuration of the last critical-time-step estimate ([`tripwire`]).
    anchor: tripwire::Anchor,
    /// Scratch of the tripwire: the nodes' displacements since the anchor [m].
    moved: Vec<V3>,
    /// The elements' critical time step at t = 0 (the reference of [`COLLAPSE`]) [s].
    pub dt_crit0: f64,
}

/// An element whose critical time step falls below this fraction of the elements' at t = 0
/// is collapsing (flattened towards inversion: its time step, with the adapting policy's,
/// would shrink geometrically and the run never end): the check stops the run naming it,
/// as explicit codes' minimum time step does (LS-DYNA's TSMIN, OpenRadioss' /DT … /STOP).
pub const COLLAPSE: f64 = 1e-3;

/// The state of the FE subsystem that a checkpoint or a migration carries (the rest follows
/// from the description).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeState {
    /// Node positions [m].
    pub pos: Vec<V3>,
    /// Node velocities [m/s].
    pub vel: Vec<V3>,
    /// Node angular velocities [rad/s].
    pub ang_vel: Vec<V3>,
    /// Per group: the integration points' states.
    pub points: Vec<Vec<crate::laws::solid::PointState>>,
    /// Per group: the shell states.
    pub shells: Vec<Vec<element::ShellState>>,
    /// Per group: the eroded flags.
    pub eroded: Vec<Vec<bool>>,
    /// Hourglass energy dissipated so far [J].
    pub hourglass_dissipated: f64,
    /// Elements eroded so far.
    pub eroded_count: u64,
    /// The rigid bodies.
    #[serde(default)]
    pub rigid: Vec<RigidState>,
    /// The time-step tripwire's anchor ([`tripwire`]).
    pub anchor: tripwire::Anchor,
}

impl FeSystem {
    /// The subsystem of `fe` (validated values) with gravity `gravity`; each element's
    /// geometry is checked here (an inverted or degenerate element is an error naming its
    /// part and id), the lumped masses assembled and the conditions applied.
    pub fn new(fe: &FeScene, gravity: V3) -> Result<FeSystem> {
        let n = fe.nodes.len();
        let mut s = FeSystem {
            pos: fe.nodes.clone(),
            pos0: fe.nodes.clone(),
            vel: vec![[0.0; 3]; n],
            ang_vel: vec![[0.0; 3]; n],
            mass: vec![0.0; n],
            inertia: vec![[1.0; 3]; n],
            blocked: vec![DOF_ROT; n],
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            node_ids: (0..n).map(|i| fe.node_id(i)).collect(),
            gravity,
            desc: fe.clone(),
            ..FeSystem::default()
        };
        if fe.is_empty() {
            return Ok(FeSystem {
                desc: fe.clone(),
                ..FeSystem::default()
            });
        }
        let mut slot0 = 0;
        for (k, p) in fe.parts.iter().enumerate() {
            let g = Group::new(p, k, slot0);
            for e in 0..g.len() {
                g.check(e, &s.pos).map_err(|why| {
                    FracasError::scene(
                        format!("part {:?}.element", p.name),
                        Some(g.ids[e]),
                        format!("a {} element", p.kind.name()),
                        format!("a valid element, not one {why}"),
                    )
                })?;
            }
            slot0 += g.slots();
            s.groups.push(g);
        }
        let mut mass = vec![0.0; n];
        let mut inertia = vec![0.0; n];
        for g in &s.groups {
            g.add_masses(&s.pos, &mut mass, &mut inertia);
            if g.kind.is_shell() {
                s.rotations = true;
                for &i in &g.conn {
                    s.blocked[i as usize] &= !DOF_ROT;
                }
            }
        }
        for i in 0..n {
            if mass[i] > 0.0 {
                s.mass[i] = mass[i];
            } else {
                // a node of no element: held, with a unit mass so that nothing divides by 0
                s.mass[i] = 1.0;
                s.blocked[i] = crate::state::kinematics::DOF_ALL;
            }
            if inertia[i] > 0.0 {
                s.inertia[i] = [inertia[i]; 3];
            }
        }
        s.make_bodies(fe)?;
        s.slots = Slots {
            forces: vec![[0.0; 3]; slot0],
            moments: if s.rotations {
                vec![[0.0; 3]; slot0]
            } else {
                vec![]
            },
            shells: s.rotations,
            ..Slots::default()
        };
        let groups = &s.groups;
        s.slots.inc.build(n, |f| {
            for g in groups {
                for (a, &i) in g.conn.iter().enumerate() {
                    f(i, (g.slot0 + a) as u32);
                }
            }
        });
        s.apply_conditions(fe)?;
        s.dt_crit0 = s.critical().0;
        s.anchor = tripwire::Anchor {
            dt_crit: s.dt_crit0,
            pos: s.pos.clone(),
        };
        Ok(s)
    }

    /// The nodes as points to integrate or correct.
    pub fn points(&mut self) -> Points<'_> {
        Points {
            pos: &mut self.pos,
            vel: &mut self.vel,
            mass: &self.mass,
            blocked: &self.blocked,
            force: &self.force,
            rot: self.rotations.then_some(Rotations {
                ang_vel: &mut self.ang_vel,
                inertia: &self.inertia,
                torque: &self.torque,
            }),
        }
    }

    /// Scales group `g`'s element forces and energies by `elements` (one weight per element)
    /// and the lumped masses and rotary inertias of the nodes in `nodes` (index, weight) by
    /// theirs: a bridging zone's weighted energy on the FE side. The elements' critical time
    /// steps take the factor √(min over the nodes of w_node / w_element), the frequency of
    /// a weighted element on its lightest node.
    pub fn weigh(&mut self, g: usize, elements: Vec<f64>, nodes: &[(usize, f64)]) {
        for &(i, w) in nodes {
            self.mass[i] *= w;
            let j = self.inertia[i];
            self.inertia[i] = [w * j[0], w * j[1], w * j[2]];
        }
        let grp = &mut self.groups[g];
        let k = grp.kind.nodes();
        let mut wn = vec![1.0; self.pos.len()];
        for &(i, w) in nodes {
            wn[i] = w;
        }
        grp.dt_factor = grp
            .conn
            .chunks_exact(k)
            .zip(&elements)
            .map(|(c, &we)| {
                let lightest = c.iter().map(|&i| wn[i as usize]).fold(1.0, f64::min);
                (lightest / we).min(1.0).sqrt()
            })
            .collect();
        grp.weight = elements;
        self.dt_crit0 = self.critical().0;
        self.anchor.dt_crit = self.dt_crit0;
    }

    /// The rigid bodies of the rigid parts; their nodes' masses go to the bodies, their DOFs
    /// are blocked (the bodies set their velocities). A node of a rigid part may belong to no
    /// other part.
    fn make_bodies(&mut self, fe: &FeScene) -> Result<()> {
        let mut owner = vec![usize::MAX; self.pos.len()];
        for (k, p) in fe.parts.iter().enumerate() {
            for &i in &p.connectivity {
                let o = &mut owner[i as usize];
                let rigid = |j: usize| fe.parts[j].rigid.is_some();
                if *o != usize::MAX && *o != k && (rigid(*o) || rigid(k)) {
                    return Err(FracasError::scene(
                        format!("part {:?}.connectivity", p.name),
                        Some(self.node_ids[i as usize]),
                        format!("a node of part {:?} too", fe.parts[*o].name),
                        "rigid parts sharing no node with other parts",
                    ));
                }
                *o = k;
            }
        }
        for p in &fe.parts {
            let Some(spec) = &p.rigid else { continue };
            let mut nodes = p.connectivity.clone();
            nodes.sort_unstable();
            nodes.dedup();
            let b = RigidBody::new(&p.name, nodes, &self.pos, &self.mass, spec).ok_or_else(|| {
                FracasError::scene(
                    format!("part {:?}.rigid", p.name),
                    None,
                    "a body without positive mass or positive-definite inertia",
                    "given mass and inertia > 0, or elements that give them",
                )
            })?;
            for &i in &b.nodes {
                let i = i as usize;
                self.mass[i] = 0.0;
                self.blocked[i] = crate::state::kinematics::DOF_ALL;
                self.vel[i] = add(b.velocity, cross(b.angular_velocity, sub(self.pos[i], b.centre)));
            }
            self.imposed_speed = self.imposed_speed.max(norm2(b.velocity).sqrt());
            self.bodies.push(b);
        }
        Ok(())
    }

    fn apply_conditions(&mut self, fe: &FeScene) -> Result<()> {
        let history = |h: &History, hs: &mut Vec<History>| {
            hs.push(h.clone());
            hs.len() - 1
        };
        let mut hs = vec![];
        for c in &fe.conditions {
            match c {
                FeCondition::Fix { set, dofs } => {
                    for &i in &fe.set(set, "fix.set")?.nodes {
                        self.blocked[i as usize] |= dofs;
                        for k in 0..3 {
                            if dofs & (DOF_X << k) != 0 {
                                self.vel[i as usize][k] = 0.0;
                            }
                            if dofs & (DOF_X << (k + 3)) != 0 {
                                self.ang_vel[i as usize][k] = 0.0;
                            }
                        }
                    }
                }
                FeCondition::Velocity {
                    set,
                    dofs,
                    velocity,
                    history: h,
                } => {
                    let k = history(h, &mut hs);
                    let top = h.factor.iter().fold(1.0f64, |a, f| a.max(f.abs()));
                    self.imposed_speed = self.imposed_speed.max(norm2(*velocity).sqrt() * top);
                    for &i in &fe.set(set, "velocity.set")?.nodes {
                        self.blocked[i as usize] |= dofs;
                        self.imposed.push(Imposed {
                            node: i,
                            dofs: *dofs,
                            velocity: *velocity,
                            history: k,
                        });
                    }
                }
                FeCondition::Initial { set, velocity } => {
                    self.imposed_speed = self.imposed_speed.max(norm2(*velocity).sqrt());
                    for &i in &fe.set(set, "initial.set")?.nodes {
                        self.vel[i as usize] = *velocity;
                    }
                }
                FeCondition::Load {
                    set,
                    force,
                    moment,
                    history: h,
                } => {
                    let k = history(h, &mut hs);
                    for &i in &fe.set(set, "load.set")?.nodes {
                        self.loads.push(Load {
                            node: i,
                            force: *force,
                            moment: *moment,
                            history: k,
                        });
                    }
                    self.moments |= *moment != [0.0; 3];
                }
                FeCondition::Pressure {
                    part,
                    pressure,
                    history: h,
                } => {
                    let k = history(h, &mut hs);
                    let group = self.groups.iter().position(|g| &g.name == part).ok_or_else(
                        || FracasError::scene("pressure.part", None, part, "a shell part"),
                    )?;
                    self.pressures.push(Pressure {
                        group,
                        pressure: *pressure,
                        history: k,
                    });
                }
            }
        }
        self.histories = hs;
        let mut loaded: Vec<u32> = self.loads.iter().map(|l| l.node).collect();
        for p in &self.pressures {
            loaded.extend_from_slice(&self.groups[p.group].conn);
        }
        loaded.sort_unstable();
        loaded.dedup();
        self.loaded = loaded;
        Ok(())
    }

    /// The state to save ([`FeSystem::restore`] sets it back).
    pub fn state(&self) -> FeState {
        FeState {
            pos: self.pos.clone(),
            vel: self.vel.clone(),
            ang_vel: self.ang_vel.clone(),
            points: self.groups.iter().map(|g| g.pts.clone()).collect(),
            shells: self.groups.iter().map(|g| g.shell.clone()).collect(),
            eroded: self.groups.iter().map(|g| g.eroded.clone()).collect(),
            hourglass_dissipated: self.hourglass_dissipated,
            eroded_count: self.eroded,
            rigid: self.bodies.iter().map(|b| b.state()).collect(),
            anchor: self.anchor.clone(),
        }
    }

    /// Sets a saved state back (the subsystem built from the same description); a state of
    /// another description is an error.
    pub fn restore(&mut self, st: FeState) -> Result<()> {
        let n = self.pos.len();
        let fits = st.pos.len() == n
            && st.vel.len() == n
            && st.ang_vel.len() == n
            && st.points.len() == self.groups.len()
            && st.shells.len() == self.groups.len()
            && st.eroded.len() == self.groups.len()
            && st.rigid.len() == self.bodies.len()
            && st.anchor.pos.len() == n
            && self.groups.iter().enumerate().all(|(k, g)| {
                st.points[k].len() == g.pts.len()
                    && st.shells[k].len() == g.shell.len()
                    && st.eroded[k].len() == g.eroded.len()
            });
        if !fits {
            return Err(FracasError::format(
                "fe_state",
                "the saved FE state does not match the scene's finite elements",
            ));
        }
        self.pos = st.pos;
        self.vel = st.vel;
        self.ang_vel = st.ang_vel;
        for (k, g) in self.groups.iter_mut().enumerate() {
            g.pts = st.points[k].clone();
            g.shell = st.shells[k].clone();
            g.eroded = st.eroded[k].clone();
        }
        self.hourglass_dissipated = st.hourglass_dissipated;
        self.eroded = st.eroded_count;
        for (b, r) in self.bodies.iter_mut().zip(&st.rigid) {
            b.restore(r);
        }
        self.anchor = st.anchor;
        Ok(())
    }

    /// What the pipeline's rules read.
    pub fn facts(&self) -> FeFacts {
        FeFacts {
            elements: self.groups.iter().map(|g| g.len()).sum(),
            nodes: self.pos.len(),
        }
    }

    /// The error of an element collapsing ([`COLLAPSE`]) at step `step`, time `time`, when
    /// the run's critical time step `dt_crit` is below the fraction (None: none is).
    pub fn collapsing(&self, dt_crit: f64, step: u64, time: f64) -> Option<FracasError> {
        let limit = COLLAPSE * self.dt_crit0;
        if !(dt_crit < limit) {
            return None;
        }
        let (dt, Some((part, element))) = self.critical() else {
            return None;
        };
        let g = self.groups.iter().find(|g| g.name == part)?;
        (dt < limit).then(|| FracasError::Element {
            step,
            time,
            part,
            kind: g.kind.name().to_string(),
            element,
            reason: format!(
                "collapsing, about to invert: its critical time step {dt:e} s is below {COLLAPSE:e} of the elements' at t = 0 ({:e} s)",
                self.dt_crit0
            ),
        })
    }

    /// Runs one force stage.
    pub fn run(&mut self, stage: FeStage, ctx: &StepCtx) -> Result<u64> {
        match stage {
            FeStage::Elements => self.element_forces(ctx),
            FeStage::Gather => Ok(gather(&(&self.slots,), &mut self.force, &mut self.torque)),
        }
    }

    fn element_forces(&mut self, ctx: &StepCtx) -> Result<u64> {
        // the increments span the last step (t_{n−1} → t_n); none before the first
        let dt = if ctx.step == 0 { 0.0 } else { ctx.dt_prev };
        let mut work = Work::default();
        let (mut items, mut removed) = (0, 0.0);
        let Slots {
            forces, moments, ..
        } = &mut self.slots;
        for g in &mut self.groups {
            let range = g.slot0..g.slot0 + g.slots();
            let ms = if moments.is_empty() {
                &mut [][..]
            } else {
                &mut moments[range.clone()]
            };
            let r = g.forces(
                &self.pos,
                &self.vel,
                &self.ang_vel,
                dt,
                ctx.track_energy,
                &mut forces[range],
                ms,
            );
            if let Some((e, why)) = r.failed {
                return Err(FracasError::Element {
                    step: ctx.step,
                    time: ctx.time,
                    part: g.name.clone(),
                    kind: g.kind.name().to_string(),
                    element: g.ids[e],
                    reason: why.to_string(),
                });
            }
            // the viscous form's hourglass term is the step's dissipation, the stiffness
            // form's what its springs store at t_n
            let mut w = r.work;
            if g.props.hourglass == crate::scene::fe::HourglassForm::Viscous {
                self.hourglass_dissipated += w.hourglass;
                w.hourglass = 0.0;
            }
            work.add(w);
            self.eroded += r.eroded;
            removed += r.removed;
            items += g.len() as u64;
        }
        work.hourglass += self.hourglass_dissipated;
        self.work = work;
        self.removed = removed;
        self.apply_loads(ctx.time);
        Ok(items)
    }

    /// The applied loads at time `t`: nodal loads in condition order, then the pressures, in
    /// element order.
    fn apply_loads(&mut self, t: f64) {
        if self.loaded.is_empty() {
            return;
        }
        let loads = &mut self.slots.loads;
        loads.clear();
        loads.resize(self.pos.len(), [0.0; 3]);
        if self.moments {
            self.slots.load_moments.clear();
            self.slots.load_moments.resize(self.pos.len(), [0.0; 3]);
        }
        for l in &self.loads {
            let h = self.histories[l.history].at(t);
            let f = scale(l.force, h);
            let li = &mut loads[l.node as usize];
            for c in 0..3 {
                li[c] += f[c];
            }
            if self.moments {
                let m = scale(l.moment, h);
                let mi = &mut self.slots.load_moments[l.node as usize];
                for c in 0..3 {
                    mi[c] += m[c];
                }
            }
        }
        for p in &self.pressures {
            let g = &self.groups[p.group];
            let (k, pr) = (g.kind.nodes(), p.pressure * self.histories[p.history].at(t));
            for (e, nodes) in g.conn.chunks_exact(k).enumerate() {
                if g.eroded[e] {
                    continue;
                }
                let x = |a: usize| self.pos[nodes[a] as usize];
                // area vector ½ d₁ × d₂ (quad diagonals) or ½ (x₂ − x₁) × (x₃ − x₁)
                let av = if k == 4 {
                    scale(cross(sub(x(2), x(0)), sub(x(3), x(1))), 0.5)
                } else {
                    scale(cross(sub(x(1), x(0)), sub(x(2), x(0))), 0.5)
                };
                let f = scale(av, -pr / k as f64);
                for &i in nodes {
                    let li = &mut loads[i as usize];
                    for c in 0..3 {
                        li[c] += f[c];
                    }
                }
            }
        }
    }

    /// The critical time step of the elements as they stand and the (part, element id) that
    /// has it [s].
    pub fn critical(&self) -> (f64, Option<(String, u64)>) {
        let mut best = (f64::INFINITY, None);
        for g in &self.groups {
            let (dt, e) = g.critical_dt(&self.pos);
            if dt < best.0 {
                best = (dt, Some((g.name.clone(), g.ids[e])));
            }
        }
        best
    }

    /// The element terms of the last force stage [J]: elastic energy at t_n, the step's plastic
    /// work, the hourglass energy (stored and dissipated so far).
    pub fn work(&self) -> Work {
        self.work
    }

    /// The stress of every integration point of group `g` [Pa].
    pub fn point_states(&self, g: usize) -> &[crate::laws::solid::PointState] {
        &self.groups[g].pts
    }

    /// The rigid bodies' velocities of the step from the forces on their nodes (or their
    /// imposed motion), their nodes' velocities set; books their kinetic energy, gravity work
    /// and imposed work. The integrator books the work of the node forces of blocked moving
    /// DOFs as imposed work (a support's); on a free body that work is the body's, pair work
    /// only, in the leapfrog's quadrature: it is set right here.
    fn kick_bodies(&mut self, ctx: &StepCtx, h: f64, e: &mut Energy) {
        for b in &mut self.bodies {
            let free = b.imposed.is_none();
            let old: Vec<V3> = b.nodes.iter().map(|&i| self.vel[i as usize]).collect();
            let k = b.kick(
                &self.pos,
                &self.force,
                &self.torque,
                &mut self.vel,
                self.gravity,
                ctx.time,
                ctx.dt,
                h,
            );
            // the integrator, which sees the nodes at v_{n+½} already, books ½·f·v_{n+½}·h
            // for both halves, as pair work and, DOF by DOF where v_{n+½} ≠ 0, as imposed
            // work: the imposed work is given back and the back half's pair work set to
            // ½·f·v_{n−½}·h, the leapfrog's quadrature
            let (mut back, mut fwd, mut pair) = (0.0, 0.0, 0.0);
            if free {
                for (&i, vo) in b.nodes.iter().zip(&old) {
                    let (f, v) = (self.force[i as usize], self.vel[i as usize]);
                    for c in 0..3 {
                        pair += f[c] * 0.5 * (vo[c] - v[c]) * h;
                        if v[c] != 0.0 {
                            back += f[c] * 0.5 * v[c] * h;
                            fwd += f[c] * 0.5 * v[c] * h;
                        }
                    }
                }
            }
            e.imposed_work += back + k.imposed;
            e.carried[2] += fwd;
            e.pair_work += pair;
            e.kinetic_trans += k.kinetic.0;
            e.kinetic_rot += k.kinetic.1;
            e.gravity_work += k.gravity.0;
            e.carried[0] += k.gravity.1;
        }
    }

    /// Sets the imposed velocities of the step t → t + dt (at t + ½dt) and returns the
    /// kinetic energy they gave the nodes (imposed work) [J].
    fn impose(&mut self, t: f64, dt: f64) -> f64 {
        let mut gained = 0.0;
        for im in &self.imposed {
            let f = self.histories[im.history].at(t + 0.5 * dt);
            let (i, m) = (im.node as usize, self.mass[im.node as usize]);
            for k in 0..3 {
                if im.dofs & (DOF_X << k) != 0 {
                    let (old, new) = (self.vel[i][k], im.velocity[k] * f);
                    gained += 0.5 * m * (new * new - old * old);
                    self.vel[i][k] = new;
                }
            }
        }
        gained
    }

    /// The work of the applied loads F_n (and moments M_n) in the integrator's quadrature,
    /// back and forward halves ½·F·v_{n∓½}·h [J], from the velocities before (`old`: of the
    /// loaded nodes, then their angular velocities when loads have moments) and after the
    /// predict phase.
    fn load_work(&self, old: &[V3], h: f64) -> (f64, f64) {
        let (mut back, mut fwd) = (0.0, 0.0);
        let n = self.loaded.len();
        for (k, &i) in self.loaded.iter().enumerate() {
            let (l, v) = (self.slots.loads[i as usize], self.vel[i as usize]);
            for c in 0..3 {
                back += l[c] * 0.5 * old[k][c] * h;
                fwd += l[c] * 0.5 * v[c] * h;
            }
            if self.moments {
                let (m, w) = (self.slots.load_moments[i as usize], self.ang_vel[i as usize]);
                for c in 0..3 {
                    back += m[c] * 0.5 * old[n + k][c] * h;
                    fwd += m[c] * 0.5 * w[c] * h;
                }
            }
        }
        (back, fwd)
    }

    /// One output piece per element type (`fe_tet4`, `fe_tet10`, `fe_shell4`, `fe_shell3`):
    /// the nodes of its elements with `displacement` [m], `velocity` [m/s] and `id`; cells with
    /// `stress` (the mean over the element's points, xx yy zz yz xz xy; shells: in the
    /// element's frame) [Pa], `plastic_strain` (the largest of the points) [-], `eroded` (0/1),
    /// `part` (index) and `id`.
    fn pieces(&self) -> Vec<Piece> {
        let mut out = vec![];
        for kind in [
            ElementKind::Tet4,
            ElementKind::Tet10,
            ElementKind::Shell4,
            ElementKind::Shell3,
        ] {
            let groups: Vec<&Group> = self.groups.iter().filter(|g| g.kind == kind).collect();
            if groups.is_empty() {
                continue;
            }
            let series = match kind {
                ElementKind::Tet4 => "fe_tet4",
                ElementKind::Tet10 => "fe_tet10",
                ElementKind::Shell4 => "fe_shell4",
                ElementKind::Shell3 => "fe_shell3",
            };
            // the nodes used by these elements, in node order
            let mut local = vec![u32::MAX; self.pos.len()];
            for g in &groups {
                for &i in &g.conn {
                    local[i as usize] = 0;
                }
            }
            let mut nodes = vec![];
            for (i, l) in local.iter_mut().enumerate() {
                if *l == 0 {
                    *l = nodes.len() as u32;
                    nodes.push(i);
                }
            }
            let mut cells = vec![];
            let (mut eps, mut gone, mut part, mut ids) = (vec![], vec![], vec![], vec![]);
            let mut weight = vec![];
            let mut comp: [Vec<f64>; 6] = Default::default();
            for g in &groups {
                for e in 0..g.len() {
                    let k = kind.nodes();
                    cells.extend(g.conn[e * k..(e + 1) * k].iter().map(|&i| local[i as usize] as i64));
                    let pts = &g.pts[e * g.points..(e + 1) * g.points];
                    let mut mean = [0.0; 6];
                    for p in pts {
                        for c in 0..6 {
                            mean[c] += p.stress[c] / pts.len() as f64;
                        }
                    }
                    for c in 0..6 {
                        comp[c].push(mean[c]);
                    }
                    eps.push(pts.iter().map(|p| p.plastic_strain).fold(0.0, f64::max));
                    gone.push(g.eroded[e] as u8 as f64);
                    part.push(g.part as u64);
                    ids.push(g.ids[e]);
                    weight.push(g.weight.get(e).copied().unwrap_or(1.0));
                }
            }
            let names = ["stress_xx", "stress_yy", "stress_zz", "stress_yz", "stress_xz", "stress_xy"];
            let mut cell_fields: Vec<Field> = names
                .iter()
                .zip(comp)
                .map(|(n, v)| Field {
                    name: n,
                    values: Values::Scalar(v),
                })
                .collect();
            cell_fields.extend([
                Field {
                    name: "plastic_strain",
                    values: Values::Scalar(eps),
                },
                Field {
                    name: "eroded",
                    values: Values::Scalar(gone),
                },
                Field {
                    name: "part",
                    values: Values::Id(part),
                },
                Field {
                    name: "id",
                    values: Values::Id(ids),
                },
            ]);
            if groups.iter().any(|g| !g.weight.is_empty()) {
                // the FE side's bridging weight at the elements' centroids
                cell_fields.push(Field {
                    name: "bridging_weight",
                    values: Values::Scalar(weight),
                });
            }
            out.push(Piece {
                series,
                points: nodes.iter().map(|&i| self.pos[i]).collect(),
                cells,
                per_cell: kind.nodes(),
                cell_type: match kind {
                    ElementKind::Tet4 => 10,
                    ElementKind::Tet10 => 24,
                    ElementKind::Shell4 => 9,
                    ElementKind::Shell3 => 5,
                },
                point_fields: vec![
                    Field {
                        name: "displacement",
                        values: Values::Vector(
                            nodes.iter().map(|&i| sub(self.pos[i], self.pos0[i])).collect(),
                        ),
                    },
                    Field {
                        name: "velocity",
                        values: Values::Vector(nodes.iter().map(|&i| self.vel[i]).collect()),
                    },
                    Field {
                        name: "id",
                        values: Values::Id(nodes.iter().map(|&i| self.node_ids[i]).collect()),
                    },
                ],
                cell_fields,
            });
        }
        out
    }
}

impl Subsystem for FeSystem {
    fn name(&self) -> &'static str {
        "finite elements"
    }

    fn points(&self) -> usize {
        self.pos.len()
    }

    fn mass(&self) -> f64 {
        let nodes: f64 = (0..self.pos.len())
            .filter(|&i| self.blocked[i] & 7 != 7)
            .map(|i| self.mass[i])
            .sum();
        nodes + self.bodies.iter().map(|b| b.mass).sum::<f64>()
    }

    fn dt_crit(&self) -> f64 {
        self.critical().0
    }

    /// The [`tripwire`]'s bound from the elements' relative motion since the last estimate
    /// (None: no deformable element, or no motion).
    fn formed_dt_crit(&mut self) -> Option<f64> {
        let wave = self
            .groups
            .iter()
            .filter(|g| !g.rigid && !g.is_empty())
            .map(|g| g.mat.wave_speed())
            .fold(0.0, f64::max);
        if wave == 0.0 {
            return None;
        }
        let a = &self.anchor;
        let motion =
            tripwire::largest_relative_motion(&self.groups, &self.pos, &a.pos, &mut self.moved);
        (motion != 0.0).then(|| tripwire::bound(a, motion, wave))
    }

    fn health(&mut self) -> Health {
        let mut fastest = Fastest::default();
        for (i, v) in self.vel.iter().enumerate() {
            let s = norm2(*v).sqrt();
            if s > fastest.speed || s.is_nan() {
                fastest = Fastest {
                    speed: s,
                    id: self.node_ids[i],
                    fe: true,
                };
            }
        }
        let dt_crit = self.dt_crit();
        // the tripwire's new anchor
        self.anchor.dt_crit = dt_crit;
        self.anchor.pos.clone_from(&self.pos);
        Health {
            dt_crit,
            fastest,
            ..Health::default()
        }
    }

    fn speed_scale(&self) -> f64 {
        let wave = self
            .groups
            .iter()
            .map(|g| g.mat.wave_speed())
            .fold(0.0, f64::max);
        let now = self.vel.iter().map(|v| norm2(*v).sqrt()).fold(0.0, f64::max);
        wave + now.max(self.imposed_speed)
    }

    fn integrate(&mut self, phase: Phase, ctx: &StepCtx, e: &mut Energy) -> Result<u64> {
        if self.pos.is_empty() {
            return Ok(0);
        }
        let lf = Leapfrog {
            dt: ctx.dt,
            dt_prev: ctx.dt_prev,
            gravity: self.gravity,
            damping: 0.0,
            track_energy: ctx.track_energy,
        };
        let mut old = vec![];
        let h = 0.5 * (ctx.dt_prev + ctx.dt);
        if phase != Phase::Finish {
            e.imposed_work += self.impose(ctx.time, ctx.dt);
            self.kick_bodies(ctx, h, e);
            old = self.loaded.iter().map(|&i| self.vel[i as usize]).collect();
            if self.moments {
                old.extend(self.loaded.iter().map(|&i| self.ang_vel[i as usize]));
            }
        }
        let mut reports = std::mem::take(&mut self.reports);
        lf.step(phase, self.points(), &[], None, &mut reports);
        self.reports = reports;
        if phase != Phase::Predict {
            for b in &mut self.bodies {
                b.advance(&mut self.pos, ctx.dt);
            }
        }
        if phase != Phase::Predict {
            if let Some((i, field, value)) = self.reports.iter().find_map(|r| r.bad) {
                return Err(FracasError::Numeric {
                    step: ctx.step,
                    time: ctx.time,
                    field: field.to_string(),
                    body: "FE node".to_string(),
                    id: self.node_ids[i],
                    value,
                });
            }
        }
        if phase != Phase::Finish {
            for r in &self.reports {
                r.book(e);
            }
            let (back, fwd) = self.load_work(&old, h);
            e.pair_work -= back;
            e.imposed_work += back;
            e.carried[3] -= fwd;
            e.carried[2] += fwd;
            e.elastic += self.work.elastic;
            e.plastic += self.work.plastic;
            e.fracture += self.removed;
            e.hourglass += self.work.hourglass;
        }
        Ok(self.pos.len() as u64)
    }

    fn end_step(&mut self, _ctx: &StepCtx, _e: &mut Energy, _fwd: &mut [f64; 4]) {}

    fn output(&self, _rows: Option<&[usize]>) -> Vec<Piece> {
        self.pieces()
    }
}
