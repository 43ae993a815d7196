//! The finite-element part of a scene: nodes, parts (one element type, one material, shell
//! properties), named node sets and the conditions applied to them (fixed DOFs, imposed
//! velocities, initial velocities, nodal loads, pressure on shell parts), as plain data filled
//! in from a gmsh mesh ([`crate::io::msh`]), Python (numpy arrays) or a scene file, checked by
//! [`FeScene::validate`] with errors naming the part, element or node.

use crate::core::error::{FracasError, Result};
use crate::core::vec3::V3;
use crate::laws::solid::SolidMat;
use crate::state::kinematics::{DOF_ALL, DOF_X};
use serde::{Deserialize, Serialize};

/// Element types of the finite elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ElementKind {
    /// 4-node constant-strain tetrahedron.
    Tet4,
    /// 10-node quadratic tetrahedron (nodes in VTK order: corners, then edges 01, 12, 02, 03,
    /// 13, 23).
    Tet10,
    /// 4-node Belytschko–Lin–Tsay shell.
    Shell4,
    /// 3-node C0 shell triangle.
    Shell3,
}

impl ElementKind {
    /// Name in files, Python and errors.
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Tet4 => "tet4",
            ElementKind::Tet10 => "tet10",
            ElementKind::Shell4 => "shell4",
            ElementKind::Shell3 => "shell3",
        }
    }

    /// The kind named `name`.
    pub fn parse(name: &str) -> Result<ElementKind> {
        [
            ElementKind::Tet4,
            ElementKind::Tet10,
            ElementKind::Shell4,
            ElementKind::Shell3,
        ]
        .into_iter()
        .find(|k| k.name() == name)
        .ok_or_else(|| {
            FracasError::scene(
                "part.kind",
                None,
                format!("{name:?}"),
                "\"tet4\", \"tet10\", \"shell4\" or \"shell3\"",
            )
        })
    }

    /// Nodes per element.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Tet4 => 4,
            ElementKind::Tet10 => 10,
            ElementKind::Shell4 => 4,
            ElementKind::Shell3 => 3,
        }
    }

    /// Whether its nodes carry rotations.
    pub fn is_shell(self) -> bool {
        matches!(self, ElementKind::Shell4 | ElementKind::Shell3)
    }
}

/// How hourglass modes of a one-point shell are resisted (Belytschko–Tsay, IJNME 19:405, 1983;
/// OpenRadioss `chvis3.F`, `chsti3.F`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HourglassForm {
    /// Viscous: generalised forces ∝ the hourglass rates (dissipative).
    Viscous,
    /// Stiffness: generalised forces accumulated from the hourglass rates (elastic, stored).
    Stiffness,
}

/// Properties of a shell part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShellProps {
    /// Thickness t > 0 [m].
    pub thickness: f64,
    /// Integration points through the thickness (Gauss–Lobatto for ≥ 3), 1 to 9; default 5.
    pub points: usize,
    /// Hourglass form (quads).
    pub hourglass: HourglassForm,
    /// Hourglass coefficient, in [0, 0.05] as OpenRadioss' hm = hf = hr; default 0.01 [-].
    pub hourglass_coefficient: f64,
}

impl Default for ShellProps {
    fn default() -> Self {
        ShellProps {
            thickness: 0.0,
            points: 5,
            hourglass: HourglassForm::Stiffness,
            hourglass_coefficient: 0.01,
        }
    }
}

/// How a rigid part moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum RigidMotion {
    /// Free flight from these velocities (half a step before t = 0) under the forces on its
    /// nodes and gravity.
    Free {
        /// Velocity of the centre [m/s].
        velocity: V3,
        /// Angular velocity [rad/s].
        #[serde(default)]
        angular_velocity: V3,
    },
    /// Velocity and angular velocity imposed: `velocity`·history(t), `angular_velocity`·history(t).
    Imposed {
        /// Velocity of the centre at factor 1 [m/s].
        velocity: V3,
        /// Angular velocity at factor 1 [rad/s].
        #[serde(default)]
        angular_velocity: V3,
        /// Factor over time.
        #[serde(default)]
        history: History,
    },
}

/// A part whose elements move as one rigid body ([`crate::fe::rigid`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigidSpec {
    /// Motion.
    pub motion: RigidMotion,
    /// Mass (None: from the elements' lumped masses) [kg].
    #[serde(default)]
    pub mass: Option<f64>,
    /// Centre of mass (None: the lumped masses') [m].
    #[serde(default)]
    pub centre: Option<V3>,
    /// Inertia tensor about the centre, xx yy zz yz xz xy (None: the lumped masses') [kg·m²].
    #[serde(default)]
    pub inertia: Option<[f64; 6]>,
}

/// A part: elements of one type and one material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FePart {
    /// Name (a gmsh physical group's, or the user's).
    pub name: String,
    /// Element type.
    pub kind: ElementKind,
    /// Material.
    pub material: SolidMat,
    /// Node indices into [`FeScene::nodes`], [`ElementKind::nodes`] per element.
    pub connectivity: Vec<u32>,
    /// Element ids (gmsh tags), one per element; empty: 1, 2, … in part order.
    #[serde(default)]
    pub ids: Vec<u64>,
    /// Shell properties (shell parts).
    #[serde(default)]
    pub shell: Option<ShellProps>,
    /// The part moves as one rigid body (its elements carry mass, no stress).
    #[serde(default)]
    pub rigid: Option<RigidSpec>,
}

impl FePart {
    /// Number of elements.
    pub fn elements(&self) -> usize {
        self.connectivity.len() / self.kind.nodes()
    }

    /// Id of element `e`.
    pub fn id(&self, e: usize) -> u64 {
        self.ids.get(e).copied().unwrap_or(e as u64 + 1)
    }
}

/// A value over time: piecewise linear through (time, factor) rows, constant before the first
/// and after the last; no rows: 1 at all times.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Times, increasing [s].
    pub time: Vec<f64>,
    /// Factors at those times [-].
    pub factor: Vec<f64>,
}

impl History {
    /// The factor at time `t`.
    pub fn at(&self, t: f64) -> f64 {
        let (ts, fs) = (&self.time, &self.factor);
        match ts.len() {
            0 => 1.0,
            _ if t <= ts[0] => fs[0],
            n if t >= ts[n - 1] => fs[n - 1],
            _ => {
                let k = ts.partition_point(|&x| x <= t) - 1;
                let s = (t - ts[k]) / (ts[k + 1] - ts[k]);
                fs[k] + s * (fs[k + 1] - fs[k])
            }
        }
    }

    fn validate(&self, field: &str) -> Result<()> {
        if self.time.len() != self.factor.len() {
            return Err(FracasError::scene(
                format!("{field}.history"),
                None,
                format!("{} times and {} factors", self.time.len(), self.factor.len()),
                "as many factors as times",
            ));
        }
        for (k, (t, f)) in self.time.iter().zip(&self.factor).enumerate() {
            let increasing = k == 0 || *t > self.time[k - 1];
            if !(t.is_finite() && f.is_finite() && increasing) {
                return Err(FracasError::scene(
                    format!("{field}.history"),
                    Some(k as u64),
                    format!("({t}, {f})"),
                    "finite rows with increasing times",
                ));
            }
        }
        Ok(())
    }
}

/// A named set of nodes (a gmsh physical group of points, curves or surfaces, or the user's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeSet {
    /// Name.
    pub name: String,
    /// Node indices.
    pub nodes: Vec<u32>,
}

/// A condition on a node set (or, for pressure, on a shell part).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum FeCondition {
    /// DOFs held at zero velocity: bits x, y, z, rx, ry, rz ([`DOF_X`] << k).
    Fix {
        /// Node set.
        set: String,
        /// Blocked DOFs.
        dofs: u8,
    },
    /// Velocity imposed on DOFs x, y, z (bits 0–2): `velocity`·history(t) [m/s].
    Velocity {
        /// Node set.
        set: String,
        /// DOFs imposed.
        dofs: u8,
        /// Velocity at factor 1 [m/s].
        velocity: V3,
        /// Factor over time.
        #[serde(default)]
        history: History,
    },
    /// Velocity of the nodes at the start (the velocity half a step before t = 0) [m/s].
    Initial {
        /// Node set.
        set: String,
        /// Velocity [m/s].
        velocity: V3,
    },
    /// A force (and a moment, on shell nodes) on every node of the set: `force`·history(t)
    /// [N], `moment`·history(t) [N·m].
    Load {
        /// Node set.
        set: String,
        /// Force per node at factor 1 [N].
        force: V3,
        /// Moment per node at factor 1 (shell nodes; solid nodes have no rotations) [N·m].
        #[serde(default)]
        moment: V3,
        /// Factor over time.
        #[serde(default)]
        history: History,
    },
    /// A pressure on the elements of a shell part, along their normal (positive along
    /// −n̂, n̂ = the right-hand normal of the element's node order): `pressure`·history(t),
    /// on the current area, shared equally by the element's nodes [Pa].
    Pressure {
        /// Shell part.
        part: String,
        /// Pressure at factor 1 [Pa].
        pressure: f64,
        /// Factor over time.
        #[serde(default)]
        history: History,
    },
}

/// The finite-element part of a scene.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FeScene {
    /// Node coordinates at t = 0 [m].
    pub nodes: Vec<V3>,
    /// Node ids (gmsh tags), one per node; empty: 1, 2, … in node order.
    #[serde(default)]
    pub node_ids: Vec<u64>,
    /// Parts.
    pub parts: Vec<FePart>,
    /// Named node sets.
    #[serde(default)]
    pub node_sets: Vec<NodeSet>,
    /// Conditions, applied in order.
    #[serde(default)]
    pub conditions: Vec<FeCondition>,
    /// Contact of the DEs and the FE parts' surfaces, and of those surfaces with each other
    /// (None: none).
    #[serde(default)]
    pub contact: Option<super::contact::ContactSpec>,
    /// Bridging zones joining the DEs to FE parts ([`super::bridging`]).
    #[serde(default)]
    pub bridges: Vec<super::bridging::BridgeSpec>,
}

impl FeScene {
    /// Whether the scene holds finite elements.
    pub fn is_empty(&self) -> bool {
        self.parts.iter().all(|p| p.connectivity.is_empty())
    }

    /// Takes in the nodes, parts, node sets and conditions of `other` (its node indices
    /// shifted past this scene's nodes; its contact, if this scene has none). Names must stay
    /// unique ([`FeScene::validate`] says where they do not).
    pub fn merge(&mut self, other: FeScene) {
        let shift = self.nodes.len() as u32;
        if !(self.node_ids.is_empty() && other.node_ids.is_empty()) {
            let ids: Vec<u64> = (0..self.nodes.len()).map(|i| self.node_id(i)).collect();
            let next = ids.iter().copied().max().unwrap_or(0);
            self.node_ids = ids;
            self.node_ids
                .extend((0..other.nodes.len()).map(|i| match other.node_ids.get(i) {
                    Some(&id) => id,
                    None => next + i as u64 + 1,
                }));
        }
        self.nodes.extend(other.nodes);
        for mut p in other.parts {
            p.connectivity.iter_mut().for_each(|i| *i += shift);
            self.parts.push(p);
        }
        for mut s in other.node_sets {
            s.nodes.iter_mut().for_each(|i| *i += shift);
            self.node_sets.push(s);
        }
        self.conditions.extend(other.conditions);
        if self.contact.is_none() {
            self.contact = other.contact;
        }
        self.bridges.extend(other.bridges);
    }

    /// Id of node `i`.
    pub fn node_id(&self, i: usize) -> u64 {
        self.node_ids.get(i).copied().unwrap_or(i as u64 + 1)
    }

    /// The node set named `name`.
    pub fn set(&self, name: &str, field: &str) -> Result<&NodeSet> {
        self.node_sets.iter().find(|s| s.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.node_sets.iter().map(|s| s.name.as_str()).collect();
            FracasError::scene(
                field,
                None,
                format!("{name:?}"),
                format!("the name of a node set ({names:?})"),
            )
        })
    }

    /// Checks the values (the element geometry is checked when the FE subsystem is built,
    /// element by element, with the element's id): materials, connectivity in range, shell
    /// properties, node sets and conditions.
    pub fn validate(&self) -> Result<()> {
        let n = self.nodes.len();
        for (i, x) in self.nodes.iter().enumerate() {
            super::finite3("fe.nodes", Some(self.node_id(i)), *x)?;
        }
        if !self.node_ids.is_empty() && self.node_ids.len() != n {
            return Err(FracasError::scene(
                "fe.node_ids",
                None,
                self.node_ids.len(),
                format!("one id per node ({n})"),
            ));
        }
        let names = |field: &'static str, mut all: Vec<&str>| -> Result<()> {
            all.sort_unstable();
            match all.windows(2).find(|w| w[0] == w[1]) {
                Some(w) => Err(FracasError::scene(
                    field,
                    None,
                    format!("{:?} twice", w[0]),
                    "distinct names",
                )),
                None => Ok(()),
            }
        };
        names("fe.parts", self.parts.iter().map(|p| p.name.as_str()).collect())?;
        names(
            "fe.node_sets",
            self.node_sets.iter().map(|s| s.name.as_str()).collect(),
        )?;
        for p in &self.parts {
            let field = |f: &str| format!("part {:?}.{f}", p.name);
            p.material.validate(&field("material"), None)?;
            let per = p.kind.nodes();
            if p.connectivity.len() % per != 0 {
                return Err(FracasError::scene(
                    field("connectivity"),
                    None,
                    format!("{} node indices", p.connectivity.len()),
                    format!("{per} per {} element", p.kind.name()),
                ));
            }
            if !p.ids.is_empty() && p.ids.len() != p.elements() {
                return Err(FracasError::scene(
                    field("ids"),
                    None,
                    p.ids.len(),
                    format!("one id per element ({})", p.elements()),
                ));
            }
            for (e, conn) in p.connectivity.chunks(per).enumerate() {
                if let Some(&bad) = conn.iter().find(|&&k| k as usize >= n) {
                    return Err(FracasError::scene(
                        field("connectivity"),
                        Some(p.id(e)),
                        format!("node index {bad}"),
                        format!("an index below the node count {n}"),
                    ));
                }
                for (a, &k) in conn.iter().enumerate() {
                    if conn[..a].contains(&k) {
                        return Err(FracasError::scene(
                            field("connectivity"),
                            Some(p.id(e)),
                            format!("node index {k} twice"),
                            "distinct nodes",
                        ));
                    }
                }
            }
            if let Some(r) = &p.rigid {
                if let Some(m) = r.mass {
                    super::positive(&field("rigid.mass"), None, m)?;
                }
                if let Some(c) = r.centre {
                    super::finite3(&field("rigid.centre"), None, c)?;
                }
                let (v, w, h) = match &r.motion {
                    RigidMotion::Free {
                        velocity,
                        angular_velocity,
                    } => (velocity, angular_velocity, None),
                    RigidMotion::Imposed {
                        velocity,
                        angular_velocity,
                        history,
                    } => (velocity, angular_velocity, Some(history)),
                };
                super::finite3(&field("rigid.velocity"), None, *v)?;
                super::finite3(&field("rigid.angular_velocity"), None, *w)?;
                if let Some(h) = h {
                    h.validate(&field("rigid"))?;
                }
            }
            match (p.kind.is_shell(), &p.shell) {
                (true, None) => {
                    return Err(FracasError::scene(
                        field("shell"),
                        None,
                        "none",
                        "shell properties (thickness, points) for a shell part",
                    ))
                }
                (true, Some(s)) => {
                    super::positive(&field("shell.thickness"), None, s.thickness)?;
                    if !(1..=9).contains(&s.points) {
                        return Err(FracasError::scene(
                            field("shell.points"),
                            None,
                            s.points,
                            "1 to 9 integration points through the thickness",
                        ));
                    }
                    let c = s.hourglass_coefficient;
                    if !(c.is_finite() && (0.0..=0.05).contains(&c)) {
                        return Err(FracasError::scene(
                            field("shell.hourglass_coefficient"),
                            None,
                            c,
                            "a value in [0, 0.05]",
                        ));
                    }
                }
                (false, _) => {}
            }
        }
        for s in &self.node_sets {
            if let Some(&bad) = s.nodes.iter().find(|&&k| k as usize >= n) {
                return Err(FracasError::scene(
                    format!("node set {:?}", s.name),
                    None,
                    format!("node index {bad}"),
                    format!("an index below the node count {n}"),
                ));
            }
        }
        for c in &self.conditions {
            match c {
                FeCondition::Fix { set, dofs } => {
                    self.set(set, "fix.set")?;
                    if *dofs == 0 || dofs & !DOF_ALL != 0 {
                        return Err(FracasError::scene(
                            "fix.dofs",
                            None,
                            dofs,
                            "bits of x, y, z, rx, ry, rz (1 to 63)",
                        ));
                    }
                }
                FeCondition::Velocity {
                    set,
                    dofs,
                    velocity,
                    history,
                } => {
                    self.set(set, "velocity.set")?;
                    if *dofs == 0 || dofs & !(7 * DOF_X) != 0 {
                        return Err(FracasError::scene(
                            "velocity.dofs",
                            None,
                            dofs,
                            "bits of x, y, z (1 to 7)",
                        ));
                    }
                    super::finite3("velocity.velocity", None, *velocity)?;
                    history.validate("velocity")?;
                }
                FeCondition::Initial { set, velocity } => {
                    self.set(set, "initial.set")?;
                    super::finite3("initial.velocity", None, *velocity)?;
                }
                FeCondition::Load {
                    set,
                    force,
                    moment,
                    history,
                } => {
                    self.set(set, "load.set")?;
                    super::finite3("load.force", None, *force)?;
                    super::finite3("load.moment", None, *moment)?;
                    history.validate("load")?;
                }
                FeCondition::Pressure {
                    part,
                    pressure,
                    history,
                } => {
                    let shells: Vec<&str> = self
                        .parts
                        .iter()
                        .filter(|p| p.kind.is_shell())
                        .map(|p| p.name.as_str())
                        .collect();
                    if !shells.contains(&part.as_str()) {
                        return Err(FracasError::scene(
                            "pressure.part",
                            None,
                            format!("{part:?}"),
                            format!("the name of a shell part ({shells:?})"),
                        ));
                    }
                    if !pressure.is_finite() {
                        return Err(FracasError::scene(
                            "pressure.pressure",
                            None,
                            pressure,
                            "a finite value",
                        ));
                    }
                    history.validate("pressure")?;
                }
            }
        }
        if let Some(c) = &self.contact {
            let names: Vec<&str> = self.parts.iter().map(|p| p.name.as_str()).collect();
            c.validate(&names)?;
        }
        for (k, b) in self.bridges.iter().enumerate() {
            b.validate(k)?;
            match self.parts.iter().find(|p| p.name == b.part) {
                None => {
                    return Err(FracasError::scene(
                        format!("fe.bridges[{k}].part"),
                        None,
                        format!("{:?}", b.part),
                        "the name of an FE part",
                    ))
                }
                Some(p) if p.kind != ElementKind::Tet4 || p.rigid.is_some() => {
                    return Err(FracasError::scene(
                        format!("fe.bridges[{k}].part"),
                        None,
                        format!(
                            "{:?}, a {}{} part",
                            b.part,
                            if p.rigid.is_some() { "rigid " } else { "" },
                            p.kind.name()
                        ),
                        "a deformable part of 4-node tetrahedra (10-node tetrahedra and \
                         shells are not bridged yet)",
                    ))
                }
                Some(_) => {}
            }
        }
        Ok(())
    }
}

/// A structured block [lo, hi] of n[0]×n[1]×n[2] hexahedra, each split into 6 tetrahedra
/// around its main diagonal (Kuhn; conforming across hexahedra), as T4 or T10 (mid-edge nodes
/// at the edges' midpoints) of `material`, part `name`; node sets `xmin`, `xmax`, `ymin`,
/// `ymax`, `zmin`, `zmax` on the faces. For tests and quick scenes; gmsh meshes come from
/// [`crate::io::msh`].
pub fn tet_block(
    name: &str,
    lo: V3,
    hi: V3,
    n: [usize; 3],
    kind: ElementKind,
    material: SolidMat,
) -> Result<FeScene> {
    if !matches!(kind, ElementKind::Tet4 | ElementKind::Tet10) || n.contains(&0) {
        return Err(FracasError::scene(
            "tet_block",
            None,
            format!("{} with {n:?} cells", kind.name()),
            "tet4 or tet10 and at least one cell along each axis",
        ));
    }
    let idx = |i: usize, j: usize, k: usize| (i + (n[0] + 1) * (j + (n[1] + 1) * k)) as u32;
    let mut nodes = vec![];
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                let t = [i as f64 / n[0] as f64, j as f64 / n[1] as f64, k as f64 / n[2] as f64];
                nodes.push(std::array::from_fn(|c| lo[c] + t[c] * (hi[c] - lo[c])));
            }
        }
    }
    // the 6 tets of the cube (corners 0..8 as bits x, y, z) around the 0–7 diagonal, each
    // positively oriented
    const KUHN: [[usize; 4]; 6] = [
        [0, 1, 3, 7],
        [0, 3, 2, 7],
        [0, 2, 6, 7],
        [0, 6, 4, 7],
        [0, 4, 5, 7],
        [0, 5, 1, 7],
    ];
    let mut conn = vec![];
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let c = |b: usize| idx(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
                for t in KUHN {
                    conn.extend(t.map(c));
                }
            }
        }
    }
    if kind == ElementKind::Tet10 {
        let mut mid: std::collections::BTreeMap<(u32, u32), u32> = Default::default();
        let mut out = Vec::with_capacity(conn.len() / 4 * 10);
        for t in conn.chunks_exact(4) {
            out.extend_from_slice(t);
            for (a, b) in [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)] {
                let key = (t[a].min(t[b]), t[a].max(t[b]));
                let m = *mid.entry(key).or_insert_with(|| {
                    let (p, q): (V3, V3) = (nodes[key.0 as usize], nodes[key.1 as usize]);
                    nodes.push(std::array::from_fn(|c| 0.5 * (p[c] + q[c])));
                    (nodes.len() - 1) as u32
                });
                out.push(m);
            }
        }
        conn = out;
    }
    let face = |axis: usize, at: f64| NodeSet {
        name: format!("{}{}", ["x", "y", "z"][axis], if at == lo[axis] { "min" } else { "max" }),
        nodes: (0..nodes.len() as u32)
            .filter(|&i| {
                let x: V3 = nodes[i as usize];
                (x[axis] - at).abs() <= 1e-9 * (hi[axis] - lo[axis]).abs()
            })
            .collect(),
    };
    let node_sets = (0..3)
        .flat_map(|a| [face(a, lo[a]), face(a, hi[a])])
        .collect();
    Ok(FeScene {
        parts: vec![FePart {
            name: name.to_string(),
            kind,
            material,
            connectivity: conn,
            ids: vec![],
            shell: None,
            rigid: None,
        }],
        nodes,
        node_ids: vec![],
        node_sets,
        conditions: vec![],
        contact: None,
        bridges: vec![],
    })
}
