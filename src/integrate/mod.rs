//! Explicit central-difference (leapfrog) integration of any set of points, with rotations
//! when they have them, as YADE's NewtonIntegrator does it for spheres.
//!
//! With v the velocity half a step back and F, T the forces at time t:
//! a = F/m + g and α = T/I per free DOF (a blocked DOF has a = 0 and keeps its velocity, which
//! is how motion is imposed); non-viscous damping a_k ← a_k·(1 − λ·sign(a_k·(v_k + a_k·dt/2)))
//! (YADE `cundallDamp2nd`); v ← v + a·dt, ω ← ω + α·dt (the predict phase), x ← x + v·dt (the
//! finish phase). A step that corrects velocities between the two (the bridging multipliers)
//! runs the phases as two sweeps; otherwise one sweep does both point by point, with the same
//! operations and bits.

use crate::core::par::CHUNK;
use crate::core::vec3::{norm2, sub, V3};
use crate::state::kinematics::{Points, DOF_ALL, DOF_X};
use crate::system::Phase;
use rayon::prelude::*;

/// What one chunk of points reports from an integration step (or phase).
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
    /// First point of the chunk with a non-finite position or velocity (row, field, value).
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
    /// Makes `phase` of one step for the points `p`; fills one report per chunk of [`CHUNK`]
    /// points (a predict or whole phase starts them anew, a finish phase adds to them), with
    /// the energy terms of the `counted` points (None: all) and the largest squared
    /// displacement from `ref_pos` (the positions at the last neighbour build; ignored where
    /// shorter).
    pub fn step(
        &self,
        phase: Phase,
        p: Points,
        ref_pos: &[V3],
        counted: Option<&[bool]>,
        reports: &mut Vec<ChunkReport>,
    ) {
        let n = p.pos.len();
        let nchunks = n.div_ceil(CHUNK);
        if phase == Phase::Finish {
            reports.resize(nchunks, ChunkReport::default());
        } else {
            reports.clear();
            reports.resize(nchunks, ChunkReport::default());
        }
        let Points {
            pos,
            vel,
            mass,
            blocked,
            force,
            rot,
        } = p;
        let fixed = Fixed {
            mass,
            blocked,
            force,
            ref_pos,
            counted,
        };
        match rot {
            Some(r) => self.sweep::<true>(
                phase,
                pos,
                vel,
                r.ang_vel.par_chunks_mut(CHUNK),
                r.inertia,
                r.torque,
                &fixed,
                reports,
            ),
            None => self.sweep::<false>(
                phase,
                pos,
                vel,
                (0..nchunks)
                    .into_par_iter()
                    .map(|_| -> &mut [V3] { &mut [] }),
                &[],
                &[],
                &fixed,
                reports,
            ),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn sweep<'a, const ROT: bool>(
        &self,
        phase: Phase,
        pos: &mut [V3],
        vel: &mut [V3],
        ang_vel: impl IndexedParallelIterator<Item = &'a mut [V3]>,
        inertia: &[V3],
        torque: &[V3],
        x: &Fixed,
        reports: &mut [ChunkReport],
    ) {
        let me = *self;
        pos.par_chunks_mut(CHUNK)
            .zip(vel.par_chunks_mut(CHUNK))
            .zip(ang_vel)
            .zip(reports.par_iter_mut())
            .enumerate()
            .for_each(|(ch, (((pos, vel), ang), rep))| {
                let o = ch * CHUNK;
                for k in 0..pos.len() {
                    let i = o + k;
                    let mut no_rot = [0.0; 3];
                    let (w, inertia, t) = if ROT {
                        (&mut ang[k], inertia[i], torque[i])
                    } else {
                        (&mut no_rot, [0.0; 3], [0.0; 3])
                    };
                    let (v, m, f) = (&mut vel[k], x.mass[i], x.force[i]);
                    if phase != Phase::Finish {
                        let track = me.track_energy && x.counted.is_none_or(|c| c[i]);
                        let blocked = x.blocked[i];
                        me.predict::<ROT>(v, w, m, inertia, blocked, f, t, track, rep);
                    }
                    if phase != Phase::Predict {
                        me.finish(i, &mut pos[k], v, w, x.ref_pos.get(i), rep);
                    }
                }
            });
    }

    /// v_{n+½} (and ω) of one point from its forces, with the step's energy terms.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn predict<const ROT: bool>(
        &self,
        v: &mut V3,
        w: &mut V3,
        m: f64,
        inertia: V3,
        blocked: u8,
        f: V3,
        t: V3,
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
            let a = [
                damped(a0[0], v[0]),
                damped(a0[1], v[1]),
                damped(a0[2], v[2]),
            ];
            let (al0, al) = if ROT {
                let al0 = [t[0] / inertia[0], t[1] / inertia[1], t[2] / inertia[2]];
                let al = [
                    damped(al0[0], w[0]),
                    damped(al0[1], w[1]),
                    damped(al0[2], w[2]),
                ];
                (al0, al)
            } else {
                ([0.0; 3], [0.0; 3])
            };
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
                if !ROT {
                    continue;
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
        if track_energy {
            rep.kinetic_trans += 0.5 * m * (v_old[0] * v[0] + v_old[1] * v[1] + v_old[2] * v[2]);
            if ROT {
                rep.kinetic_rot += 0.5
                    * (inertia[0] * w_old[0] * w[0]
                        + inertia[1] * w_old[1] * w[1]
                        + inertia[2] * w_old[2] * w[2]);
            }
        }
    }

    /// x_{n+1} of point `i` from v_{n+½}, its displacement since `xref` and the finite check.
    #[inline(always)]
    fn finish(
        &self,
        i: usize,
        x: &mut V3,
        v: &V3,
        w: &V3,
        xref: Option<&V3>,
        rep: &mut ChunkReport,
    ) {
        let dt = self.dt;
        x[0] += v[0] * dt;
        x[1] += v[1] * dt;
        x[2] += v[2] * dt;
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

/// What a sweep reads of every point besides its position and velocities.
struct Fixed<'a> {
    mass: &'a [f64],
    blocked: &'a [u8],
    force: &'a [V3],
    ref_pos: &'a [V3],
    counted: Option<&'a [bool]>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::kinematics::Rotations;

    /// `n` points with random state, forces and blocked DOFs.
    fn points(n: usize) -> [Vec<V3>; 6] {
        let mut seed = 5u64;
        let mut r = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut v3 = |s: f64| {
            (0..n)
                .map(|_| [s * r(), s * r(), s * r()])
                .collect::<Vec<V3>>()
        };
        [v3(1.0), v3(2.0), v3(30.0), v3(1e-3), v3(5e-6), v3(1.0)]
    }

    fn sweep(
        phases: &[Phase],
        rot: bool,
        blocked: &[u8],
    ) -> (Vec<V3>, Vec<V3>, Vec<V3>, Vec<ChunkReport>) {
        let n = blocked.len();
        let [mut pos, mut vel, mut ang, force, torque, _] = points(n);
        let mass: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + (i % 7) as f64)).collect();
        let inertia: Vec<V3> = mass.iter().map(|m| [1e-7 * m; 3]).collect();
        let lf = Leapfrog {
            dt: 1e-5,
            gravity: [0.0, 0.0, -9.81],
            damping: 0.2,
            track_energy: true,
        };
        let ref_pos = pos.clone();
        let mut reports = Vec::new();
        for &ph in phases {
            let p = Points {
                pos: &mut pos,
                vel: &mut vel,
                mass: &mass,
                blocked,
                force: &force,
                rot: rot.then(|| Rotations {
                    ang_vel: &mut ang,
                    inertia: &inertia,
                    torque: &torque,
                }),
            };
            lf.step(ph, p, &ref_pos, None, &mut reports);
        }
        (pos, vel, ang, reports)
    }

    fn bits(v: &[V3]) -> Vec<u64> {
        v.iter().flatten().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn predict_then_finish_gives_the_bits_of_one_sweep() {
        let n = 2 * CHUNK + 17;
        let blocked: Vec<u8> = (0..n)
            .map(|i| [0, 0b100, 0b111000, DOF_ALL][i % 4])
            .collect();
        let whole = sweep(&[Phase::Whole], true, &blocked);
        let split = sweep(&[Phase::Predict, Phase::Finish], true, &blocked);
        assert_eq!(bits(&whole.0), bits(&split.0));
        assert_eq!(bits(&whole.1), bits(&split.1));
        assert_eq!(bits(&whole.2), bits(&split.2));
        for (a, b) in whole.3.iter().zip(&split.3) {
            let e = |r: &ChunkReport| {
                [
                    r.kinetic_trans,
                    r.kinetic_rot,
                    r.gravity_work,
                    r.damping,
                    r.imposed_work,
                    r.max_disp2,
                ]
                .map(f64::to_bits)
            };
            assert_eq!(e(a), e(b));
        }
        assert!(whole.3[0].kinetic_rot > 0.0 && whole.3[0].damping != 0.0);
    }

    #[test]
    fn points_without_rotations_move_as_points_with_rotations_blocked() {
        let n = CHUNK + 3;
        let free: Vec<u8> = (0..n).map(|i| if i % 5 == 0 { 0b010 } else { 0 }).collect();
        let no_rot = sweep(&[Phase::Whole], false, &free);
        let rot_blocked: Vec<u8> = free.iter().map(|b| b | 0b111000).collect();
        let blocked = sweep(&[Phase::Whole], true, &rot_blocked);
        assert_eq!(bits(&no_rot.0), bits(&blocked.0));
        assert_eq!(bits(&no_rot.1), bits(&blocked.1));
        assert_eq!(no_rot.3[0].kinetic_rot, 0.0);
        assert_eq!(
            no_rot.3[0].kinetic_trans.to_bits(),
            blocked.3[0].kinetic_trans.to_bits()
        );
    }
}
