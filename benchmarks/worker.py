"""One measurement in a fresh process, printed as one JSON line on stdout.

Every simulation runs in its own process: pythonfmu FMUs loaded and freed
several times in one process can crash it at exit, and a fresh process
also keeps one measurement's caches and garbage from the next one's.

    python -m benchmarks.worker MODE [--fmu-dir DIR] [--stop-time T] [--system FILE]

MODE is one of
  master        the scenario through the fmpy master (CoSimulation), untouched
  inprocess     the same models as in-process units of the same loop (orchestration/engine/inprocess.py)
  setup         read the system file, load, instantiate and initialise every FMU
                (the time until the master is ready for its first step)
  master-timed  the master run with its units wrapped in timers (orchestration/engine/timing.py)
  inprocess-timed  the in-process loop with the same timers
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from subjugator.catalog import default_fmu
from subjugator.engine import CoSimulation, InProcessSimulation, Observer
from subjugator.engine.timing import StepTiming
from subjugator.paths import PAPER_SYSTEM
from subjugator.project_fmus import project_model_class
from subjugator.ssp import read_ssd


def _replacements(fmu_dir: str | None) -> dict[str, Path]:
    if not fmu_dir:
        return {}
    return {role: default_fmu(role, Path(fmu_dir)) for role in ("guidance", "controller", "plant", "estimator")}


def _run(mode: str, fmu_dir: str | None, stop_time: float | None, system_file: str | None = None) -> dict:
    if mode == "setup":
        return _setup(fmu_dir)
    system = read_ssd(system_file or PAPER_SYSTEM)
    cpu = time.process_time()
    timing = StepTiming() if mode.endswith("-timed") else None
    loop_clock = _LoopClock()
    observers = [loop_clock] + ([timing] if timing else [])
    if mode.startswith("master"):
        simulation = CoSimulation(system, stop_time=stop_time, replacements=_replacements(fmu_dir),
                                  observers=observers)
    else:
        simulation = InProcessSimulation(system, stop_time=stop_time, observers=observers,
                                         model_classes=project_model_class)
    execution = simulation.prepare()
    if timing:
        execution.units = timing.wrap(execution.units)
    report = execution.run()
    out = {"mode": mode, "ok": report.error is None, "error": None if report.error is None else str(report.error),
           "steps": report.steps, "wall_s": report.wall_time_s, "cpu_s": time.process_time() - cpu}
    out.update(setup_s=simulation.stopwatch.setup_time_s, loop_s=simulation.stopwatch.loop_time_s,
               loop_cpu_s=loop_clock.cpu_s)
    if timing:
        out.update(timing.summary())
    return out


class _LoopClock(Observer):
    """The CPU time of the stepping loop alone (first step to the end of the last)."""

    cpu_s = float("nan")

    def started(self, execution) -> None:
        self._start = time.process_time()

    def finished(self, execution, error) -> None:
        if hasattr(self, "_start"):
            self.cpu_s = time.process_time() - self._start


class _Ready(Observer):
    """Notes the moment the run is ready for its first step."""

    def started(self, execution) -> None:
        self.at = time.perf_counter()


def _setup(fmu_dir: str | None) -> dict:
    """Time to the first step: system file, unzip and load, instantiate, initialise, wire;
    the run is one step long."""
    start = time.perf_counter()
    system = read_ssd(PAPER_SYSTEM)
    ready = _Ready()
    result = CoSimulation(system, stop_time=system.start_time + system.step_size,
                          replacements=_replacements(fmu_dir), observers=[ready]).run()
    return {"mode": "setup", "ok": result.ok, "error": None if result.ok else str(result.error),
            "setup_s": ready.at - start if hasattr(ready, "at") else float("nan")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mode", choices=("master", "inprocess", "setup", "master-timed", "inprocess-timed"))
    parser.add_argument("--fmu-dir", default=None, help="take the four FMUs from here instead of the system file's")
    parser.add_argument("--stop-time", type=float, default=None)
    parser.add_argument("--system", default=None, help="another system file (master modes; default the paper's)")
    args = parser.parse_args(argv)
    print(json.dumps(_run(args.mode, args.fmu_dir, args.stop_time, args.system)), flush=True)
    return 0


if __name__ == "__main__":
    code = main()
    # Leave without interpreter teardown: pythonfmu's embedded slaves can crash
    # a process at exit (see the brief's pitfalls), after the result is out.
    sys.stderr.flush()
    os._exit(code)
