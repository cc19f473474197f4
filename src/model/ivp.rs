//! The initial-value problem a model hands to the driver ([`solve`](crate::solve())).

use super::State;

/// An initial-value problem for a hybrid system: start time, end time, state and mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ivp<M, const N: usize> {
    /// Start time \[s\].
    pub t0: f64,
    /// End time \[s\] (must exceed `t0`).
    pub t_end: f64,
    /// Initial state.
    pub x0: State<N>,
    /// Proposed initial mode. If the start lies on a switching surface the system's
    /// [`resolve_start_mode`](super::HybridSystem::resolve_start_mode) may change it.
    pub mode: M,
}
