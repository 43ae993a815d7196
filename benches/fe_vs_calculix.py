"""Cross-check of fracas' tetrahedra against CalculiX (ccx) explicit dynamics on the same mesh.

A steel block 0.2 × 0.05 × 0.05 m, clamped at x = 0, meshed by gmsh with first-order (C3D4 /
tet4) or second-order (C3D10 / tet10) tetrahedra, gets a suddenly applied (step) load in −x
(along the block, the same force on every node of its free end x = L). The same nodes and elements go to fracas (the .msh, MSH
4.1) and to ccx (an .inp deck: *DYNAMIC, EXPLICIT, DIRECT at the dt both use), and the
x-displacement of a gauge node at the free end (the node nearest the face's centre) is
recorded by both over a little more than two periods of the first longitudinal mode. The figures: the first period of each code (from the
half-level crossings), max |u_fracas − u_ccx| / max |u_ccx| over two periods, the wall times and
ns per element-step.

Mass lumping: C3D4 — both codes ¼ρV per node. C3D10 — fracas gives the corners 1/32 and the
mid-edge nodes 7/48 of ρV (OpenRadioss), ccx 2.20 (e_c3d.f, explicit: iexpl > 1) scales the
diagonal of the consistent mass matrix so that the corners get α/(1+α) and the mid-edge nodes
1/(1+α) of ρV in all, α = 0.1203: 0.02685 ρV per corner, 0.14877 ρV per mid-edge node.
`--match-lumping` gives ccx fracas' masses (a lower density and corner point masses).

    python benches/fe_vs_calculix.py --order 1 --cells 24 6 6 --threads 1 2 --png docs/validation/fe_vs_calculix_c3d4.png
    python benches/fe_vs_calculix.py --order 2 --cells 12 3 3 --threads 1 2 --png docs/validation/fe_vs_calculix_c3d10.png
    python benches/fe_vs_calculix.py --order 2 --cells 12 3 3 --match-lumping --threads 1 2

Times: wall and CPU (user + system) of each code; `--ccx-only` then `--reuse-ccx` runs ccx
first and fracas later on the same deck (the same workdir).

Importable: `compare(order, size, workdir, ...)` returns a dict of the figures (the test
`tests/python/test_calculix.py` runs it on a coarser mesh).
"""
import argparse
import math
import os
import resource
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
# per node, × ρV of the element: ccx 2.20 (corner, mid-edge) and fracas (OpenRadioss s10mass3.F)
CCX_T10_LUMPING = (CCX_ALPHA_C3D10 / (4 * (1 + CCX_ALPHA_C3D10)), 1 / (6 * (1 + CCX_ALPHA_C3D10)))
FRACAS_T10_LUMPING = (1 / 32, 7 / 48)


def have_tools():
    """Whether ccx and the gmsh module are there."""
    try:
        import gmsh  # noqa: F401
    except ImportError:
        return False
    return shutil.which("ccx") is not None


def build_mesh(path, order, size):
    """Meshes the block with gmsh, writes `path` (MSH 4.1) and returns the mesh: node tags and
    coordinates, the tets (node tags in VTK = CalculiX order), the clamp, tip and gauge tags.

    `size`: a length [m], gmsh's Delaunay at that size; or cells (nx, ny, nz), gmsh's
    transfinite (structured) mesh, 6 tets per cell, smallest altitude a/√3 of the cell's
    smallest side a (Delaunay: ~0.25 size, which sets ccx's increment: `ccx_stable_dt`)."""
    import gmsh

    if np.ndim(size) == 0 and not size > 0:
        raise ValueError(f"mesh size {size!r}: a positive length [m]")
    if np.ndim(size) != 0 and (np.shape(size) != (3,) or min(size) < 1):
        raise ValueError(f"cells {size!r}: three counts (nx, ny, nz) ≥ 1")
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("block")
        box = gmsh.model.occ.addBox(0, 0, 0, L, W, H)
        gmsh.model.occ.synchronize()
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [box]), "block")
        if np.ndim(size) == 0:
            gmsh.option.setNumber("Mesh.MeshSizeMax", size)
            gmsh.option.setNumber("Mesh.MeshSizeMin", size)
            gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        else:
            for _, curve in gmsh.model.getEntities(1):
                lo_hi = np.reshape(gmsh.model.getBoundingBox(1, curve), (2, 3))
                along = int(np.argmax(lo_hi[1] - lo_hi[0]))
                gmsh.model.mesh.setTransfiniteCurve(curve, int(size[along]) + 1)
            for _, face in gmsh.model.getEntities(2):
                gmsh.model.mesh.setTransfiniteSurface(face)
            gmsh.model.mesh.setTransfiniteVolume(box)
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


def tet_volumes(mesh):
    """Volumes [m³] of the tets from their corners (straight-edged: the T10's too)."""
    p = mesh["xyz"][np.vectorize(mesh["index"].get)(mesh["tets"][:, :4])]
    a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    return np.abs(np.einsum("ij,ij->i", np.cross(a, b), c)) / 6.0


def fracas_lumping_for_ccx(mesh):
    """ccx density and point masses that make ccx's lumped C3D10 mass fracas' one, node by node.

    ccx gives a corner f_c = α/(4(1+α)) and a mid-edge node f_m = 1/(6(1+α)) of ρV per element,
    fracas 1/32 and 7/48. With the density s·ρ, s = (7/48)/f_m = 0.98026, ccx's mid-edge masses
    are fracas' ones and each corner lacks (1/32 − s·f_c)·ρV = 0.004934 ρV per element: that
    goes on as a point mass (ccx MASS element). Stiffness and total mass unchanged.
    Returns (s·ρ [kg/m³], {node tag: point mass [kg]})."""
    s = FRACAS_T10_LUMPING[1] / CCX_T10_LUMPING[1]
    missing = (FRACAS_T10_LUMPING[0] - s * CCX_T10_LUMPING[0]) * STEEL["density"] * tet_volumes(mesh)
    extra = {}
    for row, m in zip(mesh["tets"][:, :4], missing):
        for tag in row:
            extra[int(tag)] = extra.get(int(tag), 0.0) + m
    return s * STEEL["density"], extra


def write_ccx(path, mesh, dt, t_end, every, force, match_lumping=False):
    """The CalculiX deck: same nodes and elements, clamp, step load `force` [N] per tip node in
    −x, *DYNAMIC, EXPLICIT, DIRECT at `dt`, U of the gauge node every `every` increments.
    `match_lumping` (C3D10): ccx's lumped masses made fracas' ones (`fracas_lumping_for_ccx`)."""
    etype = "C3D4" if mesh["order"] == 1 else "C3D10"
    density, extra = STEEL["density"], {}
    if match_lumping:
        if mesh["order"] != 2:
            raise ValueError("match_lumping is for C3D10: C3D4 is lumped alike (ρV/4) in both codes")
        density, extra = fracas_lumping_for_ccx(mesh)
    out = ["*HEADING", "fracas cross-check: block under a step load", "*NODE, NSET=NALL"]
    out += [f"{t}, {x:.13g}, {y:.13g}, {z:.13g}" for t, (x, y, z) in zip(mesh["tags"], mesh["xyz"])]
    out.append(f"*ELEMENT, TYPE={etype}, ELSET=EALL")
    out += [", ".join(str(int(v)) for v in (e + 1, *row)) for e, row in enumerate(mesh["tets"])]
    for k, (tag, m) in enumerate(sorted(extra.items())):
        out += [f"*ELEMENT, TYPE=MASS, ELSET=PM{k}", f"{len(mesh['tets']) + 1 + k}, {tag}",
                f"*MASS, ELSET=PM{k}", f"{m:.15g}"]
    out += _nset("FIX", mesh["clamp"]) + _nset("TIP", mesh["tip"]) + _nset("GAUGE", [mesh["gauge"]])
    out += [
        "*MATERIAL, NAME=STEEL",
        "*ELASTIC",
        f"{STEEL['young']:.13g}, {STEEL['poisson']}",
        "*DENSITY",
        f"{density:.15g}",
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


def run_ccx(workdir, mesh, dt, t_end, every, force, threads=1, match_lumping=False, reuse=False):
    """Runs ccx; returns (times, uz, wall seconds, CPU seconds). `reuse`: a finished run on the
    same deck in `workdir` (block_ccx.inp, .dat and ccx_wall.txt, its times) is read instead."""
    workdir = Path(workdir)
    deck, wall_file, dat = workdir / "block_ccx.inp", workdir / "ccx_wall.txt", workdir / "block_ccx.dat"
    old = deck.read_text() if deck.exists() else None
    write_ccx(deck, mesh, dt, t_end, every, force, match_lumping)
    if reuse and old == deck.read_text() and wall_file.exists() and dat.exists():
        wall, cpu = map(float, wall_file.read_text().split())
        print(f"ccx: reusing the run in {workdir} (same deck, wall {wall:.1f} s, CPU {cpu:.1f} s)")
    else:
        wall_file.unlink(missing_ok=True)
        env = dict(os.environ, OMP_NUM_THREADS=str(threads), CCX_NPROC_EQUATION_SOLVER=str(threads),
                   CCX_NPROC_RESULTS=str(threads), CCX_NPROC_STIFFNESS=str(threads))
        t0, c0 = time.perf_counter(), _children_cpu()
        with open(workdir / "ccx.log", "w") as log:
            subprocess.run(["ccx", "-i", "block_ccx"], cwd=workdir, env=env, stdout=log, stderr=subprocess.STDOUT, check=True)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
        wall_file.write_text(f"{wall!r} {cpu!r}\n")
    t, u = read_ccx_dat(dat, mesh["gauge"])
    if len(t) < 3:
        raise RuntimeError(f"ccx printed no displacements (see {workdir}/ccx.log)")
    return t, u, wall, cpu


def _children_cpu():
    """User + system CPU seconds of the finished child processes."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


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
    """Runs fracas on the .msh; returns (times, uz, wall and CPU seconds of the stepping)."""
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
    t0, c0 = time.perf_counter(), time.process_time()
    while done < nsteps:
        k = min(every, nsteps - done)
        sim.run(k)
        done += k
        times.append(sim.time)
        uz.append(float(sim.fe.displacements[g, AXIS]))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return np.array(times), np.array(uz), wall, cpu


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


def ccx_stable_dt(workdir, mesh, match_lumping=False):
    """ccx's own explicit increment (its 'Volumetric COURANT initial stable time increment').

    ccx 2.20 (calcstabletimeincvol.f) takes 0.8 · 0.98 · h/c_d with h = V/(3 A_max) for tets,
    a ninth of the smallest altitude 3V/A_max (later versions: 3V/A_max), and 0.3 of that
    for C3D10: 0.087 and 0.026 altitude/c_d, against fracas' 0.67 and 0.32 (docs/fe.md).
    A larger increment switches ccx's selective mass scaling on: the increment stays ccx's."""
    d = Path(workdir) / "stable"
    d.mkdir(exist_ok=True)
    write_ccx(d / "block_ccx.inp", mesh, 1e-12, 1e-12, 1, 1.0, match_lumping)
    p = subprocess.run(["ccx", "-i", "block_ccx"], cwd=d, capture_output=True, text=True,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    for line in p.stdout.splitlines():
        if "stable time increment" in line:
            return float(line.split(":")[-1])
    raise RuntimeError("ccx printed no stable time increment:\n" + p.stdout[-2000:])


def compare(order, size, workdir, threads=(1,), ccx_threads=1, dt_factor=0.5, force=1000.0, every=10,
            periods=2.0, match_lumping=False, png=None, verbose=True, reuse_ccx=False, ccx_only=False):
    """Runs both codes and returns the figures. `match_lumping` (C3D10): ccx with fracas' lumped
    masses (`fracas_lumping_for_ccx`); `reuse_ccx`: a finished ccx run on the same deck is read
    (`run_ccx`); `ccx_only`: runs ccx alone (dt = 0.99 × its own increment, which governs
    whenever it is below dt_factor × fracas' dt_crit, as on every mesh here) and returns None."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    name = ("c3d4" if order == 1 else "c3d10") + ("_fracas_lumping" if match_lumping else "")
    msh = workdir / f"block_{'c3d4' if order == 1 else 'c3d10'}.msh"
    mesh = build_mesh(msh, order, size)
    ne, nn = len(mesh["tets"]), len(mesh["tags"])
    dt_ccx = ccx_stable_dt(workdir, mesh, match_lumping)
    dt_crit = float("nan") if ccx_only else fracas_dt_crit(msh, mesh)
    # the same fixed dt in both: below fracas' dt_crit and at most ccx's own (it takes no more)
    dt = 0.99 * dt_ccx if ccx_only else min(dt_factor * dt_crit, 0.99 * dt_ccx)
    # two periods of the bar estimate 4L/c_bar and 0.15 of one: the block's first period is
    # 1–2 % below it, and the period needs the crossing at 7T/4 plus T/16 of smoothing
    t_end = (periods + 0.15) * bar_period()
    nsteps = int(math.ceil(t_end / dt))
    t_end = nsteps * dt
    tc, uc, wall_ccx, cpu_ccx = run_ccx(workdir, mesh, dt, t_end, every, force, ccx_threads, match_lumping, reuse_ccx)
    if ccx_only:
        print(f"ccx: {ne} elements, {nsteps} increments of {dt:.4g} s, wall {wall_ccx:.1f} s, CPU {cpu_ccx:.1f} s")
        return None
    runs = {}
    for th in threads:
        runs[th] = run_fracas(msh, mesh, dt, nsteps, every, force, th)
    tf, uf = runs[threads[0]][:2]
    n = min(len(tc), len(tf))
    assert np.allclose(tc[:n], tf[:n], rtol=1e-6, atol=0.01 * dt), "the two histories' times differ"
    t_ccx, t_fr = period(tc[:n], uc[:n], bar_period()), period(tf[:n], uf[:n], bar_period())
    if not tc[n - 1] >= periods * t_ccx:
        raise RuntimeError(f"the run ({tc[n - 1]:.4g} s) is shorter than {periods} periods ({t_ccx:.4g} s)")
    win = tc[:n] <= periods * t_ccx
    umax = np.abs(uc[:n][win]).max()
    err = np.abs(uf[:n][win] - uc[:n][win]).max() / umax
    # fracas' history must not depend on the thread count: bit for bit
    for th, (_, u2, _, _) in runs.items():
        assert np.array_equal(u2, uf), f"threads={th} differs"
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
        cpu_ccx=cpu_ccx,
        cpu_ns_ccx=cpu_ccx / (ne * nsteps) * 1e9,
        ccx_threads=ccx_threads,
        fracas={th: dict(wall=w, ns=w / (ne * nsteps) * 1e9, cpu=c, cpu_ns=c / (ne * nsteps) * 1e9)
                for th, (_, _, w, c) in runs.items()},
        periods=periods,
        lumping="ρV/4 per node in both" if order == 1 else ("fracas' in both" if match_lumping else "each code its own"),
    )
    if verbose:
        print_table(res)
    if png:
        plot(png, tc[:n], uc[:n], uf[:n], res)
    np.savez(workdir / f"histories_{name}.npz", t=tc[:n], u_ccx=uc[:n], u_fracas=uf[:n])
    return res


def print_table(r):
    rows = [
        ("element", r["element"]),
        ("lumping", r["lumping"]),
        ("elements / nodes", f"{r['elements']} / {r['nodes']}"),
        ("dt [s] (fracas dt_crit, ccx stable)", f"{r['dt']:.4g} ({r['dt_crit_fracas']:.4g}, {r['dt_ccx']:.4g})"),
        ("steps", r["steps"]),
        ("first period ccx [s]", f"{r['period_ccx']:.6g}"),
        ("first period fracas [s]", f"{r['period_fracas']:.6g}"),
        ("period difference", f"{100 * r['period_diff']:+.3f} %"),
        ("max |u_x| ccx [m]", f"{r['u_max']:.5g}"),
        (f"max|Δu|/max|u_ccx| over {r['periods']:g} periods", f"{100 * r['max_rel_diff']:.3f} %"),
        (f"ccx (OMP {r['ccx_threads']}) wall, CPU [s] / ns per element-step",
         f"{r['wall_ccx']:.2f}, {r['cpu_ccx']:.2f} / {r['ns_ccx']:.1f}, {r['cpu_ns_ccx']:.1f}"),
    ]
    for th, f in r["fracas"].items():
        rows.append((f"fracas (threads={th}) wall, CPU [s] / ns per element-step",
                     f"{f['wall']:.2f}, {f['cpu']:.2f} / {f['ns']:.1f}, {f['cpu_ns']:.1f}"))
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
    lump = ", fracas' lumping in ccx" if r["lumping"] == "fracas' in both" else ""
    ax.set_title(f"{r['element']}, {r['elements']} elements{lump}: max|Δu|/max|u| = {100 * r['max_rel_diff']:.2f} %, "
                 f"ΔT/T = {100 * r['period_diff']:+.2f} %", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    Path(png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--order", type=int, choices=(1, 2), default=1)
    p.add_argument("--size", type=float, default=0.008, help="gmsh mesh size [m] (Delaunay)")
    p.add_argument("--cells", type=int, nargs=3, default=None, metavar=("NX", "NY", "NZ"),
                   help="a structured gmsh mesh of NX × NY × NZ cells, 6 tets each, instead of --size")
    p.add_argument("--threads", type=int, nargs="+", default=[1], help="fracas thread counts")
    p.add_argument("--ccx-threads", type=int, default=1, help="OMP_NUM_THREADS of ccx")
    p.add_argument("--dt-factor", type=float, default=0.5, help="dt = factor × fracas' dt_crit")
    p.add_argument("--every", type=int, default=10, help="record every k steps")
    p.add_argument("--workdir", default="target/fe_vs_calculix")
    p.add_argument("--match-lumping", action="store_true",
                   help="C3D10: ccx with fracas' lumped masses (density and point masses)")
    p.add_argument("--reuse-ccx", action="store_true", help="read a finished ccx run on the same deck")
    p.add_argument("--ccx-only", action="store_true", help="run ccx alone (for a later --reuse-ccx)")
    p.add_argument("--png", default=None)
    a = p.parse_args()
    size = tuple(a.cells) if a.cells else a.size
    sub = f"order{a.order}_" + ("cells{}x{}x{}".format(*size) if a.cells else f"size{a.size:g}")
    sub += "_fracas_lumping" if a.match_lumping else ""
    compare(a.order, size, Path(a.workdir) / sub, threads=tuple(a.threads), ccx_threads=a.ccx_threads,
            dt_factor=a.dt_factor, every=a.every, match_lumping=a.match_lumping, png=a.png,
            reuse_ccx=a.reuse_ccx, ccx_only=a.ccx_only)


if __name__ == "__main__":
    main()
