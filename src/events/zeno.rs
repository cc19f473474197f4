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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_switching_never_stops_whatever_the_run_length() {
        // 1e7 switches 0.1 s apart, out to t = 1e6 s; then 1e6 switches 1e-6 s apart.
        let mut m = ZenoMonitor::new(ZenoGuard::default());
        for k in 0..10_000_000u64 {
            assert_eq!(m.push(k as f64 * 0.1).unwrap(), None);
        }
        let mut m = ZenoMonitor::new(ZenoGuard::default());
        for k in 0..1_000_000u64 {
            assert_eq!(m.push(k as f64 * 1e-6).unwrap(), None);
        }
    }

    #[test]
    fn geometric_accumulation_stops_with_the_limit_point() {
        // t_k = 2 - 2^-k: intervals halve, accumulating at t = 2.
        let mut m = ZenoMonitor::new(ZenoGuard::default());
        let mut stop = None;
        for k in 0..200 {
            if let Some(s) = m.push(2.0 - 0.5f64.powi(k)).unwrap() {
                stop = Some((k, s));
                break;
            }
        }
        let (k, s) = stop.expect("no Zeno stop");
        // The first interval at or below 1e-9 s + 1000 ulps (2.2e-13) is 2^-30 = 9.3e-10.
        assert_eq!(k, 30);
        match s {
            StopReason::Zeno { accumulation, .. } => {
                assert!((accumulation - 2.0).abs() < 1e-15, "{accumulation}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn chattering_stops_and_disabled_guard_stalls_only_without_progress() {
        let mut m = ZenoMonitor::new(ZenoGuard::default());
        let mut stop = None;
        for k in 0..1000 {
            if let Some(s) = m.push(1.0 + k as f64 * 1e-12).unwrap() {
                stop = Some((k, s));
                break;
            }
        }
        let (k, s) = stop.expect("no chattering stop");
        assert_eq!(k, 51);
        assert!(
            matches!(s, StopReason::Chattering { events: 51, .. }),
            "{s:?}"
        );
        let mut m = ZenoMonitor::new(ZenoGuard {
            enabled: false,
            ..ZenoGuard::default()
        });
        for k in 0..1000 {
            assert_eq!(m.push(1.0 + k as f64 * 1e-12).unwrap(), None);
        }
        let mut stalled = None;
        for k in 0..2 * STALL_EVENTS {
            if let Err(e) = m.push(2.0) {
                stalled = Some((k, e));
                break;
            }
        }
        assert!(matches!(stalled, Some((_, Error::Stalled { .. }))));
    }
}
