"""Compile the kernel modules under ``fmus/`` with Pythran, ahead of time.

A kernel module is a ``.py`` file with lines starting ``#pythran export``.  Each
is compiled in place in the package tree (so Pythran resolves its relative
imports) into ``<stem>_<h><EXT_SUFFIX>`` beside it, ``h`` being
:func:`subjugator.fmus.common.compiled.kernel_hash`; the loader
:func:`subjugator.fmus.common.compiled.compiled_or_source` imports exactly that name, so a
twin is reused only while its source (and what it imports) is unchanged.

Flags: ``--config compiler.blas=none -O3 -g0`` and no ``-march=native``: the FMUs
must run on any x86_64 machine, not only on the one that built them, and carry
no BLAS library.  -O3 rather than -O2 because gcc then vectorises the
written-out 12x12 products of the EKF kernel (measured here: 0.66 against
1.9 us a product).  ``-g0`` overrides the ``-g`` of Python's own compile flags:
Pythran links with ``-Wl,-strip-all``, so the debug information g++ spends a
quarter of its time on is thrown away, and the twin is byte-identical without it
(``benchmarks/kernel_compile_cost.py`` measures each kernel's compile).
The flags are not part of the hash: after changing them,
``make clean`` removes the twins built with the old ones.  The user's
``~/.pythranrc`` is ignored (``PYTHRANRC`` points at an empty file) so a build
does not depend on who runs it.

A compile failure raises :class:`KernelCompileError` naming the module and
Pythran's first error lines: ``make build`` must not quietly ship the slow
fallback.  ``SUBJUGATOR_KERNELS=python`` (or ``--no-compile``) builds without.

    python -m subjugator.build.kernels            # compile what is missing
    python -m subjugator.build.kernels --list     # kernels, hashes, whether compiled
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from subjugator.paths import DATA_ROOT, FMU_SOURCES_DIRECTORY, FMU_SOURCES_PACKAGE
from subjugator.fmus.common import compiled
from subjugator.fmus.common.compiled import HASH_DIGITS, kernel_choice, kernel_dependencies, twin_path

SOURCES = FMU_SOURCES_DIRECTORY
PYTHRAN_FLAGS = ("--config", "compiler.blas=none", "-O3", "-g0")
EXPORT = re.compile(r"^#pythran export", re.MULTILINE)
#: Lines of Pythran's output quoted in a compile error.
ERROR_LINES = 15
COMPILE_TIMEOUT = 600.0
#: The compiler: Pythran's command line, run by this interpreter (so the twin is for it).
PYTHRAN_COMMAND = (sys.executable, "-m", "pythran.run")
#: Where the output of a compile that failed is kept, one <module>.log per kernel (removed
#: when the kernel compiles): `subjugator doctor` quotes its last line.
COMPILE_LOG_DIRECTORY = DATA_ROOT / "build" / "kernel-logs"


class KernelCompileError(RuntimeError):
    """Pythran could not compile a kernel module; ``timed_out`` when it was stopped at the timeout."""

    def __init__(self, message: str, timed_out: bool = False) -> None:
        super().__init__(message)
        self.timed_out = timed_out


def compile_log(name: str, directory: Path | None = None) -> Path:
    """The log of kernel ``name``'s last failed compile (it may not exist)."""
    return (COMPILE_LOG_DIRECTORY if directory is None else Path(directory)) / f"{name}.log"


def last_log_line(name: str, directory: Path | None = None) -> str | None:
    """The last non-empty line of kernel ``name``'s compile log; None if there is no log."""
    path = compile_log(name, directory)
    if not path.is_file():
        return None
    lines = [line.strip() for line in path.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip()]
    return lines[-1] if lines else "(the compiler printed nothing)"


def _keep_log(name: str, text: str) -> None:
    try:
        COMPILE_LOG_DIRECTORY.mkdir(parents=True, exist_ok=True)
        compile_log(name).write_text(text, encoding="utf-8")
    except OSError:             # a read-only data folder: the error message still says it
        pass


@dataclass(frozen=True)
class Kernel:
    """One kernel module and where its compiled twin goes."""

    source: Path

    @property
    def twin(self) -> Path:
        return twin_path(self.source)

    def name(self, root: Path = SOURCES) -> str:
        """Dotted module name: the import name of the toolkit's own kernels (e.g.
        ``subjugator.fmus.common.rigid_body_kernel``), else relative to ``root``'s parent."""
        root = root.resolve()
        relative = self.source.resolve().relative_to(root).with_suffix("")
        package = FMU_SOURCES_PACKAGE if root == SOURCES.resolve() else root.name
        return ".".join((package, *relative.parts))


def is_kernel(path: Path) -> bool:
    """Whether ``path`` is a kernel module (has ``#pythran export`` lines)."""
    return path.suffix == ".py" and EXPORT.search(path.read_text(encoding="utf-8")) is not None


def find_kernels(root: Path = SOURCES) -> list[Kernel]:
    """Every kernel module under ``root``, in path order."""
    return [Kernel(p) for p in sorted(Path(root).rglob("*.py"))
            if "__pycache__" not in p.parts and is_kernel(p)]


def stale_twins(kernel: Kernel) -> list[Path]:
    """Compiled twins of ``kernel``'s stem with another hash (any platform's suffix)."""
    pattern = re.compile(rf"^{re.escape(kernel.source.stem)}_[0-9a-f]{{{HASH_DIGITS}}}\..*(\.so|\.pyd)$")
    current = kernel.twin.name.split(".", 1)[0]
    return [p for p in kernel.source.parent.iterdir()
            if pattern.match(p.name) and p.name.split(".", 1)[0] != current]


def _pythran_errors(output: str) -> str:
    """Pythran's first error lines (its own diagnostics, else the compiler's)."""
    lines = [line for line in output.splitlines() if line.strip()]
    errors = [line for line in lines if re.search(r"error|critical|exception", line, re.IGNORECASE)]
    return "\n".join((errors or lines)[:ERROR_LINES]) or "(no output)"


def _run_compiler(command: list[str], cwd: Path, environment: dict, name: str) -> subprocess.CompletedProcess:
    """Pythran, in a process group of its own: at the timeout the whole group is killed,
    g++ with it (killing Pythran alone left g++ compiling on, an orphan holding a core)."""
    process = subprocess.Popen(command, cwd=cwd, env=environment, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        stdout, stderr = process.communicate(timeout=COMPILE_TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        stdout, stderr = process.communicate()
        message = (f"pythran did not compile kernel {name} within {COMPILE_TIMEOUT:g} s, and was stopped "
                   f"(docs/kernels.md lists what makes a compile slow; build without compiled kernels: "
                   f"SUBJUGATOR_KERNELS=python)")
        _keep_log(name, f"{stdout or ''}{stderr or ''}\n{message}\n")
        raise KernelCompileError(message, timed_out=True) from None
    except BaseException:
        os.killpg(process.pid, signal.SIGKILL)
        raise
    return subprocess.CompletedProcess(command, process.returncode, stdout, stderr)


def compile_kernel(kernel: Kernel, root: Path = SOURCES, python: str | None = None) -> Path:
    """Compile ``kernel`` unless its twin is already there; returns the twin.

    ``python``: the interpreter that runs Pythran, by default this one (a wheel
    build may compile with another one of the same Python, see setup.py).
    Pythran writes into a temporary directory beside the source (same file
    system), whose file is then renamed into place: a reader sees no
    half-written twin.  Twins of the same stem with other hashes are deleted.
    """
    target = kernel.twin
    if not target.is_file():
        build = Path(tempfile.mkdtemp(prefix=f".{kernel.source.stem}_build_", dir=kernel.source.parent))
        try:
            with tempfile.NamedTemporaryFile("w", suffix=".pythranrc", delete=False) as rc:
                empty_rc = rc.name
            environment = {**os.environ, "PYTHRANRC": empty_rc}
            pythran = (python, "-m", "pythran.run") if python else PYTHRAN_COMMAND
            command = [*pythran, *PYTHRAN_FLAGS, kernel.source.name, "-o", str(build / target.name)]
            try:
                done = _run_compiler(command, kernel.source.parent, environment, kernel.name(root))
            finally:
                os.unlink(empty_rc)
            produced = build / target.name
            if done.returncode != 0 or not produced.is_file():
                _keep_log(kernel.name(root), done.stdout + done.stderr)
                raise KernelCompileError(
                    f"pythran could not compile kernel {kernel.name(root)} ({kernel.source}), "
                    f"exit {done.returncode}:\n{_pythran_errors(done.stderr + done.stdout)}\n"
                    f"(build without compiled kernels: SUBJUGATOR_KERNELS=python)")
            os.replace(produced, target)
            compile_log(kernel.name(root)).unlink(missing_ok=True)
        finally:
            shutil.rmtree(build, ignore_errors=True)
    for stale in stale_twins(kernel):
        stale.unlink(missing_ok=True)
    return target


def source_size(kernel: Kernel) -> int:
    """Bytes of the source Pythran compiles into ``kernel``'s twin (it and what it imports
    relatively): the best guess, before compiling, of which kernel takes longest."""
    return sum(p.stat().st_size for p in (kernel.source, *kernel_dependencies(kernel.source)))


def compile_kernels(kernels: list[Kernel] | None = None, root: Path = SOURCES,
                    workers: int | None = None, progress: Callable[[str], None] | None = None,
                    python: str | None = None) -> list[Path]:
    """Compile ``kernels`` (default: all under ``root``) in parallel; their twins, in
    ``kernels``' order.

    The largest sources start first (:func:`source_size`), so that the longest compile
    does not begin last while the other workers have run out of work.  Every failure is
    reported, together, in one :class:`KernelCompileError`.  ``progress`` is given a
    line as each kernel starts compiling and as it is ready (with its compile time, or
    that its twin was cached): a wheel build prints them, since a compile takes
    minutes.  ``python``: as for :func:`compile_kernel`.
    """
    kernels = find_kernels(root) if kernels is None else kernels
    if not kernels:
        return []
    workers = workers or min(len(kernels), os.cpu_count() or 1)
    lock = threading.Lock()

    def report(line: str) -> None:
        with lock:                        # one line at a time from the compiling threads
            progress(line)

    def compile_one(kernel: Kernel) -> Path:
        if progress is None:
            return compile_kernel(kernel, root, python)
        if kernel.twin.is_file():
            twin = compile_kernel(kernel, root, python)
            report(f"{kernel.name(root)}: compiled twin cached ({twin.name})")
            return twin
        report(f"{kernel.name(root)}: compiling")
        start = time.perf_counter()
        twin = compile_kernel(kernel, root, python)
        report(f"{kernel.name(root)}: compiled in {time.perf_counter() - start:.1f} s ({twin.name})")
        return twin

    with ThreadPoolExecutor(max_workers=workers) as pool:
        started = {k: pool.submit(compile_one, k) for k in sorted(kernels, key=source_size, reverse=True)}
    futures = [started[k] for k in kernels]
    twins, failures = [], []
    for future in futures:
        try:
            twins.append(future.result())
        except KernelCompileError as error:
            failures.append(error)
    if failures:
        raise KernelCompileError("\n\n".join(str(f) for f in failures),
                                 timed_out=any(f.timed_out for f in failures))
    return twins


def compiling_enabled() -> bool:
    """False when ``SUBJUGATOR_KERNELS=python`` asks for builds without compiled kernels."""
    return kernel_choice() != "python"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m subjugator.build.kernels", description=__doc__.split("\n")[0])
    parser.add_argument("--list", action="store_true", help="list the kernels and their twins, compile nothing")
    parser.add_argument("--root", default=str(SOURCES), help="package tree to search (default: fmus/)")
    args = parser.parse_args(argv)
    root = Path(args.root)
    kernels = find_kernels(root)
    if args.list:
        for kernel in kernels:
            state = "compiled" if kernel.twin.is_file() else "not compiled"
            print(f"{kernel.name(root)}: {kernel.twin.name} ({state})")
        return 0
    start = time.perf_counter()
    try:
        twins = compile_kernels(kernels, root, progress=lambda line: print(line, flush=True))
    except KernelCompileError as error:
        print(error, file=sys.stderr)
        return 1
    for twin in twins:
        print(twin.relative_to(root.resolve().parent) if twin.is_relative_to(root.resolve().parent) else twin)
    print(f"{len(twins)} kernel(s) ready in {time.perf_counter() - start:.1f} s ({compiled.EXT_SUFFIX})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
