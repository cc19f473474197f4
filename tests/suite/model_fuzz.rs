//! Generated model files, valid and hostile: each preset's file with values replaced by
//! extreme, non-finite or mistyped ones, lines dropped or garbage added, through the same
//! parser and checks the CLI uses; each valid one is run under both integrators with a step
//! budget. No case may panic or take longer than 2 s; a watchdog turns a hang into a failure
//! that prints the file. The seed is fixed (`JOUNCE_FUZZ_SEED` as in `config_fuzz`). The test
//! runs in a process of its own (the watchdog ends the process on a hang).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use crate::fuzz_common::{self, running, start_watchdog};
use crate::process::in_own_process;
use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::Declared;
use jounce::model::vehicle::file::{parse_model, to_toml};
use jounce::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, presets, with_vehicle};
use jounce::{SolveOptions, solve};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const HOSTILE: [&str; 22] = [
    "0.0",
    "-1.0",
    "1e-300",
    "1e300",
    "1e309",
    "nan",
    "inf",
    "-inf",
    "5e-324",
    "\"heavy\"",
    "true",
    "[1.0, 2.0]",
    "[]",
    "{ a = 1 }",
    "9223372036854775807",
    "\"\"",
    "= =",
    "1e-9",
    "1e12",
    "\"body\"",
    "\"body.nosuch\"",
    "[0.0, 0.0, 0.0]",
];

/// A preset's file with some values replaced, some lines dropped and some garbage added.
fn model() -> impl Strategy<Value = String> {
    (
        0usize..presets::NAMES.len(),
        prop::collection::vec(
            (
                any::<prop::sample::Index>(),
                prop::sample::select(HOSTILE.to_vec()),
            ),
            0..3,
        ),
        prop::collection::vec(any::<prop::sample::Index>(), 0..2),
        prop::option::weighted(0.15, "[ -~]{0,80}"),
    )
        .prop_map(|(p, replace, drop, garbage)| {
            let text = to_toml(&presets::preset(presets::NAMES[p]).unwrap()).unwrap();
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            for (i, v) in replace {
                let i = i.index(lines.len());
                if let Some((k, _)) = lines[i].clone().split_once(" = ") {
                    lines[i] = format!("{k} = {v}");
                }
            }
            for i in drop {
                let i = i.index(lines.len());
                lines.remove(i);
            }
            if let Some(g) = garbage {
                lines.push(g);
            }
            lines.join("\n")
        })
}

/// Half a second from rest under both integrators; either result is fine, a panic or a hang
/// is not.
struct BothIntegrators;

impl OnVehicle for BothIntegrators {
    type Output = ();
    fn run<const N: usize, const W: usize>(
        self,
        car: Declared<Vehicle<N>, N>,
    ) -> jounce::Result<()> {
        let ivp = car.description().ivp_at_rest(0.5);
        let opts = SolveOptions {
            dense: false,
            ..SolveOptions::default()
        };
        let _ = solve(&car, &mut Exact::new().max_steps(50_000), &ivp, &opts);
        let _ = solve(
            &car,
            &mut Dopri5::new().tolerances(1e-8, 1e-10).max_steps(20_000),
            &ivp,
            &opts,
        );
        Ok(())
    }
}

fn case(text: &str, amplitude: f64, freq_hz: f64) -> Result<bool, TestCaseError> {
    let start = Instant::now();
    running(Some(format!(
        "{text}\n(amplitude {amplitude}, f = {freq_hz} Hz)"
    )));
    let mut ran = false;
    match parse_model(text, false) {
        Err(msg) => prop_assert!(msg.chars().count() < 600, "{msg}"),
        Ok(spec) => {
            let road = HarmonicRoad { amplitude, freq_hz };
            ran = with_vehicle(&spec, road, BothIntegrators).is_ok();
        }
    }
    running(None);
    let secs = fuzz_common::took(start);
    prop_assert!(secs < 2.0, "case took {secs} s: {text}");
    Ok(ran)
}

#[test]
fn generated_model_files_never_panic_or_hang() {
    if !in_own_process("model_fuzz::generated_model_files_never_panic_or_hang") {
        return;
    }
    let cases = 1500;
    let mut runner = fuzz_common::runner(cases);
    start_watchdog();
    let valid = AtomicUsize::new(0);
    let amplitude = prop::sample::select(vec![0.0, 0.01, 0.05, 1.0, 1e3]);
    let freq = prop::sample::select(vec![1e-3, 1.5, 15.0, 1e3]);
    runner
        .run(&(model(), amplitude, freq), |(text, a, f)| {
            if case(&text, a, f)? {
                valid.fetch_add(1, Ordering::Relaxed);
            }
            Ok(())
        })
        .unwrap();
    let valid = valid.into_inner();
    println!(
        "{valid} of {cases} generated model files were valid and ran; the slowest case took {:.3} s",
        fuzz_common::slowest()
    );
    assert!(valid >= 200, "{valid}");
}
