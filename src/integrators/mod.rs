//! The step-by-step integrator interface and the Runge–Kutta integrators.
//!
//! Every integrator — [`Dopri5`], [`Rk4`] and the [exact integrator](crate::exact::Exact) —
//! implements [`Integrator`]: restart at a point in a mode, take one accepted step, and expose
//! that step's [`DenseOutput`]. The driver ([`solve`](crate::solve())) does event location,
//! output sampling and the event log on top of that interface, identically for all of them;
//! that is what makes comparisons between integrators fair.

mod dopri5;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Dense};
pub use rk4::{HermiteDense, Rk4};

use crate::error::Result;
use crate::model::{HybridSystem, State};
use std::fmt::Debug;

/// The continuous output of one accepted step, valid over offsets `s` in `[0, span()]` from
/// `t_start()`.
///
/// Offsets rather than absolute times are used so that a switching instant can be resolved
/// inside its step far below the spacing of `f64` values near the absolute time.
pub trait DenseOutput<const N: usize>: Debug + Send + Sync {
    /// Absolute time at the start of the step.
    fn t_start(&self) -> f64;
    /// Length of the step.
    fn span(&self) -> f64;
    /// The state at offset `s` from the start of the step.
    fn eval(&self, s: f64) -> State<N>;
    /// The time derivative of the state at offset `s`.
    fn eval_derivative(&self, s: f64) -> State<N>;
    /// A boxed copy, for storing in a [`Solution`](crate::Solution).
    fn clone_box(&self) -> Box<dyn DenseOutput<N>>;
}

/// Work done by an integrator since it was created.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Work {
    /// Evaluations of the right-hand side (the flow). For the exact integrator: evaluations of
    /// the closed-form solution.
    pub rhs_evals: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (error estimate too large).
    pub rejected_steps: usize,
}

/// One integrator, driven step by step. `S` is the system, `N` its state dimension.
pub trait Integrator<S: HybridSystem<N>, const N: usize> {
    /// The dense output of one step.
    type Dense: DenseOutput<N> + Clone + 'static;

    /// A short name for reports ("dopri5", "rk4", "exact").
    fn name(&self) -> &'static str;

    /// Check the integrator's options; errors name the offending option.
    fn validate(&self) -> Result<()>;

    /// Start (or restart after an event) at `(t, x)` in `mode`.
    fn restart(&mut self, sys: &S, mode: S::Mode, t: f64, x: State<N>) -> Result<()>;

    /// Take one accepted step in `mode`, ending no later than `t_stop`.
    fn step(&mut self, sys: &S, mode: S::Mode, t_stop: f64) -> Result<()>;

    /// Current time (end of the last accepted step).
    fn t(&self) -> f64;

    /// Current state (at the end of the last accepted step).
    fn state(&self) -> &State<N>;

    /// The dense output of the last accepted step.
    fn dense(&self) -> &Self::Dense;

    /// Work counters.
    fn work(&self) -> Work;

    /// The absolute tolerance on the switching-time offset inside a step that this integrator
    /// suggests for event location, given its current step. `None`: the driver's default (a few
    /// ulps of the absolute time).
    fn suggested_time_tol(&self) -> Option<f64> {
        None
    }
}

/// Relative and absolute error tolerances, scalar or per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerance of each component.
    pub rtol: State<N>,
    /// Absolute tolerance of each component.
    pub atol: State<N>,
}

impl<const N: usize> Tolerances<N> {
    /// The same `rtol` and `atol` for every component.
    pub fn scalar(rtol: f64, atol: f64) -> Self {
        Tolerances {
            rtol: State::<N>::repeat(rtol),
            atol: State::<N>::repeat(atol),
        }
    }

    pub(crate) fn validate(&self) -> Result<()> {
        for i in 0..N {
            let r = self.rtol[i];
            if !(r.is_finite() && r > 0.0) {
                return Err(crate::Error::InvalidOption {
                    name: "rtol",
                    value: format!("{r} (component {i})"),
                    why: "must be finite and > 0",
                });
            }
            let a = self.atol[i];
            if !(a.is_finite() && a >= 0.0) {
                return Err(crate::Error::InvalidOption {
                    name: "atol",
                    value: format!("{a} (component {i})"),
                    why: "must be finite and >= 0",
                });
            }
        }
        Ok(())
    }

    /// The weighted RMS norm of an error vector, Hairer's convention.
    #[inline]
    pub(crate) fn error_norm(&self, err: &State<N>, y0: &State<N>, y1: &State<N>) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sk = self.atol[i] + self.rtol[i] * y0[i].abs().max(y1[i].abs());
            let e = err[i] / sk;
            sum += e * e;
        }
        (sum / N as f64).sqrt()
    }
}

/// Check that every component of a state is finite.
pub(crate) fn check_finite<const N: usize>(t: f64, x: &State<N>) -> Result<()> {
    for (index, &value) in x.iter().enumerate() {
        if !value.is_finite() {
            return Err(crate::Error::NonFiniteState { t, index, value });
        }
    }
    Ok(())
}
