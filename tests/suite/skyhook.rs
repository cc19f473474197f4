//! On-off skyhook and groundhook dampers against a hand-written quarter car: the car of
//! `quarter-car-stops` (forces from the text) with its damper switched by its own
//! logic, every switching surface located by bisection of a classical RK4 step of 10 us.
//!
//! The hand logic is Filippov's, written from the accelerations and not from the code's
//! holding-force band: where the hook point's velocity `p` reaches zero, the hook point's
//! acceleration under either side's damping decides. Both pointing into the surface, the
//! point is held still (the damper's force the one that holds it); else the motion crosses.
//! While held, it lets go to the side whose acceleration turns away from the surface.

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::Labelled;
use jounce::model::vehicle::{ElementKind, HarmonicRoad, Vehicle, VehicleSpec, presets};
use jounce::{SolveOptions, solve};

use super::friction::{GRAV, MS, MU, first_crossing, hand_springs, march, rk4_step};

const C_ON: f64 = 4000.0;
const C_OFF: f64 = 600.0;

/// The damper's phase: the signs of the hook point's velocity and of the extension rate, or
/// held (with the rate's sign).
#[derive(Clone, Copy, PartialEq, Debug)]
enum Phase {
    Free { p: bool, v: bool },
    Held { v: bool },
}

/// The hand car: a skyhook (hook on the body) or a groundhook (on the wheel).
#[derive(Clone, Copy)]
struct Hand {
    sky: bool,
}

impl Hand {
    /// The damping on the side `p` of the surface with the rate's sign `v`: on where the
    /// hook's velocity and the rate have one sign (a skyhook) or opposite signs (a groundhook).
    fn damping(self, p: bool, v: bool) -> f64 {
        if (p == v) == self.sky { C_ON } else { C_OFF }
    }

    /// The damper's force, positive in extension.
    fn force(self, phase: Phase, zr: f64, x: &[f64; 4]) -> f64 {
        let (up, tyre) = hand_springs(zr, x);
        match phase {
            Phase::Free { p, v } => self.damping(p, v) * (x[2] - x[3]),
            // the force that keeps the hook point still: the body's balance, or the wheel's
            Phase::Held { .. } if self.sky => up - MS * GRAV,
            Phase::Held { .. } => up + MU * GRAV - tyre,
        }
    }

    /// Body and wheel accelerations under the damper force `f`.
    fn accelerations(zr: f64, x: &[f64; 4], f: f64) -> (f64, f64) {
        let (up, tyre) = hand_springs(zr, x);
        ((up - f - MS * GRAV) / MS, (tyre - up + f - MU * GRAV) / MU)
    }

    /// The hook point's acceleration on the side `p` of its surface.
    fn hook_acceleration(self, p: bool, v: bool, zr: f64, x: &[f64; 4]) -> f64 {
        let f = self.damping(p, v) * (x[2] - x[3]);
        let (ab, aw) = Self::accelerations(zr, x, f);
        if self.sky { ab } else { aw }
    }

    fn flow(self, phase: Phase, zr: f64, x: &[f64; 4]) -> [f64; 4] {
        let (ab, aw) = Self::accelerations(zr, x, self.force(phase, zr, x));
        match phase {
            Phase::Held { .. } if self.sky => [x[2], x[3], 0.0, aw],
            Phase::Held { .. } => [x[2], x[3], ab, 0.0],
            Phase::Free { .. } => [x[2], x[3], ab, aw],
        }
    }

    /// The switching functions in `phase` (1 where not watched): the rate, the hook's
    /// velocity (free), the hook's accelerations on either side (held), the stops, the tyre.
    fn surfaces(self, phase: Phase, zr: f64, x: &[f64; 4]) -> [f64; 7] {
        let defl = x[0] - x[1];
        let tyre = (MS + MU) * GRAV / 190e3 + zr - x[1];
        let (hook, plus, minus) = match phase {
            Phase::Free { .. } => (if self.sky { x[2] } else { x[3] }, 1.0, 1.0),
            Phase::Held { v } => (
                1.0,
                self.hook_acceleration(true, v, zr, x),
                self.hook_acceleration(false, v, zr, x),
            ),
        };
        [
            x[2] - x[3],
            hook,
            plus,
            minus,
            defl + 0.06,
            defl - 0.09,
            tyre,
        ]
    }

    /// The phase the motion continues in at a point on the hook's surface with the rate's
    /// sign `v`: held where both sides' accelerations point into it, else the side it leaves
    /// to (`from`: the side it came from, when it crossed).
    fn on_surface(self, v: bool, from: Option<bool>, zr: f64, x: &[f64; 4]) -> Phase {
        let plus = self.hook_acceleration(true, v, zr, x);
        let minus = self.hook_acceleration(false, v, zr, x);
        if plus > 0.0 && from != Some(true) {
            Phase::Free { p: true, v }
        } else if minus < 0.0 && from != Some(false) {
            Phase::Free { p: false, v }
        } else if plus <= 0.0 && minus >= 0.0 {
            Phase::Held { v }
        } else {
            // came from the side its acceleration still leaves to: it turns back
            Phase::Free {
                p: from.unwrap_or(true),
                v,
            }
        }
    }

    /// From rest to `t_end`, starting in `start`: the instants at which the damper's phase
    /// changes, each with the phase it enters ([`march`]).
    fn reference(self, road: &dyn Fn(f64) -> f64, start: Phase, t_end: f64) -> Vec<(f64, Phase)> {
        let crossed = |a: &[f64; 7], b: &[f64; 7], i: usize| {
            a[i] * b[i] < 0.0 || (a[i] != 0.0 && b[i] == 0.0)
        };
        march(
            t_end,
            start,
            |phase, t, x, h| rk4_step(|t, x| self.flow(phase, road(t), x), t, x, h),
            |phase, t, x| self.surfaces(phase, road(t), x),
            |phase, s0, se, te, xe| {
                let zr = road(te);
                match phase {
                    Phase::Free { p, v } if crossed(s0, se, 1) => {
                        self.on_surface(v, Some(p), zr, xe)
                    }
                    Phase::Free { p, v } if crossed(s0, se, 0) => Phase::Free { p, v: !v },
                    Phase::Held { v } if crossed(s0, se, 0) => self.on_surface(!v, None, zr, xe),
                    Phase::Held { v } if crossed(s0, se, 2) => Phase::Free { p: true, v },
                    Phase::Held { v } if crossed(s0, se, 3) => Phase::Free { p: false, v },
                    p => p,
                }
            },
        )
    }
}

/// The regime name jounce gives a phase of a hook.
fn name(hand: Hand, phase: Phase) -> String {
    let sign = |b: bool| if b { '+' } else { '-' };
    match phase {
        Phase::Free { p, v } => format!(
            "{}{}{}",
            if hand.damping(p, v) == C_ON {
                "on"
            } else {
                "off"
            },
            sign(p),
            sign(v)
        ),
        Phase::Held { v } => format!("held{}", sign(v)),
    }
}

/// `quarter-car-stops` with its damper a skyhook (the preset) or a groundhook of the same
/// damping.
fn car(sky: bool) -> VehicleSpec {
    let mut spec = presets::preset("quarter-car-skyhook").unwrap();
    if !sky {
        spec.elements[1].kind = ElementKind::Groundhook;
    }
    spec
}

#[test]
fn skyhook_and_groundhook_switch_and_hold_where_a_hand_written_car_does() {
    let amplitude = 0.04;
    let t_end = 1.5;
    // (roads on which each holds its point several times)
    for (sky, freq_hz) in [(true, 5.0), (false, 2.0)] {
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        let road = move |t: f64| amplitude * (w * t).sin();
        let hand = Hand { sky };
        let spec = car(sky);
        let sys = Vehicle::<4>::system(&spec, HarmonicRoad { amplitude, freq_hz }).unwrap();
        let v = sys.description();
        let d = v
            .element_names()
            .iter()
            .position(|n| *n == "damper")
            .unwrap();
        let ivp = v.ivp_at_rest(t_end);
        let runs = super::friction::both(&sys, &ivp);
        // From rest the road lifts the wheel (the rate turns negative) and the compressed
        // spring lifts the body: a skyhook starts on the body's rising side, a groundhook
        // on the wheel's.
        let start = Phase::Free { p: true, v: false };
        let reference = hand.reference(&road, start, t_end);
        let holds = reference
            .iter()
            .filter(|(_, p)| matches!(p, Phase::Held { .. }))
            .count();
        assert!(
            holds >= 3,
            "sky {sky}: the reference holds {holds} times: {reference:?}"
        );
        for (method, sol) in &runs {
            let first = v.regime_name(d, sol.mode_at(1e-9).unwrap());
            assert_eq!(
                first,
                name(hand, start),
                "sky {sky} {method}: the regime after the start"
            );
            let log: Vec<(f64, String)> = (sol.events.iter())
                .filter(|e| v.regime_name(d, e.mode_before) != v.regime_name(d, e.mode_after))
                .map(|e| (e.t, v.regime_name(d, e.mode_after).to_string()))
                .collect();
            let want: Vec<String> = reference.iter().map(|r| name(hand, r.1)).collect();
            assert_eq!(
                log.iter().map(|l| l.1.clone()).collect::<Vec<_>>(),
                want,
                "sky {sky} {method}"
            );
            let worst = (log.iter().zip(&reference))
                .map(|(a, b)| (a.0 - b.0).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-10,
                "sky {sky} {method}: switching instants {worst:e} s apart"
            );
            println!(
                "sky {sky} {method}: {} switches, {holds} holds, instants within {worst:.1e} s",
                log.len()
            );
            // the damper's force written out: the law's while free, the holding force held
            let col = sys
                .output_names()
                .iter()
                .position(|n| n == "damper.force")
                .unwrap();
            for k in 0..reference.len().saturating_sub(1) {
                let (t0, phase) = reference[k];
                let tq = 0.5 * (t0 + reference[k + 1].0);
                let x = sol.eval(tq).unwrap();
                let got = super::friction::output_at(&sys, sol, col, tq);
                let want = hand.force(phase, road(tq), &[x[0], x[1], x[2], x[3]]);
                assert!(
                    (got - want).abs() < 1e-6,
                    "sky {sky} {method} at {tq}: {got} vs {want}"
                );
            }
        }
    }
}

/// The Floquet multipliers of orbits on which the skyhook (the groundhook) holds its point,
/// against central differences of the period map: the saltation matrices at entry to the
/// held regime, at release, and at crossings straight through the surface are those of the
/// flow.
#[test]
fn floquet_multipliers_of_held_orbits_match_finite_differences() {
    for (sky, freq_hz) in [(true, 5.0), (false, 2.0)] {
        let spec = car(sky);
        let (err, orbit, sys) =
            super::friction::monodromy_against_differences(&spec, freq_hz, 0.04);
        let v = sys.description();
        let d = v
            .element_names()
            .iter()
            .position(|n| *n == "damper")
            .unwrap();
        let holds = (orbit.solution.events.iter())
            .filter(|e| v.regime_name(d, e.mode_after).starts_with("held"))
            .count();
        assert!(holds >= 1, "sky {sky}: the orbit never holds");
        assert!(
            err < 1e-6,
            "sky {sky} at {freq_hz} Hz ({holds} holds a period): monodromy vs finite differences {err:e}"
        );
        println!(
            "sky {sky}: {holds} holds a period, monodromy within {err:.1e} of finite differences"
        );
    }
}

/// A body with heave, pitch and roll can have three of its points held still, not four: the
/// full car with a skyhook at every corner is refused, naming the fourth; with three it
/// assembles.
#[test]
fn a_fourth_hook_point_on_a_rigid_body_is_refused_by_name() {
    let mut spec = presets::preset("full-car").unwrap();
    let dampers: Vec<usize> = (0..spec.elements.len())
        .filter(|&i| spec.elements[i].kind == ElementKind::Damper)
        .collect();
    assert_eq!(dampers.len(), 4);
    for (k, &i) in dampers.iter().enumerate() {
        let e = &mut spec.elements[i];
        e.kind = ElementKind::Skyhook;
        (e.slopes, e.breakpoints) = (None, None);
        (e.c_on, e.c_off) = (Some(C_ON), Some(C_OFF));
        let road = HarmonicRoad {
            amplitude: 0.01,
            freq_hz: 1.5,
        };
        let assembled = jounce::model::vehicle::assemble(&spec, road);
        if k < 3 {
            assert!(assembled.is_ok(), "{k} hooks: {:?}", assembled.err());
        } else {
            let err = assembled.unwrap_err().to_string();
            let name = &spec.elements[i].name;
            assert!(
                err.contains(&format!("`elements[{i}]`"))
                    && err.contains(&format!("skyhook `{name}` cannot hold its motion")),
                "{err}"
            );
        }
    }
}

impl Hand {
    /// The hand car with the controller sampled at `hz`: from rest (off) to `t_end`, the
    /// setting decided at every `k / hz` from the signs of the hook point's velocity and the
    /// rate there and held; every step ends at a sample, and the stops' and tyre's kinks inside
    /// a step are located by bisection. The instants at which the setting changes, each with
    /// the setting it takes, and the final state.
    fn sampled_reference(
        self,
        road: &dyn Fn(f64) -> f64,
        hz: f64,
        t_end: f64,
    ) -> (Vec<(f64, bool)>, [f64; 4]) {
        let h0: f64 = 1e-5;
        // The run starts at rest on a sample: the controller reads zero velocities, off.
        let (mut t, mut x, mut on) = (0.0, [0.0; 4], false);
        let mut k = 1.0;
        let mut log = Vec::new();
        let flow = |on: bool, t: f64, x: &[f64; 4]| {
            let c = if on { C_ON } else { C_OFF };
            let (ab, aw) = Self::accelerations(road(t), x, c * (x[2] - x[3]));
            [x[2], x[3], ab, aw]
        };
        let rk4 = |on: bool, t: f64, x: &[f64; 4], h: f64| rk4_step(|t, x| flow(on, t, x), t, x, h);
        let kinks = |t: f64, x: &[f64; 4]| {
            let defl = x[0] - x[1];
            [
                defl + 0.06,
                defl - 0.09,
                (MS + MU) * GRAV / 190e3 + road(t) - x[1],
            ]
        };
        while t < t_end {
            let sample = k / hz;
            let h = h0.min(sample - t).min(t_end - t);
            let s0 = kinks(t, &x);
            let crossed = |s: &[f64; 3]| (0..3).any(|i| s0[i] * s[i] < 0.0);
            let x1 = rk4(on, t, &x, h);
            let mut step = h;
            if crossed(&kinks(t + h, &x1)) {
                step = first_crossing(h, |mid| crossed(&kinks(t + mid, &rk4(on, t, &x, mid))));
            }
            x = rk4(on, t, &x, step);
            t = if step == sample - t { sample } else { t + step };
            // (a sample at the end of the run is past it, as for the code under test)
            if t == sample && t < t_end {
                let p = if self.sky { x[2] } else { x[3] };
                let now = if self.sky {
                    p * (x[2] - x[3]) > 0.0
                } else {
                    p * (x[2] - x[3]) < 0.0
                };
                if now != on {
                    log.push((t, now));
                    on = now;
                }
                k += 1.0;
            }
        }
        (log, x)
    }
}

/// The sampled controller (`quarter-car-skyhook-100hz`, and a groundhook sampled alike): the
/// setting changes at sample instants only, each exactly `k / hz` (the float the step ends
/// on), and where a hand-written car with a zero-order hold changes it; the final states
/// agree.
#[test]
fn a_sampled_controller_changes_its_setting_at_samples_as_a_hand_written_car_does() {
    let (amplitude, t_end, hz) = (0.04, 1.5, 100.0);
    for (sky, freq_hz) in [(true, 5.0), (false, 2.0)] {
        let w = 2.0 * std::f64::consts::PI * freq_hz;
        let road = move |t: f64| amplitude * (w * t).sin();
        let hand = Hand { sky };
        let mut spec = presets::preset("quarter-car-skyhook-100hz").unwrap();
        if !sky {
            spec.elements[1].kind = ElementKind::Groundhook;
        }
        let sys = Vehicle::<4>::system(&spec, HarmonicRoad { amplitude, freq_hz }).unwrap();
        let v = sys.description();
        assert_eq!(v.sample_rates(), &[hz]);
        let d = v
            .element_names()
            .iter()
            .position(|n| *n == "damper")
            .unwrap();
        let ivp = v.ivp_at_rest(t_end);
        let (reference, x_ref) = hand.sampled_reference(&road, hz, t_end);
        assert!(reference.len() >= 8, "sky {sky}: {reference:?}");
        for (method, sol) in super::friction::both(&sys, &ivp) {
            let setting = |m| v.regime_name(d, m).starts_with("on");
            let log: Vec<(f64, bool)> = (sol.events.iter())
                .filter(|e| setting(e.mode_before) != setting(e.mode_after))
                .map(|e| (e.t, setting(e.mode_after)))
                .collect();
            for (t, _) in &log {
                let k = (t * hz).round();
                assert_eq!(
                    *t,
                    k / hz,
                    "sky {sky} {method}: a setting changed at {t}, off the samples"
                );
            }
            assert_eq!(
                log.iter()
                    .map(|l| ((l.0 * hz).round() as u64, l.1))
                    .collect::<Vec<_>>(),
                reference
                    .iter()
                    .map(|l| ((l.0 * hz).round() as u64, l.1))
                    .collect::<Vec<_>>(),
                "sky {sky} {method}"
            );
            // every sample is an event (recorded where the setting stays), at its instant
            // `k / hz` exactly (the step ends there), and the one at the run's end is left
            // to a run that goes on from there
            let samples = (sol.events.iter())
                .filter(|e| (e.t * hz).round() / hz == e.t)
                .count();
            assert_eq!(samples, (t_end * hz) as usize - 1, "sky {sky} {method}");
            let err = (0..4)
                .map(|i| (sol.x_final[i] - x_ref[i]).abs())
                .fold(0.0, f64::max);
            assert!(
                err < 1e-9,
                "sky {sky} {method}: final state {err:e} from the hand car's"
            );
            println!(
                "sky {sky} {method}: {} setting changes at the hand car's samples, final state within {err:.1e}",
                log.len()
            );
        }
    }
}

/// A sampled controller is invariant under shifts by whole sample periods, and stays off at
/// rest: the bump met after 0.2033 s of rest and met 0.1 s (ten samples) later give one
/// response, shifted; before the bump every sample keeps the damper off.
#[test]
fn a_sampled_controller_is_invariant_under_whole_sample_shifts_and_off_at_rest() {
    use jounce::model::profile::Profile;
    use jounce::model::vehicle::{Road, Surface};
    let speed = 15.0;
    let mut spec = presets::preset("quarter-car-skyhook-100hz").unwrap();
    spec.speed = Some(speed);
    let x0 = 3.05;
    let shift = 0.1;
    let run = |x: f64, rk45: bool| {
        let road = Road::surface(Surface::Profile(Profile::bump(x, 0.5, 0.08).unwrap()));
        let sys = Vehicle::<4>::system(&spec, road).unwrap();
        let ivp = sys.description().ivp_at_rest(1.5);
        let opts = SolveOptions::default();
        let sol = if rk45 {
            solve(
                &sys,
                &mut Dopri5::new().tolerances(1e-12, 1e-14),
                &ivp,
                &opts,
            )
            .unwrap()
        } else {
            solve(&sys, &mut Exact::new(), &ivp, &opts).unwrap()
        };
        (sys, sol)
    };
    for rk45 in [false, true] {
        let (sys, a) = run(x0, rk45);
        let (_, b) = run(x0 + shift * speed, rk45);
        let v = sys.description();
        let d = v
            .element_names()
            .iter()
            .position(|n| *n == "damper")
            .unwrap();
        let t_bump = x0 / speed;
        for e in a.events.iter().filter(|e| e.t < t_bump) {
            assert!(
                v.regime_name(d, e.mode_after).starts_with("off"),
                "rk45 {rk45}: on at rest, t = {}",
                e.t
            );
        }
        let on: Vec<f64> = (a.events.iter())
            .filter(|e| v.regime_name(d, e.mode_after).starts_with("on"))
            .map(|e| e.t)
            .collect();
        assert!(!on.is_empty() && on[0] > t_bump, "rk45 {rk45}: {on:?}");
        let scale = (0..=400)
            .map(|k| a.eval(1.3 * k as f64 / 400.0).unwrap().amax())
            .fold(0.0, f64::max);
        let worst = (0..=400)
            .map(|k| {
                let t = 1.3 * k as f64 / 400.0;
                (a.eval(t).unwrap() - b.eval(t + shift).unwrap()).amax() / scale
            })
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "rk45 {rk45}: shifted by ten samples, {worst:e} apart"
        );
        let changes = |s: &jounce::Solution<jounce::model::vehicle::VehicleMode, 4>, lag: f64| {
            (s.events.iter())
                .filter(|e| e.t - lag < 1.3)
                .filter(|e| v.regime_name(d, e.mode_before) != v.regime_name(d, e.mode_after))
                .map(|e| (e.t - lag, v.regime_name(d, e.mode_after).to_string()))
                .collect::<Vec<_>>()
        };
        let (ca, cb) = (changes(&a, 0.0), changes(&b, shift));
        assert_eq!(
            ca.iter().map(|c| &c.1).collect::<Vec<_>>(),
            cb.iter().map(|c| &c.1).collect::<Vec<_>>(),
            "rk45 {rk45}"
        );
        for (p, q) in ca.iter().zip(&cb) {
            assert!(
                (p.0 - q.0).abs() < 1e-9,
                "rk45 {rk45}: {} at {} vs {}",
                p.1,
                p.0,
                q.0
            );
        }
        println!(
            "rk45 {rk45}: shifted by ten samples, within {worst:.1e}; first on at {:.4} s",
            on[0]
        );
    }
}

/// The steady state of the sampled controller is the long run's: every period ends on a
/// sample, which the next period takes at its start (the period map restarts at `t = 0`).
/// One run of 100 periods from the orbit's state stays on it; where the car from rest reaches
/// that orbit (4 and 5 Hz; at 10 Hz the run from rest reaches a coexisting orbit of twice
/// the period instead, and 20 and 25 Hz are checked from the orbit only), the state after
/// the transient has died out (below 1e-15) is the orbit's.
/// The monodromy against finite differences.
#[test]
fn the_sampled_controllers_steady_state_is_the_long_runs_limit() {
    let spec = presets::preset("quarter-car-skyhook-100hz").unwrap();
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    // roads whose orbits change the setting at the sample that ends each period
    for (freq_hz, from_rest) in [
        (4.0, true),
        (5.0, true),
        (10.0, false),
        (20.0, false),
        (25.0, false),
    ] {
        let (err, orbit, sys) =
            super::friction::monodromy_against_differences(&spec, freq_hz, 0.04);
        assert!(
            err < 1e-6,
            "{freq_hz} Hz: monodromy vs finite differences {err:e}"
        );
        let v = sys.description();
        let radius = (orbit.multipliers.iter())
            .map(|m| m.norm())
            .fold(0.0, f64::max);
        assert!(radius < 0.95, "{freq_hz} Hz: spectral radius {radius}");
        let stay = jounce::Ivp {
            t0: 0.0,
            t_end: 100.0 / freq_hz,
            x0: orbit.x0,
            mode: v.mode_at(0.0, &orbit.x0),
        };
        let on = solve(&sys, &mut Exact::new(), &stay, &opts).unwrap();
        let drift = (on.x_final - orbit.x0).amax() / orbit.x0.amax();
        assert!(
            drift < 1e-9,
            "{freq_hz} Hz: 100 periods from the orbit drift {drift:e}"
        );
        let mut gap = f64::NAN;
        if from_rest {
            let periods = (-35.0 / radius.ln()).ceil();
            let long = solve(
                &sys,
                &mut Exact::new(),
                &v.ivp_at_rest(periods / freq_hz),
                &opts,
            )
            .unwrap();
            gap = (long.x_final - orbit.x0).amax() / orbit.x0.amax();
            assert!(
                gap < 1e-9,
                "{freq_hz} Hz: the orbit's state is {gap:e} from the long run's after {periods} periods"
            );
        }
        println!(
            "sampled orbit at {freq_hz} Hz: drift {drift:.1e} in 100 periods, {gap:.1e} from the run from rest, monodromy within {err:.1e}, radius {radius:.4}"
        );
    }
}
