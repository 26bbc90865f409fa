"""The base of every sensor FMU: reads part of the plant's true state, samples it on its own
clock, adds its noise and bias, holds each sample back by its latency, and publishes it
with its sampling instant and a sample counter.

A sensor is a block of its own so that any plant that outputs the true state (the minimal
plant contract, docs/interfaces.md) gets the whole sensor suite, and a system file adds,
removes or replaces one sensor without touching the plant.  What every sensor shares is
here, once:

* parameters ``period`` (0: a sample at every communication step), ``latency`` (from the
  sampling instant to the output), ``dropout`` (the probability that a due sample is
  lost) and ``seed`` (its own stream PCG64(SeedSequence([seed, STREAM])), so that no
  sensor's draws move another's);
* outputs ``<counter>`` (samples published since initialisation: a new sample is a count
  that changed, which survives any communication step) and ``<name>_time`` (the sampling
  instant of the published sample: a delayed measurement is fused at that instant);
* a turn-on bias plus random walk for the sensors that have one (:meth:`declare_bias`).

A subclass declares its true-state inputs and its measurement outputs and writes
:meth:`measure`.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.fmi_slave import SubjugatorSlave
from ..common.fmi_variables import Block, IntegerBlock
from ..common.scenario import PAPER_EXPERIMENT
from ..common.sensor_models import LatencyQueue, SampleClock
from ..common.vehicle import STATE_MEANINGS, STATE_NAMES, STATE_UNITS


class SensorFmu(SubjugatorSlave):
    """A sensor: true state in, measurement, sampling instant and counter out."""

    default_experiment = PAPER_EXPERIMENT
    #: The true states it reads (plant outputs of the minimal contract).
    truth: tuple[str, ...] = ()
    #: Its sample counter's name (an estimator input of the same name).
    counter = "count"
    #: The seed offset of its random stream.
    stream = 0
    #: Defaults of period (s), latency (s) and dropout probability.
    period_default, latency_default, dropout_default = 0.0, 0.0, 0.0

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        #: The bias parameters (std, walk density) and the bias's size, for a sensor that has one.
        self.bias_parameters: tuple[Block, Block, int] | None = None
        self.truth_input = self.declare(
            "input", self.truth, [0.0] * len(self.truth), [STATE_UNITS[STATE_NAMES.index(n)] for n in self.truth],
            [f"true {STATE_MEANINGS[STATE_NAMES.index(n)]}" for n in self.truth])
        self.timing = self.declare(
            "parameter", ["period", "latency"], [self.period_default, self.latency_default], "s",
            ["sampling period (0: a sample at every communication step)",
             "time from a sample's instant to its output (acoustic travel, processing)"], minimum=0.0)
        self.loss = self.declare("parameter", ["dropout"], [self.dropout_default], "1",
                                 ["probability that a due sample is lost"], minimum=0.0, maximum=1.0)
        self.declare_integer("seed", 0, f"seed of this sensor's random stream PCG64(SeedSequence([seed, {self.stream}]))")
        self.declare_measurement()
        self.stamp = self.declare("output", [f"{self.component}_time"], [None], "s",
                                  ["sampling instant of the published sample"])
        self.count_output: IntegerBlock = self.declare_integers(
            "output", [self.counter], [None], [f"{self.component} samples published since initialisation"])
        self.start_time = 0.0

    def declare_measurement(self) -> None:
        """Declare the measurement outputs (and the sensor's own parameters)."""

    def declare_bias(self, size: int, unit: str, walk_unit: str, std: float = 0.0, walk: float = 0.0) -> None:
        """``bias_std`` (the turn-on bias's standard deviation, each axis) and
        ``bias_walk_density`` (its random walk's variance growth rate): b(0) ~ N(0, std^2),
        b+ = b + sqrt(density h) n at every step."""
        std_block = self.declare("parameter", ["bias_std"], [std], unit,
                                 ["standard deviation of each axis' turn-on bias"], minimum=0.0)
        walk_block = self.declare("parameter", ["bias_walk_density"], [walk], walk_unit,
                                  ["random walk of the bias: variance growth rate of each axis"], minimum=0.0)
        self.bias_parameters = (std_block, walk_block, size)

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = float(start_time)

    def setup(self) -> None:
        period, latency = self.timing.get_floats()
        self.clock = SampleClock(self.start_time, period)
        self.queue = LatencyQueue(latency)
        self.dropout = self.loss.get_floats()[0]
        self.random = np.random.Generator(np.random.PCG64(np.random.SeedSequence([self.seed, self.stream])))
        self.bias, self.walk = np.zeros(0), 0.0
        if self.bias_parameters is not None:
            std_block, walk_block, size = self.bias_parameters
            self.bias = std_block.get_floats()[0] * self.random.standard_normal(size)
            self.walk = walk_block.get_floats()[0]
        self.count = 0
        self.now, self.last_step_size = self.start_time, 0.0
        self.setup_sensor()
        self.publish(self.start_time, self.measure(self.truth_input.get(), self.start_time))
        self.count_output.set_ints([0])     # the initial output is held, counted as no sample

    def setup_sensor(self) -> None:
        """The sensor's own set-up from its parameters."""

    def measure(self, truth: np.ndarray, time: float) -> list[float]:
        """The measurement of the true state ``truth`` (the inputs' order) sampled at ``time``:
        every sensor class defines it (this base is never built as an FMU)."""
        raise NotImplementedError

    def available(self, truth: np.ndarray) -> bool:
        """Whether the sensor can sample in this true state (GPS: only at the surface)."""
        return True

    def publish(self, stamp: float, values: list[float]) -> None:
        """Write a released sample's values (the measurement outputs, then its instant)."""
        self.measurement_output.set_floats(values)
        self.stamp.set_floats([stamp])
        self.count_output.set_ints([self.count])

    def step(self, current_time: float, step_size: float) -> None:
        end = current_time + step_size
        self.now, self.last_step_size = end, step_size
        if self.walk > 0.0:
            self.bias = self.bias + math.sqrt(self.walk * step_size) * self.random.standard_normal(self.bias.size)
        if self.samples_in_step() and self.clock.due(end, step_size):
            self.sample(end)
        if self.releases_in_step():
            self.release(end, step_size)

    def samples_in_step(self) -> bool:
        """Whether the step finds the samples due (sampled and held); a sensor whose host
        ticks its clock may sample at the ticks instead (clocked_sensor_fmu.py)."""
        return True

    def releases_in_step(self) -> bool:
        """Whether the step publishes the samples whose latency has passed; a sensor whose
        host ticks its clock publishes at the ticks instead (clocked_sensor_fmu.py)."""
        return True

    def sample(self, time: float) -> None:
        """Take a sample of the inputs at ``time``, unless the sensor cannot or it is lost."""
        truth = self.truth_input.get()
        if self.available(truth) and not (self.dropout > 0.0 and self.random.random() < self.dropout):
            self.queue.push(time, self.measure(truth, time))

    def release(self, time: float, step_size: float) -> None:
        """Publish the samples whose latency has passed by ``time``."""
        for stamp, values in self.queue.released(time, step_size):
            self.count += 1
            self.publish(stamp, values)

    def internal_state(self) -> dict:
        return {"random": self.random.bit_generator.state, "bias": self.bias.tolist(), "count": self.count,
                "clock": self.clock.index, "queue": self.queue.state(), **self.sensor_state()}

    def restore_internal_state(self, state: dict) -> None:
        self.random.bit_generator.state = state["random"]
        self.bias = np.array(state["bias"], dtype=float)
        self.count, self.clock.index = int(state["count"]), int(state["clock"])
        self.queue.restore(state["queue"])
        self.restore_sensor_state(state)

    def sensor_state(self) -> dict:
        """What the sensor keeps beyond the base's (a DVL's lock), JSON-ready."""
        return {}

    def restore_sensor_state(self, state: dict) -> None:
        """Inverse of :meth:`sensor_state`."""
