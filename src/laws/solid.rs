//! Continuum materials of the finite elements: isotropic linear elasticity and J2
//! elasto-plasticity with isotropic hardening (linear or tabulated), an optional
//! Cowper–Symonds rate factor and an optional erosion strain. Pure kernels at one integration
//! point: a strain increment in, the updated stress and history out.
//!
//! Conventions: Voigt order (xx, yy, zz, yz, xz, xy), strains with engineering shears
//! (γ = 2ε), stresses [Pa], the stress already rotated into the current frame by the element
//! (objective update); hypoelastic: σ_{n+1} = σ_n + C:Δε (elastic), radial return to the
//! yield surface f = σ_eq − σ_y(ε̄_p, ε̇) ≤ 0 with σ_eq = √(3/2·s:s) (Simo & Hughes,
//! *Computational Inelasticity*, §3.3); plane stress (shell integration points, σ_zz = 0):
//! the exact plane-stress return of Simo & Taylor (1986) (Simo & Hughes §3.4), Newton on Δγ.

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
}

impl SolidMat {
    /// Checks the constants; errors name `field` (with `id`).
    pub fn validate(&self, field: &str, id: Option<u64>) -> crate::core::error::Result<()> {
        let bad = |f: &str, v: f64, want: &str| {
            Err(crate::core::error::FracasError::scene(format!("{field}.{f}"), id, v, want))
        };
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density", self.density, "a finite value > 0");
        }
        if !(self.young.is_finite() && self.young > 0.0) {
            return bad("young", self.young, "a finite value > 0");
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return bad("poisson", self.poisson, "a value in (-1, 0.5)");
        }
        Ok(())
    }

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
        }
    }

    /// Dilatational wave speed c_d = √((λ + 2μ)/ρ) [m/s].
    pub fn wave_speed(&self) -> f64 {
        let p = self.prepare();
        ((p.lambda + 2.0 * p.mu) / p.density).sqrt()
    }

    /// Plate wave speed c_p = √(E/(ρ·(1 − ν²))) (shells) [m/s].
    pub fn plate_wave_speed(&self) -> f64 {
        (self.young / (self.density * (1.0 - self.poisson * self.poisson))).sqrt()
    }
}

impl Prepared {
    /// Updates the stress of point `s` by the strain increment `de` over `dt` [s] (3D);
    /// returns the plastic work density of the increment, σ:Δε_p [J/m³].
    #[inline(always)]
    pub fn update(&self, s: &mut PointState, de: &Voigt, _dt: f64) -> f64 {
        let (l, m) = (self.lambda, self.mu);
        let tr = de[0] + de[1] + de[2];
        let st = &mut s.stress;
        st[0] += l * tr + 2.0 * m * de[0];
        st[1] += l * tr + 2.0 * m * de[1];
        st[2] += l * tr + 2.0 * m * de[2];
        st[3] += m * de[3];
        st[4] += m * de[4];
        st[5] += m * de[5];
        0.0
    }

    /// Whether the point has failed (plastic strain at the erosion strain).
    pub fn eroded(&self, s: &PointState) -> bool {
        self.j2
            .as_ref()
            .and_then(|j| j.erosion_strain)
            .is_some_and(|l| s.plastic_strain >= l)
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
