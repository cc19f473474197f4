"""Tests of the Python package: every binding against an independent reference (a closed
form, the other integrator, the command line's files), the Dask path bit for bit against the
local run, and the command line's shard/merge round trip byte for byte.

The command-line binary is taken from $JOUNCE_BIN, else target/release/jounce of this
repository (`.ci/run` builds it first).
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import jounce

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("JOUNCE_BIN", REPO / "target" / "release" / "jounce"))


def cli(*args: str, ok: bool = True) -> subprocess.CompletedProcess:
    assert BIN.exists(), f"the jounce binary is missing at {BIN}: cargo build --release first"
    p = subprocess.run([str(BIN), *args], capture_output=True, text=True, timeout=600)
    if ok:
        assert p.returncode == 0, f"jounce {' '.join(args)} failed: {p.stderr}"
    return p


def bits(a) -> np.ndarray:
    """The IEEE bits of a float array (equal bits: the same numbers, -0.0 and NaN included)."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


def read_csv(path: Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


# ---------------------------------------------------------------- models


def test_presets_load_and_round_trip_through_toml(tmp_path):
    names = jounce.preset_names()
    assert names == ["paper", "paper-as-printed", "quarter-car-stops", "half-car", "full-car", "half-car-seat",
                     "quarter-car-friction", "quarter-car-skyhook", "quarter-car-skyhook-100hz"]
    for name in names:
        m = jounce.preset(name)
        assert isinstance(m, jounce.Model)
        assert m.name == name
        f = tmp_path / f"{name}.toml"
        f.write_text(m.to_toml())
        back = jounce.load_model(f)
        assert back.to_dict()["spec"] == m.to_dict()["spec"]
        # the paper's car is in units of its road amplitude; a model file needs --amplitude
        assert m.default_amplitude == (1.0 if name.startswith("paper") else None)
        assert back.default_amplitude is None
        if m.default_amplitude is None:
            assert back == m
        # the command line prints the same model file
        assert cli("preset", name).stdout == m.to_toml()
    p = jounce.preset("paper")
    assert [b["name"] for b in p.to_dict()["spec"]["bodies"]] == ["wheel", "body"]


def test_parameter_files_and_model_errors(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(cli("preset", "paper", "--params").stdout)
    assert jounce.load_params(f) == jounce.preset("paper")
    bad = tmp_path / "bad.toml"
    bad.write_text(jounce.preset("half-car").to_toml().replace("stiffness = ", "stiffness = -", 1))
    with pytest.raises(jounce.InvalidInputError, match=r"stiffness.*line \d+"):
        jounce.load_model(bad)
    with pytest.raises(jounce.InvalidInputError, match="unknown preset"):
        jounce.preset("tractor")
    with pytest.raises(jounce.InvalidInputError, match="one of preset=, model=, config="):
        jounce.simulate("paper", model=bad, freq_hz=1.0, t_end=1.0)
    with pytest.raises(jounce.InvalidInputError):
        jounce.Model('{"spec": {"name": "x"}}')
    with pytest.raises(jounce.InvalidInputError, match="kind"):
        jounce.Model('{"kind": "vehicle", "spec": ' + json.dumps(jounce.preset("half-car").to_dict()["spec"]) + "}")
    with pytest.raises(jounce.JounceError):
        jounce.load_model(tmp_path / "missing.toml")


# ---------------------------------------------------------------- simulate


def test_simulate_returns_arrays_and_an_event_table():
    s = jounce.simulate(preset="paper", freq_hz=2.0, t_end=3.0, method="exact")
    assert isinstance(s.t, np.ndarray) and isinstance(s.states, np.ndarray)
    assert s.states.shape == (len(s.t), 4)
    assert s.state_names == ["wheel.z", "body.z", "wheel.vz", "body.vz"]
    assert isinstance(s.events, pd.DataFrame)
    assert list(s.events.columns[:4]) == ["t", "element", "from", "to"]
    assert len(s.events) == s.stats["events"] > 0
    assert s.complete and s.stop["reason"] == "finished" and s.t_final == 3.0
    # closed form: the road is sin(omega t), in units of the road amplitude (1 by default)
    road = s.outputs[:, s.output_names.index("road.road")]
    np.testing.assert_allclose(road, np.sin(2 * math.pi * 2.0 * s.t), rtol=0, atol=1e-14)
    # a switch is where the damper's relative velocity body.vz - wheel.vz crosses zero
    rel = s.events["body.vz"].to_numpy() - s.events["wheel.vz"].to_numpy()
    assert np.all(np.abs(rel) < 1e-12)
    assert set(s.events["element"]) == {"damper"}
    traj = s.trajectory()
    assert list(traj.columns) == ["t"] + s.state_names + s.output_names + ["mode"]


def test_simulate_exact_agrees_with_rk45_on_a_vehicle():
    kw = dict(preset="half-car", freq_hz=1.5, t_end=3.0, amplitude=0.02)
    a = jounce.simulate(method="exact", **kw)
    b = jounce.simulate(method="rk45", rtol=1e-12, atol=1e-14, **kw)
    assert len(a.events) == len(b.events) > 0
    assert np.max(np.abs(a.events["t"].to_numpy() - b.events["t"].to_numpy())) < 1e-9
    assert list(a.events["element"]) == list(b.events["element"])
    assert a.units["body.z"] == "m" and a.units["t"] == "s"


def test_simulate_matches_the_command_line(tmp_path):
    s = jounce.simulate(preset="quarter-car-stops", freq_hz=1.5, t_end=2.0, amplitude=0.04, dt=0.01)
    out = tmp_path / "sim"
    cli("simulate", "--preset", "quarter-car-stops", "--freq-hz", "1.5", "--t-end", "2",
        "--amplitude", "0.04", "--dt", "0.01", "--out", str(out))
    header, rows = read_csv(out / "trajectory.csv")
    assert header == ["t"] + s.state_names + s.output_names + ["mode"]
    got = np.column_stack([s.t, s.states, s.outputs])
    want = np.array([[float(v) for v in r[:-1]] for r in rows])
    assert np.array_equal(bits(got), bits(want))
    assert [r[-1] for r in rows] == s.modes
    eh, erows = read_csv(out / "events.csv")
    assert [float(r[0]) for r in erows] == list(s.events["t"])
    assert [r[1] for r in erows] == list(s.events["element"])


def test_friction_sticks_and_slips_alike_in_python_the_cli_and_a_model_file(tmp_path):
    """quarter-car-friction three ways (the preset in Python, the preset through the CLI, its
    model file with the friction written out in Python): one run, bit for bit; exact and
    RK45 agree on every stick and breakaway; the force column is the friction force, +-150 N
    sliding and within the static band sticking."""
    kw = dict(freq_hz=1.5, t_end=3.0, amplitude=0.04, dt=0.01)
    s = jounce.simulate(preset="quarter-car-friction", **kw)
    out = tmp_path / "sim"
    cli("simulate", "--preset", "quarter-car-friction", "--freq-hz", "1.5", "--t-end", "3",
        "--amplitude", "0.04", "--dt", "0.01", "--out", str(out))
    header, rows = read_csv(out / "trajectory.csv")
    want = np.array([[float(v) for v in r[:-1]] for r in rows])
    assert np.array_equal(bits(np.column_stack([s.t, s.states, s.outputs])), bits(want))
    events = pd.read_csv(out / "events.csv")
    assert list(events["element"]) == list(s.events["element"])
    sticks = events[events["to"].str.contains("stick")]
    assert len(sticks) >= 4
    f = s.outputs[:, s.output_names.index("strut_friction.force")]
    modes = np.array(s.modes)
    sliding = np.array(["strut_friction=slip" in m for m in modes])
    assert np.all(np.abs(np.abs(f[sliding]) - 150.0) < 1e-9)
    assert np.all(np.abs(f[~sliding]) <= 150.0 + 1e-9)
    # the model written in Python: quarter-car-stops plus the element
    m = jounce.preset("quarter-car-stops")
    d = json.loads(m.to_json())["spec"]
    d["name"] = "by-hand"
    d["elements"].append({"name": "strut_friction", "type": "friction", "top": "body",
                          "bottom": "wheel", "force": 150.0})
    path = tmp_path / "by-hand.json"
    path.write_text(json.dumps(d))
    h = jounce.simulate(model=str(path), **kw)
    assert np.array_equal(bits(h.states), bits(s.states))
    # RK45 at a tight tolerance switches within 1e-9 s of the exact integrator
    r = jounce.simulate(preset="quarter-car-friction", method="rk45", rtol=1e-12, atol=1e-14, **kw)
    assert list(r.events["element"]) == list(s.events["element"])
    assert np.max(np.abs(r.events["t"].to_numpy() - s.events["t"].to_numpy())) < 1e-9


def test_skyhook_switches_and_holds_alike_in_python_the_cli_and_a_model_file(tmp_path):
    """quarter-car-skyhook three ways (the preset in Python, the preset through the CLI, its
    model file with the damper written out in Python): one run, bit for bit; exact and RK45
    agree on every switch and hold; the force column is the law's while free (c_on or c_off
    times the rate) and the holding force while held."""
    kw = dict(freq_hz=5.0, t_end=1.5, amplitude=0.04, dt=0.001)
    s = jounce.simulate(preset="quarter-car-skyhook", **kw)
    out = tmp_path / "sim"
    cli("simulate", "--preset", "quarter-car-skyhook", "--freq-hz", "5", "--t-end", "1.5",
        "--amplitude", "0.04", "--dt", "0.001", "--out", str(out))
    header, rows = read_csv(out / "trajectory.csv")
    want = np.array([[float(v) for v in r[:-1]] for r in rows])
    assert np.array_equal(bits(np.column_stack([s.t, s.states, s.outputs])), bits(want))
    events = pd.read_csv(out / "events.csv")
    assert list(events["to"]) == list(s.events["to"])
    assert (events["to"].str.startswith("held")).sum() >= 3
    f = s.outputs[:, s.output_names.index("damper.force")]
    rate = s.states[:, s.state_names.index("body.vz")] - s.states[:, s.state_names.index("wheel.vz")]
    modes = np.array(s.modes)
    on = np.array(["damper=on" in m for m in modes])
    off = np.array(["damper=off" in m for m in modes])
    held = ~(on | off)
    assert on.any() and off.any() and held.any()
    assert np.allclose(f[on], 4000.0 * rate[on], rtol=1e-12, atol=1e-9)
    assert np.allclose(f[off], 600.0 * rate[off], rtol=1e-12, atol=1e-9)
    # held: the body is still, and the force lies between the two laws'
    assert np.all(np.abs(s.states[held, s.state_names.index("body.vz")]) < 1e-12)
    lo = np.minimum(4000.0 * rate[held], 600.0 * rate[held])
    hi = np.maximum(4000.0 * rate[held], 600.0 * rate[held])
    assert np.all((f[held] >= lo - 1e-6) & (f[held] <= hi + 1e-6))
    # the model written in Python: quarter-car-stops with the damper replaced
    m = jounce.preset("quarter-car-stops")
    d = json.loads(m.to_json())["spec"]
    d["name"] = "by-hand"
    d["elements"][1] = {"name": "damper", "type": "skyhook", "top": "body", "bottom": "wheel",
                        "c_on": 4000.0, "c_off": 600.0}
    path = tmp_path / "by-hand.json"
    path.write_text(json.dumps(d))
    h = jounce.simulate(model=str(path), **kw)
    assert np.array_equal(bits(h.states), bits(s.states))
    r = jounce.simulate(preset="quarter-car-skyhook", method="rk45", rtol=1e-12, atol=1e-14, **kw)
    assert list(r.events["to"]) == list(s.events["to"])
    assert np.max(np.abs(r.events["t"].to_numpy() - s.events["t"].to_numpy())) < 1e-9


def test_simulate_without_event_rows_keeps_the_grid_alone(tmp_path):
    kw = dict(preset="quarter-car-stops", freq_hz=1.5, t_end=2.0, amplitude=0.04, dt=0.01)
    full = jounce.simulate(**kw)
    grid = jounce.simulate(event_rows=False, **kw)
    # the grid's 201 instants, each row bit for bit the full run's row there (the full run
    # adds two rows at every event instant)
    assert len(grid.t) == 201 and len(full.t) == 201 + 2 * len(full.events)
    at_event = np.isin(full.t, full.events["t"].to_numpy())
    assert np.array_equal(bits(grid.t), bits(full.t[~at_event]))
    assert np.array_equal(bits(grid.states), bits(full.states[~at_event]))
    assert list(grid.events["t"]) == list(full.events["t"])
    # the command line's --no-event-rows writes the same rows
    out = tmp_path / "sim"
    cli("simulate", "--preset", "quarter-car-stops", "--freq-hz", "1.5", "--t-end", "2",
        "--amplitude", "0.04", "--dt", "0.01", "--no-event-rows", "--out", str(out))
    header, rows = read_csv(out / "trajectory.csv")
    want = np.array([[float(v) for v in r[:-1]] for r in rows])
    assert np.array_equal(bits(np.column_stack([grid.t, grid.states, grid.outputs])), bits(want))
    with pytest.raises(jounce.InvalidInputError, match="`event_rows`"):
        jounce.simulate(event_rows=0, **kw)


def test_simulate_errors_name_the_keyword():
    with pytest.raises(jounce.InvalidInputError, match="`freq_hz` = 0"):
        jounce.simulate(freq_hz=0.0, t_end=1.0)
    with pytest.raises(jounce.InvalidInputError, match="`t_end`"):
        jounce.simulate(freq_hz=1.0, t_end=float("nan"))
    with pytest.raises(jounce.InvalidInputError, match="`amplitude`.*required"):
        jounce.simulate(preset="half-car", freq_hz=1.0, t_end=1.0)
    with pytest.raises(jounce.InvalidInputError, match="`rtol`"):
        jounce.simulate(freq_hz=1.0, t_end=1.0, method="rk45", rtol=0.0)
    with pytest.raises(jounce.InvalidInputError, match="`method`"):
        jounce.simulate(freq_hz=1.0, t_end=1.0, method="euler")
    with pytest.raises(jounce.InvalidInputError, match="`dt`.*raise max_rows"):
        jounce.simulate(freq_hz=1.0, t_end=100.0, dt=1e-3, max_rows=1000)
    with pytest.raises(jounce.JounceError, match="budget|steps"):
        jounce.simulate(freq_hz=2.0, t_end=100.0, max_steps=10)


# ---------------------------------------------------------------- steady state


def test_a_long_run_obeys_the_mean_force_balance_of_eq15():
    # Eq. (15) of the paper: on the periodic orbit mean(y2) / half-peak-to-peak(y2)
    # = -2 (c+ - c-) f / k2 exactly (the mean force balance of the body), with y2 the
    # suspension's extension body.z - wheel.z. The paper's values come from its parameter file.
    text = cli("preset", "paper", "--params").stdout
    p = {k.strip(): float(v) for k, v in (l.split("=") for l in text.splitlines() if "=" in l and not l.startswith("#"))}
    f = 5.0
    dt = 1.0 / (f * 4096)
    s = jounce.simulate(preset="paper", freq_hz=f, t_end=60.0, dt=dt)
    # one period of the grid: the rows at event instants and the closing end point left out,
    # so every sample has the same weight
    k = s.t / dt
    grid = np.abs(k - np.round(k)) < 1e-6
    t = s.t[grid]
    ext = s.states[:, s.state_names.index("body.z")] - s.states[:, s.state_names.index("wheel.z")]
    y2 = ext[grid][(t >= 60.0 - 1.0 / f - 0.5 * dt) & (t < 60.0 - 0.5 * dt)]
    assert len(y2) == 4096
    slope = -2 * (p["c2_rebound"] - p["c2_compression"]) * f / p["k2"]
    ratio = np.mean(y2) / (0.5 * (y2.max() - y2.min()))
    assert abs(ratio - slope) < 1e-6 * abs(slope)


def test_steady_state_of_a_hopping_car_is_bounded_and_matches_the_cli(tmp_path):
    st = jounce.steady_state(preset="quarter-car-stops", freq_hz=1.5, amplitude=0.04)
    stats = st.statistics.set_index("name")
    assert abs(stats.loc["body.z", "max"]) < 1.0 and abs(stats.loc["body.z", "min"]) < 1.0
    assert st.stable
    assert st.spectral_radius == pytest.approx(np.max(np.abs(st.multipliers)), rel=1e-15)
    # independent: the run from rest, 300 periods on, sweeps the same range over a period
    T = 1.0 / 1.5
    s = jounce.simulate(preset="quarter-car-stops", freq_hz=1.5, t_end=300 * T, amplitude=0.04,
                        dt=T / 4096)
    last = s.t >= 299 * T
    for name in ("body.z", "wheel.z", "body.vz"):
        col = s.states[last, s.state_names.index(name)]
        assert abs(col.max() - stats.loc[name, "max"]) < 1e-6 * (1 + abs(col.max()))
        assert abs(col.min() - stats.loc[name, "min"]) < 1e-6 * (1 + abs(col.min()))
    out = tmp_path / "steady"
    cli("steady", "--preset", "quarter-car-stops", "--freq-hz", "1.5", "--amplitude", "0.04",
        "--out", str(out))
    header, rows = read_csv(out / "statistics.csv")
    assert header == list(st.statistics.columns)
    want = np.array([[float(v) for v in r[2:]] for r in rows])
    got = st.statistics.iloc[:, 2:].to_numpy(dtype=float)
    assert np.array_equal(bits(got), bits(want))
    _, frows = read_csv(out / "floquet.csv")
    assert np.array_equal(bits([float(r[1]) for r in frows]), bits(st.multipliers.real))
    # one period of every state and output, as period.csv holds it
    pheader, prows = read_csv(out / "period.csv")
    assert pheader == list(st.period.columns) and len(prows) == len(st.period) == 512
    want = np.array([[float(v) for v in r[:-1]] for r in prows])
    assert np.array_equal(bits(st.period.iloc[:, :-1].to_numpy(dtype=float)), bits(want))
    assert list(st.period["mode"]) == [r[-1] for r in prows]
    # the damper's force-velocity loop, as loops.csv holds it
    lheader, lrows = read_csv(out / "loops.csv")
    assert lheader == list(st.loops.columns) == ["phase", "t", "damper.velocity", "damper.force"]
    want = np.array([[float(v) for v in r] for r in lrows])
    assert np.array_equal(bits(st.loops.to_numpy(dtype=float)), bits(want))
    assert np.allclose(st.loops["damper.velocity"], st.period["body.vz"] - st.period["wheel.vz"],
                       rtol=0, atol=1e-12)
    # the statistics' range holds the waveform, and phase 0 is where the road crosses zero
    for name in ("body.z", "wheel.z"):
        assert st.period[name].max() <= stats.loc[name, "max"]
        assert st.period[name].min() >= stats.loc[name, "min"]
    assert st.period["road.road"].iloc[0] == 0.0


def test_method_rk45_is_used_by_steady_ride_and_sweep_as_on_the_command_line(tmp_path):
    kw = dict(preset="half-car", freq_hz=1.5, amplitude=0.02)
    ex = jounce.steady_state(**kw)
    rk = jounce.steady_state(**kw, method="rk45", rtol=1e-10)
    assert (ex.method, rk.method) == ("exact", "rk45")
    a = ex.statistics.iloc[:, 2:].to_numpy(dtype=float)
    b = rk.statistics.iloc[:, 2:].to_numpy(dtype=float)
    assert not np.array_equal(bits(a), bits(b))
    # each row is one variable: its statistics within 1e-8 of its size (Dopri5 at rtol 1e-10;
    # the harmonics' agreement is tested as complex amplitudes in tests/suite/cli.rs)
    n = 5  # mean, rms_alternating, half_peak_to_peak, min, max
    scale = np.max(np.abs(a[:, :n]), axis=1, keepdims=True)
    assert np.all(np.abs(a[:, :n] - b[:, :n]) <= 1e-8 * scale)
    out = tmp_path / "steady"
    cli("steady", "--preset", "half-car", "--freq-hz", "1.5", "--amplitude", "0.02",
        "--method", "rk45", "--out", str(out))
    _, rows = read_csv(out / "statistics.csv")
    assert np.array_equal(bits([[float(v) for v in r[2:]] for r in rows]), bits(b))
    rides = [jounce.ride(preset="half-car", road="bump:0.05:0.5", speed=15, length=20,
                         method=m, history=False) for m in ("exact", "rk45")]
    assert rides[1].method == "rk45"
    va, vb = (r.metrics["value"].to_numpy() for r in rides)
    assert not np.array_equal(bits(va), bits(vb))
    assert np.all(np.abs(va - vb) <= 1e-8 * np.maximum(np.abs(va), 1e-300))
    sw = [jounce.sweep(preset="quarter-car-stops", f_min=1, f_max=3, points=3, amplitude=0.03,
                       method=m) for m in ("exact", "rk45")]
    assert not np.array_equal(bits(sw[0]["amp_body.z"]), bits(sw[1]["amp_body.z"]))
    assert np.allclose(sw[0]["amp_body.z"], sw[1]["amp_body.z"], rtol=1e-8, atol=0)
    with pytest.raises(jounce.InvalidInputError, match="method"):
        jounce.steady_state(**kw, method="euler")
    with pytest.raises(jounce.InvalidInputError, match="rtol"):
        jounce.ride(road="bump:0.05:0.5", speed=15, length=20, method="rk45", rtol=0.0)


# ---------------------------------------------------------------- sweeps


def test_sweep_matches_the_command_line_file(tmp_path):
    for args, kw in [
        (["--preset", "paper", "--f-min", "1", "--f-max", "6", "--points", "6"],
         dict(preset="paper", f_min=1, f_max=6, points=6)),
        (["--preset", "half-car", "--param", "elements[1].slopes[0]", "--from", "1000",
          "--to", "3000", "--freq-hz", "1.5", "--amplitude", "0.02", "--points", "3"],
         dict(preset="half-car", param="elements[1].slopes[0]", from_=1000, to=3000,
              freq_hz=1.5, amplitude=0.02, points=3)),
    ]:
        out = tmp_path / f"sweep{len(args)}"
        cli("sweep", *args, "--out", str(out))
        df = jounce.sweep(**kw)
        header, rows = read_csv(out / "sweep.csv")
        assert list(df.columns) == header
        want = np.array([[float(v) for v in r] for r in rows])
        assert np.array_equal(bits(df.to_numpy(dtype=float)), bits(want))
        # and Python writes the very bytes
        plan = jounce.sweep_plan(**kw)
        mine = tmp_path / "mine.csv"
        jounce.write_sweep_csv(plan, df.to_numpy(dtype=float), mine)
        assert mine.read_bytes() == (out / "sweep.csv").read_bytes()


def test_sweep_progress_reports_and_changes_nothing(capsys):
    kw = dict(preset="paper", f_min=1, f_max=4, points=25)
    plain = jounce.sweep(**kw)
    shown = jounce.sweep(progress=True, **kw)
    assert np.array_equal(bits(plain.to_numpy(dtype=float)), bits(shown.to_numpy(dtype=float)))
    err = capsys.readouterr().err
    assert "sweep: 25/25 (100 %)" in err


def test_a_point_without_a_periodic_orbit_keeps_its_row_with_a_warning(tmp_path):
    # The paper's car without its spring: the asymmetric damper's mean force drives the body
    # away at a steady mean velocity, so no state repeats.
    d = jounce.preset("paper").to_dict()
    d["spec"]["elements"] = [e for e in d["spec"]["elements"] if e["name"] != "spring"]
    car = jounce.Model(json.dumps(d))
    kw = dict(model=car, f_min=1, f_max=3, points=3, amplitude=0.01)
    with pytest.warns(jounce.JounceWarning, match=r"3 of 3 points have no periodic orbit.*f_hz = 1\.0, 2\.0, 3\.0"):
        df = jounce.sweep(**kw)
    assert list(df["converged"]) == [0, 0, 0] and list(df["stable"]) == [0, 0, 0]
    assert df["mean_body.z"].isna().all() and df["spectral_radius"].isna().all()
    # the command line writes the same rows, and pandas reads its NaN as NaN
    model_file = tmp_path / "no-spring.toml"
    model_file.write_text(car.to_toml())
    out = tmp_path / "sw"
    cli("sweep", "--model", str(model_file), "--f-min", "1", "--f-max", "3", "--points", "3",
        "--amplitude", "0.01", "--out", str(out))
    frame = pd.read_csv(out / "sweep.csv")
    assert list(frame.columns) == list(df.columns)
    assert frame["mean_body.z"].isna().all() and list(frame["periods"]) == list(df["periods"])
    with pytest.raises(jounce.JounceError, match="may not repeat with the input's period"):
        jounce.steady_state(model=car, freq_hz=2, amplitude=0.01)


def test_frf_matches_the_command_line_file(tmp_path):
    out = tmp_path / "frf"
    cli("frf", "--preset", "half-car", "--outputs", "body.z.acc,front_damper.travel",
        "--f-min", "0.5", "--f-max", "25", "--points", "40", "--road", "iso8608:C",
        "--out", str(out))
    r = jounce.frf("half-car", outputs="body.z.acc,front_damper.travel", f_min=0.5, f_max=25,
                   points=40, road="iso8608:C")
    header, rows = read_csv(out / "frf.csv")
    assert list(r.table.columns) == header
    want = np.array([[float(v) for v in row] for row in rows])
    assert np.array_equal(bits(r.table.to_numpy(dtype=float)), bits(want))
    docs = pd.read_csv(out / "columns.csv")
    docs = docs[docs["file"] == "frf.csv"]
    assert dict(zip(docs["column"], docs["unit"])) == r.units
    rms = pd.read_csv(out / "rms.csv")
    assert dict(zip(rms["output"], rms["rms"])) == r.rms
    assert "20 m/s" in r.input
    # a list of names is the same request; the equivalent damping adds its column
    same = jounce.frf("half-car", outputs=["body.z.acc", "front_damper.travel"], f_min=0.5,
                      f_max=25, points=40, road="iso8608:C")
    assert same.table.equals(r.table)
    eq = jounce.frf("half-car", outputs="body.z", f_min=1, f_max=10, points=5,
                    regime="equivalent", amplitude=0.02)
    assert "front_damper.c_eq" in eq.table.columns and eq.rms is None
    with pytest.raises(jounce.InvalidInputError, match="`amplitude`"):
        jounce.frf("half-car", outputs="body.z", f_min=1, f_max=10, regime="equivalent")
    with pytest.raises(jounce.InvalidInputError, match="`outputs`"):
        jounce.frf("half-car", outputs="nope", f_min=1, f_max=10)


def test_sweep_errors_name_the_keyword():
    with pytest.raises(jounce.InvalidInputError, match="`f_max`.*greater than f_min"):
        jounce.sweep(f_min=5, f_max=1)
    with pytest.raises(jounce.InvalidInputError, match="`f_min`.*missing"):
        jounce.sweep(f_max=1)
    with pytest.raises(jounce.InvalidInputError, match="`points`"):
        jounce.sweep(f_min=1, f_max=2, points=1)
    with pytest.raises(jounce.InvalidInputError, match="`param`"):
        jounce.sweep(preset="half-car", param="elements[99].stiffness", from_=1, to=2,
                     freq_hz=1, amplitude=0.01, points=2)
    with pytest.raises(jounce.InvalidInputError, match="`from_`"):
        jounce.sweep(preset="half-car", param="gravity", to=2, freq_hz=1, amplitude=0.01)


@pytest.fixture(scope="module")
def client():
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_dask_sweep_is_bit_identical_to_the_local_sweep(client):
    kw = dict(preset="quarter-car-stops", f_min=0.8, f_max=3.0, points=12, amplitude=0.03)
    local = jounce.sweep(**kw)
    for tasks in (None, 5, 12):
        remote = jounce.sweep(client=client, tasks=tasks, **kw)
        assert list(remote.columns) == list(local.columns)
        assert np.array_equal(bits(remote.to_numpy(dtype=float)), bits(local.to_numpy(dtype=float)))
    # both workers took part
    assert len(client.scheduler_info()["workers"]) == 2
    paper = jounce.sweep(preset="paper", f_min=1, f_max=10, points=7)
    remote = jounce.sweep(preset="paper", f_min=1, f_max=10, points=7, client=client, tasks=3)
    assert np.array_equal(bits(remote.to_numpy(dtype=float)), bits(paper.to_numpy(dtype=float)))


def test_dask_ride_study_is_identical_to_the_local_study(client):
    kw = dict(preset="half-car", road="iso8608:C", speed=20.0, length=100.0, harmonics=200)
    local = jounce.ride_study(seeds=[1, 2, 3, 4], **kw)
    remote = jounce.ride_study(seeds=[1, 2, 3, 4], client=client, **kw)
    assert list(local["seed"]) == [1, 2, 3, 4]
    assert np.array_equal(bits(local.iloc[:, 1:].to_numpy(dtype=float)),
                          bits(remote.iloc[:, 1:].to_numpy(dtype=float)))
    # different seeds, different roads: the r.m.s. values differ
    assert local["body.acc.wk.rms"].nunique() == 4
    one = jounce.ride(road="iso8608:C", speed=20.0, length=100.0, harmonics=200, seed=3,
                      preset="half-car", history=False)
    assert one["body.acc.wk.rms"] == local.loc[2, "body.acc.wk.rms"]


def test_study_is_the_command_line_file_bit_for_bit(tmp_path, client):
    out = tmp_path / "study"
    cli("study", "--preset", "half-car", "--road", "iso8608:C", "--length", "150",
        "--speed", "15,25", "--seeds", "2..4", "--harmonics", "300",
        "--grid", "front_damper.slopes[0]=900:1500:2", "--grid", "body.mass=700,800",
        "--out", str(out))
    kw = dict(preset="half-car", road="iso8608:C", length=150, speed=[15, 25], seeds="2..4",
              harmonics=300, grid={"front_damper.slopes[0]": [900, 1500], "body.mass": [700, 800]})
    df = jounce.study(**kw)
    header, rows = read_csv(out / "study.csv")
    assert list(df.columns) == header
    want = np.array([[float(v) for v in r] for r in rows])
    assert want.shape == (8, len(header))
    assert np.array_equal(bits(df.to_numpy(dtype=float)), bits(want))
    # pandas reads the file to the same numbers; the units are those of columns.csv
    frame = pd.read_csv(out / "study.csv")
    assert np.array_equal(bits(frame.to_numpy(dtype=float)), bits(want))
    docs = pd.read_csv(out / "columns.csv")
    docs = docs[docs["file"] == "study.csv"]
    assert dict(zip(docs["column"], docs["unit"])) == df.attrs["units"]
    assert df.attrs["units"]["body.acc.wk.rms.mean"] == "m/s^2"
    # the same study stated as --grid strings, with seeds as a list, and on Dask
    same = jounce.study(preset="half-car", road="iso8608:C", length=150, speed=[15, 25],
                        seeds=[2, 3, 4], harmonics=300,
                        grid=["front_damper.slopes[0]=900:1500:2", "bodies[0].mass=700,800"])
    assert np.array_equal(bits(same.to_numpy(dtype=float)), bits(want))
    remote = jounce.study(client=client, tasks=3, **kw)
    assert np.array_equal(bits(remote.to_numpy(dtype=float)), bits(want))
    # a row's means are the plain rides' (the model with the values written in)
    car = jounce.preset("half-car").to_dict()
    damper = next(e for e in car["spec"]["elements"] if e["name"] == "front_damper")
    damper["slopes"][0] = 1500.0
    car["spec"]["bodies"][0]["mass"] = 800.0
    model = jounce.Model(json.dumps(car))
    rides = [jounce.ride(model=model, road="iso8608:C", length=150, speed=25, seed=s,
                         harmonics=300, history=False) for s in (2, 3, 4)]
    last = df.iloc[-1]
    assert (last["front_damper.slopes[0]"], last["body.mass"], last["speed_m_s"]) == (1500, 800, 25)
    for name in ("body.acc.wk.rms", "front_tyre.dynamic_load.ratio", "front_spring.travel.rms"):
        values = [r[name] for r in rides]
        assert last[f"{name}.mean"] == sum(values) / 3
        assert last[f"{name}.std"] == pytest.approx(float(np.std(values, ddof=1)), rel=1e-14)


def test_study_errors_name_the_keyword():
    kw = dict(preset="half-car", road="iso8608:C", length=100, speed=20)
    with pytest.raises(jounce.InvalidInputError, match="`grid` = damper.mass: the model has no body, element or track"):
        jounce.study(grid={"damper.mass": [1, 2]}, **kw)
    with pytest.raises(jounce.InvalidInputError, match="`seeds`"):
        jounce.study(seeds="5..1", **kw)
    with pytest.raises(jounce.InvalidInputError, match="`speed`"):
        jounce.study(**{**kw, "speed": [20, -1]})
    with pytest.raises(jounce.InvalidInputError, match="`seeds`.*random road"):
        jounce.study(**{**kw, "road": "bump:0.05:0.5"}, seeds=[1, 2])
    with pytest.raises(jounce.InvalidInputError, match="`right_seeds`.*one right-hand seed per seed"):
        jounce.study(**{**kw, "preset": "full-car"}, seeds=[1, 2], right_seeds=[3])
    with pytest.raises(jounce.InvalidInputError, match="`right_seeds`.*given twice"):
        jounce.study(**{**kw, "preset": "full-car"}, seeds="1..2", right_seeds="3,3")
    with pytest.raises(jounce.InvalidInputError, match="`right_seeds`.*no track whose name contains"):
        jounce.study(**kw, seeds=[1, 2], right_seeds=[3, 4])


def test_study_right_seeds_are_the_rides_right_seed():
    kw = dict(preset="full-car", road="iso8608:C", length=60, speed=20, harmonics=300)
    df = jounce.study(seeds=[4, 5], right_seeds=[9, 10], **kw)
    rides = [jounce.ride(seed=s, right_seed=r, history=False, **kw) for s, r in ((4, 9), (5, 10))]
    names = list(rides[0].metrics["name"])
    assert len(df.columns) == 1 + 2 * len(names)
    for name in names:
        assert df.iloc[0][f"{name}.mean"] == (rides[0][name] + rides[1][name]) / 2, name
    same = jounce.study(seeds=[4, 5], **kw)
    assert not np.array_equal(same.to_numpy(), df.to_numpy())


def test_shards_merge_into_the_unsharded_file(tmp_path):
    args = ["sweep", "--preset", "quarter-car-stops", "--f-min", "1", "--f-max", "3",
            "--points", "7", "--amplitude", "0.02"]
    cli(*args, "--out", str(tmp_path / "whole"))
    parts = []
    for k in (3, 1, 2):  # any order
        d = tmp_path / f"part{k}"
        cli(*args, "--shard", f"{k}/3", "--out", str(d))
        parts.append(str(d))
    cli("merge", "--out", str(tmp_path / "merged"), *parts)
    whole = (tmp_path / "whole" / "sweep.csv").read_bytes()
    assert (tmp_path / "merged" / "sweep.csv").read_bytes() == whole
    # missing, repeated and foreign parts are refused, and nothing is written
    p = cli("merge", "--out", str(tmp_path / "m2"), parts[0], parts[1], ok=False)
    assert p.returncode == 1 and "missing: " in p.stderr and not (tmp_path / "m2").exists()
    p = cli("merge", "--out", str(tmp_path / "m3"), parts[0], parts[0], parts[1], ok=False)
    assert p.returncode == 1 and "given twice" in p.stderr
    other = tmp_path / "other"
    cli(*args[:-1], "0.03", "--shard", "1/3", "--out", str(other))
    p = cli("merge", "--out", str(tmp_path / "m4"), str(other), parts[1], parts[2], ok=False)
    assert p.returncode == 1 and "another study" in p.stderr
    # an altered part (a row dropped) is caught by its manifest
    f = Path(parts[2]) / "sweep.csv"
    f.write_text("".join(f.read_text().splitlines(keepends=True)[:-1]))
    p = cli("merge", "--out", str(tmp_path / "m5"), *parts, ok=False)
    assert p.returncode == 1 and "rows where its manifest says" in p.stderr
    p = cli(*args, "--shard", "4/3", "--out", str(tmp_path / "bad"), ok=False)
    assert p.returncode == 1 and "--shard" in p.stderr


# ---------------------------------------------------------------- ride


def test_ride_over_a_bump_follows_the_bump_and_matches_the_cli(tmp_path):
    h, l, at, v = 0.05, 0.5, 5.0, 10.0
    r = jounce.ride(preset="half-car", road=f"bump:{h}:{l}", speed=v, length=30.0)
    assert r["duration"] == pytest.approx(3.0, rel=1e-15)
    hist = r.history
    assert list(hist.columns)[0] == "t" and r.history_units["t"] == "s"
    # the road height under the front wheel: the smooth-step bump, closed form
    road_cols = [c for c in hist.columns if c.startswith("road.")]
    assert road_cols
    x = hist["t"].to_numpy() * v
    s = np.clip((x - at) / (l / 2), 0, 2)
    z = np.where(s <= 1, h * (3 * s**2 - 2 * s**3), h * (1 - 3 * (s - 1) ** 2 + 2 * (s - 1) ** 3))
    z = np.where(s >= 2, 0.0, z)
    front = hist[road_cols[0]].to_numpy()
    assert np.max(np.abs(front - z)) < 1e-12
    assert r.psd is not None and r.psd_units["freq_hz"] == "Hz"
    out = tmp_path / "ride"
    cli("ride", "--preset", "half-car", "--road", f"bump:{h}:{l}", "--speed", str(v),
        "--length", "30", "--out", str(out))
    _, mrows = read_csv(out / "metrics.csv")
    assert [m[0] for m in mrows] == list(r.metrics["name"])
    assert np.array_equal(bits([float(m[1]) for m in mrows]), bits(r.metrics["value"]))
    with pytest.raises(jounce.InvalidInputError, match="`speed`"):
        jounce.ride(road="bump:0.05:0.5", speed=-1.0, length=10.0)
    with pytest.raises(jounce.InvalidInputError, match="`road`"):
        jounce.ride(road="cobbles", speed=10.0, length=10.0)
    with pytest.raises(jounce.InvalidInputError, match="`interp`"):
        jounce.ride(road="iso8608:C", speed=10.0, length=10.0, interp="spline")


def test_rotational_ride_metrics_are_the_command_lines_and_add_up_to_the_vtv(tmp_path):
    """`rotational=True` and `--rotational` are one computation: the same metrics, bit for
    bit; the vibration total value is the root sum of squares of the vertical Wk r.m.s. and
    the We-weighted pitch r.m.s. times 0.40 m/rad (ISO 2631-1, seat surface)."""
    kw = dict(road="iso8608:C", speed=20.0, length=100.0, seed=2, history=False)
    r = jounce.ride(preset="half-car-seat", rotational=True, **kw)
    out = tmp_path / "ride"
    cli("ride", "--preset", "half-car-seat", "--road", "iso8608:C", "--speed", "20",
        "--length", "100", "--seed", "2", "--rotational", "--out", str(out))
    _, mrows = read_csv(out / "metrics.csv")
    assert [m[0] for m in mrows] == list(r.metrics["name"])
    assert np.array_equal(bits([float(m[1]) for m in mrows]), bits(r.metrics["value"]))
    v = r._values
    assert v["seat.vtv"] == pytest.approx(np.hypot(v["seat.acc.wk.rms"], 0.40 * v["body.pitch.acc.we.rms"]), rel=1e-15)
    # without the flag: no rotational metrics, the others unchanged
    plain = jounce.ride(preset="half-car-seat", **kw)
    assert not [n for n in plain.metrics["name"] if ".we." in n or n.endswith(".vtv")]
    assert plain._values["seat.acc.wk.rms"] == v["seat.acc.wk.rms"]


def test_third_octave_is_the_command_lines_file_bit_for_bit(tmp_path):
    # ride: the Welch PSD's bands; frf: the response PSD's bands (`.psd` columns found).
    r = jounce.ride(preset="quarter-car-stops", road="iso8608:C", speed=20.0, length=100.0,
                    seed=3, history=False)
    out = tmp_path / "ride"
    cli("ride", "--preset", "quarter-car-stops", "--road", "iso8608:C", "--speed", "20",
        "--length", "100", "--seed", "3", "--third-octave", "--out", str(out))
    f = pd.read_csv(out / "third_octave.csv")
    t = jounce.third_octave(r.psd)
    assert list(t.columns) == list(f.columns)
    for c in f.columns:
        assert np.array_equal(bits(t[c]), bits(f[c])), c
    kw = dict(preset="half-car", outputs=["body.z.acc", "front_tyre.force"], f_min=0.5, f_max=20.0,
              points=40, road="iso8608:C")
    fr = jounce.frf(**kw)
    out = tmp_path / "frf"
    cli("frf", "--preset", "half-car", "--outputs", "body.z.acc,front_tyre.force", "--f-min", "0.5",
        "--f-max", "20", "--points", "40", "--road", "iso8608:C", "--third-octave", "--out", str(out))
    f = pd.read_csv(out / "third_octave.csv")
    t = jounce.third_octave(fr)
    assert t.equals(jounce.third_octave(fr.table))
    assert list(t.columns) == list(f.columns) == ["band_hz", "f_centre_hz", "f_lower_hz", "f_upper_hz",
                                                  "body.z.acc.rms", "front_tyre.force.rms"]
    for c in f.columns:
        assert np.array_equal(bits(t[c]), bits(f[c])), c
    with pytest.raises(jounce.InvalidInputError, match="no column nope"):
        jounce.third_octave(r.psd, columns=["nope"])


def test_a_ride_with_a_lead_in_matches_the_cli_and_starts_level(tmp_path):
    kw = dict(road="iso8608:C", speed=20.0, length=40.0, seed=2)
    r = jounce.ride(preset="half-car", lead_in=7.2, **kw)
    # the road proper starts after the lead-in and the 2.8 m between the axles: (7.2 + 2.8) / 20
    assert r.road_start == pytest.approx(0.5, abs=1e-15)
    hist = r.history
    roads = [c for c in hist.columns if c.startswith("road.")]
    assert len(roads) == 2 and all(hist[c].iloc[0] == 0.0 for c in roads)
    assert hist["t"].iloc[-1] == pytest.approx(2.5, abs=1e-9)
    assert jounce.ride(preset="half-car", **kw).road_start == 0.0
    out = tmp_path / "ride"
    p = cli("ride", "--preset", "half-car", "--road", "iso8608:C", "--speed", "20",
            "--length", "40", "--seed", "2", "--lead-in", "7.2", "--out", str(out))
    summary = json.loads(p.stdout)
    assert summary["road_start_s"] == r.road_start and summary["lead_in_m"] == 7.2
    _, mrows = read_csv(out / "metrics.csv")
    assert [m[0] for m in mrows] == list(r.metrics["name"])
    assert np.array_equal(bits([float(m[1]) for m in mrows]), bits(r.metrics["value"]))
    with pytest.raises(jounce.InvalidInputError, match="`lead_in`"):
        jounce.ride(preset="half-car", lead_in=-1.0, **kw)


@pytest.mark.parametrize(
    "call, keyword",
    [
        (lambda: jounce.simulate(freq_hz=1, t_end=1, max_steps=-1), "max_steps"),
        (lambda: jounce.simulate(freq_hz="x", t_end=1), "freq_hz"),
        (lambda: jounce.simulate(freq_hz=1, t_end=None), "t_end"),
        (lambda: jounce.simulate(freq_hz=1, t_end=1, max_rows=2.5), "max_rows"),
        (lambda: jounce.sweep(f_min=1, f_max=2, points=10**12), "points"),
        (lambda: jounce.sweep(f_min=1, f_max=2, points=-3), "points"),
        (lambda: jounce.sweep(f_min=1, f_max=2, points=3, client=object(), tasks=0), "tasks"),
        (lambda: jounce.ride(road="iso8608:C", speed=10, length=1e6, dt=1e-6), "length"),
        (lambda: jounce.ride(road="iso8608:Z", speed=10, length=10), "road"),
        (lambda: jounce.ride(road="profile:/nonexistent/p.csv", speed=10, length=10), "road"),
        (lambda: jounce.ride(road="iso8608:C", speed=10, length=10, seed=-1), "seed"),
        (lambda: jounce.ride(road="iso8608:C", speed=10, length=10, harmonics=10**9), "harmonics"),
        (lambda: jounce.ride_study(seeds=[], road="iso8608:C", speed=10, length=10), "seeds"),
        (lambda: jounce.ride_study(seeds=[1], road="iso8608:C", speed=10), "length"),
        (lambda: jounce.steady_state(freq_hz=float("inf")), "freq_hz"),
    ],
)
def test_hostile_keywords_raise_errors_that_name_them(call, keyword):
    with pytest.raises(jounce.InvalidInputError) as e:
        call()
    assert keyword in str(e.value), str(e.value)


def test_hostile_models_and_plans_are_refused(tmp_path):
    with pytest.raises(jounce.InvalidInputError, match="model"):
        jounce.Model("garbage")
    with pytest.raises(jounce.InvalidInputError, match="1 MiB"):
        jounce.Model("x" * (2 << 20))
    with pytest.raises(jounce.InvalidInputError, match="cannot read"):
        jounce.simulate(model=tmp_path, freq_hz=1, t_end=1)
    plan = jounce.sweep_plan(f_min=1, f_max=2, points=3)
    for a, b in [(2, 1), (0, 10)]:
        with pytest.raises(jounce.InvalidInputError, match="range"):
            plan.rows(a, b)
    tampered = plan.json.replace('"values":[1.0', '"values":[-1.0')
    assert tampered != plan.json
    with pytest.raises(jounce.InvalidInputError, match="f_min"):
        jounce._jounce.sweep_rows(tampered, 0, 1)


def test_tables_fall_back_to_numpy_without_pandas(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    s = jounce.simulate(freq_hz=2.0, t_end=1.0)
    assert isinstance(s.events, jounce.Table)
    assert s.events.columns[0] == "t" and isinstance(s.events["t"], np.ndarray)
    assert len(s.events) == s.stats["events"]


def test_dir_lists_the_public_names_only():
    names = dir(jounce)
    assert not {"np", "os", "sys", "json", "Dict", "Any", "warnings"} & set(names)
    assert set(names) == set(jounce.__all__) | {"__version__"}
    for name in names:
        assert getattr(jounce, name) is not None


@pytest.mark.parametrize("preset", ["paper", "quarter-car-stops", "half-car", "full-car", "half-car-seat",
                                    "quarter-car-friction", "quarter-car-skyhook", "quarter-car-skyhook-100hz"])
def test_modes_match_the_command_line_number_for_number(preset):
    """`jounce.modes` and `jounce modes --json` are one computation: the same dict."""
    py = jounce.modes(preset)
    out = cli("modes", "--preset", preset, "--json")
    assert json.loads(out.stdout) == py
    assert py["regimes"][0]["nominal"] and py["regime_count"] == len(py["regimes"])
    labels = {m["label"] for m in py["regimes"][0]["modes"]}
    assert "heave" in labels


def test_modes_name_the_regime_keyword_on_bad_input():
    with pytest.raises(jounce.InvalidInputError, match="regime"):
        jounce.modes("quarter-car-stops", regime="tyre=flying")


def test_a_seat_is_where_the_ride_is_weighted():
    """half-car-seat's ride is weighted at the seat unless `point` says otherwise: the default
    and point="seat" are one run, point="body" another (the cushion isolates the occupant
    above its 4.4 Hz resonance, so the seat's weighted r.m.s. differs from the body's)."""
    kw = dict(road="iso8608:C", speed=20.0, length=200.0, seed=3, history=False)
    default = jounce.ride("half-car-seat", **kw).metrics
    seat = jounce.ride("half-car-seat", point="seat", **kw).metrics
    body = jounce.ride("half-car-seat", point="body", **kw).metrics
    assert list(default["name"]) == list(seat["name"])
    assert list(default["value"]) == list(seat["value"])
    assert list(default["value"]) != list(body["value"])
    names = list(default["name"])
    assert any(n.startswith("seat.") for n in names), names


def test_ride_max_steps_is_the_flags_budget():
    # the keyword is checked as --max-steps is, and a budget the run outgrows stops it
    with pytest.raises(jounce.InvalidInputError, match="`max_steps`"):
        jounce.ride("quarter-car-stops", road="bump:0.05:0.3", speed=10, length=20, max_steps=0)
    with pytest.raises(jounce.JounceError, match=r"budget of 50;"):
        jounce.ride("quarter-car-stops", road="iso8608:C", speed=20, length=50, max_steps=50,
                    history=False)
    r = jounce.ride("quarter-car-stops", road="iso8608:C", speed=20, length=50, history=False)
    q = jounce.ride("quarter-car-stops", road="iso8608:C", speed=20, length=50, history=False,
                    max_steps=10_000_000)
    assert r.metrics.equals(q.metrics)
    with pytest.raises(jounce.InvalidInputError, match="`max_steps`"):
        jounce.ride_study("quarter-car-stops", seeds=[1], road="iso8608:C", speed=20,
                          length=50, max_steps=-3)
