"""Benchmark: a poured, settled packing of polydisperse spheres, fracas vs YADE, µs per DE-step.

Run with:  .venv/bin/yade -n -x benches/pour_vs_yade.py [N [K [REPS]]] [options]
           (defaults N = 20000 spheres, K = 500 timed steps, REPS = 3 repetitions)

Scene: the one of yade_plugin/crosscheck/pour.py, scaled to N spheres — a makeCloud of radii
4 mm ± 30 % (seed 1), random velocities ~1 m/s and spins ~20 rad/s (seed 2), FrictMat
(E = 1e7 Pa, ν = 0.3, φ = 0.5 rad, ρ = 2600), a floor and four side walls, gravity, YADE's
damping 0.2, dt = 0.5·PWaveTimeStep. The box keeps pour.py's height (0.13 m) and packing
fraction of the cloud; its sides grow as √(N/2000), so that N = 20000 settles into a layer
~8 mean diameters deep.

1. Settling (not timed): the cloud is poured and settled by fracas (fast; --settle-with-yade
   makes YADE do it instead) until >= 95 % of the spheres touch something and the mean speed
   is < 5 mm/s (or --settle-max steps): a settling heap, in which some spheres thrown up by
   the pour are still bouncing (max |v| ~ 2.5 m/s for N = 20000). With --rest it goes on
   until max |v| < 0.05 m/s as well: a heap at rest. The state (positions, velocities, spins) is written
   back into O and saved to --state (default /tmp/pour_vs_yade_N.npz; reused if present and
   made with the same N, --fresh rebuilds it).
2. Timing, REPS times, interleaved: each repetition runs, from that same saved state,
     - YADE in a fresh subprocess `yade -n -jJ` for J in --threads (OpenMP threads), K steps
       by O.run(K, True), without and (unless --no-yade-energy) with O.trackEnergy;
     - fracas in this process, fracas.Simulation(from_yade(O), threads=J, track_energy=E),
       sim.run(K), for E in (False, True).
   Both first do --warmup steps (default 20: YADE's first step creates every interaction,
   fracas' constructor builds its Verlet lists), then K timed steps. Neither starts with
   contact history (YADE's O holds no interaction at the saved state; fracas starts fresh).
   µs/DE-step = wall time / (N·K). The median over the repetitions is reported with the
   min–max spread, and the ratio YADE/fracas at the same thread count and energy setting.
3. The per-stage report of fracas (sim.pipeline_report()) for every thread count, energy off,
   and YADE's per-engine times (O.timingEnabled, one extra run per thread count, not timed).

A noisy machine: before each sample the script waits (up to --max-wait s) until other processes
keep <= --max-foreign CPUs busy, and retries a sample during which they did (up to --tries);
the foreign load of each kept sample is printed, and its median given in the table.

Machine-readable results: --json PATH (default /tmp/pour_vs_yade_N.json).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from yade import (O, FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop, Bo1_Sphere_Aabb,
                  Bo1_Wall_Aabb, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator,
                  Vector3, pack, utils)

import fracas
import fracas_yade

RMEAN = 0.004
SCRIPT = os.path.abspath(sys.argv[0])  # __file__ is /usr/bin/yade under execfile
SCRIPT_PATH = SCRIPT


def build_info():
    """Which fracas is measured: the loaded module's file time and the repository's HEAD."""
    import datetime
    import subprocess as sp

    core = fracas._core.__file__
    mtime = datetime.datetime.fromtimestamp(os.path.getmtime(core), datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    try:
        head = sp.run(["git", "-C", os.path.dirname(os.path.abspath(SCRIPT_PATH)), "log", "-1", "--format=%h %cd",
                       "--date=format:%Y-%m-%d %H:%M"], capture_output=True, text=True).stdout.strip()
    except OSError:
        head = "?"
    return f"fracas {fracas.__version__} ({core}, built {mtime}); repository HEAD {head or '?'}"


def parse():
    p = argparse.ArgumentParser(prog="pour_vs_yade.py", description=__doc__.split("\n")[0])
    p.add_argument("N", nargs="?", type=int, default=20000, help="number of spheres (default 20000)")
    p.add_argument("K", nargs="?", type=int, default=500, help="timed steps (default 500)")
    p.add_argument("REPS", nargs="?", type=int, default=3, help="repetitions (default 3)")
    p.add_argument("--threads", default="1,2", help="thread counts, comma-separated (default 1,2)")
    p.add_argument("--warmup", type=int, default=20, help="untimed steps before the timed ones (default 20)")
    p.add_argument("--state", default=None, help="settled state file (.npz)")
    p.add_argument("--fresh", action="store_true", help="rebuild the settled state even if the file exists")
    p.add_argument("--settle-with-yade", action="store_true", help="settle with YADE instead of fracas")
    p.add_argument("--settle-max", type=int, default=60000, help="most settling steps (default 60000)")
    p.add_argument("--rest", action="store_true",
                   help="settle further, until max |v| < 0.05 m/s too (no sphere still bouncing); "
                        "state file /tmp/pour_vs_yade_N_rest.npz")
    p.add_argument("--no-yade-energy", action="store_true", help="skip YADE runs with O.trackEnergy")
    p.add_argument("--no-yade", action="store_true", help="time fracas only")
    p.add_argument("--no-profile", action="store_true", help="skip the per-stage/per-engine profiles")
    p.add_argument("--omp-passive", action="store_true", help="run YADE with OMP_WAIT_POLICY=PASSIVE")
    p.add_argument("--max-foreign", type=float, default=0.25,
                   help="retry a sample (up to --tries times) while other processes kept more CPUs busy than this "
                        "on average during it (default 0.25)")
    p.add_argument("--tries", type=int, default=3, help="tries per sample (default 3)")
    p.add_argument("--max-wait", type=float, default=120,
                   help="before each sample, wait at most this long [s] for the machine to be quiet (default 120)")
    p.add_argument("--json", default=None, help="results file (default /tmp/pour_vs_yade_N.json)")
    # internal: one YADE timing in a subprocess
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--energy", type=int, default=0, help=argparse.SUPPRESS)
    p.add_argument("--timing", action="store_true", help=argparse.SUPPRESS)
    return p.parse_args(sys.argv[1:])


def build(n):
    """pour.py's scene with n spheres (box sides scaled by √(n/2000)); returns sphere ids."""
    O.reset()
    mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600))
    side = 0.12 * (n / 2000.0) ** 0.5
    sp = pack.SpherePack()
    sp.makeCloud((0, 0, 0.002), (side, side, 0.13), rMean=RMEAN, rRelFuzz=0.3, num=n, seed=1)
    sp.toSimulation(material=mat)
    for ax, pos, sense in ((2, 0.0, 1), (0, 0.0, 1), (0, side, -1), (1, 0.0, 1), (1, side, -1)):
        O.bodies.append(utils.wall(pos, axis=ax, sense=sense, material=mat))
    rng = np.random.default_rng(2)
    for b in O.bodies:
        if isinstance(b.shape, utils.Sphere):
            b.state.vel = Vector3(*rng.normal(0, 1.0, 3))
            b.state.angVel = Vector3(*rng.normal(0, 20, 3))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], label="collider"),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=0.2, gravity=(0, 0, -9.81)),
    ]
    O.dt = 0.5 * utils.PWaveTimeStep()
    return side, [b.id for b in O.bodies if isinstance(b.shape, utils.Sphere)]


def set_state(ids, st):
    for k, i in enumerate(ids):
        s = O.bodies[i].state
        s.pos = Vector3(*st["pos"][k])
        s.vel = Vector3(*st["vel"][k])
        s.angVel = Vector3(*st["angVel"][k])


def get_state(ids):
    g = lambda f: np.array([tuple(getattr(O.bodies[i].state, f)) for i in ids])  # noqa: E731
    return dict(pos=g("pos"), vel=g("vel"), angVel=g("angVel"))


def describe(ids, sim=None):
    """Fraction of spheres touching something, mean speed, contacts (fracas if sim given)."""
    if sim is not None:
        touching = float(np.mean(np.linalg.norm(sim.forces, axis=1) > 0))
        vn = np.linalg.norm(sim.velocities, axis=1)
        c = sim.num_contacts
        return touching, float(vn.mean()), c[0] + c[1], float(vn.max())
    inter = [i for i in O.interactions if i.isReal]
    touched = set()
    for i in inter:
        touched.add(i.id1)
        touched.add(i.id2)
    touching = sum(1 for i in ids if i in touched) / len(ids)
    vn = np.array([O.bodies[i].state.vel.norm() for i in ids])
    return touching, float(vn.mean()), len(inter), float(vn.max())


def settle(args, ids):
    chunk = 2000
    steps = 0
    t0 = time.perf_counter()
    sim = None if args.settle_with_yade else fracas.Simulation(fracas_yade.from_yade(O), threads=2, track_energy=False)
    print(f"settling with {'YADE' if sim is None else 'fracas (2 threads)'}: step  touching  mean|v| [m/s]  contacts"
          "  max|v| [m/s]")
    while steps < args.settle_max:
        if sim is None:
            O.run(chunk, True)
        else:
            sim.run(chunk)
        steps += chunk
        touching, speed, nc, vmax = describe(ids, sim)
        print(f"  {steps:7d}  {touching:7.3f}  {speed:12.3e}  {nc:8d}  {vmax:10.3e}", flush=True)
        if touching >= 0.95 and speed < 5e-3 and (not args.rest or vmax < 0.05):
            break
    if sim is not None:
        fracas_yade.to_yade(sim, O)
        O.interactions.clear()
    else:
        O.interactions.clear()
    print(f"settled after {steps} steps ({steps * O.dt:.3f} s simulated) in {time.perf_counter() - t0:.1f} s wall")
    return steps


def yade_worker(args):
    st = np.load(args.state)
    _, ids = build(args.N)
    set_state(ids, st)
    O.dt = float(st["dt"])
    O.trackEnergy = bool(args.energy)
    O.timingEnabled = bool(args.timing)
    O.run(args.warmup, True)
    col = O.engines[1]
    na0 = col.numAction
    t0 = time.perf_counter()
    O.run(args.K, True)
    wall = time.perf_counter() - t0
    res = dict(wall=wall, collider_runs=col.numAction - na0, interactions=sum(1 for i in O.interactions if i.isReal),
               omp=col.ompThreads if hasattr(col, "ompThreads") else None)
    if args.timing:
        res["engines"] = [(type(e).__name__, e.execTime * 1e-9) for e in O.engines]
    print("RESULT " + json.dumps(res), flush=True)


def busy_seconds():
    """CPU seconds spent busy by the whole machine (all CPUs, steal included) since boot."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = (v + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def own_seconds():
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def measured(fn):
    """Runs fn() and returns (its result, foreign load): the CPUs kept busy on average by other
    processes (not this one nor its children) during the call."""
    b0, o0, w0 = busy_seconds(), own_seconds(), time.perf_counter()
    r = fn()
    b1, o1, w1 = busy_seconds(), own_seconds(), time.perf_counter()
    return r, max(0.0, ((b1 - b0) - (o1 - o0)) / (w1 - w0))


def wait_quiet(limit, max_wait):
    """Waits (1 s windows, at most max_wait s) until other processes keep <= limit CPUs busy."""
    t0 = time.time()
    while True:
        _, foreign = measured(lambda: time.sleep(1.0))
        if foreign <= limit or time.time() - t0 > max_wait:
            return time.time() - t0


def yade_run(args, j, energy, timing=False):
    exe = os.path.join(os.path.dirname(sys.executable), "yade")
    if not os.path.exists(exe):
        exe = "yade"
    cmd = [exe, "-n", f"-j{j}", "-x", SCRIPT, str(args.N), str(args.K), "1", "--worker", "--state", args.state,
           "--warmup", str(args.warmup), "--energy", str(int(energy))] + (["--timing"] if timing else [])
    env = dict(os.environ)
    if args.omp_passive:
        env["OMP_WAIT_POLICY"] = "PASSIVE"
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"YADE worker failed ({out.returncode}):\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")


def fracas_run(args, scene, j, energy):
    sim = fracas.Simulation(scene, threads=j, track_energy=energy)
    sim.run(args.warmup)
    b0 = sim.neighbour_builds
    t0 = time.perf_counter()
    sim.run(args.K)
    wall = time.perf_counter() - t0
    c = sim.num_contacts
    return dict(wall=wall, neighbour_builds=sim.neighbour_builds - b0, contacts=c[0] + c[1]), sim


def main():
    args = parse()
    if args.state is None:
        args.state = f"/tmp/pour_vs_yade_{args.N}{'_rest' if args.rest else ''}.npz"
    if args.worker:
        yade_worker(args)
        return
    if args.json is None:
        args.json = f"/tmp/pour_vs_yade_{args.N}{'_rest' if args.rest else ''}.json"
    threads = [int(t) for t in args.threads.split(",")]
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")
    print(f"machine: {cpu}, {os.cpu_count()} logical CPUs")
    print(build_info())
    side, ids = build(args.N)
    n = len(ids)
    print(f"{n} spheres (asked {args.N}), box {side:.3f} x {side:.3f} m, dt = {O.dt:.4e} s")
    settled = 0
    if os.path.exists(args.state) and not args.fresh:
        st = np.load(args.state)
        if len(st["pos"]) == n and float(st["dt"]) == O.dt:
            set_state(ids, st)
            settled = int(st["settle_steps"])
            print(f"state read from {args.state} (settled {settled} steps)")
        else:
            st = None
    else:
        st = None
    if st is None:
        settled = settle(args, ids)
        np.savez(args.state, dt=O.dt, settle_steps=settled, **get_state(ids))
        print(f"state saved to {args.state}")
    scene = fracas_yade.from_yade(O)
    scene_file = os.path.splitext(args.state)[0] + ".fracas"
    scene.save(scene_file)
    print(f"the same state as a fracas scene: {scene_file} (for target/release/fracas and benches/fracas_variants.py)")
    probe = fracas.Simulation(scene, threads=1, track_energy=False)
    probe.run(1)
    touching, speed, nc, _ = describe(ids, probe)
    vn = np.linalg.norm(probe.velocities, axis=1)
    print(f"state: {touching:.3f} of the spheres touch something, mean |v| = {speed:.2e} m/s, max |v| = {vn.max():.2f} m/s"
          f" ({int((vn > 0.1).sum())} spheres faster than 0.1 m/s, highest z {probe.positions[:, 2].max():.3f} m), "
          f"{nc} contacts ({nc / n:.2f} per sphere); fracas dt/dt_crit = {probe.dt / probe.dt_crit:.3f}")
    print(f"timing: warm-up {args.warmup} steps, then K = {args.K} steps, {args.REPS} repetitions, threads {threads}")

    configs = []
    for j in threads:
        if not args.no_yade:
            configs.append(("YADE", j, False))
            if not args.no_yade_energy:
                configs.append(("YADE", j, True))
        configs.append(("fracas", j, False))
        configs.append(("fracas", j, True))
    samples = {c: [] for c in configs}
    extra = {c: [] for c in configs}
    last_sims = {}
    for rep in range(args.REPS):
        for c in configs:
            code, j, e = c
            for attempt in range(args.tries):
                waited = wait_quiet(args.max_foreign, args.max_wait)
                if waited > 2:
                    print(f"  (waited {waited:.0f} s for other processes to quieten)", flush=True)
                if code == "YADE":
                    r, foreign = measured(lambda: yade_run(args, j, e))
                else:
                    (r, sim), foreign = measured(lambda: fracas_run(args, scene, j, e))
                if foreign <= args.max_foreign:
                    break
                print(f"  (other processes kept {foreign:.2f} CPUs busy: retrying)", flush=True)
            if code == "fracas" and not e:
                last_sims[j] = sim
            r["foreign"] = foreign
            us = 1e6 * r["wall"] / (n * args.K)
            samples[c].append(us)
            extra[c].append(r)
            info = (f"collider runs {r['collider_runs']}, interactions {r['interactions']}" if code == "YADE"
                    else f"neighbour builds {r['neighbour_builds']}, contacts {r['contacts']}")
            print(f"  rep {rep + 1}  {code:6s} threads {j}  energy {'on ' if e else 'off'}  {us:8.4f} us/DE-step"
                  f"  ({r['wall']:.3f} s; {info}; foreign load {foreign:.2f} CPUs)", flush=True)

    med = {c: statistics.median(v) for c, v in samples.items()}
    print()
    print(f"Poured packing, {n} spheres, {nc} contacts, K = {args.K} steps, {args.REPS} repetitions: "
          "median [min-max] us/DE-step")
    print("| code   | threads | energy tracking | us/DE-step median [min-max] | YADE/fracas | foreign load |")
    print("|--------|---------|-----------------|-----------------------------|-------------|--------------|")
    for c in configs:
        code, j, e = c
        v = samples[c]
        ratio = ""
        if code == "fracas":
            ref = ("YADE", j, e) if ("YADE", j, e) in med else ("YADE", j, False)
            if ref in med:
                ratio = f"{med[ref] / med[c]:.1f}x" + ("" if ref[2] == e else " (vs YADE energy off)")
        fl = statistics.median(r["foreign"] for r in extra[c])
        print(f"| {code:6s} | {j:7d} | {'on' if e else 'off':15s} | {med[c]:8.4f} [{min(v):.4f}-{max(v):.4f}]"
              f"{'':6s} | {ratio:11s} | {fl:12.2f} |")
    for code in (["YADE"] if not args.no_yade else []) + ["fracas"]:
        if (code, 1, False) in med and (code, 2, False) in med:
            print(f"{code}: speed-up 1 -> 2 threads (energy off) {med[(code, 1, False)] / med[(code, 2, False)]:.2f}")

    profiles = {}
    if not args.no_profile:
        for j, sim in sorted(last_sims.items()):
            rep = sim.pipeline_report()
            profiles[f"fracas threads={j}"] = rep
            print(f"\nfracas per-stage report, threads={j}, energy off (warm-up + K steps of the last repetition):")
            print(rep)
        if not args.no_yade:
            for j in threads:
                r = yade_run(args, j, False, timing=True)
                tot = sum(t for _, t in r["engines"])
                lines = [f"{name:40s} {t:9.3f} s {100 * t / tot:6.1f}%  {1e6 * t / (n * (args.K + args.warmup)):8.4f} us/DE-step"
                         for name, t in r["engines"]]
                profiles[f"YADE -j{j}"] = "\n".join(lines)
                print(f"\nYADE per-engine time, -j{j}, O.timingEnabled (warm-up + K steps, one extra run):")
                print("\n".join(lines))
    with open(args.json, "w") as f:
        json.dump(dict(cpu=cpu, build=build_info(), n=n, K=args.K, reps=args.REPS, warmup=args.warmup, settle_steps=settled,
                       contacts=nc, touching=touching, mean_speed=speed, dt=O.dt,
                       samples={f"{c[0]} j{c[1]} e{int(c[2])}": v for c, v in samples.items()},
                       extra={f"{c[0]} j{c[1]} e{int(c[2])}": v for c, v in extra.items()},
                       profiles=profiles), f, indent=1)
    print(f"\nresults written to {args.json}")


main()
