"""What accuracy costs in time: error against wall time of the FE validation cases.

Reads docs/validation/fe_accuracy_cost_*.csv (written by the ignored tests of
tests/fe_plasticity.rs: Taylor bar final length, cantilever tip deflection; T4 and T10 at
three meshes) and plots |error| [%] against wall time [s] into
docs/validation/fe_accuracy_cost.png.

    python3 benches/fe_accuracy_cost.py
"""
import csv
import glob
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "validation")
rows = []
for path in sorted(glob.glob(os.path.join(here, "fe_accuracy_cost_*.csv"))):
    with open(path) as f:
        rows.extend(csv.DictReader(f))
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
for ax, case, title in zip(axes, ["taylor", "cantilever"],
                           ["Taylor bar: final length", "Cantilever: tip deflection"]):
    for kind, style in [("tet4", "o-"), ("tet10", "s-")]:
        r = [x for x in rows if x["case"] == case and x["element"] == kind]
        if not r:
            continue
        r.sort(key=lambda x: float(x["wall_s"]))
        t = [float(x["wall_s"]) for x in r]
        e = [max(abs(float(x["error_pct"])), 1e-3) for x in r]
        ax.loglog(t, e, style, label=kind.upper())
        for x, ti, ei in zip(r, t, e):
            ax.annotate(x["elements"], (ti, ei), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("wall time, 1 thread [s]")
    ax.set_ylabel("|error| [%]")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
fig.tight_layout()
out = os.path.join(here, "fe_accuracy_cost.png")
fig.savefig(out, dpi=90)
print(out, os.path.getsize(out), "bytes")
