//! Batch parts of a sweep or a ride study: a [`Shard`] names part K of N disjoint parts of a
//! plan's points, a part is its table with a sealed [`Manifest`] (`shard.json`: the plan's
//! fingerprint, the rows it holds, the table's CRC-32), and [`merge`] joins parts, in any
//! order, into the very bytes of the unsharded table, refusing missing, repeated, foreign or
//! altered parts. Every read is bounded (line and manifest sizes).

use std::io::{BufRead, BufReader, Read, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::clip;
use crate::io::create;
use crate::{Error, Result};

/// The file a sweep (or each of its parts) writes.
pub const SWEEP_FILE: &str = "sweep.csv";
/// The file a ride study (or each of its parts) writes.
pub const STUDY_FILE: &str = "study.csv";
/// The manifest beside a part's `sweep.csv`.
pub const SHARD_FILE: &str = "shard.json";
/// Most parts a sweep is split into.
pub const MAX_SHARDS: usize = 100_000;
/// Longest line accepted in a part's `sweep.csv` \[bytes\].
const MAX_LINE: u64 = 1 << 20;
/// Largest manifest read \[bytes\].
const MAX_MANIFEST: u64 = 1 << 16;
/// What a manifest says it is.
pub const MANIFEST_FORMAT: &str = "jounce-sweep-shard";

/// Part `index` (1-based) of `count` disjoint parts of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which part, `1..=count`.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// Parse `K/N` (1 <= K <= N <= [`MAX_SHARDS`]).
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = |why: &'static str| Error::InvalidOption {
            name: "shard",
            value: clip(s),
            why,
        };
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| bad("expected K/N: part K (counted from 1) of N"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K must be a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N must be a whole number"))?;
        if n == 0 || n > MAX_SHARDS {
            return Err(bad("N must be at least 1 and at most 100000"));
        }
        if k == 0 || k > n {
            return Err(bad("K must lie in 1..=N (parts are counted from 1)"));
        }
        Ok(Shard { index: k, count: n })
    }

    /// The points of a plan of `len` points this part computes: contiguous, disjoint, together
    /// all of them, sizes differing by at most one.
    pub fn range(&self, len: usize) -> Range<usize> {
        let (k, n) = (self.index - 1, self.count);
        (k * len / n)..((k + 1) * len / n)
    }

    /// Check that every part gets at least one point of a plan of `len` points.
    pub fn check(&self, len: usize) -> Result<()> {
        if self.count > len {
            return Err(Error::InvalidOption {
                name: "shard",
                value: format!("{}/{}", self.index, self.count),
                why: "more parts than sweep points; use at most {points} parts",
            });
        }
        Ok(())
    }
}

/// What a part's `shard.json` says about it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always `jounce-sweep-shard`.
    pub format: String,
    /// The table of the part: `sweep.csv` (a sweep's) or `study.csv` (a ride study's).
    #[serde(default = "sweep_file")]
    pub file: String,
    /// The version of jounce that wrote the part.
    pub jounce: String,
    /// The plan's [`SweepPlan::fingerprint`](super::sweep::SweepPlan::fingerprint).
    pub plan: String,
    /// Which part.
    pub shard: Shard,
    /// Points of the whole sweep.
    pub points: usize,
    /// The part's first point (0-based).
    pub first: usize,
    /// Rows of the part's `sweep.csv`.
    pub rows: usize,
    /// CRC-32 of the part's `sweep.csv` (every byte, header included), 8 hex digits: `merge`
    /// refuses a part whose file no longer matches it (a value edited, rows swapped).
    pub crc32: String,
    /// Rows of the part that are unstable orbits ([`SweepPlan::unstable`](super::sweep::SweepPlan::unstable)).
    #[serde(default)]
    pub unstable: usize,
    /// Rows of the part without a periodic orbit ([`SweepPlan::not_converged`](super::sweep::SweepPlan::not_converged)).
    #[serde(default)]
    pub not_converged: usize,
}

fn sweep_file() -> String {
    SWEEP_FILE.into()
}

/// The tables a part may hold ([`Manifest::file`]).
const PART_FILES: [&str; 2] = [SWEEP_FILE, STUDY_FILE];

/// A new part's manifest `m`, completed with the checksum of the table `m.file` written
/// into `dir`, written as `dir/shard.json`.
pub fn seal(dir: &Path, mut m: Manifest) -> Result<Manifest> {
    let csv_path = dir.join(&m.file);
    let written = std::fs::read(&csv_path).map_err(io(&csv_path))?;
    m.crc32 = format!("{:08x}", crc32fast::hash(&written));
    let text = serde_json::to_string_pretty(&m).map_err(|e| Error::InvalidModel {
        field: "shard.json".into(),
        why: e.to_string(),
    })?;
    crate::io::write_text(&dir.join(SHARD_FILE), &(text + "\n"))?;
    Ok(m)
}

/// A fingerprint of a plan's JSON (FNV-1a, 64 bits, of the crate version and the JSON):
/// parts of one study carry the same one.
pub fn fingerprint(json: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in env!("CARGO_PKG_VERSION").bytes().chain(json.bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

pub(super) fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn shard_err(path: &Path, why: impl Into<String>) -> Error {
    Error::Shard {
        path: PathBuf::from(clip(&path.display().to_string())),
        why: why.into(),
    }
}

/// Read one line (at most [`MAX_LINE`] bytes) into `buf`; `false` at the end of the file.
fn read_line(r: &mut impl BufRead, buf: &mut Vec<u8>, path: &Path) -> Result<bool> {
    buf.clear();
    let n = r
        .by_ref()
        .take(MAX_LINE + 1)
        .read_until(b'\n', buf)
        .map_err(io(path))?;
    if n as u64 > MAX_LINE {
        return Err(shard_err(path, "a line is longer than 1 MiB"));
    }
    if n > 0 && buf.last() != Some(&b'\n') {
        return Err(shard_err(path, "the file ends inside a line (truncated?)"));
    }
    Ok(n > 0)
}

/// Open a file of a part, refusing anything but a regular file: opening a FIFO waits for a
/// writer (a merge would hang), and a device never ends.
fn open_regular(path: &Path) -> Result<std::fs::File> {
    crate::files::open_regular(path).map_err(|why| shard_err(path, why))
}

/// Read a part's manifest.
pub fn read_manifest(part: &Path) -> Result<Manifest> {
    let path = part.join(SHARD_FILE);
    if !path.exists() {
        return Err(shard_err(
            part,
            format!("no {SHARD_FILE}: not a part written by `jounce sweep|study --shard K/N`"),
        ));
    }
    // A regular file of bounded size in UTF-8, as every file the tool reads.
    let text = crate::files::read_text(&path, MAX_MANIFEST).map_err(|why| shard_err(&path, why))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| {
        shard_err(
            &path,
            format!("not a shard manifest: {}", clip(&e.to_string())),
        )
    })?;
    if m.format != MANIFEST_FORMAT {
        return Err(shard_err(&path, "not a jounce shard manifest"));
    }
    if !PART_FILES.contains(&m.file.as_str()) {
        return Err(shard_err(
            &path,
            "names a table other than sweep.csv or study.csv",
        ));
    }
    Ok(m)
}

/// Join parts written by [`sweep::write_part`](super::sweep::write_part) or [`grid::write_part`](super::grid::write_part)
/// (given in any order) into the folder `dir`: their table (`sweep.csv` or `study.csv`) with
/// the header once, then every part's rows in part order — the bytes the unsharded run
/// writes — and the parts' `columns.csv` (which must be one file). Every part must come from the same plan,
/// each exactly once, all of them, unaltered (row counts, header and checksum checked).
/// Streams: memory does not grow with the sweep.
pub fn merge(parts: &[PathBuf], dir: &Path) -> Result<Merged> {
    let Some(first) = parts.first() else {
        return Err(Error::InvalidOption {
            name: "PART",
            value: "(none)".into(),
            why: "name the part folders to merge",
        });
    };
    let mut manifests = Vec::with_capacity(parts.len());
    for p in parts {
        manifests.push((read_manifest(p)?, p));
    }
    check_parts(first, parts.len(), &manifests)?;
    let m0 = manifests[0].0.clone();
    manifests.sort_by_key(|(m, _)| m.shard.index);
    let out = &dir.join(&m0.file);
    let mut w = create(out)?;
    let mut header: Option<Vec<u8>> = None;
    let mut line = Vec::new();
    let mut total = 0usize;
    for (m, p) in &manifests {
        let rows = copy_part(&mut w, out, m, p, &mut header, &mut line)?;
        total += rows;
    }
    w.flush().map_err(io(out))?;
    w.get_ref().sync_all().map_err(io(out))?;
    merge_columns(dir, &manifests)?;
    Ok(Merged {
        file: m0.file.clone(),
        rows: total,
        unstable: manifests.iter().map(|(m, _)| m.unstable).sum(),
        not_converged: manifests.iter().map(|(m, _)| m.not_converged).sum(),
    })
}

/// The parts' manifests (each with its folder) make one whole: all parts of one study, each
/// once, written by this version, each holding the rows its part number says.
fn check_parts(first: &Path, parts_len: usize, manifests: &[(Manifest, &PathBuf)]) -> Result<()> {
    let m0 = manifests[0].0.clone();
    if m0.shard.count != parts_len {
        let mut have: Vec<usize> = manifests.iter().map(|(m, _)| m.shard.index).collect();
        have.sort_unstable();
        have.dedup();
        let missing: Vec<String> = (1..=m0.shard.count)
            .filter(|k| have.binary_search(k).is_err())
            .take(20)
            .map(|k| k.to_string())
            .collect();
        return Err(shard_err(
            first,
            format!(
                "the study has {} parts and {} were given{}",
                m0.shard.count,
                parts_len,
                if missing.is_empty() {
                    String::new()
                } else {
                    format!(" (missing: {})", missing.join(", "))
                }
            ),
        ));
    }
    let mut seen = vec![false; m0.shard.count];
    let ours = env!("CARGO_PKG_VERSION");
    for (m, p) in manifests {
        if m.jounce != ours {
            return Err(shard_err(
                p,
                format!(
                    "was written by jounce {}, and this is jounce {ours}: another version may compute other bytes; compute every part with one version",
                    m.jounce
                ),
            ));
        }
        if m.plan != m0.plan || m.jounce != m0.jounce || m.points != m0.points || m.file != m0.file
        {
            return Err(shard_err(
                p,
                format!(
                    "comes from another study (plan {} of jounce {}, {} points) than {} (plan {} of jounce {}, {} points)",
                    m.plan,
                    m.jounce,
                    m.points,
                    clip(&first.display().to_string()),
                    m0.plan,
                    m0.jounce,
                    m0.points
                ),
            ));
        }
        if m.shard.count != m0.shard.count || m.shard.index == 0 || m.shard.index > m.shard.count {
            return Err(shard_err(p, "its part number does not fit the study's"));
        }
        if std::mem::replace(&mut seen[m.shard.index - 1], true) {
            return Err(shard_err(
                p,
                format!("part {}/{} is given twice", m.shard.index, m.shard.count),
            ));
        }
        let range = m.shard.range(m.points);
        if m.first != range.start || m.rows != range.len() {
            return Err(shard_err(p, "its manifest does not match its part number"));
        }
    }
    Ok(())
}

/// Append part `m` (in folder `p`) to `w` (the merged file `out`): its header checked against
/// the first part's (`header`, set by the first), its rows counted and checksummed against
/// its manifest; the number of rows.
fn copy_part(
    w: &mut std::io::BufWriter<std::fs::File>,
    out: &Path,
    m: &Manifest,
    p: &Path,
    header: &mut Option<Vec<u8>>,
    line: &mut Vec<u8>,
) -> Result<usize> {
    let path = p.join(&m.file);
    let f = open_regular(&path)?;
    let mut r = BufReader::new(f);
    let mut crc = crc32fast::Hasher::new();
    if !read_line(&mut r, line, &path)? {
        return Err(shard_err(&path, "empty file"));
    }
    crc.update(line);
    match header {
        None => {
            w.write_all(line).map_err(io(out))?;
            *header = Some(line.clone());
        }
        Some(h) if h != line => {
            return Err(shard_err(&path, "its header differs from the first part's"));
        }
        Some(_) => {}
    }
    let mut rows = 0usize;
    while read_line(&mut r, line, &path)? {
        rows += 1;
        if rows > m.rows {
            break;
        }
        crc.update(line);
        w.write_all(line).map_err(io(out))?;
    }
    if rows != m.rows {
        return Err(shard_err(
            &path,
            format!(
                "holds {rows}{} rows where its manifest says {}",
                if rows > m.rows { "+" } else { "" },
                m.rows
            ),
        ));
    }
    if format!("{:08x}", crc.finalize()) != m.crc32 {
        return Err(shard_err(
            &path,
            "was altered after it was written: it no longer matches the checksum in its shard.json",
        ));
    }
    Ok(rows)
}

/// The merged folder's columns.csv: every part's is the same file (one plan, one version).
fn merge_columns(dir: &Path, manifests: &[(Manifest, &PathBuf)]) -> Result<()> {
    let mut docs: Option<Vec<u8>> = None;
    for (_, p) in manifests {
        let path = p.join(crate::io::COLUMNS_FILE);
        let mut bytes = Vec::new();
        open_regular(&path)?
            .take(MAX_LINE + 1)
            .read_to_end(&mut bytes)
            .map_err(io(&path))?;
        if bytes.len() as u64 > MAX_LINE {
            return Err(shard_err(
                &path,
                "larger than 1 MiB: not a jounce columns.csv",
            ));
        }
        match &docs {
            None => docs = Some(bytes),
            Some(d) if *d != bytes => {
                return Err(shard_err(
                    &path,
                    "differs from the first part's columns.csv",
                ));
            }
            Some(_) => {}
        }
    }
    let cols = dir.join(crate::io::COLUMNS_FILE);
    let mut c = create(&cols)?;
    c.write_all(docs.as_deref().unwrap_or_default())
        .and_then(|_| c.flush())
        .map_err(io(&cols))?;
    Ok(())
}

/// What [`merge`] joined.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Merged {
    /// The table written (`sweep.csv` or `study.csv`).
    pub file: String,
    /// Rows written.
    pub rows: usize,
    /// Of them, unstable orbits (the parts' manifests' sum).
    pub unstable: usize,
    /// Of them, points without a periodic orbit (the parts' manifests' sum).
    pub not_converged: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_point_once() {
        for len in [2usize, 3, 7, 100, 101] {
            for n in 1..=len.min(13) {
                let mut next = 0;
                for k in 1..=n {
                    let r = Shard { index: k, count: n }.range(len);
                    assert_eq!(r.start, next);
                    assert!(!r.is_empty());
                    next = r.end;
                }
                assert_eq!(next, len);
            }
        }
    }

    #[test]
    fn shard_flags_are_checked() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        for bad in ["0/4", "5/4", "1/0", "x/2", "2", "1/100001", "-1/3", ""] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("shard"), "{bad}: {e}");
        }
        assert!(Shard { index: 1, count: 5 }.check(4).is_err());
    }
}
