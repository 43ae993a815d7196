//! The bridging domain between DEs and 4-node tetrahedra (Xiao & Belytschko 2004; Frangin,
//! Marin & Daudeville 2006 for DEs and tetrahedra).
//!
//! **Weighted energies.** Across the overlap the FE weight η(x) ramps from 0 (DE side) to 1
//! (FE side) ([`crate::scene::bridging`]); each side's energy is weighted by its own weight
//! at its own points, clipped at ε so that no mass vanishes: the DE masses and inertias by
//! w_DE = 1 − η at their centres, the cohesive links by w_DE at their midpoints at t = 0
//! ([`crate::de::DeSystem::weigh`]), the FE lumped masses by w_FE = η at the nodes and the
//! element forces and energies by w_FE at the centroids (the one integration point of a T4,
//! [`crate::fe::FeSystem::weigh`]). Gravity acts on the weighted masses.
//!
//! **Constraints.** Every DE i of the overlap (η > 0, found at set-up inside element e of the
//! part, shape functions N_ia = its barycentric coordinates) moves with the FE interpolation:
//! g_i = v_i − Σ_a N_ia·v_a = 0, G the operator. After the predict phase the velocities v*
//! violate it by G·v*; the multipliers λ (impulses [N·s]) solve
//!
//!   A·λ = G·v*,  A = G·M⁻¹·Gᵀ,  A_ij = δ_ij/m_i + Σ_a N_ia·N_ja/m_a,
//!
//! and correct both sides, v_i ← v_i − λ_i/m_i, v_a ← v_a + Σ_i N_ia·λ_i/m_a, per component
//! (a blocked DOF has 1/m = 0: it keeps its velocity). A depends on the masses and the shape
//! functions only, both fixed at set-up, so it is factored once ([`super::spd`]); each step
//! solves it for the three components (one factorisation when no DOF of the zone is blocked).
//!
//! **The node system.** With D = diag(1/m_i) and W = diag(1/m_a) over the free nodes,
//! A = D + N·W·Nᵀ, and Woodbury's identity gives
//!
//!   A⁻¹ = D⁻¹ − D⁻¹·N·K⁻¹·Nᵀ·D⁻¹,  K = W⁻¹ + Nᵀ·D⁻¹·N,  K_ab = δ_ab·m_a + Σ_i N_ia·N_ib·m_i,
//!
//! so λ = y − D⁻¹·N·u with y = D⁻¹·G·v* and K·u = Nᵀ·y. K is the nodes' mass with the tied
//! DEs' masses projected on them: one row per node of the overlap (fewer than its DEs), its
//! pattern the element mesh's (a node couples with the nodes of its elements), where A
//! couples every two DEs whose elements share a node. A component in which a DE of the zone
//! is blocked (D singular) solves A itself.
//!
//! **Momentum** is exchanged exactly: the corrections add −Σ_i λ_i + Σ_i λ_i·Σ_a N_ia = 0
//! since Σ_a N_ia = 1. **Energy**: the leapfrog's kinetic energy of t_n,
//! ½·m·v_{n−½}·v_{n+½}, changes by ½·m·v_{n−½}·Δv = −½·λ·G·v_{n−½}, which is the work of the
//! constraint impulses in the leapfrog's quadrature: zero once the velocities were
//! constrained at the step before (the constraints are workless). The zone books that change
//! in the kinetic energy and the forward halves ½·(F + m·g)·Δv·h of the gathered forces and
//! gravity on the corrected velocities, so that the balance stays closed to round-off.
//! Non-viscous damping is refused with a zone (v_{n−½} is recovered as v* − h·(F/m + g)).

use super::spd::SpdSolver;
use super::VelocityCorrection;
use crate::core::error::{FracasError, Result};
use crate::core::vec3::{cross, dot, sub, V3};
use crate::de::DeSystem;
use crate::fe::FeSystem;
use crate::scene::bridging::{BridgeSpec, OverlapDe};
use crate::state::energy::Energy;
use crate::state::kinematics::{Points, DOF_X};
use crate::system::StepCtx;

/// The multiplier system of one blocking pattern, factored.
#[derive(Debug, Clone)]
enum System {
    /// A itself (a DE of the zone is blocked in the component); `idle`: the rows whose A_ii
    /// is 0 (the DE and all its nodes blocked: nothing to correct).
    Direct { a: SpdSolver, idle: Vec<bool> },
    /// The node system K (module doc): `m` the rows' DE masses, `slots` the K rows of each
    /// row's four nodes (`BLOCKED` for a blocked node).
    Nodes {
        k: SpdSolver,
        m: Vec<f64>,
        slots: Vec<[u32; 4]>,
    },
}

/// The slot of a blocked node in [`System::Nodes`].
const BLOCKED: u32 = u32::MAX;

impl System {
    /// Whether row r has nothing to correct.
    #[inline]
    fn idle(&self, r: usize) -> bool {
        match self {
            System::Direct { idle, .. } => idle[r],
            System::Nodes { .. } => false,
        }
    }

    /// Solves A·λ = b in place for the `cols` right-hand sides stored one after the other in
    /// `b` (each of the zone's row count), `shape` the rows' shape functions and `z` scratch.
    fn solve(&mut self, b: &mut [f64], cols: usize, shape: &[OverlapDe], z: &mut Vec<f64>) {
        match self {
            System::Direct { a, .. } => a.solve_columns(b, cols),
            System::Nodes { k, m, slots } => {
                let (n, nk) = (m.len(), k.len());
                z.clear();
                z.resize(cols * nk, 0.0);
                for j in 0..cols {
                    let (b, z) = (&mut b[j * n..(j + 1) * n], &mut z[j * nk..(j + 1) * nk]);
                    // y = D⁻¹·b, then Nᵀ·y, in row order
                    for r in 0..n {
                        b[r] *= m[r];
                        for (&q, &l) in slots[r].iter().zip(&shape[r].shape) {
                            if q != BLOCKED {
                                z[q as usize] += l * b[r];
                            }
                        }
                    }
                }
                if nk > 0 {
                    k.solve_columns(z, cols);
                }
                for j in 0..cols {
                    let (b, u) = (&mut b[j * n..(j + 1) * n], &z[j * nk..(j + 1) * nk]);
                    for r in 0..n {
                        let mut nu = 0.0;
                        for (&q, &l) in slots[r].iter().zip(&shape[r].shape) {
                            if q != BLOCKED {
                                nu += l * u[q as usize];
                            }
                        }
                        b[r] -= m[r] * nu;
                    }
                }
            }
        }
    }
}

/// The rows of a factored A (`entries`: its lower triangle) along which it is singular to
/// working precision, worst first: A·x = A·e solved for a fixed e of entries in [0.5, 1.5]
/// gives x = e to round-off where A is well conditioned, and errors of order 1 along its null
/// space (empty: none above 1e-6).
fn dependent_rows(a: &mut SpdSolver, entries: &[(usize, usize, f64)]) -> Vec<usize> {
    let n = a.len();
    let e: Vec<f64> = (0..n)
        .map(|r| 1.0 + 0.5 * (r as f64 * 0.618).sin())
        .collect();
    let mut x = vec![0.0; n];
    for &(r, q, v) in entries {
        x[r] += v * e[q];
        if r != q {
            x[q] += v * e[r];
        }
    }
    a.solve(&mut x);
    let mut bad: Vec<(f64, usize)> = (0..n)
        .map(|r| ((x[r] - e[r]).abs(), r))
        .filter(|&(d, _)| d > 1e-6 || d.is_nan())
        .collect();
    bad.sort_by(|p, q| q.0.total_cmp(&p.0).then(p.1.cmp(&q.1)));
    bad.into_iter().map(|(_, r)| r).collect()
}

/// Barycentric coordinates below this are outside an element [-].
const INSIDE: f64 = -1e-9;

/// One bridging zone between the DEs and an FE part of tetrahedra.
#[derive(Debug, Clone)]
pub struct BridgingZone {
    /// Name in reports: the FE part.
    pub part: String,
    /// The overlap as found at t = 0 (what a scene written from the run carries): per
    /// constrained DE, the nodes of its element and their shape functions N_ia at it.
    pub overlap: Vec<OverlapDe>,
    /// The constrained DEs' rows, in the order of `overlap`.
    pub des: Vec<u32>,
    /// Which system each component uses.
    uses: [usize; 3],
    /// The factored system of each distinct blocking pattern.
    systems: Vec<System>,
    /// The FE nodes the constraints touch, increasing, and for each its (row, N_ia) entries
    /// in row order (`touched[k]`'s are `entries[start[k]..start[k + 1]]`).
    touched: Vec<u32>,
    start: Vec<usize>,
    entries: Vec<(u32, f64)>,
    /// Scratch: the three components' right-hand sides, then their multipliers.
    rhs: Vec<f64>,
    /// Scratch: the node system's right-hand sides, then its solutions.
    scratch: Vec<f64>,
    /// Gravity [m/s²].
    gravity: V3,
    /// The multipliers of the last correction (impulses) [N·s].
    pub lambda: Vec<V3>,
    /// max_i |g_i(v*)| at the last correction: the prediction's violation [m/s].
    pub violation: f64,
}

/// The element of `conn` (4 nodes each, at `pos`) that holds `x`, with its barycentric
/// coordinates: the first in element order among those of `cells` (candidates).
fn locate(x: V3, cells: &[u32], conn: &[u32], pos: &[V3]) -> Option<(usize, [f64; 4])> {
    cells.iter().find_map(|&e| {
        let n = &conn[4 * e as usize..4 * e as usize + 4];
        let p = |a: usize| pos[n[a] as usize];
        let (d1, d2, d3, r) = (
            sub(p(1), p(0)),
            sub(p(2), p(0)),
            sub(p(3), p(0)),
            sub(x, p(0)),
        );
        let vol = dot(d1, cross(d2, d3));
        let l1 = dot(r, cross(d2, d3)) / vol;
        let l2 = dot(d1, cross(r, d3)) / vol;
        let l3 = dot(d1, cross(d2, r)) / vol;
        let l = [1.0 - l1 - l2 - l3, l1, l2, l3];
        l.iter().all(|&c| c >= INSIDE).then_some((e as usize, l))
    })
}

/// A uniform grid of the elements' bounding boxes: for a point, the elements whose box holds
/// its cell.
struct ElementGrid {
    lo: V3,
    size: f64,
    n: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl ElementGrid {
    fn new(conn: &[u32], pos: &[V3]) -> ElementGrid {
        let ne = conn.len() / 4;
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut extent = 0.0;
        let boxes: Vec<(V3, V3)> = conn
            .chunks_exact(4)
            .map(|c| {
                let (mut a, mut b) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for &i in c {
                    for k in 0..3 {
                        a[k] = a[k].min(pos[i as usize][k]);
                        b[k] = b[k].max(pos[i as usize][k]);
                    }
                }
                for k in 0..3 {
                    lo[k] = lo[k].min(a[k]);
                    hi[k] = hi[k].max(b[k]);
                    extent += b[k] - a[k];
                }
                (a, b)
            })
            .collect();
        let size = (extent / (3.0 * ne.max(1) as f64)).max(1e-300);
        let n = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / size) as usize + 1).min(1 << 10));
        let size = (0..3)
            .map(|k| (hi[k] - lo[k]) / n[k] as f64)
            .fold(size, f64::max);
        let mut g = ElementGrid {
            lo,
            size,
            n,
            cells: vec![vec![]; n[0] * n[1] * n[2]],
        };
        for (e, (a, b)) in boxes.iter().enumerate() {
            let (ca, cb) = (g.cell(*a), g.cell(*b));
            for i in ca[0]..=cb[0] {
                for j in ca[1]..=cb[1] {
                    for k in ca[2]..=cb[2] {
                        let c = (i * g.n[1] + j) * g.n[2] + k;
                        g.cells[c].push(e as u32);
                    }
                }
            }
        }
        g
    }

    fn cell(&self, x: V3) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            let c = ((x[k] - self.lo[k]) / self.size).floor();
            (c.max(0.0) as usize).min(self.n[k] - 1)
        })
    }

    fn at(&self, x: V3) -> &[u32] {
        let c = self.cell(x);
        &self.cells[(c[0] * self.n[1] + c[1]) * self.n[2] + c[2]]
    }
}

/// The DEs of `de` where η > 0 (rows increasing), each in the first element of `conn`
/// (at `pos`) that holds it, with its weight: a DE there outside every element, or of a bar,
/// is an error naming it.
fn find_overlap(
    k: usize,
    spec: &BridgeSpec,
    de: &DeSystem,
    conn: &[u32],
    pos: &[V3],
) -> Result<Vec<OverlapDe>> {
    let field = |f: &str| format!("fe.bridges[{k}].{f}");
    let grid = ElementGrid::new(conn, pos);
    let s = &de.spheres;
    let bars: std::collections::BTreeSet<u32> = de
        .beams()
        .pairs
        .iter()
        .chain(de.interfaces().pairs.iter())
        .flatten()
        .copied()
        .collect();
    let mut out = vec![];
    for i in 0..s.len() {
        let x = s.pos[i];
        let eta = spec.ramp.eta(x);
        if eta <= 0.0 {
            continue;
        }
        if bars.contains(&(i as u32)) {
            return Err(FracasError::scene(
                field("ramp"),
                Some(s.id[i]),
                format!("a DE of a bar at {x:?} in the overlap (eta = {eta})"),
                "an overlap of concrete DEs only (bars are not bridged yet)",
            ));
        }
        let (e, l) = locate(x, grid.at(x), conn, pos).ok_or_else(|| {
            FracasError::scene(
                field("part"),
                Some(s.id[i]),
                format!(
                    "the DE at {x:?} (eta = {eta}) inside no element of {:?}",
                    spec.part
                ),
                "every DE where eta > 0 inside an element of the bridged part",
            )
        })?;
        let c = &conn[4 * e..4 * e + 4];
        out.push(OverlapDe {
            id: s.id[i],
            nodes: [c[0], c[1], c[2], c[3]],
            shape: l,
            weight: spec.w_de(x),
        });
    }
    Ok(out)
}

impl BridgingZone {
    /// Zone `k` of the scene (`spec`, validated): finds the DEs where η > 0 inside the
    /// elements of its part (a DE there outside every element is an error naming it), weighs
    /// both sides (the cohesive links too when `weigh_links`: a fresh run; a resumed run's
    /// links carry their weights) and factors the multiplier system.
    pub fn new(
        k: usize,
        spec: &BridgeSpec,
        de: &mut DeSystem,
        fe: &mut FeSystem,
        weigh_links: bool,
        gravity: V3,
    ) -> Result<BridgingZone> {
        let field = |f: &str| format!("fe.bridges[{k}].{f}");
        let g = fe
            .groups
            .iter()
            .position(|g| g.name == spec.part)
            .ok_or_else(|| FracasError::scene(field("part"), None, &spec.part, "an FE part"))?;
        let grp = &fe.groups[g];
        let overlap = if spec.overlap.is_empty() {
            find_overlap(k, spec, de, &grp.conn, &fe.pos)?
        } else {
            spec.overlap.clone()
        };
        // (a DE where η > 0 inside an element has a node of it where η > 0 too: an affine
        // ramp is largest at a vertex, so an overlap with DEs and no node cannot pass here)
        if overlap.is_empty() {
            return Err(FracasError::scene(
                field("ramp"),
                None,
                format!("{:?}: no DE where eta > 0", spec.ramp),
                format!(
                    "an overlap holding DEs (eta > 0 at their centres) inside {:?}",
                    spec.part
                ),
            ));
        }
        let s = &de.spheres;
        let row_of: std::collections::HashMap<u64, u32> =
            s.id.iter()
                .enumerate()
                .map(|(i, &id)| (id, i as u32))
                .collect();
        let mut w_de = vec![1.0; s.len()];
        let mut des = vec![];
        for o in &overlap {
            let &i = row_of.get(&o.id).ok_or_else(|| {
                FracasError::scene(field("overlap"), Some(o.id), "a DE id", "the id of a DE")
            })?;
            if let Some(&a) = o.nodes.iter().find(|&&a| a as usize >= fe.pos.len()) {
                return Err(FracasError::scene(
                    field("overlap"),
                    Some(o.id),
                    format!("node index {a}"),
                    format!("an index below the node count {}", fe.pos.len()),
                ));
            }
            des.push(i);
            w_de[i as usize] = o.weight;
        }
        // weights: DEs at their centres, links at their midpoints; nodes, element centroids
        let at_mid = |x: V3| spec.w_de(x);
        de.weigh(&w_de, weigh_links.then_some(&at_mid as &dyn Fn(V3) -> f64));
        let mut part_nodes: Vec<u32> = grp.conn.clone();
        part_nodes.sort_unstable();
        part_nodes.dedup();
        let node_w: Vec<(usize, f64)> = part_nodes
            .iter()
            .map(|&a| (a as usize, spec.w_fe(fe.pos[a as usize])))
            .collect();
        let elem_w: Vec<f64> = grp
            .conn
            .chunks_exact(4)
            .map(|c| {
                let x = c.iter().fold([0.0; 3], |x: V3, &a| {
                    let p = fe.pos[a as usize];
                    [x[0] + 0.25 * p[0], x[1] + 0.25 * p[1], x[2] + 0.25 * p[2]]
                });
                spec.w_fe(x)
            })
            .collect();
        fe.weigh(g, elem_w, &node_w);
        let mut z = BridgingZone::unfactored(spec.part.clone(), overlap, des, gravity);
        z.factor(
            &de.spheres.mass,
            &de.spheres.blocked,
            &fe.mass,
            &fe.blocked,
            k,
        )?;
        Ok(z)
    }

    /// The zone of the DEs at rows `des` tied as `overlap` says, before [`BridgingZone::factor`].
    fn unfactored(part: String, overlap: Vec<OverlapDe>, des: Vec<u32>, gravity: V3) -> Self {
        BridgingZone {
            part,
            overlap,
            lambda: vec![[0.0; 3]; des.len()],
            des,
            uses: [0; 3],
            systems: vec![],
            touched: vec![],
            start: vec![0],
            entries: vec![],
            rhs: vec![],
            scratch: vec![],
            gravity,
            violation: 0.0,
        }
    }

    /// The inverse masses of component c of the zone's DEs and of every FE node (0 where
    /// blocked).
    fn inverse_masses(
        &self,
        c: usize,
        m_de: &[f64],
        b_de: &[u8],
        m_fe: &[f64],
        b_fe: &[u8],
    ) -> (Vec<f64>, Vec<f64>) {
        let inv = |m: f64, b: u8| if b & (DOF_X << c) != 0 { 0.0 } else { 1.0 / m };
        let de = self
            .des
            .iter()
            .map(|&i| inv(m_de[i as usize], b_de[i as usize]))
            .collect();
        let fe = m_fe.iter().zip(b_fe).map(|(&m, &b)| inv(m, b)).collect();
        (de, fe)
    }

    /// Assembles and factors the multiplier system of each component (shared where the
    /// blocking is): the node system K, or A where a DE of the zone is blocked.
    fn factor(
        &mut self,
        m_de: &[f64],
        b_de: &[u8],
        m_fe: &[f64],
        b_fe: &[u8],
        k: usize,
    ) -> Result<()> {
        let n = self.des.len();
        let mut seen: Vec<(Vec<f64>, Vec<f64>)> = vec![];
        // the constraint rows of each node, in row order
        let mut rows_of: std::collections::BTreeMap<u32, Vec<(usize, f64)>> = Default::default();
        for (r, o) in self.overlap.iter().enumerate() {
            for (&a, &l) in o.nodes.iter().zip(&o.shape) {
                rows_of.entry(a).or_default().push((r, l));
            }
        }
        for (&a, rows) in &rows_of {
            self.touched.push(a);
            self.entries
                .extend(rows.iter().map(|&(r, l)| (r as u32, l)));
            self.start.push(self.entries.len());
        }
        for c in 0..3 {
            let inv = self.inverse_masses(c, m_de, b_de, m_fe, b_fe);
            if let Some(s) = seen.iter().position(|x| *x == inv) {
                self.uses[c] = s;
                continue;
            }
            let (inv_de, inv_fe) = &inv;
            let what = format!(
                "bridging zone {k} ({:?}) multipliers, component {c}",
                self.part
            );
            self.uses[c] = seen.len();
            if inv_de.iter().all(|&x| x > 0.0) {
                self.systems.push(self.node_system(inv_de, inv_fe, &what)?);
                seen.push(inv);
                continue;
            }
            let mut entries: Vec<(usize, usize, f64)> = (0..n).map(|r| (r, r, inv_de[r])).collect();
            for (&a, rows) in &rows_of {
                let ia = inv_fe[a as usize];
                if ia == 0.0 {
                    continue;
                }
                for (p, &(ri, li)) in rows.iter().enumerate() {
                    for &(rj, lj) in &rows[..=p] {
                        entries.push((ri.max(rj), ri.min(rj), li * lj * ia));
                    }
                }
            }
            let mut diag = vec![0.0; n];
            for &(r, q, v) in &entries {
                if r == q {
                    diag[r] += v;
                }
            }
            let idle: Vec<bool> = diag.iter().map(|&d| d == 0.0).collect();
            entries.extend((0..n).filter(|&r| idle[r]).map(|r| (r, r, 1.0)));
            let blocked: Vec<usize> = (0..n).filter(|&r| inv_de[r] == 0.0 && !idle[r]).collect();
            let singular = |rows: &[usize]| {
                let ids: Vec<u64> = rows.iter().take(8).map(|&r| self.overlap[r].id).collect();
                FracasError::scene(
                    format!("fe.bridges[{k}]"),
                    ids.first().copied(),
                    format!(
                        "a singular multiplier system in component {c} (part {:?}): the DEs \
                         {ids:?} ({} in all) are held in that component, and the free nodes \
                         of their elements cannot meet that many constraints",
                        self.part,
                        rows.len()
                    ),
                    "no more DEs blocked in a component than the free nodes of their \
                     elements can follow (free them, or block those nodes too)",
                )
            };
            let mut a = SpdSolver::factor(n, &entries, &what).map_err(|_| singular(&blocked))?;
            let dependent = dependent_rows(&mut a, &entries);
            if !dependent.is_empty() {
                return Err(singular(&dependent));
            }
            self.systems.push(System::Direct { a, idle });
            seen.push(inv);
        }
        Ok(())
    }

    /// The node system K = W⁻¹ + Nᵀ·D⁻¹·N over the free touched nodes (in increasing node
    /// order), factored, for the inverse masses `inv_de` (rows, all > 0) and `inv_fe` (nodes).
    fn node_system(&self, inv_de: &[f64], inv_fe: &[f64], what: &str) -> Result<System> {
        let mut slot_of = std::collections::HashMap::new();
        let mut entries = vec![];
        for &a in &self.touched {
            if inv_fe[a as usize] > 0.0 {
                let q = slot_of.len();
                slot_of.insert(a, q as u32);
                entries.push((q, q, 1.0 / inv_fe[a as usize]));
            }
        }
        let m: Vec<f64> = inv_de.iter().map(|&x| 1.0 / x).collect();
        let slots: Vec<[u32; 4]> = self
            .overlap
            .iter()
            .map(|o| o.nodes.map(|a| *slot_of.get(&a).unwrap_or(&BLOCKED)))
            .collect();
        for (r, (q, o)) in slots.iter().zip(&self.overlap).enumerate() {
            for p in 0..4 {
                for t in 0..=p {
                    if q[p] != BLOCKED && q[t] != BLOCKED {
                        let (i, j) = (q[p].max(q[t]), q[p].min(q[t]));
                        entries.push((i as usize, j as usize, o.shape[p] * o.shape[t] * m[r]));
                    }
                }
            }
        }
        let k = SpdSolver::factor(slot_of.len(), &entries, what)?;
        Ok(System::Nodes { k, m, slots })
    }

    /// max_i |v_i − Σ_a N_ia·v_a| over the components, for velocities `v_de` (DE rows) and
    /// `v_fe` (nodes) [m/s].
    pub fn residual(&self, v_de: &[V3], v_fe: &[V3]) -> f64 {
        let mut worst: f64 = 0.0;
        for (r, &i) in self.des.iter().enumerate() {
            for c in 0..3 {
                worst = worst.max(self.row(r, c, v_de[i as usize], v_fe).abs());
            }
        }
        worst
    }

    /// g_r(v) in component c.
    #[inline]
    fn row(&self, r: usize, c: usize, v_i: V3, v_fe: &[V3]) -> f64 {
        let (ns, ls) = (&self.overlap[r].nodes, &self.overlap[r].shape);
        let mut u = 0.0;
        for a in 0..4 {
            u += ls[a] * v_fe[ns[a] as usize][c];
        }
        v_i[c] - u
    }
}

/// The energy terms of a free DOF of mass `m` whose predicted velocity `v` (v*) is corrected
/// by `dv`, `f` its gathered force and `g` gravity: the change of the kinetic energy
/// ½·m·v_{n−½}·Δv with v_{n−½} = v* − h·(f/m + g), and of the forward halves of the pair
/// work ½·f·Δv·h and of the gravity work ½·m·g·Δv·h.
#[inline]
fn booked(m: f64, v: f64, f: f64, g: f64, dv: f64, h: f64) -> (f64, f64, f64) {
    let v_old = v - h * (f / m + g);
    (0.5 * m * v_old * dv, 0.5 * f * dv * h, 0.5 * m * g * dv * h)
}

impl VelocityCorrection for BridgingZone {
    fn name(&self) -> &'static str {
        "bridging"
    }

    fn correct(&mut self, a: Points, b: Points, ctx: &StepCtx, e: &mut Energy) -> Result<u64> {
        let n = self.des.len();
        if n == 0 {
            return Ok(0);
        }
        let h = 0.5 * (ctx.dt_prev + ctx.dt);
        // the right-hand sides G·v* of the three components, one after the other, solved
        // together where they share their factor
        let mut rhs = std::mem::take(&mut self.rhs);
        rhs.clear();
        for c in 0..3 {
            let sys = &self.systems[self.uses[c]];
            rhs.extend((0..n).map(|r| {
                if sys.idle(r) {
                    0.0
                } else {
                    self.row(r, c, a.vel[self.des[r] as usize], b.vel)
                }
            }));
        }
        let violation = rhs.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let mut z = std::mem::take(&mut self.scratch);
        if self.uses == [0; 3] {
            self.systems[0].solve(&mut rhs, 3, &self.overlap, &mut z);
        } else {
            for c in 0..3 {
                let b = &mut rhs[c * n..(c + 1) * n];
                self.systems[self.uses[c]].solve(b, 1, &self.overlap, &mut z);
            }
        }
        self.scratch = z;
        for c in 0..3 {
            let (sys, lambda) = (&self.systems[self.uses[c]], &rhs[c * n..(c + 1) * n]);
            let free = |blocked: u8| blocked & (DOF_X << c) == 0;
            let mut book = |m: f64, v: &mut V3, f: &V3, dv: f64| {
                if ctx.track_energy {
                    let (k, p, g) = booked(m, v[c], f[c], self.gravity[c], dv, h);
                    e.kinetic_trans += k;
                    e.carried[3] += p;
                    e.carried[0] += g;
                }
                v[c] += dv;
            };
            // each DE by its multiplier, each node by the sum of its rows' in row order
            for (r, &i) in self.des.iter().enumerate() {
                let (i, l) = (i as usize, lambda[r]);
                self.lambda[r][c] = l;
                if l != 0.0 && !sys.idle(r) && free(a.blocked[i]) {
                    book(a.mass[i], &mut a.vel[i], &a.force[i], -l / a.mass[i]);
                }
            }
            for (k, &node) in self.touched.iter().enumerate() {
                let i = node as usize;
                if !free(b.blocked[i]) {
                    continue;
                }
                let mut sum = 0.0;
                for &(r, l) in &self.entries[self.start[k]..self.start[k + 1]] {
                    if !sys.idle(r as usize) {
                        sum += l * lambda[r as usize];
                    }
                }
                if sum != 0.0 {
                    book(b.mass[i], &mut b.vel[i], &b.force[i], sum / b.mass[i]);
                }
            }
        }
        self.rhs = rhs;
        self.violation = violation;
        Ok(n as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A zone of 40 DEs in random elements of 12 nodes (random shape functions summing to 1,
    /// random masses), the DE `blocked_de` blocked in y and node 3 in every component.
    fn zone(blocked_de: usize) -> (BridgingZone, Vec<f64>, Vec<u8>, Vec<f64>, Vec<u8>) {
        let mut seed = 7u64;
        let mut rnd = || crate::suite::scenes::lcg(&mut seed);
        let (n, nodes) = (40, 12u32);
        let mut overlap = vec![];
        for i in 0..n {
            let first = (rnd() * (nodes - 3) as f64) as u32;
            let l: [f64; 4] = std::array::from_fn(|_| 0.1 + rnd());
            let sum: f64 = l.iter().sum();
            overlap.push(OverlapDe {
                id: i as u64,
                nodes: [first, first + 1, first + 2, first + 3],
                shape: l.map(|x| x / sum),
                weight: 0.5,
            });
        }
        let m_de: Vec<f64> = (0..n).map(|_| 0.01 + rnd()).collect();
        let m_fe: Vec<f64> = (0..nodes).map(|_| 0.5 + rnd()).collect();
        let mut b_de = vec![0u8; n];
        b_de[blocked_de] = DOF_X << 1;
        let mut b_fe = vec![0u8; nodes as usize];
        b_fe[3] = 0b111;
        let z = BridgingZone::unfactored("p".into(), overlap, (0..n as u32).collect(), [0.0; 3]);
        (z, m_de, b_de, m_fe, b_fe)
    }

    #[test]
    fn with_every_node_held_the_des_take_the_nodes_velocity() {
        // K is empty: λ = m·G·v*, each DE's velocity becomes its element's (held) one
        let (mut z, m_de, _, m_fe, _) = zone(0);
        let (b_de, b_fe) = (vec![0u8; m_de.len()], vec![0b111u8; m_fe.len()]);
        z.factor(&m_de, &b_de, &m_fe, &b_fe, 0).unwrap();
        let b: Vec<f64> = (0..m_de.len()).map(|i| 0.1 * i as f64).collect();
        let mut x = b.clone();
        let overlap = z.overlap.clone();
        z.systems[0].solve(&mut x, 1, &overlap, &mut vec![]);
        for i in 0..b.len() {
            // (m is 1/(1/m): to an ulp)
            assert!(
                (x[i] - m_de[i] * b[i]).abs() <= 1e-15 * m_de[i] * b[i],
                "{i}: {}",
                x[i]
            );
        }
    }

    #[test]
    fn the_node_system_and_a_itself_give_the_dense_solution() {
        let (mut z, m_de, b_de, m_fe, b_fe) = zone(5);
        z.factor(&m_de, &b_de, &m_fe, &b_fe, 0).unwrap();
        // x and z through the node system, y (a DE blocked) through A
        assert!(matches!(z.systems[z.uses[0]], System::Nodes { .. }));
        assert!(matches!(z.systems[z.uses[1]], System::Direct { .. }));
        assert_eq!(z.uses[0], z.uses[2]);
        let n = z.des.len();
        for c in 0..2 {
            let (inv_de, inv_fe) = z.inverse_masses(c, &m_de, &b_de, &m_fe, &b_fe);
            let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                a[(i, i)] += inv_de[i];
                for j in 0..n {
                    for (p, &na) in z.overlap[i].nodes.iter().enumerate() {
                        for (q, &nb) in z.overlap[j].nodes.iter().enumerate() {
                            if na == nb {
                                a[(i, j)] += z.overlap[i].shape[p]
                                    * z.overlap[j].shape[q]
                                    * inv_fe[na as usize];
                            }
                        }
                    }
                }
            }
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let exact = a
                .clone()
                .cholesky()
                .unwrap()
                .solve(&nalgebra::DVector::from_column_slice(&b));
            let mut x = b.clone();
            let mut scratch = vec![];
            let overlap = z.overlap.clone();
            z.systems[z.uses[c]].solve(&mut x, 1, &overlap, &mut scratch);
            let scale = exact.amax();
            for i in 0..n {
                assert!(
                    (x[i] - exact[i]).abs() <= 1e-11 * scale,
                    "component {c}, row {i}: {} against {}",
                    x[i],
                    exact[i]
                );
            }
        }
    }
}
