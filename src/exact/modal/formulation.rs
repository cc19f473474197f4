//! A mode's modal formulation: the particular solution of each forcing term in modal
//! coordinates, the conjugate pairs of the eigenvalues, and the resonance check that sends a
//! mode to the augmented formulation instead.

use super::*;

/// The particular solution of one forcing term `beta t^p e^(mu t)` in modal form: the
/// coefficients `c_q` of `sum_q c_q t^q e^(mu t)` from `(mu I - A) c_q = beta delta_qp -
/// (q + 1) c_(q+1)`, solved in the modal coordinates (`lambda`, `v`, `vinv`), with the start
/// in the model's coordinates `modal_y` when it has them.
pub(super) fn forced_response<const N: usize>(
    term: &ExpPolyTerm<N>,
    lambda: &SVector<Complex64, N>,
    v: &SMatrix<Complex64, N, N>,
    vinv: &SMatrix<Complex64, N, N>,
    modal_y: Option<&ModalY<N>>,
    h_nominal: f64,
    label: &str,
) -> Result<ForcedResponse<N>> {
    let mu = term.rate;
    // (mu I - A) c_q = beta delta_{qp} - (q+1) c_{q+1}, solved modally (the modal
    // coordinates of c_q).
    let solve = |rhs: &SVector<Complex64, N>| -> Option<SVector<Complex64, N>> {
        let y = vinv * rhs;
        let mut z = y;
        for k in 0..N {
            let d = mu - lambda[k];
            if d.norm() == 0.0 {
                return None;
            }
            z[k] = y[k] / d;
        }
        Some(z)
    };
    let p = term.power as usize;
    let mut cs = vec![SVector::<Complex64, N>::zeros(); p + 1];
    let mut y0 = None;
    for q in (0..=p).rev() {
        let mut rhs = if q == p {
            term.coeff
        } else {
            SVector::<Complex64, N>::zeros()
        };
        if q < p {
            rhs -= cs[q + 1] * Complex64::new((q + 1) as f64, 0.0);
        }
        let z = solve(&rhs).ok_or_else(|| Error::LinearAlgebra {
                mode: label.into(),
                what: "the forcing is exactly resonant with an eigenvalue; use the augmented formulation",
            })?;
        cs[q] = v * z;
        if q == 0
            && let Some(my) = modal_y
        {
            let c = my.v * z;
            y0 = Some((c.map(|z| z.re), c.map(|z| z.im)));
        }
    }
    Ok(ForcedResponse {
        mu,
        rot_h: (mu * h_nominal).exp(),
        power: term.power,
        c_re: cs.iter().map(|c| c.map(|z| z.re)).collect(),
        c_im: cs.iter().map(|c| c.map(|z| z.im)).collect(),
        b_re: term.coeff.map(|z| z.re),
        b_im: term.coeff.map(|z| z.im),
        y0,
    })
}

/// For each eigenvalue, the index of its complex conjugate among those before it
/// (`usize::MAX` when it has none: real, or the first of its pair).
pub(super) fn conjugates<const N: usize>(lambda: &SVector<Complex64, N>) -> [usize; N] {
    let mut conj_of = [usize::MAX; N];
    for k in 0..N {
        for j in 0..k {
            let l = lambda[k];
            if l.im != 0.0
                && conj_of[j] == usize::MAX
                && (lambda[j].conj() - l).norm() <= 4.0 * f64::EPSILON * l.norm()
            {
                conj_of[k] = j;
                break;
            }
        }
    }
    conj_of
}

/// Whether a forcing term of `rest` is at resonance with an eigenvalue (within
/// [`MIN_RESONANCE_DISTANCE`], relative, plus rounding of the matrix norm `a_norm`): its
/// particular solution in modal form would then be ill-conditioned.
pub(super) fn resonant<const N: usize>(
    rest: &Forcing<N>,
    eigenvalues: &[Complex64],
    a_norm: f64,
) -> bool {
    rest.terms.iter().any(|term| {
        eigenvalues.iter().any(|&l| {
            (term.rate - l).norm()
                <= MIN_RESONANCE_DISTANCE * (term.rate.norm() + l.norm()) + 1e-12 * a_norm
        })
    })
}

/// The modal formulation of a mode of eigendecomposition `eig` under the forcing `rest`:
/// each term's particular solution in modal coordinates (at the nominal step `h_nominal`).
pub(super) fn modal_form<const N: usize>(
    eig: &Eigen<N>,
    rest: &Forcing<N>,
    h_nominal: f64,
    label: &str,
) -> Result<Form<N>> {
    let Some((lambda, v, vinv)) = eig.modal else {
        return Err(Error::LinearAlgebra {
            mode: label.into(),
            what: "the eigenvector matrix is singular (defective matrix); use the augmented formulation",
        });
    };
    let modal_y = eig.modal_y.clone();
    let terms = rest
        .terms
        .iter()
        .map(|term| forced_response(term, &lambda, &v, &vinv, modal_y.as_ref(), h_nominal, label))
        .collect::<Result<Vec<_>>>()?;
    let conj_of = conjugates(&lambda);
    // (boxed: a mode's solution is moved a few times on its way into its `Arc`)
    Ok(Form::Modal(Box::new(Modal {
        lambda,
        conj_of,
        v_re: v.map(|z| z.re),
        v_im: v.map(|z| z.im),
        vinv_re: vinv.map(|z| z.re),
        vinv_im: vinv.map(|z| z.im),
        vinv,
        terms,
        y: modal_y,
    })))
}
