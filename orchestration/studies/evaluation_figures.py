"""Figures of the evaluation (orchestration/studies/evaluation_report.py), every axis
labelled with its unit and every mean shown with its 95 % bootstrap interval:

* ``metrics.png``: each metric's mean per candidate with its interval, the worst run marked;
* ``itae_by_scenario.png``: the ITAE of each candidate on each scenario, mean and interval;
* ``nees_ensemble.png``: the ensemble NEES per instant of each scenario against its 95 %
  band, for the SMC with each estimator.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from subjugator.reports.plots import save_figure  # noqa: E402

from . import evaluation  # noqa: E402
from .inference import bootstrap_ci  # noqa: E402

COMMAND = "make evaluate (subjugator study evaluate)"
COLOURS = {c: f"C{i}" for i, c in enumerate(evaluation.CANDIDATES)}


def _metrics_figure(rows: list[dict], path: Path) -> None:
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, metric in zip(axes.flat, evaluation.METRICS):
        chosen = [r for r in rows if r["metric"] == metric.key and "mean" in r]
        x = np.arange(len(chosen))
        for i, r in enumerate(chosen):
            colour = COLOURS[r["candidate"]]
            ax.errorbar(i, r["mean"], yerr=[[r["mean"] - r["ci_low"]], [r["ci_high"] - r["mean"]]],
                        fmt="o", color=colour, capsize=4)
            ax.plot(i, r["worst"], "x", color=colour, ms=7)
        ax.set_xticks(x, [r["candidate"] for r in chosen], rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(f"{metric.label} [{metric.unit}]")
        ax.set_title(f"{metric.label}: mean, 95 % CI (bars), worst (x)", fontsize=9)
        if metric.key in ("itae_m_s2", "thrust_tv_N_per_s") and chosen and min(r["ci_low"] for r in chosen) > 0:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    save_figure(fig, path, COMMAND)


def _itae_figure(observed: dict, path: Path) -> None:
    scenarios = list(dict.fromkeys(k[0] for runs in observed.values() for k in runs))
    fig, ax = plt.subplots(figsize=(max(8.0, 1.1 * len(scenarios)), 5))
    width = 0.8 / max(len(observed), 1)
    for j, (candidate, runs) in enumerate(observed.items()):
        for i, scenario in enumerate(scenarios):
            values = [m["itae_m_s2"] for k, m in runs.items() if k[0] == scenario and m is not None]
            if not values:
                continue
            mean = float(np.mean(values))
            low, high = bootstrap_ci(values)
            ax.errorbar(i - 0.4 + (j + 0.5) * width, mean, yerr=[[mean - low], [high - mean]], fmt="o", ms=4,
                        color=COLOURS[candidate], capsize=2, label=candidate if i == 0 else None)
    ax.set_xticks(np.arange(len(scenarios)), scenarios, rotation=30, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("ITAE of the true position error [m s^2]")
    ax.set_title("ITAE per scenario: mean over the seeds and its 95 % bootstrap CI")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=2)
    save_figure(fig, path, COMMAND)


def _nees_figure(arrays: dict, found: dict, path: Path) -> bool:
    scenarios = [s for s in found if any(c.startswith("smc+") for c in found[s])]
    if not scenarios:
        return False
    columns = min(3, len(scenarios))
    rows = (len(scenarios) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(4.6 * columns, 3.2 * rows), squeeze=False)
    for ax, scenario in zip(axes.flat, scenarios):
        for candidate in ("smc+adaptive", "smc+ekf"):
            runs = [r for r in arrays.get((scenario, candidate), []) if "nees" in r]
            if len(runs) < 2:
                continue
            ensemble = np.mean([r["nees"] for r in runs], axis=0)
            step = float(runs[0]["time"][1] - runs[0]["time"][0]) / evaluation.SERIES_EVERY
            t = np.arange(len(ensemble)) * step
            report = found[scenario][candidate]
            ax.semilogy(t[1:], ensemble[1:], lw=0.7, color=COLOURS[candidate],
                        label=f"{candidate}: {100 * report['nees']['inside']:.0f} % in band")
        low, high = next(iter(found[scenario].values()))["nees_band_95"]
        ax.axhspan(low, high, color="0.5", alpha=0.25, label="95 % band of the average")
        ax.set_title(scenario, fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("ensemble NEES [1] (n = 12)")
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(scenarios):]:
        ax.axis("off")
    save_figure(fig, path, COMMAND)
    return True


def write_figures(out: Path, rows: list[dict], observed: dict, arrays: dict, found: dict) -> list[str]:
    """The figures, their file names in order."""
    names = ["metrics.png", "itae_by_scenario.png"]
    _metrics_figure(rows, out / names[0])
    _itae_figure(observed, out / names[1])
    if _nees_figure(arrays, found, out / "nees_ensemble.png"):
        names.append("nees_ensemble.png")
    return names
