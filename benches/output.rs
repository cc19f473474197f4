//! Output throughput: trajectory rows (9 fields, shortest round-trip floats) streamed to a file
//! through `jounce::io::CsvStream`, against the same rows formatted with `format!("{x:e}")` into
//! strings first (the writer before streaming). Throughput is reported in bytes per second.

use std::hint::black_box;
use std::io::Write;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use jounce::io::CsvStream;

/// A trajectory file's columns: time, four states, three outputs and the mode.
const TRAJECTORY_HEADER: [&str; 9] = ["t", "y1", "y2", "y3", "y4", "x0", "x1", "x2", "mode"];

const ROWS: usize = 100_000;

fn row(k: usize) -> [f64; 8] {
    let t = k as f64 * 1.234_567e-3;
    [
        t,
        (t * 3.1).sin() * 0.021,
        (t * 1.7).cos() * -0.76,
        (t * 0.9).sin() * 12.56,
        (t * 2.3).cos() * 1.6e-3,
        t.sin(),
        t.sin() + 0.02,
        t.cos() * 0.1,
    ]
}

fn streamed(path: &std::path::Path) -> u64 {
    let mut w = CsvStream::create(path, &TRAJECTORY_HEADER).unwrap();
    for k in 0..ROWS {
        for v in row(k) {
            w.num(v);
        }
        w.text(if k % 2 == 0 { "compression" } else { "rebound" });
        w.end_row().unwrap();
    }
    w.finish().unwrap();
    std::fs::metadata(path).unwrap().len()
}

fn formatted(path: &std::path::Path) -> u64 {
    let rows: Vec<Vec<String>> = (0..ROWS)
        .map(|k| {
            let mut r: Vec<String> = row(k).iter().map(|v| format!("{v:e}")).collect();
            r.push(if k % 2 == 0 { "compression" } else { "rebound" }.into());
            r
        })
        .collect();
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "{}", TRAJECTORY_HEADER.join(",")).unwrap();
    for r in &rows {
        writeln!(f, "{}", r.join(",")).unwrap();
    }
    f.flush().unwrap();
    std::fs::metadata(path).unwrap().len()
}

fn output(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("jounce-bench-output-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trajectory.csv");
    let bytes = streamed(&path);
    let mut g = c.benchmark_group("trajectory.csv, 100k rows");
    g.sample_size(20);
    g.throughput(Throughput::Bytes(bytes));
    g.bench_function("streamed (CsvStream, ryu)", |b| {
        b.iter(|| black_box(streamed(&path)))
    });
    let bytes_fmt = formatted(&path);
    g.throughput(Throughput::Bytes(bytes_fmt));
    g.bench_function("format! into strings, then written", |b| {
        b.iter(|| black_box(formatted(&path)))
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, output);
criterion_main!(benches);
