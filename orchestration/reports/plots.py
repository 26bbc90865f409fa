"""Figures 4-7 of the paper, and the top-down path, from a run's time series."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from subjugator.fmus.common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES  # noqa: E402

from subjugator.engine.result import RunResult  # noqa: E402
from subjugator.reports.files import FIGURE_FILES  # noqa: E402
from subjugator.reports.metrics import (REVERSAL_THRESHOLD_N, motor_reversals,  # noqa: E402
                                           position_error, saturation_time, wrapped)
from subjugator.reports.metrics import ned_velocity as metrics_ned_velocity  # noqa: E402

#: The paper shows the first 25 s of position, velocity and control effort.
TRANSIENT_WINDOW_S = 25.0
THRUST_LIMIT_N = 107.0


def _window(result: RunResult) -> np.ndarray:
    time = result.column("time")
    return time <= min(TRANSIENT_WINDOW_S, time[-1]) + 1e-9


def save_figure(fig, path: Path, command: str) -> None:
    """Save with the command that made the figure in its corner, and close it."""
    fig.text(0.995, 0.005, f"made by: {command}", ha="right", va="bottom", fontsize=6, color="0.5")
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def ned_velocity(result: RunResult) -> np.ndarray:
    """True velocity in the NED frame, R123 [u v w] (eq 3)."""
    body = np.column_stack([result.column(f"plant.{n}") for n in "uvw"])
    return metrics_ned_velocity(result.column("plant.roll"), result.column("plant.pitch"),
                                result.column("plant.yaw"), body)


def _three_axis_figure(time: np.ndarray, series: list[dict[str, np.ndarray]], labels: list[str],
                       title: str, path: Path, command: str) -> None:
    """Three stacked panels sharing the time axis, each with its named curves
    (desired dashed black, actual solid, estimate dotted)."""
    styles = {"desired": "k--", "actual (true)": "C0", "EKF estimate": "C1:"}
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5))
    for ax, curves, label in zip(axes, series, labels):
        for name, values in curves.items():
            ax.plot(time, values, styles[name], label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title)
    save_figure(fig, path, command)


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
    its reversals and time at the limit over the window shown."""
    keep, time = _window(result), result.column("time")
    shown = time[keep]
    forces = np.column_stack([result.column(f"plant.applied_{m}")[keep] for m in MOTOR_NAMES])
    reversals = motor_reversals(shown, forces)
    saturated = saturation_time(shown, forces, THRUST_LIMIT_N)
    fig, axes = plt.subplots(3, 2, sharex=True, sharey=True, figsize=(10, 7.5))
    for i, (ax, name, meaning) in enumerate(zip(axes.flat, MOTOR_NAMES, MOTOR_MEANINGS)):
        ax.plot(shown, forces[:, i], color=f"C{i}", lw=1.0, label=f"{name} applied")
        for sign in (1, -1):
            ax.axhline(sign * THRUST_LIMIT_N, color="0.4", lw=0.8, ls=":",
                       label=f"limit +-{THRUST_LIMIT_N:.0f} N" if sign == 1 else None)
        ax.set_title(f"{name}, {meaning}: {int(reversals[i])} reversals > {REVERSAL_THRESHOLD_N:.0f} N, "
                     f"{saturated[i]:.2f} s at the limit", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
        if i % 2 == 0:
            ax.set_ylabel("motor force [N]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    ax = axes.flat[0]
    ax.set_ylim(-1.15 * THRUST_LIMIT_N, 1.15 * THRUST_LIMIT_N)
    fig.suptitle(f"Figure 6: control effort of the six motors, first {shown[-1]:.0f} s "
                 f"(a reversal: a change of more than {REVERSAL_THRESHOLD_N:.0f} N within one step)")
    save_figure(fig, path, command)


def heading_figure(result: RunResult, path: Path, command: str) -> None:
    """Desired and actual heading, and the heading error with the 10 and 2 deg bands."""
    keep, time = _window(result), result.column("time")
    shown = time[keep]
    desired = result.column("guidance.yaw_d")[keep]
    actual = result.column("plant.yaw")[keep]
    error = np.degrees(np.abs(wrapped(actual - desired)))
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    top.plot(shown, np.degrees(np.unwrap(desired)), "k--", label="desired")
    top.plot(shown, np.degrees(np.unwrap(actual)), "C0", label="actual (true)")
    if "estimator.yaw" in result.columns:
        top.plot(shown, np.degrees(np.unwrap(result.column("estimator.yaw")[keep])), "C1:",
                 label="EKF estimate")
    top.set_ylabel("heading psi, unwrapped [deg]")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    bottom.plot(shown, error, "C0", label="|psi - psi_d| (true)")
    for band, style in ((10.0, "--"), (2.0, ":")):
        bottom.axhline(band, color="0.4", lw=0.8, ls=style, label=f"{band:.0f} deg")
    bottom.set_yscale("log")
    bottom.set_ylim(0.01, 200)
    bottom.set_ylabel("heading error [deg]")
    bottom.set_xlabel("time [s]")
    bottom.grid(True, alpha=0.3, which="both")
    bottom.legend(loc="upper right", fontsize=8)
    top.set_title("Heading while reaching and tracking the path")
    save_figure(fig, path, command)


def ekf_error_figure(result: RunResult, path: Path, command: str) -> None:
    """Figure 7: x-y error between the true and the EKF-estimated position."""
    time = result.column("time")
    ex = result.column("plant.x") - result.column("estimator.x")
    ey = result.column("plant.y") - result.column("estimator.y")
    fig, (top, bottom) = plt.subplots(1, 2, figsize=(10, 4.5))
    points = top.scatter(ey, ex, c=time, s=1, cmap="viridis")
    top.plot([0], [0], "k+", ms=10, label="zero error")
    top.set_xlabel("east error y - y^ [m]")
    top.set_ylabel("north error x - x^ [m]")
    top.set_aspect("equal", adjustable="datalim")
    top.grid(True, alpha=0.3)
    top.legend(loc="best", fontsize=8)
    fig.colorbar(points, ax=top, label="time [s]")
    if "estimator.P_x" in result.columns and "estimator.P_y" in result.columns:
        # the estimator's own claim: +-3 sigma of each error (diagonal of P)
        for error, variance, colour, axis in ((ex, "estimator.P_x", "C0", "x"),
                                              (ey, "estimator.P_y", "C1", "y")):
            band = 3.0 * np.sqrt(result.column(variance))
            bottom.fill_between(time, -band, band, color=colour, alpha=0.15, lw=0,
                                label=f"+-3 sigma_{axis} (EKF's P)")
            bottom.plot(time, error, colour, lw=1, label=f"{axis} - {axis}^")
    else:
        bottom.plot(time, np.hypot(ex, ey), "C0", label="|x-y error|")
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("x-y estimation error [m]")
    bottom.grid(True, alpha=0.3)
    bottom.legend(loc="best", fontsize=8)
    fig.suptitle(f"Figure 7: error between the true and the EKF-estimated position, {time[-1]:.0f} s")
    save_figure(fig, path, command)


def path_figure(result: RunResult, path: Path, command: str) -> None:
    """Top-down view: desired circle and actual path (as the paper's Figure 9)."""
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(result.column("guidance.y_d"), result.column("guidance.x_d"), "k--", label="desired path")
    ax.plot(result.column("plant.y"), result.column("plant.x"), "C0", lw=1, label="actual (true)")
    if "estimator.x" in result.columns:
        ax.plot(result.column("estimator.y"), result.column("estimator.x"), "C1:", lw=1,
                label="EKF estimate")
    ax.plot([result.column("plant.y")[0]], [result.column("plant.x")[0]], "ko", label="start")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Top-down path in the x-y plane")
    save_figure(fig, path, command)


def tracking_error_figure(result: RunResult, path: Path, command: str) -> None:
    """The 3-D position error over the whole run, log scale, with the 0.5 m settling
    band and the 0.3 m band of the missions' acceptance."""
    time = result.column("time")
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(time, np.maximum(position_error(result), 1e-6), "C0", lw=1, label="|p - p_d| (true)")
    if "estimator.x" in result.columns:
        ax.plot(time, np.maximum(position_error(result, "estimator"), 1e-6), "C1:", lw=1,
                label="|p^ - p_d| (EKF estimate)")
    for band, style in ((0.5, "--"), (0.3, ":")):
        ax.axhline(band, color="0.4", lw=0.8, ls=style, label=f"{band} m")
    ax.set_yscale("log")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [m]")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("Position error against the reference, whole run")
    save_figure(fig, path, command)


def write_figures(result: RunResult, directory: Path, command: str) -> list[Path]:
    """Every figure the run's signals allow, each under its name in FIGURE_FILES."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    makers = dict(zip(FIGURE_FILES, (position_figure, velocity_figure, control_figure, path_figure,
                                     heading_figure, tracking_error_figure, ekf_error_figure)))
    if "estimator.x" not in result.columns:
        del makers["fig7_ekf_error.png"]
    if len(result.column("time")) < 2 or "plant.x" not in result.columns or "guidance.x_d" not in result.columns:
        return written
    for name, maker in makers.items():
        maker(result, directory / name, command)
        written.append(directory / name)
    return written
