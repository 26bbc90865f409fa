"""The project's FMUs as the engine takes them (an engine FmuLibrary): the folder the
catalogue's FMUs are built into, their file names, and each role's signature.  The
engine knows no catalogue; whoever composes a run (orchestration.api, the command
line, the studies) passes this in."""
from __future__ import annotations

from pathlib import Path

from orchestration.catalog import FMU_SOURCES, role_signatures
from orchestration.engine.cosimulation import FmuLibrary
from orchestration.paths import FMU_DIRECTORY


def project_fmus(directory: Path = FMU_DIRECTORY) -> FmuLibrary:
    """The catalogue's FMUs built in ``directory``, and the roles of Figure 3."""
    return FmuLibrary(directory, frozenset(s.file_name for s in FMU_SOURCES), role_signatures)
