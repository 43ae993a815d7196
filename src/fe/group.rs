//! Element groups: the elements of one part (one element type, one material, one set of
//! properties) as flat arrays — connectivity, integration-point states, shell states — and
//! their force stage: every element evaluated by its kernel into its own force slots, in
//! parallel over fixed chunks of elements, the energy terms summed chunk by chunk in element
//! order (the same bits whatever the thread count).

use super::element::shell::{Blt4, C0Tri};
use super::element::tet10::Tet10;
use super::element::tet4::Tet4;
use super::element::{Shell, ShellState, Solid, Work};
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
                (dt, e)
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
        let mat = &self.mat;
        let reports: Vec<GroupReport> = self
            .conn
            .par_chunks(ELEMENT_CHUNK * k)
            .zip(self.pts.par_chunks_mut(ELEMENT_CHUNK * p))
            .zip(slots.par_chunks_mut(ELEMENT_CHUNK * k))
            .zip(self.eroded.par_chunks_mut(ELEMENT_CHUNK))
            .enumerate()
            .map(|(c, (((conn, pts), slots), eroded))| {
                let mut r = GroupReport::default();
                for (e, (((nodes, pts), f), gone)) in conn
                    .chunks_exact(k)
                    .zip(pts.chunks_exact_mut(p))
                    .zip(slots.chunks_exact_mut(k))
                    .zip(eroded.iter_mut())
                    .enumerate()
                {
                    if *gone {
                        continue;
                    }
                    let (mut x, mut v) = ([[0.0; 3]; MAX_NODES], [[0.0; 3]; MAX_NODES]);
                    for (a, &i) in nodes.iter().enumerate() {
                        x[a] = pos[i as usize];
                        v[a] = vel[i as usize];
                    }
                    let mut w = match E::forces(&x[..k], &v[..k], dt, mat, pts, energy, f) {
                        Ok(w) => w,
                        Err(why) => {
                            r.failed.get_or_insert((c * ELEMENT_CHUNK + e, why));
                            Work::default()
                        }
                    };
                    if mat.j2.is_some() && pts.iter().all(|s| mat.eroded(s)) {
                        *gone = true;
                        f.fill([0.0; 3]);
                        r.eroded += 1;
                        r.removed += w.elastic;
                        w.elastic = 0.0;
                    }
                    r.work.add(w);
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
