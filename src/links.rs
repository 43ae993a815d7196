//! The cohesive links of a scene: created once at t = 0 between concrete DEs within the
//! interaction range, evaluated every step by [`crate::laws::concrete::cohesive_link`], never
//! created again. A broken link stays in the list, marked (its slot then contributes an exact
//! zero), so the per-DE sums keep their order and bits; damage per DE is broken / initial links,
//! and every rupture is logged as a [`Crack`].

use crate::laws::concrete::{cohesive_link, LinkEnergy, LinkLaw, LinkParams, LinkState, Rupture};
use crate::laws::contact::{Bodies, PairForce};
use crate::neighbour::{NeighbourList, CHUNK};
use crate::scene::{ConcreteMat, Material, Spheres};
use crate::vec3::{add, norm2, scale, sub, V3};
use rayon::prelude::*;

/// One rupture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crack {
    /// Step at which the link broke.
    pub step: u64,
    /// Time [s].
    pub time: f64,
    /// Body ids of the two DEs.
    pub ids: [u64; 2],
    /// Tension or shear (sliding when it broke).
    pub mode: Rupture,
    /// Midpoint of the two centres [m].
    pub position: V3,
}

/// The link store (field-per-array, parallel to `pairs`) and its per-DE views.
#[derive(Debug, Default)]
pub struct Links {
    /// Sphere rows (i < j), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// Constants per link.
    pub params: Vec<LinkParams>,
    /// Material-pair constants per link.
    pub law: Vec<LinkLaw>,
    /// History per link.
    pub state: Vec<LinkState>,
    /// Per-step force slots (what body 2 receives: −f, torque a2·c).
    pub out: Vec<PairForce>,
    /// Links of DE i as body 1 (pairs sorted by first row): own_start[i]..own_start[i + 1].
    pub own_start: Vec<u32>,
    /// Force and torque DE i receives from its links as body 1 at the last evaluation, summed
    /// in link order.
    pub own_sum: Vec<[V3; 2]>,
    /// Links of DE i as body 2, in link order: incoming[incoming_start[i]..incoming_start[i + 1]].
    pub incoming_start: Vec<u32>,
    /// See `incoming_start`.
    pub incoming: Vec<u32>,
    /// Links per DE at t = 0.
    pub initial: Vec<u32>,
    /// Broken links per DE.
    pub broken: Vec<u32>,
    /// Rupture log, in order.
    pub cracks: Vec<Crack>,
    /// Intact links.
    pub intact: usize,
    chunk: Vec<(LinkEnergy, u64, Vec<(u32, Rupture)>)>,
}

/// Mean of two concrete materials, field by field (the same material gives itself).
fn blend(a: &ConcreteMat, b: &ConcreteMat) -> ConcreteMat {
    if a == b {
        return a.clone();
    }
    let m = |x: f64, y: f64| 0.5 * (x + y);
    ConcreteMat {
        name: format!("{}+{}", a.name, b.name),
        young: m(a.young, b.young),
        poisson: m(a.poisson, b.poisson),
        density: m(a.density, b.density),
        alpha: m(a.alpha, b.alpha),
        beta: m(a.beta, b.beta),
        gamma: m(a.gamma, b.gamma),
        tensile_strength: m(a.tensile_strength, b.tensile_strength),
        cohesion: m(a.cohesion, b.cohesion),
        friction_angle: m(a.friction_angle, b.friction_angle),
        softening: m(a.softening, b.softening),
        residual_friction_angle: m(a.residual_friction_angle, b.residual_friction_angle),
        interaction_range: a.interaction_range.min(b.interaction_range),
    }
}

/// Constants of a link between materials `a`, `b` (radii ra, rb) at distance `d` [m].
pub fn link_constants(
    a: &ConcreteMat,
    ra: f64,
    b: &ConcreteMat,
    rb: f64,
    d: f64,
) -> (LinkParams, LinkLaw) {
    let c = blend(a, b);
    let s_int = std::f64::consts::PI * ra.min(rb).powi(2);
    let (kn, ks) = c.stiffness(s_int, d);
    (
        LinkParams {
            kn,
            ks,
            d_init: d,
            tension: s_int * c.tensile_strength,
            cohesion: s_int * c.cohesion,
        },
        LinkLaw {
            tan_phi_i: c.friction_angle.tan(),
            zeta: c.softening,
        },
    )
}

impl Links {
    /// Links of a scene at t = 0: concrete pairs with D ≤ γ_int·(Ra + Rb) (γ_int the smaller of
    /// the two materials').
    pub fn create(s: &Spheres, mats: &[Material]) -> Links {
        let concrete = |i: usize| match &mats[s.material[i] as usize] {
            Material::Concrete(c) => Some(c),
            _ => None,
        };
        let range = mats
            .iter()
            .filter_map(|m| {
                if let Material::Concrete(c) = m {
                    Some(c.interaction_range)
                } else {
                    None
                }
            })
            .fold(0.0, f64::max);
        let mut links = Links::default();
        if range > 0.0 {
            let mut nl = NeighbourList::new(0.0, range);
            nl.build(&s.pos, &s.radius, &[]);
            for &[i, j] in &nl.pairs {
                let (iu, ju) = (i as usize, j as usize);
                let (Some(a), Some(b)) = (concrete(iu), concrete(ju)) else {
                    continue;
                };
                let d = norm2(sub(s.pos[ju], s.pos[iu])).sqrt();
                if d == 0.0
                    || d > a.interaction_range.min(b.interaction_range)
                        * (s.radius[iu] + s.radius[ju])
                {
                    continue;
                }
                let (p, law) = link_constants(a, s.radius[iu], b, s.radius[ju], d);
                links.push([i, j], p, law, LinkState::new(&p));
            }
        }
        links.index(s.len());
        links
    }

    /// Appends a link (call [`Links::index`] after the last).
    pub fn push(&mut self, pair: [u32; 2], p: LinkParams, law: LinkLaw, state: LinkState) {
        self.pairs.push(pair);
        self.params.push(p);
        self.law.push(law);
        self.state.push(state);
    }

    /// Builds the per-DE views and counts for `n` DEs.
    pub fn index(&mut self, n: usize) {
        debug_assert!(
            self.pairs.windows(2).all(|w| w[0] < w[1]),
            "links sorted by rows"
        );
        self.out = vec![PairForce::default(); self.pairs.len()];
        self.own_sum = vec![[[0.0; 3]; 2]; n];
        self.initial = vec![0; n];
        self.broken = vec![0; n];
        self.own_start = vec![0; n + 1];
        self.incoming_start = vec![0; n + 1];
        for (&[i, j], st) in self.pairs.iter().zip(&self.state) {
            self.own_start[i as usize + 1] += 1;
            self.incoming_start[j as usize + 1] += 1;
            for b in [i, j] {
                self.initial[b as usize] += 1;
                if st.broken {
                    self.broken[b as usize] += 1;
                }
            }
        }
        for i in 0..n {
            self.own_start[i + 1] += self.own_start[i];
            self.incoming_start[i + 1] += self.incoming_start[i];
        }
        self.incoming = vec![0; self.pairs.len()];
        let mut fill: Vec<u32> = self.incoming_start[..n].to_vec();
        for (k, &[_, j]) in self.pairs.iter().enumerate() {
            self.incoming[fill[j as usize] as usize] = k as u32;
            fill[j as usize] += 1;
        }
        self.intact = self.state.iter().filter(|s| !s.broken).count();
    }

    /// Number of links (intact or broken).
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// No link at all.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Damage of each DE: broken / initial links (0 for a DE that had none).
    pub fn damage(&self) -> Vec<f64> {
        self.initial
            .iter()
            .zip(&self.broken)
            .map(|(&i, &b)| if i > 0 { b as f64 / i as f64 } else { 0.0 })
            .collect()
    }

    /// Marks link `k` broken by the user (e.g. a notch); no crack is logged, no energy counted.
    /// Returns whether it was intact.
    pub fn break_link(&mut self, k: usize) -> bool {
        let st = &mut self.state[k];
        if st.broken {
            return false;
        }
        st.broken = true;
        st.fn_last = 0.0;
        st.shear = [0.0; 3];
        for b in self.pairs[k] {
            self.broken[b as usize] += 1;
        }
        self.out[k] = PairForce::default();
        self.intact -= 1;
        true
    }

    /// Evaluates every intact link; returns the energy terms and the links in force, and leaves
    /// the ruptures of this step in order for [`Links::ruptures`]. Work is split by DE: DE i
    /// evaluates its links as body 1 (contiguous: pairs are sorted by rows) and sums what it
    /// receives from them (`own_sum`); what body 2 receives goes to `out`, for
    /// [`Links::add_forces`]. Energies and ruptures are kept per chunk of CHUNK DEs, so that
    /// nothing depends on the thread count. `counted`: the DEs whose links' energies count
    /// (None: all).
    pub fn evaluate(
        &mut self,
        s: &Spheres,
        dt: f64,
        track_energy: bool,
        counted: Option<&[bool]>,
    ) -> (LinkEnergy, u64) {
        let nchunks = self.own_sum.len().div_ceil(CHUNK);
        self.chunk.resize_with(nchunks, Default::default);
        // the links of each chunk of CHUNK DEs
        let (mut params, mut law, mut state, mut out) = (
            &self.params[..],
            &self.law[..],
            &mut self.state[..],
            &mut self.out[..],
        );
        let mut work = Vec::with_capacity(nchunks);
        for (ch, own) in self.own_sum.chunks_mut(CHUNK).enumerate() {
            let i0 = ch * CHUNK;
            let m = (self.own_start[i0 + own.len()] - self.own_start[i0]) as usize;
            let (p, rest_p) = params.split_at(m);
            let (l, rest_l) = law.split_at(m);
            let (st, rest_s) = std::mem::take(&mut state).split_at_mut(m);
            let (o, rest_o) = std::mem::take(&mut out).split_at_mut(m);
            (params, law, state, out) = (rest_p, rest_l, rest_s, rest_o);
            work.push((i0, own, p, l, st, o));
        }
        let (pairs, own_start) = (&self.pairs[..], &self.own_start[..]);
        work.into_par_iter()
            .zip(self.chunk.par_iter_mut())
            .for_each(
                |((i0, own, params, law, state, out), (energy, active, breaks))| {
                    *energy = LinkEnergy::default();
                    *active = 0;
                    breaks.clear();
                    let k0 = own_start[i0] as usize;
                    for (r, sum) in own.iter_mut().enumerate() {
                        let i = i0 + r;
                        let counts = counted.is_none_or(|c| c[i]);
                        let (mut f, mut t) = ([0.0; 3], [0.0; 3]);
                        for k in own_start[i] as usize..own_start[i + 1] as usize {
                            let kl = k - k0;
                            let st = &mut state[kl];
                            if st.broken {
                                continue;
                            }
                            let j = pairs[k][1] as usize;
                            let dv = sub(s.pos[j], s.pos[i]);
                            let d = norm2(dv).sqrt();
                            let nrm = scale(dv, 1.0 / d);
                            let b = Bodies {
                                v1: s.vel[i],
                                w1: s.ang_vel[i],
                                v2: s.vel[j],
                                w2: s.ang_vel[j],
                            };
                            let (pf, e, rupture) = cohesive_link(
                                nrm,
                                d,
                                s.radius[i],
                                s.radius[j],
                                &b,
                                &params[kl],
                                &law[kl],
                                st,
                                dt,
                                track_energy,
                            );
                            f = add(f, pf.f);
                            t = add(t, scale(pf.c, pf.a1));
                            out[kl] = pf;
                            if counts {
                                *energy += e;
                            }
                            match rupture {
                                Some(mode) => breaks.push((k as u32, mode)),
                                None => *active += 1,
                            }
                        }
                        *sum = [f, t];
                    }
                },
            );
        let mut total = LinkEnergy::default();
        let mut active = 0;
        for (e, a, _) in &self.chunk {
            total += *e;
            active += a;
        }
        (total, active)
    }

    /// Adds what DE `i` received from its links at the last evaluation to `f`, `t`: as body 2
    /// (Σ −f, Σ a2·c in link order), then as body 1 (`own_sum`).
    #[inline(always)]
    pub fn add_forces(&self, i: usize, f: &mut V3, t: &mut V3) {
        let (mut fl, mut tl) = ([0.0; 3], [0.0; 3]);
        for &k in
            &self.incoming[self.incoming_start[i] as usize..self.incoming_start[i + 1] as usize]
        {
            let p = &self.out[k as usize];
            fl = sub(fl, p.f);
            tl = add(tl, scale(p.c, p.a2));
        }
        let [fo, to] = self.own_sum[i];
        *f = add(*f, add(fl, fo));
        *t = add(*t, add(tl, to));
    }

    /// Records the ruptures of the last [`Links::evaluate`] (counts, crack log); returns the
    /// pairs that broken, in link order.
    pub fn ruptures(&mut self, s: &Spheres, step: u64, time: f64, out: &mut Vec<[u32; 2]>) {
        out.clear();
        for (_, _, breaks) in &self.chunk {
            for &(k, mode) in breaks {
                let [i, j] = self.pairs[k as usize];
                self.broken[i as usize] += 1;
                self.broken[j as usize] += 1;
                self.intact -= 1;
                let position = scale(add(s.pos[i as usize], s.pos[j as usize]), 0.5);
                self.cracks.push(Crack {
                    step,
                    time,
                    ids: [s.id[i as usize], s.id[j as usize]],
                    mode,
                    position,
                });
                out.push([i, j]);
            }
        }
    }
}
