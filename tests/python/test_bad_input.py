"""Bad input gives a FracasError naming the field, the id and the value; never a crash."""

import numpy as np
import pytest

import fracas
import fracas.calibrate
import fracas.pack
from conftest import meeting_pair, run_cli, small_scene


def base():
    sc = fracas.Scene()
    sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600)
    return sc


def test_hierarchy():
    assert issubclass(fracas.SceneError, fracas.FracasError) and issubclass(fracas.SceneError, ValueError)
    assert issubclass(fracas.TimeStepError, fracas.SceneError)
    assert issubclass(fracas.FormatError, fracas.FracasError)
    assert issubclass(fracas.NumericError, fracas.FracasError)


@pytest.mark.parametrize("radius, value", [(np.nan, "NaN"), (-0.01, "-0.01"), (0.0, "0")])
def test_bad_radius_names_field_id_value(radius, value):
    sc = base()
    with pytest.raises(fracas.SceneError) as e:
        sc.add_spheres(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], np.array([0.01, radius]), ids=np.array([7, 8]))
    msg = str(e.value)
    assert "radius" in msg and "id 8" in msg and value in msg
    assert sc.num_spheres == 0, "a rejected call adds nothing"


def test_zero_mass_of_free_sphere():
    sc = base()
    with pytest.raises(fracas.SceneError, match=r"sphere.mass of id 0 is 0"):
        sc.add_spheres(np.zeros((1, 3)), np.array([0.01]), mass=np.array([0.0]))
    # a fully blocked sphere may have zero mass (YADE fixed bodies)
    sc.add_spheres(np.zeros((1, 3)), np.array([0.01]), mass=np.array([0.0]), blocked="xyzXYZ")


def test_unknown_material():
    sc = base()
    with pytest.raises(fracas.SceneError, match=r"material.*3"):
        sc.add_spheres(np.zeros((1, 3)), np.array([0.01]), 3)
    with pytest.raises(fracas.SceneError, match=r"wall.material"):
        sc.add_wall(0.0, axis=2, material=5)


def test_bad_material_values():
    sc = fracas.Scene()
    with pytest.raises(fracas.SceneError, match=r"material.young of id 0 is -1"):
        sc.add_material(young=-1.0, poisson=0.3, frictionAngle=0.5, density=2600)
    with pytest.raises(fracas.SceneError, match=r"friction_angle"):
        sc.add_material(young=1e7, poisson=0.3, frictionAngle=2.0, density=2600)


@pytest.mark.parametrize(
    "pos, radius, field",
    [
        (np.zeros((3, 2)), np.ones(3), "pos shape"),
        (np.zeros((3, 3), np.float32), np.ones(3), "pos dtype"),
        (np.zeros((3, 3)), np.ones(4), "radius shape"),
        (np.zeros((3, 3)), np.ones(3, np.complex128), "radius dtype"),
        (np.array([["a", "b", "c"]]), np.ones(1), "pos dtype"),
    ],
)
def test_wrong_shapes_and_dtypes(pos, radius, field):
    sc = base()
    with pytest.raises(fracas.SceneError, match=field):
        sc.add_spheres(pos, radius)


def test_wrong_shape_of_optional_arrays():
    sc = base()
    with pytest.raises(fracas.SceneError, match="vel shape"):
        sc.add_spheres(np.zeros((2, 3)) + [[0, 0, 0], [1, 0, 0]], np.full(2, 0.01), vel=np.zeros((3, 3)))
    with pytest.raises(fracas.SceneError, match="blocked"):
        sc.add_spheres(np.zeros((1, 3)), np.full(1, 0.01), blocked="xq")
    with pytest.raises(fracas.SceneError, match="ids"):
        sc.add_spheres(np.zeros((1, 3)), np.full(1, 0.01), ids=np.array([-1]))


def test_duplicate_ids():
    sc = base()
    sc.add_spheres(np.zeros((1, 3)), np.full(1, 0.01), ids=np.array([4]))
    with pytest.raises(fracas.SceneError, match="body id of id 4"):
        sc.add_spheres(np.ones((1, 3)), np.full(1, 0.01), ids=np.array([4]))


def test_dt_above_critical_is_refused_unless_allowed(scene):
    dt_crit = fracas.Simulation(scene).dt_crit
    with pytest.raises(fracas.TimeStepError, match="dt/dt_crit = 2.000"):
        fracas.Simulation(scene, dt=2 * dt_crit)
    sim = fracas.Simulation(scene, dt=2 * dt_crit, allow_unstable=True)
    assert sim.dt == 2 * dt_crit
    with pytest.raises(fracas.SceneError, match="dt"):
        fracas.Simulation(scene, dt=-1.0)


def meeting_spheres():
    """Two DEs that meet centre on centre at step 16 (conftest.meeting_pair)."""
    sc = base()
    sc.dt = 2.0**-11
    meeting_pair(sc, sc.dt)
    return sc


def test_non_finite_values_stop_the_run_with_where_and_when():
    sim2 = fracas.Simulation(meeting_spheres())
    with pytest.raises(fracas.NumericError) as e:
        sim2.run(100)
    msg = str(e.value)
    assert "numerical blow-up at step 16" in msg and "DE id 41" in msg and "NaN" in msg, msg
    assert sim2.step == 16 and sim2.positions.shape == (2, 3)  # state stays readable


def test_corrupt_and_truncated_files(tmp_path, scene):
    good = tmp_path / "good.fracas"
    scene.save(str(good))
    data = good.read_bytes()
    cases = {
        "truncated": data[: len(data) - 100],
        "short": data[:10],
        "magic": b"XXXXXXXX" + data[8:],
        "flipped": data[:-50] + bytes([data[-50] ^ 0xFF]) + data[-49:],
        "version": data[:8] + (7).to_bytes(4, "little") + data[12:],
    }
    expect = {"truncated": "truncated", "short": "truncated", "magic": "magic", "flipped": "checksum",
              "version": "version 7"}
    for name, blob in cases.items():
        p = tmp_path / f"{name}.fracas"
        p.write_bytes(blob)
        with pytest.raises(fracas.FormatError, match=expect[name]):
            fracas.Scene.load(str(p))
        r = run_cli("check", p)
        assert r.returncode == 1, name
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("fracas: error:") and expect[name] in lines[0], r.stderr
    with pytest.raises(fracas.FracasIOError):
        fracas.Scene.load(str(tmp_path / "missing.fracas"))
    with pytest.raises(fracas.FormatError, match="not a checkpoint"):
        fracas.Simulation.load_checkpoint(str(good))


def linked_block(**sim_kwargs):
    """27 concrete DEs on a lattice, linked to their neighbours."""
    sc = fracas.Scene()
    m = sc.add_concrete_material(**fracas.calibrate.default_params(softening=0.0))
    g = np.arange(3) * 0.0101
    pos = np.array([(x, y, z) for x in g for y in g for z in g])
    sc.add_spheres(pos, np.full(len(pos), 0.005), m)
    return fracas.Simulation(sc, **sim_kwargs)


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("kn", np.nan, r"link kn\[5\] is NaN; expected a finite value > 0"),
        ("kn", 0.0, r"link kn\[5\] is 0; expected a finite value > 0"),
        ("ks", -1.0, r"link ks\[5\] is -1; expected a finite value >= 0"),
        ("tension", np.inf, r"link tension\[5\] is inf"),
        ("cohesion", -2.5, r"link cohesion\[5\] is -2.5"),
    ],
)
def test_set_link_constants_names_field_index_value(field, value, match):
    sim = linked_block()
    before = sim.links()
    v = before[field].copy()
    v[5] = value
    with pytest.raises(fracas.SceneError, match=match):
        sim.set_link_constants(**{field: v})
    after = sim.links()
    for k in ("kn", "ks", "tension", "cohesion"):
        assert np.array_equal(after[k], before[k]), "a refused call changes nothing"


def test_set_link_constants_shape_dtype_step_and_dt():
    sim = linked_block()
    m = sim.num_links[1]
    assert m > 0
    with pytest.raises(fracas.SceneError, match=rf"link kn shape is \[{m + 1}\]; expected shape \({m},\)"):
        sim.set_link_constants(kn=np.ones(m + 1))
    with pytest.raises(fracas.SceneError, match="link ks dtype is float32"):
        sim.set_link_constants(ks=np.ones(m, np.float32))
    # stiffer links: the automatic dt follows dt_crit, a given dt above it is refused
    kn = 4.0 * sim.links()["kn"]
    ratio = sim.dt / sim.dt_crit
    sim.set_link_constants(kn=kn)
    assert np.array_equal(sim.links()["kn"], kn)
    assert abs(sim.dt / sim.dt_crit - ratio) < 1e-12
    fixed = linked_block(dt=0.9 * linked_block().dt_crit)
    with pytest.raises(fracas.TimeStepError, match="exceeds the critical time step"):
        fixed.set_link_constants(kn=kn)
    assert not np.array_equal(fixed.links()["kn"], kn)
    sim.run(1)
    with pytest.raises(fracas.SceneError, match="link tension is set at step 1; expected link constants set before the first step"):
        sim.set_link_constants(tension=np.ones(m))


STEEL = dict(young=200e9, poisson=0.3, density=7850, yieldStress=500e6, tangentModulus=2e9, ultimateStress=620e6,
             ruptureStrain=0.05)


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(yieldStress=700e6), r"steel.ultimate_stress of id 0 is 620000000.*>= yield_stress"),
        (dict(tangentModulus=300e9), r"steel.tangent_modulus"),
        (dict(ruptureStrain=-0.1), r"steel.rupture_strain of id 0 is -0.1"),
        (dict(poisson=0.6), r"steel.poisson"),
    ],
)
def test_bad_steel_is_named(change, match):
    with pytest.raises(fracas.SceneError, match=match):
        fracas.Scene().add_steel_material(**{**STEEL, **change})


def test_bad_bars_and_interfaces_are_named():
    sc = fracas.Scene()
    c = sc.add_concrete_material(**fracas.calibrate.default_params())
    s = sc.add_steel_material(**STEEL)
    with pytest.raises(fracas.SceneError, match=r"bar.material .*steel material"):
        sc.add_bar([[0, 0, 0], [0.1, 0, 0]], 0.01, c)
    with pytest.raises(fracas.SceneError, match=r"may not fall below the DE diameter"):
        sc.add_bar([[0, 0, 0], [0.005, 0, 0]], 0.01, s)
    ids = sc.add_bar([[0, 0, 0], [0.1, 0, 0]], 0.01, s)
    assert len(ids) == 11 and sc.beams.shape == (10, 2)
    with pytest.raises(fracas.SceneError, match=r"bars of id .* overlapping steel DE"):
        sc.add_bar([[0.05, -0.05, 0.004], [0.05, 0.05, 0.004]], 0.01, s)
    assert sc.num_spheres == 11 and sc.beams.shape == (10, 2), "a refused bar adds nothing"
    law = fracas.interface_defaults(40e6, 0.012)
    with pytest.raises(fracas.SceneError, match=r"interface.concrete"):
        sc.add_interface(s, s, **law)
    with pytest.raises(fracas.SceneError, match=r"interface.peak_stress"):
        sc.add_interface(s, c, **{**law, "peakStress": 0.5 * law["stickStress"]})
    with pytest.raises(fracas.SceneError, match=r"interface.range"):
        sc.add_interface(s, c, **{**law, "range": 0.5})
    assert sc.add_interface(s, c, **law) == 0
    with pytest.raises(fracas.SceneError, match=r"one law per pair of materials"):
        sc.add_interface(s, c, **law)
    with pytest.raises(fracas.SceneError, match=r"bar diameter > 4 mm"):
        fracas.interface_defaults(40e6, 0.003)


def block_with_bar():
    """A concrete block (fracas.pack.dense_box, 4 mm DEs) crossed along x by a 10 mm bar with
    its interface law, the concrete DEs the bar overlaps still there."""
    pos, rad = fracas.pack.dense_box(0.04, 0.004, 0.2, seed=2)
    sc = fracas.Scene()
    c = sc.add_concrete_material(**fracas.calibrate.default_params())
    sc.add_spheres(pos, rad, c)
    s = sc.add_steel_material(**STEEL)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    mid = 0.5 * (lo + hi)
    sc.add_bar([[lo[0] - 0.01, mid[1], mid[2]], [hi[0] + 0.01, mid[1], mid[2]]], 0.01, s, first_id=10_000)
    sc.add_interface(s, c, **{**fracas.interface_defaults(40e6, 0.01), "range": 2.0})
    return sc


def test_bar_through_concrete_is_refused_until_the_concrete_is_removed(tmp_path):
    import re

    sc = block_with_bar()
    with pytest.raises(fracas.SceneError) as e:
        sc.validate()
    msg = str(e.value)
    print(msg)
    m = re.search(r"steel-concrete overlap of id (\d+) is concrete DE id (\d+) overlapping it by \S+ m "
                  r"\((\S+) of the smaller radius\); (\d+) steel-concrete pair\(s\) overlap in all", msg)
    assert m and int(m.group(1)) >= 10_000 and int(m.group(2)) < 10_000 and float(m.group(3)) > 0, msg
    assert "Scene.remove_concrete_near_steel()" in msg
    with pytest.raises(fracas.SceneError, match="steel-concrete overlap"):
        fracas.Simulation(sc)
    # a scene file keeps it; fracas check names it in one line
    p = tmp_path / "bar.fracas"
    sc.save(str(p))
    r = run_cli("check", p)
    assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
    assert "steel-concrete overlap" in r.stderr and "remove_concrete_near_steel" in r.stderr, r.stderr
    # the named call removes them: the scene builds and stays at rest
    n = sc.num_spheres
    removed = sc.remove_concrete_near_steel()
    assert int(m.group(4)) >= len(removed) > 0 and sc.num_spheres == n - len(removed)
    assert np.all(removed < 10_000) and not np.isin(removed, sc.ids).any()
    assert np.all(sc.ids[sc.beams] >= 10_000)
    sc.validate()
    sim = fracas.Simulation(sc)
    assert len(sim.interfaces()["area"]) > 0, "the bar is bonded to the concrete left around it"
    sim.run(100)
    vmax = np.linalg.norm(sim.velocities, axis=1).max()
    assert vmax < 1.0, f"fastest DE after 100 steps: {vmax} m/s"


def test_coincident_centres_and_large_overlaps_are_named():
    sc = base()
    sc.add_spheres(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), np.array([0.005, 0.004]), ids=np.array([41, 42]))
    with pytest.raises(fracas.SceneError, match="coincident centres of id 41 is DE ids 41 and 42 have coincident centres"):
        sc.validate()
    with pytest.raises(fracas.SceneError, match="coincident centres"):
        fracas.Simulation(sc)
    sc = base()
    sc.add_spheres(np.array([[0.0, 0.0, 0.0], [0.006, 0.0, 0.0]]), np.array([0.005, 0.004]), ids=np.array([41, 42]))
    with pytest.raises(fracas.SceneError,
                       match=r"initial overlap of id 41 is 3.000e-3 m with DE id 42 \(0.750 of the smaller radius\)"):
        fracas.Simulation(sc)
    assert sc.max_overlap == 0.25
    sc.max_overlap = 0.8
    fracas.Simulation(sc)


@pytest.mark.parametrize("bad", [0.0, -0.1, np.nan])
def test_max_overlap_must_be_positive(bad):
    sc = base()
    with pytest.raises(fracas.SceneError, match="max_overlap is"):
        sc.max_overlap = bad
    assert sc.max_overlap == 0.25, "a refused value is not set"
