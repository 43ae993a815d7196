//! Material objects in the style of YADE's `FrictMat(...)` and `CpmMat(...)`:
//! `fracas.FrictMat`, `fracas.ConcreteMat`, `fracas.SteelMat`, with YADE's names as keywords
//! and get/set attributes, given to `Scene.add_material`. Each class is declared once below
//! (its numbers, their YADE and library names, defaults and docs); the constructor, the
//! attributes, `__repr__`, the conversion to and from [`crate::laws::Material`] and the dicts of
//! `Scene.materials` are made from that one list. The keyword forms of `Scene`
//! (`add_material(young=…)`, `add_concrete_material(…)`, `add_steel_material(…)`) build the
//! object from their keywords ([`from_keywords`]). Values are checked when the material is
//! added to a scene (SceneError naming the field, the material index and the value), as for
//! the keyword forms.

use crate::laws::concrete::ConcreteMat;
use crate::laws::contact::FrictMat;
use crate::laws::steel::SteelMat;
use crate::laws::Material;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::PyClass;

/// A material class: converts to the library's material.
pub(super) trait MaterialClass: PyClass {
    /// The library material; named `<prefix><index>` (mat0, concrete1, steel2, …) if unnamed.
    fn to_material(&self, index: usize) -> Material;
}

/// Declares a material class: `Class = "PyName" (LibraryType, Material variant, "kind" of the
/// Scene.materials dicts, default name prefix) { yadeName: library_field [= default], … }`.
macro_rules! material_class {
    (
        $(#[doc = $doc:literal])*
        $class:ident = $pyname:literal ($law:ident, $variant:ident, $kind:literal, $prefix:literal) {
            $( $(#[doc = $fdoc:literal])* $yade:ident : $field:ident $(= $default:literal)? ),+ $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[pyclass(name = $pyname, module = "fracas._core", eq)]
        #[derive(Clone, Debug, PartialEq)]
        #[allow(non_snake_case)]
        pub struct $class {
            $( $(#[doc = $fdoc])* #[pyo3(get, set)] pub $yade: f64, )+
            /// Name, for messages; None: named when added to a scene (mat0, concrete1, …).
            #[pyo3(get, set)]
            pub name: Option<String>,
        }

        #[pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (*, $($yade $(= $default)?,)+ name = None))]
            #[allow(non_snake_case, clippy::too_many_arguments)]
            fn new($($yade: f64,)+ name: Option<String>) -> Self {
                $class { $($yade,)+ name }
            }
            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                repr(py, $pyname, &self.fields(), self.name.as_deref())
            }
        }

        impl $class {
            /// "kind" in the dicts of `Scene.materials`.
            const KIND: &'static str = $kind;
            /// (YADE name, value) of each number, in the order of the constructor.
            fn fields(&self) -> Vec<(&'static str, f64)> {
                vec![$((stringify!($yade), self.$yade)),+]
            }
            /// The object of a library material.
            fn from_law(m: &$law) -> Self {
                $class { $($yade: m.$field,)+ name: Some(m.name.clone()) }
            }
        }

        impl MaterialClass for $class {
            fn to_material(&self, index: usize) -> Material {
                $law {
                    name: self.name.clone().unwrap_or_else(|| format!("{}{index}", $prefix)),
                    $($field: self.$yade,)+
                }
                .into()
            }
        }
    };
}

material_class! {
    /// YADE's FrictMat (Cundall–Strack contacts):
    /// FrictMat(young=, poisson=, frictionAngle=, density=, name=None). Add it with
    /// Scene.add_material(mat) (a copy is stored; values are checked then).
    PyFrictMat = "FrictMat" (FrictMat, FrictMat, "FrictMat", "mat") {
        /// Young's modulus giving kn = 2·Ea·Ra·Eb·Rb/(Ea·Ra + Eb·Rb) [Pa].
        young: young,
        /// ks/kn of the contacts (YADE's poisson, not the solid's Poisson ratio) [-].
        poisson: poisson,
        /// Friction angle; a contact uses the smaller of its two materials' [rad].
        frictionAngle: friction_angle,
        /// Density, for masses derived from radii [kg/m³].
        density: density,
    }
}

material_class! {
    /// Cohesive concrete (Hentz et al. 2004, src/laws/concrete.rs), as YADE's CpmMat:
    /// ConcreteMat(young=, poisson=, density=, alpha=, beta=, gamma=, tensileStrength=,
    /// cohesion=, frictionAngle=, softening=, residualFrictionAngle=, interactionRange=,
    /// name=None); fracas.ConcreteMat(**fracas.calibrate.default_params(**IDENTIFIED)) is the
    /// calibrated concrete. Add it with Scene.add_material(mat) (a copy is stored; values are
    /// checked then).
    PyConcreteMat = "ConcreteMat" (ConcreteMat, Concrete, "Concrete", "concrete") {
        /// Macroscopic Young's modulus E [Pa].
        young: young,
        /// Macroscopic Poisson ratio ν, below 1/alpha [-].
        poisson: poisson,
        /// Density [kg/m³].
        density: density,
        /// Micro–macro coefficient α of the packing [-].
        alpha: alpha,
        /// Micro–macro coefficient β of the packing [-].
        beta: beta,
        /// Micro–macro coefficient γ of the packing [-].
        gamma: gamma,
        /// Local tensile strength T [Pa].
        tensileStrength: tensile_strength,
        /// Local cohesion C0 [Pa].
        cohesion: cohesion,
        /// Internal friction angle Φi of the Mohr–Coulomb criterion [rad].
        frictionAngle: friction_angle,
        /// Softening factor ζ >= 0 (0: brittle) [-].
        softening: softening,
        /// Friction angle Φc of contacts after rupture and of new contacts [rad].
        residualFrictionAngle: residual_friction_angle,
        /// Interaction range γ_int >= 1: links made at t = 0 up to γ_int·(Ra + Rb) [-].
        interactionRange: interaction_range,
    }
}

material_class! {
    /// Reinforcing steel (bars of beam links, src/laws/steel.rs):
    /// SteelMat(young=, poisson=, density=, yieldStress=, tangentModulus=, ultimateStress=,
    /// ruptureStrain=, frictionAngle=0.5, name=None); fracas.SteelMat(**fracas.bond.STEEL) is
    /// B500B. Add it with Scene.add_material(mat) (a copy is stored; values are checked then).
    PySteelMat = "SteelMat" (SteelMat, Steel, "Steel", "steel") {
        /// Young's modulus E [Pa].
        young: young,
        /// Poisson ratio ν (shear modulus of the twist stiffness) [-].
        poisson: poisson,
        /// Density ρ [kg/m³].
        density: density,
        /// Yield stress σy [Pa].
        yieldStress: yield_stress,
        /// Tangent (hardening) modulus Et after yield, 0 <= Et < E [Pa].
        tangentModulus: tangent_modulus,
        /// Ultimate stress σr >= σy: a link breaks when its axial stress reaches it [Pa].
        ultimateStress: ultimate_stress,
        /// Rupture strain εmax > 0: a link breaks past D_init·(1 + εmax) [-].
        ruptureStrain: rupture_strain,
        /// Friction angle of steel contacts [rad].
        frictionAngle: friction_angle = 0.5,
    }
}

/// `Name(field=value, …, name='…')`, values as Python writes them.
fn repr(
    py: Python<'_>,
    class: &str,
    fields: &[(&str, f64)],
    name: Option<&str>,
) -> PyResult<String> {
    let mut parts = Vec::with_capacity(fields.len() + 1);
    for (k, v) in fields {
        parts.push(format!("{k}={}", v.into_pyobject(py)?.repr()?));
    }
    if let Some(n) = name {
        parts.push(format!("name={}", n.into_pyobject(py)?.repr()?));
    }
    Ok(format!("{class}({})", parts.join(", ")))
}

/// The library material of a FrictMat, ConcreteMat or SteelMat object, to become material
/// `index`.
pub(super) fn from_object(obj: &Bound<'_, PyAny>, index: usize) -> PyResult<Material> {
    if let Ok(m) = obj.cast::<PyFrictMat>() {
        Ok(m.borrow().to_material(index))
    } else if let Ok(m) = obj.cast::<PyConcreteMat>() {
        Ok(m.borrow().to_material(index))
    } else if let Ok(m) = obj.cast::<PySteelMat>() {
        Ok(m.borrow().to_material(index))
    } else {
        Err(PyTypeError::new_err(format!(
            "add_material() takes a fracas.FrictMat, ConcreteMat or SteelMat (or the keywords \
             of FrictMat), not {}",
            obj.get_type().name()?
        )))
    }
}

/// The material of class `C` made from the keywords `kwargs` (those of `C`'s constructor), to
/// become material `index`.
pub(super) fn from_keywords<C: MaterialClass>(
    py: Python<'_>,
    kwargs: Option<&Bound<'_, PyDict>>,
    index: usize,
) -> PyResult<Material> {
    let obj = py.get_type::<C>().call((), kwargs)?;
    let m = obj.cast::<C>()?;
    Ok(m.borrow().to_material(index))
}

/// The object of a library material (a copy).
pub(super) fn to_object<'py>(py: Python<'py>, m: &Material) -> PyResult<Bound<'py, PyAny>> {
    Ok(match m {
        Material::FrictMat(m) => Bound::new(py, PyFrictMat::from_law(m))?.into_any(),
        Material::Concrete(m) => Bound::new(py, PyConcreteMat::from_law(m))?.into_any(),
        Material::Steel(m) => Bound::new(py, PySteelMat::from_law(m))?.into_any(),
    })
}

/// A material as the dict of `Scene.materials`: name, density, kind ("FrictMat", "Concrete",
/// "Steel") and the other numbers by their YADE names.
pub(super) fn to_dict<'py>(py: Python<'py>, m: &Material) -> PyResult<Bound<'py, PyDict>> {
    let (kind, fields) = match m {
        Material::FrictMat(m) => (PyFrictMat::KIND, PyFrictMat::from_law(m).fields()),
        Material::Concrete(m) => (PyConcreteMat::KIND, PyConcreteMat::from_law(m).fields()),
        Material::Steel(m) => (PySteelMat::KIND, PySteelMat::from_law(m).fields()),
    };
    let d = PyDict::new(py);
    d.set_item("name", m.name())?;
    d.set_item("density", m.density())?;
    d.set_item("kind", kind)?;
    for (k, v) in fields {
        if k != "density" {
            d.set_item(k, v)?;
        }
    }
    Ok(d)
}

/// Adds the material classes to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFrictMat>()?;
    m.add_class::<PyConcreteMat>()?;
    m.add_class::<PySteelMat>()?;
    Ok(())
}
