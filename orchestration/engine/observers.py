"""The standard observers: recording, the divergence check and timing.

Real-time pacing is :mod:`.pacing`.
"""
from __future__ import annotations

import math
import time as clock
import warnings
from typing import Callable, Mapping

import numpy as np

from subjugator.errors import BoundError, DivergenceError

from .execution import Execution, Observer


class Recorder(Observer):
    """Every communication point's latest outputs, one row each (first column time)."""

    def __init__(self) -> None:
        self.data = np.empty((0, 1))
        self.rows = 0
        self._latest = np.zeros(0)

    def started(self, execution: Execution) -> None:
        self.data = np.empty((execution.steps + 1, len(execution.columns)))
        self._latest = execution.latest
        self.step_complete(0, execution.start_time)

    def step_complete(self, k: int, t: float) -> None:
        row = self.data[k]
        row[0] = t
        row[1:] = self._latest
        self.rows = k + 1

    def recorded(self) -> np.ndarray:
        return self.data[:self.rows]


def first_non_finite(values: np.ndarray, zeros: np.ndarray) -> int | None:
    """The index of the first NaN or +-Inf in ``values`` (``zeros`` as long), None if none.

    0 * x is 0 for every finite x and NaN for NaN and +-Inf, so the dot
    product with zeros is finite exactly when every value is (and, unlike a
    sum, it cannot overflow): one call per step, and the search for the
    column only when it fails.
    """
    if math.isfinite(values.dot(zeros)):
        return None
    finite = np.isfinite(values)
    return None if finite.all() else int(np.argmin(finite))


# inf * 0 above is meant: numpy's "invalid value" warning for it would only
# precede the DivergenceError that reports the value (filtered for this module only).
warnings.filterwarnings("ignore", "invalid value encountered in dot", RuntimeWarning, module=__name__)


class DivergenceCheck(Observer):
    """Ends the run when an output becomes non-finite or leaves its bound (SI units).

    It must come before a Recorder among the observers, so that the offending
    row is not kept.
    """

    def __init__(self, bounds: Mapping[str, float] | None = None) -> None:
        self.bounds = dict(bounds or {})
        for name, limit in self.bounds.items():
            if not (isinstance(limit, (int, float)) and math.isfinite(limit) and limit > 0):
                raise BoundError(f"bound {name}={limit!r}: the bound must be a positive number")

    def check_names(self, signals: list[str]) -> None:
        """Refuse a bound on a signal that ``signals`` (component.output) does not hold."""
        from .manipulators import EVERY_SIGNAL, closest
        for name in self.bounds:
            if name not in signals:
                close = closest(name, signals)
                raise BoundError(f"bound {name}: no such signal; closest: {', '.join(close) if close else 'none'} "
                                 f"({EVERY_SIGNAL})")

    def started(self, execution: Execution) -> None:
        self._latest = execution.latest
        self._names = execution.columns[1:]
        self._zeros = np.zeros(len(self._latest))
        self._checks = [(self._names.index(k), v) for k, v in self.bounds.items() if k in self._names]
        self.step_complete(0, execution.start_time)

    def step_complete(self, k: int, t: float) -> None:
        latest = self._latest
        bad = first_non_finite(latest, self._zeros)
        if bad is not None:
            raise DivergenceError(f"{self._names[bad]} became {float(latest[bad])!r} at t = {t:.6g} s")
        for index, limit in self._checks:
            if abs(latest[index]) > limit:
                raise DivergenceError(f"{self._names[index]} = {latest[index]:.6g} exceeds its bound "
                                      f"{limit:g} at t = {t:.6g} s")


class Stopwatch(Observer):
    """Set-up time (run() to step 0: load, instantiate, initialise, wire) and loop time."""

    def __init__(self) -> None:
        self.setup_time_s = math.nan
        self.loop_time_s = math.nan
        self._loop_start = math.nan

    def started(self, execution: Execution) -> None:
        self._loop_start = clock.perf_counter()
        self.setup_time_s = self._loop_start - execution.run_started_at

    def finished(self, execution: Execution, error: BaseException | None) -> None:
        if not math.isnan(self._loop_start):
            self.loop_time_s = clock.perf_counter() - self._loop_start


class Progress(Observer):
    """Calls ``report(steps done, steps in all)`` every ``every`` steps and at the end."""

    def __init__(self, report: Callable[[int, int], None], every: int = 500) -> None:
        self.report, self.every, self.total = report, max(1, every), 0

    def started(self, execution: Execution) -> None:
        self.total = execution.steps
        self.report(0, self.total)

    def step_complete(self, k: int, t: float) -> None:
        if k % self.every == 0:
            self.report(k, self.total)

    def finished(self, execution: Execution, error: BaseException | None) -> None:
        self.report(execution.completed_steps, self.total)
