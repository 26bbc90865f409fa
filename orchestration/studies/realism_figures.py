"""Figures of the realism study (orchestration/studies/realism.py): per case, and overviews.

Per case (``<case>.png``, seed 0): the true and estimated paths of the new estimator
and of the paper's EKF on the same plant; the true position error over time, both;
the augmented states with +-2 sigma against their truth; NEES over time with the
chi-square band of one run and, for seeded cases, of the ensemble average.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from subjugator.reports.consistency import NEES_DIM, chi2_band  # noqa: E402
from subjugator.reports.plots import save_figure  # noqa: E402

COMMAND = "make realism (subjugator study realism)"
DECIMATE = 10
#: Augmented outputs and the plant's truth output (None: the case's known parameter).
TRUTH = {"current_north": "plant.current_true_north", "current_east": "plant.current_true_east",
         "gyro_bias_p": "plant.gyro_bias_true_p", "gyro_bias_q": "plant.gyro_bias_true_q",
         "gyro_bias_r": "plant.gyro_bias_true_r", "compass_bias": "plant.compass_bias_true"}


def _augmented(series: dict) -> list[str]:
    names = [c[len("estimator."):] for c in series if c.startswith("estimator.")
             and not c.startswith("estimator.sigma_") and f"estimator.sigma_{c[len('estimator.'):]}" in series]
    return [n for n in names if np.any(series[f"estimator.sigma_{n}"] > 0.0)]


def case_figure(case, series: dict, twin: dict | None, ensemble: np.ndarray, path: Path) -> None:
    t = series["time"]
    k = slice(None, None, DECIMATE)
    augmented = _augmented(series)
    panels = augmented[:18]
    rows = 1 + max(1, math.ceil(len(panels) / 9))
    fig = plt.figure(figsize=(15, 4.5 * rows))
    grid = fig.add_gridspec(rows, 3)
    ax = fig.add_subplot(grid[0, 0])
    ax.plot(series["guidance.y_d"][k], series["guidance.x_d"][k], "k--", lw=1, label="desired")
    ax.plot(series["plant.y"][k], series["plant.x"][k], "C0", lw=1, label="true (new estimator in loop)")
    ax.plot(series["estimator.y"][k], series["estimator.x"][k], "C1:", lw=1, label="estimated (new)")
    if twin is not None:
        ax.plot(twin["plant.y"][k], twin["plant.x"][k], "C3", lw=0.8, alpha=0.7, label="true (paper EKF in loop)")
        ax.plot(twin["estimator.y"][k], twin["estimator.x"][k], "C2:", lw=0.8, label="estimated (paper EKF)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_title("paths, seed 0")
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)
    ax = fig.add_subplot(grid[0, 1])
    ax.semilogy(t[k], np.maximum(series["error"][k], 1e-4), "C0", lw=1, label="new estimator")
    if twin is not None:
        ax.semilogy(twin["time"][k], np.maximum(twin["error"][k], 1e-4), "C3", lw=1, label="paper EKF")
    if case.target_rms_m is not None:
        ax.axhline(case.target_rms_m, color="k", ls=":", lw=1, label=f"target RMS {case.target_rms_m} m (t >= 100 s)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("true position error |p - p_d| [m]")
    ax.set_title("true error over time")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3, which="both")
    ax = fig.add_subplot(grid[0, 2])
    low, high = chi2_band(NEES_DIM)
    ax.semilogy(t[1:][k], series["nees"][1:][k], "C0", lw=0.6, alpha=0.7, label="NEES, seed 0")
    if twin is not None:
        ax.semilogy(twin["time"][1:][k], twin["nees"][1:][k], "C3", lw=0.6, alpha=0.6,
                    label="paper EKF (diagonal of P)")
    seeds = len(case.seeds)
    if seeds > 1:
        band = chi2_band(NEES_DIM, seeds)
        ax.semilogy(t[1:][k], ensemble[1:][k], "k", lw=1, label=f"average of {seeds} seeds")
        ax.axhspan(*band, color="g", alpha=0.25, label=f"95 % band of the average [{band[0]:.1f}, {band[1]:.1f}]")
    ax.axhspan(low, high, color="g", alpha=0.1, label=f"95 % band, one run [{low:.1f}, {high:.1f}]")
    ax.axhline(3 * NEES_DIM, color="r", lw=1, label="3 n = 36")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("NEES (12 vehicle states)")
    ax.set_title("consistency")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3, which="both")
    columns = min(max(len(panels), 1), 9)
    sub = grid[1:, :].subgridspec(rows - 1, columns)
    for i, name in enumerate(panels):
        ax = fig.add_subplot(sub[i // columns, i % columns])
        value, sigma = series[f"estimator.{name}"], series[f"estimator.sigma_{name}"]
        ax.fill_between(t[k], (value - 2 * sigma)[k], (value + 2 * sigma)[k], color="C1", alpha=0.25, lw=0)
        ax.plot(t[k], value[k], "C1", lw=1, label="estimate +-2 sigma")
        truth = TRUTH.get(name)
        if truth in series:
            ax.plot(t[k], series[truth][k], "k--", lw=1, label="truth (plant output)")
        elif name in case.log_scales:
            ax.axhline(case.log_scales[name], color="k", ls="--", lw=1, label="plant parameter")
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("t [s]", fontsize=7)
        ax.grid(True, alpha=0.3)
        if i == 0 or (name in TRUTH and TRUTH[name] in series and not any(
                TRUTH.get(p) in series for p in panels[:i])):
            ax.legend(fontsize=6)
    fig.suptitle(f"realism, case {case.name} (systems/{case.system}.ssd, 300 s, EKF in the loop)")
    save_figure(fig, path, COMMAND)


def overview_figures(rows: list[dict], ensembles: dict, out: Path) -> None:
    """One bar chart of every case's RMS (new vs paper EKF) against its target."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    names = [r["case"] for r in rows]
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["rms_after_100_worst_m"] for r in rows], 0.4, label="new estimator (worst seed)")
    ax.bar(x + 0.2, [r["paper_ekf"]["rms_after_100_m"] if "paper_ekf" in r else np.nan for r in rows], 0.4,
           color="C3", label="paper EKF, same plant")
    for i, r in enumerate(rows):
        if r["target_rms_m"] is not None:
            ax.plot([i - 0.4, i + 0.4], [r["target_rms_m"]] * 2, "k", lw=2)
    ax.set_yscale("log")
    ax.set_xticks(x, names, rotation=25, ha="right", fontsize=8)
    ax.set_ylabel("true position error RMS, t >= 100 s [m]")
    ax.set_title("realism acceptance: true error (black bars: targets)")
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3, which="both")
    save_figure(fig, out / "overview_rms.png", COMMAND)
