//! Validation of the Belytschko–Lin–Tsay shell in the engine (issue 16's shell items): a
//! cantilever plate under a slowly applied tip load against Euler–Bernoulli, the roll-up of a
//! strip under an end moment 2πEI/L into a full circle (large rotations, the corotational
//! frame), the first frequency of a simply supported square plate against Kirchhoff, and a
//! long run at 0.9 of the critical time step. Each checks the hourglass energy against the
//! elastic energy and reports the energy balance (`Energy::created`).

use fracas::laws::solid::SolidMat;
use fracas::scene::fe::{
    ElementKind, FeCondition, FePart, FeScene, History, HourglassForm, NodeSet, ShellProps,
};
use fracas::scene::{DtPolicy, Scene};
use fracas::simulation::{SimOptions, Simulation};
use std::f64::consts::PI;

use crate::common::{accuracy_cost_row, process_cpu_s, write_accuracy_cost, Cost};

const E: f64 = 210e9;
const RHO: f64 = 7850.0;

/// A flat rectangular plate [0, lx] × [0, ly] in z = 0 of nx × ny quads (counter-clockwise,
/// normal +z), thickness t; node sets `xmin`, `xmax`, `ymin`, `ymax`, `all`. Node (i, j) has
/// index i + (nx + 1)·j.
fn plate(lx: f64, ly: f64, nx: usize, ny: usize, t: f64, nu: f64) -> FeScene {
    let idx = |i: usize, j: usize| (i + (nx + 1) * j) as u32;
    let mut nodes = vec![];
    for j in 0..=ny {
        for i in 0..=nx {
            nodes.push([lx * i as f64 / nx as f64, ly * j as f64 / ny as f64, 0.0]);
        }
    }
    let mut conn = vec![];
    for j in 0..ny {
        for i in 0..nx {
            conn.extend([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    let set = |name: &str, f: &dyn Fn(usize, usize) -> bool| NodeSet {
        name: name.into(),
        nodes: (0..=ny)
            .flat_map(|j| (0..=nx).map(move |i| (i, j)))
            .filter(|&(i, j)| f(i, j))
            .map(|(i, j)| idx(i, j))
            .collect(),
    };
    let node_sets = vec![
        set("xmin", &|i, _| i == 0),
        set("xmax", &|i, _| i == nx),
        set("ymin", &|_, j| j == 0),
        set("ymax", &|_, j| j == ny),
        set("all", &|_, _| true),
        // the far end without its corners, and its corners (consistent edge loads)
        set("xmax_inner", &|i, j| i == nx && j > 0 && j < ny),
        set("xmax_corners", &|i, j| i == nx && (j == 0 || j == ny)),
    ];
    FeScene {
        nodes,
        node_ids: vec![],
        parts: vec![FePart {
            name: "plate".into(),
            kind: ElementKind::Shell4,
            material: SolidMat::elastic(RHO, E, nu),
            connectivity: conn,
            ids: vec![],
            shell: Some(ShellProps {
                thickness: t,
                points: 5,
                hourglass: HourglassForm::Stiffness,
                hourglass_coefficient: 0.01,
            }),
            rigid: None,
        }],
        node_sets,
        conditions: vec![],
        contact: None,
        bridges: vec![],
    }
}

fn scene_of(fe: FeScene) -> Scene {
    Scene {
        fe,
        ..Scene::default()
    }
}

/// The critical time step of the scene as built.
fn dt_crit(fe: &FeScene) -> f64 {
    Simulation::new(
        scene_of(fe.clone()),
        SimOptions {
            threads: Some(1),
            ..SimOptions::default()
        },
    )
    .unwrap()
    .dt_crit()
}

/// A simulation at dt = `fraction`·dt_crit, policy stop, energy tracked, one thread.
fn sim_at(fe: FeScene, fraction: f64) -> Simulation {
    let dt = fraction * dt_crit(&fe);
    Simulation::new(
        scene_of(fe),
        SimOptions {
            dt: Some(dt),
            dt_policy: Some(DtPolicy::Stop),
            track_energy: true,
            threads: Some(1),
            ..SimOptions::default()
        },
    )
    .unwrap()
}

/// A smooth ramp 0 → 1 over [0, tr] ((1 − cos πt/tr)/2, sampled at 65 rows), 1 after.
fn smooth_ramp(tr: f64) -> History {
    let n = 64;
    let time: Vec<f64> = (0..=n).map(|k| tr * k as f64 / n as f64).collect();
    let factor = time.iter().map(|&t| 0.5 * (1.0 - (PI * t / tr).cos())).collect();
    History { time, factor }
}

fn fix(set: &str, dofs: u8) -> FeCondition {
    FeCondition::Fix {
        set: set.into(),
        dofs,
    }
}

const ALL: u8 = 0b11_1111;

/// Energy figures of a run: the largest elastic energy, the largest hourglass energy, the
/// largest |created| (invariant − initial) relative to the largest energy scale.
#[derive(Default, Debug)]
struct Watch {
    elastic: f64,
    hourglass: f64,
    created: f64,
    scale: f64,
}

impl Watch {
    fn see(&mut self, s: &Simulation) {
        let e = s.energy();
        self.elastic = self.elastic.max(e.elastic);
        self.hourglass = self.hourglass.max(e.hourglass);
        self.created = self.created.max(e.created().abs());
        self.scale = self.scale.max(e.scale());
    }
    fn report(&self, name: &str) {
        eprintln!(
            "{name}: max hourglass {:.3e} J = {:.3e} of max elastic {:.4e} J; max |created| {:.3e} J = {:.3e} of the energy scale {:.4e} J",
            self.hourglass,
            self.hourglass / self.elastic,
            self.elastic,
            self.created,
            self.created / self.scale,
            self.scale
        );
    }
}

/// A cantilever plate (1 m × 0.1 m × 0.01 m, `nx` × `ny` quads, `points` through the
/// thickness, ν = 0: no plate effect, the strip is a beam of E) under a tip load P = 1 N
/// ramped smoothly over 6 bending periods and held 4: the mean tip deflection over the hold
/// against PL³/3EI. Returns the cost, the tip deflection, the reference [m] and the energy
/// watch.
fn cantilever_plate(nx: usize, ny: usize, points: usize) -> (Cost, f64, f64, Watch) {
    let (l, b, t) = (1.0, 0.1, 0.01);
    let mut fe = plate(l, b, nx, ny, t, 0.0);
    fe.parts[0].shell.as_mut().unwrap().points = points;
    let p = 1.0; // total tip load [N], along −z, consistent on the edge: ¼, ½, ¼
    let ei = E * b * t.powi(3) / 12.0;
    // first bending period of the cantilever: ω₁ = 1.8751²√(EI/(ρbtL⁴))
    let t1 = 2.0 * PI / (1.8751f64.powi(2) * (ei / (RHO * b * t * l.powi(4))).sqrt());
    let tr = 6.0 * t1;
    fe.conditions.push(fix("xmin", ALL));
    let (inner, corner) = (1.0 / ny as f64, 0.5 / ny as f64);
    for (set, share) in [("xmax_inner", inner), ("xmax_corners", corner)] {
        fe.conditions.push(FeCondition::Load {
            set: set.into(),
            force: [0.0, 0.0, -share * p],
            moment: [0.0; 3],
            history: smooth_ramp(tr),
        });
    }
    let tip: Vec<usize> = fe.set("xmax", "").unwrap().nodes.iter().map(|&i| i as usize).collect();
    let mut s = sim_at(fe, 0.9);
    let dt = s.dt();
    let mut w = Watch::default();
    let hold = 4.0 * t1;
    let (mut sum, mut n) = (0.0, 0usize);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (clock, cpu0) = (std::time::Instant::now(), process_cpu_s());
    while s.time() < tr + hold {
        s.step().unwrap();
        w.see(&s);
        if s.time() > tr {
            let z = tip.iter().map(|&i| s.fe().pos[i][2]).sum::<f64>() / tip.len() as f64;
            sum += z;
            n += 1;
            lo = lo.min(z);
            hi = hi.max(z);
        }
    }
    let (wall, cpu) = (clock.elapsed().as_secs_f64(), process_cpu_s() - cpu0);
    let delta = -sum / n as f64;
    let reference = p * l.powi(3) / (3.0 * ei);
    eprintln!(
        "cantilever {nx}×{ny}, {points} points, ν = 0: {} steps of {dt:.3e} s ({wall:.2} s, {cpu:.2} s CPU), ramp {tr:.3} s ({:.1} periods), hold {hold:.3} s; mean tip deflection {delta:.5e} m, PL³/3EI {reference:.5e} m, ratio {:.5}; oscillation ±{:.2e} of it",
        s.step_count(),
        tr / t1,
        delta / reference,
        0.5 * (hi - lo) / delta,
    );
    w.report("cantilever");
    ((nx * ny, s.step_count(), wall, cpu), delta, reference, w)
}

#[test]
fn a_cantilever_plate_under_a_slow_tip_load_deflects_as_a_beam() {
    let (_, delta, reference, w) = cantilever_plate(20, 2, 5);
    assert!((delta / reference - 1.0).abs() < 0.02, "{delta} vs {reference}");
    assert!(w.hourglass < 0.01 * w.elastic, "{w:?}");
}

/// What accuracy costs in time for the shell (issue 16): the cantilever plate at three meshes
/// and 3 or 5 Gauss–Lobatto points, written to docs/validation/fe_accuracy_cost_shell.csv (the
/// columns of tests/fe_plasticity.rs) for `benches/fe_accuracy_cost.py`. The bending stress is
/// linear through the thickness, its moment quadratic: Simpson's rule (3 Lobatto points) is
/// already exact, so the two counts must give the same deflection to round-off and differ only
/// in time; each mesh within 2 % of beam theory, the hourglass energy below 1 %.
#[test]
#[ignore = "slow: six runs, about 2 min of CPU"]
fn shell_cantilevers_at_three_meshes_and_3_or_5_points() {
    let mut rows = vec![];
    for (nx, ny) in [(10, 1), (20, 2), (30, 3)] {
        let mut by_points = vec![];
        for points in [3, 5] {
            let (cost, delta, reference, w) = cantilever_plate(nx, ny, points);
            let (element, mesh) = (format!("shell4 {points} points"), format!("{nx}x{ny}"));
            rows.push(accuracy_cost_row("cantilever_shell", &element, &mesh, cost, delta, reference));
            assert!((delta / reference - 1.0).abs() < 0.02, "{nx}×{ny}, {points}: {delta}");
            assert!(w.hourglass < 0.01 * w.elastic, "{w:?}");
            by_points.push(delta);
        }
        assert!((by_points[0] / by_points[1] - 1.0).abs() < 1e-9, "{by_points:?}");
    }
    write_accuracy_cost("shell", &rows);
}

#[test]
fn a_strip_under_an_end_moment_of_2_pi_ei_over_l_rolls_into_a_circle() {
    // 1 m × 0.1 m × 0.01 m, ν = 0 (no anticlastic coupling: EI with E), one element across
    let knob = |name: &str, default: f64| -> f64 {
        std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
    };
    let (l, b, t, ne) = (1.0, 0.1, 0.01, 20);
    let mut fe = plate(l, b, ne, 1, t, 0.0);
    if let Some(sh) = fe.parts[0].shell.as_mut() {
        sh.hourglass_coefficient = knob("ROLLUP_HC", 0.01);
    }
    let ei = E * b * t.powi(3) / 12.0;
    let m = 2.0 * PI * ei / l;
    let t1 = 2.0 * PI / (1.8751f64.powi(2) * (ei / (RHO * b * t * l.powi(4))).sqrt());
    let tr = 10.0 * t1;
    fe.conditions.push(fix("xmin", ALL));
    if std::env::var("ROLLUP_FREE").is_err() {
        // the motion is planar (x–z, rotations about y): the global rotations about x and z
        // held on every node. Free (ROLLUP_FREE=1; ROLLUP_TRACE=N prints the tip every N
        // steps; ROLLUP_HC sets the hourglass coefficient) the tip twists off and folds, with
        // no energy created (a model instability fed by the end moment's work): at load
        // factor 0.195 without a drilling stiffness (the moment's part along the twisted tip
        // element's normal met none, shell.rs module doc); with the drilling penalty at about
        // 0.7 whatever its α (0.001, 0.01, 0.1, 1: 0.682, 0.688, 0.704, 0.722), later with a
        // stiffer membrane hourglass (h_c 0, 0.01, 0.05: 0.656, 0.688, 0.781). One across, the
        // in-plane bending is a membrane hourglass mode: ¼h_c·E·t gives it about 1.5·EI_y
        // instead of E·tb³/12 = 100·EI_y; the trend with h_c points there (not settled: the
        // scene caps h_c at 0.05, and a physical K_m = E·t·A·Σ(B₁ᵢ² + B₂ᵢ²)/24 is untried)
        fe.conditions.push(fix("all", 0b10_1000));
    }
    // about −y: the free end turns from +x towards +z, the strip curls up over the clamp
    fe.conditions.push(FeCondition::Load {
        set: "xmax".into(),
        force: [0.0; 3],
        moment: [0.0, -0.5 * m, 0.0],
        history: smooth_ramp(tr),
    });
    let tip: Vec<usize> = fe.set("xmax", "").unwrap().nodes.iter().map(|&i| i as usize).collect();
    let root: Vec<usize> = fe.set("xmin", "").unwrap().nodes.iter().map(|&i| i as usize).collect();
    let mut s = sim_at(fe, 0.8);
    let dt = s.dt();
    let mut w = Watch::default();
    let hold = 3.0 * t1;
    let mean = |s: &Simulation, set: &[usize]| -> [f64; 3] {
        std::array::from_fn(|c| set.iter().map(|&i| s.fe().pos[i][c]).sum::<f64>() / set.len() as f64)
    };
    let (mut sum, mut n, mut worst) = ([0.0; 3], 0usize, 0.0f64);
    let clock = std::time::Instant::now();
    let trace = std::env::var("ROLLUP_TRACE").is_ok();
    let trace_every: u64 = std::env::var("ROLLUP_TRACE").ok().and_then(|v| v.parse().ok()).unwrap_or(4000);
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    // the tip element's frame (nodes ne−1, ne, 2ne+1, 2ne, counter-clockwise): ê₁ along the
    // side ne−1 → ne, ê₃ the normal of the diagonals
    let tip_frame = |fe: &fracas::fe::FeSystem| -> ([f64; 3], [f64; 3]) {
        let x = |i: usize| fe.pos[i];
        let d = |a: [f64; 3], b: [f64; 3]| -> [f64; 3] { std::array::from_fn(|c| a[c] - b[c]) };
        let unit = |a: [f64; 3]| a.map(|c| c / dot(a, a).sqrt());
        let (d1, d2) = (d(x(2 * ne + 1), x(ne - 1)), d(x(2 * ne), x(ne)));
        let n3 = [d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0]];
        (unit(d(x(ne), x(ne - 1))), unit(n3))
    };
    while s.time() < tr + hold {
        if let Err(e) = s.step() {
            panic!("roll-up stopped at t = {:.4} s (load factor {:.4}): {e}", s.time(), 0.5 * (1.0 - (PI * s.time() / tr).cos()));
        }
        w.see(&s);
        if trace && s.step_count() % trace_every == 0 {
            let fe = s.fe();
            let off = (0..fe.pos.len()).map(|i| (fe.pos[i][1] - fe.pos0[i][1]).abs()).fold(0.0, f64::max);
            let wt: Vec<String> = tip.iter().map(|&i| format!("{:.2e},{:.2e},{:.2e}", fe.ang_vel[i][0], fe.ang_vel[i][1], fe.ang_vel[i][2])).collect();
            let pt: Vec<String> = tip.iter().map(|&i| format!("{:.4},{:.4},{:.4}", fe.pos[i][0], fe.pos[i][1], fe.pos[i][2])).collect();
            let wx = fe.ang_vel.iter().map(|p| p[0].abs().max(p[2].abs())).fold(0.0, f64::max);
            eprintln!("t {:.4} lf {:.3} max|Δy| {off:.2e} max|wx,wz| {wx:.2e} tip w {wt:?} tip x {pt:?}", s.time(), 0.5 * (1.0 - (PI * s.time() / tr).cos()));
            let (e1, e3) = tip_frame(fe);
            let comp: Vec<String> = tip.iter().map(|&i| format!("tors {:.2e} drill {:.2e}", dot(fe.ang_vel[i], e1), dot(fe.ang_vel[i], e3))).collect();
            let e = s.energy();
            eprintln!("    tip {comp:?}; K_rot {:.3e} J, K {:.3e} J, elastic {:.3e} J, hourglass {:.3e} J, created {:.3e} J", e.kinetic_rot, e.kinetic_trans, e.elastic, e.hourglass, e.created());
        }
        if s.time() > tr {
            let (a, r) = (mean(&s, &tip), mean(&s, &root));
            let d: [f64; 3] = std::array::from_fn(|c| a[c] - r[c]);
            for c in 0..3 {
                sum[c] += d[c];
            }
            n += 1;
            worst = worst.max((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt());
        }
    }
    let gap: [f64; 3] = std::array::from_fn(|c| sum[c] / n as f64);
    let gap_norm = (gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2]).sqrt();
    // the radius: the largest height of the nodes over the clamp is the diameter 2EI/M
    let top = (0..s.fe().pos.len()).map(|i| s.fe().pos[i][2]).fold(f64::MIN, f64::max);
    let e = s.energy();
    eprintln!(
        "roll-up {ne}×1, ν = 0, M = 2πEI/L = {m:.1} N·m: {} steps of {dt:.3e} s ({:.1} s), ramp {tr:.3} s, hold {hold:.3} s; mean tip − clamp {gap:?} m, |·| = {:.3e} L (largest over the hold {:.3e} L); height at the end {top:.5} m vs 2EI/M = {:.5} m; elastic at the end {:.5e} J vs M²L/2EI = {:.5e} J",
        s.step_count(),
        clock.elapsed().as_secs_f64(),
        gap_norm / l,
        worst / l,
        2.0 * ei / m,
        e.elastic,
        m * m * l / (2.0 * ei),
    );
    // out of the x–z plane at the end (the exact motion is planar)
    let off = (0..s.fe().pos.len()).map(|i| (s.fe().pos[i][1] - s.fe().pos0[i][1]).abs()).fold(0.0, f64::max);
    eprintln!(
        "roll-up: largest |Δy| at the end {off:.3e} m; plastic work (elastic material: 0) {:.3e} J = {:.3e} of the elastic",
        e.plastic,
        e.plastic / e.elastic
    );
    w.report("roll-up");
    assert!(gap_norm < 0.02 * l, "{gap:?}");
    assert!(w.hourglass < 0.01 * w.elastic, "{w:?}");
}

#[test]
fn a_simply_supported_square_plate_vibrates_at_the_kirchhoff_frequency() {
    let (a, t, nu, ne) = (1.0, 0.01, 0.3, 20);
    let mut fe = plate(a, a, ne, ne, t, nu);
    // hard simple support: w = 0 and the rotation about the edge's normal (the tangential
    // slope) held; in-plane displacements held on the edges (the drilling rotations free)
    fe.conditions.push(fix("xmin", 0b00_1111));
    fe.conditions.push(fix("xmax", 0b00_1111));
    fe.conditions.push(fix("ymin", 0b01_0111));
    fe.conditions.push(fix("ymax", 0b01_0111));
    let centre = ne / 2 + (ne + 1) * (ne / 2);
    let mut s = sim_at(fe, 0.9);
    let dt = s.dt();
    // the first mode's velocity field (w = v0 sin πx/a sin πy/a, Kirchhoff rotations
    // ωx = ∂w/∂y, ωy = −∂w/∂x)
    let v0 = 1e-3;
    for i in 0..s.fe().pos.len() {
        let [x, y, _] = s.fe().pos[i];
        let (sx, cx, sy, cy) = ((PI * x / a).sin(), (PI * x / a).cos(), (PI * y / a).sin(), (PI * y / a).cos());
        let b = s.fe().blocked[i];
        let v = [0.0, 0.0, if b & 4 == 0 { v0 * sx * sy } else { 0.0 }];
        let om = [
            if b & 8 == 0 { v0 * PI / a * sx * cy } else { 0.0 },
            if b & 16 == 0 { -v0 * PI / a * cx * sy } else { 0.0 },
            0.0,
        ];
        s.fe_mut().vel[i] = v;
        s.fe_mut().ang_vel[i] = om;
    }
    let d = E * t.powi(3) / (12.0 * (1.0 - nu * nu));
    let omega = PI * PI * (2.0 / (a * a)) * (d / (RHO * t)).sqrt();
    let period = 2.0 * PI / omega;
    let mut w = Watch::default();
    let mut crossings = vec![];
    let mut last = 0.0;
    let clock = std::time::Instant::now();
    while s.time() < 6.2 * period {
        s.step().unwrap();
        w.see(&s);
        let z = s.fe().pos[centre][2];
        if s.step_count() > 2 && (z > 0.0) != (last > 0.0) {
            crossings.push(s.time() - dt * z / (z - last));
        }
        last = z;
    }
    let k = crossings.len();
    assert!(k >= 8, "{crossings:?}");
    let measured = PI * (k - 1) as f64 / (crossings[k - 1] - crossings[0]);
    eprintln!(
        "SS plate {ne}×{ne}, a = {a} m, t = {t} m, ν = {nu}: {} steps of {dt:.3e} s ({:.1} s), {k} zero crossings; ω = {measured:.4} rad/s, Kirchhoff {omega:.4} rad/s, ratio {:.5}",
        s.step_count(),
        clock.elapsed().as_secs_f64(),
        measured / omega
    );
    w.report("SS plate");
    assert!((measured / omega - 1.0).abs() < 0.02, "{measured} vs {omega}");
    assert!(w.hourglass < 0.01 * w.elastic, "{w:?}");
}

/// 100 000 steps of a simply supported 10 × 10 plate at 0.9·dt_crit, started with its first
/// mode plus a random velocity field on every free DOF (the high modes, the ones a step too
/// long would blow up). Ignored by default: 20.8 s alone in the release test build (LTO off,
/// 16 codegen units) on a shared 2-core machine; run with `--ignored`.
#[test]
#[ignore]
fn a_shell_plate_at_0_9_critical_dt_stays_bounded_for_100000_steps() {
    let (a, t, nu, ne) = (0.5, 0.01, 0.3, 10);
    let mut fe = plate(a, a, ne, ne, t, nu);
    for set in ["xmin", "xmax", "ymin", "ymax"] {
        fe.conditions.push(fix(set, 0b00_0111));
    }
    let mut s = sim_at(fe, 0.9);
    let dt = s.dt();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..s.fe().pos.len() {
        let [x, y, _] = s.fe().pos[i];
        let b = s.fe().blocked[i];
        let mode = 1e-2 * (PI * x / a).sin() * (PI * y / a).sin();
        let v: [f64; 3] = std::array::from_fn(|c| {
            if b & (1 << c) != 0 {
                0.0
            } else {
                1e-3 * rnd() + if c == 2 { mode } else { 0.0 }
            }
        });
        let om: [f64; 3] = std::array::from_fn(|c| 1e-1 * rnd() * (c < 2) as u8 as f64);
        s.fe_mut().vel[i] = v;
        s.fe_mut().ang_vel[i] = om;
    }
    s.step().unwrap();
    let e0 = s.energy();
    let input = e0.kinetic_trans + e0.kinetic_rot + e0.elastic + e0.hourglass;
    let mut w = Watch::default();
    let (mut most, mut drift) = (0.0f64, 0.0f64);
    let clock = std::time::Instant::now();
    for _ in 0..100_000 {
        s.step().unwrap();
        w.see(&s);
        let e = s.energy();
        most = most.max(e.kinetic_trans + e.kinetic_rot + e.elastic + e.hourglass);
        drift = drift.max((e.invariant() - e0.invariant()).abs());
    }
    let e = s.energy();
    let end = e.kinetic_trans + e.kinetic_rot + e.elastic + e.hourglass;
    eprintln!(
        "stability {ne}×{ne} at 0.9 dt_crit: 100 000 steps of {dt:.3e} s in {:.1} s; input {input:.4e} J, largest K + U {:.6} of it, at the end {:.6}; largest |invariant − first| {:.3e} of the input",
        clock.elapsed().as_secs_f64(),
        most / input,
        end / input,
        drift / input,
    );
    w.report("stability");
    assert!(most < 1.01 * input && end > 0.99 * input, "{most} {end} vs {input}");
    assert!(drift < 0.01 * input, "{drift} vs {input}");
}

/// A J2 sheet (40 × 40 quads, 5 points, steel σ_y 250 MPa) stretched in its plane and bent by
/// a transverse velocity bump, 40 steps on one and on two threads: the same bits (nodes,
/// rotations, every point's stress and plastic strain), most points yielding.
#[test]
fn a_yielding_j2_shell_sheet_has_the_same_bits_on_one_and_two_threads() {
    use fracas::laws::solid::{Hardening, J2};
    let run = |threads: usize| {
        let mut fe = plate(1.0, 1.0, 40, 40, 5e-3, 0.3);
        fe.parts[0].material.plasticity = Some(J2 {
            yield_stress: 250e6,
            hardening: Hardening::Linear { modulus: 2.12e9 },
            rate: None,
            erosion_strain: None,
        });
        let mut s = Simulation::new(
            scene_of(fe),
            SimOptions {
                dt_safety: Some(0.5),
                threads: Some(threads),
                ..SimOptions::default()
            },
        )
        .unwrap();
        let rate = 2e-4 / s.dt();
        for i in 0..s.fe().pos.len() {
            let x = s.fe().pos[i];
            let bump = (PI * x[0]).sin() * (PI * x[1]).sin();
            s.fe_mut().vel[i] = [rate * (x[0] - 0.5), -0.3 * rate * (x[1] - 0.5), 2.0 * bump];
        }
        s.run(40).unwrap();
        let fe = s.fe();
        let yielding = fe
            .point_states(0)
            .iter()
            .filter(|p| p.plastic_strain > 0.0)
            .count();
        (
            fe.pos.clone(),
            fe.ang_vel.clone(),
            fe.point_states(0).to_vec(),
            yielding,
        )
    };
    let (one, two) = (run(1), run(2));
    eprintln!("J2 sheet: {} of {} points yielding", one.3, one.2.len());
    assert!(
        one.3 > one.2.len() / 2,
        "{} of {} points yield",
        one.3,
        one.2.len()
    );
    let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&one.0), bits(&two.0), "positions");
    assert_eq!(bits(&one.1), bits(&two.1), "angular velocities");
    let point_bits = |p: &[fracas::laws::solid::PointState]| -> Vec<u64> {
        p.iter()
            .flat_map(|q| q.stress.iter().chain([&q.plastic_strain]).map(|x| x.to_bits()))
            .collect()
    };
    assert_eq!(point_bits(&one.2), point_bits(&two.2), "point states");
}
