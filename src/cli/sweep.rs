//! `jounce sweep` and `jounce merge`: the steady state over frequency or a model field, whole
//! or a part at a time, its table and figure, and the parts joined.

use std::path::PathBuf;

use clap::Args;

use jounce::Error;
use jounce::plot::{Chart, Series, colors, render};
use jounce::study::sweep::{SWEEP_FILE, Shard, SweepPlan, SweepRequest, merge, write_part};

use super::args::{CarArgs, MethodArgs, OutArgs};
use super::out::OutDir;
use super::{Outcome, progress_bar};

/// What `sweep` runs.
#[derive(Args, Debug, Clone)]
pub(crate) struct SweepArgs {
    #[command(flatten)]
    pub(crate) car: CarArgs,
    #[command(flatten)]
    pub(crate) request: SweepRequest,
    /// Compute only part K of N disjoint parts of the sweep (K counted from 1) and write
    /// it with a manifest (DIR/sweep.csv, DIR/shard.json) for `jounce merge`; for batch
    /// systems (a Slurm array job runs one part per task).
    #[arg(long, value_name = "K/N")]
    pub(crate) shard: Option<String>,
    #[command(flatten)]
    pub(crate) method: MethodArgs,
    #[command(flatten)]
    pub(crate) out: OutArgs,
}

/// Run `jounce sweep`.
pub(crate) fn run(a: &SweepArgs) -> Result<Outcome, Error> {
    let model = a.car.car()?;
    let request = SweepRequest {
        method: a.method.method()?,
        ..a.request.clone()
    };
    let plan = SweepPlan::new(&model, &request)?;
    let shard = a.shard.as_deref().map(Shard::parse).transpose()?;
    if let Some(sh) = shard {
        sh.check(plan.len())?;
    }
    let dir = OutDir::create(&a.out.out, a.out.force)?;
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

/// Run `jounce merge`: join the part folders `parts` into `out`.
pub(crate) fn merge_parts(parts: &[PathBuf], out: &OutArgs) -> Result<Outcome, Error> {
    let dir = OutDir::create(&out.out, out.force)?;
    let merged = merge(parts, dir.path())?;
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
