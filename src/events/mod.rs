//! Event handling as a pipeline of four stages, run by the driver ([`solve`](crate::solve()))
//! on every accepted step of any integrator, so that event semantics are the same for all:
//!
//! 1. **detect** — scan every watched guard over the step's dense output for sign changes
//!    matching its [`Direction`](crate::model::Direction), trusting a certified step's end
//!    signs;
//! 2. **locate** — refine the brackets to the time tolerance; the earliest crossing wins and
//!    the guards crossing within the tolerance of it form a group (within the tolerance, a
//!    few ulps of the time or 1e-12 of the step's length, whichever is largest: roots that
//!    close are one instant under every integrator, however finely it locates), joined by
//!    the guards crossing later in the step that read, at the located state, on their
//!    post-crossing side or within the state's rounding of zero ([`GROUP_ROUNDING`], for
//!    systems that give [`guard_sensitivity`](crate::model::HybridSystem::guard_sensitivity));
//! 3. **resolve** — run every member's action (lowest id first), follow resets that land on
//!    further surfaces (at most [`MAX_CHAIN`] links), drop null events and grazes;
//! 4. **record** — grid samples, dense segments, the event log and the user's
//!    [`Observer`], with the Zeno and chattering monitor ([`ZenoGuard`]).
//!
//! The rules in full: `docs/event-semantics.md`.

mod detect;
mod locate;
mod record;
mod resolve;
mod zeno;

pub use detect::AUTO_INTERIOR_SAMPLES;
pub(crate) use detect::GuardWatch;
pub use locate::GROUP_ROUNDING;
pub(crate) use locate::{Crossing, locate};
pub use record::Observer;
pub(crate) use record::Recorder;
pub use resolve::MAX_CHAIN;
pub(crate) use resolve::{Resolution, resolve};
pub(crate) use zeno::ZenoMonitor;

use crate::error::{Error, Result, nonzero_count, positive_option};

/// Stop after the `count`-th occurrence of guard `guard`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terminal {
    /// The guard id.
    pub guard: usize,
    /// Which occurrence ends the run (1 = the first).
    pub count: usize,
}

/// Zeno and chattering protection, independent of the run's length.
///
/// The driver keeps the intervals between successive event instants. A *resolution* `r` is
/// `resolution` plus 1000 ulps of the current time (the spacing below which event instants
/// cannot be told apart meaningfully).
/// - **Zeno** (an accumulation of events): the last `min_shrinking` intervals each shrank, and
///   the latest is at most `r`. The run stops with [`StopReason::Zeno`](crate::StopReason::Zeno)
///   and the accumulation time estimated from the geometric series of the last two intervals.
/// - **Chattering** (events piling up without a limit point, for example a sliding mode): more
///   than `max_events` consecutive intervals of at most `r` stop the run with
///   [`StopReason::Chattering`](crate::StopReason::Chattering).
///
/// Periodic switching at any rate slower than `r`, for any run length, triggers neither.
/// With `enabled = false` the run goes on; events that stop advancing time at all then end
/// it with [`Error::Stalled`] after [`STALL_EVENTS`] of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZenoGuard {
    /// Whether the guard is on (default: yes).
    pub enabled: bool,
    /// Consecutive shrinking intervals that make an accumulation (default 8).
    pub min_shrinking: usize,
    /// Shortest resolvable interval between events \[s\] (default 1e-9).
    pub resolution: f64,
    /// Consecutive unresolvable intervals that make chattering (default 50).
    pub max_events: usize,
}

/// Events in a row without time advancing (by more than 4 ulps) after which a run whose Zeno
/// guard is off fails with [`Error::Stalled`].
pub const STALL_EVENTS: usize = 10_000;

impl Default for ZenoGuard {
    fn default() -> Self {
        ZenoGuard {
            enabled: true,
            min_shrinking: 8,
            resolution: 1e-9,
            max_events: 50,
        }
    }
}

/// How events are located.
#[derive(Debug, Clone, PartialEq)]
pub struct EventOptions {
    /// Extra equally spaced samples of each guard inside every step (0 = ends only). Needed to
    /// catch two crossings inside one step when the system gives no guard derivative.
    /// `None` (the default): [`AUTO_INTERIOR_SAMPLES`] when a watched guard has no analytic
    /// rate ([`guard_rate`](crate::model::HybridSystem::guard_rate) is `None`), else 0.
    pub interior_samples: Option<usize>,
    /// Use the guard's time derivative (when the system provides it) to find a turning point
    /// inside a step and catch a pair of crossings there. Default: on.
    pub turning_points: bool,
    /// Absolute tolerance on the switching instant (width of the final bracket) \[s\].
    /// `None`: the integrator's suggestion ([`Integrator::suggested_time_tol`]), else four ulps
    /// of the absolute time.
    ///
    /// [`Integrator::suggested_time_tol`]: crate::integrators::Integrator::suggested_time_tol
    pub time_tol: Option<f64>,
    /// Stop the run at these occurrences.
    pub terminal: Vec<Terminal>,
    /// Chattering protection.
    pub zeno: ZenoGuard,
}

impl Default for EventOptions {
    fn default() -> Self {
        EventOptions {
            interior_samples: None,
            turning_points: true,
            time_tol: None,
            terminal: Vec::new(),
            zeno: ZenoGuard::default(),
        }
    }
}

impl EventOptions {
    /// Validate; errors name the option.
    pub fn validate(&self) -> Result<()> {
        if let Some(tol) = self.time_tol {
            positive_option("time_tol", tol)?;
        }
        nonzero_count("zeno.max_events", self.zeno.max_events)?;
        nonzero_count("zeno.min_shrinking", self.zeno.min_shrinking)?;
        positive_option("zeno.resolution", self.zeno.resolution)?;
        for t in &self.terminal {
            if t.count == 0 {
                return Err(Error::InvalidOption {
                    name: "terminal.count",
                    value: "0".into(),
                    why: "occurrences are counted from 1",
                });
            }
        }
        if let Some(n) = self.interior_samples
            && n > 10_000
        {
            return Err(Error::InvalidOption {
                name: "interior_samples",
                value: format!("{n}"),
                why: "must be at most 10000",
            });
        }
        Ok(())
    }
}
