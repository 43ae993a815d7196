//! Contact between FE surfaces (src/contact, FE–FE rows): the surface nodes of a part against
//! the faces of another and of itself. A rigid block sliding on a shell plate against μ·g, a
//! free tet block on a free shell plate (momentum, energy), a block at 500 m/s on a thin
//! plate (no tunnelling), a crushed tube whose folds do not pass through each other, threads
//! and restarts, parts kept apart.

use fracas::contact::pinball::{closest_on_face, point, Face};
use fracas::laws::solid::SolidMat;
use fracas::scene::contact::{ContactMethod, ContactSpec};
use fracas::scene::fe::{
    tet_block, ElementKind, FeCondition, FeScene, NodeSet, RigidMotion, RigidSpec,
};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};

use crate::common;

const T: f64 = 0.005;

fn steel() -> SolidMat {
    SolidMat::elastic(7850.0, 210e9, 0.3)
}

/// The steel shell4 plate of the tests (`nx` × `ny` elements, thickness `t`), named "plate",
/// its nodes in the set "plate nodes" (fixed when `fixed`).
fn plate(a: f64, b: f64, nx: usize, ny: usize, t: f64, fixed: bool) -> FeScene {
    let mut fe = common::steel_plate(a, b, nx, ny, t, "plate nodes");
    if fixed {
        fe.conditions.push(FeCondition::Fix {
            set: "plate nodes".into(),
            dofs: 0b11_1111,
        });
    }
    fe
}

/// A T4 block named "block" between `lo` and `hi`, `cells` hexahedra of 6 tets, its node sets
/// renamed "block …" (apart from the plate's), rigid in free flight at `v` when `rigid`.
fn block(lo: [f64; 3], hi: [f64; 3], cells: [usize; 3], rigid: Option<[f64; 3]>) -> FeScene {
    let mut fe = tet_block("block", lo, hi, cells, ElementKind::Tet4, steel()).unwrap();
    for s in &mut fe.node_sets {
        s.name = format!("block {}", s.name);
    }
    fe.node_sets.push(NodeSet {
        name: "block nodes".into(),
        nodes: (0..fe.nodes.len() as u32).collect(),
    });
    if let Some(v) = rigid {
        fe.parts[0].rigid = Some(RigidSpec {
            motion: RigidMotion::Free {
                velocity: v,
                angular_velocity: [0.0; 3],
            },
            mass: None,
            centre: None,
            inertia: None,
        });
    }
    fe
}

fn between(method: ContactMethod, friction: f64) -> ContactSpec {
    ContactSpec {
        method,
        friction,
        between_parts: true,
        ..ContactSpec::default()
    }
}

fn sim(mut fe: FeScene, spec: ContactSpec, gravity: [f64; 3], threads: usize) -> Simulation {
    fe.contact = Some(spec);
    let mut scene = Scene {
        fe,
        ..Scene::default()
    };
    scene.settings.gravity = gravity;
    Simulation::new(scene, common::half_dt_tracked(threads)).unwrap()
}

/// Σ m·v over the free FE nodes and the rigid bodies [kg·m/s].
fn momentum(s: &Simulation) -> [f64; 3] {
    let fe = s.fe();
    let mut p = [0.0; 3];
    for i in (0..fe.pos.len()).filter(|&i| fe.blocked[i] & 7 != 7) {
        for c in 0..3 {
            p[c] += fe.mass[i] * fe.vel[i][c];
        }
    }
    for b in &fe.bodies {
        for c in 0..3 {
            p[c] += b.mass * b.velocity[c];
        }
    }
    p
}

/// A rigid T4 block (50 × 50 × 20 mm) resting on a fixed shell plate under gravity, launched
/// along x at 1 m/s with friction `mu`: (the mean friction over μ × the mean normal force,
/// the normal force's spread over its mean, the block's speed at the end, the time) while it
/// slides.
fn slide(mu: f64) -> (f64, f64, f64, f64) {
    let mut fe = plate(0.4, 0.2, 16, 8, T, true);
    fe.merge(block(
        [-0.15, -0.025, 0.5 * T],
        [-0.1, 0.025, 0.5 * T + 0.02],
        [2, 2, 1],
        Some([1.0, 0.0, 0.0]),
    ));
    let mut s = sim(
        fe,
        between(ContactMethod::Lagrange, mu),
        [0.0, 0.0, -9.81],
        1,
    );
    let weight = s.fe().bodies[0].mass * 9.81;
    let (mut normal, mut friction) = (vec![], vec![]);
    let steps = (0.03 / s.dt()) as u64;
    for _ in 0..steps {
        s.step().unwrap();
        let on_block = s.model().contact.report.on_part[1];
        normal.push(on_block[2] / weight);
        friction.push(-on_block[0] / weight);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (n, f) = (mean(&normal), mean(&friction));
    let spread = normal.iter().fold(0.0f64, |a, x| a.max((x - n).abs())) / n;
    let ratio = if mu > 0.0 { f / (mu * n) } else { f };
    (ratio, spread, s.fe().bodies[0].velocity[0], s.time())
}

#[test]
fn a_rigid_block_slides_on_a_shell_plate_with_the_friction_mu_n() {
    let (free, spread0, v0, _) = slide(0.0);
    println!("μ = 0: friction/weight {free:e}, normal spread {spread0:e}, final v {v0}");
    assert!(free.abs() < 1e-12, "no friction without μ: {free:e}");
    assert!(spread0 < 0.05, "normal force spread {spread0}");
    assert!((v0 - 1.0).abs() < 1e-9, "the block keeps its speed: {v0}");
    let (ratio, spread, v, t) = slide(0.3);
    let expected = 1.0 - 0.3 * 9.81 * t;
    println!(
        "μ = 0.3: friction/(μN) {ratio}, normal spread {spread:e}, final v {v} (1 − μgt = {expected})"
    );
    assert!((ratio - 1.0).abs() < 0.02, "friction over μN: {ratio}");
    assert!(spread < 0.05, "normal force spread {spread}");
    assert!(
        (v - expected).abs() < 0.02 * (1.0 - expected),
        "{v} vs {expected}"
    );
}

/// An elastic T4 block (40 × 40 × 20 mm) at 3 m/s onto a free shell plate, no gravity, no
/// support: the largest momentum drift over the momentum, the balance error at the end, the
/// deepest penetration seen over the plate's thickness, and whether they touched.
fn free_impact(method: ContactMethod, threads: usize, steps: u64) -> (f64, f64, f64, Simulation) {
    let mut fe = plate(0.2, 0.2, 8, 8, T, false);
    fe.merge(block(
        [-0.013, -0.021, 0.5 * T + 0.001],
        [0.027, 0.019, 0.5 * T + 0.021],
        [2, 2, 1],
        None,
    ));
    fe.conditions.push(FeCondition::Initial {
        set: "block nodes".into(),
        velocity: [0.4, 0.0, -3.0],
    });
    let mut s = sim(fe, between(method, 0.2), [0.0; 3], threads);
    let p0 = momentum(&s);
    let size = p0.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let (mut drift, mut deepest) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        s.step().unwrap();
        let p = momentum(&s);
        for c in 0..3 {
            drift = drift.max((p[c] - p0[c]).abs() / size);
        }
        deepest = deepest.max(s.model().contact.report.deepest_fe / T);
    }
    (drift, s.energy().balance_error(), deepest, s)
}

#[test]
fn a_free_tet_block_on_a_free_shell_plate_exchanges_momentum_exactly() {
    for method in [ContactMethod::Lagrange, ContactMethod::Penalty] {
        let (drift, balance, deepest, s) = free_impact(method, 1, 3000);
        let e = s.energy();
        println!(
            "{method:?}: momentum drift {drift:e}, balance {balance:e}, deepest {deepest:e} t, \
             contact {:e} J, friction {:e} J, elastic {:e} J",
            e.contact, e.friction, e.elastic
        );
        assert!(e.friction > 0.0, "{method:?}: they touched and slid");
        assert!(drift < 1e-12, "{method:?}: momentum drift {drift:e}");
        assert!(balance < 1e-9, "{method:?}: balance {balance:e}");
        if method == ContactMethod::Lagrange {
            assert!(deepest < 1e-3, "{method:?}: penetration {deepest:e} t");
        }
    }
}

#[test]
fn fe_contact_has_the_same_bits_on_one_and_two_threads_and_after_a_restart() {
    let (.., a) = free_impact(ContactMethod::Lagrange, 1, 800);
    let (.., b) = free_impact(ContactMethod::Lagrange, 2, 800);
    assert!(a.model().contact.report.active > 0 || a.energy().contact > 0.0);
    assert_eq!(a.fe().pos, b.fe().pos);
    assert_eq!(a.fe().vel, b.fe().vel);
    assert_eq!(a.energy(), b.energy());
    let dir = std::env::temp_dir().join(format!("fracas_fe_contact_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("half.ckpt");
    let (.., first) = free_impact(ContactMethod::Lagrange, 1, 400);
    fracas::io::checkpoint::write_checkpoint(&first, &path).unwrap();
    let mut resumed = fracas::io::checkpoint::read_checkpoint(&path, Some(2)).unwrap();
    resumed.run(400).unwrap();
    assert_eq!(resumed.fe().vel, a.fe().vel);
    assert_eq!(resumed.energy(), a.energy());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_block_at_500_m_per_s_does_not_pass_through_a_thin_plate() {
    // 0.5 mm of steel, fixed; each step moves the block by more than the plate's thickness
    let t = 0.0005;
    let mut fe = plate(0.2, 0.2, 8, 8, t, true);
    fe.merge(block(
        [-0.013, -0.021, 0.5 * t + 0.002],
        [0.027, 0.019, 0.5 * t + 0.022],
        [2, 2, 1],
        Some([0.0, 0.0, -500.0]),
    ));
    let mut s = sim(fe, between(ContactMethod::Lagrange, 0.0), [0.0; 3], 1);
    let step = 500.0 * s.dt();
    let plate_nodes = 81;
    let mut lowest = f64::INFINITY;
    for _ in 0..100 {
        s.step().unwrap();
        let fe = s.fe();
        lowest = fe.pos[plate_nodes..]
            .iter()
            .map(|x| x[2])
            .fold(lowest, f64::min);
    }
    let v = s.fe().bodies[0].velocity;
    println!(
        "500 m/s: {step:e} m per step, lowest node {:e} m above the surface, final v {v:?}",
        lowest - 0.5 * t
    );
    assert!(step > t, "a step longer than the plate is thick");
    assert!(lowest - 0.5 * t > -1e-3 * t, "{lowest}");
    assert!(v[2].abs() < 1e-9, "{v:?}");
}

#[test]
fn parts_kept_apart_do_not_meet() {
    let fe = || {
        let mut fe = plate(0.2, 0.2, 8, 8, T, true);
        fe.merge(block(
            [-0.013, -0.021, 0.5 * T + 0.001],
            [0.027, 0.019, 0.5 * T + 0.021],
            [2, 2, 1],
            Some([0.0, 0.0, -3.0]),
        ));
        fe
    };
    let mut spec = between(ContactMethod::Lagrange, 0.0);
    spec.apart = vec![["block".into(), "plate".into()]];
    let mut s = sim(fe(), spec, [0.0; 3], 1);
    s.run(400).unwrap();
    assert_eq!(s.model().contact.report.rows, 0);
    assert!(
        s.fe().bodies[0].velocity[2] == -3.0,
        "the block flies through"
    );
    // and without FE–FE contact no contact stage runs at all
    let s = sim(fe(), ContactSpec::default(), [0.0; 3], 1);
    let stages: Vec<&str> = s.pipeline().stages.iter().map(|c| c.stage.name()).collect();
    assert!(!stages.contains(&"contact detection"), "{stages:?}");
}

/// The clearance of the tube's wall: the least distance of a surface node to a face that
/// touches none of its neighbours, less the wall thickness `t` (< 0: the walls overlap; −t:
/// a node on the other wall's mid-surface) [m].
fn clearance(s: &Simulation, t: f64) -> f64 {
    let faces: &[Face] = &s.model().contact.faces;
    let x = &s.fe().pos;
    let n = x.len();
    let mut ring = vec![vec![]; n];
    for f in faces {
        let c = &f.nodes[..f.corners as usize];
        for &a in c {
            ring[a as usize].extend_from_slice(c);
        }
    }
    let mut least = f64::INFINITY;
    for (i, r) in ring.iter().enumerate() {
        if r.is_empty() {
            continue;
        }
        for (fi, f) in faces.iter().enumerate() {
            if f.nodes[..f.corners as usize].iter().any(|a| r.contains(a)) {
                continue;
            }
            let (w, _) = closest_on_face(f, fi as u32, x[i], x);
            let d = fracas::core::vec3::sub(x[i], point(f, &w, x));
            least = least.min(fracas::core::vec3::norm2(d).sqrt() - t);
        }
    }
    least
}

#[test]
fn a_crushed_tube_folds_without_its_wall_passing_through_itself() {
    let run = |self_contact: bool| {
        let mut scene = fracas::suite::scenes::fe_crushed_tube(48, 32);
        scene.fe.contact = Some(ContactSpec {
            self_contact,
            ..ContactSpec::default()
        });
        let mut s = Simulation::new(
            scene,
            SimOptions {
                dt_safety: Some(0.9),
                track_energy: true,
                ..SimOptions::default()
            },
        )
        .unwrap();
        let mut least = f64::INFINITY;
        while s.time() < 2.2e-4 {
            s.run(20).unwrap();
            least = least.min(clearance(&s, 1e-3));
        }
        (least, s.energy().balance_error(), s.energy().contact)
    };
    let (without, _, _) = run(false);
    let (with, balance, dissipated) = run(true);
    println!(
        "tube crushed to 60 %: least clearance {without:e} m without self-contact, {with:e} m \
         with it (balance {balance:e}, contact dissipation {dissipated:e} J)"
    );
    // clearance −t: the mid-surfaces cross
    assert!(
        without < -0.5e-3,
        "without self-contact the folds pass through: {without:e}"
    );
    assert!(
        with > -0.01e-3,
        "with it they do not (within 1 % of the wall): {with:e} m"
    );
    assert!(dissipated > 0.0, "the folds touched");
    assert!(balance < 1e-6, "balance {balance:e}");
}
