//! Ride analysis of vehicles on roads: ISO 2631-1 weighted acceleration (the weighting filter
//! appended to the state, [`Weighted`], so the exact integrator solves it in closed form with
//! the car), weighted r.m.s., VDV and crest factor, suspension travel, dynamic tyre load, time
//! on the stops and in the air, and Welch power spectral densities ([`Welch`]).
//!
//! The r.m.s. values are trapezoidal means over a uniform grid of the exact solution (`dt`,
//! 1 ms by default); the fractions of time in a regime come from the event log (exact); peaks
//! are those of the continuous solution (turning points located between grid rows).

use nalgebra::{DMatrix, DVector};
use rustfft::FftPlanner;

use super::weighting::Weighting;
use crate::error::{Error, Result};
use crate::events::Observer;
use crate::exact::{Exact, ScanStep};
use crate::integrators::Method;
use crate::model::Ivp;
use crate::model::declared::Declared;
use crate::model::vehicle::{ElementKind, ElementSignals, Vehicle, VehicleMode};
use crate::model::{PiecewiseLinear, State};
use crate::solution::SaveAt;
use crate::solve::{MethodSettings, SolveOptions, solve_method};

pub use super::weighted::{Weighted, head};
pub use super::welch::Welch;

mod metrics;
mod observer;
mod rotation;

use observer::RideObserver;

/// Receives every grid row of a ride run (see [`ride_history_names`]).
pub type HistorySink<'a> = dyn FnMut(&[f64]) -> Result<()> + 'a;

/// One line of a ride report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Metric {
    /// Name (`<point>.acc.wk.rms`, `<element>.travel.rms`, ...).
    pub name: String,
    /// Value.
    pub value: f64,
    /// Unit.
    pub unit: &'static str,
    /// What it is.
    pub description: String,
}

/// Options of [`ride`].
#[derive(Debug, Clone, PartialEq)]
pub struct RideOptions {
    /// The body point whose vertical acceleration is weighted (`<body>` or
    /// `<body>.<point>`; default: the heaviest body).
    pub point: Option<String>,
    /// The weighting (default `Wk`, vertical).
    pub weighting: Weighting,
    /// Spacing of the grid the r.m.s. values, the VDV and the spectra use \[s\].
    pub dt: f64,
    /// Welch segment length in samples (a power of two, at least 64).
    pub segment: usize,
    /// The integrator (default: exact).
    pub method: Method,
    /// The first `settle` seconds are left out of every metric and spectrum (the time
    /// history keeps them) \[s\]; default 0.
    pub settle: f64,
    /// Also weight the pitch and roll of the weighted point's body with `We` and report the
    /// vibration total value (one more run per rotation); default false.
    pub rotational: bool,
    /// Most integrator steps of each run (`None`: [`default_max_steps`] of the run's
    /// length).
    pub max_steps: Option<usize>,
}

/// Integrator steps per simulated second a ride's budget allows by default: ten times what
/// RK45 at rtol 1e-10 takes over an ISO 8608 class C road at 20 m/s (about 4,500 per second,
/// every knot of the profile ending a step), and over a hundred times the exact integrator's
/// (about 400 per second there: one step per knot).
pub const RIDE_STEPS_PER_SECOND: f64 = 50_000.0;

/// The step budget of a ride of `t_end` seconds when none is given: [`RIDE_STEPS_PER_SECOND`]
/// of it, and at least the integrators' own default of 1,000,000 (a 5 km ride at 20 m/s
/// takes RK45 about 1.1 million steps).
pub fn default_max_steps(t_end: f64) -> usize {
    (RIDE_STEPS_PER_SECOND * t_end).ceil().clamp(1e6, 1e12) as usize
}

impl Default for RideOptions {
    fn default() -> Self {
        RideOptions {
            point: None,
            weighting: Weighting::Wk,
            dt: 1e-3,
            segment: 8192,
            method: Method::Exact,
            settle: 0.0,
            rotational: false,
            max_steps: None,
        }
    }
}

/// Up to this many modes, [`ride`] takes its scan step as the shortest nominal step over all
/// of the model's modes.
pub const MAX_SCAN_MODES: usize = 1024;

/// Most grid samples of one ride run (a 1 ms grid over 10,000 s).
pub const MAX_RIDE_SAMPLES: f64 = 1e7;

/// The result of [`ride`].
#[derive(Debug, Clone)]
pub struct RideReport {
    /// The metrics, in a fixed order.
    pub metrics: Vec<Metric>,
    /// Names and units of the signals of `psd`.
    pub psd_signals: Vec<(String, &'static str)>,
    /// Frequencies \[Hz\] and the Welch PSD of each signal (empty when the run is shorter
    /// than one segment).
    pub psd: Option<(Vec<f64>, Vec<Vec<f64>>)>,
    /// Welch segments averaged.
    pub psd_segments: usize,
    /// Events of the run.
    pub events: usize,
}

/// The weighted vertical acceleration at a body point of `car` over `[0, t_end]` from rest,
/// and the ride metrics listed in the module docs. `history`, when given, receives every grid
/// row: time, then the values named by [`ride_history_names`].
pub fn ride<'h, const N: usize, const M: usize>(
    car: &Declared<Vehicle<N>, N>,
    t_end: f64,
    opts: &RideOptions,
    mut history: Option<&'h mut HistorySink<'h>>,
) -> Result<RideReport> {
    check_options(t_end, opts)?;
    let v = car.description();
    let point = point_name(v, opts);
    let j = v.point(&point)?;
    let n = N / 2;
    let mut row = State::<N>::zeros();
    for (i, ji) in j.iter().enumerate() {
        row[n + i] = *ji;
    }
    let w = Weighted::<_, N, M>::new(car, row, opts.weighting)?;
    let ivp_n = v.ivp_at_rest(t_end);
    // At rest on the road as it is at the start (each track at its delay), the weighting
    // filter at rest too: no acceleration yet.
    let (rest, rest_mode) = rest_on_road(car, 0.0)?;
    let mut x0 = State::<M>::zeros();
    x0.fixed_rows_mut::<N>(0).copy_from(&rest);
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0,
        mode: rest_mode,
    };
    let solve_opts = SolveOptions {
        dense: false,
        save_at: Some(SaveAt::Every(opts.dt)),
        keep_samples: false,
        keep_events: false,
        ..SolveOptions::default()
    };
    let mut obs = RideObserver::new(&w, v, opts, history.take())?;
    let settings = MethodSettings {
        scan_step: match opts.method {
            Method::Exact => Some(ScanStep::Fixed(scan_step(car, ivp_n.mode)?)),
            Method::Rk45 { .. } => None,
        },
        max_steps: Some(opts.max_steps.unwrap_or_else(|| default_max_steps(t_end))),
        ..MethodSettings::default()
    };
    let sol = solve_method(&w, opts.method, &settings, &ivp, &solve_opts, &mut obs)?;
    finished(&sol)?;
    let t_final = sol.t_final;
    if let Some(m) = obs.last_mode {
        obs.add_regime_time(m, t_final);
    }
    let wk = opts.weighting.name();
    let mut metrics = metrics::metrics(v, &obs, &point, opts, t_final);
    if opts.rotational {
        let vertical = obs.accw.rms(opts.dt);
        let run = |row: State<N>| -> Result<(f64, f64)> {
            let w = Weighted::<_, N, M>::new(car, row, Weighting::We)?;
            let mut o = rotation::RotationObserver::new(&w, opts);
            finished(&solve_method(
                &w,
                opts.method,
                &settings,
                &ivp,
                &solve_opts,
                &mut o,
            )?)?;
            Ok(o.finish())
        };
        metrics.extend(rotation::metrics(v, &point, vertical, run)?);
    }
    Ok(RideReport {
        metrics,
        psd_signals: vec![
            (format!("{point}.acc"), "(m/s^2)^2/Hz"),
            (format!("{point}.acc.{wk}"), "(m/s^2)^2/Hz"),
        ],
        psd: obs.welch.finish(),
        psd_segments: obs.welch.segments(),
        events: obs.events,
    })
}

/// An error unless the ride's run `sol` reached its end.
fn finished<const M: usize>(sol: &crate::Solution<VehicleMode, M>) -> Result<()> {
    if matches!(sol.stop, crate::StopReason::Finished) {
        Ok(())
    } else {
        Err(Error::RunStopped {
            what: "ride",
            t: sol.t_final,
            reason: format!("{}", sol.stop),
        })
    }
}

/// The options of a ride of `t_end` seconds: sample spacing, length, settling time.
fn check_options(t_end: f64, opts: &RideOptions) -> Result<()> {
    if !(opts.dt.is_finite() && opts.dt > 0.0) {
        return Err(Error::InvalidOption {
            name: "dt",
            value: format!("{}", opts.dt),
            why: "the sample spacing must be finite and > 0 [s]",
        });
    }
    if !(t_end.is_finite() && t_end > 0.0) || t_end / opts.dt > MAX_RIDE_SAMPLES {
        return Err(Error::InvalidOption {
            name: "duration",
            value: format!("{t_end}"),
            why: "the run must be finite, > 0 s and at most 1e7 samples of dt long",
        });
    }
    if let Some(n) = opts.max_steps {
        crate::error::nonzero_count("max_steps", n)?;
    }
    if !(opts.settle.is_finite() && opts.settle >= 0.0 && opts.settle < t_end) {
        return Err(Error::InvalidOption {
            name: "settle",
            value: format!("{}", opts.settle),
            why: "the settling time must be finite, >= 0 and shorter than the run [s]",
        });
    }
    Ok(())
}

/// The exact integrator's scan step for a ride: the filter's poles touch no guard, so the
/// model's own nominal step, the shortest over its modes (all of them up to
/// [`MAX_SCAN_MODES`]; beyond, a quarter of the starting mode's).
fn scan_step<const N: usize>(car: &Declared<Vehicle<N>, N>, start: VehicleMode) -> Result<f64> {
    let mut probe = Exact::<VehicleMode, N>::new();
    let modes = crate::model::Declare::mode_count(car.description());
    Ok(if modes <= MAX_SCAN_MODES {
        let mut h = f64::INFINITY;
        for m in 0..modes {
            h = h.min(probe.mode_solution(car, VehicleMode(m as u32))?.h_nominal);
        }
        h
    } else {
        0.25 * probe.mode_solution(car, start)?.h_nominal
    })
}

/// Most rounds of [`rest_on_road`] (each settles the regimes of the previous one's rest).
const REST_ROUNDS: usize = 8;

/// The static equilibrium of `car` on the road as it is at `t`: every track's height at its
/// wheelbase delay held still (its rate left out), velocities zero, positions solving
/// `A_m x + f_m(t) = 0` in the mode `m` that holds at the answer (stops engaged, tyres off the
/// road; settled within a few rounds). On a flat road at height zero this is the state zero.
/// Refused when no equilibrium exists (a body no spring holds) or the regimes do not settle.
pub fn rest_on_road<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    t: f64,
) -> Result<(State<N>, VehicleMode)> {
    let v = car.description();
    let holds = |e: &crate::model::vehicle::ElementSpec| {
        matches!(
            e.kind,
            ElementKind::Friction | ElementKind::Skyhook | ElementKind::Groundhook
        )
    };
    if v.spec().elements.iter().any(holds) {
        // Friction holds any state of its static band, and a skyhook or groundhook (a damper,
        // with no force at rest) holds its point still; the rest taken is the one without
        // them (as the static equilibrium under gravity is), where they hold with no force.
        let mut spec = v.spec().clone();
        spec.elements.retain(|e| !holds(e));
        let free = Vehicle::<N>::system(&spec, v.road().clone())?;
        let (x, _) = rest_on_road(&free, t)?;
        return Ok((x, v.mode_at(t, &x)));
    }
    let n = N / 2;
    // First guess: every vertical degree of freedom at the tracks' mean height (the
    // equilibrium itself for a quarter car), so that the tyres start in contact.
    let tracks = v.spec().tracks.len();
    let mean = (0..tracks).map(|k| v.track(k, t).0).sum::<f64>() / tracks.max(1) as f64;
    let mut x = State::<N>::zeros();
    for (i, name) in v.dof_names().iter().enumerate() {
        if name.ends_with(".z") {
            x[i] = mean;
        }
    }
    let mut mode = v.mode_at(t, &x);
    for _ in 0..REST_ROUNDS {
        let a = car.matrix(mode);
        // The forcing with the road held at its height: the rate of every track's road
        // (through a tyre's damping) taken out.
        let mut fs = car.forcing(mode).eval(t);
        for k in 0..tracks {
            fs -= v.road_input(mode, k).1 * v.track(k, t).1;
        }
        if fs.iter().all(|&c| c == 0.0) {
            return Ok((State::<N>::zeros(), v.mode_at(t, &State::<N>::zeros())));
        }
        // The acceleration rows: A21 p + f2 = 0 (the velocity rows hold with v = 0).
        let a21 = DMatrix::<f64>::from_fn(n, n, |i, j| a[(n + i, j)]);
        let f2 = DVector::<f64>::from_fn(n, |i, _| -fs[n + i]);
        let p = a21.lu().solve(&f2).ok_or_else(|| Error::InvalidOption {
            name: "road",
            value: "the road's height at the start".into(),
            why: "the car cannot rest on it: a body is held by no spring",
        })?;
        for i in 0..n {
            x[i] = p[i];
        }
        if x.iter().any(|c| !c.is_finite()) {
            return Err(Error::InvalidOption {
                name: "road",
                value: "the road's height at the start".into(),
                why: "the car has no finite equilibrium on it",
            });
        }
        let next = v.mode_at(t, &x);
        if next == mode {
            return Ok((x, mode));
        }
        mode = next;
    }
    Err(Error::InvalidOption {
        name: "road",
        value: "the road's height at the start".into(),
        why: "the car's regimes at rest on it do not settle (a stop or a tyre on its edge)",
    })
}

/// The columns `history` receives from [`ride`] after the time: the point's acceleration,
/// its weighted acceleration, then every element's force \[N\], every track's road height
/// \[m\], every element's travel (extension from static, \[m\]) and its rate \[m/s\], with
/// units.
pub fn ride_history_names<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    opts: &RideOptions,
) -> Vec<(String, &'static str)> {
    let v = car.description();
    let point = point_name(v, opts);
    let mut names = vec![
        ("t".to_string(), "s"),
        (format!("{point}.acc"), "m/s^2"),
        (format!("{point}.acc.{}", opts.weighting.name()), "m/s^2"),
    ];
    names.extend(
        v.element_names()
            .iter()
            .map(|e| (format!("{e}.force"), "N")),
    );
    names.extend(
        v.spec()
            .tracks
            .iter()
            .map(|t| (format!("road.{}", t.name), "m")),
    );
    names.extend(
        v.element_names()
            .iter()
            .map(|e| (format!("{e}.travel"), "m")),
    );
    names.extend(
        v.element_names()
            .iter()
            .map(|e| (format!("{e}.velocity"), "m/s")),
    );
    names
}

/// The weighted point: the option's, else the first seat (where ISO 2631-1 measures), else
/// the heaviest body (the sprung mass, where comfort is felt; the first such body when several
/// weigh the same).
fn point_name<const N: usize>(v: &Vehicle<N>, opts: &RideOptions) -> String {
    opts.point.clone().unwrap_or_else(|| {
        let spec = v.spec();
        if let Some(seat) = (spec.elements.iter()).find(|e| e.kind == ElementKind::Seat) {
            return seat.name.clone();
        }
        let bodies = &spec.bodies;
        let heaviest = bodies
            .iter()
            .enumerate()
            .fold(0, |k, (i, b)| if b.mass > bodies[k].mass { i } else { k });
        bodies[heaviest].name.clone()
    })
}
