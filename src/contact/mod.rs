//! Contact between DEs and finite-element surfaces: spheres against the boundary faces of
//! solid parts and the shell elements ([`pinball`]), found by the faces' pinballs (Belytschko &
//! Neal, IJNME 31:547, 1991) and enforced, as in EUROPLEXUS, by Lagrange multipliers — or by a
//! penalty.
//!
//! **Detection** ([`ContactStage::Detect`], on the state at t_n). Every face's pinball gathers
//! the DEs of a cell grid within its reach r + R + m; for each, the face's point closest to the
//! DE's centre gives a row: the DE, the face, the point's weights w over the face's nodes, the
//! normal n (from the point to the DE's centre) and the gap g = |x_s − x_p| − R − t/2 (t a
//! shell's thickness, 0 for solids). Faces sharing the edge or the corner where the point lies
//! give one row (the first face's). m = 2·dt·(the fastest DE + the fastest FE node) is the most
//! a gap can close in one step at twice the fastest speed: a contact that may close in the step
//! is a row before it does (no tunnelling at any speed). A DE whose centre is behind a solid's
//! face (past its plane) is not held by it.
//!
//! **Enforcement** ([`ContactStage::Enforce`], after the stability check, with the step's dt).
//! A row's normal force λ ≥ 0 [N] pushes the DE along n and the face's nodes along −n in the
//! shares w_I; its friction force τ ⊥ n, |τ| ≤ μλ, acts at the DE's contact point x_s − R·n
//! (a torque on the DE) and against the nodes. With the predicted velocities
//! u* = v_{n−½} + h·(F/m + g) (h = ½(dt_{n−1} + dt_n); blocked DOFs keep their velocity) and
//! the rows' velocities u = u* + h·M⁻¹·Gᵀ(λ, τ):
//! - Lagrange multipliers: λ makes the gap at t_{n+1} non-negative, ġ = n·(u_s − Σ w_I u_I)
//!   ≥ −g/dt, with λ·(ġ + g/dt) = 0 (the contact holds, or it opens);
//! - penalty: λ = k·max(0, −g), k the leaf's share (by area) of its face's stiffness;
//! - friction, both: τ stops the tangential relative velocity at the contact point if it can
//!   (stick), else slides at |τ| = μλ against it.
//!
//! The rows are coupled where they share a DE or a node; they are solved by projected
//! Gauss–Seidel sweeps in row order (each row's update exact for that row alone), until no
//! row's velocity changes by more than 1e-12 of the rows' velocity scale. The forces then join
//! the gathered ones (DEs: force and torque; nodes: force), in row order: the same bits whatever
//! the thread count, the momentum exchanged exactly (each row's force on the DE is minus the
//! sum of its shares on the nodes, to round-off).
//!
//! **Energy.** The contact forces' work is pair work (the integrator's quadrature). The penalty
//! springs hold ½·k·g² (elastic); what the multipliers' normal forces work (the inelastic
//! closing of gaps) is booked as contact dissipation and what the friction forces work as
//! friction, both in the leapfrog's quadrature (this step's back half, the last step's forward
//! half), so the balance closes to round-off.
//!
//! **Time step** (penalty): a row's spring between the DE and the face's nodes bounds dt by
//! 2/√(k·W), W = n·M_s⁻¹·n + Σ w_I²·n·M_I⁻¹·n; a row that forms calls the stability check
//! through the tripwire ([`crate::model::Model::formed_dt_crit`]).
//!
//! A face of a rigid part in free flight moves with its body: its side of a row is the body's
//! velocity v + ω × a at the row's point (a from the centre), its compliance 1/M + (a × n)·I⁻¹·
//! (a × n) with I⁻¹ of the mid-step frame the body's kick uses, so that the multipliers hold
//! through the body's own update ([`crate::fe::rigid::RigidBody::free_kick`]). A rigid part
//! with an imposed motion is a support (its nodes keep their velocities).
//!
//! Not yet: FE–FE and self-contact (pinball–pinball, with the [`pinball::Hierarchy`]), contact
//! under MPI.

pub mod pinball;

use crate::core::error::Result;
use crate::core::vec3::{add, cross, dot, norm2, scale, sub, V3};
use crate::fe::rigid::{mul, FreeKick};
use crate::fe::FeSystem;
use crate::scene::contact::{ContactMethod, ContactSpec};
use crate::scene::fe::{ElementKind, FeScene};
use crate::state::energy::Energy;
use crate::state::kinematics::DOF_X;
use crate::state::spheres::Spheres;
use pinball::{Face, Feature, Weights};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The contact stages of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactStage {
    /// Rows of DEs and pinball leaves at t_n (items: rows).
    Detect,
    /// Their forces with the step's dt, added to the gathered forces (items: rows in contact).
    Enforce,
}

impl ContactStage {
    /// Name in reports and in Python.
    pub fn name(self) -> &'static str {
        match self {
            ContactStage::Detect => "contact detection",
            ContactStage::Enforce => "contact forces",
        }
    }
}

/// What the pipeline's rules read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactFacts {
    /// Faces carrying pinballs.
    pub faces: usize,
}

/// Gauss–Seidel sweeps at most (a sweep changing no velocity by more than the tolerance ends
/// the solve first).
const MAX_SWEEPS: usize = 1000;
/// Convergence of the sweeps: the largest velocity change of a sweep over the rows' velocity
/// scale [-].
const TOLERANCE: f64 = 1e-12;

/// A DE facing a face at t_n.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    sphere: u32,
    face: u32,
    /// Where on the face the closest point lies.
    feature: Feature,
    /// Weights of the closest point over the face's nodes.
    w: Weights,
    /// From the closest point to the DE's centre [-].
    n: V3,
    /// |x_s − x_p| − R − t/2 [m].
    gap: f64,
    /// Penalty stiffness [N/m].
    k: f64,
}

/// A row's forces as applied, kept for the energy's forward half.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Applied {
    /// The DE.
    pub sphere: u32,
    /// The face.
    pub face: u32,
    /// The shares of the face's nodes.
    pub w: Weights,
    /// From the DE's centre to its contact point [m].
    pub arm: V3,
    /// Normal force on the DE [N].
    pub normal: V3,
    /// Friction force on the DE [N].
    pub tangential: V3,
}

/// The contact state a checkpoint carries: the last step's forces (their forward half of work
/// belongs to the next balance) and that step's h [s].
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactState {
    /// The last step's forces.
    pub last: Vec<Applied>,
    /// The last step's h = ½(dt_{n−1} + dt_n) [s].
    pub last_h: f64,
}

/// Figures of the last step's contact.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactReport {
    /// Rows (DE–face pairs within reach).
    pub rows: u64,
    /// Rows carrying a force.
    pub active: u64,
    /// Gauss–Seidel sweeps of the last solve.
    pub sweeps: u64,
    /// The largest penetration over the DE's radius at t_n [-].
    pub deepest: f64,
    /// Force of the DEs on each FE part [N].
    pub on_part: Vec<V3>,
}

/// The contact of a run's DEs with its FE surfaces.
#[derive(Debug, Clone, Default)]
pub struct ContactSystem {
    /// The scene's description (None: no contact).
    pub spec: Option<ContactSpec>,
    /// Faces carrying pinballs, in part then element order.
    pub faces: Vec<Face>,
    /// Per FE part: the free rigid body it is (its faces move with the body).
    body_of_part: Vec<Option<u32>>,
    rows: Vec<Row>,
    /// The last step's forces (in row order: sorted by DE, face), a row not among them formed
    /// at this step.
    state: ContactState,
    /// The last step's figures.
    pub report: ContactReport,
}

/// Surface faces of the FE parts named in `spec` (every part if none), with their penalty
/// stiffness, from the nodes at t = 0.
fn surface_faces(fe: &FeScene, spec: &ContactSpec) -> Vec<Face> {
    // every solid element's faces, counted over all solid parts: a face two elements share
    // (within a part or across parts) is inside the body
    let mut count: BTreeMap<[u32; 3], u32> = BTreeMap::new();
    for p in fe.parts.iter().filter(|p| !p.kind.is_shell()) {
        for conn in p.connectivity.chunks_exact(p.kind.nodes()) {
            for t in pinball::TET_FACES {
                let mut key = [conn[t[0]], conn[t[1]], conn[t[2]]];
                key.sort_unstable();
                *count.entry(key).or_insert(0) += 1;
            }
        }
    }
    let x = &fe.nodes;
    let mut faces = vec![];
    for (pi, p) in fe.parts.iter().enumerate() {
        if !(spec.parts.is_empty() || spec.parts.contains(&p.name)) {
            continue;
        }
        let mat = p.material.prepare();
        let bulk = mat.lambda + 2.0 / 3.0 * mat.mu;
        let per = p.kind.nodes();
        for (e, conn) in p.connectivity.chunks_exact(per).enumerate() {
            let element = p.id(e);
            let mut face = |nodes: [u32; 4], corners: u8, min_radius: f64, stiffness: f64| {
                faces.push(Face {
                    nodes,
                    corners,
                    part: pi as u32,
                    element,
                    min_radius,
                    stiffness,
                })
            };
            match p.kind {
                ElementKind::Tet4 | ElementKind::Tet10 => {
                    let c: [V3; 4] = std::array::from_fn(|a| x[conn[a] as usize]);
                    let vol = dot(sub(c[1], c[0]), cross(sub(c[2], c[0]), sub(c[3], c[0]))) / 6.0;
                    for t in pinball::TET_FACES {
                        let mut key = [conn[t[0]], conn[t[1]], conn[t[2]]];
                        key.sort_unstable();
                        if count[&key] != 1 {
                            continue;
                        }
                        let whole = Face {
                            nodes: [conn[t[0]], conn[t[1]], conn[t[2]], 0],
                            corners: 3,
                            part: pi as u32,
                            element,
                            min_radius: 0.0,
                            stiffness: 0.0,
                        };
                        let a = pinball::area(&whole, x);
                        // LS-DYNA's segment stiffness f·K·A²/V
                        let k = spec.penalty * bulk * a * a / vol;
                        if p.kind == ElementKind::Tet4 {
                            face(whole.nodes, 3, 0.0, k);
                        } else {
                            for s in pinball::tet10_subfaces(conn, t) {
                                face([s[0], s[1], s[2], 0], 3, 0.0, 0.25 * k);
                            }
                        }
                    }
                }
                ElementKind::Shell4 | ElementKind::Shell3 => {
                    let t = p.shell.map(|s| s.thickness).unwrap_or(0.0);
                    let mut nodes = [0u32; 4];
                    nodes[..per].copy_from_slice(conn);
                    let f = Face {
                        nodes,
                        corners: per as u8,
                        part: pi as u32,
                        element,
                        min_radius: 0.5 * t,
                        stiffness: 0.0,
                    };
                    // f·K·A/d, d the longest diagonal (quadrilateral) or edge (triangle)
                    let pt = |a: usize| x[conn[a] as usize];
                    let d = if per == 4 {
                        norm2(sub(pt(2), pt(0))).max(norm2(sub(pt(3), pt(1))))
                    } else {
                        (0..3)
                            .map(|a| norm2(sub(pt((a + 1) % 3), pt(a))))
                            .fold(0.0, f64::max)
                    }
                    .sqrt();
                    let k = spec.penalty * bulk * pinball::area(&f, x) / d;
                    face(nodes, per as u8, 0.5 * t, k);
                }
            }
        }
    }
    faces
}

impl ContactSystem {
    /// The contact of the FE scene `fe` (validated) with the DEs, for the FE subsystem `sys`
    /// built from it (none when the scene has no contact).
    pub fn new(fe: &FeScene, sys: &FeSystem) -> Result<ContactSystem> {
        let Some(spec) = fe.contact.clone() else {
            return Ok(ContactSystem::default());
        };
        let faces = surface_faces(fe, &spec);
        let body_of_part = fe
            .parts
            .iter()
            .map(|p| {
                sys.bodies
                    .iter()
                    .position(|b| b.part == p.name && b.imposed.is_none())
                    .map(|b| b as u32)
            })
            .collect();
        Ok(ContactSystem {
            report: ContactReport {
                on_part: vec![[0.0; 3]; fe.parts.len()],
                ..Default::default()
            },
            spec: Some(spec),
            faces,
            body_of_part,
            ..Default::default()
        })
    }

    /// What the pipeline's rules read.
    pub fn facts(&self) -> ContactFacts {
        ContactFacts {
            faces: self.faces.len(),
        }
    }

    /// The state a checkpoint carries.
    pub fn state(&self) -> ContactState {
        self.state.clone()
    }

    /// Takes up a checkpoint's state.
    pub fn restore(&mut self, st: ContactState) {
        self.state = st;
    }

    /// The rows at t_n of the DEs `de` within reach of the faces of `fe`, for a step `dt` [s]
    /// (the reach: the most a gap can close in the step, module doc).
    pub fn detect(&mut self, de: &Spheres, fe: &FeSystem, dt: f64) -> u64 {
        let fastest = |v: &[V3]| v.iter().map(|x| norm2(*x)).fold(0.0, f64::max).sqrt();
        let margin = 2.0 * dt * (fastest(&de.vel) + fastest(&fe.vel));
        let x = &fe.pos[..];
        self.rows.clear();
        if self.faces.is_empty() || de.is_empty() {
            return 0;
        }
        let rmax = de.radius.iter().copied().fold(0.0, f64::max);
        let top: Vec<(V3, f64)> = self
            .faces
            .par_iter()
            .map(|f| pinball::pinball(f, x))
            .collect();
        let reach = top.iter().map(|t| t.1).fold(0.0, f64::max) + rmax + margin;
        // the DEs within reach of the surfaces' box, in a grid of cells of side 2·rmax + margin
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (c, _) in &top {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - reach);
                hi[k] = hi[k].max(c[k] + reach);
            }
        }
        let near: Vec<u32> = (0..de.len() as u32)
            .filter(|&s| {
                let p = de.pos[s as usize];
                (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k])
            })
            .collect();
        if near.is_empty() {
            return 0;
        }
        let mut side = 2.0 * rmax + margin;
        let dims = |side: f64| -> [u64; 3] {
            std::array::from_fn(|k| ((hi[k] - lo[k]) / side).floor() as u64 + 1)
        };
        while dims(side).iter().product::<u64>() > 8 * near.len() as u64 + 64 {
            side *= 1.5;
        }
        let dim = dims(side);
        let cell = |p: V3| -> [u64; 3] {
            std::array::from_fn(|k| {
                (((p[k] - lo[k]) / side).floor().max(0.0) as u64).min(dim[k] - 1)
            })
        };
        let key = |c: [u64; 3]| c[0] + dim[0] * (c[1] + dim[1] * c[2]);
        let mut grid: Vec<(u64, u32)> = near
            .iter()
            .map(|&s| (key(cell(de.pos[s as usize])), s))
            .collect();
        grid.sort_unstable();
        let rows: Vec<Vec<Row>> = self
            .faces
            .par_chunks(crate::core::par::CHUNK)
            .enumerate()
            .map(|(ch, faces)| {
                let mut out = vec![];
                for (i, f) in faces.iter().enumerate() {
                    let fi = ch * crate::core::par::CHUNK + i;
                    let (c, r) = top[fi];
                    let span = r + rmax + margin;
                    let a = cell(sub(c, [span; 3]));
                    let b = cell(add(c, [span; 3]));
                    for iz in a[2]..=b[2] {
                        for iy in a[1]..=b[1] {
                            let k0 = key([a[0], iy, iz]);
                            let k1 = key([b[0], iy, iz]);
                            let from = grid.partition_point(|g| g.0 < k0);
                            let to = grid.partition_point(|g| g.0 <= k1);
                            for &(_, s) in &grid[from..to] {
                                let xs = de.pos[s as usize];
                                let reach = r + de.radius[s as usize] + margin;
                                if norm2(sub(xs, c)) < reach * reach {
                                    out.extend(self.row(f, fi as u32, s, de, x, margin));
                                }
                            }
                        }
                    }
                }
                out
            })
            .collect();
        // a DE meets the surface where its distance to it is least: the row of a face whose
        // closest point is on an edge or a corner of a nearer row's face is no contact of its
        // own (the same edge seen from the neighbour, or a neighbour's edge near the face)
        let mut rows = rows.concat();
        rows.sort_by(|a, b| {
            (a.sphere, a.gap, a.face)
                .partial_cmp(&(b.sphere, b.gap, b.face))
                .expect("finite gaps")
        });
        let mut kept: Vec<Row> = Vec::with_capacity(rows.len());
        let mut first = 0;
        for r in rows {
            if kept.get(first).is_none_or(|k| k.sphere != r.sphere) {
                first = kept.len();
            }
            let has = |k: &Row, n: u32| {
                let f = &self.faces[k.face as usize];
                f.nodes[..f.corners as usize].contains(&n)
            };
            let nearer = &kept[first..];
            let shadowed = match r.feature {
                Feature::Interior(_) => false,
                Feature::Edge(a, b) => nearer.iter().any(|k| has(k, a) && has(k, b)),
                Feature::Corner(a) => nearer.iter().any(|k| has(k, a)),
            };
            if !shadowed {
                kept.push(r);
            }
        }
        kept.sort_by_key(|r| (r.sphere, r.face));
        let rows = kept;
        self.rows = rows;
        let mut deepest = 0.0f64;
        for r in &self.rows {
            deepest = deepest.max(-r.gap / de.radius[r.sphere as usize]);
        }
        self.report.rows = self.rows.len() as u64;
        self.report.deepest = deepest;
        self.rows.len() as u64
    }

    /// The row of DE `s` and face `f` (index `fi`) if the DE is within `margin` of it.
    fn row(&self, f: &Face, fi: u32, s: u32, de: &Spheres, x: &[V3], margin: f64) -> Option<Row> {
        let (xs, rs) = (de.pos[s as usize], de.radius[s as usize]);
        let (w, feature) = pinball::closest_on_face(f, fi, xs, x);
        let d = sub(xs, pinball::point(f, &w, x));
        let dist = norm2(d).sqrt();
        let gap = dist - rs - f.min_radius;
        // a solid's face does not hold a DE that is past its plane
        let behind = f.min_radius == 0.0 && dot(d, pinball::normal(f, x)) <= 0.0;
        if gap >= margin || behind || dist == 0.0 {
            return None;
        }
        Some(Row {
            sphere: s,
            face: fi,
            feature,
            w,
            n: scale(d, 1.0 / dist),
            gap,
            k: f.stiffness,
        })
    }

    /// The smallest critical time step of the penalty springs of the rows in contact, and of
    /// those among them that formed at this step (None: none) [s].
    fn spring_dt(&self, de: &Spheres, fe: &FeSystem) -> (f64, Option<f64>) {
        let penalty = matches!(&self.spec, Some(s) if s.method == ContactMethod::Penalty);
        let (mut all, mut formed) = (f64::INFINITY, None::<f64>);
        if !penalty {
            return (all, formed);
        }
        for r in self.rows.iter().filter(|r| r.gap < 0.0) {
            let w = self.normal_compliance(r, de, fe);
            if w <= 0.0 {
                continue;
            }
            let dt = 2.0 / (r.k * w).sqrt();
            all = all.min(dt);
            let key = (r.sphere, r.face);
            let last = &self.state.last;
            if last
                .binary_search_by_key(&key, |a| (a.sphere, a.face))
                .is_err()
            {
                formed = Some(formed.map_or(dt, |f| f.min(dt)));
            }
        }
        (all, formed)
    }

    /// The critical time step of the penalty springs in contact (∞: none) [s].
    pub fn dt_crit(&self, de: &Spheres, fe: &FeSystem) -> f64 {
        self.spring_dt(de, fe).0
    }

    /// The critical time step of the penalty springs that formed at this step (None: none) [s].
    pub fn formed_dt_crit(&self, de: &Spheres, fe: &FeSystem) -> Option<f64> {
        self.spring_dt(de, fe).1
    }

    /// W = n·M_s⁻¹·n + Σ w_I²·n·M_I⁻¹·n of row `r` (a free rigid body's face: 1/M +
    /// (a × n)·I⁻¹·(a × n), a from its centre to the row's point) [1/kg].
    fn normal_compliance(&self, r: &Row, de: &Spheres, fe: &FeSystem) -> f64 {
        let f = &self.faces[r.face as usize];
        let s = r.sphere as usize;
        let w = weighted(r.n, inverse_masses(de.mass[s], de.blocked[s], 0));
        match self.body_of_part[f.part as usize] {
            Some(b) => {
                let b = &fe.bodies[b as usize];
                let an = cross(sub(pinball::point(f, &r.w, &fe.pos), b.centre), r.n);
                w + 1.0 / b.mass + dot(an, mul(&b.world_inverse_inertia(), an))
            }
            None => {
                w + (0..f.corners as usize)
                    .map(|a| {
                        let i = f.nodes[a] as usize;
                        r.w[a]
                            * r.w[a]
                            * weighted(r.n, inverse_masses(fe.mass[i], fe.blocked[i], 0))
                    })
                    .sum::<f64>()
            }
        }
    }

    /// The rows' forces with the step's `dt` (and the last, `dt_prev`), added to the DEs'
    /// forces and torques and the FE nodes' forces; the energy terms into `e` when
    /// `track_energy`. Returns the rows in contact.
    #[allow(clippy::too_many_arguments)]
    pub fn enforce(
        &mut self,
        de: &Spheres,
        de_force: &mut [V3],
        de_torque: &mut [V3],
        fe: &mut FeSystem,
        gravity: V3,
        dt: f64,
        dt_prev: f64,
        track_energy: bool,
        e: &mut Energy,
    ) -> u64 {
        let Some(spec) = &self.spec else {
            return 0;
        };
        let h = 0.5 * (dt + dt_prev);
        let (lagrange, mu) = (spec.method == ContactMethod::Lagrange, spec.friction);
        // the points of the rows (DEs, FE nodes, free rigid bodies), their predicted velocities
        let body_of = |r: &Row| self.body_of_part[self.faces[r.face as usize].part as usize];
        let mut spheres: Vec<u32> = self.rows.iter().map(|r| r.sphere).collect();
        spheres.sort_unstable();
        spheres.dedup();
        let mut nodes: Vec<u32> = vec![];
        let mut bodies: Vec<u32> = vec![];
        for r in &self.rows {
            match body_of(r) {
                Some(b) => bodies.push(b),
                None => {
                    let f = &self.faces[r.face as usize];
                    nodes.extend_from_slice(&f.nodes[..f.corners as usize]);
                }
            }
        }
        for v in [&mut nodes, &mut bodies] {
            v.sort_unstable();
            v.dedup();
        }
        let kick = |v: V3, f: V3, m: f64, blocked: u8| -> V3 {
            std::array::from_fn(|c| {
                if blocked & (DOF_X << c) != 0 {
                    v[c]
                } else {
                    v[c] + h * (f[c] / m + gravity[c])
                }
            })
        };
        let inv = inverse_masses;
        let mut us: Vec<V3> = spheres
            .iter()
            .map(|&s| {
                let s = s as usize;
                kick(de.vel[s], de_force[s], de.mass[s], de.blocked[s])
            })
            .collect();
        let mut ws: Vec<V3> = spheres
            .iter()
            .map(|&s| {
                let s = s as usize;
                let i = inv(1.0, de.blocked[s], 3);
                std::array::from_fn(|c| {
                    de.ang_vel[s][c] + h * i[c] * de_torque[s][c] / de.inertia[s][c]
                })
            })
            .collect();
        let mut un: Vec<V3> = nodes
            .iter()
            .map(|&i| {
                let i = i as usize;
                kick(fe.vel[i], fe.force[i], fe.mass[i], fe.blocked[i])
            })
            .collect();
        let kicks: Vec<FreeKick> = bodies
            .iter()
            .map(|&b| {
                fe.bodies[b as usize].free_kick(&fe.pos, &fe.force, &fe.torque, gravity, dt, h)
            })
            .collect();
        let mut ub: Vec<V3> = kicks.iter().map(|k| k.velocity).collect();
        let mut wb: Vec<V3> = kicks.iter().map(|k| k.angular_velocity).collect();
        let local: Vec<Local> = self
            .rows
            .iter()
            .map(|r| {
                let f = &self.faces[r.face as usize];
                let s = r.sphere as usize;
                let side = match body_of(r) {
                    Some(b) => {
                        let k = bodies.binary_search(&b).expect("a row's body");
                        let p = pinball::point(f, &r.w, &fe.pos);
                        Side::Body {
                            b: k,
                            arm: sub(p, fe.bodies[b as usize].centre),
                            inv_mass: 1.0 / fe.bodies[b as usize].mass,
                        }
                    }
                    None => {
                        let mut ln = [0usize; 4];
                        let mut inv_n = [[0.0; 3]; 4];
                        for a in 0..f.corners as usize {
                            let i = f.nodes[a];
                            ln[a] = nodes.binary_search(&i).expect("a row's node");
                            inv_n[a] = inv(fe.mass[i as usize], fe.blocked[i as usize], 0);
                        }
                        Side::Nodes {
                            nodes: ln,
                            corners: f.corners as usize,
                            inv: inv_n,
                        }
                    }
                };
                let mut l = Local {
                    s: spheres.binary_search(&r.sphere).expect("a row's DE"),
                    inv_s: inv(de.mass[s], de.blocked[s], 0),
                    inv_rot: std::array::from_fn(|c| {
                        inv(1.0, de.blocked[s], 3)[c] / de.inertia[s][c]
                    }),
                    arm: scale(r.n, -de.radius[s]),
                    side,
                    wn: 0.0,
                };
                l.wn = l.compliance(r.n, false, &r.w, &kicks);
                l
            })
            .collect();
        let rows = &self.rows;
        let mut lam: Vec<f64> = rows
            .iter()
            .map(|r| {
                if lagrange {
                    0.0
                } else {
                    r.k * (-r.gap).max(0.0)
                }
            })
            .collect();
        let mut tau: Vec<V3> = vec![[0.0; 3]; rows.len()];
        let mut v = Velocities {
            us: &mut us,
            ws: &mut ws,
            un: &mut un,
            ub: &mut ub,
            wb: &mut wb,
        };
        if !lagrange {
            for k in 0..rows.len() {
                if lam[k] > 0.0 {
                    v.apply(
                        &local[k],
                        &rows[k].w,
                        scale(rows[k].n, lam[k]),
                        false,
                        h,
                        &kicks,
                    );
                }
            }
        }
        let scale_v = rows
            .iter()
            .enumerate()
            .map(|(k, r)| norm2(v.relative(&local[k], &r.w, true)).sqrt() + (r.gap / dt).abs())
            .fold(0.0, f64::max);
        let mut sweeps = 0;
        if lagrange || mu > 0.0 {
            for _ in 0..MAX_SWEEPS {
                sweeps += 1;
                let mut change = 0.0f64;
                for k in 0..rows.len() {
                    let (r, l) = (&rows[k], &local[k]);
                    if lagrange && l.wn > 0.0 {
                        let gdot = dot(r.n, v.relative(l, &r.w, false));
                        let new = (lam[k] + (-r.gap / dt - gdot) / (h * l.wn)).max(0.0);
                        let d = new - lam[k];
                        if d != 0.0 {
                            v.apply(l, &r.w, scale(r.n, d), false, h, &kicks);
                            lam[k] = new;
                            change = change.max((d * h * l.wn).abs());
                        }
                    }
                    if mu > 0.0 && (lam[k] > 0.0 || tau[k] != [0.0; 3]) {
                        let rel = v.relative(l, &r.w, true);
                        let vt = sub(rel, scale(r.n, dot(r.n, rel)));
                        let speed = norm2(vt).sqrt();
                        let mut want = tau[k];
                        if speed > 0.0 {
                            let t = scale(vt, 1.0 / speed);
                            let wt = l.compliance(t, true, &r.w, &kicks);
                            if wt > 0.0 {
                                want = sub(want, scale(t, speed / (h * wt)));
                            }
                        }
                        let cap = mu * lam[k];
                        let size = norm2(want).sqrt();
                        if size > cap {
                            want = if size > 0.0 {
                                scale(want, cap / size)
                            } else {
                                want
                            };
                        }
                        let d = sub(want, tau[k]);
                        if d != [0.0; 3] {
                            v.apply(l, &r.w, d, true, h, &kicks);
                            tau[k] = want;
                            change = change.max(h * norm2(d).sqrt() / de.mass[r.sphere as usize]);
                        }
                    }
                }
                if change <= TOLERANCE * scale_v {
                    break;
                }
            }
        }
        // the forces, in row order
        let mut applied = Vec::with_capacity(rows.len());
        let on_part = &mut self.report.on_part;
        on_part.iter_mut().for_each(|p| *p = [0.0; 3]);
        for (k, r) in rows.iter().enumerate() {
            if lam[k] == 0.0 && tau[k] == [0.0; 3] {
                continue;
            }
            let f = &self.faces[r.face as usize];
            let s = r.sphere as usize;
            let normal = scale(r.n, lam[k]);
            let total = add(normal, tau[k]);
            for c in 0..3 {
                de_force[s][c] += total[c];
            }
            let arm = local[k].arm;
            let t = cross(arm, tau[k]);
            for c in 0..3 {
                de_torque[s][c] += t[c];
            }
            for a in 0..f.corners as usize {
                let fi = &mut fe.force[f.nodes[a] as usize];
                for c in 0..3 {
                    fi[c] -= r.w[a] * total[c];
                }
            }
            let p = &mut on_part[f.part as usize];
            for c in 0..3 {
                p[c] -= total[c];
            }
            applied.push(Applied {
                sphere: r.sphere,
                face: r.face,
                w: r.w,
                arm,
                normal,
                tangential: tau[k],
            });
        }
        if track_energy {
            // the works at v_{n−½} (the velocities now): this step's back half, the last
            // step's forward half
            let faces = &self.faces;
            let work = |a: &Applied, h: f64| -> (f64, f64) {
                let (s, f) = (a.sphere as usize, &faces[a.face as usize]);
                let mut v = de.vel[s];
                let mut vc = add(v, cross(de.ang_vel[s], a.arm));
                for b in 0..f.corners as usize {
                    let vi = scale(fe.vel[f.nodes[b] as usize], a.w[b]);
                    v = sub(v, vi);
                    vc = sub(vc, vi);
                }
                (0.5 * h * dot(a.normal, v), 0.5 * h * dot(a.tangential, vc))
            };
            let (mut normal, mut friction) = (0.0, 0.0);
            for a in &applied {
                let (n, t) = work(a, h);
                normal += n;
                friction += t;
            }
            for a in &self.state.last {
                let (n, t) = work(a, self.state.last_h);
                normal += n;
                friction += t;
            }
            if lagrange {
                e.contact -= normal;
            } else {
                e.elastic += rows
                    .iter()
                    .map(|r| 0.5 * r.k * r.gap.min(0.0).powi(2))
                    .sum::<f64>();
            }
            e.friction -= friction;
        }
        self.report.active = applied.len() as u64;
        self.report.sweeps = sweeps as u64;
        self.state = ContactState {
            last: applied,
            last_h: h,
        };
        self.report.active
    }
}

/// The face side of a row in the multipliers' solve.
enum Side {
    /// FE nodes (local indices), their inverse masses per DOF.
    Nodes {
        nodes: [usize; 4],
        corners: usize,
        inv: [V3; 4],
    },
    /// A free rigid body (local index), the contact point's arm from its centre.
    Body { b: usize, arm: V3, inv_mass: f64 },
}

/// A row's points in the multipliers' solve.
struct Local {
    /// The DE (local index), its inverse masses and inverse inertias per DOF.
    s: usize,
    inv_s: V3,
    inv_rot: V3,
    /// From the DE's centre to its contact point [m].
    arm: V3,
    side: Side,
    /// The normal compliance W [1/kg].
    wn: f64,
}

impl Local {
    /// The compliance of the row along `d` [1/kg], with the DE's rotation when `turn` (a
    /// force at its contact point).
    fn compliance(&self, d: V3, turn: bool, w: &Weights, kicks: &[FreeKick]) -> f64 {
        let mut c = weighted(d, self.inv_s);
        if turn {
            c += weighted(cross(self.arm, d), self.inv_rot);
        }
        c + match &self.side {
            Side::Nodes { corners, inv, .. } => (0..*corners)
                .map(|a| w[a] * w[a] * weighted(d, inv[a]))
                .sum::<f64>(),
            Side::Body { b, arm, inv_mass } => {
                let ad = cross(*arm, d);
                inv_mass + dot(ad, mul(&kicks[*b].inv_inertia, ad))
            }
        }
    }
}

/// The velocities of the rows' points during the solve.
struct Velocities<'a> {
    us: &'a mut [V3],
    ws: &'a mut [V3],
    un: &'a mut [V3],
    ub: &'a mut [V3],
    wb: &'a mut [V3],
}

impl Velocities<'_> {
    /// The DE's velocity (at its contact point when `spin`) less the face's at the row's point.
    fn relative(&self, l: &Local, w: &Weights, spin: bool) -> V3 {
        let mut v = self.us[l.s];
        if spin {
            v = add(v, cross(self.ws[l.s], l.arm));
        }
        match &l.side {
            Side::Nodes { nodes, corners, .. } => {
                for a in 0..*corners {
                    v = sub(v, scale(self.un[nodes[a]], w[a]));
                }
                v
            }
            Side::Body { b, arm, .. } => sub(v, add(self.ub[*b], cross(self.wb[*b], *arm))),
        }
    }

    /// A force `f` on the row's DE (at its contact point when `turn`), −f on the face at the
    /// row's point: the velocity changes over the step h.
    fn apply(&mut self, l: &Local, w: &Weights, f: V3, turn: bool, h: f64, kicks: &[FreeKick]) {
        for c in 0..3 {
            self.us[l.s][c] += h * f[c] * l.inv_s[c];
        }
        if turn {
            let t = cross(l.arm, f);
            for c in 0..3 {
                self.ws[l.s][c] += h * t[c] * l.inv_rot[c];
            }
        }
        match &l.side {
            Side::Nodes {
                nodes,
                corners,
                inv,
            } => {
                for a in 0..*corners {
                    for c in 0..3 {
                        self.un[nodes[a]][c] -= h * w[a] * f[c] * inv[a][c];
                    }
                }
            }
            Side::Body { b, arm, inv_mass } => {
                let dw = mul(&kicks[*b].inv_inertia, cross(*arm, f));
                for c in 0..3 {
                    self.ub[*b][c] -= h * f[c] * inv_mass;
                    self.wb[*b][c] -= h * dw[c];
                }
            }
        }
    }
}

/// Σ_c d_c²·inv_c: the compliance along `d` of a point with inverse masses (or inertias) `inv`.
fn weighted(d: V3, inv: V3) -> f64 {
    (0..3).map(|c| d[c] * d[c] * inv[c]).sum()
}

/// 1/m on each free DOF of a point, 0 on its blocked ones: DOFs `shift` … `shift` + 2 of
/// `blocked` (0: translations, 3: rotations) [1/kg or 1/(kg·m²) for m an inertia].
fn inverse_masses(m: f64, blocked: u8, shift: u32) -> V3 {
    std::array::from_fn(|c| {
        if blocked & (DOF_X << (c as u32 + shift)) != 0 {
            0.0
        } else {
            1.0 / m
        }
    })
}
