//! Piecewise-linear hybrid systems: in every mode `dx/dt = A_m x + f_m(t)`, with forcing
//! `f_m` a finite sum of exponential-polynomial terms and guards linear in the state and time.

use nalgebra::{Complex, SMatrix, SVector};

use std::sync::Arc;

use super::profile::Profile;
use super::{HybridSystem, State};

/// A complex vector of dimension `N`.
pub type CVector<const N: usize> = SVector<Complex<f64>, N>;

/// One forcing term `Re( coeff · t^power · exp(rate · t) )`, with `coeff` a complex vector.
///
/// Constants, polynomials, `sin`/`cos`, growing or decaying exponentials and their products
/// are all of this form:
///
/// ```
/// use jounce::model::{ExpPolyTerm, State};
/// let e3 = State::<4>::new(0.0, 0.0, 1.0, 0.0);
/// let w = 2.0;
/// // w^2 sin(w t) on the third component: the paper's ground-acceleration input
/// let f = ExpPolyTerm::sin(w, e3 * (w * w));
/// assert!((f.eval(0.3)[2] - w * w * (w * 0.3).sin()).abs() < 1e-14);
/// // a decaying ramp t e^{-t}
/// let r = ExpPolyTerm::constant(e3).times_t(1).times_exp(-1.0);
/// assert!((r.eval(2.0)[2] - 2.0 * (-2.0f64).exp()).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpPolyTerm<const N: usize> {
    /// Complex coefficient vector.
    pub coeff: CVector<N>,
    /// Exponential rate (real part: growth, imaginary part: angular frequency \[rad/s\]).
    pub rate: Complex<f64>,
    /// Power of `t`.
    pub power: u32,
}

impl<const N: usize> ExpPolyTerm<N> {
    fn real(v: State<N>) -> CVector<N> {
        v.map(|a| Complex::new(a, 0.0))
    }

    /// The constant vector `v`.
    pub fn constant(v: State<N>) -> Self {
        ExpPolyTerm {
            coeff: Self::real(v),
            rate: Complex::new(0.0, 0.0),
            power: 0,
        }
    }

    /// `v cos(omega t)`.
    pub fn cos(omega: f64, v: State<N>) -> Self {
        ExpPolyTerm {
            coeff: Self::real(v),
            rate: Complex::new(0.0, omega),
            power: 0,
        }
    }

    /// `v sin(omega t)`.
    pub fn sin(omega: f64, v: State<N>) -> Self {
        ExpPolyTerm {
            coeff: v.map(|a| Complex::new(0.0, -a)),
            rate: Complex::new(0.0, omega),
            power: 0,
        }
    }

    /// `v cos(omega t + phase)`.
    pub fn cos_phase(omega: f64, phase: f64, v: State<N>) -> Self {
        let p = Complex::from_polar(1.0, phase);
        ExpPolyTerm {
            coeff: v.map(|a| p * a),
            rate: Complex::new(0.0, omega),
            power: 0,
        }
    }

    /// This term multiplied by `t^p`.
    pub fn times_t(mut self, p: u32) -> Self {
        self.power += p;
        self
    }

    /// This term multiplied by `exp(sigma t)`.
    pub fn times_exp(mut self, sigma: f64) -> Self {
        self.rate += Complex::new(sigma, 0.0);
        self
    }

    /// Value at `t`.
    pub fn eval(&self, t: f64) -> State<N> {
        let s = (self.rate * t).exp() * t.powi(self.power as i32);
        (self.coeff * s).map(|c| c.re)
    }
}

/// One piecewise-polynomial forcing term `coeff · u^(order)(t)`: a constant vector times the
/// `order`-th time derivative of a [`Profile`] in time (a road height under a wheel, or its
/// rate). The profile's knots are breakpoints of the forcing.
#[derive(Debug, Clone, PartialEq)]
pub struct InputTerm<const N: usize> {
    /// The signal, in time.
    pub signal: Arc<Profile>,
    /// Which derivative of the signal.
    pub order: u32,
    /// The vector it multiplies.
    pub coeff: State<N>,
}

/// A forcing `f(t)`: a sum of [`ExpPolyTerm`]s and piecewise-polynomial [`InputTerm`]s
/// (both empty: unforced).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Forcing<const N: usize> {
    /// The exponential-polynomial terms.
    pub terms: Vec<ExpPolyTerm<N>>,
    /// The piecewise-polynomial terms.
    pub input: Vec<InputTerm<N>>,
}

impl<const N: usize> Forcing<N> {
    /// No forcing.
    pub fn none() -> Self {
        Forcing {
            terms: Vec::new(),
            input: Vec::new(),
        }
    }
    /// Add a piecewise-polynomial term `coeff · signal^(order)(t)`.
    pub fn with_input(mut self, signal: Arc<Profile>, order: u32, coeff: State<N>) -> Self {
        self.input.push(InputTerm {
            signal,
            order,
            coeff,
        });
        self
    }
    /// The first knot of a piecewise-polynomial term after `t`: the forcing is smooth on
    /// `(t, knot)`.
    pub fn next_knot(&self, t: f64) -> Option<f64> {
        self.input
            .iter()
            .filter_map(|i| i.signal.next_knot(t))
            .reduce(f64::min)
    }
    /// The piecewise-polynomial part about `t`: `G_j`, j = 0..=3, with
    /// `sum_i coeff_i u_i^(order_i)(t + s) = sum_j G_j s^j` until the next knot.
    pub fn input_taylor(&self, t: f64) -> [State<N>; 4] {
        let mut g = [State::<N>::zeros(); 4];
        for i in &self.input {
            let c = super::profile::differentiate(&i.signal.taylor(t), i.order);
            for j in 0..4 {
                if c[j] != 0.0 {
                    g[j] += i.coeff * c[j];
                }
            }
        }
        g
    }
    fn input_value(&self, order: u32, t: f64) -> State<N> {
        self.input.iter().fold(State::<N>::zeros(), |acc, i| {
            acc + i.coeff * i.signal.derivative(i.order + order, t)
        })
    }
    /// Add a term.
    pub fn with(mut self, term: ExpPolyTerm<N>) -> Self {
        self.terms.push(term);
        self
    }
    /// Value at `t`.
    pub fn eval(&self, t: f64) -> State<N> {
        let f = self
            .terms
            .iter()
            .fold(State::<N>::zeros(), |acc, term| acc + term.eval(t));
        if self.input.is_empty() {
            f
        } else {
            f + self.input_value(0, t)
        }
    }
    /// The time derivative `df/dt`, as a forcing (each term gives at most two).
    pub fn derivative(&self) -> Self {
        let mut out = Forcing::none();
        for term in &self.terms {
            if term.rate != Complex::new(0.0, 0.0) {
                out.terms.push(ExpPolyTerm {
                    coeff: term.coeff * term.rate,
                    ..*term
                });
            }
            if term.power > 0 {
                out.terms.push(ExpPolyTerm {
                    coeff: term.coeff * Complex::new(term.power as f64, 0.0),
                    power: term.power - 1,
                    ..*term
                });
            }
        }
        out.input = self
            .input
            .iter()
            .map(|i| InputTerm {
                order: i.order + 1,
                ..i.clone()
            })
            .collect();
        out
    }
    /// The value of `d^k f/dt^k` at `t` (k = 0, 1, 2, ...), without building derivatives.
    pub fn nth_derivative_value(&self, k: u32, t: f64) -> State<N> {
        if k == 0 {
            return self.eval(t);
        }
        if k == 1 {
            return self.derivative_value(t);
        }
        let mut acc = State::<N>::zeros();
        for term in &self.terms {
            // d^k (t^p e^{mu t}) = sum_i binom(k, i) mu^(k-i) p!/(p-i)! t^(p-i) e^{mu t}
            let e = (term.rate * t).exp();
            let p = term.power;
            let mut s = Complex::new(0.0, 0.0);
            let mut binom = 1.0;
            let mut falling = 1.0;
            for i in 0..=k.min(p) {
                s += term.rate.powu(k - i) * (binom * falling * t.powi((p - i) as i32));
                binom = binom * (k - i) as f64 / (i + 1) as f64;
                falling *= (p - i) as f64;
            }
            acc += (term.coeff * (s * e)).map(|c| c.re);
        }
        if !self.input.is_empty() {
            acc += self.input_value(k, t);
        }
        acc
    }
    /// The value of `df/dt` at `t`, without building [`derivative`](Self::derivative).
    pub fn derivative_value(&self, t: f64) -> State<N> {
        self.terms.iter().fold(State::<N>::zeros(), |acc, term| {
            let e = (term.rate * t).exp();
            let p = term.power as i32;
            // d/dt t^p e^{mu t} = (mu t^p + p t^(p-1)) e^{mu t}
            let mut s = term.rate * t.powi(p);
            if p > 0 {
                s += Complex::new(p as f64 * t.powi(p - 1), 0.0);
            }
            acc + (term.coeff * (s * e)).map(|c| c.re)
        }) + if self.input.is_empty() {
            State::<N>::zeros()
        } else {
            self.input_value(1, t)
        }
    }
    /// The same forcing with terms of equal rate and power merged into one (their
    /// coefficients added) and zero terms dropped.
    pub fn merged(&self) -> Self {
        let mut out: Vec<ExpPolyTerm<N>> = Vec::new();
        for term in &self.terms {
            match out
                .iter_mut()
                .find(|o| o.rate == term.rate && o.power == term.power)
            {
                Some(o) => o.coeff += term.coeff,
                None => out.push(*term),
            }
        }
        out.retain(|t| t.coeff.iter().any(|c| c.re != 0.0 || c.im != 0.0));
        let mut input: Vec<InputTerm<N>> = Vec::new();
        for i in &self.input {
            match input
                .iter_mut()
                .find(|o| Arc::ptr_eq(&o.signal, &i.signal) && o.order == i.order)
            {
                Some(o) => o.coeff += i.coeff,
                None => input.push(i.clone()),
            }
        }
        input.retain(|i| i.coeff.iter().any(|&c| c != 0.0));
        Forcing { terms: out, input }
    }
    /// The largest angular frequency among the terms \[rad/s\].
    pub fn max_frequency(&self) -> f64 {
        self.terms
            .iter()
            .map(|t| t.rate.im.abs())
            .fold(0.0, f64::max)
    }
}

/// A scalar function of time given as a sum of exponential-polynomial terms (a
/// [`Forcing`] of dimension 1): the time term of a [`LinearGuard`], for example a road
/// height `A sin(omega (t - tau))` under a tyre.
pub type TimeFunction = Forcing<1>;

impl Forcing<1> {
    /// The scalar `a sin(omega t + phase)`.
    pub fn scalar_sin(a: f64, omega: f64, phase: f64) -> Self {
        // sin(w t + p) = Re(-i e^{i p} e^{i w t})
        let c = Complex::new(0.0, -1.0) * Complex::from_polar(a, phase);
        Forcing::none().with(ExpPolyTerm {
            coeff: CVector::<1>::new(c),
            rate: Complex::new(0.0, omega),
            power: 0,
        })
    }

    /// Scalar value at `t`.
    pub fn value(&self, t: f64) -> f64 {
        self.eval(t)[0]
    }
}

/// A guard linear in the state: `g(t, x) = c · x + d + e t + h(t)`, where the time term `h`
/// is any [`TimeFunction`] (empty for the common affine guard).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearGuard<const N: usize> {
    /// State coefficients.
    pub c: State<N>,
    /// Constant term.
    pub d: f64,
    /// Time coefficient (a time event `t = t1` is `c = 0, d = -t1, e = 1`).
    pub e: f64,
    /// Further time dependence `h(t)` (exponential-polynomial terms; empty: none).
    pub time: TimeFunction,
}

impl<const N: usize> LinearGuard<N> {
    /// The guard `c · x + d`.
    pub fn affine(c: State<N>, d: f64) -> Self {
        LinearGuard {
            c,
            d,
            e: 0.0,
            time: Forcing::none(),
        }
    }
    /// The guard `x[i] = 0`.
    pub fn component(i: usize) -> Self {
        let mut c = State::<N>::zeros();
        c[i] = 1.0;
        Self::affine(c, 0.0)
    }
    /// The time event `t = t1`.
    pub fn at_time(t1: f64) -> Self {
        LinearGuard {
            e: 1.0,
            ..Self::affine(State::<N>::zeros(), -t1)
        }
    }
    /// This guard with `h(t)` added to its time term.
    pub fn plus_time(mut self, h: TimeFunction) -> Self {
        self.time.terms.extend(h.terms);
        self.time.input.extend(h.input);
        self
    }
    /// Value at `(t, x)`.
    pub fn eval(&self, t: f64, x: &State<N>) -> f64 {
        let h = if self.time.terms.is_empty() && self.time.input.is_empty() {
            0.0
        } else {
            self.time.value(t)
        };
        self.c.dot(x) + self.d + self.e * t + h
    }
    /// Time derivative at `t` along a trajectory with state derivative `dx`.
    pub fn rate_at(&self, t: f64, dx: &State<N>) -> f64 {
        let h = if self.time.terms.is_empty() && self.time.input.is_empty() {
            0.0
        } else {
            self.time.derivative_value(t)[0]
        };
        self.c.dot(dx) + self.e + h
    }
    /// Time derivative along a trajectory with state derivative `dx`, for a guard without a
    /// time term `h` (see [`rate_at`](Self::rate_at) otherwise).
    pub fn rate(&self, dx: &State<N>) -> f64 {
        self.c.dot(dx) + self.e
    }
}

/// A hybrid system that is linear in every mode, so that the
/// [exact integrator](crate::exact::Exact) can solve it in closed form.
///
/// The [`HybridSystem`] methods must describe the same system:
/// `flow(m, t, x) = matrix(m) x + forcing(m).eval(t)` (use [`pwl_flow`]) and, for every guard
/// watched in `m`, `guard(m, i, t, x) = linear_guard(m, i).eval(t, x)`. The exact integrator
/// checks this on first use of each mode and refuses an inconsistent model.
pub trait PiecewiseLinear<const N: usize>: HybridSystem<N> {
    /// The matrix `A_m`.
    fn matrix(&self, mode: Self::Mode) -> SMatrix<f64, N, N>;
    /// The forcing `f_m(t)`.
    fn forcing(&self, mode: Self::Mode) -> Forcing<N>;
    /// Guard `guard` of `mode` as a linear function.
    fn linear_guard(&self, mode: Self::Mode, guard: usize) -> LinearGuard<N>;
    /// Coordinates in which `mode`'s matrix is known more accurately than
    /// [`matrix`](Self::matrix) holds it, or `None` (the default) to work in the state's own.
    ///
    /// A model whose stiffnesses differ by many orders of magnitude rounds the soft ones
    /// into the stiff ones when it sums them into one entry of `A_m` (a 1e12 N/m spring
    /// beside a 190 kN/m tyre keeps the tyre's rate to 1e-9); assembled in coordinates that
    /// hold the stiff element's extension as a state of its own, the same matrix has no such
    /// sum. The exact integrator decomposes that matrix instead (see [`Coordinates`]).
    fn coordinates(&self, _mode: Self::Mode) -> Option<Coordinates<N>> {
        None
    }
    /// Whether `mode`'s flow is linear, so that the exact integrator can take it; the error
    /// says why not. Every mode of a system that is piecewise linear throughout is
    /// (the default); a [`Filippov`](super::Filippov) system's sliding mode between two
    /// modes of different matrices is not, and the exact integrator refuses it with this
    /// error instead of integrating a flow the matrices do not describe.
    fn check_linear(&self, _mode: Self::Mode) -> crate::Result<()> {
        Ok(())
    }
}

/// A change of coordinates `x = T y` and a mode's matrix in them, `T^-1 A_m T`, assembled
/// from the model's own laws rather than from the rounded `A_m`
/// ([`PiecewiseLinear::coordinates`]).
///
/// `T` and `T^-1` should be exact (small integers and the model's own lever arms), so that
/// moving between the coordinates rounds no more than the state's own representation. The
/// exact integrator checks on first use that `T · matrix · T^-1` is `A_m` to rounding.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinates<const N: usize> {
    /// `T`: the state from the new coordinates, `x = T y`.
    pub t: SMatrix<f64, N, N>,
    /// `T^-1`: the new coordinates from the state, `y = T^-1 x`.
    pub t_inv: SMatrix<f64, N, N>,
    /// The mode's matrix in the new coordinates, `T^-1 A_m T`.
    pub matrix: SMatrix<f64, N, N>,
}

/// The first knot after `t` of the piecewise-polynomial terms of `mode`'s forcing and of its
/// watched guards' time terms: the default [`HybridSystem::next_breakpoint`] of a
/// piecewise-linear system.
pub fn pwl_next_breakpoint<S: PiecewiseLinear<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    t: f64,
) -> Option<f64> {
    let mut next = sys.forcing(mode).next_knot(t);
    for g in 0..sys.guard_count() {
        if sys.guard_direction(mode, g).is_some()
            && let Some(k) = sys.linear_guard(mode, g).time.next_knot(t)
        {
            next = Some(next.map_or(k, |n: f64| n.min(k)));
        }
    }
    next
}

/// Highest derivative of a guard examined by [`pwl_departure_sign`].
pub const MAX_DEPARTURE_ORDER: usize = 12;

/// A derivative counts as zero in [`pwl_departure_sign`] when within this many ulps of the
/// magnitude of the terms it is summed from.
pub const DEPARTURE_ZERO: f64 = 64.0 * f64::EPSILON;

/// The sign of the first non-vanishing time derivative of `guard` along the flow
/// `dx/dt = matrix x + forcing(t)` at `(t, x)`, from the right of `t`, or 0 when all of the
/// first [`MAX_DEPARTURE_ORDER`] vanish: [`HybridSystem::departure_sign`] of a
/// piecewise-linear system.
///
/// `g^(k)(t)` is computed exactly from `x^(k+1) = A x^(k) + f^(k)(t)` and the guard's time
/// term and its derivatives; a value within rounding of zero ([`DEPARTURE_ZERO`] times the
/// magnitude of the terms summed) counts as zero. This is the paper's Eq. (12) (`k = 2` for
/// the quarter car from rest) generalised to any order.
pub fn pwl_departure_sign<const N: usize>(
    matrix: &SMatrix<f64, N, N>,
    forcing: &Forcing<N>,
    guard: &LinearGuard<N>,
    t: f64,
    x: &State<N>,
) -> f64 {
    let mut xk = *x; // x^(k-1)
    let mut mag = x.abs(); // magnitude of the terms that make up x^(k-1)
    let mut fk = forcing.clone(); // f^(k-1)
    let mut hk = guard.time.derivative(); // h^(k)
    let a_abs = matrix.abs();
    for k in 1..=MAX_DEPARTURE_ORDER {
        let f = fk.eval(t);
        let next = matrix * xk + f; // x^(k)
        mag = a_abs * mag + f.abs();
        let h = hk.value(t);
        let e = if k == 1 { guard.e } else { 0.0 };
        let v = guard.c.dot(&next) + h + e;
        let scale = guard.c.abs().dot(&mag) + h.abs() + e.abs();
        if v != 0.0 && v.abs() > DEPARTURE_ZERO * scale {
            return v.signum();
        }
        xk = next;
        fk = fk.derivative();
        hk = hk.derivative();
    }
    0.0
}

/// `A_m x + f_m(t)`: the flow of a piecewise-linear system, for implementing
/// [`HybridSystem::flow`].
pub fn pwl_flow<S: PiecewiseLinear<N> + ?Sized, const N: usize>(
    sys: &S,
    mode: S::Mode,
    t: f64,
    x: &State<N>,
) -> State<N> {
    sys.matrix(mode) * x + sys.forcing(mode).eval(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_value_equals_the_derivative_forcing() {
        let v = State::<2>::new(1.5, -0.5);
        let f = Forcing::none()
            .with(ExpPolyTerm::sin(3.0, v))
            .with(ExpPolyTerm::constant(v).times_t(2).times_exp(-0.7))
            .with(ExpPolyTerm::cos_phase(1.1, 0.3, v).times_t(1));
        for t in [0.0, 0.4, 2.5] {
            let a = f.derivative_value(t);
            let b = f.derivative().eval(t);
            // and a central difference, independently
            let h = 1e-6;
            let c = (f.eval(t + h) - f.eval(t - h)) / (2.0 * h);
            assert!((a - b).amax() < 1e-14 * b.amax().max(1.0), "{a} vs {b}");
            assert!((a - c).amax() < 1e-7 * c.amax().max(1.0), "{a} vs {c}");
            let d2 = f.derivative().derivative().eval(t);
            let n2 = f.nth_derivative_value(2, t);
            assert!(
                (d2 - n2).amax() < 1e-13 * d2.amax().max(1.0),
                "{d2} vs {n2}"
            );
            let d3 = f.derivative().derivative().derivative().eval(t);
            let n3 = f.nth_derivative_value(3, t);
            assert!(
                (d3 - n3).amax() < 1e-13 * d3.amax().max(1.0),
                "{d3} vs {n3}"
            );
        }
    }

    #[test]
    fn input_terms_evaluate_differentiate_and_merge() {
        let p = Arc::new(Profile::cubic(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 0.5, 2.0]).unwrap());
        let v = State::<2>::new(2.0, -1.0);
        let f = Forcing::none()
            .with(ExpPolyTerm::constant(v))
            .with_input(p.clone(), 0, v)
            .with_input(p.clone(), 1, v * 0.5);
        let t = 1.4;
        let want = v + v * p.value(t) + v * (0.5 * p.derivative(1, t));
        assert!((f.eval(t) - want).amax() < 1e-15);
        let d = v * p.derivative(1, t) + v * (0.5 * p.derivative(2, t));
        assert!((f.derivative_value(t) - d).amax() < 1e-14);
        assert!((f.derivative().eval(t) - d).amax() < 1e-14);
        let d2 = f.derivative().derivative().eval(t);
        assert!((f.nth_derivative_value(2, t) - d2).amax() < 1e-13);
        let g = f.input_taylor(t);
        let s = 0.3;
        let poly = g[0] + g[1] * s + g[2] * (s * s) + g[3] * (s * s * s);
        assert!((poly + v - f.eval(t + s)).amax() < 1e-14);
        assert_eq!(f.next_knot(t), Some(2.0));
        let twice = Forcing::none()
            .with_input(p.clone(), 0, v)
            .with_input(p, 0, v);
        assert_eq!(twice.merged().input.len(), 1);
        assert_eq!(twice.merged().input[0].coeff, v * 2.0);
    }
}
