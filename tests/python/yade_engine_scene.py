"""YADE script of test_yade_engine.py: a pour with its own PyRunner recorders, run by YADE alone or
with fracas_yade.Engine; and the Engine's refusals.

Run with:  .venv/bin/yade -n -x tests/python/yade_engine_scene.py MODE OUT [EVERY]
MODE ``yade`` or ``fracas`` (Engine(O, every=EVERY)): 300 spheres (yade.pack makeCloud, radii
4 mm ± 30 %, random velocities and spins) poured into a box of five walls, FrictMat, gravity,
damping 0.2, O.dt = 0.5 PWaveTimeStep, 500 iterations; recorders "head" (first engine,
iterPeriod 7, initRun), "tail10" and "tail25" (after NewtonIntegrator, iterPeriods 10 and 25)
store (O.iter, O.time, sphere positions). OUT (.npz) gets them, O.dt before and after the run,
the engine list and the radii. MODE ``errors``: OUT (.json) gets, per bad input, the exception's
class name and message and the engine list it leaves.
"""

import json
import sys

import numpy as np
from yade import (O, Bo1_Sphere_Aabb, Bo1_Wall_Aabb, ForceResetter, FrictMat, GlobalStiffnessTimeStepper,
                  Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                  Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator,
                  PyRunner, TranslationEngine, Vector3, pack, utils)

import fracas
import fracas_yade

MODE, OUT = sys.argv[1], sys.argv[2]
EVERY = int(sys.argv[3]) if len(sys.argv) > 3 else 1
N, STEPS = 300, 500
records = []


def record(tag):
    pos = [tuple(b.state.pos) for b in O.bodies if isinstance(b.shape, utils.Sphere)]
    records.append((tag, O.iter, O.time, pos))


def build(n=N):
    O.reset()
    mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600))
    side = 0.06
    sp = pack.SpherePack()
    sp.makeCloud((0, 0, 0.002), (side, side, 0.1), rMean=0.004, rRelFuzz=0.3, num=n, seed=1)
    sp.toSimulation(material=mat)
    for ax, x, sense in ((2, 0.0, 1), (0, 0.0, 1), (0, side, -1), (1, 0.0, 1), (1, side, -1)):
        O.bodies.append(utils.wall(x, axis=ax, sense=sense, material=mat))
    rng = np.random.default_rng(2)
    for b in O.bodies:
        if isinstance(b.shape, utils.Sphere):
            b.state.vel = Vector3(*rng.normal(0, 1.0, 3))
            b.state.angVel = Vector3(*rng.normal(0, 20, 3))
    O.engines = [
        PyRunner(command="record('head')", iterPeriod=7, initRun=True),
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=0.2, gravity=(0, 0, -9.81)),
        PyRunner(command="record('tail10')", iterPeriod=10),
        PyRunner(command="record('tail25')", iterPeriod=25),
    ]
    O.dt = 0.5 * utils.PWaveTimeStep()


def refusal(make):
    """(class name, message) of what make() raises, with the engine list it leaves."""
    try:
        make()
        out = [None, ""]
    except Exception as e:  # noqa: BLE001 (the test checks the class)
        out = [type(e).__name__, str(e)]
    return out + [[(type(e).__name__, e.dead) for e in O.engines]]


if MODE in ("yade", "fracas"):
    build()
    dt = O.dt
    if MODE == "fracas":
        fe = fracas_yade.Engine(O, every=EVERY)
        print(f"fracas dt/dt_crit = {fe.sim.dt / fe.sim.dt_crit:.3f}")
    engines = [f"{type(e).__name__}{' (dead)' if e.dead else ''}" for e in O.engines]
    O.run(STEPS, True)
    np.savez(OUT, tag=[r[0] for r in records], iter=[r[1] for r in records], time=[r[2] for r in records],
             pos=np.array([r[3] for r in records]), dt=[dt, O.dt], iters=O.iter, engines=engines,
             radius=[b.shape.radius for b in O.bodies if isinstance(b.shape, utils.Sphere)])
elif MODE == "errors":
    out = {}
    build(20)
    out["every=0"] = refusal(lambda: fracas_yade.Engine(O, every=0))
    out["every=2.5"] = refusal(lambda: fracas_yade.Engine(O, every=2.5))
    out["dt keyword"] = refusal(lambda: fracas_yade.Engine(O, dt=1e-6))
    O.engines = O.engines + [GlobalStiffnessTimeStepper()]
    out["time stepper"] = refusal(lambda: fracas_yade.Engine(O))
    build(20)
    O.engines = O.engines + [TranslationEngine(ids=[0], velocity=1.0, translationAxis=(1, 0, 0))]
    out["translation"] = refusal(lambda: fracas_yade.Engine(O))
    build(20)
    O.engines = [e for e in O.engines if type(e).__name__ != "NewtonIntegrator"]
    out["no newton"] = refusal(lambda: fracas_yade.Engine(O))
    build(20)
    O.dt = 2 * fracas.Simulation(fracas_yade.from_yade(O)).dt_crit
    out["dt > dt_crit"] = refusal(lambda: fracas_yade.Engine(O))
    out["allow_unstable"] = refusal(lambda: fracas_yade.Engine(O, allow_unstable=True))
    out["attached twice"] = refusal(lambda: fracas_yade.Engine(O))
    build(20)
    fracas_yade.Engine(O)
    O.run(3, True)
    O.dt = 0.5 * O.dt
    out["O.dt changed"] = refusal(lambda: O.run(3, True))
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
else:
    sys.exit(f"MODE is {MODE!r}; expected yade, fracas or errors")
