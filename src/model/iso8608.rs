//! ISO 8608 random roads as sums of harmonics in distance.
//!
//! ISO 8608 classifies roads by the displacement power spectral density
//! `Gd(n) = Gd(n0) (n / n0)^-2` (`n` the spatial frequency in cycles/m, `n0 = 0.1` cycle/m),
//! with `Gd(n0)` the geometric mean of each class: A 16, B 64, C 256, D 1024, E 4096,
//! F 16384, G 65536, H 262144, in `10^-6 m^3`.
//!
//! A realisation is `z(x) = sum_i a_i cos(2 pi n_i x + phi_i)`, one harmonic drawn inside each
//! of `count` equal bands of `[n_min, n_max]`, `a_i = sqrt(2 Gd(n_i) dn)`, phases drawn
//! uniformly, all from a seeded generator written here (the same road on every platform and
//! version). Why the frequencies are drawn and what the variance is: `docs/roads.md`.

use crate::error::{Error, Result};
use crate::model::profile::{MAX_KNOTS, Profile};
use rayon::prelude::*;

/// Reference spatial frequency of ISO 8608 \[cycles/m\].
pub const N0: f64 = 0.1;

/// Most harmonic evaluations [`HarmonicProfile::sampled`] may do (harmonics times samples).
pub const MAX_SAMPLED_TERMS: f64 = 2e9;

/// Samples of a sampled profile synthesised from one start ([`HarmonicProfile::sampled`]).
pub const SYNTHESIS_BLOCK: usize = 1024;

/// Most harmonics a generated road may have.
pub const MAX_HARMONICS: usize = 100_000;

/// An ISO 8608 road class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Iso8608Class {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl Iso8608Class {
    /// The class named by one letter `A`..`H` (case-insensitive).
    pub fn from_name(name: &str) -> Result<Self> {
        use Iso8608Class::*;
        Ok(match name.to_ascii_uppercase().as_str() {
            "A" => A,
            "B" => B,
            "C" => C,
            "D" => D,
            "E" => E,
            "F" => F,
            "G" => G,
            "H" => H,
            _ => {
                return Err(Error::InvalidOption {
                    name: "class",
                    value: crate::error::clip(name),
                    why: "an ISO 8608 class is one of A, B, C, D, E, F, G, H",
                });
            }
        })
    }

    /// `Gd(n0)`, the geometric mean of the class \[m^3\].
    pub fn gd_n0(self) -> f64 {
        let k = self as i32; // A = 0
        16e-6 * 4f64.powi(k)
    }

    /// The displacement PSD `Gd(n)` \[m^3\] at `n` \[cycles/m\].
    pub fn gd(self, n: f64) -> f64 {
        self.gd_n0() * (n / N0).powi(-2)
    }

    /// `integral Gd(n) dn` over `[n_min, n_max]` \[m^2\]: the variance of the road height
    /// in that band.
    pub fn band_variance(self, n_min: f64, n_max: f64) -> f64 {
        self.gd_n0() * N0 * N0 * (1.0 / n_min - 1.0 / n_max)
    }
}

/// A road profile as a sum of harmonics in distance.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicProfile {
    /// Spatial frequencies \[cycles/m\].
    pub n: Vec<f64>,
    /// Amplitudes \[m\].
    pub amplitude: Vec<f64>,
    /// Phases \[rad\].
    pub phase: Vec<f64>,
}

/// splitmix64: a tiny, well-tested generator, fixed here so that roads are reproducible.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)` (53 random bits).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

impl HarmonicProfile {
    /// An ISO 8608 road of `class`: `count` harmonics, one at a spatial frequency drawn
    /// uniformly inside each of `count` equal bands covering `[n_min, n_max]` \[cycles/m\],
    /// with random phases, all from `seed` (see the [module](self) documentation: the road
    /// does not repeat).
    pub fn iso8608(
        class: Iso8608Class,
        n_min: f64,
        n_max: f64,
        count: usize,
        seed: u64,
    ) -> Result<Self> {
        if !(n_min.is_finite() && n_min > 0.0) {
            return Err(Error::InvalidParameter {
                name: "n_min",
                value: n_min,
                why: "the lowest spatial frequency must be finite and > 0 [cycles/m]",
            });
        }
        if !(n_max.is_finite() && n_max > n_min) {
            return Err(Error::InvalidParameter {
                name: "n_max",
                value: n_max,
                why: "the highest spatial frequency must be finite and above n_min [cycles/m]",
            });
        }
        if count == 0 || count > MAX_HARMONICS {
            return Err(Error::InvalidParameter {
                name: "count",
                value: count as f64,
                why: "the number of harmonics must lie in 1..=100000",
            });
        }
        let dn = (n_max - n_min) / count as f64;
        let mut rng = SplitMix64::new(seed);
        let mut p = HarmonicProfile {
            n: Vec::with_capacity(count),
            amplitude: Vec::with_capacity(count),
            phase: Vec::with_capacity(count),
        };
        for i in 0..count {
            // the phase first, then the place in the band
            let phase = 2.0 * std::f64::consts::PI * rng.next_f64();
            let n = n_min + (i as f64 + rng.next_f64()) * dn;
            p.n.push(n);
            p.amplitude.push((2.0 * class.gd(n) * dn).sqrt());
            p.phase.push(phase);
        }
        Ok(p)
    }

    /// The height at distance `x` \[m\].
    pub fn height(&self, x: f64) -> f64 {
        let tau = 2.0 * std::f64::consts::PI;
        self.n
            .iter()
            .zip(&self.amplitude)
            .zip(&self.phase)
            .map(|((&n, &a), &p)| a * (tau * n * x + p).cos())
            .sum()
    }

    /// The heights at `x0 + j dx`, `j = 0..len`, given each harmonic's turn over one spacing
    /// `(sin, cos)(2 pi n dx)`: each harmonic's phasor `a exp(i (2 pi n x0 + phi))` from the
    /// sine and cosine at `x0` (as [`height`](Self::height) takes them), then turned by its
    /// spacing's rotation sample by sample. Each turn rounds to about an ulp, so over a block
    /// of [`SYNTHESIS_BLOCK`] samples the heights stay within a few `1e-13` of the amplitudes'
    /// sum from the direct cosines: below the direct sum's own error from rounding its
    /// arguments `2 pi n x` (2e-12 rad at 1 km). A cosine costs about 50 instructions, a turn
    /// six multiplications and additions, in one pass with the sum over four lanes of
    /// harmonics (interleaved partial sums in a fixed order, which the compiler keeps in
    /// vector registers).
    fn block_heights(&self, x0: f64, len: usize, (ts, tc): &(Vec<f64>, Vec<f64>)) -> Vec<f64> {
        const LANES: usize = 4;
        let tau = 2.0 * std::f64::consts::PI;
        let (mut re, mut im): (Vec<f64>, Vec<f64>) = (self.n.iter())
            .zip(&self.phase)
            .zip(&self.amplitude)
            .map(|((&n, &p), &a)| {
                let (s, c) = (tau * n * x0 + p).sin_cos();
                (a * c, a * s)
            })
            .unzip();
        let k4 = re.len() / LANES * LANES;
        let mut out = Vec::with_capacity(len);
        for _ in 0..len {
            let mut acc = [0.0f64; LANES];
            let lanes = (re[..k4].chunks_exact_mut(LANES))
                .zip(im[..k4].chunks_exact_mut(LANES))
                .zip(
                    tc[..k4]
                        .chunks_exact(LANES)
                        .zip(ts[..k4].chunks_exact(LANES)),
                );
            for ((r, i), (c, s)) in lanes {
                for l in 0..LANES {
                    let (x, y) = (r[l], i[l]);
                    acc[l] += x;
                    r[l] = x * c[l] - y * s[l];
                    i[l] = x * s[l] + y * c[l];
                }
            }
            let mut rest = 0.0;
            for k in k4..re.len() {
                let (x, y) = (re[k], im[k]);
                rest += x;
                re[k] = x * tc[k] - y * ts[k];
                im[k] = x * ts[k] + y * tc[k];
            }
            out.push(((acc[0] + acc[1]) + (acc[2] + acc[3])) + rest);
        }
        out
    }

    /// The heights at `x_i = i dx`, `i = 0..=length/dx` (rounded to the nearest count),
    /// interpolated linearly (`cubic = false`) or by a natural cubic spline: a sampled
    /// profile for the exact integrator, whose knots are forcing breakpoints. The heights
    /// are [`height`](Self::height)'s to within a few `1e-13` of the amplitudes' sum (turned
    /// phasors; see `block_heights`).
    pub fn sampled(&self, length: f64, dx: f64, cubic: bool) -> Result<Profile> {
        if !(dx.is_finite() && dx > 0.0) {
            return Err(Error::InvalidParameter {
                name: "dx",
                value: dx,
                why: "the sample spacing must be finite and > 0 [m]",
            });
        }
        if !(length.is_finite() && length > 0.0) {
            return Err(Error::InvalidParameter {
                name: "length",
                value: length,
                why: "the road length must be finite and > 0 [m]",
            });
        }
        let segments = (length / dx).round();
        if !(segments >= 2.0 && segments < MAX_KNOTS as f64) {
            return Err(Error::InvalidParameter {
                name: "length",
                value: length,
                why: "length / dx must give 2 to 999,999 segments",
            });
        }
        if segments * self.n.len() as f64 > MAX_SAMPLED_TERMS {
            return Err(Error::InvalidParameter {
                name: "dx",
                value: dx,
                why: "harmonics x samples exceeds 2e9 (several seconds of work): fewer harmonics, a shorter road or a coarser dx",
            });
        }
        let x: Vec<f64> = (0..=segments as usize).map(|i| i as f64 * dx).collect();
        // Up to 2e9 terms, in blocks of `SYNTHESIS_BLOCK` samples over the cores, each block
        // from its own start (the same numbers on any pool); a stop request
        // ([`crate::cancel`]) is honoured before each block.
        let tau = 2.0 * std::f64::consts::PI;
        let turn: (Vec<f64>, Vec<f64>) = self.n.iter().map(|&n| (tau * n * dx).sin_cos()).unzip();
        let blocks: Vec<Vec<f64>> = x
            .par_chunks(SYNTHESIS_BLOCK)
            .map(|block| {
                crate::cancel::check()?;
                Ok(self.block_heights(block[0], block.len(), &turn))
            })
            .collect::<Result<_>>()?;
        let z = blocks.concat();
        if cubic {
            Profile::cubic(&x, &z)
        } else {
            Profile::linear(&x, &z)
        }
    }

    /// The variance of the height over an infinitely long road, `sum a_i^2 / 2` \[m^2\].
    pub fn variance(&self) -> f64 {
        self.amplitude.iter().map(|a| a * a / 2.0).sum()
    }
}
