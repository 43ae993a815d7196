//! µs per DE-step of a granular heap at rest (frictional contacts only), from a checkpoint.
//!
//!     cargo bench --bench settled_heap -- CHECKPOINT [STEPS] [REPEATS] [--threads=T] [--energy]
//!
//! CHECKPOINT is a `fracas run` checkpoint of a poured heap that has come to rest, e.g. the
//! scene of `benches/pour_vs_yade.py` (20 000 spheres, radii 4 mm ± 30 %, FrictMat, damping 0.2,
//! five walls) run until its kinetic energy stops falling. Each repetition resumes the same
//! state (on T threads, default 1; energy tracking off unless `--energy`), makes 5 untimed steps
//! and then STEPS timed ones (default 200; REPEATS default 3). Prints the median wall and CPU
//! time per DE-step, the candidate pairs and contacts in force, and the per-stage report of
//! the last repetition. Under `valgrind --tool=callgrind` it gives the instruction counts of
//! the stages (their functions' inclusive costs).

use fracas::io::checkpoint::read_checkpoint;
use fracas::Simulation;
use std::path::Path;
use std::time::Instant;

mod common;
use common::{cpu_seconds, median};

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let flag = |name: &str| std::env::args().find_map(|a| a.strip_prefix(name).map(String::from));
    let path = args
        .first()
        .expect("usage: settled_heap CHECKPOINT [STEPS] [REPEATS] [--threads=T] [--energy]");
    let steps: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let repeats: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(3);
    let threads: usize = flag("--threads=").map_or(1, |t| t.parse().expect("--threads=T"));
    let energy = std::env::args().any(|a| a == "--energy");
    let saved = read_checkpoint(Path::new(path), Some(threads)).expect("a checkpoint");
    let n = saved.de().spheres.len();
    let counts: Vec<[u32; 2]> = (0..n).map(|k| saved.de().row(k).link_counts).collect();
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    let mut report = String::new();
    for _ in 0..repeats {
        let mut run = saved.run_state();
        run.track_energy = energy;
        let mut sim = Simulation::resume(
            saved.to_scene(),
            &counts,
            saved.de().records(),
            run,
            Some(threads),
            true,
        )
        .expect("the checkpoint resumes");
        sim.run(5).expect("warm-up");
        let per = 1e6 / (steps as f64 * n as f64);
        let (t0, c0) = (Instant::now(), cpu_seconds());
        sim.run(steps).expect("run");
        wall.push(t0.elapsed().as_secs_f64() * per);
        cpu.push((cpu_seconds() - c0) * per / threads as f64);
        let (spheres, walls) = sim.de().contact_count();
        report = format!(
            "{n} DEs, {} candidate pairs, contacts in force {spheres} + {walls} with walls\n{}",
            sim.de().candidate_count(),
            sim.pipeline().report((steps + 5) as f64 * n as f64)
        );
    }
    println!(
        "settled heap, threads {threads}, energy {energy}: median wall {:.4}, CPU/thread {:.4} us \
         per DE-step (wall: {:.4?})",
        median(wall.clone()),
        median(cpu),
        wall
    );
    println!("{report}");
}
