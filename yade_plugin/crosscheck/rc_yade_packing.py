"""The RC builder inside YADE: fracas_yade.rc.build_beam with the concrete from
yade.pack.randomDensePack and default arguments but for the length and a 500-sphere periodic
cell (``spheres_in_cell``, default 2000), on pieces of both presets: the whole beams take minutes
(randomDensePack's compression of a 2000-sphere cell proportioned like the beam: 1.5–2.5 min for
the small beam, about 1 min for the paper beam, varying with the cell) and were checked apart
(docs/rc/RESULTS.md):

* a piece of rc.paper_beam(): 0.45 m long, span 0.30 m, its section, bars and stirrups;
* a piece of rc.small_beam(): 0.30 m long, span 0.18 m.

Checks on each: the PackingWarning (randomDensePack is looser than the calibration's
dense_box), the concrete's interaction range raised so that the packing has the calibration's
cohesive links per DE away from its faces (fracas.calibrate.LINKS_PER_DE = 12, within
rc.LINKS_TOLERANCE), every bar DE with interface links and at most max_unbonded of the stirrup
DEs without, no overlaps, a few steps. Prints the numbers and PASS.

    .venv/bin/yade -n -x yade_plugin/crosscheck/rc_yade_packing.py
"""

import sys
import time
import warnings

import numpy as np

from fracas.calibrate import LINKS_PER_DE
from fracas.pack import pairs_within
from fracas_yade import rc

pieces = (
    ("paper_beam piece", rc.paper_beam(length=0.45, span=0.30), dict(spheres_in_cell=500)),
    ("small_beam piece", rc.small_beam(length=0.30, span=0.18), dict(spheres_in_cell=500)),
)
for name, spec, kw in pieces:
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        beam = rc.build_beam(spec, load_velocity=0.02, **kw)
    assert beam.packing.startswith("yade.pack.randomDensePack"), beam.packing
    assert any(issubclass(w.category, rc.PackingWarning) for w in caught), [str(w.message) for w in caught]
    gamma = beam.params["concrete"]["interactionRange"]
    assert gamma > rc.CONCRETE_CALIBRATED["interactionRange"], gamma
    assert abs(beam.links_per_de / LINKS_PER_DE - 1) <= rc.LINKS_TOLERANCE, beam.links_per_de
    sim = beam.simulation(track_energy=False)
    print(f"{name}: {beam.summary(sim)}\n{name}: packing {beam.packing}")
    p, r = beam.scene.positions, beam.scene.radii
    lo, hi = spec.box
    assert np.all(p - r[:, None] >= lo - 1e-12) and np.all(p + r[:, None] <= hi + 1e-12), "DEs inside the box"
    steel = np.zeros(beam.num_des, bool)
    steel[beam.steel_rows] = True
    i, j, d = pairs_within(p, r, 1.0)
    mixed = steel[i] != steel[j]
    assert not np.any(d[mixed] < (r[i] + r[j])[mixed] * (1 - 1e-9)), "steel-concrete overlap"
    assert not np.any(d[~mixed & ~steel[i]] < (r[i] + r[j])[~mixed & ~steel[i]] * (1 - 1e-9)), "concrete overlaps"
    per = np.bincount(sim.interfaces()["rows"].astype(np.int64).ravel(), minlength=beam.num_des)
    bars, stirrups = np.concatenate(beam.bar_rows), np.concatenate(beam.stirrup_rows)
    assert np.all(per[bars] >= spec.min_interface_links), "a bar DE without interface links"
    assert np.count_nonzero(per[stirrups] == 0) <= spec.max_unbonded * len(stirrups)
    c = beam.link_counts(sim)
    assert min(c.values()) > 0, c
    sim.run(200)
    assert np.all(np.isfinite(sim.positions))
    print(f"{name}: interactionRange {gamma} for {beam.links_per_de:.2f} cohesive links per DE in the packing's "
          f"bulk (the calibration's {LINKS_PER_DE:g}); {2 * c['cohesive'] / len(beam.concrete_rows):.2f} per concrete "
          f"DE of the beam; stirrup DEs without interface links {len(beam.unbonded)} of {len(stirrups)}; "
          f"200 steps; {time.perf_counter() - t0:.1f} s")
print("PASS")
sys.exit(0)
