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
/// use jounce::numeric::find_root;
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
    lo: f64,
    hi: f64,
    pre: f64,
    tol: f64,
    start: f64,
) -> (f64, f64, usize) {
    // Halley's iteration without a second derivative is Newton's, and with no bound on the
    // third it never predicts: every returned end has been probed.
    halley_bracket(
        |x| {
            let (v, d, noise) = f(x);
            Probe {
                v,
                d,
                d2: 0.0,
                d3_max: f64::INFINITY,
                noise,
            }
        },
        lo,
        hi,
        pre,
        tol,
        start,
    )
}

/// One probe of a guard's closed form for [`halley_bracket`]: value, first and second time
/// derivatives, a bound on the third derivative's magnitude near the probe, and the value's
/// rounding allowance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Probe {
    pub v: f64,
    pub d: f64,
    pub d2: f64,
    pub d3_max: f64,
    pub noise: f64,
}

/// Safeguarded Halley iteration for a root of `f` in `[lo, hi]` with `f(lo)` of sign `pre`,
/// for callers that check the result on the system's own guard (as
/// [`settle`](fn@crate::numeric::settle) does): the returned bracket may be *predicted* rather
/// than probed.
///
/// Each iterate keeps the bracket; the correction is Halley's, `-v d / (d^2 - v d2 / 2)`
/// (Newton's when `d2` is zero), with a bisection instead when it leaves the bracket or fails
/// to halve `|f|`. After a correction `delta` the error of the new point is to leading order
/// at most `(A^2 + B) |delta|^3` with `A = |d2| / (2 |d|)` and `B = d3_max / (6 |d|)`; when
/// twice that is below a tenth of the closing distance the iteration stops without probing
/// the new point and returns it as both ends (as for a probe within the rounding allowance of
/// zero: the caller's settling steps out from it). An infinite `d3_max` never predicts.
/// Returns `(lo, hi, evals)` as [`newton_bracket`] does; `evals` counts the probes.
pub(crate) fn halley_bracket<F: FnMut(f64) -> Probe>(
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
        let p = f(x);
        evals += 1;
        if p.v.abs() <= p.noise {
            return (x, x, evals);
        }
        let on_pre = p.v.signum() == pre;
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
        // Halley's correction with one division (Newton's without a second derivative).
        let step = if p.d2 == 0.0 {
            -p.v / p.d
        } else {
            -p.v * p.d / (p.d * p.d - 0.5 * p.v * p.d2)
        };
        let next_pt = x + step;
        let progress = p.v.abs() <= 0.5 * v_prev;
        v_prev = p.v.abs();
        let ok = p.d != 0.0 && step.is_finite() && inside(next_pt, lo, hi) && progress;
        let close = (0.5 * tol).max(2.0 * x.abs().max(f64::MIN_POSITIVE) * f64::EPSILON);
        // The predicted error `2 (A^2 + B) |step|^3` against a tenth of `close`, both sides
        // times `d^2`.
        if ok {
            let k = 0.25 * p.d2 * p.d2 + p.d3_max * p.d.abs() / 6.0;
            if 2.0 * k * step.abs().powi(3) <= 0.1 * close * p.d * p.d {
                return (next_pt, next_pt, evals);
            }
        }
        let mut next = if ok { next_pt } else { mid };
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

    /// `sin x - 1/2` with its exact derivatives and `|g'''| <= 1`: Halley's cubic convergence
    /// and the predicted stop need fewer probes than Newton from the same start, and the
    /// predicted point is the root to an ulp.
    #[test]
    fn halley_stops_on_a_predicted_root_in_fewer_probes_than_newton() {
        let root = 0.5f64.asin();
        let probe = |x: f64| Probe {
            v: x.sin() - 0.5,
            d: x.cos(),
            d2: -x.sin(),
            d3_max: 1.0,
            noise: 0.0,
        };
        let newton = |x: f64| (x.sin() - 0.5, x.cos(), 0.0);
        for start in [0.3, 0.6, 0.9] {
            let (lo, hi, evals) = halley_bracket(probe, 0.0, 1.0, -1.0, 1e-15, start);
            let (_, _, n_evals) = newton_bracket(newton, 0.0, 1.0, -1.0, 1e-15, start);
            assert!(
                evals < n_evals,
                "from {start}: {evals} vs Newton's {n_evals}"
            );
            assert!(evals <= 3, "from {start}: {evals}");
            assert!(
                lo <= hi && (lo - root).abs() <= 2.0 * f64::EPSILON,
                "{lo} {hi}"
            );
            assert!((hi - root).abs() <= 2.0 * f64::EPSILON, "{lo} {hi}");
        }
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
