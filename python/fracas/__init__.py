"""fracas: discrete/finite element simulation of impacts on reinforced-concrete structures.

The engine is Rust (``fracas._core``); this package re-exports it::

    import fracas
    scene = fracas.Scene()
    mat = scene.add_material(fracas.FrictMat(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600))
    scene.add_spheres(pos, radius, mat)
    sim = fracas.Simulation(scene)          # dt = 0.5 dt_crit unless given
    sim.run(1000)
    sim.de.positions, sim.energy(), sim.pipeline_report()

Materials are objects as in YADE (:class:`FrictMat`, :class:`ConcreteMat`, :class:`SteelMat`),
or the keywords of ``Scene.add_material``, ``add_concrete_material``, ``add_steel_material``.
``sim.de`` (:class:`DeView`) and ``sim.fe`` (:class:`FeView`: nodes, elements, stresses) are
the subsystems; ``sim.positions`` and the other flat DE names are aliases of ``sim.de``'s.
Finite-element parts come from numpy arrays (``Scene.add_fe_part``) or gmsh files
(``Scene.add_fe_mesh``); :mod:`fracas.mesh` meshes the common shapes (box, cylinder, plate,
tube) with gmsh.

Errors derive from :class:`FracasError`; a bad scene raises :class:`SceneError`, also a
``ValueError``, whose message names the field, the id and the value.
"""

from ._core import (
    ConcreteMat,
    DeView,
    FeView,
    FormatError,
    FracasError,
    FracasIOError,
    FrictMat,
    GuardError,
    NumericError,
    Scene,
    SceneError,
    Simulation,
    SteelMat,
    TimeStepError,
    __version__,
    interface_defaults,
)

__all__ = [
    "ConcreteMat",
    "DeView",
    "FeView",
    "FormatError",
    "FracasError",
    "FracasIOError",
    "FrictMat",
    "GuardError",
    "NumericError",
    "Scene",
    "SceneError",
    "Simulation",
    "SteelMat",
    "TimeStepError",
    "__version__",
    "interface_defaults",
]
