//! The exact integrator's certified step: the state carried across a switch in the modes'
//! own coordinates, a step of a mode driven by a road profile, the record of a step's
//! solution, and the certified scan's step to the next candidate crossing or `t_stop`.

use super::*;

impl<M, const N: usize> Exact<M, N> {
    /// At a mode switch between two modes of the certified scan kept in the same coordinates
    /// `x = T y` (a model with a stiff element, see
    /// [`PiecewiseLinear::coordinates`]): the state at the switch `(t, x)` in those
    /// coordinates, from the last step's closed form, so that the new mode starts from it and
    /// not from `T^-1 x`. A stiff element's extension is a coordinate of `y`; formed again
    /// from the two displacements of `x` it would carry their rounding (`eps` of a
    /// displacement, about 1e-13 m/s of the relative velocity of a 1e12 N/m spring through
    /// its mode) into every mode switch. `None` (start from `x`) for another restart, other
    /// coordinates, or a state that is not the step's at `t` (to `1e-12` of its size).
    pub(super) fn carried(
        &self,
        fm: &CertifiedMode<N>,
        t: f64,
        x: &State<N>,
        why: Restart,
    ) -> Option<State<N>> {
        let (tm, _) = fm.coordinates()?;
        let step = self
            .dense
            .scan_step
            .as_ref()
            .filter(|_| why == Restart::Switch && self.on_certified)?;
        let (t_old, _) = step.mode.coordinates().filter(|(t_old, _)| t_old == tm)?;
        let (t0, h) = (self.dense.t0, self.dense.h);
        let p = if t == self.t {
            self.point
        } else if t >= t0 && t <= t0 + h {
            step.mode.advance(&step.p0, t - t0)
        } else {
            return None;
        };
        let y = step.mode.state_y(&p);
        let scale = x.amax();
        let same = (t_old * y - x).amax() <= 1e-12 * scale;
        same.then_some(y)
    }

    /// One scan step of a mode with a piecewise-polynomial forcing: at most the nominal step,
    /// ending on the next knot (evaluated there from the left), and with the certificate (a
    /// mode in modal form) no longer than the stretch over which every watched guard provably
    /// has at most one root. Steps of a precomputed length cost a few matrix-vector products;
    /// others use the closed form.
    pub(super) fn step_input(
        &mut self,
        ms: Arc<ModeSolution<N>>,
        t_stop: f64,
        knot: Option<f64>,
    ) -> Result<()> {
        let t_end = knot.unwrap_or(t_stop);
        self.budget.check_reach(self.t, t_stop, ms.h_nominal)?;
        self.budget.take(self.t)?;
        let nominal = self.t + 1.000001 * ms.h_nominal < t_end;
        let (mut h, mut t1) = if nominal {
            (ms.h_nominal, self.t + ms.h_nominal)
        } else {
            (t_end - self.t, t_end)
        };
        let mut on_knot = !nominal && knot.is_some();
        let mut certified = false;
        if let Some(cert) = &self.cert {
            let (t0, x0) = (self.t, self.x);
            let guards = self.guards.as_deref();
            let rate = |id: usize, s: f64| input_guard_rates(&ms, guards, id, t0, &x0, s);
            let (len, ok) = cert.certified_length(t0, &x0, h, rate);
            if ok {
                certified = true;
                self.certified_count += 1;
                if len < h {
                    (h, t1, on_knot) = (len, t0 + len, false);
                }
            } else {
                self.uncertified += 1;
            }
        }
        let x1 = ms
            .step_precomputed(self.t, &self.x, h)
            .unwrap_or_else(|| ms.eval(self.t, &self.x, h));
        check_finite(t1, &x1)?;
        let f0 = ms.forcing_at(self.t);
        let f1 = if on_knot {
            ms.forcing_at(t1.next_down())
        } else {
            ms.forcing_at(t1)
        };
        self.record_step(ms, h, t1, x1, (f0, f1), certified);
        Ok(())
    }

    /// Count a closed-form step of length `h` ending at `(t1, x1)`, keep it as the dense
    /// output (with the forcing at its ends, and whether its guards are certified) and move on
    /// to its end.
    pub(super) fn record_step(
        &mut self,
        ms: Arc<ModeSolution<N>>,
        h: f64,
        t1: f64,
        x1: State<N>,
        (f0, f1): (State<N>, State<N>),
        input_certified: bool,
    ) {
        self.work.rhs_evals += 1;
        self.work.accepted_steps += 1;
        self.dense = ExactDense {
            mode: Some(ms),
            t0: self.t,
            h,
            x0: self.x,
            x1,
            f0,
            f1,
            cache: OnceLock::new(),
            scan_step: None,
            guards: self.guards.clone(),
            input_certified,
        };
        self.t = t1;
        self.x = x1;
    }

    /// One step of the certified scan: the longest rung (or, below the lowest rung, the exact
    /// length) over which every watched guard provably has at most one root.
    pub(super) fn step_certified(&mut self, t_stop: f64) -> Result<()> {
        // The mode's data live in the dense output (set at the restart, updated in place
        // here): no reference counting per step.
        let Exact {
            budget,
            uncertified,
            certified_count,
            t,
            x,
            point,
            anchor,
            age,
            work,
            dense,
            ..
        } = self;
        let ExactDense {
            t0: d_t0,
            h: d_h,
            x0: d_x0,
            x1: d_x1,
            scan_step: Some(held),
            ..
        } = dense
        else {
            return Err(Error::InvalidOption {
                name: "restart",
                value: "not called".into(),
                why: "restart the integrator before stepping",
            });
        };
        let fm: &CertifiedMode<N> = &held.mode;
        budget.check_reach(*t, t_stop, fm.h_max)?;
        budget.take(*t)?;
        let (len, certified) = fm.certified_length(*t, point);
        if certified {
            *certified_count += 1;
        } else {
            *uncertified += 1;
        }
        let span = t_stop - *t;
        let rung = if span > len {
            (0..LADDER).rev().find(|&k| fm.ladder[k].0 <= len)
        } else {
            None
        };
        let (h, mut p1) = match rung {
            Some(k) => (fm.ladder[k].0, fm.advance_rung(point, k)),
            None => {
                let h = span.min(len);
                (h, fm.advance(point, h))
            }
        };
        let t1 = if h == span { t_stop } else { *t + h };
        *age += 1;
        if *age >= REFRESH || t1 == t_stop {
            let (t_r, p_r) = &*anchor;
            p1 = fm.refreshed(p_r, t1 - t_r, t1);
            *age = 0;
        }
        let x1 = fm.state(&p1);
        check_finite(t1, &x1)?;
        work.rhs_evals += 1;
        work.accepted_steps += 1;
        (held.p0, held.certified) = (*point, certified);
        (*d_t0, *d_h, *d_x0, *d_x1) = (*t, h, *x, x1);
        *t = t1;
        *x = x1;
        *point = p1;
        Ok(())
    }
}
