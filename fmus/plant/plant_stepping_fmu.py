"""The plant FMU's step (fmus/plant/plant_fmu.py sets it up): one kernel call a step.

With every effect off the step is paper_plant_kernel.paper_step; with any effect on,
plant_effects_kernel.effects_step, and a DVL ping when one is due.  What depends on the
communication step size alone is computed once per size (:meth:`PlantStepping._step_factors`).
"""
from __future__ import annotations

import math

import numpy as np

from ..common.compiled import compiled_or_source
from ..common.fmi_slave import ModelError
from ..common.kinematics import singular_pitch
from ..common.measurement import GROUP_NAMES, MEASURED_INDEX, SENSOR_GROUPS
from ..common.plant_effects import gauss_markov_factors, lock_step, plant_effects_kernel
from ..common.vehicle import STATE_NAMES
from . import paper_plant_kernel as _paper_plant_kernel_source
from .plant_variables_fmu import PlantVariables

#: The step with every effect off, in one call (compiled where the build could).
paper_plant_kernel = compiled_or_source(_paper_plant_kernel_source)

#: Where paper_step's applied forces start in its result [state, measurements, forces].
PAPER_APPLIED = len(STATE_NAMES) + len(MEASURED_INDEX)
#: Where effects_step's result [state, held measurements, applied, thrust, current, gyro
#: bias, compass bias, current_gm, thruster state] has each part (its first three are
#: paper_output's).
EFFECTS_THRUST = PAPER_APPLIED + 6
EFFECTS_TRUTH = EFFECTS_THRUST + 6
EFFECTS_GM = EFFECTS_TRUTH + 7
EFFECTS_THRUSTER_STATE = EFFECTS_GM + 2
#: The measurement group of each measurement (sample_groups' group_of).
GROUP_OF = np.array([next(i for i, p in enumerate(SENSOR_GROUPS.values()) if j in p)
                     for j in range(len(MEASURED_INDEX))], dtype=np.int64)
GROUPS = len(GROUP_NAMES)              # the measurement groups, then the DVL
#: The draws of an effect that is off.
NO_DRAWS = np.zeros(0)
#: Step sizes whose factors the plant keeps (a variable-step master could offer many).
MAX_STEP_SIZES = 64


class PlantStepping(PlantVariables):
    """The step of a plant that SubjugatorPlant.setup has built (its state as lists of floats)."""

    def step(self, current_time: float, step_size: float) -> None:
        if step_size != self._factors_step:
            self._step_factors(step_size)
        if self.paper_only:
            self._paper_step()
        else:
            self._effects_step(current_time + step_size)

    def _effects_step(self, t: float) -> None:
        """The step with effects on, its arithmetic and its sampling in one call
        (effects_step), and a DVL ping if one is due at the end time ``t``."""
        try:
            values, integers = plant_effects_kernel.effects_step(
                np.array(self.state + self.thruster_state), self.motor_input.get(), self._substeps,
                self._settings, self._effects_flags, np.array([*self.current_gm, *self.gyro_bias, self.compass_bias]),
                self._step_disturbance() if self.force_noise else NO_DRAWS,
                self.current_draws.next_array() if self.gm_std > 0.0 else NO_DRAWS,
                self.bias_draws.next_array() if self.bias_draws.size else NO_DRAWS,
                self.noise_draws.next_array(), *self._effects_model, t - self.start_time, self.periods,
                np.array(self.clock_index), np.array(self.held), np.array(self.counts),
                self.dropout_draws.next_array() if self.any_dropout else NO_DRAWS, self.dropout, GROUP_OF)
        except ArithmeticError as error:
            raise singular_pitch(error) from None
        values = values.tolist()
        state = values[:len(STATE_NAMES)]
        if not math.isfinite(sum(state)):     # one cheap test; which state, only if it fails
            self._refuse_diverged(state)
        self.state = state
        self.held, self.applied = values[len(STATE_NAMES):PAPER_APPLIED], values[PAPER_APPLIED:EFFECTS_THRUST]
        self.thrust = values[EFFECTS_THRUST:EFFECTS_TRUTH]
        self.thruster_state = values[EFFECTS_THRUSTER_STATE:]
        if self.environment:    # the current (held over the next step) and the biases moved
            truth = values[EFFECTS_TRUTH:EFFECTS_GM]
            self.dynamics.current_ned[:] = truth[:3]
            self.gyro_bias, self.compass_bias = truth[3:6], truth[6]
            self.current_gm = values[EFFECTS_GM:EFFECTS_THRUSTER_STATE]
            self.truth_output.set_floats(truth)
        integers = integers.tolist()
        self.counts, self.clock_index = integers[:GROUPS], integers[GROUPS:2 * GROUPS]
        dvl_due, self.lost_dvl = integers[2 * GROUPS:]
        if dvl_due:
            self._ping_dvl()
        self._publish(values[:EFFECTS_THRUST])

    def _step_disturbance(self) -> np.ndarray:
        """This step's process noise tau_d (N, N.m), held over the step: the white part
        sigma n (sigma = sqrt(S / h)) plus the Gauss-Markov disturbance, which then takes
        its exact step d+ = a d + b n (gauss_markov_factors, per DOF)."""
        white = self._white_sigma * self.force_draws.next_array() if self.white_force else None
        if not self.band_limited:
            return white
        tau = self.disturbance if white is None else self.disturbance + white
        decay, drive = self._disturbance_factors
        self.disturbance = decay * self.disturbance + drive * self.disturbance_draws.next_array()
        return tau

    def _paper_step(self) -> None:
        """:meth:`step` and :meth:`_publish` with every effect off, as paper_step computes
        them (the same numbers, bit for bit)."""
        try:
            values = paper_plant_kernel.paper_step(
                self.state, self.motor_input.get_floats(), self.thrust_max, self.dynamics.allocation,
                self._dt, self._substeps, *self._paper_arguments, self.noise_draws.next_array(),
                *self._measurement_positions)
        except ArithmeticError as error:
            raise singular_pitch(error) from None
        except ValueError:                  # paper_step refused a non-finite motor command:
            self.noise_draws.give_back()    # the step is refused whole, its noise unused
            raise
        state = values[:len(STATE_NAMES)]
        if not math.isfinite(sum(state)):
            self._refuse_diverged(state)
        self.state, self.held, self.applied = state, values[len(state):PAPER_APPLIED], values[PAPER_APPLIED:]
        self.thrust = self.applied
        counts = self.counts
        n = counts[0] + 1
        counts[:5] = (n, n, n, n, n)
        self._publish(values)

    @staticmethod
    def _refuse_diverged(state: list[float]) -> None:
        """Raise the ModelError naming the first state that is not finite, if one is not."""
        if not all(map(math.isfinite, state)):
            position = next(i for i, value in enumerate(state) if not math.isfinite(value))
            raise ModelError(f"state {STATE_NAMES[position]} became {state[position]!r}: the model diverged")

    def _step_factors(self, h: float) -> None:
        """What depends on the communication step size h alone: the RK4 substeps, the
        white force noise's sigma sqrt(S / h), the Gauss-Markov factors (current and
        disturbance) and the random walks' sqrt(density h).  Kept per step size: a
        fixed-step master's h = t[k+1] - t[k] takes a handful of values a round-off apart
        (17 over the paper's 30,000 steps), and each step must use its own exactly."""
        found = self._factors.get(h)
        if found is None:
            substeps = max(1, math.ceil(h / self.internal_step - 1e-9))
            thrust_max, deadband, reverse_ratio, lag, propeller_gain, thrust_coefficient = self._effects_constants
            gm = gauss_markov_factors(self.gm_std, self.gm_time, h) if self.gm_std > 0.0 else (1.0, 0.0)
            settings = np.array([thrust_max, deadband, reverse_ratio, h / substeps, lag, *gm,     # in the order
                                 math.sqrt(self.gyro_walk * h), math.sqrt(self.compass_walk * h),  # of the kernel's
                                 *self.constant_current[:2], propeller_gain, thrust_coefficient])  # constants
            disturbance = np.array([gauss_markov_factors(s, t, h) for s, t in
                                    zip(self.disturbance_std, self.disturbance_time)]).T
            found = (substeps, h / substeps, settings, np.sqrt(self.force_density / h), disturbance)
            if len(self._factors) >= MAX_STEP_SIZES:
                self._factors.clear()
            self._factors[h] = found
        self._factors_step = h
        self._substeps, self._dt, self._settings, self._white_sigma, self._disturbance_factors = found

    def _apply_current(self) -> None:
        """The current the kernels read (dynamics.current_ned, NED): the constant plus the
        Gauss-Markov part on north and east."""
        ned = self.dynamics.current_ned
        ned[0] = self.constant_current[0] + self.current_gm[0]
        ned[1] = self.constant_current[1] + self.current_gm[1]

    def _ping_dvl(self) -> None:
        """One ping: bottom lock (a two-state Markov chain), the noise (drawn at every ping),
        then a valid velocity over ground, or the last one held with dvl_valid = 0."""
        if not self.dvl_locked or self.lock_loss_rate > 0.0:
            uniform = float(self.streams["dvl_lock"].random())
            self.dvl_locked = lock_step(self.dvl_locked, uniform, self.lock_loss_rate, self.outage_mean,
                                        self.dvl_period)
        noise = self.streams["dvl_noise"].standard_normal(3).tolist()
        self.dvl_valid = int(self.dvl_locked and not self.lost_dvl)
        if self.dvl_valid:     # nu[:3]: body-frame velocity over ground
            self.dvl_velocity = [v + self.dvl_std * n for v, n in zip(self.state[:3], noise)]
            self.dvl_output.set_floats(self.dvl_velocity)
        self.counts[-1] += 1
