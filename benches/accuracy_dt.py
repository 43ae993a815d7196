"""What accuracy costs in time: head-on collisions of two equal spheres versus dt/dt_crit.

Run with:  .venv/bin/python benches/accuracy_dt.py [--pairs P] [--threads T] [--ratios 0.05,0.1,...]

Scene: P (default 10000) independent pairs of equal spheres (R = 10 mm, E = 1e7 Pa, ν = 0.3,
ρ = 2600 kg/m³, friction angle 0.5 rad), no gravity, no damping, laid on a grid in the y–z
plane 3R apart, so that no two pairs ever interact. Each pair approaches head-on along x at
v_rel = 1 m/s; its initial gap is g0 + φ·v_rel·dt with φ = (p + ½)/P, so that the phases of the
first contact step relative to the step grid cover [0, 1) uniformly. The motion is exactly
along x (no tangential velocity: friction plays no part).

Exact solution (linear spring, kn = E·R for equal spheres, m* = m/2):
  duration t_c = π·sqrt(m*/kn), restitution e = 1.
Measured per pair from the straight lines the pair follows before and after the contact
(velocities are constant there, so this is the exact interpolation of the overlap sign change
between steps): entry t_in = (d_0 − 2R)/v_in, exit t_out = t_end − (d_end − 2R)/v_out,
duration t_out − t_in, e = v_out/v_in. Also given: the leapfrog's own prediction of the
duration, the half period π/ω̃ with ω̃ = (2/dt)·asin(ω·dt/2), ω = sqrt(kn/m*), and the
naive duration (steps with the contact in force) × dt.

dt_crit is that of a first Simulation with the default dt; each run is
fracas.Simulation(scene, dt=ratio·dt_crit, threads=T, track_energy=False) for a fixed
simulated time (1.3·t_c + dt_crit, the same for every ratio, long enough for every pair to
separate), timed by repeating sim.run(steps) on fresh simulations (>= --reps times and >= 0.5 s
in all): median wall time per run and µs per DE-step = wall / (2P · steps). "foreign load": the
CPUs kept busy on average by other processes during the timing (a noisy-machine check: each
timing waits for a quiet machine first and is retried while that load exceeds --max-foreign).
"""

import argparse
import json
import math
import os
import statistics
import time

import numpy as np

import fracas

R = 0.01
YOUNG = 1e7
DENSITY = 2600.0
V_REL = 1.0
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


def build(pairs, dt_for_phases):
    """The scene; gaps spread the first contact over one step of length dt_for_phases."""
    side = int(math.ceil(math.sqrt(pairs)))
    p = np.arange(pairs)
    y = 3 * R * (p % side)
    z = 3 * R * (p // side)
    phase = (p + 0.5) / pairs
    gap = 1e-7 * R + phase * V_REL * dt_for_phases
    pos = np.zeros((2 * pairs, 3))
    vel = np.zeros((2 * pairs, 3))
    pos[0::2, 0] = -(R + 0.5 * gap)
    pos[1::2, 0] = R + 0.5 * gap
    pos[0::2, 1] = pos[1::2, 1] = y
    pos[0::2, 2] = pos[1::2, 2] = z
    vel[0::2, 0] = 0.5 * V_REL
    vel[1::2, 0] = -0.5 * V_REL
    scene = fracas.Scene()
    mat = scene.add_material(young=YOUNG, poisson=0.3, frictionAngle=0.5, density=DENSITY)
    scene.add_spheres(pos, np.full(2 * pairs, R), mat, vel=vel)
    scene.gravity = (0.0, 0.0, 0.0)
    scene.damping = 0.0
    return scene, pos, vel


def measure(scene, pos0, vel0, dt, steps, threads, per_step):
    """One run; returns per-pair durations and restitutions (and the naive step count)."""
    sim = fracas.Simulation(scene, dt=dt, threads=threads, track_energy=False)
    if per_step:
        in_contact = np.zeros(len(pos0) // 2)
        for _ in range(steps):
            sim.run(1)
            in_contact += np.linalg.norm(sim.forces[0::2], axis=1) > 0
    else:
        sim.run(steps)
        in_contact = None
    assert sim.num_contacts == (0, 0), f"contacts still in force after the run: {sim.num_contacts}"
    pos, vel = sim.positions, sim.velocities
    d0 = pos0[1::2, 0] - pos0[0::2, 0]
    v_in = vel0[0::2, 0] - vel0[1::2, 0]
    d1 = pos[1::2, 0] - pos[0::2, 0]
    v_out = vel[1::2, 0] - vel[0::2, 0]
    assert np.all(v_out > 0), "a pair has not separated"
    assert np.abs(vel[:, 1:]).max() == 0.0 and np.abs(pos[:, 1:] - pos0[:, 1:]).max() == 0.0, "motion left the x axis"
    t_in = (d0 - 2 * R) / v_in
    t_out = steps * dt - (d1 - 2 * R) / v_out
    return t_out - t_in, v_out / v_in, in_contact, pos


def busy_seconds():
    """CPU seconds spent busy by the whole machine (all CPUs, steal included) since boot."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = (v + [0] * 8)[:8]
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def own_seconds():
    t = os.times()
    return t.user + t.system


def measured(fn):
    """(fn(), CPUs kept busy on average by other processes during the call)."""
    b0, o0, w0 = busy_seconds(), own_seconds(), time.perf_counter()
    r = fn()
    b1, o1, w1 = busy_seconds(), own_seconds(), time.perf_counter()
    return r, max(0.0, ((b1 - b0) - (o1 - o0)) / (w1 - w0))


def wait_quiet(limit, max_wait):
    """Waits (1 s windows, at most max_wait s) until other processes keep <= limit CPUs busy."""
    t0 = time.time()
    while time.time() - t0 < max_wait:
        _, foreign = measured(lambda: time.sleep(1.0))
        if foreign <= limit:
            break


def timed(scene, dt, steps, threads, reps, min_total):
    walls = []
    while len(walls) < reps or sum(walls) < min_total:
        sim = fracas.Simulation(scene, dt=dt, threads=threads, track_energy=False)
        t0 = time.perf_counter()
        sim.run(steps)
        walls.append(time.perf_counter() - t0)
        if len(walls) >= 200:
            break
    return walls


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pairs", type=int, default=10000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--ratios", default="0.05,0.1,0.2,0.3,0.5,0.7,0.9")
    ap.add_argument("--reps", type=int, default=5, help="timed repetitions per ratio, at least (default 5)")
    ap.add_argument("--min-time", type=float, default=0.5, help="least total timed wall per ratio [s] (default 0.5)")
    ap.add_argument("--max-foreign", type=float, default=0.25,
                    help="wait before, and retry, a timing while other processes keep more CPUs busy (default 0.25)")
    ap.add_argument("--max-wait", type=float, default=120, help="longest wait for a quiet machine [s] (default 120)")
    ap.add_argument("--tries", type=int, default=3, help="tries per timing (default 3)")
    ap.add_argument("--json", default="/tmp/accuracy_dt.json")
    args = ap.parse_args()
    ratios = [float(x) for x in args.ratios.split(",")]
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")), "?")

    scene0, _, _ = build(args.pairs, 0.0)
    dt_crit = fracas.Simulation(scene0, threads=args.threads).dt_crit
    m = float(scene0.masses[0])
    m_star, kn = 0.5 * m, YOUNG * R
    omega = math.sqrt(kn / m_star)
    tc = math.pi / omega
    t_run = 1.3 * tc + dt_crit
    n_de = 2 * args.pairs
    print(f"machine: {cpu}, {os.cpu_count()} logical CPUs; threads={args.threads}")
    print(build_info())
    print(f"{args.pairs} pairs ({n_de} DEs), R = {R} m, m = {m:.6e} kg, kn = E*R = {kn:.3e} N/m, "
          f"v_rel = {V_REL} m/s, max overlap ~ {V_REL / omega / R:.2%} of R")
    print(f"exact duration t_c = pi*sqrt(m*/kn) = {tc:.6e} s; dt_crit = {dt_crit:.6e} s "
          f"(omega*dt_crit = {omega * dt_crit:.3f}; the normal mode alone is stable to omega*dt < 2); "
          f"simulated time per run {t_run:.4e} s")
    rows = []
    hdr = ("| dt/dt_crit | omega*dt | steps | duration error mean / max | leapfrog theory | "
           "naive (steps*dt) mean / max | restitution error mean / max | wall/run [ms] median [min-max] | us/DE-step | "
           "foreign load |")
    print()
    print(hdr)
    print("|" + "|".join("-" * (len(c)) for c in hdr.split("|")[1:-1]) + "|")
    for ratio in ratios:
        dt = ratio * dt_crit
        scene, pos0, vel0 = build(args.pairs, dt)
        steps = int(math.ceil(t_run / dt))
        dur, e, in_contact, pos_a = measure(scene, pos0, vel0, dt, steps, args.threads, per_step=True)
        _, _, _, pos_b = measure(scene, pos0, vel0, dt, steps, args.threads, per_step=False)
        assert np.array_equal(pos_a, pos_b), "step-by-step and one-call runs differ"
        err_d = dur / tc - 1
        err_e = e - 1
        err_naive = in_contact * dt / tc - 1
        w = omega * dt
        lf = (math.pi / (2 / dt * math.asin(w / 2))) / tc - 1 if w < 2 else float("nan")
        for _ in range(args.tries):
            wait_quiet(args.max_foreign, args.max_wait)
            walls, foreign = measured(lambda: timed(scene, dt, steps, args.threads, args.reps, args.min_time))
            if foreign <= args.max_foreign:
                break
        wm = statistics.median(walls)
        us = 1e6 * wm / (n_de * steps)
        row = dict(ratio=ratio, dt=dt, omega_dt=w, steps=steps,
                   dur_err_mean=float(np.mean(err_d)), dur_err_max=float(np.abs(err_d).max()),
                   dur_err_min=float(err_d.min()), dur_err_maxsigned=float(err_d.max()),
                   leapfrog_theory=lf,
                   naive_err_mean=float(np.mean(err_naive)), naive_err_max=float(np.abs(err_naive).max()),
                   e_err_mean=float(np.mean(err_e)), e_err_max=float(np.abs(err_e).max()),
                   e_min=float(e.min()), e_max=float(e.max()),
                   wall_median=wm, wall_min=min(walls), wall_max=max(walls), wall_n=len(walls), us_per_de_step=us, foreign_load=foreign)
        rows.append(row)
        print(f"| {ratio:10.2f} | {w:8.4f} | {steps:5d} | {row['dur_err_mean']:+.2e} / {row['dur_err_max']:.2e}"
              f"{'':7s} | {lf:+.2e}{'':6s} | {row['naive_err_mean']:+.2e} / {row['naive_err_max']:.2e}{'':9s} | "
              f"{row['e_err_mean']:+.2e} / {row['e_err_max']:.2e}{'':10s} | "
              f"{1e3 * wm:8.2f} [{1e3 * min(walls):.2f}-{1e3 * max(walls):.2f}] (n={len(walls)}) | {us:10.4f} | "
              f"{foreign:12.2f} |",
              flush=True)
    print("\nerrors are relative: (measured - exact)/exact for the duration, e - 1 for the restitution; "
          "mean over the P phases, max = max |error| over them")
    with open(args.json, "w") as f:
        json.dump(dict(cpu=cpu, build=build_info(), pairs=args.pairs, threads=args.threads, dt_crit=dt_crit, tc=tc, omega=omega,
                       mass=m, kn=kn, t_run=t_run, rows=rows), f, indent=1)
    print(f"results written to {args.json}")


if __name__ == "__main__":
    main()
