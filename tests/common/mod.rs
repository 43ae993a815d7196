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

/// CPU time of this process, user + system [s] (Linux: /proc/self/stat fields 14 and 15, in
/// USER_HZ = 100 ticks per second; 0 elsewhere). On a shared machine the wall time of a
/// 1-thread run counts the other jobs' time too, the CPU time does not; run such tests with
/// `--test-threads=1` (the process's other threads count).
pub fn process_cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // after the command name "(…)", fields 3, 4, …: utime and stime are the 12th and 13th
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => 0.0,
    }
}

/// Writes `text` to docs/validation/`file` (the data of the validation plots) when
/// FRACAS_WRITE_VALIDATION is set (`benches/fe_accuracy_cost.py` says how), so that a plain test
/// run leaves the tracked files as they are.
pub fn write_validation(file: &str, text: &str) {
    if std::env::var_os("FRACAS_WRITE_VALIDATION").is_none() {
        return;
    }
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/validation");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(file), text).unwrap();
}

/// What a run cost: elements, steps, wall and CPU time of the stepping [s].
pub type Cost = (usize, u64, f64, f64);

/// A row of docs/validation/fe_accuracy_cost_*.csv: case, element, mesh, the cost, the error
/// in %, the measured value and its reference [m] (written in mm).
pub fn accuracy_cost_row(
    case: &str,
    element: &str,
    mesh: &str,
    (elements, steps, wall, cpu): Cost,
    value: f64,
    reference: f64,
) -> String {
    format!(
        "{case},{element},{mesh},{elements},{steps},{wall:.3},{cpu:.2},{:.3},{:.5},{:.5}",
        100.0 * (value / reference - 1.0),
        value * 1e3,
        reference * 1e3
    )
}

/// Writes docs/validation/fe_accuracy_cost_`name`.csv (`benches/fe_accuracy_cost.py`).
pub fn write_accuracy_cost(name: &str, rows: &[String]) {
    let mut out = String::from(
        "case,element,mesh,elements,steps,wall_s,cpu_s,error_pct,value_mm,reference_mm\n",
    );
    for r in rows {
        out.push_str(r);
        out.push('\n');
    }
    write_validation(&format!("fe_accuracy_cost_{name}.csv"), &out);
}

/// An elastic steel (7 850 kg/m³, 210 GPa, 0.3) shell4 plate named "plate", `a` × `b` centred
/// in z = 0 (`nx` × `ny` elements, thickness `t`, 3 points, stiffness hourglass 0.01), all its
/// nodes in the set `set`.
pub fn steel_plate(
    a: f64,
    b: f64,
    nx: usize,
    ny: usize,
    t: f64,
    set: &str,
) -> fracas::scene::fe::FeScene {
    use fracas::scene::fe::{ElementKind, FePart, FeScene, HourglassForm, NodeSet, ShellProps};
    let (nodes, conn) = fracas::suite::scenes::shell_grid([-0.5 * a, -0.5 * b], a, b, nx, ny);
    FeScene {
        node_sets: vec![NodeSet {
            name: set.into(),
            nodes: (0..nodes.len() as u32).collect(),
        }],
        nodes,
        parts: vec![FePart {
            name: "plate".into(),
            kind: ElementKind::Shell4,
            material: fracas::laws::solid::SolidMat::elastic(7850.0, 210e9, 0.3),
            connectivity: conn,
            ids: vec![],
            shell: Some(ShellProps {
                thickness: t,
                points: 3,
                hourglass: HourglassForm::Stiffness,
                hourglass_coefficient: 0.01,
            }),
            rigid: None,
        }],
        ..FeScene::default()
    }
}

/// The contact tests' options: dt = 0.5·dt_crit, the energy tracked, on `threads` threads.
pub fn half_dt_tracked(threads: usize) -> fracas::simulation::SimOptions {
    fracas::simulation::SimOptions {
        dt_safety: Some(0.5),
        threads: Some(threads),
        track_energy: true,
        ..Default::default()
    }
}
