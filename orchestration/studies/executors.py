"""Running a sweep's planned runs: each in a fresh process, on local worker threads
or on a Dask cluster.  A run never raises: a failure is an outcome with its reason."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time as clock
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.paths import REPO
from orchestration.process import single_threaded_environment

from .grid import RunSpec
from .run_summary import summarise_run

#: The metrics of metrics.json that the table keeps (then run_summary's own).
RUN_METRICS = ("iae_m_s", "itae_m_s2", "settling_time_s", "final_position_error_m",
               "max_abs_thrust_N", "thrust_total_variation_N_per_s", "ekf_xy_error_rms_m",
               "ekf_xy_error_max_m", "steps", "settling_time_velocity_s", "settling_time_heading_s",
               "settling_time_heading_10deg_s", "settling_time_combined_s",
               "max_position_error_after_settling_m", "thrust_total_variation_whole_run_N_per_s",
               "motor_reversals_whole_run", "motor_reversals_after_settling", "saturation_time_max_s")


@dataclass
class RunOutcome:
    index: int
    run_id: str
    status: str                       # "ok" or "failed"
    reason: str
    metrics: dict = field(default_factory=dict)
    wall_time_s: float = 0.0


def _failure_reason(run_dir: Path, stderr: str, code: int) -> str:
    """The run's own error (metrics.json), else the last line it printed, without paths."""
    reason = ""
    metrics_file = run_dir / "metrics.json"
    if metrics_file.is_file():
        reason = str(json.loads(metrics_file.read_text()).get("error") or "")
    if not reason:
        lines = [line for line in stderr.strip().splitlines() if line.strip()]
        reason = lines[-1] if lines else f"exit code {code}"
    return " ".join(reason.replace(str(run_dir), "<run>").split())


def execute(spec: RunSpec) -> RunOutcome:
    """One run: its process, then its metrics.  Never raises: a failure is an outcome."""
    run_dir = Path(spec.run_dir)
    start = clock.perf_counter()
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        done = subprocess.run(list(spec.command), cwd=REPO, capture_output=True, text=True,
                              env=single_threaded_environment())
        (run_dir / "stderr.txt").write_text(done.stderr, encoding="utf-8")
        metrics: dict = {}
        metrics_file = run_dir / "metrics.json"
        if metrics_file.is_file():
            recorded = json.loads(metrics_file.read_text())
            metrics = {k: recorded.get(k) for k in RUN_METRICS}
        metrics.update(summarise_run(run_dir, spec.keep_timeseries))
        wall = clock.perf_counter() - start
        if done.returncode != 0:
            return RunOutcome(spec.index, spec.run_id, "failed",
                              _failure_reason(run_dir, done.stderr, done.returncode), metrics, wall)
        return RunOutcome(spec.index, spec.run_id, "ok", "", metrics, wall)
    except Exception as error:  # a broken run must not stop the sweep
        return RunOutcome(spec.index, spec.run_id, "failed", f"{type(error).__name__}: {error}", {},
                          clock.perf_counter() - start)


class Progress:
    """A plain-text progress line on stderr: done, running, failed, ETA."""

    def __init__(self, total: int, stream=sys.stderr) -> None:
        self.total, self.stream = total, stream
        self.done = self.failed = self.running = 0
        self.start = clock.perf_counter()
        self.lock = threading.Lock()
        self.interactive = hasattr(stream, "isatty") and stream.isatty()

    def started(self) -> None:
        with self.lock:
            self.running += 1
            self._show()

    def finished(self, outcome: RunOutcome, running: int | None = None) -> None:
        with self.lock:
            self.done += 1
            self.failed += outcome.status != "ok"
            self.running = max(0, self.running - 1) if running is None else running
            self._show(outcome)

    def _show(self, outcome: RunOutcome | None = None) -> None:
        elapsed = clock.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done else math.nan
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        line = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} done, "
                f"{self.running} running, {self.failed} failed, "
                f"ETA {'?' if math.isnan(eta) else _duration(eta)}")
        if self.interactive:
            self.stream.write("\r" + line + ("\n" if self.done == self.total else ""))
        elif outcome is not None:
            note = "" if outcome.status == "ok" else f" ({outcome.run_id} failed: {outcome.reason})"
            self.stream.write(line + note + "\n")
        self.stream.flush()


def _duration(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes}m{secs:02d}s" if minutes else f"{secs}s"


def run_local(specs: list[RunSpec], workers: int, progress: Progress) -> list[RunOutcome]:
    def task(spec: RunSpec) -> RunOutcome:
        progress.started()
        return execute(spec)

    outcomes = []
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for future in as_completed([pool.submit(task, s) for s in specs]):
            outcome = future.result()
            progress.finished(outcome)
            outcomes.append(outcome)
    return outcomes


def run_dask(specs: list[RunSpec], scheduler: str, progress: Progress) -> list[RunOutcome]:
    from distributed import Client, as_completed as dask_completed

    with Client(scheduler) as client:
        slots = sum(client.nthreads().values()) or 1
        progress.running = min(slots, len(specs))
        futures = client.map(execute, specs, pure=False)
        outcomes = []
        for future in dask_completed(futures):
            outcome = future.result()
            outcomes.append(outcome)
            progress.finished(outcome, running=min(slots, len(specs) - len(outcomes)))
    return outcomes


