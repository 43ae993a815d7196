//! User errors come back as `FracasError` values naming the field, the id and the value
//! (docs/ARCHITECTURE.md §8: the library never panics on user input): an unstable time step, and each
//! kind of bad scene input caught by `Scene::validate`.

use crate::common;
use crate::common::rebar;
use fracas::laws::contact::FrictMat;
use fracas::scene::Scene;
use fracas::state::kinematics::DOF_ALL;
use fracas::state::spheres::Wall;
use fracas::{FracasError, SimOptions, Simulation};

fn scene() -> Scene {
    let mut sc = Scene::default();
    let m = sc.add_material(FrictMat {
        name: "a".into(),
        young: 1e7,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    });
    sc.add_sphere(40, [0.0; 3], 0.01, m);
    sc.add_sphere(41, [0.0199, 0.0, 0.0], 0.01, m);
    sc.add_sphere(42, [0.0, 0.0, 0.05], 0.012, m);
    sc.walls.push(Wall {
        id: 77,
        axis: 2,
        sense: 1,
        position: -0.01,
        velocity: 0.0,
        material: m,
    });
    sc
}

#[test]
fn dt_above_dt_crit_is_refused_unless_allowed() {
    let dt_crit = Simulation::new(scene(), SimOptions::default())
        .unwrap()
        .dt_crit();
    assert!(dt_crit.is_finite() && dt_crit > 0.0);
    // exactly dt_crit is accepted (stability needs dt < 2/ω_max ≥ dt_crit)
    let sim = Simulation::new(
        scene(),
        SimOptions {
            dt: Some(dt_crit),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(sim.dt(), dt_crit);
    for dt in [dt_crit * (1.0 + 1e-12), 2.0 * dt_crit] {
        let err = Simulation::new(
            scene(),
            SimOptions {
                dt: Some(dt),
                ..Default::default()
            },
        )
        .err()
        .expect("refused");
        match &err {
            FracasError::TimeStep {
                dt: d, dt_crit: c, ..
            } => {
                assert_eq!(*d, dt);
                assert_eq!(*c, dt_crit);
            }
            other => panic!("expected TimeStep, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains("dt_crit") && msg.contains("allow_unstable"),
            "{msg}"
        );
        assert!(
            msg.contains(&format!("{dt:e}")) && msg.contains(&format!("{dt_crit:e}")),
            "{msg}"
        );
        // the scene's own dt is checked the same way
        let mut sc = scene();
        sc.settings.dt = Some(dt);
        assert!(matches!(
            Simulation::new(sc, SimOptions::default()),
            Err(FracasError::TimeStep { .. })
        ));
        // allowed explicitly: runs with that dt
        let sim = Simulation::new(
            scene(),
            SimOptions {
                dt: Some(dt),
                allow_unstable: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(sim.dt(), dt);
    }
    let msg = Simulation::new(
        scene(),
        SimOptions {
            dt: Some(2.0 * dt_crit),
            ..Default::default()
        },
    )
    .err()
    .unwrap()
    .to_string();
    assert!(msg.contains("dt/dt_crit = 2.000"), "{msg}");
}

/// `validate` and `Simulation::new` both return `FracasError::Scene` for `field` of `id`
/// with `value`, and the message shows all three.
fn expect_scene_error(sc: Scene, field: &str, id: u64, value: &str) {
    let err = sc
        .validate()
        .err()
        .unwrap_or_else(|| panic!("{field}: accepted"));
    match &err {
        FracasError::Scene {
            field: f,
            id: i,
            value: v,
            ..
        } => {
            assert_eq!(f, field);
            assert_eq!(*i, Some(id));
            assert_eq!(v, value);
        }
        other => panic!("expected a Scene error on {field}, got {other:?}"),
    }
    let msg = err.to_string();
    println!("{msg}");
    assert!(msg.contains(field), "{msg}");
    assert!(msg.contains(&format!("id {id}")), "{msg}");
    assert!(msg.contains(&format!("is {value}")), "{msg}");
    assert_eq!(Simulation::new(sc, SimOptions::default()).err(), Some(err));
}

#[test]
fn the_good_scene_is_accepted() {
    assert_eq!(scene().validate(), Ok(()));
}

#[test]
fn nan_radius() {
    let mut sc = scene();
    sc.spheres.radius[1] = f64::NAN;
    expect_scene_error(sc, "sphere.radius", 41, "NaN");
}

#[test]
fn negative_radius() {
    let mut sc = scene();
    sc.spheres.radius[2] = -0.012;
    expect_scene_error(sc, "sphere.radius", 42, "-0.012");
}

#[test]
fn zero_mass_on_a_free_sphere() {
    let mut sc = scene();
    sc.spheres.mass[0] = 0.0;
    expect_scene_error(sc.clone(), "sphere.mass", 40, "0");
    // a sphere whose translations are all blocked may have no mass
    sc.spheres.blocked[0] = 0b000_111;
    assert_eq!(sc.validate(), Ok(()));
    sc.spheres.blocked[0] = DOF_ALL;
    assert_eq!(sc.validate(), Ok(()));
    // one free translation is enough to need a mass
    sc.spheres.blocked[0] = 0b000_011;
    expect_scene_error(sc, "sphere.mass", 40, "0");
}

#[test]
fn unknown_material_index() {
    let mut sc = scene();
    sc.spheres.material[2] = 3;
    expect_scene_error(sc, "sphere.material", 42, "3");
    let mut sc = scene();
    sc.walls[0].material = 1;
    expect_scene_error(sc, "wall.material", 77, "1");
}

#[test]
fn bad_wall_axis() {
    let mut sc = scene();
    sc.walls[0].axis = 3;
    expect_scene_error(sc, "wall.axis", 77, "3");
}

/// The field and value a scene error names.
fn named(e: FracasError) -> (String, String, String) {
    match e {
        FracasError::Scene {
            field,
            value,
            expected,
            ..
        } => (field, value, expected),
        e => panic!("expected a scene error, got {e}"),
    }
}

#[test]
fn bad_steel_and_bars_are_named() {
    use fracas::laws::steel::SteelMat;
    let bad: [(fn(&mut SteelMat), &str); 5] = [
        (|m| m.yield_stress = 700e6, "steel.ultimate_stress"),
        (|m| m.tangent_modulus = 250e9, "steel.tangent_modulus"),
        (|m| m.rupture_strain = 0.0, "steel.rupture_strain"),
        (|m| m.poisson = 0.5, "steel.poisson"),
        (|m| m.young = f64::NAN, "steel.young"),
    ];
    for (spoil, field) in bad {
        let mut sc = Scene::default();
        let mut m = rebar();
        spoil(&mut m);
        sc.add_material(m);
        let (f, v, x) = named(sc.validate().unwrap_err());
        println!("{field}: {f} = {v}, expected {x}");
        assert_eq!(f, field);
    }
    // a bar needs a steel material, segments of at least one diameter, no overlap with another
    let mut sc = Scene::default();
    let s = sc.add_material(rebar());
    let c = sc.add_material(FrictMat {
        name: "a".into(),
        young: 1e7,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    });
    let (f, _, _) = named(
        sc.add_bar(0, &[[0.0; 3], [0.1, 0.0, 0.0]], 0.01, c)
            .unwrap_err(),
    );
    assert_eq!(f, "bar.material");
    let e = sc
        .add_bar(0, &[[0.0; 3], [0.005, 0.0, 0.0]], 0.01, s)
        .unwrap_err();
    println!("{e}");
    assert!(named(e)
        .2
        .contains("spacing may not fall below the DE diameter"));
    sc.add_bar(0, &[[0.0; 3], [0.1, 0.0, 0.0]], 0.01, s)
        .unwrap();
    sc.validate().unwrap();
    sc.add_bar(100, &[[0.05, -0.05, 0.004], [0.05, 0.05, 0.004]], 0.01, s)
        .unwrap();
    let e = sc.validate().unwrap_err();
    println!("{e}");
    assert_eq!(named(e).0, "bars");
    // beam links given by hand: too close, or joining steel to something else
    let mut sc = Scene::default();
    let s = sc.add_material(rebar());
    sc.add_sphere(0, [0.0; 3], 0.005, s);
    sc.add_sphere(1, [0.008, 0.0, 0.0], 0.005, s);
    sc.beams.push([0, 1]);
    let e = sc.validate().unwrap_err();
    println!("{e}");
    assert_eq!(named(e).0, "beam spacing");
}

// ---- set-up checks of the geometry (Scene::validate, src/scene/geometry.rs) ----

/// The field, id and message of a scene error.
fn scene_error(e: FracasError) -> (String, Option<u64>, String) {
    let msg = e.to_string();
    match e {
        FracasError::Scene { field, id, .. } => (field, id, msg),
        e => panic!("expected a scene error, got {e}"),
    }
}

/// A concrete block of 9×5×5 DEs of radius R0 on a cubic lattice of spacing 2.02·R0 (no
/// overlaps), crossed along x by a bar of diameter 2·R0 whose axis runs between four lattice
/// lines (0.71 spacings from each): every bar DE inside the block overlaps the four concrete DEs
/// around it, by 0.57·R0. Rows: the first half of the block, the bar, the second half (beam
/// links in the middle rows); concrete ids 0..225, bar ids 1000...
fn bar_through_a_block() -> Scene {
    use crate::common::{concrete, R0};
    let mut sc = Scene::default();
    let c = sc.add_material(concrete(1.3));
    let s = sc.add_material(rebar());
    let sp = 2.02 * R0;
    let sites: Vec<[f64; 3]> = (0..9)
        .flat_map(|i| {
            (0..5).flat_map(move |j| (0..5).map(move |k| [i, j, k].map(|n| n as f64 * sp)))
        })
        .collect();
    let (first, second) = sites.split_at(5 * 25);
    for (id, p) in first.iter().enumerate() {
        sc.add_sphere(id as u64, *p, R0, c);
    }
    let ends = [[-sp, 1.5 * sp, 1.5 * sp], [9.0 * sp, 1.5 * sp, 1.5 * sp]];
    sc.add_bar(1000, &ends, 2.0 * R0, s).unwrap();
    for (k, p) in second.iter().enumerate() {
        sc.add_sphere((first.len() + k) as u64, *p, R0, c);
    }
    sc.interfaces.push(fracas::scene::InterfaceSpec {
        steel: s,
        concrete: c,
        law: fracas::laws::interface::InterfaceMat {
            range: 1.8,
            ..fracas::laws::interface::InterfaceMat::default_for(40e6, 2.0 * R0)
        },
    });
    sc
}

#[test]
fn a_bar_through_concrete_is_refused_until_the_concrete_it_overlaps_is_removed() {
    let mut sc = bar_through_a_block();
    let err = sc.validate().unwrap_err();
    let (field, id, msg) = scene_error(err.clone());
    println!("{msg}");
    assert_eq!(field, "steel-concrete overlap");
    assert!(id.is_some_and(|i| i >= 1000), "a steel DE id: {msg}");
    assert!(
        msg.contains("concrete DE id ")
            && msg.contains("by 2.858e-3 m (0.572 of the smaller radius)"),
        "{msg}"
    );
    assert!(msg.contains("36 steel-concrete pair(s)"), "{msg}");
    assert!(msg.contains("Scene.remove_concrete_near_steel()"), "{msg}");
    assert_eq!(
        Simulation::new(sc.clone(), SimOptions::default()).err(),
        Some(err)
    );
    // the named call removes the four lattice lines around the bar, nothing else
    let n = sc.spheres.len();
    let removed = sc.remove_concrete_near_steel(0.0).unwrap();
    assert_eq!(removed.len(), 36);
    assert!(removed.iter().all(|&i| i < 1000));
    assert_eq!(sc.spheres.len(), n - 36);
    assert!(sc.remove_concrete_near_steel(0.0).unwrap().is_empty());
    // the beam links still join the bar's DEs, in order
    for (k, b) in sc.beams.iter().enumerate() {
        assert_eq!(
            b.map(|r| sc.spheres.id[r as usize]),
            [1000 + k as u64, 1001 + k as u64]
        );
    }
    sc.validate().unwrap();
    let mut sim = Simulation::new(sc, SimOptions::default()).unwrap();
    sim.run(100).unwrap();
    let vmax = sim
        .de()
        .spheres
        .vel
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max);
    assert!(vmax < 1.0, "fastest DE after 100 steps: {vmax} m/s");
}

#[test]
fn removing_concrete_near_steel_takes_a_gap_and_a_valid_scene() {
    let mut sc = bar_through_a_block();
    let (field, _, _) = scene_error(sc.remove_concrete_near_steel(-1e-3).unwrap_err());
    assert_eq!(field, "gap");
    // a gap of half a spacing reaches the next lattice lines (1.58 spacings from the axis)
    let more = sc
        .clone()
        .remove_concrete_near_steel(0.7 * 2.02 * common::R0)
        .unwrap();
    assert!(more.len() > 36, "{}", more.len());
    sc.spheres.radius[3] = -1.0;
    let before = sc.clone();
    assert_eq!(
        scene_error(sc.remove_concrete_near_steel(0.0).unwrap_err()).0,
        "sphere.radius"
    );
    assert_eq!(sc, before, "a refused call changes nothing");
}

#[test]
fn coincident_centres_are_named_as_such() {
    let mut sc = scene();
    let m = sc.spheres.material[0];
    sc.add_sphere(43, [0.0, 0.0, 0.05], 0.008, m); // the centre of id 42
    let (field, id, msg) = scene_error(sc.validate().unwrap_err());
    println!("{msg}");
    assert_eq!((field.as_str(), id), ("coincident centres", Some(42)));
    assert!(
        msg.contains("DE ids 42 and 43 have coincident centres"),
        "{msg}"
    );
    // whatever the tolerance
    sc.settings.max_overlap = 10.0;
    assert_eq!(
        scene_error(sc.validate().unwrap_err()).0,
        "coincident centres"
    );
}

#[test]
fn an_initial_overlap_beyond_max_overlap_is_named() {
    // ids 40 and 41 (radius 0.01) overlap by 1e-4 m, 0.01 of the radius: accepted
    let mut sc = scene();
    sc.validate().unwrap();
    sc.spheres.pos[1][0] = 0.016; // 4e-3 m, 0.4 of the radius
    let (field, id, msg) = scene_error(sc.validate().unwrap_err());
    println!("{msg}");
    assert_eq!((field.as_str(), id), ("initial overlap", Some(40)));
    assert!(
        msg.contains("with DE id 41 (0.400 of the smaller radius); 1 pair(s)"),
        "{msg}"
    );
    assert!(msg.contains("max_overlap = 0.25"), "{msg}");
    assert!(Simulation::new(sc.clone(), SimOptions::default()).is_err());
    sc.settings.max_overlap = 0.5;
    sc.validate().unwrap();
    // the smaller radius counts: 4e-3 m is 0.8 of a radius of 5e-3 m
    sc.spheres.radius[1] = 0.005;
    sc.spheres.pos[1][0] = 0.011;
    let (_, _, msg) = scene_error(sc.validate().unwrap_err());
    assert!(msg.contains("0.800 of the smaller radius"), "{msg}");
}

#[test]
fn max_overlap_must_be_positive_and_finite() {
    for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let mut sc = scene();
        sc.settings.max_overlap = bad;
        let (field, id, msg) = scene_error(sc.validate().unwrap_err());
        assert_eq!((field.as_str(), id), ("max_overlap", None), "{msg}");
    }
}
