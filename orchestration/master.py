"""The master algorithm: fixed-step co-simulation of an SSP system over fmpy.

Gauss-Seidel (the default) steps the components one after the other in
the order of the connection graph, each with its inputs taken from the
newest outputs; the order is the reverse post-order of a depth-first walk
from the components that have no inputs, so in Figure 3 it is guidance,
controller, plant, estimator, and the loop is cut at the estimator's
output: the estimate for time t, computed at the end of the previous step,
feeds the controller at t.  Jacobi steps every component with the outputs
of the previous communication point, as libcosim's fixed-step algorithm does.
"""
from __future__ import annotations

import math
import tempfile
import time as clock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .fmu_instance import CoSimulationError, FmuInstance, RealPort
from .ssp import Connection, SystemFileError, SystemStructure, parse_value

ALGORITHMS = ("gauss-seidel", "jacobi")


class DivergenceError(RuntimeError):
    """A recorded signal left its bounds or became non-finite."""


@dataclass
class RunResult:
    columns: list[str]
    data: np.ndarray                 # rows recorded so far, first column time
    order: list[str]
    wall_time_s: float
    steps: int
    error: Exception | None = None
    lateness_s: np.ndarray | None = None
    messages: dict[str, list] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.error is None

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


def stepping_order(system: SystemStructure) -> list[str]:
    """Reverse post-order of a DFS from the source components; back edges are the cut."""
    names = [c.name for c in system.components]
    successors: dict[str, list[str]] = {n: [] for n in names}
    has_input = set()
    for c in system.connections:
        if c.end_element not in successors[c.start_element]:
            successors[c.start_element].append(c.end_element)
        has_input.add(c.end_element)
    roots = [n for n in names if n not in has_input] or names[:1]
    visited: set[str] = set()
    post: list[str] = []

    def visit(node: str) -> None:
        visited.add(node)
        for successor in successors[node]:
            if successor not in visited:
                visit(successor)
        post.append(node)

    for root in roots + names:
        if root not in visited:
            visit(root)
    return post[::-1]


def _check_connections(system: SystemStructure, instances: dict[str, FmuInstance]) -> None:
    """Every connection joins an existing output to an existing input of the same type."""
    problems = []
    writers: dict[tuple[str, str], Connection] = {}
    for c in system.connections:
        for element, connector, kind in ((c.start_element, c.start_connector, "output"),
                                         (c.end_element, c.end_connector, "input")):
            if element not in instances:
                problems.append(f"connection {c}: no component named {element!r}")
                continue
            variable = instances[element].variables.get(connector)
            if variable is None:
                problems.append(f"connection {c}: {element} has no variable {connector!r}")
            elif variable.causality != kind:
                problems.append(f"connection {c}: {element}.{connector} is {variable.causality}, not {kind}")
        if c.start_element in instances and c.end_element in instances:
            a = instances[c.start_element].variables.get(c.start_connector)
            b = instances[c.end_element].variables.get(c.end_connector)
            if a is not None and b is not None and a.type != b.type:
                problems.append(f"connection {c}: type {a.type} does not match {b.type}")
        key = (c.end_element, c.end_connector)
        if key in writers:
            problems.append(f"input {c.end_element}.{c.end_connector} has two writers: {writers[key]} and {c}")
        writers[key] = c
    for name, instance in instances.items():
        for variable in instance.model_description.modelVariables:
            if variable.causality == "input" and (name, variable.name) not in writers and variable.start is None:
                problems.append(f"input {name}.{variable.name} is not connected and has no start value")
    if problems:
        raise SystemFileError("the system does not fit its FMUs:\n  " + "\n  ".join(problems))


class CoSimulation:
    """Load a system, run it at a fixed step, and keep every output of every component."""

    def __init__(self, system: SystemStructure, *, algorithm: str = "gauss-seidel",
                 step_size: float | None = None, stop_time: float | None = None,
                 parameters: dict[str, str] | None = None,
                 replacements: dict[str, Path] | None = None,
                 bounds: dict[str, float] | None = None,
                 pacing: Callable[[int, float], float] | None = None) -> None:
        if algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
        self.system = system
        self.algorithm = algorithm
        self.step_size = step_size or system.step_size
        self.stop_time = stop_time if stop_time is not None else system.stop_time
        self.start_time = system.start_time
        if not self.step_size or not self.step_size > 0 or not math.isfinite(self.step_size):
            raise ValueError(f"step size {self.step_size!r} must be a positive number of seconds")
        if self.stop_time is None or not self.stop_time > self.start_time:
            raise ValueError(f"stop time {self.stop_time!r} must be after the start time {self.start_time}")
        self.parameters = dict(parameters or {})
        self.replacements = dict(replacements or {})
        self.bounds = dict(bounds or {})
        self.pacing = pacing
        self.order = stepping_order(system)
        self.instances: dict[str, FmuInstance] = {}

    # ------------------------------------------------------------------- setup
    def load(self, unzip_root: Path) -> None:
        for component in self.system.components:
            path = self.replacements.get(component.name) or self.system.source_path(component)
            if not Path(path).is_file():
                raise SystemFileError(f"component {component.name!r}: FMU {path} does not exist")
            self.instances[component.name] = FmuInstance(component.name, Path(path), unzip_root)
        unknown = set(self.replacements) - set(self.instances)
        if unknown:
            raise SystemFileError(f"--replace names no component of the system: {', '.join(sorted(unknown))}")
        _check_connections(self.system, self.instances)
        self._resolve_parameters()

    def _resolve_parameters(self) -> None:
        """SSD bindings, then command-line values, checked against the FMUs' variables."""
        values: list[tuple[str, str, object]] = []
        for component in self.system.components:
            for name, (_, value) in component.parameters.items():
                values.append((component.name, name, value))
        for qualified, text in self.parameters.items():
            component, _, name = qualified.partition(".")
            if component not in self.instances or not name:
                raise SystemFileError(f"--set {qualified}: no component {component!r}; "
                                      f"components are {', '.join(self.instances)}")
            variable = self.instances[component].variables.get(name)
            settable = [v.name for v in self.instances[component].model_description.modelVariables
                        if v.causality in ("parameter", "input")]
            if variable is None or variable.causality not in ("parameter", "input"):
                raise SystemFileError(f"--set {qualified}: {component} has no parameter {name!r}; "
                                      f"valid names: {', '.join(settable)}")
            try:
                value = parse_value(variable.type if variable.type != "Enumeration" else "Integer", str(text))
            except ValueError:
                raise SystemFileError(f"--set {qualified}={text}: not a valid {variable.type} value") from None
            values.append((component, name, value))
        for component, name, value in values:
            if name not in self.instances[component].variables:
                raise SystemFileError(f"parameter binding {component}.{name}: the FMU has no such variable")
        self._parameter_values = values

    def _initialize(self) -> None:
        for instance in self.instances.values():
            instance.instantiate()
        for component, name, value in self._parameter_values:
            self.instances[component].set_value(name, value)
        for name in self.order:
            instance = self.instances[name]
            instance.time = self.start_time
            instance.call("fmi2SetupExperiment", instance.slave.setupExperiment,
                          startTime=self.start_time, stopTime=self.stop_time)
            instance.call("fmi2EnterInitializationMode", instance.slave.enterInitializationMode)
            instance.call("fmi2ExitInitializationMode", instance.slave.exitInitializationMode)

    def _wire(self) -> None:
        """Ports and gather indices, so that a step is array copies and FMI calls only."""
        self.output_ports: dict[str, RealPort] = {}
        self.output_names: dict[str, list[str]] = {}
        for name, instance in self.instances.items():
            names = [v.name for v in instance.outputs if v.type == "Real"]
            self.output_names[name] = names
            self.output_ports[name] = instance.real_port(names)
        self.input_ports: dict[str, RealPort] = {}
        self.gathers: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        for name, instance in self.instances.items():
            links = [c for c in self.system.connections if c.end_element == name]
            inputs = [c.end_connector for c in links]
            self.input_ports[name] = instance.real_port(inputs)
            gathers = []
            for producer in dict.fromkeys(c.start_element for c in links):
                pairs = [(self.output_names[producer].index(c.start_connector), i)
                         for i, c in enumerate(links) if c.start_element == producer]
                source, target = (np.array(p, dtype=int) for p in zip(*pairs))
                gathers.append((self.output_ports[producer].values, source, target))
            self.gathers[name] = gathers
        self.columns = ["time"] + [f"{n}.{v}" for n in self.order for v in self.output_names[n]]
        self.slices = {}
        offset = 1
        for n in self.order:
            self.slices[n] = slice(offset, offset + len(self.output_names[n]))
            offset += len(self.output_names[n])
        self.bound_checks = [(self.columns.index(k), v) for k, v in self.bounds.items() if k in self.columns]

    def _transfer_inputs(self, name: str) -> None:
        port = self.input_ports[name]
        for values, source, target in self.gathers[name]:
            port.values[target] = values[source]
        self.instances[name].write(port)

    def _read_outputs(self, name: str) -> None:
        self.instances[name].read(self.output_ports[name])

    def _record(self, row: np.ndarray, time: float) -> None:
        row[0] = time
        for name in self.order:
            row[self.slices[name]] = self.output_ports[name].values
        if not np.all(np.isfinite(row)):
            bad = self.columns[int(np.argmin(np.isfinite(row)))]
            raise DivergenceError(f"{bad} became {row[self.columns.index(bad)]!r} at t = {time:.6g} s")
        for index, limit in self.bound_checks:
            if abs(row[index]) > limit:
                raise DivergenceError(f"{self.columns[index]} = {row[index]:.6g} exceeds its bound "
                                      f"{limit:g} at t = {time:.6g} s")

    # --------------------------------------------------------------------- run
    def run(self) -> RunResult:
        """Run to the stop time.  A failure ends the run but keeps every row recorded."""
        steps = int(round((self.stop_time - self.start_time) / self.step_size))
        wall_start = clock.perf_counter()
        data = np.empty((0, 1))
        recorded = 0
        error: Exception | None = None
        lateness = np.zeros(steps) if self.pacing else None
        self.columns = ["time"]
        with tempfile.TemporaryDirectory(prefix="subjugator_") as unzip_root:
            try:
                self.load(Path(unzip_root))
                self._initialize()
                self._wire()
                data = np.empty((steps + 1, len(self.columns)))
                for name in self.order:
                    self._read_outputs(name)
                for name in self.order:          # initial values reach every input before the first step
                    self._transfer_inputs(name)
                self._record(data[0], self.start_time)
                recorded = 1
                h = self.step_size
                for k in range(steps):
                    t = self.start_time + k * h
                    if self.pacing:
                        lateness[k] = self.pacing(k, t)
                    if self.algorithm == "gauss-seidel":
                        for name in self.order:
                            self._transfer_inputs(name)
                            self._step(name, t, h)
                            self._read_outputs(name)
                    else:
                        for name in self.order:
                            self._transfer_inputs(name)
                        for name in self.order:
                            self._step(name, t, h)
                        for name in self.order:
                            self._read_outputs(name)
                    self._record(data[k + 1], self.start_time + (k + 1) * h)
                    recorded = k + 2
            except (CoSimulationError, DivergenceError, SystemFileError, KeyboardInterrupt) as failure:
                error = failure
            finally:
                messages = {n: list(i.messages) for n, i in self.instances.items()}
                for instance in self.instances.values():
                    instance.terminate_and_free()
        return RunResult(self.columns, data[:recorded], self.order,
                         clock.perf_counter() - wall_start, max(recorded - 1, 0), error,
                         None if lateness is None else lateness[:max(recorded - 1, 0)], messages)

    def _step(self, name: str, t: float, h: float) -> None:
        instance = self.instances[name]
        instance.time = t
        instance.call("fmi2DoStep", instance.slave.fmi2DoStep, instance.slave.component, t, h, 1)
