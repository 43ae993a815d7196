"""`mpirun -np N fracas run`: the cohesive block hit at 200 m/s gives the serial run's state bit
for bit on 2, 3 and 4 ranks (oversubscribed here), a checkpoint written on 2 ranks resumes on 3,
and a failure on one rank stops every rank with one message and exit status 1, without a hang."""

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import fracas
from conftest import FRACAS_BIN, meeting_pair, run_cli

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(MPIRUN is None, reason="mpirun (openmpi-bin) not installed")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1")


def impact_scene(cells=6, v=200.0, r0=0.005, seed=4242):
    """FCC block of 4·cells³ concrete DEs, a steel projectile of radius 3·r0 just above it."""
    sc = fracas.Scene()
    m = sc.add_concrete_material(young=30e9, poisson=0.2, density=2400, alpha=3.0, beta=1.0, gamma=1.0,
                                 tensileStrength=3e6, cohesion=10e6, frictionAngle=0.5, softening=1.0,
                                 residualFrictionAngle=0.5, interactionRange=1.3)
    steel = sc.add_material(young=200e9, poisson=0.25, frictionAngle=0.5, density=7800)
    a = 2.42 * r0 * np.sqrt(2)
    rng = np.random.default_rng(seed)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    ijk = np.array([[i, j, k] for i in range(cells) for j in range(cells) for k in range(cells)], float)
    pos = ((ijk[:, None, :] + basis[None]) * a).reshape(-1, 3) + 0.005 * r0 * rng.uniform(-1, 1, (len(ijk) * 4, 3))
    r = r0 * rng.uniform(0.8, 1.2, len(pos))
    sc.add_spheres(pos, r, m)
    c = 0.5 * (cells - 0.5) * a
    sc.add_spheres(np.array([[c, c, (pos[:, 2] + r).max() + 3.5 * r0]]), np.array([3 * r0]), steel,
                   vel=np.array([[0.0, 0.0, -v]]))
    return sc


def mpirun(np_, *args, timeout=300):
    return subprocess.run([MPIRUN, "-np", str(np_), FRACAS_BIN, *map(str, args)], capture_output=True, text=True,
                          env=ENV, timeout=timeout)


def state(path):
    s = fracas.Simulation.load_checkpoint(str(path))
    return s, [a.view(np.uint64) for a in (s.positions, s.velocities, s.angular_velocities)]


def test_impact_bit_identical_on_1_to_4_ranks_and_restart_on_another_count(tmp_path):
    scene = tmp_path / "impact.fracas"
    impact_scene().save(str(scene))
    steps = 600
    r = run_cli("run", scene, "--steps", steps, "--out", tmp_path / "np1")
    assert r.returncode == 0, r.stderr
    ref, ref_bits = state(tmp_path / "np1" / "final.fracas")
    broken = ref.num_links[1] - ref.num_links[0]
    assert broken > 100, f"the impact breaks links: {broken}"
    for np_ in (2, 3, 4):
        out = tmp_path / f"np{np_}"
        r = mpirun(np_, "run", scene, "--steps", steps, "--out", out)
        assert r.returncode == 0, r.stdout + r.stderr
        s, bits = state(out / "final.fracas")
        for name, a, b in zip(("positions", "velocities", "angular velocities"), bits, ref_bits):
            assert np.array_equal(a, b), f"np {np_}: {name} differ from the serial run"
        assert s.num_links == ref.num_links and np.array_equal(s.damage, ref.damage), f"np {np_}: broken links"
        assert all(np.array_equal(s.cracks()[k], ref.cracks()[k]) for k in ref.cracks()), f"np {np_}: crack log"
        # VTK: one piece per rank, the pieces together hold every DE once
        pvtu = out / f"des_{steps:09d}.pvtu"
        pieces = re.findall(r'Source="([^"]+)"', pvtu.read_text())
        assert len(pieces) == np_, pvtu.read_text()
        points = sum(int(re.search(rb'NumberOfPoints="(\d+)"', (out / f).read_bytes()[:1000]).group(1)) for f in pieces)
        assert points == len(ref.positions), f"np {np_}: {points} points in the pieces"
        assert f'file="des_{steps:09d}.pvtu"' in (out / "des.pvd").read_text()
        # energies: the ranks' accounts add up to the serial run's (round-off apart)
        e_ref = np.loadtxt(tmp_path / "np1" / "energy.csv", delimiter=",", skiprows=1)[-1]
        e = np.loadtxt(out / "energy.csv", delimiter=",", skiprows=1)[-1]
        assert np.allclose(e[:-1], e_ref[:-1], rtol=1e-12, atol=1e-12 * np.abs(e_ref[2:6]).sum()), (e, e_ref)
        table = [line for line in r.stdout.splitlines() if line.strip()[:1].isdigit()]
        assert len(table) == np_, f"one row per rank in the run's table:\n{r.stdout}"
        print(f"np {np_}: bit-identical to serial after {steps} steps ({broken} links broken)\n" + "\n".join(table))
    # rayon threads inside the ranks
    r = mpirun(2, "run", scene, "--steps", steps, "--out", tmp_path / "np2t2", "--threads", 2)
    assert r.returncode == 0, r.stderr
    _, bits = state(tmp_path / "np2t2" / "final.fracas")
    assert all(np.array_equal(a, b) for a, b in zip(bits, ref_bits)), "2 ranks × 2 threads differ from serial"
    # a checkpoint written on 2 ranks, resumed on 3
    r = mpirun(2, "run", scene, "--steps", steps // 2, "--out", tmp_path / "half")
    assert r.returncode == 0, r.stderr
    r = mpirun(3, "run", "--restart", tmp_path / "half" / "final.fracas", "--steps", steps - steps // 2,
               "--out", tmp_path / "resumed")
    assert r.returncode == 0, r.stdout + r.stderr
    _, bits = state(tmp_path / "resumed" / "final.fracas")
    assert all(np.array_equal(a, b) for a, b in zip(bits, ref_bits)), "np 2 → checkpoint → np 3 differs from serial"


def test_failure_on_one_rank_stops_every_rank_with_one_message(tmp_path):
    sc = impact_scene(cells=4)
    # two DEs meeting centre on centre far from the block, at step 16: their contact normal is
    # 0/0, a NaN on the one rank that owns them
    sc.dt = 2.0 ** np.floor(np.log2(0.5 * fracas.Simulation(sc).dt_crit))
    meeting_pair(sc, sc.dt, centre=(1.0, 1.0, 1.0), ids=(10_000, 10_001))
    scene = tmp_path / "bad.fracas"
    sc.save(str(scene))
    r = mpirun(3, "run", scene, "--steps", 50, "--out", tmp_path / "out", timeout=120)
    # (mpirun relays the ranks' stderr and adds its own notice: look for our line anywhere)
    assert r.returncode != 0
    assert r.stderr.count("fracas: error:") == 1, r.stderr
    errors = re.findall(r"fracas: error: rank \d+: numerical blow-up at step \d+[^\n]*", r.stderr)
    assert len(errors) == 1, r.stderr
    assert (tmp_path / "out" / "failed_state.fracas").exists() or "could not be gathered" in r.stderr
    print(errors[0])


def reinforced_scene(cells=6, r0=0.005):
    """The impact block with two bars of diameter 2·r0 near its bottom (the concrete DEs they
    overlap removed) and the fib MC2010 interface of a C40, hit at 200 m/s."""
    plain = impact_scene(cells, r0=r0)
    pos, r = plain.positions, plain.radii
    conc, proj = slice(0, len(r) - 1), len(r) - 1
    d = 2 * r0
    lo, hi = pos[conc, 0].min(), pos[conc, 0].max()
    axes = [(lo + f * (hi - lo), lo + 0.2 * (hi - lo)) for f in (0.3, 0.7)]
    keep = np.ones(len(r) - 1, bool)
    for y, z in axes:
        keep &= np.hypot(pos[conc, 1] - y, pos[conc, 2] - z) >= 0.5 * d + r[conc]
    sc = fracas.Scene()
    m = sc.add_concrete_material(**{k: v for k, v in plain.materials[0].items() if k not in ("kind", "name")})
    p = sc.add_material(young=200e9, poisson=0.25, frictionAngle=0.5, density=7800)
    s = sc.add_steel_material(young=200e9, poisson=0.3, density=7850, yieldStress=500e6, tangentModulus=2e9,
                              ultimateStress=620e6, ruptureStrain=0.05)
    sc.add_spheres(pos[conc][keep], r[conc][keep], m)
    sc.add_spheres(pos[[proj]], r[[proj]], p, vel=np.array([[0.0, 0.0, -200.0]]))
    for y, z in axes:
        sc.add_bar([[lo - d, y, z], [hi + d, y, z]], d, s)
    sc.add_interface(s, m, **fracas.interface_defaults(40e6, d))
    return sc


def test_reinforced_impact_bit_identical_on_1_and_2_ranks(tmp_path):
    scene = tmp_path / "rc.fracas"
    reinforced_scene().save(str(scene))
    steps = 600
    r = run_cli("run", scene, "--steps", steps, "--out", tmp_path / "np1")
    assert r.returncode == 0, r.stderr
    ref, ref_bits = state(tmp_path / "np1" / "final.fracas")
    rb, ri = ref.beams(), ref.interfaces()
    assert len(rb["stress"]) > 0 and len(ri["area"]) > 0
    for np_ in (2, 3):
        out = tmp_path / f"np{np_}"
        r = mpirun(np_, "run", scene, "--steps", steps, "--out", out)
        assert r.returncode == 0, r.stdout + r.stderr
        s, bits = state(out / "final.fracas")
        for name, a, b in zip(("positions", "velocities", "angular velocities"), bits, ref_bits):
            assert np.array_equal(a, b), f"np {np_}: {name} differ from the serial run"
        b, i = s.beams(), s.interfaces()
        for k in ("stress", "plastic_strain", "broken"):
            assert np.array_equal(b[k], rb[k]), f"np {np_}: beam {k}"
        for k in ("normal_force", "shear_force", "slip", "broken"):
            assert np.array_equal(i[k], ri[k]), f"np {np_}: interface {k}"
        print(f"np {np_}: bit-identical to serial after {steps} steps; {len(rb['stress'])} beam links "
              f"(largest |stress| {np.abs(rb['stress']).max() / 1e6:.1f} MPa), {len(ri['area'])} interface links "
              f"({ri['broken'].sum()} broken)")


def test_small_rc_beam_bending_bit_identical_on_1_and_2_ranks(tmp_path):
    """The quasi-static 3-point bending of fracas_yade.rc.small_beam (docs/rc/RESULTS.md) as a
    scene file: its first 7000 steps (the plate down by 0.12 mm: the first cracks) run by
    `fracas run` and by `mpirun -np 2 fracas run` give the same bits, bars and interface
    included."""
    from fracas_yade import rc

    scene = tmp_path / "small_beam.fracas"
    rc.save_small_beam(scene)
    steps = 7000
    r = run_cli("run", scene, "--steps", steps, "--out", tmp_path / "np1")
    assert r.returncode == 0, r.stderr
    ref, ref_bits = state(tmp_path / "np1" / "final.fracas")
    out = tmp_path / "np2"
    r = mpirun(2, "run", scene, "--steps", steps, "--out", out)
    assert r.returncode == 0, r.stdout + r.stderr
    s, bits = state(out / "final.fracas")
    for name, a, b in zip(("positions", "velocities", "angular velocities"), bits, ref_bits):
        assert np.array_equal(a, b), f"np 2: {name} differ from the serial run"
    assert s.num_links == ref.num_links and np.array_equal(s.damage, ref.damage), "np 2: broken links"
    rb, ri, b, i = ref.beams(), ref.interfaces(), s.beams(), s.interfaces()
    for k in ("stress", "plastic_strain", "broken"):
        assert np.array_equal(b[k], rb[k]), f"np 2: beam {k}"
    for k in ("normal_force", "shear_force", "slip", "broken"):
        assert np.array_equal(i[k], ri[k]), f"np 2: interface {k}"
    broken = ref.num_links[1] - ref.num_links[0]
    assert broken > 0, "the beam cracks"
    print(f"small RC beam, {len(ref.positions)} DEs: np 2 bit-identical to serial after {steps} steps "
          f"({broken} cohesive links broken, largest bar stress {np.abs(rb['stress']).max() / 1e6:.1f} MPa, "
          f"{int((ri['slip'] > 0).sum())} interface links slipping)")
