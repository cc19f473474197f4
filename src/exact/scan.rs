//! The certified linear-guard scan of a mode in modal form ([`CertifiedMode`]): the step is cut
//! where every watched guard is certified to hold at most one root (see [`certificate`] for the
//! bounds, [`input_cert`] for a road profile's share), on a ladder of step lengths whose
//! rotations are precomputed, with the modal coordinates refreshed from their closed form
//! every [`REFRESH`] steps.

use crate::numeric::Complex64;
use crate::numeric::{Probe, halley_bracket, newton_bracket};

pub(crate) mod certificate;
pub(crate) mod input_cert;

pub(crate) use certificate::*;
pub(crate) use input_cert::*;

/// At most this many forcing terms for the certified scan (more: the generic scan).
pub const MAX_CERTIFIED_TERMS: usize = 4;

/// Ladder of step lengths of the certified scan: `h_nominal * sqrt(2)^(k - 6)`, from an eighth
/// of the paper's scan step to sixty-four times it. A certified stretch is cut to the longest
/// rung that fits (so that every step reuses precomputed rotations); a stretch shorter than
/// the lowest rung is taken as it is.
pub const LADDER: usize = 19;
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
pub(crate) struct CertifiedGuard<const N: usize> {
    pub id: usize,
    pub cv: [Complex64; N],
    pub cc: [Complex64; MAX_CERTIFIED_TERMS],
    pub d: f64,
    pub e: f64,
}

/// Everything the certified scan needs of one mode in modal form with at most
/// [`MAX_CERTIFIED_TERMS`] harmonic or exponential forcing terms (no powers of t).
#[derive(Debug, Clone)]
pub(crate) struct CertifiedMode<const N: usize> {
    pub(crate) lambda: [Complex64; N],
    /// 2 for the first of a conjugate pair, 0 for its partner, 1 for a real eigenvalue.
    pub(crate) mult: [f64; N],
    pub(crate) v_re: nalgebra::SMatrix<f64, N, N>,
    pub(crate) v_im: nalgebra::SMatrix<f64, N, N>,
    pub(crate) vinv: nalgebra::SMatrix<Complex64, N, N>,
    /// `V^-1` split into real and imaginary parts: the modal coordinates of a real vector
    /// from two real products.
    pub(crate) vinv_re: nalgebra::SMatrix<f64, N, N>,
    pub(crate) vinv_im: nalgebra::SMatrix<f64, N, N>,
    /// `(T, T^-1)` when the model gave coordinates `x = T y` for the mode: `v_re`, `v_im`,
    /// `vinv` and the particular solution `c_re`, `c_im` are then in `y` (see
    /// [`ModalY`](crate::exact::modal::ModalY)), and a state is `T` times their sum.
    pub(crate) coords: Option<(nalgebra::SMatrix<f64, N, N>, nalgebra::SMatrix<f64, N, N>)>,
    pub(crate) n_terms: usize,
    pub(crate) mu: [Complex64; MAX_CERTIFIED_TERMS],
    /// Particular solution `Re(c_j e^{mu_j t})`, split.
    pub(crate) c_re: [crate::model::State<N>; MAX_CERTIFIED_TERMS],
    pub(crate) c_im: [crate::model::State<N>; MAX_CERTIFIED_TERMS],
    pub(crate) w_hom: [[f64; 4]; N],
    pub(crate) w_forced: [[f64; 4]; MAX_CERTIFIED_TERMS],
    pub(crate) guards: Vec<CertifiedGuard<N>>,
    /// Rungs: (length, exp(lambda h), exp(mu h)).
    pub(crate) ladder: [(f64, [Complex64; N], [Complex64; MAX_CERTIFIED_TERMS]); LADDER],
    /// Top rung (the `H` of the derivative bounds).
    pub(crate) h_max: f64,
    /// Stretches certified shorter than this try level 2.
    pub(crate) floor: f64,
    /// Largest `|lambda_k|`, `|mu_j|`: the scale of a shift's exponent (see [`Shift`]).
    pub(crate) rho_max: f64,
}

/// `exp(rho s)` of every term of a mode (eigenvalues, then forcing exponents) at one offset
/// `s` of a step. A probe at a nearby offset `s + d` (a root finder's next iterate) multiplies
/// these by `exp(rho d)` from a short Taylor series instead of evaluating fresh exponentials:
/// for `|rho d| <= 2e-3` the series' remainder is below `2^-60` relative, under the rounding
/// of the fresh evaluation itself.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shift<const N: usize> {
    s: f64,
    hom: [Complex64; N],
    forced: [Complex64; MAX_CERTIFIED_TERMS],
}

/// Largest `|rho d|` of a Taylor shift; beyond it a shift is evaluated afresh (where the
/// series would need more than six terms and cost as much as the exponentials).
const TAYLOR_RADIUS: f64 = 2e-3;

impl<const N: usize> Shift<N> {
    /// A shift at no offset (`s` is NaN): the first move of it evaluates afresh.
    pub(crate) fn unset() -> Self {
        Shift {
            s: f64::NAN,
            hom: [Complex64::new(1.0, 0.0); N],
            forced: [Complex64::new(1.0, 0.0); MAX_CERTIFIED_TERMS],
        }
    }
}

/// `1 / k` for the Taylor series.
const INV: [f64; 6] = [1.0, 1.0, 0.5, 1.0 / 3.0, 0.25, 0.2];

/// Terms of the Taylor series of `exp(z)` (degree + 1) that bring its remainder
/// `|z|^n / n! e^|z|` below `2^-60 exp(-|z|)` for `|z| <= r <= TAYLOR_RADIUS`.
#[inline]
fn taylor_terms(r: f64) -> usize {
    if r <= 1e-9 {
        2
    } else if r <= 1e-6 {
        3
    } else if r <= 1e-4 {
        5
    } else {
        6
    }
}

/// `exp(z)` by Horner's rule on the first `n` (2 to 6) terms of its Taylor series.
#[inline]
fn exp_taylor(z: Complex64, n: usize) -> Complex64 {
    let one = Complex64::new(1.0, 0.0);
    let mut acc = one;
    for inv in INV[1..n].iter().rev() {
        acc = one + z * acc * *inv;
    }
    acc
}

/// Bound weights `|rho|^k max(1, exp(Re rho H))`, `k = 0..4`.
pub(crate) fn weights(rho: Complex64, h: f64) -> [f64; 4] {
    let r = abs(rho);
    let g = (rho.re * h).exp().max(1.0);
    [g, r * g, r * r * g, r * r * r * g]
}

/// Modal coordinates and forcing phases at a point of a certified step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CertifiedPoint<const N: usize> {
    /// `V^-1 (x - x_p(t))`.
    pub(crate) z: nalgebra::SVector<Complex64, N>,
    /// `exp(mu_j t)`.
    pub(crate) ph: [Complex64; MAX_CERTIFIED_TERMS],
}

impl<const N: usize> CertifiedPoint<N> {
    pub(crate) fn zero() -> Self {
        CertifiedPoint {
            z: nalgebra::SVector::<Complex64, N>::zeros(),
            ph: [Complex64::new(0.0, 0.0); MAX_CERTIFIED_TERMS],
        }
    }
}

impl<const N: usize> CertifiedMode<N> {
    /// Rung `k`'s length: `h_nominal * sqrt(2)^(k - 6)`, from `h_nominal / 8`.
    pub(crate) fn rung(h_nominal: f64, k: usize) -> f64 {
        h_nominal * std::f64::consts::SQRT_2.powi(k as i32 - LADDER_BELOW)
    }

    /// The point `dt` after the restart point `p_r`, at absolute time `t`, from the closed
    /// form: `z = z_r exp(lambda dt)`, `ph = exp(mu t)`.
    pub(crate) fn refreshed(&self, p_r: &CertifiedPoint<N>, dt: f64, t: f64) -> CertifiedPoint<N> {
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

    /// The terms `(a, rho, w)` of guard `g`'s scalar sum over a step from point `p`:
    /// one per eigenvalue (conjugate partners folded) and one per forcing term.
    #[inline]
    fn terms_of<'a>(
        &'a self,
        g: &'a CertifiedGuard<N>,
        p: &'a CertifiedPoint<N>,
    ) -> impl Iterator<Item = (Complex64, Complex64, [f64; 4])> + 'a {
        (0..N)
            .filter(|&k| self.mult[k] != 0.0)
            .map(move |k| (g.cv[k] * p.z[k], self.lambda[k], self.w_hom[k]))
            .chain(
                (0..self.n_terms).map(move |j| (g.cc[j] * p.ph[j], self.mu[j], self.w_forced[j])),
            )
    }

    /// The scalar guard sum of `guard` over a step starting at `(t, p)`.
    pub(crate) fn guard_sum(
        &self,
        guard: &CertifiedGuard<N>,
        t: f64,
        p: &CertifiedPoint<N>,
    ) -> ExpSum<N> {
        let n_hom = self.mult.iter().filter(|&&m| m != 0.0).count();
        let mut s = ExpSum {
            hom: [ExpTerm::default(); N],
            n_hom,
            forced: [ExpTerm::default(); MAX_CERTIFIED_TERMS],
            n_forced: self.n_terms,
            b0: guard.d + guard.e * t,
            b1: guard.e,
        };
        for (i, (a, rho, w)) in self.terms_of(guard, p).enumerate() {
            if i < n_hom {
                s.hom[i] = ExpTerm::new(a, rho, w);
            } else {
                s.forced[i - n_hom] = ExpTerm::new(a, rho, w);
            }
        }
        s
    }

    /// The point at `(t, x)`.
    pub(crate) fn point(&self, t: f64, x: &crate::model::State<N>) -> CertifiedPoint<N> {
        match &self.coords {
            Some((_, t_inv)) => self.point_y(t, &(t_inv * x)),
            None => self.point_y(t, x),
        }
    }

    /// The modal coordinates of a vector of the state's space, `V^-1 b`.
    pub(crate) fn modal_of(&self, b: &crate::model::State<N>) -> nalgebra::SVector<Complex64, N> {
        match &self.coords {
            Some((_, t_inv)) => self.vinv * (t_inv * b).map(|v| Complex64::new(v, 0.0)),
            None => self.vinv * b.map(|v| Complex64::new(v, 0.0)),
        }
    }

    /// The coordinates `(T, T^-1)` the points are kept in, if the model gave them.
    pub(crate) fn coordinates(
        &self,
    ) -> Option<&(nalgebra::SMatrix<f64, N, N>, nalgebra::SMatrix<f64, N, N>)> {
        self.coords.as_ref()
    }

    /// The point at `(t, y)`, `y` in the points' coordinates (the state itself when the model
    /// gave none).
    pub(crate) fn point_y(&self, t: f64, x: &crate::model::State<N>) -> CertifiedPoint<N> {
        let mut ph = [Complex64::new(0.0, 0.0); MAX_CERTIFIED_TERMS];
        let mut xp = crate::model::State::<N>::zeros();
        for (j, e) in ph.iter_mut().enumerate().take(self.n_terms) {
            *e = cexp(self.mu[j] * t);
            xp += self.c_re[j] * e.re - self.c_im[j] * e.im;
        }
        let r = x - xp;
        let (z_re, z_im) = (self.vinv_re * r, self.vinv_im * r);
        let z = nalgebra::SVector::<Complex64, N>::from_fn(|k, _| Complex64::new(z_re[k], z_im[k]));
        CertifiedPoint { z, ph }
    }

    /// `T (Re Σ_j c_j e_j + Re(V w))` (no `T` without coordinates): a state (or its time
    /// derivative) from the forcing terms' factors `e_j` (their phases, times whatever the
    /// caller applies) and the modal factors `w_k` (conjugate multiplicity included).
    #[inline]
    fn combine(
        &self,
        e: impl Fn(usize) -> Complex64,
        w: impl Fn(usize) -> Complex64,
    ) -> crate::model::State<N> {
        let y = self.combine_y(e, w);
        match &self.coords {
            Some((t, _)) => t * y,
            None => y,
        }
    }

    /// [`combine`](Self::combine) in the points' coordinates (without `T`).
    #[inline]
    fn combine_y(
        &self,
        e: impl Fn(usize) -> Complex64,
        w: impl Fn(usize) -> Complex64,
    ) -> crate::model::State<N> {
        let mut x = crate::model::State::<N>::zeros();
        for j in 0..self.n_terms {
            let e = e(j);
            x += self.c_re[j] * e.re - self.c_im[j] * e.im;
        }
        let w = nalgebra::SVector::<Complex64, N>::from_fn(|k, _| w(k));
        x + self.v_re * w.map(|c| c.re) - self.v_im * w.map(|c| c.im)
    }

    /// The state at a point.
    #[inline]
    pub(crate) fn state(&self, p: &CertifiedPoint<N>) -> crate::model::State<N> {
        self.combine(|j| p.ph[j], |k| p.z[k] * self.mult[k])
    }

    /// The state at a point in the points' coordinates (`T^-1 x`, formed without `T^-1`; the
    /// state itself when the model gave no coordinates).
    pub(crate) fn state_y(&self, p: &CertifiedPoint<N>) -> crate::model::State<N> {
        self.combine_y(|j| p.ph[j], |k| p.z[k] * self.mult[k])
    }

    /// The time derivative of the state at a point.
    pub(crate) fn derivative(&self, p: &CertifiedPoint<N>) -> crate::model::State<N> {
        self.combine(
            |j| p.ph[j] * self.mu[j],
            |k| p.z[k] * self.lambda[k] * self.mult[k],
        )
    }

    /// The point `s` after `p`, from the closed form.
    #[inline]
    pub(crate) fn advance(&self, p: &CertifiedPoint<N>, s: f64) -> CertifiedPoint<N> {
        self.shifted(p, &self.shift(s))
    }

    /// The point one rung `k` after `p` (precomputed rotations).
    #[inline]
    pub(crate) fn advance_rung(&self, p: &CertifiedPoint<N>, k: usize) -> CertifiedPoint<N> {
        let (_, rl, rm) = &self.ladder[k];
        self.rotated(p, rl, rm)
    }

    /// `p` with its modal coordinates and forcing phases multiplied by `hom` and `forced`.
    #[inline]
    fn rotated(
        &self,
        p: &CertifiedPoint<N>,
        hom: &[Complex64; N],
        forced: &[Complex64; MAX_CERTIFIED_TERMS],
    ) -> CertifiedPoint<N> {
        let mut q = *p;
        for (z, r) in q.z.iter_mut().zip(hom) {
            *z *= r;
        }
        for (e, r) in q.ph.iter_mut().zip(forced).take(self.n_terms) {
            *e *= r;
        }
        q
    }

    /// The exponentials of every term at offset `s`, evaluated afresh.
    pub(crate) fn shift(&self, s: f64) -> Shift<N> {
        let mut sh = Shift::unset();
        self.shift_to(&mut sh, s);
        sh
    }

    /// `sh` made the exponentials at offset `s`, evaluated afresh (in place: a shift is larger
    /// than the moves the compiler inlines, and a root finder's probes are cheap enough for a
    /// copy per probe to show).
    pub(crate) fn shift_to(&self, sh: &mut Shift<N>, s: f64) {
        sh.s = s;
        for k in 0..N {
            sh.hom[k] = if self.mult[k] != 0.0 {
                cexp(self.lambda[k] * s)
            } else {
                Complex64::new(1.0, 0.0)
            };
        }
        for j in 0..MAX_CERTIFIED_TERMS {
            sh.forced[j] = if j < self.n_terms {
                cexp(self.mu[j] * s)
            } else {
                Complex64::new(1.0, 0.0)
            };
        }
    }

    /// `sh` moved to offset `s`: multiplied by the short Taylor series of `exp(rho (s -
    /// sh.s))` when `s` is near it (see [`Shift`]), else evaluated afresh (also when `sh` is
    /// [`Shift::unset`]).
    pub(crate) fn shift_near_to(&self, sh: &mut Shift<N>, s: f64) {
        let d = s - sh.s;
        let r = self.rho_max * d.abs();
        if r.is_nan() || r > TAYLOR_RADIUS {
            return self.shift_to(sh, s);
        }
        if d == 0.0 {
            return;
        }
        let n = taylor_terms(r);
        sh.s = s;
        for k in 0..N {
            if self.mult[k] != 0.0 {
                sh.hom[k] *= exp_taylor(self.lambda[k] * d, n);
            }
        }
        for j in 0..self.n_terms {
            sh.forced[j] *= exp_taylor(self.mu[j] * d, n);
        }
    }

    /// The exponentials at offset `s` from those at `a.s` rotated by those of a spacing
    /// `d.s` (`s - a.s` is `d.s` up to rounding): `a d exp(rho (s - a.s - d.s))`, the last
    /// factor a short Taylor series (see [`Shift`]), or all afresh when the spacing is off.
    pub(crate) fn rotate_on(&self, a: &Shift<N>, d: &Shift<N>, s: f64) -> Shift<N> {
        let delta = (s - a.s) - d.s;
        let r = self.rho_max * delta.abs();
        if r.is_nan() || r > TAYLOR_RADIUS {
            return self.shift(s);
        }
        let n = taylor_terms(r);
        let mut sh = *a;
        sh.s = s;
        for k in 0..N {
            if self.mult[k] != 0.0 {
                sh.hom[k] *= d.hom[k] * exp_taylor(self.lambda[k] * delta, n);
            }
        }
        for j in 0..self.n_terms {
            sh.forced[j] *= d.forced[j] * exp_taylor(self.mu[j] * delta, n);
        }
        sh
    }

    /// The point at a shift's offset from `p`.
    #[inline]
    pub(crate) fn shifted(&self, p: &CertifiedPoint<N>, sh: &Shift<N>) -> CertifiedPoint<N> {
        self.rotated(p, &sh.hom, &sh.forced)
    }

    /// Guard `g`'s value, first and second derivatives, a bound on the third derivative and
    /// the rounding level at a shift's offset of a step from `(t, p)`.
    #[inline]
    fn guard_shifted(
        &self,
        g: &CertifiedGuard<N>,
        t: f64,
        p: &CertifiedPoint<N>,
        sh: &Shift<N>,
    ) -> Probe {
        // (Products formed as (c p) e, the association of the scan's own terms, so that the
        // value's rounding is that of `guard_at` at the shift's offset.)
        let lin = (g.d + g.e * t) + g.e * sh.s;
        let (mut v, mut d, mut d2, mut mag) = (lin, g.e, 0.0, 0.0);
        let mut term = |ae: Complex64, rho: Complex64| {
            let ae1 = ae * rho;
            v += ae.re;
            d += ae1.re;
            d2 += (ae1 * rho).re;
            mag += abs(ae);
        };
        for k in 0..N {
            if self.mult[k] != 0.0 {
                term(g.cv[k] * p.z[k] * sh.hom[k], self.lambda[k]);
            }
        }
        for j in 0..self.n_terms {
            term(g.cc[j] * p.ph[j] * sh.forced[j], self.mu[j]);
        }
        Probe {
            v,
            d,
            d2,
            d3_max: self.rho_max.powi(3) * mag,
            noise: 4.0 * f64::EPSILON * (mag + lin.abs()),
        }
    }

    /// Refine a crossing of guard `id` in `(lo, hi]` of a step from `(t, p)` (`pre`: its sign
    /// at `lo`) by safeguarded Halley iteration on the closed form from `start`, each probe
    /// shifted from the one before (fresh exponentials only for a probe beyond the Taylor
    /// radius of the one before). Returns the final bracket, which may be predicted rather
    /// than probed (see [`halley_bracket`]: the caller settles it on the system's guard), and
    /// the probes spent, and leaves the exponentials of the last probe in `near` (moved from
    /// where it was); `None` if `id` is not a watched guard of this mode.
    pub(crate) fn refine(
        &self,
        id: usize,
        t: f64,
        p: &CertifiedPoint<N>,
        (lo, hi, pre): (f64, f64, f64),
        (tol, start): (f64, f64),
        near: &mut Shift<N>,
    ) -> Option<(f64, f64, usize)> {
        let g = self.guards.iter().find(|g| g.id == id)?;
        Some(halley_bracket(
            |s| {
                self.shift_near_to(near, s);
                self.guard_shifted(g, t, p, near)
            },
            lo,
            hi,
            pre,
            tol,
            start,
        ))
    }

    /// The state at a shift's offset from `p` (what `state(&shifted(p, sh))` gives, without
    /// forming the point).
    #[inline]
    pub(crate) fn state_shifted(
        &self,
        p: &CertifiedPoint<N>,
        sh: &Shift<N>,
    ) -> crate::model::State<N> {
        self.combine(
            |j| p.ph[j] * sh.forced[j],
            |k| p.z[k] * sh.hom[k] * self.mult[k],
        )
    }

    /// The guard `id`'s value and rate at offset `s` of a step starting at `(t, p)`, if it is
    /// one of this mode's watched guards.
    pub(crate) fn guard_at(
        &self,
        id: usize,
        t: f64,
        p: &CertifiedPoint<N>,
        s: f64,
    ) -> Option<(f64, f64, f64)> {
        let g = self.guards.iter().find(|g| g.id == id)?;
        let terms = self.terms_of(g, p).map(|(a, rho, _)| (a, rho));
        Some(value_at(terms, g.d + g.e * t, g.e, s))
    }

    /// The certified stretch of guard `g` from `(t, p)`, at most `h_max` (0: none); the
    /// exponential sum itself is built only for the rare turning-point cut.
    #[inline]
    fn certify_guard(
        &self,
        g: &CertifiedGuard<N>,
        t: f64,
        p: &CertifiedPoint<N>,
        h_max: f64,
    ) -> f64 {
        let (d, m, m2, m3) = start_data(self.terms_of(g, p), g.d + g.e * t, g.e);
        match certify_from(d, m, m2, m3, h_max, self.floor) {
            Certificate::AtMostOne(u) => u,
            Certificate::Turning(u) => self.guard_sum(g, t, p).turning_point(u),
            Certificate::None => 0.0,
        }
    }

    /// The certified length of the next step from `(t, p)` over all watched guards, at most
    /// `h_max`: `(length, certified)`.
    pub(crate) fn certified_length(&self, t: f64, p: &CertifiedPoint<N>) -> (f64, bool) {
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

/// The certificate for the steps of a mode in modal form whose forcing has a
/// piecewise-polynomial part (a road profile), on the closed-form steps of that mode.
///
/// Between knots the forcing's piecewise part is a cubic `sum_j G_j s^j` in the offset from a
/// step's start, and so is a guard's road term `sum_j q_j s^j`. In modal coordinates
/// (`gamma_j = V^-1 G_j`) each coordinate obeys `w' = lambda w + sum_j gamma_j s^j`, so its
/// derivatives at `s = 0` follow by recurrence (`w^(n+1)(0) = lambda w^(n)(0) + n! gamma_n`);
/// over `[0, H]`, `w''` obeys `w''' = lambda w'' + beta''` (`beta = sum_j gamma_j s^j`), so
/// `w'' = e^{lambda s} w''(0) + int_0^s e^{lambda (s - r)} beta''(r) dr` gives
#[cfg(test)]
mod tests {
    use super::*;

    fn sum(hom: &[(Complex64, Complex64)], b0: f64, b1: f64, h: f64) -> ExpSum<4> {
        let mut s = ExpSum::<4> {
            hom: [ExpTerm::default(); 4],
            n_hom: hom.len(),
            forced: [ExpTerm::default(); MAX_CERTIFIED_TERMS],
            n_forced: 0,
            b0,
            b1,
        };
        for (i, &(a, rho)) in hom.iter().enumerate() {
            let r = abs(rho);
            let grow = (rho.re * h).exp().max(1.0);
            s.hom[i] = ExpTerm::new(a, rho, [grow, r * grow, r * r * grow, r * r * r * grow]);
        }
        s
    }

    /// The Taylor shift of the exponentials against `exp` itself, over the whole range of
    /// `|z|` it is used for and every branch of the term count: within two ulps.
    #[test]
    fn taylor_shifts_match_the_exponential() {
        let mut worst: f64 = 0.0;
        for i in 0..4000 {
            let r = TAYLOR_RADIUS * (1e-12f64).powf(i as f64 / 4000.0);
            let th = 0.37 + 2.3 * i as f64;
            let z = Complex64::new(r * th.cos(), r * th.sin());
            let e = z.exp();
            let t = exp_taylor(z, taylor_terms(z.norm()));
            worst = worst.max((t - e).norm() / e.norm());
        }
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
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

    /// A reproducible generator of uniform numbers in `[-1, 1)` (a linear congruential one).
    fn lcg(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// Three random damped oscillations `(a, rho)`: `|Re rho| <= 2`, `|Im rho| <= 30`.
    fn random_terms(rnd: &mut impl FnMut() -> f64) -> Vec<(Complex64, Complex64)> {
        (0..3)
            .map(|_| {
                (
                    Complex64::new(rnd(), rnd()),
                    Complex64::new(-2.0 * rnd().abs(), 30.0 * rnd()),
                )
            })
            .collect()
    }

    /// The certified stretch of `s` from 0 (at most `h`; a turning point cuts it), if any.
    fn certified_len(s: &ExpSum<4>, h: f64) -> Option<f64> {
        match s.certify(h, 1e-3) {
            Certificate::AtMostOne(u) => Some(u),
            Certificate::Turning(u) => Some(s.turning_point(u)),
            Certificate::None => None,
        }
    }

    /// On random sums (damped oscillations plus a drift), every certified stretch holds at
    /// most one sign change of g by an independent dense count, and every level-0 certificate
    /// (g's sign kept at the far end) none.
    #[test]
    fn certified_stretches_hold_at_most_one_root() {
        let mut rnd = lcg(0x1234_5678);
        let mut certified = 0;
        for _ in 0..400 {
            let terms = random_terms(&mut rnd);
            let h = 0.5;
            let s = sum(&terms, 0.3 * rnd(), rnd(), h);
            let Some(len) = certified_len(&s, h) else {
                continue;
            };
            certified += 1;
            let n = changes(|x| s.eval(x).0, len);
            assert!(n <= 1, "{n} roots in a certified stretch of {len}");
        }
        assert!(certified > 350, "{certified}");
    }

    /// Starts on a root (the guard just crossed, as after every switch): the certificate may
    /// reach past the guard's first extremum (`s g` bounded below by its Taylor parabola
    /// between the parabola's roots), and every such stretch still holds at most one sign
    /// change of g by an independent dense count: the one at the start.
    #[test]
    fn stretches_from_a_root_reach_past_the_extremum_and_hold_one_root() {
        let mut rnd = lcg(0x9e37_79b9);
        let (mut certified, mut past_extremum) = (0, 0);
        for i in 0..200 {
            let terms = random_terms(&mut rnd);
            let h = 0.5;
            // g(0) = 0 up to rounding, then a few ulps either side of it.
            let b0 = -terms.iter().map(|t| t.0.re).sum::<f64>();
            let b0 = b0 + (i % 5) as f64 * 2.0 * f64::EPSILON * (rnd() - 0.5);
            let s = sum(&terms, b0, 0.2 * rnd(), h);
            let Some(len) = certified_len(&s, h) else {
                continue;
            };
            certified += 1;
            let n = changes(|x| s.eval(x).0, len);
            assert!(
                n <= 1,
                "{n} roots in a certified stretch of {len} from a root"
            );
            if changes(|x| s.eval(x).1, len) > 0 {
                past_extremum += 1;
            }
        }
        assert!(certified > 175, "{certified}");
        assert!(past_extremum > 50, "{past_extremum} of {certified}");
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
        let a = -Complex64::new(0.0, -w * s0).exp();
        let at = |t: f64| {
            sum(
                &[(a * Complex64::new(0.0, w * t).exp(), Complex64::new(0.0, w))],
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
}
