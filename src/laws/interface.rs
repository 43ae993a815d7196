//! Steel–concrete interface links (the EUROPLEXUS DE/FE paper §5; docs/ARCHITECTURE.md §7):
//! the EUROPLEXUS law after N. Dominguez (PhD thesis, ENS Cachan, 2005), as a pure pair
//! kernel. A link joins a steel DE and a concrete DE (either one body 1) whose centres were at
//! D_init ≤ range·(Rs + Rc) at t = 0. Compression is positive for Fn [N]; stresses are forces
//! over the link's share S of the bar surface.
//!
//! **Link area S [m²]** is the caller's: the lateral surface π·d_bar·L of a steel DE (L its
//! length along the bar) shared among that DE's interface links (ΣS = π·d_bar·L), so that a
//! uniform bond stress τ on every link gives τ·π·d_bar·L per steel DE, as the bond–slip laws
//! it is calibrated on assume. Below, k_n, k_t [Pa/m] are stiffnesses per unit area.
//!
//! **Normal** (along the centre-to-centre n): Fn = k_n·S·(D0 − D), D0 = D_init plus the
//! permanent deformation.
//! - Traction, elastic–brittle: −Fn > S·σ_t breaks the link (force zero, [`InterfaceRupture`]
//!   returned; the caller then treats the pair as a frictional contact).
//! - Compression, elastic–perfectly plastic: Fn ≤ S·σ_c; beyond, D0 moves to D + σ_c/k_n, so
//!   unloading (slope k_n·S) leaves the permanent shift D0 − D_init < 0.
//!
//! **Tangential**: an isotropic slip plasticity on the tangential force Ft [N] at the pair's
//! contact point, |Ft| ≤ S·τ_y(κ, σn), κ the accumulated plastic slip [m], σn = Fn/S [Pa]:
//!
//! τ_y = τ_b(κ) + μ·max(σn, 0), with the bond–slip curve τ_b [Pa] (see [`yield_stress`])
//! - sliding with hardening: τ_b = τ_stick + (τ_max − τ_stick)·κ/s_peak, 0 ≤ κ ≤ s_peak;
//! - damage: τ_b = τ_max + (τ_res − τ_max)·(κ − s_peak)/(s_res − s_peak), s_peak ≤ κ ≤ s_res;
//! - residual friction: τ_b = τ_res, κ ≥ s_res.
//!
//! Stick is the elastic range, Ft = −k_t·S·u_e (Ft on body 2, u_e the elastic slip of body 2
//! relative to body 1), with the same slope on unloading and reloading at any stage. A step
//! makes the trial Ft* = Ft − k_t·S·Δu and, when |Ft*| > S·τ_y(κ), the radial return
//! Ft = Ft*·(1 − k_t·S·λ/|Ft*|), κ += λ, with λ the root of |Ft*| − k_t·S·λ = S·τ_y(κ + λ)
//! (backward Euler, exact on the piecewise-linear curve). On a monotonic path the
//! force–total-slip curve is thus piecewise linear through (τ_stick/k_t, τ_stick),
//! (τ_max/k_t + s_peak, τ_max), (τ_res/k_t + s_res, τ_res). A unique root needs the damage
//! slower than the elastic slope, k_t·(s_res − s_peak) > τ_max − τ_res (no snap-back;
//! [`InterfaceMat::validate`] asks for it).
//!
//! **Kinematics.** The contact point splits the centre segment in the ratio R1 : R2, at
//! a1 = D·R1/(R1 + R2) from centre 1 and a2 = D·R2/(R1 + R2) from centre 2; Δu is dt times the
//! tangential part of v2 − v1 − a1·ω1 × n − a2·ω2 × n, the relative velocity of the two bodies'
//! material points there. This is [`super::contact::shear_trial`]'s incident velocity divided
//! by its α = (R1 + R2)/D, so here the bodies feel exactly the spring k_t·S (no α factor),
//! and a rigid motion of the pair gives Δu = 0 whatever the gap. The stored Ft is carried
//! along with the pair by exact rotations (not YADE's first-order ones, so that a spinning
//! pair keeps |Ft| to rounding): the minimal rotation taking n_old to n, then the mean spin
//! ½·dt·(ω1 + ω2)·n about n (Cayley form, angle 2·atan(φ/2) = φ + O(φ³)). Body 1 receives
//! f = −(Fn·n + Ft) and torque a1·n × f, body 2 −f and a2·n × f: the forces act at the point
//! whose motion they work on.
//!
//! **Energy** ([`BondEnergy`], always computed): elastic ½Fn²/(k_n·S) + ½|Ft|²/(k_t·S);
//! friction, the slip work of the step ½(Ft_old·m + |Ft|)·λ (m the return direction) in every
//! phase (sliding, damage, residual; ≥ 0 unless one step reverses the force past the opposite
//! yield, a slip of ~2·τ/k_t in a step); plastic, the compressive work ½(Fn_old + Fn)·(D0_old −
//! D0); fracture, on rupture, the energy stored at the last evaluation plus the work done on
//! the link during the breaking step. These are the trapezoidal forms: the work
//! ½(F_old + F)·Δ of the simulation's balance equals the change of elastic energy plus the
//! dissipation step by step, exactly while n and the lever arms stay fixed (otherwise to the
//! trapezoid's own error).
//!
//! What the paper leaves open, and the choices made here:
//! - the shape of each phase: linear in κ, the simplest form of the four phases the paper
//!   names (and the fib Model Code 2010 curve once its ascending branch is linearized);
//! - normal–tangential coupling: only through μ·max(σn, 0) (Coulomb friction added in every
//!   phase so that τ_y stays continuous; μ = 0 by default, the Model Code's τ_f already being
//!   the frictional residual); traction lowers nothing, it breaks the link at σ_t;
//! - no rupture by slip: the residual phase lasts (the paper's "frictional pseudo-contact");
//!   a slip of the order of the DE size changes D and n, and the normal law then decides;
//! - after a traction rupture the kernel returns zeros (the pair is a contact for the caller).
//!
//! **Literature defaults** ([`InterfaceMat::default_for`], from f_ck and d_bar): fib Model
//! Code for Concrete Structures 2010 (Ernst & Sohn 2013; final draft fib Bulletins 65–66),
//! §6.1.1.1 and Table 6.1-1, ribbed bars, good bond, pull-out failure: τ_max = 2.5·√f_ck
//! [MPa], s1 = 1 mm, s2 = 2 mm, s3 = c_clear (the clear rib spacing), τ_f = 0.4·τ_max,
//! ascending branch τ_max·(s/s1)^0.4. Mapped so that the Model Code's break points are met
//! exactly:
//! - k_t = τ_max/s1, the secant of the ascending branch (stick up to τ_stick = τ_max at s1);
//! - sliding at τ_max up to s2: s_peak = s2 − s1, no hardening;
//! - damage down to τ_f at the total slip s3: s_res = s3 − τ_f/k_t; residual τ_res = τ_f;
//! - c_clear, which the code leaves to the bar, = 0.5·d_bar: an estimate for B500 ribbed
//!   bars (rib spacing ≈ 0.6·d_bar less the rib width), not a code value.
//!
//! Normal: k_n = 2·E_c/((1 + ν)·d_bar), the stiffness of a circular hole of radius d_bar/2
//! under internal pressure in an elastic medium (Lamé; Timoshenko & Goodier, Theory of
//! Elasticity), with E_c = 21.5 GPa·(f_cm/10 MPa)^(1/3) (MC2010 eq. 5.1-21, quartzite
//! aggregates), f_cm = f_ck + 8 MPa (eq. 5.1-1), ν = 0.2 (§5.1.7.3); σ_c = f_cm, and σ_t =
//! f_cm too: a DE-scale strength (as the concrete links' T is), not the continuum's f_ctm.
//! While the bar slides, the normal stress on single links scatters by (1–2.6)·τ_max around
//! its mean (the DEs next to the bar move radially by micrometres, held by cohesive links at
//! random angles; push-outs of fracas.bond at r_mean 4, 3, 2.5 mm reach 20.9, 41.5, 18.8 MPa
//! for τ_max = 15.8 MPa, docs/calibration/PUSHOUT.md), so σ_t = f_ctm ≈ 0.22·τ_max debonds a
//! third of a bar before the bond–slip peak. With f_cm the bond curve is run through and
//! traction rupture is left to real separations (cover spalling, a bar pulled sideways); a
//! study of debonding calibrates σ_t.
//! μ = 0. range = 1.25 (a fracas choice): with steel DEs spaced by d_bar, a concrete DE
//! tangent to the bar's cylinder is at most √(Rs² + (Rs + Rc)²) from the nearest steel centre
//! (midway between two), within 1.25·(Rs + Rc) for Rc ≥ Rs/3, while the next layer out
//! (≥ Rs + 3·Rc) stays beyond it for Rc > Rs/7.

use super::contact::Bodies;
use super::BondForce;
use crate::core::error::{FracasError, Result};
use crate::core::vec3::{add, cross, dot, norm2, scale, sub, V3};
use crate::state::energy::BondEnergy;

/// Interface material: the per-area law of [`interface_link`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InterfaceMat {
    /// Name, for messages.
    pub name: String,
    /// Normal stiffness per unit area k_n [Pa/m].
    pub normal_stiffness: f64,
    /// Tangential (stick) stiffness per unit area k_t [Pa/m].
    pub tangent_stiffness: f64,
    /// Tensile strength σ_t: the link breaks past it [Pa].
    pub tensile_strength: f64,
    /// Compressive yield stress σ_c of the normal law [Pa].
    pub compressive_yield: f64,
    /// Bond stress τ_stick at the end of stick (first slip) [Pa].
    pub stick_stress: f64,
    /// Peak bond stress τ_max [Pa].
    pub peak_stress: f64,
    /// Accumulated plastic slip s_peak at which τ_max is reached [m].
    pub peak_slip: f64,
    /// Residual bond stress τ_res [Pa].
    pub residual_stress: f64,
    /// Accumulated plastic slip s_res at which τ_res is reached [m].
    pub residual_slip: f64,
    /// Friction coefficient μ adding μ·max(σn, 0) to the bond stress [-].
    pub friction: f64,
    /// Links are made at t = 0 between steel and concrete DEs with centre distance
    /// ≤ range·(Rs + Rc) [-], ≥ 1.
    pub range: f64,
}

impl InterfaceMat {
    /// Checks every field, naming the first bad one (`interface.<field>`) for item `id`.
    pub fn validate(&self, id: Option<u64>) -> Result<()> {
        fn check(ok: bool, id: Option<u64>, field: &str, v: f64, expected: &str) -> Result<()> {
            if ok {
                return Ok(());
            }
            Err(FracasError::scene(
                format!("interface.{field}"),
                id,
                v,
                expected,
            ))
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let (kn, kt) = (self.normal_stiffness, self.tangent_stiffness);
        let (st, sc) = (self.tensile_strength, self.compressive_yield);
        let (stick, peak, res) = (self.stick_stress, self.peak_stress, self.residual_stress);
        let (sp, sr, mu, range) = (
            self.peak_slip,
            self.residual_slip,
            self.friction,
            self.range,
        );
        let (gt0, ge0) = ("a finite value > 0 [Pa/m]", "a finite value >= 0 [Pa]");
        check(pos(kn), id, "normal_stiffness", kn, gt0)?;
        check(pos(kt), id, "tangent_stiffness", kt, gt0)?;
        check(nonneg(st), id, "tensile_strength", st, ge0)?;
        check(nonneg(sc), id, "compressive_yield", sc, ge0)?;
        check(nonneg(stick), id, "stick_stress", stick, ge0)?;
        let expected = format!("a finite value >= stick_stress = {stick} [Pa]");
        check(
            peak.is_finite() && peak >= stick,
            id,
            "peak_stress",
            peak,
            &expected,
        )?;
        check(nonneg(sp), id, "peak_slip", sp, "a finite value >= 0 [m]")?;
        let expected = format!("peak_stress = {peak} when peak_slip = 0 (no hardening) [Pa]");
        check(
            sp > 0.0 || stick == peak,
            id,
            "stick_stress",
            stick,
            &expected,
        )?;
        let expected = format!("a finite value in [0, peak_stress = {peak}] [Pa]");
        check(
            nonneg(res) && res <= peak,
            id,
            "residual_stress",
            res,
            &expected,
        )?;
        let expected = format!(
            "a finite value > peak_slip + (peak_stress - residual_stress)/tangent_stiffness = {} \
             [m] (damage slower than the elastic slope: no snap-back)",
            sp + (peak - res) / kt
        );
        let ok = sr.is_finite() && sr > sp && kt * (sr - sp) > peak - res;
        check(ok, id, "residual_slip", sr, &expected)?;
        check(nonneg(mu), id, "friction", mu, "a finite value >= 0")?;
        check(
            range.is_finite() && range >= 1.0,
            id,
            "range",
            range,
            "a finite value >= 1",
        )
    }

    /// Literature defaults for concrete of characteristic compressive strength `fck` [Pa] and
    /// a ribbed bar of diameter `bar_diameter` [m] (> 4 mm, so that c_clear > s2): fib Model
    /// Code 2010 bond–slip (good bond, pull-out) and concrete properties, mapped as the module
    /// doc says.
    pub fn default_for(fck: f64, bar_diameter: f64) -> InterfaceMat {
        const MPA: f64 = 1e6;
        let (s1, s2, s3) = (1e-3, 2e-3, 0.5 * bar_diameter);
        let peak = 2.5 * (fck / MPA).sqrt() * MPA;
        let residual = 0.4 * peak;
        let kt = peak / s1;
        let (fcm, nu) = (fck + 8.0 * MPA, 0.2);
        let young = 21.5e9 * (fcm / (10.0 * MPA)).cbrt();
        InterfaceMat {
            name: format!(
                "MC2010 bond, fck {} MPa, bar {} mm",
                fck / MPA,
                bar_diameter * 1e3
            ),
            normal_stiffness: 2.0 * young / ((1.0 + nu) * bar_diameter),
            tangent_stiffness: kt,
            tensile_strength: fcm,
            compressive_yield: fcm,
            stick_stress: peak,
            peak_stress: peak,
            peak_slip: s2 - s1,
            residual_stress: residual,
            residual_slip: s3 - residual / kt,
            friction: 0.0,
            range: 1.25,
        }
    }
}

/// Constants of one link: the material's forces over the link area S.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InterfaceParams {
    /// Link area S (its share of the bar surface) [m²].
    pub area: f64,
    /// Centre distance at creation D_init [m].
    pub d_init: f64,
    /// Normal stiffness k_n·S [N/m].
    pub kn: f64,
    /// Tangential stiffness k_t·S [N/m].
    pub kt: f64,
    /// Tensile force limit S·σ_t [N].
    pub tension: f64,
    /// Compressive yield force S·σ_c [N].
    pub compression: f64,
    /// Bond–slip curve: τ_stick, τ_max, τ_res [Pa], s_peak, s_res [m] (the material's).
    pub stick: f64,
    /// See `stick`.
    pub peak: f64,
    /// See `stick`.
    pub peak_slip: f64,
    /// See `stick`.
    pub residual: f64,
    /// See `stick`.
    pub residual_slip: f64,
    /// Friction coefficient μ [-].
    pub friction: f64,
}

impl InterfaceParams {
    /// A link of area `area` [m²] > 0 made at centre distance `d_init` [m].
    pub fn new(m: &InterfaceMat, area: f64, d_init: f64) -> Self {
        InterfaceParams {
            area,
            d_init,
            kn: m.normal_stiffness * area,
            kt: m.tangent_stiffness * area,
            tension: m.tensile_strength * area,
            compression: m.compressive_yield * area,
            stick: m.stick_stress,
            peak: m.peak_stress,
            peak_slip: m.peak_slip,
            residual: m.residual_stress,
            residual_slip: m.residual_slip,
            friction: m.friction,
        }
    }

    /// Segment `i` of the bond–slip curve (0 sliding, 1 damage, 2 residual) as (κ at its start
    /// [m], τ_b there [Pa], slope dτ_b/dκ [Pa/m]).
    fn segment(&self, i: usize) -> (f64, f64, f64) {
        match i {
            0 => (0.0, self.stick, (self.peak - self.stick) / self.peak_slip),
            1 => (
                self.peak_slip,
                self.peak,
                (self.residual - self.peak) / (self.residual_slip - self.peak_slip),
            ),
            _ => (self.residual_slip, self.residual, 0.0),
        }
    }

    /// The segment holding κ.
    fn segment_of(&self, kappa: f64) -> usize {
        if kappa < self.peak_slip {
            0
        } else if kappa < self.residual_slip {
            1
        } else {
            2
        }
    }

    /// Bond stress τ_b(κ) [Pa].
    fn bond(&self, kappa: f64) -> f64 {
        let (k0, t0, h) = self.segment(self.segment_of(kappa));
        t0 + h * (kappa - k0)
    }

    /// The energy stored at normal force `fnorm` and tangential force `ft` [J].
    fn stored(&self, fnorm: f64, ft: V3) -> f64 {
        0.5 * (fnorm * fnorm / self.kn + norm2(ft) / self.kt)
    }
}

/// Yield stress τ_y(κ, σn) = τ_b(κ) + μ·max(σn, 0) [Pa] of the tangential law at accumulated
/// plastic slip `kappa` [m] and normal stress `sigma_n` [Pa] (compression positive), for plots
/// and calibration: `yield_stress(&InterfaceParams::new(&mat, 1.0, 0.0), κ, σn)`.
pub fn yield_stress(p: &InterfaceParams, kappa: f64, sigma_n: f64) -> f64 {
    p.bond(kappa) + p.friction * sigma_n.max(0.0)
}

/// History of one interface link.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InterfaceState {
    /// Normal at the previous evaluation [-].
    pub normal: V3,
    /// Tangential force Ft on body 2 (−Ft on body 1) [N].
    pub shear: V3,
    /// Normal force at the last evaluation (compression positive), for the trapezoidal energy
    /// terms [N].
    pub fn_last: f64,
    /// Elastic reference distance D0 (D_init plus the permanent deformation) [m].
    pub d0: f64,
    /// Accumulated plastic slip κ [m].
    pub kappa: f64,
    /// Evaluated at least once (the carried force needs the previous normal).
    pub started: bool,
    /// Broken in traction (the pair is then a frictional contact).
    pub broken: bool,
}

impl InterfaceState {
    /// A fresh link of the given constants.
    pub fn new(p: &InterfaceParams) -> Self {
        InterfaceState {
            d0: p.d_init,
            ..Default::default()
        }
    }
}

/// How an interface link broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum InterfaceRupture {
    /// The tensile normal force passed S·σ_t.
    Traction,
}

/// Rotates `v` by the rotation taking the unit vector `a` to the unit vector `b` about a × b
/// (Rodrigues; singular only if n flipped in one step), then by `phi` about `b` (Cayley form:
/// exactly orthogonal, angle 2·atan(φ/2)).
#[inline]
fn carry(v: V3, a: V3, b: V3, phi: f64) -> V3 {
    let (k, c) = (cross(a, b), dot(a, b));
    let v = add(
        add(scale(v, c), cross(k, v)),
        scale(k, dot(k, v) / (1.0 + c)),
    );
    let g = scale(b, 0.5 * phi);
    let gv = cross(g, v);
    add(v, scale(add(gv, cross(g, gv)), 2.0 / (1.0 + norm2(g))))
}

/// Plastic slip λ of the radial return: the root of |Ft*| − k_t·S·λ = S·τ_b(κ + λ) + `fric`,
/// for a trial force of norm `mag` above the yield force, walking the curve's segments.
fn plastic_slip(p: &InterfaceParams, kappa: f64, mag: f64, fric: f64) -> f64 {
    let mut lam = 0.0;
    for i in p.segment_of(kappa)..3 {
        let (k0, t0, h) = p.segment(i);
        let excess = mag - p.kt * lam - (p.area * (t0 + h * (kappa + lam - k0)) + fric);
        let next = lam + excess / (p.kt + p.area * h);
        let end = [p.peak_slip, p.residual_slip, f64::INFINITY][i];
        if kappa + next <= end {
            return next;
        }
        lam = end - kappa;
    }
    lam
}

/// Evaluates an interface link of unit normal `n` (from body 1 to body 2) at centre distance
/// `d` [m]; radii `r1`, `r2` [m], either the steel DE. Returns the forces, the energy terms and
/// the rupture if it broke now (the force is then zero); a broken link returns zeros.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn interface_link(
    n: V3,
    d: f64,
    r1: f64,
    r2: f64,
    b: &Bodies,
    p: &InterfaceParams,
    s: &mut InterfaceState,
    dt: f64,
) -> (BondForce, BondEnergy, Option<InterfaceRupture>) {
    let mut e = BondEnergy::default();
    if s.broken {
        return (BondForce::default(), e, None);
    }
    let a1 = d * r1 / (r1 + r2);
    let a2 = d * r2 / (r1 + r2);
    let ft_old = if s.started {
        carry(s.shear, s.normal, n, 0.5 * dt * dot(n, add(b.w1, b.w2)))
    } else {
        s.shear
    };
    let vc = sub(
        sub(b.v2, b.v1),
        add(cross(b.w1, scale(n, a1)), cross(b.w2, scale(n, a2))),
    );
    let du = scale(sub(vc, scale(n, dot(n, vc))), dt);
    s.normal = n;
    s.started = true;
    // normal: brittle in traction, perfectly plastic in compression
    let mut fnorm = p.kn * (s.d0 - d);
    if -fnorm > p.tension {
        let d_last = s.d0 - s.fn_last / p.kn;
        let work = -0.5 * (s.fn_last * (d - d_last) + dot(ft_old, du));
        e.fracture = p.stored(s.fn_last, ft_old) + work;
        s.broken = true;
        s.fn_last = 0.0;
        s.shear = [0.0; 3];
        return (BondForce::default(), e, Some(InterfaceRupture::Traction));
    }
    if fnorm > p.compression {
        let d0 = d + p.compression / p.kn;
        e.plastic = 0.5 * (s.fn_last + p.compression) * (s.d0 - d0);
        s.d0 = d0;
        fnorm = p.compression;
    }
    // tangential: elastic trial, radial return on the yield force S·τ_y(κ, σn)
    let trial = sub(ft_old, scale(du, p.kt));
    let mag = norm2(trial).sqrt();
    let fric = p.friction * fnorm.max(0.0);
    let ft = if mag > p.area * p.bond(s.kappa) + fric {
        let lam = plastic_slip(p, s.kappa, mag, fric);
        let m = scale(trial, 1.0 / mag);
        let f = mag - p.kt * lam;
        e.friction = 0.5 * lam * (dot(ft_old, m) + f);
        s.kappa += lam;
        scale(m, f)
    } else {
        trial
    };
    s.shear = ft;
    s.fn_last = fnorm;
    e.elastic = p.stored(fnorm, ft);
    let f = scale(add(scale(n, fnorm), ft), -1.0);
    let c = cross(n, f);
    (
        BondForce {
            f,
            t1: scale(c, a1),
            t2: scale(c, a2),
        },
        e,
        None,
    )
}

/// Constants of an interface link in a bond store: the law's, and which body is the steel.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InterfaceBond {
    /// The law's constants (d_init the radial distance to the bar axis at creation).
    pub law: InterfaceParams,
    /// Body 1 is the steel DE (else body 2).
    pub steel_first: bool,
}

/// History of an interface link in a bond store: the law's, and the bar axis at the steel DE.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InterfaceBondState {
    /// The law's history.
    pub law: InterfaceState,
    /// Unit tangent of the bar at the steel DE, turned with the DE's rotation [-].
    pub axis: V3,
}

/// The steel–concrete links in a [`crate::de::bonds::Bonds`] store. The pair is seen in the bar's
/// frame: with a the bar axis at the steel DE (its tangent at t = 0, turned with the DE's spin
/// a ← a + dt·ω × a) and z the axial offset of the concrete DE, the law gets the radial
/// normal n_r and radial distance D_r = |Δx − z·a|, so that slip along the bar is tangential
/// whatever the DE positions (the centre-to-centre normal would tilt with the slip, and its
/// growing D = √(D_r² + z²) would pull the link apart in traction long before the bond curve
/// is run through). The tangential force acts on the bar surface at the steel DE's axial
/// position: the concrete DE's lever arm and velocity there carry the offset z·a. The normal
/// force acts where D_r is measured: at the concrete DE's centre and, on the steel DE, at the
/// point z·a of its axis (D_r depends on the steel DE's rotation through a, not on the concrete
/// DE's). Both keep the angular momentum of the pair, and the normal force is then the
/// gradient of its elastic energy ½·k_n·S·(D0 − D_r)². (Putting the normal force's moment
/// z·a × Fn·n_r on the concrete DE instead, as first written, made a torque that no energy
/// pays for: a concrete DE free to rotate next to a bar gained energy each step, and a rigid-bar
/// pull-out diverged within 0.5 mm of slip.)
#[derive(Debug)]
pub struct InterfaceLaw;

impl crate::laws::BondLaw for InterfaceLaw {
    type Params = InterfaceBond;
    type State = InterfaceBondState;
    type Mode = InterfaceRupture;
    const NAME: &'static str = "steel-concrete links";

    fn broken(s: &InterfaceBondState) -> bool {
        s.law.broken
    }

    fn evaluate(
        n: V3,
        d: f64,
        r1: f64,
        r2: f64,
        b: &Bodies,
        p: &InterfaceBond,
        s: &mut InterfaceBondState,
        dt: f64,
    ) -> (BondForce, BondEnergy, Option<InterfaceRupture>) {
        let spin = if p.steel_first { b.w1 } else { b.w2 };
        let a = add(s.axis, scale(cross(spin, s.axis), dt));
        let a = scale(a, 1.0 / norm2(a).sqrt());
        s.axis = a;
        let dx = scale(n, d);
        let z = dot(dx, a);
        let radial = sub(dx, scale(a, z));
        let dr = norm2(radial).sqrt();
        if !(dr > 1e-9 * (r1 + r2)) {
            // on the axis (past a bar end): the centre normal, no offset
            return interface_link(n, d, r1, r2, b, &p.law, &mut s.law, dt);
        }
        let nr = scale(radial, 1.0 / dr);
        let off = scale(a, z); // from the force point's axial position to body 2's
        let mut bb = *b;
        if p.steel_first {
            bb.v2 = sub(b.v2, cross(b.w2, off));
        } else {
            bb.v1 = add(b.v1, cross(b.w1, off));
        }
        let (mut f, e, r) = interface_link(nr, dr, r1, r2, &bb, &p.law, &mut s.law, dt);
        // f.f on body 1: its normal part's moment about the steel centre, its tangential
        // part's about the concrete centre, each with the arm z·a (signs: see the struct doc)
        let f_normal = scale(nr, dot(f.f, nr));
        let on_steel = cross(off, f_normal);
        let on_concrete = cross(off, sub(f.f, f_normal));
        if p.steel_first {
            f.t1 = add(f.t1, on_steel);
            f.t2 = add(f.t2, on_concrete);
        } else {
            f.t1 = add(f.t1, on_concrete);
            f.t2 = add(f.t2, on_steel);
        }
        (f, e, r)
    }

    fn stiffness(p: &InterfaceBond, d: f64, r1: f64, r2: f64) -> crate::laws::BondStiffness {
        crate::laws::BondStiffness {
            kn: p.law.kn,
            ks: p.law.kt,
            arms: [d * r1 / (r1 + r2), d * r2 / (r1 + r2)],
            k_bend: 0.0,
            k_twist: 0.0,
        }
    }

    fn joins(m1: u32, m2: u32, mats: &[super::Material], p: &InterfaceBond) -> bool {
        use super::Material;
        let (st, co) = if p.steel_first { (m1, m2) } else { (m2, m1) };
        matches!(mats[st as usize], Material::Steel(_))
            && matches!(mats[co as usize], Material::Concrete(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R1: f64 = 0.006; // steel DE of a 12 mm bar
    const R2: f64 = 0.004; // concrete DE
    const D: f64 = R1 + R2;
    const S: f64 = 1e-4; // link area [m²]
    const X: V3 = [1.0, 0.0, 0.0];
    const STILL: Bodies = Bodies {
        v1: [0.0; 3],
        w1: [0.0; 3],
        v2: [0.0; 3],
        w2: [0.0; 3],
    };

    fn mat() -> InterfaceMat {
        InterfaceMat {
            name: "test".into(),
            normal_stiffness: 1e12,
            tangent_stiffness: 1e11,
            tensile_strength: 3e6,
            compressive_yield: 40e6,
            stick_stress: 8e6,
            peak_stress: 16e6,
            peak_slip: 1e-3,
            residual_stress: 6e6,
            residual_slip: 5e-3,
            friction: 0.0,
            range: 1.2,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// Body 2 moving at `v`, body 1 still.
    fn moving(v: V3) -> Bodies {
        Bodies { v2: v, ..STILL }
    }

    /// Bond stress at total slip `u` on a monotonic path, phase by phase: k_t·(u − κ) with
    /// k_t·(u − κ) = τ_b(κ) solved on each segment.
    fn envelope(m: &InterfaceMat, u: f64) -> f64 {
        let kt = m.tangent_stiffness;
        let (ts, tm, tr) = (m.stick_stress, m.peak_stress, m.residual_stress);
        let (sp, sr) = (m.peak_slip, m.residual_slip);
        if u <= ts / kt {
            kt * u
        } else if u <= tm / kt + sp {
            let h = (tm - ts) / sp;
            kt * (u - (kt * u - ts) / (kt + h))
        } else if u <= tr / kt + sr {
            let h = (tr - tm) / (sr - sp);
            kt * (u - (kt * u - tm + h * sp) / (kt + h))
        } else {
            tr
        }
    }

    #[test]
    fn stick_is_elastic_with_stiffness_kt_s_at_the_contact_point() {
        let p = InterfaceParams::new(&mat(), S, D);
        let dt = 1e-6;
        let u = 1e-6;
        let mut s = InterfaceState::new(&p);
        let (f, e, r) = interface_link(X, D, R1, R2, &moving([0.0, u / dt, 0.0]), &p, &mut s, dt);
        let ft = p.kt * u;
        assert!(r.is_none() && f.f[0] == 0.0 && f.f[2] == 0.0);
        assert!(close(f.f[1], ft, 1e-12 * ft), "{} vs {ft}", f.f[1]);
        // torques a·n × f with a1 = D·R1/(R1 + R2) = R1, a2 = R2 for touching DEs
        assert!(close(f.t1[2], R1 * ft, 1e-12 * R1 * ft));
        assert!(close(f.t2[2], R2 * ft, 1e-12 * R2 * ft));
        assert!(close(e.elastic, 0.5 * ft * ft / p.kt, 1e-12 * e.elastic));
        assert_eq!(
            (e.friction, e.plastic, e.fracture, s.kappa),
            (0.0, 0.0, 0.0, 0.0)
        );
        // a turn θ of body 1 moves its contact point by a1·θ: the same spring
        let theta = 1e-4;
        let b = Bodies {
            w1: [0.0, 0.0, theta / dt],
            ..STILL
        };
        let mut s = InterfaceState::new(&p);
        let (f, _, _) = interface_link(X, D, R1, R2, &b, &p, &mut s, dt);
        let ft = p.kt * R1 * theta;
        assert!(close(f.f[1], -ft, 1e-12 * ft), "{} vs {}", f.f[1], -ft);
        // with a gap the point splits D in the ratio R1 : R2
        let d = 1.1 * D;
        let p = InterfaceParams::new(&mat(), S, d);
        let mut s = InterfaceState::new(&p);
        let (f, _, _) = interface_link(X, d, R1, R2, &b, &p, &mut s, dt);
        let ft = p.kt * d * R1 / D * theta;
        assert!(close(f.f[1], -ft, 1e-12 * ft), "{} vs {}", f.f[1], -ft);
    }

    #[test]
    fn monotonic_slip_follows_stick_hardening_damage_and_residual() {
        let m = mat();
        let p = InterfaceParams::new(&m, S, D);
        let mut s = InterfaceState::new(&p);
        let (dt, du) = (1e-6, 1e-6);
        let b = moving([0.0, du / dt, 0.0]);
        let kt = m.tangent_stiffness;
        let u_peak = m.peak_stress / kt + m.peak_slip; // 1.16 mm: step 1160
        let u_res = m.residual_stress / kt + m.residual_slip; // 5.06 mm: step 5060
        let mut friction = 0.0;
        for k in 1..=6000 {
            let u = k as f64 * du;
            let (f, e, r) = interface_link(X, D, R1, R2, &b, &p, &mut s, dt);
            friction += e.friction;
            assert!(r.is_none());
            let expect = S * envelope(&m, u);
            assert!(
                close(f.f[1], expect, 1e-9 * S * m.peak_stress),
                "u {u}: {} vs {expect}",
                f.f[1]
            );
            let at = |x: f64| (u - x).abs() < 0.5 * du;
            if at(m.stick_stress / kt) {
                assert!(close(f.f[1], S * m.stick_stress, 1e-9 * f.f[1]) && s.kappa < 1e-15);
            }
            if at(u_peak) {
                assert!(close(f.f[1], S * m.peak_stress, 1e-9 * f.f[1]));
                assert!(close(s.kappa, m.peak_slip, 1e-9 * m.peak_slip));
            }
            if at(0.5 * (u_peak + u_res)) {
                let mid = 0.5 * (m.peak_stress + m.residual_stress);
                assert!(
                    close(f.f[1], S * mid, 1e-9 * f.f[1]),
                    "the decay is linear in u"
                );
            }
            if at(u_res) || u > u_res {
                assert!(close(f.f[1], S * m.residual_stress, 1e-9 * f.f[1]));
            }
        }
        let u = 6000.0 * du;
        assert!(close(s.kappa, u - m.residual_stress / kt, 1e-9 * u));
        // the slip work is the area between the curve and its elastic unloading line
        let area = 0.5 * (m.stick_stress + m.peak_stress) * m.peak_slip
            + 0.5 * (m.peak_stress + m.residual_stress) * (m.residual_slip - m.peak_slip)
            + m.residual_stress * (s.kappa - m.residual_slip);
        assert!(close(friction, S * area, 1e-6 * S * area), "{friction}");
    }

    #[test]
    fn unloading_in_damage_is_elastic_and_reloading_meets_the_current_yield() {
        let m = mat();
        let p = InterfaceParams::new(&m, S, D);
        let mut s = InterfaceState::new(&p);
        let (dt, du) = (1e-6, 1e-6);
        let fwd = moving([0.0, du / dt, 0.0]);
        let back = moving([0.0, -du / dt, 0.0]);
        let mut f = BondForce::default();
        for _ in 0..3000 {
            f = interface_link(X, D, R1, R2, &fwd, &p, &mut s, dt).0;
        }
        let (fa, kappa) = (f.f[1], s.kappa);
        assert!(kappa > m.peak_slip && kappa < m.residual_slip, "in damage");
        assert!(close(fa, S * envelope(&m, 3000.0 * du), 1e-9 * fa));
        // unloading, then past zero, with slope k_t·S: no slip
        for k in 1..=150 {
            let (f, e, _) = interface_link(X, D, R1, R2, &back, &p, &mut s, dt);
            let expect = fa - p.kt * k as f64 * du;
            assert!(close(f.f[1], expect, 1e-9 * fa), "{} vs {expect}", f.f[1]);
            assert_eq!((e.friction, s.kappa), (0.0, kappa));
        }
        // reloading goes back up the same line to the current yield S·τ_b(κ), then on along
        // the damage branch
        for k in 1..=250 {
            let (f, _, _) = interface_link(X, D, R1, R2, &fwd, &p, &mut s, dt);
            let expect = if k <= 150 {
                fa - p.kt * (150 - k) as f64 * du
            } else {
                S * envelope(&m, (2850 + k) as f64 * du)
            };
            assert!(
                close(f.f[1], expect, 1e-9 * fa),
                "{k}: {} vs {expect}",
                f.f[1]
            );
            if k == 150 {
                assert!(close(f.f[1], S * yield_stress(&p, kappa, 0.0), 1e-9 * fa));
                assert_eq!(s.kappa, kappa);
            }
        }
        // reversed slip yields at −S·τ_b(κ) (isotropic), κ accumulating
        let kappa = s.kappa;
        for _ in 0..400 {
            f = interface_link(X, D, R1, R2, &back, &p, &mut s, dt).0;
        }
        assert!(s.kappa > kappa);
        let y = S * yield_stress(&p, s.kappa, 0.0);
        assert!(close(f.f[1], -y, 1e-9 * y), "{} vs {}", f.f[1], -y);
    }

    #[test]
    fn normal_plastic_in_compression_brittle_in_traction() {
        let m = mat();
        let p = InterfaceParams::new(&m, S, D);
        let mut s = InterfaceState::new(&p);
        let fn_at = |d: f64, s: &mut InterfaceState| {
            let (f, e, r) = interface_link(X, D + d, R1, R2, &STILL, &p, s, 1e-6);
            (-f.f[0], e, r)
        };
        // compression: elastic k_n·S·δ up to S·σ_c at δ_y = σ_c/k_n = 40 µm, then flat
        let dy = m.compressive_yield / m.normal_stiffness;
        let mut plastic = 0.0;
        for k in 1..=60 {
            let delta = k as f64 * 1e-6;
            let (f, e, r) = fn_at(-delta, &mut s);
            plastic += e.plastic;
            assert!(r.is_none());
            let expect = (p.kn * delta).min(p.compression);
            assert!(close(f, expect, 1e-9 * p.compression), "{f} vs {expect}");
        }
        // unloading leaves D0 − D_init = −(60 − 40) µm, and the plastic work S·σ_c·20 µm
        let shift = -(60e-6 - dy);
        assert!(close(s.d0 - D, shift, 1e-12));
        assert!(close(plastic, p.compression * -shift, 1e-9 * plastic));
        let (f, e, _) = fn_at(shift + 1e-6, &mut s);
        assert!(close(f, -p.kn * 1e-6, 1e-9 * p.compression) && e.plastic == 0.0);
        let (f, _, _) = fn_at(shift - 1e-6, &mut s);
        assert!(
            close(f, p.kn * 1e-6, 1e-9 * p.compression),
            "elastic reloading"
        );
        // traction: elastic down to −S·σ_t, then breaks releasing what it stored
        let dt_ = m.tensile_strength / m.normal_stiffness;
        let (f, _, r) = fn_at(shift + 0.999 * dt_, &mut s);
        assert!(r.is_none() && close(f, -0.999 * p.tension, 1e-9 * p.tension));
        let stored = 0.5 * f * f / p.kn;
        let (f, e, r) = fn_at(shift + 1.001 * dt_, &mut s);
        assert_eq!((f, r), (0.0, Some(InterfaceRupture::Traction)));
        assert!(s.broken && e.elastic == 0.0);
        // the stored energy plus the trapezoidal work of the breaking step ½·|Fn_old|·ΔD
        let step = 0.5 * 0.999 * p.tension * 0.002 * dt_;
        assert!(close(e.fracture, stored + step, 1e-9 * stored));
        assert!(e.fracture < 1.003 * stored);
        // a broken link gives nothing
        let (f, e, r) = fn_at(shift, &mut s);
        assert_eq!((f, e, r), (0.0, BondEnergy::default(), None));
    }

    #[test]
    fn work_on_the_link_is_stored_plus_dissipated() {
        // compress into plastic, slide (body 2 and a turning body 1) into damage, slide in
        // another direction into the residual, unload, pull apart until it breaks; μ > 0
        let mut m = mat();
        m.friction = 0.3;
        let p = InterfaceParams::new(&m, S, D);
        let mut s = InterfaceState::new(&p);
        let dt = 1e-6;
        let (mut d, mut f_old, mut work, mut diss) = (D, BondForce::default(), 0.0, [0.0; 3]);
        let mut broke = false;
        let phases: [(usize, f64, V3, V3); 5] = [
            (200, -5e-7, [0.0; 3], [0.0; 3]),
            (1500, 0.0, [0.0, 3.0, 0.0], [0.0, 0.0, 100.0]),
            (1500, 0.0, [0.0, -1.0, 2.0], [0.0; 3]),
            (200, 2e-7, [0.0, 0.0, -1.0], [0.0; 3]),
            (1000, 1e-8, [0.0, 0.1, 0.0], [0.0; 3]),
        ];
        for (steps, dd, vt, w1) in phases {
            for _ in 0..steps {
                d += dd;
                let b = Bodies {
                    v1: [0.0; 3],
                    w1,
                    v2: add(scale(X, dd / dt), vt),
                    w2: [0.0; 3],
                };
                let (f, e, r) = interface_link(X, d, R1, R2, &b, &p, &mut s, dt);
                // trapezoidal work the bodies do on the link (body 1 gets f, body 2 −f)
                let mid = |a: V3, b: V3| scale(add(a, b), 0.5 * dt);
                work -= dot(mid(f_old.f, f.f), sub(b.v1, b.v2))
                    + dot(mid(f_old.t1, f.t1), b.w1)
                    + dot(mid(f_old.t2, f.t2), b.w2);
                diss[0] += e.friction;
                diss[1] += e.plastic;
                diss[2] += e.fracture;
                f_old = f;
                let total = diss.iter().sum::<f64>() + e.elastic;
                assert!(
                    close(work, total, 1e-10 * work.abs()),
                    "work {work} vs {total}"
                );
                if r.is_some() {
                    broke = true;
                    break;
                }
            }
        }
        assert!(broke && s.kappa > m.residual_slip);
        assert!(diss.iter().all(|&x| x > 0.0), "{diss:?}");
    }

    /// `v` turned by `angle` about the unit `axis`.
    fn rotate(v: V3, axis: V3, angle: f64) -> V3 {
        let (c, sn) = (angle.cos(), angle.sin());
        add(
            add(scale(v, c), scale(cross(axis, v), sn)),
            scale(axis, dot(axis, v) * (1.0 - c)),
        )
    }

    #[test]
    fn a_rigid_rotation_keeps_the_tangential_force() {
        let p = InterfaceParams::new(&mat(), S, D);
        let mut s = InterfaceState::new(&p);
        let dt = 1e-6;
        let d = D - 1e-5; // Fn = 1000 N
                          // an elastic tangential force of 500 N
        let b = moving([0.0, 4e-5 / dt, 3e-5 / dt]);
        interface_link(X, d, R1, R2, &b, &p, &mut s, dt);
        let (f0, fn0) = (s.shear, s.fn_last);
        let mag0 = norm2(f0).sqrt();
        assert!(close(mag0, 500.0, 1e-9));
        // the pair spins about an oblique axis through a point off the pair: 1 rad in 1000 steps
        let axis = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
        let rate = 1e-3 / dt;
        let omega = scale(axis, rate);
        let x1 = [0.02, -0.01, 0.005];
        let x2 = add(x1, scale(X, d));
        for k in 1..=1000 {
            let angle = k as f64 * rate * dt;
            let (y1, y2) = (rotate(x1, axis, angle), rotate(x2, axis, angle));
            let n = rotate(X, axis, angle);
            let b = Bodies {
                v1: cross(omega, y1),
                w1: omega,
                v2: cross(omega, y2),
                w2: omega,
            };
            let (f, e, r) = interface_link(n, d, R1, R2, &b, &p, &mut s, dt);
            assert!(r.is_none() && e.friction == 0.0);
            let ft = s.shear;
            assert!(close(norm2(ft).sqrt(), mag0, 1e-9 * mag0), "step {k}");
            assert!(dot(ft, n).abs() < 1e-9 * mag0, "stays in the contact plane");
            assert!(close(s.fn_last, fn0, 1e-9 * fn0));
            assert!(close(dot(f.f, n), -fn0, 1e-9 * fn0));
            if k == 1000 {
                // and turns with the pair (the tilt-then-spin split errs by O(θ²) a step:
                // 3e-8 after this radian)
                let turned = rotate(f0, axis, angle);
                let err = norm2(sub(ft, turned)).sqrt();
                assert!(err < 1e-6 * mag0, "direction off by {}", err / mag0);
            }
        }
    }

    #[test]
    fn bar_frame_link_stores_the_work_done_on_it() {
        // a concrete DE off the steel DE's axial position (z = 4 mm), pushed radially into
        // compression and slid axially while both DEs spin (the steel's spin turns the bar
        // axis): elastic all along, the work of the forces and torques on the two bodies is
        // the stored energy, in either numbering. Before the normal force's moment went to the
        // steel DE, the concrete spin did work z·Fn·ω with nothing stored (error ~ 25 %).
        use crate::laws::BondLaw;
        let m = mat();
        let dt = 1e-6;
        let (vs, ws) = ([0.0, 0.0, 0.0], [0.3, -0.5, 0.2]);
        let (vc, wc) = ([-0.005, 0.002, 0.01], [0.0, 5.0, 0.0]);
        for steel_first in [true, false] {
            let law = InterfaceParams::new(&m, S, D + 2e-4);
            let p = InterfaceBond { law, steel_first };
            let mut s = InterfaceBondState {
                law: InterfaceState::new(&law),
                axis: [0.0, 0.0, 1.0],
            };
            let (mut xs, mut xc) = ([0.0; 3], [D + 2e-4, 0.0, 0.004]);
            let (mut work, mut f_old, mut elastic) = (0.0, BondForce::default(), 0.0);
            for _ in 0..1000 {
                let (x1, x2) = if steel_first { (xs, xc) } else { (xc, xs) };
                let b = if steel_first {
                    Bodies {
                        v1: vs,
                        w1: ws,
                        v2: vc,
                        w2: wc,
                    }
                } else {
                    Bodies {
                        v1: vc,
                        w1: wc,
                        v2: vs,
                        w2: ws,
                    }
                };
                let dx = sub(x2, x1);
                let d = norm2(dx).sqrt();
                let (r1, r2) = if steel_first { (R1, R2) } else { (R2, R1) };
                let (f, e, r) =
                    InterfaceLaw::evaluate(scale(dx, 1.0 / d), d, r1, r2, &b, &p, &mut s, dt);
                assert!(r.is_none() && e.friction == 0.0 && e.plastic == 0.0);
                let mid = |a: V3, c: V3| scale(add(a, c), 0.5 * dt);
                work -= dot(mid(f_old.f, f.f), sub(b.v1, b.v2))
                    + dot(mid(f_old.t1, f.t1), b.w1)
                    + dot(mid(f_old.t2, f.t2), b.w2);
                f_old = f;
                elastic = e.elastic;
                xs = add(xs, scale(vs, dt));
                xc = add(xc, scale(vc, dt));
            }
            assert!(s.law.fn_last > 100.0, "compressed: {}", s.law.fn_last);
            assert!(
                close(work, elastic, 1e-4 * elastic),
                "{steel_first}: work {work} vs stored {elastic}"
            );
        }
    }

    #[test]
    fn either_body_may_be_the_steel() {
        // the same pair numbered the other way: n → −n, radii and bodies swapped
        let p = InterfaceParams::new(&mat(), S, D);
        let (mut sa, mut sb) = (InterfaceState::new(&p), InterfaceState::new(&p));
        let dt = 1e-6;
        let b = Bodies {
            v1: [0.1, 0.3, -0.2],
            w1: [5.0, -3.0, 20.0],
            v2: [-0.2, 0.5, 0.4],
            w2: [-10.0, 2.0, 7.0],
        };
        let swapped = Bodies {
            v1: b.v2,
            w1: b.w2,
            v2: b.v1,
            w2: b.w1,
        };
        for k in 0..200 {
            let d = D - 1e-8 * k as f64;
            let n = rotate(X, [0.0, 0.0, 1.0], 1e-4 * k as f64);
            let (fa, ea, _) = interface_link(n, d, R1, R2, &b, &p, &mut sa, dt);
            let (fb, eb, _) = interface_link(scale(n, -1.0), d, R2, R1, &swapped, &p, &mut sb, dt);
            let tol = 1e-12 * norm2(fa.f).sqrt().max(1.0);
            for i in 0..3 {
                assert!(close(fb.f[i], -fa.f[i], tol));
                assert!(close(fb.t1[i], fa.t2[i], tol * D) && close(fb.t2[i], fa.t1[i], tol * D));
            }
            assert!(close(eb.elastic, ea.elastic, 1e-12 * ea.elastic.max(1e-30)));
        }
        assert!(sa.kappa > 0.0, "slid");
    }

    #[test]
    fn friction_adds_mu_times_the_compressive_stress() {
        let mut m = mat();
        m.friction = 0.5;
        let p = InterfaceParams::new(&m, S, D);
        let sigma = 2e7; // Fn = S·σn = 2000 N
        assert!(close(yield_stress(&p, 0.0, sigma), 8e6 + 1e7, 1e-6));
        assert!(close(
            yield_stress(&p, 1.0, -sigma),
            m.residual_stress,
            1e-6
        ));
        let dt = 1e-6;
        let b = moving([0.0, 10.0, 0.0]);
        for (d, cap) in [
            (
                D - S * sigma / p.kn,
                S * m.residual_stress + 0.5 * S * sigma,
            ),
            (D + 100.0 / p.kn, S * m.residual_stress),
        ] {
            let mut s = InterfaceState::new(&p);
            let mut f = BondForce::default();
            for _ in 0..1000 {
                f = interface_link(X, d, R1, R2, &b, &p, &mut s, dt).0;
            }
            assert!(s.kappa > m.residual_slip);
            assert!(close(f.f[1], cap, 1e-9 * cap), "{} vs {cap}", f.f[1]);
        }
    }

    #[test]
    fn validate_names_each_bad_field() {
        assert!(mat().validate(None).is_ok());
        type Spoil = fn(&mut InterfaceMat);
        let cases: [(&str, Spoil); 15] = [
            ("normal_stiffness", |m| m.normal_stiffness = -1.0),
            ("tangent_stiffness", |m| m.tangent_stiffness = 0.0),
            ("tensile_strength", |m| m.tensile_strength = f64::NAN),
            ("compressive_yield", |m| m.compressive_yield = -1.0),
            ("stick_stress", |m| m.stick_stress = -1.0),
            ("peak_stress", |m| m.peak_stress = 7e6),
            ("peak_stress", |m| m.peak_stress = f64::INFINITY),
            ("peak_slip", |m| m.peak_slip = -1e-3),
            ("stick_stress", |m| m.peak_slip = 0.0),
            ("residual_stress", |m| m.residual_stress = 17e6),
            ("residual_slip", |m| m.residual_slip = 1e-3),
            ("residual_slip", |m| m.residual_slip = 1.00005e-3), // snap-back
            ("friction", |m| m.friction = -0.1),
            ("range", |m| m.range = 0.9),
            ("range", |m| m.range = f64::NAN),
        ];
        for (field, bad) in cases {
            let mut m = mat();
            bad(&mut m);
            match m.validate(Some(7)) {
                Err(FracasError::Scene { field: f, id, .. }) => {
                    assert_eq!(
                        (f.as_str(), id),
                        (format!("interface.{field}").as_str(), Some(7))
                    )
                }
                other => panic!("{field}: {other:?}"),
            }
        }
        // no hardening phase is fine when stick = peak
        let mut m = mat();
        m.peak_slip = 0.0;
        m.stick_stress = m.peak_stress;
        assert!(m.validate(None).is_ok());
    }

    #[test]
    fn defaults_are_the_model_code_bond_slip_curve() {
        let m = InterfaceMat::default_for(40e6, 0.012);
        m.validate(None).unwrap();
        let tau = 2.5 * 40f64.sqrt() * 1e6;
        assert!(close(m.peak_stress, tau, 1e-12 * tau));
        assert!(close(m.residual_stress, 0.4 * tau, 1e-12 * tau));
        // the break points (s1, τmax), (s2, τmax), (s3 = c_clear = 6 mm, τf) in total slip
        let kt = m.tangent_stiffness;
        assert!(close(m.stick_stress / kt, 1e-3, 1e-15));
        assert!(close(m.peak_stress / kt + m.peak_slip, 2e-3, 1e-15));
        assert!(close(m.residual_stress / kt + m.residual_slip, 6e-3, 1e-15));
        let p = InterfaceParams::new(&m, 1.0, 0.0);
        assert_eq!(yield_stress(&p, 0.0, 0.0), m.peak_stress);
        assert!(close(yield_stress(&p, m.peak_slip, 0.0), tau, 1e-9 * tau));
        assert!(close(yield_stress(&p, 1.0, 0.0), 0.4 * tau, 1e-9 * tau));
        // concrete: f_cm = 48 MPa, E = 21.5·4.8^(1/3) GPa; σ_t = σ_c = f_cm
        assert_eq!(m.compressive_yield, 48e6);
        assert_eq!(m.tensile_strength, 48e6);
        let e = 21.5e9 * 4.8f64.cbrt();
        assert!(close(
            m.normal_stiffness,
            2.0 * e / (1.2 * 0.012),
            1e-12 * e / 0.012
        ));
        InterfaceMat::default_for(70e6, 0.02)
            .validate(None)
            .unwrap();
    }
}
