"""The variables of a Subjugator FMU: declared in blocks, stored in lists, read and
written by the model as blocks and by the host by value reference.

pythonfmu's Fmi2Slave keeps each variable behind a getter and a setter, a Python call
per variable per access.  :class:`SlaveVariables` keeps the Real variables in one list
(the store) and the Integer inputs and outputs in another, and the model reads and
writes them as contiguous blocks (:class:`Block`: numpy vectors or lists).  The host
reaches them through get/set_real and get/set_integer without a Python call per
variable (a list of value references is resolved once into a slice of the store);
the project's FMI wrapper reads and writes both stores itself (``fmi_direct_store``),
with no Python call at all, and the in-process engine likewise (``value_stores``).
Integer and String parameters are attributes, through pythonfmu's getters.

It is generic: it knows FMI, not the vehicle.  fmi_slave.py builds the FMU's
lifecycle (initialisation, stepping, validation, FMU state) on it.
"""
from __future__ import annotations

from typing import Iterable, NamedTuple, Sequence

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String

from .fmi_model_description import UNIT_EXPONENTS, VariableSpec, fmi_attributes

#: The host access methods that the FMI wrapper's direct store stands in for.
HOST_ACCESS = ("get_real", "set_real", "get_integer", "set_integer")
#: How many distinct lists of value references get_real/set_real remember.
MAX_CACHED_ACCESSES = 64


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


class ValueStores(NamedTuple):
    """A slave's value stores (:attr:`SlaveVariables.value_stores`)."""

    real: list[float]                 # every Real variable's value, by position
    real_index: dict[int, int]        # value reference -> position in ``real``
    integer: list[int]                # every Integer input's and output's value, by position
    integer_index: dict[int, int]     # value reference -> position in ``integer``


class SlaveVariables(Fmi2Slave):
    """The variables of an FMU (see the module docstring); SubjugatorSlave adds the lifecycle."""

    #: The component role, used in every message ("plant", "controller", ...).
    component = "component"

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
        self._value_stores = ValueStores(self._real, self._real_index, self._integer, self._integer_index)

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
    def value_stores(self) -> ValueStores:
        """The Real and Integer stores and their {value reference: position} maps, for a
        caller that steps the model in its own process (orchestration/engine/inprocess.py):
        looked up once, then read and written as list items, with no call per value.  The
        same objects for the instance's life (a restored state is written into them), of
        Python floats and ints: a caller writes only inputs, of those types, and do_step
        checks them.  The model's own values, under any override of the host access."""
        return self._value_stores

    @property
    def fmi_direct_store(self) -> ValueStores | None:
        """:attr:`value_stores`, for the project's FMI wrapper
        (orchestration/build/native/fmi2_python.cpp), which then reads and writes them
        with no Python call (a host's get and set cost half as much); None for a subclass
        that overrides the host access below, which must stay in charge."""
        own = SlaveVariables.__dict__
        if any(getattr(type(self), name) is not own[name] for name in HOST_ACCESS):
            return None
        return self._value_stores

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
