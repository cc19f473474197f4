//! Command-line parsing and the commands.

mod compare;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use jounce::analysis::{Method, SteadyStateOptions, SweepOptions, frequency_grid, sweep};
use jounce::io::{COLUMNS, write_events, write_sweep, write_trajectory};
use jounce::model::quarter_car::{PRESETS, characteristic_roots};
use jounce::model::{DamperMode, QuarterCar, QuarterCarParams};
use jounce::plot::paper::{ReproduceOptions, reproduce};
use jounce::{Error, SolveOptions};

#[derive(Parser, Debug)]
#[command(
    name = "jounce",
    version,
    about = "Hybrid-system simulation: the asymmetric-damper quarter car, exact and RK45",
    after_help = COLUMNS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Characteristic roots of each damper mode (the paper's Table 1).
    Roots {
        #[command(flatten)]
        car: CarArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Simulate the car from rest; writes DIR/trajectory.csv and DIR/events.csv and prints a
    /// JSON summary.
    Simulate {
        #[command(flatten)]
        car: CarArgs,
        /// Excitation frequency \[Hz\].
        #[arg(long, allow_negative_numbers = true, value_name = "HZ")]
        freq_hz: f64,
        /// End time \[s\].
        #[arg(long, allow_negative_numbers = true, value_name = "S")]
        t_end: f64,
        #[command(flatten)]
        method: MethodArgs,
        /// Output interval of trajectory.csv \[s\] (default: 1/50 of the excitation period).
        #[arg(long, allow_negative_numbers = true, value_name = "S")]
        dt: Option<f64>,
        /// Output folder (created).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Steady-state frequency sweep; writes DIR/sweep.csv.
    Sweep {
        #[command(flatten)]
        car: CarArgs,
        /// Lowest frequency \[Hz\].
        #[arg(long, allow_negative_numbers = true, value_name = "HZ")]
        f_min: f64,
        /// Highest frequency \[Hz\].
        #[arg(long, allow_negative_numbers = true, value_name = "HZ")]
        f_max: f64,
        /// Number of frequencies, both ends included.
        #[arg(long, value_name = "N", default_value_t = 100)]
        points: usize,
        #[command(flatten)]
        method: MethodArgs,
        /// Output folder (created).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Reproduce the paper: Table 1, Figures 3-13 (PNG, SVG, CSV), sweep.csv, summary.md.
    Reproduce {
        #[command(flatten)]
        car: CarArgs,
        /// Output folder (created).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Lowest sweep frequency \[Hz\].
        #[arg(
            long,
            allow_negative_numbers = true,
            value_name = "HZ",
            default_value_t = 0.5
        )]
        f_min: f64,
        /// Highest sweep frequency \[Hz\].
        #[arg(
            long,
            allow_negative_numbers = true,
            value_name = "HZ",
            default_value_t = 20.0
        )]
        f_max: f64,
        /// Sweep points.
        #[arg(long, value_name = "N", default_value_t = 100)]
        points: usize,
        #[command(flatten)]
        method: MethodArgs,
    },
    /// Print a preset as a TOML parameter file (edit it and pass it with --config).
    Preset {
        /// Preset name: paper or paper-as-printed.
        name: String,
    },
    /// Work-precision comparison of the integrators on the quarter car; writes CSV and figures.
    Compare(compare::CompareArgs),
}

#[derive(Args, Debug, Clone)]
struct CarArgs {
    /// Built-in parameter set: paper (reproduces the paper's results) or paper-as-printed.
    #[arg(
        long,
        value_name = "NAME",
        default_value = "paper",
        conflicts_with = "config"
    )]
    preset: String,
    /// Parameter file (TOML, or JSON by a .json extension) with m1, m2, c1, k1, k2,
    /// c2_compression, c2_rebound.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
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
        allow_negative_numbers = true,
        value_name = "R",
        default_value_t = 1e-10
    )]
    rtol: f64,
    /// Absolute tolerance (rk45).
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "A",
        default_value_t = 1e-12
    )]
    atol: f64,
}

impl MethodArgs {
    fn method(&self) -> Result<Method, Error> {
        match self.method {
            MethodName::Exact => Ok(Method::Exact),
            MethodName::Rk45 => {
                if !(self.rtol.is_finite() && self.rtol > 0.0) {
                    return Err(Error::InvalidOption {
                        name: "rtol",
                        value: format!("{}", self.rtol),
                        why: "must be finite and > 0",
                    });
                }
                if !(self.atol.is_finite() && self.atol >= 0.0) {
                    return Err(Error::InvalidOption {
                        name: "atol",
                        value: format!("{}", self.atol),
                        why: "must be finite and >= 0",
                    });
                }
                Ok(Method::Rk45 {
                    rtol: self.rtol,
                    atol: self.atol,
                })
            }
        }
    }
}

impl CarArgs {
    fn params(&self) -> Result<QuarterCarParams, Error> {
        let p = match &self.config {
            Some(path) => load_config(path)?,
            None => QuarterCarParams::preset(&self.preset)?,
        };
        p.validate()?;
        Ok(p)
    }
}

fn load_config(path: &Path) -> Result<QuarterCarParams, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Config {
        path: path.to_path_buf(),
        why: e.to_string(),
    })?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let parsed = if json {
        serde_json::from_str::<QuarterCarParams>(&text).map_err(|e| e.to_string())
    } else {
        toml::from_str::<QuarterCarParams>(&text).map_err(|e| {
            // Point at the offending line, which names the field.
            match e.span() {
                Some(span) => {
                    let line_no = text[..span.start.min(text.len())].matches('\n').count();
                    let line = text.lines().nth(line_no).unwrap_or("").trim();
                    format!("{} (line {}: `{line}`)", e.message(), line_no + 1)
                }
                None => e.message().to_string(),
            }
        })
    };
    parsed.map_err(|why| Error::Config {
        path: path.to_path_buf(),
        why: why.lines().next().unwrap_or("").to_string(),
    })
}

/// Create the output folder (only after every input has been validated).
fn create_out(out: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.to_path_buf(),
        source,
    })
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
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            let msg = e.render().to_string();
            eprintln!(
                "{}",
                msg.lines().next().unwrap_or("error: invalid arguments")
            );
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Roots { car, json } => roots(&car.params()?, json),
        Command::Simulate {
            car,
            freq_hz,
            t_end,
            method,
            dt,
            out,
        } => simulate(&car.params()?, freq_hz, t_end, method.method()?, dt, &out),
        Command::Sweep {
            car,
            f_min,
            f_max,
            points,
            method,
            out,
        } => {
            let params = car.params()?;
            let method = method.method()?;
            let freqs = frequency_grid(f_min, f_max, points)?;
            let pb = progress_bar(freqs.len(), "sweep");
            let opts = SweepOptions {
                steady: SteadyStateOptions {
                    method,
                    ..Default::default()
                },
            };
            let pts = sweep(&params, &freqs, &opts, &|| pb.inc(1))?;
            pb.finish_and_clear();
            create_out(&out)?;
            let path = out.join("sweep.csv");
            write_sweep(&path, &pts)?;
            println!("wrote {}", path.display());
            Ok(())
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
            frequency_grid(f_min, f_max, points)?;
            let pb = ProgressBar::hidden();
            let report = reproduce(
                &out,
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
            println!(
                "wrote {} files to {} in {:.2} s (sweep {:.2} s)",
                report.files.len(),
                out.display(),
                report.total_seconds,
                report.sweep_seconds
            );
            println!(
                "Fig. 13 slope: {:.6} 1/Hz with sqrt(2) rms (paper -0.27953), {:.6} 1/Hz with half peak-to-peak (Eq. 15: {:.6})",
                report.fig13.fit_rms.slope, report.fig13.fit_amp.slope, report.fig13.slope_eq15
            );
            println!("see {}", out.join("summary.md").display());
            Ok(())
        }
        Command::Preset { name } => {
            let p = QuarterCarParams::preset(&name)?;
            let body = toml::to_string(&p).map_err(|e| Error::Config {
                path: PathBuf::from(&name),
                why: e.to_string(),
            })?;
            println!(
                "# jounce quarter-car parameters, preset `{name}` (known presets: {}).\n\
                 # m1, m2 [kg]; c1, c2_compression (c-), c2_rebound (c+) [N s/m]; k1, k2 [N/m].\n{body}",
                PRESETS.join(", ")
            );
            Ok(())
        }
        Command::Compare(args) => compare::run(args),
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

fn simulate(
    params: &QuarterCarParams,
    freq_hz: f64,
    t_end: f64,
    method: Method,
    dt: Option<f64>,
    out: &Path,
) -> Result<(), Error> {
    let car = QuarterCar::new(*params, freq_hz)?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Error::InvalidOption {
            name: "t-end",
            value: format!("{t_end}"),
            why: "must be finite and > 0",
        });
    }
    let dt = dt.unwrap_or(car.period() / 50.0);
    if !(dt.is_finite() && dt > 0.0) || t_end / dt > 5e7 {
        return Err(Error::InvalidOption {
            name: "dt",
            value: format!("{dt}"),
            why: "must be finite, > 0, and give at most 5e7 output rows",
        });
    }
    let n = (t_end / dt).floor() as usize;
    let mut grid: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    if grid.last().is_some_and(|&t| t < t_end) {
        grid.push(t_end);
    }
    let opts = SolveOptions {
        dense: false,
        save_at: Some(grid.into()),
        ..SolveOptions::default()
    };
    let start = std::time::Instant::now();
    let sol = jounce::analysis::run(&car, method, &car.ivp_from_rest(t_end), &opts)?;
    let seconds = start.elapsed().as_secs_f64();
    create_out(out)?;
    let traj = out.join("trajectory.csv");
    let events = out.join("events.csv");
    write_trajectory(&traj, &car, &sol)?;
    write_events(&events, &sol)?;
    let summary = serde_json::json!({
        "method": method.name(),
        "freq_hz": freq_hz,
        "t_end_s": t_end,
        "stop": sol.stop,
        "stats": sol.stats,
        "switches": sol.events.len(),
        "final_state": sol.x_final.as_slice(),
        "final_mode": sol.mode_final.name(),
        "wall_time_s": seconds,
        "files": [traj.display().to_string(), events.display().to_string()],
    });
    println!("{summary}");
    Ok(())
}
