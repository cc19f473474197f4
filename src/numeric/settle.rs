//! Settling a bracket found on a closed form of a guard on the system's own guard.

use super::{find_root, sign};
use nalgebra::SVector;

/// A crossing refined on a closed form and settled on the system's guard
/// ([`DenseOutput::refine_closed_form`](crate::integrators::DenseOutput::refine_closed_form)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardRoot<const N: usize> {
    /// Offset of the crossing: the post-crossing end of the final bracket.
    pub s: f64,
    /// Width of the final bracket.
    pub width: f64,
    /// The state at `s`, when the refinement computed it.
    pub x: Option<SVector<f64, N>>,
    /// Evaluations spent by root finders (closed form and system's guard).
    pub root_evals: usize,
    /// Evaluations of the guard (closed form and system's guard).
    pub guard_evals: usize,
}

/// Settle a bracket `(lo, hi)` found on a closed form of a guard on the system's own guard:
/// `f(s)` gives the system's guard value at offset `s` and the state there. Starting from the
/// closed form's bracket, step out by doubling nudges until the system's guard reads the pre
/// sign at one end and the post sign at the other (the two agree but for a band of a few ulps
/// of the guard over its slope), then close that bracket on the system's guard, so that the
/// reported point reads the post sign exactly as with the bracketing root finder. The third
/// argument is the scan's bracket `(lo, hi, pre)`, which the nudges do not leave.
pub(crate) fn settle<const N: usize>(
    mut f: impl FnMut(f64) -> (f64, SVector<f64, N>),
    (lo, hi): (f64, f64),
    (c_lo, c_hi, pre): (f64, f64, f64),
    tol: f64,
) -> GuardRoot<N> {
    let side = |v: f64| if v == 0.0 { 0.0 } else { sign(v) };
    let mut evals = 0;
    let mut eval = |s: f64| {
        evals += 1;
        f(s)
    };
    let (mut a, mut b) = (lo, hi);
    let (mut fa, x) = eval(a);
    let mut xa = Some(x);
    let (mut fb, mut xb) = if b == a {
        (fa, xa)
    } else {
        let (v, x) = eval(b);
        (v, Some(x))
    };
    let done = |s: f64, width: f64, x: Option<SVector<f64, N>>, evals: usize| GuardRoot {
        s,
        width,
        x,
        root_evals: 0,
        guard_evals: evals,
    };
    let mut nudge = 0.5 * tol;
    for _ in 0..80 {
        let a_ok = side(fa) == pre;
        let b_ok = side(fb) == -pre || fb == 0.0;
        if a_ok && b_ok {
            break;
        }
        if !a_ok {
            (b, fb, xb) = (a, fa, xa);
            a = (a - nudge).max(c_lo);
            (fa, xa) = if a == c_lo {
                (pre * f64::MIN_POSITIVE, None)
            } else {
                let (v, x) = eval(a);
                (v, Some(x))
            };
        } else {
            (a, fa, xa) = (b, fb, xb);
            b = (b + nudge).min(c_hi);
            let (v, x) = eval(b);
            (fb, xb) = (v, Some(x));
        }
        nudge *= 2.0;
        if fb == 0.0 {
            return done(b, 0.0, xb, evals); // the system's guard is exactly zero there
        }
    }
    if fb == 0.0 {
        return done(b, 0.0, xb, evals);
    }
    if b - a > tol && side(fa) == pre && side(fb) == -pre {
        // The state of the reported point as `f` gave it with its guard value (`f` may round
        // differently on another call): the last post-side evaluation, which is where the
        // bracket's post end last moved.
        let mut post = xb.map(|x| (b, x));
        let br = find_root(
            |s| {
                let (v, x) = eval(s);
                if side(v) != pre {
                    post = Some((s, x));
                }
                v
            },
            a,
            fa,
            b,
            fb,
            tol,
        );
        let x = post.filter(|p| p.0 == br.hi).map(|p| p.1);
        let mut r = done(br.hi, br.width(), x, evals);
        r.root_evals = br.evals;
        return r;
    }
    done(b, b - a, xb, evals)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A probe that understates its derivatives (it claims `x^3 - 0.1` is a line of slope 1)
    /// makes the Halley iteration stop on a wrong predicted root; settling on the function
    /// itself still brackets the true root to the tolerance, post side reported.
    #[test]
    fn settling_corrects_a_wrong_predicted_root() {
        use crate::numeric::{Probe, halley_bracket};
        let root = 0.1f64.cbrt();
        let lying = |x: f64| Probe {
            v: x * x * x - 0.1,
            d: 1.0,
            d2: 0.0,
            d3_max: 0.0,
            noise: 0.0,
        };
        let (lo, hi, _) = halley_bracket(lying, 0.0, 1.0, -1.0, 1e-15, 0.2);
        assert!((lo - root).abs() > 0.1 && lo == hi, "{lo} {hi}");
        let f = |s: f64| (s * s * s - 0.1, SVector::<f64, 1>::new(s));
        let r = settle(f, (lo, hi), (0.0, 1.0, -1.0), 1e-15);
        assert!(r.width <= 1e-15, "{}", r.width);
        assert!(f(r.s).0 >= 0.0 && f(r.s - r.width).0 <= 0.0);
        assert!((r.s - root).abs() <= 1e-15, "{} vs {root}", r.s);
        assert_eq!(r.x.map(|x| x[0]), Some(r.s));
    }
}
