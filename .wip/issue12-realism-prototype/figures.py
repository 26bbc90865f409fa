"""The figures of README.md, from the runs stored by evaluate.py (results/runs/*.npz).

    /work/main/.venv/bin/python figures.py      -> results/fig_*.png
"""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from stats import nees_band

HERE = Path(__file__).resolve().parent
RUNS = HERE / "results" / "runs"
OUT = HERE / "results"
COMMAND = "made by: /work/main/.venv/bin/python figures.py (runs of evaluate.py)"


def load(name: str, seed: int = 0):
    path = RUNS / f"{name}_seed{seed}.npz"
    return np.load(path) if path.exists() else None


def footer(fig) -> None:
    fig.text(0.99, 0.005, COMMAND, ha="right", va="bottom", fontsize=7, color="0.4")


def fig_paths() -> None:
    panels = [("paper_ekf_scale_4", "today's EKF, hydro_scale 4, no DVL"),
              ("adaptive_no_dvl_scale_4", "adaptive EKF, hydro_scale 4, no DVL"),
              ("paper_ekf_current", "today's EKF, current 0.1 m/s + GM"),
              ("adaptive_dvl_current", "adaptive EKF + DVL, current 0.1 m/s + GM"),
              ("adaptive_dvl_surge_drag_x2_sway_x0.5", "adaptive EKF + DVL, drag x2 / x0.5"),
              ("adaptive_realistic", "adaptive EKF + DVL, realistic plant (seed 0)")]
    fig, axes = plt.subplots(2, 3, figsize=(15, 10))
    for ax, (name, title) in zip(axes.flat, panels):
        d = load(name)
        if d is None:
            ax.set_title(f"{name}: not run")
            continue
        ax.plot(d["desired"][:, 1], d["desired"][:, 0], "k--", lw=1, label="desired")
        ax.plot(d["true"][:, 7], d["true"][:, 6], "C0", lw=1.2, label="true")
        ax.plot(d["estimate"][:, 7], d["estimate"][:, 6], "C1", lw=0.8, label="estimated")
        late = d["time"] >= 100.0
        rms = np.sqrt(np.mean(d["true_error"][late] ** 2))          # at every point
        ax.set_title(f"{title}\nRMS true error (t >= 100 s) {rms:.3f} m", fontsize=10)
        ax.set_xlabel("east y [m]")
        ax.set_ylabel("north x [m]")
        ax.axis("equal")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(loc="upper right", fontsize=8)
    fig.suptitle("True and estimated paths (top view) against the desired circle, 300 s")
    footer(fig)
    fig.tight_layout(rect=(0, 0.01, 1, 0.97))
    fig.savefig(OUT / "fig_paths.png", dpi=110)
    plt.close(fig)


def fig_errors() -> None:
    fig, ax = plt.subplots(1, 1, figsize=(11, 5.5))
    for name, label in [("paper", "today's run (twin: scale 1, today's EKF)"),
                        ("paper_ekf_scale_4", "today's EKF, scale 4"),
                        ("paper_ekf_current", "today's EKF, current"),
                        ("adaptive_no_dvl_scale_4", "adaptive, scale 4, no DVL"),
                        ("adaptive_no_dvl_scale_0.5", "adaptive, scale 0.5, no DVL"),
                        ("adaptive_dvl_current", "adaptive + DVL, current"),
                        ("adaptive_dvl_surge_drag_x2_sway_x0.5", "adaptive + DVL, drag x2/x0.5"),
                        ("adaptive_realistic", "adaptive + DVL, realistic (seed 0)")]:
        d = load(name)
        if d is not None:
            ax.semilogy(d["time"], np.maximum(d["true_error"], 1e-4), lw=0.9, label=label)
    ax.axhline(0.5, color="k", lw=0.6, ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("true position error |p - p_d| [m]")
    ax.set_ylim(1e-3, 100)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=2)
    ax.set_title("True position error over time (the 0.5 m settling band dotted)")
    footer(fig)
    fig.tight_layout()
    fig.savefig(OUT / "fig_true_error.png", dpi=110)
    plt.close(fig)


def _band_plot(ax, d, name: str, truth_label: str = "truth", scale: float = 1.0, unit: str = "") -> None:
    names = list(d["names"])
    i = names.index(name)
    t, x, s = d["time_dec"], d["estimate"][:, i] * scale, d["sigma"][:, i] * scale
    ax.fill_between(t, x - 2 * s, x + 2 * s, color="C0", alpha=0.25, lw=0, label="+-2 sigma")
    ax.plot(t, x, "C0", lw=1, label="estimate")
    truth = d["truth_aug"][:, i] * scale
    if np.any(np.isfinite(truth)):
        ax.plot(t, truth, "k--", lw=1, label=truth_label)
    ax.set_title(f"{name} {unit}", fontsize=9)
    ax.grid(alpha=0.3)


def fig_augmented() -> None:
    fig, axes = plt.subplots(3, 3, figsize=(15, 11))
    a = load("adaptive_no_dvl_scale_4")
    b = load("adaptive_dvl_surge_drag_x2_sway_x0.5")
    c = load("adaptive_dvl_current")
    r = load("adaptive_realistic")
    spec = [(a, "log_scale", 1.0, "(no DVL, true ln 4; log time axis)", True),
            (b, "log_drag_u", 1.0, "(DVL, true ln 2)", True),
            (b, "log_drag_v", 1.0, "(DVL, true ln 0.5)", True),
            (c, "current_north", 1.0, "m/s (DVL)", False),
            (c, "current_east", 1.0, "m/s (DVL)", False),
            (r, "compass_bias", 180 / np.pi, "deg (realistic; consider state: not observable)", False),
            (r, "gyro_bias_p", 180 / np.pi, "deg/s (realistic)", False),
            (r, "gyro_bias_r", 180 / np.pi, "deg/s (realistic)", False),
            (r, "current_north", 1.0, "m/s (realistic)", False)]
    for ax, (d, name, scale, unit, logt) in zip(axes.flat, spec):
        if d is None:
            continue
        _band_plot(ax, d, name, scale=scale, unit=unit)
        if logt:
            ax.set_xscale("log")
            ax.set_xlim(0.05, 300)
        ax.set_xlabel("time [s]")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("Augmented states converging, estimate +-2 sigma against the truth (seed 0)")
    footer(fig)
    fig.tight_layout(rect=(0, 0.01, 1, 0.97))
    fig.savefig(OUT / "fig_augmented.png", dpi=110)
    plt.close(fig)


def fig_nees() -> None:
    fig, axes = plt.subplots(2, 2, figsize=(14, 9))
    summary = {row["case"]: row for row in json.loads((OUT / "summary.json").read_text())} \
        if (OUT / "summary.json").exists() else {}
    for ax, (name, key, title) in zip(axes.flat, [
            ("matched_no_dvl", "nees_all", "matched twin, no DVL: all 13 states"),
            ("matched_dvl", "nees_all", "matched twin, DVL: all states with a truth"),
            ("matched_dvl", "nees_vehicle", "matched twin, DVL: the 12 vehicle states"),
            ("adaptive_realistic", "nees_vehicle", "realistic plant: the 12 vehicle states")]):
        seeds = sorted(int(p.stem.split("seed")[1]) for p in RUNS.glob(f"{name}_seed*.npz"))
        if not seeds:
            continue
        series = np.array([np.load(RUNS / f"{name}_seed{s}.npz")[key] for s in seeds])
        t = np.load(RUNS / f"{name}_seed{seeds[0]}.npz")["time"]
        dim = summary.get(name, {}).get(f"{key}_dim", 12)
        avg = series.mean(axis=0)
        for row in series[:3]:
            ax.plot(t[1:], row[1:], color="0.7", lw=0.4)
        ax.plot(t[1:], avg[1:], "C0", lw=1, label=f"average over {len(seeds)} seeds")
        lo, hi = nees_band(dim, len(seeds))
        ax.axhspan(lo, hi, color="C2", alpha=0.25, label=f"95 % band chi2({len(seeds)}x{dim})/{len(seeds)}")
        ax.axhline(dim, color="C2", lw=0.8)
        ax.axhline(3 * dim, color="C3", lw=0.8, ls="--", label="3 n")
        ax.set_yscale("log")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("NEES")
        inside = np.mean((avg[1:] >= lo) & (avg[1:] <= hi))
        ax.set_title(f"{title} (n = {dim}); average in band {100 * inside:.0f} % of the time", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("NEES over time (grey: single seeds)")
    footer(fig)
    fig.tight_layout(rect=(0, 0.01, 1, 0.97))
    fig.savefig(OUT / "fig_nees.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    fig_paths()
    fig_errors()
    fig_augmented()
    fig_nees()
    print("figures written to", OUT)
