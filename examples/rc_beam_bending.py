"""Quasi-static 3-point bending of the small RC beam (fracas_yade.rc.small_beam): load–deflection
curve with first cracking and first steel yield marked, crack log, hand-formula comparison.

    .venv/bin/python examples/rc_beam_bending.py [--out docs/rc] [--threads 1]
    .venv/bin/yade -n -x examples/rc_beam_bending.py [...]      # same, packing from yade.pack

Plain Python packs the concrete with fracas.pack.dense_box; inside YADE the packing comes from
yade.pack.randomDensePack (``--packing`` forces one). randomDensePack packs looser: the builder
raises the concrete's interaction range to the calibration's 12 links per DE and warns that the
other concrete parameters, identified on a dense_box packing, are not re-identified for it
(fracas_yade.rc module doc); the documented results use dense_box. Writes OUT/three_point_bending.png,
OUT/bending_record.csv (the curve), OUT/cracks.csv (the crack log) and OUT/RESULTS.md (the
command, the printed numbers). Definitions (see fracas_yade.rc.three_point_bending):

* P: the mean of the beam's force on the loading plate and of the support reactions (their
  difference is the beam's inertia; both are in the CSV); δ: midspan deflection, bottom-face
  gauge minus the support-axis gauges;
* k0: least-squares slope of P(δ) for δ in [0.2, 0.8]·δ_first-crack (uncracked), compared with
  Euler–Bernoulli + shear on the transformed section (rc.hand_formulas) and on the DE model's
  own section (rc.effective_section: the concrete DEs' volumes, i.e. without the concrete
  removed at the steel and with the looser layer at the faces);
* first crack: the first cohesive link that breaks (any place); cracking load P_cr: the load
  where P first falls 10 % below the uncracked line k0·δ (the stiffness drop);
* first yield: the first beam link of a longitudinal bar whose axial stress reaches σy (or
  that has plastic strain); P_y: the load then;
* quasi-static indicator: kinetic / elastic energy (whole beam).
"""

import argparse
import os
import sys
import time

import numpy as np

import fracas
from fracas_yade import rc

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("--out", default=os.path.join(here, "..", "docs", "rc"))
ap.add_argument("--velocity", type=float, default=0.05, help="loading plate velocity [m/s]")
ap.add_argument("--deflection", type=float, default=5.0e-3, help="stop at this plate displacement [m]")
ap.add_argument("--after-yield", type=float, default=1.6,
                help="stop once the deflection reaches this multiple of the first-yield deflection")
ap.add_argument("--every", type=int, default=600, help="steps between records")
ap.add_argument("--threads", type=int, default=1)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--packing", default="auto", choices=("auto", "yade", "fracas"))
ap.add_argument("--overlap", default="remove", choices=("remove", "shrink"))
ap.add_argument("--save-scene", default=None, help="also write the scene (Scene.save) here")
ap.add_argument("--interface-tension", type=float, default=None,
                help="radial tensile strength of the steel-concrete links [Pa] (default: "
                     "fracas.interface_defaults', f_cm = 40 MPa for the preset's C32)")
args = ap.parse_args(sys.argv[1:])
out = os.path.abspath(args.out)
os.makedirs(out, exist_ok=True)

t0 = time.perf_counter()
spec = rc.small_beam()
if args.interface_tension is not None:
    spec.interface = {"tensileStrength": args.interface_tension}
beam = rc.build_beam(spec, packing=args.packing, seed=args.seed, load_velocity=args.velocity, threads=args.threads,
                     overlap=args.overlap)
itf = spec.interface
if args.save_scene:
    beam.scene.save(args.save_scene)
hf = rc.hand_formulas(spec)
es = rc.effective_section(beam)
sim0 = beam.simulation(track_energy=False)
counts = beam.link_counts(sim0)
dt = sim0.dt
del sim0
t_build = time.perf_counter() - t0
lines = []


def say(s=""):
    print(s, flush=True)
    lines.append(s)


say(beam.summary())
say(f"packing: {beam.packing}")
say(f"dt = {dt:.4g} s; plate velocity {args.velocity} m/s; damping λ = {spec.damping}; steel-concrete radial "
    f"tensile strength " + (f"{itf['tensileStrength'] / 1e6:g} MPa (override)" if itf else "f_cm (the default)"))
steps = int(round(args.deflection / args.velocity / dt))
say(f"up to {steps} steps (plate displacement {args.deflection * 1e3:.2f} mm), a record every {args.every} steps")

state = {"yield_step": None, "t": time.perf_counter()}


def progress(r):
    now = time.perf_counter()
    if now - state.setdefault("last", 0.0) >= 15.0:
        state["last"] = now
        print(f"  step {r['step']:7d}  δ {r['deflection'] * 1e3:7.4f} mm  P {0.5 * (r['load'] + r['reaction']) / 1e3:7.3f} kN"
              f"  cracks {r['cracks']:5d}  σ_bar,max {r['steel_max'] / 1e6:6.1f} MPa  yielded {r['yielded']:3d}"
              f"  K/W {r['kinetic'] / max(r['elastic'], 1e-30):.3g}  ({time.perf_counter() - state['t']:.0f} s)",
              flush=True)


yd = {}


def stop(r):
    if r["yielded"] and "d" not in yd:
        yd["d"] = r["deflection"]
    return "d" in yd and r["deflection"] >= args.after_yield * yd["d"]


t1 = time.perf_counter()
# fine records over the uncracked part (about 0.2 mm of plate travel) for the k0 fit
fine = (int(2e-4 / args.velocity / dt), max(args.every // 6, 1))
sim, rec = rc.three_point_bending(beam, steps, every=args.every, fine=fine, threads=args.threads, progress=progress,
                                  stop=stop)
t_run = time.perf_counter() - t1
P = 0.5 * (rec["load"] + rec["reaction"])
d = rec["deflection"]
kw = rec["kinetic"] / np.maximum(rec["elastic"], 1e-300)

# first crack, stiffness drop, first yield
ic = int(np.argmax(rec["cracks"] > 0)) if rec["cracks"].any() else None
d_first = d[ic] if ic is not None else d[-1]
sel = (d >= 0.2 * d_first) & (d <= 0.8 * d_first)
k0 = float(np.polyfit(d[sel], P[sel], 1)[0]) if sel.sum() >= 3 else float("nan")
below = np.nonzero((d > 0.5 * d_first) & (P < 0.9 * k0 * d))[0]
idrop = int(below[0]) if len(below) else None
iy = int(np.argmax(rec["yielded"] > 0)) if rec["yielded"].any() else None
# the cracking load: the largest load up to the stiffness drop
P_cr = float(P[: idrop + 1].max()) if idrop is not None else float("nan")
cr = sim.cracks()
bm = sim.beams()

say()
say("## Results")
say(f"build {t_build:.1f} s, run {t_run:.1f} s ({sim.step} steps, {t_run / max(sim.step, 1) * 1e3:.3f} ms/step, "
    f"{args.threads} thread(s)); DEs {beam.num_des}; links at t = 0: {counts['cohesive']} cohesive, "
    f"{counts['beam']} beam, {counts['interface']} interface")
say(f"uncracked stiffness k0 = {k0:.4g} N/m (fit over δ = {0.2 * d_first * 1e6:.1f}–{0.8 * d_first * 1e6:.1f} µm); "
    f"Euler–Bernoulli + shear, transformed section: {hf['k_EB']:.4g} N/m (ratio {k0 / hf['k_EB']:.3f}); "
    f"bending only {hf['k_bending']:.4g} N/m, shear share {hf['shear_fraction'] * 100:.1f} %")
say(f"the same with the DE model's own section (concrete DE volumes smeared at the packing's bulk solid fraction "
    f"{es['phi_bulk']:.3f}; I = {es['ratio_I']:.3f}·b·h³/12): {es['k_EB']:.4g} N/m (ratio {k0 / es['k_EB']:.3f}) "
    f"with the bars unbonded, {es['k_EB_bonded']:.4g} N/m (ratio {k0 / es['k_EB_bonded']:.3f}) perfectly bonded")
if ic is not None:
    say(f"first crack: step {rec['step'][ic]}, δ = {d[ic] * 1e3:.4f} mm, P = {P[ic] / 1e3:.3f} kN, "
        f"K/W = {kw[ic]:.3g}; first broken link at x, y, z = {tuple(np.round(cr['position'][0], 4))} m")
if idrop is not None:
    say(f"stiffness drop (P 10 % below k0·δ): step {rec['step'][idrop]}, δ = {d[idrop] * 1e3:.4f} mm, "
        f"P = {P[idrop] / 1e3:.3f} kN, {rec['cracks'][idrop]} links broken; cracking load P_cr = {P_cr / 1e3:.3f} kN")
say(f"hand formula: M_cr = f_ct·W = {hf['f_ct'] / 1e6:.2f} MPa × {hf['I_tr'] / hf['z_centroid'] * 1e6:.2f} cm³ "
    f"= {hf['M_cr']:.1f} N·m → P_cr = 4·M_cr/L = {hf['P_cr'] / 1e3:.3f} kN (gross section b·h²/6: "
    f"{hf['P_cr_gross'] / 1e3:.3f} kN); ratio DE/hand = {P_cr / hf['P_cr']:.3f} (gross {P_cr / hf['P_cr_gross']:.3f})")
if iy is not None:
    say(f"first yield: step {rec['step'][iy]}, δ = {d[iy] * 1e3:.4f} mm, P = {P[iy] / 1e3:.3f} kN, "
        f"{rec['cracks'][iy]} links broken, max bar stress {rec['steel_max'][iy] / 1e6:.1f} MPa")
    say(f"hand formula: M_y = A_s·f_y·0.9·d = {hf['As_bottom'] * 1e6:.1f} mm² × {hf['f_y'] / 1e6:.0f} MPa × "
        f"0.9 × {hf['d'] * 1e3:.1f} mm = {hf['M_y']:.1f} N·m → P_y = {hf['P_y'] / 1e3:.3f} kN; "
        f"ratio DE/hand = {P[iy] / hf['P_y']:.3f}")
else:
    say("no bar link reached σy in this run")
say(f"maximum load {P.max() / 1e3:.3f} kN at δ = {d[int(np.argmax(P))] * 1e3:.3f} mm; end δ = {d[-1] * 1e3:.3f} mm")
after = d > d_first
say(f"quasi-static indicator K/W: {kw[ic]:.3g} at the first crack, median {np.median(kw[after]):.3g}, max "
    f"{kw[after].max():.3g} after it" if ic is not None else "")
say(f"load vs reactions (inertia): median |plate − reactions|/P after the first crack "
    f"{np.median(np.abs(rec['load'] - rec['reaction'])[after] / np.maximum(P[after], 1e-9)):.3f}")
nb = len(cr["step"])
say(f"cracks: {nb} cohesive links broken ({int(np.sum(cr['mode'] == 0))} tension, {int(np.sum(cr['mode'] == 1))} "
    f"shear) of {counts['cohesive']}; steel beam links yielded {int(rec['yielded'][-1])}, broken "
    f"{int(np.count_nonzero(bm['broken']))}; interface links slipping {int(rec['interface_slipping'][-1])}, "
    f"broken {int(rec['interface_broken'][-1])}")
if nb:
    x = cr["position"][:, 0]
    edges = np.linspace(0, spec.length, 15)
    h, _ = np.histogram(x, edges)
    say("cracks along the beam (x bins of " + f"{(edges[1] - edges[0]) * 1e3:.0f} mm): " + " ".join(str(v) for v in h))
    zb = cr["position"][:, 2] < 0.5 * spec.height
    say(f"of which in the bottom half {int(zb.sum())}, top half {int((~zb).sum())}")

# files
hdr = ",".join(rec.keys())
np.savetxt(os.path.join(out, "bending_record.csv"), np.column_stack([rec[k] for k in rec]), delimiter=",", header=hdr,
           comments="")
np.savetxt(os.path.join(out, "cracks.csv"), np.column_stack([cr["step"], cr["time"], cr["ids"], cr["mode"],
                                                             cr["position"]]),
           delimiter=",", header="step,time,id1,id2,mode(0 tension 1 shear),x,y,z", comments="",
           fmt=["%d", "%.9e", "%d", "%d", "%d", "%.6e", "%.6e", "%.6e"])

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 8.5), gridspec_kw=dict(height_ratios=[3, 1.6]))
ax.plot(d * 1e3, P / 1e3, "k-", lw=1.3, label="DE model: P (mean of plate and reactions)")
ax.plot(d * 1e3, rec["load"] / 1e3, "-", color="0.7", lw=0.6, label="plate force / reactions (inertia)")
ax.plot(d * 1e3, rec["reaction"] / 1e3, "-", color="0.7", lw=0.6)
dd = np.linspace(0, min(d.max(), 4 * hf["P_y"] / hf["k_EB"]), 50)
ax.plot(dd * 1e3, np.minimum(hf["k_EB"] * dd, 1.3 * hf["P_y"]) / 1e3, "b--", lw=0.8,
        label=f"Euler–Bernoulli + shear, transformed section (k = {hf['k_EB'] / 1e6:.1f} kN/mm)")
ax.plot(dd * 1e3, np.minimum(es["k_EB"] * dd, 1.3 * hf["P_y"]) / 1e3, "c--", lw=0.8,
        label=f"the same, the DE model's own section, bars unbonded (k = {es['k_EB'] / 1e6:.1f} kN/mm)")
ax.axhline(hf["P_cr"] / 1e3, color="tab:orange", ls=":", lw=1, label=f"hand P_cr = 4 f_ct W / L = {hf['P_cr'] / 1e3:.2f} kN")
ax.axhline(hf["P_y"] / 1e3, color="tab:red", ls=":", lw=1, label=f"hand P_y = 4 A_s f_y 0.9d / L = {hf['P_y'] / 1e3:.1f} kN")
if ic is not None:
    ax.plot(d[ic] * 1e3, P[ic] / 1e3, "o", color="tab:orange", mfc="none", ms=8, label=f"first broken link ({P[ic] / 1e3:.2f} kN)")
if idrop is not None:
    ax.plot(d[idrop] * 1e3, P[idrop] / 1e3, "s", color="tab:orange", ms=7,
            label=f"cracking: stiffness drop (P_cr = {P_cr / 1e3:.2f} kN)")
if iy is not None:
    ax.plot(d[iy] * 1e3, P[iy] / 1e3, "v", color="tab:red", ms=9, label=f"first bar link at σy ({P[iy] / 1e3:.2f} kN)")
ax.set_xlabel("midspan deflection δ [mm]")
ax.set_ylabel("load P [kN]")
ax.set_xlim(0, d.max() * 1e3 * 1.02)
ax.set_ylim(0, max(P.max(), hf["P_y"]) / 1e3 * 1.15)
ax.grid(alpha=0.3)
ax.legend(fontsize=7, loc="upper left", framealpha=0.9)
ax.set_title(f"small RC beam, 3-point bending ({spec.length}×{spec.width}×{spec.height} m, span {spec.span} m, "
             f"{beam.num_des} DEs, v = {args.velocity} m/s)", fontsize=9)
ins = ax.inset_axes([0.6, 0.09, 0.37, 0.36])
lim = d_first * 3 if ic is not None else d.max()
m = d <= lim
ins.plot(d[m] * 1e6, P[m] / 1e3, "k.-", ms=2, lw=0.8)
ins.plot(d[m] * 1e6, hf["k_EB"] * d[m] / 1e3, "b--", lw=0.8)
ins.plot(d[m] * 1e6, es["k_EB"] * d[m] / 1e3, "c--", lw=0.8)
if np.isfinite(k0):
    ins.plot(d[m] * 1e6, k0 * d[m] / 1e3, "g:", lw=0.8)
if idrop is not None and d[idrop] <= lim:
    ins.plot(d[idrop] * 1e6, P[idrop] / 1e3, "s", color="tab:orange", ms=5)
if ic is not None:
    ins.plot(d[ic] * 1e6, P[ic] / 1e3, "o", color="tab:orange", mfc="none", ms=6)
ins.set_xlabel("δ [µm]", fontsize=7)
ins.set_ylabel("P [kN]", fontsize=7)
ins.tick_params(labelsize=6)
ins.set_title(f"uncracked: k0 = {k0 / 1e6:.1f} kN/mm (green), EB {hf['k_EB'] / 1e6:.1f}", fontsize=7)
if nb:
    pos = cr["position"]
    sc_ = ax2.scatter(pos[:, 0], pos[:, 2], c=cr["step"] * dt * args.velocity * 1e3, s=4, cmap="viridis")
    fig.colorbar(sc_, ax=ax2, label="plate displacement at rupture [mm]")
for rows, col in ((np.concatenate(beam.bar_rows), "tab:red"),):
    p0 = beam.scene.positions[rows]
    ax2.plot(p0[:, 0], p0[:, 2], ".", color=col, ms=1, alpha=0.3)
for xs in (0.5 * (spec.length - spec.span), 0.5 * (spec.length + spec.span)):
    ax2.plot([xs], [0], "k^", ms=8)
ax2.plot([spec.length / 2], [spec.height], "kv", ms=8)
ax2.set_xlim(0, spec.length)
ax2.set_ylim(0, spec.height)
ax2.set_aspect("equal")
ax2.set_xlabel("x [m]")
ax2.set_ylabel("z [m]")
ax2.set_title(f"crack log: {nb} broken cohesive links (midpoints, all y), bars in red", fontsize=9)
fig.tight_layout()
png = os.path.join(out, "three_point_bending.png")
fig.savefig(png, dpi=130)
say(f"wrote {png}, bending_record.csv, cracks.csv")

cmd = " ".join([".venv/bin/python" if "yade" not in sys.modules else ".venv/bin/yade -n -x",
                "examples/rc_beam_bending.py"] + sys.argv[1:])
block = (f"<!-- begin rc_beam_bending output (rewritten by examples/rc_beam_bending.py) -->\n"
         f"Command: `{cmd}` (fracas {fracas.__version__}, {args.threads} thread(s), {time.strftime('%Y-%m-%d')}).\n\n"
         "![load-deflection](three_point_bending.png)\n\n```text\n" + "\n".join(lines) + "\n```\n"
         "<!-- end rc_beam_bending output -->\n")
res = os.path.join(out, "RESULTS.md")
old = open(res).read() if os.path.exists(res) else "# Small RC beam: quasi-static 3-point bending\n\n"
a, b = old.find("<!-- begin rc_beam_bending output"), old.find("<!-- end rc_beam_bending output -->")
if a >= 0 and b > a:
    new = old[:a] + block + old[b + len("<!-- end rc_beam_bending output -->\n"):]
else:
    new = old.rstrip("\n") + "\n\n" + block
with open(res, "w") as fh:
    fh.write(new)
print(f"wrote {res}")
