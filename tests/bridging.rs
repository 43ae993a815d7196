//! The bridging domain between DEs and tetrahedra: a DE bar whose end lies in a tetrahedral
//! bar, joined across a three-element overlap. Patch tests (a uniform velocity passes
//! unchanged, a linear velocity field needs no correction), exact momentum exchange, the
//! energy balance, bit-identical threads and restarts, named errors.

use fracas::core::vec3::V3;
use fracas::laws::solid::SolidMat;
use fracas::scene::bridging::{BridgeSpec, Ramp};
use fracas::scene::fe::{tet_block, ElementKind, FeCondition, FeScene, NodeSet};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};
use fracas::suite::scenes::{concrete, R0};

use crate::common;

/// DEs per cross-section side.
const SIDE: usize = 3;
/// Where the overlap starts and how wide it is [m].
const X0: f64 = 0.2;
const WIDTH: f64 = 0.06;

/// The DE bar whose end x > 0.2 m lies in a T4 bar ([`fracas::suite::scenes::bridged_bar`]).
fn coupled(v_de: impl Fn(V3) -> V3) -> Scene {
    fracas::suite::scenes::bridged_bar(v_de)
}

fn sim(scene: Scene, threads: usize) -> Simulation {
    Simulation::new(
        scene,
        SimOptions {
            dt_safety: Some(0.5),
            threads: Some(threads),
            track_energy: true,
            ..SimOptions::default()
        },
    )
    .unwrap()
}

/// Σ m·v over DEs and nodes, and Σ m·|v| (the scale) [kg·m/s].
fn momentum(s: &Simulation) -> (V3, f64) {
    let (mut p, mut scale) = ([0.0; 3], 0.0);
    let de = &s.de().spheres;
    let fe = s.fe();
    for (m, v) in de
        .mass
        .iter()
        .zip(&de.vel)
        .chain(fe.mass.iter().zip(&fe.vel))
    {
        for c in 0..3 {
            p[c] += m * v[c];
            scale += m * v[c].abs();
        }
    }
    (p, scale)
}

#[test]
fn the_overlap_des_are_found_in_their_elements_and_both_sides_weighed() {
    let s = sim(coupled(|_| [0.0; 3]), 1);
    let z = &s.model().bridges[0];
    // the slabs x = 0.205 … 0.295 m of 9 DEs each
    assert_eq!(z.des.len(), 10 * SIDE * SIDE);
    for l in z.overlap.iter().map(|o| &o.shape) {
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-14, "{l:?}");
        assert!(l.iter().all(|&c| c >= -1e-9), "{l:?}");
    }
    // a DE at the middle of the ramp weighs half, the links by their midpoints
    let de = s.de();
    let m0 = 4.0 / 3.0 * std::f64::consts::PI * R0.powi(3) * concrete(1.2).density;
    let mid = (0..de.spheres.len())
        .find(|&i| (de.spheres.pos[i][0] - 0.235).abs() < 1e-9)
        .unwrap();
    let w = 1.0 - (0.235 - X0) / WIDTH;
    let ratio = de.spheres.mass[mid] / m0;
    assert!((ratio - w).abs() < 1e-12, "mass ratio {ratio} against {w}");
    // the scene as written keeps the unweighted masses
    let scene = s.to_scene();
    assert!((scene.spheres.mass[mid] / de.spheres.mass[mid] - 1.0 / w).abs() < 1e-12);
    // the output shows both sides' weights: the DEs' at their centres, the elements' at their
    // centroids
    use fracas::system::Values;
    let pieces = s.output(None);
    let weights = |series: &str| {
        let p = pieces.iter().find(|p| p.series == series).unwrap();
        let f = p.point_fields.iter().chain(&p.cell_fields);
        match &f
            .clone()
            .find(|f| f.name == "bridging_weight")
            .unwrap()
            .values
        {
            Values::Scalar(v) => v.clone(),
            other => panic!("{other:?}"),
        }
    };
    let (w_de, w_fe) = (weights("des"), weights("fe_tet4"));
    assert!((w_de[mid] - w).abs() < 1e-12, "{}", w_de[mid]);
    assert!(w_fe.iter().all(|&x| (0.01..=1.0).contains(&x)));
    assert!(w_fe.iter().any(|&x| x < 0.5) && w_fe.iter().any(|&x| x == 1.0));
}

/// The largest change of any velocity [m/s] after 300 steps of the scene moving at `v0`
/// everywhere, with its bridging zone or without it (the DEs and the elements then
/// translate side by side, untied).
fn uniform_drift(v0: V3, bridged: bool) -> (f64, f64) {
    let mut sc = coupled(|_| v0);
    sc.fe.conditions.push(FeCondition::Initial {
        set: "all".into(),
        velocity: v0,
    });
    if !bridged {
        sc.fe.bridges.clear();
    }
    let mut s = sim(sc, 1);
    s.run(300).unwrap();
    let worst = s
        .de()
        .spheres
        .vel
        .iter()
        .chain(&s.fe().vel)
        .map(|v| (0..3).map(|c| (v[c] - v0[c]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let violation = s.model().bridges.first().map_or(0.0, |z| z.violation);
    (worst, violation)
}

#[test]
fn a_uniform_velocity_passes_through_the_overlap_unchanged() {
    let v0 = [1.0, 0.3, -0.2];
    let (coupled, violation) = uniform_drift(v0, true);
    let (apart, _) = uniform_drift(v0, false);
    eprintln!("uniform velocity: drift {coupled:e} m/s coupled, {apart:e} m/s untied; violation {violation:e} m/s");
    // what changes is the round-off of x + v·dt, read as strain by the links and the elements
    // alike: the ties add none of their own
    assert!(
        coupled <= apart && coupled < 1e-10,
        "{coupled:e} against {apart:e}"
    );
}

#[test]
fn a_linear_velocity_field_meets_the_constraints_exactly() {
    // v = L·x, a uniform strain rate: the T4 interpolation is exact for it, so that a uniform
    // strain passes through the overlap with no tie pulling
    let l = |x: V3| -> V3 {
        [
            0.5 * x[0] + 0.1 * x[1],
            -0.2 * x[0] + 0.3 * x[2],
            0.05 * x[1] - 0.4 * x[2],
        ]
    };
    let mut s = sim(coupled(l), 1);
    for (i, x) in s.fe().pos.clone().into_iter().enumerate() {
        s.fe_mut().vel[i] = l(x);
    }
    let z = &s.model().bridges[0];
    let r = z.residual(&s.de().spheres.vel, &s.fe().vel);
    assert!(r < 1e-16, "residual {r:e} m/s of a field of 0.2 m/s");
    s.run(50).unwrap();
    let r = s.model().bridges[0].residual(&s.de().spheres.vel, &s.fe().vel);
    assert!(r < 1e-15, "residual {r:e} m/s after 50 steps");
}

/// The left end of the DE bar (its first three slabs) thrown at 1 m/s into the rest: the
/// pulse runs through the links, the overlap and the elements.
fn thrown(threads: usize, steps: u64) -> Simulation {
    let mut s = sim(
        coupled(|x| [if x[0] < 6.0 * R0 { 1.0 } else { 0.0 }, 0.0, 0.0]),
        threads,
    );
    s.run(steps).unwrap();
    s
}

#[test]
fn momentum_is_exchanged_exactly_and_the_energy_balance_closes() {
    let mut s = sim(
        coupled(|x| [if x[0] < 6.0 * R0 { 1.0 } else { 0.0 }, 0.0, 0.0]),
        1,
    );
    let (p0, scale) = momentum(&s);
    let mut fe_moved = false;
    for _ in 0..30 {
        s.run(100).unwrap();
        let (p, _) = momentum(&s);
        for c in 0..3 {
            assert!(
                (p[c] - p0[c]).abs() <= 1e-12 * scale,
                "momentum {c}: {} against {} at step {}",
                p[c],
                p0[c],
                s.step_count()
            );
        }
        assert!(s.model().bridges[0].residual(&s.de().spheres.vel, &s.fe().vel) < 1e-12);
        fe_moved |= s.fe().vel.iter().any(|v| v[0] > 1e-3);
    }
    assert!(fe_moved, "the pulse reached the elements");
    let e = s.energy();
    let (p, _) = momentum(&s);
    eprintln!(
        "thrown bar: momentum change {:e} of {scale:e} kg·m/s, balance error {:e}",
        (p[0] - p0[0]).abs(),
        e.balance_error()
    );
    assert!(
        e.balance_error() < 1e-4,
        "balance error {:e}: {e:?}",
        e.balance_error()
    );
}

#[test]
fn bridging_has_the_same_bits_on_one_and_two_threads_and_after_a_restart() {
    let a = thrown(1, 600);
    let b = thrown(2, 600);
    assert_eq!(a.de().spheres.vel, b.de().spheres.vel);
    assert_eq!(a.fe().vel, b.fe().vel);
    assert_eq!(a.energy(), b.energy());
    let dir = std::env::temp_dir().join(format!("fracas_bridging_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("half.ckpt");
    let first = thrown(1, 300);
    fracas::io::checkpoint::write_checkpoint(&first, &path).unwrap();
    let mut resumed = fracas::io::checkpoint::read_checkpoint(&path, Some(2)).unwrap();
    resumed.run(300).unwrap();
    assert_eq!(resumed.de().spheres.mass, a.de().spheres.mass);
    assert_eq!(resumed.de().spheres.vel, a.de().spheres.vel);
    assert_eq!(resumed.fe().vel, a.fe().vel);
    assert_eq!(resumed.energy(), a.energy());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_zones_are_named_errors() {
    let err = |sc: Scene| match Simulation::new(sc, SimOptions::default()) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    let mut sc = coupled(|_| [0.0; 3]);
    sc.fe.bridges[0].part = "slab".into();
    let e = err(sc);
    assert!(
        e.contains("fe.bridges[0].part") && e.contains("slab"),
        "{e}"
    );
    // the overlap reaching DEs the mesh does not hold
    let mut sc = coupled(|_| [0.0; 3]);
    sc.fe.bridges[0].ramp = Ramp::Planes {
        origin: [0.1, 0.0, 0.0],
        normal: [1.0, 0.0, 0.0],
        width: WIDTH,
    };
    let e = err(sc);
    assert!(
        e.contains("inside no element") && e.contains("fe.bridges[0]"),
        "{e}"
    );
    // an overlap beyond the DEs' end
    let mut sc = coupled(|_| [0.0; 3]);
    sc.fe.bridges[0].ramp = Ramp::Planes {
        origin: [0.4, 0.0, 0.0],
        normal: [1.0, 0.0, 0.0],
        width: WIDTH,
    };
    let e = err(sc);
    assert!(
        e.contains("fe.bridges[0].ramp") && e.contains("no DE where eta > 0"),
        "{e}"
    );
    // every DE held in y, the nodes free: 90 constraints in y on the 48 nodes' y
    let mut sc = coupled(|_| [0.0; 3]);
    for b in &mut sc.spheres.blocked {
        *b |= 0b10;
    }
    let e = err(sc);
    eprintln!("{e}");
    assert!(
        e.contains("fe.bridges[0]") && e.contains("singular multiplier system in component 1"),
        "{e}"
    );
    let mut sc = coupled(|_| [0.0; 3]);
    sc.settings.damping = 0.2;
    assert!(err(sc).contains("settings.damping"));
    let mut sc = coupled(|_| [0.0; 3]);
    let again = sc.fe.bridges[0].clone();
    sc.fe.bridges.push(again);
    assert!(err(sc).contains("one zone per part"));
}

/// A T4 block `name` from `lo` to `hi` in `cells`, its node sets named `<name>_xmin` …, so
/// that two blocks merge into one scene.
fn named_block(name: &str, lo: V3, hi: V3, cells: [usize; 3], mat: &SolidMat) -> FeScene {
    let mut fe = tet_block(name, lo, hi, cells, ElementKind::Tet4, mat.clone()).unwrap();
    for s in &mut fe.node_sets {
        s.name = format!("{name}_{}", s.name);
    }
    fe
}

/// The Kn of a link between two concrete DEs of radius R0 and the mass of one of them.
fn link_kn_and_mass() -> (f64, f64) {
    let mut sc = Scene::default();
    let c = sc.add_material(concrete(1.2));
    sc.add_sphere(0, [0.0; 3], R0, c);
    sc.add_sphere(1, [2.0 * R0, 0.0, 0.0], R0, c);
    let s = Simulation::new(sc, SimOptions::default()).unwrap();
    (s.de().links().params(0).kn, s.de().spheres.mass[0])
}

/// Holds the y and z translations of every node of `fe` (a node set "all" made for it).
fn hold_lateral(fe: &mut fracas::scene::fe::FeScene) {
    fe.node_sets.push(NodeSet {
        name: "all".into(),
        nodes: (0..fe.nodes.len() as u32).collect(),
    });
    fe.conditions.push(FeCondition::Fix {
        set: "all".into(),
        dofs: 6,
    });
}

/// What one wave-reflection run gives.
#[derive(Debug, Clone, Copy)]
struct Reflection {
    /// Energy fraction travelling back towards the source after the pulse crossed [-].
    r_e: f64,
    /// The energy balance's error at the end [-].
    balance: f64,
    /// Wall time of the stepping [s], and the steps made.
    wall: f64,
    steps: u64,
}

/// Which bar a reflection run sends its pulse through.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Bar {
    /// FE | overlap of `width` elements | DE.
    Coupled { width: usize },
    /// All FE (the mesh's own dispersion: the floor of the measurement).
    Fe,
    /// All DE (the lattice's own dispersion).
    De,
}

/// Longitudinal waves in a bar of one line of DEs (spacing d = 2·R0, lateral DOFs and
/// rotations held) joined to a bar of one column of T4 (elements h = `h_over_d`·d long, section d × d,
/// ν = 0, E·A = Kn·d and ρ·A = m/d from the links' Kn and the DEs' m: the same impedance and
/// long-wave speed c = d·√(Kn/m)). A sin² velocity pulse of duration λ/c is imposed at x = 0;
/// once it has crossed the overlap, the left-going part of the field behind it,
/// v_L = ½·(v + c·∂u/∂x) (the Riemann invariant of the waves moving back), carries
/// E_L = Σ m·v_L² over the stations (node sections or DEs) left of the overlap:
/// R_E = E_L / (the pulse's energy).
fn reflection(lambda_over_h: f64, bar: Bar, de_mass: f64, h_over_d: f64) -> Reflection {
    let d = 2.0 * R0;
    let h = h_over_d * d;
    let (kn, m) = link_kn_and_mass();
    let c = d * (kn / m).sqrt();
    let lambda = lambda_over_h * h;
    let w = match bar {
        Bar::Coupled { width } => width as f64 * h,
        _ => 0.0,
    };
    let cells_f = ((1.5 * lambda + 2.0 * w + 4.0 * h) / h).ceil();
    let l_f = cells_f * h;
    let t_star = 0.5 * ((l_f + 2.0 * w + lambda) / c + 2.0 * l_f / c);
    let x_end = 0.5 * (c * t_star + l_f + w) + lambda + 4.0 * h;
    let (v0, period) = (0.01, lambda / c);
    let mut history = fracas::scene::fe::History::default();
    for k in 0..=64 {
        let t = period * k as f64 / 64.0;
        history.time.push(t);
        history
            .factor
            .push((std::f64::consts::PI * t / period).sin().powi(2));
    }
    let mut sc = Scene::default();
    sc.settings.gravity = [0.0; 3];
    let held = 0b111110; // y, z, rotations
    if bar != Bar::Fe {
        let mat = sc.add_material(concrete(1.2));
        let x0 = if bar == Bar::De { 0.0 } else { l_f };
        let n = ((x_end - x0) / d) as u64;
        for i in 0..n {
            let row = sc.add_sphere(i, [x0 + R0 + d * i as f64, 0.0, 0.0], R0, mat);
            sc.spheres.blocked[row] = held;
            sc.spheres.mass[row] *= de_mass;
        }
    }
    if bar != Bar::De {
        let x1 = if bar == Bar::Fe { x_end } else { l_f + w };
        let cells = (x1 / h).round() as usize;
        let a = d;
        let mat = SolidMat::elastic(m / (d * a * a), kn * d / (a * a), 0.0);
        let mut fe = tet_block(
            "bar",
            [0.0, -0.5 * a, -0.5 * a],
            [cells as f64 * h, 0.5 * a, 0.5 * a],
            [cells, 1, 1],
            ElementKind::Tet4,
            mat,
        )
        .unwrap();
        hold_lateral(&mut fe);
        fe.conditions.push(FeCondition::Velocity {
            set: "xmin".into(),
            dofs: 1,
            velocity: [v0, 0.0, 0.0],
            history: history.clone(),
        });
        if let Bar::Coupled { .. } = bar {
            fe.bridges.push(BridgeSpec::new(
                "bar",
                Ramp::Planes {
                    origin: [l_f + w, 0.0, 0.0],
                    normal: [-1.0, 0.0, 0.0],
                    width: w,
                },
            ));
        }
        sc.fe = fe;
    }
    let mut s = sim(sc, 1);
    if bar == Bar::De {
        s.de_mut().spheres.blocked[0] |= 1;
    }
    let x_de0: Vec<f64> = s.de().spheres.pos.iter().map(|p| p[0]).collect();
    let steps = (t_star / s.dt()).ceil() as u64;
    let t0 = std::time::Instant::now();
    for _ in 0..steps {
        if bar == Bar::De {
            // the velocity of the first DE imposed as the FE end's, at the step's midpoint
            let t = s.time() + 0.5 * s.dt();
            s.de_mut().spheres.vel[0][0] = v0 * history.at(t);
        }
        s.step().unwrap();
    }
    let wall = t0.elapsed().as_secs_f64();
    // stations left of the overlap (left of x = l_f − h): x, displacement, velocity, mass
    let mut stations: Vec<(f64, f64, f64, f64)> = vec![];
    if bar == Bar::De {
        let de = &s.de().spheres;
        for (i, &x0) in x_de0.iter().enumerate() {
            stations.push((x0, de.pos[i][0] - x0, de.vel[i][0], de.mass[i]));
        }
    } else {
        let fe = s.fe();
        let mut by_x: std::collections::BTreeMap<i64, (f64, f64, f64, f64, f64)> =
            Default::default();
        for i in 0..fe.pos.len() {
            let x = fe.pos0[i][0];
            let e = by_x.entry((x / h).round() as i64).or_default();
            *e = (
                x,
                e.1 + fe.pos[i][0] - x,
                e.2 + fe.vel[i][0],
                e.3 + fe.mass[i],
                e.4 + 1.0,
            );
        }
        stations.extend(by_x.values().map(|&(x, u, v, m, n)| (x, u / n, v / n, m)));
    }
    let gauge_end = l_f - h;
    let mut left = 0.0;
    for k in 1..stations.len() - 1 {
        let (x, _, v, m) = stations[k];
        if x > gauge_end {
            break;
        }
        let strain =
            (stations[k + 1].1 - stations[k - 1].1) / (stations[k + 1].0 - stations[k - 1].0);
        let v_l = 0.5 * (v + c * strain);
        left += m * v_l * v_l;
    }
    let e = s.energy();
    let pulse = e.kinetic_trans + e.kinetic_rot + e.elastic;
    Reflection {
        r_e: left / pulse,
        balance: e.balance_error(),
        wall,
        steps,
    }
}

#[test]
fn a_pulse_ten_elements_long_crosses_a_two_element_overlap_with_under_half_a_percent_reflected() {
    let r = reflection(10.0, Bar::Coupled { width: 2 }, 1.0, 4.0);
    let floor = reflection(10.0, Bar::Fe, 1.0, 4.0);
    eprintln!("λ/h = 10, overlap 2h: {r:?}; all FE: {floor:?}");
    assert!(r.r_e <= 0.005, "R_E = {}", r.r_e);
    assert!(r.balance < 1e-4, "balance error {}", r.balance);
    assert!(
        floor.r_e < r.r_e,
        "the all-FE floor {} under the coupling's",
        floor.r_e
    );
}

#[test]
fn the_gauge_reads_the_reflection_of_an_impedance_jump() {
    // DEs 4 times heavier: Z_DE = 2·Z_FE, a sharp jump reflects ((2 − 1)/(2 + 1))² = 1/9; the
    // overlap grades it over h = λ/40, a little less
    let r = reflection(40.0, Bar::Coupled { width: 1 }, 4.0, 4.0);
    eprintln!("impedance jump 2, λ/h = 40, overlap h: {r:?}");
    assert!(r.r_e < 1.0 / 9.0 && r.r_e > 0.95 / 9.0, "R_E = {}", r.r_e);
}

#[test]
#[ignore = "slow: 40 runs, about a minute"]
fn reflection_against_wavelength_and_overlap_width() {
    let mut out = String::from("bar,width_h,lambda_over_h,r_e,balance,steps,wall_s\n");
    for lh in [4.0, 5.0, 7.0, 10.0, 14.0, 20.0, 28.0, 40.0] {
        let bars = [Bar::Fe, Bar::De]
            .into_iter()
            .chain((1..=4).map(|width| Bar::Coupled { width }));
        for bar in bars {
            let r = reflection(lh, bar, 1.0, 4.0);
            let (name, w) = match bar {
                Bar::Fe => ("fe", 0),
                Bar::De => ("de", 0),
                Bar::Coupled { width } => ("coupled", width),
            };
            eprintln!("{name} {w} λ/h {lh}: {r:?}");
            out.push_str(&format!(
                "{name},{w},{lh},{:.6e},{:.3e},{},{:.4}\n",
                r.r_e, r.balance, r.steps, r.wall
            ));
        }
    }
    common::write_validation("bridging_reflection.csv", &out);
}

#[test]
#[ignore = "slow: 24 runs, about a minute"]
fn accuracy_and_cost_against_overlap_width_and_de_size() {
    let mut out = String::from("h_over_d,width_h,r_e,static_error_pct,steps,wall_s\n");
    for h_over_d in [2.0, 4.0, 8.0] {
        for width in 1..=4 {
            let r = reflection(10.0, Bar::Coupled { width }, 1.0, h_over_d);
            let statics = if h_over_d == 4.0 {
                let (coupled, _) = static_elongation(true, width);
                let (fe, _) = static_elongation(false, width);
                format!("{:.4}", 100.0 * (coupled / fe - 1.0))
            } else {
                String::new()
            };
            eprintln!("h/d {h_over_d} overlap {width} h: {r:?} static {statics}");
            out.push_str(&format!(
                "{h_over_d},{width},{:.6e},{statics},{},{:.4}\n",
                r.r_e, r.steps, r.wall
            ));
        }
    }
    common::write_validation("bridging_accuracy_cost.csv", &out);
}

#[test]
fn links_break_inside_the_overlap_and_the_run_stays_bounded() {
    let mut s = sim(
        coupled(|x| [if x[0] < 0.03 { 10.0 } else { 0.0 }, 0.0, 0.0]),
        1,
    );
    let (p0, scale) = momentum(&s);
    s.run(3000).unwrap();
    let (l, x) = (s.de().links(), &s.de().spheres.pos);
    let inside = (0..l.len())
        .filter(|&k| l.is_broken(k) && l.pairs[k].iter().all(|&i| x[i as usize][0] > X0))
        .count();
    let (p, _) = momentum(&s);
    eprintln!(
        "10 m/s: {inside} links broken inside the overlap, {} of {} in all; balance {:e}",
        l.len() - l.intact,
        l.len(),
        s.energy().balance_error()
    );
    assert!(inside > 0);
    assert!((p[0] - p0[0]).abs() <= 1e-12 * scale);
    assert!(s.energy().balance_error() < 1e-4);
}

#[test]
#[ignore = "a cost figure for BENCHMARKS.md, not a check"]
fn the_stages_of_a_bridged_step() {
    let mut s = sim(
        coupled(|x| [if x[0] < 0.03 { 0.1 } else { 0.0 }, 0.0, 0.0]),
        1,
    );
    s.run(20_000).unwrap();
    let des = s.de().spheres.len() as f64;
    println!("{}", s.pipeline().report(des * 20_000.0));
}

#[test]
#[ignore = "a cost figure for BENCHMARKS.md, not a check"]
fn the_coupling_share_of_a_10k_de_block_joined_to_tets_on_two_faces() {
    // the impact block of 4·14³ = 10 976 DEs (FCC, lattice constant a), hit on its top face at
    // 10 m/s; T4 blocks (cells of side a) on its faces x = 0 and x = 14·a, each reaching 2·a
    // into it, the overlaps 1.5·a wide
    let impact = fracas::suite::scenes::Impact {
        cells: 14,
        ..fracas::suite::scenes::Impact::block(10.0, 0.1)
    };
    let (mut sc, _) = impact.scene();
    let a = 2.42 * R0 * 2f64.sqrt();
    let side = 14.0 * a;
    let mat = SolidMat::elastic(2400.0, 30e9, 0.2);
    let block = |name: &str, x0: f64, x1: f64| {
        named_block(name, [x0, -a, -a], [x1, side, side], [7, 15, 15], &mat)
    };
    let mut fe = block("left", -5.0 * a, 2.0 * a);
    fe.merge(block("right", side - 2.0 * a, side + 5.0 * a));
    for (part, origin, normal) in [("left", 1.5 * a, -1.0), ("right", side - 1.5 * a, 1.0)] {
        fe.bridges.push(BridgeSpec::new(
            part,
            Ramp::Planes {
                origin: [origin, 0.0, 0.0],
                normal: [normal, 0.0, 0.0],
                width: 1.5 * a,
            },
        ));
    }
    sc.fe = fe;
    let mut s = sim(sc, 1);
    let steps = 2_000;
    s.run(steps).unwrap();
    let tied: usize = s.model().bridges.iter().map(|z| z.des.len()).sum();
    let des = s.de().spheres.len();
    println!(
        "{des} DEs ({tied} tied), {} nodes, {} elements, {steps} steps",
        s.fe().pos.len(),
        s.fe().facts().elements
    );
    println!("{}", s.pipeline().report((des * steps as usize) as f64));
}

/// The static elongation [m] of a bar of one column of T4 (section d × d, elements h = 4·d,
/// the reflection test's matched material) 0.96 m long, held at x = 0 and pulled at x = 0.96 m
/// by 100 N applied smoothly over ten periods of its first mode then held: with `des`, its
/// middle 0.32 ≤ x ≤ 0.64 m is a line of DEs joined to a left and a right FE part across
/// overlaps of `width` elements (inside the FE parts); without, all FE. The elongation is the mean over the last two
/// periods; returns it and the analytic F·L/(E·A).
fn static_elongation(des: bool, width: usize) -> (f64, f64) {
    let d = 2.0 * R0;
    let (h, a, force) = (4.0 * d, d, 100.0);
    let (kn, m) = link_kn_and_mass();
    let (young, length) = (kn * d / (a * a), 0.96);
    let mat = SolidMat::elastic(m / (d * a * a), young, 0.0);
    let c = d * (kn / m).sqrt();
    let period = 4.0 * length / c;
    let ramp = 10.0 * period;
    let mut history = fracas::scene::fe::History::default();
    for k in 0..=64 {
        let t = ramp * k as f64 / 64.0;
        history.time.push(t);
        history
            .factor
            .push(0.5 * (1.0 - (std::f64::consts::PI * t / ramp).cos()));
    }
    let block = |name: &str, x0: f64, x1: f64| {
        let cells = ((x1 - x0) / h).round() as usize;
        let (lo, hi) = ([x0, -0.5 * a, -0.5 * a], [x1, 0.5 * a, 0.5 * a]);
        named_block(name, lo, hi, [cells, 1, 1], &mat)
    };
    let mut sc = Scene::default();
    sc.settings.gravity = [0.0; 3];
    let mut fe = if des {
        let w = width as f64 * h;
        let mut fe = block("left", 0.0, 0.32);
        fe.merge(block("right", 0.64, length));
        fe.bridges.push(BridgeSpec::new(
            "left",
            Ramp::Planes {
                origin: [0.32, 0.0, 0.0],
                normal: [-1.0, 0.0, 0.0],
                width: w,
            },
        ));
        fe.bridges.push(BridgeSpec::new(
            "right",
            Ramp::Planes {
                origin: [0.64, 0.0, 0.0],
                normal: [1.0, 0.0, 0.0],
                width: w,
            },
        ));
        let mat = sc.add_material(concrete(1.2));
        let x0 = 0.32 - w;
        let n = ((0.64 + w - x0) / d).round() as u64;
        for i in 0..n {
            let row = sc.add_sphere(i, [x0 + R0 + d * i as f64, 0.0, 0.0], R0, mat);
            sc.spheres.blocked[row] = 0b111110;
        }
        fe
    } else {
        block("bar", 0.0, length)
    };
    let (first, last) = if des {
        ("left", "right")
    } else {
        ("bar", "bar")
    };
    hold_lateral(&mut fe);
    fe.conditions.push(FeCondition::Fix {
        set: format!("{first}_xmin"),
        dofs: 1,
    });
    fe.conditions.push(FeCondition::Load {
        set: format!("{last}_xmax"),
        force: [force / 4.0, 0.0, 0.0],
        moment: [0.0; 3],
        history,
    });
    let end: Vec<usize> = fe
        .node_sets
        .iter()
        .find(|s| s.name == format!("{last}_xmax"))
        .unwrap()
        .nodes
        .iter()
        .map(|&i| i as usize)
        .collect();
    sc.fe = fe;
    let mut s = sim(sc, 1);
    let steps = ((ramp + 2.0 * period) / s.dt()).ceil() as u64;
    let hold = (2.0 * period / s.dt()) as u64;
    s.run(steps - hold).unwrap();
    let mut sum = 0.0;
    for _ in 0..hold {
        s.step().unwrap();
        let f = s.fe();
        sum += end.iter().map(|&i| f.pos[i][0] - f.pos0[i][0]).sum::<f64>() / end.len() as f64;
    }
    (sum / hold as f64, force * length / (young * a * a))
}

#[test]
fn a_bar_with_a_de_middle_stretches_as_the_all_fe_bar() {
    let (coupled, exact) = static_elongation(true, 2);
    let (fe, _) = static_elongation(false, 2);
    eprintln!(
        "static elongation: coupled {coupled:e} m, all FE {fe:e} m, F·L/(E·A) {exact:e} m: \
         {:+.3} % and {:+.3} %",
        100.0 * (coupled / fe - 1.0),
        100.0 * (fe / exact - 1.0)
    );
    assert!((coupled / fe - 1.0).abs() < 0.02);
    assert!((fe / exact - 1.0).abs() < 0.02);
}
