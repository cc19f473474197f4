//! Command-line parsing and the commands: the `Command` enum and its dispatch live here,
//! each command in its own file (`simulate`, `sweep` with `merge`, `steady`, `ride`, `study`,
//! `frf`, `modes`, `compare`, `fit` for `fit-damper`, `paper` for `reproduce` and `preset`,
//! `tables` for `roots` and `weighting`), the argument groups they share in `args`, the
//! all-or-nothing output folder in `out`.

/// `println!` to standard output that returns a write error (a closed pipe, a full disk)
/// as an [`Error`] instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::stdout_error)
    }};
}

/// [`say!`] without the newline (`print!`).
macro_rules! say_raw {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::stdout_error)
    }};
}

mod args;
mod bands;
mod compare;
mod fit;
mod frf;
mod modes;
mod out;
mod paper;
mod ride;
mod simulate;
mod steady;
mod study;
mod sweep;
mod tables;

/// A failed write to standard output, as an error that names it.
pub(crate) fn stdout_error(source: std::io::Error) -> Error {
    Error::Io {
        path: PathBuf::from("standard output"),
        source,
    }
}

/// Whether `e` is a write to standard output whose reader went away (`| head`): the output
/// was not wanted any more, so the command ends quietly, as the standard tools do.
fn closed_stdout(e: &Error) -> bool {
    matches!(e, Error::Io { path, source }
        if source.kind() == std::io::ErrorKind::BrokenPipe && path.as_os_str() == "standard output")
}

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use jounce::Error;
use jounce::error::{Spelling, clip};
use jounce::model::vehicle::HarmonicRoad;

/// Exit status: bad input or an I/O failure (nothing written).
const EXIT_ERROR: u8 = 1;
/// Exit status: the command line itself could not be parsed.
const EXIT_USAGE: u8 = 2;
/// Exit status: the run ended early (Zeno, chattering, a budget, a numerical failure); the
/// files written hold the run up to that point and are complete.
const EXIT_EARLY: u8 = 3;

/// What `--help` says about the files' units.
const UNITS: &str = "\
Units: SI (m, m/s, m/s^2, N, s, Hz). The paper's car (--preset paper|paper-as-printed, --config) \
is in units of its road amplitude: --amplitude defaults to 1 there, so its lengths are in road \
amplitudes. Every output folder has columns.csv (file, column, unit, meaning) documenting every \
column of its CSV files; headers carry names only, and text fields with commas are quoted. \
`reproduce` writes the paper's own quantities (delta0, omega delta0, omega t); its summary.md \
says which.";

#[derive(Parser, Debug)]
#[command(
    name = "jounce",
    version,
    about = "Hybrid-system simulation of piecewise-linear vehicles (the paper's asymmetric-damper quarter car, quarter, half and full cars, model files), exact and RK45",
    after_help = UNITS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Characteristic roots of every mode (for the paper's car: its Table 1).
    Roots {
        #[command(flatten)]
        car: CarArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Modes of vibration: per regime (by default every regime the model can take at rest,
    /// the one it is in first), each mode's damped and undamped natural frequency, damping
    /// ratio and shape, labelled by the degrees of freedom that hold most of its kinetic
    /// energy (heave, pitch, roll, wheel hop).
    Modes {
        #[command(flatten)]
        car: CarArgs,
        /// Which regimes: rest (every regime the model can take at rest), nominal (the one
        /// it is in at rest), all (every combination, at most 256 shown), or
        /// ELEMENT=REGIME[,ELEMENT=REGIME...] (the regime at rest with these elements
        /// changed).
        #[arg(long, value_name = "WHICH", default_value = "rest")]
        regime: String,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Simulate a model from rest; writes DIR/trajectory.csv and DIR/events.csv (and, for
    /// vehicle models, DIR/columns.csv with every column's unit), trajectory.png/svg (the
    /// vertical displacements, stops engaged and wheels in the air shaded) and prints a JSON
    /// summary.
    Simulate {
        #[command(flatten)]
        car: CarArgs,
        #[command(flatten)]
        sim: simulate::SimulateArgs,
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Steady-state sweep over frequency (--f-min, --f-max) or over any model parameter
    /// (--param PATH --from X --to Y at --freq-hz); writes DIR/sweep.csv.
    Sweep(sweep::SweepArgs),
    /// Join the parts of a sharded sweep or study (`jounce sweep|study ... --shard K/N`) into
    /// DIR/sweep.csv or DIR/study.csv, byte for byte the file the unsharded run writes;
    /// checks that every part is there once, from the same study, unaltered.
    Merge {
        /// The part folders, in any order.
        #[arg(value_name = "PART", required = true)]
        parts: Vec<PathBuf>,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Reproduce the paper: Table 1, Figures 3-13 (PNG, SVG, CSV), sweep.csv, summary.md.
    Reproduce {
        #[command(flatten)]
        car: CarArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Lowest sweep frequency [Hz].
        #[arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            default_value_t = 0.5
        )]
        f_min: f64,
        /// Highest sweep frequency [Hz].
        #[arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            default_value_t = 20.0
        )]
        f_max: f64,
        /// Sweep points.
        #[arg(
            long,
            allow_hyphen_values = true,
            value_name = "N",
            default_value_t = 100
        )]
        points: usize,
        #[command(flatten)]
        method: MethodArgs,
    },
    /// Print a preset as a TOML model file (edit it and pass it with --model), or list them.
    Preset {
        /// Preset name: paper, quarter-car-stops, half-car, full-car, half-car-seat,
        /// quarter-car-friction, quarter-car-skyhook, quarter-car-skyhook-100hz (model files),
        /// or paper-as-printed (a parameter file).
        #[arg(required_unless_present = "list")]
        name: Option<String>,
        /// List the presets.
        #[arg(long, conflicts_with = "name")]
        list: bool,
        /// Print the quarter car's parameter file for --config instead (paper,
        /// paper-as-printed).
        #[arg(long)]
        params: bool,
    },
    /// Work-precision comparison of the integrators on the quarter car; writes CSV and figures.
    Compare(compare::CompareArgs),
    /// Periodic steady state of any model under harmonic road input: writes DIR/statistics.csv
    /// (every state and output: mean, r.m.s. of the alternating part, half peak-to-peak,
    /// harmonics), period.csv (one period), loops.csv (every damper's force and velocity),
    /// floquet.csv (the Floquet multipliers), period.png and loops.png, and prints a JSON
    /// summary.
    Steady {
        #[command(flatten)]
        car: CarArgs,
        /// Excitation frequency [Hz].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        freq_hz: f64,
        /// Road amplitude [m] (required except for the paper's car, which is in units of
        /// the road amplitude).
        #[arg(long, allow_hyphen_values = true, value_name = "M")]
        amplitude: Option<f64>,
        #[command(flatten)]
        method: MethodArgs,
        /// Fail (exit 1, nothing written) when the orbit found is not stable (a Floquet
        /// multiplier on or outside the unit circle); without it such an orbit is written with
        /// a warning.
        #[arg(long)]
        require_stable: bool,
        #[command(flatten)]
        out: OutArgs,
    },
    /// A vehicle over a road at a speed: ISO 2631-1 weighted acceleration (r.m.s., VDV,
    /// crest factor), suspension travel, dynamic tyre load, time on the stops and in the air;
    /// writes DIR/metrics.csv and metrics.md (name, value, unit), psd.csv and psd.png/svg
    /// (Welch), history.csv and history.png/svg, columns.csv; prints a JSON summary.
    Ride(ride::RideArgs),
    /// Frequency response of a model's linear system to the road: DIR/frf.csv (magnitude and
    /// phase of every output per metre of road), a Bode figure per output, and with --road
    /// iso8608:CLASS the response PSD and its r.m.s. (DIR/rms.csv).
    Frf(frf::FrfArgs),
    /// Ride study: the ride metrics of `ride` over a grid of model fields (--grid
    /// PATH=FROM:TO:N, by name: damper.slopes[0], body.mass) and speeds, each the mean and
    /// standard deviation over --seeds of the random road; writes DIR/study.csv, columns.csv
    /// and carpet.png/svg (comfort against road holding).
    Study(study::StudyArgs),
    /// Fit a damper's slopes and breakpoints to measured points (a dynamometer's velocity
    /// and force in a CSV file) by least squares; prints the model-file fragment with the
    /// fit's r.m.s. and largest error (and with --out writes it, fit.csv and a figure).
    FitDamper(fit::FitArgs),
    /// ISO 2631-1 frequency weighting magnitudes (Wk vertical, Wd horizontal, We rotational).
    Weighting {
        /// The weighting: wk, wd or we.
        #[arg(long, value_name = "NAME")]
        filter: String,
        /// Frequencies [Hz], comma-separated (default: the one-third-octave bands of
        /// ISO 2631-1 Table 3, 0.1 to 400 Hz).
        #[arg(long, value_name = "F1,F2,...", allow_hyphen_values = true)]
        freq_hz: Option<String>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) use args::{CarArgs, MethodArgs, OutArgs};
pub(crate) use jounce::study::check as flag;
pub(crate) use jounce::study::check_freq as freq_flag;

/// Whether a mode, by its label (`damper=rebound bump_stop=engaged ...`), has a stop
/// engaged or a wheel in the air: the spans the figures shade.
pub(crate) fn shaded(label: &str) -> bool {
    label.contains("=engaged") || label.contains("=airborne")
}

/// A progress bar over `n` items, labelled `what`.
pub(crate) fn progress_bar(n: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    pb.set_style(bar_style(COUNT_TEMPLATE));
    pb.set_message(what.to_string());
    pb
}

/// The template of a bar over a number of items.
pub(crate) const COUNT_TEMPLATE: &str = "{msg} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})";

/// A progress bar over a run's simulated time, in thousandths of its end, drawn by
/// `template`.
pub(crate) fn time_bar(template: &str) -> ProgressBar {
    let pb = ProgressBar::new(1000);
    pb.set_style(bar_style(template));
    pb
}

/// The bars' style drawn by `template` (the default bar if it does not parse).
pub(crate) fn bar_style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
}

/// Six significant figures, in plain notation where that reads well (metrics.md, the
/// fit-damper header).
pub(crate) fn six_figures(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&v.abs()) {
        let digits = (5 - v.abs().log10().floor().max(-3.0) as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    }
}

/// The outcome of a command that may end early with its files kept.
enum Outcome {
    Done,
    Early(String),
}

pub fn main() -> ExitCode {
    out::remove_partial_output_on_signals();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(EXIT_USAGE)
                } else {
                    ExitCode::SUCCESS
                };
            }
            let msg = e.render().to_string();
            let mut line = msg
                .lines()
                .next()
                .unwrap_or("error: invalid arguments")
                .to_string();
            // Quote at most ~200 characters of what the user typed, keeping the flag's name.
            if let Some(clap::error::ContextValue::String(v)) =
                e.get(clap::error::ContextKind::InvalidValue)
            {
                line = line.replace(v.as_str(), &clip(v));
            }
            if e.kind() == ErrorKind::MissingRequiredArgument
                && let Some(clap::error::ContextValue::Strings(args)) =
                    e.get(clap::error::ContextKind::InvalidArg)
            {
                line = format!("{} {}", line.trim_end_matches(':'), args.join(", "));
            }
            if line.len() > 1000 {
                line = clip(&line);
            }
            eprintln!("{line}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    match run(cli) {
        Ok(Outcome::Done) => ExitCode::SUCCESS,
        Ok(Outcome::Early(msg)) => {
            eprintln!("{msg}");
            ExitCode::from(EXIT_EARLY)
        }
        Err(e) if closed_stdout(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", out::as_target(e).render(Spelling::Flag));
            ExitCode::from(EXIT_ERROR)
        }
    }
}

fn run(cli: Cli) -> Result<Outcome, Error> {
    match cli.command {
        Command::Roots { car, json } => {
            tables::model_roots(&car.car()?.spec, json).map(|_| Outcome::Done)
        }
        Command::Modes { car, regime, json } => {
            modes::run(&car, &regime, json).map(|_| Outcome::Done)
        }
        Command::Simulate {
            car,
            sim,
            method,
            out,
        } => {
            let method = method.method()?;
            simulate::simulate(&car.car()?, &sim, method, &out)
        }
        Command::Sweep(args) => sweep::run(&args),
        Command::Merge { parts, out } => sweep::merge_parts(&parts, &out),
        Command::Reproduce {
            car,
            out,
            f_min,
            f_max,
            points,
            method,
        } => paper::reproduce_paper(&car, &out, (f_min, f_max, points), &method),
        Command::Preset { name, list, params } => paper::preset(name, list, params),
        Command::Compare(args) => compare::run(args).map(|_| Outcome::Done),
        Command::Steady {
            car,
            freq_hz,
            amplitude,
            method,
            require_stable,
            out,
        } => {
            freq_flag("--freq-hz", freq_hz)?;
            let method = method.method()?;
            let model = car.car()?;
            let road = HarmonicRoad {
                amplitude: model.amplitude(amplitude)?,
                freq_hz,
            };
            steady::run(&model.spec, road, method, require_stable, &out).map(|_| Outcome::Done)
        }
        Command::Ride(args) => ride::run(&args).map(|_| Outcome::Done),
        Command::Study(args) => study::run(&args).map(|_| Outcome::Done),
        Command::Frf(args) => frf::run(&args).map(|_| Outcome::Done),
        Command::FitDamper(args) => fit::run(&args).map(|_| Outcome::Done),
        Command::Weighting {
            filter,
            freq_hz,
            json,
        } => tables::weighting(&filter, freq_hz.as_deref(), json).map(|_| Outcome::Done),
    }
}
