//! The exact integrator's cost: one scan step against the floor of a bare 4x4 matrix-vector
//! product, and whole runs against Dopri5 at rtol 1e-10.
//!
//! `cargo bench --bench exact`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::exact::{Exact, FormulationChoice, ModeSolution};
use jounce::integrators::Dopri5;
use jounce::model::{PiecewiseLinear, QuarterCarParams, State};
use jounce::paper::{DamperMode, QuarterCar};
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

/// Workload W in one process (the paper's car from rest, 30 s at 1, 2, 5, 10, 20 Hz, every
/// switch located): the certified scan, the paper's fixed scan, and Dopri5 at rtol 1e-10.
fn workload_w(c: &mut Criterion) {
    let cars: Vec<QuarterCar> = [1.0, 2.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|&f| QuarterCar::new(QuarterCarParams::paper(), f).unwrap())
        .collect();
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let run = |make: &dyn Fn() -> Exact<DamperMode, 4>| -> (usize, usize) {
        let (mut steps, mut events) = (0, 0);
        for car in &cars {
            let sol = solve(car, &mut make(), &car.ivp_from_rest(30.0), &opts).unwrap();
            steps += sol.stats.accepted_steps;
            events += sol.events.len();
        }
        (steps, events)
    };
    let (s_cert, e_cert) = run(&|| Exact::new());
    let (s_paper, e_paper) = run(&|| Exact::new().certified(false));
    eprintln!(
        "workload W: certified scan {s_cert} steps / {e_cert} switches; paper scan {s_paper} steps / {e_paper} switches"
    );
    let mut g = c.benchmark_group("workload W");
    g.sample_size(20);
    g.bench_function("exact, certified scan", |b| {
        b.iter(|| run(&|| Exact::new()))
    });
    g.bench_function("exact, paper's fixed scan", |b| {
        b.iter(|| run(&|| Exact::new().certified(false)))
    });
    g.bench_function("dopri5 rtol 1e-10", |b| {
        b.iter(|| {
            for car in &cars {
                solve(
                    car,
                    &mut Dopri5::new().tolerances(1e-10, 1e-12),
                    &car.ivp_from_rest(30.0),
                    &opts,
                )
                .unwrap();
            }
        })
    });
    g.finish();
}

/// Cost against t_end: the certified scan at 2 Hz for 30, 300 and 3000 s.
fn t_end_scaling(c: &mut Criterion) {
    let car = QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
    let opts = SolveOptions {
        dense: false,
        keep_events: false,
        ..SolveOptions::default()
    };
    let mut g = c.benchmark_group("exact 2 Hz by t_end");
    g.sample_size(10);
    for t_end in [30.0, 300.0, 3000.0] {
        g.bench_function(format!("{t_end} s"), |b| {
            b.iter(|| solve(&car, &mut Exact::new(), &car.ivp_from_rest(t_end), &opts).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, interval, whole_run, workload_w, t_end_scaling);
criterion_main!(benches);
