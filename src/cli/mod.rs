//! Command-line parsing and the commands.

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

mod bands;
mod compare;
mod frf;
mod modes;
mod out;
mod ride;
mod steady;
mod study;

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

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use jounce::error::{Spelling, clip};
use jounce::events::Observer;
use jounce::integrators::Method;
use jounce::io::SystemCsv;
use jounce::model::vehicle::file::to_toml;
use jounce::model::vehicle::{HarmonicRoad, VehicleSpec, presets};
use jounce::model::{Described, PARAM_PRESETS, QuarterCarParams, State, load_params};
use jounce::model::{HybridSystem, PiecewiseLinear};
use jounce::paper::SteadyStateOptions;
use jounce::paper::reproduce::{ReproduceOptions, reproduce};
use jounce::plot::{Chart, Envelope, Series, colors, render};
use jounce::study::Model;
use jounce::study::simulate::{SimulateRequest, check_times};
use jounce::study::sweep::{
    SWEEP_FILE, Shard, SweepPlan, SweepRequest, frequency_range, merge, write_part,
};
use jounce::{Error, Event};

use out::OutDir;

/// Exit status: bad input or an I/O failure (nothing written).
const EXIT_ERROR: u8 = 1;
/// Exit status: the command line itself could not be parsed.
const EXIT_USAGE: u8 = 2;
/// Exit status: the run ended early (Zeno, chattering, a budget, a numerical failure); the
/// files written hold the run up to that point and are complete.
const EXIT_EARLY: u8 = 3;

/// Most rows `simulate` writes (trajectory.csv and events.csv together) unless `--max-rows`.
const DEFAULT_MAX_ROWS: u64 = 50_000_000;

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
        sim: SimulateArgs,
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Steady-state sweep over frequency (--f-min, --f-max) or over any model parameter
    /// (--param PATH --from X --to Y at --freq-hz); writes DIR/sweep.csv.
    Sweep {
        #[command(flatten)]
        car: CarArgs,
        /// Lowest frequency [Hz].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        f_min: Option<f64>,
        /// Highest frequency [Hz].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        f_max: Option<f64>,
        /// A model parameter to sweep instead of the frequency, by its path in the model file:
        /// `elements[1].stiffness`, `bodies[0].mass`, `elements[1].slopes[0]`, `gravity`, or
        /// `amplitude`.
        #[arg(long, value_name = "PATH", requires_all = ["from", "to", "freq_hz"])]
        param: Option<String>,
        /// First value of --param.
        #[arg(long, allow_hyphen_values = true, value_name = "X")]
        from: Option<f64>,
        /// Last value of --param.
        #[arg(long, allow_hyphen_values = true, value_name = "Y")]
        to: Option<f64>,
        /// Excitation frequency of a --param sweep [Hz].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        freq_hz: Option<f64>,
        /// Road amplitude [m] (models other than the paper's car).
        #[arg(long, allow_hyphen_values = true, value_name = "M")]
        amplitude: Option<f64>,
        /// Number of frequencies, both ends included.
        #[arg(
            long,
            allow_hyphen_values = true,
            value_name = "N",
            default_value_t = 100
        )]
        points: usize,
        /// Compute only part K of N disjoint parts of the sweep (K counted from 1) and write
        /// it with a manifest (DIR/sweep.csv, DIR/shard.json) for `jounce merge`; for batch
        /// systems (a Slurm array job runs one part per task).
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        out: OutArgs,
    },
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
        /// Preset name: paper, quarter-car-stops, half-car, full-car (model files), or
        /// paper-as-printed (a parameter file).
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
    /// ISO 2631-1 frequency weighting magnitudes (Wk vertical, Wd horizontal).
    Weighting {
        /// The weighting: wk or wd.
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

/// Where a command writes.
#[derive(Args, Debug, Clone)]
pub struct OutArgs {
    /// Output folder. Written whole or not at all (through a temporary folder beside it); an
    /// existing non-empty folder is refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Replace an existing output folder.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct CarArgs {
    /// Built-in model: paper (reproduces the paper's results), paper-as-printed,
    /// quarter-car-stops, half-car or full-car (see `jounce preset --list`).
    #[arg(
        long,
        value_name = "NAME",
        default_value = "paper",
        conflicts_with_all = ["config", "model"]
    )]
    preset: String,
    /// Quarter-car parameter file (TOML, or JSON by a .json extension) with m1, m2, c1, k1,
    /// k2, c2_compression, c2_rebound (`jounce preset paper --params` prints one).
    #[arg(long, value_name = "FILE", conflicts_with = "model")]
    config: Option<PathBuf>,
    /// Model file (TOML, or JSON by a .json extension): bodies, elements, tracks
    /// (`jounce preset NAME` prints one).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum MethodName {
    /// The exact Laplace-interval integrator.
    Exact,
    /// Dormand-Prince 5(4) with event location.
    Rk45,
}

#[derive(Args, Debug, Clone, Copy)]
pub(crate) struct MethodArgs {
    /// Integrator.
    #[arg(long, value_enum, default_value_t = MethodName::Exact)]
    method: MethodName,
    /// Relative tolerance (rk45).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "R",
        default_value_t = 1e-10
    )]
    rtol: f64,
    /// Absolute tolerance (rk45).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "A",
        default_value_t = 1e-12
    )]
    atol: f64,
}

pub(crate) use jounce::study::check as flag;
pub(crate) use jounce::study::check_freq as freq_flag;

impl MethodArgs {
    pub(crate) fn method(&self) -> Result<Method, Error> {
        let name = match self.method {
            MethodName::Exact => "exact",
            MethodName::Rk45 => "rk45",
        };
        jounce::study::method(name, self.rtol, self.atol)
    }
}

impl CarArgs {
    pub(crate) fn car(&self) -> Result<Model, Error> {
        if let Some(path) = &self.model {
            return Model::load(path);
        }
        if let Some(path) = &self.config {
            return Model::load_params(path);
        }
        Model::preset(&self.preset)
    }

    /// The paper's car's parameters, for `reproduce` (the paper's own study): a parameter
    /// preset (`paper`, `paper-as-printed`) or a parameter file.
    fn params(&self) -> Result<QuarterCarParams, Error> {
        let not_paper = |field: &str, name: &str| Error::InvalidModel {
            field: field.into(),
            why: format!(
                "`{}`: `reproduce` runs on the paper's quarter car only (--preset paper|paper-as-printed or --config); `simulate`, `modes`, `steady`, `sweep` and `ride` take any model",
                clip(name)
            ),
        };
        if let Some(path) = &self.model {
            return Err(not_paper("--model", &path.display().to_string()));
        }
        let params = match &self.config {
            Some(path) => load_params(path)?,
            None => QuarterCarParams::preset(&self.preset).map_err(|_| {
                match Model::preset(&self.preset) {
                    Ok(_) => not_paper("--preset", &self.preset),
                    Err(e) => e,
                }
            })?,
        };
        params.validate()?;
        Ok(params)
    }
}

/// `sweep.png` and `sweep.svg`: the steady-state amplitude (half peak-to-peak) of every
/// vertical displacement over the swept value, unstable orbits marked, points without an
/// orbit left out.
fn sweep_figure(plan: &SweepPlan, rows: &[Vec<f64>], dir: &std::path::Path) -> Result<(), Error> {
    let columns = plan.columns()?;
    let n = columns.len();
    let palette = colors::CYCLE;
    let mut series = Vec::new();
    let mut unstable = Vec::new();
    for (k, name) in columns.iter().enumerate() {
        let Some(q) = name.strip_prefix("amp_").filter(|q| q.ends_with(".z")) else {
            continue;
        };
        let points: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[k])).collect();
        unstable.extend(
            rows.iter()
                .filter(|r| r[n - 4] == 1.0 && r[n - 3] == 0.0)
                .map(|r| (r[0], r[k])),
        );
        let color = palette[series.len() % palette.len()];
        series.push(Series::line(jounce::plot::legend(q, "m"), points, color));
    }
    if !unstable.is_empty() {
        series.push(
            Series::line(
                "unstable orbit (not reached)",
                unstable,
                jounce::plot::colors::MARK,
            )
            .markers(),
        );
    }
    let (x_label, over) = if plan.param == "f_hz" {
        ("frequency [Hz]".to_string(), "frequency".to_string())
    } else {
        (plan.param.clone(), plan.param.clone())
    };
    let at = match plan.freq_hz {
        Some(f) => format!(" at {f} Hz"),
        None => String::new(),
    };
    let chart = Chart {
        title: format!(
            "{}: steady-state amplitude over {over}, road amplitude {} m{at}",
            plan.spec.name, plan.amplitude
        ),
        x_label,
        y_label: "amplitude (half peak-to-peak) [m]".into(),
        series,
        ..Chart::default()
    };
    render(&chart, &dir.join("sweep"))?;
    Ok(())
}

/// Up to eight of `values`, then how many more.
fn shown_values(values: &[f64]) -> String {
    let mut text: Vec<String> = values.iter().take(8).map(|v| v.to_string()).collect();
    if values.len() > 8 {
        text.push(format!("and {} more", values.len() - 8));
    }
    text.join(", ")
}

/// Whether a mode, by its label (`damper=rebound bump_stop=engaged ...`), has a stop
/// engaged or a wheel in the air: the spans the figures shade.
pub(crate) fn shaded(label: &str) -> bool {
    label.contains("=engaged") || label.contains("=airborne")
}

pub(crate) fn progress_bar(n: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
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
        Command::Roots { car, json } => model_roots(&car.car()?.spec, json).map(|_| Outcome::Done),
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
            simulate(&car.car()?, &sim, method, &out)
        }
        Command::Sweep {
            car,
            f_min,
            f_max,
            param,
            from,
            to,
            freq_hz,
            amplitude,
            points,
            shard,
            method,
            out,
        } => {
            let model = car.car()?;
            let request = SweepRequest {
                f_min,
                f_max,
                param,
                from,
                to,
                freq_hz,
                amplitude,
                points,
                method: method.method()?,
            };
            let plan = SweepPlan::new(&model, &request)?;
            let shard = shard.as_deref().map(Shard::parse).transpose()?;
            if let Some(sh) = shard {
                sh.check(plan.len())?;
            }
            let dir = OutDir::create(&out.out, out.force)?;
            let n = shard.map_or(plan.len(), |sh| sh.range(plan.len()).len());
            let pb = progress_bar(n, "sweep");
            let (unstable, failed) = match shard {
                Some(sh) => {
                    let (m, rows) = write_part(&plan, sh, dir.path(), &|| pb.inc(1))?;
                    (m.unstable, plan.not_converged(&rows))
                }
                None => {
                    let rows = plan.rows(0..plan.len(), &|| pb.inc(1))?;
                    plan.write_folder(dir.path(), &rows)?;
                    sweep_figure(&plan, &rows, dir.path())?;
                    (plan.unstable(&rows), plan.not_converged(&rows))
                }
            };
            pb.finish_and_clear();
            if unstable > 0 {
                eprintln!(
                    "warning: {unstable} of {n} points are unstable orbits (spectral radius >= 1; the `stable` column is 0): there the car does not settle to the row's response"
                );
            }
            if !failed.is_empty() {
                eprintln!(
                    "warning: {} of {n} points have no periodic orbit within the search's budget (the `converged` column is 0, their statistics NaN): {} = {}",
                    failed.len(),
                    plan.param,
                    shown_values(&failed)
                );
            }
            let path = dir.final_path(SWEEP_FILE);
            dir.commit()?;
            match shard {
                Some(sh) => say!(
                    "wrote part {}/{} ({} of {} points) to {}",
                    sh.index,
                    sh.count,
                    n,
                    plan.len(),
                    path.display()
                ),
                None => say!("wrote {}", path.display()),
            }?;
            Ok(Outcome::Done)
        }
        Command::Merge { parts, out } => {
            let dir = OutDir::create(&out.out, out.force)?;
            let merged = merge(&parts, dir.path())?;
            let path = dir.final_path(&merged.file);
            dir.commit()?;
            let rows = merged.rows;
            if merged.unstable > 0 {
                eprintln!(
                    "warning: {} of {rows} points are unstable orbits (the `stable` column is 0)",
                    merged.unstable
                );
            }
            if merged.not_converged > 0 {
                eprintln!(
                    "warning: {} of {rows} points have no periodic orbit (the `converged` column is 0, their statistics NaN)",
                    merged.not_converged
                );
            }
            say!(
                "merged {} parts ({rows} rows) into {}",
                parts.len(),
                path.display()
            )?;
            Ok(Outcome::Done)
        }
        Command::Reproduce {
            car,
            out,
            f_min,
            f_max,
            points,
            method,
        } => {
            let opts = ReproduceOptions {
                params: car.params()?,
                f_min,
                f_max,
                points,
                steady: SteadyStateOptions {
                    method: method.method()?,
                    ..Default::default()
                },
                ..Default::default()
            };
            frequency_range(f_min, f_max, points)?;
            let dir = OutDir::create(&out.out, out.force)?;
            let pb = ProgressBar::hidden();
            let report = reproduce(
                dir.path(),
                &opts,
                &|n| {
                    pb.set_length(n as u64);
                    pb.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                    pb.set_style(
                        ProgressStyle::with_template(
                            "{msg} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})",
                        )
                        .unwrap_or_else(|_| ProgressStyle::default_bar())
                        .progress_chars("=> "),
                    );
                    pb.set_message("sweep");
                },
                &|| pb.inc(1),
            )?;
            pb.finish_and_clear();
            let target = dir.commit()?;
            say!(
                "wrote {} files to {} in {:.2} s (sweep {:.2} s)",
                report.files.len(),
                target.display(),
                report.total_seconds,
                report.sweep_seconds
            )?;
            say!(
                "Fig. 13 slope: {:.6} 1/Hz with sqrt(2) rms (paper -0.27953), {:.6} 1/Hz with half peak-to-peak (Eq. 15: {:.6})",
                report.fig13.fit_rms.slope,
                report.fig13.fit_amp.slope,
                report.fig13.slope_eq15
            )?;
            say!("see {}", target.join("summary.md").display())?;
            Ok(Outcome::Done)
        }
        Command::Preset { name, list, params } => {
            if list {
                say!("{:<20} {:<8} what", "name", "states")?;
                for (n, d) in presets::NAMES.iter().zip(presets::DESCRIPTIONS) {
                    let states = presets::preset(n)?.state_dim();
                    say!("{n:<20} {states:<8} {d}")?;
                }
                say!(
                    "{:<20} {:<8} the paper's car with the values printed in its text (m1 = 40 kg, k2 = 160 kN/m)",
                    "paper-as-printed",
                    4
                )?;
                return Ok(Outcome::Done);
            }
            let name = name.unwrap_or_default();
            if params {
                let p = QuarterCarParams::preset(&name).map_err(|_| Error::InvalidOption {
                    name: "NAME",
                    value: clip(&name),
                    why: "unknown parameter preset with --params (known: paper, paper-as-printed)",
                })?;
                let body = toml::to_string(&p).map_err(|e| Error::Config {
                    path: PathBuf::from(clip(&name)),
                    why: e.to_string(),
                })?;
                say!(
                    "# jounce quarter-car parameters, preset `{name}` (known presets: {}).\n\
                     # m1, m2 [kg]; c1, c2_compression (c-), c2_rebound (c+) [N s/m]; k1, k2 [N/m].\n{body}",
                    PARAM_PRESETS.join(", ")
                )?;
                return Ok(Outcome::Done);
            }
            let model = Model::preset(&name).map_err(|_| Error::InvalidOption {
                name: "NAME",
                value: clip(&name),
                why: "unknown preset (known: paper, paper-as-printed, quarter-car-stops, half-car, full-car; see --list)",
            })?;
            say_raw!("{}", to_toml(&model.spec)?)?;
            Ok(Outcome::Done)
        }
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
        Command::Weighting {
            filter,
            freq_hz,
            json,
        } => weighting(&filter, freq_hz.as_deref(), json).map(|_| Outcome::Done),
    }
}

/// What `simulate` runs and how much it may write.
#[derive(Args, Debug, Clone)]
struct SimulateArgs {
    /// Excitation frequency [Hz].
    #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
    freq_hz: f64,
    /// End time [s].
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    t_end: f64,
    /// Output interval of trajectory.csv [s] (default: 1/50 of the excitation period).
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    dt: Option<f64>,
    /// Step budget of the run (default: 1e9 scan steps exact, 1e6 steps rk45).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    max_steps: Option<usize>,
    /// Most rows written, trajectory.csv and events.csv together.
    #[arg(long, allow_hyphen_values = true, value_name = "N", default_value_t = DEFAULT_MAX_ROWS)]
    max_rows: u64,
    /// Road amplitude [m] (model files and the presets other than paper; required there).
    #[arg(long, allow_hyphen_values = true, value_name = "M")]
    amplitude: Option<f64>,
}

/// Streams rows to the files, counts them against the cap, shows progress, and keeps what
/// the figure draws ([`Trace`]).
struct Streamer<C, T> {
    csv: C,
    rows: u64,
    max_rows: u64,
    t_end: f64,
    pb: ProgressBar,
    trace: T,
}

impl<C, T> Streamer<C, T> {
    fn count(&mut self) -> Result<(), Error> {
        jounce::study::simulate::count_row(&mut self.rows, self.max_rows)
    }
}

/// What the trajectory figure draws, gathered as the rows stream: the envelope of each
/// vertical displacement (per-run minimum and maximum, so no peak is lost) and the spans
/// where a stop is engaged or a wheel is in the air.
struct Trace<M, F> {
    /// State index, legend, envelope.
    lines: Vec<(usize, String, Envelope)>,
    /// Shaded spans `[from, to]`.
    bands: Vec<(f64, f64)>,
    /// Spans closer than this are joined (a pixel of the figure): their number stays
    /// bounded however often the regimes switch.
    gap: f64,
    /// The last mode seen, whether it is shaded, and since when.
    last: Option<(M, bool, f64)>,
    /// Whether a mode is shaded.
    shaded: F,
}

impl<M: Copy + PartialEq, F: Fn(M) -> bool> Trace<M, F> {
    fn push<const N: usize>(&mut self, t: f64, x: &State<N>, mode: M) {
        for (i, _, env) in &mut self.lines {
            env.push(t, x[*i]);
        }
        match self.last {
            Some((m, _, _)) if m == mode => {}
            Some((_, on, since)) => {
                if on {
                    match self.bands.last_mut() {
                        Some(b) if since - b.1 <= self.gap => b.1 = t,
                        _ => self.bands.push((since, t)),
                    }
                }
                self.last = Some((mode, (self.shaded)(mode), t));
            }
            None => self.last = Some((mode, (self.shaded)(mode), t)),
        }
    }
}

impl<M, const N: usize, C, F> Observer<M, N> for Streamer<C, Trace<M, F>>
where
    M: Copy + PartialEq,
    C: Observer<M, N>,
    F: Fn(M) -> bool,
{
    fn sample(&mut self, t: f64, x: &State<N>, mode: M) -> Result<(), Error> {
        self.count()?;
        self.csv.sample(t, x, mode)?;
        self.trace.push(t, x, mode);
        self.pb.set_position((1000.0 * t / self.t_end) as u64);
        Ok(())
    }
    fn event(&mut self, e: &Event<M, N>) -> Result<(), Error> {
        self.count()?;
        self.csv.event(e)
    }
    fn span<D: jounce::integrators::DenseOutput<N> + ?Sized>(
        &mut self,
        dense: &D,
        t_a: f64,
        t_b: f64,
        mode: M,
    ) -> Result<(), Error> {
        self.csv.span(dense, t_a, t_b, mode)
    }
}

/// The checked time flags of `simulate`: (t_end, dt).
fn time_flags(a: &SimulateArgs, method: Method) -> Result<(f64, f64), Error> {
    check_times(&SimulateRequest {
        freq_hz: a.freq_hz,
        t_end: a.t_end,
        dt: a.dt,
        max_steps: a.max_steps,
        max_rows: a.max_rows,
        amplitude: a.amplitude,
        method,
    })
}

fn simulate(
    model: &Model,
    a: &SimulateArgs,
    method: Method,
    out: &OutArgs,
) -> Result<Outcome, Error> {
    let (t_end, dt) = time_flags(a, method)?;
    let road = HarmonicRoad {
        amplitude: model.amplitude(a.amplitude)?,
        freq_hz: a.freq_hz,
    };
    jounce::with_vehicle!(&model.spec, road, |car, N| {
        let ivp = car.description().ivp_at_rest(t_end);
        let what = format!(
            "{} at {} Hz, road amplitude {} m",
            model.spec.name, road.freq_hz, road.amplitude
        );
        run_streamed(&car, &ivp, a, dt, method, out, &what)
    })
}

/// Run `sys` from `ivp`, streaming `trajectory.csv` and `events.csv` (documented in
/// `columns.csv`) into the output folder.
fn run_streamed<S, const N: usize>(
    sys: &S,
    ivp: &jounce::Ivp<S::Mode, N>,
    a: &SimulateArgs,
    dt: f64,
    method: Method,
    out: &OutArgs,
    what: &str,
) -> Result<Outcome, Error>
where
    S: PiecewiseLinear<N> + HybridSystem<N> + Described<N>,
{
    let dir = OutDir::create(&out.out, out.force)?;
    let traj = dir.path().join("trajectory.csv");
    let events = dir.path().join("events.csv");
    jounce::io::system_columns(sys).write(dir.path())?;
    let pb = ProgressBar::new(1000);
    pb.set_style(
        ProgressStyle::with_template(
            "simulate [{bar:40}] {percent}% of t_end ({elapsed}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    // The figure: every vertical displacement (a body's or a wheel's `.z`), or, in a model
    // without them, its first position state; as envelopes of at most 2000 runs of rows.
    let names = sys.state_names();
    let mut picked: Vec<usize> = (0..N / 2).filter(|&i| names[i].ends_with(".z")).collect();
    if picked.is_empty() {
        picked.push(0);
    }
    let units = sys.state_units();
    let trace = Trace {
        lines: picked
            .iter()
            .map(|&i| {
                (
                    i,
                    jounce::plot::legend(&names[i], &units[i]),
                    Envelope::over(a.t_end, 2000),
                )
            })
            .collect(),
        bands: Vec::new(),
        gap: a.t_end / 2000.0,
        last: None,
        shaded: |m: S::Mode| shaded(&sys.mode_name(m)),
    };
    let mut obs = Streamer {
        csv: SystemCsv::create(sys, &traj, &events)?,
        rows: 0,
        max_rows: a.max_rows,
        t_end: a.t_end,
        pb,
        trace,
    };
    let start = std::time::Instant::now();
    let result = jounce::study::simulate::stream(sys, ivp, method, a.max_steps, dt, &mut obs);
    let seconds = start.elapsed().as_secs_f64();
    obs.pb.finish_and_clear();
    let (rows_traj, rows_events) = obs.csv.rows();
    let t_written = obs.csv.t_written;
    match result {
        // A failed write leaves nothing behind (the temporary folder is removed).
        Err(e @ Error::Io { .. }) => Err(e),
        Err(e) => {
            // The run failed part-way (a budget, the row cap, a numerical failure): keep the
            // complete rows written so far, and say so.
            obs.csv.finish()?;
            let target = dir.commit()?;
            let held = if rows_traj == 0 {
                "no rows (headers only)".to_string()
            } else {
                format!(
                    "the run up to t = {t_written} s ({rows_traj} trajectory rows, {rows_events} events); every row is complete"
                )
            };
            Ok(Outcome::Early(format!(
                "error: the run stopped early: {}\nthe files in {} hold {held}",
                e.render(Spelling::Flag),
                target.display()
            )))
        }
        Ok(sol) => {
            obs.csv.finish()?;
            let trace = obs.trace;
            let palette = colors::CYCLE;
            let series = trace
                .lines
                .into_iter()
                .enumerate()
                .map(|(k, (_, name, env))| Series::line(name, env.finish(), palette[k % 4]))
                .collect();
            let bands = {
                let mut b = trace.bands.clone();
                if let Some((_, true, since)) = trace.last {
                    b.push((since, sol.t_final));
                }
                b
            };
            render(
                &Chart {
                    title: format!("{what}: from rest to t = {} s", sol.t_final),
                    x_label: "time [s]".into(),
                    y_label: format!("displacement from static [{}]", units[picked[0]]),
                    series,
                    bands,
                    band_label: "a stop engaged or a wheel in the air".into(),
                    ..Chart::default()
                },
                &dir.path().join("trajectory"),
            )?;
            let files = [
                dir.final_path("trajectory.csv"),
                dir.final_path("events.csv"),
            ];
            let target = dir.commit()?;
            let summary = serde_json::json!({
                "method": method.name(),
                "freq_hz": a.freq_hz,
                "t_end_s": a.t_end,
                "t_final_s": sol.t_final,
                "stop": sol.stop,
                "stats": sol.stats,
                "switches": sol.stats.events,
                "final_state": sol.x_final.as_slice(),
                "final_mode": sys.mode_name(sol.mode_final),
                "wall_time_s": seconds,
                "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
            });
            say!("{summary}")?;
            if sol.stop.is_requested() {
                Ok(Outcome::Done)
            } else {
                Ok(Outcome::Early(format!(
                    "warning: the run stopped early at t = {} s of {} s: {}\nthe files in {} hold the run up to that instant ({rows_traj} trajectory rows, {rows_events} events); every row is complete",
                    sol.t_final,
                    a.t_end,
                    sol.stop,
                    target.display()
                )))
            }
        }
    }
}

/// The eigenvalues of every mode of a model (its natural frequencies and damping ratios).
fn model_roots(spec: &VehicleSpec, json: bool) -> Result<(), Error> {
    let road = HarmonicRoad {
        amplitude: 0.0,
        freq_hz: 1.0,
    };
    let modes = jounce::with_vehicle!(spec, road, |car, N| {
        let v = car.description();
        let count = jounce::model::Declare::mode_count(v);
        let mut rows = Vec::new();
        for m in 0..count.min(MAX_ROOT_MODES) {
            let mode = jounce::model::vehicle::VehicleMode(m as u32);
            let a = car.matrix(mode);
            let ev = a
                .try_schur(1e-14, 100_000)
                .map(|s| s.complex_eigenvalues())
                .ok_or(Error::LinearAlgebra {
                    mode: v.mode_label(mode),
                    what: "the eigenvalue iteration did not converge",
                })?;
            let mut roots: Vec<(f64, f64)> = ev.iter().map(|z| (z.re, z.im)).collect();
            roots.sort_by(|p, q| {
                (p.0 * p.0 + p.1 * p.1)
                    .total_cmp(&(q.0 * q.0 + q.1 * q.1))
                    .then(q.1.total_cmp(&p.1))
            });
            rows.push((v.mode_label(mode), roots));
        }
        (rows, count)
    });
    let (rows, count) = modes;
    if json {
        let modes: Vec<serde_json::Value> = rows
            .iter()
            .map(|(m, r)| {
                serde_json::json!({
                    "mode": m,
                    "roots": r.iter().map(|&(a, b)| [a, b]).collect::<Vec<_>>(),
                })
            })
            .collect();
        say!(
            "{}",
            serde_json::json!({ "model": spec.name, "modes": modes, "mode_count": count })
        )?;
    } else {
        say!(
            "{:>18} {:>18} {:>12} {:>10}  mode",
            "real [1/s]",
            "imag [rad/s]",
            "f_n [Hz]",
            "zeta"
        )?;
        for (m, r) in &rows {
            for &(re, im) in r {
                let wn = re.hypot(im);
                let zeta = if wn > 0.0 { -re / wn } else { f64::NAN };
                say!(
                    "{re:>18.10} {im:>18.10} {:>12.6} {zeta:>10.6}  {m}",
                    wn / (2.0 * std::f64::consts::PI)
                )?;
            }
        }
        if count > rows.len() {
            say!("({} of {count} modes shown)", rows.len())?;
        }
    }
    Ok(())
}

/// Most modes `roots` lists.
const MAX_ROOT_MODES: usize = 256;

/// Most frequencies `weighting` evaluates.
const MAX_WEIGHTING_FREQS: usize = 10_000;

fn weighting(filter: &str, freqs: Option<&str>, json: bool) -> Result<(), Error> {
    use jounce::analysis::weighting::{Weighting, third_octave_bands};
    let w = Weighting::from_name(filter)?;
    let freqs: Vec<f64> = match freqs {
        None => third_octave_bands().iter().map(|b| b.0).collect(),
        Some(list) => {
            let parts: Vec<&str> = list.split(',').map(str::trim).collect();
            if parts.len() > MAX_WEIGHTING_FREQS {
                return Err(Error::InvalidOption {
                    name: "--freq-hz",
                    value: format!("{} frequencies", parts.len()),
                    why: "at most 10000 frequencies",
                });
            }
            parts
                .iter()
                .map(|p| {
                    p.parse::<f64>()
                        .ok()
                        .filter(|f| f.is_finite() && *f > 0.0 && *f <= 1e6)
                        .ok_or_else(|| Error::InvalidOption {
                            name: "--freq-hz",
                            value: clip(p),
                            why: "each frequency must be a number, finite, > 0 and at most 1e6 Hz",
                        })
                })
                .collect::<Result<_, _>>()?
        }
    };
    if json {
        let rows: Vec<serde_json::Value> = freqs
            .iter()
            .map(|&f| serde_json::json!({ "f_hz": f, "magnitude": w.magnitude(f) }))
            .collect();
        say!(
            "{}",
            serde_json::json!({ "filter": w.name(), "values": rows })
        )?;
    } else {
        say!("{:>12} {:>14} {:>10}", "f [Hz]", "|W|", "dB")?;
        for f in freqs {
            let m = w.magnitude(f);
            say!("{f:>12} {m:>14.6} {:>10.3}", 20.0 * m.log10())?;
        }
    }
    Ok(())
}
