//! Leaving a switching surface after rest. A car at rest on a flat road has every damper on its
//! `v = 0` breakpoint with all derivatives zero; when the road starts to move (a bump met after
//! some metres of level road) the damper's velocity leaves zero with vanishing first
//! derivatives, and the regime it enters must be decided there, as it is at the start of a run.
//!
//! References, none built from the output under test:
//! - time-shift invariance: the same shape met at once and met after `d` metres at rest gives
//!   the same response, shifted by `d / speed`, on every preset, every shape (bump, pothole,
//!   ramp, step, a sampled profile) and both integrators, to 1e-9 of the response's size;
//! - the first strokes of `quarter-car-stops` over a bump met after 5 m at rest, against a
//!   hand-written quarter car whose forces (four-slope damper, stops, lift-off tyre) are
//!   evaluated from the state, integrated by classical RK4 at a fixed step of 2 us.

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::Declared;
use jounce::model::profile::Profile;
use jounce::model::vehicle::{
    OnVehicle, Road, Surface, Vehicle, VehicleMode, VehicleSpec, presets, with_vehicle,
};
use jounce::solution::EventKind;
use jounce::{Ivp, Solution, SolveOptions, solve};

const SPEED: f64 = 15.0;
/// The level road driven before the shape in the shifted runs \[m\].
const LEAD: f64 = 3.0;
/// Simulated time after the shape is met \[s\].
const AFTER: f64 = 1.2;

/// The shapes, met at road distance `x0`.
fn shape(name: &str, x0: f64) -> Profile {
    match name {
        "bump" => Profile::bump(x0, 0.5, 0.08).unwrap(),
        "pothole" => Profile::pothole(x0, 0.4, 0.06).unwrap(),
        "ramp" => Profile::ramp(x0, 1.0, 0.05).unwrap(),
        "step" => Profile::step(x0, 0.03).unwrap(),
        "profile" => {
            let x: Vec<f64> = [0.0, 0.2, 0.5, 0.9, 1.4, 2.0]
                .iter()
                .map(|d| d + x0)
                .collect();
            Profile::linear(&x, &[0.0, 0.012, -0.006, 0.02, 0.004, 0.0]).unwrap()
        }
        _ => unreachable!(),
    }
}

const SHAPES: [&str; 5] = ["bump", "pothole", "ramp", "step", "profile"];

fn spec_of(name: &str) -> VehicleSpec {
    let mut spec = presets::preset(name).unwrap();
    spec.speed = Some(SPEED);
    spec
}

fn run<const N: usize>(
    car: &Declared<Vehicle<N>, N>,
    t_end: f64,
    rk45: bool,
) -> Solution<VehicleMode, N> {
    let ivp: Ivp<VehicleMode, N> = car.description().ivp_at_rest(t_end);
    let opts = SolveOptions::default();
    if rk45 {
        solve(
            car,
            &mut Dopri5::new().tolerances(1e-12, 1e-14),
            &ivp,
            &opts,
        )
        .unwrap()
    } else {
        solve(car, &mut Exact::new(), &ivp, &opts).unwrap()
    }
}

/// The response met at once (`a`) against the one met after `t_d` seconds at rest (`b`):
/// states on a grid, the event sequence (but for the departures logged at `t_d` in `b`, which
/// `a` decides at its start), and the mode.
fn compare_shifted<const N: usize>(
    what: &str,
    a: &Solution<VehicleMode, N>,
    b: &Solution<VehicleMode, N>,
    t_d: f64,
) {
    // Before the shape is met, nothing moves.
    for k in 0..20 {
        let t = t_d * k as f64 / 20.0;
        assert_eq!(
            b.eval(t).unwrap().amax(),
            0.0,
            "{what}: moved at rest, t = {t}"
        );
    }
    let scale = (0..=600)
        .map(|k| a.eval(AFTER * k as f64 / 600.0).unwrap().amax())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for k in 0..=600 {
        let t = AFTER * k as f64 / 600.0;
        let d = (a.eval(t).unwrap() - b.eval(t + t_d).unwrap()).amax();
        worst = worst.max(d / scale);
    }
    assert!(
        worst < 1e-9,
        "{what}: the shifted response differs by {worst:e} of its size"
    );
    let at_departure = |e: &&jounce::Event<VehicleMode, N>| (e.t - t_d).abs() <= 1e-12;
    let departures: Vec<_> = b.events.iter().filter(at_departure).collect();
    let rest: Vec<_> = b.events.iter().filter(|e| !at_departure(e)).collect();
    let mode_after_departure = departures.last().map_or(b.mode0, |e| e.mode_after);
    assert_eq!(
        mode_after_departure, a.mode0,
        "{what}: the regime entered on leaving rest differs from the start rule's"
    );
    for e in &departures {
        assert_eq!(e.kind, EventKind::Switch, "{what}: departure at {}", e.t);
    }
    // Per guard, its crossings in order: a symmetric car's left and right guards cross within
    // rounding of each other, logged as one group in one run and as two events in another.
    let crossings = |events: &[&jounce::Event<VehicleMode, N>], g: usize, shift: f64| {
        events
            .iter()
            .filter(|e| e.guards.contains(&g))
            .map(|e| e.t - shift)
            .collect::<Vec<f64>>()
    };
    let all_a: Vec<_> = a.events.iter().collect();
    let guards = a
        .events
        .iter()
        .chain(&b.events)
        .flat_map(|e| e.guards.iter().copied())
        .max()
        .map_or(0, |g| g + 1);
    for g in 0..guards {
        let (x, y) = (crossings(&all_a, g, 0.0), crossings(&rest, g, t_d));
        assert_eq!(
            x.len(),
            y.len(),
            "{what}: guard {g} crosses {} times met at once, {} times met after rest",
            x.len(),
            y.len()
        );
        for (p, q) in x.iter().zip(&y) {
            assert!(
                (p - q).abs() < 1e-9,
                "{what}: guard {g} at {p} vs {q} shifted"
            );
        }
    }
    assert_eq!(a.mode_final, b.mode_final, "{what}: the final modes differ");
}

fn shifted_case(preset: &str, shape_name: &str, rk45: bool) -> jounce::Result<()> {
    let spec = spec_of(preset);
    let t_d = LEAD / SPEED;
    let what = format!(
        "{preset}, {shape_name}, {}",
        if rk45 { "rk45" } else { "exact" }
    );
    let once = Road::surface(Surface::Profile(shape(shape_name, 0.0)));
    let later = Road::surface(Surface::Profile(shape(shape_name, LEAD)));
    let job = Shifted {
        spec: &spec,
        later,
        t_d,
        rk45,
        what,
    };
    with_vehicle(&spec, once, job)
}

/// A run on the road met at once (the job's vehicle) beside the run on the same road met
/// `t_d` later.
struct Shifted<'a> {
    spec: &'a VehicleSpec,
    later: Road,
    t_d: f64,
    rk45: bool,
    what: String,
}

impl OnVehicle for Shifted<'_> {
    type Output = ();
    fn run<const N: usize, const W: usize>(
        self,
        car_a: Declared<Vehicle<N>, N>,
    ) -> jounce::Result<()> {
        let car_b = Vehicle::<N>::system(self.spec, self.later)?;
        let a = run(&car_a, AFTER, self.rk45);
        let b = run(&car_b, AFTER + self.t_d, self.rk45);
        compare_shifted(&self.what, &a, &b, self.t_d);
        Ok(())
    }
}

#[test]
fn a_shape_met_after_rest_gives_the_response_met_at_once() {
    for preset in [
        "quarter-car-stops",
        "half-car",
        "full-car",
        "paper",
        "quarter-car-friction",
        "quarter-car-skyhook",
    ] {
        for shape_name in SHAPES {
            for rk45 in [false, true] {
                shifted_case(preset, shape_name, rk45).unwrap();
            }
        }
    }
}

/// `quarter-car-stops` by hand, forces from the state (no modes; the force law is
/// [`hand_forces`](super::friction::hand_forces), the car of the friction tests without its
/// friction). State (body z, wheel z, body vz, wheel vz) from static equilibrium; road `zr(t)`.
fn hand_flow(zr: f64, x: [f64; 4]) -> [f64; 4] {
    const G: f64 = jounce::model::vehicle::STANDARD_GRAVITY;
    let (ms, mu) = (400.0, 45.0);
    let (up_on_body, tyre) = super::friction::hand_forces(zr, &x);
    [
        x[2],
        x[3],
        (up_on_body - ms * G) / ms,
        (tyre - up_on_body - mu * G) / mu,
    ]
}

/// [`hand_flow`] from rest over `road` (in time) to `t_end` by classical RK4 at 2 us:
/// `each(k, t, x)` after step `k` (from 1), at its end `t`.
fn hand_reference(road: &Profile, t_end: f64, mut each: impl FnMut(usize, f64, &[f64; 4])) {
    let h = 2e-6;
    let steps = (t_end / h).round() as usize;
    let mut x = [0.0; 4];
    let f = |t: f64, x: [f64; 4]| hand_flow(road.value(t), x);
    let add = |x: [f64; 4], k: [f64; 4], s: f64| std::array::from_fn(|i| x[i] + s * k[i]);
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = f(t, x);
        let k2 = f(t + 0.5 * h, add(x, k1, 0.5 * h));
        let k3 = f(t + 0.5 * h, add(x, k2, 0.5 * h));
        let k4 = f(t + h, add(x, k3, h));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        each(k + 1, (k + 1) as f64 * h, &x);
    }
}

#[test]
fn the_first_stroke_after_rest_matches_a_state_law_reference() {
    let lead = 5.0;
    let road = shape("bump", lead);
    let time_road = road.to_time(SPEED, 0.0).unwrap();
    let spec = spec_of("quarter-car-stops");
    let car = Vehicle::<4>::system(&spec, Road::surface(Surface::Profile(road))).unwrap();
    let t_end = lead / SPEED + 0.6;
    // The reference: RK4 at 2 us; its forces are continuous in the state (kinks only), so its
    // error stays near 1e-10 m here (halving the step changes it by less than that).
    let mut reference = vec![(0.0, [0.0; 4])];
    hand_reference(&time_road, t_end, |k, t, x| {
        if k % 500 == 0 {
            reference.push((t, *x));
        }
    });
    let travel_peak = reference
        .iter()
        .map(|(_, x)| (x[0] - x[1]).abs())
        .fold(0.0, f64::max);
    // The stroke reaches the bump stop (0.06 m): the damper's compression regimes matter.
    assert!(travel_peak > 0.06, "reference travel peak {travel_peak}");
    for rk45 in [false, true] {
        let sol = run(&car, t_end, rk45);
        let mut worst: f64 = 0.0;
        for (t, xr) in &reference {
            let xs = sol.eval(*t).unwrap();
            for i in 0..4 {
                worst = worst.max((xs[i] - xr[i]).abs() / if i < 2 { 0.1 } else { 1.0 });
            }
        }
        assert!(
            worst < 1e-7,
            "{}: differs from the state-law reference by {worst:e} (of 0.1 m, 1 m/s)",
            if rk45 { "rk45" } else { "exact" }
        );
    }
}

/// A left–right symmetric car on one surface stays symmetric: its left and right dampers cross
/// within rounding of each other, and each pair is handled together (before, one of a pair
/// whose roots lay a few 1e-15 s apart was located and the other, already on its post side at
/// the located state, never seen again: the rear right damper of the pothole ride ran the rest
/// of the run in compression).
#[test]
fn a_symmetric_car_stays_symmetric() {
    let spec = spec_of("full-car");
    for shape_name in SHAPES {
        for rk45 in [false, true] {
            let road = Road::surface(Surface::Profile(shape(shape_name, 0.0)));
            let car = Vehicle::<14>::system(&spec, road).unwrap();
            let sol = run(&car, AFTER, rk45);
            let what = format!("{shape_name}, {}", if rk45 { "rk45" } else { "exact" });
            for corner in ["front", "rear"] {
                let id = |side: &str| car.guard_id(&format!("{corner}_{side}_damper")).unwrap();
                let times = |g: usize| {
                    sol.events
                        .iter()
                        .filter(|e| e.guards.contains(&g))
                        .map(|e| e.t)
                        .collect::<Vec<f64>>()
                };
                let (l, r) = (times(id("left")), times(id("right")));
                assert_eq!(l.len(), r.len(), "{what}: {corner} left {l:?} right {r:?}");
                for (a, b) in l.iter().zip(&r) {
                    assert!((a - b).abs() < 1e-9, "{what}: {corner} at {a} vs {b}");
                }
            }
            let v = car.description();
            let pair = |a: &str, b: &str| (v.state_index(a).unwrap(), v.state_index(b).unwrap());
            let (fl, fr) = pair("front_left_wheel.z", "front_right_wheel.z");
            let (rl, rr) = pair("rear_left_wheel.z", "rear_right_wheel.z");
            for k in 0..=600 {
                let x = sol.eval(AFTER * k as f64 / 600.0).unwrap();
                let scale = x.amax().max(1e-3);
                assert!(
                    (x[fl] - x[fr]).abs() < 1e-9 * scale && (x[rl] - x[rr]).abs() < 1e-9 * scale,
                    "{what}: left and right wheels part at step {k}"
                );
            }
        }
    }
}

/// The ride's peaks are the continuous solution's extrema, not the grid's: over a bump met
/// after 5 m at rest, `spring.travel.peak` and `tyre.dynamic_load.peak` of `quarter-car-stops`
/// against the state-law reference (RK4 at 2 us, each extremum refined by the parabola
/// through its three samples), for both integrators; the grid values (`*.peak_grid`, a 1 ms
/// grid) fall short of it by far more than the tolerance.
#[test]
fn ride_peaks_are_the_continuous_extrema() {
    use jounce::study::ModelSource;
    use jounce::study::ride::{RideRequest, prepare};
    const G: f64 = jounce::model::vehicle::STANDARD_GRAVITY;
    let (lead, after) = (5.0, 0.6);
    let road = shape("bump", lead);
    let time_road = road.to_time(SPEED, 0.0).unwrap();
    let t_end = lead / SPEED + after;
    let (kt, weight) = (190e3, (400.0 + 45.0) * G);
    let travel = |x: &[f64; 4]| x[0] - x[1];
    let load = |t: f64, x: &[f64; 4]| {
        let f = kt * (weight / kt + time_road.value(t) - x[1]);
        f.max(0.0) - weight
    };
    // (the last three samples of each signal, its peak)
    let mut hist: [[f64; 3]; 2] = [[0.0; 3]; 2];
    let mut peak = [0.0f64; 2];
    let refine = |s: &[f64; 3]| {
        let (a, b, c) = (s[0].abs(), s[1].abs(), s[2].abs());
        if b >= a && b >= c && a + c - 2.0 * b != 0.0 {
            b - (c - a) * (c - a) / (8.0 * (a + c - 2.0 * b))
        } else {
            b
        }
    };
    hand_reference(&time_road, t_end, |_, t, x| {
        for (j, v) in [travel(x), load(t, x)].into_iter().enumerate() {
            hist[j] = [hist[j][1], hist[j][2], v];
            peak[j] = peak[j].max(refine(&hist[j])).max(v.abs());
        }
    });
    assert!(
        peak[0] > 0.06,
        "the stroke reaches the bump stop: {}",
        peak[0]
    );
    let model = ModelSource::preset("quarter-car-stops").unwrap();
    for method in ["exact", "rk45"] {
        let req = RideRequest {
            road: format!("bump:0.08:0.5:{lead}"),
            speed: SPEED,
            length: SPEED * t_end,
            method: if method == "exact" {
                jounce::integrators::Method::Exact
            } else {
                jounce::integrators::Method::Rk45 {
                    rtol: 1e-12,
                    atol: 1e-14,
                }
            },
            ..RideRequest::default()
        };
        let report = prepare(&model, &req).unwrap().run(None).unwrap();
        let m = |name: &str| {
            report
                .metrics
                .iter()
                .find(|m| m.name == name)
                .unwrap_or_else(|| panic!("no metric {name}"))
                .value
        };
        // The reference's own error is near 1e-10 m (halving its step changes it by less).
        for (j, name, tol) in [
            (0, "spring.travel", 1e-9),
            (1, "tyre.dynamic_load", kt * 1e-9),
        ] {
            let (cont, grid) = (m(&format!("{name}.peak")), m(&format!("{name}.peak_grid")));
            println!(
                "{method} {name}: continuous {cont}, grid {grid}, reference {}",
                peak[j]
            );
            assert!(
                (cont - peak[j]).abs() < tol,
                "{method} {name}.peak {cont} vs reference {}",
                peak[j]
            );
            assert!(
                grid < peak[j] - 100.0 * tol,
                "{method} {name}: the grid peak {grid}"
            );
        }
    }
}
