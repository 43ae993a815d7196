"""A coupled DE/FE scene from a YADE packing and a gmsh mesh (the bridging domain, issue 17).

A concrete bar of DEs (YADE's randomDensePack, JCFpm concrete, 0.30 × 0.06 × 0.06 m) has its
last 60 mm inside a block of 4-node tetrahedra (gmsh, 0.12 × 0.08 × 0.08 m, h = 20 mm) whose far
face is clamped. Across that overlap the FE weight rises linearly from 0 to 1
(``Scene.add_bridge``), both sides' masses and forces are weighted, and Lagrange multipliers tie
each overlap DE to the velocity of the element it lies in. A steel sphere hits the free end of
the bar at ``--speed`` m/s: the compression wave runs along the DEs and into the tetrahedra.

Prints the energy balance, the kinetic energy that reached the block and the links broken, and writes the DEs and
the elements as one VTK series (``des.pvd``, ``fe_tet4.pvd``: open both in ParaView; the field
``bridging_weight`` shows each side's weight)::

    .venv/bin/yade -n -x examples/bridged_bar.py [--steps 4000] [--speed 5] [--out examples/out/bridged_bar]
"""
import argparse
import pathlib
import sys

import numpy as np
from yade import O, FrictMat, JCFpmMat, pack, utils

import fracas
import fracas.mesh
import fracas.pack
import fracas_yade

p = argparse.ArgumentParser()
p.add_argument("--steps", type=int, default=4000)
p.add_argument("--speed", type=float, default=5.0, help="speed of the steel sphere [m/s]")
p.add_argument("--frames", type=int, default=20, help="VTK frames")
p.add_argument("--out", default="examples/out/bridged_bar")
args = p.parse_args(sys.argv[1:])
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)

R = 0.005      # mean DE radius [m]
OVERLAP = (0.24, 0.30)  # the DEs' end inside the block [m]

# --- YADE: the DE bar and the projectile
O.reset()
concrete = O.materials.append(JCFpmMat(young=30e9, poisson=0.3, frictionAngle=0.5, density=2400.0,
                                       tensileStrength=3e6, cohesion=15e6, label="concrete"))
steel = O.materials.append(FrictMat(young=210e9, poisson=0.3, frictionAngle=0.3, density=7850.0,
                                    label="steel"))
packing = pack.randomDensePack(pack.inAlignedBox((0, 0, 0), (OVERLAP[1], 0.06, 0.06)), radius=R,
                               rRelFuzz=0.2, spheresInCell=300, returnSpherePack=True, seed=1)
pos = np.array([c for c, _ in packing])
# no initial overlaps: a link that breaks becomes a contact without a jump of its force
radius = fracas.pack.remove_overlaps(pos, np.array([r for _, r in packing]))
for c, r in zip(pos, radius):
    O.bodies.append(utils.sphere(tuple(c), r, material=concrete))
# the sphere (radius 10 mm) on the bar's axis, 0.1 mm short of the first DE it will touch
r_ball, axis = 0.01, np.array([0.03, 0.03])
lateral = np.linalg.norm(pos[:, 1:] - axis, axis=1)
reach = lateral < r_ball + radius
x_touch = (pos[reach, 0] - np.sqrt((r_ball + radius[reach]) ** 2 - lateral[reach] ** 2)).min()
ball = O.bodies.append(utils.sphere((x_touch - 1e-4, *axis), r_ball, material=steel))
ball_mass = O.bodies[ball].state.mass
O.bodies[ball].state.vel = (args.speed, 0, 0)

# --- fracas: the DEs from YADE, the block from gmsh, the overlap
scene = fracas_yade.from_yade(O, interaction_range=1.3)
mesh = fracas.mesh.box(out / "block.msh", (0.12, 0.08, 0.08), 0.02, origin=(OVERLAP[0], -0.01, -0.01),
                       name="block")
scene.add_fe_mesh(mesh, {"block": dict(material=dict(density=2400.0, young=30e9, poisson=0.2))})
scene.fix("xmax")
scene.add_bridge("block", (OVERLAP[0], 0.0, 0.0), normal=(1.0, 0.0, 0.0), width=OVERLAP[1] - OVERLAP[0])
scene.gravity = (0.0, 0.0, 0.0)
scene.dt = None  # not YADE's O.dt: half the coupled critical step (DEs, elements, weights)

sim = fracas.Simulation(scene, track_energy=True)
print(f"{scene.num_spheres} DEs, {sim.fe.num_nodes} nodes, {sim.fe.num_elements} tetrahedra; "
      f"dt {sim.dt:.3e} s")
every = max(1, args.steps // args.frames)
for _ in range(args.frames):
    sim.run(every)
    sim.write_vtk(str(out))
e = sim.energy()
fe_p = (sim.fe.masses[:, None] * sim.fe.velocities).sum(0)
kin_fe = 0.5 * (sim.fe.masses[:, None] * sim.fe.velocities**2).sum()
intact, links = sim.de.num_links
print(f"t = {sim.time:.3e} s: balance error {e['balance_error']:.2e} (switching {e['switching']:.2e} J), "
      f"kinetic energy of the block {kin_fe:.3e} J of the sphere's {0.5 * ball_mass * args.speed**2:.3e} J, "
      f"links broken {links - intact} of {links}")
print(f"VTK series in {out}/ (des.pvd, fe_tet4.pvd)")
if not (e["balance_error"] < 1e-6 and kin_fe > 0):
    sys.exit("FAIL: the wave did not reach the block or the energy balance is off")
