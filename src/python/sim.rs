//! The `Simulation` class: a run built from a Scene, its clock, energy, pipeline, checkpoints
//! and VTK output. The subsystems are `sim.de` and `sim.fe` (src/python/views.rs); the flat
//! DE names (`sim.positions`, `sim.links()`, …) are aliases of `sim.de`'s, kept for scripts.

use super::errors::{scene_err, to_py};
use super::scene::Scene;
use super::views::{de_ops, DeView, FeView};
use crate::io::{checkpoint, vtk::Series};
use crate::scene::DtPolicy;
use crate::simulation::{SimOptions, Simulation as RSim};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// A simulation built from a Scene. Its subsystems: sim.de (spheres, walls, contacts, links,
/// bars, interfaces) and sim.fe (finite elements, empty for now); sim.positions, sim.links(), …
/// are aliases of sim.de.positions, sim.de.links(), ….
#[pyclass(name = "Simulation", module = "fracas._core")]
pub struct Simulation {
    pub(super) inner: RSim,
    series: Option<(PathBuf, Series)>,
}

#[pymethods]
impl Simulation {
    /// Validates `scene`, builds the pipeline and estimates dt_crit. `dt` [s], `dt_safety`
    /// and `dt_policy` ("adapt" or "stop") override the scene's: without a dt, dt =
    /// dt_safety·dt_crit (0.5) and follows dt_crit as it changes ("adapt", re-estimated every
    /// `scene.check_interval` steps); with one, dt stays and dt > dt_crit raises
    /// TimeStepError ("stop") unless `allow_unstable`, which does not lift the guards
    /// (GuardError). `threads`: size of the simulation's own thread pool (default: rayon's
    /// global pool, RAYON_NUM_THREADS).
    #[new]
    #[pyo3(signature = (scene, dt = None, *, allow_unstable = false, track_energy = true, threads = None, dt_safety = None, dt_policy = None, create_links = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: &Scene,
        dt: Option<f64>,
        allow_unstable: bool,
        track_energy: bool,
        threads: Option<usize>,
        dt_safety: Option<f64>,
        dt_policy: Option<&str>,
        create_links: bool,
    ) -> PyResult<Self> {
        let sc = scene.inner.clone();
        let dt_policy = dt_policy.map(DtPolicy::parse).transpose().map_err(to_py)?;
        let opts = SimOptions {
            dt,
            dt_safety,
            dt_policy,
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

    /// The DE subsystem: spheres, walls, contacts, cohesive links, bars and interfaces (a view
    /// holding this simulation; it reads the current state).
    #[getter]
    fn de(slf: &Bound<'_, Self>) -> DeView {
        DeView::new(slf.clone().unbind())
    }
    /// The FE subsystem (a view holding this simulation): empty for now, the FE half comes
    /// next.
    #[getter]
    fn fe(slf: &Bound<'_, Self>) -> FeView {
        FeView::new(slf.clone().unbind())
    }

    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    /// Critical time step at the last estimate (start, restart, stability checks) [s].
    #[getter]
    fn dt_crit(&self) -> f64 {
        self.inner.dt_crit()
    }
    /// The largest dt/dt_crit of the run's steps so far: at the stability checks and at
    /// every step where a contact formed (the tripwire) [-].
    #[getter]
    fn worst_dt_ratio(&self) -> f64 {
        self.inner.worst_dt_ratio()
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
    /// Energy terms [J] at the last force evaluation: kinetic (trans, rot), elastic, and
    /// accumulated friction, fracture, plastic, hourglass, contact (the contact multipliers'
    /// dissipation), damping, gravity_work, imposed_work, pair_work
    /// and `switching` (energy created by the time discretisation of the pair forces: contacts
    /// opening or closing between steps); `total` = kinetic + elastic; `created` (all the
    /// energy created, switching included, J), `balance_error_J` (created − switching: the
    /// integration's round-off) and `balance_error` (the same relative to the largest term).
    /// See the docs of fracas::state::energy::Energy.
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
        d.set_item("hourglass", e.hourglass)?;
        d.set_item("contact", e.contact)?;
        d.set_item("damping", e.damping)?;
        d.set_item("gravity_work", e.gravity_work)?;
        d.set_item("imposed_work", e.imposed_work)?;
        d.set_item("total", e.kinetic_trans + e.kinetic_rot + e.elastic)?;
        d.set_item("pair_work", e.pair_work)?;
        d.set_item("switching", e.switching())?;
        d.set_item("created", e.created())?;
        d.set_item("balance_error_J", e.balance_absolute())?;
        d.set_item("balance_error", e.balance_error())?;
        Ok(d)
    }

    /// Alias of `sim.de.positions`.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        de_ops::positions(py, &self.inner)
    }
    /// Alias of `sim.de.velocities`.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        de_ops::velocities(py, &self.inner)
    }
    /// Alias of `sim.de.angular_velocities`.
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        de_ops::angular_velocities(py, &self.inner)
    }
    /// Alias of `sim.de.forces`.
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        de_ops::forces(py, &self.inner)
    }
    /// Alias of `sim.de.torques`.
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        de_ops::torques(py, &self.inner)
    }
    /// Alias of `sim.de.wall_forces`.
    #[getter]
    fn wall_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        de_ops::wall_forces(py, &self.inner)
    }
    /// Alias of `sim.de.wall_positions`.
    #[getter]
    fn wall_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        de_ops::wall_positions(py, &self.inner)
    }
    /// Alias of `sim.de.radii`.
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        de_ops::radii(py, &self.inner)
    }
    /// Alias of `sim.de.ids`.
    #[getter]
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        de_ops::ids(py, &self.inner)
    }
    /// Alias of `sim.de.wall_ids`.
    #[getter]
    fn wall_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        de_ops::wall_ids(py, &self.inner)
    }
    /// Alias of `sim.de.num_spheres`.
    #[getter]
    fn num_spheres(&self) -> usize {
        de_ops::num_spheres(&self.inner)
    }
    /// Alias of `sim.de.num_contacts`.
    #[getter]
    fn num_contacts(&self) -> (usize, usize) {
        de_ops::num_contacts(&self.inner)
    }
    /// Alias of `sim.de.neighbour_builds`.
    #[getter]
    fn neighbour_builds(&self) -> u64 {
        de_ops::neighbour_builds(&self.inner)
    }
    /// Alias of `sim.de.num_links`.
    #[getter]
    fn num_links(&self) -> (usize, usize) {
        de_ops::num_links(&self.inner)
    }
    /// Alias of `sim.de.damage`.
    #[getter]
    fn damage<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        de_ops::damage(py, &self.inner)
    }
    /// Alias of `sim.de.links()`.
    fn links<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::links(py, &self.inner)
    }
    /// Alias of `sim.de.cracks()`.
    fn cracks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::cracks(py, &self.inner)
    }
    /// Alias of `sim.de.beams()`.
    fn beams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::beams(py, &self.inner)
    }
    /// Alias of `sim.de.interfaces()`.
    fn interfaces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        de_ops::interfaces(py, &self.inner)
    }
    /// Alias of `sim.de.set_link_constants()`.
    #[pyo3(signature = (*, kn = None, ks = None, tension = None, cohesion = None))]
    fn set_link_constants(
        &mut self,
        kn: Option<&Bound<'_, PyAny>>,
        ks: Option<&Bound<'_, PyAny>>,
        tension: Option<&Bound<'_, PyAny>>,
        cohesion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        de_ops::set_link_constants(&mut self.inner, kn, ks, tension, cohesion)
    }
    /// Alias of `sim.de.break_links()`.
    fn break_links(&mut self, indices: &Bound<'_, PyAny>) -> PyResult<usize> {
        de_ops::break_links(&mut self.inner, indices)
    }
    /// Alias of `sim.de.set_motion()`.
    #[pyo3(signature = (ids, *, vel = None, angVel = None))]
    #[allow(non_snake_case)]
    fn set_motion(
        &mut self,
        ids: &Bound<'_, PyAny>,
        vel: Option<&Bound<'_, PyAny>>,
        angVel: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        de_ops::set_motion(&mut self.inner, ids, vel, angVel)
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
