"""The model the identification fits: the plant's own equations, as a function of parameters.

Nothing of the dynamics is written here.  A parameter vector is turned into the constants
of the plant's full model (plant_effects.full_model: M_RB with the CG offset, M_A, D_L,
W and B; Fossen 2011 eqs 3.44, 4.6, 6.62) and of its thruster map, and a run is
simulated by the plant's own step, plant_effects_kernel.effects_step (saturation, dead
zone, reverse ratio, the first-order thruster lag, and the classical RK4 of the module
docstring there), with every stochastic effect off: a fixed-step integrator, as the fit
needs (an adaptive one inside least squares changes its steps with the parameters and
stalls the fit at its start).

The rigid-body mass and inertia are known (weighed, and the radii of the physical set,
vehicle.NOMINAL); the motion determines only each total M_ii = rigid + added (the
Coriolis terms of the rotation depend on the totals too), so the fit estimates the added
mass and inertia with the rigid part held, and :func:`split_note` says so.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from subjugator.fmus.common import plant_effects_kernel as kernel_source
from subjugator.fmus.common.measurement import ANGLE_MEASUREMENTS, MEASURED_INDEX
from subjugator.fmus.common.plant_effects import EFFECT_PARAMETERS, full_model, plant_effects_kernel
from subjugator.fmus.common.vehicle import DOF, NOMINAL, VehicleParameters, allocation_matrix, mass_matrix_diagonal


@dataclass(frozen=True)
class Parameter:
    """One estimated quantity: its name (the FMU variable's, where it is one), unit, start
    value, scale (the fit works in units of it) and whether it is physical (written to the
    .ssv) or a nuisance of the experiment (the current, the sensor biases)."""

    name: str
    unit: str
    start: float
    scale: float
    physical: bool = True


def _rows() -> list[Parameter]:
    rows = []
    for i, d in enumerate(DOF):
        rows.append(Parameter(f"added_mass_{d}", "kg" if d in "uvw" else "kg.m2", NOMINAL.added_mass[i],
                              max(NOMINAL.added_mass[i], 1.0)))
    for i, d in enumerate(DOF):
        rows.append(Parameter(f"drag_{d}", "kg/m" if d in "uvw" else "kg.m2", NOMINAL.drag[i], NOMINAL.drag[i]))
    for i, d in enumerate(DOF):
        rows.append(Parameter(f"linear_damping_{d}", "N.s/m" if d in "uvw" else "N.m.s/rad", 0.0,
                              0.1 * NOMINAL.drag[i]))
    rows += [Parameter("buoyancy_ratio", "1", 1.0, 0.01),
             Parameter("cg_x", "m", 0.0, 0.01), Parameter("cg_y", "m", 0.0, 0.01), Parameter("cg_z", "m", 0.0, 0.01),
             Parameter("thruster_time_constant", "s", 0.05, 0.1),
             Parameter("reverse_thrust_ratio", "1", 1.0, 0.1)]
    return rows


#: The vehicle parameters the identification can estimate, in vector order.
PARAMETERS: tuple[Parameter, ...] = tuple(_rows())
#: Nuisances of each run: the sensor biases (a turn-on value each run; their walks are slow).
RUN_NUISANCES: tuple[Parameter, ...] = (
    Parameter("gyro_bias_p", "rad/s", 0.0, 0.002, False), Parameter("gyro_bias_q", "rad/s", 0.0, 0.002, False),
    Parameter("gyro_bias_r", "rad/s", 0.0, 0.002, False), Parameter("compass_bias", "rad", 0.0, 0.01, False))
#: Nuisances of each block of a run: the water current (NED), which drifts over minutes.
BLOCK_NUISANCES: tuple[Parameter, ...] = (
    Parameter("current_north", "m/s", 0.0, 0.05, False), Parameter("current_east", "m/s", 0.0, 0.05, False))
NAMES: tuple[str, ...] = tuple(p.name for p in PARAMETERS)
INDEX = {name: i for i, name in enumerate(NAMES)}
#: The measured quantities the simulated state gives, and their state index (eq 2 order).
STATE_INDEX = {"u": 0, "v": 1, "w": 2, "p": 3, "q": 4, "r": 5, "z": 8, "roll": 9, "pitch": 10, "yaw": 11}
#: The measured quantities the sensor biases (RUN_NUISANCES) add to.
BIAS_OF = ("p", "q", "r", "yaw")
_EFFECT_DEFAULTS = {p.name: p.default for p in EFFECT_PARAMETERS}


def start_vector() -> np.ndarray:
    return np.array([p.start for p in PARAMETERS])


def scales() -> np.ndarray:
    return np.array([p.scale for p in PARAMETERS])


def vehicle_of(theta: np.ndarray, base: VehicleParameters = NOMINAL) -> VehicleParameters:
    """The paper model's parameters (eq 8) that ``theta`` gives: base with its added mass and drag."""
    return VehicleParameters(mass=base.mass, inertia=base.inertia,
                             added_mass=tuple(float(theta[INDEX[f"added_mass_{d}"]]) for d in DOF),
                             drag=tuple(float(theta[INDEX[f"drag_{d}"]]) for d in DOF),
                             length=base.length, width=base.width, thrust_max=base.thrust_max)


class Simulator:
    """Free-run simulation of the plant's full model at one parameter vector."""

    def __init__(self, theta: np.ndarray, step: float, deadband: float = 0.0,
                 current: tuple[float, float] = (0.0, 0.0), base: VehicleParameters = NOMINAL) -> None:
        params = vehicle_of(theta, base)
        values = dict(_EFFECT_DEFAULTS)
        values.update({name: float(theta[INDEX[name]]) for name in NAMES if name in values})
        values["coriolis"] = 1
        model = full_model(params.mass, params.inertia, params.added_mass, params.drag,
                           allocation_matrix(params), values)
        k = kernel_source
        flags = np.zeros(8, dtype=np.int64)
        flags[k.STRUCTURAL] = 1
        settings = np.zeros(13)
        settings[k.THRUST_MAX], settings[k.DEADBAND] = params.thrust_max, deadband
        settings[k.REVERSE_RATIO], settings[k.DT] = values["reverse_thrust_ratio"], step
        settings[k.LAG] = values["thruster_time_constant"]
        settings[k.GM_DECAY] = 1.0
        empty = np.zeros(0)
        current = np.array([current[0], current[1], 0.0])
        measured = len(MEASURED_INDEX)
        self._before = (settings, flags, np.zeros(6), empty, empty, empty, np.zeros(measured), current,
                        model.allocation, model.drag, model.linear_damping, 1.0 / mass_matrix_diagonal(params),
                        model.mass_inverse, model.m_rb, model.added_mass, model.coriolis, model.restoring,
                        np.zeros(measured), MEASURED_INDEX.astype(np.int64), ANGLE_MEASUREMENTS.astype(np.int64),
                        np.zeros(4, dtype=np.int64))
        groups = 7
        self._after = (np.zeros(groups), np.ones(groups, dtype=np.int64), np.zeros(measured),
                       np.zeros(groups, dtype=np.int64), empty, np.zeros(6), np.zeros(measured, dtype=np.int64))
        self.lag = values["thruster_time_constant"]

    def run(self, state: np.ndarray, commands: np.ndarray,
            thrust: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """States (rows x 12) from ``state`` (12) under ``commands`` (rows x 6), the command of
        row k acting over the step that ends at row k (as the master applies it); row 0 is
        the start.  The thrusters start from ``thrust`` (the lag's state), or at their
        target (settled) without it.  Returns the states and the thrusters' final state."""
        if thrust is None:
            thrust = np.clip(commands[0], -NOMINAL.thrust_max, NOMINAL.thrust_max)
        x = np.concatenate([state, thrust])
        states = np.empty((len(commands), 12))
        states[0] = state
        step = plant_effects_kernel.effects_step
        rows = [np.array(row) for row in commands]
        for k in range(1, len(commands)):
            values, _ = step(x, rows[k], 1, *self._before, 0.0, *self._after)
            x[:12] = values[:12]
            x[12:] = values[-6:]
            states[k] = x[:12]
        return states, x[12:].copy()


def measured_offsets(biases: np.ndarray) -> dict[str, float]:
    """What the sensor biases (RUN_NUISANCES order) add to each measured quantity."""
    return dict(zip(BIAS_OF, (float(b) for b in biases)))


def split_note() -> str:
    """The assumption under the added-mass and inertia figures."""
    return ("The motion determines each total M_ii = rigid + added; the rigid mass (weighed) and the "
            "rigid inertia of the physical set (vehicle.NOMINAL) are held, so the added inertia carries "
            "any error of the assumed rigid inertia, and the total inertia is what the data measure.")
