"""The YADE bridge: from_yade/to_yade round trip, the Engine, fixed
and moving bodies, and the errors for what fracas cannot represent.

Run with:  .venv/bin/yade -n -x yade_plugin/crosscheck/bridge.py      (prints PASS, exit 0)
"""

import sys

import numpy as np
from yade import (O, Box, CohFrictMat, FrictMat, JCFpmMat, Ip2_JCFpmMat_JCFpmMat_JCFpmPhys,
                  Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM, ForceResetter, InsertionSortCollider, InteractionLoop,
                  Bo1_Sphere_Aabb, Bo1_Wall_Aabb, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator,
                  PyRunner, Vector3, utils)

import fracas
import fracas_yade

failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def build():
    O.reset()
    mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, frictionAngle=0.4, density=2600))
    for i in range(20):
        O.bodies.append(utils.sphere((0.011 * (i % 5), 0.011 * (i // 5), 0.02 + 0.001 * i), 0.005, material=mat))
    O.bodies.append(utils.sphere((0.1, 0.1, 0.005), 0.005, material=mat, fixed=True))
    O.bodies[3].state.blockedDOFs = "xyZ"
    O.bodies.append(utils.wall(0.0, axis=2, sense=1, material=mat))
    piston = O.bodies.append(utils.wall(0.2, axis=2, sense=-1, material=mat))
    O.bodies[piston].state.vel = Vector3(0, 0, -0.5)
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=0.1, gravity=(0, 0, -9.81)),
    ]
    O.dt = 0.3 * utils.PWaveTimeStep()
    return piston


piston = build()
scene = fracas_yade.from_yade(O)
expect(scene.num_spheres == 21 and scene.num_walls == 2, "from_yade: 21 spheres, 2 walls")
expect(scene.gravity == (0.0, 0.0, -9.81) and scene.damping == 0.1 and scene.dt == O.dt,
       "from_yade: gravity, damping and dt from O")
expect([w["velocity"] for w in scene.walls] == [0.0, -0.5], "from_yade: wall velocity along its axis")

# same trajectories step for step (fixed sphere, partially blocked DOFs, moving wall)
sim = fracas.Simulation(scene)
O.run(3000, True)
sim.run(3000)
ids = [int(i) for i in sim.ids]
yp = np.array([tuple(O.bodies[i].state.pos) for i in ids])
dx = np.abs(yp - sim.positions).max() / 0.005
expect(dx < 1e-9, f"3000 steps with fixed/blocked/moving bodies agree (max |dx|/R = {dx:.2e})")
expect(abs(sim.wall_positions[1] - O.bodies[piston].state.pos[2]) < 1e-12, "moving wall at the same place")
row = {i: k for k, i in enumerate(ids)}  # the fracas row of each YADE body
expect(sim.positions[row[20]].tobytes() == np.array([0.1, 0.1, 0.005]).tobytes(), "fixed sphere did not move")
expect(sim.velocities[row[3], 0] == 0.0 and sim.velocities[row[3], 1] == 0.0
       and sim.angular_velocities[row[3], 2] == 0.0,
       "blocked x, y, Z DOFs kept their velocity (0)")

# to_yade writes state back
build()
sim = fracas.Simulation(fracas_yade.from_yade(O))
sim.run(500)
fracas_yade.to_yade(sim, O)
back = np.array([tuple(O.bodies[int(i)].state.pos) for i in sim.ids])
expect(np.array_equal(back, sim.positions), "to_yade: positions written into O.bodies")
expect(abs(O.bodies[piston].state.pos[2] - sim.wall_positions[1]) == 0, "to_yade: wall positions written")

# the Engine: fracas in NewtonIntegrator's slot, on YADE's clock
build()
O.run(300, True)
ref = np.array([tuple(b.state.pos) for b in O.bodies])
build()
fe = fracas_yade.Engine(O)
O.run(300, True)
expect(O.iter == fe.sim.step == 300 and abs(O.time - fe.sim.time) <= 1e-12 * O.time,
       "Engine: 300 YADE iterations = 300 fracas steps of O.dt")
dx = np.abs(np.array([tuple(b.state.pos) for b in O.bodies]) - ref).max() / 0.005
expect(dx < 1e-9, f"Engine: bodies and walls as in YADE (max |dx|/R = {dx:.2e})")

# damage of a concrete simulation is synced to YADE (shape colour, normDmg where it exists)
build()
ids = [b.id for b in O.bodies if type(b.shape).__name__ == "Sphere"]
sc = fracas.Scene()
cm = sc.add_concrete_material(young=30e9, poisson=0.2, density=2400, alpha=3.0, beta=1.0, gamma=1.0,
                              tensileStrength=3e6, cohesion=10e6, frictionAngle=0.5, softening=1.0,
                              residualFrictionAngle=0.5, interactionRange=1.5)
sc.add_spheres(np.array([tuple(O.bodies[i].state.pos) for i in ids]), np.full(len(ids), 0.005), cm,
               ids=np.array(ids, dtype=np.uint64))
csim = fracas.Simulation(sc)
nlinks = csim.num_links[1]
csim.break_links(np.arange(0, nlinks, 2))
fracas_yade.to_yade(csim, O)
dmg = csim.damage
colors = np.array([tuple(O.bodies[i].shape.color) for i in ids])
expect(nlinks > 0 and dmg.max() > 0 and np.allclose(colors[:, 0], dmg) and np.allclose(colors[:, 2], 1 - dmg),
       f"to_yade: damage of {nlinks} links (half broken) shown as colours")

# what fracas cannot represent is a named error
build()
O.bodies.append(utils.box((0, 0, 1), (0.1, 0.1, 0.1)))
try:
    fracas_yade.from_yade(O)
    expect(False, "Box body rejected")
except fracas.SceneError as e:
    expect("shape Box" in str(e) and "body 23" in str(e), f"Box body rejected: {e}")
build()
O.bodies.append(utils.sphere((1, 1, 1), 0.01, material=CohFrictMat()))
try:
    fracas_yade.from_yade(O)
    expect(False, "CohFrictMat rejected")
except fracas.SceneError as e:
    expect("CohFrictMat" in str(e) and "body 23" in str(e), f"CohFrictMat rejected: {e}")



# JCFpm: bonds made by YADE, copied onto the fracas links; mismatches are named errors
def build_jcfpm(poisson=0.25, intr=1.2):
    O.reset()
    m = O.materials.append(JCFpmMat(young=30e9, poisson=poisson, density=2400, tensileStrength=3e6, cohesion=3e9,
                                    frictionAngle=0.5, residualFrictionAngle=0.4))
    rng = np.random.default_rng(3)
    for k in range(27):
        p = 0.0105 * np.array([k % 3, (k // 3) % 3, k // 9]) + rng.uniform(-2e-4, 2e-4, 3)
        O.bodies.append(utils.sphere(tuple(p), 0.005 * (1 + 0.1 * rng.uniform(-1, 1)), material=m))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=intr, label="bo")]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=intr, label="ig")],
                        [Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1)],
                        [Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM()]),
        NewtonIntegrator(damping=0.1, gravity=(0, 0, 0)),
    ]
    O.dt = 1e-8
    O.step()
    bo.aabbEnlargeFactor = ig.interactionDetectionFactor = 1.0  # noqa: F821 (YADE labels)


build_jcfpm()
bonds = {tuple(sorted((i.id1, i.id2))): i.phys for i in O.interactions if i.isReal and i.phys.isCohesive}
sc = fracas_yade.from_yade(O)
sc.dt = None
sim = fracas.Simulation(sc)
nset = fracas_yade.link_constants_from_yade(sim, O)
lk = sim.links()
same = all(
    (lk["kn"][k], lk["ks"][k], lk["tension"][k], lk["cohesion"][k])
    == (bonds[p].kn, bonds[p].ks, bonds[p].FnMax, bonds[p].FsMax)
    for k, p in enumerate(tuple(sorted(map(int, q))) for q in lk["ids"])
)
expect(nset == len(bonds) > 27 and same, f"JCFpm: {nset} bonds' kn, ks, FnMax, FsMax copied onto the fracas links")
try:
    fracas_yade.link_constants_from_yade(fracas.Simulation(fracas_yade.from_yade(O, interaction_range=1.05)), O)
    expect(False, "JCFpm: different link sets rejected")
except fracas_yade.YadeBridgeError as e:
    expect("link sets differ" in str(e) and f"YADE {len(bonds)} cohesive" in str(e) and "only in YADE (e.g. [(" in str(e),
           f"JCFpm: different link sets rejected: {e}")
O.bodies[4].state.pos = O.bodies[4].state.pos + Vector3(1e-6, 0, 0)  # after YADE made its bonds
sim = fracas.Simulation(fracas_yade.from_yade(O, interaction_range=1.2))
try:
    fracas_yade.link_constants_from_yade(sim, O)
    expect(False, "JCFpm: moved bodies rejected")
except fracas_yade.YadeBridgeError as e:
    expect("D_init" in str(e) and "initD" in str(e), f"JCFpm: moved bodies rejected: {e}")
build_jcfpm(poisson=0.0)
try:
    fracas_yade.from_yade(O)
    expect(False, "JCFpm: poisson 0 rejected")
except fracas.SceneError as e:
    expect("poisson (ks/kn) 0.0" in str(e) and "body 0" in str(e), f"JCFpm: poisson 0 rejected: {e}")

print("PASS" if not failures else f"FAIL: {failures}")
sys.exit(1 if failures else 0)
