"""Reinforced-concrete beams for fracas: packing, rebar layout, supports and loading device.

The builder makes the DE model of a rectangular RC beam the way the paper's DE meshes are
made (the EUROPLEXUS DE/FE paper §4 and §7: concrete DEs of a dense polydisperse packing, each bar a row
of steel DEs of the bar's diameter joined by beam links, steel–concrete interface links) from
plain data::

    from fracas_yade import rc
    spec = rc.small_beam()                    # or rc.paper_beam(), or rc.BeamSpec(...)
    beam = rc.build_beam(spec, load_velocity=0.05)
    beam.scene                                # a fracas.Scene, ready for fracas.Simulation
    beam.load_rows, beam.support_rows, beam.bar_rows, beam.stirrup_rows   # handles
    beam.link_counts()                        # cohesive, beam and interface links at t = 0
    rc.hand_formulas(spec)                    # cracking / yield loads, Euler–Bernoulli stiffness

Geometry and conventions (SI units: m, Pa, kg/m³, s)
----------------------------------------------------
* The beam is the box [0, L]×[0, b]×[0, h]: x along the span, y across, z up (gravity off:
  self-weight is 0.5 % of the cracking load of the presets and would need an initial
  equilibrium).
* **Rebar layout** (:class:`RebarLayout`, :meth:`RebarLayout.rectangular`): ``cover`` is the
  clear cover of the stirrups (concrete face to stirrup surface) on the four long faces, and
  of the bar ends at x = 0, L. Stirrup centre lines are the rectangles inset by
  cover + d_st/2; the 4 longitudinal bars (2 bottom, 2 top, near the corners) sit inside the
  stirrup corners, their axes at cover + d_st + d_bar/2 from the two faces, so that a bar and a
  stirrup touch (centre distance (d_bar + d_st)/2, no overlap: the Rust scene refuses
  overlapping steel DEs of different bars). Stirrups are spaced by ``stirrup_spacing`` along
  x, centred on the beam, the first and last at least cover + d_st/2 from the ends.
* **Concrete packing**: ``packing='yade'`` uses ``yade.pack.randomDensePack`` on
  ``pack.inAlignedBox`` (periodic compression of ``spheresInCell`` spheres, cropped to the
  box: the DEs lie wholly inside it, the faces are cut surfaces); ``packing='fracas'`` uses
  :func:`fracas.pack.dense_box` (wall-compressed box, faces are moulded surfaces), its final
  walls mapped onto [0, L]×[0, b]×[0, h] (an isotropic scale of about 1 %, positions and radii
  alike, then the per-axis remainder, < 0.1 %, on the positions; overlaps the map makes are
  removed as dense_box removes them). ``'auto'`` takes YADE when the script runs inside YADE
  (``yade`` already imported) and fracas otherwise. Overlaps of the YADE packing are removed
  the same way (:func:`fracas.pack.remove_overlaps`): a link that breaks becomes a contact
  that pushes as soon as D < Ra + Rb. The two packings are not the same material: see
  "Concrete parameters and the packing" below.
* **Steel–concrete**: every concrete DE closer than r_c + r_s to a steel DE (centre distance)
  is removed (``overlap='remove'``, the default; ``overlap='shrink'`` instead keeps those that
  can be shrunk to touch the steel with a radius of at least ``shrink_min``·r_mean). Each steel
  DE thus excludes concrete centres from a sphere of radius r_c + r_s, several times its own
  volume: the small beam loses 23 % of its concrete DEs, and its DE section has 0.6 of the
  nominal second moment of area (:func:`effective_section`). The DEs left around a bar are at
  least r_c + r_s from every steel DE, and up to about a DE radius farther for the first
  layer, so with the interface law's default range 1.25·(Rs + Rc) (made for concrete
  *tangent* to the bar) a third of the steel DEs would have no concrete within range. The
  builder therefore sets each steel material's interface range to the smallest value ≥ the
  default that gives every steel DE of that material at least ``min_interface_links``
  interface links (the criterion of ``fracas::rebar::interface_links``: D ≤ range·(Rs + Rc)
  and the concrete centre outside the bar's cylinder), capped by ``max_interface_range``
  (default, per diameter d: 1 + 2·r_mean/(d/2 + r_mean), i.e. a gap of one mean DE diameter
  between the steel and concrete surfaces: a link bridges at most one missing DE;
  :meth:`BeamSpec.interface_range_cap`). Every DE of a longitudinal bar must reach concrete
  within the cap (a named error otherwise: use smaller concrete DEs or ``overlap='shrink'``);
  stirrup DEs that do not (stirrup legs and corners in a cover thinner than a DE diameter,
  where the packing leaves a void) stay without interface links, up to ``max_unbonded`` of
  the stirrup DEs of that diameter (a named error beyond; ``RCBeam.unbonded`` lists them): the
  range is not stretched across a void for them. A steel DE's bar surface π·d·L is shared
  among its links, so the bond force per length does not depend on the range; only the
  links' lever arms do. A YADE packing needs larger ranges than dense_box, its cut faces and
  looser packing leaving larger voids around the steel (small beam, seeds 1–3: 1.85–2.03 for
  the bars and 2.25–2.44 for the stirrups, against 1.79 and 1.72 on dense_box).
* One steel material per bar diameter (the interface law, fib MC2010 bond via
  :func:`fracas.interface_defaults`, depends on it), one interface law per (steel, concrete)
  pair; cohesive links (concrete), beam links (bars, stirrups closed) and interface links are
  all made by fracas at t = 0 (``fracas.Simulation``).
* **Supports** (simply supported, span ``span`` centred on the beam): the bottom layer of
  concrete DEs (those whose lowest point is within ``layer``·r_mean of the lowest DE surface
  of the strip, so that a cut, rough face works as a moulded one, and at least the 3 lowest:
  the first layer of a cut face can be sparse) in a strip of width
  ``support_width`` across the whole width, centred at x = (L ∓ span)/2, blocked in z at zero
  velocity (fracas' blocked DOFs keep their velocity, YADE's convention). The left strip is
  also blocked in x and y (a pin: no rigid-body motion), the right one only in z (a roller:
  the bottom fibre is free to lengthen). Rotations are free. Why not walls: fracas walls are
  infinite planes, which would support the whole bottom face, and the engine has no rigid
  body to make a roller of. A strip of DEs blocked in z cannot rotate, so the wider it is the
  more it clamps the beam end (3 DE diameters made the plain small beam about 1.4 × stiffer
  than 1.5): the default is a knife edge 1.5 DE diameters wide; the deflection gauge is taken
  relative to the beam axis above the supports, so the local indentation under them is not
  counted.
* **Loading device** (3-point bending): the top layer of concrete DEs in a strip of width
  ``load_width`` at midspan, across the whole width, blocked in z and moving down at
  ``load_velocity`` (a rigid, glued loading plate; x, y and rotations free). The other DEs
  start on the elastic static deflection shape of a simply supported beam under a midspan
  load, v_z = −v·φ(x), φ = (3L²a − 4a³)/L³ (a the distance to the nearer support, φ = 1 at
  midspan, linear beyond the supports), with plane sections rotating (v_x = (z − h/2)·v·φ',
  ω_y = v·φ', :func:`initial_velocity_field`), steel DEs included (``Scene.set_motion``
  after ``add_bar``), so that the loading starts quasi-static instead of sending a wave from
  the plate. (With the steel at rest in the moving concrete, the bars' momentum deficit
  pushed about 2 kN on the plate of :func:`small_beam` within 70 µs.)

Concrete parameters and the packing
-----------------------------------
The local parameters of the concrete (:data:`CONCRETE_CALIBRATED`: α, β, γ, T, C0, ζ and
γ_int) belong to the packing they were identified on (``fracas.calibrate``): a
``fracas.pack.dense_box`` packing (frictionless wall compression, radii r_mean·(1 ± 0.2),
inner solid fraction 0.634), where γ_int = 1.345 gives
``fracas.calibrate.LINKS_PER_DE`` = 12 cohesive links per DE away from the faces (the
calibration chooses γ_int for them). The builder measures the same number on the beam's
packing before the steel is placed (``fracas.pack.stats``' ``links_per_de_inner``: the DEs
farther than 2 r_mean from the faces) at the parameters' γ_int, and ``RCBeam.links_per_de``
keeps it:

* within ``LINKS_TOLERANCE`` (5 %) of 12 the parameters are taken to belong to the packing and
  are used as they are (dense_box beams: 11.9);
* otherwise the packing is another material and a :class:`PackingWarning` says so. With the
  calibrated parameters the builder then sets γ_int to the value that gives the 12 links per
  DE on this packing (``fracas.calibrate.range_for_links``), so that the link density is the
  one the calibration assumed, and keeps the other parameters; an ``interactionRange`` given in
  ``concrete`` (or ``spec.concrete``) is kept as given. ``yade.pack.randomDensePack`` is such a
  packing: its periodic compression runs with friction (tan 0.5 between the spheres) and
  stops looser (inner solid fraction 0.55–0.57, 10.2 links per DE at γ_int = 1.345, 12 at
  1.44–1.49); the same radii are used (``rRelFuzz`` = r_fuzz, uniform). Its beam has the
  calibration's links per DE but not the calibration's E, ν and strengths, which were not
  identified on it: on a randomDensePack cube of 6976 DEs (r_mean 5 mm) the elastic test of
  the calibrated parameters gives E = 19.2 GPa at γ_int = 1.345 and 24.4 GPa at the 1.448 of
  12 links per DE (ν 0.209, 0.203), against the target 30 GPa, 0.2 that they give on
  dense_box; ``identify`` on that cube finds α, β, γ = 3.894, 2.623, 3.884 (dense_box: 3.998,
  3.315, 4.837).

What to do when the packing differs: identify the concrete on a specimen of the same
packing and pass the result, e.g. inside YADE ::

    pos, rad, _ = rc.concrete_packing((0, 0, 0), (0.2, 0.2, 0.2), 0.005, packing="yade")
    cal = fracas.calibrate.identify(pos, rad)  # α, β, γ: 9 s here; T, C0, ζ: minutes (476 s in all on 10 000 DEs)
    beam = rc.build_beam(rc.paper_beam(), concrete=cal.params)

(``identify`` chooses its γ_int for 12 links per DE on that packing, so the beam's packing of
the same generator matches and nothing is warned), or build with ``packing='fracas'``.

Errors
------
Bad input raises :class:`RCError` (a :class:`fracas.SceneError`, so also a ``ValueError``)
whose message names the field and its value, like the Rust scene's: non-positive dimensions,
a span that does not fit, a negative cover or a bar polyline leaving the concrete, bars or
stirrups closer than their diameters (centre distance below (d1 + d2)/2, the steel DEs would
overlap), a stirrup spacing below the stirrup diameter, ``max_interface_range`` ≤ 1,
``max_unbonded`` outside [0, 1), ``min_interface_links`` or ``spheres_in_cell`` not a whole
number ≥ 1, a bar DE without concrete within the interface range cap, more unbonded stirrup
DEs than ``max_unbonded``. σy > σr is refused by the Rust scene (``steel.ultimate_stress``).

Progress (the packing, the summary of the beam) goes to the ``logging`` logger
``fracas_yade.rc`` at INFO.
"""

from __future__ import annotations

import logging
import math
import sys
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

import fracas
from fracas.bond import STEEL
from fracas.calibrate import IDENTIFIED, LINKS_PER_DE, range_for_links
from fracas.pack import pairs_within, remove_overlaps, stats

log = logging.getLogger(__name__)

__all__ = [
    "RCError",
    "PackingWarning",
    "Bar",
    "RebarLayout",
    "BeamSpec",
    "RCBeam",
    "build_beam",
    "concrete_packing",
    "paper_beam",
    "small_beam",
    "save_small_beam",
    "hand_formulas",
    "effective_section",
    "bar_centres",
    "deflection_shape",
    "deflection_slope",
    "initial_velocity_field",
    "three_point_bending",
    "STEEL_B500",
    "CONCRETE_CALIBRATED",
    "LINKS_TOLERANCE",
]


class RCError(fracas.SceneError):
    """Bad RC beam input; the message names the field and its value (``field``, ``value``)."""

    def __init__(self, field, value, expected):
        self.field, self.value, self.expected = field, value, expected
        super().__init__(f"invalid RC beam: {field} is {value}; expected {expected}")


class PackingWarning(UserWarning):
    """The concrete parameters were not identified on the beam's packing (module doc,
    "Concrete parameters and the packing")."""


#: B500 reinforcing steel: :data:`fracas.bond.STEEL` (E, ν, ρ, σy, Et 1 % hardening, σr, εmax).
STEEL_B500 = dict(STEEL, frictionAngle=0.5)

#: The concrete: :data:`fracas.calibrate.IDENTIFIED` (identified on a ``fracas.pack.dense_box``
#: packing; on another packing see the module doc, "Concrete parameters and the packing").
CONCRETE_CALIBRATED = dict(IDENTIFIED)
#: Relative tolerance on the bulk cohesive links per DE of the beam's packing, against
#: ``fracas.calibrate.LINKS_PER_DE``, within which the concrete parameters belong to it [-].
LINKS_TOLERANCE = 0.05


def _concrete_params(over=None):
    from fracas.calibrate import default_params

    p = default_params(**CONCRETE_CALIBRATED)
    p.update(over or {})
    return p


# --------------------------------------------------------------------------------------------
# rebar layout


@dataclass
class Bar:
    """One bar: a polyline ``points`` (k,3) [m] (closed when the last point is the first: a
    stirrup), its ``diameter`` [m], ``kind`` ('longitudinal' or 'stirrup') and a ``name``."""

    points: np.ndarray
    diameter: float
    kind: str = "longitudinal"
    name: str = ""

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=np.float64)

    @property
    def closed(self):
        p = self.points
        return len(p) > 2 and bool(np.all(p[0] == p[-1]))


def bar_centres(points, diameter):
    """The steel DE centres of ``Scene.add_bar(points, diameter)`` (the same rule: a segment
    of length ℓ gets ⌊ℓ/d⌋ intervals of ℓ/⌊ℓ/d⌋ ≥ d, corners shared, a closed polyline's last
    point is its first DE). Raises :class:`RCError` for a segment shorter than d."""
    p = np.asarray(points, dtype=np.float64)
    closed = len(p) > 2 and bool(np.all(p[0] == p[-1]))
    out = [p[0]]
    for k in range(len(p) - 1):
        seg = p[k + 1] - p[k]
        ln = float(np.linalg.norm(seg))
        n = math.floor(ln / diameter * (1.0 + 1e-12))
        if n < 1:
            raise RCError(f"bar segment {k}", f"{ln:.6g} m long", f"at least the bar diameter {diameter:.6g} m")
        for i in range(1, n + 1):
            out.append(p[k] + seg * (i / n))
    if closed:
        out.pop()
    return np.array(out)


@dataclass
class RebarLayout:
    """Longitudinal bars and stirrups (:class:`Bar` lists)."""

    bars: list = field(default_factory=list)
    stirrups: list = field(default_factory=list)

    @property
    def all(self):
        return list(self.bars) + list(self.stirrups)

    @staticmethod
    def rectangular(length, width, height, cover, bottom_diameter, top_diameter, stirrup_diameter,
                    stirrup_spacing, bottom_count=2, top_count=2):
        """The layout of a rectangular beam [0, length]×[0, width]×[0, height] (module doc):
        ``bottom_count`` bars of ``bottom_diameter`` and ``top_count`` of ``top_diameter``
        spread between the stirrup corners (2 and 2: the 4 corner bars), closed rectangular
        stirrups of ``stirrup_diameter`` every ``stirrup_spacing`` (0 or None: no stirrups)."""
        for name, v in (("length", length), ("width", width), ("height", height)):
            _positive(name, v)
        _finite("cover", cover)
        if cover < 0:
            raise RCError("cover", cover, "a clear cover >= 0 m (bars inside the concrete)")
        has_st = bool(stirrup_spacing) and bool(stirrup_diameter)
        ds = float(stirrup_diameter) if has_st else 0.0
        if has_st:
            _positive("stirrup_diameter", stirrup_diameter)
            _positive("stirrup_spacing", stirrup_spacing)
            if stirrup_spacing < stirrup_diameter:
                raise RCError("stirrup_spacing", stirrup_spacing,
                              f"at least the stirrup diameter {stirrup_diameter} m (stirrups may not overlap)")
        bars = []
        x0, x1 = cover, length - cover
        for level, count, d in (("bottom", bottom_count, bottom_diameter), ("top", top_count, top_diameter)):
            if not count:
                continue
            _positive(f"{level}_diameter", d)
            if int(count) != count or count < 1:
                raise RCError(f"{level}_count", count, "a whole number >= 0")
            inset = cover + ds + 0.5 * d
            z = inset if level == "bottom" else height - inset
            if inset > 0.5 * height:
                raise RCError("cover", cover, f"a cover that leaves room for the {level} bars in height {height} m")
            ys = [0.5 * width] if count == 1 else list(np.linspace(inset, width - inset, int(count)))
            if count > 1:
                spacing = ys[1] - ys[0]
                if spacing < d:
                    raise RCError(f"{level} bar spacing", f"{spacing:.6g} m (centre to centre)",
                                  f"at least the bar diameter {d} m (bars closer than their diameters overlap; "
                                  f"widen the beam or reduce the cover or the bar count)")
            for k, y in enumerate(ys):
                bars.append(Bar([(x0 + 0.5 * d, y, z), (x1 - 0.5 * d, y, z)], d, "longitudinal", f"{level}{k}"))
        if bottom_count and top_count:
            zb = cover + ds + 0.5 * bottom_diameter
            zt = height - cover - ds - 0.5 * top_diameter
            need = 0.5 * (bottom_diameter + top_diameter)
            if zt - zb < need:
                raise RCError("top-bottom bar spacing", f"{zt - zb:.6g} m (centre to centre)",
                              f"at least {need} m (the mean of the two diameters)")
        stirrups = []
        if has_st:
            a = cover + 0.5 * ds
            y0, y1, z0, z1 = a, width - a, a, height - a
            if min(y1 - y0, z1 - z0) < ds:
                raise RCError("cover", cover, f"a cover leaving a stirrup at least its diameter wide in {width} x {height} m")
            span = length - 2 * a
            n = int(math.floor(span / stirrup_spacing * (1 + 1e-12))) + 1
            xs = 0.5 * length + stirrup_spacing * (np.arange(n) - 0.5 * (n - 1))
            for k, x in enumerate(xs):
                pts = [(x, y0, z0), (x, y1, z0), (x, y1, z1), (x, y0, z1), (x, y0, z0)]
                stirrups.append(Bar(pts, ds, "stirrup", f"stirrup{k}"))
        return RebarLayout(bars, stirrups)

    def validate(self, lo, hi):
        """Every bar inside the box [lo, hi] (its DEs' surfaces within it), no segment shorter
        than its diameter, no two steel DEs of different bars closer than their diameters
        ((d1 + d2)/2). Returns the DE centres of every bar (list of (k,3) arrays)."""
        lo = np.asarray(lo, float)
        hi = np.asarray(hi, float)
        cents = []
        for ib, b in enumerate(self.all):
            label = f"{'stirrups' if b.kind == 'stirrup' else 'bars'}[{b.name or ib}]"
            _positive(f"{label}.diameter", b.diameter)
            if b.points.ndim != 2 or b.points.shape[1] != 3 or len(b.points) < 2:
                raise RCError(f"{label}.points", f"shape {b.points.shape}", "a (k,3) polyline with k >= 2")
            if not np.all(np.isfinite(b.points)):
                raise RCError(f"{label}.points", "not finite", "finite coordinates [m]")
            r = 0.5 * b.diameter
            for k, p in enumerate(b.points):
                if np.any(p - r < lo - 1e-12) or np.any(p + r > hi + 1e-12):
                    raise RCError(f"{label}.points[{k}]", tuple(float(x) for x in p),
                                  f"a point whose bar surface (radius {r:g} m) is inside the concrete "
                                  f"{tuple(lo)}..{tuple(hi)} (cover >= 0)")
            try:
                cents.append(bar_centres(b.points, b.diameter))
            except RCError as e:
                raise RCError(f"{label} {e.field}", e.value, e.expected) from None
        if len(cents) >= 2:
            pos = np.concatenate(cents)
            rad = np.concatenate([np.full(len(c), 0.5 * b.diameter) for c, b in zip(cents, self.all)])
            owner = np.concatenate([np.full(len(c), k) for k, c in enumerate(cents)])
            i, j, d = pairs_within(pos, rad, 1.0)
            bad = (owner[i] != owner[j]) & (d < (rad[i] + rad[j]) * (1 - 1e-9))
            if bad.any():
                k = int(np.nonzero(bad)[0][0])
                a, b = self.all[owner[i[k]]], self.all[owner[j[k]]]
                raise RCError(f"spacing of {a.kind} '{a.name}' and {b.kind} '{b.name}'",
                              f"{d[k]:.6g} m (steel DE centres)",
                              f"at least (d1 + d2)/2 = {rad[i[k]] + rad[j[k]]:.6g} m: bars or stirrups closer "
                              f"than their diameters overlap")
        return cents


# --------------------------------------------------------------------------------------------
# beam description


@dataclass
class BeamSpec:
    """A simply supported rectangular RC beam for 3-point bending (module doc). Lengths [m].

    ``concrete``: overrides of :data:`CONCRETE_CALIBRATED` / ``calibrate.default_params``;
    ``steel``: overrides of :data:`STEEL_B500`; ``interface``: overrides of
    ``fracas.interface_defaults(fck, d)`` (``range`` there is a lower bound, see the module doc);
    ``fck`` [Pa] of the interface defaults."""

    name: str
    length: float
    width: float
    height: float
    span: float
    cover: float
    bottom_diameter: float
    top_diameter: float
    stirrup_diameter: float
    stirrup_spacing: float
    r_mean: float
    r_fuzz: float = 0.2
    bottom_count: int = 2
    top_count: int = 2
    support_width: float = None  #: default 1.5 DE diameters (2·r_mean) [m]
    load_width: float = None  #: default 4 DE diameters [m]
    layer: float = 1.0  #: support/load DEs touch a plane layer·r_mean inside the face [-]
    concrete: dict = field(default_factory=dict)
    steel: dict = field(default_factory=dict)
    interface: dict = field(default_factory=dict)  #: overrides of fracas.interface_defaults(fck, d)
    fck: float = 32e6  #: characteristic strength for the interface defaults (f_cm = 40 MPa) [Pa]
    min_interface_links: int = 1  #: interface links every steel DE gets (module doc, "Steel–concrete")
    max_interface_range: float = None  #: cap of the interface ranges [-]; None: interface_range_cap's default
    max_unbonded: float = 0.05  #: fraction of a diameter's stirrup DEs that may stay without interface links [-]
    damping: float = 0.15  #: YADE non-viscous damping λ (the calibration's, calibrate.DAMPING)

    def __post_init__(self):
        d = 2.0 * self.r_mean if (self.r_mean and self.r_mean > 0) else 0.0
        if self.support_width is None:
            self.support_width = 1.5 * d
        if self.load_width is None:
            self.load_width = 4.0 * d

    def check(self):
        for f in ("length", "width", "height", "span", "r_mean", "support_width", "load_width", "layer"):
            _positive(f, getattr(self, f))
        if not (0 <= self.r_fuzz < 1):
            raise RCError("r_fuzz", self.r_fuzz, "a value in [0, 1)")
        if self.span + self.support_width > self.length:
            raise RCError("span", self.span,
                          f"span + support_width <= length = {self.length} m (supports on the beam)")
        if self.load_width >= self.span:
            raise RCError("load_width", self.load_width, f"less than the span {self.span} m")
        if 2 * self.r_mean * (1 + self.r_fuzz) > min(self.width, self.height):
            raise RCError("r_mean", self.r_mean, f"DEs smaller than the section {self.width} x {self.height} m")
        if not (isinstance(self.min_interface_links, (int, np.integer)) and self.min_interface_links >= 1):
            raise RCError("min_interface_links", self.min_interface_links, "a whole number >= 1")
        if self.max_interface_range is not None:
            _finite("max_interface_range", self.max_interface_range)
            if self.max_interface_range <= 1:
                raise RCError("max_interface_range", self.max_interface_range,
                              "a range > 1 (in units of Rs + Rc), or None for the default")
        _finite("max_unbonded", self.max_unbonded)
        if not 0 <= self.max_unbonded < 1:
            raise RCError("max_unbonded", self.max_unbonded, "a fraction in [0, 1)")
        return self

    def interface_range_cap(self, diameter):
        """The largest interface range [-] (in units of Rs + Rc) for steel of ``diameter`` [m]:
        ``max_interface_range``, or by default 1 + 2·r_mean/(d/2 + r_mean), the range at which
        the gap between the steel and a mean concrete DE is one mean DE diameter."""
        if self.max_interface_range is not None:
            return float(self.max_interface_range)
        return 1.0 + 2.0 * self.r_mean / (0.5 * diameter + self.r_mean)

    def layout(self):
        return RebarLayout.rectangular(self.length, self.width, self.height, self.cover, self.bottom_diameter,
                                       self.top_diameter, self.stirrup_diameter, self.stirrup_spacing,
                                       self.bottom_count, self.top_count)

    @property
    def box(self):
        return np.zeros(3), np.array([self.length, self.width, self.height])


def _positive(name, v):
    if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v) and v > 0):
        raise RCError(name, v, "a finite value > 0")


def _finite(name, v):
    if not (isinstance(v, (int, float, np.floating, np.integer)) and math.isfinite(v)):
        raise RCError(name, v, "a finite value")


def paper_beam(**over):
    """The first application of the seed paper (§9): a rectangular RC beam simply supported at
    its ends, four bars near the section corners, hit at 8.29 m/s by a rigid projectile,
    47 878 DEs. The paper gives nothing else (no dimensions, bar sizes or span), so these are
    assumptions, chosen as a common laboratory drop-weight beam that makes about 48k DEs at
    the calibration's DE size (r_mean = 5 mm, radii ±20 %): 1.50 m long, 0.15 m wide, 0.20 m
    high, span 1.40 m, 4 HA12 corner bars, HA6 stirrups every 0.10 m, 20 mm clear cover."""
    p = dict(name="paper_beam", length=1.50, width=0.15, height=0.20, span=1.40, cover=0.020,
             bottom_diameter=0.012, top_diameter=0.012, stirrup_diameter=0.006, stirrup_spacing=0.10,
             r_mean=0.005)
    p.update(over)
    return BeamSpec(**p).check()


def small_beam(**over):
    """A small beam for tests and the quasi-static 3-point bending example (a few thousand
    DEs): 0.70 m long, 0.08 m wide, 0.10 m high, span 0.60 m (a/d = 3.7), 2 HA6 bottom and
    2 HA6 top corner bars (ρ = 0.87 %, so that the bars yield at about 4 × the cracking load),
    HA6 stirrups every 0.06 m, 10 mm clear cover, r_mean = 6 mm (radii ±20 %, about 8 DEs
    over the depth), supports 18 mm and loading plate 48 mm wide."""
    p = dict(name="small_beam", length=0.70, width=0.08, height=0.10, span=0.60, cover=0.010,
             bottom_diameter=0.006, top_diameter=0.006, stirrup_diameter=0.006, stirrup_spacing=0.06,
             r_mean=0.006)
    p.update(over)
    return BeamSpec(**p).check()


# --------------------------------------------------------------------------------------------
# packing


def _yade_running():
    return "yade" in sys.modules and hasattr(sys.modules["yade"], "O")


def concrete_packing(lo, hi, r_mean, r_fuzz=0.2, *, packing="auto", seed=1, spheres_in_cell=2000, memoize=None,
                     threads=1):
    """Concrete DEs filling the box [lo, hi]: (pos (n,3), radius (n,), source). ``packing``:
    'yade' (``yade.pack.randomDensePack`` on ``inAlignedBox``, periodic with
    ``spheres_in_cell`` ≥ 1, ``memoize`` a memoizeDb path: YADE then reuses a stored periodic cell
    of about the same proportions and r_fuzz, whatever its seed), 'fracas'
    (``fracas.pack.dense_box``), 'auto' (YADE inside YADE), or a (pos, radius) pair given by
    the caller. Overlaps are removed in every case (module doc)."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    if not isinstance(packing, str):
        pos, rad = (np.asarray(a, float) for a in packing)
        source = "given"
    else:
        kind = packing
        if kind == "auto":
            kind = "yade" if _yade_running() else "fracas"
        if kind == "yade":
            if not (isinstance(spheres_in_cell, (int, np.integer)) and spheres_in_cell >= 1):
                # 0 would select randomDensePack's aperiodic mode, which does not keep r_mean
                raise RCError("spheres_in_cell", spheres_in_cell, "a whole number >= 1 (a periodic cell)")
            from yade import pack

            kw = dict(radius=r_mean, rRelFuzz=r_fuzz, spheresInCell=spheres_in_cell, returnSpherePack=True,
                      seed=seed)
            if memoize:
                kw["memoizeDb"] = memoize
            sp = pack.randomDensePack(pack.inAlignedBox(tuple(lo), tuple(hi)), **kw)
            lst = sp.toList()
            pos = np.array([tuple(c) for c, r in lst], float)
            rad = np.array([r for c, r in lst], float)
            source = f"yade.pack.randomDensePack(inAlignedBox, radius={r_mean}, rRelFuzz={r_fuzz}, " \
                     f"spheresInCell={spheres_in_cell}, seed={seed})"
        elif kind == "fracas":
            from fracas.pack import dense_box

            size = hi - lo
            # fraction_guess near the final box fraction, so the walls end close to `size`
            pos, rad, info = dense_box(size, r_mean, r_fuzz, seed=seed, fraction_guess=0.60, info=True,
                                       threads=threads)
            plo, phi = np.asarray(info.lo, float), np.asarray(info.hi, float)
            f = size / (phi - plo)
            s = float(np.prod(f) ** (1 / 3))
            pos = lo + (pos - plo) * f  # per-axis map of the walls onto the box
            rad = rad * s  # the isotropic part scales the radii too
            pos, rad = _fit_inside(pos, rad, lo, hi)
            source = f"fracas.pack.dense_box(size, r_mean={r_mean}, r_fuzz={r_fuzz}, seed={seed}), walls mapped " \
                     f"onto the box (scale {s:.4f}, per-axis {np.array2string(f / s, precision=5)})"
        else:
            raise RCError("packing", packing, "'auto', 'yade', 'fracas' or a (pos, radius) pair")
    rad = remove_overlaps(pos, rad) if len(pos) > 1 else rad
    return pos, rad, source


def _fit_inside(pos, rad, lo, hi):
    """Radii shrunk where a DE pokes out of the box by the mapping (a hair)."""
    out = np.minimum(pos - lo, hi - pos).min(axis=1)
    return pos, np.minimum(rad, np.maximum(out, 0.5 * rad))


# --------------------------------------------------------------------------------------------
# the model


def deflection_shape(x, length, span):
    """φ(x): the elastic deflection of a simply supported beam (supports at (L ∓ span)/2)
    under a midspan load over the midspan deflection (1 at midspan, 0 at the supports, the
    supports' slope beyond them)."""
    x = np.asarray(x, float)
    xs = 0.5 * (length - span)
    a = np.minimum(x - xs, length - xs - x)  # distance to the nearer support (< 0 outside)
    ain = np.clip(a, 0.0, 0.5 * span)
    phi = (3 * span**2 * ain - 4 * ain**3) / span**3
    return np.where(a < 0, 3.0 * a / span, phi)


def deflection_slope(x, length, span):
    """dφ/dx of :func:`deflection_shape` [1/m]."""
    x = np.asarray(x, float)
    xs = 0.5 * (length - span)
    left = x <= 0.5 * length
    a = np.where(left, x - xs, length - xs - x)
    dadx = np.where(left, 1.0, -1.0)
    ain = np.clip(a, 0.0, 0.5 * span)
    dphi = np.where(a < 0, 3.0 / span, (3 * span**2 - 12 * ain**2) / span**3)
    return dphi * dadx


def initial_velocity_field(pos, spec, v, z_pin=0.0):
    """The Euler–Bernoulli velocity field of the beam deflecting at midspan rate ``v`` [m/s]
    (down) in its static 3-point-bending shape: v_z = −v·φ(x), plane sections rotating about
    mid-height, v_x = (z − h/2)·v·φ'(x) − (z_pin − h/2)·v·φ'(x_pin), the last term the
    rigid drift that keeps the pin (left support, at height ``z_pin``) still, and
    ω_y = v·φ'(x) (the sections' rotation rate, also the material rotation of that field).
    Returns (vel (n,3), angVel (n,3))."""
    pos = np.asarray(pos, float)
    L, span, h = spec.length, spec.span, spec.height
    phi = deflection_shape(pos[:, 0], L, span)
    dphi = deflection_slope(pos[:, 0], L, span)
    dphi_pin = float(deflection_slope(np.array([0.5 * (L - span)]), L, span)[0])
    vel = np.zeros_like(pos)
    ang = np.zeros_like(pos)
    vel[:, 2] = -v * phi
    vel[:, 0] = (pos[:, 2] - 0.5 * h) * v * dphi - (z_pin - 0.5 * h) * v * dphi_pin
    ang[:, 1] = v * dphi
    return vel, ang


@dataclass
class RCBeam:
    """What :func:`build_beam` made: the scene and its handles (rows are fracas scene rows).

    concrete_rows: the concrete DEs; bar_rows / stirrup_rows: one array per bar / stirrup (in
    layout order); load_rows: the loading plate's DEs; support_rows: (left pin, right roller);
    midspan_bottom_rows: free bottom-layer DEs within one DE diameter of midspan (the
    deflection gauge); support_axis_rows: free DEs at mid-height within one DE diameter of
    each support line (the reference of the deflection); materials: {'concrete': k,
    'steel': {diameter: k}}; interfaces: {diameter: (law index, range)}; removed: concrete DEs
    removed for overlapping steel; packing: its source; seconds: build time; params: the
    material parameters used ({'concrete': …, 'steel': …}); links_per_de: the packing's
    cohesive links per DE away from its faces at the concrete's γ_int, before the steel
    (module doc, "Concrete parameters and the packing"); phi_bulk: its solid fraction there;
    unbonded: the steel DE rows (stirrups) left without interface links."""

    spec: BeamSpec
    layout: RebarLayout
    scene: fracas.Scene
    concrete_rows: np.ndarray
    bar_rows: list
    stirrup_rows: list
    load_rows: np.ndarray
    support_rows: tuple
    midspan_bottom_rows: np.ndarray
    support_axis_rows: tuple
    materials: dict
    interfaces: dict
    load_velocity: float
    removed: int
    packing: str
    seconds: float
    params: dict = field(default_factory=dict)
    shrunk: int = 0
    phi_bulk: float = float("nan")
    links_per_de: float = float("nan")
    unbonded: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    @property
    def steel_rows(self):
        return np.concatenate(list(self.bar_rows) + list(self.stirrup_rows) + [np.zeros(0, np.int64)])

    @property
    def num_des(self):
        return self.scene.num_spheres

    def simulation(self, **kw):
        return fracas.Simulation(self.scene, **kw)

    def link_counts(self, sim=None):
        """Links at t = 0 by kind: cohesive (concrete–concrete), beam (along bars and
        stirrups), interface (steel–concrete). Builds a Simulation if none is given."""
        sim = sim or fracas.Simulation(self.scene, track_energy=False)
        return dict(cohesive=int(sim.num_links[1]), beam=int(len(sim.beams()["length"])),
                    interface=int(len(sim.interfaces()["area"])))

    def summary(self, sim=None):
        c = self.link_counts(sim)
        s = self.spec
        nst = sum(len(r) for r in self.stirrup_rows)
        nb = sum(len(r) for r in self.bar_rows)
        return (f"{s.name}: {s.length} x {s.width} x {s.height} m, span {s.span} m; {self.num_des} DEs "
                f"({len(self.concrete_rows)} concrete, {nb} in {len(self.bar_rows)} bars, {nst} in "
                f"{len(self.stirrup_rows)} stirrups; {self.removed} concrete DEs removed at the steel"
                f"{f', {self.shrunk} shrunk to touch it' if self.shrunk else ''}); links: "
                f"{c['cohesive']} cohesive, {c['beam']} beam, {c['interface']} interface; load plate "
                f"{len(self.load_rows)} DEs, supports {len(self.support_rows[0])} + {len(self.support_rows[1])} "
                f"DEs; concrete interactionRange {self.params['concrete']['interactionRange']:.4g} "
                f"({self.links_per_de:.2f} links per DE in the packing's bulk); interface ranges "
                + ", ".join(f"d={d * 1e3:g} mm: {r:.3f}" for d, (_, r) in sorted(self.interfaces.items()))
                + (f" ({len(self.unbonded)} stirrup DEs without concrete in range)" if len(self.unbonded) else "")
                + f"; built in {self.seconds:.1f} s")


def _needed_ranges(pos, rad, steel, concrete, beams, need, cap):
    """For each steel DE row of ``steel``, the smallest interface range [-] that gives it
    ``need`` links to the DE rows ``concrete`` (the criterion of fracas::rebar::interface_links:
    D <= range·(Rs + Rc), the concrete centre outside the bar's cylinder); inf where fewer than
    ``need`` concrete DEs are within ``cap``·(Rs + Rc). ``beams``: the scene's beam links (the
    bar axes)."""
    steel = np.asarray(steel)
    nb = {int(i): [] for i in steel}
    for a, b in beams:
        if a in nb:
            nb[a].append(b)
        if b in nb:
            nb[b].append(a)
    sub = np.concatenate([steel, concrete])
    i, j, d = pairs_within(pos[sub], rad[sub], cap)
    gi, gj = sub[i], sub[j]
    isst = np.zeros(len(pos), bool)
    isst[steel] = True
    iscon = np.zeros(len(pos), bool)
    iscon[concrete] = True
    sel = (isst[gi] & iscon[gj]) | (isst[gj] & iscon[gi])
    gi, gj, d = gi[sel], gj[sel], d[sel]
    st = np.where(isst[gi], gi, gj)
    co = np.where(isst[gi], gj, gi)
    axis = np.zeros((len(pos), 3))
    for s, n in nb.items():
        if len(n) == 1:
            v = pos[n[0]] - pos[s]
        elif len(n) >= 2:
            v = pos[n[1]] - pos[n[0]]
        else:
            continue
        axis[s] = v / np.linalg.norm(v)
    dx = pos[co] - pos[st]
    z = np.einsum("ij,ij->i", dx, axis[st])
    dr = np.sqrt(np.maximum(d * d - z * z, 0.0))
    ok = dr > rad[st]
    ratio = d / (rad[st] + rad[co])
    st, ratio = st[ok], ratio[ok]
    order = np.lexsort((ratio, st))
    st, ratio = st[order], ratio[order]
    starts = np.searchsorted(st, steel)
    ends = np.searchsorted(st, steel, side="right")
    return np.array([ratio[a + need - 1] if b - a >= need else np.inf for a, b in zip(starts, ends)])


def build_beam(spec, *, packing="auto", seed=1, load_velocity=0.0, concrete=None, steel=None, threads=1,
               spheres_in_cell=2000, memoize=None, overlap="remove", shrink_min=0.5, interface=None):
    """The DE model of ``spec`` (:class:`BeamSpec`; see the module doc): returns an
    :class:`RCBeam`. ``packing``, ``seed``, ``spheres_in_cell``, ``memoize``: see
    :func:`concrete_packing`; ``load_velocity`` [m/s] (down, > 0) of the loading plate, with
    the matching initial velocity field; ``concrete`` / ``steel`` / ``interface``: parameter
    overrides (on top of the spec's); ``overlap``, ``shrink_min``: the concrete DEs overlapping
    the steel (module doc, "Steel–concrete"); ``threads``: dense_box's pool. The concrete's
    γ_int follows the packing (module doc, "Concrete parameters and the packing"; warns
    :class:`PackingWarning`)."""
    t0 = time.perf_counter()
    spec = spec.check()
    _finite("load_velocity", load_velocity)
    lo, hi = spec.box
    layout = spec.layout()
    cents = layout.validate(lo, hi)
    c_over = {**spec.concrete, **(concrete or {})}
    cpar = _concrete_params(c_over)
    spar = {**STEEL_B500, **spec.steel, **(steel or {})}
    pos, rad, source = concrete_packing(lo, hi, spec.r_mean, spec.r_fuzz, packing=packing, seed=seed,
                                        spheres_in_cell=spheres_in_cell, memoize=memoize, threads=threads)
    log.info("concrete packing: %s, %d DEs (%.1f s)", source, len(pos), time.perf_counter() - t0)
    cpar["interactionRange"], links_per_de, phi_bulk = _interaction_range(
        pos, rad, lo, hi, cpar["interactionRange"], "interactionRange" in c_over, source)
    # concrete DEs overlapping a steel DE (centre distance < r_c + r_s) go
    spos = np.concatenate(cents) if cents else np.zeros((0, 3))
    srad = np.concatenate([np.full(len(c), 0.5 * b.diameter) for c, b in zip(cents, layout.all)]) if cents \
        else np.zeros(0)
    allp = np.concatenate([pos, spos])
    allr = np.concatenate([rad, srad])
    i, j, d = pairs_within(allp, allr, 1.0)
    nc = len(pos)
    cross = (i < nc) & (j >= nc) & (d < (allr[i] + allr[j]))
    drop = np.zeros(nc, bool)
    drop[i[cross]] = True
    shrunk = 0
    if overlap == "shrink":
        # the largest radius touching the nearest overlapped steel DE (the packing itself has
        # no overlaps, so shrinking frees the concrete neighbours)
        fit = rad.copy()
        np.minimum.at(fit, i[cross], d[cross] - allr[j[cross]])
        keep = drop & (fit >= shrink_min * spec.r_mean)
        rad = np.where(keep, fit * (1 - 1e-9), rad)
        drop &= ~keep
        shrunk = int(keep.sum())
    elif overlap != "remove":
        raise RCError("overlap", overlap, "'remove' or 'shrink'")
    pos, rad = pos[~drop], rad[~drop]
    removed = int(drop.sum())
    nc = len(pos)
    rm = spec.r_mean
    L, b, h = spec.length, spec.width, spec.height
    xs_left, xs_right = 0.5 * (L - spec.span), 0.5 * (L + spec.span)
    lay = spec.layer * rm
    sw, lw = 0.5 * spec.support_width, 0.5 * spec.load_width

    def layer(x, half, side):
        """DEs of the strip |x − x0| <= half whose surface comes within `lay` of the strip's
        outermost DE surface on `side` (bottom: −1, top: +1), and at least its 3 outermost DEs:
        the first layer of a moulded face (dense_box) or of a cut one (randomDensePack cropped
        to the box, whose first layer can be sparse)."""
        inx = np.nonzero(np.abs(pos[:, 0] - x) <= half)[0]
        if not len(inx):
            return inx
        depth = pos[inx, 2] - rad[inx] if side < 0 else h - pos[inx, 2] - rad[inx]  # DE surface to the face [m]
        depth = depth - depth.min()
        return np.sort(inx[np.argsort(depth, kind="stable")[:max(np.count_nonzero(depth < lay), 3)]])

    left = layer(xs_left, sw, -1)
    right = layer(xs_right, sw, -1)
    load = layer(0.5 * L, lw, +1)
    for nm, rows in (("left support", left), ("right support", right), ("load plate", load)):
        if len(rows) < 3:
            raise RCError(f"{nm} width", f"{len(rows)} DEs",
                          "a strip holding at least 3 DEs (widen it, or move it off a stirrup: the concrete "
                          "around the steel is removed)")
    # blocked DOFs: bits x=1, y=2, z=4
    blocked = np.zeros(nc, np.int64)
    blocked[left] = 0b111
    blocked[right] = 0b100
    blocked[load] = 0b100
    v = float(load_velocity)
    sc = fracas.Scene()
    mc = sc.add_concrete_material(**cpar, name="concrete")
    sc.add_spheres(pos, rad, mc, blocked=blocked)
    diameters = sorted({float(bb.diameter) for bb in layout.all})
    msteel = {dd: sc.add_steel_material(**spar, name=f"steel d={dd * 1e3:g} mm") for dd in diameters}
    bar_rows, stirrup_rows = [], []
    for bb in layout.all:
        ids = sc.add_bar(bb.points, bb.diameter, msteel[float(bb.diameter)])
        rows = np.arange(sc.num_spheres - len(ids), sc.num_spheres)
        (stirrup_rows if bb.kind == "stirrup" else bar_rows).append(rows)
    # interfaces, one per steel diameter, ranges so that every steel DE gets concrete (module doc)
    crow = np.arange(nc)
    allp, allr, beams = sc.positions, sc.radii, sc.beams
    interfaces, unbonded = {}, [np.zeros(0, np.int64)]
    for dd, ms in msteel.items():
        label = f"d={dd * 1e3:g} mm"
        rows = [(r, bb.kind == "stirrup") for r, bb in zip(bar_rows + stirrup_rows, layout.bars + layout.stirrups)
                if float(bb.diameter) == dd]
        srows = np.concatenate([r for r, _ in rows])
        lenient = np.concatenate([np.full(len(r), st) for r, st in rows])
        kw = fracas.interface_defaults(spec.fck, dd)
        kw.pop("name", None)
        kw.update({**spec.interface, **(interface or {})})
        cap = spec.interface_range_cap(dd)
        need = _needed_ranges(allp, allr, srows, crow, beams, spec.min_interface_links, cap)
        far = ~np.isfinite(need)
        if np.any(far & ~lenient):
            s = int(srows[np.nonzero(far & ~lenient)[0][0]])
            raise RCError(f"interface range of bars {label}", f"> {cap:.4g} (bar DE row {s} has fewer than "
                          f"{spec.min_interface_links} concrete DEs within {cap:.4g}·(Rs + Rc))",
                          f"a range <= max_interface_range = {cap:.4g}: use smaller concrete DEs or overlap='shrink'")
        if far.sum() > spec.max_unbonded * lenient.sum():
            raise RCError("max_unbonded", spec.max_unbonded,
                          f"at least {far.sum() / lenient.sum():.4g}, the fraction of the stirrup DEs of {label} with "
                          f"fewer than {spec.min_interface_links} concrete DEs within {cap:.4g}·(Rs + Rc) "
                          f"({far.sum()} of {lenient.sum()}): use smaller concrete DEs or overlap='shrink'")
        unbonded.append(srows[far])
        rng = float(max(kw["range"], need[~far].max(initial=0.0) * (1 + 1e-9)))
        kw["range"] = rng
        k = sc.add_interface(ms, mc, **kw, name=f"interface {label}")
        interfaces[dd] = (k, rng)
    if v:
        vel, ang = initial_velocity_field(sc.positions, spec, v, z_pin=float(pos[left, 2].mean()))
        for rows, mask in ((left, 0b111), (right, 0b100), (load, 0b100)):
            for k in range(3):
                if mask >> k & 1:
                    vel[rows, k] = 0.0
        vel[load, 2] = -v
        sc.set_motion(sc.ids, vel=vel, angVel=ang)
    sc.damping = spec.damping
    sc.gravity = (0.0, 0.0, 0.0)
    # gauges (free DEs only)
    free = blocked == 0
    d2 = 2 * rm
    mid_bottom = np.intersect1d(layer(0.5 * L, d2, -1), np.nonzero(free)[0])
    axis = free & (np.abs(pos[:, 2] - 0.5 * h) <= d2)
    ax_left = np.nonzero(axis & (np.abs(pos[:, 0] - xs_left) <= d2))[0]
    ax_right = np.nonzero(axis & (np.abs(pos[:, 0] - xs_right) <= d2))[0]
    beam = RCBeam(spec=spec, layout=layout, scene=sc, concrete_rows=crow, bar_rows=bar_rows,
                  stirrup_rows=stirrup_rows, load_rows=load, support_rows=(left, right),
                  midspan_bottom_rows=mid_bottom, support_axis_rows=(ax_left, ax_right), materials=dict(
                      concrete=mc, steel=msteel), interfaces=interfaces, load_velocity=v, removed=removed, shrunk=shrunk, phi_bulk=phi_bulk,
                  packing=source, seconds=time.perf_counter() - t0, params=dict(concrete=cpar, steel=spar),
                  links_per_de=links_per_de, unbonded=np.concatenate(unbonded))
    if log.isEnabledFor(logging.INFO):  # the summary counts the links: it builds a Simulation
        log.info("%s", beam.summary())
    return beam


def _interaction_range(pos, rad, lo, hi, gamma, given, source):
    """(γ_int, the bulk links per DE at it, the bulk solid fraction) of the packing (pos, rad) in
    the box [lo, hi] for concrete parameters of interaction range ``gamma`` (``given``: by the
    caller); module doc, "Concrete parameters and the packing"."""
    st = stats(pos, rad, lo, hi, ranges=(gamma,))
    n, phi = st["links_per_de_inner"][gamma], st["solid_fraction_inner"]
    if abs(n / LINKS_PER_DE - 1) <= LINKS_TOLERANCE:
        return gamma, n, phi
    g12 = round(range_for_links(pos, rad, LINKS_PER_DE), 3)
    what = (f"concrete packing {source}: {n:.2f} cohesive links per DE in its bulk (solid fraction {phi:.3f}) at "
            f"interactionRange {gamma}, not the calibration's {LINKS_PER_DE:g} ({g12} gives them)")
    if given:
        warnings.warn(f"{what}: the concrete parameters given were identified on another packing", PackingWarning,
                      stacklevel=3)
        return gamma, n, phi
    n12 = stats(pos, rad, lo, hi, ranges=(g12,))["links_per_de_inner"][g12]
    warnings.warn(f"{what}: interactionRange set to {g12} ({n12:.2f} links per DE); the other concrete parameters "
                  f"were identified on fracas.pack.dense_box, so E, nu and the strengths of this beam are not the "
                  f"calibration's: identify them on this packing (fracas.calibrate.identify) and pass "
                  f"concrete=cal.params, or use packing='fracas' (fracas_yade.rc module doc)", PackingWarning,
                  stacklevel=3)
    return g12, n12, phi


def save_small_beam(path="small_beam.fracas", load_velocity=0.05, **kw):
    """Builds :func:`small_beam` (``fracas.pack`` packing unless ``packing=`` says otherwise)
    with the loading plate at ``load_velocity`` and writes it with ``Scene.save`` (for
    ``fracas run`` and the MPI checks). Returns the :class:`RCBeam`."""
    kw.setdefault("packing", "fracas")
    beam = build_beam(small_beam(), load_velocity=load_velocity, **kw)
    beam.scene.save(str(path))
    return beam


# --------------------------------------------------------------------------------------------
# hand formulas


def hand_formulas(spec, *, tensile_strength=3.5e6, young=None, poisson=None):
    """Textbook RC values for ``spec`` (SI): transformed uncracked section (n = E_s/E_c; the
    longitudinal bars only), Euler–Bernoulli midspan stiffness with the Timoshenko shear term
    k = 1/(L³/(48·E·I_tr) + L/(4·κ·G·A)), κ = 5/6, G = E/(2(1 + ν)), A = b·h; cracking
    moment M_cr = f_ct·W (W = I_tr/z_bottom, and b·h²/6), yield moment M_y = A_s·f_y·z with
    z = 0.9·d (A_s, d of the bottom bars); loads P = 4·M/span."""
    cp = _concrete_params(spec.concrete)
    sp = {**STEEL_B500, **spec.steel}
    E = young or cp["young"]
    nu = poisson if poisson is not None else cp["poisson"]
    n = sp["young"] / E
    b, h, L = spec.width, spec.height, spec.span
    lay = spec.layout()
    As = [(math.pi * bb.diameter**2 / 4, float(bb.points[0, 2])) for bb in lay.bars]
    A = b * h
    Atr = A + (n - 1) * sum(a for a, _ in As)
    zc = (A * h / 2 + (n - 1) * sum(a * z for a, z in As)) / Atr
    Itr = b * h**3 / 12 + A * (h / 2 - zc) ** 2 + (n - 1) * sum(a * (z - zc) ** 2 for a, z in As)
    Ig = b * h**3 / 12
    G = E / (2 * (1 + nu))
    flex = L**3 / (48 * E * Itr)
    shear = L / (4 * (5 / 6) * G * A)
    bot = [(a, z) for a, z in As if z < h / 2]
    As_b = sum(a for a, _ in bot)
    d = h - (sum(a * z for a, z in bot) / As_b)
    Mcr = tensile_strength * Itr / zc
    Mcr_g = tensile_strength * b * h**2 / 6
    My = As_b * sp["yieldStress"] * 0.9 * d
    return dict(n=n, A_tr=Atr, z_centroid=zc, I_tr=Itr, I_gross=Ig, EI_tr=E * Itr, k_bending=1 / flex,
                k_EB=1 / (flex + shear), shear_fraction=shear / (flex + shear), As_bottom=As_b, d=d,
                M_cr=Mcr, P_cr=4 * Mcr / L, M_cr_gross=Mcr_g, P_cr_gross=4 * Mcr_g / L, M_y=My, P_y=4 * My / L,
                f_ct=tensile_strength, f_y=sp["yieldStress"], E_c=E, nu_c=nu)


def effective_section(beam, *, young=None, poisson=None):
    """Euler–Bernoulli + shear stiffness of ``beam`` with the section its DEs actually have:
    the concrete DEs between the supports, each of volume V_i at height z_i, smeared as
    A = ΣV/(span·φ_b), I = ΣV·(z − z̄)²/(span·φ_b), φ_b the packing's solid fraction away
    from its faces (``beam.phi_bulk``, the density its E belongs to). This counts what the
    nominal section does not: the looser first layer at the faces and the concrete removed
    around the steel. Returns a dict: A, I, z_centroid (concrete only; the bars unbonded),
    I_bonded (plus (n − 1)·A_s of the longitudinal bars, perfect bond), k_EB (concrete only)
    and k_EB_bonded [N/m], ratio_I = I/(b·h³/12)."""
    spec = beam.spec
    cp = beam.params["concrete"]
    E = young or cp["young"]
    nu = poisson if poisson is not None else cp["poisson"]
    p = beam.scene.positions[beam.concrete_rows]
    r = beam.scene.radii[beam.concrete_rows]
    x0, x1 = 0.5 * (spec.length - spec.span), 0.5 * (spec.length + spec.span)
    m = (p[:, 0] >= x0) & (p[:, 0] <= x1)
    V = 4 / 3 * np.pi * r[m] ** 3
    z = p[m, 2]
    norm = spec.span * beam.phi_bulk
    A = V.sum() / norm
    zc = (V * z).sum() / V.sum()
    I = (V * (z - zc) ** 2).sum() / norm
    n = beam.params["steel"]["young"] / E
    As = [(math.pi * b.diameter**2 / 4, float(b.points[0, 2])) for b in beam.layout.bars]
    Ab = A + (n - 1) * sum(a for a, _ in As)
    zb = (A * zc + (n - 1) * sum(a * zz for a, zz in As)) / Ab
    Ib = I + A * (zc - zb) ** 2 + (n - 1) * sum(a * (zz - zb) ** 2 for a, zz in As)
    G = E / (2 * (1 + nu))
    L = spec.span

    def k(I_, A_):
        return 1 / (L**3 / (48 * E * I_) + L / (4 * (5 / 6) * G * A_))

    return dict(A=A, I=I, z_centroid=zc, I_bonded=Ib, k_EB=k(I, A), k_EB_bonded=k(Ib, Ab),
                ratio_I=I / (spec.width * spec.height**3 / 12), phi_bulk=beam.phi_bulk)


# --------------------------------------------------------------------------------------------
# quasi-static 3-point bending


def three_point_bending(beam, steps, *, every=500, fine=None, threads=1, dt_safety=0.5, progress=None, stop=None):
    """Runs the loading of ``beam`` (built with a ``load_velocity``) for ``steps`` steps,
    recording every ``every`` steps (every ``fine[1]`` steps during the first ``fine[0]``
    if ``fine`` is given). Returns (sim, record) with record a dict of arrays:
    step, time [s], plate (plate displacement v·t) [m], deflection [m] (midspan bottom gauge
    minus the mean of the two support-axis gauges, downward positive), load [N] (the beam's
    force on the plate), reaction [N] (on the supports), kinetic, elastic [J] (the quasi-static
    indicator is kinetic/elastic), cracks (cohesive links broken so far), steel_max (largest
    axial stress of the longitudinal bars' beam links) [Pa], yielded (beam links with
    σ >= σy or plastic strain), stirrup_max [Pa], interface_slipping (interface links with
    plastic slip), interface_broken. ``stop(record) -> bool`` may end the run early;
    ``progress(record)`` is called after each record."""
    if not beam.load_velocity:
        raise RCError("load_velocity", beam.load_velocity, "a loading velocity > 0 (build_beam(load_velocity=...))")
    sim = fracas.Simulation(beam.scene, threads=threads, dt_safety=dt_safety)
    p0 = sim.positions.copy()
    mb = beam.midspan_bottom_rows
    ax = np.concatenate(beam.support_axis_rows)
    load = beam.load_rows
    sup = np.concatenate(beam.support_rows)
    bars = np.concatenate(list(beam.bar_rows) + [np.zeros(0, np.int64)])
    is_bar = np.zeros(beam.scene.num_spheres, bool)
    is_bar[bars] = True
    sy = beam.params["steel"]["yieldStress"]
    rec = {k: [] for k in ("step", "time", "plate", "deflection", "load", "reaction", "kinetic", "elastic", "cracks",
                           "steel_max", "yielded", "stirrup_max", "interface_slipping", "interface_broken")}
    bsel = None
    done = 0
    while True:
        if done:
            p = sim.positions
            f = sim.forces
        else:
            p, f = p0, np.zeros_like(p0)
        e = sim.energy()
        bm = sim.beams()
        if bsel is None:
            br = bm["rows"].astype(np.int64)
            bsel = is_bar[br[:, 0]] & is_bar[br[:, 1]]
        itf = sim.interfaces()
        dz = p[:, 2] - p0[:, 2]
        rec["step"].append(sim.step)
        rec["time"].append(sim.time)
        rec["plate"].append(beam.load_velocity * sim.time)
        rec["deflection"].append(-(dz[mb].mean() - dz[ax].mean()))
        rec["load"].append(f[load, 2].sum())
        rec["reaction"].append(-f[sup, 2].sum())
        rec["kinetic"].append(e["kinetic"])
        rec["elastic"].append(e["elastic"])
        rec["cracks"].append(len(sim.cracks()["step"]))
        st = bm["stress"]
        rec["steel_max"].append(float(st[bsel].max()) if bsel.any() else 0.0)
        rec["stirrup_max"].append(float(st[~bsel].max()) if (~bsel).any() else 0.0)
        rec["yielded"].append(int(np.count_nonzero(bsel & ((st >= sy * (1 - 1e-9)) | (bm["plastic_strain"] != 0)))))
        rec["interface_slipping"].append(int(np.count_nonzero(itf["slip"] > 0)))
        rec["interface_broken"].append(int(np.count_nonzero(itf["broken"])))
        if progress:
            progress({k: v[-1] for k, v in rec.items()})
        if done >= steps or (stop and stop({k: v[-1] for k, v in rec.items()})):
            break
        k = min(fine[1] if fine and done < fine[0] else every, steps - done)
        sim.run(k)
        done += k
    return sim, {k: np.asarray(v) for k, v in rec.items()}
