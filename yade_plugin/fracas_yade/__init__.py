"""fracas_yade: the YADE side of fracas, importable inside ``yade`` scripts.

- :func:`from_yade` builds a :class:`fracas.Scene` from ``O.bodies`` (spheres, walls, fixed
  flags and blockedDOFs, FrictMat materials), ``O.dt`` and the NewtonIntegrator's gravity and
  damping;
- :func:`to_yade` writes fracas positions, velocities and angular velocities back into
  ``O.bodies`` so that YADE's own tools (VTKExporter, utils, plots) work on fracas results;
- :class:`Driver` hands the stepping to fracas in two lines of a YADE script::

      drv = fracas_yade.Driver(O, steps=100)           # built from the current O
      O.engines = [PyRunner(command='drv()', iterPeriod=1, initRun=True)]
      O.run(50, True)                                   # 5000 fracas steps, synced back

Conventions are YADE's (body ids, ``young``, ``poisson``, ``frictionAngle``, ``density``);
arrays of a Simulation built by :func:`from_yade` are in increasing YADE body-id order.
"""

import warnings

import numpy as np

import fracas

__all__ = ["from_yade", "to_yade", "Driver", "YadeBridgeError"]

#: Laws whose behaviour fracas reproduces for FrictMat scenes.
SUPPORTED_LAWS = ("Law2_ScGeom_FrictPhys_CundallStrack",)


class YadeBridgeError(fracas.SceneError):
    """A YADE scene that fracas cannot represent; the message names the body id and what."""


def _omega(O):
    if O is not None:
        return O
    from yade import O as yade_O  # noqa: N811 (YADE's name)

    return yade_O


def _newton(O):
    for e in O.engines:
        if type(e).__name__ == "NewtonIntegrator":
            return e
    return None


def _check_engines(O):
    for e in O.engines:
        if type(e).__name__ == "InteractionLoop":
            laws = [type(f).__name__ for f in e.lawDispatcher.functors]
            bad = [law for law in laws if law not in SUPPORTED_LAWS]
            if bad:
                raise YadeBridgeError(
                    f"InteractionLoop law {bad[0]} is not supported; expected one of {SUPPORTED_LAWS}"
                )
            for g in e.geomDispatcher.functors:
                name = type(g).__name__
                f = getattr(g, "interactionDetectionFactor", 1.0)
                if f != 1.0:
                    raise YadeBridgeError(f"{name}.interactionDetectionFactor is {f}; expected 1 for contacts")
                if not getattr(g, "avoidGranularRatcheting", True) or not getattr(g, "noRatch", True):
                    raise YadeBridgeError(f"{name} has granular ratcheting allowed; fracas follows YADE's default (avoided)")
                if getattr(g, "hertzian", False):
                    raise YadeBridgeError(f"{name}.hertzian is True; expected False (linear contacts)")
        if type(e).__name__ == "NewtonIntegrator" and not getattr(e, "dampGravity", True):
            raise YadeBridgeError("NewtonIntegrator.dampGravity is False; fracas damps gravity as YADE's default does")


def from_yade(O=None, *, check_engines=True):
    """Builds a fracas scene from YADE's ``O``: every body must be a Sphere or a Wall with a
    FrictMat material. Interactions already in ``O`` are not carried over (a warning says so):
    call it before the first step or accept that contacts restart with zero shear force."""
    O = _omega(O)
    if check_engines:
        _check_engines(O)
    scene = fracas.Scene()
    mats = {}

    def material(b):
        m = b.material
        kind = type(m).__name__
        if kind != "FrictMat":
            raise YadeBridgeError(
                f"material of body {b.id} is {kind} ({m.label!r}); expected FrictMat"
            )
        key = (m.young, m.poisson, m.frictionAngle, m.density)
        if key not in mats:
            mats[key] = scene.add_material(
                young=m.young,
                poisson=m.poisson,
                frictionAngle=m.frictionAngle,
                density=m.density,
                name=m.label or f"yade{m.id}",
            )
        return mats[key]

    rows = {k: [] for k in ("id", "pos", "vel", "angVel", "radius", "mass", "inertia", "material", "blocked")}
    dof_bits = {"x": 1, "y": 2, "z": 4, "X": 8, "Y": 16, "Z": 32}
    walls = []
    for b in O.bodies:
        if b is None:
            continue
        shape = type(b.shape).__name__
        if b.isClump or b.isClumpMember:
            raise YadeBridgeError(f"body {b.id} is part of a clump; clumps are not supported")
        newton_damping = getattr(_newton(O), "damping", 0.0)
        if newton_damping and not getattr(b.state, "isDamped", True):
            raise YadeBridgeError(f"body {b.id} has state.isDamped False; fracas damps every body")
        if shape == "Sphere":
            s = b.state
            rows["id"].append(b.id)
            rows["pos"].append(tuple(s.pos))
            rows["vel"].append(tuple(s.vel))
            rows["angVel"].append(tuple(s.angVel))
            rows["radius"].append(b.shape.radius)
            rows["mass"].append(s.mass)
            rows["inertia"].append(tuple(s.inertia))
            rows["material"].append(material(b))
            rows["blocked"].append(sum(dof_bits[c] for c in s.blockedDOFs))
        elif shape == "Wall":
            ax = b.shape.axis
            walls.append(
                dict(
                    position=b.state.pos[ax],
                    axis=ax,
                    sense=b.shape.sense,
                    material=material(b),
                    velocity=b.state.vel[ax],
                    id=b.id,
                )
            )
        else:
            raise YadeBridgeError(f"body {b.id} has shape {shape}; expected Sphere or Wall")
    if rows["id"]:
        scene.add_spheres(
            np.array(rows["pos"], dtype=np.float64),
            np.array(rows["radius"], dtype=np.float64),
            np.array(rows["material"], dtype=np.int64),
            vel=np.array(rows["vel"], dtype=np.float64),
            angVel=np.array(rows["angVel"], dtype=np.float64),
            mass=np.array(rows["mass"], dtype=np.float64),
            inertia=np.array(rows["inertia"], dtype=np.float64),
            blocked=np.array(rows["blocked"], dtype=np.uint8),
            ids=np.array(rows["id"], dtype=np.uint64),
        )
    for w in walls:
        scene.add_wall(**w)
    newton = _newton(O)
    if newton is not None:
        scene.gravity = tuple(newton.gravity)
        scene.damping = newton.damping
    scene.dt = O.dt
    real = sum(1 for i in O.interactions if i.isReal)
    if real:
        warnings.warn(
            f"from_yade: {real} existing YADE interactions are not carried over; "
            "their shear forces restart from zero in fracas",
            stacklevel=2,
        )
    return scene


def to_yade(sim, O=None, *, damage_colors=True):
    """Writes positions, velocities and angular velocities of ``sim`` (built by
    :func:`from_yade`) into the bodies of ``O`` with the same ids, and wall positions. When the
    simulation has cohesive links, the damage of each DE (broken / initial links) goes to
    ``state.normDmg`` where the state has it (YADE's CpmState) and, with ``damage_colors``, to
    ``shape.color`` (blue intact → red fully damaged) so YADE's views and VTKRecorder show it."""
    O = _omega(O)
    from yade import Vector3

    ids = sim.ids
    pos, vel, ang = sim.positions, sim.velocities, sim.angular_velocities
    damage = sim.damage if sim.num_links[1] else None
    nb = len(O.bodies)
    for k, i in enumerate(ids):
        i = int(i)
        b = O.bodies[i] if i < nb else None
        if b is None:
            raise YadeBridgeError(f"body {i} of the simulation is not in O.bodies")
        b.state.pos = Vector3(*pos[k])
        b.state.vel = Vector3(*vel[k])
        b.state.angVel = Vector3(*ang[k])
        if damage is not None:
            d = float(damage[k])
            if hasattr(b.state, "normDmg"):
                b.state.normDmg = d
            if damage_colors:
                b.shape.color = Vector3(d, 0.0, 1.0 - d)
    for i, x in zip(sim.wall_ids, sim.wall_positions):
        b = O.bodies[int(i)]
        p = b.state.pos
        p[b.shape.axis] = float(x)
        b.state.pos = p


class Driver:
    """Runs ``steps`` fracas steps per call and writes the state back into ``O``. Built from
    the current ``O`` (see :func:`from_yade`); extra keyword arguments go to
    :class:`fracas.Simulation`. Sets ``O.dt`` to ``steps`` × the fracas time step so that
    ``O.time`` keeps the simulated time when the driver is the only engine."""

    def __init__(self, O=None, steps=1, **simulation_kwargs):
        if int(steps) < 1:
            raise fracas.SceneError(f"invalid scene: steps is {steps}; expected an integer >= 1")
        self.O = _omega(O)
        self.steps = int(steps)
        self.sim = fracas.Simulation(from_yade(self.O), **simulation_kwargs)
        self.O.dt = self.steps * self.sim.dt

    def __call__(self):
        self.sim.run(self.steps)
        to_yade(self.sim, self.O)
