//! One-third-octave bands of a power spectral density (IEC 61260-1, base ten): the mean
//! square of a signal in each band, from its PSD on any frequency grid.
//!
//! Band `n` has the exact centre `1000 * 10^(n/10)` Hz and the edges `centre * 10^(±1/20)`;
//! it is labelled by its nominal frequency (ISO 266: 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8
//! times a power of ten). The PSD is taken as straight between its samples (the trapezoidal
//! rule's reading), so the bands of a range add up to the PSD's trapezoidal integral over it.

use crate::{Error, Result};

/// The nominal centres of one decade (ISO 266, R10 series rounded).
const NOMINAL: [f64; 10] = [1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0];

/// At most this many bands (a PSD from 1 µHz to 1 MHz has 120).
pub const MAX_BANDS: usize = 200;

/// One band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Nominal centre frequency (ISO 266) \[Hz\].
    pub nominal_hz: f64,
    /// Exact centre `1000 * 10^(n/10)` \[Hz\].
    pub centre_hz: f64,
    /// Lower edge \[Hz\].
    pub lower_hz: f64,
    /// Upper edge \[Hz\].
    pub upper_hz: f64,
}

impl Band {
    /// Band number `n` (band 0 is centred on 1 kHz).
    pub fn number(n: i32) -> Band {
        let centre = 1000.0 * 10f64.powf(f64::from(n) / 10.0);
        let half = 10f64.powf(0.05);
        let decade = n.div_euclid(10);
        Band {
            nominal_hz: NOMINAL[n.rem_euclid(10) as usize] * 10f64.powi(decade + 3),
            centre_hz: centre,
            lower_hz: centre / half,
            upper_hz: centre * half,
        }
    }

    /// Every band lying wholly inside `[f_lo, f_hi]`, lowest first.
    pub fn within(f_lo: f64, f_hi: f64) -> Vec<Band> {
        if !(f_lo > 0.0 && f_hi > f_lo && f_hi.is_finite()) {
            return Vec::new();
        }
        // band n's lower edge is 10^((n - 0.5)/10 + 3)
        let first = ((10.0 * (f_lo.log10() - 3.0)) + 0.5).ceil() as i32;
        (first..)
            .map(Band::number)
            .take_while(|b| b.upper_hz <= f_hi * (1.0 + 1e-12))
            .filter(|b| b.lower_hz >= f_lo * (1.0 - 1e-12))
            .take(MAX_BANDS)
            .collect()
    }
}

/// The integral of the PSD `psd` (samples at the increasing frequencies `freqs`, straight
/// between them) from `a` to `b`, both inside the grid.
fn integral(freqs: &[f64], psd: &[f64], a: f64, b: f64) -> f64 {
    let at = |f: f64, k: usize| {
        let (f0, f1) = (freqs[k], freqs[k + 1]);
        psd[k] + (psd[k + 1] - psd[k]) * (f - f0) / (f1 - f0)
    };
    let mut sum = 0.0;
    for k in 0..freqs.len() - 1 {
        let (lo, hi) = (freqs[k].max(a), freqs[k + 1].min(b));
        if hi > lo {
            sum += 0.5 * (at(lo, k) + at(hi, k)) * (hi - lo);
        }
    }
    sum
}

/// The one-third-octave bands inside the grid `freqs` and, per band, the mean square of each
/// signal of `psds` (each sampled on `freqs`, in its unit squared per Hz) in it. Errors when
/// the grid is not increasing or a PSD is negative, not finite or of another length.
pub fn third_octave(freqs: &[f64], psds: &[&[f64]]) -> Result<(Vec<Band>, Vec<Vec<f64>>)> {
    let bad = |why: &'static str| Error::InvalidOption {
        name: "psd",
        value: format!("{} frequencies", freqs.len()),
        why,
    };
    if freqs.len() < 2 || !freqs.windows(2).all(|w| w[1] > w[0]) || !freqs[0].is_finite() {
        return Err(bad(
            "a PSD needs two or more increasing, finite frequencies",
        ));
    }
    if psds
        .iter()
        .any(|p| p.len() != freqs.len() || p.iter().any(|v| !(v.is_finite() && *v >= 0.0)))
    {
        return Err(bad(
            "each PSD holds one finite, non-negative value per frequency",
        ));
    }
    let lo = freqs.iter().copied().find(|f| *f > 0.0).unwrap_or(f64::NAN);
    let bands = Band::within(lo, freqs[freqs.len() - 1]);
    let values = bands
        .iter()
        .map(|b| {
            psds.iter()
                .map(|p| integral(freqs, p, b.lower_hz, b.upper_hz))
                .collect()
        })
        .collect();
    Ok((bands, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_are_the_standards() {
        // IEC 61260-1 base ten: band 0 is 1 kHz, band -30 is 1 Hz; edges a sixth of a decade
        // apart about the centre.
        let b = Band::number(0);
        assert_eq!((b.nominal_hz, b.centre_hz), (1000.0, 1000.0));
        let b = Band::number(-30);
        assert_eq!(b.nominal_hz, 1.0);
        assert!((b.centre_hz - 1.0).abs() < 1e-15);
        assert!((b.upper_hz / b.lower_hz - 10f64.powf(0.1)).abs() < 1e-14);
        let nominal: Vec<f64> = (-33..=-20).map(|n| Band::number(n).nominal_hz).collect();
        let want = [
            0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0,
        ];
        for (a, b) in nominal.iter().zip(want) {
            assert!((a - b).abs() < 1e-12 * b, "{a} {b}");
        }
        // 0.5 to 80 Hz holds the bands 0.5 .. 63 Hz (80 Hz's upper edge is 89 Hz)
        let inside = Band::within(0.44, 80.0);
        assert!((inside[0].nominal_hz - 0.5).abs() < 1e-12);
        assert!((inside.last().unwrap().nominal_hz - 63.0).abs() < 1e-9);
        assert_eq!(inside.len(), 22);
        assert!(Band::within(0.0, 1.0).is_empty() && Band::within(2.0, 1.0).is_empty());
    }

    #[test]
    fn band_mean_squares_are_the_integrals_of_the_psd() {
        // A PSD straight between coarse samples: each band's mean square in closed form, and
        // the bands add up to the trapezoidal integral over their span.
        let freqs: Vec<f64> = (0..=200).map(|k| 0.5 * f64::from(k)).collect();
        let g = |f: f64| 2.0 + 0.3 * f;
        let psd: Vec<f64> = freqs.iter().map(|&f| g(f)).collect();
        let (bands, v) = third_octave(&freqs, &[&psd]).unwrap();
        assert!(!bands.is_empty());
        for (b, ms) in bands.iter().zip(&v) {
            let exact = (2.0 * b.upper_hz + 0.15 * b.upper_hz * b.upper_hz)
                - (2.0 * b.lower_hz + 0.15 * b.lower_hz * b.lower_hz);
            assert!((ms[0] - exact).abs() < 1e-12 * exact, "{b:?}");
        }
        // A white PSD of 1 over the bands: each band's mean square is its width.
        let ones = vec![1.0; freqs.len()];
        let (bands, v) = third_octave(&freqs, &[&ones, &psd]).unwrap();
        for (b, ms) in bands.iter().zip(&v) {
            assert!((ms[0] - (b.upper_hz - b.lower_hz)).abs() < 1e-12 * b.upper_hz);
            assert_eq!(ms.len(), 2);
        }
        // Hostile grids are refused.
        assert!(third_octave(&[1.0], &[&[1.0]]).is_err());
        assert!(third_octave(&[1.0, 1.0], &[&[1.0, 1.0]]).is_err());
        assert!(third_octave(&[1.0, 2.0], &[&[1.0, -1.0]]).is_err());
        assert!(third_octave(&[1.0, 2.0], &[&[1.0, f64::NAN]]).is_err());
        assert!(third_octave(&[1.0, 2.0], &[&[1.0]]).is_err());
    }
}
