//! ns per element-step of the FE kernels: T4 elastic and J2, T10 elastic and J2, the
//! Belytschko–Lin–Tsay shell (shell4) with 5 J2 points through the thickness.
//!
//!     cargo bench --bench fe_elements -- [STEPS] [REPEATS] [--threads=1,2] [--scale=1] [--case=T4]
//!
//! Each case is a block (T4: 6·26³ = 105 456 elements, T10: 6·18³ = 34 992, shell4: 300² =
//! 90 000) of steel (E 210 GPa, σ_y 250 MPa, E_t 2.1 GPa for J2) stretched along x at a
//! uniform strain rate (2·10⁻⁴ per step: the J2 points are yielding after the warm-up), energy
//! tracking off. Each repetition builds the run, makes 10 untimed steps, then STEPS timed ones
//! (default 20; REPEATS default 3). Prints the median ns per element-step of the whole step
//! (wall) and of the element stage alone (`finite elements` in the pipeline table), and the
//! pipeline table of the last repetition of each case.

use fracas::laws::solid::{Hardening, SolidMat, J2};
use fracas::scene::fe::{tet_block, ElementKind, FePart, FeScene, ShellProps};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};
use std::time::Instant;

mod common;
use common::median;

fn steel(j2: bool) -> SolidMat {
    let mut m = SolidMat::elastic(7850.0, 210e9, 0.3);
    if j2 {
        m.plasticity = Some(J2 {
            yield_stress: 250e6,
            hardening: Hardening::Linear {
                modulus: 210e9 * 2.1e9 / (210e9 - 2.1e9),
            },
            rate: None,
            erosion_strain: None,
        });
    }
    m
}

/// A square sheet of m × m shell4 elements, 1 m × 1 m, 5 mm thick.
fn sheet(m: usize, mat: SolidMat) -> FeScene {
    let idx = |i: usize, j: usize| (i + (m + 1) * j) as u32;
    let mut nodes = vec![];
    for j in 0..=m {
        for i in 0..=m {
            nodes.push([i as f64 / m as f64, j as f64 / m as f64, 0.0]);
        }
    }
    let mut conn = vec![];
    for j in 0..m {
        for i in 0..m {
            conn.extend([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    FeScene {
        nodes,
        parts: vec![FePart {
            name: "sheet".into(),
            kind: ElementKind::Shell4,
            material: mat,
            connectivity: conn,
            ids: vec![],
            shell: Some(ShellProps {
                thickness: 5e-3,
                points: 5,
                ..ShellProps::default()
            }),
            rigid: None,
        }],
        ..FeScene::default()
    }
}

fn case(kind: ElementKind, j2: bool, scale: f64) -> FeScene {
    let n = |base: f64| ((base * scale.cbrt()).round() as usize).max(2);
    match kind {
        ElementKind::Tet4 => tet_block("b", [0.0; 3], [1.0; 3], [n(26.0); 3], kind, steel(j2)).unwrap(),
        ElementKind::Tet10 => tet_block("b", [0.0; 3], [1.0; 3], [n(18.0); 3], kind, steel(j2)).unwrap(),
        _ => sheet(((300.0 * scale.sqrt()).round() as usize).max(2), steel(j2)),
    }
}

struct Timing {
    elements: usize,
    wall_ns: f64,
    stage_ns: f64,
    table: String,
}

fn time_case(kind: ElementKind, j2: bool, threads: usize, steps: u64, repeats: usize, scale: f64) -> Timing {
    let (mut wall, mut stage) = (vec![], vec![]);
    let mut table = String::new();
    let mut elements = 0;
    for _ in 0..repeats {
        let fe = case(kind, j2, scale);
        elements = fe.parts[0].elements();
        let mut s = Simulation::new(
            Scene {
                fe,
                ..Scene::default()
            },
            SimOptions {
                dt_safety: Some(0.5),
                threads: Some(threads),
                track_energy: false,
                ..SimOptions::default()
            },
        )
        .expect("the block builds");
        // stretching along x at 2e-4 per step (shells: in their plane)
        let rate = 2e-4 / s.dt();
        for i in 0..s.fe().pos.len() {
            let x = s.fe().pos[i];
            s.fe_mut().vel[i] = [rate * (x[0] - 0.5), -0.3 * rate * (x[1] - 0.5), 0.0];
        }
        s.run(10).expect("warm-up");
        let fe_secs = |s: &Simulation| -> f64 {
            s.pipeline()
                .stages
                .iter()
                .filter(|c| c.stage.name() == "finite elements")
                .map(|c| c.seconds)
                .sum()
        };
        let before = fe_secs(&s);
        let t0 = Instant::now();
        s.run(steps).expect("run");
        let per = 1e9 / (steps as f64 * elements as f64);
        wall.push(t0.elapsed().as_secs_f64() * per);
        stage.push((fe_secs(&s) - before) * per);
        if j2 {
            let yielding = s.fe().point_states(0).iter().filter(|p| p.plastic_strain > 0.0).count();
            assert!(yielding > s.fe().point_states(0).len() / 2, "the J2 points yield");
        }
        table = s.pipeline().report(0.0);
    }
    Timing {
        elements,
        wall_ns: median(wall),
        stage_ns: median(stage),
        table,
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let flag = |name: &str| std::env::args().find_map(|a| a.strip_prefix(name).map(String::from));
    let steps: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(20);
    let repeats: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let threads: Vec<usize> = flag("--threads=")
        .map_or(vec![1, 2], |t| t.split(',').map(|x| x.parse().expect("--threads=1,2")).collect());
    let scale: f64 = flag("--scale=").map_or(1.0, |x| x.parse().expect("--scale=S"));
    // --case=TEXT: only the cases whose name contains TEXT
    let only = flag("--case=").unwrap_or_default();
    let cases = [
        ("T4 elastic", ElementKind::Tet4, false, 60.0),
        ("T4 J2", ElementKind::Tet4, true, f64::NAN),
        ("T10 elastic", ElementKind::Tet10, false, 250.0),
        ("T10 J2", ElementKind::Tet10, true, 250.0),
        ("shell4 J2 5 pts", ElementKind::Shell4, true, 250.0),
    ];
    let mut rows = vec![];
    for (name, kind, j2, target) in cases.into_iter().filter(|c| c.0.contains(only.as_str())) {
        for &t in &threads {
            let r = time_case(kind, j2, t, steps, repeats, scale);
            eprintln!("{name}, {t} thread(s):\n{}", r.table);
            rows.push(format!(
                "| {name:<16} | {:>7} | {t:>7} | {:>10.1} | {:>10.1} | {:>6} |",
                r.elements,
                r.stage_ns,
                r.wall_ns,
                if target.is_nan() { "-".to_string() } else { format!("{target}") }
            ));
        }
    }
    println!("steps {steps}, repeats {repeats} (medians); ns per element-step");
    println!("| case             | elements | threads | element stage | whole step | target (1 core) |");
    println!("|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
}
