//! The shipped vehicle models, exact against Dopri5 (rtol 1e-10, atol 1e-12), side by side:
//! each preset from rest over 10 s of harmonic road at 1.5 Hz (the paper's car at 2 Hz).
//!
//! `cargo bench --bench vehicle`

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main};
use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::Declared;
use jounce::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, presets, with_vehicle};
use jounce::{SolveOptions, solve};

fn presets_side_by_side(c: &mut Criterion) {
    let mut g = c.benchmark_group("presets 10 s");
    g.sample_size(20);
    for name in presets::NAMES {
        let spec = presets::preset(name).unwrap();
        let road = match name {
            "paper" => HarmonicRoad {
                amplitude: 1.0,
                freq_hz: 2.0,
            },
            "quarter-car-stops" => HarmonicRoad {
                amplitude: 0.04,
                freq_hz: 1.5,
            },
            _ => HarmonicRoad {
                amplitude: 0.02,
                freq_hz: 1.5,
            },
        };
        with_vehicle(&spec, road, SideBySide { g: &mut g, name }).unwrap();
    }
    g.finish();
}

/// Ten seconds from rest, exact and Dopri5 (rtol 1e-10) benched one after the other.
struct SideBySide<'a, 'b> {
    g: &'a mut BenchmarkGroup<'b, WallTime>,
    name: &'a str,
}

impl OnVehicle for SideBySide<'_, '_> {
    type Output = ();
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> jounce::Result<()> {
        let SideBySide { g, name } = self;
        let ivp = car.description().ivp_at_rest(10.0);
        let opts = SolveOptions {
            dense: false,
            ..SolveOptions::default()
        };
        g.bench_function(format!("{name}: exact"), |b| {
            b.iter(|| solve(&car, &mut Exact::new(), &ivp, &opts).unwrap())
        });
        g.bench_function(format!("{name}: dopri5 1e-10"), |b| {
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
        Ok(())
    }
}

criterion_group!(benches, presets_side_by_side);
criterion_main!(benches);
