"""Writing a run to disk: the time series (CSV or Parquet), metrics.json, and the
choice of what is written (which signals, how often).

Every file is written atomically (into a hidden partial file beside it, then
renamed over it), so a file is either complete or absent, whatever interrupts
the writing.  Parquet is the compact format: columnar, compressed, with the
column names in the file, read by pandas (``pandas.read_parquet``) and MATLAB
(``parquetread``, R2019a and later) without any code of ours; HDF5 would need
PyTables for pandas to read it.
"""
from __future__ import annotations

import fnmatch
import json
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Mapping, Sequence

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.errors import ConfigurationError

FORMATS = {"csv": ".csv", "parquet": ".parquet"}
#: The time series a run writes unless told otherwise: Parquet, one row about every
#: 0.1 s (1.8 MB for the paper's 300 s run, against 45 MB of CSV at every 10 ms step).
#: 0.1 s resolves the paper's figures (its slowest loop, the heave and yaw response,
#: has a time constant of seconds); the metrics are computed at every step regardless.
DEFAULT_FORMAT = "parquet"
DEFAULT_OUTPUT_INTERVAL_S = 0.1
#: The figures of a run, as the figure writer (orchestration/reports/plots.py) names them;
#: the EKF's figure only when the system has an estimator.
FIGURE_FILES = ("fig4_position.png", "fig5_velocity.png", "fig6_control.png", "path_xy.png", "heading.png",
                "tracking_error.png", "fig7_ekf_error.png")
#: The first seconds of a run that Figures 4-6 and the heading figure show (the paper's
#: transient); the other figures show the whole run.
TRANSIENT_WINDOW_S = 25.0
TRANSIENT_FIGURES = ("fig4_position.png", "fig5_velocity.png", "fig6_control.png", "heading.png")
#: Every file a run writes into its output folder: what is removed there before it starts.
RUN_OUTPUTS = ("timeseries.csv", "timeseries.parquet", "metrics.json", "fmu_log.txt", *FIGURE_FILES)
#: The rosbag2 folder of ``--format mcap`` (orchestration/ros2/bag.py), removed before a run
#: too when it holds a rosbag2 metadata.yaml.
BAG_FOLDER = "rosbag"
#: A description of the results beside them (results/paper/README.md): never a run's
#: output, and no reason to refuse the folder.
FOLDER_NOTES = ("README.md",)


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A partial file to write instead of ``path``, renamed over it only if the writing
    completes (an exception or Ctrl-C removes it)."""
    path = Path(path)
    partial = path.with_name(_partial_name(path.name))
    try:
        yield partial
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def check_output_folder(directory: Path, *, force: bool = False, also: Sequence[str] = ()) -> None:
    """Refuse ``directory`` as a run's output folder if it is a file, or (unless ``force``)
    if it holds files that are neither a run's outputs nor in ``also`` (another command's
    outputs), nor a README: a run replaces its own files and must not mix with others.
    Subfolders are left alone and are no reason to refuse."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ConfigurationError(f"--out {directory} is a file, not a folder; name a folder "
                                 f"(it is created if it does not exist)")
    if force or not directory.is_dir():
        return
    ours = {*RUN_OUTPUTS, *(_partial_name(n) for n in RUN_OUTPUTS), *also, *FOLDER_NOTES}
    foreign = sorted(p.name for p in directory.iterdir() if p.name not in ours and not p.is_dir())
    if foreign:
        shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
        raise ConfigurationError(f"--out {directory} holds files that are not a run's outputs ({shown}); "
                                 f"choose a new or empty folder, or add --force to write there anyway "
                                 f"(a run replaces only its own files)")


def clear_run_outputs(directory: Path, also: Sequence[str] = ()) -> None:
    """Remove every file a run writes (RUN_OUTPUTS, and ``also``) from ``directory``, so
    that the folder holds only this run's files, whatever the run writes or is stopped."""
    for name in (*RUN_OUTPUTS, *also):
        for stale in (Path(directory) / name, Path(directory) / _partial_name(name)):
            if stale.is_file() or stale.is_symlink():
                stale.unlink()
    bag = Path(directory) / BAG_FOLDER
    if (bag / "metadata.yaml").is_file() and not bag.is_symlink():
        import shutil
        shutil.rmtree(bag)


def _partial_name(name: str) -> str:
    """The partial file atomic_path writes for ``name`` (left behind only by a killed process)."""
    return f".{name}.partial"


def select_columns(columns: Sequence[str], patterns: Sequence[str]) -> list[int]:
    """The indices of "time" and of every column matching one of ``patterns``
    (component.variable, shell-style wildcards: plant.*, *.x); all if none given."""
    if not patterns:
        return list(range(len(columns)))
    chosen = [i for i, name in enumerate(columns) if i == 0 or any(fnmatch.fnmatchcase(name, p) for p in patterns)]
    unmatched = [p for p in patterns if not any(fnmatch.fnmatchcase(name, p) for name in columns[1:])]
    if unmatched:
        from subjugator.engine.manipulators import EVERY_SIGNAL, closest
        close = closest(unmatched[0], columns[1:])
        raise ConfigurationError(f"record {', '.join(unmatched)}: no such signal; closest: "
                                 f"{', '.join(close) if close else 'none'} ({EVERY_SIGNAL})")
    return chosen


def interval_steps(interval: float | None, step: float) -> int:
    """How many communication steps one output interval spans.

    None is the default interval, rounded to a whole number of steps (so any step
    works); 0 is every step; any other interval must be a whole multiple of the step.
    """
    if interval is None:
        return max(1, round(DEFAULT_OUTPUT_INTERVAL_S / step))
    if interval == 0:
        return 1
    ratio = interval / step
    if not (interval > 0 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio) and round(ratio) >= 1):
        raise ConfigurationError(f"output interval {interval:g} s must be a whole multiple of the "
                                 f"communication step {step:g} s")
    return int(round(ratio))


def kept_rows(rows: int, every: int) -> list[int]:
    """Which of ``rows`` recorded rows a file at one row every ``every`` keeps: every
    ``every``-th and always the last."""
    kept = list(range(0, rows, max(1, every)))
    if rows and kept[-1] != rows - 1:
        kept.append(rows - 1)
    return kept


def write_timeseries(result: RunResult, path: Path, *, every: int = 1, record: Sequence[str] = (),
                     signals: Mapping[str, Mapping[str, str]] | None = None,
                     metadata: Mapping[str, object] | None = None) -> int:
    """The recorded signals (those matching ``record``), one row every ``every`` communication
    points (and always the last one), as CSV (17 significant digits) or Parquet by suffix;
    returns the number of rows written.  Parquet also carries, per column, ``signals``' entry
    (unit, description, frame) as field metadata, and ``metadata`` as JSON under the schema's
    key "subjugator.run"; CSV has no place for either."""
    path = Path(path)
    keep = select_columns(result.columns, record)
    rows = np.array(kept_rows(len(result.data), every), dtype=np.intp)
    data, columns = result.data[np.ix_(rows, keep)], [result.columns[i] for i in keep]
    with atomic_path(path) as partial:
        if path.suffix == ".parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq
            fields = [pa.field(name, pa.float64(), metadata=dict((signals or {}).get(name, {})) or None)
                      for name in columns]
            schema = pa.schema(fields, metadata={"subjugator.run": json.dumps(metadata)} if metadata else None)
            table = pa.table({name: data[:, i] for i, name in enumerate(columns)}, schema=schema)
            pq.write_table(table, partial, compression="zstd")
        else:
            np.savetxt(partial, data, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    return len(rows)


def read_timeseries(path: Path) -> RunResult:
    """A RunResult from a written time series, CSV or Parquet (plots and metrics after the fact)."""
    path = Path(path)
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq
        table = pq.read_table(path)
        columns = table.column_names
        data = np.column_stack([table.column(name).to_numpy() for name in columns]) if columns else np.empty((0, 0))
    else:
        with open(path, encoding="utf-8") as handle:
            columns = handle.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    order = list(dict.fromkeys(name.split(".")[0] for name in columns[1:]))
    return RunResult(list(columns), data, order, 0.0, max(len(data) - 1, 0))


def find_timeseries(directory: Path) -> Path:
    """The time series a run wrote into ``directory``."""
    for suffix in FORMATS.values():
        candidate = Path(directory) / f"timeseries{suffix}"
        if candidate.is_file():
            return candidate
    raise ConfigurationError(f"{directory}: no timeseries.csv or timeseries.parquet (not a run's folder?)")


def write_json(data: dict, path: Path) -> None:
    with atomic_path(path) as partial:
        partial.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")


def figure_name(file: str) -> str:
    """The short name ``--plots`` knows a figure by: its file name up to the first
    underscore (fig4, path, heading, tracking, ...)."""
    return file.split("_")[0].removesuffix(".png")


def figure_files(names: str | None) -> tuple[str, ...]:
    """The figure files a ``--plots`` list asks for (comma-separated short names, stems
    or file names), in FIGURE_FILES order; every figure for None.  An unknown name is
    one line that lists the names known."""
    if names is None:
        return FIGURE_FILES
    known = {alias: file for file in FIGURE_FILES for alias in (figure_name(file), file.removesuffix(".png"), file)}
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in wanted if n not in known]
    if unknown or not wanted:
        raise ConfigurationError(f"--plots {names}: no figure named {', '.join(unknown) or '(none given)'}; "
                                 f"the figures: {', '.join(figure_name(f) for f in FIGURE_FILES)}")
    chosen = {known[n] for n in wanted}
    return tuple(f for f in FIGURE_FILES if f in chosen)
