//! Check scenes of the steel bars ([`fracas::laws::steel`], `Scene::add_bar`) against beam
//! theory: a DE cantilever against Euler–Bernoulli, the axial wave speed against √(E/ρ), the
//! twist of a clamped bar against T·L/(G·J), and the tension test of a bar (bilinear with
//! hardening, rupture at εmax, the plastic strain left after unloading). Supports are blocked
//! DOFs; loads are imposed displacements (a blocked DOF moved at a velocity, then held) and the
//! load is the support's reaction, as in a displacement-controlled test.

use crate::common;

use crate::common::rebar;
use fracas::scene::Scene;
use fracas::state::kinematics::{DOF_ALL, DOF_X};
use fracas::{SimOptions, Simulation};

const D: f64 = 0.01; // bar diameter [m]

fn bar(n_links: usize, damping: f64) -> (Scene, Vec<usize>) {
    let mut sc = Scene::default();
    let m = sc.add_material(rebar());
    let rows = sc
        .add_bar(0, &[[0.0; 3], [n_links as f64 * D, 0.0, 0.0]], D, m)
        .expect("a valid bar");
    sc.settings.damping = damping;
    (sc, rows)
}

fn run(sim: &mut Simulation, steps: u64) {
    sim.run(steps).expect("the run stays finite");
}

/// E·I and G·J of the bar [N·m²].
fn ei_gj() -> (f64, f64) {
    let s = rebar();
    let i = std::f64::consts::PI * (0.5 * D).powi(4) / 4.0;
    (s.young * i, s.young / (2.0 * (1.0 + s.poisson)) * 2.0 * i)
}

#[test]
fn cantilever_deflection_follows_euler_bernoulli() {
    // 20 links (L = 20 diameters), clamped at x = 0, the tip moved down by δ = L/500 and held;
    // with damping the bar settles to the static shape v(x) = P·x²(3L − x)/(6EI)
    let n = 20;
    let (mut sc, rows) = bar(n, 0.3);
    let tip = rows[n];
    sc.spheres.blocked[rows[0]] = DOF_ALL;
    sc.spheres.blocked[tip] = DOF_X << 1;
    let mut sim = Simulation::new(sc, SimOptions::default()).unwrap();
    assert!(sim
        .pipeline()
        .stages
        .iter()
        .any(|c| c.stage.name() == "steel beam links"));
    let l = n as f64 * D;
    let delta = l / 500.0;
    let ramp = 5000;
    sim.de_mut().spheres.vel[tip][1] = -delta / (ramp as f64 * sim.dt());
    run(&mut sim, ramp);
    sim.de_mut().spheres.vel[tip][1] = 0.0;
    run(&mut sim, 60000);
    let p = sim.de().force[tip][1]; // the bar pushes the support up: P > 0 holds it down
    let (ei, _) = ei_gj();
    let tip_eb = p * l.powi(3) / (3.0 * ei);
    let moved = -(sim.de().spheres.pos[tip][1]);
    println!(
        "cantilever L = {l} m: tip moved {moved:.6e} m, reaction {p:.6e} N, Euler–Bernoulli tip deflection under it {tip_eb:.6e} m (rel {:+.3e})",
        tip_eb / moved - 1.0
    );
    assert!((tip_eb / moved - 1.0).abs() < 0.02);
    // the deflected shape
    for k in [5, 10, 15] {
        let x = k as f64 * D;
        let v_eb = p * x * x * (3.0 * l - x) / (6.0 * ei);
        let v = -sim.de().spheres.pos[rows[k]][1];
        println!("  x = {x:.3} m: v {v:.6e} m, Euler–Bernoulli {v_eb:.6e} m");
        assert!((v / v_eb - 1.0).abs() < 0.02, "x {x}: {v} vs {v_eb}");
    }
    // the clamp carries P and the moment P·L
    let m_clamp = sim.de().torque[rows[0]][2];
    assert!(
        (m_clamp.abs() / (p * l) - 1.0).abs() < 0.02,
        "clamp moment {m_clamp} vs P·L {}",
        p * l
    );
}

/// Time of the largest value of `v` (parabola through the three samples around it) [steps].
fn peak_time(v: &[f64]) -> f64 {
    let k = (1..v.len() - 1)
        .max_by(|&a, &b| v[a].total_cmp(&v[b]))
        .unwrap();
    let (a, b, c) = (v[k - 1], v[k], v[k + 1]);
    k as f64 + 0.5 * (a - c) / (a - 2.0 * b + c)
}

#[test]
fn axial_wave_travels_at_the_bar_speed() {
    // 300 links (3 m), a half-sine velocity pulse of 100 µs imposed at x = 0; the peak of the
    // pulse passes x = 0.5 m and x = 2 m, 1.5 m apart, before any reflection comes back
    let n = 300;
    let (mut sc, rows) = bar(n, 0.0);
    sc.spheres.blocked[rows[0]] = DOF_X;
    // one dt for the whole run (the samples are steps apart): the stop policy keeps it
    let opts = SimOptions {
        dt_policy: Some(fracas::scene::DtPolicy::Stop),
        ..Default::default()
    };
    let mut sim = Simulation::new(sc, opts).unwrap();
    let dt = sim.dt();
    let tau = 100e-6;
    let (s1, s2) = (rows[50], rows[200]);
    let (mut v1, mut v2) = (Vec::new(), Vec::new());
    let steps = (700e-6 / dt) as u64;
    for k in 0..steps {
        let t = k as f64 * dt;
        sim.de_mut().spheres.vel[rows[0]][0] = if t < tau {
            (std::f64::consts::PI * t / tau).sin()
        } else {
            0.0
        };
        run(&mut sim, 1);
        v1.push(sim.de().spheres.vel[s1][0]);
        v2.push(sim.de().spheres.vel[s2][0]);
    }
    let c = 1.5 / ((peak_time(&v2) - peak_time(&v1)) * dt);
    let s = rebar();
    let c_bar = (s.young / s.density).sqrt();
    println!(
        "axial wave: {c:.2} m/s, sqrt(E/rho) = {c_bar:.2} m/s (rel {:+.3e}); dt {dt:.3e} s",
        c / c_bar - 1.0
    );
    assert!((c / c_bar - 1.0).abs() < 0.02);
    assert_eq!(sim.dt(), dt, "the samples are dt apart");
}

#[test]
fn twist_of_a_clamped_bar_follows_t_l_over_g_j() {
    let n = 20;
    let (mut sc, rows) = bar(n, 0.3);
    let tip = rows[n];
    sc.spheres.blocked[rows[0]] = DOF_ALL;
    sc.spheres.blocked[tip] = DOF_X << 3;
    let mut sim = Simulation::new(sc, SimOptions::default()).unwrap();
    let theta = 0.01; // rad, elastic (yield at ~0.05 rad over 0.2 m)
    let ramp = 5000;
    let w = theta / (ramp as f64 * sim.dt());
    sim.de_mut().spheres.ang_vel[tip][0] = w;
    run(&mut sim, ramp);
    let imposed = w * ramp as f64 * sim.dt();
    sim.de_mut().spheres.ang_vel[tip][0] = 0.0;
    run(&mut sim, 40000);
    let t = -sim.de().torque[tip][0];
    let (_, gj) = ei_gj();
    let l = n as f64 * D;
    let theta_eb = t * l / gj;
    println!(
        "torsion: imposed {imposed:.6e} rad, reaction torque {t:.6e} N·m, T·L/(G·J) {theta_eb:.6e} rad (rel {:+.3e})",
        theta_eb / imposed - 1.0
    );
    assert!((theta_eb / imposed - 1.0).abs() < 0.02);
    assert!(
        (sim.de().torque[rows[0]][0] / t - 1.0).abs() < 0.02,
        "the clamp carries it"
    );
}

/// A tensile specimen of 10 links clamped at x = 0, its end moved along x; returns the
/// simulation and the end row.
fn specimen() -> (Simulation, usize) {
    let (mut sc, rows) = bar(10, 0.2);
    let end = rows[10];
    sc.spheres.blocked[rows[0]] = DOF_ALL;
    sc.spheres.blocked[end] = DOF_ALL;
    let opts = SimOptions {
        track_energy: true,
        ..Default::default()
    };
    (Simulation::new(sc, opts).unwrap(), end)
}

/// Moves the end at `v` [m/s] until its strain reaches `target` (or the force vanishes after
/// a rupture); returns the (strain, stress) samples, stress = end reaction / A.
fn pull(sim: &mut Simulation, end: usize, v: f64, target: f64) -> Vec<(f64, f64)> {
    let l = 10.0 * D;
    let a = std::f64::consts::PI * 0.25 * D * D;
    let mut out = Vec::new();
    sim.de_mut().spheres.vel[end][0] = v;
    loop {
        run(sim, 20);
        let eps = (sim.de().spheres.pos[end][0] - l) / l;
        let sigma = sim.de().force[end][0] / -a;
        out.push((eps, sigma));
        if (v > 0.0 && eps >= target) || (v < 0.0 && eps <= target) {
            break;
        }
        if sim.de().beams().intact < sim.de().beams().len() {
            break; // a link broke during the last 20 steps
        }
    }
    sim.de_mut().spheres.vel[end][0] = 0.0;
    out
}

fn bilinear(eps: f64) -> f64 {
    let s = rebar();
    let ey = s.yield_stress / s.young;
    if eps.abs() <= ey {
        s.young * eps
    } else {
        eps.signum() * (s.yield_stress + s.tangent_modulus * (eps.abs() - ey))
    }
}

#[test]
fn tension_test_is_bilinear_and_breaks_at_eps_max() {
    let (mut sim, end) = specimen();
    let s = rebar();
    let curve = pull(&mut sim, end, 0.05, 0.06);
    let worst = curve
        .iter()
        .filter(|&&(e, _)| e < s.rupture_strain * 0.999)
        .map(|&(e, sg)| (sg - bilinear(e)).abs() / s.yield_stress)
        .fold(0.0, f64::max);
    let broke = curve.len() - 1;
    let eps_r = curve[broke - 1].0;
    // the broken bar unloads: after a while no stress is left at the support
    run(&mut sim, 20000);
    let left = sim.de().force[end][0].abs() / (std::f64::consts::PI * 0.25 * D * D);
    let e = sim.energy();
    println!(
        "tension: {} samples, largest |σ − σ_bilinear|/σy {worst:.3e}; rupture between ε {eps_r:.6} and {:.6} (εmax {}); peak {:.1} MPa; plastic work {:.4e} J, balance error {:.3e}; breaks {:?}",
        curve.len(),
        curve[broke].0,
        s.rupture_strain,
        curve.iter().map(|c| c.1).fold(0.0, f64::max) / 1e6,
        e.plastic,
        e.balance_error(),
        sim.de().beams().breaks.iter().map(|b| b.mode).collect::<Vec<_>>()
    );
    println!("  stress left at the support after the rupture: {left:.3e} Pa");
    assert!(worst < 0.02, "the curve follows the bilinear law");
    assert!(left < 1e-3 * s.yield_stress);
    assert!((eps_r / s.rupture_strain - 1.0).abs() < 0.02);
    assert_eq!(sim.de().beams().breaks.len(), 1, "one link breaks");
    assert!(e.plastic > 0.0 && e.balance_error() < 0.01);
}

#[test]
fn cyclic_test_leaves_the_plastic_strain() {
    let s = rebar();
    let ey = s.yield_stress / s.young;
    // load to 4 εy, then unload until the stress changes sign
    let (mut sim, end) = specimen();
    let up = pull(&mut sim, end, 0.02, 4.0 * ey);
    let (e_top, s_top) = *up.last().unwrap();
    let mut unload = Vec::new();
    let l = 10.0 * D;
    let a = std::f64::consts::PI * 0.25 * D * D;
    sim.de_mut().spheres.vel[end][0] = -0.02;
    let zero = loop {
        run(&mut sim, 20);
        let eps = (sim.de().spheres.pos[end][0] - l) / l;
        let sigma = sim.de().force[end][0] / -a;
        unload.push((eps, sigma));
        if sigma <= 0.0 {
            let (e0, s0) = unload[unload.len() - 2];
            break e0 + (eps - e0) * s0 / (s0 - sigma);
        }
    };
    let plastic = e_top - s_top / s.young;
    // the unloading slope is E
    let (ea, sa) = unload[unload.len() / 4];
    let (eb, sb) = unload[3 * unload.len() / 4];
    let slope = (sa - sb) / (ea - eb);
    println!(
        "cyclic: loaded to ε {e_top:.5} (σ {:.2} MPa), unloaded to zero stress at ε {zero:.6}; plastic strain ε − σ/E = {plastic:.6} (rel {:+.3e}); unloading slope {:.4e} Pa (E {:.1e})",
        s_top / 1e6,
        zero / plastic - 1.0,
        slope,
        s.young
    );
    assert!((zero / plastic - 1.0).abs() < 0.02);
    assert!((slope / s.young - 1.0).abs() < 0.02);
    // reloading: elastic up to the hardened stress, then on the hardening line again
    sim.de_mut().spheres.vel[end][0] = 0.0;
    let again = pull(&mut sim, end, 0.02, 6.0 * ey);
    let worst = again
        .iter()
        .filter(|&&(e, _)| e > e_top + 0.2 * ey)
        .map(|&(e, sg)| (sg - bilinear(e)).abs() / s.yield_stress)
        .fold(0.0, f64::max);
    let below = again
        .iter()
        .filter(|&&(e, _)| e < e_top - 0.5 * ey)
        .all(|&(e, sg)| (sg - s.young * (e - plastic)).abs() < 0.02 * s.yield_stress);
    println!("  reloading: elastic from the plastic strain {below}, back on the hardening line to {worst:.3e}·σy");
    assert!(below && worst < 0.02);
}

#[test]
fn checkpoint_of_a_yielding_bar_resumes_bit_identically() {
    // a bent and pulled bar: plastic axial strain, bending and twist history in the links
    let (mut sc, rows) = bar(10, 0.1);
    let end = rows[10];
    sc.spheres.blocked[rows[0]] = DOF_ALL;
    sc.spheres.blocked[end] = DOF_ALL;
    sc.spheres.vel[end] = [0.1, 0.01, 0.0];
    sc.spheres.ang_vel[end] = [2.0, 0.0, 0.0];
    let opts = SimOptions {
        track_energy: true,
        ..Default::default()
    };
    let mut a = Simulation::new(sc, opts).unwrap();
    run(&mut a, 10000);
    assert!(
        a.de().beams().state.iter().any(|s| s.eps_p > 0.0),
        "it yielded"
    );
    let dir = std::env::temp_dir().join(format!("fracas-steel-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bar.fracas");
    fracas::io::checkpoint::write_checkpoint(&a, &path).unwrap();
    let mut b = fracas::io::checkpoint::read_checkpoint(&path, None).unwrap();
    run(&mut a, 3000);
    run(&mut b, 3000);
    assert_eq!(a.de().spheres.pos, b.de().spheres.pos);
    assert_eq!(a.de().spheres.vel, b.de().spheres.vel);
    assert_eq!(a.de().spheres.ang_vel, b.de().spheres.ang_vel);
    assert_eq!(a.de().beams().state, b.de().beams().state);
    assert_eq!(a.energy().plastic.to_bits(), b.energy().plastic.to_bits());
    println!(
        "checkpoint at step 10000, resumed: bit-identical at step 13000 (plastic work {:.4e} J)",
        a.energy().plastic
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Bond stress of the interface law on a monotonic slip `s` from zero [Pa]: τ = k_t·(s − κ) with
/// the plastic slip κ ≥ 0 where k_t·(s − κ) = τ_b(κ) (bisection on the piecewise-linear curve).
fn bond_stress(m: &fracas::laws::interface::InterfaceMat, s: f64) -> f64 {
    let p = fracas::laws::interface::InterfaceParams::new(m, 1.0, 0.0);
    let tb = |k: f64| fracas::laws::interface::yield_stress(&p, k, 0.0);
    let kt = m.tangent_stiffness;
    if kt * s <= tb(0.0) {
        return kt * s;
    }
    let (mut lo, mut hi) = (0.0, s);
    for _ in 0..200 {
        let k = 0.5 * (lo + hi);
        if kt * (s - k) > tb(k) {
            lo = k;
        } else {
            hi = k;
        }
    }
    kt * (s - lo)
}

#[test]
fn a_rigid_bar_pulled_through_held_concrete_follows_the_bond_slip_law() {
    // a bar of 12 mm, each DE ringed by 6 concrete DEs touching it, the concrete held: every
    // interface link slips by the bar's displacement, and the pull is ΣS·τ(s), ΣS = π·d·L
    use fracas::laws::interface::InterfaceMat;
    let d = 0.012;
    let rc = 0.004;
    let n = 8; // links of the bar
    let mut sc = Scene::default();
    let c = sc.add_material(common::concrete(1.05));
    let s = sc.add_material(rebar());
    let mut id = 1000;
    for k in 0..=n {
        for q in 0..6 {
            let a = std::f64::consts::PI / 3.0 * q as f64 + 0.3 * k as f64;
            let r = 0.5 * d + rc;
            let row = sc.add_sphere(id, [k as f64 * d, r * a.cos(), r * a.sin()], rc, c);
            sc.spheres.blocked[row] = DOF_ALL;
            id += 1;
        }
    }
    let bar = sc
        .add_bar(0, &[[0.0; 3], [n as f64 * d, 0.0, 0.0]], d, s)
        .unwrap();
    let law = InterfaceMat::default_for(40e6, d);
    sc.interfaces.push(fracas::scene::InterfaceSpec {
        steel: s,
        concrete: c,
        law: law.clone(),
    });
    let v = 0.2; // m/s
    for &r in &bar {
        sc.spheres.blocked[r] = DOF_ALL;
        sc.spheres.vel[r] = [v, 0.0, 0.0];
    }
    let opts = SimOptions {
        track_energy: true,
        dt: Some(1e-6), // everything moves as imposed: no stability limit
        ..Default::default()
    };
    let mut sim = Simulation::new(sc, opts).unwrap();
    let links = sim.de().interfaces();
    let area: f64 = links.params.iter().map(|p| p.law.area).sum();
    let expected_area = std::f64::consts::PI * d * n as f64 * d;
    assert!(
        (area / expected_area - 1.0).abs() < 1e-12,
        "ΣS {area} vs π·d·L {expected_area}"
    );
    assert_eq!(links.len(), 6 * (n + 1), "six links per steel DE");
    let (mut worst, mut samples, mut peak) = (0.0f64, 0, 0.0f64);
    let slip_end = 8e-3;
    while sim.time() * v < slip_end {
        run(&mut sim, 50);
        let slip = sim.time() * v; // displacement of the bar at the last force evaluation
        let slip = slip - v * sim.dt();
        let pull: f64 = bar.iter().map(|&r| -sim.de().force[r][0]).sum();
        let tau = bond_stress(&law, slip);
        worst = worst.max((pull - area * tau).abs() / (area * law.peak_stress));
        peak = peak.max(pull);
        samples += 1;
    }
    let e = sim.energy();
    let residual = bar.iter().map(|&r| -sim.de().force[r][0]).sum::<f64>();
    println!(
        "rigid pull-out: ΣS {area:.4e} m², {samples} samples to {:.1} mm: largest |F − ΣS·τ(s)| {worst:.2e}·ΣS·τ_max; peak {:.1} N (ΣS·τ_max {:.1} N), residual {residual:.1} N (ΣS·τ_res {:.1} N); slip work {:.4e} J, balance error {:.2e}",
        slip_end * 1e3,
        peak,
        area * law.peak_stress,
        area * law.residual_stress,
        e.friction,
        e.balance_error()
    );
    assert!(worst < 1e-3);
    assert!((residual / (area * law.residual_stress) - 1.0).abs() < 1e-3);
    assert!(e.balance_error() < 1e-3);
}
