//! Stage 2, *locate*: refine each candidate bracket to the time tolerance and keep the earliest
//! crossing, together with every guard that crosses within the tolerance of it or already
//! reads on its post-crossing side at the located state.

use super::detect::Candidate;
use crate::integrators::DenseOutput;
use crate::model::{HybridSystem, State};
use crate::numeric::{find_root, newton_bracket, settle, sign};
use crate::solution::Stats;
use smallvec::SmallVec;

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
    // A guard whose own root lies farther than the tolerance from the earliest one, but which
    // already reads on its post-crossing side (or zero) at the state where that one is
    // located, crossed with the group (the two roots are within rounding of each other, as a
    // symmetric car's left and right dampers are): handled now, it would never be seen again.
    if candidates.len() > roots.len() {
        let x = x_best.unwrap_or_else(|| dense.eval(best));
        for c in candidates.iter() {
            if roots.iter().any(|r| r.0 == c.guard) {
                continue;
            }
            let v = sys.guard(mode, c.guard, t_a + best, &x);
            stats.guard_evals += 1;
            if v == 0.0 || sign(v) == -c.pre {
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
            &step.eval(1.2),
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
