//! `jounce compare`: the work-precision study.

use std::path::PathBuf;

use clap::Args;

use jounce::Error;
use jounce::compare::{CompareOptions, compare};
use jounce::model::QuarterCarParams;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Excitation frequencies \[Hz\], comma separated.
    #[arg(long, value_name = "HZ,...", value_delimiter = ',', default_values_t = [2.0, 15.0])]
    freq_hz: Vec<f64>,
    /// Simulated time from rest \[s\].
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    t_end: f64,
    /// Repeats per method (median wall time).
    #[arg(long, value_name = "N", default_value_t = 5)]
    repeats: usize,
    /// Output folder (created).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

pub fn run(args: CompareArgs) -> Result<(), Error> {
    let mut all = Vec::new();
    for &f in &args.freq_hz {
        let opts = CompareOptions {
            params: QuarterCarParams::paper(),
            freq_hz: f,
            t_end: args.t_end,
            repeats: args.repeats,
            ..CompareOptions::default()
        };
        let rows = compare(&opts)?;
        all.push((f, rows));
    }
    std::fs::create_dir_all(&args.out).map_err(|source| Error::Io {
        path: args.out.clone(),
        source,
    })?;
    let files = jounce::plot::compare::write(&args.out, &all)?;
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
