"""The project's .ssp in the command lines of other SSP tools: Ecos (the ``ecos``
executable of the ecospy package) and OMSimulator (``OMSimulator`` on PATH, built
from its public source), each compared with ``subjugator run --algorithm jacobi``.

Neither tool is needed by the project, so this runs outside CI
(``subjugator ssp-tools``, docs/ssp_tools.md); a tool that is not installed is
reported as such, not as a failure.
"""
from __future__ import annotations

import csv
import importlib.util
import shutil
import subprocess
from pathlib import Path
from typing import Callable

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.external.libcosim import COMPARED_SIGNALS, angle_signals, trajectory_differences
from subjugator.paths import REPO
from subjugator.process import subjugator_command
from subjugator.reports.files import read_timeseries, write_json
from subjugator.ssp.model import PARAMETER_SET_NAME
from subjugator.ssp.package import open_system

TIMEOUT_S = 900


def ecos_executable() -> Path | None:
    """ecospy's bundled ``ecos`` command line, or one on PATH."""
    spec = importlib.util.find_spec("ecospy")
    if spec and spec.origin:
        bundled = Path(spec.origin).parent / "binaries" / "ecos"
        if bundled.is_file():
            bundled.chmod(bundled.stat().st_mode | 0o111)
            return bundled
    found = shutil.which("ecos")
    return Path(found) if found else None


def run_ecos(ssp: Path, out: Path, stop_time: float, step: float) -> RunResult:
    """``ecos simulate`` of the package with its parameter set; its CSV as a RunResult
    whose columns are named as ours ("plant.x")."""
    executable = ecos_executable()
    out.mkdir(parents=True, exist_ok=True)
    command = [str(executable), "simulate", "--path", str(ssp), "--stopTime", repr(stop_time),
               "--stepSize", repr(step), "--noParallel", "--parameterSet", PARAMETER_SET_NAME]
    done = subprocess.run(command, cwd=out, capture_output=True, text=True, timeout=TIMEOUT_S)
    (out / "ecos.log").write_text(done.stdout + done.stderr, encoding="utf-8")
    if done.returncode:
        raise RuntimeError(f"ecos exited with {done.returncode}: {(done.stderr or done.stdout).strip()[-400:]}")
    with open(out / f"{ssp.stem}.csv", encoding="utf-8") as handle:
        rows = csv.reader(handle)
        header = [h.strip() for h in next(rows)]
        data = np.array([[float(v) for v in row] for row in rows])
    names = ["time" if h == "time" else h.split("[")[0].replace("::", ".") for h in header]
    keep = [i for i, name in enumerate(names) if name != "iterations"]
    return RunResult([names[i] for i in keep], data[:, keep], [], 0.0, len(data))


def run_omsimulator(ssp: Path, out: Path, stop_time: float) -> RunResult:
    """``OMSimulator`` on the package; its CSV result file as a RunResult."""
    out.mkdir(parents=True, exist_ok=True)
    result = out / "omsimulator.csv"
    command = [shutil.which("OMSimulator"), str(ssp), f"--stopTime={stop_time!r}", f"--resultFile={result}"]
    done = subprocess.run(command, cwd=out, capture_output=True, text=True, timeout=TIMEOUT_S)
    (out / "omsimulator.log").write_text(done.stdout + done.stderr, encoding="utf-8")
    if done.returncode or not result.is_file():
        raise RuntimeError(f"OMSimulator exited with {done.returncode}: {(done.stderr or done.stdout).strip()[-400:]}")
    with open(result, encoding="utf-8") as handle:
        rows = csv.reader(handle)
        header = [h.strip().strip('"') for h in next(rows)]
        data = np.array([[float(v) for v in row] for row in rows])
    names = ["time" if h == "time" else h.split(".", 1)[1] if h.count(".") > 1 else h for h in header]
    return RunResult(names, data, [], 0.0, len(data))


def _on_common_times(ours: RunResult, theirs: RunResult) -> tuple[RunResult, RunResult]:
    """Both runs at the communication points they share (a tool may skip t = 0)."""
    times = np.intersect1d(np.round(ours.column("time"), 9), np.round(theirs.column("time"), 9))
    pick = lambda run: run.data[np.isin(np.round(run.column("time"), 9), times)]   # noqa: E731
    return (RunResult(ours.columns, pick(ours), ours.order, 0.0, len(times)),
            RunResult(theirs.columns, pick(theirs), theirs.order, 0.0, len(times)))


def compare_tools(ssp: Path, out: Path, stop_time: float, stage: Callable[[str], None] | None = None) -> dict:
    """Our Jacobi run, then each installed tool's, and the largest difference per tool;
    ``stage(name)`` is told which run starts ("jacobi", "ecos", "omsimulator")."""
    stage = stage or (lambda name: None)
    stage("jacobi")
    with open_system(ssp) as system:
        step, angles = system.step_size, angle_signals(system)
    done = subprocess.run(subjugator_command("run", "--algorithm", "jacobi", "--no-plots", "--format", "csv",
                                             "--output-interval", "0", "--system", str(ssp),
                                             "--stop-time", repr(stop_time), "--out", str(out / "jacobi")),
                          cwd=REPO, capture_output=True, text=True, timeout=TIMEOUT_S)
    if done.returncode:
        raise RuntimeError(f"our run failed: {done.stderr.strip()}")
    ours = read_timeseries(out / "jacobi" / "timeseries.csv")
    tools = {"ecos": (ecos_executable(), lambda: run_ecos(ssp, out / "ecos", stop_time, step)),
             "omsimulator": (shutil.which("OMSimulator"), lambda: run_omsimulator(ssp, out / "omsimulator", stop_time))}
    report: dict = {"system": str(ssp), "stop_time_s": stop_time, "tools": {}}
    for name, (found, run) in tools.items():
        if not found:
            report["tools"][name] = {"status": "not installed"}
            continue
        try:
            stage(name)
            a, b = _on_common_times(ours, run())
        except (RuntimeError, OSError, ValueError, subprocess.TimeoutExpired) as error:
            report["tools"][name] = {"status": "failed", "error": str(error)}
            continue
        differences = {k: v for k, v in trajectory_differences(a, b, angles).items() if k != "time"}
        worst = max(differences, key=differences.get)
        report["tools"][name] = {"status": "ok", "points_compared": len(a.data), "worst_signal": worst,
                                 "worst_max_abs_difference": differences[worst],
                                 "issue_signals": {k: differences[k] for k in COMPARED_SIGNALS if k in differences}}
    write_json(report, out / "agreement.json")
    return report
