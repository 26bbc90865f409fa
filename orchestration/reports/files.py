"""Writing a run to disk: timeseries.csv, metrics.json, figures."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from orchestration.engine.result import RunResult


def write_timeseries(result: RunResult, path: Path) -> None:
    """Every recorded signal, one row per communication point, 17 significant digits."""
    np.savetxt(path, result.data, delimiter=",", header=",".join(result.columns),
               comments="", fmt="%.17g")


def read_timeseries(path: Path) -> RunResult:
    """A RunResult from a written timeseries.csv (for plots and metrics after the fact)."""
    with open(path, encoding="utf-8") as handle:
        columns = handle.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return RunResult(columns, data, [], 0.0, max(len(data) - 1, 0))


def write_json(data: dict, path: Path) -> None:
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
