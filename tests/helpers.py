"""Running the command line in a fresh process, as a user would.

An FMU's Python module is imported once per process and stays loaded until
the process ends (FMI has no unload; our wrapper neither re-imports it nor
finalises Python: docs/c_hosts.md), so every simulation in the tests runs in
its own process.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

from subjugator.external.servers import NODE_DOMAIN, hil_board, ros2_node  # noqa: F401 (the tests' names)
from subjugator.paths import REPO
from subjugator.process import ABORT_TEXT, abort_text, subjugator_command  # noqa: F401


#: The tests compare runs row by row and byte for byte: a ``run`` they start writes its
#: time series at every step as CSV unless the test gives --format or --output-interval.
FULL_RATE_CSV = ("--format", "csv", "--output-interval", "0")
FULL_RATE_CSV_RUN = ("run", *FULL_RATE_CSV)


def with_full_rate_csv(args: tuple[str, ...] | list[str]) -> list[str]:
    """``run`` arguments that write the full-rate CSV the tests read, where not given otherwise."""
    args = list(args)
    if args[:1] != ["run"]:
        return args
    for option, value in zip(FULL_RATE_CSV[::2], FULL_RATE_CSV[1::2]):
        if option not in args:
            args += [option, value]
    return args


def subjugator(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run ``subjugator ARGS`` from the repository root and capture its output."""
    return subprocess.run(subjugator_command(*with_full_rate_csv(args)), cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def run_metrics(out: Path, *args: str) -> dict:
    """``subjugator run --no-plots --out OUT ARGS``; fails the test on a non-zero exit."""
    done = subjugator("run", "--no-plots", "--out", str(out), *args)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "metrics.json").read_text())


def assert_fmpy_finished(done: subprocess.CompletedProcess, output: Path) -> None:
    """fmpy's command line succeeded: exit 0, no crash or abort text on stderr, and the
    result file written.  Any other outcome fails the test."""
    assert done.returncode == 0 and not abort_text(done.stderr) and output.is_file(), \
        f"fmpy failed ({done.returncode}): {done.stdout}{done.stderr}"


def rk4_step(derivative, state, dt: float):
    """One classical fourth-order Runge-Kutta step of X_dot = derivative(X): the tests'
    own integrator, independent of the kernel's (fmus/common/rigid_body_kernel.rk4_steps)."""
    k1 = derivative(state)
    k2 = derivative(state + 0.5 * dt * k1)
    k3 = derivative(state + 0.5 * dt * k2)
    k4 = derivative(state + dt * k3)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


