//! The certified linear-guard scan.
//!
//! Over a step of a piecewise-linear system in modal form, a linear guard
//! `g = c · x(t0 + s) + d + e (t0 + s)` is a scalar exponential sum in the offset `s`:
//!
//! `g(s) = Re Σ_i a_i exp(rho_i s) + b0 + b1 s`,
//!
//! with one term per (non-conjugate) eigenvalue of the mode and one per harmonic or
//! exponential forcing term. Its derivatives at `s = 0` cost a few complex products, and
//! `M_k = Σ |a_i| |rho_i|^k max(1, exp(Re rho_i H))` bounds `|g^(k)|` over `[0, H]`. Taylor's
//! theorem with that bound gives the certificate ([`ExpSum::certify`]):
//!
//! - *level 0*: `sigma g(u) >= sigma g0 + sigma g1 u - M2 u^2 / 2 > 0` up to the first positive
//!   root of the right side: no root of `g` there;
//! - *level 1*: the same for `g'` with `M3`: `g` is strictly monotone there, so it has at most
//!   one root, and the signs at the two ends of the step decide whether it crosses;
//! - *level 2*: near a tangency (`g` and `g'` both small), `g''` keeps its sign over
//!   `[0, |g''(0)| / M3)`, so `g'` has at most one root there; the step is cut at that turning
//!   point (found by safeguarded Newton on `g'`) and each part is monotone.
//!
//! Each value at `s = 0` is taken `16 eps Σ |terms|` closer to zero than computed, to cover its
//! rounding. The step the driver receives is therefore one in which every watched guard has
//! at most one root: the end-point sign test is complete, and a pair of crossings, however
//! close, is never stepped over (it is split by the turning point between them).

use nalgebra::Complex;

type C = Complex<f64>;

/// At most this many forcing terms for the certified scan (more: the generic scan).
pub const MAX_FAST_TERMS: usize = 4;

/// Relative rounding allowance of a value at `s = 0`, times the sum of the magnitudes of its
/// terms.
const ROUND: f64 = 16.0 * f64::EPSILON;

/// Inflation of the derivative bounds for their own rounding.
const BOUND_SLACK: f64 = 1.0 + 1e-12;

/// One term `Re(a exp(rho s))`, with `m = |a|` and `w[k] = |rho|^k max(1, exp(Re rho H))`
/// for the bounds.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Term {
    pub a: C,
    pub m: f64,
    pub rho: C,
    pub w: [f64; 4],
}

impl Term {
    #[inline]
    fn new(a: C, rho: C, w: [f64; 4]) -> Self {
        Term {
            a,
            m: abs(a),
            rho,
            w,
        }
    }
}

/// `Re Σ a_i exp(rho_i s) + b0 + b1 s` over a step; terms stored inline (`N` homogeneous plus
/// at most [`MAX_FAST_TERMS`] forced).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ExpSum<const N: usize> {
    pub hom: [Term; N],
    pub n_hom: usize,
    pub forced: [Term; MAX_FAST_TERMS],
    pub n_forced: usize,
    pub b0: f64,
    pub b1: f64,
}

/// What [`ExpSum::certify`] proves over `[0, length]`.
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
fn concave_root(p0: f64, p1: f64, m: f64) -> f64 {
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
fn abs(z: C) -> f64 {
    (z.re * z.re + z.im * z.im).sqrt()
}

impl<const N: usize> ExpSum<N> {
    fn terms(&self) -> impl Iterator<Item = &Term> {
        self.hom[..self.n_hom]
            .iter()
            .chain(&self.forced[..self.n_forced])
    }

    /// `g, g', g''` at `s = 0`, and the sums of magnitudes of their terms (rounding scale).
    #[inline]
    pub fn at_start(&self) -> ([f64; 3], [f64; 3]) {
        let mut g = [self.b0, self.b1, 0.0];
        let mut m = [self.b0.abs(), self.b1.abs(), 0.0];
        for t in self.terms() {
            let a1 = t.a * t.rho;
            let a2 = a1 * t.rho;
            g[0] += t.a.re;
            g[1] += a1.re;
            g[2] += a2.re;
            m[0] += t.m;
            m[1] += t.m * t.w[1];
            m[2] += t.m * t.w[2];
        }
        (g, m)
    }

    /// Bounds on `|g''|` and `|g'''|` over `[0, H]`.
    #[cfg(test)]
    fn bounds(&self) -> (f64, f64) {
        let (mut m2, mut m3) = (0.0, 0.0);
        for t in self.terms() {
            m2 += t.m * t.w[2];
            m3 += t.m * t.w[3];
        }
        (m2 * BOUND_SLACK, m3 * BOUND_SLACK)
    }

    /// The longest stretch from `s = 0` (at most `h_max`, the `H` of the bounds) over which
    /// `g` provably has at most one root; `floor` is the length below which level 2 is tried.
    /// (The scan itself goes through [`FastMode::certified_length`], term by term.)
    #[cfg(test)]
    pub fn certify(&self, h_max: f64, floor: f64) -> Certificate {
        let (g, m) = self.at_start();
        let (m2, m3) = self.bounds();
        certify_from(g, m, m2, m3, h_max, floor)
    }

    /// `g` and `g'` at offset `s`, and the rounding level of `g` there (`4 eps Σ |terms|`).
    #[cfg(test)]
    pub fn eval(&self, s: f64) -> (f64, f64, f64) {
        let (mut v, mut d) = (self.b0 + self.b1 * s, self.b1);
        let mut mag = (self.b0 + self.b1 * s).abs();
        for t in self.terms() {
            let ae = t.a * cexp(t.rho * s);
            v += ae.re;
            d += (ae * t.rho).re;
            mag += abs(ae);
        }
        (v, d, 4.0 * f64::EPSILON * mag)
    }

    /// `g'` and `g''` at offset `s`.
    #[inline]
    fn eval_rate(&self, s: f64) -> (f64, f64) {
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
        let (du, _) = self.eval_rate(u);
        let (_, m) = self.at_start();
        if d0.abs() <= ROUND * m[1] || du == 0.0 || d0.signum() == du.signum() {
            return u;
        }
        let (mut lo, mut hi) = (0.0, u);
        let mut x = 0.5 * u;
        for _ in 0..200 {
            let (d, dd) = self.eval_rate(x);
            if d == 0.0 {
                return x.max(f64::MIN_POSITIVE);
            }
            if d.signum() == d0.signum() {
                lo = x;
            } else {
                hi = x;
            }
            let newton = x - d / dd;
            let next = if newton > lo && newton < hi && dd != 0.0 {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= 4.0 * f64::EPSILON * hi || next == x {
                break;
            }
            x = next;
        }
        // The piece ends on the far side of the turning point's bracket; g is monotone on
        // [0, lo] and at most one root of g lies in [lo, hi], so either end is safe.
        hi
    }
}

/// The certificate from the derivatives `g` at `s = 0`, the magnitude sums `m` of their terms
/// (rounding scale) and the bounds `m2`, `m3` on `|g''|`, `|g'''|` over `[0, h_max]`.
#[inline]
fn certify_from(g: [f64; 3], m: [f64; 3], m2: f64, m3: f64, h_max: f64, floor: f64) -> Certificate {
    let e = [ROUND * m[0], ROUND * m[1], ROUND * m[2]];
    let mut best: f64 = 0.0;
    if g[0].abs() > e[0] {
        let s = g[0].signum();
        best = concave_root(s * g[0] - e[0], s * g[1] - e[1], m2);
    }
    if g[1].abs() > e[1] {
        let s = g[1].signum();
        best = best.max(concave_root(s * g[1] - e[1], s * g[2] - e[2], m3));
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
pub(crate) fn cexp(z: C) -> C {
    if z.re == 0.0 {
        let (s, c) = z.im.sin_cos();
        C::new(c, s)
    } else {
        z.exp()
    }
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

/// Ladder of step lengths of the certified scan: `h_nominal * sqrt(2)^(k - 6)`, from an eighth
/// of the paper's scan step to sixteen times it. A certified stretch is cut to the longest rung
/// that fits (so that every step reuses precomputed rotations); a stretch shorter than the
/// lowest rung is taken as it is.
pub const LADDER: usize = 15;
const LADDER_BELOW: i32 = 6;

/// Certified lengths below this fraction of the floor count as no certificate.
const MIN_CERTIFIED: f64 = 1e-6;

/// Steps between fresh evaluations of the modal coordinates and forcing phases from their
/// closed form (`exp(lambda (t - t_restart))`, `exp(mu t)`); in between they are advanced by
/// the rungs' precomputed rotations.
pub const REFRESH: usize = 8;

/// A guard of a mode, projected on the modal basis: `g = Re Σ cv_k z_k e^{lambda_k s} +
/// Re Σ cc_j p_j e^{mu_j s} + d + e t` (conjugate eigenvalues folded into their partner).
#[derive(Debug, Clone)]
pub(crate) struct FastGuard<const N: usize> {
    pub id: usize,
    pub cv: [C; N],
    pub cc: [C; MAX_FAST_TERMS],
    pub d: f64,
    pub e: f64,
}

/// Everything the certified scan needs of one mode in modal form with at most
/// [`MAX_FAST_TERMS`] harmonic or exponential forcing terms (no powers of t).
#[derive(Debug, Clone)]
pub(crate) struct FastMode<const N: usize> {
    pub(crate) lambda: [C; N],
    /// 2 for the first of a conjugate pair, 0 for its partner, 1 for a real eigenvalue.
    pub(crate) mult: [f64; N],
    pub(crate) v_re: nalgebra::SMatrix<f64, N, N>,
    pub(crate) v_im: nalgebra::SMatrix<f64, N, N>,
    pub(crate) vinv: nalgebra::SMatrix<C, N, N>,
    pub(crate) n_terms: usize,
    pub(crate) mu: [C; MAX_FAST_TERMS],
    /// Particular solution `Re(c_j e^{mu_j t})`, split.
    pub(crate) c_re: [crate::model::State<N>; MAX_FAST_TERMS],
    pub(crate) c_im: [crate::model::State<N>; MAX_FAST_TERMS],
    pub(crate) w_hom: [[f64; 4]; N],
    pub(crate) w_forced: [[f64; 4]; MAX_FAST_TERMS],
    pub(crate) guards: Vec<FastGuard<N>>,
    /// Rungs: (length, exp(lambda h), exp(mu h)).
    pub(crate) ladder: [(f64, [C; N], [C; MAX_FAST_TERMS]); LADDER],
    /// Top rung (the `H` of the derivative bounds).
    pub(crate) h_max: f64,
    /// Stretches certified shorter than this try level 2.
    pub(crate) floor: f64,
}

/// Bound weights `|rho|^k max(1, exp(Re rho H))`, `k = 0..4`.
pub(crate) fn weights(rho: C, h: f64) -> [f64; 4] {
    let r = abs(rho);
    let g = (rho.re * h).exp().max(1.0);
    [g, r * g, r * r * g, r * r * r * g]
}

/// Modal coordinates and forcing phases at a point of a fast step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FastPoint<const N: usize> {
    /// `V^-1 (x - x_p(t))`.
    pub(crate) z: nalgebra::SVector<C, N>,
    /// `exp(mu_j t)`.
    pub(crate) ph: [C; MAX_FAST_TERMS],
}

impl<const N: usize> FastPoint<N> {
    pub(crate) fn zero() -> Self {
        FastPoint {
            z: nalgebra::SVector::<C, N>::zeros(),
            ph: [C::new(0.0, 0.0); MAX_FAST_TERMS],
        }
    }
}

impl<const N: usize> FastMode<N> {
    /// Rung `k`'s length: `h_nominal * sqrt(2)^(k - 6)`, from `h_nominal / 8`.
    pub(crate) fn rung(h_nominal: f64, k: usize) -> f64 {
        h_nominal * std::f64::consts::SQRT_2.powi(k as i32 - LADDER_BELOW)
    }

    /// The point `dt` after the restart point `p_r`, at absolute time `t`, from the closed
    /// form: `z = z_r exp(lambda dt)`, `ph = exp(mu t)`.
    pub(crate) fn refreshed(&self, p_r: &FastPoint<N>, dt: f64, t: f64) -> FastPoint<N> {
        let mut q = *p_r;
        for k in 0..N {
            if self.mult[k] != 0.0 {
                q.z[k] = p_r.z[k] * cexp(self.lambda[k] * dt);
            }
        }
        for j in 0..self.n_terms {
            q.ph[j] = cexp(self.mu[j] * t);
        }
        q
    }

    /// The scalar guard sum of `guard` over a step starting at `(t, p)`.
    #[inline]
    pub(crate) fn guard_sum(&self, guard: &FastGuard<N>, t: f64, p: &FastPoint<N>) -> ExpSum<N> {
        let mut s = ExpSum {
            hom: [Term::default(); N],
            n_hom: 0,
            forced: [Term::default(); MAX_FAST_TERMS],
            n_forced: self.n_terms,
            b0: guard.d + guard.e * t,
            b1: guard.e,
        };
        for k in 0..N {
            if self.mult[k] != 0.0 {
                s.hom[s.n_hom] = Term::new(guard.cv[k] * p.z[k], self.lambda[k], self.w_hom[k]);
                s.n_hom += 1;
            }
        }
        for j in 0..self.n_terms {
            s.forced[j] = Term::new(guard.cc[j] * p.ph[j], self.mu[j], self.w_forced[j]);
        }
        s
    }

    /// The point at `(t, x)`.
    pub(crate) fn point(&self, t: f64, x: &crate::model::State<N>) -> FastPoint<N> {
        let mut ph = [C::new(0.0, 0.0); MAX_FAST_TERMS];
        let mut xp = crate::model::State::<N>::zeros();
        for (j, e) in ph.iter_mut().enumerate().take(self.n_terms) {
            *e = cexp(self.mu[j] * t);
            xp += self.c_re[j] * e.re - self.c_im[j] * e.im;
        }
        let z = self.vinv * (x - xp).map(|v| C::new(v, 0.0));
        FastPoint { z, ph }
    }

    /// The state at a point.
    #[inline]
    pub(crate) fn state(&self, p: &FastPoint<N>) -> crate::model::State<N> {
        let mut x = crate::model::State::<N>::zeros();
        for j in 0..self.n_terms {
            x += self.c_re[j] * p.ph[j].re - self.c_im[j] * p.ph[j].im;
        }
        let w = nalgebra::SVector::<C, N>::from_fn(|k, _| p.z[k] * self.mult[k]);
        x + self.v_re * w.map(|c| c.re) - self.v_im * w.map(|c| c.im)
    }

    /// The time derivative of the state at a point.
    pub(crate) fn derivative(&self, p: &FastPoint<N>) -> crate::model::State<N> {
        let mut x = crate::model::State::<N>::zeros();
        for j in 0..self.n_terms {
            let e = p.ph[j] * self.mu[j];
            x += self.c_re[j] * e.re - self.c_im[j] * e.im;
        }
        let w = nalgebra::SVector::<C, N>::from_fn(|k, _| p.z[k] * self.lambda[k] * self.mult[k]);
        x + self.v_re * w.map(|c| c.re) - self.v_im * w.map(|c| c.im)
    }

    /// The point `s` after `p`, from the closed form.
    #[inline]
    pub(crate) fn advance(&self, p: &FastPoint<N>, s: f64) -> FastPoint<N> {
        let mut q = *p;
        for k in 0..N {
            if self.mult[k] != 0.0 {
                q.z[k] *= cexp(self.lambda[k] * s);
            }
        }
        for j in 0..self.n_terms {
            q.ph[j] *= cexp(self.mu[j] * s);
        }
        q
    }

    /// The point one rung `k` after `p` (precomputed rotations).
    #[inline]
    pub(crate) fn advance_rung(&self, p: &FastPoint<N>, k: usize) -> FastPoint<N> {
        let (_, rl, rm) = &self.ladder[k];
        let mut q = *p;
        for (z, r) in q.z.iter_mut().zip(rl) {
            *z *= r;
        }
        for (e, r) in q.ph.iter_mut().zip(rm).take(self.n_terms) {
            *e *= r;
        }
        q
    }

    /// The guard `id`'s value and rate at offset `s` of a step starting at `(t, p)`, if it is
    /// one of this mode's watched guards.
    pub(crate) fn guard_at(
        &self,
        id: usize,
        t: f64,
        p: &FastPoint<N>,
        s: f64,
    ) -> Option<(f64, f64, f64)> {
        let g = self.guards.iter().find(|g| g.id == id)?;
        let b0 = g.d + g.e * (t + s);
        let (mut v, mut d, mut mag) = (b0, g.e, b0.abs());
        // At s = 0 (the driver's cheap probe of whether a closed form exists) no exponential.
        let grow = |rho: C| {
            if s == 0.0 {
                C::new(1.0, 0.0)
            } else {
                cexp(rho * s)
            }
        };
        for k in 0..N {
            if self.mult[k] != 0.0 {
                let ae = g.cv[k] * p.z[k] * grow(self.lambda[k]);
                v += ae.re;
                d += (ae * self.lambda[k]).re;
                mag += abs(ae);
            }
        }
        for j in 0..self.n_terms {
            let ae = g.cc[j] * p.ph[j] * grow(self.mu[j]);
            v += ae.re;
            d += (ae * self.mu[j]).re;
            mag += abs(ae);
        }
        Some((v, d, 4.0 * f64::EPSILON * mag))
    }

    /// The certificate of guard `g` from `(t, p)`, computed term by term without building the
    /// exponential sum (which is built only for the rare turning-point cut).
    #[inline]
    fn certify_guard(&self, g: &FastGuard<N>, t: f64, p: &FastPoint<N>, h_max: f64) -> f64 {
        let b0 = g.d + g.e * t;
        let mut d = [b0, g.e, 0.0];
        let mut m = [b0.abs(), g.e.abs(), 0.0];
        let (mut m2, mut m3) = (0.0, 0.0);
        let mut add = |a: C, rho: C, w: &[f64; 4]| {
            let a1 = a * rho;
            let a2 = a1 * rho;
            d[0] += a.re;
            d[1] += a1.re;
            d[2] += a2.re;
            let am = abs(a);
            m[0] += am;
            m[1] += am * w[1];
            m[2] += am * w[2];
            m2 += am * w[2];
            m3 += am * w[3];
        };
        for k in 0..N {
            if self.mult[k] != 0.0 {
                add(g.cv[k] * p.z[k], self.lambda[k], &self.w_hom[k]);
            }
        }
        for j in 0..self.n_terms {
            add(g.cc[j] * p.ph[j], self.mu[j], &self.w_forced[j]);
        }
        match certify_from(d, m, m2 * BOUND_SLACK, m3 * BOUND_SLACK, h_max, self.floor) {
            Certificate::AtMostOne(u) => u,
            Certificate::Turning(u) => self.guard_sum(g, t, p).turning_point(u),
            Certificate::None => 0.0,
        }
    }

    /// The certified length of the next step from `(t, p)` over all watched guards, at most
    /// `h_max`: `(length, certified)`.
    pub(crate) fn certified_length(&self, t: f64, p: &FastPoint<N>) -> (f64, bool) {
        let mut len = self.h_max;
        let mut certified = true;
        for g in &self.guards {
            let mut u = self.certify_guard(g, t, p, len);
            if u < MIN_CERTIFIED * self.floor {
                // A near-triple root (g, g' and g'' all within rounding of zero): nothing
                // useful is provable; the step gets the driver's generic scan instead.
                certified = false;
                u = self.floor;
            }
            len = len.min(u);
        }
        (len, certified)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum(hom: &[(C, C)], b0: f64, b1: f64, h: f64) -> ExpSum<4> {
        let mut s = ExpSum::<4> {
            hom: [Term::default(); 4],
            n_hom: hom.len(),
            forced: [Term::default(); MAX_FAST_TERMS],
            n_forced: 0,
            b0,
            b1,
        };
        for (i, &(a, rho)) in hom.iter().enumerate() {
            let r = abs(rho);
            let grow = (rho.re * h).exp().max(1.0);
            s.hom[i] = Term::new(a, rho, [grow, r * grow, r * r * grow, r * r * r * grow]);
        }
        s
    }

    /// Dense sampling (an independent count) of the sign changes and of the sign changes of
    /// the derivative over `[0, u]`.
    fn changes(f: impl Fn(f64) -> f64, u: f64) -> usize {
        let n = 200_000;
        let mut prev = f(0.0);
        let mut count = 0;
        for i in 1..=n {
            let v = f(u * i as f64 / n as f64);
            if v != 0.0 && prev != 0.0 && v.signum() != prev.signum() {
                count += 1;
            }
            if v != 0.0 {
                prev = v;
            }
        }
        count
    }

    /// On random sums (damped oscillations plus a drift), every certified stretch holds at
    /// most one sign change of g by an independent dense count, and every level-0 certificate
    /// (g's sign kept at the far end) none.
    #[test]
    fn certified_stretches_hold_at_most_one_root() {
        let mut seed = 0x1234_5678_u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut certified = 0;
        for _ in 0..400 {
            let terms: Vec<(C, C)> = (0..3)
                .map(|_| {
                    (
                        C::new(rnd(), rnd()),
                        C::new(-2.0 * rnd().abs(), 30.0 * rnd()),
                    )
                })
                .collect();
            let h = 0.5;
            let s = sum(&terms, 0.3 * rnd(), rnd(), h);
            let len = match s.certify(h, 1e-3) {
                Certificate::AtMostOne(u) => u,
                Certificate::Turning(u) => s.turning_point(u),
                Certificate::None => continue,
            };
            certified += 1;
            let n = changes(|x| s.eval(x).0, len);
            assert!(n <= 1, "{n} roots in a certified stretch of {len}");
        }
        assert!(certified > 350, "{certified}");
    }

    /// Two roots 1e-9 apart around a minimum of `g = (1 - eps) - cos(w (s - s0))` (w = 1e4,
    /// the dip 1.25e-11 deep): the pieces cut at the turning point put the two roots in
    /// different pieces, so both are seen by the end-point sign test.
    #[test]
    fn a_near_double_root_is_split_at_the_turning_point() {
        let w: f64 = 1e4;
        let s0 = 2e-4;
        let d = 5e-10;
        let eps = 1.0 - (w * d).cos();
        let (span, h) = (4e-4, 1e-4);
        // Re(a e^{i w s}) with a = -e^{-i w s0} is -cos(w (s - s0)).
        let a = -C::new(0.0, -w * s0).exp();
        let at = |t: f64| {
            sum(
                &[(a * C::new(0.0, w * t).exp(), C::new(0.0, w))],
                1.0 - eps,
                0.0,
                h,
            )
        };
        let mut t = 0.0;
        let mut pieces = Vec::new();
        while t < span && pieces.len() < 10_000 {
            let s = at(t);
            let len = match s.certify(h, 1e-3 * h) {
                Certificate::AtMostOne(u) => u,
                Certificate::Turning(u) => s.turning_point(u),
                Certificate::None => panic!("no certificate at {t}"),
            };
            let len = len.min(span - t);
            pieces.push((t, t + len));
            t += len;
        }
        let g = |x: f64| (1.0 - eps) - (w * (x - s0)).cos();
        let with_root: Vec<_> = pieces
            .iter()
            .filter(|&&(a, b)| g(a).signum() != g(b).signum())
            .collect();
        assert_eq!(with_root.len(), 2, "{with_root:?}");
        assert!(with_root[0].1 <= s0 + 1e-12 && with_root[1].0 >= s0 - 1e-12);
        assert!(pieces.len() < 200, "{}", pieces.len());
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
