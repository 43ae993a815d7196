//! Energy balance of an undamped, frictionless packing in a closed box (src/simulation.rs,
//! `Energy`): kinetic (leapfrog form ½·m·v_{n−½}·v_{n+½}) + elastic = constant up to the
//! integrator's own error.
//!
//! Where that error comes from. With E_n = ½·m·v_{n−½}·v_{n+½} + V(x_n) and F = −∇V, one
//! leapfrog step gives exactly
//!     E_n − E_{n−1} = V(x_n) − V(x_{n−1}) + ½·(x_n − x_{n−1})·(F(x_{n−1}) + F(x_n)),
//! the error of the trapezoidal rule for ∫F·dx. Per contact (V = ½·kn·max(u,0)², u the
//! penetration) it is zero while the contact stays closed and stays straight (V quadratic),
//! ½·kn·u_{n−1}·u_n < 0 when it closes between two samples, −½·kn·u_{n−1}·u_n > 0 when it
//! opens, and O(kn·u·|Δx|³/D²) from the turning of the normal (D the distance of the centres).
//! `balance_residual_is_the_leapfrog_switching_defect` checks that the switching energy the
//! library books (`Energy::switching`) is exactly this sum, to round-off, and that the balance
//! with it booked closes to round-off.

use fracas::laws::contact::FrictMat;
use fracas::scene::{DtPolicy, Scene};
use fracas::state::spheres::Wall;
use fracas::{SimOptions, Simulation};

const R0: f64 = 0.005;
const YOUNG: f64 = 1e7;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// 6×6×6 = 216 spheres, radii uniform in [0.9, 1.1]·R0, on a cubic lattice of spacing 2·R0
/// jittered by ±0.02·R0 (so about half of the lattice bonds start compressed), velocities
/// uniform in ±0.5 m/s per component, in a box of 6 walls that press the outer layer by
/// 0.05·R0; frictionless (φ = 0), no gravity, no damping. Ids 0..216 (walls 1000..1005).
fn packing() -> Scene {
    let nside = 6;
    let spacing = 2.0 * R0;
    let mut seed = 12345u64;
    let mut sc = Scene::default();
    let m = sc.add_material(FrictMat {
        name: "frictionless".into(),
        young: YOUNG,
        poisson: 0.3,
        friction_angle: 0.0,
        density: 2600.0,
    });
    let mut id = 0;
    for i in 0..nside {
        for j in 0..nside {
            for k in 0..nside {
                let mut p = [i as f64, j as f64, k as f64];
                for c in &mut p {
                    *c = *c * spacing + 0.02 * R0 * (2.0 * lcg(&mut seed) - 1.0);
                }
                let r = R0 * (0.9 + 0.2 * lcg(&mut seed));
                let row = sc.add_sphere(id, p, r, m);
                for c in 0..3 {
                    sc.spheres.vel[row][c] = 0.5 * (2.0 * lcg(&mut seed) - 1.0);
                }
                id += 1;
            }
        }
    }
    let lo = -0.95 * R0;
    let hi = (nside - 1) as f64 * spacing + 0.95 * R0;
    for ax in 0..3u8 {
        let wid = 1000 + 2 * ax as u64;
        sc.walls.push(Wall {
            id: wid,
            axis: ax,
            sense: 1,
            position: lo,
            velocity: 0.0,
            material: m,
        });
        sc.walls.push(Wall {
            id: wid + 1,
            axis: ax,
            sense: -1,
            position: hi,
            velocity: 0.0,
            material: m,
        });
    }
    sc
}

struct Samples {
    /// Largest energy created by the integration (switching included), relative to the
    /// largest term.
    max_error: f64,
    /// Largest balance error with the switching booked (round-off).
    max_balance: f64,
    with_contacts: usize,
    ke_min: f64,
    ke_max: f64,
    el_min: f64,
    el_max: f64,
    log: String,
}

/// Runs `steps` steps sampling the energy every 1000.
fn sample(sim: &mut Simulation, steps: u64) -> Samples {
    let mut s = Samples {
        max_error: 0.0,
        max_balance: 0.0,
        with_contacts: 0,
        ke_min: f64::INFINITY,
        ke_max: 0.0,
        el_min: f64::INFINITY,
        el_max: 0.0,
        log: String::new(),
    };
    for k in 1..=steps / 1000 {
        sim.run(1000).unwrap();
        let e = sim.energy();
        s.max_error = s.max_error.max(e.created().abs() / e.scale());
        s.max_balance = s.max_balance.max(e.balance_error());
        let (c, w) = sim.de().contact_count();
        if c + w > 0 {
            s.with_contacts += 1;
        }
        let ke = e.kinetic_trans + e.kinetic_rot;
        s.ke_min = s.ke_min.min(ke);
        s.ke_max = s.ke_max.max(ke);
        s.el_min = s.el_min.min(e.elastic);
        s.el_max = s.el_max.max(e.elastic);
        if [1, 3, 10, 30, 100].contains(&k) || k == steps / 1000 {
            s.log += &format!("  step {:>6}: created {:.3e}, balance error with the switching booked {:.1e}, kinetic {:.4e} J, elastic {:.4e} J, contacts {:?}\n", sim.step_count(), e.created().abs() / e.scale(), e.balance_error(), ke, e.elastic, (c, w));
        }
    }
    assert!(
        s.max_balance < 1e-10,
        "balance with the switching booked: {:e}",
        s.max_balance
    );
    s
}

fn check_exchange(s: &Samples, samples: usize) {
    assert_eq!(
        s.with_contacts, samples,
        "every sample has contacts in force"
    );
    // kinetic and elastic energies trade: both vary by a good fraction over the run
    assert!(
        s.ke_min < 0.95 * s.ke_max,
        "kinetic energy barely moves: {} .. {}",
        s.ke_min,
        s.ke_max
    );
    assert!(
        s.el_min < 0.95 * s.el_max && s.el_min > 0.0,
        "elastic energy {} .. {}",
        s.el_min,
        s.el_max
    );
}

/// 1e5 steps at dt = 0.5·dt_crit, balance error < 1e-4 at every 1000th step, for a packing whose
/// contacts stay closed: an FCC lattice of equal spheres (nearest-neighbour overlap 0.06·R0)
/// boxed by six walls, first relaxed to its static equilibrium with damping, then set vibrating
/// undamped with random velocities of ±0.02 m/s (amplitude ~1e-3·R0). The dynamics is then
/// smooth and the leapfrog conserves its energy. A packing whose contacts open and close cannot
/// meet this bound at 0.5·dt_crit: each switch costs O((ω·dt)²) of the contact energy (module
/// doc; measured on `packing()`: balance error 1.5e-2 after 1000 steps, 0.93 after 1e5, and
/// over 1e5 steps 2.7e-2, 2.3e-3, 5.6e-4, 2.7e-5, 7.9e-6 at dt/dt_crit = 0.2, 0.1, 0.05, 0.02,
/// 0.01; see BENCHMARKS.md).
#[test]
fn energy_balance_over_1e5_steps_at_half_dt_crit_with_persistent_contacts() {
    let half = 6i64; // lattice sites i·a/2, i = 0..=half, i + j + k even
    let d = 1.94 * R0; // nearest-neighbour distance
    let a = d * 2f64.sqrt();
    let mut sc = Scene::default();
    let m = sc.add_material(FrictMat {
        name: "frictionless".into(),
        young: YOUNG,
        poisson: 0.3,
        friction_angle: 0.0,
        density: 2600.0,
    });
    let mut id = 0;
    for i in 0..=half {
        for j in 0..=half {
            for k in 0..=half {
                if (i + j + k) % 2 == 0 {
                    sc.add_sphere(
                        id,
                        [i as f64 * a / 2.0, j as f64 * a / 2.0, k as f64 * a / 2.0],
                        R0,
                        m,
                    );
                    id += 1;
                }
            }
        }
    }
    // a face sphere has 4 inward neighbours at 45°: the wall overlap balancing them is 2√2·u
    let uw = 2.0 * 2f64.sqrt() * (2.0 * R0 - d);
    let (lo, hi) = (-(R0 - uw), half as f64 * a / 2.0 + (R0 - uw));
    for ax in 0..3u8 {
        sc.walls.push(Wall {
            id: 1000 + 2 * ax as u64,
            axis: ax,
            sense: 1,
            position: lo,
            velocity: 0.0,
            material: m,
        });
        sc.walls.push(Wall {
            id: 1001 + 2 * ax as u64,
            axis: ax,
            sense: -1,
            position: hi,
            velocity: 0.0,
            material: m,
        });
    }
    sc.settings.damping = 0.7;
    let mut relax = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.5),
            track_energy: false,
            ..Default::default()
        },
    )
    .unwrap();
    relax.run(20_000).unwrap();
    let mut sc = relax.to_scene();
    sc.settings.damping = 0.0;
    sc.settings.dt = None;
    let mut seed = 99u64;
    for v in sc.spheres.vel.iter_mut() {
        *v = [0.0; 3].map(|_| 0.02 * (2.0 * lcg(&mut seed) - 1.0));
    }
    sc.spheres.ang_vel.iter_mut().for_each(|w| *w = [0.0; 3]);
    let ke0: f64 = sc
        .spheres
        .vel
        .iter()
        .zip(&sc.spheres.mass)
        .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
        .sum();
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.5),
            // a fixed dt: the balance of the integrator itself (a dt that adapts moves the
            // leapfrog's shadow energy at each change)
            dt_policy: Some(DtPolicy::Stop),
            ..Default::default()
        },
    )
    .unwrap();
    sim.run(1).unwrap();
    let first = sim.de().contact_count();
    let s = sample(&mut sim, 100_000);
    println!(
        "{} spheres, dt = 0.5 dt_crit = {:.4e} s, contacts {:?}, max balance error {:.3e}\n{}",
        id,
        sim.dt(),
        first,
        s.max_error,
        s.log
    );
    assert_eq!(
        sim.de().contact_count(),
        first,
        "no contact opened or closed"
    );
    assert!(
        first.0 > 4 * id as usize && first.1 > 0,
        "coordination {:?}",
        first
    );
    // equipartition: about half of the initial kinetic energy went into the contacts
    assert!(
        s.ke_max < 0.7 * ke0 && s.ke_min > 0.3 * ke0,
        "kinetic {} .. {} J of {ke0} J",
        s.ke_min,
        s.ke_max
    );
    assert!(
        s.max_error < 1e-4,
        "balance error reached {:e}",
        s.max_error
    );
    // the same bound on the vibration alone (the static pre-stress dominates the total);
    // measured 3.4e-5 (it grows with the amplitude: 6e-4 at ±0.2 m/s, from the turning normals)
    let e = sim.energy();
    let residual = (e.invariant() - e.initial).abs();
    println!(
        "residual {residual:.3e} J, vibration energy {ke0:.3e} J, ratio {:.3e}",
        residual / ke0
    );
    assert!(
        residual < 1e-4 * ke0,
        "residual {residual:e} J vs vibration energy {ke0:e} J"
    );
}

/// The same 1e-4 bound where the switching error, O((ω·dt)²) per event, is small enough:
/// dt = 0.02·dt_crit (ω·dt ≈ 0.018 for a pair), 1e5 steps.
#[test]
fn energy_balance_over_1e5_steps_at_small_dt() {
    let mut sim = Simulation::new(
        packing(),
        SimOptions {
            dt_safety: Some(0.02),
            // a fixed dt: the balance of the integrator itself (a dt that adapts moves the
            // leapfrog's shadow energy at each change)
            dt_policy: Some(DtPolicy::Stop),
            ..Default::default()
        },
    )
    .unwrap();
    let s = sample(&mut sim, 100_000);
    println!(
        "dt = 0.02 dt_crit = {:.4e} s, max balance error {:.3e}\n{}",
        sim.dt(),
        s.max_error,
        s.log
    );
    check_exchange(&s, 100);
    assert!(
        s.max_error < 1e-4,
        "balance error reached {:e}",
        s.max_error
    );
    assert_eq!(sim.energy().friction, 0.0);
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Trapezoid defects of the step x_{n−1} → x_n, split into (closing, opening, closed) sums and
/// counts of closing/opening events. Pairs are all pairs (brute force, independent of the
/// library's neighbour search); kn = 2·E·ri·E·rj/(E·ri + E·rj) (one material).
struct Defects {
    closing: f64,
    opening: f64,
    closed: f64,
    n_closing: u64,
    n_opening: u64,
}

fn add_defects(d: &mut Defects, prev: &[V3], cur: &[V3], rad: &[f64], walls: &[Wall]) {
    let n = rad.len();
    let kn_of = |ri: f64, rj: f64| 2.0 * YOUNG * ri * YOUNG * rj / (YOUNG * ri + YOUNG * rj);
    let mut add = |u0: f64, u1: f64, dfe: f64| {
        if u0 >= 0.0 && u1 >= 0.0 {
            d.closed += dfe;
        } else if u1 >= 0.0 {
            d.closing += dfe;
            d.n_closing += 1;
        } else if u0 >= 0.0 {
            d.opening += dfe;
            d.n_opening += 1;
        }
    };
    for i in 0..n {
        for j in i + 1..n {
            let rs = rad[i] + rad[j];
            let (a, b) = (sub(prev[j], prev[i]), sub(cur[j], cur[i]));
            let (la, lb) = (dot(a, a), dot(b, b));
            if la > rs * rs && lb > rs * rs {
                continue;
            }
            let (la, lb) = (la.sqrt(), lb.sqrt());
            let (u0, u1) = (rs - la, rs - lb);
            let kn = kn_of(rad[i], rad[j]);
            // force on j: kn·max(u,0)·n, n from i to j
            let (s0, s1) = (kn * u0.max(0.0) / la, kn * u1.max(0.0) / lb);
            let f: V3 = [
                s0 * a[0] + s1 * b[0],
                s0 * a[1] + s1 * b[1],
                s0 * a[2] + s1 * b[2],
            ];
            let dx = sub(b, a); // Δx_j − Δx_i
            let dv = 0.5 * kn * (u1.max(0.0).powi(2) - u0.max(0.0).powi(2));
            add(u0, u1, dv + 0.5 * dot(dx, f));
        }
        for w in walls {
            let ax = w.axis as usize;
            let (u0, u1) = (
                rad[i] - (prev[i][ax] - w.position).abs(),
                rad[i] - (cur[i][ax] - w.position).abs(),
            );
            if u0 < 0.0 && u1 < 0.0 {
                continue;
            }
            let kn = kn_of(rad[i], rad[i]);
            let sense = w.sense as f64; // ±1 here: force on the sphere kn·u·sense along the axis
            let f = sense * kn * (u0.max(0.0) + u1.max(0.0));
            let dv = 0.5 * kn * (u1.max(0.0).powi(2) - u0.max(0.0).powi(2));
            add(u0, u1, dv + 0.5 * (cur[i][ax] - prev[i][ax]) * f);
        }
    }
}

/// The switching energy booked by the library = invariant − initial = Σ of the per-step
/// trapezoid defects computed here from the positions alone, to round-off, at dt = 0.5·dt_crit;
/// the closing/opening events carry almost all of it, and the balance with the switching
/// booked closes to round-off.
#[test]
fn balance_residual_is_the_leapfrog_switching_defect() {
    let sc = packing();
    assert!(sc.walls.iter().all(|w| w.sense != 0));
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.5),
            // a fixed dt: the balance of the integrator itself (a dt that adapts moves the
            // leapfrog's shadow energy at each change)
            dt_policy: Some(DtPolicy::Stop),
            ..Default::default()
        },
    )
    .unwrap();
    let rad = sim.de().spheres.radius.clone();
    let walls = sim.de().walls.clone();
    // After the k-th call of step(), positions are x_k and the balance is that of t_{k−1}.
    let mut prev = sim.de().spheres.pos.clone(); // x_0
    sim.step().unwrap();
    let mut cur = sim.de().spheres.pos.clone(); // x_1
    let mut d = Defects {
        closing: 0.0,
        opening: 0.0,
        closed: 0.0,
        n_closing: 0,
        n_opening: 0,
    };
    let steps = 20_000;
    let mut worst: f64 = 0.0;
    let mut worst_balance: f64 = 0.0;
    let mut log = String::new();
    for k in 1..steps {
        sim.step().unwrap(); // balance of t_k
        add_defects(&mut d, &prev, &cur, &rad, &walls);
        prev = std::mem::replace(&mut cur, sim.de().spheres.pos.clone());
        let e = sim.energy();
        let drift = e.invariant() - e.initial;
        let total = d.closing + d.opening + d.closed;
        let scale = e.kinetic_trans + e.kinetic_rot + e.elastic;
        worst = worst
            .max((drift - total).abs() / scale)
            .max((e.switching() - total).abs() / scale);
        worst_balance = worst_balance.max(e.balance_error());
        if k % 5000 == 0 {
            log += &format!(
                "  step {k:>6}: invariant - initial {drift:+.6e} J = closing {:+.4e} ({} events) + opening {:+.4e} ({} events) + closed {:+.4e}; booked switching {:+.6e} J, residual {:+.2e} J; balance error {:.3e}\n",
                d.closing,
                d.n_closing,
                d.opening,
                d.n_opening,
                d.closed,
                e.switching(),
                drift - total,
                e.balance_error()
            );
        }
    }
    let e = sim.energy();
    println!(
        "dt = {:.4e} s = 0.5 dt_crit, worst |residual|/energy {worst:.2e}, worst balance error with the switching booked {worst_balance:.2e}\n{log}",
        sim.dt()
    );
    // every step's defect is exactly accounted for: round-off on a sum of ~1e4 terms of ~1e-4 J
    assert!(
        worst < 1e-10,
        "library balance or switching differs from the trapezoid defects by {worst:e} of the energy"
    );
    assert!(
        worst_balance < 1e-10,
        "balance with the switching booked: {worst_balance:e}"
    );
    // closing takes energy, opening gives it back, and the switching sum dominates the drift
    assert!(d.n_closing > 1000 && d.n_opening > 1000);
    assert!(d.closing < 0.0 && d.opening > 0.0);
    let drift = e.invariant() - e.initial;
    assert!(
        (d.closing + d.opening - drift).abs() < 0.1 * drift.abs(),
        "switching {} vs drift {drift}",
        d.closing + d.opening
    );
    assert!(
        e.switching().abs() > 1e-4 * e.scale(),
        "at 0.5 dt_crit the switching energy is expected to exceed 1e-4 of the energy"
    );
}

/// Largest balance error over 1000 steps of a sphere thrown up under gravity, no contact.
fn free_fall_worst_error(damping: f64) -> f64 {
    let mut sc = Scene::default();
    let m = sc.add_material(FrictMat {
        name: "a".into(),
        young: YOUNG,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    });
    sc.add_sphere(0, [0.0; 3], R0, m);
    sc.spheres.vel[0] = [0.1, 0.0, 0.3];
    sc.spheres.ang_vel[0] = [0.0, 0.0, 0.0];
    sc.settings.gravity = [0.0, 0.0, -9.81];
    sc.settings.damping = damping;
    sc.settings.dt = Some(1e-4);
    let mut sim = Simulation::new(sc, SimOptions::default()).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        sim.step().unwrap();
        worst = worst.max(sim.energy().balance_error());
    }
    let e = sim.energy();
    println!("free fall, damping {damping}: worst balance error {worst:.3e}; gravity work {:.6e} J, damping {:.6e} J, kinetic {:.6e} J", e.gravity_work, e.damping, e.kinetic_trans);
    assert!(e.kinetic_trans > 0.0 && e.gravity_work != 0.0);
    worst
}

/// Gravity's work in the balance: in free fall the leapfrog has exactly
/// ½·m·v_{n−½}·v_{n+½} − ½·m·v_{−½}·v_{½} = m·g·(x_n − x_0), so the balance must hold to
/// round-off. Measured: invariant − initial = −m·g·v_{n+½}·dt at every step, i.e. the work of
/// the step t_n → t_{n+1} is added to the balance of t_n.
#[test]
fn free_fall_balance_holds() {
    let worst = free_fall_worst_error(0.0);
    assert!(worst < 1e-12, "free-fall balance error {worst:e}");
}

/// Same with non-viscous damping: the damping force at t_n does work over both half steps
/// around t_n; the half after t_n belongs to the next balance.
#[test]
fn damped_free_fall_balance_holds() {
    let worst = free_fall_worst_error(0.3);
    assert!(worst < 1e-12, "damped free-fall balance error {worst:e}");
}
