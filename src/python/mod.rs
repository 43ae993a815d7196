//! Python bindings (`fracas._core`): convert and delegate. Arrays come in as numpy arrays (or
//! sequences) and are checked for dtype and shape, naming the field; results go out as new
//! numpy arrays. Errors are the `fracas.FracasError` hierarchy (errors.rs).
//!
//! - errors.rs: the exception classes, the library's errors as them (`to_py`, `relabel`);
//! - arrays.rs: numpy conversion and checking;
//! - scene.rs: `Scene`, `interface_defaults`;
//! - sim.rs: `Simulation` (its flat DE names are aliases of `sim.de`'s);
//! - views.rs: `sim.de` (`DeView`) and `sim.fe` (`FeView`);
//! - materials.rs: `FrictMat`, `ConcreteMat`, `SteelMat` objects for `Scene.add_material`.

mod arrays;
mod errors;
mod fe;
mod materials;
mod scene;
mod sim;
mod views;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // the library's log records go to Python's logging (loggers "fracas.simulation", …)
    pyo3_log::init();
    errors::register(m)?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<sim::Simulation>()?;
    m.add_class::<views::DeView>()?;
    m.add_class::<views::FeView>()?;
    materials::register(m)?;
    m.add_function(wrap_pyfunction!(scene::interface_defaults, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
