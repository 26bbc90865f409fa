"""The paper's EKF of every run of an ensemble, in one kernel call a step.

What SubjugatorEKF's step does for one FMU with no sample counter connected (every
measurement new at every step: fmus/estimator/ekf_fmu.py, kalman.ContinuousEKF.
step_from_inputs), done for N runs on their stacked value stores by
kalman_flow_kernel.filter_step_batch, which calls filter_step_into, the FMU's own call,
for each run: the same numbers to the bit (fmus/common/ensemble_models.py).  A filter
whose counters are connected (sensors sampled at their own rates) steps run by run.
"""
from __future__ import annotations

import numpy as np

from ..common.ensemble_models import NotBatchable, block_positions, refused, shared, stacked, traced
from ..common.kinematics import singular_pitch
from .kalman import kalman_flow_kernel


class KalmanEnsemble:
    """The estimators of N runs (initialised slaves of SubjugatorEKF)."""

    def __init__(self, slaves: list) -> None:
        if any(max(s._integer[s._counts], default=-1) >= 0 for s in slaves):
            raise NotBatchable("an estimator's sample counters are connected")
        filters = [s.filter for s in slaves]
        self.slaves = slaves
        self.states = stacked([f.state for f in filters])
        self.covariances = stacked([f.covariance for f in filters])
        self.thrust_max = stacked([f.thrust_max for f in filters])
        self.model = tuple(stacked([getattr(f.model, name) for f in filters])
                           for name in ("allocation", "drag", "inverse_mass", "added_mass", "current_ned"))
        self.process = stacked([f.process for f in filters])
        self.variance = stacked([f.variance for f in filters])
        self.measured = shared([f.measured for f in filters], "the measured states")
        self.angles = shared([f.angles for f in filters], "the wrapped measurements")
        ports = slaves[0].ports
        self.inputs = block_positions(ports.inputs)
        self.outputs = block_positions(ports.outputs)

    def step(self, reals: np.ndarray, integers: np.ndarray, rows: np.ndarray, t: float,
             h: float) -> dict[int, list[str]]:
        inputs = reals[rows[:, None], self.inputs]
        positions = {int(r): i for i, r in enumerate(rows)}
        allocation, drag, inverse_mass, added_mass, current = self.model
        updated = {}

        def call(batch: np.ndarray) -> np.ndarray:
            at = [positions[int(r)] for r in batch]
            states, covariances = self.states[batch], self.covariances[batch]     # copies
            values = kalman_flow_kernel.filter_step_batch(
                states, covariances, np.ascontiguousarray(inputs[at]), h, self.thrust_max[batch],
                allocation[batch], drag[batch], inverse_mass[batch], added_mass[batch], current[batch],
                self.process[batch], self.variance[batch], self.measured, self.angles)
            updated[batch.tobytes()] = (batch, states, covariances)
            return values

        stepped, values, errors = traced(call, rows)
        for batch, states, covariances in updated.values():
            self.states[batch] = states
            self.covariances[batch] = covariances
        reals[stepped[:, None], self.outputs] = values
        return {r: refused(self.slaves[r], reals[r], singular_pitch(e) if isinstance(e, ArithmeticError) else e, t)
                for r, e in errors.items()}
