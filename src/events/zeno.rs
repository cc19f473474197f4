//! The Zeno and chattering monitor: decides from the intervals between event instants alone,
//! independent of the run's length (see [`ZenoGuard`]).

use super::{STALL_EVENTS, ZenoGuard};
use crate::error::{Error, Result};
use crate::integrators::ulp;
use crate::solution::StopReason;

#[derive(Debug, Clone)]
pub(crate) struct ZenoMonitor {
    opts: ZenoGuard,
    last: Option<f64>,
    interval: f64,
    prev_interval: f64,
    shrinking: usize,
    unresolved: usize,
    stalled: usize,
}

impl ZenoMonitor {
    pub fn new(opts: ZenoGuard) -> Self {
        ZenoMonitor {
            opts,
            last: None,
            interval: f64::INFINITY,
            prev_interval: f64::INFINITY,
            shrinking: 0,
            unresolved: 0,
            stalled: 0,
        }
    }

    /// Take the next event instant; `Ok(Some(..))` when the run must stop.
    pub fn push(&mut self, t: f64) -> Result<Option<StopReason>> {
        let Some(last) = self.last.replace(t) else {
            return Ok(None);
        };
        let d = t - last;
        if d <= 4.0 * ulp(t) {
            self.stalled += 1;
            if !self.opts.enabled && self.stalled >= STALL_EVENTS {
                return Err(Error::Stalled {
                    t,
                    events: self.stalled,
                });
            }
        } else {
            self.stalled = 0;
        }
        self.prev_interval = self.interval;
        self.interval = d;
        if d < self.prev_interval {
            self.shrinking += 1;
        } else {
            self.shrinking = 0;
        }
        let resolution = self.opts.resolution + 1000.0 * ulp(t);
        if d <= resolution {
            self.unresolved += 1;
        } else {
            self.unresolved = 0;
        }
        if !self.opts.enabled {
            return Ok(None);
        }
        if self.shrinking >= self.opts.min_shrinking && d <= resolution {
            // Intervals shrinking towards a limit point: sum the geometric series.
            let r = (d / self.prev_interval).clamp(0.0, 0.999);
            return Ok(Some(StopReason::Zeno {
                t,
                accumulation: t + d * r / (1.0 - r),
                events: self.shrinking + 1,
            }));
        }
        if self.unresolved > self.opts.max_events {
            return Ok(Some(StopReason::Chattering {
                t,
                events: self.unresolved,
                resolution,
            }));
        }
        Ok(None)
    }
}
