//! The result of a run: dense output across events, the event log, work counters and the stop
//! reason.

use crate::error::{Error, Result};
use crate::exact::ExactDense;
use crate::integrators::{DenseOutput, Dopri5Dense, HermiteDense};
use crate::model::State;
use crate::numeric::GuardRoot;
use std::any::Any;

/// An output grid.
#[derive(Debug, Clone, PartialEq)]
pub enum SaveAt {
    /// These times, sorted (those outside the run's span are skipped).
    Times(Vec<f64>),
    /// `t0 + k dt` for `k = 0, 1, ...` up to `t_end`, and `t_end` itself: no grid is stored, so
    /// any number of rows costs no memory.
    Every(f64),
}

impl From<Vec<f64>> for SaveAt {
    fn from(t: Vec<f64>) -> Self {
        SaveAt::Times(t)
    }
}

/// Why a run ended. Every variant is a successful run; failures are [`Error`]s.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum StopReason {
    /// Reached the requested end time.
    Finished,
    /// Stopped at the `count`-th occurrence of guard `guard`, as requested by a
    /// [`Terminal`](crate::events::Terminal).
    Terminal {
        /// The guard.
        guard: usize,
        /// The occurrence.
        count: usize,
    },
    /// The system's [`on_event`](crate::model::HybridSystem::on_event) returned
    /// [`EventAction::Stop`](crate::model::EventAction::Stop).
    Stopped {
        /// The guard whose crossing stopped the run.
        guard: usize,
    },
    /// Event intervals shrank towards a limit point (Zeno behaviour, for example a bouncing
    /// ball coming to rest); see [`ZenoGuard`](crate::events::ZenoGuard).
    Zeno {
        /// Time of the last event \[s\].
        t: f64,
        /// Estimated accumulation time \[s\] (sum of the geometric series of the intervals).
        accumulation: f64,
        /// Consecutive shrinking intervals seen.
        events: usize,
    },
    /// Events piled up closer than the resolution without a limit point (chattering).
    Chattering {
        /// Time of the last event \[s\].
        t: f64,
        /// Consecutive events closer than `resolution`.
        events: usize,
        /// The resolution in force \[s\].
        resolution: f64,
    },
    /// Both modes' flows push the state into a switching surface (a sliding mode); the run
    /// stops there. Wrapped in [`Filippov`](crate::model::Filippov), the same system slides
    /// along the surface instead (the vehicle elements that stick or hold build their sliding
    /// modes themselves).
    Sliding {
        /// The instant \[s\].
        t: f64,
        /// The guard of the surface.
        guard: usize,
    },
}

impl StopReason {
    /// Whether the run ended as asked: at the end time, or at a terminal event the caller
    /// requested. Every other stop ends the run early.
    pub fn is_requested(&self) -> bool {
        matches!(self, StopReason::Finished | StopReason::Terminal { .. })
    }

    /// The instant of an early stop, if it was one.
    pub fn early_stop_time(&self) -> Option<f64> {
        match *self {
            StopReason::Zeno { t, .. }
            | StopReason::Chattering { t, .. }
            | StopReason::Sliding { t, .. } => Some(t),
            _ => None,
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Finished => write!(f, "reached the end time"),
            StopReason::Terminal { guard, count } => {
                write!(f, "terminal event: occurrence {count} of guard {guard}")
            }
            StopReason::Stopped { guard } => {
                write!(f, "the model stopped the run at guard {guard}")
            }
            StopReason::Zeno {
                t,
                accumulation,
                events,
            } => write!(
                f,
                "Zeno behaviour: event intervals shrank {events} times in a row and accumulate at t = {accumulation} s (last event at t = {t} s)"
            ),
            StopReason::Chattering {
                t,
                events,
                resolution,
            } => write!(
                f,
                "chattering: {events} events in a row less than {resolution:e} s apart, up to t = {t} s"
            ),
            StopReason::Sliding { t, guard } => write!(
                f,
                "sliding mode on guard {guard} at t = {t} s: both modes push the state into the surface (wrap the system in `model::Filippov` to slide along it)"
            ),
        }
    }
}

/// What an event did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Mode switch and/or state reset.
    Switch,
    /// Recorded only.
    Record,
    /// Ended the run.
    Stop,
}

/// The guards of one logged event, lowest id first: inline up to four (no allocation per
/// event unless more guards cross together); it dereferences to a slice.
pub type EventGuards = smallvec::SmallVec<[usize; 4]>;

/// One entry of the event log.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Event<M, const N: usize> {
    /// The switching instant \[s\] (the post-crossing end of the final bracket).
    pub t: f64,
    /// Guards that crossed at this instant (within the time tolerance), lowest id first. Every
    /// one's action was applied, in this order (see [`events`](crate::events)).
    pub guards: EventGuards,
    /// Mode before the event.
    pub mode_before: M,
    /// Mode after the event.
    pub mode_after: M,
    /// State just before the event (left limit).
    pub state_before: State<N>,
    /// State after the reset.
    pub state_after: State<N>,
    /// What the event did.
    pub kind: EventKind,
    /// Width of the final root bracket, as an offset inside the step \[s\].
    pub bracket_width: f64,
    /// Start of the step in which the event was located \[s\].
    pub step_start: f64,
    /// Offset of the event from the start of that step \[s\]. `step_start + offset` is `t`
    /// up to rounding of the sum.
    pub offset: f64,
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Right-hand-side evaluations (closed-form evaluations for the exact integrator).
    pub rhs_evals: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
    /// Events logged.
    pub events: usize,
    /// Guard evaluations, root finding included.
    pub guard_evals: usize,
    /// Guard evaluations spent inside the root finder.
    pub root_evals: usize,
}

/// One piece of dense output: a (possibly cut) accepted step in one mode.
#[derive(Debug)]
pub struct Segment<M, const N: usize> {
    /// The mode during the segment.
    pub mode: M,
    /// Start time \[s\].
    pub t_start: f64,
    /// End time \[s\] (an event instant, or the end of the step).
    pub t_end: f64,
    /// The step's continuous output.
    pub dense: StoredDense<N>,
}

impl<M, const N: usize> Segment<M, N> {
    /// State at absolute time `t` (extrapolates outside the segment).
    pub fn eval(&self, t: f64) -> State<N> {
        self.dense.eval(t - self.dense.t_start())
    }
    /// Time derivative of the state at `t`.
    pub fn eval_derivative(&self, t: f64) -> State<N> {
        self.dense.eval_derivative(t - self.dense.t_start())
    }
}

/// States on a time grid, with the mode at each point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Samples<M, const N: usize> {
    /// Times \[s\]. At an event instant two rows share the time: the left limit, then the
    /// post-event state.
    pub t: Vec<f64>,
    /// States.
    pub x: Vec<State<N>>,
    /// Modes.
    pub mode: Vec<M>,
}

impl<M, const N: usize> Default for Samples<M, N> {
    fn default() -> Self {
        Samples {
            t: Vec::new(),
            x: Vec::new(),
            mode: Vec::new(),
        }
    }
}

impl<M, const N: usize> Samples<M, N> {
    /// Append a row.
    pub fn push(&mut self, t: f64, x: State<N>, mode: M) {
        self.t.push(t);
        self.x.push(x);
        self.mode.push(mode);
    }
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The result of [`solve`](crate::solve()).
#[derive(Debug)]
pub struct Solution<M, const N: usize> {
    /// Name of the integrator that produced it.
    pub integrator: &'static str,
    /// Start time \[s\].
    pub t0: f64,
    /// Initial state.
    pub x0: State<N>,
    /// Mode at the start (after resolving a start on a switching surface).
    pub mode0: M,
    /// Time reached \[s\].
    pub t_final: f64,
    /// State at `t_final`.
    pub x_final: State<N>,
    /// Mode at `t_final`.
    pub mode_final: M,
    /// The event log, in time order.
    pub events: Vec<Event<M, N>>,
    /// Work counters.
    pub stats: Stats,
    /// Why the run ended.
    pub stop: StopReason,
    /// States on the grid requested with [`SolveOptions::save_at`](crate::SolveOptions::save_at),
    /// event instants included.
    pub samples: Samples<M, N>,
    pub(crate) segments: Vec<Segment<M, N>>,
}

/// Everything but the dense output (which is a function, not data): the integrator, start
/// and end, the event log, the work counters, the stop reason and the samples.
impl<M: serde::Serialize, const N: usize> serde::Serialize for Solution<M, N> {
    fn serialize<Ser: serde::Serializer>(
        &self,
        s: Ser,
    ) -> std::result::Result<Ser::Ok, Ser::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Solution", 11)?;
        st.serialize_field("integrator", self.integrator)?;
        st.serialize_field("t0", &self.t0)?;
        st.serialize_field("x0", &self.x0)?;
        st.serialize_field("mode0", &self.mode0)?;
        st.serialize_field("t_final", &self.t_final)?;
        st.serialize_field("x_final", &self.x_final)?;
        st.serialize_field("mode_final", &self.mode_final)?;
        st.serialize_field("events", &self.events)?;
        st.serialize_field("stats", &self.stats)?;
        st.serialize_field("stop", &self.stop)?;
        st.serialize_field("samples", &self.samples)?;
        st.end()
    }
}

impl<M: Copy, const N: usize> Solution<M, N> {
    /// The dense-output segments, in time order (empty when dense output was turned off).
    pub fn segments(&self) -> &[Segment<M, N>] {
        &self.segments
    }

    fn check_t(&self, t: f64) -> Result<()> {
        if self.segments.is_empty() {
            return Err(Error::InvalidOption {
                name: "dense",
                value: "false".into(),
                why: "this solution keeps no dense output; solve with SolveOptions { dense: true, .. }",
            });
        }
        // A few ulps of slack, so that a grid computed as t_end * k / n is accepted.
        let slack = 4.0 * f64::EPSILON * self.t0.abs().max(self.t_final.abs());
        if !(t >= self.t0 - slack && t <= self.t_final + slack) {
            return Err(Error::InvalidOption {
                name: "t",
                value: format!("{t}"),
                why: "outside the solved time span",
            });
        }
        Ok(())
    }

    /// Index of the segment that holds `t`, right-continuous: at an event instant, the segment
    /// that starts there.
    fn index_right(&self, t: f64) -> usize {
        let i = self.segments.partition_point(|s| s.t_start <= t);
        i.saturating_sub(1)
    }

    /// Index of the segment that holds `t` from the left: at an event instant, the segment
    /// that ends there.
    fn index_left(&self, t: f64) -> usize {
        let i = self.segments.partition_point(|s| s.t_end < t);
        i.min(self.segments.len() - 1)
    }

    /// State at `t`, right-continuous at events (the post-reset state at an event instant).
    pub fn eval(&self, t: f64) -> Result<State<N>> {
        self.check_t(t)?;
        Ok(self.segments[self.index_right(t)].eval(t))
    }

    /// Left limit of the state at `t` (the pre-event state at an event instant).
    pub fn eval_left(&self, t: f64) -> Result<State<N>> {
        self.check_t(t)?;
        Ok(self.segments[self.index_left(t)].eval(t))
    }

    /// Time derivative of the state at `t` (right-continuous).
    pub fn eval_derivative(&self, t: f64) -> Result<State<N>> {
        self.check_t(t)?;
        Ok(self.segments[self.index_right(t)].eval_derivative(t))
    }

    /// Mode at `t` (right-continuous).
    pub fn mode_at(&self, t: f64) -> Result<M> {
        self.check_t(t)?;
        Ok(self.segments[self.index_right(t)].mode)
    }

    /// Call `f(t, mode, x)` for every time of the sorted `grid`, with the mode and state
    /// right-continuous at events as [`Solution::mode_at`] and [`Solution::eval`] give them,
    /// but walking the segments once instead of searching them per point, and evaluating
    /// each segment's points together ([`DenseOutput::eval_each`]: the exact integrator's
    /// states then agree with `eval` to rounding, not bit for bit). No event rows are
    /// inserted; see [`Solution::sample`] for those.
    ///
    /// ```
    /// use jounce::model::vehicle::{HarmonicRoad, Vehicle, presets};
    /// use jounce::{exact::Exact, solve, SolveOptions};
    /// let road = HarmonicRoad { amplitude: 1.0, freq_hz: 2.0 };
    /// let car = Vehicle::<4>::system(&presets::preset("paper").unwrap(), road).unwrap();
    /// let ivp = car.description().ivp_at_rest(1.0);
    /// let sol = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    /// let grid: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
    /// let mut n = 0;
    /// sol.for_each_sorted(&grid, |t, mode, x| {
    ///     assert_eq!(mode, sol.mode_at(t).unwrap());
    ///     assert!((x - sol.eval(t).unwrap()).amax() <= 1e-13 * x.amax());
    ///     n += 1;
    /// }).unwrap();
    /// assert_eq!(n, 101);
    /// ```
    pub fn for_each_sorted(
        &self,
        grid: &[f64],
        mut f: impl FnMut(f64, M, &State<N>),
    ) -> Result<()> {
        Self::check_sorted(grid)?;
        let (Some(&first), Some(&last)) = (grid.first(), grid.last()) else {
            return Ok(());
        };
        self.check_t(first)?;
        self.check_t(last)?;
        // The index `index_right` gives: the last segment starting at or before t (or 0).
        let mut i = self.index_right(first);
        let mut offsets: Vec<f64> = Vec::new();
        let mut k0 = 0;
        while k0 < grid.len() {
            while i + 1 < self.segments.len() && self.segments[i + 1].t_start <= grid[k0] {
                i += 1;
            }
            // The run of grid points in segment i, evaluated together.
            let next_start = self
                .segments
                .get(i + 1)
                .map_or(f64::INFINITY, |s| s.t_start);
            let k1 = k0 + grid[k0..].partition_point(|&t| t < next_start);
            let seg = &self.segments[i];
            let t_a = seg.dense.t_start();
            offsets.clear();
            offsets.extend(grid[k0..k1].iter().map(|&t| t - t_a));
            seg.dense
                .eval_each(&offsets, &mut |k, x| f(grid[k0 + k], seg.mode, x));
            k0 = k1;
        }
        Ok(())
    }

    fn check_sorted(grid: &[f64]) -> Result<()> {
        if grid
            .windows(2)
            .any(|w| w[0].partial_cmp(&w[1]).is_none_or(|o| o.is_gt()))
        {
            return Err(Error::InvalidOption {
                name: "grid",
                value: format!("{} points", grid.len()),
                why: "must be sorted in increasing order (and contain no NaN)",
            });
        }
        Ok(())
    }

    /// Sample on a sorted grid inside the solved span, with every event instant inside the
    /// grid's range inserted (two rows each: left limit and post-event state).
    pub fn sample(&self, grid: &[f64]) -> Result<Samples<M, N>> {
        Self::check_sorted(grid)?;
        let mut out = Samples::default();
        let (Some(&first), Some(&last)) = (grid.first(), grid.last()) else {
            return Ok(out);
        };
        self.check_t(first)?;
        self.check_t(last)?;
        let mut ev = self
            .events
            .iter()
            .filter(|e| e.t >= first && e.t <= last)
            .peekable();
        let mut last_event = f64::NAN;
        for &t in grid {
            while let Some(e) = ev.peek() {
                if e.t <= t {
                    out.push(e.t, e.state_before, e.mode_before);
                    out.push(e.t, e.state_after, e.mode_after);
                    last_event = e.t;
                    ev.next();
                } else {
                    break;
                }
            }
            if t == last_event {
                continue; // the post-event row already stands for this grid point
            }
            let i = self.index_right(t);
            out.push(t, self.segments[i].eval(t), self.segments[i].mode);
        }
        Ok(out)
    }

    /// Switching instants of all events \[s\].
    pub fn event_times(&self) -> Vec<f64> {
        self.events.iter().map(|e| e.t).collect()
    }
}

/// The dense output of one stored step: inline for the built-in integrators, boxed for others.
#[derive(Debug)]
pub enum StoredDense<const N: usize> {
    /// A Dormand–Prince step.
    Dopri5(Dopri5Dense<N>),
    /// An RK4 step (cubic Hermite interpolant).
    Hermite(HermiteDense<N>),
    /// A scan step of the exact integrator (the closed form).
    Exact(ExactDense<N>),
    /// Any other integrator's dense output.
    Boxed(Box<dyn DenseOutput<N>>),
}

impl<const N: usize> StoredDense<N> {
    /// A stored copy of `dense`: inline for the built-in integrators' dense outputs (no heap
    /// allocation per step; the exact integrator's without its per-step evaluation cache),
    /// boxed for any other.
    pub fn of<D: DenseOutput<N> + 'static>(dense: &D) -> Self {
        let any = dense as &dyn Any;
        if let Some(d) = any.downcast_ref::<Dopri5Dense<N>>() {
            StoredDense::Dopri5(*d)
        } else if let Some(d) = any.downcast_ref::<HermiteDense<N>>() {
            StoredDense::Hermite(*d)
        } else if let Some(d) = any.downcast_ref::<ExactDense<N>>() {
            StoredDense::Exact(d.without_cache())
        } else if let Some(d) = any.downcast_ref::<StoredDense<N>>() {
            match d {
                StoredDense::Dopri5(d) => StoredDense::Dopri5(*d),
                StoredDense::Hermite(d) => StoredDense::Hermite(*d),
                StoredDense::Exact(d) => StoredDense::Exact(d.without_cache()),
                StoredDense::Boxed(d) => StoredDense::Boxed(d.clone_box()),
            }
        } else {
            StoredDense::Boxed(dense.clone_box())
        }
    }

    fn inner(&self) -> &dyn DenseOutput<N> {
        match self {
            StoredDense::Dopri5(d) => d,
            StoredDense::Hermite(d) => d,
            StoredDense::Exact(d) => d,
            StoredDense::Boxed(d) => d.as_ref(),
        }
    }
}

impl<const N: usize> DenseOutput<N> for StoredDense<N> {
    fn t_start(&self) -> f64 {
        self.inner().t_start()
    }
    fn span(&self) -> f64 {
        self.inner().span()
    }
    fn eval(&self, s: f64) -> State<N> {
        self.inner().eval(s)
    }
    fn eval_row(&self, s: f64) -> State<N> {
        self.inner().eval_row(s)
    }
    fn eval_derivative(&self, s: f64) -> State<N> {
        self.inner().eval_derivative(s)
    }
    fn eval_with_derivative(&self, s: f64) -> (State<N>, State<N>) {
        self.inner().eval_with_derivative(s)
    }
    fn eval_each(&self, offsets: &[f64], f: &mut dyn FnMut(usize, &State<N>)) {
        self.inner().eval_each(offsets, f)
    }
    fn clone_box(&self) -> Box<dyn DenseOutput<N>> {
        self.inner().clone_box()
    }
    fn certified_guards(&self) -> bool {
        self.inner().certified_guards()
    }
    fn guard_rate_closed_form(&self, guard: usize, s: f64) -> Option<(f64, f64)> {
        self.inner().guard_rate_closed_form(guard, s)
    }
    fn guard_closed_form(&self, guard: usize, s: f64) -> Option<(f64, f64, f64)> {
        self.inner().guard_closed_form(guard, s)
    }
    fn refine_closed_form(
        &self,
        guard: usize,
        bracket: (f64, f64, f64),
        tol: f64,
        start: f64,
        system_guard: &mut dyn FnMut(f64, &State<N>) -> f64,
    ) -> Option<GuardRoot<N>> {
        self.inner()
            .refine_closed_form(guard, bracket, tol, start, system_guard)
    }
}
