//! The paper's files: `trajectory.csv` and `events.csv` in its coordinates y1–y4 (streamed
//! or from a kept solution), its `sweep.csv` with the linearised model beside the non-linear
//! one, and the documentation of their columns.

use std::path::Path;

use super::quarter_car::{DamperMode, QuarterCar};
use super::stats::Quantity;
use super::sweep::SweepPoint;
use crate::error::Result;
use crate::events::Observer;
use crate::io::{ColumnDocs, CsvStream, num, sweep_stat_meaning, system_columns, write_table};
use crate::model::{Described, State};
use crate::solution::{Event, Solution};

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
switches_per_period; periods (integrated until periodic).
Vehicle models (presets other than paper, --model): SI units. Every output folder has columns.csv \
(file, column, unit, meaning) documenting every column of its CSV files; headers carry names only, \
and text fields with commas are quoted.";

/// Columns of `trajectory.csv`.
pub const TRAJECTORY_HEADER: [&str; 9] = ["t", "y1", "y2", "y3", "y4", "x0", "x1", "x2", "mode"];
/// Columns of `events.csv`.
pub const EVENTS_HEADER: [&str; 8] = ["t", "from", "to", "y1", "y2", "y3", "y4", "bracket_s"];

/// Streams a quarter-car run into `trajectory.csv` and `events.csv` as it is integrated (an
/// [`Observer`] for [`solve_observed`](crate::solve_observed)), so that memory stays flat
/// whatever the run's length.
#[derive(Debug)]
pub struct QuarterCarCsv<'a> {
    car: &'a QuarterCar,
    trajectory: CsvStream,
    events: CsvStream,
    /// Largest output time written so far \[s\].
    pub t_written: f64,
}

impl<'a> QuarterCarCsv<'a> {
    /// Create both files (headers written).
    pub fn create(car: &'a QuarterCar, trajectory: &Path, events: &Path) -> Result<Self> {
        Ok(QuarterCarCsv {
            car,
            trajectory: CsvStream::create(trajectory, &TRAJECTORY_HEADER)?,
            events: CsvStream::create(events, &EVENTS_HEADER)?,
            t_written: f64::NEG_INFINITY,
        })
    }

    /// Rows written to (trajectory.csv, events.csv).
    pub fn rows(&self) -> (u64, u64) {
        (self.trajectory.rows(), self.events.rows())
    }

    /// Flush and sync both files.
    pub fn finish(self) -> Result<()> {
        self.trajectory.finish()?;
        self.events.finish()
    }
}

impl Observer<DamperMode, 4> for QuarterCarCsv<'_> {
    fn sample(&mut self, t: f64, y: &State<4>, mode: DamperMode) -> Result<()> {
        let x0 = self.car.ground(t);
        let w = &mut self.trajectory;
        for v in [t, y[0], y[1], y[2], y[3], x0, y[0] + x0, y[1] + y[0] + x0] {
            w.num(v);
        }
        w.text(mode.name());
        self.t_written = t;
        w.end_row()
    }

    fn event(&mut self, e: &Event<DamperMode, 4>) -> Result<()> {
        let y = e.state_before;
        let w = &mut self.events;
        w.num(e.t);
        w.text(e.mode_before.name());
        w.text(e.mode_after.name());
        for v in [y[0], y[1], y[2], y[3], e.bracket_width] {
            w.num(v);
        }
        w.end_row()
    }
}

/// `trajectory.csv` from the samples of a quarter-car run.
pub fn write_trajectory(
    path: &Path,
    car: &QuarterCar,
    sol: &Solution<DamperMode, 4>,
) -> Result<()> {
    let mut w = CsvStream::create(path, &TRAJECTORY_HEADER)?;
    let s = &sol.samples;
    for i in 0..s.len() {
        let (t, y) = (s.t[i], s.x[i]);
        let x0 = car.ground(t);
        for v in [t, y[0], y[1], y[2], y[3], x0, y[0] + x0, y[1] + y[0] + x0] {
            w.num(v);
        }
        w.text(s.mode[i].name());
        w.end_row()?;
    }
    w.finish()
}

/// `events.csv`: one row per switch.
pub fn write_events(path: &Path, sol: &Solution<DamperMode, 4>) -> Result<()> {
    let mut w = CsvStream::create(path, &EVENTS_HEADER)?;
    for e in &sol.events {
        let y = e.state_before;
        w.num(e.t);
        w.text(e.mode_before.name());
        w.text(e.mode_after.name());
        for v in [y[0], y[1], y[2], y[3], e.bracket_width] {
            w.num(v);
        }
        w.end_row()?;
    }
    w.finish()
}

/// The quantities of the paper's `sweep.csv`, in column order.
pub const PAPER_SWEEP_QUANTITIES: [Quantity; 4] =
    [Quantity::X1, Quantity::X2, Quantity::Y1, Quantity::Y2];

/// The columns of the paper's `sweep.csv` (what `reproduce` and the paper's `sweep` write).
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

/// The columns of the paper's car's `trajectory.csv` and `events.csv` ([`TRAJECTORY_HEADER`],
/// [`EVENTS_HEADER`]: the generic ones without `element`, since its one damper is what switches).
pub fn paper_columns(car: &QuarterCar) -> ColumnDocs {
    let mut d = ColumnDocs::new();
    for [file, column, unit, meaning] in system_columns(car).rows() {
        let meaning = match (file.as_str(), column.as_str()) {
            ("events.csv", "element") => continue,
            (_, "mode") => "the damper's regime; at a switch two rows share t: before and after",
            ("events.csv", "from") => "the damper's regime before the switch",
            ("events.csv", "to") => "the damper's regime after the switch",
            _ => meaning.as_str(),
        };
        d.add(file, column, unit, meaning);
    }
    d
}

/// The paper's car in the generic writers' terms (the Python package's `simulate` uses it):
/// its states in units of the road amplitude `a`, the ground and the two masses' positions
/// as outputs (the columns of [`TRAJECTORY_HEADER`]).
impl Described<4> for QuarterCar {
    fn state_names(&self) -> Vec<String> {
        ["y1", "y2", "y3", "y4"].map(String::from).to_vec()
    }
    fn state_units(&self) -> Vec<String> {
        ["a", "a", "a/s", "a/s"].map(String::from).to_vec()
    }
    fn output_names(&self) -> Vec<String> {
        ["x0", "x1", "x2"].map(String::from).to_vec()
    }
    fn output_docs(&self) -> Vec<(String, String)> {
        [
            "ground position (units of the road amplitude a)",
            "wheel position x1 = y1 + x0",
            "body position x2 = y2 + y1 + x0",
        ]
        .map(|m| ("a".to_string(), m.to_string()))
        .to_vec()
    }
    fn outputs(&self, _mode: DamperMode, t: f64, y: &State<4>, out: &mut Vec<f64>) {
        let x0 = self.ground(t);
        out.extend([x0, y[0] + x0, y[1] + y[0] + x0]);
    }
    fn mode_name(&self, mode: DamperMode) -> String {
        mode.name().to_string()
    }
}
