"""One FMU instance under the master: loading, logging, typed access, errors.

Built on fmpy's FMU2Slave.  Two things are added: every instance logs
through a callback that keeps the FMU's messages (a pythonfmu FMU reports
the reason for a failure only there), and the per-step transfers use
preallocated ctypes arrays, so a step costs one fmi2GetReal and one
fmi2SetReal per component rather than a list conversion per variable.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real, fmi2ValueReference)
from fmpy.model_description import ModelDescription, ScalarVariable

STATUS_LABELS = ("ok", "warning", "discard", "error", "fatal", "pending")


class CoSimulationError(RuntimeError):
    """A failed FMI call: names the component, the call, the time and the FMU's own words."""

    def __init__(self, component: str, call: str, time: float | None, status: str,
                 messages: list[str]) -> None:
        self.component, self.call, self.time, self.status = component, call, time, status
        self.fmu_messages = messages
        when = "" if time is None else f" at t = {time:.6g} s"
        said = "; ".join(messages) if messages else "the FMU logged no message"
        super().__init__(f"{component}: {call}{when} returned {status}: {said}")


@dataclass(frozen=True)
class LogMessage:
    status: str
    category: str
    text: str


class RealPort:
    """A fixed list of Real value references with its preallocated buffers."""

    def __init__(self, value_references: list[int]) -> None:
        self.size = len(value_references)
        self.references = (fmi2ValueReference * self.size)(*value_references)
        self.buffer = (fmi2Real * self.size)()
        self.values = np.ctypeslib.as_array(self.buffer) if self.size else np.zeros(0)


class FmuInstance:
    """An FMU of the system, named after its component."""

    def __init__(self, name: str, path: Path, unzip_root: Path) -> None:
        self.name = name
        self.path = path
        self.model_description: ModelDescription = read_model_description(str(path), validate=False)
        if self.model_description.coSimulation is None:
            raise CoSimulationError(name, "load", None, "refused", [f"{path} has no co-simulation interface"])
        self.variables: dict[str, ScalarVariable] = {v.name: v for v in self.model_description.modelVariables}
        self.directory = extract(str(path), unzipdir=str(unzip_root / name))
        self.messages: list[LogMessage] = []
        self.slave: FMU2Slave | None = None
        self.alive = False
        self.time: float | None = None

    # ----------------------------------------------------------------- lifecycle
    def instantiate(self) -> None:
        md = self.model_description
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self.directory,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=self.name)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(ctypes.CDLL(None).calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(ctypes.CDLL(None).free)
        try:
            from fmpy.logging import addLoggerProxy   # formats the FMU's printf-style messages
            addLoggerProxy(ctypes.byref(self._callbacks))
        except Exception:   # the proxy is an optional native helper of fmpy
            pass
        self.call("fmi2Instantiate", self.slave.instantiate, callbacks=self._callbacks, loggingOn=True)
        self.alive = True

    def _log(self, environment, instance_name, status, category, message) -> None:
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        self.messages.append(LogMessage(label, (category or b"").decode("utf-8", "replace"),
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
                                    [m.text for m in self.messages[seen:] if m.status != "ok"]) from None
        except Exception as error:
            raise CoSimulationError(self.name, name, self.time, "error", [str(error)]) from None

    def terminate_and_free(self) -> None:
        """Terminate and free, unless an fmi2Fatal forbids any further call."""
        if self.slave is None:
            return
        if self.alive:
            try:
                self.slave.terminate()
            except Exception:
                pass
            try:
                self.slave.freeInstance()
            except Exception:
                pass
        self.slave = None
        self.alive = False

    # ------------------------------------------------------------------ values
    def variable(self, name: str) -> ScalarVariable:
        return self.variables[name]

    def real_port(self, names: list[str]) -> RealPort:
        return RealPort([self.variables[n].valueReference for n in names])

    def read(self, port: RealPort) -> None:
        if port.size:
            self.slave.fmi2GetReal(self.slave.component, port.references, port.size, port.buffer)

    def write(self, port: RealPort) -> None:
        if port.size:
            self.slave.fmi2SetReal(self.slave.component, port.references, port.size, port.buffer)

    def set_value(self, name: str, value: object) -> None:
        variable = self.variables[name]
        setter = {"Real": self.slave.setReal, "Integer": self.slave.setInteger,
                  "Enumeration": self.slave.setInteger, "Boolean": self.slave.setBoolean,
                  "String": self.slave.setString}[variable.type]
        if variable.type == "String":
            value = str(value).encode("utf-8")
        self.call(f"fmi2Set{variable.type} {name}", setter, [variable.valueReference], [value])

    @property
    def outputs(self) -> list[ScalarVariable]:
        return [v for v in self.model_description.modelVariables if v.causality == "output"]
