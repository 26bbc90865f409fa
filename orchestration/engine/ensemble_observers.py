"""The standard observers of an ensemble's runs, for all runs at once.

Every run composed by Simulation watches its steps with a DivergenceCheck and then a
Recorder (.observers).  Called run by run, they cost more than a batched model's
step per run; so for the runs whose only per-step observers are those two, an
ensemble does what they do for all such runs at once: one finiteness test of every
run's latest outputs (a run that fails it, or that has bounds, is checked by its own
DivergenceCheck, which raises the error it would raise alone), and one row written
for all runs into one (steps + 1, runs, columns) array whose slices are the runs'
Recorder data.  Any other observer is called run by run as the loop would.
"""
from __future__ import annotations

import numpy as np

from .execution import Execution
from .observers import DivergenceCheck, Recorder


class BatchedRecording:
    """The DivergenceCheck and Recorder of the runs ``standard`` (row numbers), batched."""

    def __init__(self, executions: list[Execution], standard: list[int], latest: np.ndarray) -> None:
        self.latest = latest
        self.standard = np.array(standard, dtype=np.intp)
        self.checks: dict[int, DivergenceCheck] = {}
        self.recorders: dict[int, Recorder] = {}
        first = executions[standard[0]] if standard else executions[0]
        self.data = np.empty((first.steps + 1, len(executions), latest.shape[1] + 1))
        self.zeros = np.zeros(latest.shape[1])
        for r in standard:
            check, recorder = observed(executions[r])
            self.checks[r], self.recorders[r] = check, recorder
            self.data[0, r] = recorder.data[0]
            recorder.data = self.data[:, r, :]          # the run's rows, a view of the batch's
        self.bounded = {r for r, check in self.checks.items() if check._checks}
        self.is_standard = np.zeros(len(executions), dtype=bool)
        self.is_standard[self.standard] = True
        self.every = len(standard) == len(executions)

    def step_complete(self, rows: np.ndarray, k: int, t: float) -> dict[int, BaseException]:
        """The hooks of the standard runs among ``rows`` after step k - 1: returns the runs
        whose DivergenceCheck raised, with its error; the others' rows are recorded."""
        if not self.every:
            rows = rows[self.is_standard[rows]]
        failed: dict[int, BaseException] = {}
        finite = np.isfinite(self.latest[rows] @ self.zeros)
        suspects = set(rows[~finite].tolist()) if not finite.all() else set()
        if self.bounded:
            suspects |= self.bounded & set(rows.tolist())
        for r in suspects:
            try:
                self.checks[r].step_complete(k, t)
            except Exception as error:          # a DivergenceError, as the run alone would raise
                failed[r] = error
        if failed:
            rows = np.array([r for r in rows.tolist() if r not in failed], dtype=np.intp)
        self.data[k, rows, 0] = t
        self.data[k, rows, 1:] = self.latest[rows]
        for r in rows.tolist():
            self.recorders[r].rows = k + 1
        return failed


def observed(execution: Execution) -> tuple[DivergenceCheck, Recorder] | None:
    """The run's DivergenceCheck and Recorder if they are its only per-step observers, in
    that order (Simulation's composition), else None."""
    from .execution import Manipulator, Observer, _overrides
    stepping = [o for o in execution.observers if _overrides(o, Observer, "step_complete")]
    stepping += [o for o in execution.observers if _overrides(o, Observer, "step_starting")]
    stepping += [m for m in execution.manipulators if _overrides(m, Manipulator, "step_starting")]
    if len(stepping) == 2 and isinstance(stepping[0], DivergenceCheck) and isinstance(stepping[1], Recorder):
        return stepping[0], stepping[1]
    return None
