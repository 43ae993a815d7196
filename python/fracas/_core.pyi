"""Type stubs of the compiled module fracas._core (see src/python/)."""

from os import PathLike
from typing import Any, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[Any], Sequence[Any]]
Path = Union[str, PathLike[str]]

class FracasError(Exception): ...
class SceneError(FracasError, ValueError): ...
class TimeStepError(SceneError): ...
class FormatError(FracasError, ValueError): ...
class FracasIOError(FracasError, OSError): ...
class NumericError(FracasError, ArithmeticError): ...
class GuardError(NumericError): ...

def interface_defaults(fck: float, bar_diameter: float) -> dict[str, Any]: ...

class FrictMat:
    """YADE's FrictMat; Scene.add_material(mat) stores a copy (values checked then)."""
    young: float
    poisson: float
    frictionAngle: float
    density: float
    name: Optional[str]
    def __init__(
        self, *, young: float, poisson: float, frictionAngle: float, density: float, name: Optional[str] = None
    ) -> None: ...

class ConcreteMat:
    """Cohesive concrete (Hentz et al. 2004), as YADE's CpmMat."""
    young: float
    poisson: float
    density: float
    alpha: float
    beta: float
    gamma: float
    tensileStrength: float
    cohesion: float
    frictionAngle: float
    softening: float
    residualFrictionAngle: float
    interactionRange: float
    name: Optional[str]
    def __init__(
        self,
        *,
        young: float,
        poisson: float,
        density: float,
        alpha: float,
        beta: float,
        gamma: float,
        tensileStrength: float,
        cohesion: float,
        frictionAngle: float,
        softening: float,
        residualFrictionAngle: float,
        interactionRange: float,
        name: Optional[str] = None,
    ) -> None: ...

class SteelMat:
    """Reinforcing steel (bars of beam links)."""
    young: float
    poisson: float
    density: float
    yieldStress: float
    tangentModulus: float
    ultimateStress: float
    ruptureStrain: float
    frictionAngle: float
    name: Optional[str]
    def __init__(
        self,
        *,
        young: float,
        poisson: float,
        density: float,
        yieldStress: float,
        tangentModulus: float,
        ultimateStress: float,
        ruptureStrain: float,
        frictionAngle: float = 0.5,
        name: Optional[str] = None,
    ) -> None: ...

AnyMat = Union[FrictMat, ConcreteMat, SteelMat]

class Scene:
    def __init__(self) -> None: ...
    def add_fe_part(
        self,
        name: str,
        kind: str,
        nodes: npt.ArrayLike,
        elements: npt.ArrayLike,
        material: dict[str, Any],
        thickness: Optional[float] = None,
        points: int = 5,
        hourglass: str = "stiffness",
        hourglass_coefficient: float = 0.01,
        rigid: Optional[dict[str, Any]] = None,
    ) -> int: ...
    def add_fe_mesh(self, path: Union[str, PathLike], parts: dict[str, dict[str, Any]]) -> None: ...
    def add_node_set(self, name: str, nodes: npt.ArrayLike) -> None: ...
    @property
    def node_sets(self) -> list[str]: ...
    @property
    def num_fe(self) -> tuple[int, int]: ...
    def fix(self, set: str, dofs: str = "xyzXYZ") -> None: ...
    def impose_velocity(
        self, set: str, velocity: tuple[float, float, float], dofs: str = "xyz",
        history: Optional[tuple[Sequence[float], Sequence[float]]] = None,
    ) -> None: ...
    def set_initial_velocity(self, set: str, velocity: tuple[float, float, float]) -> None: ...
    def add_load(
        self, set: str, force: tuple[float, float, float],
        history: Optional[tuple[Sequence[float], Sequence[float]]] = None,
        moment: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None: ...
    def add_pressure(
        self, part: str, pressure: float,
        history: Optional[tuple[Sequence[float], Sequence[float]]] = None,
    ) -> None: ...
    def set_contact(
        self, parts: Optional[Sequence[str]] = None, method: Optional[str] = "lagrange",
        penalty: float = 0.1, friction: float = 0.0, between_parts: bool = False,
        self_contact: bool = False, apart: Optional[Sequence[tuple[str, str]]] = None,
        restitution: float = 0.0,
    ) -> None: ...
    @overload
    def add_material(self, material: AnyMat, /) -> int: ...
    @overload
    def add_material(
        self, *, young: float, poisson: float, frictionAngle: float, density: float, name: Optional[str] = None
    ) -> int: ...
    def add_spheres(
        self,
        pos: ArrayLike,
        radius: ArrayLike,
        material: Union[int, ArrayLike, None] = None,
        *,
        vel: Optional[ArrayLike] = None,
        angVel: Optional[ArrayLike] = None,
        mass: Optional[ArrayLike] = None,
        inertia: Optional[ArrayLike] = None,
        blocked: Union[str, ArrayLike, None] = None,
        ids: Optional[ArrayLike] = None,
    ) -> npt.NDArray[np.uint64]: ...
    def set_motion(
        self,
        ids: ArrayLike,
        *,
        vel: Optional[ArrayLike] = None,
        angVel: Optional[ArrayLike] = None,
        blocked: Union[str, ArrayLike, None] = None,
    ) -> None: ...
    def add_wall(
        self,
        position: float,
        axis: int,
        sense: int = 0,
        material: int = 0,
        velocity: float = 0.0,
        id: Optional[int] = None,
    ) -> int: ...
    gravity: tuple[float, float, float]
    damping: float
    dt: Optional[float]
    verlet_skin: Optional[float]
    contacts: bool
    max_overlap: float
    dt_policy: Optional[str]  # "adapt" | "stop" | None
    dt_safety: Optional[float]
    check_interval: int
    guards: dict[str, float]  # energy, speed, overlap
    def add_concrete_material(
        self,
        *,
        young: float,
        poisson: float,
        density: float,
        alpha: float,
        beta: float,
        gamma: float,
        tensileStrength: float,
        cohesion: float,
        frictionAngle: float,
        softening: float,
        residualFrictionAngle: float,
        interactionRange: float,
        name: Optional[str] = None,
    ) -> int: ...
    def add_steel_material(
        self,
        *,
        young: float,
        poisson: float,
        density: float,
        yieldStress: float,
        tangentModulus: float,
        ultimateStress: float,
        ruptureStrain: float,
        frictionAngle: float = 0.5,
        name: Optional[str] = None,
    ) -> int: ...
    def add_bar(
        self, points: ArrayLike, diameter: float, material: int, *, first_id: Optional[int] = None
    ) -> npt.NDArray[np.uint64]: ...
    def add_interface(
        self,
        steel: int,
        concrete: int,
        *,
        normalStiffness: float,
        tangentStiffness: float,
        tensileStrength: float,
        compressiveYield: float,
        stickStress: float,
        peakStress: float,
        peakSlip: float,
        residualStress: float,
        residualSlip: float,
        friction: float = 0.0,
        range: float = 1.25,
        name: Optional[str] = None,
    ) -> int: ...
    def remove_concrete_near_steel(self, gap: float = 0.0) -> npt.NDArray[np.uint64]: ...
    @property
    def beams(self) -> npt.NDArray[np.uint64]: ...
    @property
    def num_spheres(self) -> int: ...
    @property
    def num_walls(self) -> int: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def angular_velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...
    @property
    def masses(self) -> npt.NDArray[np.float64]: ...
    @property
    def ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def materials(self) -> list[dict[str, Any]]: ...
    def material(self, index: int) -> AnyMat: ...
    @property
    def walls(self) -> list[dict[str, Any]]: ...
    def validate(self) -> None: ...
    def save(self, path: Path) -> None: ...
    @staticmethod
    def load(path: Path) -> Scene: ...

class DeView:
    """sim.de: the DE subsystem; reads the simulation's current state."""
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def angular_velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def forces(self) -> npt.NDArray[np.float64]: ...
    @property
    def torques(self) -> npt.NDArray[np.float64]: ...
    @property
    def wall_forces(self) -> npt.NDArray[np.float64]: ...
    @property
    def wall_positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...
    @property
    def ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def wall_ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def num_spheres(self) -> int: ...
    @property
    def num_contacts(self) -> tuple[int, int]: ...
    @property
    def neighbour_builds(self) -> int: ...
    @property
    def damage(self) -> npt.NDArray[np.float64]: ...
    @property
    def num_links(self) -> tuple[int, int]: ...
    def links(self) -> dict[str, npt.NDArray[Any]]: ...
    def set_link_constants(
        self,
        *,
        kn: Optional[ArrayLike] = None,
        ks: Optional[ArrayLike] = None,
        tension: Optional[ArrayLike] = None,
        cohesion: Optional[ArrayLike] = None,
    ) -> None: ...
    def break_links(self, indices: ArrayLike) -> int: ...
    def cracks(self) -> dict[str, npt.NDArray[Any]]: ...
    def beams(self) -> dict[str, Any]: ...
    def interfaces(self) -> dict[str, npt.NDArray[Any]]: ...
    def set_motion(
        self, ids: ArrayLike, *, vel: Optional[ArrayLike] = None, angVel: Optional[ArrayLike] = None
    ) -> None: ...
    def __repr__(self) -> str: ...

class FeView:
    """sim.fe: the finite elements (nodes, parts, stresses, energies)."""
    @property
    def num_nodes(self) -> int: ...
    @property
    def num_elements(self) -> int: ...
    @property
    def positions(self) -> np.ndarray: ...
    @property
    def displacements(self) -> np.ndarray: ...
    @property
    def velocities(self) -> np.ndarray: ...
    @property
    def angular_velocities(self) -> np.ndarray: ...
    @property
    def forces(self) -> np.ndarray: ...
    @property
    def masses(self) -> np.ndarray: ...
    @property
    def node_ids(self) -> np.ndarray: ...
    @property
    def critical_dt(self) -> float: ...
    def parts(self) -> list[dict]: ...
    def stresses(self, part: str) -> np.ndarray: ...
    def plastic_strains(self, part: str) -> np.ndarray: ...
    def eroded(self, part: str) -> np.ndarray: ...
    def energy(self) -> dict[str, float]: ...
    def contact(self) -> dict[str, Any]: ...

class Simulation:
    def __init__(
        self,
        scene: Scene,
        dt: Optional[float] = None,
        *,
        allow_unstable: bool = False,
        track_energy: bool = True,
        threads: Optional[int] = None,
        dt_safety: Optional[float] = None,
        dt_policy: Optional[str] = None,
        create_links: bool = True,
    ) -> None: ...
    def run(self, steps: int) -> None: ...
    @property
    def de(self) -> DeView: ...
    @property
    def fe(self) -> FeView: ...
    @property
    def dt(self) -> float: ...
    @property
    def dt_crit(self) -> float: ...
    @property
    def worst_dt_ratio(self) -> float: ...
    @property
    def time(self) -> float: ...
    @property
    def step(self) -> int: ...
    def energy(self) -> dict[str, float]: ...
    def pipeline(self) -> list[dict[str, Any]]: ...
    def pipeline_report(self) -> str: ...
    def save_checkpoint(self, path: Path) -> None: ...
    @staticmethod
    def load_checkpoint(path: Path, threads: Optional[int] = None) -> Simulation: ...
    def write_vtk(self, directory: Path) -> None: ...
    def to_scene(self) -> Scene: ...
    # aliases of sim.de.* (same signatures as DeView)
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def angular_velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def forces(self) -> npt.NDArray[np.float64]: ...
    @property
    def torques(self) -> npt.NDArray[np.float64]: ...
    @property
    def wall_forces(self) -> npt.NDArray[np.float64]: ...
    @property
    def wall_positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...
    @property
    def ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def wall_ids(self) -> npt.NDArray[np.uint64]: ...
    @property
    def num_spheres(self) -> int: ...
    @property
    def num_contacts(self) -> tuple[int, int]: ...
    @property
    def neighbour_builds(self) -> int: ...
    @property
    def damage(self) -> npt.NDArray[np.float64]: ...
    @property
    def num_links(self) -> tuple[int, int]: ...
    def links(self) -> dict[str, npt.NDArray[Any]]: ...
    def set_link_constants(
        self,
        *,
        kn: Optional[ArrayLike] = None,
        ks: Optional[ArrayLike] = None,
        tension: Optional[ArrayLike] = None,
        cohesion: Optional[ArrayLike] = None,
    ) -> None: ...
    def break_links(self, indices: ArrayLike) -> int: ...
    def cracks(self) -> dict[str, npt.NDArray[Any]]: ...
    def beams(self) -> dict[str, Any]: ...
    def interfaces(self) -> dict[str, npt.NDArray[Any]]: ...
    def set_motion(
        self, ids: ArrayLike, *, vel: Optional[ArrayLike] = None, angVel: Optional[ArrayLike] = None
    ) -> None: ...
