//! Piecewise-linear systems declared once.
//!
//! A [`Declare`] implementation states, for each mode, the matrix, the forcing, the watched
//! linear guards with their directions and what each crossing does ([`ModeSpec`]). Wrapped in
//! [`Declared`], it is both a [`HybridSystem`] (for Dopri5 and RK4) and a [`PiecewiseLinear`]
//! system (for the exact integrator), derived from that single description, so the two can
//! never disagree. Modes are built on first use and kept.
//!
//! A system with a handful of modes is most easily written with [`ModeTable`] (an example
//! there).
//!
//! A run that starts exactly on a watched guard takes the regime the guard's first
//! non-vanishing time derivative points to (at most [`MAX_START_ORDER`] derivatives, zero
//! within [`START_ZERO`]; `docs/event-semantics.md`, *Starting on a switching surface*).

use std::fmt::Debug;
use std::sync::{Arc, OnceLock};

use nalgebra::SMatrix;

use super::pwl::{Coordinates, Forcing, LinearGuard, PiecewiseLinear, pwl_departure_sign};
use super::{Direction, EventAction, HybridSystem, State};
use crate::error::{Error, Result};

/// Most modes a [`Declared`] system may have (each is built on first use and kept).
pub const MAX_DECLARED_MODES: usize = 1 << 16;

/// Highest derivative of a guard examined when a run starts on its surface.
pub const MAX_START_ORDER: usize = super::pwl::MAX_DEPARTURE_ORDER;

/// A derivative counts as zero when within this many ulps of the magnitude of its terms.
pub const START_ZERO: f64 = super::pwl::DEPARTURE_ZERO;

/// An affine state reset `x+ = R x- + r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AffineReset<const N: usize> {
    /// The matrix `R`.
    pub matrix: SMatrix<f64, N, N>,
    /// The offset `r`.
    pub offset: State<N>,
}

/// What a crossing does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transition<M, const N: usize> {
    /// Continue in `mode`, the state reset by `reset` (`None`: unchanged).
    Switch {
        /// The next mode.
        mode: M,
        /// The state reset (`None`: the identity).
        reset: Option<AffineReset<N>>,
    },
    /// Continue in `mode`, the state unchanged: the guard bounds the region where the mode
    /// that watches it holds. It fires on a crossing in its direction like a switch, and also
    /// at once when its mode is entered (by a switch, or at the start of a run) with the guard
    /// already beyond its surface (below zero for a falling guard, above for a rising one):
    /// a sticking friction element whose holding force is already beyond the static force
    /// slides on without sticking.
    Exit {
        /// The next mode.
        mode: M,
    },
    /// Record the crossing only.
    Record,
    /// Record the crossing and end the run.
    Stop,
}

impl<M, const N: usize> Transition<M, N> {
    /// Switch to `mode`, state unchanged.
    pub fn to(mode: M) -> Self {
        Transition::Switch { mode, reset: None }
    }
    /// Switch to `mode` with the reset `x+ = matrix x- + offset`.
    pub fn switch_reset(mode: M, matrix: SMatrix<f64, N, N>, offset: State<N>) -> Self {
        Transition::Switch {
            mode,
            reset: Some(AffineReset { matrix, offset }),
        }
    }
}

/// A watched guard of a mode: the guard, the crossing direction that fires it, and the
/// transition.
#[derive(Debug, Clone, PartialEq)]
pub struct GuardSpec<M, const N: usize> {
    /// The guard function.
    pub guard: LinearGuard<N>,
    /// The direction that fires.
    pub direction: Direction,
    /// What a crossing does.
    pub action: Transition<M, N>,
}

/// Everything about one mode: `dx/dt = matrix x + forcing(t)` and its watched guards.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeSpec<M, const N: usize> {
    /// The matrix `A_m`.
    pub matrix: SMatrix<f64, N, N>,
    /// The forcing `f_m(t)`.
    pub forcing: Forcing<N>,
    /// Watched guards, by guard id (unwatched ids absent).
    pub guards: Vec<(usize, GuardSpec<M, N>)>,
}

impl<M, const N: usize> ModeSpec<M, N> {
    /// A mode with no watched guards.
    pub fn new(matrix: SMatrix<f64, N, N>, forcing: Forcing<N>) -> Self {
        ModeSpec {
            matrix,
            forcing,
            guards: Vec::new(),
        }
    }
    /// Watch guard `id` in this mode.
    pub fn guard(mut self, id: usize, spec: GuardSpec<M, N>) -> Self {
        self.guards.push((id, spec));
        self
    }
}

/// A piecewise-linear hybrid system described once, mode by mode.
///
/// Modes are numbered `0..mode_count()` by [`mode_index`](Self::mode_index); guards
/// `0..guard_count()`. [`declare`](Self::declare) is called at most once per mode.
pub trait Declare<const N: usize>: Send + Sync {
    /// The mode type.
    type Mode: Copy + PartialEq + Debug + Send + Sync + 'static;
    /// Number of modes (at most [`MAX_DECLARED_MODES`]).
    fn mode_count(&self) -> usize;
    /// The index of `mode` in `0..mode_count()`.
    fn mode_index(&self, mode: Self::Mode) -> usize;
    /// Number of guards.
    fn guard_count(&self) -> usize;
    /// The name of guard `guard` (unique within the system).
    fn guard_name(&self, guard: usize) -> String;
    /// The description of `mode`.
    fn declare(&self, mode: Self::Mode) -> ModeSpec<Self::Mode, N>;
    /// `mode`'s matrix in coordinates that hold it more accurately
    /// ([`PiecewiseLinear::coordinates`]); `None` by default.
    fn coordinates(&self, _mode: Self::Mode) -> Option<Coordinates<N>> {
        None
    }
    /// The first instant after `t` of `mode`'s time events (a sampled controller's samples,
    /// whose guards are zero there): every integrator ends a step there, as at a road
    /// profile's knots, so that no step spans two of them. `None` (none) by default.
    fn next_time_event(&self, _mode: Self::Mode, _t: f64) -> Option<f64> {
        None
    }
    /// For guard `guard` watched in `mode` when it is a clock (zero exactly at some of the
    /// time events, [`next_time_event`](Self::next_time_event)): its first instant after `t`
    /// (see [`HybridSystem::clock_instant`]). `None` (not a clock) by default.
    fn clock_instant(&self, _mode: Self::Mode, _guard: usize, _t: f64) -> Option<f64> {
        None
    }
}

/// The mode data as kept: guards indexed by id.
#[derive(Debug)]
struct Built<M, const N: usize> {
    matrix: SMatrix<f64, N, N>,
    forcing: Forcing<N>,
    guards: Vec<Option<GuardSpec<M, N>>>,
    /// Whether a guard's action is [`Transition::Exit`].
    exits: bool,
    /// The piecewise-polynomial signals of the forcing and the guards (each once).
    signals: Vec<Arc<super::profile::Profile>>,
}

/// A [`Declare`] description as a [`HybridSystem`] and [`PiecewiseLinear`] system.
pub struct Declared<D: Declare<N>, const N: usize> {
    decl: D,
    cache: Vec<OnceLock<Arc<Built<D::Mode, N>>>>,
    names: Vec<String>,
}

impl<D: Declare<N> + Debug, const N: usize> Debug for Declared<D, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Declared")
            .field("decl", &self.decl)
            .finish()
    }
}

impl<D: Declare<N>, const N: usize> Declared<D, N> {
    /// Wrap a description; refuses more than [`MAX_DECLARED_MODES`] modes or duplicate guard
    /// names.
    pub fn new(decl: D) -> Result<Self> {
        let n = decl.mode_count();
        if n == 0 || n > MAX_DECLARED_MODES {
            return Err(Error::InvalidParameter {
                name: "mode_count",
                value: n as f64,
                why: "a declared system needs between 1 and 65536 modes",
            });
        }
        let names: Vec<String> = (0..decl.guard_count())
            .map(|g| decl.guard_name(g))
            .collect();
        for (i, a) in names.iter().enumerate() {
            if names[..i].contains(a) {
                return Err(Error::InvalidModel {
                    field: "guards".into(),
                    why: format!("two guards are named `{a}`; guard names must be unique"),
                });
            }
        }
        Ok(Declared {
            cache: (0..n).map(|_| OnceLock::new()).collect(),
            decl,
            names,
        })
    }

    /// The description.
    pub fn description(&self) -> &D {
        &self.decl
    }

    /// The id of the guard named `name`.
    pub fn guard_id(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The declared data of `mode` (built now if this is its first use).
    pub fn mode_spec(&self, mode: D::Mode) -> ModeSpec<D::Mode, N> {
        let b = self.built(mode);
        ModeSpec {
            matrix: b.matrix,
            forcing: b.forcing.clone(),
            guards: b
                .guards
                .iter()
                .enumerate()
                .filter_map(|(i, g)| g.clone().map(|g| (i, g)))
                .collect(),
        }
    }

    fn built(&self, mode: D::Mode) -> &Built<D::Mode, N> {
        let i = self.decl.mode_index(mode);
        self.cache[i].get_or_init(|| {
            let spec = self.decl.declare(mode);
            let mut guards = vec![None; self.names.len()];
            for (id, g) in spec.guards {
                if let Some(slot) = guards.get_mut(id) {
                    *slot = Some(g);
                }
            }
            let forcing = spec.forcing.merged();
            let mut signals: Vec<Arc<super::profile::Profile>> = Vec::new();
            for s in forcing.input.iter().map(|i| &i.signal).chain(
                guards
                    .iter()
                    .flatten()
                    .flat_map(|g| g.guard.time.input.iter().map(|i| &i.signal)),
            ) {
                if !signals.iter().any(|o| Arc::ptr_eq(o, s)) {
                    signals.push(s.clone());
                }
            }
            let exits = guards
                .iter()
                .flatten()
                .any(|g| matches!(g.action, Transition::Exit { .. }));
            Arc::new(Built {
                matrix: spec.matrix,
                forcing,
                guards,
                exits,
                signals,
            })
        })
    }

    /// The mode a run entering `mode` at `(t, x)` continues in: `mode`, unless one of its
    /// [`Transition::Exit`] guards is already beyond its surface, then (in guard order) that
    /// guard's mode, and so on (at most one round per guard).
    fn entered(&self, mode: D::Mode, t: f64, x: &State<N>) -> D::Mode {
        let mut mode = mode;
        for _ in 0..self.names.len() {
            let b = self.built(mode);
            if !b.exits {
                break;
            }
            let beyond = b.guards.iter().flatten().find_map(|g| {
                let Transition::Exit { mode: next } = g.action else {
                    return None;
                };
                let v = g.guard.eval(t, x);
                let past = match g.direction {
                    Direction::Falling => v < 0.0,
                    Direction::Rising => v > 0.0,
                    Direction::Either => false,
                };
                past.then_some(next)
            });
            match beyond {
                Some(next) if next != mode => mode = next,
                _ => break,
            }
        }
        mode
    }

    /// The mode after the time events of `mode` that fall at `t` itself (guards of time
    /// alone, zero at `t` to rounding), each applied once in guard order: a run that starts
    /// on a time event takes it (a sampled controller's sample at the start, from the state
    /// there). Their departure takes no part in settling the start ([`Declared::start_sign`]).
    fn time_events_at(&self, mode: D::Mode, t: f64, x: &State<N>) -> D::Mode {
        let mut mode = mode;
        for g in 0..self.names.len() {
            let Some(spec) = self.guard_spec(mode, g) else {
                continue;
            };
            let lg = &spec.guard;
            if lg.c.iter().any(|&c| c != 0.0) {
                continue;
            }
            // rounding of the time function's value at t: each term's size times its
            // argument's
            let scale = lg.d.abs()
                + (lg.e * t).abs()
                + (lg.time.terms.iter())
                    .map(|term| term.coeff[0].norm() * (1.0 + (term.rate * t).norm()))
                    .sum::<f64>();
            if lg.eval(t, x).abs() <= 8.0 * f64::EPSILON * scale
                && let EventAction::Switch { mode: next, .. } = self.on_event(mode, g, t, x)
            {
                mode = next;
            }
        }
        mode
    }

    fn guard_spec(&self, mode: D::Mode, guard: usize) -> Option<&GuardSpec<D::Mode, N>> {
        self.built(mode).guards.get(guard)?.as_ref()
    }

    /// The sign of the first non-vanishing time derivative of guard `guard` along `mode`'s
    /// flow at `(t, x)` (orders `1..=MAX_START_ORDER`), or 0 if all vanish (or the guard is
    /// not watched in `mode`).
    ///
    /// A guard of time alone (its state row zero: a time event, a sampled controller's clock)
    /// gives 0: after an event such a guard fires by its crossing only, and at the start of
    /// a run on it, it fires once whatever its direction (`time_events_at`).
    pub fn start_sign(&self, mode: D::Mode, guard: usize, t: f64, x: &State<N>) -> f64 {
        let b = self.built(mode);
        match b.guards.get(guard) {
            Some(Some(g)) if g.guard.c.iter().all(|&c| c == 0.0) => 0.0,
            Some(Some(g)) => pwl_departure_sign(&b.matrix, &b.forcing, &g.guard, t, x),
            _ => 0.0,
        }
    }
}

impl<D: Declare<N>, const N: usize> HybridSystem<N> for Declared<D, N> {
    type Mode = D::Mode;

    fn flow(&self, mode: D::Mode, t: f64, x: &State<N>) -> State<N> {
        let b = self.built(mode);
        b.matrix * x + b.forcing.eval(t)
    }

    fn guard_count(&self) -> usize {
        self.names.len()
    }

    /// The first knot after `t` of the mode's signals, or its first time event
    /// ([`Declare::next_time_event`]) when that comes sooner. Knots of different signals within
    /// 8 ulps of each other (a rear wheel's delayed copy of the front's, rounded) count as
    /// one, the last of them: a sliver step between them would change nothing but the cost.
    fn next_breakpoint(&self, mode: D::Mode, t: f64) -> Option<f64> {
        let signals = &self.built(mode).signals;
        let event = self.decl.next_time_event(mode, t);
        let Some(first) = signals
            .iter()
            .filter_map(|s| s.next_knot(t))
            .reduce(f64::min)
        else {
            return event;
        };
        if let Some(e) = event
            && e < first
        {
            return Some(e);
        }
        let tol = 8.0 * f64::EPSILON * first.abs();
        Some(
            signals
                .iter()
                .filter_map(|s| s.next_knot(t))
                .filter(|&k| k - first <= tol)
                .fold(first, f64::max),
        )
    }

    fn guard_direction(&self, mode: D::Mode, guard: usize) -> Option<Direction> {
        self.guard_spec(mode, guard).map(|g| g.direction)
    }

    fn clock_instant(&self, mode: D::Mode, guard: usize, t: f64) -> Option<f64> {
        self.guard_spec(mode, guard)?;
        self.decl.clock_instant(mode, guard, t)
    }

    fn guard(&self, mode: D::Mode, guard: usize, t: f64, x: &State<N>) -> f64 {
        self.guard_spec(mode, guard)
            .map_or(1.0, |g| g.guard.eval(t, x))
    }

    fn guard_rate(
        &self,
        mode: D::Mode,
        guard: usize,
        t: f64,
        _x: &State<N>,
        dx: &State<N>,
    ) -> Option<f64> {
        self.guard_spec(mode, guard).map(|g| g.guard.rate_at(t, dx))
    }

    fn guard_sensitivity(&self, mode: D::Mode, guard: usize) -> Option<f64> {
        self.guard_spec(mode, guard)
            .map(|g| g.guard.c.iter().map(|c| c.abs()).sum())
    }

    fn on_event(
        &self,
        mode: D::Mode,
        guard: usize,
        t: f64,
        x: &State<N>,
    ) -> EventAction<D::Mode, N> {
        match self.guard_spec(mode, guard).map(|g| g.action) {
            Some(Transition::Switch { mode, reset }) => {
                let state = reset.map_or(*x, |r| r.matrix * x + r.offset);
                EventAction::Switch {
                    mode: self.entered(mode, t, &state),
                    state,
                }
            }
            Some(Transition::Exit { mode }) => EventAction::Switch {
                mode: self.entered(mode, t, x),
                state: *x,
            },
            Some(Transition::Stop) => EventAction::Stop,
            Some(Transition::Record) | None => EventAction::Record,
        }
    }

    fn guard_name(&self, guard: usize) -> String {
        self.names
            .get(guard)
            .cloned()
            .unwrap_or_else(|| format!("g{guard}"))
    }

    /// The rule of the module docs: on a watched guard's surface, the first non-vanishing
    /// derivative along the flow decides; chains of such switches settle within
    /// `guard_count + 4` rounds.
    fn resolve_start_mode(&self, mode: D::Mode, t: f64, x: &State<N>) -> D::Mode {
        let mode = self.time_events_at(mode, t, x);
        let mode = self.entered(mode, t, x);
        super::settle_start_mode(self, mode, t, x, self.names.len() + 4, |m, g| {
            self.start_sign(m, g, t, x)
        })
    }

    /// [`Declared::start_sign`]: every order up to [`MAX_START_ORDER`], exactly.
    fn departure_sign(&self, mode: D::Mode, guard: usize, t: f64, x: &State<N>) -> f64 {
        self.start_sign(mode, guard, t, x)
    }
}

impl<D: Declare<N>, const N: usize> PiecewiseLinear<N> for Declared<D, N> {
    fn matrix(&self, mode: D::Mode) -> SMatrix<f64, N, N> {
        self.built(mode).matrix
    }
    fn forcing(&self, mode: D::Mode) -> Forcing<N> {
        self.built(mode).forcing.clone()
    }
    fn linear_guard(&self, mode: D::Mode, guard: usize) -> LinearGuard<N> {
        self.guard_spec(mode, guard).map_or_else(
            || LinearGuard::affine(State::<N>::zeros(), 1.0),
            |g| g.guard.clone(),
        )
    }
    fn coordinates(&self, mode: D::Mode) -> Option<Coordinates<N>> {
        self.decl.coordinates(mode)
    }
}

/// A [`Declare`] description given as a table of named modes (indexed `0..`), for systems
/// with a handful of modes written by hand.
///
/// ```
/// use jounce::model::declared::{Declared, GuardSpec, ModeSpec, ModeTable, Transition};
/// use jounce::model::{Direction, ExpPolyTerm, Forcing, LinearGuard, State};
/// use jounce::nalgebra::{Matrix2, Vector2};
///
/// // A ball falling under gravity onto the floor x = 0, bouncing with restitution 0.8.
/// let fall = ModeSpec::new(
///     Matrix2::new(0.0, 1.0, 0.0, 0.0),
///     Forcing::none().with(ExpPolyTerm::constant(Vector2::new(0.0, -9.81))),
/// )
/// .guard(0, GuardSpec {
///     guard: LinearGuard::component(0),
///     direction: Direction::Falling,
///     action: Transition::switch_reset(0, Matrix2::new(1.0, 0.0, 0.0, -0.8), Vector2::zeros()),
/// });
/// let ball = Declared::new(ModeTable::new(vec![("fall".into(), fall)], vec!["floor".into()])?)?;
/// // Free fall has no time scale of its own: give the exact integrator its scan step.
/// let mut exact = jounce::exact::Exact::new().scan_step(jounce::exact::ScanStep::Fixed(0.1));
/// let sol = jounce::solve(
///     &ball,
///     &mut exact,
///     &jounce::Ivp { t0: 0.0, t_end: 1.0, x0: State::<2>::new(1.0, 0.0), mode: 0 },
///     &jounce::SolveOptions::default(),
/// )?;
/// let t1 = (2.0f64 / 9.81).sqrt(); // the first impact, in closed form
/// assert!((sol.events[0].t - t1).abs() < 1e-14);
/// # Ok::<(), jounce::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct ModeTable<const N: usize> {
    modes: Vec<(String, ModeSpec<usize, N>)>,
    guards: Vec<String>,
}

impl<const N: usize> ModeTable<N> {
    /// The modes (name and data; transitions name modes by index) and the guard names.
    /// Refuses a transition or a guard id out of range.
    pub fn new(modes: Vec<(String, ModeSpec<usize, N>)>, guards: Vec<String>) -> Result<Self> {
        for (name, m) in &modes {
            for (id, g) in &m.guards {
                if *id >= guards.len() {
                    return Err(Error::InvalidModel {
                        field: format!("modes.{name}.guards"),
                        why: format!(
                            "guard id {id} is out of range (there are {} guards)",
                            guards.len()
                        ),
                    });
                }
                if let Transition::Switch { mode, .. } | Transition::Exit { mode } = g.action
                    && mode >= modes.len()
                {
                    return Err(Error::InvalidModel {
                        field: format!("modes.{name}.guards"),
                        why: format!(
                            "transition to mode {mode}, but there are {} modes",
                            modes.len()
                        ),
                    });
                }
            }
        }
        Ok(ModeTable { modes, guards })
    }

    /// The name of mode `i`.
    pub fn mode_name(&self, i: usize) -> &str {
        &self.modes[i].0
    }
}

impl<const N: usize> Declare<N> for ModeTable<N> {
    type Mode = usize;
    fn mode_count(&self) -> usize {
        self.modes.len()
    }
    fn mode_index(&self, mode: usize) -> usize {
        mode
    }
    fn guard_count(&self) -> usize {
        self.guards.len()
    }
    fn guard_name(&self, guard: usize) -> String {
        self.guards[guard].clone()
    }
    fn declare(&self, mode: usize) -> ModeSpec<usize, N> {
        self.modes[mode].1.clone()
    }
}
