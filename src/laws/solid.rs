//! Continuum materials of the finite elements: isotropic linear elasticity and J2
//! elasto-plasticity with isotropic hardening (linear or tabulated), an optional
//! Cowper–Symonds rate factor and an optional erosion strain. Pure kernels at one integration
//! point: a strain increment in, the updated stress and history out.
//!
//! Conventions: Voigt order (xx, yy, zz, yz, xz, xy), strains with engineering shears
//! (γ = 2ε), stresses [Pa], the stress already rotated into the current frame by the element
//! (objective update); hypoelastic.
//!
//! **3D** ([`Prepared::update`]; Simo & Hughes, *Computational Inelasticity*, §3.3): elastic
//! trial σ_tr = σ_n + C:Δε, its deviator s_tr and σ_eq,tr = √(3/2·s_tr:s_tr); if
//! σ_eq,tr > R·σ_y(ε̄_p,n), the radial return s_{n+1} = (1 − 3μΔε̄_p/σ_eq,tr)·s_tr (the
//! pressure unchanged) with Δε̄_p solving σ_eq,tr − 3μΔε̄_p = R·σ_y(ε̄_p,n + Δε̄_p): closed
//! form for the linear law, Δε̄_p = (σ_eq,tr − R(σ_y0 + Hε̄_p,n))/(3μ + RH); for a table
//! (piecewise linear, flat after the last row) the residual is linear on each segment, so the
//! root is found exactly by walking the segments (no iteration).
//!
//! **Plane stress** ([`Prepared::update_plane_stress`], shell integration points, σ_zz = 0):
//! the in-plane trial with the plane-stress matrix E/(1 − ν²)·[1 ν 0; ν 1 0; 0 0 (1 − ν)/2],
//! then the exact return of Simo & Taylor (1986) (Simo & Hughes §3.4): in the eigenbasis of
//! P, σ11 + σ22 scales by 1/(1 + EΔγ/(3(1 − ν))), σ22 − σ11 and σ12 by 1/(1 + 2μΔγ); Δγ
//! solves ½ξ(Δγ) = ⅓R²σ_y²(ε̄_p,n + √(2ξ/3)·Δγ) with
//! ξ = (σ11+σ22)²_tr/(6(1 + EΔγ/(3(1−ν)))²) + (½(σ22−σ11)²_tr + 2σ12²_tr)/(1 + 2μΔγ)²,
//! written φ(Δγ) = √ξ − √(2/3)·R·σ_y = 0 (the same root; φ decreasing, and convex for linear
//! hardening, nearer linear than Simo–Taylor's ½ξ − ⅓R²σ_y²): a Newton iteration kept inside
//! the bracket [0, (√(3ξ_tr/2)/(Rσ_y,n) − 1)·3(1−ν)/E] (bisection when a step leaves it), at
//! most 200 iterations, started from the root of the radial approximation
//! √ξ ≈ √ξ_tr/(1 + k̄Δγ), k̄ = (E/(3(1−ν))·ξ_a + 2μ·ξ_b)/ξ_tr (ξ_a, ξ_b the two terms of ξ_tr)
//! with σ_y linear from ε̄_p,n (exact when ξ_a or ξ_b is 0 with linear hardening; otherwise
//! 0.01–1 % off for increments of 0.1–0.2 yield strain, 1–5 % for 2–20 yield strains, so 3–5
//! evaluations against 6–9 from Δγ = 0, in a Python transcription); it stops on a step of
//! 1e-8 relative with linear hardening (quadratic convergence: the error left is ~1e-16),
//! 1e-15 with a table (whose kinks break the quadratic rate).
//! The transverse shears σ_yz, σ_xz are elastic (μ·γ) and outside the yield function (the
//! usual shell simplification: they are small where the membrane and bending yield).
//!
//! **Rate factor** (Cowper–Symonds): R = 1 + (ε̇/D)^{1/q} with ε̇ = √(2/3·Δe:Δe)/dt the
//! equivalent deviatoric total strain rate of the increment (tensor shears γ/2), explicit
//! (from the increment, not iterated with the return); R = 1 without a law, for dt = 0 or
//! ε̇ = 0. In plane stress Δe is the in-plane increment with the isochoric Δε_zz =
//! −(Δε_xx + Δε_yy) (ε_zz is not known before the return) and without the transverse shears.
//!
//! **Plastic work** returned by the updates [J/m³]: D = ½(σ_n + σ_{n+1}):Δε_p with Δε_p the
//! increment's plastic strain (3D: Δε̄_p·(3/2)s_tr/σ_eq,tr; plane stress: Δγ·P·σ_{n+1}). With
//! the trapezoidal internal work ½(σ_n + σ_{n+1}):Δε of the element it closes the balance
//! exactly, W_int = ½σ:C⁻¹:σ + ΣD (½(σ_n + σ_{n+1}):C⁻¹(σ_{n+1} − σ_n) is the elastic energy
//! change); on a proportional path from the yield surface it is the mid-increment rule
//! ½(R·σ_y,n + R·σ_y,n+1)·Δε̄_p, exact for linear hardening; it is ≥ 0 for non-softening
//! laws.
//!
//! **Erosion** ([`Prepared::eroded`]): a point has failed when ε̄_p ≥ the erosion strain.

use crate::core::error::{FracasError, Result};
use crate::core::lanes::Real;
use serde::{Deserialize, Serialize};

/// A symmetric 3×3 tensor in Voigt order (xx, yy, zz, yz, xz, xy); strains with engineering
/// shears [-], stresses [Pa].
pub type Voigt = [f64; 6];

/// Isotropic hardening: the yield stress as a function of the equivalent plastic strain ε̄_p.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind")]
pub enum Hardening {
    /// σ_y = σ_y0 + H·ε̄_p with the plastic modulus H = E·E_t/(E − E_t) (E_t the tangent
    /// modulus of the bilinear uniaxial curve) [Pa].
    Linear {
        /// Plastic modulus H ≥ 0 [Pa].
        modulus: f64,
    },
    /// σ_y(ε̄_p) interpolated linearly in a table of (ε̄_p, σ_y) rows, the first at ε̄_p = 0
    /// with σ_y = the yield stress, ε̄_p increasing, σ_y non-decreasing; flat after the last row.
    Table {
        /// Equivalent plastic strains, from 0, increasing [-].
        plastic_strain: Vec<f64>,
        /// Yield stresses at those strains [Pa].
        stress: Vec<f64>,
    },
}

/// Cowper–Symonds rate factor: σ_y ← σ_y·(1 + (ε̇_eq/D)^{1/q}) (Jones, *Structural Impact*;
/// mild steel D = 40.4 s⁻¹, q = 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CowperSymonds {
    /// D > 0 [1/s].
    pub d: f64,
    /// q > 0 [-].
    pub q: f64,
}

/// J2 plasticity of a solid material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct J2 {
    /// Initial yield stress σ_y0 > 0 [Pa].
    pub yield_stress: f64,
    /// Hardening law.
    pub hardening: Hardening,
    /// Optional rate factor.
    #[serde(default)]
    pub rate: Option<CowperSymonds>,
    /// Equivalent plastic strain at which an integration point fails (None: never) [-]; an
    /// element erodes when all its points have failed.
    #[serde(default)]
    pub erosion_strain: Option<f64>,
}

/// A continuum material of the finite elements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolidMat {
    /// Name in reports.
    #[serde(default)]
    pub name: String,
    /// Density ρ > 0 [kg/m³].
    pub density: f64,
    /// Young's modulus E > 0 [Pa].
    pub young: f64,
    /// Poisson's ratio ν in (−1, 0.5) [-].
    pub poisson: f64,
    /// J2 plasticity; None: linear elastic.
    #[serde(default)]
    pub plasticity: Option<J2>,
}

/// History of one integration point: the stress and the equivalent plastic strain.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PointState {
    /// Cauchy stress [Pa].
    pub stress: Voigt,
    /// Equivalent plastic strain ε̄_p [-].
    pub plastic_strain: f64,
}

/// A material's constants as the kernels use them, computed once per element group
/// ([`SolidMat::prepare`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// Density [kg/m³].
    pub density: f64,
    /// Young's modulus [Pa].
    pub young: f64,
    /// Poisson's ratio [-].
    pub poisson: f64,
    /// Lamé λ [Pa].
    pub lambda: f64,
    /// Shear modulus μ [Pa].
    pub mu: f64,
    /// Plasticity, if any.
    pub j2: Option<J2>,
    /// Plane-stress modulus E/(1 − ν²) [Pa].
    pub plate_modulus: f64,
}

impl Prepared {
    /// Dilatational wave speed c_d = √((λ + 2μ)/ρ) [m/s].
    pub fn wave_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.mu) / self.density).sqrt()
    }
}

impl SolidMat {
    /// A linear elastic material.
    pub fn elastic(density: f64, young: f64, poisson: f64) -> SolidMat {
        SolidMat {
            name: String::new(),
            density,
            young,
            poisson,
            plasticity: None,
        }
    }

    /// The constants the kernels use.
    pub fn prepare(&self) -> Prepared {
        let (e, nu) = (self.young, self.poisson);
        Prepared {
            density: self.density,
            young: e,
            poisson: nu,
            lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            mu: e / (2.0 * (1.0 + nu)),
            j2: self.plasticity.clone(),
            plate_modulus: e / (1.0 - nu * nu),
        }
    }

    /// Dilatational wave speed c_d = √((λ + 2μ)/ρ) [m/s].
    pub fn wave_speed(&self) -> f64 {
        self.prepare().wave_speed()
    }

    /// Plate wave speed c_p = √(E/(ρ·(1 − ν²))) (shells) [m/s].
    pub fn plate_wave_speed(&self) -> f64 {
        (self.young / (self.density * (1.0 - self.poisson * self.poisson))).sqrt()
    }

    /// Checks every value the kernels rely on; the error names `field`.`member` (e.g.
    /// `solid.young`, `solid.plasticity.hardening.stress[2]`), the item `id` and the value.
    pub fn validate(&self, field: &str, id: Option<u64>) -> Result<()> {
        let err = |name: &str, v: &dyn std::fmt::Display, expected: String| {
            Err(FracasError::scene(
                format!("{field}.{name}"),
                id,
                v,
                expected,
            ))
        };
        let positive = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                err(name, &v, "a finite value > 0".into())
            }
        };
        positive("density", self.density)?;
        positive("young", self.young)?;
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return err("poisson", &self.poisson, "a value in (-1, 0.5)".into());
        }
        let Some(j) = &self.plasticity else {
            return Ok(());
        };
        let sy = j.yield_stress;
        positive("plasticity.yield_stress", sy)?;
        match &j.hardening {
            Hardening::Linear { modulus } => {
                if !(modulus.is_finite() && *modulus >= 0.0) {
                    return err(
                        "plasticity.hardening.modulus",
                        modulus,
                        "a finite value >= 0 [Pa]".into(),
                    );
                }
            }
            Hardening::Table {
                plastic_strain: e,
                stress: s,
            } => {
                let (ne, ns) = (e.len(), s.len());
                if ne == 0 {
                    return err(
                        "plasticity.hardening.plastic_strain length",
                        &0,
                        "at least 1 row".into(),
                    );
                }
                if ns != ne {
                    return err(
                        "plasticity.hardening.stress length",
                        &ns,
                        format!("{ne} entries, one per plastic_strain row"),
                    );
                }
                for (i, &v) in e.iter().enumerate() {
                    let name = format!("plasticity.hardening.plastic_strain[{i}]");
                    if !v.is_finite() {
                        return err(&name, &v, "a finite value".into());
                    }
                    if i == 0 && v != 0.0 {
                        return err(&name, &v, "0 (the first row is the initial yield)".into());
                    }
                    if i > 0 && !(v > e[i - 1]) {
                        return err(
                            &name,
                            &v,
                            format!(
                                "a value > plastic_strain[{}] = {:e} (strictly increasing)",
                                i - 1,
                                e[i - 1]
                            ),
                        );
                    }
                }
                for (i, &v) in s.iter().enumerate() {
                    let name = format!("plasticity.hardening.stress[{i}]");
                    if !v.is_finite() {
                        return err(&name, &v, "a finite value [Pa]".into());
                    }
                    if i > 0 && !(v >= s[i - 1]) {
                        return err(
                            &name,
                            &v,
                            format!(
                                "a value >= stress[{}] = {:e} Pa (non-decreasing)",
                                i - 1,
                                s[i - 1]
                            ),
                        );
                    }
                }
                let last = s[ns - 1];
                if sy > last {
                    return err(
                        "plasticity.yield_stress",
                        &sy,
                        format!(
                            "a value <= the tabulated curve's end, stress[{}] = {last:e} Pa",
                            ns - 1
                        ),
                    );
                }
                if s[0] != sy {
                    return err(
                        "plasticity.hardening.stress[0]",
                        &s[0],
                        format!("the yield stress, {sy:e} Pa (the first row is the initial yield)"),
                    );
                }
            }
        }
        if let Some(r) = &j.rate {
            positive("plasticity.rate.d", r.d)?;
            positive("plasticity.rate.q", r.q)?;
        }
        if let Some(ef) = j.erosion_strain {
            positive("plasticity.erosion_strain", ef)?;
        }
        Ok(())
    }
}

impl Hardening {
    /// The yield stress σ_y(ε̄_p) and its slope dσ_y/dε̄_p at `ep` (the right-hand slope at a
    /// table row; 0 after the last row), `sy0` the initial yield stress [Pa].
    #[inline]
    pub fn at(&self, sy0: f64, ep: f64) -> (f64, f64) {
        match self {
            Hardening::Linear { modulus } => (sy0 + modulus * ep, *modulus),
            Hardening::Table {
                plastic_strain: e,
                stress: s,
            } => {
                let n = e.len().min(s.len());
                if n == 0 {
                    return (sy0, 0.0);
                }
                // the row k with e[k] <= ep < e[k+1] (0 below the first row)
                let k = e[..n].partition_point(|&x| x <= ep).saturating_sub(1);
                if k + 1 >= n {
                    return (s[n - 1], 0.0);
                }
                let h = (s[k + 1] - s[k]) / (e[k + 1] - e[k]);
                (s[k] + h * (ep - e[k]), h)
            }
        }
    }
}

/// The Cowper–Symonds factor 1 + (ε̇/D)^{1/q} of the equivalent strain rate `rate` [1/s]; 1
/// without a law or for a rate ≤ 0 (or not finite).
#[inline]
fn rate_factor(cs: Option<&CowperSymonds>, rate: f64) -> f64 {
    match cs {
        Some(c) if rate > 0.0 && rate.is_finite() => 1.0 + (rate / c.d).powf(1.0 / c.q),
        _ => 1.0,
    }
}

/// Contraction a:b of two symmetric tensors given as stresses in Voigt order (shears are
/// tensor components, counted twice).
#[inline(always)]
fn ddot<T: Real>(a: &[T; 6], b: &[T; 6]) -> T {
    a[0] * b[0]
        + a[1] * b[1]
        + a[2] * b[2]
        + T::splat(2.0) * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
}

/// σ ← σ + λ·tr(Δε)·I + 2μ·Δε (Voigt, engineering shears: μ·γ), on one number or lanes.
#[inline(always)]
pub fn hooke<T: Real>(lambda: f64, mu: f64, s: &mut [T; 6], de: &[T; 6]) {
    let (l, m2, m) = (T::splat(lambda), T::splat(2.0 * mu), T::splat(mu));
    let tr = de[0] + de[1] + de[2];
    s[0] = s[0] + (l * tr + m2 * de[0]);
    s[1] = s[1] + (l * tr + m2 * de[1]);
    s[2] = s[2] + (l * tr + m2 * de[2]);
    s[3] = s[3] + m * de[3];
    s[4] = s[4] + m * de[4];
    s[5] = s[5] + m * de[5];
}

impl Prepared {
    /// Updates the stress of point `s` by the strain increment `de` over `dt` [s] (3D, the
    /// stress already rotated into the current frame); returns the plastic work density of the
    /// increment ½(σ_n + σ_{n+1}):Δε_p [J/m³] (module doc). Elastic materials: Hooke's
    /// increment alone, no branch beyond the test of the plasticity.
    #[inline(always)]
    pub fn update(&self, s: &mut PointState, de: &Voigt, dt: f64) -> f64 {
        match &self.j2 {
            None => {
                hooke(self.lambda, self.mu, &mut s.stress, de);
                0.0
            }
            Some(j) => self.update_j2(j, s, de, dt),
        }
    }

    /// The yield stress and the hardening modulus of a J2 law with linear hardening and no
    /// rate effect: the return that runs on lanes ([`Prepared::j2_linear`]).
    #[inline(always)]
    pub fn linear_j2(&self) -> Option<(f64, f64)> {
        match self.j2.as_ref() {
            Some(J2 {
                yield_stress,
                hardening: Hardening::Linear { modulus },
                rate: None,
                ..
            }) => Some((*yield_stress, *modulus)),
            _ => None,
        }
    }

    /// The elastic trial σ_tr = σ + C:Δε of the stress `sn`, its pressure p, deviator s_tr and
    /// equivalent stress σ_eq = √(3/2·s_tr:s_tr), on one number or lanes.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn trial<T: Real>(&self, sn: &[T; 6], de: &[T; 6]) -> ([T; 6], T, [T; 6], T) {
        let mut t = *sn;
        hooke(self.lambda, self.mu, &mut t, de);
        let p = (t[0] + t[1] + t[2]) / T::splat(3.0);
        let dev = [t[0] - p, t[1] - p, t[2] - p, t[3], t[4], t[5]];
        let seq = (T::splat(1.5) * ddot(&dev, &dev)).sqrt();
        (t, p, dev, seq)
    }

    /// The J2 update with linear hardening σ_y = σ_y0 + h·ε̄_p and no rate effect (module doc)
    /// of the stress `s` and plastic strain `ep`, on one number or lanes (a lane that does not
    /// yield keeps its elastic trial): Δε̄_p = max(0, (σ_eq − σ_y)/(3μ + h)),
    /// σ = (1 − 3μΔε̄_p/σ_eq)·s_tr + p·I; returns the plastic work density (as
    /// [`Prepared::update`]).
    #[inline(always)]
    pub fn j2_linear<T: Real>(
        &self,
        sy0: f64,
        h: f64,
        s: &mut [T; 6],
        ep: &mut T,
        de: &[T; 6],
    ) -> T {
        let sn = *s;
        let (t, p, dev, seq) = self.trial(&sn, de);
        let sy = T::splat(sy0) + T::splat(h) * *ep;
        let yielding = seq.gt(sy);
        if !T::any(yielding) {
            *s = t;
            return T::splat(0.0);
        }
        let zero = T::splat(0.0);
        let dg = ((seq - sy) / (T::splat(3.0 * self.mu) + T::splat(h))).max(zero);
        let k = T::splat(1.0) - T::splat(3.0 * self.mu) * dg / seq;
        for i in 0..6 {
            let back = k * dev[i] + if i < 3 { p } else { zero };
            s[i] = T::select(yielding, back, t[i]);
        }
        *ep = T::select(yielding, *ep + dg, *ep);
        // Δε_p = Δε̄_p·(3/2)·s_tr/σ_eq,tr; σ_{n+1}:Δε_p = σ_eq,n+1·Δε̄_p (the pressure of σ_n
        // does not work on the deviatoric Δε_p)
        let w = T::splat(0.5) * dg * (k * seq + T::splat(1.5) * ddot(&sn, &dev) / seq);
        T::select(yielding, w, zero)
    }

    /// The 3D J2 update: elastic trial, radial return (module doc).
    #[inline(never)]
    fn update_j2(&self, j: &J2, s: &mut PointState, de: &Voigt, dt: f64) -> f64 {
        if let Some((sy0, h)) = self.linear_j2() {
            return self.j2_linear(sy0, h, &mut s.stress, &mut s.plastic_strain, de);
        }
        let m = self.mu;
        let tr = de[0] + de[1] + de[2];
        let sn = s.stress;
        let (t, p, dev, seq) = self.trial(&sn, de);
        let ep = s.plastic_strain;
        let (sy, _) = j.hardening.at(j.yield_stress, ep);
        if !(seq > sy) {
            s.stress = t;
            return 0.0;
        }
        let r = if j.rate.is_some() && dt > 0.0 {
            // equivalent deviatoric strain rate √(2/3·Δe:Δe)/dt, tensor shears γ/2
            let e3 = tr / 3.0;
            let (a, b, c) = (de[0] - e3, de[1] - e3, de[2] - e3);
            let ee = a * a + b * b + c * c + 0.5 * (de[3] * de[3] + de[4] * de[4] + de[5] * de[5]);
            rate_factor(j.rate.as_ref(), (2.0 / 3.0 * ee).sqrt() / dt)
        } else {
            1.0
        };
        if !(seq > r * sy) {
            s.stress = t;
            return 0.0;
        }
        let dg = self.radial_increment(j, seq, ep, r);
        let k = 1.0 - 3.0 * m * dg / seq;
        for i in 0..6 {
            s.stress[i] = k * dev[i] + if i < 3 { p } else { 0.0 };
        }
        s.plastic_strain = ep + dg;
        // Δε_p = Δε̄_p·(3/2)·s_tr/σ_eq,tr; σ_{n+1}:Δε_p = σ_eq,n+1·Δε̄_p (the pressure of σ_n
        // does not work on the deviatoric Δε_p)
        0.5 * dg * (k * seq + 1.5 * ddot(&sn, &dev) / seq)
    }

    /// Δε̄_p ≥ 0 solving σ_eq,tr − 3μΔε̄_p = r·σ_y(ε̄_p + Δε̄_p), exactly: closed form for the
    /// linear law, segment by segment for a table (g decreasing, linear on each segment).
    fn radial_increment(&self, j: &J2, seq: f64, ep: f64, r: f64) -> f64 {
        let m3 = 3.0 * self.mu;
        match &j.hardening {
            Hardening::Linear { modulus: h } => {
                ((seq - r * (j.yield_stress + h * ep)) / (m3 + r * h)).max(0.0)
            }
            Hardening::Table {
                plastic_strain: e,
                stress: s,
            } => {
                let n = e.len().min(s.len());
                let (mut sa, _) = j.hardening.at(j.yield_stress, ep);
                let mut a = ep;
                let mut k = e[..n].partition_point(|&x| x <= ep).saturating_sub(1);
                while k + 1 < n {
                    let (b, sb) = (e[k + 1], s[k + 1]);
                    if b > a {
                        let gb = seq - m3 * (b - ep) - r * sb;
                        if gb <= 0.0 {
                            let h = (s[k + 1] - s[k]) / (e[k + 1] - e[k]);
                            let ga = seq - m3 * (a - ep) - r * sa;
                            return (a - ep + ga / (m3 + r * h)).clamp(a - ep, b - ep);
                        }
                    }
                    a = a.max(b);
                    sa = sb;
                    k += 1;
                }
                // flat after the last row
                let ga = seq - m3 * (a - ep) - r * sa;
                (a - ep + ga / m3).max(a - ep)
            }
        }
    }

    /// Updates the stress of a shell integration point (plane stress, σ_zz = 0) by the strain
    /// increment `de` over `dt` [s]: de[0], de[1], de[5] (ε_xx, ε_yy, γ_xy) in-plane with the
    /// plane-stress elastic matrix and the Simo–Taylor return; de[3], de[4] (γ_yz, γ_xz) move
    /// the transverse shears elastically (μ·γ, outside the yield function); de[2] is ignored
    /// (ε_zz follows from σ_zz = 0). Returns the plastic work density ½(σ_n + σ_{n+1}):Δε_p
    /// [J/m³].
    #[inline(always)]
    pub fn update_plane_stress(&self, s: &mut PointState, de: &Voigt, dt: f64) -> f64 {
        let (ep_mod, nu, m) = (self.plate_modulus, self.poisson, self.mu);
        let sn = s.stress;
        let st = &mut s.stress;
        st[0] += ep_mod * (de[0] + nu * de[1]);
        st[1] += ep_mod * (de[1] + nu * de[0]);
        st[2] = 0.0;
        st[3] += m * de[3];
        st[4] += m * de[4];
        st[5] += m * de[5];
        match &self.j2 {
            None => 0.0,
            Some(j) => self.return_plane_stress(j, s, &sn, de, dt),
        }
    }

    /// The plane-stress return of Simo & Taylor (1986) from the trial state in `s` (module doc).
    #[inline(never)]
    fn return_plane_stress(
        &self,
        j: &J2,
        s: &mut PointState,
        sn: &Voigt,
        de: &Voigt,
        dt: f64,
    ) -> f64 {
        let (a, b, c) = (s.stress[0], s.stress[1], s.stress[5]);
        let seq2 = a * a - a * b + b * b + 3.0 * c * c;
        let ep = s.plastic_strain;
        let (sy, h0) = j.hardening.at(j.yield_stress, ep);
        if !(seq2 > sy * sy) {
            return 0.0;
        }
        let r = if j.rate.is_some() && dt > 0.0 {
            // in-plane deviatoric rate with the isochoric Δε_zz = −(Δε_xx + Δε_yy)
            let (x, y) = (de[0], de[1]);
            let ee = x * x + y * y + (x + y) * (x + y) + 0.5 * de[5] * de[5];
            rate_factor(j.rate.as_ref(), (2.0 / 3.0 * ee).sqrt() / dt)
        } else {
            1.0
        };
        let r2 = r * r;
        if !(seq2 > r2 * sy * sy) {
            return 0.0;
        }
        let (e, nu, g) = (self.young, self.poisson, self.mu);
        let k1 = e / (3.0 * (1.0 - nu));
        let k2 = 2.0 * g;
        let ca = (a + b) * (a + b) / 6.0;
        let cb = 0.5 * (b - a) * (b - a) + 2.0 * c * c;
        let s23 = (2.0f64 / 3.0).sqrt();
        // 1/(1 + k1Δγ), 1/(1 + k2Δγ) with one division
        let inverses = |x: f64| -> (f64, f64) {
            let (u, v) = (1.0 + k1 * x, 1.0 + k2 * x);
            let iuv = 1.0 / (u * v);
            (v * iuv, u * iuv)
        };
        // φ(Δγ) = √ξ − √(2/3)·r·σ_y(α), α = ε̄_p,n + √(2/3)·√ξ·Δγ (decreasing in Δγ), and the
        // Newton step φ/φ' = √ξ·φ/(−S − ⅔r·h·(ca/u³ + cb/v³)): with u = 1 + k1Δγ,
        // v = 1 + k2Δγ, S = k1·ca/u³ + k2·cb/v³, d√ξ/dΔγ = −S/√ξ and
        // dα/dΔγ = √(2/3)·(√ξ − Δγ·S/√ξ) = √(2/3)·(ca/u³ + cb/v³)/√ξ
        let phi = |x: f64| -> (f64, f64) {
            let (iu, iv) = inverses(x);
            let (au, bv) = (ca * iu * iu, cb * iv * iv);
            let rx = (au + bv).sqrt();
            let (pu, pv) = (au * iu, bv * iv);
            let (y, h) = j.hardening.at(j.yield_stress, ep + s23 * rx * x);
            let fx = rx - s23 * r * y;
            let den = -(k1 * pu + k2 * pv) - 2.0 / 3.0 * r * h * (pu + pv);
            (fx, rx * fx / den)
        };
        // bracket: σ_y ≥ σ_y(ε̄_p,n) and ξ ≤ ξ_tr/(1 + k1Δγ)² (k1 < k2 for ν < ½)
        let xi0 = ca + cb;
        let r0 = xi0.sqrt();
        let (mut lo, mut hi) = (0.0, ((1.5 * xi0).sqrt() / (r * sy) - 1.0) / k1.min(k2));
        if !(hi > 0.0) {
            // f(0) > 0 by rounding alone: the trial state is on the surface
            return 0.0;
        }
        // start: the root for √ξ ≈ √ξ_tr/(1 + k̄Δγ), k̄ = (k1·ca + k2·cb)/ξ_tr, and σ_y linear
        // from ε̄_p,n (exact for a radial return, ca = 0 or cb = 0, with linear hardening):
        // y = Δγ/(1 + k̄Δγ) = (√ξ_tr − √(2/3)·r·σ_y,n)/(√ξ_tr·(k̄ + ⅔r·h_n))
        let kb = (k1 * ca + k2 * cb) / xi0;
        let y0 = (r0 - s23 * r * sy) / (r0 * (kb + 2.0 / 3.0 * r * h0));
        let mut x = y0 / (1.0 - kb * y0);
        if !(x > lo && x < hi) {
            x = 0.0;
        }
        // φ is smooth and convex with linear hardening: Newton converges quadratically (error
        // ≈ step²), so a step of 1e-8 leaves an error of order 1e-16; a table's kinks need the
        // step itself at 1e-15
        let newton_tol = match j.hardening {
            Hardening::Linear { .. } => 1e-8,
            Hardening::Table { .. } => 1e-15,
        };
        for _ in 0..200 {
            let (fx, newton_step) = phi(x);
            if fx == 0.0 {
                break;
            }
            if fx > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let xn = x - newton_step;
            let done = if xn > lo && xn < hi {
                let step = (xn - x).abs();
                x = xn;
                step <= newton_tol * x
            } else {
                x = 0.5 * (lo + hi);
                false
            } || hi - lo <= 1e-15 * hi;
            if done {
                break;
            }
        }
        let (iu, iv) = inverses(x);
        let alpha = ep + s23 * (ca * iu * iu + cb * iv * iv).sqrt() * x;
        let (ps, qs, t) = ((a + b) * iu, (b - a) * iv, c * iv);
        let st = &mut s.stress;
        st[0] = 0.5 * (ps - qs);
        st[1] = 0.5 * (ps + qs);
        st[5] = t;
        s.plastic_strain = alpha;
        // Δε_p = Δγ·P·σ_{n+1}: (Δγ(2σ11 − σ22)/3, Δγ(2σ22 − σ11)/3, 2Δγσ12 engineering)
        let (s1, s2) = (st[0], st[1]);
        let (d1, d2, d12) = (
            (2.0 * s1 - s2) / 3.0 * x,
            (2.0 * s2 - s1) / 3.0 * x,
            2.0 * t * x,
        );
        0.5 * ((sn[0] + s1) * d1 + (sn[1] + s2) * d2 + (sn[5] + t) * d12)
    }

    /// Whether the point `s` has failed: its equivalent plastic strain has reached the
    /// erosion strain (never without one).
    #[inline]
    pub fn eroded(&self, s: &PointState) -> bool {
        self.j2
            .as_ref()
            .and_then(|j| j.erosion_strain)
            .is_some_and(|ef| s.plastic_strain >= ef)
    }

    /// Elastic energy density ½·σ:C⁻¹:σ of the stress `s` [J/m³].
    #[inline(always)]
    pub fn elastic_energy(&self, s: &Voigt) -> f64 {
        let (e, nu, g) = (self.young, self.poisson, self.mu);
        let n = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
        let c = s[0] * s[1] + s[1] * s[2] + s[0] * s[2];
        let sh = s[3] * s[3] + s[4] * s[4] + s[5] * s[5];
        0.5 * ((n - 2.0 * nu * c) / e + sh / g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: f64 = 210e9;
    const NU: f64 = 0.3;
    const SY: f64 = 355e6;
    const H: f64 = 1e9;

    fn plastic(
        hardening: Hardening,
        rate: Option<CowperSymonds>,
        erosion: Option<f64>,
    ) -> SolidMat {
        SolidMat {
            name: "steel".into(),
            density: 7850.0,
            young: E,
            poisson: NU,
            plasticity: Some(J2 {
                yield_stress: SY,
                hardening,
                rate,
                erosion_strain: erosion,
            }),
        }
    }

    fn linear() -> Prepared {
        plastic(Hardening::Linear { modulus: H }, None, None).prepare()
    }

    fn table(e: &[f64], s: &[f64]) -> Hardening {
        Hardening::Table {
            plastic_strain: e.to_vec(),
            stress: s.to_vec(),
        }
    }

    fn seq(s: &Voigt) -> f64 {
        let p = (s[0] + s[1] + s[2]) / 3.0;
        let d = [s[0] - p, s[1] - p, s[2] - p, s[3], s[4], s[5]];
        (1.5 * ddot(&d, &d)).sqrt()
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// The error of an equivalent plastic strain: the closed forms subtract the yield stress
    /// from a trial stress of its size (2με − σ_y0, ...), so their rounding is absolute, on
    /// the scale σ_y0/(3μ) of the yield strain; relative to ε̄_p beyond it.
    fn rel_ep(a: f64, b: f64) -> f64 {
        (a - b).abs() / (b.abs() + SY / (3.0 * E / (2.0 * (1.0 + NU))))
    }

    /// σ:Δε with engineering shears in Δε.
    fn work(s: &Voigt, de: &Voigt) -> f64 {
        s.iter().zip(de).map(|(a, b)| a * b).sum()
    }

    /// The trapezoidal work ½(σ_n + σ_{n+1}):Δε of one update.
    fn step(m: &Prepared, p: &mut PointState, de: &Voigt, dt: f64, plane: bool) -> (f64, f64) {
        let s0 = p.stress;
        let d = if plane {
            m.update_plane_stress(p, de, dt)
        } else {
            m.update(p, de, dt)
        };
        let mut de = *de;
        if plane {
            de[2] = 0.0; // σ_zz = 0 works on no ε_zz
        }
        (0.5 * (work(&s0, &de) + work(&p.stress, &de)), d)
    }

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    #[test]
    fn elastic_increment_is_hooke() {
        let de = [1e-4, -3e-5, 2e-5, 4e-5, -6e-5, 1.5e-4];
        for m in [SolidMat::elastic(7850.0, E, NU).prepare(), linear()] {
            let mut p = PointState::default();
            assert_eq!(m.update(&mut p, &de, 1e-6), 0.0);
            let s = p.stress;
            assert!(seq(&s) < SY);
            // the compliance recovers the strain
            let back = [
                (s[0] - NU * (s[1] + s[2])) / E,
                (s[1] - NU * (s[0] + s[2])) / E,
                (s[2] - NU * (s[0] + s[1])) / E,
                s[3] / m.mu,
                s[4] / m.mu,
                s[5] / m.mu,
            ];
            for i in 0..6 {
                assert!(rel(back[i], de[i]) < 1e-14, "{i}: {} vs {}", back[i], de[i]);
            }
            assert!(rel(m.elastic_energy(&s), 0.5 * work(&s, &de)) < 1e-14);
            assert_eq!(p.plastic_strain, 0.0);
        }
    }

    /// Uniaxial strain ε_xx = ε: ε̄_p = (2με − σ_y0)/(3μ + H), σ_eq = σ_y0 + Hε̄_p,
    /// σ_xx = Kε + ⅔σ_eq, σ_yy = σ_zz = Kε − ⅓σ_eq; the slope after yield
    /// K + 4μH/(3(3μ + H)); the balance ∑½(σ_n + σ_{n+1}):Δε = W_el + ∑D.
    fn uniaxial_strain_path(m: &Prepared, steps: usize, d: f64) -> (PointState, f64) {
        let mu = m.mu;
        let k = m.lambda + 2.0 * mu / 3.0;
        let de = [d, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut p = PointState::default();
        let (mut eps, mut w, mut diss) = (0.0, 0.0, 0.0);
        let mut plastic_steps = 0;
        let mut last = 0.0;
        for _ in 0..steps {
            let (dw, dd) = step(m, &mut p, &de, 0.0, false);
            eps += d;
            w += dw;
            diss += dd;
            assert!(dd >= 0.0);
            let s = p.stress;
            if p.plastic_strain > 0.0 {
                let sy = SY + H * p.plastic_strain;
                assert!(rel(seq(&s), sy) < 1e-12);
                let epb = (2.0 * mu * eps - SY) / (3.0 * mu + H);
                assert!(rel_ep(p.plastic_strain, epb) < 1e-12);
                let se = SY + H * epb;
                assert!(rel(s[0], k * eps + 2.0 / 3.0 * se) < 1e-12);
                assert!(rel(s[1], k * eps - se / 3.0) < 1e-12);
                assert!(rel(s[2], k * eps - se / 3.0) < 1e-12);
                if plastic_steps > 0 {
                    // a difference of stresses 1e3 times the increment: 1e-9 is the rounding
                    let slope = (s[0] - last) / d;
                    let exact = k + 4.0 * mu * H / (3.0 * (3.0 * mu + H));
                    assert!(rel(slope, exact) < 1e-9, "{slope} vs {exact}");
                }
                plastic_steps += 1;
            } else {
                assert!(rel(s[0], (m.lambda + 2.0 * mu) * eps) < 1e-13);
                assert!(rel(s[1], m.lambda * eps) < 1e-13);
                assert_eq!(dd, 0.0);
            }
            assert_eq!(s[3..], [0.0; 3]);
            last = s[0];
        }
        assert!(plastic_steps > steps / 2);
        assert!(rel(m.elastic_energy(&p.stress) + diss, w) < 1e-12);
        (p, eps)
    }

    #[test]
    fn uniaxial_strain_linear_hardening() {
        uniaxial_strain_path(&linear(), 400, 2e-5);
    }

    #[test]
    fn unloading_after_yield_is_elastic() {
        let m = linear();
        let (mut p, _) = uniaxial_strain_path(&m, 400, 2e-5);
        let (peak, ep) = (p.stress, p.plastic_strain);
        let c = m.lambda + 2.0 * m.mu;
        let de = [-2e-5, 0.0, 0.0, 0.0, 0.0, 0.0];
        for i in 1..=50 {
            assert_eq!(m.update(&mut p, &de, 1e-6), 0.0);
            assert_eq!(p.plastic_strain, ep);
            let x = i as f64 * 2e-5;
            assert!(rel(p.stress[0], peak[0] - c * x) < 1e-13);
            assert!(rel(p.stress[1], peak[1] - m.lambda * x) < 1e-13);
        }
    }

    /// Uniaxial stress, the one-element test's state (tests/fe_plasticity.rs) at one point:
    /// the strain increments of the exact bilinear path (ε_xx; ε_yy = ε_zz = −νσ/E − ½ε̄_p,
    /// ε̄_p = (σ − σ_y0)/H) keep the trial deviator uniaxial, σ_tr,eq = σ_{n+1} + 3μΔε̄_p, so the
    /// radial return lands on σ = σ_y0 + E_t(ε − σ_y0/E), E_t = EH/(E + H), exactly, the
    /// increment across the yield kink included; σ_yy = σ_zz = 0, and the dissipation is the
    /// trapezoid Σ½(σ_n + σ_{n+1})Δε̄_p of the exact path (σ_y0ε̄_p + ½Hε̄_p² but for the
    /// increment that crosses the kink, which starts below σ_y0), all to round-off. Then the
    /// unloading: slope E, not one ulp of plastic flow.
    #[test]
    fn uniaxial_stress_follows_the_bilinear_curve_and_unloads_elastically() {
        let m = linear();
        let et = E * H / (E + H);
        let bilinear = |eps: f64| {
            if eps <= SY / E {
                E * eps
            } else {
                SY + et * (eps - SY / E)
            }
        };
        // the exact strain state of the axial strain ε on the loading branch
        let state = |eps: f64| {
            let sig = bilinear(eps);
            let ep = ((sig - SY) / H).max(0.0);
            let lat = -NU * sig / E - 0.5 * ep;
            [eps, lat, lat]
        };
        let mut p = PointState::default();
        let (n, eps_max) = (501, 0.01);
        let mut last = [0.0; 3];
        let (mut diss, mut trapezoid, mut sig_ep) = (0.0, 0.0, (0.0, 0.0));
        for k in 1..=n {
            let eps = eps_max * k as f64 / n as f64;
            let now = state(eps);
            let de = [
                now[0] - last[0],
                now[1] - last[1],
                now[2] - last[2],
                0.0,
                0.0,
                0.0,
            ];
            last = now;
            diss += m.update(&mut p, &de, 0.0);
            let sig = bilinear(eps);
            let ep_exact = ((sig - SY) / H).max(0.0);
            trapezoid += 0.5 * (sig_ep.0 + sig) * (ep_exact - sig_ep.1);
            sig_ep = (sig, ep_exact);
            assert!(
                rel(p.stress[0], sig) < 1e-12,
                "ε {eps}: {} vs {sig}",
                p.stress[0]
            );
            assert!(
                p.stress[1].abs().max(p.stress[2].abs()) < 1e-12 * SY,
                "{:?}",
                p.stress
            );
            assert!(rel_ep(p.plastic_strain, ep_exact) < 1e-12);
        }
        // ε̄_p = (σ(1 %) − σ_y0)/H = 8.27e-3
        let ep = p.plastic_strain;
        assert!(rel(ep, (bilinear(eps_max) - SY) / H) < 1e-12, "{ep}");
        assert!(rel(diss, trapezoid) < 1e-12, "{diss} vs {trapezoid}");
        // the crossing increment's share: ½(σ_y0 − σ_n)Δε̄_p < 1e-3 of the whole
        assert!(rel(diss, SY * ep + 0.5 * H * ep * ep) < 1e-3);
        let top = p.stress[0];
        let de = [-1e-5, NU * 1e-5, NU * 1e-5, 0.0, 0.0, 0.0];
        for i in 1..=100 {
            assert_eq!(m.update(&mut p, &de, 0.0), 0.0);
            assert_eq!(p.plastic_strain, ep);
            assert!(rel(p.stress[0], top - E * 1e-5 * i as f64) < 1e-12);
            assert!(p.stress[1].abs().max(p.stress[2].abs()) < 1e-12 * SY);
        }
    }

    #[test]
    fn table_equal_to_linear_law() {
        let e = [0.0, 0.01, 0.05];
        let s = [SY, SY + H * 0.01, SY + H * 0.05];
        let t = plastic(table(&e, &s), None, None).prepare();
        let l = linear();
        let (mut a, mut b) = (PointState::default(), PointState::default());
        let de = [2e-5, 0.0, 0.0, 0.0, 0.0, 0.0];
        for _ in 0..3000 {
            let da = t.update(&mut a, &de, 0.0);
            let db = l.update(&mut b, &de, 0.0);
            for i in 0..3 {
                assert!(rel(a.stress[i], b.stress[i]) < 1e-12);
            }
            if b.plastic_strain > 0.0 {
                assert!(rel_ep(a.plastic_strain, b.plastic_strain) < 1e-12);
                assert!(rel(da, db) < 1e-9); // ε̄_p at 1e-12 times ε̄_p/Δε̄_p ≈ 1e3
            }
        }
        assert!(b.plastic_strain > 0.01, "the path crosses the inner row");
        // the table's many-step path also matches the closed form
        uniaxial_strain_path(&t, 400, 2e-5);
    }

    #[test]
    fn table_crosses_segments_in_one_increment() {
        let (e1, e2) = (0.001, 0.01);
        let (s1, s2) = (455e6, 500e6);
        let h2 = (s2 - s1) / (e2 - e1);
        let m = plastic(table(&[0.0, e1, e2], &[SY, s1, s2]), None, None).prepare();
        let m3 = 3.0 * m.mu;
        // trial σ_eq = 2μδ with the root at ε̄_p = 0.003, in the second segment
        for (target, flat) in [(0.003, false), (0.02, true)] {
            let seq_tr = m3 * target + m.hardening_at(target);
            let d = seq_tr / (2.0 * m.mu);
            let mut p = PointState::default();
            let dd = m.update(&mut p, &[d, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0);
            let exact = if flat {
                e2 + (seq_tr - m3 * e2 - s2) / m3
            } else {
                e1 + (seq_tr - m3 * e1 - s1) / (m3 + h2)
            };
            assert!(rel(p.plastic_strain, exact) < 1e-12);
            assert!(rel(p.plastic_strain, target) < 1e-12);
            assert!(rel(seq(&p.stress), m.hardening_at(p.plastic_strain)) < 1e-12);
            if flat {
                assert!(rel(seq(&p.stress), s2) < 1e-12);
            }
            // from a virgin point σ_n = 0: D = ½σ_eq,n+1·Δε̄_p
            assert!(rel(dd, 0.5 * seq(&p.stress) * p.plastic_strain) < 1e-12);
        }
    }

    impl Prepared {
        fn hardening_at(&self, ep: f64) -> f64 {
            let j = self.j2.as_ref().unwrap();
            j.hardening.at(j.yield_stress, ep).0
        }
    }

    #[test]
    fn rate_factor_scales_the_yield_stress() {
        let cs = CowperSymonds { d: 40.4, q: 5.0 };
        let m = plastic(Hardening::Linear { modulus: 0.0 }, Some(cs), None).prepare();
        let dt = 1e-6;
        let factor = |rate: f64| 1.0 + (rate / cs.d).powf(1.0 / cs.q);
        // uniaxial strain: Δe = (⅔, −⅓, −⅓)δ, √(⅔Δe:Δe) = ⅔δ
        let d = 0.01;
        let mut p = PointState::default();
        m.update(&mut p, &[d, 0.0, 0.0, 0.0, 0.0, 0.0], dt);
        let r = factor(2.0 / 3.0 * d / dt);
        assert!(r > 2.0);
        assert!(rel(seq(&p.stress), r * SY) < 1e-12);
        // simple shear γ: tensor shear γ/2, √(⅔·2(γ/2)²) = γ/√3
        let g = 0.02;
        let mut p = PointState::default();
        m.update(&mut p, &[0.0, 0.0, 0.0, 0.0, 0.0, g], dt);
        let r = factor(g / 3f64.sqrt() / dt);
        assert!(rel(seq(&p.stress), r * SY) < 1e-12);
        assert!(
            rel(
                p.plastic_strain,
                (m.mu * g * 3f64.sqrt() - r * SY) / (3.0 * m.mu)
            ) < 1e-12
        );
        // dt = 0: no rate effect
        let mut p = PointState::default();
        m.update(&mut p, &[d, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0);
        assert!(rel(seq(&p.stress), SY) < 1e-12);
        // above the static yield, below the dynamic one: elastic
        let mut p = PointState::default();
        let d = 1.2 * SY / (2.0 * m.mu);
        assert_eq!(m.update(&mut p, &[d, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-6), 0.0);
        assert_eq!(p.plastic_strain, 0.0);
        assert!(rel(seq(&p.stress), 1.2 * SY) < 1e-14);
    }

    /// From a point on the yield surface, proportional loading: the trapezoidal plastic work
    /// is exactly ∫σ_y dε̄_p = σ_y0ε̄_p + ½Hε̄_p² for the linear law.
    #[test]
    fn plastic_work_is_the_dissipation() {
        let m = linear();
        let mut p = PointState {
            stress: [2.0 / 3.0 * SY, -SY / 3.0, -SY / 3.0, 0.0, 0.0, 0.0],
            plastic_strain: 0.0,
        };
        assert!(rel(seq(&p.stress), SY) < 1e-15);
        let mut diss = 0.0;
        for _ in 0..500 {
            let d = m.update(&mut p, &[1e-5, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0);
            assert!(d > 0.0);
            diss += d;
        }
        let ep = p.plastic_strain;
        assert!(ep > 1e-3);
        assert!(rel(diss, SY * ep + 0.5 * H * ep * ep) < 1e-12);
    }

    #[test]
    fn random_paths_stay_on_the_surface_and_balance_energy() {
        let cs = CowperSymonds { d: 40.4, q: 5.0 };
        let hs = [
            Hardening::Linear { modulus: H },
            table(&[0.0, 0.002, 0.01, 0.03], &[SY, 420e6, 480e6, 500e6]),
        ];
        for plane in [false, true] {
            for h in &hs {
                for rate in [None, Some(cs)] {
                    let m = plastic(h.clone(), rate, None).prepare();
                    let mut rng = Lcg(7);
                    let mut p = PointState::default();
                    let (mut w, mut wabs, mut diss, mut nplastic) = (0.0, 0.0, 0.0, 0);
                    let dt = 1e-3;
                    for k in 0..2000 {
                        // a slow drift plus noise: loading with reversals
                        let a = if k % 500 < 250 { 1.0 } else { -1.0 };
                        let de: Voigt = std::array::from_fn(|i| {
                            2e-5 * (rng.next() + if i == 0 || i == 5 { 2.0 * a } else { 0.0 })
                        });
                        let ep0 = p.plastic_strain;
                        let (dw, dd) = step(&m, &mut p, &de, dt, plane);
                        w += dw;
                        wabs += dw.abs();
                        diss += dd;
                        assert!(dd >= 0.0);
                        if plane {
                            assert_eq!(p.stress[2], 0.0);
                        }
                        if p.plastic_strain > ep0 {
                            nplastic += 1;
                            let ee = if plane {
                                let (x, y) = (de[0], de[1]);
                                x * x + y * y + (x + y) * (x + y) + 0.5 * de[5] * de[5]
                            } else {
                                let t = (de[0] + de[1] + de[2]) / 3.0;
                                (0..3).map(|i| (de[i] - t) * (de[i] - t)).sum::<f64>()
                                    + 0.5 * (3..6).map(|i| de[i] * de[i]).sum::<f64>()
                            };
                            let r = rate_factor(rate.as_ref(), (2.0 / 3.0 * ee).sqrt() / dt);
                            let sy = r * m.hardening_at(p.plastic_strain);
                            let s = if plane {
                                [p.stress[0], p.stress[1], 0.0, 0.0, 0.0, p.stress[5]]
                            } else {
                                p.stress
                            };
                            assert!(rel(seq(&s), sy) < 1e-12, "{} vs {sy}", seq(&s));
                        } else {
                            assert_eq!(dd, 0.0);
                        }
                    }
                    assert!(nplastic > 800, "{nplastic}");
                    assert!(
                        (m.elastic_energy(&p.stress) + diss - w).abs() < 1e-12 * wabs,
                        "{} {diss} {w}",
                        m.elastic_energy(&p.stress)
                    );
                }
            }
        }
    }

    #[test]
    fn plane_stress_elastic() {
        for m in [SolidMat::elastic(7850.0, E, NU).prepare(), linear()] {
            let mut p = PointState::default();
            let de = [1e-4, -2e-4, 0.5, 3e-5, -4e-5, 1e-4];
            assert_eq!(m.update_plane_stress(&mut p, &de, 1e-6), 0.0);
            let s = p.stress;
            assert_eq!(s[2], 0.0);
            let c = E / (1.0 - NU * NU);
            assert!(rel(s[0], c * (de[0] + NU * de[1])) < 1e-15);
            assert!(rel(s[1], c * (de[1] + NU * de[0])) < 1e-15);
            for i in 3..6 {
                assert!(rel(s[i], m.mu * de[i]) < 1e-15);
            }
            // 3D with ε_zz = −ν/(1 − ν)(ε_xx + ε_yy) gives the same stress and σ_zz = 0
            let mut q = PointState::default();
            let mut d3 = de;
            d3[2] = -NU / (1.0 - NU) * (de[0] + de[1]);
            m.update(&mut q, &d3, 1e-6);
            for i in [0, 1, 3, 4, 5] {
                assert!(rel(q.stress[i], s[i]) < 1e-13);
            }
            assert!(q.stress[2].abs() < 1e-13 * s[0].abs());
        }
    }

    /// Equal biaxial tension σ11 = σ22 = σ: elastic σ = Eε/(1 − ν); plastic
    /// ε̄_p = (Eε/(1 − ν) − σ_y0)/(H + E/(2(1 − ν))), σ = σ_y0 + Hε̄_p.
    #[test]
    fn plane_stress_equal_biaxial() {
        let m = linear();
        let d = 1e-5;
        let de = [d, d, 0.0, 0.0, 0.0, 0.0];
        let mut p = PointState::default();
        let (mut eps, mut n) = (0.0, 0);
        for _ in 0..1000 {
            m.update_plane_stress(&mut p, &de, 0.0);
            eps += d;
            let s = p.stress;
            assert_eq!(s[2], 0.0);
            assert_eq!(s[5], 0.0);
            let ee = E * eps / (1.0 - NU);
            if p.plastic_strain > 0.0 {
                n += 1;
                let epb = (ee - SY) / (H + E / (2.0 * (1.0 - NU)));
                assert!(rel_ep(p.plastic_strain, epb) < 1e-12);
                assert!(rel(s[0], SY + H * epb) < 1e-12);
                assert!(rel(s[1], SY + H * epb) < 1e-12);
                assert!(rel(seq(&s), SY + H * p.plastic_strain) < 1e-12);
            } else {
                assert!(rel(s[0], ee) < 1e-13);
            }
        }
        assert!(n > 500);
    }

    /// Pure shear γ_xy: plane stress is 3D; ε̄_p = (√3μγ − σ_y0)/(3μ + H).
    #[test]
    fn plane_stress_pure_shear_equals_3d() {
        let m = plastic(
            table(&[0.0, 0.005, 0.05], &[SY, SY + H * 0.005, SY + H * 0.05]),
            None,
            None,
        )
        .prepare();
        let de = [0.0, 0.0, 0.0, 0.0, 0.0, 4e-5];
        let (mut a, mut b) = (PointState::default(), PointState::default());
        let mut g = 0.0;
        for _ in 0..1000 {
            let da = m.update_plane_stress(&mut a, &de, 0.0);
            let db = m.update(&mut b, &de, 0.0);
            g += 4e-5;
            assert!(rel(a.stress[5], b.stress[5]) < 1e-12);
            assert!(a.stress[0].abs() < 1e-6 && a.stress[1].abs() < 1e-6);
            if b.plastic_strain > 0.0 {
                assert!(rel_ep(a.plastic_strain, b.plastic_strain) < 1e-12);
                assert!(rel(da, db) < 1e-9);
                let epb = (3f64.sqrt() * m.mu * g - SY) / (3.0 * m.mu + H);
                assert!(
                    rel_ep(a.plastic_strain, epb) < 1e-12,
                    "{} {epb} {g}",
                    a.plastic_strain
                );
            }
        }
        assert!(a.plastic_strain > 0.005);
    }

    /// One large in-plane increment across the table's rows and past its end.
    #[test]
    fn plane_stress_table_one_increment() {
        let m = plastic(table(&[0.0, 0.001, 0.01], &[SY, 455e6, 500e6]), None, None).prepare();
        for d in [3e-3, 1e-2, 5e-2] {
            let mut p = PointState::default();
            let dd = m.update_plane_stress(&mut p, &[d, -0.2 * d, 0.0, 0.0, 0.0, 0.7 * d], 0.0);
            let s = [p.stress[0], p.stress[1], 0.0, 0.0, 0.0, p.stress[5]];
            assert!(rel(seq(&s), m.hardening_at(p.plastic_strain)) < 1e-12);
            assert!(dd > 0.0);
        }
    }

    #[test]
    fn erosion_flag() {
        let m = plastic(Hardening::Linear { modulus: H }, None, Some(0.01)).prepare();
        let mut p = PointState::default();
        assert!(!m.eroded(&p));
        p.plastic_strain = 0.0099;
        assert!(!m.eroded(&p));
        p.plastic_strain = 0.01;
        assert!(m.eroded(&p));
        assert!(!linear().eroded(&p));
        assert!(!SolidMat::elastic(1.0, 1.0, 0.0).prepare().eroded(&p));
    }

    fn rejects(m: &SolidMat, field: &str) {
        let e = m.validate("solid", Some(3)).expect_err(field).to_string();
        assert!(e.contains(&format!("solid.{field} ")), "{field}: {e}");
        assert!(e.contains("of id 3"), "{e}");
    }

    #[test]
    fn validation_accepts_good_materials() {
        let cs = CowperSymonds { d: 40.4, q: 5.0 };
        plastic(Hardening::Linear { modulus: H }, Some(cs), Some(0.2))
            .validate("solid", None)
            .unwrap();
        plastic(table(&[0.0, 0.1], &[SY, SY]), None, None)
            .validate("solid", None)
            .unwrap();
        plastic(table(&[0.0], &[SY]), None, None)
            .validate("solid", None)
            .unwrap();
        SolidMat::elastic(2500.0, 30e9, -0.5)
            .validate("solid", None)
            .unwrap();
    }

    #[test]
    fn validation_density_young_poisson() {
        let ok = SolidMat::elastic(7850.0, E, NU);
        for (f, v) in [
            ("density", 0.0),
            ("density", f64::NAN),
            ("young", -1.0),
            ("young", f64::INFINITY),
        ] {
            let mut m = ok.clone();
            if f == "density" {
                m.density = v;
            } else {
                m.young = v;
            }
            rejects(&m, f);
        }
        for v in [0.5, -1.0, f64::NAN] {
            let mut m = ok.clone();
            m.poisson = v;
            rejects(&m, "poisson");
        }
    }

    #[test]
    fn validation_plasticity_scalars() {
        let mut m = linear_mat();
        m.plasticity.as_mut().unwrap().yield_stress = 0.0;
        rejects(&m, "plasticity.yield_stress");
        for h in [-1.0, f64::NAN] {
            let m = plastic(Hardening::Linear { modulus: h }, None, None);
            rejects(&m, "plasticity.hardening.modulus");
        }
        for (d, q, f) in [
            (0.0, 5.0, "plasticity.rate.d"),
            (40.0, -1.0, "plasticity.rate.q"),
        ] {
            let m = plastic(
                Hardening::Linear { modulus: H },
                Some(CowperSymonds { d, q }),
                None,
            );
            rejects(&m, f);
        }
        let m = plastic(Hardening::Linear { modulus: H }, None, Some(0.0));
        rejects(&m, "plasticity.erosion_strain");
    }

    fn linear_mat() -> SolidMat {
        plastic(Hardening::Linear { modulus: H }, None, None)
    }

    #[test]
    fn validation_table() {
        let f = "plasticity.hardening.";
        let cases: [(&[f64], &[f64], String); 9] = [
            (&[], &[], format!("{f}plastic_strain length")),
            (&[0.0, 0.1], &[SY], format!("{f}stress length")),
            (&[0.0, f64::NAN], &[SY, SY], format!("{f}plastic_strain[1]")),
            (&[0.01, 0.1], &[SY, SY], format!("{f}plastic_strain[0]")),
            (
                &[0.0, 0.1, 0.1],
                &[SY, SY, SY],
                format!("{f}plastic_strain[2]"),
            ),
            (&[0.0, 0.1], &[SY, f64::INFINITY], format!("{f}stress[1]")),
            (
                &[0.0, 0.1, 0.2],
                &[SY, 400e6, 390e6],
                format!("{f}stress[2]"),
            ),
            (
                &[0.0, 0.1],
                &[300e6, 350e6],
                "plasticity.yield_stress".into(),
            ),
            (&[0.0, 0.1], &[300e6, 400e6], format!("{f}stress[0]")),
        ];
        for (e, s, field) in &cases {
            rejects(&plastic(table(e, s), None, None), field);
        }
        let e = plastic(table(&[0.0, 0.1], &[300e6, 400e6]), None, None)
            .validate("solid", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("the yield stress, 3.55e8 Pa"), "{e}");
        let e = plastic(table(&[0.0, 0.1], &[300e6, 350e6]), None, None)
            .validate("solid", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("tabulated curve's end"), "{e}");
    }
}
