"""Workload W with SciPy's solve_ivp: the paper's quarter car from rest for 30 s at 1, 2, 5, 10
and 20 Hz, every damper switch located by a terminal event on dy2/dt with the right direction,
then a restart in the other mode. Usage: python scipy_w.py METHOD OUT.json (METHOD: RK45, DOP853).
Writes the switching instants and `seconds`, W timed inside this process (one run).
"""
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

M1, M2, C1, K1, K2, CM, CP = 36.0, 240.0, 50.0, 160e3, 16e3, 515.0, 2750.0
RTOL, ATOL, T_END = 1e-10, 1e-12, 30.0


def matrix(c2):
    q = 1.0 / M1 + 1.0 / M2
    return np.array([
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-K1 / M1, K2 / M1, -C1 / M1, c2 / M1],
        [K1 / M1, -q * K2, C1 / M1, -q * c2],
    ])


def run(f_hz, method):
    w = 2.0 * math.pi * f_hz
    a = {False: matrix(CM), True: matrix(CP)}  # rebound?
    y = np.array([0.0, 0.0, -w, 0.0])
    t = 0.0
    # Eq. (12) at rest: d2y2/dt2 < 0, the damper starts in compression.
    rebound = False
    switches = []
    while t < T_END:
        A = a[rebound]

        def rhs(t, y, A=A):
            d = A @ y
            d[2] += w * w * math.sin(w * t)
            return d

        def guard(t, y):
            return y[3]

        guard.terminal = True
        guard.direction = -1.0 if rebound else 1.0
        sol = solve_ivp(rhs, (t, T_END), y, method=method, rtol=RTOL, atol=ATOL, events=guard)
        if not sol.success:
            raise RuntimeError(sol.message)
        if sol.status == 1 and len(sol.t_events[0]) > 0:
            t = float(sol.t_events[0][0])
            y = sol.y_events[0][0].copy()
            if t >= T_END:
                break
            switches.append(t)
            rebound = not rebound
        else:
            break
    return switches


def main():
    method = sys.argv[1] if len(sys.argv) > 1 else "DOP853"
    out = sys.argv[2] if len(sys.argv) > 2 else None
    start = time.perf_counter()
    runs = [{"f_hz": f, "switches": run(f, method)} for f in (1.0, 2.0, 5.0, 10.0, 20.0)]
    seconds = time.perf_counter() - start
    doc = json.dumps({"method": "scipy-" + method, "seconds": seconds, "runs": runs})
    if out:
        with open(out, "w") as fh:
            fh.write(doc)
    else:
        print(doc)


if __name__ == "__main__":
    main()
