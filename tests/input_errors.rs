//! User errors come back as `FracasError` values naming the field, the id and the value
//! (docs/ARCHITECTURE.md §8: the library never panics on user input): an unstable time step, and each
//! kind of bad scene input caught by `Scene::validate`.

mod common;
use common::rebar;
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
