//! The stability check between a step's forces and its advance: the guards against blow-ups
//! that stay finite ([`crate::scene::Guards`]: energy created, speed, overlap), then the
//! time-step policy on the new estimate of dt_crit ([`crate::scene::DtPolicy`]). A serial run
//! checks its own health; a distributed run combines the ranks' reports ([`Health::worse`])
//! and sums their energies first, so that every rank takes the same decision.
//!
//! A check comes on a schedule ([`CheckSchedule`]: every `check_interval` steps while the
//! stiffness is steady), or at once from the tripwire ([`Model::tripwire`]): at every step
//! where a contact formed, the critical time step of the points that gained one
//! ([`Model::formed_dt_crit`], from their own springs) is compared with the dt in use, and a dt
//! past the policy's limit (safety·dt_crit when adapting, dt_crit when stopping) calls the
//! check before the step is integrated. A contact that forms can stiffen a DE's rows at once
//! (one contact more on a DE with one lowers its dt_crit by 1 − 1/√2 = 29 %); the other rows
//! change only as the springs' directions and lever arms drift, which the scheduled checks
//! follow: their interval halves (down to 1) when one finds dt past its limit without a
//! contact having formed, and doubles back (up to `check_interval`) once dt_crit moves by less
//! than 5 % between checks. [`super::Clock::worst_ratio`] keeps the largest dt/dt_crit of the
//! steps (at each check and each tripwire). All of it depends on the run's state only, so it is
//! the same at any rank count, and it travels with checkpoints and decompositions.

use super::Model;
use crate::core::error::{FracasError, Result};
use crate::scene::DtPolicy;
use crate::state::energy::Energy;
use crate::system::Health;

/// The band of [`DtPolicy::Adapt`]: dt stays while within [LOW, 1]·safety·dt_crit; above, it
/// is cut to SET·safety·dt_crit at once; below, it rises towards that by at most a factor
/// RISE per check (a dt_crit that rises is often a collision ending, and the next one would
/// find dt too long).
const LOW: f64 = 0.8;
const SET: f64 = 0.9;
const RISE: f64 = 1.1;
/// dt_crit is steady when it changed by less than this between two checks [-].
const STEADY: f64 = 0.05;

/// When the next stability check comes, and the interval in use (≤ `check_interval`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CheckSchedule {
    /// Step that begins with the next check.
    pub next: u64,
    /// Steps between checks now.
    pub every: u64,
}

impl CheckSchedule {
    /// The schedule of a run starting at step 0: every `interval` steps.
    pub fn start(interval: u64) -> CheckSchedule {
        let every = interval.max(1);
        CheckSchedule { next: every, every }
    }
}

impl Model {
    /// The speed no point may exceed now, tolerance apart: the wave, initial and imposed
    /// speeds of the scene ([`Model::speed_scale`]) + |g|·t [m/s].
    pub fn speed_bound(&self) -> f64 {
        self.speed_scale + crate::core::vec3::norm2(self.settings.gravity).sqrt() * self.clock.time
    }

    /// Whether the coming step starts with a stability check.
    pub fn check_due(&self) -> bool {
        self.clock.step > 0 && self.clock.step >= self.clock.checks.next
    }

    /// The guards (energy, speed, overlap, a collapsing finite element), then the time-step
    /// policy, on `h` (the run's health after the step's force stages) and `energy` (the run's
    /// accounts); `allow_unstable` lifts the time-step limit
    /// of [`DtPolicy::Stop`], not the guards; `tripped`: the check comes from
    /// [`Model::tripwire`] (the schedule stays, and the next scheduled check still comes). An
    /// error names the guard, the step, the time and the ids.
    pub fn check(
        &mut self,
        h: &Health,
        energy: &Energy,
        allow_unstable: bool,
        tripped: bool,
    ) -> Result<()> {
        let g = self.settings.guards;
        let (step, time) = (self.clock.step, self.clock.time);
        let trip = |guard: &str, tolerance: f64, detail: String| FracasError::Guard {
            guard: guard.into(),
            step,
            time,
            detail,
            tolerance,
        };
        if self.track_energy && energy.started {
            let created = energy.created();
            // the scale: the largest energy term, at least 1e-12 of the scene's ½·M·c² (a
            // scene at rest holds round-off energies only)
            let scale = energy.scale().max(self.energy_floor);
            if created > g.energy * scale {
                return Err(trip(
                    "energy",
                    g.energy,
                    format!(
                        "{created:.6e} J created since the start ({:.3e} of the largest energy term, {scale:.6e} J); the fastest point: {} id {} at {:.6e} m/s",
                        created / scale, h.fastest.body(), h.fastest.id, h.fastest.speed
                    ),
                ));
            }
        }
        let bound = g.speed * self.speed_bound();
        let f = h.fastest;
        if f.speed > bound {
            return Err(trip(
                "speed",
                g.speed,
                format!(
                    "{} id {} moves at {:.6e} m/s, beyond the scene's bound {bound:.6e} m/s (wave, initial and imposed speeds {:.6e} m/s + |g|·t)",
                    f.body(), f.id, f.speed, self.speed_scale
                ),
            ));
        }
        let d = h.deepest;
        if d.fraction > g.overlap {
            let partner = if d.wall { "wall" } else { "DE" };
            return Err(trip(
                "overlap",
                g.overlap,
                format!(
                    "DE id {} and {partner} id {} overlap by {:.4} of the smaller radius",
                    d.id, d.partner, d.fraction
                ),
            ));
        }
        if let Some(e) = self.fe.collapsing(h.dt_crit, step, time) {
            return Err(e);
        }
        let limit = self.dt_limit();
        let due = self.check_due();
        let c = &mut self.clock;
        let safety = c.safety();
        let (dt_used, crit_before) = (c.dt, c.dt_crit);
        c.dt_crit = h.dt_crit;
        match c.policy {
            DtPolicy::Adapt if h.dt_crit.is_finite() => {
                let target = safety * h.dt_crit;
                // a tripped check leaves dt at most SET·target: the finite elements' tripwire
                // bounds dt_crit from below, so dt at its limit would trip it again at the
                // next step of any deformation (the DEs' trips cut to SET·target anyway)
                let headroom = tripped && c.dt > SET * target;
                if headroom || !(c.dt <= target && c.dt >= LOW * target) {
                    let dt = if c.dt > SET * target {
                        SET * target
                    } else {
                        (SET * target).min(RISE * c.dt)
                    };
                    log::info!(
                        "step {step}: dt {:e} s -> {dt:e} s (dt_crit {:e} s)",
                        c.dt,
                        h.dt_crit
                    );
                    c.dt = dt;
                    self.settings.dt = Some(c.dt);
                }
            }
            DtPolicy::Stop if c.dt > h.dt_crit && !allow_unstable => {
                return Err(FracasError::TimeStep {
                    step,
                    dt: c.dt,
                    dt_crit: h.dt_crit,
                });
            }
            _ => {}
        }
        // the ratio of the step about to be made; unless a contact formed at this step tripped
        // the check, the dt in use up to here met about the same stiffness (one step's drift
        // of the springs' directions apart)
        let met = if tripped { c.dt } else { dt_used.max(c.dt) };
        c.worst_ratio = c.worst_ratio.max(met / h.dt_crit);
        if due {
            // the schedule: sooner when dt passed its limit without a contact forming, later
            // when dt_crit is steady
            let fall = 1.0 - h.dt_crit / crit_before;
            let max = self.settings.check_interval.max(1);
            let s = &mut c.checks;
            s.every = if !tripped && dt_used > limit * h.dt_crit {
                (s.every / 2).max(1)
            } else if fall.abs() < STEADY {
                (2 * s.every).min(max)
            } else {
                s.every.min(max)
            };
            s.next = step + s.every;
        }
        Ok(())
    }

    /// The policy's limit on dt/dt_crit: dt_safety when adapting, 1 when stopping [-].
    pub fn dt_limit(&self) -> f64 {
        match self.clock.policy {
            DtPolicy::Adapt => self.clock.safety(),
            DtPolicy::Stop => 1.0,
        }
    }

    /// The tripwire between two checks, after the step's force stages: whether the dt in use
    /// exceeds the policy's limit on `formed` ([`Model::formed_dt_crit`], the critical time
    /// step of the points whose stiffness rose at this step; None: none did), so that a
    /// stability check must come before the step is integrated. Else the ratio is the largest
    /// of the step's, recorded ([`super::Clock::worst_ratio`]). `allow_unstable` under
    /// [`DtPolicy::Stop`] leaves no limit to keep (the ratio is still recorded).
    pub fn tripwire(&mut self, formed: Option<f64>, allow_unstable: bool) -> bool {
        let Some(bound) = formed else {
            return false;
        };
        let ratio = self.clock.dt / bound;
        let free = allow_unstable && self.clock.policy == DtPolicy::Stop;
        if ratio > self.dt_limit() && !free {
            return true;
        }
        self.clock.worst_ratio = self.clock.worst_ratio.max(ratio);
        false
    }
}
