//! `jounce steady`: the periodic steady state of a model under harmonic road input, its
//! statistics, one period of every state and output, the dampers' force–velocity loops and
//! the Floquet multipliers, with figures.

use std::path::Path;

use jounce::Error;
use jounce::analysis::PHASE_FLOOR;
use jounce::integrators::Method;
use jounce::io::{ColumnDocs, CsvStream};
use jounce::model::vehicle::{HarmonicRoad, VehicleSpec};
use jounce::plot::{Chart, Series, colors, render};
use jounce::study::steady::{HARMONICS, STAT_MEANINGS, STAT_NAMES, SteadyReport, harmonic_names};

use super::OutArgs;
use super::out::OutDir;

pub(super) fn run(
    spec: &VehicleSpec,
    road: HarmonicRoad,
    method: Method,
    require_stable: bool,
    out: &OutArgs,
) -> Result<(), Error> {
    let dir = OutDir::create(&out.out, out.force)?;
    let r = jounce::study::steady::steady(spec, road, method)?;
    let stable = r.spectral_radius < 1.0;
    if !stable && require_stable {
        return Err(Error::InvalidOption {
            name: "--require-stable",
            value: format!("spectral radius {}", r.spectral_radius),
            why: "the periodic orbit found is not stable (a Floquet multiplier on or outside the unit circle: it would not be reached from nearby starts); nothing written",
        });
    }
    let mut docs = ColumnDocs::new();
    statistics(dir.path(), &r, &mut docs)?;
    period(dir.path(), &r, &mut docs)?;
    floquet(dir.path(), &r, &mut docs)?;
    loops(dir.path(), &r, &mut docs)?;
    docs.write(dir.path())?;
    figures(dir.path(), &r)?;
    let summary = serde_json::json!({
        "model": r.model,
        "freq_hz": r.freq_hz,
        "amplitude": r.amplitude,
        "periods_searched": r.periods,
        "residual": r.residual,
        "events_per_period": r.events_per_period,
        "spectral_radius": r.spectral_radius,
        "stable": stable,
        "mode_at_phase_0": r.mode_at_phase_0,
        "method": r.method,
    });
    let target = dir.commit()?;
    say!("{summary}")?;
    if !stable {
        eprintln!(
            "warning: the periodic orbit is not stable (spectral radius {} >= 1): it is not the response the car settles to from nearby starts (floquet.csv; --require-stable makes this an error)",
            r.spectral_radius
        );
    }
    eprintln!("wrote {}", target.display());
    Ok(())
}

/// statistics.csv: every state's and output's statistics and harmonics over the period.
fn statistics(dir: &Path, r: &SteadyReport, docs: &mut ColumnDocs) -> Result<(), Error> {
    let harmonics = harmonic_names();
    let mut header = vec!["name", "unit"];
    header.extend(STAT_NAMES);
    header.extend(harmonics.iter().map(String::as_str));
    let mut w = CsvStream::create(&dir.join("statistics.csv"), &header)?;
    for (((name, unit), st), h) in r.names.iter().zip(&r.units).zip(&r.stats).zip(&r.harmonics) {
        w.text(name);
        w.text(unit);
        for v in st.iter().chain(h) {
            w.num(*v);
        }
        w.end_row()?;
    }
    w.finish()?;
    let st = "statistics.csv";
    docs.add(st, "name", "-", "the state or output");
    docs.add(
        st,
        "unit",
        "-",
        "its unit (the unit of the statistics on its row)",
    );
    for (n, m) in STAT_NAMES.iter().zip(STAT_MEANINGS) {
        docs.add(st, n, "(unit column)", m);
    }
    for k in 1..=HARMONICS {
        docs.add(
            st,
            &format!("h{k}_amp"),
            "(unit column)",
            &format!("amplitude of harmonic {k} (frequency {k} f): the value is mean + sum_k hk_amp cos(2 pi k f t + hk_phase_deg)"),
        );
        docs.add(
            st,
            &format!("h{k}_phase_deg"),
            "deg",
            &format!("phase of harmonic {k} at t = 0, where the road is amplitude sin(2 pi f t); NaN where h{k}_amp is at most {PHASE_FLOOR:e} of the row's largest magnitude over the period (rounding and the search's tolerance set such a phase, not the orbit)"),
        );
    }
    Ok(())
}

/// period.csv: one period of every state and output, with the mode.
fn period(dir: &Path, r: &SteadyReport, docs: &mut ColumnDocs) -> Result<(), Error> {
    let mut header = vec!["phase", "t"];
    header.extend(r.names.iter().map(String::as_str));
    header.push("mode");
    let mut p = CsvStream::create(&dir.join("period.csv"), &header)?;
    let n = r.period_t.len() as f64;
    for (i, ((t, row), mode)) in r
        .period_t
        .iter()
        .zip(&r.period)
        .zip(&r.period_modes)
        .enumerate()
    {
        p.num(i as f64 / n);
        p.num(*t);
        for v in row {
            p.num(*v);
        }
        p.text(mode);
        p.end_row()?;
    }
    p.finish()?;
    docs.add(
        "period.csv",
        "phase",
        "-",
        "fraction of the period, from 0 (phase 0 of the road)",
    );
    docs.add("period.csv", "t", "s", "time from phase 0");
    for (n, u) in r.names.iter().zip(&r.units) {
        docs.add("period.csv", n, u, "its value on the periodic orbit");
    }
    docs.add("period.csv", "mode", "-", "every element's regime");
    Ok(())
}

/// floquet.csv: the Floquet multipliers.
fn floquet(dir: &Path, r: &SteadyReport, docs: &mut ColumnDocs) -> Result<(), Error> {
    let mut f = CsvStream::create(
        &dir.join("floquet.csv"),
        &["index", "re", "im", "magnitude"],
    )?;
    for (i, &(re, im)) in r.multipliers.iter().enumerate() {
        f.int(i as u64);
        f.num(re);
        f.num(im);
        f.num(re.hypot(im));
        f.end_row()?;
    }
    f.finish()?;
    docs.file(
        "floquet.csv",
        &[
            ("index", "-", "multiplier number, by decreasing magnitude"),
            ("re", "-", "real part of the Floquet multiplier"),
            ("im", "-", "imaginary part"),
            (
                "magnitude",
                "-",
                "its magnitude (the orbit is stable when all are below 1)",
            ),
        ],
    );
    Ok(())
}

/// loops.csv: each damper's velocity and force over the period (none without dampers).
fn loops(dir: &Path, r: &SteadyReport, docs: &mut ColumnDocs) -> Result<(), Error> {
    let n = r.period_t.len() as f64;
    if !r.loops.is_empty() {
        let mut header = vec!["phase".to_string(), "t".to_string()];
        for (d, _) in &r.loops {
            header.push(format!("{d}.velocity"));
            header.push(format!("{d}.force"));
        }
        let refs: Vec<&str> = header.iter().map(String::as_str).collect();
        let mut l = CsvStream::create(&dir.join("loops.csv"), &refs)?;
        for (i, t) in r.period_t.iter().enumerate() {
            l.num(i as f64 / n);
            l.num(*t);
            for (_, pts) in &r.loops {
                l.num(pts[i].0);
                l.num(pts[i].1);
            }
            l.end_row()?;
        }
        l.finish()?;
        docs.add(
            "loops.csv",
            "phase",
            "-",
            "fraction of the period, from 0 (phase 0 of the road)",
        );
        docs.add("loops.csv", "t", "s", "time from phase 0");
        for (d, _) in &r.loops {
            docs.add(
                "loops.csv",
                &format!("{d}.velocity"),
                "m/s",
                &format!("velocity of damper `{d}`: its extension rate, positive in rebound"),
            );
            docs.add(
                "loops.csv",
                &format!("{d}.force"),
                "N",
                &format!("force of damper `{d}`, positive in extension"),
            );
        }
    }
    Ok(())
}

/// period.png/svg (one period of every vertical displacement and road height) and, with
/// dampers, loops.png/svg (each damper's force against its velocity over the period).
fn figures(dir: &Path, r: &SteadyReport) -> Result<(), Error> {
    let what = format!(
        "{} at {} Hz, road amplitude {} m{}",
        r.model,
        r.freq_hz,
        r.amplitude,
        if r.spectral_radius < 1.0 {
            ""
        } else {
            " (an unstable orbit)"
        }
    );
    let mut series = Vec::new();
    for (j, name) in r.names.iter().enumerate() {
        if !(name.ends_with(".z") || name.starts_with("road.")) {
            continue;
        }
        let pts = r
            .period_t
            .iter()
            .zip(&r.period)
            .map(|(t, row)| (*t, row[j]))
            .collect();
        let color = colors::CYCLE[series.len() % colors::CYCLE.len()];
        let s = Series::line(jounce::plot::legend(name, "m"), pts, color);
        series.push(if name.starts_with("road.") {
            s.dashed()
        } else {
            s
        });
    }
    // Shaded: where a stop is engaged or a wheel is in the air.
    let mut bands: Vec<(f64, f64)> = Vec::new();
    let step = r.period_t.get(1).copied().unwrap_or(0.0);
    for (t, mode) in r.period_t.iter().zip(&r.period_modes) {
        if super::shaded(mode) {
            match bands.last_mut() {
                Some(b) if (b.1 - t).abs() < 0.5 * step => b.1 = t + step,
                _ => bands.push((*t, t + step)),
            }
        }
    }
    render(
        &Chart {
            title: format!("One period of the steady state: {what}"),
            bands,
            band_label: "a stop engaged or a wheel in the air".into(),
            x_label: "time from phase 0 [s]".into(),
            y_label: "vertical displacement from static [m]".into(),
            series,
            ..Chart::default()
        },
        &dir.join("period"),
    )?;
    if !r.loops.is_empty() {
        let series = r
            .loops
            .iter()
            .enumerate()
            .map(|(k, (d, pts))| {
                // closed: the last point joins the first
                let mut pts = pts.clone();
                if let Some(&p0) = pts.first() {
                    pts.push(p0);
                }
                Series::line(
                    jounce::plot::readable(d),
                    pts,
                    colors::CYCLE[k % colors::CYCLE.len()],
                )
            })
            .collect();
        render(
            &Chart {
                title: format!("Damper force against velocity over one period: {what}"),
                x_label: "velocity (extension rate; rebound > 0) [m/s]".into(),
                y_label: "force (extension > 0) [N]".into(),
                series,
                ..Chart::default()
            },
            &dir.join("loops"),
        )?;
    }
    Ok(())
}
