//! The `Scene` class (materials, spheres, walls, bars, interfaces and settings being described)
//! and `interface_defaults`.

use super::arrays::{f64_array, int_array, m2_out, rows_of_ids, v3_array, v3_out};
use super::errors::{relabel, scene_err, to_py};
use super::materials::{self, PyConcreteMat, PyFrictMat, PySteelMat};
use crate::core::error::FracasError as RErr;
use crate::io::scene_file;
use crate::laws::interface::InterfaceMat;
use crate::laws::Material;
use crate::scene::{positive, DtPolicy, InterfaceSpec, Scene as RScene};
use crate::state::kinematics::DOF_ALL;
use crate::state::spheres::Wall;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// Parses YADE's blockedDOFs string ("xyzXYZ", lower case translations, upper case rotations).
fn dofs_from_str(s: &str) -> PyResult<u8> {
    let mut b = 0u8;
    for c in s.chars() {
        b |= match c {
            'x' => 1,
            'y' => 2,
            'z' => 4,
            'X' => 8,
            'Y' => 16,
            'Z' => 32,
            _ => {
                return Err(scene_err(
                    "blocked",
                    format!("{s:?}"),
                    "letters of 'xyzXYZ' (YADE blockedDOFs)",
                ))
            }
        };
    }
    Ok(b)
}

/// The blocked DOFs of `k` DEs: a YADE blockedDOFs string for all, or (k,) bit masks.
fn blocked_array(b: &Bound<'_, PyAny>, k: usize) -> PyResult<Vec<u8>> {
    Ok(match b.extract::<String>() {
        Ok(s) => vec![dofs_from_str(&s)?; k],
        Err(_) => int_array(b, "blocked", k, DOF_ALL as u64)?
            .into_iter()
            .map(|x| x as u8)
            .collect(),
    })
}

/// A scene being described: materials, spheres, walls and settings.
#[pyclass(name = "Scene", module = "fracas._core")]
#[derive(Clone)]
pub struct Scene {
    pub(super) inner: RScene,
}

#[pymethods]
impl Scene {
    #[new]
    fn new() -> Self {
        Scene {
            inner: RScene::default(),
        }
    }

    /// Adds a material; returns its index. `material` a fracas.FrictMat, ConcreteMat or
    /// SteelMat object (a copy is stored, as YADE's O.materials.append), or, without it, the
    /// keywords of a YADE FrictMat: young [Pa], poisson = ks/kn [-], frictionAngle [rad],
    /// density [kg/m³], name. Unnamed materials are named mat<k>, concrete<k>, steel<k>. A bad
    /// value raises SceneError naming the field, the index and the value; nothing is added.
    #[pyo3(signature = (material = None, /, **kwargs))]
    fn add_material(
        &mut self,
        py: Python<'_>,
        material: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let m = match material {
            None => materials::from_keywords::<PyFrictMat>(py, kwargs, k)?,
            Some(_) if kwargs.is_some_and(|kw| !kw.is_empty()) => {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "add_material() takes a material object or the keywords of a FrictMat, \
                     not both",
                ))
            }
            Some(obj) => materials::from_object(obj, k)?,
        };
        self.push_material(m)
    }

    /// Adds a cohesive concrete material (Hentz et al. 2004); returns its index. The keywords
    /// are those of fracas.ConcreteMat (this is add_material(fracas.ConcreteMat(...))): young
    /// [Pa] and poisson [-] are macroscopic, alpha, beta, gamma the packing's micro–macro
    /// coefficients (poisson < 1/alpha), tensileStrength T [Pa], cohesion C0 [Pa],
    /// frictionAngle Φi [rad] (Mohr–Coulomb), softening ζ [-] (0: brittle),
    /// residualFrictionAngle Φc [rad] (contacts after rupture), interactionRange γ_int >= 1
    /// [-] (links made at t = 0 up to γ_int·(Ra + Rb)), density [kg/m³], name.
    #[pyo3(signature = (**kwargs))]
    fn add_concrete_material(
        &mut self,
        py: Python<'_>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let m = materials::from_keywords::<PyConcreteMat>(py, kwargs, k)?;
        self.push_material(m)
    }

    /// Adds a reinforcing steel (bars joined by bilinear elasto-plastic beam links); returns its
    /// index. The keywords are those of fracas.SteelMat (this is
    /// add_material(fracas.SteelMat(...))): young E [Pa], poisson ν [-], density ρ [kg/m³],
    /// yieldStress σy [Pa], tangentModulus Et (hardening, 0 <= Et < E) [Pa], ultimateStress
    /// σr >= σy [Pa], ruptureStrain εmax [-], frictionAngle of its contacts [rad] (default
    /// 0.5), name.
    #[pyo3(signature = (**kwargs))]
    fn add_steel_material(
        &mut self,
        py: Python<'_>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let m = materials::from_keywords::<PySteelMat>(py, kwargs, k)?;
        self.push_material(m)
    }

    /// Adds a bar of `diameter` [m] along the polyline `points` (k,3) [m] (closed, a stirrup,
    /// when the last point is the first): steel DEs of the bar's diameter spaced by it, joined
    /// by beam links, with the bar's lumped mass ρ·A·L and inertia ½·m·r². Body ids follow the
    /// largest so far (or start at `first_id`). Returns the ids.
    #[pyo3(signature = (points, diameter, material, *, first_id = None))]
    fn add_bar<'py>(
        &mut self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        diameter: f64,
        material: u32,
        first_id: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let pts = v3_array(points, "points", None)?;
        let next = first_id.unwrap_or_else(|| self.next_id());
        let n0 = self.inner.spheres.len();
        let b0 = self.inner.beams.len();
        let rows = self
            .inner
            .add_bar(next, &pts, diameter, material)
            .map_err(to_py)?;
        // a bar crossing another, or reusing an id, is refused whole
        if let Err(e) = self.inner.validate_values() {
            self.truncate(n0);
            self.inner.beams.truncate(b0);
            return Err(to_py(e));
        }
        let ids: Vec<u64> = rows.iter().map(|&r| self.inner.spheres.id[r]).collect();
        Ok(PyArray1::from_vec(py, ids))
    }

    /// Adds the steel–concrete interface law between the DEs of materials `steel` and
    /// `concrete` (links made at t = 0, see fracas::laws::interface): normalStiffness,
    /// tangentStiffness k_n, k_t [Pa/m], tensileStrength σ_t, compressiveYield σ_c [Pa],
    /// stickStress τ_stick, peakStress τ_max [Pa], peakSlip s_peak [m] (plastic slip at
    /// τ_max), residualStress τ_res [Pa], residualSlip s_res [m], friction μ [-], range
    /// (links up to range·(Rs + Rc)) [-]. `fracas.interface_defaults(fck, d)` gives the fib
    /// Model Code 2010 values as keywords. Returns the law's index.
    #[pyo3(signature = (steel, concrete, *, normalStiffness, tangentStiffness, tensileStrength,
                        compressiveYield, stickStress, peakStress, peakSlip, residualStress,
                        residualSlip, friction = 0.0, range = 1.25, name = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn add_interface(
        &mut self,
        steel: u32,
        concrete: u32,
        normalStiffness: f64,
        tangentStiffness: f64,
        tensileStrength: f64,
        compressiveYield: f64,
        stickStress: f64,
        peakStress: f64,
        peakSlip: f64,
        residualStress: f64,
        residualSlip: f64,
        friction: f64,
        range: f64,
        name: Option<String>,
    ) -> PyResult<usize> {
        let k = self.inner.interfaces.len();
        let law = InterfaceMat {
            name: name.unwrap_or_else(|| format!("interface{k}")),
            normal_stiffness: normalStiffness,
            tangent_stiffness: tangentStiffness,
            tensile_strength: tensileStrength,
            compressive_yield: compressiveYield,
            stick_stress: stickStress,
            peak_stress: peakStress,
            peak_slip: peakSlip,
            residual_stress: residualStress,
            residual_slip: residualSlip,
            friction,
            range,
        };
        self.inner.interfaces.push(InterfaceSpec {
            steel,
            concrete,
            law,
        });
        if let Err(e) = self.inner.validate_values() {
            self.inner.interfaces.pop();
            return Err(to_py(e));
        }
        Ok(k)
    }

    /// Beam links of the bars (m,2) as sphere rows.
    #[getter]
    fn beams<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u64>> {
        let v: Vec<u64> = self
            .inner
            .beams
            .iter()
            .flat_map(|p| [p[0] as u64, p[1] as u64])
            .collect();
        m2_out(py, v)
    }

    /// Sets the initial motion of existing spheres given by body `ids` (k,): `vel`, `angVel`
    /// (k,3) [m/s], [rad/s] and `blocked` (a YADE blockedDOFs string for all, or (k,) bit
    /// masks); what is not given is left as it is. Blocked DOFs keep their velocity, so this
    /// is how motion is imposed on DEs made by `add_bar`. Unknown ids raise SceneError naming
    /// the id; nothing is changed then.
    #[pyo3(signature = (ids, *, vel = None, angVel = None, blocked = None))]
    #[allow(non_snake_case)]
    fn set_motion(
        &mut self,
        ids: &Bound<'_, PyAny>,
        vel: Option<&Bound<'_, PyAny>>,
        angVel: Option<&Bound<'_, PyAny>>,
        blocked: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let rows = rows_of_ids(ids, &self.inner.spheres.id)?;
        let k = rows.len();
        let v = vel.map(|a| v3_array(a, "vel", Some(k))).transpose()?;
        let w = angVel.map(|a| v3_array(a, "angVel", Some(k))).transpose()?;
        let bl = blocked.map(|b| blocked_array(b, k)).transpose()?;
        let old = self.inner.spheres.clone();
        let s = &mut self.inner.spheres;
        for (n, &r) in rows.iter().enumerate() {
            if let Some(v) = &v {
                s.vel[r] = v[n];
            }
            if let Some(w) = &w {
                s.ang_vel[r] = w[n];
            }
            if let Some(b) = &bl {
                s.blocked[r] = b[n];
            }
        }
        if let Err(e) = self.inner.validate_values() {
            self.inner.spheres = old;
            return Err(to_py(e));
        }
        Ok(())
    }

    /// Adds n spheres. `pos` (n,3) [m], `radius` (n,) [m], `material` an index or (n,) indices;
    /// `vel`, `angVel` (n,3); `mass` (n,) [kg] and `inertia` (n,3) [kg·m²] default to the
    /// material density (m = 4/3·π·r³·ρ, I = 2/5·m·r²); `blocked` a YADE blockedDOFs string for
    /// all, or (n,) bit masks; `ids` (n,) unique body ids (default: after the largest id so far).
    /// Returns the ids.
    #[pyo3(signature = (pos, radius, material = None, *, vel = None, angVel = None, mass = None, inertia = None, blocked = None, ids = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn add_spheres<'py>(
        &mut self,
        py: Python<'py>,
        pos: &Bound<'py, PyAny>,
        radius: &Bound<'py, PyAny>,
        material: Option<&Bound<'py, PyAny>>,
        vel: Option<&Bound<'py, PyAny>>,
        angVel: Option<&Bound<'py, PyAny>>,
        mass: Option<&Bound<'py, PyAny>>,
        inertia: Option<&Bound<'py, PyAny>>,
        blocked: Option<&Bound<'py, PyAny>>,
        ids: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let p = v3_array(pos, "pos", None)?;
        let n = p.len();
        let (r, _) = f64_array(radius, "radius", None, Some(n))?;
        let nmat = self.inner.materials.len() as u64;
        if nmat == 0 {
            return Err(scene_err(
                "material",
                "none defined",
                "add_material() before add_spheres()",
            ));
        }
        let mats: Vec<u64> = match material {
            None => vec![0; n],
            Some(m) => match m.extract::<i64>() {
                Ok(v) if v >= 0 && (v as u64) < nmat => vec![v as u64; n],
                Ok(v) => {
                    return Err(scene_err(
                        "material",
                        v,
                        &format!("an index in [0, {}]", nmat - 1),
                    ))
                }
                Err(_) => int_array(m, "material", n, nmat - 1)?,
            },
        };
        let v = vel
            .map(|a| v3_array(a, "vel", Some(n)))
            .transpose()?
            .unwrap_or(vec![[0.0; 3]; n]);
        let w = angVel
            .map(|a| v3_array(a, "angVel", Some(n)))
            .transpose()?
            .unwrap_or(vec![[0.0; 3]; n]);
        let bl = blocked
            .map(|b| blocked_array(b, n))
            .transpose()?
            .unwrap_or(vec![0; n]);
        let next = self.next_id();
        let id: Vec<u64> = match ids {
            None => (next..next + n as u64).collect(),
            Some(a) => int_array(a, "ids", n, u64::MAX)?,
        };
        let m: Option<Vec<f64>> = mass
            .map(|a| f64_array(a, "mass", None, Some(n)).map(|x| x.0))
            .transpose()?;
        let inert = inertia
            .map(|a| v3_array(a, "inertia", Some(n)))
            .transpose()?;
        let start = self.inner.spheres.len();
        for i in 0..n {
            let row = self.inner.add_sphere(id[i], p[i], r[i], mats[i] as u32);
            let s = &mut self.inner.spheres;
            s.vel[row] = v[i];
            s.ang_vel[row] = w[i];
            s.blocked[row] = bl[i];
            if let Some(m) = &m {
                s.mass[row] = m[i];
            }
            if let Some(iv) = &inert {
                s.inertia[row] = iv[i];
            }
        }
        // report the first bad value now, naming the body id
        if let Err(e) = self.inner.validate_values() {
            self.truncate(start);
            return Err(to_py(e));
        }
        Ok(PyArray1::from_vec(py, id))
    }

    /// Adds a YADE `utils.wall`: plane normal to `axis` (0, 1, 2) at coordinate `position` [m],
    /// `sense` ±1 or 0 (both sides), imposed `velocity` along the axis [m/s]. Returns its id.
    #[pyo3(signature = (position, axis, sense = 0, material = 0, velocity = 0.0, id = None))]
    fn add_wall(
        &mut self,
        position: f64,
        axis: i64,
        sense: i64,
        material: i64,
        velocity: f64,
        id: Option<u64>,
    ) -> PyResult<u64> {
        let next = self.next_id();
        let id = id.unwrap_or(next);
        let check = |field: &str, v: i64, lo: i64, hi: i64, what: &str| {
            if v < lo || v > hi {
                Err(to_py(RErr::scene(field, Some(id), v, what)))
            } else {
                Ok(())
            }
        };
        check("wall.axis", axis, 0, 2, "0, 1 or 2 (x, y, z)")?;
        check("wall.sense", sense, -1, 1, "-1, 0 or 1")?;
        check(
            "wall.material",
            material,
            0,
            self.inner.materials.len() as i64 - 1,
            "an existing material index",
        )?;
        self.inner.walls.push(Wall {
            id,
            axis: axis as u8,
            sense: sense as i8,
            position,
            velocity,
            material: material as u32,
        });
        if let Err(e) = self.inner.validate_values() {
            self.inner.walls.pop();
            return Err(to_py(e));
        }
        Ok(id)
    }

    /// Adds a finite-element part with its own nodes: `kind` "tet4", "tet10" (nodes in VTK
    /// order), "shell4" or "shell3"; `nodes` (n, 3) [m]; `elements` (m, k) indices into
    /// `nodes`; `material` a dict (density, young, poisson [SI]; for J2 steel yield_stress and
    /// hardening_modulus H or hardening rows (plastic strain, stress), optional
    /// cowper_symonds (D, q) and erosion_strain); shells: thickness [m], points through the
    /// thickness (default 5), hourglass "stiffness" or "viscous" with its coefficient. The
    /// part's nodes form a node set of its name. `rigid` makes the part one rigid body: a dict
    /// with velocity, angular_velocity (initial, or imposed when imposed=True, times history
    /// (times, factors)), and optional mass, centre, inertia (xx yy zz yz xz xy; default: from
    /// the elements). Returns the index of its first node among the scene's FE nodes.
    #[pyo3(signature = (name, kind, nodes, elements, material, thickness = None, points = 5, hourglass = "stiffness", hourglass_coefficient = 0.01, rigid = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_fe_part(
        &mut self,
        name: &str,
        kind: &str,
        nodes: &Bound<'_, PyAny>,
        elements: &Bound<'_, PyAny>,
        material: &Bound<'_, PyDict>,
        thickness: Option<f64>,
        points: usize,
        hourglass: &str,
        hourglass_coefficient: f64,
        rigid: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<usize> {
        let mat = super::fe::material(material)?;
        let rigid = rigid.map(super::fe::rigid_spec).transpose()?;
        let shell = if kind.starts_with("shell") {
            Some(super::fe::shell_props(thickness, points, hourglass, hourglass_coefficient)?)
        } else {
            None
        };
        let mut fe = self.inner.fe.clone();
        let first = super::fe::add_part(&mut fe, name, kind, nodes, elements, mat, shell)?;
        if let Some(p) = fe.parts.last_mut() {
            p.rigid = rigid;
        }
        fe.validate().map_err(to_py)?;
        self.inner.fe = fe;
        Ok(first)
    }

    /// Adds the finite elements of a gmsh mesh (MSH 4.1, ASCII or binary): `parts` maps the
    /// names of physical groups to dicts with `material` (as in `add_fe_part`) and, for
    /// shells, thickness, points, hourglass, hourglass_coefficient. Every physical group
    /// becomes a node set of its name. The mesh must be the scene's only FE nodes (a scene
    /// holds one mesh).
    fn add_fe_mesh(&mut self, py: Python<'_>, path: PathBuf, parts: &Bound<'_, PyDict>) -> PyResult<()> {
        if !self.inner.fe.nodes.is_empty() {
            return Err(scene_err("fe", "nodes already", "a scene without FE nodes (one mesh per scene)"));
        }
        let mut specs = vec![];
        for (k, v) in parts.iter() {
            let name: String = k.extract()?;
            let d = v.cast::<PyDict>().map_err(|_| scene_err(&format!("parts[{name:?}]"), "not a dict", "dict(material=..., ...)"))?;
            let mat = d
                .get_item("material")?
                .ok_or_else(|| scene_err(&format!("parts[{name:?}].material"), "missing", "a material dict"))?;
            let mat = super::fe::material(mat.cast::<PyDict>().map_err(|_| scene_err("material", "not a dict", "a dict"))?)?;
            let thickness: Option<f64> = d.get_item("thickness")?.map(|t| t.extract()).transpose()?;
            let shell = match thickness {
                Some(_) => Some(super::fe::shell_props(
                    thickness,
                    d.get_item("points")?.map(|t| t.extract()).transpose()?.unwrap_or(5),
                    &d.get_item("hourglass")?.map(|t| t.extract::<String>()).transpose()?.unwrap_or("stiffness".into()),
                    d.get_item("hourglass_coefficient")?.map(|t| t.extract()).transpose()?.unwrap_or(0.01),
                )?),
                None => None,
            };
            specs.push(crate::io::msh::PartSpec { physical: name, material: mat, shell });
        }
        let fe = py.detach(|| -> crate::core::error::Result<_> {
            let mesh = crate::io::msh::read_msh(&path)?;
            let fe = mesh.fe_scene(&specs)?;
            fe.validate()?;
            Ok(fe)
        });
        self.inner.fe = fe.map_err(to_py)?;
        Ok(())
    }

    /// Adds a named set of FE nodes (indices among the scene's FE nodes).
    fn add_node_set(&mut self, name: &str, nodes: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.inner.fe.nodes.len();
        let np = nodes.py().import("numpy")?;
        let list: Vec<i64> = np.call_method1("asarray", (nodes,))?.call_method1("reshape", (-1,))?.call_method0("tolist")?.extract()?;
        let idx = list
            .into_iter()
            .map(|i| if i >= 0 && (i as usize) < n { Ok(i as u32) } else { Err(scene_err("nodes", i, &format!("an index below the FE node count {n}"))) })
            .collect::<PyResult<Vec<u32>>>()?;
        self.inner.fe.node_sets.push(crate::scene::fe::NodeSet { name: name.to_string(), nodes: idx });
        Ok(())
    }

    /// Names of the FE node sets.
    #[getter]
    fn node_sets(&self) -> Vec<String> {
        self.inner.fe.node_sets.iter().map(|s| s.name.clone()).collect()
    }

    /// Holds the DOFs `dofs` ("xyz" translations, "XYZ" rotations of shell nodes) of node set
    /// `set` at zero velocity.
    #[pyo3(signature = (set, dofs = "xyzXYZ"))]
    fn fix(&mut self, set: &str, dofs: &str) -> PyResult<()> {
        let dofs = super::fe::dofs(dofs, true)?;
        super::fe::add_condition(&mut self.inner.fe, crate::scene::fe::FeCondition::Fix { set: set.into(), dofs })
    }

    /// Imposes `velocity` × history(t) [m/s] on the DOFs `dofs` (letters of "xyz") of node set
    /// `set`; `history` (times, factors), piecewise linear (None: 1).
    #[pyo3(signature = (set, velocity, dofs = "xyz", history = None))]
    fn impose_velocity(&mut self, set: &str, velocity: (f64, f64, f64), dofs: &str, history: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let c = crate::scene::fe::FeCondition::Velocity {
            set: set.into(),
            dofs: super::fe::dofs(dofs, false)?,
            velocity: [velocity.0, velocity.1, velocity.2],
            history: super::fe::history(history)?,
        };
        super::fe::add_condition(&mut self.inner.fe, c)
    }

    /// Gives the nodes of `set` the initial velocity `velocity` [m/s].
    fn set_initial_velocity(&mut self, set: &str, velocity: (f64, f64, f64)) -> PyResult<()> {
        let c = crate::scene::fe::FeCondition::Initial { set: set.into(), velocity: [velocity.0, velocity.1, velocity.2] };
        super::fe::add_condition(&mut self.inner.fe, c)
    }

    /// Applies `force` × history(t) [N] (and `moment` × history(t) [N·m], shell nodes) to
    /// every node of `set`.
    #[pyo3(signature = (set, force, history = None, moment = (0.0, 0.0, 0.0)))]
    fn add_load(&mut self, set: &str, force: (f64, f64, f64), history: Option<&Bound<'_, PyAny>>, moment: (f64, f64, f64)) -> PyResult<()> {
        let c = crate::scene::fe::FeCondition::Load { set: set.into(), force: [force.0, force.1, force.2], moment: [moment.0, moment.1, moment.2], history: super::fe::history(history)? };
        super::fe::add_condition(&mut self.inner.fe, c)
    }

    /// Applies `pressure` × history(t) [Pa] on the elements of shell part `part` (along −n̂).
    #[pyo3(signature = (part, pressure, history = None))]
    fn add_pressure(&mut self, part: &str, pressure: f64, history: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let c = crate::scene::fe::FeCondition::Pressure { part: part.into(), pressure, history: super::fe::history(history)? };
        super::fe::add_condition(&mut self.inner.fe, c)
    }

    /// Contact of the DEs with the surfaces of FE parts (`parts`: their names, None: every
    /// part) and, with `between_parts` and `self_contact`, of those surfaces with each other
    /// and with themselves (a folding tube), except the pairs of part names in `apart`;
    /// enforced by `method` "lagrange" (multipliers, no penetration) or "penalty" (factor
    /// `penalty` of the faces' stiffness), with Coulomb `friction` and, for the multipliers,
    /// Newton's `restitution` in [0, 1]; `None` as `method` removes it.
    #[pyo3(signature = (parts = None, method = Some("lagrange"), penalty = 0.1, friction = 0.0,
                        between_parts = false, self_contact = false, apart = None,
                        restitution = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn set_contact(
        &mut self,
        parts: Option<Vec<String>>,
        method: Option<&str>,
        penalty: f64,
        friction: f64,
        between_parts: bool,
        self_contact: bool,
        apart: Option<Vec<(String, String)>>,
        restitution: f64,
    ) -> PyResult<()> {
        use crate::scene::contact::{ContactMethod, ContactSpec};
        let Some(method) = method else {
            self.inner.fe.contact = None;
            return Ok(());
        };
        let method = match method {
            "lagrange" => ContactMethod::Lagrange,
            "penalty" => ContactMethod::Penalty,
            other => {
                return Err(scene_err(
                    "contact.method",
                    format!("{other:?}"),
                    "\"lagrange\" or \"penalty\"",
                ))
            }
        };
        let spec = ContactSpec {
            parts: parts.unwrap_or_default(),
            method,
            penalty,
            friction,
            between_parts,
            self_contact,
            apart: apart
                .unwrap_or_default()
                .into_iter()
                .map(|(a, b)| [a, b])
                .collect(),
            restitution,
        };
        let old = self.inner.fe.contact.replace(spec);
        if let Err(e) = self.inner.fe.validate() {
            self.inner.fe.contact = old;
            return Err(super::errors::to_py(e));
        }
        Ok(())
    }

    /// Joins the DEs to FE part `part` (4-node tetrahedra) by a bridging zone: the FE weight
    /// ramps from 0 on the plane through `origin` with normal `normal` (the DE side) to 1 at
    /// `width` along it; or, with `axis` (and `origin` a point of it), from 0 at radius `r_de`
    /// to 1 at `r_fe` from that axis. Every DE where the weight is > 0 is tied to the element
    /// it lies in; `min_weight` clips both sides' weights (docs/bridging.md).
    #[pyo3(signature = (part, origin, normal = None, width = None, axis = None, r_de = None,
                        r_fe = None, min_weight = 0.01))]
    #[allow(clippy::too_many_arguments)]
    fn add_bridge(
        &mut self,
        part: &str,
        origin: (f64, f64, f64),
        normal: Option<(f64, f64, f64)>,
        width: Option<f64>,
        axis: Option<(f64, f64, f64)>,
        r_de: Option<f64>,
        r_fe: Option<f64>,
        min_weight: f64,
    ) -> PyResult<()> {
        use crate::scene::bridging::{BridgeSpec, Ramp};
        let v = |t: (f64, f64, f64)| [t.0, t.1, t.2];
        let ramp = match (normal, width, axis, r_de, r_fe) {
            (Some(n), Some(w), None, None, None) => Ramp::Planes {
                origin: v(origin),
                normal: v(n),
                width: w,
            },
            (None, None, Some(a), Some(r0), Some(r1)) => Ramp::Radial {
                centre: v(origin),
                axis: v(a),
                r_de: r0,
                r_fe: r1,
            },
            _ => {
                return Err(scene_err(
                    "add_bridge",
                    "the arguments given",
                    "normal and width (planes), or axis, r_de and r_fe (cylinders)",
                ))
            }
        };
        let mut spec = BridgeSpec::new(part, ramp);
        spec.min_weight = min_weight;
        self.inner.fe.bridges.push(spec);
        if let Err(e) = self.inner.fe.validate() {
            self.inner.fe.bridges.pop();
            return Err(super::errors::to_py(e));
        }
        Ok(())
    }

    /// Number of FE nodes and elements.
    #[getter]
    fn num_fe(&self) -> (usize, usize) {
        (self.inner.fe.nodes.len(), self.inner.fe.parts.iter().map(|p| p.elements()).sum())
    }

    /// Gravity [m/s²].
    #[getter]
    fn gravity(&self) -> (f64, f64, f64) {
        let g = self.inner.settings.gravity;
        (g[0], g[1], g[2])
    }
    #[setter]
    fn set_gravity(&mut self, g: &Bound<'_, PyAny>) -> PyResult<()> {
        let (v, _) = f64_array(g, "gravity", None, Some(3))?;
        self.inner.settings.gravity = [v[0], v[1], v[2]];
        Ok(())
    }
    /// YADE NewtonIntegrator damping λ in [0, 1).
    #[getter]
    fn damping(&self) -> f64 {
        self.inner.settings.damping
    }
    #[setter]
    fn set_damping(&mut self, d: f64) {
        self.inner.settings.damping = d;
    }
    /// Time step [s], or None to take dt_safety·dt_crit and follow it.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.settings.dt
    }
    #[setter]
    fn set_dt(&mut self, dt: Option<f64>) {
        self.inner.settings.dt = dt;
    }
    /// What a new estimate of dt_crit does to dt: "adapt" (dt kept within [0.8, 1]·dt_safety·
    /// dt_crit), "stop" (TimeStepError when dt > dt_crit), or None (adapt without a dt, stop
    /// with one).
    #[getter]
    fn dt_policy(&self) -> Option<&'static str> {
        self.inner.settings.dt_policy.map(DtPolicy::name)
    }
    #[setter]
    fn set_dt_policy(&mut self, p: Option<&str>) -> PyResult<()> {
        self.inner.settings.dt_policy = p.map(DtPolicy::parse).transpose().map_err(to_py)?;
        Ok(())
    }
    /// Fraction of dt_crit taken when dt is None and kept by "adapt", in (0, 1], or None (0.5).
    #[getter]
    fn dt_safety(&self) -> Option<f64> {
        self.inner.settings.dt_safety
    }
    #[setter]
    fn set_dt_safety(&mut self, s: Option<f64>) {
        self.inner.settings.dt_safety = s;
    }
    /// Steps between stability checks (dt_crit estimated again, guards evaluated), ≥ 1.
    #[getter]
    fn check_interval(&self) -> u64 {
        self.inner.settings.check_interval
    }
    #[setter]
    fn set_check_interval(&mut self, k: u64) {
        self.inner.settings.check_interval = k;
    }
    /// Guard tolerances as a dict: `energy` (energy created / largest energy term, 0.5),
    /// `speed` (multiple of the scene's speed bound, 1), `overlap` (contact overlap / smaller
    /// radius, 0.5); each > 0, `float("inf")` turns one off. Set with a dict of some of them.
    #[getter]
    fn guards<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.inner.settings.guards;
        let d = PyDict::new(py);
        d.set_item("energy", g.energy)?;
        d.set_item("speed", g.speed)?;
        d.set_item("overlap", g.overlap)?;
        Ok(d)
    }
    #[setter]
    fn set_guards(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut g = self.inner.settings.guards;
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let v: f64 = v.extract()?;
            match key.as_str() {
                "energy" => g.energy = v,
                "speed" => g.speed = v,
                "overlap" => g.overlap = v,
                _ => {
                    return Err(scene_err(
                        &format!("guards[{key:?}]"),
                        v,
                        "a guard among \"energy\", \"speed\", \"overlap\"",
                    ))
                }
            }
        }
        self.inner.settings.guards = g;
        Ok(())
    }
    /// Verlet skin [m], or None for 0.25 × the mean radius.
    #[getter]
    fn verlet_skin(&self) -> Option<f64> {
        self.inner.settings.verlet_skin
    }
    #[setter]
    fn set_verlet_skin(&mut self, s: Option<f64>) {
        self.inner.settings.verlet_skin = s;
    }
    /// Whether bodies interact by contact (False: only cohesive links act; no neighbour search).
    #[getter]
    fn contacts(&self) -> bool {
        self.inner.settings.contacts
    }
    #[setter]
    fn set_contacts(&mut self, on: bool) {
        self.inner.settings.contacts = on;
    }
    /// The largest initial overlap Ra + Rb − D of two DEs that `validate` accepts, as a
    /// fraction of the smaller radius (finite, > 0; default 0.25: above what packings
    /// start with, below a set-up mistake; see fracas::scene::Settings::max_overlap) [-].
    #[getter]
    fn max_overlap(&self) -> f64 {
        self.inner.settings.max_overlap
    }
    #[setter]
    fn set_max_overlap(&mut self, f: f64) -> PyResult<()> {
        positive("max_overlap", None, f).map_err(to_py)?;
        self.inner.settings.max_overlap = f;
        Ok(())
    }
    /// Removes the concrete DEs whose surface comes closer than `gap` [m] to a steel DE's
    /// (centre distance < Rc + Rs + gap; gap = 0: those overlapping the steel, which `validate`
    /// refuses), as fracas_yade.rc.build_beam removes the concrete around its bars: after
    /// `add_bar` through a packing. The other DEs keep their order. Returns the ids removed.
    #[pyo3(signature = (gap = 0.0))]
    fn remove_concrete_near_steel<'py>(
        &mut self,
        py: Python<'py>,
        gap: f64,
    ) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let ids = self.inner.remove_concrete_near_steel(gap).map_err(to_py)?;
        Ok(PyArray1::from_vec(py, ids))
    }
    /// Number of spheres.
    #[getter]
    fn num_spheres(&self) -> usize {
        self.inner.spheres.len()
    }
    /// Number of walls.
    #[getter]
    fn num_walls(&self) -> usize {
        self.inner.walls.len()
    }
    /// Sphere positions (n,3) [m] (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.spheres.pos)
    }
    /// Sphere velocities (n,3) [m/s] (a copy).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.spheres.vel)
    }
    /// Angular velocities (n,3) [rad/s] (a copy).
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.spheres.ang_vel)
    }
    /// Sphere radii (n,) [m].
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.spheres.radius)
    }
    /// Sphere masses (n,) [kg].
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.spheres.mass)
    }
    /// Sphere body ids (n,).
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &self.inner.spheres.id)
    }
    /// Materials as dicts (YADE names; "kind" is FrictMat, Concrete or Steel).
    #[getter]
    fn materials<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for mat in &self.inner.materials {
            l.append(materials::to_dict(py, mat)?)?;
        }
        Ok(l)
    }
    /// Material `index` as a fracas.FrictMat, ConcreteMat or SteelMat object (a copy: changing
    /// it changes this scene only if added again, as a new material).
    fn material<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        let n = self.inner.materials.len();
        let m = self.inner.materials.get(index).ok_or_else(|| {
            scene_err(
                "material",
                index,
                &if n == 0 {
                    "a material index (none defined)".to_string()
                } else {
                    format!("an index in [0, {}]", n - 1)
                },
            )
        })?;
        materials::to_object(py, m)
    }
    /// Walls as dicts.
    #[getter]
    fn walls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for w in &self.inner.walls {
            let d = PyDict::new(py);
            d.set_item("id", w.id)?;
            d.set_item("axis", w.axis)?;
            d.set_item("sense", w.sense)?;
            d.set_item("position", w.position)?;
            d.set_item("velocity", w.velocity)?;
            d.set_item("material", w.material)?;
            l.append(d)?;
        }
        Ok(l)
    }
    /// Checks the whole scene: the values (each addition has checked its own already), then
    /// the initial geometry: no steel DE overlapping a concrete DE (remove them with
    /// `remove_concrete_near_steel`), no coincident centres, no other overlap beyond
    /// `max_overlap`. Raises SceneError naming the field, id and value. `fracas.Simulation`
    /// and `fracas check` check the same; `save` and `load` the values only.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(to_py)
    }
    /// Writes the scene file (its values validated first; the geometry is checked at set-up).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| scene_file::save_scene(&self.inner, &path))
            .map_err(to_py)
    }
    /// Reads a scene file (its values validated; the geometry is checked at set-up).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        py.detach(|| scene_file::load_scene(&path))
            .map(|inner| Scene { inner })
            .map_err(to_py)
    }
    fn __repr__(&self) -> String {
        format!(
            "<fracas.Scene: {} spheres, {} walls, {} materials>",
            self.inner.spheres.len(),
            self.inner.walls.len(),
            self.inner.materials.len()
        )
    }
}

impl Scene {
    /// The body id after the largest so far (spheres and walls), 0 in an empty scene.
    fn next_id(&self) -> u64 {
        self.inner
            .spheres
            .id
            .iter()
            .chain(self.inner.walls.iter().map(|w| &w.id))
            .max()
            .map_or(0, |m| m + 1)
    }

    /// Drops the spheres from row `n` on (a refused addition).
    fn truncate(&mut self, n: usize) {
        let s = &mut self.inner.spheres;
        for v in [
            &mut s.id as &mut dyn Truncate,
            &mut s.pos,
            &mut s.vel,
            &mut s.ang_vel,
            &mut s.radius,
            &mut s.mass,
            &mut s.inertia,
            &mut s.material,
            &mut s.blocked,
        ] {
            v.truncate_to(n);
        }
    }

    fn push_material(&mut self, m: Material) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let probe = RScene {
            materials: vec![m.clone()],
            ..Default::default()
        };
        probe.validate().map_err(|e| to_py(relabel(e, k)))?;
        Ok(self.inner.add_material(m))
    }
}

trait Truncate {
    fn truncate_to(&mut self, n: usize);
}
impl<T> Truncate for Vec<T> {
    fn truncate_to(&mut self, n: usize) {
        self.truncate(n)
    }
}

/// fib Model Code 2010 bond–slip defaults of the steel–concrete interface for concrete of
/// characteristic strength `fck` [Pa] and a ribbed bar of diameter `bar_diameter` [m], as the
/// keywords of `Scene.add_interface` (see fracas::laws::interface::InterfaceMat::default_for).
#[pyfunction]
pub(super) fn interface_defaults<'py>(
    py: Python<'py>,
    fck: f64,
    bar_diameter: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !(fck > 0.0 && fck.is_finite() && bar_diameter > 0.004 && bar_diameter.is_finite()) {
        return Err(scene_err(
            "interface_defaults",
            format!("fck {fck}, bar_diameter {bar_diameter}"),
            "fck > 0 [Pa] and a bar diameter > 4 mm [m]",
        ));
    }
    let m = InterfaceMat::default_for(fck, bar_diameter);
    let d = PyDict::new(py);
    d.set_item("name", m.name)?;
    for (k, v) in [
        ("normalStiffness", m.normal_stiffness),
        ("tangentStiffness", m.tangent_stiffness),
        ("tensileStrength", m.tensile_strength),
        ("compressiveYield", m.compressive_yield),
        ("stickStress", m.stick_stress),
        ("peakStress", m.peak_stress),
        ("peakSlip", m.peak_slip),
        ("residualStress", m.residual_stress),
        ("residualSlip", m.residual_slip),
        ("friction", m.friction),
        ("range", m.range),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}
