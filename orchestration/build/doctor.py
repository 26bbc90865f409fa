"""`subjugator doctor`: what this installation runs with, in a few lines: which kernels
are compiled for this interpreter and which are not (and why: the last line of the
compile log), the FMUs' build state (orchestration/build/record.py), and the versions of
the toolkit and of what it stands on.  A user whose runs are slow, or who reports a bug,
can paste it."""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from subjugator.paths import DATA_ROOT, FMU_DIRECTORY, IN_CHECKOUT, REPO

#: The packages whose versions are reported (distribution names), the optional ones last.
PACKAGES = ("fmpy", "pythonfmu", "numpy", "pythran", "pyarrow", "matplotlib", "dask", "pandas")


def _version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(name)
    except PackageNotFoundError:
        return "not installed"


def kernel_lines(log_directory: Path | None = None) -> tuple[list[str], bool]:
    """One line per kernel: compiled (its twin), or not and why; and whether all are compiled."""
    from subjugator.fmus.common import compiled
    from subjugator.build.kernels import compile_log, find_kernels, last_log_line
    kernels = find_kernels()
    lines, ok = [f"kernels for this interpreter ({compiled.EXT_SUFFIX}):"], True
    for kernel in kernels:
        name = kernel.name()
        if kernel.twin.is_file():
            lines.append(f"  {name}: compiled ({kernel.twin.name})")
            continue
        ok = False
        why = last_log_line(name, log_directory)
        lines.append(f"  {name}: not compiled: {why} (log: {compile_log(name, log_directory)})" if why else
                     f"  {name}: not compiled: no compile was tried for this interpreter (subjugator build)")
    choice = os.environ.get(compiled.ENVIRONMENT_VARIABLE)
    if choice:
        lines.append(f"  {compiled.ENVIRONMENT_VARIABLE}={choice}")
    return lines, ok


def fmu_line(directory: Path = FMU_DIRECTORY) -> tuple[str, bool]:
    """The FMUs' build state in one line, and whether it is all well."""
    from subjugator.build.record import read_record
    from subjugator.catalog import FMU_SOURCES
    present = sorted(p.name for p in Path(directory).glob("*.fmu"))
    expected = sorted(s.file_name for s in FMU_SOURCES)
    missing = [name for name in expected if name not in present]
    head = f"FMUs in {directory}: {len(present)} built"
    if not present:
        return f"{head}: none (subjugator build builds them)", False
    if missing:
        head += f", missing {', '.join(missing)}"
    record = read_record(directory)
    if record is None:
        return f"{head}; no build record (built by an earlier version, or by hand)", not missing
    if record.python_kernels:
        return (f"{head} on {record.built_at} with Python kernels (slower, same results): {record.reason}"
                f"{'; the compile was stopped at its timeout' if record.timed_out else ''}"), False
    return f"{head} on {record.built_at} with compiled kernels ({record.interpreter})", not missing


def report(fmu_directory: Path = FMU_DIRECTORY, log_directory: Path | None = None) -> tuple[list[str], bool]:
    """The doctor's lines, and whether nothing needs the user's attention."""
    from subjugator.reports.provenance import git_commit, git_dirty, toolkit_version
    where = (f"checkout {REPO} (git {git_commit() or 'unknown'}{', modified' if git_dirty() else ''})"
             if IN_CHECKOUT else f"installed, data folder {DATA_ROOT}")
    compiler = os.environ.get("CXX") or next((c for c in ("g++", "clang++") if shutil.which(c)), None)
    lines = [f"subjugator-fmi {toolkit_version() or '(not installed)'}, {where}",
             f"python {sys.version.split()[0]} ({sys.executable})",
             "versions: " + ", ".join(f"{name} {_version(name)}" for name in PACKAGES),
             f"C++ compiler for the kernels: {shutil.which(compiler) or compiler if compiler else 'none found'}"]
    kernels, kernels_ok = kernel_lines(log_directory)
    fmus, fmus_ok = fmu_line(fmu_directory)
    return lines + kernels + [fmus], kernels_ok and fmus_ok
