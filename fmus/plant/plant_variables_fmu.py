"""The plant FMU's variables (fmus/plant/plant_fmu.py): the paper's, then the effects'.

The paper's parameters, input and outputs come first, so that they keep their value
references with the effects declared after them (fmus/common/plant_effects.py: each
effect a parameter, off by default).  The blocks the step writes follow one another in
the store, so that a step's outputs are a few slice writes (:meth:`PlantVariables._publish`).
"""
from __future__ import annotations

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.measurement import (COUNTER_NAMES, DVL_NAMES, GROUP_NAMES, MEASURED_STATES, MEASUREMENT_NAMES,
                                  MEASUREMENT_UNITS, NOISE_STD)
from ..common.plant_effects import (CURRENT_TRUTH_NAMES, EFFECT_PARAMETERS, EFFECT_SWITCHES,
                                    GYRO_BIAS_TRUTH_NAMES, THRUST_NAMES)
from ..common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS
from ..common.vehicle_parameters_fmu import declare_vehicle


class PlantVariables(SubjugatorSlave):
    """The plant's FMI variables, their values read as the model's, and its outputs written."""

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
        self.declare_array_view("thrust", MOTOR_NAMES, "forces commanded to the six thrusters (eq 15): "
                                + ", ".join(MOTOR_NAMES))
        self.state_output = self.declare("output", STATE_NAMES, [None] * 12, STATE_UNITS,
                                         [f"true {m}" for m in STATE_MEANINGS])
        self.measurement_output = self.declare(
            "output", MEASUREMENT_NAMES, [None] * 8, MEASUREMENT_UNITS,
            [f"measured {STATE_MEANINGS[STATE_NAMES.index(n)]}, with noise" for n in MEASURED_STATES])
        self.applied_output = self.declare(
            "output", [f"applied_{m}" for m in MOTOR_NAMES], [None] * 6, "N",
            [f"force of the {m} after saturation" for m in MOTOR_MEANINGS])
        #: The three blocks above as one (they are consecutive in the store): one write per step.
        self.paper_output = self.joined(self.state_output, self.measurement_output, self.applied_output)
        self._declare_effects()
        self.state = [0.0] * 12
        self.start_time = 0.0

    def _declare_effects(self) -> None:
        """The effects' parameters (fmus/common/plant_effects.py) and their outputs, after the
        paper's variables so that those keep their value references."""
        self.effect_blocks = [self.declare("parameter", [e.name], [e.default], e.unit, [e.meaning],
                                           minimum=e.minimum, exclusive=e.exclusive, maximum=e.maximum)
                              for e in EFFECT_PARAMETERS]
        for name, meaning in EFFECT_SWITCHES.items():
            self.declare_integer(name, 0, meaning)
        self.dvl_output = self.declare(
            "output", DVL_NAMES, [None] * 3, "m/s",
            [f"DVL velocity over ground, body {a} (held between pings; 0 without a DVL)" for a in "xyz"])
        self.current_output = self.declare(
            "output", CURRENT_TRUTH_NAMES, [None] * 3, "m/s",
            [f"true water current, NED {a} component (constant plus Gauss-Markov)"
             for a in ("north", "east", "down")])
        self.gyro_bias_output = self.declare(
            "output", GYRO_BIAS_TRUTH_NAMES, [None] * 3, "rad/s",
            [f"true bias of the {d} gyro measurement" for d in "pqr"])
        self.compass_bias_output = self.declare("output", ["compass_bias_true"], [None], "rad",
                                                ["true bias of the yaw (compass) measurement"])
        #: The three truth blocks above as one (they are consecutive in the store).
        self.truth_output = self.joined(self.current_output, self.gyro_bias_output, self.compass_bias_output)
        self.thrust_output = self.declare(
            "output", THRUST_NAMES, [None] * 6, "N",
            [f"actual thrust of the {m} (after dead zone, reverse ratio and the thruster model)"
             for m in MOTOR_MEANINGS])
        self.sample_output = self.declare_integers(
            "output", ("dvl_valid",) + COUNTER_NAMES, [None] * 7,
            ["1: the last DVL ping had bottom lock and was not dropped"]
            + [f"{g} samples since initialisation (rises by one at each new sample)" for g in GROUP_NAMES],
            minimum=0)

    def _effect_values(self) -> dict[str, float]:
        values = {e.name: float(block.get()[0]) for e, block in zip(EFFECT_PARAMETERS, self.effect_blocks)}
        for name in EFFECT_SWITCHES:
            value = getattr(self, name)
            if value not in (0, 1):
                raise ModelError(f"parameter {name} = {value!r} must be 0 or 1")
            values[name] = value
        return values

    def _publish(self, paper_values: list[float]) -> None:
        """The step's outputs: ``paper_values`` = [state, held measurements, applied forces]
        (one run of the store), the actual thrust, dvl_valid and the sample counters."""
        self.paper_output.set_floats(paper_values)
        self.thrust_output.set_floats(self.thrust)
        self.sample_output.set_ints([self.dvl_valid, *self.counts])

    def _publish_truth(self) -> None:
        """current_true_*, gyro_bias_true_*, compass_bias_true: one run of the store."""
        self.truth_output.set_floats([*self.dynamics.current_ned.tolist(), *self.gyro_bias, self.compass_bias])
