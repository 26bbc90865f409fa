"""Estimator FMU: the continuous extended Kalman filter of eqs 34-39."""
from __future__ import annotations

import numpy as np

from ..common.kinematics import rigid_body_kernel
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


class SubjugatorEKF(EstimatorFmu):
    """Extended Kalman filter: measurements and motor forces in, estimate and P out."""

    kernels = (rigid_body_kernel, kalman_flow_kernel)
    kernel_checks_real_inputs = True        # filter_step_into refuses a non-finite input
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

    def step(self, current_time: float, step_size: float) -> None:
        ports = self.ports      # the inputs [z, f] and the outputs [x^, diag(P)], each one run
        ports.outputs.set_floats(self.filter.step_from_inputs(ports.inputs.get_floats(), step_size))

    def internal_state(self) -> dict:
        return {"state": self.filter.state.tolist(), "covariance": self.filter.covariance.tolist()}

    def restore_internal_state(self, state: dict) -> None:
        self.filter.state = np.array(state["state"], dtype=float)
        self.filter.covariance = np.array(state["covariance"], dtype=float)

    def publish(self) -> None:
        self.ports.outputs.set_floats(self.filter.state.tolist()
                                      + self.filter.covariance.diagonal().tolist())   # (np.diag's Python layer costs more)
