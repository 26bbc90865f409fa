"""Shared by every test: the level markers, applied by folder, and the fixtures most
levels need.

Levels (folders), from fast to slow:

* ``unit``: the models, laws and filters as Python objects; no FMU;
* ``fmu``: one built FMU at a time (its description, variables, state, kernels);
* ``system``: systems of FMUs under the master, in fresh processes;
* ``external``: other hosts and tools (fmpy's command line, C hosts, libcosim).

``pytest -m "unit or fmu"`` is the quick subset; ``make test`` runs everything.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from subjugator.paths import FMU3_DIRECTORY, FMU_DIRECTORY, PAPER_SYSTEM, REPO

LEVELS = ("unit", "fmu", "system", "external")
TESTS = Path(__file__).resolve().parent


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--exhaustive-exit", action="store_true", default=False,
                     help="tests/external/test_clean_exit.py: every host's full matrix of runs on "
                          "every FMU, not on the most exposed one alone (about 6 minutes more)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        level = Path(item.fspath).resolve().relative_to(TESTS).parts[0]
        if level in LEVELS:
            item.add_marker(getattr(pytest.mark, level))


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def fmu_directory() -> Path:
    """The built FMUs (``make build``); a test that needs one fails clearly without them."""
    if not any(FMU_DIRECTORY.glob("*.fmu")):
        pytest.fail(f"no FMUs in {FMU_DIRECTORY}: run `make build` first")
    return FMU_DIRECTORY


@pytest.fixture(scope="session")
def fmu3_directory() -> Path:
    """The FMI 3.0 forms of the built FMUs (``make build``), same file names."""
    if not any(FMU3_DIRECTORY.glob("*.fmu")):
        pytest.fail(f"no FMI 3.0 FMUs in {FMU3_DIRECTORY}: run `make build` first")
    return FMU3_DIRECTORY


@pytest.fixture(scope="session")
def paper_system() -> Path:
    return PAPER_SYSTEM


@pytest.fixture(scope="session")
def reference_fmus() -> dict[int, Path]:
    """The Modelica Reference-FMUs' folders by FMI version (2, 3), built with CMake on first
    use and cached under build/reference_fmus/ (tests/reference_fmu_build.py)."""
    from reference_fmu_build import build_reference_fmus
    return {version: build_reference_fmus(version) for version in (2, 3)}
