"""A thin steel tube crushed axially, folding onto itself by self-contact (issue 18): the mean
crushing force against Abramowicz & Jones, and the same tube as a soft missile at 235 m/s on a
rigid wall against Riera's force.

The tube: mild steel J2 (σ_y = 250 MPa), mean radius R = 25 mm, wall h = 1.5 mm (D/h = 33:
the axisymmetric, concertina mode), length 100 mm, shell4 elements of about 2.5 mm (six to a
fold of 2H ≈ 1.73·√(D·h) ≈ 15 mm), five points through the wall, contact by Lagrange
multipliers between every face and the surface nodes that are not its neighbours.

1. **Quasi-static crush**, elastic–perfectly plastic (σ0 = σ_y). Bottom ring clamped, top ring
   driven down at V (10 m/s, ramped over 0.1 ms) by 50 mm. The crushing force P(δ) is the
   driven ring's reaction; its mean P_m = (1/δ)∫P dδ over the crush is compared with
   Abramowicz & Jones (IJIE 2(3):263, 1984), axisymmetric mode:

       P_m / M0 = [25.23·(D/h)^½ + 15.09] / [0.86 − 0.568·(h/D)^½],   M0 = (2/√3)·σ0·h²/4

   (the effective crushing distance included). The issue asks for 15 %.
2. **Soft missile.** The free tube at v0 = 235 m/s onto a fixed shell wall (contact between
   parts and self-contact), strain-hardening steel (E_t = 2.1 GPa: without hardening the
   first row of elements, stopped on the wall, flattens to nothing under the rest of the
   tube): the wall force F(t), averaged over 20 µs, against Riera's F = P_c + μ·v(t)², with
   μ = ρ·2πR·h the mass per length, v(t) the speed of the uncrushed end (the top ring's) and
   P_c the mean force of run 1 made again with the hardening steel; the impulse Σ F·dt
   against the momentum lost m·(v0 − v_end).

    .venv/bin/python examples/tube_crush.py [--threads 2] [--png docs/validation/tube_crush.png]
"""
import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import fracas

R, H, L, SIZE = 0.025, 0.0015, 0.100, 0.0025
STEEL = dict(density=7850.0, young=210e9, poisson=0.3, yield_stress=250e6, hardening_modulus=0.0)
E_T = 2.1e9
HARDENING = dict(STEEL, hardening_modulus=210e9 * E_T / (210e9 - E_T))


def abramowicz_jones(sigma0=250e6, d=2 * R, h=H):
    m0 = 2 / np.sqrt(3) * sigma0 * h * h / 4
    return m0 * (25.23 * np.sqrt(d / h) + 15.09) / (0.86 - 0.568 * np.sqrt(h / d))


def tube(z0=0.0):
    """Nodes (ring by ring from z0) and quads of the tube; the rings' node indices."""
    around, along = round(2 * np.pi * R / SIZE), round(L / SIZE)
    a = 2 * np.pi * np.arange(around) / around
    nodes = np.array([[R * np.cos(b), R * np.sin(b), z0 + L * j / along] for j in range(along + 1) for b in a])
    quads = np.array([[j * around + i, j * around + (i + 1) % around,
                       (j + 1) * around + (i + 1) % around, (j + 1) * around + i]
                      for j in range(along) for i in range(around)])
    rings = [np.arange(j * around, (j + 1) * around) for j in range(along + 1)]
    return nodes, quads, rings


def crush(steel=STEEL, v=10.0, depth=0.05, threads=1, every=20):
    nodes, quads, rings = tube()
    s = fracas.Scene()
    s.add_fe_part("tube", "shell4", nodes, quads, steel, thickness=H, points=5)
    s.add_node_set("bottom", rings[0])
    s.add_node_set("top", rings[-1])
    s.fix("bottom")
    s.fix("top", "XYZ")
    ramp = 1e-4
    s.impose_velocity("top", (0.0, 0.0, -v), "xyz", history=([0.0, ramp, 1.0], [0.0, 1.0, 1.0]))
    s.set_contact(self_contact=True)
    sim = fracas.Simulation(s, track_energy=True, dt_safety=0.9, threads=threads)
    top = rings[-1]
    z0 = sim.fe.positions[top, 2].mean()
    delta, force = [0.0], [0.0]
    start = time.perf_counter()
    while delta[-1] < depth:
        sim.run(every)
        delta.append(z0 - sim.fe.positions[top, 2].mean())
        force.append(sim.fe.forces[top, 2].sum())
    wall = time.perf_counter() - start
    delta, force = np.array(delta), np.array(force)
    mean = np.trapz(force, delta) / delta[-1]
    e = sim.energy()
    return dict(delta=delta, force=force, mean=mean, steps=sim.step, wall=wall, energy=e,
                deepest=sim.fe.contact()["deepest_fe"], elements=len(quads))


def missile(p_c, v0=235.0, threads=1):
    nodes, quads, rings = tube(z0=0.5 * H + 1e-4)
    s = fracas.Scene()
    s.add_fe_part("tube", "shell4", nodes, quads, HARDENING, thickness=H, points=5)
    s.set_initial_velocity("tube", (0.0, 0.0, -v0))
    # the wall: a fixed 0.1 m shell square, 1 mm thick, its surface at z = -0.5 mm … 0
    g = np.linspace(-0.05, 0.05, 9)
    wall = np.array([[x, y, -0.0005] for y in g for x in g])
    sq = np.array([[j * 9 + i, j * 9 + i + 1, j * 9 + i + 10, j * 9 + i + 9] for j in range(8) for i in range(8)])
    s.add_fe_part("wall", "shell4", wall, sq, STEEL, thickness=0.001, points=3)
    s.fix("wall")
    s.set_contact(between_parts=True, self_contact=True)
    sim = fracas.Simulation(s, track_energy=True, dt_safety=0.9, threads=threads)
    mass = sim.fe.masses[: len(nodes)].sum()
    top = rings[-1]
    t, f, vt = [0.0], [0.0], [v0]
    impulse = 0.0
    while True:
        before = sim.time
        sim.run(1)
        fz = sim.fe.contact()["pairs"].get(("tube", "wall"), (0.0, 0.0, 0.0))[2]
        impulse += -fz * (sim.time - before)
        t.append(sim.time)
        f.append(-fz)
        vt.append(-sim.fe.velocities[top, 2].mean())
        if vt[-1] <= 0.0 or sim.time > 1.5 * L / v0:
            break
    t, f, vt = np.array(t), np.array(f), np.array(vt)
    momentum = -(sim.fe.masses[: len(nodes)] * sim.fe.velocities[: len(nodes), 2]).sum()
    mu = STEEL["density"] * 2 * np.pi * R * H
    riera = p_c + mu * vt**2
    # the force averaged over 20 µs (the multipliers stop each ring in one step: spikes)
    width = max(1, int(round(2e-5 / np.diff(t).mean())))
    smooth = np.convolve(f, np.ones(width) / width, mode="same")
    return dict(t=t, force=f, smooth=smooth, v=vt, riera=riera, mass=mass, impulse=impulse,
                lost=mass * v0 - momentum, energy=sim.energy(), steps=sim.step)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--speed", type=float, default=10.0, help="crushing speed of run 1 [m/s]")
    ap.add_argument("--png", default=None)
    a = ap.parse_args()
    aj = abramowicz_jones()
    with ProcessPoolExecutor(2) as pool:  # the two crushes side by side
        runs = [pool.submit(crush, st, a.speed, 0.05, a.threads) for st in (STEEL, HARDENING)]
        c, ch = (r.result() for r in runs)
    for name, r in (("perfectly plastic", c), (f"hardening E_t {E_T / 1e9:g} GPa", ch)):
        print(f"crush at {a.speed} m/s, {name}: {r['elements']} shells, {r['steps']} steps, "
              f"{r['wall']:.0f} s; mean force over {1e3 * r['delta'][-1]:.1f} mm {r['mean'] / 1e3:.2f} kN; "
              f"deepest penetration {r['deepest']:.2e} m; balance {r['energy']['balance_error']:.1e}, "
              f"plastic {r['energy']['plastic']:.1f} J, contact {r['energy']['contact']:.2f} J")
    print(f"Abramowicz–Jones {aj / 1e3:.2f} kN: perfectly plastic {c['mean'] / aj - 1:+.1%}")
    m = missile(ch["mean"], threads=a.threads)
    touching = np.flatnonzero(m["force"] > 0)
    t0, t1 = m["t"][touching[0]], m["t"][touching[-1]]
    window = (m["t"] > t0 + 0.2 * (t1 - t0)) & (m["t"] < t0 + 0.8 * (t1 - t0))
    fe_mean, riera_mean = m["force"][window].mean(), m["riera"][window].mean()
    print(f"missile at 235 m/s: {m['steps']} steps, crushing {1e6 * (t1 - t0):.0f} µs; impulse "
          f"{m['impulse']:.4f} N·s vs momentum lost {m['lost']:.4f} N·s "
          f"({m['impulse'] / m['lost'] - 1:+.1e}); mean force over the middle 60 % "
          f"{fe_mean / 1e3:.1f} kN vs Riera {riera_mean / 1e3:.1f} kN ({fe_mean / riera_mean - 1:+.1%}); "
          f"balance {m['energy']['balance_error']:.1e}")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (l, r) = plt.subplots(1, 2, figsize=(11, 4))
        l.plot(1e3 * c["delta"], c["force"] / 1e3, lw=0.8, label="fracas, perfectly plastic")
        l.axhline(c["mean"] / 1e3, color="C0", ls="--", label=f"its mean {c['mean'] / 1e3:.1f} kN")
        l.axhline(aj / 1e3, color="k", ls=":", label=f"Abramowicz–Jones {aj / 1e3:.1f} kN")
        l.plot(1e3 * ch["delta"], ch["force"] / 1e3, lw=0.6, color="C2", alpha=0.7,
               label=f"hardening, mean {ch['mean'] / 1e3:.1f} kN")
        l.set(xlabel="crush δ [mm]", ylabel="force [kN]", title=f"quasi-static crush at {a.speed:g} m/s")
        l.legend()
        r.plot(1e3 * m["t"], m["force"] / 1e3, lw=0.3, color="C0", alpha=0.4, label="fracas: wall force")
        r.plot(1e3 * m["t"], m["smooth"] / 1e3, lw=1.2, color="C0", label="averaged over 20 µs")
        r.plot(1e3 * m["t"], m["riera"] / 1e3, "k:", label="Riera P_c + μv²")
        r.set_ylim(0, 1.3 * max(m["smooth"].max(), m["riera"].max()) / 1e3)
        r.set(xlabel="t [ms]", ylabel="force [kN]", title="soft missile at 235 m/s on a rigid wall")
        r.legend()
        fig.tight_layout()
        fig.savefig(a.png, dpi=120)
        print("wrote", a.png)


if __name__ == "__main__":
    main()
