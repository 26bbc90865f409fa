"""A 10 N buoyancy offset, unknown to the controller: the steady-state depth error with and
without the SMC's integral action (fmus/controller/integral_action.py).

Without it the boundary layer balances the offset with s = phi d / K, a depth error of
phi d / (K lambda) = 0.2 x 10 / (180 x 3) = 3.7 mm with truth feedback (the offset over
the gain K / phi and lambda); with it the error goes to zero."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator import api
from subjugator.fmus.common.vehicle import NOMINAL

GRAVITY = 9.80665
#: B / W for 10 N more buoyancy than weight (the plant's g(eta), Fossen 2011 eq 4.6).
BUOYANCY_RATIO = 1.0 + 10.0 / (NOMINAL.mass * GRAVITY)
INTEGRAL = {f"controller.integral_rate_{d}": 0.5 for d in "uvwpqr"}


def steady_depth_error(system: str, integral: bool, stop_time: float) -> float:
    """Mean true depth error z - z_d over the last third of the run, m."""
    parameters = {"plant.buoyancy_ratio": BUOYANCY_RATIO, **(INTEGRAL if integral else {})}
    run = api.simulate(system, parameters=parameters, stop_time=stop_time)
    assert run.ok, run.result.error
    t = np.asarray(run["time"])
    error = np.asarray(run["plant.z"]) - np.asarray(run["guidance.z_d"])
    return float(np.mean(error[t >= 2.0 * stop_time / 3.0]))


def test_without_integral_action_the_offset_over_the_gain_remains() -> None:
    error = steady_depth_error("truth_feedback", False, 60.0)
    # buoyancy pushes up (negative z in NED): -phi d / (K lambda) = -3.7 mm
    assert error == pytest.approx(-0.2 * 10.0 / (180.0 * 3.0), rel=0.05)


def test_with_integral_action_the_depth_error_vanishes() -> None:
    assert abs(steady_depth_error("truth_feedback", True, 60.0)) <= 1e-4


def test_with_the_ekf_in_the_loop_the_depth_error_is_within_2_cm() -> None:
    """On the paper's system the EKF, whose model holds no offset, adds its own bias:
    a mean of -1.4 cm over 80-120 s without integral action and -0.85 cm with it (the
    integral removes the controller's share, the estimate's bias remains)."""
    without = steady_depth_error("paper", False, 120.0)
    with_integral = steady_depth_error("paper", True, 120.0)
    assert abs(with_integral) <= 0.02
    assert abs(with_integral) < abs(without)
