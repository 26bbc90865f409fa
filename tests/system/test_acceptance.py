"""Closed-loop acceptance of the allocation and mission issue, through the master.

On the paper's scenario (EKF in the loop, and truth feedback on the Jacobi master,
which has no one-step preview of the reference): the heading within 10 deg of the
path's by 4 s, no motor reversal (more than 150 N within one step) over the whole
run, the paper's settling (position and velocity) within 11 s, and ITAE against
its target; the square and station-keeping missions within 0.3 m of their
reference after settling, with their figures.  results/paper/README.md gives the
measured values and how much of the EKF run's ITAE is sensor noise.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from helpers import run_metrics, subjugator

#: The issue's targets.
HEADING_WITHIN_10_DEG_BY_S = 4.0
SETTLING_S = 11.0
ITAE_EKF_TARGET = 550.0          # m s^2, paper.ssd, 300 s
ITAE_TRUTH_TARGET = 60.0         # m s^2, truth feedback on the Jacobi master
MISSION_BAND_M = 0.3


@pytest.fixture(scope="module")
def paper(tmp_path_factory) -> dict:
    """The default run, 300 s (ITAE weights the tail)."""
    return run_metrics(tmp_path_factory.mktemp("paper"))


@pytest.fixture(scope="module")
def truth_jacobi(tmp_path_factory) -> dict:
    """Truth feedback on the Jacobi master: ITAE is the approach alone (no steady error),
    so 40 s give the 300 s value to within 0.1 %."""
    return run_metrics(tmp_path_factory.mktemp("truth"), "--system", "systems/truth_feedback.ssd",
                       "--algorithm", "jacobi", "--stop-time", "40")


@pytest.mark.parametrize("run", ["paper", "truth_jacobi"])
def test_heading_reversals_and_settling(run: str, request) -> None:
    metrics = request.getfixturevalue(run)
    assert metrics["status"] == "ok"
    assert metrics["settling_time_heading_10deg_s"] <= HEADING_WITHIN_10_DEG_BY_S
    assert metrics["motor_reversals_whole_run"] == 0
    assert metrics["settling_time_combined_s"] <= SETTLING_S
    assert metrics["max_abs_thrust_N"] <= 107.0


def test_itae_with_the_ekf_in_the_loop_meets_the_target(paper) -> None:
    """669 m s^2 with the earlier gains and per-motor clipping; 547.9 measured (seed 0;
    about 490 of it is the tail after 12 s, the EKF's x-y drift and the master's
    one-step preview, which moves by +-5 m s^2 with the gains at an equal approach)."""
    assert paper["itae_m_s2"] <= ITAE_EKF_TARGET


def test_itae_with_truth_feedback_meets_the_target(truth_jacobi) -> None:
    """74 m s^2 with the earlier gains and per-motor clipping, 65.6 with the ``scale``
    allocation; 56.9 measured."""
    assert truth_jacobi["itae_m_s2"] <= ITAE_TRUTH_TARGET


def test_the_pd_keeps_every_motor_within_one_step_too(tmp_path) -> None:
    metrics = run_metrics(tmp_path, "--replace", "controller=pd", "--stop-time", "40")
    assert metrics["motor_reversals_whole_run"] == 0
    assert metrics["max_abs_thrust_N"] <= 107.0


@pytest.mark.parametrize("system, stop", [("square", "300"), ("station_keeping", "120")])
def test_missions_stay_within_0_3_m_of_their_reference(system: str, stop: str, tmp_path: Path) -> None:
    out = tmp_path / system
    done = subjugator("run", "--system", f"systems/{system}.ssd", "--stop-time", stop, "--out", str(out))
    assert done.returncode == 0, done.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["settling_time_s"] is not None
    assert metrics["max_position_error_after_settling_m"] < MISSION_BAND_M
    assert metrics["motor_reversals_whole_run"] == 0
    for figure in ("fig4_position.png", "fig6_control.png", "path_xy.png", "tracking_error.png"):
        assert (out / figure).stat().st_size > 10_000
