//! A run from rest under a harmonic road, kept in memory (the Python package's `simulate`):
//! the output grid with every state and output, the event table, and how the run ended.
//! The command line streams the same run to files instead; both check their options here.

use serde::Serialize;

use crate::events::Observer;
use crate::integrators::Method;
use crate::model::Declared;
use crate::model::Labelled;
use crate::model::vehicle::{HarmonicRoad, OnVehicle, Vehicle, with_vehicle};
use crate::model::{PiecewiseLinear, State};
use crate::{Error, Event, Ivp, Result, SaveAt, SolveOptions, Stats, StopReason, solve_method};

use super::{MAX_T_END, ModelSource, check, check_freq};

/// Most rows (grid rows and events together) a run keeps in memory unless asked otherwise.
pub const DEFAULT_MAX_MEMORY_ROWS: u64 = 5_000_000;
/// Most numbers a run keeps in memory (rows times columns): 800 MB of `f64`.
pub const MAX_MEMORY_VALUES: u64 = 100_000_000;

/// Most rows `jounce simulate` writes, trajectory.csv and events.csv together, unless told
/// otherwise (`--max-rows`).
pub const DEFAULT_MAX_ROWS: u64 = 50_000_000;

/// What a run is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct SimulateRequest {
    /// Excitation frequency \[Hz\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "HZ",
            help = "Excitation frequency [Hz]"
        )
    )]
    pub freq_hz: f64,
    /// End time \[s\].
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "S",
            help = "End time [s]"
        )
    )]
    pub t_end: f64,
    /// Output interval \[s\] (default: 1/50 of the excitation period).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "S",
            help = "Output interval of trajectory.csv [s] (default: 1/50 of the excitation period)"
        )
    )]
    pub dt: Option<f64>,
    /// Step budget (default: the integrator's).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "N",
            help = "Step budget of the run (default: 1e9 scan steps exact, 1e6 steps rk45)"
        )
    )]
    pub max_steps: Option<usize>,
    /// Most rows, grid rows and events together.
    #[cfg_attr(feature = "cli", arg(long, allow_hyphen_values = true, value_name = "N", default_value_t = DEFAULT_MAX_ROWS, help = "Most rows written, trajectory.csv and events.csv together"))]
    pub max_rows: u64,
    /// Road amplitude \[m\] (`None`: the model's default, 1 for the paper's car).
    #[cfg_attr(
        feature = "cli",
        arg(
            long,
            allow_hyphen_values = true,
            value_name = "M",
            help = "Road amplitude [m] (model files and the presets other than paper; required there)"
        )
    )]
    pub amplitude: Option<f64>,
    /// The two rows of every event (its left limit and the post-event state) among the
    /// output rows (default: yes); without them the rows are the grid's alone.
    #[cfg_attr(
        feature = "cli",
        arg(
            long = "no-event-rows",
            action = clap::ArgAction::SetFalse,
            help = "Leave the two rows of every event (its left limit and the post-event state) out of trajectory.csv: its rows are the grid's alone, every --dt (events.csv still lists every event with its state)"
        )
    )]
    pub event_rows: bool,
    /// The integrator.
    #[cfg_attr(feature = "cli", arg(skip))]
    pub method: Method,
}

/// The checked time options of a run: `(t_end, dt)`.
pub fn check_times(r: &SimulateRequest) -> Result<(f64, f64)> {
    let period = 1.0 / check_freq("freq_hz", r.freq_hz)?;
    check(
        "t_end",
        r.t_end,
        0.0,
        false,
        MAX_T_END,
        "must be finite, > 0 and at most 1e9 s",
    )?;
    let dt = match r.dt {
        Some(dt) => check(
            "dt",
            dt,
            0.0,
            false,
            r.t_end,
            "must be finite, > 0 and at most {t_end}",
        )?,
        None => period / 50.0,
    };
    if r.t_end / dt + 2.0 > r.max_rows as f64 {
        return Err(Error::InvalidOption {
            name: "dt",
            value: format!("{dt}"),
            why: "gives more trajectory rows than {max_rows}; choose a coarser {dt}, a shorter {t_end}, or raise {max_rows}",
        });
    }
    if let Some(n) = r.max_steps {
        crate::error::nonzero_count("max_steps", n)?;
    }
    Ok((r.t_end, dt))
}

/// A run held in memory.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// The model's name.
    pub model: String,
    /// The integrator's name.
    pub method: &'static str,
    /// Names of the columns of `values`: the states, then the outputs.
    pub columns: Vec<String>,
    /// Their units.
    pub units: Vec<String>,
    /// How many of `columns` are states.
    pub n_states: usize,
    /// Times of the grid rows \[s\] (at an event two rows share a time: before and after).
    pub t: Vec<f64>,
    /// The rows, row-major: `t.len()` rows of `columns.len()` numbers.
    pub values: Vec<f64>,
    /// The mode of each row.
    pub modes: Vec<String>,
    /// Event instants \[s\].
    pub event_t: Vec<f64>,
    /// What switched at each event (`+` joins simultaneous guards).
    pub event_element: Vec<String>,
    /// The mode before each event.
    pub event_from: Vec<String>,
    /// The mode after each event.
    pub event_to: Vec<String>,
    /// The state just before each event, row-major (`n_states` per event).
    pub event_states: Vec<f64>,
    /// Width of each event's final root bracket \[s\].
    pub event_bracket: Vec<f64>,
    /// Where the run ended \[s\].
    pub t_final: f64,
    /// Why it ended.
    pub stop: StopReason,
    /// Work counters.
    pub stats: Stats,
    /// The mode at the end.
    pub final_mode: String,
}

/// Collects the grid rows and events, against the row cap.
struct Collector<'a, S> {
    sys: &'a S,
    run: Run,
    rows: u64,
    max_rows: u64,
    /// The cap the caller set (`max_rows` is at most it, lower when memory bounds it).
    asked_rows: u64,
    buf: Vec<f64>,
}

/// Count one more output row against the cap `max_rows` (grid rows and events together):
/// the error once the cap is passed.
pub fn count_row(rows: &mut u64, max_rows: u64) -> Result<()> {
    *rows += 1;
    if *rows > max_rows {
        return Err(Error::InvalidOption {
            name: "max_rows",
            value: format!("{max_rows}"),
            why: "the output reached the row cap; raise {max_rows}, choose a coarser {dt} or a shorter {t_end}",
        });
    }
    Ok(())
}

impl<S> Collector<'_, S> {
    fn count(&mut self) -> Result<()> {
        if self.rows >= self.max_rows && self.max_rows < self.asked_rows {
            // The cap is memory's, not the one the caller set: say so.
            return Err(Error::InvalidOption {
                name: "dt",
                value: format!("{} rows of grid and events", self.rows + 1),
                why: "the output would exceed 1e8 numbers in memory (the events add rows to the grid); choose a coarser {dt} or a shorter {t_end}",
            });
        }
        count_row(&mut self.rows, self.max_rows)
    }
}

impl<S: Labelled<N>, const N: usize> Observer<S::Mode, N> for Collector<'_, S> {
    fn sample(&mut self, t: f64, x: &State<N>, mode: S::Mode) -> Result<()> {
        self.count()?;
        self.run.t.push(t);
        self.run.values.extend(x.iter());
        self.buf.clear();
        self.sys.outputs(mode, t, x, &mut self.buf);
        self.run.values.extend(&self.buf);
        self.run.modes.push(self.sys.mode_name(mode));
        Ok(())
    }

    fn event(&mut self, e: &Event<S::Mode, N>) -> Result<()> {
        self.count()?;
        let (what, from, to) = self.sys.event_names(&e.guards, e.mode_before, e.mode_after);
        let r = &mut self.run;
        r.event_t.push(e.t);
        r.event_element.push(what);
        r.event_from.push(from);
        r.event_to.push(to);
        r.event_states.extend(e.state_before.iter());
        r.event_bracket.push(e.bracket_width);
        Ok(())
    }
}

/// Run `sys` from `ivp` with `method` (and a step budget), handing every row of a grid of
/// spacing `dt` (with the two rows of every event when `event_rows`) and every event to
/// `obs` as they are produced; nothing else is kept.
pub fn stream<S, O, const N: usize>(
    sys: &S,
    ivp: &Ivp<S::Mode, N>,
    method: Method,
    max_steps: Option<usize>,
    dt: f64,
    event_rows: bool,
    obs: &mut O,
) -> Result<crate::Solution<S::Mode, N>>
where
    S: PiecewiseLinear<N>,
    O: Observer<S::Mode, N>,
{
    let opts = SolveOptions {
        dense: false,
        save_at: Some(SaveAt::Every(dt)),
        event_rows,
        keep_samples: false,
        keep_events: false,
        ..SolveOptions::default()
    };
    let settings = crate::MethodSettings {
        max_steps,
        ..Default::default()
    };
    solve_method(sys, method, &settings, ivp, &opts, obs)
}

/// Run `sys` from `ivp` on a grid of spacing `dt`, keeping everything in memory.
pub fn run_in_memory<S, const N: usize>(
    sys: &S,
    name: &str,
    ivp: &Ivp<S::Mode, N>,
    r: &SimulateRequest,
    dt: f64,
) -> Result<Run>
where
    S: Labelled<N> + PiecewiseLinear<N>,
{
    let mut columns = sys.state_names();
    columns.extend(sys.output_names());
    let mut units = sys.state_units();
    units.extend(sys.output_docs().into_iter().map(|d| d.0));
    let width = columns.len().max(1) as u64;
    let max_rows = r.max_rows.min(MAX_MEMORY_VALUES / width);
    if r.t_end / dt + 2.0 > max_rows as f64 {
        return Err(Error::InvalidOption {
            name: "dt",
            value: format!("{dt}"),
            why: "gives more rows than fit in memory (1e8 numbers); choose a coarser {dt} or a shorter {t_end}",
        });
    }
    let mut obs = Collector {
        sys,
        run: Run {
            model: name.to_string(),
            method: r.method.name(),
            columns,
            units,
            n_states: N,
            t: Vec::new(),
            values: Vec::new(),
            modes: Vec::new(),
            event_t: Vec::new(),
            event_element: Vec::new(),
            event_from: Vec::new(),
            event_to: Vec::new(),
            event_states: Vec::new(),
            event_bracket: Vec::new(),
            t_final: ivp.t0,
            stop: StopReason::Finished,
            stats: Stats::default(),
            final_mode: String::new(),
        },
        rows: 0,
        max_rows,
        asked_rows: r.max_rows,
        buf: Vec::new(),
    };
    let sol = stream(sys, ivp, r.method, r.max_steps, dt, r.event_rows, &mut obs)?;
    let mut run = obs.run;
    run.t_final = sol.t_final;
    run.stop = sol.stop;
    run.stats = sol.stats;
    run.final_mode = sys.mode_name(sol.mode_final);
    Ok(run)
}

/// Simulate `model` from rest as `r` asks (checked first).
pub fn simulate(model: &ModelSource, r: &SimulateRequest) -> Result<Run> {
    let (t_end, dt) = check_times(r)?;
    let road = HarmonicRoad {
        amplitude: model.amplitude(r.amplitude)?,
        freq_hz: r.freq_hz,
    };
    let spec = &model.spec;
    let job = InMemory {
        name: &spec.name,
        r,
        t_end,
        dt,
    };
    with_vehicle(spec, road, job)
}

/// [`run_in_memory`] from rest.
struct InMemory<'a> {
    name: &'a str,
    r: &'a SimulateRequest,
    t_end: f64,
    dt: f64,
}

impl OnVehicle for InMemory<'_> {
    type Output = Run;
    fn run<const N: usize, const W: usize>(self, car: Declared<Vehicle<N>, N>) -> Result<Run> {
        let ivp = car.description().ivp_at_rest(self.t_end);
        run_in_memory(&car, self.name, &ivp, self.r, self.dt)
    }
}
