"""fracas_yade.Engine keeps YADE's clock: a YADE script with its own PyRunner recorders, run by YADE
alone and with the Engine, each in a real `yade -n -x` process (yade_engine_scene.py)."""

import json
import os

import numpy as np
import pytest

from conftest import ROOT, run_yade

SCRIPT = os.path.join(ROOT, "tests", "python", "yade_engine_scene.py")
# Largest position difference per sphere over the 500 iterations, relative to the mean radius:
# measured <= 1.9e-10 (every = 1 and 5; both codes are deterministic, fracas also across thread
# counts), the round-off of differently ordered force sums amplified by the collisions (README:
# 2000 poured spheres ~1e-10 over 500 steps). The Engine appended at the end of O.engines instead
# of in NewtonIntegrator's slot gives the recorders after it the state of one step earlier: 2.2e-2.
TOL = 1e-9


def run(tmp_path, mode, every=1):
    out = tmp_path / f"{mode}{every}.npz"
    r = run_yade(SCRIPT, mode, out, every, timeout=120)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return dict(np.load(out))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("engine")
    return {key: run(tmp, *key) for key in (("yade", 1), ("fracas", 1), ("fracas", 5))}


def same_clock(a, b):
    assert list(a["tag"]) == list(b["tag"])
    assert np.array_equal(a["iter"], b["iter"]) and np.array_equal(a["time"], b["time"])
    assert a["dt"][0] == a["dt"][1] == b["dt"][0] == b["dt"][1]  # O.dt is the user's
    assert a["iters"] == b["iters"] == 500


def worst(a, b, tags):
    m = np.isin(a["tag"], tags)
    return np.abs(a["pos"][m] - b["pos"][m]).max() / a["radius"].mean()


def test_recorders_fire_at_yades_iterations_and_see_its_state(runs):
    y, f = runs["yade", 1], runs["fracas", 1]
    same_clock(y, f)
    iters = {t: list(y["iter"][y["tag"] == t]) for t in ("head", "tail10", "tail25")}
    assert iters == {"head": list(range(0, 500, 7)), "tail10": list(range(10, 500, 10)),
                     "tail25": list(range(25, 500, 25))}
    assert list(f["engines"]) == [
        "PyRunner", "ForceResetter (dead)", "InsertionSortCollider (dead)", "InteractionLoop (dead)",
        "NewtonIntegrator (dead)", "PyRunner", "PyRunner", "PyRunner"]  # the Engine after Newton
    dx = worst(y, f, ["head", "tail10", "tail25"])
    print(f"every=1: worst |dx|/Rmean = {dx:.2e}")
    assert dx <= TOL


def test_every_5_recorders_with_multiple_periods_see_the_current_state(runs):
    y, f1, f5 = runs["yade", 1], runs["fracas", 1], runs["fracas", 5]
    same_clock(y, f5)
    tail = ["tail10", "tail25"]
    dx = worst(y, f5, tail)
    print(f"every=5: worst |dx|/Rmean = {dx:.2e} (tail recorders)")
    assert dx <= TOL
    m = np.isin(f1["tag"], tail)
    assert np.array_equal(f1["pos"][m], f5["pos"][m])  # N steps at once = N single steps
    # the head recorder (before the Engine, period 7) sees the state of the Engine's last run
    assert worst(f1, f5, ["head"]) > 1e3 * TOL


def test_refusals_are_named_and_change_nothing(tmp_path):
    out = tmp_path / "errors.json"
    r = run_yade(SCRIPT, "errors", out, timeout=120)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    got = json.loads(out.read_text())
    expected = {
        "every=0": ("SceneError", "every is 0; expected an integer >= 1"),
        "every=2.5": ("SceneError", "every is 2.5; expected an integer >= 1"),
        "dt keyword": ("SceneError", "the fracas time step is O.dt"),
        "time stepper": ("YadeBridgeError", "GlobalStiffnessTimeStepper, which changes O.dt"),
        "translation": ("YadeBridgeError", "O.engines[7] is TranslationEngine; fracas cannot represent it"),
        "no newton": ("YadeBridgeError", "0 live NewtonIntegrators; expected 1"),
        "dt > dt_crit": ("TimeStepError", "dt/dt_crit = 2.000"),
        "allow_unstable": (None, ""),
        "attached twice": ("YadeBridgeError", "0 live NewtonIntegrators; expected 1"),
        "O.dt changed": ("RuntimeError", "fracas_yade.Engine: O.dt changed from"),  # YADE's PyRunner error
    }
    attached = {"allow_unstable", "attached twice", "O.dt changed"}  # cases with an Engine in O
    assert set(got) == set(expected)
    for case, (kind, text) in expected.items():
        name, message, engines = got[case]
        assert name == kind and text in message, (case, name, message)
        assert any(dead for _, dead in engines) == (case in attached), (case, engines)  # refused: no change
