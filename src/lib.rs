#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod analysis;
pub mod compare;
pub mod error;
pub mod events;
pub mod exact;
pub mod integrators;
pub mod io;
pub mod model;
#[cfg(feature = "plot")]
pub mod plot;
pub mod solution;
pub(crate) mod solve;

pub use error::{Error, Result};
pub use solution::{Event, EventKind, Samples, Segment, Solution, Stats, StopReason};
pub use solve::{Ivp, SaveAt, SolveOptions, solve, solve_observed};
