"""One figure that overlays several runs: their top-down paths beside the desired one,
and their true position errors over time."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from subjugator.engine.result import RunResult  # noqa: E402
from subjugator.reports.metrics import position_error  # noqa: E402
from subjugator.reports.plots import save_figure  # noqa: E402

PATH_SIGNALS = ("plant.x", "plant.y", "guidance.x_d", "guidance.y_d", "guidance.z_d", "plant.z")


def compare_figure(runs: list[RunResult], labels: list[str], path: Path, command: str) -> Path:
    fig, (top, error) = plt.subplots(1, 2, figsize=(12, 5.5))
    drawn_desired = False
    for index, (run, label) in enumerate(zip(runs, labels)):
        if not run.has(*PATH_SIGNALS):
            continue
        if not drawn_desired:
            top.plot(run.column("guidance.y_d"), run.column("guidance.x_d"), "k--", lw=1, label="desired path")
            drawn_desired = True
        top.plot(run.column("plant.y"), run.column("plant.x"), f"C{index}", lw=1, label=label)
        error.plot(run.column("time"), position_error(run), f"C{index}", lw=1, label=label)
    top.set_xlabel("east y [m]")
    top.set_ylabel("north x [m]")
    top.set_aspect("equal")
    top.set_title("Top-down paths (true)")
    error.set_xlabel("time [s]")
    error.set_ylabel("true position error [m]")
    error.set_yscale("log")
    error.set_title("True position error")
    for ax in (top, error):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    save_figure(fig, path, command)
    return path
