//! Stage 1, *detect*: the per-step scan of every watched guard for sign changes and turning
//! points, and the per-guard memory (value, sign, rate) it carries from step to step.

use super::EventOptions;
use crate::integrators::DenseOutput;
use crate::model::{Direction, HybridSystem, State};
use crate::numeric::{find_root, sign};
use crate::solution::Stats;
use smallvec::SmallVec;

/// Interior samples per step used when a watched guard has no analytic rate and the user did
/// not choose ([`EventOptions::interior_samples`] = `None`), as DifferentialEquations.jl does
/// with its `interp_points`.
pub const AUTO_INTERIOR_SAMPLES: usize = 8;

/// What the driver remembers of one guard between scans.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct GuardState {
    /// Crossing direction in the current mode (`None`: not watched).
    pub dir: Option<Direction>,
    /// Guard value at the current point.
    pub value: f64,
    /// Last non-zero sign seen (0: unknown). A guard exactly at zero takes this sign, so that
    /// a crossing just handled does not fire again.
    pub sign: f64,
    /// Time derivative at the current point, when known.
    pub rate: Option<f64>,
    /// Whether the system gives this guard's analytic rate.
    pub has_rate: bool,
    /// Whether the guard is a [clock](HybridSystem::clock_instant) in the current mode: fired
    /// at its instants, never scanned, and without memory (its value, sign and rate unused).
    pub clock: bool,
    /// The last instant a clock fired for (kept across restarts): a clock that fired with a
    /// group a few ulps before its instant does not fire again at the instant itself.
    pub fired: f64,
}

/// A crossing found in a step, before refinement: the guard changes sign from `pre` somewhere
/// in the offsets `(lo, hi]`. A clock's instant is a candidate with `lo == hi` (the instant's
/// offset, exact) and `pre` 0: a clock has no sides.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    pub guard: usize,
    pub lo: f64,
    pub hi: f64,
    pub pre: f64,
    /// The guard's values at `lo` and `hi` when the scan knows them (a plain sign change
    /// between two samples), so that locating need not evaluate them again.
    pub ends: Option<(f64, f64)>,
    /// A clock's instant (`lo == hi` is its exact offset): located already.
    pub clock: Option<f64>,
}

/// The memory of every guard, and the scratch buffers of the scan (allocated once per run).
#[derive(Debug)]
pub(crate) struct GuardWatch<const N: usize> {
    pub g: Vec<GuardState>,
    s_pts: Vec<f64>,
    x_pts: Vec<State<N>>,
    dx_pts: Vec<Option<State<N>>>,
    /// Guard value, rate and sign at the end of the scanned part of the step.
    end: Vec<(f64, Option<f64>, f64)>,
    pub candidates: Vec<Candidate>,
    /// The end of the run: a clock fires at its instants before it only. A run takes the
    /// instant at its start (a [`Declared`](crate::model::Declared) system's start mode is
    /// the one after the time events there) and leaves the one at its end to a run that goes
    /// on from there, so that chained runs (a period map's) take every instant once.
    /// Unbounded by default.
    pub run_end: f64,
}

impl<const N: usize> GuardWatch<N> {
    pub fn new(n_guards: usize) -> Self {
        GuardWatch {
            g: vec![
                GuardState {
                    fired: f64::NEG_INFINITY,
                    ..GuardState::default()
                };
                n_guards
            ],
            s_pts: Vec::new(),
            x_pts: Vec::new(),
            dx_pts: Vec::new(),
            end: vec![(0.0, None, 0.0); n_guards],
            candidates: Vec::new(),
            run_end: f64::INFINITY,
        }
    }

    /// Set every guard's memory at a (re)start point `(t, x)` in `mode`. A guard exactly at zero
    /// takes the sign given by `keep` (the post-crossing sign of a guard just handled whose
    /// state was not reset), else its [departure sign](HybridSystem::departure_sign) along the
    /// flow: the side it is about to move to (a crossing in its direction there has already
    /// been fired as a chained event). A guard whose derivatives all vanish there keeps sign 0:
    /// it *rests* on its surface, and [`departures`](Self::departures) decides again where it
    /// may leave it.
    pub fn init<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        t: f64,
        x: &State<N>,
        keep: &[(usize, f64)],
        stats: &mut Stats,
    ) {
        let dx = sys.flow(mode, t, x);
        for (g, tr) in self.g.iter_mut().enumerate() {
            tr.dir = sys.guard_direction(mode, g);
            tr.rate = None;
            tr.clock = tr.dir.is_some() && sys.clock_instant(mode, g, t).is_some();
            if tr.dir.is_none() || tr.clock {
                continue;
            }
            tr.value = sys.guard(mode, g, t, x);
            stats.guard_evals += 1;
            let rate = sys.guard_rate(mode, g, t, x, &dx);
            tr.has_rate = rate.is_some();
            tr.rate = rate;
            tr.sign = if tr.value != 0.0 {
                sign(tr.value)
            } else if let Some(&(_, post)) = keep.iter().find(|k| k.0 == g) {
                post
            } else {
                sys.departure_sign(mode, g, t, x)
            };
        }
    }

    /// At a point `(t, x)` where the run resumes in `mode` after a step (a road knot, any
    /// forcing breakpoint, or a plain step end), every guard that rests on its surface (value
    /// exactly zero, no sign known) is decided again by its
    /// [departure sign](HybridSystem::departure_sign): a departure into the side that crosses
    /// in its direction is returned (guard and post-crossing sign) as a crossing there;
    /// a departure the other way sets the guard's sign.
    pub fn departures<S: HybridSystem<N>>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        t: f64,
        x: &State<N>,
        stats: &mut Stats,
    ) -> SmallVec<[(usize, f64); 4]> {
        let mut out = SmallVec::new();
        for (g, tr) in self.g.iter_mut().enumerate() {
            let Some(dir) = tr.dir else { continue };
            if tr.clock || tr.value != 0.0 || tr.sign != 0.0 {
                continue;
            }
            let side = sys.departure_sign(mode, g, t, x);
            stats.guard_evals += 1;
            if dir.accepts_rate(side) {
                out.push((g, side));
            } else if side != 0.0 {
                tr.sign = side;
            }
        }
        out
    }

    /// Remember the instants of the clocks among `group` (a located crossing's guards) as
    /// fired, from this scan's candidates.
    pub fn clocks_fired(&mut self, group: &[(usize, f64)]) {
        for c in &self.candidates {
            if let Some(ti) = c.clock
                && group.iter().any(|m| m.0 == c.guard)
            {
                self.g[c.guard].fired = ti;
            }
        }
    }

    /// Give the guards of `handled` (a crossing that changed nothing) their post-crossing
    /// signs.
    pub fn set_signs(&mut self, handled: &[(usize, f64)]) {
        for &(g, post) in handled {
            self.g[g].sign = post;
        }
    }

    /// Set every guard's memory at offset `s` of the current step, where a crossing that changed
    /// nothing (a record-only event, or a graze) was just handled: the scan goes on from there
    /// without restarting the integrator. `x` is the state there as the event was located and
    /// logged (the root finder's own post-side state), so that the guards read here what the
    /// root finder read; `handled` lists that crossing's guards with their post-crossing signs.
    #[allow(clippy::too_many_arguments)]
    pub fn resume_at<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        dense: &D,
        s: f64,
        x: &State<N>,
        handled: &[(usize, f64)],
        stats: &mut Stats,
    ) {
        let t = dense.t_start() + s;
        let dx = if self.g.iter().any(|tr| tr.scanned() && tr.has_rate) {
            dense.eval_derivative(s)
        } else {
            State::<N>::zeros()
        };
        for (g, tr) in self.g.iter_mut().enumerate() {
            if !tr.scanned() {
                continue;
            }
            tr.value = sys.guard(mode, g, t, x);
            stats.guard_evals += 1;
            tr.rate = if tr.has_rate {
                sys.guard_rate(mode, g, t, x, &dx)
            } else {
                None
            };
            if let Some(&(_, post)) = handled.iter().find(|h| h.0 == g) {
                // The located point lies on the post-crossing side (or exactly on zero). A
                // reading on the other side there is rounding (a state evaluated apart from the
                // root finder's, as a step's end state is): taken as zero, so that the
                // remembered post sign decides and the crossing just handled cannot fire again.
                tr.sign = post;
                if tr.value != 0.0 && sign(tr.value) != post {
                    tr.value = 0.0;
                }
            } else if tr.value != 0.0 {
                tr.sign = sign(tr.value);
            }
        }
    }

    /// With no candidate in the scanned part of the step, every guard's memory moves to the
    /// step's end.
    fn commit_end(&mut self) {
        if self.candidates.is_empty() {
            for (tr, &(value, rate, sign)) in self.g.iter_mut().zip(&self.end) {
                if tr.scanned() {
                    tr.value = value;
                    tr.rate = rate;
                    tr.sign = sign;
                }
            }
        }
    }

    /// How many interior samples a step gets.
    fn interior(&self, opts: &EventOptions) -> usize {
        opts.interior_samples.unwrap_or_else(|| {
            if self.g.iter().any(|t| t.scanned() && !t.has_rate) {
                AUTO_INTERIOR_SAMPLES
            } else {
                0
            }
        })
    }

    /// Scan the step `dense` from offset `s_from` to its end for the first crossing of every
    /// watched guard in its direction: sign changes between samples, and pairs of crossings
    /// around a turning point of the guard (found from its analytic rate). Candidates go to
    /// `self.candidates`; when there is none, every guard's memory moves to the step's end.
    ///
    /// A turning point whose extreme value is within rounding of zero (below 64 ulps of the
    /// guard's size on the step) is a graze, not a pair of crossings.
    ///
    /// A [clock](HybridSystem::clock_instant) is not scanned: its instant in the step (the
    /// step's end `t_end`, where the step ended on it) is a candidate at that exact offset.
    #[allow(clippy::too_many_arguments)]
    pub fn detect<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        dense: &D,
        s_from: f64,
        (t_end, x_end): (f64, &State<N>),
        opts: &EventOptions,
        tol: f64,
        stats: &mut Stats,
    ) {
        self.candidates.clear();
        self.clocks(sys, mode, dense, s_from, t_end);
        if !self.g.iter().any(|t| t.scanned()) {
            return self.commit_end();
        }
        // A certified step needs no interior samples: the end signs decide.
        let m = if dense.certified_guards() {
            2
        } else {
            self.interior(opts) + 2
        };
        if m == 2 && s_from == 0.0 {
            return self.detect_ends(sys, mode, dense, x_end, opts, tol, stats);
        }
        let turning = opts.turning_points && !dense.certified_guards();
        self.sample_step(dense, s_from, x_end, m, turning);
        for g in 0..self.g.len() {
            if let Some(candidate) = self.scan_guard(sys, mode, dense, g, tol, stats) {
                self.candidates.push(candidate);
            }
        }
        self.commit_end();
    }
}

impl GuardState {
    /// Whether the scan watches the guard's values: watched, and not a clock.
    fn scanned(&self) -> bool {
        self.dir.is_some() && !self.clock
    }
}

impl<const N: usize> GuardWatch<N> {
    /// Every clock's instant in the part of the step after offset `s_from` (the step ends at
    /// `t_end`) and before the run's end, as a candidate at its exact offset: the step's end
    /// when the instant is `t_end` itself (the step ended on it, as a breakpoint), else the
    /// instant's offset from the step's start.
    fn clocks<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        dense: &D,
        s_from: f64,
        t_end: f64,
    ) {
        let (t_a, h) = (dense.t_start(), dense.span());
        for (g, tr) in self.g.iter().enumerate() {
            if !tr.clock {
                continue;
            }
            let mut next = sys.clock_instant(mode, g, t_a + s_from);
            // (an instant it fired for already, with a group a few ulps before it: the next)
            if let Some(ti) = next
                && ti <= tr.fired
            {
                next = sys.clock_instant(mode, g, tr.fired);
            }
            let Some(ti) = next else {
                continue;
            };
            let s = if ti == t_end { h } else { ti - t_a };
            if ti <= t_end && ti < self.run_end && s > s_from && s <= h {
                self.candidates.push(Candidate {
                    guard: g,
                    lo: s,
                    hi: s,
                    pre: 0.0,
                    ends: None,
                    clock: Some(ti),
                });
            }
        }
    }

    /// The `m` sample points of the step `dense` from offset `s_from` to its end, equally
    /// spaced: their states, and their derivatives where a guard's analytic rate will need
    /// them (`turning`: turning points are looked for).
    fn sample_step<D: DenseOutput<N> + ?Sized>(
        &mut self,
        dense: &D,
        s_from: f64,
        x_end: &State<N>,
        m: usize,
        turning: bool,
    ) {
        let h = dense.span();
        self.s_pts.resize(m, 0.0);
        self.x_pts.resize(m, State::<N>::zeros());
        self.dx_pts.resize(m, None);
        self.s_pts[0] = s_from;
        self.s_pts[m - 1] = h;
        for j in 1..m - 1 {
            self.s_pts[j] = s_from + (h - s_from) * j as f64 / (m - 1) as f64;
        }
        let need_left = turning && self.g.iter().any(|t| t.scanned() && t.rate.is_none());
        let any_rate = turning && self.g.iter().any(|t| t.scanned() && t.has_rate);
        for j in 0..m {
            self.x_pts[j] = if j == m - 1 {
                *x_end
            } else {
                dense.eval(self.s_pts[j])
            };
            self.dx_pts[j] = if any_rate && (j > 0 || need_left) {
                Some(dense.eval_derivative(self.s_pts[j]))
            } else {
                None
            };
        }
    }

    /// The first crossing of guard `g` in its direction between consecutive sample points
    /// of the step, if it has one; without one, the guard's value, rate and sign at the
    /// step's end are kept for [`commit_end`](Self::commit_end).
    fn scan_guard<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        dense: &D,
        g: usize,
        tol: f64,
        stats: &mut Stats,
    ) -> Option<Candidate> {
        let tr = self.g[g];
        let dir = tr.dir.filter(|_| !tr.clock)?;
        let t_a = dense.t_start();
        let m = self.s_pts.len();
        let rate_at = |j: usize| -> Option<f64> {
            if !tr.has_rate {
                return None;
            }
            self.dx_pts[j]
                .and_then(|dx| sys.guard_rate(mode, g, t_a + self.s_pts[j], &self.x_pts[j], &dx))
        };
        let mut vl = tr.value;
        let mut cur = if vl != 0.0 { sign(vl) } else { tr.sign };
        let mut rl = tr.rate.or_else(|| rate_at(0));
        for j in 1..m {
            let (sl, sr) = (self.s_pts[j - 1], self.s_pts[j]);
            let vr = sys.guard(mode, g, t_a + sr, &self.x_pts[j]);
            stats.guard_evals += 1;
            let rr = rate_at(j);
            let ls = if vl != 0.0 { sign(vl) } else { cur };
            let found = interval_crossing(
                sys,
                mode,
                dense,
                (g, dir),
                (sl, vl, rl, ls),
                (sr, vr, rr),
                tol,
                stats,
            );
            if let Some((lo, hi, pre)) = found {
                return Some(Candidate {
                    guard: g,
                    lo,
                    hi,
                    pre,
                    ends: (lo == sl && hi == sr).then_some((vl, vr)),
                    clock: None,
                });
            }
            if vr != 0.0 {
                cur = sign(vr);
            }
            vl = vr;
            rl = rr;
            if j == m - 1 {
                self.end[g] = (vr, rr, cur);
            }
        }
        None
    }

    /// [`detect`](Self::detect) for the common case of a whole step scanned at its two ends
    /// only: no sample vectors, one derivative at the end shared by every guard.
    #[allow(clippy::too_many_arguments)]
    fn detect_ends<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized>(
        &mut self,
        sys: &S,
        mode: S::Mode,
        dense: &D,
        x_end: &State<N>,
        opts: &EventOptions,
        tol: f64,
        stats: &mut Stats,
    ) {
        let t_a = dense.t_start();
        let h = dense.span();
        let t_b = t_a + h;
        let turning = opts.turning_points && !dense.certified_guards();
        let dx_end = (turning && self.g.iter().any(|t| t.scanned() && t.has_rate))
            .then(|| dense.eval_derivative(h));
        for g in 0..self.g.len() {
            let tr = self.g[g];
            let Some(dir) = tr.dir.filter(|_| !tr.clock) else {
                continue;
            };
            let vl = tr.value;
            let ls = if vl != 0.0 { sign(vl) } else { tr.sign };
            let rl = if turning && tr.has_rate {
                tr.rate.or_else(|| {
                    let dx = dense.eval_derivative(0.0);
                    sys.guard_rate(mode, g, t_a, &dense.eval(0.0), &dx)
                })
            } else {
                None
            };
            let vr = sys.guard(mode, g, t_b, x_end);
            stats.guard_evals += 1;
            let rr = match (&dx_end, tr.has_rate) {
                (Some(dx), true) => sys.guard_rate(mode, g, t_b, x_end, dx),
                _ => None,
            };
            if let Some((lo, hi, pre)) = interval_crossing(
                sys,
                mode,
                dense,
                (g, dir),
                (0.0, vl, rl, ls),
                (h, vr, rr),
                tol,
                stats,
            ) {
                self.candidates.push(Candidate {
                    guard: g,
                    lo,
                    hi,
                    pre,
                    ends: (lo == 0.0 && hi == h).then_some((vl, vr)),
                    clock: None,
                });
            }
            self.end[g] = (vr, rr, if vr != 0.0 { sign(vr) } else { ls });
        }
        self.commit_end();
    }
}

/// Whether guard `g` crosses in its direction between two samples `(s, value, rate, sign)` on
/// the left (the sign is the remembered one where the value is zero) and `(s, value, rate)`
/// on the right: a change of sign, or a dip through zero and back around a turning point
/// located from the guard's rate. A change of sign whose end rates say the guard turned inside
/// is bracketed up to the turning point when the extremum is across zero (the right end may
/// sit within rounding of a second root). Returns the bracket and the pre-crossing sign.
#[allow(clippy::too_many_arguments)]
fn interval_crossing<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    dense: &D,
    (g, dir): (usize, Direction),
    (sl, vl, rl, ls): (f64, f64, Option<f64>, f64),
    (sr, vr, rr): (f64, f64, Option<f64>),
    tol: f64,
    stats: &mut Stats,
) -> Option<(f64, f64, f64)> {
    let t_a = dense.t_start();
    // A guard exactly at zero whose rate opposes its side, and turns within the step, dips
    // below zero by about `rl^2 / (2 k)` (`k` the curvature the two rates give): when that is
    // within the state's rounding of zero (`GROUP_ROUNDING * sensitivity * |x|_inf`), the
    // dip is no crossing, as the grouping of roots takes such values for zero (a car at rest:
    // a damper's rate of -1.9e-15 m/s^2 against its departure side, a dip of 5e-29 m/s, which
    // RK45's turning-point search took for a crossing and a crossing back 4e-9 s later).
    let rl = match (rl, rr) {
        (Some(a), Some(b)) if vl == 0.0 && sign(a) == -ls && sign(b) == ls && sr > sl => {
            let depth = a * a * (sr - sl) / (2.0 * (b - a).abs());
            let below_rounding = sys
                .guard_sensitivity(mode, g)
                .is_some_and(|l| depth <= super::GROUP_ROUNDING * l * dense.eval(sl).amax());
            if below_rounding { None } else { rl }
        }
        _ => rl,
    };
    let plain = vr != 0.0 && ls != 0.0 && sign(vr) != ls;
    if plain && !dir.accepts(ls, vr) {
        return None;
    }
    // Rates that say the guard turned inside: moving off the pre side at `sl` and back
    // towards it at `sr`. With a sign change too, the right end may be a second root within
    // rounding of `sr` (its sign is then noise) with the crossing wanted inside: the extremum
    // decides, and a crossing before it is bracketed by `[sl, sm]`.
    let turned =
        ls != 0.0 && matches!((rl, rr), (Some(a), Some(b)) if sign(a) == -ls && sign(b) == ls);
    let plain_candidate = |stats: &mut Stats| {
        let lo = clear_of_noise(sys, mode, dense, g, (sl, vl, rl, ls), sr, stats);
        Some((lo, sr, ls))
    };
    if plain && !turned {
        return plain_candidate(stats);
    }
    if !(turned && (plain || vr == 0.0 || sign(vr) == ls)) {
        return None;
    }
    let (Some(a), Some(b)) = (rl, rr) else {
        return None;
    };
    // The guard turns back inside [sl, sr]: check its extremum.
    let rate = |s: f64| {
        let (x, dx) = dense.eval_with_derivative(s);
        sys.guard_rate(mode, g, t_a + s, &x, &dx).unwrap_or(0.0)
    };
    let sm = if dense.guard_rate_closed_form(g, sl).is_some() {
        // Newton on the rate, with its derivative from the closed form.
        let closed = |s: f64| {
            let (r, dr) = dense
                .guard_rate_closed_form(g, s)
                .unwrap_or((f64::NAN, f64::NAN));
            (r, dr, 0.0)
        };
        let start = if a != b {
            sl + (sr - sl) * a / (a - b)
        } else {
            0.5 * (sl + sr)
        };
        let (_, hi, evals) = crate::numeric::newton_bracket(closed, sl, sr, sign(a), tol, start);
        stats.root_evals += evals;
        stats.guard_evals += evals;
        hi
    } else {
        let br = find_root(rate, sl, a, sr, b, tol);
        stats.root_evals += br.evals;
        stats.guard_evals += br.evals;
        br.hi
    };
    let vm = sys.guard(mode, g, t_a + sm, &dense.eval(sm));
    stats.guard_evals += 1;
    let graze = 64.0 * f64::EPSILON * vl.abs().max(vr.abs());
    if vm.abs() > graze && sign(vm) != ls {
        if dir.accepts(ls, vm) {
            return Some((sl, sm, ls));
        } else if !plain && dir.accepts(vm, ls) {
            return Some((sm, sr, sign(vm)));
        }
    }
    if plain {
        return plain_candidate(stats);
    }
    None
}

/// The left end of a crossing's bracket `[sl, sr]`, moved clear of rounding noise when the
/// guard starts there within noise of zero and moving away from it, deeper into the
/// pre-crossing side `ls` (a guard just crossed at a restart, say): the crossing then lies
/// beyond a turning point, but a root finder on `[sl, sr]` can stop at a sign change of the
/// noise right at `sl` and lose it. Probes at `sl + delta`, `delta` growing fourfold from
/// `4 |vl| / |rate|` (at most 24 probes, within the first half of the bracket), take the first
/// one whose value, and the value of the probe before it, lie on the pre-crossing side and
/// within a factor two of the growth the rate predicts (so not noise); a probe on the crossing's side ends the search (`sl` stays) only
/// when the guard's rate there has turned too (a genuine crossing this close), not when it
/// still has the start's sign (noise). Otherwise `sl` stays.
fn clear_of_noise<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    dense: &D,
    g: usize,
    (sl, vl, rl, ls): (f64, f64, Option<f64>, f64),
    sr: f64,
    stats: &mut Stats,
) -> f64 {
    let Some(a) = rl else { return sl };
    let span = sr - sl;
    if !(a != 0.0 && sign(a) == ls && vl.abs() <= NOISE_REACH * a.abs() * span) {
        return sl;
    }
    let t_a = dense.t_start();
    let mut delta = (4.0 * vl.abs() / a.abs()).max(4.0 * f64::EPSILON * (t_a + sl).abs().max(span));
    // Whether the probe before grew as the rate predicts: two in a row (4x apart) are needed,
    // as one alone can match by chance where the predicted growth is at the noise's level.
    let mut grew_before = false;
    for _ in 0..24 {
        if delta > 0.5 * span {
            break;
        }
        let s = sl + delta;
        let x = dense.eval(s);
        let v = sys.guard(mode, g, t_a + s, &x);
        stats.guard_evals += 1;
        let grown = (v - vl).abs();
        let grew = v != 0.0
            && sign(v) == ls
            && grown >= 0.5 * a.abs() * delta
            && grown <= 2.0 * a.abs() * delta;
        if grew && grew_before {
            return s;
        }
        grew_before = grew;
        if v != 0.0 && sign(v) != ls && v.abs() >= 0.5 * a.abs() * delta {
            // On the crossing's side already: a genuine crossing this close to the start only
            // if the guard has turned there (its rate no longer has the start's sign), and
            // then the bracket stays; with the rate unchanged it is rounding noise (of a
            // state within ulps of the start), and the probes go on.
            let dx = dense.eval_derivative(s);
            stats.guard_evals += 1;
            let turned = sys
                .guard_rate(mode, g, t_a + s, &x, &dx)
                .is_none_or(|r| r == 0.0 || sign(r) != ls);
            if turned {
                break;
            }
        }
        delta *= 4.0;
    }
    sl
}

/// A left bracket end counts as near zero (see [`clear_of_noise`]) when its guard value is
/// below this fraction of what its rate covers over the bracket.
const NOISE_REACH: f64 = 1e-6;

#[cfg(test)]
pub(crate) mod tests;
