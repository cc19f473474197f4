//! Event location and the hybrid driver, against closed forms.

use jounce::events::{EventOptions, Terminal, ZenoGuard};
use jounce::exact::Exact;
use jounce::integrators::{Dopri5, Rk4};
use jounce::model::testbed::{AsymmetricOscillator, BouncingBall, VelocitySign};
use jounce::model::{Direction, EventAction, HybridSystem, QuarterCarParams, State};
use jounce::paper::QuarterCar;
use jounce::{Ivp, SolveOptions, StopReason, solve};

fn oscillator() -> AsymmetricOscillator {
    AsymmetricOscillator {
        omega0: 2.0 * std::f64::consts::PI,
        zeta_neg: 0.05,
        zeta_pos: 0.3,
    }
}

fn osc_ivp(t_end: f64) -> Ivp<VelocitySign, 2> {
    Ivp {
        t0: 0.0,
        t_end,
        x0: State::<2>::new(1.0, 0.0),
        mode: VelocitySign::Positive, // deliberately wrong: the start rule must fix it
    }
}

/// Max |switch time error| and |switch position error| of a run against the closed form.
fn oscillator_errors(sol: &jounce::Solution<VelocitySign, 2>) -> (f64, f64) {
    let osc = oscillator();
    // The closed form's own switches up to the run's end time: a missing trailing switch fails.
    let reference = osc.switches_until(1.0, sol.t_final);
    assert!(!reference.is_empty());
    assert_eq!(sol.events.len(), reference.len());
    let mut et: f64 = 0.0;
    let mut ex: f64 = 0.0;
    for (e, (t, x)) in sol.events.iter().zip(&reference) {
        et = et.max((e.t - t).abs());
        ex = ex.max((e.state_before[0] - x).abs());
    }
    (et, ex)
}

#[test]
fn asymmetric_oscillator_switches_match_closed_form() {
    let osc = oscillator();
    let ivp = osc_ivp(5.0);
    // Released at rest at x = 1 the velocity goes negative: the start rule picks Negative
    // although Positive was proposed.
    assert_eq!(
        osc.resolve_start_mode(ivp.mode, 0.0, &ivp.x0),
        VelocitySign::Negative
    );
    let mut previous = f64::INFINITY;
    // The event-time error of a 5th-order method with a 4th-order interpolant follows the
    // tolerance: we require it below 20 x tol at every tolerance (state is O(1)), and that
    // tightening the tolerance by 1e3 tightens the error by at least 1e2.
    for tol in [1e-6, 1e-9, 1e-12] {
        let sol = solve(
            &osc,
            &mut Dopri5::new().tolerances(tol, tol),
            &ivp,
            &SolveOptions::default(),
        )
        .unwrap();
        assert_eq!(
            sol.events.len(),
            9,
            "10 half cycles in 5 s, minus the start"
        );
        let (et, ex) = oscillator_errors(&sol);
        println!("dopri5 tol {tol:e}: max switch-time error {et:e} s, position error {ex:e}");
        assert!(et < 20.0 * tol, "time error {et:e} at tol {tol:e}");
        assert!(ex < 20.0 * tol, "position error {ex:e} at tol {tol:e}");
        assert!(et < previous / 100.0 || et < 1e-13);
        previous = et;
    }
    // The exact integrator: only the root finder's and f64's error remains.
    let sol = solve(&osc, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    let (et, ex) = oscillator_errors(&sol);
    println!("exact: max switch-time error {et:e} s, position error {ex:e}");
    assert!(et < 1e-14 && ex < 1e-14, "{et:e} {ex:e}");
    // Dense output between events against the closed form.
    for k in 0..50 {
        let t = 0.1 * k as f64;
        let x = sol.eval(t).unwrap();
        let r = osc.state_at(1.0, t);
        assert!((x - r).amax() < 1e-13, "t = {t}: {x:?} vs {r:?}");
    }
}

#[test]
fn bouncing_ball_impacts_and_zeno() {
    let ball = BouncingBall { g: 9.81, e: 0.5 };
    let h0 = 1.0;
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<2>::new(h0, 0.0),
        mode: (),
    };
    let t_acc = ball.accumulation_time(h0);
    for integrator in ["dopri5", "exact"] {
        let sol = match integrator {
            "dopri5" => solve(
                &ball,
                &mut Dopri5::new().tolerances(1e-10, 1e-12),
                &ivp,
                &SolveOptions::default(),
            ),
            _ => solve(
                &ball,
                &mut Exact::new().scan_step(jounce::exact::ScanStep::Fixed(0.05)),
                &ivp,
                &SolveOptions::default(),
            ),
        }
        .unwrap();
        // 25 closed-form impacts have flights longer than 1e-7 s: every run must log them.
        assert!(
            sol.events.len() >= 25,
            "{integrator}: {} impacts",
            sol.events.len()
        );
        let reference = ball.impact_times(h0, 25);
        // The flight is a parabola: Dopri5 integrates it exactly, so impact times carry only
        // the root finder's and the accumulated rounding error. Compare the first 15, whose
        // flights are still long compared with the rounding of t.
        let err = sol
            .events
            .iter()
            .zip(&reference)
            .take(15)
            .map(|(e, r)| (e.t - r).abs())
            .fold(0.0, f64::max);
        println!(
            "{integrator}: {} impacts, max impact-time error {err:e} s",
            sol.events.len()
        );
        assert!(err < 1e-12, "{integrator}: {err:e}");
        // The run ends by the Zeno guard close to the closed-form accumulation time.
        match sol.stop {
            StopReason::Zeno {
                t,
                accumulation,
                events,
            } => {
                println!(
                    "{integrator}: Zeno at t = {t} after {events} shrinking intervals, estimated accumulation {accumulation}, closed form {t_acc}"
                );
                assert!(events > ZenoGuard::default().min_shrinking);
                // The last interval is below the resolution (1e-9 s), so the stop is within
                // about that of the limit point ...
                assert!(
                    t <= t_acc + 1e-12 && t_acc - t < 1e-8,
                    "stopped at {t}, accumulation at {t_acc}"
                );
                // ... and the geometric-series estimate carries the impact times' accumulated
                // error (1e-12, as above) plus the rounding of two intervals of ~1e-9 s.
                assert!(
                    (accumulation - t_acc).abs() < 1e-11,
                    "estimated {accumulation}, closed form {t_acc}"
                );
            }
            other => panic!("{integrator}: expected a Zeno stop, got {other:?}"),
        }
    }
}

/// `x' = cos t` (so `x = sin t`), one mode; guard `x - level`, direction configurable,
/// optionally with its analytic rate.
struct Sine {
    level: f64,
    dir: Direction,
    with_rate: bool,
}

impl HybridSystem<1> for Sine {
    type Mode = ();
    fn flow(&self, _m: (), t: f64, _x: &State<1>) -> State<1> {
        State::<1>::new(t.cos())
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(self.dir)
    }
    fn guard(&self, _m: (), _g: usize, _t: f64, x: &State<1>) -> f64 {
        x[0] - self.level
    }
    fn guard_rate(&self, _m: (), _g: usize, _t: f64, _x: &State<1>, dx: &State<1>) -> Option<f64> {
        self.with_rate.then_some(dx[0])
    }
}

fn sine_ivp(t_end: f64) -> Ivp<(), 1> {
    Ivp {
        t0: 0.0,
        t_end,
        x0: State::<1>::new(0.0),
        mode: (),
    }
}

#[test]
fn two_crossings_in_one_step() {
    // RK4 with h = 1 puts both crossings of sin t = 0.99 (at 1.429 and 1.713) inside [1, 2].
    let level: f64 = 0.99;
    let first = level.asin();
    let run = |with_rate: bool, samples: usize| {
        let sys = Sine {
            level,
            dir: Direction::Rising,
            with_rate,
        };
        let opts = SolveOptions {
            events: EventOptions {
                interior_samples: Some(samples),
                ..Default::default()
            },
            ..Default::default()
        };
        solve(&sys, &mut Rk4::new(1.0), &sine_ivp(3.0), &opts).unwrap()
    };
    // Documented limitation: without samples and without a guard rate the pair is missed.
    assert!(run(false, 0).events.is_empty());
    // Interior sampling catches it ...
    let sol = run(false, 3);
    assert_eq!(sol.events.len(), 1);
    // ... located on RK4's Hermite interpolant. Its position error at h = 1 is about
    // h^4 max|x''''| / 384 = 2.6e-3, and the guard's slope there is only cos(1.43) = 0.14, so
    // the crossing time is off by up to 2.6e-3 / 0.14 = 0.019.
    assert!(
        (sol.events[0].t - first).abs() < 0.03,
        "{}",
        sol.events[0].t
    );
    // The turning point of the guard (from its rate) catches it with no extra samples.
    let sol = run(true, 0);
    assert_eq!(sol.events.len(), 1);
    assert!((sol.events[0].t - first).abs() < 0.03);
    // With an accurate integrator the location is accurate too.
    let sys = Sine {
        level,
        dir: Direction::Rising,
        with_rate: true,
    };
    let sol = solve(
        &sys,
        &mut Dopri5::new().tolerances(1e-12, 1e-12),
        &sine_ivp(3.0),
        &SolveOptions::default(),
    )
    .unwrap();
    assert_eq!(sol.events.len(), 1);
    assert!((sol.events[0].t - first).abs() < 1e-10);
}

#[test]
fn direction_filters() {
    let pi = std::f64::consts::PI;
    let times = |dir| {
        let sys = Sine {
            level: 0.0,
            dir,
            with_rate: true,
        };
        // Start a little after 0 so the start is off the surface.
        let ivp = Ivp {
            t0: 0.1,
            t_end: 20.0,
            x0: State::<1>::new(0.1f64.sin()),
            mode: (),
        };
        solve(
            &sys,
            &mut Dopri5::new().tolerances(1e-12, 1e-12),
            &ivp,
            &SolveOptions::default(),
        )
        .unwrap()
        .event_times()
    };
    let close = |got: Vec<f64>, want: Vec<f64>| {
        assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-9, "{g} vs {w}");
        }
    };
    close(times(Direction::Rising), vec![2.0 * pi, 4.0 * pi, 6.0 * pi]);
    close(times(Direction::Falling), vec![pi, 3.0 * pi, 5.0 * pi]);
    close(
        times(Direction::Either),
        (1..=6).map(|k| k as f64 * pi).collect(),
    );
}

#[test]
fn guard_zero_at_start_does_not_fire() {
    // The quarter car starts with dy2/dt = 0 exactly; the first switch is the true one.
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let ivp = car.ivp_from_rest(0.5);
    for sol in [
        solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap(),
        solve(
            &car,
            &mut Dopri5::new().tolerances(1e-12, 1e-14),
            &ivp,
            &SolveOptions::default(),
        )
        .unwrap(),
    ] {
        assert!(sol.events[0].t > 0.05, "{}", sol.events[0].t);
        assert_eq!(sol.mode0, jounce::paper::DamperMode::Compression);
    }
    // A sine guard starting exactly on zero, moving up, with direction Rising: no event at t0.
    let sys = Sine {
        level: 0.0,
        dir: Direction::Rising,
        with_rate: false,
    };
    let sol = solve(
        &sys,
        &mut Dopri5::new().tolerances(1e-12, 1e-12),
        &sine_ivp(7.0),
        &SolveOptions::default(),
    )
    .unwrap();
    assert_eq!(sol.events.len(), 1);
    assert!((sol.events[0].t - 2.0 * std::f64::consts::PI).abs() < 1e-9);
}

#[test]
fn terminal_after_n() {
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let opts = SolveOptions {
        events: EventOptions {
            terminal: vec![Terminal { guard: 0, count: 3 }],
            ..Default::default()
        },
        ..Default::default()
    };
    let sol = solve(&car, &mut Exact::new(), &car.ivp_from_rest(10.0), &opts).unwrap();
    assert_eq!(sol.events.len(), 3);
    assert_eq!(sol.stop, StopReason::Terminal { guard: 0, count: 3 });
    assert_eq!(sol.t_final, sol.events[2].t);
    assert_eq!(sol.x_final, sol.events[2].state_after);
}

/// A guard that only records (the model returns `Record`) leaves the flow alone.
struct Recorder;
impl HybridSystem<1> for Recorder {
    type Mode = ();
    fn flow(&self, _m: (), t: f64, _x: &State<1>) -> State<1> {
        State::<1>::new(t.cos())
    }
    fn guard_count(&self) -> usize {
        2
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Either)
    }
    fn guard(&self, _m: (), g: usize, t: f64, x: &State<1>) -> f64 {
        if g == 0 { x[0] } else { t - 2.0 }
    }
    fn on_event(&self, _m: (), g: usize, _t: f64, _x: &State<1>) -> EventAction<(), 1> {
        if g == 1 {
            EventAction::Stop
        } else {
            EventAction::Record
        }
    }
}

#[test]
fn record_only_and_model_stop() {
    let ivp = Ivp {
        t0: 0.5,
        t_end: 10.0,
        x0: State::<1>::new(0.5f64.sin()),
        mode: (),
    };
    let sol = solve(
        &Recorder,
        &mut Dopri5::new().tolerances(1e-12, 1e-12),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap();
    // sin crosses 0 at pi > 2: the time guard t = 2 stops the run first.
    assert_eq!(sol.stop, StopReason::Stopped { guard: 1 });
    assert_eq!(sol.events.len(), 1);
    assert!((sol.t_final - 2.0).abs() < 1e-12);
    assert!((sol.x_final[0] - 2f64.sin()).abs() < 1e-10);
}

#[test]
fn sampling_includes_events_and_limits() {
    let osc = oscillator();
    let grid: Vec<f64> = (0..=40).map(|k| 0.05 * k as f64).collect();
    let opts = SolveOptions {
        save_at: Some(grid.clone().into()),
        ..Default::default()
    };
    let sol = solve(&osc, &mut Exact::new(), &osc_ivp(2.0), &opts).unwrap();
    let n_ev = sol.events.len();
    assert_eq!(sol.samples.len(), grid.len() + 2 * n_ev);
    assert!(sol.samples.t.windows(2).all(|w| w[0] <= w[1]));
    // The same rows from the stored dense output.
    let resampled = sol.sample(&grid).unwrap();
    assert_eq!(resampled.t, sol.samples.t);
    for (a, b) in resampled.x.iter().zip(&sol.samples.x) {
        assert!((a - b).amax() < 1e-15);
    }
    // Right-continuous value and left limit at an event: mode differs, state is continuous.
    let e = &sol.events[0];
    assert_eq!(sol.mode_at(e.t).unwrap(), e.mode_after);
    // The log's state is evaluated at the event's offset inside its step; eval_left at the
    // rounded absolute time, one ulp of t (2.2e-16) away, times a velocity of at most 2 pi.
    assert!((sol.eval_left(e.t).unwrap() - e.state_before).amax() < 1e-14);
    assert!(sol.eval(3.0).is_err());
}

#[test]
fn invalid_options_are_errors_naming_the_option() {
    let osc = oscillator();
    let bad = |r: Result<jounce::Solution<VelocitySign, 2>, jounce::Error>, name: &str| {
        let msg = r.unwrap_err().to_string();
        assert!(msg.contains(name), "{msg}");
    };
    let opts = SolveOptions::default();
    bad(
        solve(
            &osc,
            &mut Dopri5::new().tolerances(0.0, 1e-9),
            &osc_ivp(1.0),
            &opts,
        ),
        "rtol",
    );
    bad(
        solve(
            &osc,
            &mut Dopri5::new().tolerances(1e-6, -1.0),
            &osc_ivp(1.0),
            &opts,
        ),
        "atol",
    );
    bad(
        solve(&osc, &mut Dopri5::new(), &osc_ivp(-1.0), &opts),
        "t_end",
    );
    bad(
        solve(&osc, &mut Dopri5::new(), &osc_ivp(f64::NAN), &opts),
        "t_end",
    );
    bad(solve(&osc, &mut Rk4::new(0.0), &osc_ivp(1.0), &opts), "h");
    let mut ivp = osc_ivp(1.0);
    ivp.x0[1] = f64::NAN;
    bad(solve(&osc, &mut Dopri5::new(), &ivp, &opts), "non-finite");
    let opts = SolveOptions {
        events: EventOptions {
            time_tol: Some(-1.0),
            ..Default::default()
        },
        ..Default::default()
    };
    bad(
        solve(&osc, &mut Dopri5::new(), &osc_ivp(1.0), &opts),
        "time_tol",
    );
    bad(
        solve(
            &osc,
            &mut Dopri5::new().max_steps(10),
            &osc_ivp(100.0),
            &SolveOptions::default(),
        ),
        "max_steps",
    );
}

#[test]
fn work_counter_snapshots() {
    // Snapshots of canonical runs: a change in step control or event location shows up here.
    // Update deliberately, with the reason in the commit message.
    let osc = oscillator();
    let sol = solve(
        &osc,
        &mut Dopri5::new().tolerances(1e-8, 1e-8),
        &osc_ivp(5.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let s = sol.stats;
    println!("oscillator dopri5 1e-8: {s:?}");
    assert_eq!(
        (s.accepted_steps, s.rejected_steps, s.rhs_evals, s.events),
        SNAP_OSC_DOPRI
    );
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let sol = solve(
        &car,
        &mut Exact::new(),
        &car.ivp_from_rest(5.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let s = sol.stats;
    println!("quarter car exact: {s:?}");
    assert_eq!(
        (s.accepted_steps, s.rejected_steps, s.rhs_evals, s.events),
        SNAP_CAR_EXACT
    );
    let sol = solve(
        &car,
        &mut Dopri5::new().tolerances(1e-10, 1e-12),
        &car.ivp_from_rest(5.0),
        &SolveOptions::default(),
    )
    .unwrap();
    let s = sol.stats;
    println!("quarter car dopri5 1e-10: {s:?}");
    assert_eq!(
        (s.accepted_steps, s.rejected_steps, s.rhs_evals, s.events),
        SNAP_CAR_DOPRI
    );
}

const SNAP_OSC_DOPRI: (usize, usize, usize, usize) = (258, 4, 1583, 9);
const SNAP_CAR_EXACT: (usize, usize, usize, usize) = (114, 0, 114, 20);
const SNAP_CAR_DOPRI: (usize, usize, usize, usize) = (6475, 52, 39184, 20);
