"""The adaptive EKF's FMI 3.0 DVL update clock: the measurement update of a step that
fuses a DVL ping runs in event mode, at a tick of this periodic input clock, the DVL's.

The FMI 2.0 estimator (adaptive_ekf_fmu.py) fuses in each step the samples it was given
for the step: under the master's default order (Gauss-Seidel, the DVL before the
estimator) a ping the DVL publishes at its tick T reaches the estimator for its step
from T - h, which predicts to T and fuses the ping there, with the other sensors' new
samples, in one update.  The FMI 3.0 form keeps that arithmetic and moves the update to
event mode at T: its clock ``dvl_update_clock`` ticks with the DVL's, every
``dvl_update_interval`` (the DVL's ``period``) from the start time +
``dvl_update_shift`` (the DVL clock's shift, its period plus its latency; FMI 3.0,
section 2.2.9: the shift counts from the start time).  A step that ends at a tick only
predicts (:meth:`AdaptiveEKF.predict`); the update of its new samples, the DVL's
included, the position fixes after it and the outputs follow in event mode at the tick
(:meth:`AdaptiveEKF.correct`).  Every other step predicts and updates as the FMI 2.0
form does.  The DVL's counter still says whether the ping at a tick was published (a
dropout publishes none), and ``dvl_valid`` whether it had bottom lock.

Under the Jacobi algorithm every input is one communication step old, so a ping is
fused one step after the DVL's tick: the shift is then one step more.  A ping that
arrives for a step that does not end at a tick is refused in one line (the clock does
not match the DVL's).  Under a host that runs no event mode (fmpy's simulate_fmu) the
FMI 3.0 form fuses in its steps, as the FMI 2.0 form does.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..common.clocked_slave import ClockedSlave, InputClock
from ..common.fmi_slave import ModelError

#: The DVL FMU's default period and clock shift (s; fmus/sensor/dvl_fmu.py: a 5 Hz DVL
#: without latency): the clock's defaults.
DVL_PERIOD = DVL_SHIFT = 0.2
#: How close a step's end is to a tick to be that tick (s, relative to the time; as the master's).
TICK_TOLERANCE = 1e-9


class PendingUpdate(NamedTuple):
    """The update a step that ends at a tick leaves for event mode: the step's measurement
    vector, the rows to fuse (AdaptiveEKF.rows), the position fixes' counters, the step."""

    measurement: np.ndarray
    rows: tuple
    aiding_counts: list[int]
    current_time: float
    step_size: float


class DvlUpdateClock(ClockedSlave):
    """The DVL update clock of an estimator FMU (mixed in before EstimatorFmu)."""

    start_time = 0.0

    def declare_update_clock(self) -> None:
        """The clock's parameters (both forms have them; the FMI 2.0 form does not use them)."""
        self.update_timing = self.declare(
            "parameter", ["dvl_update_interval", "dvl_update_shift"], [DVL_PERIOD, DVL_SHIFT],
            "s", ["interval of the FMI 3.0 form's dvl_update_clock: the DVL's period",
                  "first tick of dvl_update_clock after the start time: the DVL clock's shift (its period "
                  "plus latency); one communication step more under the Jacobi algorithm"], minimum=0.0)

    def input_clock(self) -> InputClock:
        return InputClock("dvl_update_clock",
                          "the DVL update's clock, the DVL's: the step ending at a tick fuses its samples "
                          "in event mode there", ())

    def clock_interval(self) -> float:
        return self.update_timing.get_floats()[0]

    def clock_shift(self) -> float:
        return self.update_timing.get_floats()[1]

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = float(start_time)

    def setup_update_clock(self) -> None:
        """Refuse a clock the host cannot tick; nothing is pending."""
        interval = self.clock_interval()
        if self.clocked and not interval > 0.0:
            raise ModelError(f"dvl_update_interval = {interval!r} s: dvl_update_clock ticks every interval, "
                             f"which must be positive")
        self._pending: PendingUpdate | None = None

    def update_ticks_at(self, t: float) -> bool:
        """Whether dvl_update_clock ticks at ``t``: start + shift + k interval, k >= 0."""
        interval, shift = self.clock_interval(), self.clock_shift()
        k = round((t - self.start_time - shift) / interval)
        return k >= 0 and math.isclose(t, self.start_time + shift + k * interval, rel_tol=TICK_TOLERANCE,
                                       abs_tol=TICK_TOLERANCE)

    def check_no_update_pending(self) -> None:
        """A step may begin only once the previous step's update has run (its tick came)."""
        pending = self._pending
        if pending is not None:
            raise ModelError(f"dvl_update_clock did not tick at t = {pending.current_time + pending.step_size:.6g} s "
                             f"(interval {self.clock_interval():g} s, shift {self.clock_shift():g} s): a host that "
                             f"runs event mode must tick it there")

    def refuse_ping_off_the_clock(self, end: float) -> None:
        raise ModelError(f"a DVL ping is to be fused at t = {end:.6g} s, which is no tick of dvl_update_clock "
                         f"(interval {self.clock_interval():g} s, shift {self.clock_shift():g} s from the start): "
                         f"set dvl_update_interval to the DVL's period and dvl_update_shift to its period plus "
                         f"latency (plus one communication step under the Jacobi algorithm)")
