//! Workload W with diffsol: the paper's quarter car from rest for 30 s at 1, 2, 5, 10 and
//! 20 Hz. diffsol's TSIT45 (explicit Runge–Kutta, rtol 1e-10, atol 1e-12) with its root
//! finding on dy2/dt (`OdeBuilder::root`; any direction: every sign change of dy2/dt is a
//! damper switch); after each root the state is interpolated there, the mode flipped and the
//! solver's state set (`state_mut`), which re-initialises its root finder and step.
//!
//! Usage: `diffsol_w OUT.json [repeats]`. Times W in this process (median of the repeats) and
//! writes `{"method", "seconds", "runs": [{"f_hz", "switches": [...]}]}`, as the other
//! harnesses of benches/peers.py do. Built and run by benches/peers.sh.

use std::cell::Cell;
use std::time::Instant;

use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector};

// The paper's parameters (as in benches/cvode_w.c).
const M1: f64 = 36.0;
const M2: f64 = 240.0;
const C1: f64 = 50.0;
const K1: f64 = 160e3;
const K2: f64 = 16e3;
const CM: f64 = 515.0;
const CP: f64 = 2750.0;
const T_END: f64 = 30.0;
/// Switches per frequency at most (W has 1200 at 20 Hz); beyond, the run is refused.
const MAX_SWITCHES: usize = 4096;

fn flow(x: &[f64], t: f64, w: f64, rebound: bool, d: &mut [f64]) {
    let c2 = if rebound { CP } else { CM };
    let q = 1.0 / M1 + 1.0 / M2;
    d[0] = x[2];
    d[1] = x[3];
    d[2] = (-K1 * x[0] + K2 * x[1] - C1 * x[2] + c2 * x[3]) / M1 + w * w * (w * t).sin();
    d[3] = K1 / M1 * x[0] - q * K2 * x[1] + C1 / M1 * x[2] - q * c2 * x[3];
}

/// One frequency: the switching instants.
fn run(f_hz: f64) -> Result<Vec<f64>, String> {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let rebound = Cell::new(false);
    let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(1e-10)
        .atol([1e-12])
        .rhs(|x, _p, t, d| flow(x, t, w, rebound.get(), d))
        .init(
            |_p, _t, y| {
                y[0] = 0.0;
                y[1] = 0.0;
                y[2] = -w;
                y[3] = 0.0;
            },
            4,
        )
        .root(|x, _p, _t, g| g[0] = x[3], 1)
        .build()
        .map_err(|e| format!("diffsol set-up: {e}"))?;
    // W takes some 10^5 steps per frequency; the default budget is 5000.
    problem.ode_options.max_number_timesteps = 10_000_000;
    let mut solver = problem.tsit45().map_err(|e| format!("tsit45: {e}"))?;
    solver
        .set_stop_time(T_END)
        .map_err(|e| format!("stop time: {e}"))?;
    let mut switches = Vec::new();
    loop {
        match solver.step() {
            Ok(OdeSolverStopReason::InternalTimestep) => {}
            Ok(OdeSolverStopReason::RootFound(t, _)) => {
                if switches.len() >= MAX_SWITCHES {
                    return Err(format!("more than {MAX_SWITCHES} switches at {f_hz} Hz"));
                }
                switches.push(t);
                let y = solver
                    .interpolate(t)
                    .map_err(|e| format!("interpolate: {e}"))?;
                rebound.set(!rebound.get());
                let mut dy = [0.0; 4];
                let x = [
                    y.get_index(0),
                    y.get_index(1),
                    y.get_index(2),
                    y.get_index(3),
                ];
                flow(&x, t, w, rebound.get(), &mut dy);
                let state = solver.state_mut();
                state.y.copy_from(&y);
                for (i, v) in dy.iter().enumerate() {
                    state.dy.set_index(i, *v);
                }
                *state.t = t;
            }
            Ok(OdeSolverStopReason::TstopReached) => break,
            Err(e) => return Err(format!("step failed at {f_hz} Hz: {e}")),
        }
    }
    Ok(switches)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(out) = args.get(1) else {
        eprintln!("usage: diffsol_w OUT.json [repeats]");
        std::process::exit(2);
    };
    let repeats: usize = match args.get(2).map(|r| r.parse()) {
        None => 5,
        Some(Ok(n)) if (1..=1000).contains(&n) => n,
        Some(_) => {
            eprintln!("diffsol_w: repeats must be an integer in 1..=1000");
            std::process::exit(2);
        }
    };
    let freqs = [1.0, 2.0, 5.0, 10.0, 20.0];
    let mut runs = Vec::new();
    let mut times = Vec::new();
    for _ in 0..repeats {
        let start = Instant::now();
        runs = match freqs.iter().map(|&f| run(f)).collect::<Result<Vec<_>, _>>() {
            Ok(r) => r,
            Err(e) => {
                eprintln!("diffsol_w: {e}");
                std::process::exit(1);
            }
        };
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let body: Vec<String> = freqs
        .iter()
        .zip(&runs)
        .map(|(f, s)| {
            let list: Vec<String> = s.iter().map(|t| format!("{t:?}")).collect();
            format!("{{\"f_hz\": {f}, \"switches\": [{}]}}", list.join(", "))
        })
        .collect();
    let doc = format!(
        "{{\"method\": \"diffsol-tsit45\", \"seconds\": {}, \"runs\": [{}]}}\n",
        times[times.len() / 2],
        body.join(", ")
    );
    if let Err(e) = std::fs::write(out, doc) {
        eprintln!("diffsol_w: cannot write {out}: {e}");
        std::process::exit(1);
    }
}
