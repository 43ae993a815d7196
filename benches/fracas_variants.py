"""fracas alone on a saved scene: what data layout and Verlet skin do to µs per DE-step.

Run with:  .venv/bin/python benches/fracas_variants.py [SCENE.fracas] [--steps K] [--reps R] [--threads 1,2]
           (default scene /tmp/pour_vs_yade_20000.fracas, written by benches/pour_vs_yade.py)

Variants of the same physical state (no change to fracas itself):
  given       the scene's own row order (YADE body ids: makeCloud's random order in space);
  sorted      the same spheres, rows permuted into Morton (Z-curve) order of cells of side
              2·Rmax, so that neighbours in space are neighbours in memory;
  skin=X·R    scene.verlet_skin = X·Rmean (fracas' default is 0.25·Rmean), given and sorted.
Each variant: fracas.Simulation(scene, threads=T, track_energy=False), 20 warm-up steps, K timed
steps; R interleaved repetitions; median µs/DE-step with the min–max spread, neighbour builds,
and the per-stage split of the last repetition (µs/DE-step per stage).
"""

import argparse
import os
import statistics
import time

import numpy as np

import fracas

SCRIPT_PATH = __file__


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


def busy_seconds():
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = (v + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def own_seconds():
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def measured(fn):
    b0, o0, w0 = busy_seconds(), own_seconds(), time.perf_counter()
    r = fn()
    b1, o1, w1 = busy_seconds(), own_seconds(), time.perf_counter()
    return r, max(0.0, ((b1 - b0) - (o1 - o0)) / (w1 - w0))


def wait_quiet(limit=0.25, max_wait=120):
    t0 = time.time()
    while time.time() - t0 < max_wait:
        _, f = measured(lambda: time.sleep(1.0))
        if f <= limit:
            break


def morton(cells):
    def spread(x):
        x = x.astype(np.uint64) & np.uint64(0x1FFFFF)
        x = (x | (x << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
        x = (x | (x << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
        x = (x | (x << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
        x = (x | (x << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
        x = (x | (x << np.uint64(2))) & np.uint64(0x1249249249249249)
        return x
    return spread(cells[:, 0]) | (spread(cells[:, 1]) << np.uint64(1)) | (spread(cells[:, 2]) << np.uint64(2))


def rebuilt(scene, order=None, skin=None):
    """A copy of scene (state read through a Simulation at step 0), rows in `order`."""
    sim = fracas.Simulation(scene, threads=1, track_energy=False)
    pos, vel, ang = sim.positions, sim.velocities, sim.angular_velocities
    r, m, ids = scene.radii, scene.masses, scene.ids
    if order is None:
        order = np.arange(len(r))
    out = fracas.Scene()
    mats = [out.add_material(**{k: v for k, v in mt.items()}) for mt in scene.materials]
    assert len(mats) == 1, "one material expected"
    inertia = 0.4 * (m * r * r)[:, None] * np.ones(3)
    out.add_spheres(pos[order], r[order], np.zeros(len(r), dtype=np.int64), vel=vel[order], angVel=ang[order],
                    mass=m[order], inertia=inertia[order], ids=ids[order])
    for w in scene.walls:
        out.add_wall(**w)
    out.gravity = scene.gravity
    out.damping = scene.damping
    out.dt = scene.dt
    out.verlet_skin = skin
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", default="/tmp/pour_vs_yade_20000.fracas")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--skins", default="0.5,1.0", help="extra skins, in mean radii (default 0.5,1.0)")
    args = ap.parse_args()
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")
    base = fracas.Scene.load(args.scene)
    r = base.radii
    pos = base.positions
    cells = np.floor((pos - pos.min(0)) / (2 * r.max())).astype(np.int64)
    order = np.argsort(morton(cells), kind="stable")
    rmean = float(r.mean())
    variants = {"given (skin 0.25R)": rebuilt(base), "sorted (skin 0.25R)": rebuilt(base, order)}
    for x in [float(v) for v in args.skins.split(",") if v]:
        variants[f"given, skin {x}R"] = rebuilt(base, None, x * rmean)
        variants[f"sorted, skin {x}R"] = rebuilt(base, order, x * rmean)
    n = len(r)
    threads = [int(t) for t in args.threads.split(",")]
    print(f"machine: {cpu}, {os.cpu_count()} logical CPUs; scene {args.scene}: {n} spheres")
    print(build_info())
    samples, info = {}, {}
    for rep in range(args.reps):
        for t in threads:
            for name, sc in variants.items():
                wait_quiet()
                sim = fracas.Simulation(sc, threads=t, track_energy=False)
                sim.run(20)
                b0 = sim.neighbour_builds
                wall, foreign = measured(lambda: _timed(sim, args.steps))
                us = 1e6 * wall / (n * args.steps)
                samples.setdefault((t, name), []).append(us)
                stages = {st["stage"]: 1e6 * st["seconds"] / (n * (args.steps + 20)) for st in sim.pipeline()}
                info[(t, name)] = (sim.neighbour_builds - b0, sum(sim.num_contacts), stages)
                print(f"  rep {rep + 1} threads {t} {name:22s} {us:7.4f} us/DE-step (builds {sim.neighbour_builds - b0},"
                      f" foreign load {foreign:.2f})", flush=True)
    print()
    stage_names = list(next(iter(info.values()))[2].keys())
    print("| threads | variant | us/DE-step median [min-max] | vs given | neighbour builds / K | "
          + " | ".join(stage_names) + " |")
    print("|" + "---|" * (5 + len(stage_names)))
    for t in threads:
        ref = statistics.median(samples[(t, "given (skin 0.25R)")])
        for name in variants:
            v = samples[(t, name)]
            b, c, st = info[(t, name)]
            print(f"| {t} | {name} | {statistics.median(v):.4f} [{min(v):.4f}-{max(v):.4f}] | "
                  f"{ref / statistics.median(v):.2f}x | {b} / {args.steps} | "
                  + " | ".join(f"{st[s]:.4f}" for s in stage_names) + " |")
    print("(stage columns: µs/DE-step of each pipeline stage, warm-up included, last repetition)")


def _timed(sim, steps):
    t0 = time.perf_counter()
    sim.run(steps)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
