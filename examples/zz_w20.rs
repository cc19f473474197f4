use jounce::exact::Exact;
use jounce::model::{QuarterCar, QuarterCarParams};
use jounce::{SolveOptions, solve};
fn main() {
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let car = QuarterCar::new(QuarterCarParams::paper(), 20.0).unwrap();
    let ivp = car.ivp_from_rest(1.0);
    let sol = solve(&car, &mut Exact::new(), &ivp, &opts).unwrap();
    println!("{:?}", sol.stats);
}
