"""A study's run folders, written by the client from each RunReport, and read back for
``--resume`` and for the study's tables and figures.

``runs/<id>/`` (under the folder of the run's case) holds metrics.json (as
``subjugator run`` writes it), path.csv (the compact path of Figure 9), stderr.txt
(what the run said), fmu_log.txt (the FMUs' messages, if any), timeseries.csv (only
for --keep-timeseries), arrays.npz (what a study's analysis keeps beyond the table's
figures, if any) and, last, outcome.json: the run's fingerprint
(.grid.RunSpec.fingerprint), status, reason and table metrics.  A run folder is
complete when its outcome.json says "ok" or "tracking_lost" (runner.COMPLETE) for the
same fingerprint; --resume keeps those and reruns every other run.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.reports.files import write_json, write_timeseries

from .grid import RunSpec
from .run_summary import write_path
from .runner import COMPLETE, RunReport

OUTCOME = "outcome.json"
ARRAYS = "arrays.npz"


def run_folder(out: Path, spec: RunSpec) -> Path:
    return out / "runs" / spec.run_id


def write_run(out: Path, spec: RunSpec, report: RunReport, fingerprint: str) -> None:
    """The run folder of ``report``, replacing whatever an earlier attempt left there."""
    folder = run_folder(out, spec)
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    if report.record:
        write_json(report.record, folder / "metrics.json")
    if report.path_columns:
        write_path(folder / "path.csv", report.path_columns, report.path)
    if report.series is not None:
        write_timeseries(RunResult(report.series_columns, report.series, [], 0.0, 0), folder / "timeseries.csv")
    if report.arrays:
        np.savez_compressed(folder / ARRAYS, **report.arrays)
    if report.fmu_log:
        (folder / "fmu_log.txt").write_text("\n".join(report.fmu_log) + "\n", encoding="utf-8")
    (folder / "stderr.txt").write_text(report.output, encoding="utf-8")
    write_json({"fingerprint": fingerprint, "run": spec.run_id, "status": report.status,
                "reason": report.reason, "wall_time_s": report.wall_time_s, "metrics": report.metrics},
               folder / OUTCOME)


def completed(out: Path, specs: list[RunSpec], fingerprints: dict[int, str]) -> dict[int, RunReport]:
    """The runs of ``specs`` that an earlier sweep into ``out`` finished with the same
    fingerprint (by index), by index."""
    found = {}
    for spec in specs:
        record = run_folder(out, spec) / OUTCOME
        try:
            outcome = json.loads(record.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if outcome.get("fingerprint") == fingerprints[spec.index] and outcome.get("status") in COMPLETE:
            found[spec.index] = RunReport(spec.index, spec.run_id, outcome["status"], outcome.get("reason", ""),
                                          outcome.get("metrics", {}),
                                          wall_time_s=float(outcome.get("wall_time_s", 0.0)))
    return found


def read_arrays(out: Path, spec: RunSpec) -> dict[str, np.ndarray]:
    """What the run's analysis kept in arrays.npz (nothing if it kept none)."""
    path = run_folder(out, spec) / ARRAYS
    if not path.is_file():
        return {}
    with np.load(path) as stored:
        return {name: stored[name] for name in stored.files}
