"""The distribution's layout and its compiled kernels: setuptools' hooks beside pyproject.toml.

One import package.  The repository keeps the toolkit (orchestration/) and the
FMU sources (fmus/) as two top-level folders; installed, they are one package,
``subjugator``, with the FMU sources inside it as ``subjugator.fmus``, so that
nothing generic (``fmus``, ``orchestration``) lands in site-packages.
setuptools maps them (``package_dir``, the most specific entry first), in a
wheel and in an editable install (``pip install -e .``) alike.

Compiled native parts.  A wheel carries the Pythran twin of every kernel beside
its source (``orchestration/build/kernels.py``) and the FMI wrapper compiled for its
Python with no paths in it (``orchestration/build/native/wrapper.py``), so an
installed toolkit builds its FMUs at first use without compiling anything.
``build_py`` compiles the missing kernels, in parallel, and reuses the twins cached
by content hash beside the sources: from a checkout that has run ``make build`` no
kernel compiles; from an sdist every kernel does, during ``pip install`` (``pip -v``
shows each kernel as it starts and is ready).  Pythran 0.19 requires setuptools < 60
on Python 3.11, and this build needs setuptools >= 77 (pyproject's metadata), so pip
cannot put both into one build environment: unless Pythran, numpy and fmpy (whose FMI
headers the wrapper is compiled with) are importable here (``--no-build-isolation``),
the native parts compile with the interpreter of a private venv that has the
project's pinned releases (about 20-40 s to make).  The wheel is then a platform
wheel (``cp311-cp311-linux_x86_64``; ``make wheel`` repairs it to a manylinux tag).
``SUBJUGATOR_KERNELS=python`` builds a pure-Python wheel without twins or wrapper,
whose FMUs run the kernels as Python and compile the wrapper at first use.  An
editable install compiles nothing: ``make build`` does, in place.

Examples.  The wheel ships examples/api_tour.ipynb and api_tour.py as package
data in ``subjugator/examples`` (``subjugator.paths.EXAMPLES_DIRECTORY``).
"""
from __future__ import annotations

import contextlib
import importlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import venv
from pathlib import Path
from typing import Iterator

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

ROOT = Path(__file__).resolve().parent
PACKAGE = "subjugator"
#: import package -> its folder in the repository
LAYOUT = {PACKAGE: "orchestration", f"{PACKAGE}.fmus": "fmus"}
#: What of examples/ the wheel ships, into subjugator/examples.
EXAMPLES = ("*.ipynb", "*.py")


def packages() -> list[str]:
    """Every package of the layout: each folder with an ``__init__.py`` under a mapped folder."""
    found = []
    for name, folder in LAYOUT.items():
        for init in sorted((ROOT / folder).rglob("__init__.py")):
            relative = init.parent.relative_to(ROOT / folder)
            if not any(part.startswith(".") or part == "__pycache__" for part in relative.parts):
                found.append(".".join((name, *relative.parts)))
    return found


def toolkit_module(name: str):
    """The module ``name`` (``subjugator.build.kernels``) imported from this source tree, which
    is not installed while it is being built: the layout's packages are registered under their
    installed names."""
    for package, folder in LAYOUT.items():
        init = ROOT / folder / "__init__.py"
        loaded = sys.modules.get(package)
        if loaded is not None:
            if Path(loaded.__file__).resolve() != init:
                raise RuntimeError(f"building {ROOT}: {package} is already imported from {loaded.__file__}")
            continue
        spec = importlib.util.spec_from_file_location(package, init, submodule_search_locations=[str(init.parent)])
        module = importlib.util.module_from_spec(spec)
        sys.modules[package] = module
        spec.loader.exec_module(module)
        parent, _, child = package.rpartition(".")
        if parent:
            setattr(sys.modules[parent], child, module)
    return importlib.import_module(name)


def ships_kernels() -> bool:
    """Whether this build compiles the kernels into the wheel (not with ``SUBJUGATOR_KERNELS=python``)."""
    return toolkit_module(f"{PACKAGE}.fmus.common.compiled").kernel_choice() != "python"


def pinned(name: str) -> str:
    """The requirement on ``name`` in pyproject.toml's dependencies (``pythran==0.19.0``)."""
    dependencies = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["dependencies"]
    for requirement in dependencies:
        if re.match(rf"{re.escape(name)}\b", requirement, re.IGNORECASE):
            return requirement
    raise RuntimeError(f"pyproject.toml pins no {name}")


#: What compiling the wheel's native parts needs: Pythran and numpy (the kernels) and fmpy
#: (the FMI headers the wrapper is compiled with), in the releases pyproject.toml pins.
BUILD_TOOLS = ("pythran", "numpy", "fmpy")


@contextlib.contextmanager
def build_interpreter() -> Iterator[str]:
    """An interpreter of this Python that imports Pythran, numpy and fmpy: this one if
    it does, else that of a temporary venv with the pinned releases.  pip's build
    environment (PYTHONPATH) is kept out of that venv's processes while it is used."""
    if all(importlib.util.find_spec(name) is not None for name in BUILD_TOOLS):
        yield sys.executable
        return
    with tempfile.TemporaryDirectory(prefix="subjugator-build-") as directory:
        requirements = [pinned(name) for name in BUILD_TOOLS]
        print(f"subjugator: making a venv with {', '.join(requirements)} to compile the native parts", flush=True)
        saved = {name: os.environ.pop(name) for name in ("PYTHONPATH", "PYTHONHOME") if name in os.environ}
        try:
            venv.create(directory, with_pip=True)
            python = str(Path(directory) / "bin" / "python")
            subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                            "--only-binary", ":all:", *requirements], check=True)
            yield python
        finally:
            os.environ.update(saved)


#: Run by the build interpreter: the wrapper module loaded from its file (it needs only
#: the standard library and fmpy's headers), compiled with no paths in it.
COMPILE_WRAPPER = """
import importlib.util, sys
spec = importlib.util.spec_from_file_location("wrapper", sys.argv[1])
wrapper = importlib.util.module_from_spec(spec)
spec.loader.exec_module(wrapper)
print(wrapper.compile_wrapper(sys.argv[2], portable=True))
print(wrapper.compile_wrapper(sys.argv[2], portable=True, fmi_version=3))
"""


class KernelDistribution(Distribution):
    """A distribution with compiled kernels is not pure: its wheel is tagged for this
    interpreter and platform (the twins' names carry EXT_SUFFIX), and installs into platlib."""

    def has_ext_modules(self) -> bool:
        return ships_kernels() or super().has_ext_modules()


class BuildPackages(build_py):
    """build_py that starts from an empty ``subjugator`` tree and adds the kernels'
    compiled twins and the examples."""

    def run(self) -> None:
        if not self.editable_mode:
            # build_py never removes what a previous build left (a module since moved or
            # deleted would be shipped): the package tree is laid out afresh.
            shutil.rmtree(Path(self.build_lib) / PACKAGE, ignore_errors=True)
        super().run()
        if self.editable_mode:
            return
        self.ship_examples()
        if ships_kernels():
            with build_interpreter() as python:
                self.ship_kernels(python)
                self.ship_wrapper(python)

    def ship_examples(self) -> None:
        destination = Path(self.build_lib) / PACKAGE / "examples"
        self.mkpath(str(destination))
        for pattern in EXAMPLES:
            for example in sorted((ROOT / "examples").glob(pattern)):
                self.copy_file(str(example), str(destination / example.name))

    def ship_wrapper(self, python: str) -> None:
        """The FMI wrapper compiled for this Python with no paths compiled in: an installed
        toolkit's FMU build then compiles nothing (orchestration/build/native/wrapper.py)."""
        source = ROOT / LAYOUT[PACKAGE] / "build" / "native" / "wrapper.py"
        destination = Path(self.build_lib, PACKAGE, "build", "native")
        self.mkpath(str(destination))
        print("subjugator: compiling the FMI wrapper", flush=True)
        subprocess.run([python, "-c", COMPILE_WRAPPER, str(source), str(destination)], check=True)

    def ship_kernels(self, python: str) -> None:
        kernels = toolkit_module(f"{PACKAGE}.build.kernels")
        sources = ROOT / LAYOUT[f"{PACKAGE}.fmus"]
        found = kernels.find_kernels(sources)
        missing = [kernel for kernel in found if not kernel.twin.is_file()]
        print(f"subjugator: {len(found)} kernels, {len(missing)} to compile with Pythran "
              f"(minutes each, in parallel; the others' twins are cached beside their sources)", flush=True)
        report = lambda line: print(f"subjugator: kernel {line}", flush=True)  # noqa: E731
        try:
            twins = kernels.compile_kernels(found, sources, progress=report, python=python)
        except kernels.KernelCompileError as error:
            raise SystemExit(f"subjugator: {error}") from None
        for twin in twins:
            target = Path(self.build_lib, PACKAGE, "fmus", twin.relative_to(sources))
            self.copy_file(str(twin), str(target))


setup(
    packages=packages(),
    package_dir=LAYOUT,
    distclass=KernelDistribution,
    cmdclass={"build_py": BuildPackages},
    options={"build": {"build_base": "build/setuptools"}},
)
