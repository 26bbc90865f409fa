"""Plant FMU: the true 6-DOF Subjugator (eqs 1-15) and its noisy sensors (eq 35), and every
effect by which a real vehicle differs from that model (fmus/common/plant_effects.py), each
a parameter, all off by default.

With the defaults it is the paper's plant bit for bit: the same kernel RK4
(rigid_body_kernel.rk4_steps), the same PCG64(seed) stream with eight draws at every
publish, every sensor sampling at every step; and then the whole step is one call,
paper_plant_kernel.paper_step.  With any effect on, the step's arithmetic is one call
too, plant_effects_kernel.effects_step: a structural effect (Coriolis, restoring forces,
linear damping, thruster lag) moves the dynamics to plant_effects_kernel.effects_rk4, the
others act around the paper's RK4.  The sampling clocks, dropouts and the DVL are decided
here.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..common.compiled import compiled_or_source
from ..common.draw_blocks import DrawBlock
from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.kinematics import KinematicSingularity, euler_rate_map, rigid_body_kernel, singular_pitch
from ..common.measurement import (ANGLE_MEASUREMENTS, MEASURED_INDEX, MEASURED_STATES, MEASUREMENT_NAMES,
                                  MEASUREMENT_UNITS, NOISE_STD)
from ..common.plant_effects import (COUNTER_NAMES, CURRENT_TRUTH_NAMES, DVL_NAMES, EFFECT_PARAMETERS,
                                    EFFECT_SWITCHES, GROUP_NAMES, GYRO_BIAS_TRUTH_NAMES, SENSOR_GROUPS,
                                    STREAMS, STRUCTURAL, THRUST_NAMES, full_model,
                                    gauss_markov_factors, lock_step, plant_effects_kernel)
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import (DOF, MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS,
                              VehicleDynamics)
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from ..common import plant_effects_kernel as _plant_effects_kernel_source
from . import paper_plant_kernel as _paper_plant_kernel_source

#: The step with every effect off, in one call (compiled where the build could).
paper_plant_kernel = compiled_or_source(_paper_plant_kernel_source)

ROLL, PITCH, YAW = (STATE_NAMES.index(n) for n in ("roll", "pitch", "yaw"))
#: Positions of the biased measurements among the measurements: gyro p q r, then the compass.
BIASED_POSITIONS = np.array([*SENSOR_GROUPS["gyro"], *SENSOR_GROUPS["compass"]], dtype=np.int64)
#: Where paper_step's applied forces start in its result [state, measurements, forces].
PAPER_APPLIED = len(STATE_NAMES) + len(MEASURED_INDEX)
#: Where effects_step's result [state, held measurements, applied, thrust, current, gyro
#: bias, compass bias, current_gm] has each part (its first three are paper_output's).
EFFECTS_THRUST = PAPER_APPLIED + 6
EFFECTS_TRUTH = EFFECTS_THRUST + 6
EFFECTS_GM = EFFECTS_TRUTH + 7
#: The measurement group of each measurement (sample_groups' group_of).
GROUP_OF = np.array([next(i for i, p in enumerate(SENSOR_GROUPS.values()) if j in p)
                     for j in range(len(MEASURED_INDEX))], dtype=np.int64)
GROUPS = len(GROUP_NAMES)              # the measurement groups, then the DVL
#: The draws of an effect that is off.
NO_DRAWS = np.zeros(0)
#: Step sizes whose factors the plant keeps (a variable-step master could offer many).
MAX_STEP_SIZES = 64


class SubjugatorPlant(SubjugatorSlave):
    """The true vehicle: motor forces in, true state and measurements out.

    The per-step values (state, applied and actual thrust, measurements, biases, current)
    are kept as lists of Python floats: they are read and published element by element,
    where numpy's cost per call on 3-12 values is several times the work.  The arithmetic
    on them is the same IEEE operations in the same order as on arrays, so the outputs are
    those of the array form bit for bit; arrays are made only for the kernels.
    """

    component = "plant"
    kernels = (rigid_body_kernel, plant_effects_kernel, paper_plant_kernel)
    description = ("Subjugator AUV, 6-DOF model of eqs 1-15 (diagonal added mass, quadratic "
                   "drag, thruster map B), fixed-step RK4, with Gaussian sensor noise; optional "
                   "effects (Fossen 2011 Coriolis and restoring terms, current, thruster dynamics, "
                   "sensor biases, rates and dropouts, a DVL), all off by default.")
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
            [f"actual thrust of the {m} (after dead zone, reverse ratio and lag)" for m in MOTOR_MEANINGS])
        self.sample_output = self.declare_integers(
            "output", ("dvl_valid",) + COUNTER_NAMES, [None] * 7,
            ["1: the last DVL ping had bottom lock and was not dropped"]
            + [f"{g} samples since initialisation (rises by one at each new sample)" for g in GROUP_NAMES],
            minimum=0)

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.start_time = float(start_time)    # the sensors' sampling instants count from here

    def _effect_values(self) -> dict[str, float]:
        values = {e.name: float(block.get()[0]) for e, block in zip(EFFECT_PARAMETERS, self.effect_blocks)}
        for name in EFFECT_SWITCHES:
            value = getattr(self, name)
            if value not in (0, 1):
                raise ModelError(f"parameter {name} = {value!r} must be 0 or 1")
            values[name] = value
        return values

    def setup(self) -> None:
        nominal = vehicle_parameters(self.vehicle)
        effects = self._effect_values()
        true = nominal.scaled(self.hydro_scale.get()[0])
        added = [effects[f"added_mass_scale_{d}"] for d in DOF]
        drag = [effects[f"drag_scale_{d}"] for d in DOF]
        if any(s != 1.0 for s in added + drag):          # per axis, on top of hydro_scale
            true = replace(true, added_mass=tuple(a * s for a, s in zip(true.added_mass, added)),
                           drag=tuple(d * s for d, s in zip(true.drag, drag)))
        self.dynamics = VehicleDynamics(true, current_ned=self.current.get())
        self.constant_current = self.current.get().tolist()
        self.thrust_max = nominal.thrust_max
        self.noise = self.noise_std.get().tolist()
        #: The eight noises of each publish (draw_blocks.py: the same numbers, drawn in blocks).
        self.noise_draws = DrawBlock(np.random.Generator(np.random.PCG64(self.seed)), len(MEASURED_INDEX))
        self.state = self.initial_state.get().tolist()
        try:   # refuse a start at the singular pitch of eq 5 now, not at the first step
            euler_rate_map(self.state[ROLL], self.state[PITCH])
        except KinematicSingularity as error:
            raise ModelError(f"parameter initial_pitch = {float(self.state[PITCH])!r} rad: {error}") from None
        self.applied = [0.0] * 6
        self.internal_step = self.max_step.get()[0]
        self._setup_effects(effects, nominal, true)
        self._publish_initial()

    def _setup_effects(self, e: dict[str, float], nominal, true) -> None:
        """The effects' models and streams; each flag below keeps a step that has none of
        them exactly the paper's step."""
        if e["thruster_deadband"] > 0.0 and e["thruster_deadband"] >= nominal.thrust_max:
            raise ModelError(f"parameter thruster_deadband = {e['thruster_deadband']!r} must be below "
                             f"thrust_max = {nominal.thrust_max:g} N")
        self.streams = {k: np.random.Generator(np.random.PCG64(np.random.SeedSequence([self.seed, v])))
                        for k, v in STREAMS.items()}
        # The per-step draws come from blocks (draw_blocks.py: the numbers of one draw a step,
        # a Generator call a block); a stream's set-up draws below are made before its block.
        self.force_draws = DrawBlock(self.streams["force"], 6)
        self.current_draws = DrawBlock(self.streams["current"], 2)
        self.dropout_draws = DrawBlock(self.streams["dropout"], len(GROUP_NAMES), "uniform")
        defaults = {p.name: p.default for p in EFFECT_PARAMETERS}
        self.structural = any(e[n] != defaults.get(n, 0) for n in STRUCTURAL)
        self.model = (full_model(nominal.mass, nominal.inertia, true.added_mass, true.drag,
                                 self.dynamics.allocation, e) if self.structural else None)
        self.lag = e["thruster_time_constant"]
        self.deadband, self.reverse_ratio = e["thruster_deadband"], e["reverse_thrust_ratio"]
        self.thruster_effects = self.deadband > 0.0 or self.reverse_ratio != 1.0
        self.thrust = [0.0] * 6
        self.force_density = np.array([e[f"force_noise_density_{d}"] for d in DOF])
        self.force_noise = bool(np.any(self.force_density > 0.0))
        # current: constant + Gauss-Markov on north and east, held over each step
        self.gm_std, self.gm_time = e["current_gm_std"], e["current_gm_time"]
        self.current_gm = [0.0, 0.0]
        if self.gm_std > 0.0:
            # stationary start
            self.current_gm = (self.gm_std * self.streams["current"].standard_normal(2)).tolist()
            self._apply_current()
        # sensor biases: a turn-on value, then a random walk
        self.gyro_walk, self.compass_walk = e["gyro_bias_walk_density"], e["compass_bias_walk_density"]
        bias = self.streams["bias"]
        self.gyro_bias = (e["gyro_bias_std"] * bias.standard_normal(3)).tolist() if e["gyro_bias_std"] > 0 \
            else [0.0] * 3
        self.compass_bias = float(e["compass_bias_std"] * bias.standard_normal()) \
            if e["compass_bias_std"] > 0 else 0.0
        self.biased = any(e[n] > 0 for n in ("gyro_bias_std", "gyro_bias_walk_density", "compass_bias_std",
                                              "compass_bias_walk_density"))
        self.environment = self.gm_std > 0.0 or self.gyro_walk > 0.0 or self.compass_walk > 0.0
        # The walks' draws of a step, one row: the gyro's three, then the compass's one (a
        # Generator's standard_normal(4) is standard_normal(3) then standard_normal(), number
        # for number, so this is the draws made one walk at a time).
        self.bias_draws = DrawBlock(bias, 3 * (self.gyro_walk > 0.0) + (self.compass_walk > 0.0))
        self._factors_step: float | None = None      # the step size of _step_factors' values
        self._factors: dict[float, tuple] = {}        # step size -> its factors (see _step_factors)
        # sensor groups and the DVL: clocks (sample_groups: each group's period and the index
        # of its next sample), dropouts, counters
        self.periods = np.array([e[f"period_{g}"] for g in SENSOR_GROUPS] + [e["dvl_period"]])
        self.clock_index = [1] * GROUPS
        self.dropout = np.array([e[f"dropout_{g}"] for g in GROUP_NAMES])
        self.any_dropout = bool(np.any(self.dropout > 0.0))
        self.every_step = (not self.any_dropout) and bool(np.all(self.periods[:-1] <= 0.0))
        self.counts = [0] * GROUPS
        self.lost_dvl = False
        # DVL
        self.dvl = e["dvl"] == 1
        self.dvl_period, self.dvl_std = e["dvl_period"], e["dvl_std"]
        self.lock_loss_rate, self.outage_mean = e["dvl_lock_loss_rate"], e["dvl_outage_mean"]
        self.dvl_locked, self.dvl_valid = True, 0
        self.dvl_velocity = [0.0] * 3
        self.dvl_output.set_floats(self.dvl_velocity)
        self.held = [0.0] * len(MEASURED_INDEX)
        #: Every effect off: the step is paper_plant_kernel.paper_step, one call.
        self.paper_only = not (self.structural or self.force_noise or self.thruster_effects or self.environment
                               or self.biased or self.dvl or not self.every_step)
        self.kernel_checks_real_inputs = self.paper_only     # paper_step checks the motor commands
        d = self.dynamics
        self.noise_std_array = np.array(self.noise, dtype=float)
        self._paper_arguments = (d.drag, d.inverse_mass, d.added_mass, d.current_ned, self.noise_std_array)
        self._measurement_positions = (MEASURED_INDEX.astype(np.int64), ANGLE_MEASUREMENTS.astype(np.int64))
        self._setup_effects_step()
        self._publish_truth()

    def _setup_effects_step(self) -> None:
        """effects_step's arguments that hold over the run (the current array is updated in
        place); the step's own (dt, the noise factors) are _step_factors'.  Without a
        structural effect the full model's arrays are unused (zeros stand in)."""
        k = _plant_effects_kernel_source     # the positions of the flags and settings (a twin has none)
        flags = [0] * 7
        flags[k.DVL] = int(self.dvl)
        flags[k.STRUCTURAL], flags[k.FORCE_NOISE] = int(self.structural), int(self.force_noise)
        flags[k.GAUSS_MARKOV], flags[k.BIASED] = int(self.gm_std > 0.0), int(self.biased)
        flags[k.GYRO_WALKS], flags[k.COMPASS_WALKS] = int(self.gyro_walk > 0.0), int(self.compass_walk > 0.0)
        self._effects_flags = np.array(flags, dtype=np.int64)
        self._effects_constants = (self.thrust_max, self.deadband, self.reverse_ratio, self.lag)
        d, m = self.dynamics, self.model
        square, vector = np.zeros((6, 6)), np.zeros(6)
        self._effects_model = (
            d.current_ned, d.allocation, d.drag, m.linear_damping if m else vector, d.inverse_mass,
            m.mass_inverse if m else square, m.m_rb if m else square, d.added_mass, m.coriolis if m else 0,
            m.restoring if m else np.zeros(5), self.noise_std_array, *self._measurement_positions,
            BIASED_POSITIONS)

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
                np.array(self.state + self.thrust), self.motor_input.get(), self._substeps, self._settings,
                self._effects_flags, np.array([*self.current_gm, *self.gyro_bias, self.compass_bias]),
                self.force_draws.next_array() if self.force_noise else NO_DRAWS,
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
        if self.environment:    # the current (held over the next step) and the biases moved
            truth = values[EFFECTS_TRUTH:EFFECTS_GM]
            self.dynamics.current_ned[:] = truth[:3]
            self.gyro_bias, self.compass_bias = truth[3:6], truth[6]
            self.current_gm = values[EFFECTS_GM:]
            self.truth_output.set_floats(truth)
        integers = integers.tolist()
        self.counts, self.clock_index = integers[:GROUPS], integers[GROUPS:2 * GROUPS]
        dvl_due, self.lost_dvl = integers[2 * GROUPS:]
        if dvl_due:
            self._ping_dvl()
        self._publish(values[:EFFECTS_THRUST])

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
        force noise's sigma sqrt(S / h), the Gauss-Markov factors and the random walks'
        sqrt(density h).  Kept per step size: a fixed-step master's h = t[k+1] - t[k]
        takes a handful of values a round-off apart (17 over the paper's 30,000 steps),
        and each step must use its own exactly."""
        found = self._factors.get(h)
        if found is None:
            substeps = max(1, math.ceil(h / self.internal_step - 1e-9))
            thrust_max, deadband, reverse_ratio, lag = self._effects_constants
            gm = gauss_markov_factors(self.gm_std, self.gm_time, h) if self.gm_std > 0.0 else (1.0, 0.0)
            settings = np.array([thrust_max, deadband, reverse_ratio, h / substeps, lag, *gm,     # in the order
                                 math.sqrt(self.gyro_walk * h), math.sqrt(self.compass_walk * h),  # of the kernel's
                                 *self.constant_current[:2], *np.sqrt(self.force_density / h)])  # constants
            found = (substeps, h / substeps, settings)
            if len(self._factors) >= MAX_STEP_SIZES:
                self._factors.clear()
            self._factors[h] = found
        self._factors_step = h
        self._substeps, self._dt, self._settings = found

    def _apply_current(self) -> None:
        """The current the kernels read (dynamics.current_ned, NED): the constant plus the
        Gauss-Markov part on north and east."""
        ned = self.dynamics.current_ned
        ned[0] = self.constant_current[0] + self.current_gm[0]
        ned[1] = self.constant_current[1] + self.current_gm[1]

    def internal_state(self) -> dict:
        return {"state": list(self.state), "applied": list(self.applied),
                "streams": {k: g.bit_generator.state for k, g in self.streams.items()},
                "blocks": {k: b.state() for k, b in self._draw_blocks().items()},
                "thrust": list(self.thrust), "current_gm": list(self.current_gm),
                "gyro_bias": list(self.gyro_bias), "compass_bias": self.compass_bias,
                "clocks": dict(zip(SENSOR_GROUPS, self.clock_index)), "dvl_clock": self.clock_index[-1],
                "counts": list(self.counts), "dvl_locked": self.dvl_locked, "dvl_valid": self.dvl_valid,
                "dvl_velocity": list(self.dvl_velocity), "held": list(self.held)}

    def _draw_blocks(self) -> dict[str, DrawBlock]:
        return {"noise": self.noise_draws, "force": self.force_draws, "current": self.current_draws,
                "bias": self.bias_draws, "dropout": self.dropout_draws}

    def restore_internal_state(self, state: dict) -> None:
        def floats(name: str) -> list[float]:
            return [float(v) for v in state[name]]

        self.state = floats("state")
        self.applied = floats("applied")
        for name, generator in self.streams.items():
            generator.bit_generator.state = state["streams"][name]
        for name, block in self._draw_blocks().items():   # after the streams: a block's own is
            block.restore(state["blocks"][name])        # where its current block began
        self.thrust = floats("thrust")
        self.current_gm = floats("current_gm")
        if self.gm_std > 0.0:
            self._apply_current()
        self.gyro_bias = floats("gyro_bias")
        self.compass_bias = float(state["compass_bias"])
        self.clock_index = [int(state["clocks"][g]) for g in SENSOR_GROUPS] + [int(state["dvl_clock"])]
        self.counts = [int(c) for c in state["counts"]]
        self.dvl_locked, self.dvl_valid = bool(state["dvl_locked"]), int(state["dvl_valid"])
        self.dvl_velocity = floats("dvl_velocity")
        self.held = floats("held")

    def _publish_initial(self) -> None:
        """The outputs at initialisation: the first measurements (eq 35, its eight noises
        drawn as at every step), held as the initial sample (counted as none)."""
        environment = np.array([*self.current_gm, *self.gyro_bias, self.compass_bias])
        self.held = plant_effects_kernel.measurements(
            np.array(self.state), environment, self.noise_std_array, self.noise_draws.next_array(),
            *self._measurement_positions, BIASED_POSITIONS, int(self.biased)).tolist()
        self._publish(self.state + self.held + self.applied)

    def _publish(self, paper_values: list[float]) -> None:
        """The step's outputs: ``paper_values`` = [state, held measurements, applied forces]
        (one run of the store), the actual thrust, dvl_valid and the sample counters."""
        self.paper_output.set_floats(paper_values)
        self.thrust_output.set_floats(self.thrust)
        self.sample_output.set_ints([self.dvl_valid, *self.counts])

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

    def _publish_truth(self) -> None:
        """current_true_*, gyro_bias_true_*, compass_bias_true: one run of the store."""
        self.truth_output.set_floats([*self.dynamics.current_ned.tolist(), *self.gyro_bias, self.compass_bias])
