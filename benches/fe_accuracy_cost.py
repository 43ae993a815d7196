"""What accuracy costs in time: error against wall time of the FE validation cases, and the
plots of the plasticity checks (issue 16).

Reads docs/validation/fe_accuracy_cost_*.csv (written by the ignored tests of
tests/fe_plasticity.rs: Taylor bar final length, cantilever tip deflection, T4 and T10 at
three meshes; of tests/fe_shells.rs: the shell cantilever plate at three meshes, 3 and 5
points) and docs/validation/fe_uniaxial_*.csv (the one-element uniaxial tests), prints the table
of BENCHMARKS.md and writes into docs/validation/:

* fe_accuracy_cost.png: |error| [%] against the CPU time of the 1-thread run [s] (on a shared
  machine the wall time counts the other jobs too), one panel per case;
* fe_taylor_length.png: the Taylor bar's final length against the number of elements;
* fe_uniaxial.png: σ_xx against ε of the one-element runs over the bilinear law.

    FRACAS_WRITE_VALIDATION=1 cargo test --release --test integration -- --include-ignored fe_plasticity::  # the CSVs (minutes)
    FRACAS_WRITE_VALIDATION=1 cargo test --release --test integration -- --ignored fe_shells::shell_cantilevers
    /usr/bin/python3 benches/fe_accuracy_cost.py
"""
import csv
import glob
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "validation")


def read(pattern):
    rows = []
    for path in sorted(glob.glob(os.path.join(here, pattern))):
        with open(path) as f:
            rows.extend(csv.DictReader(f))
    return rows


def save(fig, name):
    fig.tight_layout()
    out = os.path.join(here, name)
    fig.savefig(out, dpi=90)
    print(out, os.path.getsize(out), "bytes")


rows = read("fe_accuracy_cost_*.csv")
STYLES = {"tet4": "o-", "tet10": "s-", "shell4 3 points": "^-", "shell4 5 points": "v--"}
cases = [("taylor", "Taylor bar: final length"),
         ("cantilever", "Cantilever (tets): tip deflection"),
         ("cantilever_shell", "Cantilever plate (shells): tip")]
fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
for ax, (case, title) in zip(axes, cases):
    for kind, style in STYLES.items():
        r = sorted((x for x in rows if x["case"] == case and x["element"] == kind),
                   key=lambda x: float(x["cpu_s"]))
        if not r:
            continue
        t = [float(x["cpu_s"]) for x in r]
        e = [max(abs(float(x["error_pct"])), 1e-3) for x in r]
        ax.loglog(t, e, style, label=kind.upper() if kind.startswith("tet") else kind)
        for x, ti, ei in zip(r, t, e):
            ax.annotate(x["elements"], (ti, ei), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_xlabel("CPU time, 1 thread [s]")
    ax.set_ylabel("|error| [%]")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
save(fig, "fe_accuracy_cost.png")

print("| case | element | mesh | elements | steps | CPU [s] | wall [s] | value [mm] | reference [mm] | error |")
print("|---|---|---|--:|--:|--:|--:|--:|--:|--:|")
for case, _ in cases:
    for x in sorted((x for x in rows if x["case"] == case),
                    key=lambda x: (x["element"], int(x["elements"]))):
        print(f"| {case} | {x['element']} | {x['mesh']} | {x['elements']} | {x['steps']} | "
              f"{float(x['cpu_s']):.2f} | {float(x['wall_s']):.1f} | {x['value_mm']} | "
              f"{x['reference_mm']} | {float(x['error_pct']):+.2f} % |")

taylor = [x for x in rows if x["case"] == "taylor"]
if taylor:
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for kind, style in [("tet4", "o-"), ("tet10", "s-")]:
        r = sorted((x for x in taylor if x["element"] == kind), key=lambda x: int(x["elements"]))
        ax.semilogx([int(x["elements"]) for x in r], [float(x["value_mm"]) for x in r], style,
                    label=kind.upper())
    ref = float(taylor[0]["reference_mm"])
    ax.axhline(ref, color="k", lw=0.8, label=f"reference {ref:.2f} mm")
    ax.axhspan(0.95 * ref, 1.05 * ref, color="0.9", label="±5 %")
    ax.set_xlabel("elements (quarter bar)")
    ax.set_ylabel("final length $L_f$ [mm]")
    ax.set_title("Taylor bar, OFHC Cu at 227 m/s ($L_0$ = 32.4 mm)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, "fe_taylor_length.png")

# the one-element cube: E 200 GPa, σ_y 200 MPa, E_t 2 GPa (tests/fe_plasticity.rs, UNI)
E, SY, ET = 200e9, 200e6, 2e9
uni = {os.path.basename(p)[12:-4]: list(csv.DictReader(open(p)))
       for p in sorted(glob.glob(os.path.join(here, "fe_uniaxial_*.csv")))}
if uni:
    fig, (ax, dev) = plt.subplots(1, 2, figsize=(10, 3.8))
    eps = [i * 1e-5 for i in range(1001)]
    ax.plot([100 * x for x in eps], [(E * x if x <= SY / E else SY + ET * (x - SY / E)) / 1e6
                                     for x in eps], "k-", lw=3, alpha=0.3, label="bilinear law")
    for (kind, r), style in zip(sorted(uni.items()), ["C0.", "C1x"]):
        x = [float(p["strain"]) for p in r]
        s = [float(p["stress_xx_pa"]) for p in r]
        ax.plot([100 * v for v in x], [v / 1e6 for v in s], style, ms=2.5, label=kind.upper())
        # the deviation on the loading branch (up to the peak strain)
        top = max(range(len(x)), key=lambda i: x[i])
        bil = [E * v if v <= SY / E else SY + ET * (v - SY / E) for v in x[:top]]
        dev.plot([100 * v for v in x[:top]], [(a - b) / SY for a, b in zip(s, bil)], style,
                 ms=2.5, label=kind.upper())
    ax.set_xlabel("logarithmic strain $\\varepsilon_{xx}$ [%]")
    ax.set_ylabel("$\\sigma_{xx}$ [MPa]")
    ax.set_title("One cube of 6 tets, uniaxial tension then unloading", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    dev.set_xlabel("logarithmic strain $\\varepsilon_{xx}$ [%]")
    dev.set_ylabel("$(\\sigma_{xx}$ − bilinear$)/\\sigma_y$")
    dev.set_title("Deviation, loading branch (ε̇ 0.5/s, yield crossed at 1/16)", fontsize=10)
    dev.grid(True, alpha=0.3)
    dev.legend(fontsize=8)
    save(fig, "fe_uniaxial.png")
