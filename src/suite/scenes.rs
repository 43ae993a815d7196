//! Scenes of the check suites and the integration tests: a cohesive concrete block hit by a
//! steel sphere, grains poured into a box, grains rattling in a closed box. Deterministic
//! (one linear congruential generator), so that a scene has the same bits on every machine.

use crate::laws::concrete::ConcreteMat;
use crate::laws::contact::FrictMat;
use crate::scene::Scene;
use crate::state::spheres::Wall;

/// Mean DE radius of the concrete blocks [m].
pub const R0: f64 = 0.005;

/// An ordinary concrete (E 30 GPa, ft 3 MPa, c 10 MPa) with interaction range
/// `interaction_range`.
pub fn concrete(interaction_range: f64) -> ConcreteMat {
    ConcreteMat::ordinary(interaction_range)
}

/// A steel projectile material (frictional contact only), E 200 GPa.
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

/// A free cohesive concrete block hit by a steel sphere.
#[derive(Debug, Clone, Copy)]
pub struct Impact {
    /// FCC cells per side: 4·cells³ DEs of radii R0·(1 ± spread).
    pub cells: usize,
    /// Radius spread [-].
    pub spread: f64,
    /// Speed of the projectile, downwards [m/s].
    pub speed: f64,
    /// Young's modulus of the projectile [Pa].
    pub steel_young: f64,
    /// Projectile radius over R0 [-].
    pub radius_ratio: f64,
}

impl Impact {
    /// The block of the integration tests: 4000 DEs, E 200 GPa, a projectile of 3·R0.
    pub fn block(speed: f64, spread: f64) -> Impact {
        Impact {
            cells: 10,
            spread,
            speed,
            steel_young: 200e9,
            radius_ratio: 3.0,
        }
    }

    /// The scene (no gravity, no walls: momentum is conserved) and the projectile's row. The
    /// projectile starts 0.5·R0 above the block's top face, over the centre of the block.
    pub fn scene(&self) -> (Scene, usize) {
        let mut sc = Scene::default();
        let m = sc.add_material(concrete(1.3));
        let p = sc.add_material(FrictMat {
            young: self.steel_young,
            ..steel()
        });
        let a = 2.42 * R0 * 2f64.sqrt();
        let n = self.cells;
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
                        let r = R0 * (1.0 - self.spread + 2.0 * self.spread * lcg(&mut seed));
                        sc.add_sphere(id, x, r, m);
                        top = top.max(x[2] + r);
                        id += 1;
                    }
                }
            }
        }
        let rp = self.radius_ratio * R0;
        let c = 0.5 * (n as f64 - 0.5) * a;
        let row = sc.add_sphere(id, [c, c, top + 0.5 * R0 + rp], rp, p);
        sc.spheres.vel[row] = [0.0, 0.0, -self.speed];
        (sc, row)
    }
}

/// A box of five walls (open at the top) of side `side` around the origin corner, of material
/// `m`.
fn open_box(sc: &mut Scene, side: f64, m: u32) {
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
}

/// A soft frictional grain material (E 10 MPa, tan φ 0.5).
fn grain() -> FrictMat {
    FrictMat {
        name: "grain".into(),
        young: 1e7,
        poisson: 0.3,
        friction_angle: 0.5,
        density: 2600.0,
    }
}

/// 8×8×8 polydisperse spheres dropped from a loose lattice into a box under gravity, damping
/// 0.2: no contact at t = 0, a heap after a few thousand steps.
pub fn drop_into_box() -> Scene {
    let mut sc = Scene::default();
    let m = sc.add_material(grain());
    let mut seed = 7u64;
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
    open_box(&mut sc, 0.008 + n as f64 * spacing, m);
    sc.settings.gravity = [0.0, 0.0, -9.81];
    sc.settings.damping = 0.2;
    sc.settings.check_interval = 20;
    sc
}

/// One grain of radius 10 mm dropped on 400 grains of radius 1 mm (±20 %) lying loose in a
/// box, under gravity, undamped: contacts between DEs of radius ratio 10 (mass ratio 1000).
pub fn big_on_small() -> Scene {
    let mut sc = Scene::default();
    let m = sc.add_material(grain());
    let mut seed = 11u64;
    let (n, layers, spacing, r) = (10, 4, 0.0026, 0.001);
    let mut id = 0;
    for k in 0..layers {
        for j in 0..n {
            for i in 0..n {
                let p = [
                    0.0015 + i as f64 * spacing,
                    0.0015 + j as f64 * spacing,
                    0.0015 + k as f64 * spacing,
                ];
                let row = sc.add_sphere(id, p, r * (0.8 + 0.4 * lcg(&mut seed)), m);
                sc.spheres.vel[row] = [0.0, 0.0, -0.1 * lcg(&mut seed)];
                id += 1;
            }
        }
    }
    let side = 0.0015 + n as f64 * spacing;
    let big = sc.add_sphere(id, [0.5 * side, 0.5 * side, 0.025], 0.01, m);
    sc.spheres.vel[big] = [0.0, 0.0, -0.5];
    open_box(&mut sc, side, m);
    sc.settings.gravity = [0.0, 0.0, -9.81];
    sc
}

/// 8×8×8 grains (radii 4–6 mm) with random velocities of up to 0.5 m/s rattling in a closed
/// box, no gravity, no damping: contacts open and close all the time, friction dissipates.
pub fn rattling_box() -> Scene {
    let mut sc = drop_into_box();
    let mut seed = 3u64;
    for v in &mut sc.spheres.vel {
        *v = [0.0; 3].map(|_| lcg(&mut seed) - 0.5);
    }
    let top = sc.walls[1].position;
    let m = sc.walls[0].material;
    sc.walls.push(Wall {
        id: 10_000 + sc.walls.len() as u64,
        axis: 2,
        sense: -1,
        position: top,
        velocity: 0.0,
        material: m,
    });
    sc.settings.gravity = [0.0; 3];
    sc.settings.damping = 0.0;
    sc.settings.check_interval = 50;
    sc
}

/// A free elastic steel bar of `kind` tetrahedra (0.5 × 0.05 × 0.05 m, 20 × 2 × 2 cells) whose
/// nodes start with its first axial mode's velocity field (1 m/s at the ends) on a drift, for the FE
/// cases of the stability suite.
pub fn fe_bar(kind: crate::scene::fe::ElementKind) -> Scene {
    let steel = crate::laws::solid::SolidMat::elastic(7850.0, 210e9, 0.3);
    let mut fe =
        crate::scene::fe::tet_block("bar", [0.0; 3], [0.5, 0.05, 0.05], [20, 2, 2], kind, steel)
            .expect("a valid block");
    mode_velocities(&mut fe);
    Scene {
        fe,
        ..Scene::default()
    }
}

/// Gives every node of `fe` the first axial mode's velocity cos(πx/L) and a drift (0.5, 0.2,
/// 0) m/s, so that the momentum is not zero (node sets of one node each, as a scene file
/// would hold them).
fn mode_velocities(fe: &mut crate::scene::fe::FeScene) {
    let lx = fe.nodes.iter().map(|x| x[0]).fold(0.0, f64::max);
    for i in 0..fe.nodes.len() {
        let name = format!("n{i}");
        let v = (std::f64::consts::PI * fe.nodes[i][0] / lx).cos();
        fe.node_sets.push(crate::scene::fe::NodeSet {
            name: name.clone(),
            nodes: vec![i as u32],
        });
        fe.conditions.push(crate::scene::fe::FeCondition::Initial {
            set: name,
            velocity: [v + 0.5, 0.2, 0.1 * v],
        });
    }
}

/// The bar of [`fe_bar`] (T4) made of two parts, the half x > L/2 a hundred times stiffer
/// (E 21 TPa): a stiffness ratio of 100 across a material interface.
pub fn fe_bimaterial_bar() -> Scene {
    let mut sc = fe_bar(crate::scene::fe::ElementKind::Tet4);
    let fe = &mut sc.fe;
    let soft = fe.parts.remove(0);
    let (mut a, mut b) = (soft.clone(), soft.clone());
    a.connectivity.clear();
    b.connectivity.clear();
    b.name = "stiff".into();
    b.material.young *= 100.0;
    for t in soft.connectivity.chunks_exact(4) {
        let cx: f64 = t.iter().map(|&i| fe.nodes[i as usize][0]).sum::<f64>() / 4.0;
        if cx < 0.25 { &mut a } else { &mut b }.connectivity.extend_from_slice(t);
    }
    fe.parts = vec![a, b];
    sc
}

/// A grid of `nx` × `ny` quadrilaterals over [x0, x0 + a] × [y0, y0 + b] in the plane z = 0:
/// the nodes (row by row along x) and the shell4 connectivity (counter-clockwise seen from +z).
pub fn shell_grid(origin: [f64; 2], a: f64, b: f64, nx: usize, ny: usize) -> (Vec<[f64; 3]>, Vec<u32>) {
    let mut nodes = vec![];
    for j in 0..=ny {
        for i in 0..=nx {
            nodes.push([origin[0] + a * i as f64 / nx as f64, origin[1] + b * j as f64 / ny as f64, 0.0]);
        }
    }
    let idx = |i: usize, j: usize| (i + (nx + 1) * j) as u32;
    let mut conn = vec![];
    for j in 0..ny {
        for i in 0..nx {
            conn.extend([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    (nodes, conn)
}

/// A free square steel plate of shell4 elements (0.5 m, 10 mm, 10 × 10), its nodes given a
/// transverse velocity field sin(πx/a)·sin(πy/a) (1 m/s) and a small in-plane one.
pub fn fe_plate() -> Scene {
    let (m, a) = (10usize, 0.5);
    let (nodes, conn) = shell_grid([0.0; 2], a, a, m, m);
    let mut fe = crate::scene::fe::FeScene {
        nodes,
        parts: vec![crate::scene::fe::FePart {
            name: "plate".into(),
            kind: crate::scene::fe::ElementKind::Shell4,
            material: crate::laws::solid::SolidMat::elastic(7850.0, 210e9, 0.3),
            connectivity: conn,
            ids: vec![],
            shell: Some(crate::scene::fe::ShellProps {
                thickness: 0.01,
                ..Default::default()
            }),
            rigid: None,
        }],
        ..Default::default()
    };
    let pi = std::f64::consts::PI;
    for i in 0..fe.nodes.len() {
        let x = fe.nodes[i];
        let w = (pi * x[0] / a).sin() * (pi * x[1] / a).sin();
        let name = format!("n{i}");
        fe.node_sets.push(crate::scene::fe::NodeSet {
            name: name.clone(),
            nodes: vec![i as u32],
        });
        fe.conditions.push(crate::scene::fe::FeCondition::Initial {
            set: name,
            velocity: [0.05 * (pi * x[1] / a).cos(), 0.0, w],
        });
    }
    Scene {
        fe,
        ..Scene::default()
    }
}

/// A mild steel of E 210 GPa, σ_y 250 MPa, linear hardening to the tangent modulus 2.1 GPa.
fn j2_steel() -> crate::laws::solid::SolidMat {
    use crate::laws::solid::{Hardening, SolidMat, J2};
    let (young, tangent) = (210e9, 2.1e9);
    let mut m = SolidMat::elastic(7850.0, young, 0.3);
    m.plasticity = Some(J2 {
        yield_stress: 250e6,
        hardening: Hardening::Linear {
            modulus: young * tangent / (young - tangent),
        },
        rate: None,
        erosion_strain: None,
    });
    m
}

/// `set` of `fe` held on `dofs` (bits x, y, z, rx, ry, rz).
fn fix(fe: &mut crate::scene::fe::FeScene, set: &str, dofs: u8) {
    fe.conditions.push(crate::scene::fe::FeCondition::Fix {
        set: set.into(),
        dofs,
    });
}

/// `set` of `fe` driven on its x, y, z at `velocity` from t = 0 to `duration`, then stopped
/// over 1 % of it and held.
fn drive(fe: &mut crate::scene::fe::FeScene, set: &str, velocity: [f64; 3], duration: f64) {
    fe.conditions.push(crate::scene::fe::FeCondition::Velocity {
        set: set.into(),
        dofs: 0b111,
        velocity,
        history: crate::scene::fe::History {
            time: vec![0.0, duration, 1.01 * duration],
            factor: vec![1.0, 1.0, 0.0],
        },
    });
}

/// A J2 steel bar of `kind` (0.1 × 0.02 × 0.02 m, `cells` × (cells/5)² hexahedra of 6
/// tets), held at x = 0 and its end x = 0.1 m driven into it at 100 m/s for 400 µs (to 60 %
/// of its length) and then held: it flows plastically and its elements shorten, their
/// critical time step with them.
pub fn fe_crushed_bar(kind: crate::scene::fe::ElementKind, cells: usize) -> Scene {
    let across = (cells / 5).max(1);
    let mut fe = crate::scene::fe::tet_block(
        "bar",
        [0.0; 3],
        [0.1, 0.02, 0.02],
        [cells, across, across],
        kind,
        j2_steel(),
    )
    .expect("a valid block");
    fix(&mut fe, "xmin", 0b111);
    drive(&mut fe, "xmax", [-100.0, 0.0, 0.0], 4e-4);
    Scene {
        fe,
        ..Scene::default()
    }
}

/// One T4 cube (0.1 m, 6 tets) held at z = 0, its top driven through its bottom at 2 km/s:
/// an element inverts; the run must stop, naming it.
pub fn fe_inverted_cube() -> Scene {
    use crate::scene::fe::ElementKind;
    let mut fe =
        crate::scene::fe::tet_block("cube", [0.0; 3], [0.1; 3], [1, 1, 1], ElementKind::Tet4, j2_steel())
            .expect("a valid block");
    fix(&mut fe, "zmin", 0b111);
    drive(&mut fe, "zmax", [0.0, 0.0, -2000.0], 1.0);
    Scene {
        fe,
        ..Scene::default()
    }
}

/// A thin J2 steel tube of shell4 elements (radius 30 mm, length 120 mm, wall 1 mm;
/// `around` × `along` quads), its bottom ring clamped and its top ring driven down at
/// 235 m/s (the soft missile's speed) for 204 µs (to 60 % of its length) and then held: the
/// wall buckles and folds plastically, onto itself by self-contact (Lagrange multipliers).
pub fn fe_crushed_tube(around: usize, along: usize) -> Scene {
    use crate::scene::fe::{ElementKind, FePart, FeScene, NodeSet, ShellProps};
    let (r, l) = (0.03, 0.12);
    let mut nodes = vec![];
    for j in 0..=along {
        for i in 0..around {
            let a = 2.0 * std::f64::consts::PI * i as f64 / around as f64;
            nodes.push([r * a.cos(), r * a.sin(), l * j as f64 / along as f64]);
        }
    }
    let idx = |i: usize, j: usize| ((i % around) + around * j) as u32;
    let mut conn = vec![];
    for j in 0..along {
        for i in 0..around {
            conn.extend([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    let ring = |j: usize| (0..around).map(|i| idx(i, j)).collect::<Vec<_>>();
    let mut fe = FeScene {
        nodes,
        parts: vec![FePart {
            name: "tube".into(),
            kind: ElementKind::Shell4,
            material: j2_steel(),
            connectivity: conn,
            ids: vec![],
            shell: Some(ShellProps {
                thickness: 1e-3,
                ..Default::default()
            }),
            rigid: None,
        }],
        node_sets: vec![
            NodeSet {
                name: "bottom".into(),
                nodes: ring(0),
            },
            NodeSet {
                name: "top".into(),
                nodes: ring(along),
            },
        ],
        ..Default::default()
    };
    fix(&mut fe, "bottom", 0b111_111);
    fix(&mut fe, "top", 0b111_000);
    drive(&mut fe, "top", [0.0, 0.0, -235.0], 0.4 * l / 235.0);
    fe.contact = Some(crate::scene::contact::ContactSpec {
        self_contact: true,
        ..Default::default()
    });
    Scene {
        fe,
        ..Scene::default()
    }
}

/// Steel balls (R 10 mm, 3 × 3) dropped from 5–21 mm onto a free-edged shell plate (0.3 m,
/// 5 mm, 6 × 6, its corners held), under gravity, bouncing on it by penalty contact: contacts
/// opening and closing all run long.
pub fn balls_on_a_plate() -> Scene {
    use crate::scene::fe::{ElementKind, FeCondition, FePart, FeScene, NodeSet, ShellProps};
    let (m, a, r) = (6usize, 0.3, 0.01);
    let (nodes, conn) = shell_grid([0.0; 2], a, a, m, m);
    let idx = |i: usize, j: usize| (i + (m + 1) * j) as u32;
    let mut fe = FeScene {
        nodes,
        parts: vec![FePart {
            name: "plate".into(),
            kind: ElementKind::Shell4,
            material: crate::laws::solid::SolidMat::elastic(7850.0, 210e9, 0.3),
            connectivity: conn,
            ids: vec![],
            shell: Some(ShellProps {
                thickness: 0.005,
                ..Default::default()
            }),
            rigid: None,
        }],
        node_sets: vec![NodeSet {
            name: "corners".into(),
            nodes: vec![idx(0, 0), idx(m, 0), idx(0, m), idx(m, m)],
        }],
        contact: Some(crate::scene::contact::ContactSpec {
            method: crate::scene::contact::ContactMethod::Penalty,
            ..Default::default()
        }),
        ..Default::default()
    };
    fe.conditions.push(FeCondition::Fix {
        set: "corners".into(),
        dofs: 0b11_1111,
    });
    let mut sc = Scene {
        fe,
        ..Scene::default()
    };
    sc.settings.gravity = [0.0, 0.0, -9.81];
    let ball = sc.add_material(steel());
    for k in 0..9u64 {
        let (i, j) = (k % 3, k / 3);
        let x = [
            0.09 + 0.06 * i as f64 + 0.003 * j as f64,
            0.09 + 0.06 * j as f64,
            r + 0.0025 + 0.005 + 0.002 * k as f64,
        ];
        sc.add_sphere(k, x, r, ball);
    }
    sc
}

/// A rigid steel cube (40 mm, 2 × 2 × 2 cells of T4, free flight) at `speed` onto a free block
/// of 8 × 8 × 4 DEs (R 5 mm, cubic lattice, frictional contacts, E 30 GPa) 0.5 mm below it,
/// contact by `method`.
pub fn projectile_on_des(speed: f64, method: crate::scene::contact::ContactMethod) -> Scene {
    use crate::scene::fe::{tet_block, ElementKind, RigidMotion, RigidSpec};
    let r = 0.005;
    let mut fe = tet_block(
        "projectile",
        [-0.02, -0.02, 0.0005],
        [0.02, 0.02, 0.0405],
        [2, 2, 2],
        ElementKind::Tet4,
        crate::laws::solid::SolidMat::elastic(7850.0, 210e9, 0.3),
    )
    .expect("a valid block");
    fe.parts[0].rigid = Some(RigidSpec {
        motion: RigidMotion::Free {
            velocity: [0.0, 0.0, -speed],
            angular_velocity: [0.0; 3],
        },
        mass: None,
        centre: None,
        inertia: None,
    });
    fe.contact = Some(crate::scene::contact::ContactSpec {
        method,
        ..Default::default()
    });
    let mut sc = Scene {
        fe,
        ..Scene::default()
    };
    let m = sc.add_material(FrictMat {
        name: "stiff grain".into(),
        young: 30e9,
        poisson: 0.2,
        friction_angle: 0.5,
        density: 2400.0,
    });
    let mut id = 0;
    for k in 0..4 {
        for j in 0..8 {
            for i in 0..8 {
                let x = [
                    (2 * i) as f64 * r - 0.035,
                    (2 * j) as f64 * r - 0.035 + 0.0011,
                    -r - (2 * k) as f64 * r,
                ];
                sc.add_sphere(id, x, r, m);
                id += 1;
            }
        }
    }
    sc
}

/// A DE bar (simple cubic, 3 × 3 × 30 touching DEs of radius [`R0`], cohesive links to the face
/// neighbours) along x from 0 to 0.3 m whose end x > 0.2 m lies in a T4 bar 0.2 ≤ x ≤ 0.5 m
/// (15 × 2 × 2 cells, 40 mm square, E 30 GPa, ν 0.2, 2 400 kg/m³), joined by a bridging zone
/// whose FE weight ramps from 0 at x = 0.2 m to 1 at 0.26 m (three elements); no gravity; the
/// DEs start with the velocities `v_de(x)`. Node set "all" holds every node.
pub fn bridged_bar(v_de: impl Fn([f64; 3]) -> [f64; 3]) -> Scene {
    use crate::scene::bridging::{BridgeSpec, Ramp};
    use crate::scene::fe::{tet_block, ElementKind, NodeSet};
    let mut sc = Scene::default();
    sc.settings.gravity = [0.0; 3];
    let mat = sc.add_material(concrete(1.2));
    let mut id = 0;
    for i in 0..30 {
        for j in 0..3 {
            for k in 0..3 {
                let x = [
                    R0 + 2.0 * R0 * i as f64,
                    2.0 * R0 * (j as f64 - 1.0),
                    2.0 * R0 * (k as f64 - 1.0),
                ];
                let row = sc.add_sphere(id, x, R0, mat);
                sc.spheres.vel[row] = v_de(x);
                id += 1;
            }
        }
    }
    let mut fe = tet_block(
        "bar",
        [0.2, -0.02, -0.02],
        [0.5, 0.02, 0.02],
        [15, 2, 2],
        ElementKind::Tet4,
        crate::laws::solid::SolidMat::elastic(2400.0, 30e9, 0.2),
    )
    .expect("a valid block");
    fe.node_sets.push(NodeSet {
        name: "all".into(),
        nodes: (0..fe.nodes.len() as u32).collect(),
    });
    fe.bridges.push(BridgeSpec::new(
        "bar",
        Ramp::Planes {
            origin: [0.2, 0.0, 0.0],
            normal: [1.0, 0.0, 0.0],
            width: 0.06,
        },
    ));
    sc.fe = fe;
    sc
}
