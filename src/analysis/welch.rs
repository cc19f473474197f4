//! Welch's estimate of one-sided power spectral densities, fed one sample at a time (Hann
//! window, half-overlapping segments), so a ride's spectra take memory of one segment per
//! signal however long the run.

use nalgebra::Complex;
use rustfft::FftPlanner;

use crate::error::{Error, Result};

/// Welch's estimate of one-sided power spectral densities, fed one sample at a time: Hann
/// window, segments of `len` samples, half overlapping.
#[derive(Debug, Clone)]
pub struct Welch {
    len: usize,
    dt: f64,
    /// Per signal: the last `len` samples (a ring).
    buf: Vec<Vec<f64>>,
    count: usize,
    sums: Vec<Vec<f64>>,
    segments: usize,
    window: Vec<f64>,
}

impl Welch {
    /// `signals` signals sampled every `dt`, segments of `len` (a power of two, >= 64).
    pub fn new(signals: usize, len: usize, dt: f64) -> Result<Self> {
        if !(len.is_power_of_two() && (64..=1 << 20).contains(&len)) {
            return Err(Error::InvalidOption {
                name: "segment",
                value: format!("{len}"),
                why: "the Welch segment must be a power of two from 64 to 2^20 samples",
            });
        }
        let window = (0..len)
            .map(|i| {
                let x = std::f64::consts::PI * i as f64 / len as f64;
                x.sin().powi(2)
            })
            .collect();
        Ok(Welch {
            len,
            dt,
            buf: vec![vec![0.0; len]; signals],
            count: 0,
            sums: vec![vec![0.0; len / 2 + 1]; signals],
            segments: 0,
            window,
        })
    }

    /// Add one sample of every signal.
    pub fn push(&mut self, values: &[f64], planner: &mut FftPlanner<f64>) {
        let i = self.count % self.len;
        for (b, &v) in self.buf.iter_mut().zip(values) {
            b[i] = v;
        }
        self.count += 1;
        if self.count >= self.len && (self.count - self.len).is_multiple_of(self.len / 2) {
            self.segment(planner);
        }
    }

    fn segment(&mut self, planner: &mut FftPlanner<f64>) {
        let fft = planner.plan_fft_forward(self.len);
        let start = self.count % self.len; // oldest sample
        let wsum: f64 = self.window.iter().map(|w| w * w).sum();
        for (b, sum) in self.buf.iter().zip(&mut self.sums) {
            let mean = b.iter().sum::<f64>() / self.len as f64;
            let mut x: Vec<Complex<f64>> = (0..self.len)
                .map(|k| {
                    Complex::<f64>::new((b[(start + k) % self.len] - mean) * self.window[k], 0.0)
                })
                .collect();
            fft.process(&mut x);
            for (k, s) in sum.iter_mut().enumerate() {
                let one_sided = if k == 0 || k == self.len / 2 {
                    1.0
                } else {
                    2.0
                };
                *s += one_sided * x[k].norm_sqr() * self.dt / wsum;
            }
        }
        self.segments += 1;
    }

    /// The frequencies \[Hz\] and, per signal, the averaged PSD (units squared per Hz), or
    /// `None` when the record is shorter than one segment.
    pub fn finish(&self) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
        if self.segments == 0 {
            return None;
        }
        let df = 1.0 / (self.len as f64 * self.dt);
        let f = (0..=self.len / 2).map(|k| k as f64 * df).collect();
        let p = self
            .sums
            .iter()
            .map(|s| s.iter().map(|v| v / self.segments as f64).collect())
            .collect();
        Some((f, p))
    }

    /// Segments averaged so far.
    pub fn segments(&self) -> usize {
        self.segments
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sine of amplitude A: the PSD integrates to A^2 / 2 (Parseval) and peaks at its
    /// frequency; white noise of variance s^2 sampled at dt has the flat density 2 s^2 dt.
    #[test]
    fn welch_integrates_to_the_variance_and_finds_the_tone() {
        let dt = 1e-3;
        let (a, f) = (2.0, 12.5);
        let mut w = Welch::new(2, 1024, dt).unwrap();
        let mut planner = FftPlanner::new();
        let mut rng = crate::model::iso8608::SplitMix64::new(5);
        let mut noise_var = 0.0;
        let n = 200_000;
        for k in 0..n {
            let t = k as f64 * dt;
            // uniform on [-1, 1): variance 1/3
            let u = 2.0 * rng.next_f64() - 1.0;
            noise_var += u * u;
            w.push(
                &[a * (2.0 * std::f64::consts::PI * f * t).sin(), u],
                &mut planner,
            );
        }
        noise_var /= n as f64;
        let (freqs, p) = w.finish().unwrap();
        let df = freqs[1];
        let power: f64 = p[0].iter().sum::<f64>() * df;
        assert!((power - a * a / 2.0).abs() < 1e-3 * a * a, "{power}");
        let peak = (0..freqs.len())
            .max_by(|&i, &j| p[0][i].total_cmp(&p[0][j]))
            .unwrap();
        assert!((freqs[peak] - f).abs() <= df, "{}", freqs[peak]);
        let flat: f64 = p[1][10..500].iter().sum::<f64>() / 490.0;
        assert!(
            (flat - 2.0 * noise_var * dt).abs() < 0.05 * 2.0 * noise_var * dt,
            "{flat}"
        );
        assert!(Welch::new(1, 1000, dt).is_err());
    }
}
