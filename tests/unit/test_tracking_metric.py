"""Tracking lost: a run whose vehicle leaves the path is not "ok"."""
from __future__ import annotations

import math

import numpy as np

from subjugator.reports.metrics import FIRST_LAP_S, TRACKING_BOUND_M, settling_time, tracking_lost

TIME = np.round(0.01 * np.arange(30001), 10)


def _error(after: float, level: float) -> np.ndarray:
    """3 m at the start, on the path (0.05 m) from 7 s, ``level`` from ``after`` on."""
    error = np.where(TIME < 7.0, 3.0, 0.05)
    return np.where(TIME >= after, level, error)


def test_a_vehicle_that_stays_on_the_path_keeps_tracking() -> None:
    error = _error(300.0, 0.05)
    settle = settling_time(TIME, error)
    assert settle == 7.0 and tracking_lost(TIME, error, settle) is None


def test_leaving_the_path_after_settling_is_tracking_lost_with_when_and_how_far() -> None:
    error = _error(150.0, 1.5)
    text = tracking_lost(TIME, error, settling_time(TIME, error))
    assert text == ("tracking lost: true position error 1.5 m at t = 150 s exceeds the bound 1 m after "
                    "settling at 7 s (largest 1.5 m)")
    assert tracking_lost(TIME, error, 7.0, bound=2.0) is None          # the bound is a parameter
    assert tracking_lost(TIME, error, 7.0, bound=math.inf) is None      # inf: not checked


def test_never_settling_is_tracking_lost_whatever_the_length_of_the_run() -> None:
    error = np.full(len(TIME), 3.0)
    assert settling_time(TIME, error) is None
    assert "never stayed below 0.5 m in the first 100 s" in tracking_lost(TIME, error, None)
    short = TIME <= FIRST_LAP_S / 2
    assert tracking_lost(TIME[short], error[short], None) == (
        "tracking lost: the true position error never stayed below 0.5 m up to t = 50 s, the end of the run "
        "(final error 3 m); a run that ends before the vehicle settles is not ok (--tracking-bound inf skips "
        "this check)")
    assert tracking_lost(TIME[short], error[short], None, bound=math.inf) is None
    assert TRACKING_BOUND_M == 1.0
