//! Filippov sliding in the engine ([`Filippov`]) for systems written by hand, each case
//! against a reference built apart from the code under test:
//! - the free decay of a Coulomb oscillator stated as two modes: its closed form (half cycles
//!   of `pi / w_n`, `2 F / k` of amplitude lost in each, stuck for good inside the band);
//! - the forced, damped Coulomb oscillator's stick–slip: every reversal, stick and release
//!   of a closed-form reference with its own sticking logic (slip phases solved as damped
//!   harmonic motion, sticks left where the needed holding force reaches the friction force),
//!   and Den Hartog's amplitude (1931) of its continuous motion;
//! - a sliding mode whose flow is not linear (the two modes' matrices differ): the closed
//!   form of its sliding phase and exit, under Dopri5 and RK4 (the exact integrator refuses
//!   it, naming the guard);
//! - a wrapped system that never slides: its runs bit for bit the unwrapped system's.

use std::f64::consts::PI;

use jounce::analysis::periodic::{PeriodicOptions, periodic_orbit};
use jounce::exact::Exact;
use jounce::integrators::{Dopri5, Rk4};
use jounce::model::declared::{Declared, GuardSpec, ModeSpec, ModeTable, Transition};
use jounce::model::filippov::{SLIDE_EXIT_FROM, SLIDE_EXIT_TO};
use jounce::model::{
    Direction, EventAction, ExpPolyTerm, Filippov, FilippovMode, Forcing, HybridSystem,
    LinearGuard, PiecewiseLinear, State,
};
use jounce::nalgebra::{Matrix2, Vector2};
use jounce::{Ivp, Solution, SolveOptions, StopReason, solve};

type Table = Declared<ModeTable<2>, 2>;

/// `m x'' + c x' + k x = p sin(w t) - F sign(x')` as two modes, `slip+` (0, `x' > 0`) and
/// `slip-` (1), each watching the rate `v` for the reversal into the other.
fn coulomb(m: f64, c: f64, k: f64, force: f64, p: f64, w: f64) -> Table {
    coulomb_drives(m, c, k, force, w, &[p], None)
}

/// As [`coulomb`] with the drive amplitudes `drives` in turn, the second from the time
/// event `t1` on (guard `t1`): modes `2 i` (`slip+`) and `2 i + 1` (`slip-`) under drive `i`.
fn coulomb_drives(
    m: f64,
    c: f64,
    k: f64,
    force: f64,
    w: f64,
    drives: &[f64],
    t1: Option<f64>,
) -> Table {
    let mode = |i: usize, sigma: f64| {
        let mut forcing =
            Forcing::none().with(ExpPolyTerm::constant(Vector2::new(0.0, -sigma * force / m)));
        if drives[i] != 0.0 {
            forcing = forcing.with(ExpPolyTerm::sin(w, Vector2::new(0.0, drives[i] / m)));
        }
        let (direction, across) = if sigma > 0.0 {
            (Direction::Falling, 2 * i + 1)
        } else {
            (Direction::Rising, 2 * i)
        };
        let spec = ModeSpec::new(Matrix2::new(0.0, 1.0, -k / m, -c / m), forcing).guard(
            0,
            GuardSpec {
                guard: LinearGuard::component(1),
                direction,
                action: Transition::to(across),
            },
        );
        match t1 {
            Some(t1) if i == 0 => spec.guard(
                1,
                GuardSpec {
                    guard: LinearGuard::at_time(t1),
                    direction: Direction::Rising,
                    action: Transition::to(if sigma > 0.0 { 2 } else { 3 }),
                },
            ),
            _ => spec,
        }
    };
    let modes = (0..drives.len())
        .flat_map(|i| {
            [
                (format!("slip+{i}"), mode(i, 1.0)),
                (format!("slip-{i}"), mode(i, -1.0)),
            ]
        })
        .collect();
    let guards = if t1.is_some() {
        vec!["v".into(), "t1".into()]
    } else {
        vec!["v".into()]
    };
    Declared::new(ModeTable::new(modes, guards).unwrap()).unwrap()
}

/// The run of `ivp` under the exact integrator, Dopri5 at rtol 1e-12 and RK4 at `h`, with the
/// bound on event instants each is held to against a reference accurate to rounding.
fn three<S: PiecewiseLinear<2>>(
    sys: &S,
    ivp: &Ivp<S::Mode, 2>,
    h: f64,
) -> Vec<(&'static str, Solution<S::Mode, 2>, f64)> {
    let opts = SolveOptions::default();
    vec![
        (
            "exact",
            solve(sys, &mut Exact::new(), ivp, &opts).unwrap(),
            1e-12,
        ),
        (
            "rk45",
            solve(sys, &mut Dopri5::new().tolerances(1e-12, 1e-14), ivp, &opts).unwrap(),
            1e-10,
        ),
        (
            "rk4",
            solve(sys, &mut Rk4::new(h), ivp, &opts).unwrap(),
            1e-9,
        ),
    ]
}

/// Released from rest at `x0 = 1.0` inside no band: each half cycle is the undamped
/// oscillator about `-+F/k` (pi / w_n long, ending at the mirror point), until a turning
/// point with `k |x| <= F`, where the mass sticks for good.
#[test]
fn a_coulomb_oscillator_in_two_modes_decays_and_sticks_as_its_closed_form_says() {
    let (m, k, force): (f64, f64, f64) = (1.3, 7.0, 0.9);
    let x0 = 1.0;
    let wn = (k / m).sqrt();
    // the closed form: the turning points, and the half cycle the mass stops at
    let band = force / k;
    let mut turns: Vec<f64> = vec![x0];
    while turns.last().unwrap().abs() > band {
        let x: f64 = *turns.last().unwrap();
        turns.push(-x + 2.0 * band * x.signum());
    }
    let halves = turns.len() - 1;
    assert!(halves >= 3, "{turns:?}");
    let t_stick = halves as f64 * PI / wn;
    let t_end = t_stick + 5.0;
    let sys = Filippov::new(coulomb(m, 0.0, k, force, 0.0, 1.0));
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0: State::<2>::new(x0, 0.0),
        mode: FilippovMode::Mode(0),
    };
    for (name, sol, tol) in three(&sys, &ivp, 1e-3) {
        assert_eq!(sol.stop, StopReason::Finished, "{name}");
        assert_eq!(sol.events.len(), halves, "{name}: {:?}", sol.events);
        for (i, e) in sol.events.iter().enumerate() {
            let t_ref = (i + 1) as f64 * PI / wn;
            assert!(
                (e.t - t_ref).abs() < tol * 10.0,
                "{name}: event {i} at {} vs {t_ref}",
                e.t
            );
            assert!(
                (e.state_before[0] - turns[i + 1]).abs() < tol * 10.0,
                "{name}: turning point {i}: {} vs {}",
                e.state_before[0],
                turns[i + 1]
            );
            let sticks = matches!(e.mode_after, FilippovMode::Sliding { .. });
            assert_eq!(sticks, i + 1 == halves, "{name}: event {i}: {e:?}");
        }
        // stuck from there on: the state does not move
        assert!(matches!(
            sol.mode_final,
            FilippovMode::Sliding { guard: 0, .. }
        ));
        assert!(
            (sol.x_final[0] - turns[halves]).abs() < tol * 10.0 && sol.x_final[1].abs() < tol,
            "{name}: {:?} vs {}",
            sol.x_final,
            turns[halves]
        );
        let mid = sol.eval(0.5 * (t_stick + t_end)).unwrap();
        assert!((mid - sol.x_final).amax() < 1e-12, "{name}: {mid:?}");
    }
}

/// The same system without the wrapper cannot go on at the stick: the run ends early (the
/// behaviour the wrapper replaces).
#[test]
fn without_the_wrapper_the_same_oscillator_stops_at_its_stick() {
    let sys = coulomb(1.3, 0.0, 7.0, 0.9, 0.0, 1.0);
    let ivp = Ivp {
        t0: 0.0,
        t_end: 20.0,
        x0: State::<2>::new(1.0, 0.0),
        mode: 0,
    };
    let sol = solve(&sys, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    assert!(!sol.stop.is_requested(), "{:?}", sol.stop);
    assert!(sol.t_final < 20.0);
}

/// What happens at an event of the reference: a reversal, a stick, a release, or the drive's
/// change.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Reverse,
    Stick,
    Release,
    Drive,
}

/// Parameters of the forced, damped Coulomb oscillator.
#[derive(Clone, Copy)]
struct Forced {
    m: f64,
    c: f64,
    k: f64,
    force: f64,
    p: f64,
    w: f64,
    /// The drive's amplitude from `t1` on.
    p2: f64,
    t1: f64,
}

impl Forced {
    /// A drive of amplitude `p` throughout.
    fn new(m: f64, c: f64, k: f64, force: f64, p: f64, w: f64) -> Self {
        let (p2, t1) = (p, f64::INFINITY);
        Forced {
            m,
            c,
            k,
            force,
            p,
            w,
            p2,
            t1,
        }
    }

    /// The drive's amplitude on a phase that starts at `t0` (the change belongs to the
    /// phase after it).
    fn drive(&self, t0: f64) -> f64 {
        if t0 < self.t1 { self.p } else { self.p2 }
    }

    /// The holding force the ground would need at `t` to keep the mass still at `x`, under
    /// the drive of amplitude `p`.
    fn needed(&self, p: f64, t: f64, x: f64) -> f64 {
        p * (self.w * t).sin() - self.k * x
    }

    /// Slipping in direction `sigma` from `(t0, x0, v0)`: `(x, v)` at `t`, in closed form
    /// (the steady response to the forcing plus the damped free motion).
    fn slip(&self, sigma: f64, (t0, x0, v0): (f64, f64, f64), t: f64) -> (f64, f64) {
        let Forced {
            m, c, k, force, w, ..
        } = *self;
        let p = self.drive(t0);
        let z = jounce::nalgebra::Complex::new(p, 0.0)
            / jounce::nalgebra::Complex::new(k - m * w * w, c * w);
        let part = |t: f64| {
            let e = jounce::nalgebra::Complex::from_polar(1.0, w * t);
            let x = (z * e).im - sigma * force / k;
            let v = (z * e * jounce::nalgebra::Complex::new(0.0, w)).im;
            (x, v)
        };
        let a = c / (2.0 * m);
        let wd = (k / m - a * a).sqrt();
        let (xp0, vp0) = part(t0);
        let ca = x0 - xp0;
        let cb = (v0 - vp0 + a * ca) / wd;
        let tau = t - t0;
        let (s, co, e) = ((wd * tau).sin(), (wd * tau).cos(), (-a * tau).exp());
        let (xp, vp) = part(t);
        (
            xp + e * (ca * co + cb * s),
            vp + e * ((-a * ca + wd * cb) * co + (-a * cb - wd * ca) * s),
        )
    }

    /// The first `t` in `(t0, t_end)` where `f` changes from positive to not positive,
    /// bracketed on steps of `h` and bisected to rounding.
    fn first_drop(f: impl Fn(f64) -> f64, t0: f64, t_end: f64, h: f64) -> Option<f64> {
        let mut a = t0 + 1e-9;
        while a < t_end {
            let b = (a + h).min(t_end);
            if f(a) > 0.0 && f(b) <= 0.0 {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if f(mid) > 0.0 { lo = mid } else { hi = mid }
                }
                return Some(hi);
            }
            a = b;
        }
        None
    }

    /// The reference's events up to `t_end` from rest at the origin at `t = 0` (inside the
    /// band: stuck), with the direction of motion after each (0: stuck).
    fn reference(&self, t_end: f64) -> Vec<(f64, Kind, f64)> {
        let mut out = Vec::new();
        let (mut t, mut x, mut v) = (0.0, 0.0, 0.0);
        let mut sigma = 0.0; // 0: stuck
        let scan = 1e-3;
        loop {
            // to the next of the end and the drive's change
            let until = if t < self.t1 {
                self.t1.min(t_end)
            } else {
                t_end
            };
            let p = self.drive(t);
            let found = if sigma == 0.0 {
                // stuck at x until the needed force reaches the friction force
                Self::first_drop(|s| self.force - self.needed(p, s, x).abs(), t, until, scan)
            } else {
                Self::first_drop(|s| sigma * self.slip(sigma, (t, x, v), s).1, t, until, scan)
            };
            let Some(t_next) = found else {
                if until == t_end {
                    return out;
                }
                // the drive changes: slipping on, or stuck unless the new drive breaks away
                if sigma != 0.0 {
                    (x, v) = self.slip(sigma, (t, x, v), until);
                }
                t = until;
                let n = self.needed(self.p2, t, x);
                if sigma == 0.0 && n.abs() > self.force {
                    sigma = n.signum();
                }
                out.push((t, Kind::Drive, sigma));
                continue;
            };
            if sigma == 0.0 {
                t = t_next;
                sigma = self.needed(p, t, x).signum();
                out.push((t, Kind::Release, sigma));
            } else {
                x = self.slip(sigma, (t, x, v), t_next).0;
                (t, v) = (t_next, 0.0);
                let n = self.needed(p, t, x);
                if n.abs() < self.force {
                    sigma = 0.0;
                    out.push((t, Kind::Stick, 0.0));
                } else {
                    sigma = n.signum();
                    out.push((t, Kind::Reverse, sigma));
                }
            }
        }
    }
}

/// The kind of a run's event; `drive`: the id of the drive's time event, if any.
fn kind_of<M: Copy>(e: &jounce::Event<FilippovMode<M>, 2>, drive: Option<usize>) -> Kind {
    if drive.is_some_and(|g| e.guards.contains(&g)) {
        return Kind::Drive;
    }
    match (e.mode_before, e.mode_after) {
        (_, FilippovMode::Sliding { .. }) => Kind::Stick,
        (FilippovMode::Sliding { .. }, _) => Kind::Release,
        _ => Kind::Reverse,
    }
}

/// Driven well below its natural frequency with a friction force 40 % of the drive, the
/// damped oscillator sticks near every reversal of the drive and slips between; driven
/// faster (a quarter to a half of its natural frequency) with less friction, some of its
/// reversals do not stick. Each of the
/// reference's reversals, sticks and releases is an event at the same instant, into the same
/// direction of motion, under every integrator; while stuck the mass does not move.
#[test]
fn the_forced_coulomb_oscillator_sticks_and_slips_where_its_closed_form_does() {
    let mut kinds = [0usize; 3];
    for (w, force) in [(1.5, 4.0), (2.5, 1.5), (3.0, 2.5)] {
        let f = Forced::new(1.0, 0.8, 40.0, force, 10.0, w);
        let t_end = 13.0;
        let reference = f.reference(t_end);
        for r in &reference {
            kinds[r.1 as usize] += 1;
        }
        assert!(
            reference.iter().filter(|r| r.1 == Kind::Stick).count() >= 3,
            "{reference:?}"
        );
        check_stick_slip(f, t_end, &reference);
    }
    assert!(
        kinds.iter().all(|&n| n >= 3),
        "reversals, sticks, releases: {kinds:?}"
    );
}

/// The drive's amplitude changes by a time event while the mass is stuck (a switch of
/// another guard while sliding): with a stronger drive it breaks away at once, in the
/// direction the new holding force needs; with a drive changed a little it stays stuck and
/// leaves when the new drive's holding force reaches the friction force; and a change while
/// it slips changes nothing else. Each case against the closed-form reference.
#[test]
fn a_drive_changed_while_stuck_breaks_away_or_holds_as_the_closed_form_says() {
    let base = Forced::new(1.0, 0.8, 40.0, 4.0, 10.0, 1.5);
    let t_end = 8.0;
    let plain = base.reference(t_end);
    // the middle of the second stick, and the middle of the slip after it
    let sticks: Vec<usize> = (0..plain.len())
        .filter(|&i| plain[i].1 == Kind::Stick)
        .collect();
    let i = sticks[1];
    let t_stuck = 0.5 * (plain[i].0 + plain[i + 1].0);
    let t_slipping = 0.5 * (plain[i + 1].0 + plain[i + 2].0);
    let mut seen = Vec::new();
    for (t1, p2) in [(t_stuck, 30.0), (t_stuck, 10.01), (t_slipping, 12.0)] {
        let f = Forced { p2, t1, ..base };
        let reference = f.reference(t_end);
        let change = reference.iter().find(|r| r.1 == Kind::Drive).unwrap();
        seen.push(change.2);
        check_stick_slip(f, t_end, &reference);
    }
    // the three branches were taken: broke away, held on, slipped through
    assert!(
        seen[0] != 0.0 && seen[1] == 0.0 && seen[2] != 0.0,
        "{seen:?}"
    );
}

fn check_stick_slip(f: Forced, t_end: f64, reference: &[(f64, Kind, f64)]) {
    let sys = Filippov::new(if f.t1.is_finite() {
        coulomb_drives(f.m, f.c, f.k, f.force, f.w, &[f.p, f.p2], Some(f.t1))
    } else {
        coulomb(f.m, f.c, f.k, f.force, f.p, f.w)
    });
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0: State::<2>::zeros(),
        mode: FilippovMode::Mode(0),
    };
    let drive = f.t1.is_finite().then_some(1);
    for (name, sol, tol) in three(&sys, &ivp, 1e-3) {
        assert_eq!(sol.stop, StopReason::Finished, "{name}");
        assert!(
            matches!(sol.mode0, FilippovMode::Sliding { .. }),
            "{name}: starts stuck, {:?}",
            sol.mode0
        );
        assert_eq!(
            sol.events.len(),
            reference.len(),
            "{name}: {:?}",
            sol.events
        );
        let mut worst: f64 = 0.0;
        for (e, &(t, kind, sigma)) in sol.events.iter().zip(reference) {
            assert_eq!(kind_of(e, drive), kind, "{name}: at {t}");
            worst = worst.max((e.t - t).abs());
            match e.mode_after {
                FilippovMode::Mode(m) => {
                    assert_eq!(m % 2, if sigma > 0.0 { 0 } else { 1 }, "{name}: at {t}");
                    assert_eq!(m / 2, usize::from(e.t >= f.t1), "{name}: at {t}");
                }
                FilippovMode::Sliding { from, .. } => {
                    assert_eq!(sigma, 0.0, "{name}: at {t}, {from}")
                }
            }
            let names: Vec<String> = e.guards.iter().map(|&g| sys.guard_name(g)).collect();
            let expected = match (kind, e.mode_before) {
                (Kind::Release, FilippovMode::Sliding { from, .. }) => {
                    if e.mode_after == FilippovMode::Mode(from) {
                        SLIDE_EXIT_FROM
                    } else {
                        SLIDE_EXIT_TO
                    }
                }
                (Kind::Drive, _) => "t1",
                _ => "v",
            };
            assert_eq!(names, [expected], "{name}: at {t}");
        }
        assert!(worst < tol, "{name}: event instants off by {worst:e}");
        // stuck between a stick and the release after it: the state stays put
        for pair in sol.events.windows(2) {
            if kind_of(&pair[0], drive) == Kind::Stick {
                let (a, b) = (pair[0].t, pair[1].t);
                let x_stick = pair[0].state_after;
                for i in 1..8 {
                    let x = sol.eval(a + (b - a) * i as f64 / 8.0).unwrap();
                    assert!(
                        (x[0] - x_stick[0]).abs() < tol && x[1].abs() < tol,
                        "{name}: {x:?} while stuck at {x_stick:?}"
                    );
                }
            }
        }
    }
}

/// Den Hartog's amplitude of continuous motion (two stops a cycle, no sticking), for the
/// periodic orbit of the two-mode system found by the steady-state search through the
/// wrapper: the same closed form the friction element is held to.
#[test]
fn the_wrapped_oscillators_orbit_has_den_hartogs_amplitude() {
    let (m, k, p): (f64, f64, f64) = (1.5, 600.0, 6.0);
    let wn = (k / m).sqrt();
    for (r, force) in [(0.6, 0.2 * p), (0.8, 0.3 * p), (1.6, 0.3 * p)] {
        let w = r * wn;
        let sys = Filippov::new(coulomb(m, 0.0, k, force, p, w));
        let x0 = State::<2>::zeros();
        let orbit = periodic_orbit(
            &sys,
            2.0 * PI / w,
            x0,
            FilippovMode::Mode(0),
            &PeriodicOptions::default(),
        )
        .unwrap();
        let sol = &orbit.solution;
        assert_eq!(sol.events.len(), 2, "r = {r}: two stops a period");
        assert!(
            sol.events
                .iter()
                .all(|e| !matches!(e.mode_after, FilippovMode::Sliding { .. })),
            "r = {r}: continuous motion does not stick"
        );
        let x_max = (sol.events.iter())
            .map(|e| e.state_before[0].abs())
            .fold(0.0, f64::max);
        let x_ref = super::friction::den_hartog(k, p, force, r);
        assert!(
            (x_max - x_ref).abs() < 1e-10 * x_ref,
            "r = {r}: {x_max} vs Den Hartog {x_ref}"
        );
    }
}

/// The Floquet multipliers of a sticking orbit (the drive of the stick–slip test) against
/// central differences of the period map run through the wrapper.
#[test]
fn floquet_multipliers_of_a_wrapped_sticking_orbit_match_finite_differences() {
    let f = Forced::new(1.0, 0.8, 40.0, 4.0, 10.0, 1.5);
    let sys = Filippov::new(coulomb(f.m, f.c, f.k, f.force, f.p, f.w));
    let period = 2.0 * PI / f.w;
    let orbit = periodic_orbit(
        &sys,
        period,
        State::<2>::zeros(),
        FilippovMode::Mode(0),
        &PeriodicOptions::default(),
    )
    .unwrap();
    assert!(
        (orbit.solution.events.iter())
            .any(|e| matches!(e.mode_after, FilippovMode::Sliding { .. })),
        "the orbit sticks"
    );
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let map = |x: State<2>| {
        let ivp = Ivp {
            t0: 0.0,
            t_end: period,
            x0: x,
            mode: orbit.mode0,
        };
        let s = solve(&sys, &mut Exact::new(), &ivp, &opts).unwrap();
        (s.x_final, s.events.len())
    };
    let n = orbit.solution.events.len();
    let mut fd = jounce::nalgebra::SMatrix::<f64, 2, 2>::zeros();
    for j in 0..2 {
        let h = 1e-7 * orbit.x0.amax().max(1e-3);
        let (mut a, mut b) = (orbit.x0, orbit.x0);
        a[j] += h;
        b[j] -= h;
        let ((pa, na), (pb, nb)) = (map(a), map(b));
        assert_eq!((na, nb), (n, n), "the events changed");
        fd.set_column(j, &((pa - pb) / (2.0 * h)));
    }
    let err = (orbit.monodromy - fd).amax() / fd.amax().max(1e-300);
    assert!(err < 1e-6, "{err:e}: {} vs {fd}", orbit.monodromy);
}

/// A plain hybrid system (no `guard_rate`: rates by differences) whose sliding flow is not
/// linear: `x < 0`: `(x', y') = (1 - y, 1)`; `x > 0`: `(-1, 3)`. On `x = 0` the weight of the
/// right-hand flow is `(1 - y) / (2 - y)`, so `y' = (4 - 3y) / (2 - y)` and the slide ends
/// back on the left where `1 - y` reaches zero: at `y = 1`,
/// `t_exit = t_in + (1 - y_in) / 3 + (2 / 9) ln(4 - 3 y_in)`.
struct Curved;

impl HybridSystem<2> for Curved {
    type Mode = bool;
    fn flow(&self, right: bool, _t: f64, s: &State<2>) -> State<2> {
        if right {
            State::<2>::new(-1.0, 3.0)
        } else {
            State::<2>::new(1.0 - s[1], 1.0)
        }
    }
    fn guard_count(&self) -> usize {
        1
    }
    fn guard_direction(&self, right: bool, _g: usize) -> Option<Direction> {
        Some(if right {
            Direction::Falling
        } else {
            Direction::Rising
        })
    }
    fn guard(&self, _right: bool, _g: usize, _t: f64, s: &State<2>) -> f64 {
        s[0]
    }
    fn on_event(&self, right: bool, _g: usize, _t: f64, s: &State<2>) -> EventAction<bool, 2> {
        EventAction::Switch {
            mode: !right,
            state: *s,
        }
    }
}

/// The same system as a mode table (for the exact integrator's refusal).
fn curved_table() -> Table {
    let left = ModeSpec::new(
        Matrix2::new(0.0, -1.0, 0.0, 0.0),
        Forcing::none().with(ExpPolyTerm::constant(Vector2::new(1.0, 1.0))),
    );
    let right = ModeSpec::new(
        Matrix2::zeros(),
        Forcing::none().with(ExpPolyTerm::constant(Vector2::new(-1.0, 3.0))),
    );
    let watch = |direction, to| GuardSpec {
        guard: LinearGuard::component(0),
        direction,
        action: Transition::to(to),
    };
    let table = ModeTable::new(
        vec![
            ("left".into(), left.guard(0, watch(Direction::Rising, 1))),
            ("right".into(), right.guard(0, watch(Direction::Falling, 0))),
        ],
        vec!["x".into()],
    )
    .unwrap();
    Declared::new(table).unwrap()
}

#[test]
fn a_sliding_mode_that_is_not_linear_follows_its_closed_form_under_dopri5_and_rk4() {
    // from (-0.3, 0) on the left: x = -0.3 + t - t^2 / 2 reaches 0 at t = 1 - sqrt(0.4)
    let t_in = 1.0 - 0.4f64.sqrt();
    let y_in = t_in;
    let t_exit = t_in + (1.0 - y_in) / 3.0 + (2.0 / 9.0) * (4.0 - 3.0 * y_in).ln();
    let t_end = 2.0;
    // after the exit, on the left again with y = 1 + (t - t_exit): x = -(t - t_exit)^2 / 2
    let x_end = State::<2>::new(-(t_end - t_exit).powi(2) / 2.0, 1.0 + (t_end - t_exit));
    let x0 = State::<2>::new(-0.3, 0.0);
    let check = |name: &str, events: Vec<(f64, bool, bool)>, x_final: State<2>, tol: f64| {
        assert_eq!(events.len(), 2, "{name}: {events:?}");
        let (t0, into_slide, _) = events[0];
        let (t1, _, out_of_slide) = events[1];
        assert!(into_slide && out_of_slide, "{name}: {events:?}");
        assert!((t0 - t_in).abs() < tol, "{name}: entry {t0} vs {t_in}");
        assert!((t1 - t_exit).abs() < tol, "{name}: exit {t1} vs {t_exit}");
        assert!(
            (x_final - x_end).amax() < tol,
            "{name}: {x_final:?} vs {x_end:?}"
        );
    };
    let opts = SolveOptions::default();
    let plain = Filippov::new(Curved);
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0,
        mode: FilippovMode::Mode(false),
    };
    let summary = |sol: &Solution<FilippovMode<bool>, 2>| {
        let events = (sol.events.iter())
            .map(|e| {
                (
                    e.t,
                    matches!(e.mode_after, FilippovMode::Sliding { .. }),
                    e.mode_after == FilippovMode::Mode(false),
                )
            })
            .collect();
        (events, sol.x_final)
    };
    for (name, sol, tol) in [
        (
            "rk45",
            solve(
                &plain,
                &mut Dopri5::new().tolerances(1e-12, 1e-14),
                &ivp,
                &opts,
            )
            .unwrap(),
            1e-11,
        ),
        (
            "rk4",
            solve(&plain, &mut Rk4::new(1e-3), &ivp, &opts).unwrap(),
            1e-10,
        ),
    ] {
        assert_eq!(sol.stop, StopReason::Finished, "{name}");
        // on the surface while sliding
        for i in 1..8 {
            let t = t_in + (t_exit - t_in) * i as f64 / 8.0;
            let x = sol.eval(t).unwrap();
            assert!(x[0].abs() < tol, "{name}: x = {} at {t}", x[0]);
        }
        let (events, x_final) = summary(&sol);
        check(name, events, x_final, tol);
    }
    // the table: the same under Dopri5 (exact guard rates), refused by the exact integrator
    let table = Filippov::new(curved_table());
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0,
        mode: FilippovMode::Mode(0),
    };
    let sol = solve(
        &table,
        &mut Dopri5::new().tolerances(1e-12, 1e-14),
        &ivp,
        &opts,
    )
    .unwrap();
    let events = (sol.events.iter())
        .map(|e| {
            (
                e.t,
                matches!(e.mode_after, FilippovMode::Sliding { .. }),
                e.mode_after == FilippovMode::Mode(0),
            )
        })
        .collect();
    check("table rk45", events, sol.x_final, 1e-11);
    // (modes without a time scale of their own: the scan step given)
    let mut exact = Exact::new().scan_step(jounce::exact::ScanStep::Fixed(0.05));
    let err = solve(&table, &mut exact, &ivp, &opts)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("sliding on guard `x`")
            && err.contains("matrices differ")
            && err.contains("Dopri5"),
        "{err}"
    );
}

/// A wrapped system that never meets a sliding surface (a mass on a spring with a damper
/// stiffer in rebound: the damper's force is continuous where its rate changes sign) runs
/// as the unwrapped one, event for event and bit for bit, under every integrator.
#[test]
fn a_wrapped_system_that_never_slides_runs_bit_for_bit_as_the_unwrapped_one() {
    let (m, k, w) = (1.0, 40.0, 4.3);
    let mode = |c: f64, to: usize, direction| {
        ModeSpec::new(
            Matrix2::new(0.0, 1.0, -k / m, -c / m),
            Forcing::none().with(ExpPolyTerm::sin(w, Vector2::new(0.0, 3.0))),
        )
        .guard(
            0,
            GuardSpec {
                guard: LinearGuard::component(1),
                direction,
                action: Transition::to(to),
            },
        )
    };
    let table = ModeTable::new(
        vec![
            ("rebound".into(), mode(3.0, 1, Direction::Falling)),
            ("bump".into(), mode(0.7, 0, Direction::Rising)),
        ],
        vec!["v".into()],
    )
    .unwrap();
    let plain = Declared::new(table).unwrap();
    let wrapped = Filippov::new(Declared::new(plain.description().clone()).unwrap());
    let x0 = State::<2>::new(0.05, 0.0);
    let opts = SolveOptions::default();
    let runs = |i: usize| {
        let ivp_p = Ivp {
            t0: 0.0,
            t_end: 10.0,
            x0,
            mode: 0,
        };
        let ivp_w = Ivp {
            t0: 0.0,
            t_end: 10.0,
            x0,
            mode: FilippovMode::Mode(0),
        };
        match i {
            0 => (
                solve(&plain, &mut Exact::new(), &ivp_p, &opts).unwrap(),
                solve(&wrapped, &mut Exact::new(), &ivp_w, &opts).unwrap(),
            ),
            1 => (
                solve(&plain, &mut Dopri5::new(), &ivp_p, &opts).unwrap(),
                solve(&wrapped, &mut Dopri5::new(), &ivp_w, &opts).unwrap(),
            ),
            _ => (
                solve(&plain, &mut Rk4::new(1e-3), &ivp_p, &opts).unwrap(),
                solve(&wrapped, &mut Rk4::new(1e-3), &ivp_w, &opts).unwrap(),
            ),
        }
    };
    for i in 0..3 {
        let (p, q) = runs(i);
        assert!(p.events.len() >= 10, "{}", p.events.len());
        assert_eq!(p.events.len(), q.events.len(), "run {i}");
        for (a, b) in p.events.iter().zip(&q.events) {
            assert_eq!(a.t.to_bits(), b.t.to_bits(), "run {i}");
            assert_eq!(a.state_after, b.state_after, "run {i}");
            assert_eq!(FilippovMode::Mode(a.mode_after), b.mode_after, "run {i}");
        }
        assert_eq!(p.x_final, q.x_final, "run {i}");
        assert_eq!(p.stats.accepted_steps, q.stats.accepted_steps, "run {i}");
    }
}

/// The same drive met one period later (from rest at `t0 = 2 pi / w`) gives the same
/// sticks, slips and releases shifted by the period, under every integrator.
#[test]
fn the_stick_slip_response_is_the_same_one_drive_period_later() {
    let f = Forced::new(1.0, 0.8, 40.0, 4.0, 10.0, 1.5);
    let sys = Filippov::new(coulomb(f.m, f.c, f.k, f.force, f.p, f.w));
    let period = 2.0 * PI / f.w;
    let ivp = |t0: f64| Ivp {
        t0,
        t_end: t0 + 13.0,
        x0: State::<2>::zeros(),
        mode: FilippovMode::Mode(0),
    };
    for ((name, now, tol), (_, later, _)) in
        three(&sys, &ivp(0.0), 1e-3)
            .into_iter()
            .zip(three(&sys, &ivp(period), 1e-3))
    {
        assert_eq!(now.events.len(), later.events.len(), "{name}");
        assert!(now.events.len() >= 10, "{name}: {}", now.events.len());
        for (a, b) in now.events.iter().zip(&later.events) {
            assert_eq!(a.mode_after, b.mode_after, "{name}: at {}", a.t);
            assert!(
                (b.t - period - a.t).abs() < tol,
                "{name}: {} vs {}",
                b.t - period,
                a.t
            );
        }
        assert!((now.x_final - later.x_final).amax() < tol, "{name}");
    }
}
