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

use crate::core::math::{skew, vec3, Mat, Mat3};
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

/// Absolute row sums of M^-½·(Bᵀ·Kc·B + R)·M^-½ of one spring, for the 6 DOFs of each body
/// (R: the relative-rotation stiffness Kr = k_bend·(I − nnᵀ) + k_twist·nnᵀ on θ2 − θ1).
fn rows_of(sp: &Spring) -> [[f64; 6]; 2] {
    let n = vec3(sp.n);
    let nn = n * n.transpose();
    let id = Mat3::identity();
    let kc = nn * sp.kn + (id - nn) * sp.ks;
    let mut b = Mat::<3, 12>::zeros();
    b.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-id));
    b.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(n * sp.a1));
    b.fixed_view_mut::<3, 3>(0, 6).copy_from(&id);
    b.fixed_view_mut::<3, 3>(0, 9).copy_from(&skew(n * sp.a2));
    let mut k: Mat<12, 12> = b.transpose() * (kc * b);
    let kr = (id - nn) * sp.k_bend + nn * sp.k_twist;
    for (r, c, sign) in [(3, 3, 1.0), (9, 9, 1.0), (3, 9, -1.0), (9, 3, -1.0)] {
        let mut blk = k.fixed_view_mut::<3, 3>(r, c);
        blk += kr * sign;
    }
    // 1/√m or 1/√I per DOF; 0 when blocked or absent (a wall)
    let mut scale = [0.0; 12];
    for (side, body) in [(0usize, Some(sp.b1)), (1, sp.b2)] {
        if let Some((mass, inertia, blocked)) = body {
            for c in 0..3 {
                if blocked & (DOF_X << c) == 0 {
                    scale[6 * side + c] = 1.0 / mass.sqrt();
                }
                if blocked & (DOF_X << (3 + c)) == 0 {
                    scale[6 * side + 3 + c] = 1.0 / inertia[c].sqrt();
                }
            }
        }
    }
    let mut rows = [[0.0; 6]; 2];
    for p in (0..12).filter(|&p| scale[p] != 0.0) {
        rows[p / 6][p % 6] = (0..12)
            .map(|q| (scale[p] * k[(p, q)] * scale[q]).abs())
            .sum();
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
