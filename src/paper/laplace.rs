//! The paper's own route for the 2-d.o.f. quarter car: the quartic Delta(s) of Eq. (5), its
//! factorisation into two real quadratics, and the inverse Laplace transforms of the `A_ij` of
//! Eqs. (6)–(7) and of the forced terms (Eqs. 8–11) by partial fractions.
//!
//! This is an independent check of the general [modal](crate::exact) formulation, and the source of
//! Table 1.

use nalgebra::SMatrix;

use super::quarter_car::{DamperMode, horner, horner_derivative, quartic_roots};
use crate::model::{QuarterCarParams, State};
use crate::numeric::Complex64;

/// A real quadratic factor `s^2 + b s + c` of Delta(s)/(m1 m2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    /// Coefficient of s.
    pub b: f64,
    /// Constant coefficient.
    pub c: f64,
}

impl Quadratic {
    /// Its two roots, positive imaginary part first.
    pub fn roots(&self) -> [Complex64; 2] {
        let disc = self.b * self.b - 4.0 * self.c;
        if disc < 0.0 {
            let re = -0.5 * self.b;
            let im = 0.5 * (-disc).sqrt();
            [Complex64::new(re, im), Complex64::new(re, -im)]
        } else {
            // Stable real roots.
            let q = -0.5 * (self.b + self.b.signum() * disc.sqrt());
            let (r1, r2) = (q, self.c / q);
            [
                Complex64::new(r1.max(r2), 0.0),
                Complex64::new(r1.min(r2), 0.0),
            ]
        }
    }
}

/// The paper's closed-form solution of one damper mode by the Laplace transform.
#[derive(Debug, Clone)]
pub struct LaplaceMode {
    /// The mode.
    pub mode: DamperMode,
    /// Excitation angular frequency \[rad/s\].
    pub omega: f64,
    /// Roots of Delta(s), as from [`quartic_roots`].
    pub roots: [Complex64; 4],
    /// Delta(s)/(m1 m2) as two real quadratics (the pairs of `roots`).
    pub factors: [Quadratic; 2],
    /// `alpha[i][j][k]`: residue of `A_ij` at root k (Eq. 8).
    pub alpha: [[[Complex64; 4]; 4]; 4],
    /// Residues of `P_i = A_i3 s/(s^2+w^2)` at the roots, and at `s = i w` (Eq. 9).
    beta: [[Complex64; 5]; 4],
    /// Residues of `Q_i = A_i3 w/(s^2+w^2)` at the roots, and at `s = i w` (Eq. 10).
    gamma: [[Complex64; 5]; 4],
}

impl LaplaceMode {
    /// Build the partial fractions for `params` in `mode` at excitation `omega` \[rad/s\].
    pub fn new(params: &QuarterCarParams, mode: DamperMode, omega: f64) -> Self {
        let QuarterCarParams {
            m1, m2, c1, k1, k2, ..
        } = *params;
        let c2 = params.c2(mode);
        let delta = params.characteristic_polynomial(mode);
        let roots = quartic_roots(&delta);
        let factors = [0, 2].map(|i| Quadratic {
            b: -2.0 * roots[i].re,
            c: roots[i].norm_sqr(),
        });
        let mm = m1 * m2;
        let s3 = (m1 + m2) * c2 + m2 * c1;
        // Numerators of A_ij (Eqs. 6 and 7), highest power first.
        let num: [[Vec<f64>; 4]; 4] = [
            [
                vec![mm, s3, (m1 + m2) * k2 + c1 * c2, c1 * k2],
                vec![m2 * k2, 0.0],
                vec![mm, (m1 + m2) * c2, (m1 + m2) * k2],
                vec![m2 * c2, m2 * k2],
            ],
            [
                vec![m2 * k1, 0.0],
                vec![mm, s3, m2 * k1 + c1 * c2, c2 * k1],
                vec![m2 * c1, m2 * k1],
                vec![mm, m2 * c1, m2 * k1],
            ],
            [
                vec![-m2 * k1, -c2 * k1, -k1 * k2],
                vec![m2 * k2, 0.0, 0.0],
                vec![mm, (m1 + m2) * c2, (m1 + m2) * k2, 0.0],
                vec![m2 * c2, m2 * k2, 0.0],
            ],
            [
                vec![m2 * k1, 0.0, 0.0],
                vec![-(m1 + m2) * k2, -c1 * k2, -k1 * k2],
                vec![m2 * c1, m2 * k1, 0.0],
                vec![mm, m2 * c1, m2 * k1, 0.0],
            ],
        ];
        let zero = Complex64::new(0.0, 0.0);
        let mut alpha = [[[zero; 4]; 4]; 4];
        let dd: [Complex64; 4] = roots.map(|r| horner_derivative(&delta, r));
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..4 {
                    alpha[i][j][k] = horner(&num[i][j], roots[k]) / dd[k];
                }
            }
        }
        let iw = Complex64::new(0.0, omega);
        let mut beta = [[zero; 5]; 4];
        let mut gamma = [[zero; 5]; 4];
        for i in 0..4 {
            let n = &num[i][2];
            for k in 0..4 {
                let l = roots[k];
                let base = horner(n, l) / (dd[k] * (l * l + omega * omega));
                beta[i][k] = base * l;
                gamma[i][k] = base * omega;
            }
            // Residue at s = i w; the one at -i w is its conjugate.
            let base = horner(n, iw) / (horner(&delta, iw) * (2.0 * iw));
            beta[i][4] = base * iw;
            gamma[i][4] = base * omega;
        }
        LaplaceMode {
            mode,
            omega,
            roots,
            factors,
            alpha,
            beta,
            gamma,
        }
    }

    /// The transition matrix `a_ij(t)` (inverse transform of `A_ij`), which must equal
    /// `exp(A t)`.
    pub fn transition(&self, t: f64) -> SMatrix<f64, 4, 4> {
        let psi = self.roots.map(|l| (l * t).exp());
        SMatrix::<f64, 4, 4>::from_fn(|i, j| {
            (0..4)
                .map(|k| self.alpha[i][j][k] * psi[k])
                .sum::<Complex64>()
                .re
        })
    }

    /// Eq. (11): the state `t` seconds into an interval that starts at global time `tau_in`
    /// in state `y0`.
    pub fn eval(&self, tau_in: f64, y0: &State<4>, t: f64) -> State<4> {
        let w = self.omega;
        let psi = self.roots.map(|l| (l * t).exp());
        let e = Complex64::new(0.0, w * t).exp();
        let (sn, cs) = (w * tau_in).sin_cos();
        let phi = self.transition(t);
        let mut y = phi * y0;
        for i in 0..4 {
            let p: f64 = (0..4)
                .map(|k| self.beta[i][k] * psi[k])
                .sum::<Complex64>()
                .re
                + 2.0 * (self.beta[i][4] * e).re;
            let q: f64 = (0..4)
                .map(|k| self.gamma[i][k] * psi[k])
                .sum::<Complex64>()
                .re
                + 2.0 * (self.gamma[i][4] * e).re;
            y[i] += w * w * (sn * p + cs * q);
        }
        y
    }
}
