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
import signal
import tempfile
import threading
import time as clock
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from fmpy.model_description import ModelDescription, ScalarVariable

from orchestration.engine.fmu_instance import CoSimulationError, FmuInstance, RealPort
from orchestration.ssp.structure import SystemFileError, SystemStructure, check_connections, parse_value

ALGORITHMS = ("gauss-seidel", "jacobi")


class DivergenceError(RuntimeError):
    """A recorded signal left its bounds or became non-finite."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT), honoured between two communication steps."""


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
    released: list[str] = field(default_factory=list)   # components terminated and freed

    @property
    def ok(self) -> bool:
        return self.error is None

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


def communication_points(start: float, step: float, steps: int) -> list[float]:
    """t_0 .. t_steps on an integer nanosecond grid, as libcosim counts time.

    k * h in floating point drifts by an ulp here and there, so that
    t_k + h != t_k+1; counting nanoseconds makes every step end exactly where
    the next begins, and makes this master and libcosim call the FMUs with
    the same times, bit for bit.
    """
    tick = round(step * 1e9)
    return [start + (k * tick) / 1e9 for k in range(steps + 1)]


def first_non_finite(row: np.ndarray, zeros: np.ndarray) -> int | None:
    """The index of the first NaN or +-Inf in ``row`` (``zeros`` as long), None if none.

    0 * x is 0 for every finite x and NaN for NaN and +-Inf, so the dot
    product with zeros is finite exactly when every value is (and, unlike a
    sum, it cannot overflow): one call per recorded row, and the search for
    the column only when it fails.
    """
    if math.isfinite(row.dot(zeros)):
        return None
    finite = np.isfinite(row)
    return None if finite.all() else int(np.argmin(finite))


# inf * 0 above is meant: numpy's "invalid value" warning for it would only
# precede the DivergenceError that reports the value (filtered for this module only).
warnings.filterwarnings("ignore", "invalid value encountered in dot", RuntimeWarning, module=__name__)


def output_layout(order: list[str], output_names: dict[str, list[str]]
                  ) -> tuple[list[str], dict[str, slice]]:
    """The recorded columns ("time", then each component's Real outputs, in stepping
    order) and each component's slice of the vector of latest outputs (the columns
    after "time")."""
    columns, slices, offset = ["time"], {}, 0
    for name in order:
        columns += [f"{name}.{output}" for output in output_names[name]]
        slices[name] = slice(offset, offset + len(output_names[name]))
        offset += len(output_names[name])
    return columns, slices


def communication_step(order: list[str], gauss_seidel: bool, transfer: Callable[[str], None],
                       step: Callable[[str, float, float], None], read: Callable[[str], None],
                       t: float, h: float) -> None:
    """One communication step from t to t + h of every component, in ``order``.

    Gauss-Seidel: each component's inputs are set from the latest outputs, so
    it sees this step's outputs of those before it; Jacobi: every input is set
    before any component steps, from the previous step's outputs.  The fmpy
    master and the in-process reference loop share it, so that they step alike.
    """
    if gauss_seidel:
        for name in order:
            transfer(name)
            step(name, t, h)
            read(name)
    else:
        for name in order:
            transfer(name)
        for name in order:
            step(name, t, h)
        for name in order:
            read(name)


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


def _check_connections(system: SystemStructure, descriptions: dict[str, ModelDescription]) -> None:
    """The system against its FMUs, before any is instantiated.

    What the file alone must get right (connections join declared outputs to
    declared inputs of one type, one writer per input) is ssp.check_connections;
    on top of it: every declared connector is a variable of its FMU with that
    causality, type and (where both state one) unit, so that a drop-in FMU
    working in lbf or degrees is refused rather than silently misread; only
    Real signals are connected (all the master moves); and an input nobody
    writes has a start value.
    """
    check_connections(system.components, system.connections, system.name)
    problems = []
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in descriptions.items()}
    declared = {c.name: {k.name: k for k in c.connectors} for c in system.components}
    for component in system.components:
        fmu = variables.get(component.name, {})
        for connector in component.connectors:
            variable = fmu.get(connector.name)
            where = f"component {component.name!r}: connector {connector.name!r}"
            if variable is None:
                problems.append(f"{where} ({connector.kind} {connector.type}) is not a variable of its FMU")
            elif variable.causality != connector.kind:
                problems.append(f"{where} is declared {connector.kind}, the FMU's variable is {variable.causality}")
            elif _fmi_type(variable) != connector.type:
                problems.append(f"{where} is declared {connector.type}, the FMU's variable is {variable.type}")
            elif connector.unit and variable.unit and connector.unit != variable.unit:
                problems.append(f"{where} is declared in {connector.unit}, the FMU's variable is in "
                                f"{variable.unit}")
    for c in system.connections:
        kind = declared[c.start_element][c.start_connector].type
        if kind != "Real":
            problems.append(f"connection {c}: only Real signals can be connected, this is {kind}")
    written = {(c.end_element, c.end_connector) for c in system.connections}
    for name, md in descriptions.items():
        for variable in md.modelVariables:
            if variable.causality == "input" and (name, variable.name) not in written and variable.start is None:
                problems.append(f"input {name}.{variable.name} is not connected and has no start value")
    if problems:
        raise SystemFileError("the system does not fit its FMUs: " + "; ".join(problems))


def _fmi_type(variable: ScalarVariable) -> str:
    """The SSP connector type of an FMI variable (SSP 1.0 has no Enumeration connector here)."""
    return "Integer" if variable.type == "Enumeration" else variable.type


def output_columns(descriptions: dict[str, ModelDescription]) -> list[str]:
    """The recordable signals "<component>.<Real output>", the names --bound accepts."""
    return [f"{name}.{v.name}" for name, md in descriptions.items() for v in md.modelVariables
            if v.causality == "output" and v.type == "Real"]


def _value_fits(type_name: str, value: object) -> bool:
    """An SSD or --set value of the FMU variable's type (an Integer literal may set a Real)."""
    if type_name == "Real":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if type_name == "Integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if type_name == "Boolean":
        return isinstance(value, bool)
    return isinstance(value, str)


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
        self.step_size = step_size if step_size is not None else system.step_size
        self.stop_time = stop_time if stop_time is not None else system.stop_time
        self.start_time = system.start_time
        if self.step_size is None:
            raise SystemFileError(f"system {system.name!r} gives no communication step "
                                  f"(osp:FixedStepAlgorithm baseStepSize) and none was given (--step)")
        if self.stop_time is None:
            raise SystemFileError(f"system {system.name!r} gives no stop time "
                                  f"(DefaultExperiment stopTime) and none was given (--stop-time)")
        if not self.step_size > 0 or not math.isfinite(self.step_size):
            raise ValueError(f"step size {self.step_size!r} must be a positive number of seconds")
        if not self.stop_time > self.start_time or not math.isfinite(self.stop_time):
            raise ValueError(f"stop time {self.stop_time!r} must be a finite time after the start "
                             f"time {self.start_time}")
        self.parameters = dict(parameters or {})
        self.replacements = dict(replacements or {})
        self.bounds = dict(bounds or {})
        self.pacing = pacing
        self.order = stepping_order(system)
        self.instances: dict[str, FmuInstance] = {}
        self.stop_requested = False

    # ------------------------------------------------------------------- setup
    def load(self, unzip_root: Path) -> None:
        for component in self.system.components:
            path = self.replacements.get(component.name) or self.system.source_path(component)
            if not Path(path).is_file():
                raise SystemFileError(f"component {component.name!r}: FMU {path} does not exist")
            try:
                self.instances[component.name] = FmuInstance(component.name, Path(path), unzip_root)
            except CoSimulationError as error:
                raise SystemFileError(f"component {component.name!r}: {error.fmu_messages[0]}") from None
            except Exception as error:    # not a zip, no or bad modelDescription.xml
                text = " ".join(str(error).split()) or type(error).__name__
                raise SystemFileError(f"component {component.name!r}: {path} is not a usable FMU ({text})") from None
        unknown = set(self.replacements) - set(self.instances)
        if unknown:
            raise SystemFileError(f"--replace names no component of the system: {', '.join(sorted(unknown))}")
        descriptions = {n: i.model_description for n, i in self.instances.items()}
        _check_connections(self.system, descriptions)
        self._check_bounds(output_columns(descriptions))
        self._resolve_parameters()

    def _check_bounds(self, columns: list[str]) -> None:
        for name, limit in self.bounds.items():
            if name not in columns:
                raise SystemFileError(f"--bound {name}: no such signal; valid names: {', '.join(columns)}")
            if not (isinstance(limit, (int, float)) and math.isfinite(limit) and limit > 0):
                raise SystemFileError(f"--bound {name}={limit!r}: the bound must be a positive number")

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
            variable = self.instances[component].variables.get(name)
            if variable is None:
                raise SystemFileError(f"parameter binding {component}.{name}: the FMU has no such variable")
            if variable.causality not in ("parameter", "input"):
                raise SystemFileError(f"parameter binding {component}.{name}: the FMU's variable is "
                                      f"{variable.causality}, not a parameter")
            if not _value_fits(_fmi_type(variable), value):
                raise SystemFileError(f"parameter binding {component}.{name} = {value!r}: the FMU's "
                                      f"variable is {variable.type}")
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
        """Ports and gather indices, so that a step is array copies and FMI calls only.

        Every FMU's Real outputs live in one float64 vector, ``latest``, in
        column order (components in stepping order): each output port's
        buffer is a slice of it, so fmi2GetReal writes straight into it, a
        recorded row is one copy of it, and a component's inputs are one
        ``take`` from it into the input port's buffer.
        """
        self.output_names: dict[str, list[str]] = {}
        for name, instance in self.instances.items():
            self.output_names[name] = [v.name for v in instance.outputs if v.type == "Real"]
        self.columns, self.slices = output_layout(self.order, self.output_names)
        self.latest = np.zeros(len(self.columns) - 1)
        self.output_ports: dict[str, RealPort] = {
            name: self.instances[name].real_port(self.output_names[name], self.latest[self.slices[name]])
            for name in self.order}
        self.input_ports: dict[str, RealPort] = {}
        #: Per component with connected inputs: (input port, positions of its values in latest).
        self.gathers: dict[str, tuple[RealPort, np.ndarray]] = {}
        for name, instance in self.instances.items():
            links = [c for c in self.system.connections if c.end_element == name]
            port = instance.real_port([c.end_connector for c in links])
            self.input_ports[name] = port
            if links:
                sources = [self.slices[c.start_element].start
                           + self.output_names[c.start_element].index(c.start_connector) for c in links]
                self.gathers[name] = (port, np.array(sources, dtype=np.intp))
        self._zeros = np.zeros(len(self.columns))
        self.bound_checks = [(self.columns.index(k), v) for k, v in self.bounds.items() if k in self.columns]

    def _transfer_inputs(self, name: str) -> None:
        gather = self.gathers.get(name)
        if gather is not None:
            port, sources = gather
            # mode="wrap" only because "raise" buffers the output; the indices are all in range.
            self.latest.take(sources, out=port.values, mode="wrap")
            self.instances[name].write(port)

    def _read_outputs(self, name: str) -> None:
        self.instances[name].read(self.output_ports[name])

    def _record(self, row: np.ndarray, time: float) -> None:
        row[0] = time
        row[1:] = self.latest
        bad = first_non_finite(row, self._zeros)
        if bad is not None:
            raise DivergenceError(f"{self.columns[bad]} became {float(row[bad])!r} at t = {time:.6g} s")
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
        released: list[str] = []
        with tempfile.TemporaryDirectory(prefix="subjugator_") as unzip_root, self._deferred_sigint():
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
                times = communication_points(self.start_time, self.step_size, steps)
                # the hooks bound once: 13 attribute look-ups a step fewer
                order, gauss_seidel = self.order, self.algorithm == "gauss-seidel"
                transfer, step, read = self._transfer_inputs, self._step, self._read_outputs
                for k in range(steps):
                    t, h = times[k], times[k + 1] - times[k]
                    if self.stop_requested:
                        raise RunInterrupted(f"interrupted (SIGINT) at t = {t:.6g} s")
                    if self.pacing:
                        lateness[k] = self.pacing(k, t)
                    communication_step(order, gauss_seidel, transfer, step, read, t, h)
                    self._record(data[k + 1], times[k + 1])
                    recorded = k + 2
            except (CoSimulationError, DivergenceError, SystemFileError, KeyboardInterrupt) as failure:
                error = failure
            finally:
                for name, instance in self.instances.items():
                    if instance.terminate_and_free():
                        released.append(name)
                messages = {n: list(i.messages) for n, i in self.instances.items()}
        return RunResult(self.columns, data[:recorded], self.order,
                         clock.perf_counter() - wall_start, max(recorded - 1, 0), error,
                         None if lateness is None else lateness[:max(recorded - 1, 0)], messages,
                         released)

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

    def _step(self, name: str, t: float, h: float) -> None:
        self.instances[name].do_step(t, h)
