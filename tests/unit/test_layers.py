"""fmus/ in layers that its file names show: compiled kernels (``*_kernel.py``),
their numpy faces and the vehicle model (plain domain names), and the FMU layer
(the generic FMI base ``fmi_*.py``, FMU classes and vehicle-aware FMU helpers
``*_fmu.py``).  The FMI base knows no vehicle."""
from __future__ import annotations

import ast
import importlib
import inspect
import sys
from pathlib import Path

import pytest

from fmus.common.compiled import kernel_dependencies
from fmus.common.fmi_slave import SubjugatorSlave
from orchestration.build.kernels import find_kernels
from orchestration.catalog import FMU_SOURCES
from orchestration.paths import FMU_SOURCES_DIRECTORY

SOURCES = FMU_SOURCES_DIRECTORY
FMI_BASE = ("fmi_slave.py", "fmi_model_description.py")
#: Besides the standard library, what the FMI base may import: pythonfmu, numpy, and
#: of fmus/ only itself and the kernel loader (it logs which kernels run compiled).
FMI_BASE_MAY_IMPORT = {"pythonfmu", "numpy"}
FMI_BASE_LOCAL = {"compiled.py", *FMI_BASE}


def modules() -> list[Path]:
    return sorted(p for p in SOURCES.rglob("*.py") if "__pycache__" not in p.parts
                  and p.name != "__init__.py")


def dotted(path: Path) -> str:
    return ".".join(path.relative_to(SOURCES.parent).with_suffix("").parts)


def absolute_imports(path: Path) -> set[str]:
    """Top-level names of the modules ``path`` imports absolutely."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_bytes())):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("name", FMI_BASE)
def test_the_fmi_base_imports_no_vehicle(name: str) -> None:
    """fmi_slave.py and fmi_model_description.py import neither the vehicle model,
    nor the kinematics, nor a kernel, directly or through a module they import."""
    path = SOURCES / "common" / name
    local = {p.name for p in kernel_dependencies(path)}
    assert local <= FMI_BASE_LOCAL, f"{name} imports {sorted(local - FMI_BASE_LOCAL)}"
    foreign = {n for n in absolute_imports(path) - FMI_BASE_MAY_IMPORT
               if n not in sys.stdlib_module_names and n != "__future__"}
    assert not foreign, f"{name} imports {sorted(foreign)}"


def test_kernels_are_named_kernel() -> None:
    """A module is a kernel (has #pythran export lines) exactly if it is named *_kernel.py."""
    kernels = {k.source.resolve() for k in find_kernels(SOURCES)}
    named = {p.resolve() for p in modules() if p.name.endswith("_kernel.py")}
    assert kernels == named
    assert len(kernels) == 6      # rigid body, plant effects, paper plant, Kalman flow, adaptive flow, sliding law


def test_fmu_classes_live_in_fmu_modules() -> None:
    """Every FMU class, and every catalogued FMU's class module, is in a *_fmu.py;
    only the FMI base defines the base class."""
    for spec in FMU_SOURCES:
        assert spec.modules[0].endswith("_fmu"), spec
    for path in modules():
        module = importlib.import_module(dotted(path))
        slaves = [c for _, c in inspect.getmembers(module, inspect.isclass)
                  if c.__module__ == module.__name__ and issubclass(c, SubjugatorSlave)]
        if slaves and path.name != "fmi_slave.py":
            assert path.name.endswith("_fmu.py"), (path.name, slaves)


def fmu_layer(path: Path) -> bool:
    return path.name.startswith("fmi_") or path.name.endswith("_fmu.py")


def test_below_the_fmu_layer_nothing_imports_it() -> None:
    """Kernels, their numpy faces, the laws and the vehicle model run without FMI
    (tests, hil-serve, the in-process loop): none imports the FMU layer, even indirectly."""
    for path in modules():
        if fmu_layer(path):
            continue
        above = sorted(p.name for p in kernel_dependencies(path) if fmu_layer(p))
        assert not above, f"{dotted(path)} imports the FMU layer: {above}"
