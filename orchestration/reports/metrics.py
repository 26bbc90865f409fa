"""The figures of merit of a run (issue: metrics.json), from its recorded signals."""
from __future__ import annotations

import math

import numpy as np

from orchestration.engine.result import RunResult
from orchestration.reports.consistency import consistency_metrics

#: Position error below which the vehicle counts as on the path (m).
SETTLING_BAND_M = 0.5
#: The settling window ends with the first lap (s), as the paper's 11 s does.
FIRST_LAP_S = 100.0
#: Default bound on the true position error after settling (m): twice the settling band.  A
#: vehicle farther from the path than this once it had reached it has lost the path (issue
#: 12: 57 m off in a 0.2 m/s current was reported "ok"); `subjugator run --tracking-bound`.
TRACKING_BOUND_M = 1.0
#: Outputs of the HIL proxy (fmus/controller/hil_proxy_fmu.py) that count events over the run.
HIL_COUNTERS = (".missed_deadlines", ".rejected_replies", ".late_replies")
MOTORS = ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")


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


def tracking_lost(time: np.ndarray, error: np.ndarray, settle: float | None,
                  bound: float = TRACKING_BOUND_M) -> str | None:
    """Why the vehicle lost the path, or None: its true position error exceeded ``bound``
    after settling, or it never settled although the run covered the settling window.
    A shorter run that has not settled yet is not judged."""
    if not math.isfinite(bound):
        return None
    if settle is None:
        if time[-1] < FIRST_LAP_S - 1e-9:
            return None
        return (f"tracking lost: the true position error never stayed below {SETTLING_BAND_M:g} m "
                f"in the first {FIRST_LAP_S:g} s (final error {float(error[-1]):.3g} m)")
    after = np.flatnonzero((time >= settle - 1e-9) & (error > bound))
    if len(after) == 0:
        return None
    first = after[0]
    return (f"tracking lost: true position error {float(error[first]):.3g} m at t = {float(time[first]):.6g} s "
            f"exceeds the bound {bound:g} m after settling at {settle:g} s "
            f"(largest {float(np.max(error[time >= settle - 1e-9])):.3g} m)")


def _integral(values: np.ndarray, time: np.ndarray) -> float:
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(time)))


def total_variation(time: np.ndarray, forces: np.ndarray, after: float) -> float:
    """Mean over motors of sum |delta f| / duration, from ``after`` on (N/s)."""
    keep = time >= after
    if keep.sum() < 2:
        return float("nan")
    duration = time[keep][-1] - time[keep][0]
    return float(np.mean(np.sum(np.abs(np.diff(forces[keep], axis=0)), axis=0)) / duration)


#: Each group of metrics and the signals it needs (besides time).
TRACKING_SIGNALS = ("plant.x", "plant.y", "plant.z", "guidance.x_d", "guidance.y_d", "guidance.z_d")
THRUST_SIGNALS = tuple(f"plant.applied_{m}" for m in MOTORS)
ESTIMATE_SIGNALS = ("estimator.x", "estimator.y", "plant.x", "plant.y")


def compute_metrics(result: RunResult, tracking_bound: float = TRACKING_BOUND_M) -> dict[str, object]:
    """metrics.json's figures.  A metric whose signals a component of the run does not
    offer (a replacement's choice) is listed under "unavailable" with what it needs;
    one whose component the system does not have (no estimator) is left out.
    ``tracking_bound``: see :func:`tracking_lost` (inf: not checked)."""
    time = result.column("time")
    metrics: dict[str, object] = {"status": "ok" if result.ok else "failed",
                                  "stop_time_s": float(time[-1]) if len(time) else 0.0}
    if not result.ok:
        metrics["error"] = str(result.error)
    unavailable: dict[str, list[str]] = {}

    def usable(names: tuple[str, ...], *metric_names: str) -> bool:
        missing = [n for n in names if n not in result.columns]
        if any(n.split(".")[0] not in result.order for n in missing):
            return False
        for name in metric_names if missing else ():
            unavailable[name] = missing
        return len(time) >= 2 and not missing

    settle = None
    if usable(TRACKING_SIGNALS, "settling_time_s", "iae_m_s", "itae_m_s2", "final_position_error_m"):
        error = position_error(result)
        settle = settling_time(time, error)
        metrics["settling_time_s"] = settle
        metrics["iae_m_s"] = _integral(error, time)
        metrics["itae_m_s2"] = _integral(time * error, time)
        metrics["final_position_error_m"] = float(error[-1])
        lost = tracking_lost(time, error, settle, tracking_bound)
        if lost:
            metrics["tracking_lost"] = lost
    if usable(THRUST_SIGNALS, "max_abs_thrust_N", "thrust_total_variation_N_per_s"):
        forces = np.column_stack([result.column(name) for name in THRUST_SIGNALS])
        metrics["max_abs_thrust_N"] = float(np.max(np.abs(forces)))
        metrics["thrust_total_variation_N_per_s"] = total_variation(
            time, forces, settle if settle is not None else time[0])
    if usable(ESTIMATE_SIGNALS, "ekf_xy_error_rms_m", "ekf_xy_error_max_m", "ekf_xy_error_final_m"):
        xy = np.hypot(result.column("estimator.x") - result.column("plant.x"),
                      result.column("estimator.y") - result.column("plant.y"))
        metrics["ekf_xy_error_rms_m"] = float(np.sqrt(np.mean(xy ** 2)))
        metrics["ekf_xy_error_max_m"] = float(np.max(xy))
        metrics["ekf_xy_error_final_m"] = float(xy[-1])
    metrics.update(consistency_metrics(result))
    metrics["wall_time_s"] = result.wall_time_s
    metrics["steps"] = result.steps
    for column in result.columns:        # counters of a hardware-in-the-loop proxy, at the end of the run
        if column.endswith(HIL_COUNTERS) and len(time):
            metrics[column] = int(result.column(column)[-1])
    if unavailable and len(time) >= 2:
        metrics["unavailable"] = {name: f"needs {', '.join(missing)}" for name, missing in unavailable.items()}
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in metrics.items()}


def run_metrics(result: RunResult, command: str, algorithm: str,
                tracking_bound: float = TRACKING_BOUND_M) -> dict:
    """metrics.json of a run, failed or not, with how it ended: a complete run whose vehicle
    lost the path has status "tracking_lost" (:func:`tracking_lost`)."""
    metrics = (compute_metrics(result, tracking_bound) if len(result.data)
               else {"status": "failed", "error": str(result.error)})
    metrics["command"] = command
    metrics["algorithm"] = algorithm
    metrics["order"] = result.order
    metrics["status"] = ("tracking_lost" if result.ok and "tracking_lost" in metrics else
                         "ok" if result.ok else
                         "interrupted" if isinstance(result.error, KeyboardInterrupt) else "failed")
    if not result.ok:
        metrics["error"] = str(result.error) or type(result.error).__name__
        if getattr(result.error, "details", None):
            metrics["error_details"] = result.error.details
    metrics["fmus_released"] = result.released
    if result.notices:
        metrics["notices"] = result.notices
    return metrics
