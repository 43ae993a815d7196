//! The finite elements from Python: what `Scene`'s FE methods build (parts from numpy arrays or
//! gmsh meshes, node sets, conditions) and what `sim.fe` reads (nodes, elements, stresses,
//! plastic strains, energies) as numpy arrays.

use super::arrays::{v3_array, v3_out};
use super::errors::{scene_err, to_py};
use crate::core::error::FracasError as RErr;
use crate::laws::solid::{CowperSymonds, Hardening, SolidMat, J2};
use crate::scene::fe::{
    ElementKind, FeCondition, FePart, FeScene, History, HourglassForm, NodeSet, ShellProps,
};
use crate::simulation::Simulation as RSim;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A material from a dict: density, young, poisson [SI]; optional yield_stress, and then
/// hardening_modulus (H, linear) or hardening (rows of (plastic strain, yield stress)),
/// cowper_symonds ((D, q)), erosion_strain.
pub(super) fn material(d: &Bound<'_, PyDict>) -> PyResult<SolidMat> {
    let get = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> { d.get_item(k) };
    let need = |k: &str| -> PyResult<f64> {
        match get(k)? {
            Some(v) => v.extract(),
            None => Err(scene_err(
                &format!("material.{k}"),
                "missing",
                "a value [SI units]",
            )),
        }
    };
    for k in d.keys() {
        let k: String = k.extract()?;
        let known = [
            "name",
            "density",
            "young",
            "poisson",
            "yield_stress",
            "hardening_modulus",
            "hardening",
            "cowper_symonds",
            "erosion_strain",
        ];
        if !known.contains(&k.as_str()) {
            return Err(scene_err(
                "material",
                format!("key {k:?}"),
                &format!("one of {known:?}"),
            ));
        }
    }
    let plasticity = match get("yield_stress")? {
        None => None,
        Some(y) => {
            let hardening = match (get("hardening_modulus")?, get("hardening")?) {
                (_, Some(t)) => {
                    let rows: Vec<(f64, f64)> = t.extract()?;
                    Hardening::Table {
                        plastic_strain: rows.iter().map(|r| r.0).collect(),
                        stress: rows.iter().map(|r| r.1).collect(),
                    }
                }
                (Some(h), None) => Hardening::Linear {
                    modulus: h.extract()?,
                },
                (None, None) => Hardening::Linear { modulus: 0.0 },
            };
            let rate = match get("cowper_symonds")? {
                Some(cs) => {
                    let (d, q): (f64, f64) = cs.extract()?;
                    Some(CowperSymonds { d, q })
                }
                None => None,
            };
            Some(J2 {
                yield_stress: y.extract()?,
                hardening,
                rate,
                erosion_strain: get("erosion_strain")?.map(|e| e.extract()).transpose()?,
            })
        }
    };
    Ok(SolidMat {
        name: get("name")?.map(|n| n.extract()).transpose()?.unwrap_or_default(),
        density: need("density")?,
        young: need("young")?,
        poisson: need("poisson")?,
        plasticity,
    })
}

/// A rigid body's description from a dict (see `Scene.add_fe_part`).
pub(super) fn rigid_spec(d: &Bound<'_, PyDict>) -> PyResult<crate::scene::fe::RigidSpec> {
    use crate::scene::fe::{RigidMotion, RigidSpec};
    let v3 = |k: &str| -> PyResult<[f64; 3]> {
        Ok(match d.get_item(k)? {
            Some(v) => {
                let (a, b, c): (f64, f64, f64) = v.extract()?;
                [a, b, c]
            }
            None => [0.0; 3],
        })
    };
    let (velocity, angular_velocity) = (v3("velocity")?, v3("angular_velocity")?);
    let imposed: bool = d.get_item("imposed")?.map(|v| v.extract()).transpose()?.unwrap_or(false);
    let motion = if imposed {
        RigidMotion::Imposed {
            velocity,
            angular_velocity,
            history: history(d.get_item("history")?.as_ref())?,
        }
    } else {
        RigidMotion::Free {
            velocity,
            angular_velocity,
        }
    };
    Ok(RigidSpec {
        motion,
        mass: d.get_item("mass")?.map(|v| v.extract()).transpose()?,
        centre: d
            .get_item("centre")?
            .map(|v| v.extract::<(f64, f64, f64)>().map(|c| [c.0, c.1, c.2]))
            .transpose()?,
        inertia: d.get_item("inertia")?.map(|v| v.extract()).transpose()?,
    })
}

/// Shell properties from the keywords of a shell part.
pub(super) fn shell_props(
    thickness: Option<f64>,
    points: usize,
    hourglass: &str,
    hourglass_coefficient: f64,
) -> PyResult<ShellProps> {
    Ok(ShellProps {
        thickness: thickness.ok_or_else(|| {
            scene_err("thickness", "missing", "a shell thickness > 0 [m]")
        })?,
        points,
        hourglass: match hourglass {
            "viscous" => HourglassForm::Viscous,
            "stiffness" => HourglassForm::Stiffness,
            _ => {
                return Err(scene_err(
                    "hourglass",
                    format!("{hourglass:?}"),
                    "\"stiffness\" or \"viscous\"",
                ))
            }
        },
        hourglass_coefficient,
    })
}

/// Appends a part with its own nodes to `fe`; returns the index of its first node. The part's
/// nodes also form a node set of its name.
#[allow(clippy::too_many_arguments)]
pub(super) fn add_part(
    fe: &mut FeScene,
    name: &str,
    kind: &str,
    nodes: &Bound<'_, PyAny>,
    elements: &Bound<'_, PyAny>,
    material: SolidMat,
    shell: Option<ShellProps>,
) -> PyResult<usize> {
    let kind = ElementKind::parse(kind).map_err(to_py)?;
    let x = v3_array(nodes, "nodes", None)?;
    let k = kind.nodes();
    let np = elements.py().import("numpy")?;
    let arr = np.call_method1("asarray", (elements,))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != k {
        return Err(scene_err(
            "elements shape",
            format!("{shape:?}"),
            &format!("(m, {k}) node indices for {} elements", kind.name()),
        ));
    }
    let flat: Vec<i64> = arr.call_method1("reshape", (-1,))?.call_method0("tolist")?.extract()?;
    let first = fe.nodes.len();
    let mut conn = Vec::with_capacity(flat.len());
    for (e, &i) in flat.iter().enumerate() {
        if i < 0 || i as usize >= x.len() {
            return Err(scene_err(
                "elements",
                format!("node index {i} in element {}", e / k),
                &format!("indices into the part's {} nodes", x.len()),
            ));
        }
        conn.push((first + i as usize) as u32);
    }
    if fe.node_ids.is_empty() && first > 0 {
        fe.node_ids = (1..=first as u64).collect();
    }
    let base = fe.node_ids.last().copied().unwrap_or(0);
    fe.nodes.extend_from_slice(&x);
    if !fe.node_ids.is_empty() || first > 0 {
        fe.node_ids.extend((1..=x.len() as u64).map(|j| base + j));
    }
    fe.node_sets.push(NodeSet {
        name: name.to_string(),
        nodes: (first as u32..(first + x.len()) as u32).collect(),
    });
    fe.parts.push(FePart {
        name: name.to_string(),
        kind,
        material,
        connectivity: conn,
        ids: vec![],
        shell,
        rigid: None,
    });
    Ok(first)
}

/// A history from (times, factors), or 1 at all times.
pub(super) fn history(h: Option<&Bound<'_, PyAny>>) -> PyResult<History> {
    match h {
        None => Ok(History::default()),
        Some(h) => {
            let (time, factor): (Vec<f64>, Vec<f64>) = h.extract().map_err(|_| {
                scene_err("history", "not a pair", "(times, factors): two sequences")
            })?;
            Ok(History { time, factor })
        }
    }
}

/// Translational DOF bits of "xyz" letters (rotations "XYZ" too when `rot`).
pub(super) fn dofs(s: &str, rot: bool) -> PyResult<u8> {
    let mut b = 0;
    for c in s.chars() {
        b |= match (c, rot) {
            ('x', _) => 1,
            ('y', _) => 2,
            ('z', _) => 4,
            ('X', true) => 8,
            ('Y', true) => 16,
            ('Z', true) => 32,
            _ => {
                return Err(scene_err(
                    "dofs",
                    format!("{s:?}"),
                    if rot {
                        "letters of 'xyzXYZ'"
                    } else {
                        "letters of 'xyz'"
                    },
                ))
            }
        };
    }
    Ok(b)
}

/// Adds a condition after checking its set or part exists.
pub(super) fn add_condition(fe: &mut FeScene, c: FeCondition) -> PyResult<()> {
    fe.conditions.push(c);
    let r = fe.validate();
    if let Err(e) = r {
        fe.conditions.pop();
        return Err(to_py(e));
    }
    Ok(())
}

/// `sim.fe`'s reads.
pub(super) mod view {
    use super::*;

    fn group<'a>(s: &'a RSim, part: &str) -> PyResult<&'a crate::fe::group::Group> {
        let fe = s.fe();
        fe.groups.iter().find(|g| g.name == part).ok_or_else(|| {
            let names: Vec<&str> = fe.groups.iter().map(|g| g.name.as_str()).collect();
            to_py(RErr::scene(
                "part",
                None,
                format!("{part:?}"),
                format!("the name of a part ({names:?})"),
            ))
        })
    }

    pub fn positions<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.fe().pos)
    }
    pub fn displacements<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        let fe = s.fe();
        let d: Vec<[f64; 3]> = fe
            .pos
            .iter()
            .zip(&fe.pos0)
            .map(|(x, x0)| crate::core::vec3::sub(*x, *x0))
            .collect();
        v3_out(py, &d)
    }
    pub fn velocities<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.fe().vel)
    }
    pub fn angular_velocities<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.fe().ang_vel)
    }
    pub fn forces<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.fe().force)
    }
    pub fn masses<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<f64>> {
        s.fe().mass.clone().into_pyarray(py)
    }
    pub fn node_ids<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<u64>> {
        s.fe().node_ids.clone().into_pyarray(py)
    }
    /// Every part: name, kind, elements (m, k) node indices, ids (m,).
    pub fn parts<'py>(py: Python<'py>, s: &RSim) -> PyResult<Vec<Bound<'py, PyDict>>> {
        s.fe()
            .groups
            .iter()
            .map(|g| {
                let d = PyDict::new(py);
                let k = g.kind.nodes();
                d.set_item("name", &g.name)?;
                d.set_item("kind", g.kind.name())?;
                let conn = Array2::from_shape_vec((g.len(), k), g.conn.clone())
                    .expect("k nodes per element");
                d.set_item("elements", conn.into_pyarray(py))?;
                d.set_item("ids", g.ids.clone().into_pyarray(py))?;
                d.set_item("points", g.points)?;
                Ok(d)
            })
            .collect()
    }
    /// Stresses of part `part`: (m, points, 6), xx yy zz yz xz xy [Pa] (shells: in the
    /// element's frame).
    pub fn stresses<'py>(py: Python<'py>, s: &RSim, part: &str) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let g = group(s, part)?;
        let flat: Vec<f64> = g.pts.iter().flat_map(|p| p.stress).collect();
        Ok(Array3::from_shape_vec((g.len(), g.points, 6), flat)
            .expect("points × 6 per element")
            .into_pyarray(py))
    }
    /// Equivalent plastic strains of part `part`: (m, points).
    pub fn plastic_strains<'py>(py: Python<'py>, s: &RSim, part: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = group(s, part)?;
        let flat: Vec<f64> = g.pts.iter().map(|p| p.plastic_strain).collect();
        Ok(Array2::from_shape_vec((g.len(), g.points), flat)
            .expect("points per element")
            .into_pyarray(py))
    }
    /// Eroded flags of part `part`: (m,).
    pub fn eroded<'py>(py: Python<'py>, s: &RSim, part: &str) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(group(s, part)?.eroded.clone().into_pyarray(py))
    }
    /// The FE terms of the last step: elastic [J] at t_n, plastic (the step's) [J], hourglass
    /// (stored and dissipated so far) [J]; the critical time step of the elements [s].
    pub fn energy<'py>(py: Python<'py>, s: &RSim) -> PyResult<Bound<'py, PyDict>> {
        let w = s.fe().work();
        let d = PyDict::new(py);
        d.set_item("elastic", w.elastic)?;
        d.set_item("plastic_step", w.plastic)?;
        d.set_item("hourglass", w.hourglass)?;
        Ok(d)
    }
    pub fn contact<'py>(py: Python<'py>, s: &RSim) -> PyResult<Bound<'py, PyDict>> {
        let r = &s.model().contact.report;
        let d = PyDict::new(py);
        d.set_item("rows", r.rows)?;
        d.set_item("active", r.active)?;
        d.set_item("sweeps", r.sweeps)?;
        d.set_item("deepest", r.deepest)?;
        d.set_item("deepest_fe", r.deepest_fe)?;
        let names = &s.fe().desc.parts;
        let parts = PyDict::new(py);
        for (g, f) in names.iter().zip(&r.on_part) {
            parts.set_item(&g.name, (f[0], f[1], f[2]))?;
        }
        d.set_item("on_part", parts)?;
        let pairs = PyDict::new(py);
        for p in &r.pairs {
            let from = p.from.map_or("DE", |k| names[k as usize].name.as_str());
            let f = p.force;
            pairs.set_item((from, &names[p.on as usize].name), (f[0], f[1], f[2]))?;
        }
        d.set_item("pairs", pairs)?;
        Ok(d)
    }
    pub fn critical_dt(s: &RSim) -> f64 {
        s.fe().critical().0
    }
    pub fn num_elements(s: &RSim) -> usize {
        s.fe().facts().elements
    }
    pub fn num_nodes(s: &RSim) -> usize {
        s.fe().pos.len()
    }
}
