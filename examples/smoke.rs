use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::{DamperMode, QuarterCar, QuarterCarParams, quarter_car::characteristic_roots};
use jounce::{SolveOptions, solve};
fn main() {
    let p = QuarterCarParams::paper();
    for m in DamperMode::ALL {
        println!("{:?} {:?}", m, characteristic_roots(&p, m));
    }
    let car = QuarterCar::new(p, 2.0).unwrap();
    let ivp = car.ivp_from_rest(10.0);
    let t = std::time::Instant::now();
    let se = solve(&car, &mut Exact::new(), &ivp, &SolveOptions::default()).unwrap();
    println!(
        "exact {:?} {:?} events {} {:?}",
        t.elapsed(),
        se.stats,
        se.events.len(),
        se.x_final
    );
    let t = std::time::Instant::now();
    let sd = solve(
        &car,
        &mut Dopri5::new().tolerances(1e-12, 1e-14),
        &ivp,
        &SolveOptions::default(),
    )
    .unwrap();
    println!(
        "dopri {:?} {:?} events {} {:?}",
        t.elapsed(),
        sd.stats,
        sd.events.len(),
        sd.x_final
    );
    let mx = se
        .events
        .iter()
        .zip(&sd.events)
        .map(|(a, b)| (a.t - b.t).abs())
        .fold(0.0f64, f64::max);
    println!(
        "max dt {mx:e}; widths exact {:e}",
        se.events
            .iter()
            .map(|e| e.bracket_width)
            .fold(0.0, f64::max)
    );
    for e in se.events.iter().take(4) {
        println!("{} {:?} {:?}", e.t, e.mode_before, e.state_before);
    }
}
