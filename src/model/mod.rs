//! Hybrid-system vocabulary (modes, flows, guards, resets) and the models built on it.
//!
//! A hybrid system of state dimension `N` has a finite set of *modes* (an enum of the user's).
//! In each mode the state follows a *flow* `dx/dt = f_m(t, x)`. *Guards* `g_i(t, x)` are watched
//! while a mode is active; when one crosses zero in its [`Direction`], an *event* fires and the
//! system's [`HybridSystem::on_event`] decides what happens: switch to another mode and
//! optionally *reset* the state, only record the crossing, or stop the run.
//!
//! A plain smooth ODE is the one-mode special case: implement [`HybridSystem::flow`] and leave
//! the guard methods at their defaults.
//!
//! Piecewise-linear systems ([`PiecewiseLinear`]) additionally expose their matrices so that the
//! [exact integrator](crate::exact) can solve them in closed form.

pub mod declared;
pub mod filippov;
pub mod iso8608;
mod ivp;
mod labelled;
pub mod profile;
pub mod pwl;
mod quarter_car_params;
pub mod testbed;
pub mod vehicle;

pub use declared::{Declare, Declared, GuardSpec, ModeSpec, ModeTable, Transition};
pub use filippov::{Filippov, FilippovMode};
pub use ivp::Ivp;
pub use labelled::Labelled;
pub use profile::Profile;
pub use pwl::{
    Coordinates, ExpPolyTerm, Forcing, InputTerm, LinearGuard, PiecewiseLinear, TimeFunction,
    pwl_departure_sign, pwl_next_breakpoint,
};
pub use quarter_car_params::{
    MAX_CONFIG_BYTES, PARAM_PRESETS, QuarterCarParams, load_params, parse_params,
};

use nalgebra::SVector;
use std::fmt::Debug;

/// A state vector of dimension `N` (on the stack, `Copy`).
pub type State<const N: usize> = SVector<f64, N>;

/// Which zero crossings of a guard fire an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// From negative to positive.
    Rising,
    /// From positive to negative.
    Falling,
    /// Either way.
    Either,
}

impl Direction {
    /// Whether a change of sign from `before` to `after` is a crossing in this direction.
    /// Zero on either side is not a crossing (the caller resolves signs of exact zeros).
    pub fn accepts(self, before: f64, after: f64) -> bool {
        match self {
            Direction::Rising => before < 0.0 && after > 0.0,
            Direction::Falling => before > 0.0 && after < 0.0,
            Direction::Either => (before < 0.0 && after > 0.0) || (before > 0.0 && after < 0.0),
        }
    }

    /// Whether a guard moving with time derivative `rate` through zero crosses in this direction.
    pub fn accepts_rate(self, rate: f64) -> bool {
        self.accepts(-rate, rate)
    }
}

/// What an event does: the system's answer in [`HybridSystem::on_event`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventAction<M, const N: usize> {
    /// Continue in `mode` from `state` (the reset map's value; the pre-event state for an
    /// identity reset).
    Switch {
        /// The mode after the event.
        mode: M,
        /// The state after the reset.
        state: State<N>,
    },
    /// Record the crossing and carry on unchanged.
    Record,
    /// Record the crossing and end the run ([`StopReason::Stopped`](crate::StopReason::Stopped)).
    Stop,
}

/// A hybrid dynamical system with state dimension `N`.
///
/// Only [`flow`](Self::flow) is required. Guards are numbered `0..guard_count()`; a guard is
/// watched in a mode when [`guard_direction`](Self::guard_direction) returns `Some`.
pub trait HybridSystem<const N: usize> {
    /// The discrete modes (an enum of the user's; a unit type for a plain ODE).
    type Mode: Copy + PartialEq + Debug + Send + Sync + 'static;

    /// The flow of `mode`: `dx/dt` at `(t, x)`.
    fn flow(&self, mode: Self::Mode, t: f64, x: &State<N>) -> State<N>;

    /// Number of guard functions (ids `0..guard_count()`). Default: none.
    fn guard_count(&self) -> usize {
        0
    }

    /// The crossing direction that fires guard `guard` in `mode`, or `None` if it is not watched
    /// there. Default: not watched.
    fn guard_direction(&self, _mode: Self::Mode, _guard: usize) -> Option<Direction> {
        None
    }

    /// Value of guard `guard` at `(t, x)` in `mode`. Default: 1 (never crosses).
    fn guard(&self, _mode: Self::Mode, _guard: usize, _t: f64, _x: &State<N>) -> f64 {
        1.0
    }

    /// Time derivative of guard `guard` along the flow, given the state `x` and its derivative
    /// `dx`. Optional: when given, event location also catches a pair of crossings inside one
    /// step (a turning point of the guard) and the start mode on a switching surface is chosen
    /// without finite differences. Default: `None`.
    fn guard_rate(
        &self,
        _mode: Self::Mode,
        _guard: usize,
        _t: f64,
        _x: &State<N>,
        _dx: &State<N>,
    ) -> Option<f64> {
        None
    }

    /// How much guard `guard`'s value can move per unit move of every state component, in
    /// `mode`: `|c|_1` for a linear guard `c · x + d(t)`. Optional: when given, a guard that
    /// crosses in the same step as the earliest crossing and reads within the state's rounding
    /// of zero at it ([`GROUP_ROUNDING`](crate::events::GROUP_ROUNDING) `* sensitivity *
    /// |x|_inf`) crosses with it, as one event: the twin guards of a symmetric model, whose
    /// roots only rounding tells apart, then cross together under every integrator, however
    /// slowly they cross. And a guard exactly at zero whose dip below it, from a rate that
    /// opposes its departure side, stays within that rounding is not taken for a crossing
    /// and a crossing back (`docs/event-semantics.md`). Default: `None` (only the time
    /// window groups).
    fn guard_sensitivity(&self, _mode: Self::Mode, _guard: usize) -> Option<f64> {
        None
    }

    /// What a crossing of `guard` in `mode` at `(t, x)` does. Default: [`EventAction::Record`].
    fn on_event(
        &self,
        _mode: Self::Mode,
        _guard: usize,
        _t: f64,
        _x: &State<N>,
    ) -> EventAction<Self::Mode, N> {
        EventAction::Record
    }

    /// The first time after `t` at which `mode`'s flow or a watched guard stops being smooth
    /// in time (a knot of a road profile), if any. Every integrator ends a step there and
    /// evaluates the step's end from the left, so a kink or jump of the input is never
    /// stepped over. Default: none.
    fn next_breakpoint(&self, _mode: Self::Mode, _t: f64) -> Option<f64> {
        None
    }

    /// For a guard that is a *clock* (a guard of time alone whose zeros are instants the
    /// model defines, such as a sampled controller's samples): its first instant after `t`.
    /// The event driver fires a clock exactly at its instants, in the step that holds one
    /// (each instant must be a [breakpoint](Self::next_breakpoint), so that a step ends
    /// there: it then fires at the step's end, with the step's end state), whatever its
    /// direction, and never locates it from its values, which round to noise of either sign
    /// around each zero. `None` (a guard located from its values) by default.
    fn clock_instant(&self, _mode: Self::Mode, _guard: usize, _t: f64) -> Option<f64> {
        None
    }

    /// A short name of the guard for event logs and files. Default: `g<id>`.
    fn guard_name(&self, guard: usize) -> String {
        format!("g{guard}")
    }

    /// The mode to start in when the run begins at `(t, x)` and the caller proposed `mode`.
    ///
    /// The default handles a start point that lies on a switching surface (the paper's Eq. 12
    /// generalised): for each guard watched in `mode` whose value is exactly zero, the sign of
    /// its time derivative along `mode`'s flow decides; if the guard is about to cross in its
    /// direction, the event's action is applied (up to a few times, to settle chains). The time
    /// derivative comes from [`guard_rate`](Self::guard_rate), or a central difference along the
    /// flow when that is `None`. A start point off every switching surface keeps `mode`.
    fn resolve_start_mode(&self, mode: Self::Mode, t: f64, x: &State<N>) -> Self::Mode {
        settle_start_mode(self, mode, t, x, 4, |m, g| self.departure_sign(m, g, t, x))
    }

    /// The side guard `guard` leaves zero to from `(t, x)` along `mode`'s flow: the sign of
    /// its first non-vanishing time derivative there, taken from the right of `t` (after a
    /// knot of the input, the new piece decides), or 0 when every derivative examined
    /// vanishes (a guard resting on its surface, as a damper of a car at rest does).
    ///
    /// The driver asks it wherever a watched guard sits exactly at zero at a point where the
    /// run starts, restarts after an event, or a step ends (a road knot, any forcing
    /// breakpoint): a departure into the side that crosses in the guard's direction is an
    /// event there. Default: the sign of the first derivative ([`guard_rate_along_flow`]);
    /// piecewise-linear systems examine higher orders exactly ([`pwl_departure_sign`],
    /// which [`Declared`] systems use).
    fn departure_sign(&self, mode: Self::Mode, guard: usize, t: f64, x: &State<N>) -> f64 {
        let r = guard_rate_along_flow(self, mode, guard, t, x);
        if r > 0.0 {
            1.0
        } else if r < 0.0 {
            -1.0
        } else {
            0.0
        }
    }
}

/// The start-on-a-surface rule shared by the default and by declared systems: for up to
/// `rounds` rounds, the first watched guard that is exactly zero at `(t, x)` and about to
/// cross in its direction (the sign of `sign(mode, guard)`) has its event's switch applied.
pub(crate) fn settle_start_mode<S: HybridSystem<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    t: f64,
    x: &State<N>,
    rounds: usize,
    sign: impl Fn(S::Mode, usize) -> f64,
) -> S::Mode {
    let mut mode = mode;
    for _ in 0..rounds {
        let mut switched = false;
        for g in 0..sys.guard_count() {
            let Some(dir) = sys.guard_direction(mode, g) else {
                continue;
            };
            if sys.guard(mode, g, t, x) != 0.0 {
                continue;
            }
            let rate = sign(mode, g);
            if rate != 0.0
                && dir.accepts_rate(rate)
                && let EventAction::Switch { mode: next, .. } = sys.on_event(mode, g, t, x)
                && next != mode
            {
                mode = next;
                switched = true;
                break;
            }
        }
        if !switched {
            break;
        }
    }
    mode
}

/// Time derivative of a guard along the flow of `mode` at `(t, x)`: the system's
/// [`HybridSystem::guard_rate`] if it gives one, else a central difference along the flow.
pub fn guard_rate_along_flow<S: HybridSystem<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    guard: usize,
    t: f64,
    x: &State<N>,
) -> f64 {
    guard_rate_along(sys, mode, guard, t, x, &sys.flow(mode, t, x))
}

/// Time derivative of guard `guard` of `mode` at `(t, x)` along a motion with state
/// derivative `dx` (any flow's, not only `mode`'s): the system's [`HybridSystem::guard_rate`]
/// if it gives one, else a central difference along `dx`.
pub fn guard_rate_along<S: HybridSystem<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    guard: usize,
    t: f64,
    x: &State<N>,
    dx: &State<N>,
) -> f64 {
    if let Some(r) = sys.guard_rate(mode, guard, t, x, dx) {
        return r;
    }
    let scale = x.amax().max(1.0) / dx.amax().max(1e-300);
    let h = (f64::EPSILON.cbrt() * scale).min(1e-3 * (1.0 + t.abs()));
    let gp = sys.guard(mode, guard, t + h, &(x + dx * h));
    let gm = sys.guard(mode, guard, t - h, &(x - dx * h));
    (gp - gm) / (2.0 * h)
}

/// A plain ODE `dx/dt = f(t, x)` as a one-mode hybrid system with no guards.
///
/// ```
/// use jounce::model::{Ode, State};
/// let decay = Ode::new(|_t: f64, x: &State<1>| -x);
/// # let _ = decay;
/// ```
#[derive(Clone)]
pub struct Ode<F> {
    f: F,
}

impl<F> Ode<F> {
    /// Wrap a right-hand side.
    pub fn new(f: F) -> Self {
        Ode { f }
    }
}

impl<F, const N: usize> HybridSystem<N> for Ode<F>
where
    F: Fn(f64, &State<N>) -> State<N>,
{
    type Mode = ();
    fn flow(&self, _mode: (), t: f64, x: &State<N>) -> State<N> {
        (self.f)(t, x)
    }
}
