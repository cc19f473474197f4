//! `jounce frf`: the frequency response of a model's linear system to the road; frf.csv,
//! columns.csv, a Bode figure per output and, on an ISO 8608 road, the response PSD.

use clap::Args;

use jounce::Error;
use jounce::io::{ColumnDocs, CsvStream};
use jounce::plot::{Bode, Chart, Series, colors, render, render_bode};
use jounce::study::frf::{FrfReport, FrfRequest, frf, per_metre};

use super::out::OutDir;
use super::{CarArgs, OutArgs};

/// The `frf` command's flags.
#[derive(Args, Debug, Clone)]
pub struct FrfArgs {
    #[command(flatten)]
    car: CarArgs,
    #[command(flatten)]
    pub(crate) request: FrfRequest,
    /// With --road, also write the one-third-octave view of the response PSDs:
    /// third_octave.csv (each band's nominal, centre and edge frequencies, then every
    /// output's r.m.s. in it) and third_octave.png/svg; bands lie wholly within
    /// --f-min..--f-max.
    #[arg(long)]
    third_octave: bool,
    #[command(flatten)]
    out: OutArgs,
}

/// Run `jounce frf`.
pub(crate) fn run(a: &FrfArgs) -> Result<(), Error> {
    let model = a.car.car()?;
    if a.third_octave && a.request.road.is_none() {
        return Err(Error::InvalidOption {
            name: "third_octave",
            value: "(set)".into(),
            why: "the one-third-octave view is of the response PSD: give --road iso8608:CLASS",
        });
    }
    let report = frf(&model, &a.request)?;
    let dir = OutDir::create(&a.out.out, a.out.force)?;
    write(&report, dir.path(), a.third_octave)?;
    let path = dir.final_path("frf.csv");
    dir.commit()?;
    if let Some(rms) = &report.rms {
        for (o, r) in report.outputs.iter().zip(rms) {
            say!(
                "rms {} = {r} {} over {}..{} Hz",
                o.name,
                o.unit,
                a.request.f_min,
                a.request.f_max
            )?;
        }
    }
    say!("wrote {}", path.display())
}

/// Write frf.csv, rms.csv (with a road), columns.csv and the figures into `dir`.
pub(crate) fn write(r: &FrfReport, dir: &std::path::Path, third_octave: bool) -> Result<(), Error> {
    let columns = r.columns();
    let header: Vec<&str> = columns.iter().map(String::as_str).collect();
    let rows = r.rows();
    let mut w = CsvStream::create(&dir.join("frf.csv"), &header)?;
    for row in &rows {
        for v in row {
            w.num(*v);
        }
        w.end_row()?;
    }
    w.finish()?;
    let mut docs = ColumnDocs::new();
    for (c, (unit, meaning)) in columns.iter().zip(r.column_docs()) {
        docs.add("frf.csv", c, &unit, &meaning);
    }
    if let (Some(rms), Some(road)) = (&r.rms, r.road) {
        write_road(r, dir, rms, road, third_octave, &mut docs)?;
    }
    docs.write(dir)?;
    for i in 0..r.outputs.len() {
        figures(r, &rows, i, dir)?;
    }
    Ok(())
}

/// rms.csv and, with `third_octave`, the one-third-octave bands: the outputs on the report's
/// ISO 8608 road (`class`, `speed`), with their r.m.s. values `rms`.
fn write_road(
    r: &FrfReport,
    dir: &std::path::Path,
    rms: &[f64],
    (class, speed): (jounce::model::iso8608::Iso8608Class, f64),
    third_octave: bool,
    docs: &mut ColumnDocs,
) -> Result<(), Error> {
    let mut w = CsvStream::create(&dir.join("rms.csv"), &["output", "rms", "unit"])?;
    for (o, v) in r.outputs.iter().zip(rms) {
        w.text(&o.name);
        w.num(*v);
        w.text(&o.unit);
        w.end_row()?;
    }
    w.finish()?;
    docs.add("rms.csv", "output", "-", "the output");
    docs.add(
            "rms.csv",
            "rms",
            "(unit column)",
            &format!(
                "r.m.s. on an ISO 8608 class {class:?} road at {speed} m/s: the square root of the PSD's integral over the frequencies of frf.csv (trapezoidal rule)"
            ),
        );
    docs.add("rms.csv", "unit", "-", "the unit of rms");
    if third_octave && let Some(p) = &r.psd {
        let columns: Vec<Vec<f64>> = (0..r.outputs.len())
            .map(|i| p.iter().map(|row| row[i]).collect())
            .collect();
        let signals: Vec<super::bands::Signal> = r
            .outputs
            .iter()
            .zip(&columns)
            .map(|(o, psd)| super::bands::Signal {
                name: &o.name,
                unit: &o.unit,
                psd,
            })
            .collect();
        let what = format!("{} on ISO 8608 class {class:?} at {speed} m/s", r.model);
        super::bands::write(dir, &r.freqs, &signals, &what, docs, "third_octave")?;
    }
    Ok(())
}

/// The figures of output `i` (its columns in `rows`): its Bode diagram and, on a road, its
/// PSD.
fn figures(r: &FrfReport, rows: &[Vec<f64>], i: usize, dir: &std::path::Path) -> Result<(), Error> {
    let o = &r.outputs[i];
    // Where the response is rounding its phase is NaN and left out: the title says so (the
    // subtitle is full on a full car).
    let unresolved = r.phase_resolved.iter().filter(|k| !k[i]).count();
    let rounding = match unresolved {
        0 => String::new(),
        n if n == r.freqs.len() => " (rounding at every frequency: no phase)".to_string(),
        n => format!(" (rounding at {n} frequencies: no phase there)"),
    };
    let bode = Bode {
        title: format!(
            "{}: {} per metre of road height{rounding}",
            r.model,
            jounce::plot::readable(&o.name)
        ),
        subtitle: format!("{}; {}", r.regime, r.input),
        mag_label: format!("|{}| [{}]", o.name, per_metre(&o.unit)),
        magnitude: rows.iter().map(|row| (row[0], row[1 + 2 * i])).collect(),
        phase: rows.iter().map(|row| (row[0], row[2 + 2 * i])).collect(),
    };
    let stem: String = o
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    render_bode(&bode, &dir.join(format!("bode_{stem}")))?;
    if let (Some(p), Some((class, speed))) = (&r.psd, r.road) {
        let unit = format!("({})^2/Hz", o.unit);
        let rms = r.rms.as_ref().map_or(f64::NAN, |v| v[i]);
        let chart = Chart {
            title: format!(
                "PSD of {}: {} on ISO 8608 class {class:?} at {speed} m/s",
                jounce::plot::readable(&o.name),
                r.model
            ),
            log_log: true,
            x_label: "frequency [Hz]".into(),
            y_label: format!("PSD [{unit}]"),
            series: vec![Series::line(
                format!(
                    "{} (r.m.s. {rms:.4e} {})",
                    jounce::plot::legend(&o.name, &unit),
                    o.unit
                ),
                r.freqs.iter().zip(p).map(|(f, row)| (*f, row[i])).collect(),
                colors::LINEAR,
            )],
            ..Chart::default()
        };
        render(&chart, &dir.join(format!("psd_{stem}")))?;
    }
    Ok(())
}
