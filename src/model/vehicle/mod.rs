//! Vehicles assembled from bodies and elements: springs, dampers with piecewise-linear
//! characteristics, bump and rebound stops, tyres that lift off, anti-roll bars, seats, and
//! Coulomb friction that sticks exactly.
//!
//! A [`VehicleSpec`] (a Rust value, a preset from [`presets`], or a TOML/JSON model file read
//! by [`mod@file`]) is assembled by [`Vehicle::new`] into a [`Declare`] description; wrapped in
//! [`Declared`] (see [`Vehicle::system`]) it runs under every integrator.
//!
//! The state is the displacements from static equilibrium under gravity (each body's heave
//! `z`, and its pitch and roll where it has those inertias), then their rates. Each element's
//! force is affine in its deflection and rate within a regime; the vehicle's mode is the tuple
//! of its elements' regimes, each element's guards change only its own regime, and a mode's
//! matrices are built on first use. Coordinates, the force law and guards of every element
//! kind, and the conventions at a breakpoint: `docs/vehicle-model.md`.

mod assemble;
mod declare;
mod dispatch;
mod elements;
pub mod file;
mod friction;
pub mod presets;
mod relative;
pub mod road;
pub mod spec;

pub use assemble::assemble;
pub use dispatch::{OnVehicle, with_vehicle};
pub use elements::{damper_force, damper_slopes};
pub use relative::RELATIVE_STIFFNESS;

use road::TrackInput;
pub use road::{HarmonicRoad, MAX_ROAD_HARMONICS, Road, Surface};

pub use spec::{
    BodySpec, ElementKind, ElementSpec, STANDARD_GRAVITY, TableSpec, TrackSpec, VehicleSpec,
};

use nalgebra::{Complex, DMatrix, DVector, SMatrix};

use assemble::{bad, finite_non_negative, finite_positive, point_row};
use elements::{Regimes, check_name, regime_at, regime_of, regimes};

use super::declared::{Declare, Declared, GuardSpec, ModeSpec, Transition};
use super::pwl::{CVector, Coordinates, ExpPolyTerm, Forcing, LinearGuard, TimeFunction};
use super::{Direction, State};
use crate::error::shown_num as num;
use crate::error::{Error, Result};
use crate::model::Ivp;

/// Most degrees of freedom a vehicle may have (states: twice this).
pub const MAX_DOF: usize = 8;

/// Most slopes of a piecewise-linear damper.
pub const MAX_SLOPES: usize = 16;

/// Most stages of a progressive stop.
pub const MAX_STAGES: usize = 8;

/// The vehicle's mode: its elements' regimes in one number (mixed radix, see
/// [`Vehicle::regimes`] and [`Vehicle::mode_label`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct VehicleMode(pub u32);

/// `F = k d + c v + f` within a regime.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Law {
    k: f64,
    c: f64,
    f: f64,
}

/// What one of an element's guards is a function of.
#[derive(Debug, Clone, Copy, PartialEq)]
enum GuardOn {
    /// The deflection `d`: `sign * d + offset`.
    Deflection,
    /// The extension rate `v`: `sign * v + offset`.
    Rate,
    /// The absolute velocity `p` of a skyhook's or groundhook's hook point: `sign * p +
    /// offset`.
    Hook,
    /// The force that holds a sticking friction element or a held hook, against the band it
    /// holds within (formed for each mode, `friction.rs`).
    Holding,
    /// A sampled controller's clock at `hz` samples a second: `sin(pi hz t)`, zero at every
    /// sample instant `k / hz`.
    Clock {
        /// Samples a second.
        hz: f64,
    },
}

/// One of an element's guards.
#[derive(Debug, Clone)]
struct LocalGuard {
    name: String,
    on: GuardOn,
    sign: f64,
    offset: f64,
}

/// An assembled element.
#[derive(Debug, Clone)]
struct Element {
    name: String,
    kind: ElementKind,
    /// Deflection `d = j . q + sum sigma z_track(t)`.
    j: DVector<f64>,
    road: Vec<(usize, f64)>,
    laws: Vec<Law>,
    regime_names: Vec<String>,
    nominal: usize,
    /// Static force (equilibrium under gravity) \[N\].
    f0: f64,
    guards: Vec<LocalGuard>,
    /// Per regime: (local guard, direction, next regime).
    watch: Vec<Vec<(usize, Direction, usize)>>,
    first_guard: usize,
    stride: u32,
    /// Damper breakpoints, to find the regime of a velocity; stop/tyre threshold otherwise.
    breakpoints: Vec<f64>,
    /// A skyhook's or groundhook's hook point: its vertical velocity is `hook . dq/dt`.
    hook: Option<DVector<f64>>,
    /// A sampled controller's rate \[Hz\] (its regimes then change at its samples only).
    clock: Option<f64>,
}

impl Element {
    /// The largest stiffness of any of its regimes \[N/m\].
    fn stiffness(&self) -> f64 {
        self.laws.iter().map(|l| l.k.abs()).fold(0.0, f64::max)
    }
}

/// Buffers of [`Vehicle::element_signals`]: every element's deflection and rate and its
/// force, kept between calls.
#[derive(Debug, Clone, Default)]
pub struct ElementSignals {
    /// `(deflection m, rate m/s)` of every element.
    pub deflections: Vec<(f64, f64)>,
    /// The force of every element \[N\] (positive in tension, static loads included).
    pub forces: Vec<f64>,
    /// Height and rate of each track (rate and acceleration for [`Vehicle::element_rates`]).
    tracks: Vec<(f64, f64)>,
    /// The forces' constant part in a mode (scratch of [`Vehicle::element_rates`]).
    base: Vec<f64>,
}

/// An element's deflection and law as linear forms ([`Vehicle::element_form`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementForm {
    /// The deflection's coefficients over the degrees of freedom.
    pub j: Vec<f64>,
    /// Its road terms: `(track, s)`, the deflection gaining `s` times the track's height.
    pub road: Vec<(usize, f64)>,
    /// Stiffness of the law \[N/m\].
    pub stiffness: f64,
    /// Damping of the law \[N s/m\].
    pub damping: f64,
}

/// A [`VehicleSpec`] checked and assembled for the road input of a run, before its state
/// dimension is a type: [`assemble`](fn@assemble) builds it (every check a model gets is made there, so
/// validating a model is assembling it once), and [`Vehicle::from_assembly`] or
/// [`with_vehicle`] make it a [`Vehicle`] of its dimension. Its methods are the
/// [`Vehicle`]'s own (a vehicle dereferences to its assembly).
#[derive(Debug, Clone)]
pub struct Assembly {
    spec: VehicleSpec,
    road: Road,
    dof_names: Vec<String>,
    state_names: Vec<String>,
    state_units: Vec<&'static str>,
    mass: Vec<f64>,
    elements: Vec<Element>,
    /// Global guard id -> (element, local guard).
    guards: Vec<(usize, usize)>,
    /// Per track: the road under it, in time.
    tracks: Vec<TrackInput>,
    /// The angular frequency of a harmonic road (0 otherwise).
    omega: f64,
    modes: usize,
    q_static: Vec<f64>,
    /// Per body: its (heave, pitch, roll) degree-of-freedom indices.
    body_dofs: Vec<(usize, Option<usize>, Option<usize>)>,
    /// The bodies: the description's, then one per seat (of the seat's name and mass).
    bodies: Vec<BodySpec>,
    /// Coordinates holding the stiff elements' extensions, when the vehicle has any.
    relative: Option<relative::Relative>,
    /// The elements that can hold a motion (friction, continuous skyhook and groundhook), by
    /// index.
    holders: Vec<usize>,
    /// The sample rates of the sampled controllers, each once \[Hz\].
    clocks: Vec<f64>,
}

/// A vehicle assembled from a [`VehicleSpec`] for the road input of a run; `N` is the state
/// dimension, twice the degrees of freedom ([`VehicleSpec::state_dim`]).
#[derive(Debug, Clone)]
pub struct Vehicle<const N: usize> {
    assembly: Assembly,
}

impl<const N: usize> std::ops::Deref for Vehicle<N> {
    type Target = Assembly;
    fn deref(&self) -> &Assembly {
        &self.assembly
    }
}

/// Largest ratio of two element stiffnesses in one vehicle. The state-space matrix holds a
/// soft element's rate beside a stiff one's only to about `eps * ratio` of itself (the
/// entries of the stiff element cancel in the soft one's direction); beyond 1e12 that is
/// 2e-4, and the response of the soft element is no longer what was asked for. The exact
/// integrator works around it for stiff elements between bodies (their extensions become
/// coordinates, [`RELATIVE_STIFFNESS`]), but the model's own right-hand side, which RK45
/// integrates, and every output are formed in the state's coordinates. Measured below it
/// against a 50-digit reference (a quarter car, spring rate over tyre rate 5e6, README
/// *Accuracy limits*): the exact integrator's state within 3e-13 after 0.2 s, with the
/// reference's switch sequence over the first 0.065 s (472 damper switches).
pub const MAX_STIFFNESS_RATIO: f64 = 1e12;

/// Highest sample rate of a sampled skyhook or groundhook controller \[Hz\] (every sample is
/// an event).
pub const MAX_SAMPLE_HZ: f64 = 1e4;

/// Fastest rate of motion a model may have \[1/s\]: `sqrt(k j^2 / m)` and `c j^2 / m` of every
/// element on every degree of freedom it moves. A vehicle's fastest modes are below 1e6 1/s
/// (a 1e12 N/m element on a 45 kg wheel is 1.5e5); beyond 1e9 a value or its unit is wrong.
pub const MAX_RATE: f64 = 1e9;

impl<const N: usize> Vehicle<N> {
    /// The vertical displacement of body point `name` (`<body>` or `<body>.<point>`) as a
    /// row over the degrees of freedom: `z = j . q`.
    pub fn point(&self, name: &str) -> Result<Vec<f64>> {
        point_row(&self.bodies, &self.body_dofs, "point".into(), name)
            .map(|j| j.iter().copied().collect())
    }

    /// The description it was assembled from.
    pub fn spec(&self) -> &VehicleSpec {
        &self.spec
    }

    /// The road input.
    pub fn road(&self) -> &Road {
        &self.road
    }

    /// Names of the state components: the degrees of freedom (`body.z`, `body.pitch`,
    /// `body.roll`), then their rates (`body.vz`, `body.pitch_rate`, `body.roll_rate`).
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// Names of the degrees of freedom (`body.z`, `body.pitch`, `body.roll`).
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// Units of the state components (`m`, `rad`, `m/s`, `rad/s`).
    pub fn state_units(&self) -> &[&'static str] {
        &self.state_units
    }

    /// The index of the state component named `name`.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names.iter().position(|n| n == name)
    }

    /// The diagonal of the mass matrix (masses \[kg\], inertias \[kg m²\]), by degree of
    /// freedom.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// The static displacement under gravity from the elements' free positions \[m, rad\], by
    /// degree of freedom (the state is measured from it).
    pub fn static_displacement(&self) -> &[f64] {
        &self.q_static
    }

    /// Names of the elements, in order.
    pub fn element_names(&self) -> Vec<&str> {
        self.elements.iter().map(|e| e.name.as_str()).collect()
    }

    /// The static force of each element at equilibrium \[N\] (positive in tension; a loaded
    /// tyre's is negative).
    pub fn static_forces(&self) -> Vec<f64> {
        self.elements.iter().map(|e| e.f0).collect()
    }

    /// The element of guard `guard` (its index).
    pub fn guard_element(&self, guard: usize) -> Option<usize> {
        self.guards.get(guard).map(|&(e, _)| e)
    }

    /// The regime of every element in `mode` (indices into [`regime_names`](Self::regime_names)).
    pub fn regimes(&self, mode: VehicleMode) -> Vec<usize> {
        self.elements.iter().map(|e| regime_of(e, mode)).collect()
    }

    /// The regime names of element `element`.
    pub fn regime_names(&self, element: usize) -> &[String] {
        &self.elements[element].regime_names
    }

    /// The name of element `element`'s regime in `mode`.
    pub fn regime_name(&self, element: usize, mode: VehicleMode) -> &str {
        let e = &self.elements[element];
        &e.regime_names[regime_of(e, mode)]
    }

    /// `element=regime` for every element with more than one regime, space-separated.
    pub fn mode_label(&self, mode: VehicleMode) -> String {
        let parts: Vec<String> = self
            .elements
            .iter()
            .filter(|e| e.laws.len() > 1)
            .map(|e| format!("{}={}", e.name, e.regime_names[regime_of(e, mode)]))
            .collect();
        if parts.is_empty() {
            "linear".into()
        } else {
            parts.join(" ")
        }
    }

    /// The road height of track `track` at `t` \[m\] and its rate \[m/s\].
    pub fn track(&self, track: usize, t: f64) -> (f64, f64) {
        self.tracks[track].at(t)
    }

    /// Delay of each track \[s\].
    pub fn track_delays(&self) -> Vec<f64> {
        self.tracks.iter().map(|t| t.delay).collect()
    }

    /// Element `e`'s deflection and its rate at `x`, with the height and rate of each track
    /// from `track`.
    #[inline]
    fn deflection_on(
        &self,
        e: &Element,
        x: &State<N>,
        track: impl Fn(usize) -> (f64, f64),
    ) -> (f64, f64) {
        let n = N / 2;
        let (mut d, mut v) = (0.0, 0.0);
        for i in 0..n {
            d += e.j[i] * x[i];
            v += e.j[i] * x[n + i];
        }
        for &(tr, s) in &e.road {
            let (z, zd) = track(tr);
            d += s * z;
            v += s * zd;
        }
        (d, v)
    }

    /// The absolute vertical velocity of element `e`'s hook point at `x` (0 for an element
    /// without one).
    #[inline]
    fn hook_velocity(&self, e: &Element, x: &State<N>) -> f64 {
        let n = N / 2;
        e.hook
            .as_ref()
            .map_or(0.0, |h| (0..n).map(|i| h[i] * x[n + i]).sum())
    }

    /// The force of element `e` in `mode` at deflection and rate `(d, v)`.
    #[inline]
    fn force(e: &Element, mode: VehicleMode, (d, v): (f64, f64)) -> f64 {
        let law = e.laws[regime_of(e, mode)];
        law.k * d + law.c * v + law.f
    }

    /// The deflection (extension from static, m) and its rate (m/s) of every element at
    /// `(t, x)`.
    pub fn deflections(&self, t: f64, x: &State<N>) -> Vec<(f64, f64)> {
        let mut s = ElementSignals::default();
        self.deflections_into(t, x, &mut s);
        s.deflections
    }

    /// The force of every element at `(t, x)` in `mode` \[N\] (positive in tension, static
    /// loads included).
    pub fn forces(&self, mode: VehicleMode, t: f64, x: &State<N>) -> Vec<f64> {
        let mut s = ElementSignals::default();
        self.element_signals(mode, t, x, &mut s);
        s.forces
    }

    /// [`deflections`](Self::deflections) and [`forces`](Self::forces) at once into `out`'s
    /// buffers (kept between calls: no allocation once they have grown), each track's road
    /// read once and each deflection formed once; the same numbers, bit for bit.
    pub fn element_signals(
        &self,
        mode: VehicleMode,
        t: f64,
        x: &State<N>,
        out: &mut ElementSignals,
    ) {
        self.deflections_into(t, x, out);
        let ElementSignals {
            deflections,
            forces,
            ..
        } = out;
        self.forces_into(mode, deflections.iter().copied(), forces);
    }

    /// Every element's force in `mode` at its `(deflection, rate)` from `deflections`, holds
    /// applied, into `forces`.
    fn forces_into(
        &self,
        mode: VehicleMode,
        deflections: impl Iterator<Item = (f64, f64)>,
        forces: &mut Vec<f64>,
    ) {
        forces.clear();
        forces.extend(
            (self.elements.iter())
                .zip(deflections)
                .map(|(e, d)| Self::force(e, mode, d)),
        );
        self.hold(mode, forces);
    }

    /// The time derivatives of [`element_signals`](Self::element_signals) along a motion of
    /// the mode `mode` through the time `t` with state rate `dx = dx/dt` (the mode's flow):
    /// each element's `(deflection rate m/s, rate's rate m/s^2)` in `out.deflections` and
    /// its force rate \[N/s\] in `out.forces`.
    ///
    /// Within a mode every signal is an affine function of the state and of the tracks'
    /// heights and rates (the laws are linear, and a hold's force a linear form of the
    /// others), so its derivative is the same function of `dx` and of the tracks' rates and
    /// accelerations, less its constant part: exact, with no difference quotient (whose
    /// rounding, over a short span, would swamp a signal that is zero to rounding). The tracks
    /// are read at `t`: pass the instant just before a knot for a left limit there.
    pub fn element_rates(
        &self,
        mode: VehicleMode,
        t: f64,
        dx: &State<N>,
        out: &mut ElementSignals,
    ) {
        let ElementSignals {
            deflections,
            forces,
            tracks,
            base,
        } = out;
        tracks.clear();
        tracks.extend((self.tracks.iter()).map(|tr| tr.rates(t)));
        deflections.clear();
        deflections
            .extend((self.elements.iter()).map(|e| self.deflection_on(e, dx, |tr| tracks[tr])));
        self.forces_into(mode, deflections.iter().copied(), forces);
        self.forces_into(mode, std::iter::repeat((0.0, 0.0)), base);
        for (f, b) in forces.iter_mut().zip(base.iter()) {
            *f -= b;
        }
    }

    fn deflections_into(&self, t: f64, x: &State<N>, out: &mut ElementSignals) {
        let ElementSignals {
            deflections,
            tracks,
            ..
        } = out;
        tracks.clear();
        tracks.extend((0..self.tracks.len()).map(|tr| self.track(tr, t)));
        deflections.clear();
        deflections
            .extend((self.elements.iter()).map(|e| self.deflection_on(e, x, |tr| tracks[tr])));
    }

    /// Element `element` as linear forms, for frequency responses: its deflection
    /// `d = j . q + sum s z_track` and rate `v = j . dq/dt + sum s dz_track/dt` (`j` over the
    /// degrees of freedom, `road` as `(track, s)`), and its law in `mode`, force
    /// `stiffness d + damping v` plus a constant.
    pub fn element_form(&self, element: usize, mode: VehicleMode) -> ElementForm {
        let e = &self.elements[element];
        let law = e.laws[regime_of(e, mode)];
        ElementForm {
            j: e.j.iter().copied().collect(),
            road: e.road.clone(),
            stiffness: law.k,
            damping: law.c,
        }
    }

    /// How the road under track `track` enters the flow in `mode`: `(b_z, b_zd)` with
    /// `dx/dt = A x + b_z z + b_zd dz/dt + ...`, the columns of a frequency response to that
    /// track's height.
    pub fn road_input(&self, mode: VehicleMode, track: usize) -> (State<N>, State<N>) {
        let n = N / 2;
        let (mut bz, mut bzd) = (State::<N>::zeros(), State::<N>::zeros());
        for e in &self.elements {
            let law = e.laws[regime_of(e, mode)];
            for &(tr, s) in &e.road {
                if tr != track {
                    continue;
                }
                for i in 0..n {
                    bz[n + i] -= law.k * s * e.j[i] / self.mass[i];
                    bzd[n + i] -= law.c * s * e.j[i] / self.mass[i];
                }
            }
        }
        let stuck = self.stuck(mode);
        if stuck.is_empty() {
            (bz, bzd)
        } else {
            friction::Holding::<N>::new(&self.elements, &stuck, &self.mass)
                .project_columns((bz, bzd))
        }
    }

    /// The elements whose extension is a coordinate of its own in the matrices the exact
    /// integrator decomposes (those [`RELATIVE_STIFFNESS`] times stiffer than the softest
    /// element, stiffest first; see [`PiecewiseLinear::coordinates`]), by index. Empty for a
    /// vehicle without stiff elements, whose matrices are the state's own.
    ///
    /// [`PiecewiseLinear::coordinates`]: crate::model::PiecewiseLinear::coordinates
    pub fn relative_elements(&self) -> Vec<usize> {
        self.relative
            .as_ref()
            .map_or_else(Vec::new, |r| r.pivots.iter().map(|&(e, _)| e).collect())
    }

    /// The sample rates of the sampled controllers, each once \[Hz\] (empty: none).
    pub fn sample_rates(&self) -> &[f64] {
        &self.clocks
    }

    /// The friction elements that stick in `mode`, by index (their points move together and
    /// their force is the one that holds them).
    pub fn sticking(&self, mode: VehicleMode) -> Vec<usize> {
        self.stuck(mode).to_vec()
    }

    /// The kind of element `element`.
    pub fn element_kind(&self, element: usize) -> ElementKind {
        self.elements[element].kind
    }

    /// Whether element `element` connects two bodies (a suspension element) rather than a
    /// body and the road.
    pub fn between_bodies(&self, element: usize) -> bool {
        self.elements[element].road.is_empty()
    }

    /// The mode whose regimes hold at `(t, x)`: every damper in the regime of its velocity
    /// (breakpoints half-open), stops engaged beyond their clearance, tyres off the road where
    /// their compression is negative. A state on a switching surface is settled further by
    /// [`resolve_start_mode`](crate::model::HybridSystem::resolve_start_mode) at the start of
    /// a run.
    pub fn mode_at(&self, t: f64, x: &State<N>) -> VehicleMode {
        self.mode_on(x, |tr| self.track(tr, t))
    }

    /// The mode at state `x` with each track's height and rate from `track`.
    fn mode_on(&self, x: &State<N>, track: impl Fn(usize) -> (f64, f64) + Copy) -> VehicleMode {
        let mut id = 0u32;
        for e in &self.elements {
            if e.laws.len() < 2 {
                continue;
            }
            let (d, v) = self.deflection_on(e, x, track);
            id += regime_at(e, d, v, self.hook_velocity(e, x)) as u32 * e.stride;
        }
        VehicleMode(id)
    }

    /// The regimes each element can take at rest (state zero, every road at zero): per element,
    /// its regime there first, then the regime across a breakpoint it sits on (a damper at
    /// zero velocity on a breakpoint at zero, a stop exactly at its clearance, a tyre at zero
    /// load), if any.
    pub fn regimes_at_rest(&self) -> Vec<Vec<usize>> {
        let x = State::<N>::zeros();
        self.elements
            .iter()
            .map(|e| {
                if e.laws.len() < 2 {
                    return vec![0];
                }
                let (d, v) = self.deflection_on(e, &x, |_| (0.0, 0.0));
                let r = regime_at(e, d, v, 0.0);
                let on_edge = match e.kind {
                    ElementKind::Damper => e.breakpoints.contains(&v),
                    ElementKind::BumpStop => d + e.breakpoints[0] == 0.0,
                    ElementKind::ReboundStop => d - e.breakpoints[0] == 0.0,
                    ElementKind::Tyre => e.breakpoints[0] - d == 0.0,
                    _ => false,
                };
                match (e.kind, on_edge) {
                    (ElementKind::Damper, true) if r > 0 => vec![r, r - 1],
                    (ElementKind::Damper, _) | (_, false) => vec![r],
                    (_, true) => vec![r, 1 - r],
                }
            })
            .collect()
    }

    /// The mode at rest (state zero, every road at zero).
    pub fn mode_at_rest(&self) -> VehicleMode {
        self.mode_on(&State::<N>::zeros(), |_| (0.0, 0.0))
    }

    /// The mode in which element `i` is in regime `regimes[i]` (indices into
    /// [`regime_names`](Self::regime_names)); `None` when the list has the wrong length or a
    /// regime does not exist.
    pub fn mode_of(&self, regimes: &[usize]) -> Option<VehicleMode> {
        if regimes.len() != self.elements.len() {
            return None;
        }
        let mut id = 0u32;
        for (e, &r) in self.elements.iter().zip(regimes) {
            if r >= e.laws.len().max(1) {
                return None;
            }
            if e.laws.len() > 1 {
                id += r as u32 * e.stride;
            }
        }
        Some(VehicleMode(id))
    }

    /// The initial-value problem from rest at static equilibrium (state zero) at `t = 0`.
    pub fn ivp_at_rest(&self, t_end: f64) -> Ivp<VehicleMode, N> {
        let x0 = State::<N>::zeros();
        Ivp {
            t0: 0.0,
            t_end,
            x0,
            mode: self.mode_at(0.0, &x0),
        }
    }

    /// The excitation angular frequency of a harmonic road \[rad/s\] (0 for other roads).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    fn time_terms(&self, e: &Element, rate: bool, scale: f64) -> TimeFunction {
        let mut h = Forcing::none();
        for &(tr, s) in &e.road {
            let ti = &self.tracks[tr];
            for &(p, w) in &ti.harmonics {
                // z = Re(-i P e^{iwt}), dz/dt = Re(w P e^{iwt})
                let c = if rate {
                    p * w
                } else {
                    Complex::new(0.0, -1.0) * p
                };
                h.terms.push(ExpPolyTerm {
                    coeff: CVector::<1>::new(c * (s * scale)),
                    rate: Complex::new(0.0, w),
                    power: 0,
                });
            }
            if let Some(pr) = &ti.profile {
                h = h.with_input(pr.clone(), u32::from(rate), State::<1>::new(s * scale));
            }
        }
        h.merged()
    }
}
