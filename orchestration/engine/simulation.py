"""A system file run to its end: the units, the standard observers and manipulators,
and the loop, composed once for FMUs (.cosimulation) and in-process models
(.inprocess) alike."""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Mapping, Sequence

from subjugator.errors import ConfigurationError, ExperimentError
from subjugator.ssp import SystemStructure

from .algorithms import DEFAULT_ALGORITHM, Algorithm, algorithm_named
from .execution import Execution, Manipulator, Observer
from .manipulators import ParameterOverrides, expand_every_component, system_bindings, typed_binding
from .observers import DivergenceCheck, Recorder, Stopwatch
from .result import RunResult
from .schedule import stepping_order
from .units import Unit


def checked_experiment(system: SystemStructure, step_size: float | None,
                       stop_time: float | None) -> tuple[float, float, float]:
    """(start, stop, step) of the run: the given values, else the system's; refused
    unless the step is positive and divides the run into a whole number of steps."""
    step = step_size if step_size is not None else system.step_size
    stop = stop_time if stop_time is not None else system.stop_time
    start = system.start_time
    if step is None:
        raise ExperimentError(f"system {system.name!r} gives no communication step "
                              f"(osp:FixedStepAlgorithm baseStepSize) and none was given")
    if stop is None:
        raise ExperimentError(f"system {system.name!r} gives no stop time (DefaultExperiment stopTime) "
                              f"and none was given")
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise ExperimentError(f"step size {step!r} must be a positive number of seconds")
    if not (isinstance(stop, (int, float)) and math.isfinite(stop) and stop > start):
        raise ExperimentError(f"stop time {stop!r} must be a finite time after the start time {start}")
    steps = round((stop - start) / step)
    if steps < 1 or abs(steps * step - (stop - start)) > 1e-9 * max(1.0, abs(stop)):
        raise ExperimentError(f"step size {step:g} s does not divide the run from {start:g} s to {stop:g} s "
                              f"into a whole number of steps")
    return float(start), float(stop), float(step)


class Simulation(ABC):
    """Load a system, run it at a fixed step, and keep every output of every component.

    ``parameters`` maps ``component.variable`` to a value (a string is read as
    the variable type's literal), applied after the system file's bindings;
    ``*.variable`` sets it in every component that has it (``*.seed``: every noise);
    ``bounds`` maps ``component.output`` to a bound on its magnitude (SI);
    ``observers`` and ``manipulators`` are added to the standard ones.  The system
    file's bindings of parameters that a replacement lacks are dropped, each
    with a notice (``notices``), unless ``strict_bindings``.
    """

    def __init__(self, system: SystemStructure, *, algorithm: str | Algorithm = DEFAULT_ALGORITHM,
                 step_size: float | None = None, stop_time: float | None = None,
                 parameters: Mapping[str, object] | None = None,
                 bounds: Mapping[str, float] | None = None, strict_bindings: bool = False,
                 observers: Sequence[Observer] = (), manipulators: Sequence[Manipulator] = ()) -> None:
        self.system = system
        self.algorithm = algorithm_named(algorithm)
        self.start_time, self.stop_time, self.step_size = checked_experiment(system, step_size, stop_time)
        self.parameters = dict(parameters or {})
        self.strict_bindings = strict_bindings
        #: What the user should know but that does not stop the run (dropped bindings, ...).
        self.notices: list[str] = []
        self.divergence = DivergenceCheck(bounds)
        self.recorder = Recorder()
        self.stopwatch = Stopwatch()
        self.observers = list(observers)
        self.manipulators = list(manipulators)
        self.order = stepping_order([c.name for c in system.components], system.connections)
        self.units: dict[str, Unit] = {}

    @abstractmethod
    def _load_units(self) -> dict[str, Unit]:
        """The system's units, loaded and checked against the system, not yet instantiated."""

    def _replaced(self) -> frozenset[str]:
        """The components that run another model than the system file's."""
        return frozenset()

    def prepare(self) -> Execution:
        """Load and check everything that can be checked before instantiation; a
        ConfigurationError leaves nothing loaded."""
        try:
            self.units = self._load_units()
            variables = {name: unit.variables for name, unit in self.units.items()}
            self.divergence.check_names(self.output_signals())
            bound = [(c.name, name, value) for c in self.system.components
                     for name, (_, value) in c.parameters.items()]
            bindings, dropped = system_bindings(variables, bound, self._replaced(), self.strict_bindings)
            self.notices += dropped
            bindings += [typed_binding(variables, qualified, value, self.system.connections)
                         for qualified, value in expand_every_component(variables, self.parameters,
                                                                        self.system.connections)]
        except ConfigurationError:
            self.release()
            raise
        return Execution(self.units, self.system.connections, self.order,
                         start_time=self.start_time, stop_time=self.stop_time, step_size=self.step_size,
                         algorithm=self.algorithm,
                         observers=[self.stopwatch, self.divergence, self.recorder, *self.observers],
                         manipulators=[ParameterOverrides(bindings), *self.manipulators])

    def release(self) -> None:
        """Release every loaded unit: after a prepare() whose execution will not run."""
        for unit in self.units.values():
            unit.release()

    def refused(self, error: ConfigurationError) -> RunResult:
        """The result of a run refused before it started."""
        return RunResult(["time"], Recorder().recorded(), self.order, 0.0, 0, error, notices=self.notices,
                         stop_time=self.stop_time)

    def output_signals(self) -> list[str]:
        """The recordable signals, "component.output" in column order (after prepare())."""
        return [f"{name}.{output}" for name in self.order for output in self.units[name].output_names]

    def run(self, execution: Execution | None = None) -> RunResult:
        """Run to the stop time (``execution``: one prepare() returned).  A failure ends the
        run but keeps every row recorded; a configuration error found before the run is the
        result's error too."""
        try:
            execution = execution or self.prepare()
        except ConfigurationError as error:
            return self.refused(error)
        report = execution.run()
        return RunResult(report.columns, self.recorder.recorded(), report.order, report.wall_time_s,
                         max(self.recorder.rows - 1, 0), report.error, report.messages, report.released,
                         self.notices, self.stop_time)
