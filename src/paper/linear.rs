//! The linearised model (Eq. 13) in closed form, whose steady state is a single harmonic, and
//! Eq. (15)'s estimate of the mean suspension extension from its amplitude.

use nalgebra::{SMatrix, SVector};

use super::quarter_car::DamperMode;
use super::stats::Quantity;
use crate::model::{QuarterCarParams, State};
use crate::numeric::Complex64;

/// Steady-state response of the linearised car (`c2 = c_eq` in both directions) to
/// `x0 = sin(omega t)`: every quantity is `Re(X e^{i omega t})` with a complex amplitude `X`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearResponse {
    /// Excitation frequency \[Hz\].
    pub freq_hz: f64,
    /// Angular frequency \[rad/s\].
    pub omega: f64,
    /// Complex amplitudes of the state y1..y4.
    pub phasor: SVector<Complex64, 4>,
    /// Eq. (15)'s estimate of mean(y2) from this response's alternating y2 amplitude and the
    /// non-linear car's damping asymmetry \[delta0\].
    pub eq15_mean_y2: f64,
}

/// The linearised car's steady state at `freq_hz`.
pub fn linear_response(params: &QuarterCarParams, freq_hz: f64) -> LinearResponse {
    let lin = params.linearised();
    let omega = 2.0 * std::f64::consts::PI * freq_hz;
    let a = lin
        .matrix(DamperMode::Compression)
        .map(|v| Complex64::new(v, 0.0));
    let iw = Complex64::new(0.0, omega);
    let m = SMatrix::<Complex64, 4, 4>::identity() * iw - a;
    let rhs = SVector::<Complex64, 4>::new(
        Complex64::new(0.0, 0.0),
        Complex64::new(0.0, 0.0),
        Complex64::new(0.0, -omega * omega),
        Complex64::new(0.0, 0.0),
    );
    let phasor = m
        .lu()
        .solve(&rhs)
        .unwrap_or_else(|| SVector::<Complex64, 4>::repeat(Complex64::new(f64::NAN, f64::NAN)));
    let eq15_mean_y2 = eq15_mean(params, freq_hz, phasor[1].norm());
    LinearResponse {
        freq_hz,
        omega,
        phasor,
        eq15_mean_y2,
    }
}

impl LinearResponse {
    /// The state y1..y4 at `t`.
    pub fn state_at(&self, t: f64) -> State<4> {
        let e = Complex64::new(0.0, self.omega * t).exp();
        (self.phasor * e).map(|c| c.re)
    }

    /// The complex amplitude of a quantity (normalised as in [`Quantity`]).
    pub fn quantity_phasor(&self, q: Quantity) -> Complex64 {
        let y = &self.phasor;
        let x0 = Complex64::new(0.0, -1.0); // sin = Re(-i e^{iwt})
        let w = self.omega;
        match q {
            Quantity::X1 => y[0] + x0,
            Quantity::X2 => y[1] + y[0] + x0,
            Quantity::Y1 => y[0],
            Quantity::Y2 => y[1],
            Quantity::V1 => (y[2] + Complex64::new(w, 0.0)) / w,
            Quantity::V2 => (y[3] + y[2] + Complex64::new(w, 0.0)) / w,
        }
    }

    /// Value of a quantity at `t`.
    pub fn quantity_at(&self, q: Quantity, t: f64) -> f64 {
        (self.quantity_phasor(q) * Complex64::new(0.0, self.omega * t).exp()).re
    }

    /// Amplitude (= half peak-to-peak) of a quantity; its r.m.s. is this over sqrt(2) and its
    /// mean is zero.
    pub fn amplitude(&self, q: Quantity) -> f64 {
        self.quantity_phasor(q).norm()
    }
}

/// Eq. (15): the mean suspension extension that makes the mean damper force vanish, from an
/// alternating amplitude `delta_2a` of y2: `-(c+ - c-) omega / (pi k2) delta_2a`.
pub fn eq15_mean(params: &QuarterCarParams, freq_hz: f64, delta_2a: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * freq_hz;
    -(params.c2_rebound - params.c2_compression) * omega / (std::f64::consts::PI * params.k2)
        * delta_2a
}

/// The slope Eq. (15) predicts for mean(y2) / (alternating y2) against frequency:
/// `-2 (c+ - c-) / k2` \[1/Hz\].
pub fn eq15_slope(params: &QuarterCarParams) -> f64 {
    -2.0 * (params.c2_rebound - params.c2_compression) / params.k2
}
