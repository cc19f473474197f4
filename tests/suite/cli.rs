//! The `jounce` binary, run as a user would run it.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use jounce::model::QuarterCarParams;

fn jounce(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jounce"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "jounce-cli-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn roots_json_is_table1() {
    let o = jounce(&["roots", "--preset", "paper", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 2);
    assert_eq!(modes[0]["mode"], "damper=compression");
    assert_eq!(modes[1]["mode"], "damper=rebound");
    let roots = modes[0]["roots"].as_array().unwrap();
    assert_eq!(roots.len(), 4);
    let re = roots[0][0].as_f64().unwrap();
    let im = roots[0][1].as_f64().unwrap();
    assert_eq!(format!("{re:.8}"), "-0.88846740");
    assert_eq!(format!("{im:.7}"), "7.7499996");
    let r = modes[1]["roots"][2].as_array().unwrap();
    assert_eq!(format!("{:.6}", r[0].as_f64().unwrap()), "-38.986756");
    // The plain table too.
    let o = jounce(&["roots"]);
    assert!(o.status.success() && stdout(&o).contains("rebound"));
}

#[test]
fn preset_round_trips_through_config() {
    let o = jounce(&["preset", "paper", "--params"]);
    assert!(o.status.success());
    let dir = scratch("preset");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("car.toml");
    std::fs::write(&file, stdout(&o)).unwrap();
    let a = jounce(&["roots", "--json", "--config", file.to_str().unwrap()]);
    let b = jounce(&["roots", "--json"]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(stdout(&a), stdout(&b));
    // JSON config as well.
    let json = dir.join("car.json");
    std::fs::write(
        &json,
        r#"{"m1": 36, "m2": 240, "c1": 50, "k1": 160000, "k2": 16000, "c2_compression": 515, "c2_rebound": 2750}"#,
    )
    .unwrap();
    let c = jounce(&["roots", "--json", "--config", json.to_str().unwrap()]);
    assert_eq!(stdout(&c), stdout(&b), "{}", stderr(&c));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--no-event-rows`: trajectory.csv holds the grid's rows alone, each the same bytes as the
/// default run's row at that instant (which adds two rows at every event); events.csv and
/// columns.csv are the same files.
#[test]
fn simulate_without_event_rows_writes_the_grid_alone() {
    for method in ["exact", "rk45"] {
        let run = |extra: &[&str]| {
            let dir = scratch("sim-rows");
            let mut args = vec![
                "simulate",
                "--preset",
                "quarter-car-stops",
                "--freq-hz",
                "1.5",
                "--amplitude",
                "0.04",
                "--t-end",
                "4",
                "--dt",
                "0.01",
                "--method",
                method,
            ];
            args.extend_from_slice(extra);
            args.extend_from_slice(&["--out", dir.to_str().unwrap()]);
            let o = jounce(&args);
            assert!(o.status.success(), "{}", stderr(&o));
            let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
            let files = (
                read("trajectory.csv"),
                read("events.csv"),
                read("columns.csv"),
            );
            let _ = std::fs::remove_dir_all(&dir);
            files
        };
        let (full, events, columns) = run(&[]);
        let (grid, grid_events, grid_columns) = run(&["--no-event-rows"]);
        assert_eq!(events, grid_events);
        assert_eq!(columns, grid_columns);
        let instants: std::collections::HashSet<&str> = events
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap())
            .collect();
        assert!(
            instants.len() >= 10,
            "{method}: {} event instants",
            instants.len()
        );
        let kept: Vec<&str> = full
            .lines()
            .filter(|l| !instants.contains(l.split(',').next().unwrap()))
            .collect();
        let rows: Vec<&str> = grid.lines().collect();
        assert_eq!(
            rows.len(),
            1 + 401,
            "{method}: the grid of 4 s every 0.01 s"
        );
        let n_events = events.lines().count() - 1;
        assert_eq!(full.lines().count(), rows.len() + 2 * n_events);
        assert_eq!(rows, kept, "{method}");
    }
}

#[test]
fn simulate_writes_trajectory_and_events() {
    for method in ["exact", "rk45"] {
        let dir = scratch("sim");
        let o = jounce(&[
            "simulate",
            "--preset",
            "paper",
            "--freq-hz",
            "2",
            "--t-end",
            "2",
            "--method",
            method,
            "--rtol",
            "1e-10",
            "--atol",
            "1e-12",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let summary: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
        assert_eq!(summary["stop"]["reason"], "finished");
        let switches = summary["switches"].as_u64().unwrap();
        assert!(switches >= 7, "{switches}");
        let traj = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        let header = traj.lines().next().unwrap();
        assert!(
            header.starts_with("t,wheel.z,body.z,wheel.vz,body.vz,"),
            "{header}"
        );
        assert!(header.ends_with(",mode"));
        // Grid rows (2 s / (T/50) + 1) plus two rows per switch.
        assert_eq!(traj.lines().count() - 1, 201 + 2 * switches as usize);
        let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
        let mut lines = events.lines();
        assert!(
            lines
                .next()
                .unwrap()
                .starts_with("t,element,from,to,wheel.z,body.z,wheel.vz,body.vz,")
        );
        // The switching instants are the paper's own formulation's (its coordinates y1-y4,
        // its Laplace-interval closed form): to 1e-12 s exact, to RK45's tolerance otherwise.
        let tol = if method == "exact" { 1e-12 } else { 1e-8 };
        let car = jounce::paper::QuarterCar::new(QuarterCarParams::paper(), 2.0).unwrap();
        let reference = jounce::solve(
            &car,
            &mut jounce::exact::Exact::new(),
            &car.ivp_from_rest(2.0),
            &jounce::SolveOptions::default(),
        )
        .unwrap();
        let times: Vec<f64> = lines
            .map(|l| {
                assert!(
                    l.contains(",damper,compression,rebound,")
                        || l.contains(",damper,rebound,compression,"),
                    "{l}"
                );
                l.split(',').next().unwrap().parse().unwrap()
            })
            .collect();
        assert_eq!(times.len() as u64, switches);
        assert_eq!(times.len(), reference.events.len());
        for (t, e) in times.iter().zip(&reference.events) {
            assert!((t - e.t).abs() < tol, "{method}: {t} vs {}", e.t);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The default sweep (the paper's car, in units of its road amplitude) writes the columns
/// its columns.csv documents, and is the sweep at amplitude 1 byte for byte.
#[test]
fn sweep_writes_the_documented_columns() {
    let dir = scratch("sweep");
    let run = |name: &str, extra: &[&str]| -> String {
        let out = dir.join(name);
        let mut args = vec!["sweep", "--f-min", "1", "--f-max", "5", "--points", "5"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let o = jounce(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let docs = std::fs::read_to_string(out.join("columns.csv")).unwrap();
        let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let documented: Vec<&str> = docs
            .lines()
            .skip(1)
            .filter_map(|l| l.strip_prefix("sweep.csv,"))
            .map(|l| l.split(',').next().unwrap())
            .collect();
        assert_eq!(header, documented);
        text
    };
    let text = run("default", &[]);
    assert_eq!(text, run("unit", &["--amplitude", "1"]));
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for w in [
        "f_hz",
        "mean_body.z",
        "rms_body.z",
        "amp_body.z",
        "mean_damper.force",
    ] {
        assert!(header.contains(&w), "missing column {w}");
    }
    assert!(header.ends_with(&[
        "spectral_radius",
        "converged",
        "stable",
        "events_per_period",
        "periods"
    ]));
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 5);
    assert!(rows[0].starts_with("1.0,"), "{}", rows[0]);
    assert!(rows[4].starts_with("5.0,"), "{}", rows[4]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A point without a periodic orbit keeps its row (`converged` 0, NaN statistics) and the
/// sweep goes on; the warning names the point. The model: the paper's car without its
/// spring, so the asymmetric damper's mean force drives the body away at a steady mean
/// velocity, and no state repeats.
#[test]
fn a_point_without_a_periodic_orbit_keeps_its_row_and_the_sweep_goes_on() {
    let dir = scratch("no-orbit");
    std::fs::create_dir_all(&dir).unwrap();
    let o = jounce(&["preset", "paper"]);
    let text = stdout(&o);
    let at = text.find("[[elements]]\nname = \"spring\"").unwrap();
    let next = at + text[at + 5..].find("[[elements]]").unwrap() + 5;
    let model = dir.join("no-spring.toml");
    std::fs::write(&model, format!("{}{}", &text[..at], &text[next..])).unwrap();
    let m = model.to_str().unwrap();
    let run = |out: &std::path::Path, extra: &[&str]| -> Output {
        let mut args = vec!["sweep", "--model", m, "--f-min", "1", "--f-max", "3"];
        args.extend_from_slice(&["--points", "3", "--amplitude", "0.01"]);
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        jounce(&args)
    };
    let whole = dir.join("whole");
    let o = run(&whole, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("3 of 3 points have no periodic orbit")
            && stderr(&o).contains("f_hz = 1, 2, 3"),
        "{}",
        stderr(&o)
    );
    let csv = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 3);
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    for (r, f) in rows.iter().zip(["1.0", "2.0", "3.0"]) {
        assert_eq!(r[0], f);
        assert_eq!(r[col("converged")], "0");
        assert_eq!(r[col("stable")], "0");
        assert_eq!(r[col("periods")], "400");
        assert_eq!(r[col("mean_body.z")], "NaN");
        assert_eq!(r[col("spectral_radius")], "NaN");
    }
    // Shards carry the count in their manifest and merge into the same bytes.
    let mut parts = Vec::new();
    for k in 1..=2 {
        let part = dir.join(format!("part{k}"));
        let o = run(&part, &["--shard", &format!("{k}/2")]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("have no periodic orbit"),
            "{}",
            stderr(&o)
        );
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(part.join("shard.json")).unwrap())
                .unwrap();
        assert_eq!(m["not_converged"], m["rows"]);
        parts.push(part.to_str().unwrap().to_string());
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    let o = jounce(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("3 of 3 points have no periodic orbit"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(merged.join("sweep.csv")).unwrap(),
        csv
    );
    // `steady` at such a point is an error that says what may be going on.
    let o = jounce(&[
        "steady",
        "--model",
        m,
        "--freq-hz",
        "2",
        "--amplitude",
        "0.01",
        "--out",
        dir.join("steady").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("may not repeat with the input's period"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reproduce_writes_every_figure() {
    let dir = scratch("repro");
    let o = jounce(&["reproduce", "--points", "6", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for k in 3..=13 {
        for ext in ["png", "svg", "csv"] {
            let f = dir.join(format!("fig{k:02}.{ext}"));
            assert!(
                f.metadata().map(|m| m.len() > 100).unwrap_or(false),
                "{}",
                f.display()
            );
        }
    }
    for f in ["table1.csv", "sweep.csv", "summary.md"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(!summary.contains("DIFFER"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad input: one line on stderr naming the field, non-zero exit, no panic, no output folder.
#[test]
fn bad_input_is_a_one_line_error_and_leaves_no_files() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = "m1 = 36.0\nm2 = 240.0\nc1 = 50.0\nk1 = 160000.0\nk2 = 16000.0\nc2_compression = 515.0\nc2_rebound = 2750.0\n";
    let nan = cfg("nan.toml", &good.replace("m1 = 36.0", "m1 = nan"));
    let neg = cfg("neg.toml", &good.replace("k2 = 16000.0", "k2 = -1.0"));
    let zero_mass = cfg("zero.toml", &good.replace("m2 = 240.0", "m2 = 0.0"));
    let unknown = cfg("unknown.toml", &format!("{good}m3 = 1.0\n"));
    let wrong_type = cfg("type.toml", &good.replace("m1 = 36.0", "m1 = \"heavy\""));
    let missing_field = cfg("missing.toml", &good.replace("c1 = 50.0\n", ""));
    let malformed = cfg("bad.toml", "m1 = = 3");
    let bad_json = cfg(
        "bad.json",
        r#"{"m1": 36, "m2": -240, "c1": 50, "k1": 160000, "k2": 16000, "c2_compression": 515, "c2_rebound": 2750}"#,
    );
    let out = dir.join("out");
    let o_ = out.to_str().unwrap();
    let sim = |extra: &[&str]| {
        let mut a = vec!["simulate", "--freq-hz", "2", "--t-end", "1", "--out", o_];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["roots".into(), "--preset".into(), "nosuch".into()],
            "preset",
        ),
        (vec!["preset".into(), "nosuch".into()], "preset"),
        (
            vec![
                "roots".into(),
                "--config".into(),
                dir.join("absent.toml").to_str().unwrap().into(),
            ],
            "absent.toml",
        ),
        (sim(&["--config", &nan]), "m1"),
        (sim(&["--config", &neg]), "k2"),
        (sim(&["--config", &zero_mass]), "m2"),
        (sim(&["--config", &unknown]), "m3"),
        (sim(&["--config", &wrong_type]), "m1"),
        (sim(&["--config", &missing_field]), "c1"),
        (sim(&["--config", &malformed]), "bad.toml"),
        (sim(&["--config", &bad_json]), "m2"),
        (
            vec!["simulate", "--freq-hz", "0", "--t-end", "1", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "--freq-hz",
        ),
        (
            vec!["simulate", "--freq-hz", "NaN", "--t-end", "1", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "--freq-hz",
        ),
        (
            vec!["simulate", "--freq-hz", "2", "--t-end", "-1", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "t-end",
        ),
        (
            vec!["simulate", "--freq-hz", "2", "--t-end", "abc", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "t-end",
        ),
        (sim(&["--method", "rk45", "--rtol", "0"]), "rtol"),
        (sim(&["--method", "rk45", "--atol", "-1"]), "atol"),
        (sim(&["--method", "euler"]), "method"),
        (
            vec!["sweep", "--f-min", "5", "--f-max", "1", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "--f-max",
        ),
        (
            vec!["sweep", "--f-min", "1", "--f-max", "1", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "--f-max",
        ),
        (
            vec![
                "sweep", "--f-min", "1", "--f-max", "5", "--points", "1", "--out", o_,
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            "points",
        ),
        (
            vec!["reproduce", "--points", "0", "--out", o_]
                .into_iter()
                .map(String::from)
                .collect(),
            "points",
        ),
    ];
    for (args, field) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = jounce(&a);
        let err = stderr(&o);
        assert!(!o.status.success(), "{a:?} succeeded");
        assert!(!err.contains("panicked"), "{a:?} panicked: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{a:?}: {err}");
        assert!(err.contains(field), "{a:?}: expected '{field}' in: {err}");
        assert!(!out.exists(), "{a:?} left {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every model preset runs through `simulate` as a model file would, under both methods,
/// writing states, element forces and modes by name; `--model` gives the same files as
/// `--preset`.
#[test]
fn simulate_runs_every_model_preset_and_model_files() {
    let list = jounce(&["preset", "--list"]);
    assert!(list.status.success(), "{}", stderr(&list));
    for name in [
        "paper",
        "quarter-car-stops",
        "half-car",
        "full-car",
        "half-car-seat",
    ] {
        assert!(stdout(&list).contains(name), "{}", stdout(&list));
    }
    let dir = scratch("models");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, states) in [
        ("quarter-car-stops", 4),
        ("half-car", 8),
        ("full-car", 14),
        ("half-car-seat", 10),
    ] {
        for method in ["exact", "rk45"] {
            let out = dir.join(format!("{name}-{method}"));
            let o = jounce(&[
                "simulate",
                "--preset",
                name,
                "--freq-hz",
                "1.5",
                "--amplitude",
                "0.02",
                "--t-end",
                "1",
                "--method",
                method,
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{name} {method}: {}", stderr(&o));
            let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
            let header: Vec<&str> = traj.lines().next().unwrap().split(',').collect();
            assert_eq!(header[0], "t");
            assert_eq!(*header.last().unwrap(), "mode");
            assert!(
                header.iter().filter(|h| h.ends_with(".force")).count() >= 3,
                "{header:?}"
            );
            let rows: Vec<&str> = traj.lines().skip(1).collect();
            assert!(rows.len() > 50);
            for r in &rows {
                assert_eq!(r.split(',').count(), header.len(), "{r}");
            }
            let ev = std::fs::read_to_string(out.join("events.csv")).unwrap();
            let eh: Vec<&str> = ev.lines().next().unwrap().split(',').collect();
            assert_eq!(&eh[..4], &["t", "element", "from", "to"]);
            assert_eq!(eh.len(), 4 + states + 1, "{eh:?}");
            assert!(ev.lines().count() > 2, "{name}: no events");
            let cols = std::fs::read_to_string(out.join("columns.csv")).unwrap();
            assert!(cols.contains("trajectory.csv,body.z,m,"), "{cols}");
        }
        // --model with the printed file writes the same trajectory.
        let file = dir.join(format!("{name}.toml"));
        let printed = jounce(&["preset", name]);
        std::fs::write(&file, stdout(&printed)).unwrap();
        let out = dir.join(format!("{name}-model"));
        let o = jounce(&[
            "simulate",
            "--model",
            file.to_str().unwrap(),
            "--freq-hz",
            "1.5",
            "--amplitude",
            "0.02",
            "--t-end",
            "1",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let a = std::fs::read(out.join("trajectory.csv")).unwrap();
        let b = std::fs::read(dir.join(format!("{name}-exact")).join("trajectory.csv")).unwrap();
        assert!(a == b, "{name}: --model and --preset differ");
        // roots lists every mode's eigenvalues
        let r = jounce(&["roots", "--model", file.to_str().unwrap(), "--json"]);
        assert!(r.status.success(), "{}", stderr(&r));
        let v: serde_json::Value = serde_json::from_str(&stdout(&r)).unwrap();
        assert_eq!(v["modes"][0]["roots"].as_array().unwrap().len(), states);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad input to the model paths: the message names the flag or the field and line.
#[test]
fn model_errors_name_the_flag_or_the_field() {
    let dir = scratch("model-errors");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out");
    let o_ = out.to_str().unwrap();
    let bad = dir.join("bad.toml");
    let text = stdout(&jounce(&["preset", "half-car"])).replacen("mass = 690.0", "mass = 0.0", 1);
    std::fs::write(&bad, &text).unwrap();
    let line = text.lines().position(|l| l.contains("mass = 0.0")).unwrap() + 1;
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec![
                "simulate",
                "--preset",
                "half-car",
                "--freq-hz",
                "1",
                "--t-end",
                "1",
                "--out",
                o_,
            ],
            "--amplitude".into(),
        ),
        (
            vec![
                "simulate",
                "--preset",
                "half-car",
                "--amplitude",
                "-1",
                "--freq-hz",
                "1",
                "--t-end",
                "1",
                "--out",
                o_,
            ],
            "--amplitude".into(),
        ),
        (
            vec![
                "simulate",
                "--model",
                bad.to_str().unwrap(),
                "--amplitude",
                "0.01",
                "--freq-hz",
                "1",
                "--t-end",
                "1",
                "--out",
                o_,
            ],
            format!("bodies[0].mass` (line {line})"),
        ),
        (
            vec![
                "sweep", "--preset", "half-car", "--f-min", "1", "--f-max", "2", "--out", o_,
            ],
            "--amplitude".into(),
        ),
        (vec!["preset", "nosuch"], "preset".into()),
    ];
    for (args, want) in cases {
        let o = jounce(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(&want), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `jounce weighting`: the ISO 2631-1 magnitudes, the default band list, bad input named.
#[test]
fn weighting_prints_the_iso_2631_magnitudes() {
    let o = jounce(&[
        "weighting",
        "--filter",
        "wk",
        "--freq-hz",
        "1,6.3,16",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let m: Vec<f64> = v["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["magnitude"].as_f64().unwrap())
        .collect();
    // ISO 2631-1 Table 3: 0.482, 1.054, 0.768
    for (got, want) in m.iter().zip([0.482, 1.054, 0.768]) {
        assert!((got - want).abs() < 1e-3, "{got} vs {want}");
    }
    let o = jounce(&["weighting", "--filter", "Wd"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 1 + 37);
    for (args, want) in [
        (vec!["weighting", "--filter", "wz"], "--filter"),
        (
            vec!["weighting", "--filter", "wk", "--freq-hz", "1,-2"],
            "--freq-hz",
        ),
        (
            vec!["weighting", "--filter", "wk", "--freq-hz", "1,x"],
            "--freq-hz",
        ),
    ] {
        let o = jounce(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
}

/// `jounce steady` on a model: statistics of every state and element force, and Floquet
/// multipliers inside the unit circle; the paper's car's mean y2 agrees with `sweep`'s.
/// `steady` on a linear car (the paper's car with both damping coefficients at Eq. 13's c_eq):
/// the first harmonic of every coordinate is the closed-form frequency response of
/// `paper::linear_response` (amplitude and phase), the higher harmonics vanish, and period.csv
/// is the mean plus the harmonics at every phase.
#[test]
fn steady_harmonics_and_one_period_match_the_linear_closed_form() {
    let dir = scratch("steady-linear");
    std::fs::create_dir_all(&dir).unwrap();
    let p = QuarterCarParams::paper();
    let c = p.c_eq();
    let file = dir.join("linear.toml");
    let o = jounce(&["preset", "paper"]);
    let text = String::from_utf8(o.stdout).unwrap().replace(
        "slopes = [515.0, 2750.0]",
        &format!("slopes = [{c:?}, {c:?}]"),
    );
    assert!(text.contains(&format!("{c:?}, {c:?}")));
    std::fs::write(&file, text).unwrap();
    let f = 3.7;
    let out = dir.join("out");
    let o = jounce(&[
        "steady",
        "--model",
        file.to_str().unwrap(),
        "--amplitude",
        "1",
        "--freq-hz",
        &f.to_string(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, cols) = numeric_csv(&out.join("statistics.csv"));
    let stats_text = std::fs::read_to_string(out.join("statistics.csv")).unwrap();
    let names: Vec<&str> = stats_text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    let at = |name: &str, col: &str| -> f64 {
        let r = names.iter().position(|n| *n == name).unwrap();
        cols[header.iter().position(|h| h == col).unwrap()][r]
    };
    // The paper's coordinates: y1 = wheel - road, y2 = body - wheel; x1 = wheel.z,
    // x2 = body.z = y1 + y2 + road.
    let lin = jounce::paper::linear_response(&p, f);
    let road = nalgebra::Complex::new(0.0, -1.0); // sin(w t) = Re(-i e^{i w t})
    let x1 = lin.phasor[0] + road;
    let x2 = lin.phasor[0] + lin.phasor[1] + road;
    for (name, want) in [("wheel.z", x1), ("body.z", x2)] {
        let amp = at(name, "h1_amp");
        assert!(
            (amp - want.norm()).abs() < 1e-10 * want.norm(),
            "{name}: {amp} vs {}",
            want.norm()
        );
        let phase = at(name, "h1_phase_deg");
        let dphase = (phase - want.arg().to_degrees() + 540.0) % 360.0 - 180.0;
        assert!(
            dphase.abs() < 1e-7,
            "{name}: phase {phase} vs {}",
            want.arg().to_degrees()
        );
        for k in 2..=5 {
            assert!(
                at(name, &format!("h{k}_amp")) < 1e-12 * amp,
                "{name}: harmonic {k}"
            );
            // a vanishing harmonic's phase is rounding: left out (NaN), not printed
            assert!(at(name, &format!("h{k}_phase_deg")).is_nan(), "{name}: {k}");
        }
    }
    // period.csv: the mean and the harmonics at every phase, and 512 rows from phase 0.
    let (ph, pc) = numeric_csv(&out.join("period.csv"));
    assert_eq!(pc[0].len(), 512);
    assert_eq!(&ph[..2], &["phase", "t"]);
    for name in ["wheel.z", "body.z", "damper.force"] {
        let j = ph.iter().position(|h| h == name).unwrap();
        for (i, &v) in pc[j].iter().enumerate() {
            let t = pc[1][i];
            let mut x = at(name, "mean");
            for k in 1..=5 {
                let w = 2.0 * std::f64::consts::PI * f * k as f64;
                let phase = at(name, &format!("h{k}_phase_deg")).to_radians();
                // (a harmonic without a phase is below 1e-9 of the row: it adds nothing)
                if !phase.is_nan() {
                    x += at(name, &format!("h{k}_amp")) * (w * t + phase).cos();
                }
            }
            let scale = at(name, "h1_amp");
            assert!((x - v).abs() < 1e-9 * scale, "{name} at {t}: {x} vs {v}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn steady_writes_statistics_and_floquet_multipliers() {
    let dir = scratch("steady");
    let out = dir.join("half");
    let o = jounce(&[
        "steady",
        "--preset",
        "half-car",
        "--freq-hz",
        "1.5",
        "--amplitude",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["stable"], true, "{v}");
    let stats = std::fs::read_to_string(out.join("statistics.csv")).unwrap();
    assert!(stats.starts_with(
        "name,unit,mean,rms_alternating,half_peak_to_peak,min,max,h1_amp,h1_phase_deg,h2_amp,"
    ));
    assert!(stats.contains("\nfront_damper.force,N,"), "{stats}");
    assert!(stats.contains("\nbody.pitch,rad,"), "{stats}");
    assert!(stats.contains("\nbody.z.acc,m/s^2,"), "{stats}");
    let floquet = std::fs::read_to_string(out.join("floquet.csv")).unwrap();
    assert_eq!(floquet.lines().count(), 1 + 8);
    // The paper's car: over a period the body's and the wheel's mean accelerations vanish, so
    // the mean suspension force (spring + damper) and the mean tyre force are zero, while the
    // asymmetric damper's own mean force is not (it is balanced by the spring: Eq. 15).
    let out = dir.join("paper");
    let o = jounce(&[
        "steady",
        "--preset",
        "paper",
        "--freq-hz",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stats = std::fs::read_to_string(out.join("statistics.csv")).unwrap();
    let col = |name: &str, k: usize| -> f64 {
        let row = stats
            .lines()
            .find(|l| l.starts_with(&format!("{name},")))
            .unwrap();
        row.split(',').nth(k).unwrap().parse().unwrap()
    };
    let amp = col("damper.force", 4);
    let (spring, damper, tyre) = (
        col("spring.force", 2),
        col("damper.force", 2),
        col("tyre.force", 2),
    );
    assert!(
        damper.abs() > 0.1 * amp,
        "the asymmetric damper has a mean force"
    );
    assert!(
        (spring + damper).abs() < 1e-5 * amp,
        "suspension {spring} + {damper}"
    );
    assert!(tyre.abs() < 1e-5 * col("tyre.force", 4), "tyre {tyre}");
    let o = jounce(&[
        "steady",
        "--preset",
        "half-car",
        "--freq-hz",
        "1.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--amplitude"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The paper's car is in units of its road amplitude: its damper switches where the relative
/// velocity vanishes and it has no other breakpoint, so the response is homogeneous of degree
/// one in the amplitude. `--amplitude 0.01` gives the same switching instants and every
/// length, velocity and force scaled by 0.01 (to rounding).
#[test]
fn the_paper_car_scales_with_its_amplitude() {
    let dir = scratch("paper-amplitude");
    let run = |name: &str, extra: &[&str]| -> Vec<Vec<String>> {
        let out = dir.join(name);
        let mut args = vec!["simulate", "--freq-hz", "3", "--t-end", "1.5"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let o = jounce(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(out.join("trajectory.csv"))
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let unit = run("unit", &[]);
    let small = run("small", &["--amplitude", "0.01"]);
    assert_eq!(unit.len(), small.len());
    assert_eq!(unit[0], small[0]);
    let n = unit[0].len();
    let mut largest = 0.0f64;
    for (a, b) in unit.iter().zip(&small).skip(1) {
        let (ta, tb): (f64, f64) = (a[0].parse().unwrap(), b[0].parse().unwrap());
        assert!(
            (ta - tb).abs() <= 1e-12,
            "the grid and the switching instants: {ta} {tb}"
        );
        assert_eq!(a[n - 1], b[n - 1], "the regimes");
        for k in 1..n - 1 {
            let (x, y): (f64, f64) = (a[k].parse().unwrap(), b[k].parse().unwrap());
            largest = largest.max(x.abs());
            assert!(
                (0.01 * x - y).abs() <= 1e-12 * (1.0 + x.abs()),
                "{} {x} {y}",
                unit[0][k]
            );
        }
    }
    assert!(largest > 1.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `jounce sweep` on any model: over frequency and over a model parameter; the paper's car
/// through the generic path agrees with the paper's own sweep.
#[test]
fn sweep_runs_on_any_model_and_any_parameter() {
    let dir = scratch("model-sweep");
    let params = QuarterCarParams::paper();
    let own = jounce::paper::sweep(
        &params,
        &[1.0, 2.0, 3.0, 4.0],
        &jounce::paper::SweepOptions::default(),
        &|| {},
    )
    .unwrap();
    let generic = dir.join("generic");
    let o = jounce(&[
        "sweep",
        "--preset",
        "paper",
        "--amplitude",
        "1",
        "--f-min",
        "1",
        "--f-max",
        "4",
        "--points",
        "4",
        "--out",
        generic.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |p: &std::path::Path| -> (Vec<String>, Vec<Vec<f64>>) {
        let t = std::fs::read_to_string(p.join("sweep.csv")).unwrap();
        let mut l = t.lines();
        let h = l.next().unwrap().split(',').map(String::from).collect();
        (
            h,
            l.map(|r| r.split(',').map(|v| v.parse().unwrap()).collect())
                .collect(),
        )
    };
    let (gh, gr) = read(&generic);
    let col = |h: &[String], n: &str| {
        h.iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n} in {h:?}"))
    };
    // mean y2 = mean(body.z - wheel.z) = mean(spring.force) / k2
    let k2 = 16e3;
    assert_eq!(gr.len(), 4);
    for (l, g) in own.iter().zip(&gr) {
        let y2 = l.nonlinear(jounce::paper::Quantity::Y2);
        let (want, amp) = (y2.0, y2.2);
        let got = g[col(&gh, "mean_spring.force")] / k2;
        assert!((got - want).abs() < 1e-6 * amp, "mean y2 {got} vs {want}");
        assert_eq!(
            g[col(&gh, "events_per_period")],
            l.switches_per_period as f64
        );
        assert!(g[col(&gh, "spectral_radius")] < 1.0);
    }
    // a parameter sweep on a vehicle
    let out = dir.join("param");
    let o = jounce(&[
        "sweep",
        "--preset",
        "half-car",
        "--amplitude",
        "0.02",
        "--param",
        "elements[1].slopes[1]",
        "--from",
        "2000",
        "--to",
        "4000",
        "--points",
        "3",
        "--freq-hz",
        "1.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read(&out);
    assert_eq!(h[0], "elements[1].slopes[1]");
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[2][0], 4000.0);
    let amp = col(&h, "amp_front_damper.force");
    assert!(
        rows[0][amp] != rows[2][amp],
        "the parameter must change the result"
    );
    let bad = dir.join("bad");
    let b = bad.to_str().unwrap();
    for (args, want) in [
        (
            vec![
                "sweep",
                "--preset",
                "half-car",
                "--amplitude",
                "0.02",
                "--param",
                "elements[1].nosuch",
                "--from",
                "1",
                "--to",
                "2",
                "--freq-hz",
                "1.5",
                "--out",
                b,
            ],
            "--param",
        ),
        (
            vec![
                "sweep",
                "--preset",
                "half-car",
                "--amplitude",
                "0.02",
                "--param",
                "elements[0].stiffness",
                "--from",
                "-1",
                "--to",
                "2",
                "--freq-hz",
                "1.5",
                "--out",
                b,
            ],
            "stiffness",
        ),
        (
            vec![
                "sweep", "--preset", "half-car", "--f-min", "1", "--f-max", "2", "--out", b,
            ],
            "--amplitude",
        ),
        (
            vec![
                "sweep",
                "--preset",
                "half-car",
                "--amplitude",
                "0.02",
                "--out",
                b,
            ],
            "--f-min",
        ),
    ] {
        let o = jounce(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
        assert!(!bad.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ride_writes_metrics_spectra_and_histories() {
    let half_car_c_with = |seed: u64, out: &str, extra: &[&str]| {
        let seed = seed.to_string();
        let mut args = vec![
            "ride",
            "--preset",
            "half-car",
            "--road",
            "iso8608:C",
            "--speed",
            "20",
            "--length",
            "200",
            "--seed",
            &seed,
            "--out",
            out,
        ];
        args.extend(extra);
        jounce(&args)
    };
    let half_car_c = |seed: u64, out: &str| half_car_c_with(seed, out, &[]);
    let dir = scratch("ride");
    let d = dir.to_str().unwrap();
    let o = half_car_c(3, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["duration_s"], 10.0);
    let wk = v["metrics"]["body.acc.wk.rms"].as_f64().unwrap();
    // Class C at 20 m/s: ISO 2631-1 Annex C puts 0.5-1 m/s^2 at "fairly uncomfortable".
    assert!(wk > 0.2 && wk < 3.0, "{wk}");
    for f in [
        "metrics.csv",
        "metrics.md",
        "psd.csv",
        "psd.png",
        "psd.svg",
        "history.csv",
        "history.png",
        "history.svg",
        "columns.csv",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(metrics.starts_with("name,value,unit,description\n"));
    assert!(metrics.contains("front_tyre.dynamic_load.ratio,"));
    assert!(metrics.contains("rear_spring.travel.rms,"));
    let hist = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert!(hist.starts_with("t,body.acc,body.acc.wk,"));
    assert_eq!(hist.lines().count(), 1 + 10_001);
    // The same seed gives the same road and the same numbers; another seed does not.
    // (the one-third-octave view asked for changes no number)
    let dir2 = scratch("ride2");
    let o2 = half_car_c_with(3, dir2.to_str().unwrap(), &["--third-octave"]);
    assert_eq!(stdout(&o), stdout(&o2));
    // Each band's r.m.s. is the square root of the Welch PSD's integral over the band (the
    // PSD straight between the rows of psd.csv), integrated here on its own.
    let (ph, psd) = cells(&dir2.join("psd.csv"));
    let psd: Vec<Vec<f64>> = psd
        .iter()
        .map(|r| r.iter().map(|x| x.parse().unwrap()).collect())
        .collect();
    let (bh, bands) = cells(&dir2.join("third_octave.csv"));
    assert_eq!(
        bh[..4],
        ["band_hz", "f_centre_hz", "f_lower_hz", "f_upper_hz"]
    );
    assert_eq!(
        bh[4..],
        [format!("{}.rms", ph[1]), format!("{}.rms", ph[2])]
    );
    let mut total = 0.0;
    for b in &bands {
        let v: Vec<f64> = b.iter().map(|x| x.parse().unwrap()).collect();
        for col in [1, 2] {
            let mut ms = 0.0;
            for w in psd.windows(2) {
                let (f0, f1) = (w[0][0], w[1][0]);
                let (lo, hi) = (f0.max(v[2]), f1.min(v[3]));
                if hi > lo {
                    let p = |f: f64| w[0][col] + (w[1][col] - w[0][col]) * (f - f0) / (f1 - f0);
                    ms += 0.5 * (p(lo) + p(hi)) * (hi - lo);
                }
            }
            assert!((v[3 + col] - ms.sqrt()).abs() <= 1e-12 * ms.sqrt(), "{b:?}");
            if col == 1 {
                total += ms;
            }
        }
    }
    // 0.5 Hz and up hold nearly all of a car's acceleration on a class C road at 20 m/s.
    assert!(bands.len() > 20, "{}", bands.len());
    let var: f64 = psd
        .windows(2)
        .map(|w| 0.5 * (w[0][1] + w[1][1]) * (w[1][0] - w[0][0]))
        .sum();
    assert!(
        total <= var * (1.0 + 1e-12) && total > 0.8 * var,
        "{total} {var}"
    );
    let dir3 = scratch("ride3");
    let o3 = half_car_c(4, dir3.to_str().unwrap());
    assert_ne!(stdout(&o), stdout(&o3));
    // A measured profile from a file, and the shapes.
    let csv = dir3.join("profile.csv");
    std::fs::write(&csv, "distance_m,height_m\n0,0\n5,0\n5.5,0.03\n6,0\n40,0\n").unwrap();
    for road in [
        format!("profile:{}", csv.display()),
        "bump:0.05:0.5".into(),
        "step:0.02:3".into(),
        "ramp:0.05:1".into(),
    ] {
        let dir4 = scratch("ride4");
        let o = jounce(&[
            "ride",
            "--preset",
            "quarter-car-stops",
            "--road",
            &road,
            "--speed",
            "10",
            "--length",
            "30",
            "--out",
            dir4.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{road}: {}", stderr(&o));
        let _ = std::fs::remove_dir_all(&dir4);
    }
    for d in [&dir, &dir2, &dir3] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A ride's step budget grows with the ride: 5 km of ISO road at 20 m/s take RK45 more than
/// the integrators' default of a million steps (the run below stops at that budget when it
/// is asked for), and the ride's own default lets it finish; the error a budget ends in
/// names a flag that `ride` has.
#[test]
fn a_long_rk45_ride_finishes_within_its_default_budget_and_a_set_one_stops_it() {
    let ride = |extra: &[&str]| {
        let dir = scratch("ride-budget");
        let run = "ride --preset quarter-car-stops --road iso8608:C --speed 20 --length 5000";
        let mut args: Vec<&str> = run.split(' ').collect();
        args.extend(["--method", "rk45", "--out", dir.to_str().unwrap()]);
        args.extend(extra);
        let o = jounce(&args);
        let _ = std::fs::remove_dir_all(&dir);
        o
    };
    let o = ride(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ride(&["--max-steps", "1000000"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("step budget of 1000000 steps"), "{e}");
    assert!(e.contains("--max-steps"), "{e}");
    let help = stdout(&jounce(&["ride", "--help"]));
    assert!(help.contains("--max-steps <N>"), "{help}");
}

#[test]
fn ride_bad_input_names_the_flag_and_leaves_no_folder() {
    let missing = scratch("nope").join("missing.csv");
    let missing = format!("profile:{}", missing.display());
    for (args, needle) in [
        (
            vec!["--road", "iso8608:Z", "--speed", "20", "--length", "100"],
            "--road",
        ),
        (
            vec!["--road", "nonsense", "--speed", "20", "--length", "100"],
            "--road",
        ),
        (
            vec!["--road", "bump:0.05", "--speed", "20", "--length", "100"],
            "--road",
        ),
        (
            vec!["--road", "bump:x:1", "--speed", "20", "--length", "100"],
            "--road",
        ),
        (
            vec!["--road", "iso8608:C", "--speed", "-20", "--length", "100"],
            "--speed",
        ),
        (
            vec!["--road", "iso8608:C", "--speed", "20", "--length", "0"],
            "--length",
        ),
        (
            vec![
                "--road",
                "iso8608:C",
                "--speed",
                "20",
                "--length",
                "1e6",
                "--dt",
                "1e-6",
            ],
            "--length",
        ),
        (
            vec![
                "--road",
                "iso8608:C",
                "--speed",
                "20",
                "--length",
                "100",
                "--dx",
                "nan",
            ],
            "--dx",
        ),
        (
            vec![
                "--road",
                "iso8608:C",
                "--speed",
                "20",
                "--length",
                "100",
                "--point",
                "body.nowhere",
            ],
            "nowhere",
        ),
        (
            vec![
                "--road",
                missing.as_str(),
                "--speed",
                "20",
                "--length",
                "100",
            ],
            "missing.csv",
        ),
        (
            vec![
                "--road",
                "iso8608:C",
                "--speed",
                "20",
                "--length",
                "40000",
                "--harmonics",
                "100000",
            ],
            "harmonics x samples",
        ),
        (
            "--road iso8608:C --speed 20 --length 100 --max-steps 0"
                .split(' ')
                .collect(),
            "--max-steps",
        ),
    ] {
        let dir = scratch("ride-bad");
        let mut full = vec!["ride", "--preset", "half-car"];
        full.extend(args.iter().copied());
        full.extend(["--out", dir.to_str().unwrap()]);
        let o = jounce(&full);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(needle), "{args:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(!dir.exists(), "{args:?} left {dir:?}");
    }
}

/// `sweep --shard K/N` parts, merged in any order, give the unsharded sweep.csv byte for byte
/// (the paper's own sweep and a generic one); bad part sets are refused and leave nothing.
#[test]
fn sharded_sweeps_merge_into_the_unsharded_file() {
    let dir = scratch("shards");
    let d = |s: &str| dir.join(s).to_string_lossy().into_owned();
    let studies: [&[&str]; 2] = [
        &["sweep", "--f-min", "1", "--f-max", "9", "--points", "9"],
        &[
            "sweep",
            "--preset",
            "half-car",
            "--amplitude",
            "0.02",
            "--param",
            "bodies[0].mass",
            "--from",
            "900",
            "--to",
            "1300",
            "--freq-hz",
            "1.5",
            "--points",
            "5",
        ],
    ];
    for (s, args) in studies.iter().enumerate() {
        let whole = d(&format!("whole{s}"));
        let o = jounce(&[args, &["--out", whole.as_str()][..]].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        let n = 4;
        let mut parts = Vec::new();
        for k in [2, 4, 1, 3] {
            let p = d(&format!("s{s}-part{k}"));
            let shard = format!("{k}/{n}");
            let o = jounce(&[args, &["--shard", shard.as_str(), "--out", p.as_str()][..]].concat());
            assert!(o.status.success(), "{}", stderr(&o));
            parts.push(p);
        }
        let merged = d(&format!("merged{s}"));
        let mut m = vec!["merge", "--out", merged.as_str()];
        m.extend(parts.iter().map(String::as_str));
        let o = jounce(&m);
        assert!(o.status.success(), "{}", stderr(&o));
        let a = std::fs::read(PathBuf::from(&whole).join("sweep.csv")).unwrap();
        let b = std::fs::read(PathBuf::from(&merged).join("sweep.csv")).unwrap();
        assert_eq!(a, b, "merged parts differ from the unsharded sweep");
        // three of four parts: refused, naming the missing one; nothing written
        let bad = d(&format!("bad{s}"));
        let mut m = vec!["merge", "--out", bad.as_str()];
        m.extend(parts[..3].iter().map(String::as_str));
        let o = jounce(&m);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("missing: 3"), "{}", stderr(&o));
        assert!(!PathBuf::from(&bad).exists());
    }
    // parts of the two studies do not mix
    let mixed = d("mixed");
    let (p0, p1, p2, p3) = (d("s0-part1"), d("s1-part2"), d("s0-part3"), d("s0-part4"));
    let o = jounce(&["merge", "--out", &mixed, &p0, &p1, &p2, &p3]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("another study"), "{}", stderr(&o));
    // altered parts are refused: a value scaled by 1.5, two rows swapped, a relabelled
    // version (each on a fresh copy of study 0's parts; the header and row counts still hold)
    let copy = |tag: &str| -> Vec<String> {
        (1..=4)
            .map(|k| {
                let from = PathBuf::from(d(&format!("s0-part{k}")));
                let to = PathBuf::from(d(&format!("{tag}-part{k}")));
                std::fs::create_dir_all(&to).unwrap();
                for f in ["sweep.csv", "shard.json"] {
                    std::fs::copy(from.join(f), to.join(f)).unwrap();
                }
                to.display().to_string()
            })
            .collect()
    };
    let edit = |part: &str, file: &str, f: &dyn Fn(String) -> String| {
        let path = PathBuf::from(part).join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let new = f(text.clone());
        assert_ne!(new, text);
        std::fs::write(&path, new).unwrap();
    };
    let scale = |text: String| {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut cells: Vec<String> = lines[1].split(',').map(String::from).collect();
        let c = (1..cells.len())
            .find(|&c| cells[c].parse::<f64>().is_ok_and(|v| v != 0.0))
            .unwrap();
        let v: f64 = cells[c].parse().unwrap();
        cells[c] = format!("{}", v * 1.5);
        lines[1] = cells.join(",");
        lines.join("\n") + "\n"
    };
    let swap = |text: String| {
        let mut lines: Vec<&str> = text.lines().collect();
        lines.swap(1, 2);
        lines.join("\n") + "\n"
    };
    let relabel = |text: String| {
        text.replace(
            &format!("\"jounce\": \"{}\"", env!("CARGO_PKG_VERSION")),
            "\"jounce\": \"0.0.1\"",
        )
    };
    let pad = |text: String| text + &" ".repeat(70_000);
    for (tag, file, f, why) in [
        (
            "scaled",
            "sweep.csv",
            &scale as &dyn Fn(String) -> String,
            "altered",
        ),
        ("swapped", "sweep.csv", &swap, "altered"),
        ("relabelled", "shard.json", &relabel, "jounce 0.0.1"),
        // valid JSON padded past the manifest's cap is refused by its size, not cut and
        // then misread
        ("padded", "shard.json", &pad, "at most 65536 bytes are read"),
    ] {
        let parts = copy(tag);
        edit(&parts[2], file, f);
        let out = d(&format!("{tag}-merged"));
        let mut m = vec!["merge", "--out", out.as_str()];
        m.extend(parts.iter().map(String::as_str));
        let o = jounce(&m);
        assert_eq!(o.status.code(), Some(1), "{tag}: {}", stderr(&o));
        assert!(stderr(&o).contains(why), "{tag}: {}", stderr(&o));
        assert!(!PathBuf::from(&out).exists());
    }
    let o = jounce(&[
        "sweep",
        "--f-min",
        "1",
        "--f-max",
        "2",
        "--points",
        "3",
        "--shard",
        "0/3",
        "--out",
        &d("x"),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--shard"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The numeric columns of a CSV file: header, then per column its values (text columns give
/// NaN).
fn numeric_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); header.len()];
    for line in lines {
        for (c, v) in line.split(',').enumerate().take(header.len()) {
            cols[c].push(v.parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    (header, cols)
}

/// `--method rk45` really runs Dopri5 in `sweep`, `steady`, `ride` and `study`: every file
/// differs from the exact integrator's in its last digits and agrees to Dopri5's tolerance
/// (rtol 1e-10: every value within 1e-8 of its variable's size), steady's one period and
/// force-velocity loops included (worst measured: 2.2e-9 in period.csv, 2.4e-11 in
/// study.csv).
#[test]
fn method_rk45_is_honoured_by_sweep_steady_ride_and_study() {
    let cases: [(&str, Vec<&str>, Vec<&str>); 4] = [
        (
            "sweep",
            vec![
                "--preset",
                "quarter-car-stops",
                "--amplitude",
                "0.03",
                "--f-min",
                "1",
                "--f-max",
                "3",
                "--points",
                "5",
            ],
            vec!["sweep.csv"],
        ),
        (
            "steady",
            vec![
                "--preset",
                "half-car",
                "--amplitude",
                "0.02",
                "--freq-hz",
                "1.5",
            ],
            vec!["statistics.csv", "period.csv", "loops.csv"],
        ),
        (
            "ride",
            vec![
                "--preset",
                "half-car",
                "--road",
                "bump:0.05:0.5",
                "--speed",
                "15",
                "--length",
                "20",
            ],
            vec!["metrics.csv"],
        ),
        (
            "study",
            vec![
                "--preset",
                "quarter-car-stops",
                "--road",
                "iso8608:C",
                "--speed",
                "20",
                "--length",
                "100",
                "--seeds",
                "1..2",
                "--grid",
                "damper.slopes[0]=1000,2000",
            ],
            vec!["study.csv"],
        ),
    ];
    for (cmd, args, names) in cases {
        let mut files = Vec::new();
        for method in ["exact", "rk45"] {
            let dir = scratch(&format!("{cmd}-{method}"));
            let mut a = vec![cmd];
            a.extend(&args);
            a.extend(["--method", method, "--out", dir.to_str().unwrap()]);
            let o = jounce(&a);
            assert!(o.status.success(), "{cmd} {method}: {}", stderr(&o));
            if cmd != "sweep" {
                assert!(stdout(&o).contains(&format!("\"method\":\"{method}\"")));
            }
            files.push(dir);
        }
        for file in names {
            let (a, b) = (files[0].join(file), files[1].join(file));
            assert_ne!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{cmd} {file}: rk45 wrote the exact integrator's bytes"
            );
            let (ha, ca) = numeric_csv(&a);
            let (hb, cb) = numeric_csv(&b);
            assert_eq!(ha, hb);
            // Each value against the size of its variable: a sweep's `mean_X`, `rms_X` and
            // `amp_X` columns together, a statistics row (one variable) together, a metric by
            // itself; quantities zero in exact arithmetic (a mean velocity) are rounding noise
            // of that size.
            let rows = ca[0].len();
            let variable = |name: &str| -> String {
                match file {
                    "sweep.csv" => name
                        .split_once('_')
                        .map_or(name.to_string(), |(_, v)| v.to_string()),
                    "study.csv" => name
                        .trim_end_matches(".mean")
                        .trim_end_matches(".std")
                        .to_string(),
                    _ => name.to_string(),
                }
            };
            let mut worst: f64 = 0.0;
            for r in 0..rows {
                for (c, name) in ha.iter().enumerate() {
                    let (p, q) = (ca[c][r], cb[c][r]);
                    if name == "periods" || p.is_nan() {
                        continue;
                    }
                    // A harmonic is compared as the complex amplitude hk_amp e^{i hk_phase}: the
                    // phase of a vanishing harmonic is rounding noise.
                    if let Some(k) = name.strip_suffix("_phase_deg") {
                        // (a harmonic too small for a phase in either run: its amplitude
                        // column is compared)
                        if q.is_nan() {
                            continue;
                        }
                        let amp = ha.iter().position(|n| *n == format!("{k}_amp")).unwrap();
                        let z = |a: f64, deg: f64| {
                            let r = deg.to_radians();
                            (a * r.cos(), a * r.sin())
                        };
                        let (za, zb) = (z(ca[amp][r], p), z(cb[amp][r], q));
                        let scale = ca[amp][r].max(cb[amp][r]).max(1e-300);
                        let row = ca
                            .iter()
                            .zip(ha.iter())
                            .filter(|(_, n)| {
                                n.ends_with("_amp") || n.as_str() == "half_peak_to_peak"
                            })
                            .map(|(col, _)| col[r].abs())
                            .fold(scale, f64::max);
                        worst = worst.max((za.0 - zb.0).hypot(za.1 - zb.1) / row);
                        continue;
                    }
                    let scale = match file {
                        "sweep.csv" | "study.csv" | "period.csv" | "loops.csv" => ha
                            .iter()
                            .enumerate()
                            .filter(|(_, n)| variable(n) == variable(name))
                            .flat_map(|(k, _)| ca[k].iter())
                            .fold(1e-300f64, |m, v| m.max(v.abs())),
                        "statistics.csv" => ca
                            .iter()
                            .zip(ha.iter())
                            .filter(|(_, n)| !n.ends_with("_phase_deg"))
                            .map(|(col, _)| col[r])
                            .filter(|v| !v.is_nan())
                            .fold(1e-300f64, |m, v| m.max(v.abs())),
                        _ => p.abs().max(1e-300),
                    };
                    if p != q {
                        worst = worst.max((p - q).abs() / scale);
                    }
                }
            }
            assert!(
                worst < 1e-8,
                "{cmd} {file}: rk45 and exact differ by {worst:e}"
            );
            println!("{cmd} {file}: worst relative difference {worst:e}");
        }
        for d in files {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

/// `jounce frf` on the symmetric full car under the same road at every wheel: the roll is
/// rounding, so frf.csv has its magnitudes and `NaN` for its phases, and its Bode figure's
/// title says that it has no phase; the heave keeps its phases and says nothing of rounding.
#[test]
fn frf_says_where_a_response_is_rounding_and_has_no_phase() {
    let dir = scratch("frf-rounding");
    let out = dir.join("out");
    let o = jounce(&[
        "frf",
        "--preset",
        "full-car",
        "--outputs",
        "body.roll,body.z",
        "--f-min",
        "1",
        "--f-max",
        "10",
        "--points",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("frf.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "f_hz,body.roll.mag,body.roll.phase_deg,body.z.mag,body.z.phase_deg"
    );
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let mag: f64 = cells[1].parse().unwrap();
        assert!(mag < 1e-12, "{line}");
        assert_eq!(cells[2], "NaN", "{line}");
        let phase: f64 = cells[4].parse().unwrap();
        assert!(
            phase.is_finite() && cells[3].parse::<f64>().unwrap() > 1e-3,
            "{line}"
        );
    }
    let roll = std::fs::read_to_string(out.join("bode_body_roll.svg")).unwrap();
    assert!(
        roll.contains("(rounding at every frequency: no phase)"),
        "roll figure"
    );
    let z = std::fs::read_to_string(out.join("bode_body_z.svg")).unwrap();
    assert!(!z.contains("rounding"), "heave figure");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `jounce frf` writes frf.csv with the documented columns and units, the numbers of
/// `study::frf` bit for bit, rms.csv on a road, and a Bode figure per output whose SVG holds
/// its title as text; errors name the flag.
#[test]
fn frf_writes_the_documented_table_and_a_bode_figure_per_output() {
    let dir = scratch("frf");
    let out = dir.join("out");
    let o = jounce(&[
        "frf",
        "--preset",
        "half-car",
        "--outputs",
        "body.z.acc,front_damper.travel,rear_tyre.force",
        "--f-min",
        "0.5",
        "--f-max",
        "25",
        "--points",
        "50",
        "--road",
        "iso8608:C",
        "--third-octave",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("rms body.z.acc = "), "{}", stdout(&o));
    let text = std::fs::read_to_string(out.join("frf.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "f_hz",
            "body.z.acc.mag",
            "body.z.acc.phase_deg",
            "front_damper.travel.mag",
            "front_damper.travel.phase_deg",
            "rear_tyre.force.mag",
            "rear_tyre.force.phase_deg",
            "body.z.acc.psd",
            "front_damper.travel.psd",
            "rear_tyre.force.psd"
        ]
    );
    let docs = std::fs::read_to_string(out.join("columns.csv")).unwrap();
    let documented: Vec<&str> = docs
        .lines()
        .filter_map(|l| l.strip_prefix("frf.csv,"))
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(header, documented);
    assert!(docs.contains("frf.csv,body.z.acc.mag,(m/s^2)/m,"), "{docs}");
    assert!(
        docs.contains("frf.csv,front_damper.travel.mag,m/m,"),
        "{docs}"
    );
    assert!(
        docs.contains("frf.csv,rear_tyre.force.psd,N^2/Hz,"),
        "{docs}"
    );
    assert!(
        docs.contains("frf.csv,body.z.acc.psd,(m/s^2)^2/Hz,"),
        "{docs}"
    );
    let model = jounce::study::ModelSource::preset("half-car").unwrap();
    let want = jounce::study::frf::frf(
        &model,
        &jounce::study::frf::FrfRequest {
            outputs: vec![
                "body.z.acc".into(),
                "front_damper.travel".into(),
                "rear_tyre.force".into(),
            ],
            f_min: 0.5,
            f_max: 25.0,
            points: 50,
            regime: "nominal".into(),
            road: Some("iso8608:C".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows, want.rows());
    let rms = std::fs::read_to_string(out.join("rms.csv")).unwrap();
    assert!(rms.starts_with("output,rms,unit\nbody.z.acc,"), "{rms}");
    for stem in ["body_z_acc", "front_damper_travel", "rear_tyre_force"] {
        let png = std::fs::metadata(out.join(format!("bode_{stem}.png"))).unwrap();
        assert!(png.len() > 10_000, "{stem}.png");
        let svg = std::fs::read_to_string(out.join(format!("bode_{stem}.svg"))).unwrap();
        assert!(svg.contains("half-car: "), "{stem}.svg title");
        assert!(svg.contains("per metre of road height"), "{stem}.svg title");
        assert!(svg.contains("phase [deg]"), "{stem}.svg axis");
    }
    // The one-third-octave view: the whole bands inside 0.5..25 Hz (IEC 61260-1 base ten,
    // ISO 266 nominal centres), each output's r.m.s. the square root of its PSD's integral
    // over the band, the PSD taken straight between the rows of frf.csv.
    let (bh, bands) = cells(&out.join("third_octave.csv"));
    assert_eq!(
        bh,
        [
            "band_hz",
            "f_centre_hz",
            "f_lower_hz",
            "f_upper_hz",
            "body.z.acc.rms",
            "front_damper.travel.rms",
            "rear_tyre.force.rms"
        ]
    );
    let nominal: Vec<f64> = bands.iter().map(|b| b[0].parse().unwrap()).collect();
    assert_eq!(
        nominal,
        [
            0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0
        ]
    );
    let integral = |col: usize, a: f64, b: f64| -> f64 {
        let mut sum = 0.0;
        for w in rows.windows(2) {
            let (f0, f1, p0, p1) = (w[0][0], w[1][0], w[0][col], w[1][col]);
            let (lo, hi) = (f0.max(a), f1.min(b));
            if hi > lo {
                let p = |f: f64| p0 + (p1 - p0) * (f - f0) / (f1 - f0);
                sum += 0.5 * (p(lo) + p(hi)) * (hi - lo);
            }
        }
        sum
    };
    for (k, b) in bands.iter().enumerate() {
        let v: Vec<f64> = b.iter().map(|x| x.parse().unwrap()).collect();
        let n = -32.0 + k as f64;
        assert!((v[1] - 1000.0 * 10f64.powf(n / 10.0)).abs() < 1e-12 * v[1]);
        assert!((v[2] * 10f64.powf(0.05) - v[1]).abs() < 1e-12 * v[1]);
        assert!((v[3] / 10f64.powf(0.05) - v[1]).abs() < 1e-12 * v[1]);
        for o in 0..3 {
            let want = integral(7 + o, v[2], v[3]).sqrt();
            assert!(
                (v[4 + o] - want).abs() <= 1e-12 * want,
                "band {k} output {o}"
            );
        }
    }
    let docs = std::fs::read_to_string(out.join("columns.csv")).unwrap();
    assert_eq!(docs.matches("\nthird_octave.csv,").count(), 7, "{docs}");
    let svg = std::fs::read_to_string(out.join("third_octave.svg")).unwrap();
    assert!(svg.contains("One-third-octave band r.m.s.: half-car on ISO 8608 class C"));
    assert!(svg.contains("front damper travel [m]"), "legend");
    let svg = std::fs::read_to_string(out.join("psd_body_z_acc.svg")).unwrap();
    assert!(
        svg.contains("PSD of body z acceleration: half-car on ISO 8608 class C"),
        "psd title"
    );
    for (args, flag) in [
        (
            vec!["--outputs", "body.z", "--third-octave"],
            "--third-octave",
        ),
        (vec!["--outputs", "nope"], "--outputs"),
        (
            vec!["--outputs", "body.z", "--regime", "equivalent"],
            "--amplitude",
        ),
        (vec!["--outputs", "body.z", "--track", "middle"], "--track"),
        (vec!["--outputs", "body.z", "--road", "iso8608:Z"], "class"),
    ] {
        let mut a = vec![
            "frf", "--preset", "half-car", "--f-min", "1", "--f-max", "10",
        ];
        a.extend(args);
        let bad = dir.join("bad");
        a.extend(["--out", bad.to_str().unwrap()]);
        let o = jounce(&a);
        assert!(!o.status.success());
        assert!(stderr(&o).contains(flag), "{flag}: {}", stderr(&o));
        assert!(!bad.exists(), "nothing is written on an error");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The figures say what ran: the ride's give the model, road, speed, length and seed (text
/// in the SVG) and its PSD is on log-log axes; an unsharded sweep draws its amplitudes with
/// the unstable orbits marked.
#[test]
fn figures_say_what_ran() {
    let dir = scratch("figures");
    let ride = dir.join("ride");
    let o = jounce(&[
        "ride",
        "--preset",
        "quarter-car-stops",
        "--road",
        "iso8608:D",
        "--speed",
        "15",
        "--length",
        "150",
        "--seed",
        "7",
        "--out",
        ride.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let what = "quarter-car-stops on iso8608:D at 15 m/s over 150 m (seed 7)";
    for f in ["history.svg", "psd.svg"] {
        let svg = std::fs::read_to_string(ride.join(f)).unwrap();
        assert!(svg.contains(what), "{f} title");
    }
    let psd = std::fs::read_to_string(ride.join("psd.svg")).unwrap();
    assert!(psd.contains("\n1e-"), "log axis ticks");
    let sweep = dir.join("sweep");
    let o = jounce(&[
        "sweep",
        "--preset",
        "quarter-car-stops",
        "--amplitude",
        "0.02",
        "--f-min",
        "8",
        "--f-max",
        "12",
        "--points",
        "21",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("unstable orbits"), "{}", stderr(&o));
    let svg = std::fs::read_to_string(sweep.join("sweep.svg")).unwrap();
    assert!(svg.contains(
        "quarter-car-stops: steady-state amplitude over frequency, road amplitude 0.02 m"
    ));
    assert!(svg.contains("unstable orbit (not reached)"));
    assert!(svg.contains("wheel displacement [m]"));
    assert!(std::fs::metadata(sweep.join("sweep.png")).unwrap().len() > 10_000);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A CSV file as its header and its rows of cells.
fn cells(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn a_study_row_is_the_plain_rides_of_the_model_with_the_values_written_in() {
    let dir = scratch("study");
    let out = dir.join("study");
    let run_study = |grid: &str, out: &std::path::Path| {
        let o = jounce(&[
            "study",
            "--preset",
            "half-car",
            "--road",
            "iso8608:C",
            "--length",
            "200",
            "--speed",
            "15,25",
            "--seeds",
            "4..5",
            "--grid",
            grid,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run_study("front_damper.slopes[0]=900:1500:2", &out);
    let (header, rows) = cells(&out.join("study.csv"));
    assert_eq!(header[..2], ["front_damper.slopes[0]", "speed_m_s"]);
    assert_eq!(rows.len(), 4, "two values times two speeds");
    // the first axis slowest, the speed fastest
    let keys: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str()))
        .collect();
    assert_eq!(
        keys,
        [
            ("900.0", "15.0"),
            ("900.0", "25.0"),
            ("1500.0", "15.0"),
            ("1500.0", "25.0")
        ]
    );
    // Every column documented with a unit, in order.
    let docs = std::fs::read_to_string(out.join("columns.csv")).unwrap();
    let documented: Vec<&str> = docs
        .lines()
        .filter_map(|l| l.strip_prefix("study.csv,"))
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(header, documented);
    assert!(
        docs.contains("study.csv,body.acc.wk.rms.mean,m/s^2,"),
        "{docs}"
    );
    // The last row by hand: the preset's file with the front damper's first slope written
    // in, one `jounce ride` per seed, then the mean and the sample standard deviation.
    let toml = stdout(&jounce(&["preset", "half-car"]));
    assert_eq!(toml.matches("slopes = [1200.0, 3000.0]").count(), 1);
    let edited = toml.replace("slopes = [1200.0, 3000.0]", "slopes = [1500.0, 3000.0]");
    let model = dir.join("edited.toml");
    std::fs::write(&model, edited).unwrap();
    let mut per_seed: Vec<Vec<(String, f64)>> = Vec::new();
    for seed in ["4", "5"] {
        let ride = dir.join(format!("ride{seed}"));
        let o = jounce(&[
            "ride",
            "--model",
            model.to_str().unwrap(),
            "--road",
            "iso8608:C",
            "--length",
            "200",
            "--speed",
            "25",
            "--seed",
            seed,
            "--out",
            ride.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let (_, m) = cells(&ride.join("metrics.csv"));
        per_seed.push(
            m.iter()
                .map(|r| (r[0].clone(), r[1].parse::<f64>().unwrap()))
                .collect(),
        );
    }
    let row = &rows[3];
    assert_eq!(header.len(), 2 + 2 * per_seed[0].len());
    for (k, (name, a)) in per_seed[0].iter().enumerate() {
        let b = per_seed[1][k].1;
        let mean = (a + b) / 2.0;
        let std = (((a - mean) * (a - mean) + (b - mean) * (b - mean)) / 1.0).sqrt();
        assert_eq!(header[2 + 2 * k], format!("{name}.mean"));
        let got_mean: f64 = row[2 + 2 * k].parse().unwrap();
        let got_std: f64 = row[3 + 2 * k].parse().unwrap();
        assert_eq!(got_mean.to_bits(), mean.to_bits(), "{name}.mean");
        assert_eq!(got_std.to_bits(), std.to_bits(), "{name}.std");
    }
    // The seeds matter on a random road (the spread is not zero).
    let wk = header
        .iter()
        .position(|h| h == "body.acc.wk.rms.std")
        .unwrap();
    assert!(row[wk].parse::<f64>().unwrap() > 0.0);
    // The field by its index path gives the very file.
    let by_index = dir.join("by-index");
    run_study("elements[1].slopes[0]=900,1500", &by_index);
    let a = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let b = std::fs::read_to_string(by_index.join("study.csv")).unwrap();
    assert_eq!(
        a.split_once('\n').unwrap().1,
        b.split_once('\n').unwrap().1,
        "rows by name and by index"
    );
    // The carpet figure says what ran.
    let svg = std::fs::read_to_string(out.join("carpet.svg")).unwrap();
    for want in [
        "Comfort vs road holding: half-car on iso8608:C, 200 m, 2 seed(s)",
        "front tyre dynamic load ratio, mean [-]; each line runs along front_damper.slopes[0]",
        "body Wk-weighted r.m.s. acceleration, mean [m/s^2]",
        "15 m/s",
        "25 m/s",
    ] {
        assert!(svg.contains(want), "{want}");
    }
    assert!(std::fs::metadata(out.join("carpet.png")).unwrap().len() > 10_000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_study_with_right_hand_seeds_is_the_plain_rides_with_right_seed() {
    // The full car's right-hand tracks in paths of their own: study row = the mean and the
    // sample standard deviation of `ride --seed S --right-seed R` over the pairs, bit for bit.
    let dir = scratch("study-right");
    let out = dir.join("study");
    let base = [
        "--preset",
        "full-car",
        "--road",
        "iso8608:C",
        "--length",
        "60",
        "--speed",
        "20",
    ];
    let mut args = vec!["study"];
    args.extend(base);
    args.extend(["--seeds", "4,5", "--right-seeds", "9..10", "--out"]);
    args.push(out.to_str().unwrap());
    let o = jounce(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = cells(&out.join("study.csv"));
    assert_eq!(rows.len(), 1);
    let mut per_seed: Vec<Vec<f64>> = Vec::new();
    for (seed, right) in [("4", "9"), ("5", "10")] {
        let ride = dir.join(format!("ride{seed}"));
        let mut args = vec!["ride"];
        args.extend(base);
        args.extend(["--seed", seed, "--right-seed", right, "--out"]);
        args.push(ride.to_str().unwrap());
        let o = jounce(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let (_, m) = cells(&ride.join("metrics.csv"));
        per_seed.push(m.iter().map(|r| r[1].parse::<f64>().unwrap()).collect());
    }
    assert_eq!(header.len(), 1 + 2 * per_seed[0].len());
    for k in 0..per_seed[0].len() {
        let (a, b) = (per_seed[0][k], per_seed[1][k]);
        let mean = (a + b) / 2.0;
        let std = ((a - mean) * (a - mean) + (b - mean) * (b - mean)).sqrt();
        let got: f64 = rows[0][1 + 2 * k].parse().unwrap();
        let got_std: f64 = rows[0][2 + 2 * k].parse().unwrap();
        assert_eq!(got.to_bits(), mean.to_bits(), "{}", header[1 + 2 * k]);
        assert_eq!(got_std.to_bits(), std.to_bits(), "{}", header[2 + 2 * k]);
    }
    // The right-hand paths change the roll response: the same seeds in one path differ.
    let same = dir.join("same");
    let mut args = vec!["study"];
    args.extend(base);
    args.extend(["--seeds", "4,5", "--out"]);
    args.push(same.to_str().unwrap());
    assert!(jounce(&args).status.success());
    let (h2, r2) = cells(&same.join("study.csv"));
    assert_eq!(h2, header);
    assert_ne!(r2[0], rows[0]);
    // One right-hand seed per seed, a random road and a right-hand track, said of the flag.
    for (preset, road, left, seeds, want) in [
        ("full-car", "iso8608:C", "4,5", "9", "`--right-seeds`"),
        ("full-car", "bump:0.05:0.5", "4", "9", "random road"),
        (
            "half-car",
            "iso8608:C",
            "4,5",
            "9,10",
            "no track whose name contains `right`",
        ),
        ("full-car", "iso8608:C", "4,5", "9,9", "given twice"),
    ] {
        let bad = dir.join("bad");
        let o = jounce(&[
            "study",
            "--preset",
            preset,
            "--road",
            road,
            "--length",
            "60",
            "--speed",
            "20",
            "--seeds",
            left,
            "--right-seeds",
            seeds,
            "--out",
            bad.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{seeds}");
        let e = stderr(&o);
        assert!(e.contains("--right-seeds") && e.contains(want), "{e}");
        assert!(!bad.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn study_flags_are_checked_and_errors_name_them() {
    let dir = scratch("study-bad");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    for (extra, want) in [
        (
            vec!["--road", "iso8608:C", "--grid", "damper.slopes[0]=1,2"],
            "invalid option `--grid` = damper.slopes[0]: the model has no body, element or track of this name",
        ),
        (
            vec![
                "--road",
                "iso8608:C",
                "--grid",
                "front_damper.slopes[0]=1:2",
            ],
            "`--grid`",
        ),
        (
            vec!["--road", "iso8608:C", "--grid", "body.mass=-5,300"],
            "body.mass = -5",
        ),
        (
            vec!["--road", "bump:0.05:0.5", "--seeds", "1..3"],
            "invalid option `--seeds`",
        ),
        (vec!["--road", "iso8608:C", "--seeds", "3..1"], "`--seeds`"),
        (
            vec!["--road", "iso8608:C", "--grid", "gravity=9.81,0"],
            "at gravity = 0, speed 20 m/s (point 2 of 2): invalid model: `grid`: this point's ride reports other metrics",
        ),
        (
            vec![
                "--road",
                "iso8608:C",
                "--grid",
                "body.mass=1:2:400",
                "--grid",
                "front_spring.stiffness=1:2:400",
            ],
            "at most 100000 rides",
        ),
    ] {
        let mut args = vec![
            "study", "--preset", "half-car", "--length", "100", "--speed", "20", "--out", o,
        ];
        args.extend(extra);
        let r = jounce(&args);
        assert!(!r.status.success(), "{args:?}");
        assert!(stderr(&r).contains(want), "{args:?}: {}", stderr(&r));
        assert!(!out.exists(), "nothing written on an error");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_param_takes_a_field_by_name_as_by_index() {
    let dir = scratch("param-name");
    let run = |param: &str, out: &std::path::Path| {
        let o = jounce(&[
            "sweep",
            "--preset",
            "half-car",
            "--amplitude",
            "0.02",
            "--param",
            param,
            "--from",
            "2000",
            "--to",
            "4000",
            "--points",
            "3",
            "--freq-hz",
            "1.5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{param}: {}", stderr(&o));
        std::fs::read_to_string(out.join("sweep.csv")).unwrap()
    };
    let by_name = run("front_damper.slopes[1]", &dir.join("a"));
    let by_index = run("elements[1].slopes[1]", &dir.join("b"));
    assert!(by_name.starts_with("front_damper.slopes[1],"));
    assert_eq!(
        by_name.split_once('\n').unwrap().1,
        by_index.split_once('\n').unwrap().1
    );
    // a body by name
    let mass = run("body.mass", &dir.join("c"));
    let idx = run("bodies[0].mass", &dir.join("d"));
    assert_eq!(
        mass.split_once('\n').unwrap().1,
        idx.split_once('\n').unwrap().1
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every command's help shows units as they are typed (`[m/s]`), never the escapes of the
/// doc comments it is written in (`\[m/s\]`).
#[test]
fn help_texts_show_brackets_as_typed() {
    let top = stdout(&jounce(&["--help"]));
    let commands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .filter(|c| c != "help")
        .collect();
    assert!(commands.len() >= 12, "{commands:?}");
    assert!(commands.iter().any(|c| c == "study"));
    for c in &commands {
        let help = stdout(&jounce(&[c, "--help"]));
        assert!(!help.is_empty(), "{c}");
        assert!(
            !help.contains("\\[") && !help.contains("\\]"),
            "{c} --help shows an escaped bracket"
        );
    }
    let ride = stdout(&jounce(&["ride", "--help"]));
    assert!(ride.contains("Road length driven [m]"), "{ride}");
}

#[test]
fn study_parts_merge_into_the_unsharded_file() {
    let dir = scratch("study-shards");
    let run = |extra: &[&str], out: &std::path::Path| {
        let mut args = vec![
            "study",
            "--preset",
            "quarter-car-stops",
            "--road",
            "iso8608:D",
            "--length",
            "100",
            "--speed",
            "10,20",
            "--seeds",
            "1,7",
            "--grid",
            "damper.slopes[1]=1200:2400:3",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = jounce(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let whole = dir.join("whole");
    run(&[], &whole);
    let mut parts = Vec::new();
    for k in [2, 4, 1, 3] {
        let p = dir.join(format!("part{k}"));
        run(&["--shard", &format!("{k}/4")], &p);
        assert!(!p.join("carpet.png").exists());
        parts.push(p);
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge", "--out", merged.to_str().unwrap()];
    args.extend(parts.iter().map(|p| p.to_str().unwrap()));
    let o = jounce(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("study.csv"), "{}", stdout(&o));
    for f in ["study.csv", "columns.csv"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f}"
        );
    }
    // A sweep's part does not join a study's.
    let sweep = dir.join("sweep");
    let o = jounce(&[
        "sweep",
        "--preset",
        "quarter-car-stops",
        "--amplitude",
        "0.02",
        "--f-min",
        "1",
        "--f-max",
        "3",
        "--points",
        "4",
        "--shard",
        "1/4",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bad = dir.join("bad");
    let o = jounce(&[
        "merge",
        "--out",
        bad.to_str().unwrap(),
        sweep.to_str().unwrap(),
        parts[0].to_str().unwrap(),
        parts[2].to_str().unwrap(),
        parts[3].to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("another study"), "{}", stderr(&o));
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A command line as a shell splits it: words separated by spaces, single quotes kept
/// together (enough for the tutorial's commands).
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    let mut any = false;
    for c in line.chars() {
        match c {
            '\'' => {
                quoted = !quoted;
                any = true;
            }
            ' ' if !quoted => {
                if any {
                    words.push(std::mem::take(&mut word));
                    any = false;
                }
            }
            c => {
                word.push(c);
                any = true;
            }
        }
    }
    if any {
        words.push(word);
    }
    words
}

/// docs/tutorial.md runs as written: every `jounce` command of its shell blocks succeeds in
/// one folder, in order; what it says a command prints (`# expect:`) is in its output, and
/// the files it names (`# files:`) are written and not empty.
#[test]
fn the_tutorial_runs_as_written() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/tutorial.md")).unwrap();
    let dir = scratch("tutorial");
    std::fs::create_dir_all(&dir).unwrap();
    let (mut commands, mut expects, mut files) = (0, 0, 0);
    for block in doc.split("```sh\n").skip(1) {
        let text = block.split("```").next().unwrap().replace("\\\n", " ");
        let mut last = String::new();
        for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
            if let Some(want) = line.strip_prefix("# expect: ") {
                assert!(last.contains(want), "`{want}` not in the output:\n{last}");
                expects += 1;
            } else if let Some(list) = line.strip_prefix("# files: ") {
                for f in list.split_whitespace() {
                    let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
                    assert!(len > 0, "{f} is missing or empty");
                    files += 1;
                }
            } else {
                let (cmd, to) = match line.split_once(" > ") {
                    Some((c, f)) => (c, Some(f.trim())),
                    None => (line, None),
                };
                let words = shell_words(cmd);
                assert_eq!(words[0], "jounce", "{line}");
                let o = Command::new(env!("CARGO_BIN_EXE_jounce"))
                    .args(&words[1..])
                    .current_dir(&dir)
                    .output()
                    .unwrap();
                assert!(o.status.success(), "{line}: {}", stderr(&o));
                last = stdout(&o);
                if let Some(f) = to {
                    std::fs::write(dir.join(f), &o.stdout).unwrap();
                }
                commands += 1;
            }
        }
    }
    assert!(
        commands >= 7 && expects >= 8 && files >= 20,
        "{commands} {expects} {files}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn steady_writes_one_period_the_damper_loops_and_their_figures() {
    let dir = scratch("steady-figures");
    let out = dir.join("ss");
    let o = jounce(&[
        "steady",
        "--preset",
        "quarter-car-stops",
        "--freq-hz",
        "10",
        "--amplitude",
        "0.04",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (ph, period) = cells(&out.join("period.csv"));
    let (lh, loops) = cells(&out.join("loops.csv"));
    assert_eq!(lh, ["phase", "t", "damper.velocity", "damper.force"]);
    assert_eq!(loops.len(), period.len());
    let col = |h: &[String], n: &str| h.iter().position(|c| c == n).unwrap();
    let (bvz, wvz, df) = (
        col(&ph, "body.vz"),
        col(&ph, "wheel.vz"),
        col(&ph, "damper.force"),
    );
    for (p, l) in period.iter().zip(&loops) {
        assert_eq!(p[0], l[0]);
        assert_eq!(p[1], l[1]);
        // The damper stands between body and wheel: its extension rate is body.vz - wheel.vz.
        let v: f64 = l[2].parse().unwrap();
        let want = p[bvz].parse::<f64>().unwrap() - p[wvz].parse::<f64>().unwrap();
        assert!(
            (v - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{v} {want}"
        );
        assert_eq!(l[3], p[df]);
    }
    let docs = std::fs::read_to_string(out.join("columns.csv")).unwrap();
    assert!(docs.contains("loops.csv,damper.velocity,m/s,"), "{docs}");
    let svg = std::fs::read_to_string(out.join("period.svg")).unwrap();
    for want in [
        "One period of the steady state: quarter-car-stops at 10 Hz, road amplitude 0.04 m (an unstable orbit)",
        "a stop engaged or a wheel in the air",
        "wheel displacement [m]",
    ] {
        assert!(svg.contains(want), "{want}");
    }
    let svg = std::fs::read_to_string(out.join("loops.svg")).unwrap();
    assert!(svg.contains("Damper force against velocity over one period"));
    for f in ["period.png", "loops.png"] {
        assert!(
            std::fs::metadata(out.join(f)).unwrap().len() > 10_000,
            "{f}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_draws_the_displacements_with_the_regimes_shaded() {
    let dir = scratch("simulate-figure");
    let out = dir.join("sim");
    let o = jounce(&[
        "simulate",
        "--preset",
        "quarter-car-stops",
        "--freq-hz",
        "10",
        "--amplitude",
        "0.04",
        "--t-end",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(out.join("trajectory.svg")).unwrap();
    for want in [
        "quarter-car-stops at 10 Hz, road amplitude 0.04 m: from rest to t = 2 s",
        "body displacement [m]",
        "wheel displacement [m]",
        // the wheel leaves the road at 10 Hz and 4 cm (the events say so)
        "a stop engaged or a wheel in the air",
    ] {
        assert!(svg.contains(want), "{want}");
    }
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    assert!(events.contains("airborne"), "the test needs a lift-off");
    assert!(std::fs::metadata(out.join("trajectory.png")).unwrap().len() > 10_000);
    // a linear run has nothing to shade
    let lin = dir.join("lin");
    let o = jounce(&[
        "simulate",
        "--preset",
        "quarter-car-stops",
        "--freq-hz",
        "1",
        "--amplitude",
        "0.001",
        "--t-end",
        "2",
        "--out",
        lin.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(lin.join("trajectory.svg")).unwrap();
    assert!(!svg.contains("a stop engaged"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ride_plots_the_columns_asked_for_with_lift_off_shaded() {
    let dir = scratch("ride-plot");
    let out = dir.join("bump");
    let o = jounce(&[
        "ride",
        "--preset",
        "quarter-car-stops",
        "--road",
        "bump:0.05:0.5",
        "--speed",
        "10",
        "--length",
        "30",
        "--plot",
        "tyre.force,road,travel",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The wheel leaves the road: rows where the tyre carries exactly nothing.
    let (h, rows) = cells(&out.join("history.csv"));
    let c = h.iter().position(|n| n == "tyre.force").unwrap();
    assert!(rows.iter().any(|r| r[c].parse::<f64>().unwrap() == 0.0));
    // The travel and velocity columns against the elements' laws as the preset states them:
    // spring 22 kN/m and tyre 190 kN/m about their static loads (the tyre carrying nothing
    // exactly when its law would pull), the damper's four slopes 600/1800/4500/1500 N s/m
    // with breakpoints -0.1, 0, 0.15 m/s.
    let col = |n: &str| {
        h.iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let at = |r: &Vec<String>, n: &str| r[col(n)].parse::<f64>().unwrap();
    let (f_spring0, f_tyre0) = (at(&rows[0], "spring.force"), at(&rows[0], "tyre.force"));
    assert_eq!(at(&rows[0], "spring.travel"), 0.0);
    assert_eq!(at(&rows[0], "damper.velocity"), 0.0);
    let damper = |v: f64| -> f64 {
        if v < -0.1 {
            -180.0 + 600.0 * (v + 0.1)
        } else if v < 0.0 {
            1800.0 * v
        } else if v < 0.15 {
            4500.0 * v
        } else {
            675.0 + 1500.0 * (v - 0.15)
        }
    };
    let (mut lifted, mut fast) = (0, 0);
    for r in &rows {
        let spring = f_spring0 + 22e3 * at(r, "spring.travel");
        assert!((at(r, "spring.force") - spring).abs() <= 1e-9 * f_spring0.abs());
        let tyre = f_tyre0 + 190e3 * at(r, "tyre.travel");
        if at(r, "tyre.force") == 0.0 {
            assert!(tyre * f_tyre0 <= 0.0, "lifted off under load: {tyre}");
            lifted += 1;
        } else {
            assert!((at(r, "tyre.force") - tyre).abs() <= 1e-9 * f_tyre0.abs());
        }
        let v = at(r, "damper.velocity");
        assert!((at(r, "damper.force") - damper(v)).abs() <= 1e-9 * (1.0 + damper(v).abs()));
        fast += usize::from(!(-0.1..0.15).contains(&v));
    }
    assert!(lifted > 0 && fast > 0, "lifted {lifted}, fast {fast}");
    for (file, title) in [
        (
            "plot_tyre_force.svg",
            "tyre force: quarter-car-stops on bump:0.05:0.5",
        ),
        (
            "plot_road_road.svg",
            "road under road: quarter-car-stops on bump:0.05:0.5",
        ),
        ("plot_damper_travel.svg", "damper travel [m]"),
        ("history.svg", "Vertical acceleration: quarter-car-stops"),
    ] {
        let svg = std::fs::read_to_string(out.join(file)).unwrap();
        assert!(svg.contains(title), "{file}");
        assert!(
            svg.contains("a stop engaged or a wheel in the air"),
            "{file}"
        );
    }
    assert!(
        std::fs::metadata(out.join("plot_tyre_force.png"))
            .unwrap()
            .len()
            > 10_000
    );
    // An unknown column is refused before the run, naming the known ones.
    let bad = dir.join("bad");
    let o = jounce(&[
        "ride",
        "--preset",
        "quarter-car-stops",
        "--road",
        "bump:0.05:0.5",
        "--speed",
        "10",
        "--length",
        "30",
        "--plot",
        "tyre.stroke",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--plot tyre.stroke") && e.contains("tyre.travel"),
        "{e}"
    );
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `jounce fit-damper` on the points of quarter-car-stops' own damper: the fragment it prints
/// gives back the preset's slopes and breakpoints (to 1e-9), and put in place of the
/// preset's damper lines the model loads and runs; a missing column and a line that is not
/// a number are refused naming the flag or the line.
#[test]
fn fit_damper_writes_a_fragment_the_model_file_takes() {
    let dir = scratch("fit");
    std::fs::create_dir_all(&dir).unwrap();
    let law = |v: f64| -> f64 {
        if v < -0.1 {
            -180.0 + 600.0 * (v + 0.1)
        } else if v < 0.0 {
            1800.0 * v
        } else if v < 0.15 {
            4500.0 * v
        } else {
            675.0 + 1500.0 * (v - 0.15)
        }
    };
    let mut text = String::from("# a dynamometer\nvelocity_m_s,force_n\n");
    for k in 0..=120 {
        let v = -0.6 + 0.01 * k as f64;
        text.push_str(&format!("{v:?},{:?}\n", law(v)));
    }
    let csv = dir.join("dyno.csv");
    std::fs::write(&csv, text).unwrap();
    let c = csv.to_str().unwrap();
    let o = jounce(&["fit-damper", "--csv", c, "--slopes", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fragment = stdout(&o);
    let table: toml::Table = toml::from_str(&fragment).unwrap();
    let list = |k: &str| -> Vec<f64> {
        table[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect()
    };
    for (got, want) in list("slopes").iter().zip([600.0, 1800.0, 4500.0, 1500.0]) {
        assert!((got - want).abs() < 1e-9 * 4500.0, "{fragment}");
    }
    for (got, want) in list("breakpoints").iter().zip([-0.1, 0.0, 0.15]) {
        assert!((got - want).abs() < 1e-9, "{fragment}");
    }
    let preset = stdout(&jounce(&["preset", "quarter-car-stops"]));
    let lines = "slopes = [600.0, 1800.0, 4500.0, 1500.0]\nbreakpoints = [-0.1, 0.0, 0.15]\n";
    assert!(preset.contains(lines));
    let model = dir.join("fitted.toml");
    std::fs::write(&model, preset.replace(lines, &fragment)).unwrap();
    let run = dir.join("run");
    let o = jounce(&[
        "simulate",
        "--model",
        model.to_str().unwrap(),
        "--freq-hz",
        "1.5",
        "--amplitude",
        "0.04",
        "--t-end",
        "2",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = jounce(&[
        "fit-damper",
        "--csv",
        c,
        "--slopes",
        "2",
        "--force-column",
        "F",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--force-column `F`"), "{}", stderr(&o));
    std::fs::write(dir.join("bad.csv"), "v,f\n0.1,10\n0.2,x\n").unwrap();
    let bad = dir.join("bad.csv");
    let o = jounce(&[
        "fit-damper",
        "--csv",
        bad.to_str().unwrap(),
        "--slopes",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("line 3: the force `x` is not a number"),
        "{}",
        stderr(&o)
    );
    let o = jounce(&["fit-damper", "--csv", c, "--slopes", "40"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--slopes"), "{}", stderr(&o));
    // a force that falls with velocity is no damper's: refused naming the file's flag
    std::fs::write(
        dir.join("falls.csv"),
        "v,f\n-0.1,50\n0,0\n0.1,-50\n0.2,-100\n",
    )
    .unwrap();
    let falls = dir.join("falls.csv");
    let o = jounce(&[
        "fit-damper",
        "--csv",
        falls.to_str().unwrap(),
        "--slopes",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("invalid option `--csv` =") && stderr(&o).contains("below zero"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A damper's table given as a CSV file beside the model file is the table given as rows:
/// `simulate` writes the same bytes; a bad line of the file is refused naming the field, the
/// file and the line, and a table file given to the model's JSON (Python) is refused naming
/// the field.
#[test]
fn a_table_file_beside_the_model_is_its_rows() {
    let dir = scratch("tablefile");
    std::fs::create_dir_all(dir.join("dyno")).unwrap();
    let preset = stdout(&jounce(&["preset", "quarter-car-stops"]));
    let lines = "slopes = [600.0, 1800.0, 4500.0, 1500.0]\nbreakpoints = [-0.1, 0.0, 0.15]\n";
    assert!(preset.contains(lines));
    let rows =
        "table = [[-0.2, -240.0], [-0.1, -180.0], [0.0, 0.0], [0.15, 675.0], [0.3, 900.0]]\n";
    std::fs::write(dir.join("rows.toml"), preset.replace(lines, rows)).unwrap();
    std::fs::write(
        dir.join("file.toml"),
        preset.replace(lines, "table = \"dyno/damper.csv\"\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("dyno/damper.csv"),
        "# measured\nvelocity_m_s,force_n\n-0.2,-240.0\n-0.1,-180\n0,0\n0.15,675\n0.3,900\n",
    )
    .unwrap();
    let run = |model: &str| {
        let out = dir.join(format!("out-{model}"));
        let o = jounce(&[
            "simulate",
            "--model",
            dir.join(model).to_str().unwrap(),
            "--freq-hz",
            "1.5",
            "--amplitude",
            "0.04",
            "--t-end",
            "3",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{model}: {}", stderr(&o));
        std::fs::read(out.join("events.csv")).unwrap()
    };
    let (a, b) = (run("rows.toml"), run("file.toml"));
    assert!(a.len() > 200);
    assert_eq!(a, b);
    // The equivalent linear system takes a table's slopes as it takes slopes given (before,
    // a table damper stayed in its regime at rest, silently).
    std::fs::write(dir.join("slopes.toml"), &preset).unwrap();
    let frf = |model: &str| {
        let out = dir.join(format!("frf-{model}"));
        let o = jounce(&[
            "frf",
            "--model",
            dir.join(model).to_str().unwrap(),
            "--outputs",
            "body.z,damper.travel",
            "--f-min",
            "0.5",
            "--f-max",
            "20",
            "--regime",
            "equivalent",
            "--amplitude",
            "0.03",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{model}: {}", stderr(&o));
        std::fs::read(out.join("frf.csv")).unwrap()
    };
    let (s, r, f) = (frf("slopes.toml"), frf("rows.toml"), frf("file.toml"));
    assert!(s.len() > 1000);
    assert_eq!(s, r);
    assert_eq!(s, f);
    std::fs::write(dir.join("dyno/damper.csv"), "v,f\n-0.1,-180\n0,0,7\n").unwrap();
    let o = jounce(&["roots", "--model", dir.join("file.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(
            "`elements[1].table` (line 35): `dyno/damper.csv` line 3: `0,0,7` is not two numbers"
        ),
        "{}",
        stderr(&o)
    );
    let spec = jounce::model::vehicle::file::parse_model(
        &preset.replace(lines, "table = \"dyno/damper.csv\"\n"),
        false,
    );
    let e = spec.unwrap_err();
    assert!(
        e.contains("`elements[1].table`") && e.contains("read when its model file is loaded"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
