//! The exact integrator's cost: one scan step against the floor of a bare 4x4 matrix-vector
//! product, and whole runs against Dopri5 at rtol 1e-10.
//!
//! `cargo bench --bench exact`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::exact::{Exact, FormulationChoice, ModeSolution};
use jounce::integrators::Dopri5;
use jounce::model::{DamperMode, PiecewiseLinear, QuarterCar, QuarterCarParams, State};
use jounce::{SolveOptions, solve};
use nalgebra::SMatrix;

fn interval(c: &mut Criterion) {
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let mode = DamperMode::Compression;
    let ms = ModeSolution::new(
        car.matrix(mode),
        car.forcing(mode),
        FormulationChoice::Auto,
        |w| 0.05 * 2.0 * std::f64::consts::PI / w,
        "compression",
    )
    .unwrap();
    let x = State::<4>::new(0.01, -0.2, 1.0, 0.5);
    let phi: SMatrix<f64, 4, 4> = (car.matrix(mode) * ms.h_nominal).exp();
    let mut g = c.benchmark_group("interval");
    g.bench_function("floor: 4x4 matrix-vector", |b| {
        b.iter(|| black_box(&phi) * black_box(x))
    });
    let mut phase = ms.phases(0.3);
    g.bench_function("exact scan step (rotated phase)", |b| {
        b.iter(|| ms.step_nominal_phased(black_box(0.3), black_box(&x), &mut phase))
    });
    g.bench_function("exact scan step (fresh phase)", |b| {
        b.iter(|| ms.step_nominal_full(black_box(0.3), black_box(&x)))
    });
    g.bench_function("exact interior evaluation", |b| {
        b.iter(|| ms.eval(black_box(0.3), black_box(&x), black_box(0.0011)))
    });
    g.finish();
}

fn whole_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("quarter car 10 s from rest");
    g.sample_size(30);
    for f in [2.0, 15.0] {
        let car = QuarterCar::new(QuarterCarParams::paper(), f).unwrap();
        let ivp = car.ivp_from_rest(10.0);
        let opts = SolveOptions {
            dense: false,
            ..SolveOptions::default()
        };
        g.bench_function(format!("{f} Hz exact"), |b| {
            b.iter(|| solve(&car, &mut Exact::new(), &ivp, &opts).unwrap())
        });
        g.bench_function(format!("{f} Hz dopri5 rtol 1e-10"), |b| {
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
    }
    g.finish();
}

criterion_group!(benches, interval, whole_run);
criterion_main!(benches);
