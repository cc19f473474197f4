//! The exact Laplace-interval integrator for piecewise-linear hybrid systems ([`Exact`]).
//!
//! Inside an interval where the mode is fixed the system `dx/dt = A_m x + f_m(t)` is linear, so
//! its solution is known in closed form ([`ModeSolution`]: the modal form, or the matrix
//! exponential of an augmented system where that is ill-conditioned or resonant): the only
//! numerical work is finding the next switching instant.
//!
//! This module owns the integrator ([`Exact`] and its step interface); `prepare` a mode's
//! closed form and checks, `step` the certified step, `dense` the step's solution
//! ([`ExactDense`]); `modal` the closed forms and eigendecompositions; `scan` the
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
mod prepare;
mod profile_response;
mod scan;
mod step;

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
/// It prepares each mode on first use and keeps it; on a road, each prepared mode also learns
/// the offsets inside a step at which grid rows recur (`DenseOutput::eval_row`; see
/// `docs/exact-integrator.md`). A run on a fresh integrator is reproducible bit for bit; an
/// integrator reused for another run, or cloned (the clones share the prepared modes), starts
/// with the offsets learnt before, so that the later run's grid rows may differ from a fresh
/// integrator's in the last bits (they agree to rounding; the steps and events do not depend
/// on it).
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
        if nominal && !ms.nominal_step_ok() {
            return Err(modal::overflow(&format!("{mode:?}")));
        }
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

#[cfg(test)]
mod tests {
    use super::prepare::check_coordinates;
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
