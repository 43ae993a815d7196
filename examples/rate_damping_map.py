"""Compression (or tension) peak against strain rate × damping: the map behind the default damping
of fracas.calibrate (module doc, "Quasi-static control").

    python examples/rate_damping_map.py                       # the map's corners, ~10 min
    python examples/rate_damping_map.py --n 10000 --tests compression:0.2:30:2 compression:0.2:300:2

Each test is MODE:DAMPING:TRANSITS:AXIS (optionally :DT_SAFETY); all use the same parameters
(main's λ = 0.1 calibration of the 10 000-DE packing) and the packing of
examples/calibrate_concrete.py (dense_box, r_mean 5 mm, r_fuzz 0.2, seed 1). One JSON line per
test is appended to --out.
"""

import argparse
import json
import sys

import numpy as np

from fracas import calibrate, pack

PARAMS = dict(alpha=3.99739, beta=3.3137, gamma=4.84225, tensileStrength=2.69513e6, cohesion=1.52709e7,
              softening=4.76579, interactionRange=1.345)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--tests", nargs="+", default=["compression:0.1:30:2", "compression:0.4:30:2",
                                                   "compression:0.2:30:2", "compression:0.2:100:2"])
    ap.add_argument("--out", default="rate_damping_map.jsonl")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    pos, radius = pack.dense_box(1.0, 0.005, 0.2, seed=1, n=args.n, threads=args.threads)[:2]
    p = calibrate.default_params(**PARAMS)
    for spec in args.tests:
        f = spec.split(":")
        mode, lam, tr, ax = f[0], float(f[1]), float(f[2]), int(f[3])
        dts = float(f[4]) if len(f) > 4 else 0.8
        r = calibrate.uniaxial(pos, radius, p, mode, damping=lam, transits=tr, axis=ax, dt_safety=dts,
                               threads=args.threads)
        d = dict(spec=spec, n=len(pos), mode=mode, damping=lam, transits=tr, axis=ax, dt_safety=dts,
                 strain_rate=r.strain_rate, peak=r.peak_stress, peak_strain=r.peak_strain, Gf=r.Gf,
                 Gf_fracture=r.Gf_fracture, quasi_static=r.quasi_static, steps=r.steps, seconds=r.seconds)
        with open(args.out, "a") as fh:
            fh.write(json.dumps({k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                                 for k, v in d.items()}) + "\n")
        print(f"{spec}: peak {r.peak_stress / 1e6:.3f} MPa at {r.peak_strain:.3e}, Gf {r.Gf:.1f} N/m, "
              f"K/W {r.quasi_static:.1e}, {r.steps} steps, {r.seconds:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
