//! Stage 2, *locate*: refine each candidate bracket to the time tolerance and keep the earliest
//! crossing, together with every guard that crosses within the tolerance of it or already
//! reads on its post-crossing side at the located state.

use super::detect::Candidate;
use crate::integrators::DenseOutput;
use crate::model::{HybridSystem, State};
use crate::numeric::{find_root, newton_bracket, settle, sign};
use crate::solution::Stats;
use smallvec::SmallVec;

/// The rounding of a state, relative to its largest component, within which a guard that
/// crosses later in the same step is taken to cross with the earliest one (see
/// [`HybridSystem::guard_sensitivity`]): 1024 ulps. Measured on the half and full car over
/// 1 km of ISO C (one path under both sides): at the earliest root, a twin damper's guard read
/// up to 1.9e-14 `|c|_1 |x|_inf` from zero under the exact integrator (its modal readings
/// round with the eigenvector matrix's condition, 1.3e5 for the ride's modes) and 5e-17 under
/// RK45; a distinct guard crossing later in the same step, 1.8e-3 or more.
pub const GROUP_ROUNDING: f64 = 1024.0 * f64::EPSILON;

/// The earliest crossing of a step.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Crossing<const N: usize> {
    /// Offset of the crossing in its step (the post-crossing end of the final bracket).
    pub s: f64,
    /// Widest final bracket of the group.
    pub width: f64,
    /// The guards that cross there, lowest id first, with their post-crossing signs.
    pub guards: SmallVec<[(usize, f64); 4]>,
    /// The state at `s`, when refining the crossing computed it.
    pub x: Option<State<N>>,
}

/// Refine `candidates` (scanned on `dense` in `mode`) and return the earliest crossing group.
pub(crate) fn locate<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    dense: &D,
    candidates: &mut [Candidate],
    tol: f64,
    stats: &mut Stats,
) -> Option<Crossing<N>> {
    if candidates.is_empty() {
        return None;
    }
    let t_a = dense.t_start();
    candidates.sort_by(|a, b| a.lo.total_cmp(&b.lo));
    let mut roots: SmallVec<[(usize, f64, f64, f64); 4]> = SmallVec::new();
    let mut best = f64::INFINITY;
    let mut x_best = None;
    // Roots within a few ulps of the earliest one's absolute time, or within 1e-12 of the
    // step, are the same instant whatever the tolerance: a symmetric car's left and right
    // dampers (the same motion, rounded differently: their roots 1e-16 to 1e-15 s apart)
    // cross together under every integrator, however finely it locates (the exact
    // integrator's tolerance is 1e-15 of its step).
    let span = dense.span();
    let window = |best: f64| {
        tol.max(4.0 * f64::EPSILON * (t_a.abs() + best.abs()))
            .max(1e-12 * span)
    };
    for c in candidates.iter() {
        if c.lo > best + window(best) {
            break;
        }
        let g = c.guard;
        if c.clock.is_some() {
            // a clock fires at its instant exactly: nothing to refine
            if c.hi < best {
                x_best = None;
            }
            best = best.min(c.hi);
            roots.push((g, c.hi, 0.0, 0.0));
            continue;
        }
        let f = |s: f64| sys.guard(mode, g, t_a + s, &dense.eval(s));
        // On a closed form of the guard when the dense output has one, from the secant
        // through the bracket's ends (the scan's values when it saw a plain sign change, else
        // the closed form's); without one, the bracketing root finder on the system's guard.
        let ends = c.ends.or_else(|| {
            let lo = dense.guard_closed_form(g, c.lo)?.0;
            let hi = dense.guard_closed_form(g, c.hi)?.0;
            stats.guard_evals += 2;
            Some((lo, hi))
        });
        let closed = ends.and_then(|ends| closed_form_root(sys, mode, dense, c, ends, tol, stats));
        let (s_ev, width, x_ev) = if let Some(r) = closed {
            r
        } else {
            let (flo, fhi) = c.ends.unwrap_or_else(|| {
                stats.guard_evals += 2;
                (f(c.lo), f(c.hi))
            });
            let flo = if sign(flo) == c.pre {
                flo
            } else {
                c.pre * f64::MIN_POSITIVE
            };
            if fhi == 0.0 {
                (c.hi, 0.0, None)
            } else {
                let br = find_root(f, c.lo, flo, c.hi, fhi, tol);
                stats.root_evals += br.evals;
                stats.guard_evals += br.evals;
                (br.hi, br.width(), None)
            }
        };
        if s_ev < best || (s_ev == best && x_best.is_none()) {
            x_best = x_ev;
        }
        best = best.min(s_ev);
        roots.push((g, s_ev, width, -c.pre));
    }
    roots.retain(|r| r.1 <= best + window(best));
    // A clock in the group sets the group's instant: its other members' roots are that
    // instant within the window, and the clock fires at its own exactly.
    let clock_at = (candidates.iter())
        .filter(|c| c.clock.is_some() && roots.iter().any(|r| r.0 == c.guard))
        .map(|c| c.hi)
        .reduce(f64::min);
    if let Some(s) = clock_at
        && s != best
    {
        best = s;
        x_best = None;
    }
    // A guard whose own root lies farther than the window from the earliest one crossed with
    // the group when, at the state where that one is located, it already reads on its
    // post-crossing side (or zero) — handled now, it would never be seen again — or reads
    // within the state's rounding of zero (`GROUP_ROUNDING * sensitivity * |x|_inf`): its
    // root is then only rounding away, as a symmetric car's left and right dampers' are
    // (their roots were up to 7e-13 s apart on a slow crossing, whatever the integrator).
    if candidates.len() > roots.len() {
        let x = x_best.unwrap_or_else(|| dense.eval(best));
        let x_max = x.amax();
        for c in candidates.iter() {
            // (a clock crosses at its instant only)
            if c.clock.is_some() || roots.iter().any(|r| r.0 == c.guard) {
                continue;
            }
            let v = sys.guard(mode, c.guard, t_a + best, &x);
            stats.guard_evals += 1;
            let rounding = || {
                sys.guard_sensitivity(mode, c.guard)
                    .is_some_and(|l| v.abs() <= GROUP_ROUNDING * l * x_max)
            };
            if v == 0.0 || sign(v) == -c.pre || rounding() {
                roots.push((c.guard, best, 0.0, -c.pre));
            }
        }
    }
    roots.sort_by_key(|r| r.0);
    Some(Crossing {
        s: best,
        width: roots.iter().map(|r| r.2).fold(0.0, f64::max),
        guards: roots.iter().map(|r| (r.0, r.3)).collect(),
        x: x_best,
    })
}

/// Refine candidate `c` on a closed form of its guard, started from the secant through the
/// bracket's ends (guard values `(vlo, vhi)`): with the dense output's own refinement when it
/// has one ([`DenseOutput::refine_closed_form`]: the exact integrator's Halley iteration
/// sharing exponentials between probes), else by safeguarded Newton on
/// [`DenseOutput::guard_closed_form`], the final bracket checked, and if need be widened and
/// closed again, on the system's own guard, so that the reported point reads the post sign
/// exactly as with the bracketing root finder. Returns the offset, the final bracket's width
/// and, when known, the state at the offset; `None` when the dense output has no closed form
/// of the guard.
fn closed_form_root<S: HybridSystem<N>, D: DenseOutput<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    dense: &D,
    c: &Candidate,
    (vlo, vhi): (f64, f64),
    tol: f64,
    stats: &mut Stats,
) -> Option<(f64, f64, Option<State<N>>)> {
    let t_a = dense.t_start();
    let g = c.guard;
    let start = if vlo != vhi && vlo.is_finite() && vhi.is_finite() {
        c.lo + (c.hi - c.lo) * vlo / (vlo - vhi)
    } else {
        0.5 * (c.lo + c.hi)
    };
    let own = dense.refine_closed_form(g, (c.lo, c.hi, c.pre), tol, start, &mut |s, x| {
        sys.guard(mode, g, t_a + s, x)
    });
    let r = match own {
        Some(r) => r,
        None => {
            // (At offset 0 the closed form costs no exponential: a cheap test of whether it
            // exists.)
            dense.guard_closed_form(g, 0.0)?;
            let closed = |s: f64| {
                dense
                    .guard_closed_form(g, s)
                    .unwrap_or((f64::NAN, f64::NAN, 0.0))
            };
            let (lo, hi, evals) = newton_bracket(closed, c.lo, c.hi, c.pre, tol, start);
            let mut r = settle(
                |s| {
                    let x = dense.eval(s);
                    (sys.guard(mode, g, t_a + s, &x), x)
                },
                (lo, hi),
                (c.lo, c.hi, c.pre),
                tol,
            );
            r.root_evals += evals;
            r.guard_evals += evals;
            r
        }
    };
    stats.root_evals += r.root_evals;
    stats.guard_evals += r.guard_evals;
    Some((r.s, r.width, r.x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::EventOptions;
    use crate::events::detect::GuardWatch;
    use crate::events::detect::tests::{Levels, SinStep};
    use crate::model::Direction;

    /// Guards `x - level_g`, rising, on `x = sin t`, with a sensitivity when given.
    struct Twins {
        levels: [f64; 2],
        sensitivity: Option<f64>,
    }

    impl HybridSystem<1> for Twins {
        type Mode = ();
        fn flow(&self, _m: (), t: f64, _x: &State<1>) -> State<1> {
            State::<1>::new(t.cos())
        }
        fn guard_count(&self) -> usize {
            2
        }
        fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
            Some(Direction::Rising)
        }
        fn guard(&self, _m: (), g: usize, _t: f64, x: &State<1>) -> f64 {
            x[0] - self.levels[g]
        }
        fn guard_rate(
            &self,
            _m: (),
            _g: usize,
            _t: f64,
            _x: &State<1>,
            dx: &State<1>,
        ) -> Option<f64> {
            Some(dx[0])
        }
        fn guard_sensitivity(&self, _m: (), _g: usize) -> Option<f64> {
            self.sensitivity
        }
    }

    /// Near the top of the sine (a slow crossing, rate 4.5e-3), two levels 1e-14 apart have
    /// roots 2.2e-12 s apart, beyond the window of the step (1.2e-13 s): with the guards'
    /// sensitivity they cross as one event (the second reads within `GROUP_ROUNDING` of zero
    /// at the first's root), without it as two; levels 1e-9 apart cross as two either way.
    #[test]
    fn a_guard_within_the_states_rounding_of_zero_crosses_with_the_earliest() {
        let step = SinStep { t0: 1.45, h: 0.12 };
        let run = |levels: [f64; 2], sensitivity: Option<f64>| {
            let sys = Twins {
                levels,
                sensitivity,
            };
            let mut tr = GuardWatch::<1>::new(2);
            let mut stats = Stats::default();
            tr.init(&sys, (), step.t0, &step.eval(0.0), &[], &mut stats);
            let opts = EventOptions::default();
            let end = step.eval(step.h);
            tr.detect(
                &sys,
                (),
                &step,
                0.0,
                (step.t0 + step.h, &end),
                &opts,
                1e-15,
                &mut stats,
            );
            assert_eq!(tr.candidates.len(), 2);
            let cx = locate(&sys, (), &step, &mut tr.candidates, 1e-15, &mut stats).unwrap();
            let roots: Vec<f64> = levels.iter().map(|l| l.asin() - step.t0).collect();
            assert!((cx.s - roots[0]).abs() < 1e-13, "{} vs {}", cx.s, roots[0]);
            (
                cx.guards.iter().map(|g| g.0).collect::<Vec<_>>(),
                roots[1] - roots[0],
            )
        };
        let l = 0.99999;
        let (twins, split) = run([l, l + 1e-14], Some(1.0));
        assert!(split > 1e-12, "{split}");
        assert_eq!(twins, [0, 1]);
        assert_eq!(run([l, l + 1e-14], None).0, [0]);
        assert_eq!(run([l, l + 1e-9], Some(1.0)).0, [0]);
    }

    #[test]
    fn the_earliest_crossing_wins_and_simultaneous_guards_group() {
        // Guards 0 and 2 cross together at asin(0.5); guard 1 later, at asin(0.8).
        let sys = Levels {
            levels: vec![
                (0.5, Direction::Rising),
                (0.8, Direction::Rising),
                (0.5, Direction::Either),
            ],
            rate: true,
        };
        let step = SinStep { t0: 0.0, h: 1.2 };
        let mut tr = GuardWatch::<1>::new(3);
        let mut stats = Stats::default();
        tr.init(&sys, (), 0.0, &step.eval(0.0), &[], &mut stats);
        let opts = EventOptions::default();
        tr.detect(
            &sys,
            (),
            &step,
            0.0,
            (1.2, &step.eval(1.2)),
            &opts,
            1e-15,
            &mut stats,
        );
        assert_eq!(tr.candidates.len(), 3);
        let cx = locate(&sys, (), &step, &mut tr.candidates, 1e-15, &mut stats).unwrap();
        assert_eq!(cx.guards.as_slice(), &[(0, 1.0), (2, 1.0)]);
        assert!((cx.s - 0.5f64.asin()).abs() < 2e-15, "{}", cx.s);
        assert!(cx.width <= 1e-15);
        // The reported point lies on the post-crossing side.
        assert!(step.eval(cx.s)[0] >= 0.5);
    }
}
