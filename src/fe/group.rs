//! Element groups: the elements of one part (one element type, one material, one set of
//! properties) as flat arrays — connectivity, integration-point states, shell states — and
//! their force stage: every element evaluated by its kernel into its own force slots, in
//! parallel over fixed chunks of elements, the energy terms summed chunk by chunk in element
//! order (the same bits whatever the thread count). Within a chunk the solid elements go four
//! at a time, side by side on SIMD lanes where none of the four is eroded and the CPU has AVX2
//! ([`Solid::forces_lanes`], the bits of one element at a time), else one by one.

use super::element::shell::{Blt4, C0Tri};
use super::element::tet10::Tet10;
use super::element::tet4::Tet4;
use super::element::{Shell, ShellState, Solid, Work, LANES};
use crate::core::vec3::V3;
use crate::laws::solid::{PointState, Prepared};
use crate::scene::fe::{ElementKind, FePart, ShellProps};
use rayon::prelude::*;

/// Elements per parallel chunk of a group's force stage.
pub const ELEMENT_CHUNK: usize = 256;

/// The largest node count of an element (T10).
pub const MAX_NODES: usize = 10;

/// The elements of one part.
#[derive(Debug, Clone)]
pub struct Group {
    /// Element type.
    pub kind: ElementKind,
    /// Index of the part in the scene.
    pub part: usize,
    /// Part name.
    pub name: String,
    /// Material constants.
    pub mat: Prepared,
    /// Shell properties (shells).
    pub props: ShellProps,
    /// Node indices, `kind.nodes()` per element.
    pub conn: Vec<u32>,
    /// Element ids.
    pub ids: Vec<u64>,
    /// Integration-point states, `points` per element.
    pub pts: Vec<PointState>,
    /// Integration points per element.
    pub points: usize,
    /// Shell states, one per element (shells).
    pub shell: Vec<ShellState>,
    /// Whether each element is eroded (all its points failed; its forces are zero).
    pub eroded: Vec<bool>,
    /// First force slot of the group in the subsystem's slot array.
    pub slot0: usize,
    /// Whether the part is rigid (no internal forces, no time-step bound).
    pub rigid: bool,
    /// Bridging weights w_FE of the elements at their centroids, which scale their forces and
    /// energies (`crate::coupling::bridging`); empty: 1 for every element.
    pub weight: Vec<f64>,
    /// Per element, √(smallest weight of its nodes' masses / the element's weight): the factor
    /// on its critical time step (empty: 1).
    pub dt_factor: Vec<f64>,
}

/// What a group's force stage reports.
#[derive(Debug, Clone, Copy, Default)]
pub struct GroupReport {
    /// Energy terms of the step.
    pub work: Work,
    /// Elements eroded at this step.
    pub eroded: u64,
    /// The elastic energy the eroded elements held, removed with them [J].
    pub removed: f64,
    /// The first failing element (index in the group) and why.
    pub failed: Option<(usize, &'static str)>,
}

impl Group {
    /// The group of part `p` (index `part`), its slots from `slot0`.
    pub fn new(p: &FePart, part: usize, slot0: usize) -> Group {
        let kind = p.kind;
        let props = p.shell.unwrap_or_default();
        let points = match kind {
            ElementKind::Tet4 => Tet4::POINTS,
            ElementKind::Tet10 => Tet10::POINTS,
            ElementKind::Shell4 | ElementKind::Shell3 => props.points,
        };
        let n = p.elements();
        Group {
            kind,
            part,
            name: p.name.clone(),
            mat: p.material.prepare(),
            props,
            conn: p.connectivity.clone(),
            ids: (0..n).map(|e| p.id(e)).collect(),
            pts: vec![PointState::default(); n * points],
            points,
            shell: if kind.is_shell() {
                vec![ShellState::default(); n]
            } else {
                vec![]
            },
            eroded: vec![false; n],
            slot0,
            rigid: p.rigid.is_some(),
            weight: vec![],
            dt_factor: vec![],
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether it has no element.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Force slots (one per element node).
    pub fn slots(&self) -> usize {
        self.conn.len()
    }

    /// The nodes of element `e`, at `pos`.
    pub fn nodes_of(&self, e: usize, pos: &[V3]) -> ([V3; MAX_NODES], usize) {
        let k = self.kind.nodes();
        let mut x = [[0.0; 3]; MAX_NODES];
        for (a, &i) in self.conn[e * k..(e + 1) * k].iter().enumerate() {
            x[a] = pos[i as usize];
        }
        (x, k)
    }

    /// The reference check of element `e`: its volume or area, or why it is refused.
    pub fn check(&self, e: usize, pos: &[V3]) -> Result<f64, &'static str> {
        let (x, k) = self.nodes_of(e, pos);
        let x = &x[..k];
        match self.kind {
            ElementKind::Tet4 => Tet4::volume(x),
            ElementKind::Tet10 => Tet10::volume(x),
            ElementKind::Shell4 => Blt4::area(x),
            ElementKind::Shell3 => C0Tri::area(x),
        }
    }

    /// Adds the lumped masses (and rotary inertias, shells) of the elements to the nodes'.
    pub fn add_masses(&self, pos: &[V3], mass: &mut [f64], inertia: &mut [f64]) {
        let (rho, k) = (self.mat.density, self.kind.nodes());
        for e in 0..self.len() {
            let (x, _) = self.nodes_of(e, pos);
            let (mut m, mut j) = ([0.0; MAX_NODES], [0.0; MAX_NODES]);
            match self.kind {
                ElementKind::Tet4 => Tet4::lumped_masses(&x[..k], rho, &mut m[..k]),
                ElementKind::Tet10 => Tet10::lumped_masses(&x[..k], rho, &mut m[..k]),
                ElementKind::Shell4 => {
                    Blt4::lumped_masses(&x[..k], rho, &self.props, &mut m[..k], &mut j[..k])
                }
                ElementKind::Shell3 => {
                    C0Tri::lumped_masses(&x[..k], rho, &self.props, &mut m[..k], &mut j[..k])
                }
            }
            for (a, &i) in self.conn[e * k..(e + 1) * k].iter().enumerate() {
                mass[i as usize] += m[a];
                inertia[i as usize] += j[a];
            }
        }
    }

    /// The smallest critical time step of the group's elements at `pos` (eroded ones left
    /// out) and the element (index) that has it [s].
    pub fn critical_dt(&self, pos: &[V3]) -> (f64, usize) {
        if self.rigid {
            return (f64::INFINITY, usize::MAX);
        }
        (0..self.len())
            .into_par_iter()
            .with_min_len(ELEMENT_CHUNK)
            .filter(|&e| !self.eroded[e])
            .map(|e| {
                let (x, k) = self.nodes_of(e, pos);
                let x = &x[..k];
                let dt = match self.kind {
                    ElementKind::Tet4 => Tet4::critical_dt(x, &self.mat),
                    ElementKind::Tet10 => Tet10::critical_dt(x, &self.mat),
                    ElementKind::Shell4 => Blt4::critical_dt(x, &self.mat, &self.props),
                    ElementKind::Shell3 => C0Tri::critical_dt(x, &self.mat, &self.props),
                };
                (dt * self.dt_factor.get(e).copied().unwrap_or(1.0), e)
            })
            .reduce(
                || (f64::INFINITY, usize::MAX),
                |a, b| if (b.0, b.1) < (a.0, a.1) { b } else { a },
            )
    }

    /// The force stage: every element's internal forces into its `slots` (this group's,
    /// `slots()` entries; moments into `mslots` for shells, else empty) from the nodes'
    /// positions, velocities and angular velocities over the last step `dt`.
    #[allow(clippy::too_many_arguments)]
    pub fn forces(
        &mut self,
        pos: &[V3],
        vel: &[V3],
        ang_vel: &[V3],
        dt: f64,
        energy: bool,
        slots: &mut [V3],
        mslots: &mut [V3],
    ) -> GroupReport {
        if self.rigid {
            return GroupReport::default();
        }
        match self.kind {
            ElementKind::Tet4 => self.solid::<Tet4>(pos, vel, dt, energy, slots),
            ElementKind::Tet10 => self.solid::<Tet10>(pos, vel, dt, energy, slots),
            ElementKind::Shell4 => {
                self.shell::<Blt4>(pos, vel, ang_vel, dt, energy, slots, mslots)
            }
            ElementKind::Shell3 => {
                self.shell::<C0Tri>(pos, vel, ang_vel, dt, energy, slots, mslots)
            }
        }
    }

    fn solid<E: Solid>(
        &mut self,
        pos: &[V3],
        vel: &[V3],
        dt: f64,
        energy: bool,
        slots: &mut [V3],
    ) -> GroupReport {
        let (k, p) = (E::NODES, self.points);
        let (mat, weight) = (&self.mat, &self.weight[..]);
        let lanes = lanes_available();
        let reports: Vec<GroupReport> = self
            .conn
            .par_chunks(ELEMENT_CHUNK * k)
            .zip(self.pts.par_chunks_mut(ELEMENT_CHUNK * p))
            .zip(slots.par_chunks_mut(ELEMENT_CHUNK * k))
            .zip(self.eroded.par_chunks_mut(ELEMENT_CHUNK))
            .enumerate()
            .map(|(c, (((conn, pts), slots), eroded))| {
                let mut r = GroupReport::default();
                // blocks of LANES elements (fixed by the element index: chunks hold a multiple
                // of LANES), side by side where none is eroded, else and in the tail one by one
                let blocks = conn
                    .chunks(LANES * k)
                    .zip(pts.chunks_mut(LANES * p))
                    .zip(slots.chunks_mut(LANES * k))
                    .zip(eroded.chunks_mut(LANES));
                for (b, (((nodes, pts), f), gone)) in blocks.enumerate() {
                    let e0 = c * ELEMENT_CHUNK + b * LANES;
                    let w = |l: usize| weight.get(e0 + l).copied().unwrap_or(1.0);
                    let side_by_side = lanes && gone.len() == LANES && !gone.contains(&true);
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: `lanes_available` detected the CPU features
                    let done = side_by_side
                        .then(|| unsafe {
                            lanes_avx2::<E>(nodes, pos, vel, dt, mat, pts, energy, f)
                        })
                        .flatten();
                    #[cfg(not(target_arch = "x86_64"))]
                    let done: Option<[Work; LANES]> = side_by_side.then_some(None).flatten();
                    match done {
                        Some(works) => {
                            let wl = w;
                            for (l, w) in works.into_iter().enumerate() {
                                let pts = &pts[l * p..(l + 1) * p];
                                let f = &mut f[l * k..(l + 1) * k];
                                erode(mat, pts, f, &mut gone[l], w, wl(l), &mut r);
                            }
                        }
                        None => {
                            for (l, ((nodes, pts), f)) in nodes
                                .chunks_exact(k)
                                .zip(pts.chunks_exact_mut(p))
                                .zip(f.chunks_exact_mut(k))
                                .enumerate()
                            {
                                if gone[l] {
                                    continue;
                                }
                                let (mut x, mut v) = ([[0.0; 3]; MAX_NODES], [[0.0; 3]; MAX_NODES]);
                                for (a, &i) in nodes.iter().enumerate() {
                                    x[a] = pos[i as usize];
                                    v[a] = vel[i as usize];
                                }
                                let wk = match E::forces(&x[..k], &v[..k], dt, mat, pts, energy, f)
                                {
                                    Ok(wk) => wk,
                                    Err(why) => {
                                        r.failed.get_or_insert((e0 + l, why));
                                        Work::default()
                                    }
                                };
                                erode(mat, pts, f, &mut gone[l], wk, w(l), &mut r);
                            }
                        }
                    }
                }
                r
            })
            .collect();
        merge(reports)
    }

    #[allow(clippy::too_many_arguments)]
    fn shell<S: Shell>(
        &mut self,
        pos: &[V3],
        vel: &[V3],
        ang_vel: &[V3],
        dt: f64,
        energy: bool,
        slots: &mut [V3],
        mslots: &mut [V3],
    ) -> GroupReport {
        let (k, p) = (S::NODES, self.points);
        let (mat, props) = (&self.mat, &self.props);
        let reports: Vec<GroupReport> = self
            .conn
            .par_chunks(ELEMENT_CHUNK * k)
            .zip(self.pts.par_chunks_mut(ELEMENT_CHUNK * p))
            .zip(self.shell.par_chunks_mut(ELEMENT_CHUNK))
            .zip(slots.par_chunks_mut(ELEMENT_CHUNK * k))
            .zip(mslots.par_chunks_mut(ELEMENT_CHUNK * k))
            .zip(self.eroded.par_chunks_mut(ELEMENT_CHUNK))
            .enumerate()
            .map(|(c, (((((conn, pts), states), slots), mslots), eroded))| {
                let mut r = GroupReport::default();
                for (e, (((((nodes, pts), st), f), m), gone)) in conn
                    .chunks_exact(k)
                    .zip(pts.chunks_exact_mut(p))
                    .zip(states.iter_mut())
                    .zip(slots.chunks_exact_mut(k))
                    .zip(mslots.chunks_exact_mut(k))
                    .zip(eroded.iter_mut())
                    .enumerate()
                {
                    if *gone {
                        continue;
                    }
                    let mut x = [[0.0; 3]; MAX_NODES];
                    let (mut v, mut w) = ([[0.0; 3]; MAX_NODES], [[0.0; 3]; MAX_NODES]);
                    for (a, &i) in nodes.iter().enumerate() {
                        x[a] = pos[i as usize];
                        v[a] = vel[i as usize];
                        w[a] = ang_vel[i as usize];
                    }
                    let res = S::forces(
                        &x[..k],
                        &v[..k],
                        &w[..k],
                        dt,
                        mat,
                        props,
                        pts,
                        st,
                        energy,
                        f,
                        m,
                    );
                    let mut wk = match res {
                        Ok(wk) => wk,
                        Err(why) => {
                            r.failed.get_or_insert((c * ELEMENT_CHUNK + e, why));
                            Work::default()
                        }
                    };
                    if mat.j2.is_some() && pts.iter().all(|s| mat.eroded(s)) {
                        *gone = true;
                        f.fill([0.0; 3]);
                        m.fill([0.0; 3]);
                        r.eroded += 1;
                        r.removed += wk.elastic;
                        wk.elastic = 0.0;
                    }
                    r.work.add(wk);
                }
                r
            })
            .collect();
        merge(reports)
    }
}

/// Adds the work `w` of a solid element with points `pts` and forces `f`, both scaled by its
/// bridging weight `weight` (1 outside bridging zones, where nothing is scaled), to `r`,
/// eroding the element (zero forces, its elastic energy removed) where all its points have
/// failed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn erode(
    mat: &Prepared,
    pts: &[PointState],
    f: &mut [V3],
    gone: &mut bool,
    mut w: Work,
    weight: f64,
    r: &mut GroupReport,
) {
    if weight != 1.0 {
        w = w.scaled(weight);
        f.iter_mut()
            .for_each(|fa| *fa = [weight * fa[0], weight * fa[1], weight * fa[2]]);
    }
    if mat.j2.is_some() && pts.iter().all(|s| mat.eroded(s)) {
        *gone = true;
        f.fill([0.0; 3]);
        r.eroded += 1;
        r.removed += w.elastic;
        w.elastic = 0.0;
    }
    r.work.add(w);
}

/// Whether the CPU runs [`lanes_avx2`].
fn lanes_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`Solid::forces_lanes`] on AVX2 registers ([`crate::core::lanes::avx::A4`]).
///
/// # Safety
/// The CPU must have AVX2 ([`lanes_available`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx")]
#[allow(clippy::too_many_arguments)]
unsafe fn lanes_avx2<E: Solid>(
    nodes: &[u32],
    pos: &[V3],
    vel: &[V3],
    dt: f64,
    mat: &Prepared,
    pts: &mut [PointState],
    energy: bool,
    f: &mut [V3],
) -> Option<[Work; LANES]> {
    E::forces_lanes::<crate::core::lanes::avx::A4>(nodes, pos, vel, dt, mat, pts, energy, f)
}

/// The chunks' reports in chunk order: sums of the terms, the first failure.
fn merge(reports: Vec<GroupReport>) -> GroupReport {
    let mut out = GroupReport::default();
    for r in reports {
        out.work.add(r.work);
        out.eroded += r.eroded;
        out.removed += r.removed;
        if out.failed.is_none() {
            out.failed = r.failed;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #![cfg(target_arch = "x86_64")]
    use super::*;
    use crate::laws::solid::{CowperSymonds, Hardening, SolidMat, J2};
    use crate::suite::scenes::lcg;

    /// Steel: elastic (law 0), J2 with linear hardening (1: on the lanes), J2 with a
    /// tabulated curve and Cowper–Symonds rate effect (2: point by point).
    fn steel(law: usize) -> Prepared {
        let mut m = SolidMat::elastic(7850.0, 210e9, 0.3);
        m.plasticity = match law {
            0 => None,
            1 => Some(J2 {
                yield_stress: 250e6,
                hardening: Hardening::Linear { modulus: 2e9 },
                rate: None,
                erosion_strain: None,
            }),
            _ => Some(J2 {
                yield_stress: 250e6,
                hardening: Hardening::Table {
                    plastic_strain: vec![0.0, 0.01, 0.1],
                    stress: vec![250e6, 300e6, 400e6],
                },
                rate: Some(CowperSymonds { d: 40.4, q: 5.0 }),
                erosion_strain: None,
            }),
        };
        m.prepare()
    }

    /// LANES random distorted elements of type E (corners of a unit tetrahedron moved by up to
    /// a fifth, T10 mid-edge nodes off their midpoints), their velocities (strain increments
    /// of ~1e-3) and points (stresses up to 400 MPa: the J2 ones yield).
    fn random<E: Solid>(seed: &mut u64) -> (Vec<V3>, Vec<V3>, Vec<PointState>) {
        let corners = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let edges = super::super::element::tet10::EDGES;
        let mut r = |s: f64| s * (2.0 * lcg(seed) - 1.0);
        let (mut pos, mut vel) = (vec![], vec![]);
        for _ in 0..LANES {
            let c: Vec<V3> = corners.iter().map(|c| c.map(|x| x + r(0.2))).collect();
            for a in 0..E::NODES {
                pos.push(if a < 4 {
                    c[a]
                } else {
                    let (i, j) = edges[a - 4];
                    std::array::from_fn(|k| 0.5 * (c[i][k] + c[j][k]) + r(0.03))
                });
                vel.push([r(1.0), r(1.0), r(1.0)]);
            }
        }
        let pts = (0..LANES * E::POINTS)
            .map(|_| PointState {
                stress: std::array::from_fn(|_| r(400e6)),
                plastic_strain: r(0.01).abs(),
            })
            .collect();
        (pos, vel, pts)
    }

    fn bits(x: &[V3]) -> Vec<u64> {
        x.iter().flatten().map(|x| x.to_bits()).collect()
    }

    fn point_bits(p: &[PointState]) -> Vec<u64> {
        p.iter()
            .flat_map(|p| {
                p.stress
                    .iter()
                    .chain([&p.plastic_strain])
                    .map(|x| x.to_bits())
            })
            .collect()
    }

    fn lanes_equal_one_by_one<E: Solid>() {
        if !lanes_available() {
            return;
        }
        let mut seed = 7;
        let (k, p) = (E::NODES, E::POINTS);
        let nodes: Vec<u32> = (0..(LANES * k) as u32).collect();
        let mut yielded = 0;
        for trial in 0..300 {
            let mat = steel(trial % 3);
            let (pos, vel, pts0) = random::<E>(&mut seed);
            let dt = 1e-3;
            let mut pts = pts0.clone();
            let mut f = vec![[0.0; 3]; LANES * k];
            let mut want = vec![];
            for l in 0..LANES {
                let r = l * k..(l + 1) * k;
                let w = E::forces(
                    &pos[r.clone()],
                    &vel[r.clone()],
                    dt,
                    &mat,
                    &mut pts[l * p..(l + 1) * p],
                    true,
                    &mut f[r],
                );
                want.push(w.expect("a valid element"));
            }
            let mut lpts = pts0.clone();
            let mut lf = vec![[0.0; 3]; LANES * k];
            // SAFETY: lanes_available
            let got =
                unsafe { lanes_avx2::<E>(&nodes, &pos, &vel, dt, &mat, &mut lpts, true, &mut lf) };
            assert_eq!(
                got.expect("no inverted element").to_vec(),
                want,
                "{} work, trial {trial}",
                E::NAME
            );
            assert_eq!(bits(&lf), bits(&f), "{} forces, trial {trial}", E::NAME);
            assert_eq!(
                point_bits(&lpts),
                point_bits(&pts),
                "{} points, trial {trial}",
                E::NAME
            );
            yielded += pts
                .iter()
                .zip(&pts0)
                .filter(|(a, b)| a.plastic_strain > b.plastic_strain)
                .count();
        }
        assert!(yielded > 100, "{yielded} points yielded");
        // an inverted (mirrored) element among the four: nothing computed, nothing touched
        let (mut pos, vel, pts0) = random::<E>(&mut seed);
        for x in &mut pos[k..2 * k] {
            x[2] = -x[2];
        }
        let (mut lpts, mut lf) = (pts0.clone(), vec![[0.0; 3]; LANES * k]);
        let got = unsafe {
            lanes_avx2::<E>(
                &nodes,
                &pos,
                &vel,
                1e-3,
                &steel(1),
                &mut lpts,
                true,
                &mut lf,
            )
        };
        assert!(got.is_none());
        assert_eq!(point_bits(&lpts), point_bits(&pts0));
        assert!(lf.iter().flatten().all(|&x| x == 0.0));
    }

    #[test]
    fn tet4_lanes_give_the_bits_of_one_element_at_a_time() {
        lanes_equal_one_by_one::<Tet4>();
    }

    #[test]
    fn tet10_lanes_give_the_bits_of_one_element_at_a_time() {
        lanes_equal_one_by_one::<Tet10>();
    }
}
