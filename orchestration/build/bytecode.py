"""Byte code inside the FMUs, so that loading one does not compile its Python.

A host unzips an FMU into a fresh folder for every run, so the interpreter
finds no cached byte code there and compiles every module of the FMU's
packages (the model and pythonfmu's runtime) at each fmi2Instantiate: the
paper's four FMUs took 40 ms of CPU more a process without this.  Each ``resources/<package>/.../m.py`` therefore gets its
``__pycache__/m.<tag>.pyc`` beside it in the archive, written in PEP 552's
checked-hash form: the interpreter uses it only if the hash of the source
next to it matches (an edited source is compiled as before), and only if it
is the same Python version (the tag, e.g. ``cpython-311``); any other
interpreter ignores it.  Unzipping keeps no modification times, which is why
the timestamp form would never match.

The shim at the top of ``resources/`` (two lines) gets none: a top-level
``__pycache__`` would look like a package shared by every FMU.
"""
from __future__ import annotations

import importlib.util
import os
import py_compile
import tempfile
import zipfile
from pathlib import Path


def package_modules(names: list[str]) -> list[str]:
    """The archive's Python modules inside packages of resources/ (not the top-level shim)."""
    return [n for n in names if n.startswith("resources/") and n.endswith(".py") and n.count("/") >= 2]


def add_bytecode(fmu: Path) -> list[str]:
    """Add a checked-hash .pyc for every package module of ``fmu`` (in place); their names."""
    with zipfile.ZipFile(fmu) as archive:
        present = set(archive.namelist())
        sources = {name: archive.read(name) for name in package_modules(sorted(present))}
    added = []
    with tempfile.TemporaryDirectory(prefix="fmu_bytecode_") as scratch, \
            zipfile.ZipFile(fmu, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data in sources.items():
            cached = importlib.util.cache_from_source(name)    # resources/p/__pycache__/m.cpython-311.pyc
            if cached in present:
                continue
            source, compiled = Path(scratch, name), Path(scratch, cached)
            source.parent.mkdir(parents=True, exist_ok=True)
            source.write_bytes(data)
            # dfile: the name in the archive; the loader puts the unzipped path in its place.
            py_compile.compile(os.fspath(source), cfile=os.fspath(compiled), dfile=name, doraise=True,
                               invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH)
            archive.write(compiled, cached)
            added.append(cached)
    return added
