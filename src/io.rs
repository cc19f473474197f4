//! Output files: trajectories, event logs, sweeps and tables as CSV with unit-bearing
//! documentation ([`COLUMNS`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::analysis::{Quantity, SweepPoint};
use crate::error::{Error, Result};
use crate::model::{DamperMode, QuarterCar};
use crate::solution::Solution;

/// What the columns of the files mean, with units (written into `summary.md` and shown by the
/// CLI's help).
pub const COLUMNS: &str = "\
Units: displacements in delta0 (the ground amplitude, 1), velocities in delta0/s in \
trajectory.csv and events.csv, in omega delta0 in the figure and sweep files; time in s; \
omega t in rad; frequency in Hz.
- trajectory.csv: t [s]; y1 tyre spring extension, y2 suspension spring extension [delta0]; \
y3 = dy1/dt, y4 = dy2/dt [delta0/s]; x0 ground, x1 unsprung, x2 sprung displacement [delta0]; \
mode (compression|rebound). At a switch two rows share t: before and after.
- events.csv: t [s] of each damper switch; from, to (modes); y1..y4 at the switch; \
bracket_s, the width of the final root bracket [s].
- sweep.csv: f_hz; mean_Q, rms_Q (r.m.s. of the alternating part), amp_Q (half peak-to-peak) \
for Q in x1, x2, y1, y2 [delta0], non-linear model; lin_ the same for the linearised model \
(c_eq of Eq. 13); eq15_mean_y2, Eq. (15)'s estimate of mean(y2) from lin_amp_y2 [delta0]; \
switches_per_period; periods (integrated until periodic).";

fn create(path: &Path) -> Result<BufWriter<File>> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
}

fn csv_err(path: &Path, e: csv::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Write a table: a header and rows of already formatted fields.
pub fn write_table(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<()> {
    let mut w = csv::Writer::from_writer(create(path)?);
    w.write_record(header).map_err(|e| csv_err(path, e))?;
    for r in rows {
        w.write_record(r).map_err(|e| csv_err(path, e))?;
    }
    w.flush().map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Format a float with full round-trip precision.
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

/// `trajectory.csv` from the samples of a quarter-car run.
pub fn write_trajectory(
    path: &Path,
    car: &QuarterCar,
    sol: &Solution<DamperMode, 4>,
) -> Result<()> {
    let s = &sol.samples;
    let rows: Vec<Vec<String>> = (0..s.len())
        .map(|i| {
            let (t, y) = (s.t[i], s.x[i]);
            let x0 = car.ground(t);
            vec![
                num(t),
                num(y[0]),
                num(y[1]),
                num(y[2]),
                num(y[3]),
                num(x0),
                num(y[0] + x0),
                num(y[1] + y[0] + x0),
                s.mode[i].name().to_string(),
            ]
        })
        .collect();
    write_table(
        path,
        &["t", "y1", "y2", "y3", "y4", "x0", "x1", "x2", "mode"],
        &rows,
    )
}

/// `events.csv`: one row per switch.
pub fn write_events(path: &Path, sol: &Solution<DamperMode, 4>) -> Result<()> {
    let rows: Vec<Vec<String>> = sol
        .events
        .iter()
        .map(|e| {
            let y = e.state_before;
            vec![
                num(e.t),
                e.mode_before.name().into(),
                e.mode_after.name().into(),
                num(y[0]),
                num(y[1]),
                num(y[2]),
                num(y[3]),
                num(e.bracket_width),
            ]
        })
        .collect();
    write_table(
        path,
        &["t", "from", "to", "y1", "y2", "y3", "y4", "bracket_s"],
        &rows,
    )
}

/// `sweep.csv`.
pub fn write_sweep(path: &Path, points: &[SweepPoint]) -> Result<()> {
    let qs = [Quantity::X1, Quantity::X2, Quantity::Y1, Quantity::Y2];
    let mut header: Vec<String> = vec!["f_hz".into()];
    for prefix in ["", "lin_"] {
        for q in qs {
            for stat in ["mean", "rms", "amp"] {
                header.push(format!("{prefix}{stat}_{}", q.name()));
            }
        }
    }
    header.extend(["eq15_mean_y2", "switches_per_period", "periods"].map(String::from));
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|p| {
            let mut r = vec![num(p.freq_hz)];
            for lin in [false, true] {
                for q in qs {
                    let (m, s, a) = if lin { p.linear(q) } else { p.nonlinear(q) };
                    r.extend([num(m), num(s), num(a)]);
                }
            }
            r.push(num(p.eq15_mean_y2));
            r.push(p.switches_per_period.to_string());
            r.push(p.periods.to_string());
            r
        })
        .collect();
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    write_table(path, &h, &rows)
}

/// Write a text file.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    let mut f = create(path)?;
    f.write_all(text.as_bytes())
        .and_then(|_| f.flush())
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
}
