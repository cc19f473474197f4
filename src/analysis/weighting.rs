//! The ISO 2631-1 frequency weightings of whole-body vibration, `Wk` (vertical, seated,
//! standing, recumbent), `Wd` (horizontal) and `We` (rotational: roll, pitch and yaw of a
//! seated person), as exact rational transfer functions
//! (ISO 2631-1:1997 Annex A; the parameters as ISO 8041 tabulates them).
//!
//! `W(s) = Hh(s) Hl(s) Ht(s) Hs(s)`, with `s` the Laplace variable \[rad/s\]:
//!
//! - band limiting, 2nd-order Butterworth high pass at `f1` and low pass at `f2`
//!   (`Q1 = Q2 = 1/sqrt 2`): `Hh = s^2 / (s^2 + w1 s / Q1 + w1^2)`,
//!   `Hl = w2^2 / (s^2 + w2 s / Q2 + w2^2)`;
//! - acceleration–velocity transition: `Ht = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)`;
//! - upward step: `Hs = (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)` (absent for `Wd`
//!   and `We`).
//!
//! Each section is also given as a second-order state-space system ([`Weighting::sections`]),
//! so that the weighting can be appended to a linear model's state and solved exactly.

use crate::error::{Error, Result};
use crate::numeric::Complex64;

/// A frequency weighting of ISO 2631-1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Weighting {
    /// `Wk`: vertical (z) whole-body vibration.
    Wk,
    /// `Wd`: horizontal (x, y) whole-body vibration.
    Wd,
    /// `We`: rotational (roll, pitch, yaw) vibration of a seated person, on angular
    /// acceleration \[rad/s^2\].
    We,
}

/// The parameters of a weighting \[Hz\] (`None`: the section is absent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightingParams {
    /// High-pass corner \[Hz\].
    pub f1: f64,
    /// Low-pass corner \[Hz\].
    pub f2: f64,
    /// Acceleration–velocity transition: zero \[Hz\].
    pub f3: f64,
    /// Acceleration–velocity transition: pole pair \[Hz\] and its quality factor.
    pub f4: f64,
    /// Quality factor of the `f4` pole pair.
    pub q4: f64,
    /// Upward step: zero pair \[Hz\], its quality factor, pole pair \[Hz\], its quality factor.
    pub step: Option<(f64, f64, f64, f64)>,
}

/// One second-order section `(b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Numerator `[b2, b1, b0]`.
    pub num: [f64; 3],
    /// Denominator `[a1, a0]` (monic).
    pub den: [f64; 2],
}

impl Section {
    /// The value at `s`.
    pub fn at(&self, s: Complex64) -> Complex64 {
        let [b2, b1, b0] = self.num;
        let [a1, a0] = self.den;
        (s * s * b2 + s * b1 + b0) / (s * s + s * a1 + a0)
    }

    /// A state-space realisation `dx/dt = A x + B u`, `y = C x + D u` (controllable
    /// canonical form, two states).
    pub fn state_space(&self) -> ([[f64; 2]; 2], [f64; 2], [f64; 2], f64) {
        let [b2, b1, b0] = self.num;
        let [a1, a0] = self.den;
        // y = b2 u + (b1 - b2 a1) x2 + (b0 - b2 a0) x1 with x1' = x2, x2' = -a0 x1 - a1 x2 + u
        (
            [[0.0, 1.0], [-a0, -a1]],
            [0.0, 1.0],
            [b0 - b2 * a0, b1 - b2 * a1],
            b2,
        )
    }
}

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

impl Weighting {
    /// The weighting named `name` (`wk`, `wd`, `we`, case-insensitive).
    pub fn from_name(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "wk" => Ok(Weighting::Wk),
            "wd" => Ok(Weighting::Wd),
            "we" => Ok(Weighting::We),
            _ => Err(Error::InvalidOption {
                name: "filter",
                value: crate::error::clip(name),
                why: "unknown weighting; known: wk, wd, we",
            }),
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wk => "wk",
            Weighting::Wd => "wd",
            Weighting::We => "we",
        }
    }

    /// The parameters of ISO 2631-1 Table A.2 (as ISO 8041 gives them).
    pub fn params(self) -> WeightingParams {
        match self {
            Weighting::Wk => WeightingParams {
                f1: 0.4,
                f2: 100.0,
                f3: 12.5,
                f4: 12.5,
                q4: 0.63,
                step: Some((2.37, 0.91, 3.35, 0.91)),
            },
            Weighting::Wd => WeightingParams {
                f1: 0.4,
                f2: 100.0,
                f3: 2.0,
                f4: 2.0,
                q4: 0.63,
                step: None,
            },
            Weighting::We => WeightingParams {
                f1: 0.4,
                f2: 100.0,
                f3: 1.0,
                f4: 1.0,
                q4: 0.63,
                step: None,
            },
        }
    }

    /// The second-order sections, in order: high pass, low pass, transition, step.
    pub fn sections(self) -> Vec<Section> {
        let p = self.params();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let (w1, w2, w3, w4) = (TWO_PI * p.f1, TWO_PI * p.f2, TWO_PI * p.f3, TWO_PI * p.f4);
        let mut out = vec![
            Section {
                num: [1.0, 0.0, 0.0],
                den: [w1 / q, w1 * w1],
            },
            Section {
                num: [0.0, 0.0, w2 * w2],
                den: [w2 / q, w2 * w2],
            },
            // (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2) = (w4^2/w3) (s + w3) / (s^2 + w4 s/Q4 + w4^2)
            Section {
                num: [0.0, w4 * w4 / w3, w4 * w4],
                den: [w4 / p.q4, w4 * w4],
            },
        ];
        if let Some((f5, q5, f6, q6)) = p.step {
            let (w5, w6) = (TWO_PI * f5, TWO_PI * f6);
            out.push(Section {
                num: [1.0, w5 / q5, w5 * w5],
                den: [w6 / q6, w6 * w6],
            });
        }
        out
    }

    /// The transfer function at the complex frequency `s` \[rad/s\].
    pub fn transfer(self, s: Complex64) -> Complex64 {
        self.sections()
            .iter()
            .fold(Complex64::new(1.0, 0.0), |acc, sec| acc * sec.at(s))
    }

    /// The magnitude `|W(i 2 pi f)|` at `f` \[Hz\].
    pub fn magnitude(self, f_hz: f64) -> f64 {
        self.transfer(Complex64::new(0.0, TWO_PI * f_hz)).norm()
    }
}

/// The nominal one-third-octave band centres of ISO 2631-1 Table 3, 0.1 to 400 Hz, and the
/// exact centres `10^(n/10)` they stand for. The standard's table of weighting factors is
/// computed at the nominal frequencies: every entry is reproduced to its printed figures there,
/// while at the exact centres several differ by 1-3 %.
pub fn third_octave_bands() -> Vec<(f64, f64)> {
    const NOMINAL: [f64; 37] = [
        0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15,
        4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0,
        125.0, 160.0, 200.0, 250.0, 315.0, 400.0,
    ];
    NOMINAL
        .iter()
        .enumerate()
        .map(|(i, &f)| (f, 10f64.powf((i as f64 - 10.0) / 10.0)))
        .collect()
}
