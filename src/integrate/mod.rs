//! Explicit central-difference (leapfrog) integration of any set of points, with rotations
//! when they have them, as YADE's NewtonIntegrator does it for spheres.
//!
//! With v the velocity half a step back and F, T the forces at time t:
//! a = F/m + g and α = T/I per free DOF (a blocked DOF has a = 0 and keeps its velocity, which
//! is how motion is imposed); non-viscous damping a_k ← a_k·(1 − λ·sign(a_k·(v_k + a_k·dt/2)))
//! (YADE `cundallDamp2nd`); v ← v + a·h, ω ← ω + α·h (the predict phase), x ← x + v·dt (the
//! finish phase), with h = ½·(dt_prev + dt) the step between the velocities at t_n ± ½ (the
//! variable-step central difference, Belytschko et al., *Nonlinear Finite Elements*, §6.2:
//! h = dt while the time step stays, bit for bit). A step that corrects velocities between the two (the bridging multipliers)
//! runs the phases as two sweeps; otherwise one sweep does both point by point, with the same
//! operations and bits.
//!
//! The points are taken [`Lanes::N`] at a time, one per lane ([`Real`]): 4 per AVX2 register
//! where the CPU has them, 8 as [`F8`] arrays elsewhere. Every lane computes the `f64` bits of
//! its point (IEEE operations, never fused; blocked DOFs and the sign of the damping as
//! selects), and the energy terms are added point by point, in point order, from the lanes'
//! values, as one point at a time adds them.

use crate::core::lanes::{Lanes, Real, F8, W};
use crate::core::par::CHUNK;
use crate::core::vec3::{norm2, sub, V3};
use crate::state::kinematics::{Points, DOF_X};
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
    /// Work of the points' forces F and torques T (the pair forces), every DOF [J].
    pub pair_work: f64,
    /// Forward half of the gravity work: force at t_n times half the displacement t_n → t_{n+1},
    /// which belongs to the balance of t_{n+1} [J].
    pub gravity_fwd: f64,
    /// Forward half of the damping work [J].
    pub damping_fwd: f64,
    /// Forward half of the imposed work [J].
    pub imposed_fwd: f64,
    /// Forward half of the pair work [J].
    pub pair_fwd: f64,
    /// Largest squared displacement since the last neighbour build [m²].
    pub max_disp2: f64,
    /// First point of the chunk with a non-finite position or velocity (row, field, value).
    pub bad: Option<(usize, &'static str, f64)>,
}

impl ChunkReport {
    /// Adds the report's energy terms to `e` (the forward halves to `e.carried`: gravity,
    /// damping, imposed, pair).
    pub fn book(&self, e: &mut crate::state::energy::Energy) {
        e.kinetic_trans += self.kinetic_trans;
        e.kinetic_rot += self.kinetic_rot;
        e.gravity_work += self.gravity_work;
        e.damping += self.damping;
        e.imposed_work += self.imposed_work;
        e.pair_work += self.pair_work;
        e.carried[0] += self.gravity_fwd;
        e.carried[1] += self.damping_fwd;
        e.carried[2] += self.imposed_fwd;
        e.carried[3] += self.pair_fwd;
    }
}

/// Integration parameters.
#[derive(Debug, Clone, Copy)]
pub struct Leapfrog {
    /// Time step t_{n+1} − t_n [s].
    pub dt: f64,
    /// The previous step's, t_n − t_{n−1} (= dt while it stays) [s].
    pub dt_prev: f64,
    /// Gravity [m/s²].
    pub gravity: V3,
    /// Damping coefficient λ [-].
    pub damping: f64,
    /// Whether energies are accumulated.
    pub track_energy: bool,
}

/// sign(x) ∈ {−1, 0, 1} (0 for NaN).
#[inline(always)]
fn sign<T: Real>(x: T) -> T {
    let zero = T::splat(0.0);
    let neg = T::select(x.lt(zero), T::splat(-1.0), zero);
    T::select(x.gt(zero), T::splat(1.0), neg)
}

/// The lanes of `x` as numbers.
#[inline(always)]
fn lanes<T: Lanes>(x: T) -> F8 {
    let mut f = F8::default();
    x.store(&mut f, 0);
    f
}

/// The lanes of a vector of lanes as numbers.
#[inline(always)]
fn lanes3<T: Lanes>(x: [T; 3]) -> [F8; 3] {
    [lanes(x[0]), lanes(x[1]), lanes(x[2])]
}

/// Lane l of a vector of lanes.
#[inline(always)]
fn at(x: &[F8; 3], l: usize) -> V3 {
    [x[0].0[l], x[1].0[l], x[2].0[l]]
}

/// Accelerations of a predict phase, undamped (a0, α0) and damped (a, α) [m/s², rad/s²].
#[derive(Debug, Clone, Copy, Default)]
struct Kick<T> {
    a0: [T; 3],
    a: [T; 3],
    al0: [T; 3],
    al: [T; 3],
}

/// One point's predict phase, for its energy terms: mass [kg], inertia [kg·m²], blocked DOFs,
/// force [N], torque [N·m], velocities before and after [m/s, rad/s], accelerations.
#[derive(Debug, Clone, Copy)]
struct Predicted {
    m: f64,
    inertia: V3,
    blocked: u8,
    f: V3,
    t: V3,
    v_old: V3,
    w_old: V3,
    v: V3,
    w: V3,
    k: Kick<f64>,
}

/// The lanes of [`Predicted`] that [`Leapfrog::book_free`] needs.
#[derive(Clone, Copy)]
struct Booked<T> {
    m: T,
    inertia: [T; 3],
    f: [T; 3],
    t: [T; 3],
    v_old: [T; 3],
    w_old: [T; 3],
    v: [T; 3],
    w: [T; 3],
    k: Kick<T>,
}

/// A chunk of points (the first is point `first`) and its report.
struct Chunk<'a> {
    first: usize,
    pos: &'a mut [V3],
    vel: &'a mut [V3],
    ang_vel: &'a mut [V3],
    rep: &'a mut ChunkReport,
}

impl Leapfrog {
    /// h = ½·(dt_prev + dt): the velocity step (= dt, bit for bit, when they are equal).
    #[inline(always)]
    fn kick_step(&self) -> f64 {
        0.5 * (self.dt_prev + self.dt)
    }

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
        let (ang_vel, inertia, torque) = match rot {
            Some(r) => (Some(r.ang_vel), r.inertia, r.torque),
            None => (None, &[][..], &[][..]),
        };
        let fixed = Fixed {
            mass,
            blocked,
            force,
            inertia,
            torque,
            ref_pos,
            counted,
        };
        match ang_vel {
            Some(ang_vel) => self.sweep::<true>(
                phase,
                pos,
                vel,
                ang_vel.par_chunks_mut(CHUNK),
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
                &fixed,
                reports,
            ),
        }
    }

    fn sweep<'a, const ROT: bool>(
        &self,
        phase: Phase,
        pos: &mut [V3],
        vel: &mut [V3],
        ang_vel: impl IndexedParallelIterator<Item = &'a mut [V3]>,
        x: &Fixed,
        reports: &mut [ChunkReport],
    ) {
        pos.par_chunks_mut(CHUNK)
            .zip(vel.par_chunks_mut(CHUNK))
            .zip(ang_vel)
            .zip(reports.par_iter_mut())
            .enumerate()
            .for_each(|(ch, (((pos, vel), ang_vel), rep))| {
                let c = Chunk {
                    first: ch * CHUNK,
                    pos,
                    vel,
                    ang_vel,
                    rep,
                };
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx2") {
                        // SAFETY: the CPU has the features the function is compiled for.
                        return unsafe { self.chunk_avx2::<ROT>(phase, c, x) };
                    }
                }
                self.chunk::<F8, ROT>(phase, c, x)
            });
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx")]
    unsafe fn chunk_avx2<const ROT: bool>(&self, phase: Phase, c: Chunk, x: &Fixed) {
        self.chunk::<crate::core::lanes::avx::A4, ROT>(phase, c, x)
    }

    /// `phase` for the points of a chunk, [`Lanes::N`] at a time (lanes past the last point
    /// repeat it and are not stored), on the instruction set of the caller.
    #[inline(always)]
    fn chunk<T: Lanes, const ROT: bool>(&self, phase: Phase, c: Chunk, x: &Fixed) {
        let Chunk {
            first,
            pos,
            vel,
            ang_vel,
            rep,
        } = c;
        let zero3 = [T::splat(0.0); 3];
        for g in (0..pos.len()).step_by(T::N) {
            let m = (pos.len() - g).min(T::N);
            // the lanes' points: g..g + m of the chunk, i0..i0 + m of all
            let (here, i0) = (g..g + m, first + g);
            let all = i0..i0 + m;
            let mut v = T::load3(&vel[here.clone()]);
            let mut w = if ROT {
                T::load3(&ang_vel[here.clone()])
            } else {
                zero3
            };
            if phase != Phase::Finish {
                let (bl, ms) = (&x.blocked[all.clone()], &x.mass[all.clone()]);
                let mut blocked = [0; W];
                for (l, b) in blocked[..T::N].iter_mut().enumerate() {
                    *b = bl[l.min(m - 1)];
                }
                let (v_old, w_old) = (v, w);
                let mass = T::from_fn(|l| ms[l.min(m - 1)]);
                let f = T::load3(&x.force[all.clone()]);
                let (inertia, t) = if ROT {
                    (
                        T::load3(&x.inertia[all.clone()]),
                        T::load3(&x.torque[all.clone()]),
                    )
                } else {
                    (zero3, zero3)
                };
                // the lanes where each DOF is free, if some lane has a blocked DOF
                let free = blocked[..T::N].iter().any(|&b| b != 0).then(|| {
                    std::array::from_fn(|dof| {
                        let mut bits = 0;
                        for (l, b) in blocked[..T::N].iter().enumerate() {
                            bits |= ((b >> dof & 1 == 0) as u8) << l;
                        }
                        T::mask_of(bits)
                    })
                });
                let k = self.kick::<T, ROT>(&mut v, &mut w, mass, inertia, free, f, t);
                if self.track_energy && free.is_none() {
                    let lanes = Booked {
                        m: mass,
                        inertia,
                        f,
                        t,
                        v_old,
                        w_old,
                        v,
                        w,
                        k,
                    };
                    self.book_free::<T, ROT>(&lanes, i0, m, x.counted, rep);
                } else if self.track_energy {
                    let (v_old, w_old, vn, wn) =
                        (lanes3(v_old), lanes3(w_old), lanes3(v), lanes3(w));
                    let (a0, a, al0, al) = (lanes3(k.a0), lanes3(k.a), lanes3(k.al0), lanes3(k.al));
                    for l in (0..m).filter(|&l| x.counted.is_none_or(|c| c[i0 + l])) {
                        let i = i0 + l;
                        let (inertia, t) = if ROT {
                            (x.inertia[i], x.torque[i])
                        } else {
                            ([0.0; 3], [0.0; 3])
                        };
                        let point = Predicted {
                            m: x.mass[i],
                            inertia,
                            blocked: blocked[l],
                            f: x.force[i],
                            t,
                            v_old: at(&v_old, l),
                            w_old: at(&w_old, l),
                            v: at(&vn, l),
                            w: at(&wn, l),
                            k: Kick {
                                a0: at(&a0, l),
                                a: at(&a, l),
                                al0: at(&al0, l),
                                al: at(&al, l),
                            },
                        };
                        self.book::<ROT>(&point, rep);
                    }
                }
            }
            if phase != Phase::Predict {
                let mut xs = T::load3(&pos[here.clone()]);
                self.drift(&mut xs, &v);
                self.check(&xs, &v, &w, i0, m, x.ref_pos, rep);
                T::store3(xs, &mut pos[here.clone()]);
            }
            T::store3(v, &mut vel[here.clone()]);
            if ROT {
                T::store3(w, &mut ang_vel[here]);
            }
        }
    }

    /// a0·(1 − λ·sign(a0·(v + a0·dt/2))) (a0 without damping).
    #[inline(always)]
    fn damped<T: Real>(&self, a0: T, v: T) -> T {
        if self.damping != 0.0 {
            let s = sign(a0 * (v + T::splat(0.5 * self.kick_step()) * a0));
            a0 * (T::splat(1.0) - T::splat(self.damping) * s)
        } else {
            a0
        }
    }

    /// v_{n+½} (and ω) of the lanes' points from their forces; `free`: where each DOF is
    /// free (None: every DOF of every lane). Returns the accelerations.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn kick<T: Real, const ROT: bool>(
        &self,
        v: &mut [T; 3],
        w: &mut [T; 3],
        m: T,
        inertia: [T; 3],
        free: Option<[T::Mask; 6]>,
        f: [T; 3],
        t: [T; 3],
    ) -> Kick<T> {
        let dt = T::splat(self.kick_step());
        let g = self.gravity.map(T::splat);
        // the accelerations of every DOF, free or not, then the free ones applied
        let a0 = [f[0] / m + g[0], f[1] / m + g[1], f[2] / m + g[2]];
        let a = [
            self.damped(a0[0], v[0]),
            self.damped(a0[1], v[1]),
            self.damped(a0[2], v[2]),
        ];
        let (al0, al) = if ROT {
            let al0 = [t[0] / inertia[0], t[1] / inertia[1], t[2] / inertia[2]];
            let al = [
                self.damped(al0[0], w[0]),
                self.damped(al0[1], w[1]),
                self.damped(al0[2], w[2]),
            ];
            (al0, al)
        } else {
            ([T::splat(0.0); 3], [T::splat(0.0); 3])
        };
        let apply = |dof: usize, x: T, dx: T| match free {
            Some(free) => T::select(free[dof], x + dx, x),
            None => x + dx,
        };
        for k in 0..3 {
            v[k] = apply(k, v[k], dt * a[k]);
            if ROT {
                w[k] = apply(3 + k, w[k], dt * al[k]);
            }
        }
        Kick { a0, a, al0, al }
    }

    /// [`Self::book`] for `m` points `i0..` with no blocked DOF, [`Lanes::N`] at a time: the
    /// terms computed on the lanes by the same operations, then added point by point in point
    /// order (the same bits as one point at a time).
    #[inline(always)]
    fn book_free<T: Lanes, const ROT: bool>(
        &self,
        p: &Booked<T>,
        i0: usize,
        m: usize,
        counted: Option<&[bool]>,
        rep: &mut ChunkReport,
    ) {
        let (h, half) = (T::splat(self.kick_step()), T::splat(0.5));
        let Booked {
            m: mass,
            inertia,
            f,
            t,
            v_old,
            w_old,
            v,
            w,
            k: Kick { a0, a, al0, al },
        } = *p;
        // c·½·x·h per DOF: the work of the forces c over half a step at speeds x, in the
        // leapfrog's quadrature (module doc) (loops: as closures, LLVM left them uninlined,
        // outside the caller's AVX2 code)
        let mut damp = [[F8::default(); 3]; 2];
        let mut grav = [[F8::default(); 3]; 2];
        let mut rot = [[F8::default(); 3]; 2];
        let mut pair = [[F8::default(); 3]; 2];
        let mut turn = [[F8::default(); 3]; 2];
        for d in 0..3 {
            let drag = mass * (a[d] - a0[d]);
            let weight = mass * T::splat(self.gravity[d]);
            for (n, x) in [v_old[d], v[d]].into_iter().enumerate() {
                (drag * half * x * h).store(&mut damp[n][d], 0);
                (weight * half * x * h).store(&mut grav[n][d], 0);
                (f[d] * half * x * h).store(&mut pair[n][d], 0);
            }
            if ROT {
                let spin = inertia[d] * (al[d] - al0[d]);
                for (n, x) in [w_old[d], w[d]].into_iter().enumerate() {
                    (spin * half * x * h).store(&mut rot[n][d], 0);
                    (t[d] * half * x * h).store(&mut turn[n][d], 0);
                }
            }
        }
        let [damp, damp_fwd] = damp;
        let [grav, grav_fwd] = grav;
        let [rot, rot_fwd] = rot;
        let [pair, pair_fwd] = pair;
        let [turn, turn_fwd] = turn;
        let (mut kin, mut kin_rot) = (F8::default(), F8::default());
        (half * mass * (v_old[0] * v[0] + v_old[1] * v[1] + v_old[2] * v[2])).store(&mut kin, 0);
        if ROT {
            (half
                * (inertia[0] * w_old[0] * w[0]
                    + inertia[1] * w_old[1] * w[1]
                    + inertia[2] * w_old[2] * w[2]))
                .store(&mut kin_rot, 0);
        }
        for l in (0..m).filter(|&l| counted.is_none_or(|c| c[i0 + l])) {
            for d in 0..3 {
                rep.damping -= damp[d].0[l];
                rep.damping_fwd -= damp_fwd[d].0[l];
                rep.gravity_work += grav[d].0[l];
                rep.gravity_fwd += grav_fwd[d].0[l];
                rep.pair_work += pair[d].0[l];
                rep.pair_fwd += pair_fwd[d].0[l];
                if ROT {
                    rep.damping -= rot[d].0[l];
                    rep.damping_fwd -= rot_fwd[d].0[l];
                    rep.pair_work += turn[d].0[l];
                    rep.pair_fwd += turn_fwd[d].0[l];
                }
            }
            rep.kinetic_trans += kin.0[l];
            if ROT {
                rep.kinetic_rot += kin_rot.0[l];
            }
        }
    }

    /// Adds the energy terms of one point's predict phase to `rep`.
    fn book<const ROT: bool>(&self, p: &Predicted, rep: &mut ChunkReport) {
        let h = self.kick_step();
        let Predicted {
            m,
            inertia,
            blocked,
            f,
            t,
            v_old,
            w_old,
            v,
            w,
            k: Kick { a0, a, al0, al },
        } = *p;
        for k in 0..3 {
            let free = blocked & (DOF_X << k) == 0;
            if free {
                rep.damping -= m * (a[k] - a0[k]) * 0.5 * v_old[k] * h;
                rep.damping_fwd -= m * (a[k] - a0[k]) * 0.5 * v[k] * h;
                rep.gravity_work += m * self.gravity[k] * 0.5 * v_old[k] * h;
                rep.gravity_fwd += m * self.gravity[k] * 0.5 * v[k] * h;
            } else if v[k] != 0.0 {
                rep.imposed_work -= f[k] * 0.5 * v_old[k] * h;
                rep.imposed_fwd -= f[k] * 0.5 * v[k] * h;
            }
            rep.pair_work += f[k] * 0.5 * v_old[k] * h;
            rep.pair_fwd += f[k] * 0.5 * v[k] * h;
            if !ROT {
                continue;
            }
            if blocked & (DOF_X << (3 + k)) == 0 {
                rep.damping -= inertia[k] * (al[k] - al0[k]) * 0.5 * w_old[k] * h;
                rep.damping_fwd -= inertia[k] * (al[k] - al0[k]) * 0.5 * w[k] * h;
            } else if w[k] != 0.0 {
                rep.imposed_work -= t[k] * 0.5 * w_old[k] * h;
                rep.imposed_fwd -= t[k] * 0.5 * w[k] * h;
            }
            rep.pair_work += t[k] * 0.5 * w_old[k] * h;
            rep.pair_fwd += t[k] * 0.5 * w[k] * h;
        }
        rep.kinetic_trans += 0.5 * m * (v_old[0] * v[0] + v_old[1] * v[1] + v_old[2] * v[2]);
        if ROT {
            rep.kinetic_rot += 0.5
                * (inertia[0] * w_old[0] * w[0]
                    + inertia[1] * w_old[1] * w[1]
                    + inertia[2] * w_old[2] * w[2]);
        }
    }

    /// x_{n+1} = x_n + v_{n+½}·dt.
    #[inline(always)]
    fn drift<T: Real>(&self, x: &mut [T; 3], v: &[T; 3]) {
        let dt = T::splat(self.dt);
        for k in 0..3 {
            x[k] = x[k] + v[k] * dt;
        }
    }

    /// The largest squared displacement from `ref_pos` of the first `m` lanes' points `i0..`
    /// (those it holds), and the first non-finite position or velocity among them, in point
    /// order.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn check<T: Lanes>(
        &self,
        x: &[T; 3],
        v: &[T; 3],
        w: &[T; 3],
        i0: usize,
        m: usize,
        ref_pos: &[V3],
        rep: &mut ChunkReport,
    ) {
        let held = ref_pos.len().saturating_sub(i0).min(m);
        if held > 0 {
            let d2 = lanes(norm2(sub(*x, T::load3(&ref_pos[i0..i0 + held]))));
            for d2 in &d2.0[..held] {
                rep.max_disp2 = rep.max_disp2.max(*d2);
            }
        }
        let sum = x[0] + x[1] + x[2] + v[0] + v[1] + v[2] + w[0] + w[1] + w[2];
        let finite = sum.lt(T::splat(f64::INFINITY)) & sum.gt(T::splat(f64::NEG_INFINITY));
        let bad = T::bits(!finite) & ((1u16 << m) - 1) as u8;
        if bad == 0 || rep.bad.is_some() {
            return;
        }
        let (x, v, w) = (lanes3(*x), lanes3(*v), lanes3(*w));
        for l in (0..m).filter(|l| bad >> l & 1 != 0) {
            let fields = [("position", &x), ("velocity", &v), ("angular velocity", &w)];
            for (field, val) in fields.map(|(f, a)| (f, at(a, l))) {
                if let Some(bad) = val.iter().find(|c| !c.is_finite()) {
                    rep.bad = Some((i0 + l, field, *bad));
                    return;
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
    /// Principal moments of inertia and torques (empty for points without rotations).
    inertia: &'a [V3],
    torque: &'a [V3],
    ref_pos: &'a [V3],
    counted: Option<&'a [bool]>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::kinematics::{Rotations, DOF_ALL};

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

    /// Masses and inertias of `n` test points, and a damped leapfrog with gravity that tracks
    /// energy.
    fn masses_and_leapfrog(n: usize) -> (Vec<f64>, Vec<V3>, Leapfrog) {
        let mass: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + (i % 7) as f64)).collect();
        let inertia = mass.iter().map(|m| [1e-7 * m; 3]).collect();
        let lf = Leapfrog {
            dt: 1e-5,
            dt_prev: 1e-5,
            gravity: [0.0, 0.0, -9.81],
            damping: 0.2,
            track_energy: true,
        };
        (mass, inertia, lf)
    }

    fn sweep(
        phases: &[Phase],
        rot: bool,
        blocked: &[u8],
    ) -> (Vec<V3>, Vec<V3>, Vec<V3>, Vec<ChunkReport>) {
        let n = blocked.len();
        let [mut pos, mut vel, mut ang, force, torque, _] = points(n);
        let (mass, inertia, lf) = masses_and_leapfrog(n);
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

    /// The terms of a report, as bits.
    fn report_bits(r: &ChunkReport) -> [u64; 9] {
        [
            r.kinetic_trans,
            r.kinetic_rot,
            r.gravity_work,
            r.damping,
            r.imposed_work,
            r.gravity_fwd,
            r.damping_fwd,
            r.imposed_fwd,
            r.max_disp2,
        ]
        .map(f64::to_bits)
    }

    /// A whole step of the points of [`sweep`], chunk by chunk on lanes `T` (`None`: one point
    /// at a time on f64, with the same kick, booking and drift).
    fn whole_step<T: Lanes>(
        lanes: bool,
        rot: bool,
        blocked: &[u8],
    ) -> (Vec<V3>, Vec<V3>, Vec<V3>, Vec<ChunkReport>) {
        let n = blocked.len();
        let [mut pos, mut vel, mut ang, force, torque, _] = points(n);
        let (mass, inertia, lf) = masses_and_leapfrog(n);
        let ref_pos = pos.clone();
        let counted: Vec<bool> = (0..n).map(|i| i % 5 != 1).collect();
        let (inertia_r, torque_r): (&[V3], &[V3]) =
            if rot { (&inertia, &torque) } else { (&[], &[]) };
        let x = Fixed {
            mass: &mass,
            blocked,
            force: &force,
            inertia: inertia_r,
            torque: torque_r,
            ref_pos: &ref_pos,
            counted: Some(&counted),
        };
        let mut reports = vec![ChunkReport::default(); n.div_ceil(CHUNK)];
        let no_ang: &mut [V3] = &mut [];
        for (ch, rep) in reports.iter_mut().enumerate() {
            let r = ch * CHUNK..((ch + 1) * CHUNK).min(n);
            let c = Chunk {
                first: r.start,
                pos: &mut pos[r.clone()],
                vel: &mut vel[r.clone()],
                ang_vel: if rot {
                    &mut ang[r.clone()]
                } else {
                    &mut no_ang[..]
                },
                rep,
            };
            if lanes {
                if rot {
                    lf.chunk::<T, true>(Phase::Whole, c, &x);
                } else {
                    lf.chunk::<T, false>(Phase::Whole, c, &x);
                }
                continue;
            }
            for k in 0..c.pos.len() {
                let i = c.first + k;
                let (mut v, v_old) = (c.vel[k], c.vel[k]);
                let mut w = if rot { c.ang_vel[k] } else { [0.0; 3] };
                let w_old = w;
                let b = blocked[i];
                let free = (b != 0).then(|| std::array::from_fn(|d| b >> d & 1 == 0));
                let (t, inertia) = if rot {
                    (torque[i], inertia[i])
                } else {
                    ([0.0; 3], [0.0; 3])
                };
                let kick = if rot {
                    lf.kick::<f64, true>(&mut v, &mut w, mass[i], inertia, free, force[i], t)
                } else {
                    lf.kick::<f64, false>(&mut v, &mut w, mass[i], inertia, free, force[i], t)
                };
                if counted[i] {
                    let p = Predicted {
                        m: mass[i],
                        inertia,
                        blocked: b,
                        f: force[i],
                        t,
                        v_old,
                        w_old,
                        v,
                        w,
                        k: kick,
                    };
                    if rot {
                        lf.book::<true>(&p, c.rep);
                    } else {
                        lf.book::<false>(&p, c.rep);
                    }
                }
                lf.drift(&mut c.pos[k], &v);
                c.rep.max_disp2 = c.rep.max_disp2.max(norm2(sub(c.pos[k], ref_pos[i])));
                c.vel[k] = v;
                if rot {
                    c.ang_vel[k] = w;
                }
            }
        }
        (pos, vel, ang, reports)
    }

    /// The whole step of the points `blocked` on the lanes of every instruction set against
    /// one point at a time: the same bits of every state and report; returns the first report.
    fn lanes_against_one_point(rot: bool, blocked: &[u8]) -> ChunkReport {
        let want = whole_step::<F8>(false, rot, blocked);
        let mut runs = vec![whole_step::<F8>(true, rot, blocked)];
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2
            runs.push(unsafe { avx2_step(rot, blocked) });
        }
        for got in &runs {
            assert_eq!(bits(&got.0), bits(&want.0), "positions");
            assert_eq!(bits(&got.1), bits(&want.1), "velocities");
            assert_eq!(bits(&got.2), bits(&want.2), "angular velocities");
            for (a, b) in got.3.iter().zip(&want.3) {
                assert_eq!(report_bits(a), report_bits(b));
            }
        }
        want.3[0]
    }

    #[test]
    fn lanes_give_the_bits_of_one_point_at_a_time_on_every_instruction_set() {
        // a short last group, blocked DOFs of every kind mixed within groups
        let n = 2 * CHUNK + 7;
        let blocked: Vec<u8> = (0..n)
            .map(|i| [0, 0, 0, 0b100, 0b111000, DOF_ALL, 0, 0b1, 0, 0, 0][i % 11])
            .collect();
        for rot in [true, false] {
            let r = lanes_against_one_point(rot, &blocked);
            assert!(r.damping != 0.0 && r.imposed_work != 0.0 && r.max_disp2 > 0.0);
            assert_eq!(r.kinetic_rot != 0.0, rot);
        }
    }

    #[test]
    fn free_points_book_their_energy_on_the_lanes_with_the_same_bits() {
        // no blocked DOF: every group of every instruction set books its terms on the lanes
        let blocked = vec![0; 2 * CHUNK + 7];
        for rot in [true, false] {
            let r = lanes_against_one_point(rot, &blocked);
            assert!(r.damping != 0.0 && r.gravity_work != 0.0 && r.kinetic_trans != 0.0);
            assert_eq!(r.imposed_work, 0.0);
            assert_eq!(r.kinetic_rot != 0.0, rot);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx")]
    unsafe fn avx2_step(
        rot: bool,
        blocked: &[u8],
    ) -> (Vec<V3>, Vec<V3>, Vec<V3>, Vec<ChunkReport>) {
        whole_step::<crate::core::lanes::avx::A4>(true, rot, blocked)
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
