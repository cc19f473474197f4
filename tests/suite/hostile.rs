//! Hostile input through the binary, as a careless or malicious user would type it: every case
//! must end with a one-line message naming the flag or field, the documented exit status, no
//! panic, no hang, no half-written output, bounded memory.
//!
//! Exit statuses: 1 bad input or I/O failure (nothing written), 2 unparsable command line,
//! 3 the run ended early (the files hold the run up to then, every row complete).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_jounce"))
}

/// Run with a watchdog: a case that runs longer than `limit` is killed and fails the test.
fn run_limited(mut cmd: Command, limit: Duration) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} ran longer than {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn jounce(args: &[String]) -> Output {
    let mut c = bin();
    c.args(args);
    run_limited(c, Duration::from_secs(60))
}

fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "jounce-hostile-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

/// Nothing but the folder's own entries that were there before: no output folder, no
/// temporary folder left beside it.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn input_errors_name_the_flag_and_leave_nothing() {
    let dir = scratch("input");
    let w = |name: &str, body: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = "m1 = 36.0\nm2 = 240.0\nc1 = 50.0\nk1 = 160000.0\nk2 = 16000.0\nc2_compression = 515.0\nc2_rebound = 2750.0\n";
    let big = w("big.toml", &vec![b'#'; 2 << 20]);
    let long_line = w(
        "long.toml",
        format!("m1 = {}\n", "9".repeat(200_000)).as_bytes(),
    );
    let garbage_line = w(
        "garbage.toml",
        format!("{}\n", "x".repeat(100_000)).as_bytes(),
    );
    let binary = w("binary.toml", &[0xff, 0xfe, 0x00, 0x81, b'\n']);
    let inf_cfg = w(
        "inf.toml",
        good.replace("k1 = 160000.0", "k1 = inf").as_bytes(),
    );
    let huge_k = w(
        "hugek.toml",
        good.replace("k1 = 160000.0", "k1 = 1e309").as_bytes(),
    );
    // Every field finite and positive, but k1 / m1 overflows: once hung nalgebra's Schur
    // iteration inside the exact integrator.
    let tiny_m = w(
        "tinym.toml",
        good.replace("m1 = 36.0", "m1 = 5e-324").as_bytes(),
    );
    let dup = w("dup.toml", format!("{good}m1 = 40.0\n").as_bytes());
    let neg_c = w(
        "negc.toml",
        good.replace("c1 = 50.0", "c1 = -50.0").as_bytes(),
    );
    let empty = w("empty.toml", b"");
    let array = w(
        "array.toml",
        good.replace("m1 = 36.0", "m1 = [36.0]").as_bytes(),
    );
    let json_trunc = w("trunc.json", br#"{"m1": 36, "m2": "#);
    let fifo = dir.join("fifo.toml");
    let _ = Command::new("mkfifo").arg(&fifo).status();
    let fifo = fifo.to_str().unwrap().to_string();
    let a_file = w("a_file", b"not a folder");
    let dir_str = dir.to_str().unwrap().to_string();
    let out = dir.join("out");
    let o = out.to_str().unwrap().to_string();
    let sim = |extra: &[&str]| {
        let mut a = s(&["simulate", "--freq-hz", "2", "--t-end", "1", "--out", &o]);
        a.extend(s(extra));
        a
    };
    let simf = |f: &str, t: &str| s(&["simulate", "--freq-hz", f, "--t-end", t, "--out", &o]);
    let sweep = |extra: &[&str]| {
        let mut a = s(&["sweep", "--out", &o]);
        a.extend(s(extra));
        a
    };
    let huge = "1".repeat(100_000);
    let cases: Vec<(Vec<String>, u8, &str)> = vec![
        // Frequencies and times.
        (simf("1e308", "1"), 1, "--freq-hz"),
        (simf("-inf", "1"), 1, "--freq-hz"),
        (simf("inf", "1"), 1, "--freq-hz"),
        (simf("nan", "1"), 1, "--freq-hz"),
        (simf("0", "1"), 1, "--freq-hz"),
        (simf("-2", "1"), 1, "--freq-hz"),
        (simf("2", "1e308"), 1, "--t-end"),
        (simf("2", "0"), 1, "--t-end"),
        (simf("2", "-inf"), 1, "--t-end"),
        (simf("2", "nan"), 1, "--t-end"),
        (simf("2", "abc"), 2, "--t-end"),
        (simf(&huge, "1"), 1, "--freq-hz"),
        (simf(&format!("x{huge}"), "1"), 2, "--freq-hz"),
        // Output grid and budgets.
        (sim(&["--dt", "0"]), 1, "--dt"),
        (sim(&["--dt", "-1"]), 1, "--dt"),
        (sim(&["--dt", "nan"]), 1, "--dt"),
        (sim(&["--dt", "1e-300"]), 1, "--dt"),
        (sim(&["--dt", "5"]), 1, "--dt"),
        (sim(&["--max-rows", "0"]), 1, "--max-rows"),
        (sim(&["--max-steps", "0"]), 1, "--max-steps"),
        (sim(&["--max-steps", "-1"]), 2, "--max-steps"),
        (sim(&["--max-steps", "1e3"]), 2, "--max-steps"),
        // Tolerances.
        (sim(&["--method", "rk45", "--rtol", "1e308"]), 1, "--rtol"),
        (sim(&["--method", "rk45", "--rtol", "1"]), 1, "--rtol"),
        (sim(&["--method", "rk45", "--rtol", "0"]), 1, "--rtol"),
        (sim(&["--method", "rk45", "--rtol", "1e-20"]), 1, "--rtol"),
        (sim(&["--method", "rk45", "--rtol", "nan"]), 1, "--rtol"),
        (sim(&["--method", "rk45", "--rtol", "-inf"]), 1, "--rtol"),
        (sim(&["--method", "rk45", "--atol", "-1"]), 1, "--atol"),
        (sim(&["--method", "rk45", "--atol", "inf"]), 1, "--atol"),
        (sim(&["--method", "rk45", "--atol", "nan"]), 1, "--atol"),
        (sim(&["--method", "euler"]), 2, "method"),
        // Sweeps.
        (
            sweep(&[
                "--f-min",
                "1",
                "--f-max",
                "5",
                "--points",
                "18446744073709551615",
            ]),
            1,
            "--points",
        ),
        (
            sweep(&["--f-min", "1", "--f-max", "5", "--points", "1000000000"]),
            1,
            "--points",
        ),
        (
            sweep(&["--f-min", "1", "--f-max", "5", "--points", "1"]),
            1,
            "--points",
        ),
        (
            sweep(&["--f-min", "1", "--f-max", "5", "--points", "-1"]),
            2,
            "--points",
        ),
        (sweep(&["--f-min", "1", "--f-max", "1e308"]), 1, "--f-max"),
        (sweep(&["--f-min", "0", "--f-max", "5"]), 1, "--f-min"),
        (sweep(&["--f-min", "nan", "--f-max", "5"]), 1, "--f-min"),
        (sweep(&["--f-min", "1", "--f-max", "-inf"]), 1, "--f-max"),
        (sweep(&["--f-min", "5", "--f-max", "1"]), 1, "--f-max"),
        (
            s(&["reproduce", "--points", "0", "--out", &o]),
            1,
            "--points",
        ),
        (
            s(&["reproduce", "--f-max", "1e308", "--out", &o]),
            1,
            "--f-max",
        ),
        // Comparison.
        (
            s(&["compare", "--repeats", "18446744073709551615", "--out", &o]),
            1,
            "--repeats",
        ),
        (
            s(&["compare", "--repeats", "0", "--out", &o]),
            1,
            "--repeats",
        ),
        (
            s(&["compare", "--freq-hz", "1e308", "--out", &o]),
            1,
            "--freq-hz",
        ),
        (
            s(&["compare", "--t-end", "1e308", "--out", &o]),
            1,
            "--t-end",
        ),
        // Parameter files.
        (sim(&["--config", "/dev/zero"]), 1, "not a regular file"),
        (sim(&["--config", &fifo]), 1, "not a regular file"),
        (sim(&["--config", &dir_str]), 1, "not a regular file"),
        (sim(&["--config", &big]), 1, "1 MiB"),
        (sim(&["--config", &long_line]), 1, "m1"),
        (sim(&["--config", &garbage_line]), 1, "line 1"),
        (sim(&["--config", &binary]), 1, "UTF-8"),
        (sim(&["--config", &inf_cfg]), 1, "k1"),
        (sim(&["--config", &huge_k]), 1, "k1"),
        (sim(&["--config", &tiny_m]), 1, "k1 / m1"),
        (sim(&["--config", &dup]), 1, "m1"),
        (sim(&["--config", &neg_c]), 1, "c1"),
        (sim(&["--config", &empty]), 1, "m1"),
        (sim(&["--config", &array]), 1, "m1"),
        (sim(&["--config", &json_trunc]), 1, "trunc.json"),
        (
            sim(&["--config", "/nonexistent/params.toml"]),
            1,
            "params.toml",
        ),
        (
            s(&["roots", "--config", "/dev/zero"]),
            1,
            "not a regular file",
        ),
        (s(&["roots", "--preset", "nosuch"]), 1, "--preset"),
        (s(&["preset", "nosuch"]), 1, "preset"),
        // Output folders and the command line itself.
        (
            s(&[
                "simulate",
                "--freq-hz",
                "2",
                "--t-end",
                "1",
                "--out",
                &a_file,
            ]),
            1,
            "--out",
        ),
        (
            s(&["simulate", "--freq-hz", "2", "--t-end", "1", "--out", ""]),
            2,
            "--out",
        ),
        (
            s(&["simulate", "--freq-hz", "2", "--t-end", "1"]),
            2,
            "--out",
        ),
        (s(&["nosuchcommand"]), 2, "nosuchcommand"),
    ];
    assert!(cases.len() >= 50, "{} cases", cases.len());
    assert_refused(&dir, &cases, 600);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Run every case `(arguments, exit status, text the message must hold)`: each must end with
/// that status and a one-line message holding the text, shorter than `max_len` bytes (no more
/// than about 200 characters of any input echoed), never a panic or a mode's internal name,
/// and must leave `dir` as it was.
fn assert_refused(dir: &Path, cases: &[(Vec<String>, u8, &str)], max_len: usize) {
    let before = entries(dir);
    for (args, code, needle) in cases {
        let o = jounce(args);
        let err = String::from_utf8_lossy(&o.stderr);
        let shown: Vec<String> = args.iter().map(|a| io_clip(a)).collect();
        assert_eq!(o.status.code(), Some(*code as i32), "{shown:?}: {err}");
        assert!(!err.contains("panicked"), "{shown:?} panicked: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{shown:?}: {err}");
        assert!(
            err.contains(needle),
            "{shown:?}: expected '{needle}' in: {err}"
        );
        assert!(!err.contains("VehicleMode"), "{shown:?}: {err}");
        assert!(
            err.len() < max_len,
            "{shown:?}: {} characters of message",
            err.len()
        );
        assert_eq!(entries(dir), before, "{shown:?} left files behind");
    }
}

/// The model file `jounce preset NAME` prints.
fn preset_file(name: &str) -> String {
    let o = bin().args(["preset", name]).output().unwrap();
    assert!(o.status.success(), "preset {name}");
    String::from_utf8(o.stdout).unwrap()
}

/// `simulate --preset paper --freq-hz FREQ --t-end T_END --out OUT`.
fn paper_sim(freq: &str, t_end: &str, out: &str) -> Vec<String> {
    s(&[
        "simulate",
        "--preset",
        "paper",
        "--freq-hz",
        freq,
        "--t-end",
        t_end,
        "--out",
        out,
    ])
}

fn io_clip(a: &str) -> String {
    jounce::error::clip(a)
}

/// Lines of a CSV file, each with the header's number of fields, numbers parsing as f64
/// except in the columns named `text`.
fn check_csv(path: &Path, text: &[&str]) -> usize {
    let body = std::fs::read_to_string(path).unwrap();
    let mut lines = body.lines();
    let header = lines.next().expect("header");
    let n = header.split(',').count();
    let text_cols: Vec<usize> = header
        .split(',')
        .enumerate()
        .filter(|(_, h)| text.contains(h))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(text_cols.len(), text.len(), "{}: {header}", path.display());
    let mut rows = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), n, "{}: {line}", path.display());
        for (i, v) in f.iter().enumerate() {
            if !text_cols.contains(&i) {
                assert!(v.parse::<f64>().is_ok(), "{}: {line}", path.display());
            }
        }
        rows += 1;
    }
    assert!(body.ends_with('\n'));
    rows
}

#[test]
fn an_early_stop_keeps_complete_files_and_exits_3() {
    let dir = scratch("early");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    // A step budget too small for the run.
    let r = jounce(&s(&[
        "simulate",
        "--freq-hz",
        "2",
        "--t-end",
        "10",
        "--method",
        "rk45",
        "--max-steps",
        "500",
        "--out",
        o,
    ]));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(3), "{err}");
    assert!(
        err.contains("--max-steps") && err.contains("complete"),
        "{err}"
    );
    let rows = check_csv(&out.join("trajectory.csv"), &["mode"]);
    assert!(rows > 10, "{rows}");
    check_csv(&out.join("events.csv"), &["element", "from", "to"]);
    // The row cap reached mid-run (the grid fits, the events do not).
    let out2 = dir.join("out2");
    let r = jounce(&s(&[
        "simulate",
        "--freq-hz",
        "2",
        "--t-end",
        "100",
        "--dt",
        "10",
        "--max-rows",
        "50",
        "--out",
        out2.to_str().unwrap(),
    ]));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(3), "{err}");
    assert!(err.contains("--max-rows"), "{err}");
    let total = check_csv(&out2.join("trajectory.csv"), &["mode"])
        + check_csv(&out2.join("events.csv"), &["element", "from", "to"]);
    assert_eq!(total, 50);
    // The exact integrator knows at once that its budget cannot reach t_end (10 s needs at
    // least 10 s / its longest certified step, 0.288 s here: 35 steps).
    let out3 = dir.join("out3");
    let r = jounce(&s(&[
        "simulate",
        "--freq-hz",
        "2",
        "--t-end",
        "10",
        "--max-steps",
        "20",
        "--out",
        out3.to_str().unwrap(),
    ]));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(3), "{err}");
    assert!(
        err.contains("--max-steps") && err.contains("headers only"),
        "{err}"
    );
    assert_eq!(check_csv(&out3.join("trajectory.csv"), &["mode"]), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn existing_output_is_refused_unless_forced() {
    let dir = scratch("force");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    let o = out.to_str().unwrap();
    let args = s(&["simulate", "--freq-hz", "2", "--t-end", "1", "--out", o]);
    let r = jounce(&args);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "mine"
    );
    let mut forced = args.clone();
    forced.push("--force".into());
    let r = jounce(&forced);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(!out.join("keep.txt").exists());
    check_csv(&out.join("trajectory.csv"), &["mode"]);
    assert_eq!(entries(&dir), vec!["out".to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_write_leaves_nothing_behind() {
    // A file-size limit of 64 KiB (with SIGXFSZ ignored, writes past it fail with EFBIG) stands
    // in for a full disk.
    let dir = scratch("full");
    let out = dir.join("out");
    let script = format!(
        "ulimit -f 64; trap '' XFSZ; exec '{}' simulate --freq-hz 2 --t-end 100 --dt 0.001 --out '{}'",
        env!("CARGO_BIN_EXE_jounce"),
        out.display()
    );
    let mut c = Command::new("sh");
    c.args(["-c", &script]);
    let r = run_limited(c, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write"), "{err}");
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Peak resident memory of a child process, read from /proc while it runs \[kB\].
fn peak_rss_kb(args: &[&str]) -> u64 {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status)
            && let Some(l) = text.lines().find(|l| l.starts_with("VmHWM:"))
        {
            let kb: u64 = l.split_whitespace().nth(1).unwrap().parse().unwrap();
            peak = peak.max(kb);
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    peak
}

#[test]
fn memory_does_not_grow_with_t_end() {
    let dir = scratch("mem");
    let mut peaks = Vec::new();
    for t_end in ["2e3", "2e4"] {
        let out = dir.join(t_end);
        peaks.push(peak_rss_kb(&[
            "simulate",
            "--preset",
            "paper",
            "--freq-hz",
            "2",
            "--t-end",
            t_end,
            "--dt",
            "1000",
            "--out",
            out.to_str().unwrap(),
        ]));
        assert!(out.join("events.csv").exists());
    }
    println!("peak RSS: {peaks:?} kB");
    // Well under 64 MB, and flat: ten times the run length adds less than 4 MB.
    assert!(peaks.iter().all(|&p| p < 64 * 1024), "{peaks:?}");
    assert!(peaks[1] < peaks[0] + 4 * 1024, "{peaks:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A device or a FIFO where a road profile or a sweep part's file should be: refused at once,
/// naming the flag or the file, instead of reading /dev/zero until memory runs out or waiting
/// for ever on a FIFO's writer (and nothing is left behind).
#[test]
fn devices_and_fifos_are_refused_not_read() {
    let dir = scratch("fifo");
    let fifo = dir.join("road.fifo");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let mut roads = vec!["/dev/zero".to_string()];
    if made {
        roads.push(fifo.display().to_string());
    }
    for road in &roads {
        let out = dir.join("ride");
        let o = jounce(&s(&[
            "ride",
            "--preset",
            "quarter-car-stops",
            "--road",
            &format!("profile:{road}"),
            "--speed",
            "10",
            "--length",
            "20",
            "--out",
            &out.display().to_string(),
        ]));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{road}: {err}");
        assert!(
            err.contains("--road") && err.contains("not a regular file"),
            "{road}: {err}"
        );
        assert!(!out.exists(), "{road}: output left behind");
    }
    if made {
        // a sweep part whose sweep.csv, then whose shard.json, is a FIFO
        for victim in ["sweep.csv", "shard.json"] {
            let parts: Vec<PathBuf> = (1..=2)
                .map(|k| dir.join(format!("{victim}-p{k}")))
                .collect();
            for (k, p) in parts.iter().enumerate() {
                let o = jounce(&s(&[
                    "sweep",
                    "--preset",
                    "paper",
                    "--f-min",
                    "1",
                    "--f-max",
                    "3",
                    "--points",
                    "4",
                    "--shard",
                    &format!("{}/2", k + 1),
                    "--out",
                    &p.display().to_string(),
                ]));
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            }
            let f = parts[1].join(victim);
            std::fs::remove_file(&f).unwrap();
            assert!(Command::new("mkfifo").arg(&f).status().unwrap().success());
            let merged = dir.join(format!("{victim}-merged"));
            let mut args = vec![
                "merge".to_string(),
                "--out".into(),
                merged.display().to_string(),
            ];
            args.extend(parts.iter().map(|p| p.display().to_string()));
            let o = jounce(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(1), "{victim}: {err}");
            assert!(
                err.contains(victim) && err.contains("not a regular file"),
                "{err}"
            );
            assert_eq!(
                entries(&dir)
                    .iter()
                    .filter(|e| e.contains(".partial"))
                    .count(),
                0
            );
            assert!(!merged.exists());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Standard output that goes away or fills: a closed pipe ends the command quietly with
/// status 0, as the standard tools do; a full device is an error naming standard output
/// (status 1, the output folder already complete), never a panic.
#[test]
fn standard_output_errors_are_not_panics() {
    for args in [
        s(&["weighting", "--filter", "wk"]),
        s(&["roots", "--preset", "half-car"]),
        s(&["preset", "half-car"]),
    ] {
        let mut c = bin();
        c.args(&args).stdout(Stdio::piped()).stderr(Stdio::piped());
        let mut child = c.spawn().unwrap();
        drop(child.stdout.take()); // the reader goes away at once
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let dir = scratch("full");
        let out = dir.join("sim");
        let mut c = bin();
        c.args(paper_sim("2", "1", &out.display().to_string()))
            .stdout(full)
            .stderr(Stdio::piped());
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains("standard output") && !err.contains("panicked"),
            "{err}"
        );
        assert!(out.join("trajectory.csv").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Two runs started together onto one new `--out`: the one that finishes second is refused
/// (before, both exited 0 and the second silently replaced the first's output), and the
/// folder holds the winner's files; `--force` replaces through an aside folder of its own (a
/// user's `.NAME.old` is left alone).
#[test]
fn a_second_run_onto_the_same_folder_does_not_replace_the_first() {
    let dir = scratch("race");
    let out = dir.join("o");
    let sim = |freq: &str, t_end: &str, extra: &[&str]| {
        let mut c = bin();
        c.args(paper_sim(freq, t_end, &out.display().to_string()))
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        c
    };
    let (a, b) = (
        sim("2", "300", &[]).spawn().unwrap(),
        sim("3", "300", &[]).spawn().unwrap(),
    );
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let codes = (a.status.code(), b.status.code());
    assert!(
        codes == (Some(0), Some(1)) || codes == (Some(1), Some(0)),
        "{codes:?}: {} / {}",
        String::from_utf8_lossy(&a.stderr),
        String::from_utf8_lossy(&b.stderr)
    );
    let winner = if codes.0 == Some(0) { &a } else { &b };
    let summary = String::from_utf8_lossy(&winner.stdout);
    let held = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last = held.lines().last().unwrap().to_string();
    let freq = if codes.0 == Some(0) { "2.0" } else { "3.0" };
    assert!(
        summary.contains(&format!("\"freq_hz\":{freq}")),
        "{summary}"
    );
    std::fs::create_dir(dir.join(".o.old")).unwrap();
    let o = run_limited(sim("5", "1", &["--force"]), Duration::from_secs(60));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let now = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert_ne!(now.lines().last().unwrap(), last);
    assert_eq!(entries(&dir), vec![".o.old".to_string(), "o".to_string()]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Requests that would run and print numbers meaning nothing are refused, naming the flag:
/// a profile whose unit is unknown or that has no header, a shape beyond the ride's end, a
/// profile shorter than the ride, a second seed with nothing to apply to, an unstable orbit
/// under `--require-stable`.
#[test]
fn meaningless_requests_are_refused_naming_the_flag() {
    let dir = scratch("meaningless");
    let w = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let rows = "0,0\n5,0\n5.5,0.03\n6,0\n40,0\n";
    let headerless = w("headerless.csv", rows);
    let cm = w("cm.csv", &format!("distance_cm,height_cm\n{rows}"));
    let plain = w("plain.csv", &format!("distance,height\n{rows}"));
    let short = w("short.csv", "distance_m,height_m\n0,0\n1,0.01\n2,0\n");
    let backwards = w("back.csv", "distance_m,height_m\n0,0\n5,0\n4,0.01\n40,0\n");
    let one_row = w("one.csv", "distance_m,height_m\n50,0\n");
    // A body held by a damper only (no gravity, so it rests anywhere): every orbit has a
    // Floquet multiplier of exactly 1.
    let free = w(
        "free.toml",
        "name = \"free\"\ngravity = 0.0\n[[bodies]]\nname = \"body\"\nmass = 400.0\n[[bodies]]\nname = \"wheel\"\nmass = 45.0\n[[tracks]]\nname = \"road\"\n[[elements]]\nname = \"damper\"\ntype = \"damper\"\ntop = \"body\"\nbottom = \"wheel\"\nslopes = [1500.0]\nbreakpoints = []\n[[elements]]\nname = \"tyre\"\ntype = \"tyre\"\ntop = \"wheel\"\nroad = \"road\"\nstiffness = 190000.0\nlift_off = false\n",
    );
    let out = dir.join("out").to_str().unwrap().to_string();
    let ride = |road: &str, extra: &[&str]| -> Vec<String> {
        let mut v = s(&[
            "ride",
            "--preset",
            "quarter-car-stops",
            "--road",
            road,
            "--speed",
            "10",
            "--length",
            "30",
            "--out",
            &out,
        ]);
        v.extend(s(extra));
        v
    };
    let steady_free = |extra: &[&str]| -> Vec<String> {
        let mut v = s(&[
            "steady",
            "--model",
            &free,
            "--freq-hz",
            "2",
            "--amplitude",
            "0.01",
            "--out",
            &out,
        ]);
        v.extend(s(extra));
        v
    };
    let cases: Vec<(Vec<String>, &str, &str)> = vec![
        (
            ride(&format!("profile:{headerless}"), &[]),
            "--road",
            "header",
        ),
        (ride(&format!("profile:{cm}"), &[]), "--road", "_mm"),
        (ride(&format!("profile:{plain}"), &[]), "--road", "unit"),
        (
            ride(&format!("profile:{short}"), &[]),
            "--road",
            "ends before",
        ),
        (ride("bump:0.05:0.5:30", &[]), "--road", "never met"),
        (ride("pothole:0.05:0.5:45", &[]), "--road", "never met"),
        (ride("step:0.02:31", &[]), "--road", "never met"),
        (ride("step:0.02:30.5", &[]), "--road", "never met"),
        (ride("bump:0.05:-1", &[]), "--road", "LENGTH"),
        (ride("ramp:2000:1", &[]), "--road", "HEIGHT"),
        (
            ride(&format!("profile:{backwards}"), &[]),
            "--road",
            "row 4",
        ),
        (
            ride(&format!("profile:{one_row}"), &[]),
            "--road",
            "at least 2 rows",
        ),
        (
            ride("iso8608:C", &["--right-seed", "7"]),
            "--right-seed",
            "right",
        ),
        (
            s(&[
                "sweep",
                "--preset",
                "quarter-car-stops",
                "--param",
                "speed",
                "--from",
                "10",
                "--to",
                "30",
                "--points",
                "3",
                "--freq-hz",
                "2",
                "--amplitude",
                "0.02",
                "--out",
                &out,
            ]),
            "--param",
            "every row would be the same",
        ),
        (
            s(&[
                "ride",
                "--preset",
                "half-car",
                "--road",
                "bump:0.05:0.5",
                "--speed",
                "10",
                "--length",
                "30",
                "--right-seed",
                "7",
                "--out",
                &out,
            ]),
            "--right-seed",
            "iso8608",
        ),
        (
            steady_free(&["--require-stable"]),
            "--require-stable",
            "not stable",
        ),
    ];
    let before = entries(&dir);
    for (args, flag, needle) in &cases {
        let o = jounce(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(flag) && err.contains(needle),
            "{args:?}: {err}"
        );
        assert_eq!(entries(&dir), before, "{args:?} left files behind");
    }
    // Without --require-stable the free body's orbit is written, with a warning, and flagged.
    let o = jounce(&steady_free(&[]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning: the periodic orbit is not stable"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("\"stable\":false"));
    let _ = std::fs::remove_dir_all(&out);
    let o = jounce(&s(&[
        "sweep",
        "--model",
        &free,
        "--f-min",
        "1",
        "--f-max",
        "3",
        "--points",
        "3",
        "--amplitude",
        "0.01",
        "--out",
        &out,
    ]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("3 of 3 points are unstable"), "{err}");
    let csv = std::fs::read_to_string(Path::new(&out).join("sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == "stable").unwrap();
    for line in csv.lines().skip(1) {
        assert_eq!(line.split(',').nth(k), Some("0"), "{line}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A profile in millimetres (its header says so) is the same road as in metres.
#[test]
fn a_profile_in_millimetres_is_read_as_millimetres() {
    let dir = scratch("mm");
    let m = dir.join("m.csv");
    let mm = dir.join("mm.csv");
    std::fs::write(&m, "distance_m,height_m\n0,0\n5,0\n5.5,0.03\n6,0\n40,0\n").unwrap();
    std::fs::write(&mm, "x [m],z [mm]\n0,0\n5,0\n5.5,30\n6,0\n40,0\n").unwrap();
    let metrics = |p: &Path, name: &str| -> serde_json::Value {
        let out = dir.join(name);
        let o = jounce(&s(&[
            "ride",
            "--preset",
            "quarter-car-stops",
            "--road",
            &format!("profile:{}", p.display()),
            "--speed",
            "10",
            "--length",
            "30",
            "--out",
            out.to_str().unwrap(),
        ]));
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["metrics"].clone()
    };
    let (a, b) = (metrics(&m, "a"), metrics(&mm, "b"));
    let peak = a["spring.travel.peak"].as_f64().unwrap();
    assert!(peak > 1e-3, "the bump moves the car: {peak}");
    for (k, v) in a.as_object().unwrap() {
        let (x, y) = (v.as_f64().unwrap(), b[k].as_f64().unwrap());
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(1e-12),
            "{k}: {x} vs {y}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// SIGINT, SIGTERM or SIGHUP in the middle of a run: the run's temporary folder is removed,
/// nothing appears at `--out`, and the status is 130.
#[test]
fn a_signal_mid_run_leaves_nothing_behind() {
    for signal in ["INT", "TERM", "HUP"] {
        let dir = scratch(&format!("signal-{signal}"));
        let out = dir.join("run");
        let mut child = bin()
            .args(paper_sim("2", "1e5", out.to_str().unwrap()))
            .args(["--dt", "1e-2"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the run writes into its temporary folder (and some rows are in it).
        let start = Instant::now();
        let partial = loop {
            let found = std::fs::read_dir(&dir).unwrap().find_map(|e| {
                let p = e.unwrap().path();
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                name.starts_with(".run.partial-").then_some(p)
            });
            if let Some(p) = found
                && std::fs::metadata(p.join("trajectory.csv")).is_ok_and(|m| m.len() > 1 << 16)
            {
                break p;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "the run never started"
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        let kill = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let t0 = Instant::now();
        let o = loop {
            if child.try_wait().unwrap().is_some() {
                break child.wait_with_output().unwrap();
            }
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "SIG{signal}: still running"
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {err}");
        assert!(err.contains("interrupted"), "SIG{signal}: {err}");
        assert!(!partial.exists(), "SIG{signal}: {} left", partial.display());
        assert!(entries(&dir).is_empty(), "SIG{signal}: {:?}", entries(&dir));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The longest legal `--out` name (255 bytes) works, and `--force` onto it too: the temporary
/// and set-aside names stay within the file-name limit.
#[test]
fn a_255_byte_output_name_is_taken() {
    let dir = scratch("longname");
    for name in ["x".repeat(255), format!("{}é", "y".repeat(253))] {
        assert_eq!(name.len(), 255);
        let out = dir.join(&name);
        let args = |force: bool| {
            let mut v = s(&["simulate", "--freq-hz", "2", "--t-end", "0.5", "--out"]);
            v.push(out.to_str().unwrap().to_string());
            if force {
                v.push("--force".into());
            }
            v
        };
        for force in [false, true] {
            let o = jounce(&args(force));
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(0), "force {force}: {err}");
            assert!(out.join("trajectory.csv").is_file());
        }
        // Only the output folders are left.
        assert!(
            entries(&dir).iter().all(|e| !e.starts_with('.')),
            "{:?}",
            entries(&dir)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Model files and values that are wrong: every one refused when the model is loaded, on one
/// line naming the field (and, in TOML, the line), quoting at most about 200 characters of what
/// was typed, never a parser's multi-line picture, never a failure mid-run naming a mode.
#[test]
fn model_file_errors_are_one_line_and_name_the_field() {
    let dir = scratch("model");
    let good = preset_file("quarter-car-stops");
    let w = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // `edit` replaces text that must be in the preset (a changed preset fails loudly here).
    let edit = |name: &str, from: &str, to: &str| {
        assert!(good.contains(from), "the preset has no `{from}`");
        w(name, &good.replacen(from, to, 1))
    };
    let long_name = format!("name = \"{}\"", "s".repeat(500_000));
    let long_type = format!("type = \"{}\"", "d".repeat(5000));
    let slopes = "slopes = [600.0, 1800.0, 4500.0, 1500.0]";
    let breaks = "breakpoints = [-0.1, 0.0, 0.15]";
    let seat = |name: &str, extra: &str, mass: &str| {
        format!(
            "[[elements]]\nname = \"{name}\"\ntype = \"seat\"\n{extra}mass = {mass}\nstiffness = 60000.0\n\n[[elements]]\nname = \"spring\""
        )
    };
    let seat_mass = seat("seat", "bottom = \"body\"\n", "-80.0");
    let seat_name = seat("wheel", "bottom = \"body\"\n", "80.0");
    let seat_top = seat("seat", "top = \"body\"\n", "80.0");
    let law = "slopes = [600.0, 1800.0, 4500.0, 1500.0]\nbreakpoints = [-0.1, 0.0, 0.15]";
    // (file, text of the preset, what replaces it, what the message must name)
    let edits: Vec<(&str, &str, &str, &str)> = vec![
        (
            "longname.toml",
            "name = \"spring\"",
            &long_name,
            "elements[0].name",
        ),
        (
            "longtype.toml",
            "type = \"damper\"",
            &long_type,
            "`tyre`, `anti-roll-bar`",
        ),
        ("badfloat.toml", "mass = 45.0", "mass = 45.0.0", "line 18"),
        (
            "unknown.toml",
            "mass = 45.0",
            "mass = 45.0\nmas = 3",
            "unknown field `mas`",
        ),
        (
            "tinywheel.toml",
            "mass = 45.0",
            "mass = 5e-324",
            "`bodies[1].mass` (line 18)",
        ),
        (
            "smallwheel.toml",
            "mass = 45.0",
            "mass = 1e-300",
            "bodies[1].mass",
        ),
        (
            "nanmass.toml",
            "mass = 45.0",
            "mass = nan",
            "bodies[1].mass",
        ),
        (
            "textmass.toml",
            "mass = 45.0",
            "mass = \"heavy\"",
            "line 18",
        ),
        ("nomass.toml", "mass = 45.0\n", "", "mass"),
        (
            "hugespring.toml",
            "stiffness = 22000.0",
            "stiffness = 1e300",
            "times stiffer",
        ),
        (
            "hugedamper.toml",
            slopes,
            "slopes = [1e300, 1800.0, 4500.0, 1500.0]",
            "`elements[1].slopes` (line 35)",
        ),
        (
            "negslope.toml",
            slopes,
            "slopes = [-600.0, 1800.0, 4500.0, 1500.0]",
            "elements[1]",
        ),
        (
            "badbreaks.toml",
            breaks,
            "breakpoints = [0.1, 0.0, 0.15]",
            "elements[1].breakpoints",
        ),
        (
            "shortbreaks.toml",
            breaks,
            "breakpoints = [-0.1, 0.0]",
            "elements[1]",
        ),
        // A damper's table in place of its slopes and breakpoints (line 35).
        (
            "tableempty.toml",
            law,
            "table = []",
            "`elements[1].table` (line 35): 0 rows",
        ),
        (
            "tableone.toml",
            law,
            "table = [[0.0, 0.0]]",
            "`elements[1].table` (line 35): 1 rows",
        ),
        (
            "tablerow.toml",
            law,
            "table = [[0.0, 0.0], [0.1]]",
            "line 35",
        ),
        (
            "tableorder.toml",
            law,
            "table = [[-0.1, -60.0], [0.2, 300.0], [0.0, 0.0]]",
            "`elements[1].table[2]` (line 35): velocity 0 m/s after 0.2 m/s",
        ),
        (
            "tabletwice.toml",
            law,
            "table = [[-0.1, -60.0], [0.0, 0.0], [0.0, 10.0]]",
            "elements[1].table[2]",
        ),
        (
            "tablefalls.toml",
            law,
            "table = [[-0.1, -60.0], [0.0, 0.0], [0.1, -5.0]]",
            "`elements[1].table[2]` (line 35): the force goes from 0 N at 0 m/s to -5 N",
        ),
        (
            "tableoffset.toml",
            law,
            "table = [[-0.1, -60.0], [0.1, 300.0]]",
            "`elements[1].table[1]` (line 35): the force at zero velocity (between rows 0 and 1) is 120 N",
        ),
        (
            "tablerebound.toml",
            law,
            "table = [[0.1, 60.0], [0.2, 300.0]]",
            "`elements[1].table` (line 35): its velocities run from 0.1 to 0.2 m/s",
        ),
        (
            "tablenan.toml",
            law,
            "table = [[-0.1, nan], [0.0, 0.0]]",
            "`elements[1].table[0]` (line 35)",
        ),
        (
            "tablefast.toml",
            law,
            "table = [[-1e9, -1.0], [0.0, 0.0]]",
            "`elements[1].table[0]` (line 35)",
        ),
        (
            "tablefile.toml",
            law,
            "table = \"nosuch.csv\"",
            "`elements[1].table` (line 35): `nosuch.csv`: ",
        ),
        (
            "tableboth.toml",
            breaks,
            "table = [[-0.1, -60.0], [0.0, 0.0]]",
            "`elements[1].slopes` (line 35): give either `table`",
        ),
        (
            "springtable.toml",
            "stiffness = 22000.0",
            "stiffness = 22000.0\ntable = [[0.0, 0.0], [0.1, 10.0]]",
            "`elements[0].table` (line 29): a spring has no `table`",
        ),
        (
            "dampstages.toml",
            law,
            "damping = 1500.0\nstages = [[0.06, 250000.0]]",
            "`elements[1].stages` (line 36): a damper has no `stages`",
        ),
        // A seat put before the first element (its fields from line 24 on).
        (
            "seatmass.toml",
            "[[elements]]\nname = \"spring\"",
            &seat_mass,
            "`elements[0].mass` (line 27): = -80: the seated mass [kg]; must be finite and > 0",
        ),
        (
            "seatname.toml",
            "[[elements]]\nname = \"spring\"",
            &seat_name,
            "`elements[0].name` (line 24): `wheel` names a body already",
        ),
        (
            "seattop.toml",
            "[[elements]]\nname = \"spring\"",
            &seat_top,
            "`elements[0].top` (line 26): a seat has no `top`",
        ),
        // A bump stop's stages in place of its stiffness (line 43) and clearance.
        (
            "stagesboth.toml",
            "clearance = 0.06",
            "stages = [[0.06, 250000.0]]",
            "`elements[2].stiffness` (line 43): give either `stages`",
        ),
        (
            "stagesnone.toml",
            "stiffness = 250000.0\nclearance = 0.06",
            "stages = []",
            "`elements[2].stages` (line 43): 0 stages",
        ),
        (
            "stagesorder.toml",
            "stiffness = 250000.0\nclearance = 0.06",
            "stages = [[0.06, 250000.0], [0.05, 400000.0]]",
            "`elements[2].stages[1]` (line 43): travel 0.05 m after 0.06 m",
        ),
        (
            "stagesneg.toml",
            "stiffness = 250000.0\nclearance = 0.06",
            "stages = [[0.06, -250000.0]]",
            "`elements[2].stages[0]` (line 43): stiffness -250000 N/m",
        ),
        (
            "stageszero.toml",
            "stiffness = 250000.0\nclearance = 0.06",
            "stages = [[0.0, 250000.0]]",
            "`elements[2].stages[0]` (line 43): travel 0 m",
        ),
        (
            "negclear.toml",
            "clearance = 0.06",
            "clearance = -0.06",
            "elements[2].clearance",
        ),
        (
            "dupname.toml",
            "name = \"damper\"",
            "name = \"spring\"",
            "names two elements",
        ),
        (
            "nobody.toml",
            "bottom = \"wheel\"",
            "bottom = \"axle\"",
            "elements[0].bottom",
        ),
        (
            "notrack.toml",
            "road = \"road\"",
            "road = \"lane\"",
            "elements[4].road",
        ),
        (
            "badname.toml",
            "name = \"spring\"",
            "name = \"spring coil\"",
            "elements[0].name",
        ),
        (
            "openstring.toml",
            "name = \"spring\"",
            "name = \"spring",
            "line 24",
        ),
        ("badheader.toml", "[[elements]]", "[[elements]", "line 23"),
    ];
    let tiny_wheel = edit("tinywheel.toml", "mass = 45.0", "mass = 5e-324");
    let bad_type = edit(
        "badtype.toml",
        "type = \"damper\"",
        "type = \"dampingthing\"",
    );
    let all_huge = w(
        "allhuge.toml",
        &good
            .replace("stiffness = 22000.0", "stiffness = 1e300")
            .replace("stiffness = 250000.0", "stiffness = 1e300")
            .replace("stiffness = 190000.0", "stiffness = 1e300"),
    );
    let json_trunc = w("trunc.json", r#"{"name": "x", "bodies": [{"name": "#);
    let json_field = w("field.json", r#"{"name": "x", "bodys": []}"#);
    let o = dir.join("out").to_str().unwrap().to_string();
    let sim = |model: &str| {
        s(&[
            "simulate",
            "--model",
            model,
            "--freq-hz",
            "1",
            "--amplitude",
            "0.01",
            "--t-end",
            "1",
            "--out",
            &o,
        ])
    };
    let ride_on = |car: &[&str], extra: &[&str]| {
        let mut a = s(&["ride"]);
        a.extend(s(car));
        a.extend(s(&[
            "--road",
            "iso8608:C",
            "--speed",
            "20",
            "--length",
            "10",
            "--out",
            &o,
        ]));
        a.extend(s(extra));
        a
    };
    let ride = |extra: &[&str]| ride_on(&["--preset", "quarter-car-stops"], extra);
    // An `--out` of 4.5 kB, below a folder that does not exist.
    let long_out = format!("/nonexistent/{}", "a/".repeat(2300));
    let mut cases: Vec<(Vec<String>, u8, &str)> = edits
        .iter()
        .map(|&(file, from, to, needle)| (sim(&edit(file, from, to)), 1, needle))
        .collect();
    cases.extend([
        (sim(&bad_type), 1, "`dampingthing`"),
        (sim(&all_huge), 1, "`elements[0].stiffness` (line 28)"),
        (sim(&json_trunc), 1, "trunc.json"),
        (sim(&json_field), 1, "bodys"),
        // The same load, through the other commands.
        (s(&["roots", "--model", &tiny_wheel]), 1, "bodies[1].mass"),
        (
            s(&[
                "steady",
                "--model",
                &tiny_wheel,
                "--freq-hz",
                "1",
                "--amplitude",
                "0.01",
                "--out",
                &o,
            ]),
            1,
            "bodies[1].mass",
        ),
        (
            ride_on(&["--model", &all_huge], &[]),
            1,
            "elements[0].stiffness",
        ),
        (
            s(&[
                "sweep",
                "--model",
                &bad_type,
                "--f-min",
                "1",
                "--f-max",
                "2",
                "--amplitude",
                "0.01",
                "--out",
                &o,
            ]),
            1,
            "`dampingthing`",
        ),
        // Seeds as a careless user types them.
        (ride(&["--seed", "-1"]), 2, "--seed"),
        (ride(&["--seed", "1e3"]), 2, "--seed"),
        (ride(&["--seed", "18446744073709551616"]), 2, "--seed"),
        (ride(&["--seed", ""]), 2, "--seed"),
        (ride(&["--right-seed", "x"]), 2, "--right-seed"),
        // Lead-ins and settling times out of range.
        (ride(&["--lead-in", "-1"]), 1, "--lead-in"),
        (ride(&["--lead-in", "nan"]), 1, "--lead-in"),
        (ride(&["--lead-in", "1e300"]), 1, "--lead-in"),
        (ride(&["--lead-in", "x"]), 2, "--lead-in"),
        (ride(&["--settle", "0.5"]), 1, "--settle"),
        (ride(&["--settle", "-1"]), 1, "--settle"),
        // A 4.5 kB output path: named, clipped.
        (
            paper_sim("2", "1", &long_out),
            1,
            "cannot write /nonexistent/a/a/",
        ),
    ]);
    assert_refused(&dir, &cases, 700);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A file-size limit (`ulimit -f`) reached mid-run is an error like any failed write (exit 1,
/// the file named as the user asked for it, nothing left), not a kill by SIGXFSZ that leaves
/// the temporary folder behind.
#[test]
fn a_file_size_limit_is_an_error_not_a_kill() {
    let dir = scratch("xfsz");
    let out = dir.join("big");
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg("ulimit -f 100 && exec \"$@\"")
        .arg("sh")
        .arg(env!("CARGO_BIN_EXE_jounce"))
        .args(paper_sim("2", "100", out.to_str().unwrap()))
        .args(["--dt", "1e-4"]);
    let o = run_limited(c, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let named = out.join("trajectory.csv");
    assert!(
        err.contains(&format!("cannot write {}", named.display())),
        "{err}"
    );
    assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Temporary folders left by runs that died (SIGKILL, a crash) are removed by the next run
/// onto the same target; one of a live process and a `.old` backup are left alone.
#[test]
fn temporary_folders_of_dead_runs_are_swept() {
    let dir = scratch("stale");
    let mut done = Command::new("true").spawn().unwrap();
    let dead = done.id();
    done.wait().unwrap();
    let stale = format!(".run.partial-{dead}");
    // This test's own process lives for the whole run.
    let live = format!(".run.partial-{}", std::process::id());
    let other = format!(".walk.partial-{dead}"); // another target's
    let backup = format!(".run.old-{dead}");
    for d in [&stale, &live, &other, &backup] {
        std::fs::create_dir(dir.join(d)).unwrap();
        std::fs::write(dir.join(d).join("trajectory.csv"), "t\n").unwrap();
    }
    let o = jounce(&s(&[
        "simulate",
        "--freq-hz",
        "2",
        "--t-end",
        "0.5",
        "--out",
        dir.join("run").to_str().unwrap(),
    ]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut want = vec![backup, live, other, "run".to_string()];
    want.sort();
    assert_eq!(entries(&dir), want);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Twenty runs started together onto one new folder: exactly one wins, the other nineteen exit
/// 1 naming `--out` and leave nothing; twenty forced runs all land, one after the other, and
/// leave one complete output and no backup.
#[test]
fn twenty_runs_onto_one_folder() {
    let dir = scratch("twenty");
    let out = dir.join("o");
    let sim = |freq: usize, force: bool| {
        let mut c = bin();
        c.args(paper_sim(
            &freq.to_string(),
            "30",
            &out.display().to_string(),
        ));
        if force {
            c.arg("--force");
        }
        c.stdout(Stdio::piped()).stderr(Stdio::piped());
        c
    };
    for force in [false, true] {
        let children: Vec<_> = (1..=20).map(|f| sim(f, force).spawn().unwrap()).collect();
        let outputs: Vec<Output> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        let won: Vec<usize> = (0..20).filter(|&i| outputs[i].status.success()).collect();
        for (i, o) in outputs.iter().enumerate() {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!err.contains("panicked"), "{err}");
            if !o.status.success() {
                assert_eq!(o.status.code(), Some(1), "{err}");
                assert!(!force, "forced run {i} failed: {err}");
                assert_eq!(err.trim_end().lines().count(), 1, "{err}");
                assert!(err.contains("--out"), "{err}");
            }
        }
        if force {
            assert_eq!(won.len(), 20);
        } else {
            assert_eq!(won.len(), 1, "{won:?}");
            // The folder holds the winner's run.
            let summary = String::from_utf8_lossy(&outputs[won[0]].stdout);
            let freq = format!("\"freq_hz\":{}.0", won[0] + 1);
            assert!(summary.contains(&freq), "{summary}");
        }
        assert_eq!(entries(&dir), vec!["o".to_string()]);
        let rows = check_csv(&out.join("trajectory.csv"), &["mode"]);
        assert!(rows > 100, "{rows} rows");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A friction element's fields as a careless user types them, in `quarter-car-friction`'s
/// model file: every error names the field (and its line) and says what it must be.
#[test]
fn friction_fields_are_refused_by_name() {
    let dir = scratch("friction");
    let good = preset_file("quarter-car-friction");
    let from = "force = 150.0";
    assert!(good.contains(from), "the preset has no `{from}`");
    let line = good.lines().position(|l| l == from).unwrap() + 1;
    let spring_line = good
        .lines()
        .position(|l| l == "stiffness = 22000.0")
        .unwrap()
        + 2;
    let o = dir.join("out").to_str().unwrap().to_string();
    let edits: Vec<(&str, &str, String, String)> = vec![
        (
            "neg",
            from,
            "force = -150.0".into(),
            "`elements[5].force`".into(),
        ),
        (
            "zero",
            from,
            "force = 0.0".into(),
            "`elements[5].force`".into(),
        ),
        (
            "nan",
            from,
            "force = nan".into(),
            "`elements[5].force`".into(),
        ),
        (
            "huge",
            from,
            "force = 1e12".into(),
            "a friction force is at most 1e9 N".into(),
        ),
        (
            "below",
            from,
            "force = 150.0\nstatic_force = 100.0".into(),
            format!("`elements[5].static_force` (line {}): 100 N", line + 1),
        ),
        (
            "staticnan",
            from,
            "force = 150.0\nstatic_force = nan".into(),
            "`elements[5].static_force`".into(),
        ),
        ("none", from, "".into(), "`elements[5].force`".into()),
        (
            "damping",
            from,
            "force = 150.0\ndamping = 300.0".into(),
            "a friction has no `damping`".into(),
        ),
        (
            "road",
            from,
            "force = 150.0\nroad = \"road\"".into(),
            "a friction has no `road`".into(),
        ),
        (
            "forceonspring",
            // a force given to the spring (the first element) is refused, not ignored
            "stiffness = 22000.0",
            "stiffness = 22000.0\nforce = 10.0".into(),
            format!("`elements[0].force` (line {spring_line}): a spring has no `force`"),
        ),
    ];
    let mut cases = edited_models(&dir, &good, &edits, &o);
    // Two friction elements between the same points: undetermined while both stick.
    let twice = good.clone()
        + "\n[[elements]]\nname = \"seal_friction\"\ntype = \"friction\"\ntop = \"wheel\"\nbottom = \"body\"\nforce = 40.0\n";
    cases.push((
        steady_on(&dir, "twice", &twice, &o),
        1,
        "friction `seal_friction` acts along a motion the friction elements above it (`strut_friction`) already hold",
    ));
    assert_refused(&dir, &cases, 700);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn skyhook_fields_are_refused_by_name() {
    let dir = scratch("skyhook");
    let good = preset_file("quarter-car-skyhook");
    let from = "c_on = 4000.0\nc_off = 600.0";
    assert!(good.contains(from), "the preset has no `{from}`");
    let line = good.lines().position(|l| l == "c_on = 4000.0").unwrap() + 1;
    let head = "type = \"skyhook\"\ntop = \"body\"\nbottom = \"wheel\"";
    assert!(good.contains(head), "the preset has no `{head}`");
    let o = dir.join("out").to_str().unwrap().to_string();
    let edits: Vec<(&str, &str, String, String)> = vec![
        (
            "neg",
            from,
            "c_on = -4000.0\nc_off = 600.0".into(),
            format!("`elements[1].c_on` (line {line})"),
        ),
        (
            "zero",
            from,
            "c_on = 0.0\nc_off = 0.0".into(),
            "`elements[1].c_on`".into(),
        ),
        (
            "nan",
            from,
            "c_on = nan\nc_off = 600.0".into(),
            "`elements[1].c_on`".into(),
        ),
        (
            "none",
            from,
            "c_off = 600.0".into(),
            "`elements[1].c_on`".into(),
        ),
        (
            "above",
            from,
            "c_on = 4000.0\nc_off = 5000.0".into(),
            format!(
                "`elements[1].c_off` (line {}): = 5000 N s/m: the damping while off must be at most `c_on`",
                line + 1
            ),
        ),
        (
            "offneg",
            from,
            "c_on = 4000.0\nc_off = -1.0".into(),
            "`elements[1].c_off`".into(),
        ),
        (
            "offnan",
            from,
            "c_on = 4000.0\nc_off = nan".into(),
            "`elements[1].c_off`".into(),
        ),
        (
            "damping",
            from,
            "c_on = 4000.0\ndamping = 600.0".into(),
            "a skyhook has no `damping`".into(),
        ),
        (
            "road",
            from,
            "c_on = 4000.0\nc_off = 600.0\nroad = \"road\"".into(),
            "a skyhook has no `road`".into(),
        ),
        (
            "groundless",
            head,
            "type = \"groundhook\"\ntop = \"body\"".into(),
            "`elements[1].bottom`".into(),
        ),
        (
            "nobody",
            head,
            "type = \"skyhook\"\nbottom = \"wheel\"".into(),
            "`elements[1].top`".into(),
        ),
        (
            "onspring",
            "stiffness = 22000.0",
            "stiffness = 22000.0\nc_on = 10.0".into(),
            "a spring has no `c_on`".into(),
        ),
        (
            "rate0",
            from,
            format!("{from}\nsample_hz = 0.0"),
            format!(
                "`elements[1].sample_hz` (line {}): = 0 Hz: the controller's sample rate must be finite, > 0 and at most 1e4 Hz",
                line + 2
            ),
        ),
        (
            "rate1e12",
            from,
            format!("{from}\nsample_hz = 1e12"),
            "`elements[1].sample_hz`".into(),
        ),
        (
            "rateneg",
            from,
            format!("{from}\nsample_hz = -100.0"),
            "`elements[1].sample_hz`".into(),
        ),
        (
            "ratenan",
            from,
            format!("{from}\nsample_hz = nan"),
            "`elements[1].sample_hz`".into(),
        ),
        (
            "rateonspring",
            "stiffness = 22000.0",
            "stiffness = 22000.0\nsample_hz = 100.0".into(),
            "a spring has no `sample_hz`".into(),
        ),
    ];
    let mut cases = edited_models(&dir, &good, &edits, &o);
    // Friction beside the skyhook: its force acts along the skyhook's, so the two cannot hold
    // their motions at once.
    let beside = good.clone()
        + "\n[[elements]]\nname = \"strut_friction\"\ntype = \"friction\"\ntop = \"body\"\nbottom = \"wheel\"\nforce = 150.0\n";
    cases.push((
        steady_on(&dir, "beside", &beside, &o),
        1,
        "friction `strut_friction` cannot hold its motion independently of the elements above it that hold theirs (`damper`)",
    ));
    // A sampled controller under a road whose period its samples do not divide has no
    // periodic steady state: refused by the frequency's flag, not searched for.
    let args = s(&[
        "steady",
        "--preset",
        "quarter-car-skyhook-100hz",
        "--freq-hz",
        "1.5",
        "--amplitude",
        "0.04",
        "--out",
        &o,
    ]);
    cases.push((
        args,
        1,
        "`--freq-hz` = 1.5: a sampled controller's sample rate must be a whole multiple of the road's frequency",
    ));
    // The frequency responses that would take the damper in its regime at rest: refused.
    for (preset, regime, want) in [
        (
            "quarter-car-skyhook",
            "nominal",
            "`--regime` = nominal (`damper` holds its point at rest)",
        ),
        (
            "quarter-car-skyhook",
            "equivalent",
            "`--regime` = equivalent (skyhook `damper`): an on-off damper has no equivalent linear damping here",
        ),
        (
            "quarter-car-skyhook-100hz",
            "equivalent",
            "`--regime` = equivalent (skyhook `damper`)",
        ),
    ] {
        let mut args = s(&[
            "frf",
            "--preset",
            preset,
            "--outputs",
            "body.z",
            "--regime",
            regime,
            "--f-min",
            "1",
            "--f-max",
            "10",
            "--out",
            &o,
        ]);
        if regime == "equivalent" {
            args.extend(s(&["--amplitude", "0.02"]));
        }
        cases.push((args, 1, want));
    }
    assert_refused(&dir, &cases, 700);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The model `text` written to `dir/name.toml`; its path.
fn model_file(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// The arguments of `steady` at 1 Hz and 0.01 m on the model `text`, written to
/// `dir/name.toml`.
fn steady_on(dir: &std::path::Path, name: &str, text: &str, out: &str) -> Vec<String> {
    s(&[
        "steady",
        "--model",
        &model_file(dir, name, text),
        "--freq-hz",
        "1",
        "--amplitude",
        "0.01",
        "--out",
        out,
    ])
}

/// One `simulate` refusal case per edit of the model text `good`: (file name, the text
/// replaced, its replacement, what the error must say), each model written to `dir`.
fn edited_models<'a>(
    dir: &std::path::Path,
    good: &str,
    edits: &'a [(&str, &str, String, String)],
    out: &str,
) -> Vec<(Vec<String>, u8, &'a str)> {
    edits
        .iter()
        .map(|(name, from, to, want)| {
            assert!(good.contains(from), "the model has no `{from}`");
            let args = s(&[
                "simulate",
                "--model",
                &model_file(dir, name, &good.replacen(from, to, 1)),
                "--freq-hz",
                "1",
                "--amplitude",
                "0.01",
                "--t-end",
                "1",
                "--out",
                out,
            ]);
            (args, 1u8, want.as_str())
        })
        .collect()
}
