"""One FMI 3.0 co-simulation FMU under fmpy's FMU3Slave, as a unit of the stepping loop:
fixed-step fmi3DoStep, event mode, early return, and periodic input clocks that the
master ticks (fmpy's simulate_fmu ticks none).

What it shares with an FMI 2.0 FMU (unzipping, the messages, errors, release) is
FmuInstance's.  What differs (FMI 3.0, sections 4.2 and 5.1-5.2 of the standard):

* the types: Float64 and Float32 are the master's Reals, the eight integer types and
  Enumeration its Integers (exact below 2**53); an array that names its elements is
  one scalar per element, by those names (fmi3_elements.py); another is not connected;
* event mode (``hasEventMode``): when used, the FMU leaves initialization in event mode,
  and after a step that met an event (``eventHandlingNeeded``) or at a clock's tick the
  master enters event mode, sets the ticking clocks, updates the discrete states until
  none is left to update, reads the clocked outputs and goes back to step mode;
* early return (``mightReturnEarlyFromDoStep``, ``canReturnEarlyAfterIntermediateUpdate``):
  an FMU allowed it returns at its event, before the communication point; it then
  continues from there (after event mode, if used) until it reaches the point, its
  inputs held, so that the other units see one communication step as before;
* periodic input clocks (``intervalVariability`` constant or fixed): they tick at
  t_start + shift + k * interval (FMI 3.0, section 2.2.9, "Periodic Clock": the first
  activation t_0 = t_start + T_shift, then t_i = t_(i-1) + T_interval), which must be
  communication points.  A fixed clock's interval
  and shift may follow the parameters: they are read with fmi3GetIntervalDecimal and
  fmi3GetShiftDecimal in initialization mode, once the parameters are set;
* clocked outputs are got at their clock's ticks and held, and once in the event mode
  that follows initialization, where they have their initial values.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence
from xml.etree import ElementTree as ET

import numpy as np
from fmpy.fmi3 import FMU3Slave, fmi3Float64, fmi3IntervalQualifier, fmi3ValueReference
from fmpy.model_description import ModelVariable

from subjugator.errors import CoSimulationError, ExperimentError

from .fmi3_elements import FLOAT_TYPES, INTEGER_TYPES, ArrayElement, transfers, with_elements
from .fmu_instance import STATUS_LABELS, FmuInstance
from .units import LogMessage, VariableInfo

#: Clocks whose ticks the master knows in advance: every interval - shift is fixed before the run.
PERIODIC = ("constant", "fixed")
#: How close two times are to be one (relative to the time, as the Reference-FMUs' isClose).
TIME_TOLERANCE = 1e-9


def variable_info3(variable: ModelVariable | ArrayElement) -> VariableInfo:
    """The engine's view of an FMI 3.0 variable: its type as the master moves it (an
    array's kind ends in " array", so that no check takes it for a scalar)."""
    kind = "Real" if variable.type in FLOAT_TYPES else "Integer" if variable.type in INTEGER_TYPES else variable.type
    if variable.dimensions:
        kind += " array"
    return VariableInfo(variable.name, variable.causality, kind, variable.unit, variable.start is not None,
                        None if variable.start is None else str(variable.start), variable.description or "")


def clock_timing(description: Path) -> dict[str, tuple[float | None, float]]:
    """Each Clock's (intervalDecimal, shiftDecimal) by name, from modelDescription.xml."""
    timing = {}
    for element in ET.parse(description).getroot().iter("Clock"):
        interval = element.get("intervalDecimal")
        timing[element.get("name")] = (None if interval is None else float(interval),
                                       float(element.get("shiftDecimal", "0")))
    return timing


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=TIME_TOLERANCE, abs_tol=TIME_TOLERANCE)


@dataclass(frozen=True)
class Fmi3Options:
    """How the master runs its FMI 3.0 FMUs; None: as each FMU's description asks
    (event mode if it has one, early return if it might return early)."""

    event_mode: bool | None = None
    early_return: bool | None = None


DEFAULT_FMI3 = Fmi3Options()


@dataclass(frozen=True)
class PeriodicClock:
    """An input clock that ticks at start + shift + k * interval (s), k = 0, 1, ...: the
    shift is the delay of the first tick after the start time (FMI 3.0, section 2.2.9,
    "Periodic Clock")."""

    name: str
    reference: int
    interval: float
    shift: float
    #: Whether interval and shift are read from the FMU in initialization mode.
    fixed: bool = False
    #: The start time of the run (s), which the shift counts from.
    start: float = 0.0

    def tick(self, k: int) -> float:
        """The instant of tick k (the first is k = 0)."""
        return self.start + self.shift + k * self.interval

    def ticks_at(self, t: float) -> bool:
        k = round((t - self.start - self.shift) / self.interval)
        return k >= 0 and close(t, self.tick(k))

    def next_tick_after(self, t: float) -> float:
        k = max(0, math.floor((t - self.start - self.shift) / self.interval + TIME_TOLERANCE) + 1)
        return self.tick(k)


class Fmu3Instance(FmuInstance):
    """An FMI 3.0 co-simulation FMU of the system (see the module docstring)."""

    describe = staticmethod(variable_info3)
    FMI = "fmi3"

    def __init__(self, name: str, path: Path, options: Fmi3Options = DEFAULT_FMI3) -> None:
        super().__init__(name, path)
        cs = self.model_description.coSimulation
        self.event_mode = cs.hasEventMode if options.event_mode is None else options.event_mode
        asks = cs.mightReturnEarlyFromDoStep or cs.canReturnEarlyAfterIntermediateUpdate
        self.early_return = asks if options.early_return is None else options.early_return
        self.clocks = self._periodic_clocks()
        if self.clocks and not self.event_mode:
            raise CoSimulationError(name, "load", None, "refused",
                                    [f"input clock {self.clocks[0].name} ticks only in event mode, "
                                     f"which {'the FMU has not' if not cs.hasEventMode else 'is switched off'}"])
        #: What the run did: event mode entered, early returns, clock ticks.
        self.events = self.early_returns = self.ticks = 0
        self._clocked_outputs = [self.scalars[n] for n in self.output_names if self.scalars[n].clocks]
        #: The clocked outputs' values got at their latest tick, by name.
        self._held: dict[str, float] = {}

    def _model_variables(self) -> list[ModelVariable | ArrayElement]:
        """The variables, each array that names its elements as those elements."""
        return with_elements(self.model_description.modelVariables, Path(self.directory) / "modelDescription.xml")

    def _periodic_clocks(self) -> list[PeriodicClock]:
        """The input clocks, each periodic; their interval and shift are read from the
        description itself (fmpy 0.3.32 leaves intervalDecimal and shiftDecimal unread)."""
        timing = clock_timing(Path(self.directory) / "modelDescription.xml")
        clocks = []
        for v in self.model_description.modelVariables:
            if v.type != "Clock" or v.causality != "input":
                continue
            interval, shift = timing.get(v.name, (None, 0.0))
            if v.intervalVariability not in PERIODIC or not interval:
                raise CoSimulationError(self.name, "load", None, "refused",
                                        [f"input clock {v.name} is {v.intervalVariability or 'without interval'}"
                                         f"{'' if interval else ' with no intervalDecimal'}: the master ticks "
                                         f"periodic clocks (constant or fixed intervalDecimal) only"])
            clocks.append(PeriodicClock(v.name, v.valueReference, interval, shift, v.intervalVariability == "fixed"))
        return clocks

    def _read_fixed_clocks(self) -> None:
        """The fixed clocks' intervals and shifts as the FMU computes them from the
        parameters set (in initialization mode)."""
        fixed = [c for c in self.clocks if c.fixed]
        if not fixed:
            return
        n = len(fixed)
        references = (fmi3ValueReference * n)(*[c.reference for c in fixed])
        intervals, shifts = (fmi3Float64 * n)(), (fmi3Float64 * n)()
        qualifiers = (fmi3IntervalQualifier * n)()
        self.call("fmi3GetIntervalDecimal", self.slave.fmi3GetIntervalDecimal, self.slave.component,
                  references, n, intervals, qualifiers)
        self.call("fmi3GetShiftDecimal", self.slave.fmi3GetShiftDecimal, self.slave.component, references, n, shifts)
        read = {c.name: (intervals[i], shifts[i]) for i, c in enumerate(fixed)}
        for clock in fixed:
            interval, shift = read[clock.name]
            if not (math.isfinite(interval) and interval > 0.0 and math.isfinite(shift) and shift >= 0.0):
                raise CoSimulationError(self.name, "fmi3GetIntervalDecimal", self.time, "refused",
                                        [f"input clock {clock.name}: interval {interval!r} s and shift {shift!r} s; "
                                         f"the master ticks a clock of positive interval and shift at least 0"])
        self.clocks = [dataclasses.replace(c, interval=read[c.name][0], shift=read[c.name][1]) if c.fixed else c
                       for c in self.clocks]

    # ----------------------------------------------------------------- lifecycle
    def instantiate(self) -> None:
        md = self.model_description
        try:
            self.slave = FMU3Slave(guid=md.guid, unzipDirectory=self.directory,
                                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self.name)
        except Exception as error:   # no binary for this platform, or one that does not load
            raise CoSimulationError(self.name, "load", self.time, "refused", [" ".join(str(error).split())]) from None
        self.call("fmi3InstantiateCoSimulation", self.slave.instantiate, loggingOn=True,
                  eventModeUsed=self.event_mode, earlyReturnAllowed=self.early_return, logMessage=self._log3)
        self.alive = True

    def _log3(self, environment, status, category, message) -> None:
        """FMI 3.0's logger has no instance name: each instance has a callback of its own."""
        label = STATUS_LABELS[status] if 0 <= status < len(STATUS_LABELS) else str(status)
        self.messages.append(LogMessage(label, (category or b"").decode("utf-8", "replace"),
                                        (message or b"").decode("utf-8", "replace")))

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        self.time = start_time
        self.clocks = [dataclasses.replace(c, start=start_time) for c in self.clocks]
        self.call("fmi3EnterInitializationMode", self.slave.enterInitializationMode,
                  startTime=start_time, stopTime=stop_time)

    def exit_initialization(self) -> None:
        """Leave initialisation (the master has set the connected inputs inside it); with
        event mode the FMU is in event mode now (FMI 3.0, 4.2.3), where the clocks that
        tick at the start time tick."""
        self._read_fixed_clocks()
        self.call("fmi3ExitInitializationMode", self.slave.exitInitializationMode)
        if self.event_mode:
            self._handle_event(self.time, [c for c in self.clocks if c.ticks_at(self.time)], initial=True)

    def initialize(self, start_time: float, stop_time: float) -> None:
        """Enter and leave initialisation at once: an FMU run alone, its inputs at their starts."""
        self.enter_initialization(start_time, stop_time)
        self.exit_initialization()

    # ------------------------------------------------------------------ values
    def connect(self, latest: np.ndarray, outputs: slice, inputs: Sequence[tuple[str, int]]) -> None:
        self._latest = latest
        placed = [(self.scalars[n], outputs.start + i) for i, n in enumerate(self.output_names)]
        self._unclocked = transfers([(v, p) for v, p in placed if not v.clocks])
        #: A clocked output is got in event mode at its clock's tick (_handle_event) and held.
        self._clocked_positions = {v.name: p for v, p in placed if v.clocks}
        self._inputs = transfers([(self.scalars[n], source) for n, source in inputs])

    def read_outputs(self) -> None:
        for transfer in self._unclocked:
            self._get(transfer)
            self._latest[transfer.positions] = transfer.values[transfer.slots]
        for name, position in self._clocked_positions.items():
            self._latest[position] = self._held.get(name, 0.0)

    def write_inputs(self) -> None:
        for transfer in self._inputs:
            transfer.values[transfer.slots] = self._latest[transfer.positions]
            name = f"fmi3Set{transfer.function}"
            self.call(name, getattr(self.slave, name), self.slave.component, transfer.references,
                      transfer.size, transfer.buffer, transfer.count)

    def _get(self, transfer: TypedTransfer) -> None:
        name = f"fmi3Get{transfer.function}"
        self.call(name, getattr(self.slave, name), self.slave.component, transfer.references,
                  transfer.size, transfer.buffer, transfer.count)

    def set_value(self, name: str, value: object) -> None:
        variable = self.scalars[name]
        kind = "Int64" if variable.type == "Enumeration" else variable.type
        setter = getattr(self.slave, f"set{kind}", None)
        if setter is None or variable.dimensions or isinstance(variable, ArrayElement):
            raise CoSimulationError(self.name, f"fmi3Set{kind} {name}", self.time, "refused",
                                    [f"{name} is a {kind}{' array' if variable.dimensions else ''}, "
                                     f"which the master does not set"])
        self.call(f"fmi3Set{kind} {name}", setter, [variable.valueReference], [value])

    # -------------------------------------------------------------------- step
    def step(self, t: float, h: float) -> None:
        """From t to t + h: fmi3DoStep, continued after each early return, with event mode
        after each event and at each clock tick at t + h."""
        self.time = t
        end = t + h
        for clock in self.clocks:
            tick = clock.next_tick_after(t)
            if tick < end and not close(tick, end):
                raise ExperimentError(f"component {self.name!r}: input clock {clock.name} ticks at {tick:.9g} s, "
                                      f"inside the communication step from {t:.9g} s to {end:.9g} s: its interval "
                                      f"{clock.interval:g} s and shift {clock.shift:g} s from the start time "
                                      f"{clock.start:g} s must fall on communication points")
        now = t
        while True:
            event, terminate, early, last = self.call("fmi3DoStep", self.slave.doStep, now, end - now)
            if terminate:
                raise CoSimulationError(self.name, "fmi3DoStep", now, "terminate",
                                        [f"the FMU asked to end the simulation at t = {last:.9g} s"])
            finished = not early or close(last, end)
            self.early_returns += not finished
            reached = end if finished else last
            ticking = [c for c in self.clocks if c.ticks_at(end)] if finished else []
            if self.event_mode and (event or ticking):
                self.call("fmi3EnterEventMode", self.slave.enterEventMode)
                self._handle_event(reached, ticking)
            if finished:
                return
            self.time = now = reached

    def _handle_event(self, t: float, ticking: Sequence[PeriodicClock], initial: bool = False) -> None:
        """In event mode at t: tick the clocks, update the discrete states to a fixed point,
        keep the clocked outputs of the clocks that ticked (every one after
        initialization, ``initial``), enter step mode."""
        self.events += 1
        if ticking:
            self.ticks += len(ticking)
            self.call("fmi3SetClock", self.slave.setClock, [c.reference for c in ticking], [True] * len(ticking))
        while True:
            needed, terminate, *_ = self.call("fmi3UpdateDiscreteStates", self.slave.updateDiscreteStates)
            if terminate:
                raise CoSimulationError(self.name, "fmi3UpdateDiscreteStates", t, "terminate",
                                        [f"the FMU asked to end the simulation at t = {t:.9g} s"])
            if not needed:
                break
        ticked = {c.reference for c in ticking}
        for variable in self._clocked_outputs:
            if initial or ticked & {clock.valueReference for clock in variable.clocks}:
                kind = "Int64" if variable.type == "Enumeration" else variable.type
                self._held[variable.name] = float(self.call(f"fmi3Get{kind} {variable.name}",
                                                            getattr(self.slave, f"get{kind}"),
                                                            [variable.valueReference])[0])
        self.call("fmi3EnterStepMode", self.slave.enterStepMode)
