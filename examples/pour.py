"""Default small scene: ~2000 polydisperse spheres poured into a box under gravity.

    .venv/bin/python examples/pour.py [OUT.fracas] [N]

Writes a fracas scene file (default examples/out/pour.fracas) that `fracas check` and
`fracas run` read. Plain Python and numpy: no YADE needed (see yade_pour.py for the same scene
built and driven from YADE).
"""

import os
import sys

import numpy as np

import fracas

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "out", "pour.fracas")
n = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)

r_mean, fuzz = 0.004, 0.3  # radii 4 mm ± 30 % [m]
box = 0.12  # box side [m]
spacing = 2 * r_mean * (1 + fuzz) * 1.05  # non-overlapping lattice with jitter
per_side = int(box / spacing)
layers = int(np.ceil(n / per_side**2))
rng = np.random.default_rng(42)
ijk = np.array([(i, j, k) for k in range(layers) for j in range(per_side) for i in range(per_side)][:n], dtype=float)
pos = (ijk + 0.5) * spacing + np.array([0.0, 0.0, 0.01])
radius = r_mean * (1 + fuzz * rng.uniform(-1, 1, n))
pos += rng.uniform(-1, 1, (n, 3)) * (spacing / 2 - radius[:, None]) * 0.9

scene = fracas.Scene()
steel_ball = scene.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600, name="granular")
scene.add_spheres(pos, radius, steel_ball, vel=rng.normal(0, 0.5, (n, 3)))
scene.add_wall(0.0, axis=2, sense=1, material=steel_ball)  # floor
for ax in (0, 1):
    scene.add_wall(0.0, axis=ax, sense=1, material=steel_ball)
    scene.add_wall(per_side * spacing, axis=ax, sense=-1, material=steel_ball)
scene.gravity = (0.0, 0.0, -9.81)
scene.damping = 0.2
scene.save(out)
print(f"wrote {out}: {scene}")
