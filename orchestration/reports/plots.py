"""Figures 4-7 of the paper, and the top-down path, from a run's time series.

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no GUI backend), each
figure laid out by fixed margins (matplotlib's tight layout measures every tick label
once more, about 40 % of the drawing time in a profile), each curve drawn from a copy
decimated to its axes' pixels (orchestration/reports/decimate.py): the same picture from a few thousand
points instead of 30,000 per curve.
"""
from __future__ import annotations

from pathlib import Path
from typing import BinaryIO

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from subjugator.fmus.common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES
from subjugator.engine.result import RunResult
from subjugator.reports.cheap_artists import coloured_points, log_y_axis
from subjugator.reports.decimate import min_max, path_indices, scatter_indices
from subjugator.reports.flat_ticks import flatten_ticks
from subjugator.reports.files import FIGURE_FILES, TRANSIENT_WINDOW_S
from subjugator.reports.metrics import (REVERSAL_THRESHOLD_N, motor_reversals, position_error, saturation_time,
                                           wrapped)
from subjugator.reports.metrics import ned_velocity as metrics_ned_velocity

THRUST_LIMIT_N = 107.0
#: PNG resolution: a 7 in wide figure is 910 pixels, legible on screen and in print at
#: column width.
FIGURE_DPI = 130


def _window(result: RunResult) -> np.ndarray:
    time = result.column("time")
    return time <= min(TRANSIENT_WINDOW_S, time[-1]) + 1e-9


def new_figure(width: float, height: float, rows: int = 1, cols: int = 1, *, left: float = 0.85,
               right: float = 0.2, bottom: float = 0.6, top: float = 0.4, hspace: float = 0.2,
               wspace: float = 0.2, **subplots) -> tuple[Figure, np.ndarray]:
    """A figure of ``width`` x ``height`` inches on the Agg canvas and its axes, laid out
    by margins in inches (room for the tick labels, the axis labels, the title and the
    "made by" line); ``axes`` is always 2-D."""
    fig = Figure(figsize=(width, height), dpi=FIGURE_DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False, **subplots)
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, hspace=hspace, wspace=wspace)
    return fig, axes


def save_figure(fig, path: Path | BinaryIO, command: str, *, tight: bool = True) -> None:
    """Save with the command that made the figure in its corner, and close it.  A figure
    of :func:`new_figure` keeps its margins (``tight=False``) and has its ticks drawn by
    orchestration/reports/flat_ticks.py; one from pyplot is laid out tight and closed."""
    fig.text(0.995, 0.005, f"made by: {command}", ha="right", va="bottom", fontsize=6, color="0.5")
    if tight:
        fig.tight_layout(rect=(0, 0.02, 1, 1))
    else:
        flatten_ticks(fig)
    # zlib level 2: a quarter less encoding time than the default 6, files 2 % larger
    fig.savefig(path, dpi=FIGURE_DPI, format="png", pil_kwargs={"compress_level": 2})
    if getattr(fig.canvas, "manager", None) is not None:
        import matplotlib.pyplot as plt
        plt.close(fig)


def title(ax, text: str, **options) -> None:
    """``ax.set_title`` at the top edge: placed, rather than moved clear of the tick
    labels on the top (there are none), which measured every tick label again."""
    ax.set_title(text, y=1.0, **options)


def _pixels(ax) -> tuple[int, int]:
    """The axes' width and height in pixels at the saved resolution."""
    box = ax.get_position()
    width, height = ax.figure.get_size_inches() * FIGURE_DPI
    return int(np.ceil(box.width * width)), int(np.ceil(box.height * height))


def line(ax, x: np.ndarray, y: np.ndarray, *style, **options):
    """``ax.plot`` of a time series through its per-pixel extremes (decimate.min_max)."""
    return ax.plot(*min_max(x, y, _pixels(ax)[0]), *style, **options)


def path_line(ax, x: np.ndarray, y: np.ndarray, *style, **options):
    """``ax.plot`` of a curve in the plane through one point per pixel cell."""
    keep = path_indices(x, y, *_pixels(ax))
    return ax.plot(x[keep], y[keep], *style, **options)


def ned_velocity(result: RunResult) -> np.ndarray:
    """True velocity in the NED frame, R123 [u v w] (eq 3)."""
    body = np.column_stack([result.column(f"plant.{n}") for n in "uvw"])
    return metrics_ned_velocity(result.column("plant.roll"), result.column("plant.pitch"),
                                result.column("plant.yaw"), body)


def _three_axis_figure(time: np.ndarray, series: list[dict[str, np.ndarray]], labels: list[str],
                       heading: str, path: Path, command: str) -> None:
    """Three stacked panels sharing the time axis, each with its named curves
    (desired dashed black, actual solid, estimate dotted)."""
    styles = {"desired": "k--", "actual (true)": "C0", "EKF estimate": "C1:"}
    fig, axes = new_figure(7, 6.5, 3, 1, sharex=True, hspace=0.12)
    for ax, curves, label in zip(axes[:, 0], series, labels):
        for name, values in curves.items():
            line(ax, time, values, styles[name], label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    title(axes[0, 0], heading)
    save_figure(fig, path, command, tight=False)


def position_figure(result: RunResult, path: Path, command: str) -> None:
    """Figure 4: position while reaching and tracking the path."""
    keep = _window(result)
    series = []
    for axis in "xyz":
        curves = {"desired": result.column(f"guidance.{axis}_d")[keep],
                  "actual (true)": result.column(f"plant.{axis}")[keep]}
        if f"estimator.{axis}" in result.columns:
            curves["EKF estimate"] = result.column(f"estimator.{axis}")[keep]
        series.append(curves)
    _three_axis_figure(result.column("time")[keep], series,
                       ["north x [m]", "east y [m]", "depth z [m]"],
                       "Figure 4: position of the submarine while tracking the path", path, command)


def velocity_figure(result: RunResult, path: Path, command: str) -> None:
    """Figure 5: velocity (NED frame) while reaching and tracking the path."""
    keep = _window(result)
    velocity = ned_velocity(result)
    series = [{"desired": result.column(f"guidance.{axis}_d_dot")[keep],
               "actual (true)": velocity[keep, i]} for i, axis in enumerate("xyz")]
    _three_axis_figure(result.column("time")[keep], series,
                       ["north velocity [m/s]", "east velocity [m/s]", "down velocity [m/s]"],
                       "Figure 5: velocity of the submarine while tracking the path", path, command)


def control_figure(result: RunResult, path: Path, command: str) -> None:
    """Figure 6: the six motor forces, limited to 107 N, one panel per motor (the two
    motors of a pair side by side, so that neither hides the other), each titled with
    its motor, its reversals and its time at the limit over the window shown (counted on
    every step, not on the decimated curve); the first panel's legend names the line
    styles of all six."""
    keep, time = _window(result), result.column("time")
    shown = time[keep]
    forces = np.column_stack([result.column(f"plant.applied_{m}")[keep] for m in MOTOR_NAMES])
    reversals = motor_reversals(shown, forces)
    saturated = saturation_time(shown, forces, THRUST_LIMIT_N)
    fig, axes = new_figure(10, 7.5, 3, 2, sharex=True, sharey=True, top=0.65, hspace=0.28, wspace=0.06)
    for i, (ax, name, meaning) in enumerate(zip(axes.flat, MOTOR_NAMES, MOTOR_MEANINGS)):
        line(ax, shown, forces[:, i], color=f"C{i}", lw=1.0, label="applied force")
        for sign in (1, -1):
            ax.axhline(sign * THRUST_LIMIT_N, color="0.4", lw=0.8, ls=":",
                       label=f"limit +-{THRUST_LIMIT_N:.0f} N" if sign == 1 else None)
        title(ax, f"{name}, {meaning}: {int(reversals[i])} reversals > {REVERSAL_THRESHOLD_N:.0f} N, "
                     f"{saturated[i]:.2f} s at the limit", fontsize=8)
        ax.grid(True, alpha=0.3)
        if i == 0:                 # the same two line styles in every panel, each titled by its motor
            ax.legend(loc="upper right", fontsize=7)
        if i % 2 == 0:
            ax.set_ylabel("motor force [N]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].set_ylim(-1.15 * THRUST_LIMIT_N, 1.15 * THRUST_LIMIT_N)
    fig.suptitle(f"Figure 6: control effort of the six motors, first {shown[-1]:.0f} s "
                 f"(a reversal: a change of more than {REVERSAL_THRESHOLD_N:.0f} N within one step)")
    save_figure(fig, path, command, tight=False)


def heading_figure(result: RunResult, path: Path, command: str) -> None:
    """Desired and actual heading, and the heading error with the 10 and 2 deg bands."""
    keep, time = _window(result), result.column("time")
    shown = time[keep]
    desired = result.column("guidance.yaw_d")[keep]
    actual = result.column("plant.yaw")[keep]
    error = np.degrees(np.abs(wrapped(actual - desired)))
    fig, axes = new_figure(7, 5.5, 2, 1, sharex=True, hspace=0.12)
    top, bottom = axes[:, 0]
    line(top, shown, np.degrees(np.unwrap(desired)), "k--", label="desired")
    line(top, shown, np.degrees(np.unwrap(actual)), "C0", label="actual (true)")
    if "estimator.yaw" in result.columns:
        line(top, shown, np.degrees(np.unwrap(result.column("estimator.yaw")[keep])), "C1:",
             label="EKF estimate")
    top.set_ylabel("heading psi, unwrapped [deg]")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    line(bottom, shown, error, "C0", label="|psi - psi_d| (true)")
    for band, style in ((10.0, "--"), (2.0, ":")):
        bottom.axhline(band, color="0.4", lw=0.8, ls=style, label=f"{band:.0f} deg")
    log_y_axis(bottom, 0.01, 200)
    bottom.set_ylabel("heading error [deg]")
    bottom.set_xlabel("time [s]")
    bottom.legend(loc="upper right", fontsize=8)
    title(top, "Heading while reaching and tracking the path")
    save_figure(fig, path, command, tight=False)


def ekf_error_figure(result: RunResult, path: Path, command: str) -> None:
    """Figure 7: x-y error between the true and the EKF-estimated position."""
    time = result.column("time")
    ex = result.column("plant.x") - result.column("estimator.x")
    ey = result.column("plant.y") - result.column("estimator.y")
    fig, axes = new_figure(10, 4.5, 1, 2, top=0.6, wspace=0.35)
    top, bottom = axes[0]
    shown = scatter_indices(ey, ex, *_pixels(top))
    points = coloured_points(top, ey[shown], ex[shown], time[shown], vmin=time[0], vmax=time[-1])
    top.plot([0], [0], "k+", ms=10, label="zero error")
    top.set_xlabel("east error y - y^ [m]")
    top.set_ylabel("north error x - x^ [m]")
    top.set_aspect("equal", adjustable="datalim")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    fig.colorbar(points, ax=top, label="time [s]")
    if "estimator.P_x" in result.columns and "estimator.P_y" in result.columns:
        # the estimator's own claim: +-3 sigma of each error (diagonal of P)
        columns = _pixels(bottom)[0]
        for error, variance, colour, axis in ((ex, "estimator.P_x", "C0", "x"),
                                              (ey, "estimator.P_y", "C1", "y")):
            band_time, band = min_max(time, 3.0 * np.sqrt(result.column(variance)), columns)
            bottom.fill_between(band_time, -band, band, color=colour, alpha=0.15, lw=0,
                                label=f"+-3 sigma_{axis} (EKF's P)")
            line(bottom, time, error, colour, lw=1, label=f"{axis} - {axis}^")
    else:
        line(bottom, time, np.hypot(ex, ey), "C0", label="|x-y error|")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("x-y estimation error [m]")
    bottom.grid(True, alpha=0.3)
    bottom.legend(loc="best", fontsize=8)
    fig.suptitle(f"Figure 7: error between the true and the EKF-estimated position, {time[-1]:.0f} s")
    save_figure(fig, path, command, tight=False)


def path_figure(result: RunResult, path: Path, command: str) -> None:
    """Top-down view: desired circle and actual path (as the paper's Figure 9)."""
    fig, axes = new_figure(6, 6)
    ax = axes[0, 0]
    path_line(ax, result.column("guidance.y_d"), result.column("guidance.x_d"), "k--", label="desired path")
    path_line(ax, result.column("plant.y"), result.column("plant.x"), "C0", lw=1, label="actual (true)")
    if "estimator.x" in result.columns:
        path_line(ax, result.column("estimator.y"), result.column("estimator.x"), "C1:", lw=1,
                  label="EKF estimate")
    ax.plot([result.column("plant.y")[0]], [result.column("plant.x")[0]], "ko", label="start")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    title(ax, "Top-down path in the x-y plane")
    save_figure(fig, path, command, tight=False)


def tracking_error_figure(result: RunResult, path: Path, command: str) -> None:
    """The 3-D position error over the whole run, log scale, with the 0.5 m settling
    band and the 0.3 m band of the missions' acceptance."""
    time = result.column("time")
    fig, axes = new_figure(7, 4)
    ax = axes[0, 0]
    line(ax, time, np.maximum(position_error(result), 1e-6), "C0", lw=1, label="|p - p_d| (true)")
    if "estimator.x" in result.columns:
        line(ax, time, np.maximum(position_error(result, "estimator"), 1e-6), "C1:", lw=1,
             label="|p^ - p_d| (EKF estimate)")
    for band, style in ((0.5, "--"), (0.3, ":")):
        ax.axhline(band, color="0.4", lw=0.8, ls=style, label=f"{band} m")
    log_y_axis(ax)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [m]")
    ax.legend(loc="upper right", fontsize=8)
    title(ax, "Position error against the reference, whole run")
    save_figure(fig, path, command, tight=False)


#: The maker of each figure, by its file name.
FIGURE_MAKERS = dict(zip(FIGURE_FILES, (position_figure, velocity_figure, control_figure, path_figure,
                                        heading_figure, tracking_error_figure, ekf_error_figure)))


def drawable(result: RunResult, files: tuple[str, ...] = FIGURE_FILES) -> tuple[str, ...]:
    """The figures of ``files`` the run's signals allow: none without two rows, the
    vehicle's position and the reference; Figure 7 only with an estimator."""
    if len(result.data) < 2 or not result.has("plant.x", "guidance.x_d"):
        return ()
    return tuple(f for f in files if f != "fig7_ekf_error.png" or result.has("estimator.x"))


def write_figures(result: RunResult, directory: Path, command: str,
                  files: tuple[str, ...] = FIGURE_FILES) -> list[Path]:
    """Every figure of ``files`` (default: all) the run's signals allow, each under its
    name in FIGURE_FILES."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name in drawable(result, files):
        FIGURE_MAKERS[name](result, directory / name, command)
        written.append(directory / name)
    return written
