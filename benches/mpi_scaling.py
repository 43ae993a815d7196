"""Strong scaling of `mpirun -np P fracas run` on the cohesive block of BENCHMARKS.md (FCC, 50 688
DEs, 11.5 links per DE, a quarter of the DEs moving at up to 0.05 m/s: nothing breaks).

    python benches/mpi_scaling.py [--ranks 1,2] [--steps 300] [--repeats 3] [--threads 1] [--out DIR]

P = 1 is the serial binary (no MPI); P > 1 runs under mpirun (--oversubscribe --bind-to core when
P fits the cores, --bind-to none otherwise). For each P it prints the median over the repeats of
the step-loop time per DE-step (outputs excluded), the speed-up and efficiency against P = 1, the
ghosts per owned DE, the ghost-update bytes per step (all ranks), and the decompositions. On a
16-core machine: `python benches/mpi_scaling.py --ranks 1,2,4,8,16`. Results also go to
DIR/mpi_scaling.json.
"""

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
FRACAS = os.path.join(ROOT, "target", "release", "fracas")


def block(path, cells=(24, 24, 22), d=2e-3, seed=12345):
    import fracas

    rng = np.random.default_rng(seed)
    a = d * np.sqrt(2)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    ijk = np.stack(np.meshgrid(*[np.arange(c) for c in cells], indexing="ij"), -1).reshape(-1, 3)
    pos = ((ijk[:, None, :] + basis[None]) * a).reshape(-1, 3) + 0.015 * d * rng.uniform(-1, 1, (len(ijk) * 4, 3))
    r = rng.uniform(0.9e-3, 1.0e-3, len(pos))
    vel = np.zeros_like(pos)
    moving = rng.random(len(pos)) < 0.25
    vel[moving] = rng.uniform(-0.05, 0.05, (moving.sum(), 3))
    sc = fracas.Scene()
    m = sc.add_concrete_material(young=30e9, poisson=0.2, density=2400, alpha=3.0, beta=1.0, gamma=1.0,
                                 tensileStrength=3e6, cohesion=10e6, frictionAngle=0.5, softening=1.0,
                                 residualFrictionAngle=0.5, interactionRange=1.2)
    sc.add_spheres(pos, r, m, vel=vel)
    sc.damping = 0.2
    sc.save(path)
    return len(pos)


def run(p, scene, steps, threads, out):
    cmd = [FRACAS, "run", scene, "--steps", str(steps), "--out", out, "--vtk-every", str(10 * steps), "--no-energy",
           "--threads", str(threads)]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", RAYON_NUM_THREADS=str(threads))
    if p > 1:
        bind = "core" if p * threads <= (os.cpu_count() or 1) else "none"
        cmd = ["mpirun", "--oversubscribe", "--bind-to", bind, "-np", str(p)] + cmd
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        sys.exit(f"P = {p} failed:\n{r.stdout}\n{r.stderr}")
    res = {"wall_total": time.perf_counter() - t0}
    m = re.search(r"\(([\d.]+) us per DE-step\)", r.stdout)
    res["us_per_de_step"] = float(m.group(1))
    rows = [l.split() for l in r.stdout.splitlines() if re.match(r"^\s+\d+\s+\d+\s+\d+", l)]
    if rows:
        res["owned"] = [int(x[1]) for x in rows]
        res["ghosts"] = [int(x[2]) for x in rows]
        res["decompositions"] = int(rows[0][3])
        res["ghost_bytes_per_step"] = sum(float(x[5]) for x in rows)
        res["compute_s"] = [float(x[8]) for x in rows]
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="/tmp/fracas_mpi_scaling")
    a = ap.parse_args()
    ranks = [int(x) for x in a.ranks.split(",")]
    os.makedirs(a.out, exist_ok=True)
    scene = os.path.join(a.out, "block.fracas")
    n = block(scene)
    print(f"cohesive block: {n} DEs, {a.steps} steps, {a.repeats} repeats, {a.threads} thread(s) per rank, "
          f"{os.cpu_count()} CPUs; mpirun: {shutil.which('mpirun')}")
    results = {}
    for rep in range(a.repeats):  # interleaved, so that drifts of the host hit every P alike
        for p in ranks:
            results.setdefault(p, []).append(run(p, scene, a.steps, a.threads, os.path.join(a.out, f"np{p}")))
    t1 = statistics.median(x["us_per_de_step"] for x in results[ranks[0]]) * ranks[0]
    print("| ranks | µs per DE-step (median) | all samples | speed-up | efficiency | ghosts per owned DE | "
          "ghost bytes per step (all ranks) | decompositions |")
    print("|---|---|---|---|---|---|---|---|")
    table = []
    for p in ranks:
        us = [x["us_per_de_step"] for x in results[p]]
        med = statistics.median(us)
        last = results[p][-1]
        gpo = sum(last.get("ghosts", [0])) / max(1, sum(last.get("owned", [n])))
        gb = last.get("ghost_bytes_per_step", 0.0)
        row = dict(ranks=p, us=med, samples=us, speedup=t1 / med, efficiency=t1 / (p * med), ghosts_per_owned=gpo,
                   ghost_bytes=gb, decompositions=last.get("decompositions", 0))
        table.append(row)
        print(f"| {p} | {med:.4f} | {', '.join(f'{x:.4f}' for x in us)} | {row['speedup']:.2f} | {row['efficiency']:.2f} | "
              f"{gpo:.3f} | {gb:.0f} | {row['decompositions']} |")
    with open(os.path.join(a.out, "mpi_scaling.json"), "w") as f:
        json.dump(dict(n=n, steps=a.steps, threads=a.threads, table=table, raw={str(k): v for k, v in results.items()}), f,
                  indent=1)


if __name__ == "__main__":
    main()
