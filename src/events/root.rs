//! A bracketing root finder in the spirit of Brent–Dekker.
//!
//! The bracket `[lo, hi]` is kept explicitly, with `f(lo)` on the side before the crossing and
//! `f(hi)` on the side after it, so that an event can be reported at a point that lies
//! *past* the crossing (the guard already has its new sign there and does not fire again at the
//! restart). Each iteration tries inverse quadratic interpolation (or the secant), nudged at
//! least half a tolerance inside the bracket so that the bracket itself collapses, and falls
//! back to bisection whenever two iterations fail to halve the bracket.

/// The result of a root search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Point on the pre-crossing side (or the root itself if it was hit exactly).
    pub lo: f64,
    /// Point on the post-crossing side (or the root itself if it was hit exactly).
    pub hi: f64,
    /// Function evaluations spent.
    pub evals: usize,
}

impl Bracket {
    /// Width of the final bracket.
    pub fn width(&self) -> f64 {
        (self.hi - self.lo).abs()
    }
}

/// Find a zero of `f` between `a` and `b` (`a < b`), given `fa = f(a)` and `fb = f(b)` of
/// opposite signs, until the bracket is no wider than `tol` or no `f64` lies strictly inside it.
///
/// ```
/// use jounce::events::find_root;
/// let f = |x: f64| x * x - 2.0;
/// let br = find_root(f, 1.0, f(1.0), 2.0, f(2.0), 1e-15);
/// assert!((br.hi - 2f64.sqrt()).abs() <= 1e-15);
/// assert!(f(br.hi) >= 0.0 && f(br.lo) <= 0.0);
/// ```
pub fn find_root<F: FnMut(f64) -> f64>(
    mut f: F,
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    tol: f64,
) -> Bracket {
    let (mut lo, mut flo, mut hi, mut fhi) = (a, fa, b, fb);
    let mut third: Option<(f64, f64)> = None;
    let mut evals = 0;
    let mut widths = [hi - lo, hi - lo];
    let mut force_bisect = false;
    for _ in 0..400 {
        let w = hi - lo;
        if w <= tol {
            break;
        }
        let mut x = if force_bisect {
            lo + 0.5 * w
        } else {
            interpolate(lo, flo, hi, fhi, third)
        };
        let d = (0.5 * tol).min(0.25 * w);
        if !(x > lo && x < hi) {
            x = lo + 0.5 * w;
        }
        x = x.clamp(lo + d, hi - d);
        if x <= lo || x >= hi {
            // The nudge is below an ulp: the midpoint, if it is a new point.
            x = lo + 0.5 * w;
            if x <= lo || x >= hi {
                break; // no representable point strictly inside
            }
        }
        let fx = f(x);
        evals += 1;
        if fx == 0.0 {
            return Bracket {
                lo: x,
                hi: x,
                evals,
            };
        }
        if (fx < 0.0) == (flo < 0.0) {
            third = Some((lo, flo));
            lo = x;
            flo = fx;
        } else {
            third = Some((hi, fhi));
            hi = x;
            fhi = fx;
        }
        let new_w = hi - lo;
        force_bisect = new_w > 0.5 * widths[0];
        widths = [widths[1], new_w];
    }
    Bracket { lo, hi, evals }
}

/// Inverse quadratic interpolation through three points when they are distinct in `f`, else
/// the secant through the bracket ends.
fn interpolate(lo: f64, flo: f64, hi: f64, fhi: f64, third: Option<(f64, f64)>) -> f64 {
    if let Some((c, fc)) = third
        && fc != flo
        && fc != fhi
        && flo != fhi
    {
        let (a, fa, b, fb) = (lo, flo, hi, fhi);
        return a * fb * fc / ((fa - fb) * (fa - fc))
            + b * fa * fc / ((fb - fa) * (fb - fc))
            + c * fa * fb / ((fc - fa) * (fc - fb));
    }
    lo - flo * (hi - lo) / (fhi - flo)
}

/// A safeguarded Newton iteration for a root of `f` in `[lo, hi]` with `f(lo)` of sign `pre`
/// (non-zero) and `f(hi)` of the other sign; `f` returns the value and the derivative.
/// Returns `(lo, hi, evals)` with `hi - lo <= tol` (or no `f64` strictly inside), `lo` on the
/// pre side and `hi` on the post side, or both at a point where `f` is zero or within its
/// rounding allowance (the third value `f` returns): below that, signs are noise.
///
/// Each iterate keeps the bracket; a Newton point outside it, or an iteration that fails to
/// halve `|f|`, gives a bisection instead. Once the Newton correction is below half a tolerance
/// (or an ulp), the next point is put just across the root, so that the bracket closes from
/// both sides with one more evaluation.
pub(crate) fn newton_bracket<F: FnMut(f64) -> (f64, f64, f64)>(
    mut f: F,
    mut lo: f64,
    mut hi: f64,
    pre: f64,
    tol: f64,
    start: f64,
) -> (f64, f64, usize) {
    let mut evals = 0;
    let inside = |x: f64, lo: f64, hi: f64| x > lo && x < hi;
    let mut x = if inside(start, lo, hi) {
        start
    } else {
        0.5 * (lo + hi)
    };
    let mut v_prev = f64::INFINITY;
    for _ in 0..200 {
        if hi - lo <= tol || !inside(x, lo, hi) {
            break;
        }
        let (v, d, noise) = f(x);
        evals += 1;
        if v.abs() <= noise {
            return (x, x, evals);
        }
        let on_pre = v.signum() == pre;
        if on_pre {
            lo = x;
        } else {
            hi = x;
        }
        let w = hi - lo;
        if w <= tol || lo.next_up() >= hi {
            break;
        }
        let mid = lo + 0.5 * w;
        let step = -v / d;
        let newton = x + step;
        // Newton while it stays inside the bracket and at least halves |f|.
        let progress = v.abs() <= 0.5 * v_prev;
        v_prev = v.abs();
        let mut next = if d != 0.0 && step.is_finite() && inside(newton, lo, hi) && progress {
            newton
        } else {
            mid
        };
        let close = (0.5 * tol).max(2.0 * x.abs().max(f64::MIN_POSITIVE) * f64::EPSILON);
        if (next - x).abs() <= close {
            // Converged: step just across the root to close the bracket.
            next = if on_pre { x + close } else { x - close };
            if !inside(next, lo, hi) {
                next = mid;
            }
        }
        if !inside(next, lo, hi) {
            break;
        }
        x = next;
    }
    (lo, hi, evals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brackets_collapse_to_tolerance() {
        // cos has a root at pi/2; a tolerance far below the value's ulp is stopped by
        // representability, not by the iteration cap.
        let f = |x: f64| x.cos();
        let br = find_root(f, 1.0, f(1.0), 2.0, f(2.0), 1e-30);
        assert!(br.width() <= 2.0 * f64::EPSILON * 2.0);
        assert!((br.hi - std::f64::consts::FRAC_PI_2).abs() < 4e-16);
        assert!(br.evals < 80, "{} evaluations", br.evals);
    }

    #[test]
    fn post_side_has_post_sign() {
        let f = |x: f64| (x - 0.3).powi(3);
        let br = find_root(f, 0.0, f(0.0), 1.0, f(1.0), 1e-14);
        assert!(f(br.lo) <= 0.0 && f(br.hi) >= 0.0);
        assert!(br.width() <= 1e-14);
        assert!((br.hi - 0.3).abs() <= 1e-14);
    }

    #[test]
    fn newton_closes_a_tight_bracket_in_few_evaluations() {
        let f = |x: f64| (x.sin() - 0.5, x.cos(), 0.0);
        let (lo, hi, evals) = newton_bracket(f, 0.0, 1.0, -1.0, 1e-15, 0.6);
        let root = 0.5f64.asin();
        assert!(hi - lo <= 1e-15 && lo <= root + 1e-16 && hi >= root - 1e-16);
        assert!(f(lo).0 <= 0.0 && f(hi).0 >= 0.0);
        assert!(evals <= 6, "{evals}");
    }
}
