"""The fracas binary: check and run on scene files written from Python."""

import numpy as np

import fracas
from conftest import run_cli, small_scene


def test_check_prints_pipeline_and_dt_ratio(tmp_path):
    p = tmp_path / "s.fracas"
    small_scene(n=30).save(str(p))
    r = run_cli("check", p)
    assert r.returncode == 0, r.stderr
    assert "dt/dt_crit = 0.5000" in r.stdout
    assert "pipeline: neighbour search -> sphere contacts -> wall contacts -> gather forces -> stability check -> integrate" in r.stdout


def test_check_of_contactless_scene_has_no_contact_stage(tmp_path):
    sc = fracas.Scene()
    m = sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600)
    sc.add_spheres(np.zeros((1, 3)), np.array([0.01]), m)
    sc.dt = 1e-4
    p = tmp_path / "one.fracas"
    sc.save(str(p))
    r = run_cli("check", p)
    assert r.returncode == 0, r.stderr
    assert "pipeline: stability check -> integrate" in r.stdout and "contacts" not in r.stdout.split("pipeline:")[1]


def test_run_writes_vtk_energy_and_checkpoint_and_matches_python(tmp_path):
    sc = small_scene(n=64, seed=2)
    p = tmp_path / "s.fracas"
    sc.save(str(p))
    out = tmp_path / "out"
    r = run_cli("run", p, "--steps", 400, "--vtk-every", 100, "--out", out, "--threads", 2)
    assert r.returncode == 0, r.stderr
    assert "us per DE-step" in r.stdout and "integrate" in r.stdout
    assert "\r" not in r.stderr, "no progress bar when stderr is not a terminal"
    assert (out / "des.pvd").read_text().count("<DataSet") == 5
    assert len((out / "energy.csv").read_text().splitlines()) == 1 + 4
    final = fracas.Simulation.load_checkpoint(str(out / "final.fracas"))
    py = fracas.Simulation(fracas.Scene.load(str(p)))
    py.run(400)
    assert final.step == 400
    assert final.positions.tobytes() == py.positions.tobytes()


def test_restart_continues_bit_identically(tmp_path):
    p = tmp_path / "s.fracas"
    small_scene(n=64, seed=4).save(str(p))
    a, b = tmp_path / "a", tmp_path / "b"
    assert run_cli("run", p, "--steps", 600, "--out", a).returncode == 0
    assert run_cli("run", p, "--steps", 300, "--out", b, "--checkpoint-every", 300).returncode == 0
    ck = b / "checkpoint_000000300.fracas"
    r = run_cli("run", "--restart", ck, "--steps", 300, "--out", tmp_path / "c")
    assert r.returncode == 0, r.stderr
    x = fracas.Simulation.load_checkpoint(str(a / "final.fracas")).positions
    y = fracas.Simulation.load_checkpoint(str(tmp_path / "c" / "final.fracas")).positions
    assert x.tobytes() == y.tobytes()


def test_usage_and_run_errors_are_one_line(tmp_path):
    r = run_cli("run")
    assert r.returncode == 2 and r.stderr.startswith("fracas: error:")
    r = run_cli("bogus")
    assert r.returncode == 2
    sc = small_scene(n=30)
    p = tmp_path / "s.fracas"
    sc.save(str(p))
    r = run_cli("check", p, "--dt", 1.0)
    assert r.returncode == 1
    assert r.stderr.count("\n") == 1 and "exceeds the critical time step" in r.stderr
    from test_bad_input import meeting_spheres

    q = tmp_path / "nan.fracas"
    meeting_spheres().save(str(q))
    r = run_cli("run", q, "--steps", 100, "--out", tmp_path / "o")
    assert r.returncode == 1 and "numerical blow-up" in r.stderr.splitlines()[-1]
    assert (tmp_path / "o" / "des.pvd").exists(), "output written before the failure stays"


def test_stability_suite_command_prints_its_table_and_passes(tmp_path):
    out = tmp_path / "table.md"
    # one case, the one the command runs under MPI (the whole suite runs in the Rust tests,
    # tests/stability.rs)
    r = run_cli("stability", "--small", "--only", "on 2 ranks", "--out", out)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = [line for line in r.stdout.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert len(rows) == 1 and all("| pass |" in row for row in rows), r.stdout
    assert out.read_text() in r.stdout + "\n"
    assert "the 200 m/s impact on 2 ranks" in rows[-1] and "| yes |" in rows[-1]


def test_energy_csv_books_the_switching_and_closes_to_round_off(tmp_path):
    p = tmp_path / "s.fracas"
    small_scene(n=64, seed=2).save(str(p))
    out = tmp_path / "out"
    r = run_cli("run", p, "--steps", 400, "--vtk-every", 100, "--out", out)
    assert r.returncode == 0, r.stderr
    lines = (out / "energy.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[-4:] == ["pair_work_J", "switching_J", "balance_error_J", "balance_error_rel"]
    last = dict(zip(head, map(float, lines[-1].split(","))))
    assert last["balance_error_rel"] < 1e-12 and last["switching_J"] != 0.0
    assert "contact switching" in r.stdout
