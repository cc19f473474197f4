//! Generated parameter files, valid and hostile: 10,000 cases through the same parser and
//! validation the CLI uses, each valid one run under both integrators with a step budget.
//! No case may panic or take longer than 2 s; a watchdog turns a case that hangs into a
//! failure that prints the file, instead of a test that never ends. The test runs in a
//! process of its own (the watchdog ends the process on a hang).
//!
//! The seed is fixed so that a run is reproducible; `JOUNCE_FUZZ_SEED=<u64>` picks another
//! and `JOUNCE_FUZZ_SEED=random` draws one (printed either way).

use crate::fuzz_common::{self, running};
use crate::process::in_own_process;
use std::time::Instant;

use jounce::model::parse_params;
use jounce::paper::QuarterCar;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const FIELDS: [&str; 9] = [
    "m1",
    "m2",
    "c1",
    "k1",
    "k2",
    "c2_compression",
    "c2_rebound",
    "m3",
    "\"quoted key\"",
];

/// A value as it could appear in a file: sensible, extreme, non-finite, of the wrong type, or
/// garbage.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (1.0f64..1e6).prop_map(|v| format!("{v}")),
        1 => prop::sample::select(vec![
            "0.0", "-1.0", "1e-300", "1e300", "1e309", "nan", "inf", "-inf", "5e-324",
            "\"heavy\"", "true", "[1.0, 2.0]", "{ a = 1 }", "9223372036854775807", "0x10",
            "1_000.5", "", "= =", "1e-9", "1e12",
        ])
        .prop_map(String::from),
        1 => "[ -~]{0,40}",
    ]
}

fn config() -> impl Strategy<Value = (String, bool)> {
    let line =
        (prop::sample::select(FIELDS.to_vec()), value()).prop_map(|(k, v)| format!("{k} = {v}"));
    (
        prop::collection::vec(line, 0..3),
        prop::collection::vec(0usize..20, 7),
        any::<bool>(),
        prop::option::weighted(0.25, "[ -~]{0,300}"),
    )
        .prop_map(|(mut lines, good, json, garbage)| {
            // Usually include each of the seven fields with a plausible value, so that valid files
            // occur (the test checks that at least 500 of them ran).
            let plausible = [
                "36.0", "240.0", "50.0", "160000.0", "16000.0", "515.0", "2750.0",
            ];
            for (i, &g) in good.iter().enumerate() {
                if g != 0 {
                    lines.push(format!("{} = {}", FIELDS[i], plausible[i]));
                }
            }
            if let Some(g) = garbage {
                lines.push(g);
            }
            if json {
                let body: Vec<String> = lines
                    .iter()
                    .filter_map(|l| l.split_once(" = "))
                    .map(|(k, v)| format!("\"{}\": {v}", k.trim_matches('"')))
                    .collect();
                (format!("{{{}}}", body.join(", ")), true)
            } else {
                (lines.join("\n"), false)
            }
        })
}

/// One case: parse, validate, and run a valid one under both integrators. Returns whether
/// the file was valid (so that the test can check it ran enough valid ones).
fn case(text: &str, json: bool, f: f64) -> Result<bool, TestCaseError> {
    let start = Instant::now();
    running(Some(format!("{text} (f = {f} Hz, json = {json})")));
    let mut ran = false;
    match parse_params(text, json) {
        Err(msg) => prop_assert!(msg.chars().count() < 400, "{msg}"),
        Ok(p) => {
            if p.validate().is_ok()
                && let Ok(car) = QuarterCar::new(p, f)
            {
                fuzz_common::both_integrators(&car, &car.ivp_from_rest(0.5));
                ran = true;
            }
        }
    }
    fuzz_common::done(start, text)?;
    Ok(ran)
}

#[test]
fn generated_configs_never_panic_or_hang() {
    if !in_own_process("config_fuzz::generated_configs_never_panic_or_hang") {
        return;
    }
    let freq = prop::sample::select(vec![1e-3, 0.5, 2.0, 15.0, 1e3, 1e5]);
    let valid = fuzz_common::run_cases(10_000, "files", &(config(), freq), |((text, json), f)| {
        case(&text, json, f)
    });
    // The generator must keep producing runnable files, or the run half of the test is empty.
    assert!(valid >= 500, "{valid}");
}
