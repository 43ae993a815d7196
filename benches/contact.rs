//! Cost of the DEs' contact with FE surfaces per step, against the number of faces.
//!
//!     cargo bench --bench contact -- [STEPS] [REPEATS] [--threads=1] [--method=lagrange|penalty]
//!
//! Each case: a fixed square steel plate of m × m shell4 elements (1 m, 5 mm; m = 16, 32, 64:
//! 256 to 4 096 faces) under a layer of m × m steel DEs (R = a quarter of an element), one
//! per element, resting on it under gravity, with Coulomb friction 0.3: every DE is a row in
//! contact at every step (the multipliers' solve coupling the DEs that share nodes). Each
//! repetition builds the run, makes 20 untimed steps, then STEPS timed ones (default 50;
//! REPEATS default 3). Prints, per case, the median ns per face-step of contact detection and of
//! the contact forces, the whole step per face, and the contact's share of the step.
//!
//! Then self-contact (FE–FE): the stability suite's J2 tube (r 30 mm, wall 1 mm, 235 m/s;
//! 48 × 32 and 96 × 64 shell4) crushed to 60 % with self-contact, the whole crush timed
//! (REPEATS times): the same figures per face-step over the crush, and the most rows of a step.

use fracas::laws::contact::FrictMat;
use fracas::laws::solid::SolidMat;
use fracas::scene::contact::{ContactMethod, ContactSpec};
use fracas::scene::fe::{ElementKind, FeCondition, FePart, FeScene, NodeSet, ShellProps};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};
use std::time::Instant;

mod common;
use common::median;

fn scene(m: usize, method: ContactMethod) -> Scene {
    let h = 1.0 / m as f64;
    let (nodes, conn) = fracas::suite::scenes::shell_grid([0.0; 2], 1.0, 1.0, m, m);
    let t = 0.005;
    let fe = FeScene {
        node_sets: vec![NodeSet {
            name: "all".into(),
            nodes: (0..nodes.len() as u32).collect(),
        }],
        nodes,
        parts: vec![FePart {
            name: "plate".into(),
            kind: ElementKind::Shell4,
            material: SolidMat::elastic(7850.0, 210e9, 0.3),
            connectivity: conn,
            ids: vec![],
            shell: Some(ShellProps {
                thickness: t,
                points: 3,
                ..Default::default()
            }),
            rigid: None,
        }],
        conditions: vec![FeCondition::Fix {
            set: "all".into(),
            dofs: 0b11_1111,
        }],
        contact: Some(ContactSpec {
            method,
            friction: 0.3,
            ..ContactSpec::default()
        }),
        ..FeScene::default()
    };
    let mut sc = Scene {
        fe,
        ..Scene::default()
    };
    sc.settings.gravity = [0.0, 0.0, -9.81];
    let ball = sc.add_material(FrictMat {
        name: "ball".into(),
        young: 210e9,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 7850.0,
    });
    let r = 0.25 * h;
    let mut id = 0;
    for j in 0..m {
        for i in 0..m {
            let x = [h * (i as f64 + 0.5), h * (j as f64 + 0.37), r + 0.5 * t];
            sc.add_sphere(id, x, r, ball);
            id += 1;
        }
    }
    sc
}

/// ns per face-step of contact detection, of the contact forces and of the whole `wall` [s]
/// over `faces` face-steps, and the contact's share of the step; the stages' seconds less
/// `before` (empty: from 0).
fn per_face_step(s: &Simulation, before: &[f64], faces: f64, wall: f64) -> (f64, f64, f64, f64) {
    let spent = |name: &str| -> f64 {
        s.pipeline()
            .stages
            .iter()
            .enumerate()
            .filter(|(_, c)| c.stage.name() == name)
            .map(|(k, c)| c.seconds - before.get(k).copied().unwrap_or(0.0))
            .sum()
    };
    let (d, f) = (spent("contact detection"), spent("contact forces"));
    (
        1e9 * d / faces,
        1e9 * f / faces,
        1e9 * wall / faces,
        (d + f) / wall,
    )
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let nums: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let steps = nums.first().copied().unwrap_or(50) as u64;
    let repeats = nums.get(1).copied().unwrap_or(3);
    let opt = |k: &str| {
        args.iter()
            .find_map(|a| a.strip_prefix(k).map(str::to_string))
    };
    let threads: usize = opt("--threads=").and_then(|s| s.parse().ok()).unwrap_or(1);
    let method = match opt("--method=").as_deref() {
        Some("penalty") => ContactMethod::Penalty,
        _ => ContactMethod::Lagrange,
    };
    println!("| faces | DEs | method | detection [ns/face-step] | forces [ns/face-step] | whole step [ns/face-step] | contact share | sweeps |");
    println!("|--:|--:|---|--:|--:|--:|--:|--:|");
    for m in [16, 32, 64] {
        let (mut det, mut frc, mut whole, mut share) = (vec![], vec![], vec![], vec![]);
        let mut sweeps = 0;
        for _ in 0..repeats {
            let mut s = Simulation::new(
                scene(m, method),
                SimOptions {
                    threads: Some(threads),
                    ..SimOptions::default()
                },
            )
            .expect("a valid scene");
            s.run(20).expect("the warm-up runs");
            let before: Vec<f64> = s.pipeline().stages.iter().map(|c| c.seconds).collect();
            let t0 = Instant::now();
            s.run(steps).expect("the timed steps run");
            let wall = t0.elapsed().as_secs_f64();
            let faces = (m * m) as f64 * steps as f64;
            let (d, f, w, c) = per_face_step(&s, &before, faces, wall);
            det.push(d);
            frc.push(f);
            whole.push(w);
            share.push(c);
            sweeps = s.model().contact.report.sweeps;
        }
        println!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} % | {} |",
            m * m,
            m * m,
            method.name(),
            median(det),
            median(frc),
            median(whole),
            100.0 * median(share),
            sweeps
        );
    }
    println!();
    println!("| tube shells | steps | detection [ns/face-step] | forces [ns/face-step] | whole step [ns/face-step] | contact share | most rows |");
    println!("|--:|--:|--:|--:|--:|--:|--:|");
    for (around, along) in [(48, 32), (96, 64)] {
        let (mut det, mut frc, mut whole, mut share) = (vec![], vec![], vec![], vec![]);
        let (mut steps, mut most) = (0, 0);
        for _ in 0..repeats {
            let mut s = Simulation::new(
                fracas::suite::scenes::fe_crushed_tube(around, along),
                SimOptions {
                    threads: Some(threads),
                    dt_safety: Some(0.9),
                    ..SimOptions::default()
                },
            )
            .expect("a valid scene");
            let t0 = Instant::now();
            let end = 0.4 * 0.12 / 235.0;
            steps = 0;
            while s.time() < end {
                s.run(1).expect("the crush runs");
                steps += 1;
                most = most.max(s.model().contact.report.rows);
            }
            let wall = t0.elapsed().as_secs_f64();
            let faces = (around * along) as f64 * steps as f64;
            let (d, f, w, c) = per_face_step(&s, &[], faces, wall);
            det.push(d);
            frc.push(f);
            whole.push(w);
            share.push(c);
        }
        println!(
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.1} % | {} |",
            around * along,
            steps,
            median(det),
            median(frc),
            median(whole),
            100.0 * median(share),
            most
        );
    }
}
