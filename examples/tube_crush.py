"""A thin steel tube crushed axially, folding onto itself by self-contact (issue 18): the mean
crushing force against Abramowicz & Jones, and the same tube as a soft missile at 235 m/s on a
rigid wall against Riera's force.

The tube: mild steel, elastic–perfectly plastic J2 (σ0 = 250 MPa), mean radius R = 25 mm, wall
h = 1.5 mm (D/h = 33: the axisymmetric, concertina mode), length 100 mm, shell4 elements of
about 2.5 mm (six to a fold of 2H ≈ 1.73·√(D·h) ≈ 15 mm), five points through the wall,
contact by Lagrange multipliers between every face and the surface nodes that are not its
neighbours.

1. **Quasi-static crush.** Bottom ring clamped, top ring driven down at V (10 m/s, ramped
   over 0.1 ms) by 50 mm. The crushing force P(δ) is the driven ring's reaction; its mean
   P_m = (1/δ)∫P dδ over the crush is compared with Abramowicz & Jones (IJIE 2(3):263, 1984),
   axisymmetric mode:

       P_m / M0 = [25.23·(D/h)^½ + 15.09] / [0.86 − 0.568·(h/D)^½],   M0 = (2/√3)·σ0·h²/4

   (the effective crushing distance included). The issue asks for 15 %.
2. **Soft missile.** The free tube at v0 = 235 m/s onto a fixed shell wall (contact between
   parts and self-contact): the wall force F(t) against Riera's
   F = P_c + μ·v(t)², with μ = ρ·2πR·h the mass per length, v(t) the speed of the uncrushed
   end (the top ring's) and P_c the quasi-static mean force of run 1; the impulse ∫F dt
   against the momentum lost m·(v0 − v_end) (exact with multipliers).

    .venv/bin/python examples/tube_crush.py [--threads 2] [--png docs/validation/tube_crush.png]
"""
import argparse
import time

import numpy as np

import fracas

R, H, L, SIZE = 0.025, 0.0015, 0.100, 0.0025
STEEL = dict(density=7850.0, young=210e9, poisson=0.3, yield_stress=250e6, hardening_modulus=0.0)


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


def crush(v=10.0, depth=0.05, threads=1, every=20):
    nodes, quads, rings = tube()
    s = fracas.Scene()
    s.add_fe_part("tube", "shell4", nodes, quads, STEEL, thickness=H, points=5)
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


def missile(v0=235.0, p_c=None, threads=1, every=2):
    nodes, quads, rings = tube(z0=0.5 * H + 1e-4)
    s = fracas.Scene()
    s.add_fe_part("tube", "shell4", nodes, quads, STEEL, thickness=H, points=5)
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
        sim.run(every)
        c = sim.fe.contact()
        fz = c["pairs"].get(("tube", "wall"), (0.0, 0.0, 0.0))[2]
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
    return dict(t=t, force=f, v=vt, riera=riera, mass=mass, impulse=impulse,
                lost=mass * v0 - momentum, energy=sim.energy(), steps=sim.step)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--speed", type=float, default=10.0, help="crushing speed of run 1 [m/s]")
    ap.add_argument("--png", default=None)
    a = ap.parse_args()
    aj = abramowicz_jones()
    c = crush(v=a.speed, threads=a.threads)
    print(f"crush at {a.speed} m/s: {c['elements']} shells, {c['steps']} steps, {c['wall']:.0f} s; "
          f"mean force over {1e3 * c['delta'][-1]:.1f} mm {c['mean'] / 1e3:.2f} kN, "
          f"Abramowicz–Jones {aj / 1e3:.2f} kN ({c['mean'] / aj - 1:+.1%}); "
          f"deepest penetration {c['deepest']:.2e} m; balance {c['energy']['balance_error']:.1e}, "
          f"plastic {c['energy']['plastic']:.1f} J, contact {c['energy']['contact']:.2f} J")
    m = missile(p_c=c["mean"], threads=a.threads)
    crushing = m["force"] > 0.2 * m["force"].max()
    window = (m["t"] > m["t"][crushing][0] + 0.2 * (m["t"][crushing][-1] - m["t"][crushing][0])) & crushing
    fe_mean, riera_mean = m["force"][window].mean(), m["riera"][window].mean()
    print(f"missile at 235 m/s: {m['steps']} steps; impulse {m['impulse']:.4f} N·s vs momentum lost "
          f"{m['lost']:.4f} N·s ({m['impulse'] / m['lost'] - 1:+.1e}); plateau {fe_mean / 1e3:.1f} kN "
          f"vs Riera {riera_mean / 1e3:.1f} kN ({fe_mean / riera_mean - 1:+.1%}); "
          f"balance {m['energy']['balance_error']:.1e}")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (l, r) = plt.subplots(1, 2, figsize=(11, 4))
        l.plot(1e3 * c["delta"], c["force"] / 1e3, lw=0.8, label="fracas, shells + self-contact")
        l.axhline(c["mean"] / 1e3, color="C0", ls="--", label=f"mean {c['mean'] / 1e3:.1f} kN")
        l.axhline(aj / 1e3, color="k", ls=":", label=f"Abramowicz–Jones {aj / 1e3:.1f} kN")
        l.set(xlabel="crush δ [mm]", ylabel="force [kN]", title=f"quasi-static crush at {a.speed:g} m/s")
        l.legend()
        r.plot(1e3 * m["t"], m["force"] / 1e3, lw=0.8, label="fracas: wall force")
        r.plot(1e3 * m["t"], m["riera"] / 1e3, "k:", label="Riera P_c + μv²")
        r.set(xlabel="t [ms]", ylabel="force [kN]", title="soft missile at 235 m/s on a rigid wall")
        r.legend()
        fig.tight_layout()
        fig.savefig(a.png, dpi=120)
        print("wrote", a.png)


if __name__ == "__main__":
    main()
