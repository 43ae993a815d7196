//! Scenes shared by the integration tests.
#![allow(dead_code)]

use fracas::scene::Scene;

#[allow(unused_imports)]
pub use fracas::suite::scenes::{concrete, drop_into_box, lcg, steel, R0};

/// The cohesive FCC block of 4000 DEs (radii R0·(1 ± spread)) and a steel projectile of radius
/// 3·R0 just above its top face, moving down at `v_impact` [m/s]
/// ([`fracas::suite::scenes::Impact::block`]); returns the scene and the projectile's row.
pub fn impact_scene(v_impact: f64, spread: f64) -> (Scene, usize) {
    fracas::suite::scenes::Impact::block(v_impact, spread).scene()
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
