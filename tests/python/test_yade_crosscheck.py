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


def test_jcfpm_tension_same_packing_and_bonds(tmp_path):
    """fracas links with JCFpm's per-bond constants against YADE JCFpm, uniaxial tension on one
    packing: E within 2 %, peak within 5 %, the same links (the script's criteria, read back)."""
    import re

    out = check("jcfpm_tension.py", 1500, "--out", tmp_path)
    e = re.search(r"^E: .* difference ([-+0-9.e]+) % \(limit 2 %\)", out, re.M)
    p = re.search(r"^peak: .* difference ([-+0-9.e]+) % \(limit 5 %\)", out, re.M)
    n = re.search(r"^links: fracas (\d+), YADE cohesive interactions (\d+)", out, re.M)
    assert e and p and n, out
    assert abs(float(e.group(1))) <= 2.0
    assert abs(float(p.group(1))) <= 5.0
    assert int(n.group(1)) == int(n.group(2)) > 0
    assert (tmp_path / "jcfpm_tension.png").stat().st_size > 0
    assert (tmp_path / "jcfpm_tension.md").exists()
