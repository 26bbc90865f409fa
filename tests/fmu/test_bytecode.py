"""The FMUs ship checked-hash byte code (orchestration/build/bytecode.py): loading an
FMU compiles none of its package modules, and a source edited after the build is
still what runs."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from subjugator.build.bytecode import add_bytecode, package_modules
from subjugator.paths import FMU_DIRECTORY

BUILT = sorted(FMU_DIRECTORY.glob("*.fmu"))
#: PEP 552: the flags word of a .pyc, bit 0 hash-based, bit 1 checked.
CHECKED_HASH = 0b11


@pytest.mark.parametrize("path", BUILT, ids=[p.stem for p in BUILT])
def test_every_package_module_ships_checked_hash_byte_code(path: Path) -> None:
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        modules = package_modules(sorted(names))
        assert modules, f"{path.name} has no package modules"
        for module in modules:
            cached = importlib.util.cache_from_source(module)
            assert cached in names, f"{path.name} lacks {cached}"
            flags = int.from_bytes(archive.read(cached)[4:8], "little")
            assert flags == CHECKED_HASH, f"{cached}: flags {flags:#b}, not a checked hash"
    assert not [n for n in names if n.startswith("resources/__pycache__/")], "a top-level __pycache__"


PROBE = """
import sys
sys.path.insert(0, sys.argv[1])
sys.dont_write_bytecode = True
import importlib.machinery as m
compiled = []
original = m.SourceFileLoader.source_to_code
def spy(self, data, path, **kwargs):
    compiled.append(path)
    return original(self, data, path, **kwargs)
m.SourceFileLoader.source_to_code = spy
import toy.model
print(toy.model.ANSWER, len(compiled))
"""


def _package_fmu(tmp_path: Path, answer: int) -> Path:
    fmu = tmp_path / "toy.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.writestr("resources/toy/__init__.py", "")
        archive.writestr("resources/toy/model.py", f"ANSWER = {answer}\n")
        archive.writestr("resources/shim.py", "from toy.model import ANSWER\n")
    return fmu


def test_loading_uses_the_byte_code_and_an_edited_source_wins(tmp_path: Path) -> None:
    fmu = _package_fmu(tmp_path, 42)
    assert sorted(add_bytecode(fmu)) == ["resources/toy/__pycache__/__init__.cpython-%d%d.pyc" % sys.version_info[:2],
                                         "resources/toy/__pycache__/model.cpython-%d%d.pyc" % sys.version_info[:2]]
    assert add_bytecode(fmu) == []                       # once only
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(unzipped)
    resources = unzipped / "resources"
    probe = [sys.executable, "-c", PROBE, str(resources)]
    assert subprocess.run(probe, capture_output=True, text=True, check=True).stdout.split() == ["42", "0"]
    (resources / "toy" / "model.py").write_text("ANSWER = 43\n")   # same size, other bytes
    assert subprocess.run(probe, capture_output=True, text=True, check=True).stdout.split() == ["43", "1"]
