//! Output files: trajectories, event logs, sweeps and tables as CSV with unit-bearing
//! documentation ([`COLUMNS`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::analysis::{Quantity, SweepPoint};
use crate::error::{Error, Result, one_line, toml_message};
use crate::events::Observer;
use crate::files::read_text;
use crate::model::{DamperMode, Described, QuarterCar, QuarterCarParams, State};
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

/// Read a parameter file: a regular file of at most 1 MiB (never a device or a FIFO), parsed
/// as TOML, or JSON by a `.json` extension. Errors name the field and the line, and echo at
/// most about 200 characters of the file.
pub fn load_params(path: &Path) -> Result<QuarterCarParams> {
    let err = |why: String| Error::Config {
        path: path.to_path_buf(),
        why,
    };
    let text = read_text(path, MAX_CONFIG_BYTES).map_err(err)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    parse_params(&text, json).map_err(err)
}

/// Parse quarter-car parameters from TOML (or JSON) text. The message names the field and, for
/// TOML, the line; it quotes at most about 200 characters of the text. The values are not
/// validated here ([`QuarterCarParams::validate`] does that).
pub fn parse_params(text: &str, json: bool) -> std::result::Result<QuarterCarParams, String> {
    let parsed = if json {
        serde_json::from_str::<QuarterCarParams>(text).map_err(|e| e.to_string())
    } else {
        toml::from_str::<QuarterCarParams>(text).map_err(|e| toml_message(text, &e))
    };
    parsed.map_err(|why| one_line(&why))
}

/// Largest parameter file read.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// Create `path` for buffered writing; the error names the file.
pub(crate) fn create(path: &Path) -> Result<BufWriter<File>> {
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

/// A CSV file written row by row as the run produces it: fields go into one reused line
/// buffer (floats in the shortest form that reads back to the same `f64`, by `ryu`), lines into
/// a buffered file; [`finish`](Self::finish) flushes and syncs it. Memory does not grow with the
/// number of rows.
pub struct CsvStream {
    path: PathBuf,
    w: BufWriter<File>,
    line: String,
    fmt: ryu::Buffer,
    rows: u64,
}

impl std::fmt::Debug for CsvStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvStream")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .finish()
    }
}

impl CsvStream {
    /// Create `path` and write the header.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let mut s = CsvStream {
            path: path.to_path_buf(),
            w: create(path)?,
            line: String::with_capacity(256),
            fmt: ryu::Buffer::new(),
            rows: 0,
        };
        for h in header {
            s.text(h);
        }
        s.end_row()?;
        s.rows = 0;
        Ok(s)
    }

    fn sep(&mut self) {
        if !self.line.is_empty() {
            self.line.push(',');
        }
    }

    /// Append a number.
    #[inline]
    pub fn num(&mut self, x: f64) {
        self.sep();
        let s = self.fmt.format(x);
        self.line.push_str(s);
    }

    /// Append a text field, quoted as RFC 4180 asks when it holds a comma, a quote or a line
    /// break (quotes doubled), so that every CSV reader sees one field.
    pub fn text(&mut self, s: &str) {
        self.sep();
        if s.contains([',', '"', '\n', '\r']) {
            self.line.push('"');
            for c in s.chars() {
                if c == '"' {
                    self.line.push('"');
                }
                self.line.push(c);
            }
            self.line.push('"');
        } else {
            self.line.push_str(s);
        }
    }

    /// Append an integer.
    pub fn int(&mut self, n: u64) {
        self.sep();
        let _ = std::fmt::Write::write_fmt(&mut self.line, format_args!("{n}"));
    }

    /// End the row and write it.
    pub fn end_row(&mut self) -> Result<()> {
        self.line.push('\n');
        let r = self.w.write_all(self.line.as_bytes());
        self.line.clear();
        self.rows += 1;
        r.map_err(|source| Error::Io {
            path: self.path.clone(),
            source,
        })
    }

    /// Rows written (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flush and sync the file to disk.
    pub fn finish(mut self) -> Result<()> {
        let path = self.path.clone();
        let io = |source| Error::Io {
            path: path.clone(),
            source,
        };
        self.w.flush().map_err(io)?;
        self.w.get_ref().sync_all().map_err(io)
    }
}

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

/// What a sweep statistic column is: `mean_Q`, `rms_Q`, `amp_Q` (with `lin_` before them
/// for the paper's linearised model); `None` for other names.
pub fn sweep_stat_meaning(name: &str) -> Option<String> {
    let (prefix, rest) = match name.strip_prefix("lin_") {
        Some(r) => ("linearised model (c_eq of Eq. 13): ", r),
        None => ("", name),
    };
    let (what, q) = rest.split_once('_')?;
    let what = match what {
        "mean" => "mean",
        "rms" => "r.m.s. of the alternating part",
        "amp" => "half peak-to-peak",
        _ => return None,
    };
    Some(format!("{prefix}{what} of {q} over one period"))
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

/// Streams a run of any [`Described`] model into `trajectory.csv` (`t`, every state by name,
/// every output by name, `mode`) and `events.csv` (`t`, `element`, `from`, `to`, the states
/// before the event by name, `bracket_s`), row by row (an [`Observer`]).
/// [`system_columns`] documents every column with its unit.
pub struct SystemCsv<'a, S: Described<N>, const N: usize> {
    sys: &'a S,
    trajectory: CsvStream,
    events: CsvStream,
    buf: Vec<f64>,
    /// Largest output time written so far \[s\].
    pub t_written: f64,
}

impl<'a, S: Described<N>, const N: usize> SystemCsv<'a, S, N> {
    /// Create both files (headers written).
    pub fn create(sys: &'a S, trajectory: &Path, events: &Path) -> Result<Self> {
        let states = sys.state_names();
        let mut th: Vec<String> = vec!["t".into()];
        th.extend(states.iter().cloned());
        th.extend(sys.output_names());
        th.push("mode".into());
        let mut eh: Vec<String> = ["t", "element", "from", "to"].map(String::from).to_vec();
        eh.extend(states.iter().cloned());
        eh.push("bracket_s".into());
        let th: Vec<&str> = th.iter().map(String::as_str).collect();
        let eh: Vec<&str> = eh.iter().map(String::as_str).collect();
        Ok(SystemCsv {
            sys,
            trajectory: CsvStream::create(trajectory, &th)?,
            events: CsvStream::create(events, &eh)?,
            buf: Vec::new(),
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

impl<S: Described<N>, const N: usize> Observer<S::Mode, N> for SystemCsv<'_, S, N> {
    fn sample(&mut self, t: f64, x: &State<N>, mode: S::Mode) -> Result<()> {
        let w = &mut self.trajectory;
        w.num(t);
        for &v in x.iter() {
            w.num(v);
        }
        self.buf.clear();
        self.sys.outputs(mode, t, x, &mut self.buf);
        for &v in &self.buf {
            w.num(v);
        }
        w.text(&self.sys.mode_name(mode));
        self.t_written = t;
        w.end_row()
    }

    fn event(&mut self, e: &Event<S::Mode, N>) -> Result<()> {
        let (what, from, to) = self.sys.event_names(&e.guards, e.mode_before, e.mode_after);
        let w = &mut self.events;
        w.num(e.t);
        w.text(&what);
        w.text(&from);
        w.text(&to);
        for &v in e.state_before.iter() {
            w.num(v);
        }
        w.num(e.bracket_width);
        w.end_row()
    }
}

/// Name of the file in every output folder that documents the columns of its CSV files.
pub const COLUMNS_FILE: &str = "columns.csv";

/// The rows of an output folder's `columns.csv`: every column of every CSV file the folder
/// holds, as `file`, `column`, `unit` (`-` for a count, a name or a ratio) and `meaning`, in
/// the order of each file's header. Headers carry names only; units live here.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct ColumnDocs {
    rows: Vec<[String; 4]>,
}

impl ColumnDocs {
    /// No rows yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Document `column` of `file`.
    pub fn add(&mut self, file: &str, column: &str, unit: &str, meaning: &str) -> &mut Self {
        self.rows
            .push([file, column, unit, meaning].map(str::to_string));
        self
    }

    /// Document several columns of `file`: `(column, unit, meaning)` each.
    pub fn file(&mut self, file: &str, columns: &[(&str, &str, &str)]) -> &mut Self {
        for (c, u, m) in columns {
            self.add(file, c, u, m);
        }
        self
    }

    /// Append every row of `other`.
    pub fn extend(&mut self, other: ColumnDocs) -> &mut Self {
        self.rows.extend(other.rows);
        self
    }

    /// The rows: `[file, column, unit, meaning]`.
    pub fn rows(&self) -> &[[String; 4]] {
        &self.rows
    }

    /// Write `dir/columns.csv` (synced).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let mut w = CsvStream::create(
            &dir.join(COLUMNS_FILE),
            &["file", "column", "unit", "meaning"],
        )?;
        for r in &self.rows {
            for f in r {
                w.text(f);
            }
            w.end_row()?;
        }
        w.finish()
    }
}

/// The columns of a [`SystemCsv`] run of `sys`: every column of `trajectory.csv` and
/// `events.csv` with its unit and meaning.
pub fn system_columns<S: Described<N>, const N: usize>(sys: &S) -> ColumnDocs {
    let mut d = ColumnDocs::new();
    let names = sys.state_names();
    let units = sys.state_units();
    let (tr, ev) = ("trajectory.csv", "events.csv");
    d.add(tr, "t", "s", "time");
    for (n, u) in names.iter().zip(&units) {
        d.add(tr, n, u, "state");
    }
    for (n, (u, m)) in sys.output_names().iter().zip(sys.output_docs()) {
        d.add(tr, n, &u, &m);
    }
    d.add(
        tr,
        "mode",
        "-",
        "every element's regime; at an event two rows share t: before and after",
    );
    d.add(ev, "t", "s", "time of the event");
    d.add(
        ev,
        "element",
        "-",
        "the element (guard) that switched; `+` joins simultaneous ones",
    );
    d.add(ev, "from", "-", "its regime before the event");
    d.add(ev, "to", "-", "its regime after the event");
    for (n, u) in names.iter().zip(&units) {
        d.add(ev, n, u, "state just before the event");
    }
    d.add(ev, "bracket_s", "s", "width of the final root bracket");
    d
}

/// The columns of the paper's car's `trajectory.csv` and `events.csv` ([`TRAJECTORY_HEADER`],
/// [`EVENTS_HEADER`]: the generic ones without `element`, since its one damper is what switches).
pub fn paper_columns(car: &QuarterCar) -> ColumnDocs {
    let mut d = system_columns(car);
    d.rows
        .retain(|r| !(r[0] == "events.csv" && r[1] == "element"));
    for r in &mut d.rows {
        let meaning = match (r[0].as_str(), r[1].as_str()) {
            (_, "mode") => "the damper's regime; at a switch two rows share t: before and after",
            ("events.csv", "from") => "the damper's regime before the switch",
            ("events.csv", "to") => "the damper's regime after the switch",
            _ => continue,
        };
        r[3] = meaning.into();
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
