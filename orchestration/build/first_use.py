"""An installed toolkit builds its FMUs and writes its system files on first use, into
the user's data folder (subjugator.paths.DATA_ROOT); a checkout is built by
``make build`` and is left alone.

When the kernels do not compile, the FMUs are built with Python kernels (same results,
slower) and the build record says so (orchestration/build/record.py).  That fallback is
never silent and never permanent: every run warns in one line while the FMUs carry
Python kernels that were not asked for, and an installed toolkit tries the compile again
at each run (unless the last try was stopped at its timeout, which would cost the run
minutes: then `subjugator build` tries again), rebuilding the FMUs once it succeeds.
"""
from __future__ import annotations

import sys

from subjugator.build.record import BuildRecord, read_record
from subjugator.paths import FMU_DIRECTORY, IN_CHECKOUT, SYSTEMS_DIRECTORY

STAMP = FMU_DIRECTORY / ".built-stamp"


def ensure_built() -> None:
    """Build the FMUs and the system files if this installation has not yet; retry a
    kernel compile that failed before; warn while the FMUs run Python kernels."""
    record = read_record(FMU_DIRECTORY)
    if not IN_CHECKOUT:
        if record is None and not (FMU_DIRECTORY / STAMP.name).is_file():
            record = _first_build()
        elif record is not None and _retry_wanted(record):
            record = _retry(record)
    if record is not None and record.python_kernels and _compiled_wanted():
        say(f"warning: the FMUs in {FMU_DIRECTORY} run Python kernels (same results, slower): "
            f"{record.reason}; subjugator build compiles them, subjugator doctor says more")


def say(text: str) -> None:
    print(f"subjugator: {text}", file=sys.stderr, flush=True)


def _compiled_wanted() -> bool:
    from subjugator.build.kernels import compiling_enabled
    return compiling_enabled()


def _retry_wanted(record: BuildRecord) -> bool:
    return record.python_kernels and not record.requested and not record.timed_out and _compiled_wanted()


def _build(compile_kernels: bool | None = None, fallback=None) -> BuildRecord:
    from subjugator import catalog
    from subjugator.build.fmus import build_all
    build_all(FMU_DIRECTORY, sources=catalog.FMU_SOURCES, compile_kernels=compile_kernels, progress=True,
              fallback=fallback)
    return read_record(FMU_DIRECTORY)


def _first_build() -> BuildRecord:
    from subjugator import catalog
    from subjugator.build.kernels import KernelCompileError, compiling_enabled, find_kernels
    from subjugator.systems import write_system_files
    missing = [k for k in find_kernels() if not k.twin.is_file()] if compiling_enabled() else []
    compiling = f" (compiling {len(missing)} model kernels takes a few minutes, once)" if missing else ""
    say(f"first use: building the {len(catalog.FMU_SOURCES)} FMUs into {FMU_DIRECTORY}{compiling}")
    try:
        record = _build()
    except KernelCompileError as error:
        say(f"the kernels did not compile ({str(error).splitlines()[0]}); building FMUs that "
            f"run them as Python (slower, same results)")
        record = _build(compile_kernels=False, fallback=error)
    write_system_files(SYSTEMS_DIRECTORY)
    (FMU_DIRECTORY / STAMP.name).write_text("built\n", encoding="utf-8")
    return record


def _retry(record: BuildRecord) -> BuildRecord:
    """Compile the kernels again; with all of them compiled, rebuild the FMUs with them."""
    from subjugator.build.fmus import fallback_reason
    from subjugator.build.kernels import KernelCompileError, compile_kernels
    say("compiling the kernels again, which the last build could not (a few minutes if it works)")
    try:
        compile_kernels()
    except KernelCompileError as error:
        from subjugator.build.record import PYTHON, record_path, write_record
        if record_path(FMU_DIRECTORY).is_file():
            return write_record(FMU_DIRECTORY, PYTHON, sorted(FMU_DIRECTORY.glob("*.fmu")),
                                reason=fallback_reason(error), timed_out=error.timed_out)
        return record
    say("the kernels compiled; rebuilding the FMUs with them")
    return _build(compile_kernels=True)
