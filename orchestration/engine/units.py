"""The protocol the stepping loop drives: what an FMU instance under fmpy and a model
class stepped in this interpreter both implement.

A unit is one component of a system.  The loop owns one float64 vector of
every unit's latest Real and Integer outputs (counters and flags, exact below 2**53); :meth:`Unit.connect` tells a unit which
slice of it is its own and where each of its connected inputs comes from,
so that a communication step is, per unit, ``write_inputs`` (gather from the
vector), ``step`` and ``read_outputs`` (into its slice), each unit free to do
those copies its own fastest way.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np


@dataclass(frozen=True)
class VariableInfo:
    """What the engine needs to know of a variable: enough to check a binding."""

    name: str
    causality: str                 # parameter, input, output, local, ...
    type: str                      # Real, Integer, Boolean, String (Enumeration as Integer)
    unit: str | None = None
    has_start: bool = False
    start: str | None = None       # the declared start value, as the model description writes it
    description: str = ""          # what the variable means, in the model's own words


@dataclass(frozen=True)
class LogMessage:
    status: str
    category: str
    text: str


class Unit(Protocol):
    """One component of a running system."""

    name: str
    #: Every variable by name.
    variables: dict[str, VariableInfo]
    #: Its Real outputs, then its Integer outputs (as exact float64 values), in the order its
    #: slice of the latest-output vector holds them.
    output_names: list[str]
    #: What it logged, in order.
    messages: list[LogMessage]

    def instantiate(self) -> None:
        """Create the instance; parameters may be set from now until initialize."""

    def set_value(self, name: str, value: object) -> None:
        """Set a parameter or input by name (a value of the variable's type)."""

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        """Set up the experiment and enter initialisation: parameters and inputs settable,
        outputs readable (their initial values)."""

    def exit_initialization(self) -> None:
        """Leave initialisation, with the parameters and inputs as set: ready to step."""

    def connect(self, latest: np.ndarray, outputs: slice, inputs: Sequence[tuple[str, int]]) -> None:
        """Its slice of ``latest`` and, per connected input, the position of its source."""

    def read_outputs(self) -> None:
        """Copy its outputs into its slice of the latest-output vector."""

    def write_inputs(self) -> None:
        """Set its connected inputs from the latest-output vector."""

    def step(self, t: float, h: float) -> None:
        """Advance from t to t + h; a failure raises CoSimulationError."""

    def release(self) -> bool:
        """Terminate and free; True if it was (a fatal error may forbid it)."""
