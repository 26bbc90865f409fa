"""Delayed measurements fused at their own instant: stored states and re-propagation.

A USBL fix arrives 0.5-2 s after its ping and is stamped with the ping instant.  Fusing it
on arrival as if it were current would compare a position of the past with the present
estimate: at 0.5 m/s a 1 s latency is a 0.5 m error, ten times the fix's noise.  The
method here is the exact one for a (linearised) filter, stored-state re-propagation
("filter recalculation", Gopalakrishnan et al., "Incorporating delayed and infrequent
measurements in extended Kalman filter based nonlinear state estimation", J. Process
Control 21(1), 2011, section 3.1): the filter keeps, for each step of the last
``horizon`` seconds, its state at the step's start and the step's inputs (forces,
measurements, the rows fused); a fix stamped t_s rewinds to the step that ends at t_s,
is fused there, and every later step is re-run with its own inputs and its own fixes.

Why this and not the alternatives: Larsen's extrapolation (Larsen et al. 1998) is exact
only for a linear time-invariant system with no other update in the delay, but the
gyro, compass and depth are fused at every step of the delay; an augmented state
(stochastic cloning, Roumeliotis and Burdick 2002) would need the compiled kernel's
state layout to carry a cloned position.  Re-propagation reuses the kernel's own step
unchanged, and costs one step per step of delay at each delayed fix: at 1 Hz with 1 s of
latency, twice the estimator's work.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass
class StoredStep:
    """One past step: the filter's state at its start and its inputs, and its fixes."""

    end_time: float
    start: tuple               # (x, P, thrust, sensitivity), copies
    forces: np.ndarray
    measurement: np.ndarray
    rows: tuple
    step_size: float
    fixes: list = field(default_factory=list)     # callables fuse(ekf), in arrival order


class DelayedFusion:
    """The stored steps of the last ``horizon`` seconds of an AdaptiveEKF, and the fusion of a
    fix at its stamp."""

    def __init__(self, ekf, horizon: float) -> None:
        self.ekf = ekf
        self.horizon = horizon
        self.steps: deque[StoredStep] = deque()
        self.replayed = 0           # steps re-run, since initialisation

    def _snapshot(self) -> tuple:
        e = self.ekf
        return (e.x.copy(), e.P.copy(), e.thrust.copy(), e.sensitivity.copy())

    def _restore(self, start: tuple) -> None:
        e = self.ekf
        e.x, e.P, e.thrust, e.sensitivity = (a.copy() for a in start)

    def step(self, end_time: float, forces: np.ndarray, measurement: np.ndarray, rows: tuple,
             step_size: float) -> None:
        """One filter step, stored for later rewinds."""
        if self.horizon > 0.0:
            self.steps.append(StoredStep(end_time, self._snapshot(), forces.copy(), measurement.copy(), rows,
                                         step_size))
            while self.steps and self.steps[0].end_time < end_time - self.horizon:
                self.steps.popleft()
        self.ekf.step(forces, measurement, rows, step_size)

    def predict(self, end_time: float, forces: np.ndarray, measurement: np.ndarray, step_size: float) -> None:
        """The first half of :meth:`step` (the filter's prediction), stored as a step whose
        rows :meth:`correct` gives: a step whose update runs in event mode."""
        if self.horizon > 0.0:
            self.steps.append(StoredStep(end_time, self._snapshot(), forces.copy(), measurement.copy(), (),
                                         step_size))
            while self.steps and self.steps[0].end_time < end_time - self.horizon:
                self.steps.popleft()
        self.ekf.predict(forces, step_size)

    def correct(self, measurement: np.ndarray, rows: tuple) -> None:
        """The second half of :meth:`step`: fuse ``rows`` of the step :meth:`predict` began
        (a rewind re-runs it whole, with these rows)."""
        if self.horizon > 0.0 and self.steps:
            self.steps[-1].rows = rows
        self.ekf.correct(measurement, rows)

    def fuse(self, stamp: float, fix: Callable, current_time: float, step_size: float) -> None:
        """Fuse ``fix`` (a callable that updates the filter) at ``stamp``: now, if the stamp is this
        step's end (or older than the stored steps: then now, the best left); else at the stored
        step ending at ``stamp``, re-running the steps after it."""
        index = self._index(stamp, step_size)
        if index is None or index == len(self.steps) - 1:
            if self.steps:
                self.steps[-1].fixes.append(fix)
            fix(self.ekf)
            return
        self.steps[index].fixes.append(fix)
        self._replay_from(index)

    def _index(self, stamp: float, step_size: float) -> int | None:
        """The stored step whose end is nearest ``stamp`` (within half a step), else None."""
        if not self.steps or stamp < self.steps[0].end_time - 0.5 * step_size:
            return None
        first = self.steps[0].end_time
        index = int(round((stamp - first) / step_size))
        index = min(max(index, 0), len(self.steps) - 1)
        while index > 0 and self.steps[index].end_time > stamp + 0.5 * step_size:
            index -= 1
        while index < len(self.steps) - 1 and self.steps[index].end_time < stamp - 0.5 * step_size:
            index += 1
        return index

    def _replay_from(self, index: int) -> None:
        """Rewind to the start of stored step ``index`` and re-run it and every later one,
        each with its fixes; the later steps' stored starts are renewed on the way."""
        self._restore(self.steps[index].start)
        for k in range(index, len(self.steps)):
            stored = self.steps[k]
            if k > index:
                stored.start = self._snapshot()
            self.ekf.step(stored.forces, stored.measurement, stored.rows, stored.step_size)
            for fix in stored.fixes:
                fix(self.ekf)
            self.replayed += 1
