//! The step pipeline, assembled once from facts of the scene (../DESIGN.md §2): a stage is in
//! the list only if the scene needs it, and `Simulation::step` only iterates the list. Each
//! stage counts its calls, the items it processed and its wall time.

use std::fmt::Write;

/// One stage of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Verlet-list rebuild when the skin may have closed (items: rebuilds).
    NeighbourSearch,
    /// Sphere–sphere frictional contacts, Cundall–Strack (items: contacts in force).
    SphereContacts,
    /// Sphere–wall frictional contacts (items: contacts in force).
    WallContacts,
    /// Cohesive concrete links (items: intact links).
    CohesiveLinks,
    /// Beam links of the steel bars (items: intact links).
    SteelBeams,
    /// Steel–concrete interface links (items: intact links).
    SteelConcrete,
    /// Per-DE sum of the pair forces in a fixed order (items: DEs).
    GatherForces,
    /// Leapfrog of translations and rotations (items: DEs).
    Integrate,
    /// Walls moved by their imposed velocity (items: walls).
    MoveWalls,
}

impl Stage {
    /// Name used in reports and in Python.
    pub fn name(self) -> &'static str {
        match self {
            Stage::NeighbourSearch => "neighbour search",
            Stage::SphereContacts => "sphere contacts",
            Stage::WallContacts => "wall contacts",
            Stage::CohesiveLinks => "cohesive links",
            Stage::SteelBeams => "steel beam links",
            Stage::SteelConcrete => "steel-concrete links",
            Stage::GatherForces => "gather forces",
            Stage::Integrate => "integrate",
            Stage::MoveWalls => "move walls",
        }
    }
}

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

/// What the pipeline is built from.
#[derive(Debug, Clone, Copy)]
pub struct SceneFacts {
    /// Number of spheres.
    pub spheres: usize,
    /// Number of walls.
    pub walls: usize,
    /// Some wall has a non-zero imposed velocity.
    pub moving_walls: bool,
    /// Number of cohesive links made at t = 0.
    pub links: usize,
    /// Number of beam links of the bars.
    pub beams: usize,
    /// Number of steel–concrete interface links made at t = 0.
    pub interfaces: usize,
    /// Contacts enabled (`Settings::contacts`).
    pub contacts: bool,
}

/// The ordered stages of a step with their counters.
#[derive(Debug, Clone)]
pub struct Pipeline {
    /// Stages in execution order.
    pub stages: Vec<StageCounter>,
}

impl Pipeline {
    /// Assembles the stages the scene needs. Every material pair has a contact law
    /// (crate::laws::pair_contact), so contacts exist as soon as two bodies can touch; the link
    /// stage exists only if links were made at t = 0.
    pub fn build(f: SceneFacts) -> Pipeline {
        let mut stages = Vec::new();
        let sphere_contacts = f.contacts && f.spheres >= 2;
        let wall_contacts = f.contacts && f.spheres >= 1 && f.walls >= 1;
        if sphere_contacts || wall_contacts {
            stages.push(Stage::NeighbourSearch);
        }
        if sphere_contacts {
            stages.push(Stage::SphereContacts);
        }
        if wall_contacts {
            stages.push(Stage::WallContacts);
        }
        if f.links > 0 {
            stages.push(Stage::CohesiveLinks);
        }
        if f.beams > 0 {
            stages.push(Stage::SteelBeams);
        }
        if f.interfaces > 0 {
            stages.push(Stage::SteelConcrete);
        }
        if sphere_contacts || wall_contacts || f.links + f.beams + f.interfaces > 0 {
            stages.push(Stage::GatherForces);
        }
        if f.spheres >= 1 {
            stages.push(Stage::Integrate);
        }
        if f.moving_walls {
            stages.push(Stage::MoveWalls);
        }
        Pipeline {
            stages: stages
                .into_iter()
                .map(|stage| StageCounter {
                    stage,
                    calls: 0,
                    items: 0,
                    seconds: 0.0,
                })
                .collect(),
        }
    }

    /// Whether `stage` is part of the pipeline.
    pub fn has(&self, stage: Stage) -> bool {
        self.stages.iter().any(|c| c.stage == stage)
    }

    /// A table of the stages with their counters; `de_steps` (DEs × steps) gives µs per DE-step.
    pub fn report(&self, de_steps: f64) -> String {
        let total: f64 = self.stages.iter().map(|c| c.seconds).sum();
        let mut s = format!(
            "{:<20} {:>8} {:>12} {:>12} {:>7} {:>10}\n",
            "stage", "calls", "items", "time [s]", "share", "us/DE-step"
        );
        for c in &self.stages {
            let _ = writeln!(
                s,
                "{:<20} {:>8} {:>12} {:>12.4} {:>6.1}% {:>10.4}",
                c.stage.name(),
                c.calls,
                c.items,
                c.seconds,
                if total > 0.0 {
                    100.0 * c.seconds / total
                } else {
                    0.0
                },
                if de_steps > 0.0 {
                    1e6 * c.seconds / de_steps
                } else {
                    0.0
                }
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
            if de_steps > 0.0 {
                1e6 * total / de_steps
            } else {
                0.0
            }
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_without_possible_contacts_has_no_contact_stage() {
        let p = Pipeline::build(SceneFacts {
            spheres: 1,
            walls: 0,
            moving_walls: false,
            links: 0,
            beams: 0,
            interfaces: 0,
            contacts: true,
        });
        let names: Vec<_> = p.stages.iter().map(|c| c.stage).collect();
        assert_eq!(names, vec![Stage::Integrate]);
        let p = Pipeline::build(SceneFacts {
            spheres: 10,
            walls: 1,
            moving_walls: true,
            links: 0,
            beams: 0,
            interfaces: 0,
            contacts: true,
        });
        assert!(
            p.has(Stage::SphereContacts) && p.has(Stage::WallContacts) && p.has(Stage::MoveWalls)
        );
        assert!(!p.has(Stage::CohesiveLinks), "no links, no link stage");
        let p = Pipeline::build(SceneFacts {
            spheres: 10,
            walls: 0,
            moving_walls: false,
            links: 20,
            beams: 0,
            interfaces: 0,
            contacts: true,
        });
        assert!(p.has(Stage::CohesiveLinks) && p.has(Stage::GatherForces));
        let p = Pipeline::build(SceneFacts {
            spheres: 10,
            walls: 2,
            moving_walls: false,
            links: 20,
            beams: 0,
            interfaces: 0,
            contacts: false,
        });
        let names: Vec<_> = p.stages.iter().map(|c| c.stage).collect();
        assert_eq!(
            names,
            vec![Stage::CohesiveLinks, Stage::GatherForces, Stage::Integrate]
        );
        assert!(!p.has(Stage::SteelBeams) && !p.has(Stage::SteelConcrete));
    }

    #[test]
    fn bars_add_their_stages_in_order_and_only_theirs() {
        let facts = SceneFacts {
            spheres: 10,
            walls: 0,
            moving_walls: false,
            links: 20,
            beams: 5,
            interfaces: 0,
            contacts: true,
        };
        let p = Pipeline::build(facts);
        assert!(
            p.has(Stage::SteelBeams) && !p.has(Stage::SteelConcrete),
            "bare bars"
        );
        let p = Pipeline::build(SceneFacts {
            interfaces: 30,
            ..facts
        });
        let names: Vec<_> = p.stages.iter().map(|c| c.stage).collect();
        assert_eq!(
            names,
            vec![
                Stage::NeighbourSearch,
                Stage::SphereContacts,
                Stage::CohesiveLinks,
                Stage::SteelBeams,
                Stage::SteelConcrete,
                Stage::GatherForces,
                Stage::Integrate
            ]
        );
    }
}
