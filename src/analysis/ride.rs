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
use crate::integrators::Dopri5;
use crate::integrators::Method;
use crate::model::Ivp;
use crate::model::declared::Declared;
use crate::model::vehicle::{ElementKind, Vehicle, VehicleMode};
use crate::model::{PiecewiseLinear, State};
use crate::solution::SaveAt;
use crate::solve::{SolveOptions, solve_observed};

pub use super::weighted::{Weighted, head};
pub use super::welch::Welch;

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

/// Running sums of a signal on a uniform grid (trapezoidal weights).
#[derive(Debug, Clone, Default)]
struct Accum {
    sum2: f64,
    sum4: f64,
    /// Largest absolute value on the grid.
    peak: f64,
    /// Largest absolute value of the continuous signal (step ends, turning points).
    cpeak: f64,
    first: Option<f64>,
    last: f64,
    n: usize,
}

impl Accum {
    fn push(&mut self, v: f64) {
        if self.first.is_none() {
            self.first = Some(v);
        }
        self.sum2 += v * v;
        self.sum4 += v.powi(4);
        self.peak = self.peak.max(v.abs());
        self.cpeak = self.cpeak.max(v.abs());
        self.last = v;
        self.n += 1;
    }
    /// Trapezoidal `integral v^2 dt` and `integral v^4 dt`.
    fn integrals(&self, dt: f64) -> (f64, f64) {
        let f = self.first.unwrap_or(0.0);
        let l = self.last;
        (
            (self.sum2 - 0.5 * (f * f + l * l)) * dt,
            (self.sum4 - 0.5 * (f.powi(4) + l.powi(4))) * dt,
        )
    }
    /// `sqrt(integral v^2 dt / T)` over the grid's span `T = (n - 1) dt`.
    fn rms(&self, dt: f64) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        (self.integrals(dt).0 / ((self.n - 1) as f64 * dt))
            .max(0.0)
            .sqrt()
    }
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
    if !(opts.settle.is_finite() && opts.settle >= 0.0 && opts.settle < t_end) {
        return Err(Error::InvalidOption {
            name: "settle",
            value: format!("{}", opts.settle),
            why: "the settling time must be finite, >= 0 and shorter than the run [s]",
        });
    }
    let v = car.description();
    let point = point_name(v, opts);
    let j = v.point(&point)?;
    let n = N / 2;
    let mut row = State::<N>::zeros();
    for (i, ji) in j.iter().enumerate() {
        row[n + i] = *ji;
    }
    let w = Weighted::<_, N, M>::new(car, row, opts.weighting)?;
    // The filter's poles touch no guard: scan at the model's own nominal step, the shortest
    // over its modes (all of them up to MAX_SCAN_MODES; beyond, a quarter of the start mode's).
    let ivp_n = v.ivp_at_rest(t_end);
    let scan_step = || -> Result<f64> {
        let mut probe = Exact::<VehicleMode, N>::new();
        let modes = crate::model::Declare::mode_count(v);
        Ok(if modes <= MAX_SCAN_MODES {
            let mut h = f64::INFINITY;
            for m in 0..modes {
                h = h.min(probe.mode_solution(car, VehicleMode(m as u32))?.h_nominal);
            }
            h
        } else {
            0.25 * probe.mode_solution(car, ivp_n.mode)?.h_nominal
        })
    };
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
    let kinds: Vec<ElementKind> = (0..v.element_names().len())
        .map(|e| v.element_kind(e))
        .collect();
    let static_f = v.static_forces();
    let mut obs = RideObserver {
        w: &w,
        dt: opts.dt,
        next_k: 0,
        acc: Accum::default(),
        accw: Accum::default(),
        travel: vec![Accum::default(); kinds.len()],
        load: vec![Accum::default(); kinds.len()],
        road: vec![Accum::default(); v.spec().tracks.len()],
        regime_time: (0..kinds.len())
            .map(|e| vec![0.0; v.regime_names(e).len()])
            .collect(),
        last_t: 0.0,
        last_mode: None,
        static_f: static_f.clone(),
        welch: Welch::new(2, opts.segment, opts.dt)?,
        planner: FftPlanner::new(),
        history: history.take(),
        row_buf: Vec::new(),
        events: 0,
        settle: opts.settle,
        span_buf: Default::default(),
    };
    let sol = match opts.method {
        Method::Exact => {
            let mut ex = Exact::<VehicleMode, M>::new().scan_step(ScanStep::Fixed(scan_step()?));
            solve_observed(&w, &mut ex, &ivp, &solve_opts, &mut obs)?
        }
        Method::Rk45 { rtol, atol } => {
            let mut rk45 = Dopri5::new().tolerances(rtol, atol);
            solve_observed(&w, &mut rk45, &ivp, &solve_opts, &mut obs)?
        }
    };
    if !matches!(sol.stop, crate::StopReason::Finished) {
        return Err(Error::RunStopped {
            what: "ride",
            t: sol.t_final,
            reason: format!("{}", sol.stop),
        });
    }
    let t_final = sol.t_final;
    if let Some(m) = obs.last_mode {
        obs.add_regime_time(m, t_final);
    }
    let dt = opts.dt;
    let dur = t_final - opts.settle;
    let wk = opts.weighting.name();
    let mut metrics = vec![
        metric(
            "duration",
            dur,
            "s",
            "time the metrics cover: the run after the settling time",
        ),
        metric(
            "settle",
            opts.settle,
            "s",
            "time at the start of the run (any lead-in included) left out of every metric and spectrum",
        ),
        metric(
            &format!("{point}.acc.rms"),
            obs.acc.rms(dt),
            "m/s^2",
            "r.m.s. vertical acceleration of the point, unweighted",
        ),
        metric(
            &format!("{point}.acc.{wk}.rms"),
            obs.accw.rms(dt),
            "m/s^2",
            "r.m.s. frequency-weighted vertical acceleration (ISO 2631-1)",
        ),
        metric(
            &format!("{point}.acc.{wk}.vdv"),
            obs.accw.integrals(dt).1.max(0.0).powf(0.25),
            "m/s^1.75",
            "vibration dose value of the weighted acceleration, (integral a_w^4 dt)^(1/4)",
        ),
        metric(
            &format!("{point}.acc.{wk}.peak"),
            obs.accw.cpeak,
            "m/s^2",
            "largest absolute weighted acceleration of the continuous solution (turning points located between the grid rows)",
        ),
        metric(
            &format!("{point}.acc.{wk}.peak_grid"),
            obs.accw.peak,
            "m/s^2",
            "largest absolute weighted acceleration on the output grid",
        ),
        metric(
            &format!("{point}.acc.{wk}.crest"),
            obs.accw.cpeak / obs.accw.rms(dt),
            "-",
            "crest factor: continuous peak over r.m.s. of the weighted acceleration",
        ),
    ];
    for (e, name) in v.element_names().iter().enumerate() {
        let time = &obs.regime_time[e];
        let frac = |r: usize| time.get(r).copied().unwrap_or(0.0) / dur;
        match kinds[e] {
            ElementKind::Spring if v.between_bodies(e) => {
                metrics.push(metric(
                    &format!("{name}.travel.rms"),
                    obs.travel[e].rms(dt),
                    "m",
                    "r.m.s. suspension travel (deflection from static)",
                ));
                metrics.push(metric(
                    &format!("{name}.travel.peak"),
                    obs.travel[e].cpeak,
                    "m",
                    "largest absolute suspension travel of the continuous solution",
                ));
                metrics.push(metric(
                    &format!("{name}.travel.peak_grid"),
                    obs.travel[e].peak,
                    "m",
                    "largest absolute suspension travel on the output grid",
                ));
            }
            ElementKind::BumpStop | ElementKind::ReboundStop => {
                metrics.push(metric(
                    &format!("{name}.engaged_fraction"),
                    frac(1),
                    "-",
                    "fraction of the time the stop is engaged (from the events)",
                ));
            }
            ElementKind::Tyre => {
                let s = static_f[e].abs();
                let rms = obs.load[e].rms(dt);
                metrics.push(metric(
                    &format!("{name}.dynamic_load.rms"),
                    rms,
                    "N",
                    "r.m.s. dynamic tyre load (contact force minus static load)",
                ));
                // A tyre without static load (a model without gravity) has no ratio.
                if s > 0.0 {
                    metrics.push(metric(
                        &format!("{name}.dynamic_load.ratio"),
                        rms / s,
                        "-",
                        "r.m.s. dynamic tyre load over the static load",
                    ));
                }
                metrics.push(metric(
                    &format!("{name}.dynamic_load.peak"),
                    obs.load[e].cpeak,
                    "N",
                    "largest absolute dynamic tyre load of the continuous solution",
                ));
                metrics.push(metric(
                    &format!("{name}.dynamic_load.peak_grid"),
                    obs.load[e].peak,
                    "N",
                    "largest absolute dynamic tyre load on the output grid",
                ));
                if v.regime_names(e).len() > 1 {
                    metrics.push(metric(
                        &format!("{name}.airborne_fraction"),
                        frac(1),
                        "-",
                        "fraction of the time the tyre is off the road (from the events)",
                    ));
                }
            }
            _ => {}
        }
    }
    for (t, track) in v.spec().tracks.iter().enumerate() {
        metrics.push(metric(
            &format!("road.{}.rms", track.name),
            obs.road[t].rms(dt),
            "m",
            "r.m.s. road height under the track",
        ));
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

/// The weighted point: the option's, or the heaviest body (the sprung mass, where comfort
/// is felt; the first such body when several weigh the same).
fn point_name<const N: usize>(v: &Vehicle<N>, opts: &RideOptions) -> String {
    opts.point.clone().unwrap_or_else(|| {
        let bodies = &v.spec().bodies;
        let heaviest = bodies
            .iter()
            .enumerate()
            .fold(0, |k, (i, b)| if b.mass > bodies[k].mass { i } else { k });
        bodies[heaviest].name.clone()
    })
}

fn metric(name: &str, value: f64, unit: &'static str, description: &str) -> Metric {
    Metric {
        name: name.into(),
        value,
        unit,
        description: description.into(),
    }
}

struct RideObserver<'a, 'b, 'c, const N: usize, const M: usize> {
    w: &'b Weighted<'a, Declared<Vehicle<N>, N>, N, M>,
    dt: f64,
    next_k: u64,
    acc: Accum,
    accw: Accum,
    travel: Vec<Accum>,
    load: Vec<Accum>,
    road: Vec<Accum>,
    regime_time: Vec<Vec<f64>>,
    last_t: f64,
    last_mode: Option<VehicleMode>,
    static_f: Vec<f64>,
    welch: Welch,
    planner: FftPlanner<f64>,
    history: Option<&'c mut HistorySink<'c>>,
    row_buf: Vec<f64>,
    events: usize,
    /// Grid rows before this time go to the history only \[s\].
    settle: f64,
    /// Scratch of [`Observer::span`], kept between steps.
    span_buf: [Vec<f64>; 4],
}

impl<const N: usize, const M: usize> RideObserver<'_, '_, '_, N, M> {
    fn add_regime_time(&mut self, mode: VehicleMode, t: f64) {
        let v = self.w.inner().description();
        let from = self.last_t.max(self.settle);
        if t > from {
            for (e, r) in v.regimes(mode).into_iter().enumerate() {
                self.regime_time[e][r] += t - from;
            }
        }
        self.last_t = t;
    }
}

impl<const N: usize, const M: usize> RideObserver<'_, '_, '_, N, M> {
    /// The signals whose continuous peaks are kept, at `(t, x)` in `mode`: the weighted
    /// acceleration, then each element's travel and dynamic load (see [`Accum::cpeak`]).
    fn peak_signals(&self, mode: VehicleMode, t: f64, x: &State<M>, out: &mut Vec<f64>) {
        let v = self.w.inner().description();
        let xh = head::<N, M>(x);
        out.clear();
        out.push(self.w.weighted(x));
        out.extend(v.deflections(t, &xh).iter().map(|(d, _)| *d));
        let forces = v.forces(mode, t, &xh);
        out.extend(forces.iter().zip(&self.static_f).map(|(f, s)| f - s));
    }

    /// The continuous peak of signal `i` so far.
    fn cpeak(&self, i: usize) -> f64 {
        let e = self.travel.len();
        match i {
            0 => self.accw.cpeak,
            i if i <= e => self.travel[i - 1].cpeak,
            i => self.load[i - 1 - e].cpeak,
        }
    }

    /// The accumulator of peak signal `i` (the order of [`Self::peak_signals`]).
    fn peak_accum(&mut self, i: usize) -> &mut Accum {
        let e = self.travel.len();
        match i {
            0 => &mut self.accw,
            i if i <= e => &mut self.travel[i - 1],
            i => &mut self.load[i - 1 - e],
        }
    }
}

/// Iterations of the turning-point search (each halves the bracket or better).
const TURNING_ITERATIONS: usize = 80;

/// The largest `|f|` over `[a, b]` of a signal that is smooth there, given `f` and its
/// one-sided difference quotients at the two ends: the ends, and the turning point between
/// them when the slope changes sign, located by the Illinois method on the centred difference
/// quotient (a root of `f'` located on the step's continuous solution: its error in time
/// changes the value only to second order).
fn turning_peak(
    f: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    da: f64,
    db: f64,
) -> f64 {
    let ends = fa.abs().max(fb.abs());
    let opposite = |p: f64, q: f64| p * q < 0.0;
    if !opposite(da, db) {
        return ends;
    }
    let delta = 1e-7 * (b - a);
    let slope = |t: f64| (f(t + delta) - f(t - delta)) / (2.0 * delta);
    let (mut lo, mut hi) = (a + delta, b - delta);
    if hi <= lo || hi.is_nan() || lo.is_nan() {
        return ends;
    }
    let (mut slo, mut shi) = (slope(lo), slope(hi));
    if !opposite(slo, shi) {
        return ends;
    }
    let mut side = 0i8;
    let mut best = ends;
    for _ in 0..TURNING_ITERATIONS {
        let mut t = (lo * shi - hi * slo) / (shi - slo);
        if !(t > lo && t < hi) {
            t = 0.5 * (lo + hi);
        }
        let st = slope(t);
        best = best.max(f(t).abs());
        if st == 0.0 || hi - lo <= 1e-12 * (b - a) {
            break;
        }
        if (st < 0.0) == (slo < 0.0) {
            (lo, slo) = (t, st);
            if side == -1 {
                shi *= 0.5;
            }
            side = -1;
        } else {
            (hi, shi) = (t, st);
            if side == 1 {
                slo *= 0.5;
            }
            side = 1;
        }
    }
    best
}

impl<const N: usize, const M: usize> Observer<VehicleMode, M> for RideObserver<'_, '_, '_, N, M> {
    fn span<D: crate::integrators::DenseOutput<M> + ?Sized>(
        &mut self,
        dense: &D,
        t_a: f64,
        t_b: f64,
        mode: VehicleMode,
    ) -> Result<()> {
        // Continuous peaks: the signals at the piece's ends and, where a signal's slope
        // changes sign inside the piece and the turning point could top the peak so far, at
        // the turning point. The metrics cover the run after the settling time.
        let a = t_a.max(self.settle);
        if t_b < a {
            return Ok(());
        }
        let t0 = dense.t_start();
        // (buffers kept between steps: this runs once per step)
        let [mut fa, mut fb, mut ga, mut gb] = std::mem::take(&mut self.span_buf);
        let at = |t: f64, out: &mut Vec<f64>| {
            self.peak_signals(mode, t, &dense.eval(t - t0), out);
        };
        at(a, &mut fa);
        at(t_b, &mut fb);
        let w = t_b - a;
        let delta = 1e-6 * w;
        let mut turning = Vec::new();
        if delta > 4.0 * f64::EPSILON * t_b.abs() {
            at(a + delta, &mut ga);
            at(t_b - delta, &mut gb);
            for i in 0..fa.len() {
                let da = (ga[i] - fa[i]) / delta;
                let db = (fb[i] - gb[i]) / delta;
                // the excursion past the ends of a slope that changes sign once, with a
                // factor 2 of margin
                let bound = fa[i].abs().max(fb[i].abs()) + w * da.abs().max(db.abs());
                if da * db < 0.0 && bound > self.cpeak(i) {
                    turning.push((i, da, db));
                }
            }
        }
        // the ends' peaks, kept in `ga` (its difference quotients are used up)
        ga.clear();
        ga.extend(fa.iter().zip(&fb).map(|(x, y)| x.abs().max(y.abs())));

        for (i, da, db) in turning {
            let f = |t: f64| {
                let mut out = Vec::new();
                at(t, &mut out);
                out[i]
            };
            ga[i] = ga[i].max(turning_peak(&f, a, t_b, fa[i], fb[i], da, db));
        }
        for (i, &p) in ga.iter().enumerate() {
            let acc = self.peak_accum(i);
            acc.cpeak = acc.cpeak.max(p);
        }
        self.span_buf = [fa, fb, ga, gb];
        Ok(())
    }

    fn sample(&mut self, t: f64, x: &State<M>, mode: VehicleMode) -> Result<()> {
        if self.last_mode.is_none() {
            self.last_mode = Some(mode);
        }
        // Grid rows only (an event instant on the grid comes twice: keep the first).
        // Rows in time order: the grid row k is the first at or after k dt; event rows in
        // between come earlier and are skipped.
        if t < self.next_k as f64 * self.dt - 1e-9 * self.dt {
            return Ok(());
        }
        self.next_k += 1;
        let v = self.w.inner().description();
        let xh = head::<N, M>(x);
        let a = self.w.output(mode, t, x);
        let aw = self.w.weighted(x);
        let forces = v.forces(mode, t, &xh);
        let heights: Vec<f64> = (0..self.road.len()).map(|i| v.track(i, t).0).collect();
        let deflections = v.deflections(t, &xh);
        if t >= self.settle - 1e-9 * self.dt {
            self.acc.push(a);
            self.accw.push(aw);
            for (e, (d, _)) in deflections.iter().enumerate() {
                self.travel[e].push(*d);
                self.load[e].push(forces[e] - self.static_f[e]);
            }
            for (acc, &z) in self.road.iter_mut().zip(&heights) {
                acc.push(z);
            }
            self.welch.push(&[a, aw], &mut self.planner);
        }
        if let Some(h) = self.history.as_mut() {
            self.row_buf.clear();
            self.row_buf.extend([t, a, aw]);
            self.row_buf.extend(&forces);
            self.row_buf.extend(&heights);
            self.row_buf.extend(deflections.iter().map(|d| d.0));
            self.row_buf.extend(deflections.iter().map(|d| d.1));
            h(&self.row_buf)?;
        }
        Ok(())
    }
    fn event(&mut self, event: &crate::Event<VehicleMode, M>) -> Result<()> {
        self.add_regime_time(event.mode_before, event.t);
        self.last_mode = Some(event.mode_after);
        self.events += 1;
        Ok(())
    }
}
