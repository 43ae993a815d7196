"""fracas_yade: the YADE side of fracas, importable inside ``yade`` scripts.

- :func:`from_yade` builds a :class:`fracas.Scene` from ``O.bodies`` (spheres, walls, fixed
  flags and blockedDOFs, FrictMat materials), ``O.dt`` and the NewtonIntegrator's gravity and
  damping;
- :func:`to_yade` writes fracas positions, velocities and angular velocities back into
  ``O.bodies`` so that YADE's own tools (VTKExporter, utils, plots) work on fracas results;
- :mod:`fracas_yade.rc` builds reinforced-concrete beams (packing, bars, stirrups, supports,
  loading device; presets ``paper_beam``, ``small_beam``) and runs quasi-static 3-point bending;
- :class:`Engine` hands YADE's physics to fracas and keeps YADE's clock (``O.dt``, ``O.iter``,
  ``O.time``) and the user's engines (recorders) as they are::

      fe = fracas_yade.Engine(O)         # after O.bodies, O.engines, O.dt; takes NewtonIntegrator's slot
      O.run(1000, True)                  # 1000 fracas steps of O.dt; PyRunner recorders as in YADE
      fe.sim.energy()                    # the fracas Simulation

Conventions are YADE's (body ids, ``young``, ``poisson``, ``frictionAngle``, ``density``);
the rows of a Simulation built by :func:`from_yade` are its spheres in the space-filling
(Morton) order of their positions, so that DEs close in space are close in memory (``makeCloud``
numbers its spheres at random in space; ordered, the 20 000-sphere heap at rest of
benches/pour_vs_yade.py runs 1.2-1.4× faster: BENCHMARKS.md); ``sim.ids`` gives each row's YADE
body id (``order="ids"``: increasing body-id order instead).

JCFpm (``JCFpmMat``, ``Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM``)
-----------------------------------------------------------------------------
A JCFpmMat becomes a fracas concrete material, brittle (ζ = 0): T = tensileStrength,
C0 = cohesion, Φi = frictionAngle, Φc = residualFrictionAngle (frictionAngle if < 0), and
micro–macro constants chosen so that equal spheres in contact get JCFpm's stiffnesses:
JCFpm has kn = 2·E1R1·E2R2/(E1R1 + E2R2) (= E·R for equal radii R), ks = kn·ν_JCFpm (its
``poisson`` is the ratio ks/kn), fracas Kn = E_f·S_int/D_init·(1 + α)/(β(1 + ν_f) + γ(1 − αν_f)),
Ks/Kn = (1 − αν_f)/(1 + ν_f); with α = β = γ = 1, S_int = πR², D_init = 2R:
E_f = 2E/π, ν_f = (1 − ν_JCFpm)/(1 + ν_JCFpm) (so ν_JCFpm > 0 is required). Both codes take
S_int = π·min(Ra, Rb)², FnMax = T·S_int, FsMax = C0·S_int. Links join the JCFpm pairs with
D ≤ γ_int·(Ra + Rb); γ_int is ``interaction_range`` if given, else the largest D/(Ra + Rb) of
the cohesive interactions already in ``O`` (times 1 + 1e-12, which reproduces YADE's set), else
the ``interactionDetectionFactor`` of Ig2_Sphere_Sphere_ScGeom (before the first step).

For identical links, let YADE make its cohesive interactions (one ``O.step()`` with nothing
moving), reset the detection factors to 1 as usual, then::

    sim = fracas.Simulation(fracas_yade.from_yade(O))
    fracas_yade.link_constants_from_yade(sim, O)   # kn, ks, FnMax, FsMax of each bond

:func:`link_constants_from_yade` copies them onto the fracas links of the same body ids
(``Simulation.set_link_constants``) and refuses when the two link sets or the initial
distances differ. What stays different: JCFpm breaks a bond on the Mohr–Coulomb criterion
(fracas slides), and a JCFpm contact made after a break starts at zero force from its current
overlap (fracas pushes from D = Ra + Rb with the micro–macro stiffness and Φc).
"""

import numbers
import warnings

import numpy as np

import fracas

from . import rc  # noqa: E402  (RC beams: fracas_yade.rc)

__all__ = ["from_yade", "to_yade", "link_constants_from_yade", "Engine", "YadeBridgeError", "rc"]

JCFPM_LAW = "Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM"
#: Laws whose behaviour fracas reproduces (FrictMat scenes; JCFpm scenes up to the differences
#: listed in the module doc).
SUPPORTED_LAWS = ("Law2_ScGeom_FrictPhys_CundallStrack", JCFPM_LAW)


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
    """Refuses engines fracas does not reproduce; returns the Ig2 interactionDetectionFactor
    (allowed ≠ 1 only with the JCFpm law, whose bonds it makes)."""
    factor = 1.0
    for e in O.engines:
        if type(e).__name__ == "InteractionLoop":
            laws = [type(f).__name__ for f in e.lawDispatcher.functors]
            bad = [law for law in laws if law not in SUPPORTED_LAWS]
            if bad:
                raise YadeBridgeError(
                    f"InteractionLoop law {bad[0]} is not supported; expected one of {SUPPORTED_LAWS}"
                )
            jcfpm = JCFPM_LAW in laws
            for f in e.lawDispatcher.functors:
                if type(f).__name__ == JCFPM_LAW and f.smoothJoint:
                    raise YadeBridgeError(f"{JCFPM_LAW}.smoothJoint is True; expected False (no joints in fracas)")
            for g in e.geomDispatcher.functors:
                name = type(g).__name__
                f = getattr(g, "interactionDetectionFactor", 1.0)
                if f != 1.0 and not jcfpm:
                    raise YadeBridgeError(f"{name}.interactionDetectionFactor is {f}; expected 1 for contacts")
                factor = max(factor, f)
                if not getattr(g, "avoidGranularRatcheting", True) or not getattr(g, "noRatch", True):
                    raise YadeBridgeError(f"{name} has granular ratcheting allowed; fracas follows YADE's default (avoided)")
                if getattr(g, "hertzian", False):
                    raise YadeBridgeError(f"{name}.hertzian is True; expected False (linear contacts)")
        if type(e).__name__ == "NewtonIntegrator" and not getattr(e, "dampGravity", True):
            raise YadeBridgeError("NewtonIntegrator.dampGravity is False; fracas damps gravity as YADE's default does")
    return factor


def _morton_order(pos, radius):
    """Row order of spheres along the Morton (Z-order) curve of cells one mean diameter wide
    (ties in a cell keep increasing index): neighbours in space become neighbours in memory."""
    cell = 2.0 * float(np.mean(radius))
    c = np.floor((pos - pos.min(axis=0)) / cell).astype(np.uint64)
    c = np.minimum(c, np.uint64(2**21 - 1))
    code = np.zeros(len(pos), dtype=np.uint64)
    for bit in range(21):
        for axis in range(3):
            code |= ((c[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return np.argsort(code, kind="stable")


def _cohesive(O):
    """The cohesive JCFpm interactions of O: {(id1, id2) with id1 < id2: phys}."""
    out = {}
    for i in O.interactions:
        if i.isReal and type(i.phys).__name__ == "JCFpmPhys" and i.phys.isCohesive:
            a, b = sorted((i.id1, i.id2))
            out[(a, b)] = i.phys
    return out


def _jcfpm_range(O, factor):
    """γ_int for the JCFpm links (see the module doc)."""
    coh = _cohesive(O)
    if not coh:
        return factor
    worst = 1.0
    for a, b in coh:
        ba, bb = O.bodies[a], O.bodies[b]
        d = (ba.state.pos - bb.state.pos).norm()
        worst = max(worst, d / (ba.shape.radius + bb.shape.radius))
    return worst * (1.0 + 1e-12)


def from_yade(O=None, *, check_engines=True, interaction_range=None, order="space"):
    """Builds a fracas scene from YADE's ``O``: every body must be a Sphere or a Wall with a
    FrictMat or JCFpmMat material (JCFpm: see the module doc; ``interaction_range`` γ_int [-]
    overrides the one inferred). The spheres' rows are in Morton order of their positions
    (``order="space"``) or of increasing body id (``order="ids"``); ``sim.ids`` maps rows to ids. Interactions already in ``O`` are not carried over (a warning
    says so; cohesive JCFpm ones become links at their current distances, warned about only if
    they carry force): call it before the first step or accept that contacts restart with zero
    shear force."""
    O = _omega(O)
    factor = _check_engines(O) if check_engines else 1.0
    scene = fracas.Scene()
    mats = {}
    jcfpm_range = []

    def material(b):
        m = b.material
        kind = type(m).__name__
        if kind == "JCFpmMat":
            return jcfpm_material(b, m)
        if kind != "FrictMat":
            raise YadeBridgeError(
                f"material of body {b.id} is {kind} ({m.label!r}); expected FrictMat or JCFpmMat"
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

    def jcfpm_material(b, m):
        if getattr(b.state, "onJoint", False):
            raise YadeBridgeError(f"body {b.id} has state.onJoint True; joints are not supported")
        if not m.poisson > 0:
            raise YadeBridgeError(
                f"JCFpmMat of body {b.id} ({m.label!r}) has poisson (ks/kn) {m.poisson}; expected > 0"
            )
        if not jcfpm_range:
            jcfpm_range.append(float(interaction_range) if interaction_range is not None else _jcfpm_range(O, factor))
        residual = m.residualFrictionAngle if m.residualFrictionAngle >= 0 else m.frictionAngle
        key = ("jcfpm", m.young, m.poisson, m.density, m.tensileStrength, m.cohesion, m.frictionAngle, residual, m.type)
        if key not in mats:
            mats[key] = scene.add_concrete_material(
                young=2.0 * m.young / np.pi,
                poisson=(1.0 - m.poisson) / (1.0 + m.poisson),
                density=m.density,
                alpha=1.0,
                beta=1.0,
                gamma=1.0,
                tensileStrength=m.tensileStrength,
                cohesion=m.cohesion,
                frictionAngle=m.frictionAngle,
                softening=0.0,
                residualFrictionAngle=residual,
                interactionRange=jcfpm_range[0],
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
    if order not in ("space", "ids"):
        raise YadeBridgeError(f"from_yade: order is {order!r}; expected 'space' or 'ids'")
    if rows["id"] and order == "space":
        perm = _morton_order(np.array(rows["pos"], dtype=np.float64), np.array(rows["radius"], dtype=np.float64))
        rows = {k: [v[p] for p in perm] for k, v in rows.items()}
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
    coh = _cohesive(O)
    real = sum(1 for i in O.interactions if i.isReal) - len(coh)
    if real:
        warnings.warn(
            f"from_yade: {real} existing YADE interactions are not carried over; "
            "their shear forces restart from zero in fracas",
            stacklevel=2,
        )
    loaded = sum(1 for p in coh.values() if p.normalForce.norm() > 0 or p.shearForce.norm() > 0)
    if loaded:
        warnings.warn(
            f"from_yade: {loaded} cohesive JCFpm interactions carry force; fracas links start "
            "unloaded at the current distances",
            stacklevel=2,
        )
    return scene


def link_constants_from_yade(sim, O=None, *, show=5):
    """Copies kn, ks [N/m], FnMax, FsMax [N] of every cohesive JCFpm interaction of ``O`` onto
    the fracas link of the same body ids (``sim.set_link_constants``; before the first fracas
    step). ``sim`` must come from :func:`from_yade` on this ``O``, after YADE made its bonds.
    Raises YadeBridgeError when the link sets differ (counts and the first ``show`` ids of
    each difference) or when a link's D_init differs from YADE's R1 + R2 − initD by more than
    1e-9·(R1 + R2) (bodies moved between the two). Returns the number of links set."""
    O = _omega(O)
    coh = _cohesive(O)
    links = sim.links()
    ids = [tuple(sorted(map(int, p))) for p in links["ids"]]
    mine, theirs = set(ids), set(coh)
    if mine != theirs:
        only_f = sorted(mine - theirs)
        only_y = sorted(theirs - mine)
        raise YadeBridgeError(
            f"link sets differ: fracas has {len(mine)} links, YADE {len(theirs)} cohesive interactions; "
            f"{len(only_f)} only in fracas (e.g. {only_f[:show]}), {len(only_y)} only in YADE (e.g. {only_y[:show]}); "
            "check interaction_range (from_yade) against Ig2 interactionDetectionFactor and the JCFpmMat types"
        )
    radius = dict(zip(map(int, sim.ids), sim.radii))
    kn, ks, fn_max, fs_max = (np.empty(len(ids)) for _ in range(4))
    for k, pair in enumerate(ids):
        p = coh[pair]
        rs = radius[pair[0]] + radius[pair[1]]
        d_yade = rs - p.initD
        if abs(links["d_init"][k] - d_yade) > 1e-9 * rs:
            raise YadeBridgeError(
                f"link {k} (bodies {pair}): fracas D_init = {links['d_init'][k]:.17g} m, YADE R1 + R2 - initD = "
                f"{d_yade:.17g} m; expected equal (did bodies move after YADE made its bonds?)"
            )
        kn[k], ks[k], fn_max[k], fs_max[k] = p.kn, p.ks, p.FnMax, p.FsMax
    sim.set_link_constants(kn=kn, ks=ks, tension=fn_max, cohesion=fs_max)
    return len(ids)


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


#: YADE engines (and their subclasses) whose physics fracas computes: :class:`Engine` switches them off.
REPLACED = ("ForceResetter", "Collider", "InteractionLoop", "NewtonIntegrator")
#: Engines :class:`Engine` leaves running where they are (recorders and output: they read the bodies).
OBSERVERS = ("PyRunner", "VTKRecorder", "SnapshotEngine")
_ENGINES = []  # every Engine built: its PyRunner's command calls it by index; the list keeps it alive


class Engine:
    """fracas as an engine of ``O.engines``: YADE's clock and the user's engines stay as they are.

    Build it once ``O.bodies``, ``O.engines`` and ``O.dt`` are set as for pure YADE, before the
    first step (contacts already in ``O`` are not carried over, see :func:`from_yade`); it puts
    itself in ``O.engines`` (do not append it)::

        O.engines = [ForceResetter(), InsertionSortCollider(...), InteractionLoop(...),
                     NewtonIntegrator(damping=0.2, gravity=(0, 0, -9.81)),
                     PyRunner(command='addPlotData()', iterPeriod=100)]
        O.dt = 0.5 * PWaveTimeStep()
        fe = fracas_yade.Engine(O)       # every=1
        O.run(10000, True)               # addPlotData runs as in YADE and sees fracas's state

    How it works. The constructor builds ``self.sim``, a :class:`fracas.Simulation` of the scene
    (:func:`from_yade`; keyword arguments such as ``threads`` go to it), switches off
    (``dead = True``) the engines whose physics fracas computes, listed in ``self.replaced``:
    ForceResetter, the collider (any Collider), InteractionLoop and NewtonIntegrator, and puts
    ``self.runner``, a PyRunner with ``iterPeriod = every`` and ``initRun = True``, right after
    NewtonIntegrator. Each time it runs, in iteration ``O.iter``, fracas steps to the state YADE
    would have at the end of that iteration (``O.iter + 1`` steps of ``O.dt`` since the Engine
    was built) and writes positions, velocities, angular velocities and wall positions into
    ``O.bodies`` (:func:`to_yade`).

    Where it sits. YADE runs the engines in list order within an iteration, and NewtonIntegrator
    is where the bodies move: recorders after it (where YADE scripts put them) see the new
    state, those before it the old one. In NewtonIntegrator's slot the Engine keeps that; at the
    end of the list it would run after the recorders, which would see the state of one step
    earlier than in YADE.

    Clock. ``O.dt`` [s] stays the user's and is the fracas time step: it must not exceed fracas's
    critical time step (:class:`fracas.TimeStepError`) unless ``allow_unstable`` is true, and
    must not change afterwards (the Engine's next run raises YadeBridgeError, which ``O.run``
    reports as a "PyRunner error"). ``O.iter`` advances by one and ``O.time`` by ``O.dt`` per
    iteration, as in YADE.

    What an engine sees. With ``every = 1``, every engine sees at each ``O.iter`` the positions
    and velocities of the pure YADE run (up to the round-off the cross-checks measure). With
    ``every = N`` [iterations] the Engine runs at its first iteration and every N after it (one
    fracas step the first time, N after that): the engines after it that run at those iterations
    (PyRunner recorders whose ``iterPeriod`` is a multiple of N, started with it) see the current
    state; elsewhere, and after ``O.run``, the bodies hold the state of the Engine's last run,
    so use ``every = 1`` where that matters. ``every = N`` saves N − 1 of N write-backs (Python
    work proportional to the number of bodies).

    What stays YADE's. ``O.forces`` and ``O.interactions`` are not updated (fracas keeps its own
    contacts: read ``self.sim``: ``forces``, ``num_contacts``, ``energy()``), nor are
    orientations; changes that engines make to ``O.bodies`` are not seen by fracas and are
    overwritten at the Engine's next run.

    Refused, with ``O.engines`` left unchanged: ``every`` not an integer >= 1, and a ``dt``
    keyword (:class:`fracas.SceneError`); with YadeBridgeError: not exactly one live
    NewtonIntegrator (also when an Engine is already attached), a live TimeStepper (e.g.
    GlobalStiffnessTimeStepper: it would change ``O.dt`` during the run), any other live engine
    that is neither replaced nor one of :data:`OBSERVERS` (force, gravity, kinematic, servo
    engines…: fracas would not apply them), and what :func:`from_yade` refuses. Dead engines are
    ignored.
    """

    def __init__(self, O=None, every=1, *, allow_unstable=False, **simulation_kwargs):
        from yade import PyRunner

        if isinstance(every, bool) or not isinstance(every, numbers.Integral) or every < 1:
            raise fracas.SceneError(f"invalid scene: every is {every!r}; expected an integer >= 1")
        if "dt" in simulation_kwargs:
            raise fracas.SceneError("invalid scene: dt given; the fracas time step is O.dt")
        self.O = O = _omega(O)
        engines = list(O.engines)
        self.replaced, newton = [], []
        for k, e in enumerate(engines):
            name, kinds = type(e).__name__, {c.__name__ for c in type(e).__mro__}
            if e.dead or name in OBSERVERS:
                continue
            if "TimeStepper" in kinds:
                raise YadeBridgeError(f"O.engines[{k}] is {name}, which changes O.dt during the run; "
                                      "expected none (the fracas time step is O.dt, fixed when the Engine is built)")
            if not kinds & set(REPLACED):
                raise YadeBridgeError(f"O.engines[{k}] is {name}; fracas cannot represent it (it replaces {REPLACED} "
                                      f"and leaves {OBSERVERS} running): remove it or set its dead = True")
            self.replaced.append(e)
            if name == "NewtonIntegrator":
                newton.append(k)
        if len(newton) != 1:
            raise YadeBridgeError(f"O.engines has {len(newton)} live NewtonIntegrators; expected 1 "
                                  "(the Engine takes its slot; is an Engine already attached?)")
        self.sim = fracas.Simulation(from_yade(O), allow_unstable=allow_unstable, **simulation_kwargs)
        self.iter0 = O.iter
        _ENGINES.append(self)
        self.runner = PyRunner(command=f"__import__('fracas_yade')._ENGINES[{len(_ENGINES) - 1}]()",
                               iterPeriod=int(every), initRun=True)
        for e in self.replaced:
            e.dead = True
        O.engines = engines[: newton[0] + 1] + [self.runner] + engines[newton[0] + 1 :]

    def __call__(self):
        """Steps fracas to the end of the current YADE iteration and writes the state back."""
        if self.O.dt != self.sim.dt:
            raise YadeBridgeError(f"fracas_yade.Engine: O.dt changed from {self.sim.dt!r} s to {self.O.dt!r} s; "
                                  "expected the O.dt the Engine was built with (the fracas time step)")
        self.sim.run(self.O.iter + 1 - self.iter0 - self.sim.step)
        to_yade(self.sim, self.O)

