//! Steel–concrete interface links in a scene ([`fracas::laws::interface`],
//! `rebar::interface_links`): a bar with concrete DEs beside it at axial offsets from its steel
//! DEs, all set vibrating, no damping, nothing breaking or slipping: the links are elastic, so
//! kinetic + elastic energy must stay what it was at the start. (Before the fix of the offset
//! couple in `InterfaceLaw::evaluate`, the normal force's couple went to the concrete DE,
//! whose spin does not change the radial distance, while the steel DE, whose spin turns the bar
//! axis and so changes it, got none: a 5-DE bar with one concrete DE grew from 1e-9 m/s of
//! round-off to 4e9 J in 2000 steps.)


use crate::common::{concrete, lcg, rebar};
use fracas::laws::interface::InterfaceMat;
use fracas::scene::{InterfaceSpec, Scene};
use fracas::{SimOptions, Simulation};

/// A bar of 5 steel DEs (d = 8 mm) along x and 3 concrete DEs (r = 6 mm) around it at
/// axial offsets from its DEs, 120° apart (no cohesive links between them); MC2010 interface
/// links (range 2, every concrete DE linked to several steel DEs) made elastic (strengths
/// × 1e6); velocities and spins random, `speed` [m/s] and `speed`/r [rad/s].
fn bar_in_concrete(speed: f64) -> Scene {
    let d = 0.008;
    let mut sc = Scene::default();
    let mc = sc.add_material(concrete(1.3));
    let ms = sc.add_material(rebar());
    for (k, (x, angle)) in [(0.011, 0.0f64), (0.016, 2.1), (0.023, 4.2)]
        .iter()
        .enumerate()
    {
        let r = 0.0101; // radial distance: the concrete surface 0.1 mm off the bar's
        sc.add_sphere(k as u64, [*x, r * angle.cos(), r * angle.sin()], 0.006, mc);
    }
    sc.add_bar(10, &[[0.0; 3], [4.0 * d, 0.0, 0.0]], d, ms)
        .expect("a valid bar");
    let mut law = InterfaceMat::default_for(32e6, d);
    law.range = 2.0;
    law.tensile_strength *= 1e6;
    law.compressive_yield *= 1e6;
    law.stick_stress *= 1e6;
    law.peak_stress *= 1e6;
    law.residual_stress *= 1e6;
    law.residual_slip = law.peak_slip + 2.0 * law.peak_stress / law.tangent_stiffness;
    sc.interfaces.push(InterfaceSpec {
        steel: ms,
        concrete: mc,
        law,
    });
    sc.settings.contacts = false;
    sc.settings.damping = 0.0;
    let mut seed = 7u64;
    for i in 0..sc.spheres.len() {
        let r = sc.spheres.radius[i];
        for k in 0..3 {
            sc.spheres.vel[i][k] = speed * (2.0 * lcg(&mut seed) - 1.0);
            sc.spheres.ang_vel[i][k] = speed / r * (2.0 * lcg(&mut seed) - 1.0);
        }
    }
    sc
}

#[test]
fn a_bar_and_its_concrete_vibrating_elastically_keep_their_energy() {
    let sc = bar_in_concrete(1e-3);
    let mut sim = Simulation::new(sc, SimOptions::default()).unwrap();
    let links = sim.de().interfaces().len();
    assert!(
        links >= 9,
        "every concrete DE linked to several steel DEs: {links}"
    );
    sim.run(1).unwrap();
    let e = sim.energy();
    let e0 = e.kinetic_trans + e.kinetic_rot + e.elastic;
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        sim.run(500).unwrap();
        let e = sim.energy();
        let total = e.kinetic_trans + e.kinetic_rot + e.elastic;
        worst = worst.max((total / e0 - 1.0).abs());
    }
    let slipped = sim
        .de()
        .interfaces()
        .state
        .iter()
        .any(|s| s.law.kappa > 0.0);
    println!(
        "{links} interface links, 20000 steps: total energy {e0:.4e} J at the start, largest relative change {worst:.3e}"
    );
    assert!(!slipped, "the links stay in stick");
    assert!(
        worst < 0.02,
        "energy changed by {worst:e} of its initial value"
    );
}
