//! The integration tests, one module per file of this directory, built as one test binary:
//! one link of the library instead of one per file (a fresh release build of the tests took
//! 10.5 min as 16 binaries). Run a file's tests with `cargo test --release --test integration
//! <file>::`, e.g. `cargo test --release --test integration bridging::`.

mod common;

mod analytic_contact;
mod bridging;
mod concrete;
mod contact;
mod determinism;
mod distributed;
mod energy_conservation;
mod fe;
mod fe_contact;
mod fe_plasticity;
mod fe_shells;
mod input_errors;
mod interface;
mod layers;
mod stability;
mod steel;
