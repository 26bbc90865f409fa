"""Pacing a run to the wall clock: an observer that holds each communication step
back until its start time, FACTOR times faster than real time.

A board in the loop then sees requests at the rate it would see them on the
vehicle.  Sleeping is coarse (the scheduler wakes a thread up to a few
hundred microseconds late), so the pacer sleeps until shortly before the
target and busy-waits the rest.
"""
from __future__ import annotations

import time

import numpy as np

from subjugator.errors import ExperimentError

from .execution import Execution, Observer

#: The last stretch before a step's start time is busy-waited rather than
#: slept, s: covers the wake-up latency of a sleeping thread on Linux.
SPIN_S = 1e-3


class WallClockPacer(Observer):
    """Real-time pacing, with how late each step started and the overruns."""

    def __init__(self, factor: float = 1.0) -> None:
        if not factor > 0.0:
            raise ExperimentError(f"real-time factor {factor!r}: must be positive (1 = real time)")
        self.factor = float(factor)
        self.period_s = float("nan")     # wall time of one step, known when the run starts
        self.overruns = 0
        self.lateness_s = np.zeros(0)
        self._origin: float | None = None
        self._start_time = 0.0

    def started(self, execution: Execution) -> None:
        self.period_s = execution.step_size / self.factor
        self.lateness_s = np.zeros(execution.steps)
        self._start_time = execution.start_time
        self._origin = None
        self._paced = 0

    def step_starting(self, k: int, t: float) -> None:
        now = time.perf_counter()
        if self._origin is None:          # the clock starts with the first step, after loading
            self._origin = now - (t - self._start_time) / self.factor
        target = self._origin + (t - self._start_time) / self.factor
        if target - now > SPIN_S:
            time.sleep(target - now - SPIN_S)
        while (now := time.perf_counter()) < target:
            pass
        lateness = now - target
        if lateness > self.period_s:      # started after the next step should have
            self.overruns += 1
        self.lateness_s[k] = lateness
        self._paced = k + 1

    def summary(self) -> dict[str, float | int]:
        """The pacing figures metrics.json reports: lateness percentiles and overruns."""
        late = self.lateness_s[:self._paced] if self._origin is not None else np.zeros(0)
        figures: dict[str, float | int] = {"real_time_factor": self.factor,
                                           "overrun_threshold_s": self.period_s, "overruns": self.overruns}
        if len(late):
            figures.update(lateness_p50_s=float(np.percentile(late, 50)),
                           lateness_p99_s=float(np.percentile(late, 99)),
                           lateness_max_s=float(np.max(late)))
        return figures
