"""Peers measured side by side in one run: W timed inside each process (each harness reports
its own median) and whole processes timed from outside (median of repeats).

Workload W: the paper's car from rest for 30 s at 1, 2, 5, 10 and 20 Hz, every switch located.
jounce's exact integrator, jounce's Dopri5 (rtol 1e-10), ode_solvers' Dopri5 driven segment by
segment (rtol 1e-10), diffsol's TSIT45 with its root finding (rtol 1e-10), SUNDIALS CVODE Adams
(rtol 1e-10, root finding with direction, re-init after each switch), SciPy solve_ivp RK45 and
DOP853 (rtol 1e-10, terminal events, restarts).
Switching instants are scored against the exact integrator. Run through benches/peers.sh.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
W = os.path.join(ROOT, "target", "release", "examples", "workload_w")
SCIPY = os.path.join(ROOT, "benches", "scipy_w.py")
CVODE = os.path.join(ROOT, "target", "cvode_w")
DIFFSOL = os.path.join(ROOT, "benches", "diffsol_w", "target", "release", "diffsol_w")


def timed(cmd, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run(cmd, check=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    tmp = tempfile.mkdtemp()
    methods = [
        # (name, command given an output file and the in-process repeats, process repeats,
        # in-process repeats)
        ("jounce exact", lambda o, r: [W, "exact", o, r], repeats, 200),
        ("jounce dopri5 (rtol 1e-10)", lambda o, r: [W, "rk45", o, r], repeats, 5),
        ("ode_solvers dopri5 segment-wise (rtol 1e-10)", lambda o, r: [W, "ode_solvers-dopri5", o, r], repeats, 5),
        ("diffsol tsit45 (rtol 1e-10)", lambda o, r: [DIFFSOL, o, r], repeats, 5),
        ("sundials cvode adams (rtol 1e-10)", lambda o, r: [CVODE, o, r], repeats, 5),
        ("scipy RK45 (rtol 1e-10)", lambda o, r: [sys.executable, SCIPY, "RK45", o], max(1, repeats // 2), 0),
        ("scipy DOP853 (rtol 1e-10)", lambda o, r: [sys.executable, SCIPY, "DOP853", o], max(1, repeats // 2), 0),
    ]
    results = []
    for name, cmd, n, inner in methods:
        out = os.path.join(tmp, name.split()[0] + str(len(results)) + ".json")
        # Whole processes, each doing W once; then (for the compiled harnesses) one process
        # that times W inside itself over `inner` repeats.
        wall = timed(cmd(out, "1"), n)
        if inner:
            subprocess.run(cmd(out, str(inner)), check=True)
        with open(out) as fh:
            results.append((name, wall, json.load(fh)))
    ref = results[0][2]
    base = results[0][1]
    inproc = ref["seconds"]
    print(f"Workload W: paper car from rest, 30 s at 1, 2, 5, 10, 20 Hz")
    print(f"in-process: W timed inside each harness (median); process: whole process, median of {repeats}")
    print(f"{'method':<48} {'in-process [s]':>14} {'x exact':>9} {'process [s]':>12} {'x exact':>9} {'switches':>9} {'max |dt| vs exact [s]':>24}")
    for name, wall, doc in results:
        n = 0
        worst = 0.0
        mismatch = False
        for run, rrun in zip(doc["runs"], ref["runs"]):
            a, b = run["switches"], rrun["switches"]
            n += len(a)
            if len(a) != len(b):
                mismatch = True
            for x, y in zip(a, b):
                worst = max(worst, abs(x - y))
        err = f"{worst:.2e}" + (" (count differs)" if mismatch else "")
        sec = doc.get("seconds", float("nan"))
        print(f"{name:<48} {sec:>14.5f} {sec / inproc:>9.1f} {wall:>12.4f} {wall / base:>9.1f} {n:>9} {err:>24}")


if __name__ == "__main__":
    main()
