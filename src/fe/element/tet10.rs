//! The 10-node quadratic tetrahedron (T10): isoparametric quadratic shape functions, four
//! integration points, positive lumped masses (OpenRadioss `s10mass3.F`).
//!
//! **Nodes** in VTK order (`VTK_QUADRATIC_TETRA`, cell type 24): corners 0–3, then the mid-edge
//! nodes of the edges (0,1), (1,2), (0,2), (0,3), (1,3), (2,3) (nodes 4…9). Edges may be curved
//! (a mid-edge node off its edge's midpoint).
//!
//! **Shape functions** in the barycentric coordinates L₀…L₃ (L₀ = 1 − ξ₁ − ξ₂ − ξ₃, Lₖ = ξₖ on
//! the reference tetrahedron with corners 0, e₁, e₂, e₃): N_i = L_i(2L_i − 1) at a corner,
//! N_ij = 4L_iL_j at the middle of edge (i,j); x = Σ_I N_I x_I. Per integration point:
//! J = ∂x/∂ξ = Σ_I x_I ⊗ ∂N_I/∂ξ, ∇N_I = J⁻ᵀ·∂N_I/∂ξ, dV = det J dξ. The derivatives ∂N_I/∂ξ at
//! the integration points (and at the corners, for the inversion check) are tabulated at
//! compile time.
//!
//! **Integration**: the 4-point degree-2 Gauss rule, points at the barycentric coordinates
//! (a, b, b, b) and permutations, a = (5 + 3√5)/20 = 0.5854101966249685,
//! b = (5 − √5)/20 = 0.1381966011250105, weights ¼ of the reference volume ⅙: ∫f dV ≈
//! Σ_gp f_gp·det J_gp/24. Point k is the one nearest corner k.
//!
//! **Forces** (kinematics of the module doc [`super`]): with Δu_I = v_I·dt, at each point
//! G_ξ = Σ_I Δu_I ⊗ ∂N_I/∂ξ and J_n = Σ_I x_I ⊗ ∂N_I/∂ξ; the mid-step Jacobian is
//! J_{n−½} = J_n − ½G_ξ (x ↦ J is linear) and the mid-step displacement gradient
//! ∇Δu = G_ξ·J_{n−½}⁻¹ gives Δε and the spin; the stress is rotated (Hughes–Winget), updated by
//! the material, and f_I = −Σ_gp (det J_n/24)·σ_gp·∇N_I(x_n) (with
//! (det J/24)·∇N_I = adj(J)ᵀ·∂N_I/∂ξ/24, no division per node). The step takes the four
//! Jacobians from the linear dependence of ∂x/∂L on L ([`jacobians`]) and sums the nodal forces
//! over the points in closed form ([`nodal_forces`]): the same formulation in a third of the
//! flops of the sums over the tabulated ∂N/∂ξ (which the volume, masses and time step use).
//!
//! **Lumped masses** (OpenRadioss `starter/source/elements/solid/solide10/s10mass3.F`:
//! AM = M·FAC/(4FAC + 6), BM = M/(4FAC + 6) with FAC = 3/14): ρV/32 at each corner, 7ρV/48 at
//! each mid-edge node (4/32 + 6·7/48 = 1), V the integrated (possibly curved) volume. The
//! row sum of the consistent mass matrix would give −ρV/20 at the corners (unusable); HRZ gives
//! 1/36, 4/27 and the same regular-element time step (docs/fe.md §2).
//!
//! **Critical time step** (a rigorous lower bound on 2/ω_max of the element with its lumped
//! masses m_I; ω²_max = λ_max(A), A = M^{−½}KM^{−½}). With ỹ_I = √m_I·u_I (|ỹ|² = uᵀMu) and
//! p_I = ∇N_I·√(W_gp/m_I) (W_gp = det J/24), the strain energy is
//! uᵀKu = Σ_gp (λ(tr Γ)² + 2μ|sym Γ|²) with Γ_gp = Σ_I ỹ_I ⊗ p_I. Two upper bounds of ω²_max,
//! both rigorous, the smaller one is used, Δt_e = 2/√min(ω²₁, ω²₂):
//! 1. *Sum of the points' exact maxima*, ω²₁ = Σ_gp θ_gp: with g₁…g₃ the eigenvalues of
//!    G_gp = Σ_I p_I ⊗ p_I, Γ ranges over P·diag(√g) (in G's eigenframe) with |P|_F ≤ |ỹ|; the
//!    form splits into the diagonal of P, with matrix λ·s sᵀ + 2μ·diag(g), s = √g, and the pairs
//!    (P_ij, P_ji), with largest eigenvalue μ(g_i + g_j) ≤ 2μ·g_max ≤ the former's; so θ_gp =
//!    λ_max(λ s sᵀ + 2μ diag g) (closed form), below the Cauchy–Schwarz bound
//!    λ·tr G + 2μ·g_max of [`super::tet4`] (barely: 0.601 against 0.599 of the exact step on
//!    the regular element: the slack is the sum over the points, whose worst modes differ).
//! 2. *Block Gershgorin* (Feingold & Varga, Pacific J. Math. 12:1241, 1962) on A in 3×3 node
//!    blocks A_IJ = λS + μSᵀ + μ·tr(S)·I, S = Σ_gp p_I ⊗ p_J, under the diagonal similarity
//!    D = diag(d_I) (same spectrum): every eigenvalue satisfies
//!    λ ≤ λ_max(A_II) + Σ_{J≠I} |A_IJ|₂·d_J/d_I for some I, so ω²₂ = max_I (B·d)_I/d_I with
//!    B_II = λ_max(A_II), B_IJ = |A_IJ|_F ≥ |A_IJ|₂, for any d > 0 (Collatz–Wielandt); d = 1,
//!    then three power iterates of B (towards its Perron vector), the smallest ratio kept.
//!
//! Measured (tests, 30×30 SymmetricEigen of the lumped system, ν = 0.25): the exact regular
//! element gives 2/ω_max = 0.3267·h_alt/c_d (docs/fe.md §2: 0.327); the bound is 0.768 of
//! the exact on the regular element, 0.831 on a distorted one, 0.848 with curved edges (ν =
//! 0.3: 0.782, 0.836, 0.852; ν = 0.45: 0.806, 0.837, 0.843); bound (1) alone gives 0.601 and
//! 0.646 on the first two. Cost: ~5·10³ flop per call (55 node pairs × 4 points). An element
//! with det J ≤ 0 at a point gets Δt_e = 0.

use super::tet4::largest_eigenvalue;
use super::{
    gather, numbers, point_stress, rotated, scatter, strain_and_spin, update_points, Solid, Work,
    LANES,
};
use crate::core::lanes::{Lanes, Real};
use crate::core::vec3::{norm2, scale, sub, V3};
use crate::laws::solid::{PointState, Prepared, Voigt};

/// The T10 element.
pub struct Tet10;

/// The corner pairs of the mid-edge nodes 4…9 (VTK order).
pub const EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)];

/// Gauss coordinate a = (5 + 3√5)/20.
const GA: f64 = 0.5854101966249685;
/// Gauss coordinate b = (5 − √5)/20.
const GB: f64 = 0.1381966011250105;

/// Lumped mass fractions of ρV: corners 1/32, mid-edge nodes 7/48 (OpenRadioss `s10mass3.F`).
pub const MASS_FRACTIONS: [f64; 10] = [
    1.0 / 32.0,
    1.0 / 32.0,
    1.0 / 32.0,
    1.0 / 32.0,
    7.0 / 48.0,
    7.0 / 48.0,
    7.0 / 48.0,
    7.0 / 48.0,
    7.0 / 48.0,
    7.0 / 48.0,
];

/// ∂N_I/∂ξ_k (I = 0…9, k = 1…3) at the barycentric coordinates `l`.
const fn shape_derivatives(l: [f64; 4]) -> [[f64; 3]; 10] {
    // ∂N_I/∂L_m, then ∂/∂ξ_k = ∂/∂L_k − ∂/∂L_0
    let mut dl = [[0.0; 4]; 10];
    let mut i = 0;
    while i < 4 {
        dl[i][i] = 4.0 * l[i] - 1.0;
        i += 1;
    }
    let mut e = 0;
    while e < 6 {
        let (a, b) = EDGES[e];
        dl[4 + e][a] = 4.0 * l[b];
        dl[4 + e][b] = 4.0 * l[a];
        e += 1;
    }
    let mut d = [[0.0; 3]; 10];
    let mut n = 0;
    while n < 10 {
        let mut k = 0;
        while k < 3 {
            d[n][k] = dl[n][k + 1] - dl[n][0];
            k += 1;
        }
        n += 1;
    }
    d
}

/// The barycentric coordinates of point `k` of the rule (a at corner k, b elsewhere).
const fn gauss_point(k: usize) -> [f64; 4] {
    let mut l = [GB; 4];
    l[k] = GA;
    l
}

/// ∂N/∂ξ at the four integration points.
pub const DN_GAUSS: [[[f64; 3]; 10]; 4] = [
    shape_derivatives(gauss_point(0)),
    shape_derivatives(gauss_point(1)),
    shape_derivatives(gauss_point(2)),
    shape_derivatives(gauss_point(3)),
];

/// ∂N/∂ξ at the four corners.
const DN_CORNER: [[[f64; 3]; 10]; 4] = [
    shape_derivatives([1.0, 0.0, 0.0, 0.0]),
    shape_derivatives([0.0, 1.0, 0.0, 0.0]),
    shape_derivatives([0.0, 0.0, 1.0, 0.0]),
    shape_derivatives([0.0, 0.0, 0.0, 1.0]),
];

type M3<T = f64> = [[T; 3]; 3];

/// The node P_mn of the quadratic interpolation between corners m and n: the corner m itself
/// (n = m) or the mid-edge node of the edge (m, n).
const fn edge_nodes() -> [[usize; 4]; 4] {
    let mut p = [[0; 4]; 4];
    let mut m = 0;
    while m < 4 {
        p[m][m] = m;
        m += 1;
    }
    let mut e = 0;
    while e < 6 {
        let (a, b) = EDGES[e];
        p[a][b] = 4 + e;
        p[b][a] = 4 + e;
        e += 1;
    }
    p
}

/// [`edge_nodes`].
const P: [[usize; 4]; 4] = edge_nodes();

/// The Jacobians J_g = Σ_I x_I ⊗ ∂N_I/∂ξ at the four integration points in closed form, on one
/// number or lanes: ∂x/∂L_m = 4·Σ_n L_n·x_{P_mn} − x_m is linear in the barycentric
/// coordinates, so at point g (L_g = a, the others b) column k of J_g is
/// B_k + 4(a − b)·(x_{P_kg} − x_{P_0g}) with B_k = 4b·(R_k − R_0) − (x_k − x_0) and
/// R_m = Σ_n x_{P_mn} (~110 flops against 720 for the sums over the tabulated ∂N/∂ξ). Linear
/// in `x`: G_ξ of the displacements alike.
#[inline(always)]
fn jacobians<T: Real>(x: &[[T; 3]; 10]) -> [M3<T>; 4] {
    let zero = T::splat(0.0);
    let mut r = [[zero; 3]; 4];
    for (m, rm) in r.iter_mut().enumerate() {
        for (c, rmc) in rm.iter_mut().enumerate() {
            *rmc = x[P[m][0]][c] + x[P[m][1]][c] + x[P[m][2]][c] + x[P[m][3]][c];
        }
    }
    let (cb, ca) = (T::splat(4.0 * GB), T::splat(4.0 * (GA - GB)));
    let mut base = [[zero; 3]; 3];
    for (k, bk) in base.iter_mut().enumerate() {
        for (c, bkc) in bk.iter_mut().enumerate() {
            *bkc = cb * (r[k + 1][c] - r[0][c]) - (x[k + 1][c] - x[0][c]);
        }
    }
    let mut j = [[[zero; 3]; 3]; 4];
    for (g, jg) in j.iter_mut().enumerate() {
        for (c, jgc) in jg.iter_mut().enumerate() {
            for (k, jgck) in jgc.iter_mut().enumerate() {
                *jgck = base[k][c] + ca * (x[P[k + 1][g]][c] - x[P[0][g]][c]);
            }
        }
    }
    j
}

/// det J from J and its adjugate (the first row of J times the first column of adj J).
#[inline(always)]
fn det_adj<T: Real>(j: &M3<T>, a: &M3<T>) -> T {
    j[0][0] * a[0][0] + j[0][1] * a[1][0] + j[0][2] * a[2][0]
}

/// The strain increment and spin of a point from its Jacobian at t_n `jn` and the
/// displacements' G_ξ `gx` (module doc): J_{n−½} = J_n − ½G_ξ, ∇Δu = G_ξ·adj(J_{n−½})/det.
#[inline(always)]
fn point_increment<T: Real>(jn: &M3<T>, gx: &M3<T>) -> ([T; 6], [T; 3]) {
    let h = T::splat(0.5);
    let mut jm = *jn;
    for (jr, gr) in jm.iter_mut().zip(gx) {
        for (j, g) in jr.iter_mut().zip(gr) {
            *j = *j - h * *g;
        }
    }
    let am = adjugate(&jm);
    let inv = T::splat(1.0) / det_adj(&jm, &am);
    let mut grad = [[T::splat(0.0); 3]; 3];
    for (gr, x) in grad.iter_mut().zip(gx) {
        for (c, gc) in gr.iter_mut().enumerate() {
            *gc = inv * (x[0] * am[0][c] + x[1] * am[1][c] + x[2] * am[2][c]);
        }
    }
    strain_and_spin(&grad)
}

/// The columns Q_g1…Q_g3 of M_g = σ_g·adj(J_g)ᵀ and Q_g0 = −(Q_g1 + Q_g2 + Q_g3), from the
/// stress `s` and the adjugate `an` of J_n at the point (M_g·∂N/∂ξ = Σ_m Q_gm·∂N/∂L_m).
#[inline(always)]
fn point_columns<T: Real>(s: &[T; 6], an: &M3<T>) -> [[T; 3]; 4] {
    let t = [[s[0], s[5], s[4]], [s[5], s[1], s[3]], [s[4], s[3], s[2]]];
    let mut q = [[T::splat(0.0); 3]; 4];
    for k in 0..3 {
        for r in 0..3 {
            q[k + 1][r] = t[r][0] * an[k][0] + t[r][1] * an[k][1] + t[r][2] * an[k][2];
        }
    }
    for r in 0..3 {
        q[0][r] = -(q[1][r] + q[2][r] + q[3][r]);
    }
    q
}

/// The nodal forces f_I = −Σ_g M_g·∂N_I/∂ξ(g)/24 in closed form over the points from their
/// columns `q` ([`point_columns`]): with ∂N_i/∂L_i = 4L_i − 1 at a corner, (4L_b, 4L_a) on
/// (L_a, L_b) at the edge (a, b), and S_m = Σ_g Q_gm,
/// f_i = −((4b − 1)·S_i + 4(a − b)·Q_ii)/24 and
/// f_ab = −(4b·(S_a + S_b) + 4(a − b)·(Q_ba + Q_ab))/24.
#[inline(always)]
fn nodal_forces<T: Real>(q: &[[[T; 3]; 4]; 4]) -> [[T; 3]; 10] {
    let zero = T::splat(0.0);
    let mut sm = [[zero; 3]; 4];
    for (m, smm) in sm.iter_mut().enumerate() {
        for (r, smr) in smm.iter_mut().enumerate() {
            *smr = q[0][m][r] + q[1][m][r] + q[2][m][r] + q[3][m][r];
        }
    }
    let corner = T::splat((4.0 * GB - 1.0) / 24.0);
    let edge = T::splat(4.0 * GB / 24.0);
    let own = T::splat(4.0 * (GA - GB) / 24.0);
    let mut f = [[zero; 3]; 10];
    for i in 0..4 {
        for r in 0..3 {
            f[i][r] = -(corner * sm[i][r] + own * q[i][i][r]);
        }
    }
    for (e, &(a, b)) in EDGES.iter().enumerate() {
        for r in 0..3 {
            f[4 + e][r] = -(edge * (sm[a][r] + sm[b][r]) + own * (q[b][a][r] + q[a][b][r]));
        }
    }
    f
}

/// J[i][k] = Σ_I x_I[i]·d_I[k].
#[inline(always)]
fn jacobian(x: &[V3; 10], d: &[[f64; 3]; 10]) -> M3 {
    let mut j = [[0.0; 3]; 3];
    for (xi, di) in x.iter().zip(d) {
        for r in 0..3 {
            for k in 0..3 {
                j[r][k] += xi[r] * di[k];
            }
        }
    }
    j
}

#[inline(always)]
fn det<T: Real>(j: &M3<T>) -> T {
    j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0])
}

/// The adjugate: J⁻¹ = adj(J)/det J.
#[inline(always)]
fn adjugate<T: Real>(j: &M3<T>) -> M3<T> {
    [
        [
            j[1][1] * j[2][2] - j[1][2] * j[2][1],
            j[0][2] * j[2][1] - j[0][1] * j[2][2],
            j[0][1] * j[1][2] - j[0][2] * j[1][1],
        ],
        [
            j[1][2] * j[2][0] - j[1][0] * j[2][2],
            j[0][0] * j[2][2] - j[0][2] * j[2][0],
            j[0][2] * j[1][0] - j[0][0] * j[1][2],
        ],
        [
            j[1][0] * j[2][1] - j[1][1] * j[2][0],
            j[0][1] * j[2][0] - j[0][0] * j[2][1],
            j[0][0] * j[1][1] - j[0][1] * j[1][0],
        ],
    ]
}

/// adj(J)ᵀ·d·s: the gradient ∇N = J⁻ᵀ·d times s·det J.
#[inline(always)]
fn adj_t_times(a: &M3, d: [f64; 3], s: f64) -> V3 {
    [
        s * (a[0][0] * d[0] + a[1][0] * d[1] + a[2][0] * d[2]),
        s * (a[0][1] * d[0] + a[1][1] * d[1] + a[2][1] * d[2]),
        s * (a[0][2] * d[0] + a[1][2] * d[1] + a[2][2] * d[2]),
    ]
}

/// Shape-function gradients ∇N_I and weights W = det J/24 at the four integration points of
/// the element `x` (W ≤ 0 where inverted).
pub fn gradients(x: &[V3; 10]) -> ([[V3; 10]; 4], [f64; 4]) {
    let mut n = [[[0.0; 3]; 10]; 4];
    let mut w = [0.0; 4];
    for g in 0..4 {
        let j = jacobian(x, &DN_GAUSS[g]);
        let dj = det(&j);
        let a = adjugate(&j);
        for (ni, di) in n[g].iter_mut().zip(&DN_GAUSS[g]) {
            *ni = adj_t_times(&a, *di, 1.0 / dj);
        }
        w[g] = dj / 24.0;
    }
    (n, w)
}

/// The eigenvalues of a symmetric 3×3 matrix (xx, yy, zz, yz, xz, xy), largest first, by the
/// trigonometric closed form (Smith, CACM 4:168, 1961).
pub fn eigenvalues(m: [f64; 6]) -> [f64; 3] {
    let p1 = m[3] * m[3] + m[4] * m[4] + m[5] * m[5];
    let q = (m[0] + m[1] + m[2]) / 3.0;
    let p2 = (m[0] - q).powi(2) + (m[1] - q).powi(2) + (m[2] - q).powi(2) + 2.0 * p1;
    if p2 == 0.0 {
        return [q; 3];
    }
    let p = (p2 / 6.0).sqrt();
    let b = [
        (m[0] - q) / p,
        (m[1] - q) / p,
        (m[2] - q) / p,
        m[3] / p,
        m[4] / p,
        m[5] / p,
    ];
    let det = b[0] * (b[1] * b[2] - b[3] * b[3]) - b[5] * (b[5] * b[2] - b[3] * b[4])
        + b[4] * (b[5] * b[3] - b[1] * b[4]);
    let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
    let e0 = q + 2.0 * p * phi.cos();
    let e2 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [e0, 3.0 * q - e0 - e2, e2]
}

/// θ = max over |P|_F = 1 of λ(tr Γ)² + 2μ|sym Γ|² with Γ = P·Ñ, for the point matrix
/// G = ÑᵀÑ (module doc): the largest eigenvalue of λ·s sᵀ + 2μ·diag(g), g = eig(G), s = √g.
pub fn point_bound(gm: [f64; 6], lambda: f64, mu: f64) -> f64 {
    let g = eigenvalues(gm).map(|e| e.max(0.0));
    let s = g.map(f64::sqrt);
    largest_eigenvalue([
        lambda * g[0] + 2.0 * mu * g[0],
        lambda * g[1] + 2.0 * mu * g[1],
        lambda * g[2] + 2.0 * mu * g[2],
        lambda * s[1] * s[2],
        lambda * s[0] * s[2],
        lambda * s[0] * s[1],
    ])
}

fn ten<X>(x: &[X]) -> &[X; 10] {
    x.try_into().expect("a tet10 has 10 nodes")
}

impl Solid for Tet10 {
    const NAME: &'static str = "tet10";
    const NODES: usize = 10;
    const POINTS: usize = 4;
    const VTK_CELL: u8 = 24;

    fn volume(x: &[V3]) -> Result<f64, &'static str> {
        let x = ten(x);
        let mut dets = [0.0; 8];
        for g in 0..4 {
            dets[g] = det(&jacobian(x, &DN_GAUSS[g]));
            dets[4 + g] = det(&jacobian(x, &DN_CORNER[g]));
        }
        let v = dets[..4].iter().sum::<f64>() / 24.0;
        let scale3 = (0..4)
            .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
            .map(|(i, j)| norm2(sub(x[i], x[j])))
            .fold(0.0, f64::max)
            .powf(1.5);
        if !v.is_finite() || dets.iter().any(|d| !d.is_finite()) {
            return Err("degenerate (a non-finite Jacobian: coincident or non-finite nodes)");
        }
        let (_, v4) = super::tet4::gradients(&[x[0], x[1], x[2], x[3]]);
        let tol = 1e-12 * scale3;
        if v4 < -tol {
            return Err(
                "inverted (negative volume: corners 1, 2, 3 turn clockwise seen from corner 0)",
            );
        }
        if v4.abs() <= tol && v.abs() <= tol {
            return Err("degenerate (zero volume: its nodes lie in a plane or on a line)");
        }
        if v <= tol || dets[..4].iter().any(|&d| d <= 0.0) {
            return Err("inverted (Jacobian <= 0 at an integration point: a mid-edge node lies too far from its edge's midpoint)");
        }
        if dets[4..].iter().any(|&d| d <= 0.0) {
            return Err("inverted (Jacobian <= 0 at a corner: a mid-edge node lies too far from its edge's midpoint)");
        }
        Ok(v)
    }

    fn lumped_masses(x: &[V3], rho: f64, m: &mut [f64]) {
        let x = ten(x);
        let v: f64 = DN_GAUSS.iter().map(|d| det(&jacobian(x, d))).sum::<f64>() / 24.0;
        for (mi, fr) in m[..10].iter_mut().zip(MASS_FRACTIONS) {
            *mi = fr * rho * v;
        }
    }

    fn critical_dt(x: &[V3], mat: &Prepared) -> f64 {
        let x = ten(x);
        let (n, w) = gradients(x);
        if !w.iter().all(|&wg| wg > 0.0) {
            // inverted at a point: no stable step (the force stage refuses the element)
            return 0.0;
        }
        let v: f64 = w.iter().sum();
        let (l, mu) = (mat.lambda, mat.mu);
        // p_I = ∇N_I·√(W_gp/m_I): the mass-scaled, weighted gradients
        let mut p = [[[0.0; 3]; 10]; 4];
        for g in 0..4 {
            for i in 0..10 {
                let s = (w[g] / (MASS_FRACTIONS[i] * mat.density * v)).sqrt();
                p[g][i] = [s * n[g][i][0], s * n[g][i][1], s * n[g][i][2]];
            }
        }
        // (1) the sum of the points' exact maxima
        let mut sum_points = 0.0;
        for pg in &p {
            let mut gm = [0.0; 6];
            for d in pg {
                gm[0] += d[0] * d[0];
                gm[1] += d[1] * d[1];
                gm[2] += d[2] * d[2];
                gm[3] += d[1] * d[2];
                gm[4] += d[0] * d[2];
                gm[5] += d[0] * d[1];
            }
            sum_points += point_bound(gm, l, mu);
        }
        // (2) block Gershgorin on A = M^{-1/2}KM^{-1/2} with 3×3 blocks
        // A_IJ = λS + μSᵀ + μ·tr(S)·I, S = Σ_gp p_I ⊗ p_J: b_II = λ_max(A_II),
        // b_IJ = |A_IJ|_F ≥ |A_IJ|_2, and ω² ≤ max_I (b·d)_I/d_I for every d > 0
        let mut b = [[0.0; 10]; 10];
        for i in 0..10 {
            for j in i..10 {
                let mut s = [[0.0; 3]; 3];
                for pg in &p {
                    let (a, c) = (pg[i], pg[j]);
                    for r in 0..3 {
                        for k in 0..3 {
                            s[r][k] += a[r] * c[k];
                        }
                    }
                }
                let tr = s[0][0] + s[1][1] + s[2][2];
                if i == j {
                    let sym = [s[0][0], s[1][1], s[2][2], s[1][2], s[0][2], s[0][1]];
                    b[i][i] = (l + mu) * largest_eigenvalue(sym) + mu * tr;
                } else {
                    let mut f2 = 0.0;
                    for r in 0..3 {
                        for k in 0..3 {
                            let e = l * s[r][k] + mu * s[k][r] + if r == k { mu * tr } else { 0.0 };
                            f2 += e * e;
                        }
                    }
                    b[i][j] = f2.sqrt();
                    b[j][i] = b[i][j];
                }
            }
        }
        // d: Gershgorin (d = 1), then power iterates of b towards its Perron vector
        // (Collatz–Wielandt: each iterate's max ratio bounds the Perron root from above)
        let mut d = [1.0; 10];
        let mut gersh = f64::INFINITY;
        for _ in 0..4 {
            let bd: [f64; 10] = std::array::from_fn(|i| (0..10).map(|j| b[i][j] * d[j]).sum());
            gersh = gersh.min((0..10).map(|i| bd[i] / d[i]).fold(0.0, f64::max));
            d = bd;
        }
        2.0 / sum_points.min(gersh).sqrt()
    }

    #[inline(always)]
    fn forces(
        x: &[V3],
        v: &[V3],
        dt: f64,
        mat: &Prepared,
        pts: &mut [PointState],
        energy: bool,
        f: &mut [V3],
    ) -> Result<Work, &'static str> {
        let x = ten(x);
        // the Jacobians at x_n first: an inverted element leaves its points untouched
        let jn = jacobians(x);
        let an = [0, 1, 2, 3].map(|g| adjugate(&jn[g]));
        let dn = [0, 1, 2, 3].map(|g| det_adj(&jn[g], &an[g]));
        if !dn.iter().all(|&d| d > 0.0) {
            return Err("inverted during the run (Jacobian <= 0 at an integration point)");
        }
        let v = ten(v);
        let mut du = [[0.0; 3]; 10];
        for (d, vi) in du.iter_mut().zip(v) {
            *d = scale(*vi, dt);
        }
        let gx = jacobians(&du);
        let mut q = [[[0.0; 3]; 4]; 4];
        let mut work = Work::default();
        for g in 0..4 {
            let (de, spin) = point_increment(&jn[g], &gx[g]);
            let p = &mut pts[g];
            p.stress = rotated(&p.stress, &spin);
            let plastic = mat.update(p, &de, dt);
            q[g] = point_columns(&p.stress, &an[g]);
            point_work(&mut work, mat, dn[g], plastic, &p.stress, energy);
        }
        f[..10].copy_from_slice(&nodal_forces(&q));
        Ok(work)
    }

    #[inline(always)]
    fn forces_lanes<T: Lanes>(
        nodes: &[u32],
        pos: &[V3],
        vel: &[V3],
        dt: f64,
        mat: &Prepared,
        pts: &mut [PointState],
        energy: bool,
        f: &mut [V3],
    ) -> Option<[Work; LANES]> {
        let jn = jacobians(&gather::<T, 10>(nodes, pos));
        let zero = T::splat(0.0);
        let (mut an, mut dn) = ([[[zero; 3]; 3]; 4], [zero; 4]);
        let mut positive = T::mask(true);
        for g in 0..4 {
            an[g] = adjugate(&jn[g]);
            dn[g] = det_adj(&jn[g], &an[g]);
            positive = positive & dn[g].gt(zero);
        }
        if T::bits(positive) != (1 << LANES) - 1 {
            return None;
        }
        let v = gather::<T, 10>(nodes, vel);
        let dtl = T::splat(dt);
        let mut du = [[zero; 3]; 10];
        for (d, vi) in du.iter_mut().zip(&v) {
            *d = scale(*vi, dtl);
        }
        let gx = jacobians(&du);
        let mut q = [[[zero; 3]; 4]; 4];
        let mut out = [Work::default(); LANES];
        for g in 0..4 {
            let (de, spin) = point_increment(&jn[g], &gx[g]);
            let s = rotated(&point_stress::<T>(pts, 4, g), &spin);
            let (s, plastic) = update_points(mat, s, &de, dt, pts, 4, g);
            q[g] = point_columns(&s, &an[g]);
            let dn = numbers(dn[g]);
            for (l, o) in out.iter_mut().enumerate() {
                point_work(o, mat, dn[l], plastic[l], &pts[l * 4 + g].stress, energy);
            }
        }
        scatter(&nodal_forces(&q), f);
        Some(out)
    }
}

/// Adds point g's share to an element's `work`: its weight det J/24 times its plastic work
/// density and (when `energy`) the elastic energy density of its stress `s`.
#[inline(always)]
fn point_work(work: &mut Work, mat: &Prepared, det: f64, plastic: f64, s: &Voigt, energy: bool) {
    let wg = det / 24.0;
    if energy {
        work.elastic += wg * mat.elastic_energy(s);
    }
    work.plastic += wg * plastic;
}

#[cfg(test)]
mod tests {
    use super::super::stress_times;
    use super::*;
    use crate::laws::solid::SolidMat;
    use nalgebra::{DMatrix, SymmetricEigen};

    fn steel() -> Prepared {
        SolidMat::elastic(7850.0, 210e9, 0.3).prepare()
    }

    fn mid(a: V3, b: V3) -> V3 {
        [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ]
    }

    /// A T10 with straight edges on the corners `c`.
    fn straight(c: [V3; 4]) -> [V3; 10] {
        std::array::from_fn(|i| {
            if i < 4 {
                c[i]
            } else {
                mid(c[EDGES[i - 4].0], c[EDGES[i - 4].1])
            }
        })
    }

    fn distorted_corners() -> [V3; 4] {
        [
            [0.1, -0.05, 0.02],
            [1.3, 0.2, -0.1],
            [0.2, 0.9, 0.15],
            [0.3, 0.25, 1.1],
        ]
    }

    /// The distorted element with curved edges (mid-edge nodes moved off the midpoints).
    fn curved() -> [V3; 10] {
        let mut x = straight(distorted_corners());
        let offs = [
            [0.04, -0.03, 0.02],
            [-0.02, 0.05, 0.01],
            [0.03, 0.01, -0.04],
            [-0.03, 0.02, 0.03],
            [0.02, -0.04, -0.02],
            [0.01, 0.03, 0.05],
        ];
        for (k, o) in offs.iter().enumerate() {
            for c in 0..3 {
                x[4 + k][c] += o[c];
            }
        }
        x
    }

    fn regular_corners() -> [V3; 4] {
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 0.75f64.sqrt(), 0.0],
            [0.5, 0.75f64.sqrt() / 3.0, (2.0f64 / 3.0).sqrt()],
        ]
    }

    fn mat_vec(g: &M3, p: V3) -> V3 {
        std::array::from_fn(|i| (0..3).map(|j| g[i][j] * p[j]).sum())
    }

    /// The static stiffness (30×30, dof 3I + i) by central differences of `forces` from a
    /// stress-free state: K = −∂f/∂u.
    fn stiffness_from_forces(x: &[V3; 10], mat: &Prepared) -> DMatrix<f64> {
        let h = 1e-7;
        let dt = 1.0;
        let mut k = DMatrix::zeros(30, 30);
        for col in 0..30 {
            let mut fs = [[[0.0; 3]; 10]; 2];
            for (s, sign) in [1.0, -1.0].iter().enumerate() {
                let mut xe = *x;
                let mut v = [[0.0; 3]; 10];
                xe[col / 3][col % 3] += sign * h;
                v[col / 3][col % 3] = sign * h / dt;
                let mut pts = [PointState::default(); 4];
                Tet10::forces(&xe, &v, dt, mat, &mut pts, false, &mut fs[s]).unwrap();
            }
            for row in 0..30 {
                k[(row, col)] = -(fs[0][row / 3][row % 3] - fs[1][row / 3][row % 3]) / (2.0 * h);
            }
        }
        k
    }

    /// The analytic stiffness Σ_gp W·BᵀDB.
    fn stiffness(x: &[V3; 10], mat: &Prepared) -> DMatrix<f64> {
        let (n, w) = gradients(x);
        let (l, m) = (mat.lambda, mat.mu);
        let mut k = DMatrix::zeros(30, 30);
        for g in 0..4 {
            for a in 0..10 {
                for b in 0..10 {
                    let (na, nb) = (n[g][a], n[g][b]);
                    let dd: f64 = (0..3).map(|c| na[c] * nb[c]).sum();
                    for i in 0..3 {
                        for j in 0..3 {
                            let mut kij = l * na[i] * nb[j] + m * na[j] * nb[i];
                            if i == j {
                                kij += m * dd;
                            }
                            k[(3 * a + i, 3 * b + j)] += w[g] * kij;
                        }
                    }
                }
            }
        }
        k
    }

    /// The exact ω²_max of M⁻¹K with the lumped masses.
    fn exact_omega2(x: &[V3; 10], mat: &Prepared) -> f64 {
        let k = stiffness(x, mat);
        let mut m = [0.0; 10];
        Tet10::lumped_masses(x, mat.density, &mut m);
        let a = DMatrix::from_fn(30, 30, |r, c| k[(r, c)] / (m[r / 3] * m[c / 3]).sqrt());
        SymmetricEigen::new(a).eigenvalues.max()
    }

    #[test]
    fn the_reference_tables_are_consistent() {
        // Σ_I ∂N_I/∂ξ = 0 and Σ_I x_I ⊗ ∂N_I/∂ξ = I on the reference element
        let xr = straight([[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        for d in DN_GAUSS.iter().chain(&DN_CORNER) {
            let j = jacobian(&xr, d);
            for r in 0..3 {
                assert!((0..10).map(|i| d[i][r]).sum::<f64>().abs() < 1e-14);
                for c in 0..3 {
                    assert!((j[r][c] - (r == c) as u8 as f64).abs() < 1e-14);
                }
            }
        }
        assert!((Tet10::volume(&xr).unwrap() - 1.0 / 6.0).abs() < 1e-15);
    }

    fn patch(x: [V3; 10]) {
        let mat = steel();
        let gr = [[1e-4, 2e-5, -3e-5], [0.0, -5e-5, 1e-5], [4e-5, 0.0, 2e-4]];
        let dt = 1e-6;
        let u = |p: V3| mat_vec(&gr, p);
        let xe: [V3; 10] = std::array::from_fn(|i| crate::core::vec3::add(x[i], u(x[i])));
        let v: [V3; 10] = std::array::from_fn(|i| crate::core::vec3::scale(u(x[i]), 1.0 / dt));
        let mut pts = [PointState::default(); 4];
        let mut f = [[0.0; 3]; 10];
        Tet10::forces(&xe, &v, dt, &mat, &mut pts, true, &mut f).unwrap();
        // the exact mid-step gradient of Δu = G·x₀ at x_{n−½} = (I + G/2)·x₀: G·(I + G/2)⁻¹
        let ih = nalgebra::Matrix3::from_fn(|i, j| (i == j) as u8 as f64 + 0.5 * gr[i][j]);
        let gm = nalgebra::Matrix3::from_fn(|i, j| gr[i][j]) * ih.try_inverse().unwrap();
        let gm: M3 = std::array::from_fn(|i| std::array::from_fn(|j| gm[(i, j)]));
        let (de, _) = strain_and_spin(&gm);
        let mut want = PointState::default();
        mat.update(&mut want, &de, dt);
        let s0 = 210e9 * 1e-4;
        let mut worst = 0.0f64;
        for p in &pts {
            for k in 0..6 {
                worst = worst.max((p.stress[k] - want.stress[k]).abs() / s0);
            }
        }
        assert!(worst < 1e-10, "stress off Hooke by {worst:e} of E·1e-4");
        let fmax = f.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
        for c in 0..3 {
            let s: f64 = f.iter().map(|fi| fi[c]).sum();
            assert!(s.abs() < 1e-12 * fmax, "net force {s} of {fmax}");
        }
    }

    #[test]
    fn a_uniform_strain_gives_the_hooke_stress_at_every_point_straight_edges() {
        patch(straight(distorted_corners()));
    }

    #[test]
    fn a_uniform_strain_gives_the_hooke_stress_at_every_point_curved_edges() {
        patch(curved());
    }

    #[test]
    fn a_uniform_stress_gives_the_consistent_nodal_forces() {
        // straight edges: ∫∇N_corner dV = 0, ∫∇N_ij dV = V(∇L_i + ∇L_j)
        let c = distorted_corners();
        let x = straight(c);
        let (gl, vol) = super::super::tet4::gradients(&c);
        let s = [3e6, -1e6, 2e6, 5e5, -7e5, 4e5];
        let mut pts = [PointState {
            stress: s,
            plastic_strain: 0.0,
        }; 4];
        let mut f = [[0.0; 3]; 10];
        Tet10::forces(&x, &[[0.0; 3]; 10], 1e-6, &steel(), &mut pts, false, &mut f).unwrap();
        let scale = 3e6 * vol;
        for i in 0..10 {
            let want = if i < 4 {
                [0.0; 3]
            } else {
                let (a, b) = EDGES[i - 4];
                let g = crate::core::vec3::scale(crate::core::vec3::add(gl[a], gl[b]), vol);
                stress_times(&s, g)
            };
            for k in 0..3 {
                assert!(
                    (f[i][k] - want[k]).abs() < 1e-13 * scale,
                    "{i} {k}: {} vs {}",
                    f[i][k],
                    want[k]
                );
            }
        }
    }

    #[test]
    fn a_rigid_rotation_of_ninety_degrees_leaves_no_stress() {
        let (x0, mat) = (curved(), steel());
        let mut pts = [PointState::default(); 4];
        let mut x = x0;
        let steps = 400;
        let dt = 1e-5;
        for k in 1..=steps {
            let th = std::f64::consts::FRAC_PI_2 * k as f64 / steps as f64;
            let (c, s) = (th.cos(), th.sin());
            let xn: [V3; 10] = std::array::from_fn(|i| {
                let p = x0[i];
                [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
            });
            let v: [V3; 10] =
                std::array::from_fn(|i| crate::core::vec3::scale(sub(xn[i], x[i]), 1.0 / dt));
            let mut f = [[0.0; 3]; 10];
            Tet10::forces(&xn, &v, dt, &mat, &mut pts, false, &mut f).unwrap();
            x = xn;
        }
        let worst = pts
            .iter()
            .flat_map(|p| p.stress)
            .fold(0.0f64, |a, s| a.max(s.abs()));
        assert!(worst < 1e-9 * 210e9 * 1e-6, "stress {worst} Pa after 90°");
    }

    #[test]
    fn the_masses_are_positive_and_sum_to_the_element_mass() {
        for x in [straight(distorted_corners()), curved()] {
            let mut m = [0.0; 10];
            Tet10::lumped_masses(&x, 2400.0, &mut m);
            let v = Tet10::volume(&x).unwrap();
            assert!(m.iter().all(|&mi| mi > 0.0));
            assert!((m.iter().sum::<f64>() - 2400.0 * v).abs() < 1e-12 * 2400.0 * v);
            assert!((m[0] - 2400.0 * v / 32.0).abs() < 1e-12 * m[0]);
            assert!((m[9] - 7.0 * 2400.0 * v / 48.0).abs() < 1e-12 * m[9]);
        }
    }

    #[test]
    fn the_critical_time_step_is_a_tight_lower_bound_of_the_element_eigenvalue() {
        // ν = 0.25 (λ = μ), then steel ν = 0.3 and a nearly incompressible ν = 0.45
        let mats = [
            SolidMat::elastic(2500.0, 25e9, 0.25).prepare(),
            steel(),
            SolidMat::elastic(1000.0, 1e9, 0.45).prepare(),
        ];
        let h = (2.0f64 / 3.0).sqrt();
        // measured bound/exact ratios (ν = 0.25): regular 0.7680, distorted 0.8306, curved 0.8483
        let cases = [
            ("regular", straight(regular_corners()), 0.7680),
            ("distorted", straight(distorted_corners()), 0.8306),
            ("curved", curved(), 0.8483),
        ];
        for (mi, mat) in mats.iter().enumerate() {
            let cd = mat.wave_speed();
            for (name, x, want) in &cases {
                let bound = Tet10::critical_dt(x, mat);
                let exact = 2.0 / exact_omega2(x, mat).sqrt();
                let ratio = bound / exact;
                eprintln!(
                    "ν = {}: {name}: ratio {ratio:.4}, exact·c_d/h_reg {:.4}",
                    mat.poisson,
                    exact * cd / h
                );
                assert!(
                    ratio <= 1.0,
                    "{name}: bound {bound:e} above the exact {exact:e}"
                );
                if mi == 0 {
                    assert!((ratio - want).abs() < 1e-4, "{name}: ratio {ratio}");
                    if *name == "regular" {
                        // docs/fe.md §2: 0.327·h_alt/c_d
                        assert!((exact * cd / h - 0.3267).abs() < 1e-4, "{}", exact * cd / h);
                    }
                }
            }
        }
    }

    #[test]
    fn the_stiffness_is_symmetric_with_six_rigid_modes() {
        let mat = steel();
        for x in [straight(regular_corners()), curved()] {
            let kf = stiffness_from_forces(&x, &mat);
            let ka = stiffness(&x, &mat);
            let kmax = ka.abs().max();
            // measured: asymmetry 4e-15 and 5e-15, forces vs analytic 1.3e-14 and 9e-15
            let asym = (&kf - kf.transpose()).abs().max() / kmax;
            let diff = (&kf - &ka).abs().max() / kmax;
            assert!(asym < 1e-13, "asymmetry {asym:e}");
            assert!(diff < 1e-13, "forces vs analytic {diff:e}");
            let mut e: Vec<f64> = SymmetricEigen::new(kf)
                .eigenvalues
                .iter()
                .copied()
                .collect();
            e.sort_by(|a, b| a.partial_cmp(b).unwrap());
            // measured: |e₀…e₅| ≤ 1e-16·e_max; e₆ = 1.2e-2 (regular), 6.7e-3 (curved)·e_max
            for ek in &e[..6] {
                assert!(ek.abs() < 1e-14 * e[29], "rigid mode {ek:e} of {:e}", e[29]);
            }
            assert!(
                e[6] > 5e-3 * e[29],
                "7th eigenvalue {:e} of {:e}",
                e[6],
                e[29]
            );
        }
    }

    #[test]
    fn inverted_and_degenerate_elements_are_refused() {
        let mut c = distorted_corners();
        c.swap(1, 2);
        let e = Tet10::volume(&straight(c)).unwrap_err();
        assert!(e.contains("inverted (negative volume"), "{e}");
        // mid-edge node (0,1) pushed through the element beyond the opposite edge (2,3)
        let mut x = straight(distorted_corners());
        let m23 = mid(x[2], x[3]);
        let m01 = x[4];
        x[4] = std::array::from_fn(|k| m01[k] + 1.5 * (m23[k] - m01[k]));
        let e = Tet10::volume(&x).unwrap_err();
        assert!(e.contains("inverted (Jacobian <= 0"), "{e}");
        // and the run refuses it too, leaving the points untouched
        let mut pts = [PointState::default(); 4];
        let mut f = [[0.0; 3]; 10];
        let v = [[1.0; 3]; 10];
        let e = Tet10::forces(&x, &v, 1e-6, &steel(), &mut pts, false, &mut f).unwrap_err();
        assert!(e.contains("inverted during the run"), "{e}");
        assert_eq!(pts, [PointState::default(); 4]);
        let flat = straight([[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]);
        let e = Tet10::volume(&flat).unwrap_err();
        assert!(e.contains("degenerate"), "{e}");
        assert!(Tet10::volume(&curved()).is_ok());
    }
}
