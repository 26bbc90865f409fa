"""Running the command line in a fresh process, as a user would.

pythonfmu FMUs do not unload cleanly, so every simulation in the tests runs
in its own process.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path
from orchestration.paths import REPO
from orchestration.process import subjugator_command


def subjugator(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run ``subjugator ARGS`` from the repository root and capture its output."""
    return subprocess.run(subjugator_command(*args), cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def run_metrics(out: Path, *args: str) -> dict:
    """``subjugator run --no-plots --out OUT ARGS``; fails the test on a non-zero exit."""
    done = subjugator("run", "--no-plots", "--out", str(out), *args)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "metrics.json").read_text())


#: What glibc prints when pythonfmu 0.7.0 corrupts the heap while its C++
#: static destructors finalise the embedded interpreter at process exit
#: (valgrind: invalid read in finalizePythonInterpreter; docs/c_hosts.md).
#: Our own commands leave with os._exit; fmpy's command line cannot.
#: Which of glibc's malloc_printerr lines appears depends on the heap's layout
#: (the shim of orchestration/build/fmus.py changed it: "free(): corrupted unsorted
#: chunks" appeared once in a clean clone's run, 2026-12-15).
PYTHONFMU_EXIT_ABORT = ("corrupted double-linked list", "double free or corruption",
                        "free(): invalid pointer", "malloc(): unsorted double linked list corrupted",
                        "free(): corrupted unsorted chunks")


def assert_fmpy_finished(done: subprocess.CompletedProcess, output: Path) -> None:
    """fmpy's command line succeeded: exit 0, or the known exit-time abort of
    pythonfmu *after* the simulation wrote its whole result (SIGABRT with only
    glibc's heap message on stderr).  Any other failure fails the test."""
    if done.returncode == 0:
        return
    stderr = done.stderr.strip()
    known = done.returncode == -6 and stderr in PYTHONFMU_EXIT_ABORT
    assert known and output.is_file(), f"fmpy failed ({done.returncode}): {done.stdout}{done.stderr}"


def rk4_step(derivative, state, dt: float):
    """One classical fourth-order Runge-Kutta step of X_dot = derivative(X): the tests'
    own integrator, independent of the kernel's (fmus/common/rigid_body_kernel.rk4_steps)."""
    k1 = derivative(state)
    k2 = derivative(state + 0.5 * dt * k1)
    k3 = derivative(state + 0.5 * dt * k2)
    k4 = derivative(state + dt * k3)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
