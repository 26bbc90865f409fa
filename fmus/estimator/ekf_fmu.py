"""Estimator FMU: the continuous extended Kalman filter of eqs 34-39."""
from __future__ import annotations

import numpy as np

from ..common.fmi_slave import SubjugatorSlave
from ..common.kinematics import rigid_body_kernel
from ..common.measurement import MEASURED_STATES, MEASUREMENT_NAMES, MEASUREMENT_UNITS, NOISE_STD
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import (DOF, MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES,
                              STATE_UNITS)
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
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
#: Initial standard deviation of the estimate: the vehicle starts at rest at a
#: known point, so velocities to 0.01 m/s or rad/s, position to 0.1 m and
#: angles to 0.02 rad.
INITIAL_STD = (0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3

VARIANCE_UNITS = {"m/s": "m2/s2", "rad/s": "rad2/s2", "m": "m2", "rad": "rad2"}


class SubjugatorEKF(SubjugatorSlave):
    """Extended Kalman filter: measurements and motor forces in, estimate and P out."""

    component = "estimator"
    kernels = (rigid_body_kernel, kalman_flow_kernel)
    kernel_checks_real_inputs = True        # filter_step_into refuses a non-finite input
    description = ("Continuous extended Kalman filter of the Subjugator paper (eqs 34-39), "
                   "integrated by exact-measurement-flow splitting (stable at any step).")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.measurement_input = self.declare(
            "input", MEASUREMENT_NAMES, [0.0] * 8, MEASUREMENT_UNITS,
            [f"measured {STATE_MEANINGS[STATE_NAMES.index(n)]}" for n in MEASURED_STATES])
        self.motor_input = self.declare("input", MOTOR_NAMES, [0.0] * 6, "N",
                                        [f"force of the {m} (eq 15)" for m in MOTOR_MEANINGS])
        self.state_output = self.declare("output", STATE_NAMES, [None] * 12, STATE_UNITS,
                                         [f"estimated {m}" for m in STATE_MEANINGS])
        self.variance_output = self.declare(
            "output", [f"P_{n}" for n in STATE_NAMES], [None] * 12,
            [VARIANCE_UNITS[u] for u in STATE_UNITS],
            [f"error variance of the estimated {m} (diagonal of P)" for m in STATE_MEANINGS])
        self.noise_std = self.declare(
            "parameter", [f"noise_std_{n}" for n in MEASURED_STATES],
            [NOISE_STD[n] for n in MEASURED_STATES], MEASUREMENT_UNITS,
            [f"assumed standard deviation of the {n} measurement (R of eq 37)"
             for n in MEASURED_STATES], minimum=0.0, exclusive=True)
        self.process_noise = self.declare(
            "parameter", [f"process_noise_{d}" for d in DOF], PROCESS_NOISE,
            ["m2/s3"] * 3 + ["rad2/s3"] * 3,
            [f"spectral density of the {d} acceleration noise (Q of eq 37)" for d in DOF],
            minimum=0.0)
        self.initial_state = self.declare(
            "parameter", [f"initial_{n}" for n in STATE_NAMES], [0.0] * 12, STATE_UNITS,
            [f"initial estimate of the {m}" for m in STATE_MEANINGS])
        self.initial_std = self.declare(
            "parameter", [f"initial_std_{n}" for n in STATE_NAMES], INITIAL_STD, STATE_UNITS,
            [f"initial standard deviation of the {m} estimate" for m in STATE_MEANINGS],
            minimum=0.0, exclusive=True)
        self.vehicle = declare_vehicle(self, "nominal")
        #: The inputs, and the outputs, are each one run of the store: read and written whole.
        self.inputs = self.joined(self.measurement_input, self.motor_input)
        self.outputs = self.joined(self.state_output, self.variance_output)

    def setup(self) -> None:
        nominal = vehicle_parameters(self.vehicle)
        self.filter = ContinuousEKF(
            nominal, self.process_noise.get(), self.noise_std.get() ** 2,
            self.initial_state.get(), np.diag(self.initial_std.get() ** 2))
        self._publish()

    def step(self, current_time: float, step_size: float) -> None:
        self.outputs.set_floats(self.filter.step_from_inputs(self.inputs.get_floats(), step_size))

    def internal_state(self) -> dict:
        return {"state": self.filter.state.tolist(), "covariance": self.filter.covariance.tolist()}

    def restore_internal_state(self, state: dict) -> None:
        self.filter.state = np.array(state["state"], dtype=float)
        self.filter.covariance = np.array(state["covariance"], dtype=float)

    def _publish(self) -> None:
        self.outputs.set_floats(self.filter.state.tolist()
                                + self.filter.covariance.diagonal().tolist())   # (np.diag's Python layer costs more)
