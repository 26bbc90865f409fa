"""The project's FMUs as the engine takes them: for CoSimulation an FmuLibrary (the
folder the catalogue's FMUs are built into, their file names, each role's signature),
for InProcessSimulation the slave class of each model identifier.  The engine knows
no catalogue; whoever composes a run (subjugator.api, the command line, the
studies, the benchmarks) passes these in."""
from __future__ import annotations

from pathlib import Path

from subjugator.catalog import FMU_SOURCES, model_class, role_signatures
from subjugator.engine.cosimulation import FmuLibrary
from subjugator.paths import FMU_DIRECTORY


def project_fmus(directory: Path = FMU_DIRECTORY) -> FmuLibrary:
    """The catalogue's FMUs built in ``directory``, and the roles of Figure 3."""
    return FmuLibrary(directory, frozenset(s.file_name for s in FMU_SOURCES), role_signatures)


def project_model_class(model_identifier: str) -> type:
    """The slave class of one of the catalogue's FMUs, for InProcessSimulation."""
    return model_class(model_identifier)
