//! Explicit central-difference (leapfrog) integration of rigid spheres, as YADE's
//! NewtonIntegrator does it, and the critical time step.
//!
//! With v the velocity half a step back and F, T the forces at time t:
//! a = F/m + g and α = T/I per free DOF (a blocked DOF has a = 0 and keeps its velocity, which
//! is how motion is imposed); non-viscous damping a_k ← a_k·(1 − λ·sign(a_k·(v_k + a_k·dt/2)))
//! (YADE `cundallDamp2nd`); v ← v + a·dt, ω ← ω + α·dt, x ← x + v·dt.

use crate::core::par::CHUNK;
use crate::core::vec3::{norm2, sub, V3};
use crate::state::spheres::{Spheres, DOF_ALL, DOF_X};
use rayon::prelude::*;

/// What one chunk of DEs reports from an integration step.
#[derive(Debug, Clone, Copy, Default)]
pub struct ChunkReport {
    /// ½·m·v_old·v_new + ½·I·ω_old·ω_new (the leapfrog's conserved kinetic energy at time t) [J].
    pub kinetic_trans: f64,
    /// Rotational part of the same [J].
    pub kinetic_rot: f64,
    /// Work of gravity over the step, m·g·Δx [J].
    pub gravity_work: f64,
    /// Energy taken by damping over the step [J].
    pub damping: f64,
    /// Work of the supports imposing velocities on blocked DOFs [J].
    pub imposed_work: f64,
    /// Forward half of the gravity work: force at t_n times half the displacement t_n → t_{n+1},
    /// which belongs to the balance of t_{n+1} [J].
    pub gravity_fwd: f64,
    /// Forward half of the damping work [J].
    pub damping_fwd: f64,
    /// Forward half of the imposed work [J].
    pub imposed_fwd: f64,
    /// Largest squared displacement since the last neighbour build [m²].
    pub max_disp2: f64,
    /// First DE of the chunk with a non-finite position or velocity (row, field, value).
    pub bad: Option<(usize, &'static str, f64)>,
}

/// Integration parameters.
#[derive(Debug, Clone, Copy)]
pub struct Leapfrog {
    /// Time step [s].
    pub dt: f64,
    /// Gravity [m/s²].
    pub gravity: V3,
    /// Damping coefficient λ [-].
    pub damping: f64,
    /// Whether energies are accumulated.
    pub track_energy: bool,
}

#[inline(always)]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Leapfrog {
    /// Advances every sphere by one step; fills one report per chunk of [`CHUNK`] DEs, with the
    /// energy terms of the `counted` DEs (None: all).
    pub fn step(
        &self,
        s: &mut Spheres,
        force: &[V3],
        torque: &[V3],
        ref_pos: &[V3],
        counted: Option<&[bool]>,
        reports: &mut Vec<ChunkReport>,
    ) {
        let n = s.len();
        reports.clear();
        reports.resize(n.div_ceil(CHUNK), ChunkReport::default());
        let me = *self;
        s.pos
            .par_chunks_mut(CHUNK)
            .zip(s.vel.par_chunks_mut(CHUNK))
            .zip(s.ang_vel.par_chunks_mut(CHUNK))
            .zip(reports.par_iter_mut())
            .enumerate()
            .for_each(|(ch, (((pos, vel), ang), rep))| {
                let o = ch * CHUNK;
                for k in 0..pos.len() {
                    let i = o + k;
                    me.one(
                        i,
                        &mut pos[k],
                        &mut vel[k],
                        &mut ang[k],
                        s.mass[i],
                        s.inertia[i],
                        s.blocked[i],
                        force[i],
                        torque[i],
                        ref_pos.get(i),
                        me.track_energy && counted.is_none_or(|c| c[i]),
                        rep,
                    );
                }
            });
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn one(
        &self,
        i: usize,
        x: &mut V3,
        v: &mut V3,
        w: &mut V3,
        m: f64,
        inertia: V3,
        blocked: u8,
        f: V3,
        t: V3,
        xref: Option<&V3>,
        track_energy: bool,
        rep: &mut ChunkReport,
    ) {
        let dt = self.dt;
        let v_old = *v;
        let w_old = *w;
        if blocked != DOF_ALL {
            // the accelerations of every component first, free or not (straight-line code the
            // compiler packs into vector divisions), then the free ones applied
            let damped = |a0: f64, v: f64| {
                if self.damping != 0.0 {
                    a0 * (1.0 - self.damping * sign(a0 * (v + 0.5 * dt * a0)))
                } else {
                    a0
                }
            };
            let a0 = [
                f[0] / m + self.gravity[0],
                f[1] / m + self.gravity[1],
                f[2] / m + self.gravity[2],
            ];
            let al0 = [t[0] / inertia[0], t[1] / inertia[1], t[2] / inertia[2]];
            let a = [
                damped(a0[0], v[0]),
                damped(a0[1], v[1]),
                damped(a0[2], v[2]),
            ];
            let al = [
                damped(al0[0], w[0]),
                damped(al0[1], w[1]),
                damped(al0[2], w[2]),
            ];
            for k in 0..3 {
                if blocked & (DOF_X << k) == 0 {
                    v[k] += dt * a[k];
                    if track_energy {
                        rep.damping -= m * (a[k] - a0[k]) * 0.5 * v_old[k] * dt;
                        rep.damping_fwd -= m * (a[k] - a0[k]) * 0.5 * v[k] * dt;
                        rep.gravity_work += m * self.gravity[k] * 0.5 * v_old[k] * dt;
                        rep.gravity_fwd += m * self.gravity[k] * 0.5 * v[k] * dt;
                    }
                } else if track_energy && v[k] != 0.0 {
                    rep.imposed_work -= 0.5 * f[k] * v[k] * dt;
                    rep.imposed_fwd -= 0.5 * f[k] * v[k] * dt;
                }
                if blocked & (DOF_X << (3 + k)) == 0 {
                    w[k] += dt * al[k];
                    if track_energy {
                        rep.damping -= inertia[k] * (al[k] - al0[k]) * 0.5 * w_old[k] * dt;
                        rep.damping_fwd -= inertia[k] * (al[k] - al0[k]) * 0.5 * w[k] * dt;
                    }
                } else if track_energy && w[k] != 0.0 {
                    rep.imposed_work -= 0.5 * t[k] * w[k] * dt;
                    rep.imposed_fwd -= 0.5 * t[k] * w[k] * dt;
                }
            }
        } else if track_energy {
            for k in 0..3 {
                rep.imposed_work -= 0.5 * (f[k] * v[k] * dt + t[k] * w[k] * dt);
                rep.imposed_fwd -= 0.5 * (f[k] * v[k] * dt + t[k] * w[k] * dt);
            }
        }
        x[0] += v[0] * dt;
        x[1] += v[1] * dt;
        x[2] += v[2] * dt;
        if track_energy {
            rep.kinetic_trans += 0.5 * m * (v_old[0] * v[0] + v_old[1] * v[1] + v_old[2] * v[2]);
            rep.kinetic_rot += 0.5
                * (inertia[0] * w_old[0] * w[0]
                    + inertia[1] * w_old[1] * w[1]
                    + inertia[2] * w_old[2] * w[2]);
        }
        if let Some(r) = xref {
            rep.max_disp2 = rep.max_disp2.max(norm2(sub(*x, *r)));
        }
        let sum = x[0] + x[1] + x[2] + v[0] + v[1] + v[2] + w[0] + w[1] + w[2];
        if !sum.is_finite() && rep.bad.is_none() {
            for (field, val) in [("position", *x), ("velocity", *v), ("angular velocity", *w)] {
                if let Some(bad) = val.iter().find(|c| !c.is_finite()) {
                    rep.bad = Some((i, field, *bad));
                    break;
                }
            }
        }
    }
}
