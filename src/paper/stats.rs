//! Per-period statistics of the quarter car's response, by Gauss–Legendre quadrature on the
//! smooth pieces of the dense output.

use super::quarter_car::{DamperMode, QuarterCar};
use crate::model::State;
use crate::numeric::find_root;
use crate::solution::Solution;

/// A response quantity, normalised as in the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// Unsprung-mass displacement x1 = y1 + x0 \[delta0\].
    X1,
    /// Sprung-mass displacement x2 = y2 + y1 + x0 \[delta0\].
    X2,
    /// Tyre spring extension y1 \[delta0\].
    Y1,
    /// Suspension spring extension y2 \[delta0\].
    Y2,
    /// Unsprung-mass velocity dx1/dt \[omega delta0\].
    V1,
    /// Sprung-mass velocity dx2/dt \[omega delta0\].
    V2,
}

impl Quantity {
    /// All quantities, in file-column order.
    pub const ALL: [Quantity; 6] = [
        Quantity::X1,
        Quantity::X2,
        Quantity::Y1,
        Quantity::Y2,
        Quantity::V1,
        Quantity::V2,
    ];

    /// Column-name stem ("x1", ...).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::X1 => "x1",
            Quantity::X2 => "x2",
            Quantity::Y1 => "y1",
            Quantity::Y2 => "y2",
            Quantity::V1 => "v1",
            Quantity::V2 => "v2",
        }
    }

    /// Value and time derivative from the car's state `y`, its derivative `dy`, at `t`.
    pub fn eval(self, car: &QuarterCar, t: f64, y: &State<4>, dy: &State<4>) -> (f64, f64) {
        let w = car.omega();
        let (s, c) = (w * t).sin_cos();
        let (x0, v0, a0) = (s, w * c, -w * w * s);
        match self {
            Quantity::X1 => (y[0] + x0, y[2] + v0),
            Quantity::X2 => (y[1] + y[0] + x0, y[3] + y[2] + v0),
            Quantity::Y1 => (y[0], y[2]),
            Quantity::Y2 => (y[1], y[3]),
            Quantity::V1 => ((y[2] + v0) / w, (dy[2] + a0) / w),
            Quantity::V2 => ((y[3] + y[2] + v0) / w, (dy[3] + dy[2] + a0) / w),
        }
    }
}

/// Statistics of one quantity over one period.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PeriodStats {
    /// Mean.
    pub mean: f64,
    /// R.m.s. of the alternating (mean-free) part.
    pub rms: f64,
    /// Half the peak-to-peak value.
    pub amp: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// Fourier coefficients `(a_k, b_k)`, k = 1.., of `q = mean + sum a_k cos(k w t) + b_k sin(k w t)`.
    pub harmonics: Vec<(f64, f64)>,
}

/// 8-point Gauss–Legendre nodes and weights on \[-1, 1\].
const GL_X: [f64; 8] = [
    -0.960_289_856_497_536_3,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 8] = [
    0.101_228_536_290_376_26,
    0.222_381_034_453_374_47,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_47,
    0.101_228_536_290_376_26,
];

/// Statistics of `q` over the whole span of `sol` (one period).
pub(crate) fn period_stats(
    car: &QuarterCar,
    sol: &Solution<DamperMode, 4>,
    q: Quantity,
    harmonics: usize,
) -> PeriodStats {
    let w = car.omega();
    let period = sol.t_final - sol.t0;
    let value = |seg: &crate::solution::Segment<DamperMode, 4>, t: f64| {
        q.eval(car, t, &seg.eval(t), &seg.eval_derivative(t))
    };
    let panel = panel_length(car);
    // Integrals by 8-point Gauss-Legendre on panels of each segment: the solution is analytic
    // inside a segment, and a panel spans at most a fifth of the car's shortest period,
    // however long the integrator's steps are.
    let mut sum = 0.0;
    let mut coef = vec![(0.0, 0.0); harmonics];
    let mut nodes: Vec<(f64, f64, f64)> = Vec::new(); // t, weight, value
    for seg in sol.segments() {
        for (a, b) in panels(seg.t_start, seg.t_end, panel) {
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for k in 0..8 {
                let t = mid + half * GL_X[k];
                let (v, _) = value(seg, t);
                let wt = half * GL_W[k];
                nodes.push((t, wt, v));
                sum += wt * v;
            }
        }
    }
    let mean = sum / period;
    let mut var = 0.0;
    for &(t, wt, v) in &nodes {
        var += wt * (v - mean) * (v - mean);
        for (k, c) in coef.iter_mut().enumerate() {
            let (s, cs) = ((k + 1) as f64 * w * (t - sol.t0)).sin_cos();
            c.0 += wt * v * cs;
            c.1 += wt * v * s;
        }
    }
    for c in coef.iter_mut() {
        c.0 *= 2.0 / period;
        c.1 *= 2.0 / period;
    }
    let rms = (var / period).sqrt();
    // Extremes: panel ends and six points inside each panel, plus the turning points their
    // derivative's sign changes locate.
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for seg in sol.segments() {
        for (a, b) in panels(seg.t_start, seg.t_end, panel) {
            let n = 6;
            let mut prev: Option<(f64, f64, f64)> = None;
            for k in 0..=n {
                let t = a + (b - a) * k as f64 / n as f64;
                let (v, d) = value(seg, t);
                min = min.min(v);
                max = max.max(v);
                if let Some((tp, _, dp)) = prev
                    && dp != 0.0
                    && d != 0.0
                    && (dp < 0.0) != (d < 0.0)
                {
                    let br = find_root(|s| value(seg, s).1, tp, dp, t, d, 1e-15 * (b - a));
                    let (ve, _) = value(seg, br.hi);
                    min = min.min(ve);
                    max = max.max(ve);
                }
                prev = Some((t, v, d));
            }
        }
    }
    PeriodStats {
        mean,
        rms,
        amp: 0.5 * (max - min),
        min,
        max,
        harmonics: coef,
    }
}

/// Longest quadrature panel for the car: a fifth of the shortest period of its modes (both
/// damper regimes) and of its input.
fn panel_length(car: &QuarterCar) -> f64 {
    let w = [DamperMode::Compression, DamperMode::Rebound]
        .iter()
        .flat_map(|&m| super::quarter_car::characteristic_roots(car.params(), m))
        .map(|r| r.norm())
        .fold(car.omega(), f64::max);
    0.2 * 2.0 * std::f64::consts::PI / w
}

/// `[a, b]` cut into equal panels no longer than `h` (none when `b <= a`).
fn panels(a: f64, b: f64, h: f64) -> impl Iterator<Item = (f64, f64)> {
    let n = if b > a {
        ((b - a) / h).ceil().clamp(1.0, 1e6) as usize
    } else {
        0
    };
    (0..n).map(move |k| {
        let lo = if k == 0 {
            a
        } else {
            a + (b - a) * k as f64 / n as f64
        };
        let hi = if k + 1 == n {
            b
        } else {
            a + (b - a) * (k + 1) as f64 / n as f64
        };
        (lo, hi)
    })
}
