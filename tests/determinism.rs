//! The bits of a run do not depend on the thread count nor on when the Verlet lists are
//! rebuilt (src/simulation.rs: per-pair slots gathered per DE in a fixed order, reductions over
//! fixed chunks, a pair out of contact adds an exact zero).

use fracas::laws::contact::FrictMat;
use fracas::scene::Scene;
use fracas::state::spheres::Wall;
use fracas::{SimOptions, Simulation};

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// ~3000 polydisperse spheres on a lattice above a floor, falling with random velocities:
/// within a few hundred steps they hit the floor and each other (friction φ = 0.5, no damping).
fn poured() -> Scene {
    let mut sc = Scene::default();
    let m = sc.add_material(FrictMat {
        name: "grain".into(),
        young: 1e7,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    });
    let w = sc.add_material(FrictMat {
        name: "floor".into(),
        young: 2e7,
        poisson: 0.25,
        friction_angle: 0.4,
        density: 7800.0,
    });
    let mut seed = 2024u64;
    let (nx, ny, nz) = (15, 15, 14);
    let spacing = 0.0122; // ≥ 2·r_max + 0.2 mm: no overlap at t = 0
    let mut id = 0u64;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let r = 0.004 + 0.002 * lcg(&mut seed);
                let z = if k == 0 {
                    r
                } else {
                    0.006 + k as f64 * spacing
                };
                let row = sc.add_sphere(id, [i as f64 * spacing, j as f64 * spacing, z], r, m);
                sc.spheres.vel[row] = [
                    0.6 * (lcg(&mut seed) - 0.5),
                    0.6 * (lcg(&mut seed) - 0.5),
                    -0.5 + 0.6 * (lcg(&mut seed) - 0.5),
                ];
                sc.spheres.ang_vel[row] = [
                    20.0 * (lcg(&mut seed) - 0.5),
                    0.0,
                    20.0 * (lcg(&mut seed) - 0.5),
                ];
                id += 1;
            }
        }
    }
    sc.walls.push(Wall {
        id: 1_000_000,
        axis: 2,
        sense: 1,
        position: 0.0,
        velocity: 0.0,
        material: w,
    });
    sc.settings.gravity = [0.0, 0.0, -9.81];
    sc.settings.damping = 0.0;
    sc
}

const STEPS: u64 = 300;

struct Outcome {
    sim: Simulation,
    /// Contacts in force summed over the steps (sphere–sphere, sphere–wall).
    contact_steps: (usize, usize),
}

fn run(sc: Scene, threads: usize) -> Outcome {
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            threads: Some(threads),
            ..Default::default()
        },
    )
    .unwrap();
    let mut contact_steps = (0, 0);
    for _ in 0..STEPS {
        sim.step().unwrap();
        let (c, w) = sim.de().contact_count();
        contact_steps = (contact_steps.0 + c, contact_steps.1 + w);
    }
    Outcome { sim, contact_steps }
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|a| a.map(f64::to_bits)).collect()
}

fn assert_same_bits(a: &Simulation, b: &Simulation, what: &str) {
    assert_eq!(a.step_count(), b.step_count());
    assert_eq!(a.dt().to_bits(), b.dt().to_bits(), "{what}: dt");
    for (name, x, y) in [
        ("position", &a.de().spheres.pos, &b.de().spheres.pos),
        ("velocity", &a.de().spheres.vel, &b.de().spheres.vel),
        (
            "angular velocity",
            &a.de().spheres.ang_vel,
            &b.de().spheres.ang_vel,
        ),
    ] {
        let (bx, by) = (bits(x), bits(y));
        if let Some(i) = (0..bx.len()).find(|&i| bx[i] != by[i]) {
            panic!(
                "{what}: {name} of DE row {i} differs: {:?} vs {:?}",
                x[i], y[i]
            );
        }
    }
}

fn check_scene_is_exercised(o: &Outcome) {
    let e = o.sim.energy();
    println!(
        "{} DEs, {STEPS} steps, dt {:.3e} s: contact-steps {:?} (sphere, wall), now {:?}, neighbour builds {}, friction dissipated {:.3e} J",
        o.sim.de().spheres.len(),
        o.sim.dt(),
        o.contact_steps,
        o.sim.de().contact_count(),
        o.sim.de().neighbour_builds(),
        e.friction
    );
    // on average at least ~3 % of the DEs in a sphere contact and ~1 % on the floor
    assert!(
        o.contact_steps.0 > 30 * STEPS as usize,
        "too few sphere contacts: {:?}",
        o.contact_steps
    );
    assert!(
        o.contact_steps.1 > 10 * STEPS as usize,
        "too few wall contacts: {:?}",
        o.contact_steps
    );
    assert!(e.friction > 0.0, "no Coulomb slip happened");
}

#[test]
fn bits_do_not_depend_on_the_thread_count() {
    let sc = poured();
    assert!(sc.spheres.len() >= 3000);
    let one = run(sc.clone(), 1);
    check_scene_is_exercised(&one);
    let two = run(sc, 2);
    assert_same_bits(&one.sim, &two.sim, "1 vs 2 threads");
    assert_eq!(one.contact_steps, two.contact_steps);
    let (e1, e2) = (one.sim.energy(), two.sim.energy());
    for (x, y) in [
        (e1.kinetic_trans, e2.kinetic_trans),
        (e1.kinetic_rot, e2.kinetic_rot),
        (e1.elastic, e2.elastic),
        (e1.friction, e2.friction),
        (e1.gravity_work, e2.gravity_work),
    ] {
        assert_eq!(
            x.to_bits(),
            y.to_bits(),
            "energy sums are made over fixed chunks"
        );
    }
}

#[test]
fn bits_do_not_depend_on_when_the_verlet_list_is_rebuilt() {
    let mut small = poured();
    small.settings.verlet_skin = Some(2e-5); // rebuilt about every step
    let mut large = poured();
    large.settings.verlet_skin = Some(0.03); // more than the largest displacement of the run x 2: built once
    let a = run(small, 2);
    let b = run(large, 2);
    let (na, nb) = (a.sim.de().neighbour_builds(), b.sim.de().neighbour_builds());
    println!("neighbour builds: skin 2e-5 m -> {na}, skin 0.03 m -> {nb}");
    assert!(na >= STEPS / 2, "small skin rebuilt only {na} times");
    assert!(nb <= 2, "large skin rebuilt {nb} times");
    check_scene_is_exercised(&a);
    assert_same_bits(&a.sim, &b.sim, "small vs large skin");
    assert_eq!(a.contact_steps, b.contact_steps);
}
