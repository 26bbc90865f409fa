"""How an ensemble steps one component of all its runs (orchestration/engine/ensemble.py).

Three ways, chosen per component once the runs are initialised:

* :class:`BatchedStepper`: an adapter (fmus/common/ensemble_models.py) steps every run
  in one kernel call, on the runs' value stores stacked into one array; the connected
  inputs are gathered for all runs with one indexing, the outputs scattered likewise.
* :class:`SharedStepper`: a component with no connected input whose runs hold the same
  values in every variable after initialisation (the guidance of a noise study) computes
  the same outputs in every run, so one instance steps and its outputs are copied to all.
* :class:`PerRunStepper`: every run's own instance, stepped as the in-process loop does.

Each returns, from ``step``, the runs that failed and why (a CoSimulationError, as
the in-process loop would have raised); the ensemble ends those runs and steps on.
"""
from __future__ import annotations

import numpy as np

from subjugator.errors import RUN_FAILURES, CoSimulationError

from .inprocess import ModelUnit


class PerRunStepper:
    """Each run's unit, one after the other."""

    def __init__(self, units: list[ModelUnit]) -> None:
        self.units = units

    def write(self, rows: np.ndarray) -> None:
        for r in rows:
            self.units[r].write_inputs()

    def step(self, rows: np.ndarray, t: float, h: float) -> dict[int, BaseException]:
        failures = {}
        for r in rows:
            try:
                self.units[r].step(t, h)
            except RUN_FAILURES as error:
                failures[int(r)] = error
        return failures

    def read(self, rows: np.ndarray) -> None:
        for r in rows:
            self.units[r].read_outputs()


class SharedStepper:
    """One unit steps for all runs; its outputs are copied into every run's row."""

    def __init__(self, units: list[ModelUnit], leader: int, latest: np.ndarray, outputs: slice) -> None:
        self.leader, self.row = units[leader], leader
        self.latest, self.outputs = latest, outputs

    def write(self, rows: np.ndarray) -> None:
        """Nothing is connected to it."""

    def step(self, rows: np.ndarray, t: float, h: float) -> dict[int, BaseException]:
        try:
            self.leader.step(t, h)
        except RUN_FAILURES as error:
            return {int(r): error for r in rows}
        return {}

    def read(self, rows: np.ndarray) -> None:
        self.leader.read_outputs()                # into the leader's row, whether or not its run goes on
        self.latest[rows, self.outputs] = self.latest[self.row, self.outputs]


def shareable(units: list[ModelUnit]) -> bool:
    """Whether every run's unit computes what the first one does: nothing connected to it,
    and every value of its store the same (parameters, starts, initial outputs)."""
    first = units[0]
    if len(first.real_sources) or first.connected_integer_inputs:
        return False
    stores = first.slave.value_stores
    for unit in units[1:]:
        other = unit.slave.value_stores
        if other.real != stores.real or other.integer != stores.integer:
            return False
        if any(getattr(unit.slave, n, None) != getattr(first.slave, n, None)
               for n in getattr(first.slave, "_strings", ())):
            return False
    return True


class BatchedStepper:
    """An adapter of ensemble_models stepping all runs at once on their stacked stores."""

    def __init__(self, name: str, model, units: list[ModelUnit], latest: np.ndarray, outputs: slice) -> None:
        self.name, self.model, self.units = name, model, units
        self.latest, self.outputs = latest, outputs
        self.reals = np.array([u.slave.value_stores.real for u in units], dtype=float)
        self.integers = np.array([u.slave.value_stores.integer for u in units], dtype=np.int64)
        first = units[0]
        self.input_positions, self.sources = first.real_input_positions, first.real_sources
        self.real_outputs = np.array(first.real_output_positions, dtype=np.intp)
        self.integer_outputs = np.array(first.integer_output_positions, dtype=np.intp)
        width = len(self.real_outputs)
        self.real_columns = slice(outputs.start, outputs.start + width)
        self.integer_columns = slice(outputs.start + width, outputs.stop)

    def write(self, rows: np.ndarray) -> None:
        if len(self.sources):
            if len(rows) == len(self.reals):      # every run: one gather, no index of rows
                self.reals[:, self.input_positions] = self.latest[:, self.sources]
            else:
                self.reals[rows[:, None], self.input_positions] = self.latest[rows[:, None], self.sources]

    def step(self, rows: np.ndarray, t: float, h: float) -> dict[int, BaseException]:
        refused = self.model.step(self.reals, self.integers, rows, t, h)
        return {r: CoSimulationError(self.name, "do_step", t, "discard", texts) for r, texts in refused.items()}

    def read(self, rows: np.ndarray) -> None:
        if len(rows) == len(self.reals):
            self.latest[:, self.real_columns] = self.reals[:, self.real_outputs]
            if len(self.integer_outputs):
                self.latest[:, self.integer_columns] = self.integers[:, self.integer_outputs]
            return
        self.latest[rows, self.real_columns] = self.reals[rows[:, None], self.real_outputs]
        if len(self.integer_outputs):
            self.latest[rows, self.integer_columns] = self.integers[rows[:, None], self.integer_outputs]
