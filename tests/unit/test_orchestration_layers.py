"""orchestration/ in layers, read from the imports (ast, every import statement, those
inside functions too, followed transitively through the checkout's modules):

* orchestration/ssp is plain SSP 1.0 (data model, read, write, package, variants):
  it knows no FMU class (fmus/), no catalogue and no project system;
* orchestration/engine runs units and FMU files: it knows no catalogue, no project
  system, no checkout layout (subjugator.paths) and no model class; whoever
  composes a run passes those in (the in-process units are given their model
  classes too)."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from subjugator.paths import FMU_SOURCES_DIRECTORY, FMU_SOURCES_PACKAGE, PACKAGE_DIRECTORY

FIRST_PARTY = ("subjugator",)
SSP_MAY_NOT_REACH = (FMU_SOURCES_PACKAGE, "subjugator.catalog", "subjugator.systems")
ENGINE_MAY_NOT_REACH = (FMU_SOURCES_PACKAGE, "subjugator.catalog", "subjugator.systems", "subjugator.paths",
                        "subjugator.project_fmus", "subjugator.studies", "subjugator.cli")
#: Modules the walk does not follow: none; the engine's every module is read.
NOT_FOLLOWED: frozenset[str] = frozenset()


def source_file(module: str) -> Path | None:
    """The file of a first-party module (a package's __init__.py), if any: ``subjugator.fmus.x``
    in the FMU sources' folder, ``subjugator.x`` in the package's."""
    parts = module.split(".")
    if module == FMU_SOURCES_PACKAGE or module.startswith(FMU_SOURCES_PACKAGE + "."):
        base = FMU_SOURCES_DIRECTORY.joinpath(*parts[2:])
    else:
        base = PACKAGE_DIRECTORY.joinpath(*parts[1:])
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def imports_in(source: str, module: str, is_package: bool) -> set[str]:
    """Every module ``source`` (the text of ``module``) imports, relative imports
    resolved; ``from package import name`` counts ``package.name`` too, in case it is
    a module, and importing a submodule counts its parent packages (Python runs them)."""
    package = module if is_package else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                origin = f"{base}.{node.module}" if node.module else base
            else:
                origin = node.module
            found.add(origin)
            found.update(f"{origin}.{alias.name}" for alias in node.names)
    return {".".join(name.split(".")[:i + 1]) for name in found for i in range(name.count(".") + 1)}


def reached(start: str) -> set[str]:
    """The first-party modules importing ``start`` runs, transitively (``start`` included)."""
    seen: set[str] = set()
    todo = [start]
    while todo:
        module = todo.pop()
        path = source_file(module)
        if module in seen or module in NOT_FOLLOWED or path is None:
            continue
        seen.add(module)
        for name in imports_in(path.read_text(encoding="utf-8"), module, path.name == "__init__.py"):
            if name.split(".")[0] in FIRST_PARTY:
                todo.append(name)
    return seen


def modules_under(package: str, skip: frozenset[str] = frozenset()) -> list[str]:
    folder = source_file(package).parent
    names = [package] + [f"{package}.{p.stem}" for p in sorted(folder.glob("*.py")) if p.name != "__init__.py"]
    return [n for n in names if n not in skip]


def forbidden(modules: set[str], prefixes: tuple[str, ...]) -> list[str]:
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in prefixes))


def test_the_reader_resolves_relative_imports_and_sees_imports_inside_functions() -> None:
    source = "from ..catalog import model_class\ndef f():\n    from subjugator.fmus.common import vehicle\n"
    names = imports_in(source, "subjugator.ssp.model", is_package=False)
    assert {"subjugator.catalog", "subjugator.fmus.common.vehicle", "subjugator.fmus"} <= names


def test_the_walk_reaches_through_the_package() -> None:
    """Not vacuous: the package module reaches the reader, the model and the errors."""
    assert {"subjugator.ssp", "subjugator.ssp.reader", "subjugator.ssp.model",
            "subjugator.errors"} <= reached("subjugator.ssp.package")


@pytest.mark.parametrize("module", modules_under("subjugator.ssp"))
def test_ssp_is_plain_ssp(module: str) -> None:
    assert not forbidden(reached(module), SSP_MAY_NOT_REACH), \
        f"{module} reaches {forbidden(reached(module), SSP_MAY_NOT_REACH)}"


@pytest.mark.parametrize("module", modules_under("subjugator.engine", NOT_FOLLOWED))
def test_the_engine_knows_no_catalogue_and_no_checkout(module: str) -> None:
    assert not forbidden(reached(module), ENGINE_MAY_NOT_REACH), \
        f"{module} reaches {forbidden(reached(module), ENGINE_MAY_NOT_REACH)}"
