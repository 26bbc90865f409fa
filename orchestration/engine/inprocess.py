"""The models of a system stepped in this interpreter, with no FMI in between.

The yardstick of the co-simulation's cost: the same model classes the FMUs
carry (imported from ``fmus/`` of the checkout, as the catalogue lists
them), the same bindings, stepping order, observers and loop
(:class:`.execution.Execution`); only the units differ: a step is a method
call and the copies are plain Python between the models' variable stores.
What the master spends beyond this is the price of the FMI boundary
(fmpy's ctypes calls and pythonfmu's C++ wrapper).
"""
from __future__ import annotations

from operator import itemgetter
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from pythonfmu import Integer, Real, String

from subjugator.errors import ConfigurationError, CoSimulationError, ParameterError

from .simulation import Simulation
from .units import LogMessage, Unit, VariableInfo


def tuple_getter(positions: list[int]) -> Callable[[list], tuple]:
    """The items at ``positions`` of a list, as one tuple in one C call (itemgetter
    returns a bare item for a single position, hence the special cases)."""
    if len(positions) > 1:
        return itemgetter(*positions)
    if positions:
        return lambda values, i=positions[0]: (values[i],)
    return lambda values: ()


def _type_name(variable) -> str:
    return {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"}.get(type(variable).__name__, "String")


class ModelUnit:
    """One slave instance of a model class, as a unit of the loop (.units.Unit)."""

    def __init__(self, name: str, cls: type) -> None:
        self.name = name
        self.cls = cls
        self.slave = None
        self.messages: list[LogMessage] = []
        probe = cls(instance_name=name)
        self._describe(probe)

    def _describe(self, slave) -> None:
        self.variables: dict[str, VariableInfo] = {
            v.name: VariableInfo(v.name, v.causality.name, _type_name(v), None, v.start is not None)
            for v in slave.vars.values()}
        outputs = [v for v in slave.vars.values() if v.causality.name == "output"]
        #: Real outputs first, then Integer ones (counters, flags: exact in float64 below 2**53).
        self.real_output_names = [v.name for v in outputs if isinstance(v, Real)]
        self.integer_output_names = [v.name for v in outputs if isinstance(v, Integer)]
        self.output_names = self.real_output_names + self.integer_output_names

    def instantiate(self) -> None:
        self.slave = self.cls(instance_name=self.name)
        self._by_name = {v.name: v for v in self.slave.vars.values()}
        #: The slave's value stores (SlaveVariables.value_stores: the same lists for its whole
        #: life), read and written at every step with no call into the slave.
        self._stores = stores = self.slave.value_stores
        self._reals, self._integers = stores.real, stores.integer
        #: Where each output sits in the store, in output_names' order (Real, then Integer).
        self.real_output_positions = [stores.real_index[self._by_name[n].value_reference]
                                      for n in self.real_output_names]
        self.integer_output_positions = [stores.integer_index[self._by_name[n].value_reference]
                                         for n in self.integer_output_names]
        #: All outputs at once as a tuple, straight from the list store.
        self._read = tuple_getter(self.real_output_positions)
        self._read_integers = tuple_getter(self.integer_output_positions)

    def set_value(self, name: str, value: object) -> None:
        variable = self._by_name.get(name)
        if variable is None:
            raise ParameterError(f"parameter binding {self.name}.{name}: the model has no such variable")
        if isinstance(variable, Real):
            self.slave.set_real([variable.value_reference], [float(value)])
        elif isinstance(variable, Integer):
            self.slave.set_integer([variable.value_reference], [int(value)])
        elif isinstance(variable, String):
            self.slave.set_string([variable.value_reference], [str(value)])
        else:
            raise ParameterError(f"{self.name}.{name}: only Real, Integer and String parameters are supported")

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        self._start_time = start_time
        try:
            self.slave.setup_experiment(start_time, stop_time, None)
            self.slave.enter_initialization_mode()
        except Exception:
            raise CoSimulationError(self.name, "enter_initialization_mode", start_time, "error",
                                    self._texts()) from None

    def exit_initialization(self) -> None:
        try:
            self.slave.exit_initialization_mode()
        except Exception:
            raise CoSimulationError(self.name, "exit_initialization_mode", self._start_time, "error",
                                    self._texts()) from None

    def initialize(self, start_time: float, stop_time: float) -> None:
        """Enter and leave initialisation at once: a model run alone, its inputs at their starts."""
        self.enter_initialization(start_time, stop_time)
        self.exit_initialization()

    def connect(self, latest: np.ndarray, outputs: slice, inputs: Sequence[tuple[str, int]]) -> None:
        """Connected inputs gathered with one ``take`` and written into the store in runs
        of consecutive positions, one slice assignment each."""
        self._latest, self._outputs = latest, outputs
        reals = [(n, s) for n, s in inputs if isinstance(self._by_name[n], Real)]
        integers = [(n, s) for n, s in inputs if not isinstance(self._by_name[n], Real)]
        stores = self._stores
        #: Connected Integer inputs: (store position, source position) pairs.
        self._integer_inputs = [(stores.integer_index[self._by_name[n].value_reference], s) for n, s in integers]
        store_positions = [stores.real_index[self._by_name[n].value_reference] for n, _ in reals]
        pairs = sorted(zip(store_positions, (source for _, source in reals)))
        self._sources = np.array([source for _, source in pairs], dtype=np.intp)
        #: The store position of each connected Real input, beside its source in ``latest``
        #: (what an ensemble gathers for all its runs at once).
        self.real_input_positions = np.array([position for position, _ in pairs], dtype=np.intp)
        runs: list[tuple[slice, slice]] = []
        first = 0
        for i in range(1, len(pairs) + 1):
            if i == len(pairs) or pairs[i][0] != pairs[i - 1][0] + 1:
                runs.append((slice(pairs[first][0], pairs[i - 1][0] + 1), slice(first, i)))
                first = i
        self._runs = runs

    @property
    def real_sources(self) -> np.ndarray:
        """The position in ``latest`` of each connected Real input (real_input_positions' order)."""
        return self._sources

    @property
    def connected_integer_inputs(self) -> bool:
        return bool(self._integer_inputs)

    def read_outputs(self) -> None:
        if self.integer_output_names:
            self._latest[self._outputs] = self._read(self._reals) + self._read_integers(self._integers)
        else:
            self._latest[self._outputs] = self._read(self._reals)

    def write_inputs(self) -> None:
        if self._runs:
            values = self._latest.take(self._sources).tolist()
            store = self._reals
            for positions, taken in self._runs:
                store[positions] = values[taken]
        if self._integer_inputs:
            latest, store = self._latest, self._integers
            for position, source in self._integer_inputs:
                store[position] = int(latest[source])

    def step(self, t: float, h: float) -> None:
        if not self.slave.do_step(t, h):
            raise CoSimulationError(self.name, "do_step", t, "discard", self._texts())

    def _texts(self) -> list[str]:
        return [m.msg for m in self.slave.log_queue]

    def release(self) -> bool:
        if self.slave is not None:
            self.messages = [LogMessage(getattr(m.status, "name", str(m.status)), m.category, m.msg) for m in self.slave.log_queue]
            self.slave = None
            return True
        return False


class InProcessSimulation(Simulation):
    """A system's models in this interpreter, as CoSimulation runs their FMUs.

    ``model_classes`` gives the slave class of a model identifier (the stem of the
    FMU file a component names): the engine knows no catalogue, so whoever composes
    the run passes it in (``subjugator.project_fmus.project_model_class``).
    ``classes`` maps a component name to a slave class to use instead.
    """

    def __init__(self, system, *, classes: Mapping[str, type] | None = None,
                 model_classes: Callable[[str], type] | None = None, **options) -> None:
        super().__init__(system, **options)
        self.classes = dict(classes or {})
        self.model_classes = model_classes

    def _replaced(self) -> frozenset[str]:
        return frozenset(self.classes)

    def _load_units(self) -> dict[str, Unit]:
        return {c.name: ModelUnit(c.name, self._class_of(c)) for c in self.system.components}

    def _class_of(self, component) -> type:
        if component.name in self.classes:
            return self.classes[component.name]
        if self.model_classes is None:
            raise ConfigurationError(f"component {component.name!r}: no slave class for "
                                     f"{Path(component.source).name} (give classes= or model_classes=)")
        return self.model_classes(Path(component.source).stem)

    @property
    def setup_time_s(self) -> float:
        return self.stopwatch.setup_time_s

    @property
    def loop_time_s(self) -> float:
        return self.stopwatch.loop_time_s
