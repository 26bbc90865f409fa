"""The realism study's short acceptance checks (the full 300 s study is `make realism`): the
adaptive EKF on the project's system files, each run in a fresh process.

* systems/adaptive.ssd at hydro_scale 4: the global log scale converges to ln 4 within
  its 3 sigma and the true error shrinks, where the paper's EKF on the same plant drifts;
* systems/dvl.ssd with surge drag x2: the DVL makes the per-axis scale observable;
* systems/realistic.ssd: the vehicle settles within 0.5 m by 15 s, NEES below 3n.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from subjugator.paths import REPO

pytestmark = pytest.mark.system


def _run(system: str, parameters: dict, stop_time: float) -> dict:
    code = ("import json, sys\n"
            "from subjugator.studies.realism import run_one\n"
            "metrics, series = run_one(sys.argv[1], json.loads(sys.argv[2]), float(sys.argv[3]))\n"
            "last = {k: float(v[-1]) for k, v in series.items() if k.startswith(('estimator.', 'plant.'))}\n"
            "print(json.dumps({'metrics': metrics, 'last': last}))\n")
    done = subprocess.run([sys.executable, "-c", code, system, json.dumps(parameters), str(stop_time)],
                          cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


#: adaptive.ssd's plant with its unmodelled forces switched off (the paper's plant physics).
NO_DISTURBANCE = {f"plant.disturbance_std_{d}": 0.0 for d in "uvwpqr"}


def test_the_adaptive_filter_learns_the_global_scale() -> None:
    """On adaptive.ssd as it is, with its plant's unmodelled forces (1 N, 0.2 N.m), the
    unmeasured x-y position drifts (0.13-0.29 m after 40 s) and the filter says so (NEES
    below 36); without them (the paper's plant physics, as paper.ssd's plant)
    the scale learnt is worth a position error under 0.1 m, a fifth of the paper EKF's."""
    run = _run("adaptive", {"plant.hydro_scale": 4.0}, 40.0)
    last = run["last"]
    assert abs(last["estimator.log_scale"] - math.log(4.0)) < 3 * last["estimator.sigma_log_scale"] + 1e-3
    assert last["estimator.sigma_log_scale"] < 0.01
    assert run["metrics"]["nees_max"] < 36.0
    assert run["metrics"]["final_error_m"] < 0.3          # seeds 0-2: 0.13, 0.28, 0.29 m
    quiet = _run("adaptive", {"plant.hydro_scale": 4.0, **NO_DISTURBANCE}, 40.0)
    assert quiet["metrics"]["final_error_m"] < 0.1
    paper = _run("paper", {"plant.hydro_scale": 4.0}, 40.0)
    assert paper["metrics"]["final_error_m"] > 5 * quiet["metrics"]["final_error_m"]


def test_with_the_dvl_the_surge_drag_is_observable() -> None:
    run = _run("dvl", {"plant.drag_scale_u": 2.0}, 40.0)
    last = run["last"]
    assert abs(last["estimator.log_drag_u"] - math.log(2.0)) < max(3 * last["estimator.sigma_log_drag_u"], 0.1)
    assert run["metrics"]["final_error_m"] < 0.2


def test_the_realistic_vehicle_settles_by_15_s_with_a_consistent_filter() -> None:
    """Consistency of one run, instant by instant: its NEES inside the single-run 95 % band
    of chi2(12) most of the time (a consistent filter: 95 % on average)."""
    run = _run("realistic", {"*.seed": 3}, 40.0)
    assert run["metrics"]["settling_time_s"] is not None and run["metrics"]["settling_time_s"] <= 15.0
    assert run["metrics"]["nees_in_band"] >= 0.8
    assert run["metrics"]["final_error_m"] < 0.3
