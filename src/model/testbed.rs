//! Small hybrid models with closed-form solutions, for validating integrators and event
//! location (each pairs a model with its reference solution).

use nalgebra::SMatrix;

use super::pwl::{ExpPolyTerm, Forcing, LinearGuard, PiecewiseLinear};
use super::{Direction, EventAction, HybridSystem, State};

/// Sign of the velocity of a 1-d.o.f. oscillator: which damping acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VelocitySign {
    /// v <= 0.
    Negative,
    /// v >= 0.
    Positive,
}

/// `x'' + 2 zeta omega0 x' + omega0^2 x = 0` with `zeta = zeta_neg` while `v < 0` and
/// `zeta_pos` while `v > 0` (both underdamped, < 1). State `[x, v]`; guard 0 is `v`.
///
/// Released at rest from `x0 > 0` it moves with `v < 0` first; every half cycle in a mode with
/// damped frequency `wd = omega0 sqrt(1 - zeta^2)` lasts `pi / wd` and multiplies the amplitude by
/// `-exp(-zeta omega0 pi / wd)`, which gives the switching instants and states in closed form
/// ([`switches`](Self::switches)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AsymmetricOscillator {
    /// Natural frequency \[rad/s\].
    pub omega0: f64,
    /// Damping ratio while moving in the negative direction.
    pub zeta_neg: f64,
    /// Damping ratio while moving in the positive direction.
    pub zeta_pos: f64,
}

impl AsymmetricOscillator {
    fn zeta(&self, m: VelocitySign) -> f64 {
        match m {
            VelocitySign::Negative => self.zeta_neg,
            VelocitySign::Positive => self.zeta_pos,
        }
    }

    /// Closed form: the first `n` switching instants and positions after release from rest at
    /// `x0 > 0`, `t = 0`.
    pub fn switches(&self, x0: f64, n: usize) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(n);
        let (mut t, mut x) = (0.0, x0);
        let mut mode = VelocitySign::Negative;
        for _ in 0..n {
            let z = self.zeta(mode);
            let wd = self.omega0 * (1.0 - z * z).sqrt();
            t += std::f64::consts::PI / wd;
            x *= -(-z * self.omega0 * std::f64::consts::PI / wd).exp();
            out.push((t, x));
            mode = match mode {
                VelocitySign::Negative => VelocitySign::Positive,
                VelocitySign::Positive => VelocitySign::Negative,
            };
        }
        out
    }

    /// Closed form: the state at `t` (after release from rest at `x0 > 0`).
    pub fn state_at(&self, x0: f64, t: f64) -> State<2> {
        let sw = self.switches(x0, 1 + (t * self.omega0) as usize);
        let (mut ts, mut xs) = (0.0, x0);
        let mut mode = VelocitySign::Negative;
        for &(tk, xk) in &sw {
            if tk > t {
                break;
            }
            ts = tk;
            xs = xk;
            mode = match mode {
                VelocitySign::Negative => VelocitySign::Positive,
                VelocitySign::Positive => VelocitySign::Negative,
            };
        }
        let z = self.zeta(mode);
        let s = z * self.omega0;
        let wd = self.omega0 * (1.0 - z * z).sqrt();
        let tau = t - ts;
        let e = (-s * tau).exp();
        State::<2>::new(
            xs * e * ((wd * tau).cos() + s / wd * (wd * tau).sin()),
            -xs * e * (self.omega0 * self.omega0 / wd) * (wd * tau).sin(),
        )
    }
}

impl HybridSystem<2> for AsymmetricOscillator {
    type Mode = VelocitySign;
    fn flow(&self, mode: VelocitySign, _t: f64, x: &State<2>) -> State<2> {
        let w = self.omega0;
        State::<2>::new(x[1], -2.0 * self.zeta(mode) * w * x[1] - w * w * x[0])
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, mode: VelocitySign, _g: usize) -> Option<Direction> {
        Some(match mode {
            VelocitySign::Negative => Direction::Rising,
            VelocitySign::Positive => Direction::Falling,
        })
    }
    fn guard(&self, _m: VelocitySign, _g: usize, _t: f64, x: &State<2>) -> f64 {
        x[1]
    }
    fn guard_rate(
        &self,
        _m: VelocitySign,
        _g: usize,
        _t: f64,
        _x: &State<2>,
        dx: &State<2>,
    ) -> Option<f64> {
        Some(dx[1])
    }
    fn on_event(
        &self,
        mode: VelocitySign,
        _g: usize,
        _t: f64,
        x: &State<2>,
    ) -> EventAction<VelocitySign, 2> {
        EventAction::Switch {
            mode: match mode {
                VelocitySign::Negative => VelocitySign::Positive,
                VelocitySign::Positive => VelocitySign::Negative,
            },
            state: *x,
        }
    }
}

impl PiecewiseLinear<2> for AsymmetricOscillator {
    fn matrix(&self, mode: VelocitySign) -> SMatrix<f64, 2, 2> {
        let w = self.omega0;
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, -2.0 * self.zeta(mode) * w)
    }
    fn forcing(&self, _mode: VelocitySign) -> Forcing<2> {
        Forcing::none()
    }
    fn linear_guard(&self, _mode: VelocitySign, _g: usize) -> LinearGuard<2> {
        LinearGuard::component(1)
    }
}

/// A ball bouncing on the ground: `y'' = -g`, impact when `y` falls through 0, reset
/// `v -> -e v`. State `[y, v]`; a single mode; guard 0 is `y` (falling).
///
/// Piecewise linear with a double zero eigenvalue and constant forcing: a defective and
/// resonant case for the exact integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BouncingBall {
    /// Gravity \[m/s^2\].
    pub g: f64,
    /// Coefficient of restitution, in (0, 1).
    pub e: f64,
}

impl BouncingBall {
    /// Closed form: the first `n` impact times after release from rest at height `h0 > 0`.
    pub fn impact_times(&self, h0: f64, n: usize) -> Vec<f64> {
        let t1 = (2.0 * h0 / self.g).sqrt();
        let v1 = self.g * t1;
        let mut out = Vec::with_capacity(n);
        let (mut t, mut v) = (t1, v1);
        for _ in 0..n {
            out.push(t);
            v *= self.e;
            t += 2.0 * v / self.g;
        }
        out
    }

    /// Closed form: the time at which the impacts accumulate (the ball comes to rest).
    pub fn accumulation_time(&self, h0: f64) -> f64 {
        let t1 = (2.0 * h0 / self.g).sqrt();
        t1 + 2.0 * self.e * t1 / (1.0 - self.e)
    }
}

impl HybridSystem<2> for BouncingBall {
    type Mode = ();
    fn flow(&self, _m: (), _t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -self.g)
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Falling)
    }
    fn guard(&self, _m: (), _g: usize, _t: f64, x: &State<2>) -> f64 {
        x[0]
    }
    fn guard_rate(&self, _m: (), _g: usize, _t: f64, _x: &State<2>, dx: &State<2>) -> Option<f64> {
        Some(dx[0])
    }
    fn on_event(&self, _m: (), _g: usize, _t: f64, x: &State<2>) -> EventAction<(), 2> {
        EventAction::Switch {
            mode: (),
            // The impact puts the ball back on the ground (the crossing is located a fraction
            // of an ulp below it).
            state: State::<2>::new(0.0, -self.e * x[1]),
        }
    }
}

impl PiecewiseLinear<2> for BouncingBall {
    fn matrix(&self, _m: ()) -> SMatrix<f64, 2, 2> {
        SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0)
    }
    fn forcing(&self, _m: ()) -> Forcing<2> {
        Forcing::none().with(ExpPolyTerm::constant(State::<2>::new(0.0, -self.g)))
    }
    fn linear_guard(&self, _m: (), _g: usize) -> LinearGuard<2> {
        LinearGuard::component(0)
    }
}

/// The closed-form reference of a test model, for a run from its [`ClosedForm::start`] at
/// `t = 0` to `t_end`. Its length and values come from the closed form alone, never from a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference<const N: usize> {
    /// Event instants in `(0, t_end]` \[s\].
    pub event_times: Vec<f64>,
    /// `true`: a run must log exactly these events. `false`: these are the first ones of an
    /// accumulation (flights longer than 1e-6 s), and a run logs them and possibly more before
    /// its Zeno stop.
    pub complete: bool,
    /// States on a grid inside the span (away from events).
    pub states: Vec<(f64, State<N>)>,
    /// Where the events accumulate \[s\], if they do before `t_end`.
    pub accumulation: Option<f64>,
}

/// A test model paired with its closed-form solution (diffsol's pattern): one generic harness
/// runs every integrator against every such model.
pub trait ClosedForm<const N: usize>: PiecewiseLinear<N> {
    /// A short name for reports.
    fn name(&self) -> &'static str;
    /// Start state and (proposed) mode at `t = 0`.
    fn start(&self) -> (State<N>, Self::Mode);
    /// The reference solution up to `t_end`.
    fn reference(&self, t_end: f64) -> Reference<N>;
}

impl AsymmetricOscillator {
    /// Closed form: every switching instant and position in `(0, t_end]` after release from
    /// rest at `x0 > 0`.
    pub fn switches_until(&self, x0: f64, t_end: f64) -> Vec<(f64, f64)> {
        let zmax = self.zeta_neg.max(self.zeta_pos);
        let half = std::f64::consts::PI / (self.omega0 * (1.0 - zmax * zmax).sqrt());
        let n = (t_end / half).ceil() as usize + 2;
        self.switches(x0, n)
            .into_iter()
            .filter(|&(t, _)| t <= t_end)
            .collect()
    }
}

impl ClosedForm<2> for AsymmetricOscillator {
    fn name(&self) -> &'static str {
        "asymmetric oscillator"
    }
    fn start(&self) -> (State<2>, VelocitySign) {
        (State::<2>::new(1.0, 0.0), VelocitySign::Negative)
    }
    fn reference(&self, t_end: f64) -> Reference<2> {
        let sw = self.switches_until(1.0, t_end);
        let states = (1..40)
            .map(|k| t_end * (k as f64 + 0.37) / 40.0)
            .filter(|t| sw.iter().all(|s| (s.0 - t).abs() > 1e-3))
            .map(|t| (t, self.state_at(1.0, t)))
            .collect();
        Reference {
            event_times: sw.iter().map(|s| s.0).collect(),
            complete: true,
            states,
            accumulation: None,
        }
    }
}

impl BouncingBall {
    /// Closed form: the state at `t` after release from rest at height `h0 > 0` (before the
    /// accumulation time; at rest on the ground after it).
    pub fn state_at(&self, h0: f64, t: f64) -> State<2> {
        let t1 = (2.0 * h0 / self.g).sqrt();
        if t < t1 {
            return State::<2>::new(h0 - 0.5 * self.g * t * t, -self.g * t);
        }
        let (mut t_imp, mut v) = (t1, self.e * self.g * t1);
        for _ in 0..10_000 {
            let flight = 2.0 * v / self.g;
            if t < t_imp + flight || flight == 0.0 {
                let s = t - t_imp;
                return State::<2>::new(v * s - 0.5 * self.g * s * s, v - self.g * s);
            }
            t_imp += flight;
            v *= self.e;
        }
        State::<2>::zeros()
    }
}

impl ClosedForm<2> for BouncingBall {
    fn name(&self) -> &'static str {
        "bouncing ball"
    }
    fn start(&self) -> (State<2>, ()) {
        (State::<2>::new(1.0, 0.0), ())
    }
    fn reference(&self, t_end: f64) -> Reference<2> {
        let t_acc = self.accumulation_time(1.0);
        let all = self.impact_times(1.0, 200);
        let event_times: Vec<f64> = all
            .windows(2)
            .take_while(|w| w[1] - w[0] > 1e-6 && w[0] <= t_end)
            .map(|w| w[0])
            .collect();
        let states = (1..40)
            .map(|k| t_end.min(t_acc) * (k as f64 + 0.37) / 40.0)
            .filter(|&t| t < t_acc - 1e-3 && all.iter().all(|&s| (s - t).abs() > 1e-3))
            .map(|t| (t, self.state_at(1.0, t)))
            .collect();
        Reference {
            event_times,
            complete: t_end < t_acc - 1e-3,
            states,
            accumulation: (t_acc < t_end).then_some(t_acc),
        }
    }
}
