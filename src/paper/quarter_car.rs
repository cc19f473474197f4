//! The 2-d.o.f. quarter car with an asymmetric suspension damper (the paper's Eq. 1–3).
//!
//! Coordinates (the paper's): `y1 = x1 - x0` (tyre spring extension), `y2 = x2 - x1`
//! (suspension spring extension), `y3 = dy1/dt`, `y4 = dy2/dt`. Ground input
//! `x0 = delta0 sin(omega t)` with `delta0 = 1`, so displacements are in units of `delta0` and
//! velocities in units of `delta0` per second (divide by `omega` for the paper's `omega delta0`).
//!
//! ```text
//! m1 y3' + c1 y3 + k1 y1 - (c2 y4 + k2 y2) = m1 omega^2 sin(omega t)
//! m2 y3' + m2 y4' + c2 y4 + k2 y2          = m2 omega^2 sin(omega t)
//! c2 = c2_compression while y4 <= 0 (Compression), c2_rebound while y4 >= 0 (Rebound)
//! ```

use nalgebra::{Complex, SMatrix};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::{
    Direction, EventAction, ExpPolyTerm, Forcing, HybridSystem, Ivp, LinearGuard, PiecewiseLinear,
    QuarterCarParams, State, pwl_departure_sign,
};
use crate::numeric::Complex64;

/// The damper's mode: which damping coefficient acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DamperMode {
    /// `dy2/dt <= 0`: the suspension shortens; coefficient `c2_compression` (the paper's c-).
    Compression,
    /// `dy2/dt >= 0`: the suspension extends; coefficient `c2_rebound` (the paper's c+).
    Rebound,
}

impl DamperMode {
    /// The other mode.
    pub fn other(self) -> Self {
        match self {
            DamperMode::Compression => DamperMode::Rebound,
            DamperMode::Rebound => DamperMode::Compression,
        }
    }
    /// Lower-case name, as in files.
    pub fn name(self) -> &'static str {
        match self {
            DamperMode::Compression => "compression",
            DamperMode::Rebound => "rebound",
        }
    }
    /// Both modes, compression first.
    pub const ALL: [DamperMode; 2] = [DamperMode::Compression, DamperMode::Rebound];
}

/// The paper's maths on its parameters: damping per damper mode, Eq. (13)'s equivalent
/// damping, Eq. (5)'s characteristic polynomial and the flow matrix in the paper's coordinates.
impl QuarterCarParams {
    /// Suspension damping in `mode` \[N s/m\].
    pub fn c2(&self, mode: DamperMode) -> f64 {
        match mode {
            DamperMode::Compression => self.c2_compression,
            DamperMode::Rebound => self.c2_rebound,
        }
    }

    /// The equivalent linear damping of Eq. (13): `(c+ + c-) / 2` \[N s/m\].
    pub fn c_eq(&self) -> f64 {
        0.5 * (self.c2_compression + self.c2_rebound)
    }

    /// The same car with both damping coefficients replaced by [`c_eq`](Self::c_eq).
    pub fn linearised(&self) -> Self {
        QuarterCarParams {
            c2_compression: self.c_eq(),
            c2_rebound: self.c_eq(),
            ..*self
        }
    }

    /// Coefficients of the characteristic polynomial Delta(s) of Eq. (5) in `mode`, highest
    /// power first: `[m1 m2, (m1+m2) c2 + m2 c1, (m1+m2) k2 + m2 k1 + c1 c2, c1 k2 + c2 k1, k1 k2]`.
    pub fn characteristic_polynomial(&self, mode: DamperMode) -> [f64; 5] {
        let QuarterCarParams {
            m1, m2, c1, k1, k2, ..
        } = *self;
        let c2 = self.c2(mode);
        [
            m1 * m2,
            (m1 + m2) * c2 + m2 * c1,
            (m1 + m2) * k2 + m2 * k1 + c1 * c2,
            c1 * k2 + c2 * k1,
            k1 * k2,
        ]
    }

    /// The matrix `A` of `dy/dt = A y + f(t)` in `mode`.
    pub fn matrix(&self, mode: DamperMode) -> SMatrix<f64, 4, 4> {
        let QuarterCarParams {
            m1, m2, c1, k1, k2, ..
        } = *self;
        let c2 = self.c2(mode);
        let q = 1.0 / m1 + 1.0 / m2;
        SMatrix::<f64, 4, 4>::new(
            0.0,
            0.0,
            1.0,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            -k1 / m1,
            k2 / m1,
            -c1 / m1,
            c2 / m1, //
            k1 / m1,
            -q * k2,
            c1 / m1,
            -q * c2,
        )
    }
}

/// The asymmetric quarter car under harmonic ground input `x0 = sin(omega t)`.
///
/// ```
/// use jounce::model::{HybridSystem, QuarterCarParams};
/// use jounce::paper::{DamperMode, QuarterCar};
/// let car = QuarterCar::new(QuarterCarParams::paper(), 2.0)?;
/// let ivp = car.ivp_from_rest(1.0);
/// // Eq. (12) at rest: the damper starts in compression.
/// assert_eq!(car.resolve_start_mode(ivp.mode, 0.0, &ivp.x0), DamperMode::Compression);
/// # Ok::<(), jounce::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    params: QuarterCarParams,
    omega: f64,
    // Cached flow coefficients.
    a: [SMatrix<f64, 4, 4>; 2],
}

impl QuarterCar {
    /// The car with validated `params`, excited at `freq_hz` \[Hz\] (> 0).
    pub fn new(params: QuarterCarParams, freq_hz: f64) -> Result<Self> {
        params.validate()?;
        if !(freq_hz.is_finite() && freq_hz > 0.0) {
            return Err(Error::InvalidParameter {
                name: "freq_hz",
                value: freq_hz,
                why: "the excitation frequency must be finite and > 0",
            });
        }
        Ok(QuarterCar {
            params,
            omega: 2.0 * std::f64::consts::PI * freq_hz,
            a: [
                params.matrix(DamperMode::Compression),
                params.matrix(DamperMode::Rebound),
            ],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &QuarterCarParams {
        &self.params
    }

    /// Excitation angular frequency omega \[rad/s\].
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Excitation frequency \[Hz\].
    pub fn freq_hz(&self) -> f64 {
        self.omega / (2.0 * std::f64::consts::PI)
    }

    /// Excitation period \[s\].
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }

    /// The linearised car (Eq. 13) at the same frequency.
    pub fn linearised(&self) -> Self {
        QuarterCar::new(self.params.linearised(), self.freq_hz()).expect("validated already")
    }

    /// Ground displacement x0(t) = sin(omega t) \[delta0\].
    pub fn ground(&self, t: f64) -> f64 {
        (self.omega * t).sin()
    }

    /// Ground velocity dx0/dt \[delta0/s\].
    pub fn ground_velocity(&self, t: f64) -> f64 {
        self.omega * (self.omega * t).cos()
    }

    /// The state at rest before the input starts: y1 = y2 = y4 = 0, y3 = -omega.
    pub fn rest_state(&self) -> State<4> {
        State::<4>::new(0.0, 0.0, -self.omega, 0.0)
    }

    /// The paper's initial-value problem: from rest at t = 0 until `t_end` \[s\].
    pub fn ivp_from_rest(&self, t_end: f64) -> Ivp<DamperMode, 4> {
        Ivp {
            t0: 0.0,
            t_end,
            x0: self.rest_state(),
            mode: DamperMode::Compression,
        }
    }

    /// d2y2/dt2 by Eq. (12) (valid in either mode where y4 = 0).
    pub fn suspension_acceleration(&self, mode: DamperMode, x: &State<4>) -> f64 {
        let p = &self.params;
        ((p.c1 * x[2] + p.k1 * x[0]) - (1.0 + p.m1 / p.m2) * (p.c2(mode) * x[3] + p.k2 * x[1]))
            / p.m1
    }

    fn idx(mode: DamperMode) -> usize {
        match mode {
            DamperMode::Compression => 0,
            DamperMode::Rebound => 1,
        }
    }
}

impl HybridSystem<4> for QuarterCar {
    type Mode = DamperMode;

    fn flow(&self, mode: DamperMode, t: f64, x: &State<4>) -> State<4> {
        let mut dx = self.a[Self::idx(mode)] * x;
        dx[2] += self.omega * self.omega * (self.omega * t).sin();
        dx
    }

    fn guard_count(&self) -> usize {
        1
    }

    fn guard_direction(&self, mode: DamperMode, _guard: usize) -> Option<Direction> {
        Some(match mode {
            DamperMode::Compression => Direction::Rising,
            DamperMode::Rebound => Direction::Falling,
        })
    }

    fn guard(&self, _mode: DamperMode, _guard: usize, _t: f64, x: &State<4>) -> f64 {
        x[3]
    }

    fn guard_rate(
        &self,
        _mode: DamperMode,
        _guard: usize,
        _t: f64,
        _x: &State<4>,
        dx: &State<4>,
    ) -> Option<f64> {
        Some(dx[3])
    }

    fn on_event(
        &self,
        mode: DamperMode,
        _guard: usize,
        _t: f64,
        x: &State<4>,
    ) -> EventAction<DamperMode, 4> {
        EventAction::Switch {
            mode: mode.other(),
            state: *x,
        }
    }

    fn guard_name(&self, _guard: usize) -> String {
        "dy2/dt".into()
    }

    /// The paper's rule: off the switching surface the sign of `dy2/dt` decides; on it
    /// (`dy2/dt = 0`) the sign of `d2y2/dt2` from Eq. (12). If that is zero too (grazing), the
    /// proposed mode is kept.
    fn resolve_start_mode(&self, mode: DamperMode, _t: f64, x: &State<4>) -> DamperMode {
        let v = if x[3] != 0.0 {
            x[3]
        } else {
            self.suspension_acceleration(mode, x)
        };
        if v < 0.0 {
            DamperMode::Compression
        } else if v > 0.0 {
            DamperMode::Rebound
        } else {
            mode
        }
    }

    /// Every order of `dy2/dt`'s derivatives, exactly ([`pwl_departure_sign`]).
    fn departure_sign(&self, mode: DamperMode, guard: usize, t: f64, x: &State<4>) -> f64 {
        pwl_departure_sign(
            &self.matrix(mode),
            &self.forcing(mode),
            &self.linear_guard(mode, guard),
            t,
            x,
        )
    }
}

impl PiecewiseLinear<4> for QuarterCar {
    fn matrix(&self, mode: DamperMode) -> SMatrix<f64, 4, 4> {
        self.a[Self::idx(mode)]
    }

    fn forcing(&self, _mode: DamperMode) -> Forcing<4> {
        let w = self.omega;
        Forcing::none().with(ExpPolyTerm::sin(w, State::<4>::new(0.0, 0.0, w * w, 0.0)))
    }

    fn linear_guard(&self, _mode: DamperMode, _guard: usize) -> LinearGuard<4> {
        LinearGuard::component(3)
    }
}

/// The roots of Delta(s) for `mode` from the companion matrix, each pair ordered by
/// increasing magnitude, positive imaginary part first.
pub fn characteristic_roots(params: &QuarterCarParams, mode: DamperMode) -> [Complex<f64>; 4] {
    let p = params.characteristic_polynomial(mode);
    quartic_roots(&p)
}

pub(crate) fn horner(p: &[f64], s: Complex64) -> Complex64 {
    p.iter()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * s + c)
}

pub(crate) fn horner_derivative(p: &[f64], s: Complex64) -> Complex64 {
    let n = p.len() - 1;
    p.iter()
        .take(n)
        .enumerate()
        .fold(Complex64::new(0.0, 0.0), |acc, (i, &c)| {
            acc * s + c * (n - i) as f64
        })
}

/// All four roots of the real quartic `p[0] s^4 + ... + p[4]` (`p[0] != 0`): eigenvalues of the
/// companion matrix (faer), each polished by Newton's method on the polynomial. Ordered as two
/// pairs by increasing magnitude, within a pair the root with positive imaginary part first.
pub fn quartic_roots(p: &[f64; 5]) -> [Complex64; 4] {
    let a0 = p[0];
    let comp = faer::Mat::<f64>::from_fn(4, 4, |i, j| {
        if i == 0 {
            -p[j + 1] / a0
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let mut r: Vec<Complex64> = match comp.eigenvalues() {
        Ok(v) => v,
        Err(_) => vec![Complex64::new(f64::NAN, f64::NAN); 4],
    };
    for z in r.iter_mut() {
        for _ in 0..4 {
            let d = horner_derivative(p, *z);
            if d.norm() == 0.0 {
                break;
            }
            let step = horner(p, *z) / d;
            *z -= step;
            if step.norm() <= 1e-17 * z.norm() {
                break;
            }
        }
    }
    r.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(b.im.total_cmp(&a.im)));
    [r[0], r[1], r[2], r[3]]
}
