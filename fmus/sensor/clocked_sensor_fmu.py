"""A sensor whose FMI 3.0 form samples at the ticks of a periodic input clock.

The FMI 2.0 form samples and holds: each step finds whether a sample is due
(sensor_fmu.py).  The FMI 3.0 form has a clock ``<component>_clock`` that ticks every
``period`` from start + period, the instants the FMI 2.0 form samples at
(fmus/common/sensor_models.py SampleClock); its outputs are clocked by it.  Under a
host that ticks it (event mode), the step advances only what runs continuously (the
bias's walk) and the sample is taken in event mode at the tick, of the inputs the host
set for the step that ended there: those the FMI 2.0 form samples at the step's end.
So the two forms publish the same samples at the same instants, with the same random
draws in the same order.  Samples are published at ticks only, so a latency is
released at the first tick at or after it has passed.

Under a host that runs no event mode (fmpy's simulate_fmu), the FMI 3.0 form samples
and holds as the FMI 2.0 form does.
"""
from __future__ import annotations

from pythonfmu import Fmi2Causality

from ..common.clocked_slave import ClockedSlave, InputClock
from ..common.fmi_slave import ModelError
from .sensor_fmu import SensorFmu


class ClockedSensorFmu(ClockedSlave, SensorFmu):
    """A sensor with a sampling clock in its FMI 3.0 form."""

    def input_clock(self) -> InputClock:
        outputs = tuple(v.name for v in self.vars.values() if v.causality == Fmi2Causality.output)
        return InputClock(f"{self.component}_clock",
                          f"the {self.component}'s sampling clock: a tick every period from start + period",
                          outputs)

    def clock_interval(self) -> float:
        return self.timing.get_floats()[0]

    def clock_shift(self) -> float:
        return self.clock_interval()

    def setup(self) -> None:
        period = self.clock_interval()
        if self.clocked and not period > 0.0:
            raise ModelError(f"period = {period!r} s: the sampling clock of the FMI 3.0 form ticks every period, "
                             f"which must be positive")
        super().setup()

    def samples_in_step(self) -> bool:
        return not self.clocked

    def tick(self) -> None:
        self.sample(self.now)
        self.release(self.now, self.last_step_size)
