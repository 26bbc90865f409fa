"""A sensor whose FMI 3.0 form publishes at the ticks of a periodic input clock.

The FMI 2.0 form samples and holds: each step finds whether a sample is due and
whether a held-back sample's latency has passed (sensor_fmu.py).  The FMI 3.0 form has
a clock ``<component>_clock`` that ticks every ``period`` from start + period +
``latency`` (the clock's shift counts from the start time, FMI 3.0 section 2.2.9): the
instants at which the FMI 2.0 form publishes, its samples being taken at start + k
period (fmus/common/sensor_models.py SampleClock) and published ``latency`` later.  Its
outputs are clocked by it.  Under a host that ticks it (event mode):

* without latency the sample is taken in event mode at the tick, of the inputs the host
  set for the step that ended there (those the FMI 2.0 form samples at the step's end),
  and published there;
* with a latency (the USBL's acoustic travel) the sample is taken in the step that ends
  at its instant, as the FMI 2.0 form takes it, and published in event mode at the
  tick ``latency`` later.

The step advances only what runs continuously (the bias's walk) and the pings.  So the
two forms publish the same samples at the same instants, with the same random draws in
the same order, as long as the ticks are communication points (the master refuses a
clock that ticks between two).

Under a host that runs no event mode (fmpy's simulate_fmu), the FMI 3.0 form samples
and holds as the FMI 2.0 form does.
"""
from __future__ import annotations

from pythonfmu import Fmi2Causality

from ..common.clocked_slave import ClockedSlave, InputClock
from ..common.fmi_slave import ModelError
from .sensor_fmu import SensorFmu


class ClockedSensorFmu(ClockedSlave, SensorFmu):
    """A sensor with a publishing clock in its FMI 3.0 form."""

    def input_clock(self) -> InputClock:
        outputs = tuple(v.name for v in self.vars.values() if v.causality == Fmi2Causality.output)
        return InputClock(f"{self.component}_clock",
                          f"the {self.component}'s publishing clock: a tick every period from start + period "
                          f"+ latency", outputs)

    def clock_interval(self) -> float:
        return self.timing.get_floats()[0]

    def clock_shift(self) -> float:
        period, latency = self.timing.get_floats()
        return period + latency

    def setup(self) -> None:
        period = self.clock_interval()
        if self.clocked and not period > 0.0:
            raise ModelError(f"period = {period!r} s: the publishing clock of the FMI 3.0 form ticks every period, "
                             f"which must be positive")
        super().setup()

    def _delayed(self) -> bool:
        return self.timing.get_floats()[1] > 0.0

    def samples_in_step(self) -> bool:
        return not self.clocked or self._delayed()

    def releases_in_step(self) -> bool:
        return not self.clocked

    def tick(self) -> None:
        if not self._delayed():
            self.sample(self.now)
        self.release(self.now, self.last_step_size)
