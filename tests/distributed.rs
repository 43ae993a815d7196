//! Domain decomposition (src/parallel): the cohesive block hit at 200 m/s run on 2, 3 and 4
//! ranks (threads of this process, `ThreadComm`) gives the serial run's positions,
//! velocities and angular velocities bit for bit, and the same ruptures; the DEs migrate
//! between the sub-domains on the way (the fragments cross the borders).

mod common;
use common::impact_scene;
use fracas::links::Crack;
use fracas::parallel::distributed::{Distributed, Stats};
use fracas::parallel::ThreadComm;
use fracas::scene::Spheres;
use fracas::{SimOptions, Simulation};

const STEPS: u64 = 1200;

fn opts() -> SimOptions {
    SimOptions {
        track_energy: false,
        threads: Some(1),
        ..Default::default()
    }
}

fn serial() -> (Spheres, Vec<Crack>) {
    let (sc, _) = impact_scene(200.0, 0.2);
    let mut sim = Simulation::new(sc, opts()).unwrap();
    sim.run(STEPS).unwrap();
    let mut cracks = sim.cracks().to_vec();
    cracks.sort_by_key(|c| (c.step, c.ids));
    (sim.spheres.clone(), cracks)
}

fn distributed(np: usize) -> (Spheres, Vec<Crack>, Vec<Stats>) {
    let handles: Vec<_> = ThreadComm::world(np)
        .into_iter()
        .map(|comm| {
            std::thread::spawn(move || {
                let (sc, _) = impact_scene(200.0, 0.2);
                let global = Simulation::new(sc, opts()).unwrap();
                let mut d = Distributed::new(&global, comm, opts()).unwrap();
                drop(global);
                d.run(STEPS).unwrap();
                let g = d.gather_simulation().unwrap().map(|sim| {
                    let mut cracks = sim.cracks().to_vec();
                    cracks.sort_by_key(|c| (c.step, c.ids));
                    (sim.spheres.clone(), cracks)
                });
                (g, d.stats())
            })
        })
        .collect();
    let mut stats = Vec::new();
    let mut result = None;
    for h in handles {
        let (g, s) = h.join().unwrap();
        stats.push(s);
        if let Some(g) = g {
            result = Some(g);
        }
    }
    let (sp, cracks) = result.unwrap();
    (sp, cracks, stats)
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|x| x.map(f64::to_bits)).collect()
}

#[test]
fn impact_is_bit_identical_on_1_to_4_ranks() {
    let (s1, c1) = serial();
    assert!(c1.len() > 100, "the impact breaks links: {}", c1.len());
    for np in 2..=4 {
        let (s, c, stats) = distributed(np);
        assert_eq!(s.id, s1.id, "np {np}: every DE once, in global order");
        let first_diff = (0..s1.len()).find(|&i| s.pos[i] != s1.pos[i] || s.vel[i] != s1.vel[i]);
        assert_eq!(
            bits(&s.pos),
            bits(&s1.pos),
            "np {np}: positions (first difference at row {first_diff:?})"
        );
        assert_eq!(bits(&s.vel), bits(&s1.vel), "np {np}: velocities");
        assert_eq!(
            bits(&s.ang_vel),
            bits(&s1.ang_vel),
            "np {np}: angular velocities"
        );
        let key = |v: &[Crack]| {
            v.iter()
                .map(|c| {
                    (
                        c.step,
                        c.ids,
                        c.mode == fracas::laws::concrete::Rupture::Shear,
                    )
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(
            key(&c),
            key(&c1),
            "np {np}: the same ruptures at the same steps"
        );
        let migrated: u64 = stats.iter().map(|s| s.migrated_in).sum();
        let owned: usize = stats.iter().map(|s| s.owned).sum();
        assert_eq!(owned, s1.len(), "np {np}: every DE owned once");
        eprintln!(
            "np {np}: bit-identical after {STEPS} steps, {} ruptures; decompositions {}, DEs migrated {migrated}, \
             owned {:?}, ghosts {:?}, halo {:.3e} m, ghost bytes/step/rank {:?}",
            c.len(),
            stats[0].decompositions,
            stats.iter().map(|s| s.owned).collect::<Vec<_>>(),
            stats.iter().map(|s| s.ghosts).collect::<Vec<_>>(),
            stats[0].halo,
            stats.iter().map(|s| s.ghost_bytes / STEPS).collect::<Vec<_>>(),
        );
        if np >= 2 {
            assert!(migrated > 0, "np {np}: fragments crossed a border");
        }
    }
}

/// Runs `steps` on `np` ranks from `start` (a checkpoint path, or the impact scene); writes the
/// gathered state to `save` if given; returns the gathered spheres and cracks.
fn leg(
    np: usize,
    start: Option<std::path::PathBuf>,
    steps: u64,
    save: Option<std::path::PathBuf>,
) -> (Spheres, Vec<Crack>) {
    let handles: Vec<_> = ThreadComm::world(np)
        .into_iter()
        .map(|comm| {
            let (start, save) = (start.clone(), save.clone());
            std::thread::spawn(move || {
                let global = match &start {
                    Some(p) => fracas::io::checkpoint::read_checkpoint(p, Some(1)).unwrap(),
                    None => Simulation::new(impact_scene(200.0, 0.2).0, opts()).unwrap(),
                };
                let mut d = Distributed::new(&global, comm, opts()).unwrap();
                drop(global);
                d.run(steps).unwrap();
                d.gather_simulation().unwrap().map(|sim| {
                    if let Some(p) = &save {
                        fracas::io::checkpoint::write_checkpoint(&sim, p).unwrap();
                    }
                    let mut cracks = sim.cracks().to_vec();
                    cracks.sort_by_key(|c| (c.step, c.ids));
                    (sim.spheres.clone(), cracks)
                })
            })
        })
        .collect();
    handles
        .into_iter()
        .filter_map(|h| h.join().unwrap())
        .next()
        .unwrap()
}

#[test]
fn checkpoint_written_on_2_ranks_resumes_on_3_bit_identical() {
    let (s1, c1) = serial();
    let dir = std::env::temp_dir().join(format!("fracas-dist-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ck = dir.join("np2.fracas");
    let (_, c_half) = leg(2, None, STEPS / 2, Some(ck.clone()));
    assert!(!c_half.is_empty(), "links broke before the checkpoint");
    let (s, c) = leg(3, Some(ck), STEPS - STEPS / 2, None);
    assert_eq!(
        bits(&s.pos),
        bits(&s1.pos),
        "positions after the np 2 → 3 restart"
    );
    assert_eq!(
        bits(&s.vel),
        bits(&s1.vel),
        "velocities after the np 2 → 3 restart"
    );
    let key = |v: &[Crack]| v.iter().map(|c| (c.step, c.ids)).collect::<Vec<_>>();
    assert_eq!(key(&c), key(&c1), "the same ruptures");
    eprintln!("np 2 → checkpoint at step {} ({} ruptures) → np 3: bit-identical to serial at step {STEPS}", STEPS / 2, c_half.len());
    std::fs::remove_dir_all(&dir).unwrap();
}
