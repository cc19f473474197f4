//! Stage 4, *record*: grid samples, dense segments and the event log, kept in the
//! [`Solution`](crate::Solution) and/or handed to an [`Observer`] as they are produced (so that
//! a long run can stream its output with flat memory).

use crate::error::Result;
use crate::integrators::DenseOutput;
use crate::model::State;
use crate::solution::{Event, Samples, SaveAt, Segment, StoredDense};

/// Receives the run's output while it is produced: grid samples (event instants included, two
/// rows each) and events, in time order. An error returned here ends the run with that error.
///
/// `()` is the observer that does nothing.
pub trait Observer<M, const N: usize> {
    /// A row of the output grid (or one side of an event instant).
    fn sample(&mut self, _t: f64, _x: &State<N>, _mode: M) -> Result<()> {
        Ok(())
    }
    /// An event, as logged.
    fn event(&mut self, _event: &Event<M, N>) -> Result<()> {
        Ok(())
    }
    /// A piece `[t_a, t_b]` of an accepted step, in `mode`, with the step's continuous
    /// solution `dense` (evaluated at offsets from `dense.t_start()`): every piece of the run
    /// once, in time order, before the grid rows it holds. For quantities between the grid
    /// rows (continuous extrema); the default ignores it.
    fn span<D: DenseOutput<N> + ?Sized>(
        &mut self,
        _dense: &D,
        _t_a: f64,
        _t_b: f64,
        _mode: M,
    ) -> Result<()> {
        Ok(())
    }
}

impl<M, const N: usize> Observer<M, N> for () {}

/// The output grid and how far it has been recorded.
#[derive(Debug)]
enum GridCursor<'a> {
    None,
    Times {
        t: &'a [f64],
        next: usize,
    },
    Every {
        t0: f64,
        dt: f64,
        k: u64,
        t_end: f64,
        end_done: bool,
    },
}

/// The `k`-th point of a uniform grid.
#[inline]
fn every(t0: f64, dt: f64, k: u64) -> f64 {
    t0 + k as f64 * dt
}

impl GridCursor<'_> {
    fn peek(&self) -> Option<f64> {
        match *self {
            GridCursor::None => None,
            GridCursor::Times { t, next } => t.get(next).copied(),
            GridCursor::Every {
                t0,
                dt,
                k,
                t_end,
                end_done,
            } => {
                let t = every(t0, dt, k);
                if t <= t_end {
                    Some(t)
                } else if !end_done {
                    Some(t_end)
                } else {
                    None
                }
            }
        }
    }
    fn advance(&mut self) {
        match self {
            GridCursor::None => {}
            GridCursor::Times { next, .. } => *next += 1,
            GridCursor::Every {
                t0,
                dt,
                k,
                t_end,
                end_done,
            } => {
                let t = every(*t0, *dt, *k);
                if t <= *t_end {
                    if t == *t_end {
                        *end_done = true;
                    }
                    *k += 1;
                } else {
                    *end_done = true;
                }
            }
        }
    }
}

/// What a run keeps and streams.
pub(crate) struct Recorder<'a, M, O, const N: usize> {
    grid: GridCursor<'a>,
    /// Add every event's two rows to the grid.
    event_rows: bool,
    t_end: f64,
    keep_samples: bool,
    keep_events: bool,
    keep_dense: bool,
    pub samples: Samples<M, N>,
    pub events: Vec<Event<M, N>>,
    pub segments: Vec<Segment<M, N>>,
    pub observer: &'a mut O,
    /// The run is handed to the observer's [`Observer::span`] up to this time.
    covered: f64,
}

impl<'a, M: Copy, O: Observer<M, N>, const N: usize> Recorder<'a, M, O, N> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        save_at: Option<&'a SaveAt>,
        event_rows: bool,
        t0: f64,
        t_end: f64,
        keep_samples: bool,
        keep_events: bool,
        keep_dense: bool,
        observer: &'a mut O,
    ) -> Self {
        let grid = match save_at {
            None => GridCursor::None,
            Some(SaveAt::Times(t)) => GridCursor::Times {
                t,
                next: t.partition_point(|&s| s < t0),
            },
            Some(&SaveAt::Every(dt)) => GridCursor::Every {
                t0,
                dt,
                k: 0,
                t_end,
                end_done: false,
            },
        };
        Recorder {
            grid,
            event_rows,
            t_end,
            keep_samples,
            keep_events,
            keep_dense,
            samples: Samples::default(),
            events: Vec::new(),
            segments: Vec::new(),
            observer,
            covered: t0,
        }
    }

    fn sample(&mut self, t: f64, x: State<N>, mode: M) -> Result<()> {
        self.observer.sample(t, &x, mode)?;
        if self.keep_samples {
            self.samples.push(t, x, mode);
        }
        Ok(())
    }

    /// Record grid points in `[t_a, t_b)` of the step `dense` (and `t_b` itself when it is the
    /// end of the run).
    pub fn grid<D: DenseOutput<N> + ?Sized>(&mut self, dense: &D, t_b: f64, mode: M) -> Result<()> {
        let t_a = dense.t_start();
        let from = self.covered.max(t_a);
        if t_b >= from {
            self.observer.span(dense, from, t_b, mode)?;
            self.covered = t_b;
        }
        while let Some(t) = self.grid.peek() {
            if t < t_b || (t_b >= self.t_end && t <= t_b) {
                self.sample(t, dense.eval_row(t - t_a), mode)?;
                self.grid.advance();
            } else {
                break;
            }
        }
        Ok(())
    }

    /// Grid points left at the end of a finished run (at `t_end` itself).
    pub fn finish(&mut self, x: State<N>, mode: M) -> Result<()> {
        while let Some(t) = self.grid.peek().filter(|&t| t <= self.t_end) {
            self.sample(t, x, mode)?;
            self.grid.advance();
        }
        Ok(())
    }

    /// Keep the step `dense` up to `t_b` as a dense segment.
    pub fn segment<D: DenseOutput<N> + 'static>(&mut self, dense: &D, t_b: f64, mode: M) {
        if self.keep_dense {
            self.segments.push(Segment {
                mode,
                t_start: dense.t_start(),
                t_end: t_b,
                dense: StoredDense::of(dense),
            });
        }
    }

    /// Log an event (and, on a grid with event rows, its two rows: the left limit and the
    /// post-event state).
    pub fn event(&mut self, e: Event<M, N>) -> Result<()> {
        if self.event_rows && !matches!(self.grid, GridCursor::None) {
            self.sample(e.t, e.state_before, e.mode_before)?;
            self.sample(e.t, e.state_after, e.mode_after)?;
        }
        self.observer.event(&e)?;
        if self.keep_events {
            self.events.push(e);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::detect::tests::SinStep;
    use crate::solution::EventKind;

    #[derive(Default)]
    struct Log {
        t: Vec<f64>,
        events: usize,
    }

    impl Observer<(), 1> for Log {
        fn sample(&mut self, t: f64, _x: &State<1>, _m: ()) -> Result<()> {
            self.t.push(t);
            Ok(())
        }
        fn event(&mut self, _e: &Event<(), 1>) -> Result<()> {
            self.events += 1;
            Ok(())
        }
    }

    #[test]
    fn a_uniform_grid_streams_with_event_rows_and_the_end_time() {
        let grid = SaveAt::Every(0.3);
        let mut log = Log::default();
        let mut rec = Recorder::new(Some(&grid), true, 0.0, 1.0, false, false, false, &mut log);
        let step = SinStep { t0: 0.0, h: 1.0 };
        rec.grid(&step, 0.5, ()).unwrap();
        let x = step.eval(0.5);
        rec.event(Event {
            t: 0.5,
            guards: [0].into_iter().collect(),
            mode_before: (),
            mode_after: (),
            state_before: x,
            state_after: x,
            kind: EventKind::Record,
            bracket_width: 0.0,
            step_start: 0.0,
            offset: 0.5,
        })
        .unwrap();
        rec.grid(&step, 1.0, ()).unwrap();
        rec.finish(step.eval(1.0), ()).unwrap();
        // Nothing kept in memory: it all went to the observer.
        assert!(rec.samples.is_empty() && rec.events.is_empty() && rec.segments.is_empty());
        let t = &log.t;
        let want = [0.0, 0.3, 0.5, 0.5, 0.6, 0.8999999999999999, 1.0];
        assert_eq!(t.len(), want.len(), "{t:?}");
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{t:?}");
        }
        assert_eq!(log.events, 1);
    }
}
