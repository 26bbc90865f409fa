"""An input clock of a slave's FMI 3.0 form: the ticks at which its clocked outputs change.

A multi-rate block (a sensor sampling at its own rate) is sampled and held in FMI 2.0:
it finds in each step whether a sample falls due.  Its FMI 3.0 form says the same with a
periodic input clock (FMI 3.0, section 2.2.9): the importer ticks the clock in event mode
at shift + k * interval, and only then do the clocked outputs change.  One model class
gives both forms:

* the FMI 2.0 description carries the clock as a vendor annotation (tool
  :data:`TOOL`; FMI 2.0, section 2.2.6): its name, value reference, interval, shift and
  the outputs it clocks; fmi3_model_description.py makes it the FMI 3.0 Clock, with the
  outputs clocked and discrete and the FMU in event mode;
* the wrapper's FMI 3.0 entry points (orchestration/build/native/clocks3.cpp) call the
  ``fmi3_*`` methods here; :attr:`clocked` is whether the host uses event mode, so
  that the same slave samples at its ticks under a host that ticks it and samples and
  holds, as in FMI 2.0, under one that runs no event mode (fmpy's simulate_fmu).

The clock's interval is a parameter of the model (a sensor's period), so the clock is
``fixed`` (FMI 3.0, 2.4.7.4): the importer reads interval and shift with
fmi3GetIntervalDecimal and fmi3GetShiftDecimal in initialization mode.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence
from xml.etree.ElementTree import Element, SubElement

#: The vendor annotation's tool name in the FMI 2.0 description.
TOOL = "subjugator-fmi3-clocks"


@dataclass(frozen=True)
class InputClock:
    """A periodic input clock: ``name``, its ``description`` and the outputs it clocks."""

    name: str
    description: str
    clocked: tuple[str, ...]


class ClockedSlave:
    """The FMI 3.0 clock of a slave (mixed into a SubjugatorSlave subclass): the class
    names its :class:`InputClock` with :meth:`input_clock` and writes :meth:`tick`,
    :meth:`clock_interval` and :meth:`clock_shift`."""

    #: Whether the host ticks the clock (FMI 3.0 with event mode); else sampled and held.
    clocked = False
    #: The clock's value reference follows ``time`` (fmi3_arrays.py keeps it from the arrays').
    fmi3_reserved_references = 1
    #: Whether the clock ticks now (set in event mode, taken by the update).
    _ticking = False

    def input_clock(self) -> InputClock:
        """The clock and the outputs it clocks."""
        raise NotImplementedError

    def tick(self) -> None:
        """What the model does at a tick, in event mode (a sensor takes its sample)."""
        raise NotImplementedError

    def clock_interval(self) -> float:
        """The clock's interval (s), from the parameters as set."""
        raise NotImplementedError

    def clock_shift(self) -> float:
        """The clock's first tick after the start time (s), from the parameters as set."""
        raise NotImplementedError

    def clock_reference(self) -> int:
        """The clock's value reference: after every variable's and the FMI 3.0 form's
        independent variable ``time`` (fmi3_model_description.py)."""
        return max(v.value_reference for v in self.vars.values()) + 2

    # ------------------------------------------------------- the wrapper's calls
    def fmi3_use_event_mode(self, used: bool) -> None:
        self.clocked = bool(used)

    def _check_references(self, references: Sequence[int]) -> None:
        unknown = [r for r in references if r != self.clock_reference()]
        if unknown:
            raise ValueError(f"{self.component}: value reference {unknown[0]} is not a clock; "
                             f"the clock {self.input_clock().name} is {self.clock_reference()}")

    def fmi3_set_clocks(self, references: Sequence[int], ticking: Sequence[bool]) -> None:
        self._check_references(references)
        self._ticking = self._ticking or any(ticking)

    def fmi3_get_clocks(self, references: Sequence[int]) -> list[bool]:
        self._check_references(references)
        return [self._ticking] * len(references)

    def fmi3_update_discrete_states(self) -> bool:
        """The tick taken, if the clock ticks; False if the model refused it (logged)."""
        if not self._ticking:
            return True
        self._ticking = False
        try:
            self.tick()
        except Exception as error:   # refused, with the reason logged (fmi_slave.py _report)
            self._report(self._named(error), getattr(self, "now", None))
            return False
        return True

    def fmi3_interval_decimals(self, references: Sequence[int]) -> list[float]:
        self._check_references(references)
        return [self.clock_interval()] * len(references)

    def fmi3_shift_decimals(self, references: Sequence[int]) -> list[float]:
        self._check_references(references)
        return [self.clock_shift()] * len(references)

    # ------------------------------------------------------------ description
    def fmi3_annotations(self) -> list[Element | None]:
        return [*super().fmi3_annotations(), self.clock_annotation()]

    def clock_annotation(self) -> Element:
        """The Tool element of the FMI 2.0 description's VendorAnnotations that names the
        clock (its interval and shift as the parameters' start values give them)."""
        clock = self.input_clock()
        tool = Element("Tool", name=TOOL)
        SubElement(tool, "Clock", name=clock.name, valueReference=str(self.clock_reference()),
                   intervalDecimal=repr(float(self.clock_interval())), shiftDecimal=repr(float(self.clock_shift())),
                   clocked=" ".join(clock.clocked), description=clock.description)
        return tool
