//! Energy bookkeeping: the accounts of a run and the terms one evaluation of a pair contributes.

/// Energy bookkeeping [J]. Kinetic and elastic energies are those at the time of the last force
/// evaluation t_n (the kinetic energy in the leapfrog's conserved form ½·m·v_{n−½}·v_{n+½});
/// the others are accumulated from the start. The balance reads
/// kinetic + elastic + friction + fracture + plastic + hourglass + contact + damping − gravity_work −
/// imposed_work − switching = constant, to round-off.
///
/// **Switching.** The leapfrog's kinetic energy changes by exactly the work of the forces in
/// its own quadrature, ½·F_n·(v_{n−½} + v_{n+½})·h_n per step (h_n = ½·(dt_{n−1} + dt_n)):
/// the works here are taken in that form. A pair's stored energy is a function of the state,
/// and changes by that work only while the pair's law is a linear spring in force: when a
/// contact opens or closes between two steps, its spring's energy at the last step in force
/// is not what its forces worked. `switching` books the difference, summed over the pairs,
/// as pair_work + Δelastic + friction + fracture + plastic (`pair_work` the work of the pair
/// forces on the DEs and on the walls): energy created (> 0) or taken (< 0) by the time
/// discretisation of the pair forces. It vanishes with dt (BENCHMARKS.md shows it against
/// dt/dt_crit); the balance less it is the integration's round-off.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Energy {
    /// Translational kinetic energy.
    pub kinetic_trans: f64,
    /// Rotational kinetic energy.
    pub kinetic_rot: f64,
    /// Elastic energy stored in contacts.
    pub elastic: f64,
    /// Dissipated by Coulomb slip (contacts), Mohr–Coulomb sliding (links) and bond slip
    /// (steel–concrete links).
    pub friction: f64,
    /// Dissipated by link softening and rupture.
    pub fracture: f64,
    /// Dissipated by plastic flow: the steel of the bars (beam links) and the crushing of the
    /// steel–concrete interface in compression.
    pub plastic: f64,
    /// Dissipated by non-viscous damping.
    pub damping: f64,
    /// Hourglass energy of the shells: stored in the stiffness form's springs at t_n, plus
    /// what the viscous form dissipated since the start.
    pub hourglass: f64,
    /// Dissipated by the Lagrange-multiplier contacts of DEs and FE surfaces: the work their
    /// normal forces take from the closing of gaps (inelastic at the contact, `crate::contact`).
    pub contact: f64,
    /// Work done by gravity.
    pub gravity_work: f64,
    /// Work done by supports imposing velocities (blocked DOFs, moving walls).
    pub imposed_work: f64,
    /// Work of the pair forces (contacts, links, bonds) on the DEs and the walls.
    pub pair_work: f64,
    /// pair_work + elastic + friction + fracture + plastic at the first evaluation (where
    /// `switching` starts from).
    pub pair_initial: f64,
    /// kinetic + elastic + friction + damping − works at the first evaluation.
    pub initial: f64,
    /// Whether `initial` is set (a step has run).
    pub started: bool,
    /// Forward halves (gravity, damping, imposed, pair) of the last step's works, which belong
    /// to the next balance (trapezoidal work, see `crate::model`).
    pub carried: [f64; 4],
}

impl Energy {
    /// Every field as one row (checkpoints, sums over ranks): kinetic trans, rot, elastic,
    /// friction, fracture, damping, gravity work, imposed work, initial, started (0/1),
    /// carried ×3, plastic, pair work, pair initial, carried pair, hourglass, contact.
    pub fn to_row(&self) -> [f64; 19] {
        let c = self.carried;
        [
            self.kinetic_trans,
            self.kinetic_rot,
            self.elastic,
            self.friction,
            self.fracture,
            self.damping,
            self.gravity_work,
            self.imposed_work,
            self.initial,
            self.started as u8 as f64,
            c[0],
            c[1],
            c[2],
            self.plastic,
            self.pair_work,
            self.pair_initial,
            c[3],
            self.hourglass,
            self.contact,
        ]
    }

    /// The inverse of [`Energy::to_row`].
    pub fn from_row(e: &[f64; 19]) -> Energy {
        Energy {
            kinetic_trans: e[0],
            kinetic_rot: e[1],
            elastic: e[2],
            friction: e[3],
            fracture: e[4],
            damping: e[5],
            gravity_work: e[6],
            imposed_work: e[7],
            initial: e[8],
            started: e[9] != 0.0,
            carried: [e[10], e[11], e[12], e[16]],
            plastic: e[13],
            pair_work: e[14],
            pair_initial: e[15],
            hourglass: e[17],
            contact: e[18],
        }
    }

    /// Adds a bond stage's terms.
    pub fn add_bonds(&mut self, b: &BondEnergy) {
        self.elastic += b.elastic;
        self.plastic += b.plastic;
        self.fracture += b.fracture;
        self.friction += b.friction;
    }

    /// kinetic + elastic + dissipated − external work: constant in an exact integration.
    pub fn invariant(&self) -> f64 {
        self.kinetic_trans
            + self.kinetic_rot
            + self.elastic
            + self.friction
            + self.fracture
            + self.plastic
            + self.hourglass
            + self.contact
            + self.damping
            - self.gravity_work
            - self.imposed_work
    }

    /// The largest energy term, kinetic + elastic included (the scale of the balance) [J].
    pub fn scale(&self) -> f64 {
        [
            self.kinetic_trans + self.kinetic_rot + self.elastic,
            self.initial.abs(),
            self.friction,
            self.fracture,
            self.plastic,
            self.hourglass,
            self.contact,
            self.damping,
            self.gravity_work.abs(),
            self.imposed_work.abs(),
            self.switching().abs(),
        ]
        .into_iter()
        .fold(f64::MIN_POSITIVE, f64::max)
    }

    /// pair_work + elastic + friction + fracture + plastic + hourglass + contact: what
    /// `switching` is the change of.
    pub fn pair_account(&self) -> f64 {
        self.pair_work
            + self.elastic
            + self.friction
            + self.fracture
            + self.plastic
            + self.hourglass
            + self.contact
    }

    /// Energy created (> 0) or taken (< 0) by the time discretisation of the pair forces since
    /// the first evaluation (type doc) [J].
    pub fn switching(&self) -> f64 {
        if self.started {
            self.pair_account() - self.pair_initial
        } else {
            0.0
        }
    }

    /// invariant − initial: all the energy created (> 0) or lost (< 0) by the integration,
    /// the switching included (what the energy guard watches) [J].
    pub fn created(&self) -> f64 {
        if self.started {
            self.invariant() - self.initial
        } else {
            0.0
        }
    }

    /// invariant − initial − switching: the balance's error with the switching booked, the
    /// integration's round-off [J].
    pub fn balance_absolute(&self) -> f64 {
        self.created() - self.switching()
    }

    /// |invariant − initial − switching| relative to the largest energy term
    /// ([`Energy::scale`]).
    pub fn balance_error(&self) -> f64 {
        if !self.started {
            return 0.0;
        }
        self.balance_absolute().abs() / self.scale()
    }
}

/// Energy terms of one bond evaluation [J]: what it stores now, and what it dissipated during
/// this step by plastic flow (steel), sliding (friction) and damage or rupture (fracture).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BondEnergy {
    /// Stored elastic energy.
    pub elastic: f64,
    /// Plastic work of this step.
    pub plastic: f64,
    /// Sliding work of this step.
    pub friction: f64,
    /// Damage and rupture work of this step (including what a breaking bond still stored).
    pub fracture: f64,
}

impl std::ops::AddAssign for BondEnergy {
    fn add_assign(&mut self, o: Self) {
        self.elastic += o.elastic;
        self.plastic += o.plastic;
        self.friction += o.friction;
        self.fracture += o.fracture;
    }
}
