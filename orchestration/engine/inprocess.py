"""The models of a system stepped in one Python loop, with no FMI in between.

The yardstick of the co-simulation's cost: the same model classes the FMUs
carry (imported from ``fmus/`` of the repository, as listed in
orchestration/build.py), the same parameter bindings, the same stepping
order (:func:`orchestration.master.stepping_order`), the same recording
(a :class:`RunResult` with the master's columns) and the same data flow
(every output copied after its component's step into one vector of the
latest outputs, inputs gathered from it, a row one copy of it), but the
copies are plain Python between the models' variable stores, and a step
is a method call.  What the master spends beyond this loop is the price
of the FMI boundary (fmpy's ctypes calls and pythonfmu's C++ wrapper).
"""
from __future__ import annotations

import math
import time as clock
from operator import itemgetter
from pathlib import Path
from typing import Callable

import numpy as np
from pythonfmu import Integer, Real

from orchestration.catalog import model_class
from orchestration.engine.fmu_instance import CoSimulationError
from orchestration.engine.cosimulation import (ALGORITHMS, DivergenceError, RunResult, communication_points, communication_step,
                     first_non_finite, output_layout, stepping_order)
from orchestration.ssp.structure import SystemFileError, SystemStructure


def tuple_getter(positions: list[int]) -> Callable[[list], tuple]:
    """The items at ``positions`` of a list, as one tuple in one C call (itemgetter
    returns a bare item for a single position, hence the special cases)."""
    if len(positions) > 1:
        return itemgetter(*positions)
    if positions:
        return lambda values, i=positions[0]: (values[i],)
    return lambda values: ()


class _Component:
    """One slave instance with its variables looked up by name."""

    def __init__(self, name: str, cls: type) -> None:
        self.name = name
        self.slave = cls(instance_name=name)
        self.by_name = {v.name: v for v in self.slave.vars.values()}
        self.output_names = [v.name for v in self.slave.vars.values()
                             if v.causality.name == "output" and isinstance(v, Real)]
        index = self.slave._real_index
        self.output_positions = [index[self.by_name[n].value_reference] for n in self.output_names]
        #: All outputs at once as a tuple, straight from the list store.
        self.read_outputs = tuple_getter(self.output_positions)

    def set_value(self, name: str, value: object) -> None:
        variable = self.by_name.get(name)
        if variable is None:
            raise SystemFileError(f"parameter binding {self.name}.{name}: the model has no such variable")
        if isinstance(variable, Real):
            self.slave.set_real([variable.value_reference], [float(value)])
        elif isinstance(variable, Integer):
            self.slave.set_integer([variable.value_reference], [int(value)])
        else:
            raise SystemFileError(f"{self.name}.{name}: only Real and Integer parameters are supported")

    def messages(self) -> list[str]:
        return [m.msg for m in self.slave.log_queue]


class InProcessSimulation:
    """Run a system's models in this interpreter, as CoSimulation runs their FMUs.

    ``classes`` maps a component name to a slave class to use instead of the
    one its FMU file names (the FMU's file stem is its model identifier).
    """

    def __init__(self, system: SystemStructure, *, algorithm: str = "gauss-seidel",
                 step_size: float | None = None, stop_time: float | None = None,
                 parameters: dict[str, object] | None = None,
                 classes: dict[str, type] | None = None) -> None:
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
        self.classes = dict(classes or {})
        self.order = stepping_order(system)
        self.components: dict[str, _Component] = {}
        #: Seconds spent in setup (instantiate, parameters, initialise, wiring) and in the stepping loop.
        self.setup_time_s = 0.0
        self.loop_time_s = 0.0

    # ------------------------------------------------------------------- setup
    def setup(self) -> None:
        """Instantiate, bind parameters, initialise and wire, as the master does."""
        for component in self.system.components:
            cls = self.classes.get(component.name) or model_class(Path(component.source).stem)
            self.components[component.name] = _Component(component.name, cls)
        for component in self.system.components:
            for name, (_, value) in component.parameters.items():
                self.components[component.name].set_value(name, value)
        for qualified, value in self.parameters.items():
            name, _, variable = qualified.partition(".")
            if name not in self.components:
                raise SystemFileError(f"parameter {qualified}: no component {name!r}")
            self.components[name].set_value(variable, value)
        for name in self.order:
            slave = self.components[name].slave
            try:
                slave.setup_experiment(self.start_time, self.stop_time, None)
                slave.enter_initialization_mode()
                slave.exit_initialization_mode()
            except Exception:
                raise CoSimulationError(name, "exit_initialization_mode", self.start_time, "error",
                                        self.components[name].messages()) from None
        self._wire()

    def _wire(self) -> None:
        """Where each output goes in ``latest`` and where each connected input comes from.

        ``latest`` holds every component's outputs in column order, as the
        master's vector of the same name; a component's connected inputs are
        written in runs of consecutive store positions, each one slice
        assignment from ``latest`` (an unconnected input keeps its value).
        """
        self.columns, self.slices = output_layout(
            self.order, {name: c.output_names for name, c in self.components.items()})
        self.latest: list[float] = [0.0] * (len(self.columns) - 1)
        self.transfers: dict[str, list[tuple[list, slice, Callable[[list], tuple]]]] = {}
        for name, component in self.components.items():
            slave = component.slave
            pairs = []                          # (store position of the input, position in latest)
            for c in self.system.connections:
                if c.end_element == name:
                    producer = self.components[c.start_element]
                    pairs.append((slave._real_index[component.by_name[c.end_connector].value_reference],
                                  self.slices[c.start_element].start
                                  + producer.output_names.index(c.start_connector)))
            pairs.sort()
            runs: list[list[tuple[int, int]]] = []
            for pair in pairs:
                if runs and pair[0] == runs[-1][-1][0] + 1:
                    runs[-1].append(pair)
                else:
                    runs.append([pair])
            self.transfers[name] = [(slave._real, slice(run[0][0], run[-1][0] + 1),
                                     tuple_getter([source for _, source in run])) for run in runs]
        self._zeros = np.zeros(len(self.columns))

    def _transfer_inputs(self, name: str) -> None:
        latest = self.latest
        for store, positions, gather in self.transfers[name]:
            store[positions] = gather(latest)

    def _read_outputs(self, name: str) -> None:
        component = self.components[name]
        self.latest[self.slices[name]] = component.read_outputs(component.slave._real)

    def _step(self, name: str, t: float, h: float) -> None:
        slave = self.components[name].slave
        if not slave.do_step(t, h):
            raise CoSimulationError(name, "do_step", t, "discard", self.components[name].messages())

    def _record(self, row: np.ndarray, time: float) -> None:
        row[0] = time
        row[1:] = self.latest
        bad = first_non_finite(row, self._zeros)
        if bad is not None:
            raise DivergenceError(f"{self.columns[bad]} became {row[bad]!r} at t = {time:.6g} s")

    # --------------------------------------------------------------------- run
    def run(self) -> RunResult:
        """Set up and run to the stop time; a failure ends the run, keeping what was recorded."""
        steps = int(round((self.stop_time - self.start_time) / self.step_size))
        wall_start = clock.perf_counter()
        data = np.empty((0, 1))
        recorded = 0
        error: Exception | None = None
        self.columns = ["time"]
        try:
            self.setup()
            data = np.empty((steps + 1, len(self.columns)))
            for name in self.order:
                self._read_outputs(name)
            for name in self.order:
                self._transfer_inputs(name)
            self._record(data[0], self.start_time)
            recorded = 1
            loop_start = clock.perf_counter()
            self.setup_time_s = loop_start - wall_start
            times = communication_points(self.start_time, self.step_size, steps)
            # the hooks bound once: 13 attribute look-ups a step fewer
            order, gauss_seidel = self.order, self.algorithm == "gauss-seidel"
            transfer, step, read = self._transfer_inputs, self._step, self._read_outputs
            for k in range(steps):
                t, h = times[k], times[k + 1] - times[k]
                communication_step(order, gauss_seidel, transfer, step, read, t, h)
                self._record(data[k + 1], times[k + 1])
                recorded = k + 2
            self.loop_time_s = clock.perf_counter() - loop_start
        except (CoSimulationError, DivergenceError, SystemFileError, KeyboardInterrupt) as failure:
            error = failure
        messages = {n: c.messages() for n, c in self.components.items()}
        return RunResult(self.columns, data[:recorded], self.order,
                         clock.perf_counter() - wall_start, max(recorded - 1, 0), error, None, messages)
