"""The co-simulation engine: one fixed-step loop over units (FMI 2.0 and 3.0 FMUs under
fmpy, or the same models in this interpreter), with algorithms, observers and manipulators.

It takes typed values and raises the errors of :mod:`subjugator.errors`;
it knows no command line.  The in-process units (.inprocess) import pythonfmu and
the model classes, so they load on first use: a run of FMUs starts without them.
"""
from .algorithms import ALGORITHMS, DEFAULT_ALGORITHM, Algorithm, GaussSeidel, Jacobi, algorithm_named
from .cosimulation import NO_LIBRARY, CoSimulation, FmuLibrary
from .execution import Execution, ExecutionReport, Manipulator, Observer
from .fmu3_instance import Fmi3Options, Fmu3Instance
from .fmu_instance import FmuInstance
from .manipulators import Binding, ParameterOverrides, ScheduledValues
from .observers import DivergenceCheck, Progress, Recorder, Stopwatch
from .pacing import WallClockPacer
from .result import RunResult
from .simulation import Simulation
from .units import LogMessage, Unit, VariableInfo

__all__ = ["ALGORITHMS", "Algorithm", "Binding", "CoSimulation", "DEFAULT_ALGORITHM", "DivergenceCheck",
           "Execution", "ExecutionReport", "Fmi3Options", "Fmu3Instance", "FmuInstance", "FmuLibrary",
           "GaussSeidel", "InProcessSimulation",
           "Jacobi", "LogMessage", "Manipulator", "ModelUnit", "NO_LIBRARY", "Observer",
           "ParameterOverrides", "Progress", "Recorder", "RunResult", "ScheduledValues", "Simulation",
           "Stopwatch", "Unit", "VariableInfo", "WallClockPacer", "algorithm_named"]


def __getattr__(name: str):
    """InProcessSimulation and ModelUnit, imported when first asked for."""
    if name in ("InProcessSimulation", "ModelUnit"):
        from . import inprocess
        return getattr(inprocess, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
