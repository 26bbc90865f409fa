"""Pythran-compiled kernels: the loader takes a twin only when its name matches the
source's hash, falls back otherwise and says why; the compiler builds twins that
compute what the source computes; the built FMUs say which kernels run compiled
(tests/fmu/test_bundling.py checks that they ship their kernels' twins).

The kernels here are a toy package written to a temporary directory, shaped like
fmus/ (a kernel in ``role/`` importing a kernel in ``common/`` relatively).
"""
from __future__ import annotations

import ast
import importlib
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from subjugator.fmus.common import compiled
from subjugator.fmus.common.compiled import (EXT_SUFFIX, backend, compiled_or_source, describe, fallback_reason,
                                  kernel_hash, twin_path)
from subjugator.build import kernels
from subjugator.build.kernels import Kernel, KernelCompileError, compile_kernel, compile_kernels, find_kernels
from subjugator.paths import REPO
from subjugator.process import subjugator_command
from helpers import FULL_RATE_CSV_RUN


BASE = '''"""Toy kernel: a polynomial, exported for the flow kernel and for Python."""

#pythran export cubic(float, float)
def cubic(x, a):
    return a * x * x * x - x
'''
FLOW = '''"""Toy kernel using another kernel through a relative import, like kalman_flow_kernel."""
import numpy as np

from ..common.base import cubic

SCALE = 2.0  # not exported: absent from the compiled twin

#pythran export weighted_sum(float[:], float)
def weighted_sum(values, a):
    total = 0.0
    for i in range(values.shape[0]):
        total += cubic(values[i], a) * (i + 1)
    return total

#pythran export euler_steps(float[:], float, int)
def euler_steps(state, dt, steps):
    x = state.copy()
    for _ in range(steps):
        x = x + dt * (-x + np.sin(x))
    return x
'''


def write_toy(root: Path, name: str) -> Path:
    """The toy package ``name`` under ``root``: common/base.py and role/flow.py."""
    package = root / name
    for sub in ("common", "role"):
        (package / sub).mkdir(parents=True)
        (package / sub / "__init__.py").write_text("")
    (package / "__init__.py").write_text("")
    (package / "common" / "base.py").write_text(BASE)
    (package / "role" / "flow.py").write_text(FLOW)
    return package


@pytest.fixture(scope="module")
def toy(tmp_path_factory) -> Path:
    """A compiled toy package (both kernels), and sys.path set to import its copies."""
    root = tmp_path_factory.mktemp("kernels")
    package = write_toy(root, "toy_compiled")
    twins = compile_kernels(root=package)
    assert sorted(t.name for t in twins) == sorted(
        twin_path(p).name for p in (package / "common" / "base.py", package / "role" / "flow.py"))
    sys.path.insert(0, str(root))
    yield package
    sys.path.remove(str(root))


def copy_toy(toy: Path, name: str) -> Path:
    """A copy of the compiled toy package (twins included) under another package name."""
    copy = toy.parent / name
    shutil.copytree(toy, copy, ignore=shutil.ignore_patterns("__pycache__"))
    return copy


@pytest.fixture(autouse=True)
def automatic_backend(monkeypatch):
    monkeypatch.delenv(compiled.ENVIRONMENT_VARIABLE, raising=False)


# ------------------------------------------------------------------ the loader
def test_compiled_twin_is_used_and_computes_what_the_source_does(toy):
    source = importlib.import_module("toy_compiled.role.flow")
    flow = compiled_or_source(source)
    assert backend(flow) == "pythran" and backend(source) == "python"
    assert flow.__name__ == f"toy_compiled.role.flow_{kernel_hash(Path(source.__file__))}"
    assert fallback_reason(flow) is None and describe(flow).endswith(": pythran")
    assert not hasattr(flow, "SCALE")  # only exported functions are compiled
    rng = np.random.default_rng(6)
    for _ in range(20):
        values, a = rng.normal(size=rng.integers(1, 40)), float(rng.normal())
        assert flow.weighted_sum(values, a) == pytest.approx(source.weighted_sum(values, a), rel=1e-12)
    state = rng.normal(size=12)
    np.testing.assert_allclose(flow.euler_steps(state, 0.01, 500), source.euler_steps(state, 0.01, 500),
                               rtol=1e-12, atol=1e-14)
    base = compiled_or_source(importlib.import_module("toy_compiled.common.base"))
    assert backend(base) == "pythran" and base.cubic(1.5, 2.0) == 2.0 * 1.5 ** 3 - 1.5


def test_numpy_helpers_go_into_the_kernel_and_its_own_parts(tmp_path, monkeypatch):
    """substitute_helpers replaces a helper where the kernel and its own parts
    (``<kernel>_<part>.py``) bind it; a part other kernels share keeps its own."""
    role = tmp_path / "toy_parts" / "role"
    role.mkdir(parents=True)
    for init in (role.parent / "__init__.py", role / "__init__.py"):
        init.write_text("")
    (role / "shared_kernel_loops.py").write_text("def twice(x):\n    return x + x\n")
    (role / "flow_kernel_step.py").write_text(
        "from .shared_kernel_loops import twice\n\n\ndef doubled(x):\n    return twice(x)\n")
    (role / "flow_kernel.py").write_text(
        "from .flow_kernel_step import doubled\nfrom .shared_kernel_loops import twice\n\n\n"
        "#pythran export run(float)\ndef run(x):\n    return doubled(x) + twice(x)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    kernel = importlib.import_module("toy_parts.role.flow_kernel")
    part = importlib.import_module("toy_parts.role.flow_kernel_step")
    shared = importlib.import_module("toy_parts.role.shared_kernel_loops")
    assert compiled.kernel_parts(kernel) == [part]
    assert kernel.run(1.0) == 4.0
    compiled.substitute_helpers(kernel, {"twice": lambda x: 3.0 * x})
    assert kernel.run(1.0) == 6.0                      # both call sites use the helper
    assert shared.twice(1.0) == 2.0                    # the shared part's own is left alone


def test_environment_forces_the_source(toy, monkeypatch):
    monkeypatch.setenv(compiled.ENVIRONMENT_VARIABLE, "python")
    source = importlib.import_module("toy_compiled.common.base")
    assert twin_path(Path(source.__file__)).is_file()
    chosen = compiled_or_source(source)
    assert chosen is source and backend(chosen) == "python"
    assert fallback_reason(chosen) == "SUBJUGATOR_KERNELS=python"


def test_environment_demanding_pythran_refuses_the_fallback(toy, monkeypatch):
    copy = copy_toy(toy, "toy_demand")
    twin_path(copy / "common" / "base.py").unlink()
    monkeypatch.setenv(compiled.ENVIRONMENT_VARIABLE, "pythran")
    with pytest.raises(ImportError, match=r"toy_demand\.common\.base.*no compiled twin"):
        compiled_or_source(importlib.import_module("toy_demand.common.base"))
    assert backend(compiled_or_source(importlib.import_module("toy_demand.role.flow"))) == "pythran"


def test_unknown_environment_value_is_refused(toy, monkeypatch):
    monkeypatch.setenv(compiled.ENVIRONMENT_VARIABLE, "numba")
    with pytest.raises(ValueError, match=r"SUBJUGATOR_KERNELS='numba'.*auto, python, pythran"):
        compiled_or_source(importlib.import_module("toy_compiled.common.base"))


def test_twin_of_an_edited_source_or_dependency_is_ignored(toy):
    copy = copy_toy(toy, "toy_edited")
    old_flow_twin = twin_path(copy / "role" / "flow.py")
    # Editing the module a kernel imports changes that kernel's name too: its twin inlined the old code.
    (copy / "common" / "base.py").write_text(BASE.replace("- x", "- 2.0 * x"))
    assert old_flow_twin.is_file() and twin_path(copy / "role" / "flow.py") != old_flow_twin
    for name in ("toy_edited.common.base", "toy_edited.role.flow"):
        chosen = compiled_or_source(importlib.import_module(name))
        assert backend(chosen) == "python", name
        assert "no compiled twin" in fallback_reason(chosen)
    flow = importlib.import_module("toy_edited.role.flow")
    assert flow.weighted_sum(np.array([1.0]), 1.0) == -1.0  # the edited source runs


def test_broken_twin_falls_back_with_the_reason_kept(toy):
    copy = copy_toy(toy, "toy_broken")
    twin_path(copy / "common" / "base.py").write_bytes(b"\x7fELF not really a shared object")
    source = importlib.import_module("toy_broken.common.base")
    chosen = compiled_or_source(source)
    assert chosen is source
    assert "does not import" in compiled.FALLBACK_REASONS["toy_broken.common.base"]
    assert "does not import" in describe(chosen)


# ---------------------------------------------------------------- the compiler
def test_hash_is_the_file_hash_without_relative_imports(toy):
    import hashlib
    base = toy / "common" / "base.py"
    assert kernel_hash(base) == hashlib.sha256(base.read_bytes()).hexdigest()[:12]
    flow = toy / "role" / "flow.py"
    assert kernel_hash(flow) != hashlib.sha256(flow.read_bytes()).hexdigest()[:12]  # base.py is in it


def test_every_form_of_relative_import_is_found_and_prose_is_not(tmp_path, monkeypatch):
    """The loader parses only the import statements (compiled._relative_import_nodes):
    multi-line ones, indented ones, ``from . import`` of a module, and a docstring's
    words that do not parse must all come out as the whole-file parse would."""
    package = tmp_path / "pkg"
    for name in ("common/__init__.py", "common/a.py", "common/b.py", "common/c.py", "common/d.py",
                 "role/__init__.py", "role/e.py"):
        (package / name).parent.mkdir(parents=True, exist_ok=True)
        (package / name).write_text("")
    kernel = package / "role" / "k.py"
    kernel.write_text('"""A kernel; from . the docstring speaks of imports"""\n'
                      "from ..common.a import f\n"
                      "from ..common import (b,\n    c)\n"
                      "from . \\\n    import e\n"
                      "def g():\n    from ..common.d import h\n    return h\n")
    found = sorted(p.relative_to(package).as_posix() for p in compiled.relative_imports(kernel))

    def whole_file(source: bytes) -> list:
        return [n for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom) and n.level > 0]

    monkeypatch.setattr(compiled, "_relative_import_nodes", whole_file)
    expected = sorted(p.relative_to(package).as_posix() for p in compiled.relative_imports(kernel))
    assert found == expected
    assert {"common/a.py", "common/b.py", "common/c.py", "common/d.py", "role/e.py"} <= set(found)


def test_compiler_finds_kernels_caches_and_removes_stale_twins(toy):
    assert [k.source.name for k in find_kernels(toy)] == ["base.py", "flow.py"]
    assert kernels.is_kernel(Path(compiled.__file__)) is False
    copy = copy_toy(toy, "toy_recompiled")
    base = Kernel(copy / "common" / "base.py")
    cached = base.twin.stat().st_mtime_ns
    assert compile_kernel(base, copy) == base.twin and base.twin.stat().st_mtime_ns == cached
    old = base.twin
    base.source.write_text(BASE.replace("a * x", "0.5 * a * x"))
    new = compile_kernel(base, copy)
    assert new != old and new.is_file() and not old.exists()
    assert not [p for p in base.source.parent.iterdir() if p.name.startswith(".base_build_")]
    chosen = compiled_or_source(importlib.import_module("toy_recompiled.common.base"))
    assert backend(chosen) == "pythran" and chosen.cubic(2.0, 1.0) == 0.5 * 8.0 - 2.0


def test_the_largest_kernel_starts_compiling_first_and_twins_keep_their_order(tmp_path, monkeypatch):
    """With one worker the compiles run one after another, so the order they start in is
    the order they are called in: the kernel with the most source (its relative imports
    included) first; the twins come back in the order the kernels were given."""
    package = write_toy(tmp_path, "toy_order")
    (package / "role" / "flow.py").write_text(FLOW + "\n# padding to make the flow kernel larger\n" * 40)
    started = []
    monkeypatch.setattr(kernels, "compile_kernel", lambda kernel, root, python=None:
                        started.append(kernel.source.name) or kernel.twin)
    given = find_kernels(package)
    assert [k.source.name for k in given] == ["base.py", "flow.py"]
    twins = compile_kernels(given, package, workers=1)
    assert started == ["flow.py", "base.py"]
    assert twins == [k.twin for k in given]


def test_compile_failure_names_the_module_and_pythran_error(tmp_path):
    package = tmp_path / "toy_bad"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "wrong.py").write_text("#pythran export missing(float)\ndef present(x):\n    return x\n")
    with pytest.raises(KernelCompileError) as failure:
        compile_kernels(root=package)
    message = str(failure.value)
    assert "toy_bad.wrong" in message and "missing" in message, message
    assert not list(package.glob(f"wrong_*{EXT_SUFFIX}")) and not list(package.glob(".wrong_build_*"))



def test_a_compile_past_the_timeout_is_stopped_with_its_compiler(tmp_path, monkeypatch):
    """At the timeout the compile is refused by name, and no process it started (g++,
    here a background sleep standing for it) is left running."""
    import os
    started = []
    popen = subprocess.Popen

    def recording_popen(*args, **kwargs):
        process = popen(*args, **kwargs)
        started.append(process.pid)
        return process

    monkeypatch.setattr(kernels, "COMPILE_TIMEOUT", 1.0)
    monkeypatch.setattr(kernels.subprocess, "Popen", recording_popen)
    with pytest.raises(KernelCompileError, match=r"toy_slow\.slow within 1 s"):
        kernels._run_compiler(["sh", "-c", "sleep 30 & sleep 30"], tmp_path, dict(os.environ), "toy_slow.slow")
    time.sleep(0.3)
    group = subprocess.run(["ps", "-o", "pid=,stat=", "-g", str(started[0])], capture_output=True,
                           text=True).stdout.splitlines()
    running = [line for line in group if not line.split()[1].startswith("Z")]   # a zombie is dead
    assert not running, f"processes of the stopped compile still run: {running}"

# ------------------------------------------------------------- the built FMUs
@pytest.mark.parametrize("choice", ["auto", "python"])
def test_fmus_say_in_their_log_which_kernels_run_compiled(tmp_path, choice):
    """The built FMUs load their compiled twins; forced onto the source, each
    model says so with a warning (the run is correct but slower)."""
    import os
    import subprocess
    environment = dict(os.environ, SUBJUGATOR_KERNELS=choice)
    done = subprocess.run(subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots", "--stop-time", "0.1",
                                             "--tracking-bound", "inf",
                           "--out", str(tmp_path)), capture_output=True, text=True, timeout=120,
                          env=environment, cwd=REPO)
    assert done.returncode == 0, done.stderr
    log = (tmp_path / "fmu_log.txt").read_text()
    for component, names in {"controller": ["sliding_law_kernel"], "plant": ["rigid_body_kernel"],
                             "estimator": ["rigid_body_kernel", "kalman_flow_kernel"]}.items():
        lines = [line for line in log.splitlines() if line.startswith(component + "\t")]
        for name in names:
            if choice == "auto":
                assert any("compiled kernels:" in line and f"{name}_" in line and line.split("\t")[1] == "ok"
                           for line in lines), (component, name, lines)
            else:
                assert any(line.split("\t")[1] == "warning" and f"{name}: python" in line
                           for line in lines), (component, name, lines)
