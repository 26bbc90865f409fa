"""OMSimulator (``OMSimulator`` on PATH, built from its public source) on the project's
.ssp, and its CSV result file read as a RunResult with our column names.

OMSimulator names a signal after its model, its root system and the component
(``subjugator_paper.subjugator_paper.plant.x``) and may write a communication point
more than once; .ssp_tools.on_communication_grid makes one row per point of it.
"""
from __future__ import annotations

import csv
import shutil
import subprocess
from pathlib import Path
from typing import Iterable

import numpy as np

from subjugator.engine.result import RunResult

#: Longest an OMSimulator run may take (s).
TIMEOUT_S = 900


def omsimulator_executable() -> Path | None:
    found = shutil.which("OMSimulator")
    return Path(found) if found else None


def our_name(column: str, ours: Iterable[str]) -> str | None:
    """The column of ours that an OMSimulator column is: itself, or the longest of ours
    that ends it after a dot ("model.root.plant.x" is "plant.x"); None if none is."""
    matches = [name for name in ours if column == name or column.endswith("." + name)]
    return max(matches, key=len) if matches else None


def read_omsimulator_csv(path: Path, ours: Iterable[str]) -> RunResult:
    """OMSimulator's CSV, its columns renamed to ``ours`` where they match (the others
    kept as written), its rows as written (duplicated points included)."""
    ours = list(ours)
    with open(path, encoding="utf-8") as handle:
        rows = csv.reader(handle)
        header = [h.strip().strip('"') for h in next(rows)]
        data = np.array([[float(v) for v in row] for row in rows if row])
    names = ["time" if h == "time" else our_name(h, ours) or h for h in header]
    return RunResult(names, data.reshape(-1, len(names)), [], 0.0, max(len(data) - 1, 0))


def run_omsimulator(ssp: Path, out: Path, stop_time: float, step: float, ours: Iterable[str]) -> RunResult:
    """``OMSimulator`` on the package, at our communication step, in ``out``."""
    executable = omsimulator_executable()
    if executable is None:
        raise RuntimeError("OMSimulator is not on PATH")
    out.mkdir(parents=True, exist_ok=True)
    result = out / "omsimulator.csv"
    command = [str(executable), str(ssp), f"--stopTime={stop_time!r}", f"--stepSize={step!r}",
               f"--resultFile={result}"]
    done = subprocess.run(command, cwd=out, capture_output=True, text=True, timeout=TIMEOUT_S)
    (out / "omsimulator.log").write_text(done.stdout + done.stderr, encoding="utf-8")
    if done.returncode or not result.is_file():
        raise RuntimeError(f"OMSimulator exited with {done.returncode}: {(done.stderr or done.stdout).strip()[-400:]}")
    run = read_omsimulator_csv(result, ours)
    run.notices = tool_errors(done.stdout + done.stderr)
    return run


def tool_errors(log: str) -> list[str]:
    """The lines OMSimulator marks ``error:`` though it ran on: each is part of the system
    it did not take (a parameter binding of a type it cannot import, ssv:String in the
    commit measured here), so its run is not of the system as specified."""
    return [line.strip() for line in log.splitlines() if line.lstrip().lower().startswith("error:")]
