//! Periodic steady states of vehicle models (Newton shooting on the period map with the exact
//! integrator), one orbit and a generic sweep.
//!
//! `cargo bench --bench steady`

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::model::vehicle::{HarmonicRoad, presets};
use jounce::study::sweep::{SweepPlan, SweepRequest};
use jounce::study::{ModelSource, steady::steady};

fn orbits(c: &mut Criterion) {
    let mut g = c.benchmark_group("vehicle steady state");
    g.sample_size(10);
    for (name, amplitude) in [
        ("quarter-car-stops", 0.03),
        ("half-car", 0.02),
        ("full-car", 0.02),
    ] {
        let spec = presets::preset(name).unwrap();
        let road = HarmonicRoad {
            amplitude,
            freq_hz: 1.5,
        };
        g.bench_function(format!("{name}, 1.5 Hz"), |b| {
            b.iter(|| steady(&spec, road, jounce::integrators::Method::Exact).unwrap())
        });
    }
    let plan = SweepPlan::new(
        &ModelSource::preset("quarter-car-stops").unwrap(),
        &SweepRequest {
            f_min: Some(0.8),
            f_max: Some(3.0),
            amplitude: Some(0.03),
            points: 12,
            ..SweepRequest::default()
        },
    )
    .unwrap();
    g.bench_function("quarter-car-stops sweep, 12 points", |b| {
        b.iter(|| plan.rows(0..plan.len(), &|| {}).unwrap())
    });
    g.finish();
}

criterion_group!(benches, orbits);
criterion_main!(benches);
