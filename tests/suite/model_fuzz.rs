//! Generated model files, valid and hostile: each preset's file with values replaced by
//! extreme, non-finite or mistyped ones, lines dropped or garbage added, through the same
//! parser and checks the CLI uses; each valid one is run under both integrators with a step
//! budget. No case may panic or take longer than 2 s; a watchdog turns a hang into a failure
//! that prints the file. The seed is fixed (`JOUNCE_FUZZ_SEED` as in `config_fuzz`). The test
//! runs in a process of its own (the watchdog ends the process on a hang).

use std::time::Instant;

use crate::fuzz_common::{self, running};
use crate::process::in_own_process;
use jounce::model::Declared;
use jounce::model::vehicle::file::{parse_model, to_toml};
use jounce::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, presets, with_vehicle};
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
        fuzz_common::both_integrators(&car, &car.description().ivp_at_rest(0.5));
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
    fuzz_common::done(start, text)?;
    Ok(ran)
}

#[test]
fn generated_model_files_never_panic_or_hang() {
    if !in_own_process("model_fuzz::generated_model_files_never_panic_or_hang") {
        return;
    }
    let amplitude = prop::sample::select(vec![0.0, 0.01, 0.05, 1.0, 1e3]);
    let freq = prop::sample::select(vec![1e-3, 1.5, 15.0, 1e3]);
    let strategy = (model(), amplitude, freq);
    let valid = fuzz_common::run_cases(1500, "model files", &strategy, |(text, a, f)| {
        case(&text, a, f)
    });
    assert!(valid >= 200, "{valid}");
}
