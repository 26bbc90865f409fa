"""The co-simulation engine: one fixed-step loop over units (FMI 2.0 and 3.0 FMUs under
fmpy, or the same models in this interpreter), with algorithms, observers and manipulators.

It takes typed values and raises the errors of :mod:`subjugator.errors`;
it knows no command line.  Each name below loads its module on first use (PEP 562), so
that importing one small module of the engine (``engine.result``, say, in the figure
process) does not load fmpy and every unit; the in-process units (.inprocess) import
pythonfmu and the model classes, so a run of FMUs starts without them.
"""
from __future__ import annotations

from importlib import import_module

#: Where each public name of the engine is defined.
_MODULES = {
    "algorithms": ("ALGORITHMS", "DEFAULT_ALGORITHM", "Algorithm", "GaussSeidel", "Jacobi", "algorithm_named"),
    "cosimulation": ("NO_LIBRARY", "CoSimulation", "FmuLibrary"),
    "execution": ("Execution", "ExecutionReport", "Manipulator", "Observer"),
    "fmu3_instance": ("Fmi3Options", "Fmu3Instance"),
    "fmu_instance": ("FmuInstance",),
    "inprocess": ("InProcessSimulation", "ModelUnit"),
    "manipulators": ("Binding", "ParameterOverrides", "ScheduledValues"),
    "observers": ("DivergenceCheck", "Progress", "Recorder", "Stopwatch"),
    "pacing": ("WallClockPacer",),
    "result": ("RunResult",),
    "simulation": ("Simulation",),
    "units": ("LogMessage", "Unit", "VariableInfo"),
}
_HOME = {name: module for module, names in _MODULES.items() for name in names}

__all__ = sorted(_HOME)


def __getattr__(name: str):
    """The public name ``name``, imported from its module when first asked for."""
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{_HOME[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
