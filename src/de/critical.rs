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
    /// The DEs' bridging weights (empty: 1), which scale the contacts they form.
    weight: Vec<f64>,
}

impl Floors {
    /// The floors of spheres `s` with the blocked DOFs `blocked` (None: theirs), walls,
    /// materials and bridging weights `weight` (empty: 1; a DE's contacts weighted by
    /// [`Floors::contact_weight`]).
    pub fn new(
        s: &Spheres,
        blocked: Option<&[u8]>,
        walls: &[Wall],
        mats: &[Material],
        weight: &[f64],
    ) -> Floors {
        use rayon::prelude::*;
        let blocked = blocked.unwrap_or(&s.blocked);
        let (reference, floor): (Vec<f64>, Vec<f64>) = (0..s.len())
            .into_par_iter()
            .map(|i| {
                let mi = &mats[s.material[i] as usize];
                let r = s.radius[i];
                let sc = scales(s.mass[i], s.inertia[i], blocked[i]);
                let w = weight.get(i).copied().unwrap_or(1.0);
                let (kn, ks, _) = pair_contact(mi, r, mi, r);
                let (kn, ks) = (w * kn, w * ks);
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
                for wall in walls {
                    let (kn, ks, _) = pair_contact(&mats[wall.material as usize], r, mi, r);
                    let mut nrm = [0.0; 3];
                    nrm[wall.axis as usize] = 1.0;
                    floor = floor.max(single(nrm, w * kn, w * ks, WALL));
                }
                (kn / s.mass[i], floor)
            })
            .unzip();
        let units = reference.iter().map(|r| UNITS / r).collect();
        Floors {
            reference,
            units,
            floor,
            weight: weight.to_vec(),
        }
    }

    /// The weight of a contact of rows `i` and `j` (`j` = `i` for a wall's): the mean of
    /// theirs, the weight at the contact point of a linear ramp (1 outside bridging zones).
    #[inline]
    pub fn contact_weight(&self, i: usize, j: usize) -> f64 {
        contact_weight(&self.weight, i, j)
    }
}

/// [`Floors::contact_weight`] of the weights `w` (empty: 1).
#[inline]
pub fn contact_weight(w: &[f64], i: usize, j: usize) -> f64 {
    if w.is_empty() {
        1.0
    } else {
        0.5 * (w[i] + w[j])
    }
}

/// The springs of the DEs for [`critical_dt`]: the candidate sphere pairs of the Verlet list
/// that no intact bond holds and the sphere–wall pairs ([wall, row]) — those whose bodies
/// touch count, with the contact law's stiffnesses —, and the intact bonds (cohesive links,
/// beam and interface links: rows and stiffnesses).
#[derive(Clone, Copy)]
pub struct Springs<'a> {
    /// Candidate sphere pairs.
    pub pairs: &'a [[u32; 2]],
    /// Whether candidate pair k is free (held by no intact bond: the contact law acts on it).
    pub free: &'a dyn Fn(usize) -> bool,
    /// Candidate sphere–wall pairs, [wall, row].
    pub wall_pairs: &'a [[u32; 2]],
    /// The walls.
    pub walls: &'a [Wall],
    /// Intact bonds.
    pub bonds: &'a [([u32; 2], BondStiffness)],
}

/// What acts on one DE, for [`critical_dt_of`]: a sphere that may touch it (a free candidate
/// pair), a wall that may touch it, an intact bond.
#[derive(Clone, Copy)]
pub enum Partner {
    /// The other sphere's row.
    Sphere(u32),
    /// The wall's index.
    Wall(u32),
    /// The bond's rows (i < j) and stiffnesses.
    Bond([u32; 2], BondStiffness),
}

/// What the row sums read: spheres, blocked DOFs, floors, materials, walls.
struct Bodies<'a> {
    s: &'a Spheres,
    blocked: &'a [u8],
    floors: &'a Floors,
    mats: &'a [Material],
    walls: &'a [Wall],
}

impl Bodies<'_> {
    fn scales(&self, i: usize) -> Scales {
        scales(self.s.mass[i], self.s.inertia[i], self.blocked[i])
    }

    /// The contact spring of rows `i`, `j` if they touch (the contact law's constants, arms
    /// r − u_N/2 in the order i, j).
    fn contact(&self, i: usize, j: usize) -> Option<BondStiffness> {
        let s = self.s;
        let dist = norm2(sub(s.pos[j], s.pos[i])).sqrt();
        let (ri, rj) = (s.radius[i], s.radius[j]);
        (dist <= ri + rj).then(|| {
            let (kn, ks, _) = pair_contact(
                &self.mats[s.material[i] as usize],
                ri,
                &self.mats[s.material[j] as usize],
                rj,
            );
            let w = self.floors.contact_weight(i, j);
            let (kn, ks) = (w * kn, w * ks);
            let un = ri + rj - dist;
            BondStiffness {
                kn,
                ks,
                arms: [ri - 0.5 * un, rj - 0.5 * un],
                k_bend: 0.0,
                k_twist: 0.0,
            }
        })
    }

    /// The row sums of `own` for spring `k` joining rows `pair` (`own` one of them; None for
    /// coincident centres). Both bodies get the figures of the same operations whichever
    /// asks, so a row has the same bits in [`critical_dt`] and [`critical_dt_of`].
    fn spring_rows(&self, own: usize, pair: [u32; 2], k: &BondStiffness) -> Option<[f64; 6]> {
        let (i, j) = (pair[0] as usize, pair[1] as usize);
        let d = sub(self.s.pos[j], self.s.pos[i]);
        let dist = norm2(d).sqrt();
        if dist == 0.0 {
            return None;
        }
        let n = [d[0].abs() / dist, d[1].abs() / dist, d[2].abs() / dist];
        let (other, arm, arm_other) = if own == i {
            (j, k.arms[0], k.arms[1])
        } else {
            (i, k.arms[1], k.arms[0])
        };
        let sp = Spring {
            n,
            arm,
            arm_other,
            kn: k.kn,
            ks: k.ks,
            k_bend: k.k_bend,
            k_twist: k.k_twist,
        };
        Some(own_rows(&sp, self.scales(own), self.scales(other)))
    }

    /// The row sums of row `i` for wall `w` if they touch (the law's test: |distance to the
    /// plane| ≤ r): a spring to a body of infinite mass with the law's arm r − u_N/2.
    fn wall_rows(&self, w: usize, i: usize) -> Option<[f64; 6]> {
        let (s, wall) = (self.s, &self.walls[w]);
        let ax = wall.axis as usize;
        let r = s.radius[i];
        let dist = (s.pos[i][ax] - wall.position).abs();
        if dist > r {
            return None;
        }
        let (kn, ks, _) = pair_contact(
            &self.mats[wall.material as usize],
            r,
            &self.mats[s.material[i] as usize],
            r,
        );
        let w = self.floors.contact_weight(i, i);
        let (kn, ks) = (w * kn, w * ks);
        let mut n = [0.0; 3];
        n[ax] = 1.0;
        let arm = r - 0.5 * (r - dist);
        let sp = Spring {
            n,
            arm,
            arm_other: arm,
            kn,
            ks,
            k_bend: 0.0,
            k_twist: 0.0,
        };
        Some(own_rows(&sp, self.scales(i), WALL))
    }

    /// Adds `r`, the row sums of one spring of row `i`, to its fixed-point sums `acc`.
    fn add(&self, acc: &mut [u64; 6], i: usize, r: [f64; 6]) {
        let units = self.floors.units[i];
        for (acc, x) in acc.iter_mut().zip(r) {
            // truncated + 1: rounded up; `as` saturates: an absurd stiffness gives a tiny
            // dt, never a wrapped sum
            *acc = acc.saturating_add((x * units) as u64 + 1);
        }
    }

    /// λ of row `i` from its fixed-point sums: the largest row, at least its floor [1/s²].
    fn lambda(&self, i: usize, acc: &[u64; 6]) -> f64 {
        let summed = acc.iter().copied().max().unwrap_or(0) as f64 / UNITS * self.floors.reference[i];
        summed.max(self.floors.floor[i])
    }
}

fn dt_of(lambda: f64) -> f64 {
    if lambda > 0.0 {
        2.0 / lambda.sqrt()
    } else {
        f64::INFINITY
    }
}

/// Critical time step [s] of spheres `s` with the springs `springs`, the DEs' `floors` and
/// the materials. `blocked` overrides the spheres' blocked DOFs (a rank's ghosts, blocked
/// locally, count with their scene's); only the rows in `counted` (None: all) bound the
/// figure, and a spring with no counted body is skipped before its distance test (a rank's
/// ghost pairs). Infinity if nothing can move.
///
/// Each DE's row sums are accumulated in fixed point (units of 2⁻³²·k_ref/m, see [`Floors`],
/// each term rounded up, by one unit at most): integer sums do not depend on the order of the
/// springs, so the figure has the same bits whatever the Verlet list, the thread count or the
/// decomposition, and a time step that follows it keeps the run's bits invariant.
pub fn critical_dt(
    s: &Spheres,
    blocked: Option<&[u8]>,
    counted: Option<&[bool]>,
    floors: &Floors,
    mats: &[Material],
    springs: &Springs,
) -> f64 {
    use rayon::prelude::*;
    let b = Bodies {
        s,
        blocked: blocked.unwrap_or(&s.blocked),
        floors,
        mats,
        walls: springs.walls,
    };
    let wanted = |i: u32| counted.is_none_or(|c| c[i as usize]);
    let mut rows = vec![[0u64; 6]; s.len()];
    let touching = springs.pairs.iter().enumerate().filter_map(|(k, &[i, j])| {
        let near = (wanted(i) || wanted(j)) && (springs.free)(k);
        near.then(|| b.contact(i as usize, j as usize).map(|c| ([i, j], c)))?
    });
    let bonds = springs
        .bonds
        .iter()
        .filter(|([i, j], _)| wanted(*i) || wanted(*j))
        .copied();
    for (pair, k) in touching.chain(bonds) {
        for own in pair.map(|x| x as usize) {
            if let Some(r) = b.spring_rows(own, pair, &k) {
                b.add(&mut rows[own], own, r);
            }
        }
    }
    for &[w, i] in springs.wall_pairs.iter().filter(|p| wanted(p[1])) {
        if let Some(r) = b.wall_rows(w as usize, i as usize) {
            b.add(&mut rows[i as usize], i as usize, r);
        }
    }
    let lambda = (0..s.len())
        .into_par_iter()
        .filter(|&i| counted.is_none_or(|c| c[i]))
        .map(|i| b.lambda(i, &rows[i]))
        .reduce(|| 0.0, f64::max);
    dt_of(lambda)
}

/// [`critical_dt`] bounded by the rows `des` alone, from their own springs: `partners(i, f)`
/// calls `f` for every [`Partner`] of row i (the spheres and walls that may touch it, its
/// intact bonds). A DE's row sums hold its own springs only, so the figure is the one
/// [`critical_dt`] gives with only `des` counted (the same bits), at the cost of their
/// springs alone.
pub fn critical_dt_of(
    s: &Spheres,
    blocked: Option<&[u8]>,
    floors: &Floors,
    mats: &[Material],
    walls: &[Wall],
    des: &[u32],
    partners: impl Fn(u32, &mut dyn FnMut(Partner)),
) -> f64 {
    let b = Bodies {
        s,
        blocked: blocked.unwrap_or(&s.blocked),
        floors,
        mats,
        walls,
    };
    let lambda = des
        .iter()
        .map(|&i| {
            let own = i as usize;
            let mut acc = [0u64; 6];
            partners(i, &mut |p| {
                let r = match p {
                    Partner::Sphere(j) => b
                        .contact(own.min(j as usize), own.max(j as usize))
                        .and_then(|k| b.spring_rows(own, [i.min(j), i.max(j)], &k)),
                    Partner::Wall(w) => b.wall_rows(w as usize, own),
                    Partner::Bond(pair, k) => b.spring_rows(own, pair, &k),
                };
                if let Some(r) = r {
                    b.add(&mut acc, own, r);
                }
            });
            b.lambda(own, &acc)
        })
        .fold(0.0, f64::max);
    dt_of(lambda)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::contact::FrictMat;
    use crate::scene::Scene;

    fn floors(sc: &Scene) -> Floors {
        Floors::new(&sc.spheres, None, &sc.walls, &sc.materials, &[])
    }

    fn spheres_only(pairs: &[[u32; 2]]) -> Springs<'_> {
        Springs {
            pairs,
            free: &|_| true,
            wall_pairs: &[],
            walls: &[],
            bonds: &[],
        }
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
            &spheres_only(&[[0, 1]]),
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
            &spheres_only(&pairs),
        );
        let mut shuffled: Vec<[u32; 2]> = pairs.iter().rev().map(|&[i, j]| [j, i]).collect();
        shuffled.rotate_left(17);
        let b = critical_dt(
            &sc.spheres,
            None,
            None,
            &floors(&sc),
            &sc.materials,
            &spheres_only(&shuffled),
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
            &spheres_only(&pairs),
        );
        assert!(
            c >= a
                && a < critical_dt(
                    &sc.spheres,
                    None,
                    None,
                    &floors(&sc),
                    &sc.materials,
                    &spheres_only(&[])
                )
        );
        // the figure of all rows is the smallest of the figures of each row alone, bit for
        // bit (the springs of the other rows, skipped, change no counted row)
        let alone = (0..40)
            .map(|k| {
                let one: Vec<bool> = (0..40).map(|i| i == k).collect();
                critical_dt(
                    &sc.spheres,
                    None,
                    Some(&one),
                    &floors(&sc),
                    &sc.materials,
                    &spheres_only(&pairs),
                )
            })
            .fold(f64::INFINITY, f64::min);
        assert_eq!(alone.to_bits(), a.to_bits());
    }

    #[test]
    fn a_wall_in_contact_adds_its_spring_to_the_row() {
        // DE 0 sits on a stiffer wall, DE 1 (all DOFs blocked) presses on it from above;
        // rotations of 0 blocked, no shear stiffness: its vertical DOF is one mass between two
        // springs, exact limit 2/√((kn_wall + kn_pair)/m), above its floor (the stiffest
        // single contact)
        let mut sc = Scene::default();
        let mat = |name: &str, young| FrictMat {
            name: name.into(),
            young,
            poisson: 0.0,
            friction_angle: 0.5,
            density: 2600.0,
        };
        let m = sc.add_material(mat("a", 1e7));
        let hard = sc.add_material(mat("wall", 1e8));
        let r = 0.01;
        sc.add_sphere(0, [0.0, 0.0, r - 1e-4], r, m);
        sc.add_sphere(1, [0.0, 0.0, 3.0 * r - 3e-4], r, m);
        sc.spheres.blocked = vec![0b111_000, 0b111_111];
        sc.walls.push(Wall {
            id: 2,
            axis: 2,
            sense: 1,
            position: 0.0,
            velocity: 0.0,
            material: hard,
        });
        let springs = Springs {
            pairs: &[[0, 1]],
            free: &|_| true,
            wall_pairs: &[[0, 0]],
            walls: &sc.walls,
            bonds: &[],
        };
        let dt = critical_dt(&sc.spheres, None, None, &floors(&sc), &sc.materials, &springs);
        let (kw, _, _) = pair_contact(&sc.materials[hard as usize], r, &sc.materials[m as usize], r);
        let kn = 1e7 * r;
        let exact = 2.0 / ((kw + kn) / sc.spheres.mass[0]).sqrt();
        let below = (exact - dt) / exact;
        assert!(
            (0.0..=2f64.powi(-33) + 4.0 * f64::EPSILON).contains(&below),
            "{dt} vs {exact}: {below:e}"
        );
        let no_wall = Springs {
            wall_pairs: &[],
            ..springs
        };
        let without = critical_dt(&sc.spheres, None, None, &floors(&sc), &sc.materials, &no_wall);
        assert!(without > dt * 1.05, "{without} vs {dt}");
    }
}
