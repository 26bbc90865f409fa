"""The sliding-mode controller of every run of an ensemble, in one kernel call a step.

What SubjugatorSMC's step does for one FMU (fmus/controller/smc_fmu.py: the law's
outputs from its 30 inputs, sliding_mode.SlidingModeController.outputs), done for N runs
on their stacked value stores by sliding_law_kernel.sliding_mode_outputs_batch, which
calls sliding_mode_outputs, the FMU's own call, for each run (fmus/common/ensemble_models.py).
A law that allocates outside the kernel (the QP allocation, the integral action) steps
run by run.
"""
from __future__ import annotations

import numpy as np

from ..common.ensemble_models import NotBatchable, block_positions, refused, shared, stacked, traced
from ..common.kinematics import singular_pitch
from .sliding_mode import sliding_law_kernel


class SlidingModeEnsemble:
    """The controllers of N runs (initialised slaves of SubjugatorSMC)."""

    def __init__(self, slaves: list) -> None:
        laws = [s.law for s in slaves]
        if any(law._allocate_here for law in laws):
            raise NotBatchable("a controller allocates outside its kernel (QP allocation or integral action)")
        self.slaves = slaves
        columns = list(zip(*(law._constants for law in laws)))
        mode = 9                                   # allocation_mode, the one integer argument
        self.constants = [int(shared(c, "the allocation mode")) if i == mode else stacked(c)
                          for i, c in enumerate(columns)]
        first = slaves[0].ports
        self.inputs = block_positions(first.inputs)
        self.outputs = block_positions(first.outputs)

    def step(self, reals: np.ndarray, integers: np.ndarray, rows: np.ndarray, t: float,
             h: float) -> dict[int, list[str]]:
        inputs = reals[rows[:, None], self.inputs]
        positions = {int(r): i for i, r in enumerate(rows)}

        def call(batch: np.ndarray) -> np.ndarray:
            at = [positions[int(r)] for r in batch]
            arguments = [c if isinstance(c, int) else c[batch] for c in self.constants]
            return sliding_law_kernel.sliding_mode_outputs_batch(np.ascontiguousarray(inputs[at]), *arguments)

        stepped, values, errors = traced(call, rows)
        reals[stepped[:, None], self.outputs] = values
        return {r: refused(self.slaves[r], reals[r], singular_pitch(e) if isinstance(e, ArithmeticError) else e, t)
                for r, e in errors.items()}
