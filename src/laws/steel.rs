//! Steel rebar beam links (the EUROPLEXUS DE/FE paper §4; docs/ARCHITECTURE.md §7): a bar is a row of steel DEs of
//! the bar's radius r, and consecutive DEs are joined by a beam link carrying traction–
//! compression, shear, bending and twist, with stiffnesses from the steel's E, ν and beam
//! theory, bilinear elasto-plastic with linear hardening, broken past the ultimate stress σr
//! or the rupture strain εmax. Bars are built by
//! `Scene::add_bar` and evaluated by [`crate::de::bonds::Bonds`].
//!
//! A link of length L0 (centre distance at creation) and circular section of radius r:
//! A = π·r², I = π·r⁴/4, J = 2·I, G = E/(2(1 + ν)) [m², m⁴, Pa], and
//! - axial: N = A·σ(ε), ε = (D − L0)/L0, σ elastic (E) up to σy, then of slope Et;
//! - shear: V = k_s·u_s, k_s = 12·E·I/L0³, u_s the relative transverse displacement of the
//!   link's midpoint (end rotations included: v2 − v1 − (ω1 + ω2) × (D/2)·n, integrated);
//! - bending: M = k_b·θ_b, k_b = E·I/L0, θ_b the relative rotation of the two DEs normal to n;
//! - twist: T = k_t·θ_t, k_t = G·J/L0, θ_t the relative rotation about n.
//!
//! V at the midpoint with its lever arm D/2 and M = k_b·θ_b are exactly the Euler–Bernoulli
//! beam element's end forces (V = 12EI/L³·(v2 − v1 − L/2·(θ1 + θ2)), M1 − V·L/2 = EI/L·(θ2 −
//! θ1)), so a DE bar under end loads reproduces the beam's deflections. Shear, bending and
//! twist are bilinear too: each generalized force F = k·(u − u_p) is bounded by Fy + k_h·α
//! (α the accumulated plastic displacement, k_h = k·Et/(E − Et)) by a radial return, with the
//! first-yield values Fy: σy·A (axial), σy/√3·A (shear), σy·I/r (bending), σy/√3·J/r (twist).
//! The stored vectors (u_s, θ_b and their plastic parts) are carried along with the link's
//! rotation as YADE's ScGeom carries a shear force (rotation by n_old × n and by the mean spin
//! about n_old).

use super::contact::Bodies;
use super::contact::FrictMat;
use crate::core::vec3::{add, cross, dot, norm2, scale, sub, V3};
use crate::state::energy::BondEnergy;
/// Reinforcing steel (this module): the DEs of a bar are joined
/// by the scene's beam links (`Scene::beams`, made by `Scene::add_bar`); against other
/// bodies a steel DE is a frictional sphere of Young's modulus E.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SteelMat {
    /// Name, for messages.
    pub name: String,
    /// Young's modulus E [Pa].
    pub young: f64,
    /// Poisson ratio ν (shear modulus G = E/(2(1 + ν)) of the twist stiffness) [-].
    pub poisson: f64,
    /// Density ρ [kg/m³] (`Scene::add_bar` lumps ρ·A·L per DE, the bar's own mass).
    pub density: f64,
    /// Yield stress σy [Pa].
    pub yield_stress: f64,
    /// Tangent (hardening) modulus Et after yield, 0 ≤ Et < E [Pa].
    pub tangent_modulus: f64,
    /// Ultimate stress σr ≥ σy: a link breaks when its axial stress reaches it [Pa].
    pub ultimate_stress: f64,
    /// Rupture strain εmax > 0: a link breaks past D_init·(1 + εmax) [-].
    pub rupture_strain: f64,
    /// Friction angle of steel contacts (with anything but its own bar neighbours) [rad].
    pub friction_angle: f64,
}

impl SteelMat {
    /// The FrictMat a steel DE behaves as in contacts: Young's modulus E, YADE's default
    /// ks/kn = 0.25 (`ElastMat.poisson`), the steel's friction angle.
    pub fn as_frict(&self) -> FrictMat {
        FrictMat {
            name: self.name.clone(),
            young: self.young,
            poisson: 0.25,
            friction_angle: self.friction_angle,
            density: self.density,
        }
    }
}

/// Constants of one beam link.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamParams {
    /// Length at creation L0 [m].
    pub l0: f64,
    /// Section A [m²].
    pub area: f64,
    /// Young's modulus E [Pa].
    pub young: f64,
    /// Shear, bending and twist stiffnesses k_s [N/m], k_b, k_t [N·m/rad].
    pub ks: f64,
    /// See `ks`.
    pub kb: f64,
    /// See `ks`.
    pub kt: f64,
    /// First-yield axial stress σy [Pa].
    pub sigma_y: f64,
    /// Hardening: tangent modulus over E, Et/E in [0, 1) [-].
    pub hardening: f64,
    /// Ultimate stress σr [Pa] (rupture in tension).
    pub sigma_r: f64,
    /// Rupture strain εmax [-].
    pub eps_max: f64,
    /// First-yield shear force [N], bending moment and torque [N·m].
    pub shear_y: f64,
    /// See `shear_y`.
    pub moment_y: f64,
    /// See `shear_y`.
    pub torque_y: f64,
}

impl BeamParams {
    /// A link of length `l0` [m] of a bar of radius `r` [m] of steel (E, ν, σy, Et, σr [Pa],
    /// εmax [-]).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        young: f64,
        poisson: f64,
        r: f64,
        l0: f64,
        sigma_y: f64,
        tangent: f64,
        sigma_r: f64,
        eps_max: f64,
    ) -> Self {
        let area = std::f64::consts::PI * r * r;
        let inertia = 0.25 * std::f64::consts::PI * r.powi(4);
        let polar = 2.0 * inertia;
        let shear_modulus = young / (2.0 * (1.0 + poisson));
        let tau_y = sigma_y / 3f64.sqrt();
        BeamParams {
            l0,
            area,
            young,
            ks: 12.0 * young * inertia / l0.powi(3),
            kb: young * inertia / l0,
            kt: shear_modulus * polar / l0,
            sigma_y,
            hardening: tangent / young,
            sigma_r,
            eps_max,
            shear_y: tau_y * area,
            moment_y: sigma_y * inertia / r,
            torque_y: tau_y * polar / r,
        }
    }

    /// Axial stiffness E·A/L0 [N/m].
    pub fn kn(&self) -> f64 {
        self.young * self.area / self.l0
    }

    /// Plastic modulus of a spring of stiffness k: k·h/(1 − h), h = Et/E.
    fn plastic(&self, k: f64) -> f64 {
        k * self.hardening / (1.0 - self.hardening)
    }
}

/// History of one beam link.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamState {
    /// Normal at the previous evaluation [-].
    pub normal: V3,
    /// Midpoint shear displacement u_s and its plastic part [m].
    pub shear: V3,
    /// See `shear`.
    pub shear_p: V3,
    /// Relative bending rotation θ_b and its plastic part [rad].
    pub bend: V3,
    /// See `bend`.
    pub bend_p: V3,
    /// Relative twist θ_t and its plastic part [rad].
    pub twist: f64,
    /// See `twist`.
    pub twist_p: f64,
    /// Plastic axial strain [-].
    pub eps_p: f64,
    /// Accumulated plastic displacements (hardening variables) of axial (strain), shear [m],
    /// bending and twist [rad].
    pub hardened: [f64; 4],
    /// Axial stress at the last evaluation (tension positive) [Pa].
    pub stress: f64,
    /// Evaluated at least once.
    pub started: bool,
    /// Broken.
    pub broken: bool,
}

/// Forces and torques of one evaluation: `f` on body 1 (−f on body 2), torques on each body.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BeamForce {
    /// Force on body 1 [N].
    pub f: V3,
    /// Torque on body 1 [N·m].
    pub t1: V3,
    /// Torque on body 2 [N·m].
    pub t2: V3,
    /// Axial force N (tension positive) [N].
    pub axial: f64,
    /// Axial stress N/A [Pa].
    pub stress: f64,
}

/// How a beam link broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BeamRupture {
    /// The axial stress reached σr.
    Stress,
    /// The strain passed εmax.
    Strain,
}

/// The beam links of the bars, for a [`crate::de::bonds::Bonds`] store.
#[derive(Debug)]
pub struct BeamLaw;

impl crate::laws::BondLaw for BeamLaw {
    type Params = BeamParams;
    type State = BeamState;
    type Mode = BeamRupture;
    const NAME: &'static str = "steel beam links";

    fn broken(s: &BeamState) -> bool {
        s.broken
    }

    fn evaluate(
        n: V3,
        d: f64,
        _r1: f64,
        _r2: f64,
        b: &Bodies,
        p: &BeamParams,
        s: &mut BeamState,
        dt: f64,
    ) -> (super::BondForce, BondEnergy, Option<BeamRupture>) {
        let (f, e, r) = beam_link(n, d, b, p, s, dt);
        (
            super::BondForce {
                f: f.f,
                t1: f.t1,
                t2: f.t2,
            },
            e,
            r,
        )
    }

    fn stiffness(p: &BeamParams, d: f64, _r1: f64, _r2: f64) -> crate::laws::BondStiffness {
        crate::laws::BondStiffness {
            kn: p.kn(),
            ks: p.ks,
            arms: [0.5 * d, 0.5 * d],
            k_bend: p.kb,
            k_twist: p.kt,
        }
    }

    fn joins(m1: u32, m2: u32, mats: &[super::Material], _: &BeamParams) -> bool {
        m1 == m2 && matches!(mats[m1 as usize], super::Material::Steel(_))
    }
}

/// Radial return of a generalized spring: trial k·(u − u_p) against Fy + k_h·α; updates u_p
/// and α, returns the force and the plastic work F·Δu_p of this return.
fn radial_return(k: f64, kh: f64, fy: f64, u: V3, up: &mut V3, alpha: &mut f64) -> (V3, f64) {
    let trial = scale(sub(u, *up), k);
    let mag = norm2(trial).sqrt();
    let excess = mag - (fy + kh * *alpha);
    if excess <= 0.0 || mag == 0.0 {
        return (trial, 0.0);
    }
    let dg = excess / (k + kh);
    let m = scale(trial, 1.0 / mag);
    *up = add(*up, scale(m, dg));
    *alpha += dg;
    (scale(m, mag - k * dg), (mag - k * dg) * dg)
}

/// Carries a vector stored in the link frame along with the frame's rotation.
#[inline]
fn carry(v: V3, orth: V3, twist: V3) -> V3 {
    let v = sub(v, cross(v, orth));
    sub(v, cross(v, twist))
}

/// Evaluates an intact beam link of unit normal `n` (from 1 to 2) at centre distance `d`;
/// returns the forces, the energy terms (elastic ½N²/(EA/L0) + ½|V|²/k_s + ½|M|²/k_b +
/// ½T²/k_t, the plastic work F·Δu_p of this step's returns, and on rupture what the link
/// stored as fracture) and the rupture if it broke now (the forces are then zero).
pub fn beam_link(
    n: V3,
    d: f64,
    b: &Bodies,
    p: &BeamParams,
    s: &mut BeamState,
    dt: f64,
) -> (BeamForce, BondEnergy, Option<BeamRupture>) {
    if s.started {
        let orth = cross(s.normal, n);
        let spin = scale(s.normal, dt * 0.5 * dot(s.normal, add(b.w1, b.w2)));
        s.shear = carry(s.shear, orth, spin);
        s.shear_p = carry(s.shear_p, orth, spin);
        s.bend = carry(s.bend, orth, spin);
        s.bend_p = carry(s.bend_p, orth, spin);
        // midpoint relative velocity and relative spin, their parts across and along n
        let vm = sub(sub(b.v2, b.v1), cross(add(b.w1, b.w2), scale(n, 0.5 * d)));
        s.shear = add(s.shear, scale(sub(vm, scale(n, dot(n, vm))), dt));
        let dw = scale(sub(b.w2, b.w1), dt);
        let along = dot(n, dw);
        s.twist += along;
        s.bend = add(s.bend, sub(dw, scale(n, along)));
    }
    s.normal = n;
    s.started = true;
    // axial: 1-D return mapping in strain
    let eps = (d - p.l0) / p.l0;
    let h_mod = p.young * p.hardening / (1.0 - p.hardening);
    let trial = p.young * (eps - s.eps_p);
    let excess = trial.abs() - (p.sigma_y + h_mod * s.hardened[0]);
    let mut e = BondEnergy::default();
    let sigma = if excess > 0.0 {
        let dg = excess / (p.young + h_mod);
        s.eps_p += dg * trial.signum();
        s.hardened[0] += dg;
        let sigma = trial - p.young * dg * trial.signum();
        e.plastic += sigma.abs() * p.area * p.l0 * dg;
        sigma
    } else {
        trial
    };
    s.stress = sigma;
    let axial = sigma * p.area;
    let [_, ref mut hs, ref mut hb, ref mut ht] = s.hardened;
    let (v, wv) = radial_return(
        p.ks,
        p.plastic(p.ks),
        p.shear_y,
        s.shear,
        &mut s.shear_p,
        hs,
    );
    let (m, wm) = radial_return(p.kb, p.plastic(p.kb), p.moment_y, s.bend, &mut s.bend_p, hb);
    let mut tp = [s.twist_p, 0.0, 0.0];
    let (t, wt) = radial_return(
        p.kt,
        p.plastic(p.kt),
        p.torque_y,
        [s.twist, 0.0, 0.0],
        &mut tp,
        ht,
    );
    let t = t[0];
    s.twist_p = tp[0];
    e.plastic += wv + wm + wt;
    e.elastic = 0.5 * axial * axial / p.kn()
        + 0.5 * norm2(v) / p.ks
        + 0.5 * norm2(m) / p.kb
        + 0.5 * t * t / p.kt;
    let rupture = if sigma >= p.sigma_r {
        Some(BeamRupture::Stress)
    } else if eps > p.eps_max {
        Some(BeamRupture::Strain)
    } else {
        None
    };
    if rupture.is_some() {
        s.broken = true;
        s.stress = 0.0;
        e.fracture = e.elastic;
        e.elastic = 0.0;
        return (BeamForce::default(), e, rupture);
    }
    // on body 1: pulled along n in tension, dragged along the shear displacement of body 2
    let f = add(scale(n, axial), v);
    let lever = cross(scale(n, 0.5 * d), v);
    let moment = add(m, scale(n, t));
    (
        BeamForce {
            f,
            t1: add(lever, moment),
            t2: sub(lever, moment),
            axial,
            stress: sigma,
        },
        e,
        None,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.004; // bar of 8 mm
    const STILL: Bodies = Bodies {
        v1: [0.0; 3],
        w1: [0.0; 3],
        v2: [0.0; 3],
        w2: [0.0; 3],
    };

    fn steel() -> BeamParams {
        // E 200 GPa, ν 0.3, σy 500 MPa, Et = E/200, σr 600 MPa, εmax 0.1; link length 2R
        // (σ reaches 597.5 MPa at εmax: this steel breaks by strain)
        BeamParams::new(200e9, 0.3, R, 2.0 * R, 500e6, 1e9, 600e6, 0.1)
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn stiffnesses_are_those_of_beam_theory() {
        let p = steel();
        let (a, i) = (
            std::f64::consts::PI * R * R,
            std::f64::consts::PI * R.powi(4) / 4.0,
        );
        let l = 2.0 * R;
        assert!(close(p.kn(), 200e9 * a / l, 1e-15));
        assert!(close(p.ks, 12.0 * 200e9 * i / l.powi(3), 1e-15));
        assert!(close(p.kb, 200e9 * i / l, 1e-15));
        assert!(close(p.kt, 200e9 / 2.6 * 2.0 * i / l, 1e-15));
    }

    #[test]
    fn axial_bilinear_with_hardening_unloading_and_rupture_at_eps_max() {
        let p = steel();
        let mut s = BeamState::default();
        let n = [1.0, 0.0, 0.0];
        let eps_y = p.sigma_y / p.young;
        let et = p.hardening * p.young;
        // elastic below σy
        let (f, _, r) = beam_link(n, p.l0 * (1.0 + 0.5 * eps_y), &STILL, &p, &mut s, 1e-6);
        assert!(
            r.is_none() && close(f.stress, 0.5 * p.sigma_y, 1e-12) && close(f.f[0], f.axial, 0.0)
        );
        // hardening branch: σ = σy + Et·(ε − εy)
        let eps = 3.0 * eps_y;
        let mut last = 0.0;
        for k in 1..=100 {
            let e = 0.5 * eps_y + (eps - 0.5 * eps_y) * k as f64 / 100.0;
            let (f, _, _) = beam_link(n, p.l0 * (1.0 + e), &STILL, &p, &mut s, 1e-6);
            let expect = if e <= eps_y {
                p.young * e
            } else {
                p.sigma_y + et * (e - eps_y)
            };
            assert!(
                close(f.stress, expect, 1e-9),
                "ε {e}: σ {} vs {expect}",
                f.stress
            );
            last = f.stress;
        }
        // unloading with slope E leaves the plastic strain ε − σ/E
        let eps_p = eps - last / p.young;
        assert!(close(s.eps_p, eps_p, 1e-12));
        let (f, _, _) = beam_link(n, p.l0 * (1.0 + eps_p), &STILL, &p, &mut s, 1e-6);
        assert!(
            f.stress.abs() < 1e-6 * p.sigma_y,
            "unloaded to zero stress at the plastic strain: {}",
            f.stress
        );
        // compression yields symmetrically (kinematic part none: isotropic hardening)
        let (f, _, _) = beam_link(
            n,
            p.l0 * (1.0 + eps_p - 0.5 * eps_y),
            &STILL,
            &p,
            &mut s,
            1e-6,
        );
        assert!(close(f.stress, -0.5 * p.sigma_y, 1e-9));
        // rupture past εmax (σ stays below σr up to it with this hardening)
        let mut s = BeamState::default();
        let (f, _, r) = beam_link(n, p.l0 * 1.099, &STILL, &p, &mut s, 1e-6);
        assert!(r.is_none() && f.stress < p.sigma_r && !s.broken);
        let (f, _, r) = beam_link(n, p.l0 * 1.1001, &STILL, &p, &mut s, 1e-6);
        assert_eq!(r, Some(BeamRupture::Strain));
        assert!(f == BeamForce::default() && s.broken);
    }

    #[test]
    fn ultimate_stress_breaks_before_eps_max_with_strong_hardening() {
        // Et = E/10: σ reaches σr = 600 MPa at ε = εy + 100 MPa/20 GPa = 0.0075
        let p = BeamParams::new(200e9, 0.3, R, 2.0 * R, 500e6, 20e9, 600e6, 0.1);
        let mut s = BeamState::default();
        let n = [0.0, 0.0, 1.0];
        let mut broke = None;
        for k in 1..=2000 {
            let e = 0.01 * k as f64 / 2000.0;
            if let (_, _, Some(r)) = beam_link(n, p.l0 * (1.0 + e), &STILL, &p, &mut s, 1e-6) {
                broke = Some((e, r));
                break;
            }
        }
        let (e, r) = broke.expect("it breaks");
        assert_eq!(r, BeamRupture::Stress);
        assert!((e - 0.0075).abs() < 1e-5, "broke at ε {e}");
    }

    #[test]
    fn end_rotation_gives_the_beam_element_shear_and_moments() {
        // body 2 turns by θ about z (small): the Euler–Bernoulli element with v = 0, θ1 = 0,
        // θ2 = θ needs end loads K·u = EI/L³·(6Lθ, 2L²θ, −6Lθ, 4L²θ) (V1, M1, V2, M2); the link
        // exerts their opposites on the bodies
        let p = steel();
        let mut s = BeamState::default();
        let n = [1.0, 0.0, 0.0];
        let l = p.l0;
        beam_link(n, l, &STILL, &p, &mut s, 1e-6);
        let theta = 1e-4;
        let steps = 100;
        let dt = 1e-6;
        let b = Bodies {
            w2: [0.0, 0.0, theta / (steps as f64 * dt)],
            ..STILL
        };
        let mut f = BeamForce::default();
        for _ in 0..steps {
            f = beam_link(n, l, &b, &p, &mut s, dt).0;
        }
        let ei = p.kb * l;
        assert!(
            close(f.f[1], -6.0 * ei / (l * l) * theta, 1e-9),
            "force on body 1 {}",
            f.f[1]
        );
        assert!(
            close(f.t1[2], -2.0 * ei / l * theta, 1e-9),
            "torque on body 1 {}",
            f.t1[2]
        );
        assert!(
            close(f.t2[2], -4.0 * ei / l * theta, 1e-9),
            "torque on body 2 {}",
            f.t2[2]
        );
        assert!(f.f[0].abs() < 1e-12 && f.f[2].abs() < 1e-12);
        // equilibrium of the link: Σ moments about body 1 = 0
        let m_total = f.t1[2] + f.t2[2] + l * (-f.f[1]);
        assert!(m_total.abs() < 1e-9 * ei / l * theta, "{m_total}");
    }

    #[test]
    fn transverse_offset_gives_the_beam_element_shear_and_moments() {
        // body 2 moves by δ along y without turning: K·u = EI/L³·(−12δ, −6Lδ, 12δ, −6Lδ)
        let p = steel();
        let mut s = BeamState::default();
        let l = p.l0;
        beam_link([1.0, 0.0, 0.0], l, &STILL, &p, &mut s, 1e-6);
        let (delta, steps, dt) = (1e-7 * l, 100, 1e-6);
        let b = Bodies {
            v2: [0.0, delta / (steps as f64 * dt), 0.0],
            ..STILL
        };
        let mut f = BeamForce::default();
        for k in 1..=steps {
            let y = delta * k as f64 / steps as f64;
            let d = (l * l + y * y).sqrt();
            f = beam_link([l / d, y / d, 0.0], d, &b, &p, &mut s, dt).0;
        }
        let ei = p.kb * l;
        assert!(
            close(f.f[1], 12.0 * ei / l.powi(3) * delta, 1e-6),
            "force on body 1 {}",
            f.f[1]
        );
        assert!(
            close(f.t1[2], 6.0 * ei / (l * l) * delta, 1e-6),
            "torque on body 1 {}",
            f.t1[2]
        );
        assert!(
            close(f.t2[2], 6.0 * ei / (l * l) * delta, 1e-6),
            "torque on body 2 {}",
            f.t2[2]
        );
    }

    #[test]
    fn bending_is_bilinear() {
        let p = steel();
        let mut s = BeamState::default();
        let n = [1.0, 0.0, 0.0];
        beam_link(n, p.l0, &STILL, &p, &mut s, 1e-6);
        // the ends turn opposite ways (pure bending, no shear): M = k_b·θ, θ = θ2 − θ1, until M_y
        let dt = 1e-6;
        let rate = 0.01 * p.moment_y / p.kb / dt;
        let b = Bodies {
            w1: [0.0, -0.5 * rate, 0.0],
            w2: [0.0, 0.5 * rate, 0.0],
            ..STILL
        };
        let kh = p.kb * p.hardening / (1.0 - p.hardening);
        for k in 1..=300 {
            let f = beam_link(n, p.l0, &b, &p, &mut s, dt).0;
            let theta = rate * dt * k as f64;
            let m = -f.t2[1];
            let expect = if p.kb * theta <= p.moment_y {
                p.kb * theta
            } else {
                p.moment_y + kh * (p.kb * theta - p.moment_y) / (p.kb + kh)
            };
            assert!(close(m, expect, 1e-9), "θ {theta}: M {m} vs {expect}");
            assert!(
                f.f.iter().all(|x| x.abs() < 1e-9 * p.shear_y),
                "no shear in pure bending"
            );
        }
    }

    #[test]
    fn twist_and_its_plastic_limit() {
        let p = steel();
        let mut s = BeamState::default();
        let n = [0.0, 1.0, 0.0];
        beam_link(n, p.l0, &STILL, &p, &mut s, 1e-6);
        let dt = 1e-6;
        // elastic twist φ: T = GJ/L·φ about n
        let phi = 0.2 * p.torque_y / p.kt;
        let b = Bodies {
            w2: [0.0, phi / (10.0 * dt), 0.0],
            ..STILL
        };
        let mut f = BeamForce::default();
        for _ in 0..10 {
            f = beam_link(n, p.l0, &b, &p, &mut s, dt).0;
        }
        assert!(
            close(-f.t2[1], p.kt * phi, 1e-9),
            "T {} vs {}",
            -f.t2[1],
            p.kt * phi
        );
        // past the yield torque it hardens with k_t·h/(1 − h) per radian of plastic twist
        for _ in 0..100 {
            f = beam_link(n, p.l0, &b, &p, &mut s, dt).0;
        }
        let total = 110.0 * phi / 10.0;
        let kh = p.kt * p.hardening / (1.0 - p.hardening);
        let plastic = (p.kt * total - p.torque_y) / (p.kt + kh);
        assert!(
            close(-f.t2[1], p.torque_y + kh * plastic, 1e-9),
            "T {}",
            -f.t2[1]
        );
        assert!(close(s.twist_p, plastic, 1e-9));
    }
}
