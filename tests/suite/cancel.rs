//! `jounce::cancel`: a request ends a run at its next step with `Error::Cancelled`, and the
//! next claim clears it. (In a process of its own: the flag is one for the whole process.)

use jounce::exact::Exact;
use jounce::model::QuarterCarParams;
use jounce::paper::QuarterCar;
use jounce::{Error, SolveOptions, cancel, solve};

#[test]
fn a_request_stops_a_run_and_a_new_claim_clears_it() {
    if !crate::process::in_own_process("cancel::a_request_stops_a_run_and_a_new_claim_clears_it") {
        return;
    }
    let car = QuarterCar::new(QuarterCarParams::default(), 2.0).unwrap();
    let ivp = car.ivp_from_rest(1.0);
    let g = cancel::Guard::new();
    cancel::request();
    let e = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Cancelled), "{e}");
    // A parallel sweep stops too: every point's run ends at its first step.
    let spec = jounce::model::vehicle::presets::quarter_car_stops();
    let plan = jounce::study::sweep::SweepPlan::new(
        &jounce::study::ModelSource::from(spec),
        &jounce::study::sweep::SweepRequest {
            f_min: Some(1.0),
            f_max: Some(5.0),
            amplitude: Some(0.02),
            points: 16,
            ..Default::default()
        },
    )
    .unwrap();
    let e = plan.rows(0..16, &|| {}).unwrap_err();
    assert!(matches!(e, Error::Cancelled), "{e}");
    // Another claim while one is held leaves the request standing; a fresh one clears it.
    let g2 = cancel::Guard::new();
    assert!(cancel::requested());
    drop((g, g2));
    let _g = cancel::Guard::new();
    assert!(!cancel::requested());
    let sol = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    assert!(!sol.events.is_empty());
    assert_eq!(plan.rows(0..2, &|| {}).unwrap().len(), 2);
}
