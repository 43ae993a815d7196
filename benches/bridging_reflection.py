"""Wave reflection at the bridging domain (issue 17): the energy fraction R_E a smooth pulse
leaves behind when it crosses from a T4 bar into a line of DEs through an overlap of 1 to 4
elements, against its wavelength λ/h, next to the all-FE and all-DE bars (the gauge's floor,
the meshes' own dispersion), and what each run cost.

Reads docs/validation/bridging_reflection.csv and bridging_accuracy_cost.csv (written by the
ignored tests of tests/bridging.rs), prints the tables of BENCHMARKS.md and writes
docs/validation/bridging_reflection.png and bridging_accuracy_cost.png (R_E at λ = 10 h and
the static error against the wall time, for overlaps of 1 to 4 elements and DE diameters of
h/2, h/4, h/8).

    FRACAS_WRITE_VALIDATION=1 cargo test --release --test integration -- --ignored bridging::reflection_against bridging::accuracy_and
    /usr/bin/python3 benches/bridging_reflection.py
"""
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "validation")
rows = list(csv.DictReader(open(os.path.join(here, "bridging_reflection.csv"))))


def series(bar, width):
    pick = [r for r in rows if r["bar"] == bar and int(r["width_h"]) == width]
    return (
        [float(r["lambda_over_h"]) for r in pick],
        [float(r["r_e"]) for r in pick],
        [int(r["steps"]) for r in pick],
        [float(r["wall_s"]) for r in pick],
    )


fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
for w in (1, 2, 3, 4):
    x, r, _, _ = series("coupled", w)
    ax.loglog(x, [100 * v for v in r], "o-", label=f"coupled, overlap {w} h")
for bar, style, name in (("fe", "k--", "all FE (gauge floor)"), ("de", "k:", "all DE")):
    x, r, _, _ = series(bar, 0)
    ax.loglog(x, [100 * v for v in r], style, label=name)
ax.axhline(0.5, color="r", lw=0.8)
ax.axvline(10, color="r", lw=0.8)
ax.text(10.5, 0.25, "R_E ≤ 0.5 % for λ ≥ 10 h", color="r", fontsize=8)
ax.set_xlabel("λ / h (h = FE element length = 4 DE diameters)")
ax.set_ylabel("reflected energy R_E [%]")
ax.set_title("Reflection at the DE/T4 bridging domain")
ax.legend(fontsize=7)
ax.grid(True, which="both", lw=0.3)

_, _, fe_steps, _ = series("fe", 0)
for w in (1, 2, 3, 4):
    x, r, steps, _ = series("coupled", w)
    bx.semilogx(x, [s / f for s, f in zip(steps, fe_steps)], "o-", label=f"overlap {w} h")
bx.set_xlabel("λ / h")
bx.set_ylabel("steps of the coupled run / steps of the all-FE run")
bx.set_title("What the coupling costs: its time step")
bx.legend(fontsize=7)
bx.grid(True, which="both", lw=0.3)
fig.tight_layout()
fig.savefig(os.path.join(here, "bridging_reflection.png"), dpi=120)

print("| λ/h | all FE | all DE | overlap 1 h | 2 h | 3 h | 4 h |")
print("|---|---|---|---|---|---|---|")
for lh in sorted({float(r["lambda_over_h"]) for r in rows}):
    cell = lambda bar, w: next(
        100 * float(r["r_e"]) for r in rows
        if r["bar"] == bar and int(r["width_h"]) == w and float(r["lambda_over_h"]) == lh
    )
    print(f"| {lh:g} | {cell('fe', 0):.4f} % | {cell('de', 0):.1e} % | "
          + " | ".join(f"{cell('coupled', w):.4f} %" for w in (1, 2, 3, 4)) + " |")
print()
print("| overlap | steps (λ/h = 10) | × all-FE steps | wall [s] |")
print("|---|---|---|---|")
fe10 = next(r for r in rows if r["bar"] == "fe" and float(r["lambda_over_h"]) == 10)
for w in (1, 2, 3, 4):
    r = next(r for r in rows if r["bar"] == "coupled" and int(r["width_h"]) == w and float(r["lambda_over_h"]) == 10)
    print(f"| {w} h | {r['steps']} | {int(r['steps']) / int(fe10['steps']):.1f} | {r['wall_s']} |")

cost = list(csv.DictReader(open(os.path.join(here, "bridging_accuracy_cost.csv"))))
fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
for hd, marker in ((2, "s"), (4, "o"), (8, "^")):
    pick = [r for r in cost if float(r["h_over_d"]) == hd]
    x = [float(r["wall_s"]) for r in pick]
    y = [100 * float(r["r_e"]) for r in pick]
    ax.loglog(x, y, marker + "-", label=f"DE diameter h/{hd}")
    for r, xi, yi in zip(pick, x, y):
        ax.annotate(f"{r['width_h']} h", (xi, yi), fontsize=7, xytext=(3, 3), textcoords="offset points")
ax.set_xlabel("wall time of the run [s] (1 thread)")
ax.set_ylabel("R_E at λ = 10 h [%]")
ax.set_title("Reflection against cost (labels: overlap width)")
ax.legend(fontsize=7)
ax.grid(True, which="both", lw=0.3)
pick = [r for r in cost if r["static_error_pct"]]
bx.plot([int(r["width_h"]) for r in pick], [float(r["static_error_pct"]) for r in pick], "o-")
bx.set_xlabel("overlap width [elements]")
bx.set_ylabel("static elongation, coupled / all FE − 1 [%]")
bx.set_title("Statics through the coupling (DE diameter h/4)")
bx.grid(True, lw=0.3)
fig.tight_layout()
fig.savefig(os.path.join(here, "bridging_accuracy_cost.png"), dpi=120)

print()
print("| DE diameter | overlap | R_E (λ = 10 h) | static error | steps | wall [s] |")
print("|---|---|---|---|---|---|")
for r in cost:
    st = f"{float(r['static_error_pct']):+.3f} %" if r["static_error_pct"] else "—"
    print(f"| h/{float(r['h_over_d']):g} | {r['width_h']} h | {100 * float(r['r_e']):.4f} % | {st} | {r['steps']} | {r['wall_s']} |")
