"""Figures of a sweep, from DIR/table.csv and the runs' path.csv, for any grid and any
number of seeds (the paper's Figures 8-9 for a hydrodynamic-scaling grid).

The x axis is the first numeric grid axis (``plant.hydro_scale`` if the grid has
it; logarithmic when its values span a factor of 8 or more), every combination of
the other axes is one curve (one panel of Figure 9); with seeds every point is
the mean over its successful seeds with the 95 % Student-t interval as an error
bar, and Figure 9 draws every seed's path (seed 0 bold).

* fig8_iae_itae.png: IAE and ITAE of the position error against the x axis;
* overshoot_reaching.png: overshoot of the circle and reaching time;
* fig9_paths.png: top-down x-y paths at every value of the x axis, with the
  desired circle, one panel per curve.

Re-plot a finished sweep with ``python -m subjugator.studies.figures DIR``.
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from subjugator.reports.plots import save_figure  # noqa: E402

from .grid import SEED_KEY  # noqa: E402
from .stats import spread  # noqa: E402
from .runner import COMPLETE  # noqa: E402
from .tables import METRICS  # noqa: E402

SCALE_KEY = "plant.hydro_scale"
LABELS = {"smc": "sliding mode (SMC)", "pd": "PD baseline"}
AXIS_LABELS = {SCALE_KEY: "hydrodynamic scaling factor (true / nominal) [-]"}
#: Columns of table.csv that are not grid keys.
NOT_KEYS = {"run", "status", "reason", *METRICS}


def read_table(out: Path) -> list[dict[str, str]]:
    with open(out / "table.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _numeric(values: list[str]) -> bool:
    try:
        [float(v) for v in values]
    except ValueError:
        return False
    return True


def layout(rows: list[dict[str, str]]) -> tuple[str | None, list[str]]:
    """The x axis (a grid key, or None if the grid has only the seed) and the keys
    whose combinations make the curves."""
    keys = [k for k in (rows[0] if rows else {}) if k not in NOT_KEYS and k != SEED_KEY]
    numeric = [k for k in keys if _numeric([r[k] for r in rows])]
    x = SCALE_KEY if SCALE_KEY in numeric else (numeric or keys or [None])[0]
    return x, [k for k in keys if k != x]


def _label(key: str, value: str) -> str:
    """A curve's or path's name: an FMU alias's label, "scale 2", or "name = value"."""
    if "." not in key:
        return LABELS.get(value, value)
    return f"scale {value}" if key == SCALE_KEY else f"{key} = {value}"


def groups(rows: list[dict[str, str]], x: str | None, others: list[str]) -> dict[str, dict[str, list[dict]]]:
    """curve label -> x value (in grid order) -> that point's rows (its seeds)."""
    found: dict[str, dict[str, list[dict]]] = {}
    for row in rows:
        curve = ", ".join(_label(k, row[k]) for k in others) or "all runs"
        found.setdefault(curve, {}).setdefault(row[x] if x else "", []).append(row)
    return found


def _positions(x: str | None, values: list[str], numeric: bool) -> list[float]:
    return [float(v) for v in values] if numeric else [float(i) for i in range(len(values))]


def _ticks(ax, positions: list[float], labels: list[str]) -> None:
    """The grid's values as the ticks (no minor ticks on a log axis)."""
    ax.set_xticks(positions)
    ax.set_xticklabels(labels)
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())


def _thin_labels(fig, axes) -> None:
    """Hide each tick label that would overlap the one shown before it (at the final
    layout), so that close grid values (0.5, 0.6, 0.75 on a log axis) stay legible."""
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    renderer = fig.canvas.get_renderer()
    for ax in axes:
        shown_end = -np.inf
        labels = [t for t in ax.get_xticklabels() if t.get_text()]
        for label in sorted(labels, key=lambda t: t.get_window_extent(renderer).x0):
            box = label.get_window_extent(renderer)
            if box.x0 < shown_end + 4:
                label.set_visible(False)
            else:
                shown_end = box.x1


def _point(rows: list[dict], metric: str) -> tuple[float, float, float, int]:
    """Mean and interval half-widths (below, above) over the complete rows (tracking lost
    included, as in summary.csv), and their count."""
    values = [float(r[metric]) for r in rows if r["status"] in COMPLETE and r.get(metric)]
    found = spread(values)
    if found.mean is None:
        return np.nan, 0.0, 0.0, 0
    if found.ci_low is None:
        return found.mean, 0.0, 0.0, found.count
    return found.mean, found.mean - found.ci_low, found.ci_high - found.mean, found.count


def metric_figure(out: Path, rows, panels, title: str, name: str, command: str) -> Path:
    x, others = layout(rows)
    curves = groups(rows, x, others)
    values = list(dict.fromkeys(r[x] for r in rows)) if x else [""]
    numeric = bool(x) and _numeric(values)
    positions = _positions(x, values, numeric)
    log = numeric and min(positions) > 0 and max(positions) / min(positions) >= 8
    seeded = any(len(points) > 1 for curve in curves.values() for points in curve.values())
    fig, axes = plt.subplots(1, len(panels), figsize=(5.4 * len(panels), 4.4), squeeze=False)
    for ax, (metric, label) in zip(axes[0], panels):
        for i, (curve, points) in enumerate(curves.items()):
            where = [positions[values.index(v)] for v in points]
            stats = [_point(points[v], metric) for v in points]
            mean = np.array([s[0] for s in stats])
            errors = np.array([[s[1] for s in stats], [s[2] for s in stats]])
            ax.errorbar(where, mean, yerr=errors if seeded else None, marker="os^dv<>"[i % 7], color=f"C{i}",
                        capsize=3 if seeded else 0, ls="-" if numeric else "none", label=curve)
            failed = [p for p, v in zip(where, points) if any(r["status"] not in COMPLETE for r in points[v])]
            if failed:
                ax.plot(failed, [0.0] * len(failed), "x", color=f"C{i}", ms=9, label=f"{curve}: a run failed")
            lost = [(p, m) for p, v, m in zip(where, points, mean)
                    if any(r["status"] == "tracking_lost" for r in points[v])]
            if lost:
                ax.plot([p for p, _ in lost], [m for _, m in lost], "o", mfc="none", color=f"C{i}", ms=12,
                        label=f"{curve}: a run lost the path")
        if x == SCALE_KEY:
            ax.axvline(1.0, color="0.5", lw=0.8, ls=":", label="nominal model (scale 1)")
        if log:
            ax.set_xscale("log")
        if not numeric:                      # categories (FMU aliases): points, no lines between them
            ax.set_xlim(-0.5, len(values) - 0.5)
        _ticks(ax, positions, values)
        ax.set_xlabel(AXIS_LABELS.get(x, x or ""))
        ax.set_ylabel(label + (" (mean, 95 % CI)" if seeded else ""))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    seeds = max(len(p) for c in curves.values() for p in c.values())
    fig.suptitle(title + (f", {seeds} seeds per point" if seeded else ""))
    _thin_labels(fig, axes[0])
    path = out / name
    save_figure(fig, path, command)
    return path


def _path(out: Path, row: dict) -> dict[str, np.ndarray] | None:
    file = out / "runs" / row["run"] / "path.csv"
    if not file.is_file():
        return None
    with open(file, encoding="utf-8") as handle:
        header = handle.readline().strip().split(",")
    data = np.loadtxt(file, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, header.index(n)] for n in header}


def paths_figure(out: Path, rows, command: str) -> Path | None:
    """Figure 9: top-down paths at every x value, one panel per curve, every seed."""
    x, others = layout(rows)
    curves = groups(rows, x, others)
    values = list(dict.fromkeys(r[x] for r in rows)) if x else [""]
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(1, len(values))))
    fig, axes = plt.subplots(1, len(curves), figsize=(5.6 * len(curves), 6.6), squeeze=False)
    drawn = False
    for ax, (curve, points) in zip(axes[0], curves.items()):
        circle = False
        for value, members in points.items():
            colour = colours[values.index(value)]
            for k, row in enumerate(members):
                col = _path(out, row)
                if col is None:
                    continue
                if not circle:
                    ax.plot(col["guidance.y_d"], col["guidance.x_d"], "k--", lw=1.2, zorder=5, label="desired circle")
                    circle = True
                failed = {"ok": "", "tracking_lost": " (lost the path)"}.get(row["status"], " (failed)")
                ax.plot(col["plant.y"], col["plant.x"], color=colour, lw=1.0 if k == 0 else 0.5,
                        alpha=1.0 if k == 0 else 0.35,
                        label=f"{_label(x, value) if x else 'path'}{failed}" if k == 0 else None)
                drawn = True
        ax.plot([0], [0], "ko", ms=4, label="start")
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=3, fontsize=7)
        ax.set_title(curve)
    if not drawn:
        plt.close(fig)
        return None
    seeds = max(len(p) for c in curves.values() for p in c.values())
    what = f"{AXIS_LABELS.get(x, x).split(' (')[0]} {', '.join(values)}" if x else "every run"
    fig.suptitle(f"Figure 9: top-down x-y paths (true position) for {what}"
                 + (f"; {seeds} seeds each, seed 0 bold" if seeds > 1 else ""))
    path = out / "fig9_paths.png"
    save_figure(fig, path, command)
    return path


def write_sweep_figures(out: Path, command: str) -> list[Path]:
    rows = read_table(out)
    if not rows:
        return []
    x = layout(rows)[0]
    against = f" against the {AXIS_LABELS.get(x, x).split(' (')[0]}" if x else ""
    written = [
        metric_figure(out, rows, [("iae_m_s", "IAE of the position error [m s]"),
                                  ("itae_m_s2", "ITAE of the position error [m s^2]")],
                      f"Figure 8: IAE and ITAE{against}", "fig8_iae_itae.png", command),
        metric_figure(out, rows, [("overshoot_m", "overshoot beyond the circle [m]"),
                                  ("reaching_time_s", "reaching time (error < 0.5 m) [s]")],
                      f"Overshoot and reaching time{against}", "overshoot_reaching.png", command),
    ]
    paths = paths_figure(out, rows, command)
    return written + ([paths] if paths else [])


if __name__ == "__main__":
    directory = Path(sys.argv[1])
    for figure in write_sweep_figures(directory, f"python -m subjugator.studies.figures {directory}"):
        print(figure)
