//! Coulomb friction with exact sticking, each case against a reference built apart from the
//! code under test:
//! - the free decay of a mass on a spring with Coulomb friction: its closed form (each half
//!   cycle lasts pi / w_n and loses 2 F / k of amplitude; the mass stops at the first turning
//!   point inside the static band, and stays);
//! - the forced oscillator's continuous motion (two stops per cycle): Den Hartog's closed form
//!   (1931) of its amplitude, derived again in this file's comments, and his stick–slip
//!   boundary `k r^2 X = F` on either side;
//! - `quarter-car-friction` against a hand-written quarter car: total forces from the issue's
//!   text, sticking handled by its own logic (the pair moving as one mass, the holding force
//!   from the body's balance), every switching surface located by bisection of a classical
//!   RK4 step.

use jounce::analysis::periodic::{PeriodicOptions, periodic_orbit};
use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::vehicle::{
    BodySpec, ElementKind, ElementSpec, HarmonicRoad, TrackSpec, Vehicle, VehicleMode, VehicleSpec,
    presets,
};
use jounce::model::{Declared, HybridSystem, Labelled, State};
use jounce::{Ivp, Solution, SolveOptions, solve};

/// A mass `m` on a spring `k` (to the ground, or to the road when `road`) with Coulomb
/// friction `force` (static `hold`) to the ground; no gravity.
fn oscillator(m: f64, k: f64, force: f64, hold: f64, road: bool) -> VehicleSpec {
    let mut spring = ElementSpec::new("spring", ElementKind::Spring).stiffness(k);
    spring.top = Some("mass".into());
    if road {
        spring.road = Some("road".into());
    }
    let mut friction = ElementSpec::new("friction", ElementKind::Friction);
    friction.top = Some("mass".into());
    friction.force = Some(force);
    friction.static_force = Some(hold);
    VehicleSpec {
        name: "coulomb-oscillator".into(),
        description: String::new(),
        gravity: 0.0,
        speed: None,
        bodies: vec![BodySpec {
            name: "mass".into(),
            mass: m,
            pitch_inertia: None,
            roll_inertia: None,
            points: Default::default(),
        }],
        tracks: if road {
            vec![TrackSpec {
                name: "road".into(),
                x: 0.0,
                phase: 0.0,
            }]
        } else {
            vec![]
        },
        elements: vec![spring, friction],
    }
}

/// Output column `col` of `car`'s run `sol` at `t`.
pub(super) fn output_at<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    sol: &Solution<VehicleMode, N>,
    col: usize,
    t: f64,
) -> f64 {
    let mut out = Vec::new();
    car.outputs(sol.mode_at(t).unwrap(), t, &sol.eval(t).unwrap(), &mut out);
    out[col]
}

/// The run of `ivp` under the exact integrator and under RK45 at rtol 1e-12, by name.
pub(super) fn both<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    ivp: &Ivp<VehicleMode, N>,
) -> Vec<(&'static str, Solution<VehicleMode, N>)> {
    let opts = SolveOptions::default();
    vec![
        ("exact", solve(car, &mut Exact::new(), ivp, &opts).unwrap()),
        (
            "rk45",
            solve(car, &mut Dopri5::new().tolerances(1e-12, 1e-14), ivp, &opts).unwrap(),
        ),
    ]
}

/// Released from rest at `x0`: each half cycle is the undamped oscillator about `-+F/k`, so
/// it lasts `pi / w_n` and ends at the mirror point, `2 F / k` closer to zero; at the first
/// turning point with `k |x| <= F_static` the mass sticks for good.
#[test]
fn a_coulomb_oscillator_decays_by_4f_over_k_a_cycle_and_stops_in_the_static_band() {
    let (m, k, force, hold) = (2.0, 800.0, 3.0, 4.5);
    let x0 = 0.0713;
    let car = Vehicle::<2>::system(
        &oscillator(m, k, force, hold, false),
        HarmonicRoad {
            amplitude: 0.0,
            freq_hz: 1.0,
        },
    )
    .unwrap();
    let v = car.description();
    let wn = (k / m).sqrt();
    let half = std::f64::consts::PI / wn;
    // the closed form: turning points x_j = (-1)^j (x0 - 2 j F / k) while k |x_j| > F_static
    let mut turns: Vec<f64> = vec![x0];
    while k * turns.last().unwrap().abs() > hold {
        let x: f64 = *turns.last().unwrap();
        turns.push(-x.signum() * (x.abs() - 2.0 * force / k));
    }
    let slides = turns.len() - 1;
    assert!(slides >= 8, "{slides} half cycles");
    let t_end = half * (slides as f64 + 3.0);
    let x0v = State::<2>::new(x0, 0.0);
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0: x0v,
        mode: v.mode_at(0.0, &x0v),
    };
    for (name, sol) in both(&car, &ivp) {
        // the exact integrator to rounding; RK45 (rtol 1e-12) to its tolerance over the run
        let tol = if name == "exact" { 1e-12 } else { 1e-11 };
        // every turning point is an event on the friction's rate guard; the last one sticks
        let reversals: Vec<_> = sol.events.iter().collect();
        assert_eq!(reversals.len(), slides, "{name}: {:?}", sol.events.len());
        for (j, e) in reversals.iter().enumerate() {
            let tj = half * (j + 1) as f64;
            assert!(
                (e.t - tj).abs() < 1e-12,
                "{name}: turn {j} at {} vs {tj}",
                e.t
            );
            let xj = turns[j + 1];
            assert!(
                (e.state_before[0] - xj).abs() < tol * x0,
                "{name}: turn {j} at x = {} vs {xj}",
                e.state_before[0]
            );
        }
        let last = v.mode_label(reversals[slides - 1].mode_after);
        assert_eq!(last, "friction=stick", "{name}");
        // and it stays: the final state is the last turning point, at rest
        let xf = sol.x_final;
        assert!((xf[0] - turns[slides]).abs() < tol * x0, "{name}: {xf:?}");
        assert!(xf[1].abs() < 1e-12, "{name}: {xf:?}");
        // in between, the holding force written out is the spring's
        let f = car.description().forces(sol.mode_final, t_end, &xf);
        assert!((f[1] + f[0]).abs() < 1e-9, "{name}: forces {f:?}");
    }
}

/// Den Hartog's amplitude of the continuous motion of `m x'' + k x + F sgn(x') = P sin(w t)`
/// (here `P = k A`, a spring on a road of amplitude `A`). On a half period from a turning
/// point at `-X` (x' > 0) to one at `X`, `x = a cos(w_n t) + b sin(w_n t) + Xp cos(w t + p) - F/k`
/// with `Xp = P / (k (1 - r^2))`; `x'(0) = 0` gives `b = r Xp sin p`, `x'(T/2) = 0` gives
/// `a sin(th) = r Xp sin p (1 + cos th)` (`th = pi / r`), the sum of the two end conditions
/// gives `Xp sin p = (F/k) U`, `U = sin(th) / (r (1 + cos th))`, and their difference
/// `X = -Xp cos p`: `X = sqrt(Xp^2 - (F U / k)^2)`.
pub(super) fn den_hartog(k: f64, p: f64, f: f64, r: f64) -> f64 {
    let th = std::f64::consts::PI / r;
    let u = th.sin() / (r * (1.0 + th.cos()));
    let xp = p / (k * (1.0 - r * r));
    (xp * xp - (f * u / k).powi(2)).sqrt()
}

/// The forced oscillator's periodic orbit (exact integrator, Newton on the period map): its
/// amplitude, and whether it sticks.
fn forced_orbit(m: f64, k: f64, force: f64, amplitude: f64, r: f64) -> (f64, bool, usize) {
    let wn = (k / m).sqrt();
    let freq_hz = r * wn / (2.0 * std::f64::consts::PI);
    let car = Vehicle::<2>::system(
        &oscillator(m, k, force, force, true),
        HarmonicRoad { amplitude, freq_hz },
    )
    .unwrap();
    let v = car.description();
    let x0 = State::<2>::zeros();
    let orbit = periodic_orbit(
        &car,
        1.0 / freq_hz,
        x0,
        v.mode_at(0.0, &x0),
        &PeriodicOptions::default(),
    )
    .unwrap();
    let sol = &orbit.solution;
    // the amplitude: |x| at the turning points (the events on the rate guard), the largest
    let x_max = (sol.events.iter())
        .map(|e| e.state_before[0].abs())
        .fold(0.0, f64::max);
    let sticks = (sol.events.iter()).any(|e| v.mode_label(e.mode_after) == "friction=stick")
        || v.mode_label(sol.mode0) == "friction=stick";
    (x_max, sticks, sol.events.len())
}

#[test]
fn the_forced_coulomb_oscillator_has_den_hartogs_amplitude() {
    let (m, k, a) = (1.5, 600.0, 0.01);
    let p = k * a;
    for (r, ratio) in [(0.6, 0.2), (0.6, 0.45), (0.8, 0.3), (1.6, 0.3)] {
        let f = ratio * p;
        let (x, sticks, events) = forced_orbit(m, k, f, a, r);
        let want = den_hartog(k, p, f, r);
        assert!(!sticks, "r = {r}, F/P = {ratio}: the orbit sticks");
        assert_eq!(events, 2, "r = {r}, F/P = {ratio}: two stops a period");
        assert!(
            (x - want).abs() < 1e-9 * want,
            "r = {r}, F/P = {ratio}: amplitude {x} vs Den Hartog {want}"
        );
    }
}

/// At a turning point of the continuous motion the force that would hold the mass is
/// `k r^2 X` (the spring's `-k X` and the forcing's `k (1 - r^2) X`): below the static force
/// it sticks. At r = 0.6 the boundary `k r^2 X(F) = F` lies at `F/P = 0.5312`.
#[test]
fn den_hartogs_stick_slip_boundary_separates_sticking_orbits() {
    let (m, k, a, r) = (1.5, 600.0, 0.01, 0.6);
    let p = k * a;
    // the boundary from the closed form, by bisection
    let (mut lo, mut hi) = (0.1, 0.9);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if k * r * r * den_hartog(k, p, mid * p, r) > mid * p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!((lo - 0.5312).abs() < 1e-3, "boundary at F/P = {lo}");
    let (_, below, _) = forced_orbit(m, k, 0.97 * lo * p, a, r);
    assert!(!below, "F/P = {}: continuous motion expected", 0.97 * lo);
    let (_, above, _) = forced_orbit(m, k, 1.03 * lo * p, a, r);
    assert!(above, "F/P = {}: sticking expected", 1.03 * lo);
}

// ----- quarter-car-friction by hand -----

/// Body 400 kg, wheel 45 kg, spring 22 kN/m, damper slopes 600 / 1800 / 4500 / 1500 N s/m
/// with breakpoints -0.1, 0, 0.15 m/s, bump stop 250 kN/m beyond 0.06 m of compression,
/// rebound stop 250 kN/m beyond 0.09 m of extension, tyre 190 kN/m that lifts off, and
/// 150 N of friction between body and wheel (static 150 N). State (body z, wheel z, body vz,
/// wheel vz) from static equilibrium; road `zr`.
pub(super) const MS: f64 = 400.0;
pub(super) const MU: f64 = 45.0;
const FRICTION: f64 = 150.0;
pub(super) const GRAV: f64 = jounce::model::vehicle::STANDARD_GRAVITY;

/// The upward force on the body from everything but friction, and the tyre's upward force
/// on the wheel (also the force law of `departure`'s hand-written quarter car).
pub(super) fn hand_forces(zr: f64, x: &[f64; 4]) -> (f64, f64) {
    let v = x[2] - x[3];
    let damper = if v < -0.1 {
        1800.0 * -0.1 + 600.0 * (v + 0.1)
    } else if v < 0.0 {
        1800.0 * v
    } else if v < 0.15 {
        4500.0 * v
    } else {
        4500.0 * 0.15 + 1500.0 * (v - 0.15)
    };
    let (up, tyre) = hand_springs(zr, x);
    (up - damper, tyre)
}

/// [`hand_forces`] without the damper: the upward force on the body of the spring and the
/// stops, and the tyre's on the wheel (the skyhook tests' car, whose damper is switched).
pub(super) fn hand_springs(zr: f64, x: &[f64; 4]) -> (f64, f64) {
    let (ks, kt, kstop) = (22e3, 190e3, 250e3);
    let defl = x[0] - x[1];
    let mut up = ks * (MS * GRAV / ks - defl);
    up += kstop * (-defl - 0.06).max(0.0);
    up -= kstop * (defl - 0.09).max(0.0);
    let tyre = (190e3 * ((MS + MU) * GRAV / kt + zr - x[1])).max(0.0);
    (up, tyre)
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Phase {
    Down,
    Stick,
    Up,
}

/// The index of `quarter-car-friction`'s friction element.
fn strut(v: &Vehicle<4>) -> usize {
    let names = v.element_names();
    names.iter().position(|n| *n == "strut_friction").unwrap()
}

/// The phase of a friction element's regime name.
fn phase_of(regime: &str) -> Phase {
    match regime {
        "stick" => Phase::Stick,
        "slip+" => Phase::Up,
        _ => Phase::Down,
    }
}

/// The friction force on the body, upward, in `phase` (sticking: the force that holds the
/// body to the wheel's acceleration, the pair moving as one mass on the tyre).
fn hand_friction(phase: Phase, zr: f64, x: &[f64; 4]) -> f64 {
    let (up, tyre) = hand_forces(zr, x);
    match phase {
        Phase::Up => -FRICTION,
        Phase::Down => FRICTION,
        Phase::Stick => {
            let a = (tyre - (MS + MU) * GRAV) / (MS + MU);
            MS * a - (up - MS * GRAV)
        }
    }
}

fn hand_flow(phase: Phase, zr: f64, x: &[f64; 4]) -> [f64; 4] {
    let (up, tyre) = hand_forces(zr, x);
    let fr = hand_friction(phase, zr, x);
    let ab = (up + fr - MS * GRAV) / MS;
    if phase == Phase::Stick {
        return [x[2], x[3], ab, ab];
    }
    [x[2], x[3], ab, (tyre - up - fr - MU * GRAV) / MU]
}

/// The switching functions of the hand model in `phase`: the damper's breakpoints, the stops,
/// the tyre's load, and the friction's (its rate sliding, its holding force beyond +-150 N
/// sticking; the damper's zero-velocity breakpoint is the friction's own rate, not watched
/// while sticking).
fn surfaces(phase: Phase, zr: f64, x: &[f64; 4]) -> [f64; 7] {
    let v = x[2] - x[3];
    let defl = x[0] - x[1];
    let kt = 190e3;
    let tyre = (MS + MU) * GRAV / kt + zr - x[1];
    let hold = if phase == Phase::Stick {
        // the holding force's excess over the static force, on the body pulled down (+) or up
        hand_friction(phase, zr, x).abs() - FRICTION
    } else {
        -1.0
    };
    let zero = if phase == Phase::Stick { 1.0 } else { v };
    [
        v + 0.1,
        zero,
        v - 0.15,
        defl + 0.06,
        defl - 0.09,
        tyre,
        hold,
    ]
}

/// One classical RK4 step of `h` of `dx/dt = flow(t, x)` from `(t, x)`.
pub(super) fn rk4_step(
    flow: impl Fn(f64, &[f64; 4]) -> [f64; 4],
    t: f64,
    x: &[f64; 4],
    h: f64,
) -> [f64; 4] {
    let add = |x: &[f64; 4], k: &[f64; 4], s: f64| -> [f64; 4] {
        std::array::from_fn(|i| x[i] + s * k[i])
    };
    let k1 = flow(t, x);
    let k2 = flow(t + 0.5 * h, &add(x, &k1, 0.5 * h));
    let k3 = flow(t + 0.5 * h, &add(x, &k2, 0.5 * h));
    let k4 = flow(t + h, &add(x, &k3, h));
    std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The step length in `(0, h]` at which `crossed` (of a step of that length from the step's
/// start) first holds, by bisection to rounding, given that it holds at `h`.
pub(super) fn first_crossing(h: f64, crossed: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0, h);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if crossed(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// A hand model from rest to `t_end` in steps of 10 µs, starting in phase `start`: the
/// instants at which its phase changes, each with the phase it enters. `step` is an RK4 step
/// of a phase, `surfaces` its switching functions at `(t, x)`; every surface crossing inside
/// a step is located by bisection on the step's length (the step redone from its start), so
/// no kink of the forces lies inside a step, and `next` decides the phase after it from the
/// surfaces before and after and the crossing's `(t, x)`.
pub(super) fn march<P: Copy + PartialEq>(
    t_end: f64,
    start: P,
    step: impl Fn(P, f64, &[f64; 4], f64) -> [f64; 4],
    surfaces: impl Fn(P, f64, &[f64; 4]) -> [f64; 7],
    next: impl Fn(P, &[f64; 7], &[f64; 7], f64, &[f64; 4]) -> P,
) -> Vec<(f64, P)> {
    let h0: f64 = 1e-5;
    let (mut t, mut x, mut phase) = (0.0, [0.0; 4], start);
    let mut log = Vec::new();
    while t < t_end {
        let h = h0.min(t_end - t);
        let s0 = surfaces(phase, t, &x);
        let crossed =
            |b: &[f64; 7]| (0..7).any(|i| s0[i] * b[i] < 0.0 || (s0[i] != 0.0 && b[i] == 0.0));
        let x1 = step(phase, t, &x, h);
        if !crossed(&surfaces(phase, t + h, &x1)) {
            (t, x) = (t + h, x1);
            continue;
        }
        // the earliest crossing: bisect the step length
        let hi = first_crossing(h, |mid| {
            crossed(&surfaces(phase, t + mid, &step(phase, t, &x, mid)))
        });
        let xe = step(phase, t, &x, hi);
        let te = t + hi;
        let se = surfaces(phase, te, &xe);
        let now = next(phase, &s0, &se, te, &xe);
        if now != phase {
            log.push((te, now));
            phase = now;
        }
        (t, x) = (te, xe);
    }
    log
}

/// The hand model from rest to `t_end`: the instants at which the friction's phase changes,
/// each with the phase it enters ([`march`]).
fn hand_reference(road: &dyn Fn(f64) -> f64, t_end: f64) -> Vec<(f64, Phase)> {
    march(
        t_end,
        Phase::Stick,
        |phase, t, x, h| rk4_step(|t, x| hand_flow(phase, road(t), x), t, x, h),
        |phase, t, x| surfaces(phase, road(t), x),
        // the friction's own surfaces decide its next phase; the others only end the step
        |phase, s0, se, te, xe| match phase {
            Phase::Stick if s0[6] < 0.0 && se[6] >= 0.0 => {
                // breaking away: the body slides the way the holding force would pull it
                if hand_friction(Phase::Stick, road(te), xe) > 0.0 {
                    // the friction would have to push the body up: it slides down
                    Phase::Down
                } else {
                    Phase::Up
                }
            }
            Phase::Up | Phase::Down if s0[1] * se[1] < 0.0 || (s0[1] != 0.0 && se[1] == 0.0) => {
                let fh = hand_friction(Phase::Stick, road(te), xe);
                if fh.abs() <= FRICTION {
                    Phase::Stick
                } else if fh > 0.0 {
                    Phase::Down
                } else {
                    Phase::Up
                }
            }
            p => p,
        },
    )
}

#[test]
fn quarter_car_friction_sticks_and_slips_where_a_hand_written_car_does() {
    let (amplitude, freq_hz) = (0.04, 1.5);
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let road = move |t: f64| amplitude * (w * t).sin();
    let t_end = 3.0;
    let reference = hand_reference(&road, t_end);
    let sticks = reference.iter().filter(|(_, p)| *p == Phase::Stick).count();
    assert!(
        sticks >= 4,
        "the reference sticks {sticks} times: {reference:?}"
    );
    let spec = presets::preset("quarter-car-friction").unwrap();
    let car = Vehicle::<4>::system(&spec, HarmonicRoad { amplitude, freq_hz }).unwrap();
    let v = car.description();
    let fe = strut(v);
    // The sticking mode's matrix is defective (the held relative motion, a double zero): the
    // exact integrator takes the augmented exponential for it.
    let rest = v.mode_at_rest();
    assert_eq!(v.sticking(rest), vec![fe]);
    let ms = Exact::new().mode_solution(&car, rest).unwrap();
    assert_eq!(ms.formulation, jounce::exact::Formulation::Augmented);
    let ivp = v.ivp_at_rest(t_end);
    for (name, sol) in both(&car, &ivp) {
        let log: Vec<(f64, Phase)> = (sol.events.iter())
            .filter(|e| v.regime_name(fe, e.mode_before) != v.regime_name(fe, e.mode_after))
            .map(|e| (e.t, phase_of(v.regime_name(fe, e.mode_after))))
            .collect();
        assert_eq!(
            log.iter().map(|l| l.1).collect::<Vec<_>>(),
            reference.iter().map(|l| l.1).collect::<Vec<_>>(),
            "{name}"
        );
        for (a, b) in log.iter().zip(&reference) {
            assert!(
                (a.0 - b.0).abs() < 1e-10,
                "{name}: {:?} at {} vs {}",
                a.1,
                a.0,
                b.0
            );
        }
        // the friction force written out: +-150 N sliding, the holding force sticking
        let names = car.output_names();
        let col = names
            .iter()
            .position(|n| n == "strut_friction.force")
            .unwrap();
        for tq in [0.5, 1.1, 2.3] {
            let x = sol.eval(tq).unwrap();
            let got = output_at(&car, &sol, col, tq);
            let xs = [x[0], x[1], x[2], x[3]];
            let phase = phase_of(v.regime_name(fe, sol.mode_at(tq).unwrap()));
            // the element's force is positive in extension: minus the upward force on the body
            let want = -hand_friction(phase, road(tq), &xs);
            assert!((got - want).abs() < 1e-6, "{name} at {tq}: {got} vs {want}");
        }
    }
}

/// The Floquet multipliers of `quarter-car-friction`'s orbits, with sticking phases (whose
/// flow is the projected one, a multiplier of the relative motion lost there) and without,
/// against central differences of the period map: the saltation matrices at stick entry,
/// breakaway and straight reversals are those of the flow.
#[test]
fn floquet_multipliers_of_sticking_orbits_match_finite_differences() {
    let spec = presets::preset("quarter-car-friction").unwrap();
    for (freq_hz, amplitude) in [(1.5, 0.04), (9.727272727272727, 0.03), (4.0, 0.004)] {
        let (err, orbit, car) = monodromy_against_differences(&spec, freq_hz, amplitude);
        let v = car.description();
        let fe = strut(v);
        let sticks =
            (orbit.solution.events.iter()).any(|e| v.regime_name(fe, e.mode_after) == "stick");
        assert!(
            err < 1e-6,
            "{freq_hz} Hz (sticks: {sticks}): monodromy vs finite differences {err:e}"
        );
    }
}

/// The periodic orbit of the quarter car `spec` under the harmonic road, and the largest
/// difference of its monodromy matrix from central differences of its period map (each
/// perturbed run with the orbit's events), relative to the largest entry.
pub(super) fn monodromy_against_differences(
    spec: &VehicleSpec,
    freq_hz: f64,
    amplitude: f64,
) -> (
    f64,
    jounce::analysis::periodic::PeriodicOrbit<VehicleMode, 4>,
    Declared<Vehicle<4>, 4>,
) {
    let car = Vehicle::<4>::system(spec, HarmonicRoad { amplitude, freq_hz }).unwrap();
    let v = car.description();
    let period = 1.0 / freq_hz;
    let x0 = State::<4>::zeros();
    let orbit = periodic_orbit(
        &car,
        period,
        x0,
        v.mode_at(0.0, &x0),
        &PeriodicOptions::default(),
    )
    .unwrap();
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let p = |x: State<4>| {
        let ivp = Ivp {
            t0: 0.0,
            t_end: period,
            x0: x,
            mode: orbit.mode0,
        };
        let s = solve(&car, &mut Exact::new(), &ivp, &opts).unwrap();
        (s.x_final, s.events.len())
    };
    let mut fd = jounce::nalgebra::SMatrix::<f64, 4, 4>::zeros();
    let n_events = orbit.solution.events.len();
    for k in 0..4 {
        let h = 1e-7 * orbit.x0.amax();
        let (mut a, mut b) = (orbit.x0, orbit.x0);
        a[k] += h;
        b[k] -= h;
        let (pa, na) = p(a);
        let (pb, nb) = p(b);
        assert_eq!(
            (na, nb),
            (n_events, n_events),
            "{freq_hz} Hz: the events changed"
        );
        fd.set_column(k, &((pa - pb) / (2.0 * h)));
    }
    let err = (orbit.monodromy - fd).amax() / fd.amax();
    (err, orbit, car)
}

/// Two friction elements sticking at once (the half car's front and rear struts, coupled
/// through the body's heave and pitch): the sticking flow keeps both relative rates constant
/// (`c_a . x' = 0` for each), and the holding forces the breakaway guards are built from (the
/// free flow, projected) equal those written out (from the other elements' forces, solved
/// apart), at states away from any orbit.
#[test]
fn two_elements_sticking_together_hold_both_rates_and_agree_on_their_forces() {
    use jounce::model::PiecewiseLinear;
    let mut spec = presets::preset("half-car").unwrap();
    for (corner, f) in [("front", 120.0), ("rear", 90.0)] {
        let mut e = ElementSpec::new(&format!("{corner}_friction"), ElementKind::Friction)
            .between(&format!("body.{corner}"), Some(&format!("{corner}_wheel")));
        e.force = Some(f);
        e.static_force = Some(1.5 * f);
        spec.elements.push(e);
    }
    let car = Vehicle::<8>::system(
        &spec,
        HarmonicRoad {
            amplitude: 0.02,
            freq_hz: 2.0,
        },
    )
    .unwrap();
    let v = car.description();
    let names = v.element_names();
    let idx = |n: &str| names.iter().position(|x| *x == n).unwrap();
    let (ff, fr) = (idx("front_friction"), idx("rear_friction"));
    // every element at rest in its regime there, both frictions sticking
    let mode = v.mode_at_rest();
    assert_eq!(v.sticking(mode), vec![ff, fr]);
    let rate_row = |e: usize| {
        let (t, x0) = (0.0, State::<8>::zeros());
        // the rate's row: the deflection rate's change per unit of each velocity state
        let base = v.deflections(t, &x0)[e].1;
        (0..8)
            .map(|k| {
                let mut x = x0;
                x[k] = 1.0;
                v.deflections(t, &x)[e].1 - base
            })
            .collect::<Vec<f64>>()
    };
    let (cf, cr) = (rate_row(ff), rate_row(fr));
    let first = car.guard_id("front_friction#breakaway+").unwrap();
    let second = car.guard_id("rear_friction#breakaway+").unwrap();
    let mut seed = 7u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..20 {
        let t = 0.5 * (next() + 1.0);
        let mut x = State::<8>::zeros();
        for k in 0..4 {
            x[k] = 0.01 * next();
        }
        // the sticking elements' own rates at zero, the bodies moving
        for k in 4..8 {
            x[k] = 0.1 * next();
        }
        let dx = car.flow(mode, t, &x);
        let scale = dx.amax();
        for (name, c) in [("front", &cf), ("rear", &cr)] {
            let along: f64 = (0..8).map(|k| c[k] * dx[k]).sum();
            assert!(
                along.abs() < 1e-12 * scale,
                "{name}: rate changes by {along}"
            );
        }
        let forces = v.forces(mode, t, &x);
        let g1 = car.linear_guard(mode, first).eval(t, &x) + 180.0;
        let g2 = car.linear_guard(mode, second).eval(t, &x) + 135.0;
        for (name, a, b) in [("front", forces[ff], g1), ("rear", forces[fr], g2)] {
            assert!(
                (a - b).abs() < 1e-9 * a.abs().max(1.0),
                "{name}: written {a} vs guard {b}"
            );
        }
    }
    // A run in which both stick together, and slip, under both integrators: one switch
    // sequence, the instants within 1e-10 s.
    // (a smaller road at 3 Hz: 18 switches into both sticking, 19 into neither, in 3 s)
    let car = Vehicle::<8>::system(
        &spec,
        HarmonicRoad {
            amplitude: 0.002,
            freq_hz: 3.0,
        },
    )
    .unwrap();
    let ivp = car.description().ivp_at_rest(3.0);
    let runs = both(&car, &ivp);
    let log = |s: &Solution<VehicleMode, 8>| -> Vec<(f64, u32)> {
        s.events.iter().map(|e| (e.t, e.mode_after.0)).collect()
    };
    let (a, b) = (log(&runs[0].1), log(&runs[1].1));
    let together = (runs[0].1.events.iter()).any(|e| v.sticking(e.mode_after).len() == 2);
    let slips = (runs[0].1.events.iter()).any(|e| v.sticking(e.mode_after).is_empty());
    assert!(
        together && slips,
        "both stuck: {together}, both slipping: {slips}"
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.1, y.1, "at t = {}", x.0);
        assert!((x.0 - y.0).abs() < 1e-10, "{x:?} vs {y:?}");
    }
}

/// An orbit on which the friction never breaks away: body and wheel move as one 445 kg mass on
/// the tyre, and the held deflection is an orbit of its own wherever it is (a Jordan pair of
/// multipliers at 1, left out of the stability verdict). The radius reported is the locked
/// oscillator's, `exp(-zeta w_n T)` in closed form.
#[test]
fn an_orbit_that_never_breaks_away_is_judged_by_the_locked_car() {
    let mut spec = presets::preset("quarter-car-friction").unwrap();
    let (kt, ct) = (190e3, 400.0);
    for e in &mut spec.elements {
        if e.kind == ElementKind::Tyre {
            e.damping = Some(ct);
        }
    }
    let road = HarmonicRoad {
        amplitude: 0.0005,
        freq_hz: 1.0,
    };
    let r = jounce::study::steady::steady(&spec, road, jounce::integrators::Method::Exact).unwrap();
    assert!(
        r.period_modes
            .iter()
            .all(|m| m.contains("strut_friction=stick")),
        "the friction breaks away"
    );
    let m = MS + MU;
    let wn = (kt / m).sqrt();
    let zeta = ct / (2.0 * (kt * m).sqrt());
    let want = (-zeta * wn / road.freq_hz).exp();
    assert!(
        (r.spectral_radius - want).abs() < 1e-9 * want,
        "radius {} vs the locked car's {want}",
        r.spectral_radius
    );
    // the held pair is there, at 1, in the multipliers written out
    let near_one = (r.multipliers.iter())
        .filter(|(re, im)| (re - 1.0).hypot(*im) < 1e-5)
        .count();
    assert_eq!(near_one, 2, "{:?}", r.multipliers);
}
