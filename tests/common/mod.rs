//! Scenes shared by the integration tests.
#![allow(dead_code)]

use fracas::laws::concrete::ConcreteMat;
use fracas::laws::contact::FrictMat;
use fracas::scene::Scene;

/// Mean DE radius of the test blocks [m].
pub const R0: f64 = 0.005;

/// An ordinary concrete with interaction range `interaction_range`.
pub fn concrete(interaction_range: f64) -> ConcreteMat {
    ConcreteMat {
        name: "concrete".into(),
        young: 30e9,
        poisson: 0.2,
        density: 2400.0,
        alpha: 3.0,
        beta: 1.0,
        gamma: 1.0,
        tensile_strength: 3e6,
        cohesion: 10e6,
        friction_angle: 0.5,
        softening: 1.0,
        residual_friction_angle: 0.5,
        interaction_range,
    }
}

/// A steel projectile material (frictional contact only).
pub fn steel() -> FrictMat {
    FrictMat {
        name: "steel".into(),
        young: 200e9,
        poisson: 0.25,
        friction_angle: 0.5,
        density: 7800.0,
    }
}

/// A deterministic uniform draw in [0, 1).
pub fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// A cohesive FCC block of 4000 DEs (radii R0·(1 ± spread)) and a steel projectile of radius
/// 3·R0 just above its top face, moving down at `v_impact` [m/s]; returns the scene and the
/// projectile's row.
pub fn impact_scene(v_impact: f64, spread: f64) -> (Scene, usize) {
    let mut sc = Scene::default();
    let m = sc.add_material(concrete(1.3));
    let p = sc.add_material(steel());
    let s = 2.42 * R0;
    let a = s * 2f64.sqrt();
    let n = 10;
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut seed = 4242u64;
    let mut id = 0;
    let mut top: f64 = 0.0;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                for b in &basis {
                    let mut x = [
                        (i as f64 + b[0]) * a,
                        (j as f64 + b[1]) * a,
                        (k as f64 + b[2]) * a,
                    ];
                    for c in &mut x {
                        *c += 0.005 * R0 * (2.0 * lcg(&mut seed) - 1.0);
                    }
                    let r = R0 * (1.0 - spread + 2.0 * spread * lcg(&mut seed));
                    sc.add_sphere(id, x, r, m);
                    top = top.max(x[2] + r);
                    id += 1;
                }
            }
        }
    }
    let rp = 3.0 * R0;
    let c = 0.5 * (n as f64 - 0.5) * a;
    let row = sc.add_sphere(id, [c, c, top + 0.5 * R0 + rp], rp, p);
    sc.spheres.vel[row] = [0.0, 0.0, -v_impact];
    (sc, row)
}

/// Reinforcing steel B500 (ductility class B): E 200 GPa, ν 0.3, σy 500 MPa, Et = E/100,
/// σr 620 MPa, εmax 5 % (σ reaches 595 MPa there: bars break by strain).
pub fn rebar() -> fracas::laws::steel::SteelMat {
    fracas::laws::steel::SteelMat {
        name: "B500".into(),
        young: 200e9,
        poisson: 0.3,
        density: 7850.0,
        yield_stress: 500e6,
        tangent_modulus: 2e9,
        ultimate_stress: 620e6,
        rupture_strain: 0.05,
        friction_angle: 0.5,
    }
}

/// The block of [`impact_scene`] reinforced by two bars of diameter 2·R0 along x near its
/// bottom face (the concrete DEs they overlap removed, a weakened fib MC2010 interface of a C40),
/// hit at `v_impact` [m/s]; returns the scene and the rows of the two bars.
pub fn reinforced_impact_scene(v_impact: f64) -> (Scene, Vec<Vec<usize>>) {
    let (plain, proj) = impact_scene(v_impact, 0.2);
    let s = &plain.spheres;
    let mut sc = Scene {
        materials: plain.materials.clone(),
        ..Default::default()
    };
    let steel = sc.add_material(rebar());
    let d = 2.0 * R0;
    let lo = s.pos.iter().fold(f64::MAX, |m, p| m.min(p[0]));
    let hi = s.pos.iter().fold(f64::MIN, |m, p| m.max(p[0]));
    let width = hi - lo;
    let axes = [
        [lo + 0.3 * width, lo + 0.2 * width],
        [lo + 0.7 * width, lo + 0.2 * width],
    ];
    for i in (0..s.len()).filter(|&i| i != proj) {
        let p = s.pos[i];
        let clear = axes.iter().all(|a| {
            ((p[1] - a[0]).powi(2) + (p[2] - a[1]).powi(2)).sqrt() >= 0.5 * d + s.radius[i]
        });
        if clear {
            let row = sc.add_sphere(s.id[i], p, s.radius[i], s.material[i]);
            sc.spheres.vel[row] = s.vel[i];
        }
    }
    let row = sc.add_sphere(s.id[proj], s.pos[proj], s.radius[proj], s.material[proj]);
    sc.spheres.vel[row] = s.vel[proj];
    let mut bars = Vec::new();
    for (k, a) in axes.iter().enumerate() {
        let ends = [[lo - d, a[0], a[1]], [hi + d, a[0], a[1]]];
        bars.push(
            sc.add_bar(100_000 * (k as u64 + 1), &ends, d, steel)
                .expect("a valid bar"),
        );
    }
    // the continuum's f_ctm as the traction strength (not the default f_cm), and half the
    // bond strength, so that the impact debonds and slides some links
    let mut law = fracas::laws::interface::InterfaceMat::default_for(40e6, d);
    law.tensile_strength = 3.5e6;
    law.stick_stress *= 0.5;
    law.peak_stress *= 0.5;
    law.residual_stress *= 0.5;
    sc.interfaces.push(fracas::scene::InterfaceSpec {
        steel,
        concrete: 0,
        law,
    });
    (sc, bars)
}

/// 8×8×8 polydisperse spheres dropped from a loose lattice into a box under gravity: no
/// contact at t = 0, a heap after a few thousand steps.
pub fn drop_into_box() -> Scene {
    let mut sc = Scene::default();
    let m = sc.add_material(FrictMat {
        name: "grain".into(),
        young: 1e7,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    });
    let mut seed = 7u64;
    use fracas::state::spheres::Wall;
    let (n, spacing) = (8, 0.013);
    let mut id = 0;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let r = 0.004 + 0.002 * lcg(&mut seed);
                let p = [
                    0.008 + i as f64 * spacing,
                    0.008 + j as f64 * spacing,
                    0.008 + k as f64 * spacing,
                ];
                let row = sc.add_sphere(id, p, r, m);
                sc.spheres.vel[row] = [0.2 * (lcg(&mut seed) - 0.5), 0.0, -0.3];
                id += 1;
            }
        }
    }
    let side = 0.008 + n as f64 * spacing;
    for (axis, sense, position) in [
        (0, 1, 0.0),
        (0, -1, side),
        (1, 1, 0.0),
        (1, -1, side),
        (2, 1, 0.0),
    ] {
        sc.walls.push(Wall {
            id: 10_000 + sc.walls.len() as u64,
            axis,
            sense,
            position,
            velocity: 0.0,
            material: m,
        });
    }
    sc.settings.gravity = [0.0, 0.0, -9.81];
    sc.settings.damping = 0.2;
    sc.settings.check_interval = 20;
    sc
}
