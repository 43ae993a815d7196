//! The finite elements in the engine: wave speed and energy of tetrahedral bars, the patch test
//! on a distorted mesh, conditions, bit-identical threads and restarts of a mixed DE + FE
//! scene, named errors.

use fracas::laws::solid::SolidMat;
use fracas::scene::fe::{tet_block, ElementKind, FeCondition, FeScene, History};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};

fn steel() -> SolidMat {
    SolidMat::elastic(7850.0, 210e9, 0.3)
}

fn scene_of(fe: FeScene) -> Scene {
    Scene {
        fe,
        ..Scene::default()
    }
}

fn sim(scene: Scene, threads: usize, safety: f64) -> Simulation {
    Simulation::new(
        scene,
        SimOptions {
            dt_safety: Some(safety),
            threads: Some(threads),
            track_energy: true,
            ..SimOptions::default()
        },
    )
    .unwrap()
}

/// A bar along x, lateral faces held in y and z (uniaxial strain: the front travels at
/// c_d = √((λ+2μ)/ρ)), the x = 0 end pushed at 1 m/s from t = 0; returns the times at which
/// the gauge sections x = 0.3, 0.5, 0.7 m reach half the imposed velocity.
fn arrival_times(kind: ElementKind, cells: usize) -> ([f64; 3], f64) {
    let mut fe = tet_block(
        "bar",
        [0.0; 3],
        [1.0, 0.02, 0.02],
        [cells, 1, 1],
        kind,
        steel(),
    )
    .unwrap();
    for s in ["ymin", "ymax"] {
        fe.conditions.push(FeCondition::Fix {
            set: s.into(),
            dofs: 2,
        });
    }
    for s in ["zmin", "zmax"] {
        fe.conditions.push(FeCondition::Fix {
            set: s.into(),
            dofs: 4,
        });
    }
    fe.conditions.push(FeCondition::Velocity {
        set: "xmin".into(),
        dofs: 1,
        velocity: [1.0, 0.0, 0.0],
        history: History::default(),
    });
    let gauges = [0.3, 0.5, 0.7];
    let nodes: Vec<Vec<usize>> = gauges
        .iter()
        .map(|&g| {
            (0..fe.nodes.len())
                .filter(|&i| (fe.nodes[i][0] - g).abs() < 1e-9)
                .collect()
        })
        .collect();
    let mut s = sim(scene_of(fe), 1, 0.5);
    let mut times = [f64::NAN; 3];
    let mut last = [0.0; 3];
    while times.iter().any(|t| t.is_nan()) {
        s.step().unwrap();
        for (k, ns) in nodes.iter().enumerate() {
            let v = ns.iter().map(|&i| s.fe().vel[i][0]).sum::<f64>() / ns.len() as f64;
            if times[k].is_nan() && v >= 0.5 {
                // linear interpolation between the last two steps (velocities at t − dt/2)
                let t1 = s.time() - 0.5 * s.dt();
                times[k] = t1 - s.dt() * (v - 0.5) / (v - last[k]);
            }
            last[k] = v;
        }
        assert!(s.time() < 1e-3, "no arrival");
    }
    let m = steel().prepare();
    (times, ((m.lambda + 2.0 * m.mu) / m.density).sqrt())
}

#[test]
fn a_wave_crosses_a_t4_bar_at_the_dilatational_speed() {
    let (t, cd) = arrival_times(ElementKind::Tet4, 200);
    let c = 0.4 / (t[2] - t[0]);
    let c_mid = 0.2 / (t[1] - t[0]);
    eprintln!("T4: c = {c:.2} m/s (first half {c_mid:.2}), c_d = {cd:.2}, ratio {:.5}", c / cd);
    assert!((c / cd - 1.0).abs() < 0.01, "{c} vs {cd}");
}

/// The largest |invariant − first| over 10 000 steps of a free T4 bar whose nodes start with
/// the first axial mode's velocity field of amplitude `amplitude` [m/s], relative to the input.
fn bar_energy_drift(amplitude: f64) -> f64 {
    let fe = tet_block(
        "bar",
        [0.0; 3],
        [0.5, 0.05, 0.05],
        [20, 2, 2],
        ElementKind::Tet4,
        steel(),
    )
    .unwrap();
    let dt = 0.5 * sim(scene_of(fe.clone()), 1, 0.5).dt_crit();
    let mut s = Simulation::new(
        scene_of(fe),
        SimOptions {
            dt: Some(dt),
            track_energy: true,
            threads: Some(1),
            ..SimOptions::default()
        },
    )
    .unwrap();
    for i in 0..s.fe().pos.len() {
        let x = s.fe().pos[i][0];
        s.fe_mut().vel[i] = [amplitude * (std::f64::consts::PI * x / 0.5).cos(), 0.0, 0.0];
    }
    s.step().unwrap();
    let e0 = s.energy();
    let input = e0.kinetic_trans + e0.elastic;
    let mut worst = 0.0f64;
    let mut most_elastic = 0.0f64;
    for _ in 0..10_000 {
        s.step().unwrap();
        let e = s.energy();
        worst = worst.max((e.invariant() - e0.invariant()).abs());
        most_elastic = most_elastic.max(e.elastic);
    }
    assert!(most_elastic > 0.5 * input, "the bar deforms: {most_elastic}");
    worst / input
}

#[test]
fn an_elastic_t4_bar_conserves_energy_over_ten_thousand_steps() {
    // strains of about v/c: 2e-6 at 1 cm/s (an elastic wave), 2e-4 at 1 m/s; the hypoelastic
    // update's energy error is of the order of the strain (the ½σ:C⁻¹:σ·dV term), so the
    // drift grows with the amplitude
    let (small, large) = (bar_energy_drift(0.01), bar_energy_drift(1.0));
    eprintln!("T4 bar: worst drift {small:.3e} of the input at 0.01 m/s, {large:.3e} at 1 m/s");
    assert!(small < 1e-6, "drift {small:e} of the input");
}

#[test]
fn a_distorted_t4_mesh_reproduces_a_uniform_strain() {
    let mut fe = tet_block(
        "patch",
        [0.0; 3],
        [1.0, 1.0, 1.0],
        [3, 3, 3],
        ElementKind::Tet4,
        steel(),
    )
    .unwrap();
    // move the interior nodes by up to 0.12 of a cell
    let mut r = 12345u64;
    for x in fe.nodes.iter_mut() {
        if x.iter().all(|&c| c > 1e-9 && c < 1.0 - 1e-9) {
            for c in x.iter_mut() {
                r = r.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                *c += 0.04 * ((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
            }
        }
    }
    let g = [[2e-4, 5e-5, -1e-5], [3e-5, -1e-4, 2e-5], [0.0, 4e-5, 1.5e-4]];
    let mut s = sim(scene_of(fe), 1, 0.5);
    for i in 0..s.fe().pos.len() {
        let x = s.fe().pos[i];
        s.fe_mut().vel[i] = std::array::from_fn(|a| (0..3).map(|b| g[a][b] * x[b]).sum());
    }
    // step 0 makes no increment; step 1's forces take the uniform velocity gradient
    s.step().unwrap();
    // the positions of the next step's forces keep a linear field: give the nodes back their
    // velocities (forces of step 0 are zero), then take step 1's forces
    s.forces().unwrap();
    let pts = s.fe().point_states(0);
    let first = pts[0].stress;
    let mut worst = 0.0f64;
    for p in pts {
        for c in 0..6 {
            worst = worst.max((p.stress[c] - first[c]).abs());
        }
    }
    let big = first.iter().fold(0.0f64, |a, s| a.max(s.abs()));
    eprintln!("patch: stress {first:?}, spread {:.2e} of it", worst / big);
    assert!(big > 0.0 && worst <= 1e-10 * big, "spread {worst:e} of {big:e}");
    // interior nodes feel no net force
    let interior: Vec<usize> = (0..s.fe().pos.len())
        .filter(|&i| s.fe().pos0[i].iter().all(|&c| c > 1e-9 && c < 1.0 - 1e-9))
        .collect();
    let f = &s.fe().force;
    let fmax = f.iter().flat_map(|v| v.iter()).fold(0.0f64, |a, x| a.max(x.abs()));
    for &i in &interior {
        for c in 0..3 {
            assert!(f[i][c].abs() <= 1e-10 * fmax, "node {i}: {:?} of {fmax:e}", f[i]);
        }
    }
}

fn mixed_scene() -> Scene {
    let mut fe = tet_block(
        "block",
        [0.0, 0.0, -0.2],
        [0.1, 0.1, -0.1],
        [4, 4, 4],
        ElementKind::Tet4,
        steel(),
    )
    .unwrap();
    fe.conditions.push(FeCondition::Fix {
        set: "zmin".into(),
        dofs: 7,
    });
    fe.conditions.push(FeCondition::Load {
        set: "zmax".into(),
        force: [1e3, 0.0, -2e3],
        moment: [0.0; 3],
        history: History {
            time: vec![0.0, 1e-5],
            factor: vec![0.0, 1.0],
        },
    });
    let mut scene = scene_of(fe);
    scene.settings.gravity = [0.0, 0.0, -9.81];
    let m = scene.add_material(fracas::laws::contact::FrictMat {
        name: "grain".into(),
        young: 1e8,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    });
    for k in 0..40u64 {
        let x = [
            0.01 * (k % 5) as f64,
            0.01 * ((k / 5) % 4) as f64,
            0.01 * (k / 20) as f64,
        ];
        scene.add_sphere(k, x, 0.0049, m);
    }
    scene
}

#[test]
fn a_mixed_de_and_fe_scene_has_the_same_bits_on_one_and_two_threads_and_after_a_restart() {
    let run = |threads: usize| {
        let mut s = sim(mixed_scene(), threads, 0.5);
        s.run(300).unwrap();
        s
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.fe().pos, b.fe().pos);
    assert_eq!(a.fe().vel, b.fe().vel);
    assert_eq!(a.de().spheres.pos, b.de().spheres.pos);
    assert_eq!(a.energy(), b.energy());
    assert!(a.fe().vel.iter().any(|v| v[2] != 0.0), "the block moves");
    // restart at step 150
    let dir = std::env::temp_dir().join(format!("fracas_fe_ckpt_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("half.ckpt");
    let mut first = sim(mixed_scene(), 1, 0.5);
    first.run(150).unwrap();
    fracas::io::checkpoint::write_checkpoint(&first, &path).unwrap();
    let mut resumed = fracas::io::checkpoint::read_checkpoint(&path, Some(2)).unwrap();
    resumed.run(150).unwrap();
    assert_eq!(resumed.fe().pos, a.fe().pos);
    assert_eq!(resumed.fe().vel, a.fe().vel);
    assert_eq!(resumed.de().spheres.pos, a.de().spheres.pos);
    assert_eq!(resumed.energy(), a.energy());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_finite_elements_get_named_errors() {
    let good = || tet_block("b", [0.0; 3], [1.0; 3], [1, 1, 1], ElementKind::Tet4, steel()).unwrap();
    let err = |fe: FeScene| {
        Simulation::new(scene_of(fe), SimOptions::default())
            .err()
            .expect("refused")
            .to_string()
    };
    let mut fe = good();
    fe.parts[0].connectivity[5] = 99;
    let m = err(fe);
    assert!(m.contains("connectivity") && m.contains("id 2") && m.contains("99"), "{m}");
    let mut fe = good();
    fe.parts[0].connectivity.swap(0, 1);
    let m = err(fe);
    assert!(m.contains("element of id 1") && m.contains("inverted"), "{m}");
    let mut fe = good();
    fe.parts[0].material.poisson = 0.5;
    assert!(err(fe).contains("material.poisson"));
    let mut fe = good();
    fe.conditions.push(FeCondition::Fix {
        set: "nowhere".into(),
        dofs: 1,
    });
    let m = err(fe);
    assert!(m.contains("fix.set") && m.contains("nowhere") && m.contains("xmin"), "{m}");
    let mut fe = good();
    fe.parts[0].kind = ElementKind::Shell4;
    assert!(err(fe).contains("shell"));
}

#[test]
fn an_element_inverted_during_the_run_stops_it_with_its_id_and_time() {
    let mut fe = tet_block("b", [0.0; 3], [0.1; 3], [1, 1, 1], ElementKind::Tet4, steel()).unwrap();
    fe.conditions.push(FeCondition::Fix {
        set: "zmin".into(),
        dofs: 7,
    });
    // the top crushed through the bottom at 2 km/s
    fe.conditions.push(FeCondition::Velocity {
        set: "zmax".into(),
        dofs: 4,
        velocity: [0.0, 0.0, -2000.0],
        history: History::default(),
    });
    let mut s = Simulation::new(scene_of(fe), SimOptions::default()).unwrap();
    let e = match s.run(100_000) {
        Ok(()) => panic!(
            "ran {} steps to t = {:e} s, dt {:e} s, dt_crit {:e} s, top at z = {:?}",
            s.step_count(),
            s.time(),
            s.dt(),
            s.dt_crit(),
            s.fe().pos.iter().map(|x| x[2]).collect::<Vec<_>>()
        ),
        Err(e) => e.to_string(),
    };
    // the guard stops it before the volume reaches zero (its time step collapsing) or when
    // the element inverts within a step
    assert!(e.contains("element failure") && e.contains("part \"b\"") && e.contains("element id") && e.contains("invert"), "{e}");
    assert!(s.time() > 0.0);
}

#[test]
fn a_wave_crosses_a_t10_bar_at_the_dilatational_speed() {
    let (t, cd) = arrival_times(ElementKind::Tet10, 100);
    let c = 0.4 / (t[2] - t[0]);
    eprintln!("T10: c = {c:.2} m/s, c_d = {cd:.2}, ratio {:.5}", c / cd);
    assert!((c / cd - 1.0).abs() < 0.01, "{c} vs {cd}");
}

fn rigid_block(motion: fracas::scene::fe::RigidMotion) -> FeScene {
    let mut fe = tet_block(
        "body",
        [0.0; 3],
        [0.1, 0.05, 0.02],
        [2, 2, 1],
        ElementKind::Tet4,
        steel(),
    )
    .unwrap();
    fe.parts[0].rigid = Some(fracas::scene::fe::RigidSpec {
        motion,
        mass: None,
        centre: None,
        inertia: None,
    });
    fe
}

#[test]
fn a_free_rigid_part_flies_and_spins_as_one_body() {
    use fracas::scene::fe::RigidMotion;
    let w = [3.0, -2.0, 40.0];
    let fe = rigid_block(RigidMotion::Free {
        velocity: [1.0, 0.0, 5.0],
        angular_velocity: w,
    });
    let mut scene = scene_of(fe);
    scene.settings.gravity = [0.0, 0.0, -9.81];
    let mut s = Simulation::new(
        scene,
        SimOptions {
            dt: Some(1e-5),
            track_energy: true,
            threads: Some(1),
            ..SimOptions::default()
        },
    )
    .unwrap();
    let b0 = s.fe().bodies[0].clone();
    let p0 = s.fe().pos.clone();
    let pairs: Vec<(usize, usize)> = (0..p0.len()).flat_map(|i| (0..i).map(move |j| (i, j))).collect();
    let l0 = b0.momentum;
    s.run(20_000).unwrap();
    let b = &s.fe().bodies[0];
    // the centre follows the parabola of its initial velocity (leapfrog: exact for constant g)
    let t = s.time();
    let want = [b0.centre[0] + 1.0 * t, b0.centre[1], b0.centre[2] + 5.0 * t - 0.5 * 9.81 * t * (t + 1e-5)];
    for c in 0..3 {
        assert!((b.centre[c] - want[c]).abs() < 1e-9, "{c}: {:?} vs {want:?}", b.centre);
    }
    // the angular momentum stays, the nodes keep their distances
    for c in 0..3 {
        assert!((b.momentum[c] - l0[c]).abs() <= 1e-12 * l0[2].abs(), "{:?} vs {l0:?}", b.momentum);
    }
    let d = |p: &[[f64; 3]], i: usize, j: usize| {
        (0..3).map(|c| (p[i][c] - p[j][c]).powi(2)).sum::<f64>().sqrt()
    };
    for &(i, j) in &pairs {
        assert!((d(&s.fe().pos, i, j) - d(&p0, i, j)).abs() < 1e-12, "nodes {i} {j}");
    }
    assert_eq!(s.fe().point_states(0)[0].stress, [0.0; 6], "a rigid part has no stress");
    // the energy: gravity and translation exact, the rotation of a body spinning off its
    // principal axes in the explicit update R ← exp(ω·dt)·R: an error of second order in dt
    let error = |dt: f64| {
        let mut scene = scene_of(rigid_block(RigidMotion::Free {
            velocity: [1.0, 0.0, 5.0],
            angular_velocity: w,
        }));
        scene.settings.gravity = [0.0, 0.0, -9.81];
        let mut s = Simulation::new(
            scene,
            SimOptions {
                dt: Some(dt),
                track_energy: true,
                threads: Some(1),
                ..SimOptions::default()
            },
        )
        .unwrap();
        s.run((0.1 / dt).round() as u64).unwrap();
        let e = s.energy();
        e.balance_absolute().abs() / (e.kinetic_trans + e.kinetic_rot)
    };
    let (coarse, fine) = (error(2e-5), error(1e-5));
    eprintln!("rigid: balance error {coarse:.3e} at dt = 2e-5 s, {fine:.3e} at 1e-5 s");
    assert!(fine < 1e-5 && coarse / fine > 3.5, "{coarse:e} → {fine:e}: second order");
}

#[test]
fn an_imposed_rigid_motion_is_followed_exactly() {
    use fracas::scene::fe::RigidMotion;
    let fe = rigid_block(RigidMotion::Imposed {
        velocity: [0.0, 0.0, -8.29],
        angular_velocity: [0.0; 3],
        history: History::default(),
    });
    let mut s = Simulation::new(scene_of(fe), SimOptions { dt: Some(1e-6), ..SimOptions::default() }).unwrap();
    let z0 = s.fe().bodies[0].centre[2];
    s.run(1000).unwrap();
    let dz = s.fe().bodies[0].centre[2] - z0;
    assert!((dz + 8.29e-3).abs() < 1e-15, "{dz}");
}
