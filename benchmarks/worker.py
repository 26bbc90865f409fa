"""One measurement in a fresh process, printed as one JSON line on stdout.

Every simulation runs in its own process: pythonfmu FMUs loaded and freed
several times in one process can crash it at exit, and a fresh process
also keeps one measurement's caches and garbage from the next one's.

    python -m benchmarks.worker MODE [--fmu-dir DIR] [--stop-time T]

MODE is one of
  master        the scenario through the fmpy master (CoSimulation.run), untouched
  inprocess     the same models stepped in one Python loop (orchestration/inprocess.py)
  setup         read the system file, load, instantiate and initialise every FMU
                (the time until the master is ready for its first step)
  master-timed  the master run with a timer around every doStep and every transfer
  inprocess-timed  the in-process loop with the same timers
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from orchestration.engine.inprocess import InProcessSimulation
from orchestration.engine.cosimulation import CoSimulation
from orchestration.ssp.structure import read_ssd
from orchestration.paths import PAPER_SYSTEM

COMPONENT_FMUS = {"guidance": "SubjugatorGuidance", "controller": "SubjugatorSMC",
                  "plant": "SubjugatorPlant", "estimator": "SubjugatorEKF"}


def _replacements(fmu_dir: str | None) -> dict[str, Path]:
    if not fmu_dir:
        return {}
    return {c: Path(fmu_dir) / f"{m}.fmu" for c, m in COMPONENT_FMUS.items()}


class _StepTimers:
    """Per-component doStep times and the per-step cost of everything around them."""

    def __init__(self, order: list[str]) -> None:
        self.steps: dict[str, list[float]] = {n: [] for n in order}
        self.transfer_per_step: list[float] = []     # get/set of the values between FMUs, per step
        self.record_per_step: list[float] = []
        self._transfer = 0.0
        self.loop_start: float | None = None
        self.loop_end = 0.0

    def summary(self) -> dict:
        steps = len(self.transfer_per_step) - 1      # the first entry is the initial exchange
        loop = self.loop_end - self.loop_start
        stepping = sum(sum(t) for t in self.steps.values())
        return {
            "steps": steps,
            "do_step_median_us": {n: 1e6 * float(np.median(t)) for n, t in self.steps.items()},
            "do_step_mean_us": {n: 1e6 * float(np.mean(t)) for n, t in self.steps.items()},
            "transfer_median_us_per_step": 1e6 * float(np.median(self.transfer_per_step[1:])),
            "record_median_us_per_step": 1e6 * float(np.median(self.record_per_step[1:])),
            "loop_s": loop,
            "loop_minus_do_steps_us_per_step": 1e6 * (loop - stepping) / steps,
        }


def _timed(base: type) -> type:
    """A subclass of the master (or of the in-process loop) that times its hot path."""

    class Timed(base):
        def _step(self, name: str, t: float, h: float) -> None:
            start = time.perf_counter()
            super()._step(name, t, h)
            self.timers.steps[name].append(time.perf_counter() - start)

        def _transfer_inputs(self, name: str) -> None:
            start = time.perf_counter()
            super()._transfer_inputs(name)
            self.timers._transfer += time.perf_counter() - start

        def _read_outputs(self, name: str) -> None:
            start = time.perf_counter()
            super()._read_outputs(name)
            self.timers._transfer += time.perf_counter() - start

        def _record(self, row, t: float) -> None:
            start = time.perf_counter()
            super()._record(row, t)
            end = time.perf_counter()
            timers = self.timers
            timers.record_per_step.append(end - start)
            timers.transfer_per_step.append(timers._transfer)
            timers._transfer = 0.0
            if timers.loop_start is None:
                timers.loop_start = end
            timers.loop_end = end

    return Timed


def _run(mode: str, fmu_dir: str | None, stop_time: float | None) -> dict:
    if mode == "setup":
        return _setup(fmu_dir)
    system = read_ssd(PAPER_SYSTEM)
    cpu = time.process_time()
    if mode in ("master", "master-timed"):
        cls = CoSimulation if mode == "master" else _timed(CoSimulation)
        simulation = cls(system, stop_time=stop_time, replacements=_replacements(fmu_dir))
    else:
        cls = InProcessSimulation if mode == "inprocess" else _timed(InProcessSimulation)
        simulation = cls(system, stop_time=stop_time)
    if mode.endswith("-timed"):
        simulation.timers = _StepTimers(simulation.order)
    result = simulation.run()
    out = {"mode": mode, "ok": result.ok, "error": None if result.ok else str(result.error),
           "steps": result.steps, "wall_s": result.wall_time_s, "cpu_s": time.process_time() - cpu}
    if isinstance(simulation, InProcessSimulation):
        out.update(setup_s=simulation.setup_time_s, loop_s=simulation.loop_time_s)
    if mode.endswith("-timed"):
        out.update(simulation.timers.summary())
    return out


def _setup(fmu_dir: str | None) -> dict:
    """Time to the first step: system file, unzip and load, instantiate, initialise, wire.

    Measured through the master's pacing hook, which run() calls just before
    step 0; the run is one step long."""
    ready: list[float] = []
    start = time.perf_counter()
    system = read_ssd(PAPER_SYSTEM)
    simulation = CoSimulation(system, stop_time=system.start_time + system.step_size,
                              replacements=_replacements(fmu_dir),
                              pacing=lambda k, t: ready.append(time.perf_counter()) or 0.0)
    result = simulation.run()
    return {"mode": "setup", "ok": result.ok, "error": None if result.ok else str(result.error),
            "setup_s": ready[0] - start if ready else float("nan")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mode", choices=("master", "inprocess", "setup", "master-timed", "inprocess-timed"))
    parser.add_argument("--fmu-dir", default=None, help="take the four FMUs from here instead of the system file's")
    parser.add_argument("--stop-time", type=float, default=None)
    args = parser.parse_args(argv)
    print(json.dumps(_run(args.mode, args.fmu_dir, args.stop_time)), flush=True)
    return 0


if __name__ == "__main__":
    code = main()
    # Leave without interpreter teardown: pythonfmu's embedded slaves can crash
    # a process at exit (see the brief's pitfalls), after the result is out.
    sys.stderr.flush()
    os._exit(code)
