//! µs per DE-step of a reinforced-concrete beam at the paper's scale (~48k DEs: concrete links,
//! steel beam links, steel–concrete links) beside the same beam of plain concrete, one thread,
//! interleaved.
//!
//!     cargo bench --bench rc_beam -- [N_DES] [STEPS] [REPEATS]
//!
//! N_DES sizes the lattice of the plain beam (default 51 000, giving 52 360 DEs, and 49 555 in
//! the reinforced one once the DEs the steel overlaps are out; the paper's beam has 47 878).
//!
//! The beam is 1.2 × 0.15 × 0.2 m (x the span), an FCC lattice of concrete DEs (the spacing set
//! by N_DES, whole cells along each axis, radii 0.45–0.5 of the nearest-neighbour distance,
//! coordinates jittered by ±1.5 %, interaction range 1.2), reinforced by 4 longitudinal bars of 12 mm near the corners and
//! closed stirrups of 8 mm every 0.1 m (cover 20 mm); the concrete DEs the steel overlaps are
//! removed, and the fib MC2010 interface of a C40 bonds the bars. A quarter of the DEs get
//! random velocities (±0.05 m/s) so that every law works (nothing breaks at these amplitudes).
//! Prints, per variant, the medians of the wall and CPU time per DE-step and the per-stage
//! report of the last run.

use fracas::core::vec3::{norm2, sub, V3};
use fracas::laws::interface::InterfaceMat;
use fracas::scene::{InterfaceSpec, Scene};
use fracas::{SimOptions, Simulation};
use std::time::Instant;

mod common;
use common::{concrete, cpu_seconds, lcg, median, steel};

const SIZE: V3 = [1.2, 0.15, 0.2];

/// The bars' polylines and diameters: 4 longitudinal bars, stirrups every 0.1 m.
fn layout() -> Vec<(Vec<V3>, f64)> {
    let (cover, dl, ds) = (0.02, 0.012, 0.008);
    let [l, b, h] = SIZE;
    let mut bars = Vec::new();
    // longitudinal bars inside the stirrups, 1 mm clear of them
    let off = cover + ds + 0.001 + 0.5 * dl;
    for (y, z) in [
        (off, off),
        (b - off, off),
        (off, h - off),
        (b - off, h - off),
    ] {
        bars.push((vec![[cover, y, z], [l - cover, y, z]], dl));
    }
    let (y0, y1, z0, z1) = (
        cover + 0.5 * ds,
        b - cover - 0.5 * ds,
        cover + 0.5 * ds,
        h - cover - 0.5 * ds,
    );
    let mut x = 0.05;
    while x < l - 0.04 {
        bars.push((
            vec![
                [x, y0, z0],
                [x, y1, z0],
                [x, y1, z1],
                [x, y0, z1],
                [x, y0, z0],
            ],
            ds,
        ));
        x += 0.1;
    }
    bars
}

/// The beam of about `n` DEs, reinforced or of plain concrete.
fn beam(n: usize, reinforced: bool) -> Scene {
    let [l, b, h] = SIZE;
    // FCC: n = 4·V/a³ (a the cubic cell, √2 × the nearest-neighbour distance), each axis
    // rounded to whole cells
    let a0 = (4.0 * l * b * h / n as f64).cbrt();
    let cells = [l, b, h].map(|x| (x / a0).round().max(1.0) as usize);
    let a = [
        l / cells[0] as f64,
        b / cells[1] as f64,
        h / cells[2] as f64,
    ];
    let dn = a0 / std::f64::consts::SQRT_2;
    let mut sc = Scene::default();
    let m = sc.add_material(concrete());
    let s = sc.add_material(steel());
    // the steel first (in a scratch scene), to remove the concrete it overlaps
    let mut bars = Scene::default();
    bars.add_material(concrete());
    let bs = bars.add_material(steel());
    if reinforced {
        for (k, (pts, d)) in layout().iter().enumerate() {
            bars.add_bar(1_000_000 + 10_000 * k as u64, pts, *d, bs)
                .expect("a valid bar");
        }
    }
    let mut seed = 1u64;
    let mut id = 0;
    for i in 0..cells[0] {
        for j in 0..cells[1] {
            for k in 0..cells[2] {
                for off in [
                    [0.25, 0.25, 0.25],
                    [0.75, 0.75, 0.25],
                    [0.75, 0.25, 0.75],
                    [0.25, 0.75, 0.75],
                ] {
                    let mut p = [
                        (i as f64 + off[0]) * a[0],
                        (j as f64 + off[1]) * a[1],
                        (k as f64 + off[2]) * a[2],
                    ];
                    for c in &mut p {
                        *c += 0.015 * dn * (2.0 * lcg(&mut seed) - 1.0);
                    }
                    let r = 0.5 * dn * (0.9 + 0.1 * lcg(&mut seed));
                    let free = bars
                        .spheres
                        .pos
                        .iter()
                        .zip(&bars.spheres.radius)
                        .all(|(q, rs)| norm2(sub(*q, p)) >= (r + rs) * (r + rs));
                    if free {
                        sc.add_sphere(id, p, r, m);
                        id += 1;
                    }
                }
            }
        }
    }
    if reinforced {
        for (k, (pts, d)) in layout().iter().enumerate() {
            sc.add_bar(1_000_000 + 10_000 * k as u64, pts, *d, s)
                .expect("a valid bar");
        }
        sc.interfaces.push(InterfaceSpec {
            steel: s,
            concrete: m,
            law: InterfaceMat::default_for(40e6, 0.012),
        });
    }
    for row in 0..sc.spheres.len() {
        if lcg(&mut seed) < 0.25 {
            for c in 0..3 {
                sc.spheres.vel[row][c] = 0.05 * (2.0 * lcg(&mut seed) - 1.0);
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
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(51_000);
    let steps: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(100);
    let repeats: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(3);
    let scenes = [
        ("reinforced", beam(n, true)),
        ("plain concrete", beam(n, false)),
    ];
    let mut wall = vec![Vec::new(); 2];
    let mut cpu = vec![Vec::new(); 2];
    let mut reports = vec![String::new(); 2];
    for _ in 0..repeats {
        for (v, (_, sc)) in scenes.iter().enumerate() {
            let opts = SimOptions {
                threads: Some(1),
                track_energy: false,
                ..Default::default()
            };
            let mut sim = Simulation::new(sc.clone(), opts).expect("a valid beam");
            sim.run(5).expect("warm-up");
            let per = 1e6 / (steps as f64 * sim.de().spheres.len() as f64);
            let (t0, c0) = (Instant::now(), cpu_seconds());
            sim.run(steps).expect("run");
            wall[v].push(t0.elapsed().as_secs_f64() * per);
            cpu[v].push((cpu_seconds() - c0) * per);
            let steel = sim
                .de()
                .spheres
                .material
                .iter()
                .filter(|&&m| m == 1)
                .count();
            reports[v] = format!(
                "{} DEs ({steel} steel), dt {:.3e} s; concrete links {} ({:.2} per concrete DE), beam links {}, steel-concrete links {} ({:.1} per steel DE); intact {}/{}/{}\n{}",
                sim.de().spheres.len(),
                sim.dt(),
                sim.de().links().len(),
                2.0 * sim.de().links().len() as f64 / (sim.de().spheres.len() - steel) as f64,
                sim.de().beams().len(),
                sim.de().interfaces().len(),
                sim.de().interfaces().len() as f64 / steel.max(1) as f64,
                sim.de().links().intact,
                sim.de().beams().intact,
                sim.de().interfaces().intact,
                sim.pipeline().report((steps + 5) as f64 * sim.de().spheres.len() as f64)
            );
        }
    }
    println!(
        "RC beam {:?} m, {steps} steps, {repeats} repeats interleaved, 1 thread",
        SIZE
    );
    for (v, (label, _)) in scenes.iter().enumerate() {
        println!(
            "{label}: median wall {:.4}, CPU {:.4} us per DE-step (wall: {:.4?})\n{}",
            median(wall[v].clone()),
            median(cpu[v].clone()),
            wall[v],
            reports[v]
        );
    }
    println!(
        "reinforced / plain (wall medians): {:.3}",
        median(wall[0].clone()) / median(wall[1].clone())
    );
}
