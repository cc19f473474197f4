//! `jounce::cancel`: a request ends a run at its next step with `Error::Cancelled`, and the
//! last claim's end or the next claim clears it. (In a process of its own: the flag is one
//! for the whole process.)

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
    // A vehicle's assembly honours it too, between tracks (a long road's track is tens of
    // milliseconds of work before any step).
    let e = jounce::model::vehicle::with_vehicle(
        &jounce::model::vehicle::presets::full_car(),
        jounce::model::vehicle::Road::surface(jounce::model::vehicle::Surface::Flat),
        StateSize,
    )
    .unwrap_err();
    assert!(matches!(e, Error::Cancelled), "{e}");
    // Another claim while one is held leaves the request standing; the last claim's end
    // clears it (work outside any claim is never refused), and so does a fresh claim.
    let g2 = cancel::Guard::new();
    assert!(cancel::requested());
    drop(g);
    assert!(cancel::requested());
    drop(g2);
    assert!(!cancel::requested());
    assert_eq!(
        jounce::model::vehicle::with_vehicle(
            &jounce::model::vehicle::presets::full_car(),
            jounce::model::vehicle::Road::surface(jounce::model::vehicle::Surface::Flat),
            StateSize,
        )
        .unwrap(),
        14
    );
    cancel::request();
    let _g = cancel::Guard::new();
    assert!(!cancel::requested());
    let sol = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    assert!(!sol.events.is_empty());
    assert_eq!(plan.rows(0..2, &|| {}).unwrap().len(), 2);
}

/// The state size of the vehicle it is given.
struct StateSize;
impl jounce::model::vehicle::OnVehicle for StateSize {
    type Output = usize;
    fn run<const N: usize, const W: usize>(
        self,
        _car: jounce::model::Declared<jounce::model::vehicle::Vehicle<N>, N>,
    ) -> jounce::Result<usize> {
        Ok(N)
    }
}
