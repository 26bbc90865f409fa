"""Plant FMU: the true 6-DOF Subjugator (eqs 1-15) and its noisy sensors (eq 35), and every
effect by which a real vehicle differs from that model (fmus/common/plant_effects.py), each
a parameter, all off by default.

With the defaults it is the paper's plant bit for bit: the same kernel RK4
(rigid_body_kernel.rk4_steps), the same PCG64(seed) stream with eight draws at every
publish, every sensor sampling at every step; and then the whole step is one call,
paper_plant_kernel.paper_step.  With any effect on, the step's arithmetic is one call
too, plant_effects_kernel.effects_step: a structural effect (Coriolis, restoring forces,
linear damping, thruster dynamics) moves the dynamics to plant_effects_kernel.effects_rk4, the
others act around the paper's RK4.  The sampling clocks, dropouts and the DVL are decided
here.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..common.draw_blocks import DrawBlock
from ..common.fmi_slave import ModelError
from ..common.kinematics import KinematicSingularity, euler_rate_map, rigid_body_kernel
from ..common.measurement import ANGLE_MEASUREMENTS, GROUP_NAMES, MEASURED_INDEX, SENSOR_GROUPS
from ..common.plant_effects import (EFFECT_PARAMETERS, STREAMS, STRUCTURAL, full_model, plant_effects_kernel)
from ..common.scenario import PAPER_EXPERIMENT
from ..common.thruster_model import QUADRATIC_PROPELLER
from ..common.vehicle import DOF, STATE_NAMES, VehicleDynamics
from ..common.vehicle_parameters_fmu import vehicle_parameters
from ..common import plant_effects_kernel as _plant_effects_kernel_source
from .plant_stepping_fmu import GROUPS, PlantStepping, paper_plant_kernel

ROLL, PITCH, YAW = (STATE_NAMES.index(n) for n in ("roll", "pitch", "yaw"))
#: Positions of the biased measurements among the measurements: gyro p q r, then the compass.
BIASED_POSITIONS = np.array([*SENSOR_GROUPS["gyro"], *SENSOR_GROUPS["compass"]], dtype=np.int64)


class SubjugatorPlant(PlantStepping):
    """The true vehicle: motor forces in, true state and measurements out.

    The per-step values (state, applied and actual thrust, measurements, biases, current)
    are kept as lists of Python floats: they are read and published element by element,
    where numpy's cost per call on 3-12 values is several times the work.  The arithmetic
    on them is the same IEEE operations in the same order as on arrays, so the outputs are
    those of the array form bit for bit; arrays are made only for the kernels.

    Its variables are PlantVariables' (plant_variables_fmu.py), its step PlantStepping's
    (plant_stepping_fmu.py); here the model is built from the parameters, and saved and
    restored with the FMU state.
    """

    component = "plant"
    kernels = (rigid_body_kernel, plant_effects_kernel, paper_plant_kernel)
    description = ("Subjugator AUV, 6-DOF model of eqs 1-15 (diagonal added mass, quadratic "
                   "drag, thruster map B), fixed-step RK4, with Gaussian sensor noise; optional "
                   "effects (Fossen 2011 Coriolis and restoring terms, current, thruster dynamics, "
                   "sensor biases, rates and dropouts, a DVL), all off by default.")
    default_experiment = PAPER_EXPERIMENT

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.start_time = float(start_time)    # the sensors' sampling instants count from here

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
        self.disturbance_draws = DrawBlock(self.streams["disturbance"], 6)
        self.current_draws = DrawBlock(self.streams["current"], 2)
        self.dropout_draws = DrawBlock(self.streams["dropout"], len(GROUP_NAMES), "uniform")
        defaults = {p.name: p.default for p in EFFECT_PARAMETERS}
        self.structural = any(e[n] != defaults.get(n, 0) for n in STRUCTURAL)
        self.model = (full_model(nominal.mass, nominal.inertia, true.added_mass, true.drag,
                                 self.dynamics.allocation, e) if self.structural else None)
        self.lag = e["thruster_time_constant"]
        self.propeller = e["thruster_model"] == QUADRATIC_PROPELLER
        if self.propeller and self.lag > 0.0:
            raise ModelError(f"parameter thruster_time_constant = {self.lag!r} s is the first-order lag's; "
                             f"with thruster_model = {QUADRATIC_PROPELLER} (quadratic propeller) it must be 0")
        #: C_q / J (1/rad) and C_t (N.s2/rad2) of the propeller model (plant_effects_kernel.py).
        self.propeller_constants = (e["propeller_torque_coefficient"] / e["motor_inertia"],
                                    e["propeller_thrust_coefficient"])
        self.deadband, self.reverse_ratio = e["thruster_deadband"], e["reverse_thrust_ratio"]
        self.thruster_effects = self.deadband > 0.0 or self.reverse_ratio != 1.0
        self.thrust = [0.0] * 6
        #: The kernel's thruster state: the thrust with the lag, the propeller speeds (rad/s).
        self.thruster_state = [0.0] * 6
        self.force_density = np.array([e[f"force_noise_density_{d}"] for d in DOF])
        self.white_force = bool(np.any(self.force_density > 0.0))
        # band-limited disturbance: a Gauss-Markov force/moment per DOF, started stationary
        self.disturbance_std = np.array([e[f"disturbance_std_{d}"] for d in DOF])
        self.disturbance_time = np.array([e[f"disturbance_time_{d}"] for d in DOF])
        self.band_limited = bool(np.any(self.disturbance_std > 0.0))
        self.disturbance = np.zeros(6)
        if self.band_limited:
            self.disturbance = self.disturbance_std * self.streams["disturbance"].standard_normal(6)
        self.force_noise = self.white_force or self.band_limited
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
        flags = [0] * 8
        flags[k.DVL], flags[k.PROPELLER] = int(self.dvl), int(self.propeller)
        flags[k.STRUCTURAL], flags[k.FORCE_NOISE] = int(self.structural), int(self.force_noise)
        flags[k.GAUSS_MARKOV], flags[k.BIASED] = int(self.gm_std > 0.0), int(self.biased)
        flags[k.GYRO_WALKS], flags[k.COMPASS_WALKS] = int(self.gyro_walk > 0.0), int(self.compass_walk > 0.0)
        self._effects_flags = np.array(flags, dtype=np.int64)
        self._effects_constants = (self.thrust_max, self.deadband, self.reverse_ratio, self.lag,
                                   *self.propeller_constants)
        d, m = self.dynamics, self.model
        square, vector = np.zeros((6, 6)), np.zeros(6)
        self._effects_model = (
            d.current_ned, d.allocation, d.drag, m.linear_damping if m else vector, d.inverse_mass,
            m.mass_inverse if m else square, m.m_rb if m else square, d.added_mass, m.coriolis if m else 0,
            m.restoring if m else np.zeros(5), self.noise_std_array, *self._measurement_positions,
            BIASED_POSITIONS)

    def _publish_initial(self) -> None:
        """The outputs at initialisation: the first measurements (eq 35, its eight noises
        drawn as at every step), held as the initial sample (counted as none)."""
        environment = np.array([*self.current_gm, *self.gyro_bias, self.compass_bias])
        self.held = plant_effects_kernel.measurements(
            np.array(self.state), environment, self.noise_std_array, self.noise_draws.next_array(),
            *self._measurement_positions, BIASED_POSITIONS, int(self.biased)).tolist()
        self._publish(self.state + self.held + self.applied)

    def internal_state(self) -> dict:
        return {"state": list(self.state), "applied": list(self.applied),
                "streams": {k: g.bit_generator.state for k, g in self.streams.items()},
                "blocks": {k: b.state() for k, b in self._draw_blocks().items()},
                "thrust": list(self.thrust), "thruster_state": list(self.thruster_state),
                "disturbance": self.disturbance.tolist(), "current_gm": list(self.current_gm),
                "gyro_bias": list(self.gyro_bias), "compass_bias": self.compass_bias,
                "clocks": dict(zip(SENSOR_GROUPS, self.clock_index)), "dvl_clock": self.clock_index[-1],
                "counts": list(self.counts), "dvl_locked": self.dvl_locked, "dvl_valid": self.dvl_valid,
                "dvl_velocity": list(self.dvl_velocity), "held": list(self.held)}

    def _draw_blocks(self) -> dict[str, DrawBlock]:
        return {"noise": self.noise_draws, "force": self.force_draws, "current": self.current_draws,
                "disturbance": self.disturbance_draws,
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
        self.thruster_state = floats("thruster_state")
        self.disturbance = np.array(floats("disturbance"))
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
