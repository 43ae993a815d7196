//! Scene description: plain data a user (Python, YADE, a scene file) fills in, validated once
//! by [`Scene::validate`] before a [`crate::Simulation`] is built from it.
//!
//! Conventions follow YADE: spheres carry their own mass and principal inertia (YADE's
//! `utils.sphere` gives m = 4/3·π·r³·ρ and I = 2/5·m·r²), walls are YADE `utils.wall`
//! (infinite axis-aligned planes), blocked degrees of freedom keep their velocity (which is how
//! YADE imposes motion), materials are YADE `FrictMat` or the cohesive concrete of
//! [`crate::laws::concrete`] ([`crate::laws::concrete::ConcreteMat`]).

use crate::core::error::{FracasError, Result};
use crate::core::vec3::V3;
use crate::laws::Material;
use crate::state::spheres::{Spheres, Wall};

pub mod bridging;
pub mod contact;
pub mod fe;
mod geometry;
mod validate;
pub(crate) use validate::{finite3, positive};

/// Scene-wide settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// Gravity acceleration [m/s²].
    pub gravity: V3,
    /// YADE non-viscous (Cundall) damping coefficient λ of NewtonIntegrator, in [0, 1) [-].
    pub damping: f64,
    /// Time step; None lets the simulation choose `dt_safety · dt_crit` [s].
    pub dt: Option<f64>,
    /// Verlet skin of the neighbour list; None takes 0.25 × the mean radius [m].
    pub verlet_skin: Option<f64>,
    /// Whether bodies interact by contact at all (false: only cohesive links act, as in a
    /// lattice model or an elastic identification test; no neighbour search is done).
    #[serde(default = "yes")]
    pub contacts: bool,
    /// What the run does when dt_crit changes; None: [`DtPolicy::Adapt`] when `dt` is None,
    /// [`DtPolicy::Stop`] when it is given.
    #[serde(default)]
    pub dt_policy: Option<DtPolicy>,
    /// Fraction of dt_crit taken when `dt` is None, and kept by [`DtPolicy::Adapt`] [-], in
    /// (0, 1]; None: 0.5.
    #[serde(default)]
    pub dt_safety: Option<f64>,
    /// Steps between two stability checks: dt_crit estimated again and the [`Guards`]
    /// evaluated (≥ 1; default 50: a check costs about three steps of a settled heap).
    #[serde(default = "fifty")]
    pub check_interval: u64,
    /// Tolerances of the guards against blow-ups that stay finite.
    #[serde(default)]
    pub guards: Guards,
    /// The largest initial overlap Ra + Rb − D of two DEs that [`Scene::validate`] accepts, as
    /// a fraction of the smaller radius; finite and > 0, default [`MAX_OVERLAP`] = 0.25 [-].
    /// Packings start with small or no overlaps (measured: YADE's makeCloud and
    /// `fracas.pack.dense_box` 0, randomDensePack 0.009, `dense_box(overlap='keep')` 0.03, a
    /// YADE JCFpm block on a jittered lattice 0.07, the tests' deliberately pressed lattices up
    /// to 0.19); a set-up mistake (a second packing over the first, DEs placed over others,
    /// radii in the wrong unit) overlaps by the order of a radius, and its contacts would throw
    /// the DEs apart in the first step. A scene that goes on from a run's state, overlaps and
    /// velocities together, may raise it (`dense_box` does between its compression phases).
    /// Checked besides, whatever this value: no steel DE may overlap a concrete DE, no two
    /// centres coincide ([`Scene::validate`]).
    #[serde(default = "max_overlap")]
    pub max_overlap: f64,
}

/// Default of [`Settings::max_overlap`] [-].
pub const MAX_OVERLAP: f64 = 0.25;

fn yes() -> bool {
    true
}

fn fifty() -> u64 {
    50
}

/// What a run does when a stability check finds a new critical time step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum DtPolicy {
    /// dt follows the estimate (YADE's GlobalStiffnessTimeStepper habit): it is kept within
    /// [0.8, 1]·safety·dt_crit, cut to 0.9·safety·dt_crit when above (or above that at a
    /// check a tripwire called: [`crate::fe::tripwire`]'s bound), raised towards it by
    /// at most 10 % per check when below (a scene whose stiffness does not change keeps its
    /// first dt, and its bits).
    Adapt,
    /// dt stays; the run stops with a time-step error naming the step when dt exceeds
    /// dt_crit (unless it allows unstable steps). The limit is dt_crit itself, not the
    /// safety fraction: dt_crit is a Gershgorin bound, below the true limit, and a run started
    /// at safety·dt_crit would stop at the first fluctuation of its estimate.
    Stop,
}

impl DtPolicy {
    /// The policy's name in scene files, Python and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            DtPolicy::Adapt => "adapt",
            DtPolicy::Stop => "stop",
        }
    }

    /// The policy named `name` ("adapt" or "stop").
    pub fn parse(name: &str) -> Result<DtPolicy> {
        match name {
            "adapt" => Ok(DtPolicy::Adapt),
            "stop" => Ok(DtPolicy::Stop),
            _ => Err(FracasError::scene(
                "dt_policy",
                None,
                format!("{name:?}"),
                "\"adapt\" or \"stop\"",
            )),
        }
    }
}

/// Tolerances of the guards that stop a run blowing up while its values stay finite (checked
/// every [`Settings::check_interval`] steps; on by default; `f64::INFINITY` turns one off).
/// Unstable time steps allowed by the user lift the time-step check, not these.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Guards {
    /// Energy created: the run stops when kinetic + elastic + dissipated − external work
    /// exceeds its first value by more than this fraction of the largest energy term [-]
    /// (default 0.5, needs energy tracking: above the leapfrog's contact-switching drift,
    /// which is not booked yet and reaches 5 % in 10⁴ steps of a bouncing packing at 0.5
    /// dt_crit).
    pub energy: f64,
    /// Speed: the run stops when a DE moves faster than this multiple of the scene's bound:
    /// the fastest wave speed √(E/ρ) of its materials + the fastest initial or imposed speed
    /// (DEs, walls) + |g|·t [-] (default 1).
    pub speed: f64,
    /// Overlap: the run stops when two DEs in contact (or a DE and a wall) overlap by more
    /// than this fraction of the smaller radius [-] (default 0.5).
    pub overlap: f64,
}

impl Default for Guards {
    fn default() -> Self {
        Guards {
            energy: 0.5,
            speed: 1.0,
            overlap: 0.5,
        }
    }
}

fn max_overlap() -> f64 {
    MAX_OVERLAP
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            gravity: [0.0; 3],
            damping: 0.0,
            dt: None,
            verlet_skin: None,
            contacts: true,
            dt_policy: None,
            dt_safety: None,
            check_interval: 50,
            guards: Guards::default(),
            max_overlap: MAX_OVERLAP,
        }
    }
}

/// A whole scene: materials, spheres, walls and settings.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// Materials, referenced by index.
    pub materials: Vec<Material>,
    /// The DEs.
    pub spheres: Spheres,
    /// Infinite walls.
    pub walls: Vec<Wall>,
    /// Gravity, damping, time step, skin.
    pub settings: Settings,
    /// Beam links of the bars: rows of two steel DEs of the same material ([`Scene::add_bar`]).
    pub beams: Vec<[u32; 2]>,
    /// Steel–concrete interface laws, per pair of materials (a bar DE and a concrete DE with
    /// no law here only touch by contact).
    pub interfaces: Vec<InterfaceSpec>,
    /// The finite elements (none: a DE-only scene).
    pub fe: fe::FeScene,
}

/// The interface law between the DEs of a steel material and those of a concrete material
/// (links made at t = 0, [`crate::laws::interface`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InterfaceSpec {
    /// Index of the steel material.
    pub steel: u32,
    /// Index of the concrete material.
    pub concrete: u32,
    /// The law's parameters.
    pub law: crate::laws::interface::InterfaceMat,
}

impl Scene {
    /// Adds a material and returns its index.
    pub fn add_material(&mut self, mat: impl Into<Material>) -> u32 {
        self.materials.push(mat.into());
        (self.materials.len() - 1) as u32
    }

    /// Adds a sphere whose mass and inertia follow from its material's density (YADE
    /// `utils.sphere`); returns its row. Values are checked by [`Scene::validate`].
    pub fn add_sphere(&mut self, id: u64, pos: V3, radius: f64, material: u32) -> usize {
        let rho = self
            .materials
            .get(material as usize)
            .map_or(f64::NAN, |m| m.density());
        let mass = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3) * rho;
        let i = 0.4 * mass * radius * radius;
        let s = &mut self.spheres;
        s.id.push(id);
        s.pos.push(pos);
        s.vel.push([0.0; 3]);
        s.ang_vel.push([0.0; 3]);
        s.radius.push(radius);
        s.mass.push(mass);
        s.inertia.push([i; 3]);
        s.material.push(material);
        s.blocked.push(0);
        s.len() - 1
    }

    /// Adds a bar of `diameter` [m] along the polyline `points` (closed, a stirrup, when the
    /// last point is the first): steel DEs of radius d/2 spaced by d (a segment of length L gets
    /// ⌊L/d⌋ intervals of L/⌊L/d⌋ ≥ d; corners are shared), consecutive DEs joined by beam links.
    /// Each DE gets the bar's lumped mass m = ρ·π·r²·(half the lengths of its two links) and the
    /// isotropic inertia ½·m·r², the bar's polar inertia per length (torsion waves travel at
    /// √(G/ρ); the rotatory inertia in bending, a minor term of slender bars, is 6/7 of a
    /// cylinder's). Ids are `first_id`, `first_id + 1`, …; returns the rows.
    pub fn add_bar(
        &mut self,
        first_id: u64,
        points: &[V3],
        diameter: f64,
        material: u32,
    ) -> Result<Vec<usize>> {
        let Some(Material::Steel(steel)) = self.materials.get(material as usize) else {
            return Err(FracasError::scene(
                "bar.material",
                Some(first_id),
                material,
                "the index of a steel material",
            ));
        };
        let rho = steel.density;
        positive("bar.diameter", Some(first_id), diameter)?;
        for p in points {
            finite3("bar.points", Some(first_id), *p)?;
        }
        let closed = points.len() > 2 && points.first() == points.last();
        if points.len() < 2 || (closed && points.len() < 4) {
            return Err(FracasError::scene(
                "bar.points",
                Some(first_id),
                points.len(),
                "at least 2 points (4 for a closed stirrup: 3 corners and the first again)",
            ));
        }
        let mut centres: Vec<V3> = vec![points[0]];
        for (k, w) in points.windows(2).enumerate() {
            let d = crate::core::vec3::sub(w[1], w[0]);
            let len = crate::core::vec3::norm2(d).sqrt();
            let n = (len / diameter * (1.0 + 1e-12)).floor();
            if n < 1.0 {
                return Err(FracasError::scene(
                    "bar.points",
                    Some(first_id),
                    format!("segment {k} of length {len:e} m"),
                    format!("segments at least one bar diameter long ({diameter:e} m): the DE spacing may not fall below the DE diameter"),
                ));
            }
            for i in 1..=n as usize {
                centres.push(crate::core::vec3::add(
                    w[0],
                    crate::core::vec3::scale(d, i as f64 / n),
                ));
            }
        }
        if closed {
            centres.pop(); // the last point is the first DE again
        }
        let r = 0.5 * diameter;
        let area = std::f64::consts::PI * r * r;
        let m = centres.len();
        let links = if closed { m } else { m - 1 };
        let length = |k: usize| {
            let (a, b) = (centres[k], centres[(k + 1) % m]);
            crate::core::vec3::norm2(crate::core::vec3::sub(b, a)).sqrt()
        };
        let row0 = self.spheres.len();
        for (k, c) in centres.iter().enumerate() {
            let before = if k > 0 || closed {
                length((k + m - 1) % m)
            } else {
                0.0
            };
            let after = if k < links { length(k) } else { 0.0 };
            let mass = rho * area * 0.5 * (before + after);
            let row = self.add_sphere(first_id + k as u64, *c, r, material);
            self.spheres.mass[row] = mass;
            self.spheres.inertia[row] = [0.5 * mass * r * r; 3];
        }
        for k in 0..links {
            let (a, b) = (row0 + k, row0 + (k + 1) % m);
            self.beams.push([a.min(b) as u32, a.max(b) as u32]);
        }
        Ok((row0..row0 + m).collect())
    }
}
