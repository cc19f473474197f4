//! Dense matrix tools of the exact integrator: balancing by powers of two, the matrix
//! exponential of a balanced matrix, and the `phi` functions of a road step's response.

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

/// Largest 1-norm of the scaled, balanced matrix whose `phi` functions [`phi_functions`]
/// sums by their Taylor series. Against a 60-digit reference (the unit tests' quarter cars,
/// a stiff one included), a reach of 4 rounds `phi_1 .. phi_4` as the `5N x 5N` block
/// exponential does; a reach of 1 (two doublings more) up to six times worse.
const PHI_TAYLOR_REACH: f64 = 4.0;
/// Terms of those series: `4^33 / 33! < 8.5e-18`, the first term left out of `exp` at that
/// reach (the other functions' tails are smaller still, relative to their `phi_k(0)`).
const PHI_TAYLOR_TERMS: usize = 33;
/// Most doublings of [`phi_functions`] (a finite norm needs at most about 1,030).
const PHI_MAX_DOUBLINGS: u32 = 1100;

/// `[exp(X), phi_1(X), .., phi_4(X)]`, `phi_k(X) = sum_i X^i / (i + k)!`, by scaling and
/// squaring of the balanced matrix (Skaflestad and Wright, 2009): with `B = D^-1 X D`
/// ([`balance`]) and `Y = B / 2^s` of 1-norm at most [`PHI_TAYLOR_REACH`], the five functions
/// of `Y` by their Taylor series on shared powers, then `s` doublings
/// `phi_k(2Y) = 2^-k (phi_0(Y) phi_k(Y) + sum_(j=1..=k) phi_j(Y) / (k - j)!)`, five `N x N`
/// products each, and back by `D`; `exp(X)` itself by [`expm`]. These are the top block row
/// of the exponential of the `5N x 5N` block matrix `[[X, I, 0 ..], [0, 0, I ..] ..]`,
/// without its products of size `5N` (the unit tests hold the two to each other).
pub(crate) fn phi_functions<const N: usize>(x: &SMatrix<f64, N, N>) -> [SMatrix<f64, N, N>; 5] {
    let (b, d) = balance(x);
    let norm = b.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
    let mut s = 0u32;
    let mut scale = 1.0;
    while norm * scale > PHI_TAYLOR_REACH && s < PHI_MAX_DOUBLINGS {
        scale *= 0.5;
        s += 1;
    }
    let y = b * scale;
    // 1 / m! for m = 0 ..= TERMS + 4
    let mut inv_fact = [1.0; PHI_TAYLOR_TERMS + 5];
    for m in 1..inv_fact.len() {
        inv_fact[m] = inv_fact[m - 1] / m as f64;
    }
    let mut f = [SMatrix::<f64, N, N>::zeros(); 5];
    for (k, fk) in f.iter_mut().enumerate() {
        for i in 0..N {
            fk[(i, i)] = inv_fact[k];
        }
        *fk += y * inv_fact[k + 1];
    }
    let mut power = y;
    for i in 2..PHI_TAYLOR_TERMS {
        power *= y;
        for (k, fk) in f.iter_mut().enumerate() {
            *fk += power * inv_fact[i + k];
        }
    }
    for doubling in 1..=s {
        // from phi_4 down, so that every phi_j read is still the one of Y
        let e = f[0];
        for k in (1..5).rev() {
            let mut acc = e * f[k];
            for j in 1..=k {
                acc += f[j] * inv_fact[k - j];
            }
            f[k] = acc * 0.5f64.powi(k as i32);
        }
        // exp(X) itself is taken below: its last square is not needed
        if doubling < s {
            f[0] = e * e;
        }
    }
    for fk in &mut f[1..] {
        for i in 0..N {
            for j in 0..N {
                fk[(i, j)] *= d[i] / d[j];
            }
        }
    }
    // the exponential itself by the balanced Pade approximant: its fewer squarings keep a
    // fast-decaying exponential's relative rounding a fifth of the doublings' (measured
    // against a 60-digit exponential, the unit tests' quarter car over 40 s)
    let e = expm(&DMatrix::from_fn(N, N, |i, j| x[(i, j)]));
    f[0] = SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, j)]);
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::profile_response::phis;
    use crate::numeric::Complex64;

    /// The top block row of `exp([[X, I, 0 ..], [0, 0, I ..] ..])`, the `5N x 5N` Van Loan
    /// form, by [`expm`] (nalgebra's Pade approximant, an independent evaluation).
    fn block_row<const N: usize>(x: &SMatrix<f64, N, N>) -> [SMatrix<f64, N, N>; 5] {
        let mut k = DMatrix::<f64>::zeros(5 * N, 5 * N);
        for i in 0..N {
            for j in 0..N {
                k[(i, j)] = x[(i, j)];
            }
            for b in 0..4 {
                k[(b * N + i, (b + 1) * N + i)] = 1.0;
            }
        }
        let e = expm(&k);
        std::array::from_fn(|b| SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, b * N + j)]))
    }

    /// Largest entry difference of each function, relative to that function's largest entry.
    fn worst<const N: usize>(a: &[SMatrix<f64, N, N>; 5], b: &[SMatrix<f64, N, N>; 5]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).amax() / q.amax())
            .fold(0.0, f64::max)
    }

    /// The paper's quarter car (states: wheel, body displacements and velocities) in one
    /// damper regime.
    fn quarter_car(k_tyre: f64) -> SMatrix<f64, 4, 4> {
        let (m1, m2, c, k1, k2) = (36.0, 240.0, 1500.0, k_tyre, 16e3);
        SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            -(k1 + k2) / m1,
            k2 / m1,
            -c / m1,
            c / m1,
            k2 / m2,
            -k2 / m2,
            c / m2,
            -c / m2,
        ])
    }

    #[test]
    fn phi_functions_are_the_block_exponentials_row() {
        // Both are scalings and squarings, whose rounding grows with the squarings: at the
        // steps the integrator precomputes (a knot spacing, a scan step) the two agree to
        // rounding; over 40 s of a car, or 1 s of a 1e11 N/m tyre (many squarings of a
        // fast-decaying exponential), each is within 4e-13 of a 60-digit exponential.
        let mut seen = Vec::new();
        for (k_tyre, h, tol) in [
            (160e3, 2.5e-3, 4e-15),
            (160e3, 0.1, 4e-15),
            (1e11, 1e-3, 4e-15),
            (160e3, 40.0, 1e-12),
            (1e11, 1.0, 1e-12),
        ] {
            let x = quarter_car(k_tyre) * h;
            let err = worst(&phi_functions(&x), &block_row(&x));
            seen.push(err);
            assert!(err <= tol, "k = {k_tyre}, h = {h}: {err:e}");
        }
        // defective: a double eigenvalue with one eigenvector, and a nilpotent matrix
        for x in [
            SMatrix::<f64, 2, 2>::new(-3.0, 1.0, 0.0, -3.0),
            SMatrix::<f64, 2, 2>::new(0.0, 5.0, 0.0, 0.0),
        ] {
            let err = worst(&phi_functions(&x), &block_row(&x));
            seen.push(err);
            assert!(err <= 1e-14, "{x}: {err:e}");
        }
        let seen: Vec<String> = seen.iter().map(|e| format!("{e:.1e}")).collect();
        eprintln!("relative differences: {}", seen.join(", "));
    }

    #[test]
    fn phi_functions_of_a_rotation_are_the_scalar_phis_of_its_eigenvalue() {
        // X = a I + b J with J^2 = -I: f(X) = Re f(a + ib) I + Im f(a + ib) J. The
        // exponential of a normal matrix has relative condition |X|: the bound is a few
        // roundings times that.
        for (a, b) in [
            (-0.2, 3.0),
            (-40.0, 70.0),
            (0.0, 0.5),
            (1.5, -9.0),
            (0.0, 0.0),
        ] {
            let x = SMatrix::<f64, 2, 2>::new(a, b, -b, a);
            let f = phi_functions(&x);
            let z = Complex64::new(a, b);
            let p = phis(z, z.exp());
            let scalar = [z.exp(), p[0], p[1], p[2], p[3]];
            for (k, (fk, s)) in f.iter().zip(scalar).enumerate() {
                let want = SMatrix::<f64, 2, 2>::new(s.re, s.im, -s.im, s.re);
                let err = (fk - want).amax() / want.amax();
                let tol = 4.0 * f64::EPSILON * (1.0 + z.norm());
                assert!(err <= tol, "phi_{k} at {z}: {err:e} > {tol:e}");
            }
        }
    }

    #[test]
    fn phi_functions_of_zero_are_the_inverse_factorials() {
        let f = phi_functions(&SMatrix::<f64, 3, 3>::zeros());
        let mut fact = 1.0;
        for (k, fk) in f.iter().enumerate() {
            if k > 0 {
                fact *= k as f64;
            }
            assert_eq!(*fk, SMatrix::<f64, 3, 3>::identity() / fact);
        }
    }
}
