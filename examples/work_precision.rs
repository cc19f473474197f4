//! Work–precision of every integrator on the quarter car from rest (the `jounce compare`
//! study through the library).
//!
//! Model: the paper's quarter car (`paper` preset) from rest for 10 s at 2 Hz. Methods: the exact
//! integrator, Dopri5 with event location (rtol 1e-3 … 1e-13), RK4 at fixed steps, `ode_solvers`
//! Dopri5/Dop853 driven segment by segment, and the naive sign-in-the-right-hand-side approach.
//!
//! Demonstrates: `jounce::paper::compare::compare` and the work–precision plots.
//!
//! Writes compare.csv and the diagrams into the folder given as first argument (default
//! `compare-example`).
//!
//! ```sh
//! cargo run --release --example work_precision -- compare-example
//! ```

use jounce::paper::compare::{CompareOptions, compare};

fn main() -> Result<(), jounce::Error> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "compare-example".into());
    let opts = CompareOptions {
        repeats: 3,
        ..CompareOptions::default()
    };
    let rows = compare(&opts)?;
    println!(
        "{:<20} {:>9} {:>12} {:>12} {:>10} {:>10}",
        "method", "setting", "t_err [s]", "x_err", "rhs", "time [s]"
    );
    for r in &rows {
        println!(
            "{:<20} {:>9.0e} {:>12.2e} {:>12.2e} {:>10} {:>10.2e}",
            r.method, r.setting, r.switch_err_s, r.state_err, r.rhs_evals, r.wall_s
        );
    }
    std::fs::create_dir_all(&out).map_err(|source| jounce::Error::Io {
        path: out.clone().into(),
        source,
    })?;
    let files = jounce::paper::compare_figures::write(out.as_ref(), &[(opts.freq_hz, rows)])?;
    println!("wrote {} files to {out}", files.len());
    Ok(())
}
