"""The project's .ssp in the command lines of other SSP tools, Ecos (.ecos) and
OMSimulator (.omsimulator), each compared with ``subjugator run --algorithm jacobi``
(the fixed-step algorithm both use) on the communication grid, with a verdict.

Neither tool is needed to run the project; a tool that is not installed is reported
as such, not as a failure (``subjugator ssp-tools``, docs/ssp_tools.md).
"""
from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Callable

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.external.ecos import ecos_executable, run_ecos
from subjugator.external.libcosim import COMPARED_SIGNALS, angle_signals, column_difference
from subjugator.external.omsimulator import omsimulator_executable, run_omsimulator
from subjugator.paths import REPO
from subjugator.process import subjugator_command
from subjugator.reports.files import read_timeseries, write_json
from subjugator.ssp.package import open_system

TIMEOUT_S = 900
#: The default largest difference (in each signal's SI unit) for "ok": Ecos writes six
#: decimals, so its values are ours to 5e-7.
DEFAULT_TOLERANCE = 1e-6
#: How far (in communication steps) a row's time may be from a grid point and still be
#: that point's: OMSimulator writes rows 1e-11 s after a point as well.
GRID_SLACK = 1e-3


def on_communication_grid(run: RunResult, start: float, step: float, steps: int) -> tuple[np.ndarray, RunResult]:
    """One row per communication point k = 0..steps that ``run`` wrote: of the rows near
    a point, the one nearest to it, the last written of equals (a tool that writes a
    point twice, before and after its exchange, holds the exchanged values last).
    Returns the points' indices and those rows."""
    times = run.column("time")
    position = (times - start) / step
    index = np.rint(position).astype(np.int64)
    distance = np.abs(position - index)
    chosen: dict[int, int] = {}
    for row, (k, off) in enumerate(zip(index.tolist(), distance.tolist())):
        if 0 <= k <= steps and off <= GRID_SLACK:
            if k not in chosen or off <= distance[chosen[k]]:
                chosen[k] = row
    points = np.array(sorted(chosen), dtype=np.int64)
    rows = [chosen[k] for k in points.tolist()]
    return points, RunResult(run.columns, run.data[rows], run.order, 0.0, max(len(rows) - 1, 0))


def agreement(ours: RunResult, theirs: RunResult, start: float, step: float, steps: int,
              angles: set[str], tolerance: float) -> dict:
    """The verdict on two runs of one system: "ok" when every shared output agrees to
    ``tolerance`` at every communication point both wrote, else "differs"; with the
    largest difference, its signal and its time.  Raises ValueError when the runs share
    no point or no output, or when every shared output of theirs is 0 throughout (Ecos
    does that, with no error, when the FMUs' Python cannot import numpy)."""
    ours_points, ours = on_communication_grid(ours, start, step, steps)
    their_points, theirs = on_communication_grid(theirs, start, step, steps)
    common = np.intersect1d(ours_points, their_points)
    shared = [name for name in ours.columns if name != "time" and name in theirs.columns]
    if not len(common) or not shared:
        raise ValueError(f"the runs share {len(common)} communication points and {len(shared)} outputs")
    a = RunResult(ours.columns, ours.data[np.isin(ours_points, common)], [], 0.0, len(common) - 1)
    b = RunResult(theirs.columns, theirs.data[np.isin(their_points, common)], [], 0.0, len(common) - 1)
    if not np.any(b.data[:, [b.columns.index(name) for name in shared]]):
        raise ValueError(f"every one of the {len(shared)} shared outputs is 0 at every point: the FMUs did not "
                         "run (can their Python import numpy?)")
    largest: dict[str, tuple[float, float]] = {}
    for name in shared:
        difference = column_difference(a, b, name, angles)
        at = int(np.argmax(difference))
        largest[name] = (float(difference[at]), float(common[at] * step + start))
    worst = max(largest, key=lambda name: largest[name][0])
    return {"status": "ok" if largest[worst][0] <= tolerance else "differs", "tolerance": tolerance,
            "points_compared": len(common), "outputs_compared": len(shared),
            "worst_signal": worst, "worst_max_abs_difference": largest[worst][0], "worst_time_s": largest[worst][1],
            "issue_signals": {k: largest[k][0] for k in COMPARED_SIGNALS if k in largest},
            "max_abs_difference": {k: v[0] for k, v in largest.items()}}


def jacobi_run(ssp: Path, out: Path, stop_time: float) -> RunResult:
    """``subjugator run --algorithm jacobi`` of the package, every point written."""
    done = subprocess.run(subjugator_command("run", "--algorithm", "jacobi", "--no-plots", "--format", "csv",
                                             "--output-interval", "0", "--tracking-bound", "inf",
                                             "--system", str(ssp), "--stop-time", repr(stop_time),
                                             "--out", str(out)),
                          cwd=REPO, capture_output=True, text=True, timeout=TIMEOUT_S)
    if done.returncode:
        raise RuntimeError(f"our run failed: {done.stderr.strip()}")
    return read_timeseries(out / "timeseries.csv")


def compare_tools(ssp: Path, out: Path, stop_time: float, tolerance: float = DEFAULT_TOLERANCE,
                  stage: Callable[[str], None] | None = None) -> dict:
    """Our Jacobi run, then each installed tool's, each with its verdict (agreement());
    ``stage(name)`` is told which run starts ("jacobi", "ecos", "omsimulator").
    Writes agreement.json in ``out``."""
    stage = stage or (lambda name: None)
    stage("jacobi")
    with open_system(ssp) as system:
        start, step, angles = system.start_time, system.step_size, angle_signals(system)
    steps = round((stop_time - start) / step)
    ours = jacobi_run(ssp, out / "jacobi", stop_time)
    tools = {"ecos": (ecos_executable(), lambda: run_ecos(ssp, out / "ecos", stop_time, step)),
             "omsimulator": (omsimulator_executable(),
                             lambda: run_omsimulator(ssp, out / "omsimulator", stop_time, step, ours.columns))}
    report: dict = {"system": str(ssp), "stop_time_s": stop_time, "tolerance": tolerance, "tools": {}}
    for name, (found, run) in tools.items():
        if not found:
            report["tools"][name] = {"status": "not installed"}
            continue
        try:
            stage(name)
            theirs = run()
            outcome = agreement(ours, theirs, start, step, steps, angles, tolerance)
            if theirs.notices:           # the tool ran without part of the system: no verdict on ours
                outcome["verdict_of_the_difference"] = outcome["status"]
                outcome["status"] = "incomplete"
                outcome["error"] = (f"{name} reported {len(theirs.notices)} error(s) and ran on: "
                                    f"{theirs.notices[0]}")
                outcome["tool_errors"] = theirs.notices
            report["tools"][name] = outcome
        except (RuntimeError, OSError, ValueError, subprocess.TimeoutExpired) as error:
            report["tools"][name] = {"status": "failed", "error": str(error)}
    write_json(report, out / "agreement.json")
    return report
