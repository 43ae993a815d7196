//! Bridging zones as a scene describes them: which FE part the DEs are joined to, and the
//! weight η of the finite elements across the overlap (1 where only FE, 0 where only DEs),
//! a linear ramp between two parallel planes or two coaxial cylinders. Plain data in
//! [`super::fe::FeScene::bridges`], checked by [`BridgeSpec::validate`] with errors naming the
//! field and the value; [`crate::coupling::bridging`] does the work.
//!
//! The weights of the two sides, clipped away from 0 so that no mass vanishes
//! (Xiao & Belytschko 2004, §3):
//! w_FE(x) = clamp(η(x), ε, 1), w_DE(x) = clamp(1 − η(x), ε, 1), ε = `min_weight`.

use crate::core::error::{FracasError, Result};
use crate::core::vec3::{dot, norm2, scale, sub, V3};
use serde::{Deserialize, Serialize};

/// The FE weight η across the overlap, a linear ramp of the distance to two surfaces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Ramp {
    /// η = ((x − origin)·n̂)/width clamped to [0, 1]: 0 on the plane through `origin` with
    /// normal `normal` (the DE side), 1 at `width` along n̂ (the FE side).
    Planes {
        /// A point of the plane η = 0 [m].
        origin: V3,
        /// Normal towards the FE side (any length > 0) [-].
        normal: V3,
        /// Distance between the planes η = 0 and η = 1 [m].
        width: f64,
    },
    /// η = (r − r_de)/(r_fe − r_de) clamped to [0, 1], r the distance to the axis through
    /// `centre` along `axis`: DEs inside (r_de < r_fe) or outside (r_de > r_fe).
    Radial {
        /// A point of the axis [m].
        centre: V3,
        /// Axis direction (any length > 0) [-].
        axis: V3,
        /// Radius where η = 0 [m].
        r_de: f64,
        /// Radius where η = 1 [m].
        r_fe: f64,
    },
}

impl Ramp {
    /// η at `x`, in [0, 1].
    pub fn eta(&self, x: V3) -> f64 {
        let t = match *self {
            Ramp::Planes {
                origin,
                normal,
                width,
            } => dot(sub(x, origin), normal) / (norm2(normal).sqrt() * width),
            Ramp::Radial {
                centre,
                axis,
                r_de,
                r_fe,
            } => {
                let d = sub(x, centre);
                let a = scale(axis, 1.0 / norm2(axis).sqrt());
                let r = (norm2(d) - dot(d, a).powi(2)).max(0.0).sqrt();
                (r - r_de) / (r_fe - r_de)
            }
        };
        t.clamp(0.0, 1.0)
    }
}

/// One bridging zone: the DEs where η > 0 are tied to the elements of `part` they lie in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BridgeSpec {
    /// FE part (4-node tetrahedra) the DEs are joined to.
    pub part: String,
    /// The FE weight across the overlap.
    pub ramp: Ramp,
    /// ε: the smallest weight of either side [-], in (0, 0.5].
    #[serde(default = "default_min_weight")]
    pub min_weight: f64,
    /// The overlap as found at t = 0 (empty: to be found from the DEs' positions). A scene
    /// written from a run carries it, so that a resumed run ties the same DEs to the same
    /// points of the same elements with the same weights wherever they have moved.
    #[serde(default)]
    pub overlap: Vec<OverlapDe>,
}

/// A DE of an overlap as found at t = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OverlapDe {
    /// DE id.
    pub id: u64,
    /// The nodes (indices) of the element it lies in.
    pub nodes: [u32; 4],
    /// Their shape functions at its centre (barycentric coordinates, summing to 1) [-].
    pub shape: [f64; 4],
    /// Its weight w_DE [-].
    pub weight: f64,
}

fn default_min_weight() -> f64 {
    0.01
}

impl BridgeSpec {
    /// A zone on `part` with the ramp `ramp` and the default ε = 0.01.
    pub fn new(part: &str, ramp: Ramp) -> BridgeSpec {
        BridgeSpec {
            part: part.to_string(),
            ramp,
            min_weight: default_min_weight(),
            overlap: vec![],
        }
    }

    /// The FE side's weight at `x`.
    pub fn w_fe(&self, x: V3) -> f64 {
        self.ramp.eta(x).clamp(self.min_weight, 1.0)
    }

    /// The DE side's weight at `x`.
    pub fn w_de(&self, x: V3) -> f64 {
        (1.0 - self.ramp.eta(x)).clamp(self.min_weight, 1.0)
    }

    /// Checks the values (`k`: the zone's index, in the field names).
    pub fn validate(&self, k: usize) -> Result<()> {
        let field = |f: &str| format!("fe.bridges[{k}].{f}");
        let eps = self.min_weight;
        if !(eps.is_finite() && eps > 0.0 && eps <= 0.5) {
            return Err(FracasError::scene(
                field("min_weight"),
                None,
                eps,
                "a weight in (0, 0.5]",
            ));
        }
        let dir = |name: &str, v: V3| -> Result<()> {
            super::finite3(&field(name), None, v)?;
            if norm2(v) == 0.0 {
                return Err(FracasError::scene(
                    field(name),
                    None,
                    format!("{v:?}"),
                    "a non-zero direction",
                ));
            }
            Ok(())
        };
        for o in &self.overlap {
            let ok = o.weight.is_finite()
                && (eps..=1.0).contains(&o.weight)
                && o.shape.iter().all(|&l| l.is_finite() && l >= -1e-6)
                && (o.shape.iter().sum::<f64>() - 1.0).abs() < 1e-9;
            if !ok {
                return Err(FracasError::scene(
                    field("overlap"),
                    Some(o.id),
                    format!("weight {}, shape functions {:?}", o.weight, o.shape),
                    format!("a weight in [{eps}, 1] and shape functions >= 0 summing to 1"),
                ));
            }
        }
        match self.ramp {
            Ramp::Planes {
                origin,
                normal,
                width,
            } => {
                super::finite3(&field("ramp.origin"), None, origin)?;
                dir("ramp.normal", normal)?;
                super::positive(&field("ramp.width"), None, width)?;
            }
            Ramp::Radial {
                centre,
                axis,
                r_de,
                r_fe,
            } => {
                super::finite3(&field("ramp.centre"), None, centre)?;
                dir("ramp.axis", axis)?;
                for (name, r) in [("ramp.r_de", r_de), ("ramp.r_fe", r_fe)] {
                    if !(r.is_finite() && r >= 0.0) {
                        return Err(FracasError::scene(field(name), None, r, "a radius >= 0"));
                    }
                }
                if r_de == r_fe {
                    return Err(FracasError::scene(
                        field("ramp.r_fe"),
                        None,
                        r_fe,
                        format!("a radius other than r_de = {r_de}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_are_linear_between_their_surfaces_and_clipped_beyond() {
        let z = BridgeSpec::new(
            "bar",
            Ramp::Planes {
                origin: [1.0, 0.0, 0.0],
                normal: [2.0, 0.0, 0.0],
                width: 0.5,
            },
        );
        assert_eq!(z.ramp.eta([0.0, 3.0, 0.0]), 0.0);
        assert_eq!(z.ramp.eta([1.25, -1.0, 7.0]), 0.5);
        assert_eq!(z.ramp.eta([9.0, 0.0, 0.0]), 1.0);
        assert_eq!((z.w_fe([0.0; 3]), z.w_de([0.0; 3])), (0.01, 1.0));
        assert_eq!(
            (z.w_fe([9.0, 0.0, 0.0]), z.w_de([9.0, 0.0, 0.0])),
            (1.0, 0.01)
        );
        let r = Ramp::Radial {
            centre: [0.0; 3],
            axis: [0.0, 0.0, 3.0],
            r_de: 1.0,
            r_fe: 2.0,
        };
        assert!((r.eta([0.0, 1.5, 4.0]) - 0.5).abs() < 1e-15);
        assert_eq!(r.eta([0.5, 0.0, 0.0]), 0.0);
    }

    #[test]
    fn bad_zones_are_named() {
        let mut z = BridgeSpec::new(
            "bar",
            Ramp::Planes {
                origin: [0.0; 3],
                normal: [0.0; 3],
                width: 1.0,
            },
        );
        let e = z.validate(2).unwrap_err().to_string();
        assert!(e.contains("fe.bridges[2].ramp.normal"), "{e}");
        z.ramp = Ramp::Planes {
            origin: [0.0; 3],
            normal: [1.0, 0.0, 0.0],
            width: -1.0,
        };
        assert!(z.validate(0).unwrap_err().to_string().contains("width"));
        z.ramp = Ramp::Planes {
            origin: [0.0; 3],
            normal: [1.0, 0.0, 0.0],
            width: 1.0,
        };
        z.min_weight = 0.0;
        assert!(z
            .validate(0)
            .unwrap_err()
            .to_string()
            .contains("min_weight"));
    }
}
