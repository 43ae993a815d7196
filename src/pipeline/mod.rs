//! The step pipeline: a table of named rules ([`RULES`]), each a stage and the condition on the
//! scene that admits it, evaluated once by [`Pipeline::build`] on the model's facts ("simulate
//! only the effects a scene calls for"); [`Pipeline::step`] then only iterates the stages it
//! kept, in the table's order, and counts each one's calls, items and wall time.
//! [`Pipeline::explain`] prints the table with the verdict of every rule (`fracas check`).
//!
//! The order of a step: reset and neighbour search, the force stages of each subsystem, the
//! gather ([`Pipeline::forces`]); the stability check, made by the caller, which knows then the
//! stiffness the step meets ([`crate::model::Model::tripwire`], [`crate::model::Model::check`];
//! a distributed run makes it over its ranks); integration (one sweep, or predict → velocity
//! corrections → finish when a bridging zone corrects velocities in between), then the
//! end-of-step stages (moving walls) ([`Pipeline::advance`]).

use crate::contact::ContactStage;
use crate::core::error::Result;
use crate::coupling::VelocityCorrection;
use crate::de::DeStage;
use crate::fe::FeStage;
use crate::model::{Model, ModelFacts};
use crate::state::energy::Energy;
use crate::system::{Phase, StepCtx};
use std::fmt::Write;
use std::time::Instant;

/// One stage of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// A force (or end-of-step) stage of the DE subsystem.
    De(DeStage),
    /// A force stage of the FE subsystem.
    Fe(FeStage),
    /// A stage of the DEs' contact with the FE surfaces.
    Contact(ContactStage),
    /// The tripwire, and the stability check when one is due or tripped (items: checks
    /// made), made by the caller between [`Pipeline::forces`] and [`Pipeline::advance`].
    Check,
    /// Central difference of every subsystem's points in one sweep (items: points).
    Integrate,
    /// Velocities v_{n+½} of every subsystem (items: points).
    Predict,
    /// The bridging zones' multipliers correcting the predicted velocities (items: DEs
    /// constrained).
    Bridging,
    /// Positions x_{n+1} of every subsystem (items: points).
    Finish,
}

impl Stage {
    /// Name used in reports and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Stage::De(s) => s.name(),
            Stage::Fe(s) => s.name(),
            Stage::Contact(s) => s.name(),
            Stage::Check => "stability check",
            Stage::Integrate => "integrate",
            Stage::Predict => "predict velocities",
            Stage::Bridging => "bridging multipliers",
            Stage::Finish => "finish positions",
        }
    }
}

/// A stage and the condition on the scene that admits it.
pub struct Rule {
    /// The stage.
    pub stage: Stage,
    /// The condition, in words (reports).
    pub when: &'static str,
    /// The condition.
    pub admits: fn(&ModelFacts) -> bool,
}

fn sphere_contacts(f: &ModelFacts) -> bool {
    f.de.contacts && f.de.spheres >= 2
}

fn wall_contacts(f: &ModelFacts) -> bool {
    f.de.contacts && f.de.spheres >= 1 && f.de.walls >= 1
}

fn points(f: &ModelFacts) -> bool {
    f.de.spheres >= 1 || f.fe.nodes >= 1
}

fn de_forces(f: &ModelFacts) -> bool {
    sphere_contacts(f) || wall_contacts(f) || f.de.links + f.de.beams + f.de.interfaces > 0
}

fn fe_contact(f: &ModelFacts) -> bool {
    f.contact.faces > 0 && (f.de.spheres > 0 || f.contact.fe_fe)
}

/// The rules, in step order. Every material pair has a contact law
/// ([`crate::laws::pair_contact`]), so contacts exist as soon as two bodies can touch; a bond
/// stage exists only if its bonds were made at t = 0.
pub const RULES: &[Rule] = &[
    Rule {
        stage: Stage::De(DeStage::NeighbourSearch),
        when: "contacts on and two bodies (spheres, or a sphere and a wall)",
        admits: |f| sphere_contacts(f) || wall_contacts(f),
    },
    Rule {
        stage: Stage::De(DeStage::SphereContacts),
        when: "contacts on and at least 2 spheres",
        admits: sphere_contacts,
    },
    Rule {
        stage: Stage::De(DeStage::WallContacts),
        when: "contacts on, a sphere and a wall",
        admits: wall_contacts,
    },
    Rule {
        stage: Stage::De(DeStage::CohesiveLinks),
        when: "cohesive links made at t = 0 (concrete DEs within the interaction range)",
        admits: |f| f.de.links > 0,
    },
    Rule {
        stage: Stage::De(DeStage::SteelBeams),
        when: "bars (beam links)",
        admits: |f| f.de.beams > 0,
    },
    Rule {
        stage: Stage::De(DeStage::SteelConcrete),
        when: "steel-concrete links made at t = 0",
        admits: |f| f.de.interfaces > 0,
    },
    Rule {
        stage: Stage::De(DeStage::Gather),
        when: "a DE force stage above, or DEs in contact with FE surfaces",
        admits: |f| de_forces(f) || (fe_contact(f) && f.de.spheres > 0),
    },
    Rule {
        stage: Stage::Fe(FeStage::Elements),
        when: "finite elements",
        admits: |f| f.fe.elements > 0,
    },
    Rule {
        stage: Stage::Fe(FeStage::Gather),
        when: "finite elements",
        admits: |f| f.fe.elements > 0,
    },
    Rule {
        stage: Stage::Contact(ContactStage::Detect),
        when: "FE surfaces with contact, meeting DEs or FE surfaces",
        admits: fe_contact,
    },
    Rule {
        stage: Stage::Check,
        when: "points to move (the check every check_interval steps or on a contact formed)",
        admits: points,
    },
    Rule {
        stage: Stage::Contact(ContactStage::Enforce),
        when: "FE surfaces with contact, meeting DEs or FE surfaces",
        admits: fe_contact,
    },
    Rule {
        stage: Stage::Integrate,
        when: "points to move and no velocity correction between predict and finish",
        admits: |f| points(f) && f.velocity_corrections == 0,
    },
    Rule {
        stage: Stage::Predict,
        when: "points to move and a velocity correction (bridging zone)",
        admits: |f| points(f) && f.velocity_corrections > 0,
    },
    Rule {
        stage: Stage::Bridging,
        when: "bridging zones",
        admits: |f| f.velocity_corrections > 0,
    },
    Rule {
        stage: Stage::Finish,
        when: "points to move and a velocity correction (bridging zone)",
        admits: |f| points(f) && f.velocity_corrections > 0,
    },
    Rule {
        stage: Stage::De(DeStage::MoveWalls),
        when: "a wall with an imposed velocity",
        admits: |f| f.de.moving_walls,
    },
];

/// Counters of one stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageCounter {
    /// The stage.
    pub stage: Stage,
    /// Times it ran.
    pub calls: u64,
    /// Items processed, summed over calls (see [`Stage`]).
    pub items: u64,
    /// Wall time spent [s].
    pub seconds: f64,
}

/// The ordered stages of a step with their counters.
#[derive(Debug, Clone)]
pub struct Pipeline {
    /// Stages in execution order.
    pub stages: Vec<StageCounter>,
    /// Where the forces end: the place of [`Stage::Check`] (the stages after it are the
    /// step's advance).
    split: usize,
    /// The step whose forces are made and whose advance is to come, with its energy terms.
    pending: Option<(StepCtx, Energy)>,
}

impl Pipeline {
    /// The stages whose rule admits the scene, in the table's order.
    pub fn build(f: &ModelFacts) -> Pipeline {
        let stages: Vec<StageCounter> = RULES
            .iter()
            .filter(|r| (r.admits)(f))
            .map(|r| StageCounter {
                stage: r.stage,
                calls: 0,
                items: 0,
                seconds: 0.0,
            })
            .collect();
        let split = stages
            .iter()
            .position(|c| c.stage == Stage::Check)
            .unwrap_or(stages.len());
        Pipeline {
            stages,
            split,
            pending: None,
        }
    }

    /// The table of rules with what each says of the scene `f` (`+` kept, `-` left out).
    pub fn explain(f: &ModelFacts) -> String {
        let mut s = String::new();
        for r in RULES {
            let mark = if (r.admits)(f) { '+' } else { '-' };
            let _ = writeln!(s, "  {mark} {:<22} if {}", r.stage.name(), r.when);
        }
        s
    }

    /// Whether `stage` is part of the pipeline.
    pub fn has(&self, stage: Stage) -> bool {
        self.stages.iter().any(|c| c.stage == stage)
    }

    /// One step of `m`: [`Pipeline::forces`], then [`Pipeline::advance`].
    pub fn step(&mut self, m: &mut Model) -> Result<()> {
        self.forces(m)?;
        self.advance(m)
    }

    /// The forces of the coming step t_n → t_{n+1}: the stages before the integration
    /// (neighbour search, force stages, gather) on the state at t_n, with the clock's dt as the
    /// last step's (the laws' increments span t_{n−1} → t_n). Between this and
    /// [`Pipeline::advance`] the stiffness the step meets is known: a stability check there may
    /// change the step's dt ([`crate::model`]). A failing stage stops with its error.
    pub fn forces(&mut self, m: &mut Model) -> Result<()> {
        let ctx = m.ctx();
        let mut e = Energy::default();
        self.pending = None;
        self.run(0..self.split, m, &ctx, &mut e)?;
        self.pending = Some((ctx, e));
        Ok(())
    }

    /// The rest of the step whose forces [`Pipeline::forces`] made: integration and the
    /// end-of-step stages with the clock's dt now, then the step's energy terms booked and the
    /// clock advanced. A failing stage stops the step with its error (the clock stays at the
    /// step).
    ///
    /// # Panics
    /// If no step's forces are pending (a caller's bug, not an input's).
    pub fn advance(&mut self, m: &mut Model) -> Result<()> {
        let (mut ctx, mut e) = self
            .pending
            .take()
            .expect("Pipeline::advance follows Pipeline::forces");
        ctx.dt = m.clock.dt;
        let after = (self.split + 1).min(self.stages.len());
        self.run(after..self.stages.len(), m, &ctx, &mut e)?;
        if ctx.track_energy {
            m.account(&ctx, &e);
        }
        m.clock.step += 1;
        m.clock.time += ctx.dt;
        m.clock.dt_prev = ctx.dt;
        Ok(())
    }

    /// Counts one step's [`Stage::Check`]: `checked` whether a stability check was made,
    /// `seconds` the time of the tripwire and the check.
    pub fn count_check(&mut self, checked: bool, seconds: f64) {
        if let Some(c) = self.stages.get_mut(self.split) {
            c.calls += 1;
            c.items += checked as u64;
            c.seconds += seconds;
        }
    }

    /// Runs the stages `range` in order on `m`, adding their energy terms to `e`.
    fn run(
        &mut self,
        range: std::ops::Range<usize>,
        m: &mut Model,
        ctx: &StepCtx,
        e: &mut Energy,
    ) -> Result<()> {
        fn integrate(m: &mut Model, phase: Phase, ctx: &StepCtx, e: &mut Energy) -> Result<u64> {
            let mut items = 0;
            for s in m.subsystems_mut() {
                items += s.integrate(phase, ctx, e)?;
            }
            Ok(items)
        }
        for c in &mut self.stages[range] {
            let t0 = Instant::now();
            let items = match c.stage {
                Stage::De(s) => m.de.run(s, ctx, e)?,
                Stage::Fe(s) => m.fe.run(s, ctx)?,
                Stage::Contact(ContactStage::Detect) => {
                    m.contact.detect(&m.de.spheres, &m.fe, ctx.dt)
                }
                Stage::Contact(ContactStage::Enforce) => m.contact.enforce(
                    &m.de.spheres,
                    &mut m.de.force,
                    &mut m.de.torque,
                    &mut m.fe,
                    m.settings.gravity,
                    ctx.dt,
                    ctx.dt_prev,
                    ctx.track_energy,
                    e,
                ),
                Stage::Check => 0, // (the caller's, between the two halves)
                Stage::Integrate => integrate(m, Phase::Whole, ctx, e)?,
                Stage::Predict => integrate(m, Phase::Predict, ctx, e)?,
                Stage::Bridging => {
                    let mut items = 0;
                    for z in &mut m.bridges {
                        let de = m.de.spheres.points(&m.de.force, &m.de.torque);
                        items += z.correct(de, m.fe.points(), ctx, e)?;
                    }
                    items
                }
                Stage::Finish => integrate(m, Phase::Finish, ctx, e)?,
            };
            c.calls += 1;
            c.items += items;
            c.seconds += t0.elapsed().as_secs_f64();
        }
        Ok(())
    }

    /// A table of the stages with their counters; `de_steps` (DEs × steps) gives µs per DE-step.
    pub fn report(&self, de_steps: f64) -> String {
        let total: f64 = self.stages.iter().map(|c| c.seconds).sum();
        let mut s = format!(
            "{:<20} {:>8} {:>12} {:>12} {:>7} {:>10}\n",
            "stage", "calls", "items", "time [s]", "share", "us/DE-step"
        );
        let per = |x: f64| {
            if de_steps > 0.0 {
                1e6 * x / de_steps
            } else {
                0.0
            }
        };
        for c in &self.stages {
            let share = if total > 0.0 {
                100.0 * c.seconds / total
            } else {
                0.0
            };
            let _ = writeln!(
                s,
                "{:<20} {:>8} {:>12} {:>12.4} {:>6.1}% {:>10.4}",
                c.stage.name(),
                c.calls,
                c.items,
                c.seconds,
                share,
                per(c.seconds)
            );
        }
        let _ = write!(
            s,
            "{:<20} {:>8} {:>12} {:>12.4} {:>6.1}% {:>10.4}",
            "total",
            "",
            "",
            total,
            100.0,
            per(total)
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::de::DeFacts;

    fn stages(de: DeFacts, corrections: usize) -> Vec<Stage> {
        let f = ModelFacts {
            de,
            fe: Default::default(),
            contact: Default::default(),
            velocity_corrections: corrections,
        };
        Pipeline::build(&f).stages.iter().map(|c| c.stage).collect()
    }

    const DE: DeFacts = DeFacts {
        spheres: 10,
        walls: 0,
        moving_walls: false,
        links: 0,
        beams: 0,
        interfaces: 0,
        contacts: true,
    };

    #[test]
    fn a_scene_without_possible_contacts_has_no_contact_stage() {
        let one = DeFacts { spheres: 1, ..DE };
        assert_eq!(stages(one, 0), vec![Stage::Check, Stage::Integrate]);
        let walls = DeFacts {
            walls: 1,
            moving_walls: true,
            ..DE
        };
        let s = stages(walls, 0);
        for st in [
            DeStage::SphereContacts,
            DeStage::WallContacts,
            DeStage::MoveWalls,
        ] {
            assert!(s.contains(&Stage::De(st)), "{st:?}");
        }
        assert!(
            !s.contains(&Stage::De(DeStage::CohesiveLinks)),
            "no links, no link stage"
        );
        let links = DeFacts { links: 20, ..DE };
        let s = stages(links, 0);
        assert!(
            s.contains(&Stage::De(DeStage::CohesiveLinks))
                && s.contains(&Stage::De(DeStage::Gather))
        );
        let lattice = DeFacts {
            walls: 2,
            links: 20,
            contacts: false,
            ..DE
        };
        assert_eq!(
            stages(lattice, 0),
            vec![
                Stage::De(DeStage::CohesiveLinks),
                Stage::De(DeStage::Gather),
                Stage::Check,
                Stage::Integrate
            ]
        );
    }

    #[test]
    fn bars_add_their_stages_in_order_and_only_theirs() {
        let bars = DeFacts {
            links: 20,
            beams: 5,
            ..DE
        };
        let s = stages(bars, 0);
        assert!(
            s.contains(&Stage::De(DeStage::SteelBeams))
                && !s.contains(&Stage::De(DeStage::SteelConcrete)),
            "bare bars"
        );
        let rc = DeFacts {
            interfaces: 30,
            ..bars
        };
        use DeStage::*;
        assert_eq!(
            stages(rc, 0),
            vec![
                Stage::De(NeighbourSearch),
                Stage::De(SphereContacts),
                Stage::De(CohesiveLinks),
                Stage::De(SteelBeams),
                Stage::De(SteelConcrete),
                Stage::De(Gather),
                Stage::Check,
                Stage::Integrate
            ]
        );
    }

    #[test]
    fn a_velocity_correction_splits_the_integration() {
        let s = stages(DE, 1);
        assert!(!s.contains(&Stage::Integrate));
        let (p, f) = (
            s.iter().position(|&x| x == Stage::Predict),
            s.iter().position(|&x| x == Stage::Finish),
        );
        assert!(p.is_some() && f.is_some() && p < f, "{s:?}");
    }

    #[test]
    fn contact_stages_come_only_with_des_and_fe_surfaces_to_meet() {
        let with_fe = |spheres: usize, faces: usize, fe_fe: bool| {
            let f = ModelFacts {
                de: DeFacts { spheres, ..DE },
                fe: crate::fe::FeFacts {
                    elements: 8,
                    nodes: 9,
                },
                contact: crate::contact::ContactFacts { faces, fe_fe },
                velocity_corrections: 0,
            };
            Pipeline::build(&f)
                .stages
                .iter()
                .map(|c| c.stage)
                .collect::<Vec<_>>()
        };
        let with = |spheres, faces| with_fe(spheres, faces, false);
        let s = with(1, 8);
        let (d, c, e, i) = (
            s.iter()
                .position(|&x| x == Stage::Contact(ContactStage::Detect)),
            s.iter().position(|&x| x == Stage::Check),
            s.iter()
                .position(|&x| x == Stage::Contact(ContactStage::Enforce)),
            s.iter().position(|&x| x == Stage::Integrate),
        );
        // detection on the state at t_n, the forces with the step's dt after the check
        assert!(d < c && c < e && e < i, "{s:?}");
        assert!(
            s.contains(&Stage::De(DeStage::Gather)),
            "the DEs' forces are reset: {s:?}"
        );
        for (spheres, faces) in [(0, 8), (1, 0)] {
            let s = with(spheres, faces);
            assert!(!s.iter().any(|x| matches!(x, Stage::Contact(_))), "{s:?}");
        }
        // FE surfaces meeting each other: the contact stages without DEs, and no DE gather
        let s = with_fe(0, 8, true);
        assert!(s.contains(&Stage::Contact(ContactStage::Detect)), "{s:?}");
        assert!(!s.contains(&Stage::De(DeStage::Gather)), "{s:?}");
    }

    #[test]
    fn the_explanation_lists_every_rule_with_its_verdict() {
        let f = ModelFacts {
            de: DE,
            fe: Default::default(),
            contact: Default::default(),
            velocity_corrections: 0,
        };
        let text = Pipeline::explain(&f);
        assert_eq!(text.lines().count(), RULES.len());
        assert!(text.contains("+ sphere contacts"), "{text}");
        assert!(text.contains("- cohesive links"), "{text}");
    }
}
