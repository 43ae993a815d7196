//! Single-contact scenes with closed-form answers: the linear (Cundall–Strack) spring of
//! YADE's FrictPhys, integrated by the leapfrog.
//!
//! - Head-on collision of a linear spring kn with reduced mass m*: contact duration
//!   π·√(m*/kn), restitution 1 (no damping).
//! - Block sliding on a plane: Coulomb deceleration μ·g, μ = tan(min φ).
//! - Sphere rolling down a slope without slip: a = g·sinθ/(1 + I/(m·a²)) → 5/7·g·sinθ for a
//!   solid sphere (I = 2/5·m·r²) with lever arm a = r.
//!
//! Numerical error of the leapfrog on a linear spring of frequency ω: the discrete frequency
//! ω̃ obeys sin(ω̃·dt/2) = ω·dt/2, so the half period is short by (ω·dt)²/24 relative, and the
//! force switching on/off between two samples (entry and exit of the contact) changes the
//! leapfrog's invariant by ½·kn·u_n·u_{n+1}, |u| ≤ |v|·dt, i.e. by at most (ω·dt)²/4 of the
//! kinetic energy at each of the two crossings. Every tolerance below is written from these.

use fracas::laws::contact::FrictMat;
use fracas::scene::Scene;
use fracas::state::spheres::Wall;
use fracas::{SimOptions, Simulation};
use std::f64::consts::PI;

const R: f64 = 0.01;
const YOUNG: f64 = 1e7;
const RHO: f64 = 2600.0;

fn mat(name: &str, friction_angle: f64) -> FrictMat {
    FrictMat {
        name: name.into(),
        young: YOUNG,
        poisson: 0.3,
        friction_angle,
        density: RHO,
    }
}

fn floor(material: u32) -> Wall {
    Wall {
        id: 100,
        axis: 2,
        sense: 1,
        position: 0.0,
        velocity: 0.0,
        material,
    }
}

/// Time at which the gap `g` (sampled at t_k = k·dt) becomes negative (`entering`) or positive,
/// linearly interpolated between the two samples around the change, searching from `start`.
/// Between two samples a body moves at the constant mid-step velocity, so the interpolation
/// is exact for the discrete trajectory.
fn crossing(g: &[f64], dt: f64, start: usize, entering: bool) -> (f64, usize) {
    for k in start.max(1)..g.len() {
        let (a, b) = (g[k - 1], g[k]);
        let crossed = if entering {
            a >= 0.0 && b < 0.0
        } else {
            a <= 0.0 && b > 0.0
        };
        if crossed {
            return ((k - 1) as f64 * dt + dt * a / (a - b), k);
        }
    }
    panic!("no crossing found after sample {start}");
}

struct Collision {
    duration: f64,
    v_in: f64,
    v_out: f64,
    omega_dt: f64,
    expected: f64,
}

/// Runs a collision; `gap(sim)` is the signed surface gap, `vrel(sim)` the relative normal
/// velocity (positive when closing).
fn collide(
    sc: Scene,
    omega: f64,
    gap: impl Fn(&Simulation) -> f64,
    vrel: impl Fn(&Simulation) -> f64,
) -> Collision {
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.01),
            ..Default::default()
        },
    )
    .unwrap();
    let dt = sim.dt();
    let v_in = vrel(&sim);
    let mut g = vec![gap(&sim)];
    // approach + contact + a few hundred steps of separation
    let t_contact = PI / omega;
    let steps = ((g[0] / v_in + 2.0 * t_contact) / dt) as usize + 200;
    for _ in 0..steps {
        sim.step().unwrap();
        g.push(gap(&sim));
    }
    let (t_in, k_in) = crossing(&g, dt, 1, true);
    let (t_out, k_out) = crossing(&g, dt, k_in, false);
    assert!(g[k_out..].iter().all(|&x| x > 0.0), "bodies met again");
    let v_out = -vrel(&sim);
    Collision {
        duration: t_out - t_in,
        v_in,
        v_out,
        omega_dt: omega * dt,
        expected: t_contact,
    }
}

fn check(c: &Collision, what: &str) {
    let rel = c.duration / c.expected - 1.0;
    // discrete frequency of the leapfrog: sin(ω̃·dt/2) = ω·dt/2
    let omega_disc = 2.0 * (0.5 * c.omega_dt).asin() / c.omega_dt; // ω̃/ω
    let rel_disc = c.duration * omega_disc / c.expected - 1.0;
    println!("{what}: duration vs the leapfrog's half period pi/omega~: rel {rel_disc:+.3e}");
    let e = c.v_out / c.v_in;
    println!(
        "{what}: omega*dt = {:.4e}, duration {:.9e} s vs pi*sqrt(m/kn) = {:.9e} s (rel {:+.3e}), restitution {:.9} (1 {:+.3e})",
        c.omega_dt,
        c.duration,
        c.expected,
        rel,
        e,
        e - 1.0
    );
    // The leapfrog's half period π/ω̃ is short by (ω dt)²/24.
    let tol = c.omega_dt.powi(2) / 12.0;
    assert!(
        rel.abs() < tol,
        "{what}: contact duration off by {rel:e} (bound {tol:e})"
    );
    // What is left is the phase of the discrete sinusoid through the last free-flight samples,
    // O(dt·(ω dt)²) at each crossing, i.e. O((ω dt)³) of π/ω.
    let tol_disc = c.omega_dt.powi(3);
    assert!(
        rel_disc.abs() < tol_disc,
        "{what}: duration off pi/omega~ by {rel_disc:e} (bound {tol_disc:e})"
    );
    // Invariant changes by at most (ω dt)²/4 of the kinetic energy at each crossing, so |e² − 1|
    // ≤ (ω dt)²/2 and |e − 1| ≤ (ω dt)²/4.
    let tol_e = 0.25 * c.omega_dt.powi(2);
    assert!(
        (e - 1.0).abs() < tol_e,
        "{what}: restitution {e} (bound 1 ± {tol_e:e})"
    );
    assert!((e - 1.0).abs() < 1e-3);
}

#[test]
fn head_on_equal_spheres_duration_and_restitution() {
    let mut sc = Scene::default();
    let m = sc.add_material(mat("a", 0.5));
    sc.add_sphere(0, [0.0; 3], R, m);
    sc.add_sphere(1, [2.0 * R + 2e-4, 0.0, 0.0], R, m);
    sc.spheres.vel[0] = [1.0, 0.0, 0.0];
    let mass = sc.spheres.mass[0];
    let kn = 2.0 * YOUNG * R * YOUNG * R / (YOUNG * R + YOUNG * R);
    assert_eq!(kn, YOUNG * R);
    let omega = (kn / (0.5 * mass)).sqrt();
    let gap = |s: &Simulation| s.de().spheres.pos[1][0] - s.de().spheres.pos[0][0] - 2.0 * R;
    let vrel = |s: &Simulation| s.de().spheres.vel[0][0] - s.de().spheres.vel[1][0];
    let c = collide(sc.clone(), omega, gap, vrel);
    check(&c, "sphere-sphere");
    // equal masses exchange their velocities; momentum is conserved to round-off
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.01),
            ..Default::default()
        },
    )
    .unwrap();
    sim.run((2.0 * PI / omega / sim.dt()) as u64 + 400).unwrap();
    let (v0, v1) = (sim.de().spheres.vel[0], sim.de().spheres.vel[1]);
    assert!(
        (v0[0] + v1[0] - 1.0).abs() < 1e-14,
        "momentum {}",
        v0[0] + v1[0]
    );
    // v0_out = (1 − e)·v_in/2
    assert!(
        v0[0].abs() < 0.125 * c.omega_dt.powi(2),
        "striker keeps {}",
        v0[0]
    );
    assert_eq!(
        [v0[1], v0[2], v1[1], v1[2]],
        [0.0; 4],
        "head-on stays on the line of centres"
    );
    assert_eq!(
        sim.de().spheres.ang_vel,
        vec![[0.0; 3]; 2],
        "no tangential force, no spin"
    );
}

#[test]
fn sphere_on_wall_duration_and_restitution() {
    let mut sc = Scene::default();
    let m = sc.add_material(mat("a", 0.5));
    sc.add_sphere(0, [0.0, 0.0, R + 2e-4], R, m);
    sc.spheres.vel[0] = [0.0, 0.0, -1.0];
    sc.walls.push(floor(m));
    let mass = sc.spheres.mass[0];
    let kn = YOUNG * R; // 2·E·R·E·R/(E·R + E·R): the wall's "radius" is the sphere's
    let omega = (kn / mass).sqrt();
    let c = collide(
        sc,
        omega,
        |s| s.de().spheres.pos[0][2] - R,
        |s| -s.de().spheres.vel[0][2],
    );
    check(&c, "sphere-wall");
}

#[test]
fn block_sliding_decelerates_at_mu_g() {
    let g = 9.81;
    let mut sc = Scene::default();
    let ms = sc.add_material(mat("sphere", 0.5));
    let mw = sc.add_material(mat("wall", 0.3)); // the contact takes the smaller angle
    let mu = 0.3f64.tan();
    let v0 = 0.2;
    sc.add_sphere(0, [0.0; 3], R, ms);
    let mass = sc.spheres.mass[0];
    let kn = YOUNG * R;
    sc.spheres.pos[0][2] = R - mass * g / kn; // static overlap: no bounce
    sc.spheres.vel[0] = [v0, 0.0, 0.0];
    sc.spheres.blocked[0] = 0b111_000;
    sc.walls.push(floor(mw));
    sc.settings.gravity = [0.0, 0.0, -g];
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.1),
            ..Default::default()
        },
    )
    .unwrap();
    let dt = sim.dt();
    let t_stop = v0 / (mu * g);
    let n = (0.8 * t_stop / dt) as usize;
    let mut vx = Vec::with_capacity(n);
    let mut zmax: f64 = 0.0;
    let z0 = sim.de().spheres.pos[0][2];
    let mut friction_0 = 0.0;
    for k in 0..n {
        sim.step().unwrap();
        if k == 0 {
            friction_0 = sim.energy().friction;
        }
        vx.push(sim.de().spheres.vel[0][0]);
        zmax = zmax.max((sim.de().spheres.pos[0][2] - z0).abs());
    }
    // the shear spring loads in μ·m·g/(ks·v0·dt) steps; measure well after it
    let ks = 0.3 * kn;
    let load_steps = (mu * mass * g / (ks * v0 * dt)).ceil() as usize;
    assert!(load_steps < n / 10, "{load_steps} loading steps");
    let (a, b) = (n / 10, n - 1);
    let decel = -(vx[b] - vx[a]) / ((b - a) as f64 * dt);
    let rel = decel / (mu * g) - 1.0;
    println!(
        "sliding: dt {dt:.3e} s, shear loaded in {load_steps} steps, deceleration {decel:.12} vs mu*g {:.12} (rel {rel:+.3e}), |dz| max {zmax:.3e} m",
        mu * g
    );
    // Once |Fs| sits on the cap tanφ·kn·u_N = μ·m·g, each step takes exactly μ·g·dt off vx
    // (round-off on u_N = R − z: ε·R/u_N ≈ 2e-12).
    assert!(rel.abs() < 1e-9, "deceleration off by {rel:e}");
    assert!(zmax < 1e-15, "static overlap kept: |dz| = {zmax:e}");
    assert_eq!(sim.de().spheres.ang_vel[0], [0.0; 3]);
    assert_eq!(sim.de().spheres.vel[0][1], 0.0);
    // Energy: each capped step dissipates (F_trial − F_S)/(α·ks)·F_S = v·dt·μ·m·g (YADE's
    // anti-ratcheting factor α = (R1 + R2)/(R1 + R2 − u_N) scales the slip increment, and the
    // dissipation divides it out), exactly the work μ·m·g·v·dt the kinetic energy loses: the
    // balance holds to round-off.
    let e = sim.energy();
    let un = R - z0;
    let alpha = 2.0 * R / (2.0 * R - un);
    let resid = e.invariant() - e.initial;
    println!(
        "sliding: friction {:.6e} J (from step 1: {:.6e} J), invariant - initial {resid:.6e} J (alpha - 1 = {:.4e}), balance error {:.3e}",
        e.friction,
        e.friction - friction_0,
        alpha - 1.0,
        e.balance_error()
    );
    assert!(
        resid.abs() < 1e-9 * e.friction,
        "energy residual {resid:e} J of {:e} J dissipated",
        e.friction
    );
}

#[test]
fn rolling_without_slip_down_a_slope() {
    let g0 = 9.81;
    let theta: f64 = 0.1;
    let phi: f64 = 0.5;
    // the shear force starts at 0 and overshoots to twice its equilibrium 2/7·m·g·sinθ
    assert!(phi.tan() > 4.0 / 7.0 * theta.tan());
    let gvec = [g0 * theta.sin(), 0.0, -g0 * theta.cos()];
    let mut sc = Scene::default();
    let m = sc.add_material(mat("a", phi));
    sc.add_sphere(0, [0.0; 3], R, m);
    let mass = sc.spheres.mass[0];
    let inertia = sc.spheres.inertia[0][1];
    let kn = YOUNG * R;
    let ks = 0.3 * kn;
    let un = mass * g0 * theta.cos() / kn;
    sc.spheres.pos[0][2] = R - un;
    sc.walls.push(floor(m));
    sc.settings.gravity = gvec;
    let mut sim = Simulation::new(
        sc,
        SimOptions {
            dt_safety: Some(0.2),
            ..Default::default()
        },
    )
    .unwrap();
    let dt = sim.dt();
    // Torques act with the lever arm a = R − u_N/2 (YADE's sphericalBodies branch); the slip is
    // α·v − R·ω with α = 2R/(2R − u_N) = R/a (avoidGranularRatcheting), or v − a·ω without it:
    // either way rolling is v = a·ω and a = g·sinθ/(1 + I/(m·a²)).
    let arm = R - 0.5 * un;
    let gs = gvec[0];
    let a_model = gs / (1.0 + inertia / (mass * arm * arm));
    let a_ideal = 5.0 / 7.0 * gs;
    // tangential slip u_s'' = g·sinθ − ks·u_s·(1/m + a²/I): starting from rest, the slip
    // velocity oscillates as (g·sinθ/ω_t)·sin(ω_t·t)
    let omega_t = (ks * (1.0 / mass + arm * arm / inertia)).sqrt();
    let slip_amp = gs / omega_t;
    let t_end = 0.4;
    let n = (t_end / dt) as usize;
    let (mut st, mut sv, mut stt, mut stv) = (0.0, 0.0, 0.0, 0.0);
    let mut slip_max: f64 = 0.0;
    for k in 1..=n {
        sim.step().unwrap();
        let v = sim.de().spheres.vel[0][0];
        let w = sim.de().spheres.ang_vel[0][1];
        slip_max = slip_max.max((v - w * arm).abs());
        // v is the mid-step velocity v_{k−½}
        let t = (k as f64 - 0.5) * dt;
        st += t;
        sv += v;
        stt += t * t;
        stv += t * v;
    }
    let nf = n as f64;
    let accel = (nf * stv - st * sv) / (nf * stt - st * st);
    let rel_ideal = accel / a_ideal - 1.0;
    let rel_model = accel / a_model - 1.0;
    let v_end = sim.de().spheres.vel[0][0];
    println!(
        "rolling: dt {dt:.3e} s, {n} steps, omega_t*T = {:.1}, a = {accel:.10} vs 5/7 g sin(theta) = {a_ideal:.10} (rel {rel_ideal:+.3e}), vs lever-arm model {a_model:.10} (rel {rel_model:+.3e}); max |v - w*a| = {slip_max:.4e} m/s vs g sin(theta)/omega_t = {slip_amp:.4e} (v_end {v_end:.4e})",
        omega_t * t_end
    );
    assert!(
        rel_ideal.abs() < 1e-3,
        "acceleration off 5/7 g sin(theta) by {rel_ideal:e}"
    );
    // v(t) = a·t + (F_eq/(m·ω_t))·sin(ω_t·t), F_eq/m = 2/7·g·sinθ = (2/5)·a: the least-squares
    // slope of the sine over [0, T] is −6·(1 + cos ω_t·T)/(ω_t·T²) times its amplitude, so the
    // fitted slope is off by at most 12·(2/5)/(ω_t·T)² relative.
    let tol_model = 12.0 * 0.4 / (omega_t * t_end).powi(2);
    assert!(
        rel_model.abs() < tol_model,
        "acceleration off the lever-arm model by {rel_model:e} (bound {tol_model:e})"
    );
    // rolling: the contact point slips only through the elastic shear spring
    assert!(
        slip_max < slip_amp * (1.0 + (omega_t * dt).powi(2)),
        "slip {slip_max:e} > {slip_amp:e}"
    );
    assert!(slip_max < 3e-3 * v_end);
    assert_eq!(sim.energy().friction, 0.0, "no Coulomb slip");
    // (no energy-balance check here: the balance carries gravity's work one step ahead, see
    // energy_conservation.rs free_fall_balance_holds)
    println!(
        "rolling: balance error {:.3e}",
        sim.energy().balance_error()
    );
}
