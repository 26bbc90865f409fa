"""Master algorithms: how the units advance within one communication step (the
split of OSP libcosim, whose fixed-step algorithm is Jacobi's order).

An algorithm is bound to the units once per run (``bind``) and returns the step
function the loop calls; the loop itself (.execution) is the same for all.  The
command line chooses one by name (``ALGORITHMS``); ``DEFAULT_ALGORITHM`` is the one
every run uses unless told otherwise.
"""
from __future__ import annotations

from typing import Callable, Protocol, Sequence

from subjugator.errors import ExperimentError

from .units import Unit

#: One communication step from t to t + h.
StepFunction = Callable[[float, float], None]


class Algorithm(Protocol):
    """How the units step within a communication step, in the loop's order."""

    @property
    def name(self) -> str:
        """The name the command line and metrics.json use."""

    def bind(self, units: Sequence[Unit]) -> StepFunction:
        """The step function over ``units`` (in stepping order), bound once per run."""


class GaussSeidel:
    """Each unit's inputs set from the newest outputs, so it sees this step's outputs
    of the units before it in the order."""

    name = "gauss-seidel"

    def bind(self, units: Sequence[Unit]) -> StepFunction:
        calls = [(u.write_inputs, u.step, u.read_outputs) for u in units]

        def step(t: float, h: float) -> None:
            for write, advance, read in calls:
                write()
                advance(t, h)
                read()
        return step


class Jacobi:
    """Every input set from the previous communication point's outputs, before any
    unit steps (libcosim's fixed-step algorithm)."""

    name = "jacobi"

    def bind(self, units: Sequence[Unit]) -> StepFunction:
        writes = [u.write_inputs for u in units]
        steps = [u.step for u in units]
        reads = [u.read_outputs for u in units]

        def step(t: float, h: float) -> None:
            for write in writes:
                write()
            for advance in steps:
                advance(t, h)
            for read in reads:
                read()
        return step


#: The algorithms by name (``--algorithm``).
ALGORITHMS: dict[str, Algorithm] = {a.name: a for a in (GaussSeidel(), Jacobi())}
#: The algorithm of every run that names none: the paper's sequential master.
DEFAULT_ALGORITHM: Algorithm = ALGORITHMS[GaussSeidel.name]


def algorithm_named(choice: str | Algorithm | None) -> Algorithm:
    """``choice`` as an Algorithm: a name of ALGORITHMS, an Algorithm as it is, or None
    for the default; an unknown name is an ExperimentError."""
    if choice is None:
        return DEFAULT_ALGORITHM
    if isinstance(choice, str):
        if choice not in ALGORITHMS:
            raise ExperimentError(f"algorithm {choice!r} is not one of {', '.join(ALGORITHMS)}")
        return ALGORITHMS[choice]
    return choice
