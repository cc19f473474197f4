//! Output files of any described model: trajectories and event logs streamed as CSV
//! ([`SystemCsv`], [`CsvStream`]), tables, and `columns.csv`, which documents every column of
//! a folder's files with its unit ([`ColumnDocs`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{SyncSender, sync_channel};
use std::thread::JoinHandle;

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
///
/// [`create`](Self::create) formats on the calling thread;
/// [`create_in_background`](Self::create_in_background) hands the fields to a writer thread
/// in blocks over a bounded channel (four blocks of 8,192 fields queued, one filling and one
/// being written: about 1.5 MB at most), so that a long run's formatting overlaps its computing. Both write the same bytes;
/// a write error of the thread is returned by the next block's [`end_row`](Self::end_row) or
/// by [`finish`](Self::finish), naming the file.
pub struct CsvStream {
    path: PathBuf,
    out: Out,
    rows: u64,
}

/// Where a [`CsvStream`]'s fields are formatted.
enum Out {
    Here(Lines),
    Thread(Worker),
}

impl std::fmt::Debug for CsvStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvStream")
            .field("path", &self.path)
            .field("rows", &self.rows)
            .field("background", &matches!(self.out, Out::Thread(_)))
            .finish()
    }
}

impl CsvStream {
    /// Create `path` and write the header; rows are formatted on the calling thread.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        Ok(CsvStream {
            path: path.to_path_buf(),
            out: Out::Here(Lines::open(path, header)?),
            rows: 0,
        })
    }

    /// Create `path` and write the header; rows are formatted and written by a writer
    /// thread of this stream (for long outputs: a ride's history, a trajectory).
    pub fn create_in_background(path: &Path, header: &[&str]) -> Result<Self> {
        Ok(CsvStream {
            path: path.to_path_buf(),
            out: Out::Thread(Worker::spawn(Lines::open(path, header)?)?),
            rows: 0,
        })
    }

    /// Append a number.
    #[inline]
    pub fn num(&mut self, x: f64) {
        match &mut self.out {
            Out::Here(l) => l.num(x),
            Out::Thread(w) => w.block.push(Cell::Num(x)),
        }
    }

    /// Append a text field, quoted as RFC 4180 asks when it holds a comma, a quote or a line
    /// break (quotes doubled), so that every CSV reader sees one field.
    pub fn text(&mut self, s: &str) {
        match &mut self.out {
            Out::Here(l) => l.text(s),
            Out::Thread(w) => w.block.push(Cell::Text(s.to_string())),
        }
    }

    /// Append an integer.
    pub fn int(&mut self, n: u64) {
        match &mut self.out {
            Out::Here(l) => l.int(n),
            Out::Thread(w) => w.block.push(Cell::Int(n)),
        }
    }

    /// End the row and write it (in the background: hand a full block over).
    pub fn end_row(&mut self) -> Result<()> {
        self.rows += 1;
        match &mut self.out {
            Out::Here(l) => l.end_row(),
            Out::Thread(w) => {
                w.block.push(Cell::End);
                if w.block.len() >= BLOCK_CELLS {
                    w.send(&self.path, false)
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Rows written (the header not counted).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flush and sync the file to disk (in the background: after the thread wrote every
    /// row, and with its error if it had one).
    pub fn finish(self) -> Result<()> {
        match self.out {
            Out::Here(l) => l.finish(),
            Out::Thread(mut w) => w.send(&self.path, true),
        }
    }
}

/// Cells per block a background [`CsvStream`] hands its writer thread.
const BLOCK_CELLS: usize = 8192;
/// Blocks queued for a background writer: the memory bound (with [`BLOCK_CELLS`] fields of
/// 32 bytes, 1 MB queued) behind which the run waits for the disk.
const BLOCKS_IN_FLIGHT: usize = 4;

/// One field of a row, or its end, on its way to a background writer.
enum Cell {
    Num(f64),
    Int(u64),
    Text(String),
    End,
}

/// The formatting half of a [`CsvStream`]: one reused line buffer into a buffered file.
struct Lines {
    path: PathBuf,
    w: BufWriter<File>,
    line: String,
    fmt: ryu::Buffer,
}

impl Lines {
    /// Create `path` and write the header row.
    fn open(path: &Path, header: &[&str]) -> Result<Self> {
        let mut l = Lines {
            path: path.to_path_buf(),
            w: create(path)?,
            line: String::with_capacity(256),
            fmt: ryu::Buffer::new(),
        };
        for h in header {
            l.text(h);
        }
        l.end_row()?;
        Ok(l)
    }

    fn sep(&mut self) {
        if !self.line.is_empty() {
            self.line.push(',');
        }
    }

    #[inline]
    fn num(&mut self, x: f64) {
        self.sep();
        let s = self.fmt.format(x);
        self.line.push_str(s);
    }

    fn text(&mut self, s: &str) {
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

    fn int(&mut self, n: u64) {
        self.sep();
        let _ = std::fmt::Write::write_fmt(&mut self.line, format_args!("{n}"));
    }

    fn end_row(&mut self) -> Result<()> {
        self.line.push('\n');
        let r = self.w.write_all(self.line.as_bytes());
        self.line.clear();
        r.map_err(|source| self.io(source))
    }

    fn io(&self, source: std::io::Error) -> Error {
        Error::Io {
            path: self.path.clone(),
            source,
        }
    }

    fn finish(mut self) -> Result<()> {
        self.w.flush().map_err(|e| self.io(e))?;
        self.w.get_ref().sync_all().map_err(|e| self.io(e))
    }
}

/// A writer thread formatting a [`CsvStream`]'s cells, fed in blocks over a bounded channel.
struct Worker {
    block: Vec<Cell>,
    tx: Option<SyncSender<Vec<Cell>>>,
    handle: Option<JoinHandle<Result<()>>>,
}

impl Worker {
    fn spawn(mut lines: Lines) -> Result<Self> {
        let (tx, rx) = sync_channel::<Vec<Cell>>(BLOCKS_IN_FLIGHT);
        let path = lines.path.clone();
        let handle = std::thread::Builder::new()
            .name("csv writer".into())
            .spawn(move || {
                for block in rx {
                    for cell in block {
                        match cell {
                            Cell::Num(x) => lines.num(x),
                            Cell::Int(n) => lines.int(n),
                            Cell::Text(s) => lines.text(&s),
                            Cell::End => lines.end_row()?,
                        }
                    }
                }
                lines.finish()
            })
            .map_err(|source| Error::Io { path, source })?;
        Ok(Worker {
            block: Vec::with_capacity(BLOCK_CELLS),
            tx: Some(tx),
            handle: Some(handle),
        })
    }

    /// Hand the block over (`last`: then close the channel and wait for the thread); on a
    /// closed channel, the thread's error.
    fn send(&mut self, path: &Path, last: bool) -> Result<()> {
        let block = std::mem::replace(
            &mut self.block,
            Vec::with_capacity(if last { 0 } else { BLOCK_CELLS }),
        );
        let delivered =
            block.is_empty() || self.tx.as_ref().is_some_and(|tx| tx.send(block).is_ok());
        if delivered && !last {
            return Ok(());
        }
        self.tx = None;
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => Err(e),
            Some(Ok(Ok(()))) if delivered => Ok(()),
            _ => Err(Error::Io {
                path: path.to_path_buf(),
                source: std::io::Error::other("the CSV writer thread stopped"),
            }),
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // a stream dropped unfinished (the run failed): close the channel and wait for the
        // thread, so that no writer outlives its stream
        self.tx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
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
            trajectory: CsvStream::create_in_background(trajectory, &th)?,
            events: CsvStream::create_in_background(events, &eh)?,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of every kind of field: numbers of every form, quoted and plain text, integers.
    fn write_rows(w: &mut CsvStream, rows: usize) -> Result<()> {
        for i in 0..rows {
            let x = i as f64;
            w.num(x);
            w.num(-x * 1e-300);
            w.num(1.0 / (x + 3.0));
            w.num(if i % 7 == 0 { f64::NAN } else { x * 1e20 });
            w.text(if i % 3 == 0 { "a,\"b\"" } else { "plain" });
            w.int(i as u64);
            w.end_row()?;
        }
        Ok(())
    }

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("jounce-io-{}-{name}.csv", std::process::id()))
    }

    #[test]
    fn a_background_stream_writes_the_same_bytes_as_one_formatted_here() {
        assert!(
            std::mem::size_of::<Cell>() <= 32,
            "the memory bound's field size"
        );
        // 5,000 rows of 7 fields: several blocks and a partial last one
        let header = ["x", "tiny", "inverse", "big", "label", "count"];
        let (here, there) = (temp("here"), temp("there"));
        let mut a = CsvStream::create(&here, &header).unwrap();
        let mut b = CsvStream::create_in_background(&there, &header).unwrap();
        write_rows(&mut a, 5000).unwrap();
        write_rows(&mut b, 5000).unwrap();
        assert_eq!((a.rows(), b.rows()), (5000, 5000));
        a.finish().unwrap();
        b.finish().unwrap();
        let (x, y) = (
            std::fs::read(&here).unwrap(),
            std::fs::read(&there).unwrap(),
        );
        let _ = (std::fs::remove_file(&here), std::fs::remove_file(&there));
        assert_eq!(x.len(), y.len());
        assert!(x == y, "the two files differ");
        let text = String::from_utf8(x).unwrap();
        assert_eq!(text.lines().count(), 5001);
        assert!(text.starts_with(
            "x,tiny,inverse,big,label,count\n0.0,-0.0,0.3333333333333333,NaN,\"a,\"\"b\"\"\",0\n"
        ));
    }

    #[test]
    fn a_full_disk_is_an_error_naming_the_file_in_either_stream() {
        let full = Path::new("/dev/full");
        if std::fs::OpenOptions::new().write(true).open(full).is_err() {
            return; // no such device here
        }
        for background in [false, true] {
            let mut w = if background {
                CsvStream::create_in_background(full, &["a", "b"])
            } else {
                CsvStream::create(full, &["a", "b"])
            }
            .unwrap();
            // 1 MB of rows: past the file buffer and the blocks in flight
            let r = write_rows(&mut w, 20_000).and_then(|()| w.finish());
            match r {
                Err(Error::Io { path, .. }) => assert_eq!(path, full, "background {background}"),
                other => panic!("background {background}: {other:?}"),
            }
        }
    }
}
