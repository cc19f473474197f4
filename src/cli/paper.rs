//! `jounce reproduce` (the paper's Table 1 and figures) and `jounce preset` (a preset as a
//! model file or parameter file, or the list of them).

use std::path::PathBuf;

use indicatif::ProgressBar;

use jounce::Error;
use jounce::error::clip;
use jounce::model::vehicle::file::to_toml;
use jounce::model::vehicle::presets;
use jounce::model::{PARAM_PRESETS, QuarterCarParams};
use jounce::paper::SteadyStateOptions;
use jounce::paper::reproduce::{ReproduceOptions, reproduce};
use jounce::study::ModelSource;
use jounce::study::sweep::frequency_range;

use super::Outcome;
use super::args::{CarArgs, MethodArgs, OutArgs};
use super::out::OutDir;

/// Run `jounce reproduce` over the sweep `(f_min, f_max, points)`.
pub(crate) fn reproduce_paper(
    car: &CarArgs,
    out: &OutArgs,
    (f_min, f_max, points): (f64, f64, usize),
    method: &MethodArgs,
) -> Result<Outcome, Error> {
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
            pb.set_style(super::bar_style(super::COUNT_TEMPLATE));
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

/// Run `jounce preset`: list the presets, or print one as a model file (or, with `params`,
/// as the quarter car's parameter file).
pub(crate) fn preset(name: Option<String>, list: bool, params: bool) -> Result<Outcome, Error> {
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
    let model = ModelSource::preset(&name).map_err(|_| Error::InvalidOption {
        name: "NAME",
        value: clip(&name),
        why: "unknown preset (known: paper, paper-as-printed, quarter-car-stops, half-car, full-car, half-car-seat, quarter-car-friction, quarter-car-skyhook, quarter-car-skyhook-100hz; see --list)",
    })?;
    say_raw!("{}", to_toml(&model.spec)?)?;
    Ok(Outcome::Done)
}
