//! Interaction laws, each a pure kernel evaluated on one pair: geometry in, forces and updated
//! history out, unit-tested on hand-built pairs with analytic answers.

pub mod contact;
