"""Pacing a run to the wall clock (``subjugator run --real-time [FACTOR]``).

The master calls the pacer before each communication step k at simulated
time t; the pacer holds the step back until the wall clock reaches
start + (t - t0) / FACTOR and returns how late the step starts.  A board in
the loop sees requests at the rate it would see them on the vehicle.
Sleeping is coarse (the scheduler wakes a thread up to a few hundred
microseconds late), so the pacer sleeps until shortly before the target
and busy-waits the rest.
"""
from __future__ import annotations

import time

#: The last stretch before a step's start time is busy-waited rather than
#: slept, s: covers the wake-up latency of a sleeping thread on Linux.
SPIN_S = 1e-3


class WallClockPacer:
    """pacing=callable(k, t) -> lateness_s for CoSimulation, and its overrun count."""

    def __init__(self, factor: float, step_size: float, start_time: float = 0.0) -> None:
        if not factor > 0.0:
            raise ValueError(f"--real-time {factor!r}: the factor must be positive (1 = real time)")
        self.factor = float(factor)
        self.start_time = float(start_time)
        self.period_s = step_size / self.factor     # wall time of one step
        self.overruns = 0
        self._origin: float | None = None

    def __call__(self, k: int, t: float) -> float:
        now = time.perf_counter()
        if self._origin is None:          # the clock starts with the first step, after loading
            self._origin = now - (t - self.start_time) / self.factor
        target = self._origin + (t - self.start_time) / self.factor
        if target - now > SPIN_S:
            time.sleep(target - now - SPIN_S)
        while (now := time.perf_counter()) < target:
            pass
        lateness = now - target
        if lateness > self.period_s:      # started after the next step should have
            self.overruns += 1
        return lateness

    def summary(self) -> dict[str, float | int]:
        """The pacing figures metrics.json reports besides the lateness percentiles."""
        return {"real_time_factor": self.factor, "overrun_threshold_s": self.period_s,
                "overruns": self.overruns}


def attach_pacer(simulation, factor: float | None) -> WallClockPacer | None:
    """Pace ``simulation`` (a CoSimulation) at ``factor`` times real time; None leaves it unpaced."""
    if factor is None:
        return None
    pacer = WallClockPacer(factor, simulation.step_size, simulation.start_time)
    simulation.pacing = pacer
    return pacer
