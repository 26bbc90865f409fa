"""One FMU under fmpy, as a unit of the stepping loop (.units.Unit): loading,
logging, typed access, errors.

Built on fmpy's FMU2Slave.  Two things are added: every instance logs
through a callback that keeps the FMU's messages (a pythonfmu FMU reports
the reason for a failure only there), and the per-step transfers use
preallocated ctypes arrays, so a step costs one fmi2GetReal and one
fmi2SetReal per component rather than a list conversion per variable.
The per-step calls (fmi2GetReal, fmi2SetReal, fmi2DoStep) go through
function pointers of their own, without argtypes (see _bind_step_calls).
"""
from __future__ import annotations

import atexit
import ctypes
import os
import shutil
import tempfile
from pathlib import Path
from typing import NoReturn, Sequence

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.model_description import ModelDescription, ScalarVariable

from subjugator.errors import CoSimulationError

from .ports import IntegerPort, RealPort
from .units import LogMessage, VariableInfo

STATUS_LABELS = ("ok", "warning", "discard", "error", "fatal", "pending")
#: fmi2Warning: a status above it is a failure (fmpy's _call draws the same line).
FMI2_WARNING = 1


#: The live instances by instance name.  fmpy's native logger proxy keeps ONE
#: Python callback per process (the last one registered), so every FMU's
#: messages arrive there; they are routed to their own instance by the
#: instance name the FMU passes to the logger.
_LIVE: dict[str, "FmuInstance"] = {}
#: pythonfmu's own text when a Python exception escapes (always fmi2Fatal);
#: the slave's message logged just before it says more.
PYTHONFMU_FATAL = "Fatal py exception encountered"


def failure_text(messages: list[LogMessage]) -> list[str]:
    """The FMU's own words about a failure, one line each, pythonfmu's generic text dropped when there is more."""
    texts = [" ".join(m.text.split()) for m in messages if m.status != "ok"]
    specific = [t for t in texts if not t.startswith((PYTHONFMU_FATAL, "Python error in "))]
    return specific or texts


def variable_info(variable: ScalarVariable) -> VariableInfo:
    """The engine's view of an FMI variable (an Enumeration is set as an Integer)."""
    kind = "Integer" if variable.type == "Enumeration" else variable.type
    return VariableInfo(variable.name, variable.causality, kind, variable.unit,
                        variable.start is not None, None if variable.start is None else str(variable.start),
                        variable.description or "")


#: Where keep_unzipped() keeps this process's unzipped FMUs, and what it keeps: (file,
#: size, mtime, component) -> (folder, model description).  None: each instance unzips
#: its FMU and removes the folder when it is released.
_KEPT_IN: Path | None = None
_KEPT: dict[tuple[str, int, int, str], tuple[str, ModelDescription]] = {}


def keep_unzipped(directory: Path) -> None:
    """From now on, unzip each FMU file once per component in this process, under
    ``directory``, and keep the folder and the model description for the next runs.  For
    a process that runs the same system again and again (a sweep's run process: unzipping
    and parsing four FMUs cost about 0.1 s a run); off by default, because an FMU that
    writes into its own folder would find there what it wrote in an earlier run."""
    global _KEPT_IN
    directory.mkdir(parents=True, exist_ok=True)
    if _KEPT_IN is None:
        atexit.register(_remove_kept)
    _KEPT_IN = directory


def _remove_kept() -> None:
    if _KEPT_IN is not None:
        shutil.rmtree(_KEPT_IN, ignore_errors=True)


def _unzipped(name: str, path: Path) -> tuple[str, ModelDescription, bool]:
    """(folder, model description, whether the folder is kept) of the FMU at ``path``."""
    key = None
    if _KEPT_IN is not None:
        status = path.stat()
        key = (str(path.resolve()), status.st_size, status.st_mtime_ns, name)
        found = _KEPT.get(key)
        if found is not None and os.path.isdir(found[0]):
            return found[0], found[1], True
    description = read_model_description(str(path), validate=False)
    folder = extract(str(path), unzipdir=tempfile.mkdtemp(prefix=f"subjugator_{name}_", dir=_KEPT_IN))
    if key is not None:
        _KEPT[key] = (folder, description)
    return folder, description, key is not None


class FmuInstance:
    """An FMU of the system, named after its component; unzipped into a folder of its
    own, removed when it is released (kept for the next run after keep_unzipped())."""

    #: The engine's view of one of its variables.
    describe = staticmethod(variable_info)
    #: The prefix of its FMI functions' names, as its errors name them.
    FMI = "fmi2"

    def __init__(self, name: str, path: Path) -> None:
        self.name = name
        self.path = path
        self.directory, self.model_description, self._kept = _unzipped(name, Path(path))
        if self.model_description.coSimulation is None:
            raise CoSimulationError(name, "load", None, "refused", [f"{path} has no co-simulation interface"])
        model_variables = self._model_variables()
        self.scalars: dict[str, ScalarVariable] = {v.name: v for v in model_variables}
        self.variables: dict[str, VariableInfo] = {n: self.describe(v) for n, v in self.scalars.items()}
        outputs = [self.variables[v.name] for v in model_variables if v.causality == "output"]
        #: Real outputs first, then Integer ones (counters, flags), as the master's vector holds them.
        self.real_output_names = [v.name for v in outputs if v.type == "Real"]
        self.integer_output_names = [v.name for v in outputs if v.type == "Integer"]
        self.output_names = self.real_output_names + self.integer_output_names
        self.messages: list[LogMessage] = []
        self.slave: FMU2Slave | None = None
        self.alive = False
        self.time: float | None = None

    def _model_variables(self) -> list:
        """The variables as the engine sees them (an FMI 3.0 FMU's array elements, fmu3_instance.py)."""
        return self.model_description.modelVariables

    # ----------------------------------------------------------------- lifecycle
    def instantiate(self) -> None:
        md = self.model_description
        try:
            self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self.directory,
                                   modelIdentifier=md.coSimulation.modelIdentifier,
                                   instanceName=self.name)
        except Exception as error:   # no binary for this platform, or one that does not load
            raise CoSimulationError(self.name, "load", self.time, "refused",
                                    [" ".join(str(error).split())]) from None
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        # fmpy's calloc/free carry restype c_void_p; a bare ctypes.CDLL(None).calloc returns
        # a C int, which truncates 64-bit pointers and corrupts the heap (seen as
        # "corrupted double-linked list" aborts at exit).
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy   # formats the FMU's printf-style messages
            addLoggerProxy(ctypes.byref(self._callbacks))
        except Exception:   # the proxy is an optional native helper of fmpy
            pass
        _LIVE[self.name] = self
        self.call("fmi2Instantiate", self.slave.instantiate, callbacks=self._callbacks, loggingOn=True)
        self.alive = True
        self._bind_step_calls()

    def _bind_step_calls(self) -> None:
        """Function pointers for the per-step calls, skipping fmpy's generic _call wrapper.

        They come from the library fmpy loaded (its handle: no second dlopen)
        but carry no argtypes: every argument is passed as a ready ctypes
        object (the component as c_void_p, the port's arrays and count, t and
        h as c_double), which saves ctypes' per-argument conversion, about
        0.4 us a call.  Like fmpy's they are CDLL functions, which release
        the GIL around the call (PyDLL, keeping it, saved no measurable time
        on a full run).  The status is checked here as _call would (see _fail).
        """
        library = ctypes.CDLL(self.slave.dll._name, handle=self.slave.dll._handle)
        loaded = self.slave._functions        # fmpy's own, named after the exported symbols
        self._get_real, self._set_real, self._do_step, self._get_integer, self._set_integer = (
            library[loaded[name].__name__] for name in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep",
                                                        "fmi2GetInteger", "fmi2SetInteger"))
        for function in (self._get_real, self._set_real, self._do_step, self._get_integer, self._set_integer):
            function.restype = ctypes.c_int
        self._component = ctypes.c_void_p(self.slave.component)
        self._t, self._h = ctypes.c_double(), ctypes.c_double()
        self._no_prior_state = ctypes.c_int(1)      # fmi2True: no state will be restored before t

    def _log(self, environment, instance_name, status, category, message) -> None:
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        target = _LIVE.get((instance_name or b"").decode("utf-8", "replace"), self)
        target.messages.append(LogMessage(label, (category or b"").decode("utf-8", "replace"),
                                          (message or b"").decode("utf-8", "replace")))

    def call(self, name: str, function, *args, **kwargs):
        """Run an FMI call; a failure becomes a CoSimulationError carrying the FMU's messages."""
        seen = len(self.messages)
        try:
            return function(*args, **kwargs)
        except FMICallException as error:
            status = str(error).split("(")[-1].rstrip(").") if "(" in str(error) else "error"
            if status == "fatal":
                self.alive = False
            raise CoSimulationError(self.name, name, self.time, status,
                                    failure_text(self.messages[seen:])) from None
        except Exception as error:
            said = failure_text(self.messages[seen:]) or [" ".join(str(error).split())]
            raise CoSimulationError(self.name, name, self.time, "error", said) from None

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        self.time = start_time
        self.call("fmi2SetupExperiment", self.slave.setupExperiment, startTime=start_time, stopTime=stop_time)
        self.call("fmi2EnterInitializationMode", self.slave.enterInitializationMode)

    def exit_initialization(self) -> None:
        self.call("fmi2ExitInitializationMode", self.slave.exitInitializationMode)

    def initialize(self, start_time: float, stop_time: float) -> None:
        """Enter and leave initialisation at once: an FMU run alone, its inputs at their starts."""
        self.enter_initialization(start_time, stop_time)
        self.exit_initialization()

    def release(self) -> bool:
        """Terminate and free, unless an fmi2Fatal forbids any further call
        (pythonfmu has then already destroyed the slave: freeing would crash);
        then remove the unzipped folder (unless it is kept).  True if the instance was
        terminated and freed."""
        released = self._terminate_and_free()
        if not self._kept:
            shutil.rmtree(self.directory, ignore_errors=True)
        return released

    def _terminate_and_free(self) -> bool:
        if self.slave is None:
            return False
        released = False
        if self.alive:
            try:
                self.call(f"{self.FMI}Terminate", self.slave.terminate)
            except CoSimulationError:
                pass
        if self.alive:                     # still: fmi2Terminate may have been fatal
            try:
                self.slave.freeInstance()
                released = True
            except Exception:
                pass
        self.slave = None
        self.alive = False
        if _LIVE.get(self.name) is self:
            del _LIVE[self.name]
        return released

    # ------------------------------------------------------------------ values
    def real_port(self, names: Sequence[str], values: np.ndarray | None = None) -> RealPort:
        """A port of these Real variables, its buffer ``values`` if given (see RealPort)."""
        return RealPort([self.scalars[n].valueReference for n in names], values)

    def connect(self, latest: np.ndarray, outputs: slice, inputs: Sequence[tuple[str, int]]) -> None:
        """The output port's buffer is this FMU's slice of ``latest``, so fmi2GetReal writes
        straight into it; the connected inputs are one ``take`` from it into the input
        port's buffer, then one fmi2SetReal."""
        self._latest = latest
        mine = latest[outputs]
        reals = len(self.real_output_names)
        self._outputs = self.real_port(self.real_output_names, mine[:reals])
        self._integer_outputs = IntegerPort([self.scalars[n].valueReference for n in self.integer_output_names])
        self._integer_target = mine[reals:]
        # In value-reference order: an FMU resolves an ascending run of references as one
        # slice of its store (fmus/common/fmi_slave.py), and the order of a set is free.
        inputs = sorted(inputs, key=lambda pair: self.scalars[pair[0]].valueReference)
        real_inputs = [(n, s) for n, s in inputs if self.scalars[n].type == "Real"]
        integer_inputs = [(n, s) for n, s in inputs if self.scalars[n].type != "Real"]
        self._inputs = self.real_port([name for name, _ in real_inputs])
        self._sources = np.array([source for _, source in real_inputs], dtype=np.intp)
        self._integer_inputs = IntegerPort([self.scalars[n].valueReference for n, _ in integer_inputs])
        self._integer_sources = np.array([source for _, source in integer_inputs], dtype=np.intp)

    def read_outputs(self) -> None:
        self.read(self._outputs)
        if self._integer_outputs.size:
            self._integer_call(self._get_integer, "fmi2GetInteger", self._integer_outputs)
            self._integer_target[:] = self._integer_outputs.values

    def write_inputs(self) -> None:
        if self._inputs.size:
            # mode="wrap" only because "raise" buffers the output; the indices are all in range.
            self._latest.take(self._sources, out=self._inputs.values, mode="wrap")
            self.write(self._inputs)
        if self._integer_inputs.size:
            self._integer_inputs.values[:] = self._latest[self._integer_sources]
            self._integer_call(self._set_integer, "fmi2SetInteger", self._integer_inputs)

    def _integer_call(self, function, name: str, port: IntegerPort) -> None:
        seen = len(self.messages)
        status = function(self._component, port.references, port.count, port.buffer)
        if status > FMI2_WARNING:
            self._fail(name, status, seen)

    def read(self, port: RealPort) -> None:
        """fmi2GetReal of the port's variables into its buffer."""
        if port.size:
            seen = len(self.messages)
            status = self._get_real(self._component, port.references, port.count, port.buffer)
            if status > FMI2_WARNING:
                self._fail("fmi2GetReal", status, seen)

    def write(self, port: RealPort) -> None:
        """fmi2SetReal of the port's buffer."""
        if port.size:
            seen = len(self.messages)
            status = self._set_real(self._component, port.references, port.count, port.buffer)
            if status > FMI2_WARNING:
                self._fail("fmi2SetReal", status, seen)

    def step(self, t: float, h: float) -> None:
        """fmi2DoStep from t to t + h (no state will be restored before t)."""
        self.time = t
        self._t.value = t
        self._h.value = h
        seen = len(self.messages)
        status = self._do_step(self._component, self._t, self._h, self._no_prior_state)
        if status > FMI2_WARNING:
            self._fail("fmi2DoStep", status, seen)

    def _fail(self, call: str, status: int, seen: int) -> NoReturn:
        """What call() makes of fmpy's FMICallException, for a status code checked here."""
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        if label == "fatal":
            self.alive = False
        raise CoSimulationError(self.name, call, self.time, label, failure_text(self.messages[seen:]))

    def set_value(self, name: str, value: object) -> None:
        variable = self.scalars[name]
        setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                  "Enumeration": self.slave.setInteger, "Boolean": self.slave.setBoolean,
                  "String": self.slave.setString}[variable.type]
        if variable.type == "String":
            value = str(value)           # fmpy's setString encodes it to UTF-8 itself
        self.call(f"fmi2Set{variable.type} {name}", setter, [variable.valueReference], [value])
