//! The finite elements' time-step tripwire: a lower bound on the elements' critical time step
//! between two estimates, from how far their nodes moved relative to each other since the
//! last one, so that an element shortening quickly (a crushed bar, a folding tube) brings a
//! stability check before dt passes its limit ([`crate::model::Model::tripwire`]).
//!
//! **The bound.** Every element's critical time step is a characteristic length over a wave
//! speed, dt_e = ℓ_e(x)/c with c ≤ c_d = √((λ + 2μ)/ρ) (T4: ℓ ≈ ½ the smallest altitude; T10:
//! a fraction of it; shells: the membrane and shear lengths of the element, their thickness
//! fixed), and ℓ_e is at most 1-Lipschitz in the largest relative motion of the element's
//! nodes (an altitude, the distance from a node to the plane of the opposite face, changes by
//! at most the relative motion of the nodes). With D_e = 2·max_a |Δu_a − Δu_0| (≥ every
//! |Δu_a − Δu_b|, Δu the displacement since the estimate, node 0 the element's first):
//!
//!   dt_crit(x) ≥ dt_crit(x̂) − max_e D_e / c_d.
//!
//! The bound is conservative (a rigid rotation counts as relative motion); the stability
//! suite measures the exact dt/dt_crit at every step of its crushing cases against it. The
//! anchor (x̂, dt_crit(x̂)) is the configuration at t = 0, then of every estimate of the
//! subsystem ([`Subsystem::health`] at the checks), and is carried by checkpoints, so a
//! restarted run trips at the same steps.
//!
//! [`Subsystem::health`]: crate::system::Subsystem::health

use super::group::{Group, ELEMENT_CHUNK};
use crate::core::vec3::{norm2, sub, V3};
use rayon::prelude::*;

/// The configuration of the last estimate of the elements' critical time step.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Anchor {
    /// The elements' critical time step at `pos` [s].
    pub dt_crit: f64,
    /// The node positions of the estimate [m].
    pub pos: Vec<V3>,
}

/// The largest D_e (module doc) of the deformable, uneroded elements of `groups`, with the
/// nodes at `pos` and at `anchor` [m]: the same bits whatever the thread count (a maximum).
/// `scratch` receives the nodes' displacements, each computed once rather than once per
/// element holding the node.
pub fn largest_relative_motion(
    groups: &[Group],
    pos: &[V3],
    anchor: &[V3],
    scratch: &mut Vec<V3>,
) -> f64 {
    scratch.clear();
    scratch.extend(pos.iter().zip(anchor).map(|(&x, &a)| sub(x, a)));
    let du: &[V3] = scratch;
    let moved = |i: u32| du[i as usize];
    let mut largest = 0.0f64;
    for g in groups.iter().filter(|g| !g.rigid && !g.is_empty()) {
        let k = g.kind.nodes();
        let d2 = g
            .conn
            .par_chunks(k * ELEMENT_CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut worst = 0.0f64;
                for (j, nodes) in chunk.chunks_exact(k).enumerate() {
                    if g.eroded[c * ELEMENT_CHUNK + j] {
                        continue;
                    }
                    let base = moved(nodes[0]);
                    // NaN propagates: a non-finite position trips the check
                    for &n in &nodes[1..] {
                        worst = nan_max(worst, norm2(sub(moved(n), base)));
                    }
                }
                worst
            })
            .reduce(|| 0.0, nan_max);
        largest = nan_max(largest, d2);
    }
    2.0 * largest.sqrt()
}

/// The larger of `a` and `b`, NaN if either is.
fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The lower bound dt_crit(x̂) − D/c_d on the elements' critical time step (module doc) for
/// the largest relative motion `motion` [m] and the fastest dilatational wave speed `wave`
/// [m/s]; a bound ≤ 0 or not a number is the smallest positive value (the check must come).
pub fn bound(anchor: &Anchor, motion: f64, wave: f64) -> f64 {
    let b = anchor.dt_crit - motion / wave;
    if b > 0.0 {
        b
    } else {
        f64::MIN_POSITIVE
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::solid::SolidMat;
    use crate::scene::fe::{tet_block, ElementKind};

    fn group_and_nodes(kind: ElementKind) -> (Group, Vec<V3>) {
        let fe = tet_block(
            "b",
            [0.0; 3],
            [0.1, 0.02, 0.02],
            [5, 1, 1],
            kind,
            SolidMat::elastic(7850.0, 210e9, 0.3),
        )
        .unwrap();
        (Group::new(&fe.parts[0], 0, 0), fe.nodes)
    }

    #[test]
    fn a_translation_is_no_relative_motion_and_a_squeeze_bounds_the_shrinking_time_step() {
        for kind in [ElementKind::Tet4, ElementKind::Tet10] {
            let (g, x0) = group_and_nodes(kind);
            let (dt0, _) = g.critical_dt(&x0);
            let wave = g.mat.wave_speed();
            let anchor = Anchor {
                dt_crit: dt0,
                pos: x0.clone(),
            };
            let moved: Vec<V3> = x0.iter().map(|p| [p[0] + 0.3, p[1] - 0.2, p[2]]).collect();
            // (to the round-off of the coordinates, 0.3 m + 0.1 m)
            assert!(
                largest_relative_motion(std::slice::from_ref(&g), &moved, &x0, &mut vec![]) < 1e-15
            );
            // the bar squeezed along y by 1 % … 40 %: the bound stays below the exact value
            for s in [0.01, 0.05, 0.2, 0.4] {
                let x: Vec<V3> = x0.iter().map(|p| [p[0], p[1] * (1.0 - s), p[2]]).collect();
                let d = largest_relative_motion(std::slice::from_ref(&g), &x, &x0, &mut vec![]);
                let exact = g.critical_dt(&x).0;
                let b = bound(&anchor, d, wave);
                assert!(
                    b <= exact,
                    "{kind:?} squeezed {s}: bound {b:e} > exact {exact:e}"
                );
                assert!(exact < dt0);
            }
            let mut nan = x0.clone();
            nan[3][1] = f64::NAN;
            let d = largest_relative_motion(std::slice::from_ref(&g), &nan, &x0, &mut vec![]);
            assert_eq!(bound(&anchor, d, wave), f64::MIN_POSITIVE);
        }
    }
}
