//! A piecewise-linear system with the ISO 2631-1 weighting of one output's acceleration
//! appended to its state ([`Weighted`]).
//!
//! For an output row `c` (a body point's vertical position), the acceleration
//! `a = c . (A_m x + f_m(t))` is linear in the state in every mode, so the weighting's
//! second-order sections (see [`weighting`](super::weighting)) in series, driven by `a`,
//! extend the system to `[x; w]` with
//!
//! ```text
//! d/dt [x; w] = [[A_m, 0], [b c^T A_m, F]] [x; w] + [f_m(t); b c . f_m(t)],   a_w = p . w
//! ```
//!
//! The guards and resets act on `x` alone, so the exact integrator solves the filter in
//! closed form with the car.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, SMatrix};

use super::weighting::{Section, Weighting};
use crate::error::{Error, Result};
use crate::model::{
    Coordinates, Direction, EventAction, ExpPolyTerm, Forcing, HybridSystem, InputTerm,
    LinearGuard, PiecewiseLinear, State,
};
use crate::numeric::Complex64;

/// The section that passes its input unchanged, `(s^2 + a1 s + a0) / (s^2 + a1 s + a0)`, to
/// fill an extended state: its realisation's output row is zero and its feedthrough one, so
/// its states (a pole pair at 20 Hz, Q = 1/sqrt 2, apart from every weighting's poles)
/// follow the input without reaching the output.
pub const UNITY_SECTION: Section = Section {
    num: [1.0, UNITY_W * std::f64::consts::SQRT_2, UNITY_W * UNITY_W],
    den: [UNITY_W * std::f64::consts::SQRT_2, UNITY_W * UNITY_W],
};

/// The unity section's pole frequency \[rad/s\] (20 Hz).
const UNITY_W: f64 = 2.0 * std::f64::consts::PI * 20.0;

/// A piecewise-linear system with a frequency weighting of one linear output's time
/// derivative appended to its state: `N` the system's dimension, `M = N + 2 x sections` the
/// extended one (checked at construction).
#[derive(Debug, Clone)]
pub struct Weighted<'a, S, const N: usize, const M: usize> {
    sys: &'a S,
    /// The output is `row . dx/dt`.
    row: State<N>,
    /// Filter matrix, input column, output row.
    fa: DMatrix<f64>,
    fb: DVector<f64>,
    out: DVector<f64>,
}

impl<'a, S: PiecewiseLinear<N>, const N: usize, const M: usize> Weighted<'a, S, N, M> {
    /// `sys` with `weighting` applied to `row . dx/dt` (for a vehicle: `row` selects the
    /// velocity of a body point, so the filter sees its acceleration). A weighting of fewer
    /// sections than `M - N` states hold is followed by exact unity sections
    /// ([`UNITY_SECTION`]: `(s^2 + a1 s + a0) / (s^2 + a1 s + a0)`, whose states the output
    /// does not see), so that one extended dimension serves every weighting.
    pub fn new(sys: &'a S, row: State<N>, weighting: Weighting) -> Result<Self> {
        let mut sections = weighting.sections();
        while 2 * sections.len() + 2 <= M.saturating_sub(N) {
            sections.push(UNITY_SECTION);
        }
        let k = 2 * sections.len();
        if M != N + k {
            return Err(Error::InvalidOption {
                name: "M",
                value: format!("{M}"),
                why: "the weighted system's dimension must be the model's plus two per section",
            });
        }
        let mut fa = DMatrix::<f64>::zeros(k, k);
        let mut fb = DVector::<f64>::zeros(k);
        // The input of section i as p . w + d a.
        let mut p = DVector::<f64>::zeros(k);
        let mut d = 1.0;
        for (i, sec) in sections.iter().enumerate() {
            let (a2, b2, c2, d2) = sec.state_space();
            let o = 2 * i;
            for r in 0..2 {
                for c in 0..2 {
                    fa[(o + r, o + c)] += a2[r][c];
                }
                // w_i' = A w_i + B (p . w + d a)
                for c in 0..k {
                    fa[(o + r, c)] += b2[r] * p[c];
                }
                fb[o + r] += b2[r] * d;
            }
            // y_i = C w_i + D (p . w + d a)
            let mut np = &p * d2;
            np[o] += c2[0];
            np[o + 1] += c2[1];
            p = np;
            d *= d2;
        }
        if d != 0.0 {
            return Err(Error::InvalidOption {
                name: "weighting",
                value: weighting.name().into(),
                why: "a weighting with a direct feedthrough is not supported",
            });
        }
        Ok(Weighted {
            sys,
            row,
            fa,
            fb,
            out: p,
        })
    }

    /// The weighted output at the extended state `x`.
    pub fn weighted(&self, x: &State<M>) -> f64 {
        (0..M - N).map(|i| self.out[i] * x[N + i]).sum()
    }

    /// The unweighted output `row . dx/dt` at `(t, x)` in `mode`.
    pub fn output(&self, mode: S::Mode, t: f64, x: &State<M>) -> f64 {
        self.row.dot(&self.sys.flow(mode, t, &head(x)))
    }

    /// The model.
    pub fn inner(&self) -> &S {
        self.sys
    }

    fn lift(&self, v: &State<N>) -> State<M> {
        let mut o = State::<M>::zeros();
        o.fixed_rows_mut::<N>(0).copy_from(v);
        let a = self.row.dot(v);
        for i in 0..M - N {
            o[N + i] = self.fb[i] * a;
        }
        o
    }
}

/// The model's part of an extended state.
pub fn head<const N: usize, const M: usize>(x: &State<M>) -> State<N> {
    x.fixed_rows::<N>(0).into_owned()
}

impl<S: PiecewiseLinear<N>, const N: usize, const M: usize> HybridSystem<M>
    for Weighted<'_, S, N, M>
{
    type Mode = S::Mode;

    fn flow(&self, mode: S::Mode, t: f64, x: &State<M>) -> State<M> {
        let dx = self.sys.flow(mode, t, &head(x));
        let a = self.row.dot(&dx);
        let mut o = State::<M>::zeros();
        o.fixed_rows_mut::<N>(0).copy_from(&dx);
        for i in 0..M - N {
            let mut v = self.fb[i] * a;
            for j in 0..M - N {
                v += self.fa[(i, j)] * x[N + j];
            }
            o[N + i] = v;
        }
        o
    }
    fn guard_count(&self) -> usize {
        self.sys.guard_count()
    }
    fn guard_direction(&self, mode: S::Mode, guard: usize) -> Option<Direction> {
        self.sys.guard_direction(mode, guard)
    }
    fn guard(&self, mode: S::Mode, guard: usize, t: f64, x: &State<M>) -> f64 {
        self.sys.guard(mode, guard, t, &head(x))
    }
    fn guard_rate(
        &self,
        mode: S::Mode,
        guard: usize,
        t: f64,
        x: &State<M>,
        dx: &State<M>,
    ) -> Option<f64> {
        self.sys.guard_rate(mode, guard, t, &head(x), &head(dx))
    }
    fn guard_sensitivity(&self, mode: S::Mode, guard: usize) -> Option<f64> {
        self.sys.guard_sensitivity(mode, guard)
    }
    fn on_event(
        &self,
        mode: S::Mode,
        guard: usize,
        t: f64,
        x: &State<M>,
    ) -> EventAction<S::Mode, M> {
        match self.sys.on_event(mode, guard, t, &head(x)) {
            EventAction::Switch { mode, state } => {
                let mut y = *x;
                y.fixed_rows_mut::<N>(0).copy_from(&state);
                EventAction::Switch { mode, state: y }
            }
            EventAction::Record => EventAction::Record,
            EventAction::Stop => EventAction::Stop,
        }
    }
    fn guard_name(&self, guard: usize) -> String {
        self.sys.guard_name(guard)
    }
    fn resolve_start_mode(&self, mode: S::Mode, t: f64, x: &State<M>) -> S::Mode {
        self.sys.resolve_start_mode(mode, t, &head(x))
    }
    fn departure_sign(&self, mode: S::Mode, guard: usize, t: f64, x: &State<M>) -> f64 {
        self.sys.departure_sign(mode, guard, t, &head(x))
    }
    fn next_breakpoint(&self, mode: S::Mode, t: f64) -> Option<f64> {
        self.sys.next_breakpoint(mode, t)
    }
    fn clock_instant(&self, mode: S::Mode, guard: usize, t: f64) -> Option<f64> {
        self.sys.clock_instant(mode, guard, t)
    }
}

impl<S: PiecewiseLinear<N>, const N: usize, const M: usize> PiecewiseLinear<M>
    for Weighted<'_, S, N, M>
{
    fn matrix(&self, mode: S::Mode) -> SMatrix<f64, M, M> {
        let a = self.sys.matrix(mode);
        let ra = self.row.transpose() * a; // 1 x N
        let mut m = SMatrix::<f64, M, M>::zeros();
        m.fixed_view_mut::<N, N>(0, 0).copy_from(&a);
        for i in 0..M - N {
            for j in 0..N {
                m[(N + i, j)] = self.fb[i] * ra[j];
            }
            for j in 0..M - N {
                m[(N + i, N + j)] = self.fa[(i, j)];
            }
        }
        m
    }
    fn forcing(&self, mode: S::Mode) -> Forcing<M> {
        let f = self.sys.forcing(mode);
        let mut out = Forcing::none();
        for t in &f.terms {
            let re = self.lift(&t.coeff.map(|c| c.re));
            let im = self.lift(&t.coeff.map(|c| c.im));
            out.terms.push(ExpPolyTerm {
                coeff: re.zip_map(&im, Complex64::new),
                rate: t.rate,
                power: t.power,
            });
        }
        out.input = f
            .input
            .iter()
            .map(|i| InputTerm {
                signal: Arc::clone(&i.signal),
                order: i.order,
                coeff: self.lift(&i.coeff),
            })
            .collect();
        out
    }
    fn linear_guard(&self, mode: S::Mode, guard: usize) -> LinearGuard<M> {
        let g = self.sys.linear_guard(mode, guard);
        let mut c = State::<M>::zeros();
        c.fixed_rows_mut::<N>(0).copy_from(&g.c);
        LinearGuard {
            c,
            d: g.d,
            e: g.e,
            time: g.time,
        }
    }
    /// The vehicle's coordinates, the filter states unchanged: `T = diag(T_v, I)`, and the
    /// filter's input row `row^T A T_v = (row^T T_v) A'_v` taken in them.
    fn coordinates(&self, mode: S::Mode) -> Option<Coordinates<M>> {
        let v = self.sys.coordinates(mode)?;
        let ra = (self.row.transpose() * v.t) * v.matrix;
        let mut out = Coordinates {
            t: SMatrix::<f64, M, M>::identity(),
            t_inv: SMatrix::<f64, M, M>::identity(),
            matrix: self.matrix(mode),
        };
        out.t.fixed_view_mut::<N, N>(0, 0).copy_from(&v.t);
        out.t_inv.fixed_view_mut::<N, N>(0, 0).copy_from(&v.t_inv);
        out.matrix.fixed_view_mut::<N, N>(0, 0).copy_from(&v.matrix);
        for i in 0..M - N {
            for j in 0..N {
                out.matrix[(N + i, j)] = self.fb[i] * ra[j];
            }
        }
        Some(out)
    }
}
