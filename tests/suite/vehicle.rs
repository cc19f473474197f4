//! Vehicle models assembled from elements, each checked against an independent reference:
//! the paper's own quarter-car code, hand-written flows run with Dopri5 at rtol 1e-12, closed
//! forms (static loads, the two-degree-of-freedom bounce–pitch frequencies, the free flight of
//! a lifted wheel), and exact against Dopri5 switching instants on every preset.

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::vehicle::file::{parse_model, to_toml};
use jounce::model::vehicle::{
    BodySpec, ElementKind, ElementSpec, HarmonicRoad, OnVehicle, TableSpec, Vehicle, VehicleMode,
    VehicleSpec, presets, with_vehicle,
};
use jounce::model::{
    Declare, Declared, Direction, EventAction, HybridSystem, PiecewiseLinear, QuarterCarParams,
    State,
};
use jounce::paper::characteristic_roots;
use jounce::paper::{DamperMode, QuarterCar};
use jounce::{Ivp, Solution, SolveOptions, solve};

const G: f64 = 9.81;

fn dopri<const N: usize>() -> Dopri5<N> {
    Dopri5::new().tolerances(1e-12, 1e-14)
}

fn worst_event_gap<M, N2, const N: usize, const K: usize>(
    a: &Solution<M, N>,
    b: &Solution<N2, K>,
) -> f64 {
    assert_eq!(a.events.len(), b.events.len(), "event counts differ");
    a.events
        .iter()
        .zip(&b.events)
        .map(|(x, y)| (x.t - y.t).abs())
        .fold(0.0, f64::max)
}

fn sorted_roots(a: &jounce::nalgebra::SMatrix<f64, 4, 4>) -> Vec<(f64, f64)> {
    let ev = a.try_schur(1e-15, 100_000).unwrap().complex_eigenvalues();
    let mut r: Vec<(f64, f64)> = ev.iter().map(|z| (z.re, z.im)).collect();
    r.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    r
}

/// The `paper` preset against the paper's own quarter-car code: Table 1 (the characteristic
/// roots of Eq. 5 in each damper mode) to 1e-12 relative, and the switching instants and the
/// suspension travel y2 of a run from rest.
#[test]
fn paper_preset_reproduces_the_quarter_car() {
    let p = QuarterCarParams::paper();
    let road = HarmonicRoad {
        amplitude: 1.0,
        freq_hz: 2.0,
    };
    let car = Vehicle::<4>::system(&presets::paper(&p), road).unwrap();
    let v = car.description();
    // Table 1.
    for (dm, regime) in [(DamperMode::Compression, 0u32), (DamperMode::Rebound, 1)] {
        let a = car.matrix(VehicleMode(regime));
        assert_eq!(
            v.mode_label(VehicleMode(regime)),
            format!("damper={}", dm.name())
        );
        let mine = sorted_roots(&a);
        let mut paper: Vec<(f64, f64)> = characteristic_roots(&p, dm)
            .iter()
            .map(|z| (z.re, z.im))
            .collect();
        paper.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
        for (x, y) in mine.iter().zip(&paper) {
            let scale = y.0.hypot(y.1);
            assert!(
                (x.0 - y.0).abs() <= 1e-12 * scale && (x.1 - y.1).abs() <= 1e-12 * scale,
                "{dm:?}: {x:?} vs Table 1 {y:?}"
            );
        }
    }
    // A run from rest, both exact.
    let qc = QuarterCar::new(p, 2.0).unwrap();
    let opts = SolveOptions::default();
    let a = solve(&qc, &mut Exact::new(), &qc.ivp_from_rest(5.0), &opts).unwrap();
    let b = solve(&car, &mut Exact::new(), &v.ivp_at_rest(5.0), &opts).unwrap();
    assert_eq!(v.mode_label(b.mode0), "damper=compression"); // Eq. (12) at rest
    assert!(a.events.len() > 15);
    let gap = worst_event_gap(&a, &b);
    assert!(gap < 1e-12, "switching instants differ by {gap:e} s");
    for k in 1..50 {
        let t = 0.1 * k as f64;
        let y = a.eval(t).unwrap();
        let x = b.eval(t).unwrap();
        let y2 = x[1] - x[0]; // body.z - wheel.z
        let y1 = x[0] - (qc.omega() * t).sin();
        assert!((y2 - y[1]).abs() < 1e-11, "t = {t}: y2 {y2} vs {}", y[1]);
        assert!((y1 - y[0]).abs() < 1e-11, "t = {t}: y1 {y1} vs {}", y[0]);
    }
}

fn road_for(name: &str) -> HarmonicRoad {
    match name {
        "paper" => HarmonicRoad {
            amplitude: 1.0,
            freq_hz: 2.0,
        },
        // Amplitude chosen so that every element of the car switches within 3 s: all three
        // damper breakpoints, both stops, and the tyre's lift-off and landing.
        "quarter-car-stops" => HarmonicRoad {
            amplitude: 0.04,
            freq_hz: 1.5,
        },
        _ => HarmonicRoad {
            amplitude: 0.02,
            freq_hz: 1.5,
        },
    }
}

/// Exact against Dopri5 (rtol 1e-12) on every preset: the same events, within 1e-11 s.
#[test]
fn every_preset_exact_agrees_with_dopri5() {
    for name in presets::NAMES {
        let spec = presets::preset(name).unwrap();
        let road = road_for(name);
        struct Gap;
        impl OnVehicle for Gap {
            type Output = (f64, usize);
            fn run<const N: usize, const W: usize>(
                self,
                car: Declared<Vehicle<N>, N>,
            ) -> jounce::Result<(f64, usize)> {
                let ivp = car.description().ivp_at_rest(3.0);
                let opts = SolveOptions::default();
                let a = solve(&car, &mut Exact::new(), &ivp, &opts)?;
                let b = solve(&car, &mut dopri(), &ivp, &opts)?;
                Ok((worst_event_gap(&a, &b), a.events.len()))
            }
        }
        let (gap, n) = with_vehicle(&spec, road, Gap).unwrap();
        assert!(n >= 10, "{name}: only {n} events");
        assert!(
            gap < 1e-11,
            "{name}: switching instants differ by {gap:e} s"
        );
    }
}

/// quarter-car-stops at 0.04 m, 1.5 Hz: every element switches (so the agreement above
/// covers stops and lift-off), and the damper starts in compression.
#[test]
fn quarter_car_stops_exercises_every_element_and_starts_in_compression() {
    let spec = presets::quarter_car_stops();
    let car = Vehicle::<4>::system(&spec, road_for("quarter-car-stops")).unwrap();
    let v = car.description();
    let ivp = v.ivp_at_rest(3.0);
    // The half-open rule alone puts v = 0 into the first rebound slope ...
    assert_eq!(v.regime_name(1, ivp.mode), "rebound1");
    let sol = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    // ... but dv/dt = 0 too and d2v/dt2 < 0 at t = 0: the damper starts in compression.
    assert_eq!(v.regime_name(1, sol.mode0), "compression1");
    let x0 = State::<4>::zeros();
    let g = car.guard_id("damper#2").unwrap();
    assert_eq!(car.start_sign(ivp.mode, g, 0.0, &x0), -1.0);
    let dx = car.flow(ivp.mode, 0.0, &x0);
    assert_eq!(dx[2] - dx[3], 0.0, "dv/dt at rest");
    let mut seen = std::collections::BTreeSet::new();
    for e in &sol.events {
        for &g in &e.guards {
            seen.insert(car.guard_name(g));
        }
    }
    let want = [
        "bump_stop",
        "damper#1",
        "damper#2",
        "damper#3",
        "rebound_stop",
        "tyre",
    ];
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), want);
}

// ---------------------------------------------------------------------------------------
// Independent formulations: the physics written out by hand from the issue's statement, in
// total forces with gravity explicit, modes as plain bit sets.

/// quarter-car-stops by hand. State (zs, zu, vs, vu) from static equilibrium. Mode: damper
/// regime 0..4 (bits 0-1), bump stop (bit 2), rebound stop (bit 3), airborne (bit 4).
struct HandQuarterCar {
    w: f64,
    amp: f64,
}

const MS: f64 = 400.0;
const MU: f64 = 45.0;
const KS: f64 = 22e3;
const KT: f64 = 190e3;
const KSTOP: f64 = 250e3;
const SLOPES: [f64; 4] = [600.0, 1800.0, 4500.0, 1500.0];
const BPS: [f64; 3] = [-0.1, 0.0, 0.15];

impl HandQuarterCar {
    fn damper(v: f64, r: usize) -> f64 {
        // continuous, F(0) = 0, slopes as stated
        match r {
            0 => SLOPES[1] * BPS[0] + SLOPES[0] * (v - BPS[0]),
            1 => SLOPES[1] * v,
            2 => SLOPES[2] * v,
            _ => SLOPES[2] * BPS[2] + SLOPES[3] * (v - BPS[2]),
        }
    }
}

impl HybridSystem<4> for HandQuarterCar {
    type Mode = u32;
    fn flow(&self, m: u32, t: f64, x: &State<4>) -> State<4> {
        let (zs, zu, vs, vu) = (x[0], x[1], x[2], x[3]);
        let zr = self.amp * (self.w * t).sin();
        let defl = zs - zu; // extension from static
        let spring_compression = MS * G / KS - defl;
        let mut up_on_body = KS * spring_compression - Self::damper(vs - vu, (m & 3) as usize);
        if m & 4 != 0 {
            up_on_body += KSTOP * (-defl - 0.06);
        }
        if m & 8 != 0 {
            up_on_body -= KSTOP * (defl - 0.09);
        }
        let tyre = if m & 16 != 0 {
            0.0
        } else {
            KT * ((MS + MU) * G / KT + zr - zu)
        };
        State::<4>::new(
            vs,
            vu,
            (up_on_body - MS * G) / MS,
            (tyre - up_on_body - MU * G) / MU,
        )
    }
    fn guard_count(&self) -> usize {
        6 // damper breakpoints 0..3, bump, rebound, tyre
    }
    fn guard_direction(&self, m: u32, g: usize) -> Option<Direction> {
        let r = (m & 3) as usize;
        match g {
            0..=2 if g == r => Some(Direction::Rising),
            0..=2 if g + 1 == r => Some(Direction::Falling),
            0..=2 => None,
            3 => Some(if m & 4 != 0 {
                Direction::Rising
            } else {
                Direction::Falling
            }),
            4 => Some(if m & 8 != 0 {
                Direction::Falling
            } else {
                Direction::Rising
            }),
            _ => Some(if m & 16 != 0 {
                Direction::Rising
            } else {
                Direction::Falling
            }),
        }
    }
    fn guard(&self, _m: u32, g: usize, t: f64, x: &State<4>) -> f64 {
        let defl = x[0] - x[1];
        match g {
            0..=2 => x[2] - x[3] - BPS[g],
            3 => defl + 0.06,
            4 => defl - 0.09,
            _ => (MS + MU) * G / KT + self.amp * (self.w * t).sin() - x[1],
        }
    }
    fn resolve_start_mode(&self, m: u32, _t: f64, _x: &State<4>) -> u32 {
        m // the start mode is given (and checked in its own test)
    }
    fn on_event(&self, m: u32, g: usize, _t: f64, x: &State<4>) -> EventAction<u32, 4> {
        let r = m & 3;
        let next = match g {
            0..=2 if g as u32 == r => (m & !3) | (r + 1),
            0..=2 => (m & !3) | (r - 1),
            3 => m ^ 4,
            4 => m ^ 8,
            _ => m ^ 16,
        };
        EventAction::Switch {
            mode: next,
            state: *x,
        }
    }
}

/// The vehicle's mode in the hand model's numbering.
fn hand_mode(v: &Vehicle<4>, m: VehicleMode) -> u32 {
    let r = v.regimes(m);
    // elements: spring, damper, bump_stop, rebound_stop, tyre
    r[1] as u32 | (r[2] as u32) << 2 | (r[3] as u32) << 3 | (r[4] as u32) << 4
}

#[test]
fn quarter_car_stops_matches_a_hand_written_flow() {
    let road = road_for("quarter-car-stops");
    let car = Vehicle::<4>::system(&presets::quarter_car_stops(), road).unwrap();
    let v = car.description();
    let hand = HandQuarterCar {
        w: 2.0 * std::f64::consts::PI * road.freq_hz,
        amp: road.amplitude,
    };
    let ivp = v.ivp_at_rest(3.0);
    let a = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    let hivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<4>::zeros(),
        mode: 1, // compression1: the start rule's answer, checked in its own test
    };
    let b = solve(&hand, &mut dopri(), &hivp, &SolveOptions::default()).unwrap();
    let gap = worst_event_gap(&a, &b);
    assert!(gap < 1e-10, "switching instants differ by {gap:e} s");
    for (x, y) in a.events.iter().zip(&b.events) {
        assert_eq!(hand_mode(v, x.mode_after), y.mode_after, "at t = {}", x.t);
    }
    let d = (a.x_final - b.x_final).amax() / b.x_final.amax();
    assert!(d < 1e-8, "final states differ by {d:e} (relative)");
}

/// The half and full cars by hand: corners (spring, asymmetric damper, tyre in contact),
/// optional anti-roll bars, sprung-body kinematics written out. Mode: bit i set = damper i
/// in rebound.
/// Per corner: x, y, m_u, k, c_compression, c_rebound, road phase, delay.
type Corner = (f64, f64, f64, f64, f64, f64, f64, f64);

struct HandCar {
    corners: Vec<Corner>,
    m: f64,
    i_pitch: f64,
    i_roll: f64,
    arb: Vec<(usize, usize, f64)>,
    w: f64,
    amp: f64,
    roll: bool,
}

impl HandCar {
    fn half() -> Self {
        let d = (presets::A_FRONT + presets::B_REAR) / presets::SPEED;
        HandCar {
            corners: vec![
                (1.3, 0.0, 40.0, 28e3, 1200.0, 3000.0, 0.0, 0.0),
                (-1.5, 0.0, 45.0, 24e3, 1000.0, 2600.0, 0.0, d),
            ],
            m: 690.0,
            i_pitch: 1222.0,
            i_roll: 1.0,
            arb: vec![],
            w: 0.0,
            amp: 0.0,
            roll: false,
        }
    }
    fn full() -> Self {
        let d = (presets::A_FRONT + presets::B_REAR) / presets::SPEED;
        let h = std::f64::consts::FRAC_PI_2;
        HandCar {
            corners: vec![
                (1.3, 0.76, 40.0, 28e3, 1200.0, 3000.0, 0.0, 0.0),
                (1.3, -0.76, 40.0, 28e3, 1200.0, 3000.0, h, 0.0),
                (-1.5, 0.76, 45.0, 24e3, 1000.0, 2600.0, 0.0, d),
                (-1.5, -0.76, 45.0, 24e3, 1000.0, 2600.0, h, d),
            ],
            m: 1380.0,
            i_pitch: 2440.0,
            i_roll: 380.0,
            arb: vec![(0, 1, 8e3), (2, 3, 5e3)],
            w: 0.0,
            amp: 0.0,
            roll: true,
        }
    }
    fn body_dofs(&self) -> usize {
        if self.roll { 3 } else { 2 }
    }
    /// (suspension deflection, its rate) of corner i: body point minus wheel.
    fn susp(&self, i: usize, x: &[f64]) -> (f64, f64) {
        let nb = self.body_dofs();
        let n = nb + self.corners.len();
        let (cx, cy, ..) = self.corners[i];
        let mut u = x[0] + cx * x[1];
        let mut du = x[n] + cx * x[n + 1];
        if self.roll {
            u += cy * x[2];
            du += cy * x[n + 2];
        }
        (u - x[nb + i], du - x[n + nb + i])
    }
    fn rhs(&self, mode: u32, t: f64, x: &[f64]) -> Vec<f64> {
        let nb = self.body_dofs();
        let n = nb + self.corners.len();
        let mut acc = vec![0.0; n];
        let mut fz = 0.0;
        let mut mp = 0.0;
        let mut mr = 0.0;
        let mut f_susp = vec![0.0; self.corners.len()];
        for (i, c) in self.corners.iter().enumerate() {
            let (d, dd) = self.susp(i, x);
            let cdamp = if mode >> i & 1 == 1 { c.5 } else { c.4 };
            f_susp[i] = c.3 * d + cdamp * dd; // tension, from static (gravity cancels)
        }
        for &(l, r, k) in &self.arb {
            let (dl, _) = self.susp(l, x);
            let (dr, _) = self.susp(r, x);
            let f = k * (dl - dr);
            f_susp[l] += f;
            f_susp[r] -= f;
        }
        for (i, c) in self.corners.iter().enumerate() {
            let f = f_susp[i];
            fz -= f;
            mp -= f * c.0;
            mr -= f * c.1;
            let zr = self.amp * (self.w * (t - c.7) + c.6).sin();
            let tyre = 200e3 * (zr - x[nb + i]);
            acc[nb + i] = (f + tyre) / c.2;
        }
        acc[0] = fz / self.m;
        acc[1] = mp / self.i_pitch;
        if self.roll {
            acc[2] = mr / self.i_roll;
        }
        let mut out = x[n..].to_vec();
        out.extend(acc);
        out
    }
}

impl<const N: usize> HybridSystem<N> for Wrap<N> {
    type Mode = u32;
    fn flow(&self, m: u32, t: f64, x: &State<N>) -> State<N> {
        State::<N>::from_vec(self.0.rhs(m, t, x.as_slice()))
    }
    fn guard_count(&self) -> usize {
        self.0.corners.len()
    }
    fn guard_direction(&self, m: u32, g: usize) -> Option<Direction> {
        Some(if m >> g & 1 == 1 {
            Direction::Falling
        } else {
            Direction::Rising
        })
    }
    fn guard(&self, _m: u32, g: usize, _t: f64, x: &State<N>) -> f64 {
        self.0.susp(g, x.as_slice()).1
    }
    fn resolve_start_mode(&self, m: u32, _t: f64, _x: &State<N>) -> u32 {
        m // the start mode is given, worked out in `check_car`
    }
    fn on_event(&self, m: u32, g: usize, _t: f64, x: &State<N>) -> EventAction<u32, N> {
        EventAction::Switch {
            mode: m ^ (1 << g),
            state: *x,
        }
    }
}

struct Wrap<const N: usize>(HandCar);

fn check_car<const N: usize>(name: &str, mut hand: HandCar) {
    let spec = presets::preset(name).unwrap();
    let road = road_for(name);
    let car = Vehicle::<N>::system(&spec, road).unwrap();
    let v = car.description();
    hand.w = 2.0 * std::f64::consts::PI * road.freq_hz;
    hand.amp = road.amplitude;
    let dampers: Vec<usize> = v
        .element_names()
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with("_damper"))
        .map(|(i, _)| i)
        .collect();
    let to_bits = |m: VehicleMode| -> u32 {
        let r = v.regimes(m);
        dampers
            .iter()
            .enumerate()
            .map(|(k, &e)| (r[e] as u32) << k)
            .sum()
    };
    let ivp = v.ivp_at_rest(3.0);
    let a = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    // The start from rest, by hand: at t = 0 every damper velocity is zero. Where the road
    // under a corner is above zero the tyre pushes the wheel up (dv/dt < 0: compression),
    // below zero pulls it down (rebound); where it is at zero and rising, the wheel's jerk
    // k dz_r/dt / m_u > 0 gives d2v/dt2 < 0 (compression).
    let start: u32 = hand
        .corners
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let zr = hand.amp * (c.6 - hand.w * c.7).sin();
            let rising = (c.6 - hand.w * c.7).cos() > 0.0;
            let rebound = zr < 0.0 || (zr == 0.0 && !rising);
            (rebound as u32) << i
        })
        .sum();
    assert_eq!(to_bits(a.mode0), start, "{name}: start mode");
    let hand = Wrap::<N>(hand);
    let hivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<N>::zeros(),
        mode: start,
    };
    let b = solve(&hand, &mut dopri(), &hivp, &SolveOptions::default()).unwrap();
    let gap = worst_event_gap(&a, &b);
    assert!(
        gap < 1e-10,
        "{name}: switching instants differ by {gap:e} s"
    );
    for (x, y) in a.events.iter().zip(&b.events) {
        assert_eq!(to_bits(x.mode_after), y.mode_after, "{name} at t = {}", x.t);
    }
    let d = (a.x_final - b.x_final).amax() / b.x_final.amax();
    assert!(d < 1e-8, "{name}: final states differ by {d:e} (relative)");
}

#[test]
fn half_car_matches_a_hand_written_flow() {
    check_car::<8>("half-car", HandCar::half());
}

#[test]
fn full_car_matches_a_hand_written_flow() {
    check_car::<14>("full-car", HandCar::full());
}

// ---------------------------------------------------------------------------------------
// Closed forms.

#[test]
fn static_loads_are_the_weights_they_carry() {
    let qc = Vehicle::<4>::new(&presets::quarter_car_stops(), road_for("paper")).unwrap();
    let f = qc.static_forces();
    // spring, damper, bump stop, rebound stop, tyre: compression carries weight
    let want = [-MS * G, 0.0, 0.0, 0.0, -(MS + MU) * G];
    for (x, y) in f.iter().zip(want) {
        assert!((x - y).abs() <= 1e-12 * y.abs().max(1.0), "{f:?}");
    }
    // Half car: the body's weight splits by the lever rule; each tyre adds its wheel.
    let hc = Vehicle::<8>::new(&presets::half_car(), road_for("half-car")).unwrap();
    let f = hc.static_forces();
    let (a, b) = (presets::A_FRONT, presets::B_REAR);
    let front = -690.0 * G * b / (a + b);
    let rear = -690.0 * G * a / (a + b);
    let want = [front, 0.0, front - 40.0 * G, rear, 0.0, rear - 45.0 * G];
    for (x, y) in f.iter().zip(want) {
        assert!(
            (x - y).abs() <= 1e-10 * y.abs().max(1.0),
            "{f:?} vs {want:?}"
        );
    }
}

/// A rigid body on two springs to the ground at x = a and x = -b: its bounce and pitch
/// frequencies against the textbook two-degree-of-freedom formula.
#[test]
fn bounce_and_pitch_frequencies_match_the_two_dof_formula() {
    let (m, i, a, b, kf, kr) = (690.0, 1222.0, 1.3, 1.5, 28e3, 24e3);
    let mut body = BodySpec {
        name: "body".into(),
        mass: m,
        pitch_inertia: Some(i),
        roll_inertia: None,
        points: Default::default(),
    };
    body.points.insert("front".into(), [a, 0.0]);
    body.points.insert("rear".into(), [-b, 0.0]);
    let spec = VehicleSpec {
        name: "bounce-pitch".into(),
        description: String::new(),
        gravity: G,
        speed: None,
        bodies: vec![body],
        tracks: vec![],
        elements: vec![
            ElementSpec::new("front", ElementKind::Spring)
                .between("body.front", None)
                .stiffness(kf),
            ElementSpec::new("rear", ElementKind::Spring)
                .between("body.rear", None)
                .stiffness(kr),
        ],
    };
    let car = Vehicle::<4>::system(&spec, road_for("paper")).unwrap();
    let mut w2: Vec<f64> = sorted_roots(&car.matrix(VehicleMode(0)))
        .iter()
        .filter(|r| r.1 > 0.0)
        .map(|r| r.1 * r.1)
        .collect();
    w2.sort_by(f64::total_cmp);
    let (kz, kt, kzt) = (kf + kr, kf * a * a + kr * b * b, kr * b - kf * a);
    let (p, q) = (kz / m + kt / i, (kz * kt - kzt * kzt) / (m * i));
    let disc = (p * p - 4.0 * q).sqrt();
    let want = [(p - disc) / 2.0, (p + disc) / 2.0];
    for (x, y) in w2.iter().zip(want) {
        assert!((x - y).abs() <= 1e-12 * y, "omega^2 {x} vs {y}");
    }
    // static: heave and pitch under gravity from the same stiffnesses
    let v = car.description();
    let qs = v.static_displacement();
    let det = kz * kt - kzt * kzt;
    let z = -m * G * kt / det;
    let th = -m * G * kzt / det;
    assert!(
        (qs[0] - z).abs() < 1e-14 && (qs[1] - th).abs() < 1e-14,
        "{qs:?}"
    );
}

/// A wheel on a tyre that lifts off, thrown upwards from its static position: contact is a
/// sine, flight a parabola under g, touchdown where the tyre's compression returns to zero.
#[test]
fn a_lifted_wheel_flies_a_parabola() {
    let (m, k, v0) = (45.0, 190e3, 1.0);
    let spec = VehicleSpec {
        name: "wheel".into(),
        description: String::new(),
        gravity: G,
        speed: None,
        bodies: vec![BodySpec {
            name: "wheel".into(),
            mass: m,
            pitch_inertia: None,
            roll_inertia: None,
            points: Default::default(),
        }],
        tracks: vec![],
        elements: vec![
            ElementSpec::new("tyre", ElementKind::Tyre)
                .between("wheel", None)
                .stiffness(k),
        ],
    };
    let car = Vehicle::<2>::system(
        &spec,
        HarmonicRoad {
            amplitude: 0.0,
            freq_hz: 1.0,
        },
    )
    .unwrap();
    let w = (k / m).sqrt();
    let s0 = m * G / k;
    let t_lo = (s0 * w / v0).asin() / w;
    let v_lo = v0 * (w * t_lo).cos();
    let t_td = t_lo + 2.0 * v_lo / G;
    let x0 = State::<2>::new(0.0, v0);
    let ivp = Ivp {
        t0: 0.0,
        t_end: t_td + 0.01,
        x0,
        mode: car.description().mode_at(0.0, &x0),
    };
    let runs: [(Solution<VehicleMode, 2>, f64); 2] = [
        (
            solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap(),
            1e-14,
        ),
        (
            solve(&car, &mut dopri(), &ivp, &SolveOptions::default()).unwrap(),
            1e-11,
        ),
    ];
    for (sol, tol) in &runs {
        let name = sol.integrator;
        assert!(sol.events.len() >= 2, "{name}: {} events", sol.events.len());
        assert!(
            (sol.events[0].t - t_lo).abs() < tol * 10.0,
            "{name}: lift-off {} vs {t_lo}",
            sol.events[0].t
        );
        assert!(
            (sol.events[1].t - t_td).abs() < tol * 100.0,
            "{name}: touchdown {} vs {t_td}",
            sol.events[1].t
        );
        assert_eq!(
            car.description().regime_name(0, sol.events[0].mode_after),
            "airborne"
        );
        let tau = 0.5 * (t_td - t_lo);
        let z = sol.eval(t_lo + tau).unwrap()[0];
        let want = s0 + v_lo * tau - 0.5 * G * tau * tau;
        assert!((z - want).abs() < tol * 10.0, "{name}: apex {z} vs {want}");
    }
}

// ---------------------------------------------------------------------------------------
// Composition, files, names.

/// The paper's car with its damper split into two identical dampers in parallel: their
/// guards are the same function, so every crossing is simultaneous; each event applies both
/// elements' transitions, and the run is the paper's (the same switching instants).
#[test]
fn simultaneous_crossings_of_different_elements_compose() {
    let p = QuarterCarParams::paper();
    let mut spec = presets::paper(&p);
    let half = QuarterCarParams {
        c2_compression: p.c2_compression / 2.0,
        c2_rebound: p.c2_rebound / 2.0,
        ..p
    };
    let d = presets::paper(&half).elements[2].clone();
    spec.elements[2] = ElementSpec {
        name: "damper_a".into(),
        ..d.clone()
    };
    spec.elements.push(ElementSpec {
        name: "damper_b".into(),
        ..d
    });
    let road = road_for("paper");
    let car = Vehicle::<4>::system(&spec, road).unwrap();
    let v = car.description();
    let sol = solve(
        &car,
        &mut Exact::new(),
        &v.ivp_at_rest(5.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let one = Vehicle::<4>::system(&presets::paper(&p), road).unwrap();
    let reference = solve(
        &one,
        &mut Exact::new(),
        &one.description().ivp_at_rest(5.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let gap = worst_event_gap(&sol, &reference);
    assert!(gap < 1e-12, "{gap:e}");
    for e in &sol.events {
        assert_eq!(e.guards.as_slice(), &[0, 1], "at t = {}", e.t);
        let (before, after) = (v.regimes(e.mode_before), v.regimes(e.mode_after));
        assert_eq!(before[2], before[3]);
        assert_eq!(after[2], after[3]);
        assert_ne!(before[2], after[2]);
    }
}

#[test]
fn presets_round_trip_through_toml_and_json() {
    for name in presets::NAMES {
        let spec = presets::preset(name).unwrap();
        let text = to_toml(&spec).unwrap();
        assert_eq!(parse_model(&text, false).unwrap(), spec, "{name} (TOML)");
        let json = serde_json::to_string_pretty(&spec).unwrap();
        assert_eq!(parse_model(&json, true).unwrap(), spec, "{name} (JSON)");
    }
}

#[test]
fn model_file_errors_name_the_field_and_the_line() {
    let text = to_toml(&presets::half_car()).unwrap();
    let line_of = |needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    // a bad value
    let bad = text.replacen("stiffness = 28000.0", "stiffness = -5.0", 1);
    let e = parse_model(&bad, false).unwrap_err();
    assert!(e.contains("elements[0].stiffness"), "{e}");
    assert!(
        e.contains(&format!("line {}", line_of("stiffness = 28000.0"))),
        "{e}"
    );
    // a reference to nothing
    let bad = text.replacen("bottom = \"front_wheel\"", "bottom = \"front_whel\"", 1);
    let e = parse_model(&bad, false).unwrap_err();
    assert!(
        e.contains("elements[0].bottom") && e.contains("front_whel"),
        "{e}"
    );
    assert!(
        e.contains(&format!("line {}", line_of("bottom = \"front_wheel\""))),
        "{e}"
    );
    // a field the element does not have
    let bad = text.replacen(
        "slopes = [1200.0, 3000.0]",
        "slopes = [1200.0, 3000.0]\nclearance = 0.1",
        1,
    );
    let e = parse_model(&bad, false).unwrap_err();
    assert!(
        e.contains("elements[1].clearance") && e.contains("a damper has no"),
        "{e}"
    );
    // a misspelt key: the parser names it and its line
    let bad = text.replacen("stiffness = 28000.0", "stifness = 28000.0", 1);
    let e = parse_model(&bad, false).unwrap_err();
    assert!(
        e.contains("stifness") && e.contains(&format!("line {}", line_of("stiffness = 28000.0"))),
        "{e}"
    );
    // slopes and breakpoints that do not fit
    let bad = text.replacen("breakpoints = [0.0]", "breakpoints = [0.0, 0.1]", 1);
    let e = parse_model(&bad, false).unwrap_err();
    assert!(
        e.contains("elements[1].breakpoints") && e.contains("one fewer"),
        "{e}"
    );
    // JSON: the field path
    let mut spec = presets::quarter_car_stops();
    spec.elements[2].clearance = Some(0.0);
    let e = parse_model(&serde_json::to_string(&spec).unwrap(), true).unwrap_err();
    assert!(e.contains("elements[2].clearance"), "{e}");
    // an unloaded tyre that may lift off
    let mut spec = presets::quarter_car_stops();
    spec.gravity = 0.0;
    let e = parse_model(&serde_json::to_string(&spec).unwrap(), true).unwrap_err();
    assert!(e.contains("carries no load"), "{e}");
    // too many degrees of freedom
    let mut spec = presets::quarter_car_stops();
    for k in 0..8 {
        let mut b = spec.bodies[1].clone();
        b.name = format!("extra{k}");
        spec.bodies.push(b);
    }
    let e = parse_model(&serde_json::to_string(&spec).unwrap(), true).unwrap_err();
    assert!(e.contains("at most 8"), "{e}");
}

#[test]
fn guards_are_addressable_by_name() {
    let car = Vehicle::<14>::system(&presets::full_car(), road_for("full-car")).unwrap();
    for (i, name) in [
        "front_left_damper",
        "front_right_damper",
        "rear_left_damper",
        "rear_right_damper",
    ]
    .iter()
    .enumerate()
    {
        let g = car.guard_id(name).unwrap();
        assert_eq!(g, i);
        assert_eq!(car.guard_name(g), *name);
    }
    assert_eq!(car.guard_id("nosuch"), None);
    assert_eq!(Declare::mode_count(car.description()), 16);
}

/// The sweep's ingredient on elements: the `paper` preset run from rest until its transient
/// has died out reaches the periodic orbit that `analysis::steady_state` finds for the
/// paper's own model, at every frequency tried.
#[test]
fn paper_preset_reaches_the_steady_state_of_the_sweep() {
    let p = QuarterCarParams::paper();
    for f in [1.0, 2.0, 5.0, 10.0] {
        let ss = jounce::paper::steady_state(&p, f, &Default::default()).unwrap();
        let road = HarmonicRoad {
            amplitude: 1.0,
            freq_hz: f,
        };
        let car = Vehicle::<4>::system(&presets::paper(&p), road).unwrap();
        let periods = (60.0 * f).round();
        let t_end = periods / f;
        let opts = SolveOptions {
            dense: false,
            ..SolveOptions::default()
        };
        let sol = solve(
            &car,
            &mut Exact::new(),
            &car.description().ivp_at_rest(t_end),
            &opts,
        )
        .unwrap();
        let x = sol.x_final;
        let w = 2.0 * std::f64::consts::PI * f;
        let y = [
            x[0] - (w * t_end).sin(),
            x[1] - x[0],
            x[2] - w * (w * t_end).cos(),
            x[3] - x[2],
        ];
        let y_ss = ss.period.x0;
        let scale = y_ss.amax();
        let d = (0..4).map(|i| (y[i] - y_ss[i]).abs()).fold(0.0, f64::max) / scale;
        assert!(
            d < 1e-9,
            "{f} Hz: periodic states differ by {d:e} (relative); residual {}",
            ss.residual
        );
    }
}

/// A car thrown off the ground part of every period: the Newton search of the periodic orbit
/// used to take a huge step along the near-free direction of the airborne phase and "converge"
/// to a car 2e14 m up (relative residual small, absolute residual metres). The orbit found now
/// is bounded, periodic under an independent integrator (Dopri5, rtol 1e-12), and it is where
/// the run from rest ends up.
#[test]
fn a_hopping_car_has_a_bounded_periodic_orbit() {
    let road = HarmonicRoad {
        amplitude: 0.04,
        freq_hz: 1.5,
    };
    let car = Vehicle::<4>::system(&presets::quarter_car_stops(), road).unwrap();
    let period = 1.0 / road.freq_hz;
    let orbit = jounce::study::steady::orbit_from_rest(&car, period).unwrap();
    let x0 = orbit.x0;
    assert!(x0.amax() < 30.0, "orbit state {x0:?}");
    assert!(
        orbit
            .solution
            .events
            .iter()
            .any(|e| car.guard_name(e.guards[0]).contains("tyre")),
        "the wheel should leave the ground on this orbit"
    );
    let ivp = Ivp {
        t0: 0.0,
        t_end: period,
        x0,
        mode: orbit.mode0,
    };
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let rk = solve(&car, &mut dopri(), &ivp, &opts).unwrap();
    let d = (rk.x_final - x0).amax() / x0.amax();
    assert!(d < 1e-8, "not periodic under Dopri5: {d:e}");
    let from_rest = solve(
        &car,
        &mut Exact::new(),
        &car.description().ivp_at_rest(300.0 * period),
        &opts,
    )
    .unwrap();
    let d = (from_rest.x_final - x0).amax() / x0.amax();
    assert!(
        d < 1e-8,
        "the run from rest does not reach the orbit: {d:e}"
    );
    assert!(orbit.spectral_radius() < 1.0);
}

/// One exact integrator kept across periods (as the periodic-orbit search does, so each mode's
/// closed form is built once) gives the very numbers of a fresh integrator each period, on a
/// model that visits many modes (stops, lift-off).
#[test]
fn a_kept_exact_integrator_repeats_a_fresh_one_bit_for_bit() {
    let road = HarmonicRoad {
        amplitude: 0.04,
        freq_hz: 1.5,
    };
    let car = Vehicle::<4>::system(&presets::quarter_car_stops(), road).unwrap();
    let period = 1.0 / road.freq_hz;
    let mut kept = Exact::new();
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let mut ivp = car.description().ivp_at_rest(period);
    let mut modes = std::collections::BTreeSet::new();
    for _ in 0..8 {
        let a = solve(&car, &mut kept, &ivp, &opts).unwrap();
        let b = solve(&car, &mut Exact::new(), &ivp, &opts).unwrap();
        assert_eq!(a.x_final, b.x_final);
        assert_eq!(a.event_times(), b.event_times());
        assert_eq!(a.stats, b.stats);
        modes.extend(a.events.iter().map(|e| e.mode_after.0));
        ivp.x0 = a.x_final;
        ivp.mode = a.mode_final;
    }
    assert!(modes.len() >= 4, "only {} modes visited", modes.len());
    assert!(kept.prepared_modes().count() >= 4);
}

/// The points of a sweep share their modes' eigendecompositions (`Exact::eigen_cache`):
/// orbits found with a shared cache, over three frequencies of the hopping car (the modes'
/// matrices are the same at every frequency), equal those of fresh integrators bit for bit,
/// and the cache holds each matrix once (it does not grow after the first frequency has
/// visited the modes the others visit).
#[test]
fn a_shared_eigendecomposition_cache_changes_no_bit() {
    use jounce::exact::EigenCache;
    use jounce::study::steady::{orbit_from_rest, orbit_from_rest_with};
    let cache = std::sync::Arc::new(EigenCache::new());
    let mut sizes = Vec::new();
    for f in [1.5, 1.5, 1.4] {
        let road = HarmonicRoad {
            amplitude: 0.04,
            freq_hz: f,
        };
        let car = Vehicle::<4>::system(&presets::quarter_car_stops(), road).unwrap();
        let a = orbit_from_rest_with(
            &car,
            1.0 / f,
            Some(&cache),
            jounce::integrators::Method::Exact,
        )
        .unwrap();
        let b = orbit_from_rest(&car, 1.0 / f).unwrap();
        assert_eq!(a.x0, b.x0, "{f} Hz");
        assert_eq!(a.solution.x_final, b.solution.x_final);
        assert_eq!(a.solution.event_times(), b.solution.event_times());
        assert_eq!(a.multipliers, b.multipliers);
        assert_eq!(a.periods, b.periods);
        sizes.push(cache.len());
    }
    assert!(sizes[0] >= 3, "{sizes:?}");
    assert_eq!(
        sizes[0], sizes[1],
        "the same point again adds nothing: {sizes:?}"
    );
    assert!(sizes[2] <= EigenCache::CAPACITY);
}

/// Stiffnesses more than 1e12 apart cannot share one f64 state-space matrix (the softer rate
/// would be held to 2e-4 of itself): refused, naming the stiff element's index and both
/// elements; 1e12 N/m against the 190 kN/m tyre (5e6 apart) is accepted.
#[test]
fn stiffnesses_beyond_f64_are_refused_naming_the_elements() {
    let with_spring = |k: f64| {
        let mut spec = presets::preset("quarter-car-stops").unwrap();
        let spring = spec
            .elements
            .iter_mut()
            .find(|e| e.name == "spring")
            .unwrap();
        spring.stiffness = Some(k);
        Vehicle::<4>::system(
            &spec,
            jounce::model::vehicle::Road::surface(jounce::model::vehicle::Surface::Flat),
        )
    };
    assert!(with_spring(1e12).is_ok());
    let e = with_spring(1e18).unwrap_err().to_string();
    assert!(
        e.contains("elements[0]") && e.contains("`spring`") && e.contains("`tyre`"),
        "{e}"
    );
    assert!(e.contains("5.3e12 times stiffer"), "{e}");
}

/// A model field by the name of its body, element or track is the field at its index path;
/// a name that is no one's, or two things', is refused by name.
#[test]
fn fields_by_name_are_fields_by_index() {
    use jounce::study::sweep::{index_path, set_param};
    let spec = jounce::model::vehicle::presets::preset("half-car").unwrap();
    let at = |name: &str| spec.elements.iter().position(|e| e.name == name).unwrap();
    for (by_name, by_index) in [
        (
            "front_damper.slopes[1]".to_string(),
            format!("elements[{}].slopes[1]", at("front_damper")),
        ),
        (
            "rear_spring.stiffness".to_string(),
            format!("elements[{}].stiffness", at("rear_spring")),
        ),
        ("body.mass".to_string(), "bodies[0].mass".to_string()),
        ("front.x".to_string(), "tracks[0].x".to_string()),
        ("gravity".to_string(), "gravity".to_string()),
        (
            "elements[2].stiffness".to_string(),
            "elements[2].stiffness".to_string(),
        ),
    ] {
        assert_eq!(index_path(&spec, &by_name, "param").unwrap(), by_index);
        let a = set_param(&spec, &by_name, 2.5).unwrap();
        let b = set_param(&spec, &by_index, 2.5).unwrap();
        assert_eq!(a, b, "{by_name}");
        assert_ne!(a, spec, "{by_name} changes the model");
    }
    let e = set_param(&spec, "damper.slopes[0]", 1.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`param` = damper.slopes[0]")
            && e.contains("no body, element or track of this name"),
        "{e}"
    );
    let e = set_param(&spec, "front_damper", 1.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("NAME.FIELD"), "{e}");
    let mut twice = spec.clone();
    twice.elements[0].name = "body".into();
    let e = set_param(&twice, "body.mass", 1.0).unwrap_err().to_string();
    assert!(e.contains("both a body's and an element's"), "{e}");
}

/// The fields of the table under the heading `heading` of the model-file reference (the
/// first cell of each row, without its backticks).
fn documented_fields(doc: &str, heading: &str) -> Vec<String> {
    let start = doc
        .find(&format!("\n{heading}\n"))
        .unwrap_or_else(|| panic!("docs/model-file.md has no heading `{heading}`"));
    let rest = &doc[start + heading.len() + 2..];
    let end = rest.find("\n#").unwrap_or(rest.len());
    rest[..end]
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .map(String::from)
        .collect()
}

/// The keys a value serialises to: the fields of a description with every option given.
fn keys(v: serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort();
    k
}

/// docs/model-file.md is the reference of the model file: every example in it parses and
/// builds a vehicle, and every field the parser takes (of the model, a body, a track, and
/// each element type) is in its tables, and no other.
#[test]
fn the_model_file_reference_holds_every_field_and_its_examples_build() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/model-file.md"))
        .unwrap();
    let mut examples = 0;
    for block in doc.split("```toml\n").skip(1) {
        let text = block.split("```").next().unwrap();
        let spec = parse_model(text, false)
            .unwrap_or_else(|e| panic!("an example does not parse: {e}\n{text}"));
        jounce::model::vehicle::file::check(&spec)
            .unwrap_or_else(|e| panic!("an example is refused: {e}\n{text}"));
        examples += 1;
    }
    assert!(examples >= 9, "{examples} examples");
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    // The model, a body, a track: every field serialised when given.
    let mut full = presets::preset("half-car").unwrap();
    full.description = "d".into();
    full.speed = Some(20.0);
    full.tracks[0].phase = 0.5;
    let mut body = full.bodies[0].clone();
    body.roll_inertia = Some(1.0);
    let value = serde_json::to_value(&full).unwrap();
    assert_eq!(
        sorted(documented_fields(&doc, "## The model")),
        keys(value.clone())
    );
    assert_eq!(
        sorted(documented_fields(&doc, "## Bodies: `[[bodies]]`")),
        keys(serde_json::to_value(&body).unwrap())
    );
    assert_eq!(
        sorted(documented_fields(&doc, "## Tracks: `[[tracks]]`")),
        keys(value["tracks"][0].clone())
    );
    // Every element type, with the fields the parser accepts for it.
    for kind in ElementKind::ALL {
        let mut want: Vec<String> = kind.fields().iter().map(|f| f.to_string()).collect();
        want.extend(["name".to_string(), "type".to_string()]);
        let heading = format!("### `{}`", kind.name());
        assert_eq!(
            sorted(documented_fields(&doc, &heading)),
            sorted(want),
            "{heading}"
        );
    }
    // and each type's fields are all the element's fields, given once somewhere
    let mut any: Vec<String> = ElementKind::ALL
        .iter()
        .flat_map(|k| k.fields().iter().map(|f| f.to_string()))
        .collect();
    any.extend(["name".to_string(), "type".to_string()]);
    any.sort();
    any.dedup();
    let mut e = ElementSpec::new("e", ElementKind::Damper);
    e.top = Some("a".into());
    e.bottom = Some("b".into());
    e.road = Some("r".into());
    e.left = Some("l".into());
    e.right = Some("r".into());
    e.mass = Some(1.0);
    e.stiffness = Some(1.0);
    e.damping = Some(1.0);
    e.slopes = Some(vec![1.0]);
    e.breakpoints = Some(vec![]);
    e.table = Some(TableSpec::Rows(vec![]));
    e.clearance = Some(1.0);
    e.stages = Some(vec![]);
    e.lift_off = Some(true);
    e.force = Some(1.0);
    e.static_force = Some(1.0);
    e.c_on = Some(1.0);
    e.c_off = Some(1.0);
    e.sample_hz = Some(1.0);
    assert_eq!(any, keys(serde_json::to_value(&e).unwrap()));
}

/// A damper given as a table of its points is the damper of the slopes between them:
/// quarter-car-stops with its damper as a table of five points of its own law (the forces
/// worked out by hand from the preset's slopes and breakpoints) meets the preset's events, in
/// the same modes, within 1e-12 s, under a road that drives it across every breakpoint.
#[test]
fn a_damper_table_is_the_damper_of_its_slopes() {
    let spec = presets::preset("quarter-car-stops").unwrap();
    let mut tabled = spec.clone();
    let d = (tabled.elements.iter_mut())
        .find(|e| e.kind == ElementKind::Damper)
        .unwrap();
    assert_eq!(
        d.slopes.as_deref(),
        Some(&[600.0, 1800.0, 4500.0, 1500.0][..])
    );
    assert_eq!(d.breakpoints.as_deref(), Some(&[-0.1, 0.0, 0.15][..]));
    (d.slopes, d.breakpoints) = (None, None);
    d.table = Some(TableSpec::Rows(vec![
        [-0.2, -240.0],
        [-0.1, -180.0],
        [0.0, 0.0],
        [0.15, 675.0],
        [0.3, 900.0],
    ]));
    struct Log;
    impl OnVehicle for Log {
        type Output = Vec<(f64, u32, u32)>;
        fn run<const N: usize, const W: usize>(
            self,
            car: Declared<Vehicle<N>, N>,
        ) -> jounce::Result<Vec<(f64, u32, u32)>> {
            let ivp = car.description().ivp_at_rest(5.0);
            let s = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default())?;
            Ok((s.events.iter())
                .map(|e| (e.t, e.mode_before.0, e.mode_after.0))
                .collect())
        }
    }
    let road = road_for("quarter-car-stops");
    let a = with_vehicle(&spec, road, Log).unwrap();
    let b = with_vehicle(&tabled, road, Log).unwrap();
    assert!(a.len() > 20, "only {} events", a.len());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.1, x.2), (y.1, y.2), "at t = {}", x.0);
        assert!((x.0 - y.0).abs() < 1e-12, "{} vs {}", x.0, y.0);
    }
}

/// A progressive stop is the stack of linear stops it stands for: quarter-car-stops with a
/// two-stage bump stop (250 kN/m from 0.06 m, 600 kN/m from 0.065 m, damped) and a two-stage
/// rebound stop against the same car with each stop as two linear stops (the second adding
/// the difference of stiffness from the second stage's travel): the same switching instants
/// within 1e-12 s, the second stages reached, the states within 1e-10.
#[test]
fn a_progressive_stop_is_its_stack_of_linear_stops() {
    let spec = presets::preset("quarter-car-stops").unwrap();
    let (mut staged, mut stacked) = (spec.clone(), spec.clone());
    for e in &mut staged.elements {
        match e.kind {
            ElementKind::BumpStop => {
                (e.clearance, e.stiffness) = (None, None);
                e.stages = Some(vec![[0.06, 250e3], [0.065, 600e3]]);
                e.damping = Some(300.0);
            }
            ElementKind::ReboundStop => {
                (e.clearance, e.stiffness) = (None, None);
                e.stages = Some(vec![[0.09, 250e3], [0.095, 500e3]]);
            }
            _ => {}
        }
    }
    for e in &mut stacked.elements {
        if e.kind == ElementKind::BumpStop {
            e.damping = Some(300.0);
        }
    }
    let second = |name: &str, kind, clearance, k| {
        let mut s = ElementSpec::new(name, kind)
            .between("body", Some("wheel"))
            .stiffness(k);
        s.clearance = Some(clearance);
        s
    };
    stacked
        .elements
        .push(second("bump_stop2", ElementKind::BumpStop, 0.065, 350e3));
    stacked.elements.push(second(
        "rebound_stop2",
        ElementKind::ReboundStop,
        0.095,
        250e3,
    ));
    let road = HarmonicRoad {
        amplitude: 0.05,
        freq_hz: 1.5,
    };
    let (a, xa) = with_vehicle(&staged, road, Trace(5.0)).unwrap();
    let (b, xb) = with_vehicle(&stacked, road, Trace(5.0)).unwrap();
    for stage in ["bump_stop=engaged2", "rebound_stop=engaged2"] {
        assert!(
            a.iter().any(|(_, l)| l.contains(stage)),
            "{stage} never reached: {a:?}"
        );
    }
    assert_eq!(a.len(), b.len(), "{a:?}\n{b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 - y.0).abs() < 1e-12, "{x:?} vs {y:?}");
    }
    for (p, q) in xa.iter().zip(&xb) {
        for (u, w) in p.iter().zip(q) {
            assert!((u - w).abs() < 1e-10, "{p:?} vs {q:?}");
        }
    }
}

/// A seat on the ground is a single-degree-of-freedom oscillator: its eigenvalues are
/// `-zeta w_n ± i w_n sqrt(1 - zeta^2)` with `w_n = sqrt(k / m)` and `zeta = c / (2 sqrt(k m))`
/// (80 kg, 60 kN/m, 900 N s/m: 4.36 Hz, zeta 0.205), to 1e-12.
#[test]
fn a_seat_on_the_ground_is_the_closed_form_oscillator() {
    let (m, k, c) = (80.0, 60e3, 900.0);
    let mut seat = ElementSpec::new("seat", ElementKind::Seat)
        .stiffness(k)
        .damping(c);
    seat.mass = Some(m);
    let spec = VehicleSpec {
        name: "seat".into(),
        description: String::new(),
        gravity: G,
        speed: None,
        bodies: vec![],
        tracks: vec![],
        elements: vec![seat],
    };
    let road = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    let car = Vehicle::<2>::system(&spec, road).unwrap();
    use jounce::model::Labelled as _;
    assert_eq!(car.state_names()[0], "seat.z");
    let a = car.matrix(VehicleMode(0));
    let ev = a.complex_eigenvalues();
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    for z in ev.iter() {
        let (re, im) = (-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
        assert!((z.re - re).abs() <= 1e-12 * wn, "{z} vs {re}");
        assert!((z.im.abs() - im).abs() <= 1e-12 * wn, "{z} vs {im}");
    }
    // At rest the cushion carries the seat's weight: the seat stays where it is.
    let v = car.description();
    let s = solve(
        &car,
        &mut Exact::new(),
        &v.ivp_at_rest(1.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let x = s.eval(1.0).unwrap();
    assert!(x.iter().all(|q| q.abs() < 1e-12), "{x:?}");
}

/// A run's switching instants and states at 0.05 s steps, for comparing two formulations.
struct Trace(f64);
impl OnVehicle for Trace {
    type Output = (Vec<(f64, String)>, Vec<Vec<f64>>);
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> jounce::Result<Self::Output> {
        let v = car.description();
        let s = solve(
            &car,
            &mut Exact::new(),
            &v.ivp_at_rest(self.0),
            &SolveOptions::default(),
        )?;
        let events = (s.events.iter())
            .map(|e| (e.t, v.mode_label(e.mode_after)))
            .collect();
        let steps = (self.0 / 0.05) as usize;
        let states = (1..steps)
            .map(|k| s.eval(0.05 * k as f64).unwrap().iter().copied().collect())
            .collect();
        Ok((events, states))
    }
}

/// `half-car-seat` is the half car with the seat written out by hand: a body of 80 kg, a
/// spring of 60 kN/m and a linear damper of 900 N s/m between it and the body 0.3 m ahead of
/// the centre of mass: the same switching instants within 1e-12 s and states within 1e-10,
/// the seat's state last.
#[test]
fn the_seat_preset_is_the_half_car_with_a_seated_body() {
    let preset = presets::preset("half-car-seat").unwrap();
    let mut hand = presets::half_car();
    hand.bodies[0].points.insert("seat".into(), [0.3, 0.0]);
    hand.bodies.push(BodySpec {
        name: "seat".into(),
        mass: 80.0,
        pitch_inertia: None,
        roll_inertia: None,
        points: Default::default(),
    });
    hand.elements.push(
        ElementSpec::new("cushion_spring", ElementKind::Spring)
            .between("seat", Some("body.seat"))
            .stiffness(60e3),
    );
    hand.elements.push(
        ElementSpec::new("cushion_damper", ElementKind::Damper)
            .between("seat", Some("body.seat"))
            .damping(900.0),
    );
    let road = HarmonicRoad {
        amplitude: 0.02,
        freq_hz: 1.5,
    };
    let (a, xa) = with_vehicle(&preset, road, Trace(4.0)).unwrap();
    let (b, xb) = with_vehicle(&hand, road, Trace(4.0)).unwrap();
    assert!(a.len() >= 10, "{a:?}");
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 - y.0).abs() < 1e-12, "{x:?} vs {y:?}");
    }
    assert_eq!(xa[0].len(), 10);
    for (p, q) in xa.iter().zip(&xb) {
        for (u, w) in p.iter().zip(q) {
            assert!((u - w).abs() < 1e-10, "{p:?} vs {q:?}");
        }
    }
}

/// The new elements under both integrators: quarter-car-stops with a two-stage bump stop and
/// its damper as a table, run exact and with Dopri5 at rtol 1e-13 for 2.4 s, meets the same
/// events in the same modes within 1e-11 s, the second stage three times among them. (At
/// 2.44 s the damper's velocity grazes its -0.1 m/s breakpoint and turns back 0.04 s later;
/// there Dopri5 at rtol 1e-12 is off by up to 2e-8 s on the preset itself, as on any
/// near-tangent crossing, so the comparison ends before it.)
#[test]
fn stages_and_tables_agree_under_both_integrators() {
    let mut spec = presets::preset("quarter-car-stops").unwrap();
    for e in &mut spec.elements {
        match e.kind {
            ElementKind::BumpStop => {
                (e.clearance, e.stiffness) = (None, None);
                e.stages = Some(vec![[0.06, 250e3], [0.065, 600e3]]);
            }
            ElementKind::Damper => {
                (e.slopes, e.breakpoints) = (None, None);
                e.table = Some(TableSpec::Rows(vec![
                    [-0.2, -240.0],
                    [-0.1, -180.0],
                    [0.0, 0.0],
                    [0.15, 675.0],
                    [0.3, 900.0],
                ]));
            }
            _ => {}
        }
    }
    struct Both;
    impl OnVehicle for Both {
        type Output = (Vec<(f64, u32)>, Vec<(f64, u32)>, bool);
        fn run<const N: usize, const W: usize>(
            self,
            car: Declared<Vehicle<N>, N>,
        ) -> jounce::Result<Self::Output> {
            let v = car.description();
            let ivp = v.ivp_at_rest(2.4);
            let opts = SolveOptions::default();
            let a = solve(&car, &mut Exact::new(), &ivp, &opts)?;
            let mut tight = Dopri5::new().tolerances(1e-13, 1e-15);
            let b = solve(&car, &mut tight, &ivp, &opts)?;
            let log = |s: &Solution<VehicleMode, N>| -> Vec<(f64, u32)> {
                s.events.iter().map(|e| (e.t, e.mode_after.0)).collect()
            };
            let second = (a.events.iter())
                .any(|e| v.mode_label(e.mode_after).contains("bump_stop=engaged2"));
            Ok((log(&a), log(&b), second))
        }
    }
    let road = HarmonicRoad {
        amplitude: 0.05,
        freq_hz: 1.5,
    };
    let (a, b, second) = with_vehicle(&spec, road, Both).unwrap();
    assert!(second, "the second stage was not reached");
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.1, y.1, "at t = {}", x.0);
        assert!((x.0 - y.0).abs() < 1e-11, "{x:?} vs {y:?}");
    }
}
