//! J2 plasticity of the tetrahedra in the engine (issue 16): the uniaxial bilinear curve of a
//! cube of 6 T4 / T10 with roller supports (loading, elastic unloading, plastic work), the
//! Taylor bar (OFHC Cu on a rigid wall, quarter cylinder) and what accuracy costs in time (the
//! Taylor bar and a cantilever under a tip load at three meshes, T4 and T10; the slow ones are
//! `#[ignore]`d and write `docs/validation/fe_accuracy_cost_*.csv` for
//! `benches/fe_accuracy_cost.py`).

use fracas::laws::solid::{Hardening, SolidMat, J2};
use fracas::scene::fe::{tet_block, ElementKind, FeCondition, FeScene, History, NodeSet};
use fracas::scene::Scene;
use fracas::simulation::{SimOptions, Simulation};
use std::time::Instant;

use crate::common::{accuracy_cost_row, process_cpu_s, write_accuracy_cost, write_validation, Cost};

/// The nodes of the set `name` of `fe`, as indices.
fn set_nodes(fe: &FeScene, name: &str) -> Vec<usize> {
    let set = fe.set(name, "").unwrap();
    set.nodes.iter().map(|&i| i as usize).collect()
}

fn scene_of(fe: FeScene) -> Scene {
    Scene {
        fe,
        ..Scene::default()
    }
}

/// A bilinear J2 material: tangent modulus `et` of the uniaxial curve (plastic modulus
/// H = E·E_t/(E − E_t)).
fn bilinear(density: f64, young: f64, poisson: f64, sy: f64, et: f64) -> SolidMat {
    SolidMat {
        plasticity: Some(J2 {
            yield_stress: sy,
            hardening: Hardening::Linear {
                modulus: young * et / (young - et),
            },
            rate: None,
            erosion_strain: None,
        }),
        ..SolidMat::elastic(density, young, poisson)
    }
}

// ---------------------------------------------------------------------------------------------
// 1. Uniaxial tension of one cube
// ---------------------------------------------------------------------------------------------

/// What the uniaxial test measured.
struct Uniaxial {
    /// Largest |σ_xx − bilinear(ε)| over the loading and unloading, / σ_y.
    curve: f64,
    /// Largest spread of σ_xx between the integration points, / σ_y.
    spread: f64,
    /// Largest |σ_yy|, |σ_zz| (the free lateral faces), / σ_y.
    lateral: f64,
    /// Unloading slope / E − 1.
    unload_slope: f64,
    /// Change of ε̄_p over the unloading (from 1e-7 below the peak strain).
    unload_ep: f64,
    /// Plastic work of the energy accounts / the closed form Σ V·(σ_y ε̄_p + ½Hε̄_p²) − 1.
    plastic_vs_closed: f64,
    /// (Plastic work) / (imposed work − elastic − kinetic) − 1 (energy dissipated).
    plastic_vs_balance: f64,
    steps: u64,
    eps_max: f64,
    /// (ε, mean σ_xx [Pa], mean ε̄_p) every `steps/400` steps, for the plot.
    samples: Vec<[f64; 3]>,
}

/// The cube's edge a = 1 cm and material (ρ, E, ν, σ_y, E_t): bilinear steel.
const UNI: (f64, f64, f64, f64, f64, f64) = (0.01, 7850.0, 200e9, 0.3, 200e6, 2e9);

/// The velocity factor of an imposed motion at speed `v` [m/s]: cosine ramps of duration `r`
/// [s] (sampled at 51 rows: the trapezoid of the samples travels (f₀ + f₁)/2·v·r exactly, by
/// symmetry) and holds between them.
struct Drive {
    history: History,
    v: f64,
    r: f64,
    /// The time [s], factor and displacement [m] at the end of the table.
    t: f64,
    f: f64,
    u: f64,
}

impl Drive {
    fn new(v: f64, r: f64) -> Drive {
        Drive {
            history: History {
                time: vec![0.0],
                factor: vec![0.0],
            },
            v,
            r,
            t: 0.0,
            f: 0.0,
            u: 0.0,
        }
    }

    /// The displacement of a ramp from the factor f0 to f1 [m].
    fn ramp_distance(&self, f0: f64, f1: f64) -> f64 {
        0.5 * (f0 + f1) * self.v * self.r
    }

    /// A ramp from the current factor to `f1`.
    fn ramp(&mut self, f1: f64) {
        let (t0, f0, n) = (self.t, self.f, 50);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let w = 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
            self.history.time.push(t0 + s * self.r);
            self.history.factor.push(f0 + (f1 - f0) * w);
        }
        self.u += self.ramp_distance(f0, f1);
        (self.t, self.f) = (t0 + self.r, f1);
    }

    /// A hold at the current factor (≠ 0), then a ramp to `f1` that ends at displacement
    /// `u_end` [m].
    fn ramp_to(&mut self, f1: f64, u_end: f64) {
        let hold = (u_end - self.u - self.ramp_distance(self.f, f1)) / (self.v * self.f);
        assert!(hold > 0.0, "no room for the ramp to {f1}: hold {hold}");
        self.t += hold;
        self.history.time.push(self.t);
        self.history.factor.push(self.f);
        self.u += self.f * self.v * hold;
        self.ramp(f1);
    }
}

/// A cube of 6 tetrahedra on rollers (x = 0, y = 0, z = 0), its x = a face pulled to a
/// logarithmic strain of 1 % in about `t_load` [s] (ε̇ = 0.01/t_load), through the yield
/// point at `slow` times that rate (1: uniform), then pushed back by 1.5·σ_max/E (elastic
/// unloading); smooth (cosine) velocity ramps of t_load/40.
fn uniaxial(kind: ElementKind, t_load: f64, slow: f64) -> Uniaxial {
    let (a, rho, e, nu, sy, et) = UNI;
    let h = e * et / (e - et);
    let mut fe = tet_block(
        "cube",
        [0.0; 3],
        [a; 3],
        [1, 1, 1],
        kind,
        bilinear(rho, e, nu, sy, et),
    )
    .unwrap();
    for (set, dofs) in [("xmin", 1), ("ymin", 2), ("zmin", 4)] {
        fe.conditions.push(FeCondition::Fix {
            set: set.into(),
            dofs,
        });
    }
    let (eps_max, sig_max) = (0.01f64, sy + et * (0.01 - sy / e));
    let (eps_y, unload) = (sy / e, 1.5 * sig_max / e);
    // the face's displacement at the logarithmic strain ε
    let u = |eps: f64| a * (eps.exp() - 1.0);
    let v = u(eps_max) / t_load;
    let mut d = Drive::new(v, t_load / 40.0);
    d.ramp(1.0);
    if slow < 1.0 {
        // through the yield point (0.9 to 1.1 ε_y) at the rate `slow`·v
        d.ramp_to(slow, u(0.9 * eps_y));
        d.ramp_to(1.0, u(1.1 * eps_y) + d.ramp_distance(slow, 1.0));
    }
    d.ramp_to(0.0, u(eps_max));
    d.ramp(-1.0);
    d.ramp_to(0.0, u(eps_max - unload));
    let t_end = d.t;
    let hist = d.history;
    fe.conditions.push(FeCondition::Velocity {
        set: "xmax".into(),
        dofs: 1,
        velocity: [v, 0.0, 0.0],
        history: hist,
    });
    let xmax = set_nodes(&fe, "xmax");
    let mut s = Simulation::new(
        scene_of(fe),
        SimOptions {
            dt_safety: Some(0.5),
            threads: Some(1),
            track_energy: true,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let every = ((t_end / s.dt()) as u64 / 400).max(1);
    let bil = |eps: f64| {
        if eps <= sy / e {
            e * eps
        } else {
            sy + et * (eps - sy / e)
        }
    };
    let (mut curve, mut spread, mut lateral) = (0.0f64, 0.0f64, 0.0f64);
    let (mut top, mut top_sig) = (f64::NEG_INFINITY, 0.0);
    let mut unload_ep = None;
    let (mut last_eps, mut last_sig, mut last_ep) = (0.0, 0.0, 0.0);
    let mut steps = 0;
    let mut samples = vec![];
    while s.time() < t_end {
        // the step's forces are taken at the positions it starts from
        let lx = xmax.iter().map(|&i| s.fe().pos[i][0]).sum::<f64>() / xmax.len() as f64;
        let eps = (lx / a).ln();
        s.step().unwrap();
        steps += 1;
        let pts = s.fe().point_states(0);
        let sxx = pts.iter().map(|p| p.stress[0]).sum::<f64>() / pts.len() as f64;
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.stress[0]), h.max(p.stress[0]))
            });
        spread = spread.max((hi - lo) / sy);
        for p in pts {
            lateral = lateral.max(p.stress[1].abs().max(p.stress[2].abs()) / sy);
        }
        let ep = pts.iter().map(|p| p.plastic_strain).sum::<f64>() / pts.len() as f64;
        // past the peak strain the reference is the elastic line from the peak; the unloading
        // of the ε̄_p check starts once the imposed strain is 1e-7 below its peak: E·1e-7 =
        // 1e-4 σ_y, above the ringing of the slow crossing (check_uniaxial), so from there on
        // no point's trial stress can reach the yield surface (before it, at the turning
        // point, the strain stands still and the ringing may still touch the surface)
        if eps > top {
            (top, top_sig) = (eps, sxx);
        } else if eps < top - 1e-7 && unload_ep.is_none() {
            unload_ep = Some(ep);
        }
        let want = if eps < top {
            top_sig - e * (top - eps)
        } else {
            bil(eps)
        };
        curve = curve.max((sxx - want).abs() / sy);
        (last_eps, last_sig, last_ep) = (eps, sxx, ep);
        if steps % every == 0 {
            samples.push([eps, sxx, ep]);
        }
    }
    let unload_slope = (top_sig - last_sig) / (top - last_eps) / e - 1.0;
    // closed form of the plastic work: Σ_points V·∫σ_y dε̄_p (current volumes)
    let en = s.energy();
    let vol = a * a * a; // isochoric plastic flow; the elastic volume change is (1−2ν)σ/E
    let epb = last_ep;
    let closed = vol * (sy * epb + 0.5 * h * epb * epb);
    let dissipated = en.imposed_work - en.elastic - en.kinetic_trans;
    Uniaxial {
        curve,
        spread,
        lateral,
        unload_slope,
        unload_ep: last_ep - unload_ep.expect("an unloading"),
        plastic_vs_closed: en.plastic / closed - 1.0,
        plastic_vs_balance: en.plastic / dissipated - 1.0,
        steps,
        eps_max: top,
        samples,
    }
}

fn report_uniaxial(kind: ElementKind, drive: &str, u: &Uniaxial) {
    eprintln!(
        "{}, {drive}: {} steps, ε_max {:.5}; |σ_xx − bilinear| ≤ {:.3e} σ_y, point \
         spread {:.2e} σ_y, lateral |σ| ≤ {:.2e} σ_y; unloading slope/E − 1 = {:.3e}, Δε̄_p \
         {:.2e}; W_p/closed form − 1 = {:.3e}, W_p/(W_imposed − E_el − E_kin) − 1 = {:.3e}",
        kind.name(),
        u.steps,
        u.eps_max,
        u.curve,
        u.spread,
        u.lateral,
        u.unload_slope,
        u.unload_ep,
        u.plastic_vs_closed,
        u.plastic_vs_balance
    );
}

/// The element is loaded dynamically: the stress deviates from the bilinear law by the
/// ringing that the yield kink starts. At yield the lateral strain rate jumps from −ν·ε̇ to
/// −(½ − (½ − ν)E_t/E)·ε̇, so the free lateral faces (at a from the rollers) must change speed
/// by Δv ≈ 0.2·ε̇·a at once; the element rings with a stress amplitude of order ρ·c·Δv
/// (7850·5800·0.2·0.5/s·0.01 m ≈ 4.6e4 Pa = 2.3e-4 σ_y at ε̇ = 0.5/s), undamped (no viscosity
/// in the model), while the smooth ramps (0.5 ms, 70 periods 4a/c of the lateral mode)
/// excite next to nothing and the axial inertia ρ·a·dv/dt is < 1 Pa. So the deviation is
/// proportional to the rate at which the kink is crossed: the test loads at ε̇ = 0.5/s
/// throughout, then crosses 0.9–1.1 ε_y at 1/16 of it (the rest at 0.5/s), checks that the
/// deviations fall by more than 8 (16 if the kink is all of it) and holds the slow crossing to
/// the bounds below. "Exactly" is the slow crossing's: the bilinear curve and zero lateral
/// stress to 2e-5 σ_y, the unloading slope E, no plastic flow at all once unloading (the
/// ringing, < 2e-5 σ_y, cannot reach the yield surface after the 1e-4 σ_y drop that starts
/// the unloading). The slow run's curve is written to docs/validation/fe_uniaxial_<kind>.csv
/// for `benches/fe_accuracy_cost.py` (bit-identical run to run: no timing in it).
fn check_uniaxial(kind: ElementKind) {
    let fast = uniaxial(kind, 20e-3, 1.0);
    report_uniaxial(kind, "uniform ε̇ = 0.5/s", &fast);
    let u = uniaxial(kind, 20e-3, 1.0 / 16.0);
    report_uniaxial(kind, "yield crossed at ε̇/16", &u);
    let mut csv = String::from("strain,stress_xx_pa,plastic_strain\n");
    for [eps, sxx, ep] in &u.samples {
        csv.push_str(&format!("{eps:.9e},{sxx:.9e},{ep:.9e}\n"));
    }
    write_validation(&format!("fe_uniaxial_{}.csv", kind.name()), &csv);
    let (ratio, lateral_ratio) = (fast.curve / u.curve, fast.lateral / u.lateral);
    eprintln!(
        "deviation ratio (uniform / slow crossing): curve {ratio:.2}, lateral {lateral_ratio:.2}"
    );
    assert!(
        ratio > 8.0,
        "the deviation does not fall with the rate: {ratio}"
    );
    assert!(
        lateral_ratio > 8.0,
        "the lateral stress does not fall with the rate: {lateral_ratio}"
    );
    for r in [&fast, &u] {
        assert!((r.eps_max - 0.01).abs() < 1e-9, "ε_max {}", r.eps_max);
    }
    assert!(
        u.curve < 2e-5,
        "σ_xx off the bilinear curve by {} σ_y",
        u.curve
    );
    assert!(u.lateral < 2e-5, "lateral stress {} σ_y", u.lateral);
    assert!(u.unload_slope.abs() < 2e-5, "slope {}", u.unload_slope);
    assert!(
        u.unload_ep == 0.0,
        "plastic flow in the unloading: {}",
        u.unload_ep
    );
    // the plastic work against its closed form (volume change (1−2ν)σ/E ≈ 4e-4 at most) and
    // against the energy dissipated
    assert!(u.plastic_vs_closed.abs() < 1e-3, "{}", u.plastic_vs_closed);
    assert!(
        u.plastic_vs_balance.abs() < 1e-3,
        "{}",
        u.plastic_vs_balance
    );
}

#[test]
fn a_t4_cube_in_uniaxial_tension_follows_the_bilinear_curve_and_unloads_elastically() {
    check_uniaxial(ElementKind::Tet4);
}

#[test]
fn a_t10_cube_in_uniaxial_tension_follows_the_bilinear_curve_and_unloads_elastically() {
    check_uniaxial(ElementKind::Tet10);
}

// ---------------------------------------------------------------------------------------------
// 2. Taylor bar
// ---------------------------------------------------------------------------------------------

const L0: f64 = 32.4e-3;
const R0: f64 = 3.2e-3;
/// Final length of the code comparisons quoted in docs/fe.md §3
/// (21.42–21.47 mm; Wilkins & Guinan 1973 for the experiments).
const LF_REF: f64 = 21.45e-3;

fn copper() -> SolidMat {
    bilinear(8930.0, 117e9, 0.35, 400e6, 100e6)
}

/// A quarter cylinder (radius R0, length L0 along z, x ≥ 0, y ≥ 0) of tetrahedra: the
/// structured block [0,1]² × [0,L0] (`n` cells across, `nz` along) mapped to the quarter disk
/// by the concentric map (Shirley & Chiu 1997: the squares max(u, v) = r onto the arcs of
/// radius r·R0, a uniform Jacobian π/4), which keeps u = 0 and v = 0 on the planes x = 0, y = 0;
/// T10 mid-side nodes are mapped too (curved edges on the mantle). Node sets xmin, ymin (the
/// symmetry planes), zmin (the impact face), zmax and "all".
fn quarter_cylinder(kind: ElementKind, n: usize, nz: usize) -> FeScene {
    let mut fe = tet_block("bar", [0.0; 3], [1.0, 1.0, L0], [n, n, nz], kind, copper()).unwrap();
    let quarter = std::f64::consts::FRAC_PI_4;
    for x in fe.nodes.iter_mut() {
        let (u, v) = (x[0], x[1]);
        let (r, phi) = if u == 0.0 && v == 0.0 {
            (0.0, 0.0)
        } else if u >= v {
            (u, quarter * v / u)
        } else {
            (v, 2.0 * quarter - quarter * u / v)
        };
        x[0] = R0 * r * phi.cos();
        x[1] = R0 * r * phi.sin();
        if u == 0.0 {
            x[0] = 0.0;
        }
        if v == 0.0 {
            x[1] = 0.0;
        }
    }
    fe.node_sets.push(NodeSet {
        name: "all".into(),
        nodes: (0..fe.nodes.len() as u32).collect(),
    });
    fe.conditions.push(FeCondition::Initial {
        set: "all".into(),
        velocity: [0.0, 0.0, -227.0],
    });
    for (set, dofs) in [("xmin", 1), ("ymin", 2), ("zmin", 4)] {
        fe.conditions.push(FeCondition::Fix {
            set: set.into(),
            dofs,
        });
    }
    fe
}

struct Taylor {
    elements: usize,
    steps: u64,
    wall: f64,
    cpu: f64,
    length: f64,
    foot_radius: f64,
    ep_max: f64,
}

fn taylor(kind: ElementKind, n: usize, nz: usize, threads: usize) -> Taylor {
    let fe = quarter_cylinder(kind, n, nz);
    let elements = fe.parts[0].elements();
    let axis = (0..fe.nodes.len())
        .find(|&i| fe.nodes[i] == [0.0, 0.0, L0])
        .expect("a node on the axis at the free end");
    let foot = set_nodes(&fe, "zmin");
    let mut s = Simulation::new(
        scene_of(fe),
        SimOptions {
            dt_safety: Some(0.5),
            threads: Some(threads),
            track_energy: false,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let mass = s.fe().mass.iter().sum::<f64>();
    let want = 8930.0 * std::f64::consts::PI * R0 * R0 * L0 / 4.0;
    if kind == ElementKind::Tet4 {
        // straight edges: the section is the polygon of 2n equal chords of the quarter circle,
        // of area (π R0²/4)·sin(x)/x with x = π/(4n) (−1.1 % at n = 3)
        let x = std::f64::consts::FRAC_PI_4 / n as f64;
        let chords = want * x.sin() / x;
        assert!(
            (mass / chords - 1.0).abs() < 1e-12,
            "mass {mass} vs {chords}"
        );
    } else {
        // the mantle's mid-side nodes on the circle: curved edges, close to the cylinder
        assert!((mass / want - 1.0).abs() < 0.01, "mass {mass} vs {want}");
    }
    let (t0, cpu0) = (Instant::now(), process_cpu_s());
    let mut steps = 0;
    while s.time() < 80e-6 {
        s.step().unwrap();
        steps += 1;
    }
    let (wall, cpu) = (t0.elapsed().as_secs_f64(), process_cpu_s() - cpu0);
    let f = s.fe();
    let foot_radius = foot
        .iter()
        .map(|&i| (f.pos[i][0].powi(2) + f.pos[i][1].powi(2)).sqrt())
        .fold(0.0, f64::max);
    let ep_max = f
        .point_states(0)
        .iter()
        .map(|p| p.plastic_strain)
        .fold(0.0, f64::max);
    Taylor {
        elements,
        steps,
        wall,
        cpu,
        length: f.pos[axis][2],
        foot_radius,
        ep_max,
    }
}

fn report_taylor(kind: ElementKind, n: usize, nz: usize, t: &Taylor) -> f64 {
    let err = t.length / LF_REF - 1.0;
    eprintln!(
        "Taylor {} {n}x{n}x{nz}: {} elements, {} steps, {:.2} s ({:.2} s CPU); L_f {:.3} mm ({:+.2} % of \
         {:.2} mm), R_f {:.3} mm, max ε̄_p {:.2}",
        kind.name(),
        t.elements,
        t.steps,
        t.wall,
        t.cpu,
        t.length * 1e3,
        100.0 * err,
        LF_REF * 1e3,
        t.foot_radius * 1e3,
        t.ep_max
    );
    err
}

#[test]
fn a_coarse_t10_taylor_bar_ends_within_five_percent_of_the_reference_length() {
    let t = taylor(ElementKind::Tet10, 2, 12, 2);
    let err = report_taylor(ElementKind::Tet10, 2, 12, &t);
    assert!(err.abs() < 0.05, "L_f {} mm", t.length * 1e3);
}

fn taylor_meshes(kind: ElementKind, meshes: &[(usize, usize)]) {
    let mut rows = vec![];
    let mut errs = vec![];
    for &(n, nz) in meshes {
        let t = taylor(kind, n, nz, 1);
        let err = report_taylor(kind, n, nz, &t);
        rows.push(accuracy_cost_row(
            "taylor",
            kind.name(),
            &format!("{n}x{n}x{nz}"),
            (t.elements, t.steps, t.wall, t.cpu),
            t.length,
            LF_REF,
        ));
        errs.push(err);
        write_accuracy_cost(&format!("taylor_{}", kind.name()), &rows);
    }
    for (e, m) in errs.iter().zip(meshes) {
        assert!(
            e.abs() < 0.05,
            "{} mesh {m:?}: error {:.2} %",
            kind.name(),
            100.0 * e
        );
    }
}

#[test]
#[ignore = "slow: three meshes, 41 s of CPU"]
fn t4_taylor_bars_at_three_meshes_against_the_reference_length() {
    taylor_meshes(ElementKind::Tet4, &[(3, 15), (5, 25), (8, 40)]);
}

#[test]
#[ignore = "slow: three meshes, about 5 min of CPU"]
fn t10_taylor_bars_at_three_meshes_against_the_reference_length() {
    taylor_meshes(ElementKind::Tet10, &[(2, 12), (3, 18), (4, 24)]);
}

// ---------------------------------------------------------------------------------------------
// 3. Cantilever under a tip load
// ---------------------------------------------------------------------------------------------

/// Tip deflection of a steel cantilever (L = 0.5 m, 0.05 × 0.05 m, the x = 0 face clamped) under
/// a tip load P = 1 kN spread over the nodes of the x = L face, ramped over two fundamental
/// periods T₁ (Euler–Bernoulli) and held: the mean over the following T₁ against Timoshenko's
/// PL³/3EI + PL/κGA (κ = 10(1+ν)/(12+11ν)). Returns the cost, the mean tip deflection and
/// Timoshenko's [m].
fn cantilever(kind: ElementKind, n: usize) -> (Cost, f64, f64) {
    let (l, b, rho, e, nu, p) = (0.5, 0.05, 7850.0, 210e9, 0.3, 1e3);
    let mut fe = tet_block(
        "beam",
        [0.0; 3],
        [l, b, b],
        [10 * n, n, n],
        kind,
        SolidMat::elastic(rho, e, nu),
    )
    .unwrap();
    let elements = fe.parts[0].elements();
    let tip = set_nodes(&fe, "xmax");
    let i_area = b.powi(4) / 12.0;
    let w1 = 1.8751f64.powi(2) * (e * i_area / (rho * b * b * l.powi(4))).sqrt();
    let t1 = 2.0 * std::f64::consts::PI / w1;
    fe.conditions.push(FeCondition::Fix {
        set: "xmin".into(),
        dofs: 7,
    });
    fe.conditions.push(FeCondition::Load {
        set: "xmax".into(),
        force: [0.0, 0.0, -p / tip.len() as f64],
        moment: [0.0; 3],
        history: History {
            time: vec![0.0, 2.0 * t1],
            factor: vec![0.0, 1.0],
        },
    });
    let g = e / (2.0 * (1.0 + nu));
    let kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let want = p * l.powi(3) / (3.0 * e * i_area) + p * l / (kappa * g * b * b);
    let mut s = Simulation::new(
        scene_of(fe),
        SimOptions {
            dt_safety: Some(0.5),
            threads: Some(1),
            track_energy: false,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let (t0, cpu0) = (Instant::now(), process_cpu_s());
    let (mut sum, mut span, mut steps) = (0.0, 0.0, 0);
    while s.time() < 3.0 * t1 {
        let dt = s.dt();
        let in_window = s.time() >= 2.0 * t1;
        s.step().unwrap();
        steps += 1;
        if in_window {
            let f = s.fe();
            let w = tip.iter().map(|&i| f.pos[i][2] - f.pos0[i][2]).sum::<f64>() / tip.len() as f64;
            sum += -w * dt;
            span += dt;
        }
    }
    let (wall, cpu) = (t0.elapsed().as_secs_f64(), process_cpu_s() - cpu0);
    let got = sum / span;
    let err = got / want - 1.0;
    eprintln!(
        "cantilever {} n = {n}: {elements} elements, {steps} steps, {wall:.2} s ({cpu:.2} s \
         CPU); tip {:.4} mm vs \
         Timoshenko {:.4} mm ({:+.2} %)",
        kind.name(),
        got * 1e3,
        want * 1e3,
        100.0 * err
    );
    ((elements, steps, wall, cpu), got, want)
}

#[test]
fn a_coarse_t10_cantilever_bends_as_a_timoshenko_beam() {
    let (_, got, want) = cantilever(ElementKind::Tet10, 1);
    let err = got / want - 1.0;
    // a quadratic element with one cell across the depth: a few per cent stiff
    assert!(err.abs() < 0.05, "{}", err);
}

/// The three meshes of a cantilever: the CSV, then the bounds. The tip deflection converges
/// from below (too stiff, shear locking of the coarse meshes): |error| must fall at each
/// refinement and the finest be within `finest` of Timoshenko.
fn cantilever_meshes(kind: ElementKind, meshes: &[usize], finest: f64) {
    let mut rows = vec![];
    let mut errs = vec![];
    for &n in meshes {
        let (cost, got, want) = cantilever(kind, n);
        let mesh = format!("{}x{n}x{n}", 10 * n);
        rows.push(accuracy_cost_row(
            "cantilever",
            kind.name(),
            &mesh,
            cost,
            got,
            want,
        ));
        errs.push(got / want - 1.0);
        write_accuracy_cost(&format!("cantilever_{}", kind.name()), &rows);
    }
    for w in errs.windows(2) {
        assert!(
            w[1].abs() < w[0].abs(),
            "{}: no convergence, errors {errs:?}",
            kind.name()
        );
    }
    let last = *errs.last().unwrap();
    assert!(
        last.abs() < finest,
        "{}: finest mesh off by {:.2} %",
        kind.name(),
        100.0 * last
    );
}

#[test]
#[ignore = "slow: three meshes, 66 s of CPU"]
fn t4_cantilevers_at_three_meshes() {
    // constant-strain tets lock in bending: with 4 cells across the depth the tip is still
    // about a fifth short (−78, −49, −21 % measured on 1, 2, 4 cells)
    cantilever_meshes(ElementKind::Tet4, &[1, 2, 4], 0.3);
}

#[test]
#[ignore = "slow: three meshes, about 7 min of CPU"]
fn t10_cantilevers_at_three_meshes() {
    cantilever_meshes(ElementKind::Tet10, &[1, 2, 3], 0.02);
}
