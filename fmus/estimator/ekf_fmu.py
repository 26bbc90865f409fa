"""Estimator FMU: the continuous extended Kalman filter of eqs 34-39.

On a multi-rate plant a sensor's output is held between its samples; fusing the held
value at every step would count one sample many times.  So the filter fuses a sensor
group only when its sample is new: when its counter input (``count_<group>``, the
plant's samples since initialisation) differs from the last one seen.  A counter left
unconnected keeps its start value -1, which means "a new sample at every step": the
paper's plant has no counters, and paper.ssd's run is the paper's (every group fused
at every step, the same kernel call).  A group's fresh sample is fused with its own
variance (the discrete update that the measurement flow of kalman.py is for any h).
"""
from __future__ import annotations

import numpy as np

from ..common.kinematics import rigid_body_kernel
from ..common.measurement import SENSOR_GROUPS
from ..common.vehicle import DOF
from ..common.vehicle_parameters_fmu import vehicle_parameters
from .estimator_fmu import EstimatorFmu
from .kalman import ContinuousEKF, kalman_flow_kernel

#: Spectral density of the acceleration noise w of eq 34: the filter's
#: allowance for forces the nominal model lacks (m^2/s^3 for u v w,
#: rad^2/s^3 for p q r).  Surge and sway are never measured, so their value
#: sets the drift of the dead-reckoned x-y position: 1e-6 m^2/s^3 lets the
#: velocity wander by 0.01 m/s (1 sigma) in 100 s, the confidence due to a
#: model identified to a few per cent.  The measured heave and rates take
#: 1e-4, a 0.1 m/s (rad/s) wander in 100 s that their sensors correct.
#: Raise them when the plant's hydrodynamics are known to differ (hydro_scale).
PROCESS_NOISE = (1e-6, 1e-6, 1e-4, 1e-4, 1e-4, 1e-4)


def fresh_groups(new: tuple[bool, ...]) -> np.ndarray | None:
    """The positions in the measurement vector of the sensor groups whose ``new`` is true
    (SENSOR_GROUPS' order), ascending; None when every group is new."""
    if all(new):
        return None
    return np.array(sorted(j for is_new, rows in zip(new, SENSOR_GROUPS.values()) if is_new for j in rows),
                    dtype=np.int64)


class SubjugatorEKF(EstimatorFmu):
    """Extended Kalman filter: measurements and motor forces in, estimate and P out."""

    kernels = (rigid_body_kernel, kalman_flow_kernel)
    kernel_checks_real_inputs = True        # filter_step_into refuses a non-finite input
    counted = True                          # the sensor groups' sample counters (module docstring)
    description = ("Continuous extended Kalman filter of the Subjugator paper (eqs 34-39), "
                   "integrated by exact-measurement-flow splitting (stable at any step).")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.noise_std = self.declare_noise_std()
        self.process_noise = self.declare(
            "parameter", [f"process_noise_{d}" for d in DOF], PROCESS_NOISE,
            ["m2/s3"] * 3 + ["rad2/s3"] * 3,
            [f"spectral density of the {d} acceleration noise (Q of eq 37)" for d in DOF],
            minimum=0.0)
        self.initial_state = self.declare_initial_state("initial estimate of the {state}")
        self.initial_std = self.declare_initial_std()
        self.vehicle = self.declare_nominal_vehicle()

    def build_filter(self) -> ContinuousEKF:
        return ContinuousEKF(
            vehicle_parameters(self.vehicle), self.process_noise.get(), self.noise_std.get() ** 2,
            self.initial_state.get(), np.diag(self.initial_std.get() ** 2))

    def setup(self) -> None:
        counts = self.ports.counts
        self._counts = slice(counts.start, counts.stop)
        self.seen = self._integer[self._counts]
        super().setup()

    def step(self, current_time: float, step_size: float) -> None:
        ports = self.ports      # the inputs [z, f] and the outputs [x^, diag(P)], each one run
        counts = self._integer[self._counts]
        if max(counts) < 0:                 # no counter connected: every sample new
            ports.outputs.set_floats(self.filter.step_from_inputs(ports.inputs.get_floats(), step_size))
            return
        new = tuple(c < 0 or c != s for c, s in zip(counts, self.seen))
        self.seen = counts
        ports.outputs.set_floats(self.filter.step_from_inputs(ports.inputs.get_floats(), step_size,
                                                              fresh_groups(new)))

    def internal_state(self) -> dict:
        return {"state": self.filter.state.tolist(), "covariance": self.filter.covariance.tolist(),
                "seen": [int(c) for c in self.seen]}

    def restore_internal_state(self, state: dict) -> None:
        self.filter.state = np.array(state["state"], dtype=float)
        self.filter.covariance = np.array(state["covariance"], dtype=float)
        self.seen = [int(c) for c in state.get("seen", self.seen)]

    def publish(self) -> None:
        self.ports.outputs.set_floats(self.filter.state.tolist()
                                      + self.filter.covariance.diagonal().tolist())   # (np.diag's Python layer costs more)
