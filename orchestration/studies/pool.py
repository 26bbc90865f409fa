"""Reusable run processes.  Each is a ``python -m subjugator.studies.pool`` that runs
one task after the other in its own interpreter (the FMUs loaded, freed and loaded
again), so a sweep pays Python's and the master's start-up once per worker, not once
per run, and unzips each FMU once per process (fmu_instance.keep_unzipped).

Runs stay isolated: a run that kills its process (a crash in an FMU's native code,
``os._exit``) takes only that process down; its run is a failure naming the cause
and the next run gets a fresh process.  A process is also replaced before a run that
needs another FMU under a model identifier it has already loaded (an FMU's Python
modules are imported once per process), and after ``runs_per_process`` runs if
given (1: a fresh process for every run, as before).

Protocol: pickles with an 8-byte length, tasks on the child's stdin, reports on
its original stdout; everything the child prints goes to its output file, which
becomes the run's ``output``.  Children live in their own session, so a Ctrl-C
at the terminal reaches the sweep alone, which then ends them.
"""
from __future__ import annotations

import dataclasses
import faulthandler
import os
import pickle
import queue
import signal
import struct
import subprocess
import sys
import threading
from pathlib import Path
from typing import BinaryIO

import subjugator
from subjugator.engine.fmu_instance import keep_unzipped
from subjugator.process import single_threaded_environment

from .runner import RunReport, RunTask, failed, perform, perform_ensemble

HEADER = struct.Struct("!Q")
#: Where this interpreter imported the toolkit from: children import the same code.
IMPORT_ROOT = str(Path(subjugator.__file__).resolve().parent.parent)


def send(stream: BinaryIO, message: object) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(HEADER.pack(len(data)) + data)
    stream.flush()


def receive(stream: BinaryIO) -> object | None:
    """The next message, or None when the other side has gone (EOF)."""
    header = stream.read(HEADER.size)
    if len(header) < HEADER.size:
        return None
    size, = HEADER.unpack(header)
    data = stream.read(size)
    return pickle.loads(data) if len(data) == size else None


def child_environment() -> dict[str, str]:
    env = single_threaded_environment()
    env["PYTHONPATH"] = os.pathsep.join(p for p in (IMPORT_ROOT, env.get("PYTHONPATH")) if p)
    return env


class RunProcess:
    """One child process and what it has loaded; driven by one thread at a time."""

    def __init__(self, workdir: Path, number: int) -> None:
        self.output = workdir / f"output-{number}.txt"
        self.workdir = workdir
        self.process: subprocess.Popen | None = None
        self.loaded: dict[str, str] = {}            # model identifier -> FMU content key
        self.runs = 0

    def _start(self) -> None:
        with open(self.output, "ab") as output:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "subjugator.studies.pool", str(self.output)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=output, cwd=self.workdir,
                env=child_environment(), start_new_session=True)
        self.loaded, self.runs = {}, 0

    def start(self) -> None:
        """Boot the child now, if it is not running, so that its first run does not wait for it."""
        if self.process is None:
            self._start()

    def fits(self, identities: dict[str, str]) -> bool:
        return all(self.loaded.get(name, key) == key for name, key in identities.items())

    def run(self, task: RunTask | list[RunTask], identities: dict[str, str],
            limit: int | None) -> RunReport | list[RunReport]:
        """One task, or a list of them run together as an ensemble (a list of reports back)."""
        if self.process is not None and (not self.fits(identities) or (limit and self.runs >= limit)):
            self.close()
        self.start()
        process = self.process            # close() from another thread may drop self.process
        try:
            send(process.stdin, task)
            report = receive(process.stdout)
        except (OSError, ValueError):     # a broken pipe, or a pipe closed by close()
            report = None
        if report is None:
            if isinstance(task, list):
                died = self._died(task[0], process)
                return [dataclasses.replace(died, index=t.spec.index, run_id=t.spec.run_id) for t in task]
            return self._died(task, process)
        self.loaded.update(identities)
        self.runs += 1
        return report

    def _died(self, task: RunTask, process: subprocess.Popen) -> RunReport:
        code = process.wait()
        if self.process is process:
            self.process = None
        said = self.output.read_text(encoding="utf-8", errors="replace") if self.output.is_file() else ""
        cause = (signal.Signals(-code).name if code < 0 and -code in signal.valid_signals()
                 else f"exit code {code}")
        fatal = next((line for line in said.splitlines() if line.startswith("Fatal Python error")), "")
        return failed(task.spec, f"the run's process died ({cause})" + (f": {fatal}" if fatal else ""),
                      output=said)

    def close(self, kill: bool = False) -> None:
        """End the child: EOF on its stdin (it leaves after its run), or at once with ``kill``."""
        process, self.process = self.process, None
        if process is None:
            return
        if kill:
            process.kill()
        try:
            process.stdin.close()
        except OSError:
            pass
        try:
            process.wait(timeout=None if kill else 30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()


class ProcessPool:
    """Up to ``size`` run processes; ``run`` borrows an idle one (blocking while all
    are busy), so ``size`` threads calling it keep ``size`` runs going."""

    def __init__(self, size: int, workdir: Path, runs_per_process: int | None = None) -> None:
        workdir.mkdir(parents=True, exist_ok=True)
        self.workdir = workdir
        self.limit = runs_per_process
        self.idle: queue.Queue[RunProcess] = queue.Queue()
        self.every = [RunProcess(workdir, n) for n in range(size)]
        for process in self.every:
            self.idle.put(process)
        self.closing = threading.Event()

    def run(self, task: RunTask, identities: dict[str, str]) -> RunReport:
        process = self.idle.get()
        try:
            if self.closing.is_set():
                return self.interrupted(task)
            report = process.run(task, identities, self.limit)
            return self.interrupted(task) if self.closing.is_set() and report.status != "ok" else report
        finally:
            self.idle.put(process)

    def run_ensemble(self, tasks: list[RunTask], identities: dict[str, str]) -> list[RunReport]:
        """``tasks`` stepped together in one run process (runner.perform_ensemble)."""
        process = self.idle.get()
        try:
            if self.closing.is_set():
                return [self.interrupted(t) for t in tasks]
            reports = process.run(tasks, identities, self.limit)
            if self.closing.is_set():
                return [r if r.status == "ok" else self.interrupted(t) for r, t in zip(reports, tasks)]
            return reports
        finally:
            self.idle.put(process)

    def start(self, count: int) -> None:
        """Boot the first ``count`` run processes now (they boot in parallel); the others
        start when a run needs them."""
        for process in self.every[:count]:
            process.start()

    @staticmethod
    def interrupted(task: RunTask) -> RunReport:
        return RunReport(task.spec.index, task.spec.run_id, "interrupted", "not run: the sweep was interrupted")

    def close(self, kill: bool = False) -> None:
        if kill:
            self.closing.set()
        for process in self.every:
            process.close(kill=kill)


def serve(output: Path) -> int:
    """The child: run tasks from stdin until EOF, each report on the original stdout."""
    keep_unzipped(Path.cwd() / f"fmus-{os.getpid()}")   # the next run unzips nothing (in the sweep's scratch)
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)                       # prints (Python's or an FMU's) go to the output file
    faulthandler.enable()               # a crash leaves its Python stack there
    requests = sys.stdin.buffer
    while (task := receive(requests)) is not None:
        os.ftruncate(2, 0)              # the file is opened for appending: each run's own text
        reports = perform_ensemble(task) if isinstance(task, list) else [perform(task)]
        sys.stdout.flush()
        sys.stderr.flush()
        said = output.read_text(encoding="utf-8", errors="replace")
        for report in reports:
            report.output += said
        send(replies, reports if isinstance(task, list) else reports[0])
    return 0


if __name__ == "__main__":
    sys.exit(serve(Path(sys.argv[1])))
