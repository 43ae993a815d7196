"""Imports the fracas wheel in a plain CPython (no YADE) and runs a small scene.
Run by tests/run_all.sh in a fresh venv; exits non-zero on failure."""

import sys

import numpy as np

import fracas

sc = fracas.Scene()
m = sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600)
sc.add_spheres(np.array([[0.0, 0.0, 0.01], [0.0, 0.0, 0.03]]), np.array([0.005, 0.005]), m)
sc.add_wall(0.0, axis=2, sense=1, material=m)
sc.gravity = (0.0, 0.0, -9.81)
sc.damping = 0.5
sim = fracas.Simulation(sc)
sim.run(20000)
z = sim.positions[:, 2]
ok = abs(z[0] - 0.005) < 1e-4 and abs(z[1] - 0.015) < 2e-4
print(f"plain CPython {sys.version.split()[0]}: fracas {fracas.__version__}, resting heights {z}, {'ok' if ok else 'FAIL'}")
sys.exit(0 if ok else 1)
