"""Plant FMU: the true 6-DOF Subjugator (eqs 1-15) and its noisy sensors (eq 35)."""
from __future__ import annotations

import math

import numpy as np

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.kinematics import KinematicSingularity, euler_rate_map, rigid_body_kernel
from ..common.measurement import (ANGLE_MEASUREMENTS, MEASURED_INDEX, MEASURED_STATES, MEASUREMENT_NAMES,
                                  MEASUREMENT_UNITS, NOISE_STD)
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import (MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS,
                              VehicleDynamics, saturate)
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters

ROLL, PITCH, YAW = (STATE_NAMES.index(n) for n in ("roll", "pitch", "yaw"))
#: Positions of the angles among the measurements (their noisy values wrap).
MEASURED_ANGLES = tuple(ANGLE_MEASUREMENTS.tolist())


class SubjugatorPlant(SubjugatorSlave):
    """The true vehicle: motor forces in, true state and measurements out."""

    component = "plant"
    kernels = (rigid_body_kernel,)
    description = ("Subjugator AUV, 6-DOF model of eqs 1-15 (diagonal added mass, quadratic "
                   "drag, thruster map B), fixed-step RK4, with Gaussian sensor noise.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.vehicle = declare_vehicle(self, "true")
        self.hydro_scale = self.declare(
            "parameter", ["hydro_scale"], [1.0], "1",
            ["true hydrodynamics (added mass and drag) divided by the nominal model "
             "(the scaling factor of Figures 8-9)"], minimum=0.0, exclusive=True)
        self.current = self.declare(
            "parameter", ["current_north", "current_east", "current_down"], [0.0] * 3, "m/s",
            [f"constant water current, NED {axis} component (enters eq 7 as relative velocity)"
             for axis in ("north", "east", "down")])
        self.noise_std = self.declare(
            "parameter", [f"noise_std_{n}" for n in MEASURED_STATES],
            [NOISE_STD[n] for n in MEASURED_STATES], MEASUREMENT_UNITS,
            [f"standard deviation of the {n} measurement noise" for n in MEASURED_STATES],
            minimum=0.0)
        self.declare_integer("seed", 0, "seed of the sensor-noise generator (PCG64)")
        self.initial_state = self.declare(
            "parameter", [f"initial_{n}" for n in STATE_NAMES], [0.0] * 12, STATE_UNITS,
            [f"initial {m}" for m in STATE_MEANINGS])
        self.max_step = self.declare(
            "parameter", ["max_step"], [0.01], "s",
            ["largest internal RK4 step; each communication step is split into equal steps "
             "no larger than this"], minimum=0.0, exclusive=True)
        self.motor_input = self.declare("input", MOTOR_NAMES, [0.0] * 6, "N",
                                        [f"commanded force of the {m} (eq 15)" for m in MOTOR_MEANINGS])
        self.state_output = self.declare("output", STATE_NAMES, [None] * 12, STATE_UNITS,
                                         [f"true {m}" for m in STATE_MEANINGS])
        self.measurement_output = self.declare(
            "output", MEASUREMENT_NAMES, [None] * 8, MEASUREMENT_UNITS,
            [f"measured {STATE_MEANINGS[STATE_NAMES.index(n)]}, with noise" for n in MEASURED_STATES])
        self.applied_output = self.declare(
            "output", [f"applied_{m}" for m in MOTOR_NAMES], [None] * 6, "N",
            [f"force of the {m} after saturation" for m in MOTOR_MEANINGS])
        self.state = np.zeros(12)

    def setup(self) -> None:
        nominal = vehicle_parameters(self.vehicle)
        self.dynamics = VehicleDynamics(nominal.scaled(self.hydro_scale.get()[0]),
                                        current_ned=self.current.get())
        self.thrust_max = nominal.thrust_max
        self.noise = self.noise_std.get()
        self.rng = np.random.Generator(np.random.PCG64(self.seed))
        self.state = self.initial_state.get()
        try:   # refuse a start at the singular pitch of eq 5 now, not at the first step
            euler_rate_map(self.state[ROLL], self.state[PITCH])
        except KinematicSingularity as error:
            raise ModelError(f"parameter initial_pitch = {float(self.state[PITCH])!r} rad: {error}") from None
        self.applied = np.zeros(6)
        self.internal_step = self.max_step.get()[0]
        self._publish()

    def step(self, current_time: float, step_size: float) -> None:
        self.applied = saturate(self.motor_input.get(), self.thrust_max)
        tau = self.dynamics.thrust_to_tau(self.applied)
        substeps = max(1, math.ceil(step_size / self.internal_step - 1e-9))
        state = self.dynamics.rk4(self.state, tau, step_size / substeps, substeps)
        if not math.isfinite(state.sum()) and not np.all(np.isfinite(state)):   # (the sum: one cheap test)
            name = STATE_NAMES[int(np.argmin(np.isfinite(state)))]
            raise ModelError(f"state {name} became {float(state[STATE_NAMES.index(name)])!r}: the model diverged")
        state[ROLL] = rigid_body_kernel.wrap_angle(float(state[ROLL]))
        state[YAW] = rigid_body_kernel.wrap_angle(float(state[YAW]))
        self.state = state
        self._publish()

    def internal_state(self) -> dict:
        return {"state": self.state.tolist(), "applied": self.applied.tolist(),
                "rng": self.rng.bit_generator.state}

    def restore_internal_state(self, state: dict) -> None:
        self.state = np.array(state["state"], dtype=float)
        self.applied = np.array(state["applied"], dtype=float)
        self.rng.bit_generator.state = state["rng"]

    def _publish(self) -> None:
        self.state_output.set(self.state)
        measured = self.state[MEASURED_INDEX] + self.noise * self.rng.standard_normal(len(MEASURED_INDEX))
        for i in MEASURED_ANGLES:                # scalar wraps: a third of numpy's cost on three values
            measured[i] = rigid_body_kernel.wrap_angle(float(measured[i]))
        self.measurement_output.set(measured)
        self.applied_output.set(self.applied)
