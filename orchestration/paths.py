"""Where the toolkit's files are: the one place that knows the layout.

In a checkout (pyproject.toml beside the packages) everything is in the
checkout: systems/, build/fmus/, docs/.  Installed from a wheel, the sources
(fmus/, orchestration/) are in site-packages and what is generated from them,
the FMUs and the system files, goes into a data folder of the user's:
``$SUBJUGATOR_HOME``, else the user cache (``~/.cache/subjugator/<version>``),
laid out as a checkout is (systems/ next to build/fmus/), so that the system
files' relative FMU paths hold in both.
"""
from __future__ import annotations

import os
from pathlib import Path

#: The folder that holds the packages orchestration/ and fmus/.
PACKAGE_ROOT = Path(__file__).resolve().parent.parent
#: True in a source checkout, False when installed from a wheel.
IN_CHECKOUT = (PACKAGE_ROOT / "pyproject.toml").is_file() and (PACKAGE_ROOT / "systems").is_dir()


def _data_root() -> Path:
    if IN_CHECKOUT:
        return PACKAGE_ROOT
    if os.environ.get("SUBJUGATOR_HOME"):
        return Path(os.environ["SUBJUGATOR_HOME"]).expanduser().resolve()
    from importlib.metadata import PackageNotFoundError, version
    try:
        release = version("subjugator-fmi")
    except PackageNotFoundError:
        release = "unversioned"
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "subjugator" / release


#: The checkout, or the folder holding the installed packages; the working folder of fresh processes.
REPO = PACKAGE_ROOT
#: Where generated files live: the checkout, or the user's data folder (see the module docstring).
DATA_ROOT = _data_root()
#: The FMUs' Python sources, one sub-package per role (fmus/plant, fmus/controller, ...).
FMU_SOURCES_DIRECTORY = PACKAGE_ROOT / "fmus"
#: Where ``subjugator build`` writes the .fmu files, and where the system files expect them.
FMU_DIRECTORY = DATA_ROOT / "build" / "fmus"
#: The project's SSP system files.
SYSTEMS_DIRECTORY = DATA_ROOT / "systems"
PAPER_SYSTEM = SYSTEMS_DIRECTORY / "paper.ssd"
TRUTH_SYSTEM = SYSTEMS_DIRECTORY / "truth_feedback.ssd"
DOCS_DIRECTORY = DATA_ROOT / "docs"
#: The interface contract, written by `subjugator interfaces` (orchestration/reports/interfaces.py).
INTERFACES_DOCUMENT = DOCS_DIRECTORY / "interfaces.md"
