"""Each FMU carries the modules of fmus/ that its class imports, and no other.

orchestration/build/fmus.py follows the class module's relative imports, transitively
(``bundled_modules``).  Checked both ways: that list is what the class's import loads
in a fresh interpreter (nothing is missing, nothing extra), and it is what each built
FMU holds, with the compiled twin of every kernel among its modules.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from subjugator.build.fmus import bundled_modules
from subjugator.build.kernels import SOURCES, find_kernels, is_kernel
from subjugator.catalog import FMU_SOURCES
from subjugator.paths import FMU_DIRECTORY, FMU_SOURCES_DIRECTORY, FMU_SOURCES_PACKAGE, REPO

SPECS = {s.model_identifier: s for s in FMU_SOURCES}
#: A compiled twin's module name: ``<kernel>_<12 hex digits of its hash>``.
TWIN = re.compile(r"_kernel_[0-9a-f]{12}$")


def _loaded_by(module: str) -> set[Path]:
    """The modules of fmus/ that importing ``module`` loads, in a fresh interpreter."""
    code = (f"import sys, json; import {module}; "
            f"print(json.dumps(sorted(m for m in sys.modules if m == {FMU_SOURCES_PACKAGE!r} "
            f"or m.startswith({FMU_SOURCES_PACKAGE + '.'!r}))))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60,
                          env=dict(os.environ, SUBJUGATOR_KERNELS="auto"))
    assert done.returncode == 0, done.stderr
    names = [n for n in json.loads(done.stdout) if not TWIN.search(n)]
    paths = set()
    for name in names:
        parts = name.split(".")[FMU_SOURCES_PACKAGE.count(".") + 1:]
        package = Path(*parts) / "__init__.py" if parts else Path("__init__.py")
        paths.add(package if (FMU_SOURCES_DIRECTORY / package).is_file() else Path(*parts).with_suffix(".py"))
    return paths


@pytest.mark.parametrize("identifier", sorted(SPECS))
def test_the_bundle_is_what_the_class_module_loads(identifier: str) -> None:
    spec = SPECS[identifier]
    bundled = bundled_modules(spec)
    assert Path(spec.role) / f"{spec.modules[0]}.py" in bundled
    assert _loaded_by(spec.module) == bundled


def test_an_fmu_leaves_out_what_it_does_not_use() -> None:
    """Not every FMU carries all of fmus/common: the circle guidance has no plant model."""
    guidance = bundled_modules(SPECS["SubjugatorGuidance"])
    assert Path("common/plant_effects_kernel.py") not in guidance
    assert Path("common/plant_effects_kernel.py") in bundled_modules(SPECS["SubjugatorPlant"])


@pytest.mark.parametrize("identifier", sorted(SPECS))
def test_a_built_fmu_ships_its_modules_and_their_kernels_twins(identifier: str, tmp_path: Path) -> None:
    spec = SPECS[identifier]
    fmu = FMU_DIRECTORY / spec.file_name
    assert fmu.is_file(), f"{fmu} is not built: run `make build`"
    with zipfile.ZipFile(fmu) as archive:
        names = [n for n in archive.namelist() if n.startswith(f"resources/{spec.package}/")]
        archive.extractall(tmp_path, members=names)
    package = tmp_path / "resources" / spec.package
    shipped = {p.relative_to(package) for p in package.rglob("*.py")}
    assert shipped == bundled_modules(spec), f"{fmu.name}: run `make build`"
    kernels = find_kernels(package)
    assert {k.source.relative_to(package) for k in kernels} == {p for p in shipped if is_kernel(SOURCES / p)}
    for staged in kernels:
        assert staged.twin.is_file(), f"{fmu.name} carries {staged.source.name} without {staged.twin.name}"
