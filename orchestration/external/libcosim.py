"""Run a system file in the Open Simulation Platform's libcosim (libcosimpy).

The point is an independent check of our master: the same .ssd (or a .ssp
package of it, see orchestration/ssp/package.py) is loaded by another engine, unmodified,
and the trajectories are compared with ``subjugator run --algorithm jacobi``.
libcosim reads the step size from the file's osp:FixedStepAlgorithm
annotation and applies the inline ssv:ParameterSet of each component; its
fixed-step algorithm is Jacobi (every component steps on the outputs of the
previous communication point).

The result is a RunResult with the same column names as the master's
("time", "<component>.<output>" for every Real output), so the two can be
compared column by column and written with reports.files.write_timeseries.

pythonfmu FMUs do not unload cleanly: a process that ran them may crash
in its final garbage collection.  So run this in a fresh process
(``subjugator libcosim``),
which ends without that teardown once its results are written.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time as clock
from pathlib import Path
from typing import Callable

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.errors import ExperimentError, SystemFileError
from subjugator.process import subjugator_command
from subjugator.ssp import SystemStructure
from subjugator.ssp.package import open_system

#: libcosim counts time in integer nanoseconds.
NANOSECONDS = 1_000_000_000
#: The signals the comparison of the two engines reports (the vehicle's pose and the thrusts).
COMPARED_SIGNALS = ("plant.x", "plant.y", "plant.z", "plant.yaw", "estimator.x", "controller.f_xL")


def _system_of(path: Path) -> SystemStructure:
    """The system structure of an .ssd, or of the SystemStructure.ssd inside an .ssp."""
    with open_system(path) as system:
        return system


def _series(observer, index: int, reference: int, steps: int,
            name: str, integer: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Time points (ns) and samples of steps 0..steps of one variable.

    libcosimpy 0.0.6 trims a sample batch by counting step numbers equal to
    zero, so a batch that starts at step 0 loses its last sample; reading on
    from the first missing step until every step is there is right either way.
    """
    values = np.full(steps + 1, np.nan)
    times = np.zeros(steps + 1, dtype=np.int64)
    seen = np.zeros(steps + 1, dtype=bool)
    start = 0
    while start <= steps:
        read = observer.time_series_integer_samples if integer else observer.time_series_real_samples
        points, numbers, samples = read(index, reference, start, steps + 1 - start)
        if not numbers:
            raise SystemFileError(f"libcosim recorded no sample of {name} at step {start}")
        values[numbers], times[numbers], seen[numbers] = samples, points, True
        start = max(numbers) + 1
    if not seen.all():
        raise SystemFileError(f"libcosim lacks samples of {name} at steps {np.flatnonzero(~seen)[:5]}")
    return times, values


#: Steps libcosim takes between two progress reports (300 s at 10 ms: 60 reports).
STEPS_PER_REPORT = 500


def run_libcosim(path: Path | str, stop_time: float | None = None,
                 signals: list[str] | None = None,
                 progress: Callable[[int, int], None] | None = None) -> RunResult:
    """Run ``path`` (.ssd or .ssp) in libcosim from its start to ``stop_time`` (default: the file's).

    ``signals`` ("component.output") limits what is recorded; by default every
    Real output of every component.  The step size is the one libcosim reads
    from the file.  ``progress(done, total)`` is told the steps taken every
    STEPS_PER_REPORT steps (libcosim steps in chunks then: n steps at once are
    n single steps, so the result is the same).  The FMUs stay in this
    process: see the module docstring.
    """
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)     # its default prints every FMI call
    path = Path(path).resolve()
    system = _system_of(path)
    stop = stop_time if stop_time is not None else system.stop_time
    if not system.step_size:
        raise SystemFileError(f"{path}: no osp:FixedStepAlgorithm baseStepSize: libcosim needs one")
    if stop is None or not stop > system.start_time:
        raise ExperimentError(f"stop time {stop!r} must be after the start time {system.start_time}")
    steps = int(round((stop - system.start_time) / system.step_size))
    wall_start = clock.perf_counter()
    execution = _load(path)
    # The unbuffered observer keeps a bounded number of the newest samples: size the buffer to the run.
    observer = CosimObserver.create_time_series(buffer_size=steps + 1)
    execution.add_observer(observer)
    order = [c.name for c in system.components]
    recorded = _record(execution, observer, order, signals)
    error = None
    if not _step(execution, steps, progress):
        from libcosimpy._internal import get_last_error_message
        error = RuntimeError(f"libcosim stopped at t = {execution.status().current_time / NANOSECONDS:g} s: "
                             f"{get_last_error_message()} (the FMU's own message is in libcosim's log)")
    done = int(round(execution.status().current_time / NANOSECONDS / system.step_size))
    try:
        data = _samples(observer, recorded, done)
    except AssertionError:                    # libcosimpy's word for "no sample recorded"
        if error is None:
            raise SystemFileError(f"libcosim recorded no samples of {path}") from None
        data, done = np.empty((0, len(recorded) + 1)), 0    # it failed before the first sample
    return RunResult(["time"] + [name for name, *_ in recorded], data, order,
                     clock.perf_counter() - wall_start, done, error)


def _step(execution, steps: int, progress: Callable[[int, int], None] | None) -> bool:
    """``steps`` steps of the execution, in chunks when someone follows the progress."""
    if progress is None:
        return execution.step(steps)
    done = 0
    while done < steps:
        chunk = min(STEPS_PER_REPORT, steps - done)
        if not execution.step(chunk):
            return False
        done += chunk
        progress(done, steps)
    return True


def _load(path: Path):
    from libcosimpy.CosimExecution import CosimExecution
    try:
        return CosimExecution.from_ssp_file(str(path))
    except AssertionError:
        from libcosimpy._internal import get_last_error_message
        raise SystemFileError(f"libcosim cannot load {path}: {get_last_error_message()}") from None


def _record(execution, observer, order: list[str],
            signals: list[str] | None) -> list[tuple[str, int, int, bool]]:
    """Start a time series of every Real output, then every Integer output (counters), of
    each component, as the master orders its columns (or of ``signals``):
    (name, slave, reference, integer)."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    indices = {info.name.decode(): info.index for info in execution.slave_infos()}
    recorded: list[tuple[str, int, int, bool]] = []
    for component in order:
        variables = execution.slave_variables(indices[component])
        for kind in (CosimVariableType.REAL, CosimVariableType.INTEGER):
            for variable in variables:
                name = f"{component}.{variable.name.decode()}"
                if (variable.causality == CosimVariableCausality.OUTPUT.value and variable.type == kind.value
                        and (signals is None or name in signals)):
                    observer.start_time_series(indices[component], variable.reference, kind)
                    recorded.append((name, indices[component], variable.reference,
                                     kind == CosimVariableType.INTEGER))
    missing = sorted(set(signals or []) - {name for name, *_ in recorded})
    if missing or not recorded:
        raise SystemFileError(f"libcosim: no Real or Integer output named {', '.join(missing) or 'in the system'}")
    return recorded


def _samples(observer, recorded: list[tuple[str, int, int, bool]], done: int) -> np.ndarray:
    """The recorded rows of steps 0..done, first column the time in s."""
    data = np.empty((done + 1, len(recorded) + 1))
    times = np.zeros(done + 1, dtype=np.int64)
    for column, (name, index, reference, integer) in enumerate(recorded, start=1):
        times, data[:, column] = _series(observer, index, reference, done, name, integer)
    data[:, 0] = times / NANOSECONDS      # libcosim's clock: integer nanoseconds
    return data


def angle_signals(system: SystemStructure) -> set[str]:
    """Outputs in rad: compared modulo 2 pi, since both engines wrap them to (-pi, pi]."""
    return {f"{c.name}.{k.name}" for c in system.components for k in c.connectors
            if k.kind == "output" and k.unit == "rad"}


def trajectory_differences(a: RunResult, b: RunResult, angles: set[str] = frozenset()) -> dict[str, float]:
    """Largest |a - b| of every column the two runs share, on the same communication points."""
    if len(a.data) != len(b.data):
        raise ValueError(f"the runs have {len(a.data)} and {len(b.data)} communication points")
    return {name: float(np.max(column_difference(a, b, name, angles))) for name in a.columns if name in b.columns}


def column_difference(a: RunResult, b: RunResult, name: str, angles: set[str] = frozenset()) -> np.ndarray:
    """|a - b| of one column at every communication point; an angle's modulo 2 pi."""
    delta = a.column(name) - b.column(name)
    if name in angles:
        delta = (delta + np.pi) % (2 * np.pi) - np.pi
    return np.abs(delta)


def compare_engines(system_path: Path | str, out: Path | str, stop_time: float | None = None,
                    waiting: Callable[[list[str]], None] | None = None) -> dict:
    """libcosim and ``subjugator run --algorithm jacobi`` on one file, each in its own process.

    Writes both timeseries.csv files and agreement.json under ``out`` and
    returns the agreement: the largest difference of every shared column.
    ``waiting(finished)`` is called about twice a second while the runs go on,
    with the names of those already finished.
    """
    from subjugator.paths import REPO
    from subjugator.reports.files import read_timeseries, write_json
    system_path, out = Path(system_path).resolve(), Path(out).resolve()
    stop = [] if stop_time is None else ["--stop-time", repr(stop_time)]
    runs = {"libcosim": subjugator_command("libcosim"),
            # the engines are compared, not the tracking (a short comparison ends before settling)
            "jacobi": subjugator_command("run", "--algorithm", "jacobi", "--no-plots", "--tracking-bound", "inf",
                                         "--format", "csv", "--output-interval", "0")}
    # Their output goes to files, not pipes: a pipe nobody reads while waiting could fill and stall a run.
    logs = {name: (tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")) for name in runs}
    processes = {name: subprocess.Popen(command + ["--system", str(system_path), "--out", str(out / name)] + stop,
                                        cwd=REPO, stdout=logs[name][0], stderr=logs[name][1], text=True)
                 for name, command in runs.items()}
    while any(process.poll() is None for process in processes.values()):
        if waiting is not None:
            waiting([name for name, process in processes.items() if process.returncode is not None])
        clock.sleep(0.5)
    if waiting is not None:
        waiting(list(processes))
    for name, process in processes.items():
        stdout, stderr = (_read(log) for log in logs[name])
        if process.returncode:
            raise RuntimeError(f"the {name} run failed ({process.returncode}): {stderr.strip() or stdout.strip()}")
    libcosim, jacobi = (read_timeseries(out / name / "timeseries.csv") for name in runs)
    system = _system_of(system_path)
    differences = trajectory_differences(libcosim, jacobi, angle_signals(system))
    signals = {n: v for n, v in differences.items() if n != "time"}
    worst = max(signals, key=signals.get)
    agreement = {
        "command": "subjugator libcosim --compare --system " + str(system_path)
                   + ("" if stop_time is None else f" --stop-time {stop_time!r}"),
        "steps": len(jacobi.data) - 1,
        "step_size_s": system.step_size,
        "time_max_abs_difference_s": differences["time"],
        "worst_signal": worst,
        "worst_max_abs_difference": signals[worst],
        "issue_signals": {n: signals[n] for n in COMPARED_SIGNALS if n in signals},
        "max_abs_difference": signals,
    }
    write_json(agreement, out / "agreement.json")
    return agreement


def _read(log) -> str:
    log.seek(0)
    text = log.read()
    log.close()
    return text


def _exit_without_finalizing(code: int) -> None:
    """End the process once the results are on disk, skipping the interpreter's teardown.

    libcosim frees the FMUs and unloads their binaries when the execution is
    destroyed; objects the pythonfmu binaries left in the interpreter then
    point into unloaded code, and the final garbage collection crashes
    (SIGSEGV in about one run in six here).  Nothing is left to do at that
    point, so the process ends without it.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
