"""Writing a run to disk: the time series (CSV, or Parquet), metrics.json, figures.

The full CSV of a 300 s run is 45 MB and takes about a second to write; a run
that needs less can keep every k-th communication point (``every``) and write
Parquet (float64 columns, written by pyarrow, a dependency), which is exact and
an order of magnitude faster to write and to read.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from orchestration.engine.result import RunResult

#: The time series formats ``subjugator run --output-format`` offers.
FORMATS = ("csv", "parquet")


def kept_rows(rows: int, every: int) -> np.ndarray:
    """Indices of every ``every``-th row, the last one always among them."""
    kept = np.arange(0, rows, max(1, every))
    return kept if rows == 0 or kept[-1] == rows - 1 else np.append(kept, rows - 1)


def write_timeseries(result: RunResult, path: Path, every: int = 1) -> None:
    """Every recorded signal, one row per kept communication point, 17 significant digits."""
    data = result.data if every <= 1 else result.data[kept_rows(len(result.data), every)]
    np.savetxt(path, data, delimiter=",", header=",".join(result.columns), comments="", fmt="%.17g")


def write_parquet(result: RunResult, path: Path, every: int = 1) -> None:
    """The same table as write_timeseries, as Parquet (exact float64, compressed)."""
    import pyarrow as pa                 # 0.3 s to import: only when asked for
    import pyarrow.parquet as pq
    data = result.data if every <= 1 else result.data[kept_rows(len(result.data), every)]
    table = pa.table({name: data[:, i] for i, name in enumerate(result.columns)})
    pq.write_table(table, path, compression="zstd")


def write_series(result: RunResult, directory: Path, output_format: str = "csv", every: int = 1) -> Path:
    """``directory``/timeseries.csv or .parquet; returns its path."""
    path = directory / f"timeseries.{output_format}"
    (write_parquet if output_format == "parquet" else write_timeseries)(result, path, every)
    return path


def decimation(interval: float | None, step: float) -> int:
    """Every how many communication points an output interval keeps one; an interval
    must be a whole number of steps."""
    if interval is None:
        return 1
    every = round(interval / step)
    if not (interval > 0 and every >= 1 and abs(every * step - interval) <= 1e-9 * max(1.0, interval)):
        raise ValueError(f"output interval {interval:g} s is not a whole number of steps of {step:g} s")
    return every


def read_timeseries(path: Path) -> RunResult:
    """A RunResult from a written timeseries.csv or .parquet (for plots and metrics after the fact)."""
    if Path(path).suffix == ".parquet":
        import pyarrow.parquet as pq
        table = pq.read_table(path)
        columns = list(table.column_names)
        data = np.column_stack([table.column(n).to_numpy() for n in columns]) if columns else np.empty((0, 0))
    else:
        with open(path, encoding="utf-8") as handle:
            columns = handle.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return RunResult(columns, data, [], 0.0, max(len(data) - 1, 0))


def write_json(data: dict, path: Path) -> None:
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")
