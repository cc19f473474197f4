//! Analyses of any model: [`periodic`] (periodic orbits with saltation matrices and Floquet
//! multipliers), [`frf`] (frequency responses to the road and response PSDs), [`modes`]
//! (modes and natural frequencies per regime), [`ride`] (ISO 2631-1 ride metrics on a road),
//! [`weighted`] (a system with the weighting filter of one output appended to its state),
//! [`weighting`] (the ISO 2631-1 frequency weightings), [`welch`] (streamed power spectral
//! densities), [`bands`] (one-third-octave bands of a PSD) and [`damper_fit`] (a damper's
//! slopes and breakpoints fitted to measured points).

pub mod bands;
pub mod damper_fit;
pub mod frf;
pub mod modes;
pub mod periodic;
pub mod ride;
pub mod weighted;
pub mod weighting;
pub mod welch;

/// A phase is reported only for a complex amplitude whose magnitude exceeds this fraction of
/// the size it was computed from (a harmonic's row over the period, the terms a frequency
/// response sums); below, the phase is NaN. So small a value is rounding (or the periodic
/// search's tolerance, a relative change of 1e-11 a period), and rounding sets its phase, not
/// the model: the even harmonics of a symmetric orbit, computed as 1e-18 m, had phases that
/// moved by 160 degrees between two builds, and a symmetric full car's roll response to an
/// in-phase road came out at 3e-17 to 2e-15 rad/m with phases from -166 to 180 degrees. The magnitude
/// is reported as computed.
pub const PHASE_FLOOR: f64 = 1e-9;

/// Whether a complex amplitude of `magnitude`, computed from terms of size `scale`, has a
/// phase worth reporting: `magnitude > PHASE_FLOOR * scale` (the one rule of steady-state
/// harmonics, frequency responses and mode shapes).
pub fn phase_resolved(magnitude: f64, scale: f64) -> bool {
    magnitude > PHASE_FLOOR * scale
}
