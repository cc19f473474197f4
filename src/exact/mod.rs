//! The exact Laplace-interval integrator for piecewise-linear hybrid systems ([`Exact`]).
//!
//! Inside an interval where the mode is fixed the system `dx/dt = A_m x + f_m(t)` is linear, so
//! its solution is known in closed form ([`ModeSolution`]: the modal form, or the matrix
//! exponential of an augmented system where that is ill-conditioned or resonant): the only
//! numerical work is finding the next switching instant.
//!
//! This module owns the stepping ([`Exact`], its certified and generic paths) and the step's
//! solution ([`ExactDense`]); `modal` the closed forms and eigendecompositions; `scan` the
//! certified scan, whose steps each hold at most one root of every watched guard, so the
//! end-point signs decide and two crossings however close are never stepped over;
//! `profile_response` the response to a road profile. Modes the certified scan does not cover fall back to the
//! driver's generic scan at the nominal step `t_n = 0.1 pi / max(highest natural frequency,
//! forcing frequency)`, and are counted ([`Exact::uncertified_steps`]). Grazing is not a
//! crossing. The derivations (the certificate's levels, the ladder of step lengths, Halley
//! refinement, tolerances) are in `docs/exact-integrator.md` in the repository.

mod dense;
pub(crate) mod matrix;
mod modal;
mod profile_response;
mod scan;

pub use scan::{LADDER, MAX_CERTIFIED_TERMS, REFRESH};

use scan::{CertifiedMode, CertifiedPoint, InputCert, Shift};

pub use dense::ExactDense;
use dense::input_guard_rates;

pub use modal::{
    EigenCache, Formulation, FormulationChoice, MAX_FORCING_POWER, MAX_MODAL_CONDITION,
    MIN_RESONANCE_DISTANCE, ModalCache, ModeSolution,
};

use std::sync::{Arc, OnceLock};

use crate::error::{Error, Result};
use crate::integrators::{Budget, DenseOutput, Integrator, Restart, Work, check_finite};
use crate::model::{PiecewiseLinear, State};

/// How the nominal scan step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScanStep {
    /// `fraction * 2 pi / w_max`, where `w_max` is the largest of the mode's natural
    /// frequencies `|lambda_k|` and the forcing's angular frequencies. The paper's choice,
    /// `0.1 pi / w_max`, is `fraction = 0.05` (the default).
    Auto {
        /// Fraction of the shortest period.
        fraction: f64,
    },
    /// A fixed step \[s\].
    Fixed(f64),
}

impl Default for ScanStep {
    fn default() -> Self {
        ScanStep::Auto { fraction: 0.05 }
    }
}

/// The exact integrator. `M` is the system's mode type, `N` the state dimension.
///
/// ```
/// use jounce::{solve, SolveOptions};
/// use jounce::exact::Exact;
/// use jounce::model::vehicle::{HarmonicRoad, Vehicle, presets};
///
/// // The paper's quarter car (the `paper` preset), 2 Hz road of unit amplitude.
/// let road = HarmonicRoad { amplitude: 1.0, freq_hz: 2.0 };
/// let car = Vehicle::<4>::system(&presets::preset("paper")?, road)?;
/// let ivp = car.description().ivp_at_rest(1.0);
/// let sol = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default())?;
/// assert!(sol.events.len() >= 3);
/// # Ok::<(), jounce::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Exact<M, const N: usize> {
    scan: ScanStep,
    budget: Budget,
    choice: FormulationChoice,
    check_model: bool,
    certified: bool,
    modes: Vec<Prepared<M, N>>,
    /// The current mode's closed form (modes without the certified scan).
    current: Option<Arc<ModeSolution<N>>>,
    /// The current mode's nominal step (`None` before the first restart).
    h_nominal: Option<f64>,
    /// Whether the current mode has the certified scan (its data are in `dense`).
    on_certified: bool,
    /// Modal coordinates and phases at `t` (certified scan).
    point: CertifiedPoint<N>,
    /// The point of the last restart: the modal coordinates are refreshed from it.
    anchor: (f64, CertifiedPoint<N>),
    age: usize,
    uncertified: usize,
    certified_count: usize,
    t: f64,
    x: State<N>,
    dense: ExactDense<N>,
    work: Work,
    /// exp(mu_j t) of the current mode's forcing terms at `t`, advanced by rotation over
    /// nominal steps and recomputed every [`PHASE_REFRESH`] steps and at every restart.
    phase: Vec<nalgebra::Complex<f64>>,
    phase_age: usize,
    /// The current mode's guard table (modes with a piecewise-polynomial forcing).
    guards: Option<Arc<GuardTable<N>>>,
    /// The current mode's certificate data (modes in modal form with a piecewise-polynomial
    /// forcing, see [`InputCert`]).
    cert: Option<Arc<InputCert<N>>>,
    /// Eigendecompositions shared with other integrators (see [`Exact::eigen_cache`]).
    eigen: Option<Arc<EigenCache>>,
}

/// Default step budget of one run: 10^9 scan steps (about 20 million periods of the fastest
/// dynamics at the paper's scan step; some minutes of work).
pub const DEFAULT_MAX_STEPS: usize = 1_000_000_000;

/// Nominal steps between fresh evaluations of the forcing phases. The rotation adds about
/// 2 ulps of relative error per step, below the rounding of `omega t` itself for t > 1 s.
pub const PHASE_REFRESH: usize = 8;

impl<M, const N: usize> Default for Exact<M, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M, const N: usize> Exact<M, N> {
    /// The paper's scan step, automatic choice of formulation, model consistency check on.
    pub fn new() -> Self {
        Exact {
            scan: ScanStep::default(),
            budget: Budget::new(DEFAULT_MAX_STEPS),
            choice: FormulationChoice::Auto,
            check_model: true,
            certified: true,
            modes: Vec::new(),
            current: None,
            h_nominal: None,
            on_certified: false,
            point: CertifiedPoint::zero(),
            anchor: (0.0, CertifiedPoint::zero()),
            age: 0,
            uncertified: 0,
            certified_count: 0,
            t: 0.0,
            x: State::<N>::zeros(),
            dense: ExactDense::empty(),
            work: Work::default(),
            phase: Vec::new(),
            phase_age: usize::MAX,
            guards: None,
            cert: None,
            eigen: None,
        }
    }

    /// Take the modes' eigendecompositions from `cache`, and add the ones computed here to
    /// it: integrators of the points of a sweep share one, so that a flow matrix the points
    /// have in common (only the forcing changes) is decomposed once. The results are bit for
    /// bit those without a cache.
    pub fn eigen_cache(mut self, cache: Arc<EigenCache>) -> Self {
        self.eigen = Some(cache);
        self.modes.clear();
        self
    }

    /// Choose the nominal scan step.
    pub fn scan_step(mut self, scan: ScanStep) -> Self {
        self.scan = scan;
        self.modes.clear();
        self
    }

    /// Most scan steps in one run (default [`DEFAULT_MAX_STEPS`]). A run whose scan step is
    /// too short to reach its end time within the budget fails at once, before any work.
    pub fn max_steps(mut self, n: usize) -> Self {
        self.budget = Budget::new(n);
        self
    }

    /// Force a formulation (the default chooses per mode).
    pub fn formulation(mut self, choice: FormulationChoice) -> Self {
        self.choice = choice;
        self.modes.clear();
        self
    }

    /// Use the certified linear-guard scan (the default) or, with `false`, the paper's fixed
    /// scan with the driver's generic guard detection. The certified scan applies to modes in
    /// modal form whose forcing has at most [`MAX_CERTIFIED_TERMS`] harmonic or exponential terms,
    /// and a piecewise-polynomial part (road profiles: certified closed-form steps, see the
    /// module documentation); other modes always use the fixed scan.
    pub fn certified(mut self, on: bool) -> Self {
        self.certified = on;
        self.modes.clear();
        self
    }

    /// Steps of the certified scan on which no certificate could be proved (a guard, its rate
    /// and its curvature all within rounding of zero at once) and the driver's generic scan
    /// was used instead. Counted since creation.
    pub fn uncertified_steps(&self) -> usize {
        self.uncertified
    }

    /// Steps on which every watched guard was proved to have at most one root (the certified
    /// scan's steps, and the certified closed-form steps of modes with a piecewise-polynomial
    /// forcing). Counted since creation; with [`Exact::uncertified_steps`] and the run's step
    /// count it tells how much of a run the guarantee covered (modes outside the certified
    /// scan, such as a wheel in the air, count in neither).
    pub fn certified_steps(&self) -> usize {
        self.certified_count
    }

    /// Skip the check that the model's flow and guards match its matrices.
    pub fn skip_model_check(mut self) -> Self {
        self.check_model = false;
        self
    }

    /// The prepared modes so far, with their closed forms.
    pub fn prepared_modes(&self) -> impl Iterator<Item = (&M, &ModeSolution<N>)> {
        self.modes.iter().map(|p| (&p.mode, p.sol.as_ref()))
    }
}

/// A prepared mode: its closed form and, where it applies, the certified scan's data.
#[derive(Debug, Clone)]
struct Prepared<M, const N: usize> {
    mode: M,
    sol: Arc<ModeSolution<N>>,
    certified_mode: Option<Arc<CertifiedMode<N>>>,
    /// The watched guards by id, for modes with a piecewise-polynomial forcing (their
    /// crossings are refined by Newton on the closed form).
    guards: Option<Arc<GuardTable<N>>>,
    /// The certificate's data for the closed-form steps of a mode in modal form with a
    /// piecewise-polynomial forcing.
    cert: Option<Arc<InputCert<N>>>,
}

/// Linear guards by id (`None`: not watched).
type GuardTable<const N: usize> = Vec<Option<crate::model::LinearGuard<N>>>;

/// What a restart takes from a prepared mode.
enum Next<const N: usize> {
    /// The certified scan's data.
    Fast(Arc<CertifiedMode<N>>),
    /// The closed form and, with a piecewise-polynomial forcing, the guard table and (in
    /// modal form) the certificate's data.
    Closed(
        Arc<ModeSolution<N>>,
        Option<Arc<GuardTable<N>>>,
        Option<Arc<InputCert<N>>>,
    ),
}

impl<M: Copy + PartialEq + std::fmt::Debug, const N: usize> Exact<M, N> {
    /// The closed form of `mode`, prepared on first use.
    pub fn mode_solution<S>(&mut self, sys: &S, mode: M) -> Result<Arc<ModeSolution<N>>>
    where
        S: PiecewiseLinear<N, Mode = M>,
    {
        Ok(self.prepare(sys, mode)?.sol.clone())
    }

    fn prepare<S>(&mut self, sys: &S, mode: M) -> Result<&Prepared<M, N>>
    where
        S: PiecewiseLinear<N, Mode = M>,
    {
        if let Some(i) = self.modes.iter().position(|p| p.mode == mode) {
            return Ok(&self.modes[i]);
        }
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
            let guards: Vec<_> = (0..sys.guard_count())
                .filter(|&g| sys.guard_direction(mode, g).is_some())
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
fn check_coordinates<const N: usize>(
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

impl<S, const N: usize> Integrator<S, N> for Exact<S::Mode, N>
where
    S: PiecewiseLinear<N>,
{
    type Dense = ExactDense<N>;

    fn name(&self) -> &'static str {
        "exact"
    }

    fn validate(&self) -> Result<()> {
        crate::error::nonzero_count("max_steps", self.budget.max_steps)?;
        match self.scan {
            ScanStep::Auto { fraction } if !(fraction.is_finite() && fraction > 0.0) => {
                Err(Error::InvalidOption {
                    name: "scan_step.fraction",
                    value: format!("{fraction}"),
                    why: "must be finite and > 0",
                })
            }
            ScanStep::Fixed(h) if !(h.is_finite() && h > 0.0) => Err(Error::InvalidOption {
                name: "scan_step",
                value: format!("{h}"),
                why: "must be finite and > 0",
            }),
            _ => Ok(()),
        }
    }

    fn restart(&mut self, sys: &S, mode: S::Mode, t: f64, x: State<N>, why: Restart) -> Result<()> {
        check_finite(t, &x)?;
        self.budget.restart(why == Restart::Initial);
        let prepared = self.prepare(sys, mode)?;
        let h_nominal = prepared.sol.h_nominal;
        // A mode with the certified scan: one reference count taken, and the old step's one
        // given back: the mode's data are held by the dense output alone.
        let next = match &prepared.certified_mode {
            Some(fm) => Next::Fast(fm.clone()),
            None => Next::Closed(
                prepared.sol.clone(),
                prepared.guards.clone(),
                prepared.cert.clone(),
            ),
        };
        let carried = match &next {
            Next::Fast(fm) => self.carried(fm, t, &x, why),
            Next::Closed(..) => None,
        };
        self.h_nominal = Some(h_nominal);
        self.t = t;
        self.x = x;
        let (ms, guards, cert) = match next {
            Next::Closed(ms, guards, cert) => (ms, guards, cert),
            Next::Fast(fm) => {
                self.point = match carried {
                    Some(y) => fm.point_y(t, &y),
                    None => fm.point(t, &x),
                };
                self.anchor = (t, self.point);
                self.age = 0;
                self.dense = ExactDense::certified_step(fm, t, 0.0, (x, x), self.point, true);
                self.on_certified = true;
                (self.current, self.guards, self.cert) = (None, None, None);
                return Ok(());
            }
        };
        self.guards = guards;
        self.cert = cert;
        self.on_certified = false;
        let f = ms.forcing_at(t);
        self.dense = ExactDense {
            mode: Some(ms.clone()),
            t0: t,
            h: 0.0,
            x0: x,
            x1: x,
            f0: f,
            f1: f,
            cache: OnceLock::new(),
            scan_step: None,
            guards: None,
            input_certified: false,
        };
        self.current = Some(ms);
        self.phase_age = usize::MAX;
        Ok(())
    }

    fn step(&mut self, sys: &S, mode: S::Mode, t_stop: f64) -> Result<()> {
        if self.on_certified {
            return self.step_certified(t_stop);
        }
        let ms = self.current.clone().ok_or_else(|| Error::InvalidOption {
            name: "restart",
            value: "not called".into(),
            why: "restart the integrator before stepping",
        })?;
        let knot = sys.next_breakpoint(mode, self.t).filter(|&b| b < t_stop);
        if ms.has_input() {
            return self.step_input(ms, t_stop, knot);
        }
        self.budget.check_reach(self.t, t_stop, ms.h_nominal)?;
        self.budget.take(self.t)?;
        // A flow with no piecewise input may still have watched guards with one (the road
        // under a lifted wheel): the step ends on the guards' next knot too, so that the scan
        // sees the guard's kinks as every integrator does.
        let t_stop = match knot {
            Some(b) if b > self.t => b,
            _ => t_stop,
        };
        let span = t_stop - self.t;
        let nominal = self.t + 1.000001 * ms.h_nominal < t_stop;
        let (h, (x1, f0, f1)) = if nominal {
            if self.phase_age >= PHASE_REFRESH {
                self.phase = ms.phases(self.t);
                self.phase_age = 0;
            }
            self.phase_age += 1;
            (
                ms.h_nominal,
                ms.step_nominal_phased(self.t, &self.x, &mut self.phase),
            )
        } else {
            (
                span,
                (
                    ms.eval(self.t, &self.x, span),
                    ms.forcing_at(self.t),
                    ms.forcing_at(t_stop),
                ),
            )
        };
        let t1 = if nominal { self.t + h } else { t_stop };
        check_finite(t1, &x1)?;
        self.record_step(ms, h, t1, x1, (f0, f1), false);
        Ok(())
    }

    fn t(&self) -> f64 {
        self.t
    }
    fn state(&self) -> &State<N> {
        &self.x
    }
    fn dense(&self) -> &Self::Dense {
        &self.dense
    }
    fn work(&self) -> Work {
        self.work
    }
    fn suggested_time_tol(&self) -> Option<f64> {
        self.h_nominal.map(|h| 1e-15 * h)
    }
}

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
    fn carried(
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
    fn step_input(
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
    fn record_step(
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
    fn step_certified(&mut self, t_stop: f64) -> Result<()> {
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

#[cfg(test)]
mod tests {
    use super::check_coordinates;
    use crate::model::Coordinates;
    use nalgebra::SMatrix;

    /// A quarter car's matrix in relative coordinates `(zb, zb - zw, vb, vb - vw)`.
    fn car() -> (SMatrix<f64, 4, 4>, Coordinates<4>) {
        let (mb, mw, k, kt, c) = (400.0, 45.0, 22000.0, 190000.0, 1500.0);
        #[rustfmt::skip]
        let a = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -k / mb, k / mb, -c / mb, c / mb,
            k / mw, -(k + kt) / mw, c / mw, -c / mw,
        ]);
        #[rustfmt::skip]
        let p = SMatrix::<f64, 4, 4>::from_row_slice(&[
            1.0, 0.0, 0.0, 0.0,
            1.0, -1.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 1.0, -1.0,
        ]);
        #[rustfmt::skip]
        let rel = SMatrix::<f64, 4, 4>::from_row_slice(&[
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, -k / mb, 0.0, -c / mb,
            kt / mw, -k / mb - k / mw - kt / mw, 0.0, -c / mb - c / mw,
        ]);
        (
            a,
            Coordinates {
                t: p,
                t_inv: p,
                matrix: rel,
            },
        )
    }

    /// Coordinates that describe the mode are accepted; a matrix that is not the mode's
    /// (a tyre rate 1e-6 off), a `T^-1` that is not `T`'s inverse, or a NaN are refused
    /// naming the mode and what is wrong.
    #[test]
    fn coordinates_that_do_not_describe_the_mode_are_refused() {
        let (a, good) = car();
        assert!(check_coordinates(&a, &good, "m").is_ok());
        let mut off = good.clone();
        off.matrix[(3, 0)] *= 1.0 + 1e-6;
        let mut inverse = good.clone();
        inverse.t_inv[(1, 0)] = 0.5;
        let mut nan = good.clone();
        nan.matrix[(2, 1)] = f64::NAN;
        for (c, what) in [
            (off, "differs from the mode's matrix"),
            (inverse, "is not the identity"),
            (nan, "differs from the mode's matrix"),
        ] {
            let e = check_coordinates(&a, &c, "m").unwrap_err().to_string();
            assert!(e.contains("mode m") && e.contains(what), "{e}");
        }
    }
}
