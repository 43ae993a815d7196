//! The DEs and walls as the engine holds them: field-per-array spheres (YADE's conventions:
//! each sphere carries its own mass and principal inertia; blocked DOFs keep their velocity)
//! and YADE's infinite axis-aligned walls.

use crate::core::vec3::V3;

use super::kinematics::{Points, Rotations};

/// YADE `utils.wall`: an infinite plane normal to `axis` at coordinate `position`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    /// Global body id (YADE body id for scenes from YADE).
    pub id: u64,
    /// Normal axis: 0 = x, 1 = y, 2 = z.
    pub axis: u8,
    /// Side that is in contact: +1 the positive side, −1 the negative, 0 both (YADE `sense`).
    pub sense: i8,
    /// Coordinate of the plane along `axis` [m].
    pub position: f64,
    /// Imposed velocity along `axis` [m/s].
    pub velocity: f64,
    /// Index into the scene's materials.
    pub material: u32,
}

/// Spheres, one entry per DE in every array (field-per-array).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Spheres {
    /// Global body id (YADE body id for scenes from YADE); unique.
    pub id: Vec<u64>,
    /// Centre position [m].
    pub pos: Vec<V3>,
    /// Velocity [m/s]; for the leapfrog it is the velocity half a step before t = 0 (as in YADE).
    pub vel: Vec<V3>,
    /// Angular velocity [rad/s].
    pub ang_vel: Vec<V3>,
    /// Radius [m].
    pub radius: Vec<f64>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Principal moments of inertia [kg·m²].
    pub inertia: Vec<V3>,
    /// Index into the scene's materials.
    pub material: Vec<u32>,
    /// Blocked DOFs, bit k for x, y, z, rx, ry, rz ([`super::kinematics::DOF_X`] << k); a blocked DOF keeps its velocity.
    pub blocked: Vec<u8>,
}

impl Spheres {
    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    /// No sphere at all.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Keeps the spheres of the rows `i` with `keep[i]` (one entry per sphere), in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn rows<T>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        rows(&mut self.id, keep);
        rows(&mut self.pos, keep);
        rows(&mut self.vel, keep);
        rows(&mut self.ang_vel, keep);
        rows(&mut self.radius, keep);
        rows(&mut self.mass, keep);
        rows(&mut self.inertia, keep);
        rows(&mut self.material, keep);
        rows(&mut self.blocked, keep);
    }

    /// The spheres as points with rotations, acted on by `force` [N] and `torque` [N·m] (one
    /// per sphere), for the integrator.
    pub fn points<'a>(&'a mut self, force: &'a [V3], torque: &'a [V3]) -> Points<'a> {
        Points {
            pos: &mut self.pos,
            vel: &mut self.vel,
            mass: &self.mass,
            blocked: &self.blocked,
            force,
            rot: Some(Rotations {
                ang_vel: &mut self.ang_vel,
                inertia: &self.inertia,
                torque,
            }),
        }
    }
}
