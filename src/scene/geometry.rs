//! Set-up checks of the geometry, the last part of [`Scene::validate`]: the DEs must lie where a
//! run can start from, with no force the scene did not mean. Over the pairs of overlapping DEs
//! (D < Ra + Rb, found by the cell grid of [`crate::neighbour`]: O(N)), in this order:
//!
//! 1. no steel DE overlaps a concrete DE (a bar added through a packing without removing the
//!    concrete it crosses: the contact throws the concrete out at hundreds of m/s in the first
//!    step); [`Scene::remove_concrete_near_steel`] removes them, as `fracas_yade.rc.build_beam`
//!    removes the concrete around its bars;
//! 2. no two DEs have coincident centres (D below [`COINCIDENT`] of the smaller radius: the
//!    contact normal is 0/0, a cohesive link's stiffness E·S/D_init infinite);
//! 3. no other pair overlaps by more than [`super::Settings::max_overlap`] of the smaller radius.
//!
//! The pairs joined by a beam link are left out (the bars' spacing and crossings are checked
//! with the bars, [`Scene::validate_values`]). A pair overlaps when Ra + Rb − D exceeds the
//! round-off of DEs placed touching, 1e-9·(Ra + Rb).

use super::Scene;
use crate::core::error::{FracasError, Result};
use crate::core::vec3::{norm2, sub};
use crate::laws::Material;
use crate::neighbour::NeighbourList;

/// Centre distance below which two DEs are coincident, as a fraction of the smaller radius [-].
const COINCIDENT: f64 = 1e-6;

/// Relative round-off of Ra + Rb below which touching DEs do not overlap [-].
const ROUND_OFF: f64 = 1e-9;

/// An overlapping pair: its rows, its overlap Ra + Rb − D [m] and that overlap as a fraction of
/// the smaller radius [-].
#[derive(Debug, Clone, Copy)]
struct Overlap {
    a: usize,
    b: usize,
    depth: f64,
    frac: f64,
}

/// The overlapping pairs of one kind: how many, and the deepest (the first in row order of
/// equally deep ones).
#[derive(Debug, Default)]
struct Overlaps {
    count: usize,
    deepest: Option<Overlap>,
}

impl Overlaps {
    fn add(&mut self, o: Overlap) {
        self.count += 1;
        if self.deepest.is_none_or(|d| o.frac > d.frac) {
            self.deepest = Some(o);
        }
    }
}

impl Scene {
    /// The pairs of DEs with centre distance D < Ra + Rb + `gap` (rows, i < j, sorted).
    fn pairs_within(&self, gap: f64) -> Vec<[u32; 2]> {
        let mut nl = NeighbourList::new(gap, 1.0);
        nl.build(&self.spheres.pos, &self.spheres.radius, &[]);
        std::mem::take(&mut nl.pairs)
    }

    /// (steel row, concrete row) when one of rows `a`, `b` is of a steel material and the other
    /// of a concrete material.
    fn steel_and_concrete(&self, a: usize, b: usize) -> Option<(usize, usize)> {
        let mat = |i: usize| self.materials.get(self.spheres.material[i] as usize);
        match (mat(a), mat(b)) {
            (Some(Material::Steel(_)), Some(Material::Concrete(_))) => Some((a, b)),
            (Some(Material::Concrete(_)), Some(Material::Steel(_))) => Some((b, a)),
            _ => None,
        }
    }

    /// The checks of the module doc, on a scene whose values are valid.
    pub(super) fn validate_geometry(&self) -> Result<()> {
        let s = &self.spheres;
        let tol = self.settings.max_overlap;
        let mut beams: Vec<[u32; 2]> = self
            .beams
            .iter()
            .map(|&[a, b]| [a.min(b), a.max(b)])
            .collect();
        beams.sort_unstable();
        let (mut rebar, mut other) = (Overlaps::default(), Overlaps::default());
        let mut coincident = None;
        for pair in self.pairs_within(0.0) {
            if beams.binary_search(&pair).is_ok() {
                continue;
            }
            let [a, b] = pair.map(|r| r as usize);
            let (ra, rb) = (s.radius[a], s.radius[b]);
            let d = norm2(sub(s.pos[b], s.pos[a])).sqrt();
            let depth = ra + rb - d;
            if depth <= ROUND_OFF * (ra + rb) {
                continue;
            }
            let o = Overlap {
                a,
                b,
                depth,
                frac: depth / ra.min(rb),
            };
            if let Some((steel, concrete)) = self.steel_and_concrete(a, b) {
                rebar.add(Overlap {
                    a: steel,
                    b: concrete,
                    ..o
                });
            } else if d < COINCIDENT * ra.min(rb) {
                coincident.get_or_insert((a, b, d));
            } else if o.frac > tol {
                other.add(o);
            }
        }
        if let Some(o) = rebar.deepest {
            return Err(FracasError::scene(
                "steel-concrete overlap",
                Some(s.id[o.a]),
                format!(
                    "concrete DE id {} overlapping it by {:.3e} m ({:.3} of the smaller radius); \
                     {} steel-concrete pair(s) overlap in all",
                    s.id[o.b], o.depth, o.frac, rebar.count
                ),
                "no concrete DE overlapping a steel DE: remove them with \
                 Scene.remove_concrete_near_steel() (what fracas_yade.rc.build_beam does around \
                 its bars)",
            ));
        }
        if let Some((a, b, d)) = coincident {
            return Err(FracasError::scene(
                "coincident centres",
                Some(s.id[a]),
                format!(
                    "DE ids {} and {} have coincident centres (centre distance {d:.3e} m)",
                    s.id[a], s.id[b]
                ),
                format!("centres at least {COINCIDENT:e} of the smaller radius apart"),
            ));
        }
        if let Some(o) = other.deepest {
            return Err(FracasError::scene(
                "initial overlap",
                Some(s.id[o.a]),
                format!(
                    "{:.3e} m with DE id {} ({:.3} of the smaller radius); {} pair(s) overlap by \
                     more than max_overlap in all",
                    o.depth, s.id[o.b], o.frac, other.count
                ),
                format!(
                    "overlaps of at most max_overlap = {tol} of the smaller radius \
                     (Settings::max_overlap, Scene.max_overlap)"
                ),
            ));
        }
        Ok(())
    }

    /// Removes the concrete DEs whose surface comes closer than `gap` [m] to a steel DE's
    /// (centre distance D < Rc + Rs + gap; `gap` = 0: those overlapping the steel, which
    /// [`Scene::validate`] refuses), as `fracas_yade.rc.build_beam` removes the concrete around
    /// its bars. The other DEs keep their order, the beam links their DEs. Returns the ids
    /// removed; a scene whose values are not valid is left as it is, with the error.
    pub fn remove_concrete_near_steel(&mut self, gap: f64) -> Result<Vec<u64>> {
        if !(gap.is_finite() && gap >= 0.0) {
            return Err(FracasError::scene(
                "gap",
                None,
                gap,
                "a finite value >= 0 [m]",
            ));
        }
        self.validate_values()?;
        let n = self.spheres.len();
        let mut keep = vec![true; n];
        for [a, b] in self.pairs_within(gap) {
            if let Some((_, concrete)) = self.steel_and_concrete(a as usize, b as usize) {
                keep[concrete] = false;
            }
        }
        let removed = (0..n)
            .filter(|&i| !keep[i])
            .map(|i| self.spheres.id[i])
            .collect();
        // the new row of every kept row (beam links join steel DEs, all kept)
        let mut row = vec![0u32; n];
        let mut next = 0;
        for i in 0..n {
            row[i] = next;
            next += keep[i] as u32;
        }
        for beam in &mut self.beams {
            *beam = beam.map(|r| row[r as usize]);
        }
        self.spheres.retain(&keep);
        Ok(removed)
    }
}
