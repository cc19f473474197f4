//! `jounce._jounce`: the compiled core of the Python package. Every function here is a thin
//! call into `jounce::study` (the code the command line runs), with the GIL released while
//! it computes; the Python module `jounce` wraps the results in NumPy arrays and tables.

use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::create_exception;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use jounce::Error;
use jounce::error::Spelling;
use jounce::model::vehicle::file::to_toml;
use jounce::study::ModelSource;
use jounce::study::grid::{Axis, RideStudy, STUDY_FILE};
use jounce::study::ride::{RideRequest, prepare};
use jounce::study::simulate::{DEFAULT_MAX_MEMORY_ROWS, MAX_MEMORY_VALUES, SimulateRequest};
use jounce::study::sweep::{SweepPlan, SweepRequest};

create_exception!(
    _jounce,
    JounceError,
    pyo3::exceptions::PyException,
    "An error of jounce: a failed run, a budget reached, an I/O failure."
);
create_exception!(
    _jounce,
    InvalidInputError,
    JounceError,
    "Bad input: an option out of range, an invalid model or file; the message names the keyword argument or the model field."
);

/// How often a run's caller looks for Python signals (Ctrl-C) while the run computes.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// Run `f` on a thread of its own with the GIL released, looking for Python signals every
/// 20 ms meanwhile: a `KeyboardInterrupt` (or any exception a signal handler raises) asks
/// the run to stop ([`jounce::cancel`]), waits the one step it takes to stop, and is raised.
fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> jounce::Result<T> + Send,
) -> PyResult<T> {
    let _claim = jounce::cancel::Guard::new();
    std::thread::scope(|scope| {
        let run = scope.spawn(f);
        let mut signal: Option<PyErr> = None;
        while !run.is_finished() {
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                jounce::cancel::request();
                signal = Some(e);
            }
            py.detach(|| std::thread::sleep(SIGNAL_POLL));
        }
        let result = run
            .join()
            .map_err(|_| JounceError::new_err("the run failed unexpectedly (a panic)"))?;
        match (signal, result) {
            (Some(e), _) => Err(e),
            (None, r) => r.map_err(err),
        }
    })
}

fn err(e: Error) -> PyErr {
    let msg = e.render(Spelling::Keyword);
    let mut cause = &e;
    while let Error::AtPoint { source, .. } = cause {
        cause = source;
    }
    match cause {
        Error::InvalidOption { .. }
        | Error::InvalidParameter { .. }
        | Error::InvalidModel { .. }
        | Error::Config { .. }
        | Error::Shard { .. } => InvalidInputError::new_err(msg),
        _ => JounceError::new_err(msg),
    }
}

fn model(json: &str) -> PyResult<ModelSource> {
    ModelSource::from_json(json).map_err(err)
}

fn json_value<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| JounceError::new_err(e.to_string()))
}

fn matrix(py: Python<'_>, values: Vec<f64>, cols: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let rows = values.len().checked_div(cols).unwrap_or(0);
    values.into_pyarray(py).reshape([rows, cols])
}

/// The names of the built-in models.
#[pyfunction]
fn preset_names() -> Vec<&'static str> {
    jounce::study::PRESET_NAMES.to_vec()
}

/// A built-in model, as JSON.
#[pyfunction]
fn preset(name: &str) -> PyResult<String> {
    ModelSource::preset(name)
        .and_then(|m| m.to_json())
        .map_err(err)
}

/// A model file (TOML, or JSON by a .json extension), checked, as JSON.
#[pyfunction]
fn load_model(path: PathBuf) -> PyResult<String> {
    ModelSource::load(&path)
        .and_then(|m| m.to_json())
        .map_err(err)
}

/// A quarter-car parameter file, checked, as model JSON.
#[pyfunction]
fn load_params(path: PathBuf) -> PyResult<String> {
    ModelSource::load_params(&path)
        .and_then(|m| m.to_json())
        .map_err(err)
}

/// Check a model's JSON; returns it in canonical form.
#[pyfunction]
fn check_model(json: &str) -> PyResult<String> {
    model(json)?.to_json().map_err(err)
}

/// The model as a TOML model file (the paper's car in its model-file form).
#[pyfunction]
fn model_toml(json: &str) -> PyResult<String> {
    to_toml(&model(json)?.spec).map_err(err)
}

/// The modes of vibration of a model in the regimes `regime` names, as JSON (see
/// `jounce.modes`).
#[pyfunction]
#[pyo3(signature = (model_json, regime="rest"))]
fn modes(model_json: &str, regime: &str) -> PyResult<String> {
    let report = jounce::study::modes::modes(&model(model_json)?, regime).map_err(err)?;
    serde_json::to_string(&report).map_err(|e| JounceError::new_err(e.to_string()))
}

/// Simulate from rest under a harmonic road; a dict of arrays (see `jounce.simulate`).
#[pyfunction]
#[pyo3(signature = (model_json, freq_hz, t_end, method="exact", rtol=1e-10, atol=1e-12, dt=None, max_steps=None, max_rows=DEFAULT_MAX_MEMORY_ROWS, amplitude=None, event_rows=true))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    model_json: &str,
    freq_hz: f64,
    t_end: f64,
    method: &str,
    rtol: f64,
    atol: f64,
    dt: Option<f64>,
    max_steps: Option<usize>,
    max_rows: u64,
    amplitude: Option<f64>,
    event_rows: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(model_json)?;
    let req = SimulateRequest {
        event_rows,
        freq_hz,
        t_end,
        dt,
        max_steps,
        max_rows,
        amplitude,
        method: jounce::study::method(method, rtol, atol).map_err(err)?,
    };
    let run = interruptible(py, || jounce::study::simulate::simulate(&m, &req))?;
    let d = PyDict::new(py);
    let width = run.columns.len();
    let n = run.n_states;
    d.set_item("model", &run.model)?;
    d.set_item("method", run.method)?;
    d.set_item("columns", &run.columns)?;
    d.set_item("units", &run.units)?;
    d.set_item("n_states", n)?;
    d.set_item("t_final", run.t_final)?;
    d.set_item("stop", json_value(&run.stop)?)?;
    d.set_item("stats", json_value(&run.stats)?)?;
    d.set_item("final_mode", &run.final_mode)?;
    d.set_item("modes", run.modes)?;
    d.set_item("event_element", run.event_element)?;
    d.set_item("event_from", run.event_from)?;
    d.set_item("event_to", run.event_to)?;
    d.set_item("t", run.t.into_pyarray(py))?;
    d.set_item("values", matrix(py, run.values, width)?)?;
    d.set_item("event_t", run.event_t.into_pyarray(py))?;
    d.set_item("event_states", matrix(py, run.event_states, n)?)?;
    d.set_item("event_bracket", run.event_bracket.into_pyarray(py))?;
    Ok(d)
}

/// The frequency response to the road (see `jounce.frf`).
#[pyfunction]
#[pyo3(signature = (model_json, outputs, f_min, f_max, points=200, linear=false, regime="nominal", track=None, amplitude=None, speed=None, road=None))]
#[allow(clippy::too_many_arguments)]
fn frf<'py>(
    py: Python<'py>,
    model_json: &str,
    outputs: Vec<String>,
    f_min: f64,
    f_max: f64,
    points: usize,
    linear: bool,
    regime: &str,
    track: Option<String>,
    amplitude: Option<f64>,
    speed: Option<f64>,
    road: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(model_json)?;
    let request = jounce::study::frf::FrfRequest {
        outputs,
        track,
        f_min,
        f_max,
        points,
        linear,
        regime: regime.to_string(),
        amplitude,
        speed,
        road,
    };
    let r = interruptible(py, || jounce::study::frf::frf(&m, &request))?;
    let d = PyDict::new(py);
    let columns = r.columns();
    let docs = r.column_docs();
    let rows: Vec<f64> = r.rows().into_iter().flatten().collect();
    d.set_item("model", &r.model)?;
    d.set_item("regime", &r.regime)?;
    d.set_item("input", &r.input)?;
    d.set_item(
        "units",
        docs.iter().map(|u| u.0.clone()).collect::<Vec<_>>(),
    )?;
    d.set_item("table", matrix(py, rows, columns.len())?)?;
    d.set_item("columns", columns)?;
    d.set_item(
        "outputs",
        r.outputs
            .iter()
            .map(|o| (o.name.clone(), o.unit.clone()))
            .collect::<Vec<_>>(),
    )?;
    d.set_item("rms", r.rms.clone())?;
    Ok(d)
}

/// The periodic steady state under a harmonic road (see `jounce.steady_state`).
#[pyfunction]
#[pyo3(signature = (model_json, freq_hz, amplitude=None, method="exact", rtol=1e-10, atol=1e-12))]
fn steady_state<'py>(
    py: Python<'py>,
    model_json: &str,
    freq_hz: f64,
    amplitude: Option<f64>,
    method: &str,
    rtol: f64,
    atol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(model_json)?;
    jounce::study::check_freq("freq_hz", freq_hz).map_err(err)?;
    let method = jounce::study::method(method, rtol, atol).map_err(err)?;
    let r = interruptible(py, || {
        let amplitude = m.amplitude(amplitude)?;
        jounce::study::steady::steady(
            &m.spec,
            jounce::model::vehicle::HarmonicRoad { amplitude, freq_hz },
            method,
        )
    })?;
    let d = PyDict::new(py);
    // Per name: the statistics, then the harmonics (the columns of statistics.csv).
    let stats: Vec<f64> = r
        .stats
        .iter()
        .zip(&r.harmonics)
        .flat_map(|(s, h)| s.iter().chain(h).copied())
        .collect();
    let mut stat_names: Vec<String> = jounce::study::steady::STAT_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    stat_names.extend(jounce::study::steady::harmonic_names());
    let width = stat_names.len();
    d.set_item("model", &r.model)?;
    d.set_item("freq_hz", r.freq_hz)?;
    d.set_item("amplitude", r.amplitude)?;
    d.set_item("names", &r.names)?;
    d.set_item("units", &r.units)?;
    d.set_item("stat_names", stat_names)?;
    d.set_item("stats", matrix(py, stats, width)?)?;
    d.set_item("period_t", r.period_t.clone().into_pyarray(py))?;
    let values: Vec<f64> = r.period.iter().flatten().copied().collect();
    d.set_item("period", matrix(py, values, r.names.len())?)?;
    d.set_item("period_modes", &r.period_modes)?;
    d.set_item("loops", &r.loops)?;
    let (re, im): (Vec<f64>, Vec<f64>) = r.multipliers.iter().copied().unzip();
    d.set_item("multipliers_re", re.into_pyarray(py))?;
    d.set_item("multipliers_im", im.into_pyarray(py))?;
    d.set_item("periods", r.periods)?;
    d.set_item("residual", r.residual)?;
    d.set_item("events_per_period", r.events_per_period)?;
    d.set_item("spectral_radius", r.spectral_radius)?;
    d.set_item("mode_at_phase_0", &r.mode_at_phase_0)?;
    d.set_item("method", r.method)?;
    Ok(d)
}

/// Plan a sweep, every point checked: `(plan JSON, column names, points)`.
#[pyfunction]
#[pyo3(signature = (model_json, f_min=None, f_max=None, param=None, from_=None, to=None, freq_hz=None, amplitude=None, points=100, method="exact", rtol=1e-10, atol=1e-12))]
#[allow(clippy::too_many_arguments)]
fn sweep_plan(
    py: Python<'_>,
    model_json: &str,
    f_min: Option<f64>,
    f_max: Option<f64>,
    param: Option<String>,
    from_: Option<f64>,
    to: Option<f64>,
    freq_hz: Option<f64>,
    amplitude: Option<f64>,
    points: usize,
    method: &str,
    rtol: f64,
    atol: f64,
) -> PyResult<(String, Vec<String>, usize)> {
    let m = model(model_json)?;
    let req = SweepRequest {
        f_min,
        f_max,
        param,
        from: from_,
        to,
        freq_hz,
        amplitude,
        points,
        method: jounce::study::method(method, rtol, atol).map_err(err)?,
    };
    py.detach(|| {
        let plan = SweepPlan::new(&m, &req)?;
        Ok((plan.to_json()?, plan.columns()?, plan.len()))
    })
    .map_err(err)
}

/// Rows `start..end` of a planned sweep, as a 2-d array (in parallel, GIL released).
#[pyfunction]
fn sweep_rows<'py>(
    py: Python<'py>,
    plan_json: &str,
    start: usize,
    end: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (rows, width) = interruptible(py, || -> jounce::Result<_> {
        let plan = SweepPlan::from_json(plan_json)?;
        let rows = plan.rows(start..end, &|| {})?;
        // the column count from a row; from the model only when there is none
        let width = match rows.first() {
            Some(r) => r.len(),
            None => plan.columns()?.len(),
        };
        Ok((rows, width))
    })?;
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    matrix(py, flat, width)
}

/// Write `sweep.csv` of a planned sweep from its rows: the bytes `jounce sweep` writes.
#[pyfunction]
fn write_sweep_csv(plan_json: &str, rows: Vec<Vec<f64>>, path: PathBuf) -> PyResult<()> {
    let plan = SweepPlan::from_json(plan_json).map_err(err)?;
    let width = plan.columns().map_err(err)?.len();
    if let Some(r) = rows.iter().find(|r| r.len() != width) {
        return Err(InvalidInputError::new_err(format!(
            "a row has {} values where the sweep has {width} columns",
            r.len()
        )));
    }
    plan.write_csv(&path, &rows).map_err(err)
}

/// A vehicle over a road (see `jounce.ride`).
#[pyfunction]
#[pyo3(signature = (model_json, road, speed, length, seed=1, right_seed=None, dx=0.05, interp="linear", n_min=0.011, n_max=2.83, harmonics=1000, point=None, dt=1e-3, history=true, method="exact", rtol=1e-10, atol=1e-12, settle=None, lead_in=0.0, rotational=false, max_steps=None))]
#[allow(clippy::too_many_arguments)]
fn ride<'py>(
    py: Python<'py>,
    model_json: &str,
    road: String,
    speed: f64,
    length: f64,
    seed: u64,
    right_seed: Option<u64>,
    dx: f64,
    interp: &str,
    n_min: f64,
    n_max: f64,
    harmonics: usize,
    point: Option<String>,
    dt: f64,
    history: bool,
    method: &str,
    rtol: f64,
    atol: f64,
    settle: Option<f64>,
    lead_in: f64,
    rotational: bool,
    max_steps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(model_json)?;
    let cubic = cubic(interp)?;
    let req = RideRequest {
        road,
        speed,
        length,
        seed,
        right_seed,
        dx,
        cubic,
        n_min,
        n_max,
        harmonics,
        point,
        dt,
        method: jounce::study::method(method, rtol, atol).map_err(err)?,
        settle,
        lead_in,
        rotational,
        max_steps,
    };
    let (report, names, rows, road_start) = interruptible(py, || -> jounce::Result<_> {
        let setup = prepare(&m, &req)?;
        let names = setup.history_names()?;
        let width = names.len() as u64;
        if history && (setup.t_end / req.dt + 2.0) * width as f64 > MAX_MEMORY_VALUES as f64 {
            return Err(Error::InvalidOption {
                name: "length",
                value: format!("{}", req.length),
                why: "the time history would exceed 1e8 numbers in memory; pass history=False, a coarser dt or a shorter road",
            });
        }
        let mut rows: Vec<f64> = Vec::new();
        let report = if history {
            let mut sink = |row: &[f64]| -> jounce::Result<()> {
                rows.extend_from_slice(row);
                Ok(())
            };
            setup.run(Some(&mut sink))?
        } else {
            setup.run(None)?
        };
        Ok((report, names, rows, setup.road_start))
    })?;
    let d = PyDict::new(py);
    d.set_item("road_start", road_start)?;
    let metrics: Vec<(String, f64, &str, String)> = report
        .metrics
        .iter()
        .map(|x| (x.name.clone(), x.value, x.unit, x.description.clone()))
        .collect();
    d.set_item("metrics", metrics)?;
    d.set_item("events", report.events)?;
    d.set_item("method", req.method.name())?;
    d.set_item("psd_segments", report.psd_segments)?;
    d.set_item("psd_signals", report.psd_signals.clone())?;
    if let Some((f, p)) = report.psd {
        let width = p.len();
        let k = f.len();
        let mut flat = Vec::with_capacity(k * width);
        for i in 0..k {
            for s in &p {
                flat.push(s[i]);
            }
        }
        d.set_item("psd_freqs", f.into_pyarray(py))?;
        d.set_item("psd", matrix(py, flat, width)?)?;
    }
    d.set_item("history_names", names.clone())?;
    if history {
        d.set_item("history", matrix(py, rows, names.len())?)?;
    }
    Ok(d)
}

/// `interp` as a flag: `linear` (false) or `cubic` (true).
fn cubic(interp: &str) -> PyResult<bool> {
    match interp {
        "linear" => Ok(false),
        "cubic" => Ok(true),
        _ => Err(InvalidInputError::new_err(format!(
            "invalid option `interp` = {}: linear or cubic",
            jounce::error::clip(interp)
        ))),
    }
}

/// Plan a ride study, every point checked: `(plan JSON, points)` (see `jounce.study`).
#[pyfunction]
#[pyo3(signature = (model_json, road, speeds, length, seeds, axes, right_seeds=None, dx=0.05, interp="linear", n_min=0.011, n_max=2.83, harmonics=1000, point=None, dt=1e-3, method="exact", rtol=1e-10, atol=1e-12, settle=None, lead_in=0.0))]
#[allow(clippy::too_many_arguments)]
fn study_plan(
    py: Python<'_>,
    model_json: &str,
    road: String,
    speeds: Vec<f64>,
    length: f64,
    seeds: Vec<u64>,
    axes: Vec<(String, Vec<f64>)>,
    right_seeds: Option<Vec<u64>>,
    dx: f64,
    interp: &str,
    n_min: f64,
    n_max: f64,
    harmonics: usize,
    point: Option<String>,
    dt: f64,
    method: &str,
    rtol: f64,
    atol: f64,
    settle: Option<f64>,
    lead_in: f64,
) -> PyResult<(String, usize)> {
    let m = model(model_json)?;
    let req = RideRequest {
        road,
        speed: 0.0,
        length,
        seed: 1,
        right_seed: None,
        dx,
        cubic: cubic(interp)?,
        n_min,
        n_max,
        harmonics,
        point,
        dt,
        method: jounce::study::method(method, rtol, atol).map_err(err)?,
        settle,
        lead_in,
        rotational: false,
        max_steps: None,
    };
    let axes = axes
        .into_iter()
        .map(|(path, values)| Axis { path, values })
        .collect();
    py.detach(|| {
        let plan = RideStudy::new(&m, &req, axes, speeds, seeds)?;
        let plan = match right_seeds {
            Some(r) => plan.with_right_seeds(&m, r)?,
            None => plan,
        };
        Ok((plan.to_json()?, plan.len()))
    })
    .map_err(err)
}

/// A block of a study's rows: column names, units, the rows.
type StudyBlock<'py> = (Vec<String>, Vec<String>, Bound<'py, PyArray2<f64>>);

/// Rows `start..end` of a planned ride study: `(column names, units, 2-d array)` (the rides
/// in parallel, GIL released).
#[pyfunction]
fn study_rows<'py>(
    py: Python<'py>,
    plan_json: &str,
    start: usize,
    end: usize,
) -> PyResult<StudyBlock<'py>> {
    let (columns, units, rows) = interruptible(py, || -> jounce::Result<_> {
        let plan = RideStudy::from_json(plan_json)?;
        let rows = plan.rows(start..end, &|| {})?;
        let docs = plan.column_docs(&rows.metrics);
        let columns = plan.columns(&rows.metrics);
        let units = columns
            .iter()
            .map(|c| {
                docs.rows()
                    .iter()
                    .find(|r| r[0] == STUDY_FILE && r[1] == *c)
                    .map_or_else(|| "-".to_string(), |r| r[2].clone())
            })
            .collect();
        Ok((columns, units, rows.rows))
    })?;
    let width = columns.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    Ok((columns, units, matrix(py, flat, width)?))
}

/// A grid axis as `--grid` takes it (`PATH=FROM:TO:N` or `PATH=V1,V2,...`): `(path, values)`.
#[pyfunction]
fn parse_axis(text: &str) -> PyResult<(String, Vec<f64>)> {
    let a = Axis::parse(text).map_err(err)?;
    Ok((a.path, a.values))
}

/// The one-third-octave bands inside `freqs` and each PSD's mean square in them:
/// `(bands as [nominal, centre, lower, upper] in Hz, mean squares per band and PSD)`.
#[pyfunction]
fn third_octave(freqs: Vec<f64>, psds: Vec<Vec<f64>>) -> PyResult<ThirdOctave> {
    let refs: Vec<&[f64]> = psds.iter().map(Vec::as_slice).collect();
    let (bands, ms) = jounce::analysis::bands::third_octave(&freqs, &refs).map_err(err)?;
    let bands = bands
        .iter()
        .map(|b| [b.nominal_hz, b.centre_hz, b.lower_hz, b.upper_hz])
        .collect();
    Ok((bands, ms))
}

/// A damper's slopes and breakpoints fitted to the measured points `(velocity[i],
/// force[i])`, as JSON (see `jounce.fit_damper`).
#[pyfunction]
fn fit_damper(
    py: Python<'_>,
    velocity: Vec<f64>,
    force: Vec<f64>,
    slopes: usize,
) -> PyResult<String> {
    if velocity.len() != force.len() {
        return Err(InvalidInputError::new_err(format!(
            "invalid option `force`: {} forces for {} velocities; give one force per velocity",
            force.len(),
            velocity.len()
        )));
    }
    let points: Vec<[f64; 2]> = velocity.iter().zip(&force).map(|(&v, &f)| [v, f]).collect();
    let fit = py
        .detach(|| jounce::analysis::damper_fit::fit_damper(&points, slopes))
        .map_err(err)?;
    json_value(&fit)
}

/// Bands and mean squares of [`third_octave`].
type ThirdOctave = (Vec<[f64; 4]>, Vec<Vec<f64>>);

/// Seeds as `--seeds` takes them (`S`, `S1..S2`, `S1,S2,...`).
#[pyfunction]
#[pyo3(signature = (text, name="seeds"))]
fn parse_seeds(text: &str, name: &str) -> PyResult<Vec<u64>> {
    let name = if name == "right_seeds" {
        "right_seeds"
    } else {
        "seeds"
    };
    jounce::study::grid::parse_seeds(text, name).map_err(err)
}

/// The compiled core of the `jounce` Python package.
#[pymodule]
fn _jounce(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // NumPy's C API is imported here, at `import jounce`, not inside the first run (where a
    // Ctrl-C during the import surfaced as a panic).
    numpy::PyArray1::<f64>::zeros(m.py(), 0, false);
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("JounceError", m.py().get_type::<JounceError>())?;
    m.add("InvalidInputError", m.py().get_type::<InvalidInputError>())?;
    m.add_function(wrap_pyfunction!(preset_names, m)?)?;
    m.add_function(wrap_pyfunction!(preset, m)?)?;
    m.add_function(wrap_pyfunction!(load_model, m)?)?;
    m.add_function(wrap_pyfunction!(load_params, m)?)?;
    m.add_function(wrap_pyfunction!(check_model, m)?)?;
    m.add_function(wrap_pyfunction!(model_toml, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(steady_state, m)?)?;
    m.add_function(wrap_pyfunction!(frf, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_rows, m)?)?;
    m.add_function(wrap_pyfunction!(write_sweep_csv, m)?)?;
    m.add_function(wrap_pyfunction!(ride, m)?)?;
    m.add_function(wrap_pyfunction!(study_plan, m)?)?;
    m.add_function(wrap_pyfunction!(study_rows, m)?)?;
    m.add_function(wrap_pyfunction!(parse_axis, m)?)?;
    m.add_function(wrap_pyfunction!(third_octave, m)?)?;
    m.add_function(wrap_pyfunction!(fit_damper, m)?)?;
    m.add_function(wrap_pyfunction!(parse_seeds, m)?)?;
    Ok(())
}
