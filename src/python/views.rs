//! Namespaced views of a simulation's subsystems: `sim.de` (the DEs: state, walls, contacts,
//! links, bars, interfaces) and `sim.fe` (the finite elements: nodes, parts, stresses). A view holds the Python `Simulation` object, so it stays valid as long as it is
//! kept, and reads the simulation's current state each time (after `sim.run()`, the new
//! one). The flat names of `Simulation` (`sim.positions`, `sim.links()`, …) are aliases of
//! `sim.de`'s; both call the functions of [`de_ops`].

use super::fe::view as fe_view;
use super::sim::Simulation;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// What the DE view and `Simulation`'s flat aliases read and change, once.
pub(super) mod de_ops {
    use super::super::arrays::{
        f64_array, int_array, m2_out, pair_arrays, rows_of_ids, v3_array, v3_out,
    };
    use super::super::errors::to_py;
    use crate::core::error::FracasError as RErr;
    use crate::simulation::{LinkConstants, Simulation as RSim};
    use numpy::{PyArray1, PyArray2};
    use pyo3::prelude::*;
    use pyo3::types::PyDict;

    pub fn positions<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.de().spheres.pos)
    }
    pub fn velocities<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.de().spheres.vel)
    }
    pub fn angular_velocities<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.de().spheres.ang_vel)
    }
    pub fn forces<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.de().force)
    }
    pub fn torques<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, &s.de().torque)
    }
    pub fn wall_forces<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray2<f64>> {
        v3_out(py, s.de().wall_force())
    }
    pub fn wall_positions<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, s.de().walls.iter().map(|w| w.position).collect())
    }
    pub fn radii<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &s.de().spheres.radius)
    }
    pub fn ids<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &s.de().spheres.id)
    }
    pub fn masses<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &s.de().spheres.mass)
    }
    pub fn wall_ids<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_vec(py, s.de().walls.iter().map(|w| w.id).collect())
    }
    pub fn num_spheres(s: &RSim) -> usize {
        s.de().spheres.len()
    }
    pub fn num_contacts(s: &RSim) -> (usize, usize) {
        s.de().contact_count()
    }
    pub fn neighbour_builds(s: &RSim) -> u64 {
        s.de().neighbour_builds()
    }
    pub fn damage<'py>(py: Python<'py>, s: &RSim) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, s.de().damage())
    }
    pub fn num_links(s: &RSim) -> (usize, usize) {
        let l = s.de().links();
        (l.intact, l.len())
    }

    pub fn links<'py>(py: Python<'py>, s: &RSim) -> PyResult<Bound<'py, PyDict>> {
        let l = s.de().links();
        let id = &s.de().spheres.id;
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

    pub fn set_link_constants(
        s: &mut RSim,
        kn: Option<&Bound<'_, PyAny>>,
        ks: Option<&Bound<'_, PyAny>>,
        tension: Option<&Bound<'_, PyAny>>,
        cohesion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let m = s.de().links().len();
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
        s.set_link_constants(c).map_err(to_py)
    }

    pub fn break_links(s: &mut RSim, indices: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = indices
            .call_method0("__len__")
            .and_then(|v| v.extract::<usize>())
            .unwrap_or(0);
        let idx = int_array(indices, "indices", n, u64::MAX)?;
        let idx: Vec<usize> = idx.into_iter().map(|k| k as usize).collect();
        s.break_links(&idx).map_err(to_py)
    }

    pub fn cracks<'py>(py: Python<'py>, s: &RSim) -> PyResult<Bound<'py, PyDict>> {
        let c = &s.de().links().cracks;
        let d = PyDict::new(py);
        d.set_item(
            "step",
            PyArray1::from_vec(py, c.iter().map(|c| c.step).collect()),
        )?;
        d.set_item(
            "time",
            PyArray1::from_vec(py, c.iter().map(|c| c.time).collect()),
        )?;
        d.set_item("ids", m2_out(py, c.iter().flat_map(|c| c.ids).collect()))?;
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

    pub fn beams<'py>(py: Python<'py>, s: &RSim) -> PyResult<Bound<'py, PyDict>> {
        let b = s.de().beams();
        let id = &s.de().spheres.id;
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
        let log = PyDict::new(py);
        log.set_item(
            "step",
            PyArray1::from_vec(py, b.breaks.iter().map(|c| c.step).collect()),
        )?;
        log.set_item(
            "time",
            PyArray1::from_vec(py, b.breaks.iter().map(|c| c.time).collect()),
        )?;
        log.set_item(
            "ids",
            m2_out(py, b.breaks.iter().flat_map(|c| c.ids).collect()),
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

    pub fn interfaces<'py>(py: Python<'py>, s: &RSim) -> PyResult<Bound<'py, PyDict>> {
        let b = s.de().interfaces();
        let id = &s.de().spheres.id;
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

    pub fn set_motion(
        sim: &mut RSim,
        ids: &Bound<'_, PyAny>,
        vel: Option<&Bound<'_, PyAny>>,
        ang_vel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let s = &mut sim.de_mut().spheres;
        let rows = rows_of_ids(ids, &s.id)?;
        let k = rows.len();
        let v = vel.map(|a| v3_array(a, "vel", Some(k))).transpose()?;
        let w = ang_vel
            .map(|a| v3_array(a, "angVel", Some(k)))
            .transpose()?;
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
}

/// The DE subsystem of a Simulation (`sim.de`): spheres, walls, contacts, cohesive links,
/// bars and steel–concrete interfaces. It holds the simulation and reads its current state
/// (after sim.run(), the new one); arrays are copies, rows in scene order. Simulation's flat
/// names (sim.positions, sim.links(), …) are aliases of these.
#[pyclass(name = "DeView", module = "fracas._core", frozen)]
pub struct DeView {
    sim: Py<Simulation>,
}

impl DeView {
    /// The view of the simulation `sim`.
    pub(super) fn new(sim: Py<Simulation>) -> Self {
        DeView { sim }
    }
    fn get<'py>(&self, py: Python<'py>) -> PyResult<PyRef<'py, Simulation>> {
        Ok(self.sim.bind(py).try_borrow()?)
    }
    fn get_mut<'py>(&self, py: Python<'py>) -> PyResult<PyRefMut<'py, Simulation>> {
        Ok(self.sim.bind(py).try_borrow_mut()?)
    }
}

#[pymethods]
impl DeView {
    /// Positions (n,3) [m], rows in scene order (for scenes from `fracas_yade.from_yade`:
    /// space-filling order, `ids` maps rows to YADE bodies).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(de_ops::positions(py, &self.get(py)?.inner))
    }
    /// Velocities (n,3) [m/s] (half a step behind the positions, as in YADE).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(de_ops::velocities(py, &self.get(py)?.inner))
    }
    /// Angular velocities (n,3) [rad/s].
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(de_ops::angular_velocities(py, &self.get(py)?.inner))
    }
    /// Forces of the last step (n,3) [N].
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(de_ops::forces(py, &self.get(py)?.inner))
    }
    /// Torques of the last step (n,3) [N·m].
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(de_ops::torques(py, &self.get(py)?.inner))
    }
    /// Forces of the DEs on each wall (n_walls,3) [N].
    #[getter]
    fn wall_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(de_ops::wall_forces(py, &self.get(py)?.inner))
    }
    /// Current wall positions along their axes (n_walls,) [m].
    #[getter]
    fn wall_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(de_ops::wall_positions(py, &self.get(py)?.inner))
    }
    /// Radii (n,) [m].
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(de_ops::radii(py, &self.get(py)?.inner))
    }
    /// Masses (n,) [kg], as the model integrates them (weighted in a bridging overlap).
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(de_ops::masses(py, &self.get(py)?.inner))
    }
    /// Body ids (n,).
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u64>>> {
        Ok(de_ops::ids(py, &self.get(py)?.inner))
    }
    /// Wall body ids (n_walls,).
    #[getter]
    fn wall_ids<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u64>>> {
        Ok(de_ops::wall_ids(py, &self.get(py)?.inner))
    }
    /// Number of spheres.
    #[getter]
    fn num_spheres(&self, py: Python<'_>) -> PyResult<usize> {
        Ok(de_ops::num_spheres(&self.get(py)?.inner))
    }
    /// Contacts in force: (sphere–sphere, sphere–wall).
    #[getter]
    fn num_contacts(&self, py: Python<'_>) -> PyResult<(usize, usize)> {
        Ok(de_ops::num_contacts(&self.get(py)?.inner))
    }
    /// Neighbour-list builds so far.
    #[getter]
    fn neighbour_builds(&self, py: Python<'_>) -> PyResult<u64> {
        Ok(de_ops::neighbour_builds(&self.get(py)?.inner))
    }
    /// Damage per DE (n,): broken / initial cohesive links (0 for DEs that had none).
    #[getter]
    fn damage<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(de_ops::damage(py, &self.get(py)?.inner))
    }
    /// Cohesive links: (intact, made at t = 0).
    #[getter]
    fn num_links(&self, py: Python<'_>) -> PyResult<(usize, usize)> {
        Ok(de_ops::num_links(&self.get(py)?.inner))
    }
    /// The cohesive links as arrays: ids (m,2) body ids, rows (m,2) sphere rows, d_init (m,) [m],
    /// kn, ks (m,) [N/m], tension, cohesion (m,) force limits S_int·T, S_int·C0 [N], broken (m,)
    /// bool, d0 (m,) current elastic reference distance [m].
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::links(py, &self.get(py)?.inner)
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
        &self,
        py: Python<'_>,
        kn: Option<&Bound<'_, PyAny>>,
        ks: Option<&Bound<'_, PyAny>>,
        tension: Option<&Bound<'_, PyAny>>,
        cohesion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        de_ops::set_link_constants(&mut self.get_mut(py)?.inner, kn, ks, tension, cohesion)
    }
    /// Breaks the links of the given indices (into links()), e.g. to cut a notch; returns how
    /// many were intact. The pairs then follow the contact law.
    fn break_links(&self, py: Python<'_>, indices: &Bound<'_, PyAny>) -> PyResult<usize> {
        de_ops::break_links(&mut self.get_mut(py)?.inner, indices)
    }
    /// The crack log: step (k,), time (k,) [s], ids (k,2), mode (k,) 0 tension / 1 shear,
    /// position (k,3) [m].
    fn cracks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::cracks(py, &self.get(py)?.inner)
    }
    /// The beam links of the bars as arrays: rows (m,2) sphere rows, ids (m,2) body ids,
    /// length (m,) L0 [m], stress (m,) axial stress at the last step (tension positive) [Pa],
    /// plastic_strain (m,) [-], broken (m,) bool; and the rupture log breaks = {step, time,
    /// ids (k,2), mode (k,) 0 stress / 1 strain, position (k,3)}.
    fn beams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::beams(py, &self.get(py)?.inner)
    }
    /// The steel–concrete links as arrays: rows, ids (m,2), steel_first (m,) bool, area (m,)
    /// [m²], normal_force (m,) Fn (compression positive) [N], shear_force (m,3) Ft on the
    /// second DE [N], slip (m,) accumulated plastic slip κ [m], broken (m,) bool.
    fn interfaces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::interfaces(py, &self.get(py)?.inner)
    }
    /// Sets the velocities `vel` (k,3) [m/s] and angular velocities `angVel` (k,3) [rad/s] of
    /// the DEs of body `ids` (k,) during a run, as YADE scripts set `state.vel`: on a blocked
    /// DOF this changes the imposed motion (stop, reverse or speed up a loading plate), on a
    /// free one it is a kick whose kinetic energy the energy balance does not count. Refused
    /// whole, naming the id, if an id is unknown or a value not finite.
    #[pyo3(signature = (ids, *, vel = None, angVel = None))]
    #[allow(non_snake_case)]
    fn set_motion(
        &self,
        py: Python<'_>,
        ids: &Bound<'_, PyAny>,
        vel: Option<&Bound<'_, PyAny>>,
        angVel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        de_ops::set_motion(&mut self.get_mut(py)?.inner, ids, vel, angVel)
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = self.get(py)?;
        let de = s.inner.de();
        Ok(format!(
            "<fracas DE subsystem: {} spheres, {} walls, {} links, {} beams, {} interfaces>",
            de.spheres.len(),
            de.walls.len(),
            de.links().len(),
            de.beams().pairs.len(),
            de.interfaces().pairs.len()
        ))
    }
}

/// The FE subsystem of a Simulation (`sim.fe`): empty for now, the FE half (tetrahedra,
/// shells, their materials, gmsh meshes) comes next; num_nodes and num_elements are 0. Like
/// `sim.de`, it holds the simulation.
/// `sim.fe`: the finite elements of a simulation (nodes, parts, stresses, energies), read
/// from its current state.
#[pyclass(name = "FeView", module = "fracas._core", frozen)]
pub struct FeView {
    sim: Py<Simulation>,
}

impl FeView {
    /// The view of the simulation `sim`.
    pub(super) fn new(sim: Py<Simulation>) -> Self {
        FeView { sim }
    }
}

#[pymethods]
impl FeView {
    /// Number of FE nodes.
    #[getter]
    fn num_nodes(&self, py: Python<'_>) -> usize {
        fe_view::num_nodes(&self.sim.borrow(py).inner)
    }
    /// Number of finite elements.
    #[getter]
    fn num_elements(&self, py: Python<'_>) -> usize {
        fe_view::num_elements(&self.sim.borrow(py).inner)
    }
    /// Node positions (n, 3) [m].
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        fe_view::positions(py, &self.sim.borrow(py).inner)
    }
    /// Node displacements from t = 0 (n, 3) [m].
    #[getter]
    fn displacements<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        fe_view::displacements(py, &self.sim.borrow(py).inner)
    }
    /// Node velocities (n, 3), half a step back [m/s].
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        fe_view::velocities(py, &self.sim.borrow(py).inner)
    }
    /// Node angular velocities (n, 3) (shell nodes) [rad/s].
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        fe_view::angular_velocities(py, &self.sim.borrow(py).inner)
    }
    /// Node forces of the last gather (n, 3) [N].
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        fe_view::forces(py, &self.sim.borrow(py).inner)
    }
    /// Lumped node masses (n,) [kg].
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        fe_view::masses(py, &self.sim.borrow(py).inner)
    }
    /// Node ids (n,).
    #[getter]
    fn node_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        fe_view::node_ids(py, &self.sim.borrow(py).inner)
    }
    /// The parts: dicts of name, kind, elements (m, k), ids (m,), points per element.
    fn parts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        fe_view::parts(py, &self.sim.borrow(py).inner)
    }
    /// Stresses of the integration points of part `part` (m, points, 6): xx yy zz yz xz xy
    /// [Pa] (shells: in the element's frame).
    fn stresses<'py>(&self, py: Python<'py>, part: &str) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        fe_view::stresses(py, &self.sim.borrow(py).inner, part)
    }
    /// Equivalent plastic strains of part `part` (m, points) [-].
    fn plastic_strains<'py>(&self, py: Python<'py>, part: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        fe_view::plastic_strains(py, &self.sim.borrow(py).inner, part)
    }
    /// Eroded flags of part `part` (m,).
    fn eroded<'py>(&self, py: Python<'py>, part: &str) -> PyResult<Bound<'py, PyArray1<bool>>> {
        fe_view::eroded(py, &self.sim.borrow(py).inner, part)
    }
    /// The FE terms of the last step: elastic [J], plastic_step [J], hourglass [J].
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fe_view::energy(py, &self.sim.borrow(py).inner)
    }
    /// The smallest critical time step of the elements as they stand [s].
    #[getter]
    fn critical_dt(&self, py: Python<'_>) -> f64 {
        fe_view::critical_dt(&self.sim.borrow(py).inner)
    }
    /// The contact with the FE surfaces at the last step: rows (DE–face and node–face pairs
    /// in reach), active (carrying a force), sweeps (of the multipliers' solve), deepest (a
    /// DE's penetration over its radius at t_n), deepest_fe (an FE node's penetration at t_n
    /// [m]), on_part (part name → contact force on it [N]), pairs ((from, on) → force of
    /// "DE" or part `from` on part `on` [N]; a part's self-contact sums to zero, not listed).
    fn contact<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fe_view::contact(py, &self.sim.borrow(py).inner)
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        let s = &self.sim.borrow(py).inner;
        format!(
            "<fracas FE subsystem: {} nodes, {} elements>",
            fe_view::num_nodes(s),
            fe_view::num_elements(s)
        )
    }
}
