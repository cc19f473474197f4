//! Command-line parsing and the commands.

mod compare;
mod out;
mod ride;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use jounce::analysis::{
    MAX_SWEEP_POINTS, Method, SteadyStateOptions, SweepOptions, frequency_grid, sweep,
};
use jounce::events::Observer;
use jounce::exact::Exact;
use jounce::integrators::{Dopri5, MIN_RTOL};
use jounce::io::{COLUMNS, QuarterCarCsv, SystemCsv, clip, load_params, write_sweep};
use jounce::model::quarter_car::{PRESETS, characteristic_roots};
use jounce::model::vehicle::file::{load_model, to_toml};
use jounce::model::vehicle::{HarmonicRoad, VehicleSpec, presets};
use jounce::model::{DamperMode, QuarterCar, QuarterCarParams, State};
use jounce::model::{HybridSystem, PiecewiseLinear};
use jounce::paper::reproduce::{ReproduceOptions, reproduce};
use jounce::{Error, Event, SaveAt, Solution, SolveOptions, solve_observed};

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
/// Highest excitation frequency accepted \[Hz\].
const MAX_FREQ_HZ: f64 = 1e5;
/// Longest simulated time accepted \[s\].
const MAX_T_END: f64 = 1e9;

#[derive(Parser, Debug)]
#[command(
    name = "jounce",
    version,
    about = "Hybrid-system simulation of piecewise-linear vehicles (the paper's asymmetric-damper quarter car, quarter, half and full cars, model files), exact and RK45",
    after_help = COLUMNS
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
    /// Simulate a model from rest; writes DIR/trajectory.csv and DIR/events.csv (and, for
    /// vehicle models, DIR/columns.csv with every column's unit) and prints a JSON summary.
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
        /// Lowest frequency \[Hz\].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        f_min: Option<f64>,
        /// Highest frequency \[Hz\].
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
        /// Excitation frequency of a --param sweep \[Hz\].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        freq_hz: Option<f64>,
        /// Road amplitude \[m\] (models other than the paper's car).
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
        #[command(flatten)]
        method: MethodArgs,
        #[command(flatten)]
        out: OutArgs,
    },
    /// Reproduce the paper: Table 1, Figures 3-13 (PNG, SVG, CSV), sweep.csv, summary.md.
    Reproduce {
        #[command(flatten)]
        car: CarArgs,
        #[command(flatten)]
        out: OutArgs,
        /// Lowest sweep frequency \[Hz\].
        #[arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            default_value_t = 0.5
        )]
        f_min: f64,
        /// Highest sweep frequency \[Hz\].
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
    /// (every state and output: mean, r.m.s. of the alternating part, half peak-to-peak) and
    /// DIR/floquet.csv (the Floquet multipliers), and prints a JSON summary.
    Steady {
        #[command(flatten)]
        car: CarArgs,
        /// Excitation frequency \[Hz\].
        #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
        freq_hz: f64,
        /// Road amplitude \[m\] (required except for the paper's car, which is in units of
        /// the road amplitude).
        #[arg(long, allow_hyphen_values = true, value_name = "M")]
        amplitude: Option<f64>,
        #[command(flatten)]
        out: OutArgs,
    },
    /// A vehicle over a road at a speed: ISO 2631-1 weighted acceleration (r.m.s., VDV,
    /// crest factor), suspension travel, dynamic tyre load, time on the stops and in the air;
    /// writes DIR/metrics.csv and metrics.md (name, value, unit), psd.csv and psd.png/svg
    /// (Welch), history.csv and history.png/svg, columns.csv; prints a JSON summary.
    Ride(ride::RideArgs),
    /// ISO 2631-1 frequency weighting magnitudes (Wk vertical, Wd horizontal).
    Weighting {
        /// The weighting: wk or wd.
        #[arg(long, value_name = "NAME")]
        filter: String,
        /// Frequencies \[Hz\], comma-separated (default: the one-third-octave bands of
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

/// What a command runs on: the paper's quarter car (its own code, columns and analyses) or
/// a vehicle model.
pub(crate) enum Car {
    QuarterCar(QuarterCarParams),
    Vehicle(VehicleSpec),
}

#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum MethodName {
    /// The exact Laplace-interval integrator.
    Exact,
    /// Dormand-Prince 5(4) with event location.
    Rk45,
}

#[derive(Args, Debug, Clone, Copy)]
struct MethodArgs {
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

/// Check a numeric flag: finite and inside `(lo, hi]` (or `[lo, hi]` when `lo_inclusive`).
pub(crate) fn flag(
    name: &'static str,
    v: f64,
    lo: f64,
    lo_inclusive: bool,
    hi: f64,
    why: &'static str,
) -> Result<f64, Error> {
    let above = if lo_inclusive { v >= lo } else { v > lo };
    if v.is_finite() && above && v <= hi {
        Ok(v)
    } else {
        Err(Error::InvalidOption {
            name,
            value: clip(&format!("{v}")),
            why,
        })
    }
}

fn freq_flag(name: &'static str, v: f64) -> Result<f64, Error> {
    flag(
        name,
        v,
        0.0,
        false,
        MAX_FREQ_HZ,
        "must be finite, > 0 and at most 1e5 Hz",
    )
}

impl MethodArgs {
    fn method(&self) -> Result<Method, Error> {
        match self.method {
            MethodName::Exact => Ok(Method::Exact),
            MethodName::Rk45 => {
                flag(
                    "--rtol",
                    self.rtol,
                    MIN_RTOL,
                    true,
                    1.0 - f64::EPSILON,
                    "must lie in [2.2e-14, 1)",
                )?;
                flag(
                    "--atol",
                    self.atol,
                    0.0,
                    true,
                    1e300,
                    "must be finite and >= 0",
                )?;
                Ok(Method::Rk45 {
                    rtol: self.rtol,
                    atol: self.atol,
                })
            }
        }
    }
}

impl CarArgs {
    pub(crate) fn car(&self) -> Result<Car, Error> {
        if let Some(path) = &self.model {
            return Ok(Car::Vehicle(load_model(path)?));
        }
        if let Some(path) = &self.config {
            let p = load_params(path)?;
            p.validate()?;
            return Ok(Car::QuarterCar(p));
        }
        match self.preset.as_str() {
            "paper" | "paper-as-printed" => {
                let p = QuarterCarParams::preset(&self.preset)?;
                p.validate()?;
                Ok(Car::QuarterCar(p))
            }
            name => presets::preset(name)
                .map(Car::Vehicle)
                .map_err(|_| Error::InvalidOption {
                    name: "--preset",
                    value: clip(name),
                    why: "unknown preset (known: paper, paper-as-printed, quarter-car-stops, half-car, full-car)",
                }),
        }
    }

    /// The quarter car's parameters, for the commands that only the paper's car has so far.
    fn params(&self) -> Result<QuarterCarParams, Error> {
        match self.car()? {
            Car::QuarterCar(p) => Ok(p),
            Car::Vehicle(spec) => Err(Error::InvalidModel {
                field: if self.model.is_some() {
                    "--model".into()
                } else {
                    "--preset".into()
                },
                why: format!(
                    "`{}`: `reproduce` runs on the paper's quarter car only (--preset paper|paper-as-printed or --config); `simulate`, `roots`, `steady` and `sweep` take any model",
                    clip(&spec.name)
                ),
            }),
        }
    }
}

fn progress_bar(n: usize, what: &str) -> ProgressBar {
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
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

fn steady_options(method: Method) -> SweepOptions {
    SweepOptions {
        steady: SteadyStateOptions {
            method,
            ..Default::default()
        },
    }
}

fn points_flag(points: usize) -> Result<usize, Error> {
    if (2..=MAX_SWEEP_POINTS).contains(&points) {
        Ok(points)
    } else {
        Err(Error::InvalidOption {
            name: "--points",
            value: format!("{points}"),
            why: "must be at least 2 and at most 100000",
        })
    }
}

fn sweep_range(f_min: f64, f_max: f64, points: usize) -> Result<Vec<f64>, Error> {
    freq_flag("--f-min", f_min)?;
    freq_flag("--f-max", f_max)?;
    if f_max <= f_min {
        return Err(Error::InvalidOption {
            name: "--f-max",
            value: format!("{f_max}"),
            why: "must be greater than --f-min",
        });
    }
    frequency_grid(f_min, f_max, points_flag(points)?)
}

fn run(cli: Cli) -> Result<Outcome, Error> {
    match cli.command {
        Command::Roots { car, json } => match car.car()? {
            Car::QuarterCar(p) => roots(&p, json).map(|_| Outcome::Done),
            Car::Vehicle(spec) => model_roots(&spec, json).map(|_| Outcome::Done),
        },
        Command::Simulate {
            car,
            sim,
            method,
            out,
        } => {
            let method = method.method()?;
            match car.car()? {
                Car::QuarterCar(params) => {
                    if let Some(a) = sim.amplitude
                        && a != 1.0
                    {
                        return Err(Error::InvalidOption {
                            name: "--amplitude",
                            value: clip(&format!("{a}")),
                            why: "the paper's car (--preset paper, --config) works in units of the road amplitude; for a physical amplitude run its model file: `jounce preset paper > paper.toml`, then --model paper.toml",
                        });
                    }
                    simulate(&params, &sim, method, &out)
                }
                Car::Vehicle(spec) => simulate_model(&spec, &sim, method, &out),
            }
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
            method,
            out,
        } => {
            let need = |name: &'static str, v: Option<f64>| {
                v.ok_or(Error::InvalidOption {
                    name,
                    value: "(missing)".into(),
                    why: "required for a frequency sweep (or sweep a model parameter with --param)",
                })
            };
            let (spec, amplitude) = match car.car()? {
                Car::QuarterCar(params) if param.is_none() && amplitude.is_none() => {
                    let method = method.method()?;
                    let freqs =
                        sweep_range(need("--f-min", f_min)?, need("--f-max", f_max)?, points)?;
                    let dir = OutDir::create(&out.out, out.force)?;
                    let pb = progress_bar(freqs.len(), "sweep");
                    let pts = sweep(&params, &freqs, &steady_options(method), &|| pb.inc(1))?;
                    pb.finish_and_clear();
                    write_sweep(&dir.path().join("sweep.csv"), &pts)?;
                    let path = dir.final_path("sweep.csv");
                    dir.commit()?;
                    println!("wrote {}", path.display());
                    return Ok(Outcome::Done);
                }
                Car::QuarterCar(params) => (
                    presets::paper(&params),
                    road_amplitude(Some(amplitude.unwrap_or(1.0)))?,
                ),
                Car::Vehicle(spec) => (spec, road_amplitude(amplitude)?),
            };
            let (name, values, f) = match &param {
                None => (
                    "f_hz".to_string(),
                    sweep_range(need("--f-min", f_min)?, need("--f-max", f_max)?, points)?,
                    None,
                ),
                Some(p) => {
                    let (a, b) = (need("--from", from)?, need("--to", to)?);
                    for (n, v) in [("--from", a), ("--to", b)] {
                        flag(n, v, -1e300, true, 1e300, "must be finite")?;
                    }
                    let n = points_flag(points)?;
                    let values = (0..n)
                        .map(|i| {
                            if n == 1 {
                                a
                            } else {
                                a + (b - a) * i as f64 / (n - 1) as f64
                            }
                        })
                        .collect();
                    (
                        p.clone(),
                        values,
                        Some(freq_flag("--freq-hz", need("--freq-hz", freq_hz)?)?),
                    )
                }
            };
            model_sweep(&spec, amplitude, &name, &values, f, &out).map(|_| Outcome::Done)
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
            sweep_range(f_min, f_max, points)?;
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
            println!(
                "wrote {} files to {} in {:.2} s (sweep {:.2} s)",
                report.files.len(),
                target.display(),
                report.total_seconds,
                report.sweep_seconds
            );
            println!(
                "Fig. 13 slope: {:.6} 1/Hz with sqrt(2) rms (paper -0.27953), {:.6} 1/Hz with half peak-to-peak (Eq. 15: {:.6})",
                report.fig13.fit_rms.slope, report.fig13.fit_amp.slope, report.fig13.slope_eq15
            );
            println!("see {}", target.join("summary.md").display());
            Ok(Outcome::Done)
        }
        Command::Preset { name, list, params } => {
            if list {
                println!("{:<20} {:<8} what", "name", "states");
                for (n, d) in presets::NAMES.iter().zip(presets::DESCRIPTIONS) {
                    let states = presets::preset(n)?.state_dim();
                    println!("{n:<20} {states:<8} {d}");
                }
                println!(
                    "{:<20} {:<8} the paper's car with the values printed in its text (parameter preset; --params)",
                    "paper-as-printed", 4
                );
                return Ok(Outcome::Done);
            }
            let name = name.unwrap_or_default();
            if params || name == "paper-as-printed" {
                let p = QuarterCarParams::preset(&name).map_err(|_| Error::InvalidOption {
                    name: "NAME",
                    value: clip(&name),
                    why: "unknown parameter preset with --params (known: paper, paper-as-printed)",
                })?;
                let body = toml::to_string(&p).map_err(|e| Error::Config {
                    path: PathBuf::from(clip(&name)),
                    why: e.to_string(),
                })?;
                println!(
                    "# jounce quarter-car parameters, preset `{name}` (known presets: {}).\n\
                     # m1, m2 [kg]; c1, c2_compression (c-), c2_rebound (c+) [N s/m]; k1, k2 [N/m].\n{body}",
                    PRESETS.join(", ")
                );
                return Ok(Outcome::Done);
            }
            let spec = presets::preset(&name).map_err(|_| Error::InvalidOption {
                name: "NAME",
                value: clip(&name),
                why: "unknown preset (known: paper, paper-as-printed, quarter-car-stops, half-car, full-car; see --list)",
            })?;
            print!("{}", to_toml(&spec)?);
            Ok(Outcome::Done)
        }
        Command::Compare(args) => compare::run(args).map(|_| Outcome::Done),
        Command::Steady {
            car,
            freq_hz,
            amplitude,
            out,
        } => {
            freq_flag("--freq-hz", freq_hz)?;
            let (spec, amplitude) = match car.car()? {
                Car::QuarterCar(p) => {
                    if let Some(a) = amplitude
                        && a != 1.0
                    {
                        return Err(Error::InvalidOption {
                            name: "--amplitude",
                            value: clip(&format!("{a}")),
                            why: "the paper's car (--preset paper, --config) works in units of the road amplitude; use --model with `jounce preset paper` output for a physical amplitude",
                        });
                    }
                    (presets::paper(&p), 1.0)
                }
                Car::Vehicle(spec) => (spec, road_amplitude(amplitude)?),
            };
            steady(&spec, HarmonicRoad { amplitude, freq_hz }, &out).map(|_| Outcome::Done)
        }
        Command::Ride(args) => ride::run(&args).map(|_| Outcome::Done),
        Command::Weighting {
            filter,
            freq_hz,
            json,
        } => weighting(&filter, freq_hz.as_deref(), json).map(|_| Outcome::Done),
    }
}

fn roots(params: &QuarterCarParams, json: bool) -> Result<(), Error> {
    if json {
        let modes: Vec<serde_json::Value> = DamperMode::ALL
            .iter()
            .map(|&m| {
                let r = characteristic_roots(params, m);
                serde_json::json!({
                    "mode": m.name(),
                    "c2": params.c2(m),
                    "roots": r.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
                })
            })
            .collect();
        println!("{}", serde_json::json!({ "modes": modes }));
    } else {
        println!(
            "{:<12} {:>10} {:>18} {:>18}",
            "mode", "c2 [Ns/m]", "real [1/s]", "imag [rad/s]"
        );
        for m in DamperMode::ALL {
            for z in characteristic_roots(params, m) {
                println!(
                    "{:<12} {:>10} {:>18.10} {:>18.10}",
                    m.name(),
                    params.c2(m),
                    z.re,
                    z.im
                );
            }
        }
    }
    Ok(())
}

/// What `simulate` runs and how much it may write.
#[derive(Args, Debug, Clone)]
struct SimulateArgs {
    /// Excitation frequency \[Hz\].
    #[arg(long, allow_hyphen_values = true, value_name = "HZ")]
    freq_hz: f64,
    /// End time \[s\].
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    t_end: f64,
    /// Output interval of trajectory.csv \[s\] (default: 1/50 of the excitation period).
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    dt: Option<f64>,
    /// Step budget of the run (default: 1e9 scan steps exact, 1e6 steps rk45).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    max_steps: Option<usize>,
    /// Most rows written, trajectory.csv and events.csv together.
    #[arg(long, allow_hyphen_values = true, value_name = "N", default_value_t = DEFAULT_MAX_ROWS)]
    max_rows: u64,
    /// Road amplitude \[m\] (model files and the presets other than paper; required there).
    #[arg(long, allow_hyphen_values = true, value_name = "M")]
    amplitude: Option<f64>,
}

/// A CSV writer that `simulate` streams into.
trait Sink<M, const N: usize>: Observer<M, N> {
    fn rows(&self) -> (u64, u64);
    fn t_written(&self) -> f64;
    fn finish(self) -> Result<(), Error>;
}

impl Sink<DamperMode, 4> for QuarterCarCsv<'_> {
    fn rows(&self) -> (u64, u64) {
        QuarterCarCsv::rows(self)
    }
    fn t_written(&self) -> f64 {
        self.t_written
    }
    fn finish(self) -> Result<(), Error> {
        QuarterCarCsv::finish(self)
    }
}

impl<S: jounce::io::Described<N>, const N: usize> Sink<S::Mode, N> for SystemCsv<'_, S, N> {
    fn rows(&self) -> (u64, u64) {
        SystemCsv::rows(self)
    }
    fn t_written(&self) -> f64 {
        self.t_written
    }
    fn finish(self) -> Result<(), Error> {
        SystemCsv::finish(self)
    }
}

/// Streams rows to the files, counts them against the cap and shows progress.
struct Streamer<C> {
    csv: C,
    rows: u64,
    max_rows: u64,
    t_end: f64,
    pb: ProgressBar,
}

impl<C> Streamer<C> {
    fn count(&mut self) -> Result<(), Error> {
        self.rows += 1;
        if self.rows > self.max_rows {
            return Err(Error::InvalidOption {
                name: "--max-rows",
                value: format!("{}", self.max_rows),
                why: "the output reached the row cap; raise --max-rows, choose a coarser --dt or a shorter --t-end",
            });
        }
        Ok(())
    }
}

impl<M, const N: usize, C: Observer<M, N>> Observer<M, N> for Streamer<C> {
    fn sample(&mut self, t: f64, x: &State<N>, mode: M) -> Result<(), Error> {
        self.count()?;
        self.csv.sample(t, x, mode)?;
        self.pb.set_position((1000.0 * t / self.t_end) as u64);
        Ok(())
    }
    fn event(&mut self, e: &Event<M, N>) -> Result<(), Error> {
        self.count()?;
        self.csv.event(e)
    }
}

/// The checked time flags of `simulate`: (t_end, dt).
fn time_flags(a: &SimulateArgs, period: f64) -> Result<(f64, f64), Error> {
    freq_flag("--freq-hz", a.freq_hz)?;
    flag(
        "--t-end",
        a.t_end,
        0.0,
        false,
        MAX_T_END,
        "must be finite, > 0 and at most 1e9 s",
    )?;
    let dt = match a.dt {
        Some(dt) => flag(
            "--dt",
            dt,
            0.0,
            false,
            a.t_end,
            "must be finite, > 0 and at most --t-end",
        )?,
        None => period / 50.0,
    };
    if a.t_end / dt + 2.0 > a.max_rows as f64 {
        return Err(Error::InvalidOption {
            name: "--dt",
            value: format!("{dt}"),
            why: "gives more trajectory rows than --max-rows; choose a coarser --dt, a shorter --t-end, or raise --max-rows",
        });
    }
    if a.max_steps == Some(0) {
        return Err(Error::InvalidOption {
            name: "--max-steps",
            value: "0".into(),
            why: "must be >= 1",
        });
    }
    Ok((a.t_end, dt))
}

fn simulate(
    params: &QuarterCarParams,
    a: &SimulateArgs,
    method: Method,
    out: &OutArgs,
) -> Result<Outcome, Error> {
    freq_flag("--freq-hz", a.freq_hz)?;
    let car = QuarterCar::new(*params, a.freq_hz)?;
    let (_, dt) = time_flags(a, car.period())?;
    let ivp = car.ivp_from_rest(a.t_end);
    run_streamed(
        &car,
        &ivp,
        a,
        dt,
        method,
        out,
        |t, e| QuarterCarCsv::create(&car, t, e),
        |m| m.name().to_string(),
        |_| Ok(()),
    )
}

fn simulate_model(
    spec: &VehicleSpec,
    a: &SimulateArgs,
    method: Method,
    out: &OutArgs,
) -> Result<Outcome, Error> {
    freq_flag("--freq-hz", a.freq_hz)?;
    let amplitude = road_amplitude(a.amplitude)?;
    let road = HarmonicRoad {
        amplitude,
        freq_hz: a.freq_hz,
    };
    let (t_end, dt) = time_flags(a, 1.0 / a.freq_hz)?;
    jounce::with_vehicle!(spec, road, |car, N| {
        let ivp = car.description().ivp_at_rest(t_end);
        run_streamed(
            &car,
            &ivp,
            a,
            dt,
            method,
            out,
            |t, e| SystemCsv::create(&car, t, e),
            |m| car.description().mode_label(m),
            |dir| jounce::io::write_columns(&car, &dir.join("columns.csv")),
        )
    })
}

/// Run `sys` from `ivp`, streaming into the files that `make` creates; `extra` writes further
/// files into the output folder before it is committed.
#[allow(clippy::too_many_arguments)]
fn run_streamed<S, C, const N: usize>(
    sys: &S,
    ivp: &jounce::Ivp<S::Mode, N>,
    a: &SimulateArgs,
    dt: f64,
    method: Method,
    out: &OutArgs,
    make: impl FnOnce(&std::path::Path, &std::path::Path) -> Result<C, Error>,
    mode_name: impl Fn(S::Mode) -> String,
    extra: impl FnOnce(&std::path::Path) -> Result<(), Error>,
) -> Result<Outcome, Error>
where
    S: PiecewiseLinear<N> + HybridSystem<N>,
    C: Sink<S::Mode, N>,
{
    let dir = OutDir::create(&out.out, out.force)?;
    let traj = dir.path().join("trajectory.csv");
    let events = dir.path().join("events.csv");
    extra(dir.path())?;
    let pb = ProgressBar::new(1000);
    pb.set_style(
        ProgressStyle::with_template(
            "simulate [{bar:40}] {percent}% of t_end ({elapsed}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let mut obs = Streamer {
        csv: make(&traj, &events)?,
        rows: 0,
        max_rows: a.max_rows,
        t_end: a.t_end,
        pb,
    };
    let opts = SolveOptions {
        dense: false,
        save_at: Some(SaveAt::Every(dt)),
        keep_samples: false,
        keep_events: false,
        ..SolveOptions::default()
    };
    let start = std::time::Instant::now();
    let result: Result<Solution<S::Mode, N>, Error> = match method {
        Method::Exact => {
            let mut ex = Exact::new();
            if let Some(n) = a.max_steps {
                ex = ex.max_steps(n);
            }
            solve_observed(sys, &mut ex, ivp, &opts, &mut obs)
        }
        Method::Rk45 { rtol, atol } => {
            let mut d = Dopri5::new().tolerances(rtol, atol);
            if let Some(n) = a.max_steps {
                d = d.max_steps(n);
            }
            solve_observed(sys, &mut d, ivp, &opts, &mut obs)
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    obs.pb.finish_and_clear();
    let (rows_traj, rows_events) = obs.csv.rows();
    let t_written = obs.csv.t_written();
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
                "error: the run stopped early: {e}\nthe files in {} hold {held}",
                target.display()
            )))
        }
        Ok(sol) => {
            obs.csv.finish()?;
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
                "final_mode": mode_name(sol.mode_final),
                "wall_time_s": seconds,
                "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
            });
            println!("{summary}");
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
        println!(
            "{}",
            serde_json::json!({ "model": spec.name, "modes": modes, "mode_count": count })
        );
    } else {
        println!(
            "{:>18} {:>18} {:>12} {:>10}  mode",
            "real [1/s]", "imag [rad/s]", "f_n [Hz]", "zeta"
        );
        for (m, r) in &rows {
            for &(re, im) in r {
                let wn = re.hypot(im);
                let zeta = if wn > 0.0 { -re / wn } else { f64::NAN };
                println!(
                    "{re:>18.10} {im:>18.10} {:>12.6} {zeta:>10.6}  {m}",
                    wn / (2.0 * std::f64::consts::PI)
                );
            }
        }
        if count > rows.len() {
            println!("({} of {count} modes shown)", rows.len());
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
        println!(
            "{}",
            serde_json::json!({ "filter": w.name(), "values": rows })
        );
    } else {
        println!("{:>12} {:>14} {:>10}", "f [Hz]", "|W|", "dB");
        for f in freqs {
            let m = w.magnitude(f);
            println!("{f:>12} {m:>14.6} {:>10.3}", 20.0 * m.log10());
        }
    }
    Ok(())
}

/// Samples per period for the steady-state statistics.
const STEADY_SAMPLES: usize = 4096;

fn steady(spec: &VehicleSpec, road: HarmonicRoad, out: &OutArgs) -> Result<(), Error> {
    use jounce::io::CsvStream;
    let dir = OutDir::create(&out.out, out.force)?;
    let period = 1.0 / road.freq_hz;
    let summary = jounce::with_vehicle!(spec, road, |car, N| {
        let v = car.description();
        let orbit = orbit_from_rest(&car, period)?;
        let sol = &orbit.solution;
        let (names, units) = columns(&car);
        let stats = orbit_statistics(&car, sol, period)?;
        let mut w = CsvStream::create(
            &dir.path().join("statistics.csv"),
            &[
                "name",
                "unit",
                "mean",
                "rms_alternating",
                "half_peak_to_peak",
                "min",
                "max",
            ],
        )?;
        for ((name, unit), st) in names.iter().zip(&units).zip(&stats) {
            w.text(name);
            w.text(unit);
            for v in st {
                w.num(*v);
            }
            w.end_row()?;
        }
        w.finish()?;
        let mut f = CsvStream::create(
            &dir.path().join("floquet.csv"),
            &["index", "re", "im", "magnitude"],
        )?;
        for (i, z) in orbit.multipliers.iter().enumerate() {
            f.num(i as f64);
            f.num(z.re);
            f.num(z.im);
            f.num(z.norm());
            f.end_row()?;
        }
        f.finish()?;
        serde_json::json!({
            "model": spec.name,
            "freq_hz": road.freq_hz,
            "amplitude": road.amplitude,
            "periods_searched": orbit.periods,
            "residual": orbit.residual,
            "events_per_period": sol.events.len(),
            "spectral_radius": orbit.spectral_radius(),
            "stable": orbit.spectral_radius() < 1.0,
            "mode_at_phase_0": v.mode_label(orbit.mode0),
        })
    });
    let target = dir.commit()?;
    println!("{summary}");
    eprintln!("wrote {}", target.display());
    Ok(())
}

/// Set the number at `path` (`elements[1].stiffness`) in a model description.
fn set_param(spec: &VehicleSpec, path: &str, value: f64) -> Result<VehicleSpec, Error> {
    let bad = |why: &'static str| Error::InvalidOption {
        name: "--param",
        value: clip(path),
        why,
    };
    let mut root = serde_json::to_value(spec).map_err(|_| bad("the model cannot be edited"))?;
    let mut node = &mut root;
    let parts: Vec<&str> = path.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((key, rest)) => (
                key,
                Some(
                    rest.trim_end_matches(']')
                        .parse::<usize>()
                        .map_err(|_| bad("an index must be a number: name[3]"))?,
                ),
            ),
            None => (*part, None),
        };
        let last = k + 1 == parts.len() && index.is_none();
        let obj = node
            .as_object_mut()
            .ok_or_else(|| bad("no such field in the model"))?;
        if last {
            // a missing optional field (a damping left out) may be given
            obj.insert(key.to_string(), serde_json::json!(value));
            break;
        }
        node = obj
            .get_mut(key)
            .ok_or_else(|| bad("no such field in the model"))?;
        if let Some(i) = index {
            node = node.get_mut(i).ok_or_else(|| bad("index out of range"))?;
            if k + 1 == parts.len() {
                if !node.is_number() {
                    return Err(bad("not a number"));
                }
                *node = serde_json::json!(value);
            }
        }
    }
    let edited: VehicleSpec = serde_json::from_value(root).map_err(|_| {
        bad("no such numeric field in the model (see `jounce preset NAME` for the names)")
    })?;
    jounce::model::vehicle::file::check(&edited).map_err(|e| Error::InvalidModel {
        field: format!("--param {} = {value}", clip(path)),
        why: e.to_string(),
    })?;
    Ok(edited)
}

/// Periodic orbit statistics of `names` (states then outputs): (mean, r.m.s. of the
/// alternating part, half peak-to-peak) over `STEADY_SAMPLES` points of one period.
fn orbit_statistics<S, const N: usize>(
    car: &S,
    sol: &Solution<S::Mode, N>,
    period: f64,
) -> Result<Vec<[f64; 5]>, Error>
where
    S: jounce::io::Described<N>,
    S::Mode: Copy,
{
    let mut samples: Vec<Vec<f64>> = Vec::with_capacity(STEADY_SAMPLES);
    for i in 0..STEADY_SAMPLES {
        let t = period * i as f64 / STEADY_SAMPLES as f64;
        let x = sol.eval(t)?;
        let mode = sol.mode_at(t)?;
        let mut buf: Vec<f64> = x.iter().copied().collect();
        car.outputs(mode, t, &x, &mut buf);
        samples.push(buf);
    }
    let k = samples[0].len();
    Ok((0..k)
        .map(|j| {
            let n = STEADY_SAMPLES as f64;
            let mean = samples.iter().map(|s| s[j]).sum::<f64>() / n;
            let var = samples.iter().map(|s| (s[j] - mean).powi(2)).sum::<f64>() / n;
            let min = samples.iter().map(|s| s[j]).fold(f64::INFINITY, f64::min);
            let max = samples
                .iter()
                .map(|s| s[j])
                .fold(f64::NEG_INFINITY, f64::max);
            [mean, var.sqrt(), 0.5 * (max - min), min, max]
        })
        .collect())
}

fn model_sweep(
    spec: &VehicleSpec,
    amplitude: f64,
    param: &str,
    values: &[f64],
    freq_hz: Option<f64>,
    out: &OutArgs,
) -> Result<(), Error> {
    use jounce::io::CsvStream;
    use rayon::prelude::*;
    // Check every point's model before any work (errors name --param and the value).
    let points: Vec<(VehicleSpec, HarmonicRoad)> = values
        .iter()
        .map(|&v| -> Result<_, Error> {
            Ok(match freq_hz {
                None => (
                    spec.clone(),
                    HarmonicRoad {
                        amplitude,
                        freq_hz: v,
                    },
                ),
                Some(f) if param == "amplitude" => {
                    flag(
                        "--from/--to (amplitude)",
                        v,
                        0.0,
                        true,
                        1e6,
                        "the amplitude must be finite, >= 0 and at most 1e6 m",
                    )?;
                    (
                        spec.clone(),
                        HarmonicRoad {
                            amplitude: v,
                            freq_hz: f,
                        },
                    )
                }
                Some(f) => (
                    set_param(spec, param, v)?,
                    HarmonicRoad {
                        amplitude,
                        freq_hz: f,
                    },
                ),
            })
        })
        .collect::<Result<_, _>>()?;
    let dir = OutDir::create(&out.out, out.force)?;
    let pb = progress_bar(points.len(), "sweep");
    type Row = (Vec<String>, Vec<[f64; 5]>, f64, usize, usize);
    let rows: Vec<Row> = points
        .par_iter()
        .map(|(spec, road)| -> Result<Row, Error> {
            let period = 1.0 / road.freq_hz;
            let r = jounce::with_vehicle!(spec, *road, |car, N| {
                let orbit = orbit_from_rest(&car, period)?;
                let stats = orbit_statistics(&car, &orbit.solution, period)?;
                (
                    columns(&car).0,
                    stats,
                    orbit.spectral_radius(),
                    orbit.solution.events.len(),
                    orbit.periods,
                )
            });
            pb.inc(1);
            Ok(r)
        })
        .collect::<Result<_, _>>()?;
    pb.finish_and_clear();
    let names = &rows[0].0;
    let mut header = vec![param.to_string()];
    for n in names {
        for stat in ["mean", "rms", "amp"] {
            header.push(format!("{stat}_{n}"));
        }
    }
    header.extend(["spectral_radius", "events_per_period", "periods"].map(String::from));
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut w = CsvStream::create(&dir.path().join("sweep.csv"), &h)?;
    for (v, (_, stats, rho, events, periods)) in values.iter().zip(&rows) {
        w.num(*v);
        for s in stats {
            w.num(s[0]);
            w.num(s[1]);
            w.num(s[2]);
        }
        w.num(*rho);
        w.num(*events as f64);
        w.num(*periods as f64);
        w.end_row()?;
    }
    w.finish()?;
    let path = dir.final_path("sweep.csv");
    dir.commit()?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The checked `--amplitude` of a vehicle model (required: its road amplitude \[m\]).
fn road_amplitude(amplitude: Option<f64>) -> Result<f64, Error> {
    let Some(a) = amplitude else {
        return Err(Error::InvalidOption {
            name: "--amplitude",
            value: "(missing)".into(),
            why: "required for this model: the road amplitude [m] (0 for a flat road)",
        });
    };
    flag(
        "--amplitude",
        a,
        0.0,
        true,
        1e6,
        "must be finite, >= 0 and at most 1e6 m",
    )
}

/// The periodic orbit of a vehicle under its road input, searched from rest at phase 0.
fn orbit_from_rest<const N: usize>(
    car: &jounce::model::Declared<jounce::model::vehicle::Vehicle<N>, N>,
    period: f64,
) -> Result<jounce::analysis::periodic::PeriodicOrbit<jounce::model::vehicle::VehicleMode, N>, Error>
{
    use jounce::analysis::periodic::{PeriodicOptions, periodic_orbit};
    let x0 = State::<N>::zeros();
    let mode = car.description().mode_at(0.0, &x0);
    periodic_orbit(car, period, x0, mode, &PeriodicOptions::default())
}

/// Names and units of a model's states, then its outputs (the rows of `orbit_statistics`).
fn columns<S: jounce::io::Described<N>, const N: usize>(car: &S) -> (Vec<String>, Vec<String>) {
    let mut names = car.state_names();
    names.extend(car.output_names());
    let mut units = car.state_units();
    units.extend(car.output_docs().into_iter().map(|d| d.0));
    (names, units)
}
