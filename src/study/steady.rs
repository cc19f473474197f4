//! The periodic steady state of any model under a harmonic road: statistics of every state
//! and output over one period, and the Floquet multipliers.

use nalgebra::Complex;
use serde::Serialize;

use crate::analysis::periodic::{PeriodicOptions, PeriodicOrbit, periodic_orbit_under};
use crate::exact::EigenCache;
use crate::integrators::Method;
use crate::model::State;
use crate::model::vehicle::{
    ElementKind, HarmonicRoad, OnVehicle, Vehicle, VehicleMode, VehicleSpec, with_vehicle,
};
use crate::model::{Declared, HybridSystem};
use crate::solve::MethodSettings;
use crate::{Error, Result, Solution};
use std::sync::Arc;

use super::columns;

/// Points of one period the statistics are taken over.
pub const STEADY_SAMPLES: usize = 4096;

/// Names of the statistics of [`SteadyReport::stats`], in order.
pub const STAT_NAMES: [&str; 5] = ["mean", "rms_alternating", "half_peak_to_peak", "min", "max"];

/// What each of [`STAT_NAMES`] is, for `columns.csv`.
pub const STAT_MEANINGS: [&str; 5] = [
    "mean over one period",
    "r.m.s. of the alternating part (the mean removed)",
    "half the peak-to-peak range",
    "least value over the period",
    "largest value over the period",
];

/// Harmonics of every state and output reported beside the statistics.
pub const HARMONICS: usize = 5;

/// Phases of the one-period waveform ([`SteadyReport::period`]): every 8th of the
/// [`STEADY_SAMPLES`] points.
pub const PERIOD_POINTS: usize = 512;

/// The names of the harmonic columns of the statistics, `h1_amp`, `h1_phase_deg`, ...: the
/// value over the period is `mean + sum_k hk_amp cos(2 pi k f t + hk_phase_deg)`, `t` from the
/// orbit's phase 0 (where the road is `amplitude sin(2 pi f t)`).
pub fn harmonic_names() -> Vec<String> {
    (1..=HARMONICS)
        .flat_map(|k| [format!("h{k}_amp"), format!("h{k}_phase_deg")])
        .collect()
}

/// The periodic steady state of a vehicle under a harmonic road.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyReport {
    /// The model's name.
    pub model: String,
    /// Excitation frequency \[Hz\].
    pub freq_hz: f64,
    /// Road amplitude \[m\].
    pub amplitude: f64,
    /// Names of the states, then the outputs (the rows of `stats`).
    pub names: Vec<String>,
    /// Their units.
    pub units: Vec<String>,
    /// Per name: mean, r.m.s. of the alternating part, half peak-to-peak, min, max
    /// ([`STAT_NAMES`]) over [`STEADY_SAMPLES`] points of one period.
    pub stats: Vec<[f64; 5]>,
    /// Per name: amplitude and phase \[deg\] of harmonics 1 to [`HARMONICS`]
    /// ([`harmonic_names`]), from the discrete Fourier transform of the same samples (exact for
    /// a response that holds no higher harmonic than half their number); the phase is NaN
    /// where the amplitude is too small for it to mean anything ([`PHASE_FLOOR`](crate::analysis::PHASE_FLOOR)).
    pub harmonics: Vec<Vec<f64>>,
    /// The times of the one-period waveform \[s\] ([`PERIOD_POINTS`] from phase 0).
    pub period_t: Vec<f64>,
    /// The one-period waveform: per time of `period_t`, every state and output (`names`).
    pub period: Vec<Vec<f64>>,
    /// The mode at each time of `period_t`.
    pub period_modes: Vec<String>,
    /// The force–velocity loops of the dampers over the period: per damper its name, and
    /// per time of `period_t` its velocity (extension rate, m/s: positive in rebound) and its
    /// force \[N\].
    pub loops: Vec<(String, Vec<(f64, f64)>)>,
    /// Floquet multipliers (real, imaginary), by decreasing magnitude.
    pub multipliers: Vec<(f64, f64)>,
    /// Periods integrated in the search.
    pub periods: usize,
    /// Relative change of the state over the last period.
    pub residual: f64,
    /// Events in one period of the orbit.
    pub events_per_period: usize,
    /// Largest multiplier magnitude (< 1: stable).
    pub spectral_radius: f64,
    /// The mode at phase 0.
    pub mode_at_phase_0: String,
    /// The integrator: `exact` or `rk45`.
    pub method: &'static str,
}

/// The periodic orbit of a vehicle under its road input, searched from rest at phase 0 with
/// the exact integrator.
pub fn orbit_from_rest<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    period: f64,
) -> Result<PeriodicOrbit<VehicleMode, N>> {
    orbit_from_rest_with(car, period, None, Method::Exact)
}

/// [`orbit_from_rest`] with `method`; the exact integrator takes the modes'
/// eigendecompositions from `cache` (shared by the points of a sweep; the results are bit for
/// bit the same).
pub fn orbit_from_rest_with<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    period: f64,
    cache: Option<&Arc<EigenCache>>,
    method: Method,
) -> Result<PeriodicOrbit<VehicleMode, N>> {
    let v = car.description();
    if v.sample_rates().iter().any(|&hz| {
        let k = hz * period;
        (k - k.round()).abs() > 1e-9 * k.max(1.0)
    }) {
        // (the samples recur with the road only then: else the motion is not periodic)
        return Err(Error::InvalidOption {
            name: "freq_hz",
            value: format!("{}", 1.0 / period),
            why: "a sampled controller's sample rate must be a whole multiple of the road's frequency for a periodic steady state (else its samples do not recur with the road)",
        });
    }
    let x0 = State::<N>::zeros();
    let mode = v.mode_at(0.0, &x0);
    let opts = PeriodicOptions::default();
    let settings = MethodSettings {
        eigen_cache: cache.cloned(),
        ..MethodSettings::default()
    };
    periodic_orbit_under(car, period, x0, mode, &opts, method, &settings)
}

/// The spectral radius of a vehicle's orbit that says whether it is stable: the largest
/// multiplier magnitude, leaving out the two multipliers (a Jordan pair at 1) of each
/// friction element that sticks the whole period. Such an element holds its deflection
/// wherever it is, so each held deflection is an orbit of its own: those multipliers are 1
/// by construction (a continuum of orbits, neutral) and say nothing of the stability of the
/// rest of the motion.
pub fn vehicle_radius<const N: usize>(
    v: &Vehicle<N>,
    orbit: &PeriodicOrbit<VehicleMode, N>,
) -> f64 {
    let events = &orbit.solution.events;
    let held = (v.sticking(orbit.mode0).into_iter())
        .filter(|e| {
            events
                .iter()
                .all(|ev| v.sticking(ev.mode_after).contains(e))
        })
        .count();
    let mut m = orbit.multipliers.clone();
    for _ in 0..2 * held {
        let one = Complex::new(1.0, 0.0);
        if let Some(i) =
            (0..m.len()).min_by(|&a, &b| (m[a] - one).norm().total_cmp(&(m[b] - one).norm()))
        {
            m.remove(i);
        }
    }
    m.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// Statistics of every state and output (mean, r.m.s. of the alternating part, half
/// peak-to-peak, min, max) over [`STEADY_SAMPLES`] points of one period of `sol`.
pub fn orbit_statistics<S, const N: usize>(
    car: &S,
    sol: &Solution<S::Mode, N>,
    period: f64,
) -> Result<Vec<[f64; 5]>>
where
    S: crate::model::Labelled<N> + HybridSystem<N>,
    S::Mode: Copy,
{
    let (k, table) = orbit_table(car, sol, period, |_, _| {})?;
    Ok(table_statistics(k, &table))
}

/// Every state and output at [`STEADY_SAMPLES`] points of one period of `sol`: the number
/// of columns and the table (sample-major); `each` sees every sample's time and mode.
fn orbit_table<S, const N: usize>(
    car: &S,
    sol: &Solution<S::Mode, N>,
    period: f64,
    mut each: impl FnMut(f64, S::Mode),
) -> Result<(usize, Vec<f64>)>
where
    S: crate::model::Labelled<N> + HybridSystem<N>,
    S::Mode: Copy,
{
    // One flat table (sample-major) and one reused row buffer: no allocation per sample.
    let mut buf: Vec<f64> = Vec::new();
    let mut table: Vec<f64> = Vec::new();
    let grid: Vec<f64> = (0..STEADY_SAMPLES)
        .map(|i| period * i as f64 / STEADY_SAMPLES as f64)
        .collect();
    sol.for_each_sorted(&grid, |t, mode, x| {
        buf.clear();
        buf.extend(x.iter());
        car.outputs(mode, t, x, &mut buf);
        if table.is_empty() {
            table.reserve_exact(buf.len() * STEADY_SAMPLES);
        }
        table.extend_from_slice(&buf);
        each(t, mode);
    })?;
    Ok((buf.len(), table))
}

/// The statistics of [`orbit_statistics`] from an [`orbit_table`].
fn table_statistics(k: usize, table: &[f64]) -> Vec<[f64; 5]> {
    // Per column, in row order (so each sum is formed exactly as a column-wise pass would):
    // the sum, minimum and maximum in one pass over the table, the squared deviations from
    // the mean in a second.
    let n = STEADY_SAMPLES as f64;
    // (Starting from -0.0 as `Iterator::sum` does, so that even the sign of a zero matches.)
    let mut sum = vec![-0.0; k];
    let mut min = vec![f64::INFINITY; k];
    let mut max = vec![f64::NEG_INFINITY; k];
    for row in table.chunks_exact(k.max(1)) {
        for (j, &v) in row.iter().enumerate() {
            sum[j] += v;
            min[j] = min[j].min(v);
            max[j] = max[j].max(v);
        }
    }
    let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
    let mut sq = vec![-0.0; k];
    for row in table.chunks_exact(k.max(1)) {
        for (j, &v) in row.iter().enumerate() {
            sq[j] += (v - mean[j]).powi(2);
        }
    }
    (0..k)
        .map(|j| {
            let sd = (sq[j] / n).sqrt();
            [mean[j], sd, 0.5 * (max[j] - min[j]), min[j], max[j]]
        })
        .collect()
}

/// Per column of an [`orbit_table`]: amplitude and phase \[deg\] of harmonics 1 to
/// [`HARMONICS`] (`c_k = 2/n sum_i x_i exp(-2 pi i k i/n)`, amplitude `|c_k|`, phase
/// `arg c_k`; NaN where the amplitude is at most [`PHASE_FLOOR`](crate::analysis::PHASE_FLOOR) of the column's largest
/// magnitude).
fn table_harmonics(k: usize, table: &[f64]) -> Vec<Vec<f64>> {
    let n = STEADY_SAMPLES;
    // The twiddle factors once: exp(-2 pi i m / n) for m in 0..n.
    let twiddle: Vec<(f64, f64)> = (0..n)
        .map(|m| {
            let a = -2.0 * std::f64::consts::PI * m as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect();
    let mut acc = vec![(0.0f64, 0.0f64); k * HARMONICS];
    let mut largest = vec![0.0f64; k];
    for (i, row) in table.chunks_exact(k.max(1)).enumerate() {
        for (m, &v) in largest.iter_mut().zip(row) {
            *m = m.max(v.abs());
        }
        for h in 0..HARMONICS {
            let (c, s) = twiddle[(i * (h + 1)) % n];
            for (j, &v) in row.iter().enumerate() {
                let a = &mut acc[j * HARMONICS + h];
                a.0 += v * c;
                a.1 += v * s;
            }
        }
    }
    (0..k)
        .map(|j| {
            (0..HARMONICS)
                .flat_map(|h| {
                    let (re, im) = acc[j * HARMONICS + h];
                    let (re, im) = (2.0 * re / n as f64, 2.0 * im / n as f64);
                    let amp = re.hypot(im);
                    let phase = if crate::analysis::phase_resolved(amp, largest[j]) {
                        im.atan2(re).to_degrees()
                    } else {
                        f64::NAN
                    };
                    [amp, phase]
                })
                .collect()
        })
        .collect()
}

/// The periodic steady state of `spec` under `road` (checked: frequency and amplitude),
/// integrated with `method`.
pub fn steady(spec: &VehicleSpec, road: HarmonicRoad, method: Method) -> Result<SteadyReport> {
    super::check_freq("freq_hz", road.freq_hz)?;
    super::check(
        "amplitude",
        road.amplitude,
        0.0,
        true,
        super::MAX_AMPLITUDE,
        "must be finite, >= 0 and at most 1e6 m",
    )?;
    let period = 1.0 / road.freq_hz;
    with_vehicle(
        spec,
        road,
        Steady {
            spec,
            road,
            period,
            method,
        },
    )
}

/// The steady state of a vehicle and what `steady` reports of it.
struct Steady<'a> {
    spec: &'a VehicleSpec,
    road: HarmonicRoad,
    period: f64,
    method: Method,
}

impl OnVehicle for Steady<'_> {
    type Output = SteadyReport;
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> Result<SteadyReport> {
        let Steady {
            spec,
            road,
            period,
            method,
        } = self;
        let v = car.description();
        let orbit = orbit_from_rest_with(&car, period, None, method)?;
        let (names, units) = columns(&car);
        let mut times = Vec::with_capacity(STEADY_SAMPLES);
        let mut modes = Vec::with_capacity(STEADY_SAMPLES);
        let (k, table) = orbit_table(&car, &orbit.solution, period, |t, m| {
            times.push(t);
            modes.push(m);
        })?;
        let stats = table_statistics(k, &table);
        let harmonics = table_harmonics(k, &table);
        let every = STEADY_SAMPLES / PERIOD_POINTS;
        let rows: Vec<usize> = (0..STEADY_SAMPLES).step_by(every).collect();
        // Each damper's velocity from the states of a row (its first N values), its force
        // from the row's `<name>.force`.
        let loops =
            v.element_names()
                .iter()
                .enumerate()
                .filter(|&(e, _)| v.element_kind(e) == ElementKind::Damper)
                .map(|(e, name)| -> Result<(String, Vec<(f64, f64)>)> {
                    let force = format!("{name}.force");
                    let col = names.iter().position(|n| *n == force).ok_or_else(|| {
                        Error::InvalidModel {
                            field: force.clone(),
                            why: "a damper without its force output".into(),
                        }
                    })?;
                    let points = rows
                        .iter()
                        .map(|&i| {
                            let row = &table[i * k..(i + 1) * k];
                            let x = State::<N>::from_column_slice(&row[..N]);
                            (v.deflections(times[i], &x)[e].1, row[col])
                        })
                        .collect();
                    Ok((name.to_string(), points))
                })
                .collect::<Result<Vec<_>>>()?;
        Ok(SteadyReport {
            model: spec.name.clone(),
            freq_hz: road.freq_hz,
            amplitude: road.amplitude,
            names,
            units,
            stats,
            harmonics,
            period_t: rows.iter().map(|&i| times[i]).collect(),
            period: rows
                .iter()
                .map(|&i| table[i * k..(i + 1) * k].to_vec())
                .collect(),
            period_modes: rows.iter().map(|&i| v.mode_label(modes[i])).collect(),
            loops,
            multipliers: orbit
                .multipliers
                .iter()
                .map(|z: &Complex<f64>| (z.re, z.im))
                .collect(),
            periods: orbit.periods,
            residual: orbit.residual,
            events_per_period: orbit.solution.events.len(),
            spectral_radius: vehicle_radius(v, &orbit),
            mode_at_phase_0: v.mode_label(orbit.mode0),
            method: method.name(),
        })
    }
}
