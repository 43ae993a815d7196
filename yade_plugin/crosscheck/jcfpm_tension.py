"""Cross-check: uniaxial tension of one packing, fracas concrete links (ζ = 0) vs YADE JCFpm.

Run with:  .venv/bin/yade -j1 -n -x yade_plugin/crosscheck/jcfpm_tension.py [N] [--out DIR]
           [--seed S] [--transits K]

1. A dense packing of N DEs (default 4000) in a 1 × 1 × 2 box (fracas.pack.dense_box, no
   overlaps) is loaded into O.bodies with one JCFpmMat (E = 30 GPa, ks/kn = 0.25, T = 3.5 MPa,
   cohesion 1000·T so that only tension breaks bonds, Φ = Φres = 30°); YADE makes its cohesive
   interactions in one O.step() with the detection factors at γ_int = 1.3 and nothing moving,
   then the factors go back to 1.
2. Grips, as fracas.calibrate.uniaxial (grip_dofs='all'): the DEs within 1.5 mean diameters of
   either end along z are blocked (xyzXYZ) and move at ±v, v = ε̇·L0/2; the free DEs start with
   the affine velocity field of that rate. The scene reaches fracas through
   fracas_yade.from_yade, and fracas_yade.link_constants_from_yade copies each bond's kn, ks,
   FnMax, FsMax onto the fracas link of the same bodies. Same dt (0.8 × fracas' dt_crit of these
   links), same non-viscous damping (0.1), no gravity.
3. Both codes run the same loading, recorded every few steps with the same measurements
   (fracas.calibrate's definitions): σ = (F_bottom − F_top)/(2A), F the z force of the DEs on
   each grip, A the lateral extent of the packing; extensometer axial strain = least-squares
   slope of the z displacement of the free DEs within L0/4 of mid-height on their z; E = slope
   of σ against it between 10 % and 40 % of the peak (before the peak); peak = max σ.
4. PASS if |E_fracas/E_yade − 1| ≤ 2 % and |peak_fracas/peak_yade − 1| ≤ 5 %. Writes the
   overlaid curves (jcfpm_tension.png) and a summary (jcfpm_tension.md) into DIR
   (default docs/crosscheck). Exit code 0 on pass, 1 on fail.
"""

import argparse
import math
import os
import shutil
import sys
import tempfile
import time

import numpy as np
from yade import (O, JCFpmMat, ForceResetter, InsertionSortCollider, InteractionLoop, Bo1_Sphere_Aabb,
                  Ig2_Sphere_Sphere_ScGeom, Ip2_JCFpmMat_JCFpmMat_JCFpmPhys,
                  Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM, NewtonIntegrator, Vector3)
from yade import utils

import fracas
import fracas.pack
import fracas_yade

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))  # under yade -x, __file__ is yade's
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))

ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("n", nargs="?", type=int, default=4000, help="number of DEs")
ap.add_argument("--out", default=os.path.join(ROOT, "docs", "crosscheck"), help="output directory")
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--transits", type=float, default=20.0, help="loading time to T/E in P-wave transits of L0")
args = ap.parse_args(sys.argv[1:])

# ---- parameters (SI) ----
E, KS_KN, RHO = 30e9, 0.25, 2400.0
T = 3.5e6
C = 1000.0 * T  # huge: no Mohr–Coulomb break (JCFpm) nor sliding (fracas)
PHI = math.radians(30.0)
INTR = 1.3
DAMPING = 0.1
GRIP = 1.5  # grip thickness in mean diameters
GAUGE = 0.5  # extensometer length / L0
AXIS = 2
DT_SAFETY = 0.8
RECORDS = 300  # records up to ε_ref
STOP_DROP = 0.05
TOL_E, TOL_PEAK = 0.02, 0.05

t_start = time.perf_counter()
pos, radius = fracas.pack.dense_box((0.05, 0.05, 0.1), 0.002, n=args.n, seed=args.seed, threads=1)
n = len(pos)
t_pack = time.perf_counter() - t_start

# ---- YADE scene and its bonds ----
O.reset()
mat = O.materials.append(JCFpmMat(young=E, poisson=KS_KN, density=RHO, tensileStrength=T, cohesion=C,
                                  frictionAngle=PHI, residualFrictionAngle=PHI, label="concrete"))
for p, r in zip(pos, radius):
    O.bodies.append(utils.sphere(tuple(p), float(r), material=mat))
crack_dir = tempfile.mkdtemp(prefix="jcfpm_cracks_")
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=INTR, label="bo")]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=INTR, label="ig")],
                    [Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1)],
                    [Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM(recordCracks=True, Key="run", label="law")]),
    NewtonIntegrator(damping=DAMPING, gravity=(0, 0, 0)),
]
O.dt = 1e-9  # nothing moves during the bonding step
cwd = os.getcwd()
os.chdir(crack_dir)  # JCFpm writes cracks_<Key>.txt into the working directory
O.step()
os.chdir(cwd)
bo.aabbEnlargeFactor = 1.0  # noqa: F821 (YADE labels)
ig.interactionDetectionFactor = 1.0  # noqa: F821
bonds = sum(1 for i in O.interactions if i.isReal and i.phys.isCohesive)

# ---- grips and loading (fracas.calibrate.uniaxial's protocol) ----
rm = float(radius.mean())
x = pos[:, AXIS]
lat = [k for k in range(3) if k != AXIS]
lo = (pos - radius[:, None]).min(0)
hi = (pos + radius[:, None]).max(0)
area = float((hi[lat[0]] - lo[lat[0]]) * (hi[lat[1]] - lo[lat[1]]))
cut_lo, cut_hi = x.min() + GRIP * 2.0 * rm, x.max() - GRIP * 2.0 * rm
bot, top = x <= cut_lo, x >= cut_hi
free = ~(bot | top)
L0 = float(cut_hi - cut_lo)
xc = 0.5 * (cut_lo + cut_hi)
eps_ref = T / E
strain_rate = eps_ref / (args.transits * L0 / math.sqrt(E / RHO))
v = strain_rate * L0 / 2.0
nu0 = 0.2  # lateral part of the starting affine field only
c = 0.5 * (lo + hi)
vel = np.zeros((n, 3))
vel[:, AXIS] = strain_rate * (x - xc)
for k in lat:
    vel[:, k] = -nu0 * strain_rate * (pos[:, k] - c[k])
vel[~free] = 0.0
vel[top, AXIS] = v
vel[bot, AXIS] = -v
for i in range(n):
    b = O.bodies[i]
    b.state.vel = Vector3(*vel[i])
    if not free[i]:
        b.state.blockedDOFs = "xyzXYZ"

# ---- fracas from the same O ----
scene = fracas_yade.from_yade(O, order="ids")  # rows = body ids: the masks below index both
scene.dt = None  # dt from the links' dt_crit, set below for both codes
sim = fracas.Simulation(scene, dt_safety=DT_SAFETY, threads=1)
links = fracas_yade.link_constants_from_yade(sim, O)
dt = sim.dt
O.dt = dt

mid = free & (np.abs(x - xc) <= GAUGE * L0 / 2.0)
mid_ids = np.flatnonzero(mid)
bot_ids, top_ids = np.flatnonzero(bot), np.flatnonzero(top)
X0 = pos[mid]
Xc = X0 - X0.mean(0)
den = (Xc**2).sum(0)
every = max(5, int(eps_ref / (strain_rate * dt) / RECORDS))
max_strain = 40.0 * eps_ref
max_steps = int(3 * max_strain / (strain_rate * dt))


class Fracas:
    name = "fracas"

    def advance(self, k):
        sim.run(k)

    def grip_force(self, ids):
        return float(sim.forces[ids, AXIS].sum())

    def positions(self, ids):
        return sim.positions[ids]

    def broken(self):
        nl = sim.num_links
        return nl[1] - nl[0]


class Yade:
    name = "YADE"

    def advance(self, k):
        os.chdir(crack_dir)
        O.run(k, True)
        os.chdir(cwd)

    def grip_force(self, ids):
        return float(sum(O.forces.f(int(i))[AXIS] for i in ids))

    def positions(self, ids):
        return np.array([tuple(O.bodies[int(i)].state.pos) for i in ids])

    def broken(self):
        return law.nbTensCracks + law.nbShearCracks  # noqa: F821


def slope(a, b):
    a, b = np.asarray(a), np.asarray(b)
    am, bm = a.mean(), b.mean()
    return float(((a - am) * (b - bm)).sum() / ((a - am) ** 2).sum())


def test(code):
    t0 = time.perf_counter()
    rec = {k: [] for k in ("strain", "stress", "axial", "broken")}
    peak, peak_i, step = -np.inf, 0, 0
    while True:
        code.advance(every)
        step += every
        stress = (code.grip_force(bot_ids) - code.grip_force(top_ids)) / (2.0 * area)
        u = code.positions(mid_ids) - X0
        eps = ((u - u.mean(0)) * Xc).sum(0) / den
        rec["strain"].append(2.0 * v * step * dt / L0)
        rec["stress"].append(stress)
        rec["axial"].append(eps[AXIS])
        rec["broken"].append(code.broken())
        if stress > peak:
            peak, peak_i = stress, len(rec["stress"]) - 1
        if rec["strain"][-1] >= max_strain or step >= max_steps:
            break
        if stress < STOP_DROP * peak and len(rec["stress"]) - 1 > peak_i:
            break
    r = {k: np.asarray(a, float) for k, a in rec.items()}
    s = r["stress"]
    i_peak = int(np.argmax(s))
    r["peak"] = float(s[i_peak])
    r["peak_strain"] = float(r["strain"][i_peak])
    sel = (np.arange(len(s)) <= i_peak) & (s >= 0.1 * r["peak"]) & (s <= 0.4 * r["peak"])
    r["E"] = slope(r["axial"][sel], s[sel])
    r["E_points"] = int(sel.sum())
    r["steps"] = step
    r["seconds"] = time.perf_counter() - t0
    return r


res = {"YADE": test(Yade()), "fracas": test(Fracas())}
y, f = res["YADE"], res["fracas"]

# first broken link, in steps of the loading (YADE's bonding step is its iteration 0)
crack_file = os.path.join(crack_dir, "cracks_run.txt")
y_steps = []
if os.path.exists(crack_file):
    with open(crack_file) as fh:
        y_steps = sorted(int(ln.split()[0]) - 1 for ln in fh.readlines()[1:] if ln.strip())
f_steps = sorted(int(k) for k in sim.cracks()["step"])
y_first = y_steps[0] if y_steps else None
f_first = f_steps[0] if f_steps else None
# how many ruptures happen at the same steps in both before the sequences part
same_seq = next((k for k, (a, b) in enumerate(zip(f_steps, y_steps)) if a != b), min(len(f_steps), len(y_steps)))
part_step = f_steps[same_seq] if same_seq < len(f_steps) else None
shear_breaks = int(law.nbShearCracks)  # noqa: F821
shutil.rmtree(crack_dir, ignore_errors=True)

# the records are at the same steps: the curves compared point by point up to the first peak
k_pre = min(int(np.argmax(f["stress"])), int(np.argmax(y["stress"]))) + 1
dev_pre = float(np.abs(f["stress"][:k_pre] - y["stress"][:k_pre]).max() / y["peak"])
k_all = min(len(f["stress"]), len(y["stress"]))
dev_all = float(np.abs(f["stress"][:k_all] - y["stress"][:k_all]).max() / y["peak"])
dE = f["E"] / y["E"] - 1.0
dP = f["peak"] / y["peak"] - 1.0
okE, okP = abs(dE) <= TOL_E, abs(dP) <= TOL_PEAK
ok = okE and okP and links == bonds
verdict = lambda good: "PASS" if good else "FAIL"  # noqa: E731

lines = [
    f"packing: {n} DEs (fracas.pack.dense_box, seed {args.seed}, r_mean {rm * 1e3:.3f} mm), "
    f"L0 = {L0 * 1e3:.2f} mm, A = {area * 1e6:.1f} mm², packed in {t_pack:.1f} s",
    f"links: fracas {links}, YADE cohesive interactions {bonds} (gamma_int = {INTR})",
    f"loading: strain rate {strain_rate:.3e} 1/s, grip velocity {v:.4e} m/s, dt = {dt:.4e} s "
    f"(fracas dt/dt_crit = {dt / sim.dt_crit:.2f}), damping {DAMPING}, record every {every} steps",
    f"E: fracas {f['E'] / 1e9:.4f} GPa, YADE {y['E'] / 1e9:.4f} GPa, difference {100 * dE:+.3e} % "
    f"(limit {100 * TOL_E:g} %) {verdict(okE)}",
    f"peak: fracas {f['peak'] / 1e6:.4f} MPa at strain {f['peak_strain']:.4e}, YADE {y['peak'] / 1e6:.4f} MPa "
    f"at strain {y['peak_strain']:.4e}, difference {100 * dP:+.3e} % (limit {100 * TOL_PEAK:g} %) {verdict(okP)}",
    f"curves: max |sigma_fracas - sigma_yade|/peak = {dev_pre:.2e} up to the peak, {dev_all:.2e} over the "
    f"common records",
    f"ruptures at the same steps in both: the first {same_seq} (sequences part at fracas step {part_step}, "
    f"grip strain {2.0 * v * (part_step or 0) * dt / L0:.4e}); rupture steps there: fracas "
    f"{f_steps[max(0, same_seq - 2):same_seq + 4]}, YADE {y_steps[max(0, same_seq - 2):same_seq + 4]}",
    f"first broken link: fracas step {f_first}, YADE step {y_first}; broken at the end: fracas "
    f"{int(f['broken'][-1])}, YADE {int(y['broken'][-1])} ({shear_breaks} in shear)",
    f"steps: fracas {f['steps']} in {f['seconds']:.1f} s, YADE {y['steps']} in {y['seconds']:.1f} s",
]
for ln in lines:
    print(ln)

# ---- figure and summary ----
os.makedirs(args.out, exist_ok=True)
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
for name, r, style in (("YADE JCFpm", y, dict(color="k", lw=2.5, alpha=0.45)), ("fracas", f, dict(color="C3", lw=1.0))):
    ax[0].plot(r["axial"] * 1e6, r["stress"] / 1e6, label=f"{name}: E = {r['E'] / 1e9:.3f} GPa, peak {r['peak'] / 1e6:.3f} MPa", **style)
    ax[1].plot(r["strain"] * 1e6, r["stress"] / 1e6, label=name, **style)
    ax[2].plot(r["strain"] * 1e6, r["broken"], label=name, **style)
ax[0].set_xlabel("extensometer axial strain [µm/m]")
ax[0].set_ylabel("σ [MPa]")
ax[0].set_title(f"uniaxial tension, {n} DEs, same packing and bonds", fontsize=10)
ax[0].legend(fontsize=8)
if part_step is not None:
    for a in ax[1:]:
        a.axvline(2e6 * v * part_step * dt / L0, color="0.5", ls=":", lw=1, label="rupture sequences part")
ax[1].set_xlabel("grip strain [µm/m]")
ax[1].set_ylabel("σ [MPa]")
ax[1].set_title("stress against grip strain")
ax[1].legend(fontsize=8)
ax[2].set_xlabel("grip strain [µm/m]")
ax[2].set_ylabel("broken links")
ax[2].set_title(f"{links} links, ζ = 0, cohesion 1000·T")
ax[2].legend(fontsize=8)
fig.tight_layout()
png = os.path.join(args.out, "jcfpm_tension.png")
fig.savefig(png, dpi=120)

md = os.path.join(args.out, "jcfpm_tension.md")
with open(md, "w") as fh:
    fh.write(f"""# Cross-check: uniaxial tension, fracas (ζ = 0) vs YADE JCFpm

Made by `.venv/bin/yade -j1 -n -x yade_plugin/crosscheck/jcfpm_tension.py {args.n}` (YADE 2023.02a,
one thread; the protocol is in the script's docstring). One packing lives in YADE and reaches
fracas through `fracas_yade.from_yade`; `fracas_yade.link_constants_from_yade` gives every
fracas link the kn, ks, FnMax, FsMax of the JCFpm bond between the same bodies
(kn = 2·E1R1·E2R2/(E1R1 + E2R2), ks = 0.25·kn, FnMax = T·π·min(R)², FsMax = 1000·FnMax).
Grips, dt, damping and the measurements are the same for both (`fracas.calibrate` definitions).

| | fracas | YADE JCFpm | difference | limit |
|---|---|---|---|---|
| E [GPa] (σ vs extensometer, 10–40 % of the peak) | {f['E'] / 1e9:.4f} | {y['E'] / 1e9:.4f} | {100 * dE:+.2e} % | 2 % |
| peak σ [MPa] | {f['peak'] / 1e6:.4f} | {y['peak'] / 1e6:.4f} | {100 * dP:+.2e} % | 5 % |
| grip strain at the peak | {f['peak_strain']:.4e} | {y['peak_strain']:.4e} | | |
| links / cohesive interactions | {links} | {bonds} | | |
| max \|σ_fracas − σ_YADE\|/peak, same steps, up to the peak | {dev_pre:.2e} | | | |
| same, over the whole common record | {dev_all:.2e} | | | |
| first broken link (loading step) | {f_first} | {y_first} | | |
| leading ruptures at the same steps | {same_seq} (they part at step {part_step}) | | | |
| broken at the end | {int(f['broken'][-1])} | {int(y['broken'][-1])} ({shear_breaks} in shear) | | |
| steps, wall time | {f['steps']}, {f['seconds']:.1f} s | {y['steps']}, {y['seconds']:.1f} s | | |

{n} DEs, L0 = {L0 * 1e3:.2f} mm, A = {area * 1e6:.1f} mm², γ_int = {INTR}, dt = {dt:.4e} s,
strain rate {strain_rate:.3e} 1/s, damping {DAMPING}. Result: **{verdict(ok)}**.

![stress-strain](jcfpm_tension.png)

**What agrees and why.** Up to the first rupture both codes integrate the same linear system:
same positions, masses, bonds (stiffnesses copied), ScGeom shear kinematics, torque lever arms
R − u_N/2, leapfrog with the same non-viscous damping, so the curves coincide to round-off
(only the summation order of the forces differs: E agrees to {abs(100 * dE):.0e} %) and the first
{same_seq} ruptures happen at the same steps in both.

**What differs after the first breaks.** (1) The rupture test |D − D_init| > FnMax/kn is the
same, but each rupture redistributes load, and the round-off differences between the two force
summations then decide which of two nearly critical bonds goes first: from step {part_step} on
the rupture sequences part and the cascades diverge chaotically, so the pre-peak micro-cracking,
the peak (here {100 * dP:+.2f} %) and the post-peak branch agree only statistically (after the
peak the extensometer reads a crack inside its gauge as a further opening and one outside it as
unloading, hence the two branches of the left panel). (2) JCFpm
breaks a bond that reaches the Mohr–Coulomb cap (shear break), fracas lets it slide; the
cohesion here (1000·T) keeps every bond below the cap ({shear_breaks} shear breaks in YADE).
(3) A pair that touches again after a break is a new JCFpm contact starting at zero force from
its current overlap, while fracas pushes from D = Ra + Rb with its micro–macro contact
stiffness and Φc; in tension such contacts are rare and carry little.
""")
print(f"wrote {png} and {md}")
print(verdict(ok))
sys.exit(0 if ok else 1)
