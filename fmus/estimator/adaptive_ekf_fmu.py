"""Estimator FMU: the adaptive, multi-rate, DVL-aided EKF (issue 12), a drop-in for the
estimator role beside the paper's SubjugatorEKF (which stays unchanged).

Written from docs/interfaces.md alone: it reads the plant's sensor outputs, the DVL's
and the sample counters, and the controller's motor commands; none of the plant's
parameters.  Its model is the nominal vehicle (the ``nominal`` parameters, as the
paper EKF's), augmented (fmus/estimator/adaptive_kalman.py).

A counter input (``count_<group>``, samples since initialisation) that differs from
the last one seen marks that group's sample as new, and only new samples are fused:
multi-rate sensors and dropouts need nothing more, and a counter, unlike a pulse,
survives any communication step.  A counter left unconnected keeps its start value
-1, which means "a new sample at every step" (a plant without counters, as the
paper's).  The DVL is fused only when new and ``dvl_valid`` is 1; unconnected,
``dvl_valid`` stays 0 and the filter runs without it.
"""
from __future__ import annotations

from operator import ne

import numpy as np

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.measurement import MEASURED_STATES, MEASUREMENT_NAMES, MEASUREMENT_UNITS, NOISE_STD
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from ..common.kinematics import rigid_body_kernel
from .adaptive_kalman import (AUGMENTED_MEANINGS, AUGMENTED_UNITS, GROUPS, PRESETS, ROW_GROUP,
                              AdaptiveEKF, adaptive_flow_kernel)
from .ekf_fmu import INITIAL_STD, VARIANCE_UNITS

#: Standard deviation of one DVL velocity component per ping (m/s): the single-ping
#: precision class of 600 kHz-1.2 MHz bottom-tracking DVLs (e.g. Nortek DVL1000,
#: Teledyne Pathfinder), as the plant's realistic DVL (issue 12).
DVL_NOISE_STD = 0.01
DVL_NAMES = ("dvl_u", "dvl_v", "dvl_w")
COUNT_NAMES = tuple(f"count_{g}" for g in GROUPS)
PRESET_NAMES = tuple(p.name for p in PRESETS)
#: The vehicle-state pairs (i < j) whose correlation coefficient is an output, for NEES.
PAIRS = tuple((i, j) for i in range(12) for j in range(i + 1, 12))


class SubjugatorAdaptiveEKF(SubjugatorSlave):
    """Adaptive EKF: sensors, DVL, counters and motor forces in; estimate, P, augmented
    states with their sigmas, and the NIS out."""

    component = "estimator"
    kernels = (rigid_body_kernel, adaptive_flow_kernel)
    description = ("Adaptive multi-rate EKF (issue 12): the paper's estimator role plus online "
                   "hydrodynamic log-scales, NED current and sensor biases, DVL-aided when connected.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.measurement_input = self.declare(
            "input", MEASUREMENT_NAMES, [0.0] * 8, MEASUREMENT_UNITS,
            [f"measured {STATE_MEANINGS[STATE_NAMES.index(n)]}" for n in MEASURED_STATES])
        self.dvl_input = self.declare(
            "input", DVL_NAMES, [0.0] * 3, "m/s",
            [f"DVL velocity over ground along body {a} (held between pings)" for a in "xyz"])
        self.motor_input = self.declare("input", MOTOR_NAMES, [0.0] * 6, "N",
                                        [f"force of the {m} (eq 15)" for m in MOTOR_MEANINGS])
        self.valid_input = self.declare_integers(
            "input", ["dvl_valid"], [0], ["1 if the last DVL ping had bottom lock and arrived, else 0"],
            minimum=0, maximum=1)
        self.count_input = self.declare_integers(
            "input", COUNT_NAMES, [-1] * len(COUNT_NAMES),
            [f"{g} samples since initialisation (-1, unconnected: a new sample every step)"
             for g in GROUPS], minimum=-1)
        self.state_output = self.declare("output", STATE_NAMES, [None] * 12, STATE_UNITS,
                                         [f"estimated {m}" for m in STATE_MEANINGS])
        self.variance_output = self.declare(
            "output", [f"P_{n}" for n in STATE_NAMES], [None] * 12,
            [VARIANCE_UNITS[u] for u in STATE_UNITS],
            [f"error variance of the estimated {m} (diagonal of P)" for m in STATE_MEANINGS])
        self.correlation_output = self.declare(
            "output", [f"rho_{STATE_NAMES[i]}_{STATE_NAMES[j]}" for i, j in PAIRS], [None] * len(PAIRS),
            "1", [f"correlation coefficient of the {STATE_NAMES[i]} and {STATE_NAMES[j]} errors "
                  "(P_ij / (sigma_i sigma_j); with P_* the full covariance, for NEES)" for i, j in PAIRS])
        names = tuple(AUGMENTED_UNITS)
        self.augmented_output = self.declare(
            "output", names, [None] * len(names), [AUGMENTED_UNITS[n] for n in names],
            [f"estimated {AUGMENTED_MEANINGS[n]} (0 if the preset has no such state)" for n in names])
        self.augmented_sigma_output = self.declare(
            "output", [f"sigma_{n}" for n in names], [None] * len(names),
            [AUGMENTED_UNITS[n] for n in names],
            [f"standard deviation of the estimated {AUGMENTED_MEANINGS[n]} (0 if no such state)"
             for n in names])
        self.nis_output = self.declare(
            "output", ["nis"], [None], "1",
            ["normalised innovation squared r' S^-1 r of this step's update (0 without new samples)"])
        self.nis_dim_output = self.declare_integers(
            "output", ["nis_dim"], [None], ["number of measurements fused this step (the NIS's chi-square dimension)"])
        self.declare_integer("preset", 0, "filter configuration: 0 no DVL (one global log scale; surge and "
                             "sway drag considered in P), 1 DVL (per-axis scales, current), "
                             "2 realistic (plus biases, Coriolis, thruster lag)", minimum=0)
        self.noise_std = self.declare(
            "parameter", [f"noise_std_{n}" for n in MEASURED_STATES],
            [NOISE_STD[n] for n in MEASURED_STATES], MEASUREMENT_UNITS,
            [f"assumed standard deviation of the {n} measurement (R of eq 37)"
             for n in MEASURED_STATES], minimum=0.0, exclusive=True)
        self.dvl_std = self.declare(
            "parameter", ["noise_std_dvl"], [DVL_NOISE_STD], "m/s",
            ["assumed standard deviation of each DVL velocity component per ping"],
            minimum=0.0, exclusive=True)
        self.initial_state = self.declare(
            "parameter", [f"initial_{n}" for n in STATE_NAMES], [0.0] * 12, STATE_UNITS,
            [f"initial {m} of the vehicle (as the plant's)" for m in STATE_MEANINGS])
        self.initial_offset = self.declare(
            "parameter", [f"initial_offset_{n}" for n in STATE_NAMES], [0.0] * 12, STATE_UNITS,
            [f"initial estimate minus initial_{n}: an offset from the truth, to show convergence"
             for n in STATE_NAMES])
        self.initial_std = self.declare(
            "parameter", [f"initial_std_{n}" for n in STATE_NAMES], INITIAL_STD, STATE_UNITS,
            [f"initial standard deviation of the {m} estimate" for m in STATE_MEANINGS],
            minimum=0.0, exclusive=True)
        self.vehicle = declare_vehicle(self, "nominal")
        blocks = (self.state_output, self.variance_output, self.correlation_output,
                  self.augmented_output, self.augmented_sigma_output, self.nis_output)
        #: Every Real output, one run of the store in the kernel's output order: one write a step.
        self.published = self.joined(*blocks)
        #: The sensor, DVL and motor inputs, one run of the store: one array a step, whose
        #: two slices are the filter's measurement and forces.
        self.filter_inputs = self.joined(self.measurement_input, self.dvl_input, self.motor_input)
        self._forces_at = self.motor_input.start - self.measurement_input.start

    def setup(self) -> None:
        if self.preset >= len(PRESETS):
            raise ModelError(f"parameter preset = {self.preset!r} must be one of "
                             + ", ".join(f"{i} ({n})" for i, n in enumerate(PRESET_NAMES)))
        self.filter = AdaptiveEKF(
            PRESETS[self.preset], vehicle_parameters(self.vehicle), self.noise_std.get(),
            float(self.dvl_std.get()[0]), self.initial_state.get() + self.initial_offset.get(),
            self.initial_std.get())
        self.row_group = np.array(ROW_GROUP, dtype=np.int64)
        self.seen = self.count_input.get().tolist()
        #: The filter's rows to fuse (AdaptiveEKF.rows) for each step's key (see step): a few recur.
        self._fuse: dict[tuple, tuple] = {}
        self._counts = slice(self.count_input.start, self.count_input.stop)
        self._valid = self.valid_input.start
        self._nis_dim = self.nis_dim_output.start
        self._publish()

    def step(self, current_time: float, step_size: float) -> None:
        integers = self._integer
        counts = integers[self._counts]
        # A group's sample is new when its count changed since the last step, or at every
        # step when the count is -1 (unconnected); the DVL's only with bottom lock.  The key
        # says all of that; the negative counts are looked at only when there are any.
        key = (tuple(map(ne, counts, self.seen)), integers[self._valid] == 1,
               -1 in counts and tuple(c < 0 for c in counts))
        self.seen = counts
        rows = self._fuse.get(key)
        if rows is None:
            changed, valid, negative = key
            new = np.array(changed) | np.array(negative or [False] * len(changed))
            new[-1] &= valid
            rows = self._fuse[key] = self.filter.rows(new.take(self.row_group))
        inputs = self.filter_inputs.get()
        self.filter.step(inputs[self._forces_at:], inputs[:self._forces_at], rows, step_size)
        self._publish()

    def internal_state(self) -> dict:
        ekf = self.filter
        return {"x": ekf.x.tolist(), "P": ekf.P.tolist(), "thrust": ekf.thrust.tolist(),
                "seen": [int(c) for c in self.seen], "nis": ekf.nis, "nis_dim": ekf.nis_dim,
                "sensitivity": ekf.sensitivity.tolist() if ekf.n_consider else []}

    def restore_internal_state(self, state: dict) -> None:
        ekf = self.filter
        ekf.x = np.array(state["x"], dtype=float)
        ekf.P = np.array(state["P"], dtype=float)
        ekf.thrust = np.array(state["thrust"], dtype=float)
        ekf.nis, ekf.nis_dim = float(state["nis"]), int(state["nis_dim"])
        self.seen = [int(c) for c in state["seen"]]
        if ekf.n_consider:
            ekf.sensitivity = np.array(state["sensitivity"], dtype=float).reshape(ekf.n, ekf.n_consider)
        ekf.outputs = ekf.current_outputs()

    def _publish(self) -> None:
        """Every Real output in one store write (they are one run of the store, in the
        kernel's output order), and nis_dim."""
        self.published.set_floats(self.filter.outputs.tolist())
        self._integer[self._nis_dim] = self.filter.nis_dim
