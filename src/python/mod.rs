//! Python bindings (`fracas._core`): convert and delegate. Arrays come in as numpy arrays (or
//! sequences) and are checked for dtype and shape, naming the field; results go out as new
//! numpy arrays. Errors are the `fracas.FracasError` hierarchy:
//! `SceneError(FracasError, ValueError)` ⊃ `TimeStepError`, `FormatError(FracasError, ValueError)`,
//! `FracasIOError(FracasError, OSError)`, `NumericError(FracasError, ArithmeticError)`.

use crate::core::error::FracasError as RErr;
use crate::io::{checkpoint, scene_file, vtk::Series};
use crate::laws::concrete::ConcreteMat;
use crate::laws::contact::FrictMat;
use crate::laws::interface::InterfaceMat;
use crate::laws::steel::SteelMat;
use crate::laws::Material;
use crate::scene::{InterfaceSpec, Scene as RScene};
use crate::simulation::{LinkConstants, SimOptions, Simulation as RSim};
use crate::state::kinematics::DOF_ALL;
use crate::state::spheres::Wall;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyType};
use std::path::PathBuf;

static ERRORS: PyOnceLock<Vec<Py<PyType>>> = PyOnceLock::new();
const ERROR_NAMES: [&str; 6] = [
    "FracasError",
    "SceneError",
    "TimeStepError",
    "FormatError",
    "FracasIOError",
    "NumericError",
];

fn make_errors(py: Python<'_>) -> PyResult<Vec<Py<PyType>>> {
    let b = py.import("builtins")?;
    let ty = b.getattr("type")?;
    let mk = |name: &str, bases: Vec<Bound<'_, PyAny>>, doc: &str| -> PyResult<Py<PyType>> {
        let d = PyDict::new(py);
        d.set_item("__module__", "fracas")?;
        d.set_item("__doc__", doc)?;
        let bases = pyo3::types::PyTuple::new(py, bases)?;
        Ok(ty.call1((name, bases, d))?.cast_into::<PyType>()?.unbind())
    };
    let base = mk(
        "FracasError",
        vec![b.getattr("Exception")?],
        "Base class of every fracas error.",
    )?;
    let scene = mk(
        "SceneError",
        vec![base.bind(py).clone().into_any(), b.getattr("ValueError")?],
        "Invalid scene or argument; the message names the field, the id and the value.",
    )?;
    let dt = mk(
        "TimeStepError",
        vec![scene.bind(py).clone().into_any()],
        "dt exceeds the critical time step.",
    )?;
    let fmt = mk(
        "FormatError",
        vec![base.bind(py).clone().into_any(), b.getattr("ValueError")?],
        "A scene or checkpoint file that cannot be read (corrupt, truncated, wrong version).",
    )?;
    let io = mk(
        "FracasIOError",
        vec![base.bind(py).clone().into_any(), b.getattr("OSError")?],
        "I/O failure.",
    )?;
    let num = mk(
        "NumericError",
        vec![
            base.bind(py).clone().into_any(),
            b.getattr("ArithmeticError")?,
        ],
        "A non-finite value appeared during a run; the message says where and when.",
    )?;
    Ok(vec![base, scene, dt, fmt, io, num])
}

fn err_class(py: Python<'_>, k: usize) -> Bound<'_, PyType> {
    ERRORS.get(py).expect("errors created at module init")[k]
        .bind(py)
        .clone()
}

fn to_py(e: RErr) -> PyErr {
    Python::attach(|py| {
        let k = match e {
            RErr::Scene { .. } => 1,
            RErr::TimeStep { .. } => 2,
            RErr::Format { .. } => 3,
            RErr::Io { .. } => 4,
            RErr::Numeric { .. } => 5,
            RErr::Rank { .. } => 0,
        };
        PyErr::from_type(err_class(py, k), e.to_string())
    })
}

fn scene_err(field: &str, value: impl std::fmt::Display, expected: &str) -> PyErr {
    to_py(RErr::scene(field, None, value, expected))
}

/// Float64 array of shape (rows, cols) (cols None: 1-D), rows checked if given.
fn f64_array(
    obj: &Bound<'_, PyAny>,
    field: &str,
    cols: Option<usize>,
    rows: Option<usize>,
) -> PyResult<(Vec<f64>, usize)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        scene_err(
            field,
            format!("an object numpy cannot read ({e})"),
            "a float64 array",
        )
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let size: usize = dtype.getattr("itemsize")?.extract()?;
    let name: String = dtype.getattr("name")?.extract()?;
    let is_list = !obj.is_instance(&np.getattr("ndarray")?)?;
    // float64 as is; integers (exact) and lists of numbers converted; float32 and others refused
    let arr = if kind == "f" && size == 8 {
        arr
    } else if kind == "i" || kind == "u" || (is_list && kind == "f") {
        np.call_method1("asarray", (obj, "float64"))?
    } else {
        return Err(scene_err(
            &format!("{field} dtype"),
            name,
            "float64 (convert with numpy.asarray(x, dtype=numpy.float64))",
        ));
    };
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let ok = match cols {
        Some(c) => shape.len() == 2 && shape[1] == c,
        None => shape.len() == 1,
    };
    let want = match cols {
        Some(c) => format!(
            "shape ({}, {c})",
            rows.map_or("n".into(), |r| r.to_string())
        ),
        None => format!("shape ({},)", rows.map_or("n".into(), |r| r.to_string())),
    };
    if !ok || rows.is_some_and(|r| shape.first() != Some(&r)) {
        return Err(scene_err(
            &format!("{field} shape"),
            format!("{shape:?}"),
            &want,
        ));
    }
    let a = arr
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| scene_err(field, name, "a float64 array"))?;
    let ro = a.readonly();
    let data: Vec<f64> = ro.as_array().iter().copied().collect();
    Ok((data, shape[0]))
}

fn v3_array(obj: &Bound<'_, PyAny>, field: &str, rows: Option<usize>) -> PyResult<Vec<[f64; 3]>> {
    let (d, _) = f64_array(obj, field, Some(3), rows)?;
    Ok(d.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Integer array (any integer dtype) of shape (rows,), values in [0, max].
fn int_array(obj: &Bound<'_, PyAny>, field: &str, rows: usize, max: u64) -> PyResult<Vec<u64>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        scene_err(
            field,
            format!("an object numpy cannot read ({e})"),
            "an integer array",
        )
    })?;
    let dtype = arr.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let name: String = dtype.getattr("name")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(scene_err(
            &format!("{field} dtype"),
            name,
            "an integer dtype",
        ));
    }
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape != [rows] {
        return Err(scene_err(
            &format!("{field} shape"),
            format!("{shape:?}"),
            &format!("shape ({rows},)"),
        ));
    }
    let list: Vec<i128> = arr.call_method0("tolist")?.extract()?;
    list.into_iter()
        .map(|v| {
            if v < 0 || v as u128 > max as u128 {
                Err(scene_err(field, v, &format!("an integer in [0, {max}]")))
            } else {
                Ok(v as u64)
            }
        })
        .collect()
}

/// The sphere rows of the body ids `ids` (any integer array), or a SceneError naming the first
/// unknown id.
fn rows_of_ids(ids: &Bound<'_, PyAny>, id: &[u64]) -> PyResult<Vec<usize>> {
    let np = ids.py().import("numpy")?;
    let k: usize = np
        .call_method1("size", (ids,))
        .and_then(|v| v.extract())
        .map_err(|e| scene_err("ids", e, "an integer array of body ids"))?;
    let want = int_array(&np.call_method1("ravel", (ids,))?, "ids", k, u64::MAX)?;
    let row_of: std::collections::HashMap<u64, usize> =
        id.iter().enumerate().map(|(r, &i)| (i, r)).collect();
    want.iter()
        .map(|i| {
            row_of.get(i).copied().ok_or_else(|| {
                to_py(RErr::scene(
                    "ids",
                    Some(*i),
                    i,
                    "the id of an existing sphere",
                ))
            })
        })
        .collect()
}

/// Sets `rows` and `ids` (m,2) of the pairs `pairs` (sphere rows) in `d`.
fn pair_arrays(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    pairs: &[[u32; 2]],
    id: &[u64],
) -> PyResult<()> {
    let m = pairs.len();
    let rows: Vec<u64> = pairs
        .iter()
        .flat_map(|p| [p[0] as u64, p[1] as u64])
        .collect();
    let ids: Vec<u64> = pairs
        .iter()
        .flat_map(|p| [id[p[0] as usize], id[p[1] as usize]])
        .collect();
    d.set_item(
        "rows",
        Array2::from_shape_vec((m, 2), rows)
            .expect("m×2")
            .into_pyarray(py),
    )?;
    d.set_item(
        "ids",
        Array2::from_shape_vec((m, 2), ids)
            .expect("m×2")
            .into_pyarray(py),
    )?;
    Ok(())
}

fn v3_out<'py>(py: Python<'py>, a: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = a.iter().flat_map(|v| v.iter().copied()).collect();
    Array2::from_shape_vec((a.len(), 3), flat)
        .expect("n×3")
        .into_pyarray(py)
}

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

/// A scene being described: materials, spheres, walls and settings.
#[pyclass(name = "Scene", module = "fracas._core")]
#[derive(Clone)]
pub struct Scene {
    inner: RScene,
}

#[pymethods]
impl Scene {
    #[new]
    fn new() -> Self {
        Scene {
            inner: RScene::default(),
        }
    }

    /// Adds a YADE FrictMat; returns its index. young [Pa], poisson = ks/kn [-],
    /// frictionAngle [rad], density [kg/m³].
    #[pyo3(signature = (*, young, poisson, frictionAngle, density, name = None))]
    #[allow(non_snake_case)]
    fn add_material(
        &mut self,
        young: f64,
        poisson: f64,
        frictionAngle: f64,
        density: f64,
        name: Option<String>,
    ) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let m = FrictMat {
            name: name.unwrap_or_else(|| format!("mat{k}")),
            young,
            poisson,
            friction_angle: frictionAngle,
            density,
        };
        self.push_material(m.into())
    }

    /// Adds a cohesive concrete material (Hentz et al. 2004); returns its index. young [Pa] and
    /// poisson [-] are macroscopic, alpha, beta, gamma the packing's micro–macro coefficients
    /// (poisson < 1/alpha), tensileStrength T [Pa], cohesion C0 [Pa], frictionAngle Φi [rad]
    /// (Mohr–Coulomb), softening ζ [-] (0: brittle), residualFrictionAngle Φc [rad] (contacts
    /// after rupture), interactionRange γ_int >= 1 [-] (links made at t = 0 up to
    /// γ_int·(Ra + Rb)), density [kg/m³].
    #[pyo3(signature = (*, young, poisson, density, alpha, beta, gamma, tensileStrength, cohesion,
                        frictionAngle, softening, residualFrictionAngle, interactionRange, name = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn add_concrete_material(
        &mut self,
        young: f64,
        poisson: f64,
        density: f64,
        alpha: f64,
        beta: f64,
        gamma: f64,
        tensileStrength: f64,
        cohesion: f64,
        frictionAngle: f64,
        softening: f64,
        residualFrictionAngle: f64,
        interactionRange: f64,
        name: Option<String>,
    ) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let m = ConcreteMat {
            name: name.unwrap_or_else(|| format!("concrete{k}")),
            young,
            poisson,
            density,
            alpha,
            beta,
            gamma,
            tensile_strength: tensileStrength,
            cohesion,
            friction_angle: frictionAngle,
            softening,
            residual_friction_angle: residualFrictionAngle,
            interaction_range: interactionRange,
        };
        self.push_material(m.into())
    }

    /// Adds a reinforcing steel (bars joined by bilinear elasto-plastic beam links); returns its
    /// index. young E [Pa], poisson ν [-], density ρ [kg/m³], yieldStress σy [Pa],
    /// tangentModulus Et (hardening, 0 <= Et < E) [Pa], ultimateStress σr >= σy [Pa],
    /// ruptureStrain εmax [-], frictionAngle of its contacts [rad].
    #[pyo3(signature = (*, young, poisson, density, yieldStress, tangentModulus, ultimateStress,
                        ruptureStrain, frictionAngle = 0.5, name = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn add_steel_material(
        &mut self,
        young: f64,
        poisson: f64,
        density: f64,
        yieldStress: f64,
        tangentModulus: f64,
        ultimateStress: f64,
        ruptureStrain: f64,
        frictionAngle: f64,
        name: Option<String>,
    ) -> PyResult<u32> {
        let k = self.inner.materials.len();
        let m = SteelMat {
            name: name.unwrap_or_else(|| format!("steel{k}")),
            young,
            poisson,
            density,
            yield_stress: yieldStress,
            tangent_modulus: tangentModulus,
            ultimate_stress: ultimateStress,
            rupture_strain: ruptureStrain,
            friction_angle: frictionAngle,
        };
        self.push_material(m.into())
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
        let next = first_id.unwrap_or_else(|| {
            self.inner
                .spheres
                .id
                .iter()
                .chain(self.inner.walls.iter().map(|w| &w.id))
                .max()
                .map_or(0, |m| m + 1)
        });
        let n0 = self.inner.spheres.len();
        let b0 = self.inner.beams.len();
        let rows = self
            .inner
            .add_bar(next, &pts, diameter, material)
            .map_err(to_py)?;
        // a bar crossing another, or reusing an id, is refused whole
        if let Err(e) = self.inner.validate() {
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
        if let Err(e) = self.inner.validate() {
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
        Array2::from_shape_vec((self.inner.beams.len(), 2), v)
            .expect("m×2")
            .into_pyarray(py)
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
        let bl: Option<Vec<u8>> = match blocked {
            None => None,
            Some(b) => Some(match b.extract::<String>() {
                Ok(s) => vec![dofs_from_str(&s)?; k],
                Err(_) => int_array(b, "blocked", k, DOF_ALL as u64)?
                    .into_iter()
                    .map(|x| x as u8)
                    .collect(),
            }),
        };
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
        if let Err(e) = self.inner.validate() {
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
        let bl: Vec<u8> = match blocked {
            None => vec![0; n],
            Some(b) => match b.extract::<String>() {
                Ok(s) => vec![dofs_from_str(&s)?; n],
                Err(_) => int_array(b, "blocked", n, DOF_ALL as u64)?
                    .into_iter()
                    .map(|x| x as u8)
                    .collect(),
            },
        };
        let next = self
            .inner
            .spheres
            .id
            .iter()
            .chain(self.inner.walls.iter().map(|w| &w.id))
            .max()
            .map_or(0, |m| m + 1);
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
        if let Err(e) = self.inner.validate() {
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
        let next = self
            .inner
            .spheres
            .id
            .iter()
            .chain(self.inner.walls.iter().map(|w| &w.id))
            .max()
            .map_or(0, |m| m + 1);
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
        if let Err(e) = self.inner.validate() {
            self.inner.walls.pop();
            return Err(to_py(e));
        }
        Ok(id)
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
    /// Time step [s], or None to take 0.5·dt_crit.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.settings.dt
    }
    #[setter]
    fn set_dt(&mut self, dt: Option<f64>) {
        self.inner.settings.dt = dt;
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
    /// Materials as dicts (YADE names; "kind" is FrictMat or Concrete).
    #[getter]
    fn materials<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for mat in &self.inner.materials {
            let d = PyDict::new(py);
            d.set_item("name", mat.name())?;
            d.set_item("density", mat.density())?;
            match mat {
                Material::FrictMat(m) => {
                    d.set_item("kind", "FrictMat")?;
                    d.set_item("young", m.young)?;
                    d.set_item("poisson", m.poisson)?;
                    d.set_item("frictionAngle", m.friction_angle)?;
                }
                Material::Concrete(m) => {
                    d.set_item("kind", "Concrete")?;
                    for (k, v) in [
                        ("young", m.young),
                        ("poisson", m.poisson),
                        ("alpha", m.alpha),
                        ("beta", m.beta),
                        ("gamma", m.gamma),
                        ("tensileStrength", m.tensile_strength),
                        ("cohesion", m.cohesion),
                        ("frictionAngle", m.friction_angle),
                        ("softening", m.softening),
                        ("residualFrictionAngle", m.residual_friction_angle),
                        ("interactionRange", m.interaction_range),
                    ] {
                        d.set_item(k, v)?;
                    }
                }
                Material::Steel(m) => {
                    d.set_item("kind", "Steel")?;
                    for (k, v) in [
                        ("young", m.young),
                        ("poisson", m.poisson),
                        ("yieldStress", m.yield_stress),
                        ("tangentModulus", m.tangent_modulus),
                        ("ultimateStress", m.ultimate_stress),
                        ("ruptureStrain", m.rupture_strain),
                        ("frictionAngle", m.friction_angle),
                    ] {
                        d.set_item(k, v)?;
                    }
                }
            }
            l.append(d)?;
        }
        Ok(l)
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
    /// Checks the whole scene; raises SceneError naming the field, id and value.
    fn validate(&self) -> PyResult<()> {
        self.inner.validate().map_err(to_py)
    }
    /// Writes the scene file (validated first).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| scene_file::save_scene(&self.inner, &path))
            .map_err(to_py)
    }
    /// Reads a scene file.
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

fn relabel(e: RErr, id: usize) -> RErr {
    match e {
        RErr::Scene {
            field,
            value,
            expected,
            ..
        } => RErr::Scene {
            field,
            id: Some(id as u64),
            value,
            expected,
        },
        e => e,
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

/// A simulation built from a Scene.
#[pyclass(name = "Simulation", module = "fracas._core")]
pub struct Simulation {
    inner: RSim,
    series: Option<(PathBuf, Series)>,
}

#[pymethods]
impl Simulation {
    /// Validates `scene`, builds the pipeline and estimates dt_crit. `dt` [s] overrides the
    /// scene's (default dt_safety·dt_crit); dt > dt_crit raises TimeStepError unless
    /// `allow_unstable`. `threads`: size of the simulation's own thread pool (default: rayon's
    /// global pool, RAYON_NUM_THREADS).
    #[new]
    #[pyo3(signature = (scene, dt = None, *, allow_unstable = false, track_energy = true, threads = None, dt_safety = 0.5, create_links = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &Scene,
        dt: Option<f64>,
        allow_unstable: bool,
        track_energy: bool,
        threads: Option<usize>,
        dt_safety: f64,
        create_links: bool,
    ) -> PyResult<Self> {
        let sc = scene.inner.clone();
        let opts = SimOptions {
            dt,
            dt_safety,
            allow_unstable,
            track_energy,
            threads,
            create_links,
        };
        let inner = py.detach(|| RSim::new(sc, opts)).map_err(to_py)?;
        Ok(Simulation {
            inner,
            series: None,
        })
    }

    /// Runs `steps` steps without holding the GIL. On a non-finite value raises NumericError
    /// (the state stays readable, at the failing step).
    fn run(&mut self, py: Python<'_>, steps: u64) -> PyResult<()> {
        let sim = &mut self.inner;
        py.detach(|| sim.run(steps)).map_err(to_py)
    }

    /// Positions (n,3) [m], rows in scene order (YADE body-id order for scenes from YADE).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.de().spheres.pos)
    }
    /// Velocities (n,3) [m/s] (half a step behind the positions, as in YADE).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.de().spheres.vel)
    }
    /// Angular velocities (n,3) [rad/s].
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.de().spheres.ang_vel)
    }
    /// Forces of the last step (n,3) [N].
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.de().force)
    }
    /// Torques of the last step (n,3) [N·m].
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.de().torque)
    }
    /// Forces of the DEs on each wall (n_walls,3) [N].
    #[getter]
    fn wall_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &self.inner.de().wall_force())
    }
    /// Current wall positions along their axes (n_walls,) [m].
    #[getter]
    fn wall_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(
            py,
            self.inner.de().walls.iter().map(|w| w.position).collect(),
        )
    }
    /// Radii (n,) [m].
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.de().spheres.radius)
    }
    /// Body ids (n,).
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &self.inner.de().spheres.id)
    }
    /// Wall body ids (n_walls,).
    #[getter]
    fn wall_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_vec(py, self.inner.de().walls.iter().map(|w| w.id).collect())
    }
    /// Number of spheres.
    #[getter]
    fn num_spheres(&self) -> usize {
        self.inner.de().spheres.len()
    }
    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    /// Critical time step estimated at start [s].
    #[getter]
    fn dt_crit(&self) -> f64 {
        self.inner.dt_crit()
    }
    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    /// Steps done.
    #[getter]
    fn step(&self) -> u64 {
        self.inner.step_count()
    }
    /// Contacts in force: (sphere–sphere, sphere–wall).
    #[getter]
    fn num_contacts(&self) -> (usize, usize) {
        self.inner.de().contact_count()
    }
    /// Neighbour-list builds so far.
    #[getter]
    fn neighbour_builds(&self) -> u64 {
        self.inner.de().neighbour_builds()
    }

    /// Energy terms [J] at the last force evaluation: kinetic (trans, rot), elastic, and
    /// accumulated friction, fracture, plastic, damping, gravity_work, imposed_work;
    /// `total` = kinetic + elastic, `balance_error` relative (see the docs of
    /// fracas::simulation::Energy).
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if !self.inner.tracks_energy() {
            return Err(scene_err(
                "energy",
                "not tracked",
                "Simulation(..., track_energy=True)",
            ));
        }
        let e = self.inner.energy();
        let d = PyDict::new(py);
        d.set_item("kinetic", e.kinetic_trans + e.kinetic_rot)?;
        d.set_item("kinetic_trans", e.kinetic_trans)?;
        d.set_item("kinetic_rot", e.kinetic_rot)?;
        d.set_item("elastic", e.elastic)?;
        d.set_item("friction", e.friction)?;
        d.set_item("fracture", e.fracture)?;
        d.set_item("plastic", e.plastic)?;
        d.set_item("damping", e.damping)?;
        d.set_item("gravity_work", e.gravity_work)?;
        d.set_item("imposed_work", e.imposed_work)?;
        d.set_item("total", e.kinetic_trans + e.kinetic_rot + e.elastic)?;
        d.set_item("balance_error", e.balance_error())?;
        Ok(d)
    }

    /// The beam links of the bars as arrays: rows (m,2) sphere rows, ids (m,2) body ids,
    /// length (m,) L0 [m], stress (m,) axial stress at the last step (tension positive) [Pa],
    /// plastic_strain (m,) [-], broken (m,) bool; and the rupture log breaks = {step, time,
    /// ids (k,2), mode (k,) 0 stress / 1 strain, position (k,3)}.
    fn beams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = self.inner.de().beams();
        let id = &self.inner.de().spheres.id;
        let d = PyDict::new(py);
        pair_arrays(py, &d, &b.pairs, id)?;
        d.set_item(
            "length",
            PyArray1::from_vec(py, b.params.iter().map(|p| p.l0).collect()),
        )?;
        d.set_item(
            "stress",
            PyArray1::from_vec(py, b.state.iter().map(|s| s.stress).collect()),
        )?;
        d.set_item(
            "plastic_strain",
            PyArray1::from_vec(py, b.state.iter().map(|s| s.eps_p).collect()),
        )?;
        d.set_item(
            "broken",
            PyArray1::from_vec(py, b.state.iter().map(|s| s.broken).collect()),
        )?;
        let k = b.breaks.len();
        let log = PyDict::new(py);
        log.set_item(
            "step",
            PyArray1::from_vec(py, b.breaks.iter().map(|c| c.step).collect()),
        )?;
        log.set_item(
            "time",
            PyArray1::from_vec(py, b.breaks.iter().map(|c| c.time).collect()),
        )?;
        let bids: Vec<u64> = b.breaks.iter().flat_map(|c| c.ids).collect();
        log.set_item(
            "ids",
            Array2::from_shape_vec((k, 2), bids)
                .expect("k×2")
                .into_pyarray(py),
        )?;
        let mode: Vec<u8> = b
            .breaks
            .iter()
            .map(|c| (c.mode == crate::laws::steel::BeamRupture::Strain) as u8)
            .collect();
        log.set_item("mode", PyArray1::from_vec(py, mode))?;
        log.set_item(
            "position",
            v3_out(py, &b.breaks.iter().map(|c| c.position).collect::<Vec<_>>()),
        )?;
        d.set_item("breaks", log)?;
        Ok(d)
    }

    /// The steel–concrete links as arrays: rows, ids (m,2), steel_first (m,) bool, area (m,)
    /// [m²], normal_force (m,) Fn (compression positive) [N], shear_force (m,3) Ft on the
    /// second DE [N], slip (m,) accumulated plastic slip κ [m], broken (m,) bool.
    fn interfaces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let b = self.inner.de().interfaces();
        let id = &self.inner.de().spheres.id;
        let d = PyDict::new(py);
        pair_arrays(py, &d, &b.pairs, id)?;
        let flag = |f: fn(&crate::laws::interface::InterfaceBond) -> bool| -> Vec<bool> {
            b.params.iter().map(f).collect()
        };
        d.set_item(
            "steel_first",
            PyArray1::from_vec(py, flag(|p| p.steel_first)),
        )?;
        d.set_item(
            "area",
            PyArray1::from_vec(py, b.params.iter().map(|p| p.law.area).collect()),
        )?;
        d.set_item(
            "normal_force",
            PyArray1::from_vec(py, b.state.iter().map(|s| s.law.fn_last).collect()),
        )?;
        d.set_item(
            "shear_force",
            v3_out(py, &b.state.iter().map(|s| s.law.shear).collect::<Vec<_>>()),
        )?;
        d.set_item(
            "slip",
            PyArray1::from_vec(py, b.state.iter().map(|s| s.law.kappa).collect()),
        )?;
        d.set_item(
            "broken",
            PyArray1::from_vec(py, b.state.iter().map(|s| s.law.broken).collect()),
        )?;
        Ok(d)
    }

    /// Sets the velocities `vel` (k,3) [m/s] and angular velocities `angVel` (k,3) [rad/s] of
    /// the DEs of body `ids` (k,) during a run, as YADE scripts set `state.vel`: on a blocked
    /// DOF this changes the imposed motion (stop, reverse or speed up a loading plate), on a
    /// free one it is a kick whose kinetic energy the energy balance does not count. Refused
    /// whole, naming the id, if an id is unknown or a value not finite.
    #[pyo3(signature = (ids, *, vel = None, angVel = None))]
    #[allow(non_snake_case)]
    fn set_motion(
        &mut self,
        ids: &Bound<'_, PyAny>,
        vel: Option<&Bound<'_, PyAny>>,
        angVel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let s = &mut self.inner.de_mut().spheres;
        let rows = rows_of_ids(ids, &s.id)?;
        let k = rows.len();
        let v = vel.map(|a| v3_array(a, "vel", Some(k))).transpose()?;
        let w = angVel.map(|a| v3_array(a, "angVel", Some(k))).transpose()?;
        for (field, vals) in [("vel", &v), ("angVel", &w)] {
            if let Some(vals) = vals {
                if let Some(n) = vals.iter().position(|x| !crate::core::vec3::is_finite(*x)) {
                    return Err(to_py(RErr::scene(
                        field,
                        Some(s.id[rows[n]]),
                        format!("{:?}", vals[n]),
                        "finite components",
                    )));
                }
            }
        }
        for (n, &r) in rows.iter().enumerate() {
            if let Some(v) = &v {
                s.vel[r] = v[n];
            }
            if let Some(w) = &w {
                s.ang_vel[r] = w[n];
            }
        }
        Ok(())
    }

    /// Damage per DE (n,): broken / initial cohesive links (0 for DEs that had none).
    #[getter]
    fn damage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.de().damage())
    }
    /// Cohesive links: (intact, made at t = 0).
    #[getter]
    fn num_links(&self) -> (usize, usize) {
        let l = self.inner.de().links();
        (l.intact, l.len())
    }
    /// The cohesive links as arrays: ids (m,2) body ids, rows (m,2) sphere rows, d_init (m,) [m],
    /// kn, ks (m,) [N/m], tension, cohesion (m,) force limits S_int·T, S_int·C0 [N], broken (m,)
    /// bool, d0 (m,) current elastic reference distance [m].
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.inner.de().links();
        let id = &self.inner.de().spheres.id;
        let d = PyDict::new(py);
        pair_arrays(py, &d, &l.pairs, id)?;
        type Field =
            fn(&crate::laws::concrete::LinkParams, &crate::laws::concrete::LinkState) -> f64;
        let fields: [(&str, Field); 6] = [
            ("d_init", |p, _| p.d_init),
            ("kn", |p, _| p.kn),
            ("ks", |p, _| p.ks),
            ("tension", |p, _| p.tension),
            ("cohesion", |p, _| p.cohesion),
            ("d0", |_, s| s.d0),
        ];
        let (params, states) = (l.all_params(), l.all_states());
        for (name, get) in fields {
            let v: Vec<f64> = params.iter().zip(&states).map(|(p, s)| get(p, s)).collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
        d.set_item(
            "broken",
            PyArray1::from_vec(py, states.iter().map(|s| s.broken).collect()),
        )?;
        Ok(d)
    }
    /// Replaces the constants of every cohesive link before the first step: each given array
    /// (float64, one value per link in the order of links()) replaces kn [N/m] (> 0), ks [N/m],
    /// tension (force limit, S_int·T for the built-in links) [N], cohesion (S_int·C0) [N]
    /// (>= 0). dt_crit is estimated again: an automatic dt (none given) stays dt_safety·dt_crit,
    /// a given dt above the new dt_crit raises TimeStepError unless allow_unstable. Raises
    /// SceneError naming the field, the index and the value; on error nothing changes.
    /// Checkpoints keep the constants.
    #[pyo3(signature = (*, kn = None, ks = None, tension = None, cohesion = None))]
    fn set_link_constants(
        &mut self,
        kn: Option<&Bound<'_, PyAny>>,
        ks: Option<&Bound<'_, PyAny>>,
        tension: Option<&Bound<'_, PyAny>>,
        cohesion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let m = self.inner.de().links().len();
        let get = |a: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Option<Vec<f64>>> {
            a.map(|a| f64_array(a, &format!("link {name}"), None, Some(m)).map(|(v, _)| v))
                .transpose()
        };
        let c = LinkConstants {
            kn: get(kn, "kn")?,
            ks: get(ks, "ks")?,
            tension: get(tension, "tension")?,
            cohesion: get(cohesion, "cohesion")?,
        };
        self.inner.set_link_constants(c).map_err(to_py)
    }
    /// Breaks the links of the given indices (into links()), e.g. to cut a notch; returns how
    /// many were intact. The pairs then follow the contact law.
    fn break_links(&mut self, indices: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = indices
            .call_method0("__len__")
            .and_then(|v| v.extract::<usize>())
            .unwrap_or(0);
        let idx = int_array(indices, "indices", n, u64::MAX)?;
        let idx: Vec<usize> = idx.into_iter().map(|k| k as usize).collect();
        self.inner.break_links(&idx).map_err(to_py)
    }
    /// The crack log: step (k,), time (k,) [s], ids (k,2), mode (k,) 0 tension / 1 shear,
    /// position (k,3) [m].
    fn cracks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner.de().links().cracks;
        let k = c.len();
        let d = PyDict::new(py);
        d.set_item(
            "step",
            PyArray1::from_vec(py, c.iter().map(|c| c.step).collect()),
        )?;
        d.set_item(
            "time",
            PyArray1::from_vec(py, c.iter().map(|c| c.time).collect()),
        )?;
        let ids: Vec<u64> = c.iter().flat_map(|c| c.ids).collect();
        d.set_item(
            "ids",
            Array2::from_shape_vec((k, 2), ids)
                .expect("k×2")
                .into_pyarray(py),
        )?;
        let mode: Vec<u8> = c
            .iter()
            .map(|c| (c.mode == crate::laws::concrete::Rupture::Shear) as u8)
            .collect();
        d.set_item("mode", PyArray1::from_vec(py, mode))?;
        d.set_item(
            "position",
            v3_out(py, &c.iter().map(|c| c.position).collect::<Vec<_>>()),
        )?;
        Ok(d)
    }

    /// The pipeline: one dict per stage {stage, calls, items, seconds}, in execution order.
    fn pipeline<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for c in &self.inner.pipeline().stages {
            let d = PyDict::new(py);
            d.set_item("stage", c.stage.name())?;
            d.set_item("calls", c.calls)?;
            d.set_item("items", c.items)?;
            d.set_item("seconds", c.seconds)?;
            l.append(d)?;
        }
        Ok(l)
    }
    /// The pipeline report as printed by the CLI.
    fn pipeline_report(&self) -> String {
        let de_steps = self.inner.de().spheres.len() as f64
            * self.inner.pipeline().stages.first().map_or(0, |c| c.calls) as f64;
        self.inner.pipeline().report(de_steps)
    }
    /// Writes a checkpoint; `Simulation.load_checkpoint` continues bit-identically.
    fn save_checkpoint(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let sim = &self.inner;
        py.detach(|| checkpoint::write_checkpoint(sim, &path))
            .map_err(to_py)
    }
    /// Reads a checkpoint.
    #[staticmethod]
    #[pyo3(signature = (path, threads = None))]
    fn load_checkpoint(
        py: Python<'_>,
        path: PathBuf,
        threads: Option<usize>,
    ) -> PyResult<Simulation> {
        let inner = py
            .detach(|| checkpoint::read_checkpoint(&path, threads))
            .map_err(to_py)?;
        Ok(Simulation {
            inner,
            series: None,
        })
    }
    /// Appends a VTK frame to the series in `directory` (des.pvd, contacts.pvd).
    fn write_vtk(&mut self, py: Python<'_>, directory: PathBuf) -> PyResult<()> {
        if self.series.as_ref().is_none_or(|(d, _)| *d != directory) {
            self.series = Some((directory.clone(), Series::new(&directory).map_err(to_py)?));
        }
        let (_, series) = self.series.as_mut().expect("set above");
        let sim = &self.inner;
        py.detach(|| series.write_frame(sim)).map_err(to_py)
    }
    /// The current state as a Scene.
    fn to_scene(&self) -> Scene {
        Scene {
            inner: self.inner.to_scene(),
        }
    }
    fn __repr__(&self) -> String {
        format!(
            "<fracas.Simulation: {} spheres, step {}, t = {:e} s, dt/dt_crit = {:.3}>",
            self.inner.de().spheres.len(),
            self.inner.step_count(),
            self.inner.time(),
            self.inner.dt() / self.inner.dt_crit()
        )
    }
}

/// fib Model Code 2010 bond–slip defaults of the steel–concrete interface for concrete of
/// characteristic strength `fck` [Pa] and a ribbed bar of diameter `bar_diameter` [m], as the
/// keywords of `Scene.add_interface` (see fracas::laws::interface::InterfaceMat::default_for).
#[pyfunction]
fn interface_defaults<'py>(
    py: Python<'py>,
    fck: f64,
    bar_diameter: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !(fck > 0.0 && fck.is_finite() && bar_diameter > 0.004 && bar_diameter.is_finite()) {
        return Err(scene_err(
            "interface_defaults",
            &format!("fck {fck}, bar_diameter {bar_diameter}"),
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

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // the library's log records go to Python's logging (loggers "fracas.simulation", …)
    pyo3_log::init();
    let errs = ERRORS.get_or_try_init(py, || make_errors(py))?;
    for (name, cls) in ERROR_NAMES.iter().zip(errs) {
        m.add(*name, cls.bind(py))?;
    }
    m.add_class::<Scene>()?;
    m.add_class::<Simulation>()?;
    m.add_function(wrap_pyfunction!(interface_defaults, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
