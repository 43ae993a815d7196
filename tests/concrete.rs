//! The Hentz–Rousseau cohesive concrete model (src/laws/concrete.rs, src/links.rs) inside whole
//! simulations, checked against closed-form answers:
//!
//! 1. one link pulled at an imposed velocity follows its law point by point (slope Kn, peak
//!    S_int·T, softening slope −Kn/ζ, rupture at Dmax), dissipates the area under the law, and
//!    the broken pair then behaves as the post-rupture frictional contact (micro–macro Kn,
//!    Coulomb cap tan Φc·Fn);
//! 2. a block whose links are all broken before the first step runs bit for bit like the same
//!    block never bonded;
//! 3. a steel projectile hitting a cohesive block at 200 m/s: links break, linear momentum is
//!    conserved to round-off, dt_crit accounts for the links, and the energy balance
//!    (fracture and friction included) holds — that last test, and the single-link shear
//!    energy test it comes down to, are ignored until the link energy counts the shear spring
//!    the DEs feel (α·Ks, see `sheared_link_stores_the_work_done_on_it`);
//! 4. bad concrete parameters are refused with an error naming the field and the material id.
//!
//! Material constants are those of an ordinary concrete, in order of magnitude: E = 30 GPa,
//! ν = 0.2, ρ = 2400 kg/m³, T = 3 MPa, C0 = 10 MPa, Φi = Φc = 0.5 rad, ζ = 1; the micro–macro
//! coefficients α = 3, β = γ = 1 are placeholders (not calibrated on a packing).

use crate::common::{concrete, impact_scene, lcg, steel, R0};
use fracas::laws::concrete::ConcreteMat;
use fracas::laws::concrete::Rupture;
use fracas::laws::Material;
use fracas::scene::Scene;
use fracas::state::kinematics::DOF_ALL;
use fracas::state::spheres::Wall;
use fracas::{Energy, FracasError, SimOptions, Simulation};
use std::f64::consts::PI;
use std::time::Instant;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm2(a: V3) -> f64 {
    a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
}
fn norm(a: V3) -> f64 {
    norm2(a).sqrt()
}

// ---------------------------------------------------------------------------------------------
// 1. One link, pulled to rupture, then pushed back into contact and sheared
// ---------------------------------------------------------------------------------------------

const R: f64 = 0.01;

/// Two DEs of radius R at D_init = 2R·1.01 along x (linked: γ_int = 1.1, not touching), both
/// fully blocked: DE 0 fixed, DE 1 moved by its imposed velocity. A blocked DE keeps its
/// velocity and still receives its force in `sim.de().force`.
fn pair() -> (Scene, ConcreteMat, f64) {
    let mat = concrete(1.1);
    let d_init = 2.0 * R * 1.01;
    let mut sc = Scene::default();
    let m = sc.add_material(mat.clone());
    sc.add_sphere(0, [0.0; 3], R, m);
    sc.add_sphere(1, [d_init, 0.0, 0.0], R, m);
    sc.spheres.blocked = vec![DOF_ALL; 2];
    (sc, mat, d_init)
}

/// Centre distance and unit normal 0 → 1, computed as the contact law does
/// (src/simulation.rs, `sphere_contacts`) so that both see the same bits.
fn geometry(sim: &Simulation) -> (f64, V3) {
    let d = sub(sim.de().spheres.pos[1], sim.de().spheres.pos[0]);
    let dist = norm2(d).sqrt();
    (dist, [d[0] / dist, d[1] / dist, d[2] / dist])
}

/// What changing the imposed velocity of a blocked DE between two steps does to the energy
/// balance. `vel` is the velocity of the half step before (src/scene/mod.rs), and the
/// kinetic energy counts blocked DEs too, so setting v_old → v_new moves the invariant by
/// ½·m·(|v_new|² − |v_old|²) (a work of the support the tracker cannot see). The next back
/// half of the imposed work is ½·F·v_new·dt while the positions came by v_old·dt: for the
/// normal force, a function of the positions, that is another ½·(F·n)(n·(v_new − v_old))·dt.
/// (The shear increment takes the same v_new·dt as the imposed work, so its part is consistent.)
#[derive(Default)]
struct Switches {
    total: f64,
    pending: Option<V3>,
}

impl Switches {
    fn impose(&mut self, sim: &mut Simulation, row: usize, v: V3) {
        let (old, m) = (sim.de().spheres.vel[row], sim.de().spheres.mass[row]);
        self.total += 0.5 * m * (norm2(v) - norm2(old));
        self.pending = Some(sub(v, old));
        sim.de_mut().spheres.vel[row] = v;
    }
    /// After a step whose forces were evaluated with the normal `n`.
    fn stepped(&mut self, sim: &Simulation, row: usize, n: V3) {
        if let Some(dv) = self.pending.take() {
            let f = sim.de().force[row];
            let fn_ = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
            self.total += 0.5 * fn_ * (dv[0] * n[0] + dv[1] * n[1] + dv[2] * n[2]) * sim.dt();
        }
    }
}

/// Pulls the pair at v·dt per step along the link: the force on the fixed DE against the
/// law, rupture, dissipated energy; then pushes it back (contact after rupture) and shears it.
///
/// Force samples: `sim.de().force` after a step is the force at the positions before it, so each
/// sample pairs the distance D read before `step()` with the force read after.
///
/// Tolerances. Along the pull the library evaluates Fn = Kn·(D0 − D) or (Kn/ζ)·(D − Dmax)
/// from the same D, so the samples sit on the envelope to the round-off of Kn·(D0 − D)
/// (ε·Kn·D ≈ 5e-9 N against S_int·T ≈ 940 N). The link breaks at the first sample D_r ≥ Dmax;
/// the energy it dissipates is the area under the law up to the sample before, D_p, plus what
/// it stored there, i.e. the whole area minus the triangle ½·(Kn/ζ)·(Dmax − D_p)² it never
/// crossed, with Dmax − D_p < v·dt: fracture/area − 1 ∈ (−(Kn/ζ)(v·dt)²/(2·area), 0].
#[test]
fn single_link_follows_the_law_breaks_at_dmax_then_becomes_a_frictional_contact() {
    let t0 = Instant::now();
    let (mut sc, mat, d_init) = pair();
    // velocities are switched from outside during the run (`Switches` books that energy
    // itself), which the energy guard would take for energy created
    sc.settings.guards.energy = f64::INFINITY;
    let dt = 1e-6;
    let s_int = PI * R.powi(2);
    let (kn, _) = mat.stiffness(s_int, d_init);
    let tension = s_int * mat.tensile_strength;
    let zeta = mat.softening;
    let d_peak = d_init + tension / kn;
    let dmax = d_init + (1.0 + zeta) * tension / kn;
    // micro–macro: Kn = E·S/D·(1 + α)/(β(1 + ν) + γ(1 − αν)) = E·S/D·4/1.6
    assert!((kn - 30e9 * s_int / d_init * 2.5).abs() < 1e-12 * kn);
    // about 2000 steps to Dmax, not a whole number of them
    let v = (dmax - d_init) / (2000.3 * dt);
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt: Some(dt),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        sim.de().links().len(),
        1,
        "linked at D_init = 1.01·(Ra + Rb) with γ_int = 1.1"
    );
    assert_eq!(sim.de().links().params(0).kn, kn);
    assert_eq!(sim.de().links().params(0).d_init, d_init);
    sim.de_mut().spheres.vel[1] = [v, 0.0, 0.0];

    // ---- pull to rupture ----
    let mut samples: Vec<(f64, f64)> = Vec::new(); // (D, tension force on the fixed DE)
    let mut rupture: Option<(usize, f64)> = None;
    let mut elastic_before = 0.0;
    let mut energy_before = Energy::default();
    for k in 0..3000 {
        let (d, _) = geometry(&sim);
        let before = sim.energy();
        sim.step().unwrap();
        let f = sim.de().force[0];
        assert_eq!([f[1], f[2]], [0.0, 0.0], "force along the link");
        assert_eq!(sim.de().force[1], [-f[0], 0.0, 0.0], "equal and opposite");
        if !sim.de().links().cracks.is_empty() {
            rupture = Some((k, d));
            energy_before = before;
            assert_eq!(f[0], 0.0, "a link that breaks carries no force");
            break;
        }
        samples.push((d, f[0]));
        elastic_before = sim.energy().elastic;
        // the law: tension = min(Kn·(D − D_init), (Kn/ζ)·(Dmax − D)) while loading
        let env = (kn * (d - d_init)).min(kn / zeta * (dmax - d));
        assert!(
            (f[0] - env).abs() < 1e-11 * tension,
            "D − D_init = {:e}: {} vs law {}",
            d - d_init,
            f[0],
            env
        );
        assert!(d < dmax);
    }
    let (k_r, d_r) = rupture.expect("the link broke");
    let (d_p, f_p) = *samples.last().unwrap();
    assert!(
        d_p < dmax && d_r >= dmax && d_r - d_p <= v * dt * (1.0 + 1e-6),
        "breaks at the first sample past Dmax"
    );
    assert!(
        (elastic_before - 0.5 * f_p * f_p / kn).abs() < 1e-12 * elastic_before,
        "stored ½Fn²/Kn"
    );
    // peak: the largest sample is within one step of the law's peak S_int·T
    let f_max = samples.iter().map(|s| s.1).fold(0.0, f64::max);
    assert!(
        f_max <= tension * (1.0 + 1e-12) && f_max >= tension - kn * v * dt,
        "peak {f_max} vs S_int·T {tension}"
    );
    // slopes by least squares on each branch, away from the kink
    let fit = |pts: &[(f64, f64)]| {
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
        sxy / sxx
    };
    let elastic: Vec<_> = samples
        .iter()
        .copied()
        .filter(|s| s.0 < d_peak - v * dt)
        .collect();
    let soft: Vec<_> = samples
        .iter()
        .copied()
        .filter(|s| s.0 > d_peak + v * dt)
        .collect();
    let (k_el, k_soft) = (fit(&elastic), fit(&soft));
    assert!(elastic.len() > 900 && soft.len() > 900);
    assert!(
        (k_el / kn - 1.0).abs() < 1e-9,
        "elastic slope {k_el:e} vs Kn {kn:e}"
    );
    assert!(
        (k_soft / (-kn / zeta) - 1.0).abs() < 1e-9,
        "softening slope {k_soft:e} vs −Kn/ζ {:e}",
        -kn / zeta
    );
    // rupture: logged once, in tension, both DEs fully damaged
    let cracks = sim.de().links().cracks.to_vec();
    assert_eq!(cracks.len(), 1);
    assert_eq!(cracks[0].mode, Rupture::Tension);
    assert_eq!(cracks[0].ids, [0, 1]);
    assert_eq!(cracks[0].step, k_r as u64);
    assert_eq!(sim.de().damage(), vec![1.0, 1.0]);
    assert!(sim.de().links().state(0).broken && sim.de().links().intact == 0);
    // dissipated energy = area under the law less the uncrossed triangle beyond D_p
    let e = sim.energy();
    let area = 0.5 * tension * (dmax - d_init);
    let expected = area - 0.5 * kn / zeta * (dmax - d_p).powi(2);
    let bound = 0.5 * kn / zeta * (v * dt).powi(2) / area;
    assert!(bound < 1e-6);
    assert!(
        (e.fracture - expected).abs() < 1e-9 * area,
        "fracture {:e} J vs {expected:e} J",
        e.fracture
    );
    assert!(
        e.fracture <= area && e.fracture / area - 1.0 > -bound,
        "fracture {:e} J vs area {area:e} J",
        e.fracture
    );
    assert_eq!((e.elastic, e.friction), (0.0, 0.0));
    assert!(energy_before.fracture > 0.0 && e.fracture > energy_before.fracture);
    // energy balance: the imposed work's trapezoidal rule is exact on each linear branch; what
    // is left comes from the step across the peak (≤ (Kn + Kn/ζ)·(v·dt)²/8) and the rupture step
    // (½·|F_p|·(D_r − D_p) ≤ ½·(Kn/ζ)·(v·dt)²)
    let resid = e.invariant() - e.initial;
    let resid_bound = (0.125 * (kn + kn / zeta) + 0.5 * kn / zeta) * (v * dt).powi(2);
    println!(
        "pull: Kn {kn:.6e} N/m, S_int·T {tension:.6e} N, v·dt {:.3e} m, {} samples; peak {f_max:.9e} N; slopes {k_el:.9e}, {k_soft:.9e} N/m (rel {:+.2e}, {:+.2e}); rupture at step {k_r}, D_r − Dmax {:.3e} m; fracture {:.9e} J vs area {area:.9e} J (rel {:+.3e}; predicted {:+.3e}); imposed work {:.9e} J; invariant − initial {resid:.3e} J (bound {resid_bound:.3e})",
        v * dt,
        samples.len(),
        k_el / kn - 1.0,
        k_soft / (-kn / zeta) - 1.0,
        d_r - dmax,
        e.fracture,
        e.fracture / area - 1.0,
        expected / area - 1.0,
        e.imposed_work
    );
    assert!(
        resid.abs() <= resid_bound,
        "balance residual {resid:e} J (bound {resid_bound:e})"
    );

    // ---- push back: no force until D < Ra + Rb, then the post-rupture contact ----
    let rs = R + R;
    let (kn_c, ks_c, tan_c) = fracas::laws::pair_contact(
        &Material::Concrete(mat.clone()),
        R,
        &Material::Concrete(mat.clone()),
        R,
    );
    let (kn_mm, ks_mm) = mat.stiffness(PI * R.powi(2), rs);
    assert_eq!(
        (kn_c, ks_c, tan_c),
        (kn_mm, ks_mm, mat.residual_friction_angle.tan())
    );
    let v_fast = 1e-7 / dt;
    let v_slow = 1e-9 / dt;
    let un0 = 2e-7; // contact overlap to reach: Fn ≈ 240 N
    let mut switches = Switches::default();
    switches.impose(&mut sim, 1, [-v_fast, 0.0, 0.0]);
    let mut free = 0;
    let mut in_contact = 0;
    let mut fn_max = 0.0;
    loop {
        let (d, n) = geometry(&sim);
        if d < rs + 3e-7 && sim.de().spheres.vel[1][0] != -v_slow {
            switches.impose(&mut sim, 1, [-v_slow, 0.0, 0.0]);
        }
        if rs - d >= un0 {
            break;
        }
        sim.step().unwrap();
        switches.stepped(&sim, 1, n);
        let f = sim.de().force[0];
        if d > rs {
            assert_eq!(f, [0.0; 3], "broken, apart by {:e} m: no force", d - rs);
            assert_eq!(sim.de().contact_count(), (0, 0));
            free += 1;
        } else {
            let fn_expected = kn_c * (rs - d);
            assert!(
                (f[0] + fn_expected).abs() < 1e-12 * fn_expected.max(1.0),
                "contact {:e}: {} vs {}",
                rs - d,
                -f[0],
                fn_expected
            );
            assert_eq!([f[1], f[2]], [0.0, 0.0]);
            assert_eq!(sim.de().contact_count(), (1, 0));
            in_contact += 1;
            fn_max = -f[0];
        }
        assert!(free + in_contact < 10_000);
    }
    assert!(
        free > 1000 && in_contact > 100,
        "{free} free, {in_contact} contact samples"
    );
    assert_eq!(sim.de().links().cracks.len(), 1, "crack logged once");
    assert_eq!(sim.de().links().state(0).broken, true);

    // ---- shear: |Fs| grows by Ks·α·vt·dt per step up to the cap tan Φc·Fn, then slides ----
    let vt = 1e-9 / dt;
    let e = sim.energy();
    let resid_pushed = e.invariant() - e.initial - switches.total;
    let before_shear = switches.total;
    switches.impose(&mut sim, 1, [0.0, vt, 0.0]);
    let (d, _) = geometry(&sim);
    let un = rs - d;
    let alpha = rs / (rs - un);
    let cap0 = tan_c * kn_c * un;
    let k_pred = cap0 / (ks_c * alpha * vt * dt);
    let mut k_cap = None;
    let mut fs_first = 0.0;
    let mut friction_prev = sim.energy().friction;
    let mut max_cap_err: f64 = 0.0;
    let mut max_slip_err: f64 = 0.0;
    let mut cap_prev = cap0;
    for k in 0..1000 {
        let (d, n) = geometry(&sim);
        let un = rs - d;
        sim.step().unwrap();
        switches.stepped(&sim, 1, n);
        let fnv = [n[0] * kn_c * un, n[1] * kn_c * un, n[2] * kn_c * un];
        let f = sim.de().force[0];
        let fs = norm([-f[0] - fnv[0], -f[1] - fnv[1], -f[2] - fnv[2]]);
        let cap = tan_c * kn_c * un;
        let friction = sim.energy().friction;
        assert!(
            fs <= cap * (1.0 + 1e-12),
            "step {k}: |Fs| {fs} above the cap {cap}"
        );
        if k == 0 {
            fs_first = fs;
        }
        match k_cap {
            None if fs >= cap * (1.0 - 1e-12) => k_cap = Some(k),
            None => assert_eq!(friction, friction_prev, "no slip below the cap"),
            Some(_) => {
                max_cap_err = max_cap_err.max((fs / cap - 1.0).abs());
                // the trial force exceeds the new cap by Ks·α·vt·dt plus the cap's own decrease
                // (un shrinks by y·vt·dt/D per step): the slip dissipates that excess times
                // cap/(α·Ks), the shear spring the DEs feel being α·Ks
                let alpha_k = rs / (rs - un);
                let excess = ks_c * alpha_k * vt * dt + (cap_prev - cap);
                let slip = (friction - friction_prev) / (excess * cap / (alpha_k * ks_c)) - 1.0;
                max_slip_err = max_slip_err.max(slip.abs());
            }
        }
        friction_prev = friction;
        cap_prev = cap;
    }
    let k_cap = k_cap.expect("reached the Coulomb cap");
    let e = sim.energy();
    // the balance, less the velocity switches' (`Switches`): the pull and the push leave
    // |resid_pushed| ≤ resid_bound + the step closing the contact (≤ ⅛·Kn_c·(v_slow·dt)² < the
    // ½·Kn_c·(v_slow·dt)² allowed). Shearing adds (α − 1)·(½·cap²/Ks + friction/α) with
    // YADE's bookkeeping, which counts the shear spring and its slip in the α-scaled
    // displacement (tests/analytic_contact.rs), and 0 with a work-consistent one; the step
    // onto the cap (a kink of the shear law) adds at most ⅛·Ks·(vt·dt)² to the trapezoidal
    // rule. Bound: (α − 1)·(½·cap²/Ks + friction) + ½·Ks·(vt·dt)².
    let jump = switches.total - before_shear;
    let resid_end = e.invariant() - e.initial - switches.total;
    let extra = resid_end - resid_pushed;
    let e_shear = 0.5 * cap_prev * cap_prev / ks_c;
    assert!(
        resid_pushed.abs() <= resid_bound + 0.5 * kn_c * (v_slow * dt).powi(2),
        "residual {resid_pushed:e} J after the push"
    );
    let extra_bound = (alpha - 1.0) * (e_shear + e.friction) + 0.5 * ks_c * (vt * dt).powi(2);
    assert!(
        extra.abs() <= extra_bound,
        "residual {extra:e} J beyond the switch's {jump:e} J (bound {extra_bound:e})"
    );
    println!(
        "contact: Kn_c {kn_c:.6e} N/m, {free} free samples, {in_contact} in contact up to Fn {fn_max:.4e} N; shear: first |Fs| {fs_first:.6e} N vs Ks·α·vt·dt {:.6e} N, cap {cap0:.6e} N reached at step {k_cap} (predicted {k_pred:.2}), then |Fs|/(tanΦc·Fn) − 1 ≤ {max_cap_err:.2e}, slip dissipation per step vs (Ks·α·vt·dt + Δcap)·cap/(α·Ks) − 1 ≤ {max_slip_err:.2e}; friction {:.6e} J; residual after the push {resid_pushed:.3e} J (velocity switches {before_shear:.4e} J), shear switch {jump:.4e} J, then {extra:.3e} J vs (α − 1)·(½cap²/Ks + friction/α) {:.3e} J (α − 1 = {:.3e}); balance error {:.3e}; {:.2} s",
        ks_c * alpha * vt * dt,
        e.friction,
        (alpha - 1.0) * (e_shear + e.friction / alpha),
        alpha - 1.0,
        e.balance_error(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        (fs_first / (ks_c * alpha * vt * dt) - 1.0).abs() < 1e-9,
        "first shear increment"
    );
    assert!(
        (k_cap as f64 - k_pred).abs() <= 1.0,
        "cap reached at step {k_cap}, predicted {k_pred}"
    );
    assert!(
        max_cap_err < 1e-12,
        "sliding |Fs| off tan Φc·Fn by {max_cap_err:e}"
    );
    // what is left: the shear force turns with the normal (θ = vt·dt/D ≈ 5e-8 per step) and
    // the increment is not exactly along it (n_y = y/D ≤ 5e-5), both far below 1e-6
    assert!(
        max_slip_err < 1e-6,
        "slip dissipation off by {max_slip_err:e}"
    );
    assert!(e.friction > 0.0);
}

/// A link sheared elastically by a translation of one DE stores the work done on it.
///
/// DEs of radius R at D_init = 2.2·R (γ_int = 1.2), both fully blocked; DE 1 moves along y at
/// 1e-9 m per step to y = 3e-6 m, a third of the way to the Mohr–Coulomb cap S_int·C0 (no
/// sliding). YADE's shear kinematics (`shear_trial`, avoidGranularRatcheting) increments the
/// shear force by Ks·α·Δy with α = (Ra + Rb)/D, so the force the DEs feel is |Fs| = α·Ks·y
/// (checked), the work the support does is W = ½·α·Ks·y², and a spring that stores the work
/// done on it holds ½·|Fs|²/(α·Ks) = W. The imposed work's trapezoidal rule is exact on a linear
/// spring; the normal turns by y/D ≤ 1.4e-4 and D (hence α) changes by y²/(2D²) ≤ 1e-8, so
/// the balance must hold to 1e-6 of W.
#[test]
fn sheared_link_stores_the_work_done_on_it() {
    let mat = concrete(1.2);
    let d_init = 2.2 * R;
    let mut sc = Scene::default();
    let m = sc.add_material(mat.clone());
    sc.add_sphere(0, [0.0; 3], R, m);
    sc.add_sphere(1, [d_init, 0.0, 0.0], R, m);
    sc.spheres.blocked = vec![DOF_ALL; 2];
    let dt = 1e-6;
    let vt = 1e-9 / dt;
    sc.spheres.vel[1] = [0.0, vt, 0.0];
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt: Some(dt),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(sim.de().links().len(), 1);
    let p = sim.de().links().params(0);
    let alpha = 2.0 * R / d_init;
    let (mut y_last, mut fs_last) = (0.0, 0.0);
    let (mut y_mid, mut fs_mid) = (0.0, 0.0);
    for k in 0..3000 {
        let (_, n) = geometry(&sim);
        y_last = sim.de().spheres.pos[1][1];
        sim.step().unwrap();
        let f = sim.de().force[0];
        let fnorm = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
        fs_last = norm([
            f[0] - fnorm * n[0],
            f[1] - fnorm * n[1],
            f[2] - fnorm * n[2],
        ]);
        if k == 999 {
            (y_mid, fs_mid) = (y_last, fs_last);
        }
    }
    let e = sim.energy();
    assert!(
        sim.de().links().cracks.is_empty()
            && e.friction == 0.0
            && !sim.de().links().state(0).sliding
    );
    assert!(fs_last < 0.5 * p.cohesion);
    // (slope between two samples: the first evaluation already adds Ks·α·vt·dt, the shear
    // being measured from x₋₁ as the velocity is the one of the half step before t = 0)
    let k_felt = (fs_last - fs_mid) / (y_last - y_mid);
    let w = e.imposed_work;
    println!(
        "sheared link: y {y_last:.4e} m, |Fs| {fs_last:.6e} N, |Fs|/y {k_felt:.6e} N/m vs α·Ks {:.6e} N/m (Ks {:.6e}); imposed work {w:.6e} J vs ½α·Ks·(y + vt·dt)² {:.6e} J; elastic {:.6e} J = {:.6} W (α = {alpha:.6}); balance error {:.3e}",
        alpha * p.ks,
        p.ks,
        0.5 * alpha * p.ks * (y_last + vt * dt).powi(2),
        e.elastic,
        e.elastic / w,
        e.balance_error()
    );
    assert!(
        (k_felt / (alpha * p.ks) - 1.0).abs() < 1e-6,
        "shear stiffness felt {k_felt:e} vs α·Ks"
    );
    let y_ref = y_last + vt * dt;
    assert!(
        (w / (0.5 * alpha * p.ks * y_ref * y_ref) - 1.0).abs() < 1e-6,
        "work {w:e}"
    );
    assert!(
        (e.elastic - w).abs() < 1e-6 * w,
        "stored {:e} J vs work done {w:e} J",
        e.elastic
    );
    assert!(
        e.balance_error() < 1e-6,
        "balance error {:e}",
        e.balance_error()
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Bonded but broken at step 0 = never bonded
// ---------------------------------------------------------------------------------------------

/// 7×7×7 concrete DEs (radii 0.97–0.99·R0) on a cubic lattice of spacing 2·R0 jittered by
/// ±0.005·R0 (centres ≥ 1.983·R0 apart: no pair starts in contact; every lattice neighbour
/// is within γ_int·(Ra + Rb) = 1.2·(Ra + Rb) ≥ 2.33·R0, so each DE has 3 to 6 links), falling
/// at 2 m/s with gravity onto a steel floor that already touches about half of the bottom
/// layer; every 5th DE is thrown at up to 10 m/s per component and spun at up to 300 rad/s,
/// so that within 500 steps it hits its neighbours (gaps ≤ 0.07·R0).
fn small_block() -> Scene {
    let r0 = 0.005;
    let mut sc = Scene::default();
    let m = sc.add_material(concrete(1.2));
    let floor = sc.add_material(steel());
    let mut seed = 77u64;
    let mut id = 0;
    for i in 0..7 {
        for j in 0..7 {
            for k in 0..7 {
                let mut p = [i as f64, j as f64, k as f64].map(|c| c * 2.0 * r0);
                for c in &mut p {
                    *c += 0.005 * r0 * (2.0 * lcg(&mut seed) - 1.0);
                }
                let r = r0 * (0.97 + 0.02 * lcg(&mut seed));
                let row = sc.add_sphere(id, p, r, m);
                sc.spheres.vel[row] = [0.0, 0.0, -2.0];
                if id % 5 == 0 {
                    sc.spheres.vel[row] = [0.0; 3].map(|_| 10.0 * (2.0 * lcg(&mut seed) - 1.0));
                    sc.spheres.ang_vel[row] =
                        [0.0; 3].map(|_| 300.0 * (2.0 * lcg(&mut seed) - 1.0));
                }
                id += 1;
            }
        }
    }
    sc.walls.push(Wall {
        id: 10_000,
        axis: 2,
        sense: 1,
        position: -0.985 * r0,
        velocity: 0.0,
        material: floor,
    });
    sc.settings.gravity = [0.0, 0.0, -9.81];
    sc
}

fn energy_bits(e: &Energy) -> [u64; 10] {
    [
        e.kinetic_trans,
        e.kinetic_rot,
        e.elastic,
        e.friction,
        e.fracture,
        e.damping,
        e.gravity_work,
        e.imposed_work,
        e.initial,
        e.invariant(),
    ]
    .map(f64::to_bits)
}

#[test]
fn links_broken_before_the_first_step_run_bit_identical_to_no_links() {
    let t0 = Instant::now();
    let probe = Simulation::new(small_block(), SimOptions::default()).unwrap();
    let dt = probe.dt(); // 0.5·dt_crit with the links, the stiffer of the two scenes
    let nlinks = probe.de().links().len();
    assert!(
        probe.de().links().initial.iter().all(|&n| n >= 3),
        "every DE is bonded"
    );
    drop(probe);
    let opts = |create_links| SimOptions {
        dt: Some(dt),
        create_links,
        ..Default::default()
    };
    let mut a = Simulation::new(small_block(), opts(false)).unwrap();
    let mut b = Simulation::new(small_block(), opts(true)).unwrap();
    let mut c = Simulation::new(small_block(), opts(true)).unwrap();
    assert!(a.de().links().is_empty());
    let all: Vec<usize> = (0..b.de().links().len()).collect();
    assert_eq!(b.break_links(&all).unwrap(), nlinks);
    assert!(b.de().damage().iter().all(|&d| d == 1.0) && b.de().links().intact == 0);
    let mut max_contacts = (0, 0);
    let mut contact_steps = (0, 0);
    for k in 1..=500 {
        a.step().unwrap();
        b.step().unwrap();
        c.step().unwrap();
        assert_eq!(a.de().contact_count(), b.de().contact_count(), "step {k}");
        let (cs, cw) = a.de().contact_count();
        max_contacts = (max_contacts.0.max(cs), max_contacts.1.max(cw));
        contact_steps = (contact_steps.0 + cs, contact_steps.1 + cw);
        if k % 100 == 0 || k == 1 {
            for i in 0..a.de().spheres.len() {
                for (what, x, y) in [
                    ("pos", a.de().spheres.pos[i], b.de().spheres.pos[i]),
                    ("vel", a.de().spheres.vel[i], b.de().spheres.vel[i]),
                    (
                        "ang_vel",
                        a.de().spheres.ang_vel[i],
                        b.de().spheres.ang_vel[i],
                    ),
                ] {
                    assert_eq!(
                        x.map(f64::to_bits),
                        y.map(f64::to_bits),
                        "step {k}, DE {i}: {what} {x:?} vs {y:?}"
                    );
                }
            }
            assert_eq!(
                energy_bits(&a.energy()),
                energy_bits(&b.energy()),
                "step {k}: {:?} vs {:?}",
                a.energy(),
                b.energy()
            );
        }
    }
    let (ea, ec) = (a.energy(), c.energy());
    assert!(b.de().links().cracks.is_empty() && ea.fracture == 0.0);
    // not vacuous: the same block with its links intact moves differently
    let moved: f64 = (0..a.de().spheres.len())
        .map(|i| norm(sub(a.de().spheres.pos[i], c.de().spheres.pos[i])))
        .fold(0.0, f64::max);
    println!(
        "broken-at-0: {} DEs, {nlinks} links, dt {dt:.4e} s, 500 steps, up to {:?} contacts (sphere, wall), {:?} contact-steps; energies bit-identical: kinetic {:.6e} J, elastic {:.6e} J, friction {:.6e} J, gravity work {:.6e} J; intact links instead: max |Δx| {moved:.3e} m, elastic {:.6e} J, {} links broke; {:.2} s",
        a.de().spheres.len(),
        max_contacts,
        contact_steps,
        ea.kinetic_trans + ea.kinetic_rot,
        ea.elastic,
        ea.friction,
        ea.gravity_work,
        ec.elastic,
        c.de().links().cracks.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        moved > 1e-6,
        "intact links change the motion (max |Δx| {moved:e} m)"
    );
    assert!(
        contact_steps.0 > 1000 && contact_steps.1 > 1000,
        "contact-steps {contact_steps:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// 3. Projectile impact
// ---------------------------------------------------------------------------------------------

/// A cube of 4·10³ = 4000 concrete DEs on an FCC lattice of nearest-neighbour distance
/// s = 2.42·R0, radii uniform in (1 ± spread)·R0 (the tests: ±20 %), jittered by ±0.005·R0
/// per component (centres stay ≥ 2.403·R0 > 2·r_max apart: nothing overlaps, so no pair starts
/// in contact and a link that breaks leaves a gap). γ_int = 1.3 links the nearest neighbours
/// whose radii add up to ≥ (s + jitter)/1.3 ≈ 1.87·R0 (about 80 % of them at ±20 %). Above the centre of the top face, a
/// steel sphere of radius 3·R0, 0.5·R0 away, at 200 m/s downwards. No gravity, damping, walls.
/// Σ m·v, compensated (Neumaier) so that the sum adds no round-off of its own.
fn momentum(sim: &Simulation) -> V3 {
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let (mut s, mut comp) = (0.0f64, 0.0f64);
        for (v, m) in sim.de().spheres.vel.iter().zip(&sim.de().spheres.mass) {
            let x = m * v[c];
            let t = s + x;
            comp += if s.abs() >= x.abs() {
                (s - t) + x
            } else {
                (x - t) + s
            };
            s = t;
        }
        *o = s + comp;
    }
    out
}

struct Impact {
    /// Depth of the projectile's lowest point below the block's top face at the end [m].
    depth: f64,
    steps: u64,
    max_balance: f64,
    max_momentum: f64,
    log: String,
}

fn impact(dt_safety: f64, max_steps: u64) -> (Simulation, usize, Impact) {
    let (sc, proj) = impact_scene(200.0, 0.2);
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(dt_safety),
            ..Default::default()
        },
    )
    .unwrap();
    let p0 = momentum(&sim);
    let p0n = norm(p0);
    let z0 = sim.de().spheres.pos[proj][2];
    let mut out = Impact {
        depth: 0.0,
        steps: 0,
        max_balance: 0.0,
        max_momentum: 0.0,
        log: String::new(),
    };
    let mut every = 0;
    while out.steps < max_steps {
        sim.step().unwrap(); // an Err would be a non-finite value (FracasError::Numeric)
        out.steps += 1;
        out.max_momentum = out.max_momentum.max(norm(sub(momentum(&sim), p0)) / p0n);
        let e = sim.energy();
        out.max_balance = out.max_balance.max(e.balance_error());
        let vz = sim.de().spheres.vel[proj][2];
        every += 1;
        if every == 500 || vz >= 0.0 {
            every = 0;
            out.log += &format!(
                "  step {:>5} (t {:.3e} s): projectile vz {vz:+.2} m/s, z {:.4} m; kinetic {:.2} J, elastic {:.3} J, friction {:.3} J, fracture {:.4} J; {} links broken; balance error {:.3e}\n",
                out.steps,
                sim.time(),
                sim.de().spheres.pos[proj][2],
                e.kinetic_trans + e.kinetic_rot,
                e.elastic,
                e.friction,
                e.fracture,
                sim.de().links().cracks.len(),
                e.balance_error()
            );
        }
        if vz >= 0.0 {
            break; // stopped or rebounding
        }
    }
    // the projectile started 0.5·R0 above the top face
    out.depth = z0 - sim.de().spheres.pos[proj][2] - 0.5 * R0;
    (sim, proj, out)
}

fn report_impact(sim: &Simulation, proj: usize, out: &Impact, secs: f64, dt_crit_free: f64) {
    let n = sim.de().spheres.len() - 1;
    let links = sim.de().links();
    let broken = links.len() - links.intact;
    let mut hist = [0usize; 6];
    for &d in &sim.de().damage()[..n] {
        let b = if d == 0.0 {
            0
        } else if d == 1.0 {
            5
        } else {
            1 + ((d * 4.0).ceil() as usize - 1).min(3)
        };
        hist[b] += 1;
    }
    let shear = sim
        .de()
        .links()
        .cracks
        .iter()
        .filter(|c| c.mode == Rupture::Shear)
        .count();
    let e = sim.energy();
    println!(
        "impact: {n} DEs + projectile, {} links (coordination {:.2}), dt {:.4e} s = {:.2}·dt_crit {:.4e} s (without links {dt_crit_free:.4e} s, ratio {:.3}), {} steps in {secs:.2} s\n{}  projectile vz {:+.3} m/s, {:.1} mm into the block; {broken} links broken ({shear} in shear mode), first at step {}, {} cracks logged, damage histogram [0, (0,.25], (.25,.5], (.5,.75], (.75,1), 1] = {hist:?}\n  max |ΔP|/|P0| {:.3e}, max balance error {:.3e}, invariant − initial {:+.3} J; final kinetic {:.3} J, elastic {:.3} J, friction {:.3} J, fracture {:.4} J, initial {:.3} J",
        links.len(),
        2.0 * links.len() as f64 / n as f64,
        sim.dt(),
        sim.dt() / sim.dt_crit(),
        sim.dt_crit(),
        sim.dt_crit() / dt_crit_free,
        out.steps,
        out.log,
        sim.de().spheres.vel[proj][2],
        1e3 * out.depth,
        sim.de().links().cracks.first().map_or(0, |c| c.step),
        sim.de().links().cracks.len(),
        out.max_momentum,
        out.max_balance,
        e.invariant() - e.initial,
        e.kinetic_trans + e.kinetic_rot,
        e.elastic,
        e.friction,
        e.fracture,
        e.initial
    );
}

/// Momentum: every pair force is added to one DE and subtracted from the other, and a DE's
/// velocity changes by dt·F/m, so Σ m·v changes only by round-off: about ε·|p| per DE and step,
/// a random walk of ~ε·√(N·steps)·|p_DE| + ε·√steps·|p_projectile| ≈ 1e-14 of the projectile's
/// momentum here; 1e-12 leaves a margin of ~100.
#[test]
fn projectile_impact_breaks_links_and_conserves_momentum() {
    let t0 = Instant::now();
    let (sc, _) = impact_scene(200.0, 0.2);
    let unbonded = Simulation::new(
        sc,
        SimOptions {
            create_links: false,
            ..Default::default()
        },
    )
    .unwrap();
    let dt_crit_free = unbonded.dt_crit();
    drop(unbonded);
    let (sim, proj, out) = impact(0.5, 4000);
    report_impact(&sim, proj, &out, t0.elapsed().as_secs_f64(), dt_crit_free);
    assert!(
        sim.dt_crit() < dt_crit_free,
        "the links stiffen the scene: dt_crit must include them"
    );
    let links = sim.de().links();
    let broken = links.len() - links.intact;
    assert!(
        links.len() > 4 * (sim.de().spheres.len() - 1),
        "coordination above 8"
    );
    assert!(broken > 100, "links broke: {broken}");
    assert_eq!(
        sim.de().links().cracks.len(),
        broken,
        "every rupture logged once"
    );
    // nothing breaks before the projectile arrives (0.5·R0 at 200 m/s)
    let arrival = (0.5 * R0 / (200.0 * sim.dt())).floor() as u64;
    assert!(
        sim.de().links().cracks[0].step >= arrival,
        "first rupture at step {} before contact at {arrival}",
        sim.de().links().cracks[0].step
    );
    let e = sim.energy();
    assert!(e.fracture > 0.0 && e.friction > 0.0);
    assert!(
        sim.de().spheres.vel[proj][2] > -200.0 * 0.5,
        "the block slowed the projectile"
    );
    assert!(
        out.depth > 3.0 * R0,
        "the projectile went in: {:e} m",
        out.depth
    );
    assert!(
        out.max_momentum < 1e-12,
        "momentum drift {:e}",
        out.max_momentum
    );
}

/// The energy balance of the same impact, fracture and friction included, at dt = 0.5·dt_crit.
/// Measured over the first 1.5e-4 s (`impact_energy_balance_diagnostics`), invariant − initial
/// against 2205 J of impact energy:
/// - as is: −35, −28, −30 J at dt_safety 0.5, 0.2, 0.1 (max balance error 1.6e-2, 1.4e-2,
///   1.5e-2): not a time-step error; with equal radii −67, −65 J at 0.5, 0.1 (3.2e-2);
/// - the same block without links: +49 J at 0.5 (contacts opening and closing, O(dt²);
///   2.3e-2), +1.2 J at 0.2 (1.4e-3);
/// - link energy with α·Ks (/work/concrete_fix_2.patch): +13, +20, +23 J (9.6e-3, 1.2e-2,
///   1.2e-2): the rest is the same bookkeeping in the post-rupture contacts, α > 1;
/// - and contact energy with α·ks too (/work/concrete_fix_3.patch): −5.7, +1.7, +5.6 J (2.9e-3,
///   3.8e-3, 4.3e-3); with equal radii −2.5, +0.4 J (1.2e-3, 1.1e-3). What stays with ±20 %
///   radii is YADE's shear kinematics itself: it turns a sphere's spin into shear with its
///   radius Ri as lever arm while the force works with Ri − u_N/2, which α corrects only for
///   equal radii.
#[test]
fn projectile_impact_energy_balance() {
    let t0 = Instant::now();
    let (sim, proj, out) = impact(0.5, 4000);
    report_impact(&sim, proj, &out, t0.elapsed().as_secs_f64(), f64::NAN);
    assert!(
        out.max_balance < 1e-2,
        "energy balance error {:e}",
        out.max_balance
    );
}

// ---------------------------------------------------------------------------------------------
// 4. Bad concrete input
// ---------------------------------------------------------------------------------------------

/// A FrictMat (material 0) and a concrete (material 1) with one DE each.
fn two_materials(edit: impl FnOnce(&mut ConcreteMat)) -> Scene {
    let mut sc = Scene::default();
    let f = sc.add_material(steel());
    let mut c = concrete(1.2);
    edit(&mut c);
    let m = sc.add_material(c);
    sc.add_sphere(5, [0.0; 3], 0.01, f);
    sc.add_sphere(6, [0.03, 0.0, 0.0], 0.01, m);
    sc
}

/// `validate` and `Simulation::new` return `FracasError::Scene` for `field` of material id 1
/// with `value`, and the message names all three.
fn expect_concrete_error(edit: impl FnOnce(&mut ConcreteMat), field: &str, value: &str) {
    let sc = two_materials(edit);
    let err = sc
        .validate()
        .err()
        .unwrap_or_else(|| panic!("{field} = {value}: accepted"));
    match &err {
        FracasError::Scene {
            field: f,
            id,
            value: v,
            ..
        } => {
            assert_eq!((f.as_str(), *id, v.as_str()), (field, Some(1), value));
        }
        other => panic!("expected a Scene error on {field}, got {other:?}"),
    }
    let msg = err.to_string();
    println!("{msg}");
    assert!(
        msg.starts_with(&format!(
            "invalid scene: {field} of id 1 is {value}; expected "
        )),
        "{msg}"
    );
    assert_eq!(Simulation::new(sc, SimOptions::default()).err(), Some(err));
}

#[test]
fn bad_concrete_parameters_name_the_field_and_the_material() {
    assert_eq!(two_materials(|_| ()).validate(), Ok(()));
    // the limits themselves are valid: brittle links, links only between touching DEs, no
    // strength at all
    assert_eq!(two_materials(|c| c.softening = 0.0).validate(), Ok(()));
    assert_eq!(
        two_materials(|c| c.interaction_range = 1.0).validate(),
        Ok(())
    );
    assert_eq!(
        two_materials(|c| (c.tensile_strength, c.cohesion) = (0.0, 0.0)).validate(),
        Ok(())
    );
    // ν above 1/α would make Ks = Kn(1 − αν)/(1 + ν) negative
    expect_concrete_error(|c| c.poisson = 0.34, "concrete.poisson", "0.34");
    expect_concrete_error(|c| c.poisson = 0.5, "concrete.poisson", "0.5");
    expect_concrete_error(
        |c| (c.alpha, c.poisson) = (4.0, 0.25 + 1e-12),
        "concrete.poisson",
        &(0.25 + 1e-12).to_string(),
    );
    expect_concrete_error(
        |c| c.tensile_strength = -3e6,
        "concrete.tensile_strength",
        "-3000000",
    );
    expect_concrete_error(
        |c| c.tensile_strength = f64::NAN,
        "concrete.tensile_strength",
        "NaN",
    );
    expect_concrete_error(|c| c.cohesion = -1.0, "concrete.cohesion", "-1");
    expect_concrete_error(|c| c.softening = -0.1, "concrete.softening", "-0.1");
    expect_concrete_error(
        |c| c.interaction_range = 0.99,
        "concrete.interaction_range",
        "0.99",
    );
}

/// ν = 1/α would make Ks = 0: ν must stay strictly below 1/α.
#[test]
fn poisson_equal_to_one_over_alpha_is_refused() {
    expect_concrete_error(
        |c| (c.alpha, c.poisson) = (4.0, 0.25),
        "concrete.poisson",
        "0.25",
    );
}

/// A checkpoint written mid-fracture restarts bit-identically: positions, velocities, links
/// (broken set, softening state), crack log, damage and energy accounts.
#[test]
fn checkpoint_mid_fracture_restarts_bit_identically() {
    let (scene, _) = impact_scene(200.0, 0.2);
    let opts = || SimOptions {
        threads: Some(2),
        ..Default::default()
    };
    let mut full = Simulation::new(scene.clone(), opts()).unwrap();
    full.run(600).unwrap();
    let mut first = Simulation::new(scene, opts()).unwrap();
    first.run(300).unwrap();
    assert!(
        !first.de().links().cracks.is_empty(),
        "links are breaking when the checkpoint is written"
    );
    let path = std::env::temp_dir().join(format!("fracas_ck_{}.fracas", std::process::id()));
    fracas::io::checkpoint::write_checkpoint(&first, &path).unwrap();
    let mut resumed = fracas::io::checkpoint::read_checkpoint(&path, Some(1)).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(resumed.de().links().intact, first.de().links().intact);
    resumed.run(300).unwrap();
    let bits = |v: &[V3]| {
        v.iter()
            .flat_map(|x| x.map(f64::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        bits(&full.de().spheres.pos),
        bits(&resumed.de().spheres.pos)
    );
    assert_eq!(
        bits(&full.de().spheres.vel),
        bits(&resumed.de().spheres.vel)
    );
    assert_eq!(
        bits(&full.de().spheres.ang_vel),
        bits(&resumed.de().spheres.ang_vel)
    );
    assert_eq!(full.de().links().cracks, resumed.de().links().cracks);
    assert_eq!(full.de().damage(), resumed.de().damage());
    assert_eq!(
        full.de().links().all_states(),
        resumed.de().links().all_states()
    );
    assert_eq!(energy_bits(&full.energy()), energy_bits(&resumed.energy()));
    assert!(full.de().links().cracks.len() > first.de().links().cracks.len());
}

// ---------------------------------------------------------------------------------------------
// 6. Per-link constants set before the first step
// ---------------------------------------------------------------------------------------------

/// `set_link_constants`: the pulled link follows the new Kn and breaks at the new tension; the
/// automatic dt follows the new dt_crit, a given dt above it is refused (nothing changed); bad
/// arrays name the field, the index and the value; after a step it is refused; a checkpoint
/// keeps the constants.
#[test]
fn link_constants_replace_the_micro_macro_ones_before_the_first_step() {
    use fracas::LinkConstants;
    let (mut scene, _, d_init) = pair();
    scene.spheres.blocked[1] = 1; // x imposed, the rest free: dt_crit is finite
    if let Material::Concrete(c) = &mut scene.materials[0] {
        c.softening = 0.0; // brittle: rupture at tension/Kn
    }
    let mut sim = Simulation::new(scene.clone(), SimOptions::default()).unwrap();
    let p0 = sim.de().links().params(0);
    let (dt0, crit0) = (sim.dt(), sim.dt_crit());
    let (kn, tension) = (4.0 * p0.kn, 0.5 * p0.tension);
    let set = |kn: f64, tension: f64| LinkConstants {
        kn: Some(vec![kn]),
        ks: Some(vec![0.5 * kn]),
        tension: Some(vec![tension]),
        cohesion: Some(vec![1e9]),
    };
    sim.set_link_constants(set(kn, tension)).unwrap();
    let p = sim.de().links().params(0);
    assert_eq!(
        (p.kn, p.ks, p.tension, p.cohesion, p.d_init),
        (kn, 0.5 * kn, tension, 1e9, d_init)
    );
    assert!(
        sim.dt_crit() < 0.75 * crit0,
        "dt_crit follows the stiffer link: {} vs {crit0}",
        sim.dt_crit()
    );
    assert!(
        (sim.dt() / sim.dt_crit() - dt0 / crit0).abs() < 1e-12,
        "the automatic dt keeps dt_safety"
    );

    // a given dt above the new dt_crit is refused and nothing changes
    let mut fixed = Simulation::new(
        scene.clone(),
        SimOptions {
            dt: Some(0.9 * crit0),
            ..Default::default()
        },
    )
    .unwrap();
    let err = fixed.set_link_constants(set(kn, tension)).unwrap_err();
    assert!(matches!(err, FracasError::TimeStep { .. }), "{err}");
    assert_eq!(fixed.de().links().params(0), p0);
    assert_eq!(fixed.dt_crit(), crit0);

    // bad arrays
    let cases: [(LinkConstants, &str); 4] = [
        (
            LinkConstants {
                kn: Some(vec![0.0]),
                ..Default::default()
            },
            "link kn[0] is 0; expected a finite value > 0",
        ),
        (
            LinkConstants {
                ks: Some(vec![f64::NAN]),
                ..Default::default()
            },
            "link ks[0] is NaN",
        ),
        (
            LinkConstants {
                tension: Some(vec![-1.0]),
                ..Default::default()
            },
            "link tension[0] is -1; expected a finite value >= 0",
        ),
        (
            LinkConstants {
                cohesion: Some(vec![1.0, 2.0]),
                ..Default::default()
            },
            "link cohesion length is 2; expected one value per link (1",
        ),
    ];
    for (c, msg) in cases {
        let e = sim.set_link_constants(c).unwrap_err().to_string();
        assert!(e.contains(msg), "{e}");
    }
    assert_eq!(sim.de().links().params(0), p);

    // pull at v: the force follows the new Kn and the link breaks past tension/Kn
    let v = 1e-3;
    sim.de_mut().spheres.vel[1] = [v, 0.0, 0.0];
    let mut broke_at = None;
    for _ in 0..100_000 {
        let (d, _) = geometry(&sim);
        sim.step().unwrap();
        if sim.de().links().intact == 0 {
            broke_at = Some(d - d_init);
            break;
        }
        let f = sim.de().force[0][0];
        assert!(
            (f - kn * (d - d_init)).abs() <= 1e-6 * tension,
            "F = Kn·(D − D_init): {f} vs {}",
            kn * (d - d_init)
        );
    }
    let stretch = broke_at.expect("the link breaks");
    assert!(
        stretch > tension / kn && stretch < tension / kn + 2.0 * v * sim.dt(),
        "{stretch} vs {}",
        tension / kn
    );
    let e = sim
        .set_link_constants(set(kn, tension))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("link kn is set at step") && e.contains("before the first step"),
        "{e}"
    );

    // checkpoints keep them
    let mut fresh = Simulation::new(scene, SimOptions::default()).unwrap();
    fresh.set_link_constants(set(kn, tension)).unwrap();
    fresh.run(3).unwrap();
    let path = std::env::temp_dir().join(format!("fracas_lc_{}.fracas", std::process::id()));
    fracas::io::checkpoint::write_checkpoint(&fresh, &path).unwrap();
    let back = fracas::io::checkpoint::read_checkpoint(&path, None).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(
        back.de().links().all_params(),
        fresh.de().links().all_params()
    );
    assert_eq!((back.dt(), back.dt_crit()), (fresh.dt(), fresh.dt_crit()));
}
