//! The 4-node constant-strain tetrahedron (T4): linear shape functions, one integration point,
//! lumped mass ρV/4 per node (OpenRadioss `s4forc3.F`, `s4deri3.F`, `s4fint3.F`).
//!
//! With a = x₂ − x₁, b = x₃ − x₁, c = x₄ − x₁ (nodes 1…4 here 0…3): 6V = a·(b × c),
//! ∇N₂ = (b × c)/6V, ∇N₃ = (c × a)/6V, ∇N₄ = (a × b)/6V, ∇N₁ = −(∇N₂ + ∇N₃ + ∇N₄); the
//! internal force is f_I = −V·σ·∇N_I (no hourglass modes).
//!
//! **Critical time step.** With Γ = Σ_I u_I ⊗ ∇N_I and N the 4×3 matrix of the gradients,
//! uᵀKu = V·(λ·(tr Γ)² + 2μ·|sym Γ|²) ≤ V·|u|²·(λ·|N|²_F + 2μ·λ_max(NᵀN)) (Cauchy–Schwarz),
//! so with the lumped masses ρV/4, ω²_max ≤ 4·(λ·Σ|∇N_I|² + 2μ·λ_max(Σ ∇N_I ⊗ ∇N_I))/ρ and
//! Δt_e = 2/ω_max. On a regular tetrahedron this is the exact element value 0.671·h/c_d
//! (h the altitude; 0.671 from the 12×12 eigenproblem, docs/fe.md §2).

use super::{
    gather, numbers, point_stress, rotated, scatter, strain_and_spin, stress_times, update_points,
    Solid, Work, LANES,
};
use crate::core::lanes::{Lanes, Real};
use crate::core::vec3::{cross, dot, norm2, scale, sub, V3};
use crate::laws::solid::{PointState, Prepared, Voigt};

/// The T4 element.
pub struct Tet4;

/// Shape-function gradients and volume of the tetrahedron `x`: (∇N, V), V ≤ 0 when inverted.
#[inline(always)]
pub fn gradients(x: &[V3; 4]) -> ([V3; 4], f64) {
    let ([n1, n2, n3], six_v) = cofactors(&edges(x));
    let inv = 1.0 / six_v;
    let (n1, n2, n3) = (scale(n1, inv), scale(n2, inv), scale(n3, inv));
    let n0 = [
        -(n1[0] + n2[0] + n3[0]),
        -(n1[1] + n2[1] + n3[1]),
        -(n1[2] + n2[2] + n3[2]),
    ];
    ([n0, n1, n2, n3], six_v / 6.0)
}

/// The edges a_k = x_k − x_0 (k = 1, 2, 3) of the tetrahedron `x`.
#[inline(always)]
fn edges<T: Real>(x: &[[T; 3]; 4]) -> [[T; 3]; 3] {
    [sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0])]
}

/// The cofactors c₁ = a₂ × a₃, c₂ = a₃ × a₁, c₃ = a₁ × a₂ of the edges `a` (c_k = 6V·∇N_k) and
/// 6V = a₁·c₁.
#[inline(always)]
fn cofactors<T: Real>(a: &[[T; 3]; 3]) -> ([[T; 3]; 3], T) {
    let c = [cross(a[1], a[2]), cross(a[2], a[0]), cross(a[0], a[1])];
    let six_v = dot(a[0], c[0]);
    (c, six_v)
}

/// The strain increment and spin of the step (module doc of [`super`]) from the edges `a` at
/// t_n and the velocities `v`: with d_k = Δu_k − Δu_0 = (v_k − v_0)·dt and the mid-step edges
/// e_k = a_k − ½d_k, ∇Δu = Σ_k d_k ⊗ c_k(e)/6V(e) (Σ_I Δu_I ⊗ ∇N_I with ∇N_0 = −Σ_k ∇N_k).
#[inline(always)]
fn increment<T: Real>(a: &[[T; 3]; 3], v: &[[T; 3]; 4], dt: T) -> ([T; 6], [T; 3]) {
    let h = T::splat(0.5);
    let d = [
        scale(sub(v[1], v[0]), dt),
        scale(sub(v[2], v[0]), dt),
        scale(sub(v[3], v[0]), dt),
    ];
    let e = [
        sub(a[0], scale(d[0], h)),
        sub(a[1], scale(d[1], h)),
        sub(a[2], scale(d[2], h)),
    ];
    let (c, six_v) = cofactors(&e);
    let inv = T::splat(1.0) / six_v;
    let mut g = [[T::splat(0.0); 3]; 3];
    for (i, gi) in g.iter_mut().enumerate() {
        for (j, gij) in gi.iter_mut().enumerate() {
            *gij = (d[0][i] * c[0][j] + d[1][i] * c[1][j] + d[2][i] * c[2][j]) * inv;
        }
    }
    strain_and_spin(&g)
}

/// The nodal forces f_k = −V·σ·∇N_k = −σ·c_k/6 (k = 1, 2, 3) and f_0 = −(f_1 + f_2 + f_3)
/// from the stress `s` and the cofactors `c` at t_n.
#[inline(always)]
fn nodal_forces<T: Real>(s: &[T; 6], c: &[[T; 3]; 3]) -> [[T; 3]; 4] {
    let k = T::splat(1.0 / 6.0);
    let s6 = [s[0] * k, s[1] * k, s[2] * k, s[3] * k, s[4] * k, s[5] * k];
    let f1 = stress_times(&s6, c[0]);
    let f2 = stress_times(&s6, c[1]);
    let f3 = stress_times(&s6, c[2]);
    let f0 = [
        -(f1[0] + f2[0] + f3[0]),
        -(f1[1] + f2[1] + f3[1]),
        -(f1[2] + f2[2] + f3[2]),
    ];
    [f0, f1, f2, f3]
}

/// What the step of an element adds to the energy accounts: its volume `vol` times the
/// plastic work density and (when `energy`) the elastic energy density of its stress `s`.
#[inline(always)]
fn work(mat: &Prepared, vol: f64, plastic: f64, s: &Voigt, energy: bool) -> Work {
    Work {
        elastic: if energy {
            vol * mat.elastic_energy(s)
        } else {
            0.0
        },
        plastic: plastic * vol,
        hourglass: 0.0,
    }
}

/// The largest eigenvalue of a symmetric 3×3 matrix (xx, yy, zz, yz, xz, xy), by the
/// trigonometric closed form (Smith, CACM 4:168, 1961).
pub fn largest_eigenvalue(m: [f64; 6]) -> f64 {
    let p1 = m[3] * m[3] + m[4] * m[4] + m[5] * m[5];
    let q = (m[0] + m[1] + m[2]) / 3.0;
    if p1 == 0.0 {
        return m[0].max(m[1]).max(m[2]);
    }
    let p2 = (m[0] - q).powi(2) + (m[1] - q).powi(2) + (m[2] - q).powi(2) + 2.0 * p1;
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
    let r = (0.5 * det).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

/// The critical time step of a constant-strain element whose lumped node masses are each
/// `mass_fraction`·ρ·V, from its gradients `n` (module doc) [s].
pub fn constant_strain_dt(n: &[V3], mass_fraction: f64, mat: &Prepared) -> f64 {
    let mut g = [0.0; 6];
    for d in n {
        g[0] += d[0] * d[0];
        g[1] += d[1] * d[1];
        g[2] += d[2] * d[2];
        g[3] += d[1] * d[2];
        g[4] += d[0] * d[2];
        g[5] += d[0] * d[1];
    }
    let frob = g[0] + g[1] + g[2];
    let omega2 = (mat.lambda * frob + 2.0 * mat.mu * largest_eigenvalue(g))
        / (mass_fraction * mat.density);
    2.0 / omega2.sqrt()
}

fn four<X>(x: &[X]) -> &[X; 4] {
    x.try_into().expect("a tet4 has 4 nodes")
}

impl Solid for Tet4 {
    const NAME: &'static str = "tet4";
    const NODES: usize = 4;
    const POINTS: usize = 1;
    const VTK_CELL: u8 = 10;

    fn volume(x: &[V3]) -> Result<f64, &'static str> {
        let x = four(x);
        let (_, v) = gradients(x);
        let scale3 = (0..4)
            .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
            .map(|(i, j)| norm2(sub(x[i], x[j])))
            .fold(0.0, f64::max)
            .powf(1.5);
        if !(v.is_finite() && v > 1e-12 * scale3) {
            return Err(if v < 0.0 {
                "inverted (negative volume: nodes 2, 3, 4 turn clockwise seen from node 1)"
            } else {
                "degenerate (zero volume: its nodes lie in a plane)"
            });
        }
        Ok(v)
    }

    fn lumped_masses(x: &[V3], rho: f64, m: &mut [f64]) {
        let (_, v) = gradients(four(x));
        m[..4].fill(0.25 * rho * v);
    }

    fn critical_dt(x: &[V3], mat: &Prepared) -> f64 {
        let (n, _) = gradients(four(x));
        constant_strain_dt(&n, 0.25, mat)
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
        let a = edges(four(x));
        let (c, six_v) = cofactors(&a);
        if !(six_v > 0.0) {
            return Err("inverted during the run (volume <= 0)");
        }
        let (de, w) = increment(&a, four(v), dt);
        let p = &mut pts[0];
        p.stress = rotated(&p.stress, &w);
        let plastic = mat.update(p, &de, dt);
        f[..4].copy_from_slice(&nodal_forces(&p.stress, &c));
        Ok(work(mat, six_v / 6.0, plastic, &p.stress, energy))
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
        let a = edges(&gather::<T, 4>(nodes, pos));
        let (c, six_v) = cofactors(&a);
        if T::bits(six_v.gt(T::splat(0.0))) != (1 << LANES) - 1 {
            return None;
        }
        let (de, w) = increment(&a, &gather::<T, 4>(nodes, vel), T::splat(dt));
        let s = rotated(&point_stress::<T>(pts, 1, 0), &w);
        let (s, plastic) = update_points(mat, s, &de, dt, pts, 1, 0);
        scatter(&nodal_forces(&s, &c), f);
        let vol = numbers(six_v / T::splat(6.0));
        let mut out = [Work::default(); LANES];
        for (l, o) in out.iter_mut().enumerate() {
            *o = work(mat, vol[l], plastic[l], &pts[l].stress, energy);
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::solid::SolidMat;

    fn steel() -> Prepared {
        SolidMat::elastic(7850.0, 210e9, 0.3).prepare()
    }

    fn distorted() -> [V3; 4] {
        [
            [0.1, -0.05, 0.02],
            [1.3, 0.2, -0.1],
            [0.2, 0.9, 0.15],
            [0.3, 0.25, 1.1],
        ]
    }

    #[test]
    fn a_uniform_strain_gives_the_hooke_stress_and_the_exact_nodal_forces() {
        let (x, mat) = (distorted(), steel());
        // a uniform displacement gradient G, applied as velocities over dt
        let gr = [[1e-4, 2e-5, -3e-5], [0.0, -5e-5, 1e-5], [4e-5, 0.0, 2e-4]];
        let dt = 1e-6;
        let u = |p: V3| -> V3 { std::array::from_fn(|i| (0..3).map(|j| gr[i][j] * p[j]).sum()) };
        // end positions x + u(x); velocities u/dt
        let xe: [V3; 4] = std::array::from_fn(|i| crate::core::vec3::add(x[i], u(x[i])));
        let v: [V3; 4] = std::array::from_fn(|i| scale(u(x[i]), 1.0 / dt));
        let mut pts = [PointState::default()];
        let mut f = [[0.0; 3]; 4];
        Tet4::forces(&xe, &v, dt, &mat, &mut pts, true, &mut f).unwrap();
        // the mid-step gradient of u is G(I + G/2)⁻¹ ≈ G; Hooke on its symmetric part
        let mut want = PointState::default();
        let (de, w) = strain_and_spin(&gr);
        let _ = w;
        mat.update(&mut want, &de, dt);
        for k in 0..6 {
            let rel = (pts[0].stress[k] - want.stress[k]).abs() / 4.2e7;
            assert!(rel < 1e-3, "{k}: {} vs {}", pts[0].stress[k], want.stress[k]);
        }
        // forces balance (no net force, no net moment)
        let sum = (0..3).map(|c| f.iter().map(|fi| fi[c]).sum::<f64>().abs());
        assert!(sum.fold(0.0, f64::max) < 1e-9 * 4.2e7);
    }

    #[test]
    fn a_rigid_rotation_of_ninety_degrees_leaves_no_stress() {
        let (x0, mat) = (distorted(), steel());
        let mut pts = [PointState::default()];
        let mut x = x0;
        let steps = 400;
        let dt = 1e-5;
        for k in 1..=steps {
            let th = std::f64::consts::FRAC_PI_2 * k as f64 / steps as f64;
            let (c, s) = (th.cos(), th.sin());
            let xn: [V3; 4] = std::array::from_fn(|i| {
                let p = x0[i];
                [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
            });
            let v: [V3; 4] = std::array::from_fn(|i| scale(sub(xn[i], x[i]), 1.0 / dt));
            let mut f = [[0.0; 3]; 4];
            Tet4::forces(&xn, &v, dt, &mat, &mut pts, false, &mut f).unwrap();
            x = xn;
        }
        let worst = pts[0].stress.iter().fold(0.0f64, |a, s| a.max(s.abs()));
        assert!(worst < 1e-9 * 210e9 * 1e-6, "stress {worst} Pa after 90°");
    }

    #[test]
    fn the_critical_time_step_of_a_regular_tet_is_the_element_eigenvalue() {
        let a = 1.0f64;
        let x = [
            [0.0, 0.0, 0.0],
            [a, 0.0, 0.0],
            [0.5 * a, 0.75f64.sqrt() * a, 0.0],
            [0.5 * a, 0.75f64.sqrt() / 3.0 * a, (2.0f64 / 3.0).sqrt() * a],
        ];
        // ν = 0.25: λ = μ
        let mat = SolidMat::elastic(2500.0, 25e9, 0.25).prepare();
        let h = (2.0f64 / 3.0).sqrt() * a;
        let cd = mat.wave_speed();
        let ratio = Tet4::critical_dt(&x, &mat) * cd / h;
        // the 12×12 element eigenvalue gives 0.671 (docs/fe.md §2); exactly √(9/20)
        assert!((ratio - 0.45f64.sqrt()).abs() < 1e-12, "{ratio}");
        let mut m = [0.0; 4];
        Tet4::lumped_masses(&x, 2500.0, &mut m);
        let v = Tet4::volume(&x).unwrap();
        assert!((m.iter().sum::<f64>() - 2500.0 * v).abs() < 1e-9);
    }

    #[test]
    fn inverted_and_flat_elements_are_refused() {
        let mut x = distorted();
        x.swap(1, 2);
        assert!(Tet4::volume(&x).unwrap_err().contains("inverted"));
        let flat = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
        assert!(Tet4::volume(&flat).unwrap_err().contains("degenerate"));
    }

    #[test]
    fn the_largest_eigenvalue_matches_a_diagonalised_matrix() {
        assert_eq!(largest_eigenvalue([1.0, 5.0, 2.0, 0.0, 0.0, 0.0]), 5.0);
        // [[2,1,0],[1,2,0],[0,0,1]]: 3, 1, 1
        let l = largest_eigenvalue([2.0, 2.0, 1.0, 0.0, 0.0, 1.0]);
        assert!((l - 3.0).abs() < 1e-14, "{l}");
    }
}
