import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import fracas

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FRACAS_BIN = os.path.join(ROOT, "target", "release", "fracas")
YADE = os.path.join(ROOT, ".venv", "bin", "yade")


def small_scene(n=50, seed=0, walls=True, gravity=(0.0, 0.0, -9.81)):
    """n non-overlapping spheres on a jittered lattice above a floor."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(n ** (1 / 3)))
    ijk = np.array([(i, j, k) for k in range(side) for j in range(side) for i in range(side)][:n], float)
    pos = ijk * 0.011 + 0.006 + rng.uniform(-5e-4, 5e-4, (n, 3))
    sc = fracas.Scene()
    m = sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600)
    sc.add_spheres(pos, np.full(n, 0.005), m, vel=rng.normal(0, 0.3, (n, 3)))
    if walls:
        sc.add_wall(0.0, axis=2, sense=1, material=m)
    sc.gravity = gravity
    return sc


def meeting_pair(sc, dt, centre=(0.0, 0.0, 0.0), ids=(41, 42), steps=16):
    """Adds two DEs that meet centre on centre at ``centre`` after ``steps`` steps of ``dt``
    (powers of two, and ``centre`` a round number: the motion is exact in floating point), of
    a material too soft to slow them (young 1e-150 Pa): the step they meet, their contact
    normal is 0/0, a NaN. (Coincident centres at set-up are refused by Scene.validate.)"""
    m = sc.add_material(young=1e-150, poisson=0.3, frictionAngle=0.5, density=2600)
    a = 2.0**-8
    v = a / (steps * dt)
    c = np.asarray(centre, float)
    sc.add_spheres(np.array([c - (a, 0, 0), c + (a, 0, 0)]), np.full(2, a / 4), m,
                   vel=np.array([[v, 0, 0], [-v, 0, 0]]), ids=np.array(ids))


@pytest.fixture
def scene():
    return small_scene()


def run_cli(*args, check=False):
    assert os.path.exists(FRACAS_BIN), "build the binary first: bash .ci/setup.sh"
    return subprocess.run([FRACAS_BIN, *map(str, args)], capture_output=True, text=True, check=check)


def run_yade(script, *args, timeout=600):
    if not os.path.exists(YADE):
        if os.environ.get("CI"):
            pytest.fail("YADE is required in CI: bash .ci/setup.sh installs it")
        pytest.skip("YADE not installed (bash .ci/setup.sh)")
    return subprocess.run([YADE, "-n", "-x", script, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)
