//! The half car over 1 km of an ISO 8608 class C road at 20 m/s (a linear-interpolated
//! profile sampled every 0.05 m: 20,000 knots, each a forcing breakpoint), exact (with its
//! certified steps, the default, and with the certificate off: the paper's scan and generic
//! detection) against Dopri5 at rtol 1e-10, side by side. Before timing, each is scored
//! against Dopri5 at rtol 1e-13 (the largest state difference over the run on a 10 ms grid),
//! printed with the share of certified steps.
//!
//! `cargo bench --bench road`

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::iso8608::{HarmonicProfile, Iso8608Class};
use jounce::model::vehicle::{Road, Surface, Vehicle, presets};
use jounce::{SolveOptions, solve};

fn half_car_iso_c(c: &mut Criterion) {
    let spec = presets::preset("half-car").unwrap();
    let v = spec.speed.unwrap();
    let iso = HarmonicProfile::iso8608(Iso8608Class::C, 0.011, 2.83, 1000, 1).unwrap();
    let profile = iso.sampled(1000.0, 0.05, false).unwrap();
    let car = Vehicle::<8>::system(&spec, Road::surface(Surface::Profile(profile))).unwrap();
    let t_end = 1000.0 / v;
    let ivp = car.description().ivp_at_rest(t_end);
    let grid: Vec<f64> = (0..=(t_end * 100.0) as usize)
        .map(|i| i as f64 * 0.01)
        .collect();
    let sampled = SolveOptions {
        dense: true,
        ..SolveOptions::default()
    };
    let reference = solve(
        &car,
        &mut Dopri5::new().tolerances(1e-13, 1e-15),
        &ivp,
        &sampled,
    )
    .unwrap();
    let score = |name: &str, sol: &jounce::Solution<_, 8>| {
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for &t in &grid {
            let (a, b) = (sol.eval(t).unwrap(), reference.eval(t).unwrap());
            worst = worst.max((a - b).amax());
            scale = scale.max(b.amax());
        }
        println!(
            "{name}: {} steps, {} events, largest state error vs Dopri5 rtol 1e-13: {worst:.2e} (states up to {scale:.2e})",
            sol.stats.accepted_steps,
            sol.events.len()
        );
    };
    let mut exact = Exact::new();
    score("exact", &solve(&car, &mut exact, &ivp, &sampled).unwrap());
    println!(
        "exact: {} certified steps, {} uncertified",
        exact.certified_steps(),
        exact.uncertified_steps()
    );
    score(
        "exact, certificate off",
        &solve(&car, &mut Exact::new().certified(false), &ivp, &sampled).unwrap(),
    );
    score(
        "dopri5 1e-10",
        &solve(
            &car,
            &mut Dopri5::new().tolerances(1e-10, 1e-12),
            &ivp,
            &sampled,
        )
        .unwrap(),
    );
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let mut g = c.benchmark_group("half car, 1 km ISO C at 20 m/s");
    g.sample_size(10);
    g.bench_function("exact", |b| {
        b.iter(|| solve(&car, &mut Exact::new(), &ivp, &opts).unwrap())
    });
    g.bench_function("exact, certificate off", |b| {
        b.iter(|| solve(&car, &mut Exact::new().certified(false), &ivp, &opts).unwrap())
    });
    g.bench_function("dopri5 1e-10", |b| {
        b.iter(|| {
            solve(
                &car,
                &mut Dopri5::new().tolerances(1e-10, 1e-12),
                &ivp,
                &opts,
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, half_car_iso_c);
criterion_main!(benches);
