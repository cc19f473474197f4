"""jounce: hybrid-system simulation of piecewise-linear vehicles.

The paper's asymmetric-damper quarter car, quarter, half and full cars with multi-slope
dampers, bump stops and tyres that lift off, or any model file: simulated by the exact
Laplace-interval integrator or by Dormand-Prince RK45, with events located the same way.

The functions mirror the ``jounce`` command line (the same checks, numbers and messages; a
flag ``--freq-hz`` is the keyword ``freq_hz``, ``--from`` is ``from_``):

- :func:`simulate`: a run from rest under a harmonic road (``.t``, ``.states``, ``.events``).
- :func:`steady_state`: the periodic steady state (statistics, Floquet multipliers).
- :func:`sweep`: steady states over frequency or any model parameter; ``client=`` runs it on
  a Dask cluster, with results identical bit for bit to the local run.
- :func:`ride`: a vehicle over a road at a speed: ISO 2631-1 metrics, spectra, histories.
- :func:`ride_study`: a Monte-Carlo study of rides over random roads (seeds), local or Dask.

Every function takes the model as ``preset=NAME`` (default ``"paper"``), ``model=PATH`` (a
model file, or a :class:`Model`) or ``config=PATH`` (a quarter-car parameter file).

Tables are pandas DataFrames when pandas is installed, else :class:`Table` (a dict of NumPy
columns). Errors are :class:`JounceError` (bad input: its subclass :class:`InvalidInputError`).
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _jounce
from ._jounce import InvalidInputError, JounceError

__version__: str = _jounce.__version__

__all__ = [
    "InvalidInputError",
    "JounceError",
    "JounceWarning",
    "FrequencyResponse",
    "Model",
    "Ride",
    "Simulation",
    "SteadyState",
    "Table",
    "fit_damper",
    "frf",
    "load_model",
    "load_params",
    "modes",
    "preset",
    "preset_names",
    "ride",
    "ride_study",
    "simulate",
    "steady_state",
    "study",
    "third_octave",
    "sweep",
    "sweep_plan",
    "SweepPlan",
    "write_sweep_csv",
]

PathLike = Union[str, "os.PathLike[str]"]


def __dir__() -> List[str]:
    """The package's public names (``dir(jounce)``), not the modules and typing names it uses."""
    return sorted(__all__ + ["__version__"])


class JounceWarning(UserWarning):
    """A run that ended before its end time for a reason that is not an error (a terminal
    event, detected Zeno behaviour); the result holds the run up to that instant."""


class Table(dict):
    """Columns by name (NumPy arrays), in order: what a table is when pandas is absent."""

    @property
    def columns(self) -> List[str]:
        """The column names, in order."""
        return list(self.keys())

    def __len__(self) -> int:  # rows, like a DataFrame
        for v in self.values():
            return len(v)
        return 0

    def __repr__(self) -> str:
        return f"Table({len(self)} rows: {', '.join(self.columns)})"


def _frame(columns: Sequence[str], data: Sequence[Any]):
    """A pandas DataFrame of ``columns`` if pandas is importable, else a :class:`Table`."""
    try:
        import pandas as pd
    except ImportError:
        return Table(zip(columns, data))
    return pd.DataFrame({c: d for c, d in zip(columns, data)}, columns=list(columns))


class Model:
    """A model: a preset, a model file or a quarter-car parameter file, checked.

    Build one with :func:`preset`, :func:`load_model` or :func:`load_params`; pass it as
    ``model=`` to any function.
    """

    def __init__(self, json_text: str):
        self._json = _jounce.check_model(json_text)
        self._data = json.loads(self._json)

    @property
    def name(self) -> str:
        """The model's name."""
        return self._data["spec"]["name"]

    @property
    def default_amplitude(self) -> Optional[float]:
        """The road amplitude [m] a harmonic study takes when none is given: 1 for the paper's
        car and quarter-car parameter files (they are in units of their road amplitude),
        ``None`` (it must be given) for every other model."""
        return self._data.get("default_amplitude")

    def to_json(self) -> str:
        """The model as JSON (what ``Model(text)`` reads back)."""
        return self._json

    def to_dict(self) -> Dict[str, Any]:
        """The model as a dictionary (a copy)."""
        return json.loads(self._json)

    def to_toml(self) -> str:
        """The model as a TOML model file (``jounce preset NAME`` prints the same)."""
        return _jounce.model_toml(self._json)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Model) and other._json == self._json

    def __hash__(self) -> int:
        return hash(self._json)

    def __repr__(self) -> str:
        return f"Model({self.name!r})"

    def __reduce__(self):
        return (Model, (self._json,))


def preset_names() -> List[str]:
    """The names of the built-in models."""
    return list(_jounce.preset_names())


def preset(name: str) -> Model:
    """A built-in model: ``paper``, ``paper-as-printed``, ``quarter-car-stops``,
    ``half-car``, ``full-car``."""
    return Model(_jounce.preset(name))


def load_model(path: PathLike) -> Model:
    """A model file (TOML, or JSON by a ``.json`` extension); errors name the field and line."""
    return Model(_jounce.load_model(os.fspath(path)))


def load_params(path: PathLike) -> Model:
    """A quarter-car parameter file (``m1, m2, c1, k1, k2, c2_compression, c2_rebound``)."""
    return Model(_jounce.load_params(os.fspath(path)))


def _num(name: str, v: Any) -> float:
    """``v`` as a float, or an error naming the keyword."""
    if isinstance(v, (bool, str, bytes)):
        raise InvalidInputError(f"invalid option `{name}` = {v!r}: expected a number")
    try:
        return float(v)
    except (TypeError, ValueError):
        raise InvalidInputError(f"invalid option `{name}` = {v!r}: expected a number") from None


def _flag(name: str, v: Any) -> bool:
    """``v`` as a bool (``True`` or ``False`` only), or an error naming the keyword."""
    if not isinstance(v, bool):
        raise InvalidInputError(f"invalid option `{name}` = {v!r}: expected True or False")
    return v


def _opt_num(name: str, v: Any) -> Optional[float]:
    return None if v is None else _num(name, v)


def _count(name: str, v: Any, lo: int = 0) -> int:
    """``v`` as a whole number >= ``lo`` (and < 2^64), or an error naming the keyword."""
    import numbers

    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or not (lo <= int(v) < 2**64):
        raise InvalidInputError(
            f"invalid option `{name}` = {v!r}: expected a whole number >= {lo}"
        )
    return int(v)


def _opt_count(name: str, v: Any, lo: int = 0) -> Optional[int]:
    return None if v is None else _count(name, v, lo)


def _model_json(preset: Optional[str], model: Union[None, PathLike, Model], config: Optional[PathLike]) -> str:
    given = [n for n, v in (("preset", preset), ("model", model), ("config", config)) if v is not None]
    if len(given) > 1:
        raise InvalidInputError(f"give one of preset=, model=, config= (got {', '.join(given)})")
    if isinstance(model, Model):
        return model._json
    if model is not None:
        return _jounce.load_model(os.fspath(model))
    if config is not None:
        return _jounce.load_params(os.fspath(config))
    return _jounce.preset("paper" if preset is None else preset)


def modes(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    regime: str = "rest",
) -> Dict[str, Any]:
    """The modes of vibration of a model (``jounce modes --json``): a dict with ``model``,
    ``regimes`` (one dict per regime: ``regime``, ``nominal``, ``modes``) and
    ``regime_count``. Each mode has ``kind`` (oscillatory, overdamped, rigid, unstable),
    ``eigenvalue`` [1/s, rad/s], ``damped_hz``, ``undamped_hz``, ``damping_ratio`` (None
    unless oscillatory), ``label`` (heave, pitch, roll, ``<body> hop``) and ``shape`` (per
    degree of freedom: ``dof``, ``unit``, ``amplitude`` and ``phase_deg`` relative to the
    dominant one, ``energy`` share; ``phase_deg`` is None where the amplitude is at most 1e-9,
    a part that is rounding).

    regime: ``"rest"`` (every regime the model can take at rest, the one it is in first),
    ``"nominal"``, ``"all"``, or ``"ELEMENT=REGIME,..."``, as ``--regime``.
    """
    return json.loads(_jounce.modes(_model_json(preset, model, config), regime=str(regime)))


class Simulation:
    """A run from rest, held in memory.

    Attributes:
        t: times of the output rows [s], shape ``(n,)``; at an event two rows share a time
            (before and after).
        states: the states, shape ``(n, len(state_names))``.
        outputs: the outputs (element forces, road heights, accelerations), shape
            ``(n, len(output_names))``.
        state_names, output_names: column names; ``units`` maps every name to its unit.
        modes: the mode of each row (strings).
        events: the event table: ``t`` [s], ``element`` (what switched), ``from``, ``to``,
            the states just before the event, ``bracket_s`` (root bracket width).
        stop: why the run ended (a dict with ``reason``); ``complete`` is True when it
            reached its end time (or a requested terminal event).
        stats: work counters; t_final, final_mode, model, method.
    """

    def __init__(self, d: Dict[str, Any]):
        n = d["n_states"]
        cols: List[str] = list(d["columns"])
        values: np.ndarray = d["values"]
        self.model: str = d["model"]
        self.method: str = d["method"]
        self.t: np.ndarray = d["t"]
        self.state_names: List[str] = cols[:n]
        self.output_names: List[str] = cols[n:]
        self.units: Dict[str, str] = dict(zip(cols, d["units"]))
        self.units["t"] = "s"
        self.states: np.ndarray = values[:, :n]
        self.outputs: np.ndarray = values[:, n:]
        self.modes: List[str] = list(d["modes"])
        self.stop: Dict[str, Any] = json.loads(d["stop"])
        self.stats: Dict[str, int] = json.loads(d["stats"])
        self.t_final: float = d["t_final"]
        self.final_mode: str = d["final_mode"]
        es: np.ndarray = d["event_states"]
        ecols = ["t", "element", "from", "to"] + self.state_names + ["bracket_s"]
        edata = [d["event_t"], d["event_element"], d["event_from"], d["event_to"]]
        edata += [es[:, k] for k in range(n)] + [d["event_bracket"]]
        self.events = _frame(ecols, edata)

    @property
    def complete(self) -> bool:
        """Whether the run ended where it was asked to (its end time or a terminal event)."""
        return self.stop.get("reason") in ("finished", "terminal")

    def trajectory(self):
        """The rows as one table: ``t``, every state, every output, ``mode``."""
        cols = ["t"] + self.state_names + self.output_names + ["mode"]
        data = [self.t] + [self.states[:, k] for k in range(self.states.shape[1])]
        data += [self.outputs[:, k] for k in range(self.outputs.shape[1])] + [self.modes]
        return _frame(cols, data)

    def __repr__(self) -> str:
        return (
            f"Simulation({self.model!r}, {self.method}, {len(self.t)} rows, "
            f"{len(self.events)} events, stop={self.stop.get('reason')!r})"
        )


def simulate(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    freq_hz: float,
    t_end: float,
    method: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    dt: Optional[float] = None,
    max_steps: Optional[int] = None,
    max_rows: int = 5_000_000,
    amplitude: Optional[float] = None,
    event_rows: bool = True,
) -> Simulation:
    """Simulate a model from rest under a harmonic road (``jounce simulate``).

    Args:
        preset, model, config: the model (default the paper's car).
        freq_hz: excitation frequency [Hz].
        t_end: end time [s].
        method: ``"exact"`` (Laplace-interval) or ``"rk45"`` (Dormand-Prince).
        rtol, atol: tolerances of rk45.
        dt: output interval [s] (default 1/50 of the excitation period).
        max_steps: step budget (default the integrator's).
        max_rows: most rows kept, output rows and events together (memory is also capped at
            1e8 numbers).
        amplitude: road amplitude [m] (default: the model's, 1 for the paper's car, which is in
            units of it; required for other models).
        event_rows: add the two rows of every event (its left limit and the post-event state)
            to the output rows (default); ``False`` keeps the grid's rows alone, every ``dt``
            (``--no-event-rows``; the events are still listed with their states).

    Raises:
        InvalidInputError: an option out of range (the message names the keyword) or a bad
            model; JounceError: the run failed (a budget, a numerical failure).
    """
    d = _jounce.simulate(
        _model_json(preset, model, config),
        _num("freq_hz", freq_hz),
        _num("t_end", t_end),
        method=str(method),
        rtol=_num("rtol", rtol),
        atol=_num("atol", atol),
        dt=_opt_num("dt", dt),
        max_steps=_opt_count("max_steps", max_steps, 1),
        max_rows=_count("max_rows", max_rows, 1),
        amplitude=_opt_num("amplitude", amplitude),
        event_rows=_flag("event_rows", event_rows),
    )
    sim = Simulation(d)
    if not sim.complete:
        warnings.warn(
            f"the run stopped early at t = {sim.t_final} s of {t_end} s: {sim.stop}",
            JounceWarning,
            stacklevel=2,
        )
    return sim


class SteadyState:
    """The periodic steady state under a harmonic road.

    Attributes:
        statistics: a table with one row per state and output: ``name``, ``unit``, ``mean``,
            ``rms_alternating``, ``half_peak_to_peak``, ``min``, ``max`` (over 4096 points of
            one period), then ``h1_amp``, ``h1_phase_deg`` ... ``h5_phase_deg``: the value is
            ``mean + sum_k hk_amp cos(2 pi k f t + hk_phase_deg)`` from phase 0 (the columns of
            statistics.csv); a phase is NaN where its amplitude is at most 1e-9 of the row's
            largest magnitude (rounding, not the orbit, sets such a phase).
        period: one period of every state and output at 512 phases: ``phase`` (0 to 1),
            ``t`` [s], every name, ``mode`` (the columns of period.csv).
        loops: the dampers' force–velocity loops at the same phases: ``phase``, ``t``, then
            ``<damper>.velocity`` [m/s] (extension rate) and ``<damper>.force`` [N] per damper
            (the columns of loops.csv).
        multipliers: the Floquet multipliers (complex), by decreasing magnitude.
        spectral_radius, stable, periods (searched), residual, events_per_period,
        mode_at_phase_0, model, freq_hz, amplitude.
    """

    def __init__(self, d: Dict[str, Any]):
        stats: np.ndarray = d["stats"]
        cols = ["name", "unit"] + list(d["stat_names"])
        data: List[Any] = [list(d["names"]), list(d["units"])]
        data += [stats[:, k] for k in range(stats.shape[1])]
        self.statistics = _frame(cols, data)
        period: np.ndarray = d["period"]
        t: np.ndarray = d["period_t"]
        pcols = ["phase", "t"] + list(d["names"]) + ["mode"]
        pdata: List[Any] = [np.arange(len(t)) / len(t), t]
        pdata += [period[:, k] for k in range(period.shape[1])]
        pdata.append(list(d["period_modes"]))
        self.period = _frame(pcols, pdata)
        lcols = ["phase", "t"]
        ldata: List[Any] = [np.arange(len(t)) / len(t), t]
        for name, pts in d["loops"]:
            lcols += [f"{name}.velocity", f"{name}.force"]
            ldata += [np.array([p[0] for p in pts]), np.array([p[1] for p in pts])]
        self.loops = _frame(lcols, ldata)
        self.multipliers: np.ndarray = d["multipliers_re"] + 1j * d["multipliers_im"]
        self.spectral_radius: float = d["spectral_radius"]
        self.stable: bool = self.spectral_radius < 1.0
        self.periods: int = d["periods"]
        self.residual: float = d["residual"]
        self.events_per_period: int = d["events_per_period"]
        self.mode_at_phase_0: str = d["mode_at_phase_0"]
        self.method: str = d["method"]
        self.model: str = d["model"]
        self.freq_hz: float = d["freq_hz"]
        self.amplitude: float = d["amplitude"]

    def __repr__(self) -> str:
        return (
            f"SteadyState({self.model!r} at {self.freq_hz} Hz, spectral radius "
            f"{self.spectral_radius:.6g}, {self.events_per_period} events per period)"
        )


def steady_state(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    freq_hz: float,
    amplitude: Optional[float] = None,
    method: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> SteadyState:
    """The periodic steady state of a model under a harmonic road (``jounce steady``).

    method: ``"exact"`` (Laplace-interval) or ``"rk45"`` (Dormand-Prince at ``rtol``,
    ``atol``), as ``--method`` on the command line.
    """
    return SteadyState(
        _jounce.steady_state(
            _model_json(preset, model, config),
            _num("freq_hz", freq_hz),
            amplitude=_opt_num("amplitude", amplitude),
            method=str(method),
            rtol=_num("rtol", rtol),
            atol=_num("atol", atol),
        )
    )


class FrequencyResponse:
    """A frequency response to the road (``jounce frf``).

    Attributes:
        table: the columns of the command's ``frf.csv``: ``f_hz``, then ``<output>.mag``
            (per metre of road) and ``<output>.phase_deg`` per output (NaN where the response
            is rounding, at most 1e-9 of the terms it sums), ``<output>.psd`` on
            a road, ``<damper>.c_eq`` with ``regime="equivalent"``.
        units: column name to unit (as in ``columns.csv``).
        rms: output name to its r.m.s. over the band on the road (``None`` without a road).
        regime: the linear system (the regimes' label, or the equivalent dampers');
        input: what drives it; model: the model's name.
    """

    def __init__(self, d: Dict[str, Any]):
        cols = list(d["columns"])
        t = d["table"]
        self.table = _frame(cols, [t[:, k] for k in range(len(cols))])
        self.units: Dict[str, str] = dict(zip(cols, d["units"]))
        self.rms: Optional[Dict[str, float]] = (
            None if d["rms"] is None else {n: float(v) for (n, _), v in zip(d["outputs"], d["rms"])}
        )
        self.regime: str = d["regime"]
        self.input: str = d["input"]
        self.model: str = d["model"]

    def __repr__(self) -> str:
        return f"FrequencyResponse({self.model}: {len(self.table)} frequencies; {self.regime})"


def frf(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    outputs: Union[str, Sequence[str]],
    f_min: float,
    f_max: float,
    points: int = 200,
    linear: bool = False,
    regime: str = "nominal",
    track: Optional[str] = None,
    amplitude: Optional[float] = None,
    speed: Optional[float] = None,
    road: Optional[str] = None,
) -> FrequencyResponse:
    """The frequency response of a model's linear system to the road (``jounce frf``).

    outputs: names (a list, or one comma-separated string): a state (``body.z``), a degree of
    freedom's acceleration (``body.z.acc``), a body point's ``z``/``vz``/``acc``, an
    element's ``travel`` or ``force``. regime: ``"nominal"`` (the regime at rest),
    ``"equivalent"`` (multi-slope dampers at their equivalent damping for the stroke under
    ``amplitude`` [m]) or ``"ELEMENT=REGIME,..."``. track: drive one track only (default:
    the road under every track at its delay at ``speed``, the model's by default). road:
    ``"iso8608:C"`` adds the response PSD and its r.m.s. Frequencies are log-spaced unless
    ``linear``.
    """
    names = [o.strip() for o in outputs.split(",")] if isinstance(outputs, str) else [str(o) for o in outputs]
    return FrequencyResponse(
        _jounce.frf(
            _model_json(preset, model, config),
            names,
            _num("f_min", f_min),
            _num("f_max", f_max),
            points=_count("points", points),
            linear=bool(linear),
            regime=str(regime),
            track=None if track is None else str(track),
            amplitude=_opt_num("amplitude", amplitude),
            speed=_opt_num("speed", speed),
            road=None if road is None else str(road),
        )
    )


class SweepPlan:
    """A checked sweep: its points and columns; rows computed by :meth:`rows` anywhere.

    The plan travels as JSON (to Dask workers, batch jobs); each row depends only on the plan
    and its point, so any split gives the same numbers.
    """

    def __init__(self, plan_json: str, columns: Sequence[str], points: int):
        self.json: str = plan_json
        self.columns: List[str] = list(columns)
        self.points: int = points

    def rows(self, start: int = 0, end: Optional[int] = None) -> np.ndarray:
        """Rows ``start..end`` (all by default), shape ``(end - start, len(columns))``."""
        return _jounce.sweep_rows(self.json, int(start), self.points if end is None else int(end))

    def __len__(self) -> int:
        return self.points

    def __repr__(self) -> str:
        return f"SweepPlan({self.points} points, {len(self.columns)} columns)"

    def __reduce__(self):
        return (SweepPlan, (self.json, self.columns, self.points))


def sweep_plan(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    f_min: Optional[float] = None,
    f_max: Optional[float] = None,
    param: Optional[str] = None,
    from_: Optional[float] = None,
    to: Optional[float] = None,
    freq_hz: Optional[float] = None,
    amplitude: Optional[float] = None,
    points: int = 100,
    method: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> SweepPlan:
    """Plan a sweep (every point checked, nothing computed); see :func:`sweep`."""
    plan, cols, n = _jounce.sweep_plan(
        _model_json(preset, model, config),
        f_min=_opt_num("f_min", f_min),
        f_max=_opt_num("f_max", f_max),
        param=None if param is None else str(param),
        from_=_opt_num("from_", from_),
        to=_opt_num("to", to),
        freq_hz=_opt_num("freq_hz", freq_hz),
        amplitude=_opt_num("amplitude", amplitude),
        points=_count("points", points),
        method=str(method),
        rtol=_num("rtol", rtol),
        atol=_num("atol", atol),
    )
    return SweepPlan(plan, cols, n)


def _sweep_task(plan_json: str, start: int, end: int) -> np.ndarray:
    """One Dask task: rows ``start..end`` of a plan (a module-level function, so that workers
    import it by name)."""
    return _jounce.sweep_rows(plan_json, start, end)


def _report(what: str, done: int, total: int) -> None:
    end = "\n" if done == total else ""
    print(f"\r{what}: {done}/{total} ({100 * done // total} %)", end=end, file=sys.stderr, flush=True)


def _dask_progress(futures: Any) -> None:
    from dask.distributed import progress as dask_progress

    dask_progress(futures)


def _split(n: int, tasks: int) -> List[Tuple[int, int]]:
    return [(k * n // tasks, (k + 1) * n // tasks) for k in range(tasks)]


def _tasks(client: Any, n: int, tasks: Optional[int]) -> int:
    if tasks is None:
        try:
            workers = len(client.scheduler_info().get("workers", {})) or 1
        except Exception:  # a client without scheduler_info: one task per point
            workers = n
        tasks = 4 * workers
    return min(_count("tasks", tasks, 1), n)


def _blocks(task: Any, plan_json: str, points: int, what: str, client: Any,
            tasks: Optional[int], progress: bool) -> List[Any]:
    """``task(plan_json, start, end)`` over contiguous blocks of a plan's points, in order:
    one block locally, about 20 with ``progress`` (reported on standard error), or
    ``tasks`` blocks on a Dask ``client``."""
    if client is None and not progress:
        return [task(plan_json, 0, points)]
    if client is None:
        out = []
        for a, b in _split(points, min(points, 20)):
            out.append(task(plan_json, a, b))
            _report(what, b, points)
        return out
    parts = _split(points, _tasks(client, points, tasks))
    futures = client.map(
        task,
        [plan_json] * len(parts),
        [a for a, _ in parts],
        [b for _, b in parts],
        pure=True,
    )
    if progress:
        _dask_progress(futures)
    return client.gather(futures)


def sweep(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    f_min: Optional[float] = None,
    f_max: Optional[float] = None,
    param: Optional[str] = None,
    from_: Optional[float] = None,
    to: Optional[float] = None,
    freq_hz: Optional[float] = None,
    amplitude: Optional[float] = None,
    points: int = 100,
    method: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    client: Any = None,
    tasks: Optional[int] = None,
    progress: bool = False,
):
    """Steady states over frequency (``f_min``, ``f_max``) or over a model parameter
    (``param``, ``from_``, ``to`` at ``freq_hz``); ``jounce sweep``.

    Returns a table with the columns of the command's ``sweep.csv`` (the first is the swept
    value: ``f_hz`` or the parameter's path). A point whose orbit search finds no periodic
    orbit keeps its row with ``converged`` 0 and NaN statistics, and a ``JounceWarning``
    names it.

    Args:
        client: a ``dask.distributed.Client``: the points are split into ``tasks``
            contiguous blocks (default four per worker) run on its workers, and gathered in
            order; the numbers are identical, bit for bit, to the local run.
        tasks: how many Dask tasks.
        progress: report progress on standard error (locally: points done, in blocks of
            about 5 %; on Dask: ``dask.distributed.progress``).
    """
    plan = sweep_plan(
        preset,
        model=model,
        config=config,
        f_min=f_min,
        f_max=f_max,
        param=param,
        from_=from_,
        to=to,
        freq_hz=freq_hz,
        amplitude=amplitude,
        points=points,
        method=method,
        rtol=rtol,
        atol=atol,
    )
    rows = np.vstack(_blocks(_sweep_task, plan.json, plan.points, "sweep", client, tasks, progress))
    failed = rows[rows[:, plan.columns.index("converged")] == 0, 0]
    if len(failed):
        shown = ", ".join(repr(float(v)) for v in failed[:8])
        more = f" and {len(failed) - 8} more" if len(failed) > 8 else ""
        warnings.warn(
            f"{len(failed)} of {plan.points} points have no periodic orbit within the search's "
            f"budget (converged is 0, their statistics NaN): {plan.columns[0]} = {shown}{more}",
            JounceWarning,
            stacklevel=2,
        )
    return _frame(plan.columns, [rows[:, k] for k in range(rows.shape[1])])


def write_sweep_csv(plan: SweepPlan, rows: np.ndarray, path: PathLike) -> None:
    """Write ``sweep.csv`` of ``plan`` from its rows: the very bytes ``jounce sweep`` writes."""
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2:
        raise InvalidInputError("rows must be a 2-d array (points x columns)")
    _jounce.write_sweep_csv(plan.json, rows.tolist(), os.fspath(path))


class Ride:
    """A vehicle over a road at a speed.

    Attributes:
        metrics: a table ``name``, ``value``, ``unit``, ``description`` (ISO 2631-1 weighted
            r.m.s., VDV, crest factor; suspension travel, dynamic tyre load, time on the
            stops and in the air).
        psd: the Welch PSD table (``freq_hz`` then one column per signal) or None when the
            run is shorter than one segment; psd_units maps its columns to units.
        history: the time history table (``t`` [s], the point's acceleration and weighted
            acceleration, element forces, road heights, element travels and their rates) or
            None with ``history=False``; history_units maps its columns to units.
        events, psd_segments; method: the integrator (``exact`` or ``rk45``).
        road_start: when the road proper starts [s] (0 without a lead-in); the metrics
            start there.
    """

    def __init__(self, d: Dict[str, Any]):
        m = d["metrics"]
        self.metrics = _frame(
            ["name", "value", "unit", "description"],
            [[x[0] for x in m], np.array([x[1] for x in m]), [x[2] for x in m], [x[3] for x in m]],
        )
        self._values: Dict[str, float] = {x[0]: x[1] for x in m}
        self.events: int = d["events"]
        self.method: str = d["method"]
        self.road_start: float = d["road_start"]
        self.psd_segments: int = d["psd_segments"]
        signals = d["psd_signals"]
        self.psd_units: Dict[str, str] = {"freq_hz": "Hz"}
        self.psd_units.update({n: f"({u})^2/Hz" for n, u in signals})
        if "psd" in d:
            p: np.ndarray = d["psd"]
            self.psd = _frame(["freq_hz"] + [n for n, _ in signals], [d["psd_freqs"]] + [p[:, k] for k in range(p.shape[1])])
        else:
            self.psd = None
        names = d["history_names"]
        self.history_units: Dict[str, str] = {n: u for n, u in names}
        if "history" in d:
            h: np.ndarray = d["history"]
            self.history = _frame([n for n, _ in names], [h[:, k] for k in range(h.shape[1])])
        else:
            self.history = None

    def __getitem__(self, name: str) -> float:
        """A metric's value by name (``ride["awz_rms"]``)."""
        return self._values[name]

    def __repr__(self) -> str:
        return f"Ride({len(self._values)} metrics, {self.events} events)"


def ride(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    road: str,
    speed: float,
    length: float,
    seed: int = 1,
    right_seed: Optional[int] = None,
    dx: float = 0.05,
    interp: str = "linear",
    n_min: float = 0.011,
    n_max: float = 2.83,
    harmonics: int = 1000,
    point: Optional[str] = None,
    dt: float = 1e-3,
    history: bool = True,
    method: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    settle: Optional[float] = None,
    lead_in: float = 0.0,
    rotational: bool = False,
    max_steps: Optional[int] = None,
) -> Ride:
    """A vehicle over a road at a speed (``jounce ride``).

    Args:
        road: ``iso8608:CLASS`` (A..H, a random road), ``bump:H:L[:AT]``,
            ``pothole:D:L[:AT]``, ``ramp:H:L[:AT]``, ``step:H[:AT]`` (metres) or
            ``profile:FILE`` (a CSV of distance_m,height_m).
        speed: forward speed [m/s]; length: road length [m] (the run lasts length / speed).
        seed, right_seed: seeds of the random road (right_seed: tracks named ``right``).
        dx, interp, n_min, n_max, harmonics: how the random road is built and sampled.
        point: the body point whose vertical acceleration is weighted.
        dt: output grid [s]; history: keep the time history (memory: rows x columns).
        method: ``"exact"`` or ``"rk45"`` (at ``rtol``, ``atol``), as ``--method``.
        settle: seconds at the start of the road proper left out of every metric
            (``--settle``; None: 0 for a shape, the first second, at most a tenth of the run,
            for iso8608 and profile roads).
        lead_in: how the ride starts (``--lead-in``, metres): 0 at rest on the road as it is
            at the start (every track at its wheelbase delay); > 0 at rest on level ground,
            then a lead-in of that length easing the road in from height and slope 0. The
            history includes the lead-in; ``road_start`` [s] is when the road proper starts,
            and the metrics start there.
        rotational: also weight the pitch and roll of the weighted point's body with
            ISO 2631-1's We and report the vibration total value ``<point>.vtv``
            (``--rotational``; one more run per rotation).
        max_steps: most integrator steps of each run (``--max-steps``; None: 50,000 per
            simulated second, at least 1,000,000); a run that needs more raises.
    """
    return Ride(
        _jounce.ride(
            _model_json(preset, model, config),
            str(road),
            _num("speed", speed),
            _num("length", length),
            seed=_count("seed", seed),
            right_seed=_opt_count("right_seed", right_seed),
            dx=_num("dx", dx),
            interp=str(interp),
            n_min=_num("n_min", n_min),
            n_max=_num("n_max", n_max),
            harmonics=_count("harmonics", harmonics),
            point=None if point is None else str(point),
            dt=_num("dt", dt),
            history=bool(history),
            method=str(method),
            rtol=_num("rtol", rtol),
            atol=_num("atol", atol),
            settle=_opt_num("settle", settle),
            lead_in=_num("lead_in", lead_in),
            rotational=bool(rotational),
            max_steps=_opt_count("max_steps", max_steps, 1),
        )
    )


def _ride_task(model_json: str, kwargs: Dict[str, Any], seed: int) -> Tuple[int, List[Tuple[str, float]]]:
    d = _jounce.ride(model_json, seed=seed, history=False, **kwargs)
    return seed, [(x[0], x[1]) for x in d["metrics"]]


def ride_study(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    seeds: Iterable[int],
    client: Any = None,
    progress: bool = False,
    **kwargs: Any,
):
    """A Monte-Carlo study: :func:`ride` once per road seed (``road="iso8608:C"`` and the
    other keywords of :func:`ride`, ``history`` excepted), on a Dask ``client`` if given.

    Returns a table with a ``seed`` column and one column per metric, one row per seed, in
    the order given; identical with and without Dask. ``progress`` reports the rides done
    on standard error.
    """
    if "history" in kwargs or "seed" in kwargs:
        raise InvalidInputError("ride_study takes seeds=, and keeps no history")
    mj = _model_json(preset, model, config)
    seeds = [_count("seeds", s) for s in seeds]
    if not seeds:
        raise InvalidInputError("invalid option `seeds`: give at least one seed")
    if len(seeds) > 1_000_000:
        raise InvalidInputError(f"invalid option `seeds`: {len(seeds)} seeds; at most 1e6 per study")
    allowed = {"road", "speed", "length", "right_seed", "dx", "interp", "n_min", "n_max",
               "harmonics", "point", "dt", "method", "rtol", "atol", "settle", "lead_in",
               "max_steps"}
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise InvalidInputError(f"ride_study: unknown keyword {', '.join(unknown)}")
    missing = [k for k in ("road", "speed", "length") if k not in kwargs]
    if missing:
        raise InvalidInputError(f"ride_study: give {', '.join(missing)} (as for ride)")
    rk = dict(kwargs)
    for k in ("speed", "length", "dx", "n_min", "n_max", "dt", "rtol", "atol", "lead_in"):
        if k in rk:
            rk[k] = _num(k, rk[k])
    for k in ("harmonics", "right_seed"):
        if rk.get(k) is not None:
            rk[k] = _count(k, rk[k])
    if rk.get("max_steps") is not None:
        rk["max_steps"] = _count("max_steps", rk["max_steps"], 1)
    if rk.get("settle") is not None:
        rk["settle"] = _num("settle", rk["settle"])
    if client is None:
        results = []
        for k, s in enumerate(seeds):
            results.append(_ride_task(mj, rk, s))
            if progress:
                _report("ride_study", k + 1, len(seeds))
    else:
        futures = client.map(_ride_task, [mj] * len(seeds), [rk] * len(seeds), seeds, pure=True)
        if progress:
            _dask_progress(futures)
        results = client.gather(futures)
    names = [n for n, _ in results[0][1]]
    cols = ["seed"] + names
    data: List[Any] = [np.array([s for s, _ in results], dtype=np.int64)]
    data += [np.array([dict(r)[n] for _, r in results]) for n in names]
    return _frame(cols, data)


def _study_task(plan_json: str, start: int, end: int) -> Tuple[List[str], List[str], np.ndarray]:
    """One Dask task of a ride study: rows ``start..end`` with their columns and units."""
    return _jounce.study_rows(plan_json, start, end)


def _grid_axes(grid: Any) -> List[Tuple[str, List[float]]]:
    """``grid`` as (path, values) pairs: a mapping path -> values, or ``PATH=FROM:TO:N``
    strings as ``--grid`` takes them."""
    if grid is None:
        return []
    if isinstance(grid, str):
        grid = [grid]
    axes: List[Tuple[str, List[float]]] = []
    if isinstance(grid, Mapping):
        for path, values in grid.items():
            if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                values = [values]
            axes.append((str(path), [_num(f"grid {path}", v) for v in values]))
        return axes
    for g in grid:
        axes.append(_jounce.parse_axis(str(g)))
    return axes


def fit_damper(velocity: Any, force: Any, slopes: int) -> Dict[str, Any]:
    """A damper characteristic fitted to measured points (``jounce fit-damper``): the
    continuous law with ``slopes`` slopes and zero force at zero velocity, by least squares
    over the slopes and the breakpoints together.

    velocity [m/s] and force [N] (both positive in extension) are sequences or arrays of one
    value per point. Returns a dict: ``slopes`` [N s/m] and ``breakpoints`` [m/s] (a model
    file's damper fields), ``rms_error`` and ``max_error`` [N], ``max_error_at`` [m/s] (the
    velocity of the largest residual) and ``points``.
    """
    v = np.asarray(velocity, dtype=float).ravel()
    f = np.asarray(force, dtype=float).ravel()
    if isinstance(slopes, bool) or not isinstance(slopes, (int, np.integer)) or slopes < 1:
        raise InvalidInputError(f"invalid option `slopes` = {slopes!r}: a damper has 1 to 16 slopes")
    return json.loads(_jounce.fit_damper(v.tolist(), f.tolist(), int(slopes)))


def third_octave(psd: Any, columns: Optional[Sequence[str]] = None):
    """The one-third-octave view of a PSD table (a :class:`Ride` or its ``psd``, a
    :class:`FrequencyResponse` on a road or its ``table``), as ``--third-octave`` writes
    ``third_octave.csv``.

    The frequency column is ``freq_hz`` (or ``f_hz``); ``columns`` are the PSD columns
    (default: those ending ``.psd``, else every other column). Returns a table
    ``band_hz`` (ISO 266 nominal centre), ``f_centre_hz``, ``f_lower_hz``, ``f_upper_hz``
    (IEC 61260-1, base ten) and ``<signal>.rms``: the square root of the PSD's integral
    over the band, the PSD straight between its frequencies. Only whole bands inside the
    table's frequencies are given.
    """
    if isinstance(psd, FrequencyResponse):
        psd = psd.table
    elif isinstance(psd, Ride):
        if psd.psd is None:
            raise InvalidInputError("third_octave: the ride is shorter than one Welch segment and has no PSD")
        psd = psd.psd
    names = list(psd.columns) if hasattr(psd, "columns") else list(psd.keys())
    fcol = "freq_hz" if "freq_hz" in names else "f_hz" if "f_hz" in names else None
    if fcol is None:
        raise InvalidInputError("third_octave: the table has no freq_hz or f_hz column")
    if columns is None:
        columns = [c for c in names if c.endswith(".psd")] or [c for c in names if c != fcol]
    missing = [c for c in columns if c not in names]
    if missing:
        raise InvalidInputError(f"third_octave: no column {', '.join(missing)} (known: {', '.join(names)})")
    freqs = [float(v) for v in np.asarray(psd[fcol], dtype=float)]
    bands, ms = _jounce.third_octave(freqs, [[float(v) for v in np.asarray(psd[c], dtype=float)] for c in columns])
    b = np.array(bands, dtype=float).reshape(-1, 4)
    m = np.sqrt(np.array(ms, dtype=float).reshape(len(bands), len(columns)))
    out = ["band_hz", "f_centre_hz", "f_lower_hz", "f_upper_hz"]
    out += [f"{c[:-4] if c.endswith('.psd') else c}.rms" for c in columns]
    return _frame(out, [b[:, k] for k in range(4)] + [m[:, k] for k in range(len(columns))])


def _seeds(name: str, seeds: Any) -> List[int]:
    """Seeds given as one, a list, or ``"S1..S2"`` / ``"S1,S2"`` (errors name ``name``)."""
    if isinstance(seeds, str):
        return _jounce.parse_seeds(seeds, name)
    if isinstance(seeds, Iterable):
        return [_count(name, s) for s in seeds]
    return [_count(name, seeds)]


def study(
    preset: Optional[str] = None,
    *,
    model: Union[None, PathLike, Model] = None,
    config: Optional[PathLike] = None,
    road: str,
    speed: Union[float, Sequence[float]],
    length: float,
    seeds: Union[int, str, Iterable[int]] = 1,
    right_seeds: Union[None, int, str, Iterable[int]] = None,
    grid: Any = None,
    dx: float = 0.05,
    interp: str = "linear",
    n_min: float = 0.011,
    n_max: float = 2.83,
    harmonics: int = 1000,
    point: Optional[str] = None,
    dt: float = 1e-3,
    method: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    settle: Optional[float] = None,
    lead_in: float = 0.0,
    client: Any = None,
    tasks: Optional[int] = None,
    progress: bool = False,
):
    """A ride study (``jounce study``): the metrics of :func:`ride` over a grid of model
    fields and speeds, each the mean and the standard deviation over the seeds.

    Returns a table with the columns of the command's ``study.csv``: one per grid axis (its
    path), ``speed_m_s``, then ``<metric>.mean`` and ``<metric>.std`` for every metric; one
    row per grid point and speed (the first axis varies slowest, the speed fastest). Its
    ``attrs["units"]`` (pandas) maps every column to its unit.

    Args:
        grid: a mapping from a model field (by name, ``"damper.slopes[0]"``,
            ``"body.mass"``, or by index path, ``"elements[1].stiffness"``) to its values, or
            ``--grid`` strings (``"damper.slopes[0]=800:2400:5"``); every combination runs.
        speed: a speed or a list of speeds [m/s].
        seeds: a seed, a list of seeds, or ``"S1..S2"`` (both included).
        right_seeds: the seeds of the right-hand tracks (tracks whose name contains
            ``right``), one per seed and paired with ``seeds`` in order, each ride as
            :func:`ride` with ``right_seed``; by default every track runs in the same path.
        client: a ``dask.distributed.Client``: the points are split into ``tasks``
            contiguous blocks run on its workers; the numbers are identical, bit for bit,
            to the local run.
        The other keywords are those of :func:`ride`.
    """
    speeds = [_num("speed", v) for v in (speed if isinstance(speed, Iterable) and not isinstance(speed, (str, bytes)) else [speed])]
    seed_list = _seeds("seeds", seeds)
    plan, points = _jounce.study_plan(
        _model_json(preset, model, config),
        str(road),
        speeds,
        _num("length", length),
        seed_list,
        _grid_axes(grid),
        right_seeds=None if right_seeds is None else _seeds("right_seeds", right_seeds),
        dx=_num("dx", dx),
        interp=str(interp),
        n_min=_num("n_min", n_min),
        n_max=_num("n_max", n_max),
        harmonics=_count("harmonics", harmonics),
        point=None if point is None else str(point),
        dt=_num("dt", dt),
        method=str(method),
        rtol=_num("rtol", rtol),
        atol=_num("atol", atol),
        settle=_opt_num("settle", settle),
        lead_in=_num("lead_in", lead_in),
    )
    results = _blocks(_study_task, plan, points, "study", client, tasks, progress)
    columns, units = results[0][0], results[0][1]
    for c, _, _ in results[1:]:
        if c != columns:
            raise JounceError("the study's parts report different metrics (a grid value changes which metrics exist)")
    rows = np.vstack([r for _, _, r in results])
    table = _frame(columns, [rows[:, k] for k in range(rows.shape[1])])
    if hasattr(table, "attrs"):
        table.attrs["units"] = dict(zip(columns, units))
    return table
