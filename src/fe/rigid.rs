//! Rigid parts: the elements of a part moving as one rigid body (the beam test's projectile),
//! in free flight under the forces on its nodes and gravity, or with an imposed velocity and
//! angular velocity v(t), ω(t).
//!
//! The body has mass m, centre c and inertia tensor I (from the lumped masses of its elements:
//! m = Σ m_i, c = Σ m_i x_i / m, I = Σ m_i (|r_i|² 1 − r_i ⊗ r_i), r_i = x_i − c; or given), its
//! nodes x_i = c + R·r_i⁰. Central difference, as the points: with F = Σ f_i, T = Σ r_i × f_i
//! + t_i the forces and torques its nodes gathered at t_n, v_{n+½} = v_{n−½} + (F/m + g)·h,
//! L_{n+½} = L_{n−½} + T·h, ω_{n+½} = R·I⁻¹·Rᵀ·L_{n+½} in the mid-step frame
//! R = exp([ω_{n−½}·dt/2]×)·R_n (second order in dt); then c_{n+1} = c_n + v·dt, R_{n+1} =
//! exp([ω·dt]×)·R_n (Rodrigues) and the nodes are placed rigidly. The nodes have no mass of
//! their own in the integrator (their DOFs are blocked, their velocities those of the body),
//! so the kinetic energy is the body's, ½·m·v_{n−½}·v_{n+½} + ½·ω_{n−½}·L_{n+½}, and the work
//! of the node forces on it is pair work, as for any point.

use crate::core::vec3::{add, cross, dot, scale, sub, V3};
use crate::scene::fe::{History, RigidMotion, RigidSpec};

/// 3×3 matrix, rows.
pub type M3 = [[f64; 3]; 3];

/// a·v.
pub fn mul(a: &M3, v: V3) -> V3 {
    [dot(a[0], v), dot(a[1], v), dot(a[2], v)]
}

fn mul_t(a: &M3, v: V3) -> V3 {
    std::array::from_fn(|j| (0..3).map(|i| a[i][j] * v[i]).sum())
}

fn matmul(a: &M3, b: &M3) -> M3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// r·a·rᵀ.
fn conjugate(r: &M3, a: &M3) -> M3 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..3).map(|k| r[i][k] * (0..3).map(|l| a[k][l] * r[j][l]).sum::<f64>()).sum())
    })
}

fn inverse(a: &M3) -> Option<M3> {
    let c = |i: usize, j: usize| {
        let (i1, i2, j1, j2) = ((i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3);
        a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]
    };
    let det = a[0][0] * c(0, 0) + a[0][1] * c(0, 1) + a[0][2] * c(0, 2);
    if !(det.is_finite() && det > 0.0) {
        return None;
    }
    Some(std::array::from_fn(|i| std::array::from_fn(|j| c(j, i) / det)))
}

/// The rotation exp([θ]×) of the rotation vector θ (Rodrigues).
fn rotation(th: V3) -> M3 {
    let a = dot(th, th).sqrt();
    let i3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if a == 0.0 {
        return i3;
    }
    let k = scale(th, 1.0 / a);
    let kx: M3 = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    let kk = matmul(&kx, &kx);
    let (s, c) = (a.sin(), 1.0 - a.cos());
    std::array::from_fn(|i| std::array::from_fn(|j| i3[i][j] + s * kx[i][j] + c * kk[i][j]))
}

/// One rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// Part name.
    pub part: String,
    /// Its nodes (indices), increasing.
    pub nodes: Vec<u32>,
    /// Their positions relative to the centre at t = 0 [m].
    pub r0: Vec<V3>,
    /// Mass [kg].
    pub mass: f64,
    /// Inertia tensor about the centre in the frame of t = 0 [kg·m²].
    pub inertia: M3,
    inv_inertia: M3,
    /// Centre of mass [m].
    pub centre: V3,
    /// Velocity half a step back [m/s].
    pub velocity: V3,
    /// Angular velocity half a step back [rad/s].
    pub angular_velocity: V3,
    /// Angular momentum half a step back [kg·m²/s].
    pub momentum: V3,
    /// Rotation from the frame of t = 0.
    pub rotation: M3,
    /// Imposed motion (None: free flight).
    pub imposed: Option<(V3, V3, History)>,
}

/// The state of a rigid body a checkpoint carries.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigidState {
    /// Centre [m].
    pub centre: V3,
    /// Velocity [m/s].
    pub velocity: V3,
    /// Angular velocity [rad/s].
    pub angular_velocity: V3,
    /// Angular momentum [kg·m²/s].
    pub momentum: V3,
    /// Rotation, rows.
    pub rotation: M3,
}

/// A free body's velocities after a kick ([`RigidBody::free_kick`]).
#[derive(Debug, Clone, Copy)]
pub struct FreeKick {
    /// v_{n+½} [m/s].
    pub velocity: V3,
    /// L_{n+½} [kg·m²/s].
    pub momentum: V3,
    /// ω_{n+½} [rad/s].
    pub angular_velocity: V3,
    /// R·I⁻¹·Rᵀ in the mid-step frame [1/(kg·m²)].
    pub inv_inertia: M3,
}

/// What one predict phase of the bodies gives the energy accounts [J].
#[derive(Debug, Clone, Copy, Default)]
pub struct RigidKick {
    /// ½·m·v_{n−½}·v_{n+½} + ½·ω_{n−½}·L_{n+½}, translational and rotational.
    pub kinetic: (f64, f64),
    /// Gravity work, back and forward halves.
    pub gravity: (f64, f64),
    /// Kinetic energy given by imposed motion (imposed work).
    pub imposed: f64,
}

impl RigidBody {
    /// The body of the nodes `nodes` (increasing) at `pos` with lumped masses `mass`, per
    /// `spec`; None if its mass or inertia is not positive.
    pub fn new(part: &str, nodes: Vec<u32>, pos: &[V3], mass: &[f64], spec: &RigidSpec) -> Option<RigidBody> {
        let m: f64 = spec
            .mass
            .unwrap_or_else(|| nodes.iter().map(|&i| mass[i as usize]).sum());
        let c = spec.centre.unwrap_or_else(|| {
            let mut c = [0.0; 3];
            let mt: f64 = nodes.iter().map(|&i| mass[i as usize]).sum();
            for &i in &nodes {
                c = add(c, scale(pos[i as usize], mass[i as usize] / mt));
            }
            c
        });
        let r0: Vec<V3> = nodes.iter().map(|&i| sub(pos[i as usize], c)).collect();
        let inertia: M3 = match spec.inertia {
            Some(t) => [[t[0], t[5], t[4]], [t[5], t[1], t[3]], [t[4], t[3], t[2]]],
            None => {
                let mut t = [[0.0; 3]; 3];
                for (&i, r) in nodes.iter().zip(&r0) {
                    let mi = mass[i as usize];
                    let rr = dot(*r, *r);
                    for a in 0..3 {
                        for b in 0..3 {
                            t[a][b] += mi * ((a == b) as u8 as f64 * rr - r[a] * r[b]);
                        }
                    }
                }
                t
            }
        };
        let inv_inertia = inverse(&inertia)?;
        if !(m.is_finite() && m > 0.0) {
            return None;
        }
        let (v, w, imposed) = match &spec.motion {
            RigidMotion::Free {
                velocity,
                angular_velocity,
            } => (*velocity, *angular_velocity, None),
            RigidMotion::Imposed {
                velocity,
                angular_velocity,
                history,
            } => (
                scale(*velocity, history.at(0.0)),
                scale(*angular_velocity, history.at(0.0)),
                Some((*velocity, *angular_velocity, history.clone())),
            ),
        };
        Some(RigidBody {
            part: part.to_string(),
            nodes,
            r0,
            mass: m,
            inertia,
            inv_inertia,
            centre: c,
            velocity: v,
            angular_velocity: w,
            momentum: mul(&inertia, w),
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            imposed,
        })
    }

    /// The state to save.
    pub fn state(&self) -> RigidState {
        RigidState {
            centre: self.centre,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
            momentum: self.momentum,
            rotation: self.rotation,
        }
    }

    /// Sets a saved state back.
    pub fn restore(&mut self, s: &RigidState) {
        self.centre = s.centre;
        self.velocity = s.velocity;
        self.angular_velocity = s.angular_velocity;
        self.momentum = s.momentum;
        self.rotation = s.rotation;
    }

    /// The velocities v_{n+½}, ω_{n+½} from the node forces `force`, torques `torque` at t_n
    /// (free flight) or the imposed motion at t + ½dt; `h` the velocity step; sets the nodes'
    /// velocities `vel`.
    #[allow(clippy::too_many_arguments)]
    pub fn kick(&mut self, pos: &[V3], force: &[V3], torque: &[V3], vel: &mut [V3], g: V3, t: f64, dt: f64, h: f64) -> RigidKick {
        let (v_old, w_old) = (self.velocity, self.angular_velocity);
        let mut k = RigidKick::default();
        match &self.imposed {
            Some((v, w, hist)) => {
                let f = hist.at(t + 0.5 * dt);
                self.velocity = scale(*v, f);
                self.angular_velocity = scale(*w, f);
                let l_old = self.momentum;
                self.momentum = self.world_inertia_times(self.angular_velocity);
                let ke = |v: V3, w: V3, l: V3| 0.5 * self.mass * dot(v, v) + 0.5 * dot(w, l);
                k.imposed = ke(self.velocity, self.angular_velocity, self.momentum)
                    - ke(v_old, w_old, l_old);
            }
            None => {
                let free = self.free_kick(pos, force, torque, g, dt, h);
                self.velocity = free.velocity;
                self.momentum = free.momentum;
                self.angular_velocity = free.angular_velocity;
                k.gravity = (
                    self.mass * dot(g, scale(v_old, 0.5 * h)),
                    self.mass * dot(g, scale(self.velocity, 0.5 * h)),
                );
            }
        }
        k.kinetic = (
            0.5 * self.mass * dot(v_old, self.velocity),
            0.5 * dot(w_old, self.momentum),
        );
        for &i in &self.nodes {
            let i = i as usize;
            vel[i] = add(self.velocity, cross(self.angular_velocity, sub(pos[i], self.centre)));
        }
        k
    }

    /// What [`RigidBody::kick`] gives a body in free flight from the node forces `force`,
    /// torques `torque` at `pos`, without changing it (the contact's multipliers predict with
    /// it): v_{n+½}, L_{n+½}, ω_{n+½} and the inverse inertia of the mid-step frame, through
    /// which ω follows L linearly.
    #[allow(clippy::too_many_arguments)]
    pub fn free_kick(&self, pos: &[V3], force: &[V3], torque: &[V3], g: V3, dt: f64, h: f64) -> FreeKick {
        let (mut f, mut tq) = ([0.0; 3], [0.0; 3]);
        for &i in &self.nodes {
            let i = i as usize;
            f = add(f, force[i]);
            tq = add(tq, add(cross(sub(pos[i], self.centre), force[i]), torque[i]));
        }
        let momentum = add(self.momentum, scale(tq, h));
        // the inertia in the mid-step frame R_{n+½} ≈ exp(ω_{n−½}·dt/2)·R_n
        let r = matmul(&rotation(scale(self.angular_velocity, 0.5 * dt)), &self.rotation);
        let inv = conjugate(&r, &self.inv_inertia);
        FreeKick {
            velocity: add(self.velocity, scale(add(scale(f, 1.0 / self.mass), g), h)),
            momentum,
            angular_velocity: mul(&r, mul(&self.inv_inertia, mul_t(&r, momentum))),
            inv_inertia: inv,
        }
    }

    /// I⁻¹ in the current frame, R·I⁻¹·Rᵀ [1/(kg·m²)].
    pub fn world_inverse_inertia(&self) -> M3 {
        conjugate(&self.rotation, &self.inv_inertia)
    }

    /// I·ω with I in the current frame.
    fn world_inertia_times(&self, w: V3) -> V3 {
        let r = self.rotation;
        mul(&r, mul(&self.inertia, mul_t(&r, w)))
    }

    /// Moves the body by dt and places its nodes `pos`.
    pub fn advance(&mut self, pos: &mut [V3], dt: f64) {
        self.centre = add(self.centre, scale(self.velocity, dt));
        self.rotation = matmul(&rotation(scale(self.angular_velocity, dt)), &self.rotation);
        for (&i, r) in self.nodes.iter().zip(&self.r0) {
            pos[i as usize] = add(self.centre, mul(&self.rotation, *r));
        }
    }
}
