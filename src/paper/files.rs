//! The paper's `sweep.csv`, with the linearised model beside the non-linear one, and the
//! documentation of its columns. (Runs of the paper's car are written by the generic writers:
//! it is the `paper` vehicle preset.)

use std::path::Path;

use super::stats::Quantity;
use super::sweep::SweepPoint;
use crate::error::Result;
use crate::io::{ColumnDocs, num, sweep_stat_meaning, write_table};

/// What the columns of `reproduce`'s files mean, with units (written into `summary.md`).
pub const COLUMNS: &str = "\
Units (the paper's): displacements in delta0 (the ground amplitude, 1), velocities in \
omega delta0, omega t in rad; frequency in Hz.
- sweep.csv: f_hz; mean_Q, rms_Q (r.m.s. of the alternating part), amp_Q (half peak-to-peak) \
for Q in x1, x2, y1, y2 [delta0], non-linear model; lin_ the same for the linearised model \
(c_eq of Eq. 13); eq15_mean_y2, Eq. (15)'s estimate of mean(y2) from lin_amp_y2 [delta0]; \
switches_per_period; periods (integrated until periodic).
columns.csv (file, column, unit, meaning) documents every column of every CSV file.";

/// The quantities of the paper's `sweep.csv`, in column order.
pub const PAPER_SWEEP_QUANTITIES: [Quantity; 4] =
    [Quantity::X1, Quantity::X2, Quantity::Y1, Quantity::Y2];

/// The columns of the paper's `sweep.csv` (what `reproduce` writes).
pub fn paper_sweep_header() -> Vec<String> {
    let mut header: Vec<String> = vec!["f_hz".into()];
    for prefix in ["", "lin_"] {
        for q in PAPER_SWEEP_QUANTITIES {
            for stat in ["mean", "rms", "amp"] {
                header.push(format!("{prefix}{stat}_{}", q.name()));
            }
        }
    }
    header.extend(["eq15_mean_y2", "switches_per_period", "periods"].map(String::from));
    header
}

/// The columns of the paper's `sweep.csv`, documented ([`paper_sweep_header`]).
pub fn paper_sweep_columns() -> ColumnDocs {
    let mut d = ColumnDocs::new();
    for n in paper_sweep_header() {
        let (unit, meaning) = match n.as_str() {
            "f_hz" => ("Hz", "excitation frequency".to_string()),
            "eq15_mean_y2" => (
                "delta0",
                "Eq. (15)'s estimate of mean(y2) from lin_amp_y2".into(),
            ),
            "switches_per_period" => ("-", "damper switches per period".into()),
            "periods" => ("-", "periods integrated until periodic".into()),
            other => ("delta0", sweep_stat_meaning(other).unwrap_or_default()),
        };
        d.add("sweep.csv", &n, unit, &meaning);
    }
    d
}

/// `sweep.csv`.
pub fn write_sweep(path: &Path, points: &[SweepPoint]) -> Result<()> {
    let qs = PAPER_SWEEP_QUANTITIES;
    let header = paper_sweep_header();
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
