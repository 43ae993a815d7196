"""Cross-check: polydisperse spheres poured onto a wall under gravity, YADE vs fracas.

Run with:  .venv/bin/yade -n -x yade_plugin/crosscheck/pour.py [N_SPHERES [STEPS]]
A cloud (yade.pack.SpherePack.makeCloud, radii 4 mm ± 30 %, random velocities ~1 m/s and spins)
above a floor wall and
inside four side walls, FrictMat, gravity, YADE's default damping 0.2; both codes start from
the same O.bodies and run STEPS steps (default 500). Prints the largest position difference per
DE, relative to the mean radius, every 50 steps (the divergence versus step count: round-off of
the force sums, which YADE orders differently, amplified by the collisions). Pass: <= 1e-6.
"""

import sys

import numpy as np
from yade import (O, FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop, Bo1_Sphere_Aabb,
                  Bo1_Wall_Aabb, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator,
                  Vector3, pack, utils)

import fracas
import fracas_yade

N = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
STEPS = int(sys.argv[2]) if len(sys.argv) > 2 else 500
RMEAN = 0.004

O.reset()
mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600))
side = 0.12
sp = pack.SpherePack()
sp.makeCloud((0, 0, 0.002), (side, side, 0.13), rMean=RMEAN, rRelFuzz=0.3, num=N, seed=1)
sp.toSimulation(material=mat)
for ax, pos, sense in ((2, 0.0, 1), (0, 0.0, 1), (0, side, -1), (1, 0.0, 1), (1, side, -1)):
    O.bodies.append(utils.wall(pos, axis=ax, sense=sense, material=mat))
rng = np.random.default_rng(2)
for b in O.bodies:
    if isinstance(b.shape, utils.Sphere):
        b.state.vel = Vector3(*rng.normal(0, 1.0, 3))
        b.state.angVel = Vector3(*rng.normal(0, 20, 3))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=0.2, gravity=(0, 0, -9.81)),
]
O.dt = 0.5 * utils.PWaveTimeStep()
nsph = sum(1 for b in O.bodies if isinstance(b.shape, utils.Sphere))

sim = fracas.Simulation(fracas_yade.from_yade(O))
ids = [int(i) for i in sim.ids]  # the YADE body of each fracas row
rmean = float(np.mean(sim.radii))
print(f"{nsph} spheres, {len(O.bodies) - nsph} walls, dt = {O.dt:.3e} s (fracas dt/dt_crit = {sim.dt / sim.dt_crit:.3f})")
print(" step   max|dx|/Rmean   max|dv| [m/s]   contacts yade / fracas")
worst = 0.0
for k in range(STEPS // 50):
    O.run(50, True)
    sim.run(50)
    yp = np.array([tuple(O.bodies[i].state.pos) for i in ids])
    yv = np.array([tuple(O.bodies[i].state.vel) for i in ids])
    dx = np.abs(yp - sim.positions).max() / rmean
    dv = np.abs(yv - sim.velocities).max()
    worst = max(worst, dx)
    ny = sum(1 for i in O.interactions if i.isReal)
    print(f"{O.iter:5d}   {dx:13.3e}   {dv:13.3e}   {ny:6d} / {sum(sim.num_contacts):6d}")
print(f"pour: {nsph} spheres, {STEPS} steps, worst max|dx|/Rmean = {worst:.3e}")
ok = worst <= 1e-6
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
