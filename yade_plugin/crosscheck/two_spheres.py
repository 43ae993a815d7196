"""Cross-check: two spheres in an oblique frictional impact with spin, YADE vs fracas.

Run with:  .venv/bin/yade -n -x yade_plugin/crosscheck/two_spheres.py
Builds the scene in YADE, copies it to fracas (fracas_yade.from_yade) before any step, runs
both for the same number of steps and compares positions, velocities and angular velocities
per DE. Pass: max position difference <= 1e-9 of the radius. Exit code 0 on pass, 1 on fail.
"""

import sys

import numpy as np
from yade import (O, FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop, Bo1_Sphere_Aabb,
                  Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                  Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, Vector3)
from yade import utils

import fracas
import fracas_yade

R = 0.01
STEPS = 4000

O.reset()
mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600))
a = O.bodies.append(utils.sphere((0, 0, 0), R, material=mat))
b = O.bodies.append(utils.sphere((0.025, 0.008, 0.003), 0.8 * R, material=mat))
O.bodies[a].state.vel = Vector3(1.0, 0.2, 0.0)
O.bodies[a].state.angVel = Vector3(0.0, 30.0, 80.0)
O.bodies[b].state.vel = Vector3(-0.5, 0.0, 0.1)
O.bodies[b].state.angVel = Vector3(-40.0, 0.0, 10.0)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
]
O.dt = 0.2 * utils.PWaveTimeStep()

scene = fracas_yade.from_yade(O)
sim = fracas.Simulation(scene)
ids = [int(i) for i in sim.ids]  # the YADE body of each fracas row

worst = 0.0
contact_steps = 0
for chunk in range(STEPS // 100):
    O.run(100, True)
    contact_steps += 100 if len([i for i in O.interactions if i.isReal]) else 0
    sim.run(100)
    yp = np.array([tuple(O.bodies[i].state.pos) for i in ids])
    yv = np.array([tuple(O.bodies[i].state.vel) for i in ids])
    yw = np.array([tuple(O.bodies[i].state.angVel) for i in ids])
    dp = np.abs(yp - sim.positions).max() / R
    dv = np.abs(yv - sim.velocities).max()
    dw = np.abs(yw - sim.angular_velocities).max()
    worst = max(worst, dp)
    print(f"step {O.iter:5d}: max |dx|/R = {dp:.3e}  max |dv| = {dv:.3e} m/s  max |dw| = {dw:.3e} rad/s")

spin_change = np.abs(sim.angular_velocities - np.array([{a: [0, 30, 80], b: [-40, 0, 10]}[i] for i in ids])).max()
print(f"two spheres: worst |dx|/R = {worst:.3e} over {STEPS} steps (dt = {O.dt:.3e} s); "
      f"spin changed by {spin_change:.3f} rad/s (friction acted)")
ok = worst <= 1e-9 and spin_change > 1.0
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
