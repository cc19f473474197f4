//! Sliding along a switching surface (Filippov), for any hybrid system.
//!
//! A crossing of guard `g` that switches mode `from` to `to` is an ordinary event when `to`'s
//! flow carries the state on across the surface. When it pushes the state straight back
//! (`to` watches `g` with the switch back to `from`, and along `to`'s flow the guard moves
//! back), neither mode can hold: a plain run switches to and fro at every rounding, and the
//! driver stops it with [`StopReason::Sliding`](crate::StopReason::Sliding) or
//! [`StopReason::Chattering`](crate::StopReason::Chattering). Wrapped in [`Filippov`], the
//! system slides along the surface instead, with Filippov's convex combination of the two
//! flows that keeps the guard still:
//!
//! ```text
//! f_s = f_from + alpha (f_to - f_from),   alpha = r_from / (r_from - r_to),
//! ```
//!
//! where `r_from` and `r_to` are the guard's time derivatives along the two flows (guard `g`
//! as `from` states it). Sliding holds while `from`'s flow pushes into the surface and `to`'s
//! pushes back; it ends where either stops doing so, at a zero of `r_from` (back into
//! `from`) or of `r_to` (on into `to`). Both ends are guards of the wrapped system,
//! [`SLIDE_EXIT_FROM`] and [`SLIDE_EXIT_TO`], and entry and exit are logged as events like
//! any other switch, for every integrator.
//!
//! While sliding, the other guards are watched as `from` watches them. A crossing of one
//! applies `from`'s transition: a reset leaves the surface (the new mode decides what
//! follows); a switch without reset to `from'` slides on between `from'` and the mode across
//! `g` from it when the two again push into the surface, and otherwise continues on the side
//! `from'`'s flow points to.
//!
//! The sliding flow of a piecewise-linear system is again linear when the two modes differ
//! by a constant force only (the same matrix, forcings differing by a constant vector: a
//! relay, a Coulomb friction force): then `f_s = P (A x + f_from(t))` with the projector
//! `P = I - d c^T / (c . d)` (`c` the guard's state row, `d = f_to - f_from`), the exits are
//! linear guards, and the [exact integrator](crate::exact) solves the sliding phase in closed
//! form. Otherwise it is rational in the state, and the exact integrator refuses the sliding
//! mode (through [`PiecewiseLinear::check_linear`]) while Dopri5 and RK4 integrate it.
//!
//! A sliding point leaves the surface only through the flows: while sliding on a curved
//! surface (a guard not linear in the state), the guard drifts from zero by the integrator's
//! error, and the state is not projected back. Sliding on two surfaces at once (a
//! codimension-2 sliding mode) is not built: the sliding mode watches the other guards, and
//! a second surface that also pushes both ways ends in a plain switch.
//!
//! ```
//! use jounce::model::declared::{Declared, GuardSpec, ModeSpec, ModeTable, Transition};
//! use jounce::model::{Direction, ExpPolyTerm, Filippov, FilippovMode, Forcing, LinearGuard, State};
//! use jounce::nalgebra::{Matrix2, Vector2};
//!
//! // A unit mass on a unit spring with a Coulomb friction force of 0.3 N: x'' = -x -+ 0.3.
//! let mode = |f: f64, to: usize, dir| {
//!     ModeSpec::new(
//!         Matrix2::new(0.0, 1.0, -1.0, 0.0),
//!         Forcing::none().with(ExpPolyTerm::constant(Vector2::new(0.0, f))),
//!     )
//!     .guard(0, GuardSpec { guard: LinearGuard::component(1), direction: dir, action: Transition::to(to) })
//! };
//! let table = ModeTable::new(
//!     vec![
//!         ("moving+".into(), mode(-0.3, 1, Direction::Falling)),
//!         ("moving-".into(), mode(0.3, 0, Direction::Rising)),
//!     ],
//!     vec!["v".into()],
//! )?;
//! let sys = Filippov::new(Declared::new(table)?);
//! let ivp = jounce::Ivp { t0: 0.0, t_end: 20.0, x0: State::<2>::new(1.0, 0.0), mode: FilippovMode::Mode(1) };
//! let sol = jounce::solve(&sys, &mut jounce::exact::Exact::new(), &ivp, &Default::default())?;
//! // Half a cycle about x = 0.3 from x = 1 ends at -0.4; there the spring's 0.4 N beats the
//! // friction: half a cycle about -0.3 ends at -0.2, inside the band of +-0.3: it sticks.
//! assert!(matches!(sol.mode_final, FilippovMode::Sliding { .. }));
//! assert!((sol.x_final[0] + 0.2).abs() < 1e-12 && sol.x_final[1].abs() < 1e-12);
//! assert_eq!(sol.stop, jounce::StopReason::Finished);
//! # Ok::<(), jounce::Error>(())
//! ```

use nalgebra::{Complex, SMatrix};

use super::pwl::{
    CVector, Coordinates, ExpPolyTerm, Forcing, InputTerm, LinearGuard, PiecewiseLinear,
};
use super::{Direction, EventAction, HybridSystem, State, guard_rate_along};
use crate::error::{Error, Result};

/// Name of the guard that ends sliding back into the mode the run came from.
pub const SLIDE_EXIT_FROM: &str = "slide-exit-from";

/// Name of the guard that ends sliding on into the mode across the surface.
pub const SLIDE_EXIT_TO: &str = "slide-exit-to";

/// A mode of a [`Filippov`] system: one of the wrapped system's, or sliding on a surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FilippovMode<M> {
    /// Off every sliding surface, in the wrapped system's mode.
    Mode(M),
    /// On the surface of guard `guard`, between `from` (the side the run came from, whose
    /// flow pushes into the surface) and `to` (the side across, whose flow pushes back).
    Sliding {
        /// The mode on the side the run came from.
        from: M,
        /// The mode across the surface.
        to: M,
        /// The guard of the surface (an id of the wrapped system).
        guard: usize,
        /// Whether `from`'s side is below the surface (the guard as `from` states it rises
        /// through zero into `to`'s side).
        rising: bool,
    },
}

/// A hybrid system that slides along a surface where both neighbouring modes push into it,
/// instead of stopping (the module docs give the rule).
///
/// Its guards are the wrapped system's, ids `0..n`, then the two ends of sliding:
/// [`exit_from`](Self::exit_from) (id `n`) and [`exit_to`](Self::exit_to) (id `n + 1`).
/// A wrapped run that never meets such a surface is the wrapped system's run, event for
/// event and bit for bit.
#[derive(Debug, Clone)]
pub struct Filippov<S, const N: usize> {
    sys: S,
}

impl<S, const N: usize> Filippov<S, N> {
    /// Wrap `sys`.
    pub fn new(sys: S) -> Self {
        Filippov { sys }
    }

    /// The wrapped system.
    pub fn inner(&self) -> &S {
        &self.sys
    }
}

/// The two sides' data at a point of a surface: the flows and the guard's rates along them,
/// signed so that `from`'s flow pushes into the surface where `r_from > 0` and `to`'s pushes
/// back where `r_to < 0`.
struct Sides<const N: usize> {
    f_from: State<N>,
    f_to: State<N>,
    r_from: f64,
    r_to: f64,
}

impl<const N: usize> Sides<N> {
    /// Filippov's weight of `to`'s flow, or one half where the two rates coincide (a point
    /// where both flows are tangent to the surface and the combination is any).
    fn alpha(&self) -> f64 {
        let den = self.r_from - self.r_to;
        if den != 0.0 && den.is_finite() {
            self.r_from / den
        } else {
            0.5
        }
    }

    fn pushes_in(&self) -> bool {
        self.r_from > 0.0 && self.r_to < 0.0
    }
}

fn sign(rising: bool) -> f64 {
    if rising { 1.0 } else { -1.0 }
}

impl<S: HybridSystem<N>, const N: usize> Filippov<S, N> {
    /// The id of the guard that ends sliding back into `from`: the wrapped system's guard
    /// count.
    pub fn exit_from(&self) -> usize {
        self.sys.guard_count()
    }

    /// The id of the guard that ends sliding on into `to`.
    pub fn exit_to(&self) -> usize {
        self.sys.guard_count() + 1
    }

    fn sides(
        &self,
        (from, to, guard, rising): (S::Mode, S::Mode, usize, bool),
        t: f64,
        x: &State<N>,
    ) -> Sides<N> {
        let s = sign(rising);
        let f_from = self.sys.flow(from, t, x);
        let f_to = self.sys.flow(to, t, x);
        Sides {
            r_from: s * guard_rate_along(&self.sys, from, guard, t, x, &f_from),
            r_to: s * guard_rate_along(&self.sys, from, guard, t, x, &f_to),
            f_from,
            f_to,
        }
    }

    /// The mode across `guard` from `mode` at `(t, x)`: where `mode`'s transition on it
    /// switches without a reset to another mode.
    fn across(&self, mode: S::Mode, guard: usize, t: f64, x: &State<N>) -> Option<S::Mode> {
        self.sys.guard_direction(mode, guard)?;
        match self.sys.on_event(mode, guard, t, x) {
            EventAction::Switch { mode: next, state } if state == *x && next != mode => Some(next),
            _ => None,
        }
    }

    /// The sign of a crossing of `guard` in `mode` at `(t, x)` (`true`: rising): the
    /// direction it is watched in, or for [`Direction::Either`] the way `mode`'s flow moves
    /// it (`None` where it does not).
    fn crossing_rising(&self, mode: S::Mode, guard: usize, t: f64, x: &State<N>) -> Option<bool> {
        match self.sys.guard_direction(mode, guard)? {
            Direction::Rising => Some(true),
            Direction::Falling => Some(false),
            Direction::Either => {
                let f = self.sys.flow(mode, t, x);
                let r = guard_rate_along(&self.sys, mode, guard, t, x, &f);
                (r != 0.0).then_some(r > 0.0)
            }
        }
    }

    /// Sliding between `from` and `to` on `guard` if the two push into the surface at
    /// `(t, x)` and `to` switches back to `from` across it.
    fn slide(
        &self,
        from: S::Mode,
        to: S::Mode,
        guard: usize,
        rising: bool,
        t: f64,
        x: &State<N>,
    ) -> Option<FilippovMode<S::Mode>> {
        let sides = self.sides((from, to, guard, rising), t, x);
        (sides.pushes_in() && self.across(to, guard, t, x) == Some(from)).then_some(
            FilippovMode::Sliding {
                from,
                to,
                guard,
                rising,
            },
        )
    }

    /// Where a run on the surface of `guard` goes on in `from` after a switch of another
    /// guard while sliding: sliding on if `from` and the mode across push into the surface,
    /// else the side `from`'s flow points to.
    fn settle(
        &self,
        from: S::Mode,
        guard: usize,
        rising: bool,
        t: f64,
        x: &State<N>,
    ) -> FilippovMode<S::Mode> {
        let Some(to) = self.across(from, guard, t, x) else {
            return FilippovMode::Mode(from);
        };
        if let Some(m) = self.slide(from, to, guard, rising, t, x) {
            return m;
        }
        let f = self.sys.flow(from, t, x);
        let r = sign(rising) * guard_rate_along(&self.sys, from, guard, t, x, &f);
        FilippovMode::Mode(if r > 0.0 { to } else { from })
    }
}

impl<S: HybridSystem<N>, const N: usize> HybridSystem<N> for Filippov<S, N> {
    type Mode = FilippovMode<S::Mode>;

    fn flow(&self, mode: Self::Mode, t: f64, x: &State<N>) -> State<N> {
        match mode {
            FilippovMode::Mode(m) => self.sys.flow(m, t, x),
            FilippovMode::Sliding {
                from,
                to,
                guard,
                rising,
            } => {
                let sides = self.sides((from, to, guard, rising), t, x);
                let alpha = sides.alpha();
                sides.f_from + (sides.f_to - sides.f_from) * alpha
            }
        }
    }

    fn guard_count(&self) -> usize {
        self.sys.guard_count() + 2
    }

    fn guard_direction(&self, mode: Self::Mode, guard: usize) -> Option<Direction> {
        let n = self.sys.guard_count();
        match mode {
            FilippovMode::Mode(m) => (guard < n).then(|| self.sys.guard_direction(m, guard))?,
            FilippovMode::Sliding { from, guard: g, .. } => match guard {
                _ if guard == g => None,
                _ if guard < n => self.sys.guard_direction(from, guard),
                _ if guard == n => Some(Direction::Falling),
                _ if guard == n + 1 => Some(Direction::Rising),
                _ => None,
            },
        }
    }

    fn guard(&self, mode: Self::Mode, guard: usize, t: f64, x: &State<N>) -> f64 {
        let n = self.sys.guard_count();
        match mode {
            FilippovMode::Mode(m) if guard < n => self.sys.guard(m, guard, t, x),
            FilippovMode::Mode(_) => 1.0,
            FilippovMode::Sliding { from, .. } if guard < n => self.sys.guard(from, guard, t, x),
            FilippovMode::Sliding {
                from,
                to,
                guard: g,
                rising,
            } => {
                let sides = self.sides((from, to, g, rising), t, x);
                if guard == n { sides.r_from } else { sides.r_to }
            }
        }
    }

    fn guard_sensitivity(&self, mode: Self::Mode, guard: usize) -> Option<f64> {
        // (the sliding mode's own exit guards are not linear in the state)
        if guard >= self.sys.guard_count() {
            return None;
        }
        match mode {
            FilippovMode::Mode(m) => self.sys.guard_sensitivity(m, guard),
            FilippovMode::Sliding { from, .. } => self.sys.guard_sensitivity(from, guard),
        }
    }

    fn guard_rate(
        &self,
        mode: Self::Mode,
        guard: usize,
        t: f64,
        x: &State<N>,
        dx: &State<N>,
    ) -> Option<f64> {
        if guard >= self.sys.guard_count() {
            return None;
        }
        match mode {
            FilippovMode::Mode(m) => self.sys.guard_rate(m, guard, t, x, dx),
            FilippovMode::Sliding { from, .. } => self.sys.guard_rate(from, guard, t, x, dx),
        }
    }

    fn on_event(
        &self,
        mode: Self::Mode,
        guard: usize,
        t: f64,
        x: &State<N>,
    ) -> EventAction<Self::Mode, N> {
        let n = self.sys.guard_count();
        let lift = |action: EventAction<S::Mode, N>| match action {
            EventAction::Switch { mode, state } => EventAction::Switch {
                mode: FilippovMode::Mode(mode),
                state,
            },
            EventAction::Record => EventAction::Record,
            EventAction::Stop => EventAction::Stop,
        };
        match mode {
            FilippovMode::Mode(_) if guard >= n => EventAction::Record,
            FilippovMode::Mode(from) => {
                let action = self.sys.on_event(from, guard, t, x);
                if let EventAction::Switch { mode: to, state } = action
                    && state == *x
                    && to != from
                    && let Some(rising) = self.crossing_rising(from, guard, t, x)
                    && let Some(sliding) = self.slide(from, to, guard, rising, t, x)
                {
                    return EventAction::Switch {
                        mode: sliding,
                        state,
                    };
                }
                lift(action)
            }
            FilippovMode::Sliding { from, to, .. } if guard >= n => EventAction::Switch {
                mode: FilippovMode::Mode(if guard == n { from } else { to }),
                state: *x,
            },
            FilippovMode::Sliding {
                from,
                guard: g,
                rising,
                ..
            } => match self.sys.on_event(from, guard, t, x) {
                EventAction::Switch { mode, state } if state == *x => EventAction::Switch {
                    mode: self.settle(mode, g, rising, t, x),
                    state,
                },
                other => lift(other),
            },
        }
    }

    fn next_breakpoint(&self, mode: Self::Mode, t: f64) -> Option<f64> {
        match mode {
            FilippovMode::Mode(m) => self.sys.next_breakpoint(m, t),
            FilippovMode::Sliding { from, to, .. } => {
                match (
                    self.sys.next_breakpoint(from, t),
                    self.sys.next_breakpoint(to, t),
                ) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                }
            }
        }
    }

    fn clock_instant(&self, mode: Self::Mode, guard: usize, t: f64) -> Option<f64> {
        if guard >= self.sys.guard_count() {
            return None;
        }
        match mode {
            FilippovMode::Mode(m) => self.sys.clock_instant(m, guard, t),
            FilippovMode::Sliding { from, guard: g, .. } if g != guard => {
                self.sys.clock_instant(from, guard, t)
            }
            FilippovMode::Sliding { .. } => None,
        }
    }

    fn guard_name(&self, guard: usize) -> String {
        let n = self.sys.guard_count();
        match guard {
            _ if guard < n => self.sys.guard_name(guard),
            _ if guard == n => SLIDE_EXIT_FROM.into(),
            _ => SLIDE_EXIT_TO.into(),
        }
    }

    /// The wrapped system's start mode; then, where one of that mode's guards is exactly
    /// zero with the two sides' flows (to first order) pushing into its surface, sliding on
    /// it (a Coulomb oscillator released inside its friction band).
    fn resolve_start_mode(&self, mode: Self::Mode, t: f64, x: &State<N>) -> Self::Mode {
        let FilippovMode::Mode(m) = mode else {
            return mode;
        };
        let m = self.sys.resolve_start_mode(m, t, x);
        (0..self.sys.guard_count())
            .filter(|&g| {
                self.sys.guard_direction(m, g).is_some() && self.sys.guard(m, g, t, x) == 0.0
            })
            .find_map(|g| {
                let to = self.across(m, g, t, x)?;
                let rising = self.crossing_rising(m, g, t, x)?;
                self.slide(m, to, g, rising, t, x)
            })
            .unwrap_or(FilippovMode::Mode(m))
    }

    fn departure_sign(&self, mode: Self::Mode, guard: usize, t: f64, x: &State<N>) -> f64 {
        match mode {
            FilippovMode::Mode(m) if guard < self.sys.guard_count() => {
                self.sys.departure_sign(m, guard, t, x)
            }
            _ => {
                let r = super::guard_rate_along_flow(self, mode, guard, t, x);
                if r > 0.0 {
                    1.0
                } else if r < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// The linear description of a sliding mode of a piecewise-linear system: the surface's
/// guard, the modes' common matrix, and `w = d / (c . d)` of the projector `I - w c^T`.
struct LinearSlide<const N: usize> {
    guard: LinearGuard<N>,
    matrix: SMatrix<f64, N, N>,
    w: State<N>,
}

/// `f` with every coefficient mapped: exponential-polynomial terms by `term`, piecewise
/// terms by `input` (rates, powers, signals and orders kept).
fn mapped<const A: usize, const B: usize>(
    f: &Forcing<A>,
    term: impl Fn(&CVector<A>) -> CVector<B>,
    input: impl Fn(&State<A>) -> State<B>,
) -> Forcing<B> {
    Forcing {
        terms: (f.terms.iter())
            .map(|t| ExpPolyTerm {
                coeff: term(&t.coeff),
                rate: t.rate,
                power: t.power,
            })
            .collect(),
        input: (f.input.iter())
            .map(|i| InputTerm {
                signal: i.signal.clone(),
                order: i.order,
                coeff: input(&i.coeff),
            })
            .collect(),
    }
}

/// `c . f(t)` of a forcing, as a scalar time function.
fn projected<const N: usize>(f: &Forcing<N>, c: &State<N>) -> Forcing<1> {
    let cc = c.map(|a| Complex::new(a, 0.0));
    mapped(
        f,
        |k| CVector::<1>::new(cc.dot(k)),
        |k| State::<1>::new(c.dot(k)),
    )
}

/// `v h(t)` of a scalar time function `h`, as a forcing.
fn along<const N: usize>(h: &Forcing<1>, v: &State<N>) -> Forcing<N> {
    let vc = v.map(|a| Complex::new(a, 0.0));
    mapped(h, |k| vc * k[0], |k| v * k[0])
}

fn sum<const N: usize>(a: &Forcing<N>, b: &Forcing<N>) -> Forcing<N> {
    let mut out = a.clone();
    out.terms.extend(b.terms.iter().copied());
    out.input.extend(b.input.iter().cloned());
    out
}

fn scaled<const N: usize>(f: &Forcing<N>, k: f64) -> Forcing<N> {
    let mut out = f.clone();
    for term in &mut out.terms {
        term.coeff *= Complex::new(k, 0.0);
    }
    for i in &mut out.input {
        i.coeff *= k;
    }
    out
}

impl<S: PiecewiseLinear<N>, const N: usize> Filippov<S, N> {
    /// The linear description of sliding between `from` and `to` on `guard`, or why it has
    /// none.
    fn linear_slide(&self, from: S::Mode, to: S::Mode, guard: usize) -> Result<LinearSlide<N>> {
        let refuse = |why: String| Error::InvalidModel {
            field: format!("sliding on guard `{}`", self.sys.guard_name(guard)),
            why: format!(
                "{why}; the sliding flow between modes {from:?} and {to:?} is then not linear \
                 in the state, so the exact integrator cannot take it (Dopri5 and RK4 can)"
            ),
        };
        let matrix = self.sys.matrix(from);
        if matrix != self.sys.matrix(to) {
            return Err(refuse("the two modes' matrices differ".into()));
        }
        let diff = sum(
            &self.sys.forcing(to),
            &scaled(&self.sys.forcing(from), -1.0),
        )
        .merged();
        if !diff.input.is_empty()
            || diff.terms.iter().any(|t| {
                t.rate != Complex::new(0.0, 0.0)
                    || t.power != 0
                    || t.coeff.iter().any(|c| c.im != 0.0)
            })
        {
            return Err(refuse(
                "the two modes' forcings differ by more than a constant vector".into(),
            ));
        }
        let d = diff
            .terms
            .iter()
            .fold(State::<N>::zeros(), |acc, t| acc + t.coeff.map(|c| c.re));
        let lg = self.sys.linear_guard(from, guard);
        let cd = lg.c.dot(&d);
        if !(cd != 0.0 && cd.is_finite()) {
            return Err(refuse(
                "the two modes' flows do not differ across the surface".into(),
            ));
        }
        Ok(LinearSlide {
            w: d / cd,
            guard: lg,
            matrix,
        })
    }

    /// The guard `s (c . (A x + f(t)) + e + h'(t))`: the surface's rate along a side's flow.
    fn side_rate(&self, side: S::Mode, slide: &LinearSlide<N>, rising: bool) -> LinearGuard<N> {
        let s = sign(rising);
        let g = &slide.guard;
        let time = sum(
            &projected(&self.sys.forcing(side), &g.c),
            &g.time.derivative(),
        );
        LinearGuard {
            c: slide.matrix.transpose() * g.c * s,
            d: s * g.e,
            e: 0.0,
            time: scaled(&time, s).merged(),
        }
    }
}

impl<S: PiecewiseLinear<N>, const N: usize> PiecewiseLinear<N> for Filippov<S, N> {
    /// The wrapped mode's matrix, or sliding, `P A` (a mode [`check_linear`](Self::check_linear)
    /// refuses gets `from`'s).
    fn matrix(&self, mode: Self::Mode) -> SMatrix<f64, N, N> {
        match mode {
            FilippovMode::Mode(m) => self.sys.matrix(m),
            FilippovMode::Sliding {
                from, to, guard, ..
            } => match self.linear_slide(from, to, guard) {
                Ok(ls) => ls.matrix - ls.w * (ls.guard.c.transpose() * ls.matrix),
                Err(_) => self.sys.matrix(from),
            },
        }
    }

    /// The wrapped mode's forcing, or sliding, `P f_from(t) - w (e + h'(t))`.
    fn forcing(&self, mode: Self::Mode) -> Forcing<N> {
        match mode {
            FilippovMode::Mode(m) => self.sys.forcing(m),
            FilippovMode::Sliding {
                from, to, guard, ..
            } => {
                let f = self.sys.forcing(from);
                let Ok(ls) = self.linear_slide(from, to, guard) else {
                    return f;
                };
                let c = &ls.guard.c;
                let mut rate = ls.guard.time.derivative();
                if ls.guard.e != 0.0 {
                    rate.terms
                        .push(ExpPolyTerm::constant(State::<1>::new(ls.guard.e)));
                }
                let projection = sum(&along(&projected(&f, c), &(-ls.w)), &along(&rate, &(-ls.w)));
                sum(&f, &projection).merged()
            }
        }
    }

    fn linear_guard(&self, mode: Self::Mode, guard: usize) -> LinearGuard<N> {
        let n = self.sys.guard_count();
        let never = || LinearGuard::affine(State::<N>::zeros(), 1.0);
        match mode {
            FilippovMode::Mode(m) if guard < n => self.sys.linear_guard(m, guard),
            FilippovMode::Sliding { from, .. } if guard < n => self.sys.linear_guard(from, guard),
            FilippovMode::Mode(_) => never(),
            FilippovMode::Sliding {
                from,
                to,
                guard: g,
                rising,
            } => match self.linear_slide(from, to, g) {
                Ok(ls) => self.side_rate(if guard == n { from } else { to }, &ls, rising),
                Err(_) => never(),
            },
        }
    }

    fn coordinates(&self, mode: Self::Mode) -> Option<Coordinates<N>> {
        match mode {
            FilippovMode::Mode(m) => self.sys.coordinates(m),
            FilippovMode::Sliding { .. } => None,
        }
    }

    fn check_linear(&self, mode: Self::Mode) -> Result<()> {
        match mode {
            FilippovMode::Mode(m) => self.sys.check_linear(m),
            FilippovMode::Sliding {
                from, to, guard, ..
            } => {
                self.sys.check_linear(from)?;
                self.sys.check_linear(to)?;
                self.linear_slide(from, to, guard).map(|_| ())
            }
        }
    }
}
