"""The figures of merit of a run (issue: metrics.json), from its recorded signals."""
from __future__ import annotations

import math

import numpy as np

from orchestration.engine.result import RunResult

#: Position error below which the vehicle counts as on the path (m).
SETTLING_BAND_M = 0.5
#: The settling window ends with the first lap (s), as the paper's 11 s does.
FIRST_LAP_S = 100.0
#: Outputs of the HIL proxy (fmus/controller/hil_proxy_fmu.py) that count events over the run.
HIL_COUNTERS = (".missed_deadlines", ".rejected_replies", ".late_replies")
MOTORS = ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")


def _has(result: RunResult, *names: str) -> bool:
    return all(n in result.columns for n in names)


def position_error(result: RunResult, source: str = "plant") -> np.ndarray:
    """3-D distance between the true (or any source's) position and the desired one."""
    actual = np.column_stack([result.column(f"{source}.{a}") for a in "xyz"])
    desired = np.column_stack([result.column(f"guidance.{a}_d") for a in "xyz"])
    return np.linalg.norm(actual - desired, axis=1)


def settling_time(time: np.ndarray, error: np.ndarray, band: float = SETTLING_BAND_M,
                  window_end: float = FIRST_LAP_S) -> float | None:
    """Earliest time after which ``error`` stays below ``band`` up to ``window_end``."""
    inside = time <= window_end + 1e-9
    outside = np.nonzero((error >= band) & inside)[0]
    if len(outside) == 0:
        return float(time[0])
    last = outside[-1]
    if last + 1 >= len(time) or not inside[last + 1]:
        return None                     # never settled inside the window
    return float(time[last + 1])


def _integral(values: np.ndarray, time: np.ndarray) -> float:
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(time)))


def total_variation(time: np.ndarray, forces: np.ndarray, after: float) -> float:
    """Mean over motors of sum |delta f| / duration, from ``after`` on (N/s)."""
    keep = time >= after
    if keep.sum() < 2:
        return float("nan")
    duration = time[keep][-1] - time[keep][0]
    return float(np.mean(np.sum(np.abs(np.diff(forces[keep], axis=0)), axis=0)) / duration)


def compute_metrics(result: RunResult) -> dict[str, object]:
    time = result.column("time")
    metrics: dict[str, object] = {"status": "ok" if result.ok else "failed",
                                  "stop_time_s": float(time[-1]) if len(time) else 0.0}
    if not result.ok:
        metrics["error"] = str(result.error)
    if len(time) >= 2 and _has(result, "plant.x", "guidance.x_d"):
        error = position_error(result)
        settle = settling_time(time, error)
        metrics["settling_time_s"] = settle
        metrics["iae_m_s"] = _integral(error, time)
        metrics["itae_m_s2"] = _integral(time * error, time)
        metrics["final_position_error_m"] = float(error[-1])
        forces = np.column_stack([result.column(f"plant.applied_{m}") for m in MOTORS])
        metrics["max_abs_thrust_N"] = float(np.max(np.abs(forces)))
        metrics["thrust_total_variation_N_per_s"] = total_variation(
            time, forces, settle if settle is not None else time[0])
    if len(time) >= 2 and _has(result, "estimator.x", "plant.x"):
        xy = np.hypot(result.column("estimator.x") - result.column("plant.x"),
                      result.column("estimator.y") - result.column("plant.y"))
        metrics["ekf_xy_error_rms_m"] = float(np.sqrt(np.mean(xy ** 2)))
        metrics["ekf_xy_error_max_m"] = float(np.max(xy))
        metrics["ekf_xy_error_final_m"] = float(xy[-1])
    metrics["wall_time_s"] = result.wall_time_s
    metrics["steps"] = result.steps
    for column in result.columns:        # counters of a hardware-in-the-loop proxy, at the end of the run
        if column.endswith(HIL_COUNTERS) and len(time):
            metrics[column] = int(result.column(column)[-1])
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in metrics.items()}
