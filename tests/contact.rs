//! Contact between DEs and FE surfaces by pinballs (src/contact): a DE sphere on a fixed
//! shell plate and on a free tet block, with Lagrange multipliers and with a penalty; friction
//! against the rolling solution; momentum, energy, threads, restarts; named errors.

use fracas::laws::contact::FrictMat;
use fracas::laws::solid::SolidMat;
use fracas::scene::contact::{ContactMethod, ContactSpec};
use fracas::scene::fe::{tet_block, ElementKind, FeCondition, FeScene};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};

use crate::common;

const R: f64 = 0.01;

fn steel() -> SolidMat {
    SolidMat::elastic(7850.0, 210e9, 0.3)
}

/// The steel shell4 plate of the tests, its nodes in the set "all".
fn plate(a: f64, b: f64, nx: usize, ny: usize, t: f64) -> FeScene {
    common::steel_plate(a, b, nx, ny, t, "all")
}

/// `fe` with contact `spec` and one steel DE of radius R at `x` moving at `v`.
fn with_ball(mut fe: FeScene, spec: ContactSpec, x: [f64; 3], v: [f64; 3]) -> Scene {
    fe.contact = Some(spec);
    let mut scene = Scene {
        fe,
        ..Scene::default()
    };
    let m = scene.add_material(FrictMat {
        name: "ball".into(),
        young: 210e9,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 7850.0,
    });
    let k = scene.add_sphere(1, x, R, m);
    scene.spheres.vel[k] = v;
    scene
}

/// A free T4 block 0.1 × 0.1 × 0.05 m (4 × 4 × 2 cells), its top at z = 0.
fn free_block() -> FeScene {
    tet_block(
        "block",
        [-0.05, -0.05, -0.05],
        [0.05, 0.05, 0.0],
        [4, 4, 2],
        ElementKind::Tet4,
        steel(),
    )
    .unwrap()
}

fn fixed_plate() -> FeScene {
    let mut fe = plate(0.2, 0.2, 8, 8, 0.005);
    fe.conditions.push(FeCondition::Fix {
        set: "all".into(),
        dofs: 0b11_1111,
    });
    fe
}

fn sim(scene: Scene, threads: usize) -> Simulation {
    Simulation::new(scene, common::half_dt_tracked(threads)).unwrap()
}

fn spec(method: ContactMethod) -> ContactSpec {
    ContactSpec {
        method,
        ..ContactSpec::default()
    }
}

/// Runs `s` for `steps`, returning the deepest penetration over the DE's radius seen.
fn run_watching(s: &mut Simulation, steps: u64) -> f64 {
    let mut deepest = 0.0f64;
    for _ in 0..steps {
        s.step().unwrap();
        deepest = deepest.max(s.model().contact.report.deepest);
    }
    deepest
}

#[test]
fn a_ball_on_a_fixed_plate_with_multipliers_stops_at_the_surface_and_books_its_energy() {
    let start = [0.013, -0.007, R + 0.008];
    let mut s = sim(
        with_ball(
            fixed_plate(),
            spec(ContactMethod::Lagrange),
            start,
            [0.0, 0.0, -2.0],
        ),
        1,
    );
    let steps = (0.008 / 2.0 / s.dt()) as u64 * 2;
    let deepest = run_watching(&mut s, steps);
    let v = s.de().spheres.vel[0];
    let e = s.energy();
    let ke0 = 0.5 * s.de().spheres.mass[0] * 4.0;
    println!(
        "multipliers: deepest {deepest:e} R, final v {v:?}, contact dissipation {:e} of ½mv², balance {:e}",
        e.contact / ke0,
        e.balance_error()
    );
    assert!(deepest <= 1e-3, "penetration {deepest} R");
    // an inelastic stop on a rigid support: the kinetic energy goes to the contact's account
    assert!(v[2].abs() < 1e-9 && v[0].abs() < 1e-12, "{v:?}");
    assert!((e.contact / ke0 - 1.0).abs() < 1e-9, "{}", e.contact / ke0);
    assert!(e.balance_error() < 1e-10, "{}", e.balance_error());
    // it rests on the surface: in reach, at gap 0
    assert!(s.model().contact.report.rows > 0, "at the plate");
}

#[test]
fn newtons_restitution_with_multipliers_sends_the_ball_back_at_e_times_its_speed() {
    for e in [1.0, 0.5] {
        let mut spec = spec(ContactMethod::Lagrange);
        spec.restitution = e;
        let start = [0.013, -0.007, R + 0.004];
        let mut s = sim(with_ball(fixed_plate(), spec, start, [0.0, 0.0, -2.0]), 1);
        let steps = (2.0 * 0.004 / 2.0 / s.dt()) as u64 + 10;
        let deepest = run_watching(&mut s, steps);
        let v = s.de().spheres.vel[0];
        let en = s.energy();
        let ke0 = 0.5 * s.de().spheres.mass[0] * 4.0;
        println!(
            "restitution {e}: rebound {:.15} of 2 m/s, deepest {deepest:e} R, contact \
             dissipation {:e} of ½mv², balance {:e}",
            v[2] / 2.0,
            en.contact / ke0,
            en.balance_error()
        );
        assert!((v[2] / 2.0 - e).abs() < 1e-6, "restitution {e}: {v:?}");
        assert!(deepest <= 1e-3, "penetration {deepest} R");
        assert!(
            (en.contact / ke0 - (1.0 - e * e)).abs() < 1e-9,
            "the dissipation is (1 − e²)·½mv²: {}",
            en.contact / ke0
        );
        assert!(en.balance_error() < 1e-10, "{}", en.balance_error());
    }
}

/// The restitution of the ball dropped at `v0` on the fixed plate with a penalty, at
/// `safety`·dt_crit, and the balance error at the end.
fn penalty_bounce(v0: f64, safety: f64) -> (f64, f64) {
    let start = [0.013, -0.007, R + 0.004];
    let mut s = Simulation::new(
        with_ball(
            fixed_plate(),
            spec(ContactMethod::Penalty),
            start,
            [0.0, 0.0, -v0],
        ),
        SimOptions {
            dt_safety: Some(safety),
            track_energy: true,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let mut touched = false;
    let mut steps = 0;
    while !(touched && s.model().contact.report.rows == 0) {
        s.step().unwrap();
        touched |= s.model().contact.report.active > 0;
        steps += 1;
        assert!(steps < 200_000, "the ball never left");
    }
    (s.de().spheres.vel[0][2] / v0, s.energy().balance_error())
}

#[test]
fn a_ball_on_a_fixed_plate_with_a_penalty_bounces_back_elastically() {
    let (coarse, balance) = penalty_bounce(2.0, 0.5);
    let (fine, _) = penalty_bounce(2.0, 0.125);
    println!(
        "penalty: restitution {coarse:.9} at 0.5 dt_crit, {fine:.9} at 0.125 (error ratio {:.2}), balance {balance:e}",
        (coarse - 1.0) / (fine - 1.0)
    );
    // the spring is elastic: what the leapfrog makes of a contact that starts and ends
    // between steps vanishes with dt (second order: ×16 for dt/4)
    assert!((coarse - 1.0).abs() < 2e-3, "{coarse}");
    assert!(
        (fine - 1.0).abs() < (coarse - 1.0).abs() / 10.0,
        "{fine} vs {coarse}"
    );
    assert!(balance < 1e-10, "{balance}");
}

#[test]
fn a_free_tet_block_takes_the_balls_momentum_exactly() {
    for method in [ContactMethod::Lagrange, ContactMethod::Penalty] {
        let block = free_block();
        let mut s = sim(
            with_ball(
                block,
                spec(method),
                [0.004, 0.011, R + 0.003],
                [0.5, 0.0, -3.0],
            ),
            1,
        );
        let momentum = |s: &Simulation| -> [f64; 3] {
            let de = &s.de().spheres;
            let fe = s.fe();
            std::array::from_fn(|c| {
                de.mass[0] * de.vel[0][c]
                    + (0..fe.pos.len())
                        .map(|i| fe.mass[i] * fe.vel[i][c])
                        .sum::<f64>()
            })
        };
        let p0 = momentum(&s);
        let size = p0.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let mut worst = 0.0f64;
        let mut touched = 0;
        for _ in 0..4000 {
            s.step().unwrap();
            touched += (s.model().contact.report.active > 0) as u32;
            let p = momentum(&s);
            for c in 0..3 {
                worst = worst.max((p[c] - p0[c]).abs() / size);
            }
        }
        let e = s.energy();
        println!(
            "{method:?}: momentum drift {worst:e}, {touched} steps in contact, balance {:e}, ball v {:?}",
            e.balance_error(),
            s.de().spheres.vel[0]
        );
        assert!(touched > 0, "{method:?}: the ball hit the block");
        assert!(worst < 1e-12, "{method:?}: momentum drift {worst:e}");
        assert!(
            e.balance_error() < 1e-9,
            "{method:?}: {}",
            e.balance_error()
        );
    }
}

#[test]
fn a_sliding_ball_slows_by_mu_g_until_it_rolls_at_five_sevenths() {
    let (mu, g, v0) = (0.3, 9.81, 1.0);
    let mut spec = spec(ContactMethod::Lagrange);
    spec.friction = mu;
    // resting on the plate's upper side (z = t/2), sliding along x without spin
    let t = 0.005;
    let mut scene = with_ball(
        plate(0.4, 0.1, 8, 2, t),
        spec,
        [-0.15, 0.013, R + 0.5 * t],
        [v0, 0.0, 0.0],
    );
    scene.fe.conditions.push(FeCondition::Fix {
        set: "all".into(),
        dofs: 0b11_1111,
    });
    scene.settings.gravity = [0.0, 0.0, -g];
    let mut s = sim(scene, 1);
    let t_roll = 2.0 * v0 / (7.0 * mu * g);
    let mut worst = 0.0f64;
    let mut lift = 0.0f64;
    while s.time() < 1.5 * t_roll {
        s.step().unwrap();
        let t_now = s.time();
        let v = s.de().spheres.vel[0][0];
        let want = (v0 - mu * g * t_now).max(5.0 / 7.0 * v0);
        worst = worst.max((v - want).abs() / v0);
        lift = lift.max((s.de().spheres.pos[0][2] - R - 0.5 * t).abs());
    }
    let v = s.de().spheres.vel[0];
    let w = s.de().spheres.ang_vel[0];
    let e = s.energy();
    println!(
        "friction: worst |v − v_exact| {worst:e} v0, height off the surface {lift:e} m, final v {v:?}, ω·R {:e}, friction work {:e} J, balance {:e}",
        w[1] * R,
        e.friction,
        e.balance_error()
    );
    assert!(worst < 1e-3, "{worst}");
    assert!(lift < 1e-9, "{lift}");
    assert!((v[0] - 5.0 / 7.0 * v0).abs() < 1e-3 * v0, "{v:?}");
    // rolling: the contact point at rest
    assert!(
        (w[1] * R - v[0]).abs() < 1e-3 * v0,
        "ω R {} vs v {}",
        w[1] * R,
        v[0]
    );
    // the kinetic energy lost while sliding is friction work: ½mv0² − ½m v² − ½Iω²
    assert!(e.balance_error() < 1e-9, "{}", e.balance_error());
}

#[test]
fn contact_has_the_same_bits_on_one_and_two_threads_and_after_a_restart() {
    let scene = || {
        let block = free_block();
        let mut spec = spec(ContactMethod::Lagrange);
        spec.friction = 0.2;
        with_ball(block, spec, [0.004, 0.011, R + 0.0005], [0.5, 0.0, -3.0])
    };
    let run = |threads: usize, steps: u64| {
        let mut s = sim(scene(), threads);
        s.run(steps).unwrap();
        s
    };
    let (a, b) = (run(1, 600), run(2, 600));
    assert!(a.energy().contact > 0.0, "the ball hit the block");
    assert_eq!(a.fe().pos, b.fe().pos);
    assert_eq!(a.fe().vel, b.fe().vel);
    assert_eq!(a.de().spheres.vel, b.de().spheres.vel);
    assert_eq!(a.energy(), b.energy());
    let dir = std::env::temp_dir().join(format!("fracas_contact_ckpt_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("half.ckpt");
    let first = run(1, 300);
    fracas::io::checkpoint::write_checkpoint(&first, &path).unwrap();
    let mut resumed = fracas::io::checkpoint::read_checkpoint(&path, Some(2)).unwrap();
    resumed.run(300).unwrap();
    assert_eq!(resumed.fe().vel, a.fe().vel);
    assert_eq!(resumed.de().spheres.vel, a.de().spheres.vel);
    assert_eq!(resumed.energy(), a.energy());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_penalty_a_hundred_times_too_stiff_is_caught_by_the_time_step() {
    // f = 10 instead of 0.1: the ball's spring on a fixed face, k = f·K·A/d, bounds dt by
    // 2/√(k/m) = 0.52 of the plate's elements' dt_crit here; the adapting policy cuts dt to
    // 0.9·safety of it when the contact forms, and no step runs past its limit
    let start = [0.013, -0.007, R + 0.004];
    let mut stiff = spec(ContactMethod::Penalty);
    stiff.penalty = 10.0;
    let mut s = sim(with_ball(fixed_plate(), stiff, start, [0.0, 0.0, -2.0]), 1);
    let dt0 = s.dt();
    let mut smallest = dt0;
    for _ in 0..3000 {
        s.step().unwrap();
        smallest = smallest.min(s.dt());
    }
    let (young, nu, h) = (210e9, 0.3, 0.025);
    let bulk = young / (3.0 * (1.0 - 2.0 * nu));
    let k = 10.0 * bulk * h * h / (h * 2f64.sqrt());
    let want = 0.9 * 0.5 * 2.0 / (k / s.de().spheres.mass[0]).sqrt();
    println!(
        "penalty 10: dt {smallest:e} = {:.6} of 0.9·0.5·2/√(k/m), {:.3} of the start; worst dt/dt_crit {:.4}; balance {:e}",
        smallest / want,
        smallest / dt0,
        s.worst_dt_ratio(),
        s.energy().balance_error()
    );
    assert!((smallest / want - 1.0).abs() < 1e-9, "{smallest} vs {want}");
    assert!(s.worst_dt_ratio() <= 0.5 + 1e-12, "{}", s.worst_dt_ratio());
    assert!(s.energy().balance_error() < 1e-9);
}

#[test]
fn a_ball_at_500_m_per_s_does_not_tunnel_through_a_thin_plate() {
    // 0.5 mm of steel, fixed; each step moves the ball by twice the plate's thickness
    let t = 0.0005;
    let mut fe = plate(0.2, 0.2, 8, 8, t);
    fe.conditions.push(FeCondition::Fix {
        set: "all".into(),
        dofs: 0b11_1111,
    });
    let mut s = sim(
        with_ball(
            fe,
            spec(ContactMethod::Lagrange),
            [0.013, -0.007, R + 0.004],
            [0.0, 0.0, -500.0],
        ),
        1,
    );
    let step = 500.0 * s.dt();
    let mut lowest = f64::INFINITY;
    for _ in 0..100 {
        s.step().unwrap();
        lowest = lowest.min(s.de().spheres.pos[0][2]);
    }
    let v = s.de().spheres.vel[0];
    println!(
        "500 m/s: {step:e} m per step, lowest centre {:e} m above the surface, final v {v:?}",
        lowest - R - 0.5 * t
    );
    assert!(step > t, "a step longer than the plate is thick");
    assert!(lowest - R - 0.5 * t > -1e-3 * R, "{lowest}");
    assert!(v[2].abs() < 1e-9, "{v:?}");
}

/// The suite's rigid projectile (a T4 block of 40 mm, free flight) at `v` onto a free block of
/// 8 × 8 × 4 DEs (R = 5 mm, cubic lattice, frictional contacts): the largest momentum drift over
/// the run relative to the projectile's momentum, the balance error at the end, the peak force
/// on the projectile and the projectile's final velocity.
fn projectile_on_des(v: f64, method: ContactMethod) -> (f64, f64, f64, f64) {
    let scene = fracas::suite::scenes::projectile_on_des(v, method);
    let mut s = sim(scene, 1);
    let momentum = |s: &Simulation| -> [f64; 3] {
        let de = &s.de().spheres;
        let b = &s.fe().bodies[0];
        std::array::from_fn(|c| {
            (0..de.len())
                .map(|k| de.mass[k] * de.vel[k][c])
                .sum::<f64>()
                + b.mass * b.velocity[c]
        })
    };
    let p0 = momentum(&s);
    let size = s.fe().bodies[0].mass * v;
    let (mut drift, mut peak) = (0.0f64, 0.0f64);
    let steps = (0.004 / v / s.dt()) as u64 + 3000;
    for _ in 0..steps {
        s.step().unwrap();
        let p = momentum(&s);
        for c in 0..3 {
            drift = drift.max((p[c] - p0[c]).abs() / size);
        }
        peak = peak.max(s.model().contact.report.on_part[0][2]);
    }
    (
        drift,
        s.energy().balance_error(),
        peak,
        s.fe().bodies[0].velocity[2],
    )
}

#[test]
fn a_rigid_projectile_on_a_de_block_exchanges_momentum_exactly() {
    for method in [ContactMethod::Lagrange, ContactMethod::Penalty] {
        for v in [10.0, 100.0] {
            let (drift, balance, peak, after) = projectile_on_des(v, method);
            println!(
                "{method:?} at {v} m/s: momentum drift {drift:e}, balance {balance:e}, peak force {peak:.4e} N, projectile after {after:.4} m/s"
            );
            assert!(peak > 0.0, "{method:?} {v}: the projectile hit the DEs");
            assert!(after > -v, "{method:?} {v}: slowed down");
            assert!(drift < 1e-12, "{method:?} {v}: momentum drift {drift:e}");
            assert!(balance < 5e-3, "{method:?} {v}: balance {balance:e}");
        }
    }
}

#[test]
fn bad_contact_input_gets_named_errors() {
    let err = |spec: ContactSpec| {
        Simulation::new(
            with_ball(fixed_plate(), spec, [0.0, 0.0, 0.1], [0.0; 3]),
            SimOptions::default(),
        )
        .err()
        .expect("refused")
        .to_string()
    };
    let m = err(ContactSpec {
        parts: vec!["nowhere".into()],
        ..ContactSpec::default()
    });
    assert!(
        m.contains("contact.parts") && m.contains("nowhere") && m.contains("plate"),
        "{m}"
    );
    let m = err(ContactSpec {
        penalty: -1.0,
        ..ContactSpec::default()
    });
    assert!(m.contains("contact.penalty") && m.contains("-1"), "{m}");
    let m = err(ContactSpec {
        friction: -0.1,
        ..ContactSpec::default()
    });
    assert!(m.contains("contact.friction") && m.contains("-0.1"), "{m}");
    let m = err(ContactSpec {
        restitution: 1.5,
        ..ContactSpec::default()
    });
    assert!(
        m.contains("contact.restitution") && m.contains("1.5"),
        "{m}"
    );
    let m = err(ContactSpec {
        restitution: 0.5,
        method: ContactMethod::Penalty,
        ..ContactSpec::default()
    });
    assert!(
        m.contains("contact.restitution") && m.contains("penalty"),
        "{m}"
    );
}
