//! Output files of any described model: trajectories and event logs streamed as CSV
//! ([`SystemCsv`], [`CsvStream`]), tables, and `columns.csv`, which documents every column of
//! a folder's files with its unit ([`ColumnDocs`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::events::Observer;
use crate::model::{Labelled, State};
use crate::solution::Event;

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

/// Streams a run of any [`Labelled`] model into `trajectory.csv` (`t`, every state by name,
/// every output by name, `mode`) and `events.csv` (`t`, `element`, `from`, `to`, the states
/// before the event by name, `bracket_s`), row by row (an [`Observer`]).
/// [`system_columns`] documents every column with its unit.
pub struct SystemCsv<'a, S: Labelled<N>, const N: usize> {
    sys: &'a S,
    trajectory: CsvStream,
    events: CsvStream,
    buf: Vec<f64>,
    /// Largest output time written so far \[s\].
    pub t_written: f64,
}

impl<'a, S: Labelled<N>, const N: usize> SystemCsv<'a, S, N> {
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

impl<S: Labelled<N>, const N: usize> Observer<S::Mode, N> for SystemCsv<'_, S, N> {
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
pub fn system_columns<S: Labelled<N>, const N: usize>(sys: &S) -> ColumnDocs {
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
        "every element's regime; at an event two rows share t, before and after (unless the run leaves event rows out)",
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
