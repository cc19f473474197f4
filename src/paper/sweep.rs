//! Frequency sweeps (in parallel, results in grid order and independent of the thread count)
//! and the Fig. 13 study.

use rayon::prelude::*;

use super::linear::eq15_slope;
use super::linear::linear_response;
use super::stats::Quantity;
use super::steady::{SteadyStateOptions, steady_state};
use crate::error::Result;
use crate::model::QuarterCarParams;

/// Options of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SweepOptions {
    /// The steady-state computation at every frequency.
    pub steady: SteadyStateOptions,
}

/// Results at one frequency: the non-linear steady state and the linearised model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SweepPoint {
    /// Frequency \[Hz\].
    pub freq_hz: f64,
    /// Non-linear model: (mean, rms, amp) of each [`Quantity`], in `Quantity::ALL` order.
    pub nonlinear: Vec<(f64, f64, f64)>,
    /// Linearised model: (mean, rms, amp) of each quantity (mean is 0 exactly).
    pub linear: Vec<(f64, f64, f64)>,
    /// Eq. (15)'s estimate of mean(y2) from the linearised alternating y2 \[delta0\].
    pub eq15_mean_y2: f64,
    /// Damper switches per period (non-linear model).
    pub switches_per_period: usize,
    /// Periods integrated until periodic.
    pub periods: usize,
    /// Sum of the rebound strokes of y2 per period \[delta0\].
    pub rebound_travel: f64,
}

impl SweepPoint {
    /// (mean, rms, amp) of `q` for the non-linear model.
    pub fn nonlinear(&self, q: Quantity) -> (f64, f64, f64) {
        self.nonlinear[Quantity::ALL.iter().position(|&k| k == q).expect("known")]
    }
    /// (mean, rms, amp) of `q` for the linearised model.
    pub fn linear(&self, q: Quantity) -> (f64, f64, f64) {
        self.linear[Quantity::ALL.iter().position(|&k| k == q).expect("known")]
    }
}

/// Steady states at every frequency of `freqs`, in parallel. `progress` is called once per
/// finished frequency (from worker threads). Results come in the order of `freqs`, and are
/// bit-identical whatever the number of threads (each point is computed independently).
pub fn sweep(
    params: &QuarterCarParams,
    freqs: &[f64],
    opts: &SweepOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>> {
    params.validate()?;
    freqs
        .par_iter()
        .map(|&f| {
            let ss = steady_state(params, f, &opts.steady)?;
            let lin = linear_response(params, f);
            let point = SweepPoint {
                freq_hz: f,
                nonlinear: Quantity::ALL
                    .iter()
                    .map(|&q| {
                        let s = ss.get(q);
                        (s.mean, s.rms, s.amp)
                    })
                    .collect(),
                linear: Quantity::ALL
                    .iter()
                    .map(|&q| {
                        let a = lin.amplitude(q);
                        (0.0, a / std::f64::consts::SQRT_2, a)
                    })
                    .collect(),
                eq15_mean_y2: lin.eq15_mean_y2,
                switches_per_period: ss.switches_per_period,
                periods: ss.periods,
                rebound_travel: ss.rebound_travel,
            };
            progress();
            Ok(point)
        })
        .collect()
}

/// A straight-line fit `y = slope x + intercept`, and the fit through the origin.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LineFit {
    /// Least-squares slope with a free intercept.
    pub slope: f64,
    /// Its intercept.
    pub intercept: f64,
    /// Least-squares slope of the line through the origin.
    pub slope_origin: f64,
}

fn fit(x: &[f64], y: &[f64]) -> LineFit {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    let xy0: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
    let xx0: f64 = x.iter().map(|a| a * a).sum();
    LineFit {
        slope,
        intercept: my - slope * mx,
        slope_origin: xy0 / xx0,
    }
}

/// The Fig. 13 study: ratio of mean to alternating y2 against frequency.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Fig13 {
    /// Frequencies \[Hz\].
    pub freq_hz: Vec<f64>,
    /// mean(y2) / (sqrt(2) rms(y2)): the alternating part measured by its r.m.s., as the
    /// paper's figures do.
    pub ratio_rms: Vec<f64>,
    /// mean(y2) / (half peak-to-peak of y2).
    pub ratio_amp: Vec<f64>,
    /// Line fit of `ratio_rms`.
    pub fit_rms: LineFit,
    /// Line fit of `ratio_amp`.
    pub fit_amp: LineFit,
    /// The slope Eq. (15) predicts, `-2 (c+ - c-) / k2` \[1/Hz\].
    pub slope_eq15: f64,
}

/// Ratios and fitted slopes from a sweep.
pub fn fig13(params: &QuarterCarParams, points: &[SweepPoint]) -> Fig13 {
    let f: Vec<f64> = points.iter().map(|p| p.freq_hz).collect();
    let ratio_rms: Vec<f64> = points
        .iter()
        .map(|p| {
            let (m, r, _) = p.nonlinear(Quantity::Y2);
            m / (std::f64::consts::SQRT_2 * r)
        })
        .collect();
    let ratio_amp: Vec<f64> = points
        .iter()
        .map(|p| {
            let (m, _, a) = p.nonlinear(Quantity::Y2);
            m / a
        })
        .collect();
    Fig13 {
        fit_rms: fit(&f, &ratio_rms),
        fit_amp: fit(&f, &ratio_amp),
        freq_hz: f,
        ratio_rms,
        ratio_amp,
        slope_eq15: eq15_slope(params),
    }
}
