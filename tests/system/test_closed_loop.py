"""The paper's closed loop (Figure 3) through the fmpy master, on a shortened run.

The full 300 s run is `make run`; here 40 s cover the reaching phase (the
paper's 11 s) and a good part of the first lap.
"""
from __future__ import annotations

import csv
from pathlib import Path

import pytest

from helpers import run_metrics

STOP = "40"
SIGN_FUNCTION = [a for d in "uvwpqr" for a in ("--set", f"controller.phi_{d}=0")]


@pytest.fixture(scope="module")
def default_run(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("default")
    return out, run_metrics(out, "--stop-time", STOP)


def test_order_follows_figure_3(default_run) -> None:
    _, metrics = default_run
    assert metrics["order"] == ["guidance", "controller", "plant", "estimator"]


def test_reaches_the_path_within_the_papers_11_s(default_run) -> None:
    _, metrics = default_run
    assert metrics["status"] == "ok"
    assert metrics["settling_time_s"] is not None and metrics["settling_time_s"] <= 11.0
    assert metrics["final_position_error_m"] < 0.5


def test_motors_never_exceed_107_N(default_run) -> None:
    _, metrics = default_run
    assert 0.0 < metrics["max_abs_thrust_N"] <= 107.0


def test_ekf_follows_the_vehicle(default_run) -> None:
    _, metrics = default_run
    assert metrics["ekf_xy_error_rms_m"] <= 0.3
    assert metrics["ekf_xy_error_max_m"] < 1.0


def test_timeseries_has_every_connected_signal_and_the_truth(default_run) -> None:
    out, metrics = default_run
    with open(out / "timeseries.csv") as handle:
        header = next(csv.reader(handle))
        rows = sum(1 for _ in handle)
    for name in ("guidance.x_d", "controller.f_xL", "controller.s_u", "plant.x", "plant.yaw",
                 "plant.z_meas", "plant.applied_f_zB", "estimator.x", "estimator.P_yaw"):
        assert name in header
    assert rows == metrics["steps"] + 1 == 4001


def test_boundary_layer_removes_chattering(default_run, tmp_path) -> None:
    """Eq 21 with sat (phi > 0) against sgn (phi = 0): the paper's 'no chattering'."""
    _, smooth = default_run
    sign = run_metrics(tmp_path, "--stop-time", STOP, *SIGN_FUNCTION)
    assert smooth["thrust_total_variation_N_per_s"] <= 0.1 * sign["thrust_total_variation_N_per_s"]
