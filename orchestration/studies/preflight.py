"""Checks a sweep makes before it launches anything: every ``--set`` and ``--grid`` name
and value against the system's FMUs, the experiment's times, the system file.  A
misspelled variable would otherwise fail every run, one process each, with the
same reason."""
from __future__ import annotations

from pathlib import Path

from subjugator.engine.algorithms import algorithm_named
from subjugator.engine.cosimulation import CoSimulation
from subjugator.engine.manipulators import expand_every_component, typed_binding
from subjugator.errors import ReplacementError
from subjugator.project_fmus import project_fmus
from subjugator.ssp import SystemStructure

from .grid import Experiment, RunSpec


def check_runs(system: SystemStructure, specs: list[RunSpec], experiment: Experiment) -> None:
    """Raise the first ConfigurationError any run would meet before its first step,
    except a replacement's own problems (a missing or unfit FMU), which are that
    run's failure.  Loads each distinct set of FMUs once, here, without
    instantiating them, and releases them."""
    by_fmus: dict[tuple, list[RunSpec]] = {}
    for spec in specs:
        by_fmus.setdefault(spec.replacements, []).append(spec)
    for replacements, group in by_fmus.items():
        if not all(Path(path).is_file() for _, path in replacements):
            continue
        simulation = CoSimulation(system, algorithm=algorithm_named(experiment.algorithm),
                                  step_size=experiment.step, stop_time=experiment.stop_time,
                                  replacements={c: Path(p) for c, p in replacements}, library=project_fmus())
        try:
            simulation.prepare()
        except ReplacementError:
            continue
        try:
            variables = {name: unit.variables for name, unit in simulation.units.items()}
            pairs = dict.fromkeys(pair for spec in group for pair in spec.parameters)
            for name, value in pairs:
                for qualified, typed in expand_every_component(variables, {name: value}, system.connections):
                    typed_binding(variables, qualified, typed, system.connections)
        finally:
            for unit in simulation.units.values():
                unit.release()

