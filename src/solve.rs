//! The driver: any [`Integrator`] on any [`HybridSystem`], with event location, the event log,
//! output sampling and dense output.

use std::collections::VecDeque;

use crate::error::{Error, Result};
use crate::events::{EventOptions, find_root};
use crate::integrators::{DenseOutput, Integrator, check_finite};
use crate::model::{Direction, EventAction, HybridSystem, State, guard_rate_along_flow};
use crate::solution::{Event, EventKind, Samples, Segment, Solution, Stats, StopReason};

/// An initial-value problem for a hybrid system: start time, end time, state and mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ivp<M, const N: usize> {
    /// Start time \[s\].
    pub t0: f64,
    /// End time \[s\] (must exceed `t0`).
    pub t_end: f64,
    /// Initial state.
    pub x0: State<N>,
    /// Proposed initial mode. If the start lies on a switching surface the system's
    /// [`resolve_start_mode`](HybridSystem::resolve_start_mode) may change it.
    pub mode: M,
}

/// Options of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// Event location.
    pub events: EventOptions,
    /// Keep the dense output of every step in the [`Solution`] (default: yes).
    pub dense: bool,
    /// Record the state on this sorted time grid (event instants are added).
    pub save_at: Option<Vec<f64>>,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            events: EventOptions::default(),
            dense: true,
            save_at: None,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Track {
    dir: Option<Direction>,
    /// Guard value at the current point.
    value: f64,
    /// Last non-zero sign seen (0: unknown).
    sign: f64,
    /// Time derivative of the guard at the current point, if known (reused as the next step's
    /// left value).
    rate: Option<f64>,
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// A crossing found in a step, before refinement.
struct Candidate {
    guard: usize,
    lo: f64,
    hi: f64,
    /// Sign of the guard at `lo`.
    pre: f64,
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
    validate(ivp, opts)?;
    integrator.validate()?;
    let (t0, t_end) = (ivp.t0, ivp.t_end);
    let ev_opts = &opts.events;
    let zeno_window = ev_opts.zeno.window.unwrap_or(1e-6 * (t_end - t0));
    let work0 = integrator.work();

    let mut mode = sys.resolve_start_mode(ivp.mode, t0, &ivp.x0);
    let mode0 = mode;
    integrator.restart(sys, mode, t0, ivp.x0)?;
    let n_guards = sys.guard_count();
    let mut stats = Stats::default();
    let mut tracks = vec![
        Track {
            dir: None,
            value: 0.0,
            sign: 0.0,
            rate: None,
        };
        n_guards
    ];
    init_tracks(sys, mode, t0, &ivp.x0, &mut tracks, &[], &mut stats);

    let mut segments: Vec<Segment<S::Mode, N>> = Vec::new();
    let mut events: Vec<Event<S::Mode, N>> = Vec::new();
    let mut samples = Samples::default();
    let grid_t: &[f64] = opts.save_at.as_deref().unwrap_or(&[]);
    let mut grid = Grid {
        t: grid_t,
        next: grid_t.partition_point(|&t| t < t0),
    };
    let mut occurrences = vec![0usize; n_guards];
    let mut recent: VecDeque<f64> = VecDeque::new();
    let mut stop = StopReason::Finished;

    // Scratch buffers for the guard scan.
    let n_inner = ev_opts.interior_samples;
    let mut s_pts = vec![0.0; n_inner + 2];
    let mut x_pts = vec![State::<N>::zeros(); n_inner + 2];
    let mut dx_pts: Vec<Option<State<N>>> = vec![None; n_inner + 2];
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut end_values: Vec<(f64, Option<f64>)> = vec![(0.0, None); n_guards];

    while integrator.t() < t_end {
        integrator.step(sys, mode, t_end)?;
        let dense = integrator.dense();
        let t_a = dense.t_start();
        let h = dense.span();
        let x_end = *integrator.state();
        let tol = ev_opts
            .time_tol
            .or_else(|| integrator.suggested_time_tol())
            .unwrap_or(4.0 * f64::EPSILON * (t_a.abs() + h));

        // Sample points of this step.
        let m = n_inner + 2;
        let any_active = tracks.iter().any(|t| t.dir.is_some());
        if any_active {
            s_pts[m - 1] = h;
            for (j, s) in s_pts.iter_mut().enumerate().take(m - 1).skip(1) {
                *s = h * j as f64 / (m - 1) as f64;
            }
            // The left end's rates are usually known from the previous step.
            let need_left = ev_opts.turning_points
                && tracks.iter().any(|t| t.dir.is_some() && t.rate.is_none());
            for j in 0..m {
                x_pts[j] = if j == m - 1 {
                    x_end
                } else {
                    dense.eval(s_pts[j])
                };
                dx_pts[j] = if ev_opts.turning_points && (j > 0 || need_left) {
                    Some(dense.eval_derivative(s_pts[j]))
                } else {
                    None
                };
            }
        }

        // Scan every watched guard for its first accepted crossing in the step.
        candidates.clear();
        for g in 0..n_guards {
            let Some(dir) = tracks[g].dir else { continue };
            let mut vl = tracks[g].value;
            let mut cur = if vl != 0.0 { sign(vl) } else { tracks[g].sign };
            let mut rl = tracks[g]
                .rate
                .or_else(|| dx_pts[0].and_then(|dx| sys.guard_rate(mode, g, t_a, &x_pts[0], &dx)));
            for j in 1..m {
                let (sl, sr) = (s_pts[j - 1], s_pts[j]);
                let vr = sys.guard(mode, g, t_a + sr, &x_pts[j]);
                stats.guard_evals += 1;
                let rr = dx_pts[j].and_then(|dx| sys.guard_rate(mode, g, t_a + sr, &x_pts[j], &dx));
                let ls = if vl != 0.0 { sign(vl) } else { cur };
                let mut found = None;
                if vr != 0.0 && ls != 0.0 && sign(vr) != ls {
                    if dir.accepts(ls, vr) {
                        found = Some((sl, sr, ls));
                    }
                } else if let (Some(a), Some(b)) = (rl, rr)
                    && ls != 0.0
                    && (vr == 0.0 || sign(vr) == ls)
                    && sign(a) == -ls
                    && sign(b) == ls
                {
                    // The guard turns back inside [sl, sr]: check its extremum.
                    let rate = |s: f64| {
                        let x = dense.eval(s);
                        let dx = dense.eval_derivative(s);
                        sys.guard_rate(mode, g, t_a + s, &x, &dx).unwrap_or(0.0)
                    };
                    let br = find_root(rate, sl, a, sr, b, tol);
                    stats.root_evals += br.evals;
                    stats.guard_evals += br.evals;
                    let sm = br.hi;
                    let vm = sys.guard(mode, g, t_a + sm, &dense.eval(sm));
                    stats.guard_evals += 1;
                    if vm != 0.0 && sign(vm) != ls {
                        if dir.accepts(ls, vm) {
                            found = Some((sl, sm, ls));
                        } else if dir.accepts(vm, ls) {
                            found = Some((sm, sr, sign(vm)));
                        }
                    }
                }
                if let Some((lo, hi, pre)) = found {
                    candidates.push(Candidate {
                        guard: g,
                        lo,
                        hi,
                        pre,
                    });
                    break;
                }
                if vr != 0.0 {
                    cur = sign(vr);
                }
                vl = vr;
                rl = rr;
                if j == m - 1 {
                    end_values[g] = (vr, rr);
                    tracks[g].sign = cur;
                }
            }
        }

        if candidates.is_empty() {
            for (g, tr) in tracks.iter_mut().enumerate() {
                if tr.dir.is_some() {
                    (tr.value, tr.rate) = end_values[g];
                }
            }
            grid.emit((t_a, t_a + h, t_end), dense, mode, &mut samples);
            if opts.dense {
                segments.push(Segment {
                    mode,
                    t_start: t_a,
                    t_end: t_a + h,
                    dense: dense.clone_box(),
                });
            }
            continue;
        }

        // Refine: the earliest crossing wins.
        candidates.sort_by(|a, b| a.lo.total_cmp(&b.lo));
        let mut roots: Vec<(usize, f64, f64, f64)> = Vec::new(); // guard, s_event, width, post sign
        let mut best = f64::INFINITY;
        for c in &candidates {
            if c.lo > best + tol {
                break;
            }
            let g = c.guard;
            let f = |s: f64| sys.guard(mode, g, t_a + s, &dense.eval(s));
            let (flo, fhi) = (if c.pre != 0.0 { f(c.lo) } else { 0.0 }, f(c.hi));
            stats.guard_evals += 2;
            let (s_ev, width, post) = if flo == 0.0 {
                (c.lo, 0.0, sign(fhi))
            } else if fhi == 0.0 {
                (c.hi, 0.0, -c.pre)
            } else {
                let br = find_root(f, c.lo, flo, c.hi, fhi, tol);
                stats.root_evals += br.evals;
                stats.guard_evals += br.evals;
                (br.hi, br.width(), -c.pre)
            };
            best = best.min(s_ev);
            roots.push((g, s_ev, width, post));
        }
        let mut group: Vec<(usize, f64, f64, f64)> =
            roots.into_iter().filter(|r| r.1 <= best + tol).collect();
        group.sort_by_key(|r| r.0);
        let s_ev = group.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
        let width = group.iter().map(|r| r.2).fold(0.0, f64::max);
        let t_ev = if s_ev == h {
            integrator.t()
        } else {
            t_a + s_ev
        };
        let x_minus = if s_ev == h { x_end } else { dense.eval(s_ev) };
        let first = group[0].0;
        let action = sys.on_event(mode, first, t_ev, &x_minus);
        let (mode_after, x_after, kind) = match action {
            // The post-event state may lie on another switching surface (a reset that lands
            // on dy2/dt = 0, say): the start rule picks the mode there.
            EventAction::Switch { mode: m2, state } => (
                sys.resolve_start_mode(m2, t_ev, &state),
                state,
                EventKind::Switch,
            ),
            EventAction::Record => (mode, x_minus, EventKind::Record),
            EventAction::Stop => (mode, x_minus, EventKind::Stop),
        };
        check_finite(t_ev, &x_after)?;

        grid.emit((t_a, t_ev, t_end), dense, mode, &mut samples);
        if opts.save_at.is_some() {
            samples.push(t_ev, x_minus, mode);
            samples.push(t_ev, x_after, mode_after);
        }
        if opts.dense {
            segments.push(Segment {
                mode,
                t_start: t_a,
                t_end: t_ev,
                dense: dense.clone_box(),
            });
        }
        events.push(Event {
            t: t_ev,
            guards: group.iter().map(|r| r.0).collect(),
            mode_before: mode,
            mode_after,
            state_before: x_minus,
            state_after: x_after,
            kind,
            bracket_width: width,
            step_start: t_a,
            offset: s_ev,
        });
        stats.events += 1;

        // Chattering / Zeno protection.
        recent.push_back(t_ev);
        while let Some(&t_old) = recent.front() {
            if t_old < t_ev - zeno_window {
                recent.pop_front();
            } else {
                break;
            }
        }
        let mut done = false;
        if recent.len() > ev_opts.zeno.max_events {
            stop = StopReason::Zeno {
                t: t_ev,
                count: recent.len(),
                window: zeno_window,
            };
            done = true;
        }
        for r in &group {
            occurrences[r.0] += 1;
            if !done
                && let Some(term) = ev_opts
                    .terminal
                    .iter()
                    .find(|tm| tm.guard == r.0 && tm.count == occurrences[r.0])
            {
                stop = StopReason::Terminal {
                    guard: term.guard,
                    count: term.count,
                };
                done = true;
            }
        }
        if kind == EventKind::Stop && !done {
            stop = StopReason::Stopped { guard: first };
            done = true;
        }
        mode = mode_after;
        integrator.restart(sys, mode, t_ev, x_after)?;
        let handled: Vec<(usize, f64)> = group.iter().map(|r| (r.0, r.3)).collect();
        init_tracks(sys, mode, t_ev, &x_after, &mut tracks, &handled, &mut stats);
        if done {
            break;
        }
    }

    // The last grid point (t_end itself) if the run finished.
    if stop == StopReason::Finished {
        while let Some(&t) = grid.t.get(grid.next).filter(|&&t| t <= t_end) {
            samples.push(t, *integrator.state(), mode);
            grid.next += 1;
        }
    }

    let w = integrator.work();
    stats.rhs_evals = w.rhs_evals - work0.rhs_evals;
    stats.accepted_steps = w.accepted_steps - work0.accepted_steps;
    stats.rejected_steps = w.rejected_steps - work0.rejected_steps;
    Ok(Solution {
        integrator: integrator.name(),
        t0,
        x0: ivp.x0,
        mode0,
        t_final: integrator.t(),
        x_final: *integrator.state(),
        mode_final: mode,
        events,
        stats,
        stop,
        samples,
        segments,
    })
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
    if let Some(grid) = &opts.save_at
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

/// Guard values and signs at a (re)start point. `handled` lists the guards of the event just
/// processed with their post-crossing sign: a guard that is exactly zero there takes that sign,
/// so it does not fire again at the restart.
fn init_tracks<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    mode: S::Mode,
    t: f64,
    x: &State<N>,
    tracks: &mut [Track],
    handled: &[(usize, f64)],
    stats: &mut Stats,
) {
    for (g, tr) in tracks.iter_mut().enumerate() {
        tr.dir = sys.guard_direction(mode, g);
        tr.rate = None;
        if tr.dir.is_none() {
            continue;
        }
        tr.value = sys.guard(mode, g, t, x);
        stats.guard_evals += 1;
        tr.sign = if tr.value != 0.0 {
            sign(tr.value)
        } else if let Some(&(_, post)) = handled.iter().find(|h| h.0 == g) {
            post
        } else {
            sign(guard_rate_along_flow(sys, mode, g, t, x))
        };
    }
}

/// The user's output grid and how far it has been recorded.
struct Grid<'a> {
    t: &'a [f64],
    next: usize,
}

impl Grid<'_> {
    /// Record grid points in `[t_a, t_b)` (and `t_b` itself when it is the end of the run).
    fn emit<M: Copy, D: DenseOutput<N> + ?Sized, const N: usize>(
        &mut self,
        (t_a, t_b, t_end): (f64, f64, f64),
        dense: &D,
        mode: M,
        out: &mut Samples<M, N>,
    ) {
        while let Some(&t) = self.t.get(self.next) {
            if t < t_b || (t_b >= t_end && t <= t_b) {
                out.push(t, dense.eval(t - t_a), mode);
                self.next += 1;
            } else {
                break;
            }
        }
    }
}
