//! One harness: every integrator against every reference model of `model::testbed`, each
//! checked against its closed form (event instants, states between events, the accumulation
//! point). The reference's length comes from the closed form, never from the run.

use jounce::exact::{Exact, ScanStep};
use jounce::integrators::{Dopri5, Integrator, Rk4};
use jounce::model::testbed::{AsymmetricOscillator, BouncingBall, ClosedForm};
use jounce::{Ivp, SolveOptions, StopReason, solve};

/// How close an integrator must come to the closed form, and why.
struct Tolerance {
    /// On event instants \[s\].
    time: f64,
    /// On states between events (max norm).
    state: f64,
}

fn check<S, I>(model: &S, mut integrator: I, t_end: f64, tol: &Tolerance)
where
    S: ClosedForm<2>,
    I: Integrator<S, 2>,
{
    let (x0, mode) = model.start();
    let ivp = Ivp {
        t0: 0.0,
        t_end,
        x0,
        mode,
    };
    let name = integrator.name();
    let sol = solve(model, &mut integrator, &ivp, &SolveOptions::default())
        .unwrap_or_else(|e| panic!("{} / {name}: {e}", model.name()));
    let r = model.reference(t_end);
    assert!(!r.event_times.is_empty());
    if r.complete {
        assert_eq!(
            sol.events.len(),
            r.event_times.len(),
            "{} / {name}: event count",
            model.name()
        );
        assert_eq!(sol.stop, StopReason::Finished);
    } else {
        assert!(
            sol.events.len() >= r.event_times.len(),
            "{} / {name}: {} events, closed form has {} before the accumulation",
            model.name(),
            sol.events.len(),
            r.event_times.len()
        );
    }
    let mut worst_t: f64 = 0.0;
    for (e, t) in sol.events.iter().zip(&r.event_times) {
        worst_t = worst_t.max((e.t - t).abs());
    }
    let mut worst_x: f64 = 0.0;
    for (t, x) in &r.states {
        worst_x = worst_x.max((sol.eval(*t).unwrap() - x).amax());
    }
    println!(
        "{:<22} {name:<7} events {:>4}  max |dt| {worst_t:.1e} s  max |dx| {worst_x:.1e}",
        model.name(),
        sol.events.len()
    );
    assert!(
        worst_t <= tol.time,
        "{} / {name}: {worst_t:e}",
        model.name()
    );
    assert!(
        worst_x <= tol.state,
        "{} / {name}: {worst_x:e}",
        model.name()
    );
    if let Some(t_acc) = r.accumulation {
        match sol.stop {
            StopReason::Zeno { accumulation, .. } => assert!(
                (accumulation - t_acc).abs() <= 1e3 * tol.time.max(1e-12),
                "{} / {name}: accumulation {accumulation} vs {t_acc}",
                model.name()
            ),
            other => panic!(
                "{} / {name}: expected a Zeno stop, got {other:?}",
                model.name()
            ),
        }
    }
}

/// Dopri5 at rtol 1e-10: global errors of ~1e-9 over these spans.
const DOPRI5: Tolerance = Tolerance {
    time: 1e-8,
    state: 1e-8,
};
/// RK4 at h = 1e-3 on Hermite dense output (3rd order between steps): ~h^4 = 1e-12 per unit
/// time at the nodes, ~h^3/100 between them.
const RK4: Tolerance = Tolerance {
    time: 1e-8,
    state: 1e-7,
};
/// The closed form itself: rounding only.
const EXACT: Tolerance = Tolerance {
    time: 1e-12,
    state: 1e-12,
};

fn every_integrator<S: ClosedForm<2>>(model: &S, t_end: f64, auto_scan: bool) {
    check(
        model,
        Dopri5::new().tolerances(1e-10, 1e-12),
        t_end,
        &DOPRI5,
    );
    check(model, Rk4::new(1e-3), t_end, &RK4);
    check(
        model,
        Exact::new().scan_step(ScanStep::Fixed(0.05)),
        t_end,
        &EXACT,
    );
    if auto_scan {
        check(model, Exact::new(), t_end, &EXACT);
    }
}

#[test]
fn every_integrator_on_every_reference_model() {
    let oscillators = [
        AsymmetricOscillator {
            omega0: 2.0 * std::f64::consts::PI,
            zeta_neg: 0.05,
            zeta_pos: 0.3,
        },
        AsymmetricOscillator {
            omega0: 7.0,
            zeta_neg: 0.0,
            zeta_pos: 0.6,
        },
    ];
    for osc in &oscillators {
        every_integrator(osc, 6.0, true);
    }
    let ball = BouncingBall { g: 9.81, e: 0.5 };
    // Up to the accumulation (Zeno stop) and, separately, a span that ends before it.
    every_integrator(&ball, 3.0, false);
    every_integrator(&ball, 1.3, false);
}
