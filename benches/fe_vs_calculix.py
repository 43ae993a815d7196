"""Cross-check of fracas' tetrahedra against CalculiX (ccx) explicit dynamics on the same mesh.

A steel block 0.2 × 0.05 × 0.05 m, clamped at x = 0, meshed by gmsh with first-order (C3D4 /
tet4) or second-order (C3D10 / tet10) tetrahedra, gets a suddenly applied (step) load in −x
(along the block, the same force on every node of its free end x = L). The same nodes and elements go to fracas (the .msh, MSH
4.1) and to ccx (an .inp deck: *DYNAMIC, EXPLICIT, DIRECT with fracas' fixed dt), and the
x-displacement of a gauge node at the free end (the node nearest the face's centre) is
recorded by both over a little more than two periods of the first longitudinal mode. The figures: the first period of each code (from the
half-level crossings), max |u_fracas − u_ccx| / max |u_ccx| over two periods, the wall times and
ns per element-step.

Mass lumping: C3D4 — both codes ¼ρV per node. C3D10 — fracas gives the corners 1/32 and the
mid-edge nodes 7/48 of ρV (OpenRadioss), ccx 2.20 (e_c3d.f, explicit: iexpl > 1) scales the
diagonal of the consistent mass matrix so that the corners get α/(1+α) and the mid-edge nodes
1/(1+α) of ρV in all, α = 0.1203: 0.02685 ρV per corner, 0.14877 ρV per mid-edge node.

    python benches/fe_vs_calculix.py --order 1 --size 0.008 --threads 1 2
    python benches/fe_vs_calculix.py --order 2 --size 0.008 --threads 1 2 --png docs/validation/fe_vs_calculix_c3d10.png

Importable: `compare(order, size, workdir, ...)` returns a dict of the figures (the test
`tests/python/test_calculix.py` runs it on a coarser mesh).
"""
import argparse
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

STEEL = dict(density=7850.0, young=210e9, poisson=0.3)
L, W, H = 0.2, 0.05, 0.05
# load and gauge component: x, along the block (the first longitudinal mode, period ≈ 4L/c:
# ccx's explicit increment is its conservative Courant estimate, ~0.1 h/c, which makes the
# first bending mode (≈ 7× longer) too long a run for the test suite)
AXIS = 0
# ccx's C3D10 explicit lumping factor (e_c3d.f): corners α/(1+α), mid-edge nodes 1/(1+α) of ρV
CCX_ALPHA_C3D10 = 0.1203


def have_tools():
    """Whether ccx and the gmsh module are there."""
    try:
        import gmsh  # noqa: F401
    except ImportError:
        return False
    return shutil.which("ccx") is not None


def build_mesh(path, order, size):
    """Meshes the block with gmsh, writes `path` (MSH 4.1) and returns the mesh: node tags and
    coordinates, the tets (node tags in VTK = CalculiX order), the clamp, tip and gauge tags."""
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("block")
        box = gmsh.model.occ.addBox(0, 0, 0, L, W, H)
        gmsh.model.occ.synchronize()
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [box]), "block")
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 0)
        gmsh.write(str(path))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        etype = 4 if order == 1 else 11
        _, conn = gmsh.model.mesh.getElementsByType(etype)
    finally:
        gmsh.finalize()
    tags = np.asarray(tags, dtype=np.int64)
    xyz = np.asarray(xyz).reshape(-1, 3)
    k = 4 if order == 1 else 10
    tets = np.asarray(conn, dtype=np.int64).reshape(-1, k)
    if order == 2:
        # gmsh's nodes 8 and 9 are the edges 2–3 and 1–3 (0-based 3-4 / 2-4), VTK's and
        # CalculiX's 9 and 8 (ccx 9:(2,4) 10:(3,4), 1-based)
        tets = tets[:, [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]]
    pos = dict(zip(tags.tolist(), range(len(tags))))
    if order == 2:  # check the edge order on the coordinates: ccx's 5:(1,2) … 10:(3,4)
        edges = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
        idx = np.vectorize(pos.get)(tets)
        for m, (a, b) in enumerate(edges):
            mid = 0.5 * (xyz[idx[:, a]] + xyz[idx[:, b]])
            assert np.abs(xyz[idx[:, 4 + m]] - mid).max() < 1e-9, "tet10 edge order"
    clamp = tags[np.abs(xyz[:, 0]) < 1e-9]
    tip = tags[np.abs(xyz[:, 0] - L) < 1e-9]
    target = np.array([L, 0.5 * W, 0.5 * H])
    tip_xyz = xyz[np.abs(xyz[:, 0] - L) < 1e-9]
    gauge = int(tip[np.argmin(((tip_xyz - target) ** 2).sum(1))])
    return dict(order=order, tags=tags, xyz=xyz, tets=tets, clamp=clamp, tip=tip, gauge=gauge, index=pos)


def _nset(name, tags):
    lines = [f"*NSET, NSET={name}"]
    t = [str(int(x)) for x in tags]
    for i in range(0, len(t), 12):
        lines.append(", ".join(t[i : i + 12]))
    return lines


def write_ccx(path, mesh, dt, t_end, every, force):
    """The CalculiX deck: same nodes and elements, clamp, step load `force` [N] per tip node in
    −z, *DYNAMIC, EXPLICIT, DIRECT at `dt`, U of the gauge node every `every` increments."""
    etype = "C3D4" if mesh["order"] == 1 else "C3D10"
    out = ["*HEADING", "fracas cross-check: block under a step load", "*NODE, NSET=NALL"]
    out += [f"{t}, {x:.13g}, {y:.13g}, {z:.13g}" for t, (x, y, z) in zip(mesh["tags"], mesh["xyz"])]
    out.append(f"*ELEMENT, TYPE={etype}, ELSET=EALL")
    out += [", ".join(str(int(v)) for v in (e + 1, *row)) for e, row in enumerate(mesh["tets"])]
    out += _nset("FIX", mesh["clamp"]) + _nset("TIP", mesh["tip"]) + _nset("GAUGE", [mesh["gauge"]])
    out += [
        "*MATERIAL, NAME=STEEL",
        "*ELASTIC",
        f"{STEEL['young']:.13g}, {STEEL['poisson']}",
        "*DENSITY",
        f"{STEEL['density']}",
        "*SOLID SECTION, ELSET=EALL, MATERIAL=STEEL",
        "*BOUNDARY",
        "FIX, 1, 3",
        "*AMPLITUDE, NAME=STEPLOAD",
        "0., 1., 1000., 1.",
        f"*STEP, INC={int(round(t_end / dt)) + 10}",
        # ccx 2.20: explicit with DIRECT takes the increment between the 3rd and 4th values
        # (min, max) and never above its own Courant estimate; ALPHA = 0: no HHT dissipation
        "*DYNAMIC, EXPLICIT, DIRECT, ALPHA=0.",
        f"{dt:.13g}, {t_end:.13g}, {dt:.13g}, {dt:.13g}",
        "*CLOAD, AMPLITUDE=STEPLOAD",
        f"TIP, {AXIS + 1}, {-force:.13g}",
        f"*NODE PRINT, NSET=GAUGE, FREQUENCY={every}",
        "U",
        "*END STEP",
    ]
    Path(path).write_text("\n".join(out) + "\n")


def read_ccx_dat(path, gauge):
    """(times, uz) of the gauge node from the ccx .dat."""
    times, uz = [0.0], [0.0]
    lines = Path(path).read_text().splitlines()
    i = 0
    while i < len(lines):
        s = lines[i]
        if s.strip().startswith("displacements") and "time" in s:
            t = float(s.split()[-1])
            j = i + 1
            while j < len(lines) and not lines[j].split():
                j += 1
            f = lines[j].split()
            assert int(f[0]) == gauge, lines[j]
            times.append(t)
            uz.append(float(f[1 + AXIS]))
            i = j
        i += 1
    return np.array(times), np.array(uz)


def run_ccx(workdir, mesh, dt, t_end, every, force, threads=1):
    """Runs ccx; returns (times, uz, wall seconds)."""
    deck = Path(workdir) / "block_ccx.inp"
    write_ccx(deck, mesh, dt, t_end, every, force)
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads),
               CCX_NPROC_RESULTS=str(threads), CCX_NPROC_STIFFNESS=str(threads))
    t0 = time.perf_counter()
    with open(Path(workdir) / "ccx.log", "w") as log:
        subprocess.run(["ccx", "-i", "block_ccx"], cwd=workdir, env=env, stdout=log, stderr=subprocess.STDOUT, check=True)
    wall = time.perf_counter() - t0
    t, u = read_ccx_dat(Path(workdir) / "block_ccx.dat", mesh["gauge"])
    if len(t) < 3:
        raise RuntimeError(f"ccx printed no displacements (see {workdir}/ccx.log)")
    return t, u, wall


def fracas_scene(msh, mesh, force):
    import fracas

    scene = fracas.Scene()
    scene.add_fe_mesh(str(msh), {"block": dict(material=STEEL)})
    return scene


def fracas_dt_crit(msh, mesh):
    import fracas

    sim = fracas.Simulation(fracas_scene(msh, mesh, 0.0), track_energy=False)
    return sim.fe.critical_dt


def run_fracas(msh, mesh, dt, nsteps, every, force, threads=1):
    """Runs fracas on the .msh; returns (times, uz, wall seconds of the stepping)."""
    import fracas

    scene = fracas_scene(msh, mesh, force)
    # node sets from the same tags as the ccx deck (fracas' FE nodes follow the file's nodes)
    sim0 = fracas.Simulation(scene, track_energy=False)
    ids = np.asarray(sim0.fe.node_ids)
    where = {int(t): i for i, t in enumerate(ids)}
    del sim0
    scene.add_node_set("clamp", [where[int(t)] for t in mesh["clamp"]])
    scene.add_node_set("tip", [where[int(t)] for t in mesh["tip"]])
    scene.fix("clamp", "xyz")
    f = [0.0, 0.0, 0.0]
    f[AXIS] = -force
    scene.add_load("tip", tuple(f), history=([0.0, 1.0], [1.0, 1.0]))
    sim = fracas.Simulation(scene, dt=dt, track_energy=False, threads=threads)
    assert abs(sim.dt - dt) < 1e-18 * max(1.0, dt), (sim.dt, dt)
    g = where[mesh["gauge"]]
    times, uz = [0.0], [0.0]
    done = 0
    t0 = time.perf_counter()
    while done < nsteps:
        k = min(every, nsteps - done)
        sim.run(k)
        done += k
        times.append(sim.time)
        uz.append(float(sim.fe.displacements[g, AXIS]))
    wall = time.perf_counter() - t0
    return np.array(times), np.array(uz), wall


def crossings(t, u, width):
    """Times where u, smoothed by a moving average over `width` [s] (the ringing of the higher
    modes off), crosses its mean level (linear interpolation)."""
    k = max(1, int(round(width / (t[1] - t[0]))))
    us = np.convolve(u, np.ones(k) / k, mode="same")
    lo, hi = k, len(u) - k  # the ends of the moving average are biased
    m = 0.5 * (us[lo:hi].min() + us[lo:hi].max())
    d = us - m
    out = []
    for i in range(lo, hi - 1):
        if d[i] == 0.0 or d[i] * d[i + 1] < 0:
            out.append(t[i] + (t[i + 1] - t[i]) * d[i] / (d[i] - d[i + 1]))
    return out


def period(t, u, estimate):
    """The first period: twice the mean spacing of the first crossings of the half level of the
    step response (a triangle wave for the bar: crossings at T/4, 3T/4, 5T/4, 7T/4)."""
    c = crossings(t, u, estimate / 8.0)
    if len(c) < 3:
        return float("nan")
    c = c[:4]
    return 2.0 * (c[-1] - c[0]) / (len(c) - 1)


def bar_period():
    """Fixed–free bar, first longitudinal mode: 4L/c [s] (an estimate for the run length)."""
    return 4 * L / math.sqrt(STEEL["young"] / STEEL["density"])


def ccx_stable_dt(workdir, mesh):
    """ccx's own explicit increment (its 'Volumetric COURANT initial stable time increment')."""
    d = Path(workdir) / "stable"
    d.mkdir(exist_ok=True)
    write_ccx(d / "block_ccx.inp", mesh, 1e-12, 1e-12, 1, 1.0)
    p = subprocess.run(["ccx", "-i", "block_ccx"], cwd=d, capture_output=True, text=True,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    for line in p.stdout.splitlines():
        if "stable time increment" in line:
            return float(line.split(":")[-1])
    raise RuntimeError("ccx printed no stable time increment:\n" + p.stdout[-2000:])


def compare(order, size, workdir, threads=(1,), ccx_threads=1, dt_factor=0.5, force=1000.0, every=10,
            periods=2.0, png=None, verbose=True):
    """Runs both codes and returns the figures."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    msh = workdir / f"block_{'c3d4' if order == 1 else 'c3d10'}.msh"
    mesh = build_mesh(msh, order, size)
    ne, nn = len(mesh["tets"]), len(mesh["tags"])
    dt_crit = fracas_dt_crit(msh, mesh)
    dt_ccx = ccx_stable_dt(workdir, mesh)
    # the same fixed dt in both: below fracas' dt_crit and at most ccx's own (it takes no more)
    dt = min(dt_factor * dt_crit, 0.99 * dt_ccx)
    # two periods of the bar estimate and 20 %: the block's lateral inertia lengthens it
    t_end = 1.2 * periods * bar_period()
    nsteps = int(math.ceil(t_end / dt))
    t_end = nsteps * dt
    tc, uc, wall_ccx = run_ccx(workdir, mesh, dt, t_end, every, force, ccx_threads)
    runs = {}
    for th in threads:
        tf, uf, w = run_fracas(msh, mesh, dt, nsteps, every, force, th)
        runs[th] = (tf, uf, w)
    tf, uf, _ = runs[threads[0]]
    n = min(len(tc), len(tf))
    assert np.allclose(tc[:n], tf[:n], rtol=1e-6, atol=0.01 * dt), "the two histories' times differ"
    t_ccx, t_fr = period(tc[:n], uc[:n], bar_period()), period(tf[:n], uf[:n], bar_period())
    win = tc[:n] <= periods * t_ccx
    umax = np.abs(uc[:n][win]).max()
    err = np.abs(uf[:n][win] - uc[:n][win]).max() / umax
    # the run-to-run spread: same dt in both; fracas' history with several thread counts must agree
    for th, (_, u2, _) in runs.items():
        assert np.allclose(u2[:n], uf[:n], rtol=1e-9, atol=1e-12 * umax), f"threads={th} differs"
    res = dict(
        element="C3D4/tet4" if order == 1 else "C3D10/tet10",
        elements=ne,
        nodes=nn,
        tip_nodes=len(mesh["tip"]),
        gauge=mesh["gauge"],
        dt=dt,
        dt_crit_fracas=dt_crit,
        dt_ccx=dt_ccx,
        steps=nsteps,
        period_ccx=t_ccx,
        period_fracas=t_fr,
        period_diff=(t_fr - t_ccx) / t_ccx,
        max_rel_diff=err,
        u_max=umax,
        wall_ccx=wall_ccx,
        ns_ccx=wall_ccx / (ne * nsteps) * 1e9,
        ccx_threads=ccx_threads,
        fracas={th: dict(wall=w, ns=w / (ne * nsteps) * 1e9) for th, (_, _, w) in runs.items()},
        periods=periods,
    )
    if verbose:
        print_table(res)
    if png:
        plot(png, tc[:n], uc[:n], uf[:n], res)
    np.savez(workdir / f"histories_{'c3d4' if order == 1 else 'c3d10'}.npz", t=tc[:n], u_ccx=uc[:n], u_fracas=uf[:n])
    return res


def print_table(r):
    rows = [
        ("element", r["element"]),
        ("elements / nodes", f"{r['elements']} / {r['nodes']}"),
        ("dt [s] (fracas dt_crit, ccx stable)", f"{r['dt']:.4g} ({r['dt_crit_fracas']:.4g}, {r['dt_ccx']:.4g})"),
        ("steps", r["steps"]),
        ("first period ccx [s]", f"{r['period_ccx']:.6g}"),
        ("first period fracas [s]", f"{r['period_fracas']:.6g}"),
        ("period difference", f"{100 * r['period_diff']:+.3f} %"),
        ("max |u_x| ccx [m]", f"{r['u_max']:.5g}"),
        (f"max|Δu|/max|u_ccx| over {r['periods']:g} periods", f"{100 * r['max_rel_diff']:.3f} %"),
        (f"ccx wall (OMP {r['ccx_threads']}) [s] / ns per element-step", f"{r['wall_ccx']:.2f} / {r['ns_ccx']:.1f}"),
    ]
    for th, f in r["fracas"].items():
        rows.append((f"fracas wall (threads={th}) [s] / ns per element-step", f"{f['wall']:.2f} / {f['ns']:.1f}"))
    w = max(len(a) for a, _ in rows)
    for a, b in rows:
        print(f"{a:<{w}}  {b}")
    sys.stdout.flush()


def plot(png, t, uc, uf, r):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=90)
    ax.plot(1e3 * t, 1e6 * uc, "k-", lw=2.2, label="CalculiX ccx (explicit)")
    ax.plot(1e3 * t, 1e6 * uf, "r--", lw=1.2, label="fracas")
    ax.axvline(1e3 * r["periods"] * r["period_ccx"], color="0.6", lw=0.8)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("gauge $u_x$ [µm]")
    ax.set_title(f"{r['element']}, {r['elements']} elements: max|Δu|/max|u| = {100 * r['max_rel_diff']:.2f} %, "
                 f"ΔT/T = {100 * r['period_diff']:+.2f} %", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    Path(png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--order", type=int, choices=(1, 2), default=1)
    p.add_argument("--size", type=float, default=0.008, help="gmsh mesh size [m]")
    p.add_argument("--threads", type=int, nargs="+", default=[1], help="fracas thread counts")
    p.add_argument("--ccx-threads", type=int, default=1, help="OMP_NUM_THREADS of ccx")
    p.add_argument("--dt-factor", type=float, default=0.5, help="dt = factor × fracas' dt_crit")
    p.add_argument("--every", type=int, default=10, help="record every k steps")
    p.add_argument("--workdir", default="target/fe_vs_calculix")
    p.add_argument("--png", default=None)
    a = p.parse_args()
    compare(a.order, a.size, Path(a.workdir) / f"order{a.order}", threads=tuple(a.threads),
            ccx_threads=a.ccx_threads, dt_factor=a.dt_factor, every=a.every, png=a.png)


if __name__ == "__main__":
    main()
