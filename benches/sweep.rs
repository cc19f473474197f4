//! A full paper sweep (100 frequencies, 0.5-20 Hz, steady state + statistics) with each
//! integrator.
//!
//! `cargo bench --bench sweep`

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::integrators::Method;
use jounce::model::QuarterCarParams;
use jounce::paper::{SteadyStateOptions, SweepOptions, sweep};
use jounce::study::sweep::frequency_grid;

fn paper_sweep(c: &mut Criterion) {
    let p = QuarterCarParams::paper();
    let freqs = frequency_grid(0.5, 20.0, 100).unwrap();
    let mut g = c.benchmark_group("paper sweep, 100 points");
    g.sample_size(10);
    for method in [
        Method::Exact,
        Method::Rk45 {
            rtol: 1e-10,
            atol: 1e-12,
        },
    ] {
        let opts = SweepOptions {
            steady: SteadyStateOptions {
                method,
                ..Default::default()
            },
        };
        g.bench_function(method.name(), |b| {
            b.iter(|| sweep(&p, &freqs, &opts, &|| {}).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, paper_sweep);
criterion_main!(benches);
