//! Preparing a mode for the exact integrator: its closed form (from the cache or built), the
//! certified scan's data for it, and the checks that the model's coordinates and matrices
//! describe the mode they are given for.

use super::*;

impl<M: Copy + PartialEq + std::fmt::Debug, const N: usize> Exact<M, N> {
    /// The closed form of `mode`, prepared on first use.
    pub fn mode_solution<S>(&mut self, sys: &S, mode: M) -> Result<Arc<ModeSolution<N>>>
    where
        S: PiecewiseLinear<N, Mode = M>,
    {
        Ok(self.prepare(sys, mode)?.sol.clone())
    }

    pub(super) fn prepare<S>(&mut self, sys: &S, mode: M) -> Result<&Prepared<M, N>>
    where
        S: PiecewiseLinear<N, Mode = M>,
    {
        if let Some(i) = self.modes.iter().position(|p| p.mode == mode) {
            return Ok(&self.modes[i]);
        }
        sys.check_linear(mode)?;
        let label = format!("{mode:?}");
        let a = sys.matrix(mode);
        let forcing = sys.forcing(mode);
        let coords = sys.coordinates(mode);
        if self.check_model {
            check_consistency(sys, mode, &a, &forcing, &label)?;
        }
        if let Some(c) = &coords {
            check_coordinates(&a, c, &label)?;
        }
        let scan = self.scan;
        // The time scale of a mode: its eigenvalues and forcing, and the time terms of its
        // watched guards (a road under a lifted wheel). A mode with none (free flight with
        // no road) borrows the shortest nominal step of the modes prepared before it.
        let w_guard = (0..sys.guard_count())
            .filter(|&g| sys.guard_direction(mode, g).is_some())
            .map(|g| sys.linear_guard(mode, g).time.max_frequency())
            .fold(0.0, f64::max);
        let borrowed = self
            .modes
            .iter()
            .map(|p| p.sol.h_nominal)
            .fold(f64::INFINITY, f64::min);
        let ms = ModeSolution::in_coordinates(
            a,
            coords.as_ref(),
            forcing,
            self.choice,
            move |w| match scan {
                ScanStep::Auto { fraction } => {
                    let w = w.max(w_guard);
                    if w > 0.0 {
                        fraction * 2.0 * std::f64::consts::PI / w
                    } else {
                        borrowed
                    }
                }
                ScanStep::Fixed(h) => h,
            },
            &label,
            self.eigen.as_deref(),
        )?;
        let (certified_mode, cert) = if self.certified {
            // (a clock is fired at its instants, not scanned: nothing to certify)
            let guards: Vec<_> = (0..sys.guard_count())
                .filter(|&g| {
                    sys.guard_direction(mode, g).is_some()
                        && sys.clock_instant(mode, g, 0.0).is_none()
                })
                .map(|g| (g, sys.linear_guard(mode, g)))
                .collect();
            (
                ms.certified_mode(&guards).map(Arc::new),
                ms.input_cert(&guards).map(Arc::new),
            )
        } else {
            (None, None)
        };
        let guards = ms.has_input().then(|| {
            Arc::new(
                (0..sys.guard_count())
                    .map(|g| {
                        sys.guard_direction(mode, g)
                            .map(|_| sys.linear_guard(mode, g))
                    })
                    .collect(),
            )
        });
        self.modes.push(Prepared {
            mode,
            sol: Arc::new(ms),
            certified_mode,
            guards,
            cert,
        });
        Ok(self.modes.last().expect("just pushed"))
    }
}

/// Refuse coordinates that do not describe the mode: `T T^-1` must be the identity and
/// `T A' T^-1` the mode's matrix, each to rounding of the entries it is summed from (`A`
/// holds its soft entries only to `eps` of the stiff ones in the same row, which is why the
/// model gave `A'`).
pub(super) fn check_coordinates<const N: usize>(
    a: &nalgebra::SMatrix<f64, N, N>,
    c: &crate::model::Coordinates<N>,
    label: &str,
) -> Result<()> {
    let abs = |m: &nalgebra::SMatrix<f64, N, N>| m.map(f64::abs);
    let id = c.t * c.t_inv;
    let id_scale = abs(&c.t) * abs(&c.t_inv);
    let back = c.t * c.matrix * c.t_inv;
    let back_scale = abs(&c.t) * abs(&c.matrix) * abs(&c.t_inv);
    let tol = 64.0 * N as f64 * f64::EPSILON;
    for i in 0..N {
        // rounding is relative to the largest entry of the row it is formed in
        let row = |m: &nalgebra::SMatrix<f64, N, N>| (0..N).map(|j| m[(i, j)]).fold(0.0, f64::max);
        let (id_row, back_row) = (row(&id_scale), row(&back_scale).max(row(&abs(a))));
        for j in 0..N {
            let want = if i == j { 1.0 } else { 0.0 };
            // NaN entries fail too
            let ok_id = (id[(i, j)] - want).abs() <= tol * id_row;
            let ok_a = (back[(i, j)] - a[(i, j)]).abs() <= tol * back_row;
            let (bad_id, bad_a) = (!ok_id, !ok_a);
            if bad_id || bad_a {
                return Err(Error::InvalidModel {
                    field: format!("mode {label}"),
                    why: format!(
                        "the model's coordinates do not describe the mode ({} at row {i}, column {j})",
                        if bad_id {
                            "T T^-1 is not the identity"
                        } else {
                            "T A' T^-1 differs from the mode's matrix"
                        }
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Probe the flow and the guards at a few points and compare with the linear description.
fn check_consistency<S: PiecewiseLinear<N>, const N: usize>(
    sys: &S,
    mode: S::Mode,
    a: &nalgebra::SMatrix<f64, N, N>,
    forcing: &crate::model::Forcing<N>,
    label: &str,
) -> Result<()> {
    let mut worst_flow: f64 = 0.0;
    let mut worst_guard: f64 = 0.0;
    for p in 0..3 {
        let t = 0.37 + 0.71 * p as f64;
        let x =
            State::<N>::from_fn(|i, _| ((i + 1) as f64 * (1.3 + p as f64)).sin() + 0.1 * p as f64);
        let f_lin = a * x + forcing.eval(t);
        let f_sys = sys.flow(mode, t, &x);
        let scale = f_lin.amax().max(f_sys.amax()).max(1e-300);
        worst_flow = worst_flow.max((f_lin - f_sys).amax() / scale);
        for g in 0..sys.guard_count() {
            if sys.guard_direction(mode, g).is_none() {
                continue;
            }
            let lg = sys.linear_guard(mode, g);
            let (gl, gs) = (lg.eval(t, &x), sys.guard(mode, g, t, &x));
            let scale = gl
                .abs()
                .max(gs.abs())
                .max(lg.c.amax())
                .max(lg.d.abs())
                .max(1e-300);
            worst_guard = worst_guard.max((gl - gs).abs() / scale);
        }
    }
    if worst_flow.is_nan() || worst_flow > 1e-10 {
        return Err(Error::InconsistentModel {
            mode: label.into(),
            what: "flow",
            mismatch: worst_flow,
        });
    }
    if worst_guard.is_nan() || worst_guard > 1e-10 {
        return Err(Error::InconsistentModel {
            mode: label.into(),
            what: "guard",
            mismatch: worst_guard,
        });
    }
    Ok(())
}
