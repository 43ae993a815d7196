"""fracas.pack and fracas.calibrate on small packings (the whole file runs in well under a
minute on 2 cores; the strength identification is slower and runs only with
FRACAS_SLOW_TESTS=1)."""

import logging
import math
import os

import numpy as np
import pytest

from fracas import calibrate, pack

R = 0.005  # mean radius [m]


@pytest.fixture(scope="module")
def specimen():
    """A 1500-DE dense cube and its packing info."""
    pos, radius, info = pack.dense_box(1.0, R, seed=3, n=1500, info=True)
    return pos, radius, info


@pytest.fixture(scope="module")
def cylinder(specimen):
    """A cylinder cored along z out of the cube: the DEs wholly within R of its axis (about
    1150 DEs), and R."""
    pos, radius, _ = specimen
    lo, hi = (pos - radius[:, None]).min(0), (pos + radius[:, None]).max(0)
    c = 0.5 * (lo + hi)
    R = 0.48 * float((hi - lo)[:2].min())
    keep = np.hypot(pos[:, 0] - c[0], pos[:, 1] - c[1]) + radius <= R
    return pos[keep], radius[keep], R


ELASTIC = calibrate.default_params(alpha=1.0, beta=1.0, gamma=1.0, interactionRange=1.35)


@pytest.fixture(scope="module")
def elastic_params(specimen):
    """α, β, γ identified on the specimen (elastic part of identify)."""
    pos, radius, _ = specimen
    cal = calibrate.identify(pos, radius, strength=False)
    return cal


def test_pack_is_dense_isotropic_and_overlap_free(specimen):
    pos, radius, info = specimen
    st = info.stats
    assert len(pos) == len(radius) == 1500 and pos.dtype == np.float64
    assert st["solid_fraction_inner"] > 0.62, st
    assert info.stats_compressed["links_per_de_inner"][1.0] > 5.0, "jammed: about 6 contacts per DE"
    assert info.stats_compressed["fabric_anisotropy"] < 0.03
    assert 10.0 < st["links_per_de_inner"][1.4] < 15.0
    assert np.all(radius > 0.79 * R) and np.all(radius < 1.21 * R)
    i, j, d = pack.pairs_within(pos, radius, 1.0)
    assert np.all(d >= radius[i] + radius[j]), "no overlap left ('shrink')"
    lo, hi = info.lo, info.hi
    assert np.all(pos - radius[:, None] >= lo - 0.05 * R) and np.all(pos + radius[:, None] <= hi + 0.05 * R)


def test_pack_is_deterministic():
    a = pack.dense_box(1.0, R, seed=7, n=300)
    b = pack.dense_box(1.0, R, seed=7, n=300)
    c = pack.dense_box(1.0, R, seed=8, n=300)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_progress_goes_to_the_logger_not_to_stdout(caplog, capsys):
    """dense_box's phases at INFO and its slow-compression steps at DEBUG on ``fracas.pack``;
    the library prints nothing."""
    with caplog.at_level(logging.DEBUG, logger="fracas"):
        pack.dense_box(1.0, R, seed=7, n=300)
    recs = [r for r in caplog.records if r.name == "fracas.pack"]
    assert any(r.levelno == logging.INFO and "phase done" in r.getMessage() for r in recs)
    assert any(r.levelno == logging.DEBUG and "slow step" in r.getMessage() for r in recs)
    assert capsys.readouterr().out == ""


def test_pairs_within_matches_brute_force():
    rng = np.random.default_rng(0)
    pos = rng.random((200, 3))
    radius = rng.uniform(0.02, 0.05, 200)
    i, j, d = pack.pairs_within(pos, radius, 1.3)
    dd = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    ii, jj = np.nonzero(np.triu(dd <= 1.3 * (radius[:, None] + radius[None]), 1))
    assert np.array_equal(i, ii) and np.array_equal(j, jj)
    assert np.allclose(d, dd[ii, jj])


def test_elastic_tension_scales_with_young(specimen):
    pos, radius, _ = specimen
    p = calibrate.default_params(alpha=1.0, beta=1.0, gamma=1.0, interactionRange=1.35)
    a = calibrate.uniaxial(pos, radius, p, "tension", elastic=True)
    b = calibrate.uniaxial(pos, radius, dict(p, young=2 * p["young"]), "tension", elastic=True)
    assert abs(b.E / a.E - 2.0) < 0.02, (a.E, b.E)
    assert abs(b.nu - a.nu) < 0.01
    assert 0.0 < a.nu < 0.3
    # stiffer shear springs (larger Ks/Kn = (1 - alpha nu)/(1 + nu)) lower the macroscopic nu
    c = calibrate.uniaxial(pos, radius, dict(p, poisson=0.05), "tension", elastic=True)
    assert c.nu < a.nu


def test_cylinder_stress_is_the_grip_force_over_pi_r2(specimen, cylinder):
    """section=('cylinder', R): σ = (F_bottom − F_top)/(2·π·R²) record by record; 'cylinder'
    alone takes R from the DEs' outer surface; the cored cylinder's E is that of a prism sawn out
    of the same cube (the same material and cut surface), where the bounding box's area would
    make it π/4 of it. (Either is some 24 % below the cube's E: cut surfaces are softer than
    the wall-packed faces of dense_box.)"""
    pos, radius, R = cylinder
    kw = dict(elastic=True, grip_dofs="axial")
    a = calibrate.uniaxial(pos, radius, ELASTIC, "tension", section=("cylinder", R), **kw)
    assert a.section == dict(shape="cylinder", radius=R, source="given") and a.area == math.pi * R**2
    f = a.grip_forces
    assert f.shape == (len(a.stress), 2) and np.all(f[5:, 0] > 0) and np.all(f[5:, 1] < 0)
    np.testing.assert_allclose(a.stress, (f[:, 0] - f[:, 1]) / (2.0 * math.pi * R**2), rtol=1e-12)
    c = (pos * radius[:, None] ** 3).sum(0) / (radius**3).sum()  # the DEs' volume centroid
    r_out = float((np.hypot(pos[:, 0] - c[0], pos[:, 1] - c[1]) + radius).max())
    b = calibrate.uniaxial(pos, radius, ELASTIC, "tension", section="cylinder", **kw)
    assert b.section == dict(shape="cylinder", radius=pytest.approx(r_out, rel=1e-14), source="DEs")
    assert abs(r_out / R - 1.0) < 0.01, (r_out, R)  # measured: + 0.03 r_mean
    np.testing.assert_allclose(b.stress * r_out**2, a.stress * R**2, rtol=1e-12)
    # a square prism sawn out of the cube, of side 2·R (the same cut surface per section area)
    sp, sr, _ = specimen
    keep = np.all(np.abs(sp[:, :2] - c[:2]) + sr[:, None] <= R, axis=1)
    sawn = calibrate.uniaxial(sp[keep], sr[keep], ELASTIC, "tension", section=("box", 2 * R, 2 * R), **kw)
    assert abs(a.E / sawn.E - 1.0) < 0.06, (a.E, sawn.E)  # measured +3.2 % (R = 0.4, 0.3 of the side: +3.8, −1.8 %)


def test_prism_stress_is_the_grip_force_over_its_section(specimen):
    """The cube in compression along x: section=('box', width, depth) with dense_box's walls
    (the specimen as built) gives σ = −(F_bottom − F_top)/(2·width·depth); the default 'box' the
    spheres' bounding box, a hair inside the walls."""
    pos, radius, info = specimen
    w, d = (info.hi - info.lo)[1:]
    a = calibrate.uniaxial(pos, radius, ELASTIC, "compression", axis=0, section=("box", w, d), elastic=True)
    assert a.section == dict(shape="box", width=w, depth=d, source="given") and a.area == w * d
    f = a.grip_forces
    np.testing.assert_allclose(a.stress, -(f[:, 0] - f[:, 1]) / (2.0 * w * d), rtol=1e-12)
    assert a.stress[-1] > 0
    ext = ((pos + radius[:, None]).max(0) - (pos - radius[:, None]).min(0))[1:]
    b = calibrate.uniaxial(pos, radius, ELASTIC, "compression", axis=0, elastic=True)
    assert b.section == dict(shape="box", width=ext[0], depth=ext[1], source="DEs") and b.area == ext[0] * ext[1]
    assert abs(b.area / a.area - 1.0) < 2e-3, (a.area, b.area)  # measured: +1.3e-3
    np.testing.assert_allclose(b.stress * b.area, a.stress * a.area, rtol=1e-12)


def test_bad_or_inconsistent_section(specimen, cylinder):
    """A section of unknown shape or form, or one that the DEs do not fit, is a ValueError naming
    ``section``, its value and what was expected, raised before any step."""
    pos, radius, _ = specimen
    cp, cr, R = cylinder
    p = ELASTIC
    for bad in ("sphere", "prism", 0.01, ("cylinder", R, R), ("box", 0.1), ("cylinder", -R), ("cylinder", "R"), ()):
        with pytest.raises(ValueError, match=r"section .*: expected 'box', 'cylinder', \('box', width, depth\)"):
            calibrate.uniaxial(cp, cr, p, section=bad)
    with pytest.raises(ValueError, match="section 'box' along axis z: .* corner .* empty.*section='cylinder'"):
        calibrate.uniaxial(cp, cr, p)  # a cylinder taken for the default box: σ π/4 too low
    with pytest.raises(ValueError, match="section 'cylinder' along axis z: .*expected a cylinder.*section='box'"):
        calibrate.uniaxial(pos, radius, p, section="cylinder")
    for r in (1.2 * R, 0.95 * R):
        with pytest.raises(ValueError, match=r"section \('cylinder', .*the DEs' radius .* m; expected the given"):
            calibrate.uniaxial(cp, cr, p, section=("cylinder", r))
    ext = (pos + radius[:, None]).max(0) - (pos - radius[:, None]).min(0)
    with pytest.raises(ValueError, match=r"section \('box', .*the DEs' width, depth .* m; expected the given"):
        calibrate.uniaxial(pos, radius, p, section=("box", ext[0], 0.9 * ext[1]))
    # a cylinder loaded across: its section changes along the axis
    with pytest.raises(ValueError, match="section 'box' along axis x: the bottom grip's DEs stop .*expected a prism or a"):
        calibrate.uniaxial(cp, cr, p, axis=0)


def test_tension_peak_scales_with_strength(specimen, elastic_params):
    pos, radius, _ = specimen
    p = dict(elastic_params.params, tensileStrength=3e6, cohesion=7.5e6, softening=3.0)
    kw = dict(transits=10.0, stop_drop=0.5)
    a = calibrate.uniaxial(pos, radius, p, "tension", **kw)
    b = calibrate.uniaxial(pos, radius, dict(p, tensileStrength=6e6, cohesion=15e6), "tension", **kw)
    # the link law is homogeneous: thresholds × 2 (and the default rate, ∝ T/E) → peak × 2
    assert abs(b.peak_stress / a.peak_stress - 2.0) < 0.04, (a.peak_stress, b.peak_stress)
    assert a.peak_stress > 0.5 * p["tensileStrength"]
    assert a.quasi_static < 0.05, a.quasi_static
    assert a.broken[-1] > 0 and a.stress[-1] < 0.5 * a.peak_stress
    assert abs(a.E / p["young"] - 1.0) < 0.05  # rigid grips: a cube with restrained ends
    assert a.Gf > 0 and a.Gf_fracture > 0


def test_compression_quasi_static_indicator(specimen, elastic_params):
    """The kinetic/elastic energy ratio K/W before the compression peak is measured, small with
    the default damping (calibrate.DAMPING), and smaller with more damping (module doc,
    "Quasi-static control"; measured: 0.054 at λ = 0.15, 0.018 at λ = 0.4, 10 transits)."""
    pos, radius, _ = specimen
    p = dict(elastic_params.params, tensileStrength=3e6, cohesion=7.5e6, softening=3.0)
    a = calibrate.uniaxial(pos, radius, p, "compression", transits=10.0)
    b = calibrate.uniaxial(pos, radius, p, "compression", transits=10.0, damping=0.4)
    assert a.damping_coefficient == calibrate.DAMPING and b.damping_coefficient == 0.4
    assert np.isfinite(a.quasi_static) and 0.0 < a.quasi_static < 0.08, a.quasi_static
    assert b.quasi_static < 0.7 * a.quasi_static, (a.quasi_static, b.quasi_static)
    assert a.peak_stress > 5.0 * p["tensileStrength"]


def test_identify_elastic_part(elastic_params):
    cal = elastic_params
    assert abs(cal.residuals["young"]) < 0.03 and abs(cal.residuals["poisson"]) < 0.03, cal.residuals
    fit = cal.fit
    assert len(fit["r"]) == 5 and max(abs(x) for x in fit["e_res"]) < 0.03
    assert cal.params["poisson"] < 1.0 / cal.params["alpha"]
    # the identified parameters, in a fresh test, give the target
    pos_res = cal.curves[f"check {len(fit['checks']) - 1}"]
    assert abs(pos_res.E / 30e9 - 1.0) < 0.03 and abs(pos_res.nu / 0.2 - 1.0) < 0.03


def test_rate_check_means_over_specimens_and_axes_and_reuses_done_tests(specimen, elastic_params):
    """rate_check runs the test along each axis of each specimen at the rate and factor× slower
    (in worker processes), reuses a test already run, and compares the means; an elastic test
    is rate-independent (the mean of the two grips' forces cancels most inertia), so its check
    passes by a wide margin. The second specimen is the first moved by 1 m: the same tests."""
    pos, radius, _ = specimen
    p = elastic_params.params
    kw = dict(elastic=True, transits=5.0, threads=1)
    z = calibrate.uniaxial(pos, radius, p, "tension", axis=2, **kw)
    chk = calibrate.rate_check([(pos, radius), (pos + 1.0, radius)], p, "tension", factor=4.0, axes=(0, 2),
                               done={2: z}, workers=2, **kw)
    assert chk.labels == ["specimen 0 axis x", "specimen 0 axis z", "specimen 1 axis x", "specimen 1 axis z"]
    assert chk.fast[1] is z and [f.axis for f in chk.fast] == [0, 2, 0, 2] == [s.axis for s in chk.slow]
    assert chk.fast[3].peak_stress == pytest.approx(z.peak_stress, rel=1e-7)  # measured 4.6e-9 (rounding at 1 m)
    for f, s in zip(chk.fast, chk.slow):
        assert s.strain_rate == f.strain_rate / 4.0 and s.steps > 3.5 * f.steps
    assert chk.peak_fast == np.mean([f.peak_stress for f in chk.fast])
    assert chk.peak_slow == np.mean([s.peak_stress for s in chk.slow])
    assert chk.difference == chk.peak_slow / chk.peak_fast - 1.0
    assert chk.paired == [s.peak_stress / f.peak_stress - 1.0 for f, s in zip(chk.fast, chk.slow)]
    assert np.isfinite(chk.standard_error) and chk.standard_error >= 0.0
    assert abs(chk.difference) < 0.005 and chk.passed, chk.report()
    assert "PASS" in chk.report() and "specimen 1 axis z" in chk.report()


def test_micro_macro_fit_recovers_exact_form():
    r = np.array([0.05, 0.1, 0.2, 0.3, 0.5])
    a, b, g = 3.2, 2.5, 4.0
    fit = calibrate.micro_macro_fit(r, (1 - r) / (a + r), (b + g * r) / (a + r))
    assert abs(fit["alpha"] - a) < 1e-12 and abs(fit["beta"] - b) < 1e-12 and abs(fit["gamma"] - g) < 1e-12


def test_bad_arguments(specimen):
    pos, radius, _ = specimen
    p = calibrate.default_params()
    with pytest.raises(ValueError, match="mode"):
        calibrate.uniaxial(pos, radius, p, "shear")
    with pytest.raises(ValueError, match="grip_dofs"):
        calibrate.uniaxial(pos, radius, p, grip_dofs="some")
    with pytest.raises(ValueError, match="r_fuzz"):
        pack.dense_box(1.0, R, r_fuzz=1.5)
    with pytest.raises(ValueError, match="specimens: expected a non-empty list of"):
        calibrate.rate_check((pos, radius), p)  # one packing, not a list of them
    with pytest.raises(ValueError, match="workers 0"):
        calibrate.rate_check([(pos, radius)], p, workers=0)


@pytest.mark.skipif(not os.environ.get("FRACAS_SLOW_TESTS"), reason="strength identification takes ~3 min; FRACAS_SLOW_TESTS=1")
def test_identify_strengths(specimen):
    """The identification machinery on the 1500-DE cube, with λ = 0.1: this cube (11 DEs wide) is
    dominated by its rigid grips, and with the default λ = 0.15 its σc/σt = 11.4 needs C0 < T
    (the best of 8 iterations: C0 = 0.64·T, σc −5.5 %); the default protocol is checked on the
    10 000-DE packing by examples/calibrate_concrete.py."""
    pos, radius, _ = specimen
    cal = calibrate.identify(pos, radius, damping=0.1)
    for k in ("young", "poisson"):
        assert abs(cal.residuals[k]) < 0.03, cal.report()
    for k in ("sigma_t", "sigma_c"):
        assert abs(cal.residuals[k]) < 0.05, cal.report()
    assert abs(cal.residuals["Gf"]) < 0.10, cal.report()
    assert cal.params["frictionAngle"] == pytest.approx(math.radians(30.0))
