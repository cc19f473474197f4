//! The integration tests, one module per subject, in one test binary: each binary is linked
//! with whole-program optimisation under `cargo test --release`, so there is one such link
//! instead of one per subject (a small saving on two cores, where the links ran two at a
//! time). The tests that change process-wide state (the cancel flag) or end the process (the
//! fuzzers' watchdog) keep binaries of their own (`tests/cancel.rs`, `tests/config_fuzz.rs`,
//! `tests/model_fuzz.rs`).

mod cli;
mod departure;
mod dopri5;
mod events;
mod exact;
mod filippov;
mod fit;
mod frf;
mod friction;
mod harness;
mod hostile;
mod modes;
mod periodic;
mod properties;
mod ride;
mod road;
mod semantics;
mod skyhook;
mod steady_state;
mod vehicle;
