//! What the certified scan takes from a mode: its modal data for the watched guards
//! ([`CertifiedMode`]) and the certificate data of its piecewise-polynomial input
//! ([`InputCert`]).

use super::*;

impl<const N: usize> ModeSolution<N> {
    /// The certified scan's data for this mode and its watched `guards` (id, guard), or `None`
    /// when the mode is not in modal form or its forcing has powers of t or more than
    /// [`MAX_CERTIFIED_TERMS`] terms (the generic scan is used then).
    pub(crate) fn certified_mode(
        &self,
        guards: &[(usize, LinearGuard<N>)],
    ) -> Option<CertifiedMode<N>> {
        if self.input.is_some() || guards.iter().any(|(_, g)| !g.time.input.is_empty()) {
            return None;
        }
        self.modal_scan_data(guards)
    }

    /// The certificate's data for the steps of a mode in modal form with a
    /// piecewise-polynomial forcing (see [`InputCert`]); `None` for other modes, or when the
    /// rest of the forcing or a guard's time terms are outside what the certificate covers.
    pub(crate) fn input_cert(&self, guards: &[(usize, LinearGuard<N>)]) -> Option<InputCert<N>> {
        self.input.as_ref()?;
        let fm = self.modal_scan_data(guards)?;
        let guard_input = guards
            .iter()
            .map(|(_, g)| Forcing {
                terms: Vec::new(),
                input: g.time.input.clone(),
            })
            .collect();
        let modal = |b: &State<N>| fm.modal_of(b);
        let inputs = (self.forcing.input.iter())
            .map(|i| (i.signal.clone(), i.order, modal(&i.coeff)))
            .collect();
        // The polynomial terms the piecewise part takes with it (see `InputForm::split`).
        let poly = (self.forcing.terms.iter())
            .filter(|t| t.rate == Complex64::new(0.0, 0.0) && t.power <= 3)
            .map(|t| (t.power, modal(&t.coeff.map(|c| c.re))))
            .collect();
        let cv_abs = (fm.guards.iter())
            .map(|g| {
                std::array::from_fn(|k| {
                    if fm.mult[k] == 0.0 {
                        0.0
                    } else {
                        g.cv[k].norm()
                    }
                })
            })
            .collect();
        Some(InputCert {
            fm,
            guard_input,
            inputs,
            poly,
            cv_abs,
        })
    }

    /// The modal data, exponential forcing terms and watched guards of the certified scan
    /// (a guard's piecewise-polynomial time terms, and the forcing's, are left to the caller).
    fn modal_scan_data(&self, guards: &[(usize, LinearGuard<N>)]) -> Option<CertifiedMode<N>> {
        let Form::Modal(m) = &self.form else {
            return None;
        };
        if m.terms.len() > MAX_CERTIFIED_TERMS || m.terms.iter().any(|t| t.power != 0) {
            return None;
        }
        let zero = Complex64::new(0.0, 0.0);
        let mut lambda = [zero; N];
        let mut mult = [1.0; N];
        for k in 0..N {
            lambda[k] = m.lambda[k];
            if m.conj_of[k] != usize::MAX {
                mult[k] = 0.0;
                mult[m.conj_of[k]] = 2.0;
            }
        }
        let mut n_terms = m.terms.len();
        let mut mu = [zero; MAX_CERTIFIED_TERMS];
        let mut c_re = [State::<N>::zeros(); MAX_CERTIFIED_TERMS];
        let mut c_im = [State::<N>::zeros(); MAX_CERTIFIED_TERMS];
        // In the model's coordinates when it gave them (see `ModalY`): the points, the
        // particular solution and the guards' projections are all taken there.
        let y =
            m.y.as_ref()
                .filter(|_| m.terms.iter().all(|t| t.y0.is_some()));
        for (j, t) in m.terms.iter().enumerate() {
            mu[j] = t.mu;
            (c_re[j], c_im[j]) = match (y, t.y0) {
                (Some(_), Some(y0)) => y0,
                _ => (t.c_re[0], t.c_im[0]),
            };
        }
        let (v_re, v_im, vinv) = match y {
            Some(y) => (y.v.map(|z| z.re), y.v.map(|z| z.im), y.vinv),
            None => (m.v_re, m.v_im, m.vinv),
        };
        // A guard's own time terms (a road height under a tyre) join the forcing term of the
        // same rate, or come in as terms with no particular solution of their own.
        let mut watched = Vec::with_capacity(guards.len());
        for (id, g) in guards {
            // The guard's row in the points' coordinates: c^T T.
            let gc = match y {
                Some(y) => y.t.transpose() * g.c,
                None => g.c,
            };
            let mut cc = [zero; MAX_CERTIFIED_TERMS];
            for j in 0..n_terms {
                cc[j] = Complex64::new(c_re[j].dot(&gc), c_im[j].dot(&gc));
            }
            let (mut d, mut e) = (g.d, g.e);
            for term in &g.time.terms {
                let a = term.coeff[0];
                if term.rate == zero {
                    match term.power {
                        0 => d += a.re,
                        1 => e += a.re,
                        _ => return None,
                    }
                    continue;
                }
                if term.power != 0 {
                    return None;
                }
                let j = match mu[..n_terms].iter().position(|&r| r == term.rate) {
                    Some(j) => j,
                    None if n_terms < MAX_CERTIFIED_TERMS => {
                        mu[n_terms] = term.rate;
                        n_terms += 1;
                        n_terms - 1
                    }
                    None => return None,
                };
                cc[j] += a;
            }
            let mut cv = [zero; N];
            for k in 0..N {
                let col_re = v_re.column(k).dot(&gc);
                let col_im = v_im.column(k).dot(&gc);
                cv[k] = Complex64::new(col_re, col_im) * mult[k];
            }
            watched.push(CertifiedGuard {
                id: *id,
                cv,
                cc,
                d,
                e,
            });
        }
        let h_nominal = self.h_nominal;
        let h_max = CertifiedMode::<N>::rung(h_nominal, LADDER - 1);
        let mut w_hom = [[0.0; 4]; N];
        for k in 0..N {
            w_hom[k] = weights(lambda[k], h_max);
        }
        let mut w_forced = [[0.0; 4]; MAX_CERTIFIED_TERMS];
        for j in 0..n_terms {
            w_forced[j] = weights(mu[j], h_max);
        }
        let ladder = std::array::from_fn(|r| {
            let h = CertifiedMode::<N>::rung(h_nominal, r);
            let rl = std::array::from_fn(|k| cexp(lambda[k] * h));
            let mut rm = [zero; MAX_CERTIFIED_TERMS];
            for j in 0..n_terms {
                rm[j] = cexp(mu[j] * h);
            }
            (h, rl, rm)
        });
        Some(CertifiedMode {
            lambda,
            mult,
            v_re,
            v_im,
            vinv,
            vinv_re: vinv.map(|c| c.re),
            vinv_im: vinv.map(|c| c.im),
            coords: y.map(|y| (y.t, y.t_inv)),
            n_terms,
            mu,
            c_re,
            c_im,
            w_hom,
            w_forced,
            guards: watched,
            ladder,
            h_max,
            floor: CertifiedMode::<N>::rung(h_nominal, 0) / 8.0,
            rho_max: lambda
                .iter()
                .chain(&mu[..n_terms])
                .map(|r| r.norm())
                .fold(0.0, f64::max),
        })
    }
}
