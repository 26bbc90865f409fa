"""Initialisation as FMI 2.0 hosts do it: the connected inputs hold their sources'
initial values before a unit leaves initialisation.

The adaptive EKF keeps its sample counters' values at initialisation and fuses a group
only when its counter changes.  At t = 0 every counter is 0; only the 100 Hz gyro
group (3 rows) has a new sample by t = 0.01 s.  Had the EKF left initialisation with
its counters at their start value -1, it would fuse every sensor (8 rows) at the first
step, where Ecos and OMSimulator, which set the inputs inside initialisation, fuse none
under Jacobi.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.reports.files import read_timeseries
from helpers import subjugator

#: estimator.nis_dim at t = 0, 0.01, 0.02 s on realistic.ssd: under Jacobi the EKF's first
#: step sees the plant's outputs at t = 0 (no new sample); under Gauss-Seidel the plant
#: has stepped first, and the gyro's first sample is new.
EXPECTED_NIS_DIM = {"jacobi": [0, 0, 3], "gauss-seidel": [0, 3, 3]}


@pytest.mark.parametrize("algorithm", sorted(EXPECTED_NIS_DIM))
def test_the_adaptive_ekf_fuses_only_new_samples_from_the_first_step(algorithm: str, tmp_path: Path) -> None:
    out = tmp_path / algorithm
    done = subjugator("run", "--system", str(SYSTEMS_DIRECTORY / "realistic.ssd"), "--algorithm", algorithm,
                      "--stop-time", "0.05", "--tracking-bound", "inf", "--no-plots", "--out", str(out))
    assert done.returncode == 0, done.stderr
    run = read_timeseries(out / "timeseries.csv")
    np.testing.assert_allclose(run.column("time")[:3], [0.0, 0.01, 0.02])
    assert run.column("estimator.nis_dim")[:3].tolist() == EXPECTED_NIS_DIM[algorithm]
    assert run.column("plant.count_gyro")[:3].tolist() == [0, 1, 2]
