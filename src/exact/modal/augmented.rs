//! The augmented form of a mode: the state extended by the exosystem of its forcing
//! (`t^q e^{mu t} / q!` chains), propagated by the matrix exponential where the modal form is
//! ill-conditioned, with a grid of points and Taylor series for evaluations inside a step.

use super::*;

/// Grid points per nominal step for evaluations inside a step of an augmented mode (see
/// [`ModeSolution::step_cache`]).
pub(crate) const AUG_GRID: f64 = 16.0;

/// Most grid points of one step of an augmented mode; a longer step takes the matrix
/// exponential for each evaluation.
pub(crate) const AUG_GRID_MAX: usize = 1024;

/// Largest `|M|_1 r` of the Taylor series from a grid point: its terms then shrink by at least
/// half from the first, so that the sum loses no precision to cancellation.
pub(crate) const AUG_TAYLOR_REACH: f64 = 0.5;

/// Terms of that Taylor series at most: `0.5^30 / 30!` is far below an ulp.
pub(super) const AUG_TAYLOR_TERMS: usize = 30;

#[derive(Debug, Clone)]
pub(super) struct Augmented {
    pub(super) m: DMatrix<f64>,
    /// Per forcing term: (rate, power) of the exosystem chain u_{j,q} = t^q e^{mu t} / q!.
    pub(super) chains: Vec<(Complex64, u32)>,
}

impl Augmented {
    /// `M = [[A, C], [0, S]]`: `u_{j,q}(t) = t^q e^{mu_j t} / q!` obey
    /// `du_{j,0}/dt = mu u_{j,0}`, `du_{j,q}/dt = mu u_{j,q} + u_{j,q-1}`, each complex value
    /// stored as (re, im); the forcing is `Re(beta_j p_j! u_{j,p_j})`.
    pub(super) fn new<const N: usize>(a: &SMatrix<f64, N, N>, forcing: &Forcing<N>) -> Self {
        let k: usize = forcing
            .terms
            .iter()
            .map(|t| 2 * (t.power as usize + 1))
            .sum();
        let n = N + k;
        let mut m = DMatrix::<f64>::zeros(n, n);
        for i in 0..N {
            for j in 0..N {
                m[(i, j)] = a[(i, j)];
            }
        }
        let mut chains = Vec::new();
        let mut off = N;
        for term in &forcing.terms {
            let (sg, om) = (term.rate.re, term.rate.im);
            let p = term.power as usize;
            for q in 0..=p {
                let (r, i) = (off + 2 * q, off + 2 * q + 1);
                m[(r, r)] = sg;
                m[(r, i)] = -om;
                m[(i, r)] = om;
                m[(i, i)] = sg;
                if q > 0 {
                    m[(r, r - 2)] = 1.0;
                    m[(i, i - 2)] = 1.0;
                }
            }
            let f = fact(term.power);
            let (r, i) = (off + 2 * p, off + 2 * p + 1);
            for row in 0..N {
                m[(row, r)] = term.coeff[row].re * f;
                m[(row, i)] = -term.coeff[row].im * f;
            }
            chains.push((term.rate, term.power));
            off += 2 * (p + 1);
        }
        Augmented { m, chains }
    }

    pub(super) fn initial<const N: usize>(&self, t0: f64, x0: &State<N>) -> DVector<f64> {
        let mut w = DVector::<f64>::zeros(self.m.nrows());
        self.initial_into(t0, x0, w.as_mut_slice());
        w
    }

    /// [`initial`](Self::initial) written into `w` (of the augmented state's length).
    pub(super) fn initial_into<const N: usize>(&self, t0: f64, x0: &State<N>, w: &mut [f64]) {
        w[..N].copy_from_slice(x0.as_slice());
        let mut off = N;
        for &(mu, p) in &self.chains {
            let e = (mu * t0).exp();
            for q in 0..=p {
                let u = e * (t0.powi(q as i32) / fact(q));
                w[off + 2 * q as usize] = u.re;
                w[off + 2 * q as usize + 1] = u.im;
            }
            off += 2 * (p as usize + 1);
        }
    }
}
