"""A rigid projectile on a block of DEs through contact (issue 18): the force history.

A steel cube of 40 mm (a rigid T4 part in free flight) hits a free block of 8 × 8 × 4 DEs
(R = 5 mm, cubic lattice, frictional contacts, E = 30 GPa) at 10 and at 100 m/s, contact by
Lagrange multipliers (the paper's) and by a penalty: the scene of the momentum and energy test
of tests/contact.rs, the cube here one cell of 6 tetrahedra (the penalty's face stiffness
f·K·A²/V follows the faces: its peak differs from the test's 2 × 2 × 2 cells). Prints, for each run, the peak force and the energy balance error, and
plots the force of the DEs on the projectile against time (one panel per speed) in one PNG:

    .venv/bin/python examples/projectile_on_des.py [--png docs/validation/contact_projectile.png]
"""
import argparse

import numpy as np

import fracas

R = 0.005


def scene(v, method):
    s = fracas.Scene()
    corners = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], float)
    tets = [[0, 1, 3, 7], [0, 3, 2, 7], [0, 2, 6, 7], [0, 6, 4, 7], [0, 4, 5, 7], [0, 5, 1, 7]]
    nodes = 0.04 * corners + [-0.02, -0.02, 0.0005]
    s.add_fe_part("projectile", "tet4", nodes, tets, dict(density=7850.0, young=210e9, poisson=0.3),
                  rigid=dict(velocity=(0.0, 0.0, -v)))
    grain = s.add_material(young=30e9, poisson=0.2, frictionAngle=0.5, density=2400.0)
    i, j, k = np.meshgrid(np.arange(8), np.arange(8), np.arange(4), indexing="ij")
    pos = np.stack([2 * R * i.ravel() - 0.035, 2 * R * j.ravel() - 0.035 + 0.0011,
                    -R - 2 * R * k.ravel()], axis=1)
    s.add_spheres(pos, np.full(len(pos), R), grain)
    s.set_contact(method=method)
    return s


def run(v, method):
    sim = fracas.Simulation(scene(v, method), track_energy=True, dt_safety=0.5)
    steps = int(0.004 / v / sim.dt) + 3000
    t, force = [], []
    for _ in range(steps):
        sim.run(1)
        t.append(sim.time)
        force.append(sim.fe.contact()["on_part"]["projectile"][2])
    e = sim.energy()
    return np.array(t), np.array(force), e["balance_error"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--png", default="docs/validation/contact_projectile.png")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, v in zip(axes, (10.0, 100.0)):
        for method, style in [("lagrange", "-"), ("penalty", "--")]:
            t, f, balance = run(v, method)
            print(f"{method:8s} {v:5.0f} m/s: peak force {f.max():.4e} N, balance error {balance:.2e}")
            ax.plot(1e6 * t, 1e-3 * f, style, label=method)
        # the first impact: the gap of 0.5 mm closes at v, then about 20 µs of contact
        t0 = 0.0005 / v
        ax.set_xlim(1e6 * 0.8 * t0, 1e6 * (t0 + 4e-5))
        ax.set_xlabel("time [µs]")
        ax.set_ylabel("force of the DEs on the projectile [kN]")
        ax.set_title(f"{v:.0f} m/s, the first impact")
        ax.legend()
    fig.suptitle("rigid 40 mm steel cube on a free block of 8×8×4 DEs (R = 5 mm)")
    fig.tight_layout()
    fig.savefig(args.png, dpi=120)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
