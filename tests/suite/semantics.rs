//! Event semantics, each pinned by a regression test: record-only events leave the step
//! sequence alone, resets restart the step size, every member of a simultaneous group acts,
//! resets that land on another surface fire it, grazes and self-transitions are not events,
//! Zeno detection does not depend on the run's length, diagnostics name the cause, and every
//! integrator has a step budget.

use jounce::events::{EventOptions, ZenoGuard};
use jounce::exact::{Exact, ScanStep};
use jounce::integrators::{Dopri5, Rk4};
use jounce::model::testbed::BouncingBall;
use jounce::model::{Direction, EventAction, HybridSystem, Ode, QuarterCarParams, State};
use jounce::paper::{DamperMode, QuarterCar};
use jounce::{Error, EventKind, Ivp, SolveOptions, StopReason, solve};
use std::f64::consts::PI;

/// A harmonic oscillator `x'' = -x` from `x = 1`, optionally watching `x = 0` (either way) with
/// a record-only guard.
struct Watched {
    watch: bool,
}

impl HybridSystem<2> for Watched {
    type Mode = ();
    fn flow(&self, _m: (), _t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -x[0])
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        self.watch.then_some(Direction::Either)
    }
    fn guard(&self, _m: (), _g: usize, _t: f64, x: &State<2>) -> f64 {
        x[0]
    }
    fn guard_rate(&self, _m: (), _g: usize, _t: f64, _x: &State<2>, dx: &State<2>) -> Option<f64> {
        Some(dx[0])
    }
}

#[test]
fn record_events_leave_the_step_sequence_untouched() {
    let ivp = Ivp {
        t0: 0.0,
        t_end: 20.0,
        x0: State::<2>::new(1.0, 0.0),
        mode: (),
    };
    let opts = SolveOptions::default();
    let plain = solve(
        &Watched { watch: false },
        &mut Dopri5::new().tolerances(1e-8, 1e-10),
        &ivp,
        &opts,
    )
    .unwrap();
    let watched = solve(
        &Watched { watch: true },
        &mut Dopri5::new().tolerances(1e-8, 1e-10),
        &ivp,
        &opts,
    )
    .unwrap();
    // Bit-identical: the same steps, the same final state.
    assert_eq!(plain.x_final, watched.x_final);
    assert_eq!(plain.stats.accepted_steps, watched.stats.accepted_steps);
    assert_eq!(plain.stats.rhs_evals, watched.stats.rhs_evals);
    // The zeros of cos t in [0, 20]: pi/2 + k pi, k = 0..=5 (closed form, not the run's count).
    let reference: Vec<f64> = (0..6).map(|k| PI / 2.0 + k as f64 * PI).collect();
    assert_eq!(watched.events.len(), reference.len());
    for (e, r) in watched.events.iter().zip(&reference) {
        assert_eq!(e.kind, EventKind::Record);
        // Dopri5 at rtol 1e-8 carries ~1e-8 of global error in x; |x'| = 1 at a zero.
        assert!((e.t - r).abs() < 1e-7, "{} vs {r}", e.t);
    }
    // Every segment of the dense output is a whole step (no cut at a record event).
    assert_eq!(watched.segments().len(), plain.segments().len());
}

/// The bouncing ball without its analytic guard rate.
struct BallNoRate(BouncingBall);

impl HybridSystem<2> for BallNoRate {
    type Mode = ();
    fn flow(&self, m: (), t: f64, x: &State<2>) -> State<2> {
        self.0.flow(m, t, x)
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, m: (), g: usize) -> Option<Direction> {
        self.0.guard_direction(m, g)
    }
    fn guard(&self, m: (), g: usize, t: f64, x: &State<2>) -> f64 {
        self.0.guard(m, g, t, x)
    }
    fn on_event(&self, m: (), g: usize, t: f64, x: &State<2>) -> EventAction<(), 2> {
        self.0.on_event(m, g, t, x)
    }
}

#[test]
fn bouncing_ball_without_rate_finds_every_impact_with_default_options() {
    let ball = BouncingBall { g: 9.81, e: 0.5 };
    let ivp = Ivp {
        t0: 0.0,
        t_end: 10.0,
        x0: State::<2>::new(1.0, 0.0),
        mode: (),
    };
    let sol = solve(
        &BallNoRate(ball),
        &mut Dopri5::new(),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap();
    // The first 25 closed-form impacts (flights down to 5e-8 s) are all found, in order. The
    // parabola is integrated exactly; the impact times carry the root finder's tolerance.
    let reference = ball.impact_times(1.0, 25);
    assert!(
        sol.events.len() >= reference.len(),
        "{} impacts",
        sol.events.len()
    );
    for (e, r) in sol.events.iter().zip(&reference) {
        assert!((e.t - r).abs() < 1e-9, "{} vs {r}", e.t);
    }
    match sol.stop {
        StopReason::Zeno { accumulation, .. } => {
            let t_acc = ball.accumulation_time(1.0);
            assert!(
                (accumulation - t_acc).abs() < 1e-9,
                "{accumulation} vs {t_acc}"
            );
        }
        other => panic!("expected a Zeno stop, got {other:?}"),
    }
}

/// One mode, `x' = (1, 0, 0)`; guards 0 (`x0 - 1`) and 1 (`2 x0 - 2`) cross together; each
/// one's reset adds to its own component.
struct Pair;

impl HybridSystem<3> for Pair {
    type Mode = ();
    fn flow(&self, _m: (), _t: f64, _x: &State<3>) -> State<3> {
        State::<3>::new(1.0, 0.0, 0.0)
    }
    fn guard_count(&self) -> usize {
        2
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Rising)
    }
    fn guard(&self, _m: (), g: usize, _t: f64, x: &State<3>) -> f64 {
        if g == 0 { x[0] - 1.0 } else { 2.0 * x[0] - 2.0 }
    }
    fn on_event(&self, _m: (), g: usize, _t: f64, x: &State<3>) -> EventAction<(), 3> {
        let mut s = *x;
        s[g + 1] += 10.0 * (g + 1) as f64;
        EventAction::Switch { mode: (), state: s }
    }
}

#[test]
fn every_member_of_a_simultaneous_group_acts() {
    let ivp = Ivp {
        t0: 0.0,
        t_end: 2.0,
        x0: State::<3>::zeros(),
        mode: (),
    };
    for sol in [
        solve(&Pair, &mut Dopri5::new(), &ivp, &SolveOptions::default()).unwrap(),
        solve(&Pair, &mut Rk4::new(0.3), &ivp, &SolveOptions::default()).unwrap(),
    ] {
        assert_eq!(sol.events.len(), 1);
        let e = &sol.events[0];
        assert_eq!(e.guards.as_slice(), &[0, 1]);
        assert!((e.t - 1.0).abs() < 1e-14);
        assert_eq!((e.state_after[1], e.state_after[2]), (10.0, 20.0));
        assert_eq!((sol.x_final[1], sol.x_final[2]), (10.0, 20.0));
    }
}

/// Two modes on a line, `x' = 1`. In `A`, guard 0 (`x - 1`, rising) resets `x` to 2 and
/// switches to `B`; in `B`, guard 1 (`x - 2`, rising) resets `x` to 0 and switches to `A`.
/// The first reset lands exactly on guard 1's surface, moving up through it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ab {
    A,
    B,
}

struct Chain;

impl HybridSystem<1> for Chain {
    type Mode = Ab;
    fn flow(&self, _m: Ab, _t: f64, _x: &State<1>) -> State<1> {
        State::<1>::new(1.0)
    }
    fn guard_count(&self) -> usize {
        2
    }
    fn guard_direction(&self, m: Ab, g: usize) -> Option<Direction> {
        ((m == Ab::A) == (g == 0)).then_some(Direction::Rising)
    }
    fn guard(&self, _m: Ab, g: usize, _t: f64, x: &State<1>) -> f64 {
        x[0] - (g + 1) as f64
    }
    fn on_event(&self, m: Ab, _g: usize, _t: f64, _x: &State<1>) -> EventAction<Ab, 1> {
        match m {
            Ab::A => EventAction::Switch {
                mode: Ab::B,
                state: State::<1>::new(2.0),
            },
            Ab::B => EventAction::Switch {
                mode: Ab::A,
                state: State::<1>::new(0.0),
            },
        }
    }
}

#[test]
fn a_reset_landing_on_another_surface_fires_it() {
    let ivp = Ivp {
        t0: 0.0,
        t_end: 2.5,
        x0: State::<1>::new(0.0),
        mode: Ab::A,
    };
    let sol = solve(&Chain, &mut Dopri5::new(), &ivp, &SolveOptions::default()).unwrap();
    // Closed form: x reaches 1 at t = 1 and t = 2; each time A -> B (x = 2) -> A (x = 0).
    let t: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
    assert_eq!(sol.events.len(), 4, "{t:?}");
    for (k, e) in sol.events.iter().enumerate() {
        let t_ref = if k < 2 { 1.0 } else { 2.0 };
        assert!((e.t - t_ref).abs() < 1e-12, "{}", e.t);
        if k % 2 == 0 {
            assert_eq!(
                (e.mode_before, e.mode_after, e.guards.to_vec()),
                (Ab::A, Ab::B, vec![0])
            );
            assert_eq!(e.state_after[0], 2.0);
        } else {
            assert_eq!(
                (e.mode_before, e.mode_after, e.guards.to_vec()),
                (Ab::B, Ab::A, vec![1])
            );
            assert_eq!(e.state_after[0], 0.0);
        }
    }
    assert_eq!(sol.mode_final, Ab::A);
    assert!((sol.x_final[0] - 0.5).abs() < 1e-12);
}

/// `x' = 1 - t` from 0: `x = t - t^2/2` touches 1/2 at t = 1 and turns back. Guard `x - 1/2`.
struct Touch {
    dir: Direction,
    record: bool,
}

impl HybridSystem<1> for Touch {
    type Mode = DamperMode;
    fn flow(&self, _m: DamperMode, t: f64, _x: &State<1>) -> State<1> {
        State::<1>::new(1.0 - t)
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: DamperMode, _g: usize) -> Option<Direction> {
        Some(self.dir)
    }
    fn guard(&self, _m: DamperMode, _g: usize, _t: f64, x: &State<1>) -> f64 {
        x[0] - 0.5
    }
    fn guard_rate(
        &self,
        _m: DamperMode,
        _g: usize,
        _t: f64,
        _x: &State<1>,
        dx: &State<1>,
    ) -> Option<f64> {
        Some(dx[0])
    }
    fn on_event(
        &self,
        m: DamperMode,
        _g: usize,
        _t: f64,
        x: &State<1>,
    ) -> EventAction<DamperMode, 1> {
        if self.record {
            EventAction::Record
        } else {
            EventAction::Switch {
                mode: m.other(),
                state: *x,
            }
        }
    }
}

#[test]
fn a_grazing_touch_fires_at_most_one_event_and_no_self_transition() {
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<1>::new(0.0),
        mode: DamperMode::Compression,
    };
    for record in [true, false] {
        for dir in [Direction::Either, Direction::Rising] {
            for h in [0.1, 0.3, 0.5, 1.0] {
                let sys = Touch { dir, record };
                let sols = [
                    solve(&sys, &mut Rk4::new(h), &ivp, &SolveOptions::default()).unwrap(),
                    solve(
                        &sys,
                        &mut Dopri5::new().max_step(h),
                        &ivp,
                        &SolveOptions::default(),
                    )
                    .unwrap(),
                ];
                for sol in sols {
                    assert!(sol.events.len() <= 1, "{:?}", sol.events);
                    assert_eq!(sol.stop, StopReason::Finished);
                    for e in &sol.events {
                        assert!(e.kind == EventKind::Record || e.mode_before != e.mode_after);
                        assert!((e.t - 1.0).abs() < 1e-6, "{}", e.t);
                    }
                }
            }
        }
    }
}

#[test]
fn quarter_car_logs_no_self_transitions() {
    for f in [0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0] {
        let car = QuarterCar::new(QuarterCarParams::paper(), f).unwrap();
        for sol in [
            solve(
                &car,
                &mut Exact::new(),
                &car.ivp_from_rest(5.0),
                &SolveOptions::default(),
            ),
            solve(
                &car,
                &mut Dopri5::new().tolerances(1e-10, 1e-12),
                &car.ivp_from_rest(5.0),
                &SolveOptions::default(),
            ),
        ] {
            let sol = sol.unwrap();
            assert!(sol.events.iter().all(|e| e.mode_before != e.mode_after));
            assert!(
                sol.events
                    .windows(2)
                    .all(|w| w[0].mode_after == w[1].mode_before)
            );
        }
    }
}

#[test]
fn periodic_switching_is_not_zeno_on_long_runs() {
    // 20 Hz, 2e4 s: 8e5 switches. The Zeno decision looks at event intervals only (the unit
    // tests of the monitor run 1e7 periodic intervals out to t = 1e6 s).
    let car = QuarterCar::new(QuarterCarParams::paper(), 20.0).unwrap();
    let opts = SolveOptions {
        dense: false,
        keep_events: false,
        ..SolveOptions::default()
    };
    let sol = solve(&car, &mut Exact::new(), &car.ivp_from_rest(2e4), &opts).unwrap();
    assert_eq!(sol.stop, StopReason::Finished);
    assert_eq!(sol.t_final, 2e4);
    // Two switches per period in steady state (40 per second).
    assert!(
        (sol.stats.events as f64 - 8e5).abs() < 10.0,
        "{}",
        sol.stats.events
    );
}

#[test]
fn non_finite_flow_is_named_with_time_and_component() {
    let sys = Ode::new(|t: f64, x: &State<2>| {
        State::<2>::new(x[1], if t > 0.5 { f64::NAN } else { -x[0] })
    });
    let ivp = Ivp {
        t0: 0.0,
        t_end: 1.0,
        x0: State::<2>::new(1.0, 0.0),
        mode: (),
    };
    match solve(&sys, &mut Dopri5::new(), &ivp, &SolveOptions::default()) {
        Err(Error::NonFiniteState { t, index, value }) => {
            assert_eq!(index, 1);
            assert!(value.is_nan());
            assert!(t > 0.5 && t < 0.51, "{t}");
        }
        other => panic!("expected NonFiniteState, got {other:?}"),
    }
}

#[test]
fn a_step_below_the_resolution_of_t_says_so() {
    // At t = 1e9 the spacing of f64 is 1.2e-7 s; x' = -1e6 x at rtol 1e-10 needs steps of
    // about 4e-8 s.
    let sys = Ode::new(|_t: f64, x: &State<1>| x * -1e6);
    let ivp = Ivp {
        t0: 1e9,
        t_end: 1e9 + 1.0,
        x0: State::<1>::new(1.0),
        mode: (),
    };
    match solve(
        &sys,
        &mut Dopri5::new().tolerances(1e-10, 1e-12),
        &ivp,
        &SolveOptions::default(),
    ) {
        Err(e @ Error::StepBelowTimeResolution { .. }) => {
            assert!(e.to_string().contains("resolution of t"), "{e}");
        }
        Err(e) => panic!("expected StepBelowTimeResolution, got {e}"),
        Ok(sol) => panic!("expected StepBelowTimeResolution, got {:?}", sol.stop),
    }
}

#[test]
fn atol_zero_is_pure_relative_control() {
    // x' = -x from 1 and a harmonic pair starting with a zero component.
    let sys = Ode::new(|_t: f64, x: &State<3>| State::<3>::new(-x[0], x[2], -x[1]));
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<3>::new(1.0, 0.0, 1.0),
        mode: (),
    };
    let sol = solve(
        &sys,
        &mut Dopri5::new().tolerances(1e-9, 0.0),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap();
    let t: f64 = 3.0;
    // Relative error of the decaying component, at the level of rtol over the run.
    assert!((sol.x_final[0] / (-t).exp() - 1.0).abs() < 1e-8);
    assert!((sol.x_final[1] - t.sin()).abs() < 1e-8);
    assert!((sol.x_final[2] - t.cos()).abs() < 1e-8);
}

#[test]
fn rtol_out_of_range_is_refused() {
    let sys = Ode::new(|_t: f64, x: &State<1>| -x);
    let ivp = Ivp {
        t0: 0.0,
        t_end: 1.0,
        x0: State::<1>::new(1.0),
        mode: (),
    };
    for rtol in [1.0, 1e308, 1e-15, 0.0, -1.0] {
        match solve(
            &sys,
            &mut Dopri5::new().tolerances(rtol, 1e-12),
            &ivp,
            &SolveOptions::default(),
        ) {
            Err(Error::InvalidOption { name: "rtol", .. }) => {}
            other => panic!("rtol {rtol}: {other:?}"),
        }
    }
}

#[test]
fn every_integrator_has_a_step_budget() {
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let ivp = car.ivp_from_rest(10.0);
    let start = std::time::Instant::now();
    // A scan step of 1e-300 s fails at once, naming the budget.
    let e = solve(
        &car,
        &mut Exact::new().scan_step(ScanStep::Fixed(1e-300)),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::StepBudget { .. }), "{e}");
    assert!(e.to_string().contains("max_steps"), "{e}");
    // Masses of 1e-9 kg: natural frequencies of ~1e6 rad/s.
    let tiny = QuarterCarParams {
        m1: 1e-9,
        m2: 1e-9,
        ..QuarterCarParams::paper()
    };
    let car_t = QuarterCar::new(tiny, 2.0).unwrap();
    let e = solve(
        &car_t,
        &mut Exact::new().max_steps(1_000_000),
        &car_t.ivp_from_rest(1e3),
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::StepBudget { .. }), "{e}");
    // RK4 at h = 1e-300.
    let e = solve(&car, &mut Rk4::new(1e-300), &ivp, &SolveOptions::default()).unwrap_err();
    assert!(matches!(e, Error::StepBudget { .. }), "{e}");
    // Dopri5 with a small budget.
    let e = solve(
        &car,
        &mut Dopri5::new().max_steps(100),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::MaxStepsReached { max_steps: 100, .. }),
        "{e}"
    );
    assert!(start.elapsed().as_secs_f64() < 30.0);
}

#[test]
fn exact_bouncing_ball_with_the_zeno_guard_off_ends() {
    let ball = BouncingBall { g: 9.81, e: 0.5 };
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<2>::new(1.0, 0.0),
        mode: (),
    };
    let opts = SolveOptions {
        events: EventOptions {
            zeno: ZenoGuard {
                enabled: false,
                ..ZenoGuard::default()
            },
            ..EventOptions::default()
        },
        dense: false,
        keep_events: false,
        ..SolveOptions::default()
    };
    let r = solve(
        &ball,
        &mut Exact::new().scan_step(ScanStep::Fixed(0.05)),
        &ivp,
        &opts,
    );
    // Either the impacts stop advancing time (Stalled) or the run gets past the accumulation
    // point with the ball at rest; it never hangs.
    match r {
        Err(Error::Stalled { t, .. }) => {
            assert!((t - ball.accumulation_time(1.0)).abs() < 1e-6, "{t}");
        }
        Ok(sol) => assert!(sol.x_final[0].abs() < 1e-9, "{:?}", sol.x_final),
        Err(e) => panic!("{e}"),
    }
}

/// A fast harmonic oscillator `x'' = -w^2 x` (w = 1e4 rad/s, from x = 1 at rest; a
/// [`LevelWatch`] with neither damping nor forcing, record-only) watched at a level just below
/// its peak, so that each peak crosses it twice, 1e-9 s apart, inside one exact scan step
/// (3e-5 s long).
#[test]
fn near_double_crossings_inside_one_step_are_both_found() {
    // cos(w t) = level at w t = 2 pi k +- a, a = acos(level); the pair around each peak is
    // 2 a / w = 1e-9 s apart.
    let w: f64 = 1e4;
    let half_gap: f64 = 0.5e-9 * w;
    // The first crossing (down through the level just after t = 0) and a pair at each of the
    // peaks k = 1, 2, 3: 7 events in all.
    let (sys, ivp, reference) = undamped_peaks(w, half_gap.cos(), half_gap, (false, false));
    // The certified scan (the default) proves every step holds at most one root of the guard:
    // the pair around each peak is split at the peak, with no uncertified step.
    let mut exact = Exact::new();
    let sol = solve(&sys, &mut exact, &ivp, &SolveOptions::default()).unwrap();
    assert_eq!(exact.uncertified_steps(), 0);
    let t: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
    assert_eq!(t.len(), reference.len(), "{t:?}");
    for (a, b) in t.iter().zip(&reference) {
        // The guard's slope at a crossing is only w sin(a) = 5e-5 per s of x, so rounding of
        // x (1e-16) moves a root by up to ~2e-12 s.
        assert!((a - b).abs() < 1e-11, "{a} vs {b}");
    }
}

/// `x'' + 2 zeta w x' + w^2 x = f cos(om t)` watched at `level` (`g = x - level`), with a mode
/// that every crossing toggles (`switching`), or record-only crossings; the guard is watched
/// both ways, or (`directed`) falling in mode `false` and rising in mode `true`, as a damper's
/// switching surface is. Both modes have the same flow.
struct LevelWatch {
    w: f64,
    zeta: f64,
    om: f64,
    f: f64,
    level: f64,
    switching: bool,
    directed: bool,
}

impl HybridSystem<2> for LevelWatch {
    type Mode = bool;
    fn flow(&self, _m: bool, t: f64, x: &State<2>) -> State<2> {
        let (w, z) = (self.w, self.zeta);
        let drive = if self.f == 0.0 {
            0.0
        } else {
            self.f * (self.om * t).cos()
        };
        State::<2>::new(x[1], -w * w * x[0] - 2.0 * z * w * x[1] + drive)
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, m: bool, _g: usize) -> Option<Direction> {
        Some(match (self.directed, m) {
            (false, _) => Direction::Either,
            (true, false) => Direction::Falling,
            (true, true) => Direction::Rising,
        })
    }
    fn guard(&self, _m: bool, _g: usize, _t: f64, x: &State<2>) -> f64 {
        x[0] - self.level
    }
    fn guard_rate(
        &self,
        _m: bool,
        _g: usize,
        _t: f64,
        _x: &State<2>,
        dx: &State<2>,
    ) -> Option<f64> {
        Some(dx[0])
    }
    fn on_event(&self, m: bool, _g: usize, _t: f64, x: &State<2>) -> EventAction<bool, 2> {
        if self.switching {
            EventAction::Switch {
                mode: !m,
                state: *x,
            }
        } else {
            EventAction::Record
        }
    }
}

impl jounce::model::PiecewiseLinear<2> for LevelWatch {
    fn matrix(&self, _m: bool) -> nalgebra::SMatrix<f64, 2, 2> {
        let (w, z) = (self.w, self.zeta);
        nalgebra::SMatrix::<f64, 2, 2>::new(0.0, 1.0, -w * w, -2.0 * z * w)
    }
    fn forcing(&self, _m: bool) -> jounce::model::Forcing<2> {
        if self.f == 0.0 {
            return jounce::model::Forcing::none();
        }
        let term = jounce::model::ExpPolyTerm::cos(self.om, State::<2>::new(0.0, self.f));
        jounce::model::Forcing::none().with(term)
    }
    fn linear_guard(&self, _m: bool, _g: usize) -> jounce::model::LinearGuard<2> {
        jounce::model::LinearGuard::affine(State::<2>::new(1.0, 0.0), -self.level)
    }
}

/// Run `sys` (an oscillation `x = amp cos(phase(t))` watched at `amp (1 - depth)`) from `ivp`
/// under the exact integrator with and without its certificate and Dopri5 (rtol 1e-12), and
/// check the events against `reference`, the closed-form instants: each crossing found once,
/// within what a few ulps of `x` (32 for the certified scan, 128 for the general closed form,
/// 1e4 for Dopri5; measured worst over both tests 19, 76 and 7,500) allow over the guard's
/// slope `slope`. Dopri5 and the certificate-off scan
/// only from depth 1e-9, where the level is clear of the 1e-12 errors of Dopri5's state.
/// Returns the runs checked.
fn check_level_crossings(
    sys: &LevelWatch,
    ivp: &Ivp<bool, 2>,
    (amp, depth, slope): (f64, f64, f64),
    reference: &[f64],
) -> usize {
    let mut checked = 0;
    let opts = SolveOptions::default();
    for integrator in 0..3 {
        if integrator > 0 && depth < 1e-9 {
            continue;
        }
        // (The certificate-off steps' states come from the general closed form, complex modal
        // products and the forcing's particular solution: up to 76 ulps measured.)
        let (sol, name, ulps) = match integrator {
            // (Its root finder stops within 4 ulps of the sum of the guard's terms'
            // magnitudes, which exceed `amp` where the terms partly cancel: up to 19 ulps of
            // `amp` measured, on the forced response.)
            0 => (solve(sys, &mut Exact::new(), ivp, &opts), "exact", 32.0),
            1 => (
                solve(sys, &mut Exact::new().certified(false), ivp, &opts),
                "exact, certificate off",
                128.0,
            ),
            _ => (
                solve(sys, &mut Dopri5::new().tolerances(1e-12, 1e-14), ivp, &opts),
                "dopri5",
                1e4,
            ),
        };
        let case = format!(
            "{name}, switching {}, directed {}, w {:e}, om {:e}, depth {depth:e}",
            sys.switching, sys.directed, sys.w, sys.om
        );
        let sol = sol.unwrap_or_else(|e| panic!("{case}: {e}"));
        assert_eq!(sol.stop, StopReason::Finished, "{case}");
        let t: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
        assert_eq!(t.len(), reference.len(), "{case}: {t:?} vs {reference:?}");
        let allowance = ulps * f64::EPSILON * amp / slope + 4.0 * f64::EPSILON * ivp.t_end;
        for (got, want) in t.iter().zip(reference) {
            assert!(
                (got - want).abs() <= allowance,
                "{case}: {got} vs {want} (allowance {allowance:e})"
            );
        }
        checked += 1;
    }
    checked
}

/// The three watches of a level (record-only, two-way and one-way switching).
/// `x'' = -w^2 x` from `x = 1` at rest for 3.5 periods, watched at `level = cos(a)` (both
/// given, so that a tiny `a` keeps its digits) with `(switching, directed)`: the system, the
/// problem and the 7 closed-form crossing instants `a / w`, `2 pi k / w -+ a / w` (k = 1, 2, 3).
fn undamped_peaks(
    w: f64,
    level: f64,
    a: f64,
    (switching, directed): (bool, bool),
) -> (LevelWatch, Ivp<bool, 2>, Vec<f64>) {
    let sys = LevelWatch {
        w,
        zeta: 0.0,
        om: 0.0,
        f: 0.0,
        level,
        switching,
        directed,
    };
    let period = 2.0 * PI / w;
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.5 * period,
        x0: State::<2>::new(1.0, 0.0),
        mode: false,
    };
    let mut reference = vec![a / w];
    for k in 1..=3 {
        let tk = k as f64 * period;
        reference.extend([tk - a / w, tk + a / w]);
    }
    (sys, ivp, reference)
}

const WATCHES: [(bool, bool); 3] = [(false, false), (true, false), (true, true)];

/// Crossings of a level just below the peaks of `x'' = -w^2 x` (from `x = 1` at rest, 3.5
/// periods: 7 crossings), over three decades of frequency (14 values, 1e2 to 1.8e5 rad/s) and
/// depths `1 - level` from 1e-14 (45 machine epsilons) to 1e-3 (12 values), for every watch
/// and integrator of [`check_level_crossings`]. Before the fixes (measured on this grid):
/// with the certificate, 135 of 168 record-only runs logged extra events about 1e-13 s after a
/// crossing (the resume point read on the pre side), and 66 of 168 two-way switching runs did
/// (the event state re-evaluated apart from the root finder's); without it, 8 of 98 two-way
/// runs stopped as chattering (a restart within rounding of the root taken as a crossing) and 11
/// of 98 one-way runs lost every crossing after the first peak (a step ending within rounding of
/// the second root of a pair took the bracket to that root).
#[test]
fn crossings_near_a_peak_are_each_found_once_at_any_depth_switching_or_not() {
    let mut checked = 0;
    for (switching, directed) in WATCHES {
        for iw in 0..14 {
            let w = 1e2 * 10f64.powf(iw as f64 * 0.25);
            for id in 0..12 {
                let depth = 1e-14 * 10f64.powf(id as f64);
                let level = 1.0 - depth;
                let a = level.acos();
                let (sys, ivp, reference) = undamped_peaks(w, level, a, (switching, directed));
                checked += check_level_crossings(&sys, &ivp, (1.0, depth, w * a.sin()), &reference);
            }
        }
    }
    assert_eq!(checked, 3 * (168 + 2 * 98));
}

/// As above for a damped oscillator (zeta 0.1) driven at 0.4 and 1.7 times its natural
/// frequency (10 natural frequencies, 10 to 5e3 rad/s; 12 depths), started on its periodic
/// solution `x = amp cos(om t + phi)` so that the closed-form instants are
/// `(2 pi k +- a - phi) / om`: the certified scan with a forcing term, the general closed form
/// with its particular solution, Dopri5. Before the last fix here (two probes in a row clear
/// of noise before a bracket's left end moves), 59 of 140 record-only and 71 of 140 two-way
/// switching runs without the certificate logged extra events within 1e-12 s of a crossing.
#[test]
fn crossings_near_the_peaks_of_a_forced_response_are_each_found_once() {
    let mut checked = 0;
    for (switching, directed) in WATCHES {
        for iw in 0..10 {
            let w = 1e1 * 10f64.powf(iw as f64 * 0.3);
            for r in [0.4, 1.7] {
                for id in 0..12 {
                    let depth = 1e-14 * 10f64.powf(id as f64);
                    let (zeta, om, f) = (0.1, r * w, w * w);
                    let x = nalgebra::Complex::new(f, 0.0)
                        / nalgebra::Complex::new(w * w - om * om, 2.0 * zeta * w * om);
                    let (amp, phi) = (x.norm(), x.arg());
                    let a = (1.0 - depth).acos();
                    let sys = LevelWatch {
                        w,
                        zeta,
                        om,
                        f,
                        level: amp * (1.0 - depth),
                        switching,
                        directed,
                    };
                    let t_end = 3.5 * 2.0 * PI / om;
                    let ivp = Ivp {
                        t0: 0.0,
                        t_end,
                        x0: State::<2>::new(x.re, (nalgebra::Complex::new(0.0, om) * x).re),
                        mode: false,
                    };
                    // Rising crossings at phase -a, falling at +a; a one-way watch starts
                    // with a falling one.
                    let mut reference: Vec<(f64, bool)> = (-1..6)
                        .flat_map(|k| [(-a, true), (a, false)].map(move |(p, up)| (k, p, up)))
                        .map(|(k, p, up)| ((2.0 * PI * k as f64 + p - phi) / om, up))
                        .filter(|&(t, _)| t > 0.0 && t < t_end)
                        .collect();
                    reference.sort_by(|x, y| x.0.total_cmp(&y.0));
                    if directed && reference.first().is_some_and(|r| r.1) {
                        reference.remove(0);
                    }
                    let reference: Vec<f64> = reference.iter().map(|r| r.0).collect();
                    let slope = om * amp * a.sin();
                    checked += check_level_crossings(&sys, &ivp, (amp, depth, slope), &reference);
                }
            }
        }
    }
    assert_eq!(checked, 3 * (240 + 2 * 140));
}

/// The fast oscillator of `near_double_crossings_inside_one_step_are_both_found` about a road
/// that rises linearly, `x'' = -w^2 (x - r(t))`
/// with `r = c0 + k t` given as a piecewise-linear profile (knots every seventh of a period),
/// watched relative to the road: `g = x - r(t) - level`. From `x = 1` at rest,
/// `g = R cos(w t + phi) - level` with `R = |(1 - c0) + i k / w|`, `phi = arg`, so with
/// `level = R cos(a)` each peak crosses twice, `2 a / w` apart.
struct RoadPeak {
    w: f64,
    level: f64,
    road: std::sync::Arc<jounce::model::Profile>,
}

impl HybridSystem<2> for RoadPeak {
    type Mode = ();
    fn flow(&self, _m: (), t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -self.w * self.w * (x[0] - self.road.value(t)))
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Either)
    }
    fn guard(&self, _m: (), _g: usize, t: f64, x: &State<2>) -> f64 {
        x[0] - self.road.value(t) - self.level
    }
    fn guard_rate(&self, _m: (), _g: usize, t: f64, _x: &State<2>, dx: &State<2>) -> Option<f64> {
        Some(dx[0] - self.road.derivative(1, t))
    }
    fn next_breakpoint(&self, _m: (), t: f64) -> Option<f64> {
        self.road.next_knot(t)
    }
}

impl jounce::model::PiecewiseLinear<2> for RoadPeak {
    fn matrix(&self, _m: ()) -> nalgebra::SMatrix<f64, 2, 2> {
        nalgebra::SMatrix::<f64, 2, 2>::new(0.0, 1.0, -self.w * self.w, 0.0)
    }
    fn forcing(&self, _m: ()) -> jounce::model::Forcing<2> {
        jounce::model::Forcing::none().with_input(
            self.road.clone(),
            0,
            State::<2>::new(0.0, self.w * self.w),
        )
    }
    fn linear_guard(&self, _m: (), _g: usize) -> jounce::model::LinearGuard<2> {
        let mut g = jounce::model::LinearGuard::affine(State::<2>::new(1.0, 0.0), -self.level);
        g.time =
            jounce::model::Forcing::none().with_input(self.road.clone(), 0, State::<1>::new(-1.0));
        g
    }
}

#[test]
fn near_double_crossings_under_a_road_input_are_both_found_on_certified_steps() {
    let (w, c0, k): (f64, f64, f64) = (1e4, 0.2, 50.0);
    let half_gap: f64 = 0.5e-9 * w;
    let amp = nalgebra::Complex::new(1.0 - c0, k / w);
    let (r, phi) = (amp.norm(), amp.arg());
    let period = 2.0 * PI / w;
    let t_end = 3.5 * period;
    let knots: Vec<f64> = (0..=28).map(|i| i as f64 * period / 7.0).collect();
    let values: Vec<f64> = knots.iter().map(|t| c0 + k * t).collect();
    let sys = RoadPeak {
        w,
        level: r * half_gap.cos(),
        road: std::sync::Arc::new(jounce::model::Profile::linear(&knots, &values).unwrap()),
    };
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0: State::<2>::new(1.0, 0.0),
        mode: (),
    };
    // g(0) = r cos(phi) - level < 0 (phi > a): the pairs around the peaks m = 1, 2, 3.
    let mut reference = Vec::new();
    for m in 1..=3 {
        let c = 2.0 * PI * m as f64 - phi;
        reference.extend([(c - half_gap) / w, (c + half_gap) / w]);
    }
    let mut exact = Exact::new();
    let sol = solve(&sys, &mut exact, &ivp, &SolveOptions::default()).unwrap();
    // Every step certified: the pair around each peak is split at the peak.
    assert_eq!(exact.uncertified_steps(), 0);
    assert_eq!(exact.certified_steps(), sol.stats.accepted_steps);
    let t: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
    assert_eq!(t.len(), reference.len(), "{t:?} vs {reference:?}");
    for (a, b) in t.iter().zip(&reference) {
        // As without the road: a slope of w R sin(a) = 4e-5 per s, so ~1e-16 of x moves a root by
        // ~2e-12 s.
        assert!((a - b).abs() < 1e-11, "{a} vs {b}");
    }
}

/// `x'' = -x` watched rising through `level = cos(theta0)`, the guard computed as
/// `(x + B) - (level + B)` with `B = 1000` (a height in absolute coordinates, say), so that its
/// values are multiples of the spacing of doubles at 1000 (1.1e-13). Started on the level and
/// moving down, the guard reads exactly zero for the first 1e-13 s or so, dips to
/// `-1 - level` and rises through zero at `t = 2 pi - 2 theta0`.
struct Dip {
    level: f64,
}

const DIP_OFFSET: f64 = 1000.0;

impl HybridSystem<2> for Dip {
    type Mode = ();
    fn flow(&self, _m: (), _t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -x[0])
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Rising)
    }
    fn guard(&self, _m: (), _g: usize, _t: f64, x: &State<2>) -> f64 {
        (x[0] + DIP_OFFSET) - (self.level + DIP_OFFSET)
    }
    fn guard_rate(&self, _m: (), _g: usize, _t: f64, _x: &State<2>, dx: &State<2>) -> Option<f64> {
        Some(dx[0])
    }
}

impl jounce::model::PiecewiseLinear<2> for Dip {
    fn matrix(&self, _m: ()) -> nalgebra::SMatrix<f64, 2, 2> {
        nalgebra::SMatrix::<f64, 2, 2>::new(0.0, 1.0, -1.0, 0.0)
    }
    fn forcing(&self, _m: ()) -> jounce::model::Forcing<2> {
        jounce::model::Forcing::none()
    }
    fn linear_guard(&self, _m: (), _g: usize) -> jounce::model::LinearGuard<2> {
        jounce::model::LinearGuard::affine(State::<2>::new(1.0, 0.0), -self.level)
    }
}

#[test]
fn a_crossing_after_a_start_within_rounding_of_zero_is_not_lost_in_the_noise() {
    // The situation of a wheel that has just left the road (a quarter car with stops on an
    // ISO 8608 road, found by comparing scans): the touchdown guard starts within rounding of
    // zero and moving away from it, and the step holds its sign change to the far side. The
    // root finder, started from the secant through the step's ends (right at the start, as
    // the start value is ~0), met a zero of the noise there and took it for the crossing; the
    // real one was lost. The scan step here is long (6 s) so that the whole dip lies in the
    // first step of the generic scan.
    let mut missed = Vec::new();
    for j in 0..12 {
        let theta0 = 0.3 + 0.05 * j as f64;
        let x0 = State::<2>::new(theta0.cos(), -theta0.sin());
        let sys = Dip { level: x0[0] };
        let expected = 2.0 * PI - 2.0 * theta0;
        let ivp = Ivp {
            t0: 0.0,
            t_end: 6.5,
            x0,
            mode: (),
        };
        for form in [
            jounce::exact::FormulationChoice::Modal,
            jounce::exact::FormulationChoice::Augmented,
        ] {
            let sol = solve(
                &sys,
                &mut Exact::new()
                    .certified(false)
                    .formulation(form)
                    .scan_step(ScanStep::Fixed(6.0)),
                &ivp,
                &SolveOptions::default(),
            )
            .unwrap();
            let t: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
            // 1e-12 s: the guard's resolution (1.1e-13) over its slope there (sin theta0).
            if !(t.len() == 1 && (t[0] - expected).abs() < 1e-12) {
                missed.push((theta0, form, t));
            }
        }
    }
    assert!(missed.is_empty(), "expected one event each: {missed:?}");
}

/// A ball in free flight (`x'' = -9.81`, from 0.1 m at rest) over a road that is flat but for a
/// triangular spike 6 cm high and 4 ms long at 0.1 s, watched as `g = x - road(t)`: the flow
/// has no road term, only the guard has (a wheel in the air over a rough road). The ball clips
/// the spike (two crossings 2.3 ms apart) and meets the flat road at `sqrt(0.1 / 4.905)` s.
struct Spike {
    road: std::sync::Arc<jounce::model::Profile>,
}

const SPIKE_G: f64 = 9.81;

impl HybridSystem<2> for Spike {
    type Mode = ();
    fn flow(&self, _m: (), _t: f64, x: &State<2>) -> State<2> {
        State::<2>::new(x[1], -SPIKE_G)
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, _m: (), _g: usize) -> Option<Direction> {
        Some(Direction::Either)
    }
    fn guard(&self, _m: (), _g: usize, t: f64, x: &State<2>) -> f64 {
        x[0] - self.road.value(t)
    }
    fn guard_rate(&self, _m: (), _g: usize, t: f64, _x: &State<2>, dx: &State<2>) -> Option<f64> {
        Some(dx[0] - self.road.derivative(1, t))
    }
    fn next_breakpoint(&self, _m: (), t: f64) -> Option<f64> {
        self.road.next_knot(t)
    }
}

impl jounce::model::PiecewiseLinear<2> for Spike {
    fn matrix(&self, _m: ()) -> nalgebra::SMatrix<f64, 2, 2> {
        nalgebra::SMatrix::<f64, 2, 2>::new(0.0, 1.0, 0.0, 0.0)
    }
    fn forcing(&self, _m: ()) -> jounce::model::Forcing<2> {
        jounce::model::Forcing::none().with(jounce::model::ExpPolyTerm::constant(State::<2>::new(
            0.0, -SPIKE_G,
        )))
    }
    fn linear_guard(&self, _m: (), _g: usize) -> jounce::model::LinearGuard<2> {
        let road = jounce::model::TimeFunction::none().with_input(
            self.road.clone(),
            0,
            nalgebra::SVector::<f64, 1>::new(-1.0),
        );
        jounce::model::LinearGuard::affine(State::<2>::new(1.0, 0.0), 0.0).plus_time(road)
    }
}

/// [`Spike`] under every integrator: the three crossings at their closed-form instants (roots
/// of `0.1 - 4.905 t^2 = road(t)` on each linear piece). Before the exact integrator's steps
/// ended on the knots of a guard's road term when the flow has none, its 50 ms scan steps
/// stepped over the spike and saw only the last crossing.
#[test]
fn a_road_spike_under_a_body_in_free_flight_is_found_by_every_integrator() {
    let (t1, h, w) = (0.1, 0.06, 0.002);
    let knots = [0.0, t1, t1 + w, t1 + 2.0 * w, 0.3];
    let values = [0.0, 0.0, h, 0.0, 0.0];
    let sys = Spike {
        road: std::sync::Arc::new(jounce::model::Profile::linear(&knots, &values).unwrap()),
    };
    let k = h / w;
    let half_g = 0.5 * SPIKE_G;
    // Rising flank: 0.1 - half_g t^2 = k (t - t1); falling: 0.1 - half_g t^2 = h - k (t - t1 - w).
    // The smaller root of half_g t^2 + b t + c, in the form free of cancellation for b < 0.
    let rising = {
        let c = -0.1 - k * t1;
        (-k + (k * k - 4.0 * half_g * c).sqrt()) / (2.0 * half_g)
    };
    let falling = {
        let c = h + k * (t1 + w) - 0.1;
        2.0 * c / (k + (k * k - 4.0 * half_g * c).sqrt())
    };
    let reference = [rising, falling, (0.1 / half_g).sqrt()];
    assert!(reference[0] > t1 && reference[0] < t1 + w);
    assert!(reference[1] > t1 + w && reference[1] < t1 + 2.0 * w);
    let ivp = Ivp {
        t0: 0.0,
        t_end: 0.2,
        x0: State::<2>::new(0.1, 0.0),
        mode: (),
    };
    let opts = SolveOptions::default();
    // (A free-flight mode has no time scale of its own: the exact integrator asks for a scan
    // step, here 50 ms, twelve times the spike's length.)
    let scan = ScanStep::Fixed(0.05);
    let runs = [
        (
            "exact",
            solve(&sys, &mut Exact::new().scan_step(scan), &ivp, &opts),
        ),
        (
            "exact, certificate off",
            solve(
                &sys,
                &mut Exact::new().scan_step(scan).certified(false),
                &ivp,
                &opts,
            ),
        ),
        (
            "dopri5",
            solve(
                &sys,
                &mut Dopri5::new().tolerances(1e-10, 1e-12),
                &ivp,
                &opts,
            ),
        ),
        ("rk4", solve(&sys, &mut Rk4::new(1e-3), &ivp, &opts)),
    ];
    for (name, sol) in runs {
        let sol = sol.unwrap_or_else(|e| panic!("{name}: {e}"));
        let t: Vec<f64> = sol.events.iter().map(|e| e.t).collect();
        assert_eq!(t.len(), 3, "{name}: {t:?} vs {reference:?}");
        for (got, want) in t.iter().zip(&reference) {
            // The solution is a quadratic: every method is exact up to rounding.
            assert!((got - want).abs() < 1e-12, "{name}: {got} vs {want}");
        }
    }
}

/// `x' = 1` until `x = 1`, then held (`x' = 0`) until the time `t_exit`, then `x' = -1`: the
/// hold's exit guard `t - t_exit` is a `Transition::Exit`. Crossed, it fires like a switch;
/// already beyond its surface when the hold is entered, it sends the switch on to its mode in
/// the same event; at the start of a run in the hold it does the same. Under every integrator.
fn exit_table(t_exit: f64) -> jounce::model::Declared<jounce::model::declared::ModeTable<1>, 1> {
    use jounce::model::declared::{Declared, GuardSpec, ModeSpec, ModeTable, Transition};
    use jounce::model::{ExpPolyTerm, Forcing, LinearGuard};
    use jounce::nalgebra::Matrix1;
    let rate = |r: f64| Forcing::none().with(ExpPolyTerm::constant(State::<1>::new(r)));
    let up = ModeSpec::new(Matrix1::zeros(), rate(1.0)).guard(
        0,
        GuardSpec {
            guard: LinearGuard::affine(State::<1>::new(1.0), -1.0),
            direction: Direction::Rising,
            action: Transition::to(1),
        },
    );
    let hold = ModeSpec::new(Matrix1::zeros(), Forcing::none()).guard(
        1,
        GuardSpec {
            guard: LinearGuard::at_time(t_exit),
            direction: Direction::Rising,
            action: Transition::Exit { mode: 2 },
        },
    );
    let down = ModeSpec::new(Matrix1::zeros(), rate(-1.0));
    let table = ModeTable::new(
        vec![
            ("up".into(), up),
            ("hold".into(), hold),
            ("down".into(), down),
        ],
        vec!["top".into(), "release".into()],
    )
    .unwrap();
    Declared::new(table).unwrap()
}

/// The run's events are the switches `want` (instant within 1e-9 s, mode before, mode after).
fn switches_are(name: &str, s: &jounce::Solution<usize, 1>, want: &[(f64, usize, usize)]) {
    let log: Vec<(f64, usize, usize)> = (s.events.iter())
        .map(|e| (e.t, e.mode_before, e.mode_after))
        .collect();
    assert_eq!(log.len(), want.len(), "{name}: {log:?}");
    for (got, w) in log.iter().zip(want) {
        assert!(
            (got.0 - w.0).abs() < 1e-9 && (got.1, got.2) == (w.1, w.2),
            "{name}: {log:?}"
        );
    }
}

#[test]
fn an_exit_guard_fires_when_crossed_and_when_its_mode_is_entered_beyond_it() {
    let opts = SolveOptions::default();
    let ivp = Ivp {
        t0: 0.0,
        t_end: 3.0,
        x0: State::<1>::new(0.0),
        mode: 0usize,
    };
    for name in ["exact", "rk45", "rk4"] {
        let run = |sys: &jounce::model::Declared<jounce::model::declared::ModeTable<1>, 1>,
                   ivp: &Ivp<usize, 1>| {
            match name {
                "exact" => solve(
                    sys,
                    &mut Exact::new().scan_step(ScanStep::Fixed(0.1)),
                    ivp,
                    &opts,
                ),
                "rk45" => solve(sys, &mut Dopri5::new(), ivp, &opts),
                _ => solve(sys, &mut Rk4::new(0.01), ivp, &opts),
            }
            .unwrap()
        };
        // crossed: up until t = 1, held until t = 2, then down (x = 1 - (t - 2))
        let s = run(&exit_table(2.0), &ivp);
        switches_are(name, &s, &[(1.0, 0, 1), (2.0, 1, 2)]);
        assert!(
            (s.x_final[0] - 0.0).abs() < 1e-9,
            "{name}: {}",
            s.x_final[0]
        );
        // entered beyond: the hold's exit time has passed when x reaches 1, so the switch at
        // t = 1 goes on to `down` in one event, and x falls from 1 at once
        let s = run(&exit_table(0.5), &ivp);
        switches_are(name, &s, &[(1.0, 0, 2)]);
        assert!(
            (s.x_final[0] + 1.0).abs() < 1e-9,
            "{name}: {}",
            s.x_final[0]
        );
        // a run started in the hold after its exit time starts in `down`
        let late = Ivp {
            t0: 1.0,
            mode: 1usize,
            x0: State::<1>::new(1.0),
            ..ivp
        };
        let s = run(&exit_table(0.5), &late);
        assert_eq!(s.mode0, 2, "{name}");
        assert!(s.events.is_empty(), "{name}");
    }
}

/// `x' = cos(7 t)` watching a clock at `hz` samples a second (guard 0, `sin(pi hz t)`, zero
/// at every `k / hz`, record-only) and `x = 0.1` rising (guard 1, a switch to the other
/// mode), with the clock's instants as breakpoints or not; or, `coincide`, `x' = 1` and
/// `x = 0.3 - 2 ulps`: a crossing within the time tolerance of an instant, but before it.
struct Clocked {
    hz: f64,
    breakpoints: bool,
    coincide: bool,
}

impl Clocked {
    fn next(&self, t: f64) -> f64 {
        let mut k = (t * self.hz).floor() + 1.0;
        while k / self.hz <= t {
            k += 1.0;
        }
        k / self.hz
    }
}

impl HybridSystem<1> for Clocked {
    type Mode = u8;
    fn flow(&self, _m: u8, t: f64, _x: &State<1>) -> State<1> {
        State::<1>::new(if self.coincide { 1.0 } else { (7.0 * t).cos() })
    }
    fn guard_count(&self) -> usize {
        2
    }
    fn guard_direction(&self, m: u8, g: usize) -> Option<Direction> {
        match g {
            0 => Some(Direction::Either),
            _ => (m == 0).then_some(Direction::Rising),
        }
    }
    fn guard(&self, _m: u8, g: usize, t: f64, x: &State<1>) -> f64 {
        match g {
            0 => (PI * self.hz * t).sin(),
            _ => x[0] - if self.coincide { LEVEL_ON_INSTANT } else { 0.1 },
        }
    }
    fn on_event(&self, m: u8, g: usize, _t: f64, x: &State<1>) -> EventAction<u8, 1> {
        match g {
            0 => EventAction::Record,
            _ => EventAction::Switch {
                mode: 1 - m,
                state: *x,
            },
        }
    }
    fn next_breakpoint(&self, _m: u8, t: f64) -> Option<f64> {
        self.breakpoints.then(|| self.next(t))
    }
    fn clock_instant(&self, _m: u8, g: usize, t: f64) -> Option<f64> {
        (g == 0).then(|| self.next(t))
    }
}

/// Two ulps before the clock's instant at 0.3 s.
const LEVEL_ON_INSTANT: f64 = 0.2999999999999999;

/// A clock fires at each of its instants exactly (the instant itself where a step ends
/// there; within the rounding of the step's start plus the instant's offset where a step
/// spans it), once, whatever the integrator, and not at the run's end (a run that goes on
/// from there takes it); an ordinary guard crossing between two instants fires as before,
/// and one crossing within the tolerance of an instant groups with the clock there, at the
/// instant: the clock fires once, not a second time at its instant after the group.
#[test]
fn a_clock_fires_at_each_of_its_instants_once_and_not_at_the_runs_end() {
    let hz = 10.0;
    let ivp = Ivp {
        t0: 0.0,
        t_end: 1.0,
        x0: State::<1>::new(0.0),
        mode: 0u8,
    };
    let want: Vec<f64> = (1..10).map(|k| k as f64 / hz).collect();
    assert_eq!(LEVEL_ON_INSTANT, 0.3f64.next_down().next_down());
    for (breakpoints, coincide) in [(true, false), (false, false), (true, true), (false, true)] {
        // x = sin(7 t) / 7 reaches 0.1 where sin(7 t) = 0.7; x = t reaches its level there
        let crossing = if coincide {
            LEVEL_ON_INSTANT
        } else {
            0.7f64.asin() / 7.0
        };
        let sys = Clocked {
            hz,
            breakpoints,
            coincide,
        };
        for (name, sol) in [
            (
                "dopri5",
                solve(
                    &sys,
                    &mut Dopri5::new().tolerances(1e-12, 1e-14),
                    &ivp,
                    &SolveOptions::default(),
                )
                .unwrap(),
            ),
            (
                "rk4",
                solve(&sys, &mut Rk4::new(1e-3), &ivp, &SolveOptions::default()).unwrap(),
            ),
        ] {
            let clock: Vec<f64> = (sol.events.iter())
                .filter(|e| e.guards.contains(&0))
                .map(|e| e.t)
                .collect();
            assert_eq!(clock.len(), want.len(), "{name} {breakpoints}: {clock:?}");
            for (t, w) in clock.iter().zip(&want) {
                if breakpoints {
                    assert_eq!(t, w, "{name}: a clock on a breakpoint fires on it");
                } else {
                    assert!(
                        (t - w).abs() <= 2.0 * f64::EPSILON * w,
                        "{name}: {t} vs {w}"
                    );
                }
            }
            let switch: Vec<f64> = (sol.events.iter())
                .filter(|e| e.guards.contains(&1))
                .map(|e| e.t)
                .collect();
            assert_eq!(switch.len(), 1, "{name} {breakpoints}: {switch:?}");
            assert!(
                (switch[0] - crossing).abs() < 1e-9,
                "{name} {breakpoints}: {} vs {crossing}",
                switch[0]
            );
        }
    }
}
