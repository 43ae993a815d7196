"""YADE cross-checks and the YADE bridge, each run in a real `yade -n -x` process."""

import os

import pytest

from conftest import ROOT, run_yade

CROSS = os.path.join(ROOT, "yade_plugin", "crosscheck")


def check(script, *args):
    r = run_yade(os.path.join(CROSS, script), *args)
    print(r.stdout[-3000:])
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "PASS" in r.stdout
    return r.stdout


def test_two_spheres_oblique_impact_with_spin():
    out = check("two_spheres.py")
    assert "spin changed" in out


def test_pour_2000_spheres_500_steps():
    out = check("pour.py", 2000, 500)
    assert "2000 spheres, 500 steps" in out


def test_bridge_roundtrip_and_driver():
    check("bridge.py")
