//! Domain decomposition (src/parallel): the cohesive block hit at 200 m/s run on 2, 3 and 4
//! ranks (threads of this process, `ThreadComm`) gives the serial run's positions,
//! velocities and angular velocities bit for bit, and the same ruptures; the DEs migrate
//! between the sub-domains on the way (the fragments cross the borders).

use crate::common;
use crate::common::impact_scene;
use fracas::de::links::Crack;
use fracas::parallel::distributed::{Distributed, Stats};
use fracas::parallel::ThreadComm;
use fracas::state::spheres::Spheres;
use fracas::{SimOptions, Simulation};

const STEPS: u64 = 1200;

fn opts() -> SimOptions {
    SimOptions {
        track_energy: false,
        threads: Some(1),
        ..Default::default()
    }
}

/// The gathered DEs, the ruptures in (step, ids) order and the links' (intact, held) counts.
type Outcome = (Spheres, Vec<Crack>, [usize; 2]);

fn outcome(sim: &Simulation) -> Outcome {
    let l = sim.de().links();
    let mut cracks = l.cracks.to_vec();
    cracks.sort_by_key(|c| (c.step, c.ids));
    (sim.de().spheres.clone(), cracks, [l.intact, l.len()])
}

fn serial() -> Outcome {
    let (sc, _) = impact_scene(200.0, 0.2);
    let mut sim = Simulation::new(sc, opts()).unwrap();
    sim.run(STEPS).unwrap();
    outcome(&sim)
}

fn distributed(np: usize) -> (Outcome, Vec<Stats>) {
    distributed_with(np, fracas::parallel::distributed::Rebalance::default())
}

fn distributed_with(
    np: usize,
    rebalance: fracas::parallel::distributed::Rebalance,
) -> (Outcome, Vec<Stats>) {
    let handles: Vec<_> = ThreadComm::world(np)
        .into_iter()
        .map(|comm| {
            std::thread::spawn(move || {
                let (sc, _) = impact_scene(200.0, 0.2);
                let global = Simulation::new(sc, opts()).unwrap();
                let mut d = Distributed::new(&global, comm, opts()).unwrap();
                d.set_rebalance(rebalance);
                drop(global);
                d.run(STEPS).unwrap();
                let g = d.gather_simulation().unwrap().map(|sim| outcome(&sim));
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
    (result.unwrap(), stats)
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|x| x.map(f64::to_bits)).collect()
}

#[test]
fn impact_is_bit_identical_on_1_to_4_ranks() {
    let (s1, c1, n1) = serial();
    assert!(c1.len() > 100, "the impact breaks links: {}", c1.len());
    for np in 2..=4 {
        let ((s, c, n), stats) = distributed(np);
        // broken links whose DEs flew apart are held by no rank, yet gathered
        assert_eq!(n, n1, "np {np}: links (intact, held)");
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
                    let mut cracks = sim.de().links().cracks.to_vec();
                    cracks.sort_by_key(|c| (c.step, c.ids));
                    (sim.de().spheres.clone(), cracks)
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
fn repartitions_forced_mid_run_keep_the_bits() {
    let (s1, c1, n1) = serial();
    // threshold 0 on the measured time: new cuts at every decomposition 300 steps after the last
    let force = fracas::parallel::distributed::Rebalance {
        threshold: 0.0,
        min_interval: 300,
        measure: fracas::parallel::distributed::Imbalance::Time,
    };
    let ((s, c, n), stats) = distributed_with(3, force);
    assert!(
        stats[0].repartitions >= 3,
        "repartitions: {}",
        stats[0].repartitions
    );
    assert_eq!(bits(&s.pos), bits(&s1.pos), "positions");
    assert_eq!(bits(&s.vel), bits(&s1.vel), "velocities");
    assert_eq!(c.len(), c1.len(), "ruptures");
    assert_eq!(n, n1, "links (intact, held)");
    eprintln!(
        "np 3 with {} forced repartitions: bit-identical to serial after {STEPS} steps",
        stats[0].repartitions
    );
}

#[test]
fn checkpoint_written_on_2_ranks_resumes_on_3_bit_identical() {
    let (s1, c1, _) = serial();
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

/// A cloud of frictional spheres drifting at 10 m/s along x (with random motions that make
/// them collide) crosses the first RCB cut: every DE ends on one side.
fn drifting_cloud() -> fracas::Scene {
    let mut sc = fracas::Scene::default();
    let m = sc.add_material(fracas::laws::contact::FrictMat {
        name: "glass".into(),
        young: 1e8,
        poisson: 0.3,
        friction_angle: 0.4,
        density: 2600.0,
    });
    let r = 0.005;
    let mut seed = 7u64;
    let mut id = 0;
    for i in 0..20 {
        for j in 0..8 {
            for k in 0..8 {
                let p = [i as f64 * 2.2 * r, j as f64 * 2.2 * r, k as f64 * 2.2 * r];
                let row = sc.add_sphere(id, p, r * (0.9 + 0.1 * common::lcg(&mut seed)), m);
                sc.spheres.vel[row] =
                    [10.0, 0.0, 0.0].map(|v| v + 2.0 * (2.0 * common::lcg(&mut seed) - 1.0));
                id += 1;
            }
        }
    }
    sc.settings.dt = Some(1e-5);
    sc
}

fn drift(
    np: usize,
    rebalance: fracas::parallel::distributed::Rebalance,
    steps: u64,
) -> (Spheres, Vec<(Stats, f64)>) {
    let handles: Vec<_> = ThreadComm::world(np)
        .into_iter()
        .map(|comm| {
            std::thread::spawn(move || {
                let global = Simulation::new(drifting_cloud(), opts()).unwrap();
                let mut d = Distributed::new(&global, comm, opts()).unwrap();
                d.set_rebalance(rebalance);
                d.run(steps).unwrap();
                let imb = d.imbalance();
                let g = d
                    .gather_simulation()
                    .unwrap()
                    .map(|s| s.de().spheres.clone());
                (g, (d.stats(), imb))
            })
        })
        .collect();
    let mut out = (None, Vec::new());
    for h in handles {
        let (g, s) = h.join().unwrap();
        out.1.push(s);
        if g.is_some() {
            out.0 = g;
        }
    }
    (out.0.unwrap(), out.1)
}

#[test]
fn rebalancing_follows_a_drifting_cloud_and_keeps_the_bits() {
    use fracas::parallel::distributed::Rebalance;
    let steps = 1500;
    let mut sim = Simulation::new(drifting_cloud(), opts()).unwrap();
    sim.run(steps).unwrap();
    let contacts = sim.de().contact_count().0;
    let never = Rebalance {
        threshold: f64::INFINITY,
        ..Default::default()
    };
    let (s_fixed, st_fixed) = drift(2, never, steps);
    let (s_bal, st_bal) = drift(
        2,
        Rebalance {
            threshold: 1.2,
            min_interval: 100,
            ..Default::default()
        },
        steps,
    );
    // the same on the measured compute time (the cuts may vary between runs, the bits not)
    let timed = Rebalance {
        measure: fracas::parallel::distributed::Imbalance::Time,
        ..Default::default()
    };
    let (s_timed, st_timed) = drift(2, timed, steps);
    assert!(
        st_timed[0].0.repartitions >= 1,
        "the time imbalance of an emptied sub-domain triggers a cut"
    );
    for (s, what) in [
        (&s_fixed, "fixed cuts"),
        (&s_bal, "rebalanced"),
        (&s_timed, "rebalanced on time"),
    ] {
        assert_eq!(
            bits(&s.pos),
            bits(&sim.de().spheres.pos),
            "{what}: positions"
        );
        assert_eq!(
            bits(&s.vel),
            bits(&sim.de().spheres.vel),
            "{what}: velocities"
        );
    }
    let (imb_fixed, imb_bal) = (st_fixed[0].1, st_bal[0].1);
    let owned = |st: &[(Stats, f64)]| st.iter().map(|s| s.0.owned).collect::<Vec<_>>();
    eprintln!(
        "drifting cloud, 2 ranks, {steps} steps ({contacts} contacts at the end): fixed cuts: owned {:?}, load max/mean {imb_fixed:.3}; \
         rebalanced: {} repartitions, owned {:?}, load max/mean {imb_bal:.3} (right after the last cut {:.3})",
        owned(&st_fixed),
        st_bal[0].0.repartitions,
        owned(&st_bal),
        st_bal[0].0.imbalance_after_repartition
    );
    assert!(
        imb_fixed > 1.8,
        "the cloud left one sub-domain: {imb_fixed}"
    );
    assert!(st_bal[0].0.repartitions >= 1);
    assert!(imb_bal < 1.2, "rebalanced load max/mean {imb_bal}");
}

#[test]
fn energy_accounts_add_up_over_the_ranks() {
    let with_energy = || SimOptions {
        track_energy: true,
        threads: Some(1),
        ..Default::default()
    };
    let mut serial = Simulation::new(impact_scene(200.0, 0.2).0, with_energy()).unwrap();
    serial.run(STEPS).unwrap();
    let e1 = serial.energy();
    for np in [2, 3] {
        let handles: Vec<_> = ThreadComm::world(np)
            .into_iter()
            .map(|comm| {
                std::thread::spawn(move || {
                    let global =
                        Simulation::new(impact_scene(200.0, 0.2).0, with_energy()).unwrap();
                    let mut d = Distributed::new(&global, comm, with_energy()).unwrap();
                    d.run(STEPS).unwrap();
                    d.energy()
                })
            })
            .collect();
        let e: Vec<fracas::Energy> = handles.into_iter().map(|h| h.join().unwrap()).collect();
        assert!(
            e.windows(2).all(|w| w[0] == w[1]),
            "every rank reports the same accounts"
        );
        let e = e[0];
        let scale = e1.kinetic_trans + e1.kinetic_rot + e1.elastic + e1.friction + e1.fracture;
        for (name, a, b) in [
            (
                "kinetic",
                e.kinetic_trans + e.kinetic_rot,
                e1.kinetic_trans + e1.kinetic_rot,
            ),
            ("elastic", e.elastic, e1.elastic),
            ("friction", e.friction, e1.friction),
            ("fracture", e.fracture, e1.fracture),
            ("damping", e.damping, e1.damping),
            ("initial", e.initial, e1.initial),
        ] {
            assert!(
                (a - b).abs() <= 1e-12 * scale,
                "np {np}: {name} {a} vs serial {b}"
            );
        }
        assert!(
            (e.balance_error() - e1.balance_error()).abs() <= 1e-9,
            "np {np}: balance {} vs {}",
            e.balance_error(),
            e1.balance_error()
        );
        eprintln!(
            "np {np}: kinetic {:.6e} J, elastic {:.6e}, friction {:.6e}, fracture {:.6e}; balance error {:.3e} (serial {:.3e})",
            e.kinetic_trans + e.kinetic_rot,
            e.elastic,
            e.friction,
            e.fracture,
            e.balance_error(),
            e1.balance_error()
        );
    }
}

/// Positions, velocities, angular velocities, and the bar bonds' states and rupture logs.
type BarRun = (
    Spheres,
    Vec<fracas::laws::steel::BeamState>,
    Vec<fracas::laws::interface::InterfaceBondState>,
    usize,
    usize,
);

fn bar_run(sim: &Simulation) -> BarRun {
    (
        sim.de().spheres.clone(),
        sim.de().beams().state.clone(),
        sim.de().interfaces().state.clone(),
        sim.de().beams().breaks.len(),
        sim.de().interfaces().breaks.len(),
    )
}

#[test]
fn reinforced_impact_is_bit_identical_on_1_to_3_ranks() {
    let steps = 1500;
    let (sc, _) = common::reinforced_impact_scene(200.0);
    let mut sim = Simulation::new(sc, opts()).unwrap();
    let (n_beams, n_interfaces) = (sim.de().beams().len(), sim.de().interfaces().len());
    sim.run(steps).unwrap();
    let serial = bar_run(&sim);
    let plastic = serial
        .1
        .iter()
        .filter(|s| s.eps_p != 0.0 || s.hardened.iter().any(|&h| h > 0.0))
        .count();
    let slipped = serial.2.iter().filter(|s| s.law.kappa > 0.0).count();
    eprintln!(
        "serial: dt {:.3e} s, {n_beams} beam links ({plastic} yielded, {} broken), {n_interfaces} interface links ({slipped} slipped, {} broken), max |Ft| {:.3e} N",
        sim.dt(),
        serial.3,
        serial.4,
        serial.2.iter().map(|s| fracas::core::vec3::norm2(s.law.shear).sqrt()).fold(0.0, f64::max)
    );
    let stress = serial.1.iter().map(|s| s.stress.abs()).fold(0.0, f64::max);
    eprintln!("  largest bar stress {:.1} MPa", stress / 1e6);
    assert!(
        stress > 1e6 && plastic + slipped + serial.4 > 0,
        "the impact loads the bars, and some bond yields, slips or breaks"
    );
    for np in 2..=3 {
        let handles: Vec<_> = ThreadComm::world(np)
            .into_iter()
            .map(|comm| {
                std::thread::spawn(move || {
                    let (sc, _) = common::reinforced_impact_scene(200.0);
                    let global = Simulation::new(sc, opts()).unwrap();
                    let mut d = Distributed::new(&global, comm, opts()).unwrap();
                    drop(global);
                    d.run(steps).unwrap();
                    (
                        d.gather_simulation().unwrap().map(|s| bar_run(&s)),
                        d.stats(),
                    )
                })
            })
            .collect();
        let mut got = None;
        let mut stats = Vec::new();
        for h in handles {
            let (g, s) = h.join().unwrap();
            stats.push(s);
            got = got.or(g);
        }
        let (s, beams, interfaces, nb, ni) = got.unwrap();
        assert_eq!(bits(&s.pos), bits(&serial.0.pos), "np {np}: positions");
        assert_eq!(bits(&s.vel), bits(&serial.0.vel), "np {np}: velocities");
        assert_eq!(
            bits(&s.ang_vel),
            bits(&serial.0.ang_vel),
            "np {np}: angular velocities"
        );
        assert!(beams == serial.1, "np {np}: beam link states");
        assert!(interfaces == serial.2, "np {np}: interface link states");
        assert_eq!((nb, ni), (serial.3, serial.4), "np {np}: the same ruptures");
        eprintln!(
            "np {np}: bit-identical to serial after {steps} steps; {n_beams} beam links ({plastic} yielded, {nb} broken), \
             {n_interfaces} interface links ({slipped} slipped, {ni} broken); decompositions {}, DEs migrated {}",
            stats[0].decompositions,
            stats.iter().map(|s| s.migrated_in).sum::<u64>()
        );
    }
}

/// The time step adapted as a heap forms (the stability checks of every rank combined):
/// the same dt at every step and the same bits on 1, 2 and 3 ranks, across a restart too.
#[test]
fn an_adapting_time_step_keeps_the_bits_on_1_to_3_ranks_and_across_a_restart() {
    const N: u64 = 1500;
    let serial = {
        let mut sim = Simulation::new(common::drop_into_box(), opts()).unwrap();
        let dt0 = sim.dt();
        sim.run(N).unwrap();
        assert!(
            sim.dt() < 0.8 * dt0,
            "dt adapted: {dt0:e} -> {:e}",
            sim.dt()
        );
        (sim.dt(), sim.de().spheres.clone())
    };
    let dir = std::env::temp_dir().join(format!("fracas-dist-dt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ck = dir.join("half.fracas");
    // np 1, 2, 3 whole; then np 2 to a checkpoint and np 3 from it
    for (np, from, steps, save) in [
        (1, None, N, None),
        (2, None, N, None),
        (3, None, N, None),
        (2, None, N / 2 + 7, Some(ck.clone())),
        (3, Some(ck.clone()), N - N / 2 - 7, None),
    ] {
        let handles: Vec<_> = ThreadComm::world(np)
            .into_iter()
            .map(|comm| {
                let (from, save) = (from.clone(), save.clone());
                std::thread::spawn(move || {
                    let global = match &from {
                        Some(ck) => fracas::io::checkpoint::read_checkpoint(ck, Some(1)).unwrap(),
                        None => Simulation::new(common::drop_into_box(), opts()).unwrap(),
                    };
                    let mut d = Distributed::new(&global, comm, opts()).unwrap();
                    drop(global);
                    d.run(steps).unwrap();
                    let g = d.gather_simulation().unwrap();
                    if let (Some(sim), Some(path)) = (&g, &save) {
                        fracas::io::checkpoint::write_checkpoint(sim, path).unwrap();
                    }
                    g.map(|sim| (sim.dt(), sim.de().spheres.clone()))
                })
            })
            .collect();
        let got = handles
            .into_iter()
            .filter_map(|h| h.join().unwrap())
            .next()
            .unwrap();
        if save.is_some() {
            continue;
        }
        assert_eq!(got.0.to_bits(), serial.0.to_bits(), "np {np}: dt");
        assert_eq!(bits(&got.1.pos), bits(&serial.1.pos), "np {np}: positions");
        assert_eq!(bits(&got.1.vel), bits(&serial.1.vel), "np {np}: velocities");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
