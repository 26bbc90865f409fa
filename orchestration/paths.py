"""Where the toolkit's files are: the one place that knows the layout.

The distribution installs one import package, ``subjugator``: the folder
orchestration/ with fmus/ inside it as ``subjugator.fmus`` (setup.py maps
them; the repository keeps both as top-level folders).  So the FMU sources
are beside this package in a source tree and inside it when installed.

In a checkout (pyproject.toml and systems/ beside the package folder)
everything is in the checkout: systems/, build/fmus/, docs/, examples/.
Installed from a wheel, the sources are in site-packages (the examples too, as
package data) and what is generated from them, the FMUs and the system files,
goes into a data folder of the user's: ``$SUBJUGATOR_HOME``, else the user
cache (``~/.cache/subjugator/<version>``), laid out as a checkout is
(systems/ next to build/fmus/), so that the system files' relative FMU paths
hold in both.
"""
from __future__ import annotations

import os
from pathlib import Path

#: This package's folder: orchestration/ in a checkout, site-packages/subjugator installed.
PACKAGE_DIRECTORY = Path(__file__).resolve().parent
#: The folder that holds the package folder: the checkout, or site-packages.
PACKAGE_ROOT = PACKAGE_DIRECTORY.parent
#: True in a source checkout, False when installed from a wheel.
IN_CHECKOUT = (PACKAGE_ROOT / "pyproject.toml").is_file() and (PACKAGE_ROOT / "systems").is_dir()
#: The FMU sources' import name, ``subjugator.fmus``, in a checkout (an editable install) and installed alike.
FMU_SOURCES_PACKAGE = f"{__package__}.fmus"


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
#: The FMUs' Python sources, one sub-package per role (fmus/plant, fmus/controller, ...):
#: inside the package when installed, beside it in a source tree (a checkout, an unpacked sdist).
FMU_SOURCES_DIRECTORY = (PACKAGE_DIRECTORY / "fmus" if (PACKAGE_DIRECTORY / "fmus" / "__init__.py").is_file()
                         else PACKAGE_ROOT / "fmus")
#: The example notebook and script (examples/api_tour.ipynb, api_tour.py): the checkout's
#: examples/, or their copies that the wheel ships as package data (setup.py).
EXAMPLES_DIRECTORY = PACKAGE_ROOT / "examples" if IN_CHECKOUT else PACKAGE_DIRECTORY / "examples"
#: Where ``subjugator build`` writes the .fmu files, and where the system files expect them.
FMU_DIRECTORY = DATA_ROOT / "build" / "fmus"
#: Where ``subjugator build`` writes the FMI 3.0 forms of the same FMUs (same file names).
FMU3_DIRECTORY = DATA_ROOT / "build" / "fmus3"
#: The project's SSP system files.
SYSTEMS_DIRECTORY = DATA_ROOT / "systems"
PAPER_SYSTEM = SYSTEMS_DIRECTORY / "paper.ssd"
TRUTH_SYSTEM = SYSTEMS_DIRECTORY / "truth_feedback.ssd"
DOCS_DIRECTORY = DATA_ROOT / "docs"
#: The interface contract, written by `subjugator interfaces` (orchestration/reports/interfaces.py).
INTERFACES_DOCUMENT = DOCS_DIRECTORY / "interfaces.md"
