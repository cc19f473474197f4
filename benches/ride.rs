//! `ride` in process (the metrics, continuous peaks and spectra of a run, no files): the half
//! car and the full car over 1 km of an ISO 8608 class C road at 20 m/s (1,000 harmonics
//! sampled every 0.05 m, the road built once before timing), exact against RK45 (Dopri5) at
//! rtol 1e-10, side by side. The full car runs twice: with every track on one path (the
//! default, as `jounce ride` runs it: the car never rolls) and with the right tracks on a road
//! of their own (`right_seed`, `--right-seed`: roll, and anti-roll bars that twist). Before
//! timing, each is scored against RK45 at rtol 1e-13: the largest relative difference over
//! every metric (peaks, rms, VDV, crest factors, regime shares).
//!
//! `cargo bench --bench ride`

use criterion::{Criterion, criterion_group, criterion_main};
use jounce::integrators::Method;
use jounce::study::ModelSource;
use jounce::study::ride::{RideRequest, prepare};

fn request(method: Method, right_seed: Option<u64>) -> RideRequest {
    RideRequest {
        road: "iso8608:C".into(),
        speed: 20.0,
        length: 1000.0,
        method,
        right_seed,
        ..RideRequest::default()
    }
}

fn rides(c: &mut Criterion) {
    let rk45 = |rtol: f64| Method::Rk45 {
        rtol,
        atol: rtol * 1e-2,
    };
    let cases = [
        ("half-car", None, "half-car"),
        ("full-car", None, "full-car"),
        (
            "full-car",
            Some(2),
            "full-car, right tracks on their own road",
        ),
    ];
    for (preset, right, car) in cases {
        let model = ModelSource::preset(preset).unwrap();
        let reference = prepare(&model, &request(rk45(1e-13), right))
            .unwrap()
            .run(None)
            .unwrap();
        let setups = [
            (
                "exact",
                prepare(&model, &request(Method::Exact, right)).unwrap(),
            ),
            (
                "rk45 1e-10",
                prepare(&model, &request(rk45(1e-10), right)).unwrap(),
            ),
        ];
        for (name, setup) in &setups {
            let report = setup.run(None).unwrap();
            let (mut worst, mut at) = (0.0f64, String::new());
            for (m, r) in report.metrics.iter().zip(&reference.metrics) {
                assert_eq!(m.name, r.name);
                let scale = r.value.abs().max(1e-300);
                let rel = (m.value - r.value).abs() / scale;
                // metrics that are rounding noise in the reference (a car on one path under
                // both sides: its anti-roll bars do not twist) are left out
                if r.value.abs() > 1e-9 && rel > worst {
                    (worst, at) = (rel, m.name.clone());
                }
            }
            println!(
                "{car}, {name}: {} events; largest metric difference vs RK45 rtol 1e-13: {worst:.2e} ({at})",
                report.events
            );
        }
        let mut g = c.benchmark_group(format!("{car}, ride over 1 km ISO C at 20 m/s"));
        g.sample_size(10);
        for (name, setup) in &setups {
            g.bench_function(*name, |b| b.iter(|| setup.run(None).unwrap()));
        }
        g.finish();
    }
}

criterion_group!(benches, rides);
criterion_main!(benches);
