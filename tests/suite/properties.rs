//! Property tests: invariants that must hold for every parameter set.

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::testbed::{AsymmetricOscillator, VelocitySign};
use jounce::model::{QuarterCarParams, State};
use jounce::paper::{DamperMode, QuarterCar};
use jounce::{Ivp, SolveOptions, solve};
use proptest::prelude::*;

fn car_params() -> impl Strategy<Value = (QuarterCarParams, f64)> {
    (
        0.5f64..20.0,
        100.0f64..3000.0,
        100.0f64..3000.0,
        10e3f64..40e3,
    )
        .prop_map(|(f, cm, cp, k2)| {
            (
                QuarterCarParams {
                    c2_compression: cm,
                    c2_rebound: cp,
                    k2,
                    ..QuarterCarParams::paper()
                },
                f,
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Event times strictly increase, modes alternate, and after each switch the new mode
    /// agrees with the sign of d2y2/dt2 (the guard's time derivative, Eq. 12).
    #[test]
    fn quarter_car_events_are_ordered_and_consistent((params, f) in car_params()) {
        let car = QuarterCar::new(params, f).unwrap();
        let sol = solve(&car, &mut Exact::new(), &car.ivp_from_rest(2.0), &SolveOptions::default()).unwrap();
        prop_assert!(!sol.events.is_empty());
        for w in sol.events.windows(2) {
            prop_assert!(w[1].t > w[0].t);
            prop_assert_eq!(w[1].mode_before, w[0].mode_after);
        }
        for e in &sol.events {
            let rate = car.suspension_acceleration(e.mode_after, &e.state_after);
            match e.mode_after {
                DamperMode::Rebound => prop_assert!(rate > 0.0),
                DamperMode::Compression => prop_assert!(rate < 0.0),
            }
            // dy2/dt is zero at a switch to within rounding of the state.
            prop_assert!(e.state_before[3].abs() < 1e-12 * e.state_before.amax());
        }
    }

    /// The exact integrator and Dopri5 (rtol 1e-11) find the same switches.
    #[test]
    fn exact_and_dopri5_agree((params, f) in car_params()) {
        let car = QuarterCar::new(params, f).unwrap();
        let ivp = car.ivp_from_rest(1.0);
        let a = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
        let b = solve(&car, &mut Dopri5::new().tolerances(1e-11, 1e-13), &ivp, &SolveOptions::default()).unwrap();
        prop_assert_eq!(a.events.len(), b.events.len());
        for (x, y) in a.events.iter().zip(&b.events) {
            prop_assert!((x.t - y.t).abs() < 1e-8, "{} vs {}", x.t, y.t);
        }
    }

    /// A passive system never gains energy: the asymmetric oscillator's
    /// E = v^2/2 + w0^2 x^2/2 never increases along the exact solution, and the switches
    /// match the closed form.
    #[test]
    fn passive_oscillator_loses_energy(zn in 0.0f64..0.9, zp in 0.0f64..0.9, w0 in 0.5f64..20.0) {
        let osc = AsymmetricOscillator { omega0: w0, zeta_neg: zn, zeta_pos: zp };
        let ivp = Ivp { t0: 0.0, t_end: 30.0 / w0, x0: State::<2>::new(1.0, 0.0), mode: VelocitySign::Negative };
        let sol = solve(&osc, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
        prop_assert_eq!(sol.stop, jounce::StopReason::Finished, "{:?}", osc);
        let energy = |x: State<2>| 0.5 * x[1] * x[1] + 0.5 * w0 * w0 * x[0] * x[0];
        let mut e_prev = energy(ivp.x0);
        for k in 1..=300 {
            let t = ivp.t_end * k as f64 / 300.0;
            let e = energy(sol.eval(t).unwrap());
            prop_assert!(e <= e_prev * (1.0 + 1e-12), "energy grew at t = {t}: {e_prev} -> {e}");
            e_prev = e;
        }
        let reference = osc.switches_until(1.0, ivp.t_end);
        prop_assert_eq!(sol.events.len(), reference.len());
        for (e, (t, x)) in sol.events.iter().zip(&reference) {
            prop_assert!((e.t - t).abs() < 1e-12 * (1.0 + t), "{} vs {t}", e.t);
            prop_assert!((e.state_before[0] - x).abs() < 1e-12);
        }
    }
}
