"""The fit report: the estimates with 1-sigma, the prediction errors on held-out runs, and
the correlations between the parameters (Markdown and figures).

Prediction errors are against the held-out runs' sensors (no true state): one-step is the
model run from the measured state over one DVL ping (0.2 s) at a time; free-run is the
model run once from the measured state at the start of the run's first ``free_run`` s,
under the logged commands alone.  A held-out run's own sensor biases and current are not
known: the model takes zero bias and the mean current of the fit runs (:func:`mean_current`).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from subjugator.reports.files import atomic_path

from . import model, output_error
from .identify import Identification
from .records import MEASURED, Record

ONE_STEP_S = 0.2
FREE_RUN_S = 60.0
UNITS = {"u": "m/s", "v": "m/s", "w": "m/s", "p": "rad/s", "q": "rad/s", "r": "rad/s", "z": "m", "roll": "rad",
         "pitch": "rad", "yaw": "rad"}


def mean_current(fit: output_error.Fit) -> tuple[float, float]:
    """The mean of the current estimates of every block of the fit runs (NED north, east)."""
    currents = np.vstack([n.currents for n in fit.nuisances if len(n.currents)])
    return float(currents[:, 0].mean()), float(currents[:, 1].mean())


def prediction_rms(theta: np.ndarray, record: Record, horizon: float, deadband: float,
                   current: tuple[float, float]) -> dict[str, float]:
    """RMS sensor-minus-model over windows of ``horizon`` s (no biases, the given current)."""
    spans = output_error.windows(record, horizon)
    simulator = model.Simulator(theta, record.step, deadband, current)
    pooled = {q: [] for q in MEASURED}
    thrust = None
    for start, end in spans:
        errors, thrust = output_error.window_errors(simulator, record, start, end, np.zeros(4), thrust)
        for q, e in errors.items():
            pooled[q].append(e)
    return {q: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) if v and sum(map(len, v)) else float("nan")
            for q, v in pooled.items()}


def free_run(theta: np.ndarray, record: Record, seconds: float, deadband: float,
             current: tuple[float, float]) -> tuple[int, np.ndarray]:
    """(first row, states) of the model run from the measured state over ``seconds``."""
    spans = output_error.windows(record, seconds)
    start, end = spans[0]
    simulator = model.Simulator(theta, record.step, deadband, current)
    states, _ = simulator.run(output_error.initial_state(record, start, np.zeros(4)), record.commands[start:end + 1])
    return start, states


def write_report(result: Identification, held_out: list[Record], out: Path, command: str,
                 deadband: float = 0.0) -> Path:
    """report.md and its figures into ``out``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fit = result.fit
    lines = ["# Identification report", "", f"Command: `{command}`", "",
             "Fit runs: " + ", ".join(r.name for r in result.records) + "; held out: "
             + (", ".join(r.name for r in held_out) or "none") + ".", "",
             "Excitation (RMS measured velocity or rate): "
             + ", ".join(f"{d} {v:.3g}" for d, v in result.excitation.items()) + ".", "",
             "## Estimates", "", "| parameter | estimate | 1-sigma | unit |", "|---|---|---|---|"]
    for i, p in enumerate(model.PARAMETERS):
        sigma = "fixed" if p.name in result.fixed else f"{fit.sigma[i]:.4g}"
        lines.append(f"| {p.name} | {fit.theta[i]:.5g} | {sigma} | {p.unit} |")
    lines += ["", model.split_note(), "",
              "1-sigma: sigma^2 (J'J)^-1 at the solution (white-residual assumption; the residuals of a "
              "closed-loop run with unmodelled forces are coloured, so these are lower bounds).", "",
              "Nuisances per fit run (gyro p q r and compass biases; current per block, NED m/s):", ""]
    for record, nuisance in zip(result.records, fit.nuisances):
        lines.append(f"- {record.name}: biases {np.round(nuisance.biases, 5).tolist()}, currents "
                     f"{np.round(nuisance.currents, 3).tolist()}")
    lines += ["", "Fit: " + "; ".join(fit.history), "",
              "Residual RMS of the fit: " + ", ".join(f"{q} {v:.3g} {UNITS[q]}" for q, v in fit.residual_rms.items()),
              "", "## Prediction errors on held-out runs", ""]
    if held_out:
        lines += [f"Current assumed: the fit runs' mean, {np.round(mean_current(fit), 3).tolist()} m/s NED.", "",
                  "| run | kind | " + " | ".join(f"{q} ({UNITS[q]})" for q in MEASURED) + " |",
                  "|---|---|" + "---|" * len(MEASURED)]
        for record in held_out:
            for label, horizon in ((f"one-step ({ONE_STEP_S:g} s)", ONE_STEP_S), (f"free-run ({FREE_RUN_S:g} s)",
                                                                                  FREE_RUN_S)):
                rms = prediction_rms(fit.theta, record, horizon, deadband, mean_current(fit))
                lines.append(f"| {record.name} | {label} | " + " | ".join(f"{rms[q]:.3g}" for q in MEASURED) + " |")
        figure, axes = plt.subplots(len(held_out), 3, figsize=(12, 3.2 * len(held_out)), squeeze=False)
        for row, record in enumerate(held_out):
            start, states = free_run(fit.theta, record, FREE_RUN_S, deadband, mean_current(fit))
            time = record.time[start:start + len(states)] - record.time[start]
            for column, (quantity, scale, unit) in enumerate((("u", 1.0, "m/s"), ("z", 1.0, "m"),
                                                              ("yaw", 180 / np.pi, "deg"))):
                axis = axes[row, column]
                rows = record.samples[quantity]
                rows = rows[(rows >= start) & (rows < start + len(states))]
                axis.plot(record.time[rows] - record.time[start], record.values[quantity][rows] * scale, ".",
                          ms=2, label="sensor")
                axis.plot(time, states[:, model.STATE_INDEX[quantity]] * scale, label="model, free run")
                axis.set_title(f"{record.name}: {quantity}")
                axis.set_xlabel("s")
                axis.set_ylabel(unit)
                axis.legend(fontsize=7)
        figure.tight_layout()
        with atomic_path(out / "free_run.png") as partial:
            figure.savefig(partial, dpi=110, format="png")
        plt.close(figure)
        lines += ["", "![free run](free_run.png)"]
    else:
        lines.append("No held-out run was given (--holdout RUN).")
    names = [model.NAMES[i] for i in fit.free]
    figure, axis = plt.subplots(figsize=(9, 8))
    image = axis.imshow(fit.correlation, vmin=-1, vmax=1, cmap="RdBu_r")
    axis.set_xticks(range(len(names)), names, rotation=90, fontsize=7)
    axis.set_yticks(range(len(names)), names, fontsize=7)
    figure.colorbar(image, ax=axis, label="correlation")
    figure.tight_layout()
    with atomic_path(out / "correlation.png") as partial:
        figure.savefig(partial, dpi=110, format="png")
    plt.close(figure)
    strong = [(names[i], names[j], fit.correlation[i, j]) for i in range(len(names)) for j in range(i)
              if abs(fit.correlation[i, j]) > 0.8]
    lines += ["", "## Parameter correlations", "", "![correlations](correlation.png)", "",
              "Pairs with |correlation| > 0.8: " + (", ".join(f"{a}/{b} {c:+.2f}" for a, b, c in strong) or "none")
              + "."]
    path = out / "report.md"
    with atomic_path(path) as partial:
        partial.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
