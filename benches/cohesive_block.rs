//! µs per DE-step of a cohesive concrete block (~12 links per DE), 1 and 2 threads side by side.
//!
//!     cargo bench --bench cohesive_block -- [N_DES] [STEPS] [REPEATS]
//!
//! The block is a jittered simple-cubic lattice of polydisperse DEs (radii ±20 %) with the
//! interaction range set so that each DE has about 12 links; a quarter of the DEs get random
//! velocities so the links work (no rupture at these amplitudes). Prints the median over the
//! repeats and the per-stage report of the last run.

use fracas::scene::{ConcreteMat, Scene};
use fracas::{SimOptions, Simulation};
use std::time::Instant;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// A cohesive block of about `n` DEs of mean radius 1 mm.
pub fn block(n: usize, range: f64) -> Scene {
    let side = (n as f64).cbrt().round() as usize;
    let r = 1e-3;
    let spacing = 2.0 * r;
    let mut sc = Scene::default();
    let m = sc.add_material(ConcreteMat {
        name: "concrete".into(),
        young: 30e9,
        poisson: 0.2,
        density: 2400.0,
        alpha: 3.0,
        beta: 1.0,
        gamma: 1.0,
        tensile_strength: 3e6,
        cohesion: 10e6,
        friction_angle: 0.5,
        softening: 1.0,
        residual_friction_angle: 0.5,
        interaction_range: range,
    });
    let mut seed = 1u64;
    let mut id = 0;
    for i in 0..side {
        for j in 0..side {
            for k in 0..side {
                let mut p = [i as f64 * spacing, j as f64 * spacing, k as f64 * spacing];
                for c in &mut p {
                    *c += 0.05 * r * (2.0 * lcg(&mut seed) - 1.0);
                }
                let row = sc.add_sphere(id, p, r * (0.8 + 0.2 * lcg(&mut seed)), m);
                if lcg(&mut seed) < 0.25 {
                    for c in 0..3 {
                        sc.spheres.vel[row][c] = 0.05 * (2.0 * lcg(&mut seed) - 1.0);
                    }
                }
                id += 1;
            }
        }
    }
    sc
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(50_000);
    let steps: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let repeats: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(3);
    let with_contacts = block(n, 1.45);
    let mut links_only = with_contacts.clone();
    links_only.settings.contacts = false;
    println!(
        "cohesive block: {} DEs, {} steps, {} repeats",
        with_contacts.spheres.len(),
        steps,
        repeats
    );
    for (label, sc, threads) in [
        ("links + contact law", &with_contacts, 1usize),
        ("links + contact law", &with_contacts, 2),
        ("links only (contacts off)", &links_only, 1),
    ] {
        let mut times = Vec::new();
        let mut report = String::new();
        for _ in 0..repeats {
            let mut sim = Simulation::new(
                sc.clone(),
                SimOptions {
                    threads: Some(threads),
                    track_energy: false,
                    ..Default::default()
                },
            )
            .expect("valid block");
            sim.run(5).expect("warm-up");
            let t0 = Instant::now();
            sim.run(steps).expect("run");
            times
                .push(t0.elapsed().as_secs_f64() * 1e6 / (steps as f64 * sim.spheres.len() as f64));
            let l = sim.links();
            report = format!(
                "links per DE {:.2}, intact {}/{}\n{}",
                2.0 * l.len() as f64 / sim.spheres.len() as f64,
                l.intact,
                l.len(),
                sim.pipeline()
                    .report((steps + 5) as f64 * sim.spheres.len() as f64)
            );
        }
        times.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
        println!(
            "{label}, threads {threads}: median {:.4} us per DE-step (all: {:?})",
            times[times.len() / 2],
            times
        );
        println!("{report}");
    }
}
