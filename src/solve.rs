//! The driver: any [`Integrator`] on any [`HybridSystem`], as a short loop over the stages of
//! [`events`](crate::events) — step, detect, locate, resolve, record.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::events::{
    Crossing, EventOptions, GuardWatch, Observer, Recorder, Resolution, Terminal, ZenoMonitor,
    locate, resolve,
};
use crate::exact::{EigenCache, Exact, ScanStep};
use crate::integrators::{DenseOutput, Dopri5, Integrator, Method, Restart, check_finite};
use crate::model::Ivp;
use crate::model::{HybridSystem, PiecewiseLinear, State};
use crate::solution::SaveAt;
use crate::solution::{Event, Solution, Stats, StopReason};

/// Options of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// Event location.
    pub events: EventOptions,
    /// Keep the dense output of every step in the [`Solution`] (default: yes).
    pub dense: bool,
    /// Record the state on this grid (event instants are added, two rows each, unless
    /// [`event_rows`](Self::event_rows) is off).
    pub save_at: Option<SaveAt>,
    /// On a grid, add the two rows of every event: the left limit and the post-event state
    /// at its instant (default: yes). Off, the grid holds its own instants only; the event
    /// log is the same.
    pub event_rows: bool,
    /// Keep the grid samples in [`Solution::samples`] (default: yes). Turn off when an
    /// [`Observer`] streams them ([`solve_observed`]).
    pub keep_samples: bool,
    /// Keep the event log in [`Solution::events`] (default: yes). Turn off when an
    /// [`Observer`] streams it.
    pub keep_events: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            events: EventOptions::default(),
            dense: true,
            save_at: None,
            event_rows: true,
            keep_samples: true,
            keep_events: true,
        }
    }
}

/// Solve `ivp` for `sys` with `integrator`.
///
/// ```
/// use jounce::{solve, Ivp, SolveOptions};
/// use jounce::integrators::Dopri5;
/// use jounce::model::{Ode, State};
///
/// let decay = Ode::new(|_t: f64, x: &State<1>| -x);
/// let ivp = Ivp { t0: 0.0, t_end: 1.0, x0: State::<1>::new(1.0), mode: () };
/// let sol = solve(&decay, &mut Dopri5::new().tolerances(1e-10, 1e-12), &ivp, &SolveOptions::default())?;
/// assert!((sol.x_final[0] - (-1.0f64).exp()).abs() < 1e-9);
/// # Ok::<(), jounce::Error>(())
/// ```
pub fn solve<S, I, const N: usize>(
    sys: &S,
    integrator: &mut I,
    ivp: &Ivp<S::Mode, N>,
    opts: &SolveOptions,
) -> Result<Solution<S::Mode, N>>
where
    S: HybridSystem<N>,
    I: Integrator<S, N>,
{
    solve_observed(sys, integrator, ivp, opts, &mut ())
}

/// The settings of the integrator a [`Method`] names, beyond the method's own tolerances;
/// each left at `None` keeps the integrator's default.
#[derive(Debug, Clone, Default)]
pub struct MethodSettings {
    /// Most steps (accepted plus rejected) in one run.
    pub max_steps: Option<usize>,
    /// The exact integrator's nominal scan step.
    pub scan_step: Option<ScanStep>,
    /// Eigendecompositions the exact integrator shares with other runs (the points of a
    /// sweep, say); the results are bit for bit those without.
    pub eigen_cache: Option<Arc<EigenCache>>,
}

/// A job run with the integrator a [`Method`] names ([`with_method`]).
pub trait IntegratorJob<S: HybridSystem<N>, const N: usize> {
    /// What the job returns.
    type Output;
    /// Runs the job with `integrator`.
    fn run<I: Integrator<S, N>>(self, integrator: I) -> Self::Output;
}

/// Runs `job` with the integrator `method` names under `settings`: the exact integrator, or
/// Dopri5 at the method's tolerances. The one place a [`Method`] becomes an integrator.
pub fn with_method<S, J, const N: usize>(
    method: Method,
    settings: &MethodSettings,
    job: J,
) -> J::Output
where
    S: PiecewiseLinear<N>,
    J: IntegratorJob<S, N>,
{
    match method {
        Method::Exact => {
            let mut ex = Exact::new();
            if let Some(n) = settings.max_steps {
                ex = ex.max_steps(n);
            }
            if let Some(scan) = settings.scan_step {
                ex = ex.scan_step(scan);
            }
            if let Some(cache) = &settings.eigen_cache {
                ex = ex.eigen_cache(cache.clone());
            }
            job.run(ex)
        }
        Method::Rk45 { rtol, atol } => {
            let mut d = Dopri5::new().tolerances(rtol, atol);
            if let Some(n) = settings.max_steps {
                d = d.max_steps(n);
            }
            job.run(d)
        }
    }
}

/// [`solve_observed`] under the integrator `method` names, with `settings` ([`with_method`]).
pub fn solve_method<S, O, const N: usize>(
    sys: &S,
    method: Method,
    settings: &MethodSettings,
    ivp: &Ivp<S::Mode, N>,
    opts: &SolveOptions,
    observer: &mut O,
) -> Result<Solution<S::Mode, N>>
where
    S: PiecewiseLinear<N>,
    O: Observer<S::Mode, N>,
{
    struct SolveJob<'a, S: HybridSystem<N>, O, const N: usize> {
        sys: &'a S,
        ivp: &'a Ivp<S::Mode, N>,
        opts: &'a SolveOptions,
        observer: &'a mut O,
    }
    impl<S: HybridSystem<N>, O: Observer<S::Mode, N>, const N: usize> IntegratorJob<S, N>
        for SolveJob<'_, S, O, N>
    {
        type Output = Result<Solution<S::Mode, N>>;
        fn run<I: Integrator<S, N>>(self, mut integrator: I) -> Self::Output {
            solve_observed(
                self.sys,
                &mut integrator,
                self.ivp,
                self.opts,
                self.observer,
            )
        }
    }
    let job = SolveJob {
        sys,
        ivp,
        opts,
        observer,
    };
    with_method(method, settings, job)
}

/// [`solve`], handing every grid sample and event to `observer` as it is produced (to stream
/// output files, say, with [`SolveOptions::keep_samples`] and [`SolveOptions::keep_events`]
/// off so that memory stays flat however long the run). An observer's error ends the run with
/// that error.
pub fn solve_observed<S, I, O, const N: usize>(
    sys: &S,
    integrator: &mut I,
    ivp: &Ivp<S::Mode, N>,
    opts: &SolveOptions,
    observer: &mut O,
) -> Result<Solution<S::Mode, N>>
where
    S: HybridSystem<N>,
    I: Integrator<S, N>,
    O: Observer<S::Mode, N>,
{
    validate(ivp, opts)?;
    integrator.validate()?;
    let work0 = integrator.work();
    let mode0 = sys.resolve_start_mode(ivp.mode, ivp.t0, &ivp.x0);
    integrator.restart(sys, mode0, ivp.t0, ivp.x0, Restart::Initial)?;
    let mut run = Run::start(sys, ivp, mode0, opts, observer);
    while run.t < ivp.t_end {
        crate::cancel::check()?;
        integrator.step(sys, run.mode, ivp.t_end)?;
        match run.crossings_in_step(sys, integrator, &opts.events)? {
            Next::Stopped => break,
            Next::Restarted => continue,
            Next::EndOfStep => {}
        }
        if run.end_of_step(sys, integrator, ivp.t_end, &opts.events)? == Next::Stopped {
            break;
        }
    }
    if run.stop == StopReason::Finished {
        run.rec.finish(run.x, run.mode)?;
    }
    let mut stats = run.stats;
    let w = integrator.work();
    stats.rhs_evals = w.rhs_evals - work0.rhs_evals;
    stats.accepted_steps = w.accepted_steps - work0.accepted_steps;
    stats.rejected_steps = w.rejected_steps - work0.rejected_steps;
    Ok(Solution {
        integrator: integrator.name(),
        t0: ivp.t0,
        x0: ivp.x0,
        mode0,
        t_final: run.t,
        x_final: run.x,
        mode_final: run.mode,
        events: run.rec.events,
        stats,
        stop: run.stop,
        samples: run.rec.samples,
        segments: run.rec.segments,
    })
}

/// How a run goes on after a stage of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Next {
    /// The step is done with; the run goes on from its end.
    EndOfStep,
    /// An event changed the mode or the state: the integrator restarted there, and the next
    /// step starts from the event.
    Restarted,
    /// The run ends here ([`Run::stop`] says why).
    Stopped,
}

/// What a run carries from step to step: where it is, why it stops, the guards' memory, what
/// it records and the counters of its events.
struct Run<'a, M, O, const N: usize> {
    mode: M,
    t: f64,
    x: State<N>,
    stop: StopReason,
    tracks: GuardWatch<N>,
    rec: Recorder<'a, M, O, N>,
    zeno: ZenoMonitor,
    /// How often each guard has fired (for terminal occurrences).
    occurrences: Vec<usize>,
    stats: Stats,
}

impl<'a, M: Copy + PartialEq, O: Observer<M, N>, const N: usize> Run<'a, M, O, N> {
    /// A run at the start of `ivp`, in `mode`.
    fn start<S: HybridSystem<N, Mode = M>>(
        sys: &S,
        ivp: &Ivp<M, N>,
        mode: M,
        opts: &'a SolveOptions,
        observer: &'a mut O,
    ) -> Self {
        let mut stats = Stats::default();
        let mut tracks = GuardWatch::<N>::new(sys.guard_count());
        tracks.run_end = ivp.t_end;
        tracks.init(sys, mode, ivp.t0, &ivp.x0, &[], &mut stats);
        let rec = Recorder::new(
            opts.save_at.as_ref(),
            opts.event_rows,
            ivp.t0,
            ivp.t_end,
            opts.keep_samples,
            opts.keep_events,
            opts.dense,
            observer,
        );
        Run {
            mode,
            t: ivp.t0,
            x: ivp.x0,
            stop: StopReason::Finished,
            tracks,
            rec,
            zeno: ZenoMonitor::new(opts.events.zeno),
            occurrences: vec![0usize; sys.guard_count()],
            stats,
        }
    }

    /// The crossings inside the step just taken, earliest first, each located, resolved and
    /// recorded. An event that changes nothing resumes the scan after itself, inside the
    /// same step; one that changes the mode or the state restarts the integrator there.
    #[inline(always)]
    fn crossings_in_step<S, I>(
        &mut self,
        sys: &S,
        integrator: &mut I,
        ev_opts: &EventOptions,
    ) -> Result<Next>
    where
        S: HybridSystem<N, Mode = M>,
        I: Integrator<S, N>,
    {
        let dense = integrator.dense();
        let (t_a, h, x_end) = (dense.t_start(), dense.span(), *integrator.state());
        let t_end = integrator.t();
        let tol = ev_opts
            .time_tol
            .or_else(|| integrator.suggested_time_tol())
            .unwrap_or(4.0 * f64::EPSILON * (t_a.abs() + h));
        let mut s_from = 0.0;
        loop {
            let (mode, stats) = (self.mode, &mut self.stats);
            self.tracks.detect(
                sys,
                mode,
                dense,
                s_from,
                (t_end, &x_end),
                ev_opts,
                tol,
                stats,
            );
            let Some(cx) = locate(sys, mode, dense, &mut self.tracks.candidates, tol, stats) else {
                return Ok(Next::EndOfStep);
            };
            self.tracks.clocks_fired(&cx.guards);
            let at_end = cx.s == h;
            let t_ev = if at_end { integrator.t() } else { t_a + cx.s };
            let x_minus = match cx.x {
                _ if at_end => x_end,
                Some(x) => x,
                None => dense.eval(cx.s),
            };
            let (res, members) = resolved(sys, mode, t_ev, &x_minus, &cx)?;
            self.rec.grid(dense, t_ev, mode)?;
            let done = self.conclude(&res, &cx, &members, t_ev, t_a, ev_opts)?;
            if res.changed(mode, &x_minus) {
                self.rec.segment(dense, t_ev, mode);
                (self.mode, self.t, self.x) = (res.mode, t_ev, res.state);
                if done {
                    return Ok(Next::Stopped);
                }
                let (tracks, stats) = (&mut self.tracks, &mut self.stats);
                restart_after(sys, integrator, tracks, &res, &cx, t_ev, stats)?;
                return Ok(Next::Restarted);
            }
            if done {
                self.rec.segment(dense, t_ev, mode);
                (self.t, self.x) = (t_ev, x_minus);
                return Ok(Next::Stopped);
            }
            let stats = &mut self.stats;
            self.tracks
                .resume_at(sys, mode, dense, cx.s, &x_minus, &cx.guards, stats);
            if at_end {
                return Ok(Next::EndOfStep);
            }
            s_from = cx.s;
        }
    }

    /// The end of a step without a restart: the grid and the segment up to it, then the
    /// guards resting on their surface that leave it there.
    #[inline(always)]
    fn end_of_step<S, I>(
        &mut self,
        sys: &S,
        integrator: &mut I,
        t_end: f64,
        ev_opts: &EventOptions,
    ) -> Result<Next>
    where
        S: HybridSystem<N, Mode = M>,
        I: Integrator<S, N>,
    {
        let dense = integrator.dense();
        let (t_a, h) = (dense.t_start(), dense.span());
        self.rec.grid(dense, t_a + h, self.mode)?;
        self.rec.segment(dense, integrator.t(), self.mode);
        (self.t, self.x) = (integrator.t(), *integrator.state());
        if self.t < t_end {
            return self.departures(sys, integrator, t_a, h, ev_opts);
        }
        Ok(Next::EndOfStep)
    }

    /// A guard resting on its surface (a damper of a car at rest) may leave it where the
    /// input changes (a road knot): decided again at the end of a step, a departure into its
    /// crossing side is an event at this instant, as at any other crossing.
    fn departures<S, I>(
        &mut self,
        sys: &S,
        integrator: &mut I,
        t_a: f64,
        h: f64,
        ev_opts: &EventOptions,
    ) -> Result<Next>
    where
        S: HybridSystem<N, Mode = M>,
        I: Integrator<S, N>,
    {
        let (t, x) = (self.t, self.x);
        let departing = self
            .tracks
            .departures(sys, self.mode, t, &x, &mut self.stats);
        if departing.is_empty() {
            return Ok(Next::EndOfStep);
        }
        let cx = Crossing {
            s: h,
            width: 0.0,
            guards: departing,
            x: Some(x),
        };
        let (res, members) = resolved(sys, self.mode, t, &x, &cx)?;
        let done = self.conclude(&res, &cx, &members, t, t_a, ev_opts)?;
        if res.changed(self.mode, &x) {
            (self.mode, self.x) = (res.mode, res.state);
            if done {
                return Ok(Next::Stopped);
            }
            let (tracks, stats) = (&mut self.tracks, &mut self.stats);
            restart_after(sys, integrator, tracks, &res, &cx, t, stats)?;
        } else {
            self.tracks.set_signs(&cx.guards);
            if done {
                return Ok(Next::Stopped);
            }
        }
        Ok(Next::EndOfStep)
    }

    /// Logs a resolution's links as events and decides whether the run ends at it (kept in
    /// [`Run::stop`]); true when it does.
    fn conclude(
        &mut self,
        res: &Resolution<M, N>,
        cx: &Crossing<N>,
        members: &[usize],
        t_ev: f64,
        t_a: f64,
        ev_opts: &EventOptions,
    ) -> Result<bool> {
        record_links(res, cx, t_ev, t_a, &mut self.rec, &mut self.stats)?;
        let (zeno, occurrences) = (&mut self.zeno, &mut self.occurrences);
        let end = stop_reason(res, t_ev, members, zeno, occurrences, ev_opts)?;
        let done = end.is_some();
        if let Some(reason) = end {
            self.stop = reason;
        }
        Ok(done)
    }
}

/// The resolution of the crossing `cx` at (`t`, `x`), with a finite state, and the guards of
/// its group.
#[inline(always)]
fn resolved<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    mode: S::Mode,
    t: f64,
    x: &State<N>,
    cx: &Crossing<N>,
) -> Result<(Resolution<S::Mode, N>, Members)> {
    let members: Members = cx.guards.iter().map(|g| g.0).collect();
    let res = resolve(sys, mode, t, x, &members)?;
    check_finite(t, &res.state)?;
    Ok((res, members))
}

/// The guards of a crossing's group.
type Members = smallvec::SmallVec<[usize; 4]>;

/// Restart `integrator` after the crossing `cx` at `t` changed the mode or the state (`res`),
/// and set the guards' memory there.
fn restart_after<S, I, const N: usize>(
    sys: &S,
    integrator: &mut I,
    tracks: &mut GuardWatch<N>,
    res: &Resolution<S::Mode, N>,
    cx: &Crossing<N>,
    t: f64,
    stats: &mut Stats,
) -> Result<()>
where
    S: HybridSystem<N>,
    I: Integrator<S, N>,
{
    let why = if res.state_reset() {
        Restart::Reset
    } else {
        Restart::Switch
    };
    integrator.restart(sys, res.mode, t, res.state, why)?;
    // Without a reset the located point lies on the post-crossing side of the group's
    // guards: they keep that sign so that they do not fire again.
    let keep: &[(usize, f64)] = if why == Restart::Switch {
        &cx.guards
    } else {
        &[]
    };
    tracks.init(sys, res.mode, t, &res.state, keep, stats);
    Ok(())
}

/// Log the links of a resolution as events.
fn record_links<M: Copy, O: Observer<M, N>, const N: usize>(
    res: &Resolution<M, N>,
    cx: &Crossing<N>,
    t_ev: f64,
    t_a: f64,
    rec: &mut Recorder<'_, M, O, N>,
    stats: &mut Stats,
) -> Result<()> {
    for link in &res.links {
        rec.event(Event {
            t: t_ev,
            guards: link.guards.clone(),
            mode_before: link.mode_before,
            mode_after: link.mode_after,
            state_before: link.state_before,
            state_after: link.state_after,
            kind: link.kind,
            bracket_width: cx.width,
            step_start: t_a,
            offset: cx.s,
        })?;
        stats.events += 1;
    }
    Ok(())
}

/// Whether the run ends at this crossing, and why: Zeno or chattering (from the event
/// instants), a requested terminal occurrence, the model's stop, or a sliding mode.
fn stop_reason<M, const N: usize>(
    res: &Resolution<M, N>,
    t_ev: f64,
    members: &[usize],
    zeno: &mut ZenoMonitor,
    occurrences: &mut [usize],
    opts: &EventOptions,
) -> Result<Option<StopReason>> {
    if res.links.is_empty() {
        return Ok(res.sliding.then_some(StopReason::Sliding {
            t: t_ev,
            guard: members[0],
        }));
    }
    let from_zeno = zeno.push(t_ev)?;
    let term = terminal(res, occurrences, &opts.terminal);
    Ok(from_zeno
        .or(term)
        .or(res.stopped.map(|guard| StopReason::Stopped { guard })))
}

/// Count the occurrences of every guard of the resolution; the first requested terminal
/// occurrence reached stops the run.
fn terminal<M, const N: usize>(
    res: &Resolution<M, N>,
    occurrences: &mut [usize],
    terminal: &[Terminal],
) -> Option<StopReason> {
    let mut stop = None;
    for &g in res.links.iter().flat_map(|l| l.guards.iter()) {
        occurrences[g] += 1;
        if stop.is_none()
            && let Some(tm) = terminal
                .iter()
                .find(|tm| tm.guard == g && tm.count == occurrences[g])
        {
            stop = Some(StopReason::Terminal {
                guard: tm.guard,
                count: tm.count,
            });
        }
    }
    stop
}

fn validate<M, const N: usize>(ivp: &Ivp<M, N>, opts: &SolveOptions) -> Result<()> {
    if !ivp.t0.is_finite() {
        return Err(Error::InvalidOption {
            name: "t0",
            value: format!("{}", ivp.t0),
            why: "must be finite",
        });
    }
    if !(ivp.t_end.is_finite() && ivp.t_end > ivp.t0) {
        return Err(Error::InvalidOption {
            name: "t_end",
            value: format!("{}", ivp.t_end),
            why: "must be finite and greater than t0",
        });
    }
    check_finite(ivp.t0, &ivp.x0)?;
    opts.events.validate()?;
    if let Some(SaveAt::Every(dt)) = opts.save_at
        && !(dt.is_finite() && dt > 0.0)
    {
        return Err(Error::InvalidOption {
            name: "save_at",
            value: format!("every {dt}"),
            why: "the interval must be finite and > 0",
        });
    }
    if let Some(SaveAt::Times(grid)) = &opts.save_at
        && grid
            .windows(2)
            .any(|w| w[0].partial_cmp(&w[1]).is_none_or(|o| o.is_gt()))
    {
        return Err(Error::InvalidOption {
            name: "save_at",
            value: format!("{} points", grid.len()),
            why: "must be sorted in increasing order (and contain no NaN)",
        });
    }
    Ok(())
}
