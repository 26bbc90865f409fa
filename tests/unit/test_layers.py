"""fmus/ in layers that its file names show: compiled kernels (``*_kernel.py``, and the
parts compiled into them, ``*_kernel_<part>.py``), their numpy faces and the vehicle
model (plain domain names), and the FMU layer (the generic FMI base ``fmi_*.py``, FMU
classes and vehicle-aware FMU helpers ``*_fmu.py``).  The FMI base knows no vehicle."""
from __future__ import annotations

import ast
import importlib
import inspect
import re
import sys
from pathlib import Path

import pytest
from pythonfmu import Fmi2Slave

from subjugator.fmus.common.compiled import kernel_dependencies
from subjugator.build.kernels import find_kernels, is_kernel
from subjugator.catalog import FMU_SOURCES, model_class
from subjugator.paths import FMU_SOURCES_DIRECTORY, FMU_SOURCES_PACKAGE

SOURCES = FMU_SOURCES_DIRECTORY
FMI_BASE = ("fmi_slave.py", "fmi_variables.py", "fmi_model_description.py", "fmi3_model_description.py",
            "fmi3_arrays.py", "clocked_slave.py")
#: Besides the standard library, what the FMI base may import: pythonfmu, numpy, and
#: of fmus/ only itself and the kernel loader (it logs which kernels run compiled).
FMI_BASE_MAY_IMPORT = {"pythonfmu", "numpy"}
FMI_BASE_LOCAL = {"compiled.py", *FMI_BASE}


def modules() -> list[Path]:
    return sorted(p for p in SOURCES.rglob("*.py") if "__pycache__" not in p.parts
                  and p.name != "__init__.py")


def dotted(path: Path) -> str:
    """The import name of the module at ``path``, as the toolkit imports it (a module imported
    under a second name would be a second copy, with classes of its own)."""
    return ".".join((FMU_SOURCES_PACKAGE, *path.relative_to(SOURCES).with_suffix("").parts))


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
    """The FMI base (FMI_BASE: the slave, its variables, its FMI 2.0 and 3.0 descriptions,
    its FMI 3.0 arrays and clock) imports neither the vehicle model, nor the kinematics,
    nor a kernel, directly or through a module it imports."""
    path = SOURCES / "common" / name
    local = {p.name for p in kernel_dependencies(path)}
    assert local <= FMI_BASE_LOCAL, f"{name} imports {sorted(local - FMI_BASE_LOCAL)}"
    foreign = {n for n in absolute_imports(path) - FMI_BASE_MAY_IMPORT
               if n not in sys.stdlib_module_names and n != "__future__"}
    assert not foreign, f"{name} imports {sorted(foreign)}"


def kernel_source(module) -> Path:
    """The source file of a kernel as an FMU class holds it: the module, or its compiled twin
    ``<stem>_<hash><EXT_SUFFIX>`` beside the source."""
    path = Path(module.__file__)
    return path if path.suffix == ".py" else path.with_name(re.sub(r"_[0-9a-f]{12}$", "", path.name.split(".")[0]) + ".py")


def test_kernels_are_named_kernel() -> None:
    """A module is a kernel (has #pythran export lines) exactly if it is named *_kernel.py,
    and the kernels are those the catalogued FMUs compute with (their ``kernels``, which
    they log): a new kernel or FMU is covered as it comes."""
    kernels = {k.source.resolve() for k in find_kernels(SOURCES)}
    named = {p.resolve() for p in modules() if p.name.endswith("_kernel.py")}
    assert kernels == named
    used = {kernel_source(k).resolve() for s in FMU_SOURCES for k in model_class(s.model_identifier).kernels}
    assert used == kernels, f"kernels no FMU names: {sorted(p.name for p in kernels - used)}"


def test_kernels_import_only_kernel_code() -> None:
    """What a kernel imports is compiled into its twin: other kernels, or kernel parts
    (``*_kernel_<part>.py``, no exports; a kernel's own are named after it), which import
    nothing but numpy, math and kernel code.  A part no kernel imports is refused."""
    kernels = [k.source.resolve() for k in find_kernels(SOURCES)]
    imported = {d for k in kernels for d in kernel_dependencies(k)}
    for dependency in imported:
        assert dependency in kernels or "_kernel_" in dependency.stem, f"a kernel imports {dependency.name}"
    for part in (p.resolve() for p in modules() if "_kernel_" in p.stem):
        assert not is_kernel(part), f"{part.name} has exports: name it *_kernel.py"
        assert part in imported, f"no kernel imports {part.name}"
        assert absolute_imports(part) <= {"math", "numpy"}, f"{part.name} imports {absolute_imports(part)}"


def test_fmu_classes_live_in_fmu_modules() -> None:
    """Every FMU class, and every catalogued FMU's class module, is in a *_fmu.py;
    only the FMI base defines the base classes."""
    for spec in FMU_SOURCES:
        assert spec.modules[0].endswith("_fmu"), spec
    for path in modules():
        module = importlib.import_module(dotted(path))
        slaves = [c for _, c in inspect.getmembers(module, inspect.isclass)
                  if c.__module__ == module.__name__ and issubclass(c, Fmi2Slave)]
        if slaves and path.name not in FMI_BASE:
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
