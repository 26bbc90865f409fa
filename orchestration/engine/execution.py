"""The one fixed-step loop, with the split of OSP libcosim: an *algorithm*
(.algorithms) decides how the units step within a communication step,
*observers* watch (recording, the divergence check, real-time pacing, timing,
progress) and *manipulators* change values (parameter overrides, scheduled events).

Either kind of unit runs in it: FMUs under fmpy (:mod:`.fmu_instance`) or the
same model classes in this interpreter (:mod:`.inprocess`).
"""
from __future__ import annotations

import signal
import threading
import time as clock
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from subjugator.errors import RUN_FAILURES, RunInterrupted
from subjugator.ssp import Connection

from .algorithms import DEFAULT_ALGORITHM, Algorithm, algorithm_named
from .schedule import communication_points, output_layout, step_count
from .units import LogMessage, Unit


class Observer:
    """Watches a run; every hook is optional.  A hook that raises ends the run (with
    the error kept), so a divergence check is an observer too."""

    def started(self, execution: "Execution") -> None:
        """After initialisation and the first exchange of values, before step 0."""

    def step_starting(self, k: int, t: float) -> None:
        """Before communication step k, which starts at t."""

    def step_complete(self, k: int, t: float) -> None:
        """After communication step k - 1: the latest outputs are those at time t (step k)."""

    def finished(self, execution: "Execution", error: BaseException | None) -> None:
        """After the last step or the failure, before the units are released."""


class Manipulator:
    """Changes values of a run; every hook is optional."""

    def initializing(self, execution: "Execution") -> None:
        """Inside initialisation, before the connected inputs are set: parameters are settable."""

    def step_starting(self, k: int, t: float) -> None:
        """Before communication step k, which starts at t."""


@dataclass
class ExecutionReport:
    """How a run ended; the recorded values are the observers' (e.g. a Recorder)."""

    order: list[str]
    columns: list[str]
    steps: int                       # communication steps completed
    wall_time_s: float
    error: BaseException | None
    messages: dict[str, list[LogMessage]] = field(default_factory=dict)
    released: list[str] = field(default_factory=list)


class Execution:
    """Units, their connections and an experiment, run at a fixed communication step."""

    def __init__(self, units: Mapping[str, Unit], connections: Sequence[Connection], order: Sequence[str],
                 *, start_time: float, stop_time: float, step_size: float,
                 algorithm: str | Algorithm = DEFAULT_ALGORITHM, observers: Sequence[Observer] = (),
                 manipulators: Sequence[Manipulator] = ()) -> None:
        self.algorithm = algorithm_named(algorithm)
        self.units = dict(units)
        self.connections = list(connections)
        self.order = list(order)
        self.start_time, self.stop_time, self.step_size = start_time, stop_time, step_size
        self.observers = list(observers)
        self.manipulators = list(manipulators)
        self.steps = step_count(start_time, stop_time, step_size)
        self.times = communication_points(start_time, step_size, self.steps)
        self.columns: list[str] = ["time"]
        self.slices: dict[str, slice] = {}
        #: Every unit's latest Real outputs, in column order (the columns after "time").
        self.latest = np.zeros(0)
        self.stop_requested = False
        #: Communication steps completed so far.
        self.completed_steps = 0
        #: perf_counter at the start of run(): observers measure set-up time from it.
        self.run_started_at = 0.0
        #: Where the latest-output vector lives: None, a vector of its own; else a vector of
        #: the right length given by the caller (an ensemble's row of all its runs' outputs).
        self.latest_storage: np.ndarray | None = None

    # ------------------------------------------------------------------ wiring
    def _wire(self) -> None:
        self.columns, self.slices = output_layout(
            self.order, {name: unit.output_names for name, unit in self.units.items()})
        if self.latest_storage is None:
            self.latest = np.zeros(len(self.columns) - 1)
        else:
            self.latest = self.latest_storage
            self.latest[:] = 0.0
        for name, unit in self.units.items():
            inputs = []
            for c in self.connections:
                if c.end_element == name:
                    producer = self.units[c.start_element]
                    inputs.append((c.end_connector, self.slices[c.start_element].start
                                   + producer.output_names.index(c.start_connector)))
            unit.connect(self.latest, self.slices[name], inputs)

    def _initialize(self) -> None:
        """The FMI 2.0 sequence (FMI 2.0.x, section 4.2.4, the co-simulation state machine):
        every unit enters initialisation, the parameters are set, the connected inputs
        take their sources' initial values, and only then does every unit leave
        initialisation, so that a model that keeps an input at initialisation (a sample
        counter, the controllers' law) keeps the connected value, not the input's start.
        After it, the outputs as initialised reach every input before the first step."""
        for unit in self.units.values():
            unit.instantiate()
        for name in self.order:
            self.units[name].enter_initialization(self.start_time, self.stop_time)
        for manipulator in self.manipulators:
            manipulator.initializing(self)
        self._wire()
        self._propagate_initial_values()
        for name in self.order:
            self.units[name].exit_initialization()
        for name in self.order:
            self.units[name].read_outputs()
        for name in self.order:
            self.units[name].write_inputs()

    def _propagate_initial_values(self) -> None:
        """Inside initialisation: outputs to connected inputs, unit by unit in the stepping
        order, pass after pass until no output changes.  An output that depends on an input
        at initialisation (algebraic feedthrough) moves on one unit per pass against the
        order, so as many passes as units settle any chain without a loop; a loop that has
        not settled by then keeps the last pass's values."""
        units = [self.units[name] for name in self.order]
        for unit in units:
            unit.read_outputs()
        for _ in range(len(units)):
            before = self.latest.copy()
            for unit in units:
                unit.write_inputs()
                unit.read_outputs()
            if np.array_equal(before, self.latest, equal_nan=True):
                break

    # --------------------------------------------------------------------- run
    def run(self) -> ExecutionReport:
        """Initialise and step to the stop time.  A failure ends the run; the units are
        released and the observers keep what they saw."""
        error: BaseException | None = None
        with self._deferred_sigint():
            try:
                self.start()
                self._loop()
            except RUN_FAILURES as failure:
                error = failure
            finally:
                report = self.finish(error)
        return report

    def start(self) -> None:
        """Initialise, and tell the observers: ready for step 0 (run()'s first half, which
        an ensemble of runs stepped together calls for each run)."""
        self.run_started_at = clock.perf_counter()
        self.completed_steps = 0
        self._initialize()
        for observer in self.observers:
            observer.started(self)

    def finish(self, error: BaseException | None) -> ExecutionReport:
        """Tell the observers how the run ended, release the units, and report (run()'s end)."""
        try:
            for observer in self.observers:
                observer.finished(self, error)
        finally:
            released = [name for name, unit in self.units.items() if unit.release()]
        return ExecutionReport(self.order, self.columns, self.completed_steps,
                               clock.perf_counter() - self.run_started_at, error,
                               {n: list(u.messages) for n, u in self.units.items()}, released)

    def step_hooks(self) -> tuple[list, list]:
        """The hooks called before and after each communication step, (before, after): the
        manipulators' and observers' that do something there."""
        before = [m.step_starting for m in self.manipulators if _overrides(m, Manipulator, "step_starting")]
        before += [o.step_starting for o in self.observers if _overrides(o, Observer, "step_starting")]
        after = [o.step_complete for o in self.observers if _overrides(o, Observer, "step_complete")]
        return before, after

    def _loop(self) -> None:
        """The communication steps, the hooks bound once."""
        times = self.times
        advance = self.algorithm.bind([self.units[n] for n in self.order])
        before, after = self.step_hooks()
        for k in range(self.steps):
            t = times[k]
            if self.stop_requested:
                raise RunInterrupted(f"interrupted (SIGINT) at t = {t:.6g} s")
            for hook in before:
                hook(k, t)
            advance(t, times[k + 1] - t)
            self.completed_steps = k + 1
            for hook in after:
                hook(k + 1, times[k + 1])

    @contextmanager
    def _deferred_sigint(self):
        """Ctrl-C sets stop_requested, honoured between steps, so that it never lands
        inside an FMU call: a KeyboardInterrupt raised in a pythonfmu slave's code
        would become fmi2Fatal and leave that FMU impossible to free.  A second
        Ctrl-C interrupts at once."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def handler(signum, frame) -> None:
            if self.stop_requested:
                raise KeyboardInterrupt
            self.stop_requested = True

        previous = signal.signal(signal.SIGINT, handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)


def _overrides(hooked: object, base: type, hook: str) -> bool:
    """Whether ``hooked`` implements ``hook`` itself (the base's are no-ops, not called per step)."""
    return getattr(type(hooked), hook) is not getattr(base, hook)
