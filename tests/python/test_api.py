"""The Python API: scene building, runs, state arrays, energy, pipeline, files."""

import numpy as np
import pytest

import fracas
from conftest import small_scene


def test_run_returns_float64_state_in_scene_order(scene):
    sim = fracas.Simulation(scene)
    assert sim.dt == pytest.approx(0.5 * sim.dt_crit)
    ids = sim.ids
    sim.run(200)
    for arr in (sim.positions, sim.velocities, sim.angular_velocities, sim.forces, sim.torques):
        assert arr.dtype == np.float64 and arr.shape == (scene.num_spheres, 3)
    assert (sim.ids == ids).all()
    # dt follows dt_crit as contacts form (dt_policy "adapt"), within [0.8, 1]·0.5·dt_crit
    assert sim.step == 200 and sim.time > 0
    assert 0.4 * sim.dt_crit <= sim.dt <= 0.5 * sim.dt_crit
    # and no step ran above 0.5·dt_crit (the checks, and the tripwire at every contact formed)
    assert 0.4 < sim.worst_dt_ratio <= 0.5
    assert np.all(sim.positions[:, 2] < scene.positions[:, 2] + 0.01)  # falls


def test_free_fall_is_exact_leapfrog():
    sc = fracas.Scene()
    m = sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=1000)
    sc.add_spheres(np.array([[0.0, 0.0, 1.0]]), np.array([0.01]), m, vel=np.array([[1.0, 0.0, 0.0]]))
    sc.gravity = (0.0, 0.0, -9.81)
    dt = 1e-4
    sim = fracas.Simulation(sc, dt=dt)
    n = 1000
    sim.run(n)
    # leapfrog: v_n = v0 + n g dt, z_n = z0 + g dt² n(n+1)/2
    assert sim.velocities[0, 2] == pytest.approx(-9.81 * n * dt, rel=1e-12)
    assert sim.positions[0, 2] == pytest.approx(1.0 - 9.81 * dt * dt * n * (n + 1) / 2, rel=1e-12)
    assert sim.positions[0, 0] == pytest.approx(n * dt, rel=1e-12)
    stages = [s["stage"] for s in sim.pipeline()]
    assert stages == ["stability check", "integrate"], "a single sphere can touch nothing: no contact stage"


def test_pipeline_has_contact_stages_and_counters(scene):
    sim = fracas.Simulation(scene)
    sim.run(100)
    p = {s["stage"]: s for s in sim.pipeline()}
    assert list(p) == ["neighbour search", "sphere contacts", "wall contacts", "gather forces", "stability check", "integrate"]
    assert p["integrate"]["calls"] == 100 and p["integrate"]["items"] == 100 * scene.num_spheres
    # the check stage runs every step; its items are the full checks (one scheduled at step 50)
    assert p["stability check"]["calls"] == 100 and p["stability check"]["items"] >= 1
    assert all(s["seconds"] >= 0 for s in p.values())
    assert "total" in sim.pipeline_report()


def test_energy_dict_and_balance(scene):
    sim = fracas.Simulation(scene)
    sim.run(2000)
    e = sim.energy()
    for k in ("kinetic", "kinetic_trans", "kinetic_rot", "elastic", "friction", "damping",
              "gravity_work", "imposed_work", "total", "balance_error"):
        assert isinstance(e[k], float)
    assert e["gravity_work"] > 0 and e["friction"] > 0 and e["kinetic_rot"] > 0
    assert e["total"] == pytest.approx(e["kinetic"] + e["elastic"])


def test_energy_balance_converges_with_dt_when_frictionless():
    """Falling frictionless spheres bouncing on a floor: gravity work = kinetic + elastic + the
    switching energy (the leapfrog's error at contact onset/release, O(dt²): measured 1.8e-2,
    7e-4, 3e-5 at dt/dt_crit = 0.5, 0.1, 0.02), which is booked: the balance closes to
    round-off, and the switching term converges with dt."""
    errors = []
    for ds in (0.4, 0.04):
        base = small_scene()
        sc = fracas.Scene()
        m = sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.0, density=2600)
        sc.add_spheres(base.positions, base.radii, m)
        sc.add_wall(0.0, axis=2, sense=1, material=m)
        sc.gravity = (0.0, 0.0, -9.81)
        sim = fracas.Simulation(sc, dt_safety=ds)
        sim.run(int(0.12 / sim.dt))
        e = sim.energy()
        assert e["friction"] == 0 and e["gravity_work"] > 1e-3
        assert e["balance_error"] < 1e-10, "the balance closes with the switching booked"
        errors.append(abs(e["switching"]) / e["gravity_work"])
    assert errors[1] < 1e-3 and errors[1] < errors[0] / 10, errors


def test_energy_off_is_an_error_not_zeros(scene):
    off = fracas.Simulation(scene, track_energy=False)
    with pytest.raises(fracas.SceneError, match="energy"):
        off.energy()


def test_thread_count_does_not_change_bits():
    sc = small_scene(n=300, seed=3)
    a = fracas.Simulation(sc, threads=1)
    b = fracas.Simulation(sc, threads=2)
    a.run(500)
    b.run(500)
    assert sum(a.num_contacts) > 0
    assert a.positions.tobytes() == b.positions.tobytes()
    assert a.angular_velocities.tobytes() == b.angular_velocities.tobytes()


def test_scene_file_roundtrip(tmp_path, scene):
    p = tmp_path / "s.fracas"
    scene.save(str(p))
    back = fracas.Scene.load(str(p))
    assert back.num_spheres == scene.num_spheres and back.num_walls == scene.num_walls
    assert back.positions.tobytes() == scene.positions.tobytes()
    assert back.materials == scene.materials and back.walls == scene.walls
    assert back.gravity == scene.gravity
    a, b = fracas.Simulation(scene), fracas.Simulation(back)
    a.run(300)
    b.run(300)
    assert a.positions.tobytes() == b.positions.tobytes()


def test_checkpoint_restart_is_bit_identical(tmp_path):
    sc = small_scene(n=200, seed=5)
    ref = fracas.Simulation(sc)
    ref.run(1500)
    part = fracas.Simulation(sc)
    part.run(700)
    ck = tmp_path / "ck.fracas"
    part.save_checkpoint(str(ck))
    resumed = fracas.Simulation.load_checkpoint(str(ck))
    assert resumed.step == 700
    resumed.run(800)
    assert sum(ref.num_contacts) > 0
    for name in ("positions", "velocities", "angular_velocities"):
        assert getattr(ref, name).tobytes() == getattr(resumed, name).tobytes(), name
    assert ref.energy() == resumed.energy()
    assert ref.time == resumed.time


def test_vtk_series(tmp_path, scene):
    sim = fracas.Simulation(scene)
    for _ in range(3):
        sim.run(50)
        sim.write_vtk(str(tmp_path))
    pvd = (tmp_path / "des.pvd").read_text()
    assert pvd.count("<DataSet") == 3
    vtu = sorted(tmp_path.glob("des_*.vtu"))
    assert len(vtu) == 3
    head = vtu[0].read_bytes()[:2000].decode("latin1")
    for name in ("radius", "velocity", "angular_velocity", "id"):
        assert f'Name="{name}"' in head
    assert (tmp_path / "contacts.pvd").exists()


def test_simulation_set_motion_stops_and_reverses_an_imposed_pull():
    """A bar pulled by its blocked end, then held, then pushed back: the imposed motion follows
    Simulation.set_motion, and the bar unloads elastically (slope E)."""
    sc = fracas.Scene()
    s = sc.add_steel_material(young=200e9, poisson=0.3, density=7850, yieldStress=500e6, tangentModulus=2e9,
                              ultimateStress=620e6, ruptureStrain=0.05)
    ids = sc.add_bar([[0.0, 0, 0], [0.1, 0, 0]], 0.01, s)
    sc.set_motion(ids[[0, -1]], blocked="xyzXYZ")
    sc.damping = 0.2
    sim = fracas.Simulation(sc)
    end = ids[-1:]
    a = np.pi * 0.005 ** 2

    def stress():
        return -sim.forces[-1, 0] / a

    sim.set_motion(end, vel=[[0.1, 0.0, 0.0]])
    sim.run(4000)
    x_pull, s_pull = sim.positions[-1, 0], stress()
    sim.set_motion(end, vel=[[0.0, 0.0, 0.0]])
    sim.run(2000)
    assert sim.positions[-1, 0] == x_pull, "held"
    sim.set_motion(end, vel=[[-0.1, 0.0, 0.0]])
    sim.run(1000)
    de = (sim.positions[-1, 0] - x_pull) / 0.1
    assert de < 0 and stress() == pytest.approx(s_pull + 200e9 * de, rel=0.02), "unloads with slope E"
    with pytest.raises(fracas.SceneError, match="ids of id 999"):
        sim.set_motion([999], vel=[[0.0, 0.0, 0.0]])
    with pytest.raises(fracas.SceneError, match="vel of id"):
        sim.set_motion(end, vel=[[np.nan, 0.0, 0.0]])
