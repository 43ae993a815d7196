//! Critical time step of the leapfrog, rotations included.
//!
//! The scheme is stable while dt < 2/√λmax, λmax the largest eigenvalue of M⁻¹K for the
//! 6 DOFs (3 translations, 3 rotations) of every free DE. Each contact of normal n between
//! bodies 1, 2 with lever arms a1, a2 adds Bᵀ·Kc·B to K, with Kc = kn·nnᵀ + ks·(I − nnᵀ) and
//! B = [−I, [a1·n]×, I, [a2·n]×] mapping (u1, θ1, u2, θ2) to the relative displacement at the
//! contact point. λmax is bounded by Gershgorin's theorem applied to M^-½·K·M^-½ (blocked DOFs,
//! walls: infinite mass), so dt_crit = 2/√(max row sum) is safe. Contacts that may appear later
//! are covered by a floor: every DE is also given its stiffest single contact (with its own
//! twin, and with each wall), so a loose packing does not get an unbounded estimate.

use crate::core::vec3::{norm2, sub, V3};
use crate::laws::pair_contact;
use crate::laws::BondStiffness;
use crate::laws::Material;
use crate::state::kinematics::DOF_X;
use crate::state::spheres::{Spheres, Wall};

/// Mass, principal inertia and blocked-DOF bits of one body.
type Body = (f64, V3, u8);

/// One contact or bond for the estimate: body 1, optional body 2 (None: a wall), normal,
/// arms, kn, ks, and the relative-rotation stiffnesses across and along n (beam links).
struct Spring {
    b1: Body,
    b2: Option<Body>,
    n: V3,
    a1: f64,
    a2: f64,
    kn: f64,
    ks: f64,
    k_bend: f64,
    k_twist: f64,
}

fn skew(a: V3) -> [[f64; 3]; 3] {
    [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
}

/// Absolute row sums of M^-½·(Bᵀ·Kc·B)·M^-½ of one spring, for the 6 DOFs of each body.
fn rows_of(sp: &Spring) -> [[f64; 6]; 2] {
    let mut kc = [[0.0; 3]; 3];
    for (r, row) in kc.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let nn = sp.n[r] * sp.n[c];
            *v = sp.kn * nn + sp.ks * (if r == c { 1.0 } else { 0.0 } - nn);
        }
    }
    // B as 3×12 and the scaling of each of its 12 columns (1/√m or 1/√I; 0 when blocked/absent)
    let mut b = [[0.0; 12]; 3];
    let s1 = skew(crate::core::vec3::scale(sp.n, sp.a1));
    let s2 = skew(crate::core::vec3::scale(sp.n, sp.a2));
    for r in 0..3 {
        b[r][r] = -1.0;
        b[r][6 + r] = 1.0;
        for c in 0..3 {
            b[r][3 + c] = s1[r][c];
            b[r][9 + c] = s2[r][c];
        }
    }
    let mut scale = [0.0; 12];
    for (side, body) in [(0usize, Some(sp.b1)), (1, sp.b2)] {
        if let Some((mass, inertia, blocked)) = body {
            for k in 0..3 {
                if blocked & (DOF_X << k) == 0 {
                    scale[6 * side + k] = 1.0 / mass.sqrt();
                }
                if blocked & (DOF_X << (3 + k)) == 0 {
                    scale[6 * side + 3 + k] = 1.0 / inertia[k].sqrt();
                }
            }
        }
    }
    // KB = Kc·B (3×12), then entry (p, q) = scale_p·(Bᵀ·KB)_pq·scale_q
    let mut kb = [[0.0; 12]; 3];
    for r in 0..3 {
        for q in 0..12 {
            kb[r][q] = (0..3).map(|c| kc[r][c] * b[c][q]).sum();
        }
    }
    // relative rotation θ2 − θ1 against Kr = k_bend·(I − nnᵀ) + k_twist·nnᵀ
    let mut kr = [[0.0; 3]; 3];
    for (r, row) in kr.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let nn = sp.n[r] * sp.n[c];
            *v = sp.k_bend * (if r == c { 1.0 } else { 0.0 } - nn) + sp.k_twist * nn;
        }
    }
    let rot = |p: usize, q: usize| -> f64 {
        let (rp, rq) = (p % 6, q % 6);
        if rp < 3 || rq < 3 {
            return 0.0;
        }
        let sign = if (p < 6) == (q < 6) { 1.0 } else { -1.0 };
        sign * kr[rp - 3][rq - 3]
    };
    let mut rows = [[0.0; 6]; 2];
    for p in 0..12 {
        if scale[p] == 0.0 {
            continue;
        }
        let mut sum = 0.0;
        for q in 0..12 {
            let e: f64 = (0..3).map(|r| b[r][p] * kb[r][q]).sum::<f64>() + rot(p, q);
            sum += (scale[p] * e * scale[q]).abs();
        }
        rows[p / 6][p % 6] = sum;
    }
    rows
}

fn max6(r: &[f64; 6]) -> f64 {
    r.iter().copied().fold(0.0, f64::max)
}

/// Critical time step [s] of spheres `s` with the current contacts `pairs` (sphere rows whose
/// centres are within the sum of radii count), the intact bonds `bonds` (cohesive links, beam
/// and interface links: rows and stiffnesses), walls and materials. Infinity if nothing can
/// move.
pub fn critical_dt(
    s: &Spheres,
    walls: &[Wall],
    mats: &[Material],
    pairs: &[[u32; 2]],
    bonds: &[([u32; 2], BondStiffness)],
) -> f64 {
    use rayon::prelude::*;
    let n = s.len();
    let body = |i: usize| -> Body { (s.mass[i], s.inertia[i], s.blocked[i]) };
    let mut rows = vec![[0.0f64; 6]; n];
    let touching = pairs.iter().filter_map(|&[i, j]| {
        let (iu, ju) = (i as usize, j as usize);
        let dist = norm2(sub(s.pos[ju], s.pos[iu])).sqrt();
        let (ri, rj) = (s.radius[iu], s.radius[ju]);
        (dist <= ri + rj).then(|| {
            let (kn, ks, _) = pair_contact(
                &mats[s.material[iu] as usize],
                ri,
                &mats[s.material[ju] as usize],
                rj,
            );
            let un = ri + rj - dist;
            (
                [i, j],
                BondStiffness {
                    kn,
                    ks,
                    arms: [ri - 0.5 * un, rj - 0.5 * un],
                    k_bend: 0.0,
                    k_twist: 0.0,
                },
            )
        })
    });
    for ([i, j], k) in touching.chain(bonds.iter().copied()) {
        let (i, j) = (i as usize, j as usize);
        let d = sub(s.pos[j], s.pos[i]);
        let dist = norm2(d).sqrt();
        if dist == 0.0 {
            continue;
        }
        let nrm = crate::core::vec3::scale(d, 1.0 / dist);
        let sp = Spring {
            b1: body(i),
            b2: Some(body(j)),
            n: nrm,
            a1: k.arms[0],
            a2: k.arms[1],
            kn: k.kn,
            ks: k.ks,
            k_bend: k.k_bend,
            k_twist: k.k_twist,
        };
        let r = rows_of(&sp);
        for k in 0..6 {
            rows[i][k] += r[0][k];
            rows[j][k] += r[1][k];
        }
    }
    let lambda = (0..n)
        .into_par_iter()
        .map(|i| {
            let mi = &mats[s.material[i] as usize];
            let r = s.radius[i];
            let (kn, ks, _) = pair_contact(mi, r, mi, r);
            let twin = Spring {
                b1: body(i),
                b2: Some(body(i)),
                n: [1.0, 0.0, 0.0],
                a1: r,
                a2: r,
                kn,
                ks,
                k_bend: 0.0,
                k_twist: 0.0,
            };
            let mut floor = max6(&rows_of(&twin)[0]);
            for w in walls {
                let (kn, ks, _) = pair_contact(&mats[w.material as usize], r, mi, r);
                let mut nrm = [0.0; 3];
                nrm[w.axis as usize] = 1.0;
                let sp = Spring {
                    b1: body(i),
                    b2: None,
                    n: nrm,
                    a1: r,
                    a2: r,
                    kn,
                    ks,
                    k_bend: 0.0,
                    k_twist: 0.0,
                };
                floor = floor.max(max6(&rows_of(&sp)[0]));
            }
            max6(&rows[i]).max(floor)
        })
        .reduce(|| 0.0, f64::max);
    if lambda > 0.0 {
        2.0 / lambda.sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::contact::FrictMat;
    use crate::scene::Scene;

    #[test]
    fn two_spheres_head_on_matches_the_exact_limit_without_rotation() {
        // Rotation blocked, shear stiffness zero: the pair is one spring of reduced mass m/2,
        // exact limit 2/ω with ω = √(2kn/m).
        let mut sc = Scene::default();
        let m = sc.add_material(FrictMat {
            name: "a".into(),
            young: 1e7,
            poisson: 0.0,
            friction_angle: 0.5,
            density: 2600.0,
        });
        sc.add_sphere(0, [0.0; 3], 0.01, m);
        sc.add_sphere(1, [0.0199, 0.0, 0.0], 0.01, m);
        sc.spheres.blocked = vec![0b111_000; 2];
        let dt = critical_dt(&sc.spheres, &[], &sc.materials, &[[0, 1]], &[]);
        let kn = 1e7 * 0.01;
        let exact = 2.0 / (2.0 * kn / sc.spheres.mass[0]).sqrt();
        assert!((dt - exact).abs() < 1e-12 * exact, "{dt} vs {exact}");
    }
}
