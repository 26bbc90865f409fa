"""Where a step's time goes: each unit's step, the transfers around it, and the
observers' per-step work.  For benchmarks; it adds two clock reads per call."""
from __future__ import annotations

import time
from typing import Mapping, Sequence

import numpy as np

from .execution import Execution, Observer
from .units import Unit


class TimedUnit:
    """A unit that times its step and transfers into a StepTiming, and is otherwise the unit."""

    def __init__(self, unit: Unit, timing: "StepTiming") -> None:
        self.unit, self.timing = unit, timing
        self.name, self.variables, self.output_names = unit.name, unit.variables, unit.output_names
        self._steps = timing.steps.setdefault(unit.name, [])

    @property
    def messages(self):
        return self.unit.messages

    def instantiate(self) -> None:
        self.unit.instantiate()

    def set_value(self, name: str, value: object) -> None:
        self.unit.set_value(name, value)

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        self.unit.enter_initialization(start_time, stop_time)

    def exit_initialization(self) -> None:
        self.unit.exit_initialization()

    def connect(self, latest: np.ndarray, outputs: slice, inputs: Sequence[tuple[str, int]]) -> None:
        self.unit.connect(latest, outputs, inputs)

    def read_outputs(self) -> None:
        start = time.perf_counter()
        self.unit.read_outputs()
        end = time.perf_counter()
        self.timing.transfer += end - start
        self.timing.last_transfer_end = end

    def write_inputs(self) -> None:
        start = time.perf_counter()
        self.unit.write_inputs()
        self.timing.transfer += time.perf_counter() - start

    def step(self, t: float, h: float) -> None:
        start = time.perf_counter()
        self.unit.step(t, h)
        self._steps.append(time.perf_counter() - start)

    def release(self) -> bool:
        return self.unit.release()


class StepTiming(Observer):
    """Collects what its TimedUnits measure, per communication step.  Add it as the last
    observer: the time from the last transfer to its own call is the other observers'
    per-step work (recording, the divergence check)."""

    def __init__(self) -> None:
        self.steps: dict[str, list[float]] = {}
        self.transfer = 0.0
        self.last_transfer_end = 0.0
        self.transfer_per_step: list[float] = []
        self.observers_per_step: list[float] = []
        self.loop_start = self.loop_end = 0.0

    def wrap(self, units: Mapping[str, Unit]) -> dict[str, TimedUnit]:
        return {name: TimedUnit(unit, self) for name, unit in units.items()}

    def started(self, execution: Execution) -> None:
        self.transfer = 0.0
        self.loop_start = time.perf_counter()

    def step_complete(self, k: int, t: float) -> None:
        now = time.perf_counter()
        self.observers_per_step.append(now - self.last_transfer_end)
        self.transfer_per_step.append(self.transfer)
        self.transfer = 0.0
        self.loop_end = now

    def summary(self) -> dict:
        steps = len(self.transfer_per_step)
        loop = self.loop_end - self.loop_start
        stepping = sum(sum(t) for t in self.steps.values())
        return {
            "steps": steps,
            "do_step_median_us": {n: 1e6 * float(np.median(t)) for n, t in self.steps.items()},
            "do_step_mean_us": {n: 1e6 * float(np.mean(t)) for n, t in self.steps.items()},
            "transfer_median_us_per_step": 1e6 * float(np.median(self.transfer_per_step)),
            "record_median_us_per_step": 1e6 * float(np.median(self.observers_per_step)),
            "loop_s": loop,
            "loop_minus_do_steps_us_per_step": 1e6 * (loop - stepping) / steps,
        }
