"""What the models that step many runs at once share: their arguments stacked run by run,
and a batched kernel call whose failure is traced to its run.

An ensemble (orchestration/engine/ensemble.py) steps N runs of one system together.  A
model that can be batched is stepped for all N by one call of its kernel's ``*_batch``
export, whose leading axis is the run and which calls, for each run, the very function
the model's FMU calls (paper_plant_kernel.paper_step_batch, sliding_law_kernel.
sliding_mode_outputs_batch, kalman_flow_kernel.filter_step_batch): the equations stay
written once, and each run's numbers are its FMU's to the bit.  The adapters
(fmus/plant/plant_ensemble.py, fmus/controller/smc_ensemble.py,
fmus/estimator/ekf_ensemble.py) read the constants and the state from the N slaves
that the ensemble has initialised, and then step on the runs' value stores stacked as
one (N, R) array, reading their inputs from it and writing their outputs into it where
the FMU would.
"""
from __future__ import annotations

from typing import Callable, Protocol, Sequence

import numpy as np


class BatchedModel(Protocol):
    """One component of every run of an ensemble, stepped at once."""

    def step(self, reals: np.ndarray, integers: np.ndarray, rows: np.ndarray, t: float,
             h: float) -> dict[int, str]:
        """Advance runs ``rows`` (positions in the stacked stores, (N, R) and (N, I)) from t
        to t + h, their inputs already in ``reals``; the outputs are written there.  Returns
        what each run that could not step logged (:func:`refused`: its FMU's own words)."""


class NotBatchable(Exception):
    """Why a component's slaves step run by run: an adapter raises it from its constructor."""


def stacked(values: Sequence) -> np.ndarray:
    """The runs' values of one argument as one C-contiguous float array, the run first."""
    return np.ascontiguousarray(np.array([np.asarray(v, dtype=float) for v in values]))


def shared(values: Sequence, what: str) -> object:
    """The one value that every run has (step counts, index arrays), or NotBatchable."""
    first = values[0]
    for value in values[1:]:
        if not np.array_equal(np.asarray(value), np.asarray(first)):
            raise NotBatchable(f"{what} differs between the runs")
    return first


def block_positions(block) -> np.ndarray:
    """The store positions of a Block (fmus/common/fmi_variables.py), as an index array."""
    return np.arange(block.start, block.stop, dtype=np.intp)


def refused(slave, reals: np.ndarray, error: Exception, t: float) -> list[str]:
    """What ``slave``'s do_step logs when its step raises ``error`` (fmi_slave.SubjugatorSlave:
    the error named and reported), its store set to the run's ``reals`` first so that the
    message names the run's own values; the texts it has logged, as a failed FMU's."""
    slave.value_stores.real[:] = reals.tolist()
    slave._report(slave._named(error), t)
    return [m.msg for m in slave.log_queue]


def traced(call: Callable[[np.ndarray], np.ndarray],
           rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[int, Exception]]:
    """``call(rows)``, the batched kernel on the runs ``rows``; if it raises, every run is
    tried alone (a batch of one) to find the ones that fail.  Returns (the rows that
    stepped, their results, {failed row: its error}).  ``call`` must not change any
    state: the caller keeps the results of the rows that stepped."""
    try:
        return rows, call(rows), {}
    except (ArithmeticError, ValueError, FloatingPointError):
        pass
    good, results, failures = [], [], {}
    for row in rows:
        one = np.array([row], dtype=np.intp)
        try:
            results.append(call(one)[0])
            good.append(row)
        except (ArithmeticError, ValueError, FloatingPointError) as error:
            failures[int(row)] = error
    width = results[0].shape[0] if results else 0
    return np.array(good, dtype=np.intp), np.array(results).reshape(len(good), width), failures
