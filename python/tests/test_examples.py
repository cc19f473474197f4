"""The Python example scripts run as documented, and what they write is read back."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_workflow_example_runs_and_writes_its_tables(tmp_path):
    p = subprocess.run([sys.executable, str(EXAMPLES / "workflow.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    for want in ("modes, ", "heave", "frf r.m.s. on class C", "ride: Wk r.m.s.", "bump: airborne",
                 "steady: spectral radius", "study: 10 rows"):
        assert want in p.stdout, (want, p.stdout)
    study = pd.read_csv(tmp_path / "study.csv")
    assert list(study["damper.slopes[2]"].unique()) == [2500, 3500, 4500, 5500, 6500]
    assert len(pd.read_csv(tmp_path / "frf.csv")) == 200
    assert (tmp_path / "suv.toml").read_text().count("[[elements]]") == 5
