"""Stiff springs against a high-precision reference.

The quarter car `quarter-car-stops` with its suspension spring set to 1e3 ... 1e12 N/m under a
1.5 Hz, 0.02 m harmonic road from rest: a mode pair at up to 1.6e5 rad/s (damping ratio 1e-4)
beside the 3.3 Hz wheel-on-tyre mode, and a damper whose relative velocity is a difference of
two nearly equal velocities. The reference is written here, independently of jounce: the
equations of motion from the element laws, each damper regime's flow (state, forcing phases
and the regime's constant) as one 7x7 linear system integrated by its Taylor series in
50-digit arithmetic (mpmath) at 1/40 of the fastest period, every crossing of a breakpoint
(and every interior maximum that reaches one) located by bisection to 1e-30 s.

Checked: the switch sequence, the switch times, and the final state against the reference,
for the exact integrator and for RK45 at rtol 1e-13.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

mp = pytest.importorskip("mpmath").mp
import mpmath  # noqa: E402

import jounce  # noqa: E402

MB, MW, KT = 400.0, 45.0, 190000.0
SLOPES = (600.0, 1800.0, 4500.0, 1500.0)
BREAKPOINTS = (-0.1, 0.0, 0.15)
REGIMES = ("compression2", "compression1", "rebound1", "rebound2")
AMP, FREQ = 0.02, 1.5


def flows(k: float):
    """Each damper regime's 7x7 flow matrix on [zb, zw, vb, vw, sin, cos, 1]."""
    k, mb, mw, kt, amp = (mpmath.mpf(v) for v in (k, MB, MW, KT, AMP))
    w = 2 * mp.pi * mpmath.mpf(FREQ)
    c = [mpmath.mpf(s) for s in SLOPES]
    b = [mpmath.mpf(repr(v)) for v in BREAKPOINTS]
    # damper force F(v) = c_j v + d_j on regime j (between b[j-1] and b[j]), continuous, F(0) = 0
    d = [mpmath.mpf(0)] * len(c)
    for j in range(0, -1, -1):  # below the zero breakpoint b[1]
        d[j] = c[j + 1] * b[j] + d[j + 1] - c[j] * b[j]
    for j in range(3, len(c)):
        d[j] = c[j - 1] * b[j - 1] + d[j - 1] - c[j] * b[j - 1]
    out = []
    for cj, dj in zip(c, d):
        m = [[mpmath.mpf(0)] * 7 for _ in range(7)]
        m[0][2] = m[1][3] = mpmath.mpf(1)
        # body: -k (zb - zw) - F(vb - vw); wheel: +k (zb - zw) + F(vb - vw) + kt (road - zw)
        m[2][0], m[2][1], m[2][2], m[2][3], m[2][6] = -k / mb, k / mb, -cj / mb, cj / mb, -dj / mb
        m[3][0], m[3][1], m[3][2], m[3][3], m[3][6] = k / mw, -(k + kt) / mw, cj / mw, -cj / mw, dj / mw
        m[3][4] = kt * amp / mw
        m[4][5], m[5][4] = w, -w
        out.append(m)
    return out, b


def matvec(m, y):
    return [mpmath.fsum(m[i][j] * y[j] for j in range(7) if m[i][j]) for i in range(7)]


def taylor(m, y, dt):
    """The Taylor coefficients M^n y / n! of the flow from y, as many as exp(M dt) y takes (a
    term at s = dt below 1e-55 of the state). The same coefficients serve every s in [0, dt],
    so that locating a crossing sums scalar series instead of a 7x7 series per trial point."""
    term, coefs = list(y), [list(y)]
    scale = max(abs(v) for v in y)
    for n in range(1, 4000):
        term = [v / n for v in matvec(m, term)]
        coefs.append(term)
        if n > 8 and max(abs(v) for v in term) * abs(dt) ** n < mpmath.mpf(10) ** -55 * scale:
            return coefs
    raise RuntimeError("Taylor series did not converge")


def horner(c, s):
    """The series sum(c[n] s^n)."""
    acc = c[-1]
    for v in reversed(c[:-1]):
        acc = acc * s + v
    return acc


def state_at(coefs, s):
    """The state at offset s from the Taylor coefficients of `taylor`."""
    return [horner([a[i] for a in coefs], s) for i in range(len(coefs[0]))]


def flow(m, y, dt):
    """exp(M dt) y by its Taylor series."""
    return state_at(taylor(m, y, dt), dt)


def bisect(f, a, b, fa, tol):
    """A root of f in [a, b] (f(a) has sign fa's, f(b) the other), to tol: the bracket's end
    on f(b)'s side, so that a crossing's state is past the crossing and the next regime does
    not start on the side it came from (a midpoint on that side logged a pair of switches at
    one instant, a graze that is not there).

    The bracket shrinks by the Illinois method (regula falsi, the value kept twice in a row
    halved), with a bisection step whenever that would not halve the bracket every two steps:
    about a tenth of plain bisection's Taylor evaluations at the same tolerance."""
    fb = f(b)
    keep, width = 0, b - a
    for n in range(400):
        if b - a <= tol:
            break
        m = (a * fb - b * fa) / (fb - fa) if fb != fa else (a + b) / 2
        if n % 2 == 1:
            if b - a > width / 2 or not (a < m < b):
                m = (a + b) / 2
            width = b - a
        if not (a < m < b):
            m = (a + b) / 2
        fm = f(m)
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
            if keep == 1:
                fb /= 2
            keep = 1
        else:
            b, fb = m, fm
            if keep == -1:
                fa /= 2
            keep = -1
    else:
        raise RuntimeError("root bracket did not shrink to the tolerance")
    return b


def hermite(p0, m0, p1, m1, u):
    u2, u3 = u * u, u * u * u
    return (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (3 * u2 - 2 * u3) * p1 + (u3 - u2) * m1


def reference(k: float, t_end: float):
    """(events [(t, from, to)], final state [zb, zw, vb, vw]) from rest in `compression1`."""
    mp.dps = 50
    ms, b = flows(k)
    w_fast = math.sqrt(k * (1 / MB + 1 / MW))
    h = mpmath.mpf(2 * math.pi / max(w_fast, 2 * math.pi * 8.0) / 40)
    tol = mpmath.mpf(10) ** -30
    steps = {}
    y = [mpmath.mpf(0)] * 7
    y[5] = y[6] = mpmath.mpf(1)
    t, t_end, j = mpmath.mpf(0), mpmath.mpf(t_end), 1
    events = []

    def rel(y):
        return y[2] - y[3]

    # the relative velocity's rate: the difference of the flow's two velocity rows
    rows = [[a - b for a, b in zip(m[2], m[3])] for m in ms]

    def rel_rate(j, y):
        return mpmath.fsum(r * v for r, v in zip(rows[j], y) if r)

    r_end = None

    while t < t_end:
        m = ms[j]
        dt = min(h, t_end - t)
        if dt == h:
            if j not in steps:  # the step's propagator, column by column
                cols = [flow(m, [mpmath.mpf(int(i == c)) for i in range(7)], h) for c in range(7)]
                steps[j] = [[cols[c][i] for c in range(7)] for i in range(7)]
            y1 = matvec(steps[j], y)
        else:
            y1 = flow(m, y, dt)
        first = None
        # the relative velocity's rate at both ends (the end's serves the next step's start)
        r0 = r_end if r_end is not None else rel_rate(j, y)
        r_end = rel_rate(j, y1)
        series = []  # the step's Taylor coefficients, formed when a crossing is looked for

        def coefs(y=y, m=m, dt=dt):
            if not series:
                c = taylor(m, y, dt)
                rel_c = [a[2] - a[3] for a in c]
                # the state, the relative velocity and its rate along the step, in the time from t
                series.extend((c, rel_c, [n * v for n, v in enumerate(rel_c)][1:]))
            return series

        for side, bp in ((-1, b[j - 1] if j > 0 else None), (1, b[j] if j < len(b) else None)):
            if bp is None:
                continue

            def g(s, side=side, bp=bp):
                return side * (horner(coefs()[1], s) - bp)

            def dg(s, side=side):
                return side * horner(coefs()[2], s)

            g0, g1 = side * (rel(y) - bp), side * (rel(y1) - bp)
            root = None
            if g1 > 0:
                root = bisect(g, mpmath.mpf(0), dt, g0, tol)
            else:
                d0, d1 = side * r0, side * r_end
                if d0 > 0 and d1 < 0:
                    # an interior maximum; located unless the Hermite cubic (error ~1e-6 of the
                    # scale at 40 points per period) puts it far below the breakpoint
                    scale = abs(g0) + abs(g1) + dt * (abs(d0) + abs(d1))
                    top = max(hermite(g0, d0 * dt, g1, d1 * dt, mpmath.mpf(u) / 16) for u in range(17))
                    if top > -scale / 100:
                        s_max = bisect(dg, mpmath.mpf(0), dt, d0, tol)
                        if g(s_max) > 0:
                            root = bisect(g, mpmath.mpf(0), s_max, g0, tol)
            if root is not None and (first is None or root < first[0]):
                first = (root, side)
        if first is None:
            y, t = y1, t + dt
            continue
        s, side = first
        r_end = None  # a new regime from a new state
        y, t = state_at(coefs()[0], s), t + s
        events.append((t, REGIMES[j], REGIMES[j + side]))
        j += side
    return events, [float(v) for v in y[:4]]


def model(k: float) -> jounce.Model:
    d = jounce.preset("quarter-car-stops").to_dict()
    spec = d["spec"]
    (spring,) = [e for e in spec["elements"] if e["name"] == "spring"]
    assert spring["stiffness"] == 22000.0 and [b["mass"] for b in spec["bodies"]] == [MB, MW]
    spring["stiffness"] = k
    return jounce.Model(json.dumps(d))


# (spring rate, duration): 0.05 s (no switch but the first; the rate 1e12 logged 5362
# switches on rounding before the modes were balanced), 0.2 s at 1e10 (93 switches) and 1e11
# (295 switches; the exact integrator's state was 2.5e-9 off before the stiff spring's
# extension became a coordinate of its own, 6e-13 now).
CASES = [
    (1e3, 0.05),
    (1e6, 0.05),
    (1e9, 0.05),
    (1e10, 0.05),
    (1e11, 0.05),
    (1e12, 0.05),
    (1e10, 0.2),
    (1e11, 0.2),
]


@pytest.mark.parametrize("k,t_end", CASES)
def test_stiff_springs_match_a_50_digit_reference(k, t_end):
    events, final = reference(k, t_end)
    m = model(k)
    runs = {
        "exact": jounce.simulate(model=m, freq_hz=FREQ, t_end=t_end, amplitude=AMP, method="exact"),
        "rk45": jounce.simulate(
            model=m, freq_hz=FREQ, t_end=t_end, amplitude=AMP, method="rk45", rtol=1e-13, atol=1e-15
        ),
    }
    for name, s in runs.items():
        ev = s.events
        assert list(zip(ev["from"], ev["to"])) == [(a, b) for _, a, b in events], name
        if len(events):
            dt = np.abs(ev["t"].to_numpy() - np.array([float(e[0]) for e in events]))
            # a switch where the relative velocity barely leaves zero is located to ~1e-8 s
            assert dt.max() < 1e-7, (name, dt.max())
        x = s.states[-1]
        assert s.t[-1] == t_end
        scale = np.abs(final)
        err = np.abs(x - np.array(final)) / scale
        assert err.max() < 1e-9, (name, k, t_end, err)


def test_the_stiffest_spring_through_its_whole_chatter():
    """1e12 N/m to 0.075 s: the 929 damper switches of the chatter (0.0556 to 0.0741 s), the
    relative velocity leaving zero by as little as 1.1e-11 m/s (the first excursion) and
    3.8e-11 m/s (the last). Before the spring's extension was a coordinate of its own the
    exact integrator's state was 9.3e-10 off at 0.065 s; before that coordinate was handed
    from mode to mode at the switches (instead of formed again from the two displacements,
    adding about 1e-13 m/s to the relative velocity at each), the last dips came out 6e-11
    m/s too deep, their switches up to 2.6e-7 s late and one dip too many (931 switches).
    RK45 at rtol 1e-13 carries 2.8e-11 m/s of error in the relative velocity, more than the
    shallowest excursions, and misses switches, so it is not held to this reference."""
    k, t_end = 1e12, 0.075
    events, final = reference(k, t_end)
    assert len(events) > 900
    s = jounce.simulate(model=model(k), freq_hz=FREQ, t_end=t_end, amplitude=AMP, method="exact")
    ev = s.events
    assert list(zip(ev["from"], ev["to"])) == [(a, b) for _, a, b in events]
    dt = np.abs(ev["t"].to_numpy() - np.array([float(e[0]) for e in events]))
    # measured 3.7e-11 s at the shallowest dips, where the relative velocity crosses zero at
    # 1e-4 m/s^2
    assert dt.max() < 1e-9, dt.max()
    x = s.states[-1]
    err = np.abs(x - np.array(final)) / np.abs(final)
    assert err.max() < 1e-9, err
