//! `jounce compare`: the work-precision study.

use clap::Args;

use jounce::Error;
use jounce::model::QuarterCarParams;
use jounce::paper::compare::{CompareOptions, MAX_REPEATS, compare};

use super::out::OutDir;
use super::{OutArgs, flag, freq_flag};

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Excitation frequencies [Hz], comma separated.
    #[arg(long, value_name = "HZ,...", value_delimiter = ',', default_values_t = [2.0, 15.0])]
    freq_hz: Vec<f64>,
    /// Simulated time from rest [s].
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    t_end: f64,
    /// Repeats per method (median wall time).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "N",
        default_value_t = 5
    )]
    repeats: usize,
    #[command(flatten)]
    out: OutArgs,
}

pub fn run(args: CompareArgs) -> Result<(), Error> {
    if args.freq_hz.len() > 16 {
        return Err(Error::InvalidOption {
            name: "--freq-hz",
            value: format!("{} frequencies", args.freq_hz.len()),
            why: "at most 16",
        });
    }
    for &f in &args.freq_hz {
        freq_flag("--freq-hz", f)?;
    }
    flag(
        "--t-end",
        args.t_end,
        0.0,
        false,
        1e4,
        "must be finite, > 0 and at most 1e4 s",
    )?;
    if !(1..=MAX_REPEATS).contains(&args.repeats) {
        return Err(Error::InvalidOption {
            name: "--repeats",
            value: format!("{}", args.repeats),
            why: "must be at least 1 and at most 1000",
        });
    }
    let dir = OutDir::create(&args.out.out, args.out.force)?;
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
    let files = jounce::paper::compare_figures::write(dir.path(), &all)?;
    let target = dir.commit()?;
    for f in files {
        if let Some(name) = f.file_name() {
            say!("wrote {}", target.join(name).display())?;
        }
    }
    Ok(())
}
