"""Calibration of the cohesive concrete model (Hentz, Daudeville & Donzé 2004) on a packing.

The local parameters of ``Scene.add_concrete_material`` are not the concrete's: α, β, γ belong
to the packing (its algorithm, size ratio and interaction range) and T, C0, Φi, ζ to the links.
They hold for one packing only, its radius distribution, density (solid fraction) and
cohesive links per DE (γ_int): :data:`IDENTIFIED` is a ``fracas.pack.dense_box`` packing's;
on any other packing, identify them on it (476 s on 10 000 DEs)::

    cal = fracas.calibrate.identify(pos, radius)   # target: E, ν, σt, σc, Gf (default TARGET)
    scene.add_concrete_material(**cal.params)

This module finds them from simulated quasi-static uniaxial tests on the packing itself
(Hentz, Daudeville & Donzé 2004; docs/ARCHITECTURE.md §7): :func:`uniaxial` runs one test, :func:`identify` runs the
whole chain and returns a :class:`Calibration`. SI units throughout: Pa, m, s, J, N/m.
Progress goes to the ``logging`` logger ``fracas.calibrate``: INFO for the steps of
:func:`identify` and :func:`rate_check`, DEBUG for the records of each :func:`uniaxial` test.

Uniaxial test (:func:`uniaxial`)
--------------------------------
* **Specimen**: the DEs ``pos``, ``radius`` (e.g. :func:`fracas.pack.dense_box`), all of one
  concrete material, a prism or a cylinder along ``axis``, as ``section`` says (default
  ``'box'``, what :func:`fracas.pack.dense_box` makes). Cross-section A [m²], recorded in
  ``Uniaxial.area`` and ``Uniaxial.section``:

  - ``'box'``: A = width × depth, the two lateral extents of the spheres' bounding box (on a
    dense_box packing, the walls' box to 0.01 r_mean: the outer spheres overlap the walls by
    that); ``('box', width, depth)`` gives them (along the lateral axes in increasing order);
  - ``'cylinder'``: A = π·R², R the radius of the smallest cylinder about the axis through the
    DEs' volume centroid that holds every sphere, max(ρ_i + r_i) (ρ_i the distance of centre i
    from that axis: the DEs' outer surface, not their centres'); ``('cylinder', R)`` gives R,
    e.g. the radius of the mould or core the specimen was made in (a cylinder cored out of a
    dense_box cube, 900 DEs: the DEs' R is the core's + 0.03 r_mean).

  The DEs must fit the shape, else ValueError (the figures: cores and sawn prisms of
  1500- and 3000-DE dense_box cubes, 3 seeds; two 1350-DE YADE randomDensePack cubes): a box's
  corners hold a sphere within 2.5 r_mean (sawn prisms: 0.9–1.4, randomDensePack 0.9–1.7,
  cored cylinders 2.9–5.5 r_mean, R = 6.7–13 r_mean), a cylinder's DEs
  reach no farther from the axis than the half-widths of their bounding box, within 1 r_mean
  (cored cylinders: 0.15–0.55, sawn square prisms ≥ 1.7 r_mean); the section is the same along
  the axis: each grip's DEs reach the specimen's faces (box) or its radius (cylinder) within 1
  r_mean (sawn prisms and randomDensePack: ≤ 0.72, cored cylinders ≤ 0.22 r_mean, a cylinder
  loaded across ≥ 1.46 r_mean); given dimensions lie between 0.25 r_mean inside the DEs'
  surface and 1 r_mean beyond it (per side). A cylinder taken for a box would read σ low by π/4
  (−21 %). The surface matters too: at the same parameters (α = β = γ = 1), a cylinder cored out
  of the tests' 1500-DE cube (R = 0.48 × its side) and a square prism sawn out of it (side 2R)
  read E = 32.0 and 31.0 GPa, the cube 40.6 GPa: cut faces are softer than dense_box's
  wall-packed ones, so the parameters belong to the specimen's making as well as its packing.
* **Grips**: the DEs whose centres are within ``grip``·2·r_mean of either end (1.5 DE
  diameters by default) are blocked and move at ±v along the axis (blocked DOFs keep their
  velocity, as in YADE). ``grip_dofs='all'`` (default) blocks all six DOFs: rigid glued
  platens, whose ends cannot contract (like a cube test with full platen friction);
  ``grip_dofs='axial'`` blocks the axial translation only: glued but laterally free platens,
  the specimen is then in uniaxial stress and E, ν are the material's. On a cube the
  difference is large for ν (0.177 with 'all' against 0.198 with 'axial' at the same
  parameters, 1500–2000 DEs; E +1.3 %) and decisive in compression (below).
  Gauge length L0 = the distance between the two planes that cut off the grips; grip strain
  ε = 2·v·t/L0 (tension positive in tension, shortening positive in compression).
* **Loading**: strain rate ε̇ (v = ε̇·L0/2). The free DEs start with the affine velocity
  field of that rate, u̇_axis = ±ε̇·(x_axis − centre) (and −ν·ε̇ laterally), so the test starts
  quasi-static instead of sending a wave from the grips. Default rate: the time to reach the
  expected strain ε_ref (tension: T/E, compression: (C0 + T)/E, elastic tests: the
  ``max_strain``) takes ``transits`` times the longitudinal transit time L0/√(E/ρ) (default
  20 in tension, 100 in compression, 5 in elastic tests). YADE non-viscous damping λ =
  ``damping`` (default ``DAMPING`` = 0.15; why: "Quasi-static control" below). The time step is ``dt_safety`` (0.8)
  × fracas' dt_crit (a Gershgorin bound, below the true limit).
* **Packing**: it should have no overlaps (``fracas.pack.dense_box`` removes them): a broken
  link becomes a frictional contact that pushes as soon as D < Ra + Rb, so a pair that was
  linked at D_init < Ra + Rb would start pushing with Kn·(Ra + Rb − D) when its link breaks
  (measured: a compression test on a packing with mean overlap 0.2 % of r_mean took 12 J of
  imposed work and dissipated 150 J in damping). :func:`uniaxial` warns when contacts are on
  and the packing overlaps.
* **Stress**: σ = ±(F_bottom − F_top)/(2·A), F the axial force of the specimen on each grip
  (the sum of ``Simulation.forces`` over the grip DEs; the grips' internal forces cancel;
  recorded in ``Uniaxial.grip_forces``), the mean of the two ends to cancel most of the inertia.
* **Extensometer**: the DEs (free) whose centres lie within ``gauge``·L0/2 of mid-height give
  the axial and lateral strains by least squares of their displacements on their initial
  coordinates, ε_k = Σ(u_k − ū_k)(x_k − x̄_k)/Σ(x_k − x̄_k)² per axis; lateral strain =
  mean of the two lateral axes. This is a homogeneous-field fit over the central DEs (those on
  the lateral surface included), less noisy than the surface DEs alone.
* **E, ν**: least-squares slope of σ against the extensometer axial strain, and of −lateral
  against axial strain, over the points before the peak with σ in ``elastic_range`` × the
  peak stress (default 10 %–40 %; elastic tests: 20 %–100 % of the final stress). ``E_grip``
  is the same slope on the grip strain (apparent modulus, with the grip interface compliance).
* **Peak**: max σ and its grip strain. The test stops at ``max_strain`` or once σ has fallen
  below ``stop_drop`` × peak after the peak (tension 0.05, compression 0.6).
* **Fracture energy**: ``Gf`` [N/m] = ∫σ dw over the whole test, w = L0·(ε − σ/E_grip) the
  inelastic (crack) opening, i.e. the area under the σ–w curve (RILEM work-of-fracture
  definition; it includes what damping takes from the post-peak dynamics, and stops at
  ``stop_drop``, so the tail below 5 % of the peak is missing). ``Gf_fracture`` =
  ``energy()['fracture']``/A, the energy the links dissipated in softening and rupture per
  unit ligament area (any micro-cracking away from the main crack counts too).
* **Quasi-static indicator**: ``quasi_static`` = max of K/W_el over the records before the
  peak whose stress is above 10 % of the peak (i.e. after the first few % of the loading), K
  the kinetic energy of the free DEs (translations and rotations, the affine motion
  included, so it is conservative), W_el the elastic energy of the links and contacts
  (``energy()['elastic']``); ``quasi_static_post`` is the same max over the whole test (the
  post-peak release makes it larger). The affine part alone is about
  (100/12)·(t_transit/t_load)² at 10 % of the load, so short elastic tests (5 transits) read
  about 0.1 while their E and ν are those of 20 transits to 0.01 %.

Identification (:func:`identify`)
---------------------------------
1. **Elastic, α β γ.** With r = Ks/Kn and k = Kn·D_init/S_int the same for every link, the
   micro–macro form (docs/ARCHITECTURE.md §7) reads ν = (1 − r)/(α + r) and E/k = (β + γ·r)/(α + r). The
   material parameters (young = E*, poisson = (1 − r)/(1 + r), α = β = γ = 1) give exactly
   k = E* and the chosen r (fracas: Kn = E·S/D·(1 + α)/(β(1 + ν) + γ(1 − αν)),
   Ks/Kn = (1 − αν)/(1 + ν)). For each r in ``ratios`` an elastic tension test (strengths
   10⁶ × E*, nothing breaks) gives (E_r, ν_r); then α minimises Σ(ν_r(α + r) − (1 − r))²
   (linear least squares, α = Σν_r(1 − r − r·ν_r)/Σν_r²), and β, γ minimise
   Σ(E_r(α + r)/k − β − γ·r)². A check test with the target young, poisson and the fitted
   α, β, γ follows; while it misses E or ν by more than ``tol_elastic``, α is replaced by the
   value that the check point itself gives, α' = (1 − r)/ν_m − r, and β by the value that
   makes the fitted curve pass through the measured E at the new r (γ kept), and the check
   is rerun (at most ``max_elastic_iter`` times). ν* < 1/α is required (Ks ≥ 0).
   The elastic tests use laterally free grips (``grip_dofs='axial'``) so that α, β, γ relate
   the links to the material's E and ν, not to those of a cube with restrained ends.
2. **Strengths and softening.** Φi (``frictionAngle``) and Φc (``residualFrictionAngle``) are
   fixed (30° by default) and T, C0, ζ are found, with rigid grips (``grip_dofs='all'``).
   Why rigid grips: with laterally free ends the compression test of this link law fails by
   lateral extension, at σc ≈ σt/ν (σc/σt = 5.0–5.6 for ζ ≤ 3, whatever C0 ≥ T, Φi in
   5°–60° and γ_int in 1.2–1.7; only ζ raises it, to 8.3 at ζ = 12 and 9.6 at ζ = 25, with Gf
   growing 20-fold), because Mohr–Coulomb sliding never breaks a link and caps nothing in
   uniaxial stress; ordinary concrete's σc/σt ≈ 11 is then out of reach at a realistic Gf.
   With the ends restrained, the core is confined, the links slide on the Mohr–Coulomb cap
   and C0 controls σc (σc/σt = 8.7 at C0 = T, 20 at C0 = 4·T, ζ = 3, 2000 DEs).
   The link law is homogeneous: scaling T and C0 by s (ζ, Φi fixed) scales the quasi-static
   σ(ε) curve to s·σ(ε/s), so σt and σc scale by s and Gf by s². The dimensionless targets R_c = σc/σt and G' = Gf·E/(σt²·r_mean)
   therefore depend on (ρ = C0/T, ζ) only: a 2-D secant (Broyden) iteration on
   (ln ρ, ln(1 + ζ)) drives ln R_c and ln G' to the targets (a step is at most 3 × the
   largest residual and 0.7 long, in the max norm; the best iterate is kept), each
   iteration running one tension and one compression test and ending with
   T ← T·(σt*/σt)·((1 + ζ)/(1 + ζ'))^0.3 (the scaling, and σt growing about as (1 + ζ)^0.3)
   and C0 = ρ·T. The first Jacobian, measured on a 2000-DE packing: ∂ln R_c/∂ln ρ = 0.6,
   ∂ln R_c/∂ln(1 + ζ) = −0.2, ∂ln G'/∂ln ρ = 0, ∂ln G'/∂ln(1 + ζ) = 1. Start: ρ = 2.5 and
   ζ from Gf ≈ 7·r_mean·T²·(1 + ζ)/E. It stops when σt and σc are within ``tol_strength``
   (2 %) and Gf within ``tol_gf`` (5 %), or after ``max_iter`` iterations.
3. The returned parameters are those of the best iteration (the last one when it converged,
   else the one with the smallest largest residual relative to its tolerance); its tension
   and compression tests give the reported residuals and curves (residual = measured/target
   − 1).

The strain rate of every strength test follows the parameters (the default ε̇ ∝ T/E), so the
scaling above holds for the dynamics too; :func:`uniaxial`'s ``strain_rate`` overrides it.

Quasi-static control
--------------------
YADE's non-viscous damping adds F_d = −λ·|F|·sgn(v) to each free DE (per component, F the
unbalanced force, v the velocity): it vanishes at static equilibrium (F = 0), so it changes no
equilibrium state, only the dynamics between them; that is why λ is a setting of the test, not
of the material, and why it may be chosen for quasi-static tests. But the compression peak is
not reached through equilibria alone: it comes out of cascades of link ruptures and slips, each
an instability whose released energy goes to the neighbours, so it depends on λ and on the
rate. Map: compression peak σc [MPa] on the 10 000-DE packing of
``examples/calibrate_concrete.py`` (seed 1, axis z unless noted, rigid grips, dt =
0.8·dt_crit), all with the same parameters (main's λ = 0.1 calibration: T = 2.695 MPa,
C0 = 15.27 MPa, ζ = 4.766; α, β, γ = 3.997, 3.314, 4.842), against ``transits`` (10, 30, 100,
300 ↔ ε̇ = 1.25, 0.417, 0.125, 0.0417 1/s; the peak comes at ≈ 6·ε_ref, i.e. after about 5×
as many transits):

====  =====  =========================  =====  ===============
λ     10     30                         100    300
====  =====  =========================  =====  ===============
0.1   45.44  39.75 [a]; x: 41.51        –      44.22 [a]
0.15  47.59  45.74; x: 43.57            46.66  45.14; x: 46.43
0.2   53.98  46.64                      45.26  –
0.3   61.39  53.02                      47.62  –
0.4   69.71  56.13; x: 57.38, y: 56.13  52.80  –
====  =====  =========================  =====  ===============

[a] from main's λ = 0.1 run of ``examples/calibrate_concrete.py`` (packing built with 2
threads, the others with 1: the same packing to ~1e-3 in σt and Gf). Reproduce with
``examples/rate_damping_map.py`` (a 30-transit test ≈ 15 000–25 000 steps, ≈ 1 min single-threaded).
Readings:

* Faster is stronger at every λ ≥ 0.15 (10 → 30 transits: −4 % at λ = 0.15, −14 % at 0.2 and
  0.3, −20 % at 0.4): the damping force delays the redistribution of load after each rupture,
  like a viscosity, and this grows with λ (at 100 transits λ = 0.4 is still 17 % above 0.2).
* λ = 0.1 is not monotone: 45.4 → 39.8 → 44.2 MPa at 10, 30, 300 transits (the 3-axis means of
  the previous analysis: 39.72 → 42.81 MPa, 30 → 300 transits): with little damping, the kinetic
  energy released by one rupture is still there when the next links near their thresholds and
  breaks them early (K/W before the peak at 30 transits: 1.8e-2 at λ = 0.1 (x), 1.1e-2 at
  0.15 and 0.2, 3.9e-3 at 0.4); main's rate check (+11 %) measured that cascade weakening.
* At λ = 0.15 the two effects balance: on z 45.1–47.6 MPa from 10 to 300 transits (30 → 300:
  −1.3 %), but on x 43.57 → 46.43 MPa (+6.6 %); the mean of the two axes goes 44.66 → 45.79
  MPa (+2.5 %). The slow limit of all rows is ≈ 44–46 MPa (λ = 0.1 at 300, 0.15, 0.2 at 100
  transits), as expected if λ only acts on the dynamics.
* At a given rate the peak scatters by 1–5 % with the loading axis (z 45.74, x 43.57 at
  λ = 0.15, 30 transits) and with perturbations of the parameters or dt in their last digits
  (chaotic cascades): a single pair of tests resolves no rate effect under ~3–5 %; the 2 %
  criterion on one pair is at the level of this scatter.
* The balance depends on the parameters: with λ = 0.2 the identification gave C0 = 10.18 MPa
  (T = 2.704 MPa, ζ = 4.681) and its rate check failed, 39.90 → 35.94 MPa (−9.9 %, 30 → 300
  transits), although λ = 0.2 moved only −3 % from 30 to 100 transits with main's C0 = 15.27 MPa.
  The rate check of ``examples/calibrate_concrete.py`` is therefore made on the identified
  parameters themselves (docs/calibration/RESULTS.md).
* Tension hardly cares: σt = 3.500 / 3.512 MPa and Gf = 100.5 / 103.4 N/m (links' fracture
  energy 72.2 / 71.3 N/m) at λ = 0.1 / 0.4, 20 transits; Gf, the post-peak area, is the most
  damping-sensitive (+2.9 % from λ = 0.1 to 0.4).
* On 2000 DEs (a cube 12 diameters wide) the rigid grips dominate: σc ≈ 60–90 MPa on a serrated
  plateau whose maximum jumps by up to 20 % between rates or axes, so the map is made on the
  calibration's own packing.

Hence the default λ = ``DAMPING`` = 0.15, the flattest row. The identified C0 belongs to the
λ of the tests that produced it (C0 = 15.3, 12.1 and 10.2 MPa at λ = 0.1, 0.15, 0.2 for the
same σc): simulations with the calibrated material should use the same damping.

The rates. With the parameters of the first λ = 0.15 identification (C0 = 12.07 MPa, T =
2.687 MPa, ζ = 4.797), compression 30 → 300 transits gave z 39.80 → 40.31 MPa (+1.26 %), x
39.58 → 39.76 MPa (+0.45 %). With those that the code of 25720e9 identifies by the same
command (its forces differ in their last bits; C0 = 11.66 MPa, T = 2.693 MPa, ζ = 4.764), 30
transits are too fast. Compression peak [MPa] per loading axis, λ = 0.15, rigid grips:

================  =====  =====  =====  =====
transits (ε̇)      x      y      z      mean
================  =====  =====  =====  =====
30 (0.333 1/s)    41.02  40.29  38.95  40.09
100 (0.100 1/s)   41.35  35.95  37.19  38.16
300 (0.0333 1/s)  39.48  38.25  36.74  38.16
1000 (0.010 1/s)  39.63  –      39.17  –
================  =====  =====  =====  =====

* 30 → 300 transits every axis falls (−3.75, −5.06, −5.69 %; mean −4.8 %, standard error of
  the three 0.6 %): a rate effect; the faster tests hold a smoother and higher plateau.
* From 100 to 300 transits the mean did not move (38.16 MPa both) while single axes moved by
  up to 6 %: each curve is a serrated plateau (drops of 2–4 MPa at rupture cascades;
  ``rate_check.png``) whose maximum, the peak, moves by ±3.4 % from one rate to another on the
  same axis (standard deviation over 100, 300, 1000 transits), and by more between axes: two
  single tests differ by ~5 % (one standard deviation) at the slow rates, so no single pair of
  tests can show 2 %.
* Hence compression at 100 transits by default (20 in tension), and :func:`rate_check`, the
  check of ``examples/calibrate_concrete.py``: one specimen per axis of the cube and per
  packing, at the calibration's rate and 10× slower, the peak at each rate being the mean over
  the specimens (as a laboratory strength is the mean over several specimens), with the
  standard error of the paired differences.
* Tension hardly depends on the rate: 20 → 200 transits, σt −0.28 %, Gf −5.7 % (100.7 → 94.9
  N/m) with the first parameters; Gf, the post-peak area, is converged to about 6 % only,
  and the calibrated ζ is that of the 20-transit Gf.

With that protocol the code of eb48133 identifies C0 = 12.24 MPa, T = 2.704 MPa, ζ = 4.684
(E +0.04 %, ν −0.08 %, σt −0.02 %, σc +0.66 %, Gf −1.07 %; docs/calibration/RESULTS.md), and
a rate check on the three axes of its packing alone fails: 100 → 1000 transits (0.104 → 0.0104
1/s), mean 39.92 → 38.42 MPa, −3.76 % (standard error 1.33 %), every axis falling. The same parameters at 300 transits
(rounded to 6 digits) place the mean in between:

================  =====  =====  =====  =====
transits (ε̇)      x      y      z      mean
================  =====  =====  =====  =====
100 (0.104 1/s)   39.97  39.53  40.27  39.92
300 (0.0347 1/s)  38.79  37.84  40.20  38.94
1000 (0.0104)     38.76  37.02  39.49  38.42
3000 (0.00347)    39.61  –      42.65  –
================  =====  =====  =====  =====

On this packing the three-axis mean is not monotone in the rate: it falls by 2.5 % from 100 to
300 transits and by 1.3 % from 300 to 1000, then x and z rise at 3000 transits (their mean 39.50 → 41.13 MPa from 300 to 3000, +4.1 %).
No pair of rates a decade apart between 100 and 3000 transits is within 2 % on these data,
and where the rate → 0 limit lies is not known (a 3000-transit test is 1.3 million steps,
42–48 min single-threaded on 10 000 DEs). The slow curves show stick–slip: elastic
reloading segments (at ≈ 19 GPa) ended by sudden drops of 3–8 MPa (``rate_check.png``), where
the calibration-rate curves are smooth; the slow peak is the top of one such sawtooth, set by
when a single slip event starts, so it moves with the rate in both directions. More damping
does not remove it: at λ = 0.3 the z peak goes from 45.17 to 43.22 MPa (−4.3 %) from 100 to
1000 transits.

A compression servo does not help (tried along z on the packing of seed 1, with these
parameters rounded to 6 digits; the code: commit 75d60dc, branch ``servo-experiment``). It stopped the grips
while YADE's unbalanced force (the mean norm of the net force on the free DEs over |σ|·(2·r_mean)²)
exceeded 10⁻³ and restarted them below half of that, taking the loading's affine velocity field
out of the free DEs at each stop and putting it back at each start (stopping the grips alone
sends a wave that keeps the servo paused). A kinetic-energy criterion is unusable: clusters of
DEs that break off fly on with F = 0, which YADE's damping never slows, and hold K up. The servo
peaks still fell with the rate, 41.87, 40.13, 39.24 MPa at 30, 100, 300 nominal transits
(−6.3 % over the decade; unservoed on the same packing 39.41 at 100, 40.20 at 300, 42.65 at
3000), and rose with a stricter tolerance (43.27 MPa at 3·10⁻⁴, 30 transits); every servo curve
is a sawtooth whose highest top is the peak. Without servo, at 100 transits, the non-affine
kinetic energy of the free DEs over the plateau before the peak is 2–5·10⁻³ of the elastic
energy, against 10⁻⁷ in the elastic part: the plateau is a sequence of rupture cascades, and
the peak is the stress at which the cascade that ends it starts, a quantity that scatters from
specimen to specimen and rate to rate by several %.

Hence the check of ``examples/calibrate_concrete.py`` over an ensemble of nine specimens, fixed
before it ran: the three axes of the calibration's packing and of two more packings of the same
generator (seeds 2, 3), 100 → 1000 transits (0.104 → 0.0104 1/s). Mean peaks 39.874 → 39.652
MPa, −0.56 %, **within 2 %** (docs/calibration/RESULTS.md). Per packing −3.76 % (seed 1, above),
+0.34 % (seed 2), +1.70 % (seed 3); per specimen from −6.35 to +5.83 %, standard deviation
4.7 %, hence a standard error of 1.57 % on the mean difference: the ensemble shows no rate
effect and bounds it to about ±3 % (two standard errors), and the −3.76 % of seed 1 was the
scatter of three specimens. A 1000-transit test takes 11–17 min single-threaded; the check
took 75 min on 2 cores (``--workers 2``).
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["uniaxial", "identify", "rate_check", "Uniaxial", "Calibration", "RateCheck", "default_params", "range_for_links", "micro_macro_fit",
           "IDENTIFIED", "LINKS_PER_DE"]

DAMPING = 0.15  #: default YADE non-viscous damping λ of :func:`uniaxial` (module doc, "Quasi-static control")
TARGET = dict(young=30e9, poisson=0.2, sigma_c=40e6, sigma_t=3.5e6, Gf=100.0)
#: Cohesive links per DE away from the packing's faces (``fracas.pack.stats``'
#: ``links_per_de_inner``) that :func:`identify` chooses γ_int for (Hentz et al.: about 12;
#: Hentz et al. 2004). IDENTIFIED's γ_int = 1.345 gives 12.0 on its packing.
LINKS_PER_DE = 12.0
#: What ``examples/calibrate_concrete.py`` identified for ``TARGET`` on a ``fracas.pack.dense_box``
#: packing (10 000 DEs, radii r_mean·(1 ± 0.2), r_mean = 5 mm, λ = DAMPING;
#: docs/calibration/RESULTS.md): ``default_params(**IDENTIFIED)`` is that concrete. E, ν, σt, σc
#: carry over to other r_mean (the link law is homogeneous), Gf scales with r_mean; another
#: packing (YADE's randomDensePack: looser, 12 links per DE at γ_int ≈ 1.45) needs its own
#: :func:`identify`.
IDENTIFIED = dict(
    alpha=3.99838,
    beta=3.31486,
    gamma=4.83711,
    tensileStrength=2.70446e6,
    cohesion=1.22438e7,
    softening=4.68406,
    interactionRange=1.345,
)


def default_params(**over):
    """A complete parameter dict for ``Scene.add_concrete_material`` (ordinary-concrete start
    values; α, β, γ must come from :func:`identify` for a given packing)."""
    p = dict(
        young=30e9,
        poisson=0.2,
        density=2400.0,
        alpha=2.0,
        beta=1.0,
        gamma=1.0,
        tensileStrength=3.5e6,
        cohesion=15e6,
        frictionAngle=math.radians(30.0),
        softening=5.0,
        residualFrictionAngle=math.radians(30.0),
        interactionRange=1.4,
    )
    p.update(over)
    return p


def range_for_links(pos, radius, links=LINKS_PER_DE, inner=True, margin=2.0):
    """The interaction range γ_int [-] that gives ``links`` cohesive links per DE on average
    (over the DEs farther than ``margin``·r_mean from the bounding box if ``inner``)."""
    from .pack import pairs_within

    pos = np.asarray(pos, float)
    radius = np.asarray(radius, float)
    i, j, d = pairs_within(pos, radius, 2.0)
    ratio = d / (radius[i] + radius[j])
    n = len(pos)
    if inner:
        lo = (pos - radius[:, None]).min(0) + margin * radius.mean()
        hi = (pos + radius[:, None]).max(0) - margin * radius.mean()
        sel = np.all((pos >= lo) & (pos <= hi), axis=1)
    else:
        sel = np.ones(n, bool)
    # links of a DE in the selection, as a function of γ: sort its pairs' ratios
    w = sel[i].astype(float) + sel[j].astype(float)
    o = np.argsort(ratio)
    cum = np.cumsum(w[o]) / sel.sum()
    k = int(np.searchsorted(cum, links))
    return float(ratio[o][min(k, len(o) - 1)])


@dataclass
class Uniaxial:
    """Result of :func:`uniaxial` (see the module doc for every definition)."""

    mode: str
    axis: int
    strain_rate: float  #: [1/s]
    params: dict
    area: float  #: cross-section A [m²] (``section`` says which and how)
    length: float  #: gauge length L0 [m]
    dt: float  #: time step [s]
    steps: int
    seconds: float  #: wall time [s]
    time: np.ndarray  #: [s]
    strain: np.ndarray  #: grip strain, positive in the loading sense [-]
    stress: np.ndarray  #: [Pa], positive in the loading sense
    grip_forces: np.ndarray  #: (records, 2) axial force of the specimen on the bottom and top grip [N]
    strain_axial: np.ndarray  #: extensometer axial strain, loading sense [-]
    strain_lateral: np.ndarray  #: extensometer lateral strain (expansion positive) [-]
    kinetic: np.ndarray  #: kinetic energy of the free DEs [J]
    elastic: np.ndarray  #: elastic energy of links and contacts [J]
    fracture: np.ndarray  #: accumulated fracture energy [J]
    damping: np.ndarray  #: accumulated damping dissipation [J]
    broken: np.ndarray  #: broken links
    damping_coefficient: float = float("nan")  #: YADE non-viscous λ of the test [-]
    E: float = float("nan")  #: [Pa]
    E_grip: float = float("nan")  #: [Pa]
    nu: float = float("nan")  #: [-]
    peak_stress: float = float("nan")  #: [Pa]
    peak_strain: float = float("nan")  #: grip strain at the peak [-]
    Gf: float = float("nan")  #: area under σ–w [N/m]
    Gf_fracture: float = float("nan")  #: link fracture energy / A [N/m]
    quasi_static: float = float("nan")  #: max K/W_el before the peak [-]
    quasi_static_post: float = float("nan")  #: max K/W_el over the test [-]
    stopped: str = ""  #: why the test ended
    links: int = 0  #: cohesive links at t = 0
    energy_balance_error: float = float("nan")  #: fracas' relative energy balance error at the end (switching booked)
    #: the section behind ``area``: dict(shape='box', width=, depth=) (A = width·depth, along the
    #: lateral axes in increasing order) or dict(shape='cylinder', radius=) (A = π·radius²) [m],
    #: with source 'given' (``section``'s dimensions) or 'DEs' (the spheres' extent)
    section: dict = field(default_factory=dict)

    def summary(self):
        return (
            f"{self.mode}: E = {self.E / 1e9:.3f} GPa, nu = {self.nu:.4f}, peak = {self.peak_stress / 1e6:.3f} MPa "
            f"at {self.peak_strain:.3e}, Gf = {self.Gf:.1f} N/m (links {self.Gf_fracture:.1f}), "
            f"K/W = {self.quasi_static:.2e} ({self.steps} steps, {self.seconds:.1f} s, {self.stopped})"
        )


def _eps_ref(params, mode):
    """Expected peak strain used to set the default strain rate: T/E in tension; in
    compression (C0 + T)/E (a Mohr–Coulomb-like mix; σc/σt ≈ 10 when C0 ≈ 10·T)."""
    E = params["young"]
    if mode == "tension":
        return params["tensileStrength"] / E
    return (params["cohesion"] + params["tensileStrength"]) / E


def _slope(x, y):
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return float("nan")
    xm, ym = x.mean(), y.mean()
    return float(((x - xm) * (y - ym)).sum() / ((x - xm) ** 2).sum())


def _section(section, pos, radius, axis, grips):
    """The cross-section area A [m²] of the specimen (pos, radius) normal to ``axis`` and the
    dict of ``Uniaxial.section``; ValueError when ``section`` is unknown or does not fit the DEs
    (module doc, "Specimen"). grips: the boolean masks of the two grips."""
    shape, dims = (section, ()) if isinstance(section, str) else (None, ())
    if isinstance(section, (tuple, list)) and section and isinstance(section[0], str):
        shape, dims = section[0], tuple(section[1:])
    want = {"box": 2, "cylinder": 1}.get(shape)
    try:
        ok = want is not None and len(dims) in (0, want) and all(math.isfinite(d) and d > 0 for d in map(float, dims))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"uniaxial: section {section!r}: expected 'box', 'cylinder', ('box', width, depth) or "
                         "('cylinder', radius), dimensions > 0 [m]")
    lat = [k for k in range(3) if k != axis]
    rm = float(radius.mean())
    q = pos[:, lat]

    def extent(m):
        return (q[m] - radius[m, None]).min(0), (q[m] + radius[m, None]).max(0)

    lo, hi = extent(slice(None))
    what = f"uniaxial: section {section!r} along axis {'xyz'[axis]}"
    if shape == "box":
        # a prism's DEs fill the corners of their lateral bounding box
        corners = np.array([[x, y] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])])
        gap = float(max((np.linalg.norm(q - k, axis=1) - radius).min() for k in corners))
        if gap > 2.5 * rm:
            raise ValueError(f"{what}: the DEs leave a corner of their lateral bounding box empty ({gap / rm:.2f} r_mean "
                             "to the nearest sphere); expected a prism filling it (within 2.5 r_mean); a cylinder: "
                             "section='cylinder'")
        measured = hi - lo
        # how far short of the specimen's faces each grip's DEs stop
        short = [float(max((glo - lo).max(), (hi - ghi).max())) for glo, ghi in map(extent, grips)]
    else:
        # a cylinder's DEs reach as far from the axis (through their volume centroid) as the
        # half-widths of their bounding box
        w = radius**3
        rho = np.linalg.norm(q - (q * w[:, None]).sum(0) / w.sum(), axis=1) + radius
        r_out = float(rho.max())
        gap = r_out - float(0.5 * (hi - lo).min())
        if gap > rm:
            raise ValueError(f"{what}: the DEs reach {r_out:.6g} m from the axis, {gap / rm:.2f} r_mean beyond the "
                             "half-width of their lateral bounding box; expected a cylinder (within 1 r_mean); a "
                             "prism: section='box'")
        measured = np.array([r_out])
        short = [r_out - float(rho[g].max()) for g in grips]
    # the section is the same along the axis: each grip spans it
    for name, gap in zip(("bottom", "top"), short):
        if gap > rm:
            raise ValueError(f"{what}: the {name} grip's DEs stop {gap / rm:.2f} r_mean short of the specimen's lateral "
                             "surface; expected a prism or a cylinder along the loading axis (within 1 r_mean)")
    size = np.array(dims, float) if dims else measured
    if dims:
        # the given surface: at most 0.25 r_mean inside the DEs' and 1 r_mean beyond it (per side)
        slack = (size - measured) / (2.0 if shape == "box" else 1.0)
        if slack.min() < -0.25 * rm or slack.max() > rm:
            dims_de = ", ".join(f"{v:.6g}" for v in measured)
            raise ValueError(f"{what}: the DEs' {'width, depth' if shape == 'box' else 'radius'} {dims_de} m; expected "
                             f"the given dimensions within -0.25 and +1 r_mean ({rm:.3g} m) per side of the DEs'")
    source = "given" if dims else "DEs"
    if shape == "box":
        return float(size[0] * size[1]), dict(shape="box", width=float(size[0]), depth=float(size[1]), source=source)
    return math.pi * float(size[0]) ** 2, dict(shape="cylinder", radius=float(size[0]), source=source)


def uniaxial(
    pos,
    radius,
    params,
    mode="tension",
    axis=2,
    *,
    section="box",
    strain_rate=None,
    transits=None,
    max_strain=None,
    stop_drop=None,
    damping=None,
    grip=1.5,
    grip_dofs="all",
    gauge=0.5,
    elastic=False,
    elastic_range=None,
    contacts=None,
    records=300,
    max_steps=2_000_000,
    dt_safety=0.8,
    threads=None,
):
    """Quasi-static uniaxial tension or compression test (see the module doc).

    pos (n,3) [m], radius (n,) [m]; params: keyword arguments of
    ``Scene.add_concrete_material``; mode 'tension' or 'compression'; axis 0, 1, 2;
    section: the specimen's shape for the cross-section A, 'box' (default), 'cylinder',
    ('box', width, depth) or ('cylinder', radius) [m] (module doc, "Specimen");
    strain_rate [1/s] (default from ``transits``); max_strain: grip strain at which to stop
    (default 40·ε_ref, elastic tests 2e-5); stop_drop: stop once σ < stop_drop·peak after
    the peak (tension 0.05, compression 0.6); damping: YADE non-viscous λ (default
    ``DAMPING`` = 0.15); grip: grip
    thickness in DE diameters; grip_dofs 'all' or 'axial'; gauge: extensometer length / L0;
    elastic: strengths set to 10⁶·E (no rupture), elastic_range default (0.2, 1.0);
    contacts: frictional contacts of the broken
    links and new pairs (default: only in compression); records: about how many records up to
    ε_ref. Returns a :class:`Uniaxial`.
    """
    import fracas

    t0 = time.perf_counter()
    if mode not in ("tension", "compression"):
        raise ValueError(f"uniaxial: mode {mode!r}: expected 'tension' or 'compression'")
    if grip_dofs not in ("axial", "all"):
        raise ValueError(f"uniaxial: grip_dofs {grip_dofs!r}: expected 'axial' or 'all'")
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    p = dict(params)
    if elastic:
        p["tensileStrength"] = p["cohesion"] = 1e6 * p["young"]
    sgn = 1.0 if mode == "tension" else -1.0
    n = len(pos)
    rm = float(radius.mean())
    x = pos[:, axis]
    lat = [k for k in range(3) if k != axis]
    lo = (pos - radius[:, None]).min(0)
    hi = (pos + radius[:, None]).max(0)
    cut_lo = x.min() + grip * 2.0 * rm
    cut_hi = x.max() - grip * 2.0 * rm
    bot = x <= cut_lo
    top = x >= cut_hi
    free = ~(bot | top)
    L0 = float(cut_hi - cut_lo)
    if L0 <= 0 or free.sum() < 10:
        raise ValueError(f"uniaxial: specimen too short along axis {axis} for grips of {grip} diameters")
    area, sec = _section(section, pos, radius, axis, (bot, top))
    xc = 0.5 * (cut_lo + cut_hi)
    E = p["young"]
    rho = p["density"]
    if elastic:
        eps_ref = max_strain if max_strain is not None else 2e-5
    else:
        eps_ref = _eps_ref(p, mode)
    if transits is None:
        transits = 5.0 if elastic else (20.0 if mode == "tension" else 100.0)
    if strain_rate is None:
        t_tr = L0 / math.sqrt(E / rho)
        strain_rate = eps_ref / (transits * t_tr)
    if max_strain is None:
        max_strain = eps_ref if elastic else 40.0 * eps_ref
    if stop_drop is None:
        stop_drop = 0.05 if mode == "tension" else 0.6
    if contacts is None:
        contacts = mode == "compression"
    if contacts:
        from .pack import pairs_within

        i, j, d = pairs_within(pos, radius, 1.0)
        ov = float((radius[i] + radius[j] - d).max()) if len(d) else 0.0
        if ov > 1e-6 * rm:
            warnings.warn(
                f"uniaxial: the packing has overlaps (largest {ov / rm:.2e} r_mean): a link that breaks turns into a "
                "contact pushing with Kn·(Ra + Rb − D) at once, energy from nowhere; use fracas.pack.remove_overlaps",
                stacklevel=2,
            )
    v = sgn * strain_rate * L0 / 2.0
    c = 0.5 * (lo + hi)
    vel = np.zeros((n, 3))
    nu0 = p["poisson"]
    vel[:, axis] = sgn * strain_rate * (x - xc)
    for k in lat:
        vel[:, k] = -sgn * nu0 * strain_rate * (pos[:, k] - c[k])
    vel[top, axis] = v
    vel[bot, axis] = -v
    if grip_dofs == "all":
        vel[~free] = 0.0
        vel[top, axis] = v
        vel[bot, axis] = -v
    bit = {"axial": 1 << axis, "all": 63}[grip_dofs]
    blocked = np.where(free, 0, bit).astype(np.int64)

    sc = fracas.Scene()
    m = sc.add_concrete_material(**p)
    sc.add_spheres(pos, radius, m, vel=vel, blocked=blocked)
    if damping is None:
        damping = DAMPING
    sc.damping = damping
    sc.contacts = bool(contacts)
    sim = fracas.Simulation(sc, threads=threads, track_energy=True, dt_safety=dt_safety, dt_policy="stop")
    dt = sim.dt
    links = sim.num_links[1]
    mass = 4.0 / 3.0 * np.pi * radius**3 * rho
    inertia = 0.4 * mass * radius**2
    mid = free & (np.abs(x - xc) <= gauge * L0 / 2.0)
    if mid.sum() < 10:
        mid = free
    X0 = pos[mid]
    Xc = X0 - X0.mean(0)
    den = (Xc**2).sum(0)

    steps_ref = eps_ref / (strain_rate * dt)
    every = max(5, int(steps_ref / records))
    rec = {k: [] for k in ("time", "strain", "stress", "force", "ax", "lat", "kin", "el", "frac", "damp", "broken")}
    peak, peak_i, stopped = -np.inf, 0, "max_strain"
    step = 0
    while True:
        sim.run(every)
        step += every
        f = sim.forces[:, axis]
        fb, ft = f[bot].sum(), f[top].sum()
        stress = sgn * (fb - ft) / (2.0 * area)
        u = sim.positions[mid] - X0
        uc = u - u.mean(0)
        eps = (uc * Xc).sum(0) / den
        vv = sim.velocities
        ww = sim.angular_velocities
        kin = 0.5 * float((mass[free] * (vv[free] ** 2).sum(1)).sum() + (inertia[free] * (ww[free] ** 2).sum(1)).sum())
        e = sim.energy()
        strain = 2.0 * abs(v) * sim.time / L0
        rec["time"].append(sim.time)
        rec["strain"].append(strain)
        rec["stress"].append(stress)
        rec["force"].append((fb, ft))
        rec["ax"].append(sgn * eps[axis])
        rec["lat"].append(0.5 * (eps[lat[0]] + eps[lat[1]]))
        rec["kin"].append(kin)
        rec["el"].append(e["elastic"])
        rec["frac"].append(e["fracture"])
        rec["damp"].append(e["damping"])
        nl = sim.num_links
        rec["broken"].append(nl[1] - nl[0])
        if stress > peak:
            peak, peak_i = stress, len(rec["stress"]) - 1
        if len(rec["stress"]) % 20 == 0:
            log.debug("uniaxial %s: step %d, strain %.3e, stress %.3f MPa, %d links broken", mode, step, strain,
                      stress / 1e6, nl[1] - nl[0])
        if strain >= max_strain:
            break
        if not elastic and stress < stop_drop * peak and peak > 0 and len(rec["stress"]) - 1 > peak_i:
            stopped = "post-peak drop"
            break
        if step >= max_steps:
            stopped = "max_steps"
            break
    arr = {k: np.asarray(vl, float) for k, vl in rec.items()}
    res = Uniaxial(
        mode=mode,
        axis=axis,
        strain_rate=float(strain_rate),
        params=p,
        area=area,
        length=L0,
        dt=dt,
        steps=step,
        seconds=0.0,
        time=arr["time"],
        strain=arr["strain"],
        stress=arr["stress"],
        grip_forces=arr["force"].reshape(-1, 2),
        strain_axial=arr["ax"],
        strain_lateral=arr["lat"],
        kinetic=arr["kin"],
        elastic=arr["el"],
        fracture=arr["frac"],
        damping=arr["damp"],
        broken=arr["broken"].astype(np.int64),
        damping_coefficient=float(damping),
        stopped=stopped,
        links=links,
        energy_balance_error=float(sim.energy()["balance_error"]),
        section=sec,
    )
    _analyse(res, elastic, elastic_range)
    res.seconds = time.perf_counter() - t0
    return res


def _analyse(res, elastic, elastic_range):
    s = res.stress
    i_peak = int(np.argmax(s))
    res.peak_stress = float(s[i_peak])
    res.peak_strain = float(res.strain[i_peak])
    if elastic_range is None:
        elastic_range = (0.2, 1.0) if elastic else (0.1, 0.4)
    pre = np.arange(len(s)) <= i_peak
    sel = pre & (s >= elastic_range[0] * res.peak_stress) & (s <= elastic_range[1] * res.peak_stress)
    if sel.sum() < 3:
        sel = pre & (s > 0)
    res.E = _slope(res.strain_axial[sel], s[sel])
    res.E_grip = _slope(res.strain[sel], s[sel])
    # lateral against the signed axial strain (sgn·strain_axial): ν = −dε_lat/dε_axis
    sgn = 1.0 if res.mode == "tension" else -1.0
    res.nu = -sgn * _slope(res.strain_axial[sel], res.strain_lateral[sel])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(res.elastic > 0, res.kinetic / res.elastic, np.inf)
    after = s >= 0.1 * res.peak_stress
    first = int(np.argmax(after)) if after.any() else 0
    qs = ratio[first : i_peak + 1]
    res.quasi_static = float(qs.max()) if len(qs) else float("nan")
    post = ratio[first:]
    res.quasi_static_post = float(post.max()) if len(post) else float("nan")
    if not elastic:
        res.Gf_fracture = float(res.fracture[-1] / res.area)
    if not elastic and res.mode == "tension" and np.isfinite(res.E_grip) and res.E_grip > 0:
        w = res.length * (res.strain - s / res.E_grip)
        w = np.concatenate(([0.0], w))
        ss = np.concatenate(([0.0], s))
        res.Gf = float(np.sum(0.5 * (ss[1:] + ss[:-1]) * np.diff(w)))


# ---------------------------------------------------------------------------------------------
# identification


@dataclass
class Calibration:
    """Result of :func:`identify`.

    params: the identified ``add_concrete_material`` keyword arguments; measured: E, ν, σt,
    σc, Gf of the final tests; residuals: measured/target − 1 per target key; curves: the
    :class:`Uniaxial` results by name ('elastic r=…', 'check …', 'tension', 'compression',
    iterations 'tension k', 'compression k'); fit: the α, β, γ fit (points, residuals);
    history: one dict per strength iteration; seconds: wall time.
    """

    params: dict
    target: dict
    measured: dict
    residuals: dict
    curves: dict = field(default_factory=dict)
    fit: dict = field(default_factory=dict)
    history: list = field(default_factory=list)
    seconds: float = 0.0

    def report(self):
        p = self.params
        lines = ["identified parameters:"]
        for k in ("young", "poisson", "alpha", "beta", "gamma", "tensileStrength", "cohesion", "frictionAngle",
                  "softening", "residualFrictionAngle", "interactionRange", "density"):
            if k in p:
                v = p[k]
                extra = f" ({math.degrees(v):.1f} deg)" if "Angle" in k else ""
                lines.append(f"  {k:22s} {v:.6g}{extra}")
        lines.append("measured / target / residual:")
        for k in self.target:
            if k in self.measured:
                lines.append(f"  {k:8s} {self.measured[k]:.6g} / {self.target[k]:.6g} / {100 * self.residuals[k]:+.2f} %")
        return "\n".join(lines)


@dataclass
class RateCheck:
    """Result of :func:`rate_check`: the same test at ``strain_rate`` and ``factor`` times
    slower, on each loading axis in ``axes`` of each specimen.

    fast, slow: the :class:`Uniaxial` results, specimen by specimen and axis by axis (``labels``
    says which); peak_fast, peak_slow: the mean peak stress over them [Pa]; difference:
    peak_slow/peak_fast − 1; paired: the differences slow_k/fast_k − 1 of each specimen and
    axis; standard_error: their standard deviation / √n (how well the ensemble resolves a rate
    effect; nan for one test); tolerance: the criterion on |difference|.
    """

    mode: str
    labels: list
    factor: float
    fast: list
    slow: list
    peak_fast: float
    peak_slow: float
    difference: float
    paired: list
    standard_error: float
    tolerance: float

    @property
    def passed(self):
        return abs(self.difference) <= self.tolerance

    def report(self):
        lines = [f"{self.mode} rate check ({len(self.labels)} tests, {self.factor:g}x slower):"]
        for lab, f, s, d in zip(self.labels, self.fast, self.slow, self.paired):
            lines.append(f"  {lab}: peak {f.peak_stress / 1e6:.3f} MPa at {f.strain_rate:.3g} 1/s, "
                         f"{s.peak_stress / 1e6:.3f} MPa at {s.strain_rate:.3g} 1/s ({100 * d:+.2f} %)")
        lines.append(f"  mean: {self.peak_fast / 1e6:.3f} -> {self.peak_slow / 1e6:.3f} MPa, {100 * self.difference:+.2f} % "
                     f"(paired standard error {100 * self.standard_error:.2f} %; criterion {100 * self.tolerance:g} %): "
                     f"{'PASS' if self.passed else 'FAIL'}")
        return "\n".join(lines)


def _run_test(job):
    """One :func:`uniaxial` test of :func:`rate_check` (a top-level function, for the workers)."""
    pos, radius, params, mode, kw = job
    return uniaxial(pos, radius, params, mode, **kw)


def _map(jobs, workers):
    """The results of :func:`_run_test` on ``jobs``, in order, ``workers`` at a time."""
    if workers <= 1 or len(jobs) <= 1:
        return [_run_test(j) for j in jobs]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawn, not fork: a forked child would inherit the parent's Rayon pool half-alive
    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn")) as ex:
        return list(ex.map(_run_test, jobs))


def rate_check(specimens, params, mode="compression", *, strain_rate=None, factor=10.0, axes=(0, 1, 2),
               done=None, tolerance=0.02, workers=1, **test_kw):
    """Quasi-static control (module doc): the :func:`uniaxial` test ``mode`` of ``params`` at
    ``strain_rate`` (default: :func:`uniaxial`'s, from ``transits`` in ``test_kw``) and at
    ``strain_rate``/``factor``, on each loading axis of ``axes`` of each of ``specimens``, a list
    of (pos, radius) packings; the peak of the ensemble is the mean over all these tests (as a
    laboratory strength is the mean over several specimens: a single test's peak scatters by
    several % in compression). ``done``: results already run at the fast rate on the first
    specimen, by axis (e.g. ``{2: cal.curves['compression']}``), reused when their mode and axis
    match (and their rate, when ``strain_rate`` is given). ``workers`` > 1 runs that many tests
    at a time in separate processes (then give ``threads=1``). Returns a :class:`RateCheck`."""
    specimens = list(specimens)
    if not specimens or any(len(sp) != 2 for sp in specimens):
        raise ValueError(f"rate_check: specimens: expected a non-empty list of (pos, radius) packings, got "
                         f"{len(specimens)} item(s) of lengths {[len(sp) for sp in specimens][:4]}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"rate_check: workers {workers!r}: expected an integer >= 1")
    done = dict(done or {})
    kw = dict(test_kw, strain_rate=strain_rate)
    tests = [(k, pos, radius, a) for k, (pos, radius) in enumerate(specimens) for a in axes]
    labels = [f"specimen {k} axis {'xyz'[a]}" for k, _, _, a in tests]

    def reusable(r, a):
        return r is not None and r.mode == mode and r.axis == a and (strain_rate is None or r.strain_rate == strain_rate)

    fast = [done.get(a) if k == 0 and reusable(done.get(a), a) else None for k, _, _, a in tests]
    todo = [i for i, r in enumerate(fast) if r is None]
    runs = _map([(tests[i][1], tests[i][2], params, mode, dict(kw, axis=tests[i][3])) for i in todo], workers)
    for i, r in zip(todo, runs):
        fast[i] = r
    # a given strain_rate overrides test_kw's transits (uniaxial)
    slow = _map([(pos, radius, params, mode, dict(kw, axis=a, strain_rate=r.strain_rate / factor))
                 for (_, pos, radius, a), r in zip(tests, fast)], workers)
    for lab, r, s in zip(labels, fast, slow):
        log.info("rate_check: %s: %.3f MPa at %.3g 1/s (%.0f s), %.3f MPa at %.3g 1/s (%.0f s)", lab,
                 r.peak_stress / 1e6, r.strain_rate, r.seconds, s.peak_stress / 1e6, s.strain_rate, s.seconds)
    pf = float(np.mean([r.peak_stress for r in fast]))
    ps = float(np.mean([r.peak_stress for r in slow]))
    d = [s.peak_stress / r.peak_stress - 1.0 for r, s in zip(fast, slow)]
    se = float(np.std(d, ddof=1) / math.sqrt(len(d))) if len(d) > 1 else float("nan")
    return RateCheck(mode, labels, factor, fast, slow, pf, ps, ps / pf - 1.0, d, se, tolerance)


def micro_macro_fit(r, nu, e_over_k):
    """Least-squares α, β, γ of ν = (1 − r)/(α + r), E/k = (β + γ·r)/(α + r) from the points
    (r, ν, E/k) (see the module doc). Returns dict(alpha, beta, gamma, nu_fit, e_fit,
    nu_res, e_res) with relative residuals of the fitted curves at the points."""
    r = np.asarray(r, float)
    nu = np.asarray(nu, float)
    q = np.asarray(e_over_k, float)
    alpha = float((nu * (1.0 - r - r * nu)).sum() / (nu * nu).sum())
    a = np.column_stack([np.ones_like(r), r])
    (beta, gamma), *_ = np.linalg.lstsq(a, q * (alpha + r), rcond=None)
    nu_fit = (1.0 - r) / (alpha + r)
    e_fit = (beta + gamma * r) / (alpha + r)
    return dict(
        alpha=alpha,
        beta=float(beta),
        gamma=float(gamma),
        r=r.tolist(),
        nu=nu.tolist(),
        e_over_k=q.tolist(),
        nu_fit=nu_fit.tolist(),
        e_fit=e_fit.tolist(),
        nu_res=(nu_fit / nu - 1.0).tolist(),
        e_res=(e_fit / q - 1.0).tolist(),
    )


def identify(
    pos,
    radius,
    target=None,
    *,
    base=None,
    ratios=(0.05, 0.1, 0.2, 0.3, 0.5),
    strength=True,
    tol_elastic=0.005,
    max_elastic_iter=3,
    tol_strength=0.02,
    tol_gf=0.05,
    max_iter=8,
    start=None,
    elastic_kw=None,
    tension_kw=None,
    compression_kw=None,
    **test_kw,
):
    """Identifies the concrete parameters of the packing (pos, radius) for ``target``
    (keys young [Pa], poisson [-], sigma_t, sigma_c [Pa], Gf [N/m]; default ordinary concrete
    30 GPa, 0.2, 3.5 MPa, 40 MPa, 100 N/m). See the module doc for the method.

    base: fixed parameters (density, frictionAngle Φi, residualFrictionAngle Φc,
    interactionRange; defaults 2400 kg/m³, 30°, 30°, and the γ_int giving ``LINKS_PER_DE``
    (12) links per DE away from the faces, :func:`range_for_links`, rounded to 0.001);
    ratios: the Ks/Kn values of the elastic tests; strength: False stops after the elastic
    part; start: initial dict with tensileStrength, cohesion, softening; *_kw and test_kw:
    keyword arguments of :func:`uniaxial`. Returns a :class:`Calibration`.
    """
    t0 = time.perf_counter()
    tgt = dict(TARGET)
    if target:
        tgt.update(target)
    if not strength:
        tgt = {k: tgt[k] for k in ("young", "poisson")}
    pos = np.asarray(pos, float)
    radius = np.asarray(radius, float)
    rm = float(radius.mean())
    b = dict(density=2400.0, frictionAngle=math.radians(30.0), residualFrictionAngle=math.radians(30.0))
    if base:
        b.update(base)
    if "interactionRange" not in b:
        b["interactionRange"] = round(range_for_links(pos, radius, LINKS_PER_DE), 3)
        log.info("identify: interactionRange %s (%g links per DE)", b["interactionRange"], LINKS_PER_DE)
    E_t, nu_t = tgt["young"], tgt["poisson"]
    curves = {}
    ekw = dict(grip_dofs="axial")
    ekw.update(test_kw)
    ekw.update(elastic_kw or {})

    # 1. elastic tests at k = E_t, r in ratios
    pts = []
    for r in ratios:
        p = default_params(**b)
        p.update(young=E_t, poisson=(1.0 - r) / (1.0 + r), alpha=1.0, beta=1.0, gamma=1.0)
        res = uniaxial(pos, radius, p, "tension", elastic=True, **ekw)
        curves[f"elastic r={r:g}"] = res
        pts.append((r, res.nu, res.E / E_t))
        log.info("identify: elastic r = %g: E/k = %.4f, nu = %.4f (%.1f s)", r, res.E / E_t, res.nu, res.seconds)
    r_a, nu_a, q_a = map(np.array, zip(*pts))
    fit = micro_macro_fit(r_a, nu_a, q_a)
    alpha, beta, gamma = fit["alpha"], fit["beta"], fit["gamma"]
    log.info("identify: fit alpha %.4f beta %.4f gamma %.4f; nu residuals %s, E residuals %s", alpha, beta, gamma,
             np.round(fit["nu_res"], 4), np.round(fit["e_res"], 4))
    if not nu_t < 1.0 / alpha:
        raise ValueError(f"identify: target poisson {nu_t} >= 1/alpha = {1.0 / alpha:.4f}: not reachable with this packing (Ks < 0)")
    fit["checks"] = []
    p_el = default_params(**b)
    for it in range(max_elastic_iter + 1):
        p_el.update(young=E_t, poisson=nu_t, alpha=alpha, beta=beta, gamma=gamma)
        res = uniaxial(pos, radius, p_el, "tension", elastic=True, **ekw)
        curves[f"check {it}"] = res
        rE, rnu = res.E / E_t - 1.0, res.nu / nu_t - 1.0
        fit["checks"].append(dict(alpha=alpha, beta=beta, gamma=gamma, E=res.E, nu=res.nu, res_E=rE, res_nu=rnu))
        log.info("identify: check %d: E %.4f GPa (%+.2f %%), nu %.4f (%+.2f %%)", it, res.E / 1e9, 100 * rE, res.nu,
                 100 * rnu)
        if (abs(rE) <= tol_elastic and abs(rnu) <= tol_elastic) or it == max_elastic_iter:
            break
        # correct α, β from the check point itself (γ kept)
        r_c = (1.0 - alpha * nu_t) / (1.0 + nu_t)
        k_c = E_t * (1.0 + alpha) / (beta * (1.0 + nu_t) + gamma * (1.0 - alpha * nu_t))
        q_c = res.E / k_c
        a_new = (1.0 - r_c) / res.nu - r_c
        r_new = (1.0 - a_new * nu_t) / (1.0 + nu_t)
        shape = lambda rr: (beta + gamma * rr) / (alpha + rr)  # noqa: E731
        # the packing's E/k near r_c, with the fitted shape: q(r) ≈ q_c·shape(r)/shape(r_c);
        # E_t/k' = (β' + γ·r')/(α' + r') must equal q(r')
        q_new = q_c * shape(r_new) / shape(r_c)
        beta = q_new * (a_new + r_new) - gamma * r_new
        alpha = a_new
        if not nu_t < 1.0 / alpha:
            raise ValueError(f"identify: corrected alpha {alpha:.4f} makes poisson {nu_t} unreachable")
    fit.update(alpha=alpha, beta=beta, gamma=gamma)
    params = dict(p_el)
    measured = {"young": res.E, "poisson": res.nu}
    if not strength:
        resid = {k: measured[k] / tgt[k] - 1.0 for k in tgt}
        return Calibration(params, tgt, measured, resid, curves, fit, [], time.perf_counter() - t0)

    # 2. strengths: (ln ρ, ln(1+ζ)) by Broyden on (ln R_c, ln G'), then T by scaling
    st, sc_, gf = tgt["sigma_t"], tgt["sigma_c"], tgt["Gf"]
    Rc_t = sc_ / st
    G_t = gf * E_t / (st * st * rm)
    s0 = dict(tensileStrength=st, cohesion=2.5 * st, softening=None)
    if start:
        s0.update(start)
    T = s0["tensileStrength"]
    rho = s0["cohesion"] / T
    zeta = s0["softening"]
    if zeta is None:
        # Gf ≈ 7·r_mean·T²(1 + ζ)/E (measured on a dense_box packing, 12 links per DE)
        zeta = max(0.5, G_t / 7.0 - 1.0)
    tkw = dict(grip_dofs="all")
    tkw.update(test_kw)
    tkw.update(tension_kw or {})
    ckw = dict(grip_dofs="all")
    ckw.update(test_kw)
    ckw.update(compression_kw or {})
    history = []
    x = np.array([math.log(rho), math.log1p(zeta)])
    J = np.array([[0.6, -0.2], [0.0, 1.0]])
    f_prev = x_prev = None
    for it in range(max_iter):
        p = dict(params)
        p.update(tensileStrength=T, cohesion=rho * T, softening=zeta)
        rt = uniaxial(pos, radius, p, "tension", **tkw)
        rc = uniaxial(pos, radius, p, "compression", **ckw)
        curves[f"tension {it}"] = rt
        curves[f"compression {it}"] = rc
        Rc = rc.peak_stress / rt.peak_stress
        G = rt.Gf * E_t / (rt.peak_stress**2 * rm)
        h = dict(iter=it, T=T, C0=rho * T, zeta=zeta, sigma_t=rt.peak_stress, sigma_c=rc.peak_stress, Gf=rt.Gf,
                 Gf_fracture=rt.Gf_fracture, qs_t=rt.quasi_static, qs_c=rc.quasi_static,
                 seconds=rt.seconds + rc.seconds)
        history.append(h)
        log.info("identify: iter %d: T %.4f MPa C0 %.4f MPa zeta %.4f -> sigma_t %.4f sigma_c %.4f MPa Gf %.2f N/m "
                 "(%.1f s)", it, T / 1e6, rho * T / 1e6, zeta, rt.peak_stress / 1e6, rc.peak_stress / 1e6, rt.Gf,
                 h["seconds"])
        ok = (abs(rt.peak_stress / st - 1) <= tol_strength and abs(rc.peak_stress / sc_ - 1) <= tol_strength
              and abs(rt.Gf / gf - 1) <= tol_gf)
        h["score"] = max(abs(rt.peak_stress / st - 1) / tol_strength, abs(rc.peak_stress / sc_ - 1) / tol_strength,
                         abs(rt.Gf / gf - 1) / tol_gf)
        if ok:
            break
        f = np.array([math.log(Rc / Rc_t), math.log(G / G_t)])
        if f_prev is not None:
            dx, df = x - x_prev, f - f_prev
            if dx @ dx > 0:
                J = J + np.outer(df - J @ dx, dx) / (dx @ dx)
        try:
            step = -np.linalg.solve(J, f)
        except np.linalg.LinAlgError:
            step = -f / np.diag(J)
        # trust region: a step no longer than 3 × the largest residual (and 0.7), so that
        # a Jacobian estimated from nearby, slightly noisy points cannot throw the
        # iteration far from a nearly converged state
        limit = min(0.7, max(0.05, 3.0 * float(np.abs(f).max())))
        big = float(np.abs(step).max())
        if big > limit:
            step *= limit / big
        x_prev, f_prev = x.copy(), f
        x = x + step
        rho = math.exp(x[0])
        zeta_new = max(0.0, math.expm1(x[1]))
        x[1] = math.log1p(zeta_new)
        # scaling: σt ∝ T at fixed (ρ, ζ); σt also grows with ζ, about as (1 + ζ)^0.3
        T = T * st / rt.peak_stress * ((1.0 + zeta) / (1.0 + zeta_new)) ** 0.3
        zeta = zeta_new
    # 3. the best iterate (the last one when converged): its tests are the final ones
    if history:
        best = min(history, key=lambda h: h["score"])
        params.update(tensileStrength=best["T"], cohesion=best["C0"], softening=best["zeta"])
        rt, rc = curves[f"tension {best['iter']}"], curves[f"compression {best['iter']}"]
    else:
        params.update(tensileStrength=T, cohesion=rho * T, softening=zeta)
        rt = uniaxial(pos, radius, params, "tension", **tkw)
        rc = uniaxial(pos, radius, params, "compression", **ckw)
    curves["tension"], curves["compression"] = rt, rc
    measured.update(sigma_t=rt.peak_stress, sigma_c=rc.peak_stress, Gf=rt.Gf,
                    young_tension=rt.E, poisson_tension=rt.nu, Gf_fracture=rt.Gf_fracture)
    resid = {k: measured[k] / tgt[k] - 1.0 for k in tgt}
    return Calibration(params, tgt, measured, resid, curves, fit, history, time.perf_counter() - t0)
