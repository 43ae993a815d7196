//! Validation of a scene description: every value a run relies on, checked once, with an
//! error naming the field, the id and the value; then the geometry a run starts from
//! ([`super::geometry`]).

use super::Scene;
use crate::core::error::{FracasError, Result};
use crate::core::vec3::V3;
use crate::laws::Material;
use crate::state::kinematics::{DOF_ALL, DOF_X};

impl Scene {
    /// Checks everything a run relies on: the values, then the initial geometry (overlaps of
    /// steel and concrete, beyond [`super::Settings::max_overlap`], coincident centres); the
    /// error names the field, the id and the value.
    pub fn validate(&self) -> Result<()> {
        self.validate_values()?;
        self.validate_geometry()
    }

    /// Checks the values alone (each body and setting, the bars as built), not how the DEs lie
    /// among each other: for a scene being built up piece by piece, and for a run resumed from
    /// a checkpoint, whose DEs are where the run has pressed them.
    pub(crate) fn validate_values(&self) -> Result<()> {
        self.fe.validate()?;
        let nmat = self.materials.len();
        let angle = "an angle in [0, pi/2) rad";
        let right = std::f64::consts::FRAC_PI_2 - 1e-12;
        for (k, mat) in self.materials.iter().enumerate() {
            let id = Some(k as u64);
            match mat {
                Material::FrictMat(m) => {
                    positive("material.young", id, m.young)?;
                    finite_in(
                        "material.poisson",
                        id,
                        m.poisson,
                        0.0,
                        f64::MAX,
                        "a finite value >= 0",
                    )?;
                    finite_in(
                        "material.friction_angle",
                        id,
                        m.friction_angle,
                        0.0,
                        right,
                        angle,
                    )?;
                    positive("material.density", id, m.density)?;
                }
                Material::Concrete(m) => {
                    positive("concrete.young", id, m.young)?;
                    positive("concrete.density", id, m.density)?;
                    positive("concrete.alpha", id, m.alpha)?;
                    finite_in(
                        "concrete.beta",
                        id,
                        m.beta,
                        f64::MIN,
                        f64::MAX,
                        "a finite value",
                    )?;
                    finite_in(
                        "concrete.gamma",
                        id,
                        m.gamma,
                        f64::MIN,
                        f64::MAX,
                        "a finite value",
                    )?;
                    // strictly below 1/alpha (as documented): 1 - alpha nu > 0 in floating point, Ks > 0
                    if !(m.poisson.is_finite() && m.poisson >= 0.0 && m.alpha * m.poisson < 1.0) {
                        return Err(FracasError::scene(
                            "concrete.poisson",
                            id,
                            m.poisson,
                            format!("a value in [0, 1/alpha) = [0, {}) (Ks = Kn(1 - alpha nu)/(1 + nu) > 0)", 1.0 / m.alpha),
                        ));
                    }
                    let den = m.beta * (1.0 + m.poisson) + m.gamma * (1.0 - m.alpha * m.poisson);
                    if !(den > 0.0) {
                        return Err(FracasError::scene(
                            "concrete.beta, gamma",
                            id,
                            format!("beta(1+nu) + gamma(1-alpha nu) = {den}"),
                            "a positive denominator of the micro-macro relation (Kn > 0)",
                        ));
                    }
                    finite_in(
                        "concrete.tensile_strength",
                        id,
                        m.tensile_strength,
                        0.0,
                        f64::MAX,
                        "a finite value >= 0 [Pa]",
                    )?;
                    finite_in(
                        "concrete.cohesion",
                        id,
                        m.cohesion,
                        0.0,
                        f64::MAX,
                        "a finite value >= 0 [Pa]",
                    )?;
                    finite_in(
                        "concrete.friction_angle",
                        id,
                        m.friction_angle,
                        0.0,
                        right,
                        angle,
                    )?;
                    finite_in(
                        "concrete.softening",
                        id,
                        m.softening,
                        0.0,
                        f64::MAX,
                        "a finite value >= 0 (zeta)",
                    )?;
                    finite_in(
                        "concrete.residual_friction_angle",
                        id,
                        m.residual_friction_angle,
                        0.0,
                        right,
                        angle,
                    )?;
                    finite_in(
                        "concrete.interaction_range",
                        id,
                        m.interaction_range,
                        1.0,
                        f64::MAX,
                        "a finite value >= 1 (gamma_int)",
                    )?;
                }
                Material::Steel(m) => {
                    positive("steel.young", id, m.young)?;
                    finite_in(
                        "steel.poisson",
                        id,
                        m.poisson,
                        0.0,
                        0.5 - 1e-12,
                        "a value in [0, 0.5)",
                    )?;
                    positive("steel.density", id, m.density)?;
                    positive("steel.yield_stress", id, m.yield_stress)?;
                    finite_in(
                        "steel.tangent_modulus",
                        id,
                        m.tangent_modulus,
                        0.0,
                        m.young * (1.0 - 1e-12),
                        "a value in [0, young) [Pa]",
                    )?;
                    if !(m.ultimate_stress.is_finite() && m.ultimate_stress >= m.yield_stress) {
                        return Err(FracasError::scene(
                            "steel.ultimate_stress",
                            id,
                            m.ultimate_stress,
                            format!("a finite value >= yield_stress ({:e} Pa)", m.yield_stress),
                        ));
                    }
                    positive("steel.rupture_strain", id, m.rupture_strain)?;
                    finite_in(
                        "steel.friction_angle",
                        id,
                        m.friction_angle,
                        0.0,
                        right,
                        angle,
                    )?;
                }
            }
        }
        let s = &self.spheres;
        let n = s.pos.len();
        for (name, len) in [
            ("sphere.id", s.id.len()),
            ("sphere.vel", s.vel.len()),
            ("sphere.ang_vel", s.ang_vel.len()),
            ("sphere.radius", s.radius.len()),
            ("sphere.mass", s.mass.len()),
            ("sphere.inertia", s.inertia.len()),
            ("sphere.material", s.material.len()),
            ("sphere.blocked", s.blocked.len()),
        ] {
            if len != n {
                return Err(FracasError::scene(
                    format!("{name} length"),
                    None,
                    len,
                    format!("{n} entries, one per sphere"),
                ));
            }
        }
        let mut ids: Vec<u64> =
            s.id.iter()
                .copied()
                .chain(self.walls.iter().map(|w| w.id))
                .collect();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(FracasError::scene(
                "body id",
                Some(w[0]),
                "used twice",
                "unique ids",
            ));
        }
        for i in 0..n {
            let id = Some(s.id[i]);
            finite3("sphere.pos", id, s.pos[i])?;
            finite3("sphere.vel", id, s.vel[i])?;
            finite3("sphere.ang_vel", id, s.ang_vel[i])?;
            positive("sphere.radius", id, s.radius[i])?;
            if s.material[i] as usize >= nmat {
                return Err(FracasError::scene(
                    "sphere.material",
                    id,
                    s.material[i],
                    format!("a material index below {nmat} (the number of materials)"),
                ));
            }
            if s.blocked[i] & !DOF_ALL != 0 {
                return Err(FracasError::scene(
                    "sphere.blocked",
                    id,
                    s.blocked[i],
                    "bits 0..5 only",
                ));
            }
            let free_trans = s.blocked[i] & 0b111 != 0b111;
            if free_trans {
                positive("sphere.mass", id, s.mass[i])?;
            } else if !(s.mass[i].is_finite() && s.mass[i] >= 0.0) {
                return Err(FracasError::scene(
                    "sphere.mass",
                    id,
                    s.mass[i],
                    "a finite value >= 0",
                ));
            }
            for k in 0..3 {
                let v = s.inertia[i][k];
                if s.blocked[i] & (DOF_X << (3 + k)) == 0 {
                    positive("sphere.inertia", id, v)?;
                } else if !(v.is_finite() && v >= 0.0) {
                    return Err(FracasError::scene(
                        "sphere.inertia",
                        id,
                        v,
                        "a finite value >= 0",
                    ));
                }
            }
        }
        self.validate_beams()?;
        for (k, spec) in self.interfaces.iter().enumerate() {
            let id = Some(k as u64);
            let kind = |m: u32| self.materials.get(m as usize);
            if !matches!(kind(spec.steel), Some(Material::Steel(_))) {
                return Err(FracasError::scene(
                    "interface.steel",
                    id,
                    spec.steel,
                    "the index of a steel material",
                ));
            }
            if !matches!(kind(spec.concrete), Some(Material::Concrete(_))) {
                return Err(FracasError::scene(
                    "interface.concrete",
                    id,
                    spec.concrete,
                    "the index of a concrete material",
                ));
            }
            if self.interfaces[..k]
                .iter()
                .any(|o| (o.steel, o.concrete) == (spec.steel, spec.concrete))
            {
                return Err(FracasError::scene(
                    "interface",
                    id,
                    format!("materials ({}, {}) again", spec.steel, spec.concrete),
                    "one law per pair of materials",
                ));
            }
            spec.law.validate(id)?;
        }
        for w in &self.walls {
            let id = Some(w.id);
            if w.axis > 2 {
                return Err(FracasError::scene(
                    "wall.axis",
                    id,
                    w.axis,
                    "0, 1 or 2 (x, y, z)",
                ));
            }
            if !(-1..=1).contains(&w.sense) {
                return Err(FracasError::scene("wall.sense", id, w.sense, "-1, 0 or 1"));
            }
            finite_in(
                "wall.position",
                id,
                w.position,
                f64::MIN,
                f64::MAX,
                "a finite value",
            )?;
            finite_in(
                "wall.velocity",
                id,
                w.velocity,
                f64::MIN,
                f64::MAX,
                "a finite value",
            )?;
            if w.material as usize >= nmat {
                return Err(FracasError::scene(
                    "wall.material",
                    id,
                    w.material,
                    format!("a material index below {nmat} (the number of materials)"),
                ));
            }
        }
        let st = &self.settings;
        finite3("gravity", None, st.gravity)?;
        finite_in(
            "damping",
            None,
            st.damping,
            0.0,
            1.0 - 1e-15,
            "a value in [0, 1)",
        )?;
        if let Some(dt) = st.dt {
            positive("dt", None, dt)?;
        }
        if let Some(skin) = st.verlet_skin {
            positive("verlet_skin", None, skin)?;
        }
        if let Some(safety) = st.dt_safety {
            finite_in(
                "dt_safety",
                None,
                safety,
                f64::MIN_POSITIVE,
                1.0,
                "a value in (0, 1]",
            )?;
        }
        if st.check_interval == 0 {
            return Err(FracasError::scene(
                "check_interval",
                None,
                0,
                "at least 1 step",
            ));
        }
        let g = &st.guards;
        for (name, v) in [
            ("guards.energy", g.energy),
            ("guards.speed", g.speed),
            ("guards.overlap", g.overlap),
        ] {
            // infinity turns a guard off; 0, negative or NaN would trip it always or never
            if !(v > 0.0) {
                return Err(FracasError::scene(
                    name,
                    None,
                    v,
                    "a tolerance > 0 (inf turns the guard off)",
                ));
            }
        }
        positive("max_overlap", None, st.max_overlap)?;
        Ok(())
    }
}

impl Scene {
    /// Beam links: two distinct DEs of one steel material, each pair once, spaced by at least
    /// the sum of their radii and at most twice that; and, when there are bars, no two steel
    /// DEs overlapping unless a beam link joins them (bars crossing each other).
    fn validate_beams(&self) -> Result<()> {
        let s = &self.spheres;
        let n = s.len();
        let steel = |i: usize| matches!(self.materials[s.material[i] as usize], Material::Steel(_));
        let mut seen = self.beams.clone();
        for b in &mut seen {
            b.sort_unstable();
        }
        seen.sort_unstable();
        if let Some(w) = seen.windows(2).find(|w| w[0] == w[1]) {
            return Err(FracasError::scene(
                "beam",
                Some(s.id[w[0][0] as usize]),
                format!("the link to id {} given twice", s.id[w[0][1] as usize]),
                "each pair once",
            ));
        }
        for (k, &[a, b]) in self.beams.iter().enumerate() {
            let (a, b) = (a as usize, b as usize);
            if a >= n || b >= n || a == b {
                return Err(FracasError::scene(
                    "beam",
                    Some(k as u64),
                    format!("rows [{a}, {b}]"),
                    format!("two distinct sphere rows below {n}"),
                ));
            }
            if !steel(a) || !steel(b) || s.material[a] != s.material[b] {
                return Err(FracasError::scene(
                    "beam",
                    Some(s.id[a]),
                    format!(
                        "a link to id {} (materials {:?} and {:?})",
                        s.id[b],
                        self.materials[s.material[a] as usize].name(),
                        self.materials[s.material[b] as usize].name()
                    ),
                    "two DEs of the same steel material",
                ));
            }
            let d = crate::core::vec3::norm2(crate::core::vec3::sub(s.pos[b], s.pos[a])).sqrt();
            let rs = s.radius[a] + s.radius[b];
            if !(d >= rs * (1.0 - 1e-9) && d <= 2.0 * rs) {
                return Err(FracasError::scene(
                    "beam spacing",
                    Some(s.id[a]),
                    format!("{d:e} m to id {}", s.id[b]),
                    format!("a centre distance in [{rs:e}, {:e}] m: at least the DE diameter (no overlap), at most twice", 2.0 * rs),
                ));
            }
        }
        // steel DEs of different bars (or far apart in one) may not overlap: a check of the bars
        // as built (a checkpoint installs its bars' links with their state, and its steel DEs
        // may be pressed together by then)
        let rows: Vec<usize> = (0..n).filter(|&i| steel(i)).collect();
        if rows.len() >= 2 && !self.beams.is_empty() {
            let pos: Vec<V3> = rows.iter().map(|&i| s.pos[i]).collect();
            let rad: Vec<f64> = rows.iter().map(|&i| s.radius[i]).collect();
            let mut nl = crate::neighbour::NeighbourList::new(0.0, 1.0);
            nl.build(&pos, &rad, &[]);
            for &[p, q] in &nl.pairs {
                let (a, b) = (rows[p as usize], rows[q as usize]);
                let d = crate::core::vec3::norm2(crate::core::vec3::sub(s.pos[b], s.pos[a])).sqrt();
                let pair = [a.min(b) as u32, a.max(b) as u32];
                if d < (s.radius[a] + s.radius[b]) * (1.0 - 1e-9)
                    && seen.binary_search(&pair).is_err()
                {
                    return Err(FracasError::scene(
                        "bars",
                        Some(s.id[a]),
                        format!(
                            "overlapping steel DE id {} (centre distance {d:e} m)",
                            s.id[b]
                        ),
                        "steel DEs of different bars at least one DE diameter apart",
                    ));
                }
            }
        }
        Ok(())
    }
}

pub(crate) fn positive(field: &str, id: Option<u64>, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FracasError::scene(field, id, v, "a finite value > 0"))
    }
}

fn finite_in(field: &str, id: Option<u64>, v: f64, lo: f64, hi: f64, expected: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(FracasError::scene(field, id, v, expected))
    }
}

pub(crate) fn finite3(field: &str, id: Option<u64>, v: V3) -> Result<()> {
    if crate::core::vec3::is_finite(v) {
        Ok(())
    } else {
        Err(FracasError::scene(
            field,
            id,
            format!("{v:?}"),
            "finite components",
        ))
    }
}
