"""Use a kernel's Pythran-compiled twin when there is a valid one, else the kernel itself.

A *kernel module* is a plain-Python module under ``fmus/`` with ``#pythran
export`` lines, named ``*_kernel.py``.  ``orchestration/build/kernels.py``
compiles it ahead of time into ``<stem>_<h><EXT_SUFFIX>`` beside ``<stem>.py``,
where ``h`` is :func:`kernel_hash` of the source.  Because the hash is in the
file (and so in the module) name, a compiled twin of an edited source is never
found: a stale kernel cannot be loaded, only a missing one, and then the source
runs.

``h`` is the first 12 hex digits of the SHA-256 of the module's bytes, followed
(only if the module has relative imports) by the relative path and bytes of every
module it imports relatively, transitively: Pythran compiles those into the twin,
so an edit to one of them must change the name too.  For a kernel without
relative imports ``h`` is exactly ``sha256(file bytes)[:12]``.

Only the standard library is used: this module ships inside every FMU.

``SUBJUGATOR_KERNELS`` selects the backend: unset or ``auto`` takes the twin if it
imports, ``python`` forces the source (tests, debugging), ``pythran`` demands the
twin and raises if it cannot be loaded (benchmarks that must not time the
fallback).
"""
from __future__ import annotations

import ast
import hashlib
import importlib
import os
import re
import sys
import sysconfig
import textwrap
from pathlib import Path
from types import ModuleType

ENVIRONMENT_VARIABLE = "SUBJUGATOR_KERNELS"
CHOICES = ("auto", "python", "pythran")
EXT_SUFFIX: str = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
HASH_DIGITS = 12
#: ``from`` then a dot, with only blanks or line continuations between: every
#: relative import contains it.  A module without it is not parsed (ast.parse
#: costs milliseconds, paid by each FMU at each import of its kernels).
RELATIVE_IMPORT_TEXT = re.compile(rb"\bfrom[\s\\]+\.")

#: Why a kernel runs as Python: source module name -> reason (for the FMUs' logs).
FALLBACK_REASONS: dict[str, str] = {}


def kernel_choice() -> str:
    """The backend requested by ``SUBJUGATOR_KERNELS`` (``auto`` if unset)."""
    choice = os.environ.get(ENVIRONMENT_VARIABLE, "").strip().lower() or "auto"
    if choice not in CHOICES:
        raise ValueError(f"{ENVIRONMENT_VARIABLE}={os.environ[ENVIRONMENT_VARIABLE]!r}: "
                         f"expected one of {', '.join(CHOICES)}")
    return choice


def relative_imports(path: Path) -> list[Path]:
    """The module files that ``path`` imports with relative imports (``from .x import y``,
    ``from ..common.x import y``, ``from . import x``, ``from ..common import x``), those
    that exist on disk; a package's ``__init__.py`` counts too."""
    found: list[Path] = []
    for node in _relative_import_nodes(path.read_bytes()):
        base = path.parent
        for _ in range(node.level - 1):
            base = base.parent
        package = base.joinpath(*node.module.split(".")) if node.module else base
        candidates = [package / "__init__.py"] if node.module else []
        if node.module:  # from .x import y: the module x.py (or the package x/)
            candidates.append(package.with_name(package.name + ".py"))
        # from . import x, from ..common import x: x may be a module of that package
        candidates.extend(package / f"{alias.name}.py" for alias in node.names)
        found.extend(c for c in candidates if c.is_file())
    return found


def _relative_import_nodes(source: bytes) -> list[ast.ImportFrom]:
    """The relative ``from`` imports of a module, each statement parsed on its own.

    Only the statements the regular expression finds are parsed (a whole kernel's
    ast.parse costs milliseconds, paid by every FMU at every load): from the start of
    the line to the end of the statement (its closing parenthesis, or the first line
    end without a backslash).  A match inside a string that happens to parse can only
    add a dependency, which makes the hash stricter, never looser."""
    nodes: list[ast.ImportFrom] = []
    for match in RELATIVE_IMPORT_TEXT.finditer(source):
        start = source.rfind(b"\n", 0, match.start()) + 1
        end = match.end()
        while True:
            line_end = source.find(b"\n", end)
            line_end = len(source) if line_end < 0 else line_end
            statement = source[start:line_end]
            if statement.count(b"(") > statement.count(b")") or statement.rstrip().endswith(b"\\"):
                if line_end == len(source):
                    break
                end = line_end + 1
                continue
            break
        try:
            tree = ast.parse(textwrap.dedent(statement.decode("utf-8")))
        except (SyntaxError, UnicodeDecodeError, ValueError):
            continue                      # not a statement (prose in a docstring)
        nodes.extend(n for n in tree.body if isinstance(n, ast.ImportFrom) and n.level > 0)
    return nodes


def kernel_dependencies(path: Path) -> list[Path]:
    """Every module ``path`` imports relatively, transitively, without ``path`` itself."""
    path = Path(path).resolve()
    seen = {path}
    pending = [path]
    while pending:
        for dependency in relative_imports(pending.pop()):
            dependency = dependency.resolve()
            if dependency not in seen:
                seen.add(dependency)
                pending.append(dependency)
    seen.discard(path)
    return sorted(seen)


def kernel_hash(path: Path) -> str:
    """The 12 hex digits in the compiled twin's name of the kernel at ``path``."""
    path = Path(path).resolve()
    digest = hashlib.sha256(path.read_bytes())
    dependencies = sorted((Path(os.path.relpath(d, path.parent)).as_posix(), d)
                          for d in kernel_dependencies(path))
    for relative, dependency in dependencies:
        digest.update(b"\0" + relative.encode("utf-8") + b"\0")
        digest.update(dependency.read_bytes())
    return digest.hexdigest()[:HASH_DIGITS]


def twin_stem(path: Path) -> str:
    """``<stem>_<h>``: the compiled twin's module name (and its file name before EXT_SUFFIX)."""
    return f"{Path(path).stem}_{kernel_hash(path)}"


def twin_path(path: Path) -> Path:
    """Where the compiled twin of the kernel at ``path`` is for this interpreter."""
    path = Path(path)
    return path.with_name(twin_stem(path) + EXT_SUFFIX)


def _load_twin(module: ModuleType) -> ModuleType:
    """Import ``module``'s compiled twin, or raise ImportError saying why not."""
    source = getattr(module, "__file__", None)
    if not source or not Path(source).is_file():
        raise ImportError(f"{module.__name__} has no source file to hash ({source!r})")
    stem = twin_stem(Path(source))            # hashed once: it parses the kernel and its imports
    twin = Path(source).with_name(stem + EXT_SUFFIX)
    if not twin.is_file():
        raise ImportError(f"no compiled twin {twin.name} beside {Path(source).name}")
    package, _, _ = module.__name__.rpartition(".")
    name = f"{package}.{stem}" if package else stem
    try:
        compiled = importlib.import_module(name)
    except Exception as error:  # wrong platform or ABI, damaged file, missing libstdc++ ...
        raise ImportError(f"{twin.name} does not import: {type(error).__name__}: {error}") from error
    if not hasattr(compiled, "__pythran__"):
        raise ImportError(f"{name} is not a Pythran module")
    return compiled


def compiled_or_source(module: ModuleType) -> ModuleType:
    """The compiled twin of the kernel ``module`` if it is importable, else ``module``.

    The twin holds only the ``#pythran export``-ed functions; the source module
    everything.  Why the source was used is kept in :data:`FALLBACK_REASONS`.
    """
    choice = kernel_choice()
    if choice == "python":
        FALLBACK_REASONS[module.__name__] = f"{ENVIRONMENT_VARIABLE}=python"
        return module
    try:
        compiled = _load_twin(module)
    except ImportError as error:
        if choice == "pythran":
            raise ImportError(f"{ENVIRONMENT_VARIABLE}=pythran but the kernel {module.__name__} "
                              f"has no usable compiled twin: {error}") from error
        FALLBACK_REASONS[module.__name__] = str(error)
        return module
    FALLBACK_REASONS.pop(module.__name__, None)
    return compiled


def kernel_parts(module: ModuleType) -> list[ModuleType]:
    """The parts of the kernel source ``module``: the modules it imports relatively,
    transitively, that are named after it (``<kernel>_<part>.py`` beside it), as loaded."""
    source = Path(module.__file__)
    package, _, _ = module.__name__.rpartition(".")
    names = [f"{package}.{p.stem}" if package else p.stem for p in kernel_dependencies(source)
             if p.parent == source.parent.resolve() and p.stem.startswith(source.stem + "_")]
    return [sys.modules[name] for name in names if name in sys.modules]


def substitute_helpers(module: ModuleType, helpers: dict[str, object]) -> None:
    """Put ``helpers`` (by name) in place of the written-out loops of the kernel source
    ``module`` and its parts (:func:`kernel_parts`), in each of them that defines or
    imports one: interpreted, numpy does in one call what those loops (there for the
    BLAS-free twin) do in hundreds of interpreted steps, the same mathematics.  A part
    that other kernels share (not named after this one) keeps its own: each kernel
    replaces the names where it binds them."""
    for target in (module, *kernel_parts(module)):
        for name, helper in helpers.items():
            if name in vars(target):
                setattr(target, name, helper)


def backend(module: ModuleType) -> str:
    """``"pythran"`` for a compiled twin, ``"python"`` for a source module."""
    return "pythran" if hasattr(module, "__pythran__") else "python"


def fallback_reason(module: ModuleType) -> str | None:
    """Why the kernel ``module`` (source or twin) runs as Python; None if it is compiled."""
    if backend(module) == "pythran":
        return None
    return FALLBACK_REASONS.get(module.__name__, "compiled_or_source was not called for it")


def error_text(error: Exception) -> str:
    """An exception's message as the kernel's source words it: a compiled twin
    (Pythran 0.19) raises it wrapped in parentheses."""
    text = str(error)
    return text[1:-1] if text.startswith("(") and text.endswith(")") else text


def describe(module: ModuleType) -> str:
    """One line for a log: ``rigid_body_<h>: pythran`` (the twin's name) or
    ``rigid_body_kernel: python (reason)``."""
    name = module.__name__.rpartition(".")[2]
    reason = fallback_reason(module)
    return f"{name}: {backend(module)}" + (f" ({reason})" if reason else "")
