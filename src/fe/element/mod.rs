//! Element kernels: one element's lumped masses, critical time step and internal forces, pure
//! functions of its nodes' state, unit-tested on single elements (patch tests, rigid motions,
//! analytic stiffness). The element groups of [`crate::fe`] call them element by element and
//! keep every element's nodal forces in its own slots, summed per node in a fixed order.
//!
//! **Kinematics** (updated Lagrangian, as explicit codes do: OpenRadioss `s4forc3.F`, LS-DYNA).
//! At the force stage of step n the nodes are at x_n and moved by Δu = v_{n−½}·dt over the last
//! step (dt = t_n − t_{n−1}). The strain increment is Δε = sym(Σ_I Δu_I ⊗ ∇N_I) and the spin
//! ΔW = skw(Σ_I Δu_I ⊗ ∇N_I), with the gradients ∇N taken in the mid-step configuration
//! x_{n−½} = x_n − ½·Δu: for a rigid rotation x_n = R·x_{n−1} this gives Δε = 0 exactly (the
//! Cayley transform (R − I)(R + I)⁻¹ is skew). The stress is rotated by the Hughes–Winget
//! rotation Q = (I − ½ΔW)⁻¹(I + ½ΔW) (orthogonal: objective to round-off, Hughes & Winget,
//! IJNME 15:1862, 1980) before the material update, and the nodal forces are
//! f_I = −∫ σ·∇N_I dV in the configuration x_n.
//!
//! **Lanes.** The solid kernels are written once over [`Real`]: on `f64`, one element
//! ([`Solid::forces`], the reference), and on [`LANES`] lanes, four elements side by side
//! ([`Solid::forces_lanes`], AVX2 registers: the groups call it where the CPU has them). Every
//! lane computes the operations of the one-element kernel in the same order (IEEE-754 rounds
//! each one exactly, Rust never fuses a multiply-add), so both give the same bits, tested on
//! random distorted elements, elastic and yielding ([`crate::fe::group`]); a J2 point's
//! return runs point by point on the scalar law.

pub mod shell;
pub mod tet10;
pub mod tet4;

use crate::core::lanes::{Lanes, Real, F8};
use crate::core::vec3::V3;
use crate::laws::solid::{hooke, PointState, Prepared, Voigt};
pub use crate::scene::fe::{HourglassForm, ShellProps};

/// What one element's force evaluation adds to the energy accounts [J].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Work {
    /// Elastic energy stored in the element at t_n, ∫ ½·σ:C⁻¹:σ dV (computed only when asked).
    pub elastic: f64,
    /// Plastic work of the step, ∫ σ:Δε_p dV.
    pub plastic: f64,
    /// Hourglass energy: stored in the hourglass springs at t_n plus what the viscous
    /// hourglass forces dissipated over the step (shells).
    pub hourglass: f64,
}

impl Work {
    /// Adds `o`.
    #[inline(always)]
    pub fn add(&mut self, o: Work) {
        self.elastic += o.elastic;
        self.plastic += o.plastic;
        self.hourglass += o.hourglass;
    }

    /// The terms times `w` (an element's bridging weight).
    #[inline(always)]
    pub fn scaled(self, w: f64) -> Work {
        Work {
            elastic: w * self.elastic,
            plastic: w * self.plastic,
            hourglass: w * self.hourglass,
        }
    }
}

/// A solid element type (T4, T10): translational nodes, integration points in the volume.
pub trait Solid {
    /// Name in reports and errors ("tet4", "tet10").
    const NAME: &'static str;
    /// Nodes per element.
    const NODES: usize;
    /// Integration points per element.
    const POINTS: usize;
    /// VTK cell type (10 tetra, 24 quadratic tetra; nodes in VTK order).
    const VTK_CELL: u8;
    /// Volume of the element with nodes at `x` (NODES entries) [m³]; an inverted or
    /// degenerate element (a Jacobian ≤ 0 at a node or integration point) is an error saying why.
    fn volume(x: &[V3]) -> Result<f64, &'static str>;
    /// Lumped masses of the nodes for density `rho` [kg/m³] into `m` (NODES entries, each > 0,
    /// summing to ρ·V) [kg].
    fn lumped_masses(x: &[V3], rho: f64, m: &mut [f64]);
    /// The element's critical time step in the configuration `x` with material `mat`: a lower
    /// bound on 2/ω_max of the element with its lumped masses (the assembled mesh's ω_max is at
    /// most the largest element's), tight within a few per cent on a regular element; the
    /// safety factor is the run's [s].
    fn critical_dt(x: &[V3], mat: &Prepared) -> f64;
    /// Internal nodal forces at t_n into `f` (NODES entries) [N], from the positions `x` at
    /// t_n and the velocities `v` = v_{n−½} over the last step `dt` [s] (module doc), updating
    /// the POINTS states `pts` with the material `mat`; the elastic energy is computed when
    /// `energy`. An element inverted at t_n is an error saying why.
    #[allow(clippy::too_many_arguments)]
    fn forces(
        x: &[V3],
        v: &[V3],
        dt: f64,
        mat: &Prepared,
        pts: &mut [PointState],
        energy: bool,
        f: &mut [V3],
    ) -> Result<Work, &'static str>;
    /// [`Solid::forces`] of [`LANES`] elements side by side, element l in lane l: its nodes
    /// `nodes[l·NODES..(l + 1)·NODES]` (indices into the positions `pos` and velocities `vel`),
    /// its points `pts[l·POINTS..]`, its forces `f[l·NODES..]`; the same bits as `forces`
    /// element by element, on one number type or another (`T`: [`crate::core::lanes`]). `None`,
    /// with nothing touched, where one of them is inverted at t_n (`forces` then says why).
    #[allow(clippy::too_many_arguments)]
    fn forces_lanes<T: Lanes>(
        nodes: &[u32],
        pos: &[V3],
        vel: &[V3],
        dt: f64,
        mat: &Prepared,
        pts: &mut [PointState],
        energy: bool,
        f: &mut [V3],
    ) -> Option<[Work; LANES]>;
}

/// History of one shell element besides its integration points: the hourglass generalised
/// forces of the last step (the stiffness form accumulates them; the viscous form keeps them
/// for the trapezoidal work ½·(Q_{n−1} + Q_n)·q̇·dt).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShellState {
    /// Hourglass generalised forces of the five modes (membrane x, y, out-of-plane w,
    /// rotations x, y) [N, N, N, N·m, N·m].
    pub hourglass: [f64; 5],
    /// Drilling angles of the nodes relative to the element's in-plane material rotation,
    /// θᵢ = ∫(ω̂𝓏ᵢ − Ω̂)dt (module doc of `shell`) [rad].
    #[serde(default)]
    pub drill: [f64; 4],
}

/// A shell element type (Belytschko–Lin–Tsay quad, C0 triangle): nodes with rotations, one
/// in-plane point, `ShellProps::points` points through the thickness; integration point k of
/// the element has state `pts[k]` in the element's corotational frame (plane stress:
/// xx, yy, xy and the transverse shears yz, xz; zz = 0).
pub trait Shell {
    /// Name in reports and errors ("shell4", "shell3").
    const NAME: &'static str;
    /// Nodes per element.
    const NODES: usize;
    /// VTK cell type (9 quad, 5 triangle).
    const VTK_CELL: u8;
    /// Mid-surface area of the element with nodes at `x` [m²]; a degenerate element (zero
    /// area, a repeated node, a quad folded over its diagonal) is an error saying why.
    fn area(x: &[V3]) -> Result<f64, &'static str>;
    /// Lumped masses `m` [kg] and rotary inertias `inertia` [kg·m²] of the nodes (NODES
    /// entries each, all > 0; masses summing to ρ·t·A).
    fn lumped_masses(x: &[V3], rho: f64, props: &ShellProps, m: &mut [f64], inertia: &mut [f64]);
    /// The element's critical time step in the configuration `x` with material `mat` (the
    /// membrane, bending and transverse-shear modes with the lumped masses and inertias; the
    /// safety factor is the run's) [s].
    fn critical_dt(x: &[V3], mat: &Prepared, props: &ShellProps) -> f64;
    /// Internal nodal forces `f` [N] and moments `m` [N·m] at t_n (NODES entries each, global
    /// axes) from the positions `x` at t_n, velocities `v` and angular velocities `w`
    /// (v_{n−½}, ω_{n−½}) over the last step `dt` [s], updating the integration points `pts`
    /// (`props.points` entries) and `state`. An element folded or degenerate at t_n is an
    /// error saying why.
    #[allow(clippy::too_many_arguments)]
    fn forces(
        x: &[V3],
        v: &[V3],
        w: &[V3],
        dt: f64,
        mat: &Prepared,
        props: &ShellProps,
        pts: &mut [PointState],
        state: &mut ShellState,
        energy: bool,
        f: &mut [V3],
        m: &mut [V3],
    ) -> Result<Work, &'static str>;
}

/// σ ← Q·σ·Qᵀ with the Hughes–Winget rotation Q = (I − ½ΔW)⁻¹(I + ½ΔW) of the spin increment
/// ΔW = skw(∇Δu), given by its axial vector w = (ΔW₃₂, ΔW₁₃, ΔW₂₁) [rad].
#[inline(always)]
pub fn rotate_stress(s: &mut Voigt, w: V3) {
    *s = rotated(s, &w);
}

/// [`rotate_stress`] on one number or lanes: Q = I + k·(A + A²) with A = ½ΔW (A·x = a × x,
/// a = w/2), A² = a aᵀ − |a|²·I and k = 2/(1 + |a|²) (closed form of the Cayley transform),
/// then T = Q·σ and σ' = T·Qᵀ (its six upper entries).
#[inline(always)]
pub fn rotated<T: Real>(s: &[T; 6], w: &[T; 3]) -> [T; 6] {
    let h = T::splat(0.5);
    let a = [h * w[0], h * w[1], h * w[2]];
    let (a00, a11, a22) = (a[0] * a[0], a[1] * a[1], a[2] * a[2]);
    let k = T::splat(2.0) / (T::splat(1.0) + a00 + a11 + a22);
    let (a01, a02, a12) = (a[0] * a[1], a[0] * a[2], a[1] * a[2]);
    // Q = I + k(A + a aᵀ − |a|² I): diagonal 1 − k(|a|² − a_i²)
    let one = T::splat(1.0);
    let q = [
        [one - k * (a11 + a22), k * (a01 - a[2]), k * (a02 + a[1])],
        [k * (a01 + a[2]), one - k * (a00 + a22), k * (a12 - a[0])],
        [k * (a02 - a[1]), k * (a12 + a[0]), one - k * (a00 + a11)],
    ];
    let t = [[s[0], s[5], s[4]], [s[5], s[1], s[3]], [s[4], s[3], s[2]]];
    let mut qt = [[T::splat(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            qt[i][j] = q[i][0] * t[0][j] + q[i][1] * t[1][j] + q[i][2] * t[2][j];
        }
    }
    let mut r = [T::splat(0.0); 6];
    for (rk, (i, j)) in r.iter_mut().zip([(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]) {
        *rk = qt[i][0] * q[j][0] + qt[i][1] * q[j][1] + qt[i][2] * q[j][2];
    }
    r
}

/// The strain increment (Voigt, engineering shears) and the spin's axial vector of the
/// displacement gradient G = Σ_I Δu_I ⊗ ∇N_I (G[i][j] = ∂Δu_i/∂x_j).
#[inline(always)]
pub fn strain_and_spin<T: Real>(g: &[[T; 3]; 3]) -> ([T; 6], [T; 3]) {
    let h = T::splat(0.5);
    (
        [
            g[0][0],
            g[1][1],
            g[2][2],
            g[1][2] + g[2][1],
            g[0][2] + g[2][0],
            g[0][1] + g[1][0],
        ],
        [
            h * (g[2][1] - g[1][2]),
            h * (g[0][2] - g[2][0]),
            h * (g[1][0] - g[0][1]),
        ],
    )
}

/// −σ·∇N: the internal force on a node with shape-function gradient `dn`, per unit volume.
#[inline(always)]
pub fn stress_times<T: Real>(s: &[T; 6], dn: [T; 3]) -> [T; 3] {
    [
        -(s[0] * dn[0] + s[5] * dn[1] + s[4] * dn[2]),
        -(s[5] * dn[0] + s[1] * dn[1] + s[3] * dn[2]),
        -(s[4] * dn[0] + s[3] * dn[1] + s[2] * dn[2]),
    ]
}

/// Lanes of [`Solid::forces_lanes`]: four elements side by side.
pub const LANES: usize = 4;

/// The lanes of `x` as numbers.
#[inline(always)]
pub fn numbers<T: Lanes>(x: T) -> [f64; LANES] {
    let mut b = F8::default();
    x.store(&mut b, 0);
    [b.0[0], b.0[1], b.0[2], b.0[3]]
}

/// Node a of element l in lane l: `at[nodes[l·K + a]]` for the K-node elements whose
/// connectivity `nodes` (LANES·K entries) lists.
#[inline(always)]
pub fn gather<T: Lanes, const K: usize>(nodes: &[u32], at: &[V3]) -> [[T; 3]; K] {
    let nodes = &nodes[..LANES * K];
    let mut x = [[T::splat(0.0); 3]; K];
    for (a, xa) in x.iter_mut().enumerate() {
        let p = [
            at[nodes[a] as usize],
            at[nodes[K + a] as usize],
            at[nodes[2 * K + a] as usize],
            at[nodes[3 * K + a] as usize],
        ];
        *xa = T::load3(&p);
    }
    x
}

/// Node a's force of element l (lane l of `fl[a]`) into `f[l·K + a]`: element l's 3K numbers
/// are consecutive, so they go four at a time (a 4 × 4 transpose of four of the 3K values).
#[inline(always)]
pub fn scatter<T: Lanes, const K: usize>(fl: &[[T; 3]; K], f: &mut [V3]) {
    let n = 3 * K;
    let f = f[..LANES * K].as_flattened_mut();
    let mut q = 0;
    while q < n {
        let mut four = [fl[0][0]; 4];
        for (j, x) in four.iter_mut().enumerate() {
            let i = (q + j).min(n - 1);
            *x = fl[i / 3][i % 3];
        }
        T::rows(four, |l, r| {
            let at = l * n + q;
            if q + 4 <= n {
                f[at..at + 4].copy_from_slice(&r);
            } else {
                for (j, x) in r.into_iter().take(n - q).enumerate() {
                    f[at + j] = x;
                }
            }
        });
        q += 4;
    }
}

/// The stress of point g of element l (`pts[l·P + g]`) in lane l.
#[inline(always)]
pub fn point_stress<T: Lanes>(pts: &[PointState], p: usize, g: usize) -> [T; 6] {
    let mut s = [T::splat(0.0); 6];
    for (c, sc) in s.iter_mut().enumerate() {
        *sc = T::from_fn(|l| pts[l * p + g].stress[c]);
    }
    s
}

/// The material update of point g of the lanes' elements (`pts[l·P + g]`) from the rotated
/// stress `s` and the strain increment `de`: [`Prepared::update`], on the lanes for an elastic
/// material and for J2 with linear hardening and no rate effect (the same operations), point
/// by point for the other laws. The updated stress, on the lanes and in `pts`, and each lane's
/// plastic work density.
#[inline(always)]
pub fn update_points<T: Lanes>(
    mat: &Prepared,
    mut s: [T; 6],
    de: &[T; 6],
    dt: f64,
    pts: &mut [PointState],
    p: usize,
    g: usize,
) -> ([T; 6], [f64; LANES]) {
    let on_lanes = mat.j2.is_none() || mat.linear_j2().is_some();
    let mut w = T::splat(0.0);
    if let Some((sy0, h)) = mat.linear_j2() {
        let mut ep = T::from_fn(|l| pts[l * p + g].plastic_strain);
        w = mat.j2_linear(sy0, h, &mut s, &mut ep, de);
        let ep = numbers(ep);
        for (l, e) in ep.into_iter().enumerate() {
            pts[l * p + g].plastic_strain = e;
        }
    } else if mat.j2.is_none() {
        hooke(mat.lambda, mat.mu, &mut s, de);
    }
    let (mut sn, mut den) = ([[0.0; LANES]; 6], [[0.0; LANES]; 6]);
    for c in 0..6 {
        sn[c] = numbers(s[c]);
        if !on_lanes {
            den[c] = numbers(de[c]);
        }
    }
    let mut plastic = numbers(w);
    for (l, pl) in plastic.iter_mut().enumerate() {
        let pt = &mut pts[l * p + g];
        pt.stress = [sn[0][l], sn[1][l], sn[2][l], sn[3][l], sn[4][l], sn[5][l]];
        if !on_lanes {
            let de = [den[0][l], den[1][l], den[2][l], den[3][l], den[4][l], den[5][l]];
            *pl = mat.update(pt, &de, dt);
        }
    }
    if !on_lanes {
        s = point_stress(pts, p, g);
    }
    (s, plastic)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hughes_winget_rotation_keeps_the_invariants_and_turns_by_the_spin() {
        // uniaxial σ_xx rotated about z by the increment whose Cayley angle is 2·atan(w/2)
        let mut s = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let w: f64 = 0.3;
        rotate_stress(&mut s, [0.0, 0.0, w]);
        let th = 2.0 * (0.5 * w).atan();
        let (c, sn) = (th.cos(), th.sin());
        let want = [c * c, sn * sn, 0.0, 0.0, 0.0, c * sn];
        for k in 0..6 {
            assert!((s[k] - want[k]).abs() < 1e-15, "{k}: {} vs {}", s[k], want[k]);
        }
    }
}
