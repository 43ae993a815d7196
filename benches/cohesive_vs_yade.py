"""Benchmark: a cohesive block (~12 links per DE), fracas concrete vs YADE CPM vs YADE JCFpm, µs per DE-step.

Run with:  /work/venv-bench5/bin/python /usr/bin/yade -n -x benches/cohesive_vs_yade.py [N [K [REPS]]] [options]
           (defaults N = 50000 DEs, K = 100 timed steps, REPS = 3 repetitions; any YADE whose Python
           imports a fracas with Scene.add_concrete_material works, e.g. .venv/bin/yade once .venv has it;
           the orchestrating process needs only numpy and fracas, the YADE timings run in subprocesses)

Packing (numpy, deterministic, seed 12345), written to --packing (default /tmp/cohesive_vs_yade_N.npz)
and read back by every code: an FCC lattice of nx x ny x nz cubic cells (4 DEs each, cells chosen so
that 4·nx·ny·nz ≈ N; N = 50000 gives 23 x 23 x 24 = 50784 DEs), nearest-neighbour distance
d = 2 mm, each coordinate jittered uniformly by ±1.5 % of d, radii uniform in [0.45 d, 0.5 d]
(0.9–1.0 mm). With the interaction range γ = 1.2 a pair is linked when D ≤ γ·(Ra + Rb): the 12
nearest neighbours (D ≤ 1.043 d < 1.08 d ≤ γ·(Ra + Rb)) and never the second ones (D ≥ 1.37 d >
1.2 d), so interior DEs have exactly 12 links and the block's average is 11.49 (surface DEs have
fewer). A quarter of the DEs (seed 12345) get velocities with components uniform in ±0.05 m/s;
no gravity, YADE-style numerical damping 0.2 (as examples/concrete/uniax.py) in all codes, the
same dt in all codes (0.5 × the smallest of fracas' dt_crit and the three p-wave time steps
r·sqrt(ρ/E) of the materials below).

Materials, chosen so that all three laws have (about) the same link stiffnesses and strengths
(S = π·min(Ra, Rb)², so that the same dt is stable and the block stays elastic):
  - fracas: add_concrete_material(young=30e9, poisson=0.2, density=2400, alpha=3, beta=1, gamma=1,
    tensileStrength=3e6, cohesion=10e6, frictionAngle=0.5, softening=1, residualFrictionAngle=0.5,
    interactionRange=1.2): Kn = 2.5·E·S/D, Ks = Kn/3, tensile force S·T (strain 4e-5 at the peak).
  - YADE CPM: CpmMat(young=75e9 (= 2.5 x 30e9, CPM's Kn = E·S/D), poisson=1/3 (CPM's Ks/Kn),
    density=2400, sigmaT=3e6, epsCrackOnset=4e-5 (= sigmaT/young), relDuctility=30 (uniax.py),
    frictionAngle=atan(0.8) (uniax.py)); Ip2_CpmMat_CpmMat_CpmPhys() (cohesiveThresholdIter 10, the
    default), Law2_ScGeom_CpmPhys_Cpm() (defaults).
  - YADE JCFpm: JCFpmMat(young=117.8e9 (JCFpm's Kn = E·R for equal radii, ≈ 2.5·E·πR²/2R),
    poisson=1/3 (Ks/Kn), density=2400, tensileStrength=3e6, cohesion=10e6, frictionAngle=0.5);
    Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1),
    Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM() (defaults, recordCracks off).
YADE engines: ForceResetter, InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=γ)]) (default
verletDist), InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=γ)], [Ip2], [Law2]),
NewtonIntegrator(damping=0.2); the links are made by the first step (t = 0), after which both factors
are reset to 1, as in YADE's examples/concrete/uniax.py. fracas: Simulation(scene, dt, threads=J,
track_energy=False) makes its links at construction (t = 0; contacts between unlinked pairs on).

Timing, REPS times, interleaved (for J in --threads: fracas, CPM, JCFpm; then the next repetition):
  - YADE in a fresh subprocess `yade -n -jJ` (OpenMP threads): build from the .npz, O.step() (links),
    reset the factors, --warmup more steps, then K timed steps by O.run(K, True);
  - fracas in this process: Simulation(...) (links), sim.run(--warmup + 1), then KF timed sim.run(KF),
    KF = --fracas-steps (default 10·K: fracas is ~20× faster, so that its samples last about as long
    as YADE's; a 1-s sample can fall wholly into one of the host's slow spells, a 15-s one averages
    over them like YADE's).
  µs/DE-step = wall time of the timed steps / (N·steps). Reported: the median over the repetitions, the
  min–max spread, the ratio to fracas at the same thread count; links per DE (2·links/N) after the
  warm-up and intact links / damaged links at the end of each run (nothing should break).
Then fracas' per-stage report (sim.pipeline_report(), last repetition, warm-up + KF steps) for every
thread count, and with --yade-timing YADE's per-engine times of the K steps (O.timingEnabled, one
extra run each).

A noisy machine: the foreign load (CPUs kept busy by other processes during the K timed steps,
measured in the YADE worker for YADE) is reported for every sample; a J-thread sample counts as
contended when it exceeded the CPUs left free (CPUs - J) by more than --max-foreign: before each
sample the script waits up to --max-wait s for the machine to be below that, and retries a
contended sample (up to --tries). Results: --json PATH
(default /tmp/cohesive_vs_yade_N.json).
"""

import argparse
import datetime
import json
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import fracas

SCRIPT = os.path.abspath(sys.argv[0])  # __file__ is /usr/bin/yade under execfile
RANGE = 1.2
DAMPING = 0.2
DENSITY = 2400.0
FRACAS_MAT = dict(young=30e9, poisson=0.2, density=DENSITY, alpha=3.0, beta=1.0, gamma=1.0, tensileStrength=3e6,
                  cohesion=10e6, frictionAngle=0.5, softening=1.0, residualFrictionAngle=0.5, interactionRange=RANGE)
CPM_MAT = dict(young=75e9, poisson=1.0 / 3.0, density=DENSITY, sigmaT=3e6, epsCrackOnset=4e-5, relDuctility=30.0,
               frictionAngle=math.atan(0.8))
JCFPM_MAT = dict(young=117.8e9, poisson=1.0 / 3.0, density=DENSITY, tensileStrength=3e6, cohesion=10e6,
                 frictionAngle=0.5)


def parse():
    p = argparse.ArgumentParser(prog="cohesive_vs_yade.py", description=__doc__.split("\n")[0])
    p.add_argument("N", nargs="?", type=int, default=50000, help="about this many DEs (default 50000)")
    p.add_argument("K", nargs="?", type=int, default=100, help="timed steps (default 100)")
    p.add_argument("REPS", nargs="?", type=int, default=3, help="repetitions (default 3)")
    p.add_argument("--threads", default="1,2", help="thread counts, comma-separated (default 1,2)")
    p.add_argument("--codes", default="fracas,cpm,jcfpm", help="codes to time (default fracas,cpm,jcfpm)")
    p.add_argument("--fracas-steps", type=int, default=None,
                   help="timed fracas steps per sample (default 10·K, see the docstring)")
    p.add_argument("--warmup", type=int, default=5, help="untimed steps after the link-making one (default 5)")
    p.add_argument("--packing", default=None, help="packing file (.npz, default /tmp/cohesive_vs_yade_N.npz)")
    p.add_argument("--yade-timing", action="store_true", help="also YADE's per-engine times (extra runs)")
    p.add_argument("--max-foreign", type=float, default=0.3,
                   help="a J-thread sample is contended when other processes kept more than (CPUs - J) + this many "
                        "CPUs busy on average during it: it is retried, up to --tries (default 0.3)")
    p.add_argument("--tries", type=int, default=2, help="tries per sample (default 2)")
    p.add_argument("--max-wait", type=float, default=5,
                   help="before each sample wait at most this long [s] for the machine to be that quiet (default 5)")
    p.add_argument("--json", default=None, help="results file (default /tmp/cohesive_vs_yade_N.json)")
    p.add_argument("--worker", default=None, help=argparse.SUPPRESS)  # internal: one YADE run (cpm|jcfpm)
    p.add_argument("--timing", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--dt", type=float, default=None, help=argparse.SUPPRESS)
    return p.parse_args(sys.argv[1:])


# ---------------------------------------------------------------- packing
def make_packing(n_target, path):
    rng = np.random.default_rng(12345)
    d = 2e-3
    a = d * math.sqrt(2.0)
    c = (n_target / 4.0) ** (1.0 / 3.0)
    best = None
    for nx in range(max(1, int(c) - 1), int(c) + 3):
        for nz in range(max(1, int(c) - 1), int(c) + 3):
            n = 4 * nx * nx * nz
            if best is None or abs(n - n_target) < abs(best[0] - n_target):
                best = (n, nx, nz)
    _, nx, nz = best
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(nx), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    pos = ((g[:, None, :] + basis[None]) * a).reshape(-1, 3)
    pos += rng.uniform(-1.0, 1.0, pos.shape) * 0.015 * d
    radius = 0.5 * d * rng.uniform(0.9, 1.0, len(pos))
    vel = np.zeros_like(pos)
    moving = rng.random(len(pos)) < 0.25
    vel[moving] = rng.uniform(-0.05, 0.05, (int(moving.sum()), 3))
    # expected links: pairs with D <= RANGE·(Ra + Rb), brute force over a cell grid via sorting
    links = count_pairs(pos, radius, RANGE)
    dt_p = min(radius.min() * math.sqrt(DENSITY / m["young"]) for m in (FRACAS_MAT, CPM_MAT, JCFPM_MAT))
    np.savez(path, pos=pos, radius=radius, vel=vel, cells=np.array([nx, nx, nz]), expected_links=links, dt_pwave=dt_p)
    return path


def count_pairs(pos, radius, rng_factor):
    try:
        from scipy.spatial import cKDTree
    except ImportError:
        return -1
    pr = cKDTree(pos).query_pairs(rng_factor * 2 * radius.max(), output_type="ndarray")
    dist = np.linalg.norm(pos[pr[:, 1]] - pos[pr[:, 0]], axis=1)
    return int((dist <= rng_factor * (radius[pr[:, 0]] + radius[pr[:, 1]])).sum())


# ---------------------------------------------------------------- fracas
def fracas_scene(pk):
    sc = fracas.Scene()
    m = sc.add_concrete_material(**FRACAS_MAT, name="concrete")
    sc.add_spheres(pk["pos"], pk["radius"], m, vel=pk["vel"])
    sc.damping = DAMPING
    sc.gravity = (0.0, 0.0, 0.0)
    return sc


def fracas_run(args, scene, dt, j):
    sim = fracas.Simulation(scene, dt, threads=j, track_energy=False)
    sim.run(args.warmup + 1)
    links0 = sim.num_links
    b0 = sim.neighbour_builds
    (_, wall), foreign = measured(lambda: timed(lambda: sim.run(args.fracas_steps)))
    intact, total = sim.num_links
    ln = sim.links()
    softened = int(np.sum(np.abs(ln["d0"] - ln["d_init"]) > 0))
    return dict(wall=wall, foreign=foreign, links=links0[1], intact_start=links0[0], intact_end=intact, damaged=softened,
                contacts=sum(sim.num_contacts), neighbour_builds=sim.neighbour_builds - b0), sim


# ---------------------------------------------------------------- YADE (worker subprocess)
def yade_worker(args):
    from yade import (O, CpmMat, JCFpmMat, ForceResetter, InsertionSortCollider, InteractionLoop, Bo1_Sphere_Aabb,
                      Ig2_Sphere_Sphere_ScGeom, Ip2_CpmMat_CpmMat_CpmPhys, Law2_ScGeom_CpmPhys_Cpm,
                      Ip2_JCFpmMat_JCFpmMat_JCFpmPhys, Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM,
                      NewtonIntegrator, Vector3, utils)
    pk = np.load(args.packing)
    O.reset()
    if args.worker == "cpm":
        mat = O.materials.append(CpmMat(**CPM_MAT))
        ip2, law2 = Ip2_CpmMat_CpmMat_CpmPhys(), Law2_ScGeom_CpmPhys_Cpm()
    else:
        mat = O.materials.append(JCFpmMat(**JCFPM_MAT))
        ip2 = Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1)
        law2 = Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM()
    bodies = [utils.sphere(Vector3(*p), float(r), material=mat) for p, r in zip(pk["pos"], pk["radius"])]
    ids = O.bodies.append(bodies)
    for i, v in zip(ids, pk["vel"]):
        if v.any():
            O.bodies[i].state.vel = Vector3(*v)
    bo1 = Bo1_Sphere_Aabb(aabbEnlargeFactor=RANGE)
    ig2 = Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=RANGE)
    O.engines = [ForceResetter(), InsertionSortCollider([bo1]), InteractionLoop([ig2], [ip2], [law2]),
                 NewtonIntegrator(damping=DAMPING, gravity=(0, 0, 0))]
    O.dt = args.dt
    O.timingEnabled = bool(args.timing)
    t0 = time.perf_counter()
    O.step()  # t = 0: the links
    t_links = time.perf_counter() - t0
    bo1.aabbEnlargeFactor = ig2.interactionDetectionFactor = 1.0
    O.run(args.warmup, True)

    def census():
        real = coh = dam = 0
        for i in O.interactions:
            if not i.isReal:
                continue
            real += 1
            if i.phys.isCohesive:
                coh += 1
            if args.worker == "cpm" and i.phys.omega > 0:
                dam += 1
        return real, coh, dam

    real0, coh0, _ = census()
    if args.timing:
        from yade import timing
        timing.reset()  # per-engine times of the K timed steps only
    col = O.engines[1]
    na0 = col.numAction
    (_, wall), foreign = measured(lambda: timed(lambda: O.run(args.K, True)))
    real1, coh1, dam1 = census()
    res = dict(wall=wall, foreign=foreign, links=coh0, real_start=real0, intact_end=coh1, real_end=real1, damaged=dam1,
               collider_runs=col.numAction - na0, t_links=t_links, n=len(ids), omp_threads=O.numThreads)
    if args.worker == "jcfpm":
        res["cracks"] = law2.nbTensCracks + law2.nbShearCracks
    if args.timing:
        res["engines"] = [(type(e).__name__, e.execTime * 1e-9) for e in O.engines]
    print("RESULT " + json.dumps(res), flush=True)


def yade_run(args, code, j, dt, timing=False):
    cmd = [sys.executable, "/usr/bin/yade", "-n", f"-j{j}", "-x", SCRIPT, str(args.N), str(args.K), "1", "--worker", code,
           "--packing", args.packing, "--warmup", str(args.warmup), "--dt", repr(dt)] + (["--timing"] if timing else [])
    out = subprocess.run(cmd, capture_output=True, text=True)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"YADE worker failed ({out.returncode}):\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")


# ---------------------------------------------------------------- noise
def busy_seconds():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = (v + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def own_seconds():
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def measured(fn):
    """(fn(), foreign load: CPUs kept busy on average by processes other than this one and its children)."""
    b0, o0, w0 = busy_seconds(), own_seconds(), time.perf_counter()
    r = fn()
    b1, o1, w1 = busy_seconds(), own_seconds(), time.perf_counter()
    return r, max(0.0, ((b1 - b0) - (o1 - o0)) / (w1 - w0))


def timed(fn):
    t0 = time.perf_counter()
    r = fn()
    return r, time.perf_counter() - t0


def wait_quiet(limit, max_wait):
    t0 = time.time()
    while True:
        _, foreign = measured(lambda: time.sleep(1.0))
        if foreign <= limit or time.time() - t0 > max_wait:
            return time.time() - t0, foreign


# ---------------------------------------------------------------- main
LAW = {"fracas": "concrete (Hentz 2004)", "cpm": "CPM (Law2_ScGeom_CpmPhys_Cpm)",
       "jcfpm": "JCFpm (Law2_..._JointedCohesiveFrictionalPM)"}
NAME = {"fracas": "fracas", "cpm": "YADE", "jcfpm": "YADE"}


def main():
    args = parse()
    if args.packing is None:
        args.packing = f"/tmp/cohesive_vs_yade_{args.N}.npz"
    if args.worker:
        yade_worker(args)
        return
    if args.json is None:
        args.json = f"/tmp/cohesive_vs_yade_{args.N}.json"
    if args.fracas_steps is None:
        args.fracas_steps = 10 * args.K
    threads = [int(t) for t in args.threads.split(",")]
    codes = args.codes.split(",")
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")
    core = fracas._core.__file__
    built = datetime.datetime.fromtimestamp(os.path.getmtime(core), datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    head = subprocess.run(["git", "-C", os.path.dirname(SCRIPT), "log", "-1", "--format=%h %cd", "--date=format:%Y-%m-%d %H:%M"],
                          capture_output=True, text=True).stdout.strip()
    print(f"date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}")
    print(f"machine: {cpu}, {os.cpu_count()} logical CPUs")
    print(f"fracas {fracas.__version__} ({core}, built {built}); repository HEAD {head}")
    make_packing(args.N, args.packing)
    pk = dict(np.load(args.packing))
    n = len(pk["radius"])
    scene = fracas_scene(pk)
    probe = fracas.Simulation(scene, threads=1, track_energy=False)
    dt = 0.5 * min(probe.dt_crit, float(pk["dt_pwave"]))
    print(f"packing {args.packing}: {n} DEs (FCC {tuple(pk['cells'])} cells), {int((np.abs(pk['vel']).sum(1) > 0).sum())} "
          f"moving; expected links (D <= {RANGE}·(Ra+Rb)) {int(pk['expected_links'])} = "
          f"{2 * int(pk['expected_links']) / n:.3f} per DE")
    print(f"dt = {dt:.4e} s (fracas dt_crit {probe.dt_crit:.4e} s, smallest p-wave step {float(pk['dt_pwave']):.4e} s); "
          f"fracas links at t = 0: {probe.num_links[1]}")
    del probe
    print(f"timing: 1 link step + {args.warmup} warm-up steps, then K = {args.K} steps (fracas {args.fracas_steps}), "
          f"{args.REPS} repetitions, threads {threads}, codes {codes}", flush=True)

    configs = [(c, j) for j in threads for c in codes]
    samples = {c: [] for c in configs}
    extra = {c: [] for c in configs}
    last_sims = {}
    for rep in range(args.REPS):
        for cfg in configs:
            code, j = cfg
            limit = max(0, (os.cpu_count() or 1) - j) + args.max_foreign
            for attempt in range(args.tries):
                waited, _ = wait_quiet(limit, args.max_wait)
                if code == "fracas":
                    r, sim = fracas_run(args, scene, dt, j)
                else:
                    r = yade_run(args, code, j, dt)
                foreign = r["foreign"]
                if foreign <= limit or attempt == args.tries - 1:
                    break
                print(f"  (other processes kept {foreign:.2f} CPUs busy: retrying)", flush=True)
                sim = None
            if code == "fracas":
                last_sims[j] = sim
            us = 1e6 * r["wall"] / (n * (args.fracas_steps if code == "fracas" else args.K))
            samples[cfg].append(us)
            extra[cfg].append(r)
            info = (f"links {r['links']} ({2 * r['links'] / n:.3f}/DE), intact at end {r['intact_end']}, damaged {r['damaged']}")
            if code == "fracas":
                info += f", contacts {r['contacts']}, neighbour builds {r['neighbour_builds']}"
            else:
                info += (f", real interactions {r['real_start']}->{r['real_end']}, collider runs {r['collider_runs']}, "
                         f"OpenMP threads {r['omp_threads']}")
            print(f"  rep {rep + 1}  {code:6s} -j{j}  {us:8.4f} us/DE-step  ({r['wall']:.3f} s; {info}; "
                  f"foreign load {foreign:.2f})", flush=True)
            if code == "fracas":
                del sim

    med = {c: statistics.median(v) for c, v in samples.items()}
    limit = {c: max(0, (os.cpu_count() or 1) - c[1]) + args.max_foreign for c in configs}
    quiet = {c: [us for us, r in zip(samples[c], extra[c]) if r["foreign"] <= limit[c]] for c in configs}
    qmed = {c: statistics.median(v) for c, v in quiet.items() if v}
    table = ["| code | law | threads | links per DE | µs per DE-step, median | spread (min–max) | ratio vs fracas | "
             "foreign load (median) | uncontended samples: n, median, ratio vs fracas |",
             "|---|---|---|---|---|---|---|---|---|"]
    for cfg in configs:
        code, j = cfg
        v = samples[cfg]
        lpd = statistics.median(2 * r["links"] / n for r in extra[cfg])
        ref = ("fracas", j)
        ratio = f"{med[cfg] / med[ref]:.2f}" if ref in med else "–"
        fl = statistics.median(r["foreign"] for r in extra[cfg])
        q = f"{len(quiet[cfg])}"
        if cfg in qmed:
            q += f", {qmed[cfg]:.4f}" + (f", {qmed[cfg] / qmed[ref]:.2f}" if ref in qmed else ", –")
        table.append(f"| {NAME[code]} | {LAW[code]} | {j} | {lpd:.3f} | {med[cfg]:.4f} | {min(v):.4f}–{max(v):.4f} | "
                     f"{ratio} | {fl:.2f} | {q} |")
    print()
    print(f"Cohesive FCC block, {n} DEs, K = {args.K} steps (fracas {args.fracas_steps}), {args.REPS} repetitions, "
          f"dt = {dt:.4e} s "
          "(ratio = code / fracas at the same thread count: > 1 means slower than fracas; uncontended: samples "
          f"during which other processes kept <= CPUs - threads + {args.max_foreign} CPUs busy)")
    print("\n".join(table))
    for code in codes:
        if (code, 1) in med and (code, 2) in med:
            print(f"{code}: speed-up 1 -> 2 threads {med[(code, 1)] / med[(code, 2)]:.2f}" +
                  (f" (uncontended samples: {qmed[(code, 1)] / qmed[(code, 2)]:.2f})" if (code, 1) in qmed and (code, 2) in qmed
                   else ""))

    profiles = {}
    for j, sim in sorted(last_sims.items()):
        if sim is None:
            continue
        rep = sim.pipeline_report()
        profiles[f"fracas threads={j}"] = rep
        print(f"\nfracas per-stage report, threads={j} (last repetition, {args.warmup + 1} + {args.fracas_steps} steps):")
        print(rep)
    if args.yade_timing:
        for code in codes:
            if code == "fracas":
                continue
            for j in threads:
                r = yade_run(args, code, j, dt, timing=True)
                tot = sum(t for _, t in r["engines"])
                lines = [f"{nm:32s} {t:8.3f} s {100 * t / tot:6.1f}%  {1e6 * t / (n * args.K):8.4f} us/DE-step"
                         for nm, t in r["engines"]]
                profiles[f"YADE {code} -j{j}"] = "\n".join(lines)
                print(f"\nYADE {code} per-engine time, -j{j} (O.timingEnabled, the K steps, one extra run):")
                print("\n".join(lines))
    with open(args.json, "w") as f:
        json.dump(dict(cpu=cpu, fracas=core, head=head, n=n, K=args.K, fracas_steps=args.fracas_steps, reps=args.REPS, warmup=args.warmup, dt=dt,
                       expected_links=int(pk["expected_links"]), table=table, max_foreign=args.max_foreign,
                       samples={f"{c[0]} j{c[1]}": v for c, v in samples.items()},
                       extra={f"{c[0]} j{c[1]}": v for c, v in extra.items()}, profiles=profiles), f, indent=1)
    print(f"\nresults written to {args.json}")


main()
