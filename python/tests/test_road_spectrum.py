"""ISO 8608 roads as a user receives them (the road height column of a ride's history), against
the standard: they do not repeat within the run, and their spectrum is Gd(n).

References: ISO 8608's Gd(n) = Gd(n0) (n / n0)^-2 with Gd(n0) = 256e-6 m^3 for class C,
integrated over each octave band in closed form; the spectra and autocorrelations are
computed here by numpy's FFT, independently of jounce's own Welch estimate.
"""

from __future__ import annotations

import numpy as np
import pytest

import jounce

SPEED, LENGTH, DT = 20.0, 1000.0, 0.0025  # 0.05 m between rows: the profile's own samples
GD_N0_C, N0 = 256e-6, 0.1
SEEDS = range(1, 9)


def road(seed: int) -> np.ndarray:
    r = jounce.ride(preset="quarter-car-stops", road="iso8608:C", speed=SPEED, length=LENGTH, seed=seed, dt=DT)
    h = r.history
    assert r.history_units["road.road"] == "m"
    x = h["t"].to_numpy() * SPEED
    np.testing.assert_allclose(np.diff(x), SPEED * DT, rtol=1e-9)
    return h["road.road"].to_numpy()


@pytest.fixture(scope="module")
def roads():
    return [road(s) for s in SEEDS]


def test_an_iso_road_does_not_repeat_within_the_run(roads):
    dx = SPEED * DT
    for seed, z in zip(SEEDS, roads):
        n = len(z)
        # analytic signal of the road high-passed above 0.2 cycles/m
        spec = np.fft.fft(z - z.mean())
        f = np.fft.fftfreq(n, dx)
        spec[f < 0.2] = 0.0  # the negative frequencies too: the analytic signal
        za = np.fft.ifft(2 * spec)
        # its autocorrelation at every lag (zero-padded: linear, not circular), per overlap
        pad = np.fft.fft(za, 2 * n)
        acf = np.fft.ifft(pad * np.conj(pad))[:n] / (n - np.arange(n))
        rho = np.abs(acf) / np.abs(acf[0])
        lags = np.arange(n) * dx
        band = (lags >= 20.0) & (lags <= 500.0)
        worst = rho[band].max()
        # before the band frequencies were drawn, every road repeated after 1 / dn = 354.7 m
        # (this estimate gave 0.95 there for seed 1; 0.18 at worst now)
        assert worst < 0.3, (seed, worst, lags[band][rho[band].argmax()])


def test_iso_road_band_powers_match_the_standard(roads):
    dx = SPEED * DT
    n = len(roads[0])
    w = np.hanning(n)
    f = np.fft.rfftfreq(n, dx)
    powers = []
    for z in roads:
        p = np.abs(np.fft.rfft((z - z.mean()) * w)) ** 2 * 2 / np.sum(w**2) / n  # variance per bin
        powers.append(p)
    powers = np.array(powers)
    # octave bands 0.022 .. 2.816 cycles/m (the lowest octave, 11 bins starting at the road's
    # lowest frequency, loses a third of its power to the window's leakage below n_min)
    edges = 0.011 * 2.0 ** np.arange(1, 9)
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (f >= lo) & (f < hi)
        per_seed = powers[:, sel].sum(axis=1)
        want = GD_N0_C * N0**2 * (1 / lo - 1 / hi)
        se = per_seed.std(ddof=1) / np.sqrt(len(per_seed))
        assert abs(per_seed.mean() - want) < 4 * se, (lo, hi, per_seed.mean(), want, se)
