"""Ctrl-C reaches a run: SIGINT during a long call raises KeyboardInterrupt within a fraction
of a second (not when the run ends, not as a panic), in the first call of a process too, and
the next calls run normally (one that builds a car outside any run included).

Each case runs in a fresh interpreter, so that the signal reaches that process only.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent(
    """
    import os, signal, threading, time, sys
    import jounce
    call = {call!r}
    def run():
        if call == "simulate":
            return jounce.simulate("paper", freq_hz=2.0, t_end=1e6, dt=100.0)
        if call == "sweep":
            # (a sweep whose every point converges for seconds: the half car and the paper's
            # car at 0.5-20 Hz have points whose orbit search fails within about a second)
            return jounce.sweep("full-car", f_min=0.5, f_max=20.0, points=20000, amplitude=0.02)
        if call == "steady":
            return [jounce.steady_state("full-car", freq_hz=1.0 + k / 7, amplitude=0.02)
                    for k in range(10000)]
        return jounce.ride("full-car", road="iso8608:C", speed=20.0, length=4e4, history=False)
    threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    t0 = time.monotonic()
    try:
        run()
        print("FINISHED", time.monotonic() - t0)
    except KeyboardInterrupt:
        print("INTERRUPTED", time.monotonic() - t0)
    # The next call runs as usual (the stop request does not linger), one outside any run
    # (the modes assemble the car) included.
    print("MODES", len(jounce.modes("full-car")["regimes"]))
    r = jounce.simulate("paper", freq_hz=2.0, t_end=1.0)
    print("NEXT", len(r.events))
    """
)


@pytest.mark.parametrize("call", ["simulate", "sweep", "steady", "ride"])
def test_ctrl_c_interrupts_a_run_at_once(call):
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(call=call)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert "PanicException" not in p.stderr, p.stderr
    lines = dict(line.split(" ", 1) for line in p.stdout.split("\n") if " " in line)
    assert "INTERRUPTED" in lines, p.stdout + p.stderr
    # SIGINT at 1 s; KeyboardInterrupt well within half a second of it.
    assert float(lines["INTERRUPTED"]) < 1.5, p.stdout
    assert int(lines["MODES"]) > 0
    assert int(lines["NEXT"]) > 0
