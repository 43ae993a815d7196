//! One-point corotational shells: the Belytschko–Lin–Tsay 4-node quadrilateral ([`Blt4`],
//! Belytschko, Lin & Tsay, CMAME 42:225, 1984; hourglass control after Belytschko & Tsay,
//! IJNME 19:405, 1983) and the 3-node C0 triangle ([`C0Tri`], Belytschko, Stolarski &
//! Carpenter, IJNME 20:787, 1984), sharing one kernel (docs/fe.md §1,
//! §1.5, §1.6; OpenRadioss `cforc3.F`, `chvis3.F`, `c3forc3.F`).
//!
//! **Frame.** Each evaluation builds a corotational frame (ê₁, ê₂, ê₃) at the element centre:
//! quad ê₃ = r₃₁ × r₄₂/|…| (the diagonals), triangle ê₃ = r₂₁ × r₃₁/|…|; ê₁ = r₂₁ projected
//! on the plane ⊥ ê₃ and normed; ê₂ = ê₃ × ê₁. Nodes are projected on the frame (x̂ᵢ, ŷᵢ); a
//! warped quad is accepted and treated as its projection (no warping correction). Refused
//! ([`Shell::area`] and at the force stage): a repeated node, zero area, a quad whose two
//! triangles on either diagonal have opposite normals (folded, or re-entrant: a negative
//! Jacobian at a corner).
//!
//! **Kinematics** (updated Lagrangian, as the solids, module doc of [`super`]). The rates are
//! taken in the mid-step configuration x_{n−½} = x_n − ½·v·dt (frame and gradients), the
//! forces in x_n. With ω the nodal angular velocities (right-hand rule; rotations about ê₁,
//! ê₂; the drilling ω̂𝓏 only in the drilling penalty below), the Mindlin velocity through the
//! thickness is
//! v(ẑ) = vᵐ + ω × ẑê₃, i.e. v̂ₓ = v̂ₓᵐ + ẑω̂ᵧ, v̂ᵧ = v̂ᵧᵐ − ẑω̂ₓ. With B₁ᵢ = ∂Nᵢ/∂x̂,
//! B₂ᵢ = ∂Nᵢ/∂ŷ at the centre (quad: B₁ = [ŷ₂₄, ŷ₃₁, ŷ₄₂, ŷ₁₃]/2A, B₂ = [x̂₄₂, x̂₁₃, x̂₂₄, x̂₃₁]/2A;
//! triangle: the linear gradients) and N̄ = 1/NODES:
//!
//! * membrane d̂ₓₓ = B₁·v̂ₓ, d̂ᵧᵧ = B₂·v̂ᵧ, 2d̂ₓᵧ = B₂·v̂ₓ + B₁·v̂ᵧ;
//! * curvature κ̂ₓₓ = B₁·ω̂ᵧ, κ̂ᵧᵧ = −B₂·ω̂ₓ, 2κ̂ₓᵧ = B₂·ω̂ᵧ − B₁·ω̂ₓ;
//! * transverse shear 2d̂ₓ𝓏 = B₁·v̂𝓏 + N̄Σω̂ᵧ, 2d̂ᵧ𝓏 = B₂·v̂𝓏 − N̄Σω̂ₓ (these signs follow from
//!   the right-hand ω; the usual BLT tables write θ = −ω in the shear row), shear factor
//!   κ = 5/6 on the resultant.
//!
//! The angular velocities enter as the Cayley generator of the nodal rotation increment,
//! ω·tan(|ω|dt/2)/(|ω|dt/2): a rigid motion x_n = R·x_{n−1} then moves the nodes by
//! 2(R − I)(R + I)⁻¹·x_{n−½}, exactly the skew field whose axial vector the scaled ω is, so it
//! gives zero strain rate to round-off (membrane, curvature and transverse shear). The change is
//! O((ω·dt)²) (and meaningless for |ω|·dt near π, far beyond any explicit step).
//!
//! **Stress and frame rotation.** Integration point k (ζ_k ∈ [−1, 1], ẑ = ζ_k·t/2) stores its
//! stress in the element frame (xx, yy, 0, yz, xz, xy). The frame follows the element (ê₃ with
//! the normal, ê₁ with the side 1–2), so rigid rotations leave the stored components unchanged;
//! before each update the stress is rotated (Hughes–Winget, [`super::rotate_stress`]) about ê₃
//! by the material spin minus the frame's drill, ½(B₁·v̂ᵧ − B₂·v̂ₓ) − (v̂ᵧ₂ − v̂ᵧ₁)/(x̂₂ − x̂₁)
//! times dt, i.e. the in-plane rotation of the material relative to the frame (the frame's tilt
//! about ê₁, ê₂ carries the stress with it, the corotational assumption). The strain increment
//! at k is Δε = (d̂ + ẑκ̂)·dt, the plane-stress update is `point_update`.
//!
//! **Through the thickness:** 1 point the mid-surface, 2 Gauss points, 3 to [`MAX_POINTS`]
//! Gauss–Lobatto (the surfaces are points, so first yield is caught). Resultants (per length)
//! n = (t/2)Σ w_k σ_k, m = (t²/4)Σ w_k ζ_k σ_k, q = κ(t/2)Σ w_k τ_k, and the nodal forces and
//! moments are the virtual-power conjugates (local, then rotated to global):
//! f̂ₓᵢ = −A(B₁ᵢnₓₓ + B₂ᵢnₓᵧ), f̂ᵧᵢ = −A(B₂ᵢnᵧᵧ + B₁ᵢnₓᵧ), f̂𝓏ᵢ = −A(B₁ᵢqₓ + B₂ᵢqᵧ),
//! m̂ₓᵢ = A(B₂ᵢmᵧᵧ + B₁ᵢmₓᵧ + N̄qᵧ), m̂ᵧᵢ = −A(B₁ᵢmₓₓ + B₂ᵢmₓᵧ + N̄qₓ), m̂𝓏ᵢ from the drill.
//! The thickness is constant (no thickness update). `Work::elastic` is
//! Σ_k A(t/2)w_k·½σ:C⁻¹:σ with the transverse shears weighted by κ (the energy of q), the
//! plastic work Σ_k A(t/2)w_k times the points' plastic work densities.
//!
//! **Drilling penalty.** A Mindlin plate has no stiffness about its normal, so a nodal moment
//! along ê₃ meets none: it spins the node's ω̂𝓏 freely, and once the frames turn (a curved
//! mesh, a rolling element) that spin becomes bending and twist rates. In the roll-up test
//! (tests/fe_shells.rs) a round-off twist φ of the tip turns ê₂ off the fixed end moment M,
//! whose part M·sin φ along ê₃ is carried by in-plane bending in the continuum but was carried
//! by nothing here: the tip folded at load factor 0.195. Each node's rotation about ê₃ is tied
//! to the element's in-plane material rotation (Kanok-Nukulchai, IJNME 14:179, 1979; Hughes &
//! Brezzi, CMAME 72:105, 1989): θᵢ += (ω̂𝓏ᵢ − Ω̂)·dt, Ω̂ = ½Σⱼ(B₁ⱼv̂ᵧⱼ − B₂ⱼv̂ₓⱼ) (both
//! Cayley-scaled mid-step rates, equal in a rigid motion), stored in `ShellState::drill`;
//! m̂𝓏ᵢ = −k_dθᵢ and the in-plane conjugates of −Ω̂, f̂ₓⱼ −= ½B₂ⱼk_dΣθ, f̂ᵧⱼ += ½B₁ⱼk_dΣθ;
//! k_d = α·G·t·A with α = 0.01 (`DRILL_RATIO`), energy ½k_dΣθᵢ² in `Work::elastic`.
//!
//! **Hourglass (quad).** h = (1, −1, 1, −1), Belytschko–Bindeman γᵢ = hᵢ − (h·x̂)B₁ᵢ − (h·ŷ)B₂ᵢ
//! (orthogonal to every linear field, so rigid, constant-strain and constant-curvature modes
//! excite nothing). Five rates q̇ = (γ·v̂ₓ, γ·v̂ᵧ, γ·v̂𝓏, γ·ω̂ₓ, γ·ω̂ᵧ): γ is used for the two
//! rotation modes too (the usual BLT tables use h, which equals γ on parallelograms but would
//! load a constant curvature on a distorted quad). Generalised forces Q, nodal forces
//! f̂ᵢ −= γᵢ(Q₁, Q₂, Q₃), moments m̂ᵢ −= γᵢ(Q₄, Q₅). With the coefficient h_c
//! (`hourglass_coefficient`, hm = hf = hr of OpenRadioss):
//! * `Stiffness`: Q += K·q̇·dt, K_m = ¼h_c·E·t (OpenRadioss `chvis3.F` HH1), K_w =
//!   h_c·κG·t³/(6A²Σ(B₁ᵢ² + B₂ᵢ²)) (HH2 = ¼E·hf·κ/(3(1+ν))·t³/ΣPX², PX = A·B), K_θ =
//!   h_c·E·t³·A·Σ(B₁ᵢ² + B₂ᵢ²)/192 (LS-DYNA Q_B, in the absence of an OpenRadioss rotation
//!   stiffness). Stored in `ShellState::hourglass` (the membrane and rotation pairs turned with
//!   the stress's drill), energy ΣQ²/2K reported in `Work::hourglass`.
//! * `Viscous`: Q = C·q̇ with the linear terms of `chvis3.F`, C_m = h_c·¼ρc·t√A, C_w =
//!   h_c·¼ρc·t², C_θ = h_c·¼ρc·t²A (c the plate speed; the quadratic terms are left out); the
//!   work dissipated over the step, ½(Q_{n−1} + Q_n)·q̇_{n−½}·dt (trapezoidal along the step's
//!   motion, what the central-difference energy balance removes; C·q̇²·dt would overstate it
//!   near the stability limit, by 2.4× in the free-vibration test), is reported in
//!   `Work::hourglass`; Q_{n−1} is kept in `ShellState::hourglass` for it.
//!
//! **Bending accuracy** (test `a_cantilever_strip_bends_as_a_beam`, 1 m × 0.1 m × 0.01 m strip,
//! tip load, one element across): δ/δ_Euler–Bernoulli = 0.984, 0.995, 0.998 with 4, 8, 16 quads;
//! the triangles (each quad split in two) 0.22, 0.57, 0.82: the C0 triangle locks in bending
//! on coarse meshes (docs/fe.md §1: use it to close meshes).
//!
//! **Masses.** ρtA/NODES per node; rotary inertia ρtA/NODES·(t²/12 + A/9), OpenRadioss'
//! STIR = STI·(t²/12 + A/9) (`chvis3.F`): augmented beyond the physical t²/12 so the rotations
//! do not govern the time step.
//!
//! **Critical time step.** The local stiffness splits into the membrane block (v̂ₓ, v̂ᵧ, ω̂𝓏) and the
//! bending block (v̂𝓏, ω̂ₓ, ω̂ᵧ); the frame is the same for all nodes and the nodal masses are
//! isotropic, so ω²_max is the larger block's. Each block's ω² is bounded by the sum of the λ_max
//! of its parts in mass-scaled coordinates (all parts positive semi-definite): with
//! F = Σ(B₁ᵢ² + B₂ᵢ²), Λ = λ_max(Σ BᵢBᵢᵀ), λ* = Eν/(1 − ν²), m the node mass, I its inertia:
//! membrane At(λ*F + 2μΛ)/m (Cauchy–Schwarz, as [`super::tet4`]); bending (At³/12)(λ*F + 2μΛ)/I;
//! transverse shear AκGt·λ_max of the 2×2 Gram matrix of a₁ = (B₁/√m, N̄/√I),
//! a₂ = (B₂/√m, −N̄/√I); drilling k_d(1/I + N·F/(4m)) (the Gram matrix of its N rows);
//! hourglass K_m|γ|²/m, K_w|γ|²/m + K_θ|γ|²/I (stiffness form only).
//! With the viscous hourglass, each block's limit is the damped central-difference one,
//! (2/ω)(√(1 + ξ²) − ξ) with ξ = c/(2ω), c the block's largest damping rate (M⁻¹C) (Belytschko,
//! Liu & Moran, *Nonlinear Finite Elements*, §6.2). No calibrated length (OpenRadioss
//! `cdlen3.F`'s L is not a proven bound) is used.
//!
//! Measured (test `the_critical_time_step_is_below_the_element_eigenvalue`, steel, 5 points,
//! h_c = 0.01): against the exact 2/ω_max of the element's numerical 24×24 / 18×18 stiffness
//! (central differences of [`Shell::forces`]) with the lumped masses and inertias, the ratio is
//! 0.982–0.987 (square, any t from L/100 to L), 0.955 (distorted quad), 0.987 (4:1 rectangle),
//! 0.985 (equilateral triangle, t ≤ L/10), 0.935 (triangle, t = L), 0.958 (distorted
//! triangle), viscous form 0.95–0.98; never above 1 (with the drilling penalty; without it
//! 0.9965 on the square). The membrane block governs the quads (Δt = 0.862·√A/c_p on the
//! square, 0.874 without the drilling penalty); the bending-block bound alone is
//! 0.70–1.0 of its exact value (loosest at t = L).

use super::{HourglassForm, Shell, ShellProps, ShellState, Work};
use crate::core::vec3::{cross, dot, norm2, scale, sub, V3};
use crate::laws::solid::{PointState, Prepared, Voigt};

/// Transverse shear factor κ.
const SHEAR_FACTOR: f64 = 5.0 / 6.0;

/// The Belytschko–Lin–Tsay 4-node shell.
pub struct Blt4;

/// The 3-node C0 triangle (Belytschko–Stolarski–Carpenter).
pub struct C0Tri;

/// The element's frame and one-point geometry in it (N = 3 or 4 nodes).
#[derive(Debug, Clone, Copy)]
struct Geo<const N: usize> {
    /// ê₁, ê₂, ê₃.
    e: [V3; 3],
    /// Projected local coordinates (x̂, ŷ) relative to the centre.
    xl: [[f64; 2]; N],
    /// B₁ = ∂N/∂x̂, B₂ = ∂N/∂ŷ at the centre.
    b: [[f64; N]; 2],
    /// Projected area [m²].
    area: f64,
}

fn normalized(a: V3) -> V3 {
    scale(a, 1.0 / norm2(a).sqrt())
}

/// Checks an element's shape: repeated nodes, zero area, a quad folded over a diagonal (or
/// re-entrant, its two triangles on a diagonal with opposite normals). Returns the area.
fn check<const N: usize>(x: &[V3]) -> Result<f64, &'static str> {
    let x = &x[..N];
    let mut l2max: f64 = 0.0;
    let mut l2min = f64::INFINITY;
    for i in 0..N {
        for j in i + 1..N {
            let l2 = norm2(sub(x[j], x[i]));
            l2max = l2max.max(l2);
            l2min = l2min.min(l2);
        }
    }
    if !(l2max.is_finite() && l2max > 0.0) {
        return Err("degenerate (zero area: its nodes coincide or are not finite)");
    }
    if l2min <= 1e-24 * l2max {
        return Err("degenerate (a repeated node)");
    }
    let area = if N == 4 {
        let n = cross(sub(x[2], x[0]), sub(x[3], x[1]));
        // the two triangles of each diagonal
        let (a, b) = (
            cross(sub(x[1], x[0]), sub(x[2], x[0])),
            cross(sub(x[2], x[0]), sub(x[3], x[0])),
        );
        let (c, d) = (
            cross(sub(x[2], x[1]), sub(x[3], x[1])),
            cross(sub(x[3], x[1]), sub(x[0], x[1])),
        );
        let area = 0.5 * norm2(n).sqrt();
        if area > 1e-12 * l2max && (dot(a, b) <= 0.0 || dot(c, d) <= 0.0) {
            return Err("folded (the two triangles on a diagonal have opposite normals)");
        }
        area
    } else {
        0.5 * norm2(cross(sub(x[1], x[0]), sub(x[2], x[0]))).sqrt()
    };
    if area.is_nan() || area <= 1e-12 * l2max {
        return Err("degenerate (zero area: its nodes lie on a line)");
    }
    Ok(area)
}

/// The frame and gradients of the element `x` (shape checked).
#[allow(clippy::needless_range_loop)]
fn geometry<const N: usize>(x: &[V3]) -> Result<Geo<N>, &'static str> {
    check::<N>(x)?;
    let n = if N == 4 {
        cross(sub(x[2], x[0]), sub(x[3], x[1]))
    } else {
        cross(sub(x[1], x[0]), sub(x[2], x[0]))
    };
    let e3 = normalized(n);
    let r21 = sub(x[1], x[0]);
    let e1 = normalized(sub(r21, scale(e3, dot(r21, e3))));
    let e2 = cross(e3, e1);
    let mut c = [0.0; 3];
    for p in &x[..N] {
        for k in 0..3 {
            c[k] += p[k] / N as f64;
        }
    }
    let xl: [[f64; 2]; N] = std::array::from_fn(|i| {
        let r = sub(x[i], c);
        [dot(r, e1), dot(r, e2)]
    });
    let mut b = [[0.0; N]; 2];
    let area;
    if N == 4 {
        let (x31, y31) = (xl[2][0] - xl[0][0], xl[2][1] - xl[0][1]);
        let (x42, y42) = (xl[3][0] - xl[1][0], xl[3][1] - xl[1][1]);
        area = 0.5 * (x31 * y42 - x42 * y31);
        let k = 0.5 / area;
        // B₁ = [y24, y31, y42, y13]/2A, B₂ = [x42, x13, x24, x31]/2A
        b[0][..4].copy_from_slice(&[-k * y42, k * y31, k * y42, -k * y31]);
        b[1][..4].copy_from_slice(&[k * x42, -k * x31, -k * x42, k * x31]);
    } else {
        let (x21, y21) = (xl[1][0] - xl[0][0], xl[1][1] - xl[0][1]);
        let (x31, y31) = (xl[2][0] - xl[0][0], xl[2][1] - xl[0][1]);
        area = 0.5 * (x21 * y31 - x31 * y21);
        let k = 0.5 / area;
        for i in 0..3 {
            let (j, l) = ((i + 1) % 3, (i + 2) % 3);
            b[0][i] = k * (xl[j][1] - xl[l][1]);
            b[1][i] = k * (xl[l][0] - xl[j][0]);
        }
    }
    Ok(Geo {
        e: [e1, e2, e3],
        xl,
        b,
        area,
    })
}

impl<const N: usize> Geo<N> {
    /// The Belytschko–Bindeman hourglass vector γ (quads; zero for triangles).
    fn gamma(&self) -> [f64; N] {
        let mut g = [0.0; N];
        if N == 4 {
            let h = [1.0, -1.0, 1.0, -1.0];
            let hx: f64 = (0..4).map(|i| h[i] * self.xl[i][0]).sum();
            let hy: f64 = (0..4).map(|i| h[i] * self.xl[i][1]).sum();
            for i in 0..4 {
                g[i] = h[i] - hx * self.b[0][i] - hy * self.b[1][i];
            }
        }
        g
    }

    fn local(&self, a: V3) -> V3 {
        [dot(a, self.e[0]), dot(a, self.e[1]), dot(a, self.e[2])]
    }

    fn global(&self, a: V3) -> V3 {
        std::array::from_fn(|k| a[0] * self.e[0][k] + a[1] * self.e[1][k] + a[2] * self.e[2][k])
    }

    /// Σ(B₁ᵢ² + B₂ᵢ²).
    fn bb(&self) -> f64 {
        (0..N)
            .map(|i| self.b[0][i].powi(2) + self.b[1][i].powi(2))
            .sum()
    }
}

/// The most integration points through the thickness [`thickness_rule`] provides.
pub const MAX_POINTS: usize = 16;

/// Through-thickness points ζ ∈ [−1, 1] and weights (summing to 2) for `n` points (1 to
/// [`MAX_POINTS`]; 0 is taken as 1): 1 the mid-surface, 2 Gauss, ≥ 3 Gauss–Lobatto. Computed
/// once, then served from a table.
pub fn thickness_rule(n: usize) -> (&'static [f64], &'static [f64]) {
    static RULES: std::sync::OnceLock<Vec<(Vec<f64>, Vec<f64>)>> = std::sync::OnceLock::new();
    assert!(
        n <= MAX_POINTS,
        "at most {MAX_POINTS} integration points through a shell's thickness, not {n}"
    );
    let r = &RULES.get_or_init(|| (0..=MAX_POINTS).map(compute_rule).collect())[n];
    (&r.0, &r.1)
}

fn compute_rule(n: usize) -> (Vec<f64>, Vec<f64>) {
    match n {
        0 | 1 => (vec![0.0], vec![2.0]),
        2 => {
            let a = 1.0 / 3f64.sqrt();
            (vec![-a, a], vec![1.0, 1.0])
        }
        3 => (vec![-1.0, 0.0, 1.0], vec![1.0 / 3.0, 4.0 / 3.0, 1.0 / 3.0]),
        _ => {
            // Lobatto: ±1 and the roots of P'_{n−1}, weights 2/(n(n−1)P_{n−1}²); Newton from the
            // Chebyshev–Gauss–Lobatto points (the iteration of von Winckel's lglnodes)
            let nn = n - 1;
            let mut z: Vec<f64> = (0..n)
                .map(|j| -(std::f64::consts::PI * j as f64 / nn as f64).cos())
                .collect();
            let legendre = |x: f64| -> (f64, f64) {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=nn {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                (p1, p0) // P_N, P_{N−1}
            };
            for zi in z.iter_mut().take(nn).skip(1) {
                for _ in 0..100 {
                    let (pn, pm) = legendre(*zi);
                    let dz = (*zi * pn - pm) / (n as f64 * pn);
                    *zi -= dz;
                    if dz.abs() < 1e-16 {
                        break;
                    }
                }
            }
            // the middle point of an odd rule exactly 0
            if n % 2 == 1 {
                z[n / 2] = 0.0;
            }
            let w = z
                .iter()
                .map(|&x| 2.0 / ((nn * n) as f64 * legendre(x).0.powi(2)))
                .collect();
            (z, w)
        }
    }
}

/// The plane-stress update of one through-thickness point (elastic or J2, [`Prepared`]).
#[inline(always)]
fn point_update(mat: &Prepared, s: &mut PointState, de: &Voigt, dt: f64) -> f64 {
    mat.update_plane_stress(s, de, dt)
}

/// Resultants per unit length of the points `pts` with thickness `t`: n (xx, yy, xy),
/// m (xx, yy, xy), q (xz, yz, with the shear factor).
fn resultants(pts: &[PointState], t: f64, n_points: usize) -> ([f64; 3], [f64; 3], [f64; 2]) {
    let (zeta, wt) = thickness_rule(n_points);
    let (mut n, mut m, mut q) = ([0.0; 3], [0.0; 3], [0.0; 2]);
    for ((p, z), w) in pts.iter().zip(zeta).zip(wt) {
        let s = &p.stress;
        let sv = [s[0], s[1], s[5]];
        for k in 0..3 {
            n[k] += 0.5 * t * w * sv[k];
            m[k] += 0.25 * t * t * w * z * sv[k];
        }
        q[0] += SHEAR_FACTOR * 0.5 * t * w * s[4];
        q[1] += SHEAR_FACTOR * 0.5 * t * w * s[3];
    }
    (n, m, q)
}

/// The hourglass coefficients of `props.hourglass`'s form (module doc): the stiffnesses
/// (K_m, K_w, K_θ) or the viscosities (C_m, C_w, C_θ).
fn hourglass_coefficients<const N: usize>(
    g: &Geo<N>,
    mat: &Prepared,
    props: &ShellProps,
) -> [f64; 3] {
    let (h, t, a) = (props.hourglass_coefficient, props.thickness, g.area);
    match props.hourglass {
        HourglassForm::Stiffness => {
            let bb = g.bb();
            [
                0.25 * h * mat.young * t,
                h * SHEAR_FACTOR * mat.mu * t.powi(3) / (6.0 * a * a * bb),
                h * mat.young * t.powi(3) * a * bb / 192.0,
            ]
        }
        HourglassForm::Viscous => {
            let rc = 0.25 * mat.density * plate_speed(mat);
            [h * rc * t * a.sqrt(), h * rc * t * t, h * rc * t * t * a]
        }
    }
}

/// α of the drilling stiffness (module doc).
const DRILL_RATIO: f64 = 0.01;

/// The drilling stiffness k_d = α·G·t·A of each node [N·m/rad] (module doc).
fn drill_stiffness(mat: &Prepared, props: &ShellProps, area: f64) -> f64 {
    DRILL_RATIO * mat.mu * props.thickness * area
}

fn plate_speed(mat: &Prepared) -> f64 {
    (mat.young / (mat.density * (1.0 - mat.poisson * mat.poisson))).sqrt()
}

/// (cos θ, sin θ) of the rotation whose Cayley parameter is `w` (as [`super::rotate_stress`]
/// about one axis): cos θ = (1 − w²/4)/(1 + w²/4), sin θ = w/(1 + w²/4).
fn cayley(w: f64) -> (f64, f64) {
    let k = 1.0 / (1.0 + 0.25 * w * w);
    ((1.0 - 0.25 * w * w) * k, w * k)
}

/// Turns the 2-vector (h[i], h[j]) by the rotation (c, s) = (cos θ, sin θ).
fn turn(h: &mut [f64], i: usize, j: usize, (c, s): (f64, f64)) {
    let (x, y) = (h[i], h[j]);
    h[i] = c * x - s * y;
    h[j] = s * x + c * y;
}

/// [`super::rotate_stress`] about ê₃ alone, σ ← Q·σ·Qᵀ with Q the in-plane rotation (c, s): the
/// in-plane components σ'ₓₓ = c²σₓₓ − 2csσₓᵧ + s²σᵧᵧ, σ'ᵧᵧ = s²σₓₓ + 2csσₓᵧ + c²σᵧᵧ,
/// σ'ₓᵧ = cs(σₓₓ − σᵧᵧ) + (c² − s²)σₓᵧ; the transverse shears turn as the vector (σₓ𝓏, σᵧ𝓏);
/// σ𝓏𝓏 unchanged.
fn rotate_stress_in_plane(st: &mut Voigt, (c, s): (f64, f64)) {
    let (xx, yy, xy) = (st[0], st[1], st[5]);
    let (cc, ss, cs) = (c * c, s * s, c * s);
    st[0] = cc * xx - 2.0 * cs * xy + ss * yy;
    st[1] = ss * xx + 2.0 * cs * xy + cc * yy;
    st[5] = cs * (xx - yy) + (cc - ss) * xy;
    turn(st, 4, 3, (c, s));
}

/// tan(φ/2)/(φ/2) of φ² = (|ω|dt)², the scaling of ω to the Cayley generator (module doc):
/// for φ < 0.1 its Taylor series in φ², 1 + φ²/12 + φ⁴/120 + 17φ⁶/20160 + 31φ⁸/362880 +
/// 691φ¹⁰/79833600 (the next term, 5461φ¹²/6227020800, is below 1e-18), no tan or square
/// root.
#[inline(always)]
fn cayley_scale(phi2: f64) -> f64 {
    if phi2 < 1e-2 {
        let c = [
            1.0 / 12.0,
            1.0 / 120.0,
            17.0 / 20160.0,
            31.0 / 362880.0,
            691.0 / 79833600.0,
        ];
        1.0 + phi2 * (c[0] + phi2 * (c[1] + phi2 * (c[2] + phi2 * (c[3] + phi2 * c[4]))))
    } else {
        let h = 0.5 * phi2.sqrt();
        h.tan() / h
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shell_forces<const N: usize>(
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
) -> Result<Work, &'static str> {
    let t = props.thickness;
    let nbar = 1.0 / N as f64;
    let xm: [V3; N] = std::array::from_fn(|i| sub(x[i], scale(v[i], 0.5 * dt)));
    let gm = geometry::<N>(&xm).map_err(|_| "folded or degenerate during the run (mid-step)")?;
    let g = geometry::<N>(x).map_err(|_| "folded or degenerate during the run")?;
    // local velocities and Cayley-scaled angular velocities in the mid-step frame
    let vl: [V3; N] = std::array::from_fn(|i| gm.local(v[i]));
    let wl: [V3; N] =
        std::array::from_fn(|i| gm.local(scale(w[i], cayley_scale(norm2(w[i]) * dt * dt))));
    let (b1, b2) = (&gm.b[0], &gm.b[1]);
    let s = |b: &[f64; N], c: &[V3; N], k: usize| -> f64 { (0..N).map(|i| b[i] * c[i][k]).sum() };
    let sum = |c: &[V3; N], k: usize| -> f64 { (0..N).map(|i| c[i][k]).sum() };
    let d = [s(b1, &vl, 0), s(b2, &vl, 1), s(b2, &vl, 0) + s(b1, &vl, 1)];
    let kap = [s(b1, &wl, 1), -s(b2, &wl, 0), s(b2, &wl, 1) - s(b1, &wl, 0)];
    let gxz = s(b1, &vl, 2) + nbar * sum(&wl, 1);
    let gyz = s(b2, &vl, 2) - nbar * sum(&wl, 0);
    // the material's in-plane spin relative to the frame's drill (ê₁ along the side 1–2)
    let spin = 0.5 * (s(b1, &vl, 1) - s(b2, &vl, 0));
    let drill = (vl[1][1] - vl[0][1]) / (gm.xl[1][0] - gm.xl[0][0]);
    let rot = (spin - drill) * dt;
    let turn_by = cayley(rot);
    // drilling penalty: θᵢ += (ω̂𝓏ᵢ − Ω̂)·dt, m̂𝓏ᵢ = −k_d·θᵢ, in-plane conjugates of −Ω̂
    let kd = drill_stiffness(mat, props, g.area);
    for i in 0..N {
        state.drill[i] += (wl[i][2] - spin) * dt;
    }
    let drill_sum: f64 = kd * state.drill[..N].iter().sum::<f64>();
    let (zeta, wt) = thickness_rule(props.points);
    let (mut plastic, mut elastic) = (0.0, 0.0);
    let area = g.area;
    for ((p, z), wk) in pts.iter_mut().zip(zeta).zip(wt) {
        let zz = 0.5 * t * z;
        rotate_stress_in_plane(&mut p.stress, turn_by);
        let de = [
            (d[0] + zz * kap[0]) * dt,
            (d[1] + zz * kap[1]) * dt,
            0.0,
            gyz * dt,
            gxz * dt,
            (d[2] + zz * kap[2]) * dt,
        ];
        let vol = area * 0.5 * t * wk;
        plastic += vol * point_update(mat, p, &de, dt);
        if energy {
            let st = &p.stress;
            let inplane = mat.elastic_energy(&[st[0], st[1], 0.0, 0.0, 0.0, st[5]]);
            let shear = SHEAR_FACTOR * (st[3] * st[3] + st[4] * st[4]) / (2.0 * mat.mu);
            elastic += vol * (inplane + shear);
        }
    }
    let (n, mr, q) = resultants(pts, t, props.points);
    let (b1, b2) = (&g.b[0], &g.b[1]);
    let mut fl: [V3; N] = std::array::from_fn(|i| {
        [
            -area * (b1[i] * n[0] + b2[i] * n[2]),
            -area * (b2[i] * n[1] + b1[i] * n[2]),
            -area * (b1[i] * q[0] + b2[i] * q[1]),
        ]
    });
    let mut ml: [V3; N] = std::array::from_fn(|i| {
        [
            area * (b2[i] * mr[1] + b1[i] * mr[2] + nbar * q[1]),
            -area * (b1[i] * mr[0] + b2[i] * mr[2] + nbar * q[0]),
            -kd * state.drill[i],
        ]
    });
    for i in 0..N {
        fl[i][0] -= 0.5 * drill_sum * b2[i];
        fl[i][1] += 0.5 * drill_sum * b1[i];
    }
    if energy {
        elastic += 0.5 * kd * state.drill[..N].iter().map(|a| a * a).sum::<f64>();
    }
    let mut hourglass = 0.0;
    if N == 4 {
        let gam_m = gm.gamma();
        let qd = [
            s(&gam_m, &vl, 0),
            s(&gam_m, &vl, 1),
            s(&gam_m, &vl, 2),
            s(&gam_m, &wl, 0),
            s(&gam_m, &wl, 1),
        ];
        let kc = hourglass_coefficients(&g, mat, props);
        // K (stiffness form) or C (viscous) of the five modes
        let kj = [kc[0], kc[0], kc[1], kc[2], kc[2]];
        let qg = match props.hourglass {
            HourglassForm::Stiffness => {
                let h = &mut state.hourglass;
                turn(h, 0, 1, turn_by);
                turn(h, 3, 4, turn_by);
                for j in 0..5 {
                    h[j] += kj[j] * qd[j] * dt;
                    if kj[j] > 0.0 {
                        hourglass += 0.5 * h[j] * h[j] / kj[j];
                    }
                }
                *h
            }
            HourglassForm::Viscous => {
                // the trapezoidal work ½(Q_{n−1} + Q_n)·q̇·dt over the step (what the central
                // difference's energy balance removes); Q_{n−1} kept in the state
                let h = &mut state.hourglass;
                turn(h, 0, 1, turn_by);
                turn(h, 3, 4, turn_by);
                let qv: [f64; 5] = std::array::from_fn(|j| kj[j] * qd[j]);
                hourglass = (0..5).map(|j| 0.5 * (h[j] + qv[j]) * qd[j] * dt).sum();
                *h = qv;
                qv
            }
        };
        let gam = g.gamma();
        for i in 0..N {
            fl[i][0] -= gam[i] * qg[0];
            fl[i][1] -= gam[i] * qg[1];
            fl[i][2] -= gam[i] * qg[2];
            ml[i][0] -= gam[i] * qg[3];
            ml[i][1] -= gam[i] * qg[4];
        }
    }
    for i in 0..N {
        f[i] = g.global(fl[i]);
        m[i] = g.global(ml[i]);
    }
    Ok(Work {
        elastic,
        plastic,
        hourglass,
    })
}

fn masses<const N: usize>(x: &[V3], rho: f64, props: &ShellProps, m: &mut [f64], ine: &mut [f64]) {
    let a = check::<N>(x).unwrap_or(0.0);
    let t = props.thickness;
    let mi = rho * t * a / N as f64;
    m[..N].fill(mi);
    ine[..N].fill(mi * (t * t / 12.0 + a / 9.0));
}

/// 2/ω_bound (module doc) [s].
fn critical<const N: usize>(x: &[V3], mat: &Prepared, props: &ShellProps) -> f64 {
    let (membrane, bending) = block_dts::<N>(x, mat, props);
    membrane.min(bending)
}

/// The bounds of the membrane and the bending blocks (module doc) [s].
fn block_dts<const N: usize>(x: &[V3], mat: &Prepared, props: &ShellProps) -> (f64, f64) {
    let Ok(g) = geometry::<N>(x) else {
        return (0.0, 0.0);
    };
    let (t, a) = (props.thickness, g.area);
    let mi = mat.density * t * a / N as f64;
    let ii = mi * (t * t / 12.0 + a / 9.0);
    let (b1, b2) = (&g.b[0], &g.b[1]);
    let s11: f64 = b1.iter().map(|b| b * b).sum();
    let s22: f64 = b2.iter().map(|b| b * b).sum();
    let s12: f64 = (0..N).map(|i| b1[i] * b2[i]).sum();
    let lmax2 = |p: f64, q: f64, r: f64| 0.5 * (p + r) + (0.25 * (p - r).powi(2) + q * q).sqrt();
    let (nu, mu) = (mat.poisson, mat.mu);
    let lam = mat.young * nu / (1.0 - nu * nu);
    let c = lam * (s11 + s22) + 2.0 * mu * lmax2(s11, s12, s22);
    // the drilling penalty ½k_dΣ(ω̂𝓏ᵢ − Ω̂)²: k_d·λ_max of the Gram matrix of its N rows in
    // mass-scaled coordinates, k_d(1/I + N·F/(4m))
    let kd = drill_stiffness(mat, props, a);
    let mut membrane = a * t * c / mi + kd * (1.0 / ii + N as f64 * (s11 + s22) / (4.0 * mi));
    let mut bending = a * t.powi(3) / 12.0 * c / ii;
    let nb = 1.0 / N as f64;
    let (p, r) = (
        s11 / mi + N as f64 * nb * nb / ii,
        s22 / mi + N as f64 * nb * nb / ii,
    );
    bending += a * SHEAR_FACTOR * mu * t * lmax2(p, s12 / mi, r);
    let (mut damp_m, mut damp_b) = (0.0, 0.0);
    if N == 4 {
        let gam = g.gamma();
        let g2: f64 = gam.iter().map(|x| x * x).sum();
        let kc = hourglass_coefficients(&g, mat, props);
        let (membrane_hg, bending_hg) = (kc[0] * g2 / mi, kc[1] * g2 / mi + kc[2] * g2 / ii);
        match props.hourglass {
            HourglassForm::Stiffness => {
                membrane += membrane_hg;
                bending += bending_hg;
            }
            HourglassForm::Viscous => (damp_m, damp_b) = (membrane_hg, bending_hg),
        }
    }
    // with damping (the viscous hourglass), the central-difference limit
    // (2/ω)(√(1 + ξ²) − ξ), ξ = c/(2ω) with c the largest damping rate of M⁻¹C
    let limit = |w2: f64, c: f64| {
        let w = w2.sqrt();
        let xi = 0.5 * c / w;
        2.0 / w * ((1.0 + xi * xi).sqrt() - xi)
    };
    (limit(membrane, damp_m), limit(bending, damp_b))
}

impl Shell for Blt4 {
    const NAME: &'static str = "shell4";
    const NODES: usize = 4;
    const VTK_CELL: u8 = 9;

    fn area(x: &[V3]) -> Result<f64, &'static str> {
        check::<4>(x)
    }

    fn lumped_masses(x: &[V3], rho: f64, props: &ShellProps, m: &mut [f64], inertia: &mut [f64]) {
        masses::<4>(x, rho, props, m, inertia)
    }

    fn critical_dt(x: &[V3], mat: &Prepared, props: &ShellProps) -> f64 {
        critical::<4>(x, mat, props)
    }

    #[inline(always)]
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
    ) -> Result<Work, &'static str> {
        shell_forces::<4>(x, v, w, dt, mat, props, pts, state, energy, f, m)
    }
}

impl Shell for C0Tri {
    const NAME: &'static str = "shell3";
    const NODES: usize = 3;
    const VTK_CELL: u8 = 5;

    fn area(x: &[V3]) -> Result<f64, &'static str> {
        check::<3>(x)
    }

    fn lumped_masses(x: &[V3], rho: f64, props: &ShellProps, m: &mut [f64], inertia: &mut [f64]) {
        masses::<3>(x, rho, props, m, inertia)
    }

    fn critical_dt(x: &[V3], mat: &Prepared, props: &ShellProps) -> f64 {
        critical::<3>(x, mat, props)
    }

    #[inline(always)]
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
    ) -> Result<Work, &'static str> {
        shell_forces::<3>(x, v, w, dt, mat, props, pts, state, energy, f, m)
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop, clippy::type_complexity)]
mod tests {
    use super::*;
    use crate::core::vec3::add;
    use crate::laws::solid::SolidMat;

    const E: f64 = 210e9;

    fn steel() -> Prepared {
        SolidMat::elastic(7850.0, E, 0.3).prepare()
    }

    fn props(t: f64, points: usize) -> ShellProps {
        ShellProps {
            thickness: t,
            points,
            ..Default::default()
        }
    }

    /// A tilted plane: origin and an orthonormal pair (a, b).
    fn plane() -> (V3, V3, V3) {
        let a = normalized([0.8, 0.3, -0.2]);
        let b0 = [0.1, 0.7, 0.5];
        let b = normalized(sub(b0, scale(a, dot(a, b0))));
        ([0.3, -0.2, 1.1], a, b)
    }

    fn embed(p: [f64; 2]) -> V3 {
        let (o, a, b) = plane();
        add(o, add(scale(a, p[0]), scale(b, p[1])))
    }

    fn distorted_quad() -> Vec<V3> {
        [[0.0, 0.0], [1.2, -0.1], [1.0, 0.9], [-0.2, 0.7]]
            .into_iter()
            .map(embed)
            .collect()
    }

    fn distorted_tri() -> Vec<V3> {
        [[0.0, 0.0], [1.1, 0.2], [0.3, 0.9]]
            .into_iter()
            .map(embed)
            .collect()
    }

    struct Out {
        f: Vec<V3>,
        m: Vec<V3>,
        work: Work,
    }

    #[allow(clippy::too_many_arguments)]
    fn step<S: Shell>(
        x: &[V3],
        v: &[V3],
        w: &[V3],
        dt: f64,
        props: &ShellProps,
        pts: &mut [PointState],
        state: &mut ShellState,
    ) -> Out {
        let n = S::NODES;
        let (mut f, mut m) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
        let work = S::forces(
            x,
            v,
            w,
            dt,
            &steel(),
            props,
            pts,
            state,
            true,
            &mut f,
            &mut m,
        )
        .unwrap();
        Out { f, m, work }
    }

    /// Net force and net moment about the origin, relative to `scale_f`·(1 + size).
    fn balance(x: &[V3], o: &Out) -> (f64, f64) {
        let (mut fs, mut ms) = ([0.0; 3], [0.0; 3]);
        for i in 0..x.len() {
            fs = add(fs, o.f[i]);
            ms = add(ms, add(cross(x[i], o.f[i]), o.m[i]));
        }
        (norm2(fs).sqrt(), norm2(ms).sqrt())
    }

    fn membrane_patch<S: Shell>(x0: Vec<V3>) {
        let (_, a, b) = plane();
        let n = S::NODES;
        // a uniform velocity gradient L (in the (a, b) basis) about the mid-step configuration x0
        let l = [[2e2, 7e1], [-3e1, -1e2]];
        let dt = 1e-7;
        let vel = |p: V3| -> V3 {
            let (pa, pb) = (dot(p, a), dot(p, b));
            add(
                scale(a, l[0][0] * pa + l[0][1] * pb),
                scale(b, l[1][0] * pa + l[1][1] * pb),
            )
        };
        let v: Vec<V3> = x0.iter().map(|&p| vel(p)).collect();
        let x: Vec<V3> = (0..n).map(|i| add(x0[i], scale(v[i], 0.5 * dt))).collect();
        let w = vec![[0.0; 3]; n];
        let pr = props(0.01, 5);
        let mut pts = vec![PointState::default(); 5];
        let mut st = ShellState::default();
        let o = step::<S>(&x, &v, &w, dt, &pr, &mut pts, &mut st);
        // expected: plane-stress Hooke on sym(L) in the element frame
        let g = geometry::<4>(&[x0[0], x0[1], x0[2], x0[(n - 1).min(3)]]).ok();
        let g3 = geometry::<3>(&x0[..3]).unwrap();
        let e = g.map(|g| g.e).unwrap_or(g3.e);
        let gl = |p: V3, q: V3| -> f64 {
            // pᵀ·L·q with p, q global directions in the plane
            let (pa, pb, qa, qb) = (dot(p, a), dot(p, b), dot(q, a), dot(q, b));
            pa * (l[0][0] * qa + l[0][1] * qb) + pb * (l[1][0] * qa + l[1][1] * qb)
        };
        let (exx, eyy, gxy) = (
            gl(e[0], e[0]) * dt,
            gl(e[1], e[1]) * dt,
            (gl(e[0], e[1]) + gl(e[1], e[0])) * dt,
        );
        let c = E / (1.0 - 0.09);
        let want = [
            c * (exx + 0.3 * eyy),
            c * (eyy + 0.3 * exx),
            0.0,
            0.0,
            0.0,
            E / 2.6 * gxy,
        ];
        let smax = want.iter().fold(0.0f64, |m, s| m.max(s.abs()));
        let mut worst: f64 = 0.0;
        for p in &pts {
            for k in 0..6 {
                worst = worst.max((p.stress[k] - want[k]).abs() / smax);
            }
        }
        let fmax = o.f.iter().fold(0.0f64, |m, f| m.max(norm2(*f).sqrt()));
        let (fs, ms) = balance(&x, &o);
        let hg = st.hourglass.iter().fold(0.0f64, |m, q| m.max(q.abs()));
        // the hourglass force scale of a mode of the same amplitude: K_m·|L|·dt·size
        let hg_scale = 0.25 * 0.01 * E * 0.01 * 2e2 * dt;
        println!(
            "{} membrane patch: stress {:.3e} rel, Σf {:.2e}, Σm {:.2e} (|f| {fmax:.3e}), Q {:.2e} rel",
            S::NAME,
            worst,
            fs / fmax,
            ms / fmax,
            hg / hg_scale
        );
        assert!(smax > 1e5 && worst < 1e-12, "stress off by {worst}");
        assert!(fs < 1e-12 * fmax && ms < 1e-12 * fmax);
        assert!(hg < 1e-12 * hg_scale, "hourglass {hg}");
        assert!(o.work.hourglass < 1e-12 * o.work.elastic && o.work.elastic > 0.0);
    }

    #[test]
    fn a_uniform_membrane_strain_gives_plane_stress_hooke_and_balanced_forces() {
        membrane_patch::<Blt4>(distorted_quad());
        membrane_patch::<C0Tri>(distorted_tri());
    }

    fn bending_patch<S: Shell>(x: Vec<V3>, points: usize) {
        let n = S::NODES;
        let g = if n == 4 {
            let g = geometry::<4>(&x).unwrap();
            (g.e, g.xl.to_vec())
        } else {
            let g = geometry::<3>(&x).unwrap();
            (g.e, g.xl.to_vec())
        };
        let (e, xl) = g;
        let dt = 1e-6;
        // curvature increments κxx, κyy, 2κxy [1/m]
        let kk = [1.0e-6, -0.4e-6, 0.7e-6];
        let w: Vec<V3> = (0..n)
            .map(|i| {
                let (px, py) = (xl[i][0], xl[i][1]);
                let wy = kk[0] * px + 0.5 * kk[2] * py;
                let wx = -kk[1] * py - 0.5 * kk[2] * px;
                let wl = [wx / dt, wy / dt, 0.0];
                std::array::from_fn(|k| wl[0] * e[0][k] + wl[1] * e[1][k])
            })
            .collect();
        let v = vec![[0.0; 3]; n];
        let t = 0.02;
        let pr = props(t, points);
        let mut pts = vec![PointState::default(); points];
        let mut st = ShellState::default();
        let o = step::<S>(&x, &v, &w, dt, &pr, &mut pts, &mut st);
        let (nr, mr, q) = resultants(&pts, t, points);
        let d = E * t.powi(3) / (12.0 * 0.91);
        let want = [
            d * (kk[0] + 0.3 * kk[1]),
            d * (kk[1] + 0.3 * kk[0]),
            d * 0.35 * kk[2],
        ];
        let mmax = want.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let err = (0..3).fold(0.0f64, |a, k| a.max((mr[k] - want[k]).abs() / mmax));
        let nerr = nr.iter().chain(&q).fold(0.0f64, |a, b| a.max(b.abs())) * t / mmax;
        let (fs, ms) = balance(&x, &o);
        let mnode = o.m.iter().fold(0.0f64, |a, m| a.max(norm2(*m).sqrt()));
        println!(
            "{} bending patch, {points} points: m {err:.3e} rel, n·t, q·t {nerr:.2e} rel, Σf {fs:.2e} Σm {:.2e} rel, Q {:?}",
            S::NAME,
            ms / mnode,
            st.hourglass
        );
        assert!(err < 1e-12, "m off by {err}");
        assert!(nerr < 1e-12 && fs < 1e-12 * mnode && ms < 1e-12 * mnode);
        let hg = st.hourglass.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(hg < 1e-12 * mnode, "hourglass {hg}");
    }

    #[test]
    fn a_uniform_curvature_gives_m_equal_d_kappa() {
        for points in [2, 3, 5] {
            bending_patch::<Blt4>(distorted_quad(), points);
            bending_patch::<C0Tri>(distorted_tri(), points);
        }
    }

    fn rotate(axis: V3, th: f64, p: V3) -> V3 {
        // Rodrigues
        let (c, s) = (th.cos(), th.sin());
        let kxp = cross(axis, p);
        let kdp = dot(axis, p);
        std::array::from_fn(|k| p[k] * c + kxp[k] * s + axis[k] * kdp * (1.0 - c))
    }

    fn rigid_rotation<S: Shell>(x0: Vec<V3>, axis: V3) -> f64 {
        let n = S::NODES;
        let axis = normalized(axis);
        let pivot = [0.2, 0.4, -0.3];
        let steps = 400;
        let dt = 1e-5;
        let dth = std::f64::consts::FRAC_PI_2 / steps as f64;
        let pr = props(0.01, 5);
        let mut pts = vec![PointState::default(); 5];
        let mut st = ShellState::default();
        let mut x = x0.clone();
        let mut worst: f64 = 0.0;
        for k in 1..=steps {
            let th = dth * k as f64;
            let xn: Vec<V3> = x0
                .iter()
                .map(|&p| add(pivot, rotate(axis, th, sub(p, pivot))))
                .collect();
            let v: Vec<V3> = (0..n).map(|i| scale(sub(xn[i], x[i]), 1.0 / dt)).collect();
            let w = vec![scale(axis, dth / dt); n];
            let o = step::<S>(&xn, &v, &w, dt, &pr, &mut pts, &mut st);
            worst =
                o.f.iter()
                    .chain(&o.m)
                    .fold(worst, |a, f| a.max(norm2(*f).sqrt()));
            x = xn;
        }
        let s = pts
            .iter()
            .flat_map(|p| p.stress)
            .chain(st.hourglass)
            .fold(0.0f64, |a, s| a.max(s.abs()));
        println!(
            "{}: rigid 90° about {axis:?}: stress {s:.3e} Pa, |f|,|m| ≤ {worst:.3e}",
            S::NAME
        );
        s
    }

    #[test]
    fn a_rigid_rotation_of_ninety_degrees_leaves_no_stress() {
        let (_, a, b) = plane();
        let normal = cross(a, b);
        for axis in [a, add(a, scale(b, 0.5)), normal] {
            assert!(rigid_rotation::<Blt4>(distorted_quad(), axis) < 1e-9 * E * 1e-6);
            assert!(rigid_rotation::<C0Tri>(distorted_tri(), axis) < 1e-9 * E * 1e-6);
        }
    }

    /// A membrane-stressed element turned rigidly by 90° (400 increments) keeps its stress in
    /// its own frame, and its nodal forces turn with it.
    fn stressed_rotation<S: Shell>(x0: Vec<V3>, axis: V3) -> (f64, f64) {
        let n = S::NODES;
        let axis = normalized(axis);
        let pr = props(0.01, 3);
        let mut pts = vec![PointState::default(); 3];
        let mut st = ShellState::default();
        // pre-stress: a one-step in-plane stretch about x0 (the mid-step configuration)
        let dt = 1e-7;
        let v: Vec<V3> = x0
            .iter()
            .map(|p| [1e4 * p[0], -3e3 * p[1] + 2e3 * p[0], 0.0])
            .collect();
        let v: Vec<V3> = {
            let (_, a, b) = plane();
            v.iter()
                .map(|u| add(scale(a, u[0]), scale(b, u[1])))
                .collect()
        };
        let x1: Vec<V3> = (0..n).map(|i| add(x0[i], scale(v[i], 0.5 * dt))).collect();
        let o1 = step::<S>(&x1, &v, &vec![[0.0; 3]; n], dt, &pr, &mut pts, &mut st);
        let s1 = pts.clone();
        let steps = 400;
        let dth = std::f64::consts::FRAC_PI_2 / steps as f64;
        let mut x = x1.clone();
        let mut last = None;
        for k in 1..=steps {
            let xn: Vec<V3> = x1
                .iter()
                .map(|&p| rotate(axis, dth * k as f64, p))
                .collect();
            let v: Vec<V3> = (0..n).map(|i| scale(sub(xn[i], x[i]), 1.0 / dt)).collect();
            let w = vec![scale(axis, dth / dt); n];
            last = Some(step::<S>(&xn, &v, &w, dt, &pr, &mut pts, &mut st));
            x = xn;
        }
        let smax = s1
            .iter()
            .flat_map(|p| p.stress)
            .fold(0.0f64, |a, s| a.max(s.abs()));
        let ds = pts
            .iter()
            .zip(&s1)
            .flat_map(|(p, q)| (0..6).map(move |k| (p.stress[k] - q.stress[k]).abs()))
            .fold(0.0f64, f64::max);
        let o = last.unwrap();
        let fmax = o1.f.iter().fold(0.0f64, |a, f| a.max(norm2(*f).sqrt()));
        let df = (0..n)
            .map(|i| {
                norm2(sub(
                    o.f[i],
                    rotate(axis, std::f64::consts::FRAC_PI_2, o1.f[i]),
                ))
                .sqrt()
            })
            .fold(0.0f64, f64::max);
        // both as stresses [Pa]: the change of the stored stress, the force error scaled
        (ds, df / fmax * smax)
    }

    #[test]
    fn a_stressed_element_keeps_its_stress_through_a_rigid_rotation() {
        let (_, a, b) = plane();
        for axis in [a, add(a, scale(b, 0.5)), cross(a, b)] {
            let (ds, df) = stressed_rotation::<Blt4>(distorted_quad(), axis);
            let (ds3, df3) = stressed_rotation::<C0Tri>(distorted_tri(), axis);
            println!(
                "stressed rotation (σ ≈ 2e8 Pa): shell4 Δσ {ds:.2e} Pa, Δf {df:.2e} Pa; shell3 Δσ {ds3:.2e} Pa, Δf {df3:.2e} Pa"
            );
            // the same round-off floor as the unstressed rotation
            let tol = 1e-9 * E * 1e-6;
            assert!(ds < tol && df < tol && ds3 < tol && df3 < tol);
        }
    }

    #[test]
    fn hourglass_modes_are_resisted_and_linear_fields_are_not() {
        let x = distorted_quad();
        let g = geometry::<4>(&x).unwrap();
        let gam = g.gamma();
        let dt = 1e-7;
        for form in [HourglassForm::Stiffness, HourglassForm::Viscous] {
            let pr = ShellProps {
                hourglass: form,
                ..props(0.01, 3)
            };
            for mode in 0..5 {
                // the mode's velocity (or angular velocity) along ê₁, ê₂ or ê₃
                let dir = g.e[[0, 1, 2, 0, 1][mode]];
                let mut v = vec![[0.0; 3]; 4];
                let mut w = vec![[0.0; 3]; 4];
                for i in 0..4 {
                    let u = scale(dir, gam[i]);
                    if mode < 3 {
                        v[i] = u;
                    } else {
                        w[i] = u;
                    }
                }
                let xn: Vec<V3> = (0..4).map(|i| add(x[i], scale(v[i], 0.5 * dt))).collect();
                let mut pts = vec![PointState::default(); 3];
                let mut st = ShellState::default();
                let o = step::<Blt4>(&xn, &v, &w, dt, &pr, &mut pts, &mut st);
                let power: f64 = (0..4).map(|i| dot(o.f[i], v[i]) + dot(o.m[i], w[i])).sum();
                println!(
                    "{form:?} mode {mode}: Work.hourglass {:.3e} J, power {power:.3e} W, Q {:?}",
                    o.work.hourglass, st.hourglass
                );
                assert!(o.work.hourglass > 0.0 && power < 0.0);
            }
        }
        // rigid and linear fields: translation, rotation, membrane strain, curvature
        let pr = props(0.01, 3);
        let fields: [(fn(V3) -> V3, fn(V3) -> V3); 4] = [
            (|_| [1.0, -2.0, 0.5], |_| [0.0; 3]),
            (|p| cross([0.3, -0.5, 0.8], p), |_| [0.3, -0.5, 0.8]),
            (
                |p| [2.0 * p[0] - p[1], 0.5 * p[2], p[0] + p[1]],
                |_| [0.0; 3],
            ),
            (
                |_| [0.0; 3],
                |p| [p[0] - 0.5 * p[1], 0.3 * p[2], 2.0 * p[1]],
            ),
        ];
        for (k, (fv, fw)) in fields.iter().enumerate() {
            let v: Vec<V3> = x.iter().map(|&p| fv(p)).collect();
            let w: Vec<V3> = x.iter().map(|&p| fw(p)).collect();
            let xn: Vec<V3> = (0..4).map(|i| add(x[i], scale(v[i], 0.5 * dt))).collect();
            let mut pts = vec![PointState::default(); 3];
            let mut st = ShellState::default();
            let o = step::<Blt4>(&xn, &v, &w, dt, &pr, &mut pts, &mut st);
            let hg = st.hourglass.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            // the scale of a mode of unit amplitude: K_m·dt
            let scale_q = 0.25 * 0.01 * E * 0.01 * dt;
            println!("linear field {k}: Q {:.2e} of a unit mode's", hg / scale_q);
            assert!(hg < 1e-10 * scale_q && o.work.hourglass < 1e-20 * (1.0 + o.work.elastic));
        }
    }

    fn masses_sum<S: Shell>(x: &[V3]) {
        let (n, rho, t) = (S::NODES, 7850.0, 0.013);
        let (mut m, mut ine) = (vec![0.0; n], vec![0.0; n]);
        S::lumped_masses(x, rho, &props(t, 5), &mut m, &mut ine);
        let a = S::area(x).unwrap();
        let total: f64 = m.iter().sum();
        assert!((total - rho * t * a).abs() < 1e-14 * total, "{total}");
        assert!(ine.iter().all(|&i| i > 0.0) && m.iter().all(|&m| m > 0.0));
    }

    #[test]
    fn masses_sum_to_rho_t_a_and_inertias_are_positive() {
        masses_sum::<Blt4>(&distorted_quad());
        masses_sum::<C0Tri>(&distorted_tri());
        let a = Blt4::area(&distorted_quad()).unwrap();
        // projected area of the 2D polygon (shoelace)
        let p = [[0.0, 0.0], [1.2, -0.1], [1.0, 0.9], [-0.2, 0.7]];
        let shoe: f64 = (0..4)
            .map(|i| p[i][0] * p[(i + 1) % 4][1] - p[(i + 1) % 4][0] * p[i][1])
            .sum();
        assert!((a - 0.5 * shoe).abs() < 1e-14);
    }

    /// The element's stiffness (6 dofs a node: translations, rotations; global axes) about the
    /// unstressed configuration `x`, by central differences of `forces` (dt = 1e-8 s, unit rates).
    fn numeric_stiffness<S: Shell>(x: &[V3], pr: &ShellProps) -> nalgebra::DMatrix<f64> {
        let n = S::NODES;
        let dof = 6 * n;
        let mat = steel();
        let mut k = nalgebra::DMatrix::<f64>::zeros(dof, dof);
        let dt = 1e-8;
        for j in 0..dof {
            let (mut v, mut w) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
            if j % 6 < 3 {
                v[j / 6][j % 6] = 1.0;
            } else {
                w[j / 6][j % 6 - 3] = 1.0;
            }
            // central differences: ±v over dt from the configuration x (second-order accurate)
            for sign in [1.0, -1.0] {
                let vs: Vec<V3> = v.iter().map(|a| scale(*a, sign)).collect();
                let ws: Vec<V3> = w.iter().map(|a| scale(*a, sign)).collect();
                let xn: Vec<V3> = (0..n).map(|i| add(x[i], scale(vs[i], dt))).collect();
                let mut pts = vec![PointState::default(); pr.points];
                let mut st = ShellState::default();
                let (mut f, mut m) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
                S::forces(
                    &xn, &vs, &ws, dt, &mat, pr, &mut pts, &mut st, false, &mut f, &mut m,
                )
                .unwrap();
                for i in 0..n {
                    for c in 0..3 {
                        k[(6 * i + c, j)] -= 0.5 * sign * f[i][c] / dt;
                        k[(6 * i + 3 + c, j)] -= 0.5 * sign * m[i][c] / dt;
                    }
                }
            }
        }
        k
    }

    /// 2/ω_max of the element's numerical stiffness (from `forces`, linear regime) with the
    /// lumped masses and inertias.
    fn exact_dt<S: Shell>(x: &[V3], pr: &ShellProps) -> (f64, f64, f64) {
        let n = S::NODES;
        let dof = 6 * n;
        let mat = steel();
        let (mut mm, mut ine) = (vec![0.0; n], vec![0.0; n]);
        S::lumped_masses(x, mat.density, pr, &mut mm, &mut ine);
        let k = numeric_stiffness::<S>(x, pr);
        let sq: Vec<f64> = (0..dof)
            .map(|j| 1.0 / if j % 6 < 3 { mm[j / 6] } else { ine[j / 6] }.sqrt())
            .collect();
        let a = nalgebra::DMatrix::from_fn(dof, dof, |i, j| k[(i, j)] * sq[i] * sq[j]);
        let asym = (&a - a.transpose()).abs().max() / a.abs().max();
        assert!(asym < 1e-5, "stiffness asymmetric by {asym}");
        let sym = (&a + a.transpose()) * 0.5;
        let eig = nalgebra::SymmetricEigen::new(sym.clone());
        let lmax = eig.eigenvalues.max();
        assert!(eig.eigenvalues.min() > -1e-6 * lmax, "negative eigenvalue");
        // the bending block (w, ωx, ωy) of an element in the xy plane
        let idx: Vec<usize> = (0..dof).filter(|j| [2, 3, 4].contains(&(j % 6))).collect();
        let bend = nalgebra::DMatrix::from_fn(idx.len(), idx.len(), |i, j| sym[(idx[i], idx[j])]);
        let lb = nalgebra::SymmetricEigen::new(bend).eigenvalues.max();
        (2.0 / lmax.sqrt(), 2.0 / lb.sqrt(), asym)
    }

    #[test]
    fn the_critical_time_step_is_below_the_element_eigenvalue() {
        let sq = |s: f64| -> Vec<V3> {
            vec![[0.0, 0.0, 0.0], [s, 0.0, 0.0], [s, s, 0.0], [0.0, s, 0.0]]
        };
        let dq = || -> Vec<V3> {
            [[0.0, 0.0], [1.2, -0.1], [1.0, 0.9], [-0.2, 0.7]]
                .iter()
                .map(|p| [0.02 * p[0], 0.02 * p[1], 0.0])
                .collect()
        };
        let rect = vec![
            [0.0; 3],
            [0.04, 0.0, 0.0],
            [0.04, 0.01, 0.0],
            [0.0, 0.01, 0.0],
        ];
        let quads: Vec<(&str, Vec<V3>, f64)> = vec![
            ("square 20 mm, t 2 mm", sq(0.02), 0.002),
            ("square 20 mm, t 0.2 mm (thin)", sq(0.02), 0.0002),
            ("square 20 mm, t 10 mm (thick)", sq(0.02), 0.01),
            ("square 20 mm, t 20 mm (t = L)", sq(0.02), 0.02),
            ("distorted ~20 mm, t 10 mm", dq(), 0.01),
            ("distorted ~20 mm, t 0.2 mm", dq(), 0.0002),
            ("rectangle 40 × 10 mm, t 2 mm", rect, 0.002),
        ];
        let h = 0.02 * 0.75f64.sqrt();
        let tris: Vec<(&str, Vec<V3>, f64)> = vec![
            (
                "equilateral 20 mm, t 2 mm",
                vec![[0.0; 3], [0.02, 0.0, 0.0], [0.01, h, 0.0]],
                0.002,
            ),
            (
                "equilateral 20 mm, t 0.2 mm",
                vec![[0.0; 3], [0.02, 0.0, 0.0], [0.01, h, 0.0]],
                0.0002,
            ),
            (
                "equilateral 20 mm, t 20 mm",
                vec![[0.0; 3], [0.02, 0.0, 0.0], [0.01, h, 0.0]],
                0.02,
            ),
            (
                "distorted ~20 mm, t 5 mm",
                vec![[0.0; 3], [0.022, 0.004, 0.0], [0.006, 0.018, 0.0]],
                0.005,
            ),
        ];
        let cp = plate_speed(&steel());
        let (mut lo, mut hi, mut lob, mut hib): (f64, f64, f64, f64) = (1.0, 0.0, 1.0, 0.0);
        let mut check = |name: &str, x: &[V3], pr: ShellProps, tri: bool| {
            let (dt, (dm, db)) = if tri {
                (
                    C0Tri::critical_dt(x, &steel(), &pr),
                    block_dts::<3>(x, &steel(), &pr),
                )
            } else {
                (
                    Blt4::critical_dt(x, &steel(), &pr),
                    block_dts::<4>(x, &steel(), &pr),
                )
            };
            // the viscous form adds damping, no stiffness: the undamped ω_max is the element's
            // without hourglass forces
            let pe = match pr.hourglass {
                HourglassForm::Stiffness => pr,
                HourglassForm::Viscous => ShellProps {
                    hourglass_coefficient: 0.0,
                    ..pr
                },
            };
            let (ex, exb, asym) = if tri {
                exact_dt::<C0Tri>(x, &pe)
            } else {
                exact_dt::<Blt4>(x, &pe)
            };
            let a = if tri { C0Tri::area(x) } else { Blt4::area(x) }.unwrap();
            println!(
                "{name} {:?}: dt {dt:.4e} s = {:.3}·√A/c_p, exact 2/ω {ex:.4e} s, ratio {:.6}; bending block {:.6} (membrane {dm:.3e}, bending {db:.3e}); K asym {asym:.1e}",
                pr.hourglass,
                dt * cp / a.sqrt(),
                dt / ex,
                db / exb
            );
            assert!(dt <= ex && db <= exb, "{name}: above 2/ω_max");
            (lo, hi, lob, hib) = (
                lo.min(dt / ex),
                hi.max(dt / ex),
                lob.min(db / exb),
                hib.max(db / exb),
            );
        };
        for (name, x, t) in &quads {
            for form in [HourglassForm::Stiffness, HourglassForm::Viscous] {
                check(
                    &format!("shell4 {name}"),
                    x,
                    ShellProps {
                        hourglass: form,
                        ..props(*t, 5)
                    },
                    false,
                );
            }
        }
        for (name, x, t) in &tris {
            check(&format!("shell3 {name}"), x, props(*t, 5), true);
        }
        println!("critical_dt / exact in [{lo:.4}, {hi:.6}]; bending-block bound / exact in [{lob:.4}, {hib:.6}]");
    }

    /// A free element with random initial velocities and angular velocities, integrated by
    /// central differences at 0.9·critical_dt for 2000 steps: the leapfrog's conserved energy
    /// (½v_{n−½}·M·v_{n+½} + elastic + hourglass, exact for a linear system) stays put.
    fn free_vibration<S: Shell>(x0: Vec<V3>, form: HourglassForm) -> (f64, f64, f64) {
        let n = S::NODES;
        let mat = steel();
        let pr = ShellProps {
            hourglass: form,
            ..props(0.004, 5)
        };
        let x0: Vec<V3> = x0.iter().map(|p| scale(*p, 0.02)).collect();
        let (mut mm, mut ine) = (vec![0.0; n], vec![0.0; n]);
        S::lumped_masses(&x0, mat.density, &pr, &mut mm, &mut ine);
        let dt = 0.9 * S::critical_dt(&x0, &mat, &pr);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut v: Vec<V3> = (0..n).map(|_| [rnd(), rnd(), rnd()]).collect();
        let mut w: Vec<V3> = (0..n)
            .map(|_| [50.0 * rnd(), 50.0 * rnd(), 50.0 * rnd()])
            .collect();
        let kinetic = |v: &[V3], w: &[V3], v1: &[V3], w1: &[V3]| -> f64 {
            (0..n)
                .map(|i| 0.5 * mm[i] * dot(v[i], v1[i]) + 0.5 * ine[i] * dot(w[i], w1[i]))
                .sum()
        };
        let mut x = x0.clone();
        let mut pts = vec![PointState::default(); 5];
        let mut st = ShellState::default();
        let (mut f, mut m) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
        // start at rest in stress: the first force stage with zero velocities
        let zero = vec![[0.0; 3]; n];
        S::forces(
            &x, &zero, &zero, dt, &mat, &pr, &mut pts, &mut st, true, &mut f, &mut m,
        )
        .unwrap();
        // v, w are v_{-½}: shift to v_{½} with the (zero) forces
        let (mut e0, mut emax, mut emin, mut elast) = (None, 0.0f64, f64::INFINITY, 0.0);
        let mut dissipated = 0.0;
        for _ in 0..2000 {
            // advance positions with v_{n+½}
            for i in 0..n {
                x[i] = add(x[i], scale(v[i], dt));
            }
            let work = S::forces(
                &x, &v, &w, dt, &mat, &pr, &mut pts, &mut st, true, &mut f, &mut m,
            )
            .unwrap();
            let (v0, w0) = (v.clone(), w.clone());
            for i in 0..n {
                v[i] = add(v[i], scale(f[i], dt / mm[i]));
                w[i] = add(w[i], scale(m[i], dt / ine[i]));
            }
            let stored = work.elastic
                + if form == HourglassForm::Stiffness {
                    work.hourglass
                } else {
                    0.0
                };
            if form == HourglassForm::Viscous {
                dissipated += work.hourglass;
            }
            let e = kinetic(&v0, &w0, &v, &w) + stored + dissipated;
            let e0v = *e0.get_or_insert(e);
            emax = emax.max(e / e0v);
            emin = emin.min(e / e0v);
            elast = e / e0v;
        }
        let d = dissipated / e0.unwrap();
        println!(
            "{} {form:?}: energy/E0 in [{emin:.6}, {emax:.6}], at the end {elast:.6}; reported viscous hourglass work {d:.4}·E0",
            S::NAME
        );
        (emin, emax, elast)
    }

    #[test]
    fn a_free_element_at_0_9_critical_dt_keeps_its_energy() {
        let (lo, hi, _) = free_vibration::<Blt4>(distorted_quad(), HourglassForm::Stiffness);
        assert!(lo > 0.999 && hi < 1.001, "{lo} {hi}");
        let (lo, hi, _) = free_vibration::<C0Tri>(distorted_tri(), HourglassForm::Stiffness);
        assert!(lo > 0.999 && hi < 1.001, "{lo} {hi}");
        // with the viscous hourglass, the reported work closes the balance
        let (lo, hi, _) = free_vibration::<Blt4>(distorted_quad(), HourglassForm::Viscous);
        assert!(lo > 0.999 && hi < 1.001, "{lo} {hi}");
    }

    /// Tip deflection of a cantilever strip (length 1 m, width 0.1 m, t 0.01 m, `ne` elements
    /// along, one across; quads, or each quad split in two triangles) under a tip load, from the
    /// assembled numerical stiffness, over Euler–Bernoulli PL³/(3EI).
    fn cantilever<S: Shell>(ne: usize) -> f64 {
        let (l, b, t) = (1.0, 0.1, 0.01);
        let pr = props(t, 3);
        let nodes = 2 * (ne + 1);
        let pos = |k: usize| -> V3 { [l * (k / 2) as f64 / ne as f64, b * (k % 2) as f64, 0.0] };
        let mut elems: Vec<Vec<usize>> = vec![];
        for e in 0..ne {
            let (a, bb, c, d) = (2 * e, 2 * e + 2, 2 * e + 3, 2 * e + 1);
            if S::NODES == 4 {
                elems.push(vec![a, bb, c, d]);
            } else {
                elems.push(vec![a, bb, c]);
                elems.push(vec![a, c, d]);
            }
        }
        let dof = 6 * nodes;
        let mut k = nalgebra::DMatrix::<f64>::zeros(dof, dof);
        for el in &elems {
            let x: Vec<V3> = el.iter().map(|&i| pos(i)).collect();
            let ke = numeric_stiffness::<S>(&x, &pr);
            for (a, &na) in el.iter().enumerate() {
                for (c, &nc) in el.iter().enumerate() {
                    for p in 0..6 {
                        for q in 0..6 {
                            k[(6 * na + p, 6 * nc + q)] += ke[(6 * a + p, 6 * c + q)];
                        }
                    }
                }
            }
        }
        // clamped at x = 0; the drilling rotations (their penalty is no part of the beam) held everywhere
        let free: Vec<usize> = (0..dof).filter(|&j| j / 6 >= 2 && j % 6 != 5).collect();
        let kf = nalgebra::DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])]);
        let p = 100.0;
        let mut f = nalgebra::DVector::<f64>::zeros(free.len());
        for (i, &j) in free.iter().enumerate() {
            if j / 6 >= nodes - 2 && j % 6 == 2 {
                f[i] = 0.5 * p;
            }
        }
        let u = kf.lu().solve(&f).unwrap();
        let tip: f64 = free
            .iter()
            .zip(u.iter())
            .filter(|(&j, _)| j / 6 >= nodes - 2 && j % 6 == 2)
            .map(|(_, u)| 0.5 * u)
            .sum();
        tip / (p * l.powi(3) / (3.0 * E * b * t.powi(3) / 12.0))
    }

    #[test]
    fn a_cantilever_strip_bends_as_a_beam() {
        // Euler–Bernoulli with E (a free-edged strip) at 1, with E/(1 − ν²) at 0.91; transverse
        // shear adds 3EI/(κGAL²) = 3e-4
        for ne in [4, 8, 16] {
            let r4 = cantilever::<Blt4>(ne);
            let r3 = cantilever::<C0Tri>(ne);
            println!("cantilever strip, {ne} along: shell4 δ/δ_EB {r4:.4}, shell3 {r3:.4}");
            if ne == 16 {
                assert!((r4 - 1.0).abs() < 0.005, "{r4}");
                // the C0 triangle is stiff in bending (docs/fe.md §1), but converges
                assert!(r3 > 0.8 && r3 < 1.0, "{r3}");
            }
        }
    }

    #[test]
    fn degenerate_and_folded_elements_are_refused() {
        let q = distorted_quad();
        let mut folded = q.clone();
        folded.swap(1, 2);
        assert!(Blt4::area(&folded).unwrap_err().contains("folded"));
        let mut rep = q.clone();
        rep[3] = rep[2];
        assert!(Blt4::area(&rep).unwrap_err().contains("repeated"));
        let line: Vec<V3> = (0..4).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
        assert!(Blt4::area(&line).unwrap_err().contains("degenerate"));
        // a warped quad is accepted
        let mut warped = q.clone();
        let (_, a, b) = plane();
        warped[2] = add(warped[2], scale(cross(a, b), 0.1));
        assert!(Blt4::area(&warped).is_ok());
        let t = distorted_tri();
        let mut rep = t.clone();
        rep[2] = rep[0];
        assert!(C0Tri::area(&rep).unwrap_err().contains("repeated"));
        let line: Vec<V3> = (0..3).map(|i| [i as f64, 2.0 * i as f64, 1.0]).collect();
        assert!(C0Tri::area(&line).unwrap_err().contains("degenerate"));
        // and the force stage says so too
        let mut pts = vec![PointState::default(); 5];
        let mut st = ShellState::default();
        let (mut f, mut m) = (vec![[0.0; 3]; 4], vec![[0.0; 3]; 4]);
        let z = vec![[0.0; 3]; 4];
        let r = Blt4::forces(
            &folded,
            &z,
            &z,
            1e-6,
            &steel(),
            &props(0.01, 5),
            &mut pts,
            &mut st,
            false,
            &mut f,
            &mut m,
        );
        assert!(r.unwrap_err().contains("folded"));
    }

    #[test]
    fn the_lobatto_rules_integrate_polynomials() {
        for n in 1..=8 {
            let (z, w) = thickness_rule(n);
            let deg = if n <= 2 { 2 * n - 1 } else { 2 * n - 3 };
            for p in 0..=deg {
                let got: f64 = z.iter().zip(w).map(|(z, w)| w * z.powi(p as i32)).sum();
                let want = if p % 2 == 1 {
                    0.0
                } else {
                    2.0 / (p + 1) as f64
                };
                assert!((got - want).abs() < 1e-14, "n {n} p {p}: {got} vs {want}");
            }
            if n >= 3 {
                assert!(z[0] == -1.0 && z[n - 1] == 1.0);
            }
        }
    }
}
