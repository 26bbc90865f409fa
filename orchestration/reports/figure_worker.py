"""A run's figures drawn in a process of their own, while the run goes on.

Drawing the seven figures costs about as much CPU as the 300 s run itself, most of it
matplotlib's own (importing it, making and drawing ticks and text), so `subjugator
run` does not draw them after the run but beside it, on another core:

* the figure process (orchestration/reports/figure_process.py) starts when the run
  starts, imports matplotlib and draws one small figure to load its fonts while the
  models step (a run paced to the wall clock starts it only after its last step, so
  that no figure takes a core from a deadline);
* once the run passes the transient window (25 s), the window's rows go to it, and it
  draws Figures 4-6 and the heading figure while the run goes on;
* after the run, the whole run's rows go to it for the path, the tracking error and
  Figure 7, while this process writes the time series and the metrics.

The process keeps the figures in memory and writes them only when told the run
succeeded (a failed run leaves no figures), then answers with the files it wrote or
the one line of its failure.  `finish` waits for that answer, so the command never
exits before its figures are on disk.
"""
from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np

from subjugator.engine.execution import Execution, Observer
from subjugator.engine.observers import Recorder
from subjugator.engine.result import RunResult
from subjugator.reports import figure_process
from subjugator.reports.files import FIGURE_FILES, TRANSIENT_FIGURES, TRANSIENT_WINDOW_S

#: Rows past the window's end before its figures are sent (the window is the rows up
#: to 25 s plus 1e-9, as the figures cut it).
_WINDOW_SLACK_S = 1e-9


class FigureError(RuntimeError):
    """The figure worker failed: its own line, or how it ended."""


class FigureWorker(Observer):
    """The figures of one run, drawn by a worker process (see the module's docstring).

    ``start`` it as early as possible, ``watch`` the simulation before its ``prepare``,
    then ``finish`` with the result, or ``cancel``: a failed run leaves no figures."""

    def __init__(self, directory: Path, command: str, files: tuple[str, ...] = FIGURE_FILES) -> None:
        self.directory, self.command, self.files = Path(directory), command, files
        self.recorder: Recorder | None = None
        self._process: subprocess.Popen | figure_process.ForkedProcess | None = None
        self._outbox: queue.Queue = queue.Queue()
        self._writer: threading.Thread | None = None
        self._columns: list[str] = []
        self._window_sent = not any(f in TRANSIENT_FIGURES for f in files)

    def start(self) -> None:
        """Start the worker (it imports matplotlib while the run steps): forked from
        this process where it can be, else a new interpreter."""
        if figure_process.can_fork():
            self._process = figure_process.ForkedProcess()
        else:
            root = str(Path(__file__).resolve().parents[2])
            env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])]))
            self._process = subprocess.Popen([sys.executable, "-m", figure_process.__name__],
                                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                             env=env)
        self._writer = threading.Thread(target=self._write, name="figure-rows", daemon=True)
        self._writer.start()

    def watch(self, simulation) -> None:
        """Observe ``simulation`` (a Simulation, before its prepare), reading the rows its
        recorder keeps."""
        self.recorder = simulation.recorder
        simulation.observers.append(self)

    def _write(self) -> None:
        """Feed the worker's stdin from the outbox (a pipe write blocks while the worker
        is still importing; the run must not wait for it)."""
        stdin = self._process.stdin
        try:
            while (message := self._outbox.get()) is not None:
                figure_process.send(stdin, *message)
        except (BrokenPipeError, OSError):
            pass                                   # the worker ended: finish reports how
        finally:
            try:
                stdin.close()
            except OSError:
                pass

    def _draw(self, files: tuple[str, ...], data: np.ndarray) -> None:
        if files:
            self._outbox.put(({"files": files, "columns": self._columns, "command": self.command}, data))

    def started(self, execution: Execution) -> None:
        self._columns = list(execution.columns)

    def step_complete(self, k: int, t: float) -> None:
        """Once the run has passed the transient window, send its rows for its figures."""
        if not self._window_sent and t > TRANSIENT_WINDOW_S + _WINDOW_SLACK_S and self._process is not None:
            self._window_sent = True
            self._draw(tuple(f for f in self.files if f in TRANSIENT_FIGURES), self.recorder.data[:k + 1].copy())

    def draw(self, result: RunResult) -> None:
        """Send the whole (successful) run for the figures still to draw, and tell the
        worker to write them all once drawn (starting it if not yet started); returns at once."""
        if self._process is None:
            self.start()
        self._columns = list(result.columns)
        rest = tuple(f for f in self.files if f not in TRANSIENT_FIGURES or not self._window_sent)
        self._draw(rest, result.data)
        self._outbox.put(({"write": str(self.directory)}, None))
        self._outbox.put(None)

    def finish(self) -> list[Path]:
        """Wait for the worker after ``draw``: the files written, or FigureError."""
        output = self._process.stdout.read().decode("utf-8", "replace")
        code = self._process.wait()
        self._writer.join()
        self._process.stdout.close()
        self._process = None
        lines = output.strip().splitlines()
        try:
            answer = json.loads(lines[-1]) if lines else {}
        except json.JSONDecodeError:
            answer = {}
        if code == 0 and "written" in answer:
            return [Path(p) for p in answer["written"]]
        reason = answer.get("error") or (lines[-1] if lines else f"the figure process ended with exit code {code}")
        raise FigureError(f"the figures: {reason}")

    def cancel(self) -> None:
        """End the worker without writing anything (the run failed or was interrupted)."""
        if self._process is None:
            return
        self._outbox.put(None)
        self._process.kill()
        self._process.wait()
        self._process.stdout.close()
        if self._writer is not None:
            self._writer.join()
        self._process = None

