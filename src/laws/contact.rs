//! Frictional elastic contact of YADE: `Ig2_Sphere_Sphere_ScGeom` / `Ig2_Wall_Sphere_ScGeom`
//! geometry, `Ip2_FrictMat_FrictMat_FrictPhys` stiffnesses, `Law2_ScGeom_FrictPhys_CundallStrack`
//! forces (Cundall & Strack 1979; YADE sources pkg/dem/ScGeom.cpp, Ip2_FrictMat_FrictMat_FrictPhys.cpp,
//! ElasticContactLaw.cpp), reproduced operation for operation so that the same scene follows
//! the same trajectories in both codes.
//!
//! For bodies 1, 2 with centres x1, x2, radii R1, R2 (a wall's "radius" is the sphere's):
//! - normal n = (x2 − x1)/|x2 − x1|, penetration u_N = R1 + R2 − |x2 − x1| [m];
//! - kn = 2·E1·R1·E2·R2/(E1·R1 + E2·R2), ks = 2·E1·R1·ν1·E2·R2·ν2/(E1·R1·ν1 + E2·R2·ν2) [N/m],
//!   tan φ = tan(min(φ1, φ2)) — fixed when the contact is created;
//! - F_N = kn·max(u_N, 0)·n [N];
//! - the shear force is carried along with the contact plane (rotation by n_old × n and by the
//!   mean spin about n over the step; like YADE, not re-projected on the plane), then
//!   decremented by ks·Δu_s, Δu_s = dt × the tangential part of
//!   α·(v2 − v1) − R2·ω2 × n − R1·ω1 × n with α = (R1 + R2)/(R1 + R2 − u_N) (YADE's
//!   "avoidGranularRatcheting" incident velocity, McNamara et al. 2008);
//! - Coulomb cap |F_S| ≤ tan φ·|F_N|, the slip dissipating ((F_trial − F_S)/ks)·F_S [J];
//! - body 1 receives f = −F_N − F_S and torque (R1 − u_N/2)·n × f, body 2 receives −f and
//!   torque (R2 − u_N/2)·n × f.
//! A contact is created when |x2 − x1| ≤ R1 + R2 and erased (history dropped) when u_N < 0.

use crate::core::lanes::Real;
use crate::core::vec3::{add, cross, dot, norm2, scale, select, sub};

/// YADE `FrictMat`: elastic-frictional material of the Cundall–Strack contact law.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrictMat {
    /// Name, for messages and the YADE bridge.
    pub name: String,
    /// Young's modulus giving kn = 2·Ea·Ra·Eb·Rb/(Ea·Ra + Eb·Rb) [Pa].
    pub young: f64,
    /// Ratio ks/kn of the contact (YADE's `poisson`, not the Poisson ratio of the solid) [-].
    pub poisson: f64,
    /// Friction angle; a contact uses the smaller of its two materials' [rad].
    pub friction_angle: f64,
    /// Density, used when masses are derived from radii [kg/m³].
    pub density: f64,
}

/// History of one contact (YADE's ScGeom + FrictPhys state); of `W` contacts side by side for
/// `T` = [`crate::core::lanes::F8`].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactHistory<T: Real = f64> {
    /// Whether the contact exists (geometry and physics created).
    pub active: T::Mask,
    /// Normal at the previous evaluation [-].
    pub normal: [T; 3],
    /// Shear force [N].
    pub shear: [T; 3],
    /// Normal stiffness [N/m].
    pub kn: T,
    /// Shear stiffness [N/m].
    pub ks: T,
    /// tan of the friction angle [-].
    pub tan_phi: T,
}

/// What one contact contributes this step: force `f` on body 1 (−f on body 2), c = n × f,
/// and the lever arms giving torques a1·c on body 1 and a2·c on body 2.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairForce<T: Real = f64> {
    /// Force on body 1 [N].
    pub f: [T; 3],
    /// n × f [N].
    pub c: [T; 3],
    /// Lever arm of body 1 [m].
    pub a1: T,
    /// Lever arm of body 2 [m].
    pub a2: T,
}

/// Energy terms of one evaluation [J].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactEnergy<T: Real = f64> {
    /// ½(|F_N|²/kn + |F_S|²/ks).
    pub elastic: T,
    /// Energy dissipated by Coulomb slip during this step.
    pub friction: T,
}

impl std::ops::AddAssign for ContactEnergy {
    fn add_assign(&mut self, o: Self) {
        self.elastic += o.elastic;
        self.friction += o.friction;
    }
}

/// Contact stiffnesses and friction of a pair of FrictMat bodies with radii r1, r2
/// (Ip2_FrictMat_FrictMat_FrictPhys).
pub fn frict_phys(m1: &FrictMat, r1: f64, m2: &FrictMat, r2: f64) -> (f64, f64, f64) {
    let (ea, eb, va, vb) = (m1.young, m2.young, m1.poisson, m2.poisson);
    let kn = 2.0 * ea * r1 * eb * r2 / (ea * r1 + eb * r2);
    let ks_den = ea * r1 * va + eb * r2 * vb;
    let ks = if ks_den > 0.0 {
        2.0 * ea * r1 * va * eb * r2 * vb / ks_den
    } else {
        0.0
    };
    (kn, ks, m1.friction_angle.min(m2.friction_angle).tan())
}

/// Kinematics of the two bodies of a pair.
#[derive(Debug, Clone, Copy)]
pub struct Bodies<T: Real = f64> {
    /// Velocity of body 1 [m/s].
    pub v1: [T; 3],
    /// Angular velocity of body 1 [rad/s].
    pub w1: [T; 3],
    /// Velocity of body 2 [m/s].
    pub v2: [T; 3],
    /// Angular velocity of body 2 [rad/s].
    pub w2: [T; 3],
}

/// YADE's ScGeom shear kinematics (`ScGeom::precompute`, `getIncidentVel`, `rotate`): carries
/// the shear force `shear` of the previous step along with the contact plane (by n_old × n and
/// the mean spin about n_old) and decrements it by ks·Δu_s; updates `normal` to `n`. `alpha`
/// is YADE's (R1 + R2)/(R1 + R2 − u_N), computed by the caller (the laws need it too). Shared
/// by every law on sphere pairs so that all follow the same kinematics. Returns the trial force
/// and the previous force carried into the new plane (what [`cap_shear`] books the slip
/// from).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn shear_trial<T: Real>(
    n: [T; 3],
    alpha: T,
    r1: T,
    r2: T,
    b: &Bodies<T>,
    normal: &mut [T; 3],
    shear: [T; 3],
    ks: T,
    is_new: T::Mask,
    dt: f64,
) -> [[T; 3]; 2] {
    let zero = [T::splat(0.0); 3];
    let mut orth = cross(*normal, n);
    let angle = T::splat(dt * 0.5) * dot(*normal, add(b.w1, b.w2));
    let mut twist = scale(*normal, angle);
    if T::any(is_new) {
        orth = select(is_new, zero, orth);
        twist = select(is_new, zero, twist);
    }
    *normal = n;
    // getIncidentVel with avoidGranularRatcheting: translations scaled by
    // α = (R1 + R2)/(R1 + R2 − u_N), rotations with the full radii as lever arms
    let mut relv = sub(
        add(scale(sub(b.v2, b.v1), alpha), cross(b.w2, scale(n, -r2))),
        cross(b.w1, scale(n, r1)),
    );
    relv = sub(relv, scale(n, dot(n, relv)));
    let shear_inc = scale(relv, T::splat(dt));
    let mut fs = shear;
    fs = sub(fs, cross(fs, orth));
    fs = sub(fs, cross(fs, twist));
    [sub(fs, scale(shear_inc, ks)), fs]
}

/// Caps the trial shear force `fs` = F_prev − ks·Δu (`prev`: F_prev) at `max_fs2` = |F_S|max²
/// (YADE's order of operations); returns the capped force, the energy dissipated by the slip
/// and where it was capped. The dissipation is the trapezoidal work of the spring's force
/// over the step, ½·(F_prev + F_S)·Δu, less the change of its stored energy,
/// (|F_S|² − |F_prev|²)/(2·ks): (F_trial − F_S)·(F_prev + F_S)/(2·ks) [J], so that a contact
/// sliding steadily books no switching energy (`crate::state::energy`).
#[inline(always)]
pub fn cap_shear<T: Real>(fs: [T; 3], prev: [T; 3], max_fs2: T, ks: T) -> ([T; 3], T, T::Mask) {
    let zero = T::splat(0.0);
    let fs2 = norm2(fs);
    let over = fs2.gt(max_fs2);
    if !T::any(over) {
        return (fs, zero, over);
    }
    let ratio = max_fs2.sqrt() / fs2.sqrt();
    let capped = scale(fs, ratio);
    let d = T::select(
        ks.gt(zero),
        dot(sub(fs, capped), add(prev, capped)) / (T::splat(2.0) * ks),
        zero,
    );
    (
        select(over, capped, fs),
        T::select(over, d.max(zero), zero),
        over,
    )
}

/// Cundall–Strack law on a contact of normal `n` (unit, from 1 to 2), penetration `un` ≥ 0,
/// radii `r1`, `r2`; `is_new` marks the first evaluation. Updates the normal and shear force
/// of `h` and returns the pair force and the energy terms (the elastic one only if `energy`).
/// On one contact (`T` = f64) or on `W` side by side (`T` = [`crate::core::lanes::F8`] or
/// AVX registers): the same operations lane by lane, so the same bits.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn cundall_strack<T: Real>(
    n: [T; 3],
    un: T,
    r1: T,
    r2: T,
    b: &Bodies<T>,
    h: &mut ContactHistory<T>,
    is_new: T::Mask,
    dt: f64,
    energy: bool,
) -> (PairForce<T>, ContactEnergy<T>) {
    let (zero, half) = (T::splat(0.0), T::splat(0.5));
    let alpha = (r1 + r2) / (r1 + r2 - un);
    let [fs, prev] = shear_trial(
        n,
        alpha,
        r1,
        r2,
        b,
        &mut h.normal,
        h.shear,
        h.ks,
        is_new,
        dt,
    );
    // Law2_ScGeom_FrictPhys_CundallStrack
    let fnv = scale(n, h.kn * un.max(zero));
    // the shear spring the bodies feel: shear_trial scales the relative displacement by
    // α = (R1 + R2)/(R1 + R2 − u_N)
    let ks_felt = h.ks * (r1 + r2) / (r1 + r2 - un);
    let (fs, friction, _) = cap_shear(fs, prev, norm2(fnv) * (h.tan_phi * h.tan_phi), ks_felt);
    h.shear = fs;
    let elastic = if energy {
        half * (T::select(h.kn.gt(zero), norm2(fnv) / h.kn, zero)
            + T::select(ks_felt.gt(zero), norm2(fs) / ks_felt, zero))
    } else {
        zero
    };
    let f = scale(add(fnv, fs), T::splat(-1.0));
    (
        PairForce {
            f,
            c: cross(n, f),
            a1: r1 - half * un,
            a2: r2 - half * un,
        },
        ContactEnergy { elastic, friction },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(young: f64, poisson: f64, phi: f64) -> FrictMat {
        FrictMat {
            name: "m".into(),
            young,
            poisson,
            friction_angle: phi,
            density: 1000.0,
        }
    }

    #[test]
    fn stiffness_is_the_harmonic_mean_of_e_r() {
        let (kn, ks, t) = frict_phys(&mat(1e7, 0.3, 0.5), 0.01, &mat(2e7, 0.2, 0.4), 0.02);
        let (a, b) = (1e7 * 0.01, 2e7 * 0.02);
        assert!((kn - 2.0 * a * b / (a + b)).abs() < 1e-9 * kn);
        let (a, b) = (a * 0.3, b * 0.2);
        assert!((ks - 2.0 * a * b / (a + b)).abs() < 1e-9 * ks);
        assert_eq!(t, 0.4f64.tan());
    }

    #[test]
    fn normal_force_is_kn_times_overlap_and_torque_free() {
        let mut h = ContactHistory {
            active: true,
            kn: 1e5,
            ks: 3e4,
            tan_phi: 0.5,
            ..Default::default()
        };
        let b = Bodies {
            v1: [0.0; 3],
            w1: [0.0; 3],
            v2: [0.0; 3],
            w2: [0.0; 3],
        };
        let (pf, e) = cundall_strack(
            [0.0, 0.0, 1.0],
            1e-4,
            0.01,
            0.01,
            &b,
            &mut h,
            true,
            1e-5,
            true,
        );
        assert_eq!(pf.f, [0.0, 0.0, -10.0]);
        assert_eq!(pf.c, [0.0; 3]);
        assert!((e.elastic - 0.5 * 1e5 * 1e-8).abs() < 1e-15);
    }

    #[test]
    fn shear_grows_by_ks_du_then_caps_at_coulomb_and_dissipates() {
        let (kn, ks, mu) = (1e5, 4e4, 0.5);
        let mut h = ContactHistory {
            active: true,
            kn,
            ks,
            tan_phi: mu,
            ..Default::default()
        };
        let n = [0.0, 0.0, 1.0];
        let un = 1e-4; // F_N = 10 N, cap 5 N
        let dt = 1e-4;
        let b = Bodies {
            v1: [0.0; 3],
            w1: [0.0; 3],
            v2: [1.0, 0.0, 0.0],
            w2: [0.0; 3],
        };
        let (pf, e) = cundall_strack(n, un, 0.01, 0.01, &b, &mut h, true, dt, true);
        // Δu_s = α·1e-4 m with α = 0.02/(0.02 − 1e-4) → |F_S| = 4α N < 5 N, against the motion
        // of body 2 (on body 2: −x)
        let alpha = 0.02 / (0.02 - un);
        assert!((h.shear[0] + 4.0 * alpha).abs() < 1e-12);
        assert!((pf.f[0] - 4.0 * alpha).abs() < 1e-12 && e.friction == 0.0);
        let (_, e) = cundall_strack(n, un, 0.01, 0.01, &b, &mut h, false, dt, true);
        assert!((h.shear[0] + 5.0).abs() < 1e-12, "capped at mu F_N");
        // trial 8α N from 4α N, capped at 5 N: slip (8α − 5)/(α·ks) (the displacement the force
        // works on: the shear kinematics counts it α times) under the mean force (4α + 5)/2
        let slip = (8.0 * alpha - 5.0) / (alpha * ks);
        assert!((e.friction - slip * 0.5 * (4.0 * alpha + 5.0)).abs() < 1e-15);
    }

    #[test]
    fn shear_force_follows_a_rigid_rotation_of_the_pair() {
        // A pair rotating rigidly: the shear force must turn with the normal, not grow.
        let (kn, ks) = (1e5, 4e4);
        let mut h = ContactHistory {
            active: true,
            kn,
            ks,
            tan_phi: 10.0,
            normal: [1.0, 0.0, 0.0],
            shear: [0.0, 2.0, 0.0],
        };
        let th: f64 = 1e-3;
        let n = [th.cos(), th.sin(), 0.0];
        let b = Bodies {
            v1: [0.0; 3],
            w1: [0.0; 3],
            v2: [0.0; 3],
            w2: [0.0; 3],
        };
        cundall_strack(n, 1e-4, 0.01, 0.01, &b, &mut h, false, 1e-5, true);
        // first-order rotation (YADE's): stays in the new plane and keeps its norm to O(θ²)
        assert!(dot(h.shear, n).abs() < 1e-8);
        assert!((norm2(h.shear).sqrt() - 2.0).abs() < 2.0 * th * th);
        assert!(
            (h.shear[0] + 2.0 * th).abs() < 1e-8,
            "turned with the normal"
        );
    }
}
