//! The step-by-step integrator interface and the Runge–Kutta integrators.
//!
//! Every integrator — [`Dopri5`], [`Rk4`] and the [exact integrator](crate::exact::Exact) —
//! implements [`Integrator`]: restart at a point in a mode, take one accepted step, and expose
//! that step's [`DenseOutput`]. The driver ([`solve`](crate::solve())) does event location,
//! output sampling and the event log on top of that interface, identically for all of them;
//! that is what makes comparisons between integrators fair.

mod dopri5;
mod method;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Dense};
pub use method::Method;
pub use rk4::{HermiteDense, Rk4};

use crate::error::Result;
use crate::model::{HybridSystem, State};
use crate::numeric::GuardRoot;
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
    /// The state at offset `s` for a row of an output grid, whose offsets from the steps'
    /// starts may recur from step to step (a uniform grid against a road's uniform knots).
    /// The default is [`eval`](Self::eval); the exact integrator reads recurring offsets by
    /// propagators it learns, which agree with `eval` to rounding.
    fn eval_row(&self, s: f64) -> State<N> {
        self.eval(s)
    }
    /// The time derivative of the state at offset `s`.
    fn eval_derivative(&self, s: f64) -> State<N>;
    /// A boxed copy, for storing in a [`Solution`](crate::Solution) (the built-in integrators'
    /// dense outputs are stored inline instead).
    fn clone_box(&self) -> Box<dyn DenseOutput<N>>;
    /// The state and its time derivative at offset `s` (one evaluation where the dense
    /// output can share the work).
    fn eval_with_derivative(&self, s: f64) -> (State<N>, State<N>) {
        (self.eval(s), self.eval_derivative(s))
    }
    /// The states at the sorted offsets `offsets` (each in `[0, span()]`), handed to
    /// `f(k, x)` in order. The default calls [`eval`](Self::eval) for each; a dense output may
    /// share work between successive offsets (the exact integrator rotates its exponentials
    /// from one offset to the next), with results that agree with `eval` to rounding.
    fn eval_each(&self, offsets: &[f64], f: &mut dyn FnMut(usize, &State<N>)) {
        eval_pointwise(self, offsets, f);
    }
    /// Whether every guard watched over this step is proved to have at most one root in it
    /// (the exact integrator's certified scan). The driver then trusts the signs at the two
    /// ends and skips its turning-point search and interior samples.
    fn certified_guards(&self) -> bool {
        false
    }
    /// Guard `guard`'s time derivative and second derivative at offset `s`, from a closed
    /// form the dense output knows, or `None`. With it the driver finds a guard's turning
    /// point inside a step by safeguarded Newton.
    fn guard_rate_closed_form(&self, _guard: usize, _s: f64) -> Option<(f64, f64)> {
        None
    }
    /// Guard `guard`'s value, time derivative and rounding allowance at offset `s`, from a
    /// closed form the dense output knows itself (the exact integrator's scalar guard sums),
    /// or `None`. With it the driver refines crossings by safeguarded Newton instead of its
    /// bracketing root finder, and a value within the allowance of zero is taken as the root.
    fn guard_closed_form(&self, _guard: usize, _s: f64) -> Option<(f64, f64, f64)> {
        None
    }
    /// Refine a crossing of guard `guard` inside this step on the dense output's own closed
    /// form and settle it on the system's guard: the guard has sign `pre` at offset `lo` and
    /// the other sign at `hi` (`bracket = (lo, hi, pre)`); the search starts from `start` and
    /// ends with a bracket no wider than `tol` (or adjacent doubles) whose ends the system's
    /// guard `system_guard(s, x)` reads on the pre and the post side. Returns `None` (the
    /// default) when the dense output has no closed form of the guard; the driver then runs
    /// safeguarded Newton on [`guard_closed_form`](Self::guard_closed_form) or its bracketing
    /// root finder, with states from [`eval`](Self::eval). The exact integrator runs
    /// safeguarded Halley iteration with a predicted stop and shares the exponentials between
    /// successive probes.
    fn refine_closed_form(
        &self,
        _guard: usize,
        _bracket: (f64, f64, f64),
        _tol: f64,
        _start: f64,
        _system_guard: &mut dyn FnMut(f64, &State<N>) -> f64,
    ) -> Option<GuardRoot<N>> {
        None
    }
}

/// [`DenseOutput::eval_each`] by one [`DenseOutput::eval`] per offset (its default, and the
/// fallback of dense outputs that share work only for some steps).
pub(crate) fn eval_pointwise<D: DenseOutput<N> + ?Sized, const N: usize>(
    dense: &D,
    offsets: &[f64],
    f: &mut dyn FnMut(usize, &State<N>),
) {
    for (k, &s) in offsets.iter().enumerate() {
        f(k, &dense.eval(s));
    }
}

/// Why an integrator is (re)started: the driver tells it, so that it can keep what stays valid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Restart {
    /// The start of a run: per-run counters and budgets start afresh.
    Initial,
    /// After an event that changed the mode but not the state: the step-size history may be
    /// kept.
    Switch,
    /// After a reset of the state: the step size is chosen afresh (Hairer's initial-step rule
    /// for Dopri5), as the old one says nothing about the new trajectory.
    Reset,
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

    /// Start (or restart after an event) at `(t, x)` in `mode`; `why` says which.
    fn restart(&mut self, sys: &S, mode: S::Mode, t: f64, x: State<N>, why: Restart) -> Result<()>;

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

/// Smallest relative tolerance accepted: 100 machine epsilons.
pub const MIN_RTOL: f64 = 100.0 * f64::EPSILON;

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
            if !(r.is_finite() && (MIN_RTOL..1.0).contains(&r)) {
                return Err(crate::error::Error::InvalidOption {
                    name: "rtol",
                    value: format!("{r} (component {i})"),
                    why: "must lie in [2.2e-14, 1): below 100 machine epsilons the error \
                          estimate is rounding noise, at 1 or more it controls nothing",
                });
            }
            let a = self.atol[i];
            if !(a.is_finite() && a >= 0.0) {
                return Err(crate::error::Error::InvalidOption {
                    name: "atol",
                    value: format!("{a} (component {i})"),
                    why: "must be finite and >= 0",
                });
            }
        }
        Ok(())
    }

    /// The error weight of component `i` given the magnitudes of the state before and after:
    /// `atol + rtol max(|y0|, |y1|)`. With `atol = 0` (pure relative control) a component that
    /// is zero at both ends is weighed relative to the state's largest component instead, so
    /// that a vanishing component never divides by zero.
    #[inline]
    pub(crate) fn weight(&self, i: usize, yi: f64, ymax: f64) -> f64 {
        let sk = self.atol[i] + self.rtol[i] * yi;
        if sk > 0.0 {
            sk
        } else {
            (self.rtol[i] * ymax).max(f64::MIN_POSITIVE)
        }
    }

    /// The weighted RMS norm of an error vector, Hairer's convention.
    #[inline]
    pub(crate) fn error_norm(&self, err: &State<N>, y0: &State<N>, y1: &State<N>) -> f64 {
        let mut sum = 0.0;
        let mut ymax = f64::NAN; // computed only when a weight needs it
        for i in 0..N {
            let yi = y0[i].abs().max(y1[i].abs());
            let mut sk = self.atol[i] + self.rtol[i] * yi;
            if sk <= 0.0 {
                if err[i] == 0.0 {
                    continue;
                }
                if ymax.is_nan() {
                    ymax = y0.amax().max(y1.amax());
                }
                sk = self.weight(i, yi, ymax);
            }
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
            return Err(crate::error::Error::NonFiniteState { t, index, value });
        }
    }
    Ok(())
}

/// A per-run step budget shared by the integrators: every step (accepted or rejected) takes
/// one unit, and a run that would need more than `max_steps` ends in a clear error naming the
/// budget instead of running on without bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Budget {
    pub(crate) max_steps: usize,
    used: usize,
    /// Whether [`check_reach`](Self::check_reach) ran since the last (re)start.
    checked: bool,
}

impl Budget {
    pub(crate) fn new(max_steps: usize) -> Self {
        Budget {
            max_steps,
            used: 0,
            checked: false,
        }
    }

    /// A (re)start: a new run (`initial`) starts the count afresh; any restart arms the reach
    /// check again.
    pub(crate) fn restart(&mut self, initial: bool) {
        if initial {
            self.used = 0;
        }
        self.checked = false;
    }

    /// Take one step at `t`.
    #[inline]
    pub(crate) fn take(&mut self, t: f64) -> Result<()> {
        if self.used >= self.max_steps {
            return Err(crate::error::Error::MaxStepsReached {
                t,
                max_steps: self.max_steps,
            });
        }
        self.used += 1;
        Ok(())
    }

    /// Fail at once when reaching `t_stop` from `t` with steps no longer than `h` cannot fit in
    /// what is left of the budget (a fixed-step integrator knows this before it starts).
    /// Checked once after each (re)start.
    #[inline]
    pub(crate) fn check_reach(&mut self, t: f64, t_stop: f64, h: f64) -> Result<()> {
        if self.checked {
            return Ok(());
        }
        self.checked = true;
        let needed = ((t_stop - t) / h).ceil();
        let left = (self.max_steps - self.used.min(self.max_steps)) as f64;
        if needed > left {
            return Err(crate::error::Error::StepBudget {
                t,
                t_stop,
                h,
                needed,
                max_steps: self.max_steps,
            });
        }
        Ok(())
    }
}

/// The spacing of `f64` values at `t` (0 at `t = 0`).
pub(crate) fn ulp(t: f64) -> f64 {
    let a = t.abs();
    if a == 0.0 || !a.is_finite() {
        return 0.0;
    }
    f64::from_bits(a.to_bits() + 1) - a
}
