//! The contract every subsystem implements (the DEs today; the finite elements next), and what
//! a step hands to it. The model holds one value per subsystem and calls them through this
//! trait for what all subsystems share — integration, the critical time step, the end-of-step
//! energy terms and output —, while each subsystem's own force stages are its `Stage` enum,
//! dispatched by the pipeline's rules (`crate::pipeline`).

use crate::core::error::Result;
use crate::core::vec3::V3;
use crate::state::energy::Energy;

/// What every stage of one step reads.
#[derive(Debug, Clone, Copy)]
pub struct StepCtx {
    /// Step about to be made (0 for the first).
    pub step: u64,
    /// Time at its start [s].
    pub time: f64,
    /// Time step t_{n+1} − t_n [s].
    pub dt: f64,
    /// The previous step's, t_n − t_{n−1} (= dt at the first step and while it stays) [s].
    pub dt_prev: f64,
    /// Accumulate the energy terms.
    pub track_energy: bool,
}

/// Which part of the central-difference update an integration stage makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Velocities v_{n+½} from the forces at t_n (with the kinetic, damping and external work
    /// terms of the step).
    Predict,
    /// Positions x_{n+1} from v_{n+½} (with the finite-value check and the displacement since
    /// the last neighbour build).
    Finish,
    /// Both, point by point in one pass (what a step does when nothing corrects the velocities
    /// in between: the same operations, one sweep of memory).
    Whole,
}

/// A set of point values for output: one array per field, one entry per point or cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// One float per entry.
    Scalar(Vec<f64>),
    /// A 3-vector per entry.
    Vector(Vec<V3>),
    /// One integer per entry (ids).
    Id(Vec<u64>),
}

/// A named output field with its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Name in the output files.
    pub name: &'static str,
    /// Values, one per point (or cell) of the piece.
    pub values: Values,
}

/// One piece of output: points, cells joining them (`per_cell` points each, VTK cell type
/// `cell_type`), point and cell fields. The series name (`des`, `contacts`, …) names the files.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Series this piece belongs to.
    pub series: &'static str,
    /// Point coordinates [m].
    pub points: Vec<V3>,
    /// Cell connectivity, `per_cell` point indices per cell.
    pub cells: Vec<i64>,
    /// Points per cell.
    pub per_cell: usize,
    /// VTK cell type (1 vertex, 3 line, 5 triangle, 9 quad, 10 tetrahedron, 24 quadratic tet).
    pub cell_type: u8,
    /// Fields per point.
    pub point_fields: Vec<Field>,
    /// Fields per cell.
    pub cell_fields: Vec<Field>,
}

/// The fastest point of a subsystem: speed of its fastest material point |v| + |ω|·r [m/s]
/// and its id.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Fastest {
    /// Speed [m/s].
    pub speed: f64,
    /// Id of the point (DE id, or FE node id when `fe`).
    pub id: u64,
    /// Whether the point is an FE node.
    #[serde(default)]
    pub fe: bool,
}

impl Fastest {
    /// What the point is ("DE", "FE node").
    pub fn body(&self) -> &'static str {
        if self.fe {
            "FE node"
        } else {
            "DE"
        }
    }
}

/// The deepest contact of a subsystem: overlap as a fraction of the smaller radius [-] and
/// the ids of the DE and of its partner.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Deepest {
    /// Overlap / smaller radius [-].
    pub fraction: f64,
    /// Id of the DE.
    pub id: u64,
    /// Id of the partner (a DE, or a wall when `wall`).
    pub partner: u64,
    /// Whether the partner is a wall.
    pub wall: bool,
}

/// What a subsystem tells a stability check (`crate::model` applies the policy and guards).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Health {
    /// Critical time step [s].
    pub dt_crit: f64,
    /// The fastest point.
    pub fastest: Fastest,
    /// The deepest contact.
    pub deepest: Deepest,
}

impl Default for Health {
    fn default() -> Self {
        Health {
            dt_crit: f64::INFINITY,
            fastest: Fastest::default(),
            deepest: Deepest::default(),
        }
    }
}

impl Health {
    /// The worse of two reports (smaller dt_crit, faster point, deeper contact; ties go to the
    /// smaller ids, so that the result does not depend on the order of combination).
    pub fn worse(self, o: Health) -> Health {
        let key_f = |f: &Fastest| (f.speed, std::cmp::Reverse(f.id));
        let key_d = |d: &Deepest| (d.fraction, std::cmp::Reverse((d.id, d.partner, d.wall)));
        Health {
            dt_crit: self.dt_crit.min(o.dt_crit),
            fastest: if key_f(&o.fastest).partial_cmp(&key_f(&self.fastest))
                == Some(std::cmp::Ordering::Greater)
            {
                o.fastest
            } else {
                self.fastest
            },
            deepest: if key_d(&o.deepest).partial_cmp(&key_d(&self.deepest))
                == Some(std::cmp::Ordering::Greater)
            {
                o.deepest
            } else {
                self.deepest
            },
        }
    }
}

/// What the model asks of every subsystem.
pub trait Subsystem: Send {
    /// Name in reports.
    fn name(&self) -> &'static str;
    /// Points it integrates (DEs, FE nodes).
    fn points(&self) -> usize;
    /// The total lumped mass of its points [kg].
    fn mass(&self) -> f64;
    /// Its own bound on the time step (explicit central difference), with its lumped masses
    /// [s]; infinity if nothing bounds it.
    fn dt_crit(&self) -> f64;
    /// The critical time step of its counted points whose stiffness rose at this step's force
    /// stages (DEs: contacts formed; finite elements: a lower bound from their deformation
    /// since the last estimate, `crate::fe::tripwire`), None if none did [s]: the tripwire
    /// that runs between the stability checks, at the cost of those points.
    fn formed_dt_crit(&mut self) -> Option<f64>;
    /// Its critical time step, fastest point and deepest contact, over the points it counts
    /// (a rank's own, in a distributed run), its neighbour lists brought up to date first.
    fn health(&mut self) -> Health;
    /// The speed that bounds its points' motion, before the guard's factor: the fastest wave
    /// speed of its materials plus the fastest current and imposed speeds [m/s].
    fn speed_scale(&self) -> f64;
    /// Advances its points by one step (or one phase of it) from the forces of the last
    /// gather, adding the step's kinetic energy and external works to `e`; returns the points
    /// moved. A non-finite value is an error naming the point and the step.
    fn integrate(&mut self, phase: Phase, ctx: &StepCtx, e: &mut Energy) -> Result<u64>;
    /// Work terms that belong to the end of the step (e.g. walls moved by imposed velocity),
    /// added to `e`; `fwd` receives the forward halves that belong to the next step's balance
    /// (gravity, damping, imposed, pair: the quadrature of `crate::model`).
    fn end_step(&mut self, ctx: &StepCtx, e: &mut Energy, fwd: &mut [f64; 4]);
    /// Output pieces of the points in `rows` (None: all): for a distributed run, the rank's own.
    fn output(&self, rows: Option<&[usize]>) -> Vec<Piece>;
}
