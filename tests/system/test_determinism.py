"""Same system, parameters and seed: bit-identical results across runs and processes.

Each run is a separate ``subjugator run`` process; timeseries.csv holds every
recorded signal with 17 significant digits (round-trip exact), so equal
files mean equal doubles.  A run with another noise seed must differ, or
the comparison would prove nothing.
"""
from __future__ import annotations

import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from subjugator.paths import REPO
from subjugator.process import subjugator_command
from helpers import FULL_RATE_CSV_RUN

import numpy as np

#: 5 s of the paper's scenario: 500 steps, long enough for noise, saturation and the EKF to matter.
STOP_TIME = "5"


def _run(out: Path, *extra: str) -> bytes:
    done = subprocess.run(subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots",
                           "--stop-time", STOP_TIME, "--tracking-bound", "inf", "--out", str(out), *extra),
                          capture_output=True, text=True, timeout=180, cwd=REPO)
    assert done.returncode == 0, done.stderr
    return (out / "timeseries.csv").read_bytes()


def test_same_seed_gives_bit_identical_timeseries_and_another_seed_does_not(tmp_path: Path) -> None:
    runs = [(tmp_path / "a", ()), (tmp_path / "b", ()), (tmp_path / "seed1", ("--set", "plant.seed=1")),
            (tmp_path / "jacobi_a", ("--algorithm", "jacobi")), (tmp_path / "jacobi_b", ("--algorithm", "jacobi"))]
    with ThreadPoolExecutor(max_workers=2) as pool:
        a, b, other, jacobi_a, jacobi_b = pool.map(lambda run: _run(run[0], *run[1]), runs)
    assert a == b
    assert jacobi_a == jacobi_b
    assert a != other
    table = np.loadtxt(tmp_path / "a" / "timeseries.csv", delimiter=",", skiprows=1)
    assert table.shape[0] == 501
    assert np.all(np.isfinite(table))
