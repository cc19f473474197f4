//! Event location: options, the bracketing root finder, and the per-step guard scan.
//!
//! On every accepted step the driver evaluates each guard watched in the current mode on the
//! step's dense output: at both ends, at optional interior samples, and — when the system gives
//! the guard's time derivative — at the guard's turning point, so that a pair of crossings inside
//! one step is not missed. A sign change that matches the guard's [`Direction`] is refined by a
//! bracketing root finder to the time tolerance; the earliest crossing over all guards wins and
//! guards crossing at the same instant (within the tolerance) are reported together.
//!
//! [`Direction`]: crate::model::Direction

mod root;

pub use root::{Bracket, find_root};

use crate::error::{Error, Result, nonzero_count, positive_option};

/// Stop after the `count`-th occurrence of guard `guard`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terminal {
    /// The guard id.
    pub guard: usize,
    /// Which occurrence ends the run (1 = the first).
    pub count: usize,
}

/// Chattering / Zeno protection: more than `max_events` events within `window` seconds stop
/// the run with [`StopReason::Zeno`](crate::StopReason::Zeno).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZenoGuard {
    /// Largest number of events allowed inside one window.
    pub max_events: usize,
    /// Window length \[s\]. `None`: 1e-6 of the run's time span.
    pub window: Option<f64>,
}

impl Default for ZenoGuard {
    fn default() -> Self {
        ZenoGuard {
            max_events: 20,
            window: None,
        }
    }
}

/// How events are located.
#[derive(Debug, Clone, PartialEq)]
pub struct EventOptions {
    /// Extra equally spaced samples of each guard inside every step (0 = ends only). Needed to
    /// catch two crossings inside one step when the system gives no guard derivative.
    pub interior_samples: usize,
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
            interior_samples: 0,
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
        if let Some(w) = self.zeno.window {
            positive_option("zeno.window", w)?;
        }
        for t in &self.terminal {
            if t.count == 0 {
                return Err(Error::InvalidOption {
                    name: "terminal.count",
                    value: "0".into(),
                    why: "occurrences are counted from 1",
                });
            }
        }
        if self.interior_samples > 10_000 {
            return Err(Error::InvalidOption {
                name: "interior_samples",
                value: format!("{}", self.interior_samples),
                why: "must be at most 10000",
            });
        }
        Ok(())
    }
}
