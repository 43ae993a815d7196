//! What the integrator and the couplings see of any set of points: a borrowed view of their
//! positions, velocities, lumped masses, blocked DOFs and forces, with optional rotations
//! (DEs and shell nodes have them, solid FE nodes do not). Each subsystem keeps its own
//! field-per-array store and lends this view for one call.

use crate::core::vec3::V3;

/// Bit of a blocked translational DOF along x (YADE `blockedDOFs='x'`); y, z, rx, ry, rz follow.
pub const DOF_X: u8 = 1;
/// All six DOFs blocked (YADE `dynamic=False`).
pub const DOF_ALL: u8 = 0b11_1111;

/// Translational state of n points, and their rotations if they have any.
#[derive(Debug)]
pub struct Points<'a> {
    /// Positions [m].
    pub pos: &'a mut [V3],
    /// Velocities half a step back [m/s].
    pub vel: &'a mut [V3],
    /// Lumped masses [kg].
    pub mass: &'a [f64],
    /// Blocked DOFs, bit k for x, y, z, rx, ry, rz ([`DOF_X`] << k); a blocked DOF keeps its
    /// velocity (how motion is imposed).
    pub blocked: &'a [u8],
    /// Forces of the last gather [N].
    pub force: &'a [V3],
    /// Rotational DOFs, if the points have them.
    pub rot: Option<Rotations<'a>>,
}

/// Rotational state of the same n points.
#[derive(Debug)]
pub struct Rotations<'a> {
    /// Angular velocities half a step back [rad/s].
    pub ang_vel: &'a mut [V3],
    /// Principal moments of inertia [kg·m²].
    pub inertia: &'a [V3],
    /// Torques of the last gather [N·m].
    pub torque: &'a [V3],
}
