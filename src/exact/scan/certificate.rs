//! The certificate of one linear guard over a step: the guard as a scalar exponential sum
//! ([`ExpSum`]) and the bounds that prove it has at most one root there.
//!
//! Over a step of a mode in modal form a linear guard is `g(s) = Re Σ a_i exp(rho_i s) + b0 +
//! b1 s`; Taylor bounds on `g` and its derivatives over the step certify, in levels, that it
//! has no root, is monotone (at most one root: the end signs decide), or turns once (the
//! step is cut at the turning point). Values at `s = 0` are taken `16 eps Σ |terms|` closer to
//! zero than computed, to cover their rounding. The invariant the driver relies on: in a step
//! it receives every watched guard has at most one root, so the end-point sign test is
//! complete and two crossings, however close, are never stepped over. The derivation, level by
//! level: `docs/exact-integrator.md`, *The certificate of a linear guard over a step*.

use super::*;

/// Relative rounding allowance of a value at `s = 0`, times the sum of the magnitudes of its
/// terms.
pub(super) const ROUND: f64 = 16.0 * f64::EPSILON;

/// Inflation of the derivative bounds for their own rounding.
pub(super) const BOUND_SLACK: f64 = 1.0 + 1e-12;

/// One term `Re(a exp(rho s))`, with `w[k] = |rho|^k max(1, exp(Re rho H))` for the bounds.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ExpTerm {
    pub a: Complex64,
    pub rho: Complex64,
    pub w: [f64; 4],
}

impl ExpTerm {
    #[inline]
    pub(super) fn new(a: Complex64, rho: Complex64, w: [f64; 4]) -> Self {
        ExpTerm { a, rho, w }
    }
}

/// From the terms `(a, rho, w)` of `g = b0 + b1 s + Re Σ a e^{rho s}`: `g, g', g''` at
/// `s = 0`, the sums of magnitudes of their terms (rounding scale), and the bounds on `|g''|`
/// and `|g'''|` over `[0, H]`.
#[inline]
pub(super) fn start_data(
    terms: impl Iterator<Item = (Complex64, Complex64, [f64; 4])>,
    b0: f64,
    b1: f64,
) -> ([f64; 3], [f64; 3], f64, f64) {
    let mut g = [b0, b1, 0.0];
    let mut m = [b0.abs(), b1.abs(), 0.0];
    let (mut m2, mut m3) = (0.0, 0.0);
    add_terms(terms, &mut g, &mut m, (&mut m2, &mut m3));
    (g, m, m2 * BOUND_SLACK, m3 * BOUND_SLACK)
}

/// Add the terms `(a, rho, w)` (`Re a e^{rho s}`, bound weights `w`) to the derivatives `g` at
/// `s = 0`, their magnitude sums `m` and the bounds `m2`, `m3` (see [`start_data`]).
#[inline]
pub(super) fn add_terms(
    terms: impl Iterator<Item = (Complex64, Complex64, [f64; 4])>,
    g: &mut [f64; 3],
    m: &mut [f64; 3],
    (m2, m3): (&mut f64, &mut f64),
) {
    for (a, rho, w) in terms {
        let a1 = a * rho;
        let a2 = a1 * rho;
        g[0] += a.re;
        g[1] += a1.re;
        g[2] += a2.re;
        let am = abs(a);
        m[0] += am;
        m[1] += am * w[1];
        m[2] += am * w[2];
        *m2 += am * w[2];
        *m3 += am * w[3];
    }
}

/// `g`, `g'` and the rounding level of `g` (`4 eps Σ |terms|`) at offset `s`, from the terms
/// `(a, rho)` of `g = b0 + b1 s + Re Σ a e^{rho s}`. At `s = 0` no exponential is evaluated.
#[inline]
pub(super) fn value_at(
    terms: impl Iterator<Item = (Complex64, Complex64)>,
    b0: f64,
    b1: f64,
    s: f64,
) -> (f64, f64, f64) {
    let lin = b0 + b1 * s;
    let (mut v, mut d, mut mag) = (lin, b1, lin.abs());
    for (a, rho) in terms {
        let ae = if s == 0.0 { a } else { a * cexp(rho * s) };
        v += ae.re;
        d += (ae * rho).re;
        mag += abs(ae);
    }
    (v, d, 4.0 * f64::EPSILON * mag)
}

/// `Re Σ a_i exp(rho_i s) + b0 + b1 s` over a step; terms stored inline (`N` homogeneous plus
/// at most [`MAX_CERTIFIED_TERMS`] forced).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ExpSum<const N: usize> {
    pub hom: [ExpTerm; N],
    pub n_hom: usize,
    pub forced: [ExpTerm; MAX_CERTIFIED_TERMS],
    pub n_forced: usize,
    pub b0: f64,
    pub b1: f64,
}

/// What the bounds prove over `[0, length]` ([`certify_from`]; the tests' `ExpSum::certify`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Certificate {
    /// `g` has at most one root in `[0, length]` (it keeps its sign, or is strictly monotone).
    AtMostOne(f64),
    /// `g'` keeps its sign on `[0, length)` except for at most one root: the caller finds the
    /// turning point with [`ExpSum::turning_point`] and cuts the step there.
    Turning(f64),
    /// Nothing could be proved (`g`, `g'` and `g''` all within rounding of zero at `s = 0`).
    None,
}

/// Smallest positive root of `p0 + p1 u - m u^2 / 2` with `p0 > 0` (infinite if none).
#[inline]
pub(super) fn concave_root(p0: f64, p1: f64, m: f64) -> f64 {
    if m <= 0.0 {
        return if p1 >= 0.0 { f64::INFINITY } else { p0 / -p1 };
    }
    let disc = (p1 * p1 + 2.0 * m * p0).sqrt();
    if p1 >= 0.0 {
        (p1 + disc) / m
    } else {
        2.0 * p0 / (disc - p1)
    }
}

#[inline]
pub(super) fn abs(z: Complex64) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

impl<const N: usize> ExpSum<N> {
    pub(super) fn terms(&self) -> impl Iterator<Item = &ExpTerm> {
        self.hom[..self.n_hom]
            .iter()
            .chain(&self.forced[..self.n_forced])
    }

    pub(super) fn start(&self) -> ([f64; 3], [f64; 3], f64, f64) {
        start_data(self.terms().map(|t| (t.a, t.rho, t.w)), self.b0, self.b1)
    }

    /// The longest stretch from `s = 0` (at most `h_max`, the `H` of the bounds) over which
    /// `g` provably has at most one root; `floor` is the length below which level 2 is tried.
    /// (The scan itself goes through [`CertifiedMode::certified_length`], on the same functions.)
    #[cfg(test)]
    pub fn certify(&self, h_max: f64, floor: f64) -> Certificate {
        let (g, m, m2, m3) = self.start();
        certify_from(g, m, m2, m3, h_max, floor)
    }

    /// `g` and `g'` at offset `s`, and the rounding level of `g` there.
    #[cfg(test)]
    pub fn eval(&self, s: f64) -> (f64, f64, f64) {
        value_at(self.terms().map(|t| (t.a, t.rho)), self.b0, self.b1, s)
    }

    /// `g'` and `g''` at offset `s`.
    #[inline]
    pub(super) fn eval_rate(&self, s: f64) -> (f64, f64) {
        let mut d = self.b1;
        let mut dd = 0.0;
        for t in self.terms() {
            let ae = t.a * t.rho * cexp(t.rho * s);
            d += ae.re;
            dd += (ae * t.rho).re;
        }
        (d, dd)
    }

    /// After [`Certificate::Turning`]`(u)`: the length of the first monotone piece of
    /// `[0, u]`. `g''` keeps its sign on `[0, u]`, so `g'` has at most one root there: if `g'`
    /// changes sign, the piece ends at that root (safeguarded Newton on `g'`), otherwise the
    /// whole of `[0, u]` is monotone. A root of `g'` within rounding of `0` does not cut.
    pub fn turning_point(&self, u: f64) -> f64 {
        let (d0, _) = self.eval_rate(0.0);
        let (_, m, _, _) = self.start();
        cut_at_turning(|x| self.eval_rate(x), d0, ROUND * m[1], u)
    }
}

/// The length of the first monotone piece of `[0, u]`, on which `g''` keeps its sign (so `g'`
/// has at most one root there), given `rate(s) = (g'(s), g''(s))`, `g'(0) = d0` and the
/// rounding level `round` of `d0`: if `g'` changes sign, the piece ends at that root
/// (safeguarded Newton on `g'`), otherwise it is the whole of `[0, u]`. A root of `g'` within
/// rounding of `0` does not cut; a rate that is not finite gives no piece (`0`).
pub(super) fn cut_at_turning(rate: impl Fn(f64) -> (f64, f64), d0: f64, round: f64, u: f64) -> f64 {
    let (du, _) = rate(u);
    if !du.is_finite() {
        // No rate to go by: nothing is certified.
        return 0.0;
    }
    if d0.abs() <= round || du == 0.0 || d0.signum() == du.signum() {
        return u;
    }
    let rate = |x: f64| {
        let (d, dd) = rate(x);
        (d, dd, 0.0)
    };
    // The piece ends on the far side of the turning point's bracket; g is monotone on
    // [0, lo] and at most one root of g lies in [lo, hi], so either end is safe.
    let (_, hi, _) = newton_bracket(rate, 0.0, u, d0.signum(), 4.0 * f64::EPSILON * u, 0.5 * u);
    hi
}

/// The certificate from the derivatives `g` at `s = 0`, the magnitude sums `m` of their terms
/// (rounding scale) and the bounds `m2`, `m3` on `|g''|`, `|g'''|` over `[0, h_max]`.
#[inline]
pub(super) fn certify_from(
    g: [f64; 3],
    m: [f64; 3],
    m2: f64,
    m3: f64,
    h_max: f64,
    floor: f64,
) -> Certificate {
    let e = [ROUND * m[0], ROUND * m[1], ROUND * m[2]];
    let mut best: f64 = 0.0;
    if g[0].abs() > e[0] {
        let s = g[0].signum();
        best = concave_root(s * g[0] - e[0], s * g[1] - e[1], m2);
    }
    if g[1].abs() > e[1] {
        let s = g[1].signum();
        let (p0, p1) = (s * g[0] - e[0], s * g[1] - e[1]);
        let mono = concave_root(p1, s * g[2] - e[2], m3);
        best = best.max(mono);
        if p0 <= 0.0 && m2 > 0.0 {
            // Past the monotone stretch: `s g` is bounded below by `p0 + p1 u - m2 u^2 / 2`,
            // positive between its roots `ua < ub`; with `g` monotone on `[0, ua]`, at most
            // one root lies in `[0, ub]` (and it lies in `[0, ua]`).
            let disc = p1 * p1 + 2.0 * m2 * p0;
            if disc > 0.0 {
                let sq = disc.sqrt();
                let (ua, ub) = (-2.0 * p0 / (p1 + sq), (p1 + sq) / m2);
                if mono >= ua {
                    best = best.max(ub);
                }
            }
        }
    }
    if best >= floor.min(h_max) {
        return Certificate::AtMostOne(best.min(h_max));
    }
    if g[2].abs() > e[2] && m3 > 0.0 {
        let u2 = (g[2].abs() - e[2]) / m3;
        return Certificate::Turning(u2.min(h_max));
    }
    if m3 == 0.0 {
        // An affine guard: at most one root on any interval.
        return Certificate::AtMostOne(h_max);
    }
    Certificate::None
}

/// `exp(z)`, without the real exponential when `z` is purely imaginary.
#[inline]
pub(crate) fn cexp(z: Complex64) -> Complex64 {
    if z.re == 0.0 {
        let (s, c) = z.im.sin_cos();
        Complex64::new(c, s)
    } else {
        z.exp()
    }
}
