"""RC beam builder (fracas_yade.rc): counts, overlaps, links, named errors, and a short
3-point bending run against Euler–Bernoulli. No YADE needed: the concrete comes from
fracas.pack.dense_box (packing='fracas'), the same builder as inside YADE otherwise."""

import logging
import math
import warnings

import numpy as np
import pytest

import fracas
from fracas.calibrate import LINKS_PER_DE
from fracas.pack import pairs_within
from fracas_yade import rc


@pytest.fixture(scope="module")
def packing():
    spec = rc.small_beam()
    lo, hi = spec.box
    pos, rad, _ = rc.concrete_packing(lo, hi, spec.r_mean, spec.r_fuzz, packing="fracas", seed=1)
    return pos, rad


@pytest.fixture(scope="module")
def beam(packing):
    with warnings.catch_warnings():
        warnings.simplefilter("error", rc.PackingWarning)  # dense_box is the calibration's packing
        return rc.build_beam(rc.small_beam(), packing=packing, load_velocity=0.05)


@pytest.fixture(scope="module")
def sim(beam):
    return beam.simulation(track_energy=False)


def test_small_beam_counts(beam, sim):
    spec = beam.spec
    lay = beam.layout
    assert len(lay.bars) == 4 and len(beam.bar_rows) == 4
    zs = sorted(float(b.points[0, 2]) for b in lay.bars)
    assert zs[0] == zs[1] < spec.height / 2 < zs[2] == zs[3], "2 bottom, 2 top bars"
    # stirrups every 60 mm, centred, at least cover + d/2 from the ends
    a = spec.cover + spec.stirrup_diameter / 2
    n_st = math.floor((spec.length - 2 * a) / spec.stirrup_spacing) + 1
    assert len(lay.stirrups) == len(beam.stirrup_rows) == n_st == 12
    xs = [float(s.points[0, 0]) for s in lay.stirrups]
    assert np.allclose(np.diff(xs), spec.stirrup_spacing) and min(xs) >= a and max(xs) <= spec.length - a
    # DEs per bar: the bar length over its diameter (+1); per stirrup: its perimeter over it
    for rows, b in zip(beam.bar_rows, lay.bars):
        ln = np.linalg.norm(b.points[-1] - b.points[0])
        assert len(rows) == math.floor(ln / b.diameter * (1 + 1e-12)) + 1
    for rows, s in zip(beam.stirrup_rows, lay.stirrups):
        sides = np.linalg.norm(np.diff(s.points, axis=0), axis=1)
        assert len(rows) == sum(math.floor(x / s.diameter * (1 + 1e-12)) for x in sides)
    nst = len(beam.steel_rows)
    assert beam.num_des == len(beam.concrete_rows) + nst
    assert 2000 < beam.num_des < 5000, "a few thousand DEs"
    assert beam.removed > 0
    # links of each kind; beam links: n − 1 per bar, n per (closed) stirrup
    c = beam.link_counts(sim)
    assert c["beam"] == sum(len(r) - 1 for r in beam.bar_rows) + sum(len(r) for r in beam.stirrup_rows)
    assert c["cohesive"] > 3 * len(beam.concrete_rows) and c["interface"] > nst  # > 6 links per concrete DE
    # the handles: plate on top at midspan, supports at the bottom at (L ∓ span)/2
    p, r = beam.scene.positions, beam.scene.radii
    load = beam.load_rows
    assert len(load) >= 3 and np.all(p[load, 2] + r[load] > spec.height - spec.r_mean * spec.layer - 1e-12)
    assert np.all(np.abs(p[load, 0] - spec.length / 2) <= spec.load_width / 2)
    for rows, x in zip(beam.support_rows, ((spec.length - spec.span) / 2, (spec.length + spec.span) / 2)):
        assert len(rows) >= 3 and np.all(np.abs(p[rows, 0] - x) <= spec.support_width / 2)
        assert np.all(p[rows, 2] - r[rows] < spec.layer * spec.r_mean)
    # imposed motion: the plate moves down at v, the supports' z stays 0 (blocked DOFs keep it)
    v = beam.scene.velocities
    assert np.allclose(v[load, 2], -0.05) and np.all(v[np.concatenate(beam.support_rows), 2] == 0)


def test_no_steel_concrete_overlap_and_every_steel_de_has_interface_links(beam, sim):
    p, r = beam.scene.positions, beam.scene.radii
    steel = np.zeros(beam.num_des, bool)
    steel[beam.steel_rows] = True
    i, j, d = pairs_within(p, r, 1.0)
    mixed = steel[i] != steel[j]
    assert not np.any(d[mixed] < (r[i] + r[j])[mixed] * (1 - 1e-9)), "a concrete DE overlaps a steel DE"
    itf = sim.interfaces()
    rows = itf["rows"].astype(np.int64)
    per = np.bincount(rows.ravel(), minlength=beam.num_des)
    assert np.all(per[beam.steel_rows] >= beam.spec.min_interface_links)
    # each link joins one steel and one concrete DE
    assert np.all(steel[rows[:, 0]] != steel[rows[:, 1]])
    # the interface ranges: at least the law's default, capped; dense_box leaves no stirrup DE unbonded
    for d, (_, rng) in beam.interfaces.items():
        assert 1.25 <= rng <= beam.spec.interface_range_cap(d)
    assert len(beam.unbonded) == 0


def test_calibrated_packing_keeps_the_identified_range_and_its_links_per_de(beam, sim):
    """dense_box is the calibration's packing: γ_int stays the identified 1.345, which gives it the
    calibration's 12 links per DE away from the faces (11.94 measured). The beam itself has fewer
    per concrete DE (7.96): the faces and the holes at the steel."""
    assert beam.params["concrete"]["interactionRange"] == rc.CONCRETE_CALIBRATED["interactionRange"] == 1.345
    assert abs(beam.links_per_de / LINKS_PER_DE - 1) <= rc.LINKS_TOLERANCE
    assert 6.0 < 2 * beam.link_counts(sim)["cohesive"] / len(beam.concrete_rows) < beam.links_per_de


def test_looser_packing_gets_the_calibrations_links_per_de_and_a_warning(packing):
    """A packing looser than the calibration's (here dense_box with its radii 5 % smaller, as
    randomDensePack is looser than dense_box): the builder sets γ_int for 12 links per DE and
    warns that the other parameters belong to another packing; a γ_int given by the caller is
    kept, with the warning."""
    pos, rad = packing
    loose = (pos, 0.95 * rad)
    with pytest.warns(rc.PackingWarning, match=r"interactionRange set to 1\.[4-9].*identify them on this packing"):
        b = rc.build_beam(rc.small_beam(), packing=loose)
    g = b.params["concrete"]["interactionRange"]
    assert g > 1.4 and abs(b.links_per_de / LINKS_PER_DE - 1) < 0.02, (g, b.links_per_de)
    with pytest.warns(rc.PackingWarning, match="identified on another packing"):
        b = rc.build_beam(rc.small_beam(), packing=loose, concrete=dict(interactionRange=1.345))
    assert b.params["concrete"]["interactionRange"] == 1.345 and b.links_per_de < (1 - rc.LINKS_TOLERANCE) * LINKS_PER_DE


def test_stirrup_des_in_a_void_stay_unbonded_up_to_max_unbonded(packing):
    """A void in the concrete around a stirrup leg (mid-height, 0.38 m): the stirrup DEs there,
    with no concrete within the cap, stay without interface links (``beam.unbonded``) instead of
    the range being stretched across the void; beyond ``max_unbonded`` it is a named error."""
    pos, rad = packing
    keep = np.linalg.norm(pos - (0.38, 0.013, 0.05), axis=1) > 0.028
    hole = (pos[keep], rad[keep])
    b = rc.build_beam(rc.small_beam(), packing=hole)
    sim = b.simulation(track_energy=False)
    per = np.bincount(sim.interfaces()["rows"].astype(np.int64).ravel(), minlength=b.num_des)
    stirrups = np.concatenate(b.stirrup_rows)
    assert 0 < len(b.unbonded) <= b.spec.max_unbonded * len(stirrups)
    assert np.isin(b.unbonded, stirrups).all() and np.all(per[b.unbonded] == 0)
    assert np.all(per[np.concatenate(b.bar_rows)] >= 1), "every bar DE bonded"
    assert "without concrete in range" in b.summary(sim)
    _err(lambda: rc.build_beam(rc.small_beam(max_unbonded=0.0), packing=hole), "max_unbonded")


def test_scene_file_roundtrip(beam, tmp_path, packing):
    path = tmp_path / "small_beam.fracas"
    b2 = rc.save_small_beam(path, packing=packing)
    sc = fracas.Scene.load(str(path))
    assert sc.num_spheres == b2.num_des == beam.num_des
    assert np.array_equal(sc.beams, beam.scene.beams)
    assert np.allclose(sc.velocities, beam.scene.velocities)


def test_scene_velocities_and_set_motion_of_all_rows():
    """Scene.velocities / angular_velocities, and Scene.set_motion on every row (as the builder
    does after add_bar, whose steel DEs start at rest): refused whole with the field named on a
    bad shape or a non-finite value."""
    sc = fracas.Scene()
    m = sc.add_material(young=1e7, poisson=0.3, frictionAngle=0.5, density=2600)
    sc.add_spheres(np.array([[0.0, 0, 0], [0.1, 0, 0]]), np.array([0.01, 0.01]), m)
    v = np.array([[1.0, 2, 3], [4, 5, 6]])
    w = np.array([[0.0, 0, 7], [0, 8, 0]])
    sc.set_motion(sc.ids, vel=v, angVel=w)
    assert np.array_equal(sc.velocities, v) and np.array_equal(sc.angular_velocities, w)
    sc.set_motion(sc.ids, vel=2 * v)  # angVel kept
    assert np.array_equal(sc.velocities, 2 * v) and np.array_equal(sc.angular_velocities, w)
    with pytest.raises(fracas.SceneError, match="vel shape"):
        sc.set_motion(sc.ids, vel=np.zeros((3, 3)))
    bad = v.copy()
    bad[1, 2] = np.nan
    with pytest.raises(fracas.SceneError, match="sphere.vel of id 1"):
        sc.set_motion(sc.ids, vel=bad)
    assert np.array_equal(sc.velocities, 2 * v), "refused whole"
    sim = fracas.Simulation(sc)
    assert np.array_equal(sim.velocities, 2 * v)


def _err(fn, field):
    with pytest.raises(rc.RCError) as e:
        fn()
    assert isinstance(e.value, fracas.SceneError) and isinstance(e.value, ValueError)
    assert e.value.field == field, str(e.value)
    assert field in str(e.value)
    return e.value


def test_named_errors():
    e = _err(lambda: rc.small_beam(cover=-0.002).layout(), "cover")
    assert "-0.002" in str(e)
    _err(lambda: rc.small_beam(width=0.0), "width")
    _err(lambda: rc.small_beam(height=-0.1), "height")
    _err(lambda: rc.small_beam(length=float("nan")), "length")
    _err(lambda: rc.small_beam(span=0.8), "span")
    _err(lambda: rc.small_beam(stirrup_spacing=0.004).layout(), "stirrup_spacing")
    # bars closer than their diameters (a narrow beam: the two bottom bars would overlap)
    e = _err(lambda: rc.small_beam(width=0.037, bottom_diameter=0.008).layout(), "bottom bar spacing")
    assert "0.008" in str(e)
    # a bar leaving the concrete
    lay = rc.RebarLayout([rc.Bar([(0.02, 0.04, 0.02), (0.72, 0.04, 0.02)], 0.008, name="long")])
    e = _err(lambda: lay.validate(*rc.small_beam().box), "bars[long].points[1]")
    assert "0.72" in str(e)
    # two bars of a custom layout closer than their diameters
    lay = rc.RebarLayout([rc.Bar([(0.02, 0.03, 0.02), (0.6, 0.03, 0.02)], 0.008, name="a"),
                          rc.Bar([(0.02, 0.037, 0.02), (0.6, 0.037, 0.02)], 0.008, name="b")])
    _err(lambda: lay.validate(*rc.small_beam().box), "spacing of longitudinal 'a' and longitudinal 'b'")
    # a segment shorter than the bar diameter
    lay = rc.RebarLayout([rc.Bar([(0.02, 0.03, 0.02), (0.025, 0.03, 0.02)], 0.008, name="short")])
    _err(lambda: lay.validate(*rc.small_beam().box), "bars[short] bar segment 0")
    _err(lambda: rc.build_beam(rc.small_beam(), packing="nope"), "packing")
    _err(lambda: rc.small_beam(max_interface_range=1.0), "max_interface_range")
    _err(lambda: rc.small_beam(max_unbonded=1.0), "max_unbonded")
    _err(lambda: rc.small_beam(min_interface_links=0), "min_interface_links")
    _err(lambda: rc.small_beam(min_interface_links=1.5), "min_interface_links")
    _err(lambda: rc.build_beam(rc.small_beam(), packing="yade", spheres_in_cell=0), "spheres_in_cell")


def test_bar_des_must_reach_concrete_within_the_cap(packing):
    """The bars of the small beam need an interface range of 1.79 on dense_box: a cap of 1.5 is a
    named error (the stirrups' leniency does not apply to bars)."""
    e = _err(lambda: rc.build_beam(rc.small_beam(max_interface_range=1.5), packing=packing),
             "interface range of bars d=6 mm")
    assert "1.5" in str(e)


def test_progress_goes_to_the_logger(packing, caplog, capsys):
    with caplog.at_level(logging.INFO, logger="fracas_yade.rc"):
        b = rc.build_beam(rc.small_beam(), packing=packing)
    msgs = [r.getMessage() for r in caplog.records if r.name == "fracas_yade.rc"]
    assert any(m.startswith("concrete packing: given") for m in msgs)
    assert b.summary() in msgs
    assert capsys.readouterr().out == ""


def test_yield_above_ultimate_is_refused_by_the_scene(packing):
    with pytest.raises(fracas.SceneError, match="steel.ultimate_stress"):
        rc.build_beam(rc.small_beam(), packing=packing, steel=dict(yieldStress=600e6, ultimateStress=550e6))


def test_paper_beam_spec():
    s = rc.paper_beam()
    assert (s.length, s.width, s.height, s.span) == (1.5, 0.15, 0.2, 1.4)
    lay = s.layout()
    assert len(lay.bars) == 4 and all(b.diameter == 0.012 for b in lay.bars)
    assert len(lay.stirrups) == 15
    # concrete DEs of the packing before the steel: about 48k (dense_box's count rule)
    n = 0.60 * s.length * s.width * s.height / (4 / 3 * math.pi * s.r_mean**3 * (1 + s.r_fuzz**2))
    assert 45_000 < n < 52_000


def _k0(beam):
    """Uncracked stiffness: slope of P(δ) over δ = 10–40 µm (a plate velocity of 0.02 m/s: the
    plate force and the reactions agree to 1 %, where 0.05 m/s leaves ~10 % of inertia in that
    first 1 ms)."""
    dt = beam.simulation(track_energy=False).dt
    sim, r = rc.three_point_bending(beam, int(45e-6 / beam.load_velocity / dt), every=250)
    d, P = r["deflection"], 0.5 * (r["load"] + r["reaction"])
    sel = (d >= 10e-6) & (d <= 40e-6)
    assert r["cracks"][sel].max() == 0, "uncracked"
    k = np.polyfit(d[sel], P[sel], 1)[0]
    k_load, k_react = (np.polyfit(d[sel], r[f][sel], 1)[0] for f in ("load", "reaction"))
    assert abs(k_load / k_react - 1) < 0.05, "quasi-static: plate force and reactions agree"
    return k


def test_plain_beam_stiffness_matches_euler_bernoulli(packing):
    """Plain concrete (the same packing, no bars): k0 against Euler–Bernoulli + shear (κ = 5/6)
    on the section the DEs make (rc.effective_section: the concrete DEs' volumes at the
    packing's bulk solid fraction, i.e. with the looser first layer at the faces), within 10 %
    (measured +7 %); the nominal b·h section is 0.87 of it here."""
    beam = rc.build_beam(rc.small_beam(bottom_count=0, top_count=0, stirrup_spacing=0), packing=packing,
                         load_velocity=0.02)
    k0 = _k0(beam)
    es = rc.effective_section(beam)
    print(f"plain: k0 {k0:.4g} N/m, EB on the DE section {es['k_EB']:.4g} (ratio {k0 / es['k_EB']:.3f})")
    assert abs(k0 / es["k_EB"] - 1) < 0.10


def test_rc_beam_stiffness_against_euler_bernoulli(packing):
    """The small RC beam: k0 against Euler–Bernoulli + shear on its DE section with the bars
    unbonded (the MC2010 secant bond stiffness τ_max/s1 transfers next to nothing at these
    slips: its transfer length √(E_s·A_s/(k_t·π·d)) is metres), between 0.75 and 1.0 of it
    (measured 0.83: the concrete DEs next to those removed at the steel have fewer links than
    their volume counts for), and about half of the nominal transformed section's (0.47): the
    DE section has lost the concrete removed around the bars and stirrups (docs/rc/RESULTS.md)."""
    beam = rc.build_beam(rc.small_beam(), packing=packing, load_velocity=0.02)
    k0 = _k0(beam)
    es = rc.effective_section(beam)
    hf = rc.hand_formulas(beam.spec)
    print(f"RC: k0 {k0:.4g} N/m; EB on the DE section {es['k_EB']:.4g} (ratio {k0 / es['k_EB']:.3f}), bonded "
          f"{es['k_EB_bonded']:.4g} ({k0 / es['k_EB_bonded']:.3f}); nominal transformed section {hf['k_EB']:.4g} "
          f"(ratio {k0 / hf['k_EB']:.3f})")
    assert 0.75 < k0 / es["k_EB"] < 1.0
    assert 0.35 < k0 / hf["k_EB"] < 0.65


def test_builder_inside_yade_with_random_dense_pack():
    """The same builder in a real `yade -n -x` process, the concrete from yade.pack.randomDensePack
    (yade_plugin/crosscheck/rc_yade_packing.py: pieces of both presets, 0.45 and 0.30 m long, with
    the default arguments but a 500-sphere periodic cell, for time; the whole beams take minutes
    and are in docs/rc/RESULTS.md): the calibration's 12 links per DE, a PackingWarning, every bar
    DE linked, no overlaps, 200 steps."""
    import os

    from conftest import ROOT, run_yade

    r = run_yade(os.path.join(ROOT, "yade_plugin", "crosscheck", "rc_yade_packing.py"))
    print(r.stdout[-2000:])
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "PASS" in r.stdout and "randomDensePack" in r.stdout
