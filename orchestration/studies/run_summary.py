"""The robustness figures of merit of a run that metrics.py does not give:
overshoot of the circle, reaching time, and the top-down path of Figure 9.

Definitions (the paper names overshoot and reaching but defines neither):

* reaching time: the first time the 3-D position error |p - p_d| (true
  position) drops below metrics.SETTLING_BAND_M = 0.5 m;
* overshoot: the largest horizontal distance of the true position beyond
  the circle, max_t (hypot(x, y) - hypot(x_d, y_d)), and 0 if the vehicle
  never leaves the disc.  The vehicle starts at the circle's centre, so any
  excursion beyond the radius happens after it first reaches the circle;
  on the path it includes the steady tracking error outward;
* largest error after reaching: max |p - p_d| from the reaching time on,
  the boundedness check of the stability claim ("no runaway").
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from subjugator.reports.metrics import SETTLING_BAND_M

#: Columns a sweep keeps of a run (path.csv) for Figure 9, decimated.
PATH_COLUMNS = ("time", "plant.x", "plant.y", "plant.z", "guidance.x_d", "guidance.y_d",
                "guidance.z_d", "estimator.x", "estimator.y")
#: Every how many communication points path.csv keeps a row (0.2 s at 10 ms:
#: under 0.3 m apart at the fastest transient, 130 kB per 300 s run).
PATH_DECIMATION = 20
METRIC_NAMES = ("reaching_time_s", "overshoot_m", "max_error_after_reaching_m")


def path_metrics(columns: dict[str, np.ndarray]) -> dict[str, float | None]:
    """Reaching time, overshoot and largest error after reaching (module docstring)."""
    time = columns["time"]
    actual = np.column_stack([columns[f"plant.{a}"] for a in "xyz"])
    desired = np.column_stack([columns[f"guidance.{a}_d"] for a in "xyz"])
    error = np.linalg.norm(actual - desired, axis=1)
    inside = np.nonzero(error < SETTLING_BAND_M)[0]
    reach = int(inside[0]) if len(inside) else None
    beyond = np.hypot(actual[:, 0], actual[:, 1]) - np.hypot(desired[:, 0], desired[:, 1])
    return {
        "reaching_time_s": None if reach is None else float(time[reach]),
        "overshoot_m": float(max(0.0, np.max(beyond))),
        "max_error_after_reaching_m": None if reach is None else float(np.max(error[reach:])),
    }


def path_summary(columns: dict[str, np.ndarray]) -> tuple[dict[str, float | None], list[str], np.ndarray]:
    """The path metrics of a run's recorded signals (name -> values), the names kept
    for path.csv and its decimated rows; nothing for a run with fewer than two rows
    or without the plant's and the guidance's positions."""
    if len(columns.get("time", ())) < 2 or "plant.x" not in columns or "guidance.x_d" not in columns:
        return {}, [], np.empty((0, 0))
    names = [n for n in PATH_COLUMNS if n in columns]
    kept = np.column_stack([columns[n] for n in names])[::PATH_DECIMATION]
    return path_metrics(columns), names, kept


def write_path(path: Path, names: list[str], rows: np.ndarray) -> None:
    """path.csv: the kept columns at 9 significant digits (enough for a figure)."""
    np.savetxt(path, rows, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
