//! Dense matrix tools of the exact integrator: balancing by powers of two and the matrix
//! exponential of a balanced matrix.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// Most sweeps of [`balance`] (each scales every row and column by powers of two; a few
/// sweeps suffice for the matrices of a mechanical system).
const BALANCE_MAX_SWEEPS: usize = 64;

/// Balance `a` by a diagonal similarity of powers of two (Parlett and Reinsch, 2-norm):
/// returns `B = D^-1 A D` and the diagonal of `D`, with every row of `B` about as large as
/// its column. Bounded by [`BALANCE_MAX_SWEEPS`]; the scaling is exact in binary.
pub(crate) fn balance_dyn(a: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    let mut b = a.clone();
    let mut d = DVector::<f64>::repeat(n, 1.0);
    for _ in 0..BALANCE_MAX_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            // off-diagonal norms: the diagonal is unchanged by the similarity
            let mut col = 0.0;
            let mut row = 0.0;
            for j in 0..n {
                if j != i {
                    col += b[(j, i)] * b[(j, i)];
                    row += b[(i, j)] * b[(i, j)];
                }
            }
            if !(col > 0.0 && row > 0.0 && col.is_finite() && row.is_finite()) {
                continue;
            }
            let (mut c, mut r) = (col.sqrt(), row.sqrt());
            let total = col + row;
            let mut f = 1.0;
            while c < r / 2.0 && f < 1e150 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 && f > 1e-150 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c * c + r * r < 0.95 * total {
                changed = true;
                d[i] *= f;
                for j in 0..n {
                    b[(j, i)] *= f;
                    b[(i, j)] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    (b, d)
}

/// [`balance_dyn`] of a fixed-size matrix.
pub(crate) fn balance<const N: usize>(
    a: &SMatrix<f64, N, N>,
) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
    let (b, d) = balance_dyn(&DMatrix::from_fn(N, N, |i, j| a[(i, j)]));
    (
        SMatrix::<f64, N, N>::from_fn(|i, j| b[(i, j)]),
        SVector::<f64, N>::from_fn(|i, _| d[i]),
    )
}

/// `exp(M)` by scaling and squaring of the balanced matrix: `D exp(D^-1 M D) D^-1`. The
/// matrices of stiff modes mix entries of very different sizes (`k/m` beside 1); balancing
/// keeps the scaling and squaring's rounding relative to the balanced norm instead of the
/// largest entry (the stiff-spring table of README *Accuracy limits* is measured with it).
pub(crate) fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let (b, d) = balance_dyn(m);
    let mut e = b.exp();
    for i in 0..e.nrows() {
        for j in 0..e.ncols() {
            e[(i, j)] *= d[i] / d[j];
        }
    }
    e
}
