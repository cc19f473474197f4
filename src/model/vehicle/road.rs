//! Road inputs of a vehicle run: a time-harmonic excitation, or road surfaces as functions of
//! distance met at the vehicle's speed (sums of harmonics, ISO 8608 realisations, bumps,
//! potholes, ramps, sampled profiles), the same under every track or one per track.
//!
//! **Distance and delays.** The frontmost track reaches road distance 0 at `t = 0`; a track
//! `dx` behind it reaches every point `dx / speed` later (the wheelbase delay). A surface given
//! per track (left and right wheel paths) replaces the default one under that track.

use std::sync::Arc;

use nalgebra::Complex;

use crate::error::{Error, Result};
use crate::model::iso8608::HarmonicProfile;
use crate::model::profile::Profile;

/// Most harmonics a surface under one track may have in a vehicle (every harmonic is a
/// forcing term of every mode; for longer roads use a sampled [`Profile`]).
pub const MAX_ROAD_HARMONICS: usize = 1024;

/// The time-harmonic road of a run: every track is `amplitude sin(2 pi freq_hz (t - delay) +
/// phase)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HarmonicRoad {
    /// Amplitude \[m\] (0: a flat road).
    pub amplitude: f64,
    /// Frequency \[Hz\] (> 0).
    pub freq_hz: f64,
}

/// One wheel path: heights as a function of distance \[m\].
#[derive(Debug, Clone, PartialEq)]
pub enum Surface {
    /// Level.
    Flat,
    /// `z(x) = sum a_i cos(2 pi n_i x + phi_i)` (see [`HarmonicProfile`]; an ISO 8608
    /// realisation is one). It continues to negative distance: a rear wheel sees it before
    /// reaching the start.
    Harmonics(HarmonicProfile),
    /// A piecewise-polynomial profile (bump, pothole, ramp, step, sampled). It holds its
    /// first value before its first knot and its last after its last.
    Profile(Profile),
}

/// The road input of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Road {
    /// A time-harmonic excitation (no speed needed unless the tracks lie at different `x`).
    Harmonic(HarmonicRoad),
    /// Surfaces met at the model's `speed`.
    Surfaces {
        /// Under every track not named in `tracks`.
        default: Surface,
        /// Surfaces of named tracks (for example the left and the right wheel path).
        tracks: Vec<(String, Surface)>,
    },
}

impl From<HarmonicRoad> for Road {
    fn from(h: HarmonicRoad) -> Self {
        Road::Harmonic(h)
    }
}

impl From<Surface> for Road {
    fn from(s: Surface) -> Self {
        Road::surface(s)
    }
}

impl Road {
    /// The same surface under every track.
    pub fn surface(s: Surface) -> Self {
        Road::Surfaces {
            default: s,
            tracks: Vec::new(),
        }
    }

    /// This road with `s` under track `name` (a [`Road::Harmonic`] becomes a flat default).
    pub fn with_track(self, name: &str, s: Surface) -> Self {
        let (default, mut tracks) = match self {
            Road::Harmonic(_) => (Surface::Flat, Vec::new()),
            Road::Surfaces { default, tracks } => (default, tracks),
        };
        tracks.retain(|(n, _)| n != name);
        tracks.push((name.to_string(), s));
        Road::Surfaces { default, tracks }
    }

    /// The harmonic excitation, if this is one.
    pub fn harmonic(&self) -> Option<HarmonicRoad> {
        match self {
            Road::Harmonic(h) => Some(*h),
            Road::Surfaces { .. } => None,
        }
    }
}

/// The road under one track, in time: `z(t) = sum Re(-i P e^{i w t}) + profile(t)`.
#[derive(Debug, Clone, Default)]
pub(crate) struct TrackInput {
    /// `(P, w)` pairs.
    pub harmonics: Vec<(Complex<f64>, f64)>,
    /// `(|P|, arg P, w)` of each pair, for [`TrackInput::at`] (set by [`TrackInput::new`]).
    polar: Vec<(f64, f64, f64)>,
    /// The profile in time (delay applied).
    pub profile: Option<Arc<Profile>>,
    /// The track's delay behind the frontmost one \[s\].
    pub delay: f64,
}

impl TrackInput {
    /// Height \[m\] and rate \[m/s\] at `t`.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let (mut z, mut zd) = (0.0, 0.0);
        for &(norm, arg, w) in &self.polar {
            let (sin, cos) = (w * t + arg).sin_cos();
            z += norm * sin;
            zd += norm * w * cos;
        }
        if let Some(pr) = &self.profile {
            z += pr.value(t);
            zd += pr.derivative(1, t);
        }
        (z, zd)
    }

    /// Rate \[m/s\] and acceleration \[m/s^2\] at `t` (the derivatives of [`Self::at`]).
    pub fn rates(&self, t: f64) -> (f64, f64) {
        let (mut zd, mut zdd) = (0.0, 0.0);
        for &(norm, arg, w) in &self.polar {
            let (sin, cos) = (w * t + arg).sin_cos();
            zd += norm * w * cos;
            zdd -= norm * w * w * sin;
        }
        if let Some(pr) = &self.profile {
            zd += pr.derivative(1, t);
            zdd += pr.derivative(2, t);
        }
        (zd, zdd)
    }

    /// Build the input of a track with phase `phase` and delay `delay` \[s\].
    pub fn new(
        road: &Road,
        name: &str,
        phase: f64,
        delay: f64,
        speed: Option<f64>,
    ) -> Result<Self> {
        let mut ti = TrackInput {
            delay,
            ..Default::default()
        };
        match road {
            Road::Harmonic(h) => {
                let omega = 2.0 * std::f64::consts::PI * h.freq_hz;
                if h.amplitude != 0.0 {
                    ti.harmonics.push((
                        Complex::from_polar(h.amplitude, phase - omega * delay),
                        omega,
                    ));
                }
            }
            Road::Surfaces { default, tracks } => {
                let surface = tracks
                    .iter()
                    .find(|(n, _)| n == name)
                    .map_or(default, |(_, s)| s);
                if matches!(surface, Surface::Flat) {
                    return Ok(ti);
                }
                let Some(v) = speed else {
                    return Err(Error::InvalidModel {
                        field: "speed".into(),
                        why: "a road surface is met at the vehicle's speed [m/s], which the model does not give".into(),
                    });
                };
                match surface {
                    Surface::Flat => {}
                    Surface::Harmonics(h) => {
                        if h.n.len() > MAX_ROAD_HARMONICS {
                            return Err(Error::InvalidParameter {
                                name: "harmonics",
                                value: h.n.len() as f64,
                                why: "a surface under one track may have at most 1024 harmonics in a vehicle; sample longer roads into a profile",
                            });
                        }
                        for ((&n, &a), &p) in h.n.iter().zip(&h.amplitude).zip(&h.phase) {
                            if !(n.is_finite() && a.is_finite() && p.is_finite()) {
                                return Err(Error::InvalidParameter {
                                    name: "harmonics",
                                    value: f64::NAN,
                                    why: "every spatial frequency, amplitude and phase must be finite",
                                });
                            }
                            let w = 2.0 * std::f64::consts::PI * n * v;
                            // a cos(w (t - delay) + p) = Re(-i P e^{iwt}), P = a e^{i(p - w delay + pi/2)}
                            ti.harmonics.push((
                                Complex::from_polar(a, p - w * delay + std::f64::consts::FRAC_PI_2),
                                w,
                            ));
                        }
                    }
                    Surface::Profile(p) => {
                        ti.profile = Some(Arc::new(p.to_time(v, delay)?));
                    }
                }
            }
        }
        ti.polar = ti
            .harmonics
            .iter()
            .map(|&(p, w)| (p.norm(), p.arg(), w))
            .collect();
        Ok(ti)
    }
}
