//! The bridging domain between DEs and tetrahedra: a DE bar whose end lies in a tetrahedral
//! bar, joined across a three-element overlap. Patch tests (a uniform velocity passes
//! unchanged, a linear velocity field needs no correction), exact momentum exchange, the
//! energy balance, bit-identical threads and restarts, named errors.

use fracas::core::vec3::V3;
use fracas::laws::solid::SolidMat;
use fracas::scene::bridging::{BridgeSpec, Ramp};
use fracas::scene::fe::{tet_block, ElementKind, FeCondition, NodeSet};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};
use fracas::suite::scenes::{concrete, R0};

/// DEs per cross-section side and along the bar.
const SIDE: usize = 3;
const ALONG: usize = 30;
/// Where the overlap starts and how wide it is [m].
const X0: f64 = 0.2;
const WIDTH: f64 = 0.06;

/// The DE bar (simple cubic, touching spheres of radius R0, cohesive links to the face
/// neighbours) along x from 0 to 0.3 m, its end x > 0.2 m inside a T4 bar 0.2 ≤ x ≤ 0.5 m of
/// a concrete-like elastic solid, η ramping from 0 at x = 0.2 m to 1 at x = 0.26 m; DE
/// velocities `v_de(x)`, node velocities `v_fe(x)`.
fn coupled(v_de: impl Fn(V3) -> V3) -> Scene {
    let mut sc = Scene::default();
    sc.settings.gravity = [0.0; 3];
    let mat = sc.add_material(concrete(1.2));
    let mut id = 0;
    for i in 0..ALONG {
        for j in 0..SIDE {
            for k in 0..SIDE {
                let x = [
                    R0 + 2.0 * R0 * i as f64,
                    2.0 * R0 * (j as f64 - 1.0),
                    2.0 * R0 * (k as f64 - 1.0),
                ];
                let row = sc.add_sphere(id, x, R0, mat);
                sc.spheres.vel[row] = v_de(x);
                id += 1;
            }
        }
    }
    let mut fe = tet_block(
        "bar",
        [X0, -0.02, -0.02],
        [0.5, 0.02, 0.02],
        [15, 2, 2],
        ElementKind::Tet4,
        SolidMat::elastic(2400.0, 30e9, 0.2),
    )
    .unwrap();
    fe.node_sets.push(NodeSet {
        name: "all".into(),
        nodes: (0..fe.nodes.len() as u32).collect(),
    });
    fe.bridges.push(BridgeSpec::new(
        "bar",
        Ramp::Planes {
            origin: [X0, 0.0, 0.0],
            normal: [1.0, 0.0, 0.0],
            width: WIDTH,
        },
    ));
    sc.fe = fe;
    sc
}

fn sim(scene: Scene, threads: usize) -> Simulation {
    Simulation::new(
        scene,
        SimOptions {
            dt_safety: Some(0.5),
            threads: Some(threads),
            track_energy: true,
            ..SimOptions::default()
        },
    )
    .unwrap()
}

/// Σ m·v over DEs and nodes, and Σ m·|v| (the scale) [kg·m/s].
fn momentum(s: &Simulation) -> (V3, f64) {
    let (mut p, mut scale) = ([0.0; 3], 0.0);
    let de = &s.de().spheres;
    let fe = s.fe();
    for (m, v) in de
        .mass
        .iter()
        .zip(&de.vel)
        .chain(fe.mass.iter().zip(&fe.vel))
    {
        for c in 0..3 {
            p[c] += m * v[c];
            scale += m * v[c].abs();
        }
    }
    (p, scale)
}

#[test]
fn the_overlap_des_are_found_in_their_elements_and_both_sides_weighed() {
    let s = sim(coupled(|_| [0.0; 3]), 1);
    let z = &s.model().bridges[0];
    // the slabs x = 0.205 … 0.295 m of 9 DEs each
    assert_eq!(z.des.len(), 10 * SIDE * SIDE);
    for l in &z.shape {
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-14, "{l:?}");
        assert!(l.iter().all(|&c| c >= -1e-9), "{l:?}");
    }
    // a DE at the middle of the ramp weighs half, the links by their midpoints
    let de = s.de();
    let m0 = 4.0 / 3.0 * std::f64::consts::PI * R0.powi(3) * concrete(1.2).density;
    let mid = (0..de.spheres.len())
        .find(|&i| (de.spheres.pos[i][0] - 0.235).abs() < 1e-9)
        .unwrap();
    let w = 1.0 - (0.235 - X0) / WIDTH;
    let ratio = de.spheres.mass[mid] / m0;
    assert!((ratio - w).abs() < 1e-12, "mass ratio {ratio} against {w}");
    // the scene as written keeps the unweighted masses
    let scene = s.to_scene();
    assert!((scene.spheres.mass[mid] / de.spheres.mass[mid] - 1.0 / w).abs() < 1e-12);
}

/// The largest change of any velocity [m/s] after 300 steps of the scene moving at `v0`
/// everywhere, with its bridging zone or without it (the DEs and the elements then
/// translate side by side, untied).
fn uniform_drift(v0: V3, bridged: bool) -> (f64, f64) {
    let mut sc = coupled(|_| v0);
    sc.fe.conditions.push(FeCondition::Initial {
        set: "all".into(),
        velocity: v0,
    });
    if !bridged {
        sc.fe.bridges.clear();
    }
    let mut s = sim(sc, 1);
    s.run(300).unwrap();
    let worst = s
        .de()
        .spheres
        .vel
        .iter()
        .chain(&s.fe().vel)
        .map(|v| (0..3).map(|c| (v[c] - v0[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let violation = s.model().bridges.first().map_or(0.0, |z| z.violation);
    (worst, violation)
}

#[test]
fn a_uniform_velocity_passes_through_the_overlap_unchanged() {
    let v0 = [1.0, 0.3, -0.2];
    let (coupled, violation) = uniform_drift(v0, true);
    let (apart, _) = uniform_drift(v0, false);
    eprintln!("uniform velocity: drift {coupled:e} m/s coupled, {apart:e} m/s untied; violation {violation:e} m/s");
    // what changes is the round-off of x + v·dt, read as strain by the links and the elements
    // alike: the ties add none of their own
    assert!(
        coupled <= apart && coupled < 1e-10,
        "{coupled:e} against {apart:e}"
    );
}

#[test]
fn a_linear_velocity_field_meets_the_constraints_exactly() {
    // v = L·x, a uniform strain rate: the T4 interpolation is exact for it, so that a uniform
    // strain passes through the overlap with no tie pulling
    let l = |x: V3| -> V3 {
        [
            0.5 * x[0] + 0.1 * x[1],
            -0.2 * x[0] + 0.3 * x[2],
            0.05 * x[1] - 0.4 * x[2],
        ]
    };
    let mut s = sim(coupled(l), 1);
    for (i, x) in s.fe().pos.clone().into_iter().enumerate() {
        s.fe_mut().vel[i] = l(x);
    }
    let z = &s.model().bridges[0];
    let r = z.residual(&s.de().spheres.vel, &s.fe().vel);
    assert!(r < 1e-16, "residual {r:e} m/s of a field of 0.2 m/s");
    s.run(50).unwrap();
    let r = s.model().bridges[0].residual(&s.de().spheres.vel, &s.fe().vel);
    assert!(r < 1e-15, "residual {r:e} m/s after 50 steps");
}

/// The left end of the DE bar (its first three slabs) thrown at 1 m/s into the rest: the
/// pulse runs through the links, the overlap and the elements.
fn thrown(threads: usize, steps: u64) -> Simulation {
    let mut s = sim(
        coupled(|x| [if x[0] < 6.0 * R0 { 1.0 } else { 0.0 }, 0.0, 0.0]),
        threads,
    );
    s.run(steps).unwrap();
    s
}

#[test]
fn momentum_is_exchanged_exactly_and_the_energy_balance_closes() {
    let mut s = sim(
        coupled(|x| [if x[0] < 6.0 * R0 { 1.0 } else { 0.0 }, 0.0, 0.0]),
        1,
    );
    let (p0, scale) = momentum(&s);
    let mut fe_moved = false;
    for _ in 0..30 {
        s.run(100).unwrap();
        let (p, _) = momentum(&s);
        for c in 0..3 {
            assert!(
                (p[c] - p0[c]).abs() <= 1e-12 * scale,
                "momentum {c}: {} against {} at step {}",
                p[c],
                p0[c],
                s.step_count()
            );
        }
        assert!(s.model().bridges[0].residual(&s.de().spheres.vel, &s.fe().vel) < 1e-12);
        fe_moved |= s.fe().vel.iter().any(|v| v[0] > 1e-3);
    }
    assert!(fe_moved, "the pulse reached the elements");
    let e = s.energy();
    let (p, _) = momentum(&s);
    eprintln!(
        "thrown bar: momentum change {:e} of {scale:e} kg·m/s, balance error {:e}",
        (p[0] - p0[0]).abs(),
        e.balance_error()
    );
    assert!(
        e.balance_error() < 1e-4,
        "balance error {:e}: {e:?}",
        e.balance_error()
    );
}

#[test]
fn bridging_has_the_same_bits_on_one_and_two_threads_and_after_a_restart() {
    let a = thrown(1, 600);
    let b = thrown(2, 600);
    assert_eq!(a.de().spheres.vel, b.de().spheres.vel);
    assert_eq!(a.fe().vel, b.fe().vel);
    assert_eq!(a.energy(), b.energy());
    let dir = std::env::temp_dir().join(format!("fracas_bridging_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("half.ckpt");
    let first = thrown(1, 300);
    fracas::io::checkpoint::write_checkpoint(&first, &path).unwrap();
    let mut resumed = fracas::io::checkpoint::read_checkpoint(&path, Some(2)).unwrap();
    resumed.run(300).unwrap();
    assert_eq!(resumed.de().spheres.mass, a.de().spheres.mass);
    assert_eq!(resumed.de().spheres.vel, a.de().spheres.vel);
    assert_eq!(resumed.fe().vel, a.fe().vel);
    assert_eq!(resumed.energy(), a.energy());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_zones_are_named_errors() {
    let err = |sc: Scene| match Simulation::new(sc, SimOptions::default()) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    let mut sc = coupled(|_| [0.0; 3]);
    sc.fe.bridges[0].part = "slab".into();
    let e = err(sc);
    assert!(
        e.contains("fe.bridges[0].part") && e.contains("slab"),
        "{e}"
    );
    // the overlap reaching DEs the mesh does not hold
    let mut sc = coupled(|_| [0.0; 3]);
    sc.fe.bridges[0].ramp = Ramp::Planes {
        origin: [0.1, 0.0, 0.0],
        normal: [1.0, 0.0, 0.0],
        width: WIDTH,
    };
    let e = err(sc);
    assert!(
        e.contains("inside no element") && e.contains("fe.bridges[0]"),
        "{e}"
    );
    let mut sc = coupled(|_| [0.0; 3]);
    sc.settings.damping = 0.2;
    assert!(err(sc).contains("settings.damping"));
    let mut sc = coupled(|_| [0.0; 3]);
    let again = sc.fe.bridges[0].clone();
    sc.fe.bridges.push(again);
    assert!(err(sc).contains("one zone per part"));
}
