//! `jounce ride`: a vehicle over a road at a speed; ISO 2631-1 ride metrics, spectra and time
//! histories.

use std::path::Path;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use jounce::Error;
use jounce::analysis::ride::{RideOptions, ride, ride_history_names};
use jounce::io::{CsvStream, clip};
use jounce::model::input::{HarmonicProfile, Iso8608Class};
use jounce::model::profile::{MAX_KNOTS, Profile};
use jounce::model::vehicle::{Road, Surface, VehicleSpec};
use jounce::plot::{Chart, Series, colors, render};

use super::out::OutDir;
use super::{Car, CarArgs, OutArgs, flag};

/// Longest CSV profile read \[bytes\].
const MAX_PROFILE_BYTES: u64 = 64 << 20;

/// The `ride` command's flags.
#[derive(Args, Debug, Clone)]
pub struct RideArgs {
    #[command(flatten)]
    car: CarArgs,
    /// The road: iso8608:CLASS (A..H, a random road of that class), bump:HEIGHT:LENGTH[:AT],
    /// pothole:DEPTH:LENGTH[:AT], ramp:HEIGHT:LENGTH[:AT], step:HEIGHT[:AT] (metres; AT is
    /// where the shape starts, default 5 m), or profile:FILE (a CSV of distance_m,height_m).
    #[arg(long, value_name = "ROAD")]
    road: String,
    /// Forward speed \[m/s\] (replaces the model's).
    #[arg(long, allow_hyphen_values = true, value_name = "M/S")]
    speed: f64,
    /// Road length driven \[m\] (the run lasts length / speed).
    #[arg(long, allow_hyphen_values = true, value_name = "M")]
    length: f64,
    /// Seed of the random road (iso8608).
    #[arg(long, default_value_t = 1, value_name = "N")]
    seed: u64,
    /// A second seed for tracks whose name contains `right` (an independent right wheel
    /// path); by default every track runs in the same path.
    #[arg(long, value_name = "N")]
    right_seed: Option<u64>,
    /// Sample spacing of the random road's profile \[m\].
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = 0.05,
        value_name = "M"
    )]
    dx: f64,
    /// Interpolation of sampled profiles (iso8608, profile:FILE).
    #[arg(long, value_enum, default_value_t = Interp::Linear)]
    interp: Interp,
    /// Spatial band of the random road \[cycles/m\]: lowest, highest (ISO 8608's 0.011 to
    /// 2.83 by default).
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = 0.011,
        value_name = "N"
    )]
    n_min: f64,
    /// Highest spatial frequency of the random road \[cycles/m\].
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = 2.83,
        value_name = "N"
    )]
    n_max: f64,
    /// Harmonics the random road is built from (then sampled every --dx).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    harmonics: usize,
    /// Body point whose vertical acceleration is weighted (`body` or `body.point`; default
    /// the first body).
    #[arg(long, value_name = "POINT")]
    point: Option<String>,
    /// Output grid spacing \[s\] (metrics, spectra, time histories).
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value_t = 1e-3,
        value_name = "S"
    )]
    dt: f64,
    #[command(flatten)]
    out: OutArgs,
}

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum Interp {
    /// Straight lines between samples.
    Linear,
    /// Natural cubic spline.
    Cubic,
}

fn num(field: &'static str, s: &str) -> Result<f64, Error> {
    s.parse::<f64>().map_err(|_| Error::InvalidOption {
        name: field,
        value: clip(s),
        why: "expected a number",
    })
}

/// The surface named by `--road` (and the seed for an ISO road).
fn surface(a: &RideArgs, seed: u64) -> Result<Surface, Error> {
    let bad = |why: &'static str| Error::InvalidOption {
        name: "--road",
        value: clip(&a.road),
        why,
    };
    let (kind, rest) = a.road.split_once(':').ok_or_else(|| {
        bad("expected iso8608:CLASS, bump:H:L[:AT], pothole:D:L[:AT], ramp:H:L[:AT], step:H[:AT] or profile:FILE")
    })?;
    let parts: Vec<&str> = rest.split(':').collect();
    let shape = |n: usize| -> Result<(f64, f64, f64), Error> {
        if parts.len() < n || parts.len() > n + 1 {
            return Err(bad(
                "wrong number of fields for this shape (heights and lengths in metres, then an optional start)",
            ));
        }
        let h = num("--road", parts[0])?;
        let l = if n > 1 { num("--road", parts[1])? } else { 1.0 };
        let at = parts
            .get(n)
            .map(|s| num("--road", s))
            .transpose()?
            .unwrap_or(5.0);
        Ok((h, l, at))
    };
    let p = match kind {
        "iso8608" => {
            let class = Iso8608Class::from_name(rest)
                .map_err(|_| bad("the ISO 8608 class is one of A..H"))?;
            let h = HarmonicProfile::iso8608(class, a.n_min, a.n_max, a.harmonics, seed)?;
            h.sampled(a.length, a.dx, a.interp == Interp::Cubic)?
        }
        "bump" => {
            let (h, l, at) = shape(2)?;
            Profile::bump(at, l, h)?
        }
        "pothole" => {
            let (d, l, at) = shape(2)?;
            Profile::pothole(at, l, d)?
        }
        "ramp" => {
            let (h, l, at) = shape(2)?;
            Profile::ramp(at, l, h)?
        }
        "step" => {
            let (h, _, at) = shape(1)?;
            Profile::step(at, h)?
        }
        "profile" => read_profile(Path::new(rest), a.interp)?,
        _ => {
            return Err(bad(
                "unknown road kind (iso8608, bump, pothole, ramp, step, profile)",
            ));
        }
    };
    Ok(Surface::Profile(p))
}

/// A measured profile: CSV with a header and columns distance_m, height_m.
fn read_profile(path: &Path, interp: Interp) -> Result<Profile, Error> {
    let io = |e: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.len() > MAX_PROFILE_BYTES {
        return Err(Error::InvalidOption {
            name: "--road",
            value: clip(&path.display().to_string()),
            why: "the profile file is larger than 64 MiB",
        });
    }
    let mut r = csv::Reader::from_path(path).map_err(|e| Error::InvalidOption {
        name: "--road",
        value: clip(&format!("{}: {e}", path.display())),
        why: "cannot read the profile CSV",
    })?;
    let (mut x, mut z) = (Vec::new(), Vec::new());
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| Error::InvalidOption {
            name: "--road",
            value: clip(&format!("{}: {e}", path.display())),
            why: "malformed CSV (expected a header, then distance_m,height_m per row)",
        })?;
        if x.len() >= MAX_KNOTS {
            return Err(Error::InvalidOption {
                name: "--road",
                value: clip(&path.display().to_string()),
                why: "the profile has more than 1,000,000 rows",
            });
        }
        let field = |k: usize| -> Result<f64, Error> {
            rec.get(k)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::InvalidOption {
                    name: "--road",
                    value: clip(&format!("{}: row {}", path.display(), i + 2)),
                    why: "each row needs two finite numbers: distance_m, height_m",
                })
        };
        x.push(field(0)?);
        z.push(field(1)?);
    }
    match interp {
        Interp::Linear => Profile::linear(&x, &z),
        Interp::Cubic => Profile::cubic(&x, &z),
    }
}

pub(super) fn run(a: &RideArgs) -> Result<(), Error> {
    let speed = flag(
        "--speed",
        a.speed,
        0.0,
        false,
        1e3,
        "must be finite, > 0 and at most 1000 m/s",
    )?;
    let length = flag(
        "--length",
        a.length,
        0.0,
        false,
        1e6,
        "must be finite, > 0 and at most 1e6 m",
    )?;
    flag(
        "--dx",
        a.dx,
        0.0,
        false,
        1e3,
        "must be finite, > 0 and at most 1000 m",
    )?;
    flag(
        "--dt",
        a.dt,
        1e-6,
        true,
        1.0,
        "must be finite and in [1e-6, 1] s",
    )?;
    let t_end = length / speed;
    if t_end / a.dt > jounce::analysis::ride::MAX_RIDE_SAMPLES {
        return Err(Error::InvalidOption {
            name: "--length",
            value: clip(&format!("{length}")),
            why: "length / speed / dt exceeds 1e7 grid rows; shorten the road or raise --dt",
        });
    }
    let mut spec: VehicleSpec = match a.car.car()? {
        Car::QuarterCar(p) => jounce::model::vehicle::presets::paper(&p),
        Car::Vehicle(s) => s,
    };
    spec.speed = Some(speed);
    let mut road = Road::surface(surface(a, a.seed)?);
    if let Some(seed) = a.right_seed {
        let right = surface(a, seed)?;
        for t in spec.tracks.iter().filter(|t| t.name.contains("right")) {
            road = road.with_track(&t.name, right.clone());
        }
    }
    // Welch segments: 8192 samples, fewer for short records (at least 4 half-overlapping
    // segments where the record allows, never under 64 samples).
    let samples = (t_end / a.dt) as usize;
    let segment = if samples >= 64 {
        let quarter = (samples * 2 / 5).max(64);
        (1usize << (usize::BITS - 1 - quarter.leading_zeros())).min(8192)
    } else {
        64
    };
    let opts = RideOptions {
        point: a.point.clone(),
        dt: a.dt,
        segment,
        ..RideOptions::default()
    };
    let dir = OutDir::create(&a.out.out, a.out.force)?;
    let summary = jounce::with_vehicle!(&spec, road, |car, N| {
        let names = ride_history_names(&car, &opts);
        let header: Vec<String> = names.iter().map(|(n, u)| format!("{n} [{u}]")).collect();
        let header_refs: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
        let mut hist = CsvStream::create(&dir.path().join("history.csv"), &header_refs)?;
        let pb = ProgressBar::new(1000);
        pb.set_style(
            ProgressStyle::with_template("ride [{bar:40}] {percent}% ({elapsed}, eta {eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        // Time histories for the figure: at most 5000 points.
        let stride = ((t_end / a.dt) / 5000.0).ceil().max(1.0) as usize;
        let mut fig_rows: Vec<(f64, f64, f64)> = Vec::new();
        let mut k = 0usize;
        let mut sink = |row: &[f64]| -> jounce::Result<()> {
            for &v in row {
                hist.num(v);
            }
            hist.end_row()?;
            if k.is_multiple_of(stride) {
                fig_rows.push((row[0], row[1], row[2]));
                pb.set_position((1000.0 * row[0] / t_end) as u64);
            }
            k += 1;
            Ok(())
        };
        let report = ride::<N, { N + 8 }>(&car, t_end, &opts, Some(&mut sink))?;
        pb.finish_and_clear();
        hist.finish()?;
        write_outputs(dir.path(), &spec, speed, length, &report, &names, &fig_rows)?;
        serde_json::json!({
            "model": spec.name,
            "road": a.road,
            "speed_m_s": speed,
            "length_m": length,
            "duration_s": t_end,
            "events": report.events,
            "psd_segments": report.psd_segments,
            "metrics": report.metrics.iter().map(|m| (m.name.clone(), m.value)).collect::<std::collections::BTreeMap<_, _>>(),
        })
    });
    let target = dir.commit()?;
    println!("{summary}");
    eprintln!("wrote {}", target.display());
    Ok(())
}

fn write_outputs(
    dir: &Path,
    spec: &VehicleSpec,
    speed: f64,
    length: f64,
    report: &jounce::analysis::ride::RideReport,
    names: &[(String, &'static str)],
    fig_rows: &[(f64, f64, f64)],
) -> Result<(), Error> {
    let mut m = CsvStream::create(
        &dir.join("metrics.csv"),
        &["name", "value", "unit", "description"],
    )?;
    for x in &report.metrics {
        m.text(&x.name);
        m.num(x.value);
        m.text(x.unit);
        m.text(&x.description);
        m.end_row()?;
    }
    m.finish()?;
    let mut md = format!(
        "# Ride of `{}` at {speed} m/s over {length} m\n\n| metric | value | unit | meaning |\n|---|---|---|---|\n",
        spec.name
    );
    for x in &report.metrics {
        md.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            x.name,
            readable(x.value),
            x.unit,
            x.description
        ));
    }
    md.push_str(&if report.psd_segments > 0 {
        format!(
            "\nSpectra: Welch, Hann window, {} half-overlapping segments averaged (psd.csv, psd.png).\n",
            report.psd_segments
        )
    } else {
        "\nNo spectra: the record is shorter than one Welch segment (64 samples).\n".to_string()
    });
    jounce::io::write_text(&dir.join("metrics.md"), &md)?;
    let mut cols = CsvStream::create(&dir.join("columns.csv"), &["file", "column", "unit"])?;
    for (n, u) in names {
        cols.text("history.csv");
        cols.text(n);
        cols.text(u);
        cols.end_row()?;
    }
    for (n, u) in &report.psd_signals {
        cols.text("psd.csv");
        cols.text(n);
        cols.text(u);
        cols.end_row()?;
    }
    cols.finish()?;
    if let Some((f, p)) = &report.psd {
        let mut header = vec!["freq_hz [Hz]".to_string()];
        header.extend(report.psd_signals.iter().map(|(n, u)| format!("{n} [{u}]")));
        let refs: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
        let mut w = CsvStream::create(&dir.join("psd.csv"), &refs)?;
        for (k, fk) in f.iter().enumerate() {
            w.num(*fk);
            for s in p {
                w.num(s[k]);
            }
            w.end_row()?;
        }
        w.finish()?;
        // Up to where 99.9 % of the unweighted power lies (no wasted range).
        let total: f64 = p[0].iter().sum();
        let mut acc = 0.0;
        let f99 = f
            .iter()
            .zip(&p[0])
            .find(|(_, v)| {
                acc += **v;
                acc >= 0.999 * total
            })
            .map_or(*f.last().unwrap_or(&50.0), |(fk, _)| *fk);
        let f_top = (1.1 * f99).min(*f.last().unwrap_or(&50.0));
        let pick = |s: &Vec<f64>| -> Vec<(f64, f64)> {
            f.iter()
                .zip(s)
                .filter(|(fk, _)| **fk > 0.0 && **fk <= f_top)
                .map(|(fk, v)| (*fk, *v))
                .collect()
        };
        let chart = Chart {
            title: format!("PSD of the vertical acceleration, {}", spec.name),
            x_label: "frequency [Hz]".into(),
            y_label: "PSD [(m/s^2)^2/Hz]".into(),
            series: vec![
                Series::line(report.psd_signals[0].0.clone(), pick(&p[0]), colors::LINEAR),
                Series::line(
                    report.psd_signals[1].0.clone(),
                    pick(&p[1]),
                    colors::NONLINEAR,
                ),
            ],
            ..Chart::default()
        };
        render(&chart, &dir.join("psd"))?;
    }
    let chart = Chart {
        title: format!("Vertical acceleration, {}", spec.name),
        x_label: "time [s]".into(),
        y_label: "acceleration [m/s^2]".into(),
        series: vec![
            Series::line(
                names[1].0.clone(),
                fig_rows.iter().map(|r| (r.0, r.1)).collect(),
                colors::LINEAR,
            ),
            Series::line(
                names[2].0.clone(),
                fig_rows.iter().map(|r| (r.0, r.2)).collect(),
                colors::NONLINEAR,
            ),
        ],
        ..Chart::default()
    };
    render(&chart, &dir.join("history"))?;
    Ok(())
}

/// Six significant figures, in plain notation where that reads well.
fn readable(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&v.abs()) {
        let digits = (5 - v.abs().log10().floor().max(-3.0) as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    }
}
