//! `jounce ride`: a vehicle over a road at a speed; ISO 2631-1 ride metrics, spectra and time
//! histories.

use std::path::Path;

use clap::Args;

use jounce::Error;
use jounce::io::{ColumnDocs, CsvStream};
use jounce::model::vehicle::VehicleSpec;
use jounce::plot::{Chart, Envelope, Series, colors, render};
use jounce::study::ride::{RideRequest, prepare};

use super::out::OutDir;
use super::{CarArgs, MethodArgs, OutArgs};

/// The road and the ride's options, shared by `ride` and `study`.
#[derive(Args, Debug, Clone)]
pub struct RoadArgs {
    #[command(flatten)]
    pub(crate) request: RideRequest,
}

/// The `ride` command's flags.
#[derive(Args, Debug, Clone)]
pub struct RideArgs {
    #[command(flatten)]
    car: CarArgs,
    #[command(flatten)]
    road: RoadArgs,
    /// Forward speed [m/s] (replaces the model's).
    #[arg(long, allow_hyphen_values = true, value_name = "M/S")]
    speed: f64,
    /// Seed of the random road (iso8608).
    #[arg(long, default_value_t = 1, value_name = "N", allow_hyphen_values = true, value_parser = seed)]
    seed: u64,
    /// A second seed for tracks whose name contains `right` (an independent right wheel
    /// path); by default every track runs in the same path.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = seed)]
    right_seed: Option<u64>,
    /// Columns of history.csv to draw, each in its own figure plot_<name>.png/svg with the
    /// time a stop is engaged or a wheel is in the air shaded: names (front_tyre.force,
    /// road.front, body.acc.wk, front_damper.travel, front_damper.velocity), `forces` (every
    /// element force), `travel` (every element's travel), `velocity` (every element's
    /// extension rate) or `road` (every track).
    #[arg(long, value_name = "NAME[,NAME...]", value_delimiter = ',')]
    plot: Vec<String>,
    /// Also write the one-third-octave view of the PSDs: third_octave.csv (each band's
    /// nominal, centre and edge frequencies, then every signal's r.m.s. in it) and
    /// third_octave.png/svg.
    #[arg(long)]
    third_octave: bool,
    #[command(flatten)]
    method: MethodArgs,
    #[command(flatten)]
    out: OutArgs,
}

impl RoadArgs {
    /// The ride these flags ask for, at speed 0 and seed 1 (the caller sets both).
    pub(super) fn request(&self, method: jounce::integrators::Method) -> RideRequest {
        RideRequest {
            method,
            ..self.request.clone()
        }
    }
}

impl RideArgs {
    fn request(&self) -> Result<RideRequest, Error> {
        Ok(RideRequest {
            speed: self.speed,
            seed: self.seed,
            right_seed: self.right_seed,
            ..self.road.request(self.method.method()?)
        })
    }
}

pub(super) fn run(a: &RideArgs) -> Result<(), Error> {
    let setup = prepare(&a.car.car()?, &a.request()?)?;
    let (spec, t_end) = (&setup.spec, setup.t_end);
    let speed = spec.speed.unwrap_or(a.speed);
    let names = setup.history_names()?;
    let picked = plotted(&a.plot, &names)?;
    let dir = OutDir::create(&a.out.out, a.out.force)?;
    let header_refs: Vec<&str> = names.iter().map(|(n, _)| n.as_str()).collect();
    let mut hist = CsvStream::create_in_background(&dir.path().join("history.csv"), &header_refs)?;
    let pb = super::time_bar("ride [{bar:40}] {percent}% ({elapsed}, eta {eta})");
    // Time histories for the figures: the envelope of at most 2000 runs of rows.
    let stride = ((t_end / a.road.request.dt) / 2000.0).ceil().max(1.0) as usize;
    let mut acc = Envelope::new(stride);
    let mut weighted = Envelope::new(stride);
    let mut chosen: Vec<Envelope> = picked.iter().map(|_| Envelope::new(stride)).collect();
    let mut shade = Shading::new(spec, &names, t_end);
    let mut k = 0usize;
    let mut sink = |row: &[f64]| -> jounce::Result<()> {
        for &v in row {
            hist.num(v);
        }
        hist.end_row()?;
        acc.push(row[0], row[1]);
        weighted.push(row[0], row[2]);
        for (env, &c) in chosen.iter_mut().zip(&picked) {
            env.push(row[0], row[c]);
        }
        shade.push(row);
        if k.is_multiple_of(stride) {
            pb.set_position((1000.0 * row[0] / t_end) as u64);
        }
        k += 1;
        Ok(())
    };
    let report = setup.run(Some(&mut sink))?;
    pb.finish_and_clear();
    hist.finish()?;
    let what = format!(
        "{} on {} at {speed} m/s over {} m{}",
        spec.name,
        a.road.request.road,
        a.road.request.length,
        if a.road.request.road.starts_with("iso8608:") {
            format!(" (seed {})", a.seed)
        } else {
            String::new()
        }
    );
    let bands = shade.finish(t_end);
    write_outputs(
        dir.path(),
        spec,
        speed,
        a.road.request.length,
        &report,
        &names,
        (&what, acc.finish(), weighted.finish()),
        &bands,
        a.third_octave,
    )?;
    for (env, &c) in chosen.into_iter().zip(&picked) {
        plot(dir.path(), env, &names[c], &what, &bands)?;
    }
    let summary = serde_json::json!({
        "model": spec.name,
        "road": a.road.request.road,
        "speed_m_s": speed,
        "length_m": a.road.request.length,
        "lead_in_m": a.road.request.lead_in,
        "road_start_s": setup.road_start,
        "duration_s": t_end,
        "method": setup.opts.method.name(),
        "events": report.events,
        "psd_segments": report.psd_segments,
        "metrics": report.metrics.iter().map(|m| (m.name.clone(), m.value)).collect::<std::collections::BTreeMap<_, _>>(),
    });
    let target = dir.commit()?;
    say!("{summary}")?;
    eprintln!("wrote {}", target.display());
    Ok(())
}

/// The figure of a chosen column (`name`, `unit`): its envelope `env` over the ride `what`,
/// with the shaded `bands`.
fn plot(
    dir: &Path,
    env: Envelope,
    (name, unit): &(String, &'static str),
    what: &str,
    bands: &[(f64, f64)],
) -> Result<(), Error> {
    let chart = Chart {
        title: format!("{}: {what}", jounce::plot::readable(name)),
        x_label: "time [s]".into(),
        y_label: jounce::plot::legend(name, unit),
        series: vec![Series::line(
            jounce::plot::legend(name, unit),
            env.finish(),
            colors::LINEAR,
        )],
        bands: bands.to_vec(),
        band_label: BAND_LABEL.into(),
        ..Chart::default()
    };
    render(&chart, &dir.join(format!("plot_{}", file_stem(name))))?;
    Ok(())
}

/// A figure's points.
type Points = Vec<(f64, f64)>;

#[allow(clippy::too_many_arguments)]
fn write_outputs(
    dir: &Path,
    spec: &VehicleSpec,
    speed: f64,
    length: f64,
    report: &jounce::analysis::ride::RideReport,
    names: &[(String, &'static str)],
    (what, acc, weighted): (&str, Points, Points),
    bands: &[(f64, f64)],
    third_octave: bool,
) -> Result<(), Error> {
    write_metrics(dir, spec, speed, length, report)?;
    let mut docs = ColumnDocs::new();
    for (n, u) in names {
        docs.add("history.csv", n, u, &history_meaning(n));
    }
    if report.psd.is_some() {
        docs.add("psd.csv", "freq_hz", "Hz", "frequency");
        for (n, u) in &report.psd_signals {
            let m = format!("power spectral density (Welch) of {n}");
            docs.add("psd.csv", n, u, &m);
        }
    }
    let mc = "metrics.csv";
    docs.add(mc, "name", "-", "the metric");
    docs.add(mc, "value", "(unit column)", "its value");
    docs.add(mc, "unit", "-", "the unit of the value");
    docs.add(mc, "description", "-", "what the metric is");
    match &report.psd {
        Some((f, p)) if third_octave => {
            let signals: Vec<super::bands::Signal> = report
                .psd_signals
                .iter()
                .zip(p)
                .map(|((name, _), psd)| super::bands::Signal {
                    name,
                    unit: "m/s^2",
                    psd,
                })
                .collect();
            super::bands::write(dir, f, &signals, what, &mut docs, "third_octave")?;
        }
        None if third_octave => eprintln!(
            "warning: no one-third-octave view (--third-octave): the record is shorter than one Welch segment"
        ),
        _ => {}
    }
    docs.write(dir)?;
    if let Some((f, p)) = &report.psd {
        write_psd(dir, report, f, p, what)?;
    }
    acceleration_figure(dir, names, what, acc, weighted, bands)
}

/// metrics.csv and metrics.md: every metric with its unit and meaning.
fn write_metrics(
    dir: &Path,
    spec: &VehicleSpec,
    speed: f64,
    length: f64,
    report: &jounce::analysis::ride::RideReport,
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
            super::six_figures(x.value),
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
    Ok(())
}

/// psd.csv and psd.png/svg: the spectra at frequencies `f`, drawn up to where 99.9 % of the
/// unweighted power lies.
fn write_psd(
    dir: &Path,
    report: &jounce::analysis::ride::RideReport,
    f: &[f64],
    p: &[Vec<f64>],
    what: &str,
) -> Result<(), Error> {
    let mut header = vec!["freq_hz"];
    header.extend(report.psd_signals.iter().map(|(n, _)| n.as_str()));
    let mut w = CsvStream::create(&dir.join("psd.csv"), &header)?;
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
        title: format!("PSD of the vertical acceleration: {what}"),
        log_log: true,
        x_label: "frequency [Hz]".into(),
        y_label: "PSD [(m/s^2)^2/Hz]".into(),
        series: vec![
            Series::line(
                jounce::plot::readable(&report.psd_signals[0].0),
                pick(&p[0]),
                colors::LINEAR,
            ),
            Series::line(
                jounce::plot::readable(&report.psd_signals[1].0),
                pick(&p[1]),
                colors::NONLINEAR,
            ),
        ],
        ..Chart::default()
    };
    render(&chart, &dir.join("psd"))?;
    Ok(())
}

/// history.png/svg: the point's acceleration, unweighted and weighted, over time with the
/// regimes shaded.
fn acceleration_figure(
    dir: &Path,
    names: &[(String, &'static str)],
    what: &str,
    acc: Points,
    weighted: Points,
    bands: &[(f64, f64)],
) -> Result<(), Error> {
    let chart = Chart {
        title: format!("Vertical acceleration: {what}"),
        x_label: "time [s]".into(),
        y_label: "acceleration [m/s^2]".into(),
        series: vec![
            Series::line(
                format!("{}, unweighted", jounce::plot::readable(&names[1].0)),
                acc,
                colors::LINEAR,
            ),
            Series::line(
                format!("{} (ISO 2631-1)", jounce::plot::readable(&names[2].0)),
                weighted,
                colors::NONLINEAR,
            ),
        ],
        bands: bands.to_vec(),
        band_label: BAND_LABEL.into(),
        ..Chart::default()
    };
    render(&chart, &dir.join("history"))?;
    Ok(())
}

/// What a column of `history.csv` is (the names `ride_history_names` gives).
fn history_meaning(name: &str) -> String {
    if name == "t" {
        "time".into()
    } else if let Some(track) = name.strip_prefix("road.") {
        format!("road height under track {track}")
    } else if let Some(e) = name.strip_suffix(".force") {
        format!("force of element {e}")
    } else if let Some(e) = name.strip_suffix(".travel") {
        format!("travel of element {e} (extension from static)")
    } else if let Some(e) = name.strip_suffix(".velocity") {
        format!("extension rate of element {e}")
    } else if let Some(p) = name.strip_suffix(".acc") {
        format!("vertical acceleration of {p}, unweighted")
    } else if let Some((p, w)) = name.rsplit_once(".acc.") {
        format!("vertical acceleration of {p}, frequency-weighted by ISO 2631-1 {w}")
    } else {
        name.into()
    }
}

/// A seed as typed: a whole number from 0 to 2^64 - 1 (`-1` is refused by name, not taken for
/// a flag).
fn seed(s: &str) -> Result<u64, String> {
    s.trim().parse::<u64>().map_err(|_| {
        format!(
            "`{}`: a seed is a whole number from 0 to {}",
            jounce::error::clip(s),
            u64::MAX
        )
    })
}

/// The legend of the shaded spans.
const BAND_LABEL: &str = "a stop engaged or a wheel in the air";

/// The history columns `--plot` names, as indices into `names` (`forces`: every element
/// force; `road`: every track's height); an unknown name is refused with the known ones.
fn plotted(asked: &[String], names: &[(String, &'static str)]) -> Result<Vec<usize>, Error> {
    let mut picked = Vec::new();
    for a in asked.iter().map(|a| a.trim()) {
        let found: Vec<usize> = match a {
            "forces" => (0..names.len())
                .filter(|&i| names[i].0.ends_with(".force"))
                .collect(),
            "travel" | "velocity" => (0..names.len())
                .filter(|&i| names[i].0.ends_with(&format!(".{a}")))
                .collect(),
            "road" => (0..names.len())
                .filter(|&i| names[i].0.starts_with("road."))
                .collect(),
            _ => (1..names.len()).filter(|&i| names[i].0 == a).collect(),
        };
        if found.is_empty() {
            let known: Vec<&str> = names[1..].iter().map(|(n, _)| n.as_str()).collect();
            return Err(Error::InvalidModel {
                field: format!("--plot {}", jounce::error::clip(a)),
                why: format!(
                    "no such column of history.csv (known: {}; or forces, travel, velocity, road)",
                    known.join(", ")
                ),
            });
        }
        for i in found {
            if !picked.contains(&i) {
                picked.push(i);
            }
        }
    }
    if picked.len() > 64 {
        return Err(Error::InvalidModel {
            field: "--plot".into(),
            why: format!("{} figures asked for; at most 64", picked.len()),
        });
    }
    Ok(picked)
}

/// A name as a file stem: letters, digits, `-` and `_` kept, anything else `_`.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The spans of a ride where a stop is engaged (its force is not zero: a free stop's force
/// is exactly zero) or a wheel is in the air (a tyre that may lift off carries exactly zero
/// force), from the history's rows.
struct Shading {
    /// History columns of the stops' forces.
    stops: Vec<usize>,
    /// History columns of the forces of the tyres that may lift off.
    tyres: Vec<usize>,
    bands: Vec<(f64, f64)>,
    since: Option<f64>,
    /// Spans closer than this are joined \[s\].
    gap: f64,
}

impl Shading {
    fn new(spec: &VehicleSpec, names: &[(String, &'static str)], t_end: f64) -> Self {
        use jounce::model::vehicle::ElementKind;
        let col = |e: &str| names.iter().position(|(n, _)| *n == format!("{e}.force"));
        let mut stops = Vec::new();
        let mut tyres = Vec::new();
        for e in &spec.elements {
            match e.kind {
                ElementKind::BumpStop | ElementKind::ReboundStop => stops.extend(col(&e.name)),
                ElementKind::Tyre if e.lift_off != Some(false) => tyres.extend(col(&e.name)),
                _ => {}
            }
        }
        Shading {
            stops,
            tyres,
            bands: Vec::new(),
            since: None,
            gap: 1e-3 * t_end,
        }
    }

    fn push(&mut self, row: &[f64]) {
        let on =
            self.stops.iter().any(|&c| row[c] != 0.0) || self.tyres.iter().any(|&c| row[c] == 0.0);
        match (on, self.since) {
            (true, None) => self.since = Some(row[0]),
            (false, Some(t0)) => {
                // joined to the last span when closer than a thousandth of the run (a pixel):
                // the number of spans stays bounded however often the regimes switch
                match self.bands.last_mut() {
                    Some(b) if t0 - b.1 <= self.gap => b.1 = row[0],
                    _ => self.bands.push((t0, row[0])),
                }
                self.since = None;
            }
            _ => {}
        }
    }

    /// Every span, the last closed at `t_end`.
    fn finish(mut self, t_end: f64) -> Vec<(f64, f64)> {
        if let Some(t0) = self.since {
            self.bands.push((t0, t_end));
        }
        self.bands
    }
}
