//! Fixed-step classical Runge–Kutta (order 4), for comparisons.

use super::{Budget, DenseOutput, Integrator, Restart, Work, check_finite};
use crate::error::{Error, Result};
use crate::model::{HybridSystem, State};

/// Classical 4th-order Runge–Kutta with a fixed step `h` (the last step of a run, and the step
/// before an event, may be shorter). Dense output is the cubic Hermite interpolant through the
/// step's end points and slopes (3rd order); the end slope is reused as the next step's first
/// stage.
#[derive(Debug, Clone)]
pub struct Rk4<const N: usize> {
    h: f64,
    budget: Budget,
    t: f64,
    x: State<N>,
    k1: State<N>,
    dense: HermiteDense<N>,
    work: Work,
}

impl<const N: usize> Rk4<N> {
    /// A fixed-step RK4 with step `h`.
    /// At most 100,000,000 steps per run (see [`max_steps`](Self::max_steps)).
    pub fn new(h: f64) -> Self {
        Rk4 {
            h,
            budget: Budget::new(100_000_000),
            t: 0.0,
            x: State::<N>::zeros(),
            k1: State::<N>::zeros(),
            dense: HermiteDense::default(),
            work: Work::default(),
        }
    }

    /// Most steps in one run; a run that needs more fails before it starts.
    pub fn max_steps(mut self, n: usize) -> Self {
        self.budget = Budget::new(n);
        self
    }

    /// The step size.
    pub fn step_size(&self) -> f64 {
        self.h
    }
}

impl<S: HybridSystem<N>, const N: usize> Integrator<S, N> for Rk4<N> {
    type Dense = HermiteDense<N>;

    fn name(&self) -> &'static str {
        "rk4"
    }

    fn validate(&self) -> Result<()> {
        if self.h.is_finite() && self.h > 0.0 {
            crate::error::nonzero_count("max_steps", self.budget.max_steps)?;
            Ok(())
        } else {
            Err(Error::InvalidOption {
                name: "h",
                value: format!("{}", self.h),
                why: "the RK4 step must be finite and > 0",
            })
        }
    }

    fn restart(&mut self, sys: &S, mode: S::Mode, t: f64, x: State<N>, why: Restart) -> Result<()> {
        check_finite(t, &x)?;
        self.budget.restart(why == Restart::Initial);
        self.t = t;
        self.x = x;
        self.k1 = sys.flow(mode, t, &x);
        self.work.rhs_evals += 1;
        self.dense = HermiteDense {
            t0: t,
            h: 0.0,
            x0: x,
            x1: x,
            f0: self.k1,
            f1: self.k1,
        };
        Ok(())
    }

    fn step(&mut self, sys: &S, mode: S::Mode, t_stop: f64) -> Result<()> {
        // A breakpoint of the input ends the step; its last stage is taken from the left.
        let knot = sys.next_breakpoint(mode, self.t).filter(|&b| b < t_stop);
        let t_stop = knot.unwrap_or(t_stop);
        let span = t_stop - self.t;
        self.budget.check_reach(self.t, t_stop, self.h)?;
        self.budget.take(self.t)?;
        let h = if self.t + 1.000001 * self.h >= t_stop {
            span
        } else {
            self.h
        };
        let (t, x, k1) = (self.t, self.x, self.k1);
        let k2 = sys.flow(mode, t + 0.5 * h, &(x + k1 * (0.5 * h)));
        let k3 = sys.flow(mode, t + 0.5 * h, &(x + k2 * (0.5 * h)));
        let t1 = if h == span { t_stop } else { t + h };
        let at_knot = knot.is_some() && h == span;
        let t_end = if at_knot { t1.next_down() } else { t + h };
        let k4 = sys.flow(mode, t_end, &(x + k3 * h));
        let x1 = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        check_finite(t1, &x1)?;
        let f1 = sys.flow(mode, if at_knot { t_end } else { t1 }, &x1);
        self.work.rhs_evals += 4;
        self.work.accepted_steps += 1;
        self.dense = HermiteDense {
            t0: t,
            h,
            x0: x,
            x1,
            f0: k1,
            f1,
        };
        self.t = t1;
        self.x = x1;
        self.k1 = if at_knot {
            self.work.rhs_evals += 1;
            sys.flow(mode, t1, &x1)
        } else {
            f1
        };
        Ok(())
    }

    fn t(&self) -> f64 {
        self.t
    }
    fn state(&self) -> &State<N> {
        &self.x
    }
    fn dense(&self) -> &Self::Dense {
        &self.dense
    }
    fn work(&self) -> Work {
        self.work
    }
}

/// Cubic Hermite interpolant through the end points and slopes of a step.
#[derive(Debug, Clone, Copy)]
pub struct HermiteDense<const N: usize> {
    t0: f64,
    h: f64,
    x0: State<N>,
    x1: State<N>,
    f0: State<N>,
    f1: State<N>,
}

impl<const N: usize> Default for HermiteDense<N> {
    fn default() -> Self {
        let z = State::<N>::zeros();
        HermiteDense {
            t0: 0.0,
            h: 0.0,
            x0: z,
            x1: z,
            f0: z,
            f1: z,
        }
    }
}

impl<const N: usize> DenseOutput<N> for HermiteDense<N> {
    fn t_start(&self) -> f64 {
        self.t0
    }
    fn span(&self) -> f64 {
        self.h
    }
    fn eval(&self, s: f64) -> State<N> {
        if self.h == 0.0 {
            return self.x0;
        }
        let th = s / self.h;
        let h00 = (1.0 + 2.0 * th) * (1.0 - th) * (1.0 - th);
        let h10 = th * (1.0 - th) * (1.0 - th);
        let h01 = th * th * (3.0 - 2.0 * th);
        let h11 = th * th * (th - 1.0);
        self.x0 * h00 + self.f0 * (self.h * h10) + self.x1 * h01 + self.f1 * (self.h * h11)
    }
    fn eval_derivative(&self, s: f64) -> State<N> {
        if self.h == 0.0 {
            return self.f0;
        }
        let th = s / self.h;
        let d00 = 6.0 * th * (th - 1.0);
        let d10 = (1.0 - th) * (1.0 - 3.0 * th);
        let d01 = -d00;
        let d11 = th * (3.0 * th - 2.0);
        (self.x0 * d00 + self.x1 * d01) / self.h + self.f0 * d10 + self.f1 * d11
    }
    fn clone_box(&self) -> Box<dyn DenseOutput<N>> {
        Box::new(*self)
    }
}
