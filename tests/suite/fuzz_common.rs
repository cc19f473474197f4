//! Shared by the fuzz tests: a reproducible seed, a watchdog that turns a hung case into a
//! failure that prints the case, and the slowest case's time.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The case being run and when it started, for the watchdog.
static CURRENT: Mutex<Option<(Instant, String)>> = Mutex::new(None);

/// The slowest case so far \[s\] (the bits of an `f64`).
static SLOWEST: AtomicU64 = AtomicU64::new(0);

/// A case still running after this long is a hang: print it and end the process (a hung
/// case cannot be interrupted in-process; the fuzzers run in processes of their own).
const HANG: Duration = Duration::from_secs(30);

pub fn start_watchdog() {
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

pub fn seed() -> u64 {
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

/// Mark the start of a case (`None`: no case running).
pub fn running(what: Option<String>) {
    *CURRENT.lock().unwrap() = what.map(|w| (Instant::now(), w));
}

/// The seconds since `start`, kept if they are the slowest case's.
pub fn took(start: Instant) -> f64 {
    let secs = start.elapsed().as_secs_f64();
    // Non-negative floats order as their bits do.
    SLOWEST.fetch_max(secs.to_bits(), Ordering::Relaxed);
    secs
}

/// The slowest case's time \[s\].
pub fn slowest() -> f64 {
    f64::from_bits(SLOWEST.load(Ordering::Relaxed))
}

/// A proptest runner of `cases` cases seeded by [`seed`] (printed), with no persistence.
pub fn runner(cases: u32) -> proptest::test_runner::TestRunner {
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
