"""The tutorial's workflow in Python (docs/tutorial.md): a model, its modes, its frequency
response, rides on a random road and over a bump, a periodic steady state, and a damper
study, with a summary of each printed and the tables written as CSV into a folder.

    python workflow.py OUT_DIR

Run by the tests (python/tests/test_examples.py) on every CI run.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import jounce


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    # 1. A model: the preset, with its rebound slope raised by a fifth.
    spec = jounce.preset("quarter-car-stops").to_dict()
    damper = next(e for e in spec["spec"]["elements"] if e["name"] == "damper")
    damper["slopes"][2] *= 1.2
    car = jounce.Model(json.dumps(spec))
    (out / "suv.toml").write_text(car.to_toml())

    # 2. Modes of every regime the car can take at rest.
    modes = jounce.modes(model=car)
    def describe(m):
        # an overdamped mode (a real eigenvalue) has no damping ratio: its corner frequency
        if m["damping_ratio"] is None:
            return f"{m['label']} {m['kind']} {m['undamped_hz']:.3f} Hz"
        return f"{m['label']} {m['undamped_hz']:.3f} Hz (zeta {m['damping_ratio']:.3f})"

    for regime in modes["regimes"]:
        print(f"modes, {regime['regime']}: " + ", ".join(describe(m) for m in regime["modes"]))

    # 3. Frequency response of the linear system at rest on an ISO class C road at 20 m/s.
    frf = jounce.frf(model=car, outputs="body.z.acc,damper.travel,tyre.force", f_min=0.5,
                     f_max=30, road="iso8608:C", speed=20)
    frf.table.to_csv(out / "frf.csv", index=False)
    print("frf r.m.s. on class C:", {name: f"{v:.4g}" for name, v in frf.rms.items()})

    # 4. Rides: a random road and a bump.
    ride = jounce.ride(model=car, road="iso8608:C", speed=20, length=1000, seed=1,
                       history=False)
    ride.metrics.to_csv(out / "metrics.csv", index=False)
    print(f"ride: Wk r.m.s. {ride['body.acc.wk.rms']:.4f} m/s^2, "
          f"dynamic load ratio {ride['tyre.dynamic_load.ratio']:.4f}")
    bump = jounce.ride(model=car, road="bump:0.05:0.5", speed=10, length=30)
    print(f"bump: airborne {100 * bump['tyre.airborne_fraction']:.2f} % of the time, "
          f"peak travel {bump['spring.travel.peak']:.4f} m")

    # 5. The periodic steady state under a 3 cm road at 1.5 Hz.
    ss = jounce.steady_state(model=car, freq_hz=1.5, amplitude=0.03)
    print(f"steady: spectral radius {ss.spectral_radius:.4f} "
          f"({'stable' if ss.spectral_radius < 1 else 'unstable'}), "
          f"{ss.events_per_period} events per period")

    # 6. A damper study: five rebound slopes, two speeds, three seeds.
    study = jounce.study(model=car, road="iso8608:C", speed=[10, 20], length=500,
                         seeds="1..3", grid={"damper.slopes[2]": [2500, 3500, 4500, 5500, 6500]})
    study.to_csv(out / "study.csv", index=False)
    best = study.loc[study["body.acc.wk.rms.mean"].idxmin()]
    print(f"study: {len(study)} rows; most comfortable: damper.slopes[2] = "
          f"{best['damper.slopes[2]']:.0f} N s/m at {best['speed_m_s']:.0f} m/s "
          f"(Wk r.m.s. {best['body.acc.wk.rms.mean']:.4f} +- {best['body.acc.wk.rms.std']:.4f})")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
