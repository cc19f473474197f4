"""The stiff-spring accuracy table of README *Accuracy limits*.

The quarter car `quarter-car-stops` with its spring at 1e3 ... 1e12 N/m (1.5 Hz, 0.02 m, from
rest) against the 50-digit reference of python/tests/test_stiff.py, for the exact integrator
and RK45 at rtol 1e-13: the worst relative error of the final state and the switch sequence.
The runs of 0.2 s at 1e11 and 1e12 N/m take the reference about 2 and 6 minutes.
A switch count in a cell is the integrator's, where its sequence is not the reference's;
where it is the reference's, the cell gives the largest difference of the switch instants.

    python benches/stiff_accuracy.py          # (with the jounce package and mpmath installed)
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "tests"))
import test_stiff as ref  # noqa: E402

import jounce  # noqa: E402

CASES = ref.CASES + [(1e12, 0.065), (1e12, 0.075), (1e12, 0.2)]

print("| spring [N/m] | run | switches (reference) | exact: error, switches | rk45: error, switches |")
print("|---|---|---|---|---|")
for k, t_end in CASES:
    events, final = ref.reference(k, t_end)
    cells = []
    for method, kw in (("exact", {}), ("rk45", dict(rtol=1e-13, atol=1e-15))):
        s = jounce.simulate(model=ref.model(k), freq_hz=ref.FREQ, t_end=t_end, amplitude=ref.AMP, method=method, **kw)
        err = np.max(np.abs(s.states[-1] - np.array(final)) / np.abs(final))
        same = list(zip(s.events["from"], s.events["to"])) == [(a, b) for _, a, b in events]
        if same and len(events):
            dt = np.max(np.abs(s.events["t"].to_numpy() - np.array([float(e[0]) for e in events])))
            cells.append(f"{err:.1e}, same (dt {dt:.0e} s)")
        else:
            cells.append(f"{err:.1e}, {'same' if same else len(s.events)}")
    print(f"| {k:g} | {t_end} s | {len(events)} | {cells[0]} | {cells[1]} |", flush=True)
