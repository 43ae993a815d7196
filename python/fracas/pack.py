"""Dense, isotropic, polydisperse sphere packings made with fracas itself.

:func:`dense_box` fills a box with spheres the way a laboratory would compact a granular
sample: a loose random cloud is squeezed by six frictionless walls until it is dense, then
left to come to rest. The result is what the cohesive concrete model of Hentz et al. (2004)
needs (``fracas.calibrate``, Hentz et al. 2004; Jerier et al. 2010): a random, isotropic, polydisperse
packing whose solid fraction and coordination are those of random close packing, so that the
interaction range γ_int gives about 12 links per DE near γ_int ≈ 1.3–1.4 (see ``stats``).

Algorithm (all lengths scale with ``r_mean``; a run is deterministic for a given ``seed``):

1. **Radii**: n values uniform in r_mean·[1 − r_fuzz, 1 + r_fuzz] (YADE ``makeCloud``'s
   ``rRelFuzz``). Unless given, n = φ_guess·V/⟨4/3·π·r³⟩ with ⟨r³⟩ = r_mean³·(1 + r_fuzz²)
   and φ_guess = 0.64, so that the final box is close to ``size``.
2. **Loose cloud**: random sequential addition (largest first, uniform positions, rejection
   of any overlap, cell grid of side 2·r_max) in the box ``size`` scaled by
   (φ_guess/φ_loose)^(1/3) about its centre, φ_loose = 0.30 (RSA saturates near 0.38).
3. **Isotropic compression**: the spheres get a frictionless ``FrictMat`` (frictionAngle = 0,
   ks = 0: no torque, no rotation, so the packing jams at random close packing, not at the
   looser packing of frictional spheres). Six walls (YADE ``utils.wall``) move inward with
   imposed velocities v_k = ε̇·L_k/2 (the same strain rate on the three axes: isotropic), and
   each phase starts the spheres on the matching affine velocity field v = −ε̇·(x − centre)
   (no fluctuation), so that the cloud densifies homogeneously instead of piling up against
   the walls. The strain per step ε̇·Δt is ``rates[0]`` = 1e-3 (gas) until the box solid
   fraction reaches 0.45, ``rates[1]`` = 1e-4 until 0.55, then ``rates[2]`` = 1e-5 until the
   mean overlap of the contacts ⟨Ra + Rb − D⟩/r_mean, once it has started rising (collisions
   in the still loose packing give transient overlaps), reaches ``dyn_factor``·
   ``target_overlap`` (3·0.002), or the box solid fraction reaches ``target_fraction``. Each
   phase rebuilds the simulation from the current state, walls at their current positions.
   YADE non-viscous damping λ = ``damping`` (0.5).
4. **Relaxation**: walls stopped, spheres at rest, run until the kinetic energy is below
   ``relax_tol`` (1e-4) × the elastic energy or for ``relax_steps`` (2000) steps. The overlap
   drops (about to a third: the compression's overlaps are partly dynamic); if the relaxed
   mean overlap is still below ``target_overlap``, another slow compression (to 1.25 ×
   ``target_overlap``, the network being jammed now) and relaxation follow, at most
   ``max_cycles`` (4) cycles.
5. **Overlap removal** (``overlap='shrink'``, default): each DE loses half of its largest
   overlap (:func:`remove_overlaps`), so that no pair overlaps: the solid fraction drops by
   about 0.5 % and the pairs that touched are left touching or a hair apart. Needed by the
   cohesive concrete: its links take D_init as found, but a link that breaks becomes a
   frictional contact that pushes as soon as D < Ra + Rb, so an overlapping pair would push
   with Kn·(Ra + Rb − D) the moment its link breaks, energy from nowhere (measured: a
   compression test on a packing with 0.2 % mean overlap dissipated 150 J in damping for 12 J
   of imposed work). ``overlap='keep'`` returns the compressed packing.
6. Rows are sorted by cell (z, y, x on a grid of side 2·r_mean) for memory locality.

The time step is fixed for the whole run at ``dt_safety`` (0.8)/√14 of the critical time step
fracas estimates on the loose cloud (one contact per DE): the estimate of a loose cloud cannot
see the contacts that appear later, up to about 14 per DE. Each rebuilt simulation checks it
against its own dt_crit and halves it if needed.

Measured on this repository's 2-core machine: 10 000 DEs (r_fuzz = 0.2) in 16 s and about
6000 steps; solid fraction 0.640 away from the walls (0.614 in the whole box, the walls
loosen the first layer), contact coordination 5.5 (5.8 away from the walls, 9 % rattlers),
contact fabric isotropic within 0.003; about 12 links per DE at γ_int = 1.35–1.4
(``docs/calibration/RESULTS.md`` has the table for γ_int = 1.1–1.5).

Units: SI throughout (lengths in m); the packing material's stiffness and density are
internal and do not matter (only the number of steps does). Progress goes to the ``logging``
logger ``fracas.pack``: INFO per phase, DEBUG per step of the slow compression.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["dense_box", "stats", "PackInfo", "pairs_within", "loose_cloud", "remove_overlaps"]

_OFFSETS = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)], dtype=np.int64)


def pairs_within(pos, radius, factor=1.0, extra=0.0):
    """Pairs i < j with D_ij ≤ factor·(R_i + R_j) + extra (numpy cell search).

    Returns (i, j, d) arrays, sorted by (i, j). `pos` (n,3) [m], `radius` (n,) [m].
    """
    pos = np.asarray(pos, dtype=np.float64)
    radius = np.asarray(radius, dtype=np.float64)
    n = len(pos)
    if n < 2:
        e = np.zeros(0, dtype=np.int64)
        return e, e.copy(), np.zeros(0)
    h = factor * 2.0 * radius.max() + extra
    lo = pos.min(axis=0)
    c = np.floor((pos - lo) / h).astype(np.int64)
    dims = c.max(axis=0) + 1
    key = (c[:, 2] * dims[1] + c[:, 1]) * dims[0] + c[:, 0]
    order = np.argsort(key, kind="stable")
    counts = np.bincount(key, minlength=int(np.prod(dims)))
    start = np.concatenate(([0], np.cumsum(counts)[:-1]))
    ii, jj = [], []
    for off in _OFFSETS:
        nc = c + off
        ok = np.all((nc >= 0) & (nc < dims), axis=1)
        idx = np.nonzero(ok)[0]
        nk = (nc[idx, 2] * dims[1] + nc[idx, 1]) * dims[0] + nc[idx, 0]
        cnt = counts[nk]
        tot = int(cnt.sum())
        if tot == 0:
            continue
        i_rep = np.repeat(idx, cnt)
        first = np.repeat(start[nk], cnt)
        run = np.arange(tot) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        j = order[first + run]
        keep = i_rep < j
        ii.append(i_rep[keep])
        jj.append(j[keep])
    i = np.concatenate(ii)
    j = np.concatenate(jj)
    d = np.linalg.norm(pos[j] - pos[i], axis=1)
    keep = d <= factor * (radius[i] + radius[j]) + extra
    i, j, d = i[keep], j[keep], d[keep]
    o = np.lexsort((j, i))
    return i[o], j[o], d[o]


def loose_cloud(lo, hi, radii, rng, max_tries=200):
    """Random sequential addition of spheres of `radii` (placed largest first) in the box
    [lo, hi] (spheres inside it, no overlaps). Raises RuntimeError if a sphere does not find
    a place in `max_tries`·n attempts in all. Returns positions (n,3) in the order of `radii`."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    radii = np.asarray(radii, float)
    n = len(radii)
    order = np.argsort(-radii, kind="stable")
    h = 2.0 * radii.max()
    dims = np.maximum(np.ceil((hi - lo) / h).astype(int), 1)
    grid: dict = {}
    pos = np.zeros((n, 3))
    budget = max_tries * n
    tries = 0
    batch = 4096
    cand = np.empty((0, 3))
    ci = batch
    for k in order:
        r = radii[k]
        while True:
            if ci >= len(cand):
                u = rng.random((batch, 3))
                cand = u
                ci = 0
            tries += 1
            if tries > budget:
                raise RuntimeError(f"loose_cloud: no room after {tries} tries ({k} of {n} placed); lower the loose fraction")
            p = lo + r + cand[ci] * (hi - lo - 2.0 * r)
            ci += 1
            cx, cy, cz = ((p - lo) / h).astype(int)
            ok = True
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for dz in (-1, 0, 1):
                        lst = grid.get((cx + dx, cy + dy, cz + dz))
                        if lst is None:
                            continue
                        for m in lst:
                            q = pos[m]
                            rr = r + radii[m]
                            ddx, ddy, ddz = p[0] - q[0], p[1] - q[1], p[2] - q[2]
                            if ddx * ddx + ddy * ddy + ddz * ddz < rr * rr:
                                ok = False
                                break
                        if not ok:
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                pos[k] = p
                grid.setdefault((cx, cy, cz), []).append(k)
                break
    return pos


@dataclass
class PackInfo:
    """What :func:`dense_box` did and what it made."""

    #: Number of DEs.
    n: int
    #: Box corners (the walls' final positions) [m].
    lo: np.ndarray
    hi: np.ndarray
    #: Statistics of the result (see :func:`stats`).
    stats: dict
    #: Statistics of the compressed packing before the overlaps were removed (its
    #: coordination at γ = 1 is the contact coordination of the jammed packing).
    stats_compressed: dict = None
    #: Steps per phase (gas, medium, slow, relax) and total wall time [s].
    steps: dict = field(default_factory=dict)
    seconds: float = 0.0
    #: Time step used [s].
    dt: float = 0.0


def stats(pos, radius, lo=None, hi=None, ranges=(1.0, 1.1, 1.2, 1.3, 1.4, 1.5), margin=2.0):
    """Packing statistics.

    - ``solid_fraction``: Σ 4/3·π·R³ / box volume, box [lo, hi] (default: the spheres'
      bounding box);
    - ``solid_fraction_inner``: the same for the spheres whose centres lie in the box shrunk by
      ``margin``·r_mean on every side (no wall effect; unbiased for whole spheres);
    - ``mean_overlap``: mean of (Ra + Rb − D)/r_mean over touching pairs;
    - ``links_per_de``: {γ: 2·#pairs(D ≤ γ·(Ra + Rb))/n} — the coordination at γ = 1, the mean
      number of cohesive links per DE for interaction range γ (``ranges``);
    - ``links_per_de_inner``: the same averaged over the inner DEs only;
    - ``rattlers``: fraction of DEs with fewer than 4 contacts (γ = 1);
    - ``fabric_anisotropy``: largest |eigenvalue − 1/3| of the contact fabric tensor ⟨n⊗n⟩ (0
      for isotropic; ~1/√(#contacts) from sampling);
    - ``r_mean``, ``r_min``, ``r_max``.
    """
    pos = np.asarray(pos, float)
    radius = np.asarray(radius, float)
    n = len(pos)
    if lo is None:
        lo = (pos - radius[:, None]).min(axis=0)
    if hi is None:
        hi = (pos + radius[:, None]).max(axis=0)
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    vol = 4.0 / 3.0 * np.pi * radius**3
    rm = radius.mean()
    ilo, ihi = lo + margin * rm, hi - margin * rm
    inner = np.all((pos >= ilo) & (pos <= ihi), axis=1)
    out = {
        "n": n,
        "solid_fraction": float(vol.sum() / np.prod(hi - lo)),
        "solid_fraction_inner": float(vol[inner].sum() / np.prod(ihi - ilo)),
        "r_mean": float(rm),
        "r_min": float(radius.min()),
        "r_max": float(radius.max()),
    }
    gmax = max(ranges)
    i, j, d = pairs_within(pos, radius, gmax)
    ratio = d / (radius[i] + radius[j])
    lpd, lpd_in = {}, {}
    for g in ranges:
        sel = ratio <= g
        cnt = np.bincount(i[sel], minlength=n) + np.bincount(j[sel], minlength=n)
        lpd[g] = float(cnt.mean())
        lpd_in[g] = float(cnt[inner].mean())
    out["links_per_de"] = lpd
    out["links_per_de_inner"] = lpd_in
    touch = ratio <= 1.0
    ov = (radius[i] + radius[j] - d)[touch]
    out["mean_overlap"] = float(ov.mean() / rm) if len(ov) else 0.0
    z = np.bincount(i[touch], minlength=n) + np.bincount(j[touch], minlength=n)
    out["rattlers"] = float(np.mean(z < 4))
    if touch.any():
        nv = (pos[j[touch]] - pos[i[touch]]) / d[touch, None]
        fab = nv.T @ nv / len(nv)
        out["fabric_anisotropy"] = float(np.abs(np.linalg.eigvalsh(fab) - 1.0 / 3.0).max())
    else:
        out["fabric_anisotropy"] = float("nan")
    return out


def _mean_overlap(pos, radius, rm):
    i, j, d = pairs_within(pos, radius, 1.0)
    if len(d) == 0:
        return 0.0, 0.0
    ov = radius[i] + radius[j] - d
    return float(ov.mean() / rm), 2.0 * len(d) / len(pos)


def dense_box(
    size,
    r_mean,
    r_fuzz=0.2,
    seed=0,
    *,
    n=None,
    fraction_guess=0.64,
    loose_fraction=0.30,
    target_overlap=0.002,
    target_fraction=None,
    rates=(1e-3, 1e-4, 1e-5),
    damping=0.5,
    dt_safety=0.8,
    dyn_factor=3.0,
    max_cycles=4,
    relax_steps=2000,
    relax_tol=1e-4,
    chunk=100,
    max_steps=100_000,
    threads=None,
    overlap="shrink",
    info=False,
):
    """A dense isotropic polydisperse packing in a box of about ``size`` (see the module doc).

    size: (Lx, Ly, Lz) or a scalar (cube) [m]; r_mean [m]; r_fuzz: radii uniform in
    r_mean·[1 − r_fuzz, 1 + r_fuzz]; seed: of numpy's default_rng (same seed, same packing,
    bit for bit); n: number of DEs (default from size and ``fraction_guess``; if given, size
    only sets the shape and is scaled to hold n DEs);
    target_overlap: relaxed mean contact overlap / r_mean to reach (the compression's
    density; see the module doc for dyn_factor, max_cycles, relax_steps, relax_tol);
    target_fraction: stop as well when the box solid fraction reaches it; rates: strain per
    step of the gas, medium and slow phases; damping: YADE non-viscous damping λ;
    overlap: 'shrink' (remove the overlaps, for cohesive concrete) or 'keep';
    threads: fracas thread pool size (results do not depend on it).

    Returns (pos (n,3) float64 [m], radius (n,) float64 [m]), the box being [lo, hi] =
    the final walls (≈ [0, size]); with ``info=True`` also a :class:`PackInfo`.
    """
    import fracas

    t0 = time.perf_counter()
    size = np.broadcast_to(np.asarray(size, dtype=np.float64), (3,)).copy()
    if not (np.all(size > 0) and r_mean > 0 and 0 <= r_fuzz < 1):
        raise ValueError(f"dense_box: size {size}, r_mean {r_mean}, r_fuzz {r_fuzz}: need size > 0, r_mean > 0, 0 <= r_fuzz < 1")
    rng = np.random.default_rng(seed)
    vmean = 4.0 / 3.0 * np.pi * r_mean**3 * (1.0 + r_fuzz**2)
    if n is None:
        n = int(round(fraction_guess * np.prod(size) / vmean))
    else:
        # size gives the shape only: scaled so that n DEs fill it at fraction_guess
        size = size * (n * vmean / (fraction_guess * np.prod(size))) ** (1.0 / 3.0)
    radius = r_mean * (1.0 + r_fuzz * (2.0 * rng.random(n) - 1.0))
    centre = 0.5 * size
    scale0 = (fraction_guess / loose_fraction) ** (1.0 / 3.0)
    lo = centre - 0.5 * size * scale0
    hi = centre + 0.5 * size * scale0
    pos = loose_cloud(lo, hi, radius, rng)
    vol = float((4.0 / 3.0 * np.pi * radius**3).sum())
    t_cloud = time.perf_counter() - t0

    young, rho = 1e8, 2500.0

    def build(pos, vel, lo, hi, rate, dt):
        sc = fracas.Scene()
        m = sc.add_material(young=young, poisson=0.0, frictionAngle=0.0, density=rho, name="pack")
        sc.add_spheres(pos, radius, m, vel=vel)
        L = hi - lo
        for k in range(3):
            v = rate / dt * 0.5 * L[k] if dt else 0.0
            sc.add_wall(float(lo[k]), axis=k, sense=1, material=m, velocity=v)
            sc.add_wall(float(hi[k]), axis=k, sense=-1, material=m, velocity=-v)
        sc.damping = damping
        # each phase goes on from the last one's state, velocities included: its transient
        # overlaps (up to 0.23 of a radius measured) are the compression's, not a set-up's
        sc.max_overlap = 1.0
        return sc

    # time step: the loose cloud's estimate (one contact per DE) over √Z_max
    probe = fracas.Simulation(build(pos, None, lo, hi, 0.0, None), threads=threads, track_energy=False, dt_safety=1.0)
    dt = dt_safety * probe.dt_crit / np.sqrt(14.0)
    del probe

    def affine(pos, lo, hi, rate):
        c = 0.5 * (lo + hi)
        return -(rate / dt) * (pos - c)

    steps = {"gas": 0, "medium": 0, "slow": 0, "relax": 0}
    total = 0
    cycles = []

    def make(pos, vel, lo, hi, rate):
        nonlocal dt
        while True:
            try:
                return fracas.Simulation(build(pos, vel, lo, hi, rate, dt), dt=dt, threads=threads, track_energy=True)
            except fracas.TimeStepError:
                dt *= 0.5
                vel = vel * 0.5 if vel is not None else None

    def box(sim):
        w = sim.wall_positions
        return np.array([w[0], w[2], w[4]]), np.array([w[1], w[3], w[5]])

    # gas and medium phases: until the box solid fraction reaches 0.45, then 0.55
    for phase, rate, stop in (("gas", rates[0], 0.45), ("medium", rates[1], 0.55)):
        sim = make(pos, affine(pos, lo, hi, rate), lo, hi, rate)
        while vol / float(np.prod(hi - lo)) < stop and total < max_steps:
            sim.run(20)
            total += 20
            steps[phase] += 20
            lo, hi = box(sim)
        pos = sim.positions
        log.info("dense_box: %s phase done at step %d, box solid fraction %.4f", phase, total, vol / np.prod(hi - lo))
    # slow compression / relaxation cycles until the relaxed mean overlap reaches the target
    static = 0.0
    for cycle in range(max_cycles):
        sim = make(pos, affine(pos, lo, hi, rates[2]), lo, hi, rates[2])
        lowest, rising = np.inf, False
        while total < max_steps:
            sim.run(chunk)
            total += chunk
            steps["slow"] += chunk
            ov, z = _mean_overlap(sim.positions, radius, r_mean)
            lowest = min(lowest, ov)
            rising = rising or ov > 1.2 * lowest
            lo, hi = box(sim)
            phi = vol / float(np.prod(hi - lo))
            log.debug("dense_box: slow step %6d, box solid fraction %.4f, mean overlap %.2e, Z %.2f", total, phi, ov, z)
            if (rising and ov >= dyn_factor * target_overlap) or (target_fraction is not None and phi >= target_fraction):
                break
        pos = sim.positions
        sim = make(pos, None, lo, hi, 0.0)
        done = 0
        while done < relax_steps:
            sim.run(chunk)
            done += chunk
            e = sim.energy()
            if e["elastic"] > 0 and e["kinetic"] < relax_tol * e["elastic"]:
                break
        steps["relax"] += done
        total += done
        pos = sim.positions
        static, z = _mean_overlap(pos, radius, r_mean)
        cycles.append((static, z, vol / float(np.prod(hi - lo))))
        log.info("dense_box: relaxed after %d steps: mean overlap %.2e, Z %.2f", done, static, z)
        if static >= target_overlap or (target_fraction is not None and cycles[-1][2] >= target_fraction):
            break
        # not dense enough yet: the network is jammed now, so its dynamic overlap is nearly
        # the static one; the next cycle compresses to a little above the target
        dyn_factor = 1.25
    pos = sim.positions
    # cell order for locality
    c = np.floor((pos - lo) / (2.0 * r_mean)).astype(np.int64)
    dims = c.max(axis=0) + 1
    key = (c[:, 2] * dims[1] + c[:, 1]) * dims[0] + c[:, 0]
    o = np.argsort(key, kind="stable")
    pos, radius = np.ascontiguousarray(pos[o]), np.ascontiguousarray(radius[o])
    raw = stats(pos, radius, lo, hi) if info else None
    if overlap == "shrink":
        radius = remove_overlaps(pos, radius)
    elif overlap != "keep":
        raise ValueError(f"dense_box: overlap {overlap!r}: expected 'shrink' or 'keep'")
    if not info:
        return pos, radius
    st = stats(pos, radius, lo, hi)
    st["seconds_cloud"] = t_cloud
    st["cycles"] = cycles
    pi = PackInfo(n=n, lo=lo, hi=hi, stats=st, stats_compressed=raw, steps=steps, seconds=time.perf_counter() - t0, dt=dt)
    return pos, radius, pi


def remove_overlaps(pos, radius):
    """Radii without overlaps: each DE loses half its largest overlap (times 1 + 1e-9), so that
    every pair ends with D ≥ Ra + Rb: δ'_ab = δ_ab − (m_a + m_b)/2 ≤ 0 since m_a, m_b ≥ δ_ab.
    Returns the new radii [m]."""
    radius = np.asarray(radius, float)
    i, j, d = pairs_within(pos, radius, 1.0)
    ov = radius[i] + radius[j] - d
    m = np.zeros(len(radius))
    np.maximum.at(m, i, ov)
    np.maximum.at(m, j, ov)
    return radius - 0.5 * m * (1.0 + 1e-9)
