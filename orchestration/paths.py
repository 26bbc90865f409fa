"""Where the project's files are: the one place that knows the checkout's layout."""
from __future__ import annotations

from pathlib import Path

#: The checkout (the folder holding pyproject.toml).
REPO = Path(__file__).resolve().parent.parent
#: The FMUs' Python sources, one sub-package per role (fmus/plant, fmus/controller, ...).
FMU_SOURCES_DIRECTORY = REPO / "fmus"
#: Where ``subjugator build`` writes the .fmu files, and where the system files expect them.
FMU_DIRECTORY = REPO / "build" / "fmus"
#: The project's SSP system files.
SYSTEMS_DIRECTORY = REPO / "systems"
PAPER_SYSTEM = SYSTEMS_DIRECTORY / "paper.ssd"
TRUTH_SYSTEM = SYSTEMS_DIRECTORY / "truth_feedback.ssd"
DOCS_DIRECTORY = REPO / "docs"
