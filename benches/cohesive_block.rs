//! µs per DE-step of a cohesive concrete block (~12 links per DE), 1 and 2 threads side by side.
//!
//!     cargo bench --bench cohesive_block -- [N_DES] [STEPS] [REPEATS] [--one-thread] [--damping=λ]
//!
//! The block is the one of `benches/cohesive_vs_yade.py`: an FCC lattice (nearest-neighbour
//! distance 2 mm, coordinates jittered by ±1.5 %), radii uniform in [0.9, 1.0] mm, interaction
//! range 1.2, so that interior DEs have exactly their 12 nearest neighbours as links; a quarter
//! of the DEs get random velocities (±0.05 m/s) so the links work (no rupture at these
//! amplitudes); no damping unless `--damping=λ` (YADE-style numerical damping, as in
//! `benches/cohesive_vs_yade.py`, which uses 0.2). Prints, per variant, the median over the repeats of the wall time and of the
//! process CPU time per DE-step (the CPU time is the robust figure on a shared machine: it
//! does not count the time other jobs hold the cores), and the per-stage report of the last run.

use fracas::scene::Scene;
use fracas::{SimOptions, Simulation};
use std::time::Instant;

mod common;
use common::{concrete, cpu_seconds, lcg, median};

/// A cohesive FCC block of about `n` DEs (radii 0.9–1 mm).
pub fn block(n: usize) -> Scene {
    let cells = ((n as f64) / 4.0).cbrt().round().max(1.0) as usize;
    let d = 2e-3; // nearest-neighbour distance
    let a = d * std::f64::consts::SQRT_2; // cubic cell side
    let mut sc = Scene::default();
    let m = sc.add_material(concrete());
    let mut seed = 1u64;
    let mut id = 0;
    for i in 0..cells {
        for j in 0..cells {
            for k in 0..cells {
                for off in [
                    [0.0, 0.0, 0.0],
                    [0.5, 0.5, 0.0],
                    [0.5, 0.0, 0.5],
                    [0.0, 0.5, 0.5],
                ] {
                    let mut p = [
                        (i as f64 + off[0]) * a,
                        (j as f64 + off[1]) * a,
                        (k as f64 + off[2]) * a,
                    ];
                    for c in &mut p {
                        *c += 0.015 * d * (2.0 * lcg(&mut seed) - 1.0);
                    }
                    let row = sc.add_sphere(id, p, 1e-3 * (0.9 + 0.1 * lcg(&mut seed)), m);
                    if lcg(&mut seed) < 0.25 {
                        for c in 0..3 {
                            sc.spheres.vel[row][c] = 0.05 * (2.0 * lcg(&mut seed) - 1.0);
                        }
                    }
                    id += 1;
                }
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
    let one_thread = std::env::args().any(|a| a == "--one-thread");
    let damping: f64 = std::env::args()
        .find_map(|a| {
            a.strip_prefix("--damping=")
                .map(|v| v.parse().expect("--damping=λ: a number"))
        })
        .unwrap_or(0.0);
    let mut with_contacts = block(n);
    with_contacts.settings.damping = damping;
    let mut links_only = with_contacts.clone();
    links_only.settings.contacts = false;
    println!(
        "cohesive block: {} DEs, {} steps, {} repeats, damping {}",
        with_contacts.spheres.len(),
        steps,
        repeats,
        damping
    );
    let mut variants = vec![("links + contact law", &with_contacts, 1usize)];
    if !one_thread {
        variants.push(("links + contact law", &with_contacts, 2));
        variants.push(("links only (contacts off)", &links_only, 1));
    }
    for (label, sc, threads) in variants {
        let (mut wall, mut cpu) = (Vec::new(), Vec::new());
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
            let per = 1e6 / (steps as f64 * sim.de().spheres.len() as f64);
            let (t0, c0) = (Instant::now(), cpu_seconds());
            sim.run(steps).expect("run");
            wall.push(t0.elapsed().as_secs_f64() * per);
            cpu.push((cpu_seconds() - c0) * per / threads as f64);
            let l = sim.de().links();
            report = format!(
                "links per DE {:.2}, intact {}/{}\n{}",
                2.0 * l.len() as f64 / sim.de().spheres.len() as f64,
                l.intact,
                l.len(),
                sim.pipeline()
                    .report((steps + 5) as f64 * sim.de().spheres.len() as f64)
            );
        }
        println!(
            "{label}, threads {threads}: median wall {:.4}, CPU/thread {:.4} us per DE-step (wall: {:.4?})",
            median(wall.clone()),
            median(cpu),
            wall
        );
        println!("{report}");
    }
}
