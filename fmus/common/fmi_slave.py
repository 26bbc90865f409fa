"""The FMI side shared by every Subjugator FMU, on top of pythonfmu's Fmi2Slave.

pythonfmu leaves three things to the model author that a conforming FMU
needs, and this base class supplies them once:

* a complete modelDescription (fmi_model_description.py): units and
  UnitDefinitions, explicit variability and initial, ModelStructure with
  Outputs *and* InitialUnknowns (pythonfmu writes none, which ``fmpy
  validate`` rejects), honest output dependencies (outputs are computed in
  doStep, so none depends directly on an input), and a DefaultExperiment;
* validation: parameters are checked once at initialisation and inputs at
  every step, and a bad value is reported through the FMI logger with the
  component, the variable and the value (a bare Python exception would
  reach the host only as "fmi2Fatal" with no text);
* fast, list-backed storage of the Real variables, read and written by the
  model as contiguous blocks (numpy vectors) and by the host through
  get/set_real without a Python call per variable; Integer inputs and
  outputs (sample counters, validity flags) have a store of their own,
  read and written the same way through get/set_integer.  The project's
  FMI wrapper reads and writes both stores itself (``fmi_direct_store``),
  with no Python call at all.

It is generic: it knows FMI and the kernel loader (to log which kernels run
compiled), not the vehicle.  An FMU that carries the vehicle model declares
its parameters through vehicle_parameters_fmu.py.
"""
from __future__ import annotations

import math
from abc import abstractmethod
from types import ModuleType
from typing import Iterable, Sequence
from xml.etree.ElementTree import Element

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from .compiled import backend, describe
from .fmi_model_description import (UNIT_EXPONENTS, VariableSpec, complete_model_description,
                                    fmi_attributes)

#: The host access methods that the FMI wrapper's direct store stands in for.
HOST_ACCESS = ("get_real", "set_real", "get_integer", "set_integer")
#: How many distinct lists of value references get_real/set_real remember.
MAX_CACHED_ACCESSES = 64


class ModelError(ValueError):
    """A value the model cannot work with; its text names the variable and value."""


class Block:
    """A contiguous run of Real variables, read and written as one vector."""

    __slots__ = ("_store", "start", "stop", "names")

    def __init__(self, store: list, start: int, names: Sequence[str]) -> None:
        self._store = store
        self.start = start
        self.stop = start + len(names)
        self.names = tuple(names)

    def get(self) -> np.ndarray:
        return np.array(self._store[self.start:self.stop])

    def get_floats(self) -> list[float]:
        """The values as a list (no array: the hot path of a model that works on lists)."""
        return self._store[self.start:self.stop]

    def set(self, values: Iterable[float]) -> None:
        if isinstance(values, np.ndarray):   # the usual case; tolist() is one C call
            self._store[self.start:self.stop] = values.astype(float, copy=False).tolist()
        else:
            self._store[self.start:self.stop] = [float(v) for v in values]

    def set_floats(self, values: list[float]) -> None:
        """:meth:`set` of a list the caller knows holds exactly ``len(names)`` Python floats
        (no conversion: the hot path of a model that keeps its per-step values as lists)."""
        self._store[self.start:self.stop] = values

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.names, self._store[self.start:self.stop]))


class IntegerBlock(Block):
    """A contiguous run of Integer variables (counters, flags), read and written as one vector."""

    __slots__ = ()

    def get(self) -> np.ndarray:
        return np.array(self._store[self.start:self.stop], dtype=np.int64)

    def set(self, values: Iterable[int]) -> None:
        if isinstance(values, np.ndarray):
            self._store[self.start:self.stop] = values.astype(np.int64, copy=False).tolist()
        else:
            self._store[self.start:self.stop] = [int(v) for v in values]

    def set_ints(self, values: list[int]) -> None:
        """:meth:`set` of a list the caller knows holds Python ints (no conversion: the hot path)."""
        self._store[self.start:self.stop] = values


class Runs(tuple):
    """How a list of value references reads and writes the store when it is a few runs of
    consecutive variables (a port over two blocks, as the plant's outputs): pairs
    (slice of the store, slice of the values), one slice copy each rather than a Python
    step per variable."""

    __slots__ = ()


def _runs(positions: tuple[int, ...]) -> Runs | None:
    """``positions`` as Runs when they are runs of four or more on average, else None."""
    runs, start = [], 0
    for k in range(1, len(positions) + 1):
        if k == len(positions) or positions[k] != positions[k - 1] + 1:
            runs.append((slice(positions[start], positions[k - 1] + 1), slice(start, k)))
            start = k
    return Runs(runs) if len(runs) * 4 <= len(positions) else None


def _read(store: list, access: slice | Runs | tuple[int, ...]) -> list:
    """The values of ``access`` (SubjugatorSlave's host access) in ``store``."""
    if isinstance(access, slice):
        return store[access]
    if isinstance(access, Runs):
        values: list = []
        for run, _ in access:
            values += store[run]
        return values
    return [store[i] for i in access]


def _write(store: list, access: slice | Runs | tuple[int, ...], values) -> None:
    """``values`` into ``store`` at ``access``."""
    if isinstance(access, slice):
        store[access] = values
    elif isinstance(access, Runs):
        for run, taken in access:
            store[run] = values[taken]
    else:
        for i, value in zip(access, values):
            store[i] = value


def _adjacent_runs(blocks: Sequence[Block]) -> list[tuple[int, int]]:
    """(start, stop) of each run of blocks that follow one another in the store."""
    runs: list[tuple[int, int]] = []
    for block in sorted(blocks, key=lambda b: b.start):
        if runs and runs[-1][1] == block.start:
            runs[-1] = (runs[-1][0], block.stop)
        else:
            runs.append((block.start, block.stop))
    return runs


class SubjugatorSlave(Fmi2Slave):
    """Base of every Subjugator FMU: declare variables, then implement
    :meth:`setup` (after the parameters are known) and :meth:`step`."""

    #: The component role, used in every message ("plant", "controller", ...).
    component = "component"
    author = "Subjugator FMI toolkit contributors"
    license = "MIT"
    version = "1.0.0"
    #: get/set FMU state restores everything (FMI variables + internal_state());
    #: a slave whose setup() has side effects beyond the process (sockets) sets False.
    supports_fmu_state = True
    #: Whether setup() computes the outputs' initial values from the inputs (a controller's
    #: law does), for the InitialUnknowns' dependencies; otherwise from the parameters alone.
    initial_outputs_use_inputs = False
    #: The kernel modules (fmus/common/compiled.py) the model computes with, for the log.
    kernels: tuple[ModuleType, ...] = ()
    #: Whether the model's step() hands every Real input to a kernel that refuses a
    #: non-finite one with ValueError (rigid_body_kernel.finite_length).  do_step then
    #: leaves the check to the kernel, which makes it in nanoseconds where the check in
    #: Python takes 0.4-1 us a step, and reports the refusal as the error naming the
    #: input (:meth:`_named`).  Integer bounds are checked here all the same.  A model
    #: may set it per instance in setup() (the plant does: its effects' path does not).
    kernel_checks_real_inputs = False

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._real: list[float] = []
        self._real_index: dict[int, int] = {}     # value reference -> position in _real
        self._access: dict[tuple[int, ...], slice | Runs | tuple[int, ...]] = {}   # see get_real
        self._last_get_real: list = [None, None]      # [value references, access] (see get_real)
        self._last_set_real: list = [None, None]
        self.specs: list[VariableSpec] = []
        self._inputs: list[Block] = []
        self._input_runs: list[tuple[int, int]] = []   # (start, stop) of adjacent input blocks
        self._parameters: list[Block] = []
        self._integer_minimum: dict[str, int] = {}
        #: Integer inputs and outputs (declare_integers), stored like the Reals.
        self._integer: list[int] = []
        self._integer_index: dict[int, int] = {}
        self._integer_access: dict[tuple[int, ...], slice | Runs | tuple[int, ...]] = {}
        self._last_get_integer: list = [None, None]
        self._last_set_integer: list = [None, None]
        #: (start, stop, names, minimum, maximum) of each bounded block of Integer inputs,
        #: checked at every step.
        self._integer_bounds: list[tuple[int, int, tuple[str, ...], int | None, int | None]] = []
        self.integer_specs: list[VariableSpec] = []
        self._strings: list[str] = []
        self._initialized = False        # True once setup() has built the model
        self._checks_inputs = True       # whether do_step checks the inputs (_plan_input_checks)

    # ----------------------------------------------------------------- declaring
    def declare(self, causality: str, names: Sequence[str], starts: Sequence[float | None],
                units: Sequence[str] | str, descriptions: Sequence[str],
                minimum: float | None = None, exclusive: bool | Sequence[bool] = False,
                maximum: float | None = None) -> Block:
        """Declare a contiguous block of Real variables of one causality.

        ``exclusive`` (one flag, or one per variable) makes ``minimum`` itself illegal;
        ``maximum`` is the largest legal value (a probability's 1).
        """
        if isinstance(units, str):
            units = [units] * len(names)
        if isinstance(exclusive, bool):
            exclusive = [exclusive] * len(names)
        block = Block(self._real, len(self._real), names)
        for name, start, unit, text, strict in zip(names, starts, units, descriptions, exclusive,
                                                   strict=True):
            if unit not in UNIT_EXPONENTS:
                raise KeyError(f"{self.component}: unit {unit!r} of {name} has no definition")
            spec = VariableSpec(name, causality, unit, text,
                                None if causality == "output" else float(start),
                                minimum, strict, maximum=maximum)
            position = len(self._real)
            self._real.append(0.0 if spec.start is None else spec.start)
            self.specs.append(spec)
            kwargs = fmi_attributes(causality)
            variable = Real(name, description=text, **kwargs,
                            getter=lambda i=position: self._real[i],
                            setter=lambda v, i=position: self._real.__setitem__(i, v))
            self.register_variable(variable)
            self._real_index[variable.value_reference] = position
        if causality == "input":
            self._inputs.append(block)
            self._input_runs = _adjacent_runs(self._inputs)
        elif causality == "parameter":
            self._parameters.append(block)
        return block

    def joined(self, *blocks: Block) -> Block:
        """One Block over ``blocks``, which must follow one another in the store: a
        step then reads, or writes, all of them at once."""
        for before, after in zip(blocks, blocks[1:]):
            if before.stop != after.start:
                raise KeyError(f"{self.component}: {after.names[0]} does not follow {before.names[-1]}")
        return Block(self._real, blocks[0].start, [n for b in blocks for n in b.names])

    def declare_integer(self, name: str, start: int, description: str, minimum: int = 0) -> None:
        """An Integer parameter (a seed, a count), stored as an attribute."""
        setattr(self, name, int(start))
        self._integer_minimum[name] = minimum
        self.register_variable(Integer(name, description=description,
                                       causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))

    def declare_integers(self, causality: str, names: Sequence[str], starts: Sequence[int | None],
                         descriptions: Sequence[str], minimum: int | None = None,
                         maximum: int | None = None) -> IntegerBlock:
        """Declare a contiguous block of Integer inputs or outputs (counters, flags).

        An input's value outside [minimum, maximum] is refused at the step, naming it.
        """
        if causality not in ("input", "output"):
            raise KeyError(f"{self.component}: Integer {causality}s are declared with declare_integer")
        block = IntegerBlock(self._integer, len(self._integer), names)
        for name, start, text in zip(names, starts, descriptions, strict=True):
            spec = VariableSpec(name, causality, "-", text, None if causality == "output" else int(start),
                                minimum, False, "Integer", maximum)
            position = len(self._integer)
            self._integer.append(0 if spec.start is None else int(spec.start))
            self.integer_specs.append(spec)
            variable = Integer(name, description=text, **fmi_attributes(causality, "Integer"),
                               **({} if spec.start is None else {"start": int(spec.start)}),
                               getter=lambda i=position: self._integer[i],
                               setter=lambda v, i=position: self._integer.__setitem__(i, int(v)))
            self.register_variable(variable)
            self._integer_index[variable.value_reference] = position
        if causality == "input" and (minimum is not None or maximum is not None):
            self._integer_bounds.append((block.start, block.stop, block.names, minimum, maximum))
        return block

    def declare_string(self, name: str, start: str, description: str) -> None:
        """A String parameter (a file name, a small document), stored as an attribute."""
        setattr(self, name, str(start))
        self._strings.append(name)
        self.register_variable(String(name, description=description,
                                      causality=Fmi2Causality.parameter,
                                      variability=Fmi2Variability.fixed))

    # ------------------------------------------------------------- host access
    # A host asks for the same few lists of value references at every step, so
    # each list is resolved once into a slice of the store (the usual case: a
    # port is a block of consecutive variables), a few runs of them (Runs), or
    # the tuple of its positions.
    # A master asks for one list a step in each direction: the last one and its
    # access are kept, and a list equal to it (compared item by item, which for
    # the same int objects is a pointer test) skips the tuple, its hash and the
    # dict (1.2 us for 127 references, against 0.1).
    def _access_of(self, vrs, last: list, index: dict[int, int], cache: dict) -> slice | Runs | tuple[int, ...]:
        """The access of ``vrs`` (see above), kept in ``last`` = [list, access]."""
        key = tuple(vrs)
        access = cache.get(key)
        if access is None:
            access = self._resolve(key, index, cache)
        last[0], last[1] = list(vrs), access
        return access

    @property
    def fmi_direct_store(self) -> tuple[list, dict, list, dict] | None:
        """The Real and Integer stores with their {value reference: position} maps, for
        the project's FMI wrapper (orchestration/build/native/fmi2_python.cpp), which then
        reads and writes them with no Python call (a host's get and set cost half as much);
        None for a subclass that overrides the host access below, which must stay in charge."""
        own = SubjugatorSlave.__dict__
        if any(getattr(type(self), name) is not own[name] for name in HOST_ACCESS):
            return None
        return self._real, self._real_index, self._integer, self._integer_index

    def get_real(self, vrs):
        last = self._last_get_real
        access = last[1] if vrs == last[0] else self._access_of(vrs, last, self._real_index, self._access)
        return _read(self._real, access)

    def set_real(self, vrs, values):
        last = self._last_set_real
        access = last[1] if vrs == last[0] else self._access_of(vrs, last, self._real_index, self._access)
        _write(self._real, access, values)

    def _resolve(self, key: tuple[int, ...], index: dict[int, int] | None = None,
                 cache: dict | None = None) -> slice | Runs | tuple[int, ...]:
        index = self._real_index if index is None else index
        cache = self._access if cache is None else cache
        positions = tuple(index[vr] for vr in key)   # KeyError for an unknown reference
        if positions and positions == tuple(range(positions[0], positions[0] + len(positions))):
            access: slice | Runs | tuple[int, ...] = slice(positions[0], positions[0] + len(positions))
        else:
            access = _runs(positions) or positions
        if len(cache) < MAX_CACHED_ACCESSES:
            cache[key] = access
        return access

    # Integer inputs and outputs come from their store as the Reals do; an Integer
    # parameter (declare_integer: an attribute) goes through pythonfmu's getter.
    def get_integer(self, vrs):
        last = self._last_get_integer
        access = last[1] if vrs == last[0] else self._integer_access_of(vrs, last)
        if access is None:
            return super().get_integer(vrs)
        return _read(self._integer, access)

    def set_integer(self, vrs, values):
        last = self._last_set_integer
        access = last[1] if vrs == last[0] else self._integer_access_of(vrs, last)
        if access is None:
            return super().set_integer(vrs, values)
        _write(self._integer, access, list(map(int, values)))

    def _integer_access_of(self, vrs, last: list) -> slice | Runs | tuple[int, ...] | None:
        """:meth:`_access_of` in the Integer store; None if a reference is not in it."""
        if not all(vr in self._integer_index for vr in vrs):
            return None
        return self._access_of(vrs, last, self._integer_index, self._integer_access)

    # ---------------------------------------------------------------- lifecycle
    def exit_initialization_mode(self) -> None:
        try:
            self._validate_parameters()
            self.setup()
        except Exception as error:  # reported, then fatal: the instance is unusable
            self._report(self._named(error))
            raise
        self._plan_input_checks()
        self._initialized = True
        self._log_kernels()

    def _log_kernels(self) -> None:
        """Say which kernels run compiled: a fallback to the Python source is a
        warning (the results are the same, the run several times slower)."""
        compiled = [describe(k) for k in self.kernels if backend(k) == "pythran"]
        if compiled:
            self.log(f"{self.component}: compiled kernels: {', '.join(compiled)}")
        for kernel in self.kernels:
            if backend(kernel) != "pythran":
                self.log(f"{self.component}: {describe(kernel)}: the model runs on the Python source, "
                         "correct but slower", Fmi2Status.warning)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if not step_size > 0.0 or not math.isfinite(step_size):
                raise ModelError(f"communication step size = {step_size!r} must be positive")
            if self._checks_inputs:
                self._validate_inputs(current_time)
            self.step(current_time, step_size)
        except Exception as error:   # the step is refused (fmi2Discard), with the reason logged
            self._report(self._named(error), current_time)
            return False
        return True

    def setup(self) -> None:
        """Build the model from the parameter values; raise ModelError if they are unusable."""

    # ---------------------------------------------------------------- FMU state
    def internal_state(self) -> dict:
        """What the model keeps besides its FMI variables (integrator state, RNG,
        covariance), JSON-ready: numpy arrays as lists.  Everything that setup()
        derives from the parameters is left out; it is rebuilt on restore."""
        return {}

    def restore_internal_state(self, state: dict) -> None:
        """Inverse of :meth:`internal_state`, called after setup() on restore."""

    def _get_fmu_state(self) -> dict:
        if not self.supports_fmu_state:
            error = ModelError("fmi2GetFMUstate is not supported (canGetAndSetFMUstate=false)")
            self._report(error)
            raise error
        # pythonfmu keeps the returned object itself as the fmi2FMUstate and
        # serialises it with json: fresh lists and plain numbers only.
        return {"real": list(self._real),
                "integer": {name: int(getattr(self, name)) for name in self._integer_minimum},
                "integer_store": list(self._integer),
                "string": {name: str(getattr(self, name)) for name in self._strings},
                "initialized": self._initialized,
                "internal": self.internal_state() if self._initialized else {}}

    def _set_fmu_state(self, state: dict) -> None:
        try:
            if not self.supports_fmu_state:
                raise ModelError("fmi2SetFMUstate is not supported (canGetAndSetFMUstate=false)")
            real = [float(v) for v in state["real"]]
            if len(real) != len(self._real):
                raise ModelError(f"FMU state has {len(real)} Real values, this model {len(self._real)}")
            integers = [int(v) for v in state.get("integer_store", [])]
            if len(integers) != len(self._integer):
                raise ModelError(f"FMU state has {len(integers)} Integer values, this model {len(self._integer)}")
            self._real[:] = real                  # in place: the blocks share this list
            self._integer[:] = integers
            for name, value in state["integer"].items():
                setattr(self, name, int(value))
            for name, value in state.get("string", {}).items():
                setattr(self, name, str(value))
            if state["initialized"]:
                self.setup()                      # the derived model, from the restored parameters
                self._plan_input_checks()
                self.restore_internal_state(state["internal"])
                self._real[:] = real              # setup() published outputs: put the saved ones back
                self._integer[:] = integers
            self._initialized = bool(state["initialized"])
        except Exception as error:
            self._report(error)
            raise

    @abstractmethod
    def step(self, current_time: float, step_size: float) -> None:
        """Advance from current_time to current_time + step_size and set the outputs."""

    # --------------------------------------------------------------- validation
    def _validate_parameters(self) -> None:
        for block in self._parameters:
            for name, value in block.as_dict().items():
                spec = self._spec(name)
                if not math.isfinite(value):
                    raise ModelError(f"parameter {name} = {value!r} is not finite")
                if spec.minimum is not None:
                    too_small = value <= spec.minimum if spec.exclusive else value < spec.minimum
                    if too_small:
                        relation = ">" if spec.exclusive else ">="
                        raise ModelError(f"parameter {name} = {value!r} must be {relation} {spec.minimum:g}")
                if spec.maximum is not None and value > spec.maximum:
                    raise ModelError(f"parameter {name} = {value!r} must be <= {spec.maximum:g}")
        for name, minimum in self._integer_minimum.items():
            if getattr(self, name) < minimum:
                raise ModelError(f"parameter {name} = {getattr(self, name)!r} must be >= {minimum}")

    def _plan_input_checks(self) -> None:
        """Whether do_step checks the inputs: not when there are none, nor when the
        model's kernel checks the Reals and there is no Integer bound."""
        reals = bool(self._input_runs) and not self.kernel_checks_real_inputs
        self._checks_inputs = reals or bool(self._integer_bounds)

    def _validate_inputs(self, current_time: float) -> None:
        # One sum per run of adjacent input blocks: it is finite when every value is
        # (a NaN or an infinity propagates); only a sum that is not, which finite values
        # can also give by overflowing, is searched value by value.
        store = self._real
        for start, stop in self._input_runs:
            if not math.isfinite(sum(store[start:stop])):
                self._refuse_non_finite_input()
        store_i = self._integer
        for start, stop, names, low, high in self._integer_bounds:   # a block's extremes, then which
            values = store_i[start:stop]
            if (low is not None and min(values) < low) or (high is not None and max(values) > high):
                name, value = next((n, v) for n, v in zip(names, values)
                                   if (low is not None and v < low) or (high is not None and v > high))
                raise ModelError(f"input {name} = {value!r} is outside "
                                 f"[{'' if low is None else low}, {'' if high is None else high}]")

    def _named(self, error: Exception) -> Exception:
        """The error to report: a kernel's refusal of the inputs (a ValueError, with
        kernel_checks_real_inputs) as the ModelError naming the first non-finite one."""
        if (self.kernel_checks_real_inputs and isinstance(error, ValueError)
                and not isinstance(error, ModelError)):
            try:
                self._refuse_non_finite_input()
            except ModelError as named:
                return named
        return error

    def _refuse_non_finite_input(self) -> None:
        """Raise the ModelError naming the first non-finite input, if there is one."""
        for block in self._inputs:
            for name, value in zip(block.names, self._real[block.start:block.stop]):
                if not math.isfinite(value):
                    raise ModelError(f"input {name} = {value!r} is not finite")

    def _spec(self, name: str) -> VariableSpec:
        return next(s for s in self.specs if s.name == name)

    def _report(self, error: Exception, time: float | None = None) -> None:
        when = "" if time is None else f" at t = {time:.6g} s"
        kind = "" if isinstance(error, ModelError) else f"{type(error).__name__}: "
        self.log(f"{self.component}{when}: {kind}{error}", Fmi2Status.error)

    # -------------------------------------------------------- modelDescription
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        return complete_model_description(super().to_xml(model_options), self.specs + self.integer_specs,
                                          [v.causality for v in self.vars.values()],
                                          self.supports_fmu_state, self.initial_outputs_use_inputs)
