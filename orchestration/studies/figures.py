"""Figures of a hydrodynamic-scaling sweep (the paper's Figures 8-9), from DIR/table.csv.

* fig8_iae_itae.png: IAE and ITAE of the position error against hydro_scale,
  one line per controller (SMC and PD side by side), or per value of any other
  grid axis (e.g. controller.uncertainty_bound);
* fig9_paths.png: top-down x-y paths at the scales of PATH_SCALES, with the
  desired circle, one panel per line of Figure 8 (needs the runs' path.csv);
* overshoot_reaching.png: overshoot of the circle and reaching time
  (studies/run_summary.py) against hydro_scale.

Re-run on a finished sweep with ``python -m orchestration.studies.figures DIR``.
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestration.reports.plots import _save  # noqa: E402

SCALE_KEY = "plant.hydro_scale"
CONTROLLER_KEY = "controller"
#: Figure 9 of the paper shows these scales.
PATH_SCALES = ("0.6", "1", "4")
LABELS = {"smc": "sliding mode (SMC)", "pd": "PD baseline"}


def read_table(out: Path) -> list[dict[str, str]]:
    with open(out / "table.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def group_keys(rows: list[dict[str, str]]) -> list[str]:
    """The grid axes other than the scale and the seed: the columns between ``run``
    and ``status`` of table.csv."""
    if not rows:
        return []
    columns = list(rows[0])
    axes = columns[1:columns.index("status")]
    return [k for k in axes if k not in (SCALE_KEY, "plant.seed")]


def group_label(keys: list[str], row: dict[str, str]) -> str:
    """``sliding mode (SMC)``, ``uncertainty_bound 1``, or both, for one group's rows."""
    parts = []
    for key in keys:
        value = row[key]
        parts.append(LABELS.get(value, value) if key == CONTROLLER_KEY
                     else f"{key.rpartition('.')[2]} {value}")
    return ", ".join(parts) or "controller"


def _series(rows: list[dict[str, str]]) -> dict[str, list[dict[str, str]]]:
    """Rows by the value of the other grid axes (the controller, a gain; one group if
    there is none), sorted by scale."""
    keys = group_keys(rows)
    groups: dict[str, list[dict[str, str]]] = {}
    for row in rows:
        if row.get("plant.seed", "0") not in ("", "0"):
            continue                            # Figure 9 and the curves use seed 0
        groups.setdefault(group_label(keys, row), []).append(row)
    return {k: sorted(v, key=lambda r: float(r[SCALE_KEY])) for k, v in groups.items()}


def _values(rows: list[dict[str, str]], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """Scales and values of ``metric``; failed runs and missing values are NaN (gaps)."""
    rows = [r for r in rows if float(r[SCALE_KEY]) > 0]      # a log axis; bad scales fail anyway
    scale = np.array([float(r[SCALE_KEY]) for r in rows])
    value = np.array([float(r[metric]) if r["status"] == "ok" and r.get(metric) else np.nan
                      for r in rows])
    return scale, value


def _against_scale(out: Path, groups, panels, title: str, name: str, command: str) -> Path:
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2))
    for ax, (metric, label) in zip(np.atleast_1d(axes), panels):
        for i, (controller, rows) in enumerate(groups.items()):
            scale, value = _values(rows, metric)
            ax.plot(scale, value, marker="os^"[i % 3], color=f"C{i}", label=controller)
            failed = [r for r in rows if r["status"] != "ok" and float(r[SCALE_KEY]) > 0]
            if failed:
                ax.plot([float(r[SCALE_KEY]) for r in failed], [0.0] * len(failed), "x",
                        color=f"C{i}", ms=9, label=f"{controller}: failed")
        ax.axvline(1.0, color="0.5", lw=0.8, ls=":", label="nominal model (scale 1)")
        ax.set_xscale("log")
        ax.set_xticks([0.5, 0.75, 1, 1.5, 2, 3, 4])
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("hydrodynamic scaling factor (true / nominal) [-]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    path = out / name
    _save(fig, path, command)
    return path


def paths_figure(out: Path, groups, command: str) -> Path | None:
    """Figure 9: top-down paths at PATH_SCALES, one panel per controller."""
    fig, axes = plt.subplots(1, len(groups), figsize=(5.5 * len(groups), 5.5), squeeze=False)
    drawn = False
    for ax, (controller, rows) in zip(axes[0], groups.items()):
        circle_drawn = False
        for i, scale in enumerate(PATH_SCALES):
            row = next((r for r in rows if float(r[SCALE_KEY]) == float(scale)), None)
            path_file = out / "runs" / row["run"] / "path.csv" if row else None
            if path_file is None or not path_file.is_file():
                continue
            with open(path_file, encoding="utf-8") as handle:
                header = handle.readline().strip().split(",")
            data = np.loadtxt(path_file, delimiter=",", skiprows=1, ndmin=2)
            col = {n: data[:, header.index(n)] for n in header}
            if not circle_drawn:
                ax.plot(col["guidance.y_d"], col["guidance.x_d"], "k--", lw=1.2, label="desired circle")
                circle_drawn = True
            status = "" if row["status"] == "ok" else " (failed)"
            ax.plot(col["plant.y"], col["plant.x"], color=f"C{i}", lw=1,
                    label=f"scale {scale}{status} (true position)")
            drawn = True
        ax.plot([0], [0], "ko", ms=4, label="start")
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
        ax.set_title(controller)
    if not drawn:
        plt.close(fig)
        return None
    fig.suptitle("Figure 9: top-down x-y paths for hydrodynamic scaling factors 0.6, 1 and 4")
    path = out / "fig9_paths.png"
    _save(fig, path, command)
    return path


def write_sweep_figures(out: Path, command: str) -> list[Path]:
    groups = _series(read_table(out))
    written = [
        _against_scale(out, groups, [("iae_m_s", "IAE of the position error [m s]"),
                                     ("itae_m_s2", "ITAE of the position error [m s^2]")],
                       "Figure 8: IAE and ITAE against the hydrodynamic scaling factor",
                       "fig8_iae_itae.png", command),
        _against_scale(out, groups, [("overshoot_m", "overshoot beyond the circle [m]"),
                                     ("reaching_time_s", "reaching time (error < 0.5 m) [s]")],
                       "Overshoot and reaching time against the hydrodynamic scaling factor",
                       "overshoot_reaching.png", command),
    ]
    paths = paths_figure(out, groups, command)
    return written + ([paths] if paths else [])


if __name__ == "__main__":
    directory = Path(sys.argv[1])
    for figure in write_sweep_figures(directory, f"python -m orchestration.studies.figures {directory}"):
        print(figure)
