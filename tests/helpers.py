"""Running the command line in a fresh process, as a user would.

An FMU's Python module is imported once per process and stays loaded until
the process ends (FMI has no unload; our wrapper neither re-imports it nor
finalises Python: docs/c_hosts.md), so every simulation in the tests runs in
its own process.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import subprocess
from pathlib import Path
from typing import Iterator
from subjugator.paths import REPO
from subjugator.process import subjugator_command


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


def assert_fmpy_finished(done: subprocess.CompletedProcess, output: Path) -> None:
    """fmpy's command line succeeded: exit 0, no crash or abort text on stderr, and the
    result file written.  Any other outcome fails the test."""
    assert done.returncode == 0 and not abort_text(done.stderr) and output.is_file(), \
        f"fmpy failed ({done.returncode}): {done.stdout}{done.stderr}"


@contextlib.contextmanager
def hil_board() -> Iterator[int]:
    """`subjugator hil-serve` on a free loopback port, standing in for the HIL board;
    yields the port and stops the board afterwards."""
    server = subprocess.Popen(subjugator_command("hil-serve", "--port", "0"), cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline()
        found = re.search(r"udp://127\.0\.0\.1:(\d+)", line)
        if not found:
            server.kill()
            raise AssertionError(f"hil-serve did not say where it listens: {line!r} {server.stderr.read()[-2000:]}")
        yield int(found.group(1))
    finally:
        server.kill()
        server.wait(timeout=10)


def rk4_step(derivative, state, dt: float):
    """One classical fourth-order Runge-Kutta step of X_dot = derivative(X): the tests'
    own integrator, independent of the kernel's (fmus/common/rigid_body_kernel.rk4_steps)."""
    k1 = derivative(state)
    k2 = derivative(state + 0.5 * dt * k1)
    k3 = derivative(state + 0.5 * dt * k2)
    k4 = derivative(state + dt * k3)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


#: The stand-in ROS 2 node's DDS domain: one per test process, so that two checkouts
#: testing at once do not answer each other.
NODE_DOMAIN = 40 + os.getpid() % 150


@contextlib.contextmanager
def ros2_node() -> Iterator[int]:
    """`subjugator ros2-serve` on the loopback, standing in for the ROS 2 controller node;
    yields its DDS domain.  The processes started meanwhile inherit CYCLONEDDS_URI, the
    loopback configuration."""
    from subjugator.fmus.common.ros2_link import LOOPBACK_CONFIG
    saved = os.environ.get("CYCLONEDDS_URI")
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_CONFIG
    server = subprocess.Popen(subjugator_command("ros2-serve", "--domain-id", str(NODE_DOMAIN)), cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline()
        assert f"DDS domain {NODE_DOMAIN}" in line, f"ros2-serve did not start: {line!r}"
        yield NODE_DOMAIN
    finally:
        server.kill()
        server.wait(timeout=10)
        if saved is None:
            os.environ.pop("CYCLONEDDS_URI", None)
        else:
            os.environ["CYCLONEDDS_URI"] = saved
