//! Critical time step of the leapfrog, rotations included.
//!
//! The scheme is stable while dt < 2/√λmax, λmax the largest eigenvalue of M⁻¹K for the
//! 6 DOFs (3 translations, 3 rotations) of every free DE. Each contact of normal n between
//! bodies 1, 2 with lever arms a1, a2 adds Bᵀ·Kc·B to K, with Kc = kn·nnᵀ + ks·(I − nnᵀ) and
//! B = [−I, [a1·n]×, I, [a2·n]×] mapping (u1, θ1, u2, θ2) to the relative displacement at the
//! contact point. λmax is bounded by Gershgorin's theorem applied to M^-½·K·M^-½ (blocked DOFs,
//! walls: infinite mass), so dt_crit = 2/√(max row sum) is safe; the rows are evaluated in closed
//! form ([`own_rows`], tested against the 12×12 product). Contacts that may appear later
//! are covered by a floor: every DE is also given its stiffest single contact (with its own
//! twin, and with each wall), so a loose packing does not get an unbounded estimate.

use crate::core::vec3::{norm2, sub, V3};
use crate::laws::pair_contact;
use crate::laws::BondStiffness;
use crate::laws::Material;
use crate::state::kinematics::DOF_X;
use crate::state::spheres::{Spheres, Wall};

/// 1/√m per translation and 1/√I per rotation of one body, 0 where the DOF is blocked (or
/// the body is a wall: infinite mass).
#[derive(Clone, Copy)]
struct Scales {
    u: V3,
    r: V3,
}

const WALL: Scales = Scales {
    u: [0.0; 3],
    r: [0.0; 3],
};

impl Scales {
    /// [u, r] when each is the same for the three axes.
    fn uniform(&self) -> Option<[f64; 2]> {
        let same = |v: V3| (v[0] == v[1] && v[1] == v[2]).then_some(v[0]);
        Some([same(self.u)?, same(self.r)?])
    }
}

fn scales(mass: f64, inertia: V3, blocked: u8) -> Scales {
    let mut sc = WALL;
    for c in 0..3 {
        if blocked & (DOF_X << c) == 0 {
            sc.u[c] = 1.0 / mass.sqrt();
        }
        if blocked & (DOF_X << (3 + c)) == 0 {
            sc.r[c] = 1.0 / inertia[c].sqrt();
        }
    }
    sc
}

/// One spring seen from one of its bodies ("own"), the other being `other`: absolute unit
/// normal components, own and other lever arms, stiffnesses.
struct Spring {
    n: V3,
    arm: f64,
    arm_other: f64,
    kn: f64,
    ks: f64,
    k_bend: f64,
    k_twist: f64,
}

/// Σ_d |α·δ_cd + β·n_c·n_d|·s_d: a row of the block α·I + β·nnᵀ weighted by scales `s`.
fn iso_row(c: usize, alpha: f64, beta: f64, n: V3, s: V3) -> f64 {
    (0..3)
        .map(|d| (if c == d { alpha } else { 0.0 } + beta * n[c] * n[d]).abs() * s[d])
        .sum()
}

/// Σ_d |[n]×_cd|·s_d: a row of the cross-product block (|n_e| for d ≠ c, e the third index).
fn cross_row(c: usize, n: V3, s: V3) -> f64 {
    (0..3)
        .filter(|&d| d != c)
        .map(|d| n[3 - c - d] * s[d])
        .sum()
}

/// Absolute row sums of M^-½·(Bᵀ·Kc·B + R)·M^-½ for the 6 DOFs of the own body of `sp`, in
/// closed form. With Kc = kn·P + ks·Q (P = nnᵀ, Q = I − P), B = [−I, a₁[n]×, I, a₂[n]×] and
/// P·[n]× = 0, the blocks are: uu ±Kc, uθ ∓a·ks·[n]×, θθ own (a²·ks + k_b)·Q + k_t·P, θθ
/// across (a·a'·ks − k_b)·Q − k_t·P, R = k_b·Q + k_t·P the relative-rotation stiffness of beam
/// links. Both bodies of a spring get the same figures whichever is called first (the signs
/// that depend on the orientation vanish in the absolute values).
fn own_rows(sp: &Spring, own: Scales, other: Scales) -> [f64; 6] {
    if let (Some(a), Some(b)) = (own.uniform(), other.uniform()) {
        return own_rows_uniform(sp, a, b);
    }
    let n = sp.n;
    let mut row = [0.0; 6];
    let su = [
        own.u[0] + other.u[0],
        own.u[1] + other.u[1],
        own.u[2] + other.u[2],
    ];
    for c in 0..3 {
        if own.u[c] != 0.0 {
            row[c] = own.u[c]
                * (iso_row(c, sp.ks, sp.kn - sp.ks, n, su)
                    + sp.ks
                        * (sp.arm * cross_row(c, n, own.r)
                            + sp.arm_other * cross_row(c, n, other.r)));
        }
        if own.r[c] != 0.0 {
            let a_own = sp.arm * sp.arm * sp.ks + sp.k_bend;
            let a_across = sp.arm * sp.arm_other * sp.ks - sp.k_bend;
            row[3 + c] = own.r[c]
                * (sp.arm * sp.ks * cross_row(c, n, su)
                    + iso_row(c, a_own, sp.k_twist - a_own, n, own.r)
                    + iso_row(c, a_across, -sp.k_twist - a_across, n, other.r));
        }
    }
    row
}

/// [`own_rows`] for bodies whose DOFs are all free (or all blocked) with isotropic inertia:
/// the same sums, gathered: with N₁ = Σ_d n_d, a row of α·I + β·nnᵀ weighted by a uniform s
/// is s·(|α + β·n_c²| + |β|·n_c·(N₁ − n_c)), a row of [n]× is s·(N₁ − n_c).
fn own_rows_uniform(sp: &Spring, own: [f64; 2], other: [f64; 2]) -> [f64; 6] {
    let n = sp.n;
    let n1 = n[0] + n[1] + n[2];
    let ([su, sr], [ou, or]) = (own, other);
    let iso = |c: usize, alpha: f64, beta: f64| {
        (alpha + beta * n[c] * n[c]).abs() + beta.abs() * n[c] * (n1 - n[c])
    };
    let a_own = sp.arm * sp.arm * sp.ks + sp.k_bend;
    let a_across = sp.arm * sp.arm_other * sp.ks - sp.k_bend;
    let arms = sp.ks * (sp.arm * sr + sp.arm_other * or);
    let mut row = [0.0; 6];
    for c in 0..3 {
        let cross = n1 - n[c];
        if su != 0.0 {
            row[c] = su * (iso(c, sp.ks, sp.kn - sp.ks) * (su + ou) + arms * cross);
        }
        if sr != 0.0 {
            row[3 + c] = sr
                * (sp.arm * sp.ks * cross * (su + ou)
                    + iso(c, a_own, sp.k_twist - a_own) * sr
                    + iso(c, a_across, -sp.k_twist - a_across) * or);
        }
    }
    row
}

fn max6(r: &[f64; 6]) -> f64 {
    r.iter().copied().fold(0.0, f64::max)
}

/// Fixed-point units per reference stiffness of a DE (see [`critical_dt`]).
const UNITS: f64 = (1u64 << 32) as f64;

/// What [`critical_dt`] needs of each DE beyond its pairs, computed when the subsystem is built
/// (masses, radii, materials and blocked DOFs do not change during a run): the reference of
/// its fixed-point sums, k_ref/m with k_ref its twin contact's kn (> 0), and its floor, the
/// largest row sum of its stiffest single contact (with its own twin, and with each wall), so
/// that a loose DE does not get an unbounded estimate [1/s²].
#[derive(Debug, Clone, Default)]
pub struct Floors {
    reference: Vec<f64>,
    /// UNITS / reference.
    units: Vec<f64>,
    floor: Vec<f64>,
}

impl Floors {
    /// The floors of spheres `s` with the blocked DOFs `blocked` (None: theirs), walls and
    /// materials.
    pub fn new(s: &Spheres, blocked: Option<&[u8]>, walls: &[Wall], mats: &[Material]) -> Floors {
        use rayon::prelude::*;
        let blocked = blocked.unwrap_or(&s.blocked);
        let (reference, floor): (Vec<f64>, Vec<f64>) = (0..s.len())
            .into_par_iter()
            .map(|i| {
                let mi = &mats[s.material[i] as usize];
                let r = s.radius[i];
                let sc = scales(s.mass[i], s.inertia[i], blocked[i]);
                let (kn, ks, _) = pair_contact(mi, r, mi, r);
                let single = |n: V3, kn, ks, other| {
                    let sp = Spring {
                        n,
                        arm: r,
                        arm_other: r,
                        kn,
                        ks,
                        k_bend: 0.0,
                        k_twist: 0.0,
                    };
                    max6(&own_rows(&sp, sc, other))
                };
                let mut floor = single([1.0, 0.0, 0.0], kn, ks, sc);
                for w in walls {
                    let (kn, ks, _) = pair_contact(&mats[w.material as usize], r, mi, r);
                    let mut nrm = [0.0; 3];
                    nrm[w.axis as usize] = 1.0;
                    floor = floor.max(single(nrm, kn, ks, WALL));
                }
                (kn / s.mass[i], floor)
            })
            .unzip();
        let units = reference.iter().map(|r| UNITS / r).collect();
        Floors {
            reference,
            units,
            floor,
        }
    }
}

/// Critical time step [s] of spheres `s` with the current contacts among `pairs` (sphere rows
/// whose centres are within the sum of radii count), the intact bonds `bonds` (cohesive links,
/// beam and interface links: rows and stiffnesses), the DEs' `floors` and the materials.
/// `blocked` overrides the spheres' blocked DOFs (a rank's ghosts, blocked locally, count with
/// their scene's); only the rows in `counted` (None: all) bound the figure. Infinity if
/// nothing can move.
///
/// Each DE's row sums are accumulated in fixed point (units of 2⁻³²·k_ref/m, see [`Floors`],
/// each term rounded up, by one unit at most): integer sums do not depend on the order of the pairs, so the figure
/// has the same bits whatever the Verlet list, the thread count or the decomposition, and a
/// time step that follows it keeps the run's bits invariant.
#[allow(clippy::too_many_arguments)]
pub fn critical_dt(
    s: &Spheres,
    blocked: Option<&[u8]>,
    counted: Option<&[bool]>,
    floors: &Floors,
    mats: &[Material],
    pairs: &[[u32; 2]],
    bonds: &[([u32; 2], BondStiffness)],
) -> f64 {
    use rayon::prelude::*;
    let n = s.len();
    let blocked = blocked.unwrap_or(&s.blocked);
    let scale_of = |i: usize| scales(s.mass[i], s.inertia[i], blocked[i]);
    let reference = &floors.reference;
    let mut rows = vec![[0u64; 6]; n];
    let mut add = |i: usize, r: [f64; 6]| {
        let units = floors.units[i];
        for (acc, x) in rows[i].iter_mut().zip(r) {
            // truncated + 1: rounded up; `as` saturates: an absurd stiffness gives a tiny
            // dt, never a wrapped sum
            *acc = acc.saturating_add((x * units) as u64 + 1);
        }
    };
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
        let n = [d[0].abs() / dist, d[1].abs() / dist, d[2].abs() / dist];
        let spring = |arm, arm_other| Spring {
            n,
            arm,
            arm_other,
            kn: k.kn,
            ks: k.ks,
            k_bend: k.k_bend,
            k_twist: k.k_twist,
        };
        let (si, sj) = (scale_of(i), scale_of(j));
        add(i, own_rows(&spring(k.arms[0], k.arms[1]), si, sj));
        add(j, own_rows(&spring(k.arms[1], k.arms[0]), sj, si));
    }
    let lambda = (0..n)
        .into_par_iter()
        .filter(|&i| counted.is_none_or(|c| c[i]))
        .map(|i| {
            let summed = rows[i].iter().copied().max().unwrap_or(0) as f64 / UNITS * reference[i];
            summed.max(floors.floor[i])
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

    fn floors(sc: &Scene) -> Floors {
        Floors::new(&sc.spheres, None, &sc.walls, &sc.materials)
    }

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
        let dt = critical_dt(
            &sc.spheres,
            None,
            None,
            &floors(&sc),
            &sc.materials,
            &[[0, 1]],
            &[],
        );
        let kn = 1e7 * 0.01;
        let exact = 2.0 / (2.0 * kn / sc.spheres.mass[0]).sqrt();
        // the fixed-point sum rounds λ = 2kn/m up by one unit (2⁻³²·kn/m) at most: dt is
        // below the exact limit by 2⁻³⁴ of it at most, never above
        let below = (exact - dt) / exact;
        assert!(
            (0.0..=2f64.powi(-34) + 4.0 * f64::EPSILON).contains(&below),
            "{dt} vs {exact}: {below:e}"
        );
    }

    /// The 12×12 product M^-½·(Bᵀ·Kc·B + R)·M^-½ of one spring, its absolute row sums for
    /// body 1 and body 2 (the reference of the closed form).
    fn rows_by_product(n: V3, arms: [f64; 2], k: [f64; 4], b: [Scales; 2]) -> [[f64; 6]; 2] {
        use crate::core::math::{skew, vec3, Mat, Mat3};
        let [kn, ks, kb, kt] = k;
        let n = vec3(n);
        let nn = n * n.transpose();
        let id = Mat3::identity();
        let kc = nn * kn + (id - nn) * ks;
        let mut bm = Mat::<3, 12>::zeros();
        bm.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-id));
        bm.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&skew(n * arms[0]));
        bm.fixed_view_mut::<3, 3>(0, 6).copy_from(&id);
        bm.fixed_view_mut::<3, 3>(0, 9)
            .copy_from(&skew(n * arms[1]));
        let mut km: Mat<12, 12> = bm.transpose() * (kc * bm);
        let kr = (id - nn) * kb + nn * kt;
        for (r, c, sign) in [(3, 3, 1.0), (9, 9, 1.0), (3, 9, -1.0), (9, 3, -1.0)] {
            let mut blk = km.fixed_view_mut::<3, 3>(r, c);
            blk += kr * sign;
        }
        let mut scale = [0.0; 12];
        for side in 0..2 {
            for c in 0..3 {
                scale[6 * side + c] = b[side].u[c];
                scale[6 * side + 3 + c] = b[side].r[c];
            }
        }
        let mut rows = [[0.0; 6]; 2];
        for p in (0..12).filter(|&p| scale[p] != 0.0) {
            rows[p / 6][p % 6] = (0..12)
                .map(|q| (scale[p] * km[(p, q)] * scale[q]).abs())
                .sum();
        }
        rows
    }

    #[test]
    fn the_closed_form_rows_equal_the_product_of_the_matrices() {
        // a fixed pseudo-random sweep of normals, arms, stiffnesses and blocked DOFs
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..400 {
            let v = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5];
            let l = norm2(v).sqrt();
            let n = [v[0] / l, v[1] / l, v[2] / l];
            let arms = [0.5 + rnd(), 0.5 + rnd()];
            let k = [
                1.0 + rnd(),
                rnd(),
                if case % 2 == 0 { 0.0 } else { rnd() },
                rnd(),
            ];
            // anisotropic inertia and mixed blocked DOFs (the general sums), or isotropic with
            // all DOFs free or blocked (the gathered ones)
            let body = |blocked: u8, m: f64| {
                if case % 3 == 0 {
                    scales(
                        m,
                        [0.4 * m; 3],
                        if blocked % 2 == 0 { 0 } else { 0b111_111 },
                    )
                } else {
                    scales(m, [0.3 * m, 0.4 * m, 0.5 * m], blocked)
                }
            };
            let b = [
                body((case % 64) as u8, 1.0 + rnd()),
                if case % 5 == 0 {
                    WALL
                } else {
                    body(((case / 7) % 64) as u8, 1.0 + rnd())
                },
            ];
            let want = rows_by_product(n, arms, k, b);
            let abs_n = [n[0].abs(), n[1].abs(), n[2].abs()];
            let spring = |arm, arm_other| Spring {
                n: abs_n,
                arm,
                arm_other,
                kn: k[0],
                ks: k[1],
                k_bend: k[2],
                k_twist: k[3],
            };
            let got = [
                own_rows(&spring(arms[0], arms[1]), b[0], b[1]),
                own_rows(&spring(arms[1], arms[0]), b[1], b[0]),
            ];
            for side in 0..2 {
                for c in 0..6 {
                    let (g, w) = (got[side][c], want[side][c]);
                    assert!(
                        (g - w).abs() <= 1e-13 * w.abs().max(1.0),
                        "case {case} side {side} row {c}: {g} vs {w}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_figure_does_not_depend_on_the_order_nor_the_orientation_of_the_pairs() {
        let mut sc = Scene::default();
        let m = sc.add_material(FrictMat {
            name: "a".into(),
            young: 1e7,
            poisson: 0.2,
            friction_angle: 0.5,
            density: 2600.0,
        });
        // a small irregular cluster: every pair touches several others
        let mut pairs = vec![];
        for k in 0..40u64 {
            let f = k as f64;
            let p = [0.013 * (f * 0.7).sin(), 0.013 * (f * 1.3).cos(), 0.0011 * f];
            sc.add_sphere(k, p, 0.006 + 0.002 * (f * 0.37).sin(), m);
        }
        for i in 0..40u32 {
            for j in i + 1..40 {
                pairs.push([i, j]);
            }
        }
        let a = critical_dt(
            &sc.spheres,
            None,
            None,
            &floors(&sc),
            &sc.materials,
            &pairs,
            &[],
        );
        let mut shuffled: Vec<[u32; 2]> = pairs.iter().rev().map(|&[i, j]| [j, i]).collect();
        shuffled.rotate_left(17);
        let b = critical_dt(
            &sc.spheres,
            None,
            None,
            &floors(&sc),
            &sc.materials,
            &shuffled,
            &[],
        );
        assert_eq!(a.to_bits(), b.to_bits());
        // a subset of rows counted gives a figure ≥ (fewer rows bound it)
        let counted: Vec<bool> = (0..40).map(|i| i % 3 == 0).collect();
        let c = critical_dt(
            &sc.spheres,
            None,
            Some(&counted),
            &floors(&sc),
            &sc.materials,
            &pairs,
            &[],
        );
        assert!(
            c >= a
                && a < critical_dt(
                    &sc.spheres,
                    None,
                    None,
                    &floors(&sc),
                    &sc.materials,
                    &[],
                    &[]
                )
        );
    }
}
