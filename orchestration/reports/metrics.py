"""The figures of merit of a run (metrics.json), from its recorded signals.

Settling is measured per quantity, each the earliest time after which its
error stays inside a band up to the end of the first lap (``FIRST_LAP_S``):

* position: |p - p_d| < 0.5 m (3-D, NED), the table's ``settling_time_s``;
* velocity: |R123 nu_1..3 - p_d_dot| < 0.02 m/s (NED velocity against the
  reference's rate);
* heading: |wrap(psi - psi_d)| < 2 deg (and, for the approach, < 10 deg);
* combined: position and velocity both, the paper's "reaches the desired
  path for both position and velocity after 11 seconds" (IV.B).

The actuator figures are given over the whole run and after the position
settling time (the paper's "no unwanted chattering" is a claim about both):
the thrust's total variation, motor reversals (a force change larger than a
threshold, 150 N by default, within one communication step) and the time
each motor spends at its limit.  All are computed on the forces the plant
applied (``plant.applied_*``).
"""
from __future__ import annotations

import math

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.errors import ConfigurationError
from subjugator.reports.consistency import consistency_metrics

#: Position error below which the vehicle counts as on the path (m).
SETTLING_BAND_M = 0.5
#: Velocity error (NED, 3-D) below which the vehicle counts as on the path's speed (m/s).
VELOCITY_BAND_M_S = 0.02
#: Heading error below which the heading counts as settled (rad): 2 deg.
HEADING_BAND_RAD = math.radians(2.0)
#: A coarser heading band, for the approach (rad): 10 deg.
HEADING_APPROACH_BAND_RAD = math.radians(10.0)
#: The settling window ends with the first lap (s), as the paper's 11 s does.
FIRST_LAP_S = 100.0
#: Default bound on the true position error after settling (m): twice the settling band.  A
#: vehicle farther from the path than this once it had reached it has lost the path (a
#: 0.2 m/s current takes the paper's loop 57 m off, tests/system/test_tracking_lost.py);
#: `subjugator run --tracking-bound`.
TRACKING_BOUND_M = 1.0


def checked_tracking_bound(bound: float) -> float:
    """``bound`` (``--tracking-bound`` of subjugator run and sweep), refused unless it is a
    positive number of metres (inf: not checked)."""
    if not bound > 0.0:
        raise ConfigurationError(f"--tracking-bound {bound!r}: the bound must be a positive number of "
                                 f"metres (inf: not checked)")
    return bound
#: A change of one motor's force larger than this within one step is a reversal (N):
#: more than two thirds of the full swing of 2 x 107 N.
REVERSAL_THRESHOLD_N = 150.0
#: A motor whose |force| is within this of its limit counts as saturated (N).
SATURATION_TOLERANCE_N = 1e-6
#: The motors' limit (paper IV.B), unless the run says otherwise.
THRUST_LIMIT_N = 107.0
#: Outputs of the remote controller proxies, UDP and ROS 2 (fmus/controller/remote_proxy_fmu.py), that
#: count events over the run.
HIL_COUNTERS = (".missed_deadlines", ".rejected_replies", ".late_replies")
MOTORS = ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")


def position_error(result: RunResult, source: str = "plant") -> np.ndarray:
    """3-D distance between the true (or any source's) position and the desired one."""
    actual = np.column_stack([result.column(f"{source}.{a}") for a in "xyz"])
    desired = np.column_stack([result.column(f"guidance.{a}_d") for a in "xyz"])
    return np.linalg.norm(actual - desired, axis=1)


def ned_velocity(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray,
                 body: np.ndarray) -> np.ndarray:
    """R123 [u v w] of eqs 3-4 for every row (body velocities ``body``, n x 3), n x 3."""
    cf, sf, ct, st, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    u, v, w = body[:, 0], body[:, 1], body[:, 2]
    north = cp * ct * u + (cp * st * sf - sp * cf) * v + (sp * sf + cp * cf * st) * w
    east = sp * ct * u + (cp * cf + sf * st * sp) * v + (st * sp * cf - cp * sf) * w
    down = -st * u + ct * sf * v + ct * cf * w
    return np.column_stack([north, east, down])


def velocity_error(result: RunResult, source: str = "plant") -> np.ndarray:
    """3-D distance between the true NED velocity and the reference's rate (m/s)."""
    body = np.column_stack([result.column(f"{source}.{n}") for n in "uvw"])
    actual = ned_velocity(result.column(f"{source}.roll"), result.column(f"{source}.pitch"),
                          result.column(f"{source}.yaw"), body)
    desired = np.column_stack([result.column(f"guidance.{a}_d_dot") for a in "xyz"])
    return np.linalg.norm(actual - desired, axis=1)


def wrapped(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def heading_error(result: RunResult, source: str = "plant") -> np.ndarray:
    """|psi - psi_d| wrapped, rad."""
    return np.abs(wrapped(result.column(f"{source}.yaw") - result.column("guidance.yaw_d")))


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
    """Why the vehicle is not on the path, or None: it never settled (its true position error
    did not stay below the band up to the end of the settling window or of the run), or its
    error exceeded ``bound`` after settling, up to the end.  Whatever the run's length: a run
    too short to settle is not on the path either (``bound`` inf: not checked)."""
    if not math.isfinite(bound):
        return None
    if settle is None:
        end = float(time[-1])
        window = (f"up to t = {end:g} s, the end of the run" if end < FIRST_LAP_S - 1e-9 else
                  f"in the first {FIRST_LAP_S:g} s")
        hint = ("; a run that ends before the vehicle settles is not ok (--tracking-bound inf skips "
                "this check)" if end < FIRST_LAP_S - 1e-9 else "")
        return (f"tracking lost: the true position error never stayed below {SETTLING_BAND_M:g} m {window} "
                f"(final error {float(error[-1]):.3g} m){hint}")
    after = np.flatnonzero((time >= settle - 1e-9) & (error > bound))
    if len(after) == 0:
        return None
    first = after[0]
    return (f"tracking lost: true position error {float(error[first]):.3g} m at t = {float(time[first]):.6g} s "
            f"exceeds the bound {bound:g} m after settling at {settle:g} s "
            f"(largest {float(np.max(error[time >= settle - 1e-9])):.3g} m)")


def combined_settling(*times: float | None) -> float | None:
    """The time after which every one of several errors stays in its band: the latest."""
    return None if any(t is None for t in times) else max(times)


def _integral(values: np.ndarray, time: np.ndarray) -> float:
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(time)))


def total_variation(time: np.ndarray, forces: np.ndarray, after: float) -> float:
    """Mean over motors of sum |delta f| / duration, from ``after`` on (N/s)."""
    keep = time >= after
    if keep.sum() < 2:
        return float("nan")
    duration = time[keep][-1] - time[keep][0]
    return float(np.mean(np.sum(np.abs(np.diff(forces[keep], axis=0)), axis=0)) / duration)


def motor_reversals(time: np.ndarray, forces: np.ndarray, threshold: float = REVERSAL_THRESHOLD_N,
                    after: float | None = None) -> np.ndarray:
    """Per motor (column of ``forces``), how many steps change its force by more than
    ``threshold`` (N), counting the steps that end at or after ``after``."""
    jumps = np.abs(np.diff(forces, axis=0)) > threshold
    if after is not None:
        jumps &= (time[1:] >= after)[:, None]
    return jumps.sum(axis=0)


def saturation_time(time: np.ndarray, forces: np.ndarray, limit: float = THRUST_LIMIT_N,
                    after: float | None = None,
                    tolerance: float = SATURATION_TOLERANCE_N) -> np.ndarray:
    """Per motor, the time (s) it spends at its limit: a force recorded at t_k is held
    over [t_k, t_k+1] (the controller's zero-order hold), so each saturated row counts
    its following step; only steps that start at or after ``after`` count."""
    held = np.abs(forces[:-1]) >= limit - tolerance
    step = np.diff(time)
    if after is not None:
        held &= (time[:-1] >= after)[:, None]
    return (held * step[:, None]).sum(axis=0)


def max_after(time: np.ndarray, values: np.ndarray, after: float | None) -> float | None:
    """Largest value from ``after`` on (None if ``after`` is None)."""
    if after is None:
        return None
    keep = time >= after
    return float(np.max(values[keep])) if keep.any() else None


def _per_motor(values: np.ndarray, kind=float) -> dict[str, object]:
    return {m: kind(v) for m, v in zip(MOTORS, values)}


def actuator_metrics(time: np.ndarray, forces: np.ndarray, settle: float | None,
                     limit: float = THRUST_LIMIT_N,
                     reversal_threshold: float = REVERSAL_THRESHOLD_N) -> dict[str, object]:
    """Total variation, reversals and time at saturation, over the whole run and
    after ``settle`` (the position settling time; the start if it never settled)."""
    after = settle if settle is not None else float(time[0])
    whole = motor_reversals(time, forces, reversal_threshold)
    settled = motor_reversals(time, forces, reversal_threshold, after)
    saturated = saturation_time(time, forces, limit)
    saturated_settled = saturation_time(time, forces, limit, after)
    return {
        "max_abs_thrust_N": float(np.max(np.abs(forces))),
        "thrust_total_variation_N_per_s": total_variation(time, forces, after),
        "thrust_total_variation_whole_run_N_per_s": total_variation(time, forces, float(time[0])),
        "reversal_threshold_N": float(reversal_threshold),
        "motor_reversals_whole_run": int(whole.sum()),
        "motor_reversals_after_settling": int(settled.sum()),
        "motor_reversals_per_motor_whole_run": _per_motor(whole, int),
        "saturation_time_max_s": float(np.max(saturated)),
        "saturation_time_s": _per_motor(saturated),
        "saturation_time_after_settling_s": _per_motor(saturated_settled),
    }


#: Each group of metrics and the signals it needs (besides time).
TRACKING_SIGNALS = ("plant.x", "plant.y", "plant.z", "guidance.x_d", "guidance.y_d", "guidance.z_d")
MOTION_SIGNALS = ("plant.u", "plant.v", "plant.w", "plant.roll", "plant.pitch", "plant.yaw",
                  "guidance.x_d_dot", "guidance.y_d_dot", "guidance.z_d_dot", "guidance.yaw_d")
THRUST_SIGNALS = tuple(f"plant.applied_{m}" for m in MOTORS)
#: The keys of actuator_metrics, for "unavailable".
ACTUATOR_METRICS = ("max_abs_thrust_N", "thrust_total_variation_N_per_s", "thrust_total_variation_whole_run_N_per_s",
                    "motor_reversals_whole_run", "motor_reversals_after_settling", "saturation_time_max_s")
ESTIMATE_SIGNALS = ("estimator.x", "estimator.y", "plant.x", "plant.y")


def compute_metrics(result: RunResult, tracking_bound: float = TRACKING_BOUND_M,
                    reversal_threshold: float = REVERSAL_THRESHOLD_N,
                    thrust_limit: float = THRUST_LIMIT_N) -> dict[str, object]:
    """metrics.json's figures.  A metric whose signals a component of the run does not
    offer (a replacement's choice) is listed under "unavailable" with what it needs;
    one whose component the system does not have (no estimator) is left out.
    ``tracking_bound``: see :func:`tracking_lost` (inf: not checked)."""
    time = result.column("time")
    reached = float(time[-1]) if len(time) else 0.0
    metrics: dict[str, object] = {"status": "ok" if result.ok else "failed",
                                  "stop_time_s": reached if result.stop_time is None else float(result.stop_time),
                                  "reached_time_s": reached}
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
    if usable(TRACKING_SIGNALS, "settling_time_s", "iae_m_s", "itae_m_s2", "final_position_error_m",
              "max_position_error_after_settling_m"):
        error = position_error(result)
        settle = settling_time(time, error)
        metrics["settling_time_s"] = settle
        metrics["iae_m_s"] = _integral(error, time)
        metrics["itae_m_s2"] = _integral(time * error, time)
        metrics["final_position_error_m"] = float(error[-1])
        lost = tracking_lost(time, error, settle, tracking_bound)
        if lost:
            metrics["tracking_lost"] = lost
        metrics["max_position_error_after_settling_m"] = max_after(time, error, settle)
        if usable(MOTION_SIGNALS, "settling_time_velocity_s", "settling_time_heading_s",
                  "settling_time_heading_10deg_s", "settling_time_combined_s", "max_heading_error_deg"):
            velocity = settling_time(time, velocity_error(result), VELOCITY_BAND_M_S)
            heading = heading_error(result)
            metrics["settling_time_velocity_s"] = velocity
            metrics["settling_time_heading_s"] = settling_time(time, heading, HEADING_BAND_RAD)
            metrics["settling_time_heading_10deg_s"] = settling_time(time, heading,
                                                                     HEADING_APPROACH_BAND_RAD)
            metrics["settling_time_combined_s"] = combined_settling(settle, velocity)
            metrics["max_heading_error_deg"] = float(np.degrees(np.max(heading)))
    if usable(THRUST_SIGNALS, *ACTUATOR_METRICS):
        forces = np.column_stack([result.column(name) for name in THRUST_SIGNALS])
        metrics.update(actuator_metrics(time, forces, settle, thrust_limit, reversal_threshold))
    if usable(ESTIMATE_SIGNALS, "ekf_xy_error_rms_m", "ekf_xy_error_max_m", "ekf_xy_error_final_m"):
        xy = np.hypot(result.column("estimator.x") - result.column("plant.x"),
                      result.column("estimator.y") - result.column("plant.y"))
        metrics["ekf_xy_error_rms_m"] = float(np.sqrt(np.mean(xy ** 2)))
        metrics["ekf_xy_error_max_m"] = float(np.max(xy))
        metrics["ekf_xy_error_final_m"] = float(xy[-1])
        if usable(("estimator.z", *TRACKING_SIGNALS), "final_estimated_position_error_m"):
            metrics["final_estimated_position_error_m"] = float(position_error(result, "estimator")[-1])
    metrics.update(consistency_metrics(result))
    metrics["wall_time_s"] = result.wall_time_s
    metrics["steps"] = result.steps
    for column in result.columns:        # counters of a hardware-in-the-loop proxy, at the end of the run
        if column.endswith(HIL_COUNTERS) and len(time):
            metrics[column] = int(result.column(column)[-1])
    # the estimator's position fixes fused and gated (NIS outliers), per aiding sensor, at the end of the run
    fixes = {what: {c.removeprefix(f"estimator.{what}_"): int(result.column(c)[-1]) for c in result.columns
                    if c.startswith(f"estimator.{what}_")} for what in ("fused", "gated")}
    if fixes["fused"] and len(time):
        metrics["fixes_fused"], metrics["fixes_gated"] = fixes["fused"], fixes["gated"]
    if unavailable and len(time) >= 2:
        metrics["unavailable"] = {name: f"needs {', '.join(missing)}" for name, missing in unavailable.items()}
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in metrics.items()}


def run_metrics(result: RunResult, command: str, algorithm: str,
                tracking_bound: float = TRACKING_BOUND_M,
                reversal_threshold: float = REVERSAL_THRESHOLD_N) -> dict:
    """metrics.json of a run, failed or not, with how it ended: a complete run whose vehicle
    lost the path has status "tracking_lost" (:func:`tracking_lost`)."""
    metrics = (compute_metrics(result, tracking_bound, reversal_threshold) if len(result.data)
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
