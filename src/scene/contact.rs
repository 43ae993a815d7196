//! Contact of DEs with finite-element surfaces and of FE surfaces with each other, as a scene
//! describes it: which FE parts carry pinballs, whether FE parts meet each other and
//! themselves, which pairs of parts cannot meet, how contact is enforced (Lagrange multipliers
//! or a penalty) and the Coulomb friction coefficient ([`crate::contact`] does the work).
//! Plain data in [`super::fe::FeScene::contact`], checked by [`ContactSpec::validate`] with
//! errors naming the field and the value.

use crate::core::error::{FracasError, Result};
use serde::{Deserialize, Serialize};

/// How a contact is enforced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactMethod {
    /// Lagrange multipliers on the velocities: no penetration at the end of the step, no
    /// stiffness to pick, the momentum exchanged exactly; the closing of a gap is inelastic
    /// (its work is booked as contact dissipation) (Belytschko & Neal 1991; EUROPLEXUS).
    #[default]
    Lagrange,
    /// A spring on the penetration, k = factor·K·A²/V for a face of a solid element and
    /// factor·K·A/d for a shell (K bulk modulus, A face area, V element volume, d the longest
    /// diagonal or edge: LS-DYNA's segment stiffness); its energy is elastic energy.
    Penalty,
}

impl ContactMethod {
    /// Name in files, Python and reports.
    pub fn name(self) -> &'static str {
        match self {
            ContactMethod::Lagrange => "lagrange",
            ContactMethod::Penalty => "penalty",
        }
    }
}

/// Contact between the DEs and the surfaces of FE parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactSpec {
    /// FE parts whose surfaces carry pinballs (boundary faces of solids, both sides of
    /// shells); empty: every part.
    #[serde(default)]
    pub parts: Vec<String>,
    /// Enforcement.
    #[serde(default)]
    pub method: ContactMethod,
    /// Penalty factor f of [`ContactMethod::Penalty`] (LS-DYNA's default 0.1) [-].
    #[serde(default = "default_penalty")]
    pub penalty: f64,
    /// Coulomb friction coefficient μ ≥ 0 (the tangential force at most μ times the normal
    /// force) [-].
    #[serde(default)]
    pub friction: f64,
    /// FE parts meet each other: the surface nodes of each against the faces of the others.
    #[serde(default)]
    pub between_parts: bool,
    /// A part meets itself (a tube folding): its surface nodes against its own faces, skipping
    /// the faces that touch the node's neighbours. Rigid parts never meet themselves.
    #[serde(default)]
    pub self_contact: bool,
    /// Pairs of FE parts that cannot meet (no rows between them).
    #[serde(default)]
    pub apart: Vec<[String; 2]>,
    /// Newton's coefficient of restitution e in [0, 1] of the multipliers: after an impact the
    /// normal relative speed is −e times the approach speed (0: the contact holds, as in
    /// EUROPLEXUS, the bodies' elasticity making the rebound; 1: elastic) [-].
    #[serde(default)]
    pub restitution: f64,
}

fn default_penalty() -> f64 {
    0.1
}

impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            parts: vec![],
            method: ContactMethod::default(),
            penalty: default_penalty(),
            friction: 0.0,
            between_parts: false,
            self_contact: false,
            apart: vec![],
            restitution: 0.0,
        }
    }
}

impl ContactSpec {
    /// Whether FE surfaces meet FE surfaces (between parts or within one).
    pub fn fe_fe(&self) -> bool {
        self.between_parts || self.self_contact
    }

    /// Whether the parts named `a` and `b` may meet.
    pub fn may_meet(&self, a: &str, b: &str) -> bool {
        !self
            .apart
            .iter()
            .any(|[p, q]| (p == a && q == b) || (p == b && q == a))
    }

    /// Checks the values against the FE parts named `parts`.
    pub fn validate(&self, parts: &[&str]) -> Result<()> {
        let named = self
            .parts
            .iter()
            .map(|p| ("contact.parts", p))
            .chain(self.apart.iter().flatten().map(|p| ("contact.apart", p)));
        for (field, p) in named {
            if !parts.contains(&p.as_str()) {
                return Err(FracasError::scene(
                    field,
                    None,
                    format!("{p:?}"),
                    format!("the name of an FE part ({parts:?})"),
                ));
            }
        }
        if !(self.penalty.is_finite() && self.penalty > 0.0) {
            return Err(FracasError::scene(
                "contact.penalty",
                None,
                self.penalty,
                "a finite penalty factor > 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return Err(FracasError::scene(
                "contact.restitution",
                None,
                self.restitution,
                "a coefficient of restitution in [0, 1]",
            ));
        }
        if self.restitution > 0.0 && self.method == ContactMethod::Penalty {
            return Err(FracasError::scene(
                "contact.restitution",
                None,
                self.restitution,
                "0 with a penalty (its springs are elastic already): restitution is the \
                 multipliers'",
            ));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return Err(FracasError::scene(
                "contact.friction",
                None,
                self.friction,
                "a finite friction coefficient >= 0",
            ));
        }
        Ok(())
    }
}
