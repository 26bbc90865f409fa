"""Starting the command line in a fresh process.

A run that must not share a process with another (the paper's two runs,
the tests' and benchmarks' measurements, a third-party FMU built with
pythonfmu's own binary, which does not unload cleanly) is a new
``python -m subjugator.cli``.  A sweep's runs share reusable run
processes instead (orchestration/studies/pool.py).
"""
from __future__ import annotations

import os
import subprocess
import sys
from typing import Sequence

from .paths import REPO


#: What glibc and CPython print when a process dies of heap corruption, a crash or a
#: fatal error.  pythonfmu 0.7.0's binary finalised its interpreter twice at process
#: exit (valgrind: invalid read in finalizePythonInterpreter) and glibc then aborted
#: some runs after a complete result ("corrupted double-linked list", "free():
#: corrupted unsorted chunks", ...; docs/c_hosts.md).  Our wrapper
#: (orchestration/build/native) runs nothing at exit, so none of this is acceptable.
ABORT_TEXT = ("corrupted", "double free", "free(): ", "malloc(): ", "munmap_chunk()",
              "Fatal Python error", "Segmentation fault", "Aborted", "core dumped")


def abort_text(stderr: str) -> list[str]:
    """The lines of ``stderr`` that say the process crashed or aborted."""
    return [line for line in stderr.splitlines() if any(text in line for text in ABORT_TEXT)]


def subjugator_command(*args: str) -> list[str]:
    """The argument vector of ``subjugator ARGS`` with this interpreter."""
    return [sys.executable, "-m", "subjugator.cli", *args]


def single_threaded_environment() -> dict[str, str]:
    """This environment with one BLAS thread unless the user says otherwise: runs
    in parallel are parallel across processes, and their matrices are 12 x 12."""
    env = dict(os.environ)
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(name, "1")
    return env


def run_subjugator(args: Sequence[str], *, timeout: float | None = None,
                   env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """``subjugator ARGS`` from the checkout in a fresh process, its output captured as text."""
    return subprocess.run(subjugator_command(*args), cwd=REPO, capture_output=True, text=True,
                          timeout=timeout, env=env)
