"""Push-out (pull-out) test of the steel–concrete interface and calibration of its law.

The interface law (``Scene.add_interface``; Rust ``fracas::laws::interface``, docs/ARCHITECTURE.md §7, paper
§5) is calibrated "on the push-out test" (paper §5). This module runs that test on a DE
specimen (:func:`pushout`) and fits the tangential parameters of the law to a target bond–slip
curve (:func:`calibrate_interface`). SI units throughout: m, s, N, Pa, Pa/m, J. Progress goes
to the ``logging`` logger ``fracas.bond``: INFO for each push-out's summary and each calibration
iteration, DEBUG for the records of a push-out.

The law, on a monotonic path
----------------------------
Per unit area of bar surface, with total slip s and accumulated plastic slip κ (module doc of
``fracas::laws::interface``): stick τ = k_t·s up to τ_stick; sliding with hardening τ_b(κ) =
τ_stick + (τ_max − τ_stick)·κ/s_peak; damage τ_b = τ_max + (τ_res − τ_max)·(κ − s_peak)/(s_res −
s_peak); residual τ_res. In total slip the curve is piecewise linear through the break points
(:func:`breakpoints`)::

    (0, 0) – (s_a, τ_stick) – (s_b, τ_max) – (s_c, τ_res) – (∞, τ_res)
    s_a = τ_stick/k_t,  s_b = τ_max/k_t + s_peak,  s_c = τ_res/k_t + s_res

:func:`law_curve` evaluates it, :func:`from_breakpoints` inverts it. The fib Model Code 2010
curve (§6.1.1.1, Table 6.1-1, ribbed bars, good bond, pull-out failure) is
:func:`mc2010_curve`: τ_max·(s/s1)^0.4 up to s1, τ_max up to s2, linear down to τ_f at s3, τ_f
beyond, with τ_max = 2.5·√f_ck [MPa], s1 = 1 mm, s2 = 2 mm, s3 = c_clear (0.5·d_bar, the
estimate of ``fracas.interface_defaults``), τ_f = 0.4·τ_max.

Push-out specimen (:func:`pushout`)
-----------------------------------
* **Concrete**: a dense packing (``fracas.pack.dense_box``, cached per size, r_mean, r_fuzz,
  seed) of a block ``width`` × ``width`` × L (the bar along z), L = the embedded length
  (default 5·d_bar, RILEM RC6's bonded length, so that the bond stress is nearly uniform along
  the bar); the DEs whose sphere overlaps the bar's cylinder (centre closer than R_s + R_c to
  the axis) are removed. Concrete material: ``CONCRETE`` (α, β, γ, γ_int of
  docs/calibration/RESULTS.md; E = 30 GPa, ν = 0.2), **elastic by default**
  (``concrete_elastic=True``: strengths 10⁶ × E, nothing cracks), so that the test measures the
  interface law and not the splitting or the cone failure of the concrete (what the MC2010
  pull-out curve assumes: a well-confined specimen); contacts off (no steel–concrete contact
  law is needed while the links hold).
* **Bar**: ``Scene.add_bar`` along the block's axis (or ``bar_offset`` from it), DEs of the
  bar diameter spaced by it, centres at z = z_lo + (k + ½)·d_bar, so that the n_b = round(L/d)
  DEs inside own the bonded length n_b·d_bar exactly (the link creation shares each steel DE's
  lateral surface π·d·L_DE among its links), plus ``protrude`` DEs beyond each face (they get
  no links: the nearest concrete centre is farther than range·(R_s + R_c)). ΣS, the total link
  area, is read from the links (``Simulation.interfaces()['area']``) and equals π·d·n_b·d when
  every inner steel DE has at least one link (checked: ``area_nominal``).
* **Support**: the concrete DEs whose centre is within ``plate`` DE diameters (1.5) of the
  supported face and farther than ``plate_hole`` (d_bar) from the bar axis are blocked (all six
  DOFs, at rest): the bearing plate of a RILEM test, with a hole around the bar. ``mode='pull'``
  pulls the bar out of the loaded face z_lo (−z) with the plate on that face; ``mode='push'``
  pushes it in (+z) with the plate on the far face.
* **Drive**: ``drive='rigid'`` (default) moves every steel DE at the imposed velocity (all DOFs
  blocked: a rigid bar). The slip is then the same all along the bar up to the concrete's
  elastic displacements (micrometres against millimetres of slip), every link goes through the
  same phases at the same time and the curve is ΣS × the local law τ(s) (up to the rolling of
  the concrete DEs, below): the clean calibration of the law, and what RILEM's short bonded
  length aims at. ``drive='end'`` moves only the
  protruding DE at the loaded end (the bar's elasticity then spreads the slip along it, as
  in a real test with a long embedment).
* **Loading**: constant velocity ``velocity`` (default 2 m/s; why: "Costs and rate" below) from
  t = 0, YADE non-viscous damping ``damping`` (0.15, ``fracas.calibrate.DAMPING``) on the free
  DEs, dt = ``dt_safety`` (0.8) × fracas' dt_crit, until the loaded end has moved ``slip_max``
  (default 8 mm, past the MC2010 s3 = 6 mm of a 12 mm bar).

Measurements (one record every slip_max/``records``)
----------------------------------------------------
* **Force** F [N]: the axial force of the concrete on the driven steel DEs (the sum of
  ``Simulation.forces`` along the motion over them), sign so that F > 0 resists the motion;
  ``force_plate``, the reaction on the plate DEs, is the same quasi-statically.
* **Slip** [m], three ways, ``slip_measure`` choosing the one of ``slip``:
  ``slip_interface``: Σ S_i·(u_s,i − u_c,i)/ΣS over the links, u the axial displacements of the
  centres of the link's steel and concrete DEs: the mean slip at the bar surface, which the
  links see, so F = k_t·ΣS·slip in stick up to the concrete DEs' rotations: they roll under the
  bond force at their surface, which moves their contact point towards the bar's motion more
  than their centre, and the stick slope on this slip is 4 % below k_t·ΣS on the default
  specimen (k_t·ΣS to 1e-5 with their rotations blocked); ``slip_loaded``: the displacement
  of the loaded end (the plate does not move), i.e. the slip a gauge between the bar end and
  the plate measures, including the concrete's elastic compliance (and, with
  ``drive='end'``, the bar's elongation); ``concrete_disp``: Σ S_i·u_c,i/ΣS.
* **Phases** from the link states (κ per link, ``Simulation.interfaces()['slip']``): the
  area-weighted fractions of links in sliding (κ > 0), damage (κ ≥ s_peak) and residual
  (κ ≥ s_res); a phase starts where its fraction reaches ½: ``phases`` = stick_end,
  damage_start, residual_start, each (slip, force); the peak (max F, the slip where it is first
  reached to 0.5 %); and the residual force (mean F once all links are residual).
* **Curve features** (:func:`curve_features`, the same definitions on any curve, simulated,
  target or law): initial stiffness K0 (least-squares slope of F on s over 10–40 % of the peak
  force, before it: the stick slope k_t·ΣS while τ_stick ≥ 0.4·τ_max), peak force and the slip
  where it is first reached to 0.5 % (``peak_slip``) and last left (``plateau_end``: the start
  of damage), residual force (mean over the last 5 % of the slip range), residual slip (first
  slip after the plateau where F is within 0.5 % of the peak-to-residual drop of the residual
  force) and area ∫F ds [J].
* **Stiffness check** (``stiffness``): K_interface (F on slip_interface; expected k_t·ΣS),
  K_loaded (F on slip_loaded), K_concrete (F on concrete_disp), and K_series = 1/(1/(k_t·ΣS) +
  1/K_concrete), the stick slope of the loaded-end curve that a rigid bar in an elastic block
  should show.
* **Energy**: ``energy_balance_error``, fracas' relative balance error at the end (work of the
  imposed motions = kinetic + elastic + dissipated + the contact switching energy, which is
  booked: round-off; ``energy_balance_max`` over the records);
  ``friction`` the slip work of the links [J].
* **Quasi-static indicator**: ``quasi_static`` = max K/W_el over the records before the peak
  with F ≥ 10 % of the peak, K the kinetic energy of the free DEs (translations and rotations;
  the free bar DEs' count relative to the imposed velocity), W_el the elastic energy of links
  (``energy()['elastic']``), as in ``fracas.calibrate``; ``quasi_static_post`` over the whole
  test.
* ``max_traction``: the largest normal traction stress (−Fn/S) any link reached [Pa], and
  ``broken`` the links broken in traction (see "The normal law" below).

Costs and rate (2-core machine of docs/calibration, one thread)
-----------------------------------------------------------------
The time step is set by the concrete DEs (dt ≈ 0.8·dt_crit ∝ r_mean: 5.7e-7 s at r_mean =
4 mm, 4.1e-7 s at 3 mm) and the steps by slip_max/(velocity·dt). The default specimen (60 mm
cube, r_mean 4 mm: 457 concrete DEs, 9 steel DEs, 22 links) needs 7043 steps for 8 mm at
2 m/s: 0.7–1.1 s of stepping plus 0.7 s of packing (first call only; packings are cached);
r_mean = 3 mm (1091 DEs, 29 links, 9656 steps) takes 2.7 s of stepping, 5.5 s with its
packing. The law is rate-independent and the concrete elastic, so the rate only brings
inertia: at 0.5, 2 and 8 m/s the peak, the residual, K0 and the plateau end agree to 1e-4
(K/W = 1.3e-5, 2.8e-4, 5.8e-3; docs/calibration/PUSHOUT.md, "rate"), hence 2 m/s. With
``drive='end'`` the force on the driven DE carries the bar's weakly damped axial vibration
(±3 %); ``force_plate`` does not.

The normal law
--------------
The tangential calibration needs every link intact through the test. While the bar slides, the
normal stress on single links scatters by (1–2.6)·τ_max around its (compressive) mean: the bond
force on each concrete DE is balanced by its cohesive links at random angles, and the DEs next
to the bar move radially by micrometres, in and out (the largest traction on a link reaches
20.9, 41.5 and 18.8 MPa at r_mean 4, 3 and 2.5 mm, τ_max = 15.8 MPa). With the continuum's
tensile strength σ_t = f_ctm ≈ 3.5 MPa for C40 (k_n = 2·E_c/((1 + ν)·d) ≈ 5e12 Pa/m: a
brittle opening of 0.7 µm) a third to a half of the links break in traction before the peak
(the first at 0.19 mm of slip, 9 of 22 by the peak, which is then 0.84·τ_max·ΣS), and a link
broken in traction carries nothing, tangentially either. The defaults therefore take σ_t =
f_cm (= σ_c), a DE-scale strength as the concrete links' T is (``src/laws/interface.rs``): the
push-out then runs through the whole bond curve with no rupture. :func:`fctm` gives the
continuum value for comparison; the calibration switches the traction rupture off altogether
(``tensileStrength`` = ``NO_RUPTURE``) so that only the tangential law is fitted.
``max_traction`` gives the demand.

Calibration (:func:`calibrate_interface`)
-----------------------------------------
Target: slips and forces, or bond stresses τ = F/ΣS (ΣS of the specimen, known once its links
are made), on the slip of ``slip_measure``.

a. **Analytic fit** (:func:`fit_law`): the tangential parameters (k_t, τ_stick, τ_max,
   s_peak, τ_res, s_res) in break-point form are fitted to the target τ(s) by least squares on
   a uniform slip grid (Levenberg–Marquardt on transformed break points that keep the law
   valid: 0 < s_a, τ_stick ≤ τ_max, s_peak > 0, τ_res ≤ τ_max, s_c > s_b), starting from the
   target's own features.
   The *reference*, the features the simulated push-out must reproduce, is the target's own
   when the fit follows it (rms misfit within ``fit_tol`` = 1 % of the peak: a piecewise-linear
   target, or a simulated one, whose rounding at the break points the simulation shares), else
   that of ΣS × the fitted law (a curve the law cannot follow, such as MC2010's (s/s1)^0.4
   ascending branch with its plateau: matching its K0, peak slip and plateau end at once is
   impossible for the law, its best piecewise-linear image is the achievable target). In that
   case the fit is redone with τ_max and τ_res held at the target's peak and residual
   (``fix_stresses``: an unconstrained L2 fit of the MC2010 curve overshoots its τ_max by 8.5 %
   to follow the steep start of (s/s1)^0.4); ``plateau=True`` fits with τ_stick = τ_max.
b. **Push-out** with the current parameters.
c. **Corrections** from the measured features M against the reference R: τ_max and τ_stick ×
   R.peak_force/M.peak_force; τ_res × R.residual_force/M.residual_force; k_t from the stick
   slopes, in series with the compliance the specimen adds, C = 1/M.K0 − 1/(k_t·ΣS):
   k_t·ΣS ← 1/(1/R.K0 − C) (or k_t × R.K0/M.K0 if 1/R.K0 − C < 0.2/R.K0); the break slips
   shifted by the misses, s_b += R.plateau_end − M.plateau_end, s_c += R.residual_slip −
   M.residual_slip. Repeat from b until every residual is within its tolerance (peak and
   residual force 1 %, K0, plateau end, residual slip and area 2 %) or ``max_iter``; the best
   iterate is returned.

Residuals are measured/reference − 1 (the iteration's) and measured/target − 1 on the
target's own features (``residuals_target``; for a curved target they keep what the
piecewise-linear law cannot follow).
"""

from __future__ import annotations

import functools
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .calibrate import IDENTIFIED, default_params

log = logging.getLogger(__name__)

__all__ = [
    "pushout",
    "PushOut",
    "calibrate_interface",
    "InterfaceCalibration",
    "law_curve",
    "mc2010_curve",
    "breakpoints",
    "from_breakpoints",
    "fit_law",
    "curve_features",
    "interface_params",
    "CONCRETE",
    "STEEL",
    "NO_RUPTURE",
    "fctm",
    "TANGENTIAL",
]

#: Concrete of docs/calibration/RESULTS.md (ordinary concrete, E = 30 GPa, ν = 0.2; α, β, γ and
#: γ_int identified on a dense_box packing, which this module's packings are too).
CONCRETE = default_params(**IDENTIFIED)
#: B500B reinforcing steel (EN 1992-1-1 Annex C: f_yk = 500 MPa, k = f_t/f_y ≥ 1.08, ε_uk ≥ 5 %).
STEEL = dict(
    young=200e9,
    poisson=0.3,
    density=7850.0,
    yieldStress=500e6,
    tangentModulus=2e9,
    ultimateStress=575e6,
    ruptureStrain=0.05,
)


def fctm(fck):
    """Mean tensile strength of concrete f_ctm [Pa] from f_ck [Pa], fib MC2010 eq. 5.1-3:
    0.3·f_ck^(2/3) [MPa] up to C50, 2.12·ln(1 + 0.1·(f_ck + 8)) beyond."""
    f = fck / 1e6
    return 1e6 * (0.3 * f ** (2.0 / 3.0) if f <= 50.0 else 2.12 * math.log(1.0 + 0.1 * (f + 8.0)))


#: A tensileStrength [Pa] that no link reaches: the normal law's traction rupture off.
NO_RUPTURE = 1e12
#: The tangential keywords of ``Scene.add_interface`` that the calibration fits.
TANGENTIAL = ("tangentStiffness", "stickStress", "peakStress", "peakSlip", "residualStress", "residualSlip")
_KEYS = (
    "normalStiffness",
    "tangentStiffness",
    "tensileStrength",
    "compressiveYield",
    "stickStress",
    "peakStress",
    "peakSlip",
    "residualStress",
    "residualSlip",
    "friction",
    "range",
    "name",
)


def _err(msg):
    import fracas

    return fracas.SceneError(msg)


def interface_params(fck=40e6, bar_diameter=0.012, interface=None, *, rupture=True):
    """The complete ``Scene.add_interface`` keywords: ``fracas.interface_defaults(fck,
    bar_diameter)`` updated with ``interface``; ``rupture=False`` sets tensileStrength to
    ``NO_RUPTURE``. Unknown keywords raise SceneError naming them."""
    import fracas

    p = dict(fracas.interface_defaults(fck, bar_diameter))
    for k, v in (interface or {}).items():
        if k not in _KEYS:
            raise _err(f"interface.{k}: unknown keyword; expected one of {', '.join(_KEYS)}")
        p[k] = v
    if not rupture:
        p["tensileStrength"] = NO_RUPTURE
    return p


# ---------------------------------------------------------------------------------------------
# the law and the target curves


def breakpoints(p):
    """Break points of the monotonic law in total slip: dict(s_a, tau_a, s_b, tau_b, s_c,
    tau_c) [m, Pa] of the ``add_interface`` keywords ``p`` (module doc)."""
    kt = p["tangentStiffness"]
    return dict(
        s_a=p["stickStress"] / kt,
        tau_a=p["stickStress"],
        s_b=p["peakStress"] / kt + p["peakSlip"],
        tau_b=p["peakStress"],
        s_c=p["residualStress"] / kt + p["residualSlip"],
        tau_c=p["residualStress"],
    )


def from_breakpoints(bp, base=None):
    """The ``add_interface`` keywords of the break points ``bp`` (see :func:`breakpoints`),
    the other keywords from ``base``: k_t = τ_a/s_a, s_peak = s_b − τ_b/k_t, s_res = s_c −
    τ_c/k_t."""
    p = dict(base or {})
    kt = bp["tau_a"] / bp["s_a"]
    p.update(
        tangentStiffness=kt,
        stickStress=bp["tau_a"],
        peakStress=bp["tau_b"],
        peakSlip=bp["s_b"] - bp["tau_b"] / kt,
        residualStress=bp["tau_c"],
        residualSlip=bp["s_c"] - bp["tau_c"] / kt,
    )
    return p


def _pl(s, bp):
    xs = [0.0, bp["s_a"], bp["s_b"], bp["s_c"]]
    ys = [0.0, bp["tau_a"], bp["tau_b"], bp["tau_c"]]
    return np.interp(np.asarray(s, float), xs, ys)


def law_curve(slip, p):
    """Bond stress τ [Pa] of the interface law ``p`` (``add_interface`` keywords, μ = 0 or no
    compression) at total slips ``slip`` [m] on a monotonic path."""
    return _pl(slip, breakpoints(p))


def mc2010_curve(slip, fck=40e6, bar_diameter=0.012, *, tau_max=None, s1=1e-3, s2=2e-3, s3=None, alpha=0.4,
                 tau_f=None):
    """fib Model Code 2010 bond stress τ(s) [Pa] (§6.1.1.1, ribbed bars, good bond, pull-out):
    τ_max·(s/s1)^α to s1, τ_max to s2, linear to τ_f at s3, τ_f beyond. Defaults: τ_max =
    2.5·√f_ck [MPa], s3 = 0.5·d_bar (c_clear, as ``fracas.interface_defaults``), τ_f =
    0.4·τ_max. ``slip`` [m], fck [Pa], bar_diameter [m]."""
    s = np.asarray(slip, float)
    tm = 2.5 * math.sqrt(fck / 1e6) * 1e6 if tau_max is None else tau_max
    s3 = 0.5 * bar_diameter if s3 is None else s3
    tf = 0.4 * tm if tau_f is None else tau_f
    t = np.where(s <= s1, tm * np.clip(s / s1, 0.0, None) ** alpha, tm)
    t = np.where((s > s2) & (s <= s3), tm + (tf - tm) * (s - s2) / (s3 - s2), t)
    return np.where(s > s3, tf, t)


# ---------------------------------------------------------------------------------------------
# features of a force–slip curve


def _slope(x, y):
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan")
    xm, ym = x.mean(), y.mean()
    return float(((x - xm) * (y - ym)).sum() / ((x - xm) ** 2).sum())


def _crossing(s, f, level, i0, i1):
    """Slip where f crosses `level` between samples i0 < i1, interpolated."""
    a, b = f[i0], f[i1]
    if b == a:
        return float(s[i1])
    w = (level - a) / (b - a)
    return float(s[i0] + min(max(w, 0.0), 1.0) * (s[i1] - s[i0]))


def curve_features(slip, force, *, peak_tol=0.005, res_tol=0.005, elastic_range=(0.1, 0.4), tail=0.05):
    """Features of a force–slip (or stress–slip) curve, the same definitions on any curve
    (module doc): dict(K0, peak_force, peak_slip, plateau_end, residual_force, residual_slip,
    area, slip_max). ``slip`` increasing [m]; ``force`` [N] (or [Pa]: then K0 [Pa/m], area
    [Pa·m])."""
    s = np.asarray(slip, float)
    f = np.asarray(force, float)
    if s.ndim != 1 or s.shape != f.shape or len(s) < 5:
        raise ValueError(f"curve_features: slip and force must be 1-D of the same length >= 5 (got {s.shape}, {f.shape})")
    if np.any(np.diff(s) < 0):
        raise ValueError("curve_features: slip must be non-decreasing")
    i_max = int(np.argmax(f))
    fmax = float(f[i_max])
    hi = fmax * (1.0 - peak_tol)
    i_first = int(np.argmax(f >= hi))
    i_last = len(f) - 1 - int(np.argmax(f[::-1] >= hi))
    peak_slip = _crossing(s, f, hi, i_first - 1, i_first) if i_first > 0 else float(s[0])
    plateau_end = _crossing(s, f, hi, i_last, i_last + 1) if i_last + 1 < len(f) else float(s[-1])
    pre = np.arange(len(f)) <= i_first
    lo_, hi_ = elastic_range
    sel = pre & (f >= lo_ * fmax) & (f <= hi_ * fmax)
    if sel.sum() < 2:
        sel = pre & (f > 0)
    # a sampled law curve starts at (0, 0): use the secant there when too few points
    K0 = _slope(s[sel], f[sel]) if sel.sum() >= 2 else float(fmax / max(peak_slip, 1e-30))
    n_tail = max(2, int(round(tail * len(s))))
    # the tail by slip range, not by samples
    tail_sel = s >= s[-1] - tail * (s[-1] - s[0])
    if tail_sel.sum() < 2:
        tail_sel = np.arange(len(s)) >= len(s) - n_tail
    f_res = float(f[tail_sel].mean())
    level = f_res + res_tol * (fmax - f_res)
    after = np.nonzero((np.arange(len(f)) > i_last) & (f <= level))[0]
    if len(after):
        j = int(after[0])
        residual_slip = _crossing(s, f, level, j - 1, j)
    else:
        residual_slip = float("nan")
    area = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s)))
    return dict(
        K0=float(K0),
        peak_force=fmax,
        peak_slip=float(peak_slip),
        plateau_end=float(plateau_end),
        residual_force=f_res,
        residual_slip=float(residual_slip),
        area=area,
        slip_max=float(s[-1]),
    )


# ---------------------------------------------------------------------------------------------
# analytic fit (a)


def _bp_from_x(x, fixed=None):
    """Break points from the unconstrained vector x (always a valid law); ``fixed`` may set
    tau_b and tau_c (x[1], x[4] are then unused)."""
    fixed = fixed or {}
    s_a = math.exp(x[0])
    tau_b = fixed.get("tau_b", math.exp(x[1]))
    tau_a = tau_b if fixed.get("plateau") else tau_b / (1.0 + math.exp(-x[2]))
    kt = tau_a / s_a
    s_b = tau_b / kt * (1.0 + math.exp(x[3]))
    tau_c = min(fixed["tau_c"], tau_b) if "tau_c" in fixed else tau_b / (1.0 + math.exp(-x[4]))
    s_c = s_b + math.exp(x[5])
    return dict(s_a=s_a, tau_a=tau_a, s_b=s_b, tau_b=tau_b, s_c=s_c, tau_c=tau_c)


def _x_from_bp(bp):
    logit = lambda r: math.log(r / (1.0 - r))  # noqa: E731
    ra = min(max(bp["tau_a"] / bp["tau_b"], 1e-4), 1.0 - 1e-6)
    rc = min(max(bp["tau_c"] / bp["tau_b"], 1e-4), 1.0 - 1e-4)
    kt = bp["tau_a"] / bp["s_a"]
    ext = max(bp["s_b"] * kt / bp["tau_b"] - 1.0, 1e-6)
    return np.array([
        math.log(bp["s_a"]),
        math.log(bp["tau_b"]),
        logit(ra),
        math.log(ext),
        logit(rc),
        math.log(max(bp["s_c"] - bp["s_b"], 1e-9)),
    ])


def _guess(s, t):
    """Break points read off a curve (its features), made valid."""
    c = curve_features(s, t)
    tb = c["peak_force"]
    K0 = c["K0"] if np.isfinite(c["K0"]) and c["K0"] > 0 else tb / max(c["peak_slip"], 1e-6)
    # stick end: where the curve leaves its initial line by 2 %
    line = K0 * s
    off = np.nonzero((s > 0) & (t < 0.98 * line) & (t > 0.2 * tb))[0]
    ta = float(t[off[0]]) if len(off) else tb
    ta = min(max(ta, 0.3 * tb), tb * (1.0 - 1e-6))
    s_a = ta / K0
    s_b = max(c["plateau_end"], tb / K0 * 1.01)
    tc = min(max(c["residual_force"], 1e-4 * tb), tb * (1.0 - 1e-4))
    s_c = c["residual_slip"] if np.isfinite(c["residual_slip"]) else c["slip_max"]
    s_c = max(s_c, s_b * 1.01)
    return dict(s_a=s_a, tau_a=ta, s_b=s_b, tau_b=tb, s_c=s_c, tau_c=tc)


def fit_law(slip, tau, *, base=None, start=None, peak=None, residual=None, plateau=False, n_grid=400,
            max_iter=200):
    """Least-squares fit of the piecewise-linear law to a target τ(s) (module doc, step a).

    ``slip`` [m] increasing, ``tau`` [Pa] (or forces [N]: the result is then in N, divide by
    ΣS); ``base``: the other ``add_interface`` keywords (kept); ``start``: starting keywords
    (default: the break points read off the curve); ``peak``, ``residual``: τ_max and τ_res
    held at these values [Pa] (None: fitted too); ``plateau``: τ_stick = τ_max (stick, then
    sliding at τ_max: a plateau instead of a hardening branch). Returns (params, info) with info =
    dict(breakpoints, rms (relative to the peak), iterations)."""
    s = np.asarray(slip, float)
    t = np.asarray(tau, float)
    if s.ndim != 1 or s.shape != t.shape or len(s) < 5:
        raise ValueError("fit_law: slip and tau must be 1-D arrays of the same length >= 5")
    grid = np.linspace(0.0, float(s[-1]), n_grid)
    tg = np.interp(grid, s, t, left=0.0)
    scale = float(np.abs(tg).max())
    fixed = {}
    if peak is not None:
        fixed["tau_b"] = float(peak)
    if residual is not None:
        fixed["tau_c"] = float(residual)
    if plateau:
        fixed["plateau"] = True
    bp0 = breakpoints(start) if start else _guess(grid, tg)
    bp0.update({k: v for k, v in fixed.items() if k != "plateau"})
    if plateau:
        bp0["tau_a"] = bp0["tau_b"]
    elif bp0["tau_a"] > bp0["tau_b"]:
        bp0["tau_a"] = bp0["tau_b"] * (1.0 - 1e-6)
    bp0["s_b"] = max(bp0["s_b"], bp0["tau_b"] / (bp0["tau_a"] / bp0["s_a"]) * 1.001)
    bp0["s_c"] = max(bp0["s_c"], bp0["s_b"] * 1.001)
    x = _x_from_bp(bp0)

    def res(x):
        return (_pl(grid, _bp_from_x(x, fixed)) - tg) / scale

    r = res(x)
    lam = 1e-2
    it = 0
    for it in range(max_iter):
        J = np.empty((len(r), len(x)))
        for k in range(len(x)):
            h = 1e-6 * max(1.0, abs(x[k]))
            xp = x.copy()
            xp[k] += h
            J[:, k] = (res(xp) - r) / h
        A = J.T @ J
        g = J.T @ r
        improved = False
        for _ in range(20):
            try:
                dx = -np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), g)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            dx = np.clip(dx, -2.0, 2.0)
            rn = res(x + dx)
            if rn @ rn < r @ r:
                x, r = x + dx, rn
                lam = max(lam / 3.0, 1e-9)
                improved = True
                break
            lam *= 4.0
        if not improved or np.abs(dx).max() < 1e-9:
            break
    bp = _bp_from_x(x, fixed)
    return from_breakpoints(bp, base), dict(breakpoints=bp, rms=float(math.sqrt(r @ r / len(r))), iterations=it + 1)


# ---------------------------------------------------------------------------------------------
# the push-out test


@functools.lru_cache(maxsize=8)
def _packing(size, r_mean, r_fuzz, seed):
    from . import pack

    pos, rad = pack.dense_box(size, r_mean, r_fuzz=r_fuzz, seed=seed)
    pos.setflags(write=False)
    rad.setflags(write=False)
    return pos, rad


@dataclass
class PushOut:
    """Result of :func:`pushout` (module doc for every definition). Arrays are per record."""

    interface: dict  #: the add_interface keywords used
    mode: str
    drive: str
    slip_measure: str
    bar_diameter: float  #: [m]
    embedded_length: float  #: bonded length n_b·d_bar [m]
    block: tuple  #: block extents (x, y, z) [m]
    r_mean: float  #: [m]
    velocity: float  #: [m/s]
    damping: float  #: YADE non-viscous λ [-]
    dt: float  #: [s]
    n_concrete: int
    n_steel: int
    n_plate: int
    links: int  #: interface links
    area: float  #: ΣS, total link area [m²]
    area_nominal: float  #: π·d·n_b·d [m²]
    steps: int = 0
    seconds: float = 0.0  #: wall time of the whole call [s]
    seconds_run: float = 0.0  #: wall time of the stepping [s]
    time: np.ndarray = None  #: [s]
    slip: np.ndarray = None  #: the slip of ``slip_measure`` [m]
    slip_interface: np.ndarray = None  #: [m]
    slip_loaded: np.ndarray = None  #: [m]
    concrete_disp: np.ndarray = None  #: [m]
    force: np.ndarray = None  #: [N]
    force_plate: np.ndarray = None  #: [N]
    kinetic: np.ndarray = None  #: free DEs [J]
    elastic: np.ndarray = None  #: [J]
    friction: np.ndarray = None  #: accumulated link slip work [J]
    balance: np.ndarray = None  #: relative energy balance error [-]
    frac_sliding: np.ndarray = None  #: area fraction of links with κ > 0
    frac_damage: np.ndarray = None  #: area fraction with κ ≥ s_peak
    frac_residual: np.ndarray = None  #: area fraction with κ ≥ s_res
    broken: np.ndarray = None  #: links broken in traction
    phases: dict = field(default_factory=dict)
    features: dict = field(default_factory=dict)
    stiffness: dict = field(default_factory=dict)
    quasi_static: float = float("nan")
    quasi_static_post: float = float("nan")
    energy_balance_error: float = float("nan")
    energy_balance_max: float = float("nan")
    max_traction: float = float("nan")  #: largest normal traction stress on a link [Pa]
    concrete_broken: int = 0  #: cohesive concrete links broken

    def law_force(self, slip=None):
        """ΣS·τ(s) of the law used, at ``slip`` (default: this test's slips) [N]."""
        s = self.slip_interface if slip is None else slip
        return self.area * law_curve(s, self.interface)

    def summary(self):
        ph, f = self.phases, self.features
        return (
            f"push-out ({self.mode}, {self.drive} bar, d = {self.bar_diameter * 1e3:g} mm, L = "
            f"{self.embedded_length * 1e3:g} mm, {self.n_concrete} concrete DEs, {self.links} links, "
            f"ΣS = {self.area * 1e4:.4f} cm²): peak {f['peak_force'] / 1e3:.3f} kN at {f['peak_slip'] * 1e3:.3f} mm, "
            f"residual {f['residual_force'] / 1e3:.3f} kN, K0 {f['K0'] / 1e6:.2f} N/mm, "
            f"stick end {ph['stick_end'][0] * 1e3:.3f} mm, damage {ph['damage_start'][0] * 1e3:.3f} mm, "
            f"residual from {ph['residual_start'][0] * 1e3:.3f} mm; K/W {self.quasi_static:.1e}, "
            f"energy error {self.energy_balance_error:.1e}, broken {int(self.broken[-1])} "
            f"({self.steps} steps, {self.seconds_run:.1f} s stepping, {self.seconds:.1f} s)"
        )


def _check_pos(name, v, unit, allow_zero=False):
    ok = v is not None and np.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        raise _err(f"pushout: {name} = {v!r}: expected a finite value {'>=' if allow_zero else '>'} 0 [{unit}]")
    return float(v)


def _specimen(interface, *, fck, bar_diameter, embedded_length, width, bar_offset, r_mean, r_fuzz, seed,
              mode, drive, velocity, damping, concrete, concrete_elastic, steel, plate, plate_hole, protrude,
              contacts, dt_safety, threads):
    import fracas

    d = _check_pos("bar_diameter", bar_diameter, "m")
    if d <= 0.004:
        raise _err(f"pushout: bar_diameter = {d}: expected > 0.004 [m] (the MC2010 defaults need c_clear > s2)")
    L = _check_pos("embedded_length", 5.0 * d if embedded_length is None else embedded_length, "m")
    W = _check_pos("width", 5.0 * d if width is None else width, "m")
    rm = _check_pos("r_mean", r_mean, "m")
    _check_pos("velocity", velocity, "m/s")
    _check_pos("damping", damping, "-", allow_zero=True)
    _check_pos("plate", plate, "DE diameters")
    if not (0.0 <= r_fuzz < 1.0):
        raise _err(f"pushout: r_fuzz = {r_fuzz!r}: expected a value in [0, 1)")
    if mode not in ("pull", "push"):
        raise _err(f"pushout: mode = {mode!r}: expected 'pull' or 'push'")
    if drive not in ("rigid", "end"):
        raise _err(f"pushout: drive = {drive!r}: expected 'rigid' or 'end'")
    n_b = int(round(L / d))
    if n_b < 1:
        raise _err(f"pushout: embedded_length = {L}: expected at least one bar diameter ({d} m)")
    off = np.asarray(bar_offset, float).reshape(-1)
    if off.shape != (2,) or not np.all(np.isfinite(off)):
        raise _err(f"pushout: bar_offset = {bar_offset!r}: expected (dx, dy) [m]")
    cover = 0.5 * W - np.abs(off).max() - 0.5 * d
    if cover < 2.0 * rm:
        raise _err(
            f"pushout: bar_offset = {tuple(off)}: the bar (diameter {d} m) must lie inside the block of width {W} m "
            f"with a cover of at least one DE diameter ({2 * rm:g} m); the cover is {cover:g} m"
        )
    if rm * (1.0 - r_fuzz) < 0.5 * d / 3.0:
        import warnings

        warnings.warn(
            f"pushout: DEs smaller than R_s/3 ({d / 6:g} m): a concrete DE tangent to the bar may be farther than "
            "range·(R_s + R_c) from the steel DEs and get no link (fracas::laws::interface, range)",
            stacklevel=3,
        )
    itf = interface_params(fck, d, interface)
    # packing of the block, bar hole
    pos0, rad0 = _packing((float(W), float(W), float(n_b * d)), float(rm), float(r_fuzz), int(seed))
    lo = (pos0 - rad0[:, None]).min(0)
    hi = (pos0 + rad0[:, None]).max(0)
    c = 0.5 * (lo + hi)
    ax = c[:2] + off
    rr = np.hypot(pos0[:, 0] - ax[0], pos0[:, 1] - ax[1])
    keep = rr > 0.5 * d + rad0
    pos = np.array(pos0[keep])
    rad = np.array(rad0[keep])
    rr = rr[keep]
    z_lo, z_hi = float(lo[2]), float(hi[2])
    plate_hole = d if plate_hole is None else _check_pos("plate_hole", plate_hole, "m")
    layer = plate * 2.0 * rm
    if mode == "pull":
        on_plate = pos[:, 2] <= z_lo + layer
    else:
        on_plate = pos[:, 2] >= z_hi - layer
    on_plate &= rr > plate_hole
    # scene
    sc = fracas.Scene()
    cp = dict(CONCRETE)
    cp.update(concrete or {})
    if concrete_elastic:
        cp["tensileStrength"] = cp["cohesion"] = 1e6 * cp["young"]
    mc = sc.add_concrete_material(**cp)
    sp = dict(STEEL)
    sp.update(steel or {})
    ms = sc.add_steel_material(**sp)
    nc = len(pos)
    sc.add_spheres(pos, rad, mc, blocked=np.where(on_plate, 63, 0).astype(np.int64))
    k = np.arange(-protrude, n_b + protrude)
    zs = z_lo + (k + 0.5) * d
    pts = np.column_stack([np.full(len(zs), ax[0]), np.full(len(zs), ax[1]), zs])
    sid = sc.add_bar(pts, d, ms)
    sgn = -1.0 if mode == "pull" else 1.0
    if drive == "rigid":
        driven = np.arange(len(sid))
    else:
        driven = np.array([0])  # the protruding DE at the loaded face z_lo
    # every bar DE starts at the imposed velocity (the free ones of drive='end' too: no
    # shock wave in the bar at t = 0), the driven ones keep it (blocked)
    vel = np.zeros((len(sid), 3))
    vel[:, 2] = sgn * velocity
    sc.set_motion(sid, vel=vel)
    sc.set_motion(sid[driven], blocked="xyzXYZ")
    itf_kw = {kk: v for kk, v in itf.items() if kk != "name"}
    sc.add_interface(ms, mc, name=itf.get("name"), **itf_kw)
    sc.damping = float(damping)
    sc.contacts = bool(contacts)
    sim = fracas.Simulation(sc, track_energy=True, dt_safety=dt_safety, dt_policy="stop", threads=threads)
    geo = dict(d=d, L=n_b * d, W=W, n_b=n_b, nc=nc, z_lo=z_lo, z_hi=z_hi, sgn=sgn, on_plate=on_plate,
               steel_rows=nc + np.arange(len(sid)), driven_rows=nc + driven, block=tuple(float(x) for x in hi - lo))
    return sc, sim, itf, geo


def pushout(
    interface=None,
    *,
    fck=40e6,
    bar_diameter=0.012,
    embedded_length=None,
    width=None,
    bar_offset=(0.0, 0.0),
    r_mean=0.004,
    r_fuzz=0.2,
    seed=1,
    slip_max=8e-3,
    velocity=2.0,
    damping=0.15,
    mode="pull",
    drive="rigid",
    slip_measure="interface",
    concrete=None,
    concrete_elastic=True,
    steel=None,
    plate=1.5,
    plate_hole=None,
    protrude=2,
    contacts=False,
    records=400,
    dt_safety=0.8,
    threads=1,
):
    """Simulated push-out / pull-out test of a bar in a concrete DE block (module doc).

    interface: ``add_interface`` keywords overriding ``fracas.interface_defaults(fck,
    bar_diameter)``; fck [Pa]; bar_diameter [m]; embedded_length [m] (default 5·d, rounded to
    a whole number of bar DEs); width [m] of the square block (default 5·d); bar_offset (dx,
    dy) [m] of the bar axis from the block's; r_mean [m], r_fuzz, seed: the packing; slip_max
    [m]: imposed displacement of the loaded end; velocity [m/s]; damping: YADE λ; mode 'pull'
    or 'push'; drive 'rigid' or 'end'; slip_measure 'interface' or 'loaded' (the slip of the
    returned ``slip``, features and phases); concrete, steel: material keywords over
    ``CONCRETE``, ``STEEL``; concrete_elastic: concrete strengths 10⁶·E; plate [DE diameters],
    plate_hole [m] (default d): the support; protrude: bar DEs beyond each face; contacts:
    frictional contacts on; records: about how many records; dt_safety; threads: fracas
    thread pool. Returns a :class:`PushOut`.
    """
    t0 = time.perf_counter()
    smax = _check_pos("slip_max", slip_max, "m")
    if slip_measure not in ("interface", "loaded"):
        raise _err(f"pushout: slip_measure = {slip_measure!r}: expected 'interface' or 'loaded'")
    if not (isinstance(records, (int, np.integer)) and records >= 10):
        raise _err(f"pushout: records = {records!r}: expected an integer >= 10")
    if not (isinstance(protrude, (int, np.integer)) and protrude >= 1):
        raise _err(f"pushout: protrude = {protrude!r}: expected an integer >= 1 (the loaded end is driven)")
    sc, sim, itf, g = _specimen(
        interface, fck=fck, bar_diameter=bar_diameter, embedded_length=embedded_length, width=width,
        bar_offset=bar_offset, r_mean=r_mean, r_fuzz=r_fuzz, seed=seed, mode=mode, drive=drive,
        velocity=velocity, damping=damping, concrete=concrete, concrete_elastic=concrete_elastic, steel=steel,
        plate=plate, plate_hole=plate_hole, protrude=protrude, contacts=contacts, dt_safety=dt_safety,
        threads=threads,
    )
    links = sim.interfaces()
    m = len(links["area"])
    if m == 0:
        raise _err("pushout: no interface link was made (DEs too small or too far from the bar: see range)")
    S = np.asarray(links["area"], float)
    SS = float(S.sum())
    sf = np.asarray(links["steel_first"], bool)
    rows = np.asarray(links["rows"], np.int64)
    st_row = np.where(sf, rows[:, 0], rows[:, 1])
    co_row = np.where(sf, rows[:, 1], rows[:, 0])
    d, nc, sgn = g["d"], g["nc"], g["sgn"]
    X0 = np.array(sim.positions)
    masses = np.asarray(sc.masses, float)
    radii = np.asarray(sc.radii, float)
    inertia = 0.4 * masses * radii**2
    free = np.ones(len(X0), bool)
    free[g["on_plate"].nonzero()[0]] = False
    free[g["driven_rows"]] = False
    plate_rows = np.nonzero(g["on_plate"])[0]
    v_ref = np.zeros((len(X0), 3))
    v_ref[g["steel_rows"], 2] = sgn * velocity
    drv = g["driven_rows"]
    loaded_row = g["steel_rows"][0]
    kp, kr = itf["peakSlip"], itf["residualSlip"]
    n_links0 = sim.num_links[1]
    dt = sim.dt
    nsteps = int(math.ceil(smax / (velocity * dt)))
    every = max(1, nsteps // records)
    rec = {k: [] for k in ("time", "si", "sl", "uc", "F", "Fp", "kin", "el", "fr", "bal", "fs", "fd", "fres", "brk")}
    max_trac = 0.0
    t1 = time.perf_counter()
    while sim.step < nsteps:
        sim.run(min(every, nsteps - sim.step))
        X = sim.positions
        F = sim.forces
        uz = sgn * (X[:, 2] - X0[:, 2])  # displacement along the motion
        it = sim.interfaces()
        kap = np.asarray(it["slip"], float)
        intact = ~np.asarray(it["broken"], bool)
        sn = np.asarray(it["normal_force"], float) / S
        max_trac = max(max_trac, float((-sn[intact]).max()) if intact.any() else 0.0)
        e = sim.energy()
        v = sim.velocities
        w = sim.angular_velocities
        v = v - v_ref  # the free bar DEs' motion relative to the imposed one
        kin = 0.5 * float((masses[free] * (v[free] ** 2).sum(1)).sum() + (inertia[free] * (w[free] ** 2).sum(1)).sum())
        uc = float((S * uz[co_row]).sum() / SS)
        rec["time"].append(sim.time)
        rec["si"].append(float((S * (uz[st_row] - uz[co_row])).sum() / SS))
        rec["sl"].append(float(uz[loaded_row]))
        rec["uc"].append(uc)
        rec["F"].append(float(-sgn * F[drv, 2].sum()))
        rec["Fp"].append(float(sgn * F[plate_rows, 2].sum()))
        rec["kin"].append(kin)
        rec["el"].append(e["elastic"])
        rec["fr"].append(e["friction"])
        rec["bal"].append(e["balance_error"])
        rec["fs"].append(float(S[kap > 0].sum() / SS))
        rec["fd"].append(float(S[kap >= kp].sum() / SS))
        rec["fres"].append(float(S[kap >= kr].sum() / SS))
        rec["brk"].append(int((~intact).sum()))
        if len(rec["F"]) % 40 == 0:
            log.debug("pushout: step %d/%d, slip %.3f mm, F %.3f kN", sim.step, nsteps, rec["si"][-1] * 1e3,
                      rec["F"][-1] / 1e3)
    t_run = time.perf_counter() - t1
    a = {k: np.asarray(v) for k, v in rec.items()}
    res = PushOut(
        interface=itf, mode=mode, drive=drive, slip_measure=slip_measure, bar_diameter=d, embedded_length=g["L"],
        block=g["block"], r_mean=float(r_mean), velocity=float(velocity), damping=float(damping), dt=dt,
        n_concrete=nc, n_steel=len(g["steel_rows"]), n_plate=int(g["on_plate"].sum()), links=m, area=SS,
        area_nominal=math.pi * d * g["L"], steps=int(sim.step), seconds_run=t_run,
        time=a["time"], slip_interface=a["si"], slip_loaded=a["sl"], concrete_disp=a["uc"], force=a["F"],
        force_plate=a["Fp"], kinetic=a["kin"], elastic=a["el"], friction=a["fr"], balance=a["bal"],
        frac_sliding=a["fs"], frac_damage=a["fd"], frac_residual=a["fres"], broken=a["brk"].astype(np.int64),
    )
    res.slip = res.slip_interface if slip_measure == "interface" else res.slip_loaded
    res.max_traction = max_trac
    res.concrete_broken = int(n_links0 - sim.num_links[0])
    res.energy_balance_error = float(a["bal"][-1])
    res.energy_balance_max = float(np.abs(a["bal"]).max())
    _analyse(res)
    res.seconds = time.perf_counter() - t0
    log.info("pushout: %s", res.summary())
    return res


def _first_at(frac, s, f, level=0.5):
    i = np.nonzero(frac >= level)[0]
    if not len(i):
        return (float("nan"), float("nan"))
    return (float(s[i[0]]), float(f[i[0]]))


def _analyse(res):
    s = _monotone(res.slip)
    F = res.force
    res.features = curve_features(s, F)
    res.phases = dict(
        stick_end=_first_at(res.frac_sliding, s, F),
        damage_start=_first_at(res.frac_damage, s, F),
        residual_start=_first_at(res.frac_residual, s, F),
        peak=(res.features["peak_slip"], res.features["peak_force"]),
    )
    allres = res.frac_residual >= 0.999
    res.phases["residual_force"] = float(F[allres].mean()) if allres.any() else float("nan")
    # stiffness check (stick, before the peak, 10–40 % of it)
    i_pk = int(np.argmax(F))
    sel = (np.arange(len(F)) <= i_pk) & (F >= 0.1 * F.max()) & (F <= 0.4 * F.max()) & (res.frac_sliding == 0)
    kt_ss = res.interface["tangentStiffness"] * res.area
    K_c = _slope(res.concrete_disp[sel], F[sel])
    res.stiffness = dict(
        kt_area=kt_ss,
        K_interface=_slope(res.slip_interface[sel], F[sel]),
        K_loaded=_slope(res.slip_loaded[sel], F[sel]),
        K_concrete=K_c,
        K_series=1.0 / (1.0 / kt_ss + 1.0 / K_c) if np.isfinite(K_c) and K_c > 0 else float("nan"),
        points=int(sel.sum()),
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(res.elastic > 0, res.kinetic / res.elastic, np.inf)
    first = int(np.argmax(F >= 0.1 * F.max()))
    qs = ratio[first : i_pk + 1]
    res.quasi_static = float(qs.max()) if len(qs) else float("nan")
    res.quasi_static_post = float(ratio[first:].max())


def _monotone(s):
    """The running maximum (a record's slip can dip by rounding while the force unloads)."""
    return np.maximum.accumulate(np.asarray(s, float))


# ---------------------------------------------------------------------------------------------
# calibration


@dataclass
class InterfaceCalibration:
    """Result of :func:`calibrate_interface`.

    params: the fitted ``add_interface`` keywords; fit: the analytic fit (a) (params,
    breakpoints, rms); reference: features of ΣS × the fitted law (the iteration's target);
    target_features: features of the target curve itself; measured: features of the best
    push-out; residuals: measured/reference − 1; residuals_target: measured/target − 1;
    converged; history: one dict per iteration (params, measured, residuals); curves: the
    :class:`PushOut` of each iteration ('iter k') and 'final'; target: (slip, force) [m, N];
    area: ΣS [m²]; seconds: wall time.
    """

    params: dict
    fit: dict
    reference: dict
    target_features: dict
    measured: dict
    residuals: dict
    residuals_target: dict
    converged: bool
    history: list = field(default_factory=list)
    curves: dict = field(default_factory=dict)
    target: tuple = ()
    area: float = float("nan")
    seconds: float = 0.0

    def report(self):
        lines = ["fitted interface parameters (analytic fit -> final):"]
        units = dict(tangentStiffness="Pa/m", stickStress="Pa", peakStress="Pa", peakSlip="m", residualStress="Pa",
                     residualSlip="m")
        for k in TANGENTIAL:
            lines.append(f"  {k:16s} {self.fit['params'][k]:.6g} -> {self.params[k]:.6g} [{units[k]}]")
        lines.append("feature: measured / reference (residual) / target (residual):")
        for k in RESIDUAL_KEYS:
            lines.append(
                f"  {k:15s} {self.measured[k]:.6g} / {self.reference[k]:.6g} ({100 * self.residuals[k]:+.2f} %) / "
                f"{self.target_features[k]:.6g} ({100 * self.residuals_target[k]:+.2f} %)"
            )
        lines.append(f"converged: {self.converged} after {len(self.history)} push-out(s), {self.seconds:.1f} s")
        return "\n".join(lines)


#: features compared by the calibration, and their tolerances (relative)
RESIDUAL_KEYS = ("peak_force", "peak_slip", "plateau_end", "residual_force", "residual_slip", "K0", "area")
TOLERANCES = dict(peak_force=0.01, residual_force=0.01, K0=0.02, plateau_end=0.02, residual_slip=0.02, area=0.02)


def _resid(m, r):
    out = {}
    for k in RESIDUAL_KEYS:
        a, b = m.get(k, float("nan")), r.get(k, float("nan"))
        out[k] = float(a / b - 1.0) if np.isfinite(a) and np.isfinite(b) and b != 0 else float("nan")
    return out


def _score(res, tol):
    return max(abs(res[k]) / t if np.isfinite(res[k]) else np.inf for k, t in tol.items())


def calibrate_interface(
    target_slip,
    target_force=None,
    target_stress=None,
    *,
    start=None,
    fck=40e6,
    bar_diameter=0.012,
    slip_measure="interface",
    tolerances=None,
    max_iter=6,
    reference="auto",
    fit_tol=0.01,
    fix_stresses=True,
    plateau=False,
    rupture=False,
    **pushout_kw,
):
    """Fits the tangential interface parameters so that the simulated push-out matches a
    target curve (module doc, "Calibration").

    target_slip [m] increasing, with target_force [N] or target_stress [Pa] (τ = F/ΣS of the
    specimen); start: ``add_interface`` keywords (default ``fracas.interface_defaults(fck,
    bar_diameter)``); its normal law is kept, with the traction rupture off unless
    ``rupture``; slip_measure: the slip of the target ('interface' or 'loaded');
    tolerances: dict over ``TOLERANCES``; max_iter: push-outs at most; reference: what the
    simulated features must match, 'target' (the target curve's own features), 'fit' (those of
    ΣS × the analytically fitted law) or 'auto' (the target's when the fit's rms misfit is
    within ``fit_tol`` of the peak, i.e. the law can follow the target, else the fit's);
    fix_stresses: when the fit is the reference, it keeps τ_max and τ_res at the target's
    peak and residual (False: least squares on them too); plateau: fit with τ_stick = τ_max (see
    :func:`fit_law`; the iteration then scales τ_stick with τ_max and keeps the plateau);
    pushout_kw: keywords of
    :func:`pushout` (slip_max defaults to the target's last slip). Returns an
    :class:`InterfaceCalibration`.
    """
    t0 = time.perf_counter()
    s_t = np.asarray(target_slip, float)
    if s_t.ndim != 1 or len(s_t) < 5 or not np.all(np.isfinite(s_t)) or np.any(np.diff(s_t) <= 0) or s_t[0] < 0:
        raise _err("calibrate_interface: target_slip: expected an increasing 1-D array of >= 5 finite slips >= 0 [m]")
    if (target_force is None) == (target_stress is None):
        raise _err("calibrate_interface: give exactly one of target_force [N] and target_stress [Pa]")
    y = np.asarray(target_force if target_force is not None else target_stress, float)
    name = "target_force" if target_force is not None else "target_stress"
    if y.shape != s_t.shape or not np.all(np.isfinite(y)):
        raise _err(f"calibrate_interface: {name}: expected finite values, one per slip ({s_t.shape})")
    tol = dict(TOLERANCES)
    for k, v in (tolerances or {}).items():
        if k not in TOLERANCES:
            raise _err(f"calibrate_interface: tolerances.{k}: unknown; expected one of {', '.join(TOLERANCES)}")
        tol[k] = float(v)
    base = interface_params(fck, bar_diameter, start, rupture=rupture)
    kw = dict(pushout_kw)
    kw.setdefault("slip_max", float(s_t[-1]))
    kw["slip_measure"] = slip_measure
    for bad in ("interface", "fck", "bar_diameter"):
        if bad in kw:
            raise _err(f"calibrate_interface: {bad} is set by start/fck/bar_diameter, not as a pushout keyword")
    # ΣS of the specimen (links are made at t = 0: build it, run nothing)
    probe = {k: kw[k] for k in ("embedded_length", "width", "bar_offset", "r_mean", "r_fuzz", "seed", "mode", "drive",
                                "protrude", "plate", "plate_hole") if k in kw}
    area = _area(base, fck, bar_diameter, probe)
    tau_t = y / area if target_force is not None else y
    F_t = tau_t * area
    # (a) analytic fit: free; if the law cannot follow the target, again with the peak and
    # residual stresses held at the target's (fix_stresses), and that fit is the reference
    if reference not in ("auto", "target", "fit"):
        raise _err(f"calibrate_interface: reference = {reference!r}: expected 'auto', 'target' or 'fit'")
    p_fit, info = fit_law(s_t, tau_t, base=base, plateau=plateau)
    use_target = reference == "target" or (reference == "auto" and info["rms"] <= fit_tol)
    if not use_target and fix_stresses:
        tf = curve_features(s_t, tau_t)
        p_fit, info = fit_law(s_t, tau_t, base=base, peak=tf["peak_force"], residual=tf["residual_force"],
                              plateau=plateau)
    grid = np.linspace(0.0, float(s_t[-1]), 2000)
    fitted_features = curve_features(grid, area * law_curve(grid, p_fit))
    target_features = curve_features(s_t, F_t)
    reference = target_features if use_target else fitted_features
    log.info("calibrate_interface: ΣS = %.6g m²; analytic fit rms %.2e of the peak: %s", area, info["rms"],
             ", ".join(f"{k} {p_fit[k]:.5g}" for k in TANGENTIAL))
    p = dict(p_fit)
    history, curves = [], {}
    best = None
    for it in range(max_iter):
        r = pushout(p, fck=fck, bar_diameter=bar_diameter, **kw)
        curves[f"iter {it}"] = r
        M = curve_features(_monotone(r.slip), r.force)
        res = _resid(M, reference)
        sc = _score(res, tol)
        history.append(dict(iter=it, params={k: p[k] for k in TANGENTIAL}, measured=M, residuals=res, score=sc,
                            seconds=r.seconds))
        log.info("calibrate_interface: iter %d: %s (%.1f s)", it,
                 ", ".join(f"{k} {100 * v:+.2f} %" for k, v in res.items()), r.seconds)
        if best is None or sc < best[0]:
            best = (sc, it, dict(p), r, M, res)
        if sc <= 1.0:
            break
        # (c) corrections
        bp = breakpoints(p)
        kt = p["tangentStiffness"]
        f_pk = reference["peak_force"] / M["peak_force"]
        f_res = reference["residual_force"] / M["residual_force"] if M["residual_force"] > 0 else 1.0
        C = 1.0 / M["K0"] - 1.0 / (kt * area)
        inv = 1.0 / reference["K0"] - C
        kt_new = 1.0 / (inv * area) if inv > 0.2 / reference["K0"] else kt * reference["K0"] / M["K0"]
        tau_b = bp["tau_b"] * f_pk
        tau_a = min(bp["tau_a"] * f_pk, tau_b)
        tau_c = min(bp["tau_c"] * f_res, tau_b * (1.0 - 1e-6))
        s_b = bp["s_b"] + (reference["plateau_end"] - M["plateau_end"])
        s_c = bp["s_c"] + ((reference["residual_slip"] - M["residual_slip"])
                           if np.isfinite(reference["residual_slip"]) and np.isfinite(M["residual_slip"]) else 0.0)
        s_a = tau_a / kt_new
        s_b = max(s_b, tau_b / kt_new * (1.0 + 1e-6))
        s_c = max(s_c, s_b * (1.0 + 1e-3))
        p = from_breakpoints(dict(s_a=s_a, tau_a=tau_a, s_b=s_b, tau_b=tau_b, s_c=s_c, tau_c=tau_c), p)
    sc, it, p_best, r_best, M, res = best
    curves["final"] = r_best
    return InterfaceCalibration(
        params=p_best,
        fit=dict(params=p_fit, features=fitted_features, reference="target" if use_target else "fit", **info),
        reference=reference,
        target_features=target_features,
        measured=M,
        residuals=res,
        residuals_target=_resid(M, target_features),
        converged=bool(sc <= 1.0),
        history=history,
        curves=curves,
        target=(s_t, F_t),
        area=area,
        seconds=time.perf_counter() - t0,
    )


def _area(itf, fck, bar_diameter, kw):
    """ΣS of the push-out specimen of these keywords (the links are made, nothing is run)."""
    defaults = dict(embedded_length=None, width=None, bar_offset=(0.0, 0.0), r_mean=0.004, r_fuzz=0.2, seed=1,
                    mode="pull", drive="rigid", protrude=2, plate=1.5, plate_hole=None)
    defaults.update(kw)
    _, sim, _, _ = _specimen(itf, fck=fck, bar_diameter=bar_diameter, velocity=1.0, damping=0.15, concrete=None,
                             concrete_elastic=True, steel=None, contacts=False, dt_safety=0.8, threads=1, **defaults)
    return float(np.asarray(sim.interfaces()["area"]).sum())
