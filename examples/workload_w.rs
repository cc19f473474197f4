//! Workload W of the peer comparison: the paper's car from rest for 30 s at 1, 2, 5, 10 and
//! 20 Hz, every damper switch located. Run as a whole process by `benches/peers.py`.
//!
//! Model: the `paper` quarter car, `x0 = sin(omega t)`, from rest. Methods: `exact` (the exact
//! integrator), `rk45` (jounce's Dopri5 with event location, rtol 1e-10, atol 1e-12),
//! `ode_solvers-dopri5` (that crate driven segment by segment, rtol 1e-10).
//!
//! Demonstrates: the same workload under several integrators, switching instants as JSON.
//!
//! Writes JSON `{"method": ..., "seconds": s, "runs": [{"f_hz": f, "switches": [t, ...],
//! "stats": {...}}, ...]}` to the file given as the second argument (default: standard
//! output), where `seconds` is the median over the repeats (third argument, default 1, at most
//! 1000) of W timed inside this process and `stats` the run's work counters (`Stats`: steps,
//! guard and root-finder evaluations; `null` for the ode_solvers peer).
//!
//! ```sh
//! cargo run --release --example workload_w -- exact w.json 5
//! ```

use jounce::exact::Exact;
use jounce::integrators::Dopri5;
use jounce::model::QuarterCarParams;
use jounce::paper::QuarterCar;
use jounce::paper::compare::{Peer, segmentwise};
use jounce::{SolveOptions, solve};

fn main() -> Result<(), jounce::Error> {
    let method = std::env::args().nth(1).unwrap_or_else(|| "exact".into());
    let out = std::env::args().nth(2);
    let repeats: usize = match std::env::args().nth(3).map(|r| r.parse()) {
        None => 1,
        Some(Ok(n)) if (1..=1000).contains(&n) => n,
        Some(_) => {
            eprintln!("error: repeats (the third argument) must be an integer in 1..=1000");
            std::process::exit(2);
        }
    };
    let opts = SolveOptions {
        dense: false,
        ..SolveOptions::default()
    };
    let mut runs = Vec::new();
    let mut times = Vec::new();
    for _ in 0..repeats {
        runs.clear();
        let start = std::time::Instant::now();
        for f in [1.0, 2.0, 5.0, 10.0, 20.0] {
            let car = QuarterCar::new(QuarterCarParams::paper(), f)?;
            let ivp = car.ivp_from_rest(30.0);
            let (switches, stats) = match method.as_str() {
                "exact" => {
                    let sol = solve(&car, &mut Exact::new(), &ivp, &opts)?;
                    (sol.event_times(), Some(sol.stats))
                }
                "rk45" => {
                    let mut rk = Dopri5::new().tolerances(1e-10, 1e-12);
                    let sol = solve(&car, &mut rk, &ivp, &opts)?;
                    (sol.event_times(), Some(sol.stats))
                }
                "ode_solvers-dopri5" => {
                    (segmentwise(&car, Peer::Dopri5, 30.0, 1e-10)?.switches, None)
                }
                other => {
                    eprintln!("error: unknown method `{other}` (exact, rk45, ode_solvers-dopri5)");
                    std::process::exit(2);
                }
            };
            runs.push(serde_json::json!({ "f_hz": f, "switches": switches, "stats": stats }));
        }
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let seconds = times[times.len() / 2];
    let doc = serde_json::json!({ "method": method, "seconds": seconds, "runs": runs }).to_string();
    match out {
        Some(path) => std::fs::write(&path, doc).map_err(|source| jounce::Error::Io {
            path: path.into(),
            source,
        })?,
        None => println!("{doc}"),
    }
    Ok(())
}
