//! The exact solution over one step ([`ExactDense`]): the state anywhere in the step from
//! the mode's closed form (with its per-step cache, or the certified scan's modal shifts), the
//! guards' closed-form refinement, and the certificates it hands the event driver.

use super::*;

/// Guard `id`'s first and second time derivatives at offset `s` of a step from `(t0, x0)` of a
/// mode with a piecewise-polynomial forcing, from the closed form and the flow (NaN for a guard
/// that is not watched: the certificate then proves nothing). For the certificate's rare cut at
/// a turning point.
pub(super) fn input_guard_rates<const N: usize>(
    ms: &ModeSolution<N>,
    guards: Option<&GuardTable<N>>,
    id: usize,
    t0: f64,
    x0: &State<N>,
    s: f64,
) -> (f64, f64) {
    let Some(lg) = guards.and_then(|g| g.get(id)).and_then(|g| g.as_ref()) else {
        return (f64::NAN, f64::NAN);
    };
    let t = t0 + s;
    let x = if s == 0.0 { *x0 } else { ms.eval(t0, x0, s) };
    let dx = ms.derivative(t, &x);
    let ddx = ms.matrix() * dx + ms.forcing().derivative_value(t);
    let h2 = lg.time.nth_derivative_value(2, t)[0];
    (lg.rate_at(t, &dx), lg.c.dot(&ddx) + h2)
}

/// A step of the certified scan: its mode's data, the point at its start, and whether it is
/// certified.
#[derive(Debug, Clone)]
pub(super) struct CertifiedStep<const N: usize> {
    pub(super) mode: Arc<CertifiedMode<N>>,
    pub(super) p0: CertifiedPoint<N>,
    pub(super) certified: bool,
}

/// The exact solution over one scan step.
#[derive(Debug, Clone)]
pub struct ExactDense<const N: usize> {
    pub(super) mode: Option<Arc<ModeSolution<N>>>,
    pub(super) t0: f64,
    pub(super) h: f64,
    pub(super) x0: State<N>,
    pub(super) x1: State<N>,
    /// Forcing at the start and the end of the step.
    pub(super) f0: State<N>,
    pub(super) f1: State<N>,
    /// The modal form's per-step data, computed on the first interior evaluation.
    pub(super) cache: OnceLock<Option<Box<ModalCache<N>>>>,
    /// A certified-scan step.
    pub(super) scan_step: Option<CertifiedStep<N>>,
    /// The mode's linear guards (steps of modes with a piecewise-polynomial forcing).
    pub(super) guards: Option<Arc<GuardTable<N>>>,
    /// A closed-form step whose watched guards each provably have at most one root on it.
    pub(super) input_certified: bool,
}

impl<const N: usize> ExactDense<N> {
    /// A copy without the per-step evaluation cache (which holds a heap vector): storing a
    /// step costs no allocation, and the cache is rebuilt on first use.
    pub(crate) fn without_cache(&self) -> Self {
        ExactDense {
            mode: self.mode.clone(),
            t0: self.t0,
            h: self.h,
            x0: self.x0,
            x1: self.x1,
            f0: self.f0,
            f1: self.f1,
            cache: OnceLock::new(),
            scan_step: self.scan_step.clone(),
            guards: self.guards.clone(),
            input_certified: self.input_certified,
        }
    }

    pub(super) fn certified_step(
        fm: Arc<CertifiedMode<N>>,
        t0: f64,
        h: f64,
        (x0, x1): (State<N>, State<N>),
        p0: CertifiedPoint<N>,
        certified: bool,
    ) -> Self {
        let z = State::<N>::zeros();
        ExactDense {
            mode: None,
            t0,
            h,
            x0,
            x1,
            f0: z,
            f1: z,
            cache: OnceLock::new(),
            scan_step: Some(CertifiedStep {
                mode: fm,
                p0,
                certified,
            }),
            guards: None,
            input_certified: false,
        }
    }

    pub(super) fn empty() -> Self {
        let z = State::<N>::zeros();
        ExactDense {
            mode: None,
            t0: 0.0,
            h: 0.0,
            x0: z,
            x1: z,
            f0: z,
            f1: z,
            cache: OnceLock::new(),
            scan_step: None,
            guards: None,
            input_certified: false,
        }
    }
}

impl<const N: usize> DenseOutput<N> for ExactDense<N> {
    fn t_start(&self) -> f64 {
        self.t0
    }
    fn span(&self) -> f64 {
        self.h
    }
    fn eval(&self, s: f64) -> State<N> {
        if s == 0.0 {
            return self.x0;
        }
        if s == self.h {
            return self.x1;
        }
        if let Some(f) = &self.scan_step {
            return f.mode.state(&f.mode.advance(&f.p0, s));
        }
        let Some(m) = &self.mode else {
            return self.x0;
        };
        match self
            .cache
            .get_or_init(|| m.step_cache(self.t0, &self.x0, self.h).map(Box::new))
        {
            Some(c) => m.eval_cached(c, self.t0, s),
            None => m.eval(self.t0, &self.x0, s),
        }
    }
    fn eval_row(&self, s: f64) -> State<N> {
        if s == 0.0 || s == self.h || self.scan_step.is_some() {
            return self.eval(s);
        }
        match self
            .mode
            .as_ref()
            .and_then(|m| m.read_recurring(self.t0, &self.x0, s))
        {
            Some(x) => x,
            None => self.eval(s),
        }
    }
    fn eval_derivative(&self, s: f64) -> State<N> {
        if let Some(f) = &self.scan_step {
            return f.mode.derivative(&f.mode.advance(&f.p0, s));
        }
        let Some(m) = &self.mode else {
            return State::<N>::zeros();
        };
        if s == 0.0 {
            m.matrix() * self.x0 + self.f0
        } else if s == self.h {
            m.matrix() * self.x1 + self.f1
        } else {
            m.derivative(self.t0 + s, &self.eval(s))
        }
    }
    fn eval_with_derivative(&self, s: f64) -> (State<N>, State<N>) {
        if self.scan_step.is_some() || s == 0.0 || s == self.h {
            return (self.eval(s), self.eval_derivative(s));
        }
        let x = self.eval(s);
        match &self.mode {
            Some(m) => (x, m.derivative(self.t0 + s, &x)),
            None => (x, State::<N>::zeros()),
        }
    }
    fn eval_each(&self, offsets: &[f64], f: &mut dyn FnMut(usize, &State<N>)) {
        let Some(CertifiedStep { mode: fm, p0, .. }) = &self.scan_step else {
            return crate::integrators::eval_pointwise(self, offsets, f);
        };
        // Successive offsets' exponentials by rotation (see `CertifiedMode::rotate_on`): those of
        // the previous offset times those of the first spacing; afresh every `ROTATIONS`
        // offsets, so that rounding cannot accumulate.
        const ROTATIONS: usize = 16;
        let mut prev: Option<Shift<N>> = None;
        let mut spacing: Option<Shift<N>> = None;
        let mut run = 0;
        for (k, &s) in offsets.iter().enumerate() {
            if s == 0.0 || s == self.h {
                f(k, if s == 0.0 { &self.x0 } else { &self.x1 });
                continue;
            }
            let sh = match (&prev, &spacing) {
                (Some(a), Some(d)) if run < ROTATIONS => fm.rotate_on(a, d, s),
                _ => {
                    run = 0;
                    fm.shift(s)
                }
            };
            run += 1;
            if spacing.is_none()
                && let Some(&next) = offsets.get(k + 1)
            {
                spacing = Some(fm.shift(next - s));
            }
            prev = Some(sh);
            f(k, &fm.state_shifted(p0, &sh));
        }
    }
    fn clone_box(&self) -> Box<dyn DenseOutput<N>> {
        Box::new(self.without_cache())
    }
    fn certified_guards(&self) -> bool {
        self.input_certified || self.scan_step.as_ref().is_some_and(|f| f.certified)
    }
    fn guard_rate_closed_form(&self, guard: usize, s: f64) -> Option<(f64, f64)> {
        let lg = self.guards.as_ref()?.get(guard)?.as_ref()?;
        let m = self.mode.as_ref()?;
        let t = self.t0 + s;
        let (_, dx) = self.eval_with_derivative(s);
        let ddx = m.matrix() * dx + m.forcing().derivative_value(t);
        let h2 = if lg.time.terms.is_empty() && lg.time.input.is_empty() {
            0.0
        } else {
            lg.time.nth_derivative_value(2, t)[0]
        };
        Some((lg.rate_at(t, &dx), lg.c.dot(&ddx) + h2))
    }
    fn refine_closed_form(
        &self,
        guard: usize,
        bracket: (f64, f64, f64),
        tol: f64,
        start: f64,
        system_guard: &mut dyn FnMut(f64, &State<N>) -> f64,
    ) -> Option<crate::numeric::GuardRoot<N>> {
        let CertifiedStep { mode: fm, p0, .. } = self.scan_step.as_ref()?;
        let mut near = Shift::unset();
        let (lo, hi, evals) = fm.refine(guard, self.t0, p0, bracket, (tol, start), &mut near)?;
        // States near the root from the last probe's exponentials; the ends of the step hold
        // theirs exactly as the scan computed them.
        let mut r = crate::numeric::settle(
            |s| {
                let x = if s == 0.0 {
                    self.x0
                } else if s == self.h {
                    self.x1
                } else {
                    fm.shift_near_to(&mut near, s);
                    fm.state_shifted(p0, &near)
                };
                (system_guard(s, &x), x)
            },
            (lo, hi),
            bracket,
            tol,
        );
        r.root_evals += evals;
        r.guard_evals += evals;
        Some(r)
    }
    fn guard_closed_form(&self, guard: usize, s: f64) -> Option<(f64, f64, f64)> {
        if let Some(f) = self.scan_step.as_ref() {
            return f.mode.guard_at(guard, self.t0, &f.p0, s);
        }
        // A mode with a piecewise-polynomial forcing: the guard on the closed-form state, its
        // rate from the flow, and an allowance of 64 ulps of the guard's terms.
        let lg = self.guards.as_ref()?.get(guard)?.as_ref()?;
        let m = self.mode.as_ref()?;
        let t = self.t0 + s;
        let x = self.eval(s);
        let dx = if s == 0.0 {
            m.matrix() * self.x0 + self.f0
        } else if s == self.h {
            m.matrix() * self.x1 + self.f1
        } else {
            m.derivative(t, &x)
        };
        let h = lg.time.value(t);
        let value = lg.c.dot(&x) + lg.d + lg.e * t + h;
        let scale = lg.c.abs().dot(&x.abs()) + lg.d.abs() + (lg.e * t).abs() + h.abs();
        Some((value, lg.rate_at(t, &dx), 64.0 * f64::EPSILON * scale))
    }
}
