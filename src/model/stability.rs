//! The stability check every [`crate::scene::Settings::check_interval`] steps: the guards
//! against blow-ups that stay finite ([`crate::scene::Guards`]: energy created, speed,
//! overlap), then the time-step policy on the new estimate of dt_crit
//! ([`crate::scene::DtPolicy`]). A serial run checks its own health; a distributed run
//! combines the ranks' reports ([`Health::worse`]) and sums their energies first, so that
//! every rank takes the same decision.
//!
//! The checks follow a schedule ([`CheckSchedule`]): every `check_interval` steps while the
//! stiffness is steady; when dt_crit fell far enough between two checks that the dt in use
//! passed the policy's limit (safety·dt_crit when adapting, dt_crit when stopping), the
//! interval halves (down to 1) so that a forming heap is followed closely; it doubles back
//! (up to `check_interval`) once dt_crit moves by less than 5 % between checks. A contact
//! that forms between two checks can stiffen a DE's rows at once (one contact more on a DE
//! with one lowers its dt_crit by 1 − 1/√2 = 29 %): the dt in use then exceeds its limit until
//! the next check, which the largest ratio met at the checks shows
//! ([`super::Clock::worst_ratio`]). The schedule depends on the run's dt_crit only, so it is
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

    /// The guards, then the time-step policy, on `h` (the run's health) and `energy` (the
    /// run's accounts); `allow_unstable` lifts the time-step limit of [`DtPolicy::Stop`], not
    /// the guards. An error names the guard, the step, the time and the ids.
    pub fn check(&mut self, h: &Health, energy: &Energy, allow_unstable: bool) -> Result<()> {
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
                        "{created:.6e} J created since the start ({:.3e} of the largest energy term, {scale:.6e} J); the fastest DE: id {} at {:.6e} m/s",
                        created / scale, h.fastest.id, h.fastest.speed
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
                    "DE id {} moves at {:.6e} m/s, beyond the scene's bound {bound:.6e} m/s (wave, initial and imposed speeds {:.6e} m/s + |g|·t)",
                    f.id, f.speed, self.speed_scale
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
        let c = &mut self.clock;
        let safety = c.safety();
        let limit = match c.policy {
            DtPolicy::Adapt => safety,
            DtPolicy::Stop => 1.0,
        };
        let (dt_used, crit_before) = (c.dt, c.dt_crit);
        c.dt_crit = h.dt_crit;
        c.worst_ratio = c.worst_ratio.max(dt_used / h.dt_crit);
        match c.policy {
            DtPolicy::Adapt if h.dt_crit.is_finite() => {
                let target = safety * h.dt_crit;
                if !(c.dt <= target && c.dt >= LOW * target) {
                    let dt = if c.dt > target {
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
        // the schedule: sooner when dt passed its limit, later when dt_crit is steady
        let fall = 1.0 - h.dt_crit / crit_before;
        let max = self.settings.check_interval.max(1);
        let s = &mut c.checks;
        s.every = if dt_used > limit * h.dt_crit {
            (s.every / 2).max(1)
        } else if fall.abs() < STEADY {
            (2 * s.every).min(max)
        } else {
            s.every.min(max)
        };
        s.next = step + s.every;
        Ok(())
    }
}
