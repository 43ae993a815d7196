//! Contact of DEs and finite-element surfaces, and of FE surfaces with each other and with
//! themselves: points (DE spheres; with FE–FE contact, the surface nodes too) against the
//! boundary faces of solid parts and the shell elements ([`pinball`]), found by the faces'
//! pinballs (Belytschko & Neal, IJNME 31:547, 1991) and enforced, as in EUROPLEXUS, by Lagrange
//! multipliers — or by a penalty.
//!
//! **Detection** ([`ContactStage::Detect`], on the state at t_n). Every face's pinball gathers
//! the points of a cell grid within its reach r + R + m; for each, the face's point closest to
//! the point's centre gives a row: the point, the face, the closest point's weights w over the
//! face's nodes, the normal n (from it to the point's centre) and the gap
//! g = |x_s − x_p| − R − t/2 (R a DE's radius or a node's pinball radius, half its thickest
//! shell's thickness, 0 on solids; t a shell's thickness, 0 for solids). Faces sharing the
//! edge or the corner where the point lies give one row (the first face's), and an edge or
//! corner row within 18° of a nearer row's normal is that surface seen askew (no row). A node
//! just past a face's rim (within 0.05·√A) meets it along the face's normal, g = |n·(x_s −
//! x_p)| − R − t/2 (node to segment: no bump where a node's pinball passes the edge of a flat
//! surface). A node meets the faces of the other parts (`between_parts`) and of its own
//! (`self_contact`), never a face that touches one of its neighbours. m = 2·dt·(the fastest
//! point + the fastest FE node) is the most a gap can close in one step at twice the fastest
//! speed: a contact that may close in the step is a row before it does (no tunnelling at any
//! speed). A point whose centre is behind a solid's face (past its plane) is not held by it.
//!
//! **Enforcement** ([`ContactStage::Enforce`], after the stability check, with the step's dt).
//! A row's normal force λ ≥ 0 [N] pushes the point along n and the face's nodes along −n in
//! the shares w_I; its friction force τ ⊥ n, |τ| ≤ μλ, acts at a DE's contact point x_s − R·n
//! (a torque on the DE; on a node, at the node) and against the face's nodes. With the
//! predicted velocities u* = v_{n−½} + h·(F/m + g) (h = ½(dt_{n−1} + dt_n); blocked DOFs keep
//! their velocity) and the rows' velocities u = u* + h·M⁻¹·Gᵀ(λ, τ):
//! - Lagrange multipliers: λ makes the gap at t_{n+1} non-negative, ġ = n·(u_s − Σ w_I u_I)
//!   ≥ −g⁺/dt, with λ·(ġ + g⁺/dt) = 0 (the contact holds, or it opens), g⁺ = max(g, 0): a
//!   penetration found at t_n (g < 0: a row that formed inside, as where a node slides from
//!   one face onto a tilted neighbour) is held at ġ ≥ 0, not pushed out, which would give
//!   the points energy from nowhere;
//!   with Newton's restitution e (`ContactSpec::restitution`, 0 by default as in
//!   EUROPLEXUS), a row that closed at the last step at the normal speed a < 0 leaves at
//!   ġ ≥ −e·a (e = 1: an elastic impact of rigid bodies, nothing dissipated);
//! - penalty: λ = k·max(0, −g), k the leaf's share (by area) of its face's stiffness;
//! - friction, both: τ stops the tangential relative velocity at the contact point if it can
//!   (stick), else slides at |τ| = μλ against it.
//!
//! The rows are coupled where they share a point or a node; they are solved by projected
//! Gauss–Seidel sweeps in row order (each row's update exact for that row alone), until no
//! row's velocity changes by more than 1e-12 of the rows' velocity scale. The forces then join
//! the gathered ones (DEs: force and torque; nodes: force), in row order: the same bits whatever
//! the thread count, the momentum exchanged exactly (each row's force on the point is minus
//! the sum of its shares on the face's nodes, to round-off).
//!
//! **Energy.** The contact forces' work is pair work (the integrator's quadrature). The penalty
//! springs hold ½·k·g² (elastic); what the multipliers' normal forces work (the inelastic
//! closing of gaps) is booked as contact dissipation and what the friction forces work as
//! friction, both in the leapfrog's quadrature (this step's back half, the last step's forward
//! half), so the balance closes to round-off.
//!
//! **Time step** (penalty): a row's spring between the point and the face's nodes bounds dt
//! by 2/√(k·W), W = n·M_s⁻¹·n + Σ w_I²·n·M_I⁻¹·n; a row that forms calls the stability check
//! through the tripwire ([`crate::model::Model::formed_dt_crit`]).
//!
//! A face of a rigid part in free flight moves with its body: its side of a row is the body's
//! velocity v + ω × a at the row's point (a from the centre), its compliance 1/M + (a × n)·I⁻¹·
//! (a × n) with I⁻¹ of the mid-step frame the body's kick uses, so that the multipliers hold
//! through the body's own update ([`crate::fe::rigid::RigidBody::free_kick`]). A rigid part
//! with an imposed motion is a support (its nodes keep their velocities).
//!
//! A row's point side is a DE (its force at the contact point x_s − R·n, a torque), an FE node
//! (its force at the node) or, for a node of a free rigid part, that body.
//!
//! Not yet: edge-to-edge contact of convex edges, the shell offset's moment, contact under
//! MPI.

pub mod pinball;

use crate::core::error::Result;
use crate::core::vec3::{add, cross, dot, norm2, scale, sub, V3};
use crate::fe::rigid::{mul, FreeKick, M3};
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
    /// FE surfaces meet FE surfaces (between parts or within one).
    pub fe_fe: bool,
}

/// Gauss–Seidel sweeps at most (a sweep changing no velocity by more than the tolerance ends
/// the solve first).
const MAX_SWEEPS: usize = 1000;
/// cos 18°: an edge or corner row whose normal is closer than this to a nearer row's of
/// the same point is that row's surface seen askew, not a contact of its own [-].
const ALONG: f64 = 0.95;
/// The rim's skin: a node past a face's edge by at most this fraction of √(face area) still
/// meets the face along its normal [-].
const RIM: f64 = 0.05;
/// Convergence of the sweeps: the largest velocity change of a sweep over the rows' velocity
/// scale [-].
const TOLERANCE: f64 = 1e-12;

/// The point side of a row: a DE, or a node of an FE surface (FE–FE contact).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum Point {
    /// A DE (its index).
    Sphere(u32),
    /// An FE node (its index).
    Node(u32),
}

/// A point facing a face at t_n.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Row {
    point: Point,
    face: u32,
    /// Where on the face the closest point lies.
    feature: Feature,
    /// Weights of the closest point over the face's nodes.
    w: Weights,
    /// From the closest point to the point's centre [-].
    n: V3,
    /// |x_s − x_p| − R − t/2 [m].
    gap: f64,
    /// Penalty stiffness [N/m].
    k: f64,
}

/// A row's forces as applied, kept for the energy's forward half.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Applied {
    /// The DE or the FE node.
    pub point: Point,
    /// The face.
    pub face: u32,
    /// The shares of the face's nodes.
    pub w: Weights,
    /// From the DE's centre to its contact point (0 for a node) [m].
    pub arm: V3,
    /// Normal force on the point [N].
    pub normal: V3,
    /// Friction force on the point [N].
    pub tangential: V3,
    /// The normal speed at which the row closed at this step (< 0; 0: it was closed before),
    /// what Newton's restitution reverses at the next step [m/s].
    pub approach: f64,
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

/// The contact force of one side on one FE part over the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairForce {
    /// The FE part pushing (None: the DEs).
    pub from: Option<u32>,
    /// The FE part pushed.
    pub on: u32,
    /// The force [N].
    pub force: V3,
}

/// Figures of the last step's contact.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactReport {
    /// Rows (point–face pairs within reach).
    pub rows: u64,
    /// Rows carrying a force.
    pub active: u64,
    /// Gauss–Seidel sweeps of the last solve.
    pub sweeps: u64,
    /// The largest penetration of a DE over its radius at t_n [-].
    pub deepest: f64,
    /// The largest penetration of an FE node at t_n [m].
    pub deepest_fe: f64,
    /// Contact force on each FE part (from DEs and other parts) [N].
    pub on_part: Vec<V3>,
    /// Contact force between sides, by (from, on) (a part on itself is not listed: its
    /// self-contact forces sum to zero).
    pub pairs: Vec<PairForce>,
}

/// The nodes of the FE surfaces that meet faces (FE–FE contact), in node order.
#[derive(Debug, Clone, Default)]
struct SurfaceNodes {
    node: Vec<u32>,
    /// Pinball radius: half the thickest shell's thickness, 0 on solids [m].
    radius: Vec<f64>,
    /// The part of the node's first face.
    part: Vec<u32>,
    /// The nodes sharing a face with the node, and itself (sorted), at `ring_start[k]`
    /// … `ring_start[k + 1]`: a face touching one of them is the node's neighbour, never met.
    ring: Vec<u32>,
    ring_start: Vec<u32>,
}

impl SurfaceNodes {
    fn new(faces: &[Face]) -> SurfaceNodes {
        let mut at: BTreeMap<u32, (f64, u32, Vec<u32>)> = BTreeMap::new();
        for f in faces {
            let corners = &f.nodes[..f.corners as usize];
            for &n in corners {
                let e = at.entry(n).or_insert((0.0, f.part, vec![]));
                e.0 = e.0.max(f.min_radius);
                e.2.extend_from_slice(corners);
            }
        }
        let mut s = SurfaceNodes {
            ring_start: vec![0],
            ..Default::default()
        };
        for (n, (r, part, mut ring)) in at {
            ring.sort_unstable();
            ring.dedup();
            s.node.push(n);
            s.radius.push(r);
            s.part.push(part);
            s.ring.extend(ring);
            s.ring_start.push(s.ring.len() as u32);
        }
        s
    }

    fn ring(&self, k: usize) -> &[u32] {
        &self.ring[self.ring_start[k] as usize..self.ring_start[k + 1] as usize]
    }

    /// The part of FE node `i` (a surface node).
    fn part_of(&self, i: u32) -> u32 {
        self.part[self.node.binary_search(&i).expect("a surface node")]
    }
}

/// The contact of a run's DEs and FE surfaces.
#[derive(Debug, Clone, Default)]
pub struct ContactSystem {
    /// The scene's description (None: no contact).
    pub spec: Option<ContactSpec>,
    /// Faces carrying pinballs, in part then element order.
    pub faces: Vec<Face>,
    /// Surface nodes meeting faces (empty: no FE–FE contact).
    surface: SurfaceNodes,
    /// Whether the nodes of part a meet the faces of part b, at a·parts + b.
    meet: Vec<bool>,
    parts: usize,
    /// Per FE part: the free rigid body it is (its faces move with the body).
    body_of_part: Vec<Option<u32>>,
    rows: Vec<Row>,
    /// The last step's forces (in row order: sorted by point, face), a row not among them
    /// formed at this step.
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
        let parts = fe.parts.len();
        let mut meet = vec![false; parts * parts];
        for (a, pa) in fe.parts.iter().enumerate() {
            for (b, pb) in fe.parts.iter().enumerate() {
                meet[a * parts + b] = if a == b {
                    spec.self_contact && pa.rigid.is_none()
                } else {
                    spec.between_parts && spec.may_meet(&pa.name, &pb.name)
                };
            }
        }
        let surface = if spec.fe_fe() {
            SurfaceNodes::new(&faces)
        } else {
            SurfaceNodes::default()
        };
        Ok(ContactSystem {
            report: ContactReport {
                on_part: vec![[0.0; 3]; parts],
                ..Default::default()
            },
            spec: Some(spec),
            faces,
            surface,
            meet,
            parts,
            body_of_part,
            ..Default::default()
        })
    }

    /// What the pipeline's rules read.
    pub fn facts(&self) -> ContactFacts {
        ContactFacts {
            faces: self.faces.len(),
            fe_fe: !self.surface.node.is_empty(),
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

    /// Whether surface node `k` may meet face `f`: its part meets the face's, and the face
    /// touches none of the node's neighbours.
    fn admits(&self, k: usize, f: &Face) -> bool {
        let s = &self.surface;
        let ring = s.ring(k);
        self.meet[s.part[k] as usize * self.parts + f.part as usize]
            && !f.nodes[..f.corners as usize]
                .iter()
                .any(|n| ring.binary_search(n).is_ok())
    }

    /// The rows at t_n of the DEs `de` and of the surface nodes of `fe` within reach of the
    /// faces of `fe`, for a step `dt` [s] (the reach: the most a gap can close in the step,
    /// module doc).
    pub fn detect(&mut self, de: &Spheres, fe: &FeSystem, dt: f64) -> u64 {
        let fastest = |v: &[V3]| v.iter().map(|x| norm2(*x)).fold(0.0, f64::max).sqrt();
        let surface = &self.surface;
        let (v_de, v_fe) = (fastest(&de.vel), fastest(&fe.vel));
        let v_point = if surface.node.is_empty() {
            v_de
        } else {
            v_de.max(v_fe)
        };
        let margin = 2.0 * dt * (v_point + v_fe);
        let x = &fe.pos[..];
        self.rows.clear();
        // the points: the DEs, then the surface nodes
        let nde = de.len();
        let count = nde + surface.node.len();
        let at = |i: usize| -> (V3, f64) {
            if i < nde {
                (de.pos[i], de.radius[i])
            } else {
                let k = i - nde;
                (x[surface.node[k] as usize], surface.radius[k])
            }
        };
        if !self.faces.is_empty() && count > 0 {
            self.rows = self.rows_within(count, &at, x, margin);
        }
        let (mut deepest, mut deepest_fe) = (0.0f64, 0.0f64);
        for r in &self.rows {
            match r.point {
                Point::Sphere(s) => deepest = deepest.max(-r.gap / de.radius[s as usize]),
                Point::Node(_) => deepest_fe = deepest_fe.max(-r.gap),
            }
        }
        self.report.rows = self.rows.len() as u64;
        self.report.deepest = deepest;
        self.report.deepest_fe = deepest_fe;
        self.rows.len() as u64
    }

    /// The rows of the `count` points (`at`: centre and radius of point i, the DEs first)
    /// within `margin` of the faces, the FE nodes at `x`.
    fn rows_within(
        &self,
        count: usize,
        at: &(dyn Fn(usize) -> (V3, f64) + Sync),
        x: &[V3],
        margin: f64,
    ) -> Vec<Row> {
        let nde = count - self.surface.node.len();
        let rmax = (0..count).map(|i| at(i).1).fold(0.0, f64::max);
        let top: Vec<(V3, f64)> = self
            .faces
            .par_iter()
            .map(|f| pinball::pinball(f, x))
            .collect();
        let reach = top.iter().map(|t| t.1).fold(0.0, f64::max) + rmax + margin;
        // the points within reach of the surfaces' box, in a grid of cells of side
        // 2·rmax + margin
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (c, _) in &top {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - reach);
                hi[k] = hi[k].max(c[k] + reach);
            }
        }
        let near: Vec<u32> = (0..count as u32)
            .filter(|&i| {
                let p = at(i as usize).0;
                (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k])
            })
            .collect();
        if near.is_empty() {
            return vec![];
        }
        let mut side = (2.0 * rmax + margin).max(f64::MIN_POSITIVE);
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
            .map(|&i| (key(cell(at(i as usize).0)), i))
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
                            for &(_, p) in &grid[from..to] {
                                let p = p as usize;
                                let (xs, rs) = at(p);
                                let reach = r + rs + margin;
                                if norm2(sub(xs, c)) >= reach * reach {
                                    continue;
                                }
                                let point = if p < nde {
                                    Point::Sphere(p as u32)
                                } else if self.admits(p - nde, f) {
                                    Point::Node(self.surface.node[p - nde])
                                } else {
                                    continue;
                                };
                                out.extend(self.row(f, fi as u32, point, (xs, rs), x, margin));
                            }
                        }
                    }
                }
                out
            })
            .collect();
        // a point meets the surface where its distance to it is least: the row of a face
        // whose closest point is on an edge or a corner of a nearer row's face is no contact
        // of its own (the same edge seen from the neighbour, or a neighbour's edge near the
        // face), nor is one whose normal is within 18° of a nearer row's (the rim of a
        // neighbour on a flat or gently curved surface, seen slightly askew: its tilted normal
        // would read sliding as closing)
        let mut rows = rows.concat();
        rows.sort_by(|a, b| {
            (a.point, a.gap, a.face)
                .partial_cmp(&(b.point, b.gap, b.face))
                .expect("finite gaps")
        });
        let mut kept: Vec<Row> = Vec::with_capacity(rows.len());
        let mut first = 0;
        for r in rows {
            if kept.get(first).is_none_or(|k| k.point != r.point) {
                first = kept.len();
            }
            let has = |k: &Row, n: u32| {
                let f = &self.faces[k.face as usize];
                f.nodes[..f.corners as usize].contains(&n)
            };
            let nearer = &kept[first..];
            let along = |k: &Row| dot(k.n, r.n) > ALONG;
            let shadowed = match r.feature {
                Feature::Interior(_) => false,
                Feature::Edge(a, b) => nearer.iter().any(|k| (has(k, a) && has(k, b)) || along(k)),
                Feature::Corner(a) => nearer.iter().any(|k| has(k, a) || along(k)),
            };
            if !shadowed {
                kept.push(r);
            }
        }
        kept.sort_by_key(|r| (r.point, r.face));
        kept
    }

    /// The row of `point` (centre and radius `xs`, `rs`) and face `f` (index `fi`) if the
    /// point is within `margin` of it.
    fn row(
        &self,
        f: &Face,
        fi: u32,
        point: Point,
        (xs, rs): (V3, f64),
        x: &[V3],
        margin: f64,
    ) -> Option<Row> {
        let (w, feature) = pinball::closest_on_face(f, fi, xs, x);
        let d = sub(xs, pinball::point(f, &w, x));
        let normal = pinball::normal(f, x);
        let across = dot(d, normal);
        // a point meets the face at its closest point (rounded at edges and corners), but a
        // node just past the face's rim, within its skin, meets it along the face's normal
        // (node to segment: no bump where a node's pinball passes the edge of a flat
        // surface)
        let rim = matches!(
            (point, feature),
            (Point::Node(_), Feature::Edge(..) | Feature::Corner(_))
        ) && norm2(d) - across * across <= RIM * RIM * pinball::area(f, x);
        let (dist, n) = if rim {
            (across.abs(), scale(normal, across.signum()))
        } else {
            let dist = norm2(d).sqrt();
            (dist, scale(d, 1.0 / dist))
        };
        let gap = dist - rs - f.min_radius;
        // a solid's face does not hold a point that is past its plane
        let behind = f.min_radius == 0.0 && across <= 0.0;
        if gap >= margin || behind || dist == 0.0 {
            return None;
        }
        Some(Row {
            point,
            face: fi,
            feature,
            w,
            n,
            gap,
            k: f.stiffness,
        })
    }

    /// The free rigid body moving point `p` (None: a DE, or a node moving on its own).
    fn body_of_point(&self, p: Point) -> Option<u32> {
        match p {
            Point::Sphere(_) => None,
            Point::Node(i) => self.body_of_part[self.surface.part_of(i) as usize],
        }
    }

    /// The DEs, FE nodes and free rigid bodies of `rows`, each sorted.
    fn members(&self, rows: &[Row]) -> Members {
        let mut m = Members::default();
        for r in rows {
            match (r.point, self.body_of_point(r.point)) {
                (Point::Sphere(s), _) => m.spheres.push(s),
                (Point::Node(_), Some(b)) => m.bodies.push(b),
                (Point::Node(i), None) => m.nodes.push(i),
            }
            let f = &self.faces[r.face as usize];
            match self.body_of_part[f.part as usize] {
                Some(b) => m.bodies.push(b),
                None => m.nodes.extend_from_slice(&f.nodes[..f.corners as usize]),
            }
        }
        for v in [&mut m.spheres, &mut m.nodes, &mut m.bodies] {
            v.sort_unstable();
            v.dedup();
        }
        m
    }

    /// The two sides of row `r` in the solve, with the local indices of `m` and the inverse
    /// inertia `inv_inertia(k)` of its k-th body.
    fn local(
        &self,
        r: &Row,
        m: &Members,
        de: &Spheres,
        fe: &FeSystem,
        inv_inertia: &dyn Fn(usize) -> M3,
    ) -> Local {
        let inv = inverse_masses;
        let body = |b: u32, p: V3| {
            let k = m.bodies.binary_search(&b).expect("a row's body");
            let body = &fe.bodies[b as usize];
            Side::Body {
                b: k,
                arm: sub(p, body.centre),
                inv_mass: 1.0 / body.mass,
                inv_inertia: inv_inertia(k),
            }
        };
        let nodes = |ids: &[u32], w: Weights| {
            let mut local = [0usize; 4];
            let mut inv_n = [[0.0; 3]; 4];
            for (a, &i) in ids.iter().enumerate() {
                local[a] = m.nodes.binary_search(&i).expect("a row's node");
                inv_n[a] = inv(fe.mass[i as usize], fe.blocked[i as usize], 0);
            }
            Side::Nodes {
                nodes: local,
                corners: ids.len(),
                w,
                inv: inv_n,
            }
        };
        let a = match (r.point, self.body_of_point(r.point)) {
            (Point::Sphere(s), _) => {
                let s = s as usize;
                Side::Sphere {
                    s: m.spheres.binary_search(&(s as u32)).expect("a row's DE"),
                    inv: inv(de.mass[s], de.blocked[s], 0),
                    inv_rot: std::array::from_fn(|c| {
                        inv(1.0, de.blocked[s], 3)[c] / de.inertia[s][c]
                    }),
                    arm: scale(r.n, -de.radius[s]),
                }
            }
            (Point::Node(i), Some(b)) => body(b, fe.pos[i as usize]),
            (Point::Node(i), None) => nodes(&[i], [1.0, 0.0, 0.0, 0.0]),
        };
        let f = &self.faces[r.face as usize];
        let b = match self.body_of_part[f.part as usize] {
            Some(b) => body(b, pinball::point(f, &r.w, &fe.pos)),
            None => nodes(&f.nodes[..f.corners as usize], r.w),
        };
        let mut l = Local { a, b, wn: 0.0 };
        l.wn = l.compliance(r.n, false);
        l
    }

    /// The smallest critical time step 2/√(k·W) of the penalty springs of the rows in contact
    /// (`formed_only`: of those that formed at this step, the others skipped before their W
    /// is computed); None: no such row [s].
    fn spring_dt(&self, de: &Spheres, fe: &FeSystem, formed_only: bool) -> Option<f64> {
        let penalty = matches!(&self.spec, Some(s) if s.method == ContactMethod::Penalty);
        if !penalty {
            return None;
        }
        let last = &self.state.last;
        let formed = |r: &Row| {
            last.binary_search_by_key(&(r.point, r.face), |a| (a.point, a.face))
                .is_err()
        };
        let rows: Vec<Row> = self
            .rows
            .iter()
            .filter(|r| r.gap < 0.0 && (!formed_only || formed(r)))
            .copied()
            .collect();
        let m = self.members(&rows);
        let inertia = |k: usize| fe.bodies[m.bodies[k] as usize].world_inverse_inertia();
        let mut least = None::<f64>;
        for r in &rows {
            // W = n·M_a⁻¹·n + n·M_b⁻¹·n of the row's sides
            let w = self.local(r, &m, de, fe, &inertia).wn;
            if w > 0.0 {
                let dt = 2.0 / (r.k * w).sqrt();
                least = Some(least.map_or(dt, |l| l.min(dt)));
            }
        }
        least
    }

    /// The critical time step of the penalty springs in contact (∞: none) [s].
    pub fn dt_crit(&self, de: &Spheres, fe: &FeSystem) -> f64 {
        self.spring_dt(de, fe, false).unwrap_or(f64::INFINITY)
    }

    /// The critical time step of the penalty springs that formed at this step (None: none) [s]:
    /// the check's tripwire, made at every step, so the rows in contact before are skipped.
    pub fn formed_dt_crit(&self, de: &Spheres, fe: &FeSystem) -> Option<f64> {
        self.spring_dt(de, fe, true)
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
        let m = self.members(&self.rows);
        let kick = |v: V3, f: V3, m: f64, blocked: u8| -> V3 {
            std::array::from_fn(|c| {
                if blocked & (DOF_X << c) != 0 {
                    v[c]
                } else {
                    v[c] + h * (f[c] / m + gravity[c])
                }
            })
        };
        let mut us: Vec<V3> = m
            .spheres
            .iter()
            .map(|&s| {
                let s = s as usize;
                kick(de.vel[s], de_force[s], de.mass[s], de.blocked[s])
            })
            .collect();
        let mut ws: Vec<V3> = m
            .spheres
            .iter()
            .map(|&s| {
                let s = s as usize;
                let i = inverse_masses(1.0, de.blocked[s], 3);
                std::array::from_fn(|c| {
                    de.ang_vel[s][c] + h * i[c] * de_torque[s][c] / de.inertia[s][c]
                })
            })
            .collect();
        let mut un: Vec<V3> = m
            .nodes
            .iter()
            .map(|&i| {
                let i = i as usize;
                kick(fe.vel[i], fe.force[i], fe.mass[i], fe.blocked[i])
            })
            .collect();
        let kicks: Vec<FreeKick> = m
            .bodies
            .iter()
            .map(|&b| {
                fe.bodies[b as usize].free_kick(&fe.pos, &fe.force, &fe.torque, gravity, dt, h)
            })
            .collect();
        let mut ub: Vec<V3> = kicks.iter().map(|k| k.velocity).collect();
        let mut wb: Vec<V3> = kicks.iter().map(|k| k.angular_velocity).collect();
        let inertia = |k: usize| kicks[k].inv_inertia;
        let local: Vec<Local> = self
            .rows
            .iter()
            .map(|r| self.local(r, &m, de, fe, &inertia))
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
        // the multipliers' target ġ: a gap closes at most to contact, a penetration found at
        // t_n is held, not pushed out (that would give energy from nowhere); with Newton's
        // restitution e, a row that closed at the last step at the normal speed a leaves at
        // −e·a, and one that closes now keeps its a for the next step
        let restitution = if lagrange { spec.restitution } else { 0.0 };
        let (target, approach): (Vec<f64>, Vec<f64>) = rows
            .iter()
            .zip(&local)
            .map(|(r, l)| {
                let hold = -r.gap.max(0.0) / dt;
                if restitution == 0.0 {
                    return (hold, 0.0);
                }
                let last = &self.state.last;
                match last.binary_search_by_key(&(r.point, r.face), |a| (a.point, a.face)) {
                    Ok(i) if last[i].approach < 0.0 => {
                        (hold.max(-restitution * last[i].approach), 0.0)
                    }
                    Ok(_) => (hold, 0.0),
                    Err(_) => (hold, dot(r.n, l.relative(&v, false)).min(0.0)),
                }
            })
            .unzip();
        if !lagrange {
            for k in 0..rows.len() {
                if lam[k] > 0.0 {
                    local[k].apply(&mut v, scale(rows[k].n, lam[k]), false, h);
                }
            }
        }
        let scale_v = rows
            .iter()
            .enumerate()
            .map(|(k, r)| norm2(local[k].relative(&v, true)).sqrt() + (r.gap / dt).abs())
            .fold(0.0, f64::max);
        let mut sweeps = 0;
        if lagrange || mu > 0.0 {
            for _ in 0..MAX_SWEEPS {
                sweeps += 1;
                let mut change = 0.0f64;
                for k in 0..rows.len() {
                    let (r, l) = (&rows[k], &local[k]);
                    if lagrange && l.wn > 0.0 {
                        let gdot = dot(r.n, l.relative(&v, false));
                        let new = (lam[k] + (target[k] - gdot) / (h * l.wn)).max(0.0);
                        let d = new - lam[k];
                        if d != 0.0 {
                            l.apply(&mut v, scale(r.n, d), false, h);
                            lam[k] = new;
                            change = change.max((d * h * l.wn).abs());
                        }
                    }
                    if mu > 0.0 && (lam[k] > 0.0 || tau[k] != [0.0; 3]) {
                        let rel = l.relative(&v, true);
                        let vt = sub(rel, scale(r.n, dot(r.n, rel)));
                        let speed = norm2(vt).sqrt();
                        let mut want = tau[k];
                        if speed > 0.0 {
                            let t = scale(vt, 1.0 / speed);
                            let wt = l.compliance(t, true);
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
                            l.apply(&mut v, d, true, h);
                            tau[k] = want;
                            change = change.max(h * norm2(d).sqrt() * l.wn);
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
        let mut pairs: BTreeMap<(Option<u32>, u32), V3> = BTreeMap::new();
        let mut book = |from: Option<u32>, on: u32, f: V3| {
            let p = pairs.entry((from, on)).or_insert([0.0; 3]);
            *p = add(*p, f);
        };
        for (k, r) in rows.iter().enumerate() {
            if lam[k] == 0.0 && tau[k] == [0.0; 3] {
                continue;
            }
            let f = &self.faces[r.face as usize];
            let normal = scale(r.n, lam[k]);
            let total = add(normal, tau[k]);
            let arm = match local[k].a {
                Side::Sphere { arm, .. } => arm,
                _ => [0.0; 3],
            };
            let from = match r.point {
                Point::Sphere(s) => {
                    let s = s as usize;
                    de_force[s] = add(de_force[s], total);
                    de_torque[s] = add(de_torque[s], cross(arm, tau[k]));
                    None
                }
                Point::Node(i) => {
                    let fi = &mut fe.force[i as usize];
                    *fi = add(*fi, total);
                    let p = self.surface.part_of(i);
                    on_part[p as usize] = add(on_part[p as usize], total);
                    if p != f.part {
                        book(Some(f.part), p, total);
                    }
                    Some(p)
                }
            };
            for a in 0..f.corners as usize {
                let fi = &mut fe.force[f.nodes[a] as usize];
                for c in 0..3 {
                    fi[c] -= r.w[a] * total[c];
                }
            }
            let minus = scale(total, -1.0);
            let p = &mut on_part[f.part as usize];
            *p = add(*p, minus);
            if from != Some(f.part) {
                book(from, f.part, minus);
            }
            applied.push(Applied {
                point: r.point,
                face: r.face,
                w: r.w,
                arm,
                normal,
                tangential: tau[k],
                approach: approach[k],
            });
        }
        self.report.pairs = pairs
            .into_iter()
            .map(|((from, on), force)| PairForce { from, on, force })
            .collect();
        if track_energy {
            // the works at v_{n−½} (the velocities now): this step's back half, the last
            // step's forward half
            let faces = &self.faces;
            let work = |a: &Applied, h: f64| -> (f64, f64) {
                let f = &faces[a.face as usize];
                let (mut v, mut vc) = match a.point {
                    Point::Sphere(s) => {
                        let s = s as usize;
                        (de.vel[s], add(de.vel[s], cross(de.ang_vel[s], a.arm)))
                    }
                    Point::Node(i) => (fe.vel[i as usize], fe.vel[i as usize]),
                };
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

/// The DEs, FE nodes and free rigid bodies some rows hold (global indices, sorted): the
/// local indices of the solve.
#[derive(Debug, Default)]
struct Members {
    spheres: Vec<u32>,
    nodes: Vec<u32>,
    bodies: Vec<u32>,
}

/// One side of a row in the multipliers' solve (local indices of [`Members`]).
enum Side {
    /// A DE: its inverse masses and inverse inertias per DOF, the arm from its centre to its
    /// contact point [m].
    Sphere {
        s: usize,
        inv: V3,
        inv_rot: V3,
        arm: V3,
    },
    /// FE nodes (one, or a face's), the point's weights over them, their inverse masses per
    /// DOF.
    Nodes {
        nodes: [usize; 4],
        corners: usize,
        w: Weights,
        inv: [V3; 4],
    },
    /// A free rigid body: the contact point's arm from its centre, the inverse mass and the
    /// inverse inertia of the body's kick.
    Body {
        b: usize,
        arm: V3,
        inv_mass: f64,
        inv_inertia: M3,
    },
}

impl Side {
    /// The side's compliance along `d` [1/kg], with a DE's rotation when `turn` (a force at
    /// its contact point).
    fn compliance(&self, d: V3, turn: bool) -> f64 {
        match self {
            Side::Sphere {
                inv, inv_rot, arm, ..
            } => {
                weighted(d, *inv)
                    + if turn {
                        weighted(cross(*arm, d), *inv_rot)
                    } else {
                        0.0
                    }
            }
            Side::Nodes {
                corners, w, inv, ..
            } => (0..*corners)
                .map(|a| w[a] * w[a] * weighted(d, inv[a]))
                .sum::<f64>(),
            Side::Body {
                arm,
                inv_mass,
                inv_inertia,
                ..
            } => {
                let ad = cross(*arm, d);
                inv_mass + dot(ad, mul(inv_inertia, ad))
            }
        }
    }

    /// The velocity of the side's point (a DE's contact point when `spin`).
    fn velocity(&self, v: &Velocities, spin: bool) -> V3 {
        match self {
            Side::Sphere { s, arm, .. } => {
                if spin {
                    add(v.us[*s], cross(v.ws[*s], *arm))
                } else {
                    v.us[*s]
                }
            }
            Side::Nodes {
                nodes, corners, w, ..
            } => (0..*corners).fold([0.0; 3], |acc, a| add(acc, scale(v.un[nodes[a]], w[a]))),
            Side::Body { b, arm, .. } => add(v.ub[*b], cross(v.wb[*b], *arm)),
        }
    }

    /// A force `f` on the side's point (a DE's contact point when `turn`): the velocity
    /// changes over the step h.
    fn push(&self, v: &mut Velocities, f: V3, turn: bool, h: f64) {
        match self {
            Side::Sphere {
                s,
                inv,
                inv_rot,
                arm,
            } => {
                for c in 0..3 {
                    v.us[*s][c] += h * f[c] * inv[c];
                }
                if turn {
                    let t = cross(*arm, f);
                    for c in 0..3 {
                        v.ws[*s][c] += h * t[c] * inv_rot[c];
                    }
                }
            }
            Side::Nodes {
                nodes,
                corners,
                w,
                inv,
            } => {
                for a in 0..*corners {
                    for c in 0..3 {
                        v.un[nodes[a]][c] += h * w[a] * f[c] * inv[a][c];
                    }
                }
            }
            Side::Body {
                b,
                arm,
                inv_mass,
                inv_inertia,
            } => {
                let dw = mul(inv_inertia, cross(*arm, f));
                for c in 0..3 {
                    v.ub[*b][c] += h * f[c] * inv_mass;
                    v.wb[*b][c] += h * dw[c];
                }
            }
        }
    }
}

/// A row's two sides in the multipliers' solve: the point (a) and the face (b).
struct Local {
    a: Side,
    b: Side,
    /// The normal compliance W [1/kg].
    wn: f64,
}

impl Local {
    /// The row's compliance along `d` [1/kg] (the DE's rotation when `turn`).
    fn compliance(&self, d: V3, turn: bool) -> f64 {
        self.a.compliance(d, turn) + self.b.compliance(d, turn)
    }

    /// The point's velocity (at a DE's contact point when `spin`) less the face's.
    fn relative(&self, v: &Velocities, spin: bool) -> V3 {
        sub(self.a.velocity(v, spin), self.b.velocity(v, spin))
    }

    /// A force `f` on the point (at a DE's contact point when `turn`), −f on the face.
    fn apply(&self, v: &mut Velocities, f: V3, turn: bool, h: f64) {
        self.a.push(v, f, turn, h);
        self.b.push(v, scale(f, -1.0), turn, h);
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
