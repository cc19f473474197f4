//! The integration tests, one module per subject, in one test binary: each binary is linked
//! with whole-program optimisation under `cargo test --release`, so there is one such link
//! instead of one per subject (a small saving on two cores, where the links ran two at a
//! time). The tests that change process-wide state (the cancel flag) or may end the process
//! (the fuzzers' watchdog) run in child processes of this binary ([`process`]) instead of
//! binaries of their own, each of which cost a whole-program link.

mod cancel;
mod cli;
mod config_fuzz;
mod departure;
mod dopri5;
mod events;
mod exact;
mod filippov;
mod fit;
mod frf;
mod friction;
mod fuzz_common;
mod harness;
mod hostile;
mod model_fuzz;
mod modes;
mod periodic;
mod process;
mod properties;
mod ride;
mod road;
mod semantics;
mod skyhook;
mod steady_state;
mod vehicle;
