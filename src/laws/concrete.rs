//! Cohesive concrete links of Hentz, Daudeville & Donzé (J. Eng. Mech. 130(6), 2004) as used in
//! EUROPLEXUS (the DE/FE paper §3, eqs. 1–2; docs/ARCHITECTURE.md §7). Compression positive for Fn [N].
//!
//! A link joins DEs a, b whose centres were at D_init ≤ γ_int·(Ra + Rb) at t = 0; S_int =
//! π·min(Ra, Rb)² [m²] (the choice of YADE's CPM and JCFpm: the cross-section of the smaller
//! sphere, so that a link is never stiffer than the smaller DE can carry).
//! - Stiffnesses (micro–macro, eq. 1): Kn = E·S_int/D_init·(1 + α)/(β·(1 + ν) + γ·(1 − α·ν)),
//!   Ks = Kn·(1 − α·ν)/(1 + ν) [N/m]; Ks ≥ 0 needs ν < 1/α.
//! - Normal force: Fn = Kn·(D0 − D), D0 = D_init until softening. In tension the force is
//!   bounded by the softening branch Fn_soft = (Kn/ζ)·(D − Dmax), Dmax = D_init + (1 + ζ)·S_int·T/Kn
//!   (it starts at f2 = S_int·T + Fn = 0, Fn = −S_int·T): Fn = max(Kn·(D0 − D), Fn_soft). On the
//!   branch D0 moves to D + Fn/Kn, so unloading and reloading follow slope Kn and leave the
//!   permanent deformation D0 − D_init. D ≥ Dmax breaks the link; ζ = 0 breaks it at the peak.
//!   Compression is linear elastic (the compressive strength comes from the shear criterion).
//! - Shear: YADE's incremental shear kinematics ([`super::contact::shear_trial`]), capped by
//!   Mohr–Coulomb f1 = |Fs| − tan Φi·Fn − S_int·C0 ≤ 0 (cap 0 when S_int·C0 + tan Φi·Fn < 0).
//!   Reaching it makes the link slide without breaking (non-associated flow), dissipating the
//!   slip work.
//! - Energy: elastic ½Fn²/Kn + ½|Fs|²/(α·Ks), α = (Ra + Rb)/D (the shear kinematics scales the
//!   relative displacement by α, so the DEs feel a shear spring α·Ks, and the slip work is
//!   counted with α·Ks too); fracture: the plastic work |Fn|·ΔD0 along the softening branch
//!   (trapezoidal) plus what the link still stores when it breaks. Breaking one
//!   link in pure tension thus dissipates the area under its law, ½·S_int·T·(Dmax − D_init).
//! - After rupture, and for pairs that were never linked, the pair is a frictional contact
//!   (Cundall–Strack, friction angle Φc) while D < Ra + Rb.
//!
//! What the paper leaves open and the choices made here: S_int (above); whether Mohr–Coulomb
//! breaks a link (no: it slides, as the paper says); the rupture mode logged (shear if the link
//! was sliding when it broke, else tension); the contact stiffness after rupture (the same
//! micro–macro Kn, Ks with D_init = Ra + Rb); torques (forces act at the point between the DEs
//! that ScGeom uses, no rolling resistance, as in the original model).

use super::contact::{cap_shear, shear_trial, Bodies, FrictMat, PairForce};
use crate::core::lanes::Real;
use crate::core::vec3::{add, cross, norm2, scale, select};

/// Cohesive concrete (Hentz et al. 2004, see this module): DEs of this material
/// within `interaction_range`·(Ra + Rb) of each other at t = 0 are joined by cohesive links.
/// Names follow YADE's JCFpmMat where it has one.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConcreteMat {
    /// Name, for messages.
    pub name: String,
    /// Macroscopic Young's modulus E [Pa].
    pub young: f64,
    /// Macroscopic Poisson ratio ν; must stay below 1/α [-].
    pub poisson: f64,
    /// Density [kg/m³].
    pub density: f64,
    /// Micro–macro coefficient α of the packing [-].
    pub alpha: f64,
    /// Micro–macro coefficient β of the packing [-].
    pub beta: f64,
    /// Micro–macro coefficient γ of the packing [-].
    pub gamma: f64,
    /// Local tensile strength T [Pa].
    pub tensile_strength: f64,
    /// Local cohesion C0 [Pa].
    pub cohesion: f64,
    /// Internal friction angle Φi of the Mohr–Coulomb criterion [rad].
    pub friction_angle: f64,
    /// Softening factor ζ ≥ 0 (0: brittle) [-].
    pub softening: f64,
    /// Friction angle Φc of contacts after rupture and of new contacts [rad].
    pub residual_friction_angle: f64,
    /// Interaction-range factor γ_int ≥ 1 for the links made at t = 0 [-].
    pub interaction_range: f64,
}

impl ConcreteMat {
    /// An ordinary concrete of the tests and check scenes, named "concrete": E 30 GPa, ν 0.2,
    /// ρ 2 400 kg/m³, α 3, β = γ = 1, T 3 MPa, C0 10 MPa, Φi = Φc = 0.5 rad, ζ 1, with the
    /// interaction range `interaction_range`.
    pub fn ordinary(interaction_range: f64) -> ConcreteMat {
        ConcreteMat {
            name: "concrete".into(),
            young: 30e9,
            poisson: 0.2,
            density: 2400.0,
            alpha: 3.0,
            beta: 1.0,
            gamma: 1.0,
            tensile_strength: 3e6,
            cohesion: 10e6,
            friction_angle: 0.5,
            softening: 1.0,
            residual_friction_angle: 0.5,
            interaction_range,
        }
    }

    /// Micro–macro stiffnesses (Kn, Ks) [N/m] of a link of section `s_int` [m²] and length
    /// `d_init` [m]: Kn = E·S/D·(1 + α)/(β(1 + ν) + γ(1 − αν)), Ks = Kn·(1 − αν)/(1 + ν).
    pub fn stiffness(&self, s_int: f64, d_init: f64) -> (f64, f64) {
        let (a, nu) = (self.alpha, self.poisson);
        let kn = self.young * s_int / d_init * (1.0 + a)
            / (self.beta * (1.0 + nu) + self.gamma * (1.0 - a * nu));
        (kn, kn * (1.0 - a * nu) / (1.0 + nu))
    }

    /// The FrictMat this concrete behaves as against non-concrete bodies: young E,
    /// ks/kn = (1 − αν)/(1 + ν), friction angle Φc.
    pub fn as_frict(&self) -> FrictMat {
        FrictMat {
            name: self.name.clone(),
            young: self.young,
            poisson: (1.0 - self.alpha * self.poisson) / (1.0 + self.poisson),
            friction_angle: self.residual_friction_angle,
            density: self.density,
        }
    }
}

/// Constants of one link (of `W` links side by side for `T` = [`crate::core::lanes::F8`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkParams<T: Real = f64> {
    /// Normal stiffness Kn [N/m].
    pub kn: T,
    /// Shear stiffness Ks [N/m].
    pub ks: T,
    /// Centre distance at creation D_init [m].
    pub d_init: T,
    /// Tensile force limit S_int·T [N].
    pub tension: T,
    /// Cohesive shear force S_int·C0 [N].
    pub cohesion: T,
}

/// Constants of the material pair: tan Φi and ζ.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkLaw<T: Real = f64> {
    /// tan of the internal friction angle Φi [-].
    pub tan_phi_i: T,
    /// Softening factor ζ ≥ 0 [-].
    pub zeta: T,
}

/// History of one link.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinkState<T: Real = f64> {
    /// Elastic reference distance D0 (D_init plus the permanent deformation) [m].
    pub d0: T,
    /// Normal force at the last evaluation (compression positive) [N].
    pub fn_last: T,
    /// Shear force [N].
    pub shear: [T; 3],
    /// Normal at the previous evaluation [-].
    pub normal: [T; 3],
    /// On the Mohr–Coulomb cap at the last evaluation.
    pub sliding: T::Mask,
    /// Broken (the pair is then a frictional contact).
    pub broken: T::Mask,
    /// Evaluated at least once (the shear kinematics needs the previous normal).
    pub started: T::Mask,
}

impl LinkState {
    /// A fresh link of the given constants.
    pub fn new(p: &LinkParams) -> Self {
        LinkState {
            d0: p.d_init,
            ..Default::default()
        }
    }

    /// Energy the link stores (as of its last evaluation) [J]: ½Fn²/Kn + ½|Fs|²/(α·Ks). The
    /// shear kinematics ([`super::contact::shear_trial`], YADE's avoidGranularRatcheting)
    /// increments Fs by Ks·α per unit of the relative displacement the force works on, with
    /// α = (Ra + Rb)/D (exactly so for translations, and for rotations of equal spheres), so
    /// the shear spring the DEs feel has stiffness α·Ks; `alpha` is that factor.
    pub fn stored(&self, p: &LinkParams, alpha: f64) -> f64 {
        stored(self, p, alpha)
    }
}

/// [`LinkState::stored`] on any [`Real`].
#[inline(always)]
fn stored<T: Real>(s: &LinkState<T>, p: &LinkParams<T>, alpha: T) -> T {
    let (zero, half) = (T::splat(0.0), T::splat(0.5));
    let ks = alpha * p.ks;
    half * s.fn_last * s.fn_last / p.kn + T::select(ks.gt(zero), half * norm2(s.shear) / ks, zero)
}

/// How a link broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Rupture {
    /// Past Dmax without sliding.
    Tension,
    /// Past Dmax while sliding on the Mohr–Coulomb cap.
    Shear,
}

/// Energy terms of one link evaluation [J].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinkEnergy<T: Real = f64> {
    /// Stored: ½Fn²/Kn + ½|Fs|²/Ks.
    pub elastic: T,
    /// Dissipated by softening and rupture during this step.
    pub fracture: T,
    /// Dissipated by Mohr–Coulomb sliding during this step.
    pub friction: T,
}

impl std::ops::AddAssign for LinkEnergy {
    fn add_assign(&mut self, o: Self) {
        self.elastic += o.elastic;
        self.fracture += o.fracture;
        self.friction += o.friction;
    }
}

/// Tension limit of the link: the largest distance Dmax = D_init + (1 + ζ)·S_int·T/Kn [m].
#[inline(always)]
pub fn d_max<T: Real>(p: &LinkParams<T>, law: &LinkLaw<T>) -> T {
    p.d_init + (T::splat(1.0) + law.zeta) * p.tension / p.kn
}

/// What the tension branch of a link needs from its constants, computed once (divisions are
/// the costliest operations of the law): Dmax ([`d_max`]) and the softening slope Kn/ζ [N/m]
/// (infinite or NaN for ζ = 0, where no softening branch exists).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TensionLimits<T: Real = f64> {
    /// Dmax [m].
    pub d_max: T,
    /// Kn/ζ [N/m].
    pub soft_slope: T,
}

impl<T: Real> TensionLimits<T> {
    /// The limits of a link of constants `p`, `law`.
    #[inline(always)]
    pub fn of(p: &LinkParams<T>, law: &LinkLaw<T>) -> Self {
        TensionLimits {
            d_max: d_max(p, law),
            soft_slope: p.kn / law.zeta,
        }
    }
}

/// Evaluates an intact link of normal `n` (unit, from 1 to 2) at centre distance `d`; radii
/// `r1`, `r2`. Returns the pair force, the energy terms (the elastic one only if `energy`) and
/// the rupture if it broke now (the force is then zero and what the link stored is counted as
/// fracture energy).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn cohesive_link(
    n: [f64; 3],
    d: f64,
    r1: f64,
    r2: f64,
    b: &Bodies,
    p: &LinkParams,
    law: &LinkLaw,
    s: &mut LinkState,
    dt: f64,
    energy: bool,
) -> (PairForce, LinkEnergy, Option<Rupture>) {
    let sliding = s.sliding;
    let lim = TensionLimits::of(p, law);
    let (pf, e, broke) = cohesive_links(n, d, r1, r2, b, p, law, &lim, s, dt, energy);
    let rupture = broke.then_some(if sliding {
        Rupture::Shear
    } else {
        Rupture::Tension
    });
    (pf, e, rupture)
}

/// [`cohesive_link`] on one link (`T` = f64) or on `W` links side by side (`T` =
/// [`crate::core::lanes::F8`], the links' lanes all intact), `lim` = [`TensionLimits::of`]`(p, law)`:
/// the same operations, lane by lane, so the same bits. Returns where a link broke now (its mode: Shear where `s.sliding` was set
/// before the call, else Tension).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn cohesive_links<T: Real>(
    n: [T; 3],
    d: T,
    r1: T,
    r2: T,
    b: &Bodies<T>,
    p: &LinkParams<T>,
    law: &LinkLaw<T>,
    lim: &TensionLimits<T>,
    s: &mut LinkState<T>,
    dt: f64,
    energy: bool,
) -> (PairForce<T>, LinkEnergy<T>, T::Mask) {
    let (zero, half) = (T::splat(0.0), T::splat(0.5));
    let mut e = LinkEnergy::<T>::default();
    // the shear spring the DEs feel is α·Ks (see LinkState::stored)
    let alpha = (r1 + r2) / d;
    let mut fnorm = p.kn * (s.d0 - d);
    let tension = fnorm.lt(zero);
    let mut broken_now = T::mask(false);
    let before = *s;
    if T::any(tension) {
        let dmax = lim.d_max;
        let softens = law.zeta.gt(zero);
        broken_now = tension & T::select_mask(softens, d.ge(dmax), (-fnorm).gt(p.tension));
        let soft = lim.soft_slope * (d - dmax);
        // On the softening branch, where Fn = Kn·(D0 − Dmax)/(1 + ζ) is linear in D0: the
        // plastic work −∫Fn·dD0 is exactly the trapezoid.
        let on_branch = tension & softens & !broken_now & soft.gt(fnorm);
        if T::any(on_branch) {
            let d0_new = d + soft / p.kn;
            let f_old = p.kn * (s.d0 - dmax) / (T::splat(1.0) + law.zeta);
            let work = T::splat(-0.5) * (f_old + soft) * (d0_new - s.d0);
            e.fracture = T::select(on_branch, work, zero);
            s.d0 = T::select(on_branch, d0_new, s.d0);
            fnorm = T::select(on_branch, soft, fnorm);
        }
    }
    let un = r1 + r2 - d;
    let [fs, prev] = shear_trial(
        n,
        alpha,
        r1,
        r2,
        b,
        &mut s.normal,
        s.shear,
        p.ks,
        !s.started,
        dt,
    );
    s.started = T::mask(true);
    let cap = (p.cohesion + law.tan_phi_i * fnorm).max(zero);
    let (fs, slip, sliding) = cap_shear(fs, prev, cap * cap, alpha * p.ks);
    s.shear = fs;
    s.sliding = sliding;
    s.fn_last = fnorm;
    e.friction = slip;
    if energy {
        e.elastic = stored(s, p, alpha);
    }
    let f = scale(add(scale(n, fnorm), fs), T::splat(-1.0));
    let mut pf = PairForce {
        f,
        c: cross(n, f),
        a1: r1 - half * un,
        a2: r2 - half * un,
    };
    if T::any(broken_now) {
        // a broken link carries nothing from now on and releases what it stored (α of now,
        // within (D − D_last)/D of the last evaluation's)
        let bn = broken_now;
        let zero3 = [zero; 3];
        e = LinkEnergy {
            elastic: T::select(bn, zero, e.elastic),
            fracture: T::select(bn, stored(&before, p, alpha), e.fracture),
            friction: T::select(bn, zero, e.friction),
        };
        *s = LinkState {
            d0: s.d0,
            fn_last: T::select(bn, zero, s.fn_last),
            shear: select(bn, zero3, s.shear),
            normal: select(bn, before.normal, s.normal),
            sliding: T::select_mask(bn, before.sliding, s.sliding),
            broken: s.broken | bn,
            started: T::select_mask(bn, before.started, s.started),
        };
        pf = PairForce {
            f: select(bn, zero3, pf.f),
            c: select(bn, zero3, pf.c),
            a1: T::select(bn, zero, pf.a1),
            a2: T::select(bn, zero, pf.a2),
        };
    }
    (pf, e, broken_now)
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.01;
    const STILL: Bodies = Bodies {
        v1: [0.0; 3],
        w1: [0.0; 3],
        v2: [0.0; 3],
        w2: [0.0; 3],
    };

    fn link() -> (LinkParams, LinkLaw) {
        let p = LinkParams {
            kn: 1e6,
            ks: 3e5,
            d_init: 2.0 * R,
            tension: 100.0,
            cohesion: 300.0,
        };
        (
            p,
            LinkLaw {
                tan_phi_i: 0.5,
                zeta: 2.0,
            },
        )
    }

    /// Normal force (compression positive) at distance d, advancing the state.
    fn fn_at(
        d: f64,
        p: &LinkParams,
        law: &LinkLaw,
        s: &mut LinkState,
    ) -> (f64, LinkEnergy, Option<Rupture>) {
        let (pf, e, r) = cohesive_link([1.0, 0.0, 0.0], d, R, R, &STILL, p, law, s, 1e-6, true);
        (-pf.f[0], e, r)
    }

    #[test]
    fn elastic_in_compression_and_tension() {
        let (p, law) = link();
        let mut s = LinkState::new(&p);
        for du in [-5e-5, -1e-5, 0.0, 1e-5, 1e-4] {
            let (f, e, r) = fn_at(p.d_init + du, &p, &law, &mut s);
            assert!(r.is_none());
            assert!((f + p.kn * du).abs() < 1e-9, "Fn = −Kn·(D − D_init)");
            assert!((e.elastic - 0.5 * f * f / p.kn).abs() < 1e-15 && e.fracture == 0.0);
        }
        assert_eq!(s.d0, p.d_init, "no permanent deformation below the peak");
    }

    #[test]
    fn softening_unloading_reloading_rupture_and_dissipation() {
        let (p, law) = link();
        let dmax = d_max(&p, &law);
        let d_peak = p.d_init + p.tension / p.kn;
        assert!((dmax - (p.d_init + 3.0 * p.tension / p.kn)).abs() < 1e-15);
        let mut s = LinkState::new(&p);
        let mut dissipated = 0.0;
        // load to halfway down the softening branch
        let n = 2000;
        let d_mid = d_peak + 0.5 * (dmax - d_peak);
        for k in 0..=n {
            let d = p.d_init + (d_mid - p.d_init) * k as f64 / n as f64;
            let (f, e, r) = fn_at(d, &p, &law, &mut s);
            dissipated += e.fracture;
            assert!(r.is_none());
            let env = if d <= d_peak {
                -p.kn * (d - p.d_init)
            } else {
                p.kn / law.zeta * (d - dmax)
            };
            assert!(
                (f - env).abs() < 1e-9 * p.tension,
                "on the envelope at D = {d}: {f} vs {env}"
            );
        }
        let f_mid = -0.5 * p.tension;
        assert!((s.fn_last - f_mid).abs() < 1e-9);
        // unloading with slope Kn leaves the permanent deformation D0 − D_init
        let d0 = d_mid + f_mid / p.kn;
        assert!((s.d0 - d0).abs() < 1e-15 && d0 > p.d_init);
        let (f, e, _) = fn_at(d0 - 1e-5, &p, &law, &mut s);
        assert!(
            (f - p.kn * 1e-5).abs() < 1e-9,
            "compression on the unloading line"
        );
        assert_eq!(e.fracture, 0.0);
        // reloading follows the same line back to the branch, then softens on to Dmax
        let (f, _, _) = fn_at(d_mid - 0.1 * (d_mid - d0), &p, &law, &mut s);
        assert!((f - 0.9 * f_mid).abs() < 1e-9);
        for k in 0..=n {
            let d = d_mid + (dmax - d_mid) * k as f64 / n as f64 * (1.0 - 1e-12);
            let (_, e, r) = fn_at(d, &p, &law, &mut s);
            dissipated += e.fracture;
            assert!(r.is_none());
        }
        let (f, e, r) = fn_at(dmax + 1e-9, &p, &law, &mut s);
        dissipated += e.fracture;
        assert_eq!((f, r), (0.0, Some(Rupture::Tension)));
        assert!(s.broken);
        // the energy dissipated is the area under the law: ½·S_int·T·(Dmax − D_init)
        let area = 0.5 * p.tension * (dmax - p.d_init);
        assert!(
            (dissipated - area).abs() < 1e-9 * area,
            "{dissipated} vs {area}"
        );
    }

    #[test]
    fn a_link_with_its_force_constants_scaled_gives_scaled_forces_and_energies() {
        // the bridging weight of a link (crate::de::DeSystem::weigh): Kn, Ks and the tensile
        // and cohesive limits times w give w·F and w·energy along a path that slides, softens
        // and breaks
        let (p, law) = link();
        let w = 0.37;
        let q = LinkParams {
            kn: w * p.kn,
            ks: w * p.ks,
            tension: w * p.tension,
            cohesion: w * p.cohesion,
            ..p
        };
        let sliding = Bodies {
            v2: [0.0, 2.0, 0.0],
            ..STILL
        };
        let (mut a, mut b) = (LinkState::new(&p), LinkState::new(&q));
        let dmax = d_max(&p, &law);
        let (mut broke, mut slid) = (None, false);
        for k in 0..=3000 {
            let d = p.d_init + 1.2 * (dmax - p.d_init) * k as f64 / 3000.0;
            let n = [1.0, 0.0, 0.0];
            let (fa, ea, ra) = cohesive_link(n, d, R, R, &sliding, &p, &law, &mut a, 1e-6, true);
            let (fb, eb, rb) = cohesive_link(n, d, R, R, &sliding, &q, &law, &mut b, 1e-6, true);
            let close = |x: f64, y: f64, scale: f64| (w * x - y).abs() <= 1e-12 * scale;
            let f_scale = p.tension.max(p.cohesion);
            for c in 0..3 {
                assert!(close(fa.f[c], fb.f[c], f_scale), "step {k}: {:?} {:?}", fa.f, fb.f);
            }
            let e_scale = p.tension * (dmax - p.d_init);
            for (x, y) in [
                (ea.elastic, eb.elastic),
                (ea.fracture, eb.fracture),
                (ea.friction, eb.friction),
            ] {
                assert!(close(x, y, e_scale), "step {k}: {ea:?} {eb:?}");
            }
            assert_eq!(ra, rb, "step {k}");
            slid |= ea.friction > 0.0;
            if ra.is_some() {
                broke = ra;
                break;
            }
        }
        assert!(slid && broke.is_some(), "the path slides ({slid}) and breaks ({broke:?})");
    }

    #[test]
    fn brittle_link_breaks_at_the_peak_releasing_its_energy() {
        let (p, mut law) = link();
        law.zeta = 0.0;
        let mut s = LinkState::new(&p);
        let d_peak = p.d_init + p.tension / p.kn;
        let (f, _, r) = fn_at(d_peak * (1.0 - 1e-12), &p, &law, &mut s);
        assert!(r.is_none() && (f + p.tension).abs() < 1e-6);
        let (f, e, r) = fn_at(d_peak * (1.0 + 1e-9), &p, &law, &mut s);
        assert_eq!((f, r), (0.0, Some(Rupture::Tension)));
        let area = 0.5 * p.tension * p.tension / p.kn;
        assert!((e.fracture - area).abs() < 1e-6 * area);
    }

    #[test]
    fn mohr_coulomb_sliding_keeps_the_link() {
        let (p, law) = link();
        let mut s = LinkState::new(&p);
        // compressed by Fn = 200 N: cap = S·C0 + tan Φi·Fn = 300 + 100 = 400 N
        let d = p.d_init - 200.0 / p.kn;
        let b = Bodies {
            v2: [0.0, 1.0, 0.0],
            ..STILL
        };
        let dt = 1e-4; // Ks·Δu = 3e5·1e-4·α per step
        let mut slid = 0.0;
        for _ in 0..40 {
            let (pf, e, r) =
                cohesive_link([1.0, 0.0, 0.0], d, R, R, &b, &p, &law, &mut s, dt, true);
            assert!(r.is_none() && !s.broken);
            assert!(pf.f[1].abs() <= 400.0 + 1e-9);
            slid += e.friction;
        }
        assert!(
            s.sliding && (s.shear[1].abs() - 400.0).abs() < 1e-9,
            "{:?}",
            s.shear
        );
        assert!(slid > 0.0);
        // in tension the cap shrinks: Fn = −50 N → 300 − 25 = 275 N
        let (pf, _, r) = cohesive_link(
            [1.0, 0.0, 0.0],
            p.d_init + 50.0 / p.kn,
            R,
            R,
            &b,
            &p,
            &law,
            &mut s,
            dt,
            true,
        );
        assert!(r.is_none() && (pf.f[1].abs() - 275.0).abs() < 1e-9);
        // a sliding link that is pulled apart breaks in shear mode
        let (_, _, r) = cohesive_link(
            [1.0, 0.0, 0.0],
            d_max(&p, &law) + 1e-9,
            R,
            R,
            &b,
            &p,
            &law,
            &mut s,
            dt,
            true,
        );
        assert_eq!(r, Some(Rupture::Shear));
    }
}
