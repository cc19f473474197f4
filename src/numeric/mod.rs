//! Scalar root finding, below the event layer and the exact integrator that both use it:
//! a bracketing root finder in the spirit of Brent–Dekker ([`find_root`]), safeguarded
//! Newton and Halley brackets on a function that gives its own derivatives
//! (`newton_bracket`, `halley_bracket`), and `settle`, which closes a bracket found on a
//! closed form of a guard on the system's own guard.
//!
//! Every finder keeps its bracket explicitly, with the function on the side before the
//! crossing at one end and after it at the other, and reports the post-crossing end: an
//! event is located where its guard already has its new sign.

mod root;
mod settle;

pub use root::{Bracket, find_root};
pub(crate) use root::{Probe, halley_bracket, newton_bracket};
pub use settle::GuardRoot;
pub(crate) use settle::settle;

/// A complex number of two `f64` (nalgebra's `Complex<f64>`, num-complex's `Complex64`).
pub type Complex64 = nalgebra::Complex<f64>;

/// Sign of `v`: -1, 0 or +1.
#[inline]
pub(crate) fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}
