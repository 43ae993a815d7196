"""Calibrates the cohesive concrete model on a 10 000-DE packing for an ordinary concrete.

    python examples/calibrate_concrete.py --threads 2 --workers 2   # 10 000 DEs, r_mean 5 mm (85 min on 2 cores)
    python examples/calibrate_concrete.py --n 2000 --check-seeds '' --out /tmp/cal   # a quick look (minutes)

Steps: a dense packing (fracas.pack.dense_box), the identification (fracas.calibrate.identify:
α, β, γ from elastic tests, then T, C0, ζ from tension and compression tests with Φi = Φc =
30°, damping λ = fracas.calibrate.DAMPING), a quasi-static check (fracas.calibrate.rate_check:
the compression test of the identified material at the calibration's strain rate and ten
times slower, along each of the three axes of the cube, on the calibration's packing and on
two more of the same generator (--check-seeds), the peak being the mean over the nine; the
tension test along z at both rates, σt and Gf, unless --no-tension-check), plots and a
results page: ``<out>/tension.png``, ``compression.png``, ``elastic_fit.png``,
``rate_check.png``, ``RESULTS.md`` (default out: docs/calibration/).

Target: E = 30 GPa, ν = 0.2, σc = 40 MPa, σt = 3.5 MPa, Gf = 100 N/m; E, ν within 3 % and σt,
σc within 5 % are the acceptance thresholds, and compression peaks (means over the
specimens) within 2 % at the two rates the quasi-static criterion; both are printed PASS/FAIL
at the end (exit status 1 on a FAIL).
"""

import argparse
import logging
import math
import os
import platform
import sys
import time

import numpy as np

import fracas
from fracas import calibrate, pack

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10000, help="number of DEs (default 10000)")
    ap.add_argument("--r-mean", type=float, default=0.005, help="mean DE radius [m] (default 0.005)")
    ap.add_argument("--r-fuzz", type=float, default=0.2, help="radii in r_mean*(1 +- r_fuzz) (default 0.2)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "calibration"))
    ap.add_argument("--slow-factor", type=float, default=10.0, help="rate ratio of the quasi-static check")
    ap.add_argument("--check-axes", default="0,1,2", help="loading axes of the compression rate check (default 0,1,2)")
    ap.add_argument("--check-seeds", default="2,3",
                    help="seeds of the packings that the compression rate check adds to the calibration's (default 2,3; "
                         "'' for none)")
    ap.add_argument("--workers", type=int, default=1,
                    help="rate-check tests run at a time, in separate single-threaded processes (fracas' results do "
                         "not depend on the thread count)")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--no-tension-check", dest="tension_check", action="store_false",
                    help="skip the tension test at slow_factor times slower")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    target = dict(young=30e9, poisson=0.2, sigma_c=40e6, sigma_t=3.5e6, Gf=100.0)
    t_all = time.perf_counter()

    # 1. packing
    t0 = time.perf_counter()
    pos, radius, info = pack.dense_box(1.0, args.r_mean, args.r_fuzz, seed=args.seed, n=args.n, info=True,
                                       threads=args.threads)
    t_pack = time.perf_counter() - t0
    st, raw = info.stats, info.stats_compressed
    size = info.hi - info.lo
    print(f"packing: {len(pos)} DEs in {t_pack:.1f} s ({sum(info.steps.values())} steps), box {size[0]:.4f} m; "
          f"solid fraction {raw['solid_fraction']:.4f} (inner {raw['solid_fraction_inner']:.4f}), "
          f"coordination at gamma_int = 1: {raw['links_per_de'][1.0]:.2f} (inner {raw['links_per_de_inner'][1.0]:.2f}), "
          f"after overlap removal: solid fraction {st['solid_fraction']:.4f} (inner {st['solid_fraction_inner']:.4f})")
    for g in (1.1, 1.2, 1.3, 1.4, 1.5):
        print(f"  links per DE at gamma_int = {g}: {st['links_per_de'][g]:.2f} (inner {st['links_per_de_inner'][g]:.2f})")

    # 2. identification
    t0 = time.perf_counter()
    cal = calibrate.identify(pos, radius, target, threads=args.threads)
    t_id = time.perf_counter() - t0
    print(cal.report())
    print(f"identification: {t_id:.1f} s")

    # 3. quasi-static check: compression at the calibration's rate and slow_factor times slower, along each
    # axis of the calibration's packing and of more packings of the same generator (the identification's
    # own test is the one along z of the first)
    rc = cal.curves["compression"]
    t0 = time.perf_counter()
    axes = tuple(int(a) for a in args.check_axes.split(","))
    extra = [int(k) for k in args.check_seeds.split(",") if k.strip()]
    specimens = [(pos, radius)] + [pack.dense_box(1.0, args.r_mean, args.r_fuzz, seed=k, n=args.n, threads=args.threads)[:2]
                                   for k in extra]
    check = calibrate.rate_check(specimens, cal.params, "compression", factor=args.slow_factor, axes=axes,
                                 done={rc.axis: rc}, workers=args.workers,
                                 threads=1 if args.workers > 1 else args.threads)
    seeds = [args.seed] + extra
    t_slow = time.perf_counter() - t0
    print(check.report())
    print(f"rate check: {t_slow:.1f} s")

    # tension at the calibration's rate and slow_factor times slower (σt, and Gf, the most damping- and
    # rate-sensitive quantity)
    rt = cal.curves["tension"]
    slow_t, t_slow_t = None, 0.0
    if args.tension_check:
        t0 = time.perf_counter()
        slow_t = calibrate.uniaxial(pos, radius, cal.params, "tension", strain_rate=rt.strain_rate / args.slow_factor,
                                    threads=args.threads)
        t_slow_t = time.perf_counter() - t0
        print(f"tension rate check: sigma_t {rt.peak_stress / 1e6:.3f} / {slow_t.peak_stress / 1e6:.3f} MPa "
              f"({100 * (slow_t.peak_stress / rt.peak_stress - 1):+.2f} %), Gf {rt.Gf:.1f} / {slow_t.Gf:.1f} N/m "
              f"({100 * (slow_t.Gf / rt.Gf - 1):+.2f} %) at {rt.strain_rate:.3g} / {slow_t.strain_rate:.3g} 1/s "
              f"({t_slow_t:.1f} s)")

    plots(cal, check, seeds, args.out)
    t_total = time.perf_counter() - t_all
    ok = (abs(cal.residuals["young"]) <= 0.03 and abs(cal.residuals["poisson"]) <= 0.03
          and abs(cal.residuals["sigma_t"]) <= 0.05 and abs(cal.residuals["sigma_c"]) <= 0.05)
    write_results(args, info, t_pack, cal, t_id, check, seeds, t_slow, t_total, ok, slow_t, t_slow_t)
    print(f"total {t_total:.1f} s; targets {'met' if ok else 'NOT met'} (E, nu within 3 %, sigma_t, sigma_c within 5 %)")
    print(f"targets: {'PASS' if ok else 'FAIL'}")
    print(f"quasi-static rate check (compression peaks, mean over {len(check.labels)} tests, at two rates a decade apart "
          f"within 2 %): {'PASS' if check.passed else 'FAIL'} ({100 * check.difference:+.2f} %)")
    return 0 if ok and check.passed else 1


def plots(cal, check, seeds, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rt, rc = cal.curves["tension"], cal.curves["compression"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(rt.strain * 1e3, rt.stress / 1e6, "C0", label="stress vs grip strain")
    ax[0].plot(rt.strain_axial * 1e3, rt.stress / 1e6, "C1--", lw=1, label="vs extensometer strain")
    ax[0].axhline(cal.target["sigma_t"] / 1e6, color="k", lw=0.5, ls=":", label="target $\\sigma_t$")
    ax[0].set_xlabel("axial strain [‰]")
    ax[0].set_ylabel("stress [MPa]")
    ax[0].set_title(f"tension: $\\sigma_t$ = {rt.peak_stress / 1e6:.2f} MPa, E = {rt.E / 1e9:.1f} GPa")
    ax[0].legend(fontsize=8)
    w = rt.length * (rt.strain - rt.stress / rt.E_grip) * 1e3
    ax[1].plot(w, rt.stress / 1e6, "C0")
    ax[1].set_xlabel("crack opening w = L0 (ε − σ/E) [mm]")
    ax[1].set_ylabel("stress [MPa]")
    ax[1].set_title(f"σ–w: Gf = {rt.Gf:.0f} N/m (links: {rt.Gf_fracture:.0f} N/m)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "tension.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(rc.strain * 1e3, rc.stress / 1e6, "C3", label="axial (grip strain)")
    ax.plot(-rc.strain_lateral * 1e3, rc.stress / 1e6, "C2", label="lateral (extensometer)")
    ax.axhline(cal.target["sigma_c"] / 1e6, color="k", lw=0.5, ls=":", label="target $\\sigma_c$")
    ax.set_xlabel("strain [‰] (lateral: expansion to the left)")
    ax.set_ylabel("stress [MPa]")
    ax.set_title(f"compression: $\\sigma_c$ = {rc.peak_stress / 1e6:.2f} MPa")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "compression.png"), dpi=110)
    plt.close(fig)

    fit = cal.fit
    r = np.array(fit["r"])
    rr = np.linspace(0.0, max(r) * 1.05, 100)
    a, b, g = fit["checks"][0]["alpha"], fit["checks"][0]["beta"], fit["checks"][0]["gamma"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(r, fit["nu"], "o", label="elastic tests")
    ax[0].plot(rr, (1 - rr) / (a + rr), "-", label=f"(1 − r)/(α + r), α = {a:.3f}")
    ax[0].set_xlabel("r = Ks/Kn")
    ax[0].set_ylabel("ν")
    ax[0].legend(fontsize=8)
    ax[1].plot(r, fit["e_over_k"], "o", label="elastic tests")
    ax[1].plot(rr, (b + g * rr) / (a + rr), "-", label=f"(β + γr)/(α + r), β = {b:.3f}, γ = {g:.3f}")
    ax[1].set_xlabel("r = Ks/Kn")
    ax[1].set_ylabel("E·S/(Kn·D)")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "elastic_fit.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw=dict(width_ratios=(1.6, 1)))
    per = len(check.labels) // len(seeds)
    for k, (f, s) in enumerate(zip(check.fast[:per], check.slow[:per])):
        lab = f"{'xyz'[f.axis]}, seed {seeds[0]}"
        ax[0].plot(f.strain * 1e3, f.stress / 1e6, f"C{k}", label=f"{lab}, ε̇ = {f.strain_rate:.3g} 1/s (calibration)")
        ax[0].plot(s.strain * 1e3, s.stress / 1e6, f"C{k}--", label=f"{lab}, ε̇ = {s.strain_rate:.3g} 1/s")
    ax[0].set_xlabel("axial strain [‰]")
    ax[0].set_ylabel("stress [MPa]")
    ax[0].set_title(f"compression at two rates, packing of seed {seeds[0]}", fontsize=10)
    ax[0].legend(fontsize=7)
    pf = np.array([f.peak_stress for f in check.fast]) / 1e6
    ps = np.array([s.peak_stress for s in check.slow]) / 1e6
    lo, hi = 0.97 * min(pf.min(), ps.min()), 1.03 * max(pf.max(), ps.max())
    ax[1].plot([lo, hi], [lo, hi], "k", lw=0.8, label="equal")
    ax[1].fill_between([lo, hi], [0.98 * lo, 0.98 * hi], [1.02 * lo, 1.02 * hi], color="0.85", label="±2 %")
    for k, sd in enumerate(seeds):
        ax[1].plot(pf[k * per:(k + 1) * per], ps[k * per:(k + 1) * per], "o", color=f"C{k}", label=f"seed {sd} ({', '.join('xyz'[f.axis] for f in check.fast[:per])})")
    ax[1].plot([check.peak_fast / 1e6], [check.peak_slow / 1e6], "k*", ms=12, label="means")
    ax[1].set_xlabel(f"peak at the calibration's rate [MPa]")
    ax[1].set_ylabel(f"peak {check.factor:g}× slower [MPa]")
    ax[1].set_title(f"mean {check.peak_fast / 1e6:.2f} → {check.peak_slow / 1e6:.2f} MPa ({100 * check.difference:+.2f} %, "
                    f"s.e. {100 * check.standard_error:.2f} %)", fontsize=10)
    ax[1].legend(fontsize=7)
    ax[1].set_aspect("equal")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "rate_check.png"), dpi=110)
    plt.close(fig)


def write_results(args, info, t_pack, cal, t_id, check, seeds, t_slow, t_total, ok, slow_t=None, t_slow_t=0.0):
    st, raw = info.stats, info.stats_compressed
    rc = cal.curves["compression"]
    p = cal.params
    rt = cal.curves["tension"]
    cmd = "python examples/calibrate_concrete.py" + "".join(f" {a}" for a in sys.argv[1:])
    L = []
    L.append("# Calibration of the cohesive concrete model (ordinary concrete)\n")
    L.append(f"Command: `{cmd}` (fracas {fracas.__version__}, {platform.machine()} {platform.system()}, "
             f"{os.cpu_count()} cores, numpy {np.__version__}); total {t_total:.0f} s.\n")
    L.append("Produced by `examples/calibrate_concrete.py`; methods and definitions in the docstrings of "
             "`fracas.pack` and `fracas.calibrate`.\n")
    L.append("## Packing (`fracas.pack.dense_box`)\n")
    L.append(f"{info.n} DEs, r_mean = {args.r_mean} m, radii uniform in r_mean·(1 ± {args.r_fuzz}), "
             f"seed {args.seed}; cube of side {info.hi[0] - info.lo[0]:.4f} m; {t_pack:.1f} s, steps per phase "
             f"{info.steps}.\n")
    L.append("| quantity | compressed (with overlaps) | returned (overlaps removed) |")
    L.append("|---|---|---|")
    L.append(f"| solid fraction (box) | {raw['solid_fraction']:.4f} | {st['solid_fraction']:.4f} |")
    L.append(f"| solid fraction (inner, 2 r_mean from the walls) | {raw['solid_fraction_inner']:.4f} | {st['solid_fraction_inner']:.4f} |")
    L.append(f"| mean overlap / r_mean | {raw['mean_overlap']:.2e} | {st['mean_overlap']:.2e} |")
    L.append(f"| coordination at γ_int = 1 (all / inner) | {raw['links_per_de'][1.0]:.2f} / {raw['links_per_de_inner'][1.0]:.2f} | {st['links_per_de'][1.0]:.2f} / {st['links_per_de_inner'][1.0]:.2f} |")
    L.append(f"| rattlers (< 4 contacts) | {raw['rattlers']:.3f} | – |")
    L.append(f"| contact fabric anisotropy max abs(λ − 1/3) | {raw['fabric_anisotropy']:.4f} | – |")
    for g in (1.1, 1.2, 1.3, 1.4, 1.5):
        L.append(f"| links per DE at γ_int = {g} (all / inner) | {raw['links_per_de'][g]:.2f} / {raw['links_per_de_inner'][g]:.2f} | "
                 f"{st['links_per_de'][g]:.2f} / {st['links_per_de_inner'][g]:.2f} |")
    L.append("")
    L.append("## Identified parameters (`fracas.calibrate.identify`)\n")
    L.append("| parameter | value |")
    L.append("|---|---|")
    for k in ("young", "poisson", "density", "alpha", "beta", "gamma", "tensileStrength", "cohesion", "frictionAngle",
              "softening", "residualFrictionAngle", "interactionRange"):
        v = p[k]
        extra = f" ({math.degrees(v):.1f}°)" if "Angle" in k else ""
        L.append(f"| {k} | {v:.6g}{extra} |")
    L.append("")
    L.append("| target | value | measured | residual |")
    L.append("|---|---|---|---|")
    names = dict(young="E [Pa]", poisson="ν [-]", sigma_t="σt [Pa]", sigma_c="σc [Pa]", Gf="Gf [N/m]")
    for k in ("young", "poisson", "sigma_t", "sigma_c", "Gf"):
        L.append(f"| {names[k]} | {cal.target[k]:.6g} | {cal.measured[k]:.6g} | {100 * cal.residuals[k]:+.2f} % |")
    L.append("")
    L.append(f"Acceptance (E, ν within 3 %, σt, σc within 5 %): **{'met' if ok else 'not met'}**. "
             f"E and ν come from the elastic check test (laterally free grips); the rigid-grip tension test of the "
             f"final parameters gives E = {rt.E / 1e9:.2f} GPa, ν = {rt.nu:.3f} (a cube whose ends cannot contract). "
             f"Gf is the area under the σ–w curve of the tension test; the links' fracture energy per ligament area "
             f"is {rt.Gf_fracture:.1f} N/m. Identification {t_id:.0f} s.\n")
    fit = cal.fit
    L.append("### Elastic tests (α, β, γ)\n")
    L.append("| r = Ks/Kn | ν | E·S/(Kn·D) | ν fit residual | E fit residual |")
    L.append("|---|---|---|---|---|")
    for k in range(len(fit["r"])):
        L.append(f"| {fit['r'][k]:g} | {fit['nu'][k]:.4f} | {fit['e_over_k'][k]:.4f} | {100 * fit['nu_res'][k]:+.2f} % | {100 * fit['e_res'][k]:+.2f} % |")
    c0 = fit["checks"][0]
    L.append(f"\nLeast squares: α = {c0['alpha']:.4f}, β = {c0['beta']:.4f}, γ = {c0['gamma']:.4f}. Check tests with the "
             "target E, ν:\n")
    L.append("| check | α | β | γ | E [GPa] | ν | residual E | residual ν |")
    L.append("|---|---|---|---|---|---|---|---|")
    for k, c in enumerate(fit["checks"]):
        L.append(f"| {k} | {c['alpha']:.4f} | {c['beta']:.4f} | {c['gamma']:.4f} | {c['E'] / 1e9:.4f} | {c['nu']:.4f} | "
                 f"{100 * c['res_E']:+.2f} % | {100 * c['res_nu']:+.2f} % |")
    L.append("\n### Strength iterations (T, C0, ζ; Φi = Φc = 30° fixed)\n")
    L.append("| iter | T [MPa] | C0 [MPa] | ζ | σt [MPa] | σc [MPa] | Gf [N/m] | K/W tension | K/W compression | s |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for h in cal.history:
        L.append(f"| {h['iter']} | {h['T'] / 1e6:.4f} | {h['C0'] / 1e6:.4f} | {h['zeta']:.3f} | {h['sigma_t'] / 1e6:.4f} | "
                 f"{h['sigma_c'] / 1e6:.4f} | {h['Gf']:.1f} | {h['qs_t']:.1e} | {h['qs_c']:.1e} | {h['seconds']:.0f} |")
    L.append("\n## Quasi-static control (`fracas.calibrate.rate_check`)\n")
    lam = rc.damping_coefficient
    per = len(check.labels) // len(seeds)
    L.append(f"The identified parameters, YADE non-viscous damping λ = {lam:g}; the calibration's rates and "
             f"{args.slow_factor:g}× slower. "
             f"Compression along each of the {per} axes of the cube, on the calibration's packing (seed {seeds[0]}; its "
             f"test along {'xyz'[rc.axis]} is the identification's) and on {len(seeds) - 1} more packings of the same "
             f"generator (seeds {', '.join(str(k) for k in seeds[1:])}): one specimen per test, the peak of the ensemble "
             f"being the mean over the {len(check.labels)} tests. Criterion: mean compression peaks within 2 %. Tension "
             f"along {'xyz'[rc.axis]} of the calibration's packing only.\n")
    L.append("| test | seed | axis | ε̇ [1/s] | peak [MPa] | Gf [N/m] | K/W before the peak | steps | s |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for k, (f, s) in enumerate(zip(check.fast, check.slow)):
        rows += [("compression (calibration)", seeds[k // per], f), (f"compression, {args.slow_factor:g}× slower", seeds[k // per], s)]
    rows.append(("tension (calibration)", seeds[0], rt))
    if slow_t is not None:
        rows.append((f"tension, {args.slow_factor:g}× slower", seeds[0], slow_t))
    for name, sd, r in rows:
        gf = f"{r.Gf:.1f}" if r.mode == "tension" else "–"
        L.append(f"| {name} | {sd} | {'xyz'[r.axis]} | {r.strain_rate:.4g} | {r.peak_stress / 1e6:.3f} | {gf} | "
                 f"{r.quasi_static:.1e} | {r.steps} | {r.seconds:.0f} |")
    L.append("")
    per_test = ", ".join(f"{100 * d:+.2f}" for d in check.paired)
    txt = (f"Compression, mean over the {len(check.labels)} tests: {check.peak_fast / 1e6:.3f} MPa → "
           f"{check.peak_slow / 1e6:.3f} MPa, {100 * check.difference:+.2f} %: **{'PASS' if check.passed else 'FAIL'}** "
           f"(2 %). Per test [%]: {per_test} (standard error of their mean {100 * check.standard_error:.2f} %). "
           f"Rate check {t_slow:.0f} s.")
    if slow_t is not None:
        txt += (f" Tension: σt {100 * (slow_t.peak_stress / rt.peak_stress - 1):+.2f} %, "
                f"Gf {100 * (slow_t.Gf / rt.Gf - 1):+.2f} %.")
    txt += (" The rate × damping study behind the choice of λ and rates is in the `fracas.calibrate` module doc "
            "(\"Quasi-static control\").\n")
    L.append(txt)
    L.append("## Curves\n")
    L.append("![tension](tension.png)\n\n![compression](compression.png)\n\n![elastic fit](elastic_fit.png)\n\n"
             "![rate check](rate_check.png)\n")
    L.append("## Test conditions\n")
    L.append(f"- Grips: DEs within 1.5 diameters of each end; elastic tests block their axial translation only (laterally "
             f"free), strength tests block all 6 DOFs (rigid glued platens). Gauge length L0 = {rt.length:.4f} m, "
             f"cross-section {rt.area:.5f} m².\n"
             f"- Damping: YADE non-viscous, λ = {rc.damping_coefficient:g}. Time step 0.8·dt_crit = {rt.dt:.3e} s.\n"
             f"- Strain rates: tension {rt.strain_rate:.3g} 1/s ({rt.steps} steps, {rt.seconds:.0f} s), compression "
             f"{rc.strain_rate:.3g} 1/s ({rc.steps} steps, {rc.seconds:.0f} s).\n"
             f"- Energy balance error at the end of the final tests (fracas' own): tension {rt.energy_balance_error:.2e}, "
             f"compression {rc.energy_balance_error:.2e}.\n")
    with open(os.path.join(args.out, "RESULTS.md"), "w") as f:
        f.write("\n".join(L))


if __name__ == "__main__":
    # the identification's and the rate check's progress (fracas.calibrate, fracas.pack at INFO)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", datefmt="%H:%M:%S")
    sys.exit(main())
