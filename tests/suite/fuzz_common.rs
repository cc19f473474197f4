//! Shared by the fuzz tests: a reproducible seed, a watchdog that turns a hung case into a
//! failure that prints the case, and the slowest case's time.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The case being run and when it started, for the watchdog.
static CURRENT: Mutex<Option<(Instant, String)>> = Mutex::new(None);

/// The slowest case so far \[s\] (the bits of an `f64`).
static SLOWEST: AtomicU64 = AtomicU64::new(0);

/// A case still running after this long is a hang: print it and end the process (a hung
/// case cannot be interrupted in-process; the fuzzers run in processes of their own).
const HANG: Duration = Duration::from_secs(30);

fn start_watchdog() {
    std::thread::spawn(|| {
        loop {
            std::thread::sleep(Duration::from_millis(200));
            if let Some((t0, text)) = &*CURRENT.lock().unwrap()
                && t0.elapsed() > HANG
            {
                eprintln!("a generated case hung for over {HANG:?}: {text}");
                std::process::exit(101);
            }
        }
    });
}

const DEFAULT_SEED: u64 = 0x6a6f_756e_6365;

/// The fuzzers' seed: `JOUNCE_FUZZ_SEED` (a `u64` or `random`), else a fixed one.
fn seed() -> u64 {
    match std::env::var("JOUNCE_FUZZ_SEED").as_deref() {
        Err(_) => DEFAULT_SEED,
        Ok("random") => {
            let t = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos() as u64)
                .unwrap_or(DEFAULT_SEED);
            t ^ u64::from(std::process::id()).rotate_left(32)
        }
        Ok(s) => s
            .parse()
            .unwrap_or_else(|_| panic!("JOUNCE_FUZZ_SEED must be a u64 or `random`, not {s:?}")),
    }
}

/// Half a second (or whatever `ivp` asks) under both integrators, each with a step budget:
/// either result is fine, a panic or a hang is not.
pub fn both_integrators<S, const N: usize>(sys: &S, ivp: &jounce::Ivp<S::Mode, N>)
where
    S: jounce::model::PiecewiseLinear<N>,
{
    let opts = jounce::SolveOptions {
        dense: false,
        ..jounce::SolveOptions::default()
    };
    let exact = &mut jounce::exact::Exact::new().max_steps(50_000);
    let _ = jounce::solve(sys, exact, ivp, &opts);
    let rk45 = &mut jounce::integrators::Dopri5::new()
        .tolerances(1e-8, 1e-10)
        .max_steps(20_000);
    let _ = jounce::solve(sys, rk45, ivp, &opts);
}

/// End a case begun at `start` (see [`running`]): it fails if it took 2 s or more.
pub fn done(start: Instant, text: &str) -> Result<(), proptest::test_runner::TestCaseError> {
    running(None);
    let secs = took(start);
    proptest::prop_assert!(secs < 2.0, "case took {secs} s: {text}");
    Ok(())
}

/// Mark the start of a case (`None`: no case running).
pub fn running(what: Option<String>) {
    *CURRENT.lock().unwrap() = what.map(|w| (Instant::now(), w));
}

/// The seconds since `start`, kept if they are the slowest case's.
fn took(start: Instant) -> f64 {
    let secs = start.elapsed().as_secs_f64();
    // Non-negative floats order as their bits do.
    SLOWEST.fetch_max(secs.to_bits(), Ordering::Relaxed);
    secs
}

/// The slowest case's time \[s\].
fn slowest() -> f64 {
    f64::from_bits(SLOWEST.load(Ordering::Relaxed))
}

/// Run `cases` generated cases of `strategy` through `case` (which says whether the case was
/// valid and ran) under the watchdog, print how many ran and the slowest case's time, and
/// return how many ran.
pub fn run_cases<S: proptest::strategy::Strategy>(
    cases: u32,
    what: &str,
    strategy: &S,
    case: impl Fn(S::Value) -> Result<bool, proptest::test_runner::TestCaseError>,
) -> usize {
    let mut runner = runner(cases);
    start_watchdog();
    let valid = AtomicUsize::new(0);
    runner
        .run(strategy, |v| {
            if case(v)? {
                valid.fetch_add(1, Ordering::Relaxed);
            }
            Ok(())
        })
        .unwrap();
    let valid = valid.into_inner();
    println!(
        "{valid} of {cases} generated {what} were valid and ran; the slowest case took {:.3} s",
        slowest()
    );
    valid
}

/// A proptest runner of `cases` cases seeded by [`seed`] (printed), with no persistence.
fn runner(cases: u32) -> proptest::test_runner::TestRunner {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let seed = seed();
    println!("seed {seed} (JOUNCE_FUZZ_SEED={seed} repeats this run)");
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let settings = Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(settings, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}
